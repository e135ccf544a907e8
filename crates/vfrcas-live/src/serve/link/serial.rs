//! Serial MAVLink links: the device opened read/write, non-blocking, in raw mode (8N1, no
//! flow control) at its baud rate with termios, and read and written through poll (rustix:
//! no unsafe code).

use std::fs::File;
use std::io::{Read, Write};

use crate::serve::config::ServeError;

/// Opens a serial device read/write, not as the controlling terminal, non-blocking, in raw
/// mode (8N1, no flow control) at `baud`.
pub(super) fn open_serial(path: &str, baud: u32) -> Result<File, ServeError> {
    use rustix::termios::{self, ControlModes, OptionalActions, SpecialCodeIndex};
    use std::os::unix::fs::OpenOptionsExt;
    let cannot = |cause| ServeError::Io {
        what: format!("MAVLink: cannot open {path}"),
        cause,
    };
    let flags = rustix::fs::OFlags::NOCTTY | rustix::fs::OFlags::NONBLOCK;
    let file = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .custom_flags(flags.bits() as i32)
        .open(path)
        .map_err(cannot)?;
    let not_a_tty = |e: rustix::io::Errno| ServeError::Io {
        what: format!("MAVLink: {path} is not a serial device"),
        cause: e.into(),
    };
    let mut t = termios::tcgetattr(&file).map_err(not_a_tty)?;
    t.make_raw();
    t.control_modes |= ControlModes::CLOCAL | ControlModes::CREAD;
    t.control_modes -= ControlModes::CSTOPB | ControlModes::PARENB | ControlModes::CRTSCTS;
    t.special_codes[SpecialCodeIndex::VMIN] = 0;
    t.special_codes[SpecialCodeIndex::VTIME] = 0;
    t.set_speed(baud).map_err(|e| ServeError::Io {
        what: format!("MAVLink: {path}: baud rate {baud}"),
        cause: e.into(),
    })?;
    termios::tcsetattr(&file, OptionalActions::Now, &t).map_err(|e| ServeError::Io {
        what: format!("MAVLink: {path}: cannot set raw mode at {baud} baud"),
        cause: e.into(),
    })?;
    let _ = termios::tcflush(&file, termios::QueueSelector::IOFlush);
    Ok(file)
}

/// Waits up to `ms` for the device to be readable (`out`: writable); true when it is.
fn wait_for(f: &File, out: bool, ms: i64) -> bool {
    use rustix::event::{poll, PollFd, PollFlags, Timespec};
    let flags = if out { PollFlags::OUT } else { PollFlags::IN };
    let mut fds = [PollFd::new(f, flags)];
    let timeout = Timespec {
        tv_sec: 0,
        tv_nsec: ms * 1_000_000,
    };
    matches!(poll(&mut fds, Some(&timeout)), Ok(n) if n > 0)
}

/// Writes a whole frame to a non-blocking serial device, waiting a little for room; a device
/// that takes nothing for 50 ms loses the rest of the frame (the peer's parser resynchronises).
pub(super) fn write_serial(f: &mut File, mut frame: &[u8]) -> std::io::Result<()> {
    while !frame.is_empty() {
        match f.write(frame) {
            Ok(0) => return Err(std::io::ErrorKind::WriteZero.into()),
            Ok(n) => frame = &frame[n..],
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {
                if !wait_for(f, true, 50) {
                    return Err(e);
                }
            }
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(())
}

/// A serial device for the link's stream reader: waits for data (so that the service's stop is seen
/// within 100 ms) and reads it.
pub(super) struct SerialReader(pub(super) File);

impl Read for SerialReader {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        if !wait_for(&self.0, false, 100) {
            return Err(std::io::ErrorKind::WouldBlock.into());
        }
        match self.0.read(buf) {
            // Readable but nothing to read: hung up (a USB adapter unplugged, a pty's other
            // end closed; they also read EIO).
            Ok(0) => Err(std::io::Error::other("hung up")),
            r => r,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_missing_device_is_named() {
        let e = open_serial("/dev/does-not-exist-vfrcas", 57600).unwrap_err();
        assert_eq!(
            e.to_string(),
            "MAVLink: cannot open /dev/does-not-exist-vfrcas: No such file or directory (os error 2)"
        );
        let e = open_serial("/dev/null", 57600).unwrap_err();
        assert!(
            e.to_string().contains("/dev/null is not a serial device"),
            "{e}"
        );
    }
}

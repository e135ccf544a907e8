//! The Beast binary feed that dump1090, readsb and the Mode-S Beast serve on TCP port 30005:
//! an incremental framer that turns a byte stream, read in pieces of any size, into Mode A/C
//! and Mode S frames.
//!
//! # Wire format
//!
//! Every frame is
//!
//! ```text
//! 0x1a  type  timestamp (6 bytes, big-endian 12 MHz counter)  signal (1 byte)  data
//! ```
//!
//! with `type` `'1'` (0x31, Mode A/C, 2 data bytes), `'2'` (0x32, Mode S short, 7 bytes),
//! `'3'` (0x33, Mode S long, 14 bytes) or `'4'` (0x34, Radarcape status, 14 bytes, skipped
//! here). Any 0x1a byte in the timestamp, signal or data is sent twice (0x1a 0x1a), so a single
//! 0x1a followed by anything else can only be the start of a frame. (Sources: the Mode-S Beast
//! "Data Output Formats" page of modesbeast.com; dump1090's `net_io.c`.)
//!
//! # Resynchronisation
//!
//! The framer is a byte-at-a-time state machine, so how the stream is cut into reads does not
//! change its output. Outside a frame it skips everything up to a lone 0x1a followed by a known
//! type byte; a 0x1a 0x1a pair seen there is an escaped data byte of a frame it missed. Inside a
//! frame, a lone 0x1a followed by a byte other than 0x1a means the frame was cut short: it is
//! dropped (counted in [`BeastStats::truncated`]) and that byte is read as the type of the next
//! frame. Every byte that ends up in no frame is counted in [`BeastStats::bytes_discarded`].
//!
//! # Bounded memory
//!
//! The frame under construction lives in a fixed 21-byte buffer. Finished frames wait in a queue
//! of at most [`BeastFramer::queue_capacity`] frames (default [`DEFAULT_QUEUE_CAPACITY`]); when a
//! caller pushes more than that without pulling, the oldest frames are dropped and counted in
//! [`BeastStats::dropped`]. A frame takes at least 11 bytes on the wire, so pushing at most
//! `11 * capacity` bytes between pulls (45 KB at the default) never drops a frame.

use std::collections::VecDeque;

/// The escape byte that starts a frame, and is doubled when it occurs inside one.
pub const ESCAPE: u8 = 0x1a;

/// Bytes of timestamp (6) and signal level (1) before the data of every frame.
const HEADER_LEN: usize = 7;

/// The longest data part of any frame type: Mode S long and status frames, 14 bytes.
const MAX_DATA_LEN: usize = 14;

/// Type byte of a Radarcape status frame, skipped.
const TYPE_STATUS: u8 = b'4';

/// How many finished frames [`BeastFramer::new`] keeps until they are pulled.
pub const DEFAULT_QUEUE_CAPACITY: usize = 4096;

/// What a Beast frame carries.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BeastKind {
    /// Type `'1'` (0x31): a Mode A/C reply, 2 data bytes.
    ModeAc,
    /// Type `'2'` (0x32): a Mode S short frame (56 bits), 7 data bytes.
    ModeSShort,
    /// Type `'3'` (0x33): a Mode S long frame (112 bits), 14 data bytes.
    ModeSLong,
}

impl BeastKind {
    /// The kind a type byte announces, or `None` for a type this framer does not deliver.
    pub fn from_type_byte(byte: u8) -> Option<Self> {
        match byte {
            b'1' => Some(Self::ModeAc),
            b'2' => Some(Self::ModeSShort),
            b'3' => Some(Self::ModeSLong),
            _ => None,
        }
    }

    /// The type byte on the wire: `'1'`, `'2'` or `'3'`.
    pub fn type_byte(self) -> u8 {
        match self {
            Self::ModeAc => b'1',
            Self::ModeSShort => b'2',
            Self::ModeSLong => b'3',
        }
    }

    /// Length of the data part, bytes: 2, 7 or 14.
    pub fn data_len(self) -> usize {
        match self {
            Self::ModeAc => 2,
            Self::ModeSShort => 7,
            Self::ModeSLong => 14,
        }
    }
}

/// One frame of the feed, unescaped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct BeastFrame {
    /// What the frame carries, which fixes the length of [`BeastFrame::data`].
    pub kind: BeastKind,
    /// Receiver clock at reception: a free-running 12 MHz counter, 48 bits (0 when the source
    /// has no clock).
    pub timestamp_12mhz: u64,
    /// Signal level, as the receiver reports it (0xff when unknown, in dump1090).
    pub signal: u8,
    data: [u8; MAX_DATA_LEN],
}

impl BeastFrame {
    /// A frame of `kind` with `data`; `None` unless `data` has [`BeastKind::data_len`] bytes and
    /// the timestamp fits in 48 bits.
    pub fn new(kind: BeastKind, timestamp_12mhz: u64, signal: u8, data: &[u8]) -> Option<Self> {
        if data.len() != kind.data_len() || timestamp_12mhz >> 48 != 0 {
            return None;
        }
        let mut buf = [0; MAX_DATA_LEN];
        buf[..data.len()].copy_from_slice(data);
        Some(Self {
            kind,
            timestamp_12mhz,
            signal,
            data: buf,
        })
    }

    /// The frame's data: the Mode A/C code (2 bytes) or the Mode S frame (7 or 14 bytes).
    pub fn data(&self) -> &[u8] {
        &self.data[..self.kind.data_len()]
    }

    /// The timestamp in seconds of the 12 MHz receiver clock (`timestamp_12mhz / 12e6`).
    pub fn timestamp_s(&self) -> f64 {
        self.timestamp_12mhz as f64 / 12e6
    }

    /// The frame as it goes on the wire, with every 0x1a after the type byte doubled.
    pub fn to_wire(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(2 + 2 * (HEADER_LEN + self.kind.data_len()));
        out.push(ESCAPE);
        out.push(self.kind.type_byte());
        let ts = self.timestamp_12mhz.to_be_bytes();
        let body = ts[2..]
            .iter()
            .chain(std::iter::once(&self.signal))
            .chain(self.data().iter());
        for &b in body {
            out.push(b);
            if b == ESCAPE {
                out.push(ESCAPE);
            }
        }
        out
    }
}

/// What the framer has seen so far. All counters only grow.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BeastStats {
    /// Frames delivered to the queue: `mode_ac + mode_s_short + mode_s_long`.
    pub frames: u64,
    /// Mode A/C frames (type `'1'`).
    pub mode_ac: u64,
    /// Mode S short frames (type `'2'`).
    pub mode_s_short: u64,
    /// Mode S long frames (type `'3'`).
    pub mode_s_long: u64,
    /// Complete Radarcape status frames (type `'4'`), skipped.
    pub status: u64,
    /// Bytes that are in no delivered or skipped frame: garbage between frames, the two bytes of
    /// a frame start with an unknown type, and the bytes of truncated frames.
    pub bytes_discarded: u64,
    /// Frame starts (a lone 0x1a) followed by an unknown type byte.
    pub bad_type: u64,
    /// Frames cut short by the start of another frame (a lone 0x1a inside the frame).
    pub truncated: u64,
    /// Finished frames dropped, oldest first, because the queue was full.
    pub dropped: u64,
}

/// Where the framer is in the byte stream.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum State {
    /// Between frames, or lost: waiting for a 0x1a.
    Hunt,
    /// After a 0x1a outside a frame: the next byte is a type byte, or the second half of an
    /// escaped data byte of a frame that was missed.
    Start,
    /// Inside the header and data of a frame of type `type_byte`; `escape` after a 0x1a.
    Body { type_byte: u8, escape: bool },
}

/// Turns a Beast byte stream into frames, whatever the size of the reads.
///
/// ```
/// use vfrcas_formats::beast::{BeastFramer, BeastFrame, BeastKind};
/// let frame = BeastFrame::new(BeastKind::ModeSShort, 0x1a, 0x1a, &[0x5d, 0x48, 0x52, 0x0a, 0, 0x9a, 0x39]).unwrap();
/// let wire = frame.to_wire();
/// let mut framer = BeastFramer::new();
/// for b in &wire {
///     framer.push(std::slice::from_ref(b)); // one byte at a time
/// }
/// assert_eq!(framer.next_frame(), Some(frame));
/// assert_eq!(framer.next_frame(), None);
/// ```
#[derive(Clone, Debug)]
pub struct BeastFramer {
    state: State,
    /// Unescaped timestamp, signal and data of the frame being read.
    body: [u8; HEADER_LEN + MAX_DATA_LEN],
    body_len: usize,
    /// Wire bytes of the frame being read so far, counting its 0x1a and type byte.
    wire_len: u64,
    queue: VecDeque<BeastFrame>,
    queue_capacity: usize,
    stats: BeastStats,
}

impl Default for BeastFramer {
    fn default() -> Self {
        Self::new()
    }
}

impl BeastFramer {
    /// A framer that keeps up to [`DEFAULT_QUEUE_CAPACITY`] frames until they are pulled.
    pub fn new() -> Self {
        Self::with_queue_capacity(DEFAULT_QUEUE_CAPACITY)
    }

    /// A framer that keeps up to `capacity` (at least 1) frames until they are pulled.
    pub fn with_queue_capacity(capacity: usize) -> Self {
        let queue_capacity = capacity.max(1);
        Self {
            state: State::Hunt,
            body: [0; HEADER_LEN + MAX_DATA_LEN],
            body_len: 0,
            wire_len: 0,
            queue: VecDeque::with_capacity(queue_capacity.min(DEFAULT_QUEUE_CAPACITY)),
            queue_capacity,
            stats: BeastStats::default(),
        }
    }

    /// How many finished frames the framer keeps until they are pulled.
    pub fn queue_capacity(&self) -> usize {
        self.queue_capacity
    }

    /// Frames finished and not yet pulled.
    pub fn queued(&self) -> usize {
        self.queue.len()
    }

    /// The counters so far.
    pub fn stats(&self) -> &BeastStats {
        &self.stats
    }

    /// Reads the next piece of the stream; finished frames go to the queue.
    pub fn push(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.push_byte(b);
        }
    }

    /// The oldest finished frame not yet pulled.
    pub fn next_frame(&mut self) -> Option<BeastFrame> {
        self.queue.pop_front()
    }

    fn push_byte(&mut self, b: u8) {
        match self.state {
            State::Hunt => {
                if b == ESCAPE {
                    self.wire_len = 1;
                    self.state = State::Start;
                } else {
                    self.stats.bytes_discarded += 1;
                }
            }
            State::Start => self.start(b),
            State::Body { type_byte, escape } => {
                self.wire_len += 1;
                if escape {
                    if b == ESCAPE {
                        self.body_byte(type_byte, ESCAPE);
                    } else {
                        // A lone 0x1a: this frame was cut short and `b` types the next one.
                        self.stats.truncated += 1;
                        // All of it but the 0x1a that starts the next frame, and `b` itself.
                        self.stats.bytes_discarded += self.wire_len - 2;
                        self.wire_len = 1;
                        self.start(b);
                    }
                } else if b == ESCAPE {
                    self.state = State::Body {
                        type_byte,
                        escape: true,
                    };
                } else {
                    self.body_byte(type_byte, b);
                }
            }
        }
    }

    /// `b` follows a frame-starting 0x1a (already counted in `wire_len`).
    fn start(&mut self, b: u8) {
        self.wire_len += 1;
        if b == TYPE_STATUS || BeastKind::from_type_byte(b).is_some() {
            self.body_len = 0;
            self.state = State::Body {
                type_byte: b,
                escape: false,
            };
        } else {
            if b != ESCAPE {
                self.stats.bad_type += 1;
            }
            // 0x1a 0x1a here is an escaped data byte of a frame that was missed.
            self.stats.bytes_discarded += self.wire_len;
            self.wire_len = 0;
            self.state = State::Hunt;
        }
    }

    /// Appends one unescaped byte to the frame of type `type_byte`, finishing it when full.
    fn body_byte(&mut self, type_byte: u8, b: u8) {
        self.state = State::Body {
            type_byte,
            escape: false,
        };
        // `body_len` stays below the buffer length: the frame ends as soon as it is full.
        if let Some(slot) = self.body.get_mut(self.body_len) {
            *slot = b;
            self.body_len += 1;
        }
        let kind = BeastKind::from_type_byte(type_byte);
        let data_len = kind.map_or(MAX_DATA_LEN, BeastKind::data_len);
        if self.body_len < HEADER_LEN + data_len {
            return;
        }
        self.state = State::Hunt;
        self.wire_len = 0;
        let Some(kind) = kind else {
            self.stats.status += 1;
            return;
        };
        let mut ts = [0u8; 8];
        ts[2..].copy_from_slice(&self.body[..6]);
        let mut data = [0u8; MAX_DATA_LEN];
        data[..data_len].copy_from_slice(&self.body[HEADER_LEN..HEADER_LEN + data_len]);
        let frame = BeastFrame {
            kind,
            timestamp_12mhz: u64::from_be_bytes(ts),
            signal: self.body[6],
            data,
        };
        match kind {
            BeastKind::ModeAc => self.stats.mode_ac += 1,
            BeastKind::ModeSShort => self.stats.mode_s_short += 1,
            BeastKind::ModeSLong => self.stats.mode_s_long += 1,
        }
        self.stats.frames += 1;
        if self.queue.len() >= self.queue_capacity {
            self.queue.pop_front();
            self.stats.dropped += 1;
        }
        self.queue.push_back(frame);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The capture of `data/adsb/`, read or the test fails saying why.
    fn capture() -> Vec<u8> {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../data/adsb/sample_dump1090.bin"
        );
        std::fs::read(path).unwrap_or_else(|e| {
            panic!("test data {path} is missing ({e}): it is data/adsb/sample_dump1090.bin in the repository")
        })
    }

    fn drain(framer: &mut BeastFramer) -> Vec<BeastFrame> {
        std::iter::from_fn(|| framer.next_frame()).collect()
    }

    /// Frames whose timestamp, signal and data hold 0x1a bytes, so the wire has escapes.
    fn escaped_frames() -> Vec<BeastFrame> {
        vec![
            BeastFrame::new(BeastKind::ModeAc, 0x1a1a_1a1a_1a1a, 0x1a, &[0x1a, 0x1a]).unwrap(),
            BeastFrame::new(
                BeastKind::ModeSShort,
                0x0000_15be_1a1a,
                0x0c,
                &[0x0f, 0x02, 0xe1, 0x8c, 0xa8, 0xf1, 0x1a],
            )
            .unwrap(),
            BeastFrame::new(
                BeastKind::ModeSLong,
                0xffff_ffff_ffff,
                0xff,
                &[
                    0x8d, 0x48, 0x40, 0xd6, 0x20, 0x2c, 0xc3, 0x71, 0xc3, 0x2c, 0xe0, 0x57, 0x60,
                    0x98,
                ],
            )
            .unwrap(),
            BeastFrame::new(BeastKind::ModeSLong, 0, 0, &[0x1a; 14]).unwrap(),
        ]
    }

    fn wire(frames: &[BeastFrame]) -> Vec<u8> {
        frames.iter().flat_map(|f| f.to_wire()).collect()
    }

    #[test]
    fn frame_constructor_checks_length_and_timestamp() {
        assert!(BeastFrame::new(BeastKind::ModeSShort, 0, 0, &[0; 14]).is_none());
        assert!(BeastFrame::new(BeastKind::ModeAc, 1 << 48, 0, &[0; 2]).is_none());
        let f = BeastFrame::new(BeastKind::ModeSShort, 12_000_000, 7, &[1; 7]).unwrap();
        assert_eq!(f.data(), &[1; 7]);
        assert_eq!(f.timestamp_s(), 1.0);
    }

    #[test]
    fn escapes_are_doubled_on_the_wire() {
        let f = BeastFrame::new(BeastKind::ModeAc, 0x1a, 0x1a, &[0x1a, 0x00]).unwrap();
        assert_eq!(
            f.to_wire(),
            [0x1a, b'1', 0, 0, 0, 0, 0, 0x1a, 0x1a, 0x1a, 0x1a, 0x1a, 0x1a, 0x00]
        );
    }

    #[test]
    fn any_chunking_gives_the_same_frames() {
        let frames = escaped_frames();
        let bytes = wire(&frames);
        for chunk in 1..=bytes.len() {
            let mut framer = BeastFramer::new();
            let mut out = Vec::new();
            for piece in bytes.chunks(chunk) {
                framer.push(piece);
                out.extend(drain(&mut framer));
            }
            assert_eq!(out, frames, "chunks of {chunk} bytes");
            assert_eq!(framer.stats().bytes_discarded, 0);
            assert_eq!(framer.stats().frames, 4);
            assert_eq!(framer.stats().mode_ac, 1);
            assert_eq!(framer.stats().mode_s_short, 1);
            assert_eq!(framer.stats().mode_s_long, 2);
        }
    }

    #[test]
    fn garbage_before_between_and_after_frames_is_counted() {
        let frames = escaped_frames();
        let mut bytes = vec![0x00, 0xff, 0x31, 0x32];
        bytes.extend(frames[0].to_wire());
        bytes.extend([0x1a, 0x1a, 0x1a, 0x1a]); // escaped data of a frame that was missed
        bytes.extend(frames[1].to_wire());
        bytes.extend([0x42]);
        let mut framer = BeastFramer::new();
        framer.push(&bytes);
        assert_eq!(drain(&mut framer), frames[..2]);
        assert_eq!(framer.stats().bytes_discarded, 4 + 4 + 1);
        assert_eq!(framer.stats().bad_type, 0);
        assert_eq!(framer.stats().truncated, 0);
    }

    #[test]
    fn unknown_type_is_counted_and_skipped() {
        let frames = escaped_frames();
        let mut bytes = vec![0x1a, 0x39, 0x00, 0x01];
        bytes.extend(frames[2].to_wire());
        let mut framer = BeastFramer::new();
        framer.push(&bytes);
        assert_eq!(drain(&mut framer), [frames[2]]);
        assert_eq!(framer.stats().bad_type, 1);
        assert_eq!(framer.stats().bytes_discarded, 4);
    }

    #[test]
    fn status_frames_are_skipped() {
        let mut bytes = vec![0x1a, b'4'];
        bytes.extend([0u8; 6]); // timestamp
        bytes.push(0x1a); // signal, escaped
        bytes.push(0x1a);
        bytes.extend([0x11; 14]);
        let frames = escaped_frames();
        bytes.extend(frames[1].to_wire());
        let mut framer = BeastFramer::new();
        framer.push(&bytes);
        assert_eq!(drain(&mut framer), [frames[1]]);
        assert_eq!(framer.stats().status, 1);
        assert_eq!(framer.stats().bytes_discarded, 0);
        assert_eq!(framer.stats().frames, 1);
    }

    #[test]
    fn a_frame_cut_short_is_counted_and_the_next_one_kept() {
        let frames = escaped_frames();
        let long = frames[2].to_wire();
        // Cut in the data; then a whole frame.
        let mut bytes = long[..12].to_vec();
        bytes.extend(frames[1].to_wire());
        // Cut right after an escaped 0x1a and inside the next escape: 0x1a 0x1a 0x1a then the
        // type byte of the next frame.
        let all_1a = frames[3].to_wire();
        bytes.extend(&all_1a[..2 + 7]); // 0x1a '3', timestamp 0 0 0 0 0 0, signal 0
        bytes.extend([0x1a, 0x1a]); // one data byte 0x1a
        bytes.extend(frames[0].to_wire()); // starts with a lone 0x1a
        for chunk in [1, 2, 3, 5, bytes.len()] {
            let mut framer = BeastFramer::new();
            for piece in bytes.chunks(chunk) {
                framer.push(piece);
            }
            assert_eq!(
                drain(&mut framer),
                [frames[1], frames[0]],
                "chunks of {chunk}"
            );
            let s = framer.stats();
            assert_eq!(s.truncated, 2);
            assert_eq!(s.bytes_discarded, 12 + 11);
            assert_eq!(s.frames, 2);
        }
    }

    #[test]
    fn a_full_queue_drops_the_oldest_frames() {
        let f = |ts| BeastFrame::new(BeastKind::ModeAc, ts, 0, &[1, 2]).unwrap();
        let frames: Vec<_> = (0..10).map(f).collect();
        let mut framer = BeastFramer::with_queue_capacity(4);
        framer.push(&wire(&frames));
        assert_eq!(framer.queued(), 4);
        assert_eq!(drain(&mut framer), frames[6..]);
        assert_eq!(framer.stats().dropped, 6);
        assert_eq!(framer.stats().frames, 10);
    }

    #[test]
    fn random_bytes_never_panic_and_memory_stays_bounded() {
        let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
        let mut next = move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        let mut framer = BeastFramer::with_queue_capacity(16);
        let mut total = 0u64;
        for round in 0..3000 {
            let len = (next() % 64) as usize;
            // Bias towards the interesting bytes: 0x1a and the type bytes.
            let bytes: Vec<u8> = (0..len)
                .map(|_| match next() % 4 {
                    0 => ESCAPE,
                    1 => b'1' + (next() % 4) as u8,
                    _ => next() as u8,
                })
                .collect();
            total += bytes.len() as u64;
            framer.push(&bytes);
            assert!(framer.queued() <= 16);
            if round % 3 == 0 {
                for f in drain(&mut framer) {
                    assert_eq!(f.data().len(), f.kind.data_len());
                }
            }
        }
        let s = *framer.stats();
        assert!(s.frames > 0 && s.truncated > 0 && s.bad_type > 0);
        assert!(s.bytes_discarded <= total);
    }

    #[test]
    fn the_real_capture_frames_cleanly_in_any_chunking() {
        // 239 frames, 185 short and 54 long, no garbage: the file's own description
        // (data/README.md), and an independent Python reading of the file (scratch
        // script, unescaping as the format says) found the same.
        let bytes = capture();
        let mut reference = None;
        for chunk in [1, 2, 3, 7, 13, 64, 1000, bytes.len()] {
            let mut framer = BeastFramer::new();
            let mut out = Vec::new();
            for piece in bytes.chunks(chunk) {
                framer.push(piece);
                out.extend(drain(&mut framer));
            }
            let s = framer.stats();
            assert_eq!(s.frames, 239);
            assert_eq!(s.mode_s_short, 185);
            assert_eq!(s.mode_s_long, 54);
            assert_eq!(s.mode_ac, 0);
            assert_eq!(s.bytes_discarded, 0);
            assert_eq!(s.truncated + s.bad_type + s.status + s.dropped, 0);
            // The timestamps of a capture only grow.
            assert!(out
                .windows(2)
                .all(|w| w[0].timestamp_12mhz <= w[1].timestamp_12mhz));
            match &reference {
                None => reference = Some(out),
                Some(r) => assert_eq!(&out, r, "chunks of {chunk}"),
            }
        }
    }
}

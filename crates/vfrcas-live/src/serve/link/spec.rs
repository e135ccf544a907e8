//! The MAVLink link addresses, as mavutil and MAVProxy users type them.

use std::fmt;

/// The baud rate of a serial link given without one (MAVProxy's default).
pub const DEFAULT_BAUD: u32 = 57600;

/// The baud rates termios has a constant for (Linux `Bnnn`).
pub const BAUD_RATES: [u32; 30] = [
    50, 75, 110, 134, 150, 200, 300, 600, 1200, 1800, 2400, 4800, 9600, 19200, 38400, 57600,
    115200, 230400, 460800, 500000, 576000, 921600, 1000000, 1152000, 1500000, 2000000, 2500000,
    3000000, 3500000, 4000000,
];

/// Where a MAVLink link goes, as given on the command line.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum LinkSpec {
    /// Bind `host:port` and answer every peer heard.
    UdpIn(String),
    /// Send to `host:port` from an ephemeral socket, and answer what comes back.
    UdpOut(String),
    /// Connect to a TCP server at `host:port`, reconnecting when it drops.
    TcpClient(String),
    /// Listen on `host:port` and accept clients, each a peer.
    TcpServer(String),
    /// A serial device.
    Serial {
        /// The device, e.g. `/dev/ttyACM0`.
        path: String,
        /// Its baud rate.
        baud: u32,
    },
}

impl fmt::Display for LinkSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LinkSpec::UdpIn(a) => write!(f, "udpin:{a}"),
            LinkSpec::UdpOut(a) => write!(f, "udpout:{a}"),
            LinkSpec::TcpClient(a) => write!(f, "tcp:{a}"),
            LinkSpec::TcpServer(a) => write!(f, "tcpin:{a}"),
            LinkSpec::Serial { path, baud } => write!(f, "{path},{baud}"),
        }
    }
}

impl std::str::FromStr for LinkSpec {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        LinkSpec::parse(s)
    }
}

const SCHEMES: &str = "udpin:, udpout:, udp:, tcp:, tcpin:, serial: or a device path";

/// Checks `host:port` (a host name, an IPv4 address or a bracketed IPv6 address, and a port
/// number) and returns it as given.
fn host_port(whole: &str, hp: &str) -> Result<String, String> {
    let Some((host, port)) = hp.rsplit_once(':') else {
        return Err(format!(
            "MAVLink address '{whole}': '{hp}' is not HOST:PORT (e.g. 127.0.0.1:14550)"
        ));
    };
    if host.is_empty() {
        return Err(format!(
            "MAVLink address '{whole}': no host before the port (0.0.0.0:{port} listens on every interface)"
        ));
    }
    if host.contains(':') && !(host.starts_with('[') && host.ends_with(']')) {
        return Err(format!(
            "MAVLink address '{whole}': an IPv6 host is written in brackets, [{host}]:{port}"
        ));
    }
    if port.is_empty() || !port.bytes().all(|b| b.is_ascii_digit()) || port.parse::<u16>().is_err()
    {
        return Err(format!(
            "MAVLink address '{whole}': port '{port}' is not a number from 0 to 65535"
        ));
    }
    Ok(hp.to_string())
}

/// A serial device and its baud rate: `PATH`, `PATH,BAUD` or `PATH:BAUD`.
fn serial(whole: &str, s: &str) -> Result<LinkSpec, String> {
    let (path, baud) = match s.rsplit_once([',', ':']) {
        Some((p, b)) if !b.contains('/') => (p, Some(b)),
        _ => (s, None),
    };
    if path.is_empty() {
        return Err(format!("MAVLink address '{whole}': no serial device"));
    }
    let baud = match baud {
        None => DEFAULT_BAUD,
        Some(b) => {
            let n: u32 = b.trim().parse().map_err(|_| {
                format!("MAVLink address '{whole}': baud rate '{b}' is not a number")
            })?;
            if !BAUD_RATES.contains(&n) {
                return Err(format!(
                    "MAVLink address '{whole}': baud rate {n} is not one termios supports (e.g. 57600, 115200, 921600)"
                ));
            }
            n
        }
    };
    Ok(LinkSpec::Serial {
        path: path.to_string(),
        baud,
    })
}

impl LinkSpec {
    /// Parses a link address: `udpin:`, `udpout:`, `udp:` (= udpin, as mavutil has it), `tcp:`,
    /// `tcpin:` and `HOST:PORT`, a bare `HOST:PORT` (UDP in), or a serial device
    /// (`/dev/ttyACM0`, `/dev/ttyACM0,57600`, `/dev/ttyUSB0:921600`, `serial:/dev/ttyS0:57600`).
    pub fn parse(s: &str) -> Result<LinkSpec, String> {
        let t = s.trim();
        if t.is_empty() {
            return Err("MAVLink address: empty".into());
        }
        if t.starts_with('/') {
            return serial(s, t);
        }
        if let Some((scheme, rest)) = t.split_once(':') {
            match scheme.to_ascii_lowercase().as_str() {
                "udpin" | "udp" => return host_port(s, rest).map(LinkSpec::UdpIn),
                "udpout" => return host_port(s, rest).map(LinkSpec::UdpOut),
                "tcp" => return host_port(s, rest).map(LinkSpec::TcpClient),
                "tcpin" => return host_port(s, rest).map(LinkSpec::TcpServer),
                "serial" => return serial(s, rest),
                _ => {}
            }
            let bare_port = !rest.is_empty() && rest.bytes().all(|b| b.is_ascii_digit());
            if bare_port || t.starts_with('[') {
                return host_port(s, t).map(LinkSpec::UdpIn);
            }
            if !scheme.is_empty() && scheme.bytes().all(|b| b.is_ascii_alphanumeric()) {
                return Err(format!(
                    "MAVLink address '{s}': unknown scheme '{scheme}:'; use {SCHEMES}"
                ));
            }
        }
        Err(format!(
            "MAVLink address '{s}': not HOST:PORT, {SCHEMES} (e.g. udpin:0.0.0.0:14550, tcp:127.0.0.1:5760, /dev/ttyACM0,57600)"
        ))
    }

    /// A UDP link (the kinds `--mavlink-to` can send from).
    pub fn is_udp(&self) -> bool {
        matches!(self, LinkSpec::UdpIn(_) | LinkSpec::UdpOut(_))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(s: &str) -> Result<LinkSpec, String> {
        LinkSpec::parse(s)
    }

    #[test]
    fn mavutil_addresses_are_read() {
        let hp = |s: &str| s.to_string();
        assert_eq!(p("0.0.0.0:14550"), Ok(LinkSpec::UdpIn(hp("0.0.0.0:14550"))));
        assert_eq!(
            p("localhost:14550"),
            Ok(LinkSpec::UdpIn(hp("localhost:14550")))
        );
        assert_eq!(p("[::1]:14550"), Ok(LinkSpec::UdpIn(hp("[::1]:14550"))));
        assert_eq!(
            p("udpin:0.0.0.0:14550"),
            Ok(LinkSpec::UdpIn(hp("0.0.0.0:14550")))
        );
        assert_eq!(
            p("udp:127.0.0.1:14550"),
            Ok(LinkSpec::UdpIn(hp("127.0.0.1:14550")))
        );
        assert_eq!(
            p("udpout:10.0.0.2:14550"),
            Ok(LinkSpec::UdpOut(hp("10.0.0.2:14550")))
        );
        assert_eq!(
            p("tcp:127.0.0.1:5760"),
            Ok(LinkSpec::TcpClient(hp("127.0.0.1:5760")))
        );
        assert_eq!(
            p("TCPIN:0.0.0.0:5760"),
            Ok(LinkSpec::TcpServer(hp("0.0.0.0:5760")))
        );
        let serial = |path: &str, baud| {
            Ok(LinkSpec::Serial {
                path: path.into(),
                baud,
            })
        };
        assert_eq!(p("/dev/ttyACM0,57600"), serial("/dev/ttyACM0", 57600));
        assert_eq!(p("/dev/ttyUSB0:921600"), serial("/dev/ttyUSB0", 921600));
        assert_eq!(p("serial:/dev/ttyS0:57600"), serial("/dev/ttyS0", 57600));
        assert_eq!(p("serial:/dev/ttyS0,115200"), serial("/dev/ttyS0", 115200));
        assert_eq!(p("/dev/ttyAMA0"), serial("/dev/ttyAMA0", DEFAULT_BAUD));
        assert_eq!(
            p("/dev/serial/by-id/usb-ArduPilot_fmuv3-if00,115200"),
            serial("/dev/serial/by-id/usb-ArduPilot_fmuv3-if00", 115200)
        );
        // Shown back as mavutil writes it.
        assert_eq!(p("udp:1.2.3.4:5").unwrap().to_string(), "udpin:1.2.3.4:5");
        assert_eq!(
            p("/dev/ttyUSB0:921600").unwrap().to_string(),
            "/dev/ttyUSB0,921600"
        );
    }

    #[test]
    fn bad_addresses_say_what_is_wrong() {
        let e = |s: &str| p(s).unwrap_err();
        assert!(
            e("mcast:239.0.0.1:14550").contains("unknown scheme 'mcast:'"),
            "{}",
            e("mcast:1:2")
        );
        assert!(e("udpin:0.0.0.0:99999").contains("port '99999' is not a number from 0 to 65535"));
        assert!(e("tcp:127.0.0.1:http").contains("port 'http'"));
        assert!(e("udpout:14550").contains("not HOST:PORT"));
        assert!(e("udpin::14550").contains("no host"));
        assert!(e("tcp:::1:5760").contains("brackets"));
        assert!(e("/dev/ttyACM0,12345").contains("baud rate 12345 is not one termios supports"));
        assert!(e("/dev/ttyACM0,fast").contains("baud rate 'fast' is not a number"));
        assert!(e("serial:").contains("no serial device"));
        assert!(e("").contains("empty"));
        assert!(e("nonsense").contains("not HOST:PORT"));
    }
}

//! The MAVLink links: the addresses mavutil and MAVProxy users type (`udpin:`, `udpout:`,
//! `udp:`, `tcp:`, `tcpin:`, serial devices), opened, each with a reader thread that sends
//! what it decodes to the service's loop as [`Event`]s, and a way to send frames to its
//! peers.
//!
//! - **UDP in** (`udpin:HOST:PORT`, `udp:HOST:PORT`, or a bare `HOST:PORT`): bound and
//!   listening; every peer heard is answered (until not heard for
//!   [`super::PEER_TIMEOUT_S`]).
//! - **UDP out** (`udpout:HOST:PORT`): an ephemeral socket sending to that address from the
//!   start; what comes back is answered too.
//! - **TCP client** (`tcp:HOST:PORT`: ArduPilot SITL's 5760, mavlink-router's TCP server):
//!   connects, and reconnects with a backoff when the connection drops.
//! - **TCP server** (`tcpin:HOST:PORT`): accepts up to [`super::MAX_PEERS`] clients, each a
//!   peer, each sent everything.
//! - **Serial** (`/dev/ttyACM0,57600`, `/dev/ttyUSB0:921600`, `serial:/dev/ttyS0:57600`; the
//!   baud rate is 57600 when not given, as MAVProxy has it): raw mode, 8N1, no flow control.
//!
//! UDP datagrams are parsed with [`Parser::push_datagram`] (a frame never spans two); the
//! stream links with [`Parser::push`] (frames split across reads are joined).
//!
//! Each peer is answered in the MAVLink version of the last frame it sent (v1 frames made
//! with [`to_v1`]); a destination not heard from yet (`udpout:`, `--mavlink-to`, a TCP peer
//! that has sent nothing) gets v2. With a signing key, incoming frames are verified and
//! unsigned ones refused (counted per link), and every frame sent is signed (v2 only, then).

mod readers;
mod serial;
mod spec;

pub(super) use readers::{resolve_host, sleep_unless};
use readers::{spawn_serial, spawn_tcp_client, spawn_tcp_server, spawn_udp};
use serial::{open_serial, write_serial};

pub use spec::{LinkSpec, BAUD_RATES, DEFAULT_BAUD};

use std::fmt;
use std::fs::File;
use std::io::Write;
use std::net::{SocketAddr, TcpListener, TcpStream, ToSocketAddrs, UdpSocket};
use std::sync::atomic::AtomicBool;
use std::sync::mpsc::SyncSender;
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;

use vfrcas_formats::feed::Update;
use vfrcas_formats::mavlink::{
    signing_timestamp_now, to_v1, Frame, GlobalPosition, Signer, SigningKey, Version,
};

use super::config::ServeError;

/// What the feed threads (these links' readers, and the traffic feeds of `feeds`) tell the
/// service's loop.
pub(crate) enum Event {
    /// A GLOBAL_POSITION_INT, the peer it came from and the sender's system id.
    Own(GlobalPosition, Peer, u8),
    /// Traffic reports, each with the age it had when it was received, s.
    Traffic(Vec<(Update, f64)>),
    /// A MAVLink peer was heard (a frame other than GLOBAL_POSITION_INT).
    Peer(Peer),
    /// A frame of the autopilot's state (HEARTBEAT, GPS_RAW_INT, ATTITUDE, VFR_HUD,
    /// COMMAND_ACK, and GLOBAL_POSITION_INT for its heading), from whichever system sent it.
    Autopilot(Box<Frame>),
    Log(String),
    Counters(usize, String),
}

/// One MAVLink peer: the link it is on, and its address there (none on a serial link), and
/// the version it speaks. Two peers are the same when their link and address are.
#[derive(Clone, Debug)]
pub struct Peer {
    /// The link's index in the service's list.
    pub link: usize,
    /// The peer's address (UDP, TCP); `None` on a serial link.
    pub addr: Option<SocketAddr>,
    /// The link, for the operator.
    pub name: Arc<str>,
    /// The version of the last frame it sent: it is answered in it.
    pub version: Version,
}

impl PartialEq for Peer {
    fn eq(&self, other: &Self) -> bool {
        (self.link, self.addr) == (other.link, other.addr)
    }
}

impl fmt::Display for Peer {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.addr {
            Some(a) => write!(f, "{a} on {}", self.name),
            None => write!(f, "{}", self.name),
        }
    }
}

impl Peer {
    /// A peer on UDP link 0 (for tests).
    pub fn udp(addr: SocketAddr) -> Peer {
        Peer {
            link: 0,
            addr: Some(addr),
            name: Arc::from("udpin"),
            version: Version::V2,
        }
    }
}

/// Where a stream link writes.
enum Writer {
    Tcp(TcpStream),
    Serial(File),
}

impl Writer {
    fn send(&mut self, frame: &[u8]) -> std::io::Result<()> {
        match self {
            Writer::Tcp(s) => s.write_all(frame),
            Writer::Serial(f) => write_serial(f, frame),
        }
    }
    fn close(&self) {
        if let Writer::Tcp(s) = self {
            let _ = s.shutdown(std::net::Shutdown::Both);
        }
    }
}

/// The connections of a stream link, shared by its reader threads and the sender.
type Conns = Arc<Mutex<Vec<(Option<SocketAddr>, Writer)>>>;

enum Sender {
    Udp {
        sock: UdpSocket,
        /// A `udpout:` link's destination, sent to from the start.
        to: Option<SocketAddr>,
    },
    Stream(Conns),
}

/// One open link.
struct Open {
    sender: Sender,
}

/// The open links, and how to send to their peers.
#[derive(Default)]
pub struct Links {
    links: Vec<Open>,
    /// `--mavlink-to` destinations, sent from the first UDP link.
    to: Vec<SocketAddr>,
    /// Frames that could not be written (a stream peer too slow, a full serial buffer).
    pub send_errors: u64,
    /// Signs every frame sent, with `--mavlink-key`.
    signer: Option<Signer>,
}

impl Links {
    /// A single UDP link on `sock` (for tests), with `to` as `--mavlink-to`.
    pub fn udp(sock: UdpSocket, to: Vec<SocketAddr>) -> Links {
        Links {
            links: vec![Open {
                sender: Sender::Udp { sock, to: None },
            }],
            to,
            send_errors: 0,
            signer: None,
        }
    }

    /// Signs the frames sent from now on with `key` and `link_id`.
    pub fn sign_with(&mut self, key: SigningKey, link_id: u8) {
        self.signer = Some(Signer::new(key, link_id));
    }

    /// Sends `frame` (an unsigned v2 frame, as [`vfrcas_formats::mavlink::Encoder`] writes
    /// it) to every peer of every link: on UDP links to the peers in `heard` and a `udpout:`
    /// link's destination, and from the first UDP link to the `--mavlink-to` addresses; on
    /// stream links to every connection. A peer heard in v1 gets it in v1; with a key, every
    /// destination gets it signed. Returns the frames sent.
    pub fn send(&mut self, heard: &[Peer], frame: &[u8]) -> u64 {
        let signed = self
            .signer
            .as_mut()
            .map(|s| s.sign(frame, signing_timestamp_now()));
        let v2: &[u8] = signed.as_deref().unwrap_or(frame);
        let v1 = (signed.is_none() && heard.iter().any(|p| p.version == Version::V1))
            .then(|| to_v1(frame))
            .flatten();
        let encode = |p: Option<&Peer>| -> &[u8] {
            match (p, &v1) {
                (Some(p), Some(v1)) if p.version == Version::V1 => v1,
                _ => v2,
            }
        };
        let mut sent = 0u64;
        let mut first_udp = true;
        let mut errors = 0u64;
        for (i, link) in self.links.iter().enumerate() {
            let here = heard.iter().filter(|p| p.link == i);
            match &link.sender {
                Sender::Udp { sock, to } => {
                    let mut dests: Vec<(SocketAddr, Option<&Peer>)> = Vec::new();
                    for p in here {
                        if let Some(a) = p.addr {
                            dests.push((a, Some(p)));
                        }
                    }
                    let extra = to.iter().chain(if first_udp { &self.to[..] } else { &[] });
                    for a in extra {
                        if !dests.iter().any(|d| d.0 == *a) {
                            dests.push((*a, None));
                        }
                    }
                    first_udp = false;
                    for (a, p) in dests {
                        if sock.send_to(encode(p), a).is_ok() {
                            sent += 1;
                        }
                    }
                }
                Sender::Stream(conns) => {
                    let Ok(mut conns) = conns.lock() else {
                        continue;
                    };
                    let heard: Vec<&Peer> = here.collect();
                    conns.retain_mut(|(addr, w)| {
                        let p = heard.iter().find(|p| p.addr == *addr).copied();
                        match w.send(encode(p)) {
                            Ok(()) => {
                                sent += 1;
                                true
                            }
                            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {
                                errors += 1;
                                true
                            }
                            Err(_) => {
                                // The reader sees the shut connection and says why.
                                errors += 1;
                                w.close();
                                false
                            }
                        }
                    });
                }
            }
        }
        self.send_errors += errors;
        sent
    }
}

/// What the links' threads need.
pub(super) struct Ctx {
    pub(super) tx: SyncSender<Event>,
    pub(super) halt: Arc<AtomicBool>,
    /// Verify incoming signatures and refuse unsigned frames.
    pub(super) key: Option<SigningKey>,
    /// Take ADSB_VEHICLE flagged SIMULATED as traffic.
    pub(super) accept_simulated: bool,
}

fn io_err(what: String) -> impl FnOnce(std::io::Error) -> ServeError {
    move |cause| ServeError::Io { what, cause }
}

fn resolve(spec: &LinkSpec, hp: &str) -> Result<SocketAddr, ServeError> {
    hp.to_socket_addrs()
        .map_err(io_err(format!("MAVLink {spec}: cannot resolve {hp}")))?
        .next()
        .ok_or_else(|| ServeError::Config(format!("MAVLink {spec}: {hp} has no address")))
}

/// Opens the links (signing with `ctx.key` and `link_id`), starting a reader thread for each (and a thread per TCP client);
/// `feed_idx(name)` registers a link in the operator's feed list and returns its index.
pub(super) fn open(
    specs: &[LinkSpec],
    to: &[SocketAddr],
    link_id: u8,
    ctx: &Ctx,
    threads: &mut Vec<JoinHandle<()>>,
    feed_idx: &mut dyn FnMut(String) -> usize,
    log: &mut dyn Write,
) -> Result<Links, ServeError> {
    let mut links = Links {
        to: to.to_vec(),
        ..Links::default()
    };
    if let Some(k) = &ctx.key {
        links.sign_with(k.clone(), link_id);
    }
    for (i, spec) in specs.iter().enumerate() {
        let open = match spec {
            LinkSpec::UdpIn(hp) | LinkSpec::UdpOut(hp) => {
                let out = matches!(spec, LinkSpec::UdpOut(_));
                let addr = resolve(spec, hp)?;
                let bind: SocketAddr = match (out, addr) {
                    (false, a) => a,
                    (true, SocketAddr::V4(_)) => ([0, 0, 0, 0], 0).into(),
                    (true, SocketAddr::V6(_)) => (std::net::Ipv6Addr::UNSPECIFIED, 0).into(),
                };
                let sock = UdpSocket::bind(bind).map_err(io_err(if out {
                    format!("MAVLink {spec}: cannot open a UDP socket")
                } else {
                    format!("MAVLink: cannot listen on UDP {addr}")
                }))?;
                let local = sock
                    .local_addr()
                    .map_err(io_err(format!("MAVLink {spec}: local address")))?;
                let name: Arc<str> = Arc::from(spec.to_string());
                if out {
                    let _ = writeln!(
                        log,
                        "vfrcas serve: MAVLink sending to UDP {addr} from {local}"
                    );
                } else {
                    let _ = writeln!(log, "vfrcas serve: MAVLink listening on UDP {local}");
                }
                let reader = sock
                    .try_clone()
                    .map_err(io_err(format!("MAVLink {spec}: socket clone")))?;
                let idx = feed_idx(format!("MAVLink {spec}"));
                threads.push(spawn_udp(reader, i, name.clone(), idx, ctx));
                Open {
                    sender: Sender::Udp {
                        sock,
                        to: out.then_some(addr),
                    },
                }
            }
            LinkSpec::TcpClient(hp) => {
                let name: Arc<str> = Arc::from(spec.to_string());
                let conns: Conns = Arc::default();
                let idx = feed_idx(format!("MAVLink {spec}"));
                threads.push(spawn_tcp_client(
                    hp.clone(),
                    i,
                    name.clone(),
                    conns.clone(),
                    idx,
                    ctx,
                ));
                Open {
                    sender: Sender::Stream(conns),
                }
            }
            LinkSpec::TcpServer(hp) => {
                let addr = resolve(spec, hp)?;
                let listener = TcpListener::bind(addr)
                    .map_err(io_err(format!("MAVLink: cannot listen on TCP {addr}")))?;
                listener
                    .set_nonblocking(true)
                    .map_err(io_err(format!("MAVLink {spec}: non-blocking accept")))?;
                let local = listener
                    .local_addr()
                    .map_err(io_err(format!("MAVLink {spec}: local address")))?;
                let _ = writeln!(log, "vfrcas serve: MAVLink listening on TCP {local}");
                let name: Arc<str> = Arc::from(format!("tcpin:{local}"));
                let conns: Conns = Arc::default();
                let idx = feed_idx(format!("MAVLink tcpin:{local}"));
                threads.push(spawn_tcp_server(
                    listener,
                    i,
                    name.clone(),
                    conns.clone(),
                    idx,
                    ctx,
                ));
                Open {
                    sender: Sender::Stream(conns),
                }
            }
            LinkSpec::Serial { path, baud } => {
                let file = open_serial(path, *baud)?;
                let writer = file
                    .try_clone()
                    .map_err(io_err(format!("MAVLink: cannot open {path}")))?;
                let _ = writeln!(log, "vfrcas serve: MAVLink on serial {path} at {baud} baud");
                let name: Arc<str> = Arc::from(spec.to_string());
                let conns: Conns = Arc::new(Mutex::new(vec![(None, Writer::Serial(writer))]));
                let idx = feed_idx(format!("MAVLink {spec}"));
                threads.push(spawn_serial(
                    file,
                    (path.clone(), *baud),
                    i,
                    name.clone(),
                    conns.clone(),
                    idx,
                    ctx,
                ));
                Open {
                    sender: Sender::Stream(conns),
                }
            }
        };
        links.links.push(open);
    }
    Ok(links)
}

//! The feeds: the MAVLink UDP socket's reader and the SBS-1 and Beast TCP clients, each on
//! its own thread, sending what they decode to the service's loop as [`Event`]s.

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver, SyncSender};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use vfrcas_formats::feed::Update;
use vfrcas_formats::mavlink::{self, GlobalPosition, Message};
use vfrcas_formats::sbs;

use crate::serve::config::{ServeConfig, ServeError};

/// A decoder of one TCP feed's byte stream.
pub trait FeedDecoder: Send {
    /// Decodes `bytes` received at `t_s` (service time, s).
    fn push(&mut self, bytes: &[u8], t_s: f64) -> Vec<Update>;
    /// Its counters, for the operator.
    fn counters(&self) -> String;
    /// The last thing it could not use, and why.
    fn last_error(&self) -> Option<String>;
}

impl FeedDecoder for sbs::Reader {
    fn push(&mut self, bytes: &[u8], _t_s: f64) -> Vec<Update> {
        sbs::Reader::push(self, bytes)
    }
    fn counters(&self) -> String {
        let s = self.stats;
        format!(
            "{} lines, {} messages, {} bad, {} overlong",
            s.lines, s.messages, s.bad_lines, s.overlong_lines
        )
    }
    fn last_error(&self) -> Option<String> {
        self.last_error.as_ref().map(|e| e.to_string())
    }
}

/// The Beast feed: frames out of the byte stream, then ADS-B out of the frames.
#[derive(Default)]
pub struct BeastFeed {
    framer: vfrcas_formats::beast::BeastFramer,
    adsb: vfrcas_formats::modes::AdsbDecoder,
    last_error: Option<String>,
}

impl FeedDecoder for BeastFeed {
    fn push(&mut self, bytes: &[u8], t_s: f64) -> Vec<Update> {
        let mut out = Vec::new();
        // Bounded: the framer is drained after every chunk of one frame's length or less.
        for chunk in bytes.chunks(64) {
            self.framer.push(chunk);
            while let Some(f) = self.framer.next_frame() {
                match self.adsb.decode(f.data(), t_s) {
                    Ok(Some(u)) => out.push(u),
                    Ok(None) => {}
                    Err(e) => self.last_error = Some(e.to_string()),
                }
            }
        }
        out
    }
    fn counters(&self) -> String {
        let (f, m) = (self.framer.stats(), self.adsb.stats());
        format!(
            "{} frames, {} bytes discarded, {} truncated; {} ADS-B, {} bad CRC, {} positions, {} velocities, {} unsupported",
            f.frames,
            f.bytes_discarded,
            f.truncated,
            m.adsb,
            m.bad_crc,
            m.positions_global + m.positions_local,
            m.velocity_ground,
            m.unsupported_type_code + m.unsupported_velocity_subtype + m.unsupported_df18
        )
    }
    fn last_error(&self) -> Option<String> {
        self.last_error.clone()
    }
}

pub(super) enum Event {
    /// A GLOBAL_POSITION_INT, the peer it came from and the sender's system id.
    Own(GlobalPosition, SocketAddr, u8),
    /// Traffic reports, each with the age it had when it was received, s.
    Traffic(Vec<(Update, f64)>),
    Peer(SocketAddr),
    /// A frame of the autopilot's state (HEARTBEAT, GPS_RAW_INT, ATTITUDE, VFR_HUD,
    /// COMMAND_ACK, and GLOBAL_POSITION_INT for its heading), from whichever system sent it.
    Autopilot(Box<mavlink::Frame>),
    Log(String),
    Counters(usize, String),
}

/// The messages that say what state the autopilot is in (see [`Event::Autopilot`]).
pub(super) fn is_autopilot_state(m: &Message) -> bool {
    matches!(
        m,
        Message::Heartbeat { .. }
            | Message::GpsRaw(_)
            | Message::Attitude(_)
            | Message::VfrHud(_)
            | Message::CommandAck(_)
            | Message::GlobalPosition(_)
    )
}

fn spawn_mavlink(
    sock: UdpSocket,
    idx: usize,
    tx: SyncSender<Event>,
    halt: Arc<AtomicBool>,
    accept_simulated: bool,
) -> JoinHandle<()> {
    std::thread::spawn(move || {
        let _ = sock.set_read_timeout(Some(Duration::from_millis(50)));
        let mut parser = mavlink::Parser::new();
        let mut buf = [0u8; 2048];
        let mut last_counters = Instant::now();
        let mut simulated_ignored = 0u64;
        while !halt.load(Ordering::Relaxed) {
            let Ok((n, from)) = sock.recv_from(&mut buf) else {
                continue;
            };
            let mut traffic = Vec::new();
            let mut peer = false;
            for f in parser.push_datagram(&buf[..n]) {
                if is_autopilot_state(&f.message)
                    && tx.send(Event::Autopilot(Box::new(f.clone()))).is_err()
                {
                    return;
                }
                match f.message {
                    Message::GlobalPosition(g) => {
                        if tx.send(Event::Own(g, from, f.system_id)).is_err() {
                            return;
                        }
                    }
                    Message::AdsbVehicle(a) if a.simulated && !accept_simulated => {
                        peer = true;
                        simulated_ignored += 1;
                        if simulated_ignored == 1 {
                            let _ = tx.send(Event::Log(format!(
                                "MAVLink: ADSB_VEHICLE {} is flagged SIMULATED: ignored (--simulated-traffic to take it as traffic)",
                                vfrcas_formats::feed::icao_id(a.update.icao)
                            )));
                        }
                    }
                    Message::AdsbVehicle(a) => {
                        peer = true;
                        // Heard `tslc` seconds before it was sent on.
                        traffic.push((a.update, f64::from(a.tslc_s)))
                    }
                    _ => peer = true,
                }
            }
            if peer && tx.send(Event::Peer(from)).is_err() {
                return;
            }
            if !traffic.is_empty() && tx.send(Event::Traffic(traffic)).is_err() {
                return;
            }
            if last_counters.elapsed() > Duration::from_millis(500) {
                last_counters = Instant::now();
                let s = parser.stats;
                let c = format!(
                    "{} frames, {} bad checksum, {} bad payload, {} other messages, {} garbage bytes, {} simulated traffic reports ignored",
                    s.frames, s.bad_checksum, s.bad_payload, s.other_messages, s.garbage_bytes, simulated_ignored
                );
                if tx.send(Event::Counters(idx, c)).is_err() {
                    return;
                }
            }
        }
    })
}

fn spawn_tcp(
    addr: String,
    kind: &'static str,
    mut decoder: Box<dyn FeedDecoder>,
    idx: usize,
    tx: SyncSender<Event>,
    start: Instant,
    halt: Arc<AtomicBool>,
) -> JoinHandle<()> {
    std::thread::spawn(move || {
        let t = || start.elapsed().as_secs_f64();
        let mut backoff = Duration::from_millis(250);
        let mut last_error: Option<String> = None;
        while !halt.load(Ordering::Relaxed) {
            let stream = resolve(&addr).and_then(|a| {
                TcpStream::connect_timeout(&a, Duration::from_secs(2))
                    .map_err(|e| format!("cannot connect: {e}"))
            });
            let mut stream = match stream {
                Ok(s) => s,
                Err(e) => {
                    if last_error.as_ref() != Some(&e) {
                        let _ = tx.send(Event::Log(format!("{kind} {addr}: {e}; retrying")));
                        last_error = Some(e);
                    }
                    sleep_unless(&halt, backoff);
                    backoff = (backoff * 2).min(Duration::from_secs(5));
                    continue;
                }
            };
            last_error = None;
            backoff = Duration::from_millis(250);
            let _ = tx.send(Event::Log(format!("{kind} {addr}: connected")));
            let _ = stream.set_read_timeout(Some(Duration::from_millis(100)));
            let mut buf = [0u8; 8192];
            let mut silent_since = Instant::now();
            let mut said_silent = false;
            let mut last_counters = Instant::now();
            let mut last_feed_error: Option<String> = None;
            let why = loop {
                if halt.load(Ordering::Relaxed) {
                    return;
                }
                match stream.read(&mut buf) {
                    Ok(0) => break "closed by the receiver".to_string(),
                    Ok(n) => {
                        silent_since = Instant::now();
                        if said_silent {
                            said_silent = false;
                            let _ = tx.send(Event::Log(format!("{kind} {addr}: data again")));
                        }
                        let updates: Vec<(Update, f64)> = decoder
                            .push(&buf[..n], t())
                            .into_iter()
                            .map(|u| (u, 0.0))
                            .collect();
                        if !updates.is_empty() && tx.send(Event::Traffic(updates)).is_err() {
                            return;
                        }
                    }
                    Err(e)
                        if matches!(
                            e.kind(),
                            std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                        ) => {}
                    Err(e) => break format!("read error: {e}"),
                }
                if !said_silent && silent_since.elapsed() > Duration::from_secs(5) {
                    said_silent = true;
                    let _ = tx.send(Event::Log(format!("{kind} {addr}: no data for 5 s")));
                }
                if last_counters.elapsed() > Duration::from_millis(500) {
                    last_counters = Instant::now();
                    let _ = tx.send(Event::Counters(idx, decoder.counters()));
                    let e = decoder.last_error();
                    if e.is_some() && e != last_feed_error {
                        let _ = tx.send(Event::Log(format!(
                            "{kind} {addr}: dropped: {}",
                            e.clone().unwrap_or_default()
                        )));
                        last_feed_error = e;
                    }
                }
            };
            let _ = tx.send(Event::Counters(idx, decoder.counters()));
            let _ = tx.send(Event::Log(format!("{kind} {addr}: {why}; reconnecting")));
            sleep_unless(&halt, backoff);
        }
    })
}

fn resolve(addr: &str) -> Result<SocketAddr, String> {
    use std::net::ToSocketAddrs;
    addr.to_socket_addrs()
        .map_err(|e| format!("cannot resolve: {e}"))?
        .next()
        .ok_or_else(|| "cannot resolve: no address".to_string())
}

fn sleep_unless(halt: &AtomicBool, d: Duration) {
    let end = Instant::now() + d;
    while Instant::now() < end && !halt.load(Ordering::Relaxed) {
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// The feeds, started: the MAVLink socket (the service sends from it too), the channel their
/// threads send on, and the names and last counters of each, for the operator.
pub(super) struct Feeds {
    pub(super) udp: Option<UdpSocket>,
    pub(super) rx: Receiver<Event>,
    /// Set to stop the threads.
    pub(super) halt: Arc<AtomicBool>,
    pub(super) threads: Vec<JoinHandle<()>>,
    pub(super) names: Vec<String>,
    pub(super) counters: Vec<String>,
}

/// Opens the MAVLink socket and starts a thread per feed; `start` is the service's clock.
pub(super) fn start(
    cfg: &ServeConfig,
    start: Instant,
    log: &mut dyn Write,
) -> Result<Feeds, ServeError> {
    let (tx, rx) = mpsc::sync_channel::<Event>(4096);
    let halt = Arc::new(AtomicBool::new(false));
    let mut threads: Vec<JoinHandle<()>> = Vec::new();
    let mut feed_names: Vec<String> = Vec::new();
    let mut feed_counters: Vec<String> = Vec::new();

    let udp = match cfg.mavlink_listen {
        Some(addr) => {
            let sock = UdpSocket::bind(addr).map_err(|source| ServeError::Io {
                what: format!("MAVLink: cannot listen on UDP {addr}"),
                source,
            })?;
            let local = sock.local_addr().map_err(|source| ServeError::Io {
                what: "MAVLink: local address".into(),
                source,
            })?;
            let _ = writeln!(log, "vfrcas serve: MAVLink listening on UDP {local}");
            let reader = sock.try_clone().map_err(|source| ServeError::Io {
                what: "MAVLink: socket clone".into(),
                source,
            })?;
            feed_names.push(format!("MAVLink UDP {local}"));
            feed_counters.push(String::new());
            let idx = feed_names.len() - 1;
            threads.push(spawn_mavlink(
                reader,
                idx,
                tx.clone(),
                halt.clone(),
                cfg.accept_simulated_traffic,
            ));
            Some(sock)
        }
        None => None,
    };
    let tcp_feeds = cfg
        .sbs
        .iter()
        .map(|a| {
            (
                a,
                "SBS-1",
                Box::new(sbs::Reader::new()) as Box<dyn FeedDecoder>,
            )
        })
        .chain(cfg.beast.iter().map(|a| {
            (
                a,
                "Beast",
                Box::new(BeastFeed::default()) as Box<dyn FeedDecoder>,
            )
        }));
    for (addr, kind, decoder) in tcp_feeds {
        feed_names.push(format!("{kind} {addr}"));
        feed_counters.push(String::new());
        let idx = feed_names.len() - 1;
        threads.push(spawn_tcp(
            addr.clone(),
            kind,
            decoder,
            idx,
            tx.clone(),
            start,
            halt.clone(),
        ));
    }
    drop(tx);

    Ok(Feeds {
        udp,
        rx,
        halt,
        threads,
        names: feed_names,
        counters: feed_counters,
    })
}

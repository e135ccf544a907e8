//! The links' reader threads: a UDP socket's, a TCP client's (reconnecting), a TCP server's
//! (a thread per client), a serial device's (reopened when it fails); each decodes what it
//! reads into [`Event`]s, and counts it for the operator.

use std::fs::File;
use std::io::Read;
use std::net::{TcpListener, TcpStream, ToSocketAddrs, UdpSocket};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::SyncSender;
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use vfrcas_formats::mavlink::{Frame, MavlinkStats, Message, Parser, SigningKey, Version};

use super::serial::{open_serial, SerialReader};
use super::{Conns, Ctx, Event, Peer, Writer};
use crate::serve::config::ServeError;

pub(super) fn parser(key: &Option<SigningKey>) -> Parser {
    match key {
        Some(k) => Parser::with_signing(k.clone()),
        None => Parser::new(),
    }
}

/// The messages that say what state the autopilot is in (see [`Event::Autopilot`]).
pub(crate) fn is_autopilot_state(m: &Message) -> bool {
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

/// Sends the events of the frames a peer sent; false when the service has stopped listening.
fn deliver(frames: Vec<Frame>, peer: &Peer, tx: &SyncSender<Event>, tally: &Tally) -> bool {
    let mut traffic = Vec::new();
    let mut heard = false;
    let mut peer = peer.clone();
    for f in frames {
        peer.version = f.version;
        if is_autopilot_state(&f.message) && tx.send(Event::Autopilot(Box::new(f.clone()))).is_err()
        {
            return false;
        }
        match f.message {
            Message::GlobalPosition(g) => {
                if tx.send(Event::Own(g, peer.clone(), f.system_id)).is_err() {
                    return false;
                }
            }
            Message::AdsbVehicle(a) if a.simulated && !tally.accept_simulated => {
                heard = true;
                if tally.simulated.fetch_add(1, Ordering::Relaxed) == 0 {
                    let _ = tx.send(Event::Log(format!(
                        "MAVLink: ADSB_VEHICLE {} is flagged SIMULATED: ignored (--simulated-traffic to take it as traffic)",
                        vfrcas_formats::feed::icao_id(a.update.icao)
                    )));
                }
            }
            Message::AdsbVehicle(a) => {
                heard = true;
                // Heard `tslc` seconds before it was sent on.
                traffic.push((a.update, f64::from(a.tslc_s)))
            }
            _ => heard = true,
        }
    }
    if heard && tx.send(Event::Peer(peer.clone())).is_err() {
        return false;
    }
    traffic.is_empty() || tx.send(Event::Traffic(traffic)).is_ok()
}

/// The counters of a link, summed over its connections.
#[derive(Clone, Default)]
pub(super) struct Tally {
    total: Arc<Mutex<MavlinkStats>>,
    last: MavlinkStats,
    told: Option<Instant>,
    /// Signing counters are told (a key is set).
    signing: bool,
    /// ADSB_VEHICLE flagged SIMULATED is traffic (`--simulated-traffic`).
    accept_simulated: bool,
    /// ADSB_VEHICLE reports ignored as SIMULATED.
    simulated: Arc<AtomicU64>,
}

impl Tally {
    pub(super) fn new(signing: bool, accept_simulated: bool) -> Tally {
        Tally {
            signing,
            accept_simulated,
            ..Tally::default()
        }
    }

    /// Adds what `parser` counted since the last call, and tells the loop every 0.5 s.
    fn sync(&mut self, parser: &Parser, idx: usize, tx: &SyncSender<Event>, extra: &str) {
        let now = parser.stats;
        let l = self.last;
        self.last = now;
        let due = self
            .told
            .is_none_or(|t| t.elapsed() > Duration::from_millis(500));
        let Ok(mut t) = self.total.lock() else { return };
        // Saturating: a parser's counters only grow, and `reset` starts each new one at 0.
        let add = |a: &mut u64, n: u64, o: u64| *a += n.saturating_sub(o);
        add(&mut t.frames, now.frames, l.frames);
        add(&mut t.bad_checksum, now.bad_checksum, l.bad_checksum);
        add(&mut t.bad_payload, now.bad_payload, l.bad_payload);
        add(&mut t.other_messages, now.other_messages, l.other_messages);
        add(&mut t.garbage_bytes, now.garbage_bytes, l.garbage_bytes);
        add(
            &mut t.unsupported_incompat,
            now.unsupported_incompat,
            l.unsupported_incompat,
        );
        add(&mut t.bad_signature, now.bad_signature, l.bad_signature);
        add(
            &mut t.unsigned_refused,
            now.unsigned_refused,
            l.unsigned_refused,
        );
        add(&mut t.replayed, now.replayed, l.replayed);
        if !due {
            return;
        }
        let mut line = format!(
            "{}{} frames, {} bad checksum, {} bad payload, {} other messages, {} garbage bytes",
            extra, t.frames, t.bad_checksum, t.bad_payload, t.other_messages, t.garbage_bytes
        );
        line += &format!(
            ", {} simulated traffic reports ignored",
            self.simulated.load(Ordering::Relaxed)
        );
        if t.unsupported_incompat > 0 {
            line += &format!(", {} unsupported incompat flags", t.unsupported_incompat);
        }
        if self.signing {
            line += &format!(
                ", {} unsigned refused, {} bad signatures, {} replayed",
                t.unsigned_refused, t.bad_signature, t.replayed
            );
        }
        drop(t);
        self.told = Some(Instant::now());
        let _ = tx.send(Event::Counters(idx, line));
    }

    /// A new parser's counters start at 0.
    fn reset(&mut self) {
        self.last = MavlinkStats::default();
    }

    /// A tally for another connection of the same link.
    fn fork(&self) -> Tally {
        Tally {
            total: self.total.clone(),
            last: MavlinkStats::default(),
            told: None,
            signing: self.signing,
            accept_simulated: self.accept_simulated,
            simulated: self.simulated.clone(),
        }
    }
}

pub(super) fn spawn_udp(
    sock: UdpSocket,
    link: usize,
    name: Arc<str>,
    idx: usize,
    ctx: &Ctx,
) -> JoinHandle<()> {
    let (tx, halt, key) = (ctx.tx.clone(), ctx.halt.clone(), ctx.key.clone());
    let accept_simulated = ctx.accept_simulated;
    std::thread::spawn(move || {
        let _ = sock.set_read_timeout(Some(Duration::from_millis(50)));
        let mut parser = parser(&key);
        let mut tally = Tally::new(key.is_some(), accept_simulated);
        let mut buf = [0u8; 2048];
        while !halt.load(Ordering::Relaxed) {
            if let Ok((n, from)) = sock.recv_from(&mut buf) {
                let peer = Peer {
                    link,
                    addr: Some(from),
                    name: name.clone(),
                    version: Version::V2,
                };
                if !deliver(parser.push_datagram(&buf[..n]), &peer, &tx, &tally) {
                    return;
                }
            }
            tally.sync(&parser, idx, &tx, "");
        }
    })
}

/// Reads one stream connection until it closes, fails or the service stops; returns why it
/// ended (`None`: the service stopped).
#[allow(clippy::too_many_arguments)]
fn read_stream(
    mut parser: Parser,
    r: &mut dyn Read,
    peer: &Peer,
    tally: &mut Tally,
    idx: usize,
    tx: &SyncSender<Event>,
    halt: &AtomicBool,
    extra: &dyn Fn() -> String,
) -> Option<String> {
    let mut buf = [0u8; 4096];
    tally.reset();
    loop {
        if halt.load(Ordering::Relaxed) {
            return None;
        }
        match r.read(&mut buf) {
            Ok(0) => return Some("closed by the peer".into()),
            Ok(n) => {
                if !deliver(parser.push(&buf[..n]), peer, tx, tally) {
                    return None;
                }
            }
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock
                        | std::io::ErrorKind::TimedOut
                        | std::io::ErrorKind::Interrupted
                ) => {}
            Err(e) => return Some(format!("read error: {e}")),
        }
        tally.sync(&parser, idx, tx, &extra());
    }
}

/// Sleeps for `d`, or until `halt` is set (checked every 20 ms): the feed threads' back-off.
pub(in crate::serve) fn sleep_unless(halt: &AtomicBool, d: Duration) {
    let end = Instant::now() + d;
    while Instant::now() < end && !halt.load(Ordering::Relaxed) {
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// The first address of `host:port`, or why there is none, for a feed thread's log.
pub(in crate::serve) fn resolve_host(hp: &str) -> Result<std::net::SocketAddr, String> {
    hp.to_socket_addrs()
        .map_err(|e| format!("cannot resolve: {e}"))?
        .next()
        .ok_or_else(|| "cannot resolve: no address".to_string())
}

/// A stream peer's socket for writing: a write that cannot finish in this long drops the
/// connection rather than hold up the service's cycle.
fn tcp_writer(s: &TcpStream) -> Option<Writer> {
    let w = s.try_clone().ok()?;
    let _ = w.set_write_timeout(Some(Duration::from_millis(100)));
    let _ = w.set_nodelay(true);
    Some(Writer::Tcp(w))
}

pub(super) fn spawn_tcp_client(
    hp: String,
    link: usize,
    name: Arc<str>,
    conns: Conns,
    idx: usize,
    ctx: &Ctx,
) -> JoinHandle<()> {
    let (tx, halt, key) = (ctx.tx.clone(), ctx.halt.clone(), ctx.key.clone());
    let accept_simulated = ctx.accept_simulated;
    std::thread::spawn(move || {
        let mut backoff = Duration::from_millis(250);
        let mut last_error: Option<String> = None;
        let mut tally = Tally::new(key.is_some(), accept_simulated);
        while !halt.load(Ordering::Relaxed) {
            let stream = resolve_host(&hp).and_then(|a| {
                TcpStream::connect_timeout(&a, Duration::from_secs(2))
                    .map_err(|e| format!("cannot connect: {e}"))
                    .map(|s| (s, a))
            });
            let (mut stream, addr) = match stream {
                Ok(s) => s,
                Err(e) => {
                    if last_error.as_ref() != Some(&e) {
                        let _ = tx.send(Event::Log(format!("MAVLink {name}: {e}; retrying")));
                        last_error = Some(e);
                    }
                    sleep_unless(&halt, backoff);
                    backoff = (backoff * 2).min(Duration::from_secs(5));
                    continue;
                }
            };
            last_error = None;
            backoff = Duration::from_millis(250);
            let _ = stream.set_read_timeout(Some(Duration::from_millis(100)));
            if let (Some(w), Ok(mut c)) = (tcp_writer(&stream), conns.lock()) {
                c.clear();
                c.push((Some(addr), w));
            }
            let _ = tx.send(Event::Log(format!("MAVLink {name}: connected to {addr}")));
            let peer = Peer {
                link,
                addr: Some(addr),
                name: name.clone(),
                version: Version::V2,
            };
            let why = read_stream(
                parser(&key),
                &mut stream,
                &peer,
                &mut tally,
                idx,
                &tx,
                &halt,
                &String::new,
            );
            if let Ok(mut c) = conns.lock() {
                c.clear();
            }
            let Some(why) = why else { return };
            let _ = tx.send(Event::Log(format!("MAVLink {name}: {why}; reconnecting")));
            sleep_unless(&halt, backoff);
        }
    })
}

pub(super) fn spawn_tcp_server(
    listener: TcpListener,
    link: usize,
    name: Arc<str>,
    conns: Conns,
    idx: usize,
    ctx: &Ctx,
) -> JoinHandle<()> {
    let (tx, halt, key) = (ctx.tx.clone(), ctx.halt.clone(), ctx.key.clone());
    let accept_simulated = ctx.accept_simulated;
    std::thread::spawn(move || {
        let tally = Tally::new(key.is_some(), accept_simulated);
        let mut clients: Vec<JoinHandle<()>> = Vec::new();
        while !halt.load(Ordering::Relaxed) {
            clients.retain(|c| !c.is_finished());
            let (stream, addr) = match listener.accept() {
                Ok(s) => s,
                Err(_) => {
                    std::thread::sleep(Duration::from_millis(50));
                    continue;
                }
            };
            if clients.len() >= crate::serve::MAX_PEERS {
                let _ = tx.send(Event::Log(format!(
                    "MAVLink {name}: client {addr} refused: {} connected already",
                    clients.len()
                )));
                continue;
            }
            let _ = stream.set_nonblocking(false);
            let _ = stream.set_read_timeout(Some(Duration::from_millis(100)));
            let Some(w) = tcp_writer(&stream) else {
                continue;
            };
            if let Ok(mut c) = conns.lock() {
                c.push((Some(addr), w));
            }
            let _ = tx.send(Event::Log(format!(
                "MAVLink {name}: client {addr} connected"
            )));
            let peer = Peer {
                link,
                addr: Some(addr),
                name: name.clone(),
                version: Version::V2,
            };
            let (tx, halt, conns, mut tally, name, key) = (
                tx.clone(),
                halt.clone(),
                conns.clone(),
                tally.fork(),
                name.clone(),
                key.clone(),
            );
            let count = conns.clone();
            clients.push(std::thread::spawn(move || {
                let mut stream = stream;
                let extra = || {
                    let n = count.lock().map(|c| c.len()).unwrap_or(0);
                    format!("{n} clients, ")
                };
                let why = read_stream(
                    parser(&key),
                    &mut stream,
                    &peer,
                    &mut tally,
                    idx,
                    &tx,
                    &halt,
                    &extra,
                );
                if let Ok(mut c) = conns.lock() {
                    c.retain(|(a, _)| *a != Some(addr));
                }
                if let Some(why) = why {
                    let _ = tx.send(Event::Log(format!("MAVLink {name}: client {addr} {why}")));
                }
            }));
        }
        for c in clients {
            let _ = c.join();
        }
    })
}

/// Reads a serial device; when it fails (unplugged, hung up) it is reopened every second,
/// as a TCP client reconnects, and the sender writes to the new one.
pub(super) fn spawn_serial(
    file: File,
    (path, baud): (String, u32),
    link: usize,
    name: Arc<str>,
    conns: Conns,
    idx: usize,
    ctx: &Ctx,
) -> JoinHandle<()> {
    let (tx, halt, key) = (ctx.tx.clone(), ctx.halt.clone(), ctx.key.clone());
    let accept_simulated = ctx.accept_simulated;
    std::thread::spawn(move || {
        let peer = Peer {
            link,
            addr: None,
            name: name.clone(),
            version: Version::V2,
        };
        let mut tally = Tally::new(key.is_some(), accept_simulated);
        let mut file = file;
        loop {
            let mut r = SerialReader(file);
            let Some(why) = read_stream(
                parser(&key),
                &mut r,
                &peer,
                &mut tally,
                idx,
                &tx,
                &halt,
                &String::new,
            ) else {
                return;
            };
            if let Ok(mut c) = conns.lock() {
                c.clear();
            }
            let _ = tx.send(Event::Log(format!("MAVLink {name}: {why}; reopening")));
            let mut last_error: Option<String> = None;
            file = loop {
                sleep_unless(&halt, Duration::from_secs(1));
                if halt.load(Ordering::Relaxed) {
                    return;
                }
                let opened = open_serial(&path, baud).and_then(|f| {
                    let w = f.try_clone().map_err(|cause| ServeError::Io {
                        what: format!("MAVLink: cannot open {path}"),
                        cause,
                    })?;
                    Ok((f, w))
                });
                match opened {
                    Ok((f, w)) => {
                        if let Ok(mut c) = conns.lock() {
                            c.push((None, Writer::Serial(w)));
                        }
                        let _ = tx.send(Event::Log(format!("MAVLink {name}: reopened")));
                        break f;
                    }
                    Err(e) => {
                        let e = e.to_string();
                        if last_error.as_ref() != Some(&e) {
                            let _ = tx.send(Event::Log(format!("{e}; retrying")));
                            last_error = Some(e);
                        }
                    }
                }
            };
        }
    })
}

//! The feeds: the MAVLink links' readers ([`super::link`]), the SBS-1 and Beast TCP clients
//! and the aircraft.json pollers, each on its own thread, sending what they decode to the
//! service's loop as [`Event`]s.

use std::io::{Read, Write};
use std::net::TcpStream;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver, SyncSender};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use vfrcas_formats::aircraft_json;
use vfrcas_formats::feed::Update;
use vfrcas_formats::sbs;

pub(super) use super::link::Event;
use super::link::{self, Links};
use crate::serve::config::{ServeConfig, ServeError};
use crate::serve::http;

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
            let stream = link::resolve_host(&addr).and_then(|a| {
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
                    link::sleep_unless(&halt, backoff);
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
            link::sleep_unless(&halt, backoff);
        }
    })
}

/// Where an aircraft.json poller reads.
enum JsonSource {
    Http(http::Url),
    File(std::path::PathBuf),
}

impl JsonSource {
    fn parse(s: &str) -> Result<JsonSource, ServeError> {
        let lower = s.trim().to_ascii_lowercase();
        if lower.starts_with("http://") || lower.starts_with("https://") || lower.contains("://") {
            http::Url::parse(s)
                .map(JsonSource::Http)
                .map_err(|e| ServeError::Config(format!("--aircraft-json {e}")))
        } else if s.trim().is_empty() {
            Err(ServeError::Config("--aircraft-json: empty".into()))
        } else {
            Ok(JsonSource::File(s.trim().into()))
        }
    }
}

/// The wall clock, s since the epoch.
fn wall_s() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs_f64())
        .unwrap_or(0.0)
}

/// Polls one aircraft.json every `every`: each aircraft whose position is newer than the one
/// already taken becomes an update, with its age: `seen_pos`, plus the document's own age by
/// our clock when the two clocks agree (within 30 s).
fn spawn_aircraft_json(
    name: String,
    source: JsonSource,
    every: Duration,
    idx: usize,
    tx: SyncSender<Event>,
    halt: Arc<AtomicBool>,
) -> JoinHandle<()> {
    std::thread::spawn(move || {
        let mut fresh = aircraft_json::Fresh::new();
        let mut last_error: Option<String> = None;
        let mut last_bad: Option<String> = None;
        let mut said_clock = false;
        let mut stamp: Option<(std::time::SystemTime, u64)> = None;
        let (mut polls, mut failed, mut seen, mut taken, mut bad) = (0u64, 0u64, 0u64, 0u64, 0u64);
        let timeout = every.max(Duration::from_secs(2));
        while !halt.load(Ordering::Relaxed) {
            let began = Instant::now();
            let body = match &source {
                JsonSource::Http(u) => Some(http::get(u, timeout)),
                JsonSource::File(p) => {
                    // Re-read only when it changed (readsb replaces it at every write).
                    let now = std::fs::metadata(p)
                        .and_then(|m| Ok((m.modified()?, m.len())))
                        .map_err(|e| format!("cannot read: {e}"));
                    match now {
                        Ok(s) if Some(s) == stamp => None,
                        Ok(s) => {
                            stamp = Some(s);
                            Some(std::fs::read(p).map_err(|e| format!("cannot read: {e}")))
                        }
                        Err(e) => Some(Err(e)),
                    }
                }
            };
            if let Some(body) = body {
                polls += 1;
                let snap = body.and_then(|b| aircraft_json::parse(&b).map_err(|e| e.to_string()));
                match snap {
                    Err(e) => {
                        failed += 1;
                        if source_is_file(&source) {
                            // A half-written file is read again at the next change.
                            stamp = None;
                        }
                        if last_error.as_ref() != Some(&e) {
                            let _ = tx.send(Event::Log(format!("{name}: {e}; retrying")));
                            last_error = Some(e);
                        }
                    }
                    Ok(snap) => {
                        if last_error.take().is_some() || polls == 1 {
                            let _ = tx.send(Event::Log(format!(
                                "{name}: read, {} aircraft",
                                snap.aircraft.len() + snap.bad.len()
                            )));
                        }
                        let lag = wall_s() - snap.now_s;
                        let lag = if (-1.0..=30.0).contains(&lag) {
                            lag.max(0.0)
                        } else {
                            if !said_clock {
                                said_clock = true;
                                let _ = tx.send(Event::Log(format!(
                                    "{name}: its clock ('now') is {lag:.1} s behind ours: ages are taken from seen_pos alone"
                                )));
                            }
                            0.0
                        };
                        seen += (snap.aircraft.len() + snap.bad.len()) as u64;
                        bad += snap.bad.len() as u64;
                        if let Some(e) = snap.bad.first().map(|e| e.to_string()) {
                            if last_bad.as_ref() != Some(&e) {
                                let _ = tx.send(Event::Log(format!("{name}: dropped: {e}")));
                                last_bad = Some(e);
                            }
                        }
                        let updates: Vec<(Update, f64)> = snap
                            .aircraft
                            .into_iter()
                            .filter(|a| fresh.take(a))
                            .map(|a| {
                                let age = snap.now_s - a.position_time_s.unwrap_or(snap.now_s);
                                (a.update, age.max(0.0) + lag)
                            })
                            .collect();
                        taken += updates.len() as u64;
                        if !updates.is_empty() && tx.send(Event::Traffic(updates)).is_err() {
                            return;
                        }
                    }
                }
                let c = format!(
                    "{polls} polls, {failed} failed, {seen} aircraft, {taken} new positions, {bad} bad"
                );
                if tx.send(Event::Counters(idx, c)).is_err() {
                    return;
                }
            }
            let wait = match source {
                // A file is checked for a change more often than it is written.
                JsonSource::File(_) => (every / 4).max(Duration::from_millis(50)),
                JsonSource::Http(_) => every,
            };
            link::sleep_unless(&halt, wait.saturating_sub(began.elapsed()));
        }
    })
}

fn source_is_file(s: &JsonSource) -> bool {
    matches!(s, JsonSource::File(_))
}

/// The feeds, started: the MAVLink links (the service sends on them too), the channel their
/// threads send on, and the names and last counters of each, for the operator.
pub(super) struct Feeds {
    pub(super) links: Links,
    pub(super) rx: Receiver<Event>,
    /// Set to stop the threads.
    pub(super) halt: Arc<AtomicBool>,
    pub(super) threads: Vec<JoinHandle<()>>,
    pub(super) names: Vec<String>,
    pub(super) counters: Vec<String>,
}

/// Opens the MAVLink links and starts a thread per feed; `start` is the service's clock.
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

    // Checked before anything is opened.
    let json_sources = cfg
        .aircraft_json
        .iter()
        .map(|s| JsonSource::parse(s).map(|j| (s.clone(), j)))
        .collect::<Result<Vec<_>, _>>()?;
    let ctx = link::Ctx {
        tx: tx.clone(),
        halt: halt.clone(),
        key: cfg.mavlink_key.clone(),
        accept_simulated: cfg.accept_simulated_traffic,
    };
    let links = link::open(
        &cfg.mavlink,
        &cfg.mavlink_to,
        cfg.mavlink_link_id,
        &ctx,
        &mut threads,
        &mut |name| {
            feed_names.push(name);
            feed_counters.push(String::new());
            feed_names.len() - 1
        },
        log,
    );
    drop(ctx);
    let links = match links {
        Ok(l) => l,
        Err(e) => {
            // Stop the links already opened.
            halt.store(true, Ordering::SeqCst);
            drop(rx);
            for t in threads {
                let _ = t.join();
            }
            return Err(e);
        }
    };
    for (given, source) in json_sources {
        let name = format!("aircraft.json {given}");
        feed_names.push(name.clone());
        feed_counters.push(String::new());
        let idx = feed_names.len() - 1;
        let every = Duration::from_secs_f64(cfg.aircraft_json_every_s);
        threads.push(spawn_aircraft_json(
            name,
            source,
            every,
            idx,
            tx.clone(),
            halt.clone(),
        ));
    }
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
        links,
        rx,
        halt,
        threads,
        names: feed_names,
        counters: feed_counters,
    })
}

//! `vfrcas serve`: the live service. It listens to the ownship's autopilot and to ADS-B
//! receivers, keeps a track table, runs the DMS at a fixed rate and publishes what it advises.
//!
//! - **Inputs.** MAVLink over UDP (GLOBAL_POSITION_INT is the ownship, ADSB_VEHICLE is
//!   traffic); SBS-1 BaseStation text over TCP (port 30003 of dump1090 / readsb); the Beast
//!   binary feed over TCP (port 30005). Each TCP feed reconnects on its own when it drops.
//! - **Frame.** The local frame of interface.md is centred on the ownship's position of the
//!   cycle (the reference moves with the ownship: the ownship is at `[0, 0, altitude]` and the
//!   traffic at its north, east offsets and its altitude), except while the DMS holds a
//!   manoeuvre, the wait for its return, the return or the capture of the original track:
//!   then the frame stays where it was when the manoeuvre began, because the DMS keeps the
//!   original track in it ([`vfrcas_core::dms::Dms::is_idle`]).
//! - **Outputs.** One `advise` output line (interface.md) per cycle, on standard output or a
//!   file; on MAVLink, to every peer that has sent us a frame and to the `--mavlink-to`
//!   addresses: a HEARTBEAT every second, a STATUSTEXT at every advisory change, a COLLISION
//!   at every change and every second while an advisory lasts, and in guidance mode also a SET_POSITION_TARGET_GLOBAL_INT every cycle while a
//!   manoeuvre is flown (see [`guidance_target`]).
//! - **Operator.** Status lines on standard error: feeds connecting and dropping, tracks
//!   started and gone stale, advisory changes, and a summary every `status_every_s`.

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, RecvTimeoutError, SyncSender};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use serde_json::Value;
use vfrcas_core::dms::{validate_state, DmsConfig, DmsError};
use vfrcas_core::geometry::heading_unit;
use vfrcas_core::traffic::AircraftState;

use crate::geodesy::Geodetic;
use crate::track::{TrackConfig, TrackTable};
use vfrcas_formats::advise::{advised_report, CycleInput, Session};
use vfrcas_formats::feed::{icao_id, Update};
use vfrcas_formats::mavlink::{self, Encoder, GlobalPosition, Message, PositionTarget};
use vfrcas_formats::sbs;

/// What the service publishes on MAVLink.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// STATUSTEXT for a pilot or remote pilot.
    Advisory,
    /// STATUSTEXT and SET_POSITION_TARGET_GLOBAL_INT for an autopilot in guided mode.
    Guidance,
}

/// Service settings.
#[derive(Clone, Debug)]
pub struct ServeConfig {
    /// UDP address to receive MAVLink on (and send from).
    pub mavlink_listen: Option<SocketAddr>,
    /// Extra MAVLink destinations.
    pub mavlink_to: Vec<SocketAddr>,
    /// SBS-1 feeds to connect to, `host:port`.
    pub sbs: Vec<String>,
    /// Beast feeds to connect to, `host:port`.
    pub beast: Vec<String>,
    /// DMS cycles per second.
    pub rate_hz: f64,
    /// What to publish on MAVLink.
    pub mode: Mode,
    /// Track table settings (stale timeout, size, the ownship's ICAO address).
    pub tracks: TrackConfig,
    /// The DMS.
    pub dms: DmsConfig,
    /// Stop after this long, s (none: run until stopped).
    pub duration_s: Option<f64>,
    /// A status summary this often, s.
    pub status_every_s: f64,
    /// Guidance mode: the position target is this far ahead along the commanded heading, s.
    pub guidance_lead_s: f64,
    /// Our MAVLink system id.
    pub system_id: u8,
    /// Our MAVLink component id (MAV_COMP_ID_ONBOARD_COMPUTER by default).
    pub component_id: u8,
    /// The autopilot's system: its GLOBAL_POSITION_INT is the ownship (others are ignored),
    /// and guidance is addressed to it.
    pub target_system: u8,
    /// The autopilot's component.
    pub target_component: u8,
    /// The QNH, hPa: with an autopilot's GNSS altitude and no transponder of the ownship's
    /// to calibrate against, it puts the traffic's pressure altitudes on MSL.
    pub qnh_hpa: Option<f64>,
}

impl Default for ServeConfig {
    fn default() -> Self {
        Self {
            mavlink_listen: None,
            mavlink_to: Vec::new(),
            sbs: Vec::new(),
            beast: Vec::new(),
            rate_hz: 5.0,
            mode: Mode::Advisory,
            tracks: TrackConfig::default(),
            dms: DmsConfig::default(),
            duration_s: None,
            status_every_s: 10.0,
            guidance_lead_s: 10.0,
            system_id: 1,
            component_id: 191,
            target_system: 1,
            target_component: 1,
            qnh_hpa: None,
        }
    }
}

/// Why the service could not start or go on.
#[derive(Debug, thiserror::Error)]
pub enum ServeError {
    /// The settings are wrong.
    #[error("{0}")]
    Config(String),
    /// The DMS configuration is wrong.
    #[error(transparent)]
    Dms(#[from] DmsError),
    /// A socket could not be opened.
    #[error("{what}: {source}")]
    Io {
        /// Which socket, and what was done.
        what: String,
        /// The error.
        source: std::io::Error,
    },
}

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

enum Event {
    /// A GLOBAL_POSITION_INT, the peer it came from and the sender's system id.
    Own(GlobalPosition, SocketAddr, u8),
    /// Traffic reports, each with the age it had when it was received, s.
    Traffic(Vec<(Update, f64)>),
    Peer(SocketAddr),
    Log(String),
    Counters(usize, String),
}

/// What a run did, returned when it stops.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Summary {
    /// DMS cycles run.
    pub cycles: u64,
    /// Cycles skipped because there was no fresh ownship position.
    pub cycles_without_ownship: u64,
    /// Advisory changes.
    pub advisory_changes: u64,
    /// Tracks that went stale and were removed.
    pub expired_tracks: u64,
    /// Intruders left out of a cycle because the DMS's input limits reject them.
    pub implausible_intruders: u64,
    /// The most tracks held at once.
    pub max_tracks: usize,
    /// MAVLink frames sent.
    pub mavlink_sent: u64,
}

struct Own {
    pos: GlobalPosition,
    heard_s: f64,
}

/// Runs the service until `stop` is set or `duration_s` has passed, writing the advisory
/// lines to `out` and the operator's status lines to `log`.
pub fn run(
    cfg: &ServeConfig,
    out: &mut dyn Write,
    log: &mut dyn Write,
    stop: &AtomicBool,
) -> Result<Summary, ServeError> {
    if !(cfg.rate_hz.is_finite() && cfg.rate_hz > 0.0 && cfg.rate_hz <= 100.0) {
        return Err(ServeError::Config(format!(
            "rate: {} Hz is not within (0, 100]",
            cfg.rate_hz
        )));
    }
    if !(cfg.tracks.stale_after_s.is_finite() && cfg.tracks.stale_after_s > 0.0) {
        return Err(ServeError::Config(format!(
            "stale timeout: {} s is not a positive number",
            cfg.tracks.stale_after_s
        )));
    }
    if let Some(q) = cfg.qnh_hpa.filter(|q| !(850.0..=1100.0).contains(q)) {
        return Err(ServeError::Config(format!(
            "QNH: {q} hPa is not within [850, 1100]"
        )));
    }
    if cfg.mavlink_listen.is_none() && cfg.sbs.is_empty() && cfg.beast.is_empty() {
        return Err(ServeError::Config(
            "no feed: give --mavlink, --sbs or --beast".into(),
        ));
    }
    if cfg.mavlink_listen.is_none() && cfg.tracks.ownship_icao.is_none() {
        return Err(ServeError::Config(
            "no ownship: without --mavlink the ownship must be a feed track (--ownship-icao)"
                .into(),
        ));
    }
    if !cfg.mavlink_to.is_empty() && cfg.mavlink_listen.is_none() {
        return Err(ServeError::Config(
            "--mavlink-to sends from the --mavlink socket: give --mavlink too".into(),
        ));
    }
    if cfg.mode == Mode::Guidance && cfg.mavlink_listen.is_none() {
        return Err(ServeError::Config(
            "guidance mode sends MAVLink setpoints: give --mavlink".into(),
        ));
    }
    let mut session = Session::new(cfg.dms.clone())?;
    let start = Instant::now();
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
            threads.push(spawn_mavlink(reader, idx, tx.clone(), halt.clone()));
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

    let mut state = Loop::new(cfg, udp);
    let period = 1.0 / cfg.rate_hz;
    let mut next_cycle = period;
    let mut next_status = cfg.status_every_s;
    let mut next_heartbeat = 0.0;
    loop {
        let now = start.elapsed().as_secs_f64();
        if stop.load(Ordering::Relaxed) || cfg.duration_s.is_some_and(|d| now >= d) {
            break;
        }
        if now >= next_heartbeat {
            let hb = state.encoder.heartbeat();
            state.send(&hb);
            next_heartbeat += 1.0;
        }
        if now >= next_cycle {
            // Late cycles are not run twice: the next one is a period after this one.
            next_cycle = (next_cycle + period).max(now + period * 0.5);
            let line = state.cycle(now, &mut session, log);
            if let Some(v) = line {
                // A closed output ends the service quietly, as `advise` does.
                if writeln!(out, "{v}").and_then(|_| out.flush()).is_err() {
                    break;
                }
            }
        }
        if cfg.status_every_s > 0.0 && now >= next_status {
            next_status += cfg.status_every_s;
            state.status(now, &feed_names, &feed_counters, log);
        }
        let wait = (next_cycle.min(next_heartbeat) - start.elapsed().as_secs_f64()).max(0.0);
        match rx.recv_timeout(Duration::from_secs_f64(wait.min(0.05))) {
            Ok(ev) => state.event(start.elapsed().as_secs_f64(), ev, &mut feed_counters, log),
            Err(RecvTimeoutError::Timeout) => {}
            Err(RecvTimeoutError::Disconnected) => {
                std::thread::sleep(Duration::from_secs_f64(wait.min(0.05)))
            }
        }
        // Take what has arrived without waiting, but not so much that a flooding feed could
        // hold the next cycle back.
        for _ in 0..1024 {
            let Ok(ev) = rx.try_recv() else { break };
            state.event(start.elapsed().as_secs_f64(), ev, &mut feed_counters, log);
        }
    }
    halt.store(true, Ordering::SeqCst);
    drop(rx);
    for t in threads {
        let _ = t.join();
    }
    let now = start.elapsed().as_secs_f64();
    state.status(now, &feed_names, &feed_counters, log);
    state.summary.expired_tracks = state.table.stats.expired;
    Ok(state.summary)
}

struct Loop<'a> {
    cfg: &'a ServeConfig,
    table: TrackTable,
    own: Option<Own>,
    own_out_of_order: u64,
    /// GLOBAL_POSITION_INT from other systems than the one served, ignored.
    other_system_positions: u64,
    /// Traffic reports already older than the stale time when they came (ADSB_VEHICLE tslc).
    stale_on_arrival: u64,
    /// MAVLink peers and when each was last heard, s.
    peers: Vec<(SocketAddr, f64)>,
    encoder: Encoder,
    udp: Option<UdpSocket>,
    summary: Summary,
    last_advisory: Option<(String, String)>,
    ownship_fresh: Option<bool>,
    next_collision_s: f64,
    /// The intruder of the advisory in force, so that its end can be reported.
    last_cleared: Option<String>,
    /// The origin of the local frame.
    anchor: Option<Geodetic>,
    /// The last cycle error told to the operator.
    last_cycle_error: Option<String>,
    /// Where the pressure-altitude correction comes from, as last told.
    pressure_source: Option<&'static str>,
}

/// The most MAVLink peers answered at once; a peer not heard for [`PEER_TIMEOUT_S`] is
/// dropped, and when the list is full the one heard longest ago gives way to a new one.
pub const MAX_PEERS: usize = 8;
/// A MAVLink peer not heard for this long is no longer answered, s.
pub const PEER_TIMEOUT_S: f64 = 10.0;

impl<'a> Loop<'a> {
    /// The service's state before its first event.
    fn new(cfg: &'a ServeConfig, udp: Option<UdpSocket>) -> Self {
        Self {
            cfg,
            table: TrackTable::new(cfg.tracks.clone()),
            own: None,
            own_out_of_order: 0,
            other_system_positions: 0,
            stale_on_arrival: 0,
            peers: Vec::new(),
            encoder: Encoder::new(cfg.system_id, cfg.component_id),
            udp,
            summary: Summary::default(),
            last_advisory: None,
            ownship_fresh: None,
            next_collision_s: 0.0,
            last_cleared: None,
            anchor: None,
            last_cycle_error: None,
            pressure_source: None,
        }
    }
}

impl Loop<'_> {
    fn send(&mut self, frame: &[u8]) {
        let Some(sock) = &self.udp else { return };
        for addr in self.peers.iter().map(|p| &p.0).chain(&self.cfg.mavlink_to) {
            if sock.send_to(frame, addr).is_ok() {
                self.summary.mavlink_sent += 1;
            }
        }
    }

    fn event(&mut self, t: f64, ev: Event, counters: &mut [String], log: &mut dyn Write) {
        match ev {
            Event::Own(g, from, system) => {
                self.add_peer(from, t, log);
                // Only the autopilot we serve is the ownship; another vehicle, or a ground
                // station forwarding one, is not.
                if system != self.cfg.target_system {
                    self.other_system_positions += 1;
                    return;
                }
                if let Some(o) = &self.own {
                    let (old, new) = (o.pos.time_boot_ms, g.time_boot_ms);
                    // An autopilot reboot restarts its clock: a jump back of more than 10 s
                    // is taken as one, a smaller step back as a reordered datagram.
                    if new <= old && old - new < 10_000 {
                        self.own_out_of_order += 1;
                        return;
                    }
                }
                self.own = Some(Own { pos: g, heard_s: t });
            }
            Event::Traffic(updates) => {
                for (u, age_s) in &updates {
                    // Stamped when the service takes it (one clock for every feed), less the
                    // age the feed says it already had.
                    if *age_s >= self.cfg.tracks.stale_after_s {
                        self.stale_on_arrival += 1;
                        continue;
                    }
                    if let Ok(true) = self.table.update(u, t - age_s) {
                        let _ = writeln!(
                            log,
                            "vfrcas serve: {t:.1} s: new track {} ({} tracks)",
                            icao_id(u.icao),
                            self.table.len()
                        );
                    }
                }
                self.summary.max_tracks = self.summary.max_tracks.max(self.table.len());
            }
            Event::Peer(from) => self.add_peer(from, t, log),
            Event::Log(line) => {
                let _ = writeln!(log, "vfrcas serve: {t:.1} s: {line}");
            }
            Event::Counters(i, c) => {
                if let Some(slot) = counters.get_mut(i) {
                    *slot = c;
                }
            }
        }
    }

    fn add_peer(&mut self, from: SocketAddr, t: f64, log: &mut dyn Write) {
        self.peers.retain(|p| t - p.1 <= PEER_TIMEOUT_S);
        if let Some(p) = self.peers.iter_mut().find(|p| p.0 == from) {
            p.1 = t;
            return;
        }
        if self.peers.len() >= MAX_PEERS {
            if let Some(k) =
                (0..self.peers.len()).min_by(|&a, &b| self.peers[a].1.total_cmp(&self.peers[b].1))
            {
                self.peers.remove(k);
            }
        }
        self.peers.push((from, t));
        let _ = writeln!(log, "vfrcas serve: MAVLink peer {from}");
    }

    /// The ownship at `t`: the autopilot's GLOBAL_POSITION_INT, or else the feed track of the
    /// ownship's ICAO address; `None` when neither is fresh.
    fn ownship(&self, t: f64) -> Option<(Geodetic, [f64; 3])> {
        let stale = self.cfg.tracks.stale_after_s;
        if let Some(o) = self.own.as_ref().filter(|o| t - o.heard_s <= stale) {
            let dt = t - o.heard_s;
            let v = o.pos.vel_neu_m_s;
            let g = Geodetic {
                lat_deg: o.pos.lat_deg,
                lon_deg: o.pos.lon_deg,
                alt_m: o.pos.alt_msl_m,
            };
            // Moved on to the cycle time, like the traffic.
            let moved = Geodetic::from_local([v[0] * dt, v[1] * dt, g.alt_m + v[2] * dt], g);
            return Some((moved, v));
        }
        let icao = self.cfg.tracks.ownship_icao?;
        let track = self.table.get(icao)?;
        let anchor = track.geodetic()?;
        let s = track.state_at(t, anchor, stale)?;
        let here = Geodetic::from_local(s.pos_m.to_array(), anchor);
        Some((here, s.vel_m_s.to_array()))
    }

    /// What to add to the traffic's pressure altitudes to compare them with the ownship's.
    /// An ownship that is a feed track flies pressure altitude itself: nothing. An autopilot's
    /// GLOBAL_POSITION_INT is GNSS altitude above MSL: its own transponder's pressure altitude,
    /// when heard, gives the difference; else the QNH (`--qnh-hpa`), at 8.3 m per hPa (27 ft,
    /// the ISA lapse near sea level); else nothing, which the operator is told once.
    fn pressure_offset_m(&mut self, t: f64, here: Geodetic, log: &mut dyn Write) -> f64 {
        let stale = self.cfg.tracks.stale_after_s;
        let from_autopilot = self.own.as_ref().is_some_and(|o| t - o.heard_s <= stale);
        let (offset, source) = if !from_autopilot {
            (
                0.0,
                "none needed: the ownship's altitude is its transponder's",
            )
        } else if let Some(a) = self
            .cfg
            .tracks
            .ownship_icao
            .and_then(|icao| self.table.get(icao))
            .filter(|tr| !tr.altitude_is_geometric)
            .and_then(|tr| tr.altitude)
            .filter(|&(_, heard)| t - heard <= stale)
        {
            (
                here.alt_m - a.0,
                "the ownship's GNSS altitude less its transponder's",
            )
        } else if let Some(qnh) = self.cfg.qnh_hpa {
            ((qnh - 1013.25) * 8.3, "the QNH")
        } else {
            (0.0, "none: give --ownship-icao or --qnh-hpa")
        };
        if self.pressure_source != Some(source) {
            self.pressure_source = Some(source);
            let _ = writeln!(
                log,
                "vfrcas serve: {t:.1} s: traffic pressure altitudes + {offset:.0} m ({source})"
            );
        }
        offset
    }

    fn cycle(&mut self, t: f64, session: &mut Session, log: &mut dyn Write) -> Option<Value> {
        for icao in self.table.expire(t) {
            let _ = writeln!(
                log,
                "vfrcas serve: {t:.1} s: track {} stale, removed",
                icao_id(icao)
            );
        }
        let own = self.ownship(t);
        let fresh = own.is_some();
        if self.ownship_fresh != Some(fresh) {
            self.ownship_fresh = Some(fresh);
            let _ = writeln!(
                log,
                "vfrcas serve: {t:.1} s: ownship position {}",
                if fresh {
                    "heard"
                } else {
                    "missing or stale: no advisories"
                }
            );
            if !fresh && self.summary.cycles > 0 {
                self.summary.cycles_without_ownship += 1;
                // Tell the pilot (MAV_SEVERITY_CRITICAL); the next advisory is told afresh.
                let frame = self
                    .encoder
                    .status_text(2, "VFRCAS NO OWNSHIP POSITION: NO ADVISORIES");
                self.send(&frame);
                self.last_advisory = None;
                return Some(serde_json::json!({
                    "t_s": t,
                    "error": format!(
                        "ownship: no position for more than {} s; no advisory until it is heard",
                        self.cfg.tracks.stale_after_s
                    )
                }));
            }
        }
        let Some((here, vel)) = own else {
            self.summary.cycles_without_ownship += 1;
            return None;
        };
        // The frame moves with the ownship while the DMS holds nothing tied to it; during a
        // manoeuvre, its return and the capture it stays where the manoeuvre began, so that the
        // original track the DMS keeps in it stays put.
        if self.anchor.is_none() || session.dms().is_idle() {
            self.anchor = Some(here);
        }
        let anchor = self.anchor.unwrap_or(here);
        let ownship = AircraftState::new(here.to_local(anchor), vel);
        let limits = &self.cfg.dms.input;
        let offset = self.pressure_offset_m(t, here, log);
        let mut intruders = self.table.intruders_with(t, anchor, offset);
        let before = intruders.len();
        intruders.retain(|i| validate_state(&i.id, &i.state, limits).is_ok());
        self.summary.implausible_intruders += (before - intruders.len()) as u64;
        let input = CycleInput {
            t_s: t,
            ownship,
            intruders,
        };
        let v = session.answer_input(&input);
        self.summary.cycles += 1;
        self.publish(t, &v, here, &ownship, session, log);
        Some(v)
    }

    fn publish(
        &mut self,
        t: f64,
        v: &Value,
        reference: Geodetic,
        own: &AircraftState,
        session: &Session,
        log: &mut dyn Write,
    ) {
        if let Some(e) = v.get("error") {
            // Told once, not five times a second (an ownship on the ground, for one).
            let e = e.to_string();
            if self.last_cycle_error.as_ref() != Some(&e) {
                let _ = writeln!(log, "vfrcas serve: {t:.1} s: cycle error: {e}");
                self.last_cycle_error = Some(e);
            }
            return;
        }
        self.last_cycle_error = None;
        let ra = v["advisory"]["ra"].as_str().unwrap_or("none").to_string();
        let who = v["advisory"]["intruder"].as_str().unwrap_or("").to_string();
        let now = (ra.clone(), who.clone());
        let changed = self.last_advisory.as_ref() != Some(&now);
        if changed {
            // The first cycle's "none" is not a change worth telling.
            let tell = self.last_advisory.is_some() || ra != "none";
            self.last_advisory = Some(now);
            if tell {
                self.summary.advisory_changes += 1;
                let text = status_text(v);
                let _ = writeln!(log, "vfrcas serve: {t:.1} s: advisory: {text}");
                let severity = if ra == "none" { 5 } else { 4 };
                let frame = self.encoder.status_text(severity, &text);
                self.send(&frame);
            }
        }
        // COLLISION for ground stations: at every change, then once a second while it lasts.
        if changed || (ra != "none" && t >= self.next_collision_s) {
            self.next_collision_s = t + 1.0;
            // The advisory moved to another intruder: the first one's threat is over.
            if let Some(old) = self
                .last_cleared
                .clone()
                .filter(|o| ra != "none" && *o != who)
            {
                let none = serde_json::json!({"advisory": {"ra": "none"}});
                if let Some(c) = collision(&none, Some(&old)) {
                    let frame = self.encoder.collision(&c);
                    self.send(&frame);
                }
            }
            if let Some(c) = collision(v, self.last_cleared.as_deref()) {
                let frame = self.encoder.collision(&c);
                self.send(&frame);
            }
        }
        self.last_cleared = (ra != "none").then(|| who.clone());
        if self.cfg.mode == Mode::Guidance {
            if let Some(c) = session.output().command {
                let target = guidance_target(
                    reference,
                    own,
                    c.heading_rad,
                    c.guidance_rate_rad_s,
                    self.cfg.guidance_lead_s,
                    (t * 1000.0) as u32,
                    (self.cfg.target_system, self.cfg.target_component),
                );
                let frame = self.encoder.position_target(&target);
                self.send(&frame);
            }
        }
    }

    fn status(&self, t: f64, names: &[String], counters: &[String], log: &mut dyn Write) {
        let feeds: Vec<String> = names
            .iter()
            .zip(counters)
            .map(|(n, c)| {
                if c.is_empty() {
                    n.clone()
                } else {
                    format!("{n} ({c})")
                }
            })
            .collect();
        let s = self.table.stats;
        let _ = writeln!(
            log,
            "vfrcas serve: {t:.1} s: feeds: {}; ownship {} ({} reordered positions dropped, {} from other systems ignored); tracks {} ({} reports stale on arrival, {} stale or incomplete, {} removed, {} refused: {} out of order, {} duplicate, {} invalid, {} table full; held back: {} repeated positions, {} position and {} altitude jumps); cycles {} ({} without ownship, {} implausible intruders left out); advisory changes {}; MAVLink peers {}, frames sent {}",
            feeds.join(", "),
            if self.ownship(t).is_some() { "fresh" } else { "missing" },
            self.own_out_of_order,
            self.other_system_positions,
            self.table.len(),
            self.stale_on_arrival,
            self.table.stale_count(t),
            s.expired,
            s.out_of_order + s.duplicates + s.invalid + s.refused_full,
            s.out_of_order,
            s.duplicates,
            s.invalid,
            s.refused_full,
            s.repeated_positions,
            s.position_jumps,
            s.altitude_jumps,
            self.summary.cycles,
            self.summary.cycles_without_ownship,
            self.summary.implausible_intruders,
            self.summary.advisory_changes,
            self.peers.len(),
            self.summary.mavlink_sent,
        );
    }
}

/// The STATUSTEXT of a cycle's advisory, at most 50 characters: `VFRCAS RA RIGHT RIGHT 4840D6
/// HEAD ON 29s` (the time is the time to collision), or `VFRCAS CLEAR OF CONFLICT`.
pub fn status_text(v: &Value) -> String {
    let ra = v["advisory"]["ra"].as_str().unwrap_or("none");
    if ra == "none" {
        return "VFRCAS CLEAR OF CONFLICT".into();
    }
    let who = v["advisory"]["intruder"].as_str().unwrap_or("?");
    let report = advised_report(v);
    let encounter = report
        .and_then(|r| r["encounter"].as_str())
        .unwrap_or("none")
        .replace('_', " ");
    let ttc = report
        .and_then(|r| r["time_to_collision_s"].as_f64())
        .map_or(String::new(), |s| format!(" {s:.0}s"));
    let mut text = format!(
        "VFRCAS RA {} {} {}{}",
        ra.replace('_', " "),
        who,
        encounter,
        ttc
    )
    .to_uppercase();
    text.truncate(text.char_indices().nth(50).map_or(text.len(), |(i, _)| i));
    text
}

/// The COLLISION report of a cycle's advisory (MAV_COLLISION_SRC_ADSB, the intruder's ICAO
/// address): threat level high with the action the advisory asks for (move horizontally for a
/// turn, ascend or descend for a level-off, report for a hold), the time to the closest
/// approach, the relative altitude now and the predicted horizontal miss. With no advisory,
/// the end of the previous one (`ended`: its intruder): threat level none, action none.
pub fn collision(v: &Value, ended: Option<&str>) -> Option<mavlink::Collision> {
    let ra = v["advisory"]["ra"].as_str().unwrap_or("none");
    let id = |s: &str| vfrcas_formats::feed::parse_icao(s).unwrap_or(0);
    if ra == "none" {
        return ended.map(|who| mavlink::Collision {
            src: 0,
            id: id(who),
            action: 0,
            threat_level: 0,
            time_to_minimum_delta_s: 0.0,
            altitude_minimum_delta_m: 0.0,
            horizontal_minimum_delta_m: 0.0,
        });
    }
    let who = v["advisory"]["intruder"].as_str()?;
    let r = advised_report(v)?;
    let num = |k: &str| r[k].as_f64().unwrap_or(0.0) as f32;
    Some(mavlink::Collision {
        src: 0,
        id: id(who),
        action: match ra {
            "level_off" => 2,
            "hold" => 1,
            _ => 3,
        },
        threat_level: 2,
        time_to_minimum_delta_s: num("time_to_cpa_s"),
        altitude_minimum_delta_m: num("relative_altitude_m"),
        horizontal_minimum_delta_m: num("horizontal_miss_m"),
    })
}

/// The guidance-mode setpoint (SET_POSITION_TARGET_GLOBAL_INT, MAV_FRAME_GLOBAL_INT) for an
/// autopilot in guided mode that follows position, velocity and yaw-rate targets: the point
/// `lead_s` ahead of the ownship along the commanded heading at its present ground speed and
/// altitude; the velocity along that heading at the same speed with no climb (the manoeuvres
/// are horizontal); and the commanded heading rate as the yaw rate. Acceleration and yaw are
/// marked ignored ([`mavlink::GUIDANCE_TYPE_MASK`]).
pub fn guidance_target(
    reference: Geodetic,
    own: &AircraftState,
    heading_rad: f64,
    heading_rate_rad_s: f64,
    lead_s: f64,
    time_boot_ms: u32,
    (target_system, target_component): (u8, u8),
) -> PositionTarget {
    let speed = own.ground_speed_m_s();
    let u = heading_unit(heading_rad);
    let ahead = Geodetic::from_local(
        [u.x * speed * lead_s, u.y * speed * lead_s, reference.alt_m],
        reference,
    );
    PositionTarget {
        time_boot_ms,
        lat_deg: ahead.lat_deg,
        lon_deg: ahead.lon_deg,
        alt_m: reference.alt_m,
        vel_ned_m_s: [u.x * speed, u.y * speed, 0.0],
        yaw_rate_rad_s: heading_rate_rad_s,
        type_mask: mavlink::GUIDANCE_TYPE_MASK,
        target_system,
        target_component,
        frame: mavlink::MAV_FRAME_GLOBAL_INT,
    }
}

fn spawn_mavlink(
    sock: UdpSocket,
    idx: usize,
    tx: SyncSender<Event>,
    halt: Arc<AtomicBool>,
) -> JoinHandle<()> {
    std::thread::spawn(move || {
        let _ = sock.set_read_timeout(Some(Duration::from_millis(50)));
        let mut parser = mavlink::Parser::new();
        let mut buf = [0u8; 2048];
        let mut last_counters = Instant::now();
        while !halt.load(Ordering::Relaxed) {
            let Ok((n, from)) = sock.recv_from(&mut buf) else {
                continue;
            };
            let mut traffic = Vec::new();
            let mut peer = false;
            for f in parser.push_datagram(&buf[..n]) {
                match f.message {
                    Message::GlobalPosition(g) => {
                        if tx.send(Event::Own(g, from, f.system_id)).is_err() {
                            return;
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
                    "{} frames, {} bad checksum, {} bad payload, {} other messages, {} garbage bytes",
                    s.frames, s.bad_checksum, s.bad_payload, s.other_messages, s.garbage_bytes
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

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn status_texts_fit_in_fifty_characters() {
        let v = json!({"advisory": {"ra": "right_right", "intruder": "4840D6"},
            "intruders": [{"id": "4840D6", "encounter": "head_on", "time_to_collision_s": 29.4}]});
        assert_eq!(status_text(&v), "VFRCAS RA RIGHT RIGHT 4840D6 HEAD ON 29S");
        let long =
            json!({"advisory": {"ra": "left_left", "intruder": "X".repeat(80)}, "intruders": []});
        assert_eq!(status_text(&long).len(), 50);
        assert_eq!(
            status_text(&json!({"advisory": {"ra": "none", "intruder": null}})),
            "VFRCAS CLEAR OF CONFLICT"
        );
    }

    #[test]
    fn the_guidance_target_is_ahead_on_the_commanded_heading() {
        let reference = Geodetic::new(48.0, 2.0, 1000.0).unwrap();
        let own = AircraftState::new([0.0, 0.0, 1000.0], [50.0, 0.0, 0.0]);
        let t = guidance_target(
            reference,
            &own,
            std::f64::consts::FRAC_PI_2,
            0.2,
            10.0,
            5,
            (1, 1),
        );
        let local = Geodetic::new(t.lat_deg, t.lon_deg, 1000.0)
            .unwrap()
            .to_local(reference);
        assert!(
            (local[1] - 500.0).abs() < 0.1 && local[0].abs() < 0.1,
            "{local:?}"
        );
        assert!(t.vel_ned_m_s[0].abs() < 1e-9 && (t.vel_ned_m_s[1] - 50.0).abs() < 1e-9);
        assert_eq!((t.yaw_rate_rad_s, t.alt_m, t.frame), (0.2, 1000.0, 5));
    }

    fn own(time_boot_ms: u32) -> GlobalPosition {
        GlobalPosition {
            time_boot_ms,
            lat_deg: 48.0,
            lon_deg: 2.0,
            alt_msl_m: 1000.0,
            vel_neu_m_s: [50.0, 0.0, 0.0],
        }
    }

    #[test]
    fn reordered_ownship_positions_are_dropped_and_a_reboot_is_accepted() {
        let cfg = ServeConfig::default();
        let mut l = Loop::new(&cfg, None);
        let from: SocketAddr = "127.0.0.1:9".parse().unwrap();
        let mut log = Vec::new();
        for (t, ms) in [
            (0.0, 50_000),
            (0.1, 50_100),
            (0.2, 50_050),
            (0.3, 50_100),
            (0.4, 1_000),
        ] {
            l.event(t, Event::Own(own(ms), from, 1), &mut [], &mut log);
        }
        // Another vehicle's position (system 2) is not the ownship.
        l.event(0.5, Event::Own(own(90_000), from, 2), &mut [], &mut log);
        assert_eq!(l.other_system_positions, 1);
        // 50_050 is older and 50_100 a repeat: dropped; 1_000 is 49 s back: a reboot.
        assert_eq!(l.own_out_of_order, 2);
        assert_eq!(l.own.as_ref().unwrap().pos.time_boot_ms, 1_000);
        assert_eq!(l.peers, [(from, 0.5)]);
        // Peers time out, and a full list makes room for a new one.
        for k in 0..MAX_PEERS as u16 {
            let p: SocketAddr = format!("127.0.0.1:{}", 1000 + k).parse().unwrap();
            l.add_peer(p, 1.0 + f64::from(k), &mut log);
        }
        assert_eq!(l.peers.len(), MAX_PEERS);
        assert!(!l.peers.iter().any(|p| p.0 == from), "the oldest gave way");
        l.add_peer(from, 30.0, &mut log);
        assert_eq!(
            l.peers,
            [(from, 30.0)],
            "the others were not heard for 10 s"
        );
        // Stale after 6 s: no ownship, so no cycle.
        assert!(l.ownship(6.3).is_some() && l.ownship(6.5).is_none());
    }

    /// The service's cycles without sockets, in simulated time: an ownship that follows the
    /// commanded heading rate, as an autopilot in a rate mode would, and a head-on intruder.
    /// The manoeuvre, the return and the capture must all be flown, in a frame that the
    /// service re-centres on the ownship whenever the DMS is idle.
    #[test]
    fn the_return_and_the_capture_are_flown_in_the_moving_frame() {
        let cfg = ServeConfig::default();
        let mut l = Loop::new(&cfg, None);
        let mut session = Session::new(cfg.dms.clone()).unwrap();
        let r0 = Geodetic::new(48.0, 2.0, 1000.0).unwrap();
        let from: SocketAddr = "127.0.0.1:9".parse().unwrap();
        let (mut own, mut heading, speed, dt) = ([0.0f64, 0.0], 0.0f64, 50.0, 0.2);
        let mut intruder = [3000.0f64, 0.0];
        let (mut min_d, mut max_east) = (f64::INFINITY, 0.0f64);
        let mut kinds: Vec<String> = Vec::new();
        let mut east_when_captured = None;
        let mut log = Vec::new();
        for k in 0..1000 {
            let t = k as f64 * dt;
            let g = Geodetic::from_local([own[0], own[1], 1000.0], r0);
            let pos = GlobalPosition {
                time_boot_ms: (t * 1000.0) as u32 + 1,
                lat_deg: g.lat_deg,
                lon_deg: g.lon_deg,
                alt_msl_m: 1000.0,
                vel_neu_m_s: [speed * heading.cos(), speed * heading.sin(), 0.0],
            };
            l.event(t, Event::Own(pos, from, 1), &mut [], &mut log);
            let gi = Geodetic::from_local([intruder[0], intruder[1], 1000.0], r0);
            let traffic = Update {
                icao: 0x4840D6,
                lat_lon_deg: Some((gi.lat_deg, gi.lon_deg)),
                altitude_m: Some(1000.0),
                ground_speed_m_s: Some(50.0),
                track_rad: Some(std::f64::consts::PI),
                vertical_rate_m_s: Some(0.0),
                ..Update::default()
            };
            l.event(t, Event::Traffic(vec![(traffic, 0.0)]), &mut [], &mut log);
            let v = l.cycle(t, &mut session, &mut log).unwrap();
            assert!(v.get("error").is_none(), "{v}");
            match v["manoeuvre"]["kind"].as_str() {
                Some(kind) if kinds.last().map(String::as_str) != Some(kind) => {
                    kinds.push(kind.to_string())
                }
                None if kinds.last().map(String::as_str) == Some("capture") => {
                    east_when_captured.get_or_insert(own[1]);
                }
                _ => {}
            }
            if let Some(c) = session.output().command {
                heading += c.guidance_rate_rad_s * dt;
            }
            own[0] += speed * heading.cos() * dt;
            own[1] += speed * heading.sin() * dt;
            intruder[0] -= 50.0 * dt;
            min_d = min_d.min((own[0] - intruder[0]).hypot(own[1] - intruder[1]));
            max_east = max_east.max(own[1]);
        }
        assert_eq!(
            kinds.first().map(String::as_str),
            Some("head_on"),
            "{kinds:?}"
        );
        assert!(kinds.iter().any(|k| k == "return"), "{kinds:?}");
        assert!(kinds.iter().any(|k| k == "capture"), "{kinds:?}");
        assert!(min_d > 450.0, "{min_d}");
        assert!(max_east > 300.0, "{max_east}");
        // The capture ends within 5 m of the original track (the DMS's tolerance), measured
        // here in the test's own fixed frame.
        let east = east_when_captured.expect("the capture ended");
        assert!(east.abs() < 6.0, "back on the track: {east} m east");
        assert!(session.dms().is_idle());
    }

    /// A co-altitude intruder reported in pressure altitude on a 1033 hPa day, with the
    /// ownship on GNSS: uncorrected it looks 165 m low (outside the 500 ft of AF2 and CF);
    /// the ownship's own transponder, or the QNH, puts it back level.
    #[test]
    fn pressure_altitudes_are_put_on_the_ownship_reference() {
        let r0 = Geodetic::new(48.0, 2.0, 1000.0).unwrap();
        let from: SocketAddr = "127.0.0.1:9".parse().unwrap();
        let gnss = GlobalPosition {
            time_boot_ms: 1,
            lat_deg: 48.0,
            lon_deg: 2.0,
            alt_msl_m: 1000.0,
            vel_neu_m_s: [50.0, 0.0, 0.0],
        };
        let pressure_low = 1000.0 - 20.0 * 8.3; // the same true altitude, read at 1013.25 hPa
        let at = |icao: u32, north: f64| {
            let g = Geodetic::from_local([north, 0.0, 0.0], r0);
            Update {
                icao,
                lat_lon_deg: Some((g.lat_deg, g.lon_deg)),
                altitude_m: Some(pressure_low),
                ground_speed_m_s: Some(50.0),
                track_rad: Some(if north > 0.0 {
                    std::f64::consts::PI
                } else {
                    0.0
                }),
                vertical_rate_m_s: Some(0.0),
                ..Update::default()
            }
        };
        let relative_altitude = |cfg: &ServeConfig, own_transponder: bool| {
            let mut l = Loop::new(cfg, None);
            let mut session = Session::new(cfg.dms.clone()).unwrap();
            let mut log = Vec::new();
            l.event(0.0, Event::Own(gnss, from, 1), &mut [], &mut log);
            let mut traffic = vec![(at(0x4840D6, 2500.0), 0.0)];
            if own_transponder {
                traffic.push((at(0x3C6444, 0.0), 0.0));
            }
            l.event(0.0, Event::Traffic(traffic), &mut [], &mut log);
            let v = l.cycle(0.1, &mut session, &mut log).unwrap();
            let i = &v["intruders"][0];
            assert_eq!(i["id"], "4840D6", "{v}");
            i["relative_altitude_m"].as_f64().unwrap()
        };
        let plain = ServeConfig {
            tracks: TrackConfig {
                ownship_icao: Some(0x3C6444),
                ..TrackConfig::default()
            },
            ..ServeConfig::default()
        };
        assert!((relative_altitude(&plain, false) + 166.0).abs() < 1.0);
        assert!(relative_altitude(&plain, true).abs() < 1e-6);
        let qnh = ServeConfig {
            qnh_hpa: Some(1033.25),
            ..plain
        };
        assert!(relative_altitude(&qnh, false).abs() < 1e-6);
    }

    #[test]
    fn settings_that_cannot_work_are_refused() {
        let stop = AtomicBool::new(false);
        let run_with = |cfg: ServeConfig| {
            run(&cfg, &mut Vec::new(), &mut Vec::new(), &stop)
                .unwrap_err()
                .to_string()
        };
        assert!(run_with(ServeConfig::default()).contains("no feed"));
        let sbs_only = ServeConfig {
            sbs: vec!["127.0.0.1:1".into()],
            ..ServeConfig::default()
        };
        assert!(run_with(sbs_only.clone()).contains("no ownship"));
        let guidance_without_mavlink = ServeConfig {
            mode: Mode::Guidance,
            tracks: TrackConfig {
                ownship_icao: Some(1),
                ..TrackConfig::default()
            },
            ..sbs_only.clone()
        };
        assert!(run_with(guidance_without_mavlink).contains("give --mavlink"));
        let to_without_socket = ServeConfig {
            mavlink_to: vec!["127.0.0.1:14550".parse().unwrap()],
            tracks: TrackConfig {
                ownship_icao: Some(1),
                ..TrackConfig::default()
            },
            ..sbs_only.clone()
        };
        assert!(run_with(to_without_socket).contains("give --mavlink too"));
        let bad_qnh = ServeConfig {
            qnh_hpa: Some(f64::NAN),
            ..sbs_only.clone()
        };
        assert!(run_with(bad_qnh).contains("QNH"));
        let bad_rate = ServeConfig {
            rate_hz: 0.0,
            ..sbs_only
        };
        assert!(run_with(bad_rate).contains("rate"));
    }
}

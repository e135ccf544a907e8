//! `vfrcas serve`: the live service. It listens to the ownship's autopilot and to ADS-B
//! receivers, keeps a track table, runs the DMS at a fixed rate and publishes what it advises.
//!
//! - **Inputs.** MAVLink (GLOBAL_POSITION_INT is the ownship, ADSB_VEHICLE is traffic) on
//!   the links of [`link`]: UDP in or out, TCP client or server, serial; SBS-1 BaseStation
//!   text over TCP (port 30003 of dump1090 / readsb); the Beast binary feed over TCP (port
//!   30005); readsb / tar1090 / dump1090-fa `aircraft.json`, polled over HTTP ([`http`]) or
//!   as a file. Each TCP feed reconnects on its own when it drops.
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
//!
//! The parts: [`config`] (settings and errors), `feeds` (the feed threads and sockets),
//! [`mavlink_out`] (announcements and setpoints); the cycle itself is [`crate::cycle`], in
//! the frame of [`crate::frame`], as in `replay`.

pub mod autopilot;
pub mod config;
mod feeds;
mod guide;
pub mod http;
pub mod link;
pub mod mavlink_out;

pub use config::{Mode, ServeConfig, ServeError};
pub use feeds::{BeastFeed, FeedDecoder};
pub use link::{LinkSpec, Links, Peer};
pub use mavlink_out::{collision, collision_end, guidance_target, status_text};

use std::collections::BTreeSet;
use std::io::Write;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::RecvTimeoutError;
use std::time::{Duration, Instant};

use serde_json::Value;
use vfrcas_core::class::AircraftClass;
use vfrcas_core::dms::advise::Ra;
use vfrcas_core::traffic::AircraftState;
use vfrcas_formats::feed::icao_id;
use vfrcas_formats::mavlink::{Encoder, GlobalPosition};

use crate::cycle::{
    cycle_input_with_heading, error_line, horizontal_traffic, Answer, Engine, HorizontalTraffic,
};
use crate::frame::Anchor;
use crate::geodesy::Geodetic;
use crate::track::TrackTable;
use feeds::{Event, Feeds};
use guide::AutopilotState;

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
    cfg.validate()?;
    let mut engine = Engine::new(cfg.dms.clone())?;
    let start = Instant::now();
    let Feeds {
        links,
        rx,
        halt,
        threads,
        names: feed_names,
        mut counters,
    } = feeds::start(cfg, start, log)?;
    let mut state = Loop::new(cfg, Some(links));
    // One time base: `t_s` is Unix time, s (the wall clock at the start plus the monotonic
    // time since, so that a clock step does not send the cycles back in time).
    let clock0 = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64());
    state.clock0_s = clock0;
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
            let line = state.cycle(clock0 + now, &mut engine, log);
            if let Some(v) = line {
                // A closed output ends the service quietly, as `advise` does.
                if writeln!(out, "{v}").and_then(|_| out.flush()).is_err() {
                    break;
                }
            }
        }
        if cfg.status_every_s > 0.0 && now >= next_status {
            next_status += cfg.status_every_s;
            state.status(clock0 + now, &feed_names, &counters, log);
        }
        let wait = (next_cycle.min(next_heartbeat) - start.elapsed().as_secs_f64()).max(0.0);
        match rx.recv_timeout(Duration::from_secs_f64(wait.min(0.05))) {
            Ok(ev) => state.event(
                clock0 + start.elapsed().as_secs_f64(),
                ev,
                &mut counters,
                log,
            ),
            Err(RecvTimeoutError::Timeout) => {}
            Err(RecvTimeoutError::Disconnected) => {
                std::thread::sleep(Duration::from_secs_f64(wait.min(0.05)))
            }
        }
        // Take what has arrived without waiting, but not so much that a flooding feed could
        // hold the next cycle back.
        for _ in 0..1024 {
            let Ok(ev) = rx.try_recv() else { break };
            state.event(
                clock0 + start.elapsed().as_secs_f64(),
                ev,
                &mut counters,
                log,
            );
        }
    }
    halt.store(true, Ordering::SeqCst);
    drop(rx);
    for t in threads {
        let _ = t.join();
    }
    let now = clock0 + start.elapsed().as_secs_f64();
    state.status(now, &feed_names, &counters, log);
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
    peers: Vec<(Peer, f64)>,
    encoder: Encoder,
    links: Option<Links>,
    summary: Summary,
    last_advisory: Option<(Ra, Option<String>)>,
    /// The ownship's state as last told: heard, and why not.
    ownship_said: Option<(bool, Option<String>)>,
    next_collision_s: f64,
    /// The intruder of the advisory in force, so that its end can be reported.
    last_cleared: Option<String>,
    /// The origin of the DMS's frame.
    anchor: Anchor,
    /// The last cycle error told to the operator.
    last_cycle_error: Option<String>,
    /// Where the pressure-altitude correction comes from, as last told.
    pressure_source: Option<&'static str>,
    /// The class of the ownship's own ADS-B track, as last told to the DMS.
    ownship_class_told: Option<AircraftClass>,
    /// The clock of `t_s`: Unix time at the start of the service (0 in tests); the operator's
    /// log counts seconds since the start.
    clock0_s: f64,
    /// The served autopilot, from its HEARTBEAT.
    autopilot: AutopilotState,
    /// Traffic without altitude whose traffic information is given now.
    horizontal_alerts: BTreeSet<String>,
    /// When each one's COLLISION report is due again.
    next_horizontal_collision_s: std::collections::BTreeMap<String, f64>,
}

/// The most MAVLink peers answered at once; a peer not heard for [`PEER_TIMEOUT_S`] is
/// dropped, and when the list is full the one heard longest ago gives way to a new one.
pub const MAX_PEERS: usize = 8;
/// A MAVLink peer not heard for this long is no longer answered, s.
pub const PEER_TIMEOUT_S: f64 = 10.0;

impl<'a> Loop<'a> {
    /// The service's state before its first event.
    fn new(cfg: &'a ServeConfig, links: Option<Links>) -> Self {
        Self {
            cfg,
            table: TrackTable::new(cfg.tracks.clone()),
            own: None,
            own_out_of_order: 0,
            other_system_positions: 0,
            stale_on_arrival: 0,
            peers: Vec::new(),
            encoder: Encoder::new(cfg.system_id, cfg.component_id),
            links,
            summary: Summary::default(),
            last_advisory: None,
            ownship_said: None,
            next_collision_s: 0.0,
            last_cleared: None,
            anchor: Anchor::new(),
            last_cycle_error: None,
            pressure_source: None,
            ownship_class_told: None,
            clock0_s: 0.0,
            autopilot: AutopilotState::default(),
            horizontal_alerts: BTreeSet::new(),
            next_horizontal_collision_s: std::collections::BTreeMap::new(),
        }
    }
}

impl Loop<'_> {
    fn send(&mut self, frame: &[u8]) {
        let Some(links) = &mut self.links else { return };
        let heard: Vec<Peer> = self.peers.iter().map(|p| p.0.clone()).collect();
        self.summary.mavlink_sent += links.send(&heard, frame);
    }

    fn event(&mut self, t: f64, ev: Event, counters: &mut [String], log: &mut dyn Write) {
        let since = t - self.clock0_s;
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
                            "vfrcas serve: {since:.1} s: new track {} ({} tracks)",
                            icao_id(u.icao),
                            self.table.len()
                        );
                    }
                }
                self.summary.max_tracks = self.summary.max_tracks.max(self.table.len());
            }
            Event::Peer(from) => self.add_peer(from, t, log),
            Event::Autopilot(f) => self.autopilot_frame(t, &f, log),
            Event::Log(line) => {
                let _ = writeln!(log, "vfrcas serve: {since:.1} s: {line}");
            }
            Event::Counters(i, c) => {
                if let Some(slot) = counters.get_mut(i) {
                    *slot = c;
                }
            }
        }
    }

    fn add_peer(&mut self, from: Peer, t: f64, log: &mut dyn Write) {
        self.peers.retain(|p| t - p.1 <= PEER_TIMEOUT_S);
        if let Some(p) = self.peers.iter_mut().find(|p| p.0 == from) {
            // The version it speaks now.
            *p = (from, t);
            return;
        }
        if self.peers.len() >= MAX_PEERS {
            if let Some(k) =
                (0..self.peers.len()).min_by(|&a, &b| self.peers[a].1.total_cmp(&self.peers[b].1))
            {
                self.peers.remove(k);
            }
        }
        let _ = writeln!(log, "vfrcas serve: MAVLink peer {from}");
        self.peers.push((from, t));
    }

    /// The ownship at `t`: the autopilot's GLOBAL_POSITION_INT, or else the feed track of the
    /// ownship's ICAO address; `None` when neither is fresh, or the autopilot has no fix.
    fn ownship(&self, t: f64) -> Option<(Geodetic, [f64; 3])> {
        let stale = self.cfg.tracks.stale_after_s;
        let fixed = self.no_fix(t).is_none();
        if let Some(o) = self
            .own
            .as_ref()
            .filter(|o| t - o.heard_s <= stale && fixed)
        {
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
        self.table.get(icao)?.position_at(t, stale)
    }

    /// Tells the DMS the class of the ownship's own ADS-B track (`--ownship-icao`: its
    /// emitter category), once heard and whenever it changes: its category for the rules and
    /// the floor of its stall speed over the configured ones (`OwnshipConfig::set_class`).
    fn tell_dms_about_the_ownship_class(
        &mut self,
        t: f64,
        engine: &mut Engine,
        log: &mut dyn Write,
    ) {
        let Some(class) = self
            .cfg
            .tracks
            .ownship_icao
            .and_then(|icao| self.table.get(icao))
            .and_then(|tr| tr.class)
        else {
            return;
        };
        if self.ownship_class_told == Some(class) {
            return;
        }
        self.ownship_class_told = Some(class);
        engine
            .dms_mut()
            .set_ownship_class(&self.cfg.dms.ownship, None, Some(class));
        let own = &engine.dms().config().ownship;
        let _ = writeln!(
            log,
            "vfrcas serve: {:.1} s: ownship class {} (its ADS-B emitter category): {}, stall speed {:.0} m/s",
            t - self.clock0_s,
            class.name(),
            own.category.name(),
            own.limits.stall_speed_m_s
        );
    }

    /// What to add to the traffic's pressure altitudes to compare them with the ownship's.
    /// An ownship that is a feed track flies pressure altitude itself: nothing. An autopilot's
    /// GLOBAL_POSITION_INT is GNSS altitude above MSL: its own transponder's pressure altitude,
    /// when heard, gives the difference; else the QNH (`--qnh-hpa`), at 8.3 m per hPa (27 ft,
    /// the ISA lapse near sea level); else nothing, which the operator is told once.
    fn pressure_offset_m(&mut self, t: f64, here: Geodetic, log: &mut dyn Write) -> f64 {
        let since = t - self.clock0_s;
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
        // said only when there is barometric traffic to correct
        if self.pressure_source != Some(source) && self.table.has_barometric() {
            self.pressure_source = Some(source);
            let _ = writeln!(
                log,
                "vfrcas serve: {since:.1} s: traffic pressure altitudes + {offset:.0} m ({source})"
            );
        }
        offset
    }

    fn cycle(&mut self, t: f64, engine: &mut Engine, log: &mut dyn Write) -> Option<Value> {
        let since = t - self.clock0_s;
        for icao in self.table.expire(t) {
            let _ = writeln!(
                log,
                "vfrcas serve: {since:.1} s: track {} stale, removed",
                icao_id(icao)
            );
        }
        let own = self.ownship(t);
        let fresh = own.is_some();
        let why = if fresh { None } else { self.no_fix(t) };
        // told at every change, and when an autopilot heard only without a fix says why
        let said = (fresh, why.clone());
        if self.ownship_said.as_ref() != Some(&said) {
            self.ownship_said = Some(said);
            let _ = writeln!(
                log,
                "vfrcas serve: {since:.1} s: ownship position {}",
                match (fresh, &why) {
                    (true, _) => "heard".to_string(),
                    (false, Some(why)) => format!("none: {why}; no advisories"),
                    (false, None) => "missing or stale: no advisories".to_string(),
                }
            );
            if !fresh && (self.summary.cycles > 0 || why.is_some()) {
                self.summary.cycles_without_ownship += 1;
                // Tell the pilot (MAV_SEVERITY_CRITICAL); the next advisory is told afresh.
                let frame = self.encoder.status_text(2, mavlink_out::NO_OWNSHIP_TEXT);
                self.send(&frame);
                self.last_advisory = None;
                // and the ground station: the threats it was shown are no longer assessed
                let ended: Vec<String> = (self.last_cleared.take().into_iter())
                    .chain(std::mem::take(&mut self.horizontal_alerts))
                    .collect();
                for old in ended {
                    let frame = self.encoder.collision(&collision_end(&old));
                    self.send(&frame);
                }
                self.end_guidance(t, None, log);
                let message = match why {
                    Some(why) => {
                        format!("ownship: no position: {why}; no advisory until there is one")
                    }
                    None => format!(
                        "ownship: no position for more than {} s; no advisory until it is heard",
                        self.cfg.tracks.stale_after_s
                    ),
                };
                return Some(error_line(t, &message));
            }
        }
        let Some((here, vel)) = own else {
            self.summary.cycles_without_ownship += 1;
            self.end_guidance(t, None, log);
            return None;
        };
        self.tell_dms_about_the_vehicle(engine, log);
        self.tell_dms_about_the_ownship_class(t, engine, log);
        let frame = self.anchor.frame(here, engine.dms());
        let offset = self.pressure_offset_m(t, here, log);
        let heading = self.heading_rad(t);
        let (input, implausible) = cycle_input_with_heading(
            &self.table,
            t,
            frame,
            (here, vel, heading),
            offset,
            &self.cfg.dms.input,
        );
        self.summary.implausible_intruders += implausible;
        let mut answer = engine.run(&input);
        self.summary.cycles += 1;
        // traffic that reports no altitude: horizontal traffic information only
        let unknown = self
            .table
            .without_altitude_near(t, frame.origin(), input.ownship.pos_m);
        let volume = engine
            .dms()
            .config()
            .well_clear
            .volume(engine.dms().config().manoeuvre.clearance_m);
        let horizontal = horizontal_traffic(
            &input.ownship,
            heading,
            &unknown,
            volume.horizontal_m,
            engine.dms().config().resolution.alerting_time_s,
        );
        if !horizontal.is_empty() && answer.result.is_ok() {
            answer.line["traffic_without_altitude"] =
                Value::Array(horizontal.iter().map(HorizontalTraffic::json).collect());
        }
        self.publish(t, &answer, here, &input.ownship, log);
        self.publish_horizontal(t, &horizontal, log);
        Some(answer.line)
    }

    fn publish(
        &mut self,
        t: f64,
        answer: &Answer,
        here: Geodetic,
        own: &AircraftState,
        log: &mut dyn Write,
    ) {
        let since = t - self.clock0_s;
        let advice = match &answer.result {
            Ok(a) => a,
            Err(e) => {
                // Told once, not five times a second (an ownship on the ground, for one). As
                // a JSON string, quoted, as the line has it.
                let e = Value::from(e.to_string()).to_string();
                if self.last_cycle_error.as_ref() != Some(&e) {
                    let _ = writeln!(log, "vfrcas serve: {since:.1} s: cycle error: {e}");
                    self.last_cycle_error = Some(e);
                }
                self.end_guidance(t, Some(here), log);
                return;
            }
        };
        self.last_cycle_error = None;
        let now = advice.key();
        let advising = advice.ra != Ra::None;
        let who = advice.intruder.as_deref().unwrap_or("");
        let changed = self.last_advisory.as_ref() != Some(&now);
        if changed {
            // The first cycle's "none" is not a change worth telling.
            let tell = self.last_advisory.is_some() || advising;
            self.last_advisory = Some(now);
            if tell {
                self.summary.advisory_changes += 1;
                let text = status_text(advice);
                let _ = writeln!(log, "vfrcas serve: {since:.1} s: advisory: {text}");
                let frame = self
                    .encoder
                    .status_text(mavlink_out::status_severity(advice), &text);
                self.send(&frame);
            }
        }
        // COLLISION for ground stations: at every change, then once a second while it lasts.
        if changed || (advising && t >= self.next_collision_s) {
            self.next_collision_s = t + 1.0;
            // The advisory moved to another intruder: the first one's threat is over.
            if let Some(old) = self.last_cleared.clone().filter(|o| advising && o != who) {
                let frame = self.encoder.collision(&collision_end(&old));
                self.send(&frame);
            }
            if let Some(c) = collision(advice, self.last_cleared.as_deref()) {
                let frame = self.encoder.collision(&c);
                self.send(&frame);
            }
        }
        self.last_cleared = advising.then(|| who.to_string());
        if self.cfg.mode == Mode::Guidance {
            self.guide(t, advice, here, own, log);
        }
    }

    fn status(&self, t: f64, names: &[String], counters: &[String], log: &mut dyn Write) {
        let since = t - self.clock0_s;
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
            "vfrcas serve: {since:.1} s: feeds: {}; ownship {} ({} reordered positions dropped, {} from other systems ignored); tracks {} ({} reports stale on arrival, {} stale or incomplete, {} removed, {} refused: {} out of order, {} duplicate, {} invalid, {} table full; held back: {} repeated positions, {} position and {} altitude jumps); cycles {} ({} without ownship, {} implausible intruders left out); advisory changes {}; MAVLink peers {}, frames sent {}",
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::track::TrackConfig;
    use std::net::UdpSocket;
    use vfrcas_formats::feed::Update;

    /// 4840D6 at `north_east` m from `r0`, 1000 m up, flying south at 50 m/s.
    fn southbound_4840d6(north_east: [f64; 2], r0: Geodetic) -> Update {
        let g = Geodetic::from_local([north_east[0], north_east[1], 1000.0], r0);
        Update {
            icao: 0x4840D6,
            lat_lon_deg: Some((g.lat_deg, g.lon_deg)),
            altitude_m: Some(1000.0),
            ground_speed_m_s: Some(50.0),
            track_rad: Some(std::f64::consts::PI),
            vertical_rate_m_s: Some(0.0),
            ..Update::default()
        }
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
        let from = Peer::udp("127.0.0.1:9".parse().unwrap());
        let mut log = Vec::new();
        for (t, ms) in [
            (0.0, 50_000),
            (0.1, 50_100),
            (0.2, 50_050),
            (0.3, 50_100),
            (0.4, 1_000),
        ] {
            l.event(t, Event::Own(own(ms), from.clone(), 1), &mut [], &mut log);
        }
        // Another vehicle's position (system 2) is not the ownship.
        l.event(
            0.5,
            Event::Own(own(90_000), from.clone(), 2),
            &mut [],
            &mut log,
        );
        assert_eq!(l.other_system_positions, 1);
        // 50_050 is older and 50_100 a repeat: dropped; 1_000 is 49 s back: a reboot.
        assert_eq!(l.own_out_of_order, 2);
        assert_eq!(l.own.as_ref().unwrap().pos.time_boot_ms, 1_000);
        assert_eq!(l.peers, [(from.clone(), 0.5)]);
        // Peers time out, and a full list makes room for a new one.
        for k in 0..MAX_PEERS as u16 {
            let p = Peer::udp(format!("127.0.0.1:{}", 1000 + k).parse().unwrap());
            l.add_peer(p, 1.0 + f64::from(k), &mut log);
        }
        assert_eq!(l.peers.len(), MAX_PEERS);
        assert!(!l.peers.iter().any(|p| p.0 == from), "the oldest gave way");
        l.add_peer(from.clone(), 30.0, &mut log);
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
        let mut engine = Engine::new(cfg.dms.clone()).unwrap();
        let r0 = Geodetic::new(48.0, 2.0, 1000.0).unwrap();
        let from = Peer::udp("127.0.0.1:9".parse().unwrap());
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
            l.event(t, Event::Own(pos, from.clone(), 1), &mut [], &mut log);
            let traffic = southbound_4840d6([intruder[0], intruder[1]], r0);
            l.event(t, Event::Traffic(vec![(traffic, 0.0)]), &mut [], &mut log);
            let v = l.cycle(t, &mut engine, &mut log).unwrap();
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
            if let Some(c) = engine.output().command {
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
        assert!(engine.dms().is_idle());
    }

    /// A co-altitude intruder reported in pressure altitude on a 1033 hPa day, with the
    /// ownship on GNSS: uncorrected it looks 165 m low (outside the 500 ft of AF2 and CF);
    /// the ownship's own transponder, or the QNH, puts it back level.
    #[test]
    fn pressure_altitudes_are_put_on_the_ownship_reference() {
        let r0 = Geodetic::new(48.0, 2.0, 1000.0).unwrap();
        let from = Peer::udp("127.0.0.1:9".parse().unwrap());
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
            let mut engine = Engine::new(cfg.dms.clone()).unwrap();
            let mut log = Vec::new();
            l.event(0.0, Event::Own(gnss, from.clone(), 1), &mut [], &mut log);
            let mut traffic = vec![(at(0x4840D6, 2500.0), 0.0)];
            if own_transponder {
                traffic.push((at(0x3C6444, 0.0), 0.0));
            }
            l.event(0.0, Event::Traffic(traffic), &mut [], &mut log);
            let v = l.cycle(0.1, &mut engine, &mut log).unwrap();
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

    /// The ownship's own transponder track (`--ownship-icao`) says its emitter category: the
    /// DMS takes its class (a light aircraft: its stall speed at least 20 m/s), says so in the
    /// log, and takes a later class in place of the first, over the configured settings.
    #[test]
    fn the_ownships_emitter_category_classes_it() {
        let r0 = Geodetic::new(48.0, 2.0, 1000.0).unwrap();
        let cfg = ServeConfig {
            tracks: TrackConfig {
                ownship_icao: Some(0x3C6444),
                ..TrackConfig::default()
            },
            ..ServeConfig::default()
        };
        let own = |class: Option<AircraftClass>| Update {
            icao: 0x3C6444,
            lat_lon_deg: Some((r0.lat_deg, r0.lon_deg)),
            altitude_m: Some(1000.0),
            ground_speed_m_s: Some(50.0),
            track_rad: Some(0.0),
            vertical_rate_m_s: Some(0.0),
            class,
            ..Update::default()
        };
        let mut l = Loop::new(&cfg, None);
        let mut engine = Engine::new(cfg.dms.clone()).unwrap();
        let mut log = Vec::new();
        let configured = cfg.dms.ownship.limits.stall_speed_m_s;
        // the ownship's report with `class` at `t`, a cycle 0.1 s later: the stall speed then
        let mut heard = |t: f64, class: Option<AircraftClass>| {
            l.event(t, Event::Traffic(vec![(own(class), t)]), &mut [], &mut log);
            l.cycle(t + 0.1, &mut engine, &mut log);
            engine.dms().config().ownship.limits.stall_speed_m_s
        };
        assert_eq!(heard(0.0, None), configured);
        assert_eq!(heard(1.0, Some(AircraftClass::Light)), 20.0);
        // a UAV's class sets no floor: back to the configured value
        assert_eq!(heard(2.0, Some(AircraftClass::Uav)), configured);
        let text = String::from_utf8(log).unwrap();
        assert!(
            text.contains(
                "ownship class light (its ADS-B emitter category): powered, stall speed 20 m/s"
            ),
            "{text}"
        );
    }

    /// Through the service's own publishing, on a loopback socket: the STATUSTEXT and the
    /// COLLISION of a head-on advisory name the action and the intruder, and agree with the
    /// output line of the same cycle and with the operator's log.
    #[test]
    fn the_mavlink_announcement_and_the_line_of_a_cycle_agree() {
        use vfrcas_formats::mavlink::{Message, Parser};
        let ground = UdpSocket::bind("127.0.0.1:0").unwrap();
        ground
            .set_read_timeout(Some(Duration::from_millis(500)))
            .unwrap();
        let cfg = ServeConfig {
            mavlink_to: vec![ground.local_addr().unwrap()],
            ..ServeConfig::default()
        };
        let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
        let mut l = Loop::new(&cfg, Some(Links::udp(sock, cfg.mavlink_to.clone())));
        let mut engine = Engine::new(cfg.dms.clone()).unwrap();
        let r0 = Geodetic::new(48.0, 2.0, 1000.0).unwrap();
        let from = Peer::udp("127.0.0.1:9".parse().unwrap());
        let mut log = Vec::new();
        l.event(0.0, Event::Own(own(1), from.clone(), 1), &mut [], &mut log);
        let traffic = southbound_4840d6([3000.0, 0.0], r0);
        l.event(0.0, Event::Traffic(vec![(traffic, 0.0)]), &mut [], &mut log);
        let v = l.cycle(0.0, &mut engine, &mut log).unwrap();
        assert_eq!(v["advisory"]["ra"], "right_right", "{v}");
        assert_eq!(v["advisory"]["intruder"], "4840D6", "{v}");
        let r = vfrcas_formats::advise::advised_report(&v).unwrap();
        let mut parser = Parser::new();
        let (mut text, mut collision) = (None, None);
        let mut buf = [0u8; 2048];
        while text.is_none() || collision.is_none() {
            let (n, _) = ground.recv_from(&mut buf).expect("the announcements came");
            for f in parser.push_datagram(&buf[..n]) {
                match f.message {
                    Message::StatusText(s) => text = Some(s),
                    Message::Collision(c) => collision = Some(c),
                    _ => {}
                }
            }
        }
        let text = text.unwrap();
        let expected = format!(
            "VFRCAS RA RIGHT RIGHT 4840D6 {} {:.0}S",
            r["encounter"]
                .as_str()
                .unwrap()
                .replace('_', " ")
                .to_uppercase(),
            r["time_to_collision_s"].as_f64().unwrap()
        );
        assert_eq!(text.text, expected);
        assert!(text
            .text
            .starts_with("VFRCAS RA RIGHT RIGHT 4840D6 HEAD ON"));
        assert_eq!(text.severity, 4);
        let log = String::from_utf8(log).unwrap();
        assert!(log.contains(&format!("advisory: {expected}")), "{log}");
        let c = collision.unwrap();
        assert_eq!((c.id, c.action, c.threat_level), (0x4840D6, 3, 2));
        assert_eq!(
            c.time_to_minimum_delta_s,
            r["time_to_cpa_s"].as_f64().unwrap() as f32
        );
        assert_eq!(
            c.horizontal_minimum_delta_m,
            r["horizontal_miss_m"].as_f64().unwrap() as f32
        );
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

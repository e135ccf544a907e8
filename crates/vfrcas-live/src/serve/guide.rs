//! The served autopilot: what its messages say about it (its HEARTBEAT, its fix, its
//! heading, its home), what the DMS is told of it, and the guidance sent to it in the message
//! it flies ([`super::autopilot`]); and the traffic information on traffic without altitude.

use std::collections::BTreeSet;
use std::io::Write;

use vfrcas_core::traffic::AircraftState;
use vfrcas_formats::mavlink::Message;

use super::autopilot::{self, Outgoing, Route, Vehicle};
use super::{collision_end, mavlink_out, Loop};
use crate::cycle::{Advice, Engine, HorizontalTraffic};
use crate::frame::{Centred, Frame, Local};
use crate::geodesy::Geodetic;

/// What the served autopilot says about itself, and what guidance has done with it.
#[derive(Debug, Default)]
pub(super) struct AutopilotState {
    /// Its HEARTBEAT, and when it was heard.
    vehicle: Option<(Vehicle, f64)>,
    /// GPS_RAW_INT's fix type, and when.
    gps_fix: Option<(u8, f64)>,
    /// The heading (rad) by source, in order of preference: ATTITUDE, GLOBAL_POSITION_INT's
    /// `hdg`, VFR_HUD; each with when it was heard.
    headings: [Option<(f64, f64)>; 3],
    /// The home altitude, from GLOBAL_POSITION_INT's altitude less its `relative_alt`, m.
    home_alt_m: Option<f64>,
    /// The message streams were asked for.
    /// When the message streams were last asked for, s.
    streams_requested_s: Option<f64>,
    /// Guidance: the route last told to the operator.
    route_told: Option<Route>,
    /// Guidance: its mode before vfrcas took it into its guided mode.
    mode_before: Option<u32>,
    /// Guidance: the mode the autopilot flew our guidance in (it went there from
    /// `mode_before`).
    mode_guided: Option<u32>,
    /// Guidance: someone else (the pilot, the ground station) changed the autopilot's mode
    /// while vfrcas guided it: nothing more is sent until this manoeuvre is over.
    overridden: bool,
    /// Guidance: a DO_REPOSITION was sent in this manoeuvre (the mode change it asks for is
    /// ours).
    repositioned: bool,
    /// Guidance is being sent.
    guiding: bool,
    /// The last command (COMMAND_INT) sent: when, and the heading it carried.
    last_command: Option<(f64, f64)>,
    /// Hover protection as told to the DMS.
    hover_told: Option<bool>,
    /// A hovering ownship's move is being sent as velocity targets.
    moving: bool,
    /// The autopilot refused MAV_CMD_GUIDED_CHANGE_HEADING: it is steered by repositions.
    heading_refused: bool,
}

/// A heading older than this is not used, s.
const HEADING_FRESH_S: f64 = 2.0;
/// Commands (COMMAND_INT) are sent again this often while guidance lasts, s.
const COMMAND_EVERY_S: f64 = 1.0;
/// A HEARTBEAT older than this says nothing of the autopilot any more, s.
const HEARTBEAT_FRESH_S: f64 = 3.0;
/// The hover floor is this far above the home altitude, m.
const HOVER_FLOOR_ABOVE_HOME_M: f64 = 10.0;

impl Loop<'_> {
    /// The served autopilot's state messages (feeds' [`Event::Autopilot`]); those of other
    /// systems are ignored.
    pub(super) fn autopilot_frame(
        &mut self,
        t: f64,
        f: &vfrcas_formats::mavlink::Frame,
        log: &mut dyn Write,
    ) {
        // the autopilot itself: not a camera, a gimbal or a companion of the same system
        if f.system_id != self.cfg.target_system || f.component_id != self.cfg.target_component {
            return;
        }
        let since = t - self.clock0_s;
        let a = &mut self.autopilot;
        match &f.message {
            Message::Heartbeat {
                mav_type,
                autopilot,
                base_mode,
                custom_mode,
                ..
            } => {
                let Some(v) =
                    Vehicle::from_heartbeat(*mav_type, *autopilot, *base_mode, *custom_mode)
                else {
                    return;
                };
                let before = a.vehicle.map(|(b, _)| b);
                if before.map(|b| (b.autopilot, b.airframe)) != Some((v.autopilot, v.airframe)) {
                    let _ = writeln!(
                        log,
                        "vfrcas serve: {since:.1} s: autopilot {:?}, {:?} (MAV_TYPE {mav_type}), mode {custom_mode}; guidance by {}",
                        v.autopilot,
                        v.airframe,
                        Route::of_vehicle_in_guided(&v).name()
                    );
                } else if before.map(|b| b.custom_mode) != Some(v.custom_mode) {
                    let _ = writeln!(
                        log,
                        "vfrcas serve: {since:.1} s: autopilot mode {} -> {custom_mode}{}",
                        before.map_or(0, |b| b.custom_mode),
                        if v.in_guided() { " (guided)" } else { "" }
                    );
                }
                a.vehicle = Some((v, t));
                // ArduCopter streams nothing until asked: ask while its positions do not come
                // (every 5 s; the first HEARTBEAT of a datagram may come before its sender is a
                // peer to send to)
                let positions = self.own.as_ref().is_some_and(|o| t - o.heard_s <= 3.0);
                let asked = a.streams_requested_s.is_some_and(|r| t - r < 5.0);
                if !positions && !asked && !self.peers.is_empty() {
                    a.streams_requested_s = Some(t);
                    // ArduCopter streams nothing until asked: the position and the GNSS fix
                    // at 5 and 1 Hz, the attitude at 5 Hz
                    let target = (self.cfg.target_system, self.cfg.target_component);
                    for (id, every) in [
                        (vfrcas_formats::mavlink::GLOBAL_POSITION_INT, 0.2),
                        (vfrcas_formats::mavlink::GPS_RAW_INT, 1.0),
                        (vfrcas_formats::mavlink::ATTITUDE, 0.2),
                    ] {
                        let c = autopilot::message_interval(id, every, target);
                        let frame = self.encoder.command_long(&c);
                        self.send(&frame);
                    }
                }
            }
            Message::GpsRaw(g) => a.gps_fix = Some((g.fix_type, t)),
            Message::Attitude(x) => {
                a.headings[0] = Some((f64::from(x.yaw_rad).rem_euclid(std::f64::consts::TAU), t))
            }
            Message::GlobalPosition(g) => {
                if let Some(x) = f.global_position_extra() {
                    a.headings[1] = x.heading_deg.map(|h| (h.to_radians(), t));
                    a.home_alt_m = Some(g.alt_msl_m - x.relative_alt_m);
                }
            }
            Message::VfrHud(h) => {
                a.headings[2] = Some((
                    f64::from(h.heading_deg)
                        .to_radians()
                        .rem_euclid(std::f64::consts::TAU),
                    t,
                ))
            }
            Message::CommandAck(ack) if ack.result != 0 => {
                let _ = writeln!(
                    log,
                    "vfrcas serve: {since:.1} s: autopilot refused command {}: MAV_RESULT {}",
                    ack.command, ack.result
                );
                // a Plane built without the guided slew commands (or refusing them): steer it by
                // repositions instead
                if ack.command == autopilot::MAV_CMD_GUIDED_CHANGE_HEADING && ack.result != 5 {
                    a.heading_refused = true;
                }
            }
            _ => {}
        }
    }

    /// The ownship's heading at `t` (rad), from the freshest source in order of preference.
    pub(super) fn heading_rad(&self, t: f64) -> Option<f64> {
        self.autopilot
            .headings
            .iter()
            .flatten()
            .find(|(_, heard)| t - heard <= HEADING_FRESH_S)
            .map(|(h, _)| *h)
    }

    /// Why the autopilot's position cannot be used, when it cannot: no GNSS fix (GPS_RAW_INT),
    /// or the 0, 0 that an autopilot without a fix reports.
    pub(super) fn no_fix(&self, t: f64) -> Option<String> {
        let stale = self.cfg.tracks.stale_after_s;
        if let Some((fix, _)) = self.autopilot.gps_fix.filter(|(_, h)| t - h <= stale) {
            if fix < 3 {
                return Some(format!("no 3D GNSS fix (GPS_RAW_INT fix type {fix})"));
            }
        }
        let o = self.own.as_ref()?;
        (o.pos.lat_deg == 0.0 && o.pos.lon_deg == 0.0)
            .then(|| "GLOBAL_POSITION_INT at latitude 0, longitude 0 (no fix)".to_string())
    }

    /// Tells the DMS what the vehicle's HEARTBEAT says: a multirotor or a helicopter can hover
    /// (its resolutions are then moves), and it must not descend to within 10 m of its home.
    pub(super) fn tell_dms_about_the_vehicle(&mut self, engine: &mut Engine, log: &mut dyn Write) {
        let heard = self.autopilot.vehicle.map(|(v, _)| v.airframe.can_hover());
        let hover = self.cfg.dms.hover.enabled || heard == Some(true);
        if self.autopilot.hover_told != Some(hover) {
            self.autopilot.hover_told = Some(hover);
            engine.dms_mut().set_can_hover(hover);
            if hover {
                let _ = writeln!(
                    log,
                    "vfrcas serve: hover protection on: below {} m/s the resolutions are moves",
                    self.cfg.dms.hover.below_speed_m_s
                );
            }
        }
        if let Some(home) = self.autopilot.home_alt_m {
            if self.cfg.dms.hover.floor_altitude_m.is_none() {
                engine
                    .dms_mut()
                    .set_hover_floor_altitude_m(Some(home + HOVER_FLOOR_ABOVE_HOME_M));
            }
        }
    }

    /// Traffic information on traffic without altitude: a STATUSTEXT at its onset and a
    /// COLLISION report (threat low, action report) every second while it lasts; threat none
    /// when it ends.
    pub(super) fn publish_horizontal(
        &mut self,
        t: f64,
        traffic: &[HorizontalTraffic],
        log: &mut dyn Write,
    ) {
        let since = t - self.clock0_s;
        let now: BTreeSet<String> = traffic
            .iter()
            .filter(|h| h.alert)
            .map(|h| h.id.clone())
            .collect();
        for h in traffic.iter().filter(|h| h.alert) {
            let onset = !self.horizontal_alerts.contains(&h.id);
            if onset {
                let text = mavlink_out::horizontal_text(h);
                let _ = writeln!(log, "vfrcas serve: {since:.1} s: traffic: {text}");
                let frame = self.encoder.status_text(4, &text);
                self.send(&frame);
            }
            let due = self
                .next_horizontal_collision_s
                .get(&h.id)
                .is_none_or(|&d| t >= d);
            if onset || due {
                (self.next_horizontal_collision_s).insert(h.id.clone(), t + 1.0);
                let frame = self
                    .encoder
                    .collision(&mavlink_out::horizontal_collision(h));
                self.send(&frame);
            }
        }
        for gone in self
            .horizontal_alerts
            .difference(&now)
            .cloned()
            .collect::<Vec<_>>()
        {
            let frame = self.encoder.collision(&collision_end(&gone));
            self.send(&frame);
        }
        self.next_horizontal_collision_s
            .retain(|id, _| now.contains(id));
        self.horizontal_alerts = now;
    }

    /// Guidance mode: the cycle's command or move, in the message that the served autopilot
    /// flies ([`autopilot`]), and its mode given back when the manoeuvre is over.
    pub(super) fn guide(
        &mut self,
        t: f64,
        advice: &Advice,
        here: Geodetic,
        own: &AircraftState,
        log: &mut dyn Write,
    ) {
        let since = t - self.clock0_s;
        let vehicle = self.heard_vehicle(t);
        let route = match Vehicle::route(vehicle.as_ref()) {
            _ if vehicle.is_none() && self.autopilot.vehicle.is_some() => Route::NotHeard,
            Route::ChangeHeading if self.autopilot.heading_refused => Route::Reposition,
            r => r,
        };
        let target = (self.cfg.target_system, self.cfg.target_component);
        let boot_ms = self.boot_ms(t);
        if advice.command.is_none() && advice.hover.is_none() {
            self.end_guidance(t, Some(here), log);
            return;
        }
        if self.autopilot.route_told != Some(route) {
            self.autopilot.route_told = Some(route);
            let _ = writeln!(
                log,
                "vfrcas serve: {since:.1} s: guidance by {}",
                route.name()
            );
        }
        if !std::mem::replace(&mut self.autopilot.guiding, true) {
            // the mode to give back, and to tell our mode changes from anyone else's by
            self.autopilot.mode_before = vehicle.map(|v| v.custom_mode);
        }
        if let (Some(before), Some(v)) = (self.autopilot.mode_before, vehicle) {
            if v.custom_mode != before {
                match self.autopilot.mode_guided {
                    // the change our DO_REPOSITION asked for
                    None if self.autopilot.repositioned => {
                        self.autopilot.mode_guided = Some(v.custom_mode)
                    }
                    Some(g) if g == v.custom_mode => {}
                    _ if !self.autopilot.overridden => {
                        self.autopilot.overridden = true;
                        let _ = writeln!(
                            log,
                            "vfrcas serve: {since:.1} s: the autopilot's mode went from {} to {} by someone else: no more guidance until this manoeuvre is over",
                            self.autopilot.mode_guided.unwrap_or(before),
                            v.custom_mode
                        );
                    }
                    _ => {}
                }
            }
        }
        if self.autopilot.overridden {
            return;
        }
        let reference = here;
        let heading = advice.command.map(|c| c.heading_rad);
        let due = |last: Option<(f64, f64)>, h: Option<f64>| {
            last.is_none_or(|(when, sent)| {
                t - when >= COMMAND_EVERY_S
                    || h.is_some_and(|h| {
                        vfrcas_core::geometry::wrap_pi(h - sent).abs() > 1f64.to_radians()
                    })
            })
        };
        let out = match route {
            Route::PilotFlying | Route::Disarmed | Route::NotHeard => None,
            // a move is sent only to a vehicle that can fly it: not a fixed wing that the
            // configuration said could hover
            Route::PositionTarget
                if advice.hover.is_some() && vehicle.is_some_and(|v| !v.airframe.can_hover()) =>
            {
                None
            }
            Route::PositionTarget => match advice.hover {
                Some(m) => {
                    self.autopilot.moving = true;
                    Some(Outgoing::PositionTarget(autopilot::velocity_target(
                        reference,
                        m.velocity_m_s.to_array(),
                        boot_ms,
                        target,
                    )))
                }
                None => mavlink_out::guidance(
                    advice,
                    Frame::at(reference),
                    own,
                    self.cfg.guidance_lead_s,
                    boot_ms,
                    target,
                )
                .map(Outgoing::PositionTarget),
            },
            Route::ChangeHeading => match (heading, due(self.autopilot.last_command, heading)) {
                (Some(h), true) => {
                    self.autopilot.last_command = Some((t, h));
                    let bank = self.cfg.dms.ownship.limits.max_bank_rad;
                    let accel = vfrcas_core::geometry::G_M_S2 * bank.tan();
                    Some(Outgoing::CommandInt(autopilot::change_heading(
                        h, accel, target,
                    )))
                }
                _ => None,
            },
            Route::Reposition => {
                match due(self.autopilot.last_command, None) {
                    true => {
                        let point = match (advice.hover, heading) {
                            (Some(m), _) => {
                                let v = m.velocity_m_s;
                                Frame::<Centred>::at(reference).to_geodetic(Local::new([
                                    v.x * self.cfg.guidance_lead_s,
                                    v.y * self.cfg.guidance_lead_s,
                                    reference.alt_m + v.z * self.cfg.guidance_lead_s,
                                ]))
                            }
                            (None, Some(h)) => autopilot::reposition_point(reference, own, h),
                            (None, None) => return,
                        };
                        self.autopilot.last_command = Some((t, heading.unwrap_or(0.0)));
                        self.autopilot.repositioned = true;
                        // the speed to fly there (PX4, ArduRover): the move's, or the present
                        let speed = advice
                            .hover
                            .map_or(own.ground_speed_m_s(), |m| m.velocity_m_s.horizontal_norm());
                        Some(Outgoing::CommandInt(autopilot::reposition(
                            point, speed, target,
                        )))
                    }
                    false => None,
                }
            }
        };
        if let Some(m) = out {
            self.send_outgoing(&m);
        }
    }

    /// The served autopilot as its HEARTBEAT says, if heard in the last 3 s (after that the
    /// link is gone, and nothing is known of it).
    fn heard_vehicle(&self, t: f64) -> Option<Vehicle> {
        (self.autopilot.vehicle)
            .filter(|(_, heard)| t - heard <= HEARTBEAT_FRESH_S)
            .map(|(v, _)| v)
    }

    /// Our time since boot for the messages that carry one, ms.
    fn boot_ms(&self, t: f64) -> u32 {
        ((t - self.clock0_s) * 1000.0) as u32
    }

    /// The guidance is over (the manoeuvre has ended, or there is no usable cycle any more: no
    /// ownship, a cycle error): a move is stopped, and the mode vfrcas took is given back.
    pub(super) fn end_guidance(&mut self, t: f64, here: Option<Geodetic>, log: &mut dyn Write) {
        if !std::mem::take(&mut self.autopilot.guiding) {
            return;
        }
        let since = t - self.clock0_s;
        let vehicle = self.heard_vehicle(t);
        let route = Vehicle::route(vehicle.as_ref());
        let target = (self.cfg.target_system, self.cfg.target_component);
        let boot_ms = self.boot_ms(t);
        // (a velocity-only target's position is ignored)
        let here = here.unwrap_or(Geodetic {
            lat_deg: 0.0,
            lon_deg: 0.0,
            alt_m: 0.0,
        });
        self.autopilot.last_command = None;
        if std::mem::take(&mut self.autopilot.moving) && route == Route::PositionTarget {
            // a hovering ownship's move is over: stop it now, not at the autopilot's
            // setpoint timeout (ArduCopter GUID_TIMEOUT, 3 s)
            let stop = autopilot::velocity_target(here, [0.0; 3], boot_ms, target);
            self.send_outgoing(&Outgoing::PositionTarget(stop));
        }
        let guided_in = self.autopilot.mode_guided.take();
        let overridden = std::mem::take(&mut self.autopilot.overridden);
        self.autopilot.repositioned = false;
        let back = match (self.autopilot.mode_before.take(), vehicle) {
            // someone else changed the mode meanwhile (the pilot took RTL): theirs stands
            (Some(mode), Some(v))
                if overridden || guided_in.is_some_and(|g| g != v.custom_mode) =>
            {
                let _ = writeln!(
                    log,
                    "vfrcas serve: {since:.1} s: guidance over: the autopilot left its guided mode for mode {} meanwhile; mode {mode} not given back",
                    v.custom_mode
                );
                None
            }
            (Some(mode), Some(v)) if mode != v.custom_mode => {
                let _ = writeln!(
                    log,
                    "vfrcas serve: {since:.1} s: guidance over: autopilot back to mode {mode}"
                );
                Some(Outgoing::CommandLong(autopilot::set_mode(&v, mode, target)))
            }
            // a Plane left in GUIDED on a heading: back to its guided point
            _ if route == Route::ChangeHeading => {
                let mut c = autopilot::change_heading(0.0, 0.0, target);
                c.params[0] = 2.0;
                Some(Outgoing::CommandInt(c))
            }
            _ => None,
        };
        if let Some(m) = back {
            self.send_outgoing(&m);
        }
    }

    pub(super) fn send_outgoing(&mut self, m: &Outgoing) {
        let frame = match m {
            Outgoing::PositionTarget(p) => self.encoder.position_target(p),
            Outgoing::CommandInt(c) => self.encoder.command_int(c),
            Outgoing::CommandLong(c) => self.encoder.command_long(c),
        };
        self.send(&frame);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::serve::feeds::Event;
    use crate::serve::link::Peer;
    use crate::serve::{Mode, ServeConfig};
    use vfrcas_formats::feed::Update;
    use vfrcas_formats::mavlink::{Encoder, GlobalPosition, Parser};

    /// An ArduPlane HEARTBEAT (armed) in `mode`, as the parser gives it.
    fn heartbeat(mode: u32) -> vfrcas_formats::mavlink::Frame {
        let bytes = Encoder::new(1, 1).heartbeat_of(1, 3, 0x81, mode);
        Parser::new().push(&bytes).remove(0)
    }

    /// A Plane in AUTO taken into GUIDED by vfrcas for a head-on intruder, then switched to
    /// RTL by someone else mid-manoeuvre: vfrcas stops guiding it, and does not give AUTO back
    /// when the manoeuvre ends. Without the switch, AUTO is given back.
    #[test]
    fn a_mode_someone_else_chose_stands() {
        for pilot_takes_rtl in [true, false] {
            let cfg = ServeConfig {
                mode: Mode::Guidance,
                ..ServeConfig::default()
            };
            let mut l = Loop::new(&cfg, None);
            let mut engine = Engine::new(cfg.dms.clone()).unwrap();
            let r0 = Geodetic::new(48.0, 2.0, 1000.0).unwrap();
            let from = Peer::udp("127.0.0.1:9".parse().unwrap());
            let (mut own, mut heading, speed, dt) = ([0.0f64, 0.0], 0.0f64, 25.0, 0.2);
            let mut mode = 10u32;
            let mut log = Vec::new();
            let mut overridden_at = None;
            for k in 0..1500 {
                let t = k as f64 * dt;
                // the simulated Plane: into GUIDED once repositioned, to RTL at 20 s if asked
                if l.autopilot.repositioned && mode == 10 {
                    mode = 15;
                }
                if pilot_takes_rtl && t >= 20.0 && mode == 15 {
                    mode = 11;
                }
                if k % 5 == 0 {
                    l.event(
                        t,
                        Event::Autopilot(Box::new(heartbeat(mode))),
                        &mut [],
                        &mut log,
                    );
                }
                let g = Geodetic::from_local([own[0], own[1], 1000.0], r0);
                let pos = GlobalPosition {
                    time_boot_ms: (t * 1000.0) as u32 + 1,
                    lat_deg: g.lat_deg,
                    lon_deg: g.lon_deg,
                    alt_msl_m: 1000.0,
                    vel_neu_m_s: [speed * heading.cos(), speed * heading.sin(), 0.0],
                };
                l.event(t, Event::Own(pos, from.clone(), 1), &mut [], &mut log);
                let gi = Geodetic::from_local([2500.0 - 40.0 * t, 0.0, 1000.0], r0);
                let traffic = Update {
                    icao: 0x4840D6,
                    lat_lon_deg: Some((gi.lat_deg, gi.lon_deg)),
                    altitude_m: Some(1000.0),
                    ground_speed_m_s: Some(40.0),
                    track_rad: Some(std::f64::consts::PI),
                    vertical_rate_m_s: Some(0.0),
                    ..Update::default()
                };
                l.event(t, Event::Traffic(vec![(traffic, 0.0)]), &mut [], &mut log);
                l.cycle(t, &mut engine, &mut log);
                if l.autopilot.overridden {
                    overridden_at.get_or_insert(t);
                }
                // it flies the DMS's heading in GUIDED, straight otherwise (AUTO, RTL)
                if mode == 15 {
                    if let Some(c) = engine.output().command {
                        heading += c.guidance_rate_rad_s * dt;
                    }
                }
                own[0] += speed * heading.cos() * dt;
                own[1] += speed * heading.sin() * dt;
            }
            let log = String::from_utf8(log).unwrap();
            assert!(
                log.contains("guidance by COMMAND_INT MAV_CMD_DO_REPOSITION"),
                "{log}"
            );
            if pilot_takes_rtl {
                let at = overridden_at.expect("the override is seen");
                assert!((20.0..22.0).contains(&at), "{at}");
                assert!(log.contains("by someone else"), "{log}");
                assert!(!log.contains("back to mode 10"), "{log}");
            } else {
                assert_eq!(overridden_at, None);
                assert!(
                    log.contains("guidance over: autopilot back to mode 10"),
                    "{log}"
                );
            }
        }
    }
}

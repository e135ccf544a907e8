//! What the DMS commands each cycle: the guidance an autopilot or a pilot follows.

use serde::{Deserialize, Serialize};

use super::manoeuvre::{Event, ManoeuvreKind};
use super::{guidance, Advisory, CycleOutput, Dms, State};
use super::{CAPTURE_HEADING_TOLERANCE_RAD, CAPTURE_LOOKAHEAD_S};
use crate::geometry::{right_unit, wrap_pi};
use crate::traffic::{AircraftState, Intruder};

/// An orbit's final leg is flown on the original track's heading when the orbit ends within
/// this of it, rad (10 degrees); otherwise on the heading it ends on.
const ORBIT_SNAP_RAD: f64 = 10.0 * std::f64::consts::PI / 180.0;

/// What the manoeuvre in progress commands this cycle (its plan is [`Dms::plan`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Command {
    /// Which segment of the plan is flown (0-based).
    pub segment: usize,
    /// The plan's heading rate now (its feed-forward), rad/s, positive right.
    pub heading_rate_rad_s: f64,
    /// The guidance rate for an autopilot that follows a heading rate: the plan's rate plus
    /// `heading_gain_1_s` times the heading error, within the maximum rate (eq. 4), rad/s.
    pub guidance_rate_rad_s: f64,
    /// The heading the plan says the aircraft should have now, rad in `[0, 2 pi)`.
    pub heading_rad: f64,
    /// Time since the plan started, s.
    pub elapsed_s: f64,
    /// The plan started this cycle.
    pub started: bool,
    /// The original track's heading, rad.
    pub track_heading_rad: f64,
    /// Cross-track distance from the original track, m, positive to the right.
    pub cross_track_m: f64,
    /// What the command is: a plan's segment, the parallel hold before the return, or the
    /// capture of the original track after it.
    pub guidance: Guidance,
    /// The vertical speed to fly with the plan (a vertical escape, dms/vertical.rs), m/s,
    /// positive up; `None`: no vertical command (the aircraft flies its own vertical profile,
    /// and levels off after a vertical escape).
    pub vertical_speed_m_s: Option<f64>,
}

impl Command {
    /// A command with no plan behind it (the parallel hold or the track capture): hold
    /// `heading_rad`, turning at `guidance_rate_rad_s` towards it.
    pub(super) fn steady(
        guidance: Guidance,
        heading_rad: f64,
        guidance_rate_rad_s: f64,
        track_heading_rad: f64,
        cross_track_m: f64,
    ) -> Self {
        Self {
            segment: 0,
            heading_rate_rad_s: 0.0,
            guidance_rate_rad_s,
            heading_rad: crate::geometry::wrap_two_pi(heading_rad),
            elapsed_s: 0.0,
            started: false,
            track_heading_rad,
            cross_track_m,
            guidance,
            vertical_speed_m_s: None,
        }
    }
}

/// The phases of the guidance a [`Command`] gives.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Guidance {
    /// A segment of the plan in [`Dms::plan`].
    Plan,
    /// The avoidance manoeuvre has ended; a heading parallel to the original track is held
    /// until the return is clear of traffic.
    Parallel,
    /// The return has ended; the original track is captured (heading
    /// `track - atan(e / (V t_L))`, `t_L` = 8 s) until within the return tolerance and aligned,
    /// so that an autopilot that only follows the commands ends on the track.
    Capture,
}

impl Dms {
    /// This cycle's command (`out.command`) from the phase: the plan's heading and rate with
    /// the heading feedback, the parallel leg, or the track capture (which ends here once
    /// aligned); the served advisory while a plan is flown. The command is recorded for the
    /// delayed follower's model (`guidance::PublishedRates`).
    pub(super) fn publish_command(
        &mut self,
        t_s: f64,
        own: &AircraftState,
        intruders: &[Intruder],
        seen: usize,
        started: bool,
        out: &mut CycleOutput,
    ) {
        let max_rate = self.performance(self.turn_speed_m_s(own)).1;
        // The feedback compares the commanded heading with the heading the follower will have
        // when this command reaches it: the heading now plus what it still has to fly of the
        // commands published over the last response delay (a Smith predictor,
        // dms/guidance.rs). The delay is then outside the loop, and the nominal gain holds
        // behind any delay; without one, the heading now.
        let gain = self.cfg.manoeuvre.heading_gain_1_s;
        let ahead = own.heading_rad()
            + (self.published).pending_rad(t_s, self.cfg.ownship.response_delay_s);
        let guidance = |rate: f64, heading: f64| {
            (rate + gain * wrap_pi(heading - ahead)).clamp(-max_rate, max_rate)
        };
        if let Some(a) = self.state.active() {
            if a.plan.kind != ManoeuvreKind::Return {
                let idx = intruders[..seen].iter().position(|x| x.id == a.target_id);
                if idx.is_none() {
                    out.coasting_target = Some(a.target_id.clone());
                }
                out.advisory = Advisory {
                    intruder: idx,
                    ra: a.ra,
                    rule: a.rule,
                    encounter: a.encounter,
                };
            }
            let seg = a.plan.segments[a.segment];
            let dt = t_s - a.segment_start_t_s;
            let (origin, track_heading) = self.track.unwrap_or((own.pos_m, own.heading_rad()));
            // T4 is flown "parallel to the global trajectory" (Section 5.1.1): on the final leg
            // the original track's heading, even for a manoeuvre that began during a return.
            // Not after an orbit that did not begin on the track's heading (a revision behind
            // a delay begins where the published commands leave the follower): a right orbit
            // begun 55 degrees right of the track ends there, and its final leg holds that
            // heading, the path the verification flew, instead of a 55 degree step back that
            // neither the plan nor the check had (the return follows, verified).
            let orbit_off_track = a.plan.kind == ManoeuvreKind::Circle
                && wrap_pi(a.segment_start_heading_rad - track_heading).abs() > ORBIT_SNAP_RAD;
            let final_leg = seg.until == Some(Event::Resolved)
                && a.segment + 1 == a.plan.segments.len()
                && a.plan.kind != ManoeuvreKind::Escape
                && !orbit_off_track;
            let heading = if final_leg && self.track.is_some() {
                track_heading
            } else {
                a.segment_start_heading_rad + seg.heading_rate_rad_s * dt
            };
            out.command = Some(Command {
                segment: a.segment,
                heading_rate_rad_s: seg.heading_rate_rad_s,
                guidance_rate_rad_s: guidance(seg.heading_rate_rad_s, heading),
                heading_rad: crate::geometry::wrap_two_pi(heading),
                elapsed_s: t_s - a.start_t_s,
                started,
                track_heading_rad: track_heading,
                cross_track_m: (own.pos_m - origin).dot(right_unit(track_heading)),
                guidance: Guidance::Plan,
                vertical_speed_m_s: a.plan.vertical.map(|v| v.rate_m_s),
            });
        } else if let (State::AwaitingReturn, Some((origin, track_heading))) =
            (&self.state, self.track)
        {
            let e = (own.pos_m - origin).dot(right_unit(track_heading));
            out.command = Some(Command::steady(
                Guidance::Parallel,
                track_heading,
                guidance(0.0, track_heading),
                track_heading,
                e,
            ));
        } else if let (State::Capturing, Some((origin, track_heading))) = (&self.state, self.track)
        {
            let e = (own.pos_m - origin).dot(right_unit(track_heading));
            let v = own.ground_speed_m_s().max(1.0);
            let lookahead_s = guidance::capture_lookahead_s(
                CAPTURE_LOOKAHEAD_S,
                self.cfg.ownship.response_delay_s,
            );
            let heading = track_heading - (e / (v * lookahead_s)).atan();
            let aligned =
                wrap_pi(own.heading_rad() - track_heading).abs() < CAPTURE_HEADING_TOLERANCE_RAD;
            if e.abs() < self.cfg.manoeuvre.return_tolerance_m && aligned {
                self.state = State::Idle;
                self.track = None;
                out.command = None;
            } else {
                out.command = Some(Command::steady(
                    Guidance::Capture,
                    heading,
                    guidance(0.0, heading),
                    track_heading,
                    e,
                ));
            }
        } else {
            out.command = None;
        }
        self.published.push_command(
            t_s,
            out.command
                .map_or((0.0, false), |c| (c.guidance_rate_rad_s, c.started)),
            out.command.map(|c| c.heading_rad),
            (&self.cfg.ownship.limits, self.turn_speed_m_s(own)),
            self.cfg.ownship.response_delay_s,
        );
    }
}

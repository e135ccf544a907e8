//! Layer 4, the avoidance manoeuvre generator (Sections 4.4, 5.1, 5.2): the head-on /
//! overtaking manoeuvre (eq. 7), RSL (eq. 8), RS-LS, the circle (eq. 9-11) and the return to
//! the original track, each as a heading-rate signal made of segments.

use crate::aircraft::{max_heading_rate_rad_s, AircraftLimits};
use crate::geometry::{heading_unit, right_unit, Vec3};
use crate::traffic::AircraftState;
use serde::{Deserialize, Serialize};
use std::f64::consts::{FRAC_PI_2, PI, TAU};
use thiserror::Error;

/// The kinds of manoeuvre.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ManoeuvreKind {
    /// Head-on manoeuvre of Figure 9 (eq. 7).
    HeadOn,
    /// The same shape for overtaking (Section 5.1.1).
    Overtaking,
    /// Right-Straight-Left, timed from the initial intruder state (eq. 8).
    Rsl,
    /// Right-Straight then Left-Straight, ended by NF and RF from the latest intruder state.
    RsLs,
    /// A full turn, then straight (eq. 9-11).
    Circle,
    /// The head-on shape flown by a stand-on aircraft as a last resort.
    LastResort,
    /// Back onto the original track after the conflict is resolved.
    Return,
    /// A resolution sized by verification (`dms/verify.rs`): an optional wait, a turn by the
    /// heading change that keeps the protection volume, then that heading until resolved.
    Escape,
}

impl ManoeuvreKind {
    /// The name used on the wire.
    pub fn name(self) -> &'static str {
        match self {
            ManoeuvreKind::HeadOn => "head_on",
            ManoeuvreKind::Overtaking => "overtaking",
            ManoeuvreKind::Rsl => "rsl",
            ManoeuvreKind::RsLs => "rs_ls",
            ManoeuvreKind::Circle => "circle",
            ManoeuvreKind::LastResort => "last_resort",
            ManoeuvreKind::Return => "return",
            ManoeuvreKind::Escape => "escape",
        }
    }
}

/// Average or exaggerated manoeuvre (Section 5.2.1).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Style {
    /// `dpsi = pi/4`, 50-75 % of the maximum heading rate.
    Average,
    /// `dpsi = pi/3`, 75-100 % of the maximum heading rate.
    Exaggerated,
}

/// How the style is chosen.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StyleChoice {
    /// Average when the time to collision exceeds `average_min_time_to_collision_s`,
    /// exaggerated otherwise (Section 5.2.1).
    #[default]
    Auto,
    /// Always average.
    Average,
    /// Always exaggerated.
    Exaggerated,
}

/// Which manoeuvre gives way to traffic converging from the right.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ConvergingManoeuvre {
    /// RSL, timed from the intruder's state when it starts.
    Rsl,
    /// RS-LS, ended by NF and RF from the intruder's latest state.
    #[default]
    RsLs,
}

/// Settings of the manoeuvre generator.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ManoeuvreConfig {
    /// Generate manoeuvres at all (layer 4). Off for an advisory-only system (Class 0 / 1).
    pub enabled: bool,
    /// Average or exaggerated.
    pub style: StyleChoice,
    /// The average style is chosen while the time to collision is above this, s (paper: 20).
    pub average_min_time_to_collision_s: f64,
    /// Heading change of the average style, rad (paper: pi/4).
    pub average_heading_change_rad: f64,
    /// Heading change of the exaggerated style, rad (paper: pi/3).
    pub exaggerated_heading_change_rad: f64,
    /// Heading-rate fractions of the maximum for the average style, [single, double] advisory
    /// (the paper's range is 50-75 %).
    pub average_rate_fraction: [f64; 2],
    /// Heading-rate fractions for the exaggerated style, [single, double] (paper: 75-100 %).
    pub exaggerated_rate_fraction: [f64; 2],
    /// A fixed fraction of the maximum heading rate, overriding the style's (Section 6.2: 0.8).
    pub heading_rate_fraction: Option<f64>,
    /// Clearance distance `d_c` from the expected collision point (eq. 7), m.
    pub clearance_m: f64,
    /// Minimum clearance `d_c(min)` that separates RSL / RS-LS from the circle (eq. 9-10), m.
    pub circle_min_clearance_m: f64,
    /// Manoeuvre time `T_m`, s (Section 6.1: 50).
    pub manoeuvre_time_s: f64,
    /// RS-LS part times `T_m1 = T_m2`, s.
    pub rs_ls_part_time_s: f64,
    /// RSL or RS-LS for converging traffic.
    pub converging: ConvergingManoeuvre,
    /// A manoeuvre starts when CF is set and the time to collision is at most this, s.
    pub trigger_time_s: f64,
    /// After `T_4` the aircraft keeps flying parallel for at most this long while RF is not set, s.
    pub max_resolve_wait_s: f64,
    /// Heading change of the return onto the original track, rad.
    pub return_heading_change_rad: f64,
    /// No return is flown within this cross-track distance of the original track, m.
    pub return_tolerance_m: f64,
    /// Sample time `T_s` of the trajectory profiles (eq. 13), s.
    pub sample_time_s: f64,
    /// Gain of the guidance rate: `commanded rate = plan rate + K (planned heading - heading)`,
    /// so an autopilot that follows a heading rate stays on the plan, 1/s.
    pub heading_gain_1_s: f64,
    /// The plan counts as not flown when the ownship's heading is this far from the commanded
    /// heading of `response_delay_s` ago ... rad.
    pub not_flown_heading_rad: f64,
    /// ... for this long without a break, s: the plan is then dropped and the traffic judged
    /// afresh from the present state.
    pub not_flown_time_s: f64,
}

impl Default for ManoeuvreConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            style: StyleChoice::Auto,
            average_min_time_to_collision_s: 20.0,
            average_heading_change_rad: PI / 4.0,
            exaggerated_heading_change_rad: PI / 3.0,
            average_rate_fraction: [0.5, 0.75],
            exaggerated_rate_fraction: [0.75, 1.0],
            heading_rate_fraction: None,
            clearance_m: 500.0,
            circle_min_clearance_m: 500.0,
            manoeuvre_time_s: 50.0,
            rs_ls_part_time_s: 30.0,
            converging: ConvergingManoeuvre::RsLs,
            trigger_time_s: 40.0,
            max_resolve_wait_s: 60.0,
            return_heading_change_rad: PI / 4.0,
            return_tolerance_m: 5.0,
            sample_time_s: 0.2,
            heading_gain_1_s: 0.5,
            not_flown_heading_rad: 0.6,
            not_flown_time_s: 15.0,
        }
    }
}

/// What ends a segment early.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Event {
    /// The target reaches the beam on the given side (-1: 9 o'clock, the paper's NF; +1: 3 o'clock).
    Beam(i8),
    /// The encounter is resolved (RF).
    Resolved,
}

/// One piece of the heading-rate signal: a constant rate for a time, or until an event.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Segment {
    /// Heading rate, rad/s, positive to the right.
    pub heading_rate_rad_s: f64,
    /// Planned duration, s (for an event segment, the predicted time to the event).
    pub duration_s: f64,
    /// The event that ends it, if any.
    pub until: Option<Event>,
    /// The longest it can last, s (equal to the duration for a timed segment).
    pub cap_s: f64,
}

impl Segment {
    /// Straight on for `duration_s` (a delayed follower that has not begun the plan).
    pub fn wait(duration_s: f64) -> Self {
        Self::timed(0.0, duration_s)
    }

    /// `rate` for `duration_s`.
    pub(super) fn timed(rate: f64, duration_s: f64) -> Self {
        Self {
            heading_rate_rad_s: rate,
            duration_s,
            until: None,
            cap_s: duration_s,
        }
    }

    /// The final leg `T_4`: straight, parallel to the track, until RF, at most `max_wait_s`
    /// longer than planned.
    pub(super) fn until_resolved(duration_s: f64, max_wait_s: f64) -> Self {
        Self {
            heading_rate_rad_s: 0.0,
            duration_s,
            until: Some(Event::Resolved),
            cap_s: duration_s + max_wait_s,
        }
    }
}

/// The numbers of eq. 8 (RSL / RS-LS), for reports and tests.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ApproachGeometry {
    /// Intruder range projected on the turn-side axis, `R_y0`, m.
    pub ry0_m: f64,
    /// Intruder range projected on the track, `R_x0`, m.
    pub rx0_m: f64,
    /// Intruder speed towards the track, `V_b cos(theta_b)`, m/s.
    pub closing_speed_m_s: f64,
    /// Intruder speed along the track, `V_c sin(theta_c)`, m/s.
    pub along_speed_m_s: f64,
    /// `d_b1 = V_b cos(theta_b) T_1`, m.
    pub d_b1_m: f64,
    /// `d_ub2 = R_y0 - (R + d_b1)`, m.
    pub d_ub2_m: f64,
    /// `d_c1 = (T_t / 4) V_c sin(theta_c)` (eq. 10), m.
    pub d_c1_m: f64,
    /// The right-hand side of eq. 10, `R + d_c(min) - d_c1`, m.
    pub circle_limit_m: f64,
}

/// A planned manoeuvre.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    /// Its kind.
    pub kind: ManoeuvreKind,
    /// +1 turns right first, -1 left first.
    pub direction: i8,
    /// Average or exaggerated.
    pub style: Style,
    /// The turn rate `psi_dot_1` (a magnitude), rad/s.
    pub heading_rate_rad_s: f64,
    /// The first turn's heading change `dpsi_T1` (a magnitude), rad.
    pub heading_change_rad: f64,
    /// Turn radius `R = V / psi_dot_1` (eq. 3), m.
    pub turn_radius_m: f64,
    /// Speed the plan is made for, m/s.
    pub speed_m_s: f64,
    /// The paper's periods: T1, T2, T3, T4 (Tt, T4 for the circle), s.
    pub periods_s: Vec<f64>,
    /// Total planned time `T_m`, s.
    pub manoeuvre_time_s: f64,
    /// The heading-rate signal as segments.
    pub segments: Vec<Segment>,
    /// Eq. 8 / eq. 10 numbers, for the approach manoeuvres.
    pub approach: Option<ApproachGeometry>,
    /// The climb or descent flown with it (a vertical escape, dms/vertical.rs), if any.
    #[serde(default)]
    pub vertical: Option<super::vertical::Vertical>,
}

impl Plan {
    /// The discretised heading-rate signal `[psi_dot(0) .. psi_dot(n)]`, `n = T_m / T_s`
    /// (eq. 14), with each event segment at its planned duration. Each sample is the mean rate
    /// over its step, `(psi((k+1) T_s) - psi(k T_s)) / T_s`, so Euler's method (eq. 13) on it
    /// meets the planned heading exactly at every sample time, even where a turn ends between
    /// two samples.
    pub fn heading_rate_signal(&self, sample_time_s: f64) -> Vec<f64> {
        if sample_time_s.is_nan() || sample_time_s <= 0.0 || !self.manoeuvre_time_s.is_finite() {
            return Vec::new();
        }
        let n = (self.manoeuvre_time_s / sample_time_s).round() as usize;
        (0..=n)
            .map(|k| {
                let t = k as f64 * sample_time_s;
                (self.heading_change_at(t + sample_time_s) - self.heading_change_at(t))
                    / sample_time_s
            })
            .collect()
    }

    /// The planned heading change from the start to time `t_s` (the integral of the signal,
    /// event segments at their planned durations), rad.
    pub fn heading_change_at(&self, t_s: f64) -> f64 {
        let (mut start, mut change) = (0.0, 0.0);
        for s in &self.segments {
            let dt = (t_s - start).clamp(0.0, s.duration_s);
            change += s.heading_rate_rad_s * dt;
            start += s.duration_s;
        }
        change
    }

    /// The planned heading rate at time `t_s` after the start (event segments at their planned
    /// durations; zero after the end).
    pub fn planned_rate_at(&self, t_s: f64) -> f64 {
        let mut start = 0.0;
        for s in &self.segments {
            if t_s < start + s.duration_s {
                return s.heading_rate_rad_s;
            }
            start += s.duration_s;
        }
        0.0
    }

    /// Planned positions every `dt_s` for `horizon_s`, flying the plan at constant speed from
    /// `start` (eq. 12 integrated exactly: each piece of constant rate between a segment's
    /// boundaries and a sample is an arc or a straight line; event segments at their planned
    /// durations, straight on after the end).
    pub fn path(
        &self,
        start_pos_m: Vec3,
        heading_rad: f64,
        dt_s: f64,
        horizon_s: f64,
        out: &mut Vec<Vec3>,
    ) {
        out.clear();
        let mut p = start_pos_m;
        let steps = if dt_s > 0.0 {
            (horizon_s / dt_s).ceil().min(10_000.0) as usize
        } else {
            0
        };
        out.push(p);
        let v = self.speed_m_s;
        let mut segs = self.segments.iter();
        let mut seg = segs.next();
        // time left in the current segment
        let mut left = seg.map_or(f64::INFINITY, |s| s.duration_s);
        let (mut sin, mut cos) = heading_rad.sin_cos();
        // the rotation of the last piece turned, by its rate and duration (a run of whole
        // steps at one rate rotates the heading by the same angle each time)
        let mut rotation = (f64::NAN, f64::NAN, 0.0, 1.0);
        for _ in 0..steps {
            let mut todo = dt_s;
            while todo > 0.0 {
                while left <= 0.0 {
                    seg = segs.next();
                    left = seg.map_or(f64::INFINITY, |s| s.duration_s);
                }
                let rate = seg.map_or(0.0, |s| s.heading_rate_rad_s);
                let tau = todo.min(left);
                if rate == 0.0 {
                    p = p + Vec3::new(cos, sin, 0.0) * (v * tau);
                } else {
                    if (rotation.0, rotation.1) != (rate, tau) {
                        let (sd, cd) = (rate * tau).sin_cos();
                        rotation = (rate, tau, sd, cd);
                    }
                    let (sd, cd) = (rotation.2, rotation.3);
                    let (s1, c1) = (sin * cd + cos * sd, cos * cd - sin * sd);
                    let k = v / rate;
                    p = p + Vec3::new(k * (s1 - sin), -k * (c1 - cos), 0.0);
                    (sin, cos) = (s1, c1);
                }
                todo -= tau;
                left -= tau;
            }
            out.push(p);
        }
    }
}

/// Why a manoeuvre could not be planned.
#[derive(Clone, Debug, Error, PartialEq)]
#[non_exhaustive]
pub enum PlanError {
    /// The aircraft cannot turn at this speed (at or below the turn stall speed, or zero).
    #[error("cannot turn at {speed_m_s} m/s: usable bank is {bank_rad} rad (check the speed and stall speed)")]
    CannotTurn {
        /// Ground speed.
        speed_m_s: f64,
        /// Usable bank angle.
        bank_rad: f64,
    },
    /// A configured value is out of range.
    #[error("{field} = {value} is out of range: {reason}")]
    Parameter {
        /// Which parameter.
        field: &'static str,
        /// Its value.
        value: f64,
        /// What it must be.
        reason: &'static str,
    },
}

/// The turn the plan uses: style, rate fraction, heading change.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TurnChoice {
    /// Style.
    pub style: Style,
    /// Heading rate `psi_dot_1`, rad/s.
    pub heading_rate_rad_s: f64,
    /// Heading change of the head-on shape, rad.
    pub heading_change_rad: f64,
}

/// The maximum heading rate of eq. 4 at the usable bank (eq. 6), rad/s; an error when the
/// aircraft cannot turn at this speed.
pub fn usable_heading_rate_rad_s(
    speed_m_s: f64,
    limits: &AircraftLimits,
) -> Result<f64, PlanError> {
    let bank = limits.usable_bank_rad(speed_m_s);
    can_turn(speed_m_s, bank)?;
    Ok(max_heading_rate_rad_s(speed_m_s, bank))
}

/// Refuses a turn at `speed_m_s` with the usable bank `bank_rad` (eq. 6) when there is none:
/// no speed, or no bank.
pub(super) fn can_turn(speed_m_s: f64, bank_rad: f64) -> Result<(), PlanError> {
    // written so that a NaN speed or bank also refuses
    if speed_m_s.is_nan() || speed_m_s <= 0.0 || bank_rad.is_nan() || bank_rad <= 1e-6 {
        return Err(PlanError::CannotTurn {
            speed_m_s,
            bank_rad,
        });
    }
    Ok(())
}

/// Chooses style and rate (Section 5.2.1): the maximum heading rate of eq. 4 at the usable
/// bank, times the style's fraction for a single or double advisory (or the override).
pub fn choose_turn(
    speed_m_s: f64,
    time_to_collision_s: Option<f64>,
    double: bool,
    limits: &AircraftLimits,
    cfg: &ManoeuvreConfig,
) -> Result<TurnChoice, PlanError> {
    let max_rate = usable_heading_rate_rad_s(speed_m_s, limits)?;
    let style = match cfg.style {
        StyleChoice::Average => Style::Average,
        StyleChoice::Exaggerated => Style::Exaggerated,
        StyleChoice::Auto => match time_to_collision_s {
            Some(tc) if tc <= cfg.average_min_time_to_collision_s => Style::Exaggerated,
            _ => Style::Average,
        },
    };
    let (fractions, dpsi) = match style {
        Style::Average => (cfg.average_rate_fraction, cfg.average_heading_change_rad),
        Style::Exaggerated => (
            cfg.exaggerated_rate_fraction,
            cfg.exaggerated_heading_change_rad,
        ),
    };
    let fraction = cfg
        .heading_rate_fraction
        .unwrap_or(fractions[usize::from(double)]);
    Ok(TurnChoice {
        style,
        heading_rate_rad_s: fraction * max_rate,
        heading_change_rad: dpsi,
    })
}

/// The head-on / overtaking manoeuvre (Figure 9, eq. 7):
/// `T_1 = T_3 = dpsi / psi_dot_1`, `R = V / psi_dot_1`,
/// `T_2 = (d_c - 2 R (1 - cos dpsi)) / (V sin dpsi)` (0 when the turns alone give `d_c`),
/// `T_4 = T_m - (T_1 + T_2 + T_3)`, ended by RF. `clearance_m` is the lateral displacement from
/// the ownship's track; for a clearance from the intruder pass [`eq7_displacement_m`].
pub fn head_on_plan(
    kind: ManoeuvreKind,
    direction: i8,
    speed_m_s: f64,
    turn: TurnChoice,
    clearance_m: f64,
    manoeuvre_time_s: f64,
    max_wait_s: f64,
) -> Result<Plan, PlanError> {
    let dpsi = turn.heading_change_rad;
    if !(dpsi > 0.0 && dpsi < FRAC_PI_2) {
        return Err(PlanError::Parameter {
            field: "heading_change_rad",
            value: dpsi,
            reason: "must be in (0, pi/2) so the aircraft never heads backwards",
        });
    }
    let rate = turn.heading_rate_rad_s;
    let r = speed_m_s / rate;
    let t1 = dpsi / rate;
    let t2 = ((clearance_m - 2.0 * r * (1.0 - dpsi.cos())) / (speed_m_s * dpsi.sin())).max(0.0);
    let t4 = (manoeuvre_time_s - (2.0 * t1 + t2)).max(0.0);
    let s = f64::from(direction.signum());
    Ok(Plan {
        kind,
        direction: direction.signum(),
        style: turn.style,
        heading_rate_rad_s: rate,
        heading_change_rad: dpsi,
        turn_radius_m: r,
        speed_m_s,
        periods_s: vec![t1, t2, t1, t4],
        manoeuvre_time_s: 2.0 * t1 + t2 + t4,
        segments: vec![
            Segment::timed(s * rate, t1),
            Segment::timed(0.0, t2),
            Segment::timed(-s * rate, t1),
            Segment::until_resolved(t4, max_wait_s),
        ],
        approach: None,
        vertical: None,
    })
}

/// A resolution candidate of the verification (`dms/verify.rs`): straight for `wait_s` (the
/// response delay of a last-resort check; 0 for a plan flown now), a turn to `direction` by
/// `heading_change_rad` at `rate`, then the new heading until resolved (at most `hold_s` plus
/// `max_wait_s`). Unlike the head-on shape the heading change may reach pi: turning away from
/// traffic that cannot be passed otherwise.
pub fn escape_plan(
    direction: i8,
    heading_change_rad: f64,
    turn: TurnChoice,
    speed_m_s: f64,
    wait_s: f64,
    hold_s: f64,
    max_wait_s: f64,
) -> Plan {
    let rate = turn.heading_rate_rad_s;
    let t1 = heading_change_rad / rate;
    let s = f64::from(direction.signum());
    let mut segments = Vec::with_capacity(3);
    if wait_s > 0.0 {
        segments.push(Segment::timed(0.0, wait_s));
    }
    segments.push(Segment::timed(s * rate, t1));
    segments.push(Segment::until_resolved(hold_s, max_wait_s));
    Plan {
        kind: ManoeuvreKind::Escape,
        direction: direction.signum(),
        style: turn.style,
        heading_rate_rad_s: rate,
        heading_change_rad,
        turn_radius_m: speed_m_s / rate,
        speed_m_s,
        periods_s: vec![t1, hold_s],
        manoeuvre_time_s: wait_s + t1 + hold_s,
        segments,
        approach: None,
        vertical: None,
    }
}

/// The lateral displacement `D_1 + D_2 + D_3` that eq. 7 must give for a clearance `d_c` from
/// the intruder, m. The paper measures `d_c` from the expected collision point; for an intruder
/// that will pass `intruder_lateral_m` to the right of the ownship's present track (negative:
/// left; the CPA's [`crate::traffic::Relative::lateral_cpa_m`]), the expected point is where the
/// intruder will be, so a turn to `direction` (+1 right) must move the ownship
/// `d_c + direction * intruder_lateral_m` off its track: more when it turns to the intruder's
/// side, less when it turns away. The clearance achieved is then `d_c` whatever the offset, and
/// continuous across the head-on offset case, where the side changes. At least 0 (an intruder
/// already more than `d_c` off on the other side needs no straight leg; eq. 7's `T_2` is then 0).
pub fn eq7_displacement_m(clearance_m: f64, direction: i8, intruder_lateral_m: f64) -> f64 {
    (clearance_m + f64::from(direction.signum()) * intruder_lateral_m).max(0.0)
}

/// The intruder in the ownship's track frame for a turn to `direction`: the inputs of eq. 8-10.
/// `R_x0` along the track, `R_y0` towards the turn side; `V_b cos(theta_b)` is the intruder's
/// speed towards the track, `V_c sin(theta_c)` its speed along the track.
pub fn approach_geometry(
    own: &AircraftState,
    intruder: &AircraftState,
    direction: i8,
    turn_radius_m: f64,
    t1_s: f64,
    circle_min_clearance_m: f64,
) -> ApproachGeometry {
    let psi0 = own.heading_rad();
    let fwd = heading_unit(psi0);
    let side = right_unit(psi0) * f64::from(direction.signum());
    let dp = intruder.pos_m - own.pos_m;
    let closing = -intruder.vel_m_s.dot(side);
    let along = intruder.vel_m_s.dot(fwd);
    let d_b1 = closing * t1_s;
    // The circle's quarter-turn time T_t/4 equals T_1 of a pi/2 turn at the same rate.
    let d_c1 = t1_s * along;
    ApproachGeometry {
        ry0_m: dp.dot(side),
        rx0_m: dp.dot(fwd),
        closing_speed_m_s: closing,
        along_speed_m_s: along,
        d_b1_m: d_b1,
        d_ub2_m: dp.dot(side) - (turn_radius_m + d_b1),
        d_c1_m: d_c1,
        circle_limit_m: turn_radius_m + circle_min_clearance_m - d_c1,
    }
}

/// The circle condition, eq. 10: `R_x0 <= R + d_c(min) - (T_t / 4) V_c sin(theta_c)`.
///
/// Section 6.2 prints `d_c1 = 455 m`; its own formula gives 327 m with `sin(theta_c)` (eq. 10)
/// and 405 m with `cos(theta_c)` (the text under Figure 24). With `theta_c` measured from the
/// y-axis, the intruder's speed along the x-axis is `V_c sin(theta_c)`, so eq. 10 (sin) is the
/// geometric one and is what this implements.
pub fn circle_required(g: &ApproachGeometry) -> bool {
    g.rx0_m <= g.circle_limit_m
}

/// RSL (Figure 13, eq. 8): `T_1 = T_3 = pi / (2 psi_dot_1)`,
/// `T_2 = d_ub2 / (V + V_b cos(theta_b))` with `d_ub2 = R_y0 - (R + d_b1)`,
/// `d_b1 = V_b cos(theta_b) T_1`, `T_4 = T_m - (T_1 + T_2 + T_3)`, ended by RF.
/// RS-LS has the same turns, but its straight parts end on NF (within `T_m1 - T_1`) and RF
/// (within `T_m2 - T_3`), so the intruder's latest state decides them (Section 5.2.3).
pub fn approach_plan(
    kind: ManoeuvreKind,
    direction: i8,
    own: &AircraftState,
    intruder: &AircraftState,
    turn: TurnChoice,
    cfg: &ManoeuvreConfig,
) -> Plan {
    let v = own.ground_speed_m_s();
    let rate = turn.heading_rate_rad_s;
    let r = v / rate;
    let t1 = FRAC_PI_2 / rate;
    let g = approach_geometry(own, intruder, direction, r, t1, cfg.circle_min_clearance_m);
    let denom = v + g.closing_speed_m_s;
    let t2 = if denom > 1e-9 {
        (g.d_ub2_m / denom).max(0.0)
    } else {
        0.0
    };
    let s = f64::from(direction.signum());
    let beam = Event::Beam(-direction.signum());
    let (segments, t4, total) = if kind == ManoeuvreKind::RsLs {
        let part = cfg.rs_ls_part_time_s.max(t1);
        let t2 = t2.min(part - t1);
        let t4 = part - t1;
        (
            vec![
                Segment::timed(s * rate, t1),
                Segment {
                    heading_rate_rad_s: 0.0,
                    duration_s: t2,
                    until: Some(beam),
                    cap_s: part - t1,
                },
                Segment::timed(-s * rate, t1),
                Segment::until_resolved(t4, cfg.max_resolve_wait_s),
            ],
            t4,
            t1 + t2 + part,
        )
    } else {
        let t4 = (cfg.manoeuvre_time_s - (2.0 * t1 + t2)).max(0.0);
        (
            vec![
                Segment::timed(s * rate, t1),
                Segment::timed(0.0, t2),
                Segment::timed(-s * rate, t1),
                Segment::until_resolved(t4, cfg.max_resolve_wait_s),
            ],
            t4,
            2.0 * t1 + t2 + t4,
        )
    };
    let t2_planned = segments[1].duration_s;
    Plan {
        kind,
        direction: direction.signum(),
        style: turn.style,
        heading_rate_rad_s: rate,
        heading_change_rad: FRAC_PI_2,
        turn_radius_m: r,
        speed_m_s: v,
        periods_s: vec![t1, t2_planned, t1, t4],
        manoeuvre_time_s: total,
        segments,
        approach: Some(g),
        vertical: None,
    }
}

/// The circle (Figure 15, eq. 11): `T_t = 2 pi / psi_dot_1`, `T_4 = T_m - T_t`, ended by RF.
pub fn circle_plan(
    direction: i8,
    own: &AircraftState,
    intruder: &AircraftState,
    turn: TurnChoice,
    cfg: &ManoeuvreConfig,
) -> Plan {
    let v = own.ground_speed_m_s();
    let rate = turn.heading_rate_rad_s;
    let tt = TAU / rate;
    let t4 = (cfg.manoeuvre_time_s - tt).max(0.0);
    let r = v / rate;
    let g = approach_geometry(
        own,
        intruder,
        direction,
        r,
        FRAC_PI_2 / rate,
        cfg.circle_min_clearance_m,
    );
    Plan {
        kind: ManoeuvreKind::Circle,
        direction: direction.signum(),
        style: turn.style,
        heading_rate_rad_s: rate,
        heading_change_rad: TAU,
        turn_radius_m: r,
        speed_m_s: v,
        periods_s: vec![tt, t4],
        manoeuvre_time_s: tt + t4,
        segments: vec![
            Segment::timed(f64::from(direction.signum()) * rate, tt),
            Segment::until_resolved(t4, cfg.max_resolve_wait_s),
        ],
        approach: Some(g),
        vertical: None,
    }
}

/// The return onto the original track from a parallel offset `cross_track_m` (positive to the
/// right of the track): the head-on shape turned towards the track, with `d_c` equal to the
/// offset (eq. 7 solved for the offset). When even the turns alone overshoot, the heading change
/// shrinks to `acos(1 - |e| / (2R))` so the two turns meet the track exactly. `None` within the
/// tolerance.
pub fn return_plan(
    cross_track_m: f64,
    speed_m_s: f64,
    heading_rate_rad_s: f64,
    cfg: &ManoeuvreConfig,
) -> Option<Plan> {
    let e = cross_track_m.abs();
    let usable = |x: f64| x.is_finite() && x > 0.0;
    if e.is_nan()
        || e <= cfg.return_tolerance_m
        || !usable(heading_rate_rad_s)
        || !usable(speed_m_s)
    {
        return None;
    }
    let r = speed_m_s / heading_rate_rad_s;
    let max_dpsi = cfg.return_heading_change_rad.clamp(1e-3, FRAC_PI_2 - 1e-3);
    let dpsi = if 2.0 * r * (1.0 - max_dpsi.cos()) > e {
        (1.0 - e / (2.0 * r)).clamp(-1.0, 1.0).acos()
    } else {
        max_dpsi
    };
    if dpsi.is_nan() || dpsi <= 1e-6 {
        return None;
    }
    let turn = TurnChoice {
        style: Style::Average,
        heading_rate_rad_s,
        heading_change_rad: dpsi,
    };
    let dir = if cross_track_m > 0.0 { -1 } else { 1 };
    let mut plan = head_on_plan(ManoeuvreKind::Return, dir, speed_m_s, turn, e, 0.0, 0.0).ok()?;
    plan.segments.pop();
    plan.periods_s.truncate(3);
    plan.manoeuvre_time_s = plan.periods_s.iter().sum();
    Some(plan)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eq7_head_on_periods() {
        let turn = TurnChoice {
            style: Style::Exaggerated,
            heading_rate_rad_s: 0.2,
            heading_change_rad: PI / 3.0,
        };
        let p = head_on_plan(ManoeuvreKind::HeadOn, 1, 60.0, turn, 600.0, 60.0, 0.0).unwrap();
        let r = 300.0;
        let t2 = (600.0 - 2.0 * r * 0.5) / (60.0 * (PI / 3.0).sin());
        assert!((p.periods_s[1] - t2).abs() < 1e-9);
        assert!((p.periods_s[0] - PI / 3.0 / 0.2).abs() < 1e-12);
        assert!((p.periods_s.iter().sum::<f64>() - 60.0).abs() < 1e-9);
        // the signal integrates back to the original heading
        let sig = p.heading_rate_signal(0.01);
        let net: f64 = sig.iter().sum::<f64>() * 0.01;
        assert!(net.abs() < 0.01, "{net}");
    }

    #[test]
    fn return_meets_the_track() {
        let cfg = ManoeuvreConfig::default();
        for e in [30.0, 200.0, 900.0, -450.0] {
            let p = return_plan(e, 50.0, 0.15, &cfg).unwrap();
            let mut path = Vec::new();
            p.path(
                Vec3::new(0.0, e, 0.0),
                0.0,
                0.01,
                p.manoeuvre_time_s,
                &mut path,
            );
            let end = path.last().unwrap();
            assert!(end.y.abs() < 1.0, "offset {e}: ended {} m off", end.y);
        }
        assert!(return_plan(3.0, 50.0, 0.15, &cfg).is_none());
    }
}

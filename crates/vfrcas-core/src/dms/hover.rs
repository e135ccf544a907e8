//! The hovering ownship: a multirotor or a helicopter that is too slow for a track
//! (`hover.enabled` and a ground speed below `hover.below_speed_m_s`). It has no coordinated
//! turn to make and no track to return to; its resolution is a move: a velocity sideways
//! (and, when that is not enough, up or down), sized by the same verification as the turns
//! (`dms/verify.rs`): the smallest move that keeps the protection volume against every
//! intruder, with the intruder's error buffer, over the verification horizon.
//!
//! - **When.** A resolution is due when holding the present velocity would lose the protection
//!   volume within `hover.alerting_time_s` plus the response delay, the move's response time
//!   and the protection volume's own alerting time (DO-365's 35 s), within at most
//!   [`MAX_HORIZON_S`].
//! - **Which.** Candidates are 24 directions (every 15 degrees) at a quarter, a half, three
//!   quarters and all of `max_speed_m_s` (and, for an ownship on its way, a stop in place:
//!   `advisory.ra` is then `hold`), level or climbing or descending at
//!   `max_vertical_speed_m_s` for at most `max_vertical_change_m`. Each is flown ahead: the present velocity for the response
//!   delay, then a first-order lag of `response_time_s` to the commanded velocity. The tiers are
//!   those of the stand-on last resort: the protection volume first, then the NMAC volume grown
//!   by `resolution.last_resort_margin_m`, else the move with the largest predicted separation
//!   (best effort, chosen by that separation alone). Within the other tiers a level move comes
//!   before one that climbs or descends (the
//!   ground is near a hovering aircraft, and `hover.floor_altitude_m` is never descended
//!   through), then the least effort wins: the horizontal velocity's departure from the one
//!   flown before the move (for a hovering ownship its speed; for one on its way, the
//!   smallest change of its course and speed) plus 1.5 times the vertical speed, plus 1 m/s
//!   for a move to the right of the threat's track (the side a rules-abiding threat turns to).
//!   A move that keeps the protection volume grown by `resolution.clearance_margin` comes
//!   before one that keeps it only just (which the next cycle's check would replace).
//! - **Every cycle.** The move in force is kept while it keeps the best tier that any move
//!   keeps now, else replaced. It ends when resuming the velocity flown before the move (zero
//!   for an ownship that hovered, the cruise of one that was on its way) keeps the protection
//!   volume, grown by `resolution.clearance_margin`, over the whole horizon: a multirotor on
//!   its way is not handed back a cruise that meets the threat again.
//! - **The side.** `advisory.ra` is `right_right` or `left_left` for a move to the right or the
//!   left of the ownship's nose (`ownship.heading_rad` of the input: ATTITUDE yaw or VFR_HUD
//!   heading on MAVLink); without a heading, of the line of sight to the threat.
//!
//! The rules of the air still give way: a hovering aircraft does not stand on (it has no
//! course to keep), so every threat has the right of way over it (`right_of_way: intruder`).

use serde::{Deserialize, Serialize};

use super::advise::{Ra, Rule};
use super::assess::{Assessment, Encounter, RightOfWay};
use super::detect::detect;
use super::side::Side;
use super::volume::Volume;
use super::{Advisory, CycleOutput, Dms, IntruderReport, State};
use crate::geometry::{heading_of, heading_unit, right_unit, Vec3};
use crate::traffic::{AircraftState, Intruder, Relative};

/// Settings of the hovering ownship.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HoverConfig {
    /// The ownship can hover (a multirotor, a helicopter): below `below_speed_m_s` its
    /// resolutions are moves, not turns. Off by default (an aeroplane slower than
    /// `input.min_ownship_speed_m_s` is on the ground, and its cycle is an input error).
    pub enabled: bool,
    /// Below this ground speed a hovering ownship moves instead of turning, m/s: by default
    /// the fastest move, so that a multirotor slowing down after a move is not handed to the
    /// turns (whose stall speed, 12 m/s by default, it is below anyway).
    pub below_speed_m_s: f64,
    /// The fastest horizontal move it is asked for, m/s.
    pub max_speed_m_s: f64,
    /// The fastest climb or descent it is asked for, m/s.
    pub max_vertical_speed_m_s: f64,
    /// Time constant of its response to a velocity command, s (after the response delay).
    pub response_time_s: f64,
    /// A move is due when holding the present velocity would lose the protection volume
    /// within this time plus the response delay and `response_time_s`, s. Longer than the
    /// turns' `resolution.alerting_time_s`: a move at a few m/s needs longer to clear.
    pub alerting_time_s: f64,
    /// No descent is asked for that would go below this altitude within the horizon, its
    /// overrun after levelling included, m in the frame's altitude (`serve` sets it 10 m above
    /// the home a MAVLink autopilot reports); none: no floor.
    pub floor_altitude_m: Option<f64>,
    /// A move climbs or descends at most this far from where it began, m (about 200 ft).
    pub max_vertical_change_m: f64,
}

impl Default for HoverConfig {
    fn default() -> Self {
        Self {
            enabled: false,
            below_speed_m_s: 10.0,
            max_speed_m_s: 10.0,
            max_vertical_speed_m_s: 2.5,
            response_time_s: 1.5,
            alerting_time_s: 60.0,
            floor_altitude_m: None,
            max_vertical_change_m: 60.0,
        }
    }
}

/// Up, down or neither.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Vertical {
    /// Hold the altitude.
    Level,
    /// Climb.
    Climb,
    /// Descend.
    Descend,
}

impl Vertical {
    /// The name used on the wire.
    pub fn name(self) -> &'static str {
        match self {
            Vertical::Level => "level",
            Vertical::Climb => "climb",
            Vertical::Descend => "descend",
        }
    }
}

/// Which volume a move keeps.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Keeps {
    /// None: the move with the largest predicted separation.
    BestEffort,
    /// The NMAC volume grown by `resolution.last_resort_margin_m`.
    Nmac,
    /// The protection volume (`well_clear`).
    WellClear,
}

impl Keeps {
    /// The name used on the wire.
    pub fn name(self) -> &'static str {
        match self {
            Keeps::BestEffort => "best_effort",
            Keeps::Nmac => "nmac",
            Keeps::WellClear => "well_clear",
        }
    }
}

/// Where the side of a move is seen from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SideFrom {
    /// The ownship's nose (`ownship.heading_rad`).
    Heading,
    /// The line of sight to the threat (no heading in the input).
    Threat,
}

/// The move a hovering ownship is asked for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HoverMove {
    /// The commanded velocity, north, east, up, m/s.
    pub velocity_m_s: Vec3,
    /// To which side of the nose (or of the line of sight, see `side_from`).
    pub side: Side,
    /// Up, down or level.
    pub vertical: Vertical,
    /// The volume it keeps against every intruder, buffer included.
    pub keeps: Keeps,
    /// The smallest predicted horizontal distance to any intruder along it, m.
    pub min_horizontal_m: f64,
    /// Where the side is seen from.
    pub side_from: SideFrom,
}

/// One candidate's prediction against all intruders.
#[derive(Clone, Copy, Debug)]
struct Flown {
    /// Smallest ratio of the separation to the volume grown by the buffer (1: on its edge).
    ratio_protection: f64,
    ratio_nmac: f64,
    min_horizontal_m: f64,
}

impl Flown {
    fn keeps(&self) -> Keeps {
        if self.ratio_protection >= 1.0 {
            Keeps::WellClear
        } else if self.ratio_nmac >= 1.0 {
            Keeps::Nmac
        } else {
            Keeps::BestEffort
        }
    }
}

/// Prediction step, s.
const STEP_S: f64 = 0.5;
/// The longest a move is checked ahead, s.
pub const MAX_HORIZON_S: f64 = 300.0;

impl Dms {
    /// The ownship's heading (its nose, rad) from this cycle on, when the input gives it
    /// (`ownship.heading_rad`): the side of a hovering ownship's move is seen from it.
    pub fn declare_heading(&mut self, heading_rad: Option<f64>) {
        self.ownship_heading_rad = heading_rad.filter(|h| h.is_finite());
    }

    /// The heading declared now, rad.
    pub fn declared_heading(&self) -> Option<f64> {
        self.ownship_heading_rad
    }

    /// Says whether the ownship can hover (`hover.enabled`), when it is known only once the
    /// service hears the vehicle's type (a MAVLink HEARTBEAT).
    pub fn set_can_hover(&mut self, can_hover: bool) {
        self.cfg.hover.enabled = can_hover;
    }

    /// Sets `hover.floor_altitude_m`, when only the service knows it (10 m above the home
    /// that a MAVLink autopilot reports).
    pub fn set_hover_floor_altitude_m(&mut self, floor_m: Option<f64>) {
        self.cfg.hover.floor_altitude_m = floor_m.filter(|f| f.is_finite());
    }

    /// The ownship is hovering: it can (`hover.enabled`) and it is slower than
    /// `hover.below_speed_m_s`, or it is flying a move (which is faster).
    pub(super) fn hovering(&self, own: &AircraftState) -> bool {
        self.cfg.hover.enabled
            && (own.ground_speed_m_s() < self.cfg.hover.below_speed_m_s
                || self.hover_move.is_some())
    }

    /// The ownship's position `t_s` ahead when it is commanded `v_cmd`: the present velocity
    /// for the response delay, then a first-order lag of `response_time_s` (tau) to `v_cmd`:
    /// `p(t) = p0 + v0 t + (v_cmd - v0) (s - tau (1 - exp(-s / tau)))` with `s = t - delay`.
    fn hover_position(&self, own: &AircraftState, v_cmd: Vec3, t_s: f64) -> Vec3 {
        let delay = self.cfg.ownship.response_delay_s;
        let tau = self.cfg.hover.response_time_s;
        let s = (t_s - delay).max(0.0);
        let lagged = s - tau * (1.0 - (-s / tau).exp());
        let mut p = own.pos_m + own.vel_m_s * t_s + (v_cmd - own.vel_m_s) * lagged;
        if v_cmd.z != 0.0 {
            // the climb or descent stops `hover.max_vertical_change_m` from where the move
            // began
            let room = self.vertical_room_m(own, v_cmd.z);
            let dz = (p.z - own.pos_m.z) * v_cmd.z.signum();
            p.z = own.pos_m.z + dz.min(room) * v_cmd.z.signum();
        }
        p
    }

    /// A descent at `v_cmd` would go below `hover.floor_altitude_m` within the horizon, with
    /// the distance it goes on for after it is levelled (the response delay and twice the
    /// response time).
    fn below_floor(&self, own: &AircraftState, v_cmd: Vec3) -> bool {
        let h = &self.cfg.hover;
        let Some(floor) = h.floor_altitude_m.filter(|_| v_cmd.z < 0.0) else {
            return false;
        };
        let end = self.hover_position(own, v_cmd, self.cfg.resolution.horizon_s);
        let overrun = v_cmd.z.abs() * (self.cfg.ownship.response_delay_s + 2.0 * h.response_time_s);
        end.z - overrun < floor
    }

    /// How much further the move may climb (`vz > 0`) or descend (`vz < 0`), m.
    fn vertical_room_m(&self, own: &AircraftState, vz: f64) -> f64 {
        let base = self.hover_base_altitude_m.unwrap_or(own.pos_m.z);
        let moved = (own.pos_m.z - base) * vz.signum();
        (self.cfg.hover.max_vertical_change_m - moved).max(0.0)
    }

    /// `v_cmd` flown ahead against every intruder, each on its straight projection with the
    /// growing error buffer of `resolution.buffer_m`, `grow` times the protection volume.
    fn hover_fly(
        &self,
        own: &AircraftState,
        v_cmd: Vec3,
        intruders: &[Intruder],
        protection: Volume,
        grow: f64,
    ) -> Flown {
        self.hover_fly_until(own, v_cmd, intruders, protection, grow, None)
            .expect("no cutoff")
    }

    /// [`Dms::hover_fly`], given up (`None`) as soon as it cannot beat `cutoff`: its protection
    /// ratio falls below the first and its NMAC ratio below the second.
    fn hover_fly_until(
        &self,
        own: &AircraftState,
        v_cmd: Vec3,
        intruders: &[Intruder],
        protection: Volume,
        grow: f64,
        cutoff: Option<(f64, f64)>,
    ) -> Option<Flown> {
        let res = &self.cfg.resolution;
        let nmac = Volume::nmac_with_margin(res.last_resort_margin_m);
        let mut f = Flown {
            ratio_protection: f64::INFINITY,
            ratio_nmac: f64::INFINITY,
            min_horizontal_m: f64::INFINITY,
        };
        // the ownship's path once, each intruder against it up to its own closest approach
        let horizons: Vec<f64> = intruders
            .iter()
            .map(|i| self.hover_horizon_s(own, v_cmd, i))
            .collect();
        let last = horizons.iter().copied().fold(0.0, f64::max);
        let path: Vec<Vec3> = (0..=(last / STEP_S).ceil() as usize)
            .map(|k| self.hover_position(own, v_cmd, k as f64 * STEP_S))
            .collect();
        for (i, horizon) in intruders.iter().zip(&horizons) {
            let steps = (horizon / STEP_S).ceil() as usize;
            for (k, p) in path.iter().enumerate().take(steps + 1) {
                let t = k as f64 * STEP_S;
                let b = res.buffer_m(t);
                let d = i.state.projected_m(t) - *p;
                let (h, v) = (d.horizontal_norm(), d.z.abs());
                f.min_horizontal_m = f.min_horizontal_m.min(h);
                let ratio = |vol: Volume| {
                    (h / ((vol.horizontal_m + b) * grow))
                        .max(v / ((vol.vertical_m + 0.5 * b) * grow))
                };
                f.ratio_protection = f.ratio_protection.min(ratio(protection));
                f.ratio_nmac = f.ratio_nmac.min(ratio(nmac));
            }
            if cutoff.is_some_and(|(p, n)| f.ratio_protection < p && f.ratio_nmac < n) {
                return None;
            }
        }
        Some(f)
    }

    /// A move is due when holding the present velocity would lose the protection volume
    /// within this time, s (see the module's documentation).
    fn hover_alerting_s(&self) -> f64 {
        self.cfg.hover.alerting_time_s
            + self.cfg.well_clear.alerting_time_s()
            + self.cfg.ownship.response_delay_s
            + self.cfg.hover.response_time_s
    }

    /// How far ahead a move is checked against `intr`, s: the verification horizon, and at
    /// least as far as a move is due ahead (a move, or the velocity resumed after it, that
    /// kept the volume for less would be due again as soon as it is flown), or longer,
    /// until the intruder's closest approach to the moving ownship has passed (a move away from
    /// an intruder only delays its arrival, which a fixed horizon would take for a resolution),
    /// at most [`MAX_HORIZON_S`].
    fn hover_horizon_s(&self, own: &AircraftState, v_cmd: Vec3, intr: &Intruder) -> f64 {
        let settle = self.cfg.ownship.response_delay_s + 3.0 * self.cfg.hover.response_time_s;
        let p = self.hover_position(own, v_cmd, settle);
        let dp = intr.state.projected_m(settle) - p;
        let dv = intr.state.vel_m_s - v_cmd;
        let (dp, dv) = (Vec3::new(dp.x, dp.y, 0.0), Vec3::new(dv.x, dv.y, 0.0));
        let vv = dv.dot(dv);
        let cpa = if vv > 1e-9 {
            settle + (-dp.dot(dv) / vv).max(0.0)
        } else {
            0.0
        };
        let least = self.cfg.resolution.horizon_s.max(self.hover_alerting_s());
        (cpa + 10.0).clamp(least.min(MAX_HORIZON_S), MAX_HORIZON_S)
    }

    /// The time at which holding `v_cmd` first loses the protection volume against `intr`
    /// (buffer included), if it does within `horizon_s` (at most [`MAX_HORIZON_S`]).
    fn hover_first_loss_s(
        &self,
        own: &AircraftState,
        v_cmd: Vec3,
        intr: &Intruder,
        (protection, horizon_s): (Volume, f64),
    ) -> Option<f64> {
        let res = &self.cfg.resolution;
        let steps = (horizon_s.min(MAX_HORIZON_S) / STEP_S).ceil() as usize;
        (0..=steps).map(|k| k as f64 * STEP_S).find(|&t| {
            let d = intr.state.projected_m(t) - self.hover_position(own, v_cmd, t);
            let b = res.buffer_m(t);
            d.horizontal_norm() < protection.horizontal_m + b
                && d.z.abs() < protection.vertical_m + 0.5 * b
        })
    }

    /// One cycle of a hovering ownship (see the module's documentation), into `out`.
    pub(super) fn hover_step(
        &mut self,
        t_s: f64,
        own: &AircraftState,
        input: &[Intruder],
        out: &mut CycleOutput,
    ) {
        // the picture, as for the turns: the input, then the intruders missing from it,
        // dead-reckoned for the coast time (one missed report does not end a move)
        let mut picture = std::mem::take(&mut self.picture);
        self.memory
            .picture(t_s, input, &self.cfg.tracking, &mut picture);
        let seen = input.len();
        let intruders = &picture[..];
        // A hovering aircraft has no track to return to and flies no turn.
        self.state = State::Idle;
        self.track = None;
        self.last_t_s = Some(t_s);
        out.t_s = t_s;
        out.command = None;
        out.finished = None;
        out.plan_error = None;
        out.not_flown = None;
        out.coasting_target = None;
        out.hover = None;
        let protection = self.volume();
        let alerting = self.hover_alerting_s();
        let mut losses: Vec<(usize, Option<f64>)> = intruders
            .iter()
            .enumerate()
            .map(|(k, i)| {
                let loss = self.hover_first_loss_s(own, own.vel_m_s, i, (protection, alerting));
                (k, loss)
            })
            .collect();
        // the most urgent first: the earliest loss, then the nearest
        let rels: Vec<Relative> = intruders
            .iter()
            .map(|i| Relative::new(own, &i.state))
            .collect();
        losses.sort_by(|a, b| {
            let key = |l: &(usize, Option<f64>)| (l.1.unwrap_or(f64::INFINITY), rels[l.0].range_m);
            let (ka, kb) = (key(a), key(b));
            ka.0.total_cmp(&kb.0).then(ka.1.total_cmp(&kb.1))
        });
        let due = |l: &Option<f64>| l.is_some_and(|t| t <= alerting);
        let previous = self.hover_move.take();
        // what the ownship flies again when the move ends: the velocity it had when the move
        // began (zero when it hovered), or its present one
        let resume = self
            .hover_resume_m_s
            .filter(|_| previous.is_some())
            .unwrap_or(own.vel_m_s);
        let target = losses.iter().find(|l| due(&l.1)).map(|l| l.0).or_else(|| {
            // the move in force goes on until resuming that velocity is clear
            let (id, _) = previous.as_ref()?;
            let k = intruders.iter().position(|i| &i.id == id)?;
            let back = self.hover_fly(
                own,
                resume,
                intruders,
                protection,
                1.0 + self.cfg.resolution.clearance_margin,
            );
            (back.ratio_protection < 1.0).then_some(k)
        });
        self.hover_resume_m_s = target.map(|_| resume);
        // where the move began, for its vertical limit
        self.hover_base_altitude_m = target.map(|_| {
            self.hover_base_altitude_m
                .filter(|_| previous.is_some())
                .unwrap_or(own.pos_m.z)
        });
        let chosen = target.map(|k| {
            let keep = previous
                .filter(|(id, _)| *id == intruders[k].id)
                .map(|(_, m)| m);
            (
                k,
                self.hover_choose(own, intruders, k, (protection, resume), keep),
            )
        });
        out.intruders.clear();
        // the output reports the input's intruders only
        for (rank, (k, _)) in losses.iter().filter(|l| l.0 < seen).enumerate() {
            let rel = rels[*k];
            let served = chosen.as_ref().is_some_and(|c| c.0 == *k);
            let rf = rel.closure_rate_m_s < 0.0
                && (rel.range_m > self.cfg.assessment.resolved_range_m
                    || rel.relative_altitude_m.abs() > self.cfg.assessment.resolved_vertical_m);
            let a = Assessment {
                encounter: Encounter::None,
                right_of_way: RightOfWay::Intruder,
                nf: false,
                three_oclock: false,
                rf,
            };
            let ra = match (served, &chosen) {
                (true, Some((_, m))) => m.ra(),
                _ => Ra::None,
            };
            out.intruders.push(IntruderReport {
                index: *k,
                priority: rank + 1,
                relative: rel,
                detection: detect(&rel, &self.cfg.detection),
                assessment: a,
                fresh: a,
                ra,
                rule: if served {
                    Rule::Hover
                } else {
                    Rule::NoConflict
                },
                partner: false,
                matching: false,
            });
        }
        out.advisory = match &chosen {
            Some((k, m)) => Advisory {
                intruder: (*k < seen).then_some(*k),
                ra: m.ra(),
                rule: Rule::Hover,
                encounter: Encounter::None,
            },
            None => Advisory::default(),
        };
        if let Some((k, mut m)) = chosen {
            let lead = m.velocity_m_s.z.abs()
                * (self.cfg.ownship.response_delay_s + self.cfg.hover.response_time_s);
            if m.velocity_m_s.z != 0.0
                && self.vertical_room_m(own, m.velocity_m_s.z) < lead.max(0.5)
            {
                // the climb or descent has gone as far as it may: level from here on
                m.velocity_m_s.z = 0.0;
                m.vertical = Vertical::Level;
            }
            out.hover = Some(m);
            if k >= seen {
                out.coasting_target = Some(intruders[k].id.clone());
            }
            self.hover_move = Some((intruders[k].id.clone(), m));
        }
        self.reports.clear();
        self.reports.extend_from_slice(&out.intruders);
        self.picture = picture;
    }

    /// The move against all intruders, `threat` the most urgent: the least effort in the best
    /// tier, or `keep` (the move in force) when it keeps that tier still. The effort of a move
    /// is its departure from `resume`, the velocity flown before it (for a hovering ownship,
    /// its speed).
    fn hover_choose(
        &self,
        own: &AircraftState,
        intruders: &[Intruder],
        threat: usize,
        (protection, resume): (Volume, Vec3),
        keep: Option<HoverMove>,
    ) -> HoverMove {
        let resume_h = Vec3::new(resume.x, resume.y, 0.0);
        let roomy = 1.0 + self.cfg.resolution.clearance_margin;
        let h = &self.cfg.hover;
        let threat_state = &intruders[threat].state;
        let threat_right =
            (threat_state.ground_speed_m_s() > 1.0).then(|| right_unit(threat_state.heading_rad()));
        let nose = self
            .ownship_heading_rad
            .unwrap_or_else(|| heading_of(threat_state.pos_m - own.pos_m));
        let side_from = if self.ownship_heading_rad.is_some() {
            SideFrom::Heading
        } else {
            SideFrom::Threat
        };
        let mut best: Option<(Keeps, f64, f64, Vec3, Flown)> = None;
        // level moves first: a climb or a descent is tried only when no level move keeps the
        // protection volume (a level one would win within the same tier)
        for (vz, vertical_cost) in [
            (0.0, 0.0),
            (-h.max_vertical_speed_m_s, 1.5 * h.max_vertical_speed_m_s),
            (h.max_vertical_speed_m_s, 1.5 * h.max_vertical_speed_m_s),
        ] {
            if vz != 0.0 && best.as_ref().is_some_and(|b| b.0 == Keeps::WellClear) {
                break;
            }
            // an ownship on its way may also stop and hold its position
            let stop = (resume_h.norm() > 0.5).then_some(Vec3::new(0.0, 0.0, 0.0));
            let grid = (0..24).flat_map(|dir| {
                let u = heading_unit(dir as f64 * std::f64::consts::PI / 12.0);
                [0.25, 0.5, 0.75, 1.0].map(|frac| u * (h.max_speed_m_s * frac))
            });
            for horizontal in stop.into_iter().chain(grid) {
                let v = Vec3::new(horizontal.x, horizontal.y, vz);
                if self.below_floor(own, v) {
                    continue;
                }
                // what it must keep to beat the best so far: the best's tier, or in best
                // effort its separation
                // (the NMAC tier's volume is the taller one: a move can keep the protection
                // volume by height and not the NMAC tier's)
                let cutoff = best.as_ref().map(|b| match b.0 {
                    Keeps::WellClear if b.2 >= roomy => (roomy, f64::INFINITY),
                    Keeps::WellClear => (1.0, f64::INFINITY),
                    Keeps::Nmac => (1.0, 1.0),
                    Keeps::BestEffort => (1.0, b.4.ratio_nmac),
                });
                let Some(f) = self.hover_fly_until(own, v, intruders, protection, 1.0, cutoff)
                else {
                    continue;
                };
                let penalty = threat_right
                    .filter(|r| r.dot(horizontal) > 1e-9)
                    .map_or(0.0, |_| 1.0);
                let cost = (horizontal - resume_h).norm() + vertical_cost + penalty;
                // the best tier; within it a level move before a vertical one, then one that
                // keeps the protection volume with the clearance margin (a move on its edge
                // fails the next cycle's check and is replaced: a churn of sides), then the
                // least effort, then the largest separation (best effort: only that)
                let key_of = |k: Keeps, vz: f64, ratio: f64| {
                    (
                        k,
                        vz == 0.0 && k != Keeps::BestEffort,
                        k == Keeps::WellClear && ratio >= roomy,
                    )
                };
                let key = key_of(f.keeps(), vz, f.ratio_protection);
                let better = match &best {
                    None => true,
                    Some((k, c, ratio, bv, bf)) => {
                        let best_key = key_of(*k, bv.z, *ratio);
                        key > best_key
                            || (key == best_key
                                && if *k == Keeps::BestEffort {
                                    f.ratio_nmac > bf.ratio_nmac
                                } else {
                                    cost < *c - 1e-9
                                        || (cost <= *c + 1e-9
                                            && f.ratio_protection > bf.ratio_protection)
                                })
                    }
                };
                if better {
                    best = Some((f.keeps(), cost, f.ratio_protection, v, f));
                }
            }
        }
        let (tier, _, _, v, f) = best.expect("at least 24 x 4 x 3 candidates were tried");
        if let Some(m) = keep.filter(|m| !self.below_floor(own, m.velocity_m_s)) {
            let f = self.hover_fly(own, m.velocity_m_s, intruders, protection, 1.0);
            if f.keeps() >= tier {
                return HoverMove {
                    keeps: f.keeps(),
                    min_horizontal_m: f.min_horizontal_m,
                    ..m
                };
            }
        }
        let side = if right_unit(nose).dot(Vec3::new(v.x, v.y, 0.0)) >= 0.0 {
            Side::Right
        } else {
            Side::Left
        };
        let vertical = if v.z > 0.0 {
            Vertical::Climb
        } else if v.z < 0.0 {
            Vertical::Descend
        } else {
            Vertical::Level
        };
        HoverMove {
            velocity_m_s: v,
            side,
            vertical,
            keeps: tier,
            min_horizontal_m: f.min_horizontal_m,
            side_from,
        }
    }
}

impl HoverMove {
    /// The advisory it is: `hold` for a stop in place, else `right_right` or `left_left` for
    /// its side.
    pub fn ra(&self) -> Ra {
        if self.velocity_m_s.horizontal_norm() < 1e-9 {
            return Ra::Hold;
        }
        match self.side {
            Side::Right => Ra::RightRight,
            Side::Left => Ra::LeftLeft,
        }
    }
}

//! A resolution's exposure to a turn the intruder has not begun yet. A plan is checked every
//! cycle, and a turning intruder is projected turning (dms/clearance.rs), so a turn begun early
//! is answered by a revision. One begun late is not: the turn is measured over the tracking
//! baseline (4 s), the follower flies the revision only after its response delay, and the
//! revision's own turn takes some seconds more to move the ownship sideways by the NMAC radius.
//! Within that blind window `w` before the closest approach (at 50 m/s and 30 degrees of bank
//! about 11 s autonomous, 16 s behind a 5 s remote pilot, 24 s behind the 12.5 s pilot), an
//! intruder turning at `omega` = 3 deg/s moves `v (1 - cos(omega w)) / omega` from its straight
//! projection: 300, 630 and 1,300 m at 100 m/s. Behind the 12.5 s pilot that is more than any
//! resolution's miss, and the ownship is met by traffic it would have missed flying straight.
//!
//! A turn does not move the intruder vertically. So when a plan about to start would come
//! into the NMAC volume against the intruder turning either way within the blind window, the
//! plan is flown with a climb or a descent (`resolution.vertical_speed_m_s`, begun after the
//! delay) when that keeps it out, or comes clearly less far in, against those turns, without
//! coming nearer any intruder flying on as it flies now. The plan keeps its rule and its
//! side: the climb or descent is added to the rules' manoeuvre (`advisory.vertical`), and kept
//! by every plan that replaces it until the avoidance ends (dms/vertical.rs).

use super::arbitrate::Choice;
use super::clearance::{predict, Requirement, Track, VERIFY_STEP_S};
use super::manoeuvre::Plan;
use super::pipeline::after_pipeline;
use super::tracking::TURN_BASELINE_S;
use super::verify::own_path;
use super::vertical::{Sense, Vertical, VerticalReason};
use super::volume::Volume;
use super::{Dms, IntruderReport};
use crate::geometry::Vec3;
use crate::separation::NMAC_HORIZONTAL_M;
use crate::traffic::{AircraftState, Intruder};

/// The intruder's turn that the check assumes, rad/s: a standard-rate turn (3 deg/s), as the
/// roll-outs of a turning intruder's projection assume.
const TURN_RAD_S: f64 = 3.0 * std::f64::consts::PI / 180.0;

/// The turn's start is tried every this many steps of the window (4 s): with its roll-outs
/// after 10, 20 and 30 s (dms/clearance.rs) that covers the turns of any length well enough.
const START_EVERY_STEPS: usize = 2;

/// A climb or descent is added when it comes this much less far into the NMAC volume against
/// the intruder's turns, m (graded by the vertical distance, see `Requirement::graded`), or
/// keeps out of it.
const GAIN_M: f64 = 30.0;

/// How `path` (every [`VERIFY_STEP_S`]) does against `intr` beginning a turn either way at
/// [`TURN_RAD_S`] at any time from `blind_s` before its closest approach flying straight (or
/// from now, when that is sooner) until that approach, and rolling out at any of the
/// projection's roll-outs, over the `blind_s` after the turn begins: the worst margin from the
/// NMAC volume, graded by the vertical distance, m (negative: it comes in).
fn blind_turn_margin_m(path: &[Vec3], intr: &AircraftState, blind_s: f64) -> f64 {
    let dt = VERIFY_STEP_S;
    let at = |k: usize| intr.pos_m + intr.vel_m_s * (k as f64 * dt);
    let closest = (0..path.len())
        .min_by(|&a, &b| {
            let d = |k: usize| {
                let r = at(k) - path[k];
                r.x * r.x + r.y * r.y
            };
            d(a).total_cmp(&d(b))
        })
        .unwrap_or(0);
    // (a window longer than the path, or not finite, is the whole path)
    let window = (blind_s / dt).ceil().min(path.len() as f64) as usize;
    let k0 = closest.saturating_sub(window);
    let req = Requirement::new(Volume::nmac_with_margin(0.0), None, (f64::INFINITY, 0.0)).graded();
    // a turn begun at any time within the window: every START_EVERY_STEPS steps of it
    (k0..=closest)
        .step_by(START_EVERY_STEPS)
        .flat_map(|k| [(k, TURN_RAD_S), (k, -TURN_RAD_S)])
        .map(|(k, turn_rad_s)| {
            let track = Track {
                state: AircraftState {
                    pos_m: at(k),
                    vel_m_s: intr.vel_m_s,
                },
                turn_rad_s,
            };
            // what comes after the window can be answered by a revision
            let end = k.saturating_add(window + 1).min(path.len());
            predict(&path[k..end], &track, &req).margin_m
        })
        .fold(f64::INFINITY, f64::min)
}

impl Dms {
    /// Adds a climb or descent to the plan about to start in `choice` when its target's turn
    /// within the blind window (the tracking baseline, the response delay and the turn away)
    /// would bring it into the NMAC volume, and the climb or descent keeps it out, or clearly
    /// less far in.
    pub(super) fn guard_blind_turn(
        &mut self,
        t_s: f64,
        own: &AircraftState,
        intruders: &[Intruder],
        reports: &[IntruderReport],
        choice: &mut Choice,
    ) {
        let rate_m_s = self.cfg.resolution.vertical_speed_m_s;
        let (Some(plan), Some(target)) = (choice.plan.as_mut(), choice.advisory.intruder) else {
            return;
        };
        let res = &self.cfg.resolution;
        if plan.vertical.is_some() || rate_m_s <= 0.0 || !res.enabled || !res.late_turn_vertical {
            return;
        }
        let Some(turn) = self.escape_turn(self.turn_speed_m_s(own)) else {
            return;
        };
        let delay = self.cfg.ownship.response_delay_s;
        let horizon = self.cfg.resolution.horizon_s;
        let (pos, psi, v, vz) = (
            own.pos_m,
            own.heading_rad(),
            own.ground_speed_m_s(),
            own.vel_m_s.z,
        );
        // the turn is measured, the follower flies the revision, and the revision's own turn
        // takes the ownship sideways by the NMAC volume's radius
        let turn_away_s = (2.0 * NMAC_HORIZONTAL_M / (v * turn.heading_rate_rad_s)).sqrt();
        let blind_s = TURN_BASELINE_S + delay + turn_away_s;
        let mut prefix = std::mem::take(&mut self.pipeline);
        self.fill_pipeline(t_s, psi, &mut prefix);
        let mut path = std::mem::take(&mut self.path_a);
        let intr = intruders[target].state;
        // against the target's turns, and (with `all`) every intruder flying on: its near miss
        let score = |p: &Plan, path: &mut Vec<Vec3>, all: bool| {
            let flown = after_pipeline(&prefix, Some(p.clone()), turn, v, horizon);
            own_path(
                flown.as_ref(),
                (pos, psi, v, vz),
                ((t_s, delay), horizon),
                path,
            );
            let exposed_m = blind_turn_margin_m(path, &intr, blind_s);
            let near_m = if all {
                self.near_miss_m(path, intruders, reports.iter())
            } else {
                0.0
            };
            (exposed_m, near_m)
        };
        let (exposed_m, _) = score(plan, &mut path, false);
        if exposed_m < 0.0 {
            let (_, flying_on_m) = score(plan, &mut path, true);
            let first = Sense::away_from_traffic(intr.pos_m - pos);
            let mut best: Option<(f64, Vertical)> = None;
            for sense in [first, first.opposite()] {
                let mut p = plan.clone();
                let vertical = Vertical {
                    rate_m_s: sense.sign() * rate_m_s,
                    since_t_s: t_s,
                    reason: VerticalReason::LateTurn,
                };
                p.vertical = Some(vertical);
                let (m, near) = score(&p, &mut path, true);
                if near >= flying_on_m && best.is_none_or(|(b, _)| m > b) {
                    best = Some((m, vertical));
                }
            }
            if let Some((m, vertical)) = best {
                if m >= 0.0 || m >= exposed_m + GAIN_M {
                    plan.vertical = Some(vertical);
                }
            }
        }
        self.path_a = path;
        self.pipeline = prefix;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::heading_unit;

    /// The ownship's path north (x) at 50 m/s every `VERIFY_STEP_S` for 60 s, from the origin,
    /// climbing at `vz_m_s` from `after_s` on.
    fn north(vz_m_s: f64, after_s: f64) -> Vec<Vec3> {
        (0..=30)
            .map(|k| {
                let t = k as f64 * VERIFY_STEP_S;
                Vec3::new(50.0 * t, 0.0, vz_m_s * (t - after_s).max(0.0))
            })
            .collect()
    }

    #[test]
    fn a_late_turn_is_an_exposure_only_for_a_long_blind_window() {
        // traffic from the right, flying west at 100 m/s, crossing 300 m ahead of the ownship
        // 25 s from now, 10 m below: flying straight it passes 268 m away
        let intr = AircraftState {
            pos_m: Vec3::new(1250.0 + 300.0, 2500.0, -10.0),
            vel_m_s: heading_unit(-std::f64::consts::FRAC_PI_2) * 100.0,
        };
        let path = north(0.0, 0.0);
        // an autonomous ownship answers a turn within a few seconds
        assert!(blind_turn_margin_m(&path, &intr, 4.0) >= 0.0);
        // behind the 12.5 s pilot, a turn of 3 deg/s begun 16.5 s before the pass closes the
        // 268 m (a left turn swings the westbound traffic south, onto the ownship's path)
        let exposed = blind_turn_margin_m(&path, &intr, 16.5);
        assert!(exposed < -50.0, "{exposed}");
        // a window without end (an ownship that cannot turn away) is the whole path
        assert!(blind_turn_margin_m(&path, &intr, f64::INFINITY) <= exposed);
        assert!(blind_turn_margin_m(&path, &intr, f64::NAN).is_finite());
        // a climb of 2.5 m/s from 12.5 s takes the path out of the NMAC volume's height
        let climbing = north(2.5, 12.5);
        assert!(blind_turn_margin_m(&climbing, &intr, 16.5) >= 0.0);
        // a descent, through the traffic's height, does not
        let descending = north(-2.5, 12.5);
        let through = blind_turn_margin_m(&descending, &intr, 16.5);
        assert!(through < 0.0, "{through}");
    }
}

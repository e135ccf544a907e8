//! The resolution of an ownship that cannot turn (a balloon, an aircraft below its turn stall
//! speed): it holds its heading and climbs or descends at `resolution.vertical_speed_m_s`
//! (dms/vertical.rs), since a turn it cannot fly is no resolution. It acts as the verified
//! resolution does (dms/verify.rs): when its straight path would lose the protection volume
//! within the alerting time, and, standing on, only at its last-resort point, the last cycle
//! from which a climb or descent begun after the decision slack still keeps the NMAC tier
//! (`resolution.last_resort_margin_m`). Rule `vertical`, advisory `hold`, with the sense in
//! `advisory.vertical`.

use super::advise::{Ra, Rule};
use super::arbitrate::Choice;
use super::assess::RightOfWay;
use super::clearance::{keeps, now_of, predict, Requirement, VERIFY_STEP_S};
use super::manoeuvre::{ManoeuvreKind, Plan, Segment, Style};
use super::prediction::own_path_every;
use super::score::{Score, REVISION_GAIN};
use super::vertical::{set_altitudes, Sense, Vertical, VerticalReason};
use super::volume::Volume;
use super::{Advisory, Dms, IntruderReport};
use crate::geometry::Vec3;
use crate::traffic::{AircraftState, Intruder};

/// The planned length of the held heading, s (then on until the threat's RF, as a turn's
/// final leg).
const HOLD_S: f64 = 30.0;

/// Holding the heading at `speed_m_s`, with `vertical` (no turn: its rate, heading change and
/// radius are 0).
fn hold_plan(speed_m_s: f64, max_wait_s: f64, vertical: Vertical) -> Plan {
    Plan {
        kind: ManoeuvreKind::Escape,
        direction: 1,
        style: Style::Average,
        heading_rate_rad_s: 0.0,
        heading_change_rad: 0.0,
        turn_radius_m: 0.0,
        speed_m_s,
        periods_s: vec![0.0, HOLD_S],
        manoeuvre_time_s: HOLD_S,
        segments: vec![Segment::until_resolved(HOLD_S, max_wait_s)],
        approach: None,
        vertical: Some(vertical),
    }
}

impl Dms {
    /// The verification's resolution for an ownship that cannot turn (see the module): `None`
    /// while no climb or descent is due, or one is flown already.
    pub(super) fn climb_only(
        &mut self,
        t_s: f64,
        own: &AircraftState,
        intruders: &[Intruder],
        reports: &[IntruderReport],
    ) -> Option<Choice> {
        let res = &self.cfg.resolution;
        let rate = res.vertical_speed_m_s;
        if rate <= 0.0 {
            return None;
        }
        let (pos, psi, v, vz) = (
            own.pos_m,
            own.heading_rad(),
            own.ground_speed_m_s(),
            own.vel_m_s.z,
        );
        let delay = self.cfg.ownship.response_delay_s;
        let horizon = res.horizon_s;
        let volume = self.volume();
        let due_s = self.resolution_due_s();
        let path_of = |vertical: Option<Vertical>, out: &mut Vec<Vec3>| {
            own_path_every(VERIFY_STEP_S, None, pos, psi, v, horizon, out);
            let climb = vertical.map(|x| (x, t_s, delay));
            set_altitudes(out, VERIFY_STEP_S, (pos.z, vz), climb);
        };
        let escape = |sense: Sense, since_t_s: f64| Vertical {
            rate_m_s: sense.sign() * rate,
            since_t_s,
            reason: VerticalReason::CannotTurn,
        };
        let max_wait_s = self.cfg.manoeuvre.max_resolve_wait_s;
        let choice = |top: &IntruderReport, vertical: Vertical, score: Score| Choice {
            advisory: Advisory {
                intruder: Some(top.index),
                ra: Ra::Hold,
                rule: Rule::Vertical,
                encounter: top.assessment.encounter,
            },
            plan: Some(hold_plan(v, max_wait_s, vertical)),
            worst_m: score.margin_m,
            unsettled: false,
        };
        let tier = Requirement::new(
            Volume::nmac_with_margin(res.last_resort_margin_m),
            None,
            (f64::INFINITY, 0.0),
        );
        let mut path = std::mem::take(&mut self.path_a);
        let mut later = std::mem::take(&mut self.path_b);
        // One flown already is checked again every cycle, and reversed only when it would
        // lose the volume and the other sense, begun now, leaves a clearly nearer miss.
        if let Some((flown, target)) = self
            .state
            .active()
            .and_then(|a| a.plan.vertical.map(|x| (x, a.target_id.clone())))
        {
            path_of(Some(flown), &mut path);
            let kept = self.climb_score(&path, intruders, reports);
            let sense = Sense::of(flown.rate_m_s).map_or(Sense::Climb, Sense::opposite);
            let other = escape(sense, t_s);
            path_of(Some(other), &mut later);
            let reversed = self.climb_score(&later, intruders, reports);
            let gain_m = REVISION_GAIN * volume.horizontal_m;
            let top = reports
                .iter()
                .find(|r| intruders[r.index].id == target)
                .filter(|_| !kept.keeps() && reversed.clearly_nearer_miss_than(&kept, gain_m));
            self.path_a = path;
            self.path_b = later;
            let top = top?;
            return Some(choice(top, other, reversed));
        }
        path_of(None, &mut path);
        let mut threat: Option<(&IntruderReport, f64)> = None;
        for r in reports {
            let tr = self.track_of(intruders, r.index);
            let req = Requirement::new(volume, None, now_of(&r.relative));
            let Some(loss_s) = predict(&path, &tr, &req).loss_s else {
                continue;
            };
            if loss_s > due_s {
                continue;
            }
            // standing on, it holds while an escape begun a slack later still keeps the tier
            if r.assessment.right_of_way == RightOfWay::Ownship {
                let waits = [Sense::Climb, Sense::Descend].into_iter().any(|s| {
                    path_of(Some(escape(s, t_s + res.last_resort_slack_s)), &mut later);
                    keeps(&later, &tr, &tier)
                });
                if waits {
                    continue;
                }
            }
            if threat.is_none_or(|(_, l)| loss_s < l) {
                threat = Some((r, loss_s));
            }
        }
        let chosen = threat.map(|(top, _)| {
            // the sense that does better against every intruder; on a tie, away from the threat
            let first = Sense::away_from_traffic(top.relative.dp_m);
            let [away, toward] = [first, first.opposite()].map(|sense| {
                let vertical = escape(sense, t_s);
                path_of(Some(vertical), &mut path);
                (vertical, self.climb_score(&path, intruders, reports))
            });
            (
                top,
                if toward.1.nearer_miss_than(&away.1) {
                    toward
                } else {
                    away
                },
            )
        });
        self.path_a = path;
        self.path_b = later;
        let (top, (vertical, score)) = chosen?;
        Some(choice(top, vertical, score))
    }

    /// How a climbing or descending `path` does against every intruder: its margin from the
    /// protection volume with the buffer, and when it loses it, how far into the NMAC volume
    /// it comes (from the end of the response delay, graded by the vertical distance).
    fn climb_score(
        &self,
        path: &[Vec3],
        intruders: &[Intruder],
        reports: &[IntruderReport],
    ) -> Score {
        let res = &self.cfg.resolution;
        let margin_m = reports
            .iter()
            .map(|r| {
                let req = Requirement::new(self.volume(), Some(res), now_of(&r.relative))
                    .for_speed(intruders[r.index].state.ground_speed_m_s());
                predict(path, &self.track_of(intruders, r.index), &req).margin_m
            })
            .fold(f64::INFINITY, f64::min);
        Score {
            margin_m,
            shortfall_m: if margin_m < 0.0 {
                self.near_miss_m(path, intruders, reports.iter())
            } else {
                0.0
            },
        }
    }
}

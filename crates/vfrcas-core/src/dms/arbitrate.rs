//! Which intruder the cycle serves and with which manoeuvre: every intruder is re-judged every
//! cycle. A hold for one intruder does not mask a give-way duty to another; the manoeuvre in
//! progress is checked against every intruder and revised when its path would come within the
//! clearance of one.

use super::advise::{Ra, Rule};
use super::manoeuvre::{ManoeuvreConfig, Plan, PlanError};
use super::planning::{plan, same_side_alternative};
use super::prediction::{min_sep_along, own_path};
use super::{Active, Advisory, Dms, IntruderReport, Side};
use crate::traffic::{AircraftState, Intruder};

/// The plan in progress is checked over at least this horizon, s.
pub(super) const PLAN_CHECK_HORIZON_S: f64 = 60.0;

/// A rules plan is flown ahead against the intruders that count over its manoeuvre time, up
/// to this, s.
const CHOICE_HORIZON_S: f64 = 90.0;

/// The horizon of [`Dms::choose`] and [`Dms::settle`], s.
fn choice_horizon_s(m: &ManoeuvreConfig) -> f64 {
    CHOICE_HORIZON_S.min(m.manoeuvre_time_s)
}

/// A revision replaces the plan in progress when it keeps the clearance from every intruder or
/// improves the worst predicted separation by at least this fraction of the clearance (so that
/// two poor plans do not take turns).
const REVISION_MARGIN: f64 = 0.1;

/// What the arbitration decided.
pub(super) struct Choice {
    pub advisory: Advisory,
    pub plan: Option<Plan>,
    /// The worst predicted separation of the choice from the intruders that count, m
    /// (infinity while the choice is unsettled).
    pub worst_m: f64,
    /// The plan has not been flown ahead against its own target yet: with the verification
    /// on and no other intruder that counts and is in reach, [`Dms::choose`] leaves that check
    /// to the verification ([`Dms::settle`]), which first drops a plan that the path flown
    /// without it does not need. A plan never starts unsettled.
    pub unsettled: bool,
}

impl Dms {
    /// The advisory of the cycle and, when a manoeuvre should start, its plan.
    ///
    /// The advisory serves the highest-priority intruder that has one, except that a hold (or
    /// level-off) for it gives way to a give-way duty that is due (a turning advisory, CF,
    /// within the trigger time) to another intruder: that one is served, and the held one
    /// counts in the check below. `forced` serves the given intruder with a plan from now
    /// (a revision of the plan in progress; a non-turning advisory is replaced by a right turn).
    ///
    /// Before a turn is given, it is checked against every other alerted intruder (any flag,
    /// closing): the planned path (1 s steps over the plan) and the intruder's straight-line
    /// projection. The turn "turns into" an intruder when it brings the ownship within the
    /// clearance `d_c` of it and closer than holding straight would. Then the mirrored turn is
    /// tried, and if it too fails, the candidate (rule's turn, mirrored turn, hold) with the
    /// largest worst-case predicted separation wins; either change is reported as
    /// [`Rule::AvoidOther`].
    pub(super) fn choose(
        &mut self,
        own: &AircraftState,
        intruders: &[Intruder],
        reports: &[IntruderReport],
        forced: Option<usize>,
    ) -> Result<Choice, PlanError> {
        let m = &self.cfg.manoeuvre;
        let due = |r: &IntruderReport| {
            Side::of(r.ra).is_some()
                && r.detection.cf
                && r.relative
                    .time_to_collision_s()
                    .is_some_and(|tc| tc <= m.trigger_time_s)
        };
        let none = Choice {
            advisory: Advisory::default(),
            plan: None,
            worst_m: f64::INFINITY,
            unsettled: false,
        };
        let (top, held) = match forced {
            Some(i) => match reports.iter().find(|r| r.index == i) {
                Some(r) => (r, None),
                None => return Ok(none),
            },
            None => {
                let Some(first) = reports.iter().find(|r| r.ra != Ra::None) else {
                    return Ok(none);
                };
                match reports.iter().find(|r| r.index != first.index && due(r)) {
                    Some(g) if Side::of(first.ra).is_none() => (g, Some(first.index)),
                    _ => (first, None),
                }
            }
        };
        let (top_ra, top_rule) = if forced.is_some() && Side::of(top.ra).is_none() {
            (Ra::RightRight, Rule::AvoidOther)
        } else {
            (top.ra, top.rule)
        };
        let mut adv = Advisory {
            intruder: Some(top.index),
            ra: top_ra,
            rule: top_rule,
            encounter: top.assessment.encounter,
        };
        if Side::of(top_ra).is_none() {
            return Ok(Choice {
                advisory: adv,
                ..none
            });
        }
        let wants_plan = m.enabled && (forced.is_some() || due(top));
        let target = &intruders[top.index];
        let turn_speed = self.turn_speed_m_s(own);
        let plan_for =
            |ra: Ra, rule: Rule| plan(ra, rule, top, own, &target.state, &self.cfg, turn_speed);
        let mut plan_now = plan_for(top_ra, top_rule)?;
        let counts = |r: &IntruderReport| {
            alerted(r) || r.index == top.index || Some(r.index) == held || forced.is_some()
        };
        // An advisory whose manoeuvre is not due yet, with no other intruder that counts, is
        // given as it is: the check below could only change the plan, which is not flown
        // (the plan is still made, so that one that cannot be flown is reported now).
        if !wants_plan && !reports.iter().any(|r| r.index != top.index && counts(r)) {
            return Ok(Choice {
                advisory: adv,
                ..none
            });
        }
        let horizon = choice_horizon_s(m);
        let (pos, psi, v) = (own.pos_m, own.heading_rad(), own.ground_speed_m_s());
        // an intruder that cannot come within the clearance in the horizon is left out
        let in_reach = |r: &IntruderReport| {
            let st = &intruders[r.index].state;
            r.relative.horizontal_range_m <= (v + st.ground_speed_m_s()) * horizon + m.clearance_m
        };
        // With no other intruder that counts and is in reach, the check below can only swap
        // the plan for the other manoeuvre on the rules' side (the knife-edge case against its
        // own target, when that is in reach): with the verification on, that is left to it,
        // which first drops a plan it does not need (`Dms::settle`).
        if forced.is_none()
            && self.cfg.resolution.enabled
            && !reports
                .iter()
                .any(|r| r.index != top.index && counts(r) && in_reach(r))
        {
            return Ok(Choice {
                advisory: adv,
                plan: wants_plan.then_some(plan_now),
                worst_m: f64::INFINITY,
                unsettled: wants_plan && in_reach(top),
            });
        }
        // the intruders that count, and their separation if the ownship holds straight
        let mut straight = std::mem::take(&mut self.path_b);
        own_path(None, pos, psi, v, horizon, &mut straight);
        self.near.clear();
        for r in reports.iter().filter(|r| counts(r) && in_reach(r)) {
            let st = &intruders[r.index].state;
            self.near.push((r.index, min_sep_along(&straight, st)));
        }
        self.path_b = straight;
        let mut path = std::mem::take(&mut self.path_a);
        let near = &self.near;
        let mut worst = |p: &Plan| -> (f64, bool, bool) {
            own_path(Some(p), pos, psi, v, horizon, &mut path);
            let mut worst = f64::INFINITY;
            let (mut into, mut fails) = (false, false);
            for &(i, d_straight) in near {
                let d = min_sep_along(&path, &intruders[i].state);
                if i == top.index {
                    // the manoeuvre fails its own target (a knife-edge geometry): within d_c / 2
                    fails |= d < 0.5 * m.clearance_m && d < d_straight - 1.0;
                } else {
                    // it turns into another alerted intruder: within d_c
                    into |= d < m.clearance_m && d < d_straight - 1.0;
                }
                worst = worst.min(d);
            }
            (worst, into, fails)
        };
        let (w_pref, into_pref, fails_pref) = worst(&plan_now);
        let mut w_chosen = w_pref;
        let mut chosen_plan = true;
        if fails_pref && !into_pref {
            // For the target alone the rules' side is kept; only the other manoeuvre on
            // that side may replace it (circle <-> RSL / RS-LS) when it does better.
            if let Some(alt) = same_side_alternative(&plan_now, own, &target.state, m) {
                let (w_alt, into_alt, _) = worst(&alt);
                if !into_alt && w_alt > w_pref {
                    plan_now = alt;
                    w_chosen = w_alt;
                }
            }
        } else if let Some((alt, w_alt)) = into_pref
            .then(|| same_side_alternative(&plan_now, own, &target.state, m))
            .flatten()
            .map(|alt| {
                let (w, into, _) = worst(&alt);
                (alt, w, into)
            })
            .filter(|&(_, w, into)| !into && w >= m.clearance_m.min(w_pref))
            .map(|(alt, w, _)| (alt, w))
        {
            // the other manoeuvre on the rules' side keeps separation from all: it is flown
            plan_now = alt;
            w_chosen = w_alt;
        } else if into_pref {
            let mirrored_ra = top_ra.mirrored();
            let mirrored = plan_for(mirrored_ra, Rule::AvoidOther)?;
            let (w_mir, into_mir, _) = worst(&mirrored);
            let w_hold = near.iter().map(|&(_, d)| d).fold(f64::INFINITY, f64::min);
            if !into_mir && w_mir >= m.clearance_m.min(w_pref) {
                adv.ra = mirrored_ra;
                plan_now = mirrored;
                w_chosen = w_mir;
            } else if w_hold >= w_pref.max(w_mir) {
                adv.ra = Ra::Hold;
                chosen_plan = false;
                w_chosen = w_hold;
            } else if w_mir > w_pref {
                adv.ra = mirrored_ra;
                plan_now = mirrored;
                w_chosen = w_mir;
            }
            // the rule's own turn kept (nothing better) keeps the rule's name
            if adv.ra != top_ra {
                adv.rule = Rule::AvoidOther;
            }
        }
        self.path_a = path;
        Ok(Choice {
            advisory: adv,
            plan: (wants_plan && chosen_plan).then_some(plan_now),
            worst_m: w_chosen,
            unsettled: false,
        })
    }

    /// The check [`Dms::choose`] left undone (`Choice::unsettled`), when no other intruder
    /// counts and is in reach: a manoeuvre that would bring the ownship within half the
    /// clearance of its own target, and closer than holding straight (a knife-edge
    /// geometry), is replaced by the other manoeuvre on the rules' side when that passes
    /// further from it. (With the verification on, a plan that close to its target loses the
    /// volume, and the verification sizes a resolution in its place: over 200,000 random
    /// single-intruder geometries the swap never changed the plan flown in the first cycle.)
    pub(super) fn settle(&mut self, own: &AircraftState, intruders: &[Intruder], c: &mut Choice) {
        if !std::mem::take(&mut c.unsettled) {
            return;
        }
        let (Some(plan_now), Some(top)) = (c.plan.as_mut(), c.advisory.intruder) else {
            return;
        };
        let m = &self.cfg.manoeuvre;
        let target = &intruders[top].state;
        let horizon = choice_horizon_s(m);
        let (pos, psi, v) = (own.pos_m, own.heading_rad(), own.ground_speed_m_s());
        let mut path = std::mem::take(&mut self.path_b);
        own_path(None, pos, psi, v, horizon, &mut path);
        let d_straight = min_sep_along(&path, target);
        own_path(Some(plan_now), pos, psi, v, horizon, &mut path);
        let d = min_sep_along(&path, target);
        c.worst_m = d;
        if d < 0.5 * m.clearance_m && d < d_straight - 1.0 {
            if let Some(mut alt) = same_side_alternative(plan_now, own, target, m) {
                own_path(Some(&alt), pos, psi, v, horizon, &mut path);
                let d_alt = min_sep_along(&path, target);
                if d_alt > d {
                    // a climb or descent carried over from the plan in progress goes on with it
                    alt.vertical = plan_now.vertical;
                    *plan_now = alt;
                    c.worst_m = d_alt;
                }
            }
        }
        self.path_b = path;
    }

    /// Checks the plan in progress (from the ownship's state now, then straight on, over at
    /// least [`PLAN_CHECK_HORIZON_S`]) against every intruder but its own target. When its path
    /// comes within the clearance of one, a plan from now for that intruder is chosen (on the
    /// rules' side when it keeps separation from all, see [`Dms::choose`]); it replaces the plan
    /// in progress when it keeps the clearance from all or does clearly better.
    pub(super) fn revision(
        &mut self,
        t_s: f64,
        own: &AircraftState,
        intruders: &[Intruder],
        reports: &[IntruderReport],
    ) -> Option<Choice> {
        let a = self.state.active()?;
        let m = &self.cfg.manoeuvre;
        if !m.enabled {
            return None;
        }
        let (pos, psi, v) = (own.pos_m, own.heading_rad(), own.ground_speed_m_s());
        let rest = remaining(a, t_s, v);
        let horizon = rest.manoeuvre_time_s.max(PLAN_CHECK_HORIZON_S);
        let mut path = std::mem::take(&mut self.path_a);
        own_path(Some(&rest), pos, psi, v, horizon, &mut path);
        let mut worst = f64::INFINITY;
        let mut threat = None;
        for r in reports {
            let intr = &intruders[r.index];
            let reach = (v + intr.state.ground_speed_m_s()) * horizon + m.clearance_m;
            if r.relative.horizontal_range_m > reach {
                continue;
            }
            let d = min_sep_along(&path, &intr.state);
            worst = worst.min(d);
            if intr.id != a.target_id && d < m.clearance_m && threat.is_none() {
                threat = Some(r.index);
            }
        }
        self.path_a = path;
        let clearance = m.clearance_m;
        let choice = self.choose(own, intruders, reports, Some(threat?)).ok()?;
        let better =
            choice.worst_m >= clearance || choice.worst_m > worst + REVISION_MARGIN * clearance;
        (choice.plan.is_some() && better).then_some(choice)
    }
}

/// The rest of the plan in progress, from now, at the speed `v`.
pub(super) fn remaining(a: &Active, t_s: f64, v: f64) -> Plan {
    let mut p = a.plan.clone();
    p.segments.drain(..a.segment.min(p.segments.len()));
    if let Some(s) = p.segments.first_mut() {
        let dt = t_s - a.segment_start_t_s;
        s.duration_s = (s.duration_s - dt).max(0.0);
        s.cap_s = (s.cap_s - dt).max(0.0);
    }
    p.speed_m_s = v;
    p.manoeuvre_time_s = p.segments.iter().map(|s| s.duration_s).sum();
    p
}

fn alerted(r: &IntruderReport) -> bool {
    // closing, whatever its encounter: traffic on a path that does not cross the ownship's has no
    // encounter by the rules (`Encounter::None`) but must not be turned into
    r.detection.any() && r.relative.closure_rate_m_s > 0.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dms::manoeuvre::ManoeuvreKind;
    use crate::dms::{CycleOutput, DmsConfig};
    use crate::traffic::Category;

    /// A converging intruder that the rules' circle would pass 54 m from: the RS-LS on the
    /// same side passes 196 m away. With the verification on, the choice leaves that check
    /// to it; without, it makes it itself; either way the same plan results.
    #[test]
    fn a_knife_edge_circle_is_swapped_for_the_same_side_alternative() {
        let own = AircraftState::new([0.0, 0.0, 1000.0], [33.640_101_711, 0.0, 0.0]);
        let intruders = [Intruder {
            id: "A".into(),
            state: AircraftState::new(
                [604.667_418_364, 222.454_156_317, 1000.0],
                [-12.940_641_526, -12.553_692_152, 0.0],
            ),
            category: Category::Powered,
        }];
        for verified in [true, false] {
            let mut cfg = DmsConfig::default();
            cfg.resolution.enabled = verified;
            let mut dms = Dms::new(cfg).unwrap();
            let mut out = CycleOutput::default();
            dms.step_into(0.0, &own, &intruders, &mut out).unwrap();
            let mut c = dms.choose(&own, &intruders, &out.intruders, None).unwrap();
            let kind = |c: &Choice| c.plan.as_ref().map(|p| p.kind);
            assert_eq!(c.unsettled, verified);
            if verified {
                assert_eq!(kind(&c), Some(ManoeuvreKind::Circle));
                dms.settle(&own, &intruders, &mut c);
                assert!(!c.unsettled);
            }
            assert_eq!(kind(&c), Some(ManoeuvreKind::RsLs), "verified: {verified}");
            assert!((150.0..250.0).contains(&c.worst_m), "{}", c.worst_m);
            // settled once: a second call changes nothing
            let before = c.plan.clone();
            dms.settle(&own, &intruders, &mut c);
            assert_eq!(c.plan, before);
        }
    }
}

//! The verified resolution: every cycle the path the ownship will fly (the plan in progress,
//! the one about to start, the parallel leg and the capture, or straight ahead) is flown ahead
//! against every intruder's straight projection. When it would lose the protection volume
//! (`well_clear`) within the alerting time, a resolution sized by verification replaces it: the
//! rules choose the side and the duty, the smallest heading change that keeps the volume (with
//! a buffer for the intruder's speed and heading errors) chooses the size.
//!
//! The stand-on aircraft holds while the give-way one can still act: it acts only at its
//! computed last-resort point, the last cycle from which (after its response delay and a
//! decision slack) one of its own manoeuvres still keeps the NMAC volume plus a margin.
//! Once it has acted, its last resort is revised as any resolution is, when the plan would lose
//! what the last resort keeps within the alerting time.

use super::advise::{Ra, Rule};
use super::arbitrate::Choice;
use super::assess::{Encounter, RightOfWay};
use super::manoeuvre::{can_turn, escape_plan, Plan, Segment, Style, TurnChoice};
use super::pipeline::{after_pipeline, followed};
use super::prediction::own_path_every;
use super::vertical::{set_altitudes, Sense, Vertical, VerticalReason};
use super::volume::{LastResortKeeps, Volume};
use super::{Advisory, Dms, IntruderReport, Side, State};
use crate::geometry::{horizontal_closest_s, wrap_pi, Vec3};
use crate::traffic::{AircraftState, Intruder};

/// The heading changes tried on each side, degrees, smallest first: the first that keeps the
/// volume from every intruder is flown.
/// 0 holds the heading flown (after a turn back that would lose the volume).
const HEADING_CHANGES_DEG: [f64; 14] = [
    0.0, 10.0, 20.0, 30.0, 45.0, 60.0, 75.0, 90.0, 105.0, 120.0, 135.0, 150.0, 165.0, 180.0,
];

/// The planned length of a resolution's final leg, s: it ends on its target's RF once turning
/// back is clear, or at this plus `manoeuvre.max_resolve_wait_s` (then the path flown is
/// verified again like any other).
const ESCAPE_HOLD_S: f64 = 30.0;

pub(super) use super::clearance::VERIFY_STEP_S;
use super::clearance::{keeps, margin_below, now_of, predict, Now, Requirement, Track};
use super::score::{Score, REVISION_GAIN};

/// The predicted path every [`VERIFY_STEP_S`], climbing at the ownship's vertical speed
/// `vz_m_s` (the plans are horizontal), or with the plan's vertical escape from when the
/// follower flies it (`clock`: the time now and the response delay, s; see
/// [`set_altitudes`]).
pub(super) fn own_path(
    plan: Option<&Plan>,
    (pos, heading, speed, vz_m_s): (Vec3, f64, f64, f64),
    (clock, horizon_s): ((f64, f64), f64),
    out: &mut Vec<Vec3>,
) {
    own_path_every(VERIFY_STEP_S, plan, pos, heading, speed, horizon_s, out);
    let vertical = plan.and_then(|p| p.vertical);
    if vz_m_s != 0.0 || vertical.is_some() {
        let climb = vertical.map(|v| (v, clock.0, clock.1));
        set_altitudes(out, VERIFY_STEP_S, (pos.z, vz_m_s), climb);
    }
}

/// A turn from `psi` onto `heading` at the candidates' rate after `wait_s`, then that heading
/// (the parallel leg, the turn back).
fn turn_onto(
    heading: f64,
    psi: f64,
    turn: TurnChoice,
    v: f64,
    wait_s: f64,
    horizon_s: f64,
) -> Plan {
    let d = wrap_pi(heading - psi);
    escape_plan(
        if d >= 0.0 { 1 } else { -1 },
        d.abs(),
        turn,
        v,
        wait_s,
        horizon_s,
        0.0,
    )
}

/// Where no rule of the air applies (rule `separation`), the right turn is flown unless the
/// left one needs a heading change smaller by more than this, rad (45 degrees).
const RIGHT_PREFERENCE_RAD: f64 = std::f64::consts::FRAC_PI_4;

/// A plan in progress (or a rules plan) is kept while it loses at most this fraction of the
/// volume's radius: a plan sized to the volume exactly meets it within the sampling error.
const KEEP_TOLERANCE: f64 = 0.03;

/// The closest horizontal approach within `horizon_s` of two aircraft flying straight, m
/// (infinity when they stay vertically apart by the widest volume, 500 ft, all along).
fn straight_closest_m(own: &AircraftState, intr: &AircraftState, horizon_s: f64) -> f64 {
    let d = intr.pos_m - own.pos_m;
    let dv = intr.vel_m_s - own.vel_m_s;
    if d.z.abs() - dv.z.abs() * horizon_s >= 500.0 * crate::geometry::FT_M {
        return f64::INFINITY;
    }
    let t = horizontal_closest_s(d, dv, horizon_s);
    ((d.x + dv.x * t).powi(2) + (d.y + dv.y * t).powi(2)).sqrt()
}

/// One candidate and how it does.
#[derive(Clone, Debug)]
struct Candidate {
    plan: Plan,
    side: Side,
    score: Score,
}

/// Which intruder needs a resolution, and why.
#[derive(Clone, Copy, Debug)]
struct Threat {
    index: usize,
    loss_s: f64,
    /// The ownship stands on and has reached its last resort, which keeps this volume.
    last_resort: Option<LastResortKeeps>,
}

impl Dms {
    /// The verification of this cycle: `choice` is what the rules decided (a plan about to
    /// start, or none). Returns a replacement when the path to be flown would lose the
    /// protection volume within the alerting time from an intruder that the ownship must avoid
    /// now (or, standing on, at its last-resort point), and a better path exists. A plan
    /// the choice left unsettled (`Choice::unsettled`) is settled here once it is needed.
    pub(super) fn verify(
        &mut self,
        t_s: f64,
        own: &AircraftState,
        intruders: &[Intruder],
        reports: &[IntruderReport],
        mut choice: Option<&mut Choice>,
    ) -> Option<Choice> {
        let res = &self.cfg.resolution;
        if !res.enabled || !self.cfg.manoeuvre.enabled {
            return None;
        }
        let (pos, psi, v, vz) = (
            own.pos_m,
            own.heading_rad(),
            own.ground_speed_m_s(),
            own.vel_m_s.z,
        );
        // an ownship that cannot turn climbs or descends (dms/climb_only.rs)
        let Some(turn) = self.escape_turn(self.turn_speed_m_s(own)) else {
            // the rules' plan may still start when the climb or descent is not due
            if let Some(c) = choice {
                self.settle(own, intruders, c);
            }
            return self.climb_only(t_s, own, intruders, reports);
        };
        let horizon = res.horizon_s;
        let volume = self.volume();
        let delay = self.cfg.ownship.response_delay_s;
        let due_s = self.resolution_due_s();
        let clock = (t_s, delay);
        // Behind a delay the follower first flies what it still has of the commands published
        // (the pipeline), and anything new starts from the heading that leaves it on.
        let mut prefix = std::mem::take(&mut self.pipeline);
        let ahead_psi = self.fill_pipeline(t_s, psi, &mut prefix);
        let after_prefix = |plan: Option<Plan>| after_pipeline(&prefix, plan, turn, v, horizon);
        let mut path = std::mem::take(&mut self.path_a);
        // A rules plan starts only against a predicted loss of the volume: when the path flown
        // without it (straight, or the parallel leg) keeps the volume from every intruder, the
        // advisory stands as it is and no manoeuvre is flown.
        if let Some(c) = choice.as_deref().filter(|c| c.plan.is_some()) {
            let without = after_prefix(match &self.state {
                State::AwaitingReturn | State::Capturing => self
                    .track
                    .map(|(_, track)| turn_onto(track, ahead_psi, turn, v, 0.0, horizon)),
                _ => None,
            });
            own_path(
                without.as_ref(),
                (pos, psi, v, vz),
                (clock, horizon),
                &mut path,
            );
            let kept = reports.iter().all(|r| {
                let tr = self.track_of(intruders, r.index);
                let req = Requirement::new(volume, None, now_of(&r.relative));
                keeps(&path, &tr, &req)
            });
            if kept {
                self.path_a = path;
                self.pipeline = prefix;
                return Some(Choice {
                    advisory: c.advisory,
                    plan: None,
                    worst_m: c.worst_m,
                    unsettled: false,
                });
            }
        }
        // the plan is needed: the check against its own target that the choice left undone
        if let Some(c) = choice.as_deref_mut() {
            self.settle(own, intruders, c);
        }
        let res = &self.cfg.resolution;
        // the path to be flown
        let planned = choice.as_deref().and_then(|c| c.plan.as_ref());
        // a plan in progress is flown ahead from the heading it says the aircraft has now: the
        // guidance makes up the lag of the roll-in
        let mut from_psi = psi;
        let current: Option<Plan> = match (planned, &self.state) {
            (Some(p), _) => after_prefix(Some(p.clone())),
            (None, State::Avoiding(a) | State::Returning(a)) => {
                let (plan, heading) = followed(a, (t_s, delay), (psi, v), &self.published);
                from_psi = heading;
                Some(plan)
            }
            (None, State::AwaitingReturn | State::Capturing) => after_prefix(
                self.track
                    .map(|(_, track)| turn_onto(track, ahead_psi, turn, v, 0.0, horizon)),
            ),
            (None, State::Idle | State::Holding) => after_prefix(None),
        };
        // flying straight, the closest approach of the two straight lines bounds the margin:
        // the path is built only for an intruder that may come within the volume
        let straight = current.is_none();
        let mut built = false;
        let reach =
            |st: &AircraftState| (v + st.ground_speed_m_s()) * horizon + volume.horizontal_m;
        let mut threat: Option<Threat> = None;
        let mut scratch = std::mem::take(&mut self.path_b);
        for r in reports {
            let st = &intruders[r.index].state;
            let tr = self.track_of(intruders, r.index);
            if r.relative.horizontal_range_m > reach(st) {
                continue;
            }
            let now = now_of(&r.relative);
            if straight {
                let closest = straight_closest_m(own, st, horizon);
                if closest >= volume.horizontal_m {
                    continue;
                }
            }
            if !built {
                own_path(
                    current.as_ref(),
                    (pos, from_psi, v, vz),
                    (clock, horizon),
                    &mut path,
                );
                built = true;
            }
            let keep = Requirement::new(volume, None, now);
            let p = predict(&path, &tr, &keep);
            let Some(loss_s) = p.loss_s else { continue };
            if p.margin_m >= -KEEP_TOLERANCE * volume.horizontal_m {
                continue;
            }
            // flying the last resort against it already: the nose swung by the manoeuvre does
            // not make it a fresh encounter, and having acted the aircraft no longer waits for
            // a last-resort point (one computed from straight flight after the delay, while
            // the follower is still turning through the commands published): a revision is
            // due as any resolution's is
            let acting = self.state.active().is_some_and(|a| {
                a.rule == Rule::LastResort && a.target_id == intruders[r.index].id
            });
            let stand_on = r.assessment.right_of_way == RightOfWay::Ownship
                && r.assessment.encounter != Encounter::None;
            let (due, last_resort) = if acting {
                // what the last resort keeps (under `nmac`, the loss of well clear is accepted)
                let tier = self.cfg.resolution.last_resort_keeps;
                let kept = keeps(&path, &tr, &self.last_resort_requirement(tier, now));
                (!kept && loss_s <= due_s, Some(tier))
            } else if stand_on {
                let tier = self.last_resort_due(own, &path, &tr, now, turn, &mut scratch);
                (tier.is_some(), tier)
            } else {
                (loss_s <= due_s, None)
            };
            if due && threat.is_none_or(|t| loss_s < t.loss_s) {
                threat = Some(Threat {
                    index: r.index,
                    loss_s,
                    last_resort,
                });
            }
        }
        self.path_b = scratch;
        let Some(threat) = threat else {
            self.path_a = path;
            self.pipeline = prefix;
            return None;
        };
        let top = reports.iter().find(|r| r.index == threat.index)?;
        // A plan younger than the slack is replaced only when it would lose the last-resort
        // volume, so that a follower is not handed one new turn after another. (It was the
        // response delay plus the slack, while a revision within the delay started from the
        // wrong heading; now a revision starts where the pipeline leaves the follower, and
        // the 12.5 s pilot is no longer held to a plan for 18.5 s: 20,000 encounters, NMAC
        // 17 to 15, the 5 s pilot 1 to 0.) One that would lose it is replaced like any
        // other, by a best effort too when that is clearly better: it had been kept then, and
        // intruders that turned or changed their climb just after a plan started met the
        // ownship on it (20,000 encounters: the 12.5 s pilot's NMACs 8 to 5, the noisy
        // autonomous 1 to 0).
        let young = planned.is_none()
            && self
                .state
                .active()
                .is_some_and(|a| t_s - a.start_t_s < res.last_resort_slack_s);
        if young {
            let tr = self.track_of(intruders, threat.index);
            // what it must lose: the NMAC tier's volume, a near collision
            let lr = self.last_resort_requirement(LastResortKeeps::Nmac, now_of(&top.relative));
            if keeps(&path, &tr, &lr) {
                self.path_a = path;
                self.pipeline = prefix;
                return None;
            }
        }
        let (preferred, rule) = if threat.last_resort.is_some() {
            let side = match top.assessment.encounter {
                // a stand-on aircraft does not turn towards traffic on its side: right
                Encounter::ConvergingLeft | Encounter::ConvergingRight => Some(Side::Right),
                _ => None,
            };
            (side, Rule::LastResort)
        } else {
            match (Side::of(top.ra), top.ra) {
                (Some(s), _) => (Some(s), top.rule),
                (None, Ra::LevelOff) => (Some(Side::Right), Rule::HeadOnRight),
                _ => (None, Rule::Separation),
            }
        };
        // every candidate against every intruder that counts, with the buffer, the threat
        // first; the worst margin, or a value below `cutoff` as soon as it is known to be below
        // it (the candidate is then of no use: not kept and not the best)
        let judge = |path: &[Vec3], cutoff: f64| {
            let threat_first = reports
                .iter()
                .filter(|r| r.index == threat.index)
                .chain(reports.iter().filter(|r| r.index != threat.index));
            let mut worst = f64::INFINITY;
            for r in threat_first {
                if r.relative.horizontal_range_m > reach(&intruders[r.index].state) {
                    continue;
                }
                // the last-resort volume as in the check that found the last-resort point
                let req = match threat.last_resort.filter(|_| r.index == threat.index) {
                    Some(tier) => self.last_resort_requirement(tier, now_of(&r.relative)),
                    None => Requirement::new(volume, Some(res), now_of(&r.relative)),
                }
                .for_speed(intruders[r.index].state.ground_speed_m_s());
                let track = self.track_of(intruders, r.index);
                worst = worst.min(margin_below(path, &track, &req, cutoff));
                if worst < cutoff {
                    break;
                }
            }
            worst
        };
        // The score of a path: its margin, or a value below `cutoff` once known to be below
        // it; with `near`, when it does not keep the volume, how far it comes into the NMAC
        // volume (`Dms::near_miss_m`): what a vertical escape is judged by. Its margin from the
        // protection volume does not tell: behind a delay its worst is often where every path
        // is alike (a pass inside the volume already, within the pipeline), and a climb or
        // descent counts there only once it leaves the volume's buffered half-height (150 m).
        let score_of =
            |plan: Option<&Plan>, heading: f64, path: &mut Vec<Vec3>, cutoff: f64, near: bool| {
                own_path(plan, (pos, heading, v, vz), (clock, horizon), path);
                let margin_m = judge(path, cutoff);
                let shortfall_m = if near && margin_m < 0.0 {
                    let in_reach = reports.iter().filter(|r| {
                        r.relative.horizontal_range_m <= reach(&intruders[r.index].state)
                    });
                    self.near_miss_m(path, intruders, in_reach)
                } else {
                    0.0
                };
                Score {
                    margin_m,
                    shortfall_m,
                }
            };
        let flown = |plan: &Plan| after_prefix(Some(plan.clone()));
        let gain_m = REVISION_GAIN * volume.horizontal_m;
        // The stand-on aircraft's last resort by the rules first (the right orbit for traffic
        // from the left, the pass-behind turn for traffic from the right): it lets the other
        // pass and comes back to the heading flown, where a heading change alone may leave the
        // two side by side.
        if threat.last_resort.is_some() && preferred == Some(Side::Right) {
            let st = &intruders[threat.index].state;
            if let Ok(p) = super::planning::plan(
                Ra::RightRight,
                Rule::LastResort,
                top,
                own,
                st,
                &self.cfg,
                self.turn_speed_m_s(own),
            ) {
                own_path(
                    flown(&p).as_ref(),
                    (pos, psi, v, vz),
                    (clock, horizon),
                    &mut path,
                );
                let m = judge(&path, f64::NEG_INFINITY);
                if m >= 0.0 {
                    self.path_a = path;
                    self.pipeline = prefix;
                    return Some(Choice {
                        advisory: Advisory {
                            intruder: Some(threat.index),
                            ra: Ra::RightRight,
                            rule: Rule::LastResort,
                            encounter: top.assessment.encounter,
                        },
                        plan: Some(p),
                        worst_m: m,
                        unsettled: false,
                    });
                }
            }
        }
        // The plan in progress judged as the candidates are (the buffer, the last-resort
        // tier), for the comparison that may replace it: judged against the bare volume it
        // had looked a few hundred metres worse than a candidate that was in fact no better,
        // and a stand-on's last resort was replaced by a best effort every cycle, alternately
        // right and left (20,000 encounters behind the 12.5 s pilot, encounter 8007).
        let current_judged = |near: bool, path: &mut Vec<Vec3>| match (planned, &current) {
            (None, Some(c)) => Some(score_of(Some(c), from_psi, path, f64::NEG_INFINITY, near)),
            _ => None,
        };
        let current_score = current_judged(false, &mut path);
        // a vertical escape in progress goes on with whatever turn replaces its own
        let sticky = self.state.active().and_then(|a| a.plan.vertical);
        let mut best: Option<Candidate> = None;
        let mut first_ok: [Option<Candidate>; 2] = [None, None];
        for (k, side) in [Side::Right, Side::Left].into_iter().enumerate() {
            for deg in HEADING_CHANGES_DEG {
                let mut plan = escape_plan(
                    side.sign(),
                    deg.to_radians(),
                    turn,
                    v,
                    0.0,
                    ESCAPE_HOLD_S,
                    self.cfg.manoeuvre.max_resolve_wait_s,
                );
                plan.vertical = sticky;
                // judged as flown: the pipeline of the response delay first; of use only
                // when kept (0) or better than the best so far
                let cutoff = best
                    .as_ref()
                    .map_or(f64::NEG_INFINITY, |b| b.score.margin_m.min(0.0));
                let score = score_of(flown(&plan).as_ref(), psi, &mut path, cutoff, false);
                let c = Candidate { plan, side, score };
                if best.as_ref().is_none_or(|b| score.better_than(&b.score)) {
                    best = Some(c.clone());
                }
                if score.keeps() {
                    first_ok[k] = Some(c);
                    break;
                }
            }
        }
        let [right, left] = first_ok;
        // where no rule applies, the right turn (the rules' habit: head-on and overtaking pass
        // right) unless the left one is smaller by more than RIGHT_PREFERENCE_RAD; otherwise
        // (the overtaken aircraft's last resort) the smaller turn, right on a tie, so that it
        // turns away from an overtaker that passes on its right
        let bias = if rule == Rule::Separation {
            RIGHT_PREFERENCE_RAD
        } else {
            0.0
        };
        let by_size = |a: Option<Candidate>, b: Option<Candidate>| match (a, b) {
            (Some(a), Some(b)) => Some(
                if b.plan.heading_change_rad + bias < a.plan.heading_change_rad {
                    b
                } else {
                    a
                },
            ),
            (a, b) => a.or(b),
        };
        // The stand-on aircraft's last resort has no side in the rules (SERA.3210: it acts
        // as will best aid to avoid collision); its right turn is this DMS's habit, and the
        // left one, when only that keeps the volume, is still its last resort, not a departure
        // from the rules.
        let other_side = if rule == Rule::LastResort {
            Rule::LastResort
        } else {
            Rule::OppositeSide
        };
        let picked = match preferred {
            Some(Side::Right) => match (right, left) {
                (Some(c), _) => Some((c, rule)),
                (None, Some(c)) => Some((c, other_side)),
                (None, None) => best.map(|c| (c, Rule::BestEffort)),
            },
            Some(Side::Left) => match (left, right) {
                (Some(c), _) => Some((c, rule)),
                (None, Some(c)) => Some((c, other_side)),
                (None, None) => best.map(|c| (c, Rule::BestEffort)),
            },
            // right first: a tie goes to the right
            None => match by_size(right, left) {
                Some(c) => Some((c, rule)),
                None => best.map(|c| (c, Rule::BestEffort)),
            },
        };
        // No turn keeps the volume: the best one with a climb or a descent, begun after the
        // response delay, when that is clearly better (the sense that does better; on a tie,
        // away from the threat). One already flown goes on: its turn was judged with it.
        let picked = picked.map(|(c, rule)| match (rule, sticky) {
            (Rule::BestEffort, Some(_)) => (c, Rule::Vertical),
            (Rule::BestEffort, None) if res.vertical_speed_m_s > 0.0 => {
                let first = Sense::away_from_traffic(top.relative.dp_m);
                let c = Candidate {
                    score: score_of(
                        flown(&c.plan).as_ref(),
                        psi,
                        &mut path,
                        f64::NEG_INFINITY,
                        true,
                    ),
                    ..c
                };
                let mut escape: Option<Candidate> = None;
                for sense in [first, first.opposite()] {
                    let mut plan = c.plan.clone();
                    plan.vertical = Some(Vertical {
                        rate_m_s: sense.sign() * res.vertical_speed_m_s,
                        since_t_s: t_s,
                        reason: VerticalReason::NoTurnKeeps,
                    });
                    let score = score_of(
                        flown(&plan).as_ref(),
                        psi,
                        &mut path,
                        f64::NEG_INFINITY,
                        true,
                    );
                    if escape
                        .as_ref()
                        .is_none_or(|e| score.nearer_miss_than(&e.score))
                    {
                        escape = Some(Candidate { plan, score, ..c });
                    }
                }
                match escape.filter(|e| e.score.clearly_nearer_miss_than(&c.score, gain_m)) {
                    Some(e) => (e, Rule::Vertical),
                    None => (c, rule),
                }
            }
            _ => (c, rule),
        });
        // a plan in progress is replaced only by a clearly better one (by a vertical escape
        // begun now, when it leaves a clearly nearer miss: only then is the plan's near miss
        // flown)
        let new_escape = picked
            .as_ref()
            .is_some_and(|(c, _)| sticky.is_none() && c.plan.vertical.is_some());
        let current_score = if new_escape {
            current_judged(true, &mut path)
        } else {
            current_score
        };
        self.path_a = path;
        self.pipeline = prefix;
        let (chosen, rule) = picked?;
        if current_score.is_some_and(|current| {
            if new_escape {
                !chosen.score.clearly_nearer_miss_than(&current, gain_m)
            } else {
                !chosen.score.clearly_better_than(&current, gain_m)
            }
        }) {
            return None;
        }
        Some(Choice {
            advisory: Advisory {
                intruder: Some(threat.index),
                ra: Ra::turn(chosen.side.sign(), true),
                rule,
                encounter: top.assessment.encounter,
            },
            plan: Some(chosen.plan),
            worst_m: chosen.score.margin_m,
            unsettled: false,
        })
    }

    /// True when turning back parallel to the original track now keeps the volume from every
    /// intruder: only then does a resolution sized by verification end on its target's RF.
    pub(super) fn turn_back_clear(
        &mut self,
        t_s: f64,
        own: &AircraftState,
        intruders: &[Intruder],
        reports: &[IntruderReport],
    ) -> bool {
        let Some((_, track)) = self.track else {
            return true;
        };
        let (pos, psi, v) = (own.pos_m, own.heading_rad(), own.ground_speed_m_s());
        let Some(turn) = self.escape_turn(self.turn_speed_m_s(own)) else {
            return true;
        };
        let horizon = self.cfg.resolution.horizon_s;
        let volume = self.volume();
        // behind a delay, turned back once the pipeline of published commands is flown
        let mut prefix = std::mem::take(&mut self.pipeline);
        let ahead_psi = self.fill_pipeline(t_s, psi, &mut prefix);
        let back = after_pipeline(
            &prefix,
            Some(turn_onto(track, ahead_psi, turn, v, 0.0, horizon)),
            turn,
            v,
            horizon,
        );
        let on = after_pipeline(&prefix, None, turn, v, horizon);
        self.pipeline = prefix;
        let mut path = std::mem::take(&mut self.path_b);
        let clock = (t_s, self.cfg.ownship.response_delay_s);
        let worst = |plan: Option<&Plan>, path: &mut Vec<Vec3>| {
            own_path(plan, (pos, psi, v, own.vel_m_s.z), (clock, horizon), path);
            reports
                .iter()
                .map(|r| {
                    let tr = self.track_of(intruders, r.index);
                    let req = Requirement::new(volume, None, now_of(&r.relative));
                    predict(path, &tr, &req).margin_m
                })
                .fold(f64::INFINITY, f64::min)
        };
        let back_m = worst(back.as_ref(), &mut path);
        // clear when it keeps the volume, or does no worse than holding on (two aircraft on
        // parallel tracks inside the volume would otherwise hold on for ever)
        let clear = back_m >= -KEEP_TOLERANCE * volume.horizontal_m
            || back_m >= worst(on.as_ref(), &mut path);
        self.path_b = path;
        clear
    }

    /// Fills `prefix` with the pipeline of published commands that the follower,
    /// `response_delay_s` behind, still flies from `t_s`, and returns the heading it leaves the
    /// follower on from `psi`.
    pub(super) fn fill_pipeline(&self, t_s: f64, psi: f64, prefix: &mut Vec<Segment>) -> f64 {
        let delay = self.cfg.ownship.response_delay_s;
        self.published.pipeline(t_s, delay, t_s, prefix);
        let turned: f64 = prefix
            .iter()
            .map(|s| s.heading_rate_rad_s * s.duration_s)
            .sum();
        psi + turned
    }

    /// What the stand-on aircraft's last resort keeps of a volume: the protection volume with
    /// the buffer of the intruder's errors, as every resolution, or the NMAC volume grown by
    /// `last_resort_margin_m`, which has its margin already.
    fn last_resort_requirement(&self, tier: LastResortKeeps, now: Now) -> Requirement {
        let res = &self.cfg.resolution;
        match tier {
            LastResortKeeps::WellClear => Requirement::new(self.volume(), Some(res), now),
            LastResortKeeps::Nmac => Requirement::new(
                Volume::nmac_with_margin(res.last_resort_margin_m),
                None,
                now,
            ),
        }
    }

    /// The stand-on aircraft's last-resort point against `intr` (its path ahead `path`): it
    /// holds while one of its own manoeuvres, started after its response delay and the slack,
    /// still keeps the last-resort volume, and acts at the last cycle where that is true. Under
    /// `well_clear` the protection volume is tried first; when even acting now (after the
    /// delay) could not keep it, that point has passed, and the aircraft holds on until the
    /// NMAC tier's point, so that a give-way aircraft that is acting is not met by a late
    /// turn. Returns the tier whose point it is, or `None` to hold.
    fn last_resort_due(
        &self,
        own: &AircraftState,
        path: &[Vec3],
        intr: &Track,
        now: Now,
        turn: TurnChoice,
        scratch: &mut Vec<Vec3>,
    ) -> Option<LastResortKeeps> {
        let res = &self.cfg.resolution;
        let delay = self.cfg.ownship.response_delay_s;
        let tiers: &[LastResortKeeps] = match res.last_resort_keeps {
            LastResortKeeps::WellClear => &[LastResortKeeps::WellClear, LastResortKeeps::Nmac],
            LastResortKeeps::Nmac => &[LastResortKeeps::Nmac],
        };
        for &tier in tiers {
            let req = self.last_resort_requirement(tier, now);
            if keeps(path, intr, &req) {
                continue;
            }
            // whether a manoeuvre keeps the volume itself: inside it already, the relaxed
            // requirement (open the distance at 3 m/s) could be met by waiting, cycle after
            // cycle, and the aircraft would hold on to the end
            let whole = self.last_resort_requirement(tier, (f64::INFINITY, 0.0));
            let wait = delay + res.last_resort_slack_s;
            if self.any_keeps(own, intr, &whole, turn, wait, scratch) {
                return None;
            }
            let last_tier = tier == LastResortKeeps::Nmac;
            if last_tier || self.any_keeps(own, intr, &whole, turn, delay, scratch) {
                return Some(tier);
            }
        }
        None
    }

    /// True when some manoeuvre started `wait_s` from now keeps `req` from `intr`.
    fn any_keeps(
        &self,
        own: &AircraftState,
        intr: &Track,
        req: &Requirement,
        turn: TurnChoice,
        wait_s: f64,
        path: &mut Vec<Vec3>,
    ) -> bool {
        let (pos, psi, v) = (own.pos_m, own.heading_rad(), own.ground_speed_m_s());
        let horizon = self.cfg.resolution.horizon_s;
        let mut try_one = |(side, k): (Side, usize)| {
            let deg = HEADING_CHANGES_DEG[k];
            let plan = escape_plan(side.sign(), deg.to_radians(), turn, v, wait_s, horizon, 0.0);
            // an escape plan flies no vertical: the clock is of no use
            own_path(
                Some(&plan),
                (pos, psi, v, own.vel_m_s.z),
                ((0.0, 0.0), horizon + wait_s),
                path,
            );
            keeps(path, intr, req)
        };
        // the one that worked last cycle first: it usually still does
        if let Some(h) = self.last_resort_hint.get().filter(|&h| try_one(h)) {
            self.last_resort_hint.set(Some(h));
            return true;
        }
        let found = [Side::Right, Side::Left]
            .into_iter()
            .flat_map(|side| (0..HEADING_CHANGES_DEG.len()).map(move |k| (side, k)))
            .find(|&c| try_one(c));
        self.last_resort_hint.set(found);
        found.is_some()
    }

    /// The turn of the resolution candidates: the double advisory's rate of the exaggerated
    /// style, at the usable bank (eq. 4-6).
    pub(super) fn escape_turn(&self, speed_m_s: f64) -> Option<TurnChoice> {
        let (bank, max_rate) = self.performance(speed_m_s);
        can_turn(speed_m_s, bank).ok()?;
        Some(TurnChoice {
            style: Style::Exaggerated,
            heading_rate_rad_s: self.cfg.manoeuvre.exaggerated_rate_fraction[1] * max_rate,
            heading_change_rad: std::f64::consts::PI,
        })
    }

    /// Intruder `i` of the picture as the verification projects it (with its measured turn).
    pub(super) fn track_of(&self, intruders: &[Intruder], i: usize) -> Track {
        Track {
            state: intruders[i].state,
            turn_rad_s: self.turns.get(i).copied().unwrap_or(0.0),
        }
    }

    /// A resolution is due when the volume would be lost within this, s: the alerting time,
    /// the response delay and the named volume's own alerting time.
    pub(super) fn resolution_due_s(&self) -> f64 {
        self.cfg.resolution.alerting_time_s
            + self.cfg.ownship.response_delay_s
            + self.cfg.well_clear.alerting_time_s()
    }

    /// The protection volume of the configuration.
    pub(super) fn volume(&self) -> Volume {
        self.cfg.well_clear.volume(self.cfg.manoeuvre.clearance_m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn straight(state: AircraftState) -> Track {
        Track {
            state,
            turn_rad_s: 0.0,
        }
    }

    fn req(h: f64, now: f64) -> Requirement {
        Requirement::new(
            Volume {
                horizontal_m: h,
                vertical_m: 100.0,
            },
            None,
            (now, 0.0),
        )
    }

    #[test]
    fn closest_approach_between_samples_is_exact() {
        // ownship still at the origin; intruder passing 50 m abeam at 200 m/s, its closest
        // point half-way between two samples
        let path = vec![Vec3::new(0.0, 0.0, 0.0); 11];
        let intr = AircraftState::new([-500.0 - 100.0, 50.0, 0.0], [200.0, 0.0, 0.0]);
        let p = predict(&path, &straight(intr), &req(100.0, 1e9));
        assert!((p.margin_m - (50.0 - 100.0)).abs() < 1e-9, "{p:?}");
        // first below 100 m where x = -sqrt(100^2 - 50^2)
        let x = (100f64.powi(2) - 50f64.powi(2)).sqrt();
        let want = (600.0 - x) / 200.0;
        let got = p.loss_s.expect("lost");
        // the loss time is the first sample or closest point inside: within one step
        assert!(
            got >= want - 1e-9 && got <= want + VERIFY_STEP_S,
            "{got} vs {want}"
        );
    }

    #[test]
    fn vertically_separated_traffic_is_no_loss() {
        let path = vec![Vec3::new(0.0, 0.0, 0.0); 11];
        let intr = AircraftState::new([-600.0, 0.0, 150.0], [200.0, 0.0, 0.0]);
        let p = predict(&path, &straight(intr), &req(100.0, 1e9));
        assert_eq!(p.loss_s, None);
    }

    #[test]
    fn inside_the_volume_an_opening_path_is_kept() {
        // 60 m apart and opening at 5 m/s: more than the recovery rate, so kept
        let path: Vec<Vec3> = (0..=10)
            .map(|k| Vec3::new(0.0, -5.0 * VERIFY_STEP_S * k as f64, 0.0))
            .collect();
        let intr = AircraftState::new([0.0, 60.0, 0.0], [0.0, 0.0, 0.0]);
        assert_eq!(
            predict(&path, &straight(intr), &req(600.0, 60.0)).loss_s,
            None
        );
        // holding station is not
        let still = vec![Vec3::new(0.0, 0.0, 0.0); 11];
        assert!(predict(&still, &straight(intr), &req(600.0, 60.0))
            .loss_s
            .is_some());
    }
}

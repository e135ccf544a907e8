//! Closed-loop tests of the DMS state between cycles: every intruder re-judged each cycle
//! (a hold does not mask a give-way duty), re-planning during the turns for a new threat, and
//! intruders that drop out of the input for a while.
//!
//! Frame: x north, y east, z up; headings from north towards east. The ownship follows the
//! DMS's `guidance_rate_rad_s` exactly (explicit Euler at 0.2 s, as in tests/properties.rs
//! `fly`); intruders fly straight.

use vfrcas_core::dms::manoeuvre::ManoeuvreKind;
use vfrcas_core::dms::{CycleOutput, Dms, DmsConfig};
use vfrcas_core::geometry::{heading_unit, Vec3};
use vfrcas_core::traffic::{AircraftState, Category, Intruder};

mod common;
use common::{fly_loop, Own};

/// A straight-flying intruder that the input shows only inside `[appear_s, ...)` and outside
/// the gap `[gap.0, gap.1)`.
#[derive(Clone, Debug)]
struct Traffic {
    id: &'static str,
    /// Its state at t = 0.
    state0: AircraftState,
    appear_s: f64,
    gap: Option<(f64, f64)>,
}

impl Traffic {
    fn straight(id: &'static str, pos: [f64; 2], heading: f64, speed: f64) -> Self {
        Self {
            id,
            state0: AircraftState {
                pos_m: Vec3::new(pos[0], pos[1], 0.0),
                vel_m_s: heading_unit(heading) * speed,
            },
            appear_s: f64::NEG_INFINITY,
            gap: None,
        }
    }

    /// Passing through `at` (x, y) at time `t_s`.
    fn through(id: &'static str, at: [f64; 2], t_s: f64, heading: f64, speed: f64) -> Self {
        let v = heading_unit(heading) * speed;
        Self::straight(id, [at[0] - v.x * t_s, at[1] - v.y * t_s], heading, speed)
    }

    fn visible(&self, t: f64) -> bool {
        t >= self.appear_s - 1e-9 && !self.gap.is_some_and(|(a, b)| t >= a - 1e-9 && t < b - 1e-9)
    }
}

#[derive(Clone, Debug)]
struct Flight {
    /// Minimum horizontal separation from each traffic, m (between samples too).
    min_sep_m: Vec<f64>,
    /// The plan kinds flown, in order, with the time each started.
    kinds: Vec<(f64, ManoeuvreKind)>,
    /// The advisories given (t, intruder id, ra), each time it changes.
    advisories: Vec<(f64, Option<String>, String)>,
    /// The ownship's (t, position, heading) at every step.
    track: Vec<(f64, Vec3, f64)>,
}

/// Flies the ownship (from the origin, `heading`, `speed`) for `t_end_s` following the DMS.
fn fly(cfg: DmsConfig, heading: f64, speed: f64, traffic: &[Traffic], t_end_s: f64) -> Flight {
    let mut dms = Dms::new(cfg).unwrap();
    let (mut kinds, mut advisories, mut track) = (Vec::new(), Vec::new(), Vec::new());
    let truth: Vec<AircraftState> = traffic.iter().map(|x| x.state0).collect();
    let input = |t: f64| -> Vec<Intruder> {
        traffic
            .iter()
            .filter(|x| x.visible(t))
            .map(|x| Intruder {
                id: x.id.into(),
                state: AircraftState {
                    pos_m: x.state0.projected_m(t),
                    vel_m_s: x.state0.vel_m_s,
                },
                category: Category::Powered,
            })
            .collect()
    };
    let observe = |own: &Own, input: &[Intruder], out: &CycleOutput, dms: &Dms| {
        let t = own.t_s;
        let adv = (
            out.advisory.intruder.map(|i| input[i].id.clone()),
            format!("{:?}", out.advisory.ra),
        );
        if advisories
            .last()
            .is_none_or(|a: &(f64, Option<String>, String)| (&a.1, &a.2) != (&adv.0, &adv.1))
        {
            advisories.push((t, adv.0, adv.1));
        }
        if let Some(p) = dms.plan() {
            if out.command.is_some_and(|c| c.started) || kinds.is_empty() {
                kinds.push((t, p.kind));
            }
        }
        track.push((t, own.state.pos_m, own.psi));
    };
    let min_sep_m = fly_loop(
        &mut dms,
        (Vec3::ZERO, heading, speed),
        &truth,
        t_end_s,
        input,
        observe,
    );
    Flight {
        min_sep_m,
        kinds,
        advisories,
        track,
    }
}

const EAST: f64 = std::f64::consts::FRAC_PI_2;
const WEST: f64 = -std::f64::consts::FRAC_PI_2;
const SOUTH: f64 = std::f64::consts::PI;

fn clearance_m() -> f64 {
    DmsConfig::default().manoeuvre.clearance_m
}

/// Bug 1: ownship north at 50 m/s; A (30 m/s, east, from the left: the ownship stands on)
/// crosses the ownship's track 800 m ahead of it at t = 15 s; B (50 m/s, west, from the right:
/// the ownship gives way) meets the ownship at t = 35 s. The hold for A used to mask the
/// give-way duty to B until A had passed; then the ownship turned left-left in front of B.
#[test]
fn hold_for_one_intruder_does_not_mask_give_way_to_another() {
    let a = Traffic::through("A", [15.0 * 50.0 + 800.0, 0.0], 15.0, EAST, 30.0);
    let b = Traffic::through("B", [35.0 * 50.0, 0.0], 35.0, WEST, 50.0);
    let alone = fly(
        DmsConfig::default(),
        0.0,
        50.0,
        std::slice::from_ref(&b),
        150.0,
    );
    let both = fly(DmsConfig::default(), 0.0, 50.0, &[a, b], 150.0);
    // the first turn given for B is to the right (behind it), not the mirrored left
    let first_b = both
        .advisories
        .iter()
        .find(|(_, id, ra)| id.as_deref() == Some("B") && ra != "Hold" && ra != "None");
    assert!(
        first_b.is_some_and(|(_, _, ra)| ra == "Right" || ra == "RightRight"),
        "advisories {:?}",
        both.advisories
    );
    let want = 0.9 * clearance_m();
    assert!(
        both.min_sep_m.iter().all(|&d| d >= want),
        "separations {:?} (B alone: {:?}): {:?}",
        both.min_sep_m,
        alone.min_sep_m,
        both.advisories
    );
}

/// Bug 2: a head-on encounter flown with the head-on manoeuvre; on its 45-degree leg a second
/// intruder appears 900 m ahead, head-on (CF, T_c 9 s). Nothing used to re-plan during the
/// turns or the offset leg, and it passed within 2 m.
#[test]
fn new_threat_during_the_turns_is_planned_for() {
    let b = Traffic::through("B", [1250.0, 0.0], 25.0, SOUTH, 50.0);
    let first = fly(
        DmsConfig::default(),
        0.0,
        50.0,
        std::slice::from_ref(&b),
        150.0,
    );
    assert_eq!(
        first.kinds.first().map(|k| k.1),
        Some(ManoeuvreKind::HeadOn)
    );
    // the first moment the heading is on the 45-degree leg (within 0.01 rad), plus 1 s
    let &(t_leg, _, _) = first
        .track
        .iter()
        .find(|(_, _, psi)| (psi - std::f64::consts::FRAC_PI_4).abs() < 0.01)
        .expect("a 45-degree leg");
    let t_app = t_leg + 1.0;
    let &(_, pos, psi) = first
        .track
        .iter()
        .find(|(t, _, _)| *t >= t_app - 1e-9)
        .unwrap();
    let meet = pos + heading_unit(psi) * (50.0 * 9.0);
    let mut c = Traffic::through(
        "C",
        [meet.x, meet.y],
        t_app + 9.0,
        psi + std::f64::consts::PI,
        50.0,
    );
    c.appear_s = t_app;
    let f = fly(DmsConfig::default(), 0.0, 50.0, &[b, c], 150.0);
    assert!(
        f.min_sep_m[1] >= 0.5 * clearance_m() && f.min_sep_m[0] >= 0.5 * clearance_m(),
        "separations {:?} (new threat at {t_app} s): {:?} {:?}",
        f.min_sep_m,
        f.kinds,
        f.advisories
    );
}

/// Bug 3: the head-on target drops out of the input for a few seconds during the manoeuvre.
/// Its absence used to count as resolved, and the return started towards it.
#[test]
fn target_missing_for_a_while_is_not_resolved() {
    let b = Traffic::through("B", [1250.0, 0.0], 25.0, SOUTH, 50.0);
    let full = fly(
        DmsConfig::default(),
        0.0,
        50.0,
        std::slice::from_ref(&b),
        150.0,
    );
    for gap in [0.2, 6.0, 10.0] {
        for g0 in [15.0, 20.0, 25.0, 30.0] {
            let mut t = b.clone();
            t.gap = Some((g0, g0 + gap));
            let f = fly(DmsConfig::default(), 0.0, 50.0, &[t], 150.0);
            assert!(
                f.min_sep_m[0] >= full.min_sep_m[0] - 5.0,
                "gap {gap} s from {g0} s: {} m against {} m without a gap: {:?} {:?}",
                f.min_sep_m[0],
                full.min_sep_m[0],
                f.kinds,
                f.advisories
            );
        }
    }
}

/// An intruder that vanishes for good is dead-reckoned for the coast time only: the
/// manoeuvre still ends (by its cap) and the return is flown.
#[test]
fn vanished_target_still_ends_in_a_return() {
    let mut b = Traffic::through("B", [1250.0, 0.0], 25.0, SOUTH, 50.0);
    b.gap = Some((20.0, f64::INFINITY));
    let f = fly(DmsConfig::default(), 0.0, 50.0, &[b], 200.0);
    assert!(
        f.kinds.iter().any(|k| k.1 == ManoeuvreKind::Return),
        "{:?}",
        f.kinds
    );
    let &(_, pos, psi) = f.track.last().unwrap();
    assert!(
        pos.y.abs() < 50.0 && psi.abs() < 0.05,
        "ends at {pos:?}, heading {psi}"
    );
}

//! Closed-loop tests of the encounter memory: the encounter type and the duty are latched at
//! the first advisory against an intruder and kept until it is resolved.
//!
//! Frame: x north, y east, z up; headings from north towards east. The ownship follows the
//! DMS's `guidance_rate_rad_s` exactly (explicit Euler at 0.2 s, the flyer of
//! tests/dms_state.rs); intruders fly straight.

use vfrcas_core::dms::advise::{Ra, Rule};
use vfrcas_core::dms::assess::{assess, AssessmentConfig, Encounter};
use vfrcas_core::dms::{CycleOutput, Dms, DmsConfig};
use vfrcas_core::geometry::{heading_unit, Vec3};
use vfrcas_core::traffic::{AircraftState, Category, Intruder, Relative};

mod common;
use common::{fly_loop, Own};

#[derive(Clone, Debug)]
struct Traffic {
    id: &'static str,
    state0: AircraftState,
    category: Category,
}

impl Traffic {
    /// Passing through `at` (x, y) at time `t_s`.
    fn through(id: &'static str, at: [f64; 2], t_s: f64, heading: f64, speed: f64) -> Self {
        let v = heading_unit(heading) * speed;
        Self {
            id,
            state0: AircraftState {
                pos_m: Vec3::new(at[0] - v.x * t_s, at[1] - v.y * t_s, 0.0),
                vel_m_s: v,
            },
            category: Category::Powered,
        }
    }
}

/// One cycle as the test sees it.
#[derive(Clone, Debug)]
struct Cycle {
    t_s: f64,
    /// The advisory's intruder id, advisory, rule and encounter.
    id: Option<String>,
    ra: Ra,
    rule: Rule,
    encounter: Encounter,
    /// The encounter each traffic's geometry alone gives this cycle (layer 2 without memory).
    fresh: Vec<Encounter>,
    /// The RF flag of each traffic.
    rf: Vec<bool>,
}

#[derive(Clone, Debug)]
struct Flight {
    min_sep_m: Vec<f64>,
    cycles: Vec<Cycle>,
}

/// Flies the ownship (from the origin, `heading`, `speed`) for `t_end_s` following the DMS.
fn fly(cfg: DmsConfig, heading: f64, speed: f64, traffic: &[Traffic], t_end_s: f64) -> Flight {
    let mut dms = Dms::new(cfg).unwrap();
    let mut cycles = Vec::new();
    let truth: Vec<AircraftState> = traffic.iter().map(|x| x.state0).collect();
    let input = |t: f64| -> Vec<Intruder> {
        traffic
            .iter()
            .map(|x| Intruder {
                id: x.id.into(),
                state: AircraftState {
                    pos_m: x.state0.projected_m(t),
                    vel_m_s: x.state0.vel_m_s,
                },
                category: x.category,
            })
            .collect()
    };
    let observe = |own: &Own, input: &[Intruder], out: &CycleOutput, _: &Dms| {
        let own_state = own.state;
        let report = |j: usize| out.intruders.iter().find(|r| r.index == j);
        cycles.push(Cycle {
            t_s: own.t_s,
            id: out.advisory.intruder.map(|i| input[i].id.clone()),
            ra: out.advisory.ra,
            rule: out.advisory.rule,
            encounter: out.advisory.encounter,
            fresh: input
                .iter()
                .map(|x| {
                    let rel = Relative::new(&own_state, &x.state);
                    let cfg = AssessmentConfig::default();
                    assess(
                        &own_state,
                        Category::Powered,
                        &x.state,
                        x.category,
                        &rel,
                        &cfg,
                    )
                    .encounter
                })
                .collect(),
            rf: (0..traffic.len())
                .map(|j| report(j).is_some_and(|r| r.assessment.rf))
                .collect(),
        });
    };
    let min_sep_m = fly_loop(
        &mut dms,
        (Vec3::ZERO, heading, speed),
        &truth,
        t_end_s,
        input,
        observe,
    );
    Flight { min_sep_m, cycles }
}

const SOUTH: f64 = std::f64::consts::PI;
const WEST: f64 = -std::f64::consts::FRAC_PI_2;

const NORTH_EAST_ISH: f64 = 0.3;

fn clearance_m() -> f64 {
    DmsConfig::default().manoeuvre.clearance_m
}

/// The cycles before `j`'s encounter is resolved (RF seen), whose advisory serves `id`.
fn served_until_resolved<'a>(
    f: &'a Flight,
    j: usize,
    id: &'a str,
) -> impl Iterator<Item = &'a Cycle> {
    f.cycles
        .iter()
        .take_while(move |c| !c.rf[j])
        .filter(move |c| c.id.as_deref() == Some(id) && c.ra != Ra::None)
}

/// Two head-on aircraft in trail, ownship north at 50 m/s: C (south, 50 m/s) meets it at
/// t = 15 s, B (south, 50 m/s) at t = 40 s. The ownship turns right for C; with its nose swung
/// right, B (head-on when its advisory was first given) is converging from the left by the
/// fresh assessment. It used to be given a hold (the stand-on duty of converging-left traffic)
/// as soon as C's manoeuvre ended: the head-on encounter and its right turn must stay.
#[test]
fn head_on_stays_head_on_while_the_nose_swings() {
    let b = Traffic::through("B", [2000.0, 0.0], 40.0, SOUTH, 50.0);
    let c = Traffic::through("C", [600.0, 0.0], 15.0, SOUTH, 50.0);
    let f = fly(DmsConfig::default(), 0.0, 50.0, &[b, c], 250.0);
    let served: Vec<&Cycle> = served_until_resolved(&f, 0, "B").collect();
    assert!(!served.is_empty(), "B is served");
    // the premise: mid-manoeuvre the fresh assessment of B is no longer head-on
    assert!(
        f.cycles
            .iter()
            .take_while(|c| !c.rf[0])
            .any(|c| c.fresh[0] != Encounter::HeadOn),
        "the fresh assessment of B stays head-on"
    );
    for c in &served {
        assert!(
            c.encounter == Encounter::HeadOn
                && (c.ra.turn_sign() > 0 || c.rule == Rule::AvoidOther),
            "at {} s: {:?} {:?} {:?} (fresh {:?}), separations {:?}",
            c.t_s,
            c.ra,
            c.rule,
            c.encounter,
            c.fresh[0],
            f.min_sep_m
        );
    }
    // B, the latched encounter, keeps the clearance; C is the next test's
    assert!(f.min_sep_m[0] >= 0.9 * clearance_m(), "{:?}", f.min_sep_m);
}

/// The same two head-on aircraft in trail: both must be passed at (nearly) the clearance.
/// C, met 15 s after the start, was passed at 434 m (87 % of the 500 m clearance) until the
/// verified resolution (dms/verify.rs) checked the plan in progress against it too.
#[test]
fn two_head_on_aircraft_in_trail_are_both_passed_at_the_clearance() {
    let b = Traffic::through("B", [2000.0, 0.0], 40.0, SOUTH, 50.0);
    let c = Traffic::through("C", [600.0, 0.0], 15.0, SOUTH, 50.0);
    let f = fly(DmsConfig::default(), 0.0, 50.0, &[b, c], 250.0);
    assert!(
        f.min_sep_m.iter().all(|&d| d >= 0.9 * clearance_m()),
        "separations {:?}",
        f.min_sep_m
    );
}

/// Ownship north at 50 m/s gives way to B converging from the right (heading west-north-west,
/// 50 m/s, through (2000, 0) at t = 40 s); C flies north-north-east ahead. The give-way turn to
/// the right brings B to the ownship's left, where the fresh assessment makes the ownship the
/// stand-on aircraft: it used to be told to hold. The duty stays give-way until B is resolved.
#[test]
fn give_way_stays_give_way_when_the_turn_brings_the_intruder_left() {
    let b = Traffic::through("B", [2000.0, 0.0], 40.0, WEST + 0.4, 50.0);
    let c = Traffic::through("C", [1800.0, 0.0], 50.0, NORTH_EAST_ISH, 50.0);
    let f = fly(DmsConfig::default(), 0.0, 50.0, &[b, c], 250.0);
    let served: Vec<&Cycle> = served_until_resolved(&f, 0, "B").collect();
    assert!(!served.is_empty(), "B is served");
    assert!(
        f.cycles
            .iter()
            .take_while(|c| !c.rf[0])
            .any(|c| c.fresh[0] != Encounter::ConvergingRight),
        "the fresh assessment of B stays converging from the right"
    );
    for c in &served {
        assert!(
            c.encounter == Encounter::ConvergingRight
                && c.rule != Rule::StandOn
                && (c.ra.turn_sign() > 0 || c.rule == Rule::AvoidOther),
            "at {} s: {:?} {:?} {:?} (fresh {:?}), separations {:?}",
            c.t_s,
            c.ra,
            c.rule,
            c.encounter,
            c.fresh[0],
            f.min_sep_m
        );
    }
    assert!(
        f.min_sep_m.iter().all(|&d| d >= 0.5 * clearance_m()),
        "separations {:?}",
        f.min_sep_m
    );
}

/// Over a grid of two-intruder encounters (B head-on or converging from the right, C from six
/// directions at 27 places and times), the advisory serving B keeps the encounter type it was
/// first given until B is resolved, and a give-way duty never turns into a hold.
#[test]
fn encounter_and_duty_are_kept_until_resolved() {
    let mut bad = Vec::new();
    let mut total = 0;
    for &(bhd, bat, btm) in &[
        (SOUTH, [1250.0, 0.0], 25.0),
        (SOUTH, [2000.0, 0.0], 40.0),
        (WEST, [1750.0, 0.0], 35.0),
        (WEST + 0.4, [2000.0, 0.0], 40.0),
    ] {
        for &chd in &[SOUTH, SOUTH + 0.8, SOUTH - 0.8, WEST, -WEST, 0.3] {
            for &cx in &[600.0, 1200.0, 2400.0] {
                for &cy in &[-300.0, 300.0, 900.0] {
                    for &ct in &[15.0, 35.0, 50.0] {
                        total += 1;
                        let b = Traffic::through("B", bat, btm, bhd, 50.0);
                        let c = Traffic::through("C", [cx, cy], ct, chd, 50.0);
                        let f = fly(DmsConfig::default(), 0.0, 50.0, &[b, c], 250.0);
                        let mut first: Option<&Cycle> = None;
                        for c in served_until_resolved(&f, 0, "B") {
                            let f0 = *first.get_or_insert(c);
                            let gave_way = f0.ra.turn_sign() != 0 && f0.rule != Rule::LastResort;
                            let flipped = (c.encounter != f0.encounter
                                && c.encounter != Encounter::None)
                                || (gave_way && c.rule == Rule::StandOn);
                            if flipped {
                                bad.push(format!(
                                    "B {bhd:.2} {bat:?}@{btm}, C {chd:.2} [{cx}, {cy}]@{ct}: \
                                     {:?} {:?} {:?} at {} s -> {:?} {:?} {:?} at {} s",
                                    f0.ra,
                                    f0.rule,
                                    f0.encounter,
                                    f0.t_s,
                                    c.ra,
                                    c.rule,
                                    c.encounter,
                                    c.t_s
                                ));
                                break;
                            }
                        }
                    }
                }
            }
        }
    }
    assert!(
        bad.is_empty(),
        "{} of {total} flights flip: {:#?}",
        bad.len(),
        &bad[..bad.len().min(10)]
    );
}

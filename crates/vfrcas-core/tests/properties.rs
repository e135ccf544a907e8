//! Property tests of the decision-making system over random encounter geometries.
//!
//! Frame: x north, y east, z up; headings from north towards east, a right turn increases them.
//! The ownship is at the origin; each intruder is placed either at a random range and bearing, or
//! on a near-collision course (a chosen time to the closest point of approach and miss distance),
//! so that every flag and every encounter type is exercised (see `generators_cover_every_branch`).

mod common;
use common::segment_min;
use proptest::prelude::*;
use proptest::strategy::ValueTree;
use proptest::test_runner::TestRunner;
use std::f64::consts::{FRAC_PI_2, PI};
use vfrcas_core::bezier::BezierCurve;
use vfrcas_core::dms::advise::{side_allowed, Ra, Rule};
use vfrcas_core::dms::assess::Encounter;
use vfrcas_core::dms::detect::Detection;
use vfrcas_core::dms::manoeuvre::{choose_turn, return_plan, Event, ManoeuvreKind, Plan};
use vfrcas_core::dms::profile::ProfileGenerator;
use vfrcas_core::dms::{
    Advisory, Command, CycleOutput, Dms, DmsConfig, IntruderReport, OwnshipConfig,
};
use vfrcas_core::geometry::{heading_unit, right_unit, wrap_pi, Vec3};
use vfrcas_core::traffic::{AircraftState, Category, Intruder, Relative};

// ------------------------------------------------------------------------------------------
// Generators
// ------------------------------------------------------------------------------------------

/// The ownship: at the origin, level or climbing / descending.
#[derive(Clone, Copy, Debug)]
struct Own {
    speed: f64,
    heading: f64,
    vz: f64,
}

impl Own {
    fn state(&self) -> AircraftState {
        let v = heading_unit(self.heading) * self.speed;
        AircraftState {
            pos_m: Vec3::ZERO,
            vel_m_s: Vec3::new(v.x, v.y, self.vz),
        }
    }
}

fn own_strategy() -> impl Strategy<Value = Own> {
    (
        20.0..250.0f64,
        -PI..PI,
        prop_oneof![3 => Just(0.0), 1 => -8.0..8.0f64],
    )
        .prop_map(|(speed, heading, vz)| Own { speed, heading, vz })
}

fn category() -> impl Strategy<Value = Category> {
    prop::sample::select(Category::ALL.to_vec())
}

/// One intruder, relative to the ownship's track.
#[derive(Clone, Copy, Debug)]
struct IntruderParams {
    /// Near-collision placement (`t_cpa`, `miss`, `dz_cpa`) instead of range and bearing.
    collision: bool,
    /// Horizontal range, m (random placement).
    range: f64,
    /// Bearing relative to the ownship's track, rad (random placement).
    beta: f64,
    /// Altitude offset, m (random placement).
    dz: f64,
    /// Ground speed, m/s.
    speed: f64,
    /// Track relative to the ownship's, rad.
    track_rel: f64,
    /// Vertical speed, m/s.
    vz: f64,
    /// Time to the CPA, s (collision placement).
    t_cpa: f64,
    /// Signed horizontal miss distance, m (collision placement).
    miss: f64,
    /// Altitude offset at the CPA, m (collision placement).
    dz_cpa: f64,
    category: Category,
}

/// Intruders: a half at a random range (log-uniform over 50 m - 20 km, so that most are inside
/// an alert volume) and bearing, a quarter on a near-collision course with the CPA up to
/// `t_cpa_max` ahead, a quarter on a tight one (`tighten`); speed 0-300 m/s (a tenth exactly
/// 0), any track, a quarter climbing or descending, any category.
fn intruder_strategy(t_cpa_max: f64) -> impl Strategy<Value = IntruderParams> {
    (
        (
            prop_oneof![2 => Just(0u8), 1 => Just(1u8), 1 => Just(2u8)],
            (50f64.ln()..20_000f64.ln()).prop_map(|l| l.exp().clamp(50.0, 20_000.0)),
            -PI..PI,
            -600.0..600.0f64,
        ),
        (
            prop_oneof![1 => Just(0.0), 9 => 0.0..300.0f64],
            // every track, and one draw in five near the reciprocal (the head-on sector is
            // 20 degrees wide each side, a ninth of the circle): more head-on cases, none left out
            prop_oneof![4 => -PI..PI, 1 => (PI - 0.6)..(PI + 0.6)],
            prop_oneof![3 => Just(0.0), 1 => -10.0..10.0f64],
        ),
        (
            (0.0..t_cpa_max.ln()).prop_map(f64::exp),
            -800.0..800.0f64,
            -250.0..250.0f64,
            category(),
        ),
    )
        .prop_map(
            move |(
                (mode, range, beta, dz),
                (speed, track_rel, vz),
                (t_cpa, miss, dz_cpa, category),
            )| {
                let p = IntruderParams {
                    collision: mode > 0,
                    range,
                    beta,
                    dz,
                    speed,
                    track_rel,
                    vz,
                    t_cpa,
                    miss,
                    dz_cpa,
                    category,
                };
                if mode == 2 {
                    tighten(p, t_cpa_max)
                } else {
                    p
                }
            },
        )
}

/// A near-collision placement that mostly sets CF within the manoeuvre trigger time: the time
/// to the CPA log-uniform over 1-40 s, miss distance within 200 m and 100 m vertically.
fn tighten(mut p: IntruderParams, t_cpa_max: f64) -> IntruderParams {
    p.collision = true;
    if t_cpa_max > 1.0 {
        p.t_cpa = (p.t_cpa.ln() / t_cpa_max.ln() * 40f64.ln()).exp();
    }
    p.miss *= 0.25;
    p.dz_cpa *= 0.4;
    p
}

/// The intruder's state for the ownship `own` (at the origin).
fn place(own: &Own, p: &IntruderParams) -> AircraftState {
    let o = own.state();
    let hv = heading_unit(own.heading + p.track_rel) * p.speed;
    let vel = Vec3::new(hv.x, hv.y, p.vz);
    let random = |p: &IntruderParams| {
        let d = heading_unit(own.heading + p.beta) * p.range;
        Vec3::new(d.x, d.y, p.dz)
    };
    let pos = if p.collision {
        let dv = vel - o.vel_m_s;
        let dvh = Vec3::new(dv.x, dv.y, 0.0);
        let s = dvh.horizontal_norm();
        if s < 1.0 {
            random(p)
        } else {
            // keep the range within 50 m .. 20 km
            let lo = (50f64.powi(2) - p.miss * p.miss).max(0.0).sqrt() / s;
            let hi = (20_000f64.powi(2) - p.miss * p.miss).sqrt() / s;
            let t = p.t_cpa.clamp(lo, hi);
            let n = Vec3::new(-dvh.y / s, dvh.x / s, 0.0);
            let h = dvh * -t + n * p.miss;
            Vec3::new(h.x, h.y, (p.dz_cpa - dv.z * t).clamp(-600.0, 600.0))
        }
    } else {
        random(p)
    };
    AircraftState {
        pos_m: pos,
        vel_m_s: vel,
    }
}

fn make_intruder(id: &str, own: &Own, p: &IntruderParams) -> Intruder {
    Intruder {
        id: id.into(),
        state: place(own, p),
        category: p.category,
    }
}

/// The default configuration's last-resort time, s.
fn last_resort_s() -> f64 {
    DmsConfig::default().advisory.last_resort_time_s
}

/// The default configuration's head-on offset, m.
fn offset_m() -> f64 {
    DmsConfig::default().advisory.head_on_offset_m
}

/// The default configuration's manoeuvre trigger time, s.
fn trigger_s() -> f64 {
    DmsConfig::default().manoeuvre.trigger_time_s
}

/// The paper's layers alone: its volume, and the verified resolution (dms/verify.rs) off.
/// These properties are the rules layers' and the paper manoeuvres'; the verified resolution
/// has its own closed-loop properties in tests/verified.rs.
fn rules_only() -> DmsConfig {
    let mut c = DmsConfig::paper();
    c.resolution.enabled = false;
    c
}

fn config_for(own_category: Category) -> DmsConfig {
    DmsConfig {
        ownship: OwnshipConfig {
            category: own_category,
            ..Default::default()
        },
        ..rules_only()
    }
}

// ------------------------------------------------------------------------------------------
// Knife edges: geometries where a threshold of some layer is within a tiny margin, so that the
// rounding of a mirrored computation could flip a decision. They have measure zero under the
// generators, so the filter rejects almost nothing (checked in `generators_cover_every_branch`).
// ------------------------------------------------------------------------------------------

const EDGE: f64 = 1e-6;

fn near(a: f64, b: f64) -> bool {
    (a - b).abs() <= EDGE * b.abs().max(1.0)
}

fn near_any(a: f64, bs: &[f64]) -> bool {
    bs.iter().any(|&b| near(a, b))
}

/// True when no threshold of detection, assessment, advisory or manoeuvre trigger is within a
/// small margin for this pair.
fn clear_of_edges(own: &AircraftState, intr: &AircraftState) -> bool {
    let cfg = DmsConfig::default();
    let rel = Relative::new(own, intr);
    let d = &cfg.detection;
    let a = &cfg.assessment;
    let beta = rel.relative_bearing_rad.abs();
    let tail = PI - a.overtaking_sector_rad;
    let dpsi = wrap_pi(intr.heading_rad() - own.heading_rad()).abs();
    let back = wrap_pi(rel.bearing_rad + PI - intr.heading_rad()).abs();
    let nf = a.nine_oclock_tolerance_rad;
    let tc = rel.time_to_collision_s().unwrap_or(-1.0);
    // the line of approach (relative velocity) against either track, for overtaking
    let dvh = Vec3::new(rel.dv_m_s.x, rel.dv_m_s.y, 0.0);
    let approach = |track: f64, sign: f64| {
        dvh.dot(heading_unit(track)) * sign / dvh.horizontal_norm().max(1e-300)
    };
    let sector_cos = a.overtaking_sector_rad.cos();
    !(rel.horizontal_range_m < 1.0
        || dvh.horizontal_norm() < 1e-3
        || near(approach(own.heading_rad(), 1.0), sector_cos)
        || near(approach(intr.heading_rad(), -1.0), sector_cos)
        || near_any(
            beta,
            &[
                0.0,
                PI,
                a.head_on_bearing_rad,
                tail,
                FRAC_PI_2,
                FRAC_PI_2 - nf,
                FRAC_PI_2 + nf,
            ],
        )
        || near_any(
            dpsi,
            &[0.0, FRAC_PI_2, PI, PI - a.head_on_heading_tolerance_rad],
        )
        || near_any(back, &[tail, 0.0, PI])
        || near(intr.ground_speed_m_s(), a.min_track_speed_m_s)
        || near(rel.closure_rate_m_s, 0.0)
        || near(rel.bearing_rate_rad_s.abs(), d.bearing_rate_tolerance_rad_s)
        || near(rel.hmd_m, d.cf_miss_distance_m)
        || near(rel.dz_cpa_m.abs(), d.cf_vertical_miss_m)
        || near(rel.t_cpa_s, d.cf_horizon_s)
        || near_any(
            rel.range_m,
            &[
                d.af1_volume().range_m,
                d.af2_volume().range_m,
                a.resolved_range_m,
            ],
        )
        || near_any(
            rel.relative_altitude_m.abs(),
            &[
                d.af1_volume().relative_altitude_m,
                d.af2_volume().relative_altitude_m,
                a.resolved_vertical_m,
            ],
        )
        || near(rel.lateral_cpa_m.abs(), cfg.advisory.head_on_offset_m)
        || near_any(
            tc,
            &[
                cfg.advisory.last_resort_time_s,
                cfg.manoeuvre.average_min_time_to_collision_s,
                cfg.manoeuvre.trigger_time_s,
            ],
        )
        || near(own.vel_m_s.z.abs(), cfg.advisory.level_vertical_speed_m_s))
}

// ------------------------------------------------------------------------------------------
// Helpers
// ------------------------------------------------------------------------------------------

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * a.abs().max(b.abs()).max(1.0)
}

fn rank(c: Category) -> u8 {
    c.right_of_way_rank()
}

/// The plan of the mirror-image geometry: every heading rate negated, everything else equal.
fn plans_mirror(p: &Plan, m: &Plan) -> Result<(), TestCaseError> {
    prop_assert_eq!(p.direction, -m.direction);
    prop_assert_eq!(p.style, m.style);
    prop_assert_eq!(p.segments.len(), m.segments.len());
    for (a, b) in p.segments.iter().zip(&m.segments) {
        prop_assert!(
            close(a.heading_rate_rad_s, -b.heading_rate_rad_s, 1e-9),
            "{:?} vs {:?}",
            a,
            b
        );
        prop_assert!(
            close(a.duration_s, b.duration_s, 1e-6) && close(a.cap_s, b.cap_s, 1e-6),
            "{:?} vs {:?}",
            a,
            b
        );
        let mirrored_event = match (a.until, b.until) {
            (Some(Event::Beam(x)), Some(Event::Beam(y))) => x == -y,
            (x, y) => x == y,
        };
        prop_assert!(mirrored_event, "events {:?} vs {:?}", a.until, b.until);
    }
    prop_assert!(close(p.manoeuvre_time_s, m.manoeuvre_time_s, 1e-6));
    Ok(())
}

/// The same manoeuvre shape: kind, direction and turns (the straight legs may differ).
fn plans_equal(p: &Plan, m: &Plan) -> Result<(), TestCaseError> {
    prop_assert_eq!(p.kind, m.kind);
    prop_assert_eq!(p.direction, m.direction);
    prop_assert_eq!(p.segments.len(), m.segments.len());
    for (a, b) in p
        .segments
        .iter()
        .zip(&m.segments)
        .filter(|(a, _)| a.heading_rate_rad_s != 0.0)
    {
        prop_assert!(
            close(a.heading_rate_rad_s, b.heading_rate_rad_s, 1e-9)
                && close(a.duration_s, b.duration_s, 1e-6),
            "{:?} vs {:?}",
            a,
            b
        );
    }
    Ok(())
}

/// Every f64 of a cycle's output is finite.
fn output_finite(out: &CycleOutput) -> Result<(), TestCaseError> {
    prop_assert!(out.t_s.is_finite());
    for r in &out.intruders {
        let x = &r.relative;
        let vals = [
            x.dp_m.x,
            x.dp_m.y,
            x.dp_m.z,
            x.dv_m_s.x,
            x.dv_m_s.y,
            x.dv_m_s.z,
            x.range_m,
            x.horizontal_range_m,
            x.relative_altitude_m,
            x.closure_rate_m_s,
            x.bearing_rad,
            x.relative_bearing_rad,
            x.bearing_rate_rad_s,
            x.t_cpa_s,
            x.hmd_m,
            x.dz_cpa_m,
            x.lateral_cpa_m,
            x.time_to_collision_s().unwrap_or(0.0),
        ];
        prop_assert!(
            vals.iter().all(|v| v.is_finite()),
            "non-finite relative geometry {:?}",
            x
        );
    }
    if let Some(c) = &out.command {
        let vals = [
            c.heading_rate_rad_s,
            c.heading_rad,
            c.elapsed_s,
            c.track_heading_rad,
            c.cross_track_m,
        ];
        prop_assert!(
            vals.iter().all(|v| v.is_finite()),
            "non-finite command {:?}",
            c
        );
    }
    Ok(())
}

fn plan_finite(p: &Plan) -> bool {
    let mut v = vec![
        p.heading_rate_rad_s,
        p.heading_change_rad,
        p.turn_radius_m,
        p.speed_m_s,
        p.manoeuvre_time_s,
    ];
    v.extend(&p.periods_s);
    v.extend(
        p.segments
            .iter()
            .flat_map(|s| [s.heading_rate_rad_s, s.duration_s, s.cap_s]),
    );
    v.iter().all(|x| x.is_finite())
}

/// The report and plan of one fresh-DMS cycle for a single intruder.
fn single_cycle(
    own: &AircraftState,
    intr: &Intruder,
    own_category: Category,
) -> (CycleOutput, Option<Plan>) {
    let mut dms = Dms::new(config_for(own_category)).expect("default configuration is valid");
    let out = dms
        .step(0.0, own, std::slice::from_ref(intr))
        .expect("a valid cycle");
    (out, dms.plan().cloned())
}

// ------------------------------------------------------------------------------------------
// Property 1: left-right mirror
// ------------------------------------------------------------------------------------------

/// What the rules say about an encounter and its mirror image, `r` the original and `m` the
/// mirrored report, the ownship of category rank `own_rank`.
fn check_mirror_pair(
    r: &IntruderReport,
    m: &IntruderReport,
    own_rank: u8,
    int_rank: u8,
) -> Result<(), TestCaseError> {
    let e = r.assessment.encounter;
    prop_assert_eq!(m.assessment.encounter, e.mirrored());
    prop_assert_eq!(m.detection, r.detection);
    prop_assert_eq!(m.assessment.nf, r.assessment.three_oclock);
    prop_assert_eq!(m.assessment.three_oclock, r.assessment.nf);
    prop_assert_eq!(m.assessment.rf, r.assessment.rf);
    let (a, b) = (&r.relative, &m.relative);
    prop_assert!(
        close(a.range_m, b.range_m, 1e-12) && close(a.closure_rate_m_s, b.closure_rate_m_s, 1e-9)
    );
    prop_assert!(close(a.relative_bearing_rad, -b.relative_bearing_rad, 1e-9));
    prop_assert!(
        (a.bearing_rate_rad_s + b.bearing_rate_rad_s).abs()
            <= 1e-12 + 1e-9 * a.bearing_rate_rad_s.abs()
    );
    prop_assert!(
        close(a.lateral_cpa_m, -b.lateral_cpa_m, 1e-9),
        "lateral {} vs {}",
        a.lateral_cpa_m,
        b.lateral_cpa_m
    );
    let double = r.detection.af2 || r.detection.cf;
    let last_resort = r.detection.cf
        && a.time_to_collision_s()
            .is_some_and(|tc| tc <= last_resort_s());
    // the stand-on advisory: hold, or the last-resort turn (right when converging)
    let stand_on_converging = if last_resort {
        (Ra::RightRight, Rule::LastResort)
    } else {
        (Ra::Hold, Rule::StandOn)
    };
    let (ra, ra_m) = ((r.ra, r.rule), (m.ra, m.rule));
    match e {
        _ if !r.detection.any() || e == Encounter::None => {
            prop_assert_eq!(ra, (Ra::None, Rule::NoConflict));
            prop_assert_eq!(ra_m, (Ra::None, Rule::NoConflict));
        }
        Encounter::HeadOn => {
            if ra.1 == Rule::HeadOnLevelOff {
                prop_assert_eq!(ra.0, Ra::LevelOff);
                prop_assert_eq!(ra_m, ra);
            } else if a.lateral_cpa_m > offset_m() {
                // the offset case on the original side only
                prop_assert_eq!(ra, (Ra::turn(-1, double), Rule::HeadOnOffset));
                prop_assert_eq!(ra_m, (Ra::turn(1, double), Rule::HeadOnRight));
            } else if a.lateral_cpa_m < -offset_m() {
                prop_assert_eq!(ra, (Ra::turn(1, double), Rule::HeadOnRight));
                prop_assert_eq!(ra_m, (Ra::turn(-1, double), Rule::HeadOnOffset));
            } else {
                // both alter course to the right: not mirrored
                prop_assert_eq!(ra, (Ra::turn(1, double), Rule::HeadOnRight));
                prop_assert_eq!(ra_m, ra);
            }
        }
        Encounter::Overtaking => {
            // pass on the right in both
            prop_assert_eq!(ra, (Ra::turn(1, double), Rule::OvertakeRight));
            prop_assert_eq!(ra_m, ra);
        }
        Encounter::Overtaken => {
            if last_resort {
                // away from the overtaker's passing side: mirrored with the geometry (both turn
                // left only when it comes straight up behind)
                prop_assert_eq!(ra.1, Rule::LastResort);
                prop_assert_eq!(ra_m.1, Rule::LastResort);
                prop_assert!(ra.0.is_double() && ra.0.turn_sign() != 0);
                prop_assert!(
                    ra_m.0 == ra.0.mirrored() || ra_m.0 == Ra::LeftLeft || ra.0 == Ra::LeftLeft,
                    "{:?} / {:?}",
                    ra,
                    ra_m
                );
            } else {
                prop_assert_eq!(ra, (Ra::Hold, Rule::StandOn));
                prop_assert_eq!(ra_m, ra);
            }
        }
        Encounter::ConvergingRight | Encounter::ConvergingLeft => {
            // (the side with the intruder on the right, the side with it on the left)
            let (rr, ll) = if e == Encounter::ConvergingRight {
                (ra, ra_m)
            } else {
                (ra_m, ra)
            };
            if int_rank > own_rank {
                // give way on both sides, passing behind: mirrored
                prop_assert_eq!(rr, (Ra::turn(1, double), Rule::GiveWayRight));
                prop_assert_eq!(ll, (Ra::turn(-1, double), Rule::GiveWayLeft));
            } else if int_rank == own_rank {
                // the aircraft with the other on its right gives way; the other stands on
                prop_assert_eq!(rr, (Ra::turn(1, double), Rule::GiveWayRight));
                prop_assert_eq!(ll, stand_on_converging);
            } else {
                // the ownship has the right of way by category on both sides
                prop_assert_eq!(rr, stand_on_converging);
                prop_assert_eq!(ll, stand_on_converging);
            }
        }
        Encounter::None => unreachable!(),
    }
    Ok(())
}

fn mirror_property(
    own: Own,
    p: IntruderParams,
    own_category: Category,
) -> Result<(), TestCaseError> {
    let o = own.state();
    let intr = make_intruder("B", &own, &p);
    prop_assume!(clear_of_edges(&o, &intr.state));
    let intr_m = Intruder {
        state: intr.state.mirror_y(),
        ..intr.clone()
    };
    let (out, plan) = single_cycle(&o, &intr, own_category);
    let (out_m, plan_m) = single_cycle(&o.mirror_y(), &intr_m, own_category);
    let (r, m) = (&out.intruders[0], &out_m.intruders[0]);
    check_mirror_pair(r, m, rank(own_category), rank(p.category))?;
    // one intruder: the cycle's advisory is its own
    for (o, r) in [(&out, r), (&out_m, m)] {
        prop_assert_eq!(o.advisory.ra, r.ra);
        prop_assert_eq!(o.advisory.rule, r.rule);
        if r.ra == Ra::None {
            prop_assert_eq!(o.advisory, Advisory::default());
        } else {
            prop_assert_eq!(o.advisory.encounter, r.assessment.encounter);
            prop_assert_eq!(o.advisory.intruder, Some(0));
        }
    }
    // a manoeuvre starts exactly for a turn with CF set within the trigger time
    for (r, plan) in [(r, &plan), (m, &plan_m)] {
        let wants = r.ra.turn_sign() != 0
            && r.detection.cf
            && r.relative
                .time_to_collision_s()
                .is_some_and(|tc| tc <= trigger_s());
        prop_assert_eq!(plan.is_some(), wants, "plan {:?} for {:?}", plan, r);
        if let Some(p) = plan {
            prop_assert_eq!(p.direction, r.ra.turn_sign());
        }
    }
    // the plans: mirrored where the advisories are; identical where a geometry-independent
    // (head-on shaped) plan turns to the same side in both
    if let (Some(p), Some(pm)) = (&plan, &plan_m) {
        if m.ra == r.ra.mirrored() && r.ra.turn_sign() != 0 {
            if p.kind != pm.kind {
                // only the circle condition (eq. 10) may tell them apart, and only at its edge
                let g = p.approach.expect("approach geometry");
                prop_assert!(
                    near(g.rx0_m, g.circle_limit_m),
                    "kinds {:?} / {:?}, eq. 10 {} vs {}",
                    p.kind,
                    pm.kind,
                    g.rx0_m,
                    g.circle_limit_m
                );
            } else {
                plans_mirror(p, pm)?;
            }
        } else if m.ra == r.ra && p.approach.is_none() && pm.approach.is_none() {
            // the same head-on shape to the same side; eq. 7 measures the clearance from where
            // the intruder will be, so the straight leg is longer in the geometry that has the
            // intruder further towards the turn side
            plans_equal(p, pm)?;
            let toward =
                |x: &IntruderReport| f64::from(r.ra.turn_sign()) * x.relative.lateral_cpa_m;
            let (t2, t2m) = (p.periods_s[1], pm.periods_s[1]);
            prop_assert!(
                (t2 - t2m).abs() <= 1e-6 * t2.max(1.0) || (t2 > t2m) == (toward(r) > toward(m)),
                "T2 {} / {} for lateral {} / {}",
                t2,
                t2m,
                r.relative.lateral_cpa_m,
                m.relative.lateral_cpa_m
            );
        }
    }
    Ok(())
}

// ------------------------------------------------------------------------------------------
// Property 2: the side a turn goes to
// ------------------------------------------------------------------------------------------

/// The side rules for one intruder's report, `own_rank` / `int_rank` the categories' ranks.
fn check_sides(
    r: &IntruderReport,
    own_vz: f64,
    own_rank: u8,
    int_rank: u8,
) -> Result<(), TestCaseError> {
    let (e, ra, rule) = (r.assessment.encounter, r.ra, r.rule);
    let s = ra.turn_sign();
    prop_assert!(side_allowed(e, rule, ra), "{:?} {:?} {:?}", e, rule, ra);
    let det = r.detection;
    // a formation partner, or traffic matched with the ownship as in a formation (close, at
    // its velocity: 50 m ahead at 1 m/s less, found by this property), draws no advisory
    // whatever it is detected as (dms/formation.rs)
    if r.partner || r.matching {
        prop_assert_eq!(ra, Ra::None);
        return Ok(());
    }
    prop_assert_eq!(ra == Ra::None, !det.any() || e == Encounter::None);
    if ra == Ra::None {
        prop_assert_eq!(rule, Rule::NoConflict);
        return Ok(());
    }
    let double = det.af2 || det.cf;
    if s != 0 && rule != Rule::LastResort {
        prop_assert_eq!(ra.is_double(), double, "single / double turn for {:?}", det);
    }
    if rule == Rule::LastResort {
        prop_assert!(
            ra.is_double()
                && det.cf
                && r.relative
                    .time_to_collision_s()
                    .is_some_and(|tc| tc <= last_resort_s())
        );
    }
    match e {
        Encounter::None => prop_assert_eq!(ra, Ra::None),
        Encounter::HeadOn => {
            match rule {
                Rule::HeadOnRight => prop_assert_eq!(s, 1),
                Rule::HeadOnOffset => {
                    prop_assert!(s == -1 && r.relative.lateral_cpa_m > offset_m())
                }
                Rule::HeadOnLevelOff => prop_assert!(
                    ra == Ra::LevelOff
                        && !det.af2
                        && !det.cf
                        && own_vz.abs() > DmsConfig::default().advisory.level_vertical_speed_m_s
                ),
                other => prop_assert!(false, "head-on with rule {:?}", other),
            }
            if rule != Rule::HeadOnOffset {
                prop_assert!(s >= 0, "head-on without the offset case turns {:?}", ra);
            }
        }
        Encounter::ConvergingRight => {
            prop_assert!(s >= 0, "converging right turns left: {:?}", ra);
            if int_rank >= own_rank {
                prop_assert_eq!((s, rule), (1, Rule::GiveWayRight));
            } else {
                prop_assert!(matches!(rule, Rule::StandOn | Rule::LastResort));
            }
        }
        Encounter::ConvergingLeft => {
            if int_rank > own_rank {
                prop_assert_eq!((s, rule), (-1, Rule::GiveWayLeft));
            } else {
                prop_assert!(
                    s >= 0,
                    "stand-on on a converging-left intruder turns left: {:?}",
                    ra
                );
                prop_assert!(matches!(rule, Rule::StandOn | Rule::LastResort));
            }
        }
        Encounter::Overtaking => prop_assert_eq!((s, rule), (1, Rule::OvertakeRight)),
        Encounter::Overtaken => {
            prop_assert!(matches!(rule, Rule::StandOn | Rule::LastResort));
            if rule == Rule::LastResort {
                // a turn; its side (the one that grows the miss) is checked in closed loop
                // (`overtaken_last_resort_separates` here and tests/rules.rs): the sign of the
                // predicted lateral miss, which this used to recompute, is rounding noise on a
                // collision course
                prop_assert!(s != 0);
            } else {
                prop_assert_eq!(s, 0);
            }
        }
    }
    Ok(())
}

/// The relative geometry against its definitions, computed another way: in the ownship's
/// track frame (forward, right) and by central differences in time.
fn check_relative(
    own: &AircraftState,
    intr: &AircraftState,
    rel: &Relative,
) -> Result<(), TestCaseError> {
    let psi = own.vel_m_s.y.atan2(own.vel_m_s.x);
    let (fwd, right) = (
        Vec3::new(psi.cos(), psi.sin(), 0.0),
        Vec3::new(-psi.sin(), psi.cos(), 0.0),
    );
    let dp_at = |t: f64| intr.projected_m(t) - own.projected_m(t);
    let dp = dp_at(0.0);
    prop_assert!(close(rel.range_m, dp.norm(), 1e-12));
    prop_assert!(close(rel.relative_altitude_m, dp.z, 1e-12));
    let beta = dp.dot(right).atan2(dp.dot(fwd));
    prop_assert!(
        close(rel.relative_bearing_rad, beta, 1e-9),
        "relative bearing {} vs {}",
        rel.relative_bearing_rad,
        beta
    );
    let h = 1e-3;
    let closure = -(dp_at(h).norm() - dp_at(-h).norm()) / (2.0 * h);
    prop_assert!(
        (rel.closure_rate_m_s - closure).abs() <= 1e-4 * closure.abs().max(1.0),
        "closure {} vs {}",
        rel.closure_rate_m_s,
        closure
    );
    let bearing = |t: f64| dp_at(t).y.atan2(dp_at(t).x);
    let rate = wrap_pi(bearing(h) - bearing(-h)) / (2.0 * h);
    prop_assert!(
        (rel.bearing_rate_rad_s - rate).abs() <= 1e-4 * rate.abs().max(1e-3),
        "bearing rate {} vs {}",
        rel.bearing_rate_rad_s,
        rate
    );
    // the CPA: the horizontal distance is smallest there, and the lateral offset is the
    // intruder's position then, seen from the ownship's present position and track
    let hd = |t: f64| dp_at(t).horizontal_norm();
    let t = rel.t_cpa_s;
    prop_assert!(close(rel.hmd_m, hd(t), 1e-9));
    prop_assert!(hd(t) <= hd(t + 0.5) + 1e-9 && (t == 0.0 || hd(t) <= hd(t - 0.5) + 1e-9));
    prop_assert!(t > 0.0 || hd(0.5) >= hd(0.0) - 1e-9);
    let lateral = (intr.projected_m(t) - own.pos_m).dot(right);
    prop_assert!(
        close(rel.lateral_cpa_m, lateral, 1e-9),
        "lateral CPA {} vs {}",
        rel.lateral_cpa_m,
        lateral
    );
    Ok(())
}

/// The flags of layer 1 from their documented definitions, with the default configuration's
/// limits: AF1 and AF2 inside their range / relative-altitude volumes (limits inclusive); CF a
/// constant bearing while closing, confirmed by a CPA close enough, soon enough.
fn check_detection(rel: &Relative, det: &Detection) -> Result<(), TestCaseError> {
    let d = DmsConfig::default().detection;
    for (flag, v, name) in [
        (det.af1, d.af1_volume(), "AF1"),
        (det.af2, d.af2_volume(), "AF2"),
    ] {
        let inside =
            rel.range_m <= v.range_m && rel.relative_altitude_m.abs() <= v.relative_altitude_m;
        prop_assert_eq!(
            flag,
            inside,
            "{} at {} m / {} m",
            name,
            rel.range_m,
            rel.relative_altitude_m
        );
    }
    let cf = rel.closure_rate_m_s > 0.0
        && rel.bearing_rate_rad_s.abs() <= d.bearing_rate_tolerance_rad_s
        && rel.hmd_m < d.cf_miss_distance_m
        && rel.dz_cpa_m.abs() < d.cf_vertical_miss_m
        && rel.t_cpa_s <= d.cf_horizon_s;
    prop_assert_eq!(det.cf, cf, "CF for {:?}", rel);
    Ok(())
}

/// A few cycles, both aircraft flying straight: every report and every advisory keeps to the
/// rules' side.
fn sides_property(
    own: Own,
    p: IntruderParams,
    own_category: Category,
) -> Result<(), TestCaseError> {
    let o0 = own.state();
    let i0 = make_intruder("B", &own, &p);
    let mut dms = Dms::new(config_for(own_category)).unwrap();
    for k in 0..6 {
        let t = f64::from(k) * 1.5;
        let o = AircraftState {
            pos_m: o0.projected_m(t),
            ..o0
        };
        let i = Intruder {
            state: AircraftState {
                pos_m: i0.state.projected_m(t),
                ..i0.state
            },
            ..i0.clone()
        };
        let out = dms.step(t, &o, std::slice::from_ref(&i)).unwrap();
        let r = &out.intruders[0];
        if k == 0 && clear_of_edges(&o, &i.state) {
            check_relative(&o, &i.state, &r.relative)?;
            check_detection(&r.relative, &r.detection)?;
        }
        // an exactly-at-threshold cycle may still decide either way; the side rules hold regardless
        check_sides(r, own.vz, rank(own_category), rank(p.category))?;
        let a = out.advisory;
        prop_assert!(side_allowed(a.encounter, a.rule, a.ra), "advisory {:?}", a);
        if a.ra.turn_sign() != 0 {
            prop_assert!(
                a.rule != Rule::AvoidOther,
                "a single intruder never needs the override"
            );
        }
        if let Some(plan) = dms.plan().filter(|p| p.kind != ManoeuvreKind::Return) {
            prop_assert_eq!(
                plan.direction,
                a.ra.turn_sign(),
                "the plan turns to the advisory's side"
            );
        }
    }
    Ok(())
}

// ------------------------------------------------------------------------------------------
// Property 3: no panic, no NaN, errors change nothing
// ------------------------------------------------------------------------------------------

fn nasty_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        2 => prop::sample::select(vec![
            f64::NAN,
            -f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            0.0,
            -0.0,
            f64::MAX,
            f64::MIN,
            f64::MIN_POSITIVE,
            -f64::MIN_POSITIVE,
            5e-324,
            1e-300,
            1e-9,
            1e7,
            -1e7,
            1.0000001e7,
            400.0,
            -400.0,
            400.0001,
            150.0,
            -150.0,
            1.0,
            0.999_999,
            1e300,
        ]),
        1 => any::<f64>(),
        2 => -1e7..1e7f64,
        2 => -500.0..500.0f64,
        1 => -2.0..2.0f64,
    ]
}

fn nasty_state() -> impl Strategy<Value = AircraftState> {
    prop::array::uniform6(nasty_f64())
        .prop_map(|a| AircraftState::new([a[0], a[1], a[2]], [a[3], a[4], a[5]]))
}

/// One cycle of a sequence: a valid continuation of the scenario, a corrupted copy of it, or
/// arbitrary values.
#[derive(Clone, Debug)]
enum CycleSpec {
    /// The scenario at `dt` after the previous good cycle.
    Good(f64),
    /// The next good cycle with one input scalar (index into the flattened states) replaced.
    Field(usize, f64),
    /// The next good cycle at this time instead.
    Time(f64),
    /// The next good cycle with an intruder's id emptied (`false`) or duplicated (`true`).
    Id(usize, bool),
    /// Arbitrary values.
    Raw(f64, AircraftState, Vec<(u8, AircraftState, Category)>),
}

fn cycle_spec() -> impl Strategy<Value = CycleSpec> {
    prop_oneof![
        6 => (0.0..3.0f64).prop_map(CycleSpec::Good),
        3 => (0usize..24, nasty_f64()).prop_map(|(i, v)| CycleSpec::Field(i, v)),
        1 => nasty_f64().prop_map(CycleSpec::Time),
        1 => (0usize..3, any::<bool>()).prop_map(|(i, d)| CycleSpec::Id(i, d)),
        2 => (nasty_f64(), nasty_state(), prop::collection::vec((0u8..4, nasty_state(), category()), 0..4))
            .prop_map(|(t, o, v)| CycleSpec::Raw(t, o, v)),
    ]
}

fn set_scalar(s: &mut AircraftState, i: usize, v: f64) {
    match i {
        0 => s.pos_m.x = v,
        1 => s.pos_m.y = v,
        2 => s.pos_m.z = v,
        3 => s.vel_m_s.x = v,
        4 => s.vel_m_s.y = v,
        _ => s.vel_m_s.z = v,
    }
}

/// The input contract, from `InputLimits` and the documented checks: finite time not before
/// the last accepted cycle; finite states within the coordinate, ground-speed and
/// vertical-speed limits; an ownship fast enough to have a track; non-empty, unique ids.
fn input_valid(t: f64, last_ok_t: Option<f64>, own: &AircraftState, intr: &[Intruder]) -> bool {
    let lim = DmsConfig::default().input;
    let state_ok = |s: &AircraftState| {
        let p = s.pos_m.to_array();
        let v = s.vel_m_s.to_array();
        let gs = (v[0] * v[0] + v[1] * v[1]).sqrt();
        p.iter().chain(&v).all(|c| c.is_finite())
            && p.iter().all(|c| c.abs() <= lim.max_coordinate_m)
            && gs <= lim.max_speed_m_s
            && v[2].abs() <= lim.max_vertical_speed_m_s
    };
    let ids_ok = intr
        .iter()
        .enumerate()
        .all(|(k, i)| !i.id.is_empty() && intr[..k].iter().all(|o| o.id != i.id));
    t.is_finite()
        && t.abs() <= lim.max_time_s
        && last_ok_t.is_none_or(|last| t >= last)
        && state_ok(own)
        && own.vel_m_s.x.hypot(own.vel_m_s.y) >= lim.min_ownship_speed_m_s
        && ids_ok
        && intr.iter().all(|i| state_ok(&i.state))
}

/// `stall`: the ownship has a 30 m/s stall speed, so slow cycles cannot plan their turns.
fn robustness_property(
    own: Own,
    params: Vec<IntruderParams>,
    specs: Vec<CycleSpec>,
    stall: bool,
) -> Result<(), TestCaseError> {
    let cfg = if stall {
        stall_config()
    } else {
        DmsConfig::default()
    };
    let o0 = own.state();
    let i0: Vec<Intruder> = params
        .iter()
        .enumerate()
        .map(|(k, p)| make_intruder(&format!("I{k}"), &own, p))
        .collect();
    let mut dms = Dms::new(cfg.clone()).unwrap();
    let mut clean = Dms::new(cfg).unwrap();
    let mut buf = CycleOutput::default();
    let mut t_good = 0.0;
    let mut last_ok_t = None;
    for spec in specs {
        let at = |t: f64| {
            let own = AircraftState {
                pos_m: o0.projected_m(t),
                ..o0
            };
            let intr: Vec<Intruder> = i0
                .iter()
                .map(|i| Intruder {
                    state: AircraftState {
                        pos_m: i.state.projected_m(t),
                        ..i.state
                    },
                    ..i.clone()
                })
                .collect();
            (t, own, intr)
        };
        let (t, own, intr) = match spec {
            CycleSpec::Good(dt) => {
                t_good += dt;
                at(t_good)
            }
            CycleSpec::Field(i, v) => {
                let (t, mut own, mut intr) = at(t_good + 0.5);
                match i / 6 {
                    0 => set_scalar(&mut own, i % 6, v),
                    k if k <= intr.len() => set_scalar(&mut intr[k - 1].state, i % 6, v),
                    _ => set_scalar(&mut own, i % 6, v),
                }
                (t, own, intr)
            }
            CycleSpec::Time(t) => {
                let (_, own, intr) = at(t_good + 0.5);
                (t, own, intr)
            }
            CycleSpec::Id(i, dup) => {
                let (t, own, mut intr) = at(t_good + 0.5);
                let i = i % intr.len();
                intr[i].id = if dup {
                    intr[(i + 1) % intr.len()].id.clone()
                } else {
                    String::new()
                };
                (t, own, intr)
            }
            CycleSpec::Raw(t, own, v) => {
                let ids = ["A", "B", "", "A"];
                (
                    t,
                    own,
                    v.into_iter()
                        .map(|(id, s, c)| Intruder {
                            id: ids[usize::from(id)].into(),
                            state: s,
                            category: c,
                        })
                        .collect(),
                )
            }
        };
        let before = buf.clone();
        let valid = input_valid(t, last_ok_t, &own, &intr);
        let result = dms.step_into(t, &own, &intr, &mut buf);
        prop_assert_eq!(
            result.is_ok(),
            valid,
            "{:?} for t {} (last {:?}) own {:?} intruders {:?}",
            result,
            t,
            last_ok_t,
            own,
            intr
        );
        if valid {
            last_ok_t = Some(t);
        }
        match result {
            Ok(()) => {
                output_finite(&buf)?;
                if buf.plan_error.is_some() && buf.advisory.rule == Rule::Vertical {
                    // an ownship that cannot turn holds its heading and climbs or descends
                    prop_assert_eq!(buf.advisory.ra, Ra::Hold);
                    prop_assert!(
                        dms.plan().is_some_and(|p| p.vertical.is_some()),
                        "{:?}",
                        dms.plan()
                    );
                } else if buf.plan_error.is_some() {
                    // the advisory stands: the highest-priority intruder that has one
                    let top = buf.intruders.iter().find(|r| r.ra != Ra::None);
                    prop_assert_eq!(buf.advisory.intruder, top.map(|r| r.index));
                    prop_assert_eq!(Some(buf.advisory.ra), top.map(|r| r.ra));
                }
                if let Some(p) = dms.plan() {
                    prop_assert!(plan_finite(p), "non-finite plan {:?}", p);
                }
                // the clean system saw only the cycles that succeeded
                let reference = clean.step(t, &own, &intr);
                prop_assert_eq!(
                    reference.as_ref(),
                    Ok(&buf),
                    "t {} own {:?} intruders {:?}",
                    t,
                    own,
                    intr
                );
                prop_assert_eq!(dms.plan(), clean.plan());
                prop_assert_eq!(dms.plan_target(), clean.plan_target());
                if t.is_finite() && t > t_good {
                    t_good = t;
                }
            }
            Err(e) => {
                prop_assert_eq!(&buf, &before, "an error changed the output buffer");
                prop_assert_eq!(dms.plan(), clean.plan());
                // the same state: the clean system refuses the cycle too
                let probe = clean.clone().step(t, &own, &intr);
                prop_assert!(
                    probe.is_err(),
                    "{:?} here, {:?} on the clean system",
                    e,
                    probe
                );
            }
        }
    }
    Ok(())
}

// ------------------------------------------------------------------------------------------
// Property 4: several intruders
// ------------------------------------------------------------------------------------------

fn tc_or_inf(r: &IntruderReport) -> f64 {
    r.relative.time_to_collision_s().unwrap_or(f64::INFINITY)
}

fn multi_property(own: Own, params: Vec<IntruderParams>) -> Result<(), TestCaseError> {
    let o0 = own.state();
    let i0: Vec<Intruder> = params
        .iter()
        .enumerate()
        .map(|(k, p)| make_intruder(&format!("I{k}"), &own, p))
        .collect();
    let n = i0.len();
    let mut dms = Dms::new(rules_only()).unwrap();
    for k in 0..4 {
        let t = f64::from(k) * 2.0;
        let o = AircraftState {
            pos_m: o0.projected_m(t),
            ..o0
        };
        let intr: Vec<Intruder> = i0
            .iter()
            .map(|i| Intruder {
                state: AircraftState {
                    pos_m: i.state.projected_m(t),
                    ..i.state
                },
                ..i.clone()
            })
            .collect();
        let active_before = dms.plan().is_some_and(|p| p.kind != ManoeuvreKind::Return);
        let out = dms.step(t, &o, &intr).unwrap();
        output_finite(&out)?;
        prop_assert_eq!(out.intruders.len(), n);
        let mut seen = vec![false; n];
        for (pos, r) in out.intruders.iter().enumerate() {
            prop_assert_eq!(r.priority, pos + 1, "priorities are 1..n in output order");
            prop_assert!(r.index < n && !seen[r.index], "intruder {} twice", r.index);
            seen[r.index] = true;
            check_sides(r, own.vz, 0, rank(intr[r.index].category))?;
        }
        // the default method: alerted intruders first, then the smaller time to collision
        for w in out.intruders.windows(2) {
            let (a, b) = (&w[0], &w[1]);
            prop_assert!(
                a.detection.any() >= b.detection.any(),
                "unalerted before alerted"
            );
            if a.detection.any() == b.detection.any() {
                prop_assert!(
                    tc_or_inf(a) <= tc_or_inf(b),
                    "Tc {} before {}",
                    tc_or_inf(a),
                    tc_or_inf(b)
                );
            }
        }
        let adv = out.advisory;
        let active = dms.plan().filter(|p| p.kind != ManoeuvreKind::Return);
        if let (Some(_), true) = (active, active_before || k == 0) {
            // a manoeuvre in progress keeps serving its target
            let target = dms.plan_target().unwrap();
            prop_assert_eq!(adv.intruder, intr.iter().position(|i| i.id == target));
        }
        if !active_before {
            // the highest-priority intruder that has an advisory, except that a hold (or
            // level-off) for it does not mask a give-way duty that is due (a turn, CF, within
            // the trigger time) to another intruder: the first such one is served
            let trigger = DmsConfig::default().manoeuvre.trigger_time_s;
            let due = |r: &&IntruderReport| {
                r.ra.turn_sign() != 0 && r.detection.cf && tc_or_inf(r) <= trigger
            };
            let first = out.intruders.iter().find(|r| r.ra != Ra::None);
            let top = match first {
                Some(f) if f.ra.turn_sign() == 0 => out.intruders.iter().find(due).or(first),
                _ => first,
            };
            prop_assert_eq!(adv.intruder, top.map(|r| r.index));
            match top {
                None => prop_assert_eq!(adv.ra, Ra::None),
                Some(top) => {
                    prop_assert_eq!(adv.encounter, top.assessment.encounter);
                    if adv.rule == Rule::AvoidOther {
                        prop_assert!(top.ra.turn_sign() != 0, "the override only changes a turn");
                        // the mirrored turn or holding (a kept turn keeps the rule's name)
                        prop_assert!(
                            [top.ra.mirrored(), Ra::Hold].contains(&adv.ra),
                            "override {:?} of {:?}",
                            adv.ra,
                            top.ra
                        );
                    } else {
                        prop_assert_eq!((adv.ra, adv.rule), (top.ra, top.rule));
                        prop_assert!(side_allowed(adv.encounter, adv.rule, adv.ra));
                    }
                }
            }
        }
    }
    Ok(())
}

// ------------------------------------------------------------------------------------------
// Property 5: closed loop
// ------------------------------------------------------------------------------------------

/// A level collision-course encounter for the closed loop.
#[derive(Clone, Copy, Debug)]
struct LoopCase {
    psi0: f64,
    v: f64,
    vi: f64,
    head_on: bool,
    /// Intruder track minus ownship track, rad.
    dpsi: f64,
    /// Time to the collision point, s.
    tc: f64,
    /// Miss distance at the collision point, m.
    miss: f64,
    category: Category,
}

/// Head-on (track difference within 0.6 rad of the reciprocal) or converging from the right.
///
/// The converging track difference is limited to `[-2.4, -0.7]` rad: between -0.7 and -0.3 rad
/// (near-parallel traffic converging from the right rear) the default configuration does not
/// keep 150 m (about 1 case in 20), see `bug_circle_passes_close_to_near_parallel_traffic` and
/// `closed_loop_separates_near_parallel_traffic`.
fn loop_strategy() -> impl Strategy<Value = LoopCase> {
    (
        -PI..PI,
        30.0..80.0f64,
        30.0..80.0f64,
        any::<bool>(),
        -0.6..0.6f64,
        -2.4..-0.7f64,
        15.0..40.0f64,
        -30.0..30.0f64,
        category(),
    )
        .prop_map(
            |(psi0, v, vi, head_on, d_head_on, d_conv, tc, miss, category)| LoopCase {
                psi0,
                v,
                vi,
                head_on,
                dpsi: if head_on { PI + d_head_on } else { d_conv },
                tc,
                miss,
                category,
            },
        )
}

impl LoopCase {
    fn own(&self) -> AircraftState {
        AircraftState {
            pos_m: Vec3::ZERO,
            vel_m_s: heading_unit(self.psi0) * self.v,
        }
    }

    fn intruder(&self) -> AircraftState {
        let vel = heading_unit(self.psi0 + self.dpsi) * self.vi;
        let dv = vel - self.own().vel_m_s;
        let n = Vec3::new(-dv.y, dv.x, 0.0) * (1.0 / dv.horizontal_norm());
        let meet = heading_unit(self.psi0) * (self.v * self.tc);
        AircraftState {
            pos_m: meet - vel * self.tc + n * self.miss,
            vel_m_s: vel,
        }
    }

    /// Classified as intended, and a manoeuvre starts at once.
    fn valid(&self) -> bool {
        let (own, intr) = (self.own(), self.intruder());
        let (out, plan) = single_cycle(
            &own,
            &Intruder {
                id: "B".into(),
                state: intr,
                category: self.category,
            },
            Category::Powered,
        );
        let want = if self.head_on {
            Encounter::HeadOn
        } else {
            Encounter::ConvergingRight
        };
        out.intruders[0].assessment.encounter == want
            && plan.is_some()
            && clear_of_edges(&own, &intr)
    }
}

/// What a closed-loop flight gives.
#[derive(Clone, Debug)]
struct Flight {
    /// Minimum horizontal separation, m (between the 0.2 s samples too: both fly straight lines
    /// within a step).
    min_separation_m: f64,
    /// Distance from the original track line at the end, m, positive right.
    final_cross_track_m: f64,
    /// Heading minus the original one at the end, rad.
    final_heading_error_rad: f64,
    /// The plan kinds flown, in order.
    kinds: Vec<ManoeuvreKind>,
    /// The last cycle's command.
    last_command: Option<Command>,
}

const DT_S: f64 = 0.2;

/// What the ownship's autopilot follows.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Follow {
    /// Nothing: it flies straight.
    Straight,
    /// The command's guidance rate (`guidance_rate_rad_s`: plan rate plus heading feedback),
    /// the rate meant for an autopilot that follows a heading rate.
    Guidance,
}

/// Flies the encounter for `t_end_s`: the ownship follows the command's rate exactly (`follow`;
/// zero without a command), explicit Euler at 0.2 s; the intruder flies straight.
fn fly(case: &LoopCase, follow: Follow, t_end_s: f64) -> Flight {
    fly_with(case, follow, t_end_s, rules_only())
}

/// [`fly`] with a configuration of its own (the default one: the verified resolution on).
fn fly_with(case: &LoopCase, follow: Follow, t_end_s: f64, cfg: DmsConfig) -> Flight {
    let mut dms = Dms::new(cfg).unwrap();
    let int0 = case.intruder();
    let (mut pos, mut psi) = (Vec3::ZERO, case.psi0);
    let mut f = Flight {
        min_separation_m: f64::INFINITY,
        final_cross_track_m: 0.0,
        final_heading_error_rad: 0.0,
        kinds: Vec::new(),
        last_command: None,
    };
    let steps = (t_end_s / DT_S).round() as usize;
    for k in 0..steps {
        let t = k as f64 * DT_S;
        let own = AircraftState {
            pos_m: pos,
            vel_m_s: heading_unit(psi) * case.v,
        };
        let ip = int0.projected_m(t);
        let intr = Intruder {
            id: "B".into(),
            state: AircraftState {
                pos_m: ip,
                vel_m_s: int0.vel_m_s,
            },
            category: case.category,
        };
        let out = dms.step(t, &own, &[intr]).expect("a valid cycle");
        f.last_command = out.command;
        let rate = out.command.map_or(0.0, |c| match follow {
            Follow::Straight => 0.0,
            Follow::Guidance => c.guidance_rate_rad_s,
        });
        if let Some(p) = dms.plan() {
            if f.kinds.last() != Some(&p.kind) {
                f.kinds.push(p.kind);
            }
        }
        let next = pos + heading_unit(psi) * (case.v * DT_S);
        f.min_separation_m = f
            .min_separation_m
            .min(segment_min(ip - pos, int0.projected_m(t + DT_S) - next));
        pos = next;
        psi += rate * DT_S;
    }
    f.final_cross_track_m = pos.dot(right_unit(case.psi0));
    f.final_heading_error_rad = wrap_pi(psi - case.psi0);
    f
}

/// The separation the commanded manoeuvre keeps over the generator's range, m. Over 19 693
/// generated cases (3336c5a, guidance rate followed) the smallest seen was 230 m converging and
/// 348 m head-on.
const CLOSED_LOOP_MIN_SEPARATION_M: f64 = 150.0;

fn closed_loop_property(case: LoopCase) -> Result<(), TestCaseError> {
    prop_assume!(case.valid());
    let flown = fly(&case, Follow::Guidance, 150.0);
    let straight = fly(&case, Follow::Straight, 150.0);
    prop_assert!(
        flown.min_separation_m > straight.min_separation_m,
        "manoeuvre {} m vs straight {} m",
        flown.min_separation_m,
        straight.min_separation_m
    );
    prop_assert!(
        flown.min_separation_m >= CLOSED_LOOP_MIN_SEPARATION_M,
        "separation {} m: {:?}",
        flown.min_separation_m,
        flown
    );
    prop_assert!(!flown.kinds.is_empty());
    Ok(())
}

// ------------------------------------------------------------------------------------------
// Property 6: profiles
// ------------------------------------------------------------------------------------------

const TS_S: f64 = 0.2;

/// The trapezoid rule on the fitted speeds reproduces the fitted positions within its error
/// bound `t h^2 / 12 max|u''|`, `u''` (the jerk) bounded on a fine grid of the fitted curve.
/// Also: the Euler heading (eq. 13) at the end is back to the start heading (modulo a full
/// circle) within `heading_tolerance(plan)`.
fn check_profile(
    plan: &Plan,
    start: Vec3,
    heading: f64,
    heading_tolerance: f64,
) -> Result<(), TestCaseError> {
    let prof = ProfileGenerator::new()
        .generate(plan, start, heading, TS_S)
        .expect("a profile");
    let n = prof.t_s.len();
    prop_assert_eq!(n, (plan.manoeuvre_time_s / TS_S).round() as usize + 1);
    let duration = (n - 1) as f64 * TS_S;
    for axis in 0..2 {
        let curve = BezierCurve::new(prof.coeffs[axis], duration).expect("finite coefficients");
        let fine = 10 * n;
        let max_jerk = (0..=fine)
            .map(|k| curve.rate2(duration * k as f64 / fine as f64).abs())
            .fold(0.0, f64::max);
        let scale = prof.pos_m.iter().map(|p| p[axis].abs()).fold(1.0, f64::max);
        let mut x = prof.pos_m[0][axis];
        prop_assert!((x - start.to_array()[axis]).abs() <= 1e-9 * scale);
        for k in 1..n {
            x += 0.5 * TS_S * (prof.vel_m_s[k - 1][axis] + prof.vel_m_s[k][axis]);
            let bound = prof.t_s[k] * TS_S * TS_S / 12.0 * max_jerk * (1.0 + 1e-6) + 1e-9 * scale;
            prop_assert!(
                (x - prof.pos_m[k][axis]).abs() <= bound,
                "axis {} k {}: {} vs {} (bound {})",
                axis,
                k,
                x,
                prof.pos_m[k][axis],
                bound
            );
        }
    }
    prop_assert!(
        prof.jerk_m_s3.iter().all(|j| j[2] == 0.0) && prof.pos_m.iter().all(|p| p[2] == start.z)
    );
    // the signal is the mean planned rate over each step, so eq. 13 meets the planned heading
    // at every sample
    for (k, (&t, &psi)) in prof.t_s.iter().zip(&prof.heading_rad).enumerate() {
        let planned = heading + plan.heading_change_at(t);
        prop_assert!(
            (psi - planned).abs() <= 1e-9 * planned.abs().max(1.0),
            "sample {}: Euler heading {} vs planned {}",
            k,
            psi,
            planned
        );
    }
    let err = profile_heading_error(plan, heading);
    prop_assert!(
        err.abs() <= heading_tolerance,
        "{:?}: Euler heading ends {} rad off (tolerance {})",
        plan.kind,
        err,
        heading_tolerance
    );
    Ok(())
}

/// The Euler heading (eq. 13) after the whole signal, minus the start, wrapped.
fn profile_heading_error(plan: &Plan, heading: f64) -> f64 {
    let prof = ProfileGenerator::new()
        .generate(plan, Vec3::ZERO, heading, TS_S)
        .expect("a profile");
    let last = prof.heading_rad.last().unwrap() + TS_S * prof.heading_rate_rad_s.last().unwrap();
    wrap_pi(last - heading)
}

/// Section 5.3: the Euler heading is back to the start heading within 0.02 rad.
const PROFILE_HEADING_TOLERANCE_RAD: f64 = 0.02;

/// A plan is the shape its kind says (Section 5): the first turn's heading change (`dpsi` for
/// the head-on shapes, `pi/2` for RSL and RS-LS, `2 pi` for the circle) at the plan's rate to
/// its direction, `R = V / psi_dot_1`, the planned durations adding up to `T_m`, and the planned
/// signal bringing the heading back (modulo a full circle).
fn check_plan_shape(plan: &Plan, speed: f64) -> Result<(), TestCaseError> {
    let rate = plan.heading_rate_rad_s;
    prop_assert!(
        rate > 0.0
            && close(plan.speed_m_s, speed, 1e-12)
            && close(plan.turn_radius_m, speed / rate, 1e-9)
    );
    let first = plan.segments[0];
    prop_assert!(
        close(
            first.heading_rate_rad_s,
            f64::from(plan.direction) * rate,
            1e-12
        ),
        "{:?}",
        plan
    );
    let change = match plan.kind {
        ManoeuvreKind::Rsl | ManoeuvreKind::RsLs => FRAC_PI_2,
        ManoeuvreKind::Circle => 2.0 * PI,
        _ => plan.heading_change_rad,
    };
    prop_assert!(close(plan.heading_change_rad, change, 1e-12), "{:?}", plan);
    prop_assert!(
        close(first.duration_s * rate, change, 1e-9),
        "first turn {} rad: {:?}",
        first.duration_s * rate,
        plan
    );
    prop_assert!(plan
        .segments
        .iter()
        .all(|s| s.duration_s >= 0.0 && s.cap_s >= s.duration_s));
    prop_assert!(plan
        .segments
        .iter()
        .all(|s| s.heading_rate_rad_s == 0.0 || close(s.heading_rate_rad_s.abs(), rate, 1e-12)));
    let total: f64 = plan.segments.iter().map(|s| s.duration_s).sum();
    prop_assert!(
        close(total, plan.manoeuvre_time_s, 1e-9),
        "durations {} vs T_m {}",
        total,
        plan.manoeuvre_time_s
    );
    let net: f64 = plan
        .segments
        .iter()
        .map(|s| s.heading_rate_rad_s * s.duration_s)
        .sum();
    let full = if plan.kind == ManoeuvreKind::Circle {
        2.0 * PI * f64::from(plan.direction)
    } else {
        0.0
    };
    prop_assert!(
        (net - full).abs() <= 1e-9,
        "planned heading change {} rad: {:?}",
        net,
        plan
    );
    Ok(())
}

/// Near-collision intruders: most of them make the DMS plan a manoeuvre.
fn conflict_strategy() -> impl Strategy<Value = IntruderParams> {
    (intruder_strategy(40.0), -800.0..800.0f64, -250.0..250.0f64)
        .prop_map(|(p, miss, dz_cpa)| tighten(IntruderParams { miss, dz_cpa, ..p }, 40.0))
}

/// The plan a fresh DMS makes for a geometry, if it makes one.
fn dms_plan(
    own: &Own,
    p: &IntruderParams,
    own_category: Category,
) -> Option<(AircraftState, Plan)> {
    let o = own.state();
    let (_, plan) = single_cycle(&o, &make_intruder("B", own, p), own_category);
    plan.map(|plan| (o, plan))
}

// ------------------------------------------------------------------------------------------
// The properties
// ------------------------------------------------------------------------------------------

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// 1. Mirroring the geometry mirrors the encounter, keeps the flags and mirrors the advisory
    /// except where the rules are asymmetric.
    #[test]
    fn mirror_mirrors_encounter_and_advisory(own in own_strategy(), p in intruder_strategy(150.0), own_category in category()) {
        mirror_property(own, p, own_category)?;
    }

    /// 2. No advisory turns to a side that the rules forbid.
    #[test]
    fn advisories_keep_to_the_rules_side(own in own_strategy(), p in intruder_strategy(150.0), own_category in category()) {
        sides_property(own, p, own_category)?;
    }

    /// 3. Arbitrary inputs: no panic, finite outputs, an error changes nothing (with the default
    /// configuration, and with a stall speed that makes slow cycles fail to plan).
    #[test]
    fn arbitrary_inputs_never_panic_or_leak_state(
        own in own_strategy(),
        params in prop::collection::vec(intruder_strategy(60.0), 1..4),
        specs in prop::collection::vec(cycle_spec(), 1..12),
        stall in any::<bool>(),
    ) {
        robustness_property(own, params, specs, stall)?;
    }

    /// 4. Several intruders: the advisory serves the highest-priority intruder that has one.
    #[test]
    fn multi_intruder_advisory_serves_the_top_priority(own in own_strategy(), params in prop::collection::vec(intruder_strategy(60.0), 2..=5)) {
        multi_property(own, params)?;
    }

    /// 5. Closed loop: the commanded manoeuvre separates the aircraft.
    #[test]
    fn closed_loop_manoeuvre_separates(case in loop_strategy()) {
        closed_loop_property(case)?;
    }

    /// 5b. Closed loop: after 150 s the ownship is back within 50 m of its original track.
    #[test]
    fn closed_loop_returns_to_the_track(case in loop_strategy()) {
        prop_assume!(case.valid());
        let f = fly(&case, Follow::Guidance, 150.0);
        prop_assert!(f.final_cross_track_m.abs() <= 50.0, "ends {} m off the track: {:?}", f.final_cross_track_m, f);
    }

    /// 5c. Closed loop, near-parallel traffic converging from the right (excluded from 5: with
    /// the paper's layers alone about 1 case in 20 passed within 150 m, see
    /// `bug_circle_passes_close_to_near_parallel_traffic`), with the default configuration:
    /// the verified resolution separates them, on the other side when no right turn can.
    #[test]
    fn closed_loop_separates_near_parallel_traffic(case in loop_strategy(), dpsi in -0.7..-0.3f64) {
        let case = LoopCase { head_on: false, dpsi, ..case };
        prop_assume!(case.valid());
        let f = fly_with(&case, Follow::Guidance, 150.0, DmsConfig::default());
        prop_assert!(f.min_separation_m >= CLOSED_LOOP_MIN_SEPARATION_M, "separation {} m: {:?}", f.min_separation_m, f);
    }

    /// 6a. Profiles of the DMS's plans: positions integrate speeds, the heading comes back.
    #[test]
    fn profiles_of_dms_plans(own in own_strategy(), p in conflict_strategy(), own_category in category()) {
        let Some((o, plan)) = dms_plan(&own, &p, own_category) else { return Err(TestCaseError::reject("no plan")) };
        prop_assert!(plan_finite(&plan));
        check_plan_shape(&plan, o.ground_speed_m_s())?;
        check_profile(&plan, o.pos_m, o.heading_rad(), PROFILE_HEADING_TOLERANCE_RAD)?;
    }

    /// 6b. Profiles of return plans (the head-on shape towards the track).
    #[test]
    fn profiles_of_return_plans(e in prop_oneof![-3000.0..-6.0f64, 6.0..3000.0f64], v in 20.0..250.0f64, heading in -PI..PI) {
        let cfg = DmsConfig::default();
        let rate = choose_turn(v, None, false, &cfg.ownship.limits, &cfg.manoeuvre).unwrap().heading_rate_rad_s;
        let plan = return_plan(e, v, rate, &cfg.manoeuvre).expect("beyond the return tolerance");
        prop_assert_eq!(plan.direction, if e > 0.0 { -1 } else { 1 });
        check_profile(&plan, Vec3::new(10.0, -20.0, 500.0), heading, PROFILE_HEADING_TOLERANCE_RAD)?;
        // and the Euler path ends on the track, within the first-order error of eq. 13's steps
        let prof = ProfileGenerator::new().generate(&plan, Vec3::new(0.0, e, 0.0), 0.0, TS_S).unwrap();
        let end = prof.euler_pos_m.last().unwrap()[1];
        let bound = 2.0 * v * TS_S + 1.0;
        prop_assert!(end.abs() <= bound && end.abs() < e.abs(), "return from {} m ends {} m off the track (bound {})", e, end, bound);
    }
}

// ------------------------------------------------------------------------------------------
// The generators reach every branch, and the filters reject little
// ------------------------------------------------------------------------------------------

#[test]
fn generators_cover_every_branch() {
    use std::collections::BTreeMap;
    let mut runner = TestRunner::deterministic();
    let n = 2000;
    let strat = (own_strategy(), intruder_strategy(150.0), category());
    let (mut clear, mut plans) = (0, 0);
    let mut encounters: BTreeMap<&str, usize> = BTreeMap::new();
    let mut rules: BTreeMap<&str, usize> = BTreeMap::new();
    for _ in 0..n {
        let (own, p, c) = strat.new_tree(&mut runner).unwrap().current();
        let o = own.state();
        let i = make_intruder("B", &own, &p);
        if !clear_of_edges(&o, &i.state) {
            continue;
        }
        clear += 1;
        let (out, plan) = single_cycle(&o, &i, c);
        let r = &out.intruders[0];
        if r.ra != Ra::None {
            *encounters.entry(r.assessment.encounter.name()).or_default() += 1;
        }
        *rules.entry(r.rule.name()).or_default() += 1;
        plans += usize::from(plan.is_some());
    }
    eprintln!("clear of edges {clear}/{n}, plans {plans}, advisories by encounter {encounters:?}, rules {rules:?}");
    assert!(
        clear * 100 >= n * 99,
        "the knife-edge filter rejects {} of {n}",
        n - clear
    );
    for e in [
        "head_on",
        "converging_right",
        "converging_left",
        "overtaking",
        "overtaken",
    ] {
        assert!(
            encounters.get(e).copied().unwrap_or(0) >= 20,
            "{e}: {encounters:?}"
        );
    }
    for r in [
        "no_conflict",
        "head_on_right",
        "head_on_offset",
        "head_on_level_off",
        "give_way_right",
        "give_way_left",
        "stand_on",
        "last_resort",
        "overtake_right",
    ] {
        assert!(rules.get(r).copied().unwrap_or(0) >= 5, "{r}: {rules:?}");
    }
    assert!(plans >= 100, "{plans} plans");

    let loops = loop_strategy();
    let valid = (0..500)
        .filter(|_| loops.new_tree(&mut runner).unwrap().current().valid())
        .count();
    eprintln!("closed-loop cases valid {valid}/500");
    assert!(valid >= 250);

    let conflicts = (own_strategy(), conflict_strategy(), category());
    let mut kinds: BTreeMap<&str, usize> = BTreeMap::new();
    for _ in 0..500 {
        let (own, p, c) = conflicts.new_tree(&mut runner).unwrap().current();
        if let Some((_, plan)) = dms_plan(&own, &p, c) {
            *kinds.entry(plan.kind.name()).or_default() += 1;
        }
    }
    let planned: usize = kinds.values().sum();
    eprintln!("profile cases with a plan {planned}/500: {kinds:?}");
    assert!(planned >= 200);
    for k in ["head_on", "rs_ls", "circle", "overtaking", "last_resort"] {
        assert!(kinds.get(k).copied().unwrap_or(0) >= 5, "{k}: {kinds:?}");
    }
}

// ------------------------------------------------------------------------------------------
// Regressions of bugs the properties found (fixed in 3336c5a)
// ------------------------------------------------------------------------------------------

fn stall_config() -> DmsConfig {
    use vfrcas_core::aircraft::AircraftLimits;
    DmsConfig {
        ownship: OwnshipConfig {
            limits: AircraftLimits {
                stall_speed_m_s: 30.0,
                ..Default::default()
            },
            ..Default::default()
        },
        ..Default::default()
    }
}

/// A manoeuvre that cannot be planned (the ownship below its turn stall speed) used to fail the
/// cycle after the cycle time and `out` were updated. Now the cycle succeeds and the plan error
/// is reported; without a vertical escape (`resolution.vertical_speed_m_s = 0`) the advisory
/// stands, and with one the ownship holds its heading and climbs or descends
/// (dms/climb_only.rs).
#[test]
fn plan_error_keeps_the_advisory() {
    let head_on = Intruder {
        id: "B".into(),
        state: AircraftState::new([1600.0, 0.0, 1000.0], [-40.0, 0.0, 0.0]),
        category: Category::Powered,
    };
    let slow = AircraftState::new([0.0, 0.0, 1000.0], [20.0, 0.0, 0.0]);
    let mut flat = stall_config();
    flat.resolution.vertical_speed_m_s = 0.0;
    let mut dms = Dms::new(flat).unwrap();
    let out = dms
        .step(10.0, &slow, std::slice::from_ref(&head_on))
        .expect("a valid cycle");
    assert!(out.plan_error.is_some(), "{:?}", out.plan_error);
    assert_eq!(
        (out.advisory.ra, out.advisory.rule, out.advisory.intruder),
        (Ra::RightRight, Rule::HeadOnRight, Some(0))
    );
    assert!(dms.plan().is_none() && out.command.is_none());
    let mut dms = Dms::new(stall_config()).unwrap();
    let out = dms.step(10.0, &slow, &[head_on]).expect("a valid cycle");
    assert!(out.plan_error.is_some(), "{:?}", out.plan_error);
    assert_eq!(
        (out.advisory.ra, out.advisory.rule, out.advisory.intruder),
        (Ra::Hold, Rule::Vertical, Some(0))
    );
    let c = out.command.expect("the climb or descent is commanded");
    assert_eq!(
        (c.heading_rate_rad_s, c.vertical_speed_m_s),
        (0.0, Some(2.5))
    );
}

/// The Euler heading (eq. 13) of a head-on plan at 30 m/s used to end 0.113 rad off (the signal
/// sampled the rate at mid-step); the signal is now the mean rate over each step.
#[test]
fn profile_heading_is_restored() {
    let own = AircraftState::new([0.0, 0.0, 1000.0], [30.0, 0.0, 0.0]);
    let int = Intruder {
        id: "B".into(),
        state: AircraftState::new([1200.0, 0.0, 1000.0], [-30.0, 0.0, 0.0]),
        category: Category::Powered,
    };
    let (_, plan) = single_cycle(&own, &int, Category::Powered);
    let plan = plan.expect("a head-on manoeuvre");
    assert_eq!(plan.kind, ManoeuvreKind::HeadOn);
    let err = profile_heading_error(&plan, 0.0);
    assert!(err.abs() < 1e-9, "final Euler heading {err} rad");
}

/// After the give-way manoeuvre and the return, the faster ownship closes on the same intruder
/// from behind; the overtaking manoeuvre's last leg (straight "until resolved") used to fly into
/// it (19 m) with CF set, because nothing re-planned during that leg.
#[test]
fn renewed_conflict_on_the_final_leg_is_avoided() {
    let case = LoopCase {
        psi0: 0.0,
        v: 77.3,
        vi: 58.9,
        head_on: false,
        dpsi: -0.57,
        tc: 23.9,
        miss: 0.0,
        category: Category::Powered,
    };
    assert!(case.valid());
    let f = fly(&case, Follow::Guidance, 150.0);
    assert!(
        f.min_separation_m >= CLOSED_LOOP_MIN_SEPARATION_M,
        "min separation {} m: {:?}",
        f.min_separation_m,
        f
    );
}

/// The override used to report `Rule::AvoidOther` when it kept the rule's own turn, and
/// `side_allowed` then rejected the advisory (overtaken, left-left).
#[test]
fn kept_turn_keeps_its_rule() {
    let own = AircraftState::new(
        [0.0, 0.0, 0.0],
        [7.221822389653791, 27.389395253254886, 0.0],
    );
    let intr = |id: &str, p: [f64; 3], v: [f64; 3], category| Intruder {
        id: id.into(),
        state: AircraftState::new(p, v),
        category,
    };
    let intruders = [
        intr(
            "I0",
            [-2756.515379664612, -906.7565317608664, 30.106453068475105],
            [234.26207280033842, 93.63285833891129, 0.0],
            Category::Towing,
        ),
        intr(
            "I1",
            [1557.4098797014224, 1680.7012786130008, -500.875234901631],
            [279.113768831971, 6.314486863265932, 0.0],
            Category::Powered,
        ),
        intr(
            "I2",
            [2328.3019706400746, 535.6633547302392, 157.07579028918883],
            [-85.58334906197588, -15.120929639787748, -0.970387252926193],
            Category::Powered,
        ),
    ];
    let out = Dms::new(rules_only())
        .unwrap()
        .step(0.0, &own, &intruders)
        .unwrap();
    let top = out.intruders[0];
    assert_eq!(
        (top.index, top.assessment.encounter),
        (0, Encounter::Overtaken)
    );
    assert!(
        top.ra.is_double() && top.rule == Rule::LastResort,
        "{top:?}"
    );
    let a = out.advisory;
    assert!(side_allowed(a.encounter, a.rule, a.ra), "advisory {a:?}");
    assert_eq!(
        a.rule,
        Rule::LastResort,
        "the rule's own turn keeps the rule's name"
    );
}

/// The overtaken last resort used to take its side from the sign of the predicted lateral miss,
/// about 1e-13 m on a collision course: an 80 m/s overtaker from 120 deg relative bearing
/// (ownship 50 m/s, meeting in 30 s) was turned into from one side and passed 11.8 m away. Both
/// it and its mirror image, flown in closed loop, now pass at least 150 m away (and further than
/// holding on would).
#[test]
fn overtaken_last_resort_separates() {
    let (v, vi, tc) = (50.0, 80.0, 30.0);
    // the intruder's start on the 120 deg bearing line, meeting the ownship at (v tc, 0)
    let (bx, by) = (120f64.to_radians().cos(), 120f64.to_radians().sin());
    let (mx, d) = (v * tc, vi * tc);
    let r = mx * bx + ((mx * bx).powi(2) - (mx * mx - d * d)).sqrt();
    let dpsi = (-r * by).atan2(mx - r * bx);
    for dpsi in [dpsi, -dpsi] {
        let case = LoopCase {
            psi0: 0.4,
            v,
            vi,
            head_on: false,
            dpsi,
            tc,
            miss: 0.0,
            category: Category::Powered,
        };
        let f = fly(&case, Follow::Guidance, 120.0);
        let straight = fly(&case, Follow::Straight, 120.0);
        assert!(
            f.kinds.first() == Some(&ManoeuvreKind::LastResort)
                && f.min_separation_m >= CLOSED_LOOP_MIN_SEPARATION_M
                && f.min_separation_m > straight.min_separation_m,
            "track difference {dpsi}: {} m (straight {} m), {f:?}",
            f.min_separation_m,
            straight.min_separation_m
        );
    }
}

/// After a manoeuvre the DMS waits for the heading to be within 0.035 rad of the track's before
/// it starts the return. The plan rate alone (`heading_rate_rad_s`, 0 while waiting) never
/// brings a rate-following aircraft there; the guidance rate does.
#[test]
fn awaiting_return_rolls_out_on_the_guidance_rate() {
    let case = LoopCase {
        psi0: 0.0,
        v: 59.0,
        vi: 72.0,
        head_on: false,
        dpsi: -0.35,
        tc: 15.5,
        miss: 0.0,
        category: Category::Powered,
    };
    let f = fly(&case, Follow::Guidance, 150.0);
    assert!(
        !f.last_command
            .is_some_and(|c| c.guidance == vfrcas_core::dms::Guidance::Parallel),
        "still awaiting the return at 150 s: {f:?}"
    );
}

// ------------------------------------------------------------------------------------------
// Bugs found by the properties (ignored until fixed)
// ------------------------------------------------------------------------------------------

/// Traffic converging from the right rear on a near-parallel track (track difference -0.3 to
/// -0.5 rad): eq. 10 picks the circle, and the circle turns into the intruder's way. The
/// same-side check of 3336c5a does not catch it.
///
/// Not fixed (branch `rules`): the rules and safety conflict here. The intruder is at 109.3 deg
/// relative bearing, 0.7 deg short of the overtaking sector (its line of approach 71 deg, 1 deg
/// outside), faster and on a collision course, so it is converging from the right and the
/// ownship gives way. Every give-way manoeuvre (RSL, RS-LS, the circle) starts with the quarter
/// turn right, which ends (T1 = 5.5 s, R = 205 m) about 30 m from where the intruder is then:
/// 50 m separation. Holding is a collision. Turning left passes behind it at 380 m (measured
/// by letting the assessment call it overtaken, 72 deg sector: the left last resort). The fix is
/// a safety override that says so (a left give-way flagged as breaking the turn-right custom),
/// chosen in dms/mod.rs `choose`, whose check of the target (`d < d_straight - 1`) cannot fire
/// on a collision course (there `d_straight` is 0); and the properties must allow it:
/// `mirror_property` wants a single intruder's cycle advisory to be its report's, and
/// `check_sides` forbids a left turn for traffic converging from the right.
///
/// Fixed by the verified resolution (dms/verify.rs), the default configuration: when no turn
/// on the rules' side keeps the protection volume it takes the other side and says so (rule
/// `opposite_side`). The paper's layers alone (`rules_only`) still pass within 50 m here.
#[test]
fn bug_circle_passes_close_to_near_parallel_traffic() {
    let case = LoopCase {
        psi0: 0.0,
        v: 59.0,
        vi: 72.0,
        head_on: false,
        dpsi: -0.35,
        tc: 15.5,
        miss: 0.0,
        category: Category::Powered,
    };
    assert!(case.valid());
    let f = fly_with(&case, Follow::Guidance, 150.0, DmsConfig::default());
    assert!(
        f.min_separation_m >= CLOSED_LOOP_MIN_SEPARATION_M,
        "min separation {} m: {:?}",
        f.min_separation_m,
        f
    );
}

/// The ownship follows the guidance rate exactly at 5 Hz. The return's last turn ends between
/// two cycles, so the aircraft overshoots it by up to `psi_dot_1 * 0.2 s`. Regression: the DMS
/// used to stop commanding there, and the residual heading error drifted the aircraft off the
/// track; now it captures the track (`Guidance::Capture`) before it hands back.
#[test]
fn ownship_stays_on_its_track() {
    let case = LoopCase {
        psi0: 0.3,
        v: 50.0,
        vi: 60.0,
        head_on: true,
        dpsi: PI - 0.2,
        tc: 25.0,
        miss: 0.0,
        category: Category::Powered,
    };
    assert!(case.valid());
    let f = fly(&case, Follow::Guidance, 150.0);
    assert!(
        f.final_cross_track_m.abs() <= 50.0,
        "ends {} m off the track, heading {} rad off: {:?}",
        f.final_cross_track_m,
        f.final_heading_error_rad,
        f
    );
}

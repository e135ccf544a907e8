//! The rules of the air against safety, in closed loop: the ownship follows the DMS's guidance
//! rate (as `tests/properties.rs`'s `fly` does), the intruders fly straight. Each test is a bug
//! of the project's safety issue and failed on the code before its fix (the figures in each
//! test's comment).

use proptest::prelude::*;
use std::f64::consts::PI;
use vfrcas_core::dms::advise::{Ra, Rule};
use vfrcas_core::dms::assess::{assess, AssessmentConfig, Encounter};
use vfrcas_core::dms::manoeuvre::ManoeuvreKind;
use vfrcas_core::dms::{CycleOutput, Dms, DmsConfig};
use vfrcas_core::geometry::{heading_unit, Vec3};
use vfrcas_core::traffic::{AircraftState, Category, Intruder, Relative};

mod common;
use common::{fly_loop, segment_min, Own, DT_S};

/// What a closed-loop flight gives.
#[derive(Clone, Debug, Default)]
struct Flight {
    /// Minimum horizontal separation from each intruder, m (between samples too).
    min_separation_m: Vec<f64>,
    /// Every advisory of the cycle, in order, without repeats.
    advisories: Vec<(Ra, Rule, Encounter)>,
    /// Every intruder report's (encounter, ra) of intruder 0, without repeats.
    reports: Vec<(Encounter, Ra)>,
    /// The plans flown: kind and direction.
    plans: Vec<(ManoeuvreKind, i8)>,
}

/// Flies the ownship (level, constant speed) on the DMS's guidance rate, explicit Euler at
/// 0.2 s, against straight-flying intruders.
fn fly(own0: AircraftState, intruders: &[(AircraftState, Category)], t_end_s: f64) -> Flight {
    let mut dms = Dms::new(DmsConfig::default()).unwrap();
    let mut f = Flight::default();
    let truth: Vec<AircraftState> = intruders.iter().map(|(s, _)| *s).collect();
    let input = |t: f64| -> Vec<Intruder> {
        intruders
            .iter()
            .enumerate()
            .map(|(i, (s, c))| Intruder {
                id: format!("I{i}"),
                state: AircraftState {
                    pos_m: s.projected_m(t),
                    vel_m_s: s.vel_m_s,
                },
                category: *c,
            })
            .collect()
    };
    let observe = |_: &Own, _: &[Intruder], out: &CycleOutput, dms: &Dms| {
        let a = out.advisory;
        if f.advisories.last() != Some(&(a.ra, a.rule, a.encounter)) {
            f.advisories.push((a.ra, a.rule, a.encounter));
        }
        if let Some(r) = out.intruders.iter().find(|r| r.index == 0) {
            let e = (r.assessment.encounter, r.ra);
            if f.reports.last() != Some(&e) {
                f.reports.push(e);
            }
        }
        if let Some(p) = dms.plan() {
            if out.command.is_some_and(|c| c.started) {
                f.plans.push((p.kind, p.direction));
            }
        }
    };
    let start = (own0.pos_m, own0.heading_rad(), own0.ground_speed_m_s());
    let min_separation_m = fly_loop(&mut dms, start, &truth, t_end_s, input, observe);
    f.min_separation_m = min_separation_m;
    f
}

fn level(pos: [f64; 2], speed: f64, heading: f64) -> AircraftState {
    let v = heading_unit(heading) * speed;
    AircraftState::new([pos[0], pos[1], 1000.0], [v.x, v.y, 0.0])
}

/// The ownship of every test: at the origin, 50 m/s, heading north.
fn own() -> AircraftState {
    level([0.0, 0.0], 50.0, 0.0)
}

/// An intruder of speed `vi` and track `track` that meets a straight ownship `own` after `t_s`.
fn meeting(own: &AircraftState, vi: f64, track: f64, t_s: f64) -> AircraftState {
    let meet = own.projected_m(t_s);
    let vel = heading_unit(track) * vi;
    AircraftState::new(
        [meet.x - vel.x * t_s, meet.y - vel.y * t_s, 1000.0],
        [vel.x, vel.y, 0.0],
    )
}

fn assessed(own: &AircraftState, int: &AircraftState) -> Encounter {
    let rel = Relative::new(own, int);
    assess(
        own,
        Category::Powered,
        int,
        Category::Powered,
        &rel,
        &AssessmentConfig::default(),
    )
    .encounter
}

// ------------------------------------------------------------------------------------------
// Bug 1: closing traffic that is neither head-on nor overtaking was always "converging"
// ------------------------------------------------------------------------------------------

/// Reciprocal traffic 50 deg off the nose, 1500 m away, passing 1149 m to the right on a
/// parallel track: the paths never cross, so it is not converging, and the ownship must not
/// turn towards it. Before the fix: `converging_right`, `right_right` (a give-way turn towards
/// it), and in closed loop an RS-LS to the right.
#[test]
fn reciprocal_traffic_abeam_is_not_converging() {
    let b = 50f64.to_radians();
    let int = level([1500.0 * b.cos(), 1500.0 * b.sin()], 50.0, PI);
    assert_eq!(assessed(&own(), &int), Encounter::None);
    let f = fly(own(), &[(int, Category::Powered)], 60.0);
    assert!(
        f.advisories.iter().all(|&(ra, _, _)| ra.turn_sign() <= 0),
        "turns towards traffic on the right: {:?}",
        f.advisories
    );
    assert!(f.plans.is_empty(), "manoeuvres {:?}", f.plans);
    // the mirror image: nothing either
    let m = int.mirror_y();
    assert_eq!(assessed(&own(), &m), Encounter::None);
    let f = fly(own(), &[(m, Category::Powered)], 60.0);
    assert!(
        f.advisories.iter().all(|&(ra, _, _)| ra == Ra::None),
        "{:?}",
        f.advisories
    );
}

/// Traffic whose path crosses the ownship's only behind the ownship (it will pass behind) is not
/// converging; traffic whose path crosses ahead of both still is, on either side.
#[test]
fn converging_means_the_paths_cross_ahead() {
    // from the right (97 deg, ahead of the overtaking sector), heading west, crossing the
    // ownship's track 100 m behind it
    let behind = level([-100.0, 800.0], 50.0, -PI / 2.0);
    assert_eq!(assessed(&own(), &behind), Encounter::None);
    // crossing ahead of both, 30 s from now, from the right and (mirrored) from the left
    for track in [-PI / 2.0, -2.0, -1.0] {
        let int = meeting(&own(), 50.0, track, 30.0);
        assert_eq!(
            assessed(&own(), &int),
            Encounter::ConvergingRight,
            "{track}"
        );
        assert_eq!(
            assessed(&own(), &int.mirror_y()),
            Encounter::ConvergingLeft,
            "{track}"
        );
    }
}

// ------------------------------------------------------------------------------------------
// Bug 2: the overtaken last resort took its side from the sign of a near-zero miss
// ------------------------------------------------------------------------------------------

/// An 80 m/s overtaker from 120 deg relative bearing (right rear), ownship 50 m/s, on a
/// collision course meeting in 30 s. The ownship has the right of way and holds; at the last
/// resort it turns away from the overtaker (left, as it comes from the right), and the mirror
/// image turns right. Before the fix the side came from the sign of a miss of about 1e-13 m: both
/// geometries turned towards the overtaker and passed 11.9 m from it.
#[test]
fn overtaken_last_resort_turns_away_from_the_overtaker() {
    let own = own();
    // on the 120 deg bearing line from the ownship, 80 m/s, meeting the ownship after 30 s
    let t = 30.0;
    let meet = own.projected_m(t);
    let b = 120f64.to_radians();
    // solve |meet - r (cos b, sin b)| = 80 t for the range r
    let (bx, by) = (b.cos(), b.sin());
    let (mx, d) = (meet.x, 80.0 * t);
    let r = (mx * bx) + ((mx * bx).powi(2) - (mx * mx - d * d)).sqrt();
    let start = [r * bx, r * by];
    let track = (meet.y - start[1]).atan2(meet.x - start[0]);
    let int = level(start, 80.0, track);
    assert!(Relative::new(&own, &int).hmd_m < 1e-6, "a collision course");
    assert_eq!(assessed(&own, &int), Encounter::Overtaken);
    for (geometry, side) in [(int, -1), (int.mirror_y(), 1)] {
        let f = fly(own, &[(geometry, Category::Powered)], 90.0);
        let first = f.advisories.iter().find(|a| a.0.turn_sign() != 0);
        assert_eq!(
            first.map(|a| (a.0.turn_sign(), a.1)),
            Some((side, Rule::LastResort)),
            "{:?}",
            f.advisories
        );
        assert!(
            f.min_separation_m[0] >= 150.0,
            "side {side}: separation {} m, {:?}",
            f.min_separation_m[0],
            f
        );
    }
}

// ------------------------------------------------------------------------------------------
// Bug 3: eq. 7's clearance was measured from the own track
// ------------------------------------------------------------------------------------------

/// Head-on traffic on the reciprocal track, 3000 m ahead and offset 149 m or 151 m to the right
/// (either side of the 150 m offset case): the achieved separation is about the clearance
/// `d_c` = 500 m in both, measured from the intruder. Before the fix: 350 m and 650 m.
#[test]
fn head_on_clearance_is_measured_from_the_intruder() {
    // the plans' clearance: the paper's 500 m raised to the small-UAS volume plus its margin
    let dc = Dms::new(DmsConfig::default())
        .unwrap()
        .config()
        .manoeuvre
        .clearance_m;
    let mut seps = Vec::new();
    for offset in [-151.0, -149.0, -60.0, 0.0, 60.0, 149.0, 151.0, 300.0] {
        let int = level([3000.0, offset], 50.0, PI);
        let f = fly(own(), &[(int, Category::Powered)], 120.0);
        assert_eq!(f.plans.first().map(|p| p.0), Some(ManoeuvreKind::HeadOn));
        let s = f.min_separation_m[0];
        assert!(
            (s - dc).abs() <= 0.1 * dc,
            "offset {offset} m: separation {s} m, {f:?}"
        );
        seps.push((offset, s));
    }
    let at = |o: f64| seps.iter().find(|p| p.0 == o).unwrap().1;
    assert!(
        (at(149.0) - at(151.0)).abs() < 25.0,
        "a jump across the offset case: {seps:?}"
    );
}

/// An intruder from `bearing` (relative to the ownship's track, rad) at speed `vi`, on a
/// course that meets the straight ownship after `tc` s with a miss of `miss` m (perpendicular to
/// the relative velocity); `None` when no such course exists.
fn from_bearing(
    own: &AircraftState,
    vi: f64,
    bearing: f64,
    tc: f64,
    miss: f64,
) -> Option<AircraftState> {
    let psi = own.heading_rad();
    let meet = own.projected_m(tc);
    let (u, d) = (heading_unit(psi + bearing), vi * tc);
    // |meet - r u| = d, the far root (the intruder behind on the bearing line)
    let m = Vec3::new(meet.x - own.pos_m.x, meet.y - own.pos_m.y, 0.0);
    let b = m.dot(u);
    let disc = b * b - (m.dot(m) - d * d);
    if disc < 0.0 {
        return None;
    }
    let r = b + disc.sqrt();
    if r <= 50.0 {
        return None;
    }
    let start = own.pos_m + u * r;
    let track = (meet.y - start.y).atan2(meet.x - start.x);
    let vel = heading_unit(track) * vi;
    let dv = vel - own.vel_m_s;
    let n = Vec3::new(-dv.y, dv.x, 0.0) * (1.0 / dv.horizontal_norm());
    let p = start + n * miss;
    Some(AircraftState::new([p.x, p.y, 1000.0], [vel.x, vel.y, 0.0]))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    /// Bug 2 over many geometries: a faster overtaker from anywhere in the rear sector (110-180
    /// deg either side), on a near-collision course: the ownship holds, then its last resort
    /// keeps at least 150 m and does better than holding on.
    #[test]
    fn overtaken_last_resort_separates_in_closed_loop(
        psi0 in -PI..PI,
        v in 30.0..80.0f64,
        dv in 15.0..100.0f64,
        bearing in prop_oneof![110f64.to_radians()..PI, -PI..-110f64.to_radians()],
        tc in 22.0..40.0f64,
        miss in -20.0..20.0f64,
    ) {
        let own = level([0.0, 0.0], v, psi0);
        let Some(int) = from_bearing(&own, v + dv, bearing, tc, miss) else {
            return Err(TestCaseError::reject("no such course"));
        };
        prop_assume!(assessed(&own, &int) == Encounter::Overtaken);
        let f = fly(own, &[(int, Category::Powered)], 120.0);
        let mut straight = f64::INFINITY;
        for k in 0..600 {
            let t = f64::from(k) * DT_S;
            straight = straight.min(segment_min(
                int.projected_m(t) - own.projected_m(t),
                int.projected_m(t + DT_S) - own.projected_m(t + DT_S),
            ));
        }
        prop_assert!(
            f.min_separation_m[0] >= 150.0 && f.min_separation_m[0] > straight,
            "separation {} m (straight {} m): {:?}",
            f.min_separation_m[0],
            straight,
            f
        );
    }
}

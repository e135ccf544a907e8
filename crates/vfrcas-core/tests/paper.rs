//! The paper's own numbers (Sections 5 and 6), reproduced through the whole decision-making
//! system. X-Val: the paper's text and equations; where its printed numbers disagree with its
//! equations, the equations win and the test says which reading is taken.

use std::f64::consts::PI;
use vfrcas_core::dms::advise::Ra;
use vfrcas_core::dms::assess::Encounter;
use vfrcas_core::dms::manoeuvre::{ConvergingManoeuvre, ManoeuvreKind, StyleChoice};
use vfrcas_core::dms::profile::ProfileGenerator;
use vfrcas_core::dms::{Dms, DmsConfig};
use vfrcas_core::traffic::{AircraftState, Category, Intruder};

fn intruder(pos: [f64; 3], speed: f64, heading: f64) -> Intruder {
    Intruder {
        id: "B".into(),
        state: AircraftState::new(pos, [speed * heading.cos(), speed * heading.sin(), 0.0]),
        category: Category::Powered,
    }
}

/// Section 6.1: UAV 75 m/s heading 0; intruder 75 m/s, theta_b = pi/6 from the y-axis (track
/// 300 deg in this frame), 1500 m away on an equilateral collision triangle, so T_c = 20 s.
fn section_6_1() -> (AircraftState, Intruder) {
    let own = AircraftState::new([0.0, 0.0, 1000.0], [75.0, 0.0, 0.0]);
    let int = intruder(
        [1500.0 * (PI / 3.0).cos(), 1500.0 * (PI / 3.0).sin(), 1000.0],
        75.0,
        -PI / 3.0,
    );
    (own, int)
}

#[test]
fn section_6_1_rsl_numbers() {
    let mut cfg = DmsConfig::paper();
    cfg.manoeuvre.converging = ConvergingManoeuvre::Rsl;
    cfg.manoeuvre.manoeuvre_time_s = 50.0;
    let mut dms = Dms::new(cfg).unwrap();
    let (own, int) = section_6_1();
    let out = dms.step(0.0, &own, &[int]).unwrap();
    let r = &out.intruders[0];
    assert_eq!(r.assessment.encounter, Encounter::ConvergingRight);
    assert!((r.relative.time_to_collision_s().unwrap() - 20.0).abs() < 1e-9);
    assert!(r.detection.cf && r.detection.af2);
    assert_eq!(out.advisory.ra, Ra::RightRight);
    let p = dms.plan().expect("an RSL starts at once");
    assert_eq!(p.kind, ManoeuvreKind::Rsl);
    // exaggerated (T_c = 20 s is not above 20 s), double advisory: 100 % of psi_dot_max
    assert!(
        (p.heading_rate_rad_s - 0.2263).abs() < 5e-5,
        "psi_dot1 {}",
        p.heading_rate_rad_s
    );
    assert!(
        (p.turn_radius_m - 331.0).abs() < 0.5,
        "R {}",
        p.turn_radius_m
    );
    let g = p.approach.unwrap();
    assert!((g.ry0_m - 1299.0).abs() < 0.5, "Ry0 {}", g.ry0_m);
    // the paper prints T1 = 7 s and d_b1 = 455 m (with T1 rounded to 7); eq. 8 gives 6.94 s, 451 m
    assert!(
        (p.periods_s[0] - 6.94).abs() < 0.005,
        "T1 {}",
        p.periods_s[0]
    );
    assert!((g.d_b1_m - 451.0).abs() < 0.5, "d_b1 {}", g.d_b1_m);
    assert!(
        (p.periods_s[1] - 3.69).abs() < 0.005,
        "T2 {}",
        p.periods_s[1]
    );
    assert_eq!(p.periods_s[2], p.periods_s[0]);
    assert!(
        (p.periods_s[3] - 32.4).abs() < 0.05,
        "T4 {}",
        p.periods_s[3]
    );
    // and eq. 10 says no circle: R_x0 = 750 m is beyond R + d_c(min) - d_c1
    assert!(g.rx0_m > g.circle_limit_m);
}

/// Section 6.2: UAV 60 m/s; intruder 75 m/s, psi_c = 0.89 rad (theta_c = 0.68 rad from the
/// y-axis), range 1500 m, T_c = 25 s; exaggerated at 0.8 psi_dot_max; T_m = 40 s.
#[test]
fn section_6_2_circle_numbers() {
    let mut cfg = DmsConfig::paper();
    cfg.manoeuvre.style = StyleChoice::Exaggerated;
    cfg.manoeuvre.heading_rate_fraction = Some(0.8);
    cfg.manoeuvre.manoeuvre_time_s = 40.0;
    let mut dms = Dms::new(cfg).unwrap();
    let own = AircraftState::new([0.0, 0.0, 1000.0], [60.0, 0.0, 0.0]);
    // the intruder reaches the UAV's position at 25 s, (1500, 0), on track -0.89 rad
    let h = -0.89f64;
    let start = [
        1500.0 - 25.0 * 75.0 * h.cos(),
        -25.0 * 75.0 * h.sin(),
        1000.0,
    ];
    let int = intruder(start, 75.0, h);
    let out = dms.step(0.0, &own, &[int]).unwrap();
    let r = &out.intruders[0];
    assert_eq!(r.assessment.encounter, Encounter::ConvergingRight);
    assert!(
        (r.relative.range_m - 1500.0).abs() < 10.0,
        "range {}",
        r.relative.range_m
    );
    assert!((r.relative.time_to_collision_s().unwrap() - 25.0).abs() < 0.1);
    let p = dms.plan().expect("a circle starts at once");
    assert_eq!(p.kind, ManoeuvreKind::Circle);
    assert!((p.heading_rate_rad_s - 0.2263).abs() < 5e-5);
    assert!(
        (p.turn_radius_m - 265.0).abs() < 0.5,
        "R {}",
        p.turn_radius_m
    );
    assert!(
        (p.periods_s[0] - 27.76).abs() < 0.01,
        "Tt {}",
        p.periods_s[0]
    );
    assert!(
        (p.periods_s[1] - 12.24).abs() < 0.01,
        "T4 {}",
        p.periods_s[1]
    );
    // The reading taken: eq. 10 with sin(theta_c) gives d_c1 = 327 m (the text's cos gives 405 m,
    // and the paper prints 455 m, the RSL's d_b1 of Section 6.1).
    let g = p.approach.unwrap();
    assert!((g.d_c1_m - 327.0).abs() < 1.0, "d_c1 {}", g.d_c1_m);
    assert!(
        g.rx0_m <= g.circle_limit_m,
        "eq. 10: {} <= {}",
        g.rx0_m,
        g.circle_limit_m
    );
}

/// The paper's UAV position at T_t / 4 in Section 6.2, (333, -213) m, is not on a right circle of
/// radius 265 m from the origin; ours is at (R, R) as the geometry requires.
#[test]
fn section_6_2_quarter_turn_position() {
    let mut cfg = DmsConfig::paper();
    cfg.manoeuvre.style = StyleChoice::Exaggerated;
    cfg.manoeuvre.heading_rate_fraction = Some(0.8);
    cfg.manoeuvre.manoeuvre_time_s = 40.0;
    let mut dms = Dms::new(cfg).unwrap();
    let own = AircraftState::new([0.0, 0.0, 1000.0], [60.0, 0.0, 0.0]);
    let h = -0.89f64;
    let int = intruder(
        [1500.0 - 1875.0 * h.cos(), -1875.0 * h.sin(), 1000.0],
        75.0,
        h,
    );
    dms.step(0.0, &own, &[int]).unwrap();
    let p = dms.plan().unwrap().clone();
    let mut path = Vec::new();
    p.path(own.pos_m, 0.0, 0.001, p.periods_s[0] / 4.0, &mut path);
    let q = path.last().unwrap();
    assert!(
        (q.x - p.turn_radius_m).abs() < 0.5 && (q.y - p.turn_radius_m).abs() < 0.5,
        "{q:?}"
    );
    let paper = (333.0f64, -213.0f64);
    assert!((paper.0.hypot(paper.1 + 265.0) - 265.0).abs() > 50.0);
}

#[test]
fn profiles_of_the_rsl() {
    let mut cfg = DmsConfig::paper();
    cfg.manoeuvre.converging = ConvergingManoeuvre::Rsl;
    let mut dms = Dms::new(cfg).unwrap();
    let (own, int) = section_6_1();
    dms.step(0.0, &own, &[int]).unwrap();
    let plan = dms.plan().unwrap().clone();
    let prof = ProfileGenerator::new()
        .generate(&plan, own.pos_m, 0.0, 0.2)
        .unwrap();
    // n = T_m / T_s = 250 steps, 251 samples
    assert_eq!(prof.t_s.len(), 251);
    // eq. 13: the Euler heading after the right and the left turns is back to zero
    let last = *prof.heading_rad.last().unwrap();
    assert!(last.abs() < 0.02, "final heading {last}");
    // eq. 13: the lateral offset is the RSL's: R + V T2 + R (Euler error under 1 %)
    let y = prof.euler_pos_m.last().unwrap()[1];
    let expect = 2.0 * plan.turn_radius_m + 75.0 * plan.periods_s[1];
    assert!((y - expect).abs() < 0.01 * expect, "offset {y} vs {expect}");
    // the fitted positions integrate the fitted speeds (eq. 21-22 against the trapezoid rule)
    // the trapezoid rule's error bound is t h^2 / 12 max|u''|, and u'' is the jerk profile
    let max_jerk = prof
        .jerk_m_s3
        .iter()
        .map(|j| j[0].abs())
        .fold(0.0, f64::max);
    let mut x = prof.pos_m[0][0];
    for k in 1..prof.t_s.len() {
        x += 0.5 * 0.2 * (prof.vel_m_s[k - 1][0] + prof.vel_m_s[k][0]);
        let bound = prof.t_s[k] * 0.04 / 12.0 * max_jerk + 1e-9;
        assert!(
            (x - prof.pos_m[k][0]).abs() <= bound,
            "k {k}: {x} vs {} (bound {bound})",
            prof.pos_m[k][0]
        );
    }
    // One 6th-order curve over the whole RSL cannot follow its four corners: about 11 m/s rms
    // (15 % of V). It is still the least-squares optimum: the residual is orthogonal to the basis.
    assert!(
        prof.speed_fit_rms_m_s < 0.2 * 75.0,
        "fit rms {}",
        prof.speed_fit_rms_m_s
    );
    let n = prof.t_s.len();
    for i in 0..7 {
        let dot: f64 = (0..n)
            .map(|k| {
                vfrcas_core::bezier::bernstein(k as f64 / (n - 1) as f64)[i]
                    * (prof.vel_m_s[k][1] - prof.euler_vel_m_s[k][1])
            })
            .sum();
        assert!(dot.abs() < 1e-6, "residual not orthogonal to B_{i}: {dot}");
    }
    assert!(prof
        .jerk_m_s3
        .iter()
        .all(|j| j[2] == 0.0 && j[0].is_finite()));
}

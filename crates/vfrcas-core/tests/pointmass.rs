//! The point-mass model (eq. 30, 38) and its flatness inverse (eq. 32-37): hand-computed drag,
//! trim, the coordinated turn of eq. 4-5, and round trips model -> flat outputs -> inputs.

use approx::assert_abs_diff_eq;
use proptest::prelude::*;
use std::f64::consts::{FRAC_PI_2, PI, TAU};
use vfrcas_core::aircraft::{heading_rate_rad_s, load_factor};
use vfrcas_core::geometry::{wrap_pi, Vec3, G_M_S2};
use vfrcas_core::pointmass::*;

fn ac() -> PointMassParams {
    PointMassParams::aerosonde()
}

fn state(gamma: f64, chi: f64, v: f64) -> PmState {
    PmState {
        pos_m: Vec3::new(0.0, 0.0, 1000.0),
        flight_path_rad: gamma,
        heading_rad: chi,
        speed_m_s: v,
    }
}

fn input(bank_rad: f64, thrust_n: f64, load_factor: f64) -> PmInput {
    PmInput {
        bank_rad,
        thrust_n,
        load_factor,
    }
}

/// Exact flat outputs: `Y'` from eq. 30's first rows, `Y''` by the chain rule on
/// `V (cos g cos c, cos g sin c, sin g)` with the model's own `gamma'`, `chi'`, `V'`.
fn exact_flat(p: &PointMassParams, s: &PmState, u: &PmInput) -> FlatOutputs {
    let d = derivatives(p, s, u);
    let (sg, cg) = s.flight_path_rad.sin_cos();
    let (sc, cc) = s.heading_rad.sin_cos();
    let v = s.speed_m_s;
    let (gd, cd, vd) = (d[3], d[4], d[5]);
    FlatOutputs {
        vel_m_s: Vec3::new(d[0], d[1], d[2]),
        acc_m_s2: Vec3::new(cg * cc, cg * sc, sg) * vd
            + Vec3::new(-sg * cc, -sg * sc, cg) * (v * gd)
            + Vec3::new(-cg * sc, cg * cc, 0.0) * (v * cd),
    }
}

fn assert_input_eq(got: &PmInput, want: &PmInput, tol_rad: f64, tol_n: f64, tol_load: f64) {
    assert!(
        wrap_pi(got.bank_rad - want.bank_rad).abs() <= tol_rad,
        "bank {got:?} vs {want:?}"
    );
    assert!(
        (got.thrust_n - want.thrust_n).abs() <= tol_n,
        "thrust {got:?} vs {want:?}"
    );
    assert!(
        (got.load_factor - want.load_factor).abs() <= tol_load,
        "load factor {got:?} vs {want:?}"
    );
}

#[test]
fn aerosonde_values_validate_and_stall_below_min_speed() {
    let p = ac();
    p.validate().unwrap();
    // Beard & McLain, Appendix E.
    assert_eq!(p.mass_kg, 13.5);
    assert_eq!(p.wing_area_m2, 0.55);
    assert_eq!(p.air_density_kg_m3, 1.2682);
    assert_eq!(p.cd0, 0.0437);
    // k = 1 / (pi 0.9 (2.8956^2 / 0.55)), by hand 0.0232003.
    assert_abs_diff_eq!(p.induced_drag_k, 0.0232003, epsilon = 1e-6);
    // sqrt(2 * 13.5 * 9.8 / (1.2682 * 0.55 * 1.4)) = 16.461 m/s.
    assert_abs_diff_eq!(p.stall_speed_m_s(), 16.461, epsilon = 1e-3);
    assert!(p.stall_speed_m_s() < p.speed_min_m_s);
    // The paper's Section 8 speed is inside the envelope, and its trim is feasible.
    assert!((p.speed_min_m_s..=p.speed_max_m_s).contains(&30.0));
    let t = trim_input(&p, &state(0.0, 0.0, 30.0));
    assert!(t.thrust_n > p.thrust_min_n && t.thrust_n < p.thrust_max_n);
}

#[test]
fn validate_names_the_bad_field() {
    let field_of = |p: PointMassParams| match p.validate() {
        Err(PointMassError::InvalidParam { field, .. }) => field,
        other => panic!("expected InvalidParam, got {other:?}"),
    };
    let mut p = ac();
    p.mass_kg = 0.0;
    assert_eq!(field_of(p), "mass_kg");
    let mut p = ac();
    p.cd0 = f64::NAN;
    assert_eq!(field_of(p), "cd0");
    let mut p = ac();
    p.speed_max_m_s = 10.0;
    assert_eq!(field_of(p), "speed_max_m_s");
    let mut p = ac();
    p.thrust_max_n = -1.0;
    assert_eq!(field_of(p), "thrust_max_n");
    let mut p = ac();
    p.bank_max_rad = FRAC_PI_2;
    assert_eq!(field_of(p), "bank_max_rad");
    let mut p = ac();
    p.load_factor_max = 0.9;
    assert_eq!(field_of(p), "load_factor_max");
    let mut p = ac();
    p.load_factor_min = -0.5;
    assert_eq!(field_of(p), "load_factor_min");
    let mut p = ac();
    p.name.clear();
    assert_eq!(p.validate(), Err(PointMassError::EmptyName));
}

#[test]
fn drag_matches_hand_computation() {
    let p = ac();
    // V = 30, n = 1: C_L = 264.6 / (1.2682 * 0.55 * 900) = 0.421499,
    // C_D = 0.0437 + 0.0232003 * 0.421499^2 = 0.0478218, D = 313.8795 * C_D = 15.0103 N.
    assert_abs_diff_eq!(lift_coefficient(&p, 30.0, 1.0), 0.421499, epsilon = 1e-6);
    assert_abs_diff_eq!(drag_n(&p, 30.0, 1.0), 15.0103, epsilon = 1e-4);
    // V = 20, n = 2: C_L = 1.896747, C_D = 0.127166, D = 139.502 * C_D = 17.7400 N.
    assert_abs_diff_eq!(drag_n(&p, 20.0, 2.0), 17.7400, epsilon = 1e-4);
    // V = 35, n = 1: D = 19.6202 N.
    assert_abs_diff_eq!(drag_n(&p, 35.0, 1.0), 19.6202, epsilon = 1e-4);
    // Finite at V = 0 (speed floor).
    assert!(drag_n(&p, 0.0, 1.0).is_finite());
}

#[test]
fn trim_is_an_equilibrium() {
    let p = ac();
    for (gamma, chi, v) in [(0.0, 0.0, 30.0), (0.1, 2.0, 25.0), (-0.12, 4.0, 35.0)] {
        let s = state(gamma, chi, v);
        let u = trim_input(&p, &s);
        assert!(input_within_limits(&p, &u), "{u:?}");
        assert_eq!(u.bank_rad, 0.0);
        let d = derivatives(&p, &s, &u);
        assert_abs_diff_eq!(d[2], v * gamma.sin(), epsilon = 1e-12);
        for (i, di) in d.iter().enumerate().skip(3) {
            assert!(di.abs() < 1e-12, "row {i} = {di} at {s:?}");
        }
        let after = (0..500).fold(s, |s, _| step_rk4(&p, &s, &u, 0.01));
        assert_abs_diff_eq!(after.speed_m_s, v, epsilon = 1e-9);
        assert_abs_diff_eq!(
            after.pos_m.x,
            s.pos_m.x + 5.0 * v * gamma.cos() * chi.cos(),
            epsilon = 1e-6
        );
    }
    // A climb steeper than the thrust allows is clamped, not trimmed: the aircraft slows.
    let s = state(0.3, 0.0, 30.0);
    let u = trim_input(&p, &s);
    assert_eq!(u.thrust_n, p.thrust_max_n);
    assert!(derivatives(&p, &s, &u)[5] < 0.0);
    // A descent steeper than the idle glide (D / W = 0.148 at 35 m/s) needs negative thrust:
    // clamped to zero, the aircraft speeds up.
    let s = state(-0.17, 0.0, 35.0);
    let u = trim_input(&p, &s);
    assert_eq!(u.thrust_n, p.thrust_min_n);
    assert!(derivatives(&p, &s, &u)[5] > 0.0);
}

#[test]
fn coordinated_turn_matches_eq_4_5() {
    let p = ac();
    for phi in [0.2, 0.5, PI / 4.0, PI / 3.0, -0.4] {
        let v = 30.0;
        let n = load_factor(phi);
        let s = state(0.0, 1.0, v);
        let u = input(phi, drag_n(&p, v, n), n);
        let d = derivatives(&p, &s, &u);
        assert_abs_diff_eq!(d[3], 0.0, epsilon = 1e-12);
        assert_abs_diff_eq!(d[4], G_M_S2 * phi.tan() / v, epsilon = 1e-12);
        assert_abs_diff_eq!(d[4], heading_rate_rad_s(v, phi), epsilon = 1e-12);
        assert_abs_diff_eq!(d[5], 0.0, epsilon = 1e-12);
        let inv = inverse(&p, &exact_flat(&p, &s, &u)).unwrap();
        assert_abs_diff_eq!(inv.input.bank_rad, phi, epsilon = 1e-12);
        assert_abs_diff_eq!(inv.input.load_factor, n, epsilon = 1e-12);
        assert_abs_diff_eq!(inv.heading_rate_rad_s, d[4], epsilon = 1e-12);
    }
}

#[test]
fn rk4_level_turn_closes_a_circle_of_radius_v2_over_g_tan_phi() {
    let p = ac();
    let (v, phi) = (30.0, PI / 6.0);
    let n = load_factor(phi);
    let u = input(phi, drag_n(&p, v, n), n);
    let s0 = state(0.0, 0.0, v);
    let period_s = TAU / heading_rate_rad_s(v, phi);
    let dt = period_s / 4000.0;
    let mut s = s0;
    let mut max_east: f64 = 0.0;
    for _ in 0..4000 {
        s = step_rk4(&p, &s, &u, dt);
        assert!((0.0..TAU).contains(&s.heading_rad));
        max_east = max_east.max(s.pos_m.y);
    }
    let radius_m = v * v / (G_M_S2 * phi.tan());
    assert_abs_diff_eq!(max_east, 2.0 * radius_m, epsilon = 1e-2);
    assert!((s.pos_m - s0.pos_m).norm() < 1e-6, "{s:?}");
    assert!(wrap_pi(s.heading_rad).abs() < 1e-9);
}

/// Flies `segments` of constant inputs with RK4 at 0.01 s; returns states and the inputs used
/// for the step that starts at each state.
fn fly(p: &PointMassParams, s0: PmState, segments: &[(PmInput, usize)]) -> Vec<(PmState, PmInput)> {
    let mut out = Vec::new();
    let mut s = s0;
    for &(u, steps) in segments {
        for _ in 0..steps {
            out.push((s, u));
            s = step_rk4(p, &s, &u, 0.01);
        }
    }
    out
}

fn climbing_then_descending() -> (PointMassParams, Vec<(PmState, PmInput)>) {
    let p = ac();
    let segments = [
        (input(0.5, 36.0, 1.25), 300), // climbing right turn, 3 s
        (input(-0.7, 4.0, 1.1), 300),  // descending left turn, 3 s
        (input(0.0, 25.0, 1.0), 200),  // wings level, accelerating, 2 s
    ];
    let traj = fly(&p, state(0.05, 3.0, 30.0), &segments);
    (p, traj)
}

#[test]
fn round_trip_with_exact_derivatives() {
    let (p, traj) = climbing_then_descending();
    for (s, u) in traj.iter().step_by(37) {
        let inv = inverse(&p, &exact_flat(&p, s, u)).unwrap();
        assert_input_eq(&inv.input, u, 1e-9, 1e-8, 1e-9);
        assert_abs_diff_eq!(inv.state.speed_m_s, s.speed_m_s, epsilon = 1e-9);
        assert_abs_diff_eq!(inv.state.flight_path_rad, s.flight_path_rad, epsilon = 1e-9);
        assert!(wrap_pi(inv.state.heading_rad - s.heading_rad).abs() < 1e-9);
        assert!(!inv.clamped);
    }
    // The climbing turn did climb and turn, the descent descended.
    assert!(traj[299].0.flight_path_rad > 0.05 && traj[599].0.flight_path_rad < 0.0);
}

#[test]
fn round_trip_with_finite_differences_of_the_trajectory() {
    let (p, traj) = climbing_then_descending();
    let h = 0.01;
    // Instants well inside each constant-input segment (the acceleration jumps between them).
    for i in [50, 150, 250, 350, 450, 550, 650, 750] {
        let (pm, p0, pp) = (traj[i - 1].0.pos_m, traj[i].0.pos_m, traj[i + 1].0.pos_m);
        let f = FlatOutputs {
            vel_m_s: (pp - pm) * (0.5 / h),
            acc_m_s2: (pp - p0 * 2.0 + pm) * (1.0 / (h * h)),
        };
        let inv = inverse(&p, &f).unwrap();
        // Observed: 2e-7 rad, 2e-5 N, 2e-7; the tolerances leave a factor of 50.
        assert_input_eq(&inv.input, &traj[i].1, 1e-5, 1e-3, 1e-5);
        // Central differences: V errs by about h^2 |Y'''| / 6 = 3e-5 m/s here.
        assert_abs_diff_eq!(inv.state.speed_m_s, traj[i].0.speed_m_s, epsilon = 2e-4);
    }
}

#[test]
fn pushover_beyond_zero_g_is_inverted_flight_with_positive_load_factor() {
    let p = ac();
    // Level, straight, accelerating downwards at 1.5 g: the lift must point down.
    let f = FlatOutputs {
        vel_m_s: Vec3::new(30.0, 0.0, 0.0),
        acc_m_s2: Vec3::new(0.0, 0.0, -1.5 * G_M_S2),
    };
    let inv = inverse(&p, &f).unwrap();
    assert_abs_diff_eq!(inv.input.bank_rad.abs(), PI, epsilon = 1e-12);
    assert_abs_diff_eq!(inv.input.load_factor, 0.5, epsilon = 1e-12);
    assert!(inv.clamped);
    let d = derivatives(&p, &inv.state, &inv.input);
    assert_abs_diff_eq!(d[3] * 30.0, -1.5 * G_M_S2, epsilon = 1e-9);
}

#[test]
fn rk4_is_fourth_order() {
    let p = ac();
    let u = input(0.5, 36.0, 1.25);
    let s0 = state(0.05, 3.0, 30.0);
    let fly_for = |dt: f64, steps: usize| (0..steps).fold(s0, |s, _| step_rk4(&p, &s, &u, dt));
    let coarse = fly_for(0.1, 50);
    let fine = fly_for(0.05, 100);
    let reference = fly_for(0.005, 1000);
    let e_coarse = (coarse.pos_m - reference.pos_m).norm();
    let e_fine = (fine.pos_m - reference.pos_m).norm();
    // Halving the step divides the error by about 2^4 = 16.
    let ratio = e_coarse / e_fine;
    assert!(
        (12.0..20.0).contains(&ratio),
        "{e_coarse} / {e_fine} = {ratio}"
    );
    assert!(e_coarse < 1e-4, "{e_coarse}");
}

#[test]
fn out_of_limit_inputs_are_reported_clamped() {
    let p = ac();
    let phi = 70f64.to_radians();
    let n = load_factor(phi);
    let s = state(0.0, 0.5, 30.0);
    let u = input(phi, drag_n(&p, 30.0, n), n);
    let inv = inverse(&p, &exact_flat(&p, &s, &u)).unwrap();
    assert!(inv.clamped);
    assert_abs_diff_eq!(inv.input.bank_rad, phi, epsilon = 1e-12);
    assert_eq!(inv.input_clamped.bank_rad, p.bank_max_rad);
    assert_eq!(inv.input_clamped.load_factor, p.load_factor_max);
    assert!(input_within_limits(&p, &inv.input_clamped));
    assert!(!input_within_limits(&p, &input(f64::NAN, 10.0, 1.0)));
}

#[test]
fn heading_is_quadrant_correct_where_eq_34_is_not() {
    let p = ac();
    // Southbound-west: eq. 34's asin(y'/(V cos g)) would give -pi/4, not 5 pi/4.
    let f = FlatOutputs {
        vel_m_s: Vec3::new(-20.0, -20.0, 0.0),
        acc_m_s2: Vec3::ZERO,
    };
    let inv = inverse(&p, &f).unwrap();
    assert_abs_diff_eq!(inv.state.heading_rad, 1.25 * PI, epsilon = 1e-12);
    assert_abs_diff_eq!(inv.input.load_factor, 1.0, epsilon = 1e-12);
    assert_abs_diff_eq!(
        inv.input.thrust_n,
        drag_n(&p, 800f64.sqrt(), 1.0),
        epsilon = 1e-9
    );
}

#[test]
fn inverse_errors() {
    let p = ac();
    let flat = |v: Vec3, a: Vec3| FlatOutputs {
        vel_m_s: v,
        acc_m_s2: a,
    };
    assert!(matches!(
        inverse(&p, &flat(Vec3::ZERO, Vec3::new(1.0, 0.0, 0.0))),
        Err(InverseError::SpeedTooLow { .. })
    ));
    assert!(matches!(
        inverse(&p, &flat(Vec3::new(0.0, 0.0, 30.0), Vec3::ZERO)),
        Err(InverseError::Vertical { .. })
    ));
    assert!(matches!(
        inverse(&p, &flat(Vec3::new(1e-5, 0.0, -30.0), Vec3::ZERO)),
        Err(InverseError::Vertical { .. })
    ));
    match inverse(
        &p,
        &flat(Vec3::new(30.0, 0.0, 0.0), Vec3::new(0.0, 0.0, f64::NAN)),
    ) {
        Err(InverseError::NonFinite { component, .. }) => assert_eq!(component, "acc_m_s2.z"),
        other => panic!("{other:?}"),
    }
    match inverse(&p, &flat(Vec3::new(30.0, f64::INFINITY, 0.0), Vec3::ZERO)) {
        Err(e @ InverseError::NonFinite { .. }) => assert!(e.to_string().contains("vel_m_s.y")),
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        inverse(
            &p,
            &flat(Vec3::new(30.0, 0.0, 0.0), Vec3::new(0.0, 1e307, 0.0))
        ),
        Err(InverseError::Overflow { .. })
    ));
}

#[test]
fn derivatives_are_finite_at_zero_speed_and_vertical() {
    let p = ac();
    for s in [
        state(0.0, 0.0, 0.0),
        state(FRAC_PI_2, 0.0, 30.0),
        state(-FRAC_PI_2, 1.0, 0.0),
    ] {
        let d = derivatives(&p, &s, &input(0.3, 10.0, 1.0));
        assert!(d.iter().all(|x| x.is_finite()), "{d:?} at {s:?}");
        let next = step_rk4(&p, &s, &input(0.3, 10.0, 1.0), 0.01);
        assert!(next.speed_m_s.is_finite() && next.heading_rad.is_finite());
    }
}

fn finite_f64() -> impl Strategy<Value = f64> {
    use proptest::num::f64::{NEGATIVE, NORMAL, POSITIVE, SUBNORMAL, ZERO};
    POSITIVE | NEGATIVE | NORMAL | SUBNORMAL | ZERO
}

fn all_finite(inv: &Inverse) -> bool {
    let (s, u, c) = (&inv.state, &inv.input, &inv.input_clamped);
    [
        s.flight_path_rad,
        s.heading_rad,
        s.speed_m_s,
        inv.flight_path_rate_rad_s,
        inv.heading_rate_rad_s,
        inv.speed_rate_m_s2,
        u.bank_rad,
        u.thrust_n,
        u.load_factor,
        c.bank_rad,
        c.thrust_n,
        c.load_factor,
    ]
    .iter()
    .all(|x| x.is_finite())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    /// Exact-derivative round trip over the envelope: n >= 0.3 so that the bank is defined
    /// (at n = 0 there is no lift and phi is arbitrary).
    #[test]
    fn exact_round_trip_over_the_envelope(
        gamma in -0.1745f64..0.1745,
        chi in 0.0f64..TAU,
        v in 20.0f64..35.0,
        bank in -PI / 3.0..PI / 3.0,
        thrust in 0.0f64..40.0,
        n in 0.3f64..2.5,
    ) {
        let p = ac();
        let s = state(gamma, chi, v);
        let u = input(bank, thrust, n);
        let inv = inverse(&p, &exact_flat(&p, &s, &u)).unwrap();
        prop_assert!(wrap_pi(inv.input.bank_rad - bank).abs() < 1e-9, "{:?}", inv);
        prop_assert!((inv.input.load_factor - n).abs() < 1e-9, "{:?}", inv);
        prop_assert!((inv.input.thrust_n - thrust).abs() < 1e-8, "{:?}", inv);
        prop_assert!((inv.state.speed_m_s - v).abs() < 1e-9);
        prop_assert!((inv.state.flight_path_rad - gamma).abs() < 1e-9);
        prop_assert!(wrap_pi(inv.state.heading_rad - chi).abs() < 1e-9);
    }

    /// Moderate flat outputs: `Ok` is finite, and an error is one of the documented ones.
    #[test]
    fn inverse_never_returns_nan_moderate(
        v in prop::array::uniform3(-60.0f64..60.0),
        a in prop::array::uniform3(-50.0f64..50.0),
    ) {
        let f = FlatOutputs { vel_m_s: Vec3::from_array(v), acc_m_s2: Vec3::from_array(a) };
        let p = ac();
        if let Ok(inv) = inverse(&p, &f) {
            prop_assert!(all_finite(&inv), "{:?}", inv);
            prop_assert!((0.0..TAU).contains(&inv.state.heading_rad));
            // The recovered state and input fly the given flat outputs (eq. 30), also beyond
            // zero g, where the lift points down and |phi| > pi/2.
            let back = exact_flat(&p, &inv.state, &inv.input);
            let scale = 1.0 + f.acc_m_s2.norm();
            prop_assert!((back.vel_m_s - f.vel_m_s).norm() < 1e-9 * scale, "{:?}", back);
            prop_assert!((back.acc_m_s2 - f.acc_m_s2).norm() < 1e-9 * scale, "{:?}", back);
        }
    }

    /// Any finite flat outputs, tiny to huge: never NaN in `Ok`, never a panic.
    #[test]
    fn inverse_never_returns_nan_any_finite(
        v in prop::array::uniform3(finite_f64()),
        a in prop::array::uniform3(finite_f64()),
    ) {
        let f = FlatOutputs { vel_m_s: Vec3::from_array(v), acc_m_s2: Vec3::from_array(a) };
        if let Ok(inv) = inverse(&ac(), &f) {
            prop_assert!(all_finite(&inv), "{:?}", inv);
        }
    }
}

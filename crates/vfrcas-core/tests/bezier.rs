//! Tests of the degree-6 Bézier / NURBS trajectory parameterisation
//! (paper Section 5.3.1, Section 7.2 eq. 39, Appendix A).

use approx::assert_relative_eq;
use proptest::prelude::*;
use vfrcas_core::bezier::*;

const CLAMPED6: [f64; 14] = [0., 0., 0., 0., 0., 0., 0., 1., 1., 1., 1., 1., 1., 1.];

fn taus(n: usize) -> impl Iterator<Item = f64> {
    (0..=n).map(move |k| k as f64 / n as f64)
}

fn dot(a: &[f64; 7], b: &[f64; 7]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Composite Simpson rule of `f` over `[a, b]` with `n` (even) intervals.
fn simpson(f: impl Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
    let h = (b - a) / n as f64;
    let inner: f64 = (1..n)
        .map(|k| f(a + k as f64 * h) * if k % 2 == 1 { 4.0 } else { 2.0 })
        .sum();
    (f(a) + f(b) + inner) * h / 3.0
}

#[test]
fn basis_matches_eq15_and_partition_of_unity() {
    for tau in taus(50) {
        let s = 1.0 - tau;
        let expected = [
            s.powi(6),
            6.0 * tau * s.powi(5),
            15.0 * tau.powi(2) * s.powi(4),
            20.0 * tau.powi(3) * s.powi(3),
            15.0 * tau.powi(4) * s.powi(2),
            6.0 * tau.powi(5) * s,
            tau.powi(6),
        ];
        let b = bernstein(tau);
        for (got, want) in b.iter().zip(&expected) {
            assert_relative_eq!(*got, *want, epsilon = 1e-14);
        }
        assert_relative_eq!(b.iter().sum::<f64>(), 1.0, epsilon = 1e-14);
        assert_relative_eq!(bernstein_d1(tau).iter().sum::<f64>(), 0.0, epsilon = 1e-12);
        assert_relative_eq!(bernstein_d2(tau).iter().sum::<f64>(), 0.0, epsilon = 1e-10);
        assert_relative_eq!(
            bernstein_integral(tau).iter().sum::<f64>(),
            tau,
            epsilon = 1e-14
        );
    }
    assert_eq!(bernstein(0.0), [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    assert_eq!(bernstein(1.0), [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]);
}

#[test]
fn derivatives_match_central_differences() {
    let h = 1e-5;
    for tau in taus(40) {
        let (lo, hi) = (bernstein(tau - h), bernstein(tau + h));
        let (d1lo, d1hi) = (bernstein_d1(tau - h), bernstein_d1(tau + h));
        let (d1, d2) = (bernstein_d1(tau), bernstein_d2(tau));
        for i in 0..N_COEFFS {
            assert_relative_eq!(d1[i], (hi[i] - lo[i]) / (2.0 * h), epsilon = 1e-7);
            assert_relative_eq!(d2[i], (d1hi[i] - d1lo[i]) / (2.0 * h), epsilon = 1e-6);
        }
    }
    // endpoint values: dB0/dtau(0) = -6, d2B0/dtau2(0) = 30, d2B1/dtau2(0) = -60
    assert_relative_eq!(bernstein_d1(0.0)[0], -6.0);
    assert_relative_eq!(bernstein_d1(1.0)[6], 6.0);
    assert_relative_eq!(bernstein_d2(0.0)[1], -60.0);
    assert_relative_eq!(bernstein_d2(1.0)[6], 30.0);
}

#[test]
fn integral_matches_simpson_quadrature() {
    for tau in taus(20) {
        let got = bernstein_integral(tau);
        for (i, g) in got.iter().enumerate() {
            let want = simpson(|s| bernstein(s)[i], 0.0, tau, 2000);
            assert_relative_eq!(*g, want, epsilon = 1e-12);
        }
    }
    // int_0^1 B_{i,6} = 1/7 for every i
    for g in bernstein_integral(1.0) {
        assert_relative_eq!(g, 1.0 / 7.0, epsilon = 1e-15);
    }
}

#[test]
fn curve_methods_scale_with_duration_and_clamp() {
    let curve = BezierCurve::new([2.0, -1.0, 3.0, 0.5, 4.0, -2.0, 1.0], 8.0).unwrap();
    let h = 1e-4;
    for k in 1..40 {
        let t = k as f64 * 0.2;
        let fd_rate = (curve.value(t + h) - curve.value(t - h)) / (2.0 * h);
        let fd_rate2 = (curve.rate(t + h) - curve.rate(t - h)) / (2.0 * h);
        let fd_int = (curve.integral(t + h) - curve.integral(t - h)) / (2.0 * h);
        assert_relative_eq!(curve.rate(t), fd_rate, epsilon = 1e-7);
        assert_relative_eq!(curve.rate2(t), fd_rate2, epsilon = 1e-7);
        assert_relative_eq!(curve.value(t), fd_int, epsilon = 1e-7);
        let quad = simpson(|s| curve.value(s), 0.0, t, 2000);
        assert_relative_eq!(curve.integral(t), quad, epsilon = 1e-10);
    }
    assert_eq!(curve.value(0.0), 2.0);
    assert_eq!(curve.value(8.0), 1.0);
    assert_eq!(curve.value(-3.0), curve.value(0.0));
    assert_eq!(curve.value(f64::INFINITY), curve.value(8.0));
    assert_eq!(curve.integral(100.0), curve.integral(8.0));
    assert_eq!(curve.integral(-1.0), 0.0);
    assert_relative_eq!(curve.integral(8.0), 8.0 * 7.5 / 7.0, epsilon = 1e-12);
    // invalid durations give NaN, not panics
    let bad = BezierCurve {
        coeffs: curve.coeffs,
        duration_s: 0.0,
    };
    assert!(bad.value(1.0).is_nan() && bad.rate(1.0).is_nan() && bad.integral(1.0).is_nan());
    assert!(curve.value(f64::NAN).is_nan());
}

proptest! {
    #[test]
    fn fit_of_any_degree6_polynomial_is_exact(
        mono in proptest::collection::vec(-3.0f64..3.0, 0..=7),
        duration_s in 0.5f64..30.0,
        n in 7usize..120,
    ) {
        // p(t) = sum_j a_j (t / 5 s - 1)^j, a polynomial of degree <= 6 in t
        let p = |t: f64| mono.iter().rev().fold(0.0, |acc, a| acc * (t / 5.0 - 1.0) + a);
        let fit = BezierFit::new(n).unwrap();
        let samples: Vec<f64> = (0..n).map(|k| p(k as f64 / (n - 1) as f64 * duration_s)).collect();
        let curve = fit.fit_curve(&samples, duration_s).unwrap();
        let scale = 1.0 + samples.iter().fold(0.0f64, |m, y| m.max(y.abs()));
        for k in 0..=50 {
            let t = k as f64 / 50.0 * duration_s;
            prop_assert!((curve.value(t) - p(t)).abs() <= 1e-9 * scale, "t={t}: {} vs {}", curve.value(t), p(t));
        }
    }

    #[test]
    fn fit_recovers_bezier_coefficients(
        c in proptest::array::uniform7(-100.0f64..100.0),
        n in 7usize..200,
    ) {
        let fit = BezierFit::new(n).unwrap();
        let samples: Vec<f64> = (0..n).map(|k| dot(&c, &bernstein(k as f64 / (n - 1) as f64))).collect();
        let got = fit.fit(&samples).unwrap();
        for (g, e) in got.iter().zip(&c) {
            prop_assert!((g - e).abs() < 1e-9, "{got:?} vs {c:?}");
        }
    }

    #[test]
    fn eq39_reproduces_initial_conditions(
        u0 in -50.0f64..50.0,
        du0 in -10.0f64..10.0,
        ddu0 in -5.0f64..5.0,
        horizon_s in 0.1f64..60.0,
        rest in proptest::array::uniform4(-50.0f64..50.0),
    ) {
        let [c0, c1, c2] = initial_coefficients(u0, du0, ddu0, horizon_s);
        let curve = BezierCurve::new([c0, c1, c2, rest[0], rest[1], rest[2], rest[3]], horizon_s).unwrap();
        prop_assert!((curve.value(0.0) - u0).abs() <= 1e-12 * (1.0 + u0.abs()));
        let tol1 = 1e-12 * (1.0 + du0.abs() + u0.abs() / horizon_s);
        prop_assert!((curve.rate(0.0) - du0).abs() <= tol1, "{} vs {du0}", curve.rate(0.0));
        let tol2 = 1e-11 * (1.0 + ddu0.abs() + (u0.abs() + du0.abs() * horizon_s) / (horizon_s * horizon_s));
        prop_assert!((curve.rate2(0.0) - ddu0).abs() <= tol2, "{} vs {ddu0}", curve.rate2(0.0));
    }

    #[test]
    fn bspline_functions_never_panic(
        knots in proptest::collection::vec(proptest::num::f64::ANY, 0..12),
        degree in prop_oneof![0usize..8, Just(usize::MAX)],
        i in prop_oneof![0usize..14, Just(usize::MAX)],
        k in 0usize..9,
        tau in proptest::num::f64::ANY,
        weights in proptest::collection::vec(proptest::num::f64::ANY, 0..6),
    ) {
        let _ = bspline_basis(&knots, degree, i, tau);
        let _ = bspline_basis_derivative(&knots, degree, i, k, tau);
        let _ = nurbs_point(&knots, degree, &weights, &weights, tau);
        let _ = nurbs_point(&knots, degree, &weights, &[1.0; 5], tau);
    }
}

#[test]
fn fitted_integral_equals_trapezoid_of_values() {
    let n = 2001;
    let duration_s = 12.0;
    let fit = BezierFit::new(n).unwrap();
    let samples: Vec<f64> = (0..n)
        .map(|k| {
            let t = k as f64 / (n - 1) as f64 * duration_s;
            20.0 + 3.0 * (0.4 * t).sin() + 0.1 * t
        })
        .collect();
    let c = fit.fit(&samples).unwrap();
    let prof = fit.profiles(&c, duration_s, 100.0);
    let dt = duration_s / (n - 1) as f64;
    let mut trap = 100.0;
    assert_eq!(prof.integral[0], 100.0);
    for k in 1..n {
        trap += 0.5 * dt * (prof.value[k - 1] + prof.value[k]);
        assert!(
            (prof.integral[k] - trap).abs() < 1e-5,
            "k={k}: {} vs {trap}",
            prof.integral[k]
        );
    }
    // the fit itself is close to the (smooth) data
    for (v, y) in prof.value.iter().zip(&samples) {
        assert!((v - y).abs() < 0.05, "{v} vs {y}");
    }
}

#[test]
fn profiles_agree_with_curve_methods() {
    let n = 37;
    let fit = BezierFit::new(n).unwrap();
    assert_eq!(fit.n_points(), n);
    let curve = BezierCurve::new([1.0, 4.0, -2.0, 0.0, 3.0, 5.0, -1.0], 7.5).unwrap();
    let prof = fit.profiles(&curve.coeffs, curve.duration_s, -4.0);
    for v in [&prof.value, &prof.rate, &prof.rate2, &prof.integral] {
        assert_eq!(v.len(), n);
    }
    for k in 0..n {
        let t = k as f64 / (n - 1) as f64 * curve.duration_s;
        assert_relative_eq!(prof.value[k], curve.value(t), epsilon = 1e-12);
        assert_relative_eq!(prof.rate[k], curve.rate(t), epsilon = 1e-12);
        assert_relative_eq!(prof.rate2[k], curve.rate2(t), epsilon = 1e-12);
        assert_relative_eq!(prof.integral[k], -4.0 + curve.integral(t), epsilon = 1e-12);
    }
    let bad = fit.profiles(&curve.coeffs, f64::NAN, 0.0);
    assert!(bad
        .rate
        .iter()
        .chain(&bad.rate2)
        .chain(&bad.integral)
        .all(|x| x.is_nan()));
}

#[test]
fn clamped_bspline_equals_bernstein_basis() {
    for tau in taus(60) {
        let (b, d1, d2) = (bernstein(tau), bernstein_d1(tau), bernstein_d2(tau));
        for i in 0..N_COEFFS {
            assert_relative_eq!(
                bspline_basis(&CLAMPED6, DEGREE, i, tau),
                b[i],
                epsilon = 1e-13
            );
            let n1 = bspline_basis_derivative(&CLAMPED6, DEGREE, i, 1, tau);
            let n2 = bspline_basis_derivative(&CLAMPED6, DEGREE, i, 2, tau);
            assert_relative_eq!(n1, d1[i], epsilon = 1e-11);
            assert_relative_eq!(n2, d2[i], epsilon = 1e-10);
            assert_eq!(bspline_basis_derivative(&CLAMPED6, DEGREE, i, 7, tau), 0.0);
        }
    }
    assert_eq!(bspline_basis(&CLAMPED6, DEGREE, 6, 1.0), 1.0);
    assert_eq!(bspline_basis(&CLAMPED6, DEGREE, 7, 0.5), 0.0);
    assert_eq!(bspline_basis(&CLAMPED6, DEGREE, 0, 1.5), 0.0);
}

#[test]
fn nonuniform_bspline_partition_of_unity_and_derivative() {
    let knots = [0.0, 0.0, 0.0, 0.0, 0.3, 0.5, 0.5, 1.0, 1.0, 1.0, 1.0];
    let n_control = knots.len() - 3 - 1;
    for tau in taus(100) {
        let sum: f64 = (0..n_control)
            .map(|i| bspline_basis(&knots, 3, i, tau))
            .sum();
        assert_relative_eq!(sum, 1.0, epsilon = 1e-14);
    }
    let h = 1e-6;
    for tau in [0.1, 0.2, 0.4, 0.45, 0.7, 0.9] {
        for i in 0..n_control {
            let fd = (bspline_basis(&knots, 3, i, tau + h) - bspline_basis(&knots, 3, i, tau - h))
                / (2.0 * h);
            assert_relative_eq!(
                bspline_basis_derivative(&knots, 3, i, 1, tau),
                fd,
                epsilon = 1e-6
            );
        }
    }
}

#[test]
fn nurbs_special_cases() {
    let c = [3.0, -1.0, 2.0, 5.0, 0.0, 1.0, 4.0];
    let curve = BezierCurve::new(c, 1.0).unwrap();
    for tau in taus(40) {
        let unit = nurbs_point(&CLAMPED6, DEGREE, &[1.0; 7], &c, tau).unwrap();
        let equal = nurbs_point(&CLAMPED6, DEGREE, &[2.5; 7], &c, tau).unwrap();
        assert_relative_eq!(unit, curve.value(tau), epsilon = 1e-12);
        assert_relative_eq!(equal, curve.value(tau), epsilon = 1e-12);
    }
    // rational quadratic quarter circle: weights [1, 1/sqrt 2, 1]
    let knots = [0.0, 0.0, 0.0, 1.0, 1.0, 1.0];
    let w = [1.0, std::f64::consts::FRAC_1_SQRT_2, 1.0];
    for tau in taus(20) {
        let x = nurbs_point(&knots, 2, &w, &[1.0, 1.0, 0.0], tau).unwrap();
        let y = nurbs_point(&knots, 2, &w, &[0.0, 1.0, 1.0], tau).unwrap();
        assert_relative_eq!(x * x + y * y, 1.0, epsilon = 1e-14);
    }
}

#[test]
fn error_cases() {
    let e = BezierFit::new(3).unwrap_err();
    assert_eq!(e, BezierError::TooFewPoints { min: 7, got: 3 });
    assert_eq!(e.to_string(), "fit needs at least 7 points, got 3");
    assert!(BezierFit::new(0).is_err());
    assert!(matches!(
        BezierFit::new(usize::MAX),
        Err(BezierError::TooManyPoints { .. })
    ));

    let fit = BezierFit::new(20).unwrap();
    let mut y = vec![1.0; 20];
    y[12] = f64::NAN;
    let e = fit.fit(&y).unwrap_err();
    assert_eq!(e.to_string(), "sample 12 is NaN");
    y[12] = f64::NEG_INFINITY;
    assert_eq!(fit.fit(&y).unwrap_err().to_string(), "sample 12 is -inf");
    let e = fit.fit(&[1.0; 19]).unwrap_err();
    assert_eq!(
        e,
        BezierError::LengthMismatch {
            what: "samples",
            expected: 20,
            got: 19
        }
    );
    assert!(fit.fit(&[]).is_err());
    assert!(matches!(
        fit.fit_curve(&[1.0; 20], 0.0),
        Err(BezierError::InvalidDuration { .. })
    ));
    assert!(matches!(
        fit.fit_curve(&[1.0; 20], f64::NAN),
        Err(BezierError::InvalidDuration { .. })
    ));
    assert!(BezierCurve::new([0.0; 7], -1.0).is_err());
    assert!(BezierCurve::new([0.0, 0.0, f64::INFINITY, 0.0, 0.0, 0.0, 0.0], 1.0).is_err());

    let c = [1.0; 7];
    let w = [1.0; 7];
    let nurbs = |knots: &[f64], w: &[f64], tau: f64| nurbs_point(knots, DEGREE, w, &c, tau);
    assert_eq!(
        nurbs(&CLAMPED6[1..], &w, 0.5).unwrap_err(),
        BezierError::KnotCount {
            expected: 14,
            got: 13
        }
    );
    let mut decreasing = CLAMPED6;
    decreasing[9] = 0.5;
    assert_eq!(
        nurbs(&decreasing, &w, 0.5).unwrap_err(),
        BezierError::KnotsDecreasing { index: 9 }
    );
    let mut nan_knot = CLAMPED6;
    nan_knot[3] = f64::NAN;
    assert_eq!(
        nurbs(&nan_knot, &w, 0.5).unwrap_err().to_string(),
        "knot 3 is NaN"
    );
    assert!(matches!(
        nurbs(&[0.0; 14], &w, 0.0),
        Err(BezierError::EmptyDomain { .. })
    ));
    assert!(matches!(
        nurbs(&CLAMPED6, &w[1..], 0.5),
        Err(BezierError::LengthMismatch { .. })
    ));
    assert!(matches!(
        nurbs(&CLAMPED6, &[0.0; 7], 0.5),
        Err(BezierError::ZeroWeight { .. })
    ));
    assert!(matches!(
        nurbs(&CLAMPED6, &w, 1.5),
        Err(BezierError::ParameterOutOfRange { .. })
    ));
    assert!(matches!(
        nurbs(&CLAMPED6, &w, f64::NAN),
        Err(BezierError::ParameterOutOfRange { .. })
    ));
    assert!(matches!(
        nurbs_point(&[0.0, 1.0], 6, &[], &[], 0.5),
        Err(BezierError::TooFewControlPoints { degree: 6, got: 0 })
    ));
    assert_eq!(bspline_basis(&[], 3, 0, 0.5), 0.0);
    assert_eq!(
        bspline_basis_derivative(&CLAMPED6, usize::MAX, 0, 1, 0.5),
        0.0
    );
}

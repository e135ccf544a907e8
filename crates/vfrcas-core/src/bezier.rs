//! Degree-6 Bézier trajectory parameterisation and the NURBS / B-spline
//! machinery it is a special case of.
//!
//! * Section 5.3.1, eq. 15-26: Bernstein basis, least-squares fit of sampled
//!   speed profiles and the matrix form of the value / rate / rate2 /
//!   integral profiles.
//! * Section 7.2, eq. 39: the first three coefficients from the initial
//!   value, rate and second rate over a fixed horizon.
//! * Appendix A, eq. A1-A7: Cox-de Boor B-spline basis, its derivatives and
//!   scalar NURBS evaluation.
//!
//! Time maps to the curve parameter as `t_s = tau * duration_s` (`T_m` in
//! Section 5.3.1, `t_h` in Section 7.2), with `tau` in `[0, 1]`.

use serde::{Deserialize, Serialize};

/// Degree of the Bézier curves used for the trajectory profiles (Section 5.3.1).
pub const DEGREE: usize = 6;
/// Number of Bézier coefficients per profile, `DEGREE + 1` (eq. 26).
pub const N_COEFFS: usize = DEGREE + 1;
/// Largest sample count [`BezierFit::new`] accepts (bounds its memory use).
pub const MAX_FIT_POINTS: usize = 100_000;

/// Errors of the fallible functions of this module.
///
/// Variants carrying an `f64` compare unequal to themselves when it is NaN.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum BezierError {
    /// The least-squares fit was asked for too few sample points.
    #[error("fit needs at least {min} points, got {got}")]
    TooFewPoints {
        /// Minimum number of points ([`N_COEFFS`]).
        min: usize,
        /// Number of points requested.
        got: usize,
    },
    /// The least-squares fit was asked for more than [`MAX_FIT_POINTS`] points.
    #[error("fit supports at most {max} points, got {got}")]
    TooManyPoints {
        /// Maximum number of points ([`MAX_FIT_POINTS`]).
        max: usize,
        /// Number of points requested.
        got: usize,
    },
    /// A slice has the wrong length.
    #[error("{what}: expected {expected} values, got {got}")]
    LengthMismatch {
        /// Which input ("samples", "weights").
        what: &'static str,
        /// Required length.
        expected: usize,
        /// Actual length.
        got: usize,
    },
    /// An input value is NaN or infinite.
    #[error("{what} {index} is {value}")]
    NonFinite {
        /// Which input ("sample", "knot", "weight", "control value", "coefficient").
        what: &'static str,
        /// Index of the offending value.
        index: usize,
        /// "NaN", "inf" or "-inf".
        value: &'static str,
    },
    /// A duration is not finite and strictly positive.
    #[error("duration_s must be finite and positive, got {duration_s}")]
    InvalidDuration {
        /// The rejected duration, seconds.
        duration_s: f64,
    },
    /// The normal matrix `B^T B` of eq. 16 is not positive definite.
    #[error("normal matrix B^T B (eq. 16) is not positive definite")]
    SingularNormalMatrix,
    /// A B-spline of degree `p` needs at least `p + 1` control points.
    #[error("a degree-{degree} curve needs at least degree + 1 control points, got {got}")]
    TooFewControlPoints {
        /// Curve degree `p`.
        degree: usize,
        /// Number of control points given.
        got: usize,
    },
    /// The knot vector length is not `n_control + degree + 1` (`m = n + p + 1`).
    #[error("knot vector needs {expected} knots (n_control + degree + 1), got {got}")]
    KnotCount {
        /// Required number of knots.
        expected: usize,
        /// Number of knots given.
        got: usize,
    },
    /// The knot vector decreases somewhere.
    #[error("knots must be non-decreasing, but knot {index} is smaller than the knot before it")]
    KnotsDecreasing {
        /// Index of the first knot smaller than its predecessor.
        index: usize,
    },
    /// The curve domain `[u_p, u_{n+1}]` has zero length.
    #[error("knot domain [{lo}, {hi}] is empty")]
    EmptyDomain {
        /// Domain start `u_p`.
        lo: f64,
        /// Domain end `u_{n+1}`.
        hi: f64,
    },
    /// The curve parameter lies outside the knot domain (or is NaN).
    #[error("tau = {tau} is outside the knot domain [{lo}, {hi}]")]
    ParameterOutOfRange {
        /// Requested parameter.
        tau: f64,
        /// Domain start `u_p`.
        lo: f64,
        /// Domain end `u_{n+1}`.
        hi: f64,
    },
    /// The NURBS denominator `sum_i w_i N_{i,p}(tau)` (eq. A2) is zero.
    #[error("total weight sum_i w_i N_i(tau) is zero at tau = {tau}")]
    ZeroWeight {
        /// Parameter at which the denominator vanished.
        tau: f64,
    },
}

/// Bernstein basis of degree `n <= 7` by the de Casteljau triangle
/// (entries above `n` are zero).
fn basis_of_degree(n: usize, tau: f64) -> [f64; 8] {
    let mut b = [0.0; 8];
    b[0] = 1.0;
    let s = 1.0 - tau;
    for d in 1..=n {
        for j in (1..=d).rev() {
            b[j] = s * b[j] + tau * b[j - 1];
        }
        b[0] *= s;
    }
    b
}

/// `b[i - back]`, or 0 when that index is negative.
fn lag(b: &[f64; 8], i: usize, back: usize) -> f64 {
    i.checked_sub(back).map_or(0.0, |j| b[j])
}

fn dot(a: &[f64; N_COEFFS], b: &[f64; N_COEFFS]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn valid_duration(duration_s: f64) -> bool {
    duration_s.is_finite() && duration_s > 0.0
}

fn check_duration(duration_s: f64) -> Result<(), BezierError> {
    if valid_duration(duration_s) {
        Ok(())
    } else {
        Err(BezierError::InvalidDuration { duration_s })
    }
}

fn check_finite(what: &'static str, values: &[f64]) -> Result<(), BezierError> {
    match values.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(index) => Err(non_finite(what, index, values[index])),
    }
}

fn non_finite(what: &'static str, index: usize, x: f64) -> BezierError {
    let value = if x.is_nan() {
        "NaN"
    } else if x > 0.0 {
        "inf"
    } else {
        "-inf"
    };
    BezierError::NonFinite { what, index, value }
}

/// Degree-6 Bernstein basis `B_i(tau) = C(6,i) tau^i (1-tau)^(6-i)` (eq. 15).
///
/// Meant for `tau` in `[0, 1]`; other values extrapolate the polynomials.
pub fn bernstein(tau: f64) -> [f64; N_COEFFS] {
    let b = basis_of_degree(DEGREE, tau);
    std::array::from_fn(|i| b[i])
}

/// First derivative `dB_i/dtau = 6 (B_{i-1,5} - B_{i,5})` of the basis (used in eq. 19).
pub fn bernstein_d1(tau: f64) -> [f64; N_COEFFS] {
    let b = basis_of_degree(DEGREE - 1, tau);
    std::array::from_fn(|i| 6.0 * (lag(&b, i, 1) - b[i]))
}

/// Second derivative `d2B_i/dtau2 = 30 (B_{i-2,4} - 2 B_{i-1,4} + B_{i,4})` (used in eq. 20).
pub fn bernstein_d2(tau: f64) -> [f64; N_COEFFS] {
    let b = basis_of_degree(DEGREE - 2, tau);
    std::array::from_fn(|i| 30.0 * (lag(&b, i, 2) - 2.0 * lag(&b, i, 1) + b[i]))
}

/// `int_0^tau B_i(s) ds` in `tau` units, closed form
/// `(1/7) sum_{j=i+1}^{7} B_{j,7}(tau)` (eq. 21, divided by `T_m`).
pub fn bernstein_integral(tau: f64) -> [f64; N_COEFFS] {
    let b = basis_of_degree(DEGREE + 1, tau);
    std::array::from_fn(|i| b[i + 1..].iter().sum::<f64>() / (DEGREE + 1) as f64)
}

/// A degree-6 Bézier profile over `[0, duration_s]` (eq. 17), e.g. a speed.
///
/// All methods clamp `t_s` to `[0, duration_s]`; if `duration_s` is not
/// finite and positive they return NaN.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BezierCurve {
    /// Bézier coefficients `c_0..c_6` (eq. 26).
    pub coeffs: [f64; N_COEFFS],
    /// Curve duration `T_m` (or horizon `t_h`), seconds; `t_s = tau * duration_s`.
    pub duration_s: f64,
}

impl BezierCurve {
    /// Builds a curve, rejecting non-finite coefficients and durations that
    /// are not finite and positive.
    pub fn new(coeffs: [f64; N_COEFFS], duration_s: f64) -> Result<Self, BezierError> {
        check_finite("coefficient", &coeffs)?;
        check_duration(duration_s)?;
        Ok(Self { coeffs, duration_s })
    }

    fn tau(&self, t_s: f64) -> f64 {
        if valid_duration(self.duration_s) {
            (t_s / self.duration_s).clamp(0.0, 1.0)
        } else {
            f64::NAN
        }
    }

    /// Value `sum_i c_i B_i(t/T)` (eq. 17).
    pub fn value(&self, t_s: f64) -> f64 {
        dot(&self.coeffs, &bernstein(self.tau(t_s)))
    }

    /// Time derivative `(1/T) sum_i c_i dB_i/dtau`, per second (eq. 19).
    pub fn rate(&self, t_s: f64) -> f64 {
        dot(&self.coeffs, &bernstein_d1(self.tau(t_s))) / self.duration_s
    }

    /// Second time derivative `(1/T^2) sum_i c_i d2B_i/dtau2`, per second squared (eq. 20).
    pub fn rate2(&self, t_s: f64) -> f64 {
        let t = self.duration_s;
        dot(&self.coeffs, &bernstein_d2(self.tau(t_s))) / (t * t)
    }

    /// Time integral from 0 to `t_s`, `T sum_i c_i Bint_i(t/T)` (eq. 21-22:
    /// position from speed, without the start offset `x_0`). Beyond
    /// `duration_s` it stays at the full-duration integral.
    pub fn integral(&self, t_s: f64) -> f64 {
        self.duration_s * dot(&self.coeffs, &bernstein_integral(self.tau(t_s)))
    }
}

/// Profiles of one axis at the fit's sample points (eq. 22-24).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Profile1d {
    /// `C^T B`, e.g. speed (eq. 22).
    pub value: Vec<f64>,
    /// `(1/T) C^T B'`, per second, e.g. acceleration (eq. 22).
    pub rate: Vec<f64>,
    /// `(1/T^2) C^T B''`, per second squared, e.g. jerk (eq. 22).
    pub rate2: Vec<f64>,
    /// `start + T C^T B_int`, e.g. position (eq. 22).
    pub integral: Vec<f64>,
}

/// Precomputed least-squares Bézier fit over `n` uniform samples
/// `tau_k = k / (n - 1)`, `k = 0..n-1`.
///
/// Holds the discretised basis matrices `B`, `B'`, `B''`, `B_int` (eq. 25,
/// one `[f64; 7]` row per sample, i.e. the columns of eq. 25) and
/// `B_ls = (B^T B)^-1 B^T` (eq. 16), all computed once in [`BezierFit::new`].
#[derive(Debug, Clone, PartialEq)]
pub struct BezierFit {
    basis: Vec<[f64; N_COEFFS]>,
    basis_d1: Vec<[f64; N_COEFFS]>,
    basis_d2: Vec<[f64; N_COEFFS]>,
    basis_int: Vec<[f64; N_COEFFS]>,
    /// Row `k` is column `k` of `B_ls`.
    ls: Vec<[f64; N_COEFFS]>,
}

type Mat7 = [[f64; N_COEFFS]; N_COEFFS];

/// Lower Cholesky factor of a symmetric matrix, `None` if not positive definite.
fn cholesky(a: &Mat7) -> Option<Mat7> {
    let mut l = [[0.0; N_COEFFS]; N_COEFFS];
    for i in 0..N_COEFFS {
        for j in 0..=i {
            let s = a[i][j] - (0..j).map(|k| l[i][k] * l[j][k]).sum::<f64>();
            if i == j {
                if !(s > 0.0 && s.is_finite()) {
                    return None;
                }
                l[i][i] = s.sqrt();
            } else {
                l[i][j] = s / l[j][j];
            }
        }
    }
    Some(l)
}

/// Solves `L L^T x = b` given the Cholesky factor `L`.
fn cholesky_solve(l: &Mat7, b: &[f64; N_COEFFS]) -> [f64; N_COEFFS] {
    let mut y = *b;
    for i in 0..N_COEFFS {
        y[i] = (y[i] - (0..i).map(|k| l[i][k] * y[k]).sum::<f64>()) / l[i][i];
    }
    for i in (0..N_COEFFS).rev() {
        y[i] = (y[i] - (i + 1..N_COEFFS).map(|k| l[k][i] * y[k]).sum::<f64>()) / l[i][i];
    }
    y
}

impl BezierFit {
    /// Precomputes the basis matrices (eq. 25) and `B_ls` (eq. 16) for
    /// `n_points` in `[N_COEFFS, MAX_FIT_POINTS]` uniform samples.
    pub fn new(n_points: usize) -> Result<Self, BezierError> {
        if n_points < N_COEFFS {
            return Err(BezierError::TooFewPoints {
                min: N_COEFFS,
                got: n_points,
            });
        }
        if n_points > MAX_FIT_POINTS {
            return Err(BezierError::TooManyPoints {
                max: MAX_FIT_POINTS,
                got: n_points,
            });
        }
        let last = (n_points - 1) as f64;
        let matrix = |f: fn(f64) -> [f64; N_COEFFS]| -> Vec<[f64; N_COEFFS]> {
            (0..n_points).map(|k| f(k as f64 / last)).collect()
        };
        let basis = matrix(bernstein);
        let mut gram = [[0.0; N_COEFFS]; N_COEFFS];
        for row in &basis {
            for (g_row, &bi) in gram.iter_mut().zip(row) {
                for (g, &bj) in g_row.iter_mut().zip(row) {
                    *g += bi * bj;
                }
            }
        }
        let l = cholesky(&gram).ok_or(BezierError::SingularNormalMatrix)?;
        let ls = basis.iter().map(|row| cholesky_solve(&l, row)).collect();
        Ok(Self {
            basis_d1: matrix(bernstein_d1),
            basis_d2: matrix(bernstein_d2),
            basis_int: matrix(bernstein_integral),
            basis,
            ls,
        })
    }

    /// Number of sample points `n`.
    pub fn n_points(&self) -> usize {
        self.basis.len()
    }

    /// Least-squares coefficients `C = B_ls y` (eq. 16) of `n_points()`
    /// samples taken at `tau_k = k / (n - 1)`. Allocation-free.
    pub fn fit(&self, samples: &[f64]) -> Result<[f64; N_COEFFS], BezierError> {
        if samples.len() != self.ls.len() {
            return Err(BezierError::LengthMismatch {
                what: "samples",
                expected: self.ls.len(),
                got: samples.len(),
            });
        }
        let mut c = [0.0; N_COEFFS];
        for (k, (&y, col)) in samples.iter().zip(&self.ls).enumerate() {
            if !y.is_finite() {
                return Err(non_finite("sample", k, y));
            }
            for (ci, &w) in c.iter_mut().zip(col) {
                *ci += w * y;
            }
        }
        Ok(c)
    }

    /// [`BezierFit::fit`] wrapped into a curve of the given duration (eq. 16-17).
    pub fn fit_curve(&self, samples: &[f64], duration_s: f64) -> Result<BezierCurve, BezierError> {
        check_duration(duration_s)?;
        Ok(BezierCurve {
            coeffs: self.fit(samples)?,
            duration_s,
        })
    }

    /// Value, rate, rate2 and `start + T C^T B_int` at the sample points as
    /// matrix products (eq. 22-24). If `duration_s` is not finite and
    /// positive, `rate`, `rate2` and `integral` are NaN.
    pub fn profiles(&self, coeffs: &[f64; N_COEFFS], duration_s: f64, start: f64) -> Profile1d {
        let t = if valid_duration(duration_s) {
            duration_s
        } else {
            f64::NAN
        };
        let apply = |m: &[[f64; N_COEFFS]], scale: f64, offset: f64| -> Vec<f64> {
            m.iter()
                .map(|row| offset + scale * dot(coeffs, row))
                .collect()
        };
        Profile1d {
            value: apply(&self.basis, 1.0, 0.0),
            rate: apply(&self.basis_d1, 1.0 / t, 0.0),
            rate2: apply(&self.basis_d2, 1.0 / (t * t), 0.0),
            integral: apply(&self.basis_int, t, start),
        }
    }
}

/// First three coefficients from the initial value `u_0`, rate `du_0` and
/// second rate `ddu_0` over the horizon `t_h` (eq. 39):
/// `c0 = u0`, `c1 = t_h/6 du0 + c0`, `c2 = t_h^2/30 ddu0 - c0 + 2 c1`.
pub fn initial_coefficients(value0: f64, rate0: f64, rate2_0: f64, horizon_s: f64) -> [f64; 3] {
    let c0 = value0;
    let c1 = horizon_s / 6.0 * rate0 + c0;
    let c2 = horizon_s * horizon_s / 30.0 * rate2_0 - c0 + 2.0 * c1;
    [c0, c1, c2]
}

/// `N_{j,0}(tau)` (eq. A3): 1 on `[u_j, u_{j+1})`; additionally 1 at
/// `tau = u_m` (the last knot) for the last non-empty span, so that a clamped
/// curve is defined at its end.
fn step_basis(knots: &[f64], j: usize, tau: f64) -> f64 {
    let (Some(&lo), Some(&hi), Some(&last)) = (knots.get(j), knots.get(j + 1), knots.last()) else {
        return 0.0;
    };
    let at_end = tau == last && lo < hi && hi == last;
    if (lo <= tau && tau < hi) || at_end {
        1.0
    } else {
        0.0
    }
}

/// `num / den * basis`, with the 0/0 convention: zero when `den == 0`.
fn term(num: f64, den: f64, basis: f64) -> f64 {
    if den == 0.0 {
        0.0
    } else {
        num / den * basis
    }
}

/// Whether knots `i ..= i + degree + 1` exist.
fn has_support(knots: &[f64], degree: usize, i: usize) -> bool {
    degree
        .checked_add(i)
        .and_then(|d| d.checked_add(1))
        .is_some_and(|end| end < knots.len())
}

/// B-spline basis `N_{i,p}(tau)` by the Cox-de Boor recursion (eq. A3-A4),
/// evaluated bottom-up in O(p^2).
///
/// Terms with a zero knot difference are 0 (0/0 = 0). At `tau` equal to the
/// last knot the last non-empty span counts as closed, so clamped curves are
/// defined at their end (e.g. `tau = 1`). Returns 0.0 when knot `i + p + 1`
/// does not exist. Knots are not validated here.
pub fn bspline_basis(knots: &[f64], degree: usize, i: usize, tau: f64) -> f64 {
    if !has_support(knots, degree, i) {
        return 0.0;
    }
    let mut n: Vec<f64> = (0..=degree)
        .map(|j| step_basis(knots, i + j, tau))
        .collect();
    for q in 1..=degree {
        for j in 0..=degree - q {
            let a = i + j;
            let left = term(tau - knots[a], knots[a + q] - knots[a], n[j]);
            let right = term(
                knots[a + q + 1] - tau,
                knots[a + q + 1] - knots[a + 1],
                n[j + 1],
            );
            n[j] = left + right;
        }
    }
    n[0]
}

/// `k`-th derivative `N^{(k)}_{i,p}(tau)` by the recursion of eq. A7,
/// evaluated bottom-up; same conventions as [`bspline_basis`]. Zero for
/// `k > p` and when knot `i + p + 1` does not exist.
pub fn bspline_basis_derivative(knots: &[f64], degree: usize, i: usize, k: usize, tau: f64) -> f64 {
    if k > degree || !has_support(knots, degree, i) {
        return 0.0;
    }
    let base = degree - k;
    let mut d: Vec<f64> = (0..=k)
        .map(|j| bspline_basis(knots, base, i + j, tau))
        .collect();
    for m in 1..=k {
        let q = base + m;
        for j in 0..=k - m {
            let a = i + j;
            let left = term(1.0, knots[a + q] - knots[a], d[j]);
            let right = term(1.0, knots[a + q + 1] - knots[a + 1], d[j + 1]);
            d[j] = q as f64 * (left - right);
        }
    }
    d[0]
}

/// Checks `n_control > degree`, `knots.len() == n_control + degree + 1`,
/// finite non-decreasing knots and a non-empty domain; returns the domain.
fn validate_knots(
    knots: &[f64],
    degree: usize,
    n_control: usize,
) -> Result<(f64, f64), BezierError> {
    if n_control <= degree {
        return Err(BezierError::TooFewControlPoints {
            degree,
            got: n_control,
        });
    }
    let expected = n_control + degree + 1;
    if knots.len() != expected {
        return Err(BezierError::KnotCount {
            expected,
            got: knots.len(),
        });
    }
    check_finite("knot", knots)?;
    if let Some(index) = knots.windows(2).position(|w| w[1] < w[0]) {
        return Err(BezierError::KnotsDecreasing { index: index + 1 });
    }
    let (lo, hi) = (knots[degree], knots[n_control]);
    if lo < hi {
        Ok((lo, hi))
    } else {
        Err(BezierError::EmptyDomain { lo, hi })
    }
}

/// Scalar NURBS value `P(tau) = sum_i w_i N_{i,p}(tau) C_i / sum_i w_i N_{i,p}(tau)`
/// (eq. A1-A2; the `C_i` printed inside `R_{i,p}` in A2 is a typo).
///
/// `tau` must lie in the domain `[u_p, u_{n+1}]`. With unit weights and
/// knots `[0; 7] + [1; 7]` this is the degree-6 Bézier curve.
pub fn nurbs_point(
    knots: &[f64],
    degree: usize,
    weights: &[f64],
    control: &[f64],
    tau: f64,
) -> Result<f64, BezierError> {
    let (lo, hi) = validate_knots(knots, degree, control.len())?;
    if weights.len() != control.len() {
        return Err(BezierError::LengthMismatch {
            what: "weights",
            expected: control.len(),
            got: weights.len(),
        });
    }
    check_finite("weight", weights)?;
    check_finite("control value", control)?;
    if !(lo <= tau && tau <= hi) {
        return Err(BezierError::ParameterOutOfRange { tau, lo, hi });
    }
    let (mut num, mut den) = (0.0, 0.0);
    for (i, (&w, &c)) in weights.iter().zip(control).enumerate() {
        let wn = w * bspline_basis(knots, degree, i, tau);
        num += wn * c;
        den += wn;
    }
    if den == 0.0 {
        return Err(BezierError::ZeroWeight { tau });
    }
    Ok(num / den)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_solves_spd_system() {
        let mut a = [[0.0; N_COEFFS]; N_COEFFS];
        for (i, row) in a.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = 1.0 / (1 + i + j) as f64 + if i == j { 1.0 } else { 0.0 };
            }
        }
        let x = [1.0, -2.0, 3.0, 0.5, -0.25, 4.0, 2.0];
        let b: [f64; N_COEFFS] = std::array::from_fn(|i| dot(&a[i], &x));
        let got = cholesky_solve(&cholesky(&a).expect("SPD"), &b);
        for (g, e) in got.iter().zip(&x) {
            assert!((g - e).abs() < 1e-12, "{got:?}");
        }
        assert!(cholesky(&[[0.0; N_COEFFS]; N_COEFFS]).is_none());
    }

    #[test]
    fn step_basis_closes_last_span_only() {
        let knots = [0.0, 0.0, 0.5, 1.0, 1.0];
        let at_one: Vec<f64> = (0..4).map(|j| step_basis(&knots, j, 1.0)).collect();
        assert_eq!(at_one, [0.0, 0.0, 1.0, 0.0]);
        assert_eq!(step_basis(&knots, 1, 0.5), 0.0);
        assert_eq!(step_basis(&knots, 2, 0.5), 1.0);
        assert_eq!(step_basis(&knots, 9, 0.5), 0.0);
    }

    #[test]
    fn ls_matrix_is_left_inverse_of_basis() {
        let fit = BezierFit::new(11).expect("fit");
        for i in 0..N_COEFFS {
            for j in 0..N_COEFFS {
                let s: f64 = fit
                    .ls
                    .iter()
                    .zip(&fit.basis)
                    .map(|(l, b)| l[i] * b[j])
                    .sum();
                let e = if i == j { 1.0 } else { 0.0 };
                assert!((s - e).abs() < 1e-10, "({i},{j}) = {s}");
            }
        }
    }
}

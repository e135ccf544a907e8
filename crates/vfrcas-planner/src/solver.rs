//! The gradient-based solver behind a small trait (the paper used MATLAB's `fminunc`, a
//! quasi-Newton method): BFGS with a backtracking Armijo line search, an iteration budget, a
//! tolerance and a time budget. It never allocates, and when it stops early the best point so
//! far is what the caller gets, with the reason.

use crate::trajectory::N_VARS;
use serde::Serialize;
use std::time::{Duration, Instant};

/// A function to minimise over the 12 design variables.
pub trait Objective {
    /// The value.
    fn cost(&self, x: &[f64; N_VARS]) -> f64;
    /// The value and its gradient.
    fn cost_grad(&self, x: &[f64; N_VARS], grad: &mut [f64; N_VARS]) -> f64;
}

impl Objective for crate::cost::Problem<'_> {
    fn cost(&self, x: &[f64; N_VARS]) -> f64 {
        crate::cost::Problem::cost(self, x)
    }
    fn cost_grad(&self, x: &[f64; N_VARS], grad: &mut [f64; N_VARS]) -> f64 {
        crate::cost::Problem::cost_grad(self, x, grad)
    }
}

/// The same objective with its gradient by central finite differences (24 more evaluations
/// per gradient): the stand-in for a solver without an analytic gradient, for the benchmark.
pub struct FiniteDifference<'a, O: Objective>(pub &'a O);

impl<O: Objective> Objective for FiniteDifference<'_, O> {
    fn cost(&self, x: &[f64; N_VARS]) -> f64 {
        self.0.cost(x)
    }
    fn cost_grad(&self, x: &[f64; N_VARS], grad: &mut [f64; N_VARS]) -> f64 {
        let mut y = *x;
        for k in 0..N_VARS {
            let h = 1e-6 * x[k].abs().max(1.0);
            y[k] = x[k] + h;
            let up = self.0.cost(&y);
            y[k] = x[k] - h;
            let down = self.0.cost(&y);
            y[k] = x[k];
            grad[k] = (up - down) / (2.0 * h);
        }
        self.0.cost(x)
    }
}

/// How a solve ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// The gradient or the relative improvement fell below the tolerance.
    Converged,
    /// The iteration budget ran out; the best point so far is returned.
    IterationLimit,
    /// The time budget ran out; the best point so far is returned.
    TimeLimit,
    /// No step along the search direction decreased the cost; the best point so far is returned.
    LineSearchFailed,
    /// The cost was not finite at the start.
    NotFinite,
}

/// What a solve did.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Report {
    /// How it ended.
    pub outcome: Outcome,
    /// Iterations.
    pub iterations: usize,
    /// Cost evaluations (with or without gradient).
    pub evaluations: usize,
    /// Cost at the start.
    pub initial_cost: f64,
    /// Cost at the end.
    pub cost: f64,
}

/// Budgets and tolerance of a solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    /// Iteration budget.
    pub max_iterations: usize,
    /// Time budget.
    pub time_budget: Duration,
    /// Stop when the relative cost improvement of an iteration is below this.
    pub tolerance: f64,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            max_iterations: 60,
            time_budget: Duration::from_millis(20),
            tolerance: 1e-9,
        }
    }
}

fn dot(a: &[f64; N_VARS], b: &[f64; N_VARS]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Sets `h` to the identity scaled so that the first step along `-h g` is one unit long in the
/// variables (m/s); returns the scale.
fn scaled_identity(h: &mut InverseHessian, g: &[f64; N_VARS]) -> f64 {
    let scale = 1.0 / dot(g, g).sqrt().max(1e-300);
    *h = [[0.0; N_VARS]; N_VARS];
    for (k, row) in h.iter_mut().enumerate() {
        row[k] = scale;
    }
    scale
}

/// Dense BFGS on the 12 variables (a quasi-Newton method like fminunc's), with an Armijo
/// backtracking line search and an inverse-Hessian approximation that can be carried from one
/// re-planning cycle to the next (consecutive problems are alike, so their curvature is too).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bfgs {
    /// The budgets and tolerance.
    pub settings: Settings,
}

/// An inverse-Hessian approximation, row-major.
pub type InverseHessian = [[f64; N_VARS]; N_VARS];

impl Bfgs {
    /// Minimises `f` from `x`; `h` is the inverse Hessian to start from (updated in place; an
    /// all-zero matrix means "none yet": the first step scales the identity).
    pub fn minimize(
        &self,
        f: &impl Objective,
        x: &mut [f64; N_VARS],
        h: &mut InverseHessian,
    ) -> Report {
        let cfg = &self.settings;
        let t0 = Instant::now();
        let mut g = [0.0; N_VARS];
        let mut fx = f.cost_grad(x, &mut g);
        let mut report = Report {
            outcome: Outcome::Converged,
            iterations: 0,
            evaluations: 1,
            initial_cost: fx,
            cost: fx,
        };
        if !fx.is_finite() || g.iter().any(|v| !v.is_finite()) {
            report.outcome = Outcome::NotFinite;
            return report;
        }
        let fresh = h.iter().all(|r| r.iter().all(|v| *v == 0.0))
            || h.iter().flatten().any(|v| !v.is_finite());
        if fresh {
            scaled_identity(h, &g);
        }
        let mut just_reset = fresh;
        for it in 0..cfg.max_iterations {
            report.iterations = it;
            if t0.elapsed() > cfg.time_budget {
                report.outcome = Outcome::TimeLimit;
                return report;
            }
            let mut d = [0.0; N_VARS];
            for (di, row) in d.iter_mut().zip(h.iter()) {
                *di = -dot(row, &g);
            }
            let mut slope = dot(&g, &d);
            if slope.is_nan() || slope >= 0.0 {
                let scale = scaled_identity(h, &g);
                d = g.map(|v| -v * scale);
                slope = dot(&g, &d);
            }
            let mut step = 1.0;
            let mut accepted = None;
            let mut gn = [0.0; N_VARS];
            let mut have_gradient = false;
            for trial in 0..30 {
                let mut xn = *x;
                for (xi, di) in xn.iter_mut().zip(&d) {
                    *xi += step * di;
                }
                let fn_ = if trial == 0 {
                    f.cost_grad(&xn, &mut gn)
                } else {
                    f.cost(&xn)
                };
                report.evaluations += 1;
                if fn_.is_finite() && fn_ <= fx + 1e-4 * step * slope {
                    have_gradient = trial == 0;
                    accepted = Some((xn, fn_));
                    break;
                }
                step *= 0.5;
            }
            let Some((xn, fn_)) = accepted else {
                if just_reset {
                    report.outcome = Outcome::LineSearchFailed;
                    return report;
                }
                // a stale carried curvature: start again from the scaled identity
                scaled_identity(h, &g);
                just_reset = true;
                continue;
            };
            just_reset = false;
            if !have_gradient {
                f.cost_grad(&xn, &mut gn);
                report.evaluations += 1;
            }
            let mut s = [0.0; N_VARS];
            let mut y = [0.0; N_VARS];
            for k in 0..N_VARS {
                s[k] = xn[k] - x[k];
                y[k] = gn[k] - g[k];
            }
            let sy = dot(&s, &y);
            if sy > 1e-12 * dot(&y, &y).sqrt() * dot(&s, &s).sqrt() {
                // H+ = (I - rho s y^T) H (I - rho y s^T) + rho s s^T
                let rho = 1.0 / sy;
                let mut hy = [0.0; N_VARS];
                for (hyi, row) in hy.iter_mut().zip(h.iter()) {
                    *hyi = dot(row, &y);
                }
                let yhy = dot(&y, &hy);
                for i in 0..N_VARS {
                    for j in 0..N_VARS {
                        h[i][j] +=
                            rho * ((1.0 + rho * yhy) * s[i] * s[j] - hy[i] * s[j] - s[i] * hy[j]);
                    }
                }
            }
            let improvement = (fx - fn_) / fx.abs().max(1e-300);
            *x = xn;
            g = gn;
            fx = fn_;
            report.cost = fx;
            report.iterations = it + 1;
            if improvement < cfg.tolerance {
                report.outcome = Outcome::Converged;
                return report;
            }
        }
        report.outcome = Outcome::IterationLimit;
        report
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A badly scaled convex quadratic plus a quartic: L-BFGS must find its minimum.
    struct Bowl;
    impl Objective for Bowl {
        fn cost(&self, x: &[f64; N_VARS]) -> f64 {
            x.iter()
                .enumerate()
                .map(|(k, v)| {
                    (k as f64 + 1.0).powi(3) * (v - k as f64).powi(2) + 0.1 * (v - k as f64).powi(4)
                })
                .sum()
        }
        fn cost_grad(&self, x: &[f64; N_VARS], g: &mut [f64; N_VARS]) -> f64 {
            for (k, v) in x.iter().enumerate() {
                let e = v - k as f64;
                g[k] = 2.0 * (k as f64 + 1.0).powi(3) * e + 0.4 * e.powi(3);
            }
            self.cost(x)
        }
    }

    #[test]
    fn finds_the_minimum_with_either_gradient() {
        for fd in [false, true] {
            let mut x = [50.0; N_VARS];
            let mut h = [[0.0; N_VARS]; N_VARS];
            let solver = Bfgs {
                settings: Settings {
                    max_iterations: 500,
                    time_budget: Duration::from_secs(10),
                    tolerance: 1e-15,
                },
            };
            let r = if fd {
                solver.minimize(&FiniteDifference(&Bowl), &mut x, &mut h)
            } else {
                solver.minimize(&Bowl, &mut x, &mut h)
            };
            assert!(r.cost < 1e-8, "{r:?}");
            for (k, v) in x.iter().enumerate() {
                assert!((v - k as f64).abs() < 1e-4, "{k}: {v}");
            }
        }
    }

    #[test]
    fn bfgs_finds_the_minimum_and_survives_a_stale_curvature() {
        let settings = Settings {
            max_iterations: 500,
            time_budget: Duration::from_secs(10),
            tolerance: 1e-15,
        };
        let mut h = [[0.0; N_VARS]; N_VARS];
        let mut x = [50.0; N_VARS];
        let first = Bfgs { settings }.minimize(&Bowl, &mut x, &mut h);
        assert!(first.cost < 1e-8, "{first:?}");
        // the curvature learnt at the minimum is carried to a nearby start
        let mut x2 = x.map(|v| v + 0.5);
        let warm = Bfgs { settings }.minimize(&Bowl, &mut x2, &mut h);
        assert!(warm.cost < 1e-8, "{warm:?}");
        // a curvature that points uphill is dropped, not trusted
        let mut bad = [[0.0; N_VARS]; N_VARS];
        for (k, row) in bad.iter_mut().enumerate() {
            row[k] = -1.0;
        }
        let mut x3 = [50.0; N_VARS];
        let r = Bfgs { settings }.minimize(&Bowl, &mut x3, &mut bad);
        assert!(r.cost < 1e-8, "{r:?}");
    }

    #[test]
    fn a_tiny_budget_returns_the_best_so_far() {
        let mut x = [50.0; N_VARS];
        let start = Bowl.cost(&x);
        let mut h = [[0.0; N_VARS]; N_VARS];
        let settings = Settings {
            max_iterations: 2,
            ..Default::default()
        };
        let r = Bfgs { settings }.minimize(&Bowl, &mut x, &mut h);
        assert_eq!(r.outcome, Outcome::IterationLimit);
        assert!(r.cost < start && (Bowl.cost(&x) - r.cost).abs() < 1e-9 * r.cost.max(1.0));
    }
}

//! The local trajectory in output space (Section 7.2): per axis, a 6th-order Bezier speed
//! profile over the horizon `t_h` (`t = tau t_h`), positions from the basis integrals, the first
//! three coefficients fixed by the initial speed, acceleration and jerk (eq. 39), the other four
//! per axis the 12 design variables.

use vfrcas_core::bezier::{
    bernstein, bernstein_d1, bernstein_d2, bernstein_integral, initial_coefficients, N_COEFFS,
};
use vfrcas_core::geometry::Vec3;

/// Number of design variables: coefficients `c_3 .. c_6` of each of the three axes.
pub const N_VARS: usize = 12;
/// Free coefficients per axis.
pub const FREE: usize = 4;

/// The sampled basis over the horizon, computed once for a horizon and a point count.
#[derive(Clone, Debug)]
pub struct Horizon {
    /// Horizon `t_h`, s.
    pub horizon_s: f64,
    /// Sample times `t_i = i t_h / n`, `i = 1..n`, s.
    pub t_s: Vec<f64>,
    b: Vec<[f64; N_COEFFS]>,
    d1: Vec<[f64; N_COEFFS]>,
    int: Vec<[f64; N_COEFFS]>,
    /// Least-squares map from samples (minus the fixed part) to the free coefficients, 4 x n.
    fit: Vec<[f64; FREE]>,
}

/// The trajectory's fixed part: the start position and the coefficients `c_0 .. c_2` of each axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Start {
    /// Position at `t = 0`, m.
    pub pos_m: Vec3,
    /// `c_0 .. c_2` per axis (x, y, z).
    pub fixed: [[f64; 3]; 3],
}

impl Start {
    /// Eq. 39 on each axis from the initial velocity, acceleration and jerk.
    pub fn new(
        pos_m: Vec3,
        vel_m_s: Vec3,
        acc_m_s2: Vec3,
        jerk_m_s3: Vec3,
        horizon_s: f64,
    ) -> Self {
        let (v, a, j) = (
            vel_m_s.to_array(),
            acc_m_s2.to_array(),
            jerk_m_s3.to_array(),
        );
        let fixed = [0, 1, 2].map(|k| initial_coefficients(v[k], a[k], j[k], horizon_s));
        Self { pos_m, fixed }
    }
}

/// Position, velocity and acceleration at one sample.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Point {
    /// Position, m.
    pub pos_m: Vec3,
    /// Velocity, m/s.
    pub vel_m_s: Vec3,
    /// Acceleration, m/s^2.
    pub acc_m_s2: Vec3,
}

impl Horizon {
    /// The basis for `n_points` samples over `horizon_s`.
    pub fn new(horizon_s: f64, n_points: usize) -> Self {
        let n = n_points.max(FREE + 3);
        let t_s: Vec<f64> = (1..=n).map(|i| i as f64 * horizon_s / n as f64).collect();
        let taus: Vec<f64> = (1..=n).map(|i| i as f64 / n as f64).collect();
        let b: Vec<_> = taus.iter().map(|&t| bernstein(t)).collect();
        let d1 = taus.iter().map(|&t| bernstein_d1(t)).collect();
        let int = taus.iter().map(|&t| bernstein_integral(t)).collect();
        // normal equations of the free part: M = Bf^T Bf (4 x 4), fit = M^-1 Bf^T
        let mut m = [[0.0; FREE]; FREE];
        for row in &b {
            for r in 0..FREE {
                for c in 0..FREE {
                    m[r][c] += row[3 + r] * row[3 + c];
                }
            }
        }
        let inv = invert4(m);
        let fit = b
            .iter()
            .map(|row| {
                let mut out = [0.0; FREE];
                for (r, o) in out.iter_mut().enumerate() {
                    *o = (0..FREE).map(|c| inv[r][c] * row[3 + c]).sum();
                }
                out
            })
            .collect();
        Self {
            horizon_s,
            t_s,
            b,
            d1,
            int,
            fit,
        }
    }

    /// Number of samples `n`.
    pub fn len(&self) -> usize {
        self.t_s.len()
    }

    /// Always false: a horizon has samples.
    pub fn is_empty(&self) -> bool {
        self.t_s.is_empty()
    }

    /// The seven coefficients of axis `axis` from the fixed part and the design vector.
    pub fn coeffs(start: &Start, x: &[f64; N_VARS], axis: usize) -> [f64; N_COEFFS] {
        let f = start.fixed[axis];
        let v = &x[FREE * axis..FREE * axis + FREE];
        [f[0], f[1], f[2], v[0], v[1], v[2], v[3]]
    }

    /// Sample `i`: positions from the basis integrals (eq. 21-22), speeds (eq. 17) and
    /// accelerations from the derivatives (eq. 19), per axis.
    pub fn point(&self, start: &Start, x: &[f64; N_VARS], i: usize) -> Point {
        let th = self.horizon_s;
        let mut p = [0.0; 3];
        let mut v = [0.0; 3];
        let mut a = [0.0; 3];
        let p0 = start.pos_m.to_array();
        for axis in 0..3 {
            let c = Self::coeffs(start, x, axis);
            let (mut pv, mut vv, mut av) = (0.0, 0.0, 0.0);
            for (j, cj) in c.iter().enumerate() {
                pv += cj * self.int[i][j];
                vv += cj * self.b[i][j];
                av += cj * self.d1[i][j];
            }
            p[axis] = p0[axis] + th * pv;
            v[axis] = vv;
            a[axis] = av / th;
        }
        Point {
            pos_m: Vec3::from_array(p),
            vel_m_s: Vec3::from_array(v),
            acc_m_s2: Vec3::from_array(a),
        }
    }

    /// The state at any time `t_s` in `[0, t_h]` (used to fly the plan between samples):
    /// position, velocity, acceleration and jerk (eq. 20).
    pub fn at(&self, start: &Start, x: &[f64; N_VARS], t_s: f64) -> (Point, Vec3) {
        let th = self.horizon_s;
        let tau = (t_s / th).clamp(0.0, 1.0);
        let (b, d1, d2, int) = (
            bernstein(tau),
            bernstein_d1(tau),
            bernstein_d2(tau),
            bernstein_integral(tau),
        );
        let p0 = start.pos_m.to_array();
        let (mut p, mut v, mut a, mut j) = ([0.0; 3], [0.0; 3], [0.0; 3], [0.0; 3]);
        for axis in 0..3 {
            let c = Self::coeffs(start, x, axis);
            for k in 0..N_COEFFS {
                p[axis] += c[k] * int[k];
                v[axis] += c[k] * b[k];
                a[axis] += c[k] * d1[k];
                j[axis] += c[k] * d2[k];
            }
            p[axis] = p0[axis] + th * p[axis];
            a[axis] /= th;
            j[axis] /= th * th;
        }
        (
            Point {
                pos_m: Vec3::from_array(p),
                vel_m_s: Vec3::from_array(v),
                acc_m_s2: Vec3::from_array(a),
            },
            Vec3::from_array(j),
        )
    }

    /// Chains per-sample gradients with respect to position, velocity and acceleration to the
    /// design variables: `dJ/dc_aj = sum_i t_h Bint_j(i) g_p + B_j(i) g_v + B'_j(i) / t_h g_a`.
    pub fn chain(&self, i: usize, g_pos: Vec3, g_vel: Vec3, g_acc: Vec3, grad: &mut [f64; N_VARS]) {
        let th = self.horizon_s;
        let (gp, gv, ga) = (g_pos.to_array(), g_vel.to_array(), g_acc.to_array());
        for axis in 0..3 {
            for k in 0..FREE {
                let j = 3 + k;
                grad[FREE * axis + k] += th * self.int[i][j] * gp[axis]
                    + self.b[i][j] * gv[axis]
                    + self.d1[i][j] / th * ga[axis];
            }
        }
    }

    /// The design vector whose speed profiles best fit velocity samples `vel[i]` (one per
    /// sample time), the first three coefficients fixed by `start` (least squares, computed
    /// with the matrix made once in [`Horizon::new`]).
    pub fn fit(&self, start: &Start, vel: &[Vec3]) -> [f64; N_VARS] {
        let mut x = [0.0; N_VARS];
        for axis in 0..3 {
            let f = start.fixed[axis];
            for (i, v) in vel.iter().enumerate().take(self.len()) {
                let y = v.to_array()[axis]
                    - (f[0] * self.b[i][0] + f[1] * self.b[i][1] + f[2] * self.b[i][2]);
                for k in 0..FREE {
                    x[FREE * axis + k] += self.fit[i][k] * y;
                }
            }
        }
        x
    }
}

/// Inverse of a symmetric positive-definite 4 x 4 matrix by Gauss-Jordan elimination.
fn invert4(m: [[f64; FREE]; FREE]) -> [[f64; FREE]; FREE] {
    let mut a = m;
    let mut inv = [[0.0; FREE]; FREE];
    for (i, row) in inv.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    for col in 0..FREE {
        let piv = (col..FREE)
            .max_by(|&r, &s| a[r][col].abs().total_cmp(&a[s][col].abs()))
            .unwrap_or(col);
        a.swap(col, piv);
        inv.swap(col, piv);
        let d = a[col][col];
        for k in 0..FREE {
            a[col][k] /= d;
            inv[col][k] /= d;
        }
        for r in 0..FREE {
            if r != col {
                let f = a[r][col];
                for k in 0..FREE {
                    a[r][k] -= f * a[col][k];
                    inv[r][k] -= f * inv[col][k];
                }
            }
        }
    }
    inv
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eq39_start_and_fit_round_trip() {
        let h = Horizon::new(20.0, 100);
        let start = Start::new(
            Vec3::new(0.0, 10.0, 1000.0),
            Vec3::new(30.0, 1.0, -0.5),
            Vec3::new(0.2, -0.1, 0.05),
            Vec3::new(0.01, 0.0, -0.02),
            20.0,
        );
        let x: [f64; N_VARS] = std::array::from_fn(|k| 25.0 + k as f64);
        // at t = 0 the trajectory has exactly the initial velocity, acceleration and jerk
        let (p0, j0) = h.at(&start, &x, 0.0);
        assert!((p0.vel_m_s - Vec3::new(30.0, 1.0, -0.5)).norm() < 1e-12);
        assert!((p0.acc_m_s2 - Vec3::new(0.2, -0.1, 0.05)).norm() < 1e-12);
        assert!((j0 - Vec3::new(0.01, 0.0, -0.02)).norm() < 1e-12);
        // sampling the velocity and fitting it back gives the same design vector
        let vel: Vec<Vec3> = (0..h.len())
            .map(|i| h.point(&start, &x, i).vel_m_s)
            .collect();
        let back = h.fit(&start, &vel);
        for k in 0..N_VARS {
            assert!(
                (back[k] - x[k]).abs() < 1e-8,
                "{k}: {} vs {}",
                back[k],
                x[k]
            );
        }
        // point() and at() agree at the sample times
        let (q, _) = h.at(&start, &x, h.t_s[37]);
        assert!((q.pos_m - h.point(&start, &x, 37).pos_m).norm() < 1e-9);
    }
}

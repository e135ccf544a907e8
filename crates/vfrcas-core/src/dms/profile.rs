//! Trajectory profiles of a manoeuvre (Section 5.3): the heading-rate signal integrated by
//! Euler's method (eq. 13), the speed profiles least-squares fitted by 6th-order Bezier curves
//! (eq. 15-18), and speeds, accelerations, jerks and positions from the basis, its derivatives
//! and its integrals as matrix products (eq. 19-26).

use super::manoeuvre::Plan;
use crate::bezier::{BezierError, BezierFit, N_COEFFS};
use crate::geometry::{heading_unit, Vec3};
use serde::Serialize;

/// The profiles of one manoeuvre, sampled every `T_s` from 0 to `T_m`.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct TrajectoryProfile {
    /// Sample times, s.
    pub t_s: Vec<f64>,
    /// The heading-rate signal (eq. 14), rad/s.
    pub heading_rate_rad_s: Vec<f64>,
    /// Heading from eq. 13, rad.
    pub heading_rad: Vec<f64>,
    /// Positions from eq. 13, m.
    pub euler_pos_m: Vec<[f64; 3]>,
    /// Speeds from eq. 13 (`u = V cos psi`, `v = V sin psi`, `w = 0`), m/s.
    pub euler_vel_m_s: Vec<[f64; 3]>,
    /// Bezier coefficients of the forward, lateral and vertical speed profiles (eq. 16, 18).
    pub coeffs: [[f64; N_COEFFS]; 3],
    /// Fitted speeds (eq. 17, 22-24), m/s.
    pub vel_m_s: Vec<[f64; 3]>,
    /// Accelerations from the basis derivatives (eq. 19), m/s^2.
    pub acc_m_s2: Vec<[f64; 3]>,
    /// Jerks from the second derivatives (eq. 20), m/s^3.
    pub jerk_m_s3: Vec<[f64; 3]>,
    /// Positions from the basis integrals (eq. 21-22), m.
    pub pos_m: Vec<[f64; 3]>,
    /// Root-mean-square difference between the fitted and the Euler speeds, m/s.
    pub speed_fit_rms_m_s: f64,
}

/// Makes trajectory profiles, keeping one least-squares matrix `B_ls` per sample count: for a
/// fixed `T_m / T_s` it is computed once (eq. 16).
#[derive(Clone, Debug, Default)]
pub struct ProfileGenerator {
    fits: Vec<BezierFit>,
}

impl ProfileGenerator {
    /// An empty generator.
    pub fn new() -> Self {
        Self::default()
    }

    fn fit_for(&mut self, n: usize) -> Result<&BezierFit, BezierError> {
        if let Some(i) = self.fits.iter().position(|f| f.n_points() == n) {
            return Ok(&self.fits[i]);
        }
        self.fits.push(BezierFit::new(n)?);
        Ok(self.fits.last().expect("just pushed"))
    }

    /// The profiles of `plan` flown from `start_pos_m` at heading `heading_rad`, sampled every
    /// `sample_time_s` over the plan's `T_m` (event segments at their planned durations).
    pub fn generate(
        &mut self,
        plan: &Plan,
        start_pos_m: Vec3,
        heading_rad: f64,
        sample_time_s: f64,
    ) -> Result<TrajectoryProfile, BezierError> {
        let signal = plan.heading_rate_signal(sample_time_s);
        let n = signal.len();
        let fit = self.fit_for(n)?;
        let ts = sample_time_s;
        let v = plan.speed_m_s;
        let mut p = TrajectoryProfile {
            coeffs: [[0.0; N_COEFFS]; 3],
            ..Default::default()
        };
        // eq. 13: x(k+1) = x(k) + T_s V cos psi(k), y likewise, psi(k+1) = psi(k) + T_s U(k)
        let (mut pos, mut psi) = (start_pos_m, heading_rad);
        for (k, &u) in signal.iter().enumerate() {
            p.t_s.push(k as f64 * ts);
            p.heading_rate_rad_s.push(u);
            p.heading_rad.push(psi);
            p.euler_pos_m.push(pos.to_array());
            let vel = heading_unit(psi) * v;
            p.euler_vel_m_s.push(vel.to_array());
            pos = pos + vel * ts;
            psi += ts * u;
        }
        let duration = (n - 1) as f64 * ts;
        let mut axes = [
            Vec::with_capacity(n),
            Vec::with_capacity(n),
            Vec::with_capacity(n),
        ];
        for (axis, samples) in axes.iter_mut().enumerate() {
            samples.extend(p.euler_vel_m_s.iter().map(|s| s[axis]));
        }
        let start = start_pos_m.to_array();
        let mut prof = Vec::with_capacity(3);
        for axis in 0..3 {
            // eq. 16 / 18: the vertical speed of a level manoeuvre is zero, so are its coefficients
            let c = if axis == 2 {
                [0.0; N_COEFFS]
            } else {
                fit.fit(&axes[axis])?
            };
            p.coeffs[axis] = c;
            prof.push(fit.profiles(&c, duration, start[axis]));
        }
        let row = |f: &dyn Fn(usize) -> Vec<f64>| -> Vec<[f64; 3]> {
            let (a, b, c) = (f(0), f(1), f(2));
            (0..n).map(|k| [a[k], b[k], c[k]]).collect()
        };
        p.vel_m_s = row(&|i| prof[i].value.clone());
        p.acc_m_s2 = row(&|i| prof[i].rate.clone());
        p.jerk_m_s3 = row(&|i| prof[i].rate2.clone());
        p.pos_m = row(&|i| prof[i].integral.clone());
        let sq: f64 = p
            .vel_m_s
            .iter()
            .zip(&p.euler_vel_m_s)
            .map(|(a, b)| (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2))
            .sum();
        p.speed_fit_rms_m_s = (sq / n as f64).sqrt();
        Ok(p)
    }
}

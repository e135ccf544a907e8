//! The planning problem as data (Section 7.3): the cost of eq. 41 over the horizon's samples,
//! with the Yukawa penalties of eq. 40 on the performance margins and on the obstacles' surface
//! distances, and its exact gradient (forward-mode differentiation per sample, chained linearly
//! to the Bezier coefficients).

use crate::dual::{Dual, Scalar};
use crate::trajectory::{Horizon, Start, N_VARS};
use serde::{Deserialize, Serialize};
use vfrcas_core::geometry::{wrap_pi, Vec3, G_M_S2};
use vfrcas_core::pointmass::PointMassParams;

/// The scaling factors of eq. 41; defaults are the paper's Section 8 values.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Weights {
    /// lambda_p, position error.
    pub position: f64,
    /// lambda_s, speed error.
    pub speed: f64,
    /// lambda_pc, performance constraints.
    pub performance: f64,
    /// lambda_ob, obstacles.
    pub obstacle: f64,
    /// lambda_t, final target.
    pub terminal: f64,
    /// lambda_h, final heading.
    pub heading: f64,
    /// lambda_f, final flight-path angle.
    pub flight_path: f64,
}

impl Default for Weights {
    fn default() -> Self {
        Self {
            position: 100.0,
            speed: 500.0,
            performance: 1.0,
            obstacle: 1.0,
            terminal: 1.0,
            heading: 10.0,
            flight_path: 1.0,
        }
    }
}

/// A Yukawa penalty `A e^(-alpha d) / d` (eq. 40), clamped at `d_min` as the paper says, and
/// continued below `d_min` along its tangent, so that inside the clamp its gradient still points
/// out (a flat clamp would leave the solver stranded inside an obstacle).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Yukawa {
    /// Scaling `A`.
    pub amplitude: f64,
    /// Decay rate `alpha` (per unit of `d`).
    pub decay: f64,
    /// Minimum margin `d_min`.
    pub min_margin: f64,
}

impl Yukawa {
    /// Penalty and its slope at margin `d`.
    pub fn eval(&self, d: f64) -> (f64, f64) {
        // beyond where the penalty is below 1e-9 it is left out (no exp evaluated)
        if self.decay > 0.0
            && d > self.min_margin
            && self.decay * d > (self.amplitude * 1e9).ln().max(1.0)
        {
            return (0.0, 0.0);
        }
        let at = |d: f64| {
            let e = self.amplitude * (-self.decay * d).exp();
            (e / d, -e * (self.decay * d + 1.0) / (d * d))
        };
        if d >= self.min_margin {
            at(d)
        } else {
            let (f, s) = at(self.min_margin);
            (f + s * (d - self.min_margin), s)
        }
    }

    fn apply<S: Scalar>(&self, d: S) -> S {
        let (f, s) = self.eval(d.value());
        d.through(f, s)
    }
}

/// The performance penalty default: margins in percent (eq. 40), A = 1e8, alpha = 1 per %,
/// d_min = 0.5 %: negligible beyond about 10 % of a limit, and above the tracking terms within 2 %.
pub const PERFORMANCE_PENALTY: Yukawa = Yukawa {
    amplitude: 1.0e8,
    decay: 1.0,
    min_margin: 0.5,
};
/// The obstacle penalty default: surface distance in metres, A = 1e9, alpha = 0.01 per m,
/// d_min = 1 m: it outweighs a 100 m tracking error within about 150 m of the surface, so the
/// avoidance starts early enough for a 60 deg bank limit.
pub const OBSTACLE_PENALTY: Yukawa = Yukawa {
    amplitude: 1.0e9,
    decay: 0.01,
    min_margin: 1.0,
};

/// A spherical obstacle: static (zero velocity) or moving in a straight line (Section 8).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Obstacle {
    /// Centre at the start of the horizon, m.
    pub center_m: Vec3,
    /// Velocity, m/s.
    pub vel_m_s: Vec3,
    /// Radius (the protection zone of an intruder), m.
    pub radius_m: f64,
}

/// What the flatness inverse gives at one sample, with the limits' margins.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SampleInputs {
    /// Speed, m/s.
    pub speed_m_s: f64,
    /// Flight-path angle, rad.
    pub flight_path_rad: f64,
    /// Heading, rad.
    pub heading_rad: f64,
    /// Bank, rad.
    pub bank_rad: f64,
    /// Load factor.
    pub load_factor: f64,
    /// Thrust, N.
    pub thrust_n: f64,
}

/// The problem of one re-planning cycle.
#[derive(Clone, Debug)]
pub struct Problem<'a> {
    /// The sampled basis.
    pub horizon: &'a Horizon,
    /// The fixed start (eq. 39).
    pub start: Start,
    /// Reference positions at the sample times, m.
    pub ref_pos: Vec<Vec3>,
    /// Reference velocities at the sample times, m/s.
    pub ref_vel: Vec<Vec3>,
    /// Obstacles, positions at the start of the horizon.
    pub obstacles: Vec<Obstacle>,
    /// Eq. 41 weights.
    pub weights: Weights,
    /// Eq. 40 penalty on performance margins (percent).
    pub performance: Yukawa,
    /// Penalty on obstacle surface distance (metres).
    pub obstacle: Yukawa,
    /// The aircraft.
    pub aircraft: &'a PointMassParams,
}

/// Eq. 32-38 on duals of velocity (partials 0-2) and acceleration (partials 3-5):
/// (V, gamma, chi, phi, n, T).
fn inverse<S: Scalar>(p: &PointMassParams, v: [S; 3], a: [S; 3]) -> [S; 6] {
    let (vx, vy, vz) = (v[0], v[1], v[2]);
    let h2 = vx.sq() + vy.sq() + 1e-6;
    let vh = Scalar::sqrt(h2);
    let speed = Scalar::sqrt(h2 + vz.sq());
    let vdot = (vx * a[0] + vy * a[1] + vz * a[2]) / speed;
    let gamma = Scalar::asin(vz / speed);
    let chi_dot = (vx * a[1] - vy * a[0]) / h2;
    let gamma_dot = (a[2] * speed - vz * vdot) / (speed * vh);
    let cos_g = vh / speed;
    let vert = cos_g * G_M_S2 + speed * gamma_dot;
    let horiz = vh * chi_dot;
    let bank = Scalar::atan2(horiz, vert);
    let n = Scalar::sqrt(vert.sq() + horiz.sq()) * (1.0 / G_M_S2);
    let q = speed.sq() * (0.5 * p.air_density_kg_m3 * p.wing_area_m2);
    let cl = n * (p.mass_kg * G_M_S2) / q;
    let drag = q * (cl.sq() * p.induced_drag_k + p.cd0);
    let thrust = drag + vdot * p.mass_kg + vz / speed * (p.mass_kg * G_M_S2);
    [speed, gamma, Scalar::atan2(vy, vx), bank, n, thrust]
}

/// Margin in percent of a bound (eq. 40): `100 (bound - x) / |bound|` for an upper bound,
/// `100 (x - bound) / |bound|` for a lower one; a bound at zero is measured against the range.
fn margin<S: Scalar>(x: S, bound: f64, upper: bool, range: f64) -> S {
    let scale = if bound.abs() > 1e-9 {
        bound.abs()
    } else {
        range.abs().max(1e-9)
    };
    let d = if upper {
        (x * -1.0) + bound
    } else {
        x + (-bound)
    };
    d * (100.0 / scale)
}

impl Problem<'_> {
    /// The inputs the inverse dynamics gives at every sample (no gradient), for the feasibility
    /// check and for reports.
    pub fn inputs(&self, x: &[f64; N_VARS]) -> Vec<SampleInputs> {
        self.sample_inputs(x).collect()
    }

    /// [`Problem::inputs`], one sample at a time (no allocation).
    fn sample_inputs<'b>(
        &'b self,
        x: &'b [f64; N_VARS],
    ) -> impl Iterator<Item = SampleInputs> + 'b {
        (0..self.horizon.len()).map(move |i| {
            let pt = self.horizon.point(&self.start, x, i);
            let (v, a) = (pt.vel_m_s.to_array(), pt.acc_m_s2.to_array());
            let r = inverse(self.aircraft, v.map(Dual::c), a.map(Dual::c));
            SampleInputs {
                speed_m_s: r[0].v,
                flight_path_rad: r[1].v,
                heading_rad: r[2].v,
                bank_rad: r[3].v,
                load_factor: r[4].v,
                thrust_n: r[5].v,
            }
        })
    }

    /// True when every sample's inputs and states are inside the aircraft's hard limits.
    pub fn feasible(&self, x: &[f64; N_VARS]) -> bool {
        let p = self.aircraft;
        self.sample_inputs(x).all(|s| {
            s.speed_m_s >= p.speed_min_m_s
                && s.speed_m_s <= p.speed_max_m_s
                && s.bank_rad.abs() <= p.bank_max_rad
                && s.load_factor >= p.load_factor_min
                && s.load_factor <= p.load_factor_max
                && s.thrust_n >= p.thrust_min_n
                && s.thrust_n <= p.thrust_max_n
                && s.flight_path_rad.abs() <= p.flight_path_max_rad
        })
    }

    /// The smallest surface distance to any obstacle over the samples, m (infinity without any).
    pub fn min_obstacle_distance_m(&self, x: &[f64; N_VARS]) -> f64 {
        let mut best = f64::INFINITY;
        for i in 0..self.horizon.len() {
            let p = self.horizon.point(&self.start, x, i).pos_m;
            for o in &self.obstacles {
                let c = o.center_m + o.vel_m_s * self.horizon.t_s[i];
                best = best.min((p - c).norm() - o.radius_m);
            }
        }
        best
    }

    /// The cost, eq. 41.
    pub fn cost(&self, x: &[f64; N_VARS]) -> f64 {
        self.eval(x, None, 1)
    }

    /// Eq. 41 on every `stride`-th sample only (and the last): cheap enough to rank the 27
    /// candidates of eq. 42.
    pub fn coarse_cost(&self, x: &[f64; N_VARS], stride: usize) -> f64 {
        self.eval(x, None, stride.max(1))
    }

    /// The cost and its gradient with respect to the 12 design variables.
    pub fn cost_grad(&self, x: &[f64; N_VARS], grad: &mut [f64; N_VARS]) -> f64 {
        *grad = [0.0; N_VARS];
        self.eval(x, Some(grad), 1)
    }

    fn eval(&self, x: &[f64; N_VARS], mut grad: Option<&mut [f64; N_VARS]>, stride: usize) -> f64 {
        let w = &self.weights;
        let n = self.horizon.len();
        let mut total = 0.0;
        for i in (0..n).filter(|i| (i + 1) % stride == 0 || i + 1 == n) {
            let pt = self.horizon.point(&self.start, x, i);
            // position and speed errors
            let ep = pt.pos_m - self.ref_pos[i];
            let ev = pt.vel_m_s - self.ref_vel[i];
            total += w.position * ep.dot(ep) + w.speed * ev.dot(ev);
            let mut g_pos = ep * (2.0 * w.position);
            let mut g_vel = ev * (2.0 * w.speed);
            let mut g_acc = Vec3::ZERO;
            // obstacles: surface distance
            for o in &self.obstacles {
                let c = o.center_m + o.vel_m_s * self.horizon.t_s[i];
                let r = pt.pos_m - c;
                let dist = r.norm().max(1e-9);
                let (f, s) = self.obstacle.eval(dist - o.radius_m);
                total += w.obstacle * f;
                g_pos = g_pos + r * (w.obstacle * s / dist);
            }
            // performance margins through the flatness inverse, and the final target
            let v = pt.vel_m_s.to_array();
            let a = pt.acc_m_s2.to_array();
            let last = (i + 1 == n).then_some(self.ref_vel[i]);
            if let Some(g) = grad.as_deref_mut() {
                let vd = [Dual::var(v[0], 0), Dual::var(v[1], 1), Dual::var(v[2], 2)];
                let ad = [Dual::var(a[0], 3), Dual::var(a[1], 4), Dual::var(a[2], 5)];
                let pc = self.penalties(vd, ad, last);
                total += pc.v;
                g_vel = g_vel + Vec3::new(pc.d[0], pc.d[1], pc.d[2]);
                g_acc = g_acc + Vec3::new(pc.d[3], pc.d[4], pc.d[5]);
                self.horizon.chain(i, g_pos, g_vel, g_acc, g);
            } else {
                total += self.penalties(v, a, last);
            }
        }
        total
    }

    /// The performance penalties (eq. 40) of one sample from its velocity and acceleration, and
    /// at the last sample the final-target term, in plain numbers or in duals.
    fn penalties<S: Scalar>(&self, v: [S; 3], a: [S; 3], last: Option<Vec3>) -> S {
        let (w, p) = (&self.weights, self.aircraft);
        let inv = inverse(p, v, a);
        let (speed, gamma, bank, load, thrust) = (inv[0], inv[1], inv[3], inv[4], inv[5]);
        let speed_range = p.speed_max_m_s - p.speed_min_m_s;
        let load_range = p.load_factor_max - p.load_factor_min;
        let thrust_range = p.thrust_max_n - p.thrust_min_n;
        let y = &self.performance;
        let mut pc = y.apply(margin(speed, p.speed_max_m_s, true, speed_range))
            + y.apply(margin(speed, p.speed_min_m_s, false, speed_range))
            + y.apply(margin(bank, p.bank_max_rad, true, 2.0 * p.bank_max_rad))
            + y.apply(margin(bank, -p.bank_max_rad, false, 2.0 * p.bank_max_rad))
            + y.apply(margin(load, p.load_factor_max, true, load_range))
            + y.apply(margin(load, p.load_factor_min, false, load_range))
            + y.apply(margin(thrust, p.thrust_max_n, true, thrust_range))
            + y.apply(margin(thrust, p.thrust_min_n, false, thrust_range))
            + y.apply(margin(
                gamma,
                p.flight_path_max_rad,
                true,
                2.0 * p.flight_path_max_rad,
            ))
            + y.apply(margin(
                gamma,
                -p.flight_path_max_rad,
                false,
                2.0 * p.flight_path_max_rad,
            ));
        pc = pc * w.performance;
        if let Some(ref_v) = last {
            let psi_d = ref_v.y.atan2(ref_v.x);
            let gamma_d = (ref_v.z / ref_v.norm().max(1e-9)).asin();
            let dpsi = inv[2] + (-psi_d);
            let dpsi = dpsi.through(wrap_pi(dpsi.value()), 1.0);
            let dg = gamma + (-gamma_d);
            pc = pc + (dpsi.sq() * w.heading + dg.sq() * w.flight_path) * w.terminal;
        }
        pc
    }
}

//! The aircraft model: the one that flies the shipped scenarios ([`crate::run`], at the
//! scenario's `dt_s`, 0.02 s by default) and the Monte Carlo evaluation (`vfrcas-eval`'s
//! engine, at 0.2 s). Guidance (missions, scripts, DMS commands, response delays) stays with
//! the callers; what they hand over each step is a heading reference `psi_ref`, a heading-rate
//! feed-forward `psi_dot_ff` and a target vertical speed `vz_target`.
//!
//! One step of length `dt` from the state `(pos, psi, V, vz, phi)`:
//!
//! 1. Heading hold (the autopilot), with `phi_use` the usable bank at `V`
//!    ([`AircraftLimits::usable_bank_rad`]: `max_bank_rad`, less where eq. 6 would put the turn
//!    stall speed above `V`):
//!    `psi_dot_des = clamp(psi_dot_ff + K wrap_pi(psi_ref - psi), +-g tan(phi_use) / V)`, `K =`
//!    [`HEADING_GAIN_1_S`].
//! 2. Bank command, the inverse of the coordinated turn (eq. 4):
//!    `phi_cmd = clamp(atan(V psi_dot_des / g), +-phi_use)`, held over the step.
//! 3. Bank response, a first-order lag with the time constant `tau = bank_time_constant_s` and
//!    the roll-rate limit `p_max = max_bank_rate_rad_s`: `tau phi' = phi_cmd - phi`, discretised
//!    exactly, `phi += clamp((phi_cmd - phi) (1 - exp(-dt / tau)), +-p_max dt)`. Without the
//!    limit this is the analytic response at any `dt`; while the limit holds over a whole step it
//!    is the analytic ramp `p_max dt`; in the one step where the limit lets go it moves the
//!    smaller of the two, less than the continuous rate-limited lag would (for a 1 rad step
//!    with the default limits, at most 8.1e-5 rad off at 0.02 s and 5.5e-3 rad at 0.2 s).
//! 4. Coordinated turn (eq. 4) at the new bank: `psi' = g tan(phi) / V` (0 below 0.1 m/s).
//! 5. Vertical speed slews to `vz_target` at [`VERTICAL_ACCEL_M_S2`]; speed `V` is the caller's
//!    (set, not flown).
//! 6. Position and heading, with the heading and vertical speed at mid-step:
//!    `pos += V dt (cos, sin)(psi + psi' dt / 2) + (0, 0, (vz + vz_new) / 2 dt)`,
//!    `psi += psi' dt` (continuous: not wrapped).

pub use vfrcas_core::aircraft::bank_step;
use vfrcas_core::aircraft::{bank_for_heading_rate_rad, AircraftLimits};
use vfrcas_core::geometry::{heading_unit, wrap_pi, Vec3, G_M_S2};

/// Gain of the heading-hold loop, 1/s: with the default bank time constant of 0.3 s the loop
/// is critically damped (`tau s^2 + s + K`, `zeta = 1 / (2 sqrt(K tau))`).
pub const HEADING_GAIN_1_S: f64 = 0.8;
/// Vertical acceleration used to change vertical speed (level-off, scripts), m/s^2.
pub const VERTICAL_ACCEL_M_S2: f64 = 2.0;

/// The flown state of one aircraft.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aircraft {
    /// Position, m (x north, y east, z up).
    pub pos: Vec3,
    /// Heading, rad (continuous; wrap it where a range is wanted).
    pub psi: f64,
    /// Speed, m/s.
    pub v: f64,
    /// Vertical speed, m/s.
    pub vz: f64,
    /// Bank angle, rad.
    pub phi: f64,
}

/// What one step commanded and flew, for the records.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Step {
    /// The bank commanded over the step, rad.
    pub phi_cmd: f64,
    /// The heading rate flown over the step, rad/s.
    pub psi_dot: f64,
}

impl Aircraft {
    /// Level, wings level, at `pos`, heading `psi`, speed `v`, vertical speed `vz`.
    pub fn new(pos: Vec3, psi: f64, v: f64, vz: f64) -> Self {
        Self {
            pos,
            psi,
            v,
            vz,
            phi: 0.0,
        }
    }

    /// Flies one step of `dt` towards the heading `psi_ref` with the feed-forward heading rate
    /// `rate_ff` and the vertical speed `vz_target` (the [module equations](self)).
    pub fn step(
        &mut self,
        limits: &AircraftLimits,
        psi_ref: f64,
        rate_ff: f64,
        vz_target: f64,
        dt: f64,
    ) -> Step {
        let v = self.v.max(0.1);
        let usable = limits.usable_bank_rad(v);
        let max_rate = G_M_S2 * usable.tan() / v;
        let rate_des =
            (rate_ff + HEADING_GAIN_1_S * wrap_pi(psi_ref - self.psi)).clamp(-max_rate, max_rate);
        let phi_cmd = bank_for_heading_rate_rad(v, rate_des).clamp(-usable, usable);
        self.phi = bank_step(self.phi, phi_cmd, limits, dt);
        let psi_dot = if self.v > 0.1 {
            G_M_S2 * self.phi.tan() / self.v
        } else {
            0.0
        };
        let mid = self.psi + 0.5 * psi_dot * dt;
        let dvz = (vz_target - self.vz).clamp(-VERTICAL_ACCEL_M_S2 * dt, VERTICAL_ACCEL_M_S2 * dt);
        let vz_mid = self.vz + 0.5 * dvz;
        self.vz += dvz;
        self.pos = self.pos + heading_unit(mid) * (self.v * dt) + Vec3::new(0.0, 0.0, vz_mid * dt);
        self.psi += psi_dot * dt;
        Step { phi_cmd, psi_dot }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The two steps the model is flown at: the scenarios' default and the evaluation's.
    const STEPS_S: [f64; 2] = [0.02, 0.2];

    /// Flies the bank lag from `phi0` towards a held `phi_cmd` for `t_end` at step `dt`;
    /// returns `(t, phi)` after every step.
    fn lag(phi0: f64, phi_cmd: f64, dt: f64, t_end: f64) -> Vec<(f64, f64)> {
        let lim = AircraftLimits::default();
        let mut phi = phi0;
        (1..=(t_end / dt).round() as usize)
            .map(|k| {
                phi = bank_step(phi, phi_cmd, &lim, dt);
                (k as f64 * dt, phi)
            })
            .collect()
    }

    /// Below the roll-rate limit (a 0.2 rad step: at most 0.2 / 0.3 = 0.67 rad/s) the bank
    /// follows the analytic first-order response `phi_cmd + (phi0 - phi_cmd) exp(-t / tau)` at
    /// both steps, so the two steps fly the same bank. (First-order Euler at 0.02 s, the
    /// scenarios' former bank, is off by up to 2.5e-3 rad here.)
    #[test]
    fn the_bank_is_the_analytic_first_order_response_at_both_steps() {
        let tau = AircraftLimits::default().bank_time_constant_s;
        for (phi0, phi_cmd) in [(0.0, 0.2), (0.35, 0.15), (-0.1, -0.3)] {
            for dt in STEPS_S {
                for (t, phi) in lag(phi0, phi_cmd, dt, 3.0) {
                    let want = phi_cmd + (phi0 - phi_cmd) * (-t / tau).exp();
                    assert!(
                        (phi - want).abs() < 1e-9,
                        "dt {dt} t {t}: {phi} against {want}"
                    );
                }
            }
        }
    }

    /// While the roll-rate limit holds over whole steps the bank is the analytic ramp at both
    /// steps; in the step where it lets go each step moves less than the continuous rate-limited
    /// lag would (the known limit of this discretisation: 8.1e-5 rad at 0.02 s, 5.5e-3 rad at
    /// 0.2 s, bounded here), and both then converge on the command.
    #[test]
    fn the_roll_rate_limit_is_the_analytic_ramp() {
        let lim = AircraftLimits::default();
        let (p, tau) = (lim.max_bank_rate_rad_s, lim.bank_time_constant_s);
        let phi_cmd = 1.0;
        // continuous: a ramp at p until the error is p tau, then exponential
        let t1 = (phi_cmd - p * tau) / p;
        let exact = |t: f64| {
            if t <= t1 {
                p * t
            } else {
                phi_cmd - p * tau * (-(t - t1) / tau).exp()
            }
        };
        for (dt, bound) in [(0.02, 1e-4), (0.2, 6e-3)] {
            let mut worst: f64 = 0.0;
            for (t, phi) in lag(0.0, phi_cmd, dt, 4.0) {
                if t <= 1.0 {
                    assert!((phi - p * t).abs() < 1e-9, "dt {dt} t {t}: {phi}");
                }
                worst = worst.max((phi - exact(t)).abs());
                if t >= 3.0 {
                    assert!((phi - phi_cmd).abs() < 1e-3, "dt {dt} t {t}: {phi}");
                }
            }
            assert!(worst < bound, "dt {dt}: {worst} from the continuous lag");
        }
    }

    /// A heading reference turning at `w` with the feed-forward `w`: the aircraft settles in the
    /// coordinated turn of eq. 4 at either step, bank `atan(V w / g)`, heading rate `w`,
    /// on the heading reference.
    #[test]
    fn a_steady_turn_is_the_coordinated_turn() {
        let lim = AircraftLimits::default();
        let (v, w) = (50.0, 0.15);
        for dt in STEPS_S {
            let mut ac = Aircraft::new(Vec3::ZERO, 0.0, v, 0.0);
            let mut last = None;
            for k in 0..(120.0 / dt).round() as usize {
                last = Some(ac.step(&lim, w * k as f64 * dt, w, 0.0, dt));
            }
            let s = last.expect("stepped");
            let t = (120.0 / dt).round() * dt;
            assert!((s.psi_dot - w).abs() < 1e-9, "dt {dt}: {}", s.psi_dot);
            assert!((ac.phi - (v * w / G_M_S2).atan()).abs() < 1e-9, "dt {dt}");
            assert!(
                (ac.psi - w * t).abs() < 1e-9,
                "dt {dt}: lags by {}",
                w * t - ac.psi
            );
            assert_eq!(ac.pos.z, 0.0);
        }
    }

    /// The closed loop of the scenarios flies this model and has no aircraft dynamics of its
    /// own (the evaluation's engine is held to the same by its own test).
    #[test]
    fn the_scenarios_have_no_flight_model_of_their_own() {
        let run = include_str!("run.rs");
        assert!(run.contains("b.ac.step("));
        for own in [
            "bank_time_constant_s",
            "max_bank_rate_rad_s",
            "G_M_S2",
            ".tan()",
        ] {
            assert!(!run.contains(own), "run.rs uses {own}");
        }
    }
}

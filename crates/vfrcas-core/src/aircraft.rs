//! Aircraft performance for the geometric manoeuvres: the coordinated turn (eq. 1-6) and the
//! limits the decision-making system respects.

use crate::geometry::G_M_S2;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Turn radius of a coordinated level turn, `R = V^2 / (g tan(phi))` (eq. 3).
pub fn turn_radius_m(speed_m_s: f64, bank_rad: f64) -> f64 {
    speed_m_s * speed_m_s / (G_M_S2 * bank_rad.tan())
}

/// Heading rate of a coordinated level turn, `psi_dot = g tan(phi) / V` (eq. 4 at any bank).
pub fn heading_rate_rad_s(speed_m_s: f64, bank_rad: f64) -> f64 {
    G_M_S2 * bank_rad.tan() / speed_m_s
}

/// Maximum heading rate at a speed, `psi_dot_max = g tan(phi_max) / V` (eq. 4).
pub fn max_heading_rate_rad_s(speed_m_s: f64, max_bank_rad: f64) -> f64 {
    heading_rate_rad_s(speed_m_s, max_bank_rad)
}

/// Bank angle that gives a heading rate in a coordinated turn: `phi = atan(V psi_dot / g)`,
/// the inverse of eq. 4.
pub fn bank_for_heading_rate_rad(speed_m_s: f64, heading_rate_rad_s: f64) -> f64 {
    (speed_m_s * heading_rate_rad_s / G_M_S2).atan()
}

/// Normal load factor in a coordinated level turn, `n = L / (m g) = 1 / cos(phi)` (eq. 2, 5).
pub fn load_factor(bank_rad: f64) -> f64 {
    1.0 / bank_rad.cos()
}

/// Stall speed in a turn, `V_stall(turn) = V_stall sqrt(n) = V_stall / sqrt(cos(phi))` (eq. 6).
pub fn turn_stall_speed_m_s(level_stall_speed_m_s: f64, bank_rad: f64) -> f64 {
    level_stall_speed_m_s / bank_rad.cos().sqrt()
}

/// The bank after `dt` of the rate-limited first-order lag towards `phi_cmd`, rad: the exact
/// first-order response `phi_cmd + (phi - phi_cmd) exp(-dt / tau)` (`tau =
/// bank_time_constant_s`), moved by at most `max_bank_rate_rad_s dt`. The roll response of the
/// simulator's aircraft (`vfrcas_sim::flight`) and of the delayed follower's model in the
/// guidance (dms/guidance.rs).
pub fn bank_step(phi: f64, phi_cmd: f64, limits: &AircraftLimits, dt: f64) -> f64 {
    BankLag::new(limits, dt).step(phi, phi_cmd)
}

/// [`bank_step`] for one step length, its exponential computed once: a loop of many equal
/// steps calls [`BankLag::step`].
#[derive(Clone, Copy, Debug)]
pub struct BankLag {
    /// `1 - exp(-dt / tau)`.
    gain: f64,
    /// `max_bank_rate_rad_s dt`, rad.
    max_step_rad: f64,
}

impl BankLag {
    /// The lag of `limits` over steps of `dt` s.
    pub fn new(limits: &AircraftLimits, dt: f64) -> Self {
        Self {
            gain: 1.0 - (-dt / limits.bank_time_constant_s).exp(),
            max_step_rad: limits.max_bank_rate_rad_s * dt,
        }
    }

    /// The bank one step after `phi` towards `phi_cmd`, rad.
    pub fn step(self, phi: f64, phi_cmd: f64) -> f64 {
        let target = phi + (phi_cmd - phi) * self.gain;
        phi + (target - phi).clamp(-self.max_step_rad, self.max_step_rad)
    }
}

/// The default level-flight stall speed, m/s: a small fixed-wing UAS (the paper's class). A
/// glider stalls at about 16-18 m/s, a Cessna 172 at about 24; set the aircraft's own. Below
/// it no coordinated turn is planned (a `manoeuvre_error` says so) instead of a turn of
/// centimetres at a taxiing speed.
pub const DEFAULT_STALL_SPEED_M_S: f64 = 12.0;

/// The performance limits of an aircraft flying the geometric manoeuvres.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AircraftLimits {
    /// Maximum bank angle, rad (the paper: pi/3).
    pub max_bank_rad: f64,
    /// Maximum roll rate, rad/s, used by the simulator's bank dynamics.
    pub max_bank_rate_rad_s: f64,
    /// First-order time constant of the bank response to a command, s.
    pub bank_time_constant_s: f64,
    /// Level-flight stall speed, m/s; a turn is refused when eq. 6 puts it above the speed.
    pub stall_speed_m_s: f64,
}

impl Default for AircraftLimits {
    fn default() -> Self {
        Self {
            max_bank_rad: PI / 3.0,
            max_bank_rate_rad_s: 0.7,
            bank_time_constant_s: 0.3,
            stall_speed_m_s: DEFAULT_STALL_SPEED_M_S,
        }
    }
}

impl AircraftLimits {
    /// The largest bank at which the turn stall speed (eq. 6) stays below `speed_m_s`, capped by
    /// `max_bank_rad`.
    pub fn usable_bank_rad(&self, speed_m_s: f64) -> f64 {
        if self.stall_speed_m_s <= 0.0 || speed_m_s <= self.stall_speed_m_s {
            return if self.stall_speed_m_s <= 0.0 {
                self.max_bank_rad
            } else {
                0.0
            };
        }
        // V_stall / sqrt(cos phi) <= V  <=>  cos phi >= (V_stall / V)^2
        let r = self.stall_speed_m_s / speed_m_s;
        (r * r).acos().min(self.max_bank_rad)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    // X-Val: the paper, Section 6.1: V = 75 m/s, phi_max = pi/3 gives 0.2263 rad/s and R = 331 m.
    #[test]
    fn section_6_1_turn() {
        let rate = max_heading_rate_rad_s(75.0, PI / 3.0);
        assert!((rate - 0.2263).abs() < 5e-5, "{rate}");
        assert!((turn_radius_m(75.0, PI / 3.0) - 331.4).abs() < 0.1);
        assert!((75.0 / rate - turn_radius_m(75.0, PI / 3.0)).abs() < 1e-9);
    }

    #[test]
    fn load_factor_and_stall() {
        assert!((load_factor(PI / 3.0) - 2.0).abs() < 1e-12);
        assert!((turn_stall_speed_m_s(20.0, PI / 3.0) - 20.0 * 2f64.sqrt()).abs() < 1e-9);
        let lim = AircraftLimits {
            stall_speed_m_s: 20.0,
            ..Default::default()
        };
        // at 25 m/s the turn stall speed reaches 25 m/s at cos(phi) = 0.64
        let b = lim.usable_bank_rad(25.0);
        assert!((turn_stall_speed_m_s(20.0, b) - 25.0).abs() < 1e-9);
        assert_eq!(lim.usable_bank_rad(15.0), 0.0);
        let inv = bank_for_heading_rate_rad(60.0, heading_rate_rad_s(60.0, 0.4));
        assert!((inv - 0.4).abs() < 1e-12);
    }
}

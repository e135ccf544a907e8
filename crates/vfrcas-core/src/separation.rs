//! Separation metrics used to judge an encounter: near mid-air collision (NMAC) and loss of
//! well clear (DO-365).

use crate::geometry::{FT_M, NM_M};
use crate::traffic::AircraftState;
use serde::{Deserialize, Serialize};

/// The NMAC volume: closer than 500 ft horizontally and 100 ft vertically at the same time.
pub const NMAC_HORIZONTAL_M: f64 = 500.0 * FT_M;
/// Vertical half-height of the NMAC volume, m.
pub const NMAC_VERTICAL_M: f64 = 100.0 * FT_M;

/// True inside the NMAC volume.
pub fn is_nmac(horizontal_m: f64, vertical_m: f64) -> bool {
    horizontal_m < NMAC_HORIZONTAL_M && vertical_m.abs() < NMAC_VERTICAL_M
}

/// Well-clear thresholds (DO-365 defaults; a small-UAS variant sets smaller ones).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WellClear {
    /// Horizontal distance threshold DMOD, and the HMD limit, m (0.66 NM).
    pub horizontal_m: f64,
    /// Modified tau threshold, s (35).
    pub tau_mod_s: f64,
    /// Vertical threshold, m (450 ft).
    pub vertical_m: f64,
}

impl Default for WellClear {
    fn default() -> Self {
        Self {
            horizontal_m: 0.66 * NM_M,
            tau_mod_s: 35.0,
            vertical_m: 450.0 * FT_M,
        }
    }
}

impl WellClear {
    /// True when the pair has lost well clear: vertically within `vertical_m`, and either
    /// horizontally within DMOD, or converging with a modified tau
    /// `tau_mod = (DMOD^2 - r^2) / (r r_dot)` at most `tau_mod_s` and a predicted horizontal miss
    /// distance under DMOD.
    pub fn lost(&self, a: &AircraftState, b: &AircraftState) -> bool {
        let dp = b.pos_m - a.pos_m;
        let dv = b.vel_m_s - a.vel_m_s;
        if dp.z.abs() >= self.vertical_m {
            return false;
        }
        let r = dp.horizontal_norm();
        let dmod = self.horizontal_m;
        if r < dmod {
            return true;
        }
        let r_dot_r = dp.x * dv.x + dp.y * dv.y; // r * r_dot
        if r_dot_r >= 0.0 {
            return false;
        }
        let tau_mod = (dmod * dmod - r * r) / r_dot_r;
        let dv2 = dv.x * dv.x + dv.y * dv.y;
        let t_cpa = -r_dot_r / dv2;
        let hmd = (dp + dv * t_cpa).horizontal_norm();
        tau_mod <= self.tau_mod_s && hmd < dmod
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nmac_volume() {
        assert!(is_nmac(150.0, 30.0));
        assert!(!is_nmac(153.0, 0.0));
        assert!(!is_nmac(0.0, 31.0));
    }

    #[test]
    fn well_clear_by_hand() {
        let wc = WellClear::default();
        let a = AircraftState::new([0.0, 0.0, 0.0], [50.0, 0.0, 0.0]);
        // 2000 m ahead head-on at 100 m/s closure: tau_mod = (1222.3^2 - 2000^2) / (2000 * -100) = 12.5 s
        let b = AircraftState::new([2000.0, 0.0, 0.0], [-50.0, 0.0, 0.0]);
        assert!(wc.lost(&a, &b));
        // the same 140 m higher (over 450 ft = 137 m): well clear
        let c = AircraftState::new([2000.0, 0.0, 140.0], [-50.0, 0.0, 0.0]);
        assert!(!wc.lost(&a, &c));
        // 6 km away at 100 m/s: tau_mod = (1222.3^2 - 6000^2) / (-600000) = 57.5 s > 35
        let d = AircraftState::new([6000.0, 0.0, 0.0], [-50.0, 0.0, 0.0]);
        assert!(!wc.lost(&a, &d));
        // passing 1.5 km abeam: HMD above DMOD
        let e = AircraftState::new([1000.0, 1500.0, 0.0], [-50.0, 0.0, 0.0]);
        assert!(!wc.lost(&a, &e));
    }
}

//! Layer 1, collision detection (Section 4.1): the separation alert flags AF1 and AF2 and the
//! collision flag CF.

use crate::geometry::{FT_M, NM_M};
use crate::traffic::Relative;
use serde::{Deserialize, Serialize};

/// An alert volume: a slant range and a relative altitude, both limits inclusive.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AlertVolume {
    /// Range limit `R_1` or `R_2`, m.
    pub range_m: f64,
    /// Relative-altitude limit `L_1` or `L_2` (either side), m.
    pub relative_altitude_m: f64,
}

impl AlertVolume {
    /// True when the intruder is inside the volume.
    pub fn contains(&self, rel: &Relative) -> bool {
        rel.range_m <= self.range_m && rel.relative_altitude_m.abs() <= self.relative_altitude_m
    }
}

/// The range / relative-altitude settings of the commercial PCAS the paper builds on (XRX):
/// ranges of 6, 3 and 1.5 NM and relative altitudes of 2500, 1500 and 500 ft. A preset takes
/// one setting for AF1 and the next narrower one for AF2; the narrowest preset halves both for
/// AF2 (0.75 NM, 250 ft), since the PCAS has no narrower setting.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum PcasPreset {
    /// AF1 6 NM / 2500 ft, AF2 3 NM / 1500 ft.
    #[serde(rename = "pcas-6nm")]
    Wide,
    /// AF1 3 NM / 1500 ft, AF2 1.5 NM / 500 ft (the default).
    #[default]
    #[serde(rename = "pcas-3nm")]
    Standard,
    /// AF1 1.5 NM / 500 ft, AF2 0.75 NM / 250 ft.
    #[serde(rename = "pcas-1.5nm")]
    Narrow,
}

impl PcasPreset {
    /// The (AF1, AF2) alert volumes of the preset.
    pub fn volumes(self) -> (AlertVolume, AlertVolume) {
        let v = |nm: f64, ft: f64| AlertVolume {
            range_m: nm * NM_M,
            relative_altitude_m: ft * FT_M,
        };
        match self {
            PcasPreset::Wide => (v(6.0, 2500.0), v(3.0, 1500.0)),
            PcasPreset::Standard => (v(3.0, 1500.0), v(1.5, 500.0)),
            PcasPreset::Narrow => (v(1.5, 500.0), v(0.75, 250.0)),
        }
    }
}

/// Settings of the detection layer.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DetectionConfig {
    /// The PCAS preset that gives AF1 and AF2 unless `af1` / `af2` are set.
    pub preset: PcasPreset,
    /// AF1 volume, overriding the preset's.
    pub af1: Option<AlertVolume>,
    /// AF2 volume, overriding the preset's.
    pub af2: Option<AlertVolume>,
    /// CF: the true bearing counts as constant while its rate is at most this, rad/s.
    pub bearing_rate_tolerance_rad_s: f64,
    /// CF confirmation: the predicted horizontal miss distance at the CPA is below this, m.
    pub cf_miss_distance_m: f64,
    /// CF confirmation: the predicted vertical separation at the CPA is below this, m.
    pub cf_vertical_miss_m: f64,
    /// CF confirmation: the CPA is at most this far ahead, s.
    pub cf_horizon_s: f64,
}

impl Default for DetectionConfig {
    fn default() -> Self {
        Self {
            preset: PcasPreset::Standard,
            af1: None,
            af2: None,
            bearing_rate_tolerance_rad_s: 0.02,
            cf_miss_distance_m: 500.0,
            cf_vertical_miss_m: 500.0 * FT_M,
            cf_horizon_s: 120.0,
        }
    }
}

impl DetectionConfig {
    /// The AF1 volume in force.
    pub fn af1_volume(&self) -> AlertVolume {
        self.af1.unwrap_or_else(|| self.preset.volumes().0)
    }

    /// The AF2 volume in force.
    pub fn af2_volume(&self) -> AlertVolume {
        self.af2.unwrap_or_else(|| self.preset.volumes().1)
    }
}

/// The flags of layer 1 for one intruder.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Detection {
    /// Separation alert 1: inside `(R_1, L_1)`.
    pub af1: bool,
    /// Separation alert 2: inside `(R_2, L_2)`.
    pub af2: bool,
    /// Collision flag: constant bearing while closing, confirmed by the predicted CPA.
    pub cf: bool,
}

impl Detection {
    /// True when any flag is set.
    pub fn any(&self) -> bool {
        self.af1 || self.af2 || self.cf
    }

    /// Flag level for prioritising: CF 3, AF2 2, AF1 1, none 0 (Section 4.1).
    pub fn level(&self) -> u8 {
        if self.cf {
            3
        } else if self.af2 {
            2
        } else if self.af1 {
            1
        } else {
            0
        }
    }
}

/// Runs layer 1 on one intruder.
///
/// CF is the paper's constant-bearing test: closing (`closure > 0`) and `|d(bearing)/dt| <=`
/// the tolerance. A constant bearing alone also holds for an intruder that is closing but will
/// pass far away at a long range, so CF is confirmed by the predicted CPA: horizontal miss below
/// `cf_miss_distance_m`, vertical separation there below `cf_vertical_miss_m`, and the CPA no
/// more than `cf_horizon_s` ahead. At a zero range (a collision now) CF is set.
pub fn detect(rel: &Relative, cfg: &DetectionConfig) -> Detection {
    let af1 = cfg.af1_volume().contains(rel);
    let af2 = cfg.af2_volume().contains(rel);
    let cf = if rel.range_m <= 1e-9 {
        true
    } else {
        rel.closure_rate_m_s > 0.0
            && rel.bearing_rate_rad_s.abs() <= cfg.bearing_rate_tolerance_rad_s
            && rel.hmd_m < cfg.cf_miss_distance_m
            && rel.dz_cpa_m.abs() < cfg.cf_vertical_miss_m
            && rel.t_cpa_s <= cfg.cf_horizon_s
    };
    Detection { af1, af2, cf }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::traffic::AircraftState;

    fn rel(int_pos: [f64; 3], int_vel: [f64; 3]) -> Relative {
        Relative::new(
            &AircraftState::new([0.0, 0.0, 1000.0], [50.0, 0.0, 0.0]),
            &AircraftState::new(int_pos, int_vel),
        )
    }

    #[test]
    fn preset_volumes() {
        let (a1, a2) = PcasPreset::Wide.volumes();
        assert_eq!(a1.range_m, 6.0 * 1852.0);
        assert!((a2.relative_altitude_m - 457.2).abs() < 1e-9);
    }

    #[test]
    fn flags_by_volume_and_bearing() {
        let cfg = DetectionConfig::default();
        // 4 km ahead, head-on: AF1 (3 NM = 5556 m) but not AF2 (2778 m), CF set.
        let d = detect(&rel([4000.0, 0.0, 1000.0], [-50.0, 0.0, 0.0]), &cfg);
        assert_eq!(
            d,
            Detection {
                af1: true,
                af2: false,
                cf: true
            }
        );
        // Same place, 300 m above: AF1 (457 m) yes, CF no (vertical miss 300 > 152 m).
        let d = detect(&rel([4000.0, 0.0, 1300.0], [-50.0, 0.0, 0.0]), &cfg);
        assert_eq!(
            d,
            Detection {
                af1: true,
                af2: false,
                cf: false
            }
        );
        // Closing but passing 1 km abeam: no CF.
        let d = detect(&rel([2000.0, 1000.0, 1000.0], [-50.0, 0.0, 0.0]), &cfg);
        assert!(d.af2 && !d.cf);
        // Opening: no CF.
        let d = detect(&rel([2000.0, 0.0, 1000.0], [80.0, 0.0, 0.0]), &cfg);
        assert!(!d.cf);
        assert_eq!(d.level(), 2);
    }
}

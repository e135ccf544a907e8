//! The protection volume a resolution keeps, chosen by name (`well_clear` in the configuration),
//! and the settings of the verification that checks every plan against it.

use crate::geometry::FT_M;
use crate::separation::{NMAC_HORIZONTAL_M, NMAC_VERTICAL_M};
use serde::{Deserialize, Serialize};

/// The named well-clear definitions.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WellClearDefinition {
    /// The small-UAS well clear (ASTM F3442 / the RTCA SC-228 proposal): 2000 ft horizontally,
    /// 250 ft vertically, no time threshold. The default.
    #[default]
    SmallUas,
    /// DO-365's well clear: 4000 ft (0.66 NM) horizontally, 450 ft vertically. Its 35 s
    /// modified-tau threshold is kept as the alerting time: a resolution is due when the
    /// 4000 ft volume would be lost within 35 s more than the time needed to act.
    Do365,
    /// The paper's clearance (Section 5): `manoeuvre.clearance_m` (500 m) horizontally and
    /// 500 ft vertically, the volume of the multi-intruder check.
    Paper,
}

impl WellClearDefinition {
    /// The name used in the configuration and the output.
    pub fn name(self) -> &'static str {
        match self {
            WellClearDefinition::SmallUas => "small_uas",
            WellClearDefinition::Do365 => "do365",
            WellClearDefinition::Paper => "paper",
        }
    }

    /// The volume, with `paper_clearance_m` the paper's clearance `d_c`.
    pub fn volume(self, paper_clearance_m: f64) -> Volume {
        match self {
            WellClearDefinition::SmallUas => Volume {
                horizontal_m: 2000.0 * FT_M,
                vertical_m: 250.0 * FT_M,
            },
            WellClearDefinition::Do365 => Volume {
                horizontal_m: 4000.0 * FT_M,
                vertical_m: 450.0 * FT_M,
            },
            WellClearDefinition::Paper => Volume {
                horizontal_m: paper_clearance_m,
                vertical_m: 500.0 * FT_M,
            },
        }
    }

    /// The extra alerting time of the definition, s (DO-365's modified tau; 0 for the others).
    pub fn alerting_time_s(self) -> f64 {
        match self {
            WellClearDefinition::Do365 => 35.0,
            WellClearDefinition::SmallUas | WellClearDefinition::Paper => 0.0,
        }
    }
}

/// A cylinder around the intruder: lost when the horizontal distance is below `horizontal_m`
/// while the vertical one is below `vertical_m`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Volume {
    /// Horizontal radius, m.
    pub horizontal_m: f64,
    /// Vertical half-height, m.
    pub vertical_m: f64,
}

impl Volume {
    /// The NMAC volume (500 ft, 100 ft) grown by `margin_m` horizontally and half of it
    /// vertically: what the stand-on aircraft's last resort keeps.
    pub fn nmac_with_margin(margin_m: f64) -> Volume {
        Volume {
            horizontal_m: NMAC_HORIZONTAL_M + margin_m,
            vertical_m: NMAC_VERTICAL_M + 0.5 * margin_m,
        }
    }
}

/// What the stand-on aircraft's last resort keeps: it holds while one of its manoeuvres,
/// started after its response delay and the slack, still keeps this volume, and acts at the
/// last cycle where that is true.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LastResortKeeps {
    /// The protection volume (`well_clear`): the stand-on aircraft acts at the last point where
    /// it can still stay well clear alone. The default.
    #[default]
    WellClear,
    /// The NMAC volume grown by `last_resort_margin_m`: the stand-on aircraft holds longer and
    /// acts only to avoid a near collision, accepting the loss of well clear.
    Nmac,
}

impl LastResortKeeps {
    /// The volume kept, with `protection` the protection volume of `well_clear`.
    pub fn volume(self, protection: Volume, margin_m: f64) -> Volume {
        match self {
            LastResortKeeps::WellClear => protection,
            LastResortKeeps::Nmac => Volume::nmac_with_margin(margin_m),
        }
    }
}

/// Settings of the verified resolution (`dms/verify.rs`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ResolutionConfig {
    /// Verification on: every cycle the path flown is checked against every intruder, and a
    /// resolution sized by verification replaces it when the volume would be lost.
    pub enabled: bool,
    /// The plans aim this far outside the volume, as a fraction of its horizontal radius, so
    /// that a plan sized for the volume keeps it under small errors.
    pub clearance_margin: f64,
    /// Growth of the uncertainty of an intruder's straight projection, m per second ahead (its
    /// speed and heading errors): the volume must be kept with this buffer added.
    pub uncertainty_growth_m_s: f64,
    /// The buffer stops growing here, m.
    pub uncertainty_cap_m: f64,
    /// The heading error of an intruder's projection, rad: a fast intruder's buffer grows at
    /// its speed times the sine of this when that is more than `uncertainty_growth_m_s`
    /// (3 degrees: a 120 m/s intruder drifts 6.3 m/s).
    pub heading_error_rad: f64,
    /// Growth of the uncertainty of an intruder's vertical projection, m per second ahead: the
    /// vertical half-height of the volume grows by this (to `vertical_uncertainty_cap_m`), so
    /// that a vertical separation predicted from a small vertical rate is not relied on. An
    /// intruder that levels off or reverses a 2 m/s climb is 60 m from its projection after
    /// 30 s.
    pub vertical_uncertainty_m_s: f64,
    /// The vertical buffer stops growing here, m (75 m, about 250 ft: level traffic 1000 ft
    /// apart keeps its separation in the check).
    pub vertical_uncertainty_cap_m: f64,
    /// A resolution is due when the volume would be lost within this time plus the response
    /// delay (and DO-365's alerting time), s.
    pub alerting_time_s: f64,
    /// What the stand-on aircraft's last resort keeps: `well_clear` (the protection volume,
    /// the default) or `nmac` (the NMAC volume grown by `last_resort_margin_m`).
    pub last_resort_keeps: LastResortKeeps,
    /// The NMAC tier's volume is the NMAC volume grown by this, m (see
    /// [`Volume::nmac_with_margin`]): the last resort's only tier under `"nmac"`, its second
    /// under `"well_clear"`, and what a plan younger than the delay plus the slack must lose
    /// before it is replaced.
    pub last_resort_margin_m: f64,
    /// The stand-on aircraft acts when waiting this much longer (plus its response delay)
    /// would leave no manoeuvre that keeps the last-resort volume, s: its decision slack.
    pub last_resort_slack_s: f64,
    /// How far ahead every path is checked, s.
    pub horizon_s: f64,
    /// The climb or descent of a vertical escape, m/s (0: none). When no turn keeps the
    /// volume, the best one is tried with a climb and with a descent at this rate, begun after
    /// the response delay, and flown when that is clearly better (rule `vertical`). 2.5 m/s,
    /// about 500 ft/min, is what a light aircraft or a small UAV climbs and descends.
    pub vertical_speed_m_s: f64,
    /// Guards a resolution against a turn of its target begun too late for the follower to
    /// answer (the tracking baseline, the response delay and the turn away before the closest
    /// approach): when such a turn would bring the plan into the NMAC volume, it is flown with
    /// a climb or descent at `vertical_speed_m_s` that keeps it out, or clearly less far in
    /// (dms/turn_exposure.rs). It matters behind a long response delay: behind the 12.5 s
    /// pilot that window is about 24 s.
    pub late_turn_vertical: bool,
}

impl Default for ResolutionConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            clearance_margin: 0.15,
            uncertainty_growth_m_s: 2.0,
            uncertainty_cap_m: 150.0,
            heading_error_rad: 3f64.to_radians(),
            vertical_uncertainty_m_s: 1.0,
            vertical_uncertainty_cap_m: 75.0,
            alerting_time_s: 40.0,
            last_resort_keeps: LastResortKeeps::WellClear,
            last_resort_margin_m: 150.0,
            last_resort_slack_s: 6.0,
            horizon_s: 75.0,
            vertical_speed_m_s: 2.5,
            late_turn_vertical: true,
        }
    }
}

impl ResolutionConfig {
    /// The buffer added to the volume `t_s` ahead, m.
    pub fn buffer_m(&self, t_s: f64) -> f64 {
        (self.uncertainty_growth_m_s * t_s).min(self.uncertainty_cap_m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_named_volumes() {
        let s = WellClearDefinition::SmallUas.volume(500.0);
        assert!((s.horizontal_m - 609.6).abs() < 1e-9 && (s.vertical_m - 76.2).abs() < 1e-9);
        let d = WellClearDefinition::Do365.volume(500.0);
        assert!((d.horizontal_m - 1219.2).abs() < 1e-9 && (d.vertical_m - 137.16).abs() < 1e-9);
        assert_eq!(WellClearDefinition::Do365.alerting_time_s(), 35.0);
        let p = WellClearDefinition::Paper.volume(480.0);
        assert_eq!(p.horizontal_m, 480.0);
        assert!((p.vertical_m - 152.4).abs() < 1e-9);
        let n = Volume::nmac_with_margin(100.0);
        assert!((n.horizontal_m - 252.4).abs() < 1e-9 && (n.vertical_m - 80.48).abs() < 1e-9);
    }

    #[test]
    fn the_buffer_grows_then_stops() {
        let r = ResolutionConfig::default();
        assert_eq!(r.buffer_m(0.0), 0.0);
        assert_eq!(r.buffer_m(10.0), 20.0);
        assert_eq!(r.buffer_m(1000.0), 150.0);
    }
}

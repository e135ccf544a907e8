//! The DMS configuration (every `vfrcas show config` key), its checks, the input limits and
//! the errors of a decision cycle.

use serde::{Deserialize, Serialize};
use thiserror::Error;

use super::advise::AdvisoryConfig;
use super::assess::AssessmentConfig;
use super::detect::DetectionConfig;
use super::manoeuvre::{ManoeuvreConfig, PlanError};
use super::prioritise::PriorityConfig;
use crate::aircraft::AircraftLimits;
use crate::traffic::{AircraftState, Category};
use std::f64::consts::FRAC_PI_2;

/// Limits that separate a plausible input from an impossible one.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct InputLimits {
    /// Fastest plausible ground speed of any aircraft, m/s.
    pub max_speed_m_s: f64,
    /// Fastest plausible vertical speed, m/s.
    pub max_vertical_speed_m_s: f64,
    /// The ownship needs at least this ground speed for a track and a turn, m/s.
    pub min_ownship_speed_m_s: f64,
    /// Largest plausible coordinate magnitude, m (a local frame, not the solar system).
    pub max_coordinate_m: f64,
}

impl Default for InputLimits {
    fn default() -> Self {
        Self {
            max_speed_m_s: 400.0,
            max_vertical_speed_m_s: 150.0,
            min_ownship_speed_m_s: 1.0,
            max_coordinate_m: 1.0e7,
        }
    }
}

/// The ownship's own settings.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OwnshipConfig {
    /// Its category, for the right of way.
    pub category: Category,
    /// Its performance limits.
    pub limits: AircraftLimits,
}

/// Every setting of the decision-making system, with the paper's values as defaults.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DmsConfig {
    /// Layer 1, detection.
    pub detection: DetectionConfig,
    /// Layer 1, prioritising.
    pub priority: PriorityConfig,
    /// Layer 2.
    pub assessment: AssessmentConfig,
    /// Layer 3.
    pub advisory: AdvisoryConfig,
    /// Layer 4.
    pub manoeuvre: ManoeuvreConfig,
    /// The ownship.
    pub ownship: OwnshipConfig,
    /// Input plausibility.
    pub input: InputLimits,
    /// Intruders missing from the input (dms/tracking.rs).
    pub tracking: super::tracking::TrackingConfig,
}

/// What can go wrong in a decision cycle or in the configuration.
#[derive(Clone, Debug, Error, PartialEq)]
#[non_exhaustive]
pub enum DmsError {
    /// An input value is missing, not finite or impossible.
    #[error("{field}: {reason}")]
    Input {
        /// Where, in the `advise` contract's names (`intruders[2].vel_m_s`).
        field: String,
        /// What is wrong.
        reason: String,
    },
    /// Time went backwards.
    #[error(
        "t_s: {t_s} is before the previous cycle's {previous_t_s}; cycles must not go back in time"
    )]
    TimeWentBack {
        /// This cycle's time.
        t_s: f64,
        /// The previous cycle's time.
        previous_t_s: f64,
    },
    /// A configuration value is out of range.
    #[error("configuration {field}: {reason}")]
    Config {
        /// Which setting.
        field: String,
        /// What it must be.
        reason: String,
    },
    /// A manoeuvre could not be planned.
    #[error("manoeuvre: {0}")]
    Plan(#[from] PlanError),
}

pub(super) fn input_err(field: impl Into<String>, reason: impl Into<String>) -> DmsError {
    DmsError::Input {
        field: field.into(),
        reason: reason.into(),
    }
}

impl DmsConfig {
    /// Checks every value that must be positive, finite or ordered; the error names the setting.
    pub fn validate(&self) -> Result<(), DmsError> {
        let bad = |field: &str, reason: &str| {
            Err(DmsError::Config {
                field: field.into(),
                reason: reason.into(),
            })
        };
        let pos = |field: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                bad(field, &format!("must be a positive finite number, got {v}"))
            }
        };
        let d = &self.detection;
        for (name, vol) in [
            ("detection.af1", d.af1_volume()),
            ("detection.af2", d.af2_volume()),
        ] {
            pos(&format!("{name}.range_m"), vol.range_m)?;
            pos(
                &format!("{name}.relative_altitude_m"),
                vol.relative_altitude_m,
            )?;
        }
        pos(
            "detection.bearing_rate_tolerance_rad_s",
            d.bearing_rate_tolerance_rad_s,
        )?;
        pos("detection.cf_miss_distance_m", d.cf_miss_distance_m)?;
        pos("detection.cf_vertical_miss_m", d.cf_vertical_miss_m)?;
        pos("detection.cf_horizon_s", d.cf_horizon_s)?;
        pos(
            "priority.level_vertical_speed_m_s",
            self.priority.level_vertical_speed_m_s,
        )?;
        let a = &self.assessment;
        for (f, v, max) in [
            (
                "assessment.head_on_bearing_rad",
                a.head_on_bearing_rad,
                FRAC_PI_2,
            ),
            (
                "assessment.head_on_heading_tolerance_rad",
                a.head_on_heading_tolerance_rad,
                FRAC_PI_2,
            ),
            (
                "assessment.overtaking_sector_rad",
                a.overtaking_sector_rad,
                FRAC_PI_2,
            ),
            (
                "assessment.nine_oclock_tolerance_rad",
                a.nine_oclock_tolerance_rad,
                FRAC_PI_2,
            ),
        ] {
            if !(v > 0.0 && v < max) {
                return bad(f, &format!("must be in (0, pi/2), got {v}"));
            }
        }
        pos("assessment.min_track_speed_m_s", a.min_track_speed_m_s)?;
        pos("assessment.resolved_range_m", a.resolved_range_m)?;
        pos("assessment.resolved_vertical_m", a.resolved_vertical_m)?;
        pos("advisory.head_on_offset_m", self.advisory.head_on_offset_m)?;
        pos(
            "advisory.level_vertical_speed_m_s",
            self.advisory.level_vertical_speed_m_s,
        )?;
        if !(self.advisory.last_resort_time_s >= 0.0
            && self.advisory.last_resort_time_s.is_finite())
        {
            return bad(
                "advisory.last_resort_time_s",
                "must be a finite number >= 0",
            );
        }
        let m = &self.manoeuvre;
        for (f, v) in [
            (
                "manoeuvre.average_heading_change_rad",
                m.average_heading_change_rad,
            ),
            (
                "manoeuvre.exaggerated_heading_change_rad",
                m.exaggerated_heading_change_rad,
            ),
            (
                "manoeuvre.return_heading_change_rad",
                m.return_heading_change_rad,
            ),
        ] {
            if !(v > 0.0 && v < FRAC_PI_2) {
                return bad(
                    f,
                    &format!("must be in (0, pi/2) so the aircraft never heads backwards, got {v}"),
                );
            }
        }
        for (f, fr) in [
            (
                "manoeuvre.average_rate_fraction",
                m.average_rate_fraction.as_slice(),
            ),
            (
                "manoeuvre.exaggerated_rate_fraction",
                m.exaggerated_rate_fraction.as_slice(),
            ),
            (
                "manoeuvre.heading_rate_fraction",
                m.heading_rate_fraction.as_slice(),
            ),
        ] {
            if let Some(v) = fr.iter().find(|v| !(**v > 0.0 && **v <= 1.0)) {
                return bad(
                    f,
                    &format!("fractions of the maximum heading rate must be in (0, 1], got {v}"),
                );
            }
        }
        pos("manoeuvre.clearance_m", m.clearance_m)?;
        pos("manoeuvre.circle_min_clearance_m", m.circle_min_clearance_m)?;
        pos("manoeuvre.manoeuvre_time_s", m.manoeuvre_time_s)?;
        pos("manoeuvre.rs_ls_part_time_s", m.rs_ls_part_time_s)?;
        pos("manoeuvre.trigger_time_s", m.trigger_time_s)?;
        pos("manoeuvre.sample_time_s", m.sample_time_s)?;
        pos("manoeuvre.return_tolerance_m", m.return_tolerance_m)?;
        if !(m.max_resolve_wait_s >= 0.0 && m.max_resolve_wait_s.is_finite()) {
            return bad(
                "manoeuvre.max_resolve_wait_s",
                "must be a finite number >= 0",
            );
        }
        if m.sample_time_s > m.manoeuvre_time_s {
            return bad(
                "manoeuvre.sample_time_s",
                "must not exceed manoeuvre.manoeuvre_time_s",
            );
        }
        let l = &self.ownship.limits;
        if !(l.max_bank_rad > 0.0 && l.max_bank_rad < FRAC_PI_2) {
            return bad(
                "ownship.limits.max_bank_rad",
                &format!("must be in (0, pi/2), got {}", l.max_bank_rad),
            );
        }
        pos("ownship.limits.max_bank_rate_rad_s", l.max_bank_rate_rad_s)?;
        pos(
            "ownship.limits.bank_time_constant_s",
            l.bank_time_constant_s,
        )?;
        if !(l.stall_speed_m_s >= 0.0 && l.stall_speed_m_s.is_finite()) {
            return bad(
                "ownship.limits.stall_speed_m_s",
                "must be a finite number >= 0",
            );
        }
        pos("input.max_speed_m_s", self.input.max_speed_m_s)?;
        pos(
            "input.max_vertical_speed_m_s",
            self.input.max_vertical_speed_m_s,
        )?;
        pos(
            "input.min_ownship_speed_m_s",
            self.input.min_ownship_speed_m_s,
        )?;
        pos("input.max_coordinate_m", self.input.max_coordinate_m)?;
        Ok(())
    }
}

/// Checks one aircraft state; `name` is its place in the input (`ownship`, `intruders[3]`).
pub fn validate_state(name: &str, s: &AircraftState, lim: &InputLimits) -> Result<(), DmsError> {
    for (field, v) in [("pos_m", s.pos_m), ("vel_m_s", s.vel_m_s)] {
        for (i, c) in v.to_array().into_iter().enumerate() {
            if !c.is_finite() {
                return Err(input_err(
                    format!("{name}.{field}[{i}]"),
                    format!("{c} is not a finite number"),
                ));
            }
        }
    }
    if let Some(i) = s
        .pos_m
        .to_array()
        .iter()
        .position(|c| c.abs() > lim.max_coordinate_m)
    {
        return Err(input_err(
            format!("{name}.pos_m[{i}]"),
            format!(
                "{} m is beyond the plausible {} m of a local frame",
                s.pos_m.to_array()[i],
                lim.max_coordinate_m
            ),
        ));
    }
    let gs = s.ground_speed_m_s();
    if gs > lim.max_speed_m_s {
        return Err(input_err(
            format!("{name}.vel_m_s"),
            format!(
                "ground speed {gs:.1} m/s is above the plausible maximum {} m/s",
                lim.max_speed_m_s
            ),
        ));
    }
    if s.vel_m_s.z.abs() > lim.max_vertical_speed_m_s {
        return Err(input_err(
            format!("{name}.vel_m_s[2]"),
            format!(
                "vertical speed {} m/s is beyond the plausible {} m/s",
                s.vel_m_s.z, lim.max_vertical_speed_m_s
            ),
        ));
    }
    Ok(())
}

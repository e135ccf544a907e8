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
use crate::class::AircraftClass;
use crate::traffic::{AircraftState, Category};
use std::f64::consts::FRAC_PI_2;

/// Largest manoeuvre time `T_m`, RS-LS part time and resolve wait, s (the paper's `T_m` is
/// 50 s; ten minutes of avoidance is no longer an avoidance manoeuvre).
pub const MAX_PLAN_TIME_S: f64 = 600.0;
/// Smallest profile sample time `T_s`, s: with [`MAX_PLAN_TIME_S`] at most 60,000 samples a
/// signal.
pub const MIN_SAMPLE_TIME_S: f64 = 0.01;
/// Largest ownship response delay, s.
pub const MAX_RESPONSE_DELAY_S: f64 = 120.0;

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
    /// Largest plausible cycle time magnitude `|t_s|`, s: 1e10 s (317 years) covers a Unix
    /// time until 2286 and any mission clock. A time beyond it (a corrupt `1e308`) is refused,
    /// so it cannot become "the previous cycle's time" that every later line would go back
    /// from.
    pub max_time_s: f64,
}

impl Default for InputLimits {
    fn default() -> Self {
        Self {
            max_speed_m_s: 400.0,
            max_vertical_speed_m_s: 150.0,
            min_ownship_speed_m_s: 1.0,
            max_coordinate_m: 1.0e7,
            max_time_s: 1.0e10,
        }
    }
}

impl InputLimits {
    /// Checks an optional airspeed: in `(0, max_speed_m_s]`. The error names
    /// `ownship.airspeed_m_s`.
    pub fn check_airspeed(&self, airspeed_m_s: Option<f64>) -> Result<(), DmsError> {
        match airspeed_m_s {
            Some(a) if !(a.is_finite() && a > 0.0 && a <= self.max_speed_m_s) => Err(input_err(
                "ownship.airspeed_m_s",
                format!(
                    "{a} is not a plausible airspeed (0, {}] m/s",
                    self.max_speed_m_s
                ),
            )),
            _ => Ok(()),
        }
    }

    /// Checks a cycle time: finite and within [`InputLimits::max_time_s`]. The error names
    /// `t_s`.
    pub fn check_time(&self, t_s: f64) -> Result<(), DmsError> {
        if !t_s.is_finite() {
            return Err(input_err("t_s", format!("{t_s} is not a finite number")));
        }
        if t_s.abs() > self.max_time_s {
            return Err(input_err(
                "t_s",
                format!(
                    "{t_s} s is beyond the plausible +-{} s (input.max_time_s)",
                    self.max_time_s
                ),
            ));
        }
        Ok(())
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
    /// Time from a published command to the aircraft flying it, s: 0 for an autonomous
    /// autopilot on the DMS's own cycle, about 5 for a remote pilot or a lagging link, 12.5
    /// for a pilot. The feedback gain of `commanded_heading_rate_rad_s` is lowered so that a
    /// follower this far behind stays stable (`dms/guidance.rs`).
    pub response_delay_s: f64,
}

impl OwnshipConfig {
    /// The ownship's kind as the data tells it: its category for the rules of the air (from
    /// its aircraft type, else from its class) and its class (an ADS-B emitter category, a
    /// FLARM aircraft type). The level stall speed is raised to the class's minimum
    /// manoeuvring speed ([`AircraftClass::min_manoeuvring_speed_m_s`]), or without a class
    /// to its category's ([`Category::min_manoeuvring_speed_m_s`]), and to the towing floor
    /// when it tows, whenever the configured value is lower: a glider or an airliner replayed
    /// as the ownship is not planned with a 12 m/s UAV's turns. A configured stall speed above
    /// the floor stands.
    pub fn set_class(&mut self, category: Option<Category>, class: Option<AircraftClass>) {
        if let Some(c) = category.or(class.and_then(AircraftClass::category)) {
            self.category = c;
        }
        let floor = match class {
            Some(k) => k.min_manoeuvring_speed_m_s(),
            None => self.category.min_manoeuvring_speed_m_s(),
        };
        let floor = if self.category == Category::Towing {
            floor.max(Category::Towing.min_manoeuvring_speed_m_s())
        } else {
            floor
        };
        if self.limits.stall_speed_m_s < floor {
            self.limits.stall_speed_m_s = floor;
        }
    }
}

impl super::Dms {
    /// Sets the ownship's category and class when only the service learns them (its own
    /// ADS-B track's emitter category): the ownship settings become `configured` with them
    /// ([`OwnshipConfig::set_class`]), so a class heard later replaces an earlier one's floor.
    pub fn set_ownship_class(
        &mut self,
        configured: &OwnshipConfig,
        category: Option<Category>,
        class: Option<AircraftClass>,
    ) {
        let mut own = configured.clone();
        own.set_class(category, class);
        self.cfg.ownship = own;
    }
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
    /// Formation partners and tows (dms/formation.rs).
    pub formation: super::formation::FormationConfig,
    /// The protection volume every resolution keeps, by name: `small_uas` (2000 ft / 250 ft,
    /// the default), `do365` (4000 ft / 450 ft, 35 s) or `paper` (the 500 m clearance of
    /// Section 5). The plans' clearance `manoeuvre.clearance_m` is raised to the volume's
    /// radius plus `resolution.clearance_margin` when it is smaller.
    pub well_clear: super::volume::WellClearDefinition,
    /// The verification of every path against every intruder (dms/verify.rs).
    pub resolution: super::volume::ResolutionConfig,
    /// A hovering ownship, a multirotor or a helicopter (dms/hover.rs).
    pub hover: super::hover::HoverConfig,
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
    /// The paper's configuration: the defaults with the paper's protection volume
    /// (`well_clear = "paper"`, the 500 m clearance of Section 5) instead of the small-UAS
    /// well clear. The paper's scenarios and numbers use it.
    pub fn paper() -> Self {
        Self {
            well_clear: super::volume::WellClearDefinition::Paper,
            ..Self::default()
        }
    }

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
        pos("assessment.converging_horizon_s", a.converging_horizon_s)?;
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
        // keys that size the predicted paths and sampled signals (T_m / T_s samples): bounded
        // so that a typo (1e9) is an error here, not a 40 GB allocation later
        let within = |field: &str, v: f64, lo: f64, hi: f64, lo_open: bool| {
            let above = if lo_open { v > lo } else { v >= lo };
            if above && v <= hi {
                Ok(())
            } else {
                let open = if lo_open { "(" } else { "[" };
                bad(field, &format!("must be in {open}{lo}, {hi}] s, got {v}"))
            }
        };
        within(
            "manoeuvre.manoeuvre_time_s",
            m.manoeuvre_time_s,
            0.0,
            MAX_PLAN_TIME_S,
            true,
        )?;
        within(
            "manoeuvre.rs_ls_part_time_s",
            m.rs_ls_part_time_s,
            0.0,
            MAX_PLAN_TIME_S,
            true,
        )?;
        within(
            "manoeuvre.max_resolve_wait_s",
            m.max_resolve_wait_s,
            0.0,
            MAX_PLAN_TIME_S,
            false,
        )?;
        within(
            "manoeuvre.sample_time_s",
            m.sample_time_s,
            MIN_SAMPLE_TIME_S,
            MAX_PLAN_TIME_S,
            false,
        )?;
        if !(m.heading_gain_1_s.is_finite() && (0.0..=10.0).contains(&m.heading_gain_1_s)) {
            return bad(
                "manoeuvre.heading_gain_1_s",
                &format!("must be in [0, 10] 1/s, got {}", m.heading_gain_1_s),
            );
        }
        pos("manoeuvre.clearance_m", m.clearance_m)?;
        let h = m.not_flown_heading_rad;
        if !(h > 0.0 && h <= std::f64::consts::PI) {
            return bad(
                "manoeuvre.not_flown_heading_rad",
                &format!("must be in (0, pi] rad, got {h}"),
            );
        }
        within(
            "manoeuvre.not_flown_time_s",
            m.not_flown_time_s,
            0.0,
            MAX_PLAN_TIME_S,
            true,
        )?;
        let r = &self.resolution;
        for (f, v, hi) in [
            ("resolution.clearance_margin", r.clearance_margin, 2.0),
            (
                "resolution.uncertainty_growth_m_s",
                r.uncertainty_growth_m_s,
                50.0,
            ),
            ("resolution.uncertainty_cap_m", r.uncertainty_cap_m, 5000.0),
            (
                "resolution.vertical_uncertainty_m_s",
                r.vertical_uncertainty_m_s,
                20.0,
            ),
            (
                "resolution.vertical_uncertainty_cap_m",
                r.vertical_uncertainty_cap_m,
                1000.0,
            ),
            (
                "resolution.heading_error_rad",
                r.heading_error_rad,
                std::f64::consts::FRAC_PI_4,
            ),
            (
                "resolution.last_resort_margin_m",
                r.last_resort_margin_m,
                5000.0,
            ),
            (
                "resolution.last_resort_slack_s",
                r.last_resort_slack_s,
                60.0,
            ),
            ("resolution.vertical_speed_m_s", r.vertical_speed_m_s, 50.0),
        ] {
            if !(v.is_finite() && (0.0..=hi).contains(&v)) {
                return bad(f, &format!("must be in [0, {hi}], got {v}"));
            }
        }
        within(
            "resolution.alerting_time_s",
            r.alerting_time_s,
            0.0,
            MAX_PLAN_TIME_S,
            true,
        )?;
        within(
            "resolution.horizon_s",
            r.horizon_s,
            0.0,
            MAX_PLAN_TIME_S,
            true,
        )?;
        let hv = &self.hover;
        for (f, v, hi, unit) in [
            ("hover.below_speed_m_s", hv.below_speed_m_s, 50.0, "m/s"),
            ("hover.max_speed_m_s", hv.max_speed_m_s, 50.0, "m/s"),
            (
                "hover.max_vertical_speed_m_s",
                hv.max_vertical_speed_m_s,
                20.0,
                "m/s",
            ),
            ("hover.response_time_s", hv.response_time_s, 30.0, "s"),
            (
                "hover.max_vertical_change_m",
                hv.max_vertical_change_m,
                1000.0,
                "m",
            ),
            (
                "hover.alerting_time_s",
                hv.alerting_time_s,
                MAX_PLAN_TIME_S,
                "s",
            ),
        ] {
            if !(v.is_finite() && v > 0.0 && v <= hi) {
                return bad(f, &format!("must be in (0, {hi}] {unit}, got {v}"));
            }
        }
        if let Some(f) = hv.floor_altitude_m.filter(|f| !f.is_finite()) {
            return bad(
                "hover.floor_altitude_m",
                &format!("must be a finite altitude, got {f}"),
            );
        }
        pos("manoeuvre.circle_min_clearance_m", m.circle_min_clearance_m)?;
        pos("manoeuvre.trigger_time_s", m.trigger_time_s)?;
        pos("manoeuvre.return_tolerance_m", m.return_tolerance_m)?;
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
        pos("input.max_time_s", self.input.max_time_s)?;
        let tau = self.ownship.response_delay_s;
        if !(tau.is_finite() && (0.0..=MAX_RESPONSE_DELAY_S).contains(&tau)) {
            return bad(
                "ownship.response_delay_s",
                &format!("must be in [0, {MAX_RESPONSE_DELAY_S}] s, got {tau}"),
            );
        }
        Ok(())
    }
}

/// Checks one aircraft state; `name` is its place in the input (`ownship`, `intruders[3]`).
pub fn validate_state(
    name: &dyn std::fmt::Display,
    s: &AircraftState,
    lim: &InputLimits,
) -> Result<(), DmsError> {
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

#[cfg(test)]
mod tests {
    use super::*;

    fn config_error(edit: impl FnOnce(&mut DmsConfig)) -> String {
        let mut c = DmsConfig::default();
        edit(&mut c);
        match c.validate() {
            Err(DmsError::Config { field, reason }) => format!("{field}: {reason}"),
            other => panic!("expected a configuration error, got {other:?}"),
        }
    }

    #[test]
    fn keys_that_size_allocations_are_bounded_and_named() {
        assert_eq!(DmsConfig::default().validate(), Ok(()));
        let m = config_error(|c| c.manoeuvre.manoeuvre_time_s = 1e9);
        assert!(
            m.starts_with("manoeuvre.manoeuvre_time_s: must be in (0, 600] s"),
            "{m}"
        );
        let m = config_error(|c| c.manoeuvre.rs_ls_part_time_s = 1e9);
        assert!(m.starts_with("manoeuvre.rs_ls_part_time_s:"), "{m}");
        let m = config_error(|c| c.manoeuvre.max_resolve_wait_s = 1e12);
        assert!(m.starts_with("manoeuvre.max_resolve_wait_s:"), "{m}");
        let m = config_error(|c| c.manoeuvre.sample_time_s = 1e-9);
        assert!(
            m.starts_with("manoeuvre.sample_time_s: must be in [0.01"),
            "{m}"
        );
        let m = config_error(|c| c.manoeuvre.heading_gain_1_s = -1.0);
        assert!(m.starts_with("manoeuvre.heading_gain_1_s:"), "{m}");
        let m = config_error(|c| c.ownship.response_delay_s = f64::NAN);
        assert!(m.starts_with("ownship.response_delay_s:"), "{m}");
        let m = config_error(|c| c.input.max_time_s = 0.0);
        assert!(m.starts_with("input.max_time_s:"), "{m}");
        let m = config_error(|c| c.assessment.converging_horizon_s = -5.0);
        assert!(m.starts_with("assessment.converging_horizon_s:"), "{m}");
        let m = config_error(|c| c.resolution.vertical_speed_m_s = -2.5);
        assert!(
            m.starts_with("resolution.vertical_speed_m_s: must be in [0, 50]"),
            "{m}"
        );
        // the bounds themselves are allowed
        let mut c = DmsConfig::default();
        c.manoeuvre.manoeuvre_time_s = MAX_PLAN_TIME_S;
        c.manoeuvre.sample_time_s = MIN_SAMPLE_TIME_S;
        c.ownship.response_delay_s = 12.5;
        assert_eq!(c.validate(), Ok(()));
    }

    #[test]
    fn implausible_times_are_refused_with_the_field_named() {
        let lim = InputLimits::default();
        for t in [0.0, -3.0, 1.7e9, 1e10, -1e10] {
            assert_eq!(lim.check_time(t), Ok(()), "{t}");
        }
        for t in [1e308, -1e308, 1.0000001e10, f64::INFINITY, f64::NAN] {
            match lim.check_time(t) {
                Err(DmsError::Input { field, .. }) => assert_eq!(field, "t_s"),
                other => panic!("{t}: {other:?}"),
            }
        }
    }
}

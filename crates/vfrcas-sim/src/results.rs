//! What a closed-loop run produced: every aircraft's recorded steps, the advisories and
//! manoeuvres, the closest approach of every pair, and the scenario's expectations checked.
//! [`crate::run`] fills these and [`crate::checks`] and [`crate::output`] read them, so the
//! imports go one way (`run` -> `checks` -> `results`).

use vfrcas_core::dms::advise::{Ra, Rule};
use vfrcas_core::dms::assess::Encounter;
use vfrcas_core::dms::manoeuvre::{ManoeuvreKind, Plan};
use vfrcas_core::geometry::Vec3;

/// One recorded step of one aircraft.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Time, s.
    pub t_s: f64,
    /// Position, m.
    pub pos_m: Vec3,
    /// Heading, rad in `[0, 2 pi)`.
    pub heading_rad: f64,
    /// The heading the guidance asks for, rad.
    pub heading_ref_rad: f64,
    /// Speed, m/s.
    pub speed_m_s: f64,
    /// Vertical speed, m/s.
    pub vertical_speed_m_s: f64,
    /// Bank angle, rad.
    pub bank_rad: f64,
    /// Commanded bank angle, rad.
    pub bank_cmd_rad: f64,
    /// Actual heading rate, rad/s.
    pub heading_rate_rad_s: f64,
    /// Heading rate the plan demands (feed-forward), rad/s.
    pub heading_rate_cmd_rad_s: f64,
    /// The advisory in force.
    pub ra: Ra,
    /// The manoeuvre in progress.
    pub manoeuvre: Option<ManoeuvreKind>,
}

/// An advisory change of one aircraft.
#[derive(Clone, Debug, PartialEq)]
pub struct AdvisoryEvent {
    /// When.
    pub t_s: f64,
    /// Which aircraft.
    pub aircraft: String,
    /// The intruder it serves.
    pub intruder: Option<String>,
    /// Encounter type.
    pub encounter: Encounter,
    /// The advisory.
    pub ra: Ra,
    /// Its rule.
    pub rule: Rule,
}

/// A manoeuvre started by one aircraft's DMS.
#[derive(Clone, Debug, PartialEq)]
pub struct ManoeuvreEvent {
    /// When.
    pub t_s: f64,
    /// Which aircraft.
    pub aircraft: String,
    /// The intruder it avoids (`None` for a return).
    pub intruder: Option<String>,
    /// The plan.
    pub plan: Plan,
    /// Position at the start, m.
    pub start_pos_m: Vec3,
    /// Heading at the start, rad.
    pub start_heading_rad: f64,
}

/// The closest approach of a pair.
#[derive(Clone, Debug, PartialEq)]
pub struct PairResult {
    /// One aircraft.
    pub a: String,
    /// The other.
    pub b: String,
    /// Minimum 3-D distance, m.
    pub min_distance_m: f64,
    /// Minimum horizontal distance, m.
    pub min_horizontal_m: f64,
    /// Vertical separation at the minimum 3-D distance, m.
    pub min_vertical_m: f64,
    /// Time of the minimum 3-D distance, s.
    pub t_min_s: f64,
    /// Positions of a and b then, m.
    pub at_min_m: (Vec3, Vec3),
    /// Ever inside the NMAC volume.
    pub nmac: bool,
    /// Ever lost DO-365 well clear.
    pub loss_of_well_clear: bool,
}

/// One aircraft's summary.
#[derive(Clone, Debug, PartialEq)]
pub struct AircraftResult {
    /// Id.
    pub id: String,
    /// Flew with a DMS.
    pub equipped: bool,
    /// Largest bank magnitude, rad.
    pub max_bank_rad: f64,
    /// Largest load factor `1 / cos(phi)` (eq. 5), -.
    pub max_load_factor: f64,
    /// Largest distance from the initial track line, m.
    pub max_cross_track_m: f64,
    /// Distance from the initial track line at the end, m (positive right).
    pub final_cross_track_m: f64,
}

/// Everything a run produced.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RunResult {
    /// Per aircraft, every step.
    pub tracks: Vec<(String, Vec<Sample>)>,
    /// Advisory changes.
    pub advisories: Vec<AdvisoryEvent>,
    /// Manoeuvres started.
    pub manoeuvres: Vec<ManoeuvreEvent>,
    /// Every pair.
    pub pairs: Vec<PairResult>,
    /// Every aircraft.
    pub aircraft: Vec<AircraftResult>,
    /// The scenario's expectations, each checked.
    pub checks: Vec<Check>,
    /// DMS cycles run, all aircraft.
    pub dms_cycles: usize,
}

/// One expectation and whether the run met it.
#[derive(Clone, Debug, PartialEq)]
pub struct Check {
    /// What was expected.
    pub what: String,
    /// Met.
    pub ok: bool,
    /// Expected and got.
    pub detail: String,
}

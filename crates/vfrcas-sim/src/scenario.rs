//! Scenario files: the aircraft of a closed-loop encounter, the DMS settings, and the numbers
//! the run must reproduce (the paper's, for the paper's scenarios).

use serde::Deserialize;
use std::path::Path;
use thiserror::Error;
use vfrcas_core::aircraft::AircraftLimits;
use vfrcas_core::dms::{DmsConfig, DmsError};
use vfrcas_core::geometry::{heading_unit, Vec3};
use vfrcas_core::traffic::Category;

/// The scenarios shipped in `scenarios/`, built into the binary for `vfrcas demo`.
pub const SHIPPED: [(&str, &str); 10] = [
    (
        "paper-6-1-rsl.toml",
        include_str!("../../../scenarios/paper-6-1-rsl.toml"),
    ),
    (
        "paper-6-2-circle.toml",
        include_str!("../../../scenarios/paper-6-2-circle.toml"),
    ),
    (
        "head-on-both-equipped.toml",
        include_str!("../../../scenarios/head-on-both-equipped.toml"),
    ),
    (
        "converging-left.toml",
        include_str!("../../../scenarios/converging-left.toml"),
    ),
    (
        "converging-left-well-clear.toml",
        include_str!("../../../scenarios/converging-left-well-clear.toml"),
    ),
    (
        "converging-left-both-equipped.toml",
        include_str!("../../../scenarios/converging-left-both-equipped.toml"),
    ),
    (
        "overtaking.toml",
        include_str!("../../../scenarios/overtaking.toml"),
    ),
    (
        "overtaken.toml",
        include_str!("../../../scenarios/overtaken.toml"),
    ),
    (
        "glider-right-of-way.toml",
        include_str!("../../../scenarios/glider-right-of-way.toml"),
    ),
    (
        "three-intruders.toml",
        include_str!("../../../scenarios/three-intruders.toml"),
    ),
];

/// The planner scenarios shipped in `scenarios/` (`kind = "planner"`), built into the binary.
pub const SHIPPED_PLANNER: [(&str, &str); 3] = [
    (
        "paper-8-1-popup.toml",
        include_str!("../../../scenarios/paper-8-1-popup.toml"),
    ),
    (
        "paper-8-2-intruders.toml",
        include_str!("../../../scenarios/paper-8-2-intruders.toml"),
    ),
    (
        "planner-dms-head-on.toml",
        include_str!("../../../scenarios/planner-dms-head-on.toml"),
    ),
];

/// True when the text is a planner scenario (`kind = "planner"` at the top level).
pub fn is_planner(text: &str) -> bool {
    toml::from_str::<toml::Table>(text)
        .is_ok_and(|t| t.get("kind").and_then(|k| k.as_str()) == Some("planner"))
}

/// A scenario that cannot be run: what and where.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("{path}: {error}")]
    Read {
        /// The file.
        path: String,
        /// Why.
        error: std::io::Error,
    },
    /// Not TOML or not a scenario (the message has the line and column).
    #[error("{path}: {message}")]
    Parse {
        /// The file.
        path: String,
        /// What the parser says.
        message: String,
    },
    /// A value that is out of range or inconsistent.
    #[error("{path}: {field}: {reason}")]
    Invalid {
        /// The file.
        path: String,
        /// Which value.
        field: String,
        /// Why.
        reason: String,
    },
    /// The DMS configuration is out of range.
    #[error("{path}: {error}")]
    Dms {
        /// The file.
        path: String,
        /// Which value.
        error: DmsError,
    },
}

/// A scripted change of an unequipped aircraft's flight (or of an equipped one's mission).
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScriptStep {
    /// When it starts, s.
    pub t_s: f64,
    /// Heading change to fly, deg (positive right); flown at `turn_rate_deg_s`.
    pub turn_deg: Option<f64>,
    /// Turn rate for `turn_deg`, deg/s (default 3, a standard-rate turn).
    pub turn_rate_deg_s: Option<f64>,
    /// New vertical speed, m/s.
    pub vertical_speed_m_s: Option<f64>,
    /// New speed, m/s.
    pub speed_m_s: Option<f64>,
}

/// Place an aircraft so that, flying straight, it meets another aircraft's straight-line
/// position at a time (the paper gives its scenarios this way: "T_c = 20 s").
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Meet {
    /// The other aircraft's id.
    pub with: String,
    /// When they meet, s.
    pub t_s: f64,
    /// Offset of this aircraft from the other at that time, m (north, east, up).
    #[serde(default)]
    pub offset_m: [f64; 3],
}

/// One aircraft.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AircraftSpec {
    /// Identifier.
    pub id: String,
    /// Carries its own DMS and flies its manoeuvres.
    #[serde(default)]
    pub equipped: bool,
    /// Category, for the right of way.
    #[serde(default)]
    pub category: Category,
    /// Initial position, m (not with `meet`).
    pub pos_m: Option<[f64; 3]>,
    /// Place it by where it meets another aircraft instead of `pos_m`.
    pub meet: Option<Meet>,
    /// Speed, m/s.
    pub speed_m_s: f64,
    /// Initial heading, deg (or `heading_rad`).
    pub heading_deg: Option<f64>,
    /// Initial heading, rad (or `heading_deg`).
    pub heading_rad: Option<f64>,
    /// Vertical speed, m/s.
    #[serde(default)]
    pub vertical_speed_m_s: f64,
    /// Performance limits.
    #[serde(default)]
    pub limits: AircraftLimits,
    /// Scripted changes.
    #[serde(default)]
    pub script: Vec<ScriptStep>,
}

/// A manoeuvre the run must produce, with the numbers it must have.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExpectManoeuvre {
    /// Which aircraft flies it.
    pub aircraft: String,
    /// Its kind (`rsl`, `circle`, `head_on`, ...), the first of that aircraft's manoeuvres
    /// that is not a `return`.
    pub kind: String,
    /// Heading rate `psi_dot_1`, rad/s.
    pub heading_rate_rad_s: Option<f64>,
    /// Turn radius, m.
    pub turn_radius_m: Option<f64>,
    /// The paper's periods, s.
    pub periods_s: Option<Vec<f64>>,
    /// Relative tolerance for the numbers (default 0.005).
    pub tolerance: Option<f64>,
    /// Where the numbers come from (e.g. "paper Section 6.1, from eq. 8").
    #[serde(default)]
    pub source: String,
}

/// An advisory the run must give.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExpectAdvisory {
    /// Which aircraft.
    pub aircraft: String,
    /// The first advisory of that aircraft other than `none` (`right_right`, `hold`, ...).
    pub first_ra: Option<String>,
    /// Its encounter type.
    pub encounter: Option<String>,
    /// An advisory that must never be given (e.g. `left_left` in a head-on).
    #[serde(default)]
    pub never: Vec<String>,
    /// The advisory must appear at some point (e.g. the last resort's `right_right`).
    #[serde(default)]
    pub includes: Vec<String>,
}

/// A pair's separation the run must keep.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExpectPair {
    /// One aircraft.
    pub a: String,
    /// The other.
    pub b: String,
    /// Minimum 3-D distance must exceed this, m.
    pub min_distance_above_m: f64,
}

/// The give-way aircraft must cross the other's track behind it, never ahead (SERA.3210(a)).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExpectPassesBehind {
    /// The aircraft that gives way.
    pub aircraft: String,
    /// The aircraft it gives way to.
    pub of: String,
}

/// What a run must reproduce.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Expect {
    /// Manoeuvres.
    #[serde(default)]
    pub manoeuvre: Vec<ExpectManoeuvre>,
    /// Advisories.
    #[serde(default)]
    pub advisory: Vec<ExpectAdvisory>,
    /// Separations.
    #[serde(default)]
    pub pair: Vec<ExpectPair>,
    /// Crossings behind.
    #[serde(default)]
    pub passes_behind: Vec<ExpectPassesBehind>,
    /// Aircraft that must fly no avoidance manoeuvre (stand-on aircraft).
    #[serde(default)]
    pub no_manoeuvre: Vec<String>,
    /// The first equipped aircraft ends within this of its original track, m.
    pub final_cross_track_below_m: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    name: String,
    #[serde(default)]
    description: String,
    #[serde(default)]
    paper: String,
    duration_s: f64,
    #[serde(default = "default_dt")]
    dt_s: f64,
    #[serde(default = "default_period")]
    dms_period_s: f64,
    #[serde(default)]
    dms: DmsConfig,
    aircraft: Vec<AircraftSpec>,
    #[serde(default)]
    expect: Expect,
}

fn default_dt() -> f64 {
    0.02
}
fn default_period() -> f64 {
    0.2
}

/// An aircraft ready to fly: its initial state resolved.
#[derive(Clone, Debug, PartialEq)]
pub struct AircraftInit {
    /// The spec as written.
    pub spec: AircraftSpec,
    /// Initial position, m.
    pub pos_m: Vec3,
    /// Initial heading, rad.
    pub heading_rad: f64,
}

/// A checked scenario.
#[derive(Clone, Debug, PartialEq)]
pub struct Scenario {
    /// Name (also the output folder in `demo`).
    pub name: String,
    /// What it shows.
    pub description: String,
    /// The paper's section it reproduces, if any.
    pub paper: String,
    /// Simulated time, s.
    pub duration_s: f64,
    /// Integration step, s.
    pub dt_s: f64,
    /// DMS cycle period, s.
    pub dms_period_s: f64,
    /// The DMS settings of every equipped aircraft (its own category and limits are set per aircraft).
    pub dms: DmsConfig,
    /// The aircraft.
    pub aircraft: Vec<AircraftInit>,
    /// What the run must reproduce.
    pub expect: Expect,
}

/// Reads a scenario file.
pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
    let text = std::fs::read_to_string(path).map_err(|error| ScenarioError::Read {
        path: path.display().to_string(),
        error,
    })?;
    parse(&text, &path.display().to_string())
}

/// Parses scenario text; `origin` names it in errors.
pub fn parse(text: &str, origin: &str) -> Result<Scenario, ScenarioError> {
    let f: File = toml::from_str(text).map_err(|e| ScenarioError::Parse {
        path: origin.into(),
        message: e.to_string().trim_end().into(),
    })?;
    let bad = |field: String, reason: String| ScenarioError::Invalid {
        path: origin.into(),
        field,
        reason,
    };
    let positive = |field: &str, v: f64| {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(bad(
                field.into(),
                format!("must be a positive finite number, got {v}"),
            ))
        }
    };
    positive("duration_s", f.duration_s)?;
    positive("dt_s", f.dt_s)?;
    positive("dms_period_s", f.dms_period_s)?;
    if f.duration_s / f.dt_s > 5.0e6 {
        return Err(bad(
            "dt_s".into(),
            format!(
                "{} steps are too many; use a larger dt_s",
                f.duration_s / f.dt_s
            ),
        ));
    }
    if f.dms_period_s < f.dt_s {
        return Err(bad("dms_period_s".into(), "must be at least dt_s".into()));
    }
    f.dms.validate().map_err(|error| ScenarioError::Dms {
        path: origin.into(),
        error,
    })?;
    if f.aircraft.is_empty() {
        return Err(bad("aircraft".into(), "no aircraft".into()));
    }
    let mut inits: Vec<Option<AircraftInit>> = vec![None; f.aircraft.len()];
    for (k, a) in f.aircraft.iter().enumerate() {
        let p = format!("aircraft[{k}]");
        if a.id.is_empty() {
            return Err(bad(format!("{p}.id"), "is empty".into()));
        }
        if let Some(j) = f.aircraft[..k].iter().position(|o| o.id == a.id) {
            return Err(bad(
                format!("{p}.id"),
                format!("'{}' repeats aircraft[{j}]", a.id),
            ));
        }
        if !(a.speed_m_s.is_finite()
            && a.speed_m_s >= 0.0
            && a.speed_m_s <= f.dms.input.max_speed_m_s)
        {
            return Err(bad(
                format!("{p}.speed_m_s"),
                format!(
                    "{} is not a speed between 0 and {} m/s",
                    a.speed_m_s, f.dms.input.max_speed_m_s
                ),
            ));
        }
        if a.equipped && a.speed_m_s < f.dms.input.min_ownship_speed_m_s {
            return Err(bad(
                format!("{p}.speed_m_s"),
                "an equipped aircraft needs a ground speed to have a track".into(),
            ));
        }
        if !a.vertical_speed_m_s.is_finite()
            || a.vertical_speed_m_s.abs() > f.dms.input.max_vertical_speed_m_s
        {
            return Err(bad(
                format!("{p}.vertical_speed_m_s"),
                format!("{} is not a plausible vertical speed", a.vertical_speed_m_s),
            ));
        }
        let mut lim_cfg = f.dms.clone();
        lim_cfg.ownship.limits = a.limits.clone();
        lim_cfg
            .validate()
            .map_err(|e| bad(format!("{p}.limits"), e.to_string()))?;
        for (s, step) in a.script.iter().enumerate() {
            let sp = format!("{p}.script[{s}]");
            if !(step.t_s.is_finite() && step.t_s >= 0.0) {
                return Err(bad(
                    format!("{sp}.t_s"),
                    format!("{} is not a time >= 0", step.t_s),
                ));
            }
            for (name, v) in [
                ("turn_deg", step.turn_deg),
                ("vertical_speed_m_s", step.vertical_speed_m_s),
            ] {
                if v.is_some_and(|v| !v.is_finite()) {
                    return Err(bad(format!("{sp}.{name}"), "is not finite".into()));
                }
            }
            if step
                .turn_rate_deg_s
                .is_some_and(|r| !(r.is_finite() && r > 0.0))
            {
                return Err(bad(
                    format!("{sp}.turn_rate_deg_s"),
                    "must be positive".into(),
                ));
            }
            if step
                .speed_m_s
                .is_some_and(|v| !(v.is_finite() && v >= 0.0 && v <= f.dms.input.max_speed_m_s))
            {
                return Err(bad(
                    format!("{sp}.speed_m_s"),
                    "is not a plausible speed".into(),
                ));
            }
        }
        let heading = match (a.heading_deg, a.heading_rad) {
            (Some(_), Some(_)) => {
                return Err(bad(
                    format!("{p}.heading_deg"),
                    "give heading_deg or heading_rad, not both".into(),
                ))
            }
            (Some(d), None) => d.to_radians(),
            (None, Some(r)) => r,
            (None, None) => 0.0,
        };
        if !heading.is_finite() {
            return Err(bad(format!("{p}.heading"), "is not finite".into()));
        }
        if let Some(pos) = a.pos_m {
            if a.meet.is_some() {
                return Err(bad(
                    format!("{p}.pos_m"),
                    "give pos_m or meet, not both".into(),
                ));
            }
            if let Some(i) = pos.iter().position(|c| !c.is_finite()) {
                return Err(bad(format!("{p}.pos_m[{i}]"), "is not finite".into()));
            }
            inits[k] = Some(AircraftInit {
                spec: a.clone(),
                pos_m: Vec3::from_array(pos),
                heading_rad: heading,
            });
        } else if a.meet.is_none() {
            return Err(bad(
                format!("{p}.pos_m"),
                "missing (give pos_m or meet)".into(),
            ));
        } else {
            inits[k] = Some(AircraftInit {
                spec: a.clone(),
                pos_m: Vec3::ZERO,
                heading_rad: heading,
            });
        }
    }
    // resolve `meet` against aircraft placed by `pos_m`
    for k in 0..f.aircraft.len() {
        let Some(m) = f.aircraft[k].meet.clone() else {
            continue;
        };
        let p = format!("aircraft[{k}].meet");
        let j = f
            .aircraft
            .iter()
            .position(|o| o.id == m.with)
            .ok_or_else(|| bad(format!("{p}.with"), format!("no aircraft '{}'", m.with)))?;
        if f.aircraft[j].meet.is_some() || j == k {
            return Err(bad(
                format!("{p}.with"),
                format!("'{}' must be placed by pos_m", m.with),
            ));
        }
        if !(m.t_s.is_finite() && m.t_s >= 0.0) || m.offset_m.iter().any(|c| !c.is_finite()) {
            return Err(bad(
                format!("{p}.t_s"),
                "t_s and offset_m must be finite, t_s >= 0".into(),
            ));
        }
        let other = inits[j].clone().expect("placed above");
        let other_vel = heading_unit(other.heading_rad) * other.spec.speed_m_s
            + Vec3::new(0.0, 0.0, other.spec.vertical_speed_m_s);
        let at = other.pos_m + other_vel * m.t_s + Vec3::from_array(m.offset_m);
        let me = inits[k].as_mut().expect("set above");
        let my_vel = heading_unit(me.heading_rad) * me.spec.speed_m_s
            + Vec3::new(0.0, 0.0, me.spec.vertical_speed_m_s);
        me.pos_m = at - my_vel * m.t_s;
    }
    Ok(Scenario {
        name: f.name,
        description: f.description,
        paper: f.paper,
        duration_s: f.duration_s,
        dt_s: f.dt_s,
        dms_period_s: f.dms_period_s,
        dms: f.dms,
        aircraft: inits
            .into_iter()
            .map(|a| a.expect("every aircraft resolved"))
            .collect(),
        expect: f.expect,
    })
}

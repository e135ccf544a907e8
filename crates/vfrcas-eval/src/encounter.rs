//! Encounters: generated ones, defined at the closest point of approach (CPA) from
//! distributions set in a TOML file, and recorded ones, read from the text tables of the MIT
//! Lincoln Laboratory encounter tools.

use super::rng::Rng;
use serde::Deserialize;
use std::f64::consts::TAU;
use vfrcas_core::geometry::{heading_unit, wrap_two_pi, Vec3};
use vfrcas_core::traffic::Category;

/// A distribution of one encounter parameter.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(tag = "dist", rename_all = "snake_case", deny_unknown_fields)]
pub enum Dist {
    /// Uniform on `[min, max]`.
    Uniform {
        /// Lower bound.
        min: f64,
        /// Upper bound.
        max: f64,
    },
    /// Normal, truncated (by clamping) to `[min, max]` when given.
    Normal {
        /// Mean.
        mean: f64,
        /// Standard deviation.
        sd: f64,
        /// Lower clamp.
        min: Option<f64>,
        /// Upper clamp.
        max: Option<f64>,
    },
    /// Always this value.
    Constant {
        /// The value.
        value: f64,
    },
}

impl Dist {
    /// A uniform distribution on `[min, max]`.
    pub fn uniform(min: f64, max: f64) -> Self {
        Dist::Uniform { min, max }
    }

    /// One draw.
    pub fn sample(&self, r: &mut Rng) -> f64 {
        match *self {
            Dist::Uniform { min, max } => min + (max - min) * r.uniform(),
            Dist::Normal { mean, sd, min, max } => (mean + sd * r.normal()).clamp(
                min.unwrap_or(f64::NEG_INFINITY),
                max.unwrap_or(f64::INFINITY),
            ),
            Dist::Constant { value } => value,
        }
    }

    fn check(&self, name: &str) -> Result<(), String> {
        let fin = |v: f64| v.is_finite();
        let ok = match *self {
            Dist::Uniform { min, max } => fin(min) && fin(max) && min <= max,
            Dist::Normal { mean, sd, min, max } => {
                fin(mean)
                    && fin(sd)
                    && sd >= 0.0
                    && min.is_none_or(fin)
                    && max.is_none_or(fin)
                    && min.zip(max).is_none_or(|(a, b)| a <= b)
            }
            Dist::Constant { value } => fin(value),
        };
        if ok {
            Ok(())
        } else {
            Err(format!(
                "{name}: bounds must be finite with min <= max and sd >= 0"
            ))
        }
    }

    fn within(&self, name: &str, lo: f64, hi: f64) -> Result<(), String> {
        let (a, b) = match *self {
            Dist::Uniform { min, max } => (min, max),
            Dist::Normal { min, max, mean, sd } => (
                min.unwrap_or(mean - 6.0 * sd),
                max.unwrap_or(mean + 6.0 * sd),
            ),
            Dist::Constant { value } => (value, value),
        };
        if a < lo || b > hi {
            return Err(format!(
                "{name}: values must lie in [{lo}, {hi}], the distribution reaches [{a}, {b}]"
            ));
        }
        Ok(())
    }
}

/// The encounter model: every parameter's distribution (defaults documented per field).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EncounterModel {
    /// Horizontal miss distance at the CPA, m (default uniform 0-600).
    pub hmd_m: Dist,
    /// Vertical miss distance at the CPA (intruder above is positive), m (uniform -150..150).
    pub vmd_m: Dist,
    /// Time from the start to the CPA, s (uniform 40-90).
    pub t_cpa_s: Dist,
    /// Intruder track minus ownship track, rad (uniform 0-2 pi).
    pub relative_heading_rad: Dist,
    /// Ownship speed, m/s (uniform 25-80).
    pub own_speed_m_s: Dist,
    /// Intruder speed, m/s (uniform 15-120).
    pub intruder_speed_m_s: Dist,
    /// Ownship vertical speed, m/s (constant 0).
    pub own_vertical_speed_m_s: Dist,
    /// Intruder vertical speed, m/s (normal 0, sd 1.5, within +-5).
    pub intruder_vertical_speed_m_s: Dist,
    /// Chance that the intruder manoeuvres (0.2).
    pub manoeuvre_probability: f64,
    /// When it starts, as a fraction of the time to the CPA (uniform 0.2-0.9).
    pub manoeuvre_time_fraction: Dist,
    /// A turning manoeuvre's heading change, deg, flown at 3 deg/s (uniform -90..90); half the
    /// manoeuvres are turns, half climbs or descents.
    pub manoeuvre_turn_deg: Dist,
    /// A vertical manoeuvre's new vertical speed, m/s (uniform -5..5).
    pub manoeuvre_vertical_speed_m_s: Dist,
    /// Weights of the intruder categories (powered 0.85, glider 0.1, balloon 0.05).
    pub category_weights: std::collections::BTreeMap<String, f64>,
    /// Ownship altitude at the CPA, m (1000).
    pub altitude_m: f64,
    /// Simulated time after the CPA, s (30).
    pub after_cpa_s: f64,
}

impl Default for EncounterModel {
    fn default() -> Self {
        Self {
            hmd_m: Dist::uniform(0.0, 600.0),
            vmd_m: Dist::uniform(-150.0, 150.0),
            t_cpa_s: Dist::uniform(40.0, 90.0),
            relative_heading_rad: Dist::uniform(0.0, TAU),
            own_speed_m_s: Dist::uniform(25.0, 80.0),
            intruder_speed_m_s: Dist::uniform(15.0, 120.0),
            own_vertical_speed_m_s: Dist::Constant { value: 0.0 },
            intruder_vertical_speed_m_s: Dist::Normal {
                mean: 0.0,
                sd: 1.5,
                min: Some(-5.0),
                max: Some(5.0),
            },
            manoeuvre_probability: 0.2,
            manoeuvre_time_fraction: Dist::uniform(0.2, 0.9),
            manoeuvre_turn_deg: Dist::uniform(-90.0, 90.0),
            manoeuvre_vertical_speed_m_s: Dist::uniform(-5.0, 5.0),
            category_weights: [
                ("powered".to_string(), 0.85),
                ("glider".to_string(), 0.1),
                ("balloon".to_string(), 0.05),
            ]
            .into_iter()
            .collect(),
            altitude_m: 1000.0,
            after_cpa_s: 30.0,
        }
    }
}

impl EncounterModel {
    /// Checks every distribution; the error names the parameter.
    pub fn validate(&self) -> Result<(), String> {
        for (n, d) in [
            ("hmd_m", &self.hmd_m),
            ("vmd_m", &self.vmd_m),
            ("t_cpa_s", &self.t_cpa_s),
            ("relative_heading_rad", &self.relative_heading_rad),
            ("own_speed_m_s", &self.own_speed_m_s),
            ("intruder_speed_m_s", &self.intruder_speed_m_s),
            ("own_vertical_speed_m_s", &self.own_vertical_speed_m_s),
            (
                "intruder_vertical_speed_m_s",
                &self.intruder_vertical_speed_m_s,
            ),
            ("manoeuvre_time_fraction", &self.manoeuvre_time_fraction),
            ("manoeuvre_turn_deg", &self.manoeuvre_turn_deg),
            (
                "manoeuvre_vertical_speed_m_s",
                &self.manoeuvre_vertical_speed_m_s,
            ),
        ] {
            d.check(n)?;
        }
        self.hmd_m.within("hmd_m", 0.0, 1e5)?;
        self.t_cpa_s.within("t_cpa_s", 5.0, 3600.0)?;
        self.own_speed_m_s.within("own_speed_m_s", 5.0, 300.0)?;
        self.intruder_speed_m_s
            .within("intruder_speed_m_s", 0.0, 300.0)?;
        self.manoeuvre_time_fraction
            .within("manoeuvre_time_fraction", 0.0, 1.0)?;
        if !(0.0..=1.0).contains(&self.manoeuvre_probability) {
            return Err("manoeuvre_probability: must be in [0, 1]".into());
        }
        if self.category_weights.is_empty() {
            return Err("category_weights: at least one category".into());
        }
        for (k, w) in &self.category_weights {
            if Category::from_name(k).is_none() {
                return Err(format!("category_weights: unknown category '{k}'"));
            }
            if !(w.is_finite() && *w >= 0.0) {
                return Err(format!(
                    "category_weights.{k}: must be a finite weight >= 0"
                ));
            }
        }
        if self.category_weights.values().sum::<f64>() <= 0.0 {
            return Err("category_weights: the weights add up to zero".into());
        }
        if !(self.altitude_m.is_finite() && self.after_cpa_s.is_finite() && self.after_cpa_s >= 0.0)
        {
            return Err("altitude_m and after_cpa_s must be finite, after_cpa_s >= 0".into());
        }
        Ok(())
    }
}

/// How an aircraft flies when nothing commands it.
#[derive(Clone, Debug, PartialEq)]
pub enum Mission {
    /// Straight, with an optional manoeuvre: at `t_s`, turn by `turn_rad` at 3 deg/s and/or set a
    /// new vertical speed.
    Straight {
        /// Start of the manoeuvre, s (infinity for none).
        t_s: f64,
        /// Heading change, rad.
        turn_rad: f64,
        /// New vertical speed, m/s.
        vertical_speed_m_s: Option<f64>,
    },
    /// Replays a recording: velocity samples every `dt_s` (the path follows from integrating them).
    Recorded {
        /// Sample spacing, s.
        dt_s: f64,
        /// Positions, m.
        pos_m: Vec<Vec3>,
        /// Track, rad; ground speed, m/s; vertical speed, m/s.
        trk_gs_vs: Vec<(f64, f64, f64)>,
    },
}

/// One aircraft's start.
#[derive(Clone, Debug, PartialEq)]
pub struct Start {
    /// Position, m.
    pub pos_m: Vec3,
    /// Heading, rad.
    pub heading_rad: f64,
    /// Ground speed, m/s.
    pub speed_m_s: f64,
    /// Vertical speed, m/s.
    pub vertical_speed_m_s: f64,
    /// What it does when not commanded.
    pub mission: Mission,
}

/// One encounter ready to fly.
#[derive(Clone, Debug, PartialEq)]
pub struct Encounter {
    /// Its index in the set.
    pub index: u64,
    /// The ownship.
    pub own: Start,
    /// The intruder.
    pub intruder: Start,
    /// The intruder's category.
    pub category: Category,
    /// Simulated time, s.
    pub duration_s: f64,
}

/// Encounter `index` of the set seeded with `seed`. The ownship flies north and reaches the
/// CPA at `(0, 0, altitude)` at `t_cpa`; the horizontal miss is perpendicular to the relative
/// velocity, on a random side, so the geometry really has its CPA there.
pub fn generate(model: &EncounterModel, seed: u64, index: u64) -> Encounter {
    let mut r = Rng::for_encounter(seed, index);
    let t = model.t_cpa_s.sample(&mut r);
    let hmd = model.hmd_m.sample(&mut r).max(0.0);
    let vmd = model.vmd_m.sample(&mut r);
    let dpsi = model.relative_heading_rad.sample(&mut r);
    let vo = model.own_speed_m_s.sample(&mut r);
    let vi = model.intruder_speed_m_s.sample(&mut r).max(0.0);
    let vzo = model.own_vertical_speed_m_s.sample(&mut r);
    let vzi = model.intruder_vertical_speed_m_s.sample(&mut r);
    let side = if r.uniform() < 0.5 { 1.0 } else { -1.0 };
    let own_v = heading_unit(0.0) * vo;
    let int_v = heading_unit(dpsi) * vi;
    let rel = int_v - own_v;
    let rel_h = rel.horizontal_norm();
    // perpendicular to the relative velocity (any direction if there is none)
    let perp = if rel_h > 1e-9 {
        Vec3::new(-rel.y / rel_h, rel.x / rel_h, 0.0)
    } else {
        Vec3::new(0.0, 1.0, 0.0)
    };
    let own_cpa = Vec3::new(0.0, 0.0, model.altitude_m);
    let int_cpa = own_cpa + perp * (side * hmd) + Vec3::new(0.0, 0.0, vmd);
    let own0 = own_cpa - own_v * t - Vec3::new(0.0, 0.0, vzo * t);
    let int0 = int_cpa - int_v * t - Vec3::new(0.0, 0.0, vzi * t);
    let manoeuvres = r.uniform() < model.manoeuvre_probability;
    let (tm, turn, vs) = if manoeuvres {
        let tm = model.manoeuvre_time_fraction.sample(&mut r) * t;
        if r.uniform() < 0.5 {
            (
                tm,
                model.manoeuvre_turn_deg.sample(&mut r).to_radians(),
                None,
            )
        } else {
            (
                tm,
                0.0,
                Some(model.manoeuvre_vertical_speed_m_s.sample(&mut r)),
            )
        }
    } else {
        (f64::INFINITY, 0.0, None)
    };
    let total: f64 = model.category_weights.values().sum();
    let mut pick = r.uniform() * total;
    let mut category = Category::Powered;
    for (name, w) in &model.category_weights {
        category = Category::from_name(name).unwrap_or(Category::Powered);
        if pick < *w {
            break;
        }
        pick -= w;
    }
    Encounter {
        index,
        own: Start {
            pos_m: own0,
            heading_rad: 0.0,
            speed_m_s: vo,
            vertical_speed_m_s: vzo,
            mission: Mission::Straight {
                t_s: f64::INFINITY,
                turn_rad: 0.0,
                vertical_speed_m_s: None,
            },
        },
        intruder: Start {
            pos_m: int0,
            heading_rad: wrap_two_pi(dpsi),
            speed_m_s: vi,
            vertical_speed_m_s: vzi,
            mission: Mission::Straight {
                t_s: tm,
                turn_rad: turn,
                vertical_speed_m_s: vs,
            },
        },
        category,
        duration_s: t + model.after_cpa_s,
    }
}

/// A recorded encounter file that cannot be read: the file, the line and what is wrong.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{path}:{line}: {reason}")]
pub struct RecordedError {
    /// The file.
    pub path: String,
    /// The line (1-based; 0 for the whole file).
    pub line: usize,
    /// What is wrong.
    pub reason: String,
}

/// One recorded row: time (s), position (m), track (rad), ground speed and vertical speed (m/s).
type Row = (f64, Vec3, f64, f64, f64);

/// Reads a recorded encounter: a DAIDALUS-style table as [`vfrcas_formats::daa::read`] reads it,
/// such as the MIT Lincoln Laboratory files of `data/encounters/` (a header
/// `NAME, east, north, alt, trk, gs, vs, time`, a units line `[ft] [ft] [ft] [rad] [ftps]
/// [ftps] [s]`, then one row per aircraft per time step). Columns may come in any order and in
/// any units the reader knows; positions must be local (`east north alt` or `sx sy sz`): a
/// geodetic file has no reference point here. Exactly two aircraft with the same regular time
/// steps; the ownship is the aircraft named `OWNSHIP` (else the first), the intruder the
/// other one. Units become SI; east/north become our y/x.
pub fn read_recorded(text: &str, path: &str, index: u64) -> Result<Encounter, RecordedError> {
    let err = |line: usize, reason: String| RecordedError {
        path: path.into(),
        line,
        reason,
    };
    let file = vfrcas_formats::daa::read(text, path).map_err(|e| RecordedError {
        path: e.path,
        line: e.line,
        reason: e.reason,
    })?;
    if let Some(third) = file.aircraft.get(2) {
        return Err(err(
            third.samples.first().map_or(0, |s| s.line),
            format!("a third aircraft '{}': an encounter has two", third.name),
        ));
    }
    let mut tracks: Vec<(String, Vec<Row>)> = Vec::with_capacity(2);
    for t in &file.aircraft {
        let mut rows = Vec::with_capacity(t.samples.len());
        for s in &t.samples {
            let Some(pos) = s.pos.local_m() else {
                return Err(err(
                    s.line,
                    "positions must be local (east north alt, or sx sy sz), not lat/lon: a \
                     recorded encounter has no reference point"
                        .into(),
                ));
            };
            let (trk, gs, vs) = s.vel.trk_gs_vs();
            rows.push((s.t_s, pos, trk, gs, vs));
        }
        tracks.push((t.name.clone(), rows));
    }
    if tracks.len() != 2 {
        return Err(err(
            0,
            format!("an encounter has two aircraft, found {}", tracks.len()),
        ));
    }
    let own_i = tracks
        .iter()
        .position(|t| t.0.eq_ignore_ascii_case("ownship"))
        .unwrap_or(0);
    let (own, intr) = (&tracks[own_i].1, &tracks[1 - own_i].1);
    if own.len() < 2 || intr.len() != own.len() {
        return Err(err(
            0,
            format!(
                "the two aircraft need the same number of rows, at least 2 (got {} and {})",
                own.len(),
                intr.len()
            ),
        ));
    }
    let dt = own[1].0 - own[0].0;
    for w in own.windows(2) {
        if ((w[1].0 - w[0].0) - dt).abs() > 1e-6 {
            return Err(err(
                0,
                format!(
                    "time steps must be regular: {dt} s, then {} s at {} s",
                    w[1].0 - w[0].0,
                    w[0].0
                ),
            ));
        }
    }
    let start = |rows: &Vec<Row>| Start {
        pos_m: rows[0].1,
        heading_rad: rows[0].2,
        speed_m_s: rows[0].3,
        vertical_speed_m_s: rows[0].4,
        mission: Mission::Recorded {
            dt_s: dt,
            pos_m: rows.iter().map(|r| r.1).collect(),
            trk_gs_vs: rows.iter().map(|r| (r.2, r.3, r.4)).collect(),
        },
    };
    Ok(Encounter {
        index,
        own: start(own),
        intruder: start(intr),
        category: Category::Powered,
        duration_s: own[own.len() - 1].0 - own[0].0,
    })
}

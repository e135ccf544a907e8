//! The Section 7 planner from Python, for a loop of one's own (a JSBSim aircraft, a simulator):
//! vfrcas-sim's `Pilot`, the planner that tracks a mission line around obstacles and, with a
//! DMS, tracks the DMS's manoeuvre profiles instead while one is flown (the paper's
//! conclusion). Positions are m in x north, y east, z up; headings rad from north, clockwise.

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use serde::Deserialize;
use std::sync::Mutex;
use vfrcas_core::geometry::Vec3;
use vfrcas_core::pointmass::{PmState, PointMassParams};
use vfrcas_core::traffic::{AircraftState, Category, Intruder};
use vfrcas_planner::cost::Obstacle;
use vfrcas_planner::planner::{Line, PlannerConfig};
use vfrcas_sim::pilot::Pilot;

use crate::{category, from_json};

/// A state as Python gives it: eq. 30's position, flight-path angle, heading and airspeed.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct StateIn {
    pos_m: [f64; 3],
    speed_m_s: f64,
    heading_rad: f64,
    #[serde(default)]
    flight_path_rad: f64,
}

impl From<StateIn> for PmState {
    fn from(s: StateIn) -> Self {
        PmState {
            pos_m: Vec3::from_array(s.pos_m),
            flight_path_rad: s.flight_path_rad,
            heading_rad: s.heading_rad,
            speed_m_s: s.speed_m_s,
        }
    }
}

/// The mission: a straight line at constant velocity, where it is at t = 0.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LineIn {
    start_m: [f64; 3],
    vel_m_s: [f64; 3],
}

/// A sphere to keep out of: where it is now, its velocity (default at rest), its radius.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ObstacleIn {
    center_m: [f64; 3],
    radius_m: f64,
    #[serde(default)]
    vel_m_s: [f64; 3],
}

/// Traffic for the DMS, as in `advise`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct IntruderIn {
    id: String,
    pos_m: [f64; 3],
    vel_m_s: [f64; 3],
    #[serde(default)]
    category: Option<String>,
}

/// The planner (and optionally the DMS) of one UAV.
#[pyclass(module = "vfrcas._vfrcas")]
pub struct PlannerSession {
    /// In a mutex only to make the class `Sync`; reached with `get_mut`.
    pilot: Mutex<Pilot>,
}

impl PlannerSession {
    fn pilot(&mut self) -> &mut Pilot {
        self.pilot
            .get_mut()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }
}

#[pymethods]
impl PlannerSession {
    /// `config`: the planner's settings as JSON text (the `[planner]` keys of a planner
    /// scenario), or None for the paper's. `aircraft`: `"aerosonde"` or the point-mass
    /// parameters as JSON text. `initial`: the state it starts in (JSON). `dms`: a DMS
    /// configuration (TOML or JSON text, `dms_format`) to run the DMS too, or None.
    #[new]
    #[pyo3(signature = (initial, config=None, aircraft="aerosonde", dms=None, dms_format="toml"))]
    fn new(
        initial: &str,
        config: Option<&str>,
        aircraft: &str,
        dms: Option<&str>,
        dms_format: &str,
    ) -> PyResult<Self> {
        let cfg: PlannerConfig = match config {
            Some(t) => from_json(t, "config")?,
            None => PlannerConfig::default(),
        };
        let params = if aircraft == "aerosonde" {
            PointMassParams::aerosonde()
        } else if aircraft.trim_start().starts_with('{') {
            from_json(aircraft, "aircraft")?
        } else {
            return Err(PyValueError::new_err(format!(
                "aircraft: unknown aircraft {aircraft:?}; give \"aerosonde\" or the point-mass parameters"
            )));
        };
        let initial: PmState = from_json::<StateIn>(initial, "initial")?.into();
        let dms = match dms {
            Some(t) => Some(crate::config_from(Some(t), dms_format)?),
            None => None,
        };
        let pilot =
            Pilot::new(cfg, params, dms.as_ref(), &initial).map_err(PyValueError::new_err)?;
        Ok(Self {
            pilot: Mutex::new(pilot),
        })
    }

    /// One DMS cycle (nothing without a DMS) from `state` against `intruders` (JSON list).
    fn dms_cycle(&mut self, t_s: f64, state: &str, intruders: &str) -> PyResult<()> {
        let state: PmState = from_json::<StateIn>(state, "state")?.into();
        let list: Vec<IntruderIn> = from_json(intruders, "intruders")?;
        let mut traffic = Vec::with_capacity(list.len());
        for (k, i) in list.into_iter().enumerate() {
            let category = match i.category.as_deref() {
                None => Category::Powered,
                Some(name) => category(name, &format!("intruders[{k}].category"))?,
            };
            traffic.push(Intruder {
                id: i.id,
                state: AircraftState {
                    pos_m: Vec3::from_array(i.pos_m),
                    vel_m_s: Vec3::from_array(i.vel_m_s),
                },
                category,
            });
        }
        self.pilot()
            .dms_cycle(t_s, &state, &traffic)
            .map_err(PyValueError::new_err)
    }

    /// One re-planning cycle from `state`, tracking `mission` (or the DMS's manoeuvre while
    /// one is flown) around `obstacles` (JSON list); the report as JSON text.
    fn replan(
        &mut self,
        py: Python<'_>,
        t_s: f64,
        state: &str,
        mission: &str,
        obstacles: &str,
    ) -> PyResult<String> {
        let state: PmState = from_json::<StateIn>(state, "state")?.into();
        let m: LineIn = from_json(mission, "mission")?;
        let mission = Line {
            start_m: Vec3::from_array(m.start_m),
            vel_m_s: Vec3::from_array(m.vel_m_s),
        };
        let obstacles: Vec<Obstacle> = from_json::<Vec<ObstacleIn>>(obstacles, "obstacles")?
            .into_iter()
            .map(|o| Obstacle {
                center_m: Vec3::from_array(o.center_m),
                vel_m_s: Vec3::from_array(o.vel_m_s),
                radius_m: o.radius_m,
            })
            .collect();
        let pilot = self.pilot();
        let report = py
            .detach(|| pilot.replan(t_s, &state, &mission, &obstacles))
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        serde_json::to_string(&report).map_err(|e| PyValueError::new_err(e.to_string()))
    }

    /// The inputs for the next `dt_s` from the plan in force: (bank rad, thrust N, load
    /// factor), the bank moved towards the plan's within the bank-rate limit.
    fn command(&mut self, t_s: f64, dt_s: f64) -> PyResult<(f64, f64, f64)> {
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return Err(PyValueError::new_err(format!(
                "dt_s: must be positive, got {dt_s}"
            )));
        }
        let u = self.pilot().command(t_s, dt_s);
        Ok((u.bank_rad, u.thrust_n, u.load_factor))
    }

    /// The DMS's latest advisory (`none` without a DMS) and whether a DMS manoeuvre is the
    /// planner's reference now.
    fn status(&mut self) -> (&'static str, bool) {
        let p = self.pilot();
        (p.last_ra().name(), p.following_manoeuvre())
    }

    /// The aircraft's point-mass parameters, as JSON text.
    fn aircraft_json(&mut self) -> PyResult<String> {
        serde_json::to_string(self.pilot().planner().aircraft())
            .map_err(|e| PyValueError::new_err(e.to_string()))
    }

    /// The planner's settings in force, as JSON text.
    fn config_json(&mut self) -> PyResult<String> {
        serde_json::to_string(self.pilot().planner().config())
            .map_err(|e| PyValueError::new_err(e.to_string()))
    }

    /// The advisory changes so far: (t_s, intruder, encounter, advisory).
    fn advisories(&mut self) -> Vec<(f64, String, String, String)> {
        self.pilot().advisories.clone()
    }

    /// The DMS manoeuvres handed to the planner so far: (t_s, kind, intruder).
    fn manoeuvres(&mut self) -> Vec<(f64, String, String)> {
        self.pilot().manoeuvres.clone()
    }
}

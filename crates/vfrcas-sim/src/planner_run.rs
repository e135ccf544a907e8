//! Closed loop with the local trajectory planner (Section 8): every re-planning period the
//! planner solves from the aircraft's actual state; between re-plans the flatness inverse of the
//! plan gives bank, thrust and load factor, which drive the point-mass model (eq. 30, RK4) through
//! a bank-rate limit, so tracking errors are real.

use crate::pilot::Pilot;
use serde::Deserialize;
use thiserror::Error;
use vfrcas_core::dms::DmsConfig;
use vfrcas_core::geometry::{heading_unit, Vec3};
use vfrcas_core::pointmass::{step_rk4, PmInput, PmState, PointMassParams};
use vfrcas_core::traffic::{AircraftState, Category, Intruder};
use vfrcas_planner::cost::Obstacle;
use vfrcas_planner::planner::{Line, PlanReport, PlannerConfig, PlannerError};

/// The UAV flown by the planner.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UavSpec {
    /// Initial position, m.
    pub pos_m: [f64; 3],
    /// Initial speed, m/s.
    pub speed_m_s: f64,
    /// Initial heading, rad.
    #[serde(default)]
    pub heading_rad: f64,
    /// Initial flight-path angle, rad.
    #[serde(default)]
    pub flight_path_rad: f64,
    /// `aerosonde` (the default), or give `params`.
    #[serde(default = "aerosonde_name")]
    pub aircraft: String,
    /// A full parameter set instead of a named one.
    pub params: Option<PointMassParams>,
}

fn aerosonde_name() -> String {
    "aerosonde".into()
}

/// The global trajectory: straight and level.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GlobalSpec {
    /// A point on it at `t = 0`, m.
    pub start_m: [f64; 3],
    /// Heading, rad.
    #[serde(default)]
    pub heading_rad: f64,
    /// Speed, m/s.
    pub speed_m_s: f64,
}

/// A static sphere, known only once within `popup_range_m` of the UAV (a pop-up obstacle).
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StaticSpec {
    /// Centre, m.
    pub center_m: [f64; 3],
    /// Radius, m.
    pub radius_m: f64,
    /// Sensor range at which it pops up, m (infinite: known from the start).
    pub popup_range_m: Option<f64>,
}

/// An intruder flying straight, with a protection sphere around it.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IntruderSpec {
    /// Identifier.
    pub id: String,
    /// Initial position, m.
    pub pos_m: [f64; 3],
    /// Heading, rad.
    #[serde(default)]
    pub heading_rad: f64,
    /// Speed, m/s.
    pub speed_m_s: f64,
    /// Protection-zone radius, m.
    pub protection_radius_m: f64,
}

/// What the run must show.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlannerExpect {
    /// No obstacle or protection zone is entered.
    #[serde(default)]
    pub no_zone_entered: bool,
    /// Horizontal distance from the global track at the end below this, m.
    pub final_cross_track_below_m: Option<f64>,
    /// Vertical distance from the global track at the end below this, m.
    pub final_vertical_offset_below_m: Option<f64>,
    /// Bank and load factor stay inside the aircraft's limits.
    #[serde(default)]
    pub within_limits: bool,
    /// The DMS starts a manoeuvre of this kind, whose profile the planner tracks.
    pub dms_manoeuvre: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    #[allow(dead_code)]
    kind: String,
    name: String,
    #[serde(default)]
    description: String,
    #[serde(default)]
    paper: String,
    duration_s: f64,
    #[serde(default = "dt")]
    dt_s: f64,
    #[serde(default)]
    planner: PlannerConfig,
    uav: UavSpec,
    global: GlobalSpec,
    #[serde(default)]
    obstacle: Vec<StaticSpec>,
    #[serde(default)]
    intruder: Vec<IntruderSpec>,
    #[serde(default)]
    expect: PlannerExpect,
    dms: Option<DmsConfig>,
}

fn dt() -> f64 {
    0.02
}

/// A checked planner scenario.
#[derive(Clone, Debug, PartialEq)]
pub struct PlannerScenario {
    /// Name.
    pub name: String,
    /// What it shows.
    pub description: String,
    /// The paper's section.
    pub paper: String,
    /// Simulated time, s.
    pub duration_s: f64,
    /// Integration step, s.
    pub dt_s: f64,
    /// Planner settings.
    pub planner: PlannerConfig,
    /// The aircraft.
    pub params: PointMassParams,
    /// Initial state.
    pub initial: PmState,
    /// Global trajectory.
    pub global: Line,
    /// Static obstacles.
    pub obstacles: Vec<StaticSpec>,
    /// Intruders.
    pub intruders: Vec<IntruderSpec>,
    /// Expectations.
    pub expect: PlannerExpect,
    /// With a `[dms]` table the UAV also runs the decision-making system on the intruders, and
    /// a manoeuvre it starts becomes the planner's global trajectory (the paper's conclusion).
    pub dms: Option<DmsConfig>,
}

/// A planner scenario that cannot be run, or a run that failed.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum PlannerScenarioError {
    /// Not TOML or not a planner scenario.
    #[error("{path}: {message}")]
    Parse {
        /// The file.
        path: String,
        /// What is wrong, with line and column.
        message: String,
    },
    /// A value out of range.
    #[error("{path}: {field}: {reason}")]
    Invalid {
        /// The file.
        path: String,
        /// Which value.
        field: String,
        /// Why.
        reason: String,
    },
    /// The planner refused.
    #[error("{path}: at t = {t_s:.1} s: {error}")]
    Planner {
        /// The file.
        path: String,
        /// When.
        t_s: f64,
        /// What it said.
        error: PlannerError,
    },
}

/// Parses a planner scenario (`kind = "planner"`).
pub fn parse(text: &str, origin: &str) -> Result<PlannerScenario, PlannerScenarioError> {
    let f: File = toml::from_str(text).map_err(|e| PlannerScenarioError::Parse {
        path: origin.into(),
        message: e.to_string().trim_end().into(),
    })?;
    let bad = |field: &str, reason: String| PlannerScenarioError::Invalid {
        path: origin.into(),
        field: field.into(),
        reason,
    };
    let pos = |v: f64| v.is_finite() && v > 0.0;
    if !pos(f.duration_s) || !pos(f.dt_s) || f.duration_s / f.dt_s > 5e6 {
        return Err(bad(
            "duration_s",
            "duration_s and dt_s must be positive, with at most 5e6 steps".into(),
        ));
    }
    f.planner
        .validate()
        .map_err(|e| bad("planner", e.to_string()))?;
    let params = match (&f.uav.params, f.uav.aircraft.as_str()) {
        (Some(p), _) => p.clone(),
        (None, "aerosonde") => PointMassParams::aerosonde(),
        (None, other) => {
            return Err(bad(
                "uav.aircraft",
                format!("unknown aircraft '{other}'; give `aerosonde` or a [uav.params] table"),
            ))
        }
    };
    params
        .validate()
        .map_err(|e| bad("uav.params", e.to_string()))?;
    let u = &f.uav;
    if u.pos_m.iter().any(|c| !c.is_finite())
        || !u.heading_rad.is_finite()
        || !u.flight_path_rad.is_finite()
    {
        return Err(bad(
            "uav",
            "position, heading and flight-path angle must be finite".into(),
        ));
    }
    if !(u.speed_m_s >= params.speed_min_m_s && u.speed_m_s <= params.speed_max_m_s) {
        return Err(bad(
            "uav.speed_m_s",
            format!(
                "{} m/s is outside the aircraft's {}-{} m/s",
                u.speed_m_s, params.speed_min_m_s, params.speed_max_m_s
            ),
        ));
    }
    if !(pos(f.global.speed_m_s)
        && f.global.start_m.iter().all(|c| c.is_finite())
        && f.global.heading_rad.is_finite())
    {
        return Err(bad(
            "global",
            "start, heading and a positive speed must be finite".into(),
        ));
    }
    for (k, o) in f.obstacle.iter().enumerate() {
        if !(pos(o.radius_m)
            && o.center_m.iter().all(|c| c.is_finite())
            && o.popup_range_m.is_none_or(pos))
        {
            return Err(bad(
                &format!("obstacle[{k}]"),
                "centre must be finite, radius and popup_range_m positive".into(),
            ));
        }
        if (Vec3::from_array(u.pos_m) - Vec3::from_array(o.center_m)).norm() <= o.radius_m {
            return Err(bad(
                &format!("obstacle[{k}]"),
                "the UAV starts inside it".into(),
            ));
        }
    }
    for (k, i) in f.intruder.iter().enumerate() {
        if !(pos(i.protection_radius_m)
            && i.pos_m.iter().all(|c| c.is_finite())
            && i.speed_m_s.is_finite()
            && i.speed_m_s >= 0.0
            && i.heading_rad.is_finite())
        {
            return Err(bad(
                &format!("intruder[{k}]"),
                "position, heading, speed >= 0 and a positive protection radius are needed".into(),
            ));
        }
    }
    Ok(PlannerScenario {
        name: f.name,
        description: f.description,
        paper: f.paper,
        duration_s: f.duration_s,
        dt_s: f.dt_s,
        planner: f.planner,
        params,
        initial: PmState {
            pos_m: Vec3::from_array(u.pos_m),
            flight_path_rad: u.flight_path_rad,
            heading_rad: u.heading_rad,
            speed_m_s: u.speed_m_s,
        },
        global: Line::level(
            Vec3::from_array(f.global.start_m),
            f.global.heading_rad,
            f.global.speed_m_s,
        ),
        obstacles: f.obstacle,
        intruders: f.intruder,
        expect: f.expect,
        dms: f.dms,
    })
}

/// One recorded step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlannerSample {
    /// Time, s.
    pub t_s: f64,
    /// The UAV's state.
    pub state: PmState,
    /// The inputs flown.
    pub input: PmInput,
    /// Intruders' positions, m (first 4).
    pub intruders_m: [Vec3; 4],
}

/// The result of a planner run.
#[derive(Clone, Debug, PartialEq)]
pub struct PlannerRun {
    /// Every step.
    pub samples: Vec<PlannerSample>,
    /// Every re-plan.
    pub replans: Vec<PlanReport>,
    /// Per obstacle then per intruder: (name, smallest surface distance in m, time in s).
    pub clearances: Vec<(String, f64, f64)>,
    /// Largest bank magnitude, rad.
    pub max_bank_rad: f64,
    /// Largest load factor.
    pub max_load_factor: f64,
    /// Horizontal distance from the global track at the end, m.
    pub final_cross_track_m: f64,
    /// Vertical distance from the global track at the end, m.
    pub final_vertical_offset_m: f64,
    /// The expectations, checked.
    pub checks: Vec<crate::results::Check>,
    /// DMS manoeuvres started: (time, kind, intruder).
    pub dms_manoeuvres: Vec<(f64, String, String)>,
    /// DMS advisory changes: (time, intruder, encounter, advisory).
    pub dms_advisories: Vec<(f64, String, String, String)>,
}

/// Runs a planner scenario.
pub fn run(s: &PlannerScenario) -> Result<PlannerRun, PlannerScenarioError> {
    let err = |t_s: f64, error: PlannerError| PlannerScenarioError::Planner {
        path: s.name.clone(),
        t_s,
        error,
    };
    let invalid = |field: String, reason: String| PlannerScenarioError::Invalid {
        path: s.name.clone(),
        field,
        reason,
    };
    let mut pilot = Pilot::new(
        s.planner.clone(),
        s.params.clone(),
        s.dms.as_ref(),
        &s.initial,
    )
    .map_err(|e| invalid("planner".into(), e))?;
    let p = &s.params;
    let mut state = s.initial;
    let mut known = vec![false; s.obstacles.len()];
    let steps = (s.duration_s / s.dt_s).round() as usize;
    let every = ((s.planner.replan_period_s / s.dt_s).round() as usize).max(1);
    let dms_every = ((0.2 / s.dt_s).round() as usize).max(1);
    let mut run = PlannerRun {
        samples: Vec::with_capacity(steps + 1),
        replans: Vec::new(),
        clearances: Vec::new(),
        max_bank_rad: 0.0,
        max_load_factor: 0.0,
        final_cross_track_m: 0.0,
        final_vertical_offset_m: 0.0,
        checks: Vec::new(),
        dms_manoeuvres: Vec::new(),
        dms_advisories: Vec::new(),
    };
    let mut clear: Vec<(String, f64, f64)> = s
        .obstacles
        .iter()
        .enumerate()
        .map(|(k, _)| (format!("obstacle {k}"), f64::INFINITY, 0.0))
        .chain(
            s.intruders
                .iter()
                .map(|i| (i.id.clone(), f64::INFINITY, 0.0)),
        )
        .collect();
    let intruder_at = |i: &IntruderSpec, t: f64| {
        Vec3::from_array(i.pos_m) + heading_unit(i.heading_rad) * (i.speed_m_s * t)
    };
    for k in 0..=steps {
        let t = k as f64 * s.dt_s;
        for (j, o) in s.obstacles.iter().enumerate() {
            let d = (state.pos_m - Vec3::from_array(o.center_m)).norm();
            known[j] |= o.popup_range_m.is_none_or(|r| d <= r + o.radius_m);
        }
        if k % dms_every == 0 {
            let traffic: Vec<Intruder> = s
                .intruders
                .iter()
                .map(|i| Intruder {
                    id: i.id.clone(),
                    state: AircraftState {
                        pos_m: intruder_at(i, t),
                        vel_m_s: heading_unit(i.heading_rad) * i.speed_m_s,
                    },
                    category: Category::Powered,
                })
                .collect();
            pilot
                .dms_cycle(t, &state, &traffic)
                .map_err(|e| invalid("dms".into(), e))?;
        }
        if k % every == 0 {
            let mut obstacles: Vec<Obstacle> = s
                .obstacles
                .iter()
                .zip(&known)
                .filter(|(_, k)| **k)
                .map(|(o, _)| Obstacle {
                    center_m: Vec3::from_array(o.center_m),
                    vel_m_s: Vec3::ZERO,
                    radius_m: o.radius_m,
                })
                .collect();
            obstacles.extend(s.intruders.iter().map(|i| Obstacle {
                center_m: intruder_at(i, t),
                vel_m_s: heading_unit(i.heading_rad) * i.speed_m_s,
                radius_m: i.protection_radius_m,
            }));
            let report = pilot
                .replan(t, &state, &s.global, &obstacles)
                .map_err(|e| err(t, e))?;
            run.replans.push(report);
        }
        let input = pilot.command(t, s.dt_s);
        let mut pos_int = [Vec3::ZERO; 4];
        for (j, i) in s.intruders.iter().enumerate() {
            let q = intruder_at(i, t);
            if j < 4 {
                pos_int[j] = q;
            }
            let d = (state.pos_m - q).norm() - i.protection_radius_m;
            let c = &mut clear[s.obstacles.len() + j];
            if d < c.1 {
                *c = (c.0.clone(), d, t);
            }
        }
        for (j, o) in s.obstacles.iter().enumerate() {
            let d = (state.pos_m - Vec3::from_array(o.center_m)).norm() - o.radius_m;
            if d < clear[j].1 {
                clear[j].1 = d;
                clear[j].2 = t;
            }
        }
        run.max_bank_rad = run.max_bank_rad.max(input.bank_rad.abs());
        run.max_load_factor = run.max_load_factor.max(input.load_factor);
        run.samples.push(PlannerSample {
            t_s: t,
            state,
            input,
            intruders_m: pos_int,
        });
        state = step_rk4(p, &state, &input, s.dt_s);
    }
    let last = run.samples.last().map(|x| x.state).unwrap_or(state);
    run.final_cross_track_m = s.global.cross_track_m(last.pos_m);
    run.final_vertical_offset_m = last.pos_m.z - s.global.start_m.z;
    run.clearances = clear;
    run.dms_advisories = std::mem::take(&mut pilot.advisories);
    run.dms_manoeuvres = std::mem::take(&mut pilot.manoeuvres);
    run.checks = checks(s, &run);
    Ok(run)
}

fn checks(s: &PlannerScenario, r: &PlannerRun) -> Vec<crate::results::Check> {
    use crate::results::Check;
    let mut c = Vec::new();
    let e = &s.expect;
    if e.no_zone_entered {
        for (name, d, t) in &r.clearances {
            c.push(Check {
                what: format!("{name} is not entered"),
                ok: *d > 0.0,
                detail: format!("closest {d:.1} m outside its surface at t = {t:.1} s"),
            });
        }
    }
    if let Some(lim) = e.final_cross_track_below_m {
        c.push(Check {
            what: format!("back within {lim} m of the global track"),
            ok: r.final_cross_track_m.abs() < lim,
            detail: format!("{:.2} m", r.final_cross_track_m),
        });
    }
    if let Some(lim) = e.final_vertical_offset_below_m {
        c.push(Check {
            what: format!("back within {lim} m of the global altitude"),
            ok: r.final_vertical_offset_m.abs() < lim,
            detail: format!("{:.2} m", r.final_vertical_offset_m),
        });
    }
    if let Some(kind) = &e.dms_manoeuvre {
        let got = r.dms_manoeuvres.first();
        c.push(Check {
            what: format!("the DMS starts a {kind} manoeuvre that the planner tracks"),
            ok: got.is_some_and(|m| &m.1 == kind),
            detail: got.map_or("none".into(), |m| {
                format!("{} at t = {:.1} s for {}", m.1, m.0, m.2)
            }),
        });
    }
    if e.within_limits {
        let p = &s.params;
        c.push(Check {
            what: "bank within its limit".into(),
            ok: r.max_bank_rad <= p.bank_max_rad + 1e-9,
            detail: format!("max {:.3} rad of {:.3}", r.max_bank_rad, p.bank_max_rad),
        });
        c.push(Check {
            what: "load factor within its limits".into(),
            ok: r.max_load_factor <= p.load_factor_max + 1e-9,
            detail: format!("max {:.2} of {:.2}", r.max_load_factor, p.load_factor_max),
        });
        let infeasible = r.replans.iter().filter(|x| !x.feasible).count();
        c.push(Check {
            what: "every plan kept is inside the hard limits".into(),
            ok: infeasible == 0,
            detail: format!(
                "{infeasible} of {} re-plans found nothing feasible",
                r.replans.len()
            ),
        });
    }
    c
}

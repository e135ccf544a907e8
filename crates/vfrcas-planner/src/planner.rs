//! The receding-horizon planner (Section 7): every re-planning cycle it starts from the
//! aircraft's state, tries the 27 candidate trajectories of eq. 42 and the previous plan, lets
//! L-BFGS improve the cheapest, and keeps the plan only if the inverse dynamics (eq. 32-38) stay
//! inside every hard limit over the horizon.

use crate::cost::{Obstacle, Problem, Weights, Yukawa, OBSTACLE_PENALTY, PERFORMANCE_PENALTY};
use crate::solver::{Bfgs, InverseHessian, Outcome, Report, Settings};
use crate::trajectory::{Horizon, Start, N_VARS};
use serde::{Deserialize, Serialize};
use std::time::{Duration, Instant};
use thiserror::Error;
use vfrcas_core::geometry::{heading_unit, Vec3};
use vfrcas_core::pointmass::{
    clamp_input, derivatives, inverse, FlatOutputs, PmInput, PmState, PointMassParams,
};

/// Starts are ranked on every 5th sample of the cost.
const RANK_STRIDE: usize = 5;

/// Settings of the planner; defaults are the paper's Section 8.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlannerConfig {
    /// Horizon `t_h`, s.
    pub horizon_s: f64,
    /// Sample time `T_s` of the cost's points, s (`n = t_h / T_s`).
    pub sample_time_s: f64,
    /// Re-planning period, s.
    pub replan_period_s: f64,
    /// Eq. 41 weights.
    pub weights: Weights,
    /// Performance-margin penalty (eq. 40, margins in percent).
    pub performance_penalty: Yukawa,
    /// Obstacle penalty (surface distance in metres).
    pub obstacle_penalty: Yukawa,
    /// Solver iteration budget per re-plan.
    pub max_iterations: usize,
    /// Solver time budget per re-plan, ms: a watchdog for a real-time loop. The iteration budget
    /// and the tolerance end normal solves, so results do not depend on the machine's speed.
    pub time_budget_ms: f64,
    /// The solver stops when an iteration improves the cost by less than this fraction.
    pub tolerance: f64,
    /// Try the 27 candidates of eq. 42 before solving.
    pub candidates: bool,
    /// Each candidate applies its {min, current, max} inputs for this long, then flies on with
    /// the current inputs, s. Held over the whole horizon, extreme banks are circles that never
    /// win; held briefly, they are the turns and climbs the solver needs to leave a symmetric
    /// local minimum (a head-on obstacle dead ahead).
    pub candidate_hold_s: f64,
    /// The gradient the solver uses: `analytic` (exact, forward-mode) or `finite_difference`
    /// (central differences, 24 more cost evaluations per gradient: the stand-in for a solver
    /// without an analytic gradient, as in the benchmark against the paper's fminunc).
    pub gradient: Gradient,
}

/// Which gradient the solver uses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Gradient {
    /// Exact.
    #[default]
    Analytic,
    /// Central finite differences.
    FiniteDifference,
}

impl Default for PlannerConfig {
    fn default() -> Self {
        Self {
            horizon_s: 20.0,
            sample_time_s: 0.2,
            replan_period_s: 2.0,
            weights: Weights::default(),
            performance_penalty: PERFORMANCE_PENALTY,
            obstacle_penalty: OBSTACLE_PENALTY,
            max_iterations: 40,
            time_budget_ms: 500.0,
            tolerance: 1e-6,
            candidates: true,
            candidate_hold_s: 1.0,
            gradient: Gradient::Analytic,
        }
    }
}

/// A configuration or a state the planner cannot work with.
#[derive(Clone, Debug, Error, PartialEq)]
#[non_exhaustive]
pub enum PlannerError {
    /// A setting out of range.
    #[error("planner.{field}: {reason}")]
    Config {
        /// Which.
        field: &'static str,
        /// Why.
        reason: String,
    },
    /// The aircraft's parameters are out of range.
    #[error("aircraft: {0}")]
    Aircraft(String),
    /// The state to plan from is unusable.
    #[error("state: {0}")]
    State(String),
    /// An obstacle is unusable.
    #[error("obstacles[{index}]: {reason}")]
    Obstacle {
        /// Which.
        index: usize,
        /// Why.
        reason: String,
    },
}

impl PlannerConfig {
    /// Checks the settings; the error names the field.
    pub fn validate(&self) -> Result<(), PlannerError> {
        let bad = |field, reason: String| Err(PlannerError::Config { field, reason });
        let pos = |v: f64| v.is_finite() && v > 0.0;
        if !pos(self.horizon_s) {
            return bad(
                "horizon_s",
                format!("must be positive, got {}", self.horizon_s),
            );
        }
        if !pos(self.sample_time_s) {
            return bad(
                "sample_time_s",
                format!("must be positive, got {}", self.sample_time_s),
            );
        }
        let n = self.horizon_s / self.sample_time_s;
        if !(7.0..=2000.0).contains(&n) {
            return bad(
                "sample_time_s",
                format!("gives {n:.0} points over the horizon; 7 to 2000 are usable"),
            );
        }
        if !pos(self.replan_period_s) || self.replan_period_s > self.horizon_s {
            return bad(
                "replan_period_s",
                format!(
                    "must be positive and at most the horizon, got {}",
                    self.replan_period_s
                ),
            );
        }
        if !(self.tolerance.is_finite() && self.tolerance >= 0.0) {
            return bad(
                "tolerance",
                format!("must be a finite number >= 0, got {}", self.tolerance),
            );
        }
        if !(self.candidate_hold_s.is_finite() && self.candidate_hold_s >= 0.0) {
            return bad(
                "candidate_hold_s",
                format!(
                    "must be a finite number >= 0, got {}",
                    self.candidate_hold_s
                ),
            );
        }
        if self.max_iterations == 0 {
            return bad("max_iterations", "must be at least 1".into());
        }
        if !pos(self.time_budget_ms) {
            return bad(
                "time_budget_ms",
                format!("must be positive, got {}", self.time_budget_ms),
            );
        }
        for (f, y) in [
            ("performance_penalty", self.performance_penalty),
            ("obstacle_penalty", self.obstacle_penalty),
        ] {
            if !(pos(y.amplitude) && y.decay.is_finite() && y.decay >= 0.0 && pos(y.min_margin)) {
                return bad(
                    f,
                    "amplitude and min_margin must be positive, decay >= 0".into(),
                );
            }
        }
        let w = self.weights;
        for v in [
            w.position,
            w.speed,
            w.performance,
            w.obstacle,
            w.terminal,
            w.heading,
            w.flight_path,
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(
                    "weights",
                    format!("every weight must be a finite number >= 0, got {v}"),
                );
            }
        }
        Ok(())
    }
}

/// A global trajectory to track: position and velocity at a time.
pub trait Reference {
    /// Position (m) and velocity (m/s) at time `t_s`.
    fn at(&self, t_s: f64) -> (Vec3, Vec3);
}

/// A straight, constant-speed global trajectory (Section 8: level at 1000 m, 30 m/s, psi = 0).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Line {
    /// Position at `t = 0`, m.
    pub start_m: Vec3,
    /// Velocity, m/s.
    pub vel_m_s: Vec3,
}

impl Line {
    /// A level line through `start_m` on `heading_rad` at `speed_m_s`.
    pub fn level(start_m: Vec3, heading_rad: f64, speed_m_s: f64) -> Self {
        Self {
            start_m,
            vel_m_s: heading_unit(heading_rad) * speed_m_s,
        }
    }

    /// Signed horizontal distance of `p` from the line, positive to its right, m.
    pub fn cross_track_m(&self, p: Vec3) -> f64 {
        let h = Vec3::new(self.vel_m_s.x, self.vel_m_s.y, 0.0);
        let u = h * (1.0 / h.norm().max(1e-9));
        let d = p - self.start_m;
        d.y * u.x - d.x * u.y
    }
}

impl Reference for Line {
    fn at(&self, t_s: f64) -> (Vec3, Vec3) {
        (self.start_m + self.vel_m_s * t_s, self.vel_m_s)
    }
}

/// The aircraft's state when a plan starts: the point-mass state, the inputs it flies, and the
/// jerk of the plan it flies (eq. 39 needs velocity, acceleration and jerk).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanStart {
    /// Time, s.
    pub t_s: f64,
    /// State.
    pub state: PmState,
    /// Inputs in force.
    pub input: PmInput,
    /// Jerk, m/s^3.
    pub jerk_m_s3: Vec3,
}

/// Which start of a re-plan the solver began from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StartKind {
    /// The previous plan, shifted to now.
    Warm,
    /// One of the 27 candidates of eq. 42 (0-26: bank, then thrust, then load factor, each
    /// minimum, current, maximum).
    Candidate(u8),
}

impl std::fmt::Display for StartKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StartKind::Warm => f.write_str("warm"),
            StartKind::Candidate(k) => write!(f, "candidate {k}"),
        }
    }
}

/// Written as `warm` or `candidate N` (summary.json).
impl Serialize for StartKind {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_str(self)
    }
}

/// A start ranked for the solver: its kind, design vector and coarse cost.
type RankedStart = (StartKind, [f64; N_VARS], f64);

/// The vectors of a re-plan's [`Problem`], reused from one re-plan to the next.
#[derive(Clone, Debug, Default)]
struct ProblemBuffers {
    ref_pos: Vec<Vec3>,
    ref_vel: Vec<Vec3>,
    obstacles: Vec<Obstacle>,
}

/// What a re-planning cycle produced.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PlanReport {
    /// When, s.
    pub t_s: f64,
    /// The solver's report.
    pub solver: Report,
    /// Which start won: `warm` (the previous plan), `candidate N` (eq. 42, 0-26).
    pub start: StartKind,
    /// The plan kept is inside every hard limit.
    pub feasible: bool,
    /// The plan kept: `solved`, or `fallback` (a feasible start, the solution was not), or
    /// `previous` (nothing feasible: the previous plan is flown on).
    pub kept: &'static str,
    /// Wall time of the cycle, s (candidates, solve and checks).
    pub solve_time_s: f64,
    /// Smallest surface distance to an obstacle over the plan, m.
    pub min_obstacle_distance_m: f64,
}

/// A plan: its start and design vector.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plan {
    /// When it starts, s.
    pub t0_s: f64,
    /// Eq. 39's fixed part.
    pub start: Start,
    /// The 12 design variables.
    pub x: [f64; N_VARS],
}

/// The planner with its precomputed basis and its last plan.
#[derive(Clone, Debug)]
pub struct Planner {
    cfg: PlannerConfig,
    aircraft: PointMassParams,
    horizon: Horizon,
    plan: Option<Plan>,
    vel_buf: Vec<Vec3>,
    /// The ranked starts of a re-plan, kept between cycles so the real-time loop does not
    /// allocate them again.
    starts: Vec<RankedStart>,
    /// The problem's vectors, kept between cycles likewise.
    spare: ProblemBuffers,
    /// The solver's inverse Hessian, carried from one cycle to the next.
    hessian: InverseHessian,
}

impl Planner {
    /// A planner; the configuration and the aircraft are validated.
    pub fn new(cfg: PlannerConfig, aircraft: PointMassParams) -> Result<Self, PlannerError> {
        cfg.validate()?;
        aircraft
            .validate()
            .map_err(|e| PlannerError::Aircraft(e.to_string()))?;
        let n = (cfg.horizon_s / cfg.sample_time_s).round() as usize;
        let horizon = Horizon::new(cfg.horizon_s, n);
        Ok(Self {
            cfg,
            aircraft,
            horizon,
            plan: None,
            vel_buf: Vec::with_capacity(n),
            starts: Vec::with_capacity(28),
            spare: ProblemBuffers {
                ref_pos: Vec::with_capacity(n),
                ref_vel: Vec::with_capacity(n),
                obstacles: Vec::new(),
            },
            hessian: [[0.0; N_VARS]; N_VARS],
        })
    }

    /// The settings.
    pub fn config(&self) -> &PlannerConfig {
        &self.cfg
    }

    /// The aircraft.
    pub fn aircraft(&self) -> &PointMassParams {
        &self.aircraft
    }

    /// The plan in force.
    pub fn plan(&self) -> Option<&Plan> {
        self.plan.as_ref()
    }

    /// The horizon's sampled basis.
    pub fn horizon(&self) -> &Horizon {
        &self.horizon
    }

    /// The problem of a re-plan at `t0`, its vectors filled into the planner's spare buffers
    /// (the planner takes them back after the solve), so that a re-plan does not allocate them.
    fn problem<'a>(
        &'a self,
        start: Start,
        t0: f64,
        reference: &dyn Reference,
        obstacles: &[Obstacle],
        mut buffers: ProblemBuffers,
    ) -> Problem<'a> {
        buffers.ref_pos.clear();
        buffers.ref_vel.clear();
        for t in &self.horizon.t_s {
            let (p, v) = reference.at(t0 + t);
            buffers.ref_pos.push(p);
            buffers.ref_vel.push(v);
        }
        buffers.obstacles.clear();
        buffers.obstacles.extend_from_slice(obstacles);
        Problem {
            horizon: &self.horizon,
            start,
            ref_pos: buffers.ref_pos,
            ref_vel: buffers.ref_vel,
            obstacles: buffers.obstacles,
            weights: self.cfg.weights,
            performance: self.cfg.performance_penalty,
            obstacle: self.cfg.obstacle_penalty,
            aircraft: &self.aircraft,
        }
    }

    /// One re-planning cycle from `s`, tracking `reference` and avoiding `obstacles` (their
    /// positions at `s.t_s`).
    pub fn replan(
        &mut self,
        s: &PlanStart,
        reference: &dyn Reference,
        obstacles: &[Obstacle],
    ) -> Result<PlanReport, PlannerError> {
        let clock = Instant::now();
        let st = s.state;
        let finite = st.pos_m.is_finite()
            && st.speed_m_s.is_finite()
            && st.heading_rad.is_finite()
            && st.flight_path_rad.is_finite()
            && s.jerk_m_s3.is_finite();
        if !finite {
            return Err(PlannerError::State("a state value is not finite".into()));
        }
        if st.speed_m_s < self.aircraft.speed_min_m_s * 0.5 {
            return Err(PlannerError::State(format!(
                "speed {} m/s is far below the minimum {} m/s",
                st.speed_m_s, self.aircraft.speed_min_m_s
            )));
        }
        for (index, o) in obstacles.iter().enumerate() {
            if !(o.center_m.is_finite()
                && o.vel_m_s.is_finite()
                && o.radius_m.is_finite()
                && o.radius_m > 0.0)
            {
                return Err(PlannerError::Obstacle {
                    index,
                    reason: "centre, velocity and a positive radius must be finite".into(),
                });
            }
        }
        let d = derivatives(&self.aircraft, &st, &s.input);
        let vel = velocity(&st);
        let acc = acceleration(&st, &d);
        let start = Start::new(st.pos_m, vel, acc, s.jerk_m_s3, self.cfg.horizon_s);
        let mut buf = std::mem::take(&mut self.vel_buf);
        let mut starts = std::mem::take(&mut self.starts);
        starts.clear();
        let spare = std::mem::take(&mut self.spare);
        let problem = self.problem(start, s.t_s, reference, obstacles, spare);
        // starts: the previous plan shifted to now, and the 27 candidates of eq. 42
        if let Some(prev) = self.plan {
            buf.clear();
            for &t in &self.horizon.t_s {
                let (p, _) = self.horizon.at(&prev.start, &prev.x, s.t_s + t - prev.t0_s);
                buf.push(p.vel_m_s);
            }
            let x = self.horizon.fit(&start, &buf);
            starts.push((StartKind::Warm, x, problem.coarse_cost(&x, RANK_STRIDE)));
        }
        if self.cfg.candidates || starts.is_empty() {
            let p = &self.aircraft;
            let set = |lo: f64, c: f64, hi: f64| [lo, c, hi];
            let phis = set(-p.bank_max_rad, s.input.bank_rad, p.bank_max_rad);
            let thrusts = set(p.thrust_min_n, s.input.thrust_n, p.thrust_max_n);
            let loads = set(p.load_factor_min, s.input.load_factor, p.load_factor_max);
            let mut k: u8 = 0;
            for &bank_rad in &phis {
                for &thrust_n in &thrusts {
                    for &load_factor in &loads {
                        let u = clamp_input(
                            p,
                            &PmInput {
                                bank_rad,
                                thrust_n,
                                load_factor,
                            },
                        );
                        if !self.cfg.candidates && k != 13 {
                            k += 1;
                            continue;
                        }
                        buf.clear();
                        let mut x_state = st;
                        let dt = self.cfg.sample_time_s;
                        for i in 0..self.horizon.len() {
                            let ui = if self.horizon.t_s[i] <= self.cfg.candidate_hold_s {
                                u
                            } else {
                                s.input
                            };
                            x_state = step_midpoint(p, &x_state, &ui, dt);
                            // a candidate that stalls or overspeeds is held at the limit
                            x_state.speed_m_s =
                                x_state.speed_m_s.clamp(p.speed_min_m_s, p.speed_max_m_s);
                            buf.push(velocity(&x_state));
                        }
                        let x = self.horizon.fit(&start, &buf);
                        starts.push((
                            StartKind::Candidate(k),
                            x,
                            problem.coarse_cost(&x, RANK_STRIDE),
                        ));
                        k += 1;
                    }
                }
            }
        }
        starts.sort_by(|a, b| a.2.total_cmp(&b.2));
        let (start_name, mut x, _) = starts[0];
        let solver = Settings {
            max_iterations: self.cfg.max_iterations,
            time_budget: Duration::from_secs_f64(self.cfg.time_budget_ms / 1000.0),
            tolerance: 1e-9,
        };
        let mut hessian = self.hessian;
        let bfgs = Bfgs { settings: solver };
        let report = match self.cfg.gradient {
            Gradient::Analytic => bfgs.minimize(&problem, &mut x, &mut hessian),
            Gradient::FiniteDifference => bfgs.minimize(
                &crate::solver::FiniteDifference(&problem),
                &mut x,
                &mut hessian,
            ),
        };
        let mut kept = "solved";
        let mut feasible = report.outcome != Outcome::NotFinite && problem.feasible(&x);
        if !feasible {
            if let Some((_, fx, _)) = starts
                .iter()
                .find(|(_, sx, c)| c.is_finite() && problem.feasible(sx))
            {
                x = *fx;
                kept = "fallback";
                feasible = true;
            }
        }
        let min_obstacle = problem.min_obstacle_distance_m(&x);
        let Problem {
            ref_pos,
            ref_vel,
            obstacles: obstacle_buf,
            ..
        } = problem;
        self.spare = ProblemBuffers {
            ref_pos,
            ref_vel,
            obstacles: obstacle_buf,
        };
        self.vel_buf = buf;
        self.starts = starts;
        self.hessian = hessian;
        if feasible {
            self.plan = Some(Plan {
                t0_s: s.t_s,
                start,
                x,
            });
        } else {
            kept = "previous";
        }
        Ok(PlanReport {
            t_s: s.t_s,
            solver: report,
            start: start_name,
            feasible,
            kept,
            solve_time_s: clock.elapsed().as_secs_f64(),
            min_obstacle_distance_m: min_obstacle,
        })
    }

    /// The commands at time `t_s` from the plan in force, by the flatness inverse (eq. 32-38),
    /// clamped to the limits; with the plan's jerk for the next plan's eq. 39. `None` before the
    /// first plan.
    pub fn command(&self, t_s: f64) -> Option<(PmInput, Vec3)> {
        let plan = self.plan?;
        let (pt, jerk) = self.horizon.at(&plan.start, &plan.x, t_s - plan.t0_s);
        let flat = FlatOutputs {
            vel_m_s: pt.vel_m_s,
            acc_m_s2: pt.acc_m_s2,
        };
        let inv = inverse(&self.aircraft, &flat).ok()?;
        Some((clamp_input(&self.aircraft, &inv.input), jerk))
    }
}

/// One midpoint (2nd-order Runge-Kutta) step of eq. 30: half the work of RK4, accurate enough
/// for a candidate that only has to start the solver in the right region.
fn step_midpoint(p: &PointMassParams, s: &PmState, u: &PmInput, dt: f64) -> PmState {
    let k1 = derivatives(p, s, u);
    let half = PmState {
        pos_m: s.pos_m + Vec3::new(k1[0], k1[1], k1[2]) * (0.5 * dt),
        flight_path_rad: s.flight_path_rad + 0.5 * dt * k1[3],
        heading_rad: s.heading_rad + 0.5 * dt * k1[4],
        speed_m_s: s.speed_m_s + 0.5 * dt * k1[5],
    };
    let k2 = derivatives(p, &half, u);
    PmState {
        pos_m: s.pos_m + Vec3::new(k2[0], k2[1], k2[2]) * dt,
        flight_path_rad: s.flight_path_rad + dt * k2[3],
        heading_rad: s.heading_rad + dt * k2[4],
        speed_m_s: s.speed_m_s + dt * k2[5],
    }
}

/// Velocity of a point-mass state (eq. 30, first three rows).
pub fn velocity(s: &PmState) -> Vec3 {
    let (cg, sg) = (s.flight_path_rad.cos(), s.flight_path_rad.sin());
    Vec3::new(
        s.speed_m_s * cg * s.heading_rad.cos(),
        s.speed_m_s * cg * s.heading_rad.sin(),
        s.speed_m_s * sg,
    )
}

/// Acceleration of a point-mass state from its derivatives `[x', y', z', gamma', chi', V']`.
pub fn acceleration(s: &PmState, d: &[f64; 6]) -> Vec3 {
    let (v, g, c) = (s.speed_m_s, s.flight_path_rad, s.heading_rad);
    let (gd, cd, vd) = (d[3], d[4], d[5]);
    Vec3::new(
        vd * g.cos() * c.cos() - v * g.sin() * gd * c.cos() - v * g.cos() * c.sin() * cd,
        vd * g.cos() * c.sin() - v * g.sin() * gd * c.sin() + v * g.cos() * c.cos() * cd,
        vd * g.sin() + v * g.cos() * gd,
    )
}

/// A sampled global trajectory (a DMS manoeuvre's profile, Section 5.3) that starts at `t0_s`;
/// before it, its first sample holds; after its last, it goes on straight at its last velocity.
#[derive(Clone, Debug, PartialEq)]
pub struct Sampled {
    /// Time of the first sample, s.
    pub t0_s: f64,
    /// Sample spacing, s.
    pub dt_s: f64,
    /// Positions, m.
    pub pos_m: Vec<Vec3>,
    /// Velocities, m/s.
    pub vel_m_s: Vec<Vec3>,
}

impl Reference for Sampled {
    fn at(&self, t_s: f64) -> (Vec3, Vec3) {
        let n = self.pos_m.len().min(self.vel_m_s.len());
        if n == 0 || self.dt_s.is_nan() || self.dt_s <= 0.0 {
            return (Vec3::ZERO, Vec3::ZERO);
        }
        let u = ((t_s - self.t0_s) / self.dt_s).max(0.0);
        let k = u.floor() as usize;
        if k + 1 >= n {
            let extra = (t_s - self.t0_s - (n - 1) as f64 * self.dt_s).max(0.0);
            return (
                self.pos_m[n - 1] + self.vel_m_s[n - 1] * extra,
                self.vel_m_s[n - 1],
            );
        }
        let f = u - k as f64;
        let lerp = |a: Vec3, b: Vec3| a + (b - a) * f;
        (
            lerp(self.pos_m[k], self.pos_m[k + 1]),
            lerp(self.vel_m_s[k], self.vel_m_s[k + 1]),
        )
    }
}

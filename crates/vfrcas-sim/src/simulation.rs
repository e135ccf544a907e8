//! One entry point for a scenario file of either kind: a DMS scenario (the aircraft flown by
//! the rules' manoeuvres, `scenario.rs`) or a planner scenario (`kind = "planner"`, the
//! Section 7 planner, `planner_run.rs`). The CLI's `simulate` and `demo`, and the Python
//! package's `simulate`, run a scenario through it.

use crate::output;
use crate::planner_run::{self, PlannerRun, PlannerScenario, PlannerScenarioError};
use crate::results::RunResult;
use crate::run::{self, SimError};
use crate::scenario::{self, Scenario, ScenarioError};
use serde_json::Value;
use std::path::Path;
use thiserror::Error;

/// A scenario that was run, with its result.
#[derive(Debug)]
pub enum Simulation {
    /// A DMS scenario.
    Dms {
        /// The scenario.
        scenario: Box<Scenario>,
        /// What was flown.
        result: Box<RunResult>,
    },
    /// A planner scenario.
    Planner {
        /// The scenario.
        scenario: Box<PlannerScenario>,
        /// What was flown.
        run: Box<PlannerRun>,
    },
}

/// A scenario that could not be read or run: what and where.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum SimulateError {
    /// A DMS scenario that does not parse or validate.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// A DMS scenario whose run failed.
    #[error(transparent)]
    Run(#[from] SimError),
    /// A planner scenario that does not parse, validate or run.
    #[error(transparent)]
    Planner(#[from] PlannerScenarioError),
}

/// Every shipped scenario, DMS then planner: its file name and text (embedded in the binary).
pub fn shipped() -> impl Iterator<Item = (&'static str, &'static str)> {
    scenario::SHIPPED
        .iter()
        .chain(scenario::SHIPPED_PLANNER.iter())
        .copied()
}

/// The shipped scenario named `name`, with or without its `.toml`.
pub fn find_shipped(name: &str) -> Option<&'static str> {
    shipped()
        .find(|(n, _)| *n == name || n.trim_end_matches(".toml") == name)
        .map(|(_, text)| text)
}

/// The names of the shipped scenarios, without `.toml`, for error messages.
pub fn shipped_names() -> Vec<&'static str> {
    shipped()
        .map(|(n, _)| n.trim_end_matches(".toml"))
        .collect()
}

/// Parses and runs a scenario of either kind; `origin` names it in errors (a path, a name).
pub fn simulate(text: &str, origin: &str) -> Result<Simulation, SimulateError> {
    if scenario::is_planner(text) {
        let s = planner_run::parse(text, origin)?;
        let r = planner_run::run(&s)?;
        return Ok(Simulation::Planner {
            scenario: Box::new(s),
            run: Box::new(r),
        });
    }
    let s = scenario::parse(text, origin)?;
    let r = run::run(&s)?;
    Ok(Simulation::Dms {
        scenario: Box::new(s),
        result: Box::new(r),
    })
}

impl Simulation {
    /// The scenario's name.
    pub fn name(&self) -> &str {
        match self {
            Simulation::Dms { scenario, .. } => &scenario.name,
            Simulation::Planner { scenario, .. } => &scenario.name,
        }
    }

    /// `summary.json` (interface.md).
    pub fn summary_json(&self) -> Value {
        match self {
            Simulation::Dms { scenario, result } => output::summary_json(scenario, result),
            Simulation::Planner { scenario, run } => output::planner_summary_json(scenario, run),
        }
    }

    /// `history.csv`: the states flown, one row a sample (every 0.1 s).
    pub fn history_csv(&self) -> String {
        match self {
            Simulation::Dms { scenario, result } => output::history_csv(scenario, result),
            Simulation::Planner { scenario, run } => output::planner_history_csv(scenario, run),
        }
    }

    /// Every scenario's expectation was met.
    pub fn checks_passed(&self) -> bool {
        match self {
            Simulation::Dms { result, .. } => result.checks.iter().all(|c| c.ok),
            Simulation::Planner { run, .. } => run.checks.iter().all(|c| c.ok),
        }
    }

    /// Writes every output of the run into `dir` (history, summary, plots).
    pub fn write(&self, dir: &Path) -> std::io::Result<()> {
        match self {
            Simulation::Dms { scenario, result } => output::write_all(scenario, result, dir),
            Simulation::Planner { scenario, run } => output::write_planner(scenario, run, dir),
        }
    }
}

/// The terminal tables of runs: the DMS scenarios' table, then the planner scenarios'.
pub fn table(runs: &[Simulation]) -> String {
    let mut dms = Vec::new();
    let mut planner = Vec::new();
    for r in runs {
        match r {
            Simulation::Dms { scenario, result } => dms.push((&**scenario, &**result)),
            Simulation::Planner { scenario, run } => planner.push((&**scenario, &**run)),
        }
    }
    let mut out = String::new();
    if !dms.is_empty() {
        out.push_str(&output::table(&dms));
    }
    if !planner.is_empty() {
        if !out.is_empty() {
            out.push('\n');
        }
        out.push_str(&output::planner_table(&planner));
    }
    out
}

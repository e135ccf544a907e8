//! `vfrcas simulate` from Python: a shipped scenario or a scenario file's text run closed loop
//! (a DMS scenario or a planner scenario, vfrcas-sim's `simulation`).

use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;
use vfrcas_sim::simulation;

/// The shipped scenarios: (file name, TOML text), DMS scenarios then planner scenarios.
#[pyfunction]
pub fn shipped_scenarios() -> Vec<(&'static str, &'static str)> {
    simulation::shipped().collect()
}

/// Runs a scenario's TOML text (`origin` names it in errors) and returns its summary (JSON
/// text, `summary.json`), its history (CSV text, `history.csv`) and the terminal table; with
/// `out`, writes every output into that folder as `vfrcas simulate --out` does.
#[pyfunction]
#[pyo3(signature = (text, origin, out=None))]
pub fn simulate(
    py: Python<'_>,
    text: &str,
    origin: &str,
    out: Option<std::path::PathBuf>,
) -> PyResult<(String, String, String)> {
    py.detach(|| {
        let run =
            simulation::simulate(text, origin).map_err(|e| PyValueError::new_err(e.to_string()))?;
        if let Some(dir) = &out {
            run.write(dir)
                .map_err(|e| PyOSError::new_err(format!("writing {}: {e}", dir.display())))?;
        }
        Ok((
            run.summary_json().to_string(),
            run.history_csv(),
            simulation::table(std::slice::from_ref(&run)),
        ))
    })
}

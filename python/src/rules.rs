//! The evaluation's independent judge of the rules of the air (vfrcas-eval's `rules`), for
//! harnesses that score the rules themselves (the BlueSky plugin's).

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use vfrcas_core::traffic::AircraftState;
use vfrcas_eval::rules;

use crate::category;

fn state(pos: [f64; 3], vel: [f64; 3], what: &str) -> PyResult<AircraftState> {
    if pos.iter().chain(&vel).all(|v| v.is_finite()) {
        Ok(AircraftState::new(pos, vel))
    } else {
        Err(PyValueError::new_err(format!(
            "{what}: a value is not finite"
        )))
    }
}

/// The encounter by SERA.3210 from the ownship's side: `head_on`, `give_way`, `stand_on`,
/// `overtaking`, `overtaken` or `no_duty` (positions m and velocities m/s, x north, y east,
/// z up).
#[pyfunction]
#[pyo3(signature = (own_pos_m, own_vel_m_s, intruder_pos_m, intruder_vel_m_s, own_category="powered", intruder_category="powered"))]
pub fn judge(
    own_pos_m: [f64; 3],
    own_vel_m_s: [f64; 3],
    intruder_pos_m: [f64; 3],
    intruder_vel_m_s: [f64; 3],
    own_category: &str,
    intruder_category: &str,
) -> PyResult<&'static str> {
    let own = state(own_pos_m, own_vel_m_s, "own")?;
    let intruder = state(intruder_pos_m, intruder_vel_m_s, "intruder")?;
    Ok(rules::judge(
        &own,
        category(own_category, "own_category")?,
        &intruder,
        category(intruder_category, "intruder_category")?,
    )
    .name())
}

//! The traffic picture kept between cycles: an intruder missing from the input is
//! dead-reckoned (a straight line from its last state) for a configurable time and stays a
//! threat; only an intruder seen in the input can give positive evidence that its encounter
//! is resolved.

use crate::traffic::{AircraftState, Intruder};
use serde::{Deserialize, Serialize};

/// How long an intruder missing from the input is kept.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrackingConfig {
    /// An intruder missing from the input is dead-reckoned from its last state for this long
    /// and stays a threat, s (0: forgotten at once).
    pub coast_time_s: f64,
}

impl Default for TrackingConfig {
    fn default() -> Self {
        Self { coast_time_s: 10.0 }
    }
}

impl TrackingConfig {
    /// The coast time is a finite number, at least 0.
    pub fn validate(&self) -> Result<(), super::DmsError> {
        if self.coast_time_s.is_finite() && self.coast_time_s >= 0.0 {
            Ok(())
        } else {
            Err(super::DmsError::Config {
                field: "tracking.coast_time_s".into(),
                reason: format!(
                    "must be a finite number, at least 0, got {}",
                    self.coast_time_s
                ),
            })
        }
    }
}

/// The last state of every intruder seen within the coast time, and when it was seen.
#[derive(Clone, Debug, Default)]
pub(super) struct Memory {
    last: Vec<(Intruder, f64)>,
}

impl Memory {
    /// The cycle's picture into `out`: the input first (in its order, so that the input's
    /// indices stay valid), then every intruder missing from it but seen within the coast
    /// time, dead-reckoned to `t_s`. Then the memory takes the input in.
    pub(super) fn picture(
        &mut self,
        t_s: f64,
        input: &[Intruder],
        cfg: &TrackingConfig,
        out: &mut Vec<Intruder>,
    ) {
        out.clear();
        out.extend_from_slice(input);
        self.last
            .retain(|(_, seen)| t_s - *seen <= cfg.coast_time_s + 1e-9);
        for (intr, seen) in &self.last {
            if !input.iter().any(|i| i.id == intr.id) {
                out.push(Intruder {
                    state: AircraftState {
                        pos_m: intr.state.projected_m(t_s - seen),
                        ..intr.state
                    },
                    ..intr.clone()
                });
            }
        }
        for i in input {
            match self.last.iter_mut().find(|(x, _)| x.id == i.id) {
                Some(e) => {
                    e.0.clone_from(i);
                    e.1 = t_s;
                }
                None => self.last.push((i.clone(), t_s)),
            }
        }
    }

    /// Some intruder is being dead-reckoned (the memory holds local-frame positions).
    pub(super) fn coasting(&self, last_t_s: Option<f64>) -> bool {
        self.last.iter().any(|(_, seen)| Some(*seen) != last_t_s)
    }
}

//! Layer 1, risk prioritising (Section 4.1): which intruder is the greatest threat.

use super::detect::Detection;
use crate::traffic::Relative;
use serde::{Deserialize, Serialize};
use std::cmp::Ordering;

/// The two prioritising methods of Section 4.1.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PriorityMethod {
    /// The modified PCAS method: CF before AF2 before AF1; within a flag, the smaller vertical
    /// separation first, with the sign rule for a climbing or descending ownship.
    Flags,
    /// Smallest time to collision `T_c = R_a / V_r` first (alerted intruders before the rest).
    #[default]
    TimeToCollision,
}

/// Settings of the prioritising layer.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PriorityConfig {
    /// Which method orders the intruders.
    pub method: PriorityMethod,
    /// The ownship counts as climbing or descending above this vertical speed, m/s.
    pub level_vertical_speed_m_s: f64,
}

impl Default for PriorityConfig {
    fn default() -> Self {
        Self {
            method: PriorityMethod::TimeToCollision,
            level_vertical_speed_m_s: 1.0,
        }
    }
}

/// Vertical key of the flag method, smaller first. A level ownship puts the smallest predicted
/// vertical separation at the CPA first (that prediction carries both vertical speeds). A
/// climbing ownship puts the intruder above first, a descending one the intruder below, as in
/// the paper's example of two AF2 intruders.
fn vertical_key(rel: &Relative, own_vz_m_s: f64, cfg: &PriorityConfig) -> f64 {
    if own_vz_m_s > cfg.level_vertical_speed_m_s {
        -rel.dz_cpa_m
    } else if own_vz_m_s < -cfg.level_vertical_speed_m_s {
        rel.dz_cpa_m
    } else {
        rel.dz_cpa_m.abs()
    }
}

/// Orders `order` (indices into `det` and `rel`) from the greatest threat to the least.
/// Ties fall back to the smaller range and then the input index, so the order is deterministic.
pub fn prioritise(
    det: &[Detection],
    rel: &[Relative],
    own_vz_m_s: f64,
    cfg: &PriorityConfig,
    order: &mut Vec<usize>,
) {
    order.clear();
    order.extend(0..det.len().min(rel.len()));
    let tc = |i: usize| rel[i].time_to_collision_s().unwrap_or(f64::INFINITY);
    let cmp = |a: &usize, b: &usize| -> Ordering {
        let (a, b) = (*a, *b);
        let first = match cfg.method {
            PriorityMethod::Flags => det[b].level().cmp(&det[a].level()).then_with(|| {
                vertical_key(&rel[a], own_vz_m_s, cfg)
                    .total_cmp(&vertical_key(&rel[b], own_vz_m_s, cfg))
            }),
            PriorityMethod::TimeToCollision => det[b]
                .any()
                .cmp(&det[a].any())
                .then_with(|| tc(a).total_cmp(&tc(b))),
        };
        first
            .then_with(|| rel[a].range_m.total_cmp(&rel[b].range_m))
            .then_with(|| a.cmp(&b))
    };
    order.sort_unstable_by(cmp);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::traffic::AircraftState;

    fn rel(own_vz: f64, int: AircraftState) -> Relative {
        Relative::new(
            &AircraftState::new([0.0, 0.0, 1000.0], [50.0, 0.0, own_vz]),
            &int,
        )
    }

    #[test]
    fn flag_method_orders_by_flag_then_altitude_sign() {
        let above = AircraftState::new([2000.0, 500.0, 1100.0], [0.0, 0.0, 0.0]);
        let below = AircraftState::new([2000.0, -500.0, 920.0], [0.0, 0.0, 0.0]);
        let det = [Detection {
            af1: true,
            af2: true,
            cf: false,
        }; 2];
        let cfg = PriorityConfig {
            method: PriorityMethod::Flags,
            ..Default::default()
        };
        let mut order = Vec::new();
        // climbing: the higher intruder first
        prioritise(
            &det,
            &[rel(5.0, above), rel(5.0, below)],
            5.0,
            &cfg,
            &mut order,
        );
        assert_eq!(order, [0, 1]);
        // descending: the lower intruder first
        prioritise(
            &det,
            &[rel(-5.0, above), rel(-5.0, below)],
            -5.0,
            &cfg,
            &mut order,
        );
        assert_eq!(order, [1, 0]);
        // level: the smaller vertical separation (80 m below) first
        prioritise(
            &det,
            &[rel(0.0, above), rel(0.0, below)],
            0.0,
            &cfg,
            &mut order,
        );
        assert_eq!(order, [1, 0]);
        // a CF intruder beats both
        let det3 = [
            det[0],
            det[1],
            Detection {
                af1: true,
                af2: false,
                cf: true,
            },
        ];
        let far = AircraftState::new([5000.0, 0.0, 1400.0], [-50.0, 0.0, 0.0]);
        prioritise(
            &det3,
            &[rel(0.0, above), rel(0.0, below), rel(0.0, far)],
            0.0,
            &cfg,
            &mut order,
        );
        assert_eq!(order[0], 2);
    }

    #[test]
    fn time_to_collision_method() {
        let slow = AircraftState::new([1000.0, 0.0, 1000.0], [-10.0, 0.0, 0.0]); // Tc 1000/60
        let fast = AircraftState::new([3000.0, 0.0, 1000.0], [-250.0, 0.0, 0.0]); // Tc 3000/300
        let away = AircraftState::new([500.0, 0.0, 1000.0], [90.0, 0.0, 0.0]);
        let det = [Detection {
            af1: true,
            ..Default::default()
        }; 3];
        let mut order = Vec::new();
        prioritise(
            &det,
            &[rel(0.0, slow), rel(0.0, fast), rel(0.0, away)],
            0.0,
            &PriorityConfig::default(),
            &mut order,
        );
        assert_eq!(order, [1, 0, 2]);
    }
}

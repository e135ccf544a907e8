//! What an advisory is: traffic information or a resolution. A pilot, a ground station or an
//! outside harness must be able to tell "there is traffic near you" from "do this now", so that
//! only a predicted loss of the protection volume asks for action.

use serde::{Deserialize, Serialize};

use super::advise::{Ra, Rule};
use super::hover::Keeps;
use super::{CycleOutput, Guidance};

/// The alert level of a cycle's advisory, in increasing order of urgency.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize,
)]
#[serde(rename_all = "snake_case")]
pub enum AlertLevel {
    /// No advisory.
    #[default]
    None,
    /// Traffic information: the served intruder is inside AF1 or AF2 (proximity), but its
    /// predicted closest approach keeps the protection volume (no CF) and no manoeuvre is flown.
    /// A turn advisory at this level is the side to turn to if it becomes a resolution.
    Traffic,
    /// A resolution: the served intruder's predicted closest approach is inside the protection
    /// volume (CF), or a planned manoeuvre is being flown; a hold at this level is the
    /// stand-on aircraft's duty to keep its course.
    Resolution,
    /// The last resort: the stand-on aircraft acting alone at its last-resort point (rule
    /// `last_resort`), or a manoeuvre that keeps the protection volume no more but is the best
    /// there is (rule `best_effort`). Act at once.
    LastResort,
}

impl AlertLevel {
    /// The name used on the wire.
    pub fn name(self) -> &'static str {
        match self {
            AlertLevel::None => "none",
            AlertLevel::Traffic => "traffic",
            AlertLevel::Resolution => "resolution",
            AlertLevel::LastResort => "last_resort",
        }
    }
}

impl CycleOutput {
    /// The alert level of this cycle's advisory (see [`AlertLevel`]).
    pub fn alert_level(&self) -> AlertLevel {
        if self.advisory.ra == Ra::None {
            return AlertLevel::None;
        }
        let collision = self
            .advisory
            .intruder
            .and_then(|i| self.intruders.iter().find(|r| r.index == i))
            .is_some_and(|r| r.detection.cf);
        let flying = self.command.is_some_and(|c| c.guidance == Guidance::Plan);
        if let Some(m) = self.hover {
            // a hovering ownship's move keeps a volume, or is the best there is
            // (the NMAC tier keeps the protection volume no more: the best there is)
            return match m.keeps {
                Keeps::BestEffort | Keeps::Nmac => AlertLevel::LastResort,
                Keeps::WellClear => AlertLevel::Resolution,
            };
        }
        if matches!(
            self.advisory.rule,
            Rule::LastResort | Rule::BestEffort | Rule::Vertical
        ) && self.advisory.ra != Ra::Hold
        {
            AlertLevel::LastResort
        } else if collision || flying {
            AlertLevel::Resolution
        } else {
            AlertLevel::Traffic
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dms::{Dms, DmsConfig};
    use crate::traffic::{AircraftState, Category, Intruder};

    fn level(intruder: AircraftState) -> (Ra, AlertLevel) {
        let mut dms = Dms::new(DmsConfig::default()).unwrap();
        let own = AircraftState::new([0.0, 0.0, 1000.0], [50.0, 0.0, 0.0]);
        let traffic = [Intruder {
            id: "T".into(),
            state: intruder,
            category: Category::Powered,
        }];
        let out = dms.step(0.0, &own, &traffic).unwrap();
        (out.advisory.ra, out.alert_level())
    }

    #[test]
    fn a_predicted_collision_is_a_resolution_and_proximity_alone_is_traffic() {
        // head-on, 3 km: CF, a resolution (the manoeuvre starts)
        let (ra, l) = level(AircraftState::new([3000.0, 0.0, 1000.0], [-50.0, 0.0, 0.0]));
        assert_ne!(ra, Ra::None);
        assert_eq!(l, AlertLevel::Resolution);
        // converging from the right, crossing 2 km ahead of the ownship: inside AF1 (3 NM),
        // its closest approach 1.25 km away keeps the 500 m volume
        let (ra, l) = level(AircraftState::new(
            [4500.0, 2000.0, 1000.0],
            [0.0, -40.0, 0.0],
        ));
        assert_ne!(ra, Ra::None);
        assert_eq!(l, AlertLevel::Traffic, "{ra:?}");
        // nothing near: no advisory
        let (ra, l) = level(AircraftState::new(
            [30_000.0, 0.0, 1000.0],
            [50.0, 0.0, 0.0],
        ));
        assert_eq!((ra, l), (Ra::None, AlertLevel::None));
    }
}

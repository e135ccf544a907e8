//! The traffic picture kept between cycles: an intruder missing from the input is
//! dead-reckoned (a straight line from its last state) for a configurable time and stays a
//! threat; only an intruder seen in the input can give positive evidence that its encounter
//! is resolved.

use crate::traffic::{AircraftState, Intruder};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, HashSet};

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

/// The ids of a list of intruders, to ask who is in it: by a scan among a few
/// ([`super::SCAN_IDS_UP_TO`]), by a set among many (nothing is allocated for a small picture).
pub(super) struct Ids<'a> {
    list: &'a [Intruder],
    set: Option<HashSet<&'a str>>,
}

impl<'a> Ids<'a> {
    pub(super) fn of(list: &'a [Intruder]) -> Self {
        let set = (list.len() > super::SCAN_IDS_UP_TO)
            .then(|| list.iter().map(|i| i.id.as_str()).collect());
        Self { list, set }
    }

    pub(super) fn contains(&self, id: &str) -> bool {
        match &self.set {
            Some(set) => set.contains(id),
            None => self.list.iter().any(|i| i.id == id),
        }
    }
}

/// The last state of every intruder seen within the coast time, and when it was seen, by id
/// (ordered maps: the picture's order of the dead-reckoned intruders is the same on every run).
#[derive(Clone, Debug, Default)]
pub(super) struct Memory {
    last: BTreeMap<String, (Intruder, f64)>,
    /// Per intruder: the time and track of the state the turn rate is measured from, and the
    /// rate measured.
    anchors: BTreeMap<String, Anchor>,
}

/// Where an intruder's turn rate is measured from.
#[derive(Clone, Copy, Debug)]
struct Anchor {
    t_s: f64,
    heading_rad: f64,
    rate_rad_s: f64,
}

/// The turn rate is measured over at least this baseline, s: long enough that sensor noise on
/// the velocity (2 m/s on 50 m/s, 0.04 rad) makes less than 0.02 rad/s.
pub(super) const TURN_BASELINE_S: f64 = 4.0;
/// Measured turn rates below this are taken as straight flight, rad/s (0.9 deg/s).
const TURN_DEADBAND_RAD_S: f64 = 0.03;
/// And above this as implausible for the traffic of this system, rad/s (6 deg/s).
const TURN_MAX_RAD_S: f64 = 0.105;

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
        // the buffer's intruders are cloned over (their ids' allocations are reused)
        input.clone_into(out);
        self.last
            .retain(|_, (_, seen)| t_s - *seen <= cfg.coast_time_s + 1e-9);
        let input_ids = Ids::of(input);
        for (id, (intr, seen)) in &self.last {
            if !input_ids.contains(id) {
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
            let heading = i.state.heading_rad();
            let moving = i.state.ground_speed_m_s() >= 5.0;
            match self.anchors.get_mut(&i.id) {
                Some(a) if t_s - a.t_s >= TURN_BASELINE_S => {
                    let raw = crate::geometry::wrap_pi(heading - a.heading_rad) / (t_s - a.t_s);
                    a.rate_rad_s = if moving { raw } else { 0.0 };
                    (a.t_s, a.heading_rad) = (t_s, heading);
                }
                Some(_) => {}
                None => {
                    self.anchors.insert(
                        i.id.clone(),
                        Anchor {
                            t_s,
                            heading_rad: heading,
                            rate_rad_s: 0.0,
                        },
                    );
                }
            }
            match self.last.get_mut(&i.id) {
                Some(e) => {
                    e.0.clone_from(i);
                    e.1 = t_s;
                }
                None => {
                    self.last.insert(i.id.clone(), (i.clone(), t_s));
                }
            }
        }
        // an anchor lives as long as its intruder is remembered (every input is, now)
        let last = &self.last;
        self.anchors.retain(|id, _| last.contains_key(id));
    }

    /// The intruder's measured turn rate, rad/s, positive right: 0 inside the dead band or
    /// for an unknown id, at most 6 deg/s either way.
    pub(super) fn turn_rate_rad_s(&self, id: &str) -> f64 {
        let r = self.anchors.get(id).map_or(0.0, |a| a.rate_rad_s);
        if r.abs() < TURN_DEADBAND_RAD_S {
            0.0
        } else {
            r.clamp(-TURN_MAX_RAD_S, TURN_MAX_RAD_S)
        }
    }

    /// Some intruder is being dead-reckoned (the memory holds local-frame positions).
    pub(super) fn coasting(&self, last_t_s: Option<f64>) -> bool {
        self.last.values().any(|(_, seen)| Some(*seen) != last_t_s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::heading_unit;
    use crate::traffic::Category;

    fn seen(id: &str, heading: f64) -> Intruder {
        Intruder {
            id: id.into(),
            state: AircraftState {
                pos_m: crate::geometry::Vec3::ZERO,
                vel_m_s: heading_unit(heading) * 50.0,
            },
            category: Category::Powered,
        }
    }

    #[test]
    fn a_turn_is_measured_over_the_baseline_and_noise_is_not_a_turn() {
        let (mut m, cfg, mut out) = (Memory::default(), TrackingConfig::default(), Vec::new());
        let rate = 3f64.to_radians();
        // a 3 deg/s right turn and a straight track whose heading jitters by +-0.04 rad
        for k in 0..=50 {
            let t = k as f64 * 0.2;
            let jitter = if k % 2 == 0 { 0.04 } else { -0.04 };
            m.picture(
                t,
                &[seen("T", rate * t), seen("S", 1.0 + jitter)],
                &cfg,
                &mut out,
            );
        }
        assert!(
            (m.turn_rate_rad_s("T") - rate).abs() < 1e-9,
            "{}",
            m.turn_rate_rad_s("T")
        );
        assert_eq!(m.turn_rate_rad_s("S"), 0.0);
        assert_eq!(m.turn_rate_rad_s("unknown"), 0.0);
        // a left turn beyond what this traffic can fly is clamped
        let mut m = Memory::default();
        for k in 0..=50 {
            let t = k as f64 * 0.2;
            m.picture(t, &[seen("F", -0.5 * t)], &cfg, &mut out);
        }
        assert_eq!(m.turn_rate_rad_s("F"), -TURN_MAX_RAD_S);
    }
}

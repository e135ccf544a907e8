//! The vertical escape: when no turn keeps the protection volume, the best turn is flown with
//! a climb or a descent (rule `vertical`, dms/verify.rs); an ownship that cannot turn has only
//! the climb or descent (dms/climb_only.rs); a turn that a late turn of its target could bring
//! into the NMAC volume is flown with one too (dms/turn_exposure.rs). [`VerticalReason`] says
//! which. The command is published with the plan
//! (`Command::vertical_speed_m_s`); behind a response delay the follower begins it once the
//! delay has passed, and any plan that replaces its own keeps it, so that the aircraft is not
//! told to climb, then to level off, then to climb again. It ends with the avoidance: the
//! aircraft then levels off at the altitude it has reached (the return is horizontal).

use crate::geometry::Vec3;
use serde::{Deserialize, Serialize};

/// A climb or descent flown with a plan.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Vertical {
    /// The vertical speed commanded, m/s, positive up.
    pub rate_m_s: f64,
    /// When it was first published, s (DMS time): a revision of the turn keeps it, and the
    /// follower behind a response delay flies it from this time plus the delay.
    pub since_t_s: f64,
    /// Why it is flown.
    #[serde(default)]
    pub reason: VerticalReason,
}

/// Why a climb or descent is flown with a plan.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VerticalReason {
    /// No turn keeps the protection volume: the best one is flown with it (rule `vertical`,
    /// dms/verify.rs).
    #[default]
    NoTurnKeeps,
    /// The turn keeps the volume, but a turn of its target begun too late for the follower to
    /// answer would bring it into the NMAC volume (dms/turn_exposure.rs); the rule is the
    /// turn's.
    LateTurn,
    /// The ownship cannot turn (dms/climb_only.rs).
    CannotTurn,
}

impl VerticalReason {
    /// The name used on the wire.
    pub fn name(self) -> &'static str {
        match self {
            VerticalReason::NoTurnKeeps => "no_turn_keeps",
            VerticalReason::LateTurn => "late_turn",
            VerticalReason::CannotTurn => "cannot_turn",
        }
    }
}

/// Which way a vertical escape goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Sense {
    /// Up.
    Climb,
    /// Down.
    Descend,
}

impl Sense {
    /// The name used on the wire.
    pub fn name(self) -> &'static str {
        match self {
            Sense::Climb => "climb",
            Sense::Descend => "descend",
        }
    }

    /// The sense of a vertical speed (`None` for 0).
    pub fn of(rate_m_s: f64) -> Option<Self> {
        if rate_m_s > 0.0 {
            Some(Sense::Climb)
        } else if rate_m_s < 0.0 {
            Some(Sense::Descend)
        } else {
            None
        }
    }

    /// The other sense.
    pub fn opposite(self) -> Self {
        match self {
            Sense::Climb => Sense::Descend,
            Sense::Descend => Sense::Climb,
        }
    }

    /// +1 up, -1 down.
    pub fn sign(self) -> f64 {
        match self {
            Sense::Climb => 1.0,
            Sense::Descend => -1.0,
        }
    }

    /// The sense that moves away from traffic `relative_altitude_m` above (negative: below):
    /// down from traffic above, up from traffic below or level.
    pub fn away_from(relative_altitude_m: f64) -> Self {
        if relative_altitude_m > 0.0 {
            Sense::Descend
        } else {
            Sense::Climb
        }
    }

    /// The sense that moves away from traffic at `offset_m` (its position less the ownship's):
    /// [`Sense::away_from`] its altitude, and for traffic level within [`LEVEL_TIE_M`], a
    /// sense the other aircraft, running the same rule on the opposite offset, takes the other
    /// way: up when the traffic is north of the ownship (east, when it is further east or west
    /// than north or south), down otherwise. Two equipped aircraft at one level then do not
    /// both climb.
    pub fn away_from_traffic(offset_m: Vec3) -> Self {
        if offset_m.z.abs() >= LEVEL_TIE_M {
            return Self::away_from(offset_m.z);
        }
        let along = if offset_m.x.abs() >= offset_m.y.abs() {
            offset_m.x
        } else {
            offset_m.y
        };
        if along > 0.0 {
            Sense::Climb
        } else {
            Sense::Descend
        }
    }
}

/// Traffic within this of the ownship's altitude is level with it for the choice of a sense,
/// m.
pub const LEVEL_TIE_M: f64 = 1.0;

/// How long after its follower's start (`since + delay`) a climb or descent is taken on what
/// the ownship is seen to fly, s: the follower's vertical acceleration (2 m/s^2 in the
/// simulations) reaches 2.5 m/s in 1.25 s, a pilot's in about 2.
pub const VERTICAL_ONSET_S: f64 = 3.0;

/// The vertical speed a climb or descent commanded at `rate_m_s` is predicted at, once its
/// follower has had [`VERTICAL_ONSET_S`] to fly it: the one the ownship is seen to fly,
/// `vz_m_s`, but never more than the command in its sense (a command of 0 has no sense: the
/// speed seen). A command that is not flown (a pilot who keeps the altitude, an autopilot in
/// altitude hold, a harness that flies the recorded altitude) is then not counted on, and the
/// verification sizes the turn without it.
pub(super) fn flown_vertical_rate_m_s(rate_m_s: f64, vz_m_s: f64) -> f64 {
    match Sense::of(rate_m_s) {
        Some(Sense::Climb) => vz_m_s.min(rate_m_s),
        Some(Sense::Descend) => vz_m_s.max(rate_m_s),
        None => vz_m_s,
    }
}

/// Sets the altitudes of a predicted path (`path[k]` at `k * step_s` ahead, from `z0_m`): the
/// vertical speed now, `vz_m_s`, and with `vertical`, its rate from the time the follower
/// flies it (`since + delay`, at `t_s` now) on; from [`VERTICAL_ONSET_S`] after that time, the
/// rate seen flown ([`flown_vertical_rate_m_s`]). The change of vertical speed is taken as
/// immediate (the follower's vertical acceleration, 2 m/s^2 in the simulations, reaches
/// 2.5 m/s in 1.25 s).
pub(super) fn set_altitudes(
    path: &mut [crate::geometry::Vec3],
    step_s: f64,
    (z0_m, vz_m_s): (f64, f64),
    vertical: Option<(Vertical, f64, f64)>,
) {
    let (after_s, rate) = match vertical {
        Some((v, t_s, delay_s)) => {
            let flown_since_s = t_s - (v.since_t_s + delay_s);
            let rate = if flown_since_s >= VERTICAL_ONSET_S {
                flown_vertical_rate_m_s(v.rate_m_s, vz_m_s)
            } else {
                v.rate_m_s
            };
            ((-flown_since_s).max(0.0), rate)
        }
        None => (f64::INFINITY, vz_m_s),
    };
    for (k, p) in path.iter_mut().enumerate() {
        let t = k as f64 * step_s;
        p.z = z0_m + vz_m_s * t.min(after_s) + rate * (t - after_s).max(0.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_climb_begins_after_the_delay_from_its_first_publication() {
        let mut path = vec![Vec3::new(0.0, 0.0, 0.0); 11];
        // published at 100 s, now 104 s, 12.5 s delay: flown from 8.5 s ahead
        let v = Vertical {
            rate_m_s: 2.5,
            since_t_s: 100.0,
            reason: VerticalReason::NoTurnKeeps,
        };
        set_altitudes(&mut path, 1.0, (1000.0, -1.0), Some((v, 104.0, 12.5)));
        assert_eq!(path[0].z, 1000.0);
        assert!((path[8].z - 992.0).abs() < 1e-9);
        // 8.5 s down at 1 m/s, then 1.5 s up at 2.5 m/s
        assert!((path[10].z - (1000.0 - 8.5 + 2.5 * 1.5)).abs() < 1e-9);
        // long flown already: the rate from now, as it is seen flown
        set_altitudes(&mut path, 1.0, (1000.0, 2.5), Some((v, 200.0, 12.5)));
        assert!((path[4].z - 1010.0).abs() < 1e-9);
        // a climb seen faster than commanded is counted at the command
        set_altitudes(&mut path, 1.0, (1000.0, 4.0), Some((v, 200.0, 12.5)));
        assert!((path[4].z - 1010.0).abs() < 1e-9);
        // not flown (level 20 s after the follower should have begun it): not counted on
        set_altitudes(&mut path, 1.0, (1000.0, 0.0), Some((v, 132.5, 12.5)));
        assert!(path.iter().all(|p| p.z == 1000.0));
        // nor a descent that is still a descent when told to climb
        set_altitudes(&mut path, 1.0, (1000.0, -1.0), Some((v, 132.5, 12.5)));
        assert!((path[4].z - 996.0).abs() < 1e-9);
        // within the onset, the command is counted whatever is seen
        set_altitudes(&mut path, 1.0, (1000.0, 0.0), Some((v, 114.5, 12.5)));
        assert!((path[4].z - 1010.0).abs() < 1e-9);
        // a descent commanded is the mirror image
        let down = Vertical {
            rate_m_s: -2.5,
            ..v
        };
        assert_eq!(flown_vertical_rate_m_s(-2.5, 0.0), 0.0);
        assert_eq!(flown_vertical_rate_m_s(-2.5, -4.0), -2.5);
        assert_eq!(flown_vertical_rate_m_s(-2.5, 1.0), 1.0);
        assert_eq!(flown_vertical_rate_m_s(0.0, 1.5), 1.5);
        assert_eq!(flown_vertical_rate_m_s(0.0, -1.5), -1.5);
        set_altitudes(&mut path, 1.0, (1000.0, -2.0), Some((down, 200.0, 12.5)));
        assert!((path[4].z - 992.0).abs() < 1e-9);
        // without one, the vertical speed now
        set_altitudes(&mut path, 2.0, (1000.0, 1.5), None);
        assert!((path[10].z - 1030.0).abs() < 1e-9);
    }

    #[test]
    fn the_senses() {
        assert_eq!(Sense::away_from(40.0), Sense::Descend);
        assert_eq!(Sense::away_from(-40.0), Sense::Climb);
        assert_eq!(Sense::away_from(0.0), Sense::Climb);
        assert_eq!(Sense::of(-2.5), Some(Sense::Descend));
        assert_eq!(Sense::of(0.0), None);
        assert_eq!(Sense::Climb.name(), "climb");
        assert_eq!(Sense::Descend.sign(), -1.0);
        assert_eq!(Sense::Climb.opposite(), Sense::Descend);
        assert_eq!(VerticalReason::LateTurn.name(), "late_turn");
        // level traffic: the two aircraft take opposite senses
        for offset in [
            Vec3::new(3000.0, 10.0, 0.0),
            Vec3::new(-20.0, 2500.0, 0.5),
            Vec3::new(1000.0, -1000.0, 0.0),
        ] {
            let (mine, theirs) = (
                Sense::away_from_traffic(offset),
                Sense::away_from_traffic(-offset),
            );
            assert_eq!(mine, theirs.opposite(), "{offset:?}");
        }
        assert_eq!(
            Sense::away_from_traffic(Vec3::new(3000.0, 0.0, 0.0)),
            Sense::Climb
        );
        // not level: away from it, both ways
        assert_eq!(
            Sense::away_from_traffic(Vec3::new(3000.0, 0.0, 20.0)),
            Sense::Descend
        );
        assert_eq!(
            Sense::away_from_traffic(Vec3::new(-3000.0, 0.0, -20.0)),
            Sense::Climb
        );
    }
}

//! Layer 3, the advisory system (Section 4.3, Figures 6 and 7): resolution advisories by the
//! rules of the air.

use super::assess::{Assessment, Encounter, RightOfWay};
use super::detect::Detection;
use crate::geometry::heading_unit;
use crate::traffic::{AircraftState, Relative};
use serde::{Deserialize, Serialize};

/// A resolution advisory.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Ra {
    /// No advisory.
    #[default]
    None,
    /// Hold heading, speed and altitude (the stand-on aircraft).
    Hold,
    /// Level off (climbing or descending ownship, intruder not yet inside AF2).
    LevelOff,
    /// Turn right (AF1 alone).
    Right,
    /// Turn right, a greater turn (AF2 or CF).
    RightRight,
    /// Turn left (AF1 alone).
    Left,
    /// Turn left, a greater turn (AF2 or CF).
    LeftLeft,
}

impl Ra {
    /// The name used on the wire.
    pub fn name(self) -> &'static str {
        match self {
            Ra::None => "none",
            Ra::Hold => "hold",
            Ra::LevelOff => "level_off",
            Ra::Right => "right",
            Ra::RightRight => "right_right",
            Ra::Left => "left",
            Ra::LeftLeft => "left_left",
        }
    }

    /// +1 for a right turn, -1 for a left turn, 0 otherwise.
    pub fn turn_sign(self) -> i8 {
        match self {
            Ra::Right | Ra::RightRight => 1,
            Ra::Left | Ra::LeftLeft => -1,
            _ => 0,
        }
    }

    /// True for the double advisories.
    pub fn is_double(self) -> bool {
        matches!(self, Ra::RightRight | Ra::LeftLeft)
    }

    /// A turn to the given side (+1 right, -1 left), single or double.
    pub fn turn(sign: i8, double: bool) -> Ra {
        match (sign > 0, double) {
            (true, false) => Ra::Right,
            (true, true) => Ra::RightRight,
            (false, false) => Ra::Left,
            (false, true) => Ra::LeftLeft,
        }
    }

    /// The same advisory for the mirror-image geometry.
    pub fn mirrored(self) -> Ra {
        match self {
            Ra::Right => Ra::Left,
            Ra::RightRight => Ra::LeftLeft,
            Ra::Left => Ra::Right,
            Ra::LeftLeft => Ra::RightRight,
            r => r,
        }
    }
}

/// Why an advisory was given: the rule of the air it follows.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Rule {
    /// No conflict.
    #[default]
    NoConflict,
    /// Head-on: both aircraft alter course to the right (SERA.3210(c)(1)).
    HeadOnRight,
    /// Head-on with the intruder's CPA well to the right of the track: turning right would
    /// turn towards it, so the turn is to the left (the paper's "offset" case, Figure 6).
    HeadOnOffset,
    /// Head-on, climbing or descending, AF2 off: level off first (Figure 6).
    HeadOnLevelOff,
    /// Converging with the other on the right: give way, turn right and pass behind.
    GiveWayRight,
    /// Converging from the left with an intruder that has the right of way by category: give
    /// way by turning left and passing behind it.
    GiveWayLeft,
    /// Stand-on aircraft: hold heading and speed.
    StandOn,
    /// Stand-on aircraft whose give-way intruder has not acted by the last-resort time.
    LastResort,
    /// Overtaking: alter course to the right and pass on the right (SERA.3210(c)(3)).
    OvertakeRight,
    /// Multi-intruder: the rule's turn would have turned into another alerted intruder.
    AvoidOther,
    /// The verification (`dms/verify.rs`) found no manoeuvre on the rules' side that keeps
    /// the protection volume; the other side's does. A departure from the rules of the air,
    /// said as such.
    OppositeSide,
    /// No rule of the air applies (the paths do not cross ahead, or the encounter type is
    /// none), but the protection volume would be lost: the smallest verified turn, to the
    /// right when both sides do as well.
    Separation,
    /// No manoeuvre keeps the protection volume: the one with the largest predicted
    /// separation.
    BestEffort,
    /// No turn keeps the protection volume, and the best one flown with a climb or a descent
    /// (`vertical` in the output, dms/vertical.rs) does clearly better than without.
    Vertical,
    /// A hovering ownship (dms/hover.rs) moves out of the way: it has no course to stand on,
    /// so it gives way to everyone, by the smallest verified move.
    Hover,
}

impl Rule {
    /// The name used on the wire.
    pub fn name(self) -> &'static str {
        match self {
            Rule::NoConflict => "no_conflict",
            Rule::HeadOnRight => "head_on_right",
            Rule::HeadOnOffset => "head_on_offset",
            Rule::HeadOnLevelOff => "head_on_level_off",
            Rule::GiveWayRight => "give_way_right",
            Rule::GiveWayLeft => "give_way_left",
            Rule::StandOn => "stand_on",
            Rule::LastResort => "last_resort",
            Rule::OvertakeRight => "overtake_right",
            Rule::AvoidOther => "avoid_other",
            Rule::OppositeSide => "opposite_side",
            Rule::Separation => "separation",
            Rule::BestEffort => "best_effort",
            Rule::Vertical => "vertical",
            Rule::Hover => "hover",
        }
    }
}

/// Settings of the advisory layer.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AdvisoryConfig {
    /// The offset case of Figure 6: the head-on intruder's predicted position at the CPA lies
    /// more than this to the right of the ownship's track, m.
    pub head_on_offset_m: f64,
    /// The ownship counts as climbing or descending above this vertical speed, m/s.
    pub level_vertical_speed_m_s: f64,
    /// Last resort for a stand-on aircraft: when CF is still set and the time to collision is
    /// at or below this, the give-way aircraft has not acted and the stand-on aircraft turns
    /// right for an intruder converging from either side (as a stand-on vessel must not turn
    /// to port for one on its port side): a right orbit for traffic from the left, the
    /// pass-behind manoeuvre for traffic from the right; when overtaken, to the side that grows
    /// the miss (see [`overtaken_last_resort_side`]), s.
    pub last_resort_time_s: f64,
}

impl Default for AdvisoryConfig {
    fn default() -> Self {
        Self {
            head_on_offset_m: 150.0,
            level_vertical_speed_m_s: 1.0,
            last_resort_time_s: 20.0,
        }
    }
}

/// The advisory for one intruder by the rules of the air.
///
/// No flag or no conflict: none. A single turn for AF1 alone, a double turn for AF2 or CF.
/// - head-on: AF2 and CF off and the ownship climbing or descending: level off; otherwise right,
///   or left in the offset case (see [`AdvisoryConfig::head_on_offset_m`]);
/// - converging, ownship gives way: right when the intruder is on the right, left (passing
///   behind) when a higher-category intruder converges from the left;
/// - stand-on (converging with the right of way, or overtaken): hold, until the last-resort
///   rule turns it;
/// - overtaking: right.
pub fn advise(
    det: &Detection,
    a: &Assessment,
    rel: &Relative,
    own: &AircraftState,
    cfg: &AdvisoryConfig,
) -> (Ra, Rule) {
    if !det.any() || a.encounter == Encounter::None {
        return (Ra::None, Rule::NoConflict);
    }
    let double = det.af2 || det.cf;
    let last_resort = det.cf
        && rel
            .time_to_collision_s()
            .is_some_and(|tc| tc <= cfg.last_resort_time_s);
    match a.encounter {
        Encounter::None => (Ra::None, Rule::NoConflict),
        Encounter::HeadOn => {
            if !det.af2 && !det.cf && own.vel_m_s.z.abs() > cfg.level_vertical_speed_m_s {
                (Ra::LevelOff, Rule::HeadOnLevelOff)
            } else if rel.lateral_cpa_m > cfg.head_on_offset_m {
                (Ra::turn(-1, double), Rule::HeadOnOffset)
            } else {
                (Ra::turn(1, double), Rule::HeadOnRight)
            }
        }
        Encounter::Overtaking => (Ra::turn(1, double), Rule::OvertakeRight),
        Encounter::ConvergingRight | Encounter::ConvergingLeft => {
            let right = a.encounter == Encounter::ConvergingRight;
            match (a.right_of_way, last_resort) {
                (RightOfWay::Intruder, _) if right => (Ra::turn(1, double), Rule::GiveWayRight),
                (RightOfWay::Intruder, _) => (Ra::turn(-1, double), Rule::GiveWayLeft),
                (_, true) => (Ra::RightRight, Rule::LastResort),
                (_, false) => (Ra::Hold, Rule::StandOn),
            }
        }
        Encounter::Overtaken if last_resort => (
            Ra::turn(overtaken_last_resort_side(rel, own), true),
            Rule::LastResort,
        ),
        Encounter::Overtaken => (Ra::Hold, Rule::StandOn),
    }
}

/// The heading change of the probe turns of [`overtaken_last_resort_side`], rad.
pub const LAST_RESORT_PROBE_RAD: f64 = std::f64::consts::FRAC_PI_4;
/// Below this difference of the two probes' predicted miss distances the sides count as equal, m.
pub const LAST_RESORT_SIDE_DEADBAND_M: f64 = 1.0;
/// Within this angle of dead astern an overtaker counts as coming straight up behind, rad.
pub const DEAD_ASTERN_RAD: f64 = 0.174_532_925_199_432_95; // 10 deg

/// The side (+1 right, -1 left) of the overtaken aircraft's last-resort turn: the side that grows
/// the miss. The sign of the predicted lateral miss cannot tell: the last resort comes when CF is
/// set, that is when the miss is near zero (about 1e-13 m on an exact collision course), and then
/// both signs are rounding noise. So both turns are probed: the ownship's velocity turned by
/// [`LAST_RESORT_PROBE_RAD`] to each side at once, both aircraft straight after, and the side with
/// the larger horizontal miss wins. A turn towards an overtaker that comes from one side shortens
/// the time to the CPA and cuts across its path, so the probe picks the turn away from it, by
/// hundreds of metres when it converges from abaft the beam. When the two misses are within
/// [`LAST_RESORT_SIDE_DEADBAND_M`], the turn is away from the side the overtaker is on (its
/// relative bearing), and left when it comes from within [`DEAD_ASTERN_RAD`] of dead astern (an
/// overtaker passes on the right, SERA.3210(c)(3)).
pub fn overtaken_last_resort_side(rel: &Relative, own: &AircraftState) -> i8 {
    let speed = own.ground_speed_m_s();
    let psi = own.heading_rad();
    let miss = |side: f64| {
        let v = heading_unit(psi + side * LAST_RESORT_PROBE_RAD) * speed;
        let (dx, dy) = (rel.dp_m.x, rel.dp_m.y);
        let (vx, vy) = (
            rel.dv_m_s.x + own.vel_m_s.x - v.x,
            rel.dv_m_s.y + own.vel_m_s.y - v.y,
        );
        let vv = vx * vx + vy * vy;
        let t = if vv > 1e-12 {
            (-(dx * vx + dy * vy) / vv).max(0.0)
        } else {
            0.0
        };
        (dx + vx * t).hypot(dy + vy * t)
    };
    let (right, left) = (miss(1.0), miss(-1.0));
    let beta = rel.relative_bearing_rad;
    if (right - left).abs() > LAST_RESORT_SIDE_DEADBAND_M {
        if right > left {
            1
        } else {
            -1
        }
    } else if beta.abs() >= std::f64::consts::PI - DEAD_ASTERN_RAD || beta > 0.0 {
        -1
    } else {
        1
    }
}

/// True when the advisory turns to a side that the rules of the air allow for the encounter.
/// Used by the property tests and by the multi-intruder override, which is the one place a
/// rule's side may be left (flagged as [`Rule::AvoidOther`]).
pub fn side_allowed(encounter: Encounter, rule: Rule, ra: Ra) -> bool {
    match (encounter, ra.turn_sign()) {
        (_, 0) => true,
        (Encounter::HeadOn, -1) => rule == Rule::HeadOnOffset,
        (Encounter::ConvergingRight, s) => s > 0,
        (Encounter::ConvergingLeft, -1) => rule == Rule::GiveWayLeft,
        (Encounter::Overtaking, s) => s > 0,
        (Encounter::Overtaken, _) => rule == Rule::LastResort,
        _ => true,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dms::assess::{assess, AssessmentConfig};
    use crate::dms::detect::{detect, DetectionConfig};
    use crate::traffic::Category;

    fn ra(own_vz: f64, int_pos: [f64; 3], int_vel: [f64; 3], cat: Category) -> (Ra, Rule) {
        let own = AircraftState::new([0.0, 0.0, 1000.0], [50.0, 0.0, own_vz]);
        let int = AircraftState::new(int_pos, int_vel);
        let rel = Relative::new(&own, &int);
        let det = detect(&rel, &DetectionConfig::default());
        let a = assess(
            &own,
            Category::Powered,
            &int,
            cat,
            &rel,
            &AssessmentConfig::default(),
        );
        advise(&det, &a, &rel, &own, &AdvisoryConfig::default())
    }

    #[test]
    fn head_on_rules() {
        // AF1 only, climbing: level off
        assert_eq!(
            ra(
                5.0,
                [5000.0, -600.0, 1000.0],
                [-50.0, 0.0, 5.0],
                Category::Powered
            )
            .0,
            Ra::LevelOff
        );
        // the same with CF set (on a collision course): only horizontal advisories
        assert_eq!(
            ra(
                5.0,
                [5000.0, 0.0, 1000.0],
                [-50.0, 0.0, 5.0],
                Category::Powered
            )
            .0,
            Ra::RightRight
        );
        // AF1 only, level, passing 600 m left (no CF): right
        assert_eq!(
            ra(
                0.0,
                [5000.0, -600.0, 1000.0],
                [-50.0, 0.0, 0.0],
                Category::Powered
            )
            .0,
            Ra::Right
        );
        // inside AF2: right-right even when climbing
        assert_eq!(
            ra(
                5.0,
                [2000.0, 0.0, 1010.0],
                [-50.0, 0.0, 5.0],
                Category::Powered
            )
            .0,
            Ra::RightRight
        );
        // offset case: CPA 400 m to the right
        assert_eq!(
            ra(
                0.0,
                [2000.0, 400.0, 1000.0],
                [-50.0, 0.0, 0.0],
                Category::Powered
            ),
            (Ra::LeftLeft, Rule::HeadOnOffset)
        );
    }

    #[test]
    fn converging_and_overtaking_rules() {
        assert_eq!(
            ra(
                0.0,
                [2000.0, 2000.0, 1000.0],
                [0.0, -50.0, 0.0],
                Category::Powered
            )
            .0,
            Ra::RightRight
        );
        assert_eq!(
            ra(
                0.0,
                [2000.0, -2000.0, 1000.0],
                [0.0, 50.0, 0.0],
                Category::Powered
            )
            .0,
            Ra::Hold
        );
        assert_eq!(
            ra(
                0.0,
                [2000.0, -2000.0, 1000.0],
                [0.0, 50.0, 0.0],
                Category::Glider
            ),
            (Ra::LeftLeft, Rule::GiveWayLeft)
        );
        // stand-on, 10 s from collision with CF: last resort, right
        assert_eq!(
            ra(
                0.0,
                [500.0, -500.0, 1000.0],
                [0.0, 50.0, 0.0],
                Category::Powered
            ),
            (Ra::RightRight, Rule::LastResort)
        );
        assert_eq!(
            ra(
                0.0,
                [1000.0, 0.0, 1000.0],
                [20.0, 0.0, 0.0],
                Category::Powered
            )
            .0,
            Ra::RightRight
        );
        assert_eq!(
            ra(
                0.0,
                [-2000.0, 0.0, 1000.0],
                [70.0, 0.0, 0.0],
                Category::Powered
            )
            .0,
            Ra::Hold
        );
        assert_eq!(
            ra(
                0.0,
                [-200.0, 0.0, 1000.0],
                [70.0, 0.0, 0.0],
                Category::Powered
            ),
            (Ra::LeftLeft, Rule::LastResort)
        );
        assert_eq!(
            ra(
                0.0,
                [-30000.0, 0.0, 1000.0],
                [-70.0, 0.0, 0.0],
                Category::Powered
            )
            .0,
            Ra::None
        );
    }
}

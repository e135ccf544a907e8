//! The manoeuvre for an advisory (Section 4.4, layer 4) and the other give-way manoeuvre on the
//! same side.

use super::advise::{Ra, Rule};
use super::assess::Encounter;
use super::manoeuvre::{
    self, approach_plan, choose_turn, circle_plan, circle_required, head_on_plan,
    ConvergingManoeuvre, ManoeuvreConfig, ManoeuvreKind, Plan, PlanError,
};
use super::{DmsConfig, IntruderReport};
use crate::traffic::AircraftState;
use std::f64::consts::FRAC_PI_2;

/// The plan for an advisory (Section 4.4): the head-on shape for head-on, overtaking and the
/// last resort; for a give-way turn on a converging intruder, the circle when eq. 10 holds and
/// otherwise RSL or RS-LS.
///
/// `turn_speed_m_s` is the speed of the turn performance (the airspeed when known).
pub(super) fn plan(
    ra: Ra,
    rule: Rule,
    top: &IntruderReport,
    own: &AircraftState,
    target: &AircraftState,
    cfg: &DmsConfig,
    turn_speed_m_s: f64,
) -> Result<Plan, PlanError> {
    let m = &cfg.manoeuvre;
    let dir = ra.turn_sign();
    let tc = top.relative.time_to_collision_s();
    let turn = choose_turn(turn_speed_m_s, tc, ra.is_double(), &cfg.ownship.limits, m)?;
    let converging = matches!(
        top.assessment.encounter,
        Encounter::ConvergingRight | Encounter::ConvergingLeft
    );
    let kind = match rule {
        // Stand-on, give-way traffic from the left has not acted: a right orbit lets it pass
        // ahead (a turn right that stays clear of its track, unlike the head-on shape).
        Rule::LastResort if top.assessment.encounter == Encounter::ConvergingLeft => {
            return Ok(circle_plan(dir, own, target, turn, m))
        }
        // Stand-on by category against traffic from the right: pass behind it, as a give-way aircraft would.
        Rule::LastResort if top.assessment.encounter == Encounter::ConvergingRight => {
            ManoeuvreKind::Rsl
        }
        Rule::LastResort => ManoeuvreKind::LastResort,
        Rule::OvertakeRight => ManoeuvreKind::Overtaking,
        Rule::GiveWayRight | Rule::GiveWayLeft => ManoeuvreKind::Rsl,
        Rule::AvoidOther if converging => ManoeuvreKind::Rsl,
        _ => ManoeuvreKind::HeadOn,
    };
    if kind == ManoeuvreKind::Rsl {
        let probe = approach_plan(ManoeuvreKind::Rsl, dir, own, target, turn, m);
        if probe.approach.as_ref().is_some_and(circle_required) {
            return Ok(circle_plan(dir, own, target, turn, m));
        }
        let kind = if m.converging == ConvergingManoeuvre::RsLs {
            ManoeuvreKind::RsLs
        } else {
            ManoeuvreKind::Rsl
        };
        return Ok(if kind == ManoeuvreKind::Rsl {
            probe
        } else {
            approach_plan(kind, dir, own, target, turn, m)
        });
    }
    head_on_plan(
        kind,
        dir,
        own.ground_speed_m_s(),
        turn,
        manoeuvre::eq7_displacement_m(m.clearance_m, dir, top.relative.lateral_cpa_m),
        m.manoeuvre_time_s,
        m.max_resolve_wait_s,
    )
}

/// The other give-way manoeuvre on the same side, at the same turn rate: the circle for an
/// RSL / RS-LS and the reverse; `None` for the other kinds.
pub(super) fn same_side_alternative(
    p: &Plan,
    own: &AircraftState,
    target: &AircraftState,
    m: &ManoeuvreConfig,
) -> Option<Plan> {
    let turn = manoeuvre::TurnChoice {
        style: p.style,
        heading_rate_rad_s: p.heading_rate_rad_s,
        heading_change_rad: FRAC_PI_2,
    };
    match p.kind {
        ManoeuvreKind::Circle => {
            let kind = if m.converging == ConvergingManoeuvre::RsLs {
                ManoeuvreKind::RsLs
            } else {
                ManoeuvreKind::Rsl
            };
            Some(approach_plan(kind, p.direction, own, target, turn, m))
        }
        ManoeuvreKind::Rsl | ManoeuvreKind::RsLs => {
            Some(circle_plan(p.direction, own, target, turn, m))
        }
        _ => None,
    }
}

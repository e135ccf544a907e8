//! Flying a plan: moving from one segment to the next by time or by the beam events.

use super::manoeuvre::Event;
use super::{Active, IntruderReport, Side};
use crate::geometry::wrap_pi;
use std::f64::consts::FRAC_PI_2;

/// True when the beam event on `side` (left: 9 o'clock, right: 3 o'clock) has been reached or
/// passed: the relative bearing is at or behind the beam, within the NF tolerance.
pub(super) fn beam_reached(r: &IntruderReport, side: Side, tol: f64) -> bool {
    let beta = r.relative.relative_bearing_rad * side.factor();
    beta >= FRAC_PI_2 - tol
}

/// Moves the plan on to time `t_s`; true when it has ended. `tol` is the NF tolerance: a beam
/// event fires once the target is within it of the beam or behind it. `target` is the target's
/// report and whether it was seen this cycle (false: dead-reckoned). RF needs positive
/// evidence: the target seen and resolved; a target missing from the picture (or only
/// dead-reckoned) never ends the final leg early, its cap does.
pub(super) fn advance(
    a: &mut Active,
    t_s: f64,
    target: Option<(&IntruderReport, bool)>,
    tol: f64,
) -> bool {
    loop {
        let Some(seg) = a.plan.segments.get(a.segment).copied() else {
            return true;
        };
        let dt = t_s - a.segment_start_t_s;
        let event = match (seg.until, target) {
            // NF (or 3 o'clock) itself lies inside: within `tol` of the beam
            (Some(Event::Beam(side)), Some((r, _))) => {
                Side::from_sign(side).is_some_and(|s| beam_reached(r, s, tol))
            }
            (Some(Event::Resolved), Some((r, seen))) => seen && r.assessment.rf,
            _ => false,
        };
        let end_t = if dt >= seg.cap_s {
            a.segment_start_t_s + seg.cap_s
        } else if event {
            t_s
        } else {
            return false;
        };
        a.segment_start_heading_rad = wrap_pi(
            a.segment_start_heading_rad + seg.heading_rate_rad_s * (end_t - a.segment_start_t_s),
        );
        a.segment_start_t_s = end_t;
        a.segment += 1;
    }
}

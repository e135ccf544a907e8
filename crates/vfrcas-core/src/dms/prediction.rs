//! The predicted paths of the multi-intruder and return checks: the ownship along its plan
//! (or straight), against intruders flying straight.

use super::manoeuvre::Plan;
use crate::geometry::Vec3;
use crate::traffic::AircraftState;

/// Time step of the predicted paths of the multi-intruder and return checks, s.
pub(super) const PREDICTION_STEP_S: f64 = 1.0;

/// The ownship's predicted positions every [`PREDICTION_STEP_S`] over `horizon_s`, flying `plan`
/// or, without one, straight ahead.
pub(super) fn own_path(
    plan: Option<&Plan>,
    pos: Vec3,
    heading: f64,
    speed: f64,
    horizon_s: f64,
    out: &mut Vec<Vec3>,
) {
    own_path_every(PREDICTION_STEP_S, plan, pos, heading, speed, horizon_s, out);
}

/// [`own_path`] every `step_s`.
pub(super) fn own_path_every(
    step_s: f64,
    plan: Option<&Plan>,
    pos: Vec3,
    heading: f64,
    speed: f64,
    horizon_s: f64,
    out: &mut Vec<Vec3>,
) {
    match plan {
        Some(p) => p.path(pos, heading, step_s, horizon_s, out),
        None => {
            out.clear();
            let v = crate::geometry::heading_unit(heading) * speed;
            // capped as `Plan::path` is, so that a horizon grown from a huge cross-track error
            // cannot allocate without bound
            let steps = (horizon_s / step_s).ceil().clamp(0.0, 10_000.0) as usize;
            out.extend((0..=steps).map(|k| pos + v * (k as f64 * step_s)));
        }
    }
}

/// Minimum horizontal separation between a predicted ownship path (from [`own_path`]) and an
/// intruder flying straight, counted only at steps where the vertical separation is below
/// 500 ft (infinity when there is none).
pub(super) fn min_sep_along(path: &[Vec3], intr: &AircraftState) -> f64 {
    let mut best2 = f64::INFINITY;
    let (p0, v) = (intr.pos_m, intr.vel_m_s * PREDICTION_STEP_S);
    let mut q = p0;
    for p in path {
        let d = q - *p;
        if d.z.abs() < 152.4 {
            best2 = best2.min(d.x * d.x + d.y * d.y);
        }
        q = q + v;
    }
    best2.sqrt()
}

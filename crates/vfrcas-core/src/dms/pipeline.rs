//! What a follower behind a response delay will fly: first what it still has of the commands
//! published over the delay (the pipeline, [`PublishedRates::pipeline`]), then the plan, from
//! the heading those commands leave it on. The verification (dms/verify.rs) flies every path
//! this way, so that a plan revised before the follower has flown the previous one is judged,
//! and started, where the follower will be.

use super::arbitrate::remaining;
use super::guidance::PublishedRates;
use super::manoeuvre::{escape_plan, Plan, Segment, TurnChoice};
use super::Active;

/// What the aircraft will fly of the plan in progress, and the heading it flies it from: the
/// part its follower, `delay_s` behind the DMS, has not flown yet. A follower in the DMS's
/// segment is where that segment says; one further behind is placed on the plan's schedule
/// from its start. One that has not begun the plan first flies what it still has of the
/// commands published before it (`published`, from its heading now `psi`).
pub(super) fn followed(
    a: &Active,
    (t_s, delay_s): (f64, f64),
    (psi, v): (f64, f64),
    published: &PublishedRates,
) -> (Plan, f64) {
    let tf = t_s - delay_s;
    if tf >= a.segment_start_t_s {
        let seg = a.plan.segments.get(a.segment);
        let heading = a.segment_start_heading_rad
            + seg.map_or(0.0, |s| s.heading_rate_rad_s) * (tf - a.segment_start_t_s);
        return (remaining(a, tf, v), heading);
    }
    let mut p = a.plan.clone();
    p.speed_m_s = v;
    let elapsed = tf - a.start_t_s;
    if elapsed < 0.0 {
        let mut before = Vec::new();
        published.pipeline(t_s, delay_s, a.start_t_s, &mut before);
        p.segments.splice(0..0, before);
        return (p, psi);
    }
    let heading = a.start_heading_rad + p.heading_change_at(elapsed);
    let mut cut = elapsed;
    p.segments.retain_mut(|s| {
        let keep = cut < s.duration_s;
        let used = cut.min(s.duration_s);
        s.duration_s -= used;
        s.cap_s = (s.cap_s - used).max(0.0);
        cut -= used;
        keep
    });
    (p, heading)
}

/// `plan` (straight on without one) as a follower behind a delay flies it: after `prefix`, the
/// pipeline of the commands published over the delay, from the heading that leaves it on.
/// Without a prefix `plan` itself; `None` (straight on) when neither turns nor waits.
pub(super) fn after_pipeline(
    prefix: &[Segment],
    plan: Option<Plan>,
    turn: TurnChoice,
    v: f64,
    horizon_s: f64,
) -> Option<Plan> {
    if prefix.is_empty() {
        return plan;
    }
    let mut p = match plan {
        Some(p) => p,
        None if prefix.iter().all(|s| s.heading_rate_rad_s == 0.0) => return None,
        None => escape_plan(1, 0.0, turn, v, 0.0, horizon_s, 0.0),
    };
    p.segments.splice(0..0, prefix.iter().copied());
    Some(p)
}

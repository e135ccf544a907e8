//! The closed-loop flyer the DMS tests share: the ownship follows the DMS's
//! `guidance_rate_rad_s` exactly (explicit Euler at [`DT_S`], level, constant speed) against
//! straight-flying traffic, and the minimum horizontal separation from each is measured between
//! samples too.
// Each test binary uses its own part of this module.
#![allow(dead_code)]

use vfrcas_core::dms::{CycleOutput, Dms};
use vfrcas_core::geometry::{heading_unit, horizontal_closest_s, Vec3};
use vfrcas_core::traffic::{AircraftState, Intruder};

/// The step of the flyer and the DMS period, s.
pub const DT_S: f64 = 0.2;

/// Minimum horizontal distance from the origin of the segment `a`-`b`.
pub fn segment_min(a: Vec3, b: Vec3) -> f64 {
    let d = b - a;
    (a + d * horizontal_closest_s(a, d, 1.0)).horizontal_norm()
}

/// The ownship at one cycle: its state and its heading, continuous (not wrapped).
pub struct Own {
    pub t_s: f64,
    pub state: AircraftState,
    pub psi: f64,
}

/// Flies the ownship from `pos` on `heading` at `speed` for `t_end_s`. Each cycle `input`
/// gives the DMS's traffic at that time and `observe` sees the cycle's output; `truth` are the
/// traffic's states at t = 0, flown straight, against which the returned minimum separations
/// are measured (whether the input shows them or not).
pub fn fly_loop(
    dms: &mut Dms,
    (pos, heading, speed): (Vec3, f64, f64),
    truth: &[AircraftState],
    t_end_s: f64,
    mut input: impl FnMut(f64) -> Vec<Intruder>,
    mut observe: impl FnMut(&Own, &[Intruder], &CycleOutput, &Dms),
) -> Vec<f64> {
    let (mut pos, mut psi) = (pos, heading);
    let mut min_sep_m = vec![f64::INFINITY; truth.len()];
    let steps = (t_end_s / DT_S).round() as usize;
    for k in 0..steps {
        let t = k as f64 * DT_S;
        let own = AircraftState {
            pos_m: pos,
            vel_m_s: heading_unit(psi) * speed,
        };
        let traffic = input(t);
        let out = dms.step(t, &own, &traffic).expect("a valid cycle");
        observe(
            &Own {
                t_s: t,
                state: own,
                psi,
            },
            &traffic,
            &out,
            dms,
        );
        let rate = out.command.map_or(0.0, |c| c.guidance_rate_rad_s);
        let next = pos + heading_unit(psi) * (speed * DT_S);
        for (j, x) in truth.iter().enumerate() {
            let d = segment_min(x.projected_m(t) - pos, x.projected_m(t + DT_S) - next);
            min_sep_m[j] = min_sep_m[j].min(d);
        }
        pos = next;
        psi += rate * DT_S;
    }
    min_sep_m
}

//! The closed loop: every aircraft flies coordinated turns with a first-order, rate-limited
//! bank response (the [`crate::flight`] model, the one the Monte Carlo evaluation flies too);
//! equipped aircraft run their own DMS every `dms_period_s` on the others' true
//! states and follow its heading command through a heading-hold loop, so they lag the plan as a
//! real aircraft would instead of teleporting onto it.

use crate::flight::Aircraft;
/// The records of a run, defined in [`crate::results`] (kept here for the paths that name them).
pub use crate::results::{
    AdvisoryEvent, AircraftResult, Check, ManoeuvreEvent, PairResult, RunResult, Sample,
};
use crate::scenario::{AircraftInit, Scenario};
use thiserror::Error;
use vfrcas_core::aircraft::load_factor;
use vfrcas_core::dms::advise::Ra;
use vfrcas_core::dms::manoeuvre::ManoeuvreKind;
use vfrcas_core::dms::{Command, CycleOutput, Dms, DmsError};
use vfrcas_core::geometry::{heading_unit, right_unit, wrap_two_pi, Vec3};
use vfrcas_core::separation::{is_nmac, WellClear};
use vfrcas_core::traffic::{AircraftState, Intruder};

/// The aircraft model's constants, defined in [`crate::flight`].
pub use crate::flight::{HEADING_GAIN_1_S, VERTICAL_ACCEL_M_S2};
/// Look-ahead time of the mission's line following (`psi = track - atan(e / (V t_L))`), s.
pub const LINE_LOOKAHEAD_S: f64 = 8.0;

/// A run that cannot go on.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum SimError {
    /// An aircraft's DMS refused its input or configuration.
    #[error("aircraft '{aircraft}' at t = {t_s:.2} s: {error}")]
    Dms {
        /// Which aircraft.
        aircraft: String,
        /// When.
        t_s: f64,
        /// What the DMS said.
        error: DmsError,
    },
}

struct Body {
    init: AircraftInit,
    ac: Aircraft,
    vz_target: f64,
    /// Heading the mission asks for, and the slewing reference towards it (scripted turns).
    mission_heading: f64,
    mission_ref: f64,
    mission_rate: f64,
    /// The mission's track line: a point on it (the line's heading is `mission_heading`).
    line_origin: Vec3,
    dms: Option<Dms>,
    cmd: Option<(Command, f64)>,
    ra: Ra,
    manoeuvre: Option<ManoeuvreKind>,
    script_next: usize,
    samples: Vec<Sample>,
}

impl Body {
    fn state(&self) -> AircraftState {
        let h = heading_unit(self.ac.psi) * self.ac.v;
        AircraftState {
            pos_m: self.ac.pos,
            vel_m_s: Vec3::new(h.x, h.y, self.ac.vz),
        }
    }
}

/// Runs a scenario.
pub fn run(s: &Scenario) -> Result<RunResult, SimError> {
    let mut bodies: Vec<Body> = s
        .aircraft
        .iter()
        .map(|a| {
            let dms = a.spec.equipped.then(|| {
                let mut cfg = s.dms.clone();
                cfg.ownship.category = a.spec.category;
                cfg.ownship.limits = a.spec.limits.clone();
                Dms::new(cfg)
            });
            Ok(Body {
                init: a.clone(),
                ac: Aircraft::new(
                    a.pos_m,
                    wrap_two_pi(a.heading_rad),
                    a.spec.speed_m_s,
                    a.spec.vertical_speed_m_s,
                ),
                vz_target: a.spec.vertical_speed_m_s,
                mission_heading: a.heading_rad,
                mission_ref: a.heading_rad,
                mission_rate: 0.0,
                line_origin: a.pos_m,
                dms: dms.transpose().map_err(|error| SimError::Dms {
                    aircraft: a.spec.id.clone(),
                    t_s: 0.0,
                    error,
                })?,
                cmd: None,
                ra: Ra::None,
                manoeuvre: None,
                script_next: 0,
                samples: Vec::new(),
            })
        })
        .collect::<Result<_, SimError>>()?;
    let n = bodies.len();
    let mut res = RunResult::default();
    let mut pairs: Vec<PairResult> = (0..n)
        .flat_map(|i| ((i + 1)..n).map(move |j| (i, j)))
        .map(|(i, j)| PairResult {
            a: bodies[i].init.spec.id.clone(),
            b: bodies[j].init.spec.id.clone(),
            min_distance_m: f64::INFINITY,
            min_horizontal_m: f64::INFINITY,
            min_vertical_m: 0.0,
            t_min_s: 0.0,
            at_min_m: (Vec3::ZERO, Vec3::ZERO),
            nmac: false,
            loss_of_well_clear: false,
        })
        .collect();
    let well_clear = WellClear::default();
    let steps = (s.duration_s / s.dt_s).round() as usize;
    let dms_every = ((s.dms_period_s / s.dt_s).round() as usize).max(1);
    let mut out = CycleOutput::default();
    let mut intruders: Vec<Intruder> = Vec::with_capacity(n);
    for k in 0..=steps {
        let t = k as f64 * s.dt_s;
        if k % dms_every == 0 {
            let states: Vec<AircraftState> = bodies.iter().map(Body::state).collect();
            for i in 0..n {
                if bodies[i].dms.is_none() {
                    continue;
                }
                intruders.clear();
                intruders.extend((0..n).filter(|&j| j != i).map(|j| Intruder {
                    id: bodies[j].init.spec.id.clone(),
                    state: states[j],
                    category: bodies[j].init.spec.category,
                }));
                let b = &mut bodies[i];
                let dms = b.dms.as_mut().expect("checked");
                dms.step_into(t, &states[i], &intruders, &mut out)
                    .map_err(|error| SimError::Dms {
                        aircraft: b.init.spec.id.clone(),
                        t_s: t,
                        error,
                    })?;
                res.dms_cycles += 1;
                let adv = out.advisory;
                if adv.ra != b.ra {
                    res.advisories.push(AdvisoryEvent {
                        t_s: t,
                        aircraft: b.init.spec.id.clone(),
                        intruder: adv.intruder.map(|x| intruders[x].id.clone()),
                        encounter: adv.encounter,
                        ra: adv.ra,
                        rule: adv.rule,
                    });
                    b.ra = adv.ra;
                }
                b.vz_target = if adv.ra == Ra::LevelOff {
                    0.0
                } else {
                    b.vz_target
                };
                b.cmd = out.command.map(|c| (c, t));
                b.manoeuvre = dms.plan().map(|p| p.kind);
                if let (Some(c), Some(p)) = (out.command, dms.plan()) {
                    if c.started || (c.segment == 0 && c.elapsed_s == 0.0) {
                        let target = dms
                            .plan_target()
                            .filter(|x| !x.is_empty())
                            .map(str::to_string);
                        res.manoeuvres.push(ManoeuvreEvent {
                            t_s: t,
                            aircraft: b.init.spec.id.clone(),
                            intruder: target,
                            plan: p.clone(),
                            start_pos_m: b.ac.pos,
                            start_heading_rad: b.ac.psi,
                        });
                    }
                }
            }
        }
        for b in bodies.iter_mut() {
            apply_script(b, t);
            fly(b, t, s.dt_s);
        }
        for (p, (i, j)) in pairs
            .iter_mut()
            .zip((0..n).flat_map(|i| ((i + 1)..n).map(move |j| (i, j))))
        {
            let (a, b) = (bodies[i].state(), bodies[j].state());
            let d = b.pos_m - a.pos_m;
            let (dist, h) = (d.norm(), d.horizontal_norm());
            if dist < p.min_distance_m {
                p.min_distance_m = dist;
                p.min_vertical_m = d.z.abs();
                p.t_min_s = t;
                p.at_min_m = (a.pos_m, b.pos_m);
            }
            p.min_horizontal_m = p.min_horizontal_m.min(h);
            p.nmac |= is_nmac(h, d.z);
            p.loss_of_well_clear |= well_clear.lost(&a, &b);
        }
    }
    res.pairs = pairs;
    for b in bodies {
        let (origin, psi0) = (b.init.pos_m, b.init.heading_rad);
        let xt = |p: Vec3| (p - origin).dot(right_unit(psi0));
        let max_bank = b
            .samples
            .iter()
            .map(|x| x.bank_rad.abs())
            .fold(0.0, f64::max);
        res.aircraft.push(AircraftResult {
            id: b.init.spec.id.clone(),
            equipped: b.init.spec.equipped,
            max_bank_rad: max_bank,
            max_load_factor: load_factor(max_bank),
            max_cross_track_m: b
                .samples
                .iter()
                .map(|x| xt(x.pos_m).abs())
                .fold(0.0, f64::max),
            final_cross_track_m: b.samples.last().map_or(0.0, |x| xt(x.pos_m)),
        });
        res.tracks.push((b.init.spec.id.clone(), b.samples));
    }
    res.checks = crate::checks::evaluate(s, &res);
    Ok(res)
}

fn apply_script(b: &mut Body, t: f64) {
    while let Some(step) = b.init.spec.script.get(b.script_next) {
        if step.t_s > t + 1e-9 {
            break;
        }
        if let Some(turn) = step.turn_deg {
            b.mission_heading += turn.to_radians();
            b.line_origin = b.ac.pos;
            b.mission_rate = step.turn_rate_deg_s.unwrap_or(3.0).to_radians();
        }
        if let Some(vz) = step.vertical_speed_m_s {
            b.vz_target = vz;
        }
        if let Some(v) = step.speed_m_s {
            b.ac.v = v;
        }
        b.script_next += 1;
    }
}

/// One integration step: guidance, then the [`crate::flight`] model (bank dynamics,
/// coordinated-turn kinematics, eq. 4, 12).
fn fly(b: &mut Body, t: f64, dt: f64) {
    let lim = &b.init.spec.limits;
    // the mission reference slews towards the mission heading at the scripted turn rate
    let gap = b.mission_heading - b.mission_ref;
    let slew = gap.clamp(-b.mission_rate * dt, b.mission_rate * dt);
    b.mission_ref += slew;
    let (psi_ref, rate_ff) = match b.cmd {
        Some((c, t_cmd)) => (
            c.heading_rad + c.heading_rate_rad_s * (t - t_cmd),
            c.heading_rate_rad_s,
        ),
        // an equipped aircraft's autopilot follows its mission line once the DMS hands back;
        // a scripted turn in progress is flown as a heading slew
        None if b.dms.is_some() && gap.abs() < 1e-9 => {
            let e = (b.ac.pos - b.line_origin).dot(right_unit(b.mission_heading));
            (
                b.mission_heading - (e / (b.ac.v.max(1.0) * LINE_LOOKAHEAD_S)).atan(),
                0.0,
            )
        }
        None => (b.mission_ref, slew / dt),
    };
    // the sample is the state at the step's start with the bank and heading rate it flies
    let (pos, psi, vz) = (b.ac.pos, b.ac.psi, b.ac.vz);
    // a vertical escape's climb or descent while it is commanded, then its own vertical speed
    let vz_target = b
        .cmd
        .and_then(|(c, _)| c.vertical_speed_m_s)
        .unwrap_or(b.vz_target);
    let step = b.ac.step(lim, psi_ref, rate_ff, vz_target, dt);
    b.samples.push(Sample {
        t_s: t,
        pos_m: pos,
        heading_rad: wrap_two_pi(psi),
        heading_ref_rad: wrap_two_pi(psi_ref),
        speed_m_s: b.ac.v,
        vertical_speed_m_s: vz,
        bank_rad: b.ac.phi,
        bank_cmd_rad: step.phi_cmd,
        heading_rate_rad_s: step.psi_dot,
        heading_rate_cmd_rad_s: rate_ff,
        ra: b.ra,
        manoeuvre: b.manoeuvre,
    });
    // the scenarios record headings in [0, 2 pi)
    b.ac.psi = wrap_two_pi(b.ac.psi);
}

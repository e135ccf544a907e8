//! A follower that flies the published `commanded_heading_rate_rad_s` after a response delay,
//! in closed loop with the DMS (told that delay), as an outside harness would: the aircraft of
//! the evaluation ([`vfrcas_sim::flight::Aircraft`], bank lag included) at the DMS's 5 Hz, the
//! rate of the command published `tau` ago, nothing else (no heading loop of its own while it
//! is commanded; the mission's heading hold once the commands stop).
//!
//! Encounters: a seeded sweep of collision courses, every crossing angle, speeds 25-80 m/s for
//! the ownship and 15-80 m/s for the intruder, a start 60-90 s before the collision. None is
//! left out.

use std::collections::VecDeque;
use std::f64::consts::PI;
use vfrcas_core::dms::{Dms, DmsConfig, Guidance};
use vfrcas_core::geometry::{heading_unit, wrap_pi, Vec3};
use vfrcas_core::traffic::{AircraftState, Category, Intruder};
use vfrcas_eval::rng::Rng;
use vfrcas_sim::flight::Aircraft;

const DT_S: f64 = 0.2;

struct Flight {
    /// Largest |heading - initial heading| flown before the track capture, rad.
    flown_excursion_rad: f64,
    /// Largest |commanded_heading_rad - initial heading| published before the capture, rad.
    plan_excursion_rad: f64,
    /// Largest |commanded heading - heading| in the 10 s before the capture started, rad
    /// (`None`: the capture never started; printed by `print_sweep`).
    settled_error_rad: Option<f64>,
    /// Largest growth of |heading error| over its lowest earlier value in the parallel hold, rad.
    parallel_regrowth_rad: f64,
    /// Largest |heading error| over the last third of the capture, rad.
    capture_late_error_rad: f64,
    /// Still commanded at the end (the capture never handed back).
    commanded_at_end: bool,
}

fn fly(seed: u64, index: u64, tau: f64) -> Flight {
    let mut rng = Rng::for_encounter(seed, index);
    let v_own = 25.0 + 55.0 * rng.uniform();
    let v_int = 15.0 + 65.0 * rng.uniform();
    let crossing = 2.0 * PI * rng.uniform();
    let t_c = 60.0 + 30.0 * rng.uniform();
    let psi0 = 2.0 * PI * rng.uniform();
    // both reach the origin at t_c
    let own_pos = -heading_unit(psi0) * (v_own * t_c) + Vec3::new(0.0, 0.0, 1000.0);
    let int_h = psi0 + crossing;
    let int_pos = -heading_unit(int_h) * (v_int * t_c) + Vec3::new(0.0, 0.0, 1000.0);
    let intr_vel = heading_unit(int_h) * v_int;

    let mut cfg = DmsConfig::default();
    cfg.ownship.response_delay_s = tau;
    let mut dms = Dms::new(cfg.clone()).unwrap();
    let limits = cfg.ownship.limits.clone();
    let mut ac = Aircraft::new(own_pos, psi0, v_own, 0.0);
    let mut queue: VecDeque<(f64, Option<(f64, f64)>)> = VecDeque::new();
    let mut active: Option<(f64, f64)> = None;
    let mut plan_excursion: f64 = 0.0;
    let mut flown_excursion: f64 = 0.0;
    let mut capture_from: Option<f64> = None;
    let mut parallel: Vec<f64> = Vec::new();
    let mut hold_start: Option<f64> = None;
    let mut before_capture: Vec<(f64, f64)> = Vec::new();
    let mut capture_errors: Vec<f64> = Vec::new();
    let duration = t_c + 400.0;
    let steps = (duration / DT_S).round() as usize;
    let mut commanded_at_end = false;
    for k in 0..=steps {
        let t = k as f64 * DT_S;
        let own = AircraftState {
            pos_m: ac.pos,
            vel_m_s: heading_unit(ac.psi) * ac.v,
        };
        let intr = Intruder {
            id: "T".into(),
            state: AircraftState {
                pos_m: int_pos + intr_vel * t,
                vel_m_s: intr_vel,
            },
            category: Category::Powered,
        };
        let out = dms.step(t, &own, &[intr]).unwrap();
        let cmd = out.command.map(|c| (c.guidance_rate_rad_s, c.heading_rad));
        let phase = out.command.map(|c| c.guidance);
        if phase == Some(Guidance::Capture) && capture_from.is_none() {
            capture_from = Some(t);
        }
        if let Some((_, h)) = cmd {
            let e = wrap_pi(h - ac.psi);
            if capture_from.is_none() {
                plan_excursion = plan_excursion.max(wrap_pi(h - psi0).abs());
                // one hold after another, each from its start; the follower flies the hold's
                // own commands from tau after that (before, the manoeuvre's last ones)
                if phase == Some(Guidance::Parallel) {
                    let start = *hold_start.get_or_insert(t);
                    if t >= start + tau + 1.0 {
                        parallel.push(e);
                    }
                } else if hold_start.take().is_some() {
                    parallel.push(f64::NAN);
                }
                before_capture.push((t, e));
            } else {
                capture_errors.push(e);
            }
        }
        commanded_at_end = cmd.is_some();
        queue.push_back((t, cmd));
        // the command published tau ago is the one flown now
        while queue.front().is_some_and(|(ti, _)| *ti <= t - tau + 1e-9) {
            active = queue.pop_front().unwrap().1;
        }
        match active {
            // a rate follower: the delayed published rate, no heading loop of its own
            Some((rate, _)) => ac.step(&limits, ac.psi, rate, 0.0, DT_S),
            // the mission's own heading hold: back to the original heading
            None => ac.step(&limits, psi0, 0.0, 0.0, DT_S),
        };
        if capture_from.is_none() {
            flown_excursion = flown_excursion.max(wrap_pi(ac.psi - psi0).abs());
        }
    }
    let last_10s = capture_from.map(|tc| {
        before_capture
            .iter()
            .filter(|e| e.0 > tc - 10.0)
            .fold(0.0f64, |m, e| m.max(e.1.abs()))
    });
    // each parallel hold: |e| never grows back above what it was at any earlier time by more
    // than the DMS's 5 Hz quantisation
    let mut worst_regrowth: f64 = 0.0;
    let mut lowest = f64::INFINITY;
    for e in &parallel {
        if e.is_nan() {
            lowest = f64::INFINITY;
            continue;
        }
        lowest = lowest.min(e.abs());
        worst_regrowth = worst_regrowth.max(e.abs() - lowest);
    }
    let capture_late = {
        let n = capture_errors.len();
        capture_errors[n - n / 3..]
            .iter()
            .fold(0.0f64, |m, e| m.max(e.abs()))
    };
    Flight {
        flown_excursion_rad: flown_excursion,
        plan_excursion_rad: plan_excursion,
        settled_error_rad: last_10s,
        parallel_regrowth_rad: worst_regrowth,
        capture_late_error_rad: capture_late,
        commanded_at_end,
    }
}

fn sweep(tau: f64, n: u64) -> Vec<(u64, Flight)> {
    (0..n).map(|i| (i, fly(0x5eed, i, tau))).collect()
}

/// The manoeuvre and its return, flown by a follower 1, 5 and 12.5 s behind the published
/// rate (and, for reference, with none): its heading never swings beyond the plan's heading
/// change by more than a quarter of it plus 0.1 rad (the Smith predictor leaves the bank lag's
/// shortfall, corrected `tau` late: 0.26 rad at most in this sweep, on a 2.36 rad plan), and in
/// the parallel hold after the manoeuvre the heading error dies out: the return, and then the
/// capture, start only once it is within 0.035 rad (or the commands end).
/// Before, with the gain at 0.5 1/s behind 5 s, the heading swung 0, 48, 150, 17, -106, 65,
/// 198 deg.
#[test]
fn a_delayed_rate_follower_flies_the_manoeuvre_without_oscillating() {
    for tau in [0.0, 1.0, 5.0, 12.5] {
        for (i, f) in sweep(tau, 60) {
            let what = format!("tau {tau} s, encounter {i}");
            assert!(
                f.flown_excursion_rad <= 1.25 * f.plan_excursion_rad + 0.1,
                "{what}: flew {:.3} rad off the initial heading, the plan {:.3}",
                f.flown_excursion_rad,
                f.plan_excursion_rad
            );
            // the return starts only once the heading is within 0.035 rad of the track's:
            // reaching the capture (or the end of the commands) means the heading error of
            // the parallel hold died out
            assert!(
                f.settled_error_rad.is_some() || !f.commanded_at_end,
                "{what}: stuck before the capture"
            );
        }
    }
}

/// In each parallel hold, once the follower flies the hold's own commands (`tau` + 1 s into
/// it), the heading error does not grow back by more than 0.05 rad. (It failed in 1 of 60 at
/// 5 s, by 0.099 rad, until the feedback behind a delay compared with the plan's heading of
/// that long ago.)
#[test]
fn in_the_parallel_hold_the_heading_error_does_not_grow_back() {
    for tau in [0.0, 1.0, 5.0, 12.5] {
        for (i, f) in sweep(tau, 60) {
            assert!(
                f.parallel_regrowth_rad < 0.05,
                "tau {tau} s, encounter {i}: the heading error grew back by {:.3} rad in the parallel hold",
                f.parallel_regrowth_rad
            );
        }
    }
}

/// The capture of the original track behind a delay. With a fixed look-ahead of 8 s it failed
/// behind 12.5 s (and handed back only slowly behind 5 s): the capture closes a second loop
/// through the cross-track error whose phase margin is negative whenever the delay exceeds the
/// look-ahead; the look-ahead now grows with the delay (dms/guidance.rs). The capture is
/// stable behind every delay; behind 1 s and 5 s it also ends (aligned within 0.002 rad and
/// 5 m) within the 400 s flown after the closest approach. Behind 12.5 s the look-ahead of
/// 100 s makes it slow: about half of the encounters are still being captured, within
/// 0.007 rad of the track, when the flight ends, so only stability is asserted there: the
/// heading error over the last third of the capture is under 0.05 rad. A capture that ended is
/// aligned within 0.002 rad and 5 m by its end condition; its last third can be a short
/// transient (behind 1 s a 12 s capture starts 0.3 rad off, the follower still finishing the
/// return's last turn), so the bound applies to the captures still running.
#[test]
fn a_delayed_rate_follower_captures_the_track() {
    for tau in [1.0, 5.0, 12.5] {
        for (i, f) in sweep(tau, 20) {
            let still_running = f.commanded_at_end;
            assert!(
                !still_running || (tau > 5.0 && f.capture_late_error_rad < 0.05),
                "tau {tau} s, encounter {i}: late capture error {:.3} rad, still commanded: {}",
                f.capture_late_error_rad,
                f.commanded_at_end
            );
        }
    }
}

#[test]
#[ignore = "prints the sweep"]
fn print_sweep() {
    for tau in [0.0, 1.0, 5.0, 12.5] {
        for (i, f) in sweep(tau, 60) {
            println!(
                "tau {tau:5.1} #{i:2}: flown {:.3} plan {:.3} settled {:?} regrowth {:.3} capture {:.3} end {}",
                f.flown_excursion_rad, f.plan_excursion_rad, f.settled_error_rad, f.parallel_regrowth_rad, f.capture_late_error_rad, f.commanded_at_end
            );
        }
    }
}

/// How long after a plan's steady leg reaches the follower its heading is held to the
/// commanded one, s: the roll-in of the turn before it and the feedback on what the bank lag
/// left of it.
const STEADY_AFTER_S: f64 = 4.0;

/// A published command: its guidance rate, commanded heading and plan rate (NaN off a plan).
type Published = (f64, f64, f64);

/// A collision course whose intruder turns by 30-90 degrees at 3 deg/s, 10-40 s in, so that
/// the plan is revised while the follower `tau` behind still flies the previous one: the worst
/// |heading - the heading commanded `tau` ago| once a steady leg of a plan has reached the
/// follower (`tau` + 8 s after its turn: the feedback on a bank lag's shortfall reaches the
/// follower `tau` after it is seen), rad, and the number of plans started.
fn fly_against_a_turn(seed: u64, index: u64, tau: f64) -> (f64, usize) {
    let mut rng = Rng::for_encounter(seed, index);
    let v_own = 25.0 + 55.0 * rng.uniform();
    let v_int = 15.0 + 65.0 * rng.uniform();
    let crossing = 2.0 * PI * rng.uniform();
    let t_c = 60.0 + 30.0 * rng.uniform();
    let turn_at = 10.0 + 30.0 * rng.uniform();
    let turn =
        (30.0 + 60.0 * rng.uniform()).to_radians() * if rng.uniform() < 0.5 { -1.0 } else { 1.0 };
    let psi0 = 0.0;
    let own_pos = -heading_unit(psi0) * (v_own * t_c) + Vec3::new(0.0, 0.0, 1000.0);
    let mut int_h = psi0 + crossing;
    let mut int_pos = -heading_unit(int_h) * (v_int * t_c) + Vec3::new(0.0, 0.0, 1000.0);
    let mut cfg = DmsConfig::default();
    cfg.ownship.response_delay_s = tau;
    let mut dms = Dms::new(cfg.clone()).unwrap();
    let limits = cfg.ownship.limits.clone();
    let mut ac = Aircraft::new(own_pos, psi0, v_own, 0.0);
    let mut queue: VecDeque<(f64, Option<Published>)> = VecDeque::new();
    let mut active: Option<Published> = None;
    let (mut worst, mut plans) = (0.0f64, 0usize);
    let mut steady_since: Option<f64> = None;
    let mut turned = 0.0;
    for k in 0..=((t_c + 60.0) / DT_S) as usize {
        let t = k as f64 * DT_S;
        let own = AircraftState {
            pos_m: ac.pos,
            vel_m_s: heading_unit(ac.psi) * ac.v,
        };
        let intr = Intruder {
            id: "T".into(),
            state: AircraftState {
                pos_m: int_pos,
                vel_m_s: heading_unit(int_h) * v_int,
            },
            category: Category::Powered,
        };
        let out = dms.step(t, &own, &[intr]).unwrap();
        plans += usize::from(out.command.is_some_and(|c| c.started));
        // (guidance rate, commanded heading, the plan's own rate or NaN off a plan)
        let cmd = out.command.map(|c| {
            let plan_rate = match c.guidance {
                Guidance::Plan => c.heading_rate_rad_s,
                _ => f64::NAN,
            };
            (c.guidance_rate_rad_s, c.heading_rad, plan_rate)
        });
        queue.push_back((t, cmd));
        while queue.front().is_some_and(|(ti, _)| *ti <= t - tau + 1e-9) {
            active = queue.pop_front().unwrap().1;
        }
        // what reaches the follower now: a plan's steady leg (its own rate 0) held 8 s
        match active {
            Some((_, h, 0.0)) => {
                let since = *steady_since.get_or_insert(t);
                if t >= since + STEADY_AFTER_S {
                    worst = worst.max(wrap_pi(h - ac.psi).abs());
                }
            }
            _ => steady_since = None,
        }
        match active {
            Some((rate, _, _)) => ac.step(&limits, ac.psi, rate, 0.0, DT_S),
            None => ac.step(&limits, psi0, 0.0, 0.0, DT_S),
        };
        if t >= turn_at && turned != turn {
            let step = (turn - turned).clamp(-3f64.to_radians() * DT_S, 3f64.to_radians() * DT_S);
            turned += step;
            int_h += step;
        }
        int_pos = int_pos + heading_unit(int_h) * (v_int * DT_S);
    }
    (worst, plans)
}

/// Plans revised while the follower still flies the previous one's published commands: each
/// new plan starts from the heading those commands leave the follower on, and the feedback
/// compares with that predicted heading at the nominal gain, so every steady leg is flown on
/// its commanded heading, within 0.08 rad from 4 s after it reaches the follower (0.054 at
/// worst in this sweep). Before, a revision started from the heading the aircraft had at that
/// moment, the commands already published were flown on top of it, and the capped gain
/// (`1 / (4 tau)`) left the error for tens of seconds: 0.23 rad here, 2.7 rad in one flight of
/// 105 plans; behind 12.5 s a follower held 83 deg where the plan said 22 deg (evaluation
/// encounter 4137 of seed 2026, passing 74 m from the intruder it would have missed by 1640 m
/// unequipped). Then, with the predictor's pure integral of the rates, a short turn flown
/// short by the bank lag was corrected only a delay later: 0.36 rad off 4 s into a steady leg
/// (evaluation encounter 5498, behind 12.5 s: a 43 degree revision flown as 23, an NMAC at
/// 97 m); the predictor's roll model corrects it at once. And a stand-on's right orbit revised
/// 5 s into the first one (begun 55 degrees right of the track, where the published commands
/// leave the follower) ended with its final leg on the track's heading, a 55 degree step back
/// that neither the plan nor the verification had: encounter 17 behind 5 s, 0.59 rad off 4 s
/// into that leg; the orbit's final leg now holds the heading it ends on.
#[test]
fn a_plan_revised_behind_a_delay_is_flown_on_its_headings() {
    let mut revised = 0;
    for tau in [5.0, 12.5] {
        for i in 0..40 {
            let (worst, plans) = fly_against_a_turn(0x7a11, i, tau);
            revised += usize::from(plans > 1);
            assert!(
                worst < 0.08,
                "tau {tau} s, encounter {i}: a steady leg flown {worst:.3} rad off its heading ({plans} plans)"
            );
        }
    }
    // the sweep does revise plans behind the delay
    assert!(revised >= 10, "only {revised} flights revised their plan");
}

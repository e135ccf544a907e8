//! A plan nobody flies is dropped (issue 11, "plans that are not flown"): in a replay the
//! aircraft flies its recorded path, and a pilot may ignore the advisory. The DMS drops the
//! plan once the heading has been off the commanded one for `manoeuvre.not_flown_time_s`,
//! says so, judges afresh from the present state, and holds no manoeuvre past the encounter.
//! A follower that flies the plan never has it dropped.

mod common;

use common::{fly_loop, DT_S};
use vfrcas_core::dms::{Dms, DmsConfig, Guidance, Phase};
use vfrcas_core::geometry::Vec3;
use vfrcas_core::traffic::{AircraftState, Category, Intruder};

fn head_on(t: f64) -> Vec<Intruder> {
    let int = AircraftState::new([6000.0, 0.0, 1000.0], [-50.0, 0.0, 0.0]);
    vec![Intruder {
        id: "H".into(),
        state: AircraftState {
            pos_m: int.projected_m(t),
            vel_m_s: int.vel_m_s,
        },
        category: Category::Powered,
    }]
}

#[test]
fn a_plan_that_is_not_flown_is_dropped_and_the_encounter_judged_afresh() {
    let mut dms = Dms::new(DmsConfig::default()).unwrap();
    let own0 = AircraftState::new([0.0, 0.0, 1000.0], [50.0, 0.0, 0.0]);
    let (mut started, mut dropped) = (None, Vec::new());
    let mut last_command_s = None;
    // the ownship flies straight on whatever is commanded: the head-on meeting is at 60 s
    for k in 0..(400.0 / DT_S) as usize {
        let t = k as f64 * DT_S;
        let own = AircraftState {
            pos_m: own0.projected_m(t),
            vel_m_s: own0.vel_m_s,
        };
        let out = dms.step(t, &own, &head_on(t)).unwrap();
        if out.command.is_some_and(|c| c.guidance == Guidance::Plan) {
            started.get_or_insert(t);
        }
        if out.command.is_some() {
            last_command_s = Some(t);
        }
        if std::env::var_os("NF_DEBUG").is_some() && k % 10 == 0 {
            eprintln!(
                "{t:.0} {:?} {:?}",
                out.command.map(|c| (c.heading_rad, c.guidance)),
                dms.phase()
            );
        }
        if let Some(n) = out.not_flown {
            assert!(n.for_s >= 15.0 - 1e-9, "{n:?}");
            assert!(n.heading_error_rad.abs() > 0.6, "{n:?}");
            // judged afresh at once: any plan now is a new one, from the present state
            assert!(
                out.command.is_none_or(|c| c.started && c.elapsed_s == 0.0),
                "at {t}: {:?}",
                out.command
            );
            dropped.push(t);
        }
    }
    let started = started.expect("a manoeuvre is commanded for the head-on traffic");
    let first = *dropped.first().expect("the unflown plan is dropped");
    // the verification revises the plan from the present heading (a 20 degree escape, then
    // 30, ...): the heading is off by the tolerance (0.6 rad) once the revised plans together
    // ask for more than that, about 14 s after the first command; dropped 15 s later
    assert!(first - started < 32.0, "started {started}, dropped {first}");
    // nothing is held past the encounter: no command once the intruder is long gone
    let last = last_command_s.unwrap();
    assert!(
        last < 120.0,
        "a command at {last} s, 60 s after the meeting"
    );
    assert_eq!(dms.phase(), Phase::Idle);
}

#[test]
fn a_plan_that_is_flown_is_never_dropped() {
    for delay_s in [0.0, 5.0, 12.5] {
        let mut cfg = DmsConfig::default();
        cfg.ownship.response_delay_s = delay_s;
        let mut dms = Dms::new(cfg).unwrap();
        let mut dropped = None;
        let mut commanded = false;
        // the shared flyer follows the rate at once: behind a delay the DMS's follower model
        // is late, so the heading error seen is at most the plan's turn over the delay
        fly_loop(
            &mut dms,
            (Vec3::new(0.0, 0.0, 1000.0), 0.0, 50.0),
            &[],
            300.0,
            head_on,
            |own, _, out, _| {
                commanded |= out.command.is_some();
                if out.not_flown.is_some() {
                    dropped.get_or_insert(own.t_s);
                }
            },
        );
        assert!(commanded, "delay {delay_s}: a manoeuvre");
        assert_eq!(dropped, None, "delay {delay_s}: dropped at {dropped:?}");
    }
}

/// A follower that flies each published rate `response_delay_s` later (a remote pilot, a
/// lagging link), as the DMS's model assumes: its plan is never dropped, behind 1, 5 or 12.5 s.
#[test]
fn a_delayed_follower_of_the_published_rate_keeps_its_plan() {
    for delay_s in [1.0, 5.0, 12.5] {
        let mut cfg = DmsConfig::default();
        cfg.ownship.response_delay_s = delay_s;
        let mut dms = Dms::new(cfg).unwrap();
        let (mut pos, mut psi, v) = (Vec3::new(0.0, 0.0, 1000.0), 0.0f64, 50.0);
        let mut queue = std::collections::VecDeque::new();
        let (mut commanded, mut dropped) = (false, None);
        for k in 0..(400.0 / DT_S) as usize {
            let t = k as f64 * DT_S;
            let own = AircraftState {
                pos_m: pos,
                vel_m_s: vfrcas_core::geometry::heading_unit(psi) * v,
            };
            let out = dms.step(t, &own, &head_on(t)).unwrap();
            commanded |= out.command.is_some();
            if out.not_flown.is_some() {
                dropped.get_or_insert(t);
            }
            queue.push_back((t, out.command.map_or(0.0, |c| c.guidance_rate_rad_s)));
            let mut rate = 0.0;
            while queue
                .front()
                .is_some_and(|(tq, _)| *tq <= t - delay_s + 1e-9)
            {
                rate = queue.pop_front().unwrap().1;
            }
            // each step flies the command published `delay_s` ago (nothing before the first)
            pos = pos + vfrcas_core::geometry::heading_unit(psi) * (v * DT_S);
            psi += rate * DT_S;
        }
        assert!(commanded, "delay {delay_s}: a manoeuvre");
        assert_eq!(dropped, None, "delay {delay_s}: dropped");
    }
}

/// An autopilot that steers to the commanded heading with its own, lower bank limit (ArduPlane
/// on MAV_CMD_GUIDED_CHANGE_HEADING with a 45 degree roll limit, where the DMS plans 60): it
/// lags the plan but flies it, and is never taken for one that does not. Integrating the
/// published rates alone used to run the model past the commanded heading by the feedback meant
/// to bring the slow aircraft round, and dropped such plans after 15 s (issue 12).
#[test]
fn a_slower_heading_follower_keeps_its_plan() {
    for bank_deg in [45.0f64, 30.0] {
        let mut dms = Dms::new(DmsConfig::default()).unwrap();
        let (mut pos, mut psi, v) = (Vec3::new(0.0, 0.0, 1000.0), 0.0f64, 50.0);
        let max_rate = 9.81 * bank_deg.to_radians().tan() / v;
        let (mut commanded, mut dropped) = (false, None);
        for k in 0..(400.0 / DT_S) as usize {
            let t = k as f64 * DT_S;
            let own = AircraftState {
                pos_m: pos,
                vel_m_s: vfrcas_core::geometry::heading_unit(psi) * v,
            };
            let out = dms.step(t, &own, &head_on(t)).unwrap();
            commanded |= out.command.is_some();
            if out.not_flown.is_some() {
                dropped.get_or_insert(t);
            }
            if std::env::var_os("NF_DEBUG").is_some() && k % 5 == 0 {
                eprintln!(
                    "{t:.0} psi {psi:.2} {:?} {:?} {:?}",
                    out.command
                        .map(|c| (c.heading_rad, c.guidance_rate_rad_s, c.guidance)),
                    dms.phase(),
                    out.not_flown
                );
            }
            if let Some(c) = out.command {
                let e = vfrcas_core::geometry::wrap_pi(c.heading_rad - psi);
                psi += (e / 3.0).clamp(-max_rate, max_rate) * DT_S;
            }
            pos = pos + vfrcas_core::geometry::heading_unit(psi) * (v * DT_S);
        }
        assert!(commanded, "bank {bank_deg}: a manoeuvre");
        assert_eq!(dropped, None, "bank {bank_deg}: dropped");
    }
}

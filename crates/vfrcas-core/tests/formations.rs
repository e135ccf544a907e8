//! Formations and tows (issue 11): in 12 real tow episodes every side was advised against its
//! partner (the glider told to overtake the tug, the tug given last-resort manoeuvres after one
//! bad ground speed). A tug and its glider on the rope, 60 m apart on the same track, draw no
//! resolution against each other, on either side, through bad reports; other traffic gives way
//! to the unit as to an aircraft towing; once the rope breaks they are traffic again.

use vfrcas_core::dms::{AlertLevel, Dms, DmsConfig};
use vfrcas_core::traffic::{AircraftState, Category, Intruder};

fn dms(category: Category) -> Dms {
    let mut cfg = DmsConfig::default();
    cfg.ownship.category = category;
    Dms::new(cfg).unwrap()
}

fn tow_at(t: f64) -> (AircraftState, AircraftState) {
    // a climbing tow: 32 m/s, 2 m/s up, the glider 60 m behind and 5 m above the tug; every
    // 7 s one report of each has its ground speed 9 m/s off
    let glitch = if (t % 7.0) < 0.19 { 9.0 } else { 0.0 };
    let tug = AircraftState::new([32.0 * t, 0.0, 500.0 + 2.0 * t], [32.0 + glitch, 0.0, 2.0]);
    let glider = AircraftState::new(
        [32.0 * t - 60.0, 0.0, 505.0 + 2.0 * t],
        [32.0 - glitch, 0.0, 2.0],
    );
    (tug, glider)
}

#[test]
fn a_tug_and_its_glider_draw_no_resolution_against_each_other() {
    let (mut tug_dms, mut glider_dms) = (dms(Category::Powered), dms(Category::Glider));
    for k in 0..(300.0 / 0.2) as usize {
        let t = k as f64 * 0.2;
        let (tug, glider) = tow_at(t);
        for (name, d, own, other, cat) in [
            ("tug", &mut tug_dms, tug, glider, Category::Glider),
            ("glider", &mut glider_dms, glider, tug, Category::Powered),
        ] {
            let out = d
                .step(
                    t,
                    &own,
                    &[Intruder {
                        id: "partner".into(),
                        state: other,
                        category: cat,
                    }],
                )
                .unwrap();
            assert!(
                out.alert_level() <= AlertLevel::Traffic && out.command.is_none(),
                "{name} at {t:.1} s: {:?} {:?} {:?}",
                out.alert_level(),
                out.advisory,
                out.command
            );
        }
    }
}

#[test]
fn other_traffic_gives_way_to_the_tow_and_a_rope_break_ends_it() {
    // a powered ownship converging with the tow from its left: by the sides it would have the
    // right of way, but an aircraft towing has it (SERA.3210 (c)(2)(iv)), once the tow is seen
    let mut own_dms = dms(Category::Powered);
    let mut last = None;
    for k in 0..(30.0 / 0.2) as usize {
        let t = k as f64 * 0.2;
        let (tug, glider) = tow_at(t);
        // the ownship flies west across the tow's track, meeting the tug there at 59 s: the
        // tow is on its left
        let own = AircraftState::new([1900.0, 2376.0 - 40.0 * t, 560.0], [0.0, -40.0, 0.0]);
        let traffic = [
            Intruder {
                id: "tug".into(),
                state: tug,
                category: Category::Powered,
            },
            Intruder {
                id: "glider".into(),
                state: glider,
                category: Category::Glider,
            },
        ];
        let out = own_dms.step(t, &own, &traffic).unwrap();
        last = Some(out);
    }
    let out = last.unwrap();
    let tug = out.intruders.iter().find(|r| r.index == 0).unwrap();
    assert_eq!(
        tug.assessment.right_of_way,
        vfrcas_core::dms::assess::RightOfWay::Intruder,
        "{:?} fresh {:?}",
        tug.assessment,
        tug.fresh
    );
    // the rope breaks at 30 s: the glider slows to 25 m/s; 2 s later the tug's DMS sees it as
    // traffic again (no partner)
    let mut tug_dms = dms(Category::Powered);
    let mut partner_after_break = Vec::new();
    for k in 0..(40.0 / 0.2) as usize {
        let t = k as f64 * 0.2;
        let (tug, mut glider) = tow_at(t.min(30.0));
        let tug = AircraftState::new([32.0 * t, 0.0, 500.0 + 2.0 * t], tug.vel_m_s.to_array());
        if t > 30.0 {
            glider = AircraftState::new(
                [32.0 * 30.0 - 60.0 + 25.0 * (t - 30.0), 0.0, 565.0],
                [25.0, 0.0, 0.0],
            );
        }
        let out = tug_dms
            .step(
                t,
                &tug,
                &[Intruder {
                    id: "g".into(),
                    state: glider,
                    category: Category::Glider,
                }],
            )
            .unwrap();
        if t > 30.0 {
            partner_after_break.push((t, out.intruders[0].partner));
        }
    }
    let ended = partner_after_break
        .iter()
        .find(|(_, p)| !p)
        .map(|(t, _)| *t);
    assert!(ended.is_some_and(|t| t <= 32.6), "{partner_after_break:?}");
}

/// Gliders circling together in a thermal (issue 11: a real 80 m / 427 ft pass of two circling
/// gliders drew no advisory). Circling the same way at 25 m/s on 90 m circles, half a turn
/// apart and 130 m (427 ft) apart vertically, their velocities differ by the circle: they are
/// never taken for a formation, each is reported to the other inside AF1 and AF2 whenever they
/// are close, and, outside the small-UAS volume vertically (250 ft) and holding their distance
/// (the range does not close: no encounter), neither is told to manoeuvre.
#[test]
fn gliders_circling_in_one_thermal_are_traffic_not_partners() {
    let (r, v) = (90.0, 25.0);
    let w = v / r;
    let glider = |t: f64, phase: f64, z: f64| {
        let a = w * t + phase;
        AircraftState::new(
            [r * a.cos(), r * a.sin(), z],
            [-v * a.sin(), v * a.cos(), 0.0],
        )
    };
    let mut d = dms(Category::Glider);
    let (mut flagged_cycles, mut close_cycles) = (0, 0);
    for k in 0..(120.0 / 0.2) as usize {
        let t = k as f64 * 0.2;
        let own = glider(t, 0.0, 1200.0);
        let other = glider(t, 2.4, 1330.0);
        let out = d
            .step(
                t,
                &own,
                &[Intruder {
                    id: "G2".into(),
                    state: other,
                    category: Category::Glider,
                }],
            )
            .unwrap();
        let rep = &out.intruders[0];
        assert!(
            !rep.partner && !rep.matching,
            "at {t}: taken for a formation"
        );
        assert!(
            out.alert_level() <= AlertLevel::Traffic,
            "at {t}: {:?}",
            out.advisory
        );
        if (other.pos_m - own.pos_m).horizontal_norm() < 200.0 {
            close_cycles += 1;
            flagged_cycles += usize::from(rep.detection.af1 && rep.detection.af2);
        }
    }
    assert!(close_cycles > 0);
    assert_eq!(
        flagged_cycles, close_cycles,
        "reported inside AF1 and AF2 whenever close"
    );
}

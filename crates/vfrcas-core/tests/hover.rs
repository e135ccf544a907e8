//! A hovering multirotor (issue 12, "multirotor hover"): with a ground speed of 0 it used to get
//! an input error every cycle, so no protection and no warning. With `hover.enabled` it is
//! protected by moves, sized by the verification, and flown here in closed loop by a simulated
//! multirotor that is not the DMS's own model (acceleration-limited, not a first-order lag).

use vfrcas_core::dms::advise::{Ra, Rule};
use vfrcas_core::dms::hover::{Keeps, SideFrom, Vertical};
use vfrcas_core::dms::{AlertLevel, Dms, DmsConfig};
use vfrcas_core::geometry::Vec3;
use vfrcas_core::traffic::{AircraftState, Category, Intruder};

fn hovering_config() -> DmsConfig {
    let mut cfg = DmsConfig::default();
    cfg.hover.enabled = true;
    cfg
}

fn intruder(id: &str, pos: [f64; 3], vel: [f64; 3], t: f64) -> Intruder {
    let s = AircraftState::new(pos, vel);
    Intruder {
        id: id.into(),
        state: AircraftState {
            pos_m: s.projected_m(t),
            vel_m_s: s.vel_m_s,
        },
        category: Category::Powered,
    }
}

#[test]
fn a_hovering_aeroplane_is_still_an_input_error_and_a_multirotor_is_not() {
    let own = AircraftState::new([0.0, 0.0, 100.0], [0.0, 0.0, 0.0]);
    let traffic = [intruder("H", [3000.0, 0.0, 100.0], [-40.0, 0.0, 0.0], 0.0)];
    let mut plane = Dms::new(DmsConfig::default()).unwrap();
    let e = plane.step(0.0, &own, &traffic).unwrap_err().to_string();
    assert!(e.contains("below the minimum"), "{e}");
    let mut copter = Dms::new(hovering_config()).unwrap();
    let out = copter.step(0.0, &own, &traffic).unwrap();
    assert_eq!(out.intruders.len(), 1);
    // the intruder's right of way: a hovering aircraft has no course to stand on
    assert_eq!(
        out.intruders[0].assessment.right_of_way,
        vfrcas_core::dms::assess::RightOfWay::Intruder
    );
}

/// Simulated multirotor: it reaches the commanded velocity at 3 m/s^2 at most (not the DMS's
/// first-order lag), and holds its position (velocity 0) when no move is commanded.
struct Copter {
    pos: Vec3,
    vel: Vec3,
}

impl Copter {
    /// Its state as the DMS reads it.
    fn state(&self) -> AircraftState {
        AircraftState {
            pos_m: self.pos,
            vel_m_s: self.vel,
        }
    }

    fn fly(&mut self, command: Option<Vec3>, dt: f64) {
        let want = command.unwrap_or(Vec3::new(0.0, 0.0, 0.0));
        let dv = want - self.vel;
        let n = dv.norm();
        let step = 3.0 * dt;
        self.vel = if n <= step {
            want
        } else {
            self.vel + dv * (step / n)
        };
        self.pos = self.pos + self.vel * dt;
    }
}

struct Flight {
    min_horizontal_m: f64,
    min_slant_ok: bool,
    first_move: Option<(f64, Ra, Vec3, Keeps, Vertical)>,
    levels: Vec<AlertLevel>,
    ended_at: Option<f64>,
    rules: Vec<Rule>,
}

/// Flies the copter (nose north) against one intruder for `duration` s.
fn fly(start: [f64; 3], vel: [f64; 3], heading: Option<f64>, duration: f64) -> Flight {
    let mut dms = Dms::new(hovering_config()).unwrap();
    dms.declare_heading(heading);
    let mut c = Copter {
        pos: Vec3::new(0.0, 0.0, 100.0),
        vel: Vec3::new(0.0, 0.0, 0.0),
    };
    let dt = 0.2;
    let mut f = Flight {
        min_horizontal_m: f64::INFINITY,
        min_slant_ok: true,
        first_move: None,
        levels: Vec::new(),
        ended_at: None,
        rules: Vec::new(),
    };
    for k in 0..(duration / dt) as usize {
        let t = k as f64 * dt;
        let own = c.state();
        let traffic = [intruder("T", start, vel, t)];
        let out = dms.step(t, &own, &traffic).unwrap();
        let level = out.alert_level();
        if f.levels.last() != Some(&level) {
            f.levels.push(level);
        }
        if let Some(m) = out.hover {
            f.rules.push(out.advisory.rule);
            f.first_move
                .get_or_insert((t, out.advisory.ra, m.velocity_m_s, m.keeps, m.vertical));
            assert!(m.velocity_m_s.horizontal_norm() <= 10.0 + 1e-9);
            let want = if heading.is_some() {
                SideFrom::Heading
            } else {
                SideFrom::Threat
            };
            assert_eq!(m.side_from, want);
        } else if f.first_move.is_some() && f.ended_at.is_none() {
            f.ended_at = Some(t);
        }
        c.fly(out.hover.map(|m| m.velocity_m_s), dt);
        let d = traffic[0].state.projected_m(dt) - c.pos;
        f.min_horizontal_m = f.min_horizontal_m.min(d.horizontal_norm());
        // never inside the NMAC volume (500 ft, 100 ft)
        if d.horizontal_norm() < 152.4 && d.z.abs() < 30.48 {
            f.min_slant_ok = false;
        }
    }
    f
}

#[test]
fn a_hovering_multirotor_moves_to_the_head_on_intruders_left() {
    // 40 m/s from 4 km north, straight at the hovering copter, co-altitude
    let f = fly([4000.0, 0.0, 100.0], [-40.0, 0.0, 0.0], Some(0.0), 140.0);
    let (t, ra, v, keeps, _) = f.first_move.expect("a move is asked for");
    // the move is due about a minute before the intruder would arrive (100 s)
    assert!((10.0..=45.0).contains(&t), "first move at {t} s");
    // away from the side the intruder turns to by the rules (its right, the copter's left):
    // to the copter's right, east
    assert_eq!(ra, Ra::RightRight);
    assert!(v.y > 0.0, "{v:?}");
    assert!(keeps >= Keeps::Nmac, "{keeps:?}");
    assert!(f.min_slant_ok);
    // well clear (2000 ft) is kept, moving level at 10 m/s
    assert!(f.min_horizontal_m > 609.6, "{} m", f.min_horizontal_m);
    assert!(f.rules.iter().all(|r| *r == Rule::Hover));
    assert!(f.levels.contains(&AlertLevel::Resolution), "{:?}", f.levels);
    // the move ends once stopping is clear, and nothing is asked after
    let end = f.ended_at.expect("the move ends");
    assert!(end < 140.0, "{end}");
    assert_eq!(
        f.levels,
        [AlertLevel::None, AlertLevel::Resolution, AlertLevel::None]
    );
}

#[test]
fn without_a_heading_the_side_is_seen_from_the_threat() {
    let f = fly([4000.0, 0.0, 100.0], [-40.0, 0.0, 0.0], None, 60.0);
    let (_, ra, v, _, _) = f.first_move.expect("a move is asked for");
    // looking north at the threat, the move east is to the right
    assert!(v.y > 0.0, "{v:?}");
    assert_eq!(ra, Ra::RightRight);
    // the same move seen from a nose pointing south is to the left
    let g = fly(
        [4000.0, 0.0, 100.0],
        [-40.0, 0.0, 0.0],
        Some(std::f64::consts::PI),
        60.0,
    );
    let (_, ra_south, v_south, _, _) = g.first_move.unwrap();
    assert!(v_south.y > 0.0);
    assert_eq!(ra_south, Ra::LeftLeft);
}

#[test]
fn a_crossing_intruder_and_one_that_climbs_at_it_are_both_avoided() {
    // from the east at 35 m/s, crossing straight over the copter
    let f = fly([0.0, 3500.0, 100.0], [0.0, -35.0, 0.0], Some(0.0), 160.0);
    assert!(f.first_move.is_some());
    assert!(f.min_slant_ok);
    assert!(f.min_horizontal_m > 250.0, "{}", f.min_horizontal_m);
    // from the north-west, descending through the copter's altitude
    let g = fly(
        [2500.0, -2500.0, 300.0],
        [-25.0, 25.0, -2.0],
        Some(0.0),
        160.0,
    );
    assert!(g.first_move.is_some());
    assert!(g.min_slant_ok);
}

#[test]
fn traffic_passing_well_clear_draws_no_move() {
    // 40 m/s, passing 1.5 km abeam
    let f = fly([4000.0, 1500.0, 100.0], [-40.0, 0.0, 0.0], Some(0.0), 140.0);
    assert!(f.first_move.is_none(), "{:?}", f.first_move);
    assert!(
        f.levels.iter().all(|l| *l == AlertLevel::None),
        "{:?}",
        f.levels
    );
    // 1000 ft above, level
    let g = fly([4000.0, 0.0, 405.0], [-40.0, 0.0, 0.0], Some(0.0), 140.0);
    assert!(g.first_move.is_none(), "{:?}", g.first_move);
}

#[test]
fn a_fast_multirotor_turns_as_an_aeroplane_does() {
    // above hover.below_speed_m_s the turns of layers 1-4 apply
    let mut dms = Dms::new(hovering_config()).unwrap();
    let own = AircraftState::new([0.0, 0.0, 100.0], [20.0, 0.0, 0.0]);
    let out = dms
        .step(
            0.0,
            &own,
            &[intruder("H", [2000.0, 0.0, 100.0], [-40.0, 0.0, 0.0], 0.0)],
        )
        .unwrap();
    assert!(out.hover.is_none());
    assert_ne!(out.advisory.rule, Rule::Hover);
}

#[test]
fn bad_hover_settings_are_refused_with_their_name() {
    let mut cfg = hovering_config();
    cfg.hover.max_speed_m_s = 0.0;
    let e = Dms::new(cfg).unwrap_err().to_string();
    assert!(
        e.contains("hover.max_speed_m_s") && e.contains("m/s"),
        "{e}"
    );
    let mut cfg = hovering_config();
    cfg.hover.response_time_s = f64::NAN;
    assert!(Dms::new(cfg)
        .unwrap_err()
        .to_string()
        .contains("hover.response_time_s"));
}

#[test]
fn two_intruders_and_a_five_second_delay_are_avoided_by_one_move() {
    let mut cfg = hovering_config();
    cfg.ownship.response_delay_s = 5.0;
    let mut dms = Dms::new(cfg).unwrap();
    dms.declare_heading(Some(0.0));
    let mut c = Copter {
        pos: Vec3::new(0.0, 0.0, 100.0),
        vel: Vec3::new(0.0, 0.0, 0.0),
    };
    // the copter flies what was commanded 5 s ago
    let mut commands: std::collections::VecDeque<Option<Vec3>> = Default::default();
    let dt = 0.2;
    let (mut min_a, mut min_b, mut moved) = (f64::INFINITY, f64::INFINITY, false);
    for k in 0..(160.0 / dt) as usize {
        let t = k as f64 * dt;
        let own = c.state();
        let traffic = [
            intruder("A", [4000.0, 0.0, 100.0], [-40.0, 0.0, 0.0], t),
            intruder("B", [0.0, 3600.0, 110.0], [0.0, -36.0, 0.0], t),
        ];
        let out = dms.step(t, &own, &traffic).unwrap();
        moved |= out.hover.is_some();
        commands.push_back(out.hover.map(|m| m.velocity_m_s));
        let flown = if commands.len() > (5.0 / dt) as usize {
            commands.pop_front().unwrap()
        } else {
            None
        };
        c.fly(flown, dt);
        // the separation as a fraction of the NMAC volume (500 ft, 100 ft): above 1 outside
        let d = |i: &Intruder| {
            let d = i.state.projected_m(dt) - c.pos;
            (d.horizontal_norm() / 152.4).max(d.z.abs() / 30.48)
        };
        min_a = min_a.min(d(&traffic[0]));
        min_b = min_b.min(d(&traffic[1]));
        assert!(
            c.pos.z >= 100.0 - 60.0 - 1.0,
            "descended {} m",
            100.0 - c.pos.z
        );
    }
    assert!(moved);
    // outside the NMAC tier kept by the last resort (NMAC + 150 m) or the same vertically
    assert!(min_a > 1.9 && min_b > 1.9, "{min_a}, {min_b}");
}

#[test]
fn no_descent_below_the_floor() {
    // a slow copter (1 m/s sideways) cannot clear a co-altitude intruder sideways: its best
    // effort is to get out of the intruder's altitude, down (tried first) or up; with the
    // floor 20 m below, never down
    let first_vertical = |floor: Option<f64>| {
        let mut cfg = hovering_config();
        cfg.hover.floor_altitude_m = floor;
        cfg.hover.max_speed_m_s = 1.0;
        let mut dms = Dms::new(cfg).unwrap();
        let own = AircraftState::new([0.0, 0.0, 100.0], [0.0, 0.0, 0.0]);
        let mut seen = Vec::new();
        for k in 0..60 {
            let t = k as f64;
            let traffic = [intruder("T", [2500.0, 0.0, 100.0], [-40.0, 0.0, 0.0], t)];
            let out = dms.step(t, &own, &traffic).unwrap();
            if let Some(m) = out.hover {
                seen.push(m.vertical);
            }
        }
        seen
    };
    let free = first_vertical(None);
    assert!(free.contains(&Vertical::Descend), "{free:?}");
    let floored = first_vertical(Some(80.0));
    assert!(!floored.is_empty());
    assert!(!floored.contains(&Vertical::Descend), "{floored:?}");
    assert!(floored.contains(&Vertical::Climb), "{floored:?}");
}

/// A multirotor on its way (8 m/s north, under `hover.below_speed_m_s`) flies its cruise again
/// whenever no move is commanded, as a mission controller does. Its move must end only when
/// that cruise is clear: ended when stopping was clear, it was handed back a cruise that met
/// the threat again, and a JSBSim F450 flew four moves against one glider (issue 13).
#[test]
fn a_multirotor_on_its_way_is_handed_back_a_cruise_that_is_clear() {
    for (name, start, vel) in [
        ("head-on", [2400.0, 0.0, 100.0], [-20.0, 0.0, 0.0]),
        ("from the right", [640.0, 1600.0, 100.0], [0.0, -20.0, 0.0]),
        ("from the left", [640.0, -1600.0, 100.0], [0.0, 20.0, 0.0]),
    ] {
        let mut dms = Dms::new(hovering_config()).unwrap();
        dms.declare_heading(Some(0.0));
        let cruise = Vec3::new(8.0, 0.0, 0.0);
        let mut c = Copter {
            pos: Vec3::new(0.0, 0.0, 100.0),
            vel: cruise,
        };
        let dt = 0.2;
        let (mut episodes, mut moving, mut min_h) = (0, false, f64::INFINITY);
        let mut first: Option<Vec3> = None;
        for k in 0..(240.0 / dt) as usize {
            let t = k as f64 * dt;
            let own = c.state();
            let traffic = [intruder("G", start, vel, t)];
            let out = dms.step(t, &own, &traffic).unwrap();
            let command = out.hover.map(|m| m.velocity_m_s);
            if command.is_some() && !moving {
                episodes += 1;
            }
            moving = command.is_some();
            first = first.or(command);
            c.fly(Some(command.unwrap_or(cruise)), dt);
            let d = traffic[0].state.projected_m(dt) - c.pos;
            min_h = min_h.min(d.horizontal_norm());
        }
        assert_eq!(episodes, 1, "{name}: {episodes} moves");
        assert!(!moving, "{name}: still moving at the end");
        assert!(min_h > 609.6, "{name}: {min_h} m");
        // head-on, the least change of the cruise that keeps well clear is a side-step on its
        // way, not a reversal; from the side, 2000 ft from a 20 m/s crossing is kept only by
        // staying short of the crossing's track, and the move backs away from it
        let v = first.expect("a move");
        if name == "head-on" {
            assert!(v.x > 0.0, "{name}: the move is {v:?}");
        } else {
            assert!(v.y * vel[1] > 0.0, "{name}: the move is {v:?}");
        }
    }
}

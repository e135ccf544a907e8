//! The vertical dimension of the alert levels (issue 11): a resolution needs a predicted loss
//! of the protection volume in both planes, with both vertical rates. IFR traffic passing
//! level 1000 ft apart gets traffic information at most, on both sides; traffic climbing or
//! descending through the ownship's level gets a resolution, in time.

use vfrcas_core::dms::{AlertLevel, Dms, DmsConfig};
use vfrcas_core::geometry::FT_M;
use vfrcas_core::traffic::{AircraftState, Category, Intruder};

/// Both aircraft fly straight (neither follows any advisory) for `t_end_s`; every cycle each
/// one's DMS judges the other. Returns, per side, the highest alert level, the time to the
/// closest approach when a resolution (or more) was first given, and whether a manoeuvre was
/// ever commanded.
fn fly_straight(a: AircraftState, b: AircraftState, t_end_s: f64) -> [(AlertLevel, f64, bool); 2] {
    let mut dms = [
        Dms::new(DmsConfig::default()).unwrap(),
        Dms::new(DmsConfig::default()).unwrap(),
    ];
    let mut worst = [(AlertLevel::None, f64::NAN, false); 2];
    // the horizontal closest approach of the straight lines
    let d = b.pos_m - a.pos_m;
    let w = b.vel_m_s - a.vel_m_s;
    let t_cpa = -(d.x * w.x + d.y * w.y) / (w.x * w.x + w.y * w.y);
    let dt = 0.2;
    for k in 0..(t_end_s / dt) as usize {
        let t = k as f64 * dt;
        let at = |s: &AircraftState| AircraftState {
            pos_m: s.projected_m(t),
            vel_m_s: s.vel_m_s,
        };
        for (side, (own, other)) in [(at(&a), at(&b)), (at(&b), at(&a))].into_iter().enumerate() {
            let traffic = [Intruder {
                id: "other".into(),
                state: other,
                category: Category::Powered,
            }];
            let out = dms[side].step(t, &own, &traffic).unwrap();
            let level = out.alert_level();
            if level >= AlertLevel::Resolution && worst[side].1.is_nan() {
                worst[side].1 = t_cpa - t;
            }
            worst[side].0 = worst[side].0.max(level);
            worst[side].2 |= out.command.is_some();
        }
    }
    worst
}

#[test]
fn level_traffic_1000_ft_apart_gets_no_resolution() {
    // head-on, crossing at 120 degrees, and in trail with an overtaker; 1000 ft apart, level
    let base = 3000.0;
    let cases = [
        ("head-on", [-60.0, 0.0], [12_000.0, 0.0], [-60.0, 0.0]),
        ("crossing", [60.0, 0.0], [6000.0, -3464.0], [-30.0, 52.0]),
        ("overtaken", [60.0, 0.0], [-3000.0, 20.0], [90.0, 0.0]),
    ];
    for (name, own_v, int_p, int_v) in cases {
        for separation_ft in [1000.0, 900.0] {
            let own = AircraftState::new([0.0, 0.0, base], [own_v[0], own_v[1], 0.0]);
            let intr = AircraftState::new(
                [int_p[0], int_p[1], base + separation_ft * FT_M],
                [int_v[0], int_v[1], 0.0],
            );
            for (side, (level, _, manoeuvred)) in
                fly_straight(own, intr, 200.0).into_iter().enumerate()
            {
                assert!(
                    level <= AlertLevel::Traffic && !manoeuvred,
                    "{name}, {separation_ft} ft, side {side}: {level:?}, manoeuvred {manoeuvred}"
                );
            }
        }
    }
}

#[test]
fn traffic_climbing_or_descending_through_the_level_gets_a_resolution_in_time() {
    // head-on, meeting in 90 s; the intruder starts 1000 ft above (or below) and crosses the
    // ownship's level at the meeting at 1000 ft/min... 667 ft/min
    for (start_ft, rate_ft_min) in [(1000.0, -667.0), (-1000.0, 667.0), (1500.0, -1000.0)] {
        let own = AircraftState::new([0.0, 0.0, 3000.0], [60.0, 0.0, 0.0]);
        let intr = AircraftState::new(
            [10_800.0, 0.0, 3000.0 + start_ft * FT_M],
            [-60.0, 0.0, rate_ft_min * FT_M / 60.0],
        );
        for (side, (level, lead_s, _)) in fly_straight(own, intr, 120.0).into_iter().enumerate() {
            assert!(
                level >= AlertLevel::Resolution && lead_s >= 30.0,
                "from {start_ft} ft at {rate_ft_min} ft/min, side {side}: {level:?} {lead_s:.0} s before"
            );
        }
    }
}

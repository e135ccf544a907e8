//! An ownship that cannot turn (a balloon) resolves by climbing or descending
//! (`dms/climb_only.rs`), flown in closed loop: it holds its heading, follows the commanded
//! vertical speed, and keeps out of the NMAC volume, where it had been told to turn and met the
//! traffic.

use vfrcas_core::dms::advise::{Ra, Rule};
use vfrcas_core::dms::{Dms, DmsConfig};
use vfrcas_core::separation::{NMAC_HORIZONTAL_M, NMAC_VERTICAL_M};
use vfrcas_core::traffic::{AircraftState, Category, Intruder};

/// What one flight shows.
#[derive(Debug, Default)]
struct Flown {
    /// Entered the NMAC cylinder.
    nmac: bool,
    /// Smallest vertical distance while horizontally within the NMAC radius, m.
    min_vertical_in_radius_m: f64,
    /// A heading rate was ever commanded.
    turned: bool,
    /// The vertical escape's first cycle: its rule, advisory, commanded vertical speed and the
    /// range then.
    first: Option<(Rule, Ra, f64, f64)>,
    /// Changes of the commanded sense (climb to descend or back).
    reversals: u32,
}

/// A balloon at 5 m/s heading north at 1000 m against `intruder` (flying straight), 0.2 s
/// cycles for `t_end_s`; the balloon flies the commanded vertical speed (its own 0 without one).
fn fly(intruder: AircraftState, cfg: DmsConfig, t_end_s: f64) -> Flown {
    let mut cfg = cfg;
    cfg.ownship.category = Category::Balloon;
    let mut dms = Dms::new(cfg).unwrap();
    let (mut own, mut intr) = (
        AircraftState::new([0.0, 0.0, 1000.0], [5.0, 0.0, 0.0]),
        intruder,
    );
    let dt = 0.2;
    let mut f = Flown {
        min_vertical_in_radius_m: f64::INFINITY,
        ..Flown::default()
    };
    for k in 0..(t_end_s / dt) as usize {
        let t = k as f64 * dt;
        let traffic = [Intruder {
            id: "T".into(),
            state: intr,
            category: Category::Powered,
        }];
        let out = dms.step(t, &own, &traffic).unwrap();
        let vz = out
            .command
            .and_then(|c| c.vertical_speed_m_s)
            .unwrap_or(0.0);
        if let Some(c) = out.command {
            f.turned |= c.heading_rate_rad_s != 0.0 || c.guidance_rate_rad_s != 0.0;
            if c.vertical_speed_m_s.is_some() && f.first.is_none() {
                let d = intr.pos_m - own.pos_m;
                f.first = Some((out.advisory.rule, out.advisory.ra, vz, d.horizontal_norm()));
            }
        }
        own.vel_m_s.z = vz;
        own.pos_m = own.projected_m(dt);
        intr.pos_m = intr.projected_m(dt);
        let d = intr.pos_m - own.pos_m;
        if d.horizontal_norm() < NMAC_HORIZONTAL_M {
            f.min_vertical_in_radius_m = f.min_vertical_in_radius_m.min(d.z.abs());
            f.nmac |= d.z.abs() < NMAC_VERTICAL_M;
        }
    }
    f
}

#[test]
fn a_balloon_descends_from_head_on_traffic_above_and_climbs_from_traffic_below() {
    for (dz, want) in [(10.0, -2.5), (-10.0, 2.5)] {
        let intr = AircraftState::new([2500.0, 0.0, 1000.0 + dz], [-50.0, 0.0, 0.0]);
        let f = fly(intr, DmsConfig::default(), 60.0);
        assert!(!f.nmac && !f.turned && f.reversals == 0, "{f:?}");
        let (rule, ra, vz, _) = f.first.expect("a vertical escape");
        assert_eq!((rule, ra, vz), (Rule::Vertical, Ra::Hold, want), "{f:?}");
        assert!(f.min_vertical_in_radius_m > NMAC_VERTICAL_M, "{f:?}");
    }
    // without a vertical speed to fly it has nothing, and meets the traffic
    let mut flat = DmsConfig::default();
    flat.resolution.vertical_speed_m_s = 0.0;
    let intr = AircraftState::new([2500.0, 0.0, 1010.0], [-50.0, 0.0, 0.0]);
    let f = fly(intr, flat, 60.0);
    assert!(f.nmac && f.first.is_none(), "{f:?}");
}

/// Traffic converging from the right gives way to a balloon by category: the balloon stands on
/// and holds while a climb or descent begun a decision slack later would still keep the NMAC
/// volume grown by 150 m (105 m vertically: 36 s of descent at 2.5 m/s from 15 m), and acts
/// only then, about 42 s before the traffic reaches it, not when the loss of well clear is
/// first predicted (a give-way aircraft's resolution, 75 s ahead and more).
#[test]
fn a_balloon_standing_on_holds_until_its_last_resort() {
    // from the right (east), 60 m/s west, crossing 200 m ahead of the balloon in 80 s, 15 m
    // above
    let intr = AircraftState::new([600.0, 4800.0, 1015.0], [0.0, -60.0, 0.0]);
    let f = fly(intr, DmsConfig::default(), 110.0);
    assert!(!f.nmac && !f.turned && f.reversals == 0, "{f:?}");
    let (rule, ra, vz, range_m) = f.first.expect("a vertical escape");
    assert_eq!((rule, ra, vz), (Rule::Vertical, Ra::Hold, -2.5), "{f:?}");
    // held some 35 s, then acted about 42-48 s (2.5-2.9 km) before the crossing
    assert!(
        (2400.0..3000.0).contains(&range_m),
        "acted at {range_m} m: {f:?}"
    );
}

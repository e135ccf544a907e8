//! Issue 11: a taxiing glider at 3.5 kt was given a turn at 7 rad/s with a 0.26 m radius and
//! no `manoeuvre_error`, because the stall speed defaulted to 0. Below the default stall speed
//! (a small fixed-wing UAS) no coordinated turn is planned, and the output says why; the only
//! resolution is then a climb or descent on the heading held (dms/climb_only.rs).

use vfrcas_core::aircraft::DEFAULT_STALL_SPEED_M_S;
use vfrcas_core::class::AircraftClass;
use vfrcas_core::dms::{Dms, DmsConfig};
use vfrcas_core::traffic::{AircraftState, Category, Intruder};

#[test]
fn no_turn_is_planned_below_the_stall_speed() {
    let v = 3.5 * 0.514_444;
    assert!(v < DEFAULT_STALL_SPEED_M_S);
    let mut flat = DmsConfig::default();
    flat.resolution.vertical_speed_m_s = 0.0;
    let mut dms = Dms::new(flat).unwrap();
    let own = AircraftState::new([0.0, 0.0, 300.0], [v, 0.0, 0.0]);
    let traffic = [Intruder {
        id: "H".into(),
        state: AircraftState::new([1500.0, 0.0, 300.0], [-50.0, 0.0, 0.0]),
        category: Category::Powered,
    }];
    let out = dms.step(0.0, &own, &traffic).unwrap();
    assert!(out.command.is_none(), "{:?}", out.command);
    assert!(dms.plan().is_none());
    let e = out
        .plan_error
        .expect("the output says why no manoeuvre is flown");
    assert!(e.to_string().contains("bank"), "{e}");
    // with the vertical escape, no turn either: the heading held, a climb
    let mut dms = Dms::new(DmsConfig::default()).unwrap();
    let out = dms.step(0.0, &own, &traffic).unwrap();
    assert!(out.plan_error.is_some());
    let c = out.command.expect("the climb is commanded");
    assert_eq!(
        (
            c.heading_rate_rad_s,
            c.guidance_rate_rad_s,
            c.vertical_speed_m_s
        ),
        (0.0, 0.0, Some(2.5))
    );
    // above it, the same encounter is flown
    let mut dms = Dms::new(DmsConfig::default()).unwrap();
    let own = AircraftState::new([0.0, 0.0, 300.0], [30.0, 0.0, 0.0]);
    let out = dms.step(0.0, &own, &traffic).unwrap();
    assert!(out.command.is_some() && out.plan_error.is_none());
}

/// A glider replayed as the ownship (its class from the data) is planned with a glider's
/// stall speed, not the 12 m/s default: at 22 m/s it can bank only to where its turn stall
/// speed (eq. 6) meets its speed, about 48 degrees, and a tug towing a glider at 24 m/s only
/// about 23 degrees; a 30 m/s powered UAV keeps the default.
/// The heading rate of the turn planned for an ownship of this kind flying north at `v` (m/s)
/// against head-on traffic 1500 m ahead at 30 m/s.
fn plan_rate(category: Option<Category>, class: Option<AircraftClass>, v: f64) -> f64 {
    let mut cfg = DmsConfig::default();
    cfg.ownship.set_class(category, class);
    let mut dms = Dms::new(cfg).unwrap();
    let own = AircraftState::new([0.0, 0.0, 300.0], [v, 0.0, 0.0]);
    let traffic = [Intruder {
        id: "H".into(),
        state: AircraftState::new([1500.0, 0.0, 300.0], [-30.0, 0.0, 0.0]),
        category: Category::Powered,
    }];
    let out = dms.step(0.0, &own, &traffic).unwrap();
    assert!(out.plan_error.is_none(), "{:?}", out.plan_error);
    dms.plan().expect("a turn").heading_rate_rad_s
}

/// The largest rate at `v` (m/s) for a stall speed `stall` (m/s): at the bank where
/// V_stall / sqrt(cos phi) = V (eq. 6).
fn rate_at(stall: f64, v: f64) -> f64 {
    9.80665 * ((stall / v).powi(2)).acos().tan() / v
}

#[test]
fn the_ownships_class_sets_the_floor_of_its_stall_speed() {
    let plan_rate = |category: Option<Category>, v: f64| plan_rate(category, None, v);
    let glider = plan_rate(Some(Category::Glider), 22.0);
    assert!(glider <= rate_at(18.0, 22.0) + 1e-9, "{glider}");
    let unclassed = plan_rate(None, 22.0);
    assert!(unclassed > rate_at(18.0, 22.0) + 0.05, "{unclassed}");
    let tug = plan_rate(Some(Category::Towing), 24.0);
    assert!(tug <= rate_at(23.0, 24.0) + 1e-9, "{tug}");
    let uav = plan_rate(Some(Category::Powered), 30.0);
    assert_eq!(uav, plan_rate(None, 30.0));
    // a configured stall speed above the floor stands
    let mut cfg = DmsConfig::default();
    cfg.ownship.limits.stall_speed_m_s = 21.0;
    cfg.ownship.set_class(Some(Category::Glider), None);
    assert_eq!(cfg.ownship.limits.stall_speed_m_s, 21.0);
    assert_eq!(cfg.ownship.category, Category::Glider);
}

/// The ADS-B emitter category sets the floor when the data gives one: an airliner (A3) is
/// planned with a 60 m/s stall speed, a light aircraft (A1) with 20 m/s, so that at 25 m/s it
/// is held to about 50 degrees of bank where the 12 m/s default allows the 60 degree limit; a
/// paraglider (B4, a glider for the rules) keeps the default, not the sailplane's 18 m/s; a
/// tug towing keeps the towing floor above its light class's.
#[test]
fn the_emitter_category_sets_the_floor() {
    let set = |category: Option<Category>, class: Option<AircraftClass>| {
        let mut cfg = DmsConfig::default();
        cfg.ownship.set_class(category, class);
        (cfg.ownship.category, cfg.ownship.limits.stall_speed_m_s)
    };
    let default = DEFAULT_STALL_SPEED_M_S;
    assert_eq!(
        set(None, Some(AircraftClass::Large)),
        (Category::Powered, 60.0)
    );
    assert_eq!(
        set(None, Some(AircraftClass::Light)),
        (Category::Powered, 20.0)
    );
    assert_eq!(
        set(None, Some(AircraftClass::Glider)),
        (Category::Glider, 18.0)
    );
    assert_eq!(
        set(None, Some(AircraftClass::LighterThanAir)),
        (Category::Balloon, default)
    );
    assert_eq!(
        set(None, Some(AircraftClass::Uav)),
        (Category::Powered, default)
    );
    assert_eq!(
        set(Some(Category::Glider), Some(AircraftClass::Ultralight)),
        (Category::Glider, default)
    );
    assert_eq!(
        set(Some(Category::Towing), Some(AircraftClass::Light)),
        (Category::Towing, 23.0)
    );
    // the type's category wins over the class's
    assert_eq!(
        set(Some(Category::Towing), Some(AircraftClass::Glider)).0,
        Category::Towing
    );
    // in flight: the light aircraft's largest planned rate at 25 m/s is the bank where its
    // turn stall speed meets its speed
    let rate = plan_rate(None, Some(AircraftClass::Light), 25.0);
    assert!(rate <= rate_at(20.0, 25.0) + 1e-9, "{rate}");
    let unclassed = plan_rate(None, None, 25.0);
    assert!(unclassed > rate_at(20.0, 25.0) + 0.05, "{unclassed}");
}

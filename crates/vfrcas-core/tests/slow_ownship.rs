//! Issue 11: a taxiing glider at 3.5 kt was given a turn at 7 rad/s with a 0.26 m radius and
//! no `manoeuvre_error`, because the stall speed defaulted to 0. Below the default stall speed
//! (a small fixed-wing UAS) no coordinated turn is planned, and the output says why.

use vfrcas_core::aircraft::DEFAULT_STALL_SPEED_M_S;
use vfrcas_core::dms::{Dms, DmsConfig};
use vfrcas_core::traffic::{AircraftState, Category, Intruder};

#[test]
fn no_turn_is_planned_below_the_stall_speed() {
    let v = 3.5 * 0.514_444;
    assert!(v < DEFAULT_STALL_SPEED_M_S);
    let mut dms = Dms::new(DmsConfig::default()).unwrap();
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
    // above it, the same encounter is flown
    let mut dms = Dms::new(DmsConfig::default()).unwrap();
    let own = AircraftState::new([0.0, 0.0, 300.0], [30.0, 0.0, 0.0]);
    let out = dms.step(0.0, &own, &traffic).unwrap();
    assert!(out.command.is_some() && out.plan_error.is_none());
}

//! Closed-loop properties of the verified resolution (dms/verify.rs) with the default
//! configuration (the small-UAS volume): the ownship follows the published guidance against one
//! straight-flying intruder on a collision course from any bearing, at any speeds in the
//! evaluation's ranges, with any miss under 150 m, in every encounter type and either duty.
//! The generators are not narrowed.

mod common;

use common::fly_loop;
use proptest::prelude::*;
use std::f64::consts::PI;
use vfrcas_core::dms::advise::{Ra, Rule};
use vfrcas_core::dms::assess::RightOfWay;
use vfrcas_core::dms::{Dms, DmsConfig};
use vfrcas_core::geometry::{heading_unit, Vec3};
use vfrcas_core::separation::NMAC_HORIZONTAL_M;
use vfrcas_core::traffic::{AircraftState, Category, Intruder};

/// An intruder flying `heading` at `speed` that passes `miss` m from the straight ownship
/// (north at `v_own` from the origin) at `t_c` s.
fn intruder(v_own: f64, heading: f64, speed: f64, t_c: f64, miss: f64) -> AircraftState {
    let meet = Vec3::new(v_own * t_c, miss, 1000.0);
    let vel = heading_unit(heading) * speed;
    AircraftState {
        pos_m: meet - vel * t_c,
        vel_m_s: vel,
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(160))]

    /// No NMAC, whatever the geometry, and a stand-on aircraft holds until its last resort:
    /// its first advisory is a hold, and when it turns the rule says last resort.
    #[test]
    fn every_encounter_is_resolved_without_an_nmac(
        v_own in 25.0f64..80.0,
        v_int in 15.0f64..120.0,
        heading in 0.0f64..(2.0 * PI),
        t_c in 45.0f64..90.0,
        miss in -150.0f64..150.0,
    ) {
        let int = intruder(v_own, heading, v_int, t_c, miss);
        // not closing at all (the intruder outruns a tail chase the wrong way): nothing to do
        prop_assume!((int.pos_m - Vec3::new(0.0, 0.0, 1000.0)).horizontal_norm() > 200.0);
        let mut dms = Dms::new(DmsConfig::default()).unwrap();
        let mut first: Option<(Ra, Rule, RightOfWay)> = None;
        let mut stand_on_turned_early: Option<(f64, Ra, Rule)> = None;
        let mut last_resort = false;
        let sep = fly_loop(
            &mut dms,
            (Vec3::new(0.0, 0.0, 1000.0), 0.0, v_own),
            &[int],
            t_c + 60.0,
            |t| vec![Intruder {
                id: "T".into(),
                state: AircraftState { pos_m: int.projected_m(t), vel_m_s: int.vel_m_s },
                category: Category::Powered,
            }],
            |own, _, out, _| {
                let adv = out.advisory;
                if adv.ra == Ra::None {
                    return;
                }
                let row = out.intruders.first().map(|r| r.assessment.right_of_way);
                let f = *first.get_or_insert((adv.ra, adv.rule, row.unwrap_or(RightOfWay::Neither)));
                // until its last resort, a stand-on aircraft does not turn (after it, another
                // resolution may follow)
                last_resort |= adv.rule == Rule::LastResort;
                let stand_on = f.2 == RightOfWay::Ownship && f.0 == Ra::Hold;
                if stand_on && !last_resort && adv.ra.turn_sign() != 0 {
                    stand_on_turned_early.get_or_insert((own.t_s, adv.ra, adv.rule));
                }
            },
        );
        prop_assert!(sep[0] > NMAC_HORIZONTAL_M, "passed at {:.1} m; first {:?}", sep[0], first);
        prop_assert!(
            stand_on_turned_early.is_none(),
            "a stand-on aircraft turned before its last resort: {:?}, first {:?}",
            stand_on_turned_early,
            first
        );
    }
}

/// Eq. 4 with the airspeed: `psi_dot = g tan(phi) / V_a`. The same head-on encounter at 50 m/s
/// over the ground, flown at 40 m/s through the air (a 10 m/s tailwind), turns 50/40 times
/// faster; an implausible airspeed is refused with the field named, and changes nothing.
#[test]
fn the_airspeed_sets_the_turn_rate() {
    use vfrcas_core::dms::CycleOutput;
    let own = AircraftState::new([0.0, 0.0, 1000.0], [50.0, 0.0, 0.0]);
    let int = Intruder {
        id: "H".into(),
        state: AircraftState::new([3000.0, 0.0, 1000.0], [-50.0, 0.0, 0.0]),
        category: Category::Powered,
    };
    let rate = |airspeed: Option<f64>| {
        let mut dms = Dms::new(DmsConfig::paper()).unwrap();
        let mut out = CycleOutput::default();
        dms.step_into_with_airspeed(0.0, &own, airspeed, std::slice::from_ref(&int), &mut out)
            .unwrap();
        dms.plan()
            .expect("a head-on manoeuvre starts")
            .heading_rate_rad_s
    };
    let (ground, air) = (rate(None), rate(Some(40.0)));
    assert!(
        (air / ground - 50.0 / 40.0).abs() < 1e-9,
        "{air} vs {ground}"
    );
    let mut dms = Dms::new(DmsConfig::default()).unwrap();
    let mut out = CycleOutput::default();
    for bad in [0.0, -3.0, f64::NAN, 1e6] {
        let e = dms
            .step_into_with_airspeed(0.0, &own, Some(bad), std::slice::from_ref(&int), &mut out)
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("ownship.airspeed_m_s:"), "{e}");
    }
    // nothing changed: the same time is still accepted
    dms.step_into_with_airspeed(0.0, &own, Some(45.0), &[int], &mut out)
        .unwrap();
}

/// The stand-on aircraft's last resort keeps the protection volume by default
/// (`resolution.last_resort_keeps = "well_clear"`): against an unequipped give-way intruder
/// converging from the left, or overtaking it, it holds, then acts at the last point where it
/// can still stay well clear alone, and passes outside the small-UAS volume (2000 ft). With
/// `last_resort_keeps = "nmac"` the same flight holds longer and passes inside it, outside the
/// NMAC volume.
#[test]
fn a_stand_on_aircraft_stays_well_clear_alone() {
    use vfrcas_core::dms::LastResortKeeps;
    let small_uas_m = 2000.0 * vfrcas_core::geometry::FT_M;
    // (intruder heading, speed): converging from the left at 45, 90 and 120 degrees, and an
    // overtaker from dead astern
    for (heading_deg, v_int) in [(45.0, 40.0), (90.0, 40.0), (120.0, 30.0), (0.0, 75.0)] {
        let heading = f64::to_radians(heading_deg);
        let fly = |keeps: LastResortKeeps| {
            let mut cfg = DmsConfig::default();
            cfg.resolution.last_resort_keeps = keeps;
            let mut dms = Dms::new(cfg).unwrap();
            let int = intruder(50.0, heading, v_int, 70.0, 0.0);
            let mut first = None;
            let mut acted_s = None;
            let sep = fly_loop(
                &mut dms,
                (Vec3::new(0.0, 0.0, 1000.0), 0.0, 50.0),
                &[int],
                130.0,
                |t| {
                    vec![Intruder {
                        id: "T".into(),
                        state: AircraftState {
                            pos_m: int.projected_m(t),
                            vel_m_s: int.vel_m_s,
                        },
                        category: Category::Powered,
                    }]
                },
                |own, _, out, _| {
                    let adv = out.advisory;
                    if adv.ra != Ra::None {
                        first.get_or_insert(adv.ra);
                    }
                    if adv.rule == Rule::LastResort {
                        acted_s.get_or_insert(own.t_s);
                    }
                },
            );
            (sep[0], first, acted_s)
        };
        let (wc, wc_first, wc_acted) = fly(LastResortKeeps::WellClear);
        let (nmac, _, nmac_acted) = fly(LastResortKeeps::Nmac);
        let case = format!("intruder {heading_deg} deg at {v_int} m/s");
        assert_eq!(wc_first, Some(Ra::Hold), "{case}: stands on first");
        let (wc_acted, nmac_acted) = (
            wc_acted.expect("a last resort"),
            nmac_acted.expect("a last resort"),
        );
        assert!(wc > small_uas_m, "{case}: passed at {wc:.0} m");
        assert!(
            nmac_acted > wc_acted && nmac < small_uas_m && nmac > NMAC_HORIZONTAL_M,
            "{case}: the NMAC last resort acts at {nmac_acted} s (well clear {wc_acted} s), \
             passes at {nmac:.0} m"
        );
    }
}

/// The overtaken aircraft's last resort turns away from an overtaker that comes up on its right
/// (the overtaker itself gives way to the right, passing on the ownship's right): the smaller
/// turn, not the right-turn habit of the no-duty case. Overtakers from 120 degrees right of the
/// nose to 4 degrees off dead astern, starting 2-3 km away, on collision courses. (Nearly
/// astern the left turn is only a little smaller: with the no-duty case's 45-degree right-turn
/// preference applied here too, the one from 175 degrees and 2.5 km was turned into. Closer
/// to dead astern than that both sides need about the same turn and either may be flown.)
#[test]
fn the_overtaken_last_resort_turns_away_from_an_overtaker_on_the_right() {
    for bearing_deg in [120.0, 150.0, 170.0, 175.0, 176.0] {
        for start_range in [2000.0, 2500.0, 3000.0] {
            let (v_own, t_c) = (30.0, 70.0);
            // the overtaker starts `bearing_deg` right of the nose and meets the ownship at t_c
            let b = f64::to_radians(bearing_deg);
            let meet = Vec3::new(v_own * t_c, 0.0, 1000.0);
            let start = Vec3::new(start_range * b.cos(), start_range * b.sin(), 1000.0);
            let vel = (meet - start) * (1.0 / t_c);
            let int = AircraftState {
                pos_m: start,
                vel_m_s: vel,
            };
            let mut dms = Dms::new(DmsConfig::default()).unwrap();
            let mut last_resort_ra = None;
            let mut encounter = None;
            fly_loop(
                &mut dms,
                (Vec3::new(0.0, 0.0, 1000.0), 0.0, v_own),
                &[int],
                t_c + 30.0,
                |t| {
                    vec![Intruder {
                        id: "O".into(),
                        state: AircraftState {
                            pos_m: int.projected_m(t),
                            vel_m_s: int.vel_m_s,
                        },
                        category: Category::Powered,
                    }]
                },
                |_, _, out, _| {
                    if out.advisory.ra != Ra::None {
                        encounter.get_or_insert(out.advisory.encounter);
                    }
                    if out.advisory.rule == Rule::LastResort && out.advisory.ra.turn_sign() != 0 {
                        last_resort_ra.get_or_insert(out.advisory.ra);
                    }
                },
            );
            let case = format!("{bearing_deg} deg, from {start_range} m: {encounter:?}");
            if encounter != Some(vfrcas_core::dms::assess::Encounter::Overtaken) {
                continue;
            }
            let ra = last_resort_ra.unwrap_or_else(|| panic!("{case}: no last resort"));
            assert!(
                ra.turn_sign() < 0,
                "{case}: turned {ra:?}, towards the overtaker's side"
            );
        }
    }
}

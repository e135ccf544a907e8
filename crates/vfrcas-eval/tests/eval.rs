//! The evaluation's metrics on hand-made cases and on the five recorded encounters of
//! `data/encounters/` (MIT Lincoln Laboratory pairing tool), whose miss distances and
//! well-clear outcomes `data/README.md` gives.

use std::sync::atomic::{AtomicBool, Ordering};
use vfrcas_core::dms::DmsConfig;
use vfrcas_core::geometry::FT_M;
use vfrcas_core::separation::WellClear;
use vfrcas_eval::encounter::{generate, read_recorded, EncounterModel};
use vfrcas_eval::engine::{fly, Configuration, Thresholds};
use vfrcas_eval::{merge_reports, report_json, run, EvalConfig, Shard};

fn thresholds() -> Thresholds {
    Thresholds {
        well_clear: WellClear::default(),
        well_clear_small: EvalConfig::default().small_uas_well_clear,
    }
}

fn unequipped() -> Configuration {
    EvalConfig::default().configuration[0].clone()
}

fn data(file: &str) -> Option<String> {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../data/encounters")
        .join(file);
    std::fs::read_to_string(p).ok()
}

/// X-Val: data/README.md — HMD/VMD about 150/211, 139/664, 1483/717, 421/245, 359/481 ft;
/// none an NMAC; 1, 4 and 5 lose DO-365 well clear.
#[test]
fn the_five_recorded_encounters() {
    let expected = [
        (150.0, 211.0, true),
        (139.0, 664.0, false),
        (1483.0, 717.0, false),
        (421.0, 245.0, true),
        (359.0, 481.0, true),
    ];
    let Some(_) = data("1.txt") else {
        panic!("data/encounters/1.txt is missing from the checkout");
    };
    for (k, (hmd_ft, vmd_ft, lowc)) in expected.iter().enumerate() {
        let name = format!("{}.txt", k + 1);
        let e =
            read_recorded(&data(&name).unwrap(), &name, k as u64).unwrap_or_else(|e| panic!("{e}"));
        assert!((e.duration_s - 179.9).abs() < 1e-6);
        let o = fly(
            &e,
            &unequipped(),
            &DmsConfig::default(),
            &thresholds(),
            0,
            None,
        );
        let (h, v) = (o.min_horizontal_m / FT_M, o.vertical_at_min_m / FT_M);
        assert!(
            (h - hmd_ft).abs() < 2.0,
            "{name}: HMD {h:.1} ft, README {hmd_ft}"
        );
        assert!(
            (v - vmd_ft).abs() < 2.0,
            "{name}: VMD {v:.1} ft, README {vmd_ft}"
        );
        assert!(
            (o.t_min_s - 150.0).abs() < 3.0,
            "{name}: CPA at {} s",
            o.t_min_s
        );
        assert!(!o.nmac, "{name}: NMAC");
        assert_eq!(o.loss_of_well_clear, *lowc, "{name}: loss of well clear");
        assert!(o.max_deviation_m < 1e-9 && o.first_alert_s.is_none());
    }
}

#[test]
fn recorded_files_with_errors_say_file_and_line() {
    let good = data("1.txt").expect("data/encounters/1.txt");
    let lines: Vec<&str> = good.lines().collect();
    let with = |k: usize, new: &str| {
        let mut l = lines.clone();
        l[k] = new;
        l.join("\n")
    };
    let cases = [
        (
            with(0, "NAME, x, north, alt, trk, gs, vs, time"),
            "e.txt:1:",
        ),
        (
            with(1, "unitless, [m], [m], [m], [deg], [mps], [mps], [s]"),
            "e.txt:2:",
        ),
        (
            with(5, "OWNSHIP, 0.000, abc, 2759.320, 0.00, 156.23, 0.00, 0.3"),
            "e.txt:6: north: 'abc'",
        ),
        (
            with(5, "OWNSHIP, 0.000, 46.863, 2759.320, 0.00, 156.23, 0.00"),
            "e.txt:6: expected 8",
        ),
        (
            with(
                5,
                "OWNSHIP, 0.000, 46.863, 2759.320, 0.00, 156.23, 0.00, 0.1",
            ),
            "e.txt:6: time 0.1 s does not increase",
        ),
        (
            with(5, "OWNSHIP, 0.000, 46.863, 2759.320, 0.00, -5, 0.00, 0.3"),
            "e.txt:6: gs",
        ),
        (
            with(5, "THIRD, 0.000, 46.863, 2759.320, 0.00, 156.23, 0.00, 0.3"),
            "e.txt:1803: a third aircraft 'INTRUDER'",
        ),
        (
            lines[..1000].join("\n"),
            "e.txt:0: an encounter has two aircraft, found 1",
        ),
        (
            [&lines[..1000], &lines[1802..1900]].concat().join("\n"),
            "e.txt:0: the two aircraft need the same number of rows",
        ),
        (String::new(), "e.txt:0: empty file"),
    ];
    for (text, want) in cases {
        let e = read_recorded(&text, "e.txt", 0)
            .err()
            .unwrap_or_else(|| panic!("accepted: {want}"))
            .to_string();
        assert!(
            e.starts_with(want) || e.contains(want),
            "want '{want}' in: {e}"
        );
    }
}

/// A generated encounter has its closest approach where the model put it.
#[test]
fn generated_encounters_meet_their_cpa() {
    let model = EncounterModel {
        manoeuvre_probability: 0.0,
        intruder_vertical_speed_m_s: vfrcas_eval::encounter::Dist::Constant { value: 0.0 },
        ..Default::default()
    };
    for i in 0..40 {
        let e = generate(&model, 11, i);
        assert_eq!(e, generate(&model, 11, i), "deterministic");
        let o = fly(
            &e,
            &unequipped(),
            &DmsConfig::default(),
            &thresholds(),
            0,
            None,
        );
        // the generator's own draw of HMD, time and VMD, drawn in its order
        let mut r = vfrcas_eval::rng::Rng::for_encounter(11, i);
        let t = model.t_cpa_s.sample(&mut r);
        let hmd = model.hmd_m.sample(&mut r);
        let vmd = model.vmd_m.sample(&mut r);
        assert!(
            (o.min_horizontal_m - hmd).abs() < 25.0,
            "{i}: min {} vs hmd {hmd}",
            o.min_horizontal_m
        );
        assert!(
            (o.t_min_s - t).abs() < 2.0 || hmd < 30.0,
            "{i}: at {} vs {t}",
            o.t_min_s
        );
        assert!(
            (o.vertical_at_min_m - vmd.abs()).abs() < 1.0,
            "{i}: vmd {} vs {vmd}",
            o.vertical_at_min_m
        );
        // NMAC: 500 ft and 100 ft at once (away from the thresholds, where the 0.2 s step decides)
        if hmd < 140.0 && vmd.abs() < 28.0 {
            assert!(o.nmac, "{i}: hmd {hmd} vmd {vmd} and no NMAC");
        }
        if hmd > 165.0 || vmd.abs() > 33.0 {
            assert!(!o.nmac, "{i}: hmd {hmd} vmd {vmd} and an NMAC");
        }
    }
}

/// The same report whatever the thread count, and shards that merge into the whole exactly.
#[test]
fn deterministic_and_shards_merge_exactly() {
    let cfg = EvalConfig {
        encounters: 300,
        ..Default::default()
    };
    let names: Vec<String> = cfg.configuration.iter().map(|c| c.name.clone()).collect();
    let source = vfrcas_eval::generated(&cfg);
    let all = Shard::all(cfg.encounters);
    let one = run(
        &cfg,
        &source,
        all,
        1,
        &AtomicBool::new(false),
        &mut |_, _| {},
    );
    let two = run(
        &cfg,
        &source,
        all,
        2,
        &AtomicBool::new(false),
        &mut |_, _| {},
    );
    assert_eq!(one.tallies, two.tallies);
    assert_eq!(one.worst, two.worst);
    assert!(!one.partial && one.completed == 300);
    let whole = report_json(&names, &one, cfg.seed, serde_json::json!({}));
    let parts: Vec<serde_json::Value> = (1..=3)
        .map(|k| {
            report_json(
                &names,
                &run(
                    &cfg,
                    &source,
                    Shard {
                        total: cfg.encounters,
                        k,
                        n: 3,
                    },
                    2,
                    &AtomicBool::new(false),
                    &mut |_, _| {},
                ),
                cfg.seed,
                serde_json::json!({}),
            )
        })
        .collect();
    let merged = merge_reports(&parts).unwrap();
    assert_eq!(merged["configurations"], whole["configurations"]);
    assert_eq!(merged["encounters"], 300);
    // the DMS cuts the NMAC risk: autonomous against unequipped
    let rr = &whole["configurations"][1]["risk_ratio_nmac"];
    let unequipped_nmac = whole["configurations"][0]["nmac_count"].as_u64().unwrap();
    assert!(
        unequipped_nmac > 5,
        "the test set needs NMACs to compare: {unequipped_nmac}"
    );
    assert!(rr["ratio"].as_f64().unwrap() < 0.5, "risk ratio {rr}");
    assert!(merge_reports(&[whole.clone(), {
        let mut w = whole.clone();
        w["seed"] = 9.into();
        w
    }])
    .unwrap_err()
    .contains("seed"));
}

#[test]
fn shards_cover_the_set_once() {
    for (total, n) in [(10u64, 3u64), (7, 7), (5, 9), (1000, 64)] {
        let mut seen: Vec<u64> = (1..=n)
            .flat_map(|k| {
                let s = Shard { total, k, n };
                (0..s.len()).map(move |j| s.index(j))
            })
            .collect();
        seen.sort();
        assert_eq!(seen, (0..total).collect::<Vec<_>>(), "{total} in {n}");
    }
}

/// The example file in `eval/` is the defaults, written out.
#[test]
fn the_example_configuration_is_the_default() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../eval/example.toml"
    ))
    .unwrap();
    let cfg: EvalConfig = toml::from_str(&text).unwrap_or_else(|e| panic!("{e}"));
    cfg.validate().unwrap();
    assert_eq!(cfg, EvalConfig::default());
}

/// The planner-flown ownship (`planner = true`) avoids collision courses within the Aerosonde's
/// speed range: the planner keeps it out of the intruder's protection sphere.
#[test]
fn the_planner_configuration_avoids_collision_courses() {
    use vfrcas_eval::encounter::Dist;
    let model = EncounterModel {
        hmd_m: Dist::Constant { value: 0.0 },
        vmd_m: Dist::Constant { value: 0.0 },
        t_cpa_s: Dist::Constant { value: 50.0 },
        own_speed_m_s: Dist::uniform(25.0, 32.0),
        intruder_speed_m_s: Dist::uniform(15.0, 40.0),
        intruder_vertical_speed_m_s: Dist::Constant { value: 0.0 },
        manoeuvre_probability: 0.0,
        after_cpa_s: 10.0,
        ..Default::default()
    };
    let planner = Configuration {
        name: "planner".into(),
        ownship_equipped: true,
        planner: true,
        ..unequipped()
    };
    planner.validate().unwrap();
    for i in 0..4 {
        let e = generate(&model, 3, i);
        let base = fly(
            &e,
            &unequipped(),
            &DmsConfig::default(),
            &thresholds(),
            0,
            None,
        );
        assert!(base.nmac, "{i}: the reference must collide");
        let o = fly(&e, &planner, &DmsConfig::default(), &thresholds(), 0, None);
        assert!(
            !o.nmac && o.min_distance_m > 100.0,
            "{i}: planner passed {} m away",
            o.min_distance_m
        );
        assert!(o.first_alert_s.is_some() && o.max_deviation_m.is_finite());
    }
    let bad = Configuration {
        response_delay_s: 5.0,
        ..planner
    };
    assert!(bad.validate().unwrap_err().contains("planner"));
}

/// The stop flag (set by the binary on SIGINT or SIGTERM) ends the run at the next block of 64
/// encounters, and the results say they are partial.
#[test]
fn a_stop_flag_ends_the_run_partial_at_a_block_boundary() {
    let cfg = EvalConfig {
        encounters: 100_000,
        ..EvalConfig::default()
    };
    let source = vfrcas_eval::generated(&cfg);
    let stop = AtomicBool::new(false);
    let mut calls = 0;
    let r = run(
        &cfg,
        &source,
        Shard::all(cfg.encounters),
        1,
        &stop,
        &mut |done, _| {
            calls += 1;
            if done > 0 {
                stop.store(true, Ordering::SeqCst);
            }
        },
    );
    assert!(r.partial, "{} of {}", r.completed, r.requested);
    assert!(r.completed > 0 && r.completed < 100_000, "{}", r.completed);
    assert_eq!(r.completed % 64, 0, "whole blocks only: {}", r.completed);
    assert!(calls >= 2);
    let stopped = AtomicBool::new(true);
    let none = run(
        &cfg,
        &source,
        Shard::all(cfg.encounters),
        2,
        &stopped,
        &mut |_, _| {},
    );
    assert!(none.partial && none.completed == 0);
}

/// The first advisories are judged by the independent classifier: on the default model there
/// are give-way and stand-on cases, and the shares are within their counts.
#[test]
fn first_advisories_are_judged_by_the_rules_not_by_the_dms() {
    let cfg = EvalConfig {
        encounters: 400,
        ..EvalConfig::default()
    };
    let names: Vec<String> = cfg.configuration.iter().map(|c| c.name.clone()).collect();
    let source = vfrcas_eval::generated(&cfg);
    let r = run(
        &cfg,
        &source,
        Shard::all(cfg.encounters),
        2,
        &AtomicBool::new(false),
        &mut |_, _| {},
    );
    let report = report_json(&names, &r, cfg.seed, serde_json::json!({}));
    let auto = &r.tallies[1];
    assert!(
        auto.give_way_first > 50 && auto.stand_on_first > 20,
        "{auto:?}"
    );
    assert!(auto.give_way_first_right + auto.give_way_first_head_on_offset <= auto.give_way_first);
    assert!(auto.stand_on_first_hold <= auto.stand_on_first);
    assert!(auto.resolutions <= auto.alerted && auto.resolutions > 0);
    // the unequipped reference is never advised
    assert_eq!(r.tallies[0].give_way_first + r.tallies[0].stand_on_first, 0);
    let j = &report["configurations"][1]["rules_judged"];
    assert_eq!(j["give_way_first"], auto.give_way_first);
    let share = j["give_way_right_share"].as_f64().unwrap();
    assert!((0.0..=1.0).contains(&share));
}

/// A stand-on aircraft overtaken by faster traffic climbing towards it from 213 m below
/// (encounter 800 of seed 2026: 71 and 106 m/s, passing 342 m abeam): the overtaker came within
/// the volume's radius while still vertically apart, and the verification then asked the path
/// only to open the horizontal distance at 3 m/s, as if the volume were lost already; the
/// last-resort point was never reached and the small-UAS volume was lost with no manoeuvre.
/// The relaxed requirement now holds only inside the volume in both planes, and the last
/// resort is timed on keeping the volume itself.
#[test]
fn a_stand_on_aircraft_overtaken_from_below_acts_before_the_volume_is_lost() {
    let cfg = EvalConfig::default();
    let e = generate(&cfg.model, 2026, 800);
    let unequipped = fly(
        &e,
        &cfg.configuration[0],
        &cfg.dms,
        &thresholds(),
        2026,
        None,
    );
    assert!(unequipped.loss_of_well_clear_small && !unequipped.nmac);
    let autonomous = &cfg.configuration[1];
    assert_eq!(autonomous.name, "autonomous");
    let o = fly(&e, autonomous, &cfg.dms, &thresholds(), 2026, None);
    let first = o.first.expect("an advisory");
    assert_eq!(
        first.judged,
        vfrcas_eval::rules::Judged::Overtaken,
        "{first:?}"
    );
    assert_eq!(first.ra, vfrcas_core::dms::advise::Ra::Hold, "{first:?}");
    assert!(o.manoeuvred, "{o:?}");
    assert!(!o.loss_of_well_clear_small, "{o:?}");
}

/// A stand-on aircraft behind the 12.5 s pilot, overtaken by a 113 m/s intruder that turns 26
/// degrees towards it after the last resort began (encounter 8007 of seed 2026). The plan in
/// progress was judged against the bare volume and the candidates against the last-resort
/// tier with the buffer, so a best effort a few hundred metres "better" replaced it every
/// cycle, right and left in turn, and the follower was handed a new turn each 0.2 s (four
/// advisory changes). Judged alike, the advisories are the hold and the right last resort,
/// revised on its side only. The encounter still ends in an NMAC (58 m, against 461 m
/// unequipped): the turn came after the last resort, and a revision reaches this pilot 12.5 s
/// later (the safety issue's open induced NMACs, README).
#[test]
fn a_last_resort_is_not_replaced_by_a_best_effort_judged_on_another_volume() {
    let cfg = EvalConfig::default();
    let e = generate(&cfg.model, 2026, 8007);
    let pilot = &cfg.configuration[3];
    assert_eq!(pilot.name, "pilot_12.5s");
    let o = fly(&e, pilot, &cfg.dms, &thresholds(), 2026 ^ 0x5EED, None);
    let first = o.first.expect("an advisory");
    assert_eq!(first.ra, vfrcas_core::dms::advise::Ra::Hold, "{first:?}");
    assert_eq!(o.advisories, 2, "the hold, then the right turn only: {o:?}");
}

/// Stand-on aircraft behind the 12.5 s pilot whose give-way intruder from the left turns
/// towards them after their last resort began (seed 2026: 119110, 72 degrees 14 s into the
/// right orbit, 776 m apart unequipped; 314751, 32 degrees, 908 m; 732806, 44 degrees, 771 m).
/// Having acted, the aircraft still waited for a second last-resort point, computed from
/// straight flight after the delay while the follower was in fact still turning through the
/// commands published, and the revision came 8 s after the turn was measured: NMACs at 63, 50
/// and 45 m, all induced. Revised as any resolution is once the plan would lose the volume,
/// they pass outside the NMAC volume.
#[test]
fn a_last_resort_in_progress_is_revised_when_the_intruder_turns_into_it() {
    let cfg = EvalConfig::default();
    let pilot = &cfg.configuration[3];
    assert_eq!(pilot.name, "pilot_12.5s");
    let unequipped = &cfg.configuration[0];
    for index in [119110, 314751, 732806] {
        let e = generate(&cfg.model, 2026, index);
        let fly_as = |c: &Configuration| fly(&e, c, &cfg.dms, &thresholds(), 2026 ^ 0x5EED, None);
        assert!(!fly_as(unequipped).nmac, "{index} unequipped");
        let o = fly_as(pilot);
        let first = o.first.expect("an advisory");
        assert_eq!(
            first.ra,
            vfrcas_core::dms::advise::Ra::Hold,
            "{index}: {first:?}"
        );
        assert!(o.manoeuvred && !o.nmac, "{index}: {o:?}");
    }
}

/// A give-way aircraft behind the 12.5 s pilot whose intruder turns 34 degrees towards it 20 s
/// into its resolution (encounter 730 of seed 2026: 27 and 73 m/s, 985 m apart unequipped).
/// The revision sized before the turn was measured was then kept for the slack, because a
/// young plan could not be replaced by a best effort, and the two passed 71 m apart. A young
/// plan that would lose the NMAC volume is now replaced like any other.
#[test]
fn a_young_plan_that_loses_the_nmac_volume_is_revised() {
    let cfg = EvalConfig::default();
    let e = generate(&cfg.model, 2026, 730);
    let pilot = &cfg.configuration[3];
    let o = fly(&e, pilot, &cfg.dms, &thresholds(), 2026 ^ 0x5EED, None);
    assert!(!o.nmac, "{o:?}");
}

/// Behind the 12.5 s pilot, intruders that turn 20-30 s before the closest approach, after
/// the ownship has acted, and meet it where flying straight it would have missed them
/// (seed 2026: 94655, a stand-on aircraft's last resort against traffic from the left that
/// turns 51 degrees towards it, 253 m apart unequipped, then 7 m; 8007, an overtaken one;
/// 87634, a give-way turn to the right against traffic that turns 61 degrees). The turn is
/// measured and the revision flown too late to keep them out of the NMAC volume; guarded
/// against such a turn (`resolution.late_turn_vertical`), the plan was flown with a climb or
/// descent from its start, and they pass outside it. Without the guard, the NMACs again,
/// all induced.
#[test]
fn a_late_turn_of_the_intruder_is_guarded_by_a_climb_or_descent() {
    let cfg = EvalConfig::default();
    let pilot = &cfg.configuration[3];
    assert_eq!(pilot.name, "pilot_12.5s");
    let unequipped = &cfg.configuration[0];
    let mut unguarded = cfg.dms.clone();
    unguarded.resolution.late_turn_vertical = false;
    for index in [94655, 8007, 87634] {
        let e = generate(&cfg.model, 2026, index);
        let fly_with = |c: &Configuration, dms: &DmsConfig| {
            fly(&e, c, dms, &thresholds(), 2026 ^ 0x5EED, None)
        };
        assert!(!fly_with(unequipped, &cfg.dms).nmac, "{index}");
        let o = fly_with(pilot, &cfg.dms);
        assert!(
            !o.nmac && o.vertical_escape && o.late_turn_vertical,
            "{index}: {o:?}"
        );
        let o = fly_with(pilot, &unguarded);
        assert!(o.nmac && !o.vertical_escape, "{index} unguarded: {o:?}");
    }
}

/// An overtaken aircraft behind the 12.5 s pilot whose overtaker (41 against 34 m/s, 55 m
/// above) turns 30 degrees the way the last resort went (encounter 12139 of seed 2026, 209 m
/// apart unequipped). From 290 m no turn keeps the volume any more, and the best one, flown
/// 12.5 s late, still let it close to 94 m at 26 m vertically: an NMAC. The vertical escape
/// flies that turn with a 2.5 m/s descent, away from the traffic above, and the two pass
/// outside the NMAC volume. Without it (`vertical_speed_m_s = 0`) the NMAC is still there.
#[test]
fn a_vertical_escape_takes_the_best_effort_out_of_the_nmac_volume() {
    let cfg = EvalConfig::default();
    let e = generate(&cfg.model, 2026, 12139);
    let pilot = &cfg.configuration[3];
    assert_eq!(pilot.name, "pilot_12.5s");
    let o = fly(&e, pilot, &cfg.dms, &thresholds(), 2026 ^ 0x5EED, None);
    assert!(!o.nmac, "{o:?}");
    // it descended away from the traffic above
    assert!(o.vertical_escape && o.vertical_at_min_m > 30.5, "{o:?}");
    let mut flat = cfg.dms.clone();
    flat.resolution.vertical_speed_m_s = 0.0;
    let o = fly(&e, pilot, &flat, &thresholds(), 2026 ^ 0x5EED, None);
    assert!(
        o.nmac && !o.vertical_escape,
        "without the vertical escape: {o:?}"
    );
}

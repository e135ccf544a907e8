//! Every shipped scenario runs closed loop and meets every expectation it carries (the paper's
//! numbers for Sections 6.1 and 6.2, the rules of the air and the separations for the others).

use vfrcas_sim::scenario::{parse, SHIPPED, SHIPPED_PLANNER};
use vfrcas_sim::{output, run};

#[test]
fn every_shipped_scenario_meets_its_expectations() {
    assert_eq!(SHIPPED.len(), 10);
    for (name, text) in SHIPPED {
        let s = parse(text, name).unwrap_or_else(|e| panic!("{e}"));
        let r = run::run(&s).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(!r.checks.is_empty(), "{name} checks nothing");
        for c in &r.checks {
            assert!(c.ok, "{name}: {} — {}", c.what, c.detail);
        }
        // no NMAC anywhere, every equipped aircraft keeps its bank inside its limit
        assert!(r.pairs.iter().all(|p| !p.nmac), "{name}: NMAC");
        for (a, init) in r.aircraft.iter().zip(&s.aircraft) {
            assert!(
                a.max_bank_rad <= init.spec.limits.max_bank_rad + 1e-9,
                "{name}: {} banked {}",
                a.id,
                a.max_bank_rad
            );
        }
        let j = output::summary_json(&s, &r);
        assert_eq!(j["checks_passed"], true);
        assert!(j["pairs"][0]["min_distance_m"]
            .as_f64()
            .unwrap()
            .is_finite());
    }
}

#[test]
fn the_files_on_disk_are_the_embedded_ones() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios");
    let mut on_disk: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.ends_with(".toml"))
        .collect();
    on_disk.sort();
    let mut shipped: Vec<String> = SHIPPED
        .iter()
        .chain(SHIPPED_PLANNER.iter())
        .map(|(n, _)| n.to_string())
        .collect();
    shipped.sort();
    assert_eq!(
        on_disk, shipped,
        "a scenario file is not in SHIPPED (or the reverse)"
    );
}

/// The paper's 6.1 outcome through the whole loop: RSL with the eq. 8 periods, the UAV crosses
/// behind the intruder with more than 500 m, and is back on its track.
#[test]
fn section_6_1_closed_loop() {
    let (name, text) = SHIPPED[0];
    let s = parse(text, name).unwrap();
    let r = run::run(&s).unwrap();
    let m = &r.manoeuvres[0];
    assert_eq!((m.t_s, m.plan.kind.name()), (0.0, "rsl"));
    assert!((m.plan.periods_s[1] - 3.69).abs() < 0.01);
    assert!(r.pairs[0].min_distance_m > 500.0);
    assert!(r.aircraft[0].final_cross_track_m.abs() < 5.0);
    // the bank reaches the paper's phi_max = pi/3 and not more
    assert!((r.aircraft[0].max_bank_rad - std::f64::consts::PI / 3.0).abs() < 1e-6);
}

#[test]
fn bad_scenarios_say_what_and_where() {
    let base = SHIPPED[2].1;
    let cases = [
        (base.replace("speed_m_s = 40\nheading_deg = 180", "speed_m_s = nan\nheading_deg = 180"), "aircraft[1].speed_m_s"),
        (base.replace("speed_m_s = 40\nheading_deg = 180", "speed_m_s = 900\nheading_deg = 180"), "aircraft[1].speed_m_s"),
        (base.replace("duration_s = 120", "duration_s = -1"), "duration_s"),
        (base.replace("duration_s = 120", "duration = 120"), "unknown field `duration`"),
        (base.replace("pos_m = [3000, 0, 1000]\n", ""), "aircraft[1].pos_m: missing"),
        (base.replace("id = \"uav2\"", "id = \"uav1\""), "repeats aircraft[0]"),
        (base.replace("heading_deg = 180", "heading_deg = 180\nheading_rad = 3.1"), "not both"),
        (base.replace("[[aircraft]]\nid = \"uav1\"", "[dms.manoeuvre]\nclearance_m = 0\n\n[[aircraft]]\nid = \"uav1\""), "manoeuvre.clearance_m"),
        (base.replace("[[aircraft]]\nid = \"uav1\"", "[[aircraft]]\nid = \"uav1\"\nlimits = { max_bank_rad = 2.0 }"), "aircraft[0].limits"),
        ("name = \"x\"\nduration_s = 10\naircraft = []\n".to_string(), "no aircraft"),
        ("name = \"x\"\nduration_s = 10\n[[aircraft]]\nid = \"a\"\nspeed_m_s = 10\nmeet = { with = \"b\", t_s = 5 }\n".to_string(), "no aircraft 'b'"),
        ("this is not toml".to_string(), "t.toml"),
    ];
    for (text, want) in cases {
        let e = parse(&text, "t.toml")
            .err()
            .unwrap_or_else(|| panic!("accepted: {want}"))
            .to_string();
        assert!(
            e.contains(want) && e.starts_with("t.toml"),
            "want '{want}' in: {e}"
        );
    }
}

/// The paper's Section 8 scenarios through the planner's closed loop: no zone entered, limits
/// kept, back on the global track.
#[test]
fn planner_scenarios_meet_their_expectations() {
    for (name, text) in SHIPPED_PLANNER {
        let s = vfrcas_sim::planner_run::parse(text, name).unwrap_or_else(|e| panic!("{e}"));
        let r = vfrcas_sim::planner_run::run(&s).unwrap_or_else(|e| panic!("{e}"));
        assert!(r.checks.len() >= 5, "{name} checks too little");
        for c in &r.checks {
            assert!(c.ok, "{name}: {} — {}", c.what, c.detail);
        }
        assert!(r
            .samples
            .iter()
            .all(|x| x.input.bank_rad.is_finite() && x.state.pos_m.is_finite()));
    }
}

#[test]
fn bad_planner_scenarios_say_what_and_where() {
    let base = SHIPPED_PLANNER[1].1;
    let cases = [
        (
            base.replace("duration_s = 260", "duration_s = 0"),
            "duration_s",
        ),
        (
            base.replace("[uav]", "[planner]\nhorizon_s = -5\n\n[uav]"),
            "horizon_s",
        ),
        (
            base.replace("[uav]", "[planner]\nsample_time_s = 0\n\n[uav]"),
            "sample_time_s",
        ),
        (
            base.replace(
                "pos_m = [0, 10, 1000]\nspeed_m_s = 30",
                "pos_m = [0, 10, 1000]\nspeed_m_s = 80",
            ),
            "uav.speed_m_s",
        ),
        (
            base.replace("aircraft = \"aerosonde\"", "aircraft = \"cessna\""),
            "unknown aircraft 'cessna'",
        ),
        (
            base.replace(
                "protection_radius_m = 200\n\n[[intruder]]",
                "protection_radius_m = -1\n\n[[intruder]]",
            ),
            "intruder[0]",
        ),
        (
            format!("{base}\n[[obstacle]]\ncenter_m = [0, 10, 1000]\nradius_m = 50\n"),
            "starts inside",
        ),
        (
            base.replace("[global]", "[global]\nfoo = 1"),
            "unknown field `foo`",
        ),
    ];
    for (text, want) in cases {
        let e = vfrcas_sim::planner_run::parse(&text, "p.toml")
            .err()
            .unwrap_or_else(|| panic!("accepted: {want}"))
            .to_string();
        assert!(
            e.contains(want) && e.starts_with("p.toml"),
            "want '{want}' in: {e}"
        );
    }
}

/// One entry point runs either kind of scenario (what `vfrcas simulate` and the Python package
/// call): the kind comes from the file, the history has one row per aircraft every 0.1 s, and a
/// bad file of either kind keeps its own message.
#[test]
fn simulate_runs_either_kind_and_says_what_is_wrong() {
    use vfrcas_sim::simulation::{find_shipped, shipped, simulate, Simulation};
    assert_eq!(shipped().count(), SHIPPED.len() + SHIPPED_PLANNER.len());
    let head_on = find_shipped("head-on-both-equipped").unwrap();
    assert_eq!(find_shipped("head-on-both-equipped.toml"), Some(head_on));
    assert!(find_shipped("nonsense").is_none());
    let run = simulate(head_on, "head-on").unwrap();
    assert!(matches!(run, Simulation::Dms { .. }) && run.checks_passed());
    let csv = run.history_csv();
    let rows: Vec<&str> = csv.lines().collect();
    assert!(rows[0].starts_with("t_s,aircraft,x_m"));
    // 120 s at 0.1 s for two aircraft, both ends included
    assert_eq!(rows.len() - 1, 2 * 1201, "{}", rows[1]);
    assert_eq!(run.summary_json()["scenario"], run.name());

    let popup = find_shipped("paper-8-1-popup")
        .unwrap()
        .replace("duration_s = 150", "duration_s = 4");
    let run = simulate(&popup, "popup").unwrap();
    assert!(matches!(run, Simulation::Planner { .. }));
    let csv = run.history_csv();
    assert!(csv.starts_with("t_s,x_m,y_m,z_m,speed_m_s"));
    assert_eq!(csv.lines().count() - 1, 41);
    assert!(run.summary_json()["planner"]["replans"].as_u64().unwrap() >= 2);

    let e = simulate(
        &head_on.replace("speed_m_s = 40", "speed_m_s = -3"),
        "bad.toml",
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("bad.toml") && e.contains("speed_m_s"), "{e}");
    let e = simulate(
        &popup.replace("duration_s = 4", "duration_s = 0"),
        "bad-planner.toml",
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("bad-planner.toml") && e.contains("duration_s"),
        "{e}"
    );
}

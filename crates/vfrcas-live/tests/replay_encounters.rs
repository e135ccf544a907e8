//! Issue 11's defects, each on a small synthetic recording written here as ADS-B JSON rows
//! (or on the Paris recording, `data/adsb/quickstart.json.gz`): encounter episodes, the
//! callsign at the encounter, ground rows, the inclusive volume, ambiguous ownship names,
//! the category from the aircraft type, and what the plots show.

use std::collections::HashMap;

use serde_json::{json, Value};
use vfrcas_formats::recording;
use vfrcas_live::replay::{self, PairConfig, PlotConfig, ReplayConfig, ReplayError};

/// A straight, level flight: one row a second from `t0` for `n` s, starting `(north, east)` m
/// from 47 N 8 E and flying at `(v_north, v_east)` m/s at `alt_ft`.
#[allow(clippy::too_many_arguments)]
fn flight(
    icao: &str,
    callsign: &str,
    t0: i64,
    n: i64,
    start: (f64, f64),
    vel: (f64, f64),
    alt_ft: f64,
    extra: &[(&str, Value)],
) -> Vec<Value> {
    let m_per_deg = 111_195.0;
    (0..n)
        .map(|k| {
            let (north, east) = (start.0 + vel.0 * k as f64, start.1 + vel.1 * k as f64);
            let gs_kt = vel.0.hypot(vel.1) / 0.514_444;
            let track = vel.1.atan2(vel.0).to_degrees().rem_euclid(360.0);
            let mut row = json!({
                "timestamp": (t0 + k) * 1000, "icao24": icao, "callsign": callsign,
                "latitude": 47.0 + north / m_per_deg,
                "longitude": 8.0 + east / (m_per_deg * 47f64.to_radians().cos()),
                "altitude": alt_ft, "groundspeed": gs_kt, "track": track,
                "vertical_rate": 0.0, "onground": false
            });
            for (k, v) in extra {
                row[*k] = v.clone();
            }
            row
        })
        .collect()
}

fn read(rows: Vec<Value>) -> recording::Recording {
    let text = Value::Array(rows).to_string();
    recording::read(text.as_bytes(), "synthetic.json").unwrap()
}

/// Two aircraft that pass each other twice, 10 minutes apart, under another callsign the
/// second time, and sit side by side on the ground in between (`onground` said once, then
/// null).
fn two_meetings() -> recording::Recording {
    let mut rows = Vec::new();
    for (t0, cs_a, cs_b) in [(0, "SWR1", "EZY1"), (600, "SWR2", "EZY2")] {
        rows.extend(flight(
            "4b0001",
            cs_a,
            t0,
            120,
            (-6000.0, 0.0),
            (100.0, 0.0),
            5000.0,
            &[],
        ));
        rows.extend(flight(
            "4b0002",
            cs_b,
            t0,
            120,
            (6000.0, 500.0),
            (-100.0, 0.0),
            5500.0,
            &[],
        ));
    }
    // Parked 30 m apart at t 300..400 s: the first row says on the ground, the rest nothing.
    for (icao, east) in [("4b0001", 0.0), ("4b0002", 30.0)] {
        let ground = flight(icao, "PARK", 300, 100, (0.0, east), (0.0, 0.0), 1400.0, &[]);
        for (k, mut r) in ground.into_iter().enumerate() {
            r["onground"] = if k == 0 { json!(true) } else { Value::Null };
            rows.push(r);
        }
    }
    read(rows)
}

#[test]
fn a_pair_that_meets_twice_has_two_airborne_episodes_with_the_callsigns_of_the_time() {
    let rec = two_meetings();
    let pairs = replay::find_pairs(&rec.rows, &PairConfig::default(), &HashMap::new());
    let got: Vec<_> = pairs
        .iter()
        .map(|p| {
            (
                p.episode,
                p.t_cpa_s,
                p.callsigns.0.as_deref(),
                p.callsigns.1.as_deref(),
            )
        })
        .collect();
    // They meet head-on 60 s into each flight; never on the ground.
    assert_eq!(
        got,
        [
            (1, 60.0, Some("SWR1"), Some("EZY1")),
            (2, 660.0, Some("SWR2"), Some("EZY2"))
        ],
        "{pairs:?}"
    );
    for p in &pairs {
        assert!((p.horizontal_m - 500.0).abs() < 5.0, "{p:?}");
        assert!(p.within_s.0 > p.t_cpa_s - 60.0 && p.within_s.1 < p.t_cpa_s + 60.0);
    }
}

#[test]
fn the_volume_boundary_is_included() {
    // 1500 ft apart exactly, 1 km apart horizontally.
    let mut rows = flight("4b0001", "A", 0, 30, (0.0, 0.0), (50.0, 0.0), 3000.0, &[]);
    rows.extend(flight(
        "4b0002",
        "B",
        0,
        30,
        (0.0, 1000.0),
        (50.0, 0.0),
        4500.0,
        &[],
    ));
    let rec = read(rows);
    let pairs = replay::find_pairs(&rec.rows, &PairConfig::default(), &HashMap::new());
    assert_eq!(pairs.len(), 1, "{pairs:?}");
    assert!((pairs[0].vertical_m - 1500.0 * 0.3048).abs() < 1e-6);
    // And exactly at the horizontal limit: a limit equal to the distance found keeps it.
    let cfg = PairConfig {
        horizontal_m: pairs[0].horizontal_m,
        ..PairConfig::default()
    };
    assert_eq!(
        replay::find_pairs(&rec.rows, &cfg, &HashMap::new()).len(),
        1
    );
}

#[test]
fn an_ownship_name_shared_by_several_aircraft_is_refused_with_the_candidates() {
    let mut rows = Vec::new();
    for (k, icao) in ["4b1001", "4b1002", "4b1003"].iter().enumerate() {
        rows.extend(flight(
            icao,
            "Glider",
            0,
            5,
            (k as f64 * 5000.0, 0.0),
            (30.0, 0.0),
            3000.0,
            &[],
        ));
    }
    rows.extend(flight(
        "4b1002",
        "HBABC",
        5,
        5,
        (0.0, 0.0),
        (30.0, 0.0),
        3000.0,
        &[],
    ));
    let rec = read(rows);
    let names = HashMap::new();
    let e = replay::find_aircraft(&rec.rows, "glider", &names).unwrap_err();
    assert!(
        matches!(e, ReplayError::AmbiguousOwnship { count: 3, .. }),
        "{e}"
    );
    let text = e.to_string();
    for want in [
        "'glider' is the callsign of 3 aircraft",
        "4B1001 (Glider)",
        "4B1002 (Glider, HBABC)",
        "4B1003 (Glider)",
    ] {
        assert!(text.contains(want), "{text}");
    }
    // A callsign of one aircraft, and an address, still find it.
    assert_eq!(
        replay::find_aircraft(&rec.rows, "hbabc", &names).unwrap(),
        0x4B1002
    );
    assert_eq!(
        replay::find_aircraft(&rec.rows, "4b1003", &names).unwrap(),
        0x4B1003
    );
}

/// A powered ownship flying north with traffic converging from its left at the same
/// altitude, that traffic of the given aircraft type.
fn converging_from_the_left(intruder_type: Option<&str>) -> Vec<Value> {
    let extra: Vec<(&str, Value)> = intruder_type
        .map(|t| vec![("actype", json!(t))])
        .unwrap_or_default();
    let mut rows = flight(
        "4b2001",
        "HBOWN",
        0,
        80,
        (0.0, 0.0),
        (45.0, 0.0),
        4000.0,
        &[("typecode", json!("C172"))],
    );
    // Meets the ownship 3600 m north at t 80 s, from the west.
    rows.extend(flight(
        "4b2002",
        "HBGLI",
        0,
        80,
        (3600.0, -2400.0),
        (0.0, 30.0),
        4000.0,
        &extra,
    ));
    rows
}

fn right_of_way(rows: Vec<Value>) -> Vec<String> {
    let rec = read(rows);
    let tl = replay::replay(
        &rec.rows,
        0x4B2001,
        &HashMap::new(),
        &ReplayConfig::default(),
    )
    .unwrap();
    let mut seen: Vec<String> = tl
        .lines
        .iter()
        .flat_map(|l| l["intruders"].as_array().cloned().unwrap_or_default())
        .filter(|i| i["encounter"] == "converging_left")
        .map(|i| i["right_of_way"].as_str().unwrap_or("").to_string())
        .collect();
    seen.dedup();
    seen
}

#[test]
fn the_aircraft_type_gives_right_of_way_by_category() {
    // Powered traffic from the left: the ownship has right of way (SERA.3210).
    assert_eq!(right_of_way(converging_from_the_left(None)), ["ownship"]);
    assert_eq!(
        right_of_way(converging_from_the_left(Some("C172"))),
        ["ownship"]
    );
    // A glider from the left has it over a powered ownship.
    assert_eq!(
        right_of_way(converging_from_the_left(Some("glider"))),
        ["intruder"]
    );
    // And the ownship's own type counts: a glider ownship keeps it over a glider from its
    // left, as between equals.
    let mut rows = converging_from_the_left(Some("glider"));
    for r in rows.iter_mut().filter(|r| r["icao24"] == "4b2001") {
        r["typecode"] = json!("DUOD");
    }
    assert_eq!(right_of_way(rows), ["ownship"]);
}

#[test]
fn a_track_outside_0_360_keeps_its_row_and_the_traffic() {
    let mut rows = converging_from_the_left(None);
    for r in rows.iter_mut().filter(|r| r["icao24"] == "4b2002") {
        // 90 written as -270 or 450.
        let k = r["timestamp"].as_i64().unwrap() / 1000;
        r["track"] = json!(if k % 2 == 0 { -270.0 } else { 450.0 });
    }
    let rec = read(rows);
    assert_eq!(rec.stats.impossible, 0);
    assert_eq!(rec.stats.tracks_wrapped, 80);
    assert_eq!(rec.rows.len(), 160);
    let pairs = replay::find_pairs(&rec.rows, &PairConfig::default(), &HashMap::new());
    assert_eq!(pairs.len(), 1);
}

/// The ownship flies past a parked aircraft (airborne by its rows, not moving) that draws an
/// advisory, and the ownship is not heard for 60 s in the middle.
#[test]
fn plots_show_parked_intruders_and_break_at_gaps() {
    let mut rows = flight(
        "4b3001",
        "HBOWN",
        0,
        200,
        (-4000.0, 0.0),
        (40.0, 0.0),
        3000.0,
        &[],
    );
    rows.retain(|r| {
        let t = r["timestamp"].as_i64().unwrap() / 1000;
        !(130..190).contains(&t)
    });
    rows.extend(flight(
        "4b3002",
        "PARKED",
        0,
        200,
        (0.0, 150.0),
        (0.0, 0.0),
        3000.0,
        &[],
    ));
    let rec = read(rows);
    let tl = replay::replay(
        &rec.rows,
        0x4B3001,
        &HashMap::new(),
        &ReplayConfig::default(),
    )
    .unwrap();
    assert!(
        tl.events
            .iter()
            .any(|e| e.intruder.as_deref() == Some("4B3002")),
        "{:?}",
        tl.events
    );
    let cfg = PlotConfig::default();
    let svg = replay::traffic_svg(&tl, "synthetic", &cfg);
    // The top view is the first panel: the parked intruder is marked in it (a cross; its
    // path, which does not move, draws nothing).
    let map = svg.split("<g id=\"panel-1\">").next().unwrap();
    assert_eq!(map.matches("l9 9m0 -9l-9 9").count(), 1, "{map}");
    // The ownship's path breaks once, at the 60 s gap.
    let own = replay::plot::path_points(&tl.ownship_path, (0.0, 1e9), cfg.gap_s);
    assert_eq!(own.iter().filter(|p| p.0.is_nan()).count(), 1);
    let episodes = replay::episode_svgs(&tl, "synthetic", &cfg);
    assert!(!episodes.is_empty());
    for (_, svg) in &episodes {
        assert!(svg.contains(": t+") && svg.contains("clear"), "{svg}");
    }
}

#[test]
fn the_paris_replay_plots_one_episode_each_and_a_readable_overview() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../data/adsb/quickstart.json.gz"
    );
    let rec = recording::read(&std::fs::read(path).unwrap(), path).unwrap();
    let names = HashMap::new();
    let own = replay::find_aircraft(&rec.rows, "86e430", &names).unwrap();
    let tl = replay::replay(&rec.rows, own, &names, &ReplayConfig::default()).unwrap();
    let cfg = PlotConfig::default();
    let episodes = replay::advisory_episodes(&tl, &cfg);
    // Three advisory spells against 3E3AB8 within 30 s: one episode.
    assert_eq!(episodes.len(), 1, "{episodes:?}");
    assert_eq!(episodes[0].intruders, ["3E3AB8"]);
    assert_eq!(episodes[0].events.len(), tl.events.len());
    let svg = replay::traffic_svg(&tl, "quickstart", &cfg);
    assert!(
        svg.contains(">1: t+"),
        "the episode is listed beside the map"
    );
    // The overview marks the episode, not each of its six changes.
    assert!(!svg.contains(">6<"));
}

fn replayed(rows: Vec<Value>) -> replay::Timeline {
    let rec = read(rows);
    replay::replay(
        &rec.rows,
        0x4B2001,
        &HashMap::new(),
        &ReplayConfig::default(),
    )
    .unwrap()
}

/// The ADS-B emitter category of the rows (dump1090's `category`) classes the replayed
/// ownship (its stall speed's floor, said in `ownship_kind`) and gives the traffic its
/// category for the right of way when no aircraft type does; a surface vehicle (C1, C2) is
/// never traffic, even where its rows say it is airborne at the ownship's altitude.
#[test]
fn the_emitter_category_classes_the_ownship_and_the_traffic() {
    use vfrcas_core::class::AircraftClass;
    use vfrcas_core::traffic::Category;
    let with = |own: &str, other: &str| {
        let mut rows = converging_from_the_left(None);
        for r in rows.iter_mut() {
            let own_row = r["icao24"] == "4b2001";
            r.as_object_mut().unwrap().remove("typecode");
            r["category"] = json!(if own_row { own } else { other });
        }
        rows
    };
    // a light aircraft: powered, its stall speed at least 20 m/s
    let tl = replayed(with("A1", "A1"));
    assert_eq!(
        (tl.ownship_kind.category, tl.ownship_kind.class),
        (Category::Powered, Some(AircraftClass::Light))
    );
    assert_eq!(tl.ownship_kind.stall_speed_m_s, 20.0);
    assert_eq!(right_of_way(with("A1", "A1")), ["ownship"]);
    // a glider from the left (B1) has the right of way over the light aircraft
    assert_eq!(right_of_way(with("A1", "B1")), ["intruder"]);
    // an airliner: 60 m/s (at 45 m/s it then turns not at all, and climbs because it cannot
    // turn, where the light aircraft flies the last-resort turn)
    let tl = replayed(with("A3", "A1"));
    assert_eq!(tl.ownship_kind.stall_speed_m_s, 60.0);
    let reasons = |tl: &replay::Timeline| {
        let mut r: Vec<String> = tl
            .lines
            .iter()
            .filter_map(|l| l["advisory"]["vertical_reason"].as_str().map(String::from))
            .collect();
        r.dedup();
        r
    };
    assert_eq!(reasons(&tl), ["cannot_turn"]);
    let light = replayed(with("A1", "A1"));
    assert!(reasons(&light).is_empty());
    assert!(light
        .lines
        .iter()
        .any(|l| l["advisory"]["ra"] == "right_right"));
    let summary = replay::timeline_summary(&tl, "synthetic.json");
    assert_eq!(summary["ownship_kind"]["class"], "large");
    assert_eq!(summary["ownship_kind"]["stall_speed_m_s"], 60.0);
    // without a category: the configured default
    let tl = replayed(with("A0", "A1"));
    assert_eq!(tl.ownship_kind.class, None);
    assert_eq!(
        tl.ownship_kind.stall_speed_m_s,
        vfrcas_core::aircraft::DEFAULT_STALL_SPEED_M_S
    );
    // a surface vehicle on the collision course is no intruder, and no pair
    let tl = replayed(with("A1", "C1"));
    let about_it = tl
        .lines
        .iter()
        .flat_map(|l| l["intruders"].as_array().cloned().unwrap_or_default())
        .filter(|i| i["id"] == "4B2002")
        .count();
    assert_eq!(about_it, 0);
    let rec = read(with("A1", "C2"));
    assert!(replay::find_pairs(&rec.rows, &PairConfig::default(), &HashMap::new()).is_empty());
    // the same rows with an aircraft's category are an encounter
    let rec = read(with("A1", "A1"));
    assert_eq!(
        replay::find_pairs(&rec.rows, &PairConfig::default(), &HashMap::new()).len(),
        1
    );
}

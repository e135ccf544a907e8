//! The real ADS-B recording of `data/adsb/` replayed end to end, and its close
//! pairs checked against an independent computation: the raw JSON read here with
//! serde_json's `Value`, distances on a sphere by the haversine formula, every pair of every
//! time compared by brute force (the library reads typed rows, measures in WGS84's tangent
//! plane and keeps its own bookkeeping).

use std::collections::{BTreeMap, HashMap};
use std::io::Read;

use vfrcas_formats::recording::{self, Recording};
use vfrcas_live::replay::{self, PairConfig, ReplayConfig};

const QUICKSTART: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../data/adsb/quickstart.json.gz"
);

fn bytes() -> Vec<u8> {
    std::fs::read(QUICKSTART).unwrap_or_else(|e| {
        panic!("{QUICKSTART}: {e}: it is part of the repository (data/README.md)")
    })
}

fn recording() -> Recording {
    recording::read(&bytes(), QUICKSTART).unwrap()
}

/// Pairs by brute force: `(a, b)` (lower-case hex, a < b) -> the smallest horizontal distance
/// (m) while within both distances (limits included), and its time (ms), over the whole
/// recording: the smallest of the pair's episodes.
fn independent_pairs(h_m: f64, v_ft: f64) -> BTreeMap<(String, String), (f64, i64)> {
    let mut text = String::new();
    flate2::read::GzDecoder::new(&bytes()[..])
        .read_to_string(&mut text)
        .unwrap();
    let rows: Vec<serde_json::Value> = serde_json::from_str(&text).unwrap();
    let mut by_time: BTreeMap<i64, Vec<(String, f64, f64, f64)>> = BTreeMap::new();
    for r in &rows {
        let (Some(lat), Some(lon), Some(alt)) = (
            r["latitude"].as_f64(),
            r["longitude"].as_f64(),
            r["altitude"].as_f64(),
        ) else {
            continue;
        };
        if r["onground"].as_bool() == Some(true) {
            continue;
        }
        let gs_ok = r["groundspeed"].as_f64().is_none_or(|g| g <= 1360.0);
        if !gs_ok {
            continue;
        }
        by_time
            .entry(r["timestamp"].as_i64().unwrap())
            .or_default()
            .push((r["icao24"].as_str().unwrap().to_string(), lat, lon, alt));
    }
    let radius_m = 6_371_008.8;
    let mut out: BTreeMap<(String, String), (f64, i64)> = BTreeMap::new();
    for (t, now) in &by_time {
        for (i, a) in now.iter().enumerate() {
            for b in &now[i + 1..] {
                if a.0 == b.0 || (a.3 - b.3).abs() > v_ft {
                    continue;
                }
                let (p1, p2) = (a.1.to_radians(), b.1.to_radians());
                let dl = (b.2 - a.2).to_radians();
                let h = ((p2 - p1) / 2.0).sin().powi(2)
                    + p1.cos() * p2.cos() * (dl / 2.0).sin().powi(2);
                let d = 2.0 * radius_m * h.sqrt().asin();
                if d > h_m {
                    continue;
                }
                let key = if a.0 < b.0 {
                    (a.0.clone(), b.0.clone())
                } else {
                    (b.0.clone(), a.0.clone())
                };
                let e = out.entry(key).or_insert((f64::INFINITY, 0));
                if d < e.0 {
                    *e = (d, *t);
                }
            }
        }
    }
    out
}

#[test]
fn the_pairs_agree_with_a_brute_force_haversine_count() {
    let rec = recording();
    let cfg = PairConfig::default();
    let pairs = replay::find_pairs(&rec.rows, &cfg, &HashMap::new());
    let truth = independent_pairs(cfg.horizontal_m, 1500.0);
    // The sphere and the ellipsoid differ by up to 0.5 %: only a pair whose closest approach
    // lies that close to the 3 NM line may be in one list and not the other.
    let borderline = |d: f64| (d - cfg.horizontal_m).abs() < 0.006 * cfg.horizontal_m;
    // A pair's episodes: its closest one is the brute force's.
    let mut ours: BTreeMap<(String, String), &replay::Pair> = BTreeMap::new();
    for p in &pairs {
        let key = (p.a.to_lowercase(), p.b.to_lowercase());
        let e = ours.entry(key).or_insert(p);
        if p.horizontal_m < e.horizontal_m {
            *e = p;
        }
    }
    for (key, (d, t_ms)) in &truth {
        match ours.get(key) {
            Some(p) => {
                assert!(
                    (p.horizontal_m - d).abs() < 0.006 * d + 1.0,
                    "{key:?}: {} m here, {d} m by haversine",
                    p.horizontal_m
                );
                // The same instant, or one where the distance is as small (within 0.6 %).
                if (p.t_cpa_s * 1000.0) as i64 != *t_ms {
                    assert!((p.horizontal_m - d).abs() < 0.006 * d + 1.0, "{key:?}");
                }
            }
            None => assert!(borderline(*d), "{key:?} at {d} m is missing"),
        }
    }
    for (key, p) in &ours {
        if !truth.contains_key(key) {
            assert!(
                borderline(p.horizontal_m),
                "{key:?} should not be a pair: {p:?}"
            );
        }
    }
    assert!(
        pairs.len() >= 90 && truth.len() >= 90,
        "{} {}",
        pairs.len(),
        truth.len()
    );
    // The closest pair of the recording, found by both.
    let closest = pairs
        .iter()
        .min_by(|a, b| a.horizontal_m.total_cmp(&b.horizontal_m))
        .unwrap();
    assert_eq!(
        (closest.a.as_str(), closest.b.as_str()),
        ("0101DE", "4401D1")
    );
    assert!((closest.horizontal_m - truth[&("0101de".into(), "4401d1".into())].0).abs() < 1.0);
}

#[test]
fn the_recording_replays_end_to_end_and_never_advises_on_a_stale_track() {
    let rec = recording();
    assert_eq!(rec.stats.rows, 284_505);
    assert_eq!(
        rec.stats.used + rec.stats.impossible + rec.stats.no_position,
        284_505
    );
    let names = HashMap::new();
    let own = replay::find_aircraft(&rec.rows, "86e430", &names).unwrap();
    let cfg = ReplayConfig::default();
    let tl = replay::replay(&rec.rows, own, &names, &cfg).unwrap();
    assert_eq!(tl.ownship, "86E430");
    assert!(tl.cycles > 1000, "{}", tl.cycles);
    assert_eq!(tl.skipped.dms_error, 0);
    // When each aircraft reported a new position (not the last one again), from the rows.
    let mut heard: HashMap<String, Vec<f64>> = HashMap::new();
    let mut last_pos: HashMap<u32, (f64, f64)> = HashMap::new();
    for r in &rec.rows {
        let Some(p) = r.update.lat_lon_deg else {
            continue;
        };
        if last_pos.insert(r.update.icao, p) != Some(p) {
            heard
                .entry(format!("{:06X}", r.update.icao))
                .or_default()
                .push(r.t_s);
        }
    }
    let mut advised = 0;
    for v in &tl.lines {
        let t = v["t_s"].as_f64().unwrap();
        for i in v["intruders"].as_array().unwrap() {
            let id = i["id"].as_str().unwrap();
            assert_ne!(id, "86E430", "the ownship is never its own intruder");
            let times = &heard[id];
            let last = times[times.partition_point(|&x| x <= t) - 1];
            assert!(
                t - last <= cfg.tracks.stale_after_s,
                "{id} at {t}: heard {last}"
            );
        }
        advised += usize::from(v["advisory"]["ra"] != "none");
    }
    assert!(advised > 0);
    // JAL45 (86E430) lands at Charles de Gaulle: its last position is re-sent, unchanged, for
    // minutes. Those rows are old news, so its DMS stops (no fresh state) instead of advising
    // on a frozen position.
    assert!(tl.tracks.repeated_positions > 300, "{:?}", tl.tracks);
    assert!(tl.skipped.incomplete > 300, "{:?}", tl.skipped);
    // Its first advisory: overtaking 3E3AB8 on the approach, turn right (SERA.3210).
    let e = &tl.events[0];
    assert_eq!(
        (e.ra.as_str(), e.intruder.as_deref(), e.encounter.as_deref()),
        ("right", Some("3E3AB8"), Some("overtaking"))
    );
    assert!((e.range_m.unwrap() - 2457.0).abs() < 1.0, "{e:?}");
    // The outputs.
    let csv = replay::timeline_csv(&tl);
    assert_eq!(csv.lines().count() as u64, tl.cycles + 1);
    let svg = replay::traffic_svg(&tl, "quickstart", &replay::PlotConfig::default());
    assert!(svg.starts_with("<svg") && svg.contains("3E3AB8"));
}

#[test]
fn each_pair_reports_what_both_aircraft_would_have_been_advised() {
    let rec = recording();
    let cfg = PairConfig::default();
    let names = HashMap::new();
    let mut pairs = replay::find_pairs(&rec.rows, &cfg, &names);
    replay::advise_pairs(
        &rec.rows,
        &mut pairs,
        &cfg,
        &ReplayConfig::default(),
        &names,
    )
    .unwrap();
    let mut both = 0;
    for p in &pairs {
        assert_eq!(p.advised.len(), 2);
        assert_eq!(p.advised[0].ownship, p.a);
        assert_eq!(p.advised[1].ownship, p.b);
        for s in &p.advised {
            if let (Some(t), Some(lead)) = (s.first_advisory_t_s, s.lead_s) {
                assert!((p.t_cpa_s - t - lead).abs() < 1e-9);
                assert!(t >= p.t_cpa_s - cfg.before_s && t <= p.t_cpa_s + cfg.after_s);
            }
        }
        both += usize::from(p.advised.iter().all(|s| s.first_ra.is_some()));
    }
    assert!(both > 20, "{both}");
    // An overtaking pair: the overtaken aircraft holds, the overtaker turns right (SERA.3210),
    // both 20 s before the closest approach.
    let p = pairs
        .iter()
        .find(|p| (p.a.as_str(), p.b.as_str(), p.episode) == ("3985A6", "46AD61", 1))
        .unwrap();
    let got: Vec<_> = p
        .advised
        .iter()
        .map(|s| {
            (
                s.first_ra.as_deref(),
                s.first_encounter.as_deref(),
                s.lead_s,
            )
        })
        .collect();
    assert_eq!(
        got,
        [
            (Some("right"), Some("overtaking"), Some(20.0)),
            (Some("hold"), Some("overtaken"), Some(20.0))
        ],
        "{p:?}"
    );
}

#[test]
fn a_mit_encounter_file_replays_as_daa() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/encounters/1.txt");
    let text = std::fs::read_to_string(path).unwrap();
    let file = vfrcas_formats::daa::read(&text, path).unwrap();
    let (rows, names) = replay::daa_rows(&file);
    let own = replay::find_aircraft(&rows, &file.aircraft[0].name, &names).unwrap();
    let tl = replay::replay(&rows, own, &names, &ReplayConfig::default()).unwrap();
    assert_eq!(tl.cycles, 1800);
    // Encounter 1 passes 150 ft apart: the DMS must have advised against the intruder.
    let intruder = &file.aircraft[1].name;
    assert!(
        tl.events
            .iter()
            .any(|e| e.intruder.as_ref() == Some(intruder)),
        "{:?}",
        tl.events
    );
    // Every line's intruder is the other aircraft, by its name.
    for v in &tl.lines {
        for i in v["intruders"].as_array().unwrap() {
            assert_eq!(i["id"].as_str(), Some(intruder.as_str()));
        }
    }
}

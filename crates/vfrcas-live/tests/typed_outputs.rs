//! A replay's typed outputs (its events and CSV timeline, made from the typed cycle results)
//! against the same outputs read back from its JSON lines, as they were made before: a field
//! that the typed result lost, or that the line stopped writing, shows here as a difference.

use std::collections::HashMap;

use serde_json::Value;
use vfrcas_formats::advise::advised_report;
use vfrcas_live::replay::{self, ReplayConfig, Timeline};

/// The CSV timeline as made from the lines.
fn csv_from_lines(tl: &Timeline) -> String {
    let mut out = String::from(
        "t_s,ra,intruder,encounter,range_m,closure_rate_m_s,time_to_collision_s,manoeuvre,intruders\n",
    );
    let num = |v: &Value| v.as_f64().map_or(String::new(), |x| format!("{x:.3}"));
    for v in &tl.lines {
        if v.get("error").is_some() {
            continue;
        }
        let report = advised_report(v);
        let field = |k: &str| report.map_or(String::new(), |r| num(&r[k]));
        out += &format!(
            "{},{},{},{},{},{},{},{},{}\n",
            v["t_s"],
            v["advisory"]["ra"].as_str().expect("advisory.ra"),
            v["advisory"]["intruder"].as_str().unwrap_or(""),
            report.map_or("", |r| r["encounter"].as_str().expect("encounter")),
            field("range_m"),
            field("closure_rate_m_s"),
            field("time_to_collision_s"),
            v["manoeuvre"]["kind"].as_str().unwrap_or(""),
            v["intruders"].as_array().expect("intruders").len(),
        );
    }
    out
}

/// The advisory changes as read from the lines: (t, ra, intruder, encounter, range, ttc).
type Change = (
    f64,
    String,
    Option<String>,
    Option<String>,
    Option<f64>,
    Option<f64>,
);

fn changes_from_lines(tl: &Timeline) -> Vec<Change> {
    let mut last = None;
    let mut out = Vec::new();
    for v in tl.lines.iter().filter(|v| v.get("error").is_none()) {
        let ra = v["advisory"]["ra"]
            .as_str()
            .expect("advisory.ra")
            .to_string();
        let who = v["advisory"]["intruder"].as_str().map(str::to_string);
        let now = (ra.clone(), who.clone());
        if last.as_ref() != Some(&now) && (last.is_some() || ra != "none") {
            let r = advised_report(v);
            out.push((
                v["t_s"].as_f64().unwrap(),
                ra,
                who,
                r.map(|r| r["encounter"].as_str().expect("encounter").to_string()),
                r.and_then(|r| r["range_m"].as_f64()),
                r.and_then(|r| r["time_to_collision_s"].as_f64()),
            ));
        }
        last = Some(now);
    }
    out
}

fn check(tl: &Timeline) {
    assert_eq!(tl.lines.len(), tl.records.len());
    assert_eq!(replay::timeline_csv(tl), csv_from_lines(tl));
    let typed: Vec<Change> = tl
        .events
        .iter()
        .map(|e| {
            (
                e.t_s,
                e.ra.clone(),
                e.intruder.clone(),
                e.encounter.clone(),
                e.range_m,
                e.time_to_collision_s,
            )
        })
        .collect();
    assert_eq!(typed, changes_from_lines(tl));
    assert!(
        tl.events
            .iter()
            .any(|e| e.ra != "none" && e.encounter.is_some()),
        "{:?}",
        tl.events
    );
}

#[test]
fn a_daa_replay_tells_what_its_lines_say() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/encounters/1.txt");
    let text = std::fs::read_to_string(path).unwrap();
    let file = vfrcas_formats::daa::read(&text, path).unwrap();
    let (rows, names) = replay::daa_rows(&file);
    for k in 0..2 {
        let own = replay::find_aircraft(&rows, &file.aircraft[k].name, &names).unwrap();
        check(&replay::replay(&rows, own, &names, &ReplayConfig::default()).unwrap());
    }
}

#[test]
fn a_recorded_replay_tells_what_its_lines_say() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../data/adsb/quickstart.json.gz"
    );
    let rec = vfrcas_formats::recording::read(&std::fs::read(path).unwrap(), path).unwrap();
    let names = HashMap::new();
    let own = replay::find_aircraft(&rec.rows, "86e430", &names).unwrap();
    check(&replay::replay(&rec.rows, own, &names, &ReplayConfig::default()).unwrap());
}

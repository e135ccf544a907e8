//! A replay's files: the output lines, the CSV timeline, the traffic plot and the summary,
//! made from the timeline's typed cycles (the lines are written as they are).

use serde_json::Value;

use crate::cycle::Report;
use crate::replay::timeline::Timeline;

/// The advisory timeline as CSV: one row per cycle.
pub fn timeline_csv(tl: &Timeline) -> String {
    let mut out = String::from(
        "t_s,ra,intruder,encounter,range_m,closure_rate_m_s,time_to_collision_s,manoeuvre,intruders\n",
    );
    let num = |x: Option<f64>| x.map_or(String::new(), |x| format!("{x:.3}"));
    for a in tl.records.iter().filter_map(|r| r.advice.as_ref()) {
        let report = a.advised();
        out += &format!(
            "{},{},{},{},{},{},{},{},{}\n",
            // As the line writes it.
            Value::from(a.t_s),
            a.ra.name(),
            a.intruder.as_deref().unwrap_or(""),
            report.map_or("", |r| r.encounter().name()),
            num(report.and_then(Report::range_m)),
            num(report.and_then(Report::closure_rate_m_s)),
            num(report.and_then(Report::time_to_collision_s)),
            a.manoeuvre.unwrap_or(""),
            a.reports.len(),
        );
    }
    out
}

/// The traffic around the ownship, seen from above, with each advisory change marked and
/// numbered, over the range to each intruder that drew an advisory, against time.
pub fn traffic_svg(tl: &Timeline, title: &str) -> String {
    use vfrcas_plot::{grid, Chart, LineStyle, Marker, MarkerShape, Series};
    let t0 = tl_start(tl);
    let mut map = Chart::new(
        format!("seen from above, about {}'s first position", tl.ownship),
        "east [m]",
        "north [m]",
    );
    map.equal_aspect = true;
    let swap = |p: &[(f64, f64)]| p.iter().map(|&(n, e)| (e, n)).collect::<Vec<_>>();
    map.series
        .push(Series::new(format!("{} (ownship)", tl.ownship), swap(&tl.ownship_path)).colour(0));
    let mut advised: Vec<&str> = tl
        .events
        .iter()
        .filter_map(|e| e.intruder.as_deref())
        .collect();
    advised.sort();
    advised.dedup();
    // The ownship is the first colour, the advised intruders the next six, the rest grey.
    let colour = |id: &str| advised.iter().position(|a| *a == id).map(|k| 1 + k % 6);
    for (id, path) in &tl.traffic_paths {
        let series = match colour(id) {
            Some(c) => Series::new(id.clone(), swap(path))
                .style(LineStyle::Dashed)
                .colour(c),
            None => Series::new("", swap(path))
                .style(LineStyle::Dotted)
                .colour(7),
        };
        map.series.push(series);
    }
    if let Some(&(n, e)) = tl.ownship_path.first() {
        map.markers
            .push(Marker::new(e, n, "start", MarkerShape::Square));
    }
    let shape = |ra: &str| {
        if ra == "none" {
            MarkerShape::Circle
        } else {
            MarkerShape::Triangle
        }
    };
    let mut range = Chart::new(
        "range to each intruder that drew an advisory (numbered: advisory changes)",
        format!("t - {t0:.0} [s]"),
        "range [m]",
    );
    for id in &advised {
        let pts: Vec<(f64, f64)> = tl
            .records
            .iter()
            .map(|c| {
                let r = c
                    .advice
                    .as_ref()
                    .and_then(|a| a.report(id))
                    .and_then(Report::range_m);
                (c.t_s - t0, r.unwrap_or(f64::NAN))
            })
            .collect();
        range
            .series
            .push(Series::new(*id, pts).colour(colour(id).unwrap_or(7)));
    }
    for (k, ev) in tl.events.iter().enumerate() {
        let (n, e) = ev.ownship_north_east_m;
        map.markers
            .push(Marker::new(e, n, format!("{}", k + 1), shape(&ev.ra)));
        let label = match &ev.intruder {
            Some(who) => format!("{} {} {who}", k + 1, ev.ra),
            None => format!("{} clear", k + 1),
        };
        let y = ev.range_m.unwrap_or(0.0);
        range
            .markers
            .push(Marker::new(ev.t_s - t0, y, label, shape(&ev.ra)));
    }
    grid(
        &format!("{title}: traffic around {} and its advisories", tl.ownship),
        &[map, range],
        1,
        900.0,
        560.0,
    )
}

fn tl_start(tl: &Timeline) -> f64 {
    tl.records.first().map_or(0.0, |c| c.t_s)
}

/// The replay's summary: counters and advisory changes.
pub fn timeline_summary(tl: &Timeline, source: &str) -> Value {
    serde_json::json!({
        "source": source,
        "ownship": tl.ownship,
        "cycles": tl.cycles,
        "skipped_cycles": tl.skipped,
        "implausible_intruders": tl.implausible_intruders,
        "tracks": {
            "updates": tl.tracks.updates,
            "tracks_started": tl.tracks.tracks_started,
            "out_of_order": tl.tracks.out_of_order,
            "duplicates": tl.tracks.duplicates,
            "invalid": tl.tracks.invalid,
            "refused_full": tl.tracks.refused_full,
            "expired": tl.tracks.expired,
            "repeated_positions": tl.tracks.repeated_positions,
            "position_jumps": tl.tracks.position_jumps,
            "altitude_jumps": tl.tracks.altitude_jumps,
        },
        "advisories": tl.events,
    })
}

/// Writes `advisories.jsonl`, `advisories.csv`, `traffic.svg` and `summary.json` into `dir`.
pub fn write_timeline(tl: &Timeline, source: &str, dir: &std::path::Path) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    let lines: String = tl.lines.iter().map(|v| v.to_string() + "\n").collect();
    std::fs::write(dir.join("advisories.jsonl"), lines)?;
    std::fs::write(dir.join("advisories.csv"), timeline_csv(tl))?;
    std::fs::write(dir.join("traffic.svg"), traffic_svg(tl, source))?;
    let summary = serde_json::to_string_pretty(&timeline_summary(tl, source))
        .map_err(std::io::Error::other)?;
    std::fs::write(dir.join("summary.json"), summary + "\n")
}

//! A replay's files: the output lines, the CSV timeline, the traffic plots and the summary,
//! made from the timeline's typed cycles (the lines are written as they are).

use serde_json::Value;

use crate::cycle::Report;
use crate::replay::plot::{episode_svgs, traffic_svg, PlotConfig};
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

/// The replay's summary: counters and advisory changes.
pub fn timeline_summary(tl: &Timeline, source: &str) -> Value {
    serde_json::json!({
        "source": source,
        "ownship": tl.ownship,
        "ownship_kind": tl.ownship_kind,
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

/// Writes `advisories.jsonl`, `advisories.csv`, `traffic.svg` (the overview),
/// `episode-NN.svg` (one per advisory episode, from 01) and `summary.json` into `dir`;
/// returns how many episode plots it wrote.
pub fn write_timeline(
    tl: &Timeline,
    source: &str,
    dir: &std::path::Path,
    plots: &PlotConfig,
) -> std::io::Result<usize> {
    std::fs::create_dir_all(dir)?;
    let lines: String = tl.lines.iter().map(|v| v.to_string() + "\n").collect();
    std::fs::write(dir.join("advisories.jsonl"), lines)?;
    std::fs::write(dir.join("advisories.csv"), timeline_csv(tl))?;
    std::fs::write(dir.join("traffic.svg"), traffic_svg(tl, source, plots))?;
    let episodes = episode_svgs(tl, source, plots);
    for (k, (_, svg)) in episodes.iter().enumerate() {
        std::fs::write(dir.join(format!("episode-{:02}.svg", k + 1)), svg)?;
    }
    let summary = serde_json::to_string_pretty(&timeline_summary(tl, source))
        .map_err(std::io::Error::other)?;
    std::fs::write(dir.join("summary.json"), summary + "\n")?;
    Ok(episodes.len())
}

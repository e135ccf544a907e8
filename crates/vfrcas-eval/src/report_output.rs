//! What `vfrcas eval` shows: the terminal table and the SVG plots (minimum-separation
//! distributions, risk ratios by encounter type, paths of the worst encounters).

use crate::encounter::Encounter;
use crate::engine::{fly, Thresholds};
use crate::{EvalConfig, KINDS};
use serde_json::Value;
use std::fmt::Write as _;
use std::path::Path;
use vfrcas_core::separation::WellClear;
use vfrcas_plot::{Chart, LineStyle, Marker, MarkerShape, Segment, Series};

fn f(v: &Value, digits: usize) -> String {
    v.as_f64().map_or("-".into(), |x| format!("{x:.digits$}"))
}

/// The human table of a report.
pub fn table(report: &Value) -> String {
    let mut s = String::new();
    let partial = if report["partial"].as_bool() == Some(true) {
        "  (PARTIAL: stopped early)"
    } else {
        ""
    };
    let _ = writeln!(
        s,
        "{} encounters, seed {}{partial}",
        report["encounters"], report["seed"]
    );
    let _ = writeln!(
        s,
        "{:<18} {:>7} {:>9} {:>22} {:>7} {:>9} {:>22} {:>22} {:>6} {:>7} {:>7} {:>7} {:>8} {:>6} {:>8} {:>8} {:>7}",
        "configuration",
        "NMAC",
        "P(NMAC)",
        "risk ratio [95% CI]",
        "LoWC",
        "P(LoWC)",
        "risk ratio [95% CI]",
        "sUAS LoWC RR [95% CI]",
        "alert",
        "lead s",
        "rules",
        "induced",
        "dev m",
        "RA",
        "gw right",
        "gw rules",
        "so hold"
    );
    for c in report["configurations"].as_array().into_iter().flatten() {
        let rr = |r: &Value| match r["ratio"].as_f64() {
            Some(x) => format!("{x:.3} [{}, {}]", f(&r["low"], 3), f(&r["high"], 3)),
            None => "-".into(),
        };
        let _ = writeln!(
            s,
            "{:<18} {:>7} {:>9} {:>22} {:>7} {:>9} {:>22} {:>22} {:>6} {:>7} {:>7} {:>7} {:>8} {:>6} {:>8} {:>8} {:>7}",
            c["name"].as_str().unwrap_or(""),
            c["nmac_count"].to_string(),
            f(&c["nmac_probability"], 5),
            rr(&c["risk_ratio_nmac"]),
            c["loss_of_well_clear_count"].to_string(),
            f(&c["loss_of_well_clear_probability"], 4),
            rr(&c["risk_ratio_loss_of_well_clear"]),
            rr(&c["risk_ratio_loss_of_small_uas_well_clear"]),
            f(&c["alert_rate"], 3),
            f(&c["mean_alert_lead_s"], 1),
            f(&c["rules_of_the_air_compliance"], 3),
            c["induced_nmac"].to_string(),
            f(&c["mean_deviation_m"], 0),
            f(&c["resolution_rate"], 3),
            f(&c["rules_judged"]["give_way_right_share"], 3),
            f(&c["rules_judged"]["give_way_rules_share"], 3),
            f(&c["rules_judged"]["stand_on_hold_share"], 3),
        );
    }
    s
}

/// Writes `separation.svg`, `risk_by_type.svg` and `worst.svg` (the worst encounters flown again
/// from their index, unequipped and as configured).
pub fn write_plots(
    report: &Value,
    cfg: &EvalConfig,
    source: &dyn Fn(u64) -> Encounter,
    dir: &Path,
) -> std::io::Result<()> {
    let configs: Vec<&Value> = report["configurations"]
        .as_array()
        .map(|a| a.iter().collect())
        .unwrap_or_default();
    let mut hist = Chart::new(
        "minimum horizontal separation",
        "separation [m] (last bin: 1000 m or more)",
        "share of encounters",
    );
    for c in &configs {
        let h = c["tally"]["histogram"]
            .as_array()
            .cloned()
            .unwrap_or_default();
        let n = c["encounters"].as_f64().unwrap_or(1.0).max(1.0);
        let pts = h
            .iter()
            .enumerate()
            .map(|(k, v)| {
                (
                    k as f64 * crate::HIST_BIN_M + 12.5,
                    v.as_f64().unwrap_or(0.0) / n,
                )
            })
            .collect();
        let style = if c["name"] == "unequipped" {
            LineStyle::Dashed
        } else {
            LineStyle::Solid
        };
        hist.series
            .push(Series::new(c["name"].as_str().unwrap_or(""), pts).style(style));
    }
    std::fs::write(dir.join("separation.svg"), hist.to_svg())?;
    let mut rr = Chart::new("NMAC risk ratio by encounter type (95% intervals)", "encounter type: 0 head-on, 1 converging right, 2 converging left, 3 overtaking, 4 overtaken, 5 none", "risk ratio");
    for (j, c) in configs.iter().enumerate().skip(1) {
        let mut pts = Vec::new();
        for (k, kind) in KINDS.iter().enumerate() {
            let r = &c["by_encounter_type"][kind.name()]["risk_ratio_nmac"];
            if let Some(x) = r["ratio"].as_f64() {
                let xk = k as f64 + 0.1 * j as f64;
                pts.push((xk, x));
                if let (Some(lo), Some(hi)) = (r["low"].as_f64(), r["high"].as_f64()) {
                    rr.segments
                        .push(Segment::new((xk, lo), (xk, hi.min(5.0)), ""));
                }
            }
        }
        rr.series
            .push(Series::new(c["name"].as_str().unwrap_or(""), pts).style(LineStyle::Dotted));
    }
    std::fs::write(dir.join("risk_by_type.svg"), rr.to_svg())?;
    let th = Thresholds {
        well_clear: WellClear::default(),
        well_clear_small: cfg.small_uas_well_clear,
    };
    let mut panels = Vec::new();
    for w in report["worst"].as_array().into_iter().flatten() {
        let (Some(name), Some(i)) = (w["configuration"].as_str(), w["encounter"].as_u64()) else {
            continue;
        };
        let Some(conf) = cfg.configuration.iter().find(|c| c.name == name) else {
            continue;
        };
        let e = source(i);
        let mut c = Chart::new(
            format!(
                "encounter {i}, {name}: {:.0} m",
                w["min_distance_m"].as_f64().unwrap_or(0.0)
            ),
            "east y [m]",
            "north x [m]",
        );
        c.equal_aspect = true;
        for (label, conf, style) in [
            ("unequipped", &cfg.configuration[0], LineStyle::Dashed),
            (name, conf, LineStyle::Solid),
        ] {
            let mut path = Vec::new();
            fly(&e, conf, &cfg.dms, &th, cfg.seed ^ 0x5EED, Some(&mut path));
            c.series.push(
                Series::new(
                    format!("ownship {label}"),
                    path.iter().map(|p| (p.0.y, p.0.x)).collect(),
                )
                .style(style),
            );
            if style == LineStyle::Solid {
                c.series.push(
                    Series::new("intruder", path.iter().map(|p| (p.1.y, p.1.x)).collect())
                        .style(LineStyle::Dotted),
                );
                if let Some(first) = path.first() {
                    c.markers.push(Marker::new(
                        first.0.y,
                        first.0.x,
                        "ownship start",
                        MarkerShape::Circle,
                    ));
                    c.markers.push(Marker::new(
                        first.1.y,
                        first.1.x,
                        "intruder start",
                        MarkerShape::Triangle,
                    ));
                }
            }
        }
        panels.push(c);
    }
    if !panels.is_empty() {
        std::fs::write(
            dir.join("worst.svg"),
            vfrcas_plot::grid(
                "worst encounters (smallest separation, equipped)",
                &panels,
                panels.len().min(3),
                520.0,
                480.0,
            ),
        )?;
    }
    Ok(())
}

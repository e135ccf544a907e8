//! What a run writes: `history.csv`, `summary.json` (interface.md), the manoeuvres' trajectory
//! profiles, and SVG plots like the paper's Figures 20-24.

use crate::planner_run::{PlannerRun, PlannerScenario};
use crate::results::{RunResult, Sample};
use crate::scenario::Scenario;
use serde_json::{json, Value};
use std::fmt::Write as _;
use std::path::Path;
use vfrcas_core::dms::profile::ProfileGenerator;
use vfrcas_core::geometry::Vec3;
use vfrcas_core::pointmass::PmState;
use vfrcas_plot::{grid, Chart, LineStyle, Marker, MarkerShape, Segment, Series};

/// `summary.json` of a run (interface.md), with the checks of the scenario's expectations.
pub fn summary_json(s: &Scenario, r: &RunResult) -> Value {
    let first_equipped = r
        .aircraft
        .iter()
        .find(|a| a.equipped)
        .or(r.aircraft.first());
    json!({
        "scenario": s.name,
        "description": s.description,
        "paper": s.paper,
        "duration_s": s.duration_s,
        "dt_s": s.dt_s,
        "dms_period_s": s.dms_period_s,
        "aircraft": r.aircraft.iter().map(|a| json!({
            "id": a.id, "equipped": a.equipped, "max_bank_rad": a.max_bank_rad,
            "max_load_factor": a.max_load_factor, "max_cross_track_m": a.max_cross_track_m,
            "final_cross_track_m": a.final_cross_track_m,
        })).collect::<Vec<_>>(),
        "pairs": r.pairs.iter().map(|p| json!({
            "a": p.a, "b": p.b, "min_distance_m": p.min_distance_m, "min_horizontal_m": p.min_horizontal_m,
            "min_vertical_m": p.min_vertical_m, "t_min_s": p.t_min_s, "nmac": p.nmac,
            "loss_of_well_clear": p.loss_of_well_clear,
        })).collect::<Vec<_>>(),
        "advisories": r.advisories.iter().map(|a| json!({
            "t_s": a.t_s, "aircraft": a.aircraft, "intruder": a.intruder, "encounter": a.encounter.name(),
            "ra": a.ra.name(), "rule": a.rule.name(),
        })).collect::<Vec<_>>(),
        "manoeuvres": r.manoeuvres.iter().map(|m| json!({
            "t_s": m.t_s, "aircraft": m.aircraft, "intruder": m.intruder, "kind": m.plan.kind.name(),
            "direction": if m.plan.direction > 0 { "right" } else { "left" }, "style": m.plan.style,
            "heading_rate_rad_s": m.plan.heading_rate_rad_s, "heading_change_rad": m.plan.heading_change_rad,
            "turn_radius_m": m.plan.turn_radius_m, "periods_s": m.plan.periods_s,
            "manoeuvre_time_s": m.plan.manoeuvre_time_s, "approach": m.plan.approach,
        })).collect::<Vec<_>>(),
        "final_cross_track_m": first_equipped.map_or(0.0, |a| a.final_cross_track_m),
        "dms_cycles": r.dms_cycles,
        "checks": r.checks.iter().map(|c| json!({"what": c.what, "ok": c.ok, "detail": c.detail})).collect::<Vec<_>>(),
        "checks_passed": r.checks.iter().all(|c| c.ok),
    })
}

/// The rows of `history.csv`: every aircraft's state and advisory, one row a sample (every
/// 0.1 s, or every sample when the step is longer).
pub fn history_csv(sc: &Scenario, r: &RunResult) -> String {
    let stride = history_stride(sc.dt_s);
    let mut s = String::from("t_s,aircraft,x_m,y_m,z_m,heading_rad,heading_ref_rad,speed_m_s,vertical_speed_m_s,bank_rad,bank_cmd_rad,heading_rate_rad_s,heading_rate_cmd_rad_s,ra,manoeuvre\n");
    for (id, samples) in &r.tracks {
        for x in samples.iter().step_by(stride) {
            let _ = writeln!(
                s,
                "{:.3},{id},{:.3},{:.3},{:.3},{:.5},{:.5},{:.3},{:.3},{:.5},{:.5},{:.5},{:.5},{},{}",
                x.t_s, x.pos_m.x, x.pos_m.y, x.pos_m.z, x.heading_rad, x.heading_ref_rad, x.speed_m_s, x.vertical_speed_m_s,
                x.bank_rad, x.bank_cmd_rad, x.heading_rate_rad_s, x.heading_rate_cmd_rad_s, x.ra.name(),
                x.manoeuvre.map_or("", |k| k.name())
            );
        }
    }
    s
}

/// Top view of every path (east to the right, north up) with the closest approach of each pair.
pub fn paths_svg(s: &Scenario, r: &RunResult) -> String {
    let mut c = Chart::new(
        format!(
            "{}: paths seen from above (solid: equipped, dashed: unequipped)",
            s.name
        ),
        "east y [m]",
        "north x [m]",
    );
    c.equal_aspect = true;
    c.width_px = 900.0;
    c.height_px = 800.0;
    for (k, (id, samples)) in r.tracks.iter().enumerate() {
        let pts = samples
            .iter()
            .step_by(5)
            .map(|x| (x.pos_m.y, x.pos_m.x))
            .collect();
        let style = if s.aircraft[k].spec.equipped {
            LineStyle::Solid
        } else {
            LineStyle::Dashed
        };
        c.series
            .push(Series::new(id.clone(), pts).style(style).colour(k));
        if let Some(first) = samples.first() {
            c.markers.push(Marker::new(
                first.pos_m.y,
                first.pos_m.x,
                format!("{id} start"),
                MarkerShape::Circle,
            ));
        }
    }
    let equipped = |id: &str| {
        s.aircraft
            .iter()
            .any(|a| a.spec.id == id && a.spec.equipped)
    };
    for p in r.pairs.iter().filter(|p| equipped(&p.a) || equipped(&p.b)) {
        let (a, b) = p.at_min_m;
        c.segments.push(Segment::new(
            (a.y, a.x),
            (b.y, b.x),
            format!(
                "{} / {}: {:.0} m at {:.1} s",
                p.a, p.b, p.min_distance_m, p.t_min_s
            ),
        ));
    }
    c.to_svg()
}

/// The paper's Figure 20 / 23 layout for one aircraft: heading rate, heading, bank and flight-path
/// angle on the left; speed and its north, east and up components on the right.
pub fn attitude_svg(title: &str, samples: &[Sample]) -> String {
    let t = |f: &dyn Fn(&Sample) -> f64| -> Vec<(f64, f64)> {
        samples.iter().step_by(2).map(|x| (x.t_s, f(x))).collect()
    };
    let chart = |title: &str, y: &str, series: Vec<Series>| {
        let mut c = Chart::new(title, "t [s]", y);
        c.series = series;
        c
    };
    let deg = 180.0 / std::f64::consts::PI;
    // headings unwrapped, so a turn through north is a line and not a jump of 360 deg
    let unwrap = |f: &dyn Fn(&Sample) -> f64| -> Vec<(f64, f64)> {
        let mut last: Option<(f64, f64)> = None;
        samples
            .iter()
            .step_by(2)
            .map(|x| {
                let raw = f(x);
                let v = match last {
                    Some((prev_raw, prev)) => prev + vfrcas_core::geometry::wrap_pi(raw - prev_raw),
                    None => vfrcas_core::geometry::wrap_pi(raw),
                };
                last = Some((raw, v));
                (x.t_s, v * deg)
            })
            .collect()
    };
    let panels = vec![
        chart(
            "heading rate",
            "psi_dot [rad/s]",
            vec![
                Series::new("demanded", t(&|x| x.heading_rate_cmd_rad_s)),
                Series::new("flown", t(&|x| x.heading_rate_rad_s)).style(LineStyle::Dashed),
            ],
        ),
        chart(
            "speed",
            "V [m/s]",
            vec![Series::new("V", t(&|x| x.speed_m_s))],
        ),
        chart(
            "heading",
            "psi [deg]",
            vec![
                Series::new("demanded", unwrap(&|x| x.heading_ref_rad)),
                Series::new("flown", unwrap(&|x| x.heading_rad)).style(LineStyle::Dashed),
            ],
        ),
        chart(
            "forward speed (north)",
            "u [m/s]",
            vec![Series::new("u", t(&|x| x.speed_m_s * x.heading_rad.cos()))],
        ),
        chart(
            "bank",
            "phi [deg]",
            vec![
                Series::new("demanded", t(&|x| x.bank_cmd_rad * deg)),
                Series::new("flown", t(&|x| x.bank_rad * deg)).style(LineStyle::Dashed),
            ],
        ),
        chart(
            "lateral speed (east)",
            "v [m/s]",
            vec![Series::new("v", t(&|x| x.speed_m_s * x.heading_rad.sin()))],
        ),
        chart(
            "flight-path angle",
            "gamma [deg]",
            vec![Series::new(
                "gamma",
                t(&|x| x.vertical_speed_m_s.atan2(x.speed_m_s) * deg),
            )],
        ),
        chart(
            "vertical speed",
            "w [m/s]",
            vec![Series::new("w", t(&|x| x.vertical_speed_m_s))],
        ),
    ];
    grid(title, &panels, 2, 560.0, 230.0)
}

/// The run's trajectories as a DAIDALUS encounter (local frame, SI units), one state per
/// `stride` steps; the first aircraft of the scenario is the DAIDALUS ownship.
pub fn daa_file(r: &RunResult, stride: usize) -> vfrcas_formats::daa::DaaFile {
    use vfrcas_formats::daa::{DaaFile, DaaSample, DaaTrack, Position, Velocity};
    DaaFile {
        aircraft: r
            .tracks
            .iter()
            .map(|(id, samples)| DaaTrack {
                name: id.clone(),
                samples: samples
                    .iter()
                    .step_by(stride.max(1))
                    .map(|x| DaaSample {
                        t_s: x.t_s,
                        pos: Position::Local {
                            north_m: x.pos_m.x,
                            east_m: x.pos_m.y,
                            up_m: x.pos_m.z,
                        },
                        vel: Velocity::TrackSpeed {
                            trk_rad: x.heading_rad,
                            gs_m_s: x.speed_m_s,
                            vs_m_s: x.vertical_speed_m_s,
                        },
                        line: 0,
                    })
                    .collect(),
            })
            .collect(),
        ..DaaFile::default()
    }
}

/// Writes every output of a run into `dir`: `history.csv`, `summary.json`, `paths.svg`,
/// `trajectories.daa` (for DAIDALUS), the attitude plots and the manoeuvre profiles.
pub fn write_all(s: &Scenario, r: &RunResult, dir: &Path) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    // profiles of an earlier run in the same folder would be mistaken for this run's
    for entry in std::fs::read_dir(dir)? {
        let path = entry?.path();
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
        if name.starts_with("profile-") && (name.ends_with(".csv") || name.ends_with(".svg")) {
            std::fs::remove_file(&path)?;
        }
    }
    let stride = history_stride(s.dt_s);
    std::fs::write(dir.join("history.csv"), history_csv(s, r))?;
    let summary =
        serde_json::to_string_pretty(&summary_json(s, r)).map_err(std::io::Error::other)?;
    std::fs::write(dir.join("summary.json"), summary + "\n")?;
    std::fs::write(dir.join("paths.svg"), paths_svg(s, r))?;
    let daa = vfrcas_formats::daa::write(&daa_file(r, stride)).map_err(std::io::Error::other)?;
    std::fs::write(dir.join("trajectories.daa"), daa)?;
    for (k, (id, samples)) in r.tracks.iter().enumerate() {
        if s.aircraft[k].spec.equipped {
            std::fs::write(
                dir.join(format!("{id}-attitude.svg")),
                attitude_svg(&format!("{}: {id}", s.name), samples),
            )?;
        }
    }
    let mut gen = ProfileGenerator::new();
    let ts = s.dms.manoeuvre.sample_time_s;
    for (k, m) in r.manoeuvres.iter().enumerate() {
        let Ok(p) = gen.generate(&m.plan, m.start_pos_m, m.start_heading_rad, ts) else {
            continue;
        };
        let mut csv = String::from("t_s,heading_rate_rad_s,heading_rad,euler_x_m,euler_y_m,euler_u_m_s,euler_v_m_s,u_m_s,v_m_s,w_m_s,du_m_s2,dv_m_s2,ddu_m_s3,ddv_m_s3,x_m,y_m,z_m\n");
        for i in 0..p.t_s.len() {
            let _ = writeln!(
                csv,
                "{:.3},{:.6},{:.6},{:.3},{:.3},{:.4},{:.4},{:.4},{:.4},{:.4},{:.5},{:.5},{:.6},{:.6},{:.3},{:.3},{:.3}",
                p.t_s[i], p.heading_rate_rad_s[i], p.heading_rad[i], p.euler_pos_m[i][0], p.euler_pos_m[i][1], p.euler_vel_m_s[i][0], p.euler_vel_m_s[i][1],
                p.vel_m_s[i][0], p.vel_m_s[i][1], p.vel_m_s[i][2], p.acc_m_s2[i][0], p.acc_m_s2[i][1], p.jerk_m_s3[i][0], p.jerk_m_s3[i][1], p.pos_m[i][0], p.pos_m[i][1], p.pos_m[i][2]
            );
        }
        let stem = format!("profile-{}-{}-{}", m.aircraft, k + 1, m.plan.kind.name());
        std::fs::write(dir.join(format!("{stem}.csv")), csv)?;
        let ser = |f: &dyn Fn(usize) -> f64| -> Vec<(f64, f64)> {
            (0..p.t_s.len()).map(|i| (p.t_s[i], f(i))).collect()
        };
        let mut speeds = Chart::new(
            "speed profiles: Euler (eq. 13) and Bezier fit (eq. 16-17)",
            "t [s]",
            "m/s",
        );
        speeds.series = vec![
            Series::new("u Euler", ser(&|i| p.euler_vel_m_s[i][0])),
            Series::new("u Bezier", ser(&|i| p.vel_m_s[i][0])).style(LineStyle::Dashed),
            Series::new("v Euler", ser(&|i| p.euler_vel_m_s[i][1])),
            Series::new("v Bezier", ser(&|i| p.vel_m_s[i][1])).style(LineStyle::Dashed),
        ];
        let mut acc = Chart::new(
            "accelerations from the basis derivatives (eq. 19)",
            "t [s]",
            "m/s^2",
        );
        acc.series = vec![
            Series::new("du/dt", ser(&|i| p.acc_m_s2[i][0])),
            Series::new("dv/dt", ser(&|i| p.acc_m_s2[i][1])),
        ];
        let mut path = Chart::new(
            "positions: Euler (eq. 13) and basis integrals (eq. 21-22)",
            "east y [m]",
            "north x [m]",
        );
        path.equal_aspect = true;
        path.series = vec![
            Series::new(
                "Euler",
                (0..p.t_s.len())
                    .map(|i| (p.euler_pos_m[i][1], p.euler_pos_m[i][0]))
                    .collect(),
            ),
            Series::new(
                "Bezier",
                (0..p.t_s.len())
                    .map(|i| (p.pos_m[i][1], p.pos_m[i][0]))
                    .collect(),
            )
            .style(LineStyle::Dashed),
        ];
        let mut rate = Chart::new("heading-rate signal (eq. 14)", "t [s]", "rad/s");
        rate.series = vec![Series::new("psi_dot", ser(&|i| p.heading_rate_rad_s[i]))];
        let title = format!(
            "{}: {} {} profile (fit rms {:.2} m/s)",
            s.name,
            m.aircraft,
            m.plan.kind.name(),
            p.speed_fit_rms_m_s
        );
        std::fs::write(
            dir.join(format!("{stem}.svg")),
            grid(&title, &[rate, speeds, acc, path], 2, 560.0, 320.0),
        )?;
    }
    Ok(())
}

/// A terminal table of runs: manoeuvres with their parameters, minimum separations, checks.
pub fn table(rows: &[(&Scenario, &RunResult)]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{:<32} {:<9} {:<10} {:<12} {:>9} {:>7} {:<26} {:>9} {:>6} {:>6} {:>8} {:>7}",
        "scenario",
        "volume",
        "aircraft",
        "manoeuvre",
        "psi_dot1",
        "R [m]",
        "periods [s]",
        "min d [m]",
        "NMAC",
        "LoWC",
        "xtrk [m]",
        "checks"
    );
    for (sc, r) in rows {
        let min_pair = r
            .pairs
            .iter()
            .min_by(|a, b| a.min_distance_m.total_cmp(&b.min_distance_m));
        let passed = r.checks.iter().filter(|c| c.ok).count();
        let checks = format!("{passed}/{}", r.checks.len());
        let mans: Vec<_> = r
            .manoeuvres
            .iter()
            .filter(|m| m.plan.kind.name() != "return")
            .collect();
        let xt = r
            .aircraft
            .iter()
            .find(|a| a.equipped)
            .map_or(0.0, |a| a.final_cross_track_m);
        let (d, nmac, lowc) = min_pair.map_or((f64::NAN, false, false), |p| {
            (p.min_distance_m, p.nmac, p.loss_of_well_clear)
        });
        if mans.is_empty() {
            let _ = writeln!(
                s,
                "{:<32} {:<9} {:<10} {:<12} {:>9} {:>7} {:<26} {:>9.0} {:>6} {:>6} {:>8.1} {:>7}",
                sc.name,
                sc.dms.well_clear.name(),
                "-",
                "none",
                "-",
                "-",
                "-",
                d,
                yes(nmac),
                yes(lowc),
                xt,
                checks
            );
        }
        for (k, m) in mans.iter().enumerate() {
            let periods: Vec<String> = m.plan.periods_s.iter().map(|x| format!("{x:.2}")).collect();
            let (name, vol, d, n, l, x, c) = if k == 0 {
                (
                    sc.name.as_str(),
                    sc.dms.well_clear.name(),
                    format!("{d:.0}"),
                    yes(nmac),
                    yes(lowc),
                    format!("{xt:.1}"),
                    checks.clone(),
                )
            } else {
                ("", "", String::new(), "", "", String::new(), String::new())
            };
            let _ = writeln!(
                s,
                "{:<32} {:<9} {:<10} {:<12} {:>9.4} {:>7.0} {:<26} {:>9} {:>6} {:>6} {:>8} {:>7}",
                name,
                vol,
                m.aircraft,
                m.plan.kind.name(),
                m.plan.heading_rate_rad_s,
                m.plan.turn_radius_m,
                periods.join(" "),
                d,
                n,
                l,
                x,
                c
            );
        }
    }
    for (sc, r) in rows {
        for c in r.checks.iter().filter(|c| !c.ok) {
            let _ = writeln!(s, "FAILED {}: {} — {}", sc.name, c.what, c.detail);
        }
    }
    s
}

fn yes(b: bool) -> &'static str {
    if b {
        "yes"
    } else {
        "no"
    }
}

/// Percentile `q` (0-1) of a sorted slice (nearest rank).
fn percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return 0.0;
    }
    let k = ((q * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len());
    sorted[k - 1]
}

/// `summary.json` of a planner run (interface.md, with the solve times and outcomes).
pub fn planner_summary_json(s: &PlannerScenario, r: &PlannerRun) -> Value {
    let mut times: Vec<f64> = r.replans.iter().map(|x| x.solve_time_s * 1000.0).collect();
    times.sort_by(f64::total_cmp);
    let mut outcomes = serde_json::Map::new();
    let mut kept = serde_json::Map::new();
    for x in &r.replans {
        let o = serde_json::to_value(x.solver.outcome).unwrap_or(Value::Null);
        let name = o.as_str().unwrap_or("?").to_string();
        *outcomes.entry(name).or_insert(Value::from(0)) = Value::from(
            outcomes
                .get(o.as_str().unwrap_or("?"))
                .and_then(Value::as_u64)
                .unwrap_or(0)
                + 1,
        );
        *kept.entry(x.kept.to_string()).or_insert(Value::from(0)) =
            Value::from(kept.get(x.kept).and_then(Value::as_u64).unwrap_or(0) + 1);
    }
    json!({
        "scenario": s.name, "description": s.description, "paper": s.paper, "duration_s": s.duration_s, "dt_s": s.dt_s,
        "aircraft": [{"id": "uav", "model": s.params.name, "max_bank_rad": r.max_bank_rad, "max_load_factor": r.max_load_factor,
                      "bank_limit_rad": s.params.bank_max_rad, "load_factor_limit": s.params.load_factor_max}],
        "pairs": r.clearances.iter().map(|(name, d, t)| json!({"a": "uav", "b": name, "min_surface_distance_m": d, "t_min_s": t})).collect::<Vec<_>>(),
        "final_cross_track_m": r.final_cross_track_m,
        "final_vertical_offset_m": r.final_vertical_offset_m,
        "planner": {
            "replans": r.replans.len(),
            "solve_time_ms": {"median": percentile(&times, 0.5), "p99": percentile(&times, 0.99), "max": times.last().copied().unwrap_or(0.0)},
            "outcomes": outcomes, "kept": kept,
            "cycles": r.replans.iter().map(|x| json!({"t_s": x.t_s, "outcome": x.solver.outcome, "iterations": x.solver.iterations,
                "evaluations": x.solver.evaluations, "start": x.start, "kept": x.kept, "feasible": x.feasible,
                "solve_time_ms": x.solve_time_s * 1000.0, "cost": x.solver.cost, "min_obstacle_distance_m": x.min_obstacle_distance_m})).collect::<Vec<_>>(),
        },
        "advisories": r.dms_advisories.iter().map(|(t, i, e, ra)| json!({"t_s": t, "aircraft": "uav", "intruder": i, "encounter": e, "ra": ra})).collect::<Vec<_>>(),
        "manoeuvres": r.dms_manoeuvres.iter().map(|(t, k, i)| json!({"t_s": t, "aircraft": "uav", "kind": k, "intruder": i, "tracked_by": "planner"})).collect::<Vec<_>>(),
        "checks": r.checks.iter().map(|c| json!({"what": c.what, "ok": c.ok, "detail": c.detail})).collect::<Vec<_>>(),
        "checks_passed": r.checks.iter().all(|c| c.ok),
    })
}

/// Samples between two rows of `history.csv` (one every 0.1 s).
fn history_stride(dt_s: f64) -> usize {
    ((0.1 / dt_s).round() as usize).max(1)
}

/// The rows of a planner run's `history.csv`: state, inputs and cross-track, every 0.1 s.
pub fn planner_history_csv(s: &PlannerScenario, r: &PlannerRun) -> String {
    let mut csv = String::from("t_s,x_m,y_m,z_m,speed_m_s,heading_rad,flight_path_rad,bank_rad,thrust_n,load_factor,cross_track_m\n");
    let stride = history_stride(s.dt_s);
    for x in r.samples.iter().step_by(stride) {
        let st = &x.state;
        let _ = writeln!(
            csv,
            "{:.3},{:.3},{:.3},{:.3},{:.4},{:.5},{:.5},{:.5},{:.3},{:.4},{:.3}",
            x.t_s,
            st.pos_m.x,
            st.pos_m.y,
            st.pos_m.z,
            st.speed_m_s,
            st.heading_rad,
            st.flight_path_rad,
            x.input.bank_rad,
            x.input.thrust_n,
            x.input.load_factor,
            s.global.cross_track_m(st.pos_m)
        );
    }
    csv
}

/// Writes a planner run: `history.csv`, `summary.json`, `paths.svg` (top and side views, like
/// the paper's Figures 27 and 29) and `states.svg` (position, speed, heading and flight-path
/// angle against time, Figures 28 and 30).
pub fn write_planner(s: &PlannerScenario, r: &PlannerRun, dir: &Path) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    std::fs::write(dir.join("history.csv"), planner_history_csv(s, r))?;
    let summary =
        serde_json::to_string_pretty(&planner_summary_json(s, r)).map_err(std::io::Error::other)?;
    std::fs::write(dir.join("summary.json"), summary + "\n")?;
    let every = r.samples.iter().step_by(10);
    let uav_top: Vec<(f64, f64)> = every
        .clone()
        .map(|x| (x.state.pos_m.x, x.state.pos_m.y))
        .collect();
    let uav_side: Vec<(f64, f64)> = every
        .clone()
        .map(|x| (x.state.pos_m.x, x.state.pos_m.z))
        .collect();
    let (t_end, g_end) = (
        s.duration_s,
        s.global.start_m + s.global.vel_m_s * s.duration_s,
    );
    let mut top = Chart::new("top view", "north x [m]", "east y [m]");
    let mut side = Chart::new("side view", "north x [m]", "altitude z [m]");
    for c in [&mut top, &mut side] {
        c.width_px = 1100.0;
        c.height_px = 420.0;
    }
    // the top view to scale; the side view stretched, so that altitude changes show
    top.equal_aspect = true;
    top.series.push(Series::new("uav", uav_top));
    side.series.push(Series::new("uav", uav_side));
    top.series.push(
        Series::new(
            "global",
            vec![(s.global.start_m.x, s.global.start_m.y), (g_end.x, g_end.y)],
        )
        .style(LineStyle::Dotted),
    );
    side.series.push(
        Series::new(
            "global",
            vec![(s.global.start_m.x, s.global.start_m.z), (g_end.x, g_end.z)],
        )
        .style(LineStyle::Dotted),
    );
    for (j, i) in s.intruders.iter().enumerate().take(4) {
        let pts = |f: &dyn Fn(Vec3) -> (f64, f64)| -> Vec<(f64, f64)> {
            r.samples
                .iter()
                .step_by(10)
                .map(|x| f(x.intruders_m[j]))
                .collect()
        };
        top.series
            .push(Series::new(i.id.clone(), pts(&|p| (p.x, p.y))).style(LineStyle::Dashed));
        side.series
            .push(Series::new(i.id.clone(), pts(&|p| (p.x, p.z))).style(LineStyle::Dashed));
        // the protection zone where the UAV passes the intruder closest
        let k = r.clearances.get(s.obstacles.len() + j).map_or(0.0, |c| c.2);
        let at = r
            .samples
            .iter()
            .find(|x| x.t_s >= k)
            .map_or(Vec3::ZERO, |x| x.intruders_m[j]);
        top.circles.push(vfrcas_plot::Circle::new(
            at.x,
            at.y,
            i.protection_radius_m,
            format!("{} zone at {k:.0} s", i.id),
        ));
        side.circles.push(vfrcas_plot::Circle::new(
            at.x,
            at.z,
            i.protection_radius_m,
            format!("{} zone", i.id),
        ));
    }
    for (j, o) in s.obstacles.iter().enumerate() {
        top.circles.push(vfrcas_plot::Circle::new(
            o.center_m[0],
            o.center_m[1],
            o.radius_m,
            format!("obstacle {j}"),
        ));
        side.circles.push(vfrcas_plot::Circle::new(
            o.center_m[0],
            o.center_m[2],
            o.radius_m,
            format!("obstacle {j}"),
        ));
    }
    let _ = t_end;
    std::fs::write(
        dir.join("paths.svg"),
        vfrcas_plot::stacked(
            &format!("{}: paths (top and side views)", s.name),
            &[top, side],
            1100.0,
            420.0,
        ),
    )?;
    let t = |f: &dyn Fn(&PmState) -> f64| -> Vec<(f64, f64)> {
        r.samples
            .iter()
            .step_by(5)
            .map(|x| (x.t_s, f(&x.state)))
            .collect()
    };
    let deg = 180.0 / std::f64::consts::PI;
    let chart = |title: &str, y: &str, series: Vec<Series>| {
        let mut c = Chart::new(title, "t [s]", y);
        c.series = series;
        c
    };
    let panels = vec![
        chart(
            "north position",
            "x [m]",
            vec![Series::new("uav", t(&|p| p.pos_m.x))],
        ),
        chart(
            "speed",
            "V [m/s]",
            vec![Series::new("V", t(&|p| p.speed_m_s))],
        ),
        chart(
            "east position",
            "y [m]",
            vec![
                Series::new("uav", t(&|p| p.pos_m.y)),
                Series::new(
                    "global",
                    vec![
                        (0.0, s.global.start_m.y),
                        (s.duration_s, s.global.start_m.y),
                    ],
                )
                .style(LineStyle::Dotted),
            ],
        ),
        chart(
            "heading",
            "psi [deg]",
            vec![Series::new(
                "psi",
                t(&|p| vfrcas_core::geometry::wrap_pi(p.heading_rad) * deg),
            )],
        ),
        chart(
            "altitude",
            "z [m]",
            vec![
                Series::new("uav", t(&|p| p.pos_m.z)),
                Series::new(
                    "global",
                    vec![
                        (0.0, s.global.start_m.z),
                        (s.duration_s, s.global.start_m.z),
                    ],
                )
                .style(LineStyle::Dotted),
            ],
        ),
        chart(
            "flight-path angle",
            "gamma [deg]",
            vec![Series::new("gamma", t(&|p| p.flight_path_rad * deg))],
        ),
    ];
    std::fs::write(
        dir.join("states.svg"),
        grid(&format!("{}: states", s.name), &panels, 2, 560.0, 230.0),
    )?;
    Ok(())
}

/// A terminal table of planner runs.
pub fn planner_table(rows: &[(&PlannerScenario, &PlannerRun)]) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{:<24} {:>8} {:>22} {:>9} {:>9} {:>9} {:>9} {:>9} {:>8} {:>7}",
        "planner scenario",
        "replans",
        "closest zone [m]",
        "xtrk [m]",
        "dz [m]",
        "bank max",
        "n max",
        "median ms",
        "p99 ms",
        "checks"
    );
    for (s, r) in rows {
        let mut times: Vec<f64> = r.replans.iter().map(|x| x.solve_time_s * 1000.0).collect();
        times.sort_by(f64::total_cmp);
        let closest = r
            .clearances
            .iter()
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map_or("-".to_string(), |c| format!("{} {:.0}", c.0, c.1));
        let passed = r.checks.iter().filter(|c| c.ok).count();
        let _ = writeln!(
            out,
            "{:<24} {:>8} {:>22} {:>9.2} {:>9.2} {:>9.3} {:>9.2} {:>9.3} {:>8.3} {:>7}",
            s.name,
            r.replans.len(),
            closest,
            r.final_cross_track_m,
            r.final_vertical_offset_m,
            r.max_bank_rad,
            r.max_load_factor,
            percentile(&times, 0.5),
            percentile(&times, 0.99),
            format!("{passed}/{}", r.checks.len())
        );
    }
    for (s, r) in rows {
        for c in r.checks.iter().filter(|c| !c.ok) {
            let _ = writeln!(out, "FAILED {}: {} — {}", s.name, c.what, c.detail);
        }
    }
    out
}

//! `vfrcas replay`: the DMS run over recorded traffic, as if it had been on board one of the
//! aircraft, and the search for close pairs in a recording (`--pairs`).
//!
//! A recording is a list of timed reports ([`vfrcas_formats::recording::Row`]): ADS-B JSON rows,
//! or a DAIDALUS `.daa` file turned into rows. The rows go through the same track table as the
//! live service (`vfrcas serve`), so that the same rules hold: out-of-order and duplicated
//! reports are dropped and counted, a track is used only while it is fresh, and the ownship's
//! own address is never an intruder. A DMS cycle runs at each time the ownship reports, with
//! the local frame centred on the ownship (interface.md) while the DMS holds no manoeuvre, and
//! fixed while it does, as in `serve`.

use std::collections::{BTreeMap, HashMap};

use crate::geodesy::Geodetic;
use crate::track::{TrackConfig, TrackStats, TrackTable};
use serde::Serialize;
use serde_json::Value;
use vfrcas_core::dms::{validate_state, DmsConfig, DmsError};
use vfrcas_formats::advise::{advised_report, intruder_report, CycleInput, Session};
use vfrcas_formats::feed::icao_id;
use vfrcas_formats::recording::Row;

/// Replay settings.
#[derive(Clone, Debug)]
pub struct ReplayConfig {
    /// The track table (stale timeout, range of the traffic given to the DMS).
    pub tracks: TrackConfig,
    /// The DMS.
    pub dms: DmsConfig,
    /// Traffic within this horizontal distance of the ownship is drawn in the plot, m.
    pub plot_radius_m: f64,
}

impl Default for ReplayConfig {
    fn default() -> Self {
        Self {
            tracks: TrackConfig::default(),
            dms: DmsConfig::default(),
            plot_radius_m: 15_000.0,
        }
    }
}

/// An advisory change, with where the ownship was.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AdvisoryEvent {
    /// Time of the cycle, s.
    pub t_s: f64,
    /// The advisory.
    pub ra: String,
    /// The intruder it serves (null when `ra` is `none`).
    pub intruder: Option<String>,
    /// The encounter with that intruder.
    pub encounter: Option<String>,
    /// Range to it, m.
    pub range_m: Option<f64>,
    /// Time to collision, s.
    pub time_to_collision_s: Option<f64>,
    /// The ownship's position in the plot frame (north, east about its first position), m.
    pub ownship_north_east_m: (f64, f64),
}

/// Cycles that could not run, by reason.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct Skipped {
    /// The ownship reported it was on the ground.
    pub on_ground: u64,
    /// The ownship's track lacked a fresh position, altitude or velocity.
    pub incomplete: u64,
    /// The DMS refused the cycle (its error is in the JSON line).
    pub dms_error: u64,
}

/// What a replay produced.
#[derive(Clone, Debug, Default)]
pub struct Timeline {
    /// The ownship's id.
    pub ownship: String,
    /// One `advise` output line per cycle (interface.md).
    pub lines: Vec<Value>,
    /// Advisory changes.
    pub events: Vec<AdvisoryEvent>,
    /// Cycles run.
    pub cycles: u64,
    /// Cycles not run.
    pub skipped: Skipped,
    /// Intruders left out of a cycle because the DMS's input limits reject them.
    pub implausible_intruders: u64,
    /// The track table's counters.
    pub tracks: TrackStats,
    /// The ownship's path in the plot frame, (north, east) m.
    pub ownship_path: Vec<(f64, f64)>,
    /// Each intruder's path while within the plot radius, (north, east) m, by id.
    pub traffic_paths: BTreeMap<String, Vec<(f64, f64)>>,
}

/// Why a replay could not run.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// The ownship is not in the recording.
    #[error("ownship '{wanted}' is not in the recording (aircraft there: {some})")]
    NoOwnship {
        /// What was asked for.
        wanted: String,
        /// Some of the ids present.
        some: String,
    },
    /// The DMS configuration is wrong.
    #[error(transparent)]
    Dms(#[from] DmsError),
}

/// Finds the ownship by ICAO address (hex) or callsign (case-insensitive), or by the name
/// that `names` gives it.
pub fn find_aircraft(
    rows: &[Row],
    wanted: &str,
    names: &HashMap<u32, String>,
) -> Result<u32, ReplayError> {
    let w = wanted.trim();
    if let Some((&icao, _)) = names.iter().find(|(_, n)| n.eq_ignore_ascii_case(w)) {
        return Ok(icao);
    }
    if let Some(icao) = vfrcas_formats::feed::parse_icao(w) {
        if rows.iter().any(|r| r.update.icao == icao) {
            return Ok(icao);
        }
    }
    if let Some(r) = rows.iter().find(|r| {
        r.update
            .callsign
            .as_deref()
            .is_some_and(|c| c.eq_ignore_ascii_case(w))
    }) {
        return Ok(r.update.icao);
    }
    let mut ids: Vec<String> = rows
        .iter()
        .map(|r| display_id(r.update.icao, names))
        .collect();
    ids.sort();
    ids.dedup();
    let n = ids.len();
    ids.truncate(8);
    Err(ReplayError::NoOwnship {
        wanted: w.into(),
        some: format!("{}{}", ids.join(", "), if n > 8 { ", ..." } else { "" }),
    })
}

fn display_id(icao: u32, names: &HashMap<u32, String>) -> String {
    names.get(&icao).cloned().unwrap_or_else(|| icao_id(icao))
}

/// Replays `rows` (in time order) with `ownship` as the equipped aircraft. `names` renames
/// aircraft (a `.daa` file's names); others are shown by ICAO address.
pub fn replay(
    rows: &[Row],
    ownship: u32,
    names: &HashMap<u32, String>,
    cfg: &ReplayConfig,
) -> Result<Timeline, ReplayError> {
    let mut session = Session::new(cfg.dms.clone())?;
    let mut table = TrackTable::new(TrackConfig {
        ownship_icao: Some(ownship),
        ..cfg.tracks.clone()
    });
    let mut tl = Timeline {
        ownship: display_id(ownship, names),
        ..Timeline::default()
    };
    let mut origin: Option<Geodetic> = None;
    let mut anchor: Option<Geodetic> = None;
    let mut last: Option<(String, Option<String>)> = None;
    let mut i = 0;
    while i < rows.len() {
        let t = rows[i].t_s;
        let mut own_reported = false;
        // Tracks not heard for the stale time go first, so that the table never fills up
        // with aircraft long gone.
        table.expire(t);
        while i < rows.len() && rows[i].t_s == t {
            let _ = table.update(&rows[i].update, t);
            own_reported |= rows[i].update.icao == ownship;
            i += 1;
        }
        if !own_reported {
            continue;
        }
        let Some(own) = table.get(ownship) else {
            tl.skipped.incomplete += 1;
            continue;
        };
        if own.on_ground {
            tl.skipped.on_ground += 1;
            continue;
        }
        let stale = cfg.tracks.stale_after_s;
        let Some((reference, state)) = own.geodetic().and_then(|anchor| {
            let s = own.state_at(t, anchor, stale)?;
            Some((Geodetic::from_local(s.pos_m.to_array(), anchor), s))
        }) else {
            tl.skipped.incomplete += 1;
            continue;
        };
        let origin = *origin.get_or_insert(reference);
        // As in `serve`: the frame follows the ownship while the DMS holds nothing tied to it.
        if anchor.is_none() || session.dms().is_idle() {
            anchor = Some(reference);
        }
        let anchor = anchor.unwrap_or(reference);
        let mut intruders = table.intruders(t, anchor);
        let before = intruders.len();
        intruders.retain(|x| validate_state(&x.id, &x.state, &cfg.dms.input).is_ok());
        tl.implausible_intruders += (before - intruders.len()) as u64;
        for x in &mut intruders {
            if let Some(icao) = vfrcas_formats::feed::parse_icao(&x.id) {
                x.id = display_id(icao, names);
            }
        }
        let here = reference.to_local(origin);
        tl.ownship_path.push((here[0], here[1]));
        let own_local = reference.to_local(anchor);
        let anchor_in_plot = anchor.to_local(origin);
        for x in &intruders {
            let p = x.state.pos_m;
            let rel = (p.x - own_local[0], p.y - own_local[1]);
            if rel.0.hypot(rel.1) <= cfg.plot_radius_m {
                tl.traffic_paths
                    .entry(x.id.clone())
                    .or_default()
                    .push((anchor_in_plot[0] + p.x, anchor_in_plot[1] + p.y));
            }
        }
        let ownship_state =
            vfrcas_core::traffic::AircraftState::new(own_local, state.vel_m_s.to_array());
        let input = CycleInput {
            t_s: t,
            ownship: ownship_state,
            intruders,
        };
        let v = session.answer_input(&input);
        if v.get("error").is_some() {
            tl.skipped.dms_error += 1;
        } else {
            tl.cycles += 1;
            let ra = v["advisory"]["ra"].as_str().unwrap_or("none").to_string();
            let who = v["advisory"]["intruder"].as_str().map(str::to_string);
            let now = (ra.clone(), who.clone());
            if last.as_ref() != Some(&now) && (last.is_some() || ra != "none") {
                let report = advised_report(&v);
                tl.events.push(AdvisoryEvent {
                    t_s: t,
                    ra,
                    intruder: who,
                    encounter: report.and_then(|r| r["encounter"].as_str().map(str::to_string)),
                    range_m: report.and_then(|r| r["range_m"].as_f64()),
                    time_to_collision_s: report.and_then(|r| r["time_to_collision_s"].as_f64()),
                    ownship_north_east_m: (here[0], here[1]),
                });
            }
            last = Some(now);
        }
        tl.lines.push(v);
    }
    tl.tracks = table.stats;
    Ok(tl)
}

/// Close-pair search settings.
#[derive(Clone, Debug, PartialEq)]
pub struct PairConfig {
    /// Pairs closer than this horizontally…, m.
    pub horizontal_m: f64,
    /// …and closer than this vertically at the same time, m.
    pub vertical_m: f64,
    /// Each aircraft's DMS is replayed from this long before the closest approach, s.
    pub before_s: f64,
    /// …to this long after it, s.
    pub after_s: f64,
}

impl Default for PairConfig {
    fn default() -> Self {
        Self {
            horizontal_m: 3.0 * vfrcas_core::geometry::NM_M,
            vertical_m: 1500.0 * vfrcas_core::geometry::FT_M,
            before_s: 180.0,
            after_s: 30.0,
        }
    }
}

/// What one aircraft of a pair would have been advised.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct SideReport {
    /// The aircraft whose DMS this is.
    pub ownship: String,
    /// DMS cycles run in the window.
    pub cycles: u64,
    /// First cycle with an advisory other than `none` against the other aircraft, s.
    pub first_advisory_t_s: Option<f64>,
    /// That advisory.
    pub first_ra: Option<String>,
    /// The encounter it was classified as.
    pub first_encounter: Option<String>,
    /// How long before the closest approach it came, s.
    pub lead_s: Option<f64>,
    /// Every advisory change, (t_s, ra).
    pub changes: Vec<(f64, String)>,
}

/// A pair of aircraft that came within the distances.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Pair {
    /// The two aircraft (ids in order).
    pub a: String,
    /// The second aircraft.
    pub b: String,
    /// Their callsigns, when known.
    pub callsigns: (Option<String>, Option<String>),
    /// ICAO addresses.
    #[serde(skip)]
    pub icao: (u32, u32),
    /// The time of the smallest horizontal distance while within both distances, s.
    pub t_cpa_s: f64,
    /// That horizontal distance, m.
    pub horizontal_m: f64,
    /// The vertical distance then, m.
    pub vertical_m: f64,
    /// The first and last times within both distances, s.
    pub within_s: (f64, f64),
    /// What each aircraft's DMS would have advised.
    pub advised: Vec<SideReport>,
}

/// Every pair of airborne aircraft that reported, in the same second, positions closer than
/// `horizontal_m` and altitudes closer than `vertical_m`: the geometry only (see
/// [`advise_pairs`]). Sorted by the time of closest approach. Times are taken to the whole
/// second (each aircraft's first position report in it), so that recordings timed to the
/// millisecond (SBS-1 logs, Beast captures) pair up too; the OpenSky rows are timed to the
/// second already. Within a second an aircraft at 250 m/s moves up to 250 m.
pub fn find_pairs(rows: &[Row], cfg: &PairConfig, names: &HashMap<u32, String>) -> Vec<Pair> {
    let mut found: HashMap<(u32, u32), Pair> = HashMap::new();
    let mut callsign: HashMap<u32, String> = HashMap::new();
    let mut i = 0;
    let mut now: Vec<(u32, Geodetic)> = Vec::new();
    while i < rows.len() {
        let t = rows[i].t_s.floor();
        now.clear();
        while i < rows.len() && rows[i].t_s.floor() == t {
            let u = &rows[i].update;
            if let Some(c) = &u.callsign {
                callsign.insert(u.icao, c.clone());
            }
            if let (Some((lat, lon)), Some(alt), false) =
                (u.lat_lon_deg, u.altitude_m, u.on_ground.unwrap_or(false))
            {
                // One position per aircraft per second: a duplicated row counts once.
                if !now.iter().any(|(icao, _)| *icao == u.icao) {
                    now.push((
                        u.icao,
                        Geodetic {
                            lat_deg: lat,
                            lon_deg: lon,
                            alt_m: alt,
                        },
                    ));
                }
            }
            i += 1;
        }
        for (k, (ia, ga)) in now.iter().enumerate() {
            for (ib, gb) in &now[k + 1..] {
                let dv = (ga.alt_m - gb.alt_m).abs();
                // Altitudes come in 25 ft steps: a difference equal to the limit (1500 ft) is
                // not within it, whichever way the ft-to-m conversion rounds.
                if dv + 1e-6 >= cfg.vertical_m {
                    continue;
                }
                let d = gb.to_local(*ga);
                let dh = d[0].hypot(d[1]);
                if dh >= cfg.horizontal_m {
                    continue;
                }
                let key = if ia < ib { (*ia, *ib) } else { (*ib, *ia) };
                let p = found.entry(key).or_insert_with(|| Pair {
                    a: display_id(key.0, names),
                    b: display_id(key.1, names),
                    icao: key,
                    t_cpa_s: t,
                    horizontal_m: f64::INFINITY,
                    within_s: (t, t),
                    ..Pair::default()
                });
                p.within_s.1 = t;
                if dh < p.horizontal_m {
                    (p.horizontal_m, p.vertical_m, p.t_cpa_s) = (dh, dv, t);
                }
            }
        }
    }
    let mut pairs: Vec<Pair> = found
        .into_values()
        .map(|mut p| {
            p.callsigns = (
                callsign.get(&p.icao.0).cloned(),
                callsign.get(&p.icao.1).cloned(),
            );
            p
        })
        .collect();
    pairs.sort_by(|x, y| x.t_cpa_s.total_cmp(&y.t_cpa_s).then(x.a.cmp(&y.a)));
    pairs
}

/// Runs each aircraft's DMS over the pair's window with the other aircraft as its only
/// traffic, and fills in [`Pair::advised`].
pub fn advise_pairs(
    rows: &[Row],
    pairs: &mut [Pair],
    cfg: &PairConfig,
    replay_cfg: &ReplayConfig,
    names: &HashMap<u32, String>,
) -> Result<(), ReplayError> {
    for p in pairs.iter_mut() {
        let (lo, hi) = (p.t_cpa_s - cfg.before_s, p.t_cpa_s + cfg.after_s);
        let start = rows.partition_point(|r| r.t_s < lo);
        let end = rows.partition_point(|r| r.t_s <= hi);
        let window: Vec<Row> = rows[start..end]
            .iter()
            .filter(|r| r.update.icao == p.icao.0 || r.update.icao == p.icao.1)
            .cloned()
            .collect();
        p.advised.clear();
        for (own, other) in [(p.icao.0, p.icao.1), (p.icao.1, p.icao.0)] {
            let tl = replay(&window, own, names, replay_cfg)?;
            let other_id = display_id(other, names);
            let first = tl
                .events
                .iter()
                .find(|e| e.ra != "none" && e.intruder.as_deref() == Some(other_id.as_str()));
            p.advised.push(SideReport {
                ownship: tl.ownship.clone(),
                cycles: tl.cycles,
                first_advisory_t_s: first.map(|e| e.t_s),
                first_ra: first.map(|e| e.ra.clone()),
                first_encounter: first.and_then(|e| e.encounter.clone()),
                lead_s: first.map(|e| p.t_cpa_s - e.t_s),
                changes: tl.events.iter().map(|e| (e.t_s, e.ra.clone())).collect(),
            });
        }
    }
    Ok(())
}

/// A `.daa` file as replay rows. Each aircraft gets a made-up address (its place in the file,
/// from 1) and keeps its name through `names`; local (Euclidean) positions are placed about
/// 0 N 0 E, which changes nothing the DMS sees (it works about the ownship).
pub fn daa_rows(file: &vfrcas_formats::daa::DaaFile) -> (Vec<Row>, HashMap<u32, String>) {
    let origin = Geodetic {
        lat_deg: 0.0,
        lon_deg: 0.0,
        alt_m: 0.0,
    };
    let mut rows = Vec::new();
    let mut names = HashMap::new();
    for (k, track) in file.aircraft.iter().enumerate() {
        let icao = k as u32 + 1;
        names.insert(icao, track.name.clone());
        for s in &track.samples {
            let g = match s.pos {
                vfrcas_formats::daa::Position::Geodetic {
                    lat_deg,
                    lon_deg,
                    alt_m,
                } => Geodetic {
                    lat_deg,
                    lon_deg,
                    alt_m,
                },
                vfrcas_formats::daa::Position::Local {
                    north_m,
                    east_m,
                    up_m,
                } => Geodetic::from_local([north_m, east_m, up_m], origin),
            };
            let (trk, gs, vs) = vfrcas_formats::daa::trk_gs_vs_from_velocity(s.vel_m_s());
            rows.push(Row {
                t_s: s.t_s,
                update: vfrcas_formats::feed::Update {
                    icao,
                    lat_lon_deg: Some((g.lat_deg, g.lon_deg)),
                    altitude_m: Some(g.alt_m),
                    // A .daa file's altitudes are all of one kind: the same for every aircraft.
                    altitude_is_geometric: true,
                    ground_speed_m_s: Some(gs),
                    track_rad: Some(trk),
                    vertical_rate_m_s: Some(vs),
                    callsign: None,
                    on_ground: Some(false),
                    category: None,
                },
            });
        }
    }
    // Stable: at one time, rows keep the file's order (the ownship first).
    rows.sort_by(|a, b| a.t_s.total_cmp(&b.t_s));
    (rows, names)
}

/// The advisory timeline as CSV: one row per cycle.
pub fn timeline_csv(tl: &Timeline) -> String {
    let mut out = String::from(
        "t_s,ra,intruder,encounter,range_m,closure_rate_m_s,time_to_collision_s,manoeuvre,intruders\n",
    );
    let num = |v: &Value| v.as_f64().map_or(String::new(), |x| format!("{x:.3}"));
    for v in &tl.lines {
        if v.get("error").is_some() {
            continue;
        }
        let who = v["advisory"]["intruder"].as_str();
        let list = v["intruders"].as_array();
        let report = advised_report(v);
        let field = |k: &str| report.map_or(String::new(), |r| num(&r[k]));
        out += &format!(
            "{},{},{},{},{},{},{},{},{}\n",
            v["t_s"],
            v["advisory"]["ra"].as_str().unwrap_or(""),
            who.unwrap_or(""),
            report.and_then(|r| r["encounter"].as_str()).unwrap_or(""),
            field("range_m"),
            field("closure_rate_m_s"),
            field("time_to_collision_s"),
            v["manoeuvre"]["kind"].as_str().unwrap_or(""),
            list.map_or(0, Vec::len),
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
            .lines
            .iter()
            .map(|v| {
                let r = intruder_report(v, id).and_then(|r| r["range_m"].as_f64());
                (
                    v["t_s"].as_f64().unwrap_or(f64::NAN) - t0,
                    r.unwrap_or(f64::NAN),
                )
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
    tl.lines
        .first()
        .and_then(|v| v["t_s"].as_f64())
        .unwrap_or(0.0)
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

/// A table of the pairs, for the terminal.
pub fn pairs_table(pairs: &[Pair]) -> String {
    let mut out = format!(
        "{:<8} {:<8} {:>10} {:>8} {:>7}  {:<42} {:<42}\n",
        "a", "b", "t_cpa_s", "hmd_m", "vmd_m", "a advised (lead s)", "b advised (lead s)"
    );
    let side = |s: Option<&SideReport>| match s {
        Some(SideReport {
            first_ra: Some(ra),
            first_encounter,
            lead_s: Some(lead),
            ..
        }) => format!(
            "{ra} {} ({lead:.0})",
            first_encounter.as_deref().unwrap_or("")
        ),
        Some(s) if s.cycles == 0 => "no cycle (on ground or no velocity)".into(),
        Some(_) => "none".into(),
        None => String::new(),
    };
    for p in pairs {
        out += &format!(
            "{:<8} {:<8} {:>10.0} {:>8.0} {:>7.0}  {:<42} {:<42}\n",
            p.a,
            p.b,
            p.t_cpa_s,
            p.horizontal_m,
            p.vertical_m,
            side(p.advised.first()),
            side(p.advised.get(1))
        );
    }
    out
}

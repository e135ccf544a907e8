//! The DMS over a recording's timeline, as if it had been on board the ownship: the rows
//! through the track table, a cycle at each time the ownship reports.

use std::collections::{BTreeMap, HashMap};

use serde::Serialize;
use serde_json::Value;
use vfrcas_core::class::AircraftClass;
use vfrcas_core::dms::advise::Ra;
use vfrcas_core::dms::{DmsConfig, DmsError};
use vfrcas_core::traffic::Category;
use vfrcas_formats::feed::icao_id;
use vfrcas_formats::recording::Row;

use crate::cycle::{cycle_input, Advice, Engine, Report};
use crate::frame::{Anchor, Frame, Local, Plot};
use crate::geodesy::Geodetic;
use crate::track::{TrackConfig, TrackStats, TrackTable};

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
    /// The intruder's position in the plot frame, m (null when `ra` is `none`).
    pub intruder_north_east_m: Option<(f64, f64)>,
}

/// A point of a path in the plot frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathPoint {
    /// Time, s.
    pub t_s: f64,
    /// North of the ownship's first position, m.
    pub north_m: f64,
    /// East of it, m.
    pub east_m: f64,
    /// Which flight of the aircraft it belongs to: counts up each time it was seen on the
    /// ground between two points (the ownship; intruders on the ground are not traffic).
    pub flight: u32,
}

/// The ownship's category, class and stall speed as the replay flew it: the configured ones,
/// with what its rows tell (`OwnshipConfig::set_class`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct OwnshipKind {
    /// Its category for the rules of the air.
    pub category: Category,
    /// Its class, when its rows tell it.
    pub class: Option<AircraftClass>,
    /// The level stall speed its turns were planned with, m/s.
    pub stall_speed_m_s: f64,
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
    /// What the replay took the ownship for.
    pub ownship_kind: OwnshipKind,
    /// One `advise` output line per cycle (interface.md).
    pub lines: Vec<Value>,
    /// The same cycles, typed: what the tables, the plot and the events are made of.
    pub records: Vec<CycleRecord>,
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
    /// The ownship's path in the plot frame, one point a cycle.
    pub ownship_path: Vec<PathPoint>,
    /// Each intruder's path while within the plot radius, by id.
    pub traffic_paths: BTreeMap<String, Vec<PathPoint>>,
}

/// One cycle of a replay, typed.
#[derive(Clone, Debug, PartialEq)]
pub struct CycleRecord {
    /// Time of the cycle, s.
    pub t_s: f64,
    /// What the DMS advised (`None`: it refused the cycle; its error is in the line).
    pub advice: Option<Advice>,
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
    /// The ownship's name is the callsign of more than one aircraft.
    #[error("ownship '{wanted}' is the callsign of {count} aircraft: {candidates}; give one ICAO address")]
    AmbiguousOwnship {
        /// What was asked for.
        wanted: String,
        /// How many aircraft used that callsign.
        count: usize,
        /// Their ICAO addresses, each with the callsigns it used.
        candidates: String,
    },
    /// The DMS configuration is wrong.
    #[error(transparent)]
    Dms(#[from] DmsError),
}

/// Finds the ownship by ICAO address (hex) or callsign (case-insensitive), or by the name
/// that `names` gives it. A callsign that more than one aircraft used (`Glider`, say) is
/// refused with the list of them.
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
    let mut used: BTreeMap<u32, Vec<&str>> = BTreeMap::new();
    for r in rows {
        if let Some(c) = r.update.callsign.as_deref() {
            let seen = used.entry(r.update.icao).or_default();
            if !seen.contains(&c) {
                seen.push(c);
            }
        }
    }
    let matching: Vec<(&u32, &Vec<&str>)> = used
        .iter()
        .filter(|(_, cs)| cs.iter().any(|c| c.eq_ignore_ascii_case(w)))
        .collect();
    match matching[..] {
        [(icao, _)] => return Ok(*icao),
        [] => {}
        _ => {
            let candidates: Vec<String> = matching
                .iter()
                .map(|(icao, cs)| format!("{} ({})", display_id(**icao, names), cs.join(", ")))
                .collect();
            return Err(ReplayError::AmbiguousOwnship {
                wanted: w.into(),
                count: candidates.len(),
                candidates: candidates.join("; "),
            });
        }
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

pub(crate) fn display_id(icao: u32, names: &HashMap<u32, String>) -> String {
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
    let mut dms = cfg.dms.clone();
    // The ownship's kind, when its rows tell it (its aircraft type, its emitter category):
    // its category for the rules, and the floor of its stall speed
    let own_rows = || rows.iter().filter(|r| r.update.icao == ownship);
    let category = own_rows().find_map(|r| r.update.category);
    let class = own_rows().find_map(|r| r.update.class);
    dms.ownship.set_class(category, class);
    let ownship_kind = OwnshipKind {
        category: dms.ownship.category,
        class,
        stall_speed_m_s: dms.ownship.limits.stall_speed_m_s,
    };
    let mut engine = Engine::new(dms)?;
    let mut flight = 0;
    let mut was_on_ground = false;
    let mut table = TrackTable::new(TrackConfig {
        ownship_icao: Some(ownship),
        ..cfg.tracks.clone()
    });
    let mut tl = Timeline {
        ownship: display_id(ownship, names),
        ownship_kind,
        ..Timeline::default()
    };
    let mut plot: Option<Frame<Plot>> = None;
    let mut anchor = Anchor::new();
    let mut last: Option<(Ra, Option<String>)> = None;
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
            was_on_ground = true;
            continue;
        }
        if std::mem::take(&mut was_on_ground) && !tl.ownship_path.is_empty() {
            flight += 1;
        }
        let Some((reference, vel)) = own.position_at(t, cfg.tracks.stale_after_s) else {
            tl.skipped.incomplete += 1;
            continue;
        };
        let plot = *plot.get_or_insert(Frame::at(reference));
        // As in `serve`: the frame follows the ownship while the DMS holds nothing tied to it.
        let frame = anchor.frame(reference, engine.dms());
        let (mut input, implausible) =
            cycle_input(&table, t, frame, reference, vel, 0.0, &cfg.dms.input);
        tl.implausible_intruders += implausible;
        for x in &mut input.intruders {
            if let Some(icao) = vfrcas_formats::feed::parse_icao(&x.id) {
                x.id = display_id(icao, names);
            }
        }
        let here = plot.to_local(reference);
        let point = |(north_m, east_m): (f64, f64), flight| PathPoint {
            t_s: t,
            north_m,
            east_m,
            flight,
        };
        tl.ownship_path.push(point(here.north_east_m(), flight));
        let own_local = frame.to_local(reference);
        let mut placed: HashMap<&str, (f64, f64)> = HashMap::new();
        for x in &input.intruders {
            let p = Local::new(x.state.pos_m.to_array());
            let at = plot.place(frame, p).north_east_m();
            placed.insert(&x.id, at);
            if p.horizontal_distance_m(own_local) <= cfg.plot_radius_m {
                tl.traffic_paths
                    .entry(x.id.clone())
                    .or_default()
                    .push(point(at, 0));
            }
        }
        let answer = engine.run(&input);
        match &answer.result {
            Err(_) => tl.skipped.dms_error += 1,
            Ok(a) => {
                tl.cycles += 1;
                let now = a.key();
                if last.as_ref() != Some(&now) && (last.is_some() || a.ra != Ra::None) {
                    let report = a.advised();
                    tl.events.push(AdvisoryEvent {
                        t_s: t,
                        ra: a.ra.name().to_string(),
                        intruder: a.intruder.clone(),
                        encounter: report.map(|r| r.encounter().name().to_string()),
                        range_m: report.and_then(Report::range_m),
                        time_to_collision_s: report.and_then(Report::time_to_collision_s),
                        ownship_north_east_m: here.north_east_m(),
                        intruder_north_east_m: a
                            .intruder
                            .as_deref()
                            .and_then(|id| placed.get(id).copied()),
                    });
                }
                last = Some(now);
            }
        }
        tl.records.push(CycleRecord {
            t_s: answer.t_s,
            advice: answer.result.ok(),
        });
        tl.lines.push(answer.line);
    }
    tl.tracks = table.stats;
    Ok(tl)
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
                    class: None,
                },
            });
        }
    }
    // Stable: at one time, rows keep the file's order (the ownship first).
    rows.sort_by(|a, b| a.t_s.total_cmp(&b.t_s));
    (rows, names)
}

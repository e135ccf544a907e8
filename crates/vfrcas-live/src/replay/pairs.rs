//! Close pairs in a recording (`vfrcas replay --pairs`): the geometry, then what each
//! aircraft's DMS would have advised about the other.

use std::collections::HashMap;

use serde::Serialize;
use vfrcas_core::class::AircraftClass;
use vfrcas_formats::recording::Row;

use crate::geodesy::Geodetic;
use crate::replay::plot::{encounter_svg, PlotConfig};
use crate::replay::timeline::{display_id, replay, ReplayConfig, ReplayError, Timeline};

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
    /// A pair that comes within the distances again after having been apart (or out of
    /// sight) for longer than this starts a new episode, s.
    pub apart_s: f64,
}

impl Default for PairConfig {
    fn default() -> Self {
        Self {
            horizontal_m: 3.0 * vfrcas_core::geometry::NM_M,
            vertical_m: 1500.0 * vfrcas_core::geometry::FT_M,
            before_s: 180.0,
            after_s: 30.0,
            apart_s: 120.0,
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

/// One airborne encounter episode of a pair of aircraft: a time they came within the
/// distances (a pair may have several).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Pair {
    /// The two aircraft (ids in order).
    pub a: String,
    /// The second aircraft.
    pub b: String,
    /// Which episode of this pair it is, from 1.
    pub episode: u32,
    /// Their callsigns at the closest approach (the last one each sent by then, or the first
    /// one after it when it had sent none), when known.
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

/// Every airborne encounter episode: two aircraft, both airborne, that reported in the same
/// second positions within `horizontal_m` and altitudes within `vertical_m` (both limits
/// included); a new episode of a pair starts when it comes within them again after
/// `apart_s` without. The geometry only (see [`advise_pairs`]). Sorted by the time of closest
/// approach. An aircraft is on the ground from a row saying `onground` true until one saying
/// false (a row that says nothing keeps the last word). Times are taken to the whole second
/// (each aircraft's first position report in it), so that recordings timed to the
/// millisecond (SBS-1 logs, Beast captures) pair up too; the OpenSky rows are timed to the
/// second already. Within a second an aircraft at 250 m/s moves up to 250 m.
pub fn find_pairs(rows: &[Row], cfg: &PairConfig, names: &HashMap<u32, String>) -> Vec<Pair> {
    let mut open: HashMap<(u32, u32), Pair> = HashMap::new();
    let mut done: Vec<Pair> = Vec::new();
    let mut episodes: HashMap<(u32, u32), u32> = HashMap::new();
    let mut callsigns: HashMap<u32, Vec<(f64, String)>> = HashMap::new();
    let mut on_ground: HashMap<u32, bool> = HashMap::new();
    let mut classes: HashMap<u32, AircraftClass> = HashMap::new();
    let mut i = 0;
    let mut now: Vec<(u32, Geodetic)> = Vec::new();
    while i < rows.len() {
        let t = rows[i].t_s.floor();
        now.clear();
        while i < rows.len() && rows[i].t_s.floor() == t {
            let u = &rows[i].update;
            if let Some(c) = &u.callsign {
                let seen = callsigns.entry(u.icao).or_default();
                if seen.last().map(|(_, s)| s) != Some(c) {
                    seen.push((t, c.clone()));
                }
            }
            if let Some(g) = u.on_ground {
                on_ground.insert(u.icao, g);
            }
            if let Some(c) = u.class {
                classes.insert(u.icao, c);
            }
            // a surface vehicle (emitter category C1, C2) never flies
            let airborne = !on_ground.get(&u.icao).copied().unwrap_or(false)
                && !classes.get(&u.icao).is_some_and(|c| c.is_surface_vehicle());
            if let (Some((lat, lon)), Some(alt), true) = (u.lat_lon_deg, u.altitude_m, airborne) {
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
                // within it, whichever way the ft-to-m conversion rounds.
                if dv > cfg.vertical_m + 1e-6 {
                    continue;
                }
                let d = gb.to_local(*ga);
                let dh = d[0].hypot(d[1]);
                if dh > cfg.horizontal_m {
                    continue;
                }
                let key = if ia < ib { (*ia, *ib) } else { (*ib, *ia) };
                if open
                    .get(&key)
                    .is_some_and(|p| t - p.within_s.1 > cfg.apart_s)
                {
                    done.extend(open.remove(&key));
                }
                let p = open.entry(key).or_insert_with(|| {
                    let n = episodes.entry(key).or_insert(0);
                    *n += 1;
                    Pair {
                        a: display_id(key.0, names),
                        b: display_id(key.1, names),
                        episode: *n,
                        icao: key,
                        t_cpa_s: t,
                        horizontal_m: f64::INFINITY,
                        within_s: (t, t),
                        ..Pair::default()
                    }
                });
                p.within_s.1 = t;
                if dh < p.horizontal_m {
                    (p.horizontal_m, p.vertical_m, p.t_cpa_s) = (dh, dv, t);
                }
            }
        }
    }
    done.extend(open.into_values());
    let at = |icao: u32, t: f64| {
        let seen = callsigns.get(&icao)?;
        let k = seen.partition_point(|(ts, _)| *ts <= t);
        seen.get(k.saturating_sub(1)).map(|(_, c)| c.clone())
    };
    for p in &mut done {
        p.callsigns = (at(p.icao.0, p.t_cpa_s), at(p.icao.1, p.t_cpa_s));
    }
    done.sort_by(|x, y| {
        x.t_cpa_s
            .total_cmp(&y.t_cpa_s)
            .then(x.a.cmp(&y.a))
            .then(x.b.cmp(&y.b))
    });
    done
}

/// The rows of the two aircraft of `p` from `before_s` before its closest approach to
/// `after_s` after it.
fn window_rows(rows: &[Row], p: &Pair, cfg: &PairConfig) -> Vec<Row> {
    let (lo, hi) = (p.t_cpa_s - cfg.before_s, p.t_cpa_s + cfg.after_s);
    let start = rows.partition_point(|r| r.t_s < lo);
    let end = rows.partition_point(|r| r.t_s <= hi);
    rows[start..end]
        .iter()
        .filter(|r| r.update.icao == p.icao.0 || r.update.icao == p.icao.1)
        .cloned()
        .collect()
}

/// The plot of one encounter episode, seen from its first aircraft (`a`) with the other as
/// its only traffic, over the window [`advise_pairs`] replays.
pub fn pair_svg(
    rows: &[Row],
    p: &Pair,
    cfg: &PairConfig,
    replay_cfg: &ReplayConfig,
    names: &HashMap<u32, String>,
    plots: &PlotConfig,
) -> Result<String, ReplayError> {
    let window = window_rows(rows, p, cfg);
    let tl: Timeline = replay(&window, p.icao.0, names, replay_cfg)?;
    let head = format!(
        "{} ({}) and {} ({}), episode {}: closest {:.0} m / {:.0} m at t {:.0} s",
        p.a,
        p.callsigns.0.as_deref().unwrap_or("-"),
        p.b,
        p.callsigns.1.as_deref().unwrap_or("-"),
        p.episode,
        p.horizontal_m,
        p.vertical_m,
        p.t_cpa_s
    );
    let span = (p.t_cpa_s - cfg.before_s, p.t_cpa_s + cfg.after_s);
    Ok(encounter_svg(&tl, span, &head, plots))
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
        let window = window_rows(rows, p, cfg);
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

/// A table of the pairs, for the terminal.
pub fn pairs_table(pairs: &[Pair]) -> String {
    let mut out = format!(
        "{:<8} {:<8} {:>3} {:>10} {:>8} {:>7}  {:<42} {:<42}\n",
        "a", "b", "ep", "t_cpa_s", "hmd_m", "vmd_m", "a advised (lead s)", "b advised (lead s)"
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
            "{:<8} {:<8} {:>3} {:>10.0} {:>8.0} {:>7.0}  {:<42} {:<42}\n",
            p.a,
            p.b,
            p.episode,
            p.t_cpa_s,
            p.horizontal_m,
            p.vertical_m,
            side(p.advised.first()),
            side(p.advised.get(1))
        );
    }
    out
}

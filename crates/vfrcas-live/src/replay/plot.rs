//! A replay's plots: the traffic seen from above and the range to each intruder that drew an
//! advisory, for the whole replay (an overview, its advisory episodes numbered) or for one
//! time window (one episode, its advisory changes numbered). Long labels go in a numbered list
//! beside the map; a path breaks where the aircraft was not heard for more than
//! [`PlotConfig::gap_s`] and between separate flights.

use vfrcas_plot::{grid, Chart, LineStyle, Marker, MarkerShape, Series};

use crate::cycle::Report;
use crate::replay::timeline::{AdvisoryEvent, PathPoint, Timeline};

/// Plot settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlotConfig {
    /// A path breaks where two of its points are further apart than this, s.
    pub gap_s: f64,
    /// An advisory within this long of the end of the last episode belongs to it, s.
    pub apart_s: f64,
    /// An episode's plot starts this long before its first advisory, s.
    pub before_s: f64,
    /// …and ends this long after it was clear, s.
    pub after_s: f64,
}

impl Default for PlotConfig {
    fn default() -> Self {
        Self {
            gap_s: 20.0,
            apart_s: 120.0,
            before_s: 60.0,
            after_s: 30.0,
        }
    }
}

/// An advisory episode: from an advisory against traffic to clear of it, advisories less than
/// [`PlotConfig::apart_s`] apart counted as one.
#[derive(Clone, Debug, PartialEq)]
pub struct Episode {
    /// Time of its first advisory, s.
    pub start_s: f64,
    /// Time it was clear (or the replay's last cycle), s.
    pub end_s: f64,
    /// The intruders it served, in order.
    pub intruders: Vec<String>,
    /// Its advisory changes (indices into [`Timeline::events`]).
    pub events: Vec<usize>,
}

/// The timeline's advisory episodes, in time order.
pub fn advisory_episodes(tl: &Timeline, cfg: &PlotConfig) -> Vec<Episode> {
    let last_t = tl.records.last().map_or(0.0, |c| c.t_s);
    let mut out: Vec<Episode> = Vec::new();
    let mut open = false;
    for (k, e) in tl.events.iter().enumerate() {
        match (&e.intruder, out.last_mut()) {
            (None, Some(ep)) if open => {
                ep.end_s = e.t_s;
                ep.events.push(k);
                open = false;
            }
            (None, _) => {}
            (Some(who), Some(ep)) if open || e.t_s - ep.end_s <= cfg.apart_s => {
                if !ep.intruders.contains(who) {
                    ep.intruders.push(who.clone());
                }
                ep.events.push(k);
                (ep.end_s, open) = (last_t.max(e.t_s), true);
            }
            (Some(who), _) => {
                out.push(Episode {
                    start_s: e.t_s,
                    end_s: last_t.max(e.t_s),
                    intruders: vec![who.clone()],
                    events: vec![k],
                });
                open = true;
            }
        }
    }
    out
}

/// A path's points within `[t0, t1]` as (east, north), with a break (NaN) wherever two points
/// are more than `gap_s` apart or of different flights.
pub fn path_points(path: &[PathPoint], (t0, t1): (f64, f64), gap_s: f64) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let mut last: Option<&PathPoint> = None;
    for p in path.iter().filter(|p| p.t_s >= t0 && p.t_s <= t1) {
        if last.is_some_and(|l| p.t_s - l.t_s > gap_s || p.flight != l.flight) {
            out.push((f64::NAN, f64::NAN));
        }
        out.push((p.east_m, p.north_m));
        last = Some(p);
    }
    out
}

fn shape(ra: &str) -> MarkerShape {
    if ra == "none" {
        MarkerShape::Circle
    } else {
        MarkerShape::Triangle
    }
}

/// The range at `t_s` to `id`, from the cycle record of that time.
fn range_at(tl: &Timeline, t_s: f64, id: &str) -> Option<f64> {
    let k = tl.records.partition_point(|c| c.t_s < t_s);
    let c = tl.records.get(k).filter(|c| c.t_s == t_s)?;
    c.advice.as_ref()?.report(id).and_then(Report::range_m)
}

/// What a plot marks: a number, where, and the note that says what it is.
struct Mark<'a> {
    number: usize,
    event: &'a AdvisoryEvent,
    note: String,
}

/// The overview: the whole replay, each advisory episode numbered.
pub fn traffic_svg(tl: &Timeline, title: &str, cfg: &PlotConfig) -> String {
    let t0 = tl.records.first().map_or(0.0, |c| c.t_s);
    let t1 = tl.records.last().map_or(0.0, |c| c.t_s);
    let marks: Vec<Mark> = advisory_episodes(tl, cfg)
        .iter()
        .enumerate()
        .map(|(k, ep)| Mark {
            number: k + 1,
            event: &tl.events[ep.events[0]],
            note: format!(
                "{}: t+{:.0} to {:.0} s, {} vs {}",
                k + 1,
                ep.start_s - t0,
                ep.end_s - t0,
                tl.events[ep.events[0]].ra,
                ep.intruders.join(" ")
            ),
        })
        .collect();
    let head = format!("{title}: traffic around {} and its advisories", tl.ownship);
    window_svg(tl, (t0, t1), &marks, &head, cfg)
}

/// One time window `[t0, t1]` of the replay, with `marks` numbered.
fn window_svg(
    tl: &Timeline,
    (t0, t1): (f64, f64),
    marks: &[Mark],
    head: &str,
    cfg: &PlotConfig,
) -> String {
    let mut map = Chart::new(
        format!("seen from above, about {}'s first position", tl.ownship),
        "east [m]",
        "north [m]",
    );
    map.equal_aspect = true;
    map.series.push(
        Series::new(
            format!("{} (ownship)", tl.ownship),
            path_points(&tl.ownship_path, (t0, t1), cfg.gap_s),
        )
        .colour(0),
    );
    let in_window = |e: &&AdvisoryEvent| e.t_s >= t0 && e.t_s <= t1;
    let mut advised: Vec<&str> = tl
        .events
        .iter()
        .filter(in_window)
        .filter_map(|e| e.intruder.as_deref())
        .collect();
    advised.sort();
    advised.dedup();
    // The ownship is the first colour, the advised intruders the next six, the rest grey.
    let colour = |id: &str| advised.iter().position(|a| *a == id).map(|k| 1 + k % 6);
    for (id, path) in &tl.traffic_paths {
        let pts = path_points(path, (t0, t1), cfg.gap_s);
        if pts.is_empty() {
            continue;
        }
        map.series.push(match colour(id) {
            Some(c) => Series::new(id.clone(), pts)
                .style(LineStyle::Dashed)
                .colour(c),
            None => Series::new("", pts).style(LineStyle::Dotted).colour(7),
        });
    }
    // Each advised intruder where it first drew an advisory: seen even when it is parked
    // (a path that does not move draws nothing).
    for id in &advised {
        let first = tl.events.iter().filter(in_window).find_map(|e| {
            (e.intruder.as_deref() == Some(*id))
                .then_some(e.intruder_north_east_m)
                .flatten()
        });
        if let Some((n, e)) = first {
            map.markers.push(Marker::new(e, n, *id, MarkerShape::Cross));
        }
    }
    if let Some(p) = tl.ownship_path.iter().find(|p| p.t_s >= t0 && p.t_s <= t1) {
        map.markers.push(Marker::new(
            p.east_m,
            p.north_m,
            "start",
            MarkerShape::Square,
        ));
    }
    let mut range = Chart::new(
        "range to each intruder that drew an advisory (numbered as beside the map)",
        format!("t - {t0:.0} [s]"),
        "range [m]",
    );
    for id in &advised {
        let mut pts = Vec::new();
        let mut last: Option<f64> = None;
        for c in tl.records.iter().filter(|c| c.t_s >= t0 && c.t_s <= t1) {
            if last.is_some_and(|l| c.t_s - l > cfg.gap_s) {
                pts.push((f64::NAN, f64::NAN));
            }
            let r = c.advice.as_ref().and_then(|a| a.report(id));
            pts.push((c.t_s - t0, r.and_then(Report::range_m).unwrap_or(f64::NAN)));
            last = Some(c.t_s);
        }
        range
            .series
            .push(Series::new(*id, pts).colour(colour(id).unwrap_or(7)));
    }
    let mut served: Option<&str> = None;
    for m in marks {
        let ev = m.event;
        let (n, e) = ev.ownship_north_east_m;
        map.markers
            .push(Marker::new(e, n, m.number.to_string(), shape(&ev.ra)));
        map.notes.push(m.note.clone());
        // A clear is drawn at the range to the intruder it clears, when that is known; never
        // at 0.
        let who = ev.intruder.as_deref().or(served);
        let y = match &ev.intruder {
            Some(_) => ev.range_m,
            None => who.and_then(|id| range_at(tl, ev.t_s, id)),
        };
        served = ev.intruder.as_deref().or(served);
        if let Some(y) = y {
            range.markers.push(Marker::new(
                ev.t_s - t0,
                y,
                m.number.to_string(),
                shape(&ev.ra),
            ));
        }
    }
    grid(head, &[map, range], 1, 900.0, 560.0)
}

/// One time window `[t0, t1]` of the replay (an encounter of `--pairs`), each advisory change
/// in it numbered.
pub fn encounter_svg(tl: &Timeline, (t0, t1): (f64, f64), head: &str, cfg: &PlotConfig) -> String {
    let marks: Vec<Mark> = tl
        .events
        .iter()
        .filter(|e| e.t_s >= t0 && e.t_s <= t1)
        .enumerate()
        .map(|(j, e)| Mark {
            number: j + 1,
            event: e,
            note: change_note(j + 1, e, t0),
        })
        .collect();
    window_svg(tl, (t0, t1), &marks, head, cfg)
}

fn change_note(number: usize, e: &AdvisoryEvent, t0: f64) -> String {
    let what = match &e.intruder {
        Some(who) => format!(
            "{} {who} {}{}",
            e.ra,
            e.encounter.as_deref().unwrap_or(""),
            e.range_m.map_or(String::new(), |r| format!(" {r:.0} m"))
        ),
        None => "clear".into(),
    };
    format!("{number}: t+{:.0} s {what}", e.t_s - t0)
}

/// One plot per advisory episode: `(episode, svg)`, its advisory changes numbered.
pub fn episode_svgs(tl: &Timeline, title: &str, cfg: &PlotConfig) -> Vec<(Episode, String)> {
    let first_t = tl.records.first().map_or(0.0, |c| c.t_s);
    advisory_episodes(tl, cfg)
        .into_iter()
        .enumerate()
        .map(|(k, ep)| {
            let (t0, t1) = (ep.start_s - cfg.before_s, ep.end_s + cfg.after_s);
            let t0 = t0.max(first_t);
            let marks: Vec<Mark> = ep
                .events
                .iter()
                .enumerate()
                .map(|(j, &i)| Mark {
                    number: j + 1,
                    event: &tl.events[i],
                    note: change_note(j + 1, &tl.events[i], t0),
                })
                .collect();
            let head = format!(
                "{title}: {}'s advisory episode {} (t {:.0} to {:.0} s)",
                tl.ownship,
                k + 1,
                ep.start_s,
                ep.end_s
            );
            let svg = window_svg(tl, (t0, t1), &marks, &head, cfg);
            (ep, svg)
        })
        .collect()
}

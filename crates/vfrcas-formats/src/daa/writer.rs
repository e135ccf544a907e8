//! The writer of DAA files, [`write()`]: a file that [`read`](super::read) reads back.

use super::{DaaFile, Position, Velocity, WriteError, FPM_M_S, KNOT_M_S, MAX_SPEED_M_S};
use std::fmt::Write as _;
use vfrcas_core::geometry::{Vec3, FT_M};

/// Writes a DAA file that [`read`] (and DAIDALUS) read back: the parameters as `key = value`
/// lines, then, for local positions, the columns `NAME sx sy sz vx vy vz time` in
/// `[none] [m] [m] [m] [m/s] [m/s] [m/s] [s]`, or, for geodetic ones, `NAME lat lon alt trk gs
/// vs time` in `[none] [deg] [deg] [ft] [deg] [knot] [fpm] [s]` (DAIDALUS's own units); then
/// the rows in time blocks, the ownship first in each, the others in [`DaaFile::aircraft`]
/// order. Numbers are written in the shortest form that parses back to the same `f64`, so
/// local files read back exactly and geodetic ones to rounding (feet, knots, degrees).
///
/// Errors: positions of both kinds; an aircraft without states, with a name that is empty,
/// repeated, or holds a separator, `#`, `=` or a leading `[` or is `"`; a value that is not
/// finite or that [`read`] refuses; times that do not strictly increase; a time at which some
/// aircraft has a state and the ownship none (DAIDALUS would take another aircraft for the
/// ownship there); a parameter with a key or value it could not read back. Traffic that first
/// appears after other traffic reads back in order of appearance.
///
/// [`read`]: super::read
pub fn write(file: &DaaFile) -> Result<String, WriteError> {
    let fail = |reason: String| Err(WriteError { reason });
    let mut out = String::new();
    for (key, value) in &file.parameters {
        let bad_key = key.trim() != key || key.is_empty() || key.contains(['=', '#', '\n', '\r']);
        let bad_value = value.trim() != value || value.contains(['#', '\n', '\r']);
        if bad_key || bad_value {
            return fail(format!(
                "the parameter `{key} = {value}` would not read back (a key is a non-empty word without '=' or '#', a value has no '#' or line break)"
            ));
        }
        let _ = writeln!(out, "{key} = {value}");
    }
    let geodetic = file
        .aircraft
        .iter()
        .flat_map(|t| t.samples.first())
        .next()
        .is_some_and(|s| s.pos.is_geodetic());
    let mut names = std::collections::HashSet::new();
    for t in &file.aircraft {
        let n = &t.name;
        if n.is_empty()
            || n == "\""
            || n.starts_with('[')
            || n.contains(|c: char| {
                c == ',' || c == ';' || c == '#' || c == '=' || c.is_whitespace()
            })
        {
            return fail(format!(
                "the aircraft name '{n}' would not read back (empty, '\"', a leading '[', or a separator, '#' or '=' in it)"
            ));
        }
        if !names.insert(n.as_str()) {
            return fail(format!("two aircraft are named '{n}'"));
        }
        if t.samples.is_empty() {
            return fail(format!("the aircraft '{n}' has no states"));
        }
        for (k, s) in t.samples.iter().enumerate() {
            let at = format!("'{n}' at t = {} s (state {k})", s.t_s);
            if s.pos.is_geodetic() != geodetic {
                return fail(format!(
                    "{at}: geodetic and local positions in one file (a file has one kind)"
                ));
            }
            if !(s.t_s.is_finite() && s.pos.is_finite() && s.vel.is_finite()) {
                return fail(format!("{at}: a value is not finite"));
            }
            if k > 0 && s.t_s <= t.samples[k - 1].t_s {
                return fail(format!("{at}: times do not strictly increase"));
            }
            if let Position::Geodetic {
                lat_deg, lon_deg, ..
            } = s.pos
            {
                if lat_deg.abs() > 90.0 || lon_deg.abs() > 180.0 {
                    return fail(format!("{at}: latitude or longitude out of range"));
                }
            }
            let v = s.vel.vector_m_s();
            let gs_ok = match s.vel {
                Velocity::TrackSpeed { gs_m_s, .. } => gs_m_s >= 0.0,
                Velocity::Vector { .. } => true,
            };
            // a little margin: the unit conversions on reading round
            let limit = MAX_SPEED_M_S * (1.0 - 1e-9);
            if !gs_ok || v.horizontal_norm() > limit || v.z.abs() > limit {
                return fail(format!(
                    "{at}: a negative ground speed or a speed over {MAX_SPEED_M_S} m/s"
                ));
            }
        }
    }
    if geodetic {
        out += "NAME lat lon alt trk gs vs time\n[none] [deg] [deg] [ft] [deg] [knot] [fpm] [s]\n";
    } else {
        out += "NAME sx sy sz vx vy vz time\n[none] [m] [m] [m] [m/s] [m/s] [m/s] [s]\n";
    }
    let mut next = vec![0usize; file.aircraft.len()];
    loop {
        let heads: Vec<Option<f64>> = (0..file.aircraft.len())
            .map(|k| file.aircraft[k].samples.get(next[k]).map(|s| s.t_s))
            .collect();
        let head = |k: usize| heads[k];
        let Some(t) = (0..file.aircraft.len())
            .filter_map(head)
            .min_by(f64::total_cmp)
        else {
            break;
        };
        if head(0) != Some(t) {
            let other = (0..file.aircraft.len())
                .find(|&k| head(k) == Some(t))
                .map_or("", |k| file.aircraft[k].name.as_str());
            return fail(format!(
                "the ownship '{}' has no state at t = {t} s, where '{other}' has one (DAIDALUS takes the first aircraft of every time block for the ownship)",
                file.aircraft[0].name
            ));
        }
        for (k, track) in file.aircraft.iter().enumerate() {
            if head(k) != Some(t) {
                continue;
            }
            let s = &track.samples[next[k]];
            next[k] += 1;
            let values: [f64; 7] = if geodetic {
                let (lat, lon, alt) = match s.pos {
                    Position::Geodetic {
                        lat_deg,
                        lon_deg,
                        alt_m,
                    } => (lat_deg, lon_deg, alt_m),
                    Position::Local { .. } => unreachable!("checked above"),
                };
                let (trk, gs, vs) = s.vel.trk_gs_vs();
                [
                    lat,
                    lon,
                    alt / FT_M,
                    trk.to_degrees(),
                    gs / KNOT_M_S,
                    vs / FPM_M_S,
                    s.t_s,
                ]
            } else {
                let p = s.pos.local_m().unwrap_or(Vec3::ZERO);
                let v = s.vel.vector_m_s();
                [p.y, p.x, p.z, v.y, v.x, v.z, s.t_s]
            };
            out += &track.name;
            for v in values {
                let _ = write!(out, ", {v}");
            }
            out.push('\n');
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::daa::reader::fields;
    use crate::daa::tests::{close, close3, encounter, XorShift, GEODETIC};
    use crate::daa::{read, DaaSample, DaaTrack};

    fn random_file(r: &mut XorShift, geodetic: bool, polar: bool) -> DaaFile {
        let n_ac = 1 + r.below(4);
        // the ownship's times: irregular steps
        let mut times = vec![r.uniform(-10.0, 10.0)];
        for _ in 0..r.below(30) {
            let t = times[times.len() - 1] + r.uniform(0.01, 2.0);
            times.push(t);
        }
        // traffic has a state at the first time and at some of the others
        let keep: Vec<Vec<bool>> = (0..n_ac)
            .map(|a| {
                (0..times.len())
                    .map(|k| a == 0 || k == 0 || r.below(4) != 0)
                    .collect()
            })
            .collect();
        let mut state = |t_s: f64| DaaSample {
            t_s,
            pos: if geodetic {
                Position::Geodetic {
                    lat_deg: r.uniform(-89.9, 89.9),
                    lon_deg: r.uniform(-179.9, 179.9),
                    alt_m: r.uniform(-400.0, 15000.0),
                }
            } else {
                Position::Local {
                    north_m: r.uniform(-1e5, 1e5),
                    east_m: r.uniform(-1e5, 1e5),
                    up_m: r.uniform(-400.0, 15000.0),
                }
            },
            vel: if polar {
                Velocity::TrackSpeed {
                    trk_rad: r.uniform(0.0, std::f64::consts::TAU),
                    gs_m_s: r.uniform(0.0, 400.0),
                    vs_m_s: r.uniform(-50.0, 50.0),
                }
            } else {
                Velocity::Vector {
                    north_m_s: r.uniform(-300.0, 300.0),
                    east_m_s: r.uniform(-300.0, 300.0),
                    up_m_s: r.uniform(-50.0, 50.0),
                }
            },
            line: 0,
        };
        let aircraft = keep
            .iter()
            .enumerate()
            .map(|(a, keep)| DaaTrack {
                name: format!("AC{a}"),
                samples: times
                    .iter()
                    .zip(keep)
                    .filter(|(_, &k)| k)
                    .map(|(&t, _)| state(t))
                    .collect(),
            })
            .collect();
        DaaFile {
            parameters: vec![("lookahead_time".into(), "180 [s]".into())],
            ignored_columns: Vec::new(),
            aircraft,
        }
    }

    fn assert_round_trip(f: &DaaFile, g: &DaaFile, exact: bool) {
        assert_eq!(f.parameters, g.parameters);
        assert_eq!(f.aircraft.len(), g.aircraft.len());
        for (a, b) in f.aircraft.iter().zip(&g.aircraft) {
            assert_eq!(a.name, b.name);
            assert_eq!(a.samples.len(), b.samples.len(), "{}", a.name);
            for (s, u) in a.samples.iter().zip(&b.samples) {
                assert_eq!(s.t_s, u.t_s);
                assert!(u.line > 0);
                if exact {
                    assert_eq!(s.pos, u.pos);
                } else {
                    match (s.pos, u.pos) {
                        (
                            Position::Geodetic {
                                lat_deg,
                                lon_deg,
                                alt_m,
                            },
                            Position::Geodetic {
                                lat_deg: la,
                                lon_deg: lo,
                                alt_m: al,
                            },
                        ) => {
                            assert_eq!((lat_deg, lon_deg), (la, lo), "degrees are written as such");
                            assert!(close(alt_m, al, 1e-14), "{alt_m} {al}");
                        }
                        other => panic!("position kind changed: {other:?}"),
                    }
                }
                let tol = if exact { 1e-13 } else { 1e-12 };
                assert!(
                    close3(s.vel_m_s(), u.vel_m_s(), tol),
                    "{:?} {:?}",
                    s.vel,
                    u.vel
                );
                if exact {
                    if let Velocity::Vector { .. } = s.vel {
                        assert_eq!(s.vel, u.vel);
                    }
                }
            }
        }
    }

    #[test]
    fn write_then_read_round_trips() {
        let mut r = XorShift(0x9e37_79b9_7f4a_7c15);
        for round in 0..200 {
            let geodetic = round % 2 == 1;
            let polar = round % 4 >= 2;
            let f = random_file(&mut r, geodetic, polar);
            let text = write(&f).unwrap_or_else(|e| panic!("{e}"));
            let g = read(&text, "rt.daa").unwrap_or_else(|e| panic!("{e}\n{text}"));
            assert_round_trip(&f, &g, !geodetic);
            if !geodetic {
                assert_eq!(write(&g).unwrap(), text, "a local file rewrites the same");
            }
            // the ownship is the first row of every time block
            let mut last_t = f64::NEG_INFINITY;
            for line in text.lines().skip(3) {
                let fl = fields(line);
                let t: f64 = fl[7].parse().unwrap();
                if t != last_t {
                    assert_eq!(fl[0], f.aircraft[0].name, "{text}");
                    last_t = t;
                }
            }
        }
        // a recorded file, rewritten as SI Euclidean columns
        let f = read(&encounter(2), "2.txt").unwrap();
        let text = write(&f).unwrap();
        assert!(text.starts_with(
            "NAME sx sy sz vx vy vz time\n[none] [m] [m] [m] [m/s] [m/s] [m/s] [s]\nOWNSHIP, "
        ));
        let g = read(&text, "2.daa").unwrap();
        assert_round_trip(&f, &g, true);
        // and the geodetic example
        let f = read(GEODETIC, "g.daa").unwrap();
        let text = write(&f).unwrap();
        assert!(text.starts_with(
            "alerter = DWC_Phase_I\nNAME lat lon alt trk gs vs time\n[none] [deg] [deg] [ft] [deg] [knot] [fpm] [s]\nown, 37, -76, "
        ));
        assert_round_trip(&f, &read(&text, "g2.daa").unwrap(), false);
    }

    #[test]
    fn write_refuses_what_would_not_read_back() {
        let s = |t_s: f64, pos: Position| DaaSample {
            t_s,
            pos,
            vel: Velocity::TrackSpeed {
                trk_rad: 0.0,
                gs_m_s: 10.0,
                vs_m_s: 0.0,
            },
            line: 0,
        };
        let local = Position::Local {
            north_m: 0.0,
            east_m: 0.0,
            up_m: 0.0,
        };
        let geo = Position::Geodetic {
            lat_deg: 1.0,
            lon_deg: 2.0,
            alt_m: 3.0,
        };
        let file = |tracks: Vec<(&str, Vec<DaaSample>)>| DaaFile {
            aircraft: tracks
                .into_iter()
                .map(|(n, samples)| DaaTrack {
                    name: n.into(),
                    samples,
                })
                .collect(),
            ..Default::default()
        };
        let cases = [
            (
                file(vec![("A", vec![s(0.0, local)]), ("B", vec![s(0.0, geo)])]),
                "geodetic and local",
            ),
            (
                file(vec![("A B", vec![s(0.0, local)])]),
                "would not read back",
            ),
            (
                file(vec![("A", vec![s(0.0, local)]), ("A", vec![s(0.0, local)])]),
                "two aircraft are named 'A'",
            ),
            (
                file(vec![("A", vec![s(0.0, local), s(0.0, local)])]),
                "strictly increase",
            ),
            (file(vec![("A", vec![s(f64::NAN, local)])]), "not finite"),
            (file(vec![("A", vec![])]), "no states"),
            (
                file(vec![("A", vec![s(1.0, local)]), ("B", vec![s(0.0, local)])]),
                "the ownship 'A' has no state at t = 0 s, where 'B' has one",
            ),
        ];
        for (f, want) in cases {
            let e = write(&f).unwrap_err().to_string();
            assert!(e.contains(want), "want '{want}' in: {e}");
        }
        assert_eq!(
            write(&DaaFile::default()).unwrap(),
            "NAME sx sy sz vx vy vz time\n[none] [m] [m] [m] [m/s] [m/s] [m/s] [s]\n"
        );
    }
}

//! The reader of DAA files, [`read`] and [`read_bytes`] (what they accept: the documentation of
//! the `daa` module).

use super::header::{Header, Role};
use super::units::is_units_line;
use super::{error, DaaError, DaaFile, DaaSample, DaaTrack, Position, Velocity, MAX_SPEED_M_S};
use std::collections::HashMap;
use vfrcas_core::geometry::wrap_two_pi;

/// Reads a DAA file from bytes: as [`read`], after checking that they are UTF-8 (the error
/// names the line of the first bad byte).
pub fn read_bytes(bytes: &[u8], path: &str) -> Result<DaaFile, DaaError> {
    match std::str::from_utf8(bytes) {
        Ok(text) => read(text, path),
        Err(e) => {
            let at = e.valid_up_to();
            let line = 1 + bytes[..at].iter().filter(|&&b| b == b'\n').count();
            Err(DaaError {
                path: path.into(),
                line,
                column: None,
                reason: format!("not UTF-8 text (a bad byte at offset {at})"),
            })
        }
    }
}

/// Reads a DAA file (see the module documentation for what it accepts). `path` only names the
/// file in errors. Never panics.
pub fn read(text: &str, path: &str) -> Result<DaaFile, DaaError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut file = DaaFile::default();
    let mut header: Option<Header> = None;
    let mut units_looked_at = false;
    let mut rows = Rows::default();
    for (n, raw) in text.lines().enumerate() {
        let ln = n + 1;
        let line = raw.find('#').map_or(raw, |i| &raw[..i]).trim();
        if line.is_empty() {
            continue;
        }
        if let Some((key, value)) = line.split_once('=') {
            let key = key.trim();
            if key.is_empty() {
                return Err(error(
                    path,
                    ln,
                    None,
                    format!("a parameter line `key = value` without a key: `{line}`"),
                ));
            }
            file.parameters
                .push((key.to_string(), value.trim().to_string()));
            continue;
        }
        let f = fields(line);
        let Some(h) = header.as_mut() else {
            let h = Header::parse(&f, ln, path)?;
            file.ignored_columns = h.ignored();
            header = Some(h);
            continue;
        };
        if !units_looked_at {
            units_looked_at = true;
            if is_units_line(&f) {
                h.set_units(&f, ln, path)?;
                continue;
            }
        }
        rows.push(h, &f, ln, path, &mut file)?;
    }
    if header.is_none() {
        return Err(error(
            path,
            0,
            None,
            "empty file: no line of column names (such as `NAME lat lon alt trk gs vs time`)"
                .into(),
        ));
    }
    Ok(file)
}

/// Splits a line into fields (see the module documentation).
pub(super) fn fields(line: &str) -> Vec<&str> {
    let mut out = Vec::new();
    let mut start: Option<usize> = None;
    let mut hard = false; // a comma or semicolon since the last field
    for (i, c) in line.char_indices() {
        let is_hard = c == ',' || c == ';';
        if is_hard || c.is_whitespace() {
            if let Some(s) = start.take() {
                out.push(&line[s..i]);
            }
            if is_hard {
                if hard || out.is_empty() {
                    out.push("");
                }
                hard = true;
            }
        } else if start.is_none() {
            start = Some(i);
            hard = false;
        }
    }
    if let Some(s) = start {
        out.push(&line[s..]);
    }
    // a trailing comma (and only one) adds nothing
    out
}

/// The reading state of the rows.
#[derive(Default)]
struct Rows {
    index: HashMap<String, usize>,
    previous_name: Option<String>,
}

impl Rows {
    fn push(
        &mut self,
        h: &Header,
        f: &[&str],
        ln: usize,
        path: &str,
        file: &mut DaaFile,
    ) -> Result<(), DaaError> {
        let n = h.names.len();
        if f.len() != n {
            let (column, detail) = if f.len() < n {
                let c = h.names[f.len()].as_str();
                (Some(c), format!(" (no value for '{c}')"))
            } else {
                (None, " (more values than columns)".to_string())
            };
            return Err(error(
                path,
                ln,
                column,
                format!(
                    "expected {n} fields, one per column `{}`, got {}{detail}",
                    h.names.join(" "),
                    f.len()
                ),
            ));
        }
        let name_col = h.col[Role::Name as usize].unwrap_or(0);
        let name_field = f[name_col];
        let name = if name_field == "\"" {
            self.previous_name.clone().ok_or_else(|| {
                error(
                    path,
                    ln,
                    Some(&h.names[name_col]),
                    format!(
                        "{}: '\"' repeats the previous row's aircraft, but this is the first row",
                        h.names[name_col]
                    ),
                )
            })?
        } else if name_field.is_empty() {
            return Err(error(
                path,
                ln,
                Some(&h.names[name_col]),
                format!("{}: missing aircraft name", h.names[name_col]),
            ));
        } else {
            name_field.to_string()
        };
        // value of a role: (as written, in SI)
        let value = |r: Role| -> Result<(f64, f64), DaaError> {
            let i = h.col[r as usize].unwrap_or(0);
            let column = h.names[i].as_str();
            let text = f[i];
            if text.is_empty() {
                return Err(error(
                    path,
                    ln,
                    Some(column),
                    format!("{column}: missing value (an empty field)"),
                ));
            }
            let v = text
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    error(
                        path,
                        ln,
                        Some(column),
                        format!("{column}: '{text}' is not a finite number"),
                    )
                })?;
            Ok((v, v * h.units[i].factor))
        };
        let col_name = |r: Role| h.names[h.col[r as usize].unwrap_or(0)].as_str();
        let label = |r: Role| h.units[h.col[r as usize].unwrap_or(0)].label.as_str();
        let bad = |r: Role, reason: String| error(path, ln, Some(col_name(r)), reason);
        let t_s = value(Role::Time)?.1;
        let pos = if h.geodetic {
            let deg = |r: Role, limit: f64| -> Result<f64, DaaError> {
                let (raw, rad) = value(r)?;
                let i = h.col[r as usize].unwrap_or(0);
                let d = if h.units[i].is_degrees() {
                    raw
                } else {
                    rad.to_degrees()
                };
                if d.abs() > limit {
                    return Err(bad(
                        r,
                        format!(
                            "{}: {raw} [{}] is outside [-{limit}, {limit}] deg",
                            col_name(r),
                            label(r)
                        ),
                    ));
                }
                Ok(d)
            };
            let lat_deg = deg(Role::Lat, 90.0)?;
            let lon_deg = deg(Role::Lon, 180.0)?;
            Position::Geodetic {
                lat_deg,
                lon_deg,
                alt_m: value(Role::Alt)?.1,
            }
        } else {
            Position::Local {
                north_m: value(Role::North)?.1,
                east_m: value(Role::East)?.1,
                up_m: value(Role::Alt)?.1,
            }
        };
        let too_fast = |r: Role, raw: f64, m_s: f64| {
            bad(
                r,
                format!(
                    "{}: {raw} [{}] = {m_s:.1} m/s is not a plausible speed (over {MAX_SPEED_M_S} m/s)",
                    col_name(r),
                    label(r)
                ),
            )
        };
        let vel = if h.track_speed {
            let trk_rad = wrap_two_pi(value(Role::Trk)?.1);
            let (gs_raw, gs_m_s) = value(Role::Gs)?;
            if gs_m_s < 0.0 {
                return Err(bad(
                    Role::Gs,
                    format!(
                        "{}: {gs_raw} [{}] is negative: a ground speed is >= 0",
                        col_name(Role::Gs),
                        label(Role::Gs)
                    ),
                ));
            }
            if gs_m_s > MAX_SPEED_M_S {
                return Err(too_fast(Role::Gs, gs_raw, gs_m_s));
            }
            let (vs_raw, vs_m_s) = value(Role::Vs)?;
            if vs_m_s.abs() > MAX_SPEED_M_S {
                return Err(too_fast(Role::Vs, vs_raw, vs_m_s));
            }
            Velocity::TrackSpeed {
                trk_rad,
                gs_m_s,
                vs_m_s,
            }
        } else {
            let (vx_raw, east_m_s) = value(Role::Vx)?;
            let (vy_raw, north_m_s) = value(Role::Vy)?;
            let (vz_raw, up_m_s) = value(Role::Vz)?;
            let h_m_s = east_m_s.hypot(north_m_s);
            if h_m_s > MAX_SPEED_M_S {
                let r = if east_m_s.abs() >= north_m_s.abs() {
                    Role::Vx
                } else {
                    Role::Vy
                };
                return Err(bad(
                    r,
                    format!(
                        "{}: with {} = {vx_raw} and {} = {vy_raw} [{}], the ground speed {h_m_s:.1} m/s is not plausible (over {MAX_SPEED_M_S} m/s)",
                        col_name(r),
                        col_name(Role::Vx),
                        col_name(Role::Vy),
                        label(Role::Vx)
                    ),
                ));
            }
            if up_m_s.abs() > MAX_SPEED_M_S {
                return Err(too_fast(Role::Vz, vz_raw, up_m_s));
            }
            Velocity::Vector {
                north_m_s,
                east_m_s,
                up_m_s,
            }
        };
        let k = match self.index.get(&name) {
            Some(&k) => k,
            None => {
                self.index.insert(name.clone(), file.aircraft.len());
                file.aircraft.push(DaaTrack {
                    name: name.clone(),
                    samples: Vec::new(),
                });
                file.aircraft.len() - 1
            }
        };
        let track = &mut file.aircraft[k];
        if let Some(last) = track.samples.last() {
            if t_s <= last.t_s {
                let column = col_name(Role::Time);
                let why = if t_s == last.t_s {
                    format!(
                        ": '{name}' already has a state at that time (line {}); one state per aircraft and time",
                        last.line
                    )
                } else {
                    format!(
                        " for '{name}' (previous {} s, line {})",
                        last.t_s, last.line
                    )
                };
                return Err(error(
                    path,
                    ln,
                    Some(column),
                    format!("{column} {t_s} s does not increase{why}"),
                ));
            }
        }
        track.samples.push(DaaSample {
            t_s,
            pos,
            vel,
            line: ln,
        });
        self.previous_name = Some(name);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::daa::tests::{close, close3, encounter, XorShift, GEODETIC};
    use std::f64::consts::PI;
    use vfrcas_core::geometry::Vec3;

    /// The five MIT LL encounters: two aircraft, 1800 states each (0.0 to 179.9 s every
    /// 0.1 s), feet and feet per second in metres and m/s, east/north in our y/x.
    #[test]
    fn reads_the_five_mit_ll_encounters() {
        for k in 1..=5 {
            let text = encounter(k);
            let name = format!("{k}.txt");
            let f = read(&text, &name).unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(f.aircraft.len(), 2, "{name}");
            assert_eq!(f.ownship().unwrap().name, "OWNSHIP");
            assert_eq!(f.traffic()[0].name, "INTRUDER");
            assert!(f.parameters.is_empty() && f.ignored_columns.is_empty());
            for t in &f.aircraft {
                assert_eq!(t.samples.len(), 1800, "{name} {}", t.name);
                assert_eq!(t.samples[0].t_s, 0.0);
                assert!(close(t.samples[1799].t_s, 179.9, 1e-12));
                assert!(t.samples.iter().all(|s| !s.pos.is_geodetic()));
            }
            assert_eq!(f.aircraft[0].samples[0].line, 3);
            assert_eq!(f.aircraft[1].samples[0].line, 1803);
        }
        // 1.txt, line 3: OWNSHIP, 0.000, 0.000, 2759.320, 0.00, 156.23, 0.00, 0.0
        let f = read(&encounter(1), "1.txt").unwrap();
        let s = f.aircraft[0].samples[0];
        assert_eq!(
            s.pos,
            Position::Local {
                north_m: 0.0,
                east_m: 0.0,
                up_m: 2759.320 * 0.3048
            }
        );
        assert_eq!(s.vel.trk_gs_vs(), (0.0, 156.23 * 0.3048, 0.0));
        assert!(close3(s.vel_m_s(), Vec3::new(47.618904, 0.0, 0.0), 1e-12));
        // line 1803: INTRUDER, 16863.200, 14052.368, 2487.169, 5.22, 127.72, 0.00, 0.0
        let s = f.aircraft[1].samples[0];
        let p = s.pos.local_m().unwrap();
        assert!(close3(
            p,
            Vec3::new(4283.1617664, 5139.90336, 758.0891112),
            1e-12
        ));
        let (trk, gs, vs) = s.vel.trk_gs_vs();
        assert_eq!((trk, vs), (5.22, 0.0));
        assert!(close(gs, 38.929056, 1e-12));
        // the velocity moves the position: 0.1 s later (line 1804: 16852.022, 14058.544)
        let q = f.aircraft[1].samples[1].pos.local_m().unwrap();
        let v = s.vel_m_s();
        assert!(((q.x - p.x) / 0.1 - v.x).abs() < 0.5 && ((q.y - p.y) / 0.1 - v.y).abs() < 0.5);
    }

    #[test]
    fn reads_a_hand_written_geodetic_file() {
        let f = read(GEODETIC, "g.daa").unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(
            f.parameters,
            vec![("alerter".to_string(), "DWC_Phase_I".to_string())]
        );
        assert_eq!(f.aircraft.len(), 2);
        let own = f.ownship().unwrap();
        assert_eq!(own.name, "own");
        assert_eq!(own.samples.len(), 2);
        assert_eq!(own.samples[0].line, 6);
        assert_eq!(own.samples[1].line, 9);
        // 5000 ft = 1524 m; 90 deg = pi/2; 120 kn = 61.733 m/s; 500 fpm = 2.54 m/s
        let s = own.samples[0];
        assert_eq!(
            s.pos,
            Position::Geodetic {
                lat_deg: 37.0,
                lon_deg: -76.0,
                alt_m: 5000.0 * 0.3048
            }
        );
        assert!(close(s.pos.altitude_m(), 1524.0, 1e-15));
        let (trk, gs, vs) = s.vel.trk_gs_vs();
        assert!(close(trk, PI / 2.0, 1e-15));
        assert!(close(gs, 120.0 * 1852.0 / 3600.0, 1e-15));
        assert!(close(gs, 61.733_333_333, 1e-10));
        assert!(close(vs, 2.54, 1e-15));
        assert!(close3(
            s.vel_m_s(),
            Vec3::new(0.0, 61.733_333_333, 2.54),
            1e-10
        ));
        // the intruder flies south (180 deg) at 100 kn, descending 1000 fpm
        let i = &f.traffic()[0];
        assert_eq!(i.name, "intr");
        assert_eq!(i.samples[1].t_s, 1.0);
        assert!(close3(
            i.samples[0].vel_m_s(),
            Vec3::new(-51.444_444_444, 0.0, -5.08),
            1e-10
        ));
    }

    /// Euclidean columns in another order, a space-separated table, an extra column and
    /// `"` for the previous aircraft; then a file without units (DAIDALUS defaults).
    #[test]
    fn reads_euclidean_columns_in_any_order_and_default_units() {
        let text = "\
time NAME  vz    sz   vx   vy   sx  sy  alerter
[s]  [-]   [fpm] [ft] [kn] [kn] [NM] [km] [none]
0    A     -600  1000 10   0    1   2   1
1    \"     -600  990  10   0    1.005  2 1
0.5  B     0     500  0    -20  0   0   2
";
        let f = read(text, "e.daa").unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(f.ignored_columns, vec!["alerter".to_string()]);
        assert_eq!(f.aircraft.len(), 2);
        let a = &f.aircraft[0];
        assert_eq!(a.samples.len(), 2);
        let s = a.samples[0];
        assert!(close3(
            s.pos.local_m().unwrap(),
            Vec3::new(2000.0, 1852.0, 304.8),
            1e-15
        ));
        assert!(close3(
            s.vel_m_s(),
            Vec3::new(0.0, 10.0 * 1852.0 / 3600.0, -3.048),
            1e-14
        ));
        let (trk, _, _) = s.vel.trk_gs_vs();
        assert!(close(trk, PI / 2.0, 1e-15), "vx is east: track 90 deg");
        let b = &f.aircraft[1];
        assert_eq!(b.samples[0].t_s, 0.5);
        assert!(
            close(b.samples[0].vel.trk_gs_vs().0, PI, 1e-15),
            "vy < 0: south"
        );

        let no_units = "NAME sx sy sz trk gs vs time\nX, 1, 2, 1000, 90, 100, 1000, 0\n";
        let f = read(no_units, "d.daa").unwrap();
        let s = f.aircraft[0].samples[0];
        assert!(close3(
            s.pos.local_m().unwrap(),
            Vec3::new(2.0 * 1852.0, 1852.0, 304.8),
            1e-15
        ));
        let (trk, gs, vs) = s.vel.trk_gs_vs();
        assert!(close(trk, PI / 2.0, 1e-15));
        assert!(close(gs, 100.0 * 1852.0 / 3600.0, 1e-15));
        assert!(close(vs, 5.08, 1e-15));
        // a header alone is a file without aircraft
        let f = read("NAME sx sy sz trk gs vs time\n", "h.daa").unwrap();
        assert!(f.ownship().is_none() && f.traffic().is_empty());
    }

    /// Each bad line gives the file, the line and the column.
    #[test]
    fn errors_name_the_line_and_the_column() {
        let head =
            "NAME lat lon alt trk gs vs time\n[none] [deg] [deg] [ft] [deg] [knot] [fpm] [s]\n";
        let ok = "A, 37, -76, 5000, 90, 120, 0, 0\n";
        let case = |row: &str| format!("{head}{ok}{row}");
        let cases: Vec<(String, usize, Option<&str>, &str)> = vec![
            (case("A, 37, -76, NaN, 90, 120, 0, 1\n"), 4, Some("alt"), "'NaN' is not a finite number"),
            (case("A, 37, -76, 5000, inf, 120, 0, 1\n"), 4, Some("trk"), "'inf' is not a finite"),
            (case("A, 37, -76, 5000, 90, 1e999, 0, 1\n"), 4, Some("gs"), "not a finite"),
            (case("A, 37, -76, 5000, 90, abc, 0, 1\n"), 4, Some("gs"), "'abc'"),
            (case("A, 37, , 5000, 90, 120, 0, 1\n"), 4, Some("lon"), "missing value"),
            (case("A, 37, -76, 5000, 90, 120, 0\n"), 4, Some("time"), "expected 8 fields"),
            (case("A, 37, -76, 5000, 90, 120, 0, 1, 9\n"), 4, None, "expected 8 fields"),
            (case(", 37, -76, 5000, 90, 120, 0, 1\n"), 4, Some("NAME"), "missing aircraft name"),
            (case("A, 37, -76, 5000, 90, -1, 0, 1\n"), 4, Some("gs"), "negative"),
            (case("A, 37, -76, 5000, 90, 1200, 0, 1\n"), 4, Some("gs"), "not a plausible speed"),
            (case("A, 37, -76, 5000, 90, 120, 200000, 1\n"), 4, Some("vs"), "not a plausible speed"),
            (case("A, 37, -76, 5000, 90, 120, 0, 0\n"), 4, Some("time"), "already has a state at that time (line 3)"),
            (case("A, 37, -76, 5000, 90, 120, 0, -1\n"), 4, Some("time"), "time -1 s does not increase for 'A' (previous 0 s, line 3)"),
            (case("A, 91, -76, 5000, 90, 120, 0, 1\n"), 4, Some("lat"), "outside [-90, 90]"),
            (case("A, 37, 181, 5000, 90, 120, 0, 1\n"), 4, Some("lon"), "outside [-180, 180]"),
            ("lat lon alt trk gs vs time\n".into(), 1, None, "no aircraft name column"),
            (
                "NAME lat lon alt trk gs vs time\n[none] [deg] [deg] [ft] [deg] [mps] [fpm] [s]\n".into(),
                2,
                Some("gs"),
                "unknown unit '[mps]'",
            ),
            (
                "NAME lat lon alt trk gs vs time\n[none] [deg] [deg] [deg] [deg] [knot] [fpm] [s]\n".into(),
                2,
                Some("alt"),
                "needs a length unit",
            ),
            (
                "NAME lat lon alt trk gs vs time\n[none] [deg] [deg] [ft] [deg] [knot] [s]\n".into(),
                2,
                None,
                "7 units for 8 columns",
            ),
            ("NAME lat lat alt trk gs vs time\n".into(), 1, Some("lat"), "same quantity as column 2"),
            ("NAME sx sy sz lat trk gs vs time\n".into(), 1, None, "both geodetic"),
            ("NAME east alt trk gs vs time\n".into(), 1, None, "no north position column"),
            ("NAME, x, north, alt, trk, gs, vs, time\n".into(), 1, None, "no east position column"),
            ("NAME lat lon alt trk gs vx vy vz time\n".into(), 1, None, "both trk/gs/vs and vx/vy/vz"),
            ("NAME lat lon alt trk gs time\n".into(), 1, None, "lacks its vs column"),
            ("NAME lat lon trk gs vs time\n".into(), 1, None, "no altitude column"),
            ("NAME lat lon alt trk gs vs\n".into(), 1, None, "no time column"),
            ("NAME,,lat lon alt trk gs vs time\n".into(), 1, None, "column 2 has no name"),
            (
                "NAME sx sy sz vx vy vz time\n[none] [m] [m] [m] [m/s] [m/s] [m/s] [s]\nA, 0, 0, 0, 500, 500, 0, 0\n".into(),
                3,
                Some("vx"),
                "not plausible",
            ),
            (
                "NAME sx sy sz vx vy vz time\n[none] [m] [m] [m] [m/s] [m/s] [m/s] [s]\nA, 0, 0, 0, 5, 5, -700, 0\n".into(),
                3,
                Some("vz"),
                "not a plausible speed",
            ),
            (format!("{head}\", 37, -76, 5000, 90, 120, 0, 1\n"), 3, Some("NAME"), "first row"),
            (format!("{head} = 3\n"), 3, None, "without a key"),
            ("# only a comment\n\n".into(), 0, None, "empty file"),
            (String::new(), 0, None, "empty file"),
        ];
        for (text, line, column, want) in cases {
            let e = read(&text, "t.daa")
                .err()
                .unwrap_or_else(|| panic!("accepted, wanted '{want}':\n{text}"));
            let msg = e.to_string();
            assert_eq!(e.line, line, "{msg}");
            assert_eq!(e.column.as_deref(), column, "{msg}");
            assert!(msg.starts_with(&format!("t.daa:{line}: ")), "{msg}");
            assert!(msg.contains(want), "want '{want}' in: {msg}");
            if let Some(c) = column {
                assert!(e.reason.contains(c), "the reason names {c}: {msg}");
            }
        }
        let e = read_bytes(b"NAME sx sy sz vx vy vz time\n# \xff\n", "b.daa").unwrap_err();
        assert_eq!(e.line, 2);
        assert!(e.reason.contains("UTF-8"));
    }

    /// No panic, whatever the input: random bytes, random printable text, and mutations of
    /// good files.
    #[test]
    fn garbage_never_panics() {
        let mut r = XorShift(0x1234_5678_9abc_def1);
        let seeds = [encounter(1)[..4000].to_string(), GEODETIC.to_string()];
        let alphabet = b"NAMElatonsxyzvtrkg ,;\t\n#=\"[]-+.eE0123456789";
        let mut accepted = 0;
        for round in 0..4000 {
            let bytes: Vec<u8> = match round % 3 {
                0 => (0..r.below(300)).map(|_| r.next() as u8).collect(),
                1 => (0..r.below(300))
                    .map(|_| alphabet[r.below(alphabet.len())])
                    .collect(),
                _ => {
                    let mut b = seeds[round % 2].as_bytes().to_vec();
                    for _ in 0..1 + r.below(8) {
                        let i = r.below(b.len());
                        match r.below(3) {
                            0 => b[i] = alphabet[r.below(alphabet.len())],
                            1 => {
                                b.remove(i);
                            }
                            _ => b.insert(i, r.next() as u8),
                        }
                    }
                    b
                }
            };
            let text = String::from_utf8_lossy(&bytes);
            if read(&text, "fuzz").is_ok() {
                accepted += 1;
            }
            let _ = read_bytes(&bytes, "fuzz");
        }
        assert!(accepted > 0, "some mutations stay valid");
    }
}

//! The SBS-1 BaseStation text feed that dump1090 and readsb serve on TCP port 30003: one
//! comma-separated line per message, 22 fields:
//!
//! | # | field | # | field |
//! |---|---|---|---|
//! | 0 | `MSG` (or SEL, ID, AIR, STA, CLK) | 11 | altitude, ft |
//! | 1 | transmission type 1-8 | 12 | ground speed, kt |
//! | 2-3 | session, aircraft ids | 13 | track, deg |
//! | 4 | ICAO address, hex | 14-15 | latitude, longitude, deg |
//! | 5 | flight id | 16 | vertical rate, ft/min |
//! | 6-9 | dates and times generated, logged | 17 | squawk |
//! | 10 | callsign | 18-21 | alert, emergency, SPI, on ground |
//!
//! Transmission types 1 (identification), 2 (surface position), 3 (airborne position), 4
//! (airborne velocity), 5-8 (altitude, squawk, air-to-air, all-call) each fill the fields they
//! have; the other fields are empty.
//!
//! What receivers write beyond that, checked against readsb's writer (`net_io.c`,
//! `modesSendSBSOutput`, commit 0c87e59, which dump1090-fa's is the parent of):
//! - with `--gnss`, an altitude that is GNSS height carries an `H` suffix (`3125H`), and so
//!   does a geometric vertical rate (`-640H`): the altitude is then read as geometric
//!   ([`Update::altitude_is_geometric`]), the rate as a rate;
//! - latitude and longitude with six decimals, times with milliseconds; logs written by other
//!   tools have times without them (`12:00:01`) and ISO dates (`2023-07-01`), both read;
//! - 22 fields and a CR LF; a line of 21 fields (the on-ground flag left off) is read with no
//!   on-ground flag, and fields after the 22nd (a trailing comma) are ignored.

use crate::feed::Update;
use vfrcas_core::geometry::{FT_M, KT_M_S};

/// The longest line accepted; a longer one is dropped (and counted) so that a feed without
/// newlines cannot grow the buffer.
pub const MAX_LINE_BYTES: usize = 512;

/// A line that could not be used.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("SBS-1 line {line}: {reason}")]
pub struct SbsError {
    /// 1-based line number in the stream.
    pub line: u64,
    /// What is wrong, and in which field.
    pub reason: String,
}

/// What the reader has seen.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SbsStats {
    /// Lines read.
    pub lines: u64,
    /// MSG lines used.
    pub messages: u64,
    /// Lines of other record types (SEL, ID, AIR, STA, CLK) skipped.
    pub other_records: u64,
    /// Lines that could not be used.
    pub bad_lines: u64,
    /// Lines longer than [`MAX_LINE_BYTES`], dropped.
    pub overlong_lines: u64,
}

const FT_MIN_M_S: f64 = FT_M / 60.0;

fn opt_num(f: &str, name: &str, lo: f64, hi: f64) -> Result<Option<f64>, String> {
    let f = f.trim();
    if f.is_empty() {
        return Ok(None);
    }
    let x: f64 = f
        .parse()
        .map_err(|_| format!("{name}: '{f}' is not a number"))?;
    if !x.is_finite() || x < lo || x > hi {
        return Err(format!("{name}: {f} is outside [{lo}, {hi}]"));
    }
    Ok(Some(x))
}

/// A number with an optional `H` suffix (readsb's GNSS marker): the value, and whether the
/// suffix was there.
fn opt_num_h(f: &str, name: &str, lo: f64, hi: f64) -> Result<(Option<f64>, bool), String> {
    let t = f.trim();
    match t.strip_suffix(['H', 'h']) {
        Some(n) => Ok((opt_num(n, name, lo, hi)?, true)),
        None => Ok((opt_num(t, name, lo, hi)?, false)),
    }
}

/// The fewest fields of a MSG line: 21 (the on-ground flag, the 22nd, may be left off).
pub const MIN_FIELDS: usize = 21;

/// Parses one line. `Ok(None)` for a record that carries no MSG (SEL, ID, AIR, STA, CLK).
pub fn parse_line(line: &str) -> Result<Option<Update>, String> {
    let f: Vec<&str> = line.trim_end_matches(['\r', '\n']).split(',').collect();
    if f[0] != "MSG" {
        return if ["SEL", "ID", "AIR", "STA", "CLK"].contains(&f[0]) {
            Ok(None)
        } else {
            Err(format!(
                "record type '{}' is not MSG, SEL, ID, AIR, STA or CLK",
                f[0].chars().take(16).collect::<String>()
            ))
        };
    }
    if f.len() < MIN_FIELDS {
        return Err(format!(
            "expected 22 fields (or 21 without the on-ground flag), got {}",
            f.len()
        ));
    }
    // The transmission type is checked, not used: every type fills only the fields it has.
    let _kind: u8 = f[1]
        .trim()
        .parse()
        .ok()
        .filter(|k| (1..=8).contains(k))
        .ok_or_else(|| format!("transmission type: '{}' is not 1 to 8", f[1]))?;
    let icao = crate::feed::parse_icao(f[4])
        .ok_or_else(|| format!("ICAO address: '{}' is not 6 hex digits", f[4]))?;
    let mut u = Update {
        icao,
        ..Update::default()
    };
    let callsign = f[10].trim();
    if !callsign.is_empty() {
        u.callsign = Some(callsign.to_string());
    }
    let (altitude_ft, geometric) = opt_num_h(f[11], "altitude", -2000.0, 100_000.0)?;
    u.altitude_m = altitude_ft.map(|ft| ft * FT_M);
    u.altitude_is_geometric = geometric && altitude_ft.is_some();
    u.ground_speed_m_s = opt_num(f[12], "ground speed", 0.0, 2000.0)?.map(|kt| kt * KT_M_S);
    u.track_rad = opt_num(f[13], "track", -360.0, 360.0)?.map(|d| d.rem_euclid(360.0).to_radians());
    let lat = opt_num(f[14], "latitude", -90.0, 90.0)?;
    let lon = opt_num(f[15], "longitude", -180.0, 180.0)?;
    u.lat_lon_deg = match (lat, lon) {
        (Some(a), Some(b)) => Some((a, b)),
        (None, None) => None,
        _ => return Err("latitude and longitude: one is given without the other".into()),
    };
    u.vertical_rate_m_s = opt_num_h(f[16], "vertical rate", -30_000.0, 30_000.0)?
        .0
        .map(|fpm| fpm * FT_MIN_M_S);
    u.on_ground = match f.get(21).map_or("", |g| g.trim()) {
        "" => None,
        "0" => Some(false),
        "-1" | "1" => Some(true),
        other => return Err(format!("on ground: '{other}' is not 0, 1 or -1")),
    };
    Ok(Some(u))
}

/// An incremental SBS-1 reader: bytes in (any split), updates out.
#[derive(Debug, Default)]
pub struct Reader {
    buf: Vec<u8>,
    overlong: bool,
    /// Counters.
    pub stats: SbsStats,
    /// The last line that could not be used.
    pub last_error: Option<SbsError>,
}

impl Reader {
    /// A reader.
    pub fn new() -> Self {
        Self::default()
    }

    /// Feeds bytes and returns the updates of every line they complete.
    pub fn push(&mut self, bytes: &[u8]) -> Vec<Update> {
        let mut out = Vec::new();
        for &b in bytes {
            if b == b'\n' {
                let line = std::mem::take(&mut self.buf);
                if std::mem::take(&mut self.overlong) {
                    self.stats.lines += 1;
                    self.stats.overlong_lines += 1;
                    continue;
                }
                if let Some(u) = self.line(&line) {
                    out.push(u);
                }
            } else if self.buf.len() < MAX_LINE_BYTES {
                self.buf.push(b);
            } else {
                self.overlong = true;
            }
        }
        out
    }

    fn line(&mut self, bytes: &[u8]) -> Option<Update> {
        let text = String::from_utf8_lossy(bytes);
        if text.trim().is_empty() {
            return None;
        }
        self.stats.lines += 1;
        match parse_line(&text) {
            Ok(Some(u)) => {
                self.stats.messages += 1;
                Some(u)
            }
            Ok(None) => {
                self.stats.other_records += 1;
                None
            }
            Err(reason) => {
                self.stats.bad_lines += 1;
                self.last_error = Some(SbsError {
                    line: self.stats.lines,
                    reason,
                });
                None
            }
        }
    }
}

/// Formats an update as an SBS-1 MSG line (transmission type 3 if it has a position, 4 if only
/// a velocity, 1 otherwise), as dump1090 writes it: altitude in whole feet, ground speed in
/// whole knots, track in whole degrees, latitude and longitude to five decimals. For test
/// feeds and simulators.
pub fn format_line(u: &Update, date: &str, time: &str) -> String {
    let kind = if u.lat_lon_deg.is_some() {
        3
    } else if u.ground_speed_m_s.is_some() {
        4
    } else {
        1
    };
    let num = |x: Option<f64>, scale: f64, digits: usize| {
        x.map_or(String::new(), |v| format!("{:.*}", digits, v / scale))
    };
    let (lat, lon) = u
        .lat_lon_deg
        .map_or((String::new(), String::new()), |(a, b)| {
            (format!("{a:.5}"), format!("{b:.5}"))
        });
    format!(
        "MSG,{kind},1,1,{:06X},1,{date},{time},{date},{time},{},{},{},{},{lat},{lon},{},,0,0,0,{}",
        u.icao,
        u.callsign.as_deref().unwrap_or(""),
        num(u.altitude_m, FT_M, 0),
        num(u.ground_speed_m_s, KT_M_S, 0),
        num(u.track_rad.map(f64::to_degrees), 1.0, 0),
        num(u.vertical_rate_m_s, FT_MIN_M_S, 0),
        match u.on_ground {
            Some(true) => "-1",
            Some(false) => "0",
            None => "",
        }
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    const POSITION: &str = "MSG,3,1,1,4CA2D6,1,2021/10/01,12:00:00.000,2021/10/01,12:00:00.000,,38000,,,52.25720,3.91937,,,0,0,0,0";
    const VELOCITY: &str = "MSG,4,1,1,4CA2D6,1,2021/10/01,12:00:00.000,2021/10/01,12:00:00.000,,,159,182.9,,,-832,,0,0,0,0";

    #[test]
    fn position_and_velocity_lines() {
        let p = parse_line(POSITION).unwrap().unwrap();
        assert_eq!(p.icao, 0x4CA2D6);
        assert_eq!(p.lat_lon_deg, Some((52.2572, 3.91937)));
        assert!((p.altitude_m.unwrap() - 11_582.4).abs() < 1e-9);
        assert_eq!(p.on_ground, Some(false));
        assert_eq!(p.ground_speed_m_s, None);
        let v = parse_line(VELOCITY).unwrap().unwrap();
        assert!((v.ground_speed_m_s.unwrap() - 159.0 * KT_M_S).abs() < 1e-12);
        assert!((v.track_rad.unwrap().to_degrees() - 182.9).abs() < 1e-9);
        assert!((v.vertical_rate_m_s.unwrap() + 832.0 * FT_M / 60.0).abs() < 1e-12);
        assert_eq!(v.lat_lon_deg, None);
    }

    #[test]
    fn a_non_icao_address_is_its_own_track() {
        let tisb = parse_line(&POSITION.replace("4CA2D6", "~4CA2D6"))
            .unwrap()
            .unwrap();
        let adsb = parse_line(POSITION).unwrap().unwrap();
        assert_ne!(tisb.icao, adsb.icao);
        assert_eq!(crate::feed::icao_id(tisb.icao), "~4CA2D6");
        assert_eq!(crate::feed::icao_id(adsb.icao), "4CA2D6");
        assert_eq!(crate::feed::parse_icao("~4ca2d6"), Some(tisb.icao));
        assert_eq!(crate::feed::parse_icao("~+1"), None);
    }

    #[test]
    fn bad_lines_say_which_field() {
        let cases = [
            (POSITION.replace("4CA2D6", "XYZ"), "ICAO address"),
            (
                POSITION.replace("52.25720", "95.0"),
                "latitude: 95.0 is outside",
            ),
            (
                POSITION.replace("3.91937", ""),
                "one is given without the other",
            ),
            (POSITION.replace("38000", "NaN"), "altitude"),
            (POSITION.replace("MSG,3", "MSG,9"), "transmission type"),
            (
                "MSG,3,1,1".to_string(),
                "expected 22 fields (or 21 without the on-ground flag), got 4",
            ),
            (POSITION.replace("38000", "38000X"), "altitude: '38000X'"),
            ("HELLO,1".to_string(), "record type 'HELLO'"),
        ];
        for (line, want) in cases {
            let e = parse_line(&line).unwrap_err();
            assert!(e.contains(want), "{line}: {e}");
        }
        assert_eq!(
            parse_line(
                "STA,,5,179,400AE7,10103,2008/11/28,14:58:51.153,2008/11/28,14:58:51.153,RM"
            ),
            Ok(None)
        );
    }

    #[test]
    fn the_reader_counts_and_survives_any_split_and_overlong_lines() {
        let mut stream = format!("{POSITION}\r\n{VELOCITY}\nnot sbs\n\n");
        stream.push_str(&"x".repeat(10_000));
        stream.push('\n');
        stream.push_str(POSITION);
        stream.push('\n');
        for split in [1, 5, 100, stream.len()] {
            let mut r = Reader::new();
            let n: usize = stream
                .as_bytes()
                .chunks(split)
                .map(|c| r.push(c).len())
                .sum();
            assert_eq!(n, 3);
            assert_eq!(r.stats.bad_lines, 1);
            assert_eq!(r.stats.overlong_lines, 1);
            assert_eq!(r.last_error.as_ref().unwrap().line, 3);
            assert!(r.buf.len() <= MAX_LINE_BYTES);
        }
    }

    #[test]
    fn format_then_parse() {
        let u = Update {
            icao: 0xABCDEF,
            lat_lon_deg: Some((48.123456, -2.5)),
            altitude_m: Some(1000.0 * FT_M),
            ground_speed_m_s: Some(100.0 * KT_M_S),
            track_rad: Some(90f64.to_radians()),
            vertical_rate_m_s: Some(0.0),
            callsign: Some("AFR12".into()),
            on_ground: Some(false),
            category: None,
            class: None,
            altitude_is_geometric: false,
        };
        let line = format_line(&u, "2026/12/13", "12:00:00.000");
        let back = parse_line(&line).unwrap().unwrap();
        assert_eq!(back.lat_lon_deg, Some((48.12346, -2.5)));
        assert_eq!(back.callsign.as_deref(), Some("AFR12"));
        assert!((back.altitude_m.unwrap() - 304.8).abs() < 1e-9);
        assert!((back.track_rad.unwrap() - u.track_rad.unwrap()).abs() < 1e-12);
    }
}

//! The `aircraft.json` snapshot that readsb, tar1090 and dump1090-fa write (and serve at
//! `/data/aircraft.json`): every aircraft the receiver holds, with how long ago each was last
//! heard. One document:
//!
//! `{"now": 1700000000.1, "messages": 123456, "aircraft": [{"hex": "4840d6", "flight":
//!   "KLM1023 ", "lat": 52.1, "lon": 4.7, "alt_baro": 3000, "alt_geom": 3100, "gs": 120.5,
//!   "track": 181.2, "baro_rate": -64, "category": "A1", "seen": 0.2, "seen_pos": 0.4,
//!   "type": "adsb_icao"}, ...]}`
//!
//! with `now` in s since the epoch, altitudes in ft (`alt_baro` is `"ground"` on the ground),
//! `gs` in kt, `track` in degrees true, `baro_rate` / `geom_rate` in ft/min, `seen` (any
//! message) and `seen_pos` (the position) in s before `now`. A `hex` starting with `~` is not
//! an ICAO address (TIS-B track files, anonymous addresses): it is flagged with
//! [`crate::feed::NON_ICAO`], as SBS-1's `~` is, so it never shares a track with an ICAO one.
//! The emitter `category` (A1..A7, B1 glider, B2 lighter than air, B4 ultralight, B6 UAV, C1
//! and C2 surface vehicles, ...) gives the class ([`AircraftClass::from_emitter_code`]) and,
//! through it, the category for the rules of the air.
//!
//! dump1090-mutability's older documents have `altitude` (ft or `"ground"`), `speed` (kt),
//! `vert_rate` (ft/min), `track` and `seen_pos`: they are read too.
//!
//! One aircraft with a bad field is left out and counted, the others are kept; a document
//! that is not one (not JSON, no `now`, no `aircraft` list) is an error.

use serde_json::{Map, Value};
use vfrcas_core::class::AircraftClass;
use vfrcas_core::geometry::{FT_M, KT_M_S};

use crate::feed::{parse_icao, Update, MAX_GROUND_SPEED_M_S, MAX_VERTICAL_RATE_M_S};

const FT_MIN_M_S: f64 = FT_M / 60.0;

/// One aircraft of a snapshot.
#[derive(Clone, Debug, PartialEq)]
pub struct Aircraft {
    /// What the snapshot says about it, in SI units.
    pub update: Update,
    /// When its position was heard, s since the epoch (`now - seen_pos`); `None` without a
    /// position.
    pub position_time_s: Option<f64>,
    /// When it was last heard at all, s since the epoch (`now - seen`), the time of its
    /// velocity; `now` when the document has no `seen`.
    pub heard_time_s: f64,
    /// `seen_pos`, s: how old the position was when the snapshot was written.
    pub seen_pos_s: Option<f64>,
    /// The source of the data (`type`: `adsb_icao`, `mlat`, `tisb_trackfile`, ...), when given.
    pub source: Option<String>,
}

/// An aircraft (or a document) that could not be used, and why.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{}", self.describe())]
pub struct AircraftJsonError {
    /// The aircraft's 0-based index in the `aircraft` list; `None` for the document itself.
    pub index: Option<usize>,
    /// Its `hex`, when it could be read.
    pub hex: Option<String>,
    /// The field at fault.
    pub field: String,
    /// What is wrong.
    pub reason: String,
}

impl AircraftJsonError {
    fn describe(&self) -> String {
        match (self.index, &self.hex) {
            (Some(i), Some(h)) => format!(
                "aircraft.json: aircraft {i} ({h}): field '{}': {}",
                self.field, self.reason
            ),
            (Some(i), None) => format!(
                "aircraft.json: aircraft {i}: field '{}': {}",
                self.field, self.reason
            ),
            (None, _) => format!("aircraft.json: '{}': {}", self.field, self.reason),
        }
    }
}

/// One document, read.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Snapshot {
    /// `now`: when it was written, s since the epoch.
    pub now_s: f64,
    /// `messages`: the receiver's message count, when given.
    pub messages: Option<u64>,
    /// The aircraft that could be read.
    pub aircraft: Vec<Aircraft>,
    /// The aircraft left out, one error each.
    pub bad: Vec<AircraftJsonError>,
}

struct Fields<'a> {
    obj: &'a Map<String, Value>,
    index: usize,
    hex: Option<String>,
}

impl Fields<'_> {
    fn err(&self, field: &str, reason: impl Into<String>) -> AircraftJsonError {
        AircraftJsonError {
            index: Some(self.index),
            hex: self.hex.clone(),
            field: field.into(),
            reason: reason.into(),
        }
    }

    /// A number field within [lo, hi]; absent or null: `None`.
    fn num(&self, field: &str, lo: f64, hi: f64) -> Result<Option<f64>, AircraftJsonError> {
        match self.obj.get(field) {
            None | Some(Value::Null) => Ok(None),
            Some(Value::Number(n)) => {
                let x = n
                    .as_f64()
                    .ok_or_else(|| self.err(field, format!("{n} is not a number")))?;
                if !(lo..=hi).contains(&x) {
                    return Err(self.err(field, format!("{x} is outside [{lo}, {hi}]")));
                }
                Ok(Some(x))
            }
            Some(v) => Err(self.err(field, format!("{} is not a number", short(v)))),
        }
    }

    /// An altitude field, ft: a number, or `"ground"`.
    fn altitude(&self, field: &str) -> Result<Option<Altitude>, AircraftJsonError> {
        match self.obj.get(field) {
            Some(Value::String(s)) if s == "ground" => Ok(Some(Altitude::Ground)),
            Some(Value::String(s)) => Err(self.err(
                field,
                format!("'{}' is not a number of feet or \"ground\"", clip(s)),
            )),
            _ => Ok(self
                .num(field, -2000.0, 200_000.0)?
                .map(|ft| Altitude::Feet(ft * FT_M))),
        }
    }

    fn string(&self, field: &str) -> Result<Option<&str>, AircraftJsonError> {
        match self.obj.get(field) {
            None | Some(Value::Null) => Ok(None),
            Some(Value::String(s)) => Ok(Some(s)),
            Some(v) => Err(self.err(field, format!("{} is not a string", short(v)))),
        }
    }
}

enum Altitude {
    Ground,
    Feet(f64),
}

fn clip(s: &str) -> String {
    s.chars().take(24).collect()
}

fn short(v: &Value) -> String {
    clip(&v.to_string())
}

/// Reads one aircraft of the list, at the document's `now`.
fn aircraft(v: &Value, index: usize, now: f64) -> Result<Aircraft, AircraftJsonError> {
    let Some(obj) = v.as_object() else {
        return Err(AircraftJsonError {
            index: Some(index),
            hex: None,
            field: "".into(),
            reason: format!("{} is not an object", short(v)),
        });
    };
    let mut f = Fields {
        obj,
        index,
        hex: None,
    };
    let hex = f
        .string("hex")?
        .ok_or_else(|| f.err("hex", "missing"))?
        .to_string();
    let icao = parse_icao(&hex).ok_or_else(|| {
        f.err(
            "hex",
            format!("'{}' is not a 24-bit hex address", clip(&hex)),
        )
    })?;
    f.hex = Some(hex.trim().to_string());
    let mut u = Update {
        icao,
        ..Update::default()
    };
    u.callsign = f
        .string("flight")?
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(clip);
    let lat = f.num("lat", -90.0, 90.0)?;
    let lon = f.num("lon", -180.0, 180.0)?;
    if let (Some(lat), Some(lon)) = (lat, lon) {
        u.lat_lon_deg = Some((lat, lon));
    }
    let baro = match f.altitude("alt_baro")? {
        Some(a) => Some(a),
        None => f.altitude("altitude")?,
    };
    match baro {
        Some(Altitude::Ground) => u.on_ground = Some(true),
        Some(Altitude::Feet(m)) => {
            u.altitude_m = Some(m);
            u.on_ground = Some(false);
        }
        None => {}
    }
    if u.altitude_m.is_none() && u.on_ground != Some(true) {
        if let Some(m) = f.num("alt_geom", -2000.0, 200_000.0)? {
            u.altitude_m = Some(m * FT_M);
            u.altitude_is_geometric = true;
        }
    }
    let max_kt = MAX_GROUND_SPEED_M_S / KT_M_S;
    let gs = match f.num("gs", 0.0, max_kt)? {
        Some(x) => Some(x),
        None => f.num("speed", 0.0, max_kt)?,
    };
    u.ground_speed_m_s = gs.map(|kt| kt * KT_M_S);
    u.track_rad = f
        .num("track", -360.0, 720.0)?
        .map(|d| d.rem_euclid(360.0).to_radians());
    let max_fpm = MAX_VERTICAL_RATE_M_S / FT_MIN_M_S;
    // The rate of the altitude given: barometric with a barometric altitude.
    let rate_fields: [&str; 3] = if u.altitude_is_geometric {
        ["geom_rate", "baro_rate", "vert_rate"]
    } else {
        ["baro_rate", "geom_rate", "vert_rate"]
    };
    for r in rate_fields {
        if let Some(fpm) = f.num(r, -max_fpm, max_fpm)? {
            u.vertical_rate_m_s = Some(fpm * FT_MIN_M_S);
            break;
        }
    }
    if let Some(c) = f.string("category")? {
        u.class = AircraftClass::from_emitter_code(c);
        u.category = u.class.and_then(AircraftClass::category);
    }
    let seen = f.num("seen", 0.0, 1e6)?;
    let seen_pos = f.num("seen_pos", 0.0, 1e6)?;
    let source = f.string("type")?.map(clip);
    let position_time_s = u
        .lat_lon_deg
        .map(|_| now - seen_pos.or(seen).unwrap_or(0.0));
    Ok(Aircraft {
        update: u,
        position_time_s,
        heard_time_s: now - seen.unwrap_or(0.0),
        seen_pos_s: seen_pos,
        source,
    })
}

fn doc_err(field: &str, reason: impl Into<String>) -> AircraftJsonError {
    AircraftJsonError {
        index: None,
        hex: None,
        field: field.into(),
        reason: reason.into(),
    }
}

/// Reads one parsed document.
pub fn from_value(doc: &Value) -> Result<Snapshot, AircraftJsonError> {
    let Some(obj) = doc.as_object() else {
        return Err(doc_err("", "the document is not a JSON object"));
    };
    let now_s = match obj.get("now") {
        Some(Value::Number(n)) => n.as_f64().filter(|x| x.is_finite() && *x >= 0.0),
        _ => None,
    }
    .ok_or_else(|| doc_err("now", "missing or not a time in s since the epoch"))?;
    let list = match obj.get("aircraft") {
        Some(Value::Array(a)) => a,
        _ => return Err(doc_err("aircraft", "missing or not a list")),
    };
    let mut snap = Snapshot {
        now_s,
        messages: obj.get("messages").and_then(Value::as_u64),
        ..Snapshot::default()
    };
    for (i, a) in list.iter().enumerate() {
        match aircraft(a, i, now_s) {
            Ok(a) => snap.aircraft.push(a),
            Err(e) => snap.bad.push(e),
        }
    }
    Ok(snap)
}

/// Reads one document's text.
pub fn parse(bytes: &[u8]) -> Result<Snapshot, AircraftJsonError> {
    let v: Value =
        serde_json::from_slice(bytes).map_err(|e| doc_err("", format!("not JSON: {e}")))?;
    from_value(&v)
}

/// Whether `bytes` look like aircraft.json documents (an object with `now` and `aircraft`
/// near its start), for telling them from the other JSON recordings.
pub fn sniff(bytes: &[u8]) -> bool {
    let head = &bytes[..bytes.len().min(4096)];
    let first = head.iter().position(|b| !b.is_ascii_whitespace());
    let has = |k: &[u8]| head.windows(k.len()).any(|w| w == k);
    first.is_some_and(|i| head[i] == b'{') && has(b"\"now\"") && has(b"\"aircraft\"")
}

/// Which positions are new: the last position time taken of each address, so that a
/// position seen in several snapshots is taken once.
#[derive(Clone, Debug, Default)]
pub struct Fresh {
    last: std::collections::HashMap<u32, (f64, (f64, f64))>,
}

impl Fresh {
    /// The most addresses remembered; beyond it the oldest are forgotten.
    pub const MAX: usize = 16384;

    /// A tracker that has taken nothing.
    pub fn new() -> Self {
        Self::default()
    }

    /// True (and remembered) when the aircraft's position is newer than the last taken.
    /// `now` and `seen_pos` are written to 0.1 s, so the same position read again can
    /// seem up to 0.1 s newer: a position at the same place less than 0.15 s later is the
    /// same one.
    pub fn take(&mut self, a: &Aircraft) -> bool {
        let (Some(t), Some(pos)) = (a.position_time_s, a.update.lat_lon_deg) else {
            return false;
        };
        if let Some(&(lt, lpos)) = self.last.get(&a.update.icao) {
            let moved = lpos != pos;
            if t <= lt || (!moved && t < lt + 0.15) {
                return false;
            }
        }
        if self.last.len() >= Self::MAX && !self.last.contains_key(&a.update.icao) {
            // Forget the half heard longest ago.
            let mut times: Vec<f64> = self.last.values().map(|v| v.0).collect();
            times.sort_by(f64::total_cmp);
            let cut = times[times.len() / 2];
            self.last.retain(|_, v| v.0 > cut);
        }
        self.last.insert(a.update.icao, (t, pos));
        true
    }
}

/// A log of aircraft.json documents that cannot be read. (Its own type, not
/// [`crate::recording::RecordingError`], so that `recording` can call this module without an
/// import circle: `RecordingError { path: e.path, reason: e.reason }`.)
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{path}: {reason}")]
pub struct SnapshotLogError {
    /// The file.
    pub path: String,
    /// What is wrong, and where.
    pub reason: String,
}

/// What [`read_snapshots_counted`] read.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SnapshotStats {
    /// Documents read.
    pub documents: u64,
    /// Aircraft entries in them.
    pub aircraft: u64,
    /// Positions taken (each once).
    pub positions: u64,
    /// Entries whose position was one already taken, or that had none.
    pub repeated_or_no_position: u64,
    /// Entries left out for a bad field.
    pub bad: u64,
}

/// Reads a log of aircraft.json documents (one document, JSON Lines of them, or documents one
/// after the other: what `while true; do cat aircraft.json; echo; sleep 1; done > log`
/// records; gzipped or not) as time-stamped updates, each position once, at its time
/// (`now - seen_pos`, s since the epoch), in time order.
pub fn read_snapshots(bytes: &[u8], path: &str) -> Result<Vec<(f64, Update)>, SnapshotLogError> {
    read_snapshots_counted(bytes, path).map(|r| r.0)
}

/// [`read_snapshots`], with what was read and left out.
pub fn read_snapshots_counted(
    bytes: &[u8],
    path: &str,
) -> Result<(Vec<(f64, Update)>, SnapshotStats), SnapshotLogError> {
    let fail = |reason: String| SnapshotLogError {
        path: path.into(),
        reason,
    };
    let unzipped;
    let bytes = if bytes.starts_with(&[0x1f, 0x8b]) {
        let mut out = Vec::new();
        std::io::Read::read_to_end(&mut flate2::read::MultiGzDecoder::new(bytes), &mut out)
            .map_err(|e| fail(format!("gzip: {e}")))?;
        unzipped = out;
        &unzipped[..]
    } else {
        bytes
    };
    let mut fresh = Fresh::new();
    let mut stats = SnapshotStats::default();
    let mut out = Vec::new();
    let mut docs = serde_json::Deserializer::from_slice(bytes).into_iter::<Value>();
    loop {
        let offset = docs.byte_offset();
        let doc = match docs.next() {
            None => break,
            Some(Ok(d)) => d,
            Some(Err(e)) => {
                return Err(fail(format!(
                    "document {} (byte {offset}): not JSON: {e}",
                    stats.documents + 1
                )))
            }
        };
        stats.documents += 1;
        let snap =
            from_value(&doc).map_err(|e| fail(format!("document {}: {e}", stats.documents)))?;
        stats.aircraft += (snap.aircraft.len() + snap.bad.len()) as u64;
        stats.bad += snap.bad.len() as u64;
        for a in snap.aircraft {
            if fresh.take(&a) {
                stats.positions += 1;
                out.push((a.position_time_s.unwrap_or(snap.now_s), a.update));
            } else {
                stats.repeated_or_no_position += 1;
            }
        }
    }
    if stats.documents == 0 {
        return Err(fail("no aircraft.json document".into()));
    }
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ok((out, stats))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::feed::{icao_id, NON_ICAO};
    use vfrcas_core::traffic::Category;

    const READSB: &str = r#"{ "now" : 1700000000.1,
  "messages" : 123456,
  "aircraft" : [
    {"hex":"4840d6","type":"adsb_icao","flight":"KLM1023 ","alt_baro":3000,"alt_geom":3125,"gs":120.5,"track":181.2,"baro_rate":-640,"geom_rate":-600,"category":"A1","lat":52.1,"lon":4.7,"seen_pos":0.4,"seen":0.2,"rssi":-20.1},
    {"hex":"~2d4e1f","type":"tisb_trackfile","alt_baro":"ground","gs":12,"track":-90,"lat":52.2,"lon":4.8,"seen_pos":3.1,"seen":3.1},
    {"hex":"3c6444","category":"B1","alt_geom":2000,"geom_rate":300,"lat":52.3,"lon":4.9,"seen_pos":1.0,"seen":0.5},
    {"hex":"3c6445","alt_baro":1500,"lat":"52.3","lon":4.9,"seen":0.5},
    {"hex":"3c6446","category":"B2","seen":10.0},
    {"hex":"nothex","lat":52.0,"lon":4.0},
    {"hex":"3c6447","lat":95.0,"lon":4.0}
  ]
}"#;

    #[test]
    fn a_readsb_document_is_read_in_si_units() {
        let s = parse(READSB.as_bytes()).unwrap();
        assert_eq!((s.now_s, s.messages), (1700000000.1, Some(123456)));
        assert_eq!(s.aircraft.len(), 4);
        let a = &s.aircraft[0];
        let u = &a.update;
        assert_eq!(icao_id(u.icao), "4840D6");
        assert_eq!(u.callsign.as_deref(), Some("KLM1023"));
        assert_eq!(u.lat_lon_deg, Some((52.1, 4.7)));
        assert!((u.altitude_m.unwrap() - 914.4).abs() < 1e-9);
        assert!(!u.altitude_is_geometric);
        assert!((u.ground_speed_m_s.unwrap() - 120.5 * 1852.0 / 3600.0).abs() < 1e-9);
        assert!((u.track_rad.unwrap() - 181.2f64.to_radians()).abs() < 1e-12);
        assert!((u.vertical_rate_m_s.unwrap() + 640.0 * 0.3048 / 60.0).abs() < 1e-12);
        assert_eq!(u.category, Some(Category::Powered));
        assert_eq!(u.on_ground, Some(false));
        assert!((a.position_time_s.unwrap() - 1699999999.7).abs() < 1e-6);
        assert!((a.heard_time_s - 1699999999.9).abs() < 1e-6);
        assert_eq!(a.source.as_deref(), Some("adsb_icao"));
        // A TIS-B track file: not an ICAO address, on the ground, its track wrapped.
        let t = &s.aircraft[1].update;
        assert_eq!(t.icao, 0x2d4e1f | NON_ICAO);
        assert_eq!(icao_id(t.icao), "~2D4E1F");
        assert_eq!((t.on_ground, t.altitude_m), (Some(true), None));
        assert!((t.track_rad.unwrap() - 270f64.to_radians()).abs() < 1e-12);
        // A glider with only a geometric altitude, and its geometric rate.
        let g = &s.aircraft[2].update;
        assert_eq!(g.category, Some(Category::Glider));
        assert!(g.altitude_is_geometric);
        assert!((g.vertical_rate_m_s.unwrap() - 300.0 * 0.3048 / 60.0).abs() < 1e-12);
        // No position: no position time; a balloon.
        let b = &s.aircraft[3];
        assert_eq!(
            (b.position_time_s, b.update.category),
            (None, Some(Category::Balloon))
        );
        // The bad ones, each named, the others kept.
        let bad: Vec<String> = s.bad.iter().map(|e| e.to_string()).collect();
        assert_eq!(
            bad,
            [
                "aircraft.json: aircraft 3 (3c6445): field 'lat': \"52.3\" is not a number",
                "aircraft.json: aircraft 5: field 'hex': 'nothex' is not a 24-bit hex address",
                "aircraft.json: aircraft 6 (3c6447): field 'lat': 95 is outside [-90, 90]",
            ]
        );
    }

    #[test]
    fn the_older_dump1090_format_is_read() {
        let doc = r#"{"now":1500000000.0,"messages":42,"aircraft":[
            {"hex":"a1b2c3","squawk":"1200","flight":"N123AB  ","lat":40.5,"lon":-74.1,"nucp":7,"seen_pos":1.5,"altitude":4500,"vert_rate":128,"track":90,"speed":110,"category":"A1","mlat":[],"tisb":[],"messages":50,"seen":0.5,"rssi":-25.0},
            {"hex":"a1b2c4","altitude":"ground","speed":5,"lat":40.6,"lon":-74.2,"seen_pos":0.0,"seen":0.0}]}"#;
        let s = parse(doc.as_bytes()).unwrap();
        assert!(s.bad.is_empty(), "{:?}", s.bad);
        let u = &s.aircraft[0].update;
        assert!((u.altitude_m.unwrap() - 4500.0 * 0.3048).abs() < 1e-9);
        assert!((u.ground_speed_m_s.unwrap() - 110.0 * 1852.0 / 3600.0).abs() < 1e-9);
        assert!((u.vertical_rate_m_s.unwrap() - 128.0 * 0.3048 / 60.0).abs() < 1e-12);
        assert_eq!(s.aircraft[0].position_time_s, Some(1499999998.5));
        assert_eq!(s.aircraft[1].update.on_ground, Some(true));
    }

    #[test]
    fn bad_documents_are_errors_that_say_why() {
        let e = |d: &str| parse(d.as_bytes()).unwrap_err().to_string();
        assert!(e("[1, 2]").contains("not a JSON object"));
        assert!(e("{\"aircraft\": []}").contains("'now': missing"));
        assert!(e("{\"now\": 1}").contains("'aircraft': missing or not a list"));
        assert!(e("{\"now\": 1, ").contains("not JSON"));
        let s = parse(br#"{"now": 1, "aircraft": [7, {"hex": 5}, {"hex": "abc", "alt_baro": "high"}, {"hex":"abd","gs":-3}]}"#).unwrap();
        let bad: Vec<String> = s.bad.iter().map(|e| e.to_string()).collect();
        assert_eq!(bad.len(), 4, "{bad:?}");
        assert!(bad[0].contains("aircraft 0: field '': 7 is not an object"));
        assert!(bad[1].contains("aircraft 1: field 'hex': 5 is not a string"));
        assert!(bad[2].contains("aircraft 2 (abc): field 'alt_baro': 'high' is not"));
        assert!(bad[3].contains("aircraft 3 (abd): field 'gs': -3 is outside"));
    }

    /// dump1090's `category` gives the class and, through it, the category for the rules of
    /// the air, the same as MAVLink's emitter type of that class does.
    #[test]
    fn emitter_categories_map_as_mavlink_emitter_types() {
        use crate::mavlink::emitter_category as mav;
        for (c, t) in [
            ("A1", 1),
            ("A7", 7),
            ("B1", 9),
            ("B2", 10),
            ("B3", 11),
            ("B4", 12),
            ("B6", 14),
            ("B7", 15),
            ("C1", 17),
            ("C2", 18),
            ("C3", 19),
        ] {
            let class = AircraftClass::from_emitter_code(c).unwrap();
            assert_eq!(class.mavlink(), t, "{c}");
            assert_eq!(class.category(), mav(t), "{c}");
        }
        let cat = |c: &str| {
            let doc = format!(
                r#"{{"now": 1, "aircraft": [{{"hex": "4840d6", "category": "{c}", "lat": 52.1, "lon": 4.7, "seen_pos": 0.1}}]}}"#
            );
            let a = parse(doc.as_bytes()).unwrap().aircraft.remove(0).update;
            (a.category, a.class)
        };
        assert_eq!(
            cat("A3"),
            (Some(Category::Powered), Some(AircraftClass::Large))
        );
        assert_eq!(
            cat("B1"),
            (Some(Category::Glider), Some(AircraftClass::Glider))
        );
        assert_eq!(
            cat("B2"),
            (Some(Category::Balloon), Some(AircraftClass::LighterThanAir))
        );
        assert_eq!(
            cat("B4"),
            (Some(Category::Powered), Some(AircraftClass::Ultralight)),
            "ultralight"
        );
        assert_eq!(
            cat("B6"),
            (None, Some(AircraftClass::Uav)),
            "UAV: unknown, taken as powered"
        );
        assert_eq!(cat("C1"), (None, Some(AircraftClass::SurfaceEmergency)));
        assert_eq!(cat("A0"), (None, None));
    }

    #[test]
    fn a_log_of_snapshots_gives_each_position_once() {
        let doc = |now: f64, seen_pos: f64, lat: f64| {
            format!(
                "{{\"now\":{now},\"aircraft\":[{{\"hex\":\"4840d6\",\"lat\":{lat},\"lon\":4.7,\"alt_baro\":3000,\"seen_pos\":{seen_pos},\"seen\":0.1}},{{\"hex\":\"bad\",\"lat\":\"x\"}}]}}"
            )
        };
        // JSON Lines, then two documents glued together (a file without a final newline).
        let log = format!(
            "{}\n{}\n{}{}\n\n",
            doc(100.0, 0.3, 52.0),
            doc(101.0, 1.2, 52.0), // the same position, 0.1 s "newer" by rounding
            doc(102.0, 0.5, 52.01),
            doc(103.0, 0.2, 52.02)
        );
        let (rows, stats) = read_snapshots_counted(log.as_bytes(), "log").unwrap();
        let times: Vec<f64> = rows.iter().map(|r| (r.0 * 10.0).round() / 10.0).collect();
        assert_eq!(times, [99.7, 101.5, 102.8]);
        assert_eq!(stats.documents, 4);
        assert_eq!(
            (stats.positions, stats.repeated_or_no_position, stats.bad),
            (3, 1, 4)
        );
        let e = read_snapshots(b"{\"now\":1,\"aircraft\":[]}\n{oops", "log").unwrap_err();
        assert!(
            e.to_string()
                .starts_with("log: document 2 (byte 23): not JSON"),
            "{e}"
        );
        assert!(read_snapshots(b"  ", "log")
            .unwrap_err()
            .to_string()
            .contains("no aircraft.json"));
        assert!(sniff(doc(1.0, 0.0, 1.0).as_bytes()));
        assert!(!sniff(b"[{\"timestamp\": 1}]"));
    }
}

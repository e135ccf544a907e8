//! Recorded ADS-B traffic: JSON rows (a JSON list of rows, or one row per line, JSON Lines,
//! gzipped or not), CSV rows with a header line (`recording/csv.rs`), SBS-1 logs and Beast
//! captures.
//!
//! JSON rows come in three families, told apart per row by the time field's name:
//!
//! - the `traffic` Python package's rows (`data/adsb/quickstart.json.gz`, OpenSky data
//!   renamed): `{"timestamp": 1633608773000, "icao24": "0101de", "callsign": "MSR799",
//!   "latitude": 48.48, "longitude": 3.83, "altitude": 13650.0, "groundspeed": 325.0,
//!   "track": 311.1, "vertical_rate": -896.0, "onground": false, "squawk": "1000"}`, with
//!   `timestamp` in ms since the epoch, `altitude` in ft (barometric; `geoaltitude`, ft, is
//!   used when it is missing, marked geometric), `groundspeed` in kt, `track` in degrees true
//!   and `vertical_rate` in ft/min;
//! - rs1090 / jet1090's JSON Lines, one object per decoded message, with the same names and
//!   units but `timestamp` in s since the epoch (a float), and `frame`, `df`, `bds` and the
//!   message's own fields: `{"timestamp": 1581502025.04, "frame": "8d48520a...", "df": "17",
//!   "icao24": "48520a", "bds": "09", "groundspeed": 395.3, "track": 353.8,
//!   "vertical_rate": 0}`; `source: "GNSS"` marks an airborne position's altitude geometric,
//!   and a DF18 row's address is non-ICAO when its frame says so
//!   ([`crate::modes::AdsbFrame::address`]);
//! - OpenSky's state vectors with OpenSky's own names (the REST API's history, the Impala
//!   `state_vectors_data4` table, the datasets' files): `time` (s since the epoch), `icao24`,
//!   `lat`, `lon`, `velocity` (m/s), `heading` (deg, the true track), `vertrate` (m/s),
//!   `callsign`, `onground`, `baroaltitude` (m; `geoaltitude`, m, when it is missing, marked
//!   geometric); `lastposupdate`, `lastcontact`, `alert`, `spi`, `squawk` are read past.
//!
//! The unit of a file's timestamps is decided once, from its first row's magnitude
//! ([`TimeUnit::of`]): 1e8 to 1e11 is s, 1e11 to 1e14 ms, then µs and ns; below 1e8, ms (this
//! reader's unit before; test files count from 0). A row of another magnitude is an error that
//! names it: one file has one unit.
//!
//! Any of the measured fields may be null; a row is kept with what it has: a position, or a
//! velocity, an altitude or a callsign alone, as a jet1090 row of one message has, joins its
//! aircraft's track (counted in [`RecordingStats::without_position`]). A track outside
//! [0, 360) (some decoders write -74 or 521) is wrapped into it and counted, not dropped. The
//! aircraft type, when a row has one (`actype`, `typecode`, `aircraft_type` or
//! `aircrafttype`: an ICAO type designator, a FLARM aircraft type number or name), gives the
//! category for the rules of the air ([`category_of_type`]). A row that carries nothing used,
//! or an impossible value, is dropped and counted by reason; a row that is not a row (a
//! missing `icao24`, a string where a number belongs) is an error that names the row.
//!
//! SBS-1 logs are timed by each line's UTC date and time; Beast captures by the receiver's
//! 12 MHz clock, which has no date, or since the epoch when the first frame's UTC time is
//! given ([`read_beast_from`], [`ReadOptions::beast_start_s`], `replay --beast-start`).

use std::io::Read;

mod csv;
mod kind;

use kind::NameOrNumber;
pub use kind::{category_of_type, class_of_type};

use serde::de::{self, Deserializer, SeqAccess, Visitor};
use serde::Deserialize;
use vfrcas_core::geometry::{FT_M, KT_M_S};

use crate::feed::{parse_icao, Update};
use crate::feed::{MAX_GROUND_SPEED_M_S, MAX_VERTICAL_RATE_M_S};

/// One usable row: when, and what it says.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// Time, s: since the epoch (JSON and CSV rows, SBS-1 logs, a Beast capture given its start
    /// time) or on the receiver's 12 MHz clock (a Beast capture without one).
    pub t_s: f64,
    /// What the row says: what its message or row carries (a position, or a velocity, an
    /// altitude or a callsign alone): an SBS-1 line, a Beast frame and a jet1090 row carry one
    /// message's; a `traffic` or OpenSky row usually all of them.
    pub update: Update,
}

/// Rows that were read but not used, by reason.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct RecordingStats {
    /// Rows in the file.
    pub rows: u64,
    /// Rows kept.
    pub used: u64,
    /// Rows that carry nothing used: no position, altitude, velocity or callsign (JSON rows).
    pub no_position: u64,
    /// Rows kept without a position: a velocity, an altitude or a callsign alone (jet1090
    /// writes one row per message; SBS-1 lines and Beast frames are counted here too).
    pub without_position: u64,
    /// Rows with a position off the earth, a negative or supersonic-plus ground speed, an
    /// impossible altitude or vertical rate.
    pub impossible: u64,
    /// Rows kept whose track was outside [0, 360] and was wrapped into [0, 360).
    pub tracks_wrapped: u64,
    /// SBS-1 lines or Beast frames that could not be decoded (a bad field, a bad CRC, a
    /// message type that carries nothing used), or carried no time.
    pub undecoded: u64,
}

/// A recording: its usable rows in time order (stable, so rows at one time keep file order).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Recording {
    /// The rows.
    pub rows: Vec<Row>,
    /// What was dropped.
    pub stats: RecordingStats,
}

/// A file that cannot be read as a recording.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {reason}")]
pub struct RecordingError {
    /// The file.
    pub path: String,
    /// What is wrong, and where.
    pub reason: String,
}

/// A JSON row as any of the three families writes it (see the module doc): every field
/// optional but the address; which names are read, and in which units, is told by the time
/// field ([`Schema`]).
#[derive(Deserialize)]
struct RawRow {
    #[serde(default)]
    timestamp: Option<f64>,
    #[serde(default)]
    time: Option<f64>,
    icao24: String,
    #[serde(default)]
    callsign: Option<String>,
    #[serde(default)]
    latitude: Option<f64>,
    #[serde(default)]
    longitude: Option<f64>,
    #[serde(default)]
    lat: Option<f64>,
    #[serde(default)]
    lon: Option<f64>,
    #[serde(default)]
    altitude: Option<f64>,
    #[serde(default)]
    baroaltitude: Option<f64>,
    #[serde(default)]
    geoaltitude: Option<f64>,
    #[serde(default)]
    groundspeed: Option<f64>,
    #[serde(default)]
    velocity: Option<f64>,
    #[serde(default)]
    track: Option<f64>,
    #[serde(default)]
    heading: Option<f64>,
    #[serde(default)]
    vertical_rate: Option<f64>,
    #[serde(default)]
    vertrate: Option<f64>,
    #[serde(default)]
    onground: Option<bool>,
    /// rs1090 / jet1090: the altitude source of an airborne position (`"barometric"`,
    /// `"GNSS"`).
    #[serde(default)]
    source: Option<serde_json::Value>,
    /// rs1090 / jet1090: the Mode S frame, hex.
    #[serde(default)]
    frame: Option<serde_json::Value>,
    /// rs1090 / jet1090: the DF18 control field's name.
    #[serde(default)]
    tisb: Option<serde_json::Value>,
    #[serde(default)]
    actype: Option<NameOrNumber>,
    #[serde(default)]
    typecode: Option<NameOrNumber>,
    #[serde(default)]
    aircraft_type: Option<NameOrNumber>,
    #[serde(default)]
    aircrafttype: Option<NameOrNumber>,
    /// The ADS-B emitter category: dump1090's text (`A3`) or OpenSky's number.
    #[serde(default)]
    category: Option<NameOrNumber>,
    /// rs1090 / jet1090 (and pyModeS): the emitter category of an identification message, as
    /// text (`<136,000kg`, `Glider`).
    #[serde(default)]
    wake_vortex: Option<String>,
}

/// Which names a row uses, told by its time field.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Schema {
    /// `timestamp`: the `traffic` library's names, and rs1090 / jet1090's (the same names and
    /// units): `latitude`, `longitude`, `altitude` (ft), `geoaltitude` (ft), `groundspeed`
    /// (kt), `track` (deg), `vertical_rate` (ft/min).
    Traffic,
    /// `time`: OpenSky's own state-vector names, in SI: `lat`, `lon`, `baroaltitude` and
    /// `geoaltitude` (m), `velocity` (m/s), `heading` (deg, the true track), `vertrate` (m/s).
    OpenSky,
}

/// The unit of a file's timestamps, from the magnitude of its first one.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TimeUnit {
    /// Seconds since the epoch: 1e8 to 1e11 (1973 to 5138), as jet1090 / rs1090 and OpenSky
    /// write them.
    Seconds,
    /// Milliseconds since the epoch: 1e11 to 1e14, as the `traffic` library writes them.
    Millis,
    /// Microseconds: 1e14 to 1e17.
    Micros,
    /// Nanoseconds: 1e17 and more.
    Nanos,
    /// Below 1e8: not a time since the epoch in s in any year after 1973, so read as ms, the
    /// unit this reader has always given `timestamp` (test files and hand-made rows count from
    /// 0).
    SmallMillis,
}

impl TimeUnit {
    /// The unit a timestamp's magnitude says.
    pub fn of(t: f64) -> Self {
        match t.abs() {
            x if x >= 1e17 => Self::Nanos,
            x if x >= 1e14 => Self::Micros,
            x if x >= 1e11 => Self::Millis,
            x if x >= 1e8 => Self::Seconds,
            _ => Self::SmallMillis,
        }
    }

    /// Seconds per unit.
    pub fn seconds(self) -> f64 {
        match self {
            Self::Seconds => 1.0,
            Self::Millis | Self::SmallMillis => 1e-3,
            Self::Micros => 1e-6,
            Self::Nanos => 1e-9,
        }
    }

    fn name(self) -> &'static str {
        match self {
            Self::Seconds => "s",
            Self::Millis => "ms",
            Self::Micros => "µs",
            Self::Nanos => "ns",
            Self::SmallMillis => "ms (a small value)",
        }
    }
}

/// The track key of a row's address: `~` (non-ICAO) from the address itself, or, for rs1090 /
/// jet1090 rows of a DF18 frame, from the frame ([`crate::modes::AdsbFrame::address`]), or
/// from the control field's name when the frame cannot be parsed (rs1090 calls CF 1
/// `ADSB_ES_NT_ALT` and CF 5 `TISB_ADSB_RELAY`).
fn row_address(r: &RawRow, index: u64) -> Result<u32, String> {
    let icao = parse_icao(&r.icao24)
        .ok_or_else(|| format!("row {index}: icao24 '{}' is not a hex address", r.icao24))?;
    let frame = r.frame.as_ref().and_then(|f| f.as_str()).and_then(|h| {
        (h.len() == 28 && h.is_ascii())
            .then(|| {
                (0..14)
                    .map(|i| u8::from_str_radix(&h[2 * i..2 * i + 2], 16).ok())
                    .collect::<Option<Vec<u8>>>()
            })
            .flatten()
    });
    if let Some(f) = frame.filter(|f| crate::modes::downlink_format(f) == 18) {
        if let Ok(p) = crate::modes::parse_adsb(&f) {
            if p.icao == icao & 0xff_ffff {
                return Ok(icao | (p.address() & crate::feed::NON_ICAO));
            }
        }
    }
    let cf_non_icao = r
        .tisb
        .as_ref()
        .and_then(|t| t.as_str())
        .is_some_and(|t| matches!(t, "ADSB_ES_NT_ALT" | "TISB_ADSB_RELAY"));
    Ok(if cf_non_icao {
        icao | crate::feed::NON_ICAO
    } else {
        icao
    })
}

/// Turns a row into a [`Row`], with the file's time unit (set by the first row).
fn convert(
    r: RawRow,
    index: u64,
    unit: &mut Option<TimeUnit>,
    stats: &mut RecordingStats,
) -> Result<Option<Row>, String> {
    let (schema, t) = match (r.timestamp, r.time) {
        (Some(t), _) => (Schema::Traffic, t),
        (None, Some(t)) => (Schema::OpenSky, t),
        (None, None) => {
            return Err(format!(
                "row {index}: missing field `timestamp` (or OpenSky's `time`)"
            ))
        }
    };
    if !t.is_finite() || t < 0.0 {
        return Err(format!(
            "row {index}: timestamp {t} is not a time since the epoch"
        ));
    }
    let this = TimeUnit::of(t);
    let file_unit = *unit.get_or_insert(this);
    if this != file_unit {
        return Err(format!(
            "row {index}: timestamp {t} looks like {} since the epoch, but the file's first row has {}: one file has one unit",
            this.name(),
            file_unit.name()
        ));
    }
    let icao = row_address(&r, index)?;
    let (category, class) = kind::row_kind(&r, index)?;
    let (lat, lon, alt_m, alt_geo, gs_m_s, track_deg, vr_m_s) = match schema {
        Schema::Traffic => {
            // jet1090 says where its altitude comes from; `altitude` is barometric otherwise.
            let gnss = r
                .source
                .as_ref()
                .and_then(|s| s.as_str())
                .is_some_and(|s| s.eq_ignore_ascii_case("GNSS"));
            let (alt, geo) = match (r.altitude, r.geoaltitude) {
                (Some(a), _) => (Some(a * FT_M), gnss),
                (None, Some(g)) => (Some(g * FT_M), true),
                (None, None) => (None, false),
            };
            (
                r.latitude,
                r.longitude,
                alt,
                geo,
                r.groundspeed.map(|kt| kt * KT_M_S),
                r.track,
                r.vertical_rate.map(|fpm| fpm * FT_M / 60.0),
            )
        }
        Schema::OpenSky => {
            let (alt, geo) = match (r.baroaltitude, r.geoaltitude) {
                (Some(a), _) => (Some(a), false),
                (None, Some(g)) => (Some(g), true),
                (None, None) => (None, false),
            };
            (r.lat, r.lon, alt, geo, r.velocity, r.heading, r.vertrate)
        }
    };
    let position = lat.zip(lon);
    let callsign = r
        .callsign
        .map(|c| c.trim().to_string())
        .filter(|c| !c.is_empty());
    let carries = position.is_some()
        || alt_m.is_some()
        || gs_m_s.is_some()
        || track_deg.is_some()
        || vr_m_s.is_some()
        || callsign.is_some()
        || class.is_some();
    if !carries {
        stats.no_position += 1;
        return Ok(None);
    }
    // 360 is north, as often written: not counted.
    let wrapped = track_deg.is_some_and(|d| !(0.0..=360.0).contains(&d));
    let u = Update {
        icao,
        lat_lon_deg: position,
        altitude_m: alt_m,
        altitude_is_geometric: alt_geo,
        ground_speed_m_s: gs_m_s,
        // -74 is 286, 521 is 161; rem_euclid can round a tiny negative up to 360 itself.
        track_rad: track_deg.map(|d| {
            let w = d.rem_euclid(360.0);
            if w >= 360.0 {
                0.0
            } else {
                w.to_radians()
            }
        }),
        vertical_rate_m_s: vr_m_s,
        callsign,
        on_ground: r.onground,
        category,
        class,
    };
    let bad = |x: Option<f64>, lo: f64, hi: f64| x.is_some_and(|v| !(lo..=hi).contains(&v));
    if position.is_some_and(|(a, b)| !(-90.0..=90.0).contains(&a) || !(-180.0..=180.0).contains(&b))
        || bad(u.altitude_m, -1000.0, 30_000.0)
        || bad(u.ground_speed_m_s, 0.0, MAX_GROUND_SPEED_M_S)
        || bad(
            u.vertical_rate_m_s,
            -MAX_VERTICAL_RATE_M_S,
            MAX_VERTICAL_RATE_M_S,
        )
        || track_deg.is_some_and(|d| !d.is_finite())
    {
        stats.impossible += 1;
        return Ok(None);
    }
    stats.tracks_wrapped += u64::from(wrapped);
    stats.without_position += u64::from(position.is_none());
    Ok(Some(Row {
        t_s: t * file_unit.seconds(),
        update: u,
    }))
}

struct Rows<'a>(&'a mut Recording, &'a mut Option<TimeUnit>);

impl<'de> de::DeserializeSeed<'de> for Rows<'_> {
    type Value = ();
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<(), D::Error> {
        d.deserialize_seq(self)
    }
}

impl<'de> Visitor<'de> for Rows<'_> {
    type Value = ();
    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a list of ADS-B rows")
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<(), A::Error> {
        let (rec, unit) = (self.0, self.1);
        loop {
            let index = rec.stats.rows;
            let row = seq
                .next_element::<RawRow>()
                .map_err(|e| de::Error::custom(format!("row {index}: {e}")))?;
            let Some(row) = row else { return Ok(()) };
            rec.stats.rows += 1;
            if let Some(r) = convert(row, index, unit, &mut rec.stats).map_err(de::Error::custom)? {
                rec.stats.used += 1;
                rec.rows.push(r);
            }
        }
    }
}

/// Reads a recording from its bytes (gzipped if they start with the gzip magic number).
pub fn read(bytes: &[u8], path: &str) -> Result<Recording, RecordingError> {
    let err = |reason: String| RecordingError {
        path: path.into(),
        reason,
    };
    let inflated;
    let text: &[u8] = if bytes.starts_with(&[0x1f, 0x8b]) {
        let mut out = Vec::new();
        flate2::read::MultiGzDecoder::new(bytes)
            .read_to_end(&mut out)
            .map_err(|e| err(format!("not a readable gzip file: {e}")))?;
        inflated = out;
        &inflated
    } else {
        bytes
    };
    let mut rec = Recording::default();
    let mut unit = None;
    let first = text.iter().find(|b| !b.is_ascii_whitespace());
    match first {
        None => return Err(err("empty file".into())),
        Some(b'[') => {
            let mut d = serde_json::Deserializer::from_slice(text);
            de::DeserializeSeed::deserialize(Rows(&mut rec, &mut unit), &mut d)
                .and_then(|()| d.end())
                .map_err(|e| err(e.to_string()))?;
        }
        Some(b'{') => {
            for (n, line) in text.split(|&b| b == b'\n').enumerate() {
                if line.iter().all(u8::is_ascii_whitespace) {
                    continue;
                }
                let index = rec.stats.rows;
                let raw: RawRow = serde_json::from_slice(line)
                    .map_err(|e| err(format!("line {}: {e}", n + 1)))?;
                rec.stats.rows += 1;
                if let Some(r) = convert(raw, index, &mut unit, &mut rec.stats)
                    .map_err(|m| err(format!("line {}: {m}", n + 1)))?
                {
                    rec.stats.used += 1;
                    rec.rows.push(r);
                }
            }
        }
        Some(_) if csv::is_header(text) => {
            csv::read_rows(text, &mut rec, &mut unit).map_err(err)?
        }
        Some(_) => return Err(err(
            "expected a JSON list of rows, JSON Lines of rows or an OpenSky CSV with a header line"
                .into(),
        )),
    }
    rec.rows.sort_by(|a, b| a.t_s.total_cmp(&b.t_s));
    Ok(rec)
}

/// The recorded formats that [`read_any`] tells apart.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// ADS-B JSON rows (a list or JSON Lines, gzipped or not).
    AdsbJson,
    /// An SBS-1 BaseStation log (`nc receiver 30003 > log.txt`).
    Sbs,
    /// A Beast binary capture (`nc receiver 30005 > capture.bin`).
    Beast,
    /// CSV rows with a header line: OpenSky state vectors (`time`, `icao24`, `lat`, ...) or the
    /// JSON rows' names.
    Csv,
    /// A log of readsb / tar1090 / dump1090-fa `aircraft.json` documents (one document, or one
    /// after the other: `while true; do cat aircraft.json; echo; sleep 1; done > log`).
    AircraftJson,
}

/// Tells the format of a recording from its first bytes: gzip or `[` / `{` is JSON, `0x1a` is
/// Beast, a line starting with an SBS-1 record type is SBS-1; `None` for anything else (a
/// DAIDALUS file, for one).
pub fn sniff(bytes: &[u8]) -> Option<Format> {
    if bytes.starts_with(&[0x1f, 0x8b]) {
        return Some(Format::AdsbJson);
    }
    if bytes.first() == Some(&0x1a) {
        return Some(Format::Beast);
    }
    let first = bytes.iter().position(|b| !b.is_ascii_whitespace())?;
    let rest = &bytes[first..];
    if rest[0] == b'[' || rest[0] == b'{' {
        return Some(Format::AdsbJson);
    }
    if csv::is_header(rest) {
        return Some(Format::Csv);
    }
    ["MSG,", "SEL,", "ID,", "AIR,", "STA,", "CLK,"]
        .iter()
        .any(|p| rest.starts_with(p.as_bytes()))
        .then_some(Format::Sbs)
}

/// How [`read_any_with`] reads what a file does not say itself.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ReadOptions {
    /// The UTC time, s since the epoch, of a Beast capture's first frame: its rows are then
    /// timed in s since the epoch like the other formats' ([`read_beast_from`]). `None`: s on
    /// the receiver's 12 MHz clock.
    pub beast_start_s: Option<f64>,
}

/// Reads a recording of any of the [`Format`]s (a Beast capture on its receiver's clock).
pub fn read_any(bytes: &[u8], path: &str) -> Result<(Format, Recording), RecordingError> {
    read_any_with(bytes, path, &ReadOptions::default())
}

/// Reads a recording of any of the [`Format`]s, with [`ReadOptions`].
pub fn read_any_with(
    bytes: &[u8],
    path: &str,
    options: &ReadOptions,
) -> Result<(Format, Recording), RecordingError> {
    if let Some(rec) = read_aircraft_json(bytes, path)? {
        return Ok((Format::AircraftJson, rec));
    }
    match sniff(bytes) {
        Some(f @ (Format::AdsbJson | Format::Csv)) => Ok((f, read(bytes, path)?)),
        Some(Format::Sbs) => Ok((Format::Sbs, read_sbs(bytes, path)?)),
        Some(Format::Beast) => Ok((
            Format::Beast,
            read_beast_from(bytes, path, options.beast_start_s)?,
        )),
        // (`sniff` never says aircraft.json: that is read above)
        Some(Format::AircraftJson) | None => Err(RecordingError {
            path: path.into(),
            reason: "not ADS-B JSON, an aircraft.json log, CSV rows with a header, an SBS-1 log or a Beast capture"
                .into(),
        }),
    }
}

/// A log of aircraft.json documents (gzipped or not), when `bytes` is one: each aircraft's
/// position timed `now - seen_pos` and taken once (`crate::aircraft_json::read_snapshots`);
/// `None` when it is not such a log.
fn read_aircraft_json(bytes: &[u8], path: &str) -> Result<Option<Recording>, RecordingError> {
    let inflated;
    let text: &[u8] = if bytes.starts_with(&[0x1f, 0x8b]) {
        let mut out = Vec::new();
        // a gzip file that does not inflate is left to the JSON rows' reader, which says so
        if flate2::read::MultiGzDecoder::new(bytes)
            .read_to_end(&mut out)
            .is_err()
        {
            return Ok(None);
        }
        inflated = out;
        &inflated
    } else {
        bytes
    };
    if !crate::aircraft_json::sniff(text) {
        return Ok(None);
    }
    let (rows, stats) =
        crate::aircraft_json::read_snapshots_counted(text, path).map_err(|e| RecordingError {
            path: e.path,
            reason: e.reason,
        })?;
    let mut rec = Recording {
        rows: rows
            .into_iter()
            .map(|(t_s, update)| Row { t_s, update })
            .collect(),
        ..Recording::default()
    };
    rec.stats.rows = stats.aircraft;
    rec.stats.used = rec.rows.len() as u64;
    rec.stats.no_position = stats.repeated_or_no_position;
    rec.stats.impossible = stats.bad;
    finish(rec, path).map(Some)
}

/// Days from 1970-01-01 to a proleptic Gregorian date (Howard Hinnant's `days_from_civil`).
fn days_from_civil(y: i64, m: i64, d: i64) -> i64 {
    let y = if m <= 2 { y - 1 } else { y };
    let era = y.div_euclid(400);
    let yoe = y - era * 400;
    let doy = (153 * (m + if m > 2 { -3 } else { 9 }) + 2) / 5 + d - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    era * 146_097 + doe - 719_468
}

/// An SBS-1 date and time (`2021/10/07` or the ISO `2021-10-07`; `12:34:56.789` or
/// `12:34:56`, UTC) as s since the epoch.
pub fn sbs_time_s(date: &str, time: &str) -> Option<f64> {
    let date = date.trim();
    let sep = if date.contains('-') { '-' } else { '/' };
    let d: Vec<i64> = date
        .split(sep)
        .map(|x| x.parse().ok())
        .collect::<Option<_>>()?;
    let [y, mo, da] = d[..] else { return None };
    if !(1970..=9999).contains(&y) || !(1..=12).contains(&mo) || !(1..=31).contains(&da) {
        return None;
    }
    let t: Vec<&str> = time.trim().split(':').collect();
    let [h, mi, sec] = t[..] else { return None };
    let (h, mi): (i64, i64) = (h.parse().ok()?, mi.parse().ok()?);
    let sec: f64 = sec.parse().ok()?;
    if !(0..24).contains(&h) || !(0..60).contains(&mi) || !(0.0..61.0).contains(&sec) {
        return None;
    }
    Some((days_from_civil(y, mo, da) * 86_400 + h * 3600 + mi * 60) as f64 + sec)
}

fn finish(mut rec: Recording, path: &str) -> Result<Recording, RecordingError> {
    if rec.rows.is_empty() {
        return Err(RecordingError {
            path: path.into(),
            reason: format!(
                "no usable report in {} messages ({} could not be decoded)",
                rec.stats.rows, rec.stats.undecoded
            ),
        });
    }
    rec.rows.sort_by(|a, b| a.t_s.total_cmp(&b.t_s));
    Ok(rec)
}

/// Reads an SBS-1 log. Each MSG line is timed by its "generated" date and time (fields 7 and
/// 8), or its "logged" ones when those are empty. A line that cannot be used is counted, not
/// fatal: a log is what a receiver said, glitches included.
pub fn read_sbs(bytes: &[u8], path: &str) -> Result<Recording, RecordingError> {
    let mut rec = Recording::default();
    for line in bytes.split(|&b| b == b'\n') {
        let text = String::from_utf8_lossy(line);
        if text.trim().is_empty() {
            continue;
        }
        rec.stats.rows += 1;
        let f: Vec<&str> = text.split(',').collect();
        let time = |d: usize| {
            f.get(d)
                .zip(f.get(d + 1))
                .and_then(|(a, b)| sbs_time_s(a, b))
        };
        match (crate::sbs::parse_line(&text), time(6).or_else(|| time(8))) {
            (Ok(Some(u)), Some(t_s)) => {
                rec.stats.used += 1;
                rec.stats.without_position += u64::from(u.lat_lon_deg.is_none());
                rec.rows.push(Row { t_s, update: u });
            }
            _ => rec.stats.undecoded += 1,
        }
    }
    finish(rec, path)
}

/// Reads a Beast capture: frames timed by their 12 MHz clock (s since the receiver started),
/// decoded as Mode S / ADS-B in file order. Frames with no clock (0) cannot be replayed and
/// are counted as undecoded. The same as [`read_beast_from`] without a start time.
pub fn read_beast(bytes: &[u8], path: &str) -> Result<Recording, RecordingError> {
    read_beast_from(bytes, path, None)
}

/// Reads a Beast capture, timed in s since the epoch when the UTC time of its first frame
/// (`start_s`, s since the epoch) is known: a row's time is then `start_s` plus its clock
/// minus the first frame's clock. The Beast clock itself has no date (dump1090 and readsb
/// count 12 MHz ticks since they started; a GPS-timed receiver's other timestamp layout is not
/// decoded here), so without `start_s` the rows are timed in s on that clock, not comparable
/// with an SBS-1 log's or JSON rows' times.
pub fn read_beast_from(
    bytes: &[u8],
    path: &str,
    start_s: Option<f64>,
) -> Result<Recording, RecordingError> {
    if let Some(s) = start_s.filter(|s| !s.is_finite() || *s < 0.0) {
        return Err(RecordingError {
            path: path.into(),
            reason: format!("start time {s} is not a time since the epoch"),
        });
    }
    let mut rec = Recording::default();
    let mut framer = crate::beast::BeastFramer::new();
    let mut adsb = crate::modes::AdsbDecoder::new();
    let mut first_clock = None;
    for chunk in bytes.chunks(4096) {
        framer.push(chunk);
        while let Some(f) = framer.next_frame() {
            rec.stats.rows += 1;
            let clock_s = f.timestamp_s();
            if f.timestamp_12mhz > 0 && first_clock.is_none() {
                first_clock = Some(clock_s);
            }
            let t_s = match (start_s, first_clock) {
                (Some(s), Some(c)) => s + (clock_s - c),
                _ => clock_s,
            };
            // The decoder times CPR pairs on the clock itself: it does not jump.
            match adsb.decode(f.data(), clock_s) {
                Ok(Some(u)) if f.timestamp_12mhz > 0 => {
                    rec.stats.used += 1;
                    rec.stats.without_position += u64::from(u.lat_lon_deg.is_none());
                    rec.rows.push(Row { t_s, update: u });
                }
                _ => rec.stats.undecoded += 1,
            }
        }
    }
    finish(rec, path)
}

#[cfg(test)]
mod tests {
    use super::*;
    use vfrcas_core::class::AircraftClass;
    use vfrcas_core::traffic::Category;

    const ROWS: &str = r#"[
      {"timestamp": 1000, "icao24": "4840d6", "callsign": "KLM1023 ", "latitude": 48.0,
       "longitude": 2.0, "altitude": 1000.0, "groundspeed": 100.0, "track": 360.0,
       "vertical_rate": -600.0, "onground": false, "squawk": null},
      {"timestamp": 0, "icao24": "4840d6", "latitude": null, "longitude": null},
      {"timestamp": 500, "icao24": "abcdef", "latitude": 48.1, "longitude": 2.1,
       "altitude": null, "groundspeed": 5000.0, "track": 10.0}
    ]"#;

    #[test]
    fn rows_convert_to_si_and_bad_ones_are_counted() {
        let rec = read(ROWS.as_bytes(), "t.json").unwrap();
        assert_eq!(
            rec.stats,
            RecordingStats {
                rows: 3,
                used: 1,
                no_position: 1,
                without_position: 0,
                impossible: 1,
                tracks_wrapped: 0,
                undecoded: 0
            }
        );
        let r = &rec.rows[0];
        assert_eq!(r.t_s, 1.0);
        let u = &r.update;
        assert_eq!(u.icao, 0x4840D6);
        assert_eq!(u.callsign.as_deref(), Some("KLM1023"));
        assert!((u.altitude_m.unwrap() - 304.8).abs() < 1e-9);
        assert!((u.ground_speed_m_s.unwrap() - 51.444).abs() < 1e-3);
        assert_eq!(u.track_rad, Some(0.0));
        assert!((u.vertical_rate_m_s.unwrap() + 3.048).abs() < 1e-9);
    }

    #[test]
    fn tracks_outside_0_360_are_wrapped_not_dropped() {
        let text = r#"[
          {"timestamp": 0, "icao24": "000001", "latitude": 47.0, "longitude": 8.0, "track": -74.0},
          {"timestamp": 0, "icao24": "000002", "latitude": 47.0, "longitude": 8.0, "track": 521.0},
          {"timestamp": 0, "icao24": "000003", "latitude": 47.0, "longitude": 8.0, "track": 359.5},
          {"timestamp": 0, "icao24": "000004", "latitude": 47.0, "longitude": 8.0, "track": -1e-20}
        ]"#;
        let rec = read(text.as_bytes(), "t.json").unwrap();
        assert_eq!((rec.stats.used, rec.stats.impossible), (4, 0));
        assert_eq!(rec.stats.tracks_wrapped, 3);
        let deg: Vec<f64> = rec
            .rows
            .iter()
            .map(|r| r.update.track_rad.unwrap().to_degrees())
            .collect();
        for (got, want) in deg.iter().zip([286.0, 161.0, 359.5, 0.0]) {
            assert!((got - want).abs() < 1e-9, "{deg:?}");
        }
        assert!(deg.iter().all(|d| (0.0..360.0).contains(d)));
        // The position of such a row is kept.
        assert_eq!(rec.rows[0].update.lat_lon_deg, Some((47.0, 8.0)));
    }

    #[test]
    fn the_aircraft_type_gives_the_category() {
        let row = |field: &str, v: &str| {
            format!(
                r#"[{{"timestamp": 0, "icao24": "4b1234", "latitude": 47.0, "longitude": 8.0, "{field}": {v}}}]"#
            )
        };
        let cat = |text: String| read(text.as_bytes(), "t.json").map(|r| r.rows[0].update.category);
        let cases = [
            ("actype", r#""glider""#, Some(Category::Glider)),
            ("actype", "1", Some(Category::Glider)),
            // a tug flying solo is powered: towing is found from the tracks
            ("actype", "2", Some(Category::Powered)),
            ("aircraft_type", r#""Tow plane""#, Some(Category::Powered)),
            ("aircraft_type", r#""towing""#, Some(Category::Towing)),
            ("typecode", r#""DUOD""#, Some(Category::Glider)),
            ("typecode", r#""ls8""#, Some(Category::Glider)),
            ("typecode", r#""BALL""#, Some(Category::Balloon)),
            ("aircrafttype", "12", Some(Category::Airship)),
            ("typecode", r#""C172""#, Some(Category::Powered)),
            ("actype", "8", Some(Category::Powered)),
            ("typecode", r#""""#, None),
            ("typecode", "null", None),
            ("squawk", r#""7000""#, None),
        ];
        for (field, v, want) in cases {
            assert_eq!(cat(row(field, v)).unwrap(), want, "{field}: {v}");
        }
        let e = cat(row("actype", "1.5")).unwrap_err().to_string();
        assert!(e.contains("row 0: aircraft type 1.5"), "{e}");
    }

    /// The emitter category in each way rows write it gives the class (and, without a type,
    /// the category); a type gives the class where the type tells it; a malformed category
    /// is an error that names the row; a row with only a category is kept.
    #[test]
    fn the_emitter_category_gives_the_class() {
        let row = |fields: &str| {
            format!(
                r#"[{{"timestamp": 0, "icao24": "4b1234", "latitude": 47.0, "longitude": 8.0{fields}}}]"#
            )
        };
        let kind = |text: String| {
            read(text.as_bytes(), "t.json")
                .map(|r| (r.rows[0].update.category, r.rows[0].update.class))
        };
        use AircraftClass::*;
        let cases = [
            (
                r#", "category": "A3""#,
                (Some(Category::Powered), Some(Large)),
            ),
            (
                r#", "category": "b1""#,
                (Some(Category::Glider), Some(Glider)),
            ),
            (
                r#", "category": "B2""#,
                (Some(Category::Balloon), Some(LighterThanAir)),
            ),
            (r#", "category": "C1""#, (None, Some(SurfaceEmergency))),
            (r#", "category": "A0""#, (None, None)),
            // OpenSky's numbers
            (r#", "category": 6"#, (Some(Category::Powered), Some(Heavy))),
            (r#", "category": 9"#, (Some(Category::Glider), Some(Glider))),
            (r#", "category": 1"#, (None, None)),
            // rs1090 and pyModeS
            (
                r#", "wake_vortex": "<136,000kg""#,
                (Some(Category::Powered), Some(Large)),
            ),
            (
                r#", "wake_vortex": "Medium 1""#,
                (Some(Category::Powered), Some(Small)),
            ),
            (r#", "wake_vortex": "n/a""#, (None, None)),
            // the type: its category wins, its class only without an emitter category
            (
                r#", "actype": 7"#,
                (Some(Category::Glider), Some(Ultralight)),
            ),
            (
                r#", "actype": "DUOD""#,
                (Some(Category::Glider), Some(Glider)),
            ),
            (r#", "actype": "C172""#, (Some(Category::Powered), None)),
            (
                r#", "actype": "C172", "category": "A1""#,
                (Some(Category::Powered), Some(Light)),
            ),
            (
                r#", "actype": "towing", "category": "A1""#,
                (Some(Category::Towing), Some(Light)),
            ),
            (
                r#", "actype": 2, "category": "B1""#,
                (Some(Category::Powered), Some(Glider)),
            ),
        ];
        for (fields, want) in cases {
            assert_eq!(kind(row(fields)).unwrap(), want, "{fields}");
        }
        for (fields, says) in [
            (
                r#", "category": "X3""#,
                "row 0: category 'X3' is not an ADS-B emitter category",
            ),
            (r#", "category": "A33""#, "row 0: category 'A33'"),
            (
                r#", "category": 21"#,
                "row 0: category 21 is not an OpenSky aircraft category",
            ),
            (r#", "category": 2.5"#, "row 0: category 2.5"),
            (r#", "wake_vortex": "huge""#, "row 0: wake_vortex 'huge'"),
        ] {
            let e = kind(row(fields)).unwrap_err().to_string();
            assert!(e.contains(says), "{fields}: {e}");
        }
        // a row with only its category (an identification message's) joins its track
        let only = r#"[{"timestamp": 0, "icao24": "4b1234", "category": "B1"}]"#;
        let rec = read(only.as_bytes(), "t.json").unwrap();
        assert_eq!(rec.rows.len(), 1);
        assert_eq!(rec.rows[0].update.class, Some(Glider));
    }

    /// The one identification message of the rs1090 file of the Beast capture (48520A,
    /// `wake_vortex` `<136,000kg`, type code 4, category 3: pyModeS says "Medium 2") is a
    /// large aircraft.
    #[test]
    fn the_rs1090_capture_gives_its_class() {
        let text = include_bytes!("../../../../data/adsb/sample_dump1090.rs1090.jsonl");
        let rec = read(text, "sample_dump1090.rs1090.jsonl").unwrap();
        let classed: Vec<_> = rec
            .rows
            .iter()
            .filter_map(|r| r.update.class.map(|c| (r.update.icao, c)))
            .collect();
        assert_eq!(classed, [(0x48520A, AircraftClass::Large)]);
    }

    #[test]
    fn json_lines_and_gzip_read_the_same() {
        let lines: String = serde_json::from_str::<Vec<serde_json::Value>>(ROWS)
            .unwrap()
            .iter()
            .map(|v| v.to_string() + "\n")
            .collect();
        let a = read(ROWS.as_bytes(), "a").unwrap();
        let b = read(lines.as_bytes(), "b").unwrap();
        assert_eq!(a, b);
        let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
        std::io::Write::write_all(&mut gz, ROWS.as_bytes()).unwrap();
        let c = read(&gz.finish().unwrap(), "c.gz").unwrap();
        assert_eq!(a, c);
    }

    #[test]
    fn errors_name_the_row_and_the_field() {
        let cases = [
            (r#"[{"timestamp": 1}]"#, "row 0: missing field `icao24`"),
            (
                r#"[{"timestamp": 1, "icao24": "a"}, {"timestamp": "x", "icao24": "b"}]"#,
                "row 1: invalid type: string \"x\", expected f64",
            ),
            (
                r#"[{"timestamp": 1, "icao24": "nothex"}]"#,
                "row 0: icao24 'nothex'",
            ),
            (
                r#"{"timestamp": 1, "icao24": "a", "latitude": "n"}"#,
                "line 1:",
            ),
            ("[1, 2", "row 0"),
            ("", "empty file"),
            ("hello", "expected a JSON list"),
        ];
        for (text, want) in cases {
            let e = read(text.as_bytes(), "f.json").unwrap_err().to_string();
            assert!(e.starts_with("f.json: ") && e.contains(want), "{text}: {e}");
        }
        let e = read(b"\x1f\x8bnot gzip", "f.gz").unwrap_err().to_string();
        assert!(e.contains("not a readable gzip file"), "{e}");
    }

    #[test]
    fn sbs_times_and_logs() {
        // 2021-10-07 12:00:00 UTC is 1633608000 s after the epoch.
        assert_eq!(
            sbs_time_s("2021/10/07", "12:00:00.000"),
            Some(1_633_608_000.0)
        );
        assert_eq!(sbs_time_s("1970/01/01", "00:00:01.5"), Some(1.5));
        assert_eq!(sbs_time_s("2021/13/07", "12:00:00"), None);
        assert_eq!(
            sbs_time_s("1000000000000/01/01", "12:00:00"),
            None,
            "no overflow"
        );
        assert_eq!(sbs_time_s("2021/10/07", "25:00:00"), None);
        let log = "MSG,3,1,1,4CA2D6,1,2021/10/07,12:00:01.000,2021/10/07,12:00:01.000,,38000,,,52.25720,3.91937,,,0,0,0,0\n\
                   MSG,4,1,1,4CA2D6,1,2021/10/07,12:00:00.500,,,,,159,182.9,,,-832,,0,0,0,0\n\
                   MSG,4,1,1,4CA2D6,1,,,,,,,159,182.9,,,-832,,0,0,0,0\n\
                   garbage\n";
        assert_eq!(sniff(log.as_bytes()), Some(Format::Sbs));
        let rec = read_sbs(log.as_bytes(), "log.txt").unwrap();
        assert_eq!(
            (rec.stats.rows, rec.stats.used, rec.stats.undecoded),
            (4, 2, 2)
        );
        // Sorted by time: the velocity first.
        assert_eq!(rec.rows[0].t_s, 1_633_608_000.5);
        assert!(rec.rows[0].update.ground_speed_m_s.is_some());
        assert!(read_sbs(b"garbage\n", "g.txt")
            .unwrap_err()
            .to_string()
            .contains("no usable report"));
    }

    #[test]
    fn the_real_beast_capture_reads_as_a_recording() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../data/adsb/sample_dump1090.bin"
        );
        let bytes = std::fs::read(path).expect("data/adsb/sample_dump1090.bin");
        assert_eq!(sniff(&bytes), Some(Format::Beast));
        let (format, rec) = read_any(&bytes, path).unwrap();
        assert_eq!(format, Format::Beast);
        assert_eq!(rec.stats.rows, 239);
        // 1 identification, 4 airborne positions (3 with a decoded position), 8 velocities
        // of TRA89M (48520A); the rest is not ADS-B or a type code not used.
        assert_eq!(rec.stats.used, 13);
        assert!(rec.rows.iter().all(|r| r.update.icao == 0x48520A));
        let span = rec.rows.last().unwrap().t_s - rec.rows[0].t_s;
        assert!(span > 0.0 && span < 24.0, "{span}");
        assert_eq!(
            rec.rows
                .iter()
                .filter(|r| r.update.lat_lon_deg.is_some())
                .count(),
            3
        );
        // its identification's category, as rs1090 reads the same frame (`<136,000kg`)
        let classes: Vec<_> = rec.rows.iter().filter_map(|r| r.update.class).collect();
        assert_eq!(classes, [AircraftClass::Large]);
    }

    #[test]
    fn a_beast_capture_given_its_start_is_timed_since_the_epoch() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../data/adsb/sample_dump1090.bin"
        );
        let bytes = std::fs::read(path).expect("data/adsb/sample_dump1090.bin");
        let clock = read_beast(&bytes, path).unwrap();
        let start = 1_581_502_020.0;
        let options = ReadOptions {
            beast_start_s: Some(start),
        };
        let (_, utc) = read_any_with(&bytes, path, &options).unwrap();
        assert_eq!(clock.stats, utc.stats);
        let mut framer = crate::beast::BeastFramer::new();
        framer.push(&bytes);
        let first = framer.next_frame().unwrap().timestamp_s();
        for (c, u) in clock.rows.iter().zip(&utc.rows) {
            assert_eq!(c.update, u.update);
            assert!((u.t_s - (start + c.t_s - first)).abs() < 1e-6);
        }
        assert!(utc.rows[0].t_s > start && utc.rows[0].t_s < start + 24.0);
        assert!(read_beast_from(&bytes, path, Some(f64::NAN))
            .unwrap_err()
            .to_string()
            .contains("is not a time since the epoch"));
    }
}

//! DAIDALUS encounter files (`.daa`): a reader and a writer.
//!
//! NASA's DAIDALUS reads aircraft states from a text table: one line of column names, an
//! optional line of units in brackets, then one row per aircraft per time. The MIT Lincoln
//! Laboratory encounter tools write the same kind of table (`data/encounters/`).
//!
//! # What [`read`] accepts
//!
//! * Fields are separated by commas, semicolons, spaces or tabs. Runs of blanks count as one
//!   separator and blanks around a comma belong to it, but two commas with nothing between
//!   leave an empty field, which is an error in a row (a missing value). One trailing comma on
//!   a line is ignored.
//! * `#` starts a comment, to the end of the line; blank lines are skipped. A UTF-8 byte-order
//!   mark at the start is skipped.
//! * A line holding `=` is a parameter line `key = value` (DAIDALUS configuration, such as
//!   `alerter = DWC_Phase_I`); it is kept in [`DaaFile::parameters`] and otherwise ignored.
//!   DAIDALUS only allows them before the column names; this reader takes them anywhere.
//! * The first other line names the columns, in any order, case-insensitively:
//!   the aircraft (`name`, `aircraft`, `id`), the time (`time`, `tm`, `st`), a position, either
//!   geodetic (`lat`/`latitude`, `lon`/`long`/`longitude`, `alt`/`altitude`/`sz`) or local
//!   (`sx`/`east`, `sy`/`north`, `sz`/`alt`/`altitude`), and a velocity, either `trk`/`track`,
//!   `gs`/`groundspeed`/`groundspd`, `vs`/`verticalspeed`/`hdot` or `vx` (east), `vy` (north),
//!   `vz` (up). Other columns are ignored; their names are kept in
//!   [`DaaFile::ignored_columns`] (their units are not checked). A column given twice, a
//!   position or velocity given both ways or only in part, a missing name or time column, is
//!   an error on the header line. (DAIDALUS also knows a `clock` column in `HH:MM:SS`; this
//!   reader does not.)
//! * If the next line holds a bracketed field (or only unit names), it gives one unit per
//!   column: `[none]`/`[unitless]`/`-`, `[unspecified]` (the default unit), angles `[deg]`,
//!   `[rad]`, lengths `[m]`, `[ft]`, `[km]`, `[nmi]`/`[NM]`/`[nm]`, `[mi]`, speeds `[m/s]`,
//!   `[knot]`/`[kn]`/`[kts]`, `[fpm]`/`[ft/min]`, `[ftps]`/`[ft/s]`/`[fps]`, `[km/h]`/`[kph]`,
//!   `[mph]`, times `[s]`, `[ms]`, `[min]`, `[h]` (case-insensitive). An unknown unit, or one of
//!   the wrong kind (`[deg]` on an altitude), is an error naming the column. Without a units
//!   line, DAIDALUS's defaults apply: degrees, nautical miles for `sx`/`sy`, feet for the
//!   altitude, knots for `gs`/`vx`/`vy`, feet per minute for `vs`/`vz`, seconds.
//! * Then one row per aircraft per time, with exactly one field per column. A name of `"`
//!   repeats the previous row's aircraft (a DAIDALUS shorthand). Rows may come in time blocks
//!   (all aircraft at one time, then the next time: DAIDALUS) or aircraft by aircraft (all of
//!   one aircraft's rows, then the next: MIT LL); only each aircraft's own times must increase.
//!
//! Every value must be a finite number; latitudes within +-90 deg, longitudes within +-180 deg,
//! ground speeds `>= 0`; no speed (ground, vertical, or the horizontal part of `vx`/`vy`) may
//! exceed [`MAX_SPEED_M_S`]. Each aircraft's times must strictly increase: a repeated time for
//! the same aircraft is an error (DAIDALUS has one state per aircraft per time; it would skip
//! the row with a warning). Tracks are wrapped into `[0, 2 pi)`.
//!
//! **The ownship is the first aircraft named in the file** ([`DaaFile::ownship`]), i.e. the
//! first row of the first time block, DAIDALUS's convention. DAIDALUS takes the first aircraft
//! of *every* time block as that time's ownship; this reader does not check that later blocks
//! agree (files written aircraft by aircraft have no blocks), but [`write()`] always puts the
//! ownship first in every block.
//!
//! Values are converted to SI and our frame: x north, y east, z up, metres, m/s, tracks in
//! radians from north towards east. Positions and velocities are kept in the form the file
//! gives ([`Position`], [`Velocity`]), so that nothing is lost to a conversion; [`Velocity`]
//! converts on demand.
//!
//! [`read`] never panics, whatever the text; [`read_bytes`] takes raw bytes.

use std::collections::HashMap;
use std::f64::consts::PI;
use std::fmt::Write as _;
use vfrcas_core::geometry::{wrap_two_pi, Vec3, FT_M, NM_M};

/// The largest speed a file may give, m/s (ground speed, vertical speed, or the horizontal
/// part of a velocity vector): about Mach 1.8, far above any aircraft of the encounter models.
pub const MAX_SPEED_M_S: f64 = 600.0;

/// One knot in m/s.
const KNOT_M_S: f64 = NM_M / 3600.0;
/// One foot per minute in m/s.
const FPM_M_S: f64 = FT_M / 60.0;
/// One degree in radians.
const DEG_RAD: f64 = PI / 180.0;

/// A file that cannot be read: where (file, line, column) and what is wrong.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{path}:{line}: {reason}")]
pub struct DaaError {
    /// The file, as the caller named it.
    pub path: String,
    /// The line, 1-based; 0 for the whole file (an empty file).
    pub line: usize,
    /// The column, as the header spells it, when the error concerns one.
    pub column: Option<String>,
    /// What is wrong; names the column when there is one (mostly as its first word).
    pub reason: String,
}

/// A [`DaaFile`] that cannot be written as a file that reads back the same.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("cannot write the DAA file: {reason}")]
pub struct WriteError {
    /// What is wrong, naming the aircraft.
    pub reason: String,
}

/// Where an aircraft is, as the file gives it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Position {
    /// Geodetic (columns `lat lon alt`).
    Geodetic {
        /// Latitude, degrees.
        lat_deg: f64,
        /// Longitude, degrees.
        lon_deg: f64,
        /// Altitude, metres.
        alt_m: f64,
    },
    /// Local Euclidean (columns `sx sy sz`, or `east north alt`).
    Local {
        /// North (DAIDALUS `sy`), metres.
        north_m: f64,
        /// East (DAIDALUS `sx`), metres.
        east_m: f64,
        /// Up (DAIDALUS `sz`), metres.
        up_m: f64,
    },
}

impl Position {
    /// The local position as a vector (x north, y east, z up), `None` for a geodetic one.
    pub fn local_m(&self) -> Option<Vec3> {
        match *self {
            Position::Local {
                north_m,
                east_m,
                up_m,
            } => Some(Vec3::new(north_m, east_m, up_m)),
            Position::Geodetic { .. } => None,
        }
    }

    /// The altitude (geodetic) or height (local), metres.
    pub fn altitude_m(&self) -> f64 {
        match *self {
            Position::Geodetic { alt_m, .. } => alt_m,
            Position::Local { up_m, .. } => up_m,
        }
    }

    /// True for a geodetic position.
    pub fn is_geodetic(&self) -> bool {
        matches!(self, Position::Geodetic { .. })
    }

    fn is_finite(&self) -> bool {
        match *self {
            Position::Geodetic {
                lat_deg,
                lon_deg,
                alt_m,
            } => lat_deg.is_finite() && lon_deg.is_finite() && alt_m.is_finite(),
            Position::Local {
                north_m,
                east_m,
                up_m,
            } => north_m.is_finite() && east_m.is_finite() && up_m.is_finite(),
        }
    }
}

/// How an aircraft moves, as the file gives it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Velocity {
    /// Track, ground speed and vertical speed (columns `trk gs vs`).
    TrackSpeed {
        /// Track over ground, rad from north towards east, in `[0, 2 pi)`.
        trk_rad: f64,
        /// Ground speed, m/s, `>= 0`.
        gs_m_s: f64,
        /// Vertical speed, m/s, positive up.
        vs_m_s: f64,
    },
    /// Components (columns `vx vy vz`: east, north, up).
    Vector {
        /// North (DAIDALUS `vy`), m/s.
        north_m_s: f64,
        /// East (DAIDALUS `vx`), m/s.
        east_m_s: f64,
        /// Up (DAIDALUS `vz`), m/s.
        up_m_s: f64,
    },
}

impl Velocity {
    /// The velocity vector (x north, y east, z up), m/s.
    pub fn vector_m_s(&self) -> Vec3 {
        match *self {
            Velocity::TrackSpeed {
                trk_rad,
                gs_m_s,
                vs_m_s,
            } => velocity_from_trk_gs_vs(trk_rad, gs_m_s, vs_m_s),
            Velocity::Vector {
                north_m_s,
                east_m_s,
                up_m_s,
            } => Vec3::new(north_m_s, east_m_s, up_m_s),
        }
    }

    /// Track (rad, `[0, 2 pi)`), ground speed and vertical speed (m/s); exactly the file's
    /// values for [`Velocity::TrackSpeed`].
    pub fn trk_gs_vs(&self) -> (f64, f64, f64) {
        match *self {
            Velocity::TrackSpeed {
                trk_rad,
                gs_m_s,
                vs_m_s,
            } => (trk_rad, gs_m_s, vs_m_s),
            Velocity::Vector { .. } => trk_gs_vs_from_velocity(self.vector_m_s()),
        }
    }

    fn is_finite(&self) -> bool {
        match *self {
            Velocity::TrackSpeed {
                trk_rad,
                gs_m_s,
                vs_m_s,
            } => trk_rad.is_finite() && gs_m_s.is_finite() && vs_m_s.is_finite(),
            Velocity::Vector {
                north_m_s,
                east_m_s,
                up_m_s,
            } => north_m_s.is_finite() && east_m_s.is_finite() && up_m_s.is_finite(),
        }
    }
}

/// The velocity vector (x north, y east, z up, m/s) of a track (rad from north towards east),
/// a ground speed and a vertical speed (m/s).
pub fn velocity_from_trk_gs_vs(trk_rad: f64, gs_m_s: f64, vs_m_s: f64) -> Vec3 {
    Vec3::new(gs_m_s * trk_rad.cos(), gs_m_s * trk_rad.sin(), vs_m_s)
}

/// Track (rad from north towards east, in `[0, 2 pi)`; 0 when the aircraft does not move
/// horizontally), ground speed and vertical speed (m/s) of a velocity vector.
pub fn trk_gs_vs_from_velocity(v_m_s: Vec3) -> (f64, f64, f64) {
    let gs = v_m_s.horizontal_norm();
    let trk = if gs > 0.0 {
        wrap_two_pi(v_m_s.y.atan2(v_m_s.x))
    } else {
        0.0
    };
    (trk, gs, v_m_s.z)
}

/// One state of one aircraft.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DaaSample {
    /// Time, s.
    pub t_s: f64,
    /// Position.
    pub pos: Position,
    /// Velocity.
    pub vel: Velocity,
    /// The 1-based line it was read from (0 for a state built in code); [`write()`] ignores it.
    pub line: usize,
}

impl DaaSample {
    /// The velocity vector (x north, y east, z up), m/s.
    pub fn vel_m_s(&self) -> Vec3 {
        self.vel.vector_m_s()
    }
}

/// One aircraft and its states, in increasing time.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DaaTrack {
    /// Its name, as the file spells it (names are case-sensitive).
    pub name: String,
    /// Its states, times strictly increasing; never empty after [`read`].
    pub samples: Vec<DaaSample>,
}

/// The content of one DAA file.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DaaFile {
    /// The `key = value` parameter lines, in file order, key and value trimmed.
    pub parameters: Vec<(String, String)>,
    /// The names of the columns this reader does not use, as the header spells them.
    pub ignored_columns: Vec<String>,
    /// The aircraft in the order the file first names them; the first is the ownship.
    pub aircraft: Vec<DaaTrack>,
}

impl DaaFile {
    /// The ownship: the first aircraft named in the file (`None` for a file without rows).
    pub fn ownship(&self) -> Option<&DaaTrack> {
        self.aircraft.first()
    }

    /// Every aircraft but the ownship.
    pub fn traffic(&self) -> &[DaaTrack] {
        self.aircraft.get(1..).unwrap_or(&[])
    }

    /// The aircraft of this name.
    pub fn track(&self, name: &str) -> Option<&DaaTrack> {
        self.aircraft.iter().find(|t| t.name == name)
    }
}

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

fn error(path: &str, line: usize, column: Option<&str>, reason: String) -> DaaError {
    DaaError {
        path: path.into(),
        line,
        column: column.map(str::to_string),
        reason,
    }
}

/// Splits a line into fields (see the module documentation).
fn fields(line: &str) -> Vec<&str> {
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

/// What a column means.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Role {
    Name,
    Lat,
    Lon,
    East,
    North,
    Alt,
    Trk,
    Gs,
    Vs,
    Vx,
    Vy,
    Vz,
    Time,
}

const ROLES: usize = 13;

impl Role {
    fn of(heading: &str) -> Option<Role> {
        Some(match heading.to_ascii_lowercase().as_str() {
            "name" | "aircraft" | "id" => Role::Name,
            "lat" | "latitude" => Role::Lat,
            "lon" | "long" | "longitude" => Role::Lon,
            "sx" | "east" => Role::East,
            "sy" | "north" => Role::North,
            "sz" | "alt" | "altitude" => Role::Alt,
            "trk" | "track" => Role::Trk,
            "gs" | "groundspeed" | "groundspd" => Role::Gs,
            "vs" | "verticalspeed" | "hdot" => Role::Vs,
            "vx" => Role::Vx,
            "vy" => Role::Vy,
            "vz" => Role::Vz,
            "time" | "tm" | "st" => Role::Time,
            _ => return None,
        })
    }

    /// The kind of unit the column needs, and its default (DAIDALUS's).
    fn dim_and_default(self) -> (Dim, &'static str) {
        match self {
            Role::Name => (Dim::None, "none"),
            Role::Lat | Role::Lon | Role::Trk => (Dim::Angle, "deg"),
            Role::East | Role::North => (Dim::Length, "nmi"),
            Role::Alt => (Dim::Length, "ft"),
            Role::Gs | Role::Vx | Role::Vy => (Dim::Speed, "knot"),
            Role::Vs | Role::Vz => (Dim::Speed, "fpm"),
            Role::Time => (Dim::Time, "s"),
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Dim {
    None,
    Angle,
    Length,
    Speed,
    Time,
}

impl Dim {
    fn noun(self) -> &'static str {
        match self {
            Dim::None => "no unit",
            Dim::Angle => "an angle",
            Dim::Length => "a length",
            Dim::Speed => "a speed",
            Dim::Time => "a time",
        }
    }

    fn describe(self) -> &'static str {
        match self {
            Dim::None => "no unit",
            Dim::Angle => "an angle unit ([deg], [rad])",
            Dim::Length => "a length unit ([m], [ft], [km], [nmi])",
            Dim::Speed => "a speed unit ([m/s], [knot], [fpm], [ftps], [km/h], [mph])",
            Dim::Time => "a time unit ([s], [ms], [min], [h])",
        }
    }
}

/// Known units: name, kind, factor to SI (radians for angles).
const UNITS: &[(&str, Dim, f64)] = &[
    ("none", Dim::None, 1.0),
    ("unitless", Dim::None, 1.0),
    ("-", Dim::None, 1.0),
    ("deg", Dim::Angle, DEG_RAD),
    ("degree", Dim::Angle, DEG_RAD),
    ("degrees", Dim::Angle, DEG_RAD),
    ("rad", Dim::Angle, 1.0),
    ("radian", Dim::Angle, 1.0),
    ("radians", Dim::Angle, 1.0),
    ("m", Dim::Length, 1.0),
    ("meter", Dim::Length, 1.0),
    ("metre", Dim::Length, 1.0),
    ("ft", Dim::Length, FT_M),
    ("foot", Dim::Length, FT_M),
    ("feet", Dim::Length, FT_M),
    ("km", Dim::Length, 1000.0),
    ("nmi", Dim::Length, NM_M),
    ("nm", Dim::Length, NM_M),
    ("nautical_mile", Dim::Length, NM_M),
    ("mi", Dim::Length, 1609.344),
    ("m/s", Dim::Speed, 1.0),
    ("meter_per_second", Dim::Speed, 1.0),
    ("knot", Dim::Speed, KNOT_M_S),
    ("knots", Dim::Speed, KNOT_M_S),
    ("kn", Dim::Speed, KNOT_M_S),
    ("kts", Dim::Speed, KNOT_M_S),
    ("fpm", Dim::Speed, FPM_M_S),
    ("ft/min", Dim::Speed, FPM_M_S),
    ("ftps", Dim::Speed, FT_M),
    ("ft/s", Dim::Speed, FT_M),
    ("fps", Dim::Speed, FT_M),
    ("km/h", Dim::Speed, 1000.0 / 3600.0),
    ("kph", Dim::Speed, 1000.0 / 3600.0),
    ("mph", Dim::Speed, 1609.344 / 3600.0),
    ("s", Dim::Time, 1.0),
    ("sec", Dim::Time, 1.0),
    ("second", Dim::Time, 1.0),
    ("seconds", Dim::Time, 1.0),
    ("ms", Dim::Time, 0.001),
    ("min", Dim::Time, 60.0),
    ("h", Dim::Time, 3600.0),
    ("hr", Dim::Time, 3600.0),
    ("hour", Dim::Time, 3600.0),
];

/// A unit token without its brackets.
fn unit_name(token: &str) -> &str {
    token.trim_start_matches('[').trim_end_matches(']').trim()
}

fn lookup_unit(name: &str) -> Option<(Dim, f64)> {
    UNITS
        .iter()
        .find(|u| u.0.eq_ignore_ascii_case(name))
        .map(|u| (u.1, u.2))
}

/// The line after the header is a units line when a field is bracketed or every field is a
/// unit name (a row has numbers).
fn is_units_line(f: &[&str]) -> bool {
    f.iter().any(|t| t.starts_with('['))
        || f.iter().all(|t| {
            let u = unit_name(t);
            u.eq_ignore_ascii_case("unspecified") || lookup_unit(u).is_some()
        })
}

/// How one used column's values become SI.
#[derive(Clone, Debug)]
struct Unit {
    /// As the file spells it, without brackets (the default's name without a units line).
    label: String,
    /// Factor to SI (radians for angles).
    factor: f64,
}

impl Unit {
    fn default_for(role: Role) -> Unit {
        let name = role.dim_and_default().1;
        let factor = lookup_unit(name).map_or(1.0, |u| u.1);
        Unit {
            label: name.into(),
            factor,
        }
    }

    fn is_degrees(&self) -> bool {
        self.factor == DEG_RAD
    }
}

/// The column layout.
struct Header {
    /// Column names as written.
    names: Vec<String>,
    roles: Vec<Option<Role>>,
    /// Column of each role.
    col: [Option<usize>; ROLES],
    /// Unit of each column (meaningful for used columns).
    units: Vec<Unit>,
    geodetic: bool,
    track_speed: bool,
}

impl Header {
    fn parse(f: &[&str], ln: usize, path: &str) -> Result<Header, DaaError> {
        let mut col: [Option<usize>; ROLES] = [None; ROLES];
        let mut roles = Vec::with_capacity(f.len());
        for (i, name) in f.iter().enumerate() {
            if name.is_empty() {
                return Err(error(
                    path,
                    ln,
                    None,
                    format!("column {} has no name (two separators in a row)", i + 1),
                ));
            }
            let role = Role::of(name);
            if let Some(r) = role {
                if let Some(j) = col[r as usize] {
                    return Err(error(
                        path,
                        ln,
                        Some(name),
                        format!(
                            "{name}: column {} gives the same quantity as column {} ({})",
                            i + 1,
                            j + 1,
                            f[j]
                        ),
                    ));
                }
                col[r as usize] = Some(i);
            }
            roles.push(role);
        }
        let has = |r: Role| col[r as usize].is_some();
        let need = |ok: bool, what: &str| -> Result<(), DaaError> {
            if ok {
                Ok(())
            } else {
                Err(error(
                    path,
                    ln,
                    None,
                    format!("{what}; the columns are `{}`", f.join(" ")),
                ))
            }
        };
        need(
            has(Role::Name),
            "no aircraft name column (NAME, aircraft or id)",
        )?;
        need(has(Role::Time), "no time column (time, tm or st)")?;
        let geo = has(Role::Lat) || has(Role::Lon);
        let local = has(Role::East) || has(Role::North);
        need(
            !(geo && local),
            "both geodetic (lat, lon) and local (sx/east, sy/north) position columns",
        )?;
        need(
            geo || local,
            "no position columns: lat lon alt (geodetic) or sx sy sz / east north alt (local)",
        )?;
        if geo {
            need(has(Role::Lat), "a lon column without a lat column")?;
            need(has(Role::Lon), "a lat column without a lon column")?;
        } else {
            need(
                has(Role::East),
                "no east position column (sx or east) beside the north one",
            )?;
            need(
                has(Role::North),
                "no north position column (sy or north) beside the east one",
            )?;
        }
        need(has(Role::Alt), "no altitude column (alt, altitude or sz)")?;
        let polar = has(Role::Trk) || has(Role::Gs) || has(Role::Vs);
        let vector = has(Role::Vx) || has(Role::Vy) || has(Role::Vz);
        need(
            !(polar && vector),
            "both trk/gs/vs and vx/vy/vz velocity columns",
        )?;
        need(
            polar || vector,
            "no velocity columns: trk gs vs or vx vy vz",
        )?;
        let missing: Vec<&str> = if polar {
            [(Role::Trk, "trk"), (Role::Gs, "gs"), (Role::Vs, "vs")]
                .iter()
                .filter(|(r, _)| !has(*r))
                .map(|(_, n)| *n)
                .collect()
        } else {
            [(Role::Vx, "vx"), (Role::Vy, "vy"), (Role::Vz, "vz")]
                .iter()
                .filter(|(r, _)| !has(*r))
                .map(|(_, n)| *n)
                .collect()
        };
        need(
            missing.is_empty(),
            &format!("the velocity lacks its {} column", missing.join(" and ")),
        )?;
        let units = roles
            .iter()
            .map(|r| r.map_or_else(|| Unit::default_for(Role::Name), Unit::default_for))
            .collect();
        Ok(Header {
            names: f.iter().map(|s| s.to_string()).collect(),
            roles,
            col,
            units,
            geodetic: geo,
            track_speed: polar,
        })
    }

    fn ignored(&self) -> Vec<String> {
        self.names
            .iter()
            .zip(&self.roles)
            .filter(|(_, r)| r.is_none())
            .map(|(n, _)| n.clone())
            .collect()
    }

    fn set_units(&mut self, f: &[&str], ln: usize, path: &str) -> Result<(), DaaError> {
        if f.len() != self.names.len() {
            return Err(error(
                path,
                ln,
                None,
                format!(
                    "the units line has {} units for {} columns (`{}`)",
                    f.len(),
                    self.names.len(),
                    self.names.join(" ")
                ),
            ));
        }
        for (i, token) in f.iter().enumerate() {
            let Some(role) = self.roles[i] else {
                continue; // ignored column: any unit
            };
            let (need, _) = role.dim_and_default();
            if need == Dim::None {
                continue; // the name column: whatever it says
            }
            let name = unit_name(token);
            let column = &self.names[i];
            if name.eq_ignore_ascii_case("unspecified") {
                continue; // the default stays
            }
            let Some((dim, factor)) = lookup_unit(name) else {
                return Err(error(
                    path,
                    ln,
                    Some(column),
                    format!(
                        "{column}: unknown unit '{token}'; the column needs {}",
                        need.describe()
                    ),
                ));
            };
            if dim != need {
                return Err(error(
                    path,
                    ln,
                    Some(column),
                    format!(
                        "{column}: unit '{token}' is {}, the column needs {}",
                        dim.noun(),
                        need.describe()
                    ),
                ));
            }
            self.units[i] = Unit {
                label: name.to_string(),
                factor,
            };
        }
        Ok(())
    }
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

    fn encounter(k: usize) -> String {
        let p = format!(
            "{}/../../data/encounters/{k}.txt",
            env!("CARGO_MANIFEST_DIR")
        );
        std::fs::read_to_string(&p)
            .unwrap_or_else(|e| panic!("{p}: {e} (data/encounters/ of the repository)"))
    }

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol * (1.0 + a.abs().max(b.abs()))
    }

    fn close3(a: Vec3, b: Vec3, tol: f64) -> bool {
        close(a.x, b.x, tol) && close(a.y, b.y, tol) && close(a.z, b.z, tol)
    }

    /// A deterministic xorshift64* generator.
    struct XorShift(u64);

    impl XorShift {
        fn next(&mut self) -> u64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
        }
        fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
            lo + (hi - lo) * ((self.next() >> 11) as f64 / (1u64 << 53) as f64)
        }
        fn below(&mut self, n: usize) -> usize {
            (self.next() % n as u64) as usize
        }
    }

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

    const GEODETIC: &str = "\
# A hand-written DAIDALUS encounter (geodetic): comments, a parameter, a units line.
alerter = DWC_Phase_I

NAME    lat      lon       alt    trk   gs      vs     time
[none]  [deg]    [deg]     [ft]   [deg] [knot]  [fpm]  [s]
own,    37.0,    -76.0,    5000,  90,   120,    500,   0     # eastbound, climbing
intr,   37.1,    -76.0,    5500,  180,  100,    -1000, 0
# the next second
own,    37.0,    -75.99,   5008.3, 90,  120,    500,   1
intr,   37.0995, -76.0,    5483.3, 180, 100,    -1000, 1
";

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

    #[test]
    fn the_trk_gs_vs_helpers() {
        let v = velocity_from_trk_gs_vs(0.0, 50.0, -2.0);
        assert_eq!(v, Vec3::new(50.0, 0.0, -2.0));
        let v = velocity_from_trk_gs_vs(PI / 2.0, 50.0, 1.0);
        assert!(close3(v, Vec3::new(0.0, 50.0, 1.0), 1e-14));
        let (t, g, z) = trk_gs_vs_from_velocity(Vec3::new(-3.0, -4.0, 1.5));
        assert!(close(g, 5.0, 1e-15) && z == 1.5);
        assert!(close(t, PI + (4.0f64 / 3.0).atan(), 1e-15));
        assert_eq!(
            trk_gs_vs_from_velocity(Vec3::new(0.0, -0.0, 3.0)),
            (0.0, 0.0, 3.0)
        );
        let mut r = XorShift(7);
        for _ in 0..1000 {
            // (away from 2 pi, which wraps to 0)
            let (trk, gs, vs) = (
                r.uniform(0.0, std::f64::consts::TAU - 1e-6),
                r.uniform(0.1, 300.0),
                r.uniform(-20.0, 20.0),
            );
            let (t2, g2, v2) = trk_gs_vs_from_velocity(velocity_from_trk_gs_vs(trk, gs, vs));
            assert!(close(t2, trk, 1e-12) && close(g2, gs, 1e-12) && v2 == vs);
            assert!((0.0..std::f64::consts::TAU).contains(&t2));
        }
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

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

mod header;
mod reader;
mod units;
mod writer;

pub use reader::{read, read_bytes};
pub use writer::write;

use std::f64::consts::PI;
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

fn error(path: &str, line: usize, column: Option<&str>, reason: String) -> DaaError {
    DaaError {
        path: path.into(),
        line,
        column: column.map(str::to_string),
        reason,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    pub(super) fn encounter(k: usize) -> String {
        let p = format!(
            "{}/../../data/encounters/{k}.txt",
            env!("CARGO_MANIFEST_DIR")
        );
        std::fs::read_to_string(&p)
            .unwrap_or_else(|e| panic!("{p}: {e} (data/encounters/ of the repository)"))
    }

    pub(super) fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol * (1.0 + a.abs().max(b.abs()))
    }

    pub(super) fn close3(a: Vec3, b: Vec3, tol: f64) -> bool {
        close(a.x, b.x, tol) && close(a.y, b.y, tol) && close(a.z, b.z, tol)
    }

    /// A deterministic xorshift64* generator.
    pub(super) struct XorShift(pub(super) u64);

    impl XorShift {
        pub(super) fn next(&mut self) -> u64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
        }
        pub(super) fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
            lo + (hi - lo) * ((self.next() >> 11) as f64 / (1u64 << 53) as f64)
        }
        pub(super) fn below(&mut self, n: usize) -> usize {
            (self.next() % n as u64) as usize
        }
    }

    pub(super) const GEODETIC: &str = "\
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
}

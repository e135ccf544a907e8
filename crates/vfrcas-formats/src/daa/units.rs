//! The units a DAA column may have (the bracketed units line), and their factors to SI.

use super::{DEG_RAD, FPM_M_S, KNOT_M_S};
use vfrcas_core::geometry::{FT_M, NM_M};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Dim {
    None,
    Angle,
    Length,
    Speed,
    Time,
}

impl Dim {
    pub(super) fn noun(self) -> &'static str {
        match self {
            Dim::None => "no unit",
            Dim::Angle => "an angle",
            Dim::Length => "a length",
            Dim::Speed => "a speed",
            Dim::Time => "a time",
        }
    }

    pub(super) fn describe(self) -> &'static str {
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
pub(super) fn unit_name(token: &str) -> &str {
    token.trim_start_matches('[').trim_end_matches(']').trim()
}

pub(super) fn lookup_unit(name: &str) -> Option<(Dim, f64)> {
    UNITS
        .iter()
        .find(|u| u.0.eq_ignore_ascii_case(name))
        .map(|u| (u.1, u.2))
}

/// The line after the header is a units line when a field is bracketed or every field is a
/// unit name (a row has numbers).
pub(super) fn is_units_line(f: &[&str]) -> bool {
    f.iter().any(|t| t.starts_with('['))
        || f.iter().all(|t| {
            let u = unit_name(t);
            u.eq_ignore_ascii_case("unspecified") || lookup_unit(u).is_some()
        })
}

/// How one used column's values become SI.
#[derive(Clone, Debug)]
pub(super) struct Unit {
    /// As the file spells it, without brackets (the default's name without a units line).
    pub(super) label: String,
    /// Factor to SI (radians for angles).
    pub(super) factor: f64,
}

impl Unit {
    pub(super) fn is_degrees(&self) -> bool {
        self.factor == DEG_RAD
    }
}

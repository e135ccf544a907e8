//! The header of a DAA file: which quantity each column holds ([`Role`]), the checks on the
//! line of column names, and the units line.

use super::units::{lookup_unit, unit_name, Dim, Unit};
use super::{error, DaaError};

/// What a column means.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Role {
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

// A role's default unit is here, beside `Role`, so that units.rs need not know the roles.
impl Unit {
    fn default_for(role: Role) -> Unit {
        let name = role.dim_and_default().1;
        let factor = lookup_unit(name).map_or(1.0, |u| u.1);
        Unit {
            label: name.into(),
            factor,
        }
    }
}

/// The column layout.
pub(super) struct Header {
    /// Column names as written.
    pub(super) names: Vec<String>,
    roles: Vec<Option<Role>>,
    /// Column of each role.
    pub(super) col: [Option<usize>; ROLES],
    /// Unit of each column (meaningful for used columns).
    pub(super) units: Vec<Unit>,
    pub(super) geodetic: bool,
    pub(super) track_speed: bool,
}

impl Header {
    pub(super) fn parse(f: &[&str], ln: usize, path: &str) -> Result<Header, DaaError> {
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

    pub(super) fn ignored(&self) -> Vec<String> {
        self.names
            .iter()
            .zip(&self.roles)
            .filter(|(_, r)| r.is_none())
            .map(|(n, _)| n.clone())
            .collect()
    }

    pub(super) fn set_units(&mut self, f: &[&str], ln: usize, path: &str) -> Result<(), DaaError> {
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

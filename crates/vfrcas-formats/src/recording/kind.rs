//! What a row says about the aircraft itself: its type (an ICAO type designator, a FLARM
//! aircraft type number or name) and its ADS-B emitter category (dump1090's `category`,
//! OpenSky's numbered `category`, rs1090's and pyModeS's `wake_vortex` text). The type gives
//! the category for the rules of the air; the emitter category, or else the type, the class
//! ([`AircraftClass`]).

use serde::Deserialize;
use vfrcas_core::class::AircraftClass;
use vfrcas_core::traffic::Category;

use super::RawRow;

/// A field that rows write as text or as a number: an aircraft type (a designator or name, or
/// a FLARM type number), an emitter category (`A3`, or OpenSky's number).
#[derive(Deserialize)]
#[serde(untagged)]
pub(super) enum NameOrNumber {
    Name(String),
    Number(f64),
}

/// A short list of ICAO type designators (Doc 8643) of common sailplanes (touring motor
/// gliders, which mostly fly under power, are left out), with `GLID`, the designator for a
/// glider of no listed type. Extend it as real recordings show more.
const GLIDER_DESIGNATORS: &[&str] = &[
    "GLID", "AS21", "AS25", "AS28", "AS29", "AS31", "ARCP", "DISC", "DUOD", "DG80", "DG1T", "G102",
    "G103", "JANU", "LS4", "LS6", "LS8", "NIMB", "VENT", "PIK2", "L13", "L23",
];

/// A type's name as it is matched: without regard to case, spaces, `-` or `_`.
fn type_key(t: &str) -> String {
    t.chars()
        .filter(|c| !matches!(c, ' ' | '-' | '_'))
        .collect::<String>()
        .to_ascii_uppercase()
}

/// The category for the rules of the air of an aircraft type: a glider designator
/// ([`GLIDER_DESIGNATORS`]) or FLARM aircraft type 1 (glider / motor glider), 6 (hang glider)
/// or 7 (paraglider), or their names, is a glider; `BALL` or FLARM type 11 a balloon; `SHIP` or
/// FLARM type 12 an airship; any other type is powered, a tow plane (FLARM type 2) included:
/// an aircraft has the right of way as `towing` only while it tows, which the DMS finds from
/// the tracks (a tug paired with its glider, `dms/formation.rs`); only the explicit `towing`
/// means towing now. Names are matched without regard to case, spaces, `-` or `_`.
pub fn category_of_type(t: &str) -> Category {
    match type_key(t).as_str() {
        "1" | "GLIDER" | "SAILPLANE" | "MOTORGLIDER" | "HANGGLIDER" | "PARAGLIDER" | "6" | "7" => {
            Category::Glider
        }
        "TOWING" => Category::Towing,
        "11" | "BALL" | "BALLOON" => Category::Balloon,
        "12" | "SHIP" | "AIRSHIP" => Category::Airship,
        k if GLIDER_DESIGNATORS.contains(&k) => Category::Glider,
        _ => Category::Powered,
    }
}

/// The class of an aircraft type, where the type tells it: FLARM aircraft types (1 glider, 2
/// tow plane, 3 helicopter, 4 skydiver, 5 drop plane, 6 hang glider, 7 paraglider, 8 piston
/// aircraft, 11 balloon, 12 airship, 13 UAV, 15 static obstacle) and their names, and the
/// glider designators. FLARM's 9 (jet or turboprop, of any size), 0, 10 and 14 (unknown) and
/// the other ICAO designators give `None`: this reader has no table of Doc 8643's thousands of
/// types, so an `A320` or a `C172` is classed only by its emitter category.
pub fn class_of_type(t: &str) -> Option<AircraftClass> {
    use AircraftClass::*;
    Some(match type_key(t).as_str() {
        "1" | "GLIDER" | "SAILPLANE" | "MOTORGLIDER" => Glider,
        "2" | "TOWPLANE" | "TUG" | "5" | "DROPPLANE" | "8" => Light,
        "3" | "HELICOPTER" | "ROTORCRAFT" => Rotorcraft,
        "4" | "SKYDIVER" | "PARACHUTIST" => Parachutist,
        "6" | "7" | "HANGGLIDER" | "PARAGLIDER" => Ultralight,
        "11" | "12" | "BALL" | "BALLOON" | "SHIP" | "AIRSHIP" => LighterThanAir,
        "13" | "UAV" | "DRONE" => Uav,
        "15" | "OBSTACLE" => Obstacle,
        k if GLIDER_DESIGNATORS.contains(&k) => Glider,
        _ => return None,
    })
}

/// A row's aircraft type, as a name to match (a FLARM number written as its decimal).
fn row_type(r: &RawRow, index: u64) -> Result<Option<String>, String> {
    let given = [&r.actype, &r.typecode, &r.aircraft_type, &r.aircrafttype]
        .into_iter()
        .find_map(Option::as_ref);
    match given {
        None => Ok(None),
        Some(NameOrNumber::Name(s)) if s.trim().is_empty() => Ok(None),
        Some(NameOrNumber::Name(s)) => Ok(Some(s.trim().to_string())),
        Some(NameOrNumber::Number(n)) if n.fract() == 0.0 && (0.0..=255.0).contains(n) => {
            Ok(Some(format!("{n:.0}")))
        }
        Some(NameOrNumber::Number(n)) => Err(format!(
            "row {index}: aircraft type {n} is not a FLARM aircraft type number"
        )),
    }
}

/// The class that rs1090 (0.7.0) or pyModeS (3.6.1) names in `wake_vortex`, `Some(None)` for
/// their words for no information or a reserved category, `None` for a text neither writes.
fn wake_vortex_class(text: &str) -> Option<Option<AircraftClass>> {
    use AircraftClass::*;
    Some(Some(match text.trim().to_ascii_lowercase().as_str() {
        "n/a" | "reserved" | "no category information" => return Some(None),
        "<7000kg" | "light" => Light,
        "<34,000kg" | "medium 1" => Small,
        "<136,000kg" | "medium 2" => Large,
        "high vortex" | "high vortex aircraft" => HighVortexLarge,
        "heavy" => Heavy,
        "high performance" => HighPerformance,
        "rotorcraft" => Rotorcraft,
        "glider" | "glider / sailplane" => Glider,
        "lighter than air" | "lighter-than-air" => LighterThanAir,
        "parachutist" | "parachutist / skydiver" => Parachutist,
        "ultralight" | "ultralight / hang-glider / paraglider" => Ultralight,
        "uav" => Uav,
        "space" | "space / transatmospheric vehicle" => Space,
        "surface emergency vehicle" => SurfaceEmergency,
        "surface service vehicle" => SurfaceService,
        "obstruction" | "ground obstacle" => Obstacle,
        _ => return None,
    }))
}

/// A row's emitter category: dump1090's `category` text (`A3`), OpenSky's numbered
/// `category` (in either schema: OpenSky is the one writer of numbers), or rs1090's and
/// pyModeS's `wake_vortex` text.
fn row_emitter(r: &RawRow, index: u64) -> Result<Option<AircraftClass>, String> {
    match &r.category {
        Some(NameOrNumber::Name(s)) => {
            let code = s.trim();
            let well_formed = matches!(code.as_bytes(),
                [set, n] if b"ABCDabcd".contains(set) && (b'0'..=b'7').contains(n));
            if !well_formed {
                return Err(format!(
                    "row {index}: category '{code}' is not an ADS-B emitter category (A0 to D7)"
                ));
            }
            return Ok(AircraftClass::from_emitter_code(code));
        }
        Some(NameOrNumber::Number(n)) if n.fract() == 0.0 && (0.0..=20.0).contains(n) => {
            return Ok(AircraftClass::from_opensky(*n as u8));
        }
        Some(NameOrNumber::Number(n)) => {
            return Err(format!(
                "row {index}: category {n} is not an OpenSky aircraft category (0 to 20)"
            ))
        }
        None => {}
    }
    match &r.wake_vortex {
        None => Ok(None),
        Some(w) => wake_vortex_class(w).ok_or_else(|| {
            format!("row {index}: wake_vortex '{w}' is not an emitter category rs1090 or pyModeS writes")
        }),
    }
}

/// A row's category for the rules of the air and its class: the category from the aircraft
/// type, else from the class; the class from the emitter category, else from the type.
pub(super) fn row_kind(
    r: &RawRow,
    index: u64,
) -> Result<(Option<Category>, Option<AircraftClass>), String> {
    let actype = row_type(r, index)?;
    let emitter = row_emitter(r, index)?;
    let class = emitter.or_else(|| actype.as_deref().and_then(class_of_type));
    let category = actype
        .as_deref()
        .map(category_of_type)
        .or_else(|| emitter.and_then(AircraftClass::category));
    Ok((category, class))
}

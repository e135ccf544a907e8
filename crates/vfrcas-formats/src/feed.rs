//! What a traffic feed (MAVLink ADSB_VEHICLE, SBS-1, Beast/Mode S) tells about one aircraft, in
//! one common form that the track table consumes. Every field is optional because every feed
//! sends its information in pieces (SBS-1 MSG,3 has the position, MSG,4 the velocity).

use vfrcas_core::class::AircraftClass;
use vfrcas_core::traffic::Category;

/// Set in an [`Update::icao`] for an address that is not an ICAO aircraft address (TIS-B,
/// ADS-R, written `~4840D6`).
pub const NON_ICAO: u32 = 1 << 24;

/// The fastest ground speed believed, m/s (Mach 2 at sea level).
pub const MAX_GROUND_SPEED_M_S: f64 = 700.0;
/// The fastest climb or descent believed, m/s.
pub const MAX_VERTICAL_RATE_M_S: f64 = 150.0;

/// Parses a 24-bit ICAO address written in hex (`"4840d6"`), or a non-ICAO one (`"~4840D6"`,
/// flagged with [`NON_ICAO`]).
pub fn parse_icao(s: &str) -> Option<u32> {
    let s = s.trim();
    let (h, flag) = match s.strip_prefix('~') {
        Some(h) => (h, NON_ICAO),
        None => (s, 0),
    };
    if h.is_empty() || h.len() > 6 || !h.bytes().all(|b| b.is_ascii_hexdigit()) {
        return None;
    }
    u32::from_str_radix(h, 16).ok().map(|x| x | flag)
}

/// The DMS id of an address: six upper-case hex digits, after a `~` for a non-ICAO one.
pub fn icao_id(icao: u32) -> String {
    if icao & NON_ICAO != 0 {
        format!("~{:06X}", icao & 0xff_ffff)
    } else {
        format!("{icao:06X}")
    }
}

/// One piece of news about one aircraft, in SI units.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Update {
    /// 24-bit ICAO address, with [`NON_ICAO`] set for the other addresses that TIS-B and
    /// ADS-R use (`~` before the hex in SBS-1 and dump1090), so the two never share a track.
    pub icao: u32,
    /// WGS84 latitude and longitude, degrees.
    pub lat_lon_deg: Option<(f64, f64)>,
    /// Altitude, metres: pressure altitude (barometric, standard 1013.25 hPa, or QNH where
    /// MAVLink says so) unless `altitude_is_geometric`.
    pub altitude_m: Option<f64>,
    /// The altitude is geometric (GNSS), not barometric.
    pub altitude_is_geometric: bool,
    /// Ground speed, m/s.
    pub ground_speed_m_s: Option<f64>,
    /// Track over ground, rad from true north towards east, in [0, 2 pi).
    pub track_rad: Option<f64>,
    /// Vertical rate, m/s, positive up.
    pub vertical_rate_m_s: Option<f64>,
    /// Callsign, trimmed.
    pub callsign: Option<String>,
    /// Reported on the ground.
    pub on_ground: Option<bool>,
    /// The aircraft's category for the rules of the air, when the feed tells it (MAVLink's
    /// emitter type: glider, lighter than air).
    pub category: Option<Category>,
    /// The aircraft's class (ADS-B emitter category, MAVLink emitter type, FLARM aircraft
    /// type), when the feed tells it: the floor of a replayed ownship's stall speed, and a
    /// surface vehicle is on the ground.
    pub class: Option<AircraftClass>,
}

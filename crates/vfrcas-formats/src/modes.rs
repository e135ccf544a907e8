//! Mode S frames and the ADS-B extended squitter (DF17, DF18): the CRC-24 check, the decoding
//! of the ME field, and the CPR position decoding, stateful per aircraft, into
//! [`crate::feed::Update`] values.
//!
//! Sources, cited on the items that implement them:
//! - ICAO Annex 10 Vol IV, §3.1.2 (Mode S formats, the parity generator polynomial, the
//!   altitude code) and ICAO Doc 9871 (Technical Provisions for Mode S Services and Extended
//!   Squitter), Appendix C: the ME formats and the CPR equations.
//! - RTCA DO-260B, Appendix A (the same formats; A.1.7 for CPR).
//! - Junzi Sun, *The 1090 MHz Riddle* (mode-s.org, 2nd ed.), which restates them with worked
//!   examples; its example messages are the unit tests here.
//!
//! Bit numbers in these docs are 1-based from the first (most significant) bit, as in the
//! sources: "frame bit" counts over the whole 112-bit frame, "ME bit" over the 56-bit ME field
//! (frame bits 33-88).
//!
//! What is decoded: identification (TC 1-4), surface position (TC 5-8: on the ground, ground
//! speed and track; the position only relative to a recent position of the same aircraft),
//! airborne position with barometric altitude (TC 9-18, 25 ft and Gillham 100 ft codes) and
//! with GNSS height (TC 20-22), airborne velocity (TC 19) over ground (subtypes 1-2) and, for
//! the vertical rate only, airspeed (subtypes 3-4). Everything else (DF other than 17/18, TC 0
//! and 23-31, DF18 TIS-B coarse and management formats) is counted and ignored.

use crate::feed::Update;
use std::collections::{BTreeMap, HashMap};
use std::f64::consts::TAU;
use thiserror::Error;

/// Metres per foot (exact, by definition).
const M_PER_FT: f64 = 0.3048;
/// Metres per second per knot (1852 m per nautical mile, exact).
const M_S_PER_KT: f64 = 1852.0 / 3600.0;
/// Metres per second per foot per minute.
const M_S_PER_FT_MIN: f64 = M_PER_FT / 60.0;

/// Bytes of a Mode S short frame (56 bits): DF 0-15.
pub const SHORT_FRAME_LEN: usize = 7;
/// Bytes of a Mode S long frame (112 bits): DF 16-31.
pub const LONG_FRAME_LEN: usize = 14;

/// An even and an odd CPR frame decode globally only if they came at most this far apart, s
/// (DO-260B A.1.7.3; The 1090 MHz Riddle, "Airborne position": "within 10 seconds").
pub const CPR_PAIR_MAX_S: f64 = 10.0;

/// A decoded position serves as the reference for the local decoding of later frames of the same
/// aircraft for this long, s. The local decoding needs the reference within half a latitude
/// zone (180 NM airborne, 45 NM on the surface, DO-260B A.1.7.5); in 60 s an aircraft at
/// 1000 kt moves 17 NM.
pub const LOCAL_REFERENCE_MAX_AGE_S: f64 = 60.0;

/// How many aircraft [`AdsbDecoder::new`] keeps CPR state for; beyond that the one heard from
/// least recently is forgotten.
pub const DEFAULT_MAX_AIRCRAFT: usize = 10_000;

/// A Mode S frame that is not decoded, and why.
#[derive(Clone, Debug, Error, PartialEq)]
#[non_exhaustive]
pub enum ModesError {
    /// Not 7 or 14 bytes long.
    #[error("Mode S frame of {len} bytes: a frame has 7 (56 bits) or 14 (112 bits)")]
    Length {
        /// Bytes given.
        len: usize,
    },
    /// The length does not fit the downlink format (DF 0-15 are short, DF 16-31 long).
    #[error("DF{df} frame of {len} bytes: DF{df} frames have {expected}")]
    LengthForDf {
        /// Downlink format, the first 5 bits.
        df: u8,
        /// Bytes given.
        len: usize,
        /// Bytes this format has.
        expected: usize,
    },
    /// Not an extended squitter (DF17 or DF18).
    #[error("DF{df} is not an ADS-B extended squitter (DF17 or DF18)")]
    NotAdsb {
        /// Downlink format.
        df: u8,
    },
    /// The CRC-24 remainder over the frame is not zero: the frame was received with errors.
    #[error("DF{df} frame with a bad CRC: residual {residual:06X}, not 0")]
    BadCrc {
        /// Downlink format.
        df: u8,
        /// The 24-bit remainder ([`crc24_residual`]).
        residual: u32,
    },
    /// A DF18 control field whose ME formats are not the DF17 ones, or whose address is not an
    /// ICAO aircraft address.
    #[error("DF18 with control field CF={cf}: only CF 0 (ADS-B), 2 (fine TIS-B) and 6 (ADS-R) are decoded")]
    UnsupportedDf18 {
        /// The control field, 0-7.
        cf: u8,
    },
    /// A type code that carries nothing this decoder uses (0, 23-31).
    #[error("aircraft {icao:06X}: type code {type_code} is not decoded")]
    UnsupportedTypeCode {
        /// The 24-bit address.
        icao: u32,
        /// The type code, ME bits 1-5.
        type_code: u8,
    },
    /// An airborne velocity (TC 19) subtype other than 1-4.
    #[error("aircraft {icao:06X}: airborne velocity subtype {subtype} is not defined")]
    UnsupportedVelocitySubtype {
        /// The 24-bit address.
        icao: u32,
        /// The subtype, ME bits 6-8.
        subtype: u8,
    },
    /// An identification message with a character code outside the 6-bit character set.
    #[error("aircraft {icao:06X}: identification with the undefined character code {code}")]
    InvalidCallsign {
        /// The 24-bit address.
        icao: u32,
        /// The 6-bit code.
        code: u8,
    },
}

// ---------------------------------------------------------------------------------------------
// CRC-24

/// The Mode S parity generator polynomial without its x^24 term: G(x) = x^24 + x^23 + ... + x^10
/// + x^3 + 1, 0x1FFF409 (Annex 10 Vol IV 3.1.2.3.3, "error protection"; The 1090 MHz Riddle, "CRC").
pub const CRC24_GENERATOR: u32 = 0xFF_F409;

/// Remainder of each byte value times x^24, divided by G(x).
const CRC24_TABLE: [u32; 256] = crc24_table();

const fn crc24_table() -> [u32; 256] {
    let mut table = [0u32; 256];
    let mut i = 0;
    while i < 256 {
        let mut c = (i as u32) << 16;
        let mut k = 0;
        while k < 8 {
            c = if c & 0x80_0000 != 0 {
                (c << 1) ^ CRC24_GENERATOR
            } else {
                c << 1
            };
            k += 1;
        }
        table[i] = c & 0xFF_FFFF;
        i += 1;
    }
    table
}

/// The 24-bit CRC of `data`: the remainder of `data(x) * x^24` divided by G(x)
/// ([`CRC24_GENERATOR`]), bits taken most significant first, register starting at 0.
pub fn crc24(data: &[u8]) -> u32 {
    data.iter().fold(0u32, |crc, &b| {
        let index = ((crc >> 16) as u8 ^ b) as usize;
        ((crc << 8) ^ CRC24_TABLE[index]) & 0xFF_FFFF
    })
}

/// The CRC remainder of a whole Mode S frame: the CRC of all but its last 3 bytes, XOR the last
/// 3 bytes (the parity field). It is 0 for a DF11/17/18 frame received without error; for DF11
/// it is the interrogator code, and for DF 0, 4, 5, 16, 20, 21 (address/parity) it is the
/// aircraft address, since their parity field is overlaid with it (Annex 10 Vol IV 3.1.2.3.3).
pub fn crc24_residual(frame: &[u8]) -> u32 {
    let (data, parity) = frame.split_at(frame.len().saturating_sub(3));
    let parity = parity.iter().fold(0u32, |p, &b| (p << 8) | u32::from(b));
    crc24(data) ^ parity
}

/// The downlink format, the first 5 bits of a frame (0 for an empty one). DF 24-31 all mean
/// Comm-D (only the first two bits, 11, are the format there).
pub fn downlink_format(frame: &[u8]) -> u8 {
    frame.first().map_or(0, |b| b >> 3)
}

/// The downlink format of a frame whose length fits it.
fn checked_df(frame: &[u8]) -> Result<u8, ModesError> {
    let len = frame.len();
    if len != SHORT_FRAME_LEN && len != LONG_FRAME_LEN {
        return Err(ModesError::Length { len });
    }
    let df = downlink_format(frame);
    let expected = if df < 16 {
        SHORT_FRAME_LEN
    } else {
        LONG_FRAME_LEN
    };
    if len != expected {
        return Err(ModesError::LengthForDf { df, len, expected });
    }
    Ok(df)
}

// ---------------------------------------------------------------------------------------------
// Altitude

/// The 12-bit altitude field of an airborne position message (ME bits 9-20).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Altitude {
    /// Barometric (pressure) altitude, feet, from the 25 ft code (Q = 1).
    Baro25Ft(i32),
    /// Barometric altitude, feet, from the 100 ft Gillham code (Q = 0).
    BaroGillhamFt(i32),
    /// GNSS height above the ellipsoid, metres (TC 20-22).
    GnssM(f64),
    /// The field is all zeros: no altitude.
    Unavailable,
    /// A Gillham code that no altitude has.
    Invalid,
}

impl Altitude {
    /// The altitude in metres, if there is one.
    pub fn metres(self) -> Option<f64> {
        match self {
            Self::Baro25Ft(ft) | Self::BaroGillhamFt(ft) => Some(f64::from(ft) * M_PER_FT),
            Self::GnssM(m) => Some(m),
            Self::Unavailable | Self::Invalid => None,
        }
    }
}

/// Decodes the 12-bit barometric altitude field of an extended squitter (ME bits 9-20).
///
/// The field is the 13-bit altitude code (AC) of Annex 10 Vol IV without its M bit:
/// `C1 A1 C2 A2 C4 A4 B1 Q B2 D2 B4 D4`.
/// - All zeros: no altitude.
/// - Q = 1: the other 11 bits are a binary N, altitude = 25 N - 1000 ft.
/// - Q = 0: the Gillham code of Mode C, in 100 ft steps from -1200 ft: see [`gillham_ft`].
pub fn baro_altitude(field: u16) -> Altitude {
    let field = field & 0xFFF;
    if field == 0 {
        return Altitude::Unavailable;
    }
    if field & 0x10 != 0 {
        let n = ((field >> 5) << 4) | (field & 0xF);
        return Altitude::Baro25Ft(i32::from(n) * 25 - 1000);
    }
    match gillham_ft(field) {
        Some(ft) => Altitude::BaroGillhamFt(ft),
        None => Altitude::Invalid,
    }
}

/// The Gillham (Mode C) altitude in feet of a 12-bit field `C1 A1 C2 A2 C4 A4 B1 Q B2 D2 B4 D4`
/// (Q ignored; D1 is never sent), or `None` for a code no altitude has.
///
/// Annex 10 Vol IV, the Mode C altitude reporting code and its pulse table: `D2 D4 A1 A2 A4 B1 B2 B4` is
/// a reflected Gray code of the 500 ft step n500, and `C1 C2 C4` a Gray-like code of the 100 ft
/// step n100, read as Gray code with 7 standing for 5 and 0, 5, 6 not allowed. Where n500 is
/// odd the 100 ft code runs backwards (n100 := 6 - n100). Then
/// `altitude = 500 n500 + 100 n100 - 1300` ft, from -1200 to 126 700 ft.
pub fn gillham_ft(field: u16) -> Option<i32> {
    let bit = |k: u32| (field >> (11 - k)) & 1; // k = 0 for the first bit, C1
    let (c1, a1, c2, a2, c4, a4) = (bit(0), bit(1), bit(2), bit(3), bit(4), bit(5));
    let (b1, b2, d2, b4, d4) = (bit(6), bit(8), bit(9), bit(10), bit(11));
    let gray500 =
        (d2 << 7) | (d4 << 6) | (a1 << 5) | (a2 << 4) | (a4 << 3) | (b1 << 2) | (b2 << 1) | b4;
    let gray100 = (c1 << 2) | (c2 << 1) | c4;
    let n500 = i32::from(gray_to_binary(gray500));
    let mut n100 = match gray_to_binary(gray100) {
        7 => 5,
        n @ 1..=4 => i32::from(n),
        _ => return None,
    };
    if n500 % 2 == 1 {
        n100 = 6 - n100;
    }
    Some(500 * n500 + 100 * n100 - 1300)
}

/// The binary value of a reflected Gray code: each bit is the XOR of itself and all bits above.
fn gray_to_binary(gray: u16) -> u16 {
    let mut b = gray;
    let mut shift = gray >> 1;
    while shift != 0 {
        b ^= shift;
        shift >>= 1;
    }
    b
}

// ---------------------------------------------------------------------------------------------
// CPR

/// One CPR-encoded position: 17-bit latitude and longitude fractions of a zone (ME bits 23-39
/// and 40-56) and the format bit F (ME bit 22: 0 even, 1 odd).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Cpr {
    /// Odd format (F = 1).
    pub odd: bool,
    /// Latitude within the zone, units of 2^-17 zone.
    pub lat: u32,
    /// Longitude within the zone, units of 2^-17 zone.
    pub lon: u32,
}

/// 2^17, the CPR fraction denominator (Nb = 17 bits).
const CPR_SCALE: f64 = 131_072.0;

/// Latitudes, degrees, where NL(lat) drops from 59 - k to 58 - k (k = 0 .. 56): the table of
/// DO-260B A.1.7.2 and Doc 9871 Appendix C (and The 1090 MHz Riddle, "CPR"), which is the closed form
/// `NL = floor(2 pi / acos(1 - (1 - cos(pi / (2 NZ))) / cos^2(pi lat / 180)))`, NZ = 15,
/// solved for lat at each integer NL. The test checks each value against that formula.
const NL_TRANSITIONS_DEG: [f64; 57] = [
    10.470_471_30,
    14.828_174_37,
    18.186_263_57,
    21.029_394_93,
    23.545_044_87,
    25.829_247_07,
    27.938_987_10,
    29.911_356_86,
    31.772_097_08,
    33.539_934_36,
    35.228_995_98,
    36.850_251_08,
    38.412_418_92,
    39.922_566_84,
    41.386_518_32,
    42.809_140_12,
    44.194_549_51,
    45.546_267_23,
    46.867_332_52,
    48.160_391_28,
    49.427_764_39,
    50.671_501_66,
    51.893_424_69,
    53.095_161_53,
    54.278_174_72,
    55.443_784_44,
    56.593_187_56,
    57.727_473_54,
    58.847_637_76,
    59.954_592_77,
    61.049_177_74,
    62.132_166_59,
    63.204_274_79,
    64.266_165_23,
    65.318_453_10,
    66.361_710_08,
    67.396_467_74,
    68.423_220_22,
    69.442_426_31,
    70.454_510_75,
    71.459_864_73,
    72.458_845_45,
    73.451_774_42,
    74.438_934_16,
    75.420_562_57,
    76.396_843_91,
    77.367_894_61,
    78.333_740_83,
    79.294_282_25,
    80.249_232_13,
    81.198_013_49,
    82.139_569_81,
    83.071_994_45,
    83.991_735_63,
    84.891_661_91,
    85.755_416_21,
    86.535_369_98,
];

/// NL(lat), the number of longitude zones at a latitude in degrees: 59 at the equator, 2 up to
/// ±87°, 1 beyond (DO-260B A.1.7.2). A non-finite latitude gives 1.
pub fn cpr_nl(lat_deg: f64) -> u32 {
    let a = lat_deg.abs();
    for (k, &transition) in NL_TRANSITIONS_DEG.iter().enumerate() {
        if a < transition {
            return 59 - k as u32;
        }
    }
    if a <= 87.0 {
        2
    } else {
        1
    }
}

/// `x mod y` with the sign of `y`, as the CPR equations define it: `x - y floor(x / y)`.
fn cpr_mod(x: f64, y: f64) -> f64 {
    x - y * (x / y).floor()
}

/// Longitude folded into [-180, 180).
fn wrap_lon(lon: f64) -> f64 {
    let wrapped = cpr_mod(lon + 180.0, 360.0) - 180.0;
    // Rounding can give exactly 360 for a dividend just below a multiple of 360.
    if wrapped >= 180.0 {
        wrapped - 360.0
    } else {
        wrapped
    }
}

/// Globally unambiguous airborne position, degrees (lat, lon), from an even and an odd frame's
/// (lat, lon) CPR fields, taken from the newer frame's parity (DO-260B A.1.7.3; The 1090 MHz
/// Riddle, "Airborne position"):
///
/// ```text
/// dLat_e = 360/60, dLat_o = 360/59, lat_cpr = field / 2^17
/// j = floor(59 lat_cpr_e - 60 lat_cpr_o + 1/2)
/// lat_e = dLat_e (mod(j, 60) + lat_cpr_e),  lat_o = dLat_o (mod(j, 59) + lat_cpr_o)
///         (each minus 360 if >= 270)
/// reject unless NL(lat_e) = NL(lat_o)  (the two frames straddle a latitude zone boundary)
/// newer even: lat = lat_e, n = max(NL(lat), 1),     newer odd: lat = lat_o, n = max(NL(lat) - 1, 1)
/// m = floor(lon_cpr_e (NL(lat) - 1) - lon_cpr_o NL(lat) + 1/2)
/// lon = (360 / n) (mod(m, n) + lon_cpr of the newer frame), folded into [-180, 180)
/// ```
///
/// `None` when the zones differ, or for a latitude beyond ±90°.
pub fn cpr_global_airborne(
    even: (u32, u32),
    odd: (u32, u32),
    newer_is_odd: bool,
) -> Option<(f64, f64)> {
    let (lat_e_cpr, lon_e_cpr) = (f64::from(even.0) / CPR_SCALE, f64::from(even.1) / CPR_SCALE);
    let (lat_o_cpr, lon_o_cpr) = (f64::from(odd.0) / CPR_SCALE, f64::from(odd.1) / CPR_SCALE);
    let j = (59.0 * lat_e_cpr - 60.0 * lat_o_cpr + 0.5).floor();
    let fold = |lat: f64| if lat >= 270.0 { lat - 360.0 } else { lat };
    let lat_e = fold(360.0 / 60.0 * (cpr_mod(j, 60.0) + lat_e_cpr));
    let lat_o = fold(360.0 / 59.0 * (cpr_mod(j, 59.0) + lat_o_cpr));
    if lat_e.abs() > 90.0 || lat_o.abs() > 90.0 || cpr_nl(lat_e) != cpr_nl(lat_o) {
        return None;
    }
    let (lat, lon_cpr, odd_offset) = if newer_is_odd {
        (lat_o, lon_o_cpr, 1)
    } else {
        (lat_e, lon_e_cpr, 0)
    };
    let nl = cpr_nl(lat);
    let n = f64::from(nl.saturating_sub(odd_offset).max(1));
    let m = (lon_e_cpr * f64::from(nl - 1) - lon_o_cpr * f64::from(nl) + 0.5).floor();
    let lon = 360.0 / n * (cpr_mod(m, n) + lon_cpr);
    Some((lat, wrap_lon(lon)))
}

/// Locally unambiguous position, degrees (lat, lon), from one frame and a reference position
/// within half a zone of the true one: 180 NM airborne, 45 NM on the surface (DO-260B
/// A.1.7; The 1090 MHz Riddle, "Airborne position" and "Surface position"). With
/// `i` = 0 even, 1 odd, and `Z` = 360 airborne, 90 on the surface:
///
/// ```text
/// dLat = Z / (60 - i)
/// j = floor(lat_ref / dLat) + floor(mod(lat_ref, dLat) / dLat - lat_cpr + 1/2)
/// lat = dLat (j + lat_cpr)
/// dLon = Z / max(NL(lat) - i, 1)
/// m = floor(lon_ref / dLon) + floor(mod(lon_ref, dLon) / dLon - lon_cpr + 1/2)
/// lon = dLon (m + lon_cpr), folded into [-180, 180)
/// ```
///
/// `None` for a non-finite reference or a latitude beyond ±90°.
pub fn cpr_local(cpr: Cpr, reference_deg: (f64, f64), surface: bool) -> Option<(f64, f64)> {
    let (lat_ref, lon_ref) = reference_deg;
    if !lat_ref.is_finite() || !lon_ref.is_finite() {
        return None;
    }
    let zone = if surface { 90.0 } else { 360.0 };
    let i = u32::from(cpr.odd);
    let lat_cpr = f64::from(cpr.lat) / CPR_SCALE;
    let lon_cpr = f64::from(cpr.lon) / CPR_SCALE;
    let d_lat = zone / f64::from(60 - i);
    let j = (lat_ref / d_lat).floor() + (cpr_mod(lat_ref, d_lat) / d_lat - lat_cpr + 0.5).floor();
    let lat = d_lat * (j + lat_cpr);
    if lat.abs() > 90.0 {
        return None;
    }
    let d_lon = zone / f64::from(cpr_nl(lat).saturating_sub(i).max(1));
    let m = (lon_ref / d_lon).floor() + (cpr_mod(lon_ref, d_lon) / d_lon - lon_cpr + 0.5).floor();
    Some((lat, wrap_lon(d_lon * (m + lon_cpr))))
}

// ---------------------------------------------------------------------------------------------
// The ME field

/// The source of a vertical rate (ME bit 36 of an airborne velocity message).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum VerticalRateSource {
    /// 0: geometric (GNSS).
    Gnss,
    /// 1: barometric.
    Baro,
}

/// What the ME field of an extended squitter says, in the units of the message.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum AdsbMessage {
    /// TC 1-4: aircraft identification and category (The 1090 MHz Riddle, "Identification").
    Identification {
        /// Emitter category, ME bits 6-8 (its meaning depends on the type code).
        category: u8,
        /// The 8 characters, trailing spaces removed.
        callsign: String,
    },
    /// TC 5-8: surface position (Doc 9871 Appendix C; The 1090 MHz Riddle, "Surface position").
    SurfacePosition {
        /// Ground speed from the movement field (ME bits 6-12), kt.
        ground_speed_kt: Option<f64>,
        /// Ground track (ME bits 14-20, when the status bit 13 is set), degrees from true north.
        track_deg: Option<f64>,
        /// The CPR position (surface encoding).
        cpr: Cpr,
    },
    /// TC 9-18 and 20-22: airborne position (Doc 9871 Appendix C; The 1090 MHz Riddle, "Airborne position").
    AirbornePosition {
        /// Barometric altitude (TC 9-18) or GNSS height (TC 20-22).
        altitude: Altitude,
        /// The CPR position (airborne encoding).
        cpr: Cpr,
    },
    /// TC 19 subtypes 1 (subsonic) and 2 (supersonic, 4 kt units): velocity over ground
    /// (Doc 9871 Appendix C; The 1090 MHz Riddle, "Airborne velocity").
    GroundVelocity {
        /// (east, north) components, kt; `None` when either is not available.
        east_north_kt: Option<(f64, f64)>,
        /// Vertical rate, ft/min, positive up.
        vertical_rate_ft_min: Option<f64>,
        /// Source of the vertical rate.
        vertical_rate_source: VerticalRateSource,
    },
    /// TC 19 subtypes 3 (subsonic) and 4 (supersonic): airspeed and heading. A heading is not a
    /// track and an airspeed not a ground speed, so only the vertical rate goes into an
    /// [`Update`].
    AirspeedVelocity {
        /// Magnetic heading, degrees, when its status bit is set.
        heading_deg: Option<f64>,
        /// Airspeed, kt.
        airspeed_kt: Option<f64>,
        /// The airspeed is true (TAS), not indicated (IAS).
        true_airspeed: bool,
        /// Vertical rate, ft/min, positive up.
        vertical_rate_ft_min: Option<f64>,
        /// Source of the vertical rate.
        vertical_rate_source: VerticalRateSource,
    },
}

/// An extended squitter with a good CRC, and what it says.
#[derive(Clone, Debug, PartialEq)]
pub struct AdsbFrame {
    /// 17 or 18.
    pub df: u8,
    /// The 24-bit address (frame bits 9-32).
    pub icao: u32,
    /// Type code, ME bits 1-5.
    pub type_code: u8,
    /// The decoded ME field.
    pub message: AdsbMessage,
}

/// The 6-bit character set of the identification message (Annex 10 Vol IV; The
/// 1090 MHz Riddle, "Identification"): 1-26 letters, 32 space, 48-57 digits; `#` is undefined.
const CALLSIGN_CHARSET: &[u8; 64] =
    b"#ABCDEFGHIJKLMNOPQRSTUVWXYZ##### ###############0123456789######";

/// ME bits `first..=last` (1-based, first = most significant) of the 56-bit field `me`.
fn bits(me: u64, first: u32, last: u32) -> u32 {
    ((me >> (56 - last)) & ((1u64 << (last - first + 1)) - 1)) as u32
}

/// Checks length and CRC of a DF17/DF18 frame and decodes its ME field.
///
/// Frame layout (Doc 9871 C.2.1): DF (bits 1-5), CA or CF (6-8), address AA (9-32), ME (33-88),
/// parity PI (89-112). DF18 is decoded for CF 0 (ADS-B from a non-transponder device), 2 (fine
/// TIS-B with an ICAO address) and 6 (ADS-R), with the DF17 ME layouts.
pub fn parse_adsb(frame: &[u8]) -> Result<AdsbFrame, ModesError> {
    let df = checked_df(frame)?;
    if df != 17 && df != 18 {
        return Err(ModesError::NotAdsb { df });
    }
    let residual = crc24_residual(frame);
    if residual != 0 {
        return Err(ModesError::BadCrc { df, residual });
    }
    let cf = frame[0] & 0x7;
    if df == 18 && !matches!(cf, 0 | 2 | 6) {
        return Err(ModesError::UnsupportedDf18 { cf });
    }
    let icao = u32::from_be_bytes([0, frame[1], frame[2], frame[3]]);
    let me = frame[4..11]
        .iter()
        .fold(0u64, |acc, &b| (acc << 8) | u64::from(b));
    let type_code = bits(me, 1, 5) as u8;
    let message = match type_code {
        1..=4 => identification(icao, me)?,
        5..=8 => surface_position(me),
        9..=18 => AdsbMessage::AirbornePosition {
            altitude: baro_altitude(bits(me, 9, 20) as u16),
            cpr: cpr_fields(me),
        },
        19 => velocity(icao, me)?,
        20..=22 => {
            let h = bits(me, 9, 20);
            AdsbMessage::AirbornePosition {
                altitude: if h == 0 {
                    Altitude::Unavailable
                } else {
                    Altitude::GnssM(f64::from(h))
                },
                cpr: cpr_fields(me),
            }
        }
        _ => return Err(ModesError::UnsupportedTypeCode { icao, type_code }),
    };
    Ok(AdsbFrame {
        df,
        icao,
        type_code,
        message,
    })
}

/// ME bits 22 (F), 23-39 (lat), 40-56 (lon), the same in airborne and surface positions.
fn cpr_fields(me: u64) -> Cpr {
    Cpr {
        odd: bits(me, 22, 22) == 1,
        lat: bits(me, 23, 39),
        lon: bits(me, 40, 56),
    }
}

/// TC 1-4: category (ME bits 6-8) and eight 6-bit characters (ME bits 9-56).
fn identification(icao: u32, me: u64) -> Result<AdsbMessage, ModesError> {
    let mut callsign = String::with_capacity(8);
    for k in 0..8 {
        let code = bits(me, 9 + 6 * k, 14 + 6 * k) as u8;
        let c = CALLSIGN_CHARSET[usize::from(code)];
        if c == b'#' {
            return Err(ModesError::InvalidCallsign { icao, code });
        }
        callsign.push(char::from(c));
    }
    Ok(AdsbMessage::Identification {
        category: bits(me, 6, 8) as u8,
        callsign: callsign.trim().to_string(),
    })
}

/// Ground speed, kt, of the surface movement field (Doc 9871 Appendix C; The 1090 MHz Riddle,
/// "Surface position"): 0 no information, 1 stopped, then steps of 0.125 kt from 0.125 kt
/// (codes 2-8), 0.25 kt from 1 kt (9-12), 0.5 kt from 2 kt (13-38), 1 kt from 15 kt (39-93),
/// 2 kt from 70 kt (94-108), 5 kt from 100 kt (109-123), 124 for 175 kt or more, 125-127
/// reserved.
pub fn surface_movement_kt(code: u8) -> Option<f64> {
    let step = |base: f64, first: u8, step: f64| base + f64::from(code - first) * step;
    match code {
        1 => Some(0.0),
        2..=8 => Some(step(0.125, 2, 0.125)),
        9..=12 => Some(step(1.0, 9, 0.25)),
        13..=38 => Some(step(2.0, 13, 0.5)),
        39..=93 => Some(step(15.0, 39, 1.0)),
        94..=108 => Some(step(70.0, 94, 2.0)),
        109..=123 => Some(step(100.0, 109, 5.0)),
        124 => Some(175.0),
        _ => None,
    }
}

/// TC 5-8: movement (ME bits 6-12), track status (13), track (14-20, 360/128 degree units).
fn surface_position(me: u64) -> AdsbMessage {
    let track_deg = (bits(me, 13, 13) == 1).then(|| f64::from(bits(me, 14, 20)) * 360.0 / 128.0);
    AdsbMessage::SurfacePosition {
        ground_speed_kt: surface_movement_kt(bits(me, 6, 12) as u8),
        track_deg,
        cpr: cpr_fields(me),
    }
}

/// TC 19. Subtypes 1-2: E-W sign (ME bit 14, 1 = west) and speed + 1 (15-24), N-S sign (25,
/// 1 = south) and speed + 1 (26-35). Subtypes 3-4: heading status (14), heading (15-24, 360/1024
/// degree units), airspeed type (25, 1 = TAS), airspeed + 1 (26-35). All subtypes: vertical rate
/// source (36), sign (37, 1 = down), rate / 64 ft/min + 1 (38-46). A speed field of 0 means not
/// available; supersonic subtypes (2, 4) count in 4 kt.
fn velocity(icao: u32, me: u64) -> Result<AdsbMessage, ModesError> {
    let subtype = bits(me, 6, 8) as u8;
    let unit_kt = match subtype {
        1 | 3 => 1.0,
        2 | 4 => 4.0,
        _ => return Err(ModesError::UnsupportedVelocitySubtype { icao, subtype }),
    };
    let signed = |sign_bit: u32, value: u32, unit: f64| {
        (value != 0).then(|| {
            let v = f64::from(value - 1) * unit;
            if sign_bit == 1 {
                -v
            } else {
                v
            }
        })
    };
    let vertical_rate_ft_min = signed(bits(me, 37, 37), bits(me, 38, 46), 64.0);
    let vertical_rate_source = if bits(me, 36, 36) == 1 {
        VerticalRateSource::Baro
    } else {
        VerticalRateSource::Gnss
    };
    if subtype <= 2 {
        let east = signed(bits(me, 14, 14), bits(me, 15, 24), unit_kt);
        let north = signed(bits(me, 25, 25), bits(me, 26, 35), unit_kt);
        Ok(AdsbMessage::GroundVelocity {
            east_north_kt: east.zip(north),
            vertical_rate_ft_min,
            vertical_rate_source,
        })
    } else {
        Ok(AdsbMessage::AirspeedVelocity {
            heading_deg: (bits(me, 14, 14) == 1)
                .then(|| f64::from(bits(me, 15, 24)) * 360.0 / 1024.0),
            airspeed_kt: signed(0, bits(me, 26, 35), unit_kt),
            true_airspeed: bits(me, 25, 25) == 1,
            vertical_rate_ft_min,
            vertical_rate_source,
        })
    }
}

// ---------------------------------------------------------------------------------------------
// The stateful decoder

/// What [`AdsbDecoder`] has seen. All counters only grow.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ModesStats {
    /// Frames given to [`AdsbDecoder::decode`].
    pub frames: u64,
    /// Frames of a valid length, by downlink format (index = DF, 0-31).
    pub by_df: [u64; 32],
    /// Frames of a length that is not 7 or 14 bytes, or does not fit their DF.
    pub wrong_length: u64,
    /// Frames of a valid length that are not DF17/DF18, ignored.
    pub not_adsb: u64,
    /// DF17/DF18 frames with a non-zero CRC residual, rejected.
    pub bad_crc: u64,
    /// DF18 frames with a control field that is not decoded (CF other than 0, 2, 6).
    pub unsupported_df18: u64,
    /// DF17/DF18 frames with a good CRC whose ME field was decoded (or tried).
    pub adsb: u64,
    /// Identification messages decoded (TC 1-4).
    pub identification: u64,
    /// Identification messages with an undefined character, rejected.
    pub invalid_callsign: u64,
    /// Airborne position messages (TC 9-18, 20-22).
    pub airborne_position: u64,
    /// Barometric altitudes in the 100 ft Gillham code, decoded.
    pub altitude_gillham: u64,
    /// Barometric altitudes in a Gillham code no altitude has.
    pub altitude_invalid: u64,
    /// Airborne position messages without altitude (the field is 0).
    pub altitude_unavailable: u64,
    /// Positions decoded from an even/odd pair (global decoding).
    pub positions_global: u64,
    /// Airborne positions decoded from one frame and a reference (local decoding).
    pub positions_local: u64,
    /// Even/odd pairs rejected because they straddle a latitude zone boundary.
    pub cpr_zone_mismatch: u64,
    /// Airborne position messages whose position could not be decoded yet: no partner frame
    /// within [`CPR_PAIR_MAX_S`] and no reference within [`LOCAL_REFERENCE_MAX_AGE_S`].
    pub cpr_undecoded: u64,
    /// Surface position messages (TC 5-8).
    pub surface_position: u64,
    /// Surface positions decoded relative to a recent position of the same aircraft.
    pub surface_positions_local: u64,
    /// Surface positions not decoded: no recent position of that aircraft (global surface
    /// decoding, which needs the receiver's position, is not supported).
    pub surface_no_reference: u64,
    /// Airborne velocities over ground (TC 19 subtypes 1-2).
    pub velocity_ground: u64,
    /// Airborne velocities by airspeed and heading (TC 19 subtypes 3-4): only their vertical
    /// rate is used.
    pub velocity_airspeed: u64,
    /// Airborne velocities of an undefined subtype.
    pub unsupported_velocity_subtype: u64,
    /// Extended squitters of a type code that is not decoded (0, 23-31).
    pub unsupported_type_code: u64,
    /// Aircraft whose CPR state was forgotten to make room for another.
    pub evicted: u64,
}

/// A CPR frame received at a time.
#[derive(Clone, Copy, Debug)]
struct CprSample {
    lat: u32,
    lon: u32,
    t_s: f64,
}

/// The CPR state of one aircraft.
#[derive(Clone, Copy, Debug, Default)]
struct Aircraft {
    /// Key in [`AircraftTable::order`].
    seq: u64,
    /// The last airborne even and odd frames.
    even: Option<CprSample>,
    odd: Option<CprSample>,
    /// The last decoded position, degrees, and when.
    reference: Option<(f64, f64, f64)>,
}

impl Aircraft {
    /// The last decoded position if it is at most [`LOCAL_REFERENCE_MAX_AGE_S`] old at `t_s`.
    fn fresh_reference(&self, t_s: f64) -> Option<(f64, f64)> {
        self.reference
            .filter(|&(_, _, t)| (t_s - t).abs() <= LOCAL_REFERENCE_MAX_AGE_S)
            .map(|(lat, lon, _)| (lat, lon))
    }
}

/// Per-aircraft state, at most `max` entries, the least recently heard from evicted first.
#[derive(Clone, Debug)]
struct AircraftTable {
    map: HashMap<u32, Aircraft>,
    /// Sequence number of the last message of each aircraft -> address, oldest first.
    order: BTreeMap<u64, u32>,
    seq: u64,
    max: usize,
    evicted: u64,
}

impl AircraftTable {
    fn new(max: usize) -> Self {
        Self {
            map: HashMap::new(),
            order: BTreeMap::new(),
            seq: 0,
            max: max.max(1),
            evicted: 0,
        }
    }

    /// The state of `icao`, created if new (evicting the oldest entry when full), and marked
    /// as the most recently heard from.
    fn touch(&mut self, icao: u32) -> &mut Aircraft {
        if !self.map.contains_key(&icao) && self.map.len() >= self.max {
            if let Some((_, oldest)) = self.order.pop_first() {
                self.map.remove(&oldest);
                self.evicted += 1;
            }
        }
        self.seq += 1;
        let aircraft = self.map.entry(icao).or_default();
        self.order.remove(&aircraft.seq);
        aircraft.seq = self.seq;
        self.order.insert(self.seq, icao);
        aircraft
    }
}

/// Decodes a stream of Mode S frames into [`Update`]s, keeping the CPR state of each aircraft
/// (the last even and odd airborne frames and the last decoded position) for the position
/// decoding, for at most [`AdsbDecoder::max_aircraft`] aircraft.
///
/// Position policy, for each airborne position frame:
/// 1. If the last frame of the other parity from that aircraft came at most [`CPR_PAIR_MAX_S`]
///    earlier or later, the pair decodes globally ([`cpr_global_airborne`], the frame just
///    received taken as the newer), unless the two lie in different latitude zones.
/// 2. Otherwise, if that aircraft has a position decoded at most
///    [`LOCAL_REFERENCE_MAX_AGE_S`] ago, the frame decodes locally against it ([`cpr_local`]).
/// 3. Otherwise it waits for a partner, and the update carries its altitude only.
///
/// Every decoded position becomes the aircraft's new reference, so a global decoding corrects
/// whatever a chain of local ones did. Surface positions decode only locally (2), with the
/// surface zones.
///
/// ```
/// use vfrcas_formats::modes::AdsbDecoder;
/// let hex = |s: &str| (0..s.len()).step_by(2).map(|i| u8::from_str_radix(&s[i..i + 2], 16).unwrap()).collect::<Vec<u8>>();
/// let mut decoder = AdsbDecoder::new();
/// let odd = decoder.decode(&hex("8D40621D58C386435CC412692AD6"), 0.0).unwrap().unwrap();
/// assert_eq!(odd.lat_lon_deg, None); // one frame: altitude only
/// let even = decoder.decode(&hex("8D40621D58C382D690C8AC2863A7"), 2.0).unwrap().unwrap();
/// let (lat, lon) = even.lat_lon_deg.unwrap();
/// assert!((lat - 52.2572).abs() < 1e-4 && (lon - 3.91937).abs() < 1e-4);
/// ```
#[derive(Clone, Debug)]
pub struct AdsbDecoder {
    aircraft: AircraftTable,
    stats: ModesStats,
}

impl Default for AdsbDecoder {
    fn default() -> Self {
        Self::new()
    }
}

impl AdsbDecoder {
    /// A decoder that keeps the state of up to [`DEFAULT_MAX_AIRCRAFT`] aircraft.
    pub fn new() -> Self {
        Self::with_max_aircraft(DEFAULT_MAX_AIRCRAFT)
    }

    /// A decoder that keeps the state of up to `max_aircraft` (at least 1) aircraft.
    pub fn with_max_aircraft(max_aircraft: usize) -> Self {
        Self {
            aircraft: AircraftTable::new(max_aircraft),
            stats: ModesStats::default(),
        }
    }

    /// The most aircraft whose state is kept.
    pub fn max_aircraft(&self) -> usize {
        self.aircraft.max
    }

    /// Aircraft whose state is kept now.
    pub fn tracked_aircraft(&self) -> usize {
        self.aircraft.map.len()
    }

    /// The counters so far.
    pub fn stats(&self) -> &ModesStats {
        &self.stats
    }

    /// Decodes one Mode S frame (7 or 14 bytes) received at `t_s`, seconds on any clock that
    /// does not jump (the Beast 12 MHz counter / 12e6 will do): it times the CPR pairs and the
    /// age of references.
    ///
    /// `Ok(None)` for a frame that is valid but tells nothing this decoder reports (a DF other
    /// than 17/18), `Err` for a frame that is broken or of a kind not decoded. An update holds
    /// what that one message said: the identification a callsign, an airborne position its
    /// altitude and, once decodable, the position, a velocity the ground speed, track and
    /// vertical rate.
    pub fn decode(&mut self, frame: &[u8], t_s: f64) -> Result<Option<Update>, ModesError> {
        self.stats.frames += 1;
        let parsed = match checked_df(frame) {
            Ok(df) => {
                self.stats.by_df[usize::from(df)] += 1;
                parse_adsb(frame)
            }
            Err(e) => Err(e),
        };
        let frame = match parsed {
            Ok(f) => f,
            Err(e) => {
                match &e {
                    ModesError::Length { .. } | ModesError::LengthForDf { .. } => {
                        self.stats.wrong_length += 1
                    }
                    ModesError::NotAdsb { .. } => {
                        self.stats.not_adsb += 1;
                        return Ok(None);
                    }
                    ModesError::BadCrc { .. } => self.stats.bad_crc += 1,
                    ModesError::UnsupportedDf18 { .. } => self.stats.unsupported_df18 += 1,
                    ModesError::UnsupportedTypeCode { .. } => {
                        self.stats.adsb += 1;
                        self.stats.unsupported_type_code += 1
                    }
                    ModesError::UnsupportedVelocitySubtype { .. } => {
                        self.stats.adsb += 1;
                        self.stats.unsupported_velocity_subtype += 1
                    }
                    ModesError::InvalidCallsign { .. } => {
                        self.stats.adsb += 1;
                        self.stats.invalid_callsign += 1
                    }
                }
                return Err(e);
            }
        };
        self.stats.adsb += 1;
        let mut update = Update {
            icao: frame.icao,
            ..Update::default()
        };
        match frame.message {
            AdsbMessage::Identification { callsign, .. } => {
                self.stats.identification += 1;
                if callsign.is_empty() {
                    return Ok(None);
                }
                update.callsign = Some(callsign);
            }
            AdsbMessage::AirbornePosition { altitude, cpr } => {
                self.stats.airborne_position += 1;
                match altitude {
                    Altitude::BaroGillhamFt(_) => self.stats.altitude_gillham += 1,
                    Altitude::Invalid => self.stats.altitude_invalid += 1,
                    Altitude::Unavailable => self.stats.altitude_unavailable += 1,
                    Altitude::Baro25Ft(_) | Altitude::GnssM(_) => {}
                }
                update.altitude_m = altitude.metres();
                update.altitude_is_geometric = matches!(altitude, Altitude::GnssM(_));
                update.lat_lon_deg = self.airborne_position(frame.icao, cpr, t_s);
                update.on_ground = Some(false);
            }
            AdsbMessage::SurfacePosition {
                ground_speed_kt,
                track_deg,
                cpr,
            } => {
                self.stats.surface_position += 1;
                update.on_ground = Some(true);
                update.ground_speed_m_s = ground_speed_kt.map(|v| v * M_S_PER_KT);
                update.track_rad = track_deg.map(|d| normalize_rad(d.to_radians()));
                update.lat_lon_deg = self.surface_position(frame.icao, cpr, t_s);
            }
            AdsbMessage::GroundVelocity {
                east_north_kt,
                vertical_rate_ft_min,
                ..
            } => {
                self.stats.velocity_ground += 1;
                if let Some((east, north)) = east_north_kt {
                    let speed_kt = east.hypot(north);
                    update.ground_speed_m_s = Some(speed_kt * M_S_PER_KT);
                    // Track from north towards east; undefined at rest.
                    update.track_rad = (speed_kt > 0.0).then(|| normalize_rad(east.atan2(north)));
                }
                update.vertical_rate_m_s = vertical_rate_ft_min.map(|v| v * M_S_PER_FT_MIN);
                update.on_ground = Some(false);
            }
            AdsbMessage::AirspeedVelocity {
                vertical_rate_ft_min,
                ..
            } => {
                self.stats.velocity_airspeed += 1;
                update.vertical_rate_m_s = vertical_rate_ft_min.map(|v| v * M_S_PER_FT_MIN);
                update.on_ground = Some(false);
            }
        }
        Ok(Some(update))
    }

    /// The position policy of [`AdsbDecoder`] for one airborne frame.
    fn airborne_position(&mut self, icao: u32, cpr: Cpr, t_s: f64) -> Option<(f64, f64)> {
        let aircraft = self.aircraft.touch(icao);
        let sample = CprSample {
            lat: cpr.lat,
            lon: cpr.lon,
            t_s,
        };
        let partner = if cpr.odd {
            aircraft.odd = Some(sample);
            aircraft.even
        } else {
            aircraft.even = Some(sample);
            aircraft.odd
        };
        let mut position = None;
        if let Some(p) = partner.filter(|p| (t_s - p.t_s).abs() <= CPR_PAIR_MAX_S) {
            let (even, odd) = if cpr.odd {
                ((p.lat, p.lon), (cpr.lat, cpr.lon))
            } else {
                ((cpr.lat, cpr.lon), (p.lat, p.lon))
            };
            position = cpr_global_airborne(even, odd, cpr.odd);
            match position {
                Some(_) => self.stats.positions_global += 1,
                None => self.stats.cpr_zone_mismatch += 1,
            }
        }
        if position.is_none() {
            position = aircraft
                .fresh_reference(t_s)
                .and_then(|r| cpr_local(cpr, r, false));
            match position {
                Some(_) => self.stats.positions_local += 1,
                None => self.stats.cpr_undecoded += 1,
            }
        }
        if let Some((lat, lon)) = position {
            aircraft.reference = Some((lat, lon, t_s));
        }
        self.stats.evicted = self.aircraft.evicted;
        position
    }

    /// Local decoding of a surface frame against the aircraft's last position.
    fn surface_position(&mut self, icao: u32, cpr: Cpr, t_s: f64) -> Option<(f64, f64)> {
        let aircraft = self.aircraft.touch(icao);
        let position = aircraft
            .fresh_reference(t_s)
            .and_then(|r| cpr_local(cpr, r, true));
        match position {
            Some((lat, lon)) => {
                self.stats.surface_positions_local += 1;
                aircraft.reference = Some((lat, lon, t_s));
            }
            None => self.stats.surface_no_reference += 1,
        }
        self.stats.evicted = self.aircraft.evicted;
        position
    }
}

/// An angle folded into [0, 2 pi).
fn normalize_rad(a: f64) -> f64 {
    let r = a.rem_euclid(TAU);
    if r >= TAU {
        0.0
    } else {
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::beast::BeastFramer;

    fn hex(s: &str) -> Vec<u8> {
        (0..s.len())
            .step_by(2)
            .map(|i| u8::from_str_radix(&s[i..i + 2], 16).unwrap())
            .collect()
    }

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    // The 1090 MHz Riddle's examples (X-Val: mode-s.org and pyModeS 3.6.1's `decode`, run in a
    // scratch environment, give the same values).
    const IDENT: &str = "8D4840D6202CC371C32CE0576098";
    const POS_EVEN: &str = "8D40621D58C382D690C8AC2863A7";
    const POS_ODD: &str = "8D40621D58C386435CC412692AD6";
    const VELOCITY: &str = "8D485020994409940838175B284F";
    const AIRSPEED: &str = "8DA05F219B06B6AF189400CBC33F";

    #[test]
    fn crc_of_good_frames_is_zero() {
        for m in [IDENT, POS_EVEN, POS_ODD, VELOCITY, AIRSPEED] {
            assert_eq!(crc24_residual(&hex(m)), 0, "{m}");
        }
        // The parity field is the CRC of the rest.
        let f = hex(IDENT);
        assert_eq!(crc24(&f[..11]), 0x576098);
    }

    #[test]
    fn crc_residual_of_replies_is_the_address_or_the_interrogator() {
        // The capture's first frame, a DF4 reply: its residual is the address of the aircraft
        // (AP = CRC ^ AA). Its fifth, a DF11 all-call reply from 3981E4: the residual is the
        // interrogator code, 11. (X-Val: a bitwise CRC in Python gives the same.)
        assert_eq!(crc24_residual(&hex("20000CA8F70AA7")), 0x3981E4);
        assert_eq!(crc24_residual(&hex("5D3981E46DC8EB")), 11);
    }

    #[test]
    fn a_flipped_bit_is_rejected_with_its_residual() {
        let good = hex(VELOCITY);
        for bit in 0..112 {
            let mut bad = good.clone();
            bad[bit / 8] ^= 0x80 >> (bit % 8);
            let mut decoder = AdsbDecoder::new();
            let result = decoder.decode(&bad, 0.0);
            if bit < 5 && downlink_format(&bad) != 17 {
                // The DF itself changed: no longer an extended squitter (or a wrong length).
                assert!(
                    !matches!(result, Err(ModesError::BadCrc { .. })),
                    "bit {bit}"
                );
                continue;
            }
            match result {
                Err(ModesError::BadCrc { df, residual }) => {
                    assert_eq!(df, downlink_format(&bad));
                    assert_ne!(residual, 0);
                    assert_eq!(residual, crc24_residual(&bad));
                }
                other => panic!("bit {bit}: {other:?}"),
            }
            assert_eq!(decoder.stats().bad_crc, 1);
        }
        let mut bad = hex(VELOCITY);
        bad[13] ^= 1;
        let e = AdsbDecoder::new().decode(&bad, 0.0).unwrap_err();
        assert_eq!(
            e.to_string(),
            "DF17 frame with a bad CRC: residual 000001, not 0"
        );
    }

    #[test]
    fn lengths_are_checked() {
        let mut d = AdsbDecoder::new();
        assert_eq!(d.decode(&[], 0.0), Err(ModesError::Length { len: 0 }));
        let long = hex(IDENT);
        assert_eq!(
            d.decode(&long[..13], 0.0),
            Err(ModesError::Length { len: 13 })
        );
        assert_eq!(
            d.decode(&long[..7], 0.0),
            Err(ModesError::LengthForDf {
                df: 17,
                len: 7,
                expected: 14
            })
        );
        assert_eq!(
            d.decode(&[0x5d; 14], 0.0).unwrap_err().to_string(),
            "DF11 frame of 14 bytes: DF11 frames have 7"
        );
        assert_eq!(d.stats().wrong_length, 4);
        assert_eq!(d.stats().frames, 4);
        // A short frame of another DF is valid and ignored.
        assert_eq!(d.decode(&hex("5D3981E46DC8EB"), 0.0), Ok(None));
        assert_eq!(d.stats().not_adsb, 1);
        assert_eq!(d.stats().by_df[11], 1);
    }

    #[test]
    fn identification_klm1023() {
        let f = parse_adsb(&hex(IDENT)).unwrap();
        assert_eq!((f.df, f.icao, f.type_code), (17, 0x4840D6, 4));
        assert_eq!(
            f.message,
            AdsbMessage::Identification {
                category: 0,
                callsign: "KLM1023".into()
            }
        );
        let u = AdsbDecoder::new()
            .decode(&hex(IDENT), 0.0)
            .unwrap()
            .unwrap();
        assert_eq!(u.callsign.as_deref(), Some("KLM1023"));
        assert_eq!(u.icao, 0x4840D6);
    }

    #[test]
    fn altitude_of_the_position_example_is_38000_ft() {
        let f = parse_adsb(&hex(POS_EVEN)).unwrap();
        let AdsbMessage::AirbornePosition { altitude, cpr } = f.message else {
            panic!("{f:?}")
        };
        assert_eq!(altitude, Altitude::Baro25Ft(38000));
        assert_eq!(
            cpr,
            Cpr {
                odd: false,
                lat: 93000,
                lon: 51372
            }
        );
        let u = AdsbDecoder::new()
            .decode(&hex(POS_ODD), 0.0)
            .unwrap()
            .unwrap();
        assert!(close(u.altitude_m.unwrap(), 38000.0 * 0.3048, 1e-9));
        assert_eq!(u.on_ground, Some(false));
    }

    #[test]
    fn global_decoding_of_the_riddle_pair() {
        // The Riddle: even at t = 1457996402, odd at t = 1457996400, so the even frame is the
        // newer one, and the position is lat 52.25720, lon 3.91937.
        let (even, odd) = ((93000, 51372), (74158, 50194));
        let (lat, lon) = cpr_global_airborne(even, odd, false).unwrap();
        assert!(
            close(lat, 52.257_202, 1e-6) && close(lon, 3.919_373, 1e-6),
            "{lat} {lon}"
        );
        // With the odd frame the newer one, the position is that of the odd grid (X-Val:
        // pyModeS 3.6.1 `airborne_position_pair(..., even_is_newer=False)`).
        let (lat, lon) = cpr_global_airborne(even, odd, true).unwrap();
        assert!(
            close(lat, 52.265_780, 1e-6) && close(lon, 3.938_913, 1e-6),
            "{lat} {lon}"
        );

        // Through the decoder, in the Riddle's order: odd first, even 2 s later.
        let mut d = AdsbDecoder::new();
        let first = d.decode(&hex(POS_ODD), 1457996400.0).unwrap().unwrap();
        assert_eq!(first.lat_lon_deg, None);
        let second = d.decode(&hex(POS_EVEN), 1457996402.0).unwrap().unwrap();
        let (lat, lon) = second.lat_lon_deg.unwrap();
        assert!(close(lat, 52.2572, 5e-5) && close(lon, 3.91937, 5e-6));
        assert_eq!(second.icao, 0x40621D);
        assert!(close(second.altitude_m.unwrap(), 11582.4, 1e-9));
        assert_eq!(d.stats().positions_global, 1);
        assert_eq!(d.stats().cpr_undecoded, 1);
    }

    #[test]
    fn a_pair_more_than_10_s_apart_does_not_decode_globally() {
        let mut d = AdsbDecoder::new();
        d.decode(&hex(POS_ODD), 0.0).unwrap();
        let u = d.decode(&hex(POS_EVEN), 10.5).unwrap().unwrap();
        assert_eq!(u.lat_lon_deg, None);
        assert_eq!(d.stats().positions_global, 0);
        assert_eq!(d.stats().cpr_undecoded, 2);
        // 10 s exactly is still a pair.
        let mut d = AdsbDecoder::new();
        d.decode(&hex(POS_ODD), 0.0).unwrap();
        assert!(d
            .decode(&hex(POS_EVEN), 10.0)
            .unwrap()
            .unwrap()
            .lat_lon_deg
            .is_some());
    }

    #[test]
    fn a_pair_across_a_latitude_zone_boundary_is_rejected() {
        // Even frame at lat 10.47 (NL 59), odd frame at 10.48 (NL 58): encode the two
        // latitudes with the CPR encoding (DO-260B A.1.7) and check the NL test rejects.
        let encode = |lat: f64, odd: bool| {
            let d_lat = 360.0 / if odd { 59.0 } else { 60.0 };
            let yz = (CPR_SCALE * cpr_mod(lat, d_lat) / d_lat + 0.5).floor();
            (yz as u32) & 0x1FFFF
        };
        let even = (encode(10.465, false), 0);
        let odd = (encode(10.476, true), 0);
        assert_eq!(cpr_nl(10.465), 59);
        assert_eq!(cpr_nl(10.476), 58);
        assert_eq!(cpr_global_airborne(even, odd, true), None);
        // The same latitudes on one side of the boundary decode.
        let odd_same_zone = (encode(10.466, true), 0);
        let (lat, _) = cpr_global_airborne(even, odd_same_zone, true).unwrap();
        assert!(close(lat, 10.466, 1e-4));
    }

    #[test]
    fn local_decoding_riddle_example() {
        // The Riddle: the even frame with reference (52.258, 3.918) gives 52.2572, 3.91937.
        let f = parse_adsb(&hex(POS_EVEN)).unwrap();
        let AdsbMessage::AirbornePosition { cpr, .. } = f.message else {
            panic!()
        };
        let (lat, lon) = cpr_local(cpr, (52.258, 3.918), false).unwrap();
        assert!(
            close(lat, 52.257_202, 1e-6) && close(lon, 3.919_373, 1e-6),
            "{lat} {lon}"
        );
        // Any reference within the half zone gives the same answer.
        for (dlat, dlon) in [(-2.0, -2.0), (2.5, 1.0), (0.0, 3.0), (-2.9, 0.0)] {
            let p = cpr_local(cpr, (52.2572 + dlat, 3.919 + dlon), false).unwrap();
            assert!(
                close(p.0, lat, 1e-9) && close(p.1, lon, 1e-9),
                "{dlat} {dlon}"
            );
        }
        assert_eq!(cpr_local(cpr, (f64::NAN, 0.0), false), None);
    }

    #[test]
    fn local_decoding_in_the_decoder_after_a_global_fix() {
        // Frames of the capture (48520A near Toulouse): an even/odd pair 0.95 s apart, then an
        // even frame 24 s after the odd one, too late for a pair: it decodes locally.
        // X-Val: pyModeS 3.6.1 airborne_position_with_ref gives 43.656647, 1.229638.
        let mut d = AdsbDecoder::new();
        assert_eq!(
            d.decode(&hex("8D48520A58C38118524B549E1B08"), 100.0)
                .unwrap()
                .unwrap()
                .lat_lon_deg,
            None
        );
        let (lat, lon) = d
            .decode(&hex("8D48520A58C3849C784990179AE0"), 100.95)
            .unwrap()
            .unwrap()
            .lat_lon_deg
            .unwrap();
        assert!(close(lat, 43.644_213, 1e-6) && close(lon, 1.231_515, 1e-6));
        let (lat, lon) = d
            .decode(&hex("8D48520A58C3811ABC4B3353A802"), 125.0)
            .unwrap()
            .unwrap()
            .lat_lon_deg
            .unwrap();
        assert!(close(lat, 43.656_647, 1e-6) && close(lon, 1.229_638, 1e-6));
        assert_eq!(d.stats().positions_global, 1);
        assert_eq!(d.stats().positions_local, 1);
        // A reference older than LOCAL_REFERENCE_MAX_AGE_S is not used.
        let late = d
            .decode(&hex("8D48520A58C3811ABC4B3353A802"), 125.0 + 61.0)
            .unwrap()
            .unwrap();
        assert_eq!(late.lat_lon_deg, None);
    }

    #[test]
    fn velocity_over_ground() {
        // The Riddle: 159 kt (159.20), track 182.88 deg, -832 ft/min, GNSS source.
        let f = parse_adsb(&hex(VELOCITY)).unwrap();
        assert_eq!(
            f.message,
            AdsbMessage::GroundVelocity {
                east_north_kt: Some((-8.0, -159.0)),
                vertical_rate_ft_min: Some(-832.0),
                vertical_rate_source: VerticalRateSource::Gnss,
            }
        );
        let u = AdsbDecoder::new()
            .decode(&hex(VELOCITY), 0.0)
            .unwrap()
            .unwrap();
        let gs_kt = u.ground_speed_m_s.unwrap() / M_S_PER_KT;
        assert!(close(gs_kt, 159.20, 0.005), "{gs_kt}");
        assert!(close(u.track_rad.unwrap().to_degrees(), 182.88, 0.005));
        assert!(close(
            u.vertical_rate_m_s.unwrap(),
            -832.0 * 0.3048 / 60.0,
            1e-12
        ));
        assert_eq!(u.icao, 0x485020);
        assert_eq!(u.on_ground, Some(false));
    }

    #[test]
    fn airspeed_velocity_gives_only_the_vertical_rate() {
        // The Riddle: heading 243.98 deg, 375 kt TAS, -2304 ft/min (barometric).
        let f = parse_adsb(&hex(AIRSPEED)).unwrap();
        let AdsbMessage::AirspeedVelocity {
            heading_deg,
            airspeed_kt,
            true_airspeed,
            vertical_rate_ft_min,
            vertical_rate_source,
        } = f.message
        else {
            panic!("{f:?}")
        };
        assert!(close(heading_deg.unwrap(), 243.984_375, 1e-9));
        assert_eq!(airspeed_kt, Some(375.0));
        assert!(true_airspeed);
        assert_eq!(vertical_rate_ft_min, Some(-2304.0));
        assert_eq!(vertical_rate_source, VerticalRateSource::Baro);
        let mut d = AdsbDecoder::new();
        let u = d.decode(&hex(AIRSPEED), 0.0).unwrap().unwrap();
        assert_eq!((u.ground_speed_m_s, u.track_rad), (None, None));
        assert!(close(
            u.vertical_rate_m_s.unwrap(),
            -2304.0 * 0.3048 / 60.0,
            1e-12
        ));
        assert_eq!(d.stats().velocity_airspeed, 1);
    }

    #[test]
    fn the_25_ft_and_gillham_altitude_codes() {
        // Q = 1: 38 000 ft is N = 1560 (the Riddle's 1100001 1 1000).
        assert_eq!(baro_altitude(0b1100_0011_1000), Altitude::Baro25Ft(38000));
        assert_eq!(baro_altitude(0), Altitude::Unavailable);
        assert_eq!(baro_altitude(0x10), Altitude::Baro25Ft(-1000));
        // Gillham: C1 C2 C4 must not be 000, 101 or 111.
        assert_eq!(gillham_ft(0b0000_0000_0001), None);
        // C4 alone (n100 = 1), everything else 0: n500 = 0, so -1200 ft; then C2 C4: -1100.
        assert_eq!(gillham_ft(0b0000_1000_0000), Some(-1200));
        assert_eq!(gillham_ft(0b0010_1000_0000), Some(-1100));
        // B4 set: n500 = 1 (odd), n100 reflected: C4 alone is now 500 - 1300 + 500 = -300.
        assert_eq!(gillham_ft(0b0000_1000_0010), Some(-300));
        // The code is a one-to-one map of the 1280 codes with valid C bits onto -1200 ft to
        // 126 700 ft in 100 ft steps.
        let mut seen = std::collections::BTreeSet::new();
        for field in 0..4096u16 {
            if field & 0x10 == 0 {
                if let Some(ft) = gillham_ft(field) {
                    assert!(seen.insert(ft), "{ft} twice");
                }
            }
        }
        assert_eq!(seen.len(), 1280);
        assert_eq!(seen.first(), Some(&-1200));
        assert_eq!(seen.last(), Some(&126_700));
        assert!(seen
            .iter()
            .zip(seen.iter().skip(1))
            .all(|(a, b)| b - a == 100));
        // X-Val: pyModeS 3.6.1's altcode_to_altitude, over all 2048 Q = 0 fields with M = 0
        // inserted (as its bds05 does), accepts the same 1280 fields, with the sum of the
        // altitudes and the sum of field * altitude below.
        let (mut sum, mut weighted) = (0i64, 0i64);
        for field in 0..4096u16 {
            if field & 0x10 == 0 {
                if let Some(ft) = gillham_ft(field) {
                    sum += i64::from(ft);
                    weighted += i64::from(field) * i64::from(ft);
                }
            }
        }
        assert_eq!((sum, weighted), (GILLHAM_SUM, GILLHAM_WEIGHTED));
    }

    const GILLHAM_SUM: i64 = 80_320_000;
    const GILLHAM_WEIGHTED: i64 = 150_529_312_000;

    #[test]
    fn nl_table_matches_the_closed_form() {
        let nz = 15.0;
        let closed = |lat: f64| {
            let a = 1.0 - (std::f64::consts::PI / (2.0 * nz)).cos();
            let b = (lat.to_radians()).cos().powi(2);
            (TAU / (1.0 - a / b).acos()).floor() as u32
        };
        for (k, &t) in NL_TRANSITIONS_DEG.iter().enumerate() {
            let nl = 59 - k as u32;
            let exact = (((1.0 - (std::f64::consts::PI / (2.0 * nz)).cos())
                / (1.0 - (TAU / f64::from(nl)).cos()))
            .sqrt())
            .acos()
            .to_degrees();
            assert!(close(t, exact, 6e-9), "NL {nl}: {t} vs {exact}");
            assert_eq!(cpr_nl(t - 1e-6), nl);
            assert_eq!(cpr_nl(t + 1e-6), nl - 1);
            assert_eq!(closed(t - 1e-6), nl);
            assert_eq!(closed(-(t + 1e-6)), nl - 1);
        }
        assert_eq!(cpr_nl(0.0), 59);
        assert_eq!(cpr_nl(87.0), 2);
        assert_eq!(cpr_nl(-87.0001), 1);
        assert_eq!(cpr_nl(f64::NAN), 1);
    }

    #[test]
    fn surface_movement_field() {
        assert_eq!(surface_movement_kt(0), None);
        assert_eq!(surface_movement_kt(1), Some(0.0));
        assert_eq!(surface_movement_kt(2), Some(0.125));
        assert_eq!(surface_movement_kt(8), Some(0.875));
        assert_eq!(surface_movement_kt(9), Some(1.0));
        assert_eq!(surface_movement_kt(13), Some(2.0));
        assert_eq!(surface_movement_kt(38), Some(14.5));
        assert_eq!(surface_movement_kt(39), Some(15.0));
        assert_eq!(surface_movement_kt(93), Some(69.0));
        assert_eq!(surface_movement_kt(94), Some(70.0));
        assert_eq!(surface_movement_kt(109), Some(100.0));
        assert_eq!(surface_movement_kt(123), Some(170.0));
        assert_eq!(surface_movement_kt(124), Some(175.0));
        assert_eq!(surface_movement_kt(125), None);
    }

    /// An extended squitter with a given ME field and a correct parity.
    fn squitter(df: u8, ca: u8, icao: u32, me: u64) -> Vec<u8> {
        let mut f = vec![(df << 3) | ca];
        f.extend(&icao.to_be_bytes()[1..]);
        f.extend(&me.to_be_bytes()[1..]);
        let crc = crc24(&f);
        f.extend(&crc.to_be_bytes()[1..]);
        f
    }

    #[test]
    fn surface_position_is_on_the_ground_and_decodes_against_a_reference() {
        // TC 6, movement 20 (5.5 kt), track status 1, track 64 (180 deg), even, CPR of the
        // surface position 43.63 N, 1.37 E (the CPR encoding with dLat = 90/60).
        let (lat, lon) = (43.63, 1.37);
        let d_lat = 90.0 / 60.0;
        let yz = ((CPR_SCALE * cpr_mod(lat, d_lat) / d_lat) + 0.5).floor() as u64 & 0x1FFFF;
        let rlat = d_lat * (yz as f64 / CPR_SCALE + (lat / d_lat).floor());
        let d_lon = 90.0 / f64::from(cpr_nl(rlat));
        let xz = ((CPR_SCALE * cpr_mod(lon, d_lon) / d_lon) + 0.5).floor() as u64 & 0x1FFFF;
        let me = (6u64 << 51) | (20 << 44) | (1 << 43) | (64 << 36) | (yz << 17) | xz;
        let frame = squitter(17, 4, 0x3981E4, me);
        let mut d = AdsbDecoder::new();
        let u = d.decode(&frame, 0.0).unwrap().unwrap();
        assert_eq!(u.on_ground, Some(true));
        assert_eq!(u.lat_lon_deg, None); // no reference yet
        assert!(close(u.ground_speed_m_s.unwrap(), 5.5 * M_S_PER_KT, 1e-12));
        assert!(close(u.track_rad.unwrap(), std::f64::consts::PI, 1e-12));
        assert_eq!(d.stats().surface_no_reference, 1);
        // Give the aircraft a recent position about 8 NM away, as an airborne fix before
        // landing would.
        d.aircraft.touch(0x3981E4).reference = Some((43.75, 1.30, 0.0));
        let u = d.decode(&frame, 1.0).unwrap().unwrap();
        let (dlat, dlon) = u.lat_lon_deg.unwrap();
        assert!(
            close(dlat, lat, 1e-4) && close(dlon, lon, 1e-4),
            "{dlat} {dlon}"
        );
        assert_eq!(d.stats().surface_positions_local, 1);
    }

    #[test]
    fn unsupported_type_codes_and_df18_control_fields() {
        let mut d = AdsbDecoder::new();
        // The capture's operational status message (TC 31).
        assert_eq!(
            d.decode(&hex("8D48520AF82300060049B898BA5F"), 0.0),
            Err(ModesError::UnsupportedTypeCode {
                icao: 0x48520A,
                type_code: 31
            })
        );
        assert_eq!(d.stats().unsupported_type_code, 1);
        // DF18 CF 0 decodes like DF17; CF 3 (coarse TIS-B) does not.
        let me = 0x202CC371C32CE0; // the KLM1023 identification
        let u = d
            .decode(&squitter(18, 0, 0xABCDEF, me), 0.0)
            .unwrap()
            .unwrap();
        assert_eq!(u.callsign.as_deref(), Some("KLM1023"));
        assert_eq!(
            d.decode(&squitter(18, 3, 0xABCDEF, me), 0.0),
            Err(ModesError::UnsupportedDf18 { cf: 3 })
        );
        // DF18 with a bad CRC is rejected too.
        let mut bad = squitter(18, 0, 0xABCDEF, me);
        bad[5] ^= 0x10;
        assert!(matches!(
            d.decode(&bad, 0.0),
            Err(ModesError::BadCrc { df: 18, .. })
        ));
        // Velocity subtype 0, callsign with an undefined character (code 0).
        assert!(matches!(
            d.decode(&squitter(17, 5, 1, 19 << 51), 0.0),
            Err(ModesError::UnsupportedVelocitySubtype { subtype: 0, .. })
        ));
        assert!(matches!(
            d.decode(&squitter(17, 5, 1, 4 << 51), 0.0),
            Err(ModesError::InvalidCallsign { code: 0, .. })
        ));
        let s = d.stats();
        assert_eq!((s.unsupported_df18, s.bad_crc, s.identification), (1, 1, 1));
        assert_eq!((s.unsupported_velocity_subtype, s.invalid_callsign), (1, 1));
    }

    #[test]
    fn aircraft_state_is_bounded() {
        let mut d = AdsbDecoder::with_max_aircraft(100);
        let pos = hex(POS_EVEN);
        let me = u64::from_be_bytes([0, pos[4], pos[5], pos[6], pos[7], pos[8], pos[9], pos[10]]);
        for icao in 0..1000u32 {
            d.decode(&squitter(17, 5, icao, me), f64::from(icao))
                .unwrap();
            assert!(d.tracked_aircraft() <= 100);
        }
        assert_eq!(d.tracked_aircraft(), 100);
        assert_eq!(d.stats().evicted, 900);
        // The most recent aircraft are the ones kept: 999 still pairs with its even frame.
        let odd = hex(POS_ODD);
        let me_odd =
            u64::from_be_bytes([0, odd[4], odd[5], odd[6], odd[7], odd[8], odd[9], odd[10]]);
        let u = d
            .decode(&squitter(17, 5, 999, me_odd), 1000.0)
            .unwrap()
            .unwrap();
        assert!(u.lat_lon_deg.is_some());
        let u = d
            .decode(&squitter(17, 5, 0, me_odd), 1000.0)
            .unwrap()
            .unwrap();
        assert!(u.lat_lon_deg.is_none());
    }

    #[test]
    fn random_frames_never_panic() {
        let mut x: u64 = 0x2545_f491_4f6c_dd1d;
        let mut next = move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        let mut d = AdsbDecoder::with_max_aircraft(64);
        for i in 0..5000 {
            let len = match next() % 4 {
                0 => (next() % 20) as usize,
                1 => 7,
                _ => 14,
            };
            let mut frame: Vec<u8> = (0..len).map(|_| next() as u8).collect();
            if len == 14 && i % 2 == 0 {
                // Make half the long frames valid extended squitters so the ME decoding and
                // the CPR state see random content too.
                frame[0] = (17 << 3) | (frame[0] & 7);
                frame[1] = 0; // few addresses, so pairs and references happen
                frame[2] = 0;
                let crc = crc24(&frame[..11]);
                frame[11..].copy_from_slice(&crc.to_be_bytes()[1..]);
            }
            let t = match next() % 8 {
                0 => f64::NAN,
                1 => -1e300,
                _ => i as f64 * 0.1,
            };
            if let Ok(Some(u)) = d.decode(&frame, t) {
                if let Some((lat, lon)) = u.lat_lon_deg {
                    assert!(
                        lat.abs() <= 90.0 && (-180.0..180.0).contains(&lon),
                        "{lat} {lon}"
                    );
                }
                if let Some(trk) = u.track_rad {
                    assert!((0.0..TAU).contains(&trk));
                }
            }
            assert!(d.tracked_aircraft() <= 64);
        }
        let s = d.stats();
        assert_eq!(s.frames, 5000);
        assert!(s.adsb > 1000 && s.bad_crc > 0 && s.wrong_length > 0);
        assert!(s.positions_global > 0 && s.positions_local > 0);
    }

    /// The capture of `data/adsb/`, read or the test fails saying why.
    fn capture() -> Vec<u8> {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../data/adsb/sample_dump1090.bin"
        );
        std::fs::read(path).unwrap_or_else(|e| {
            panic!("test data {path} is missing ({e}): it is data/adsb/sample_dump1090.bin in the repository")
        })
    }

    #[test]
    fn the_real_capture() {
        // `sample_dump1090.bin` of the `traffic` package, whose test decodes it with the
        // reference "LFBO": a receiver at Toulouse-Blagnac, 2020-02-12 about 10:07Z.
        //
        // X-Val (all numbers below): a scratch Python script unescaped the Beast frames
        // independently, computed the CRC bitwise, and decoded the DF17 frames with pyModeS
        // 3.6.1 (`pyModeS.decode`, `airborne_position_pair`): 239 frames; DF0 44, DF4 39,
        // DF5 12, DF11 90, DF16 1, DF17 23, DF20 16, DF21 14; a zero CRC residual for 41
        // frames (all 23 DF17 and 18 DF11); the DF17 frames are all from 48520A ("TRA89M",
        // FL380, 395 kt, track 353.8 deg): TC 4 x1, TC 11 x4, TC 19 x8, TC 28 x2, TC 29 x4,
        // TC 31 x4; the TC 11 frames are even, odd, odd, even, each within 10 s of the last
        // one of the other parity, so the last three decode globally.
        let bytes = capture();
        let mut framer = BeastFramer::new();
        framer.push(&bytes);
        let frames: Vec<_> = std::iter::from_fn(|| framer.next_frame()).collect();
        assert_eq!(frames.len(), 239);
        assert_eq!(framer.stats().bytes_discarded, 0);

        let good_crc = frames
            .iter()
            .filter(|f| crc24_residual(f.data()) == 0)
            .count();
        assert_eq!(good_crc, 41);
        // The address/parity replies carry the address of one of the two aircraft around in
        // their residual, but one (a reply with an error, or a third aircraft).
        let ap: Vec<u32> = frames
            .iter()
            .filter(|f| matches!(downlink_format(f.data()), 0 | 4 | 5 | 16 | 20 | 21))
            .map(|f| crc24_residual(f.data()))
            .collect();
        assert_eq!(ap.len(), 126);
        assert_eq!(ap.iter().filter(|&&a| a == 0x48520A).count(), 62);
        assert_eq!(ap.iter().filter(|&&a| a == 0x3981E4).count(), 63);

        let mut d = AdsbDecoder::new();
        let mut positions = Vec::new();
        let mut callsigns = Vec::new();
        let mut errors = 0;
        for f in &frames {
            match d.decode(f.data(), f.timestamp_s()) {
                Ok(Some(u)) => {
                    assert_eq!(u.icao, 0x48520A);
                    if let Some(p) = u.lat_lon_deg {
                        positions.push(p);
                        assert!(close(u.altitude_m.unwrap(), 38000.0 * 0.3048, 1e-9));
                    }
                    if let Some(gs) = u.ground_speed_m_s {
                        assert!(close(gs / M_S_PER_KT, 395.0, 1.0));
                        let trk = u.track_rad.unwrap().to_degrees();
                        assert!(close(trk, 353.756, 1e-3), "{trk}");
                    }
                    callsigns.extend(u.callsign);
                }
                Ok(None) => {}
                Err(ModesError::UnsupportedTypeCode { .. }) => errors += 1,
                Err(e) => panic!("{e}"),
            }
        }
        let s = *d.stats();
        let mut by_df = [0u64; 32];
        for (df, n) in [
            (0, 44),
            (4, 39),
            (5, 12),
            (11, 90),
            (16, 1),
            (17, 23),
            (20, 16),
            (21, 14),
        ] {
            by_df[df] = n;
        }
        assert_eq!(s.by_df, by_df);
        assert_eq!(s.frames, 239);
        assert_eq!(s.not_adsb, 216);
        assert_eq!(s.adsb, 23);
        assert_eq!((s.bad_crc, s.wrong_length), (0, 0));
        assert_eq!(s.identification, 1);
        assert_eq!(callsigns, ["TRA89M"]);
        assert_eq!(s.airborne_position, 4);
        assert_eq!(
            (s.positions_global, s.positions_local, s.cpr_undecoded),
            (3, 0, 1)
        );
        assert_eq!(s.velocity_ground, 8);
        assert_eq!(s.unsupported_type_code, 10);
        assert_eq!(errors, 10);

        // West of Toulouse-Blagnac (43.63 N, 1.37 E), FL380: pyModeS gives the same three.
        let expected = [
            (43.644_213, 1.231_515),
            (43.646_028, 1.231_253),
            (43.656_647, 1.229_638),
        ];
        assert_eq!(positions.len(), 3);
        for ((lat, lon), (elat, elon)) in positions.iter().zip(expected) {
            assert!(
                close(*lat, elat, 1e-6) && close(*lon, elon, 1e-6),
                "{lat} {lon}"
            );
            assert!((43.0..44.3).contains(lat) && (0.7..2.0).contains(lon));
        }
    }
}

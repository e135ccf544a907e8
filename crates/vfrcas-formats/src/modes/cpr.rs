//! Compact Position Reporting (CPR): the number of longitude zones NL(lat) and the global
//! (even/odd pair) and local (one frame and a reference) position decodings.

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
pub(super) const CPR_SCALE: f64 = 131_072.0;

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
pub(super) fn cpr_mod(x: f64, y: f64) -> f64 {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::modes::tests::{close, hex, POS_EVEN, POS_ODD};
    use crate::modes::{parse_adsb, AdsbDecoder, AdsbMessage};
    use std::f64::consts::TAU;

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
}

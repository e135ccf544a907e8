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
//! and 23-31, DF18 TIS-B coarse and management formats) is counted and ignored. DF18 frames
//! with a non-ICAO address (CF 1, CF 5, CF 2 / 6 with the IMF bit) are decoded under the
//! address flagged [`crate::feed::NON_ICAO`], as SBS-1 writes `~`.

mod altitude;
mod cpr;
mod crc;
mod decoder;
mod message;

pub use altitude::{baro_altitude, gillham_ft, gnss_altitude, Altitude};
pub use cpr::{cpr_global_airborne, cpr_local, cpr_nl, Cpr};
pub use crc::{crc24, crc24_residual, CRC24_GENERATOR};
pub use decoder::{
    AdsbDecoder, ModesStats, CPR_PAIR_MAX_S, DEFAULT_MAX_AIRCRAFT, LOCAL_REFERENCE_MAX_AGE_S,
};
pub use message::{
    downlink_format, parse_adsb, surface_movement_kt, AdsbFrame, AdsbMessage, VerticalRateSource,
    LONG_FRAME_LEN, SHORT_FRAME_LEN,
};

use thiserror::Error;

/// Metres per foot (exact, by definition).
const M_PER_FT: f64 = 0.3048;
/// Metres per second per knot (1852 m per nautical mile, exact).
const M_S_PER_KT: f64 = 1852.0 / 3600.0;
/// Metres per second per foot per minute.
const M_S_PER_FT_MIN: f64 = M_PER_FT / 60.0;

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
    /// A DF18 control field whose ME formats are not the DF17 ones (CF 3 coarse TIS-B, 4
    /// management, 7 reserved).
    #[error("DF18 with control field CF={cf}: only CF 0, 1 (ADS-B), 2, 5 (fine TIS-B) and 6 (ADS-R) are decoded")]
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::beast::BeastFramer;

    pub(super) fn hex(s: &str) -> Vec<u8> {
        (0..s.len())
            .step_by(2)
            .map(|i| u8::from_str_radix(&s[i..i + 2], 16).unwrap())
            .collect()
    }

    pub(super) fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    // The 1090 MHz Riddle's examples (X-Val: mode-s.org and pyModeS 3.6.1's `decode`, run in a
    // scratch environment, give the same values).
    pub(super) const IDENT: &str = "8D4840D6202CC371C32CE0576098";
    pub(super) const POS_EVEN: &str = "8D40621D58C382D690C8AC2863A7";
    pub(super) const POS_ODD: &str = "8D40621D58C386435CC412692AD6";
    pub(super) const VELOCITY: &str = "8D485020994409940838175B284F";
    pub(super) const AIRSPEED: &str = "8DA05F219B06B6AF189400CBC33F";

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

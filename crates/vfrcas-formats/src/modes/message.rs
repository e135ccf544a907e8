//! Mode S frames and the ME field of an extended squitter: the frame length and downlink format
//! checks, and the decoding of one DF17/DF18 frame into an [`AdsbFrame`].

use super::altitude::{baro_altitude, gnss_altitude, Altitude};
use super::cpr::Cpr;
use super::crc::crc24_residual;
use super::ModesError;

/// Bytes of a Mode S short frame (56 bits): DF 0-15.
pub const SHORT_FRAME_LEN: usize = 7;
/// Bytes of a Mode S long frame (112 bits): DF 16-31.
pub const LONG_FRAME_LEN: usize = 14;

/// The downlink format, the first 5 bits of a frame (0 for an empty one). DF 24-31 all mean
/// Comm-D (only the first two bits, 11, are the format there).
pub fn downlink_format(frame: &[u8]) -> u8 {
    frame.first().map_or(0, |b| b >> 3)
}

/// The downlink format of a frame whose length fits it.
pub(super) fn checked_df(frame: &[u8]) -> Result<u8, ModesError> {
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
    /// [`Update`](crate::feed::Update).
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
    /// The 24-bit address (frame bits 9-32), as sent.
    pub icao: u32,
    /// The address is not an ICAO aircraft address: DF18 with CF 1 (ADS-B with an anonymous,
    /// ground vehicle or obstruction address), CF 5 (fine TIS-B with a non-ICAO address), or
    /// CF 2 / 6 (fine TIS-B, ADS-R) with the IMF bit set. See [`AdsbFrame::address`].
    pub non_icao: bool,
    /// Type code, ME bits 1-5.
    pub type_code: u8,
    /// The decoded ME field.
    pub message: AdsbMessage,
}

impl AdsbFrame {
    /// The address as a track key ([`crate::feed::Update::icao`]): the 24-bit address, with
    /// [`crate::feed::NON_ICAO`] set for a non-ICAO one, as the SBS-1 feed's `~` does, so a
    /// TIS-B track file number never shares a track with the aircraft whose ICAO address has
    /// the same digits.
    pub fn address(&self) -> u32 {
        if self.non_icao {
            self.icao | crate::feed::NON_ICAO
        } else {
            self.icao
        }
    }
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
/// parity PI (89-112). DF18 is decoded, with the DF17 ME layouts, for the control fields of
/// DO-260B §2.2.3.2.1.2 (Table 2-11 there; the same list in readsb's `mode_s.c`,
/// `decodeExtendedSquitter`, commit 0c87e59):
///
/// | CF | what | address |
/// |---|---|---|
/// | 0 | ADS-B from a non-transponder device | ICAO |
/// | 1 | ADS-B from a non-transponder device, other address | non-ICAO (anonymous, ground vehicle, obstruction) |
/// | 2 | fine TIS-B | ICAO if IMF = 0, else non-ICAO (Mode A code and track file number) |
/// | 5 | fine TIS-B, other address | non-ICAO |
/// | 6 | ADS-R (rebroadcast from another link) | ICAO if IMF = 0, else non-ICAO |
///
/// CF 3 (coarse TIS-B), 4 (TIS-B / ADS-R management) and 7 (reserved) are refused. The IMF
/// bit is where the DF17 format has another flag: ME bit 8 in an airborne position (SAF /
/// NIC-B in DF17), 21 in a surface position (T), 9 in an airborne velocity (intent change).
/// An identification has none: its address is taken as the CF says with IMF = 0, as readsb
/// does.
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
    if df == 18 && !matches!(cf, 0 | 1 | 2 | 5 | 6) {
        return Err(ModesError::UnsupportedDf18 { cf });
    }
    let icao = u32::from_be_bytes([0, frame[1], frame[2], frame[3]]);
    let me = frame[4..11]
        .iter()
        .fold(0u64, |acc, &b| (acc << 8) | u64::from(b));
    let type_code = bits(me, 1, 5) as u8;
    let imf_bit = match type_code {
        5..=8 => Some(21),
        9..=18 | 20..=22 => Some(8),
        19 => Some(9),
        _ => None,
    };
    let non_icao = df == 18
        && match cf {
            1 | 5 => true,
            2 | 6 => imf_bit.is_some_and(|b| bits(me, b, b) == 1),
            _ => false,
        };
    let message = match type_code {
        1..=4 => identification(icao, me)?,
        5..=8 => surface_position(me),
        9..=18 => AdsbMessage::AirbornePosition {
            altitude: baro_altitude(bits(me, 9, 20) as u16),
            cpr: cpr_fields(me),
        },
        19 => velocity(icao, me)?,
        20..=22 => AdsbMessage::AirbornePosition {
            altitude: gnss_altitude(bits(me, 9, 20) as u16),
            cpr: cpr_fields(me),
        },
        _ => return Err(ModesError::UnsupportedTypeCode { icao, type_code }),
    };
    Ok(AdsbFrame {
        df,
        icao,
        non_icao,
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::modes::tests::{close, hex, AIRSPEED, IDENT, POS_EVEN, POS_ODD, VELOCITY};
    use crate::modes::{AdsbDecoder, M_S_PER_KT};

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
}

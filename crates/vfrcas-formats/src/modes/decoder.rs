//! The stateful ADS-B decoder: the CPR state of each aircraft and the position policy, from
//! Mode S frames to [`Update`]s.

use super::altitude::Altitude;
use super::cpr::{cpr_global_airborne, cpr_local, Cpr};
use super::message::{checked_df, parse_adsb, AdsbMessage};
use super::{ModesError, M_S_PER_FT_MIN, M_S_PER_KT};
use crate::feed::Update;
use std::collections::{BTreeMap, HashMap};
use std::f64::consts::TAU;
use vfrcas_core::class::AircraftClass;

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
    /// DF18 frames with a control field that is not decoded (CF 3, 4, 7).
    pub unsupported_df18: u64,
    /// DF18 frames decoded with a non-ICAO address (CF 1, CF 5, CF 2 or 6 with the IMF bit
    /// set): filed under the address with [`crate::feed::NON_ICAO`] set.
    pub non_icao: u64,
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
        self.stats.non_icao += u64::from(frame.non_icao);
        // The CPR state is kept under the same key, so a TIS-B track file's frames never pair
        // with an aircraft's.
        let address = frame.address();
        let mut update = Update {
            icao: address,
            ..Update::default()
        };
        match frame.message {
            AdsbMessage::Identification { category, callsign } => {
                self.stats.identification += 1;
                // the emitter category: its set is told by the type code (DO-260B)
                update.class = AircraftClass::from_identification(frame.type_code, category);
                update.category = update.class.and_then(AircraftClass::category);
                if callsign.is_empty() && update.class.is_none() {
                    return Ok(None);
                }
                update.callsign = (!callsign.is_empty()).then_some(callsign);
            }
            AdsbMessage::AirbornePosition { altitude, cpr } => {
                self.stats.airborne_position += 1;
                match altitude {
                    Altitude::BaroGillhamFt(_) => self.stats.altitude_gillham += 1,
                    Altitude::Invalid => self.stats.altitude_invalid += 1,
                    Altitude::Unavailable => self.stats.altitude_unavailable += 1,
                    Altitude::Baro25Ft(_) | Altitude::GnssFt(_) => {}
                }
                update.altitude_m = altitude.metres();
                update.altitude_is_geometric = matches!(altitude, Altitude::GnssFt(_));
                update.lat_lon_deg = self.airborne_position(address, cpr, t_s);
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
                update.lat_lon_deg = self.surface_position(address, cpr, t_s);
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
    use crate::modes::cpr::{cpr_mod, cpr_nl, CPR_SCALE};
    use crate::modes::crc::{crc24, crc24_residual};
    use crate::modes::message::downlink_format;
    use crate::modes::tests::{close, hex, IDENT, POS_EVEN, POS_ODD, VELOCITY};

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

    /// Identification frames of 4840D6 with the call sign TEST1234 and each set's categories,
    /// made with pyModeS's CRC and read back by pyModeS 3.6.1 and rs1090 0.7.0 (their
    /// `wake_vortex` in the comments): the class and the category for the rules of the air.
    #[test]
    fn identification_gives_the_emitter_class() {
        use vfrcas_core::traffic::Category;
        let cases = [
            ("8D4840D6235054D4C72CF47E4C22", Some(AircraftClass::Large)), // Medium 2 / <136,000kg
            ("8D4840D6215054D4C72CF4394DC5", Some(AircraftClass::Light)), // Light / <7000kg
            (
                "8D4840D6275054D4C72CF4F04FEC",
                Some(AircraftClass::Rotorcraft),
            ),
            ("8D4840D6195054D4C72CF4928B35", Some(AircraftClass::Glider)), // Glider / sailplane
            (
                "8D4840D61A5054D4C72CF409F025",
                Some(AircraftClass::LighterThanAir),
            ),
            ("8D4840D61E5054D4C72CF487F3EB", Some(AircraftClass::Uav)),
            (
                "8D4840D6115054D4C72CF47178A0",
                Some(AircraftClass::SurfaceEmergency),
            ),
            ("8D4840D6205054D4C72CF4E53732", None), // No category information / n/a
            ("8D4840D60B5054D4C72CF4ED99F1", None), // set D: reserved
        ];
        for (frame, want) in cases {
            let u = AdsbDecoder::new()
                .decode(&hex(frame), 0.0)
                .unwrap()
                .unwrap();
            assert_eq!(u.callsign.as_deref(), Some("TEST1234"), "{frame}");
            assert_eq!(u.class, want, "{frame}");
            assert_eq!(
                u.category,
                want.and_then(AircraftClass::category),
                "{frame}"
            );
        }
        let glider = AdsbDecoder::new()
            .decode(&hex("8D4840D6195054D4C72CF4928B35"), 0.0)
            .unwrap()
            .unwrap();
        assert_eq!(glider.category, Some(Category::Glider));
        // the capture's KLM1023 (category 0) carries no class
        let klm = AdsbDecoder::new()
            .decode(&hex(IDENT), 0.0)
            .unwrap()
            .unwrap();
        assert_eq!((klm.class, klm.category), (None, None));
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
}

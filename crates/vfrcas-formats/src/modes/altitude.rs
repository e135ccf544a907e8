//! The altitude field of an airborne position message: the 25 ft code (Q = 1) and the Gillham
//! 100 ft code of Mode C (Q = 0).

use super::M_PER_FT;

/// The 12-bit altitude field of an airborne position message (ME bits 9-20).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Altitude {
    /// Barometric (pressure) altitude, feet, from the 25 ft code (Q = 1).
    Baro25Ft(i32),
    /// Barometric altitude, feet, from the 100 ft Gillham code (Q = 0).
    BaroGillhamFt(i32),
    /// GNSS height above the ellipsoid (HAE), feet (TC 20-22): the same 12-bit code as the
    /// barometric altitude, 25 ft (Q = 1) or 100 ft Gillham (Q = 0) steps, see
    /// [`gnss_altitude`].
    GnssFt(i32),
    /// The field is all zeros: no altitude.
    Unavailable,
    /// A Gillham code that no altitude has.
    Invalid,
}

impl Altitude {
    /// The altitude in metres, if there is one.
    pub fn metres(self) -> Option<f64> {
        match self {
            Self::Baro25Ft(ft) | Self::BaroGillhamFt(ft) | Self::GnssFt(ft) => {
                Some(f64::from(ft) * M_PER_FT)
            }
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

/// Decodes the 12-bit altitude field of an airborne position with GNSS height (TC 20-22, ME
/// bits 9-20) as a height above the ellipsoid in feet.
///
/// The decoders disagree here. pyModeS 3.6.1 (`pyModeS/decoder/bds/bds05.py`) and The
/// 1090 MHz Riddle read the field as a plain binary number of metres (`int(ac * 3.28084)`
/// ft). readsb (`mode_s.c`, `decodeESAirbornePosition`, commit 0c87e59: the same
/// `decodeAC12Field` for TC 9-18 and 20-22, into `geom_alt`), dump1090-fa (from which
/// readsb's decoder comes) and rs1090 (`crates/rs1090/src/decode/bds/bds05.rs`,
/// `decode_ac12` with `Source::Gnss`, commit 4615787) read it with the barometric
/// altitude's code, in feet. The standard was not at hand here (DO-260B is not public); what
/// is on record of its text is The 1090 MHz Riddle's discussion #71, whose author, reading
/// DO-260, found the encoding of barometric altitude and of GNSS height defined in one
/// paragraph that does not tell the two apart, and nothing about metres; no reply there
/// cites a metric encoding. So the feet reading is followed: the standard's text as quoted
/// and the reading of the decoders that feed most receivers (readsb, dump1090-fa, rs1090 /
/// jet1090). If an edition of DO-260 is found that says metres, this is the one function to
/// change.
pub fn gnss_altitude(field: u16) -> Altitude {
    match baro_altitude(field) {
        Altitude::Baro25Ft(ft) | Altitude::BaroGillhamFt(ft) => Altitude::GnssFt(ft),
        other => other,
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

#[cfg(test)]
mod tests {
    use super::*;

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
}

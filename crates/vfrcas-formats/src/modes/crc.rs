//! The CRC-24 of Mode S frames (the parity check of Annex 10 Vol IV 3.1.2.3.3).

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::modes::tests::{hex, AIRSPEED, IDENT, POS_EVEN, POS_ODD, VELOCITY};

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
}

//! MAVLink v2 message signing (<https://mavlink.io/en/guide/message_signing.html>).
//!
//! A signed frame has the `MAVLINK_IFLAG_SIGNED` (0x01) incompat flag set and 13 bytes after
//! its checksum: the link id (1 byte), a 48-bit little-endian timestamp in units of 10 µs
//! since 2015-01-01 00:00:00 UTC, and the first 6 bytes of
//! SHA-256(secret key ‖ header (from the start byte) ‖ payload ‖ CRC ‖ link id ‖ timestamp).
//! This is how pymavlink 2.4.50 signs (`MAVLink_message.sign_packet`: `h.update(secret_key);
//! h.update(msgbuf)` with `msgbuf` from the 0xFD start byte through the timestamp) and checks
//! (`MAVLink.check_signature`: `h.update(msgbuf[:-6])`), which the integration test runs.

use super::sha256::sha256;
use super::{crc_accumulate, STX_V2};
use std::fmt;
use std::str::FromStr;

/// `MAVLINK_IFLAG_SIGNED`: the incompat flag of a signed v2 frame.
pub const IFLAG_SIGNED: u8 = 0x01;
/// The signature block's length: link id, 6-byte timestamp, 6-byte signature.
pub const SIGNATURE_LEN: usize = 13;
/// The signing epoch, 2015-01-01 00:00:00 UTC, in seconds of the Unix epoch (pymavlink's
/// `epoch_offset = 1420070400`).
pub const SIGNING_EPOCH_UNIX_S: u64 = 1_420_070_400;
/// The largest timestamp that fits in 48 bits.
pub const MAX_TIMESTAMP: u64 = (1 << 48) - 1;

/// A 32-byte MAVLink signing secret.
///
/// Its forms ([`SigningKey::from_str`]):
/// - 64 hexadecimal digits: the 32 bytes themselves, the form pymavlink's
///   `mavutil.mavfile.setup_signing(secret_key, ...)` takes (it stores the 32 bytes as
///   `mav.signing.secret_key`) and SETUP_SIGNING (id 256) carries;
/// - `passphrase:TEXT`: SHA-256 of the UTF-8 bytes of TEXT. This is MAVProxy's
///   `signing setup PASSPHRASE` / `signing key PASSPHRASE`: its `passphrase_to_key` is
///   `hashlib.new('sha256'); h.update(passphrase); return h.digest()`, and that digest is passed
///   to `setup_signing` (checked in ArduPilot/MAVProxy `MAVProxy/modules/mavproxy_signing.py`,
///   commit f251501cc6735469828ca955062141ddbba47d78).
///
/// Its `Debug` does not show the secret.
#[derive(Clone, PartialEq, Eq)]
pub struct SigningKey(pub [u8; 32]);

impl fmt::Debug for SigningKey {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("SigningKey(..)")
    }
}

impl SigningKey {
    /// The key from its 32 bytes.
    pub fn from_bytes(bytes: [u8; 32]) -> Self {
        Self(bytes)
    }

    /// The 32 bytes.
    pub fn as_bytes(&self) -> &[u8; 32] {
        &self.0
    }

    /// The key from 64 hexadecimal digits (either case; surrounding blanks ignored).
    pub fn from_hex(s: &str) -> Result<Self, String> {
        let s = s.trim();
        if s.len() != 64 || !s.bytes().all(|b| b.is_ascii_hexdigit()) {
            return Err(format!(
                "a MAVLink signing key in hex is 64 hexadecimal digits, not {:?} ({} characters)",
                abbreviate(s),
                s.chars().count()
            ));
        }
        let mut k = [0u8; 32];
        for (i, b) in k.iter_mut().enumerate() {
            // Every byte is an ASCII hex digit, so the slice is on character boundaries.
            *b = u8::from_str_radix(&s[2 * i..2 * i + 2], 16)
                .map_err(|e| format!("signing key digits {}-{}: {e}", 2 * i, 2 * i + 1))?;
        }
        Ok(Self(k))
    }

    /// MAVProxy's key for `signing setup PASSPHRASE`: SHA-256 of the passphrase's UTF-8 bytes.
    pub fn from_passphrase(passphrase: &str) -> Self {
        Self(sha256(&[passphrase.as_bytes()]))
    }

    /// The key as 64 lowercase hexadecimal digits.
    pub fn to_hex(&self) -> String {
        self.0.iter().map(|b| format!("{b:02x}")).collect()
    }
}

fn abbreviate(s: &str) -> String {
    // Do not echo a whole (possibly mistyped) secret into logs.
    let head: String = s.chars().take(4).collect();
    if s.chars().count() > 4 {
        format!("{head}…")
    } else {
        head
    }
}

impl FromStr for SigningKey {
    type Err = String;

    /// 64 hexadecimal digits, or `passphrase:TEXT` (MAVProxy's passphrase form).
    fn from_str(s: &str) -> Result<Self, String> {
        if let Some(p) = s.strip_prefix("passphrase:") {
            if p.is_empty() {
                return Err("the MAVLink signing passphrase after \"passphrase:\" is empty".into());
            }
            return Ok(Self::from_passphrase(p));
        }
        Self::from_hex(s).map_err(|e| format!("{e}; or write passphrase:TEXT for MAVProxy's form"))
    }
}

/// What a signed frame's signature block said.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Signature {
    /// The link id.
    pub link_id: u8,
    /// The timestamp, units of 10 µs since 2015-01-01 00:00:00 UTC.
    pub timestamp_10us: u64,
    /// Whether the parser checked it against its key (false when the parser has no key: the
    /// signature is then skipped, not checked).
    pub verified: bool,
}

/// The 6-byte signature of `signed_part`: a signed frame from its start byte through the
/// timestamp (everything but the last 6 bytes).
pub fn signature_of(key: &SigningKey, signed_part: &[u8]) -> [u8; 6] {
    let d = sha256(&[&key.0, signed_part]);
    [d[0], d[1], d[2], d[3], d[4], d[5]]
}

/// The current time as a signing timestamp (10 µs units since 2015-01-01 00:00:00 UTC), from
/// the system clock; 0 if the clock is before 2015.
pub fn signing_timestamp_now() -> u64 {
    let since_unix = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap_or_default();
    let us = since_unix
        .as_micros()
        .saturating_sub(u128::from(SIGNING_EPOCH_UNIX_S) * 1_000_000);
    u64::try_from(us / 10)
        .unwrap_or(MAX_TIMESTAMP)
        .min(MAX_TIMESTAMP)
}

/// Signs outgoing v2 frames with one key and link id, keeping its timestamps strictly
/// increasing (the spec requires it per link: a receiver drops a timestamp not newer than the
/// last one it accepted from the same system, component and link).
#[derive(Clone, Debug)]
pub struct Signer {
    key: SigningKey,
    /// The link id written into every signature.
    pub link_id: u8,
    last: Option<u64>,
}

impl Signer {
    /// A signer with `key` for link `link_id`.
    pub fn new(key: SigningKey, link_id: u8) -> Self {
        Self {
            key,
            link_id,
            last: None,
        }
    }

    /// The last timestamp used, if any.
    pub fn last_timestamp(&self) -> Option<u64> {
        self.last
    }

    /// Signs an unsigned v2 frame (as [`super::Encoder`] writes it): sets the signed incompat
    /// flag, recomputes the CRC (the flag is in the checksummed header), appends the link id,
    /// the timestamp and the signature. `timestamp_10us` (e.g. [`signing_timestamp_now`]) is
    /// used if it is greater than the last one this signer used, else last + 1.
    ///
    /// Something that is not one whole unsigned v2 frame is returned unchanged (and a
    /// receiver with the key will refuse it as unsigned); [`Signer::try_sign`] says why.
    pub fn sign(&mut self, unsigned_v2_frame: &[u8], timestamp_10us: u64) -> Vec<u8> {
        self.try_sign(unsigned_v2_frame, timestamp_10us)
            .unwrap_or_else(|_| unsigned_v2_frame.to_vec())
    }

    /// [`Signer::sign`], or why the input is not one whole unsigned v2 frame.
    pub fn try_sign(
        &mut self,
        unsigned_v2_frame: &[u8],
        timestamp_10us: u64,
    ) -> Result<Vec<u8>, String> {
        let f = unsigned_v2_frame;
        if f.len() < 12 || f[0] != STX_V2 {
            return Err(format!(
                "not a MAVLink v2 frame ({} bytes, start byte {:#04x?})",
                f.len(),
                f.first()
            ));
        }
        if f[2] & IFLAG_SIGNED != 0 {
            return Err("the frame is already signed".into());
        }
        let end = 10 + f[1] as usize;
        if f.len() != end + 2 {
            return Err(format!(
                "a v2 frame with a {}-byte payload is {} bytes, not {}",
                f[1],
                end + 2,
                f.len()
            ));
        }
        let mut out = Vec::with_capacity(f.len() + SIGNATURE_LEN);
        out.extend_from_slice(f);
        out[2] |= IFLAG_SIGNED;
        // The CRC is linear: flipping bits of the checksummed bytes (1..end, then the CRC
        // extra) changes it by the CRC, from zero, of the flipped bits alone. So the new CRC
        // follows from the old one without the message's CRC extra, for any message id.
        let mut diff = vec![0u8; end]; // bytes 1..end, then the CRC extra
        diff[1] = IFLAG_SIGNED; // byte 2 of the frame is byte 1 of the checksummed bytes
        let old = u16::from_le_bytes([f[end], f[end + 1]]);
        let crc = old ^ crc_accumulate(0, &diff);
        out[end..end + 2].copy_from_slice(&crc.to_le_bytes());
        let ts = match self.last {
            Some(last) if timestamp_10us <= last => last + 1,
            _ => timestamp_10us,
        }
        .min(MAX_TIMESTAMP);
        self.last = Some(ts);
        out.push(self.link_id);
        out.extend_from_slice(&ts.to_le_bytes()[..6]);
        let sig = signature_of(&self.key, &out);
        out.extend_from_slice(&sig);
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn key_forms() {
        let hex = "000102030405060708090a0b0c0d0e0f101112131415161718191A1B1C1D1E1F";
        let k: SigningKey = hex.parse().unwrap();
        assert_eq!(k.0[31], 0x1f);
        assert_eq!(k.to_hex(), hex.to_lowercase());
        // SHA-256("abc") is the FIPS 180-4 example digest.
        let p: SigningKey = "passphrase:abc".parse().unwrap();
        assert_eq!(
            p.to_hex(),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
        for bad in [
            "",
            "abc",
            &hex[1..],
            &format!("{}g", &hex[1..]),
            "passphrase:",
        ] {
            let e = bad.parse::<SigningKey>().unwrap_err();
            assert!(e.contains("64 hexadecimal") || e.contains("empty"), "{e}");
        }
        assert_eq!(format!("{k:?}"), "SigningKey(..)");
    }

    #[test]
    fn timestamps_strictly_increase() {
        let mut s = Signer::new(SigningKey([7; 32]), 3);
        let f = super::super::Encoder::new(1, 1).heartbeat();
        let a = s.sign(&f, 1000);
        let b = s.sign(&f, 1000);
        let c = s.sign(&f, 5);
        let ts = |x: &[u8]| {
            let n = x.len();
            let mut t = [0u8; 8];
            t[..6].copy_from_slice(&x[n - 12..n - 6]);
            u64::from_le_bytes(t)
        };
        assert_eq!((ts(&a), ts(&b), ts(&c)), (1000, 1001, 1002));
        assert_eq!(a[a.len() - 13], 3);
        assert!(s.try_sign(&a, 0).is_err());
        assert!(s.try_sign(&f[..5], 0).is_err());
        assert_eq!(s.sign(&[0xfd], 0), vec![0xfd]);
    }

    #[test]
    fn now_is_after_2024() {
        // 2024-01-01 is 283,996,800 s after the signing epoch.
        assert!(signing_timestamp_now() > 283_996_800 * 100_000);
    }
}

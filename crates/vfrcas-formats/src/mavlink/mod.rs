//! A small MAVLink codec for the messages vfrcas speaks (common dialect).
//!
//! Read: HEARTBEAT (with base mode, custom mode and system status), GPS_RAW_INT, ATTITUDE,
//! GLOBAL_POSITION_INT (the ownship), VFR_HUD, COMMAND_INT, COMMAND_LONG, COMMAND_ACK,
//! SET_POSITION_TARGET_GLOBAL_INT, ADSB_VEHICLE (traffic), COLLISION and STATUSTEXT; other
//! message ids are framed and counted, not decoded.
//!
//! Written ([`Encoder`]): HEARTBEAT (of an onboard controller, or of an autopilot),
//! STATUSTEXT (advisories for a pilot), COLLISION (the threat, for ground stations),
//! SET_POSITION_TARGET_GLOBAL_INT (guidance for an autopilot in guided mode), COMMAND_ACK,
//! and, for tests and simulators that play an autopilot or a receiver, GLOBAL_POSITION_INT,
//! GPS_RAW_INT, ATTITUDE, VFR_HUD, COMMAND_INT, COMMAND_LONG and ADSB_VEHICLE.
//!
//! Wire versions (<https://mavlink.io/en/guide/serialization.html>): both are read, v1
//! (STX 0xFE) and v2 (STX 0xFD), and each [`Frame`] says which it came in. v2 payloads may be
//! zero-truncated (restored here) or longer than the message this codec knows (extension
//! fields of a newer dialect: the known fields are decoded, the tail ignored; the CRC covers
//! the whole received payload). A v1 payload must be the message's MAVLink 1 length (no
//! extensions) or its full known length. A v2 frame with an incompat flag other than
//! `MAVLINK_IFLAG_SIGNED` is dropped (the spec: a library must not handle a frame whose
//! incompat flags it does not understand); compat flags are ignored. v2 is written;
//! [`to_v1`] rewrites an unsigned v2 frame as v1 for a peer that speaks only v1.
//!
//! Signing ([`sign`], <https://mavlink.io/en/guide/message_signing.html>): without a key the
//! parser accepts signed frames and skips their signatures. With one
//! ([`Parser::with_signing`]) it checks them, refuses unsigned frames other than
//! RADIO_STATUS, and drops a timestamp not newer than the last one accepted from the same
//! system, component and link id. [`Signer`] signs outgoing v2 frames. SHA-256 is written out
//! in [`sha256`].
//!
//! Hand-written rather than the `mavlink` crate: a dozen messages do not earn a generated
//! dialect of some 300 messages in the cold build, and a parser this size is easy to fuzz.
//! Field layouts and CRC extras are those of the common dialect, checked against pymavlink by
//! `tests/mavlink_pymavlink.rs` (and by the integration test that drives `vfrcas serve`).

mod decode;
mod encode;
mod messages;
pub mod sha256;
pub mod sign;

pub use decode::{emitter_category, flags};
use decode::{i32_at, u16_at};
pub use encode::*;
pub use messages::*;

pub use sign::{signing_timestamp_now, Signature, Signer, SigningKey, IFLAG_SIGNED, SIGNATURE_LEN};

use crate::feed::Update;
use std::collections::HashMap;
use vfrcas_core::traffic::Category;

/// MAVLink v1 start byte.
pub const STX_V1: u8 = 0xFE;
/// MAVLink v2 start byte.
pub const STX_V2: u8 = 0xFD;
const MAX_FRAME: usize = 12 + 255 + 13;

/// HEARTBEAT message id.
pub const HEARTBEAT: u32 = 0;
/// GPS_RAW_INT message id.
pub const GPS_RAW_INT: u32 = 24;
/// ATTITUDE message id.
pub const ATTITUDE: u32 = 30;
/// GLOBAL_POSITION_INT message id.
pub const GLOBAL_POSITION_INT: u32 = 33;
/// VFR_HUD message id.
pub const VFR_HUD: u32 = 74;
/// COMMAND_INT message id.
pub const COMMAND_INT: u32 = 75;
/// COMMAND_LONG message id.
pub const COMMAND_LONG: u32 = 76;
/// COMMAND_ACK message id.
pub const COMMAND_ACK: u32 = 77;
/// SET_POSITION_TARGET_GLOBAL_INT message id.
pub const SET_POSITION_TARGET_GLOBAL_INT: u32 = 86;
/// RADIO_STATUS message id (not decoded; the one message a signing parser takes unsigned).
pub const RADIO_STATUS: u32 = 109;
/// ADSB_VEHICLE message id.
pub const ADSB_VEHICLE: u32 = 246;
/// STATUSTEXT message id.
pub const STATUSTEXT: u32 = 253;
/// COLLISION message id.
pub const COLLISION: u32 = 247;

/// Every message id this codec has a [`MessageSpec`] for: those it decodes, and RADIO_STATUS
/// (for tests that check them all against a reference).
pub const KNOWN_MESSAGES: [u32; 13] = [
    HEARTBEAT,
    GPS_RAW_INT,
    ATTITUDE,
    GLOBAL_POSITION_INT,
    VFR_HUD,
    COMMAND_INT,
    COMMAND_LONG,
    COMMAND_ACK,
    SET_POSITION_TARGET_GLOBAL_INT,
    ADSB_VEHICLE,
    STATUSTEXT,
    COLLISION,
    // Listed for its CRC extra only; it is not decoded.
    RADIO_STATUS,
];

/// What the codec knows of a message: its CRC extra, its MAVLink 1 payload length (without
/// extension fields) and the payload length of the fields this codec knows (with the
/// extension fields it decodes).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MessageSpec {
    /// CRC_EXTRA (the seed byte from the message's definition).
    pub crc_extra: u8,
    /// The payload length without extension fields, bytes.
    pub base_len: usize,
    /// The payload length of the fields known here, bytes.
    pub known_len: usize,
}

/// The spec of a message id this codec decodes (and RADIO_STATUS), or `None`.
pub fn message_spec(msg_id: u32) -> Option<MessageSpec> {
    let (crc_extra, base_len, known_len) = match msg_id {
        HEARTBEAT => (50, 9, 9),
        GPS_RAW_INT => (24, 30, 30),
        ATTITUDE => (39, 28, 28),
        GLOBAL_POSITION_INT => (104, 28, 28),
        VFR_HUD => (20, 20, 20),
        COMMAND_INT => (158, 35, 35),
        COMMAND_LONG => (152, 33, 33),
        COMMAND_ACK => (143, 3, 10),
        SET_POSITION_TARGET_GLOBAL_INT => (5, 53, 53),
        RADIO_STATUS => (185, 9, 9),
        ADSB_VEHICLE => (184, 38, 38),
        STATUSTEXT => (83, 51, 54),
        COLLISION => (81, 19, 19),
        _ => return None,
    };
    Some(MessageSpec {
        crc_extra,
        base_len,
        known_len,
    })
}

/// The CRC extra byte and the full payload length of the messages this codec decodes.
fn spec(msg_id: u32) -> Option<(u8, usize)> {
    message_spec(msg_id)
        .filter(|_| msg_id != RADIO_STATUS)
        .map(|s| (s.crc_extra, s.known_len))
}

/// The X.25 / CRC-16/MCRF4XX checksum that MAVLink uses, accumulated over `bytes`.
pub fn crc_accumulate(mut crc: u16, bytes: &[u8]) -> u16 {
    for &b in bytes {
        let mut tmp = b ^ (crc & 0xff) as u8;
        tmp ^= tmp << 4;
        crc = (crc >> 8) ^ ((tmp as u16) << 8) ^ ((tmp as u16) << 3) ^ ((tmp as u16) >> 4);
    }
    crc
}

/// What the framer has seen, for the operator.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MavlinkStats {
    /// Frames with a good checksum, of any message id.
    pub frames: u64,
    /// Frames of message ids this codec does not decode (skipped, not an error).
    pub other_messages: u64,
    /// Frames whose checksum or length was wrong (dropped; the parser resynchronises on the
    /// next STX).
    pub bad_checksum: u64,
    /// Frames whose payload could not be used (a NaN-free but impossible value, e.g. a
    /// latitude of 120 degrees, or a NaN attitude).
    pub bad_payload: u64,
    /// Bytes skipped while looking for a start byte.
    pub garbage_bytes: u64,
    /// v2 frames with an incompat flag other than MAVLINK_IFLAG_SIGNED (dropped).
    pub unsupported_incompat: u64,
    /// Signed frames whose signature did not match the key (dropped; with a key only).
    pub bad_signature: u64,
    /// Unsigned frames refused because a key is set (RADIO_STATUS excepted).
    pub unsigned_refused: u64,
    /// Signed frames whose timestamp was not newer than the last one accepted from the same
    /// system, component and link id (dropped; with a key only).
    pub replayed: u64,
}

/// A well-framed frame that [`Parser::admit`] refused (it has counted and recorded why).
struct Dropped;

/// An incremental MAVLink parser: bytes in (any split), frames out. Its buffer never holds more
/// than one maximum-length frame.
#[derive(Debug, Default)]
pub struct Parser {
    buf: Vec<u8>,
    /// Counters.
    pub stats: MavlinkStats,
    last_error: Option<String>,
    key: Option<SigningKey>,
    /// The last accepted signing timestamp per (system, component, link id). Only frames
    /// with a good signature add to it, so only holders of the key can grow it.
    streams: HashMap<(u8, u8, u8), u64>,
}

impl Parser {
    /// A parser.
    pub fn new() -> Self {
        Self::default()
    }

    /// A parser that checks signatures with `key` (MAVLink 2 message signing): a signed
    /// frame with a wrong signature is dropped (`stats.bad_signature`); an unsigned frame, v1
    /// or v2, is refused (`stats.unsigned_refused`) unless it is RADIO_STATUS (which radios
    /// insert unsigned, the one exception the spec suggests); a frame whose timestamp is not
    /// newer than the last one accepted for its (system, component, link id) is dropped
    /// (`stats.replayed`). Replay protection is per-stream monotonic only: unlike pymavlink,
    /// a new stream's first timestamp is not compared with the clock.
    pub fn with_signing(key: SigningKey) -> Self {
        Self {
            key: Some(key),
            ..Self::default()
        }
    }

    /// Sets or clears the signing key (see [`Parser::with_signing`]); the per-stream
    /// timestamps are forgotten.
    pub fn set_signing_key(&mut self, key: Option<SigningKey>) {
        self.key = key;
        self.streams.clear();
    }

    /// Whether signatures are checked.
    pub fn checks_signatures(&self) -> bool {
        self.key.is_some()
    }

    /// The last frame that was dropped, and why.
    pub fn last_error(&self) -> Option<&str> {
        self.last_error.as_deref()
    }

    /// Feeds bytes and returns every complete, valid frame they finish.
    pub fn push(&mut self, bytes: &[u8]) -> Vec<Frame> {
        let mut out = Vec::new();
        for chunk in bytes.chunks(MAX_FRAME) {
            self.buf.extend_from_slice(chunk);
            while let Some(f) = self.next_frame() {
                out.push(f);
            }
        }
        out
    }

    /// Feeds one UDP datagram: frames do not span datagrams, so a partial frame left at its
    /// end is dropped (and counted as garbage) rather than joined to the next datagram.
    pub fn push_datagram(&mut self, datagram: &[u8]) -> Vec<Frame> {
        let mut out = self.push(datagram);
        // What is left waits for bytes that will never come: a frame cut short, or a stray
        // start byte inside a bad frame. Skip one byte at a time and look again, so that the
        // good frames after it in the same datagram are still read.
        while !self.buf.is_empty() {
            self.stats.garbage_bytes += 1;
            self.buf.drain(..1);
            while let Some(f) = self.next_frame() {
                out.push(f);
            }
        }
        out
    }

    /// The checks after the checksum, on the whole frame `f` (a well-framed one): incompat
    /// flags, then the signature and its timestamp when a key is set. Counts and records
    /// what it refuses.
    fn admit(&mut self, f: &[u8], v2: bool, msg_id: u32) -> Result<Option<Signature>, Dropped> {
        let (incompat, sys, comp) = if v2 {
            (f[2], f[5], f[6])
        } else {
            (0, f[3], f[4])
        };
        if incompat & !IFLAG_SIGNED != 0 {
            self.stats.unsupported_incompat += 1;
            self.last_error = Some(format!(
                "message {msg_id} from {sys}/{comp}: incompat flags {incompat:#04x}, of which \
                 only {IFLAG_SIGNED:#04x} (signed) is supported"
            ));
            return Err(Dropped);
        }
        let signed = incompat & IFLAG_SIGNED != 0;
        let block = signed.then(|| {
            let s = &f[f.len() - SIGNATURE_LEN..];
            let mut t = [0u8; 8];
            t[..6].copy_from_slice(&s[1..7]);
            (s[0], u64::from_le_bytes(t))
        });
        let Some(key) = &self.key else {
            return Ok(block.map(|(link_id, timestamp_10us)| Signature {
                link_id,
                timestamp_10us,
                verified: false,
            }));
        };
        let Some((link_id, ts)) = block else {
            if msg_id == RADIO_STATUS {
                return Ok(None);
            }
            self.stats.unsigned_refused += 1;
            let v = if v2 { "v2" } else { "v1" };
            self.last_error = Some(format!(
                "message {msg_id} from {sys}/{comp}: unsigned {v} frame refused (a signing key \
                 is set)"
            ));
            return Err(Dropped);
        };
        let n = f.len();
        if sign::signature_of(key, &f[..n - 6]) != f[n - 6..] {
            self.stats.bad_signature += 1;
            self.last_error = Some(format!(
                "message {msg_id} from {sys}/{comp} link {link_id}: bad signature"
            ));
            return Err(Dropped);
        }
        let stream = (sys, comp, link_id);
        if let Some(&last) = self.streams.get(&stream) {
            if ts <= last {
                self.stats.replayed += 1;
                self.last_error = Some(format!(
                    "message {msg_id} from {sys}/{comp} link {link_id}: signing timestamp {ts} \
                     is not after the last accepted one, {last}"
                ));
                return Err(Dropped);
            }
        }
        self.streams.insert(stream, ts);
        Ok(Some(Signature {
            link_id,
            timestamp_10us: ts,
            verified: true,
        }))
    }

    /// Parses one frame from the buffer, if a complete one is there.
    fn next_frame(&mut self) -> Option<Frame> {
        loop {
            let start = self
                .buf
                .iter()
                .position(|&b| b == STX_V1 || b == STX_V2)
                .unwrap_or(self.buf.len());
            if start > 0 {
                self.stats.garbage_bytes += start as u64;
                self.buf.drain(..start);
            }
            if self.buf.len() < 3 {
                return None;
            }
            let v2 = self.buf[0] == STX_V2;
            let len = self.buf[1] as usize;
            let header = if v2 { 10 } else { 6 };
            let signed = v2 && self.buf[2] & IFLAG_SIGNED != 0;
            let total = header + len + 2 + if signed { SIGNATURE_LEN } else { 0 };
            if self.buf.len() < total {
                return None;
            }
            let msg_id = if v2 {
                u32::from_le_bytes([self.buf[7], self.buf[8], self.buf[9], 0])
            } else {
                self.buf[5] as u32
            };
            let (seq, sys, comp) = if v2 {
                (self.buf[4], self.buf[5], self.buf[6])
            } else {
                (self.buf[2], self.buf[3], self.buf[4])
            };
            let version = if v2 { Version::V2 } else { Version::V1 };
            let payload_end = header + len;
            let Some((extra, full_len)) = spec(msg_id) else {
                // Unknown message: its checksum cannot be checked without its CRC extra. Skip
                // it as a frame only if the next byte after it starts a frame (or the buffer
                // ends there); otherwise treat the STX as garbage.
                let next_ok = self
                    .buf
                    .get(total)
                    .is_none_or(|&b| b == STX_V1 || b == STX_V2);
                if !next_ok {
                    self.stats.garbage_bytes += 1;
                    self.buf.drain(..1);
                    continue;
                }
                let frame: Vec<u8> = self.buf.drain(..total).collect();
                if self.admit(&frame, v2, msg_id).is_ok() {
                    self.stats.frames += 1;
                    self.stats.other_messages += 1;
                }
                continue;
            };
            let crc = crc_accumulate(crc_accumulate(0xffff, &self.buf[1..payload_end]), &[extra]);
            let got = u16::from_le_bytes([self.buf[payload_end], self.buf[payload_end + 1]]);
            let base_len = message_spec(msg_id).map_or(full_len, |s| s.base_len);
            // v2: any length (zero-truncated, or with extension fields this codec does not
            // know). v1: the MAVLink 1 length, or the full known one (pymavlink's v2 dialect
            // with force_mavlink1 writes extensions too).
            let bad_length = !v2 && len != full_len && len != base_len;
            if crc != got || bad_length {
                self.stats.bad_checksum += 1;
                self.last_error = Some(if crc != got {
                    format!("message {msg_id}: checksum {got:#06x}, expected {crc:#06x}")
                } else {
                    format!(
                        "message {msg_id}: v1 payload of {len} bytes, expected {base_len} or \
                         {full_len}"
                    )
                });
                self.stats.garbage_bytes += 1;
                self.buf.drain(..1);
                continue;
            }
            let frame: Vec<u8> = self.buf.drain(..total).collect();
            let Ok(signature) = self.admit(&frame, v2, msg_id) else {
                continue;
            };
            let mut payload = frame[header..payload_end].to_vec();
            if payload.len() < full_len {
                payload.resize(full_len, 0);
            }
            self.stats.frames += 1;
            match decode::decode(msg_id, &payload[..full_len]) {
                Ok(message) => {
                    return Some(Frame {
                        system_id: sys,
                        component_id: comp,
                        sequence: seq,
                        message,
                        version,
                        signature,
                        msg_id,
                        payload,
                    })
                }
                Err(e) => {
                    self.stats.bad_payload += 1;
                    self.last_error = Some(format!("message {msg_id}: {e}"));
                }
            }
        }
    }
}

/// Rewrites an unsigned v2 frame (as [`Encoder`] writes it) as the same message in a v1
/// frame: v1 header (same sequence, system and component), the payload restored to the
/// message's MAVLink 1 length (v2's truncated zeros put back; extension fields, which
/// MAVLink 1 does not carry, dropped), CRC recomputed. `None` for a message id above 255
/// (v1 ids are 8 bits), a message this codec does not know (no CRC extra), a signed frame,
/// or anything that is not one whole v2 frame with a good checksum.
pub fn to_v1(v2_frame: &[u8]) -> Option<Vec<u8>> {
    let f = v2_frame;
    if f.len() < 12 || f[0] != STX_V2 || f[2] != 0 {
        return None;
    }
    let len = f[1] as usize;
    if f.len() != 10 + len + 2 {
        return None;
    }
    let msg_id = u32::from_le_bytes([f[7], f[8], f[9], 0]);
    let id = u8::try_from(msg_id).ok()?;
    let s = message_spec(msg_id)?;
    let crc = crc_accumulate(crc_accumulate(0xffff, &f[1..10 + len]), &[s.crc_extra]);
    if crc != u16::from_le_bytes([f[10 + len], f[11 + len]]) {
        return None;
    }
    let mut payload = f[10..10 + len].to_vec();
    payload.resize(s.base_len, 0);
    let mut out = vec![STX_V1, s.base_len as u8, f[4], f[5], f[6], id];
    out.extend_from_slice(&payload);
    let crc = crc_accumulate(crc_accumulate(0xffff, &out[1..]), &[s.crc_extra]);
    out.extend_from_slice(&crc.to_le_bytes());
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc_of_the_standard_check_string() {
        // CRC-16/MCRF4XX of "123456789" is 0x6F91.
        assert_eq!(crc_accumulate(0xffff, b"123456789"), 0x6F91);
    }

    fn traffic() -> Update {
        Update {
            icao: 0x4840D6,
            lat_lon_deg: Some((48.5, 2.25)),
            altitude_m: Some(1234.5),
            ground_speed_m_s: Some(51.25),
            track_rad: Some(1.5),
            vertical_rate_m_s: Some(-2.5),
            callsign: Some("KLM1023".into()),
            on_ground: None,
            category: None,
            class: None,
            altitude_is_geometric: false,
        }
    }

    #[test]
    fn round_trips_through_the_parser_in_any_split() {
        let mut enc = Encoder::new(1, 191);
        let mut bytes = enc.heartbeat();
        bytes.extend(enc.adsb_vehicle(&traffic(), 2));
        let own = GlobalPosition {
            time_boot_ms: 1000,
            lat_deg: 48.4,
            lon_deg: 2.2,
            alt_msl_m: 1000.0,
            vel_neu_m_s: [50.0, -1.0, 0.5],
        };
        bytes.extend(enc.global_position(&own));
        bytes.extend(enc.status_text(4, "VFRCAS RA RIGHT"));
        let c = Collision {
            src: 0,
            id: 0x4840D6,
            action: 3,
            threat_level: 2,
            time_to_minimum_delta_s: 25.0,
            altitude_minimum_delta_m: -30.0,
            horizontal_minimum_delta_m: 12.5,
        };
        bytes.extend(enc.collision(&c));
        for split in [1usize, 3, 7, 64, bytes.len()] {
            let mut p = Parser::new();
            let frames: Vec<Frame> = bytes.chunks(split).flat_map(|c| p.push(c)).collect();
            assert_eq!(frames.len(), 5, "split {split}");
            assert_eq!(frames[4].message, Message::Collision(c));
            assert_eq!(p.stats.garbage_bytes, 0);
            let Message::AdsbVehicle(a) = &frames[1].message else {
                panic!("{:?}", frames[1])
            };
            let u = &a.update;
            assert_eq!(u.icao, 0x4840D6);
            assert_eq!(u.callsign.as_deref(), Some("KLM1023"));
            assert!((u.track_rad.unwrap() - 1.5).abs() < 1e-3);
            assert_eq!(u.ground_speed_m_s, Some(51.25));
            assert_eq!(u.vertical_rate_m_s, Some(-2.5));
            assert_eq!(u.altitude_m, Some(1234.5));
            let Message::GlobalPosition(g) = frames[2].message else {
                panic!()
            };
            assert!((g.lat_deg - 48.4).abs() < 1e-7 && (g.vel_neu_m_s[2] - 0.5).abs() < 1e-9);
            assert_eq!(
                frames[3].message,
                Message::StatusText(StatusText {
                    severity: 4,
                    text: "VFRCAS RA RIGHT".into()
                })
            );
            assert_eq!(frames[1].sequence, 1);
        }
    }

    #[test]
    fn a_corrupted_frame_is_counted_and_the_next_one_still_read() {
        let mut enc = Encoder::new(1, 191);
        let mut bad = enc.adsb_vehicle(&traffic(), 2);
        bad[14] ^= 0x40;
        let good = enc.adsb_vehicle(&traffic(), 2);
        let mut p = Parser::new();
        let mut input = b"garbage".to_vec();
        input.extend(&bad);
        input.extend(&good);
        let frames = p.push(&input);
        assert_eq!(frames.len(), 1);
        assert_eq!(p.stats.bad_checksum, 1);
        assert!(p.stats.garbage_bytes >= 7);
        assert!(
            p.last_error().unwrap().contains("checksum"),
            "{:?}",
            p.last_error()
        );
    }

    #[test]
    fn a_stray_start_byte_in_a_bad_frame_does_not_swallow_the_rest_of_a_datagram() {
        let mut enc = Encoder::new(1, 191);
        let mut bad = enc.adsb_vehicle(&traffic(), 2);
        // A v2 start byte and a 255-byte length inside the corrupted payload.
        bad[12] = STX_V2;
        bad[13] = 0xff;
        let mut datagram = bad.clone();
        datagram.extend(enc.heartbeat());
        let mut p = Parser::new();
        let frames = p.push_datagram(&datagram);
        assert_eq!(frames.len(), 1, "{:?}", p.stats);
        assert!(matches!(frames[0].message, Message::Heartbeat { .. }));
        assert!(p.buf.is_empty());
    }

    #[test]
    fn a_truncated_frame_then_a_good_one() {
        let mut enc = Encoder::new(1, 191);
        let cut = enc.heartbeat();
        let good = enc.heartbeat();
        let mut p = Parser::new();
        let mut input = cut[..cut.len() - 3].to_vec();
        input.extend(&good);
        assert_eq!(p.push(&input).len(), 1);
        assert_eq!(p.stats.bad_checksum, 1);
    }

    #[test]
    fn impossible_positions_are_counted_not_used() {
        let mut enc = Encoder::new(1, 1);
        let mut u = traffic();
        u.lat_lon_deg = Some((100.0, 0.0));
        let mut p = Parser::new();
        assert!(p.push(&enc.adsb_vehicle(&u, 0)).is_empty());
        assert_eq!(p.stats.bad_payload, 1);
        assert!(p.last_error().unwrap().contains("not on the earth"));
    }

    #[test]
    fn unknown_messages_are_skipped_and_the_buffer_stays_bounded() {
        // A v2 ATTITUDE_QUATERNION (id 31) frame with an arbitrary checksum, then garbage
        // forever.
        let mut p = Parser::new();
        let mut attitude = vec![STX_V2, 4, 0, 0, 0, 1, 1, 31, 0, 0, 1, 2, 3, 4, 0xaa, 0xbb];
        attitude.extend(Encoder::new(1, 1).heartbeat());
        assert_eq!(p.push(&attitude).len(), 1);
        assert_eq!(p.stats.other_messages, 1);
        let mut x = 0x1234_5678_u32;
        for _ in 0..100_000 {
            x ^= x << 13;
            x ^= x >> 17;
            x ^= x << 5;
            let _ = p.push(&x.to_le_bytes());
            assert!(p.buf.len() <= MAX_FRAME);
        }
    }

    /// `frame` (unsigned v2) with its payload replaced by `payload` and header byte 2 and 3
    /// set to `incompat`, `compat`, the CRC recomputed with the message's CRC extra.
    fn rebuilt(frame: &[u8], payload: &[u8], incompat: u8, compat: u8) -> Vec<u8> {
        let msg_id = u32::from_le_bytes([frame[7], frame[8], frame[9], 0]);
        let mut f = frame[..10].to_vec();
        f[1] = payload.len() as u8;
        f[2] = incompat;
        f[3] = compat;
        f.extend_from_slice(payload);
        let extra = message_spec(msg_id).unwrap().crc_extra;
        let crc = crc_accumulate(crc_accumulate(0xffff, &f[1..]), &[extra]);
        f.extend_from_slice(&crc.to_le_bytes());
        f
    }

    fn own() -> GlobalPosition {
        GlobalPosition {
            time_boot_ms: 1000,
            lat_deg: 48.4,
            lon_deg: 2.2,
            alt_msl_m: 1000.0,
            vel_neu_m_s: [50.0, -1.0, 0.5],
        }
    }

    #[test]
    fn a_v2_payload_longer_than_the_known_message_is_decoded() {
        let f = Encoder::new(1, 1).global_position(&own());
        let mut payload = f[10..f.len() - 2].to_vec();
        payload.resize(28, 0);
        payload.extend_from_slice(&[9, 8, 7, 6, 5]); // extension fields of a newer dialect
        let long = rebuilt(&f, &payload, 0, 0);
        let mut p = Parser::new();
        let frames = p.push(&long);
        assert_eq!(frames.len(), 1, "{:?} {:?}", p.stats, p.last_error());
        let Message::GlobalPosition(g) = frames[0].message else {
            panic!("{:?}", frames[0])
        };
        assert!((g.lat_deg - 48.4).abs() < 1e-7 && g.time_boot_ms == 1000);
        assert_eq!(frames[0].payload.len(), 33);
        assert_eq!(p.stats.bad_checksum, 0);
        // The CRC is over the whole received payload: a wrong tail is a bad checksum.
        let mut bad = long.clone();
        bad[10 + 30] ^= 1;
        assert!(p.push(&bad).is_empty());
        assert_eq!(p.stats.bad_checksum, 1);
        // v1 keeps its exact lengths.
        let v1 = to_v1(&f).unwrap();
        let mut v1_long = v1[..6].to_vec();
        v1_long[1] = 29;
        v1_long.extend_from_slice(&v1[6..6 + 28]);
        v1_long.push(1);
        let crc = crc_accumulate(crc_accumulate(0xffff, &v1_long[1..]), &[104]);
        v1_long.extend_from_slice(&crc.to_le_bytes());
        assert!(p.push(&v1_long).is_empty());
        assert!(p.last_error().unwrap().contains("v1 payload of 29 bytes"));
    }

    #[test]
    fn an_unknown_incompat_flag_drops_the_frame_and_compat_flags_are_ignored() {
        let f = Encoder::new(1, 1).heartbeat();
        let payload = f[10..f.len() - 2].to_vec();
        let mut p = Parser::new();
        assert!(p.push(&rebuilt(&f, &payload, 0x02, 0)).is_empty());
        assert_eq!(p.stats.unsupported_incompat, 1);
        assert!(
            p.last_error().unwrap().contains("incompat flags 0x02"),
            "{:?}",
            p.last_error()
        );
        assert_eq!(p.push(&rebuilt(&f, &payload, 0, 0xff)).len(), 1);
        // The same for a message id this codec does not decode.
        let other = [STX_V2, 1, 0x80, 0, 0, 1, 1, 31, 0, 0, 7, 0xaa, 0xbb];
        assert!(p.push(&other).is_empty());
        assert_eq!(p.stats.unsupported_incompat, 2);
        assert_eq!(p.stats.other_messages, 0);
    }

    #[test]
    fn frames_say_their_version_and_signature() {
        let mut enc = Encoder::new(1, 1);
        let v2 = enc.heartbeat();
        let v1 = to_v1(&enc.heartbeat()).unwrap();
        let signed = Signer::new(SigningKey([1; 32]), 7).sign(&enc.heartbeat(), 123_456);
        let mut input = v2.clone();
        input.extend(&v1);
        input.extend(&signed);
        let frames = Parser::new().push(&input);
        assert_eq!(
            frames.iter().map(|f| f.version).collect::<Vec<_>>(),
            [Version::V2, Version::V1, Version::V2]
        );
        assert_eq!(frames[0].signature, None);
        assert!(!frames[1].is_signed());
        assert_eq!(
            frames[2].signature,
            Some(Signature {
                link_id: 7,
                timestamp_10us: 123_456,
                verified: false
            })
        );
        assert_eq!(
            frames.iter().map(|f| f.sequence).collect::<Vec<_>>(),
            [0, 1, 2]
        );
    }

    #[test]
    fn to_v1_restores_the_full_payload() {
        let mut enc = Encoder::new(3, 4);
        let st = enc.status_text(2, "HI");
        assert_eq!(st[1], 3); // truncated on v2
        let v1 = to_v1(&st).unwrap();
        assert_eq!((v1[0], v1[1], v1[3], v1[4], v1[5]), (STX_V1, 51, 3, 4, 253));
        assert_eq!(v1.len(), 6 + 51 + 2);
        let ack = enc.command_ack(&CommandAck {
            command: 400,
            result: 0,
            progress: 0,
            result_param2: 0,
            target_system: 255,
            target_component: 190,
        });
        let v1_ack = to_v1(&ack).unwrap();
        assert_eq!(v1_ack[1], 3); // MAVLink 1 has no extension fields
        let mut p = Parser::new();
        let frames = p.push(&[v1, v1_ack].concat());
        assert_eq!(frames.len(), 2, "{:?}", p.last_error());
        assert!(matches!(&frames[0].message, Message::StatusText(s) if s.text == "HI"));
        assert!(matches!(
            frames[1].message,
            Message::CommandAck(CommandAck {
                command: 400,
                target_system: 0,
                ..
            })
        ));
        // Ids above 255, unknown messages, signed or damaged frames.
        let big = [STX_V2, 1, 0, 0, 0, 1, 1, 0x2c, 0x01, 0, 7, 0xaa, 0xbb];
        assert_eq!(to_v1(&big), None);
        let signed = Signer::new(SigningKey([1; 32]), 0).sign(&st, 1);
        assert_eq!(to_v1(&signed), None);
        let mut bad = st.clone();
        bad[10] ^= 1;
        assert_eq!(to_v1(&bad), None);
        assert_eq!(to_v1(&st[..5]), None);
    }

    #[test]
    fn a_signing_parser_checks_signatures_refuses_unsigned_and_replays() {
        let key = SigningKey::from_passphrase("correct horse");
        let mut enc = Encoder::new(1, 1);
        let mut signer = Signer::new(key.clone(), 2);
        let mut p = Parser::with_signing(key.clone());
        assert!(p.checks_signatures());
        let good = signer.sign(&enc.heartbeat(), 1000);
        let frames = p.push(&good);
        assert_eq!(frames.len(), 1);
        assert!(frames[0].signature.unwrap().verified);
        // Replayed, then older.
        assert!(p.push(&good).is_empty());
        let older = Signer::new(key.clone(), 2).sign(&enc.heartbeat(), 999);
        assert!(p.push(&older).is_empty());
        assert_eq!(p.stats.replayed, 2);
        // Another link id is another stream.
        let other_link = Signer::new(key.clone(), 3).sign(&enc.heartbeat(), 5);
        assert_eq!(p.push(&other_link).len(), 1);
        // Wrong key; a flipped signature bit.
        let wrong = Signer::new(SigningKey([0; 32]), 2).sign(&enc.heartbeat(), 5000);
        assert!(p.push(&wrong).is_empty());
        let mut flipped = signer.sign(&enc.heartbeat(), 2000);
        let n = flipped.len();
        flipped[n - 1] ^= 0x10;
        assert!(p.push(&flipped).is_empty());
        assert_eq!(p.stats.bad_signature, 2);
        assert!(p.last_error().unwrap().contains("bad signature"));
        // Unsigned v2 and v1 are refused; RADIO_STATUS is not.
        assert!(p.push(&enc.heartbeat()).is_empty());
        assert!(p.push(&to_v1(&enc.heartbeat()).unwrap()).is_empty());
        assert_eq!(p.stats.unsigned_refused, 2);
        let radio = [
            STX_V1, 9, 0, 51, 68, 109, 0, 0, 0, 0, 200, 190, 80, 30, 25, 0, 0,
        ];
        assert!(p.push(&radio).is_empty());
        assert_eq!(p.stats.other_messages, 1, "{:?}", p.last_error());
        // Signed frames of messages this codec does not decode are checked too.
        let attq = [STX_V2, 1, 0, 0, 0, 1, 1, 31, 0, 0, 7, 0xaa, 0xbb];
        let s = signer.sign(&attq, 0);
        assert!(p.push(&s).is_empty());
        assert_eq!(p.stats.other_messages, 2);
        // Without a key, the same frames pass unchecked.
        p.set_signing_key(None);
        assert_eq!(p.push(&wrong).len(), 1);
        assert_eq!(p.push(&good).len(), 1);
    }

    #[test]
    fn heartbeat_of_an_autopilot() {
        let f = Encoder::new(1, 1).heartbeat_of(1, 3, 0x81 | 0x08, 15);
        let frames = Parser::new().push(&f);
        assert_eq!(
            frames[0].message,
            Message::Heartbeat {
                mav_type: 1,
                autopilot: 3,
                base_mode: 0x89,
                custom_mode: 15,
                system_status: 4
            }
        );
    }

    #[test]
    fn the_new_messages_round_trip() {
        let mut enc = Encoder::new(1, 1);
        let gps = GpsRaw {
            time_usec: 1_700_000_000_000_000,
            fix_type: 3,
            lat_deg: 48.5,
            lon_deg: -2.25,
            alt_msl_m: 123.456,
            eph: Some(1.21),
            epv: None,
            ground_speed_m_s: Some(50.5),
            course_deg: Some(359.99),
            satellites_visible: Some(12),
        };
        let att = Attitude {
            time_boot_ms: 5,
            roll_rad: 0.1,
            pitch_rad: -0.2,
            yaw_rad: 3.0,
            rollspeed_rad_s: 0.01,
            pitchspeed_rad_s: 0.0,
            yawspeed_rad_s: -0.05,
        };
        let hud = VfrHud {
            airspeed_m_s: 30.5,
            groundspeed_m_s: 28.0,
            heading_deg: 271,
            throttle_pct: 64,
            alt_m: 1500.25,
            climb_m_s: -1.5,
        };
        let ci = CommandInt {
            target_system: 1,
            target_component: 1,
            frame: 6,
            command: 192,
            current: 0,
            autocontinue: 0,
            params: [-1.0, 1.0, 0.0, f32::NAN],
            x: 485_000_000,
            y: 22_500_000,
            z: 300.0,
        };
        let cl = CommandLong {
            target_system: 1,
            target_component: 0,
            command: 511,
            confirmation: 1,
            params: [33.0, 200_000.0, 0.0, 0.0, 0.0, 0.0, 1.0],
        };
        let ack = CommandAck {
            command: 511,
            result: 4,
            progress: 255,
            result_param2: -7,
            target_system: 255,
            target_component: 190,
        };
        let x = GlobalPositionExtra {
            relative_alt_m: 250.5,
            heading_deg: Some(90.25),
        };
        let mut bytes = enc.gps_raw(&gps);
        bytes.extend(enc.attitude(&att));
        bytes.extend(enc.vfr_hud(&hud));
        bytes.extend(enc.command_int(&ci));
        bytes.extend(enc.command_long(&cl));
        bytes.extend(enc.command_ack(&ack));
        bytes.extend(enc.global_position_with(&own(), &x));
        let mut p = Parser::new();
        let f = p.push(&bytes);
        assert_eq!(f.len(), 7, "{:?}", p.last_error());
        let Message::GpsRaw(g) = f[0].message else {
            panic!("{:?}", f[0])
        };
        assert!((g.alt_msl_m - 123.456).abs() < 1e-9 && (g.lon_deg + 2.25).abs() < 1e-9);
        assert_eq!(
            (g.eph, g.epv, g.satellites_visible),
            (Some(1.21), None, Some(12))
        );
        assert_eq!(g.course_deg, Some(359.99));
        assert_eq!(f[1].message, Message::Attitude(att));
        assert_eq!(f[2].message, Message::VfrHud(hud));
        let Message::CommandInt(c) = f[3].message else {
            panic!()
        };
        assert!(c.params[3].is_nan());
        assert_eq!((c.x, c.z, c.command, c.frame), (ci.x, ci.z, 192, 6));
        assert_eq!(f[4].message, Message::CommandLong(cl));
        assert_eq!(f[5].message, Message::CommandAck(ack));
        assert_eq!(f[6].global_position_extra(), Some(x));
        assert_eq!(f[0].global_position_extra(), None);
    }

    #[test]
    fn adsb_flags_and_squawk() {
        let mut f = Encoder::new(1, 1).adsb_vehicle(&traffic(), 1);
        let mut payload = f[10..f.len() - 2].to_vec();
        payload.resize(38, 0);
        let fl = u16_at(&payload, 22) | 0x20 | 0x40 | 0x100 | 0x8000;
        payload[22..24].copy_from_slice(&fl.to_le_bytes());
        payload[24..26].copy_from_slice(&7700u16.to_le_bytes());
        f = rebuilt(&f, &payload, 0, 0);
        let frames = Parser::new().push(&f);
        let Message::AdsbVehicle(a) = &frames[0].message else {
            panic!()
        };
        assert!(a.simulated && a.baro_valid && a.source_uat);
        assert_eq!((a.flags, a.squawk), (fl, Some(7700)));
        assert_eq!(a.update.callsign.as_deref(), Some("KLM1023"));
    }

    #[test]
    fn nan_attitudes_are_bad_payloads() {
        let mut p = Parser::new();
        let att = Attitude {
            time_boot_ms: 5,
            roll_rad: f32::NAN,
            pitch_rad: 0.0,
            yaw_rad: 0.0,
            rollspeed_rad_s: 0.0,
            pitchspeed_rad_s: 0.0,
            yawspeed_rad_s: 0.0,
        };
        assert!(p.push(&Encoder::new(1, 1).attitude(&att)).is_empty());
        assert_eq!(p.stats.bad_payload, 1);
        assert!(p.last_error().unwrap().contains("roll is NaN"));
    }

    #[test]
    fn mangled_frames_never_panic_either_parser() {
        // Valid frames of every kind (signed, v1, with tails), bytes flipped and cut at
        // random, through a parser with and one without a key, in odd splits.
        let key = SigningKey([9; 32]);
        let mut enc = Encoder::new(1, 1);
        let mut signer = Signer::new(key.clone(), 1);
        let mut seeds = vec![
            enc.heartbeat_of(1, 3, 0x89, 15),
            enc.adsb_vehicle(&traffic(), 2),
            enc.global_position(&own()),
            enc.status_text(1, "X"),
        ];
        let signed: Vec<Vec<u8>> = seeds.iter().map(|f| signer.sign(f, 10)).collect();
        let v1: Vec<Vec<u8>> = seeds.iter().filter_map(|f| to_v1(f)).collect();
        seeds.extend(signed);
        seeds.extend(v1);
        let mut x = 0x9e37_79b9_u32;
        let mut rnd = move || {
            x ^= x << 13;
            x ^= x >> 17;
            x ^= x << 5;
            x
        };
        let (mut a, mut b) = (Parser::new(), Parser::with_signing(key));
        for _ in 0..20_000 {
            let mut f = seeds[rnd() as usize % seeds.len()].clone();
            for _ in 0..rnd() % 3 {
                let i = rnd() as usize % f.len();
                f[i] = rnd() as u8;
            }
            f.truncate(1 + rnd() as usize % (f.len() + 8));
            let cut = rnd() as usize % (f.len() + 1);
            for p in [&mut a, &mut b] {
                let _ = p.push(&f[..cut]);
                let _ = p.push_datagram(&f[cut..]);
                assert!(p.buf.len() <= MAX_FRAME);
            }
        }
        // The signed seeds share one stream and have fixed timestamps: after the newest is
        // accepted, the rest are replays.
        let s = b.stats;
        assert!(a.stats.frames > 1000, "{:?}", a.stats);
        assert!(
            s.frames >= 1 && s.replayed > 0 && s.bad_signature > 0,
            "{s:?}"
        );
        assert!(s.unsigned_refused > 0, "{s:?}");
    }
}

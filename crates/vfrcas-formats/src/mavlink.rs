//! A small MAVLink codec for the messages vfrcas speaks (common dialect): it reads
//! HEARTBEAT, GLOBAL_POSITION_INT (the ownship) and ADSB_VEHICLE (traffic), and writes
//! HEARTBEAT, STATUSTEXT (advisories for a pilot), COLLISION (the threat, for ground
//! stations) and SET_POSITION_TARGET_GLOBAL_INT (guidance for an autopilot in guided mode).
//! Both wire versions are read (v1, STX 0xFE; v2, STX 0xFD, with zero-truncated payloads and
//! an optional signature, which is skipped, not checked); v2 is written.
//!
//! Hand-written rather than the `mavlink` crate: six messages do not earn a generated dialect
//! of some 300 messages in the cold build, and a parser this size is easy to fuzz. Field
//! layouts and CRC extras are those of the common dialect (checked against pymavlink by the
//! integration test that drives `vfrcas serve` with it).

use crate::feed::Update;
use vfrcas_core::traffic::Category;

/// MAVLink v1 start byte.
pub const STX_V1: u8 = 0xFE;
/// MAVLink v2 start byte.
pub const STX_V2: u8 = 0xFD;
const MAX_FRAME: usize = 12 + 255 + 13;

/// HEARTBEAT message id.
pub const HEARTBEAT: u32 = 0;
/// GLOBAL_POSITION_INT message id.
pub const GLOBAL_POSITION_INT: u32 = 33;
/// SET_POSITION_TARGET_GLOBAL_INT message id.
pub const SET_POSITION_TARGET_GLOBAL_INT: u32 = 86;
/// ADSB_VEHICLE message id.
pub const ADSB_VEHICLE: u32 = 246;
/// STATUSTEXT message id.
pub const STATUSTEXT: u32 = 253;
/// COLLISION message id.
pub const COLLISION: u32 = 247;

/// The CRC extra byte and the full payload length of the messages this codec knows.
fn spec(msg_id: u32) -> Option<(u8, usize)> {
    match msg_id {
        HEARTBEAT => Some((50, 9)),
        GLOBAL_POSITION_INT => Some((104, 28)),
        SET_POSITION_TARGET_GLOBAL_INT => Some((5, 53)),
        ADSB_VEHICLE => Some((184, 38)),
        STATUSTEXT => Some((83, 54)),
        COLLISION => Some((81, 19)),
        _ => None,
    }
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

/// The ownship's position and velocity, from GLOBAL_POSITION_INT.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GlobalPosition {
    /// Time since the autopilot booted, ms.
    pub time_boot_ms: u32,
    /// Latitude, degrees.
    pub lat_deg: f64,
    /// Longitude, degrees.
    pub lon_deg: f64,
    /// Altitude above mean sea level, m.
    pub alt_msl_m: f64,
    /// Velocity north, east, up, m/s (the message's NED, with down negated).
    pub vel_neu_m_s: [f64; 3],
}

/// A traffic report from ADSB_VEHICLE.
#[derive(Clone, Debug, PartialEq)]
pub struct AdsbVehicle {
    /// The report, with only the fields that the message's flags mark valid.
    pub update: Update,
    /// ADSB_EMITTER_TYPE.
    pub emitter_type: u8,
    /// Time since the last communication with the aircraft, s.
    pub tslc_s: u8,
}

/// A STATUSTEXT message.
#[derive(Clone, Debug, PartialEq)]
pub struct StatusText {
    /// MAV_SEVERITY (0 emergency … 7 debug).
    pub severity: u8,
    /// The text (at most 50 bytes).
    pub text: String,
}

/// A decoded message.
#[derive(Clone, Debug, PartialEq)]
pub enum Message {
    /// HEARTBEAT: MAV_TYPE and MAV_AUTOPILOT.
    Heartbeat {
        /// MAV_TYPE.
        mav_type: u8,
        /// MAV_AUTOPILOT.
        autopilot: u8,
    },
    /// GLOBAL_POSITION_INT.
    GlobalPosition(GlobalPosition),
    /// ADSB_VEHICLE.
    AdsbVehicle(AdsbVehicle),
    /// STATUSTEXT.
    StatusText(StatusText),
    /// SET_POSITION_TARGET_GLOBAL_INT (read back by tests).
    PositionTarget(PositionTarget),
    /// COLLISION (read back by tests).
    Collision(Collision),
}

/// A COLLISION report: a threat, what is done about it, and its predicted closest approach.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Collision {
    /// MAV_COLLISION_SRC (0: ADS-B).
    pub src: u8,
    /// The threat's id (its ICAO address for ADS-B).
    pub id: u32,
    /// MAV_COLLISION_ACTION (0 none, 1 report, 2 ascend or descend, 3 move horizontally).
    pub action: u8,
    /// MAV_COLLISION_THREAT_LEVEL (0 none, 1 low, 2 high).
    pub threat_level: u8,
    /// Time to the closest approach, s.
    pub time_to_minimum_delta_s: f32,
    /// Vertical distance, m.
    pub altitude_minimum_delta_m: f32,
    /// Horizontal miss distance at the closest approach, m.
    pub horizontal_minimum_delta_m: f32,
}

/// A frame with its header.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// Sender system id.
    pub system_id: u8,
    /// Sender component id.
    pub component_id: u8,
    /// Sequence number.
    pub sequence: u8,
    /// The message.
    pub message: Message,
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
    /// latitude of 120 degrees).
    pub bad_payload: u64,
    /// Bytes skipped while looking for a start byte.
    pub garbage_bytes: u64,
}

/// An incremental MAVLink parser: bytes in (any split), frames out. Its buffer never holds more
/// than one maximum-length frame.
#[derive(Debug, Default)]
pub struct Parser {
    buf: Vec<u8>,
    /// Counters.
    pub stats: MavlinkStats,
    last_error: Option<String>,
}

impl Parser {
    /// A parser.
    pub fn new() -> Self {
        Self::default()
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
            if self.buf.len() < 2 {
                return None;
            }
            let v2 = self.buf[0] == STX_V2;
            let len = self.buf[1] as usize;
            let header = if v2 { 10 } else { 6 };
            let signed = v2 && self.buf.len() > 2 && self.buf[2] & 0x01 != 0;
            let total = header + len + 2 + if signed { 13 } else { 0 };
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
            let Some((extra, full_len)) = spec(msg_id) else {
                // Unknown message: its checksum cannot be checked without its CRC extra. Skip
                // it as a frame only if the next byte after it starts a frame (or the buffer
                // ends there); otherwise treat the STX as garbage.
                let next_ok = self
                    .buf
                    .get(total)
                    .is_none_or(|&b| b == STX_V1 || b == STX_V2);
                if next_ok {
                    self.stats.frames += 1;
                    self.stats.other_messages += 1;
                    self.buf.drain(..total);
                } else {
                    self.stats.garbage_bytes += 1;
                    self.buf.drain(..1);
                }
                continue;
            };
            let payload_end = header + len;
            let crc = crc_accumulate(crc_accumulate(0xffff, &self.buf[1..payload_end]), &[extra]);
            let got = u16::from_le_bytes([self.buf[payload_end], self.buf[payload_end + 1]]);
            let bad_length = len > full_len || (!v2 && len != full_len && msg_id != STATUSTEXT);
            if crc != got || bad_length {
                self.stats.bad_checksum += 1;
                self.last_error = Some(if crc != got {
                    format!("message {msg_id}: checksum {got:#06x}, expected {crc:#06x}")
                } else {
                    format!("message {msg_id}: payload of {len} bytes, expected {full_len}")
                });
                self.stats.garbage_bytes += 1;
                self.buf.drain(..1);
                continue;
            }
            let mut payload = [0u8; 255];
            payload[..len].copy_from_slice(&self.buf[header..payload_end]);
            self.buf.drain(..total);
            self.stats.frames += 1;
            match decode(msg_id, &payload[..full_len]) {
                Ok(message) => {
                    return Some(Frame {
                        system_id: sys,
                        component_id: comp,
                        sequence: seq,
                        message,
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

fn u16_at(p: &[u8], i: usize) -> u16 {
    u16::from_le_bytes([p[i], p[i + 1]])
}
fn i16_at(p: &[u8], i: usize) -> i16 {
    i16::from_le_bytes([p[i], p[i + 1]])
}
fn u32_at(p: &[u8], i: usize) -> u32 {
    u32::from_le_bytes([p[i], p[i + 1], p[i + 2], p[i + 3]])
}
fn i32_at(p: &[u8], i: usize) -> i32 {
    i32::from_le_bytes([p[i], p[i + 1], p[i + 2], p[i + 3]])
}
fn f32_at(p: &[u8], i: usize) -> f32 {
    f32::from_le_bytes([p[i], p[i + 1], p[i + 2], p[i + 3]])
}

fn text(bytes: &[u8]) -> String {
    let end = bytes.iter().position(|&b| b == 0).unwrap_or(bytes.len());
    String::from_utf8_lossy(&bytes[..end]).trim().to_string()
}

fn lat_lon(lat_e7: i32, lon_e7: i32) -> Result<(f64, f64), String> {
    let (lat, lon) = (lat_e7 as f64 * 1e-7, lon_e7 as f64 * 1e-7);
    if !(-90.0..=90.0).contains(&lat) || !(-180.0..=180.0).contains(&lon) {
        return Err(format!("position {lat} deg, {lon} deg is not on the earth"));
    }
    Ok((lat, lon))
}

/// ADSB_FLAGS bits.
mod flags {
    pub const VALID_COORDS: u16 = 1;
    pub const VALID_ALTITUDE: u16 = 2;
    pub const VALID_HEADING: u16 = 4;
    pub const VALID_VELOCITY: u16 = 8;
    pub const VALID_CALLSIGN: u16 = 16;
    pub const VERTICAL_VELOCITY_VALID: u16 = 128;
}

/// The rules-of-the-air category of an ADSB_EMITTER_TYPE: 9 glider, 10 lighter than air
/// (taken as a balloon, to which everyone gives way, rather than an airship), 12 ultralight
/// and the powered types as powered; no information, parachutes, UAVs, space vehicles and
/// surface emitters give `None` (the track table treats an unknown category as powered).
pub fn emitter_category(emitter_type: u8) -> Option<Category> {
    match emitter_type {
        1..=7 | 12 => Some(Category::Powered),
        9 => Some(Category::Glider),
        10 => Some(Category::Balloon),
        _ => None,
    }
}

fn decode(msg_id: u32, p: &[u8]) -> Result<Message, String> {
    Ok(match msg_id {
        HEARTBEAT => Message::Heartbeat {
            mav_type: p[4],
            autopilot: p[5],
        },
        GLOBAL_POSITION_INT => {
            let (lat_deg, lon_deg) = lat_lon(i32_at(p, 4), i32_at(p, 8))?;
            Message::GlobalPosition(GlobalPosition {
                time_boot_ms: u32_at(p, 0),
                lat_deg,
                lon_deg,
                alt_msl_m: i32_at(p, 12) as f64 * 1e-3,
                vel_neu_m_s: [
                    i16_at(p, 20) as f64 * 1e-2,
                    i16_at(p, 22) as f64 * 1e-2,
                    -(i16_at(p, 24) as f64) * 1e-2,
                ],
            })
        }
        ADSB_VEHICLE => {
            let fl = u16_at(p, 22);
            let has = |bit: u16| fl & bit != 0;
            let mut update = Update {
                icao: u32_at(p, 0) & 0x00ff_ffff,
                ..Update::default()
            };
            if has(flags::VALID_COORDS) {
                update.lat_lon_deg = Some(lat_lon(i32_at(p, 4), i32_at(p, 8))?);
            }
            if has(flags::VALID_ALTITUDE) {
                update.altitude_m = Some(i32_at(p, 12) as f64 * 1e-3);
                // ADSB_ALTITUDE_TYPE: 0 pressure (QNH), 1 geometric.
                update.altitude_is_geometric = p[26] == 1;
            }
            if has(flags::VALID_HEADING) {
                let cdeg = u16_at(p, 16);
                if cdeg >= 36_000 {
                    return Err(format!("heading {cdeg} cdeg is not below 36000"));
                }
                update.track_rad = Some((cdeg as f64 * 0.01).to_radians());
            }
            if has(flags::VALID_VELOCITY) {
                update.ground_speed_m_s = Some(u16_at(p, 18) as f64 * 1e-2);
            }
            if has(flags::VERTICAL_VELOCITY_VALID) {
                update.vertical_rate_m_s = Some(i16_at(p, 20) as f64 * 1e-2);
            }
            if has(flags::VALID_CALLSIGN) {
                update.callsign = Some(text(&p[27..36])).filter(|s| !s.is_empty());
            }
            update.category = emitter_category(p[36]);
            Message::AdsbVehicle(AdsbVehicle {
                update,
                emitter_type: p[36],
                tslc_s: p[37],
            })
        }
        STATUSTEXT => Message::StatusText(StatusText {
            severity: p[0],
            text: text(&p[1..51]),
        }),
        SET_POSITION_TARGET_GLOBAL_INT => Message::PositionTarget(PositionTarget {
            time_boot_ms: u32_at(p, 0),
            lat_deg: i32_at(p, 4) as f64 * 1e-7,
            lon_deg: i32_at(p, 8) as f64 * 1e-7,
            alt_m: f32_at(p, 12) as f64,
            vel_ned_m_s: [
                f32_at(p, 16) as f64,
                f32_at(p, 20) as f64,
                f32_at(p, 24) as f64,
            ],
            yaw_rate_rad_s: f32_at(p, 44) as f64,
            type_mask: u16_at(p, 48),
            target_system: p[50],
            target_component: p[51],
            frame: p[52],
        }),
        COLLISION => Message::Collision(Collision {
            id: u32_at(p, 0),
            time_to_minimum_delta_s: f32_at(p, 4),
            altitude_minimum_delta_m: f32_at(p, 8),
            horizontal_minimum_delta_m: f32_at(p, 12),
            src: p[16],
            action: p[17],
            threat_level: p[18],
        }),
        _ => unreachable!("decode is called only for ids that spec() knows"),
    })
}

/// A SET_POSITION_TARGET_GLOBAL_INT setpoint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PositionTarget {
    /// Sender's time since boot, ms.
    pub time_boot_ms: u32,
    /// Target latitude, degrees.
    pub lat_deg: f64,
    /// Target longitude, degrees.
    pub lon_deg: f64,
    /// Target altitude, m (frame-dependent; vfrcas sends MAV_FRAME_GLOBAL_INT, above MSL).
    pub alt_m: f64,
    /// Velocity north, east, down, m/s.
    pub vel_ned_m_s: [f64; 3],
    /// Yaw rate, rad/s.
    pub yaw_rate_rad_s: f64,
    /// POSITION_TARGET_TYPEMASK: bits set are fields to ignore.
    pub type_mask: u16,
    /// Target system.
    pub target_system: u8,
    /// Target component.
    pub target_component: u8,
    /// MAV_FRAME.
    pub frame: u8,
}

/// POSITION_TARGET_TYPEMASK for vfrcas guidance: position, velocity and yaw rate are used;
/// acceleration (bits 6-8) and yaw (bit 10) are ignored.
pub const GUIDANCE_TYPE_MASK: u16 = 0b0000_0101_1100_0000;
/// MAV_FRAME_GLOBAL_INT: altitude above mean sea level.
pub const MAV_FRAME_GLOBAL_INT: u8 = 5;

/// Writes MAVLink v2 frames from one system and component, numbering them.
#[derive(Clone, Debug)]
pub struct Encoder {
    /// Our system id.
    pub system_id: u8,
    /// Our component id.
    pub component_id: u8,
    seq: u8,
}

impl Encoder {
    /// An encoder for `system_id`, `component_id`.
    pub fn new(system_id: u8, component_id: u8) -> Self {
        Self {
            system_id,
            component_id,
            seq: 0,
        }
    }

    /// A v2 frame of `msg_id` with `payload` (trailing zeros are truncated, as v2 requires).
    pub fn frame(&mut self, msg_id: u32, payload: &[u8]) -> Vec<u8> {
        let (extra, _) = spec(msg_id).expect("the encoder writes only messages it knows");
        let mut len = payload.len();
        while len > 1 && payload[len - 1] == 0 {
            len -= 1;
        }
        let id = msg_id.to_le_bytes();
        let mut f = vec![
            STX_V2,
            len as u8,
            0,
            0,
            self.seq,
            self.system_id,
            self.component_id,
            id[0],
            id[1],
            id[2],
        ];
        f.extend_from_slice(&payload[..len]);
        let crc = crc_accumulate(crc_accumulate(0xffff, &f[1..]), &[extra]);
        f.extend_from_slice(&crc.to_le_bytes());
        self.seq = self.seq.wrapping_add(1);
        f
    }

    /// HEARTBEAT of an onboard controller (MAV_TYPE_ONBOARD_CONTROLLER, MAV_AUTOPILOT_INVALID,
    /// MAV_STATE_ACTIVE).
    pub fn heartbeat(&mut self) -> Vec<u8> {
        self.frame(HEARTBEAT, &[0, 0, 0, 0, 18, 8, 0, 4, 3])
    }

    /// STATUSTEXT with `severity`; the text is cut to its 50 bytes (at a character boundary).
    pub fn status_text(&mut self, severity: u8, text: &str) -> Vec<u8> {
        let mut p = [0u8; 54];
        p[0] = severity;
        let mut end = text.len().min(50);
        while !text.is_char_boundary(end) {
            end -= 1;
        }
        p[1..1 + end].copy_from_slice(&text.as_bytes()[..end]);
        self.frame(STATUSTEXT, &p)
    }

    /// SET_POSITION_TARGET_GLOBAL_INT.
    pub fn position_target(&mut self, t: &PositionTarget) -> Vec<u8> {
        let mut p = [0u8; 53];
        p[0..4].copy_from_slice(&t.time_boot_ms.to_le_bytes());
        p[4..8].copy_from_slice(&((t.lat_deg * 1e7).round() as i32).to_le_bytes());
        p[8..12].copy_from_slice(&((t.lon_deg * 1e7).round() as i32).to_le_bytes());
        p[12..16].copy_from_slice(&(t.alt_m as f32).to_le_bytes());
        for k in 0..3 {
            p[16 + 4 * k..20 + 4 * k].copy_from_slice(&(t.vel_ned_m_s[k] as f32).to_le_bytes());
        }
        p[44..48].copy_from_slice(&(t.yaw_rate_rad_s as f32).to_le_bytes());
        p[48..50].copy_from_slice(&t.type_mask.to_le_bytes());
        p[50] = t.target_system;
        p[51] = t.target_component;
        p[52] = t.frame;
        self.frame(SET_POSITION_TARGET_GLOBAL_INT, &p)
    }

    /// COLLISION.
    pub fn collision(&mut self, c: &Collision) -> Vec<u8> {
        let mut p = [0u8; 19];
        p[0..4].copy_from_slice(&c.id.to_le_bytes());
        p[4..8].copy_from_slice(&c.time_to_minimum_delta_s.to_le_bytes());
        p[8..12].copy_from_slice(&c.altitude_minimum_delta_m.to_le_bytes());
        p[12..16].copy_from_slice(&c.horizontal_minimum_delta_m.to_le_bytes());
        p[16] = c.src;
        p[17] = c.action;
        p[18] = c.threat_level;
        self.frame(COLLISION, &p)
    }

    /// GLOBAL_POSITION_INT (for tests and simulators that play an autopilot).
    pub fn global_position(&mut self, g: &GlobalPosition) -> Vec<u8> {
        let mut p = [0u8; 28];
        p[0..4].copy_from_slice(&g.time_boot_ms.to_le_bytes());
        p[4..8].copy_from_slice(&((g.lat_deg * 1e7).round() as i32).to_le_bytes());
        p[8..12].copy_from_slice(&((g.lon_deg * 1e7).round() as i32).to_le_bytes());
        p[12..16].copy_from_slice(&((g.alt_msl_m * 1e3).round() as i32).to_le_bytes());
        p[16..20].copy_from_slice(&((g.alt_msl_m * 1e3).round() as i32).to_le_bytes());
        let v = g.vel_neu_m_s;
        for (k, x) in [v[0], v[1], -v[2]].into_iter().enumerate() {
            p[20 + 2 * k..22 + 2 * k].copy_from_slice(&((x * 100.0).round() as i16).to_le_bytes());
        }
        p[26..28].copy_from_slice(&u16::MAX.to_le_bytes());
        self.frame(GLOBAL_POSITION_INT, &p)
    }

    /// ADSB_VEHICLE with every field of `u` that is present marked valid.
    pub fn adsb_vehicle(&mut self, u: &Update, emitter_type: u8) -> Vec<u8> {
        let mut p = [0u8; 38];
        let mut fl = 0u16;
        p[0..4].copy_from_slice(&u.icao.to_le_bytes());
        if let Some((lat, lon)) = u.lat_lon_deg {
            fl |= flags::VALID_COORDS;
            p[4..8].copy_from_slice(&((lat * 1e7).round() as i32).to_le_bytes());
            p[8..12].copy_from_slice(&((lon * 1e7).round() as i32).to_le_bytes());
        }
        if let Some(a) = u.altitude_m {
            fl |= flags::VALID_ALTITUDE;
            p[12..16].copy_from_slice(&((a * 1e3).round() as i32).to_le_bytes());
            p[26] = u8::from(u.altitude_is_geometric);
        }
        if let Some(t) = u.track_rad {
            fl |= flags::VALID_HEADING;
            let cdeg = (t.to_degrees() * 100.0).round().rem_euclid(36_000.0) as u16;
            p[16..18].copy_from_slice(&cdeg.to_le_bytes());
        }
        if let Some(gs) = u.ground_speed_m_s {
            fl |= flags::VALID_VELOCITY;
            p[18..20].copy_from_slice(&((gs * 100.0).round() as u16).to_le_bytes());
        }
        if let Some(vr) = u.vertical_rate_m_s {
            fl |= flags::VERTICAL_VELOCITY_VALID;
            p[20..22].copy_from_slice(&((vr * 100.0).round() as i16).to_le_bytes());
        }
        if let Some(c) = &u.callsign {
            fl |= flags::VALID_CALLSIGN;
            let n = c.len().min(8);
            p[27..27 + n].copy_from_slice(&c.as_bytes()[..n]);
        }
        p[22..24].copy_from_slice(&fl.to_le_bytes());
        p[36] = emitter_type;
        self.frame(ADSB_VEHICLE, &p)
    }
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
        // A v2 ATTITUDE (id 30) frame with an arbitrary checksum, then garbage forever.
        let mut p = Parser::new();
        let mut attitude = vec![STX_V2, 4, 0, 0, 0, 1, 1, 30, 0, 0, 1, 2, 3, 4, 0xaa, 0xbb];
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
}

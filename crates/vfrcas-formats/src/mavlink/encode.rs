//! Messages to v2 frames: the encoder, and the guidance setpoint it writes.

use super::*;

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

    /// GLOBAL_POSITION_INT (for tests and simulators that play an autopilot), with the
    /// altitude as the relative altitude too and the heading unknown.
    pub fn global_position(&mut self, g: &GlobalPosition) -> Vec<u8> {
        let x = GlobalPositionExtra {
            relative_alt_m: g.alt_msl_m,
            heading_deg: None,
        };
        self.global_position_with(g, &x)
    }

    /// GLOBAL_POSITION_INT with its relative altitude and heading (`None`: UINT16_MAX,
    /// unknown).
    pub fn global_position_with(&mut self, g: &GlobalPosition, x: &GlobalPositionExtra) -> Vec<u8> {
        let mut p = [0u8; 28];
        p[0..4].copy_from_slice(&g.time_boot_ms.to_le_bytes());
        p[4..8].copy_from_slice(&((g.lat_deg * 1e7).round() as i32).to_le_bytes());
        p[8..12].copy_from_slice(&((g.lon_deg * 1e7).round() as i32).to_le_bytes());
        p[12..16].copy_from_slice(&((g.alt_msl_m * 1e3).round() as i32).to_le_bytes());
        p[16..20].copy_from_slice(&((x.relative_alt_m * 1e3).round() as i32).to_le_bytes());
        let v = g.vel_neu_m_s;
        for (k, x) in [v[0], v[1], -v[2]].into_iter().enumerate() {
            p[20 + 2 * k..22 + 2 * k].copy_from_slice(&((x * 100.0).round() as i16).to_le_bytes());
        }
        let hdg = x.heading_deg.map_or(u16::MAX, |h| {
            (h * 100.0).round().rem_euclid(36_000.0) as u16
        });
        p[26..28].copy_from_slice(&hdg.to_le_bytes());
        self.frame(GLOBAL_POSITION_INT, &p)
    }

    /// ADSB_VEHICLE with every field of `u` that is present marked valid.
    pub fn adsb_vehicle(&mut self, u: &Update, emitter_type: u8) -> Vec<u8> {
        self.adsb_vehicle_flagged(u, emitter_type, 0)
    }

    /// [`Encoder::adsb_vehicle`] with `extra_flags` (ADSB_FLAGS, e.g. SIMULATED = 0x40) set too.
    pub fn adsb_vehicle_flagged(
        &mut self,
        u: &Update,
        emitter_type: u8,
        extra_flags: u16,
    ) -> Vec<u8> {
        let mut p = [0u8; 38];
        let mut fl = extra_flags;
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

    /// HEARTBEAT of an autopilot (for tests and simulators that play one): `mav_type`
    /// (MAV_TYPE, e.g. 1 fixed wing), `autopilot` (MAV_AUTOPILOT, e.g. 3 ArduPilotMega),
    /// `base_mode` (MAV_MODE_FLAG bits), `custom_mode` (the autopilot's mode number);
    /// MAV_STATE_ACTIVE, MAVLink version 3.
    pub fn heartbeat_of(
        &mut self,
        mav_type: u8,
        autopilot: u8,
        base_mode: u8,
        custom_mode: u32,
    ) -> Vec<u8> {
        let mut p = [0u8; 9];
        p[0..4].copy_from_slice(&custom_mode.to_le_bytes());
        p[4] = mav_type;
        p[5] = autopilot;
        p[6] = base_mode;
        p[7] = 4;
        p[8] = 3;
        self.frame(HEARTBEAT, &p)
    }

    /// GPS_RAW_INT (base fields; the extension fields are sent as zero, i.e. not sent).
    pub fn gps_raw(&mut self, g: &GpsRaw) -> Vec<u8> {
        let mut p = [0u8; 30];
        let or_max = |x: Option<f64>| x.map_or(u16::MAX, |v| (v * 100.0).round() as u16);
        p[0..8].copy_from_slice(&g.time_usec.to_le_bytes());
        p[8..12].copy_from_slice(&((g.lat_deg * 1e7).round() as i32).to_le_bytes());
        p[12..16].copy_from_slice(&((g.lon_deg * 1e7).round() as i32).to_le_bytes());
        p[16..20].copy_from_slice(&((g.alt_msl_m * 1e3).round() as i32).to_le_bytes());
        p[20..22].copy_from_slice(&or_max(g.eph).to_le_bytes());
        p[22..24].copy_from_slice(&or_max(g.epv).to_le_bytes());
        p[24..26].copy_from_slice(&or_max(g.ground_speed_m_s).to_le_bytes());
        let cog = g.course_deg.map_or(u16::MAX, |c| {
            (c * 100.0).round().rem_euclid(36_000.0) as u16
        });
        p[26..28].copy_from_slice(&cog.to_le_bytes());
        p[28] = g.fix_type;
        p[29] = g.satellites_visible.unwrap_or(u8::MAX);
        self.frame(GPS_RAW_INT, &p)
    }

    /// ATTITUDE.
    pub fn attitude(&mut self, a: &Attitude) -> Vec<u8> {
        let mut p = [0u8; 28];
        p[0..4].copy_from_slice(&a.time_boot_ms.to_le_bytes());
        let v = [
            a.roll_rad,
            a.pitch_rad,
            a.yaw_rad,
            a.rollspeed_rad_s,
            a.pitchspeed_rad_s,
            a.yawspeed_rad_s,
        ];
        for (k, x) in v.into_iter().enumerate() {
            p[4 + 4 * k..8 + 4 * k].copy_from_slice(&x.to_le_bytes());
        }
        self.frame(ATTITUDE, &p)
    }

    /// VFR_HUD.
    pub fn vfr_hud(&mut self, h: &VfrHud) -> Vec<u8> {
        let mut p = [0u8; 20];
        let v = [h.airspeed_m_s, h.groundspeed_m_s, h.alt_m, h.climb_m_s];
        for (k, x) in v.into_iter().enumerate() {
            p[4 * k..4 + 4 * k].copy_from_slice(&x.to_le_bytes());
        }
        p[16..18].copy_from_slice(&h.heading_deg.to_le_bytes());
        p[18..20].copy_from_slice(&h.throttle_pct.to_le_bytes());
        self.frame(VFR_HUD, &p)
    }

    /// COMMAND_INT.
    pub fn command_int(&mut self, c: &CommandInt) -> Vec<u8> {
        let mut p = [0u8; 35];
        for (k, x) in c.params.into_iter().enumerate() {
            p[4 * k..4 + 4 * k].copy_from_slice(&x.to_le_bytes());
        }
        p[16..20].copy_from_slice(&c.x.to_le_bytes());
        p[20..24].copy_from_slice(&c.y.to_le_bytes());
        p[24..28].copy_from_slice(&c.z.to_le_bytes());
        p[28..30].copy_from_slice(&c.command.to_le_bytes());
        p[30] = c.target_system;
        p[31] = c.target_component;
        p[32] = c.frame;
        p[33] = c.current;
        p[34] = c.autocontinue;
        self.frame(COMMAND_INT, &p)
    }

    /// COMMAND_LONG.
    pub fn command_long(&mut self, c: &CommandLong) -> Vec<u8> {
        let mut p = [0u8; 33];
        for (k, x) in c.params.into_iter().enumerate() {
            p[4 * k..4 + 4 * k].copy_from_slice(&x.to_le_bytes());
        }
        p[28..30].copy_from_slice(&c.command.to_le_bytes());
        p[30] = c.target_system;
        p[31] = c.target_component;
        p[32] = c.confirmation;
        self.frame(COMMAND_LONG, &p)
    }

    /// COMMAND_ACK (with its extension fields).
    pub fn command_ack(&mut self, a: &CommandAck) -> Vec<u8> {
        let mut p = [0u8; 10];
        p[0..2].copy_from_slice(&a.command.to_le_bytes());
        p[2] = a.result;
        p[3] = a.progress;
        p[4..8].copy_from_slice(&a.result_param2.to_le_bytes());
        p[8] = a.target_system;
        p[9] = a.target_component;
        self.frame(COMMAND_ACK, &p)
    }
}

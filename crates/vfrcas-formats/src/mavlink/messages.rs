//! The messages vfrcas reads and writes, decoded, and the frame that carries them.

use super::*;

/// The ownship's position and velocity, from GLOBAL_POSITION_INT. The message's other
/// fields are in [`GlobalPositionExtra`] ([`Frame::global_position_extra`]).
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

/// The fields of GLOBAL_POSITION_INT that [`GlobalPosition`] does not carry (kept apart so
/// that code building a `GlobalPosition` literal compiles unchanged).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GlobalPositionExtra {
    /// Altitude above the home position (`relative_alt`), m.
    pub relative_alt_m: f64,
    /// Vehicle heading (yaw angle, `hdg`), degrees in [0, 360); `None` when the message says
    /// unknown (UINT16_MAX) or sends a value of 360 degrees or more.
    pub heading_deg: Option<f64>,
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
    /// ADSB_FLAGS, as received.
    pub flags: u16,
    /// ADSB_FLAGS_SIMULATED (0x40): the report is of a simulated aircraft.
    pub simulated: bool,
    /// ADSB_FLAGS_BARO_VALID (0x100): the barometric altitude is valid.
    pub baro_valid: bool,
    /// ADSB_FLAGS_SOURCE_UAT (0x8000): heard on UAT (978 MHz) rather than 1090ES.
    pub source_uat: bool,
    /// The squawk code as the message carries it, when ADSB_FLAGS_VALID_SQUAWK (0x20) is set.
    pub squawk: Option<u16>,
}

/// A STATUSTEXT message.
#[derive(Clone, Debug, PartialEq)]
pub struct StatusText {
    /// MAV_SEVERITY (0 emergency … 7 debug).
    pub severity: u8,
    /// The text (at most 50 bytes).
    pub text: String,
}

/// GPS_RAW_INT: a GNSS receiver's raw fix (not the autopilot's estimate).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GpsRaw {
    /// Timestamp (UNIX epoch or since boot), µs.
    pub time_usec: u64,
    /// GPS_FIX_TYPE (0 no GPS, 1 no fix, 2 2D, 3 3D, 4 DGPS, 5 RTK float, 6 RTK fixed, ...).
    pub fix_type: u8,
    /// Latitude (WGS84), degrees.
    pub lat_deg: f64,
    /// Longitude (WGS84), degrees.
    pub lon_deg: f64,
    /// Altitude above mean sea level, m.
    pub alt_msl_m: f64,
    /// Horizontal dilution of position (dimensionless; the message's `eph` / 100), `None` if
    /// unknown.
    pub eph: Option<f64>,
    /// Vertical dilution of position (dimensionless; `epv` / 100), `None` if unknown.
    pub epv: Option<f64>,
    /// Ground speed, m/s, `None` if unknown.
    pub ground_speed_m_s: Option<f64>,
    /// Course over ground, degrees in [0, 360), `None` if unknown.
    pub course_deg: Option<f64>,
    /// Satellites visible, `None` if unknown.
    pub satellites_visible: Option<u8>,
}

/// ATTITUDE: Euler angles (aeronautical frame, FRD body) and body rates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Attitude {
    /// Time since boot, ms.
    pub time_boot_ms: u32,
    /// Roll angle (-π..π), rad.
    pub roll_rad: f32,
    /// Pitch angle (-π..π), rad.
    pub pitch_rad: f32,
    /// Yaw angle (-π..π), rad.
    pub yaw_rad: f32,
    /// Roll rate, rad/s.
    pub rollspeed_rad_s: f32,
    /// Pitch rate, rad/s.
    pub pitchspeed_rad_s: f32,
    /// Yaw rate, rad/s.
    pub yawspeed_rad_s: f32,
}

/// VFR_HUD: what a head-up display shows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VfrHud {
    /// Airspeed (typically indicated), m/s.
    pub airspeed_m_s: f32,
    /// Ground speed, m/s.
    pub groundspeed_m_s: f32,
    /// Heading (yaw angle), degrees, 0..360 (0 north).
    pub heading_deg: i16,
    /// Throttle setting, percent (0..100).
    pub throttle_pct: u16,
    /// Altitude above mean sea level, m.
    pub alt_m: f32,
    /// Climb rate, m/s.
    pub climb_m_s: f32,
}

/// COMMAND_INT: a MAV_CMD with its position as scaled integers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CommandInt {
    /// Target system.
    pub target_system: u8,
    /// Target component.
    pub target_component: u8,
    /// MAV_FRAME of x, y, z.
    pub frame: u8,
    /// MAV_CMD.
    pub command: u16,
    /// Unused (0) outside missions.
    pub current: u8,
    /// Unused (0) outside missions.
    pub autocontinue: u8,
    /// Parameters 1-4 (meaning per MAV_CMD).
    pub params: [f32; 4],
    /// Parameter 5: latitude, degrees × 10⁷ (or local x, m × 10⁴, per the frame).
    pub x: i32,
    /// Parameter 6: longitude, degrees × 10⁷ (or local y, m × 10⁴).
    pub y: i32,
    /// Parameter 7: altitude, m (frame-dependent).
    pub z: f32,
}

/// COMMAND_LONG: a MAV_CMD with seven float parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CommandLong {
    /// Target system.
    pub target_system: u8,
    /// Target component.
    pub target_component: u8,
    /// MAV_CMD.
    pub command: u16,
    /// 0 the first time, then incremented on each retransmission.
    pub confirmation: u8,
    /// Parameters 1-7 (meaning per MAV_CMD).
    pub params: [f32; 7],
}

/// COMMAND_ACK: the answer to a command.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CommandAck {
    /// MAV_CMD being answered.
    pub command: u16,
    /// MAV_RESULT (0 accepted, 1 temporarily rejected, 2 denied, 3 unsupported, 4 failed,
    /// 5 in progress, 6 cancelled).
    pub result: u8,
    /// Extension: progress, percent (255 unknown), with MAV_RESULT_IN_PROGRESS.
    pub progress: u8,
    /// Extension: additional result information (per command).
    pub result_param2: i32,
    /// Extension: the system that sent the command (0 unknown).
    pub target_system: u8,
    /// Extension: the component that sent the command (0 unknown).
    pub target_component: u8,
}

/// A decoded message.
#[derive(Clone, Debug, PartialEq)]
pub enum Message {
    /// HEARTBEAT.
    Heartbeat {
        /// MAV_TYPE.
        mav_type: u8,
        /// MAV_AUTOPILOT.
        autopilot: u8,
        /// MAV_MODE_FLAG bits (e.g. 0x80 armed, 0x01 custom mode enabled).
        base_mode: u8,
        /// Autopilot-specific flight mode (e.g. ArduPlane's 15 GUIDED).
        custom_mode: u32,
        /// MAV_STATE (3 standby, 4 active, 5 critical, ...).
        system_status: u8,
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
    /// GPS_RAW_INT.
    GpsRaw(GpsRaw),
    /// ATTITUDE.
    Attitude(Attitude),
    /// VFR_HUD.
    VfrHud(VfrHud),
    /// COMMAND_INT.
    CommandInt(CommandInt),
    /// COMMAND_LONG.
    CommandLong(CommandLong),
    /// COMMAND_ACK.
    CommandAck(CommandAck),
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

/// The MAVLink wire version of a frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Version {
    /// MAVLink 1 (STX 0xFE, 8-bit message ids, no signing).
    V1,
    /// MAVLink 2 (STX 0xFD).
    V2,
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
    /// The wire version the frame came in (answer a peer in the version it speaks).
    pub version: Version,
    /// The signature block, if the frame was signed (v2 only).
    pub signature: Option<Signature>,
    /// The message id.
    pub msg_id: u32,
    /// The payload: as received, with v2's truncated trailing zeros restored up to the known
    /// length, and any longer tail (extension fields this codec does not know) kept.
    pub payload: Vec<u8>,
}

impl Frame {
    /// Whether the frame carried a signature (checked or not: see [`Signature::verified`]).
    pub fn is_signed(&self) -> bool {
        self.signature.is_some()
    }

    /// GLOBAL_POSITION_INT's relative altitude and heading, for a frame of that message.
    pub fn global_position_extra(&self) -> Option<GlobalPositionExtra> {
        if self.msg_id != GLOBAL_POSITION_INT || self.payload.len() < 28 {
            return None;
        }
        let p = &self.payload;
        let hdg = u16_at(p, 26);
        Some(GlobalPositionExtra {
            relative_alt_m: i32_at(p, 16) as f64 * 1e-3,
            heading_deg: (hdg < 36_000).then_some(hdg as f64 * 0.01),
        })
    }
}

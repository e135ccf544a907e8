//! Payloads to messages: the field layouts of the common dialect.

use super::*;
use vfrcas_core::class::AircraftClass;

pub(super) fn u16_at(p: &[u8], i: usize) -> u16 {
    u16::from_le_bytes([p[i], p[i + 1]])
}
pub(super) fn i16_at(p: &[u8], i: usize) -> i16 {
    i16::from_le_bytes([p[i], p[i + 1]])
}
pub(super) fn u32_at(p: &[u8], i: usize) -> u32 {
    u32::from_le_bytes([p[i], p[i + 1], p[i + 2], p[i + 3]])
}
pub(super) fn i32_at(p: &[u8], i: usize) -> i32 {
    i32::from_le_bytes([p[i], p[i + 1], p[i + 2], p[i + 3]])
}
pub(super) fn f32_at(p: &[u8], i: usize) -> f32 {
    f32::from_le_bytes([p[i], p[i + 1], p[i + 2], p[i + 3]])
}
pub(super) fn u64_at(p: &[u8], i: usize) -> u64 {
    let mut b = [0u8; 8];
    b.copy_from_slice(&p[i..i + 8]);
    u64::from_le_bytes(b)
}
pub(super) fn f32s<const N: usize>(p: &[u8], at: usize) -> [f32; N] {
    std::array::from_fn(|k| f32_at(p, at + 4 * k))
}
/// `Err` naming the first of `named` that is NaN or infinite.
pub(super) fn finite(named: &[(&str, f32)]) -> Result<(), String> {
    match named.iter().find(|(_, x)| !x.is_finite()) {
        Some((name, x)) => Err(format!("{name} is {x}")),
        None => Ok(()),
    }
}

pub(super) fn text(bytes: &[u8]) -> String {
    let end = bytes.iter().position(|&b| b == 0).unwrap_or(bytes.len());
    String::from_utf8_lossy(&bytes[..end]).trim().to_string()
}

pub(super) fn lat_lon(lat_e7: i32, lon_e7: i32) -> Result<(f64, f64), String> {
    let (lat, lon) = (lat_e7 as f64 * 1e-7, lon_e7 as f64 * 1e-7);
    if !(-90.0..=90.0).contains(&lat) || !(-180.0..=180.0).contains(&lon) {
        return Err(format!("position {lat} deg, {lon} deg is not on the earth"));
    }
    Ok((lat, lon))
}

/// ADSB_FLAGS bits.
pub mod flags {
    /// Latitude and longitude are valid.
    pub const VALID_COORDS: u16 = 1;
    /// The altitude is valid.
    pub const VALID_ALTITUDE: u16 = 2;
    /// The heading (track) is valid.
    pub const VALID_HEADING: u16 = 4;
    /// The horizontal velocity is valid.
    pub const VALID_VELOCITY: u16 = 8;
    /// The callsign is valid.
    pub const VALID_CALLSIGN: u16 = 16;
    /// The squawk is valid.
    pub const VALID_SQUAWK: u16 = 32;
    /// The report is of a simulated aircraft.
    pub const SIMULATED: u16 = 64;
    /// The vertical velocity is valid.
    pub const VERTICAL_VELOCITY_VALID: u16 = 128;
    /// The barometric altitude is valid.
    pub const BARO_VALID: u16 = 256;
    /// Heard on UAT (978 MHz).
    pub const SOURCE_UAT: u16 = 32768;
}

/// The rules-of-the-air category of an ADSB_EMITTER_TYPE, through its class
/// ([`AircraftClass::category`]): 9 glider, 10 lighter than air (taken as a balloon, to which
/// everyone gives way, rather than an airship), 12 ultralight and the powered types as
/// powered; no information, parachutes, UAVs, space vehicles, surface emitters and obstacles
/// give `None` (the track table treats an unknown category as powered).
pub fn emitter_category(emitter_type: u8) -> Option<Category> {
    AircraftClass::from_mavlink(emitter_type).and_then(AircraftClass::category)
}

pub(super) fn decode(msg_id: u32, p: &[u8]) -> Result<Message, String> {
    Ok(match msg_id {
        HEARTBEAT => Message::Heartbeat {
            custom_mode: u32_at(p, 0),
            mav_type: p[4],
            autopilot: p[5],
            base_mode: p[6],
            system_status: p[7],
        },
        GPS_RAW_INT => {
            let (lat_deg, lon_deg) = lat_lon(i32_at(p, 8), i32_at(p, 12))?;
            let known = |x: u16| (x != u16::MAX).then_some(x);
            let cog = known(u16_at(p, 26));
            if let Some(c) = cog.filter(|&c| c >= 36_000) {
                return Err(format!("course over ground {c} cdeg is not below 36000"));
            }
            Message::GpsRaw(GpsRaw {
                time_usec: u64_at(p, 0),
                fix_type: p[28],
                lat_deg,
                lon_deg,
                alt_msl_m: i32_at(p, 16) as f64 * 1e-3,
                eph: known(u16_at(p, 20)).map(|x| x as f64 * 0.01),
                epv: known(u16_at(p, 22)).map(|x| x as f64 * 0.01),
                ground_speed_m_s: known(u16_at(p, 24)).map(|x| x as f64 * 0.01),
                course_deg: cog.map(|x| x as f64 * 0.01),
                satellites_visible: (p[29] != u8::MAX).then_some(p[29]),
            })
        }
        ATTITUDE => {
            let [roll_rad, pitch_rad, yaw_rad, rollspeed_rad_s, pitchspeed_rad_s, yawspeed_rad_s] =
                f32s::<6>(p, 4);
            finite(&[
                ("roll", roll_rad),
                ("pitch", pitch_rad),
                ("yaw", yaw_rad),
                ("rollspeed", rollspeed_rad_s),
                ("pitchspeed", pitchspeed_rad_s),
                ("yawspeed", yawspeed_rad_s),
            ])?;
            Message::Attitude(Attitude {
                time_boot_ms: u32_at(p, 0),
                roll_rad,
                pitch_rad,
                yaw_rad,
                rollspeed_rad_s,
                pitchspeed_rad_s,
                yawspeed_rad_s,
            })
        }
        VFR_HUD => {
            let [airspeed_m_s, groundspeed_m_s, alt_m, climb_m_s] = f32s::<4>(p, 0);
            finite(&[
                ("airspeed", airspeed_m_s),
                ("groundspeed", groundspeed_m_s),
                ("alt", alt_m),
                ("climb", climb_m_s),
            ])?;
            Message::VfrHud(VfrHud {
                airspeed_m_s,
                groundspeed_m_s,
                alt_m,
                climb_m_s,
                heading_deg: i16_at(p, 16),
                throttle_pct: u16_at(p, 18),
            })
        }
        // Command parameters are passed on as sent: NaN is a legitimate "no value" there.
        COMMAND_INT => Message::CommandInt(CommandInt {
            params: f32s::<4>(p, 0),
            x: i32_at(p, 16),
            y: i32_at(p, 20),
            z: f32_at(p, 24),
            command: u16_at(p, 28),
            target_system: p[30],
            target_component: p[31],
            frame: p[32],
            current: p[33],
            autocontinue: p[34],
        }),
        COMMAND_LONG => Message::CommandLong(CommandLong {
            params: f32s::<7>(p, 0),
            command: u16_at(p, 28),
            target_system: p[30],
            target_component: p[31],
            confirmation: p[32],
        }),
        COMMAND_ACK => Message::CommandAck(CommandAck {
            command: u16_at(p, 0),
            result: p[2],
            progress: p[3],
            result_param2: i32_at(p, 4),
            target_system: p[8],
            target_component: p[9],
        }),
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
            update.class = AircraftClass::from_mavlink(p[36]);
            update.category = update.class.and_then(AircraftClass::category);
            Message::AdsbVehicle(AdsbVehicle {
                update,
                emitter_type: p[36],
                tslc_s: p[37],
                flags: fl,
                simulated: has(flags::SIMULATED),
                baro_valid: has(flags::BARO_VALID),
                source_uat: has(flags::SOURCE_UAT),
                squawk: has(flags::VALID_SQUAWK).then(|| u16_at(p, 24)),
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
        _ => return Err(format!("message {msg_id} is not decoded by this codec")),
    })
}

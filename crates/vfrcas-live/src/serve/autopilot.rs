//! Which guidance message the served autopilot flies, chosen by what its HEARTBEAT announces
//! (MAV_AUTOPILOT, MAV_TYPE and the flight mode in `custom_mode`), and the message itself.
//!
//! What was checked, in the autopilots' published MAVLink handling (ArduPilot master of 2025:
//! `ArduPlane/GCS_MAVLink_Plane.cpp`, `ArduPlane/mode_guided.cpp`,
//! `ArduCopter/GCS_MAVLink_Copter.cpp`, `Rover/GCS_MAVLink_Rover.cpp`,
//! `libraries/GCS_MAVLink/GCS_Common.cpp`; PX4 `mavlink_receiver.cpp`,
//! `navigator_main.cpp`, `FixedwingPositionControl.cpp`, `px4_custom_mode.h`):
//!
//! | autopilot | vehicle | mode | vfrcas sends |
//! |---|---|---|---|
//! | ArduPilot | Plane | GUIDED (15) | COMMAND_INT MAV_CMD_GUIDED_CHANGE_HEADING (43002): course over ground, the lateral acceleration of the DMS's bank limit |
//! | ArduPilot | Plane | other | COMMAND_INT MAV_CMD_DO_REPOSITION (192) with the change-mode flag, a point far ahead on the commanded course (Plane takes it into GUIDED; the next HEARTBEAT shows it) |
//! | ArduPilot | Copter, Rover, boat | GUIDED (4 / 15) | SET_POSITION_TARGET_GLOBAL_INT: velocity only for a hovering ownship's move, position and velocity for a turn |
//! | ArduPilot | Copter, Rover, boat | other | DO_REPOSITION with the change-mode flag first |
//! | PX4 | any | OFFBOARD | SET_POSITION_TARGET_GLOBAL_INT (position and velocity; velocity only for a hovering multicopter) |
//! | PX4 | any | other | DO_REPOSITION with param2 = 1 (newer PX4 refuses it otherwise) |
//! | ArduPilot, PX4 | any | disarmed | nothing: an aircraft on the ground is not guided |
//! | ArduPilot, PX4 | any | a pilot's (MANUAL, STABILIZE, FBWA, ALT_HOLD, POSCTL, ...) | nothing: the advisories are the pilot's ([`Vehicle::flies_itself`]) |
//! | another autopilot, or none heard | | | SET_POSITION_TARGET_GLOBAL_INT, position and velocity |
//!
//! ArduPlane's SET_POSITION_TARGET_GLOBAL_INT uses only the altitude, so it is never sent to
//! a Plane for lateral guidance; DO_REPOSITION goes as COMMAND_INT because ArduPilot answers it
//! as COMMAND_LONG with MAV_RESULT_COMMAND_INT_ONLY. Altitudes are above mean sea level
//! (MAV_FRAME_GLOBAL_INT), which both autopilots read as such. A guided Plane circles its
//! target once it is near, so the reposition point is at least 20 s of flight or 200 m ahead
//! and is sent again every second. When the manoeuvre is over and the autopilot was taken into
//! its guided mode by vfrcas, MAV_CMD_DO_SET_MODE gives it back its previous mode.

use vfrcas_core::geometry::heading_unit;
use vfrcas_core::traffic::AircraftState;
use vfrcas_formats::mavlink::{self, CommandInt, CommandLong, PositionTarget};

use crate::frame::{Centred, Frame, Local};
use crate::geodesy::Geodetic;

/// MAV_AUTOPILOT_ARDUPILOTMEGA.
pub const MAV_AUTOPILOT_ARDUPILOT: u8 = 3;
/// MAV_AUTOPILOT_PX4.
pub const MAV_AUTOPILOT_PX4: u8 = 12;
/// MAV_CMD_DO_REPOSITION.
pub const MAV_CMD_DO_REPOSITION: u16 = 192;
/// MAV_CMD_DO_SET_MODE.
pub const MAV_CMD_DO_SET_MODE: u16 = 176;
/// MAV_CMD_GUIDED_CHANGE_HEADING (ArduPilot dialect).
pub const MAV_CMD_GUIDED_CHANGE_HEADING: u16 = 43002;
/// MAV_CMD_SET_MESSAGE_INTERVAL.
pub const MAV_CMD_SET_MESSAGE_INTERVAL: u16 = 511;
/// POSITION_TARGET_TYPEMASK of a velocity-only target: position (bits 0-2), acceleration
/// (6-8) and yaw (10) ignored; velocity and yaw rate used.
pub const VELOCITY_TYPE_MASK: u16 = 0b0000_0101_1100_0111;
/// The reposition point is at least this far ahead, m (3 x ArduPlane's 60 m WP_LOITER_RAD,
/// rounded up).
pub const REPOSITION_MIN_AHEAD_M: f64 = 200.0;
/// ... and at least this many seconds of flight ahead, s.
pub const REPOSITION_AHEAD_S: f64 = 20.0;

/// The autopilot software.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Autopilot {
    /// ArduPilot (MAV_AUTOPILOT 3).
    ArduPilot,
    /// PX4 (MAV_AUTOPILOT 12).
    Px4,
    /// Another MAV_AUTOPILOT value.
    Other(u8),
}

/// The kind of vehicle, from MAV_TYPE.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Airframe {
    /// MAV_TYPE_FIXED_WING (1).
    FixedWing,
    /// A multirotor or a helicopter (2, 3, 4, 13, 14, 15, 29, 35): it can hover.
    Rotorcraft,
    /// A VTOL (19-25), flown as a fixed wing (ArduPilot's QuadPlane in its fixed-wing modes).
    Vtol,
    /// A ground rover (10) or a surface boat (11).
    Surface,
    /// Another MAV_TYPE value.
    Other(u8),
}

impl Airframe {
    /// From MAV_TYPE.
    pub fn from_mav_type(mav_type: u8) -> Self {
        match mav_type {
            1 => Airframe::FixedWing,
            // quad, coaxial, helicopter, hexa, octo, tri, dodeca, deca
            2 | 3 | 4 | 13 | 14 | 15 | 29 | 35 => Airframe::Rotorcraft,
            19..=25 => Airframe::Vtol,
            10 | 11 => Airframe::Surface,
            other => Airframe::Other(other),
        }
    }

    /// It can hover: its resolutions are moves (dms/hover.rs).
    pub fn can_hover(self) -> bool {
        self == Airframe::Rotorcraft
    }
}

/// What the served autopilot's HEARTBEAT says.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Vehicle {
    /// The autopilot software.
    pub autopilot: Autopilot,
    /// The vehicle.
    pub airframe: Airframe,
    /// The flight mode (`custom_mode`).
    pub custom_mode: u32,
    /// Armed (MAV_MODE_FLAG_SAFETY_ARMED in `base_mode`).
    pub armed: bool,
}

/// PX4's custom mode of OFFBOARD: main mode 6 in bits 16-23.
const PX4_OFFBOARD: u32 = 6 << 16;

impl Vehicle {
    /// From a HEARTBEAT's MAV_TYPE, MAV_AUTOPILOT, `base_mode` and `custom_mode`; `None` for a
    /// HEARTBEAT that is not an autopilot's (a ground station, MAV_AUTOPILOT_INVALID = 8).
    pub fn from_heartbeat(
        mav_type: u8,
        autopilot: u8,
        base_mode: u8,
        custom_mode: u32,
    ) -> Option<Self> {
        if autopilot == 8 {
            return None;
        }
        Some(Self {
            autopilot: match autopilot {
                MAV_AUTOPILOT_ARDUPILOT => Autopilot::ArduPilot,
                MAV_AUTOPILOT_PX4 => Autopilot::Px4,
                other => Autopilot::Other(other),
            },
            airframe: Airframe::from_mav_type(mav_type),
            custom_mode,
            armed: base_mode & 0x80 != 0,
        })
    }

    /// The custom mode in which it flies external guidance: ArduPlane and ArduRover GUIDED
    /// (15), ArduCopter GUIDED (4), PX4 OFFBOARD; `None` for other autopilots.
    pub fn guided_mode(&self) -> Option<u32> {
        match (self.autopilot, self.airframe) {
            (Autopilot::ArduPilot, Airframe::Rotorcraft) => Some(4),
            (Autopilot::ArduPilot, _) => Some(15),
            (Autopilot::Px4, _) => Some(PX4_OFFBOARD),
            (Autopilot::Other(_), _) => None,
        }
    }

    /// It is in its guided mode now.
    pub fn in_guided(&self) -> bool {
        match self.autopilot {
            // PX4: the main mode only (the sub mode is 0 in OFFBOARD)
            Autopilot::Px4 => self.custom_mode & 0x00ff_0000 == PX4_OFFBOARD,
            _ => self.guided_mode() == Some(self.custom_mode),
        }
    }

    /// It flies itself in its present mode (a mission, a loiter, a return, its guided mode),
    /// rather than a pilot's sticks, and not its own avoidance: only then is it taken into its
    /// guided mode. ArduPlane: CIRCLE, AUTO, RTL, LOITER, GUIDED (1, 10, 11, 12, 15);
    /// ArduCopter: AUTO, GUIDED, LOITER (position held hands off), RTL, CIRCLE, BRAKE,
    /// SMART_RTL (3, 4, 5, 6, 7, 17, 21); ArduRover: HOLD, LOITER, AUTO, RTL, SMART_RTL, GUIDED
    /// (4, 5, 10, 11, 12, 15); PX4: AUTO but its ready, take-off, landing, precision landing and
    /// VTOL take-off (sub modes 1, 2, 6, 9, 10), and OFFBOARD. AVOID_ADSB (ArduPlane 14,
    /// ArduCopter 19) is the autopilot's own avoidance, not fought. An ArduPilot or PX4 vehicle
    /// of a type not listed in [`Airframe`] flies nothing of vfrcas's (its mode numbers are not
    /// known). Other autopilots: taken as flying themselves.
    pub fn flies_itself(&self) -> bool {
        let m = self.custom_mode;
        match (self.autopilot, self.airframe) {
            (Autopilot::ArduPilot | Autopilot::Px4, Airframe::Other(_)) => false,
            (Autopilot::ArduPilot, Airframe::Rotorcraft) => {
                matches!(m, 3 | 4 | 5 | 6 | 7 | 17 | 21)
            }
            (Autopilot::ArduPilot, Airframe::Surface) => matches!(m, 4 | 5 | 10 | 11 | 12 | 15),
            (Autopilot::ArduPilot, _) => matches!(m, 1 | 10 | 11 | 12 | 15),
            (Autopilot::Px4, _) => {
                let (main, sub) = ((m >> 16) & 0xff, (m >> 24) & 0xff);
                main == 6 || (main == 4 && !matches!(sub, 1 | 2 | 6 | 9 | 10))
            }
            (Autopilot::Other(_), _) => true,
        }
    }

    /// How it is guided now (see the module's table).
    pub fn route(vehicle: Option<&Vehicle>) -> Route {
        let Some(v) = vehicle else {
            return Route::PositionTarget;
        };
        if !v.armed && matches!(v.autopilot, Autopilot::ArduPilot | Autopilot::Px4) {
            return Route::Disarmed;
        }
        if !v.flies_itself() {
            return Route::PilotFlying;
        }
        match (v.autopilot, v.airframe, v.in_guided()) {
            (Autopilot::ArduPilot, Airframe::FixedWing | Airframe::Vtol, true) => {
                Route::ChangeHeading
            }
            (Autopilot::ArduPilot | Autopilot::Px4, _, false) => Route::Reposition,
            (Autopilot::Other(_), _, _) => Route::PositionTarget,
            _ => Route::PositionTarget,
        }
    }
}

/// The message that carries the guidance.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Route {
    /// SET_POSITION_TARGET_GLOBAL_INT (velocity only for a hovering ownship's move).
    PositionTarget,
    /// COMMAND_INT MAV_CMD_GUIDED_CHANGE_HEADING (ArduPlane in GUIDED).
    ChangeHeading,
    /// COMMAND_INT MAV_CMD_DO_REPOSITION with the change-mode flag.
    Reposition,
    /// Nothing: a pilot flies it (a manual or stabilised mode); the advisories are for the
    /// pilot, and vfrcas does not take the aircraft from them.
    PilotFlying,
    /// Nothing: an ArduPilot or PX4 autopilot that is disarmed (on the ground) is not guided.
    Disarmed,
    /// Nothing: the autopilot's HEARTBEAT, once heard, has not been heard for 3 s.
    NotHeard,
}

impl Route {
    /// How `v` is guided once it is in its guided mode.
    pub fn of_vehicle_in_guided(v: &Vehicle) -> Route {
        let mut guided = *v;
        if let Some(m) = v.guided_mode() {
            guided.custom_mode = m;
        }
        Vehicle::route(Some(&guided))
    }

    /// The name used in the operator's log.
    pub fn name(self) -> &'static str {
        match self {
            Route::PositionTarget => "SET_POSITION_TARGET_GLOBAL_INT",
            Route::ChangeHeading => "COMMAND_INT MAV_CMD_GUIDED_CHANGE_HEADING",
            Route::Reposition => "COMMAND_INT MAV_CMD_DO_REPOSITION",
            Route::PilotFlying => "nothing: a pilot flies it (advisories only)",
            Route::Disarmed => "nothing: disarmed (advisories only)",
            Route::NotHeard => "nothing: the autopilot's HEARTBEAT is not heard",
        }
    }
}

/// One guidance message, ready to encode.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Outgoing {
    /// SET_POSITION_TARGET_GLOBAL_INT.
    PositionTarget(PositionTarget),
    /// COMMAND_INT.
    CommandInt(CommandInt),
    /// COMMAND_LONG.
    CommandLong(CommandLong),
}

/// The point `distance_m` ahead of `reference` (the ownship) along `heading_rad`, at its
/// altitude.
fn ahead(reference: Geodetic, heading_rad: f64, distance_m: f64) -> Geodetic {
    let u = heading_unit(heading_rad);
    Frame::<Centred>::at(reference).to_geodetic(Local::new([
        u.x * distance_m,
        u.y * distance_m,
        reference.alt_m,
    ]))
}

/// MAV_CMD_GUIDED_CHANGE_HEADING: hold the course over ground `heading_rad` (param1 0, param2
/// degrees in [0, 360)), turning with at most `lateral_accel_m_s2` (param3).
pub fn change_heading(heading_rad: f64, lateral_accel_m_s2: f64, target: (u8, u8)) -> CommandInt {
    CommandInt {
        target_system: target.0,
        target_component: target.1,
        frame: mavlink::MAV_FRAME_GLOBAL_INT,
        command: MAV_CMD_GUIDED_CHANGE_HEADING,
        current: 0,
        autocontinue: 0,
        params: [
            0.0,
            {
                // [0, 360): a value just below 360 must not round up to it in f32
                let d = heading_rad.to_degrees().rem_euclid(360.0) as f32;
                if d >= 360.0 {
                    0.0
                } else {
                    d
                }
            },
            lateral_accel_m_s2 as f32,
            0.0,
        ],
        x: 0,
        y: 0,
        z: 0.0,
    }
}

/// MAV_CMD_DO_REPOSITION to `point` (MAV_FRAME_GLOBAL_INT, altitude above MSL), param1 the
/// ground speed (PX4 and ArduRover fly it; -1: the autopilot's default), param2 = 1
/// (MAV_DO_REPOSITION_FLAGS_CHANGE_MODE: into the guided mode), param3 0 (the default loiter
/// radius), param4 NaN (PX4: keep the yaw, so a multicopter's nose, from which its move's side
/// is seen, is not turned north; ArduPlane reads NaN as clockwise).
pub fn reposition(point: Geodetic, ground_speed_m_s: f64, target: (u8, u8)) -> CommandInt {
    CommandInt {
        target_system: target.0,
        target_component: target.1,
        frame: mavlink::MAV_FRAME_GLOBAL_INT,
        command: MAV_CMD_DO_REPOSITION,
        current: 0,
        autocontinue: 0,
        params: [ground_speed_m_s as f32, 1.0, 0.0, f32::NAN],
        x: (point.lat_deg * 1e7).round() as i32,
        y: (point.lon_deg * 1e7).round() as i32,
        z: point.alt_m as f32,
    }
}

/// The reposition point of a manoeuvre: `max(REPOSITION_MIN_AHEAD_M, REPOSITION_AHEAD_S x
/// speed)` ahead along the commanded heading.
pub fn reposition_point(reference: Geodetic, own: &AircraftState, heading_rad: f64) -> Geodetic {
    let d = (own.ground_speed_m_s() * REPOSITION_AHEAD_S).max(REPOSITION_MIN_AHEAD_M);
    ahead(reference, heading_rad, d)
}

/// A velocity-only SET_POSITION_TARGET_GLOBAL_INT: `vel_neu_m_s` (north, east, up) with a zero
/// yaw rate (the nose is held), for a hovering ownship's move.
pub fn velocity_target(
    reference: Geodetic,
    vel_neu_m_s: [f64; 3],
    time_boot_ms: u32,
    target: (u8, u8),
) -> PositionTarget {
    PositionTarget {
        time_boot_ms,
        lat_deg: reference.lat_deg,
        lon_deg: reference.lon_deg,
        alt_m: reference.alt_m,
        vel_ned_m_s: [vel_neu_m_s[0], vel_neu_m_s[1], -vel_neu_m_s[2]],
        yaw_rate_rad_s: 0.0,
        type_mask: VELOCITY_TYPE_MASK,
        target_system: target.0,
        target_component: target.1,
        frame: mavlink::MAV_FRAME_GLOBAL_INT,
    }
}

/// MAV_CMD_DO_SET_MODE back to `custom_mode` (param1 MAV_MODE_FLAG_CUSTOM_MODE_ENABLED; for
/// ArduPilot param2 is the custom mode, for PX4 its main and sub modes are param2 and param3).
pub fn set_mode(vehicle: &Vehicle, custom_mode: u32, target: (u8, u8)) -> CommandLong {
    let params = match vehicle.autopilot {
        Autopilot::Px4 => [
            1.0,
            ((custom_mode >> 16) & 0xff) as f32,
            ((custom_mode >> 24) & 0xff) as f32,
            0.0,
            0.0,
            0.0,
            0.0,
        ],
        _ => [1.0, custom_mode as f32, 0.0, 0.0, 0.0, 0.0, 0.0],
    };
    CommandLong {
        target_system: target.0,
        target_component: target.1,
        command: MAV_CMD_DO_SET_MODE,
        confirmation: 0,
        params,
    }
}

/// MAV_CMD_SET_MESSAGE_INTERVAL: ask for message `msg_id` every `interval_s` (ArduCopter
/// streams nothing by default).
pub fn message_interval(msg_id: u32, interval_s: f64, target: (u8, u8)) -> CommandLong {
    CommandLong {
        target_system: target.0,
        target_component: target.1,
        command: MAV_CMD_SET_MESSAGE_INTERVAL,
        confirmation: 0,
        params: [
            msg_id as f32,
            (interval_s * 1e6) as f32,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
        ],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_route_follows_the_heartbeat() {
        let plane = |mode| Vehicle::from_heartbeat(1, 3, 0x80, mode);
        assert_eq!(Vehicle::route(plane(15).as_ref()), Route::ChangeHeading);
        // MANUAL, FBWA: a pilot flies it
        assert_eq!(Vehicle::route(plane(0).as_ref()), Route::PilotFlying);
        assert_eq!(Vehicle::route(plane(5).as_ref()), Route::PilotFlying);
        // PX4 position control and a PX4 landing
        assert_eq!(
            Vehicle::route(Vehicle::from_heartbeat(2, 12, 0x80, 3 << 16).as_ref()),
            Route::PilotFlying
        );
        assert_eq!(
            Vehicle::route(Vehicle::from_heartbeat(2, 12, 0x80, 0x0604_0000).as_ref()),
            Route::PilotFlying
        );
        // AUTO (10): taken into GUIDED by a reposition first
        assert_eq!(Vehicle::route(plane(10).as_ref()), Route::Reposition);
        let copter = |mode| Vehicle::from_heartbeat(2, 3, 0x80, mode);
        assert_eq!(Vehicle::route(copter(4).as_ref()), Route::PositionTarget);
        assert_eq!(Vehicle::route(copter(3).as_ref()), Route::Reposition);
        assert_eq!(Vehicle::route(copter(2).as_ref()), Route::PilotFlying);
        assert!(copter(4).unwrap().airframe.can_hover());
        let rover = Vehicle::from_heartbeat(10, 3, 0x80, 15);
        assert_eq!(Vehicle::route(rover.as_ref()), Route::PositionTarget);
        let px4 = |t, mode| Vehicle::from_heartbeat(t, 12, 0x80, mode);
        assert_eq!(
            Vehicle::route(px4(1, 6 << 16).as_ref()),
            Route::PositionTarget
        );
        // PX4 Hold (AUTO, LOITER): reposition
        assert_eq!(
            Vehicle::route(px4(2, 0x0304_0000).as_ref()),
            Route::Reposition
        );
        // a ground station's HEARTBEAT is no autopilot's; nothing heard: as before
        assert_eq!(Vehicle::from_heartbeat(6, 8, 0x80, 0), None);
        // disarmed, on the ground: not guided
        assert_eq!(
            Vehicle::route(Vehicle::from_heartbeat(2, 3, 0, 4).as_ref()),
            Route::Disarmed
        );
        assert_eq!(Vehicle::route(None), Route::PositionTarget);
    }

    #[test]
    fn the_commands_carry_the_checked_parameters() {
        let c = change_heading(-std::f64::consts::FRAC_PI_2, 5.0, (1, 1));
        assert_eq!(c.command, 43002);
        assert_eq!(c.params[0], 0.0, "course over ground");
        assert!((c.params[1] - 270.0).abs() < 1e-3);
        let here = Geodetic::new(48.0, 2.0, 1000.0).unwrap();
        let own = AircraftState::new([0.0, 0.0, 1000.0], [25.0, 0.0, 0.0]);
        let p = reposition_point(here, &own, 0.0);
        // 20 s x 25 m/s = 500 m north
        assert!((p.lat_deg - 48.0 - 500.0 / 111_200.0).abs() < 2e-5, "{p:?}");
        let r = reposition(p, -1.0, (1, 1));
        assert_eq!((r.command, r.params[1], r.frame), (192, 1.0, 5));
        assert!(r.params[3].is_nan(), "the yaw kept");
        // just below 360 degrees is sent as 0, never as 360
        let n = change_heading(std::f64::consts::TAU - 1e-9, 5.0, (1, 1));
        assert!((0.0..360.0).contains(&n.params[1]), "{}", n.params[1]);
        assert_eq!(r.z, 1000.0);
        let slow = AircraftState::new([0.0, 0.0, 1000.0], [5.0, 0.0, 0.0]);
        let q = reposition_point(here, &slow, std::f64::consts::FRAC_PI_2);
        assert!((q.lat_deg - 48.0).abs() < 1e-6 && q.lon_deg > 2.0);
        let v = velocity_target(here, [1.0, 2.0, 0.5], 7, (1, 1));
        assert_eq!(v.type_mask, VELOCITY_TYPE_MASK);
        assert_eq!(v.vel_ned_m_s, [1.0, 2.0, -0.5]);
        let px4 = Vehicle::from_heartbeat(1, 12, 0x80, 0x0304_0000).unwrap();
        let m = set_mode(&px4, 0x0304_0000, (1, 1));
        assert_eq!(m.params[..3], [1.0, 4.0, 3.0]);
    }
}

//! What the service sends on MAVLink, made from the cycle's typed result: the STATUSTEXT
//! announcement, the COLLISION report and the guidance setpoint.

use vfrcas_core::dms::advise::Ra;
use vfrcas_core::geometry::heading_unit;
use vfrcas_core::traffic::AircraftState;
use vfrcas_formats::mavlink::{self, PositionTarget};

use crate::cycle::{Advice, Report};
use crate::frame::{Centred, Frame, Local};
use crate::geodesy::Geodetic;

/// The STATUSTEXT told when the ownship's position is lost.
pub const NO_OWNSHIP_TEXT: &str = "VFRCAS NO OWNSHIP POSITION: NO ADVISORIES";

/// The STATUSTEXT of a cycle's advisory, at most 50 characters: `VFRCAS RA RIGHT RIGHT 4840D6
/// HEAD ON 29s` (the time is the time to collision), or `VFRCAS CLEAR OF CONFLICT`.
pub fn status_text(advice: &Advice) -> String {
    if advice.ra == Ra::None {
        return "VFRCAS CLEAR OF CONFLICT".into();
    }
    let who = advice.intruder.as_deref().unwrap_or("?");
    let report = advice.advised();
    let encounter = report
        .map_or("none", |r| r.encounter().name())
        .replace('_', " ");
    let ttc = report
        .and_then(Report::time_to_collision_s)
        .map_or(String::new(), |s| format!(" {s:.0}s"));
    let mut text = format!(
        "VFRCAS RA {} {} {}{}",
        advice.ra.name().replace('_', " "),
        who,
        encounter,
        ttc
    )
    .to_uppercase();
    text.truncate(text.char_indices().nth(50).map_or(text.len(), |(i, _)| i));
    text
}

/// The STATUSTEXT severity of an advisory change: MAV_SEVERITY_WARNING for an advisory,
/// MAV_SEVERITY_NOTICE for the clear of conflict.
pub fn status_severity(advice: &Advice) -> u8 {
    if advice.ra == Ra::None {
        5
    } else {
        4
    }
}

fn icao_or_zero(id: &str) -> u32 {
    vfrcas_formats::feed::parse_icao(id).unwrap_or(0)
}

/// The COLLISION report of the end of an advisory against intruder `who`: threat level none,
/// action none.
pub fn collision_end(who: &str) -> mavlink::Collision {
    mavlink::Collision {
        src: 0,
        id: icao_or_zero(who),
        action: 0,
        threat_level: 0,
        time_to_minimum_delta_s: 0.0,
        altitude_minimum_delta_m: 0.0,
        horizontal_minimum_delta_m: 0.0,
    }
}

/// The COLLISION report of a cycle's advisory (MAV_COLLISION_SRC_ADSB, the intruder's ICAO
/// address): threat level high with the action the advisory asks for (move horizontally for a
/// turn, ascend or descend for a level-off, report for a hold), the time to the closest
/// approach, the relative altitude now and the predicted horizontal miss. With no advisory,
/// the end of the previous one (`ended`: its intruder, see [`collision_end`]).
pub fn collision(advice: &Advice, ended: Option<&str>) -> Option<mavlink::Collision> {
    if advice.ra == Ra::None {
        return ended.map(collision_end);
    }
    let who = advice.intruder.as_deref()?;
    let r = advice.advised()?;
    let num = |x: Option<f64>| x.unwrap_or(0.0) as f32;
    Some(mavlink::Collision {
        src: 0,
        id: icao_or_zero(who),
        action: match advice.ra {
            Ra::LevelOff => 2,
            Ra::Hold => 1,
            _ => 3,
        },
        threat_level: 2,
        time_to_minimum_delta_s: num(r.time_to_cpa_s()),
        altitude_minimum_delta_m: num(r.relative_altitude_m()),
        horizontal_minimum_delta_m: num(r.horizontal_miss_m()),
    })
}

/// The STATUSTEXT of traffic information on traffic without altitude: `VFRCAS TRAFFIC
/// 4840D6 ALT UNKNOWN 1.2KM 12 OCLOCK` (the clock position of its bearing from the track).
pub fn horizontal_text(h: &crate::cycle::HorizontalTraffic) -> String {
    let clock = (h.relative_bearing_rad.to_degrees() / 30.0)
        .round()
        .rem_euclid(12.0) as u32;
    let mut text = format!(
        "VFRCAS TRAFFIC {} ALT UNKNOWN {:.1}KM {} OCLOCK",
        h.id,
        h.range_m / 1000.0,
        if clock == 0 { 12 } else { clock }
    )
    .to_uppercase();
    text.truncate(text.char_indices().nth(50).map_or(text.len(), |(i, _)| i));
    text
}

/// The COLLISION report of traffic information on traffic without altitude: threat low,
/// action report, no vertical distance (unknown).
pub fn horizontal_collision(h: &crate::cycle::HorizontalTraffic) -> mavlink::Collision {
    mavlink::Collision {
        src: 0,
        id: icao_or_zero(&h.id),
        action: 1,
        threat_level: 1,
        time_to_minimum_delta_s: h.time_to_cpa_s as f32,
        altitude_minimum_delta_m: f32::NAN,
        horizontal_minimum_delta_m: h.horizontal_miss_m as f32,
    }
}

/// The guidance-mode setpoint of a cycle, while a manoeuvre is flown: [`guidance_target`]
/// for the cycle's command, ahead of the ownship (`own`, at the origin of `here`).
pub fn guidance(
    advice: &Advice,
    here: Frame<Centred>,
    own: &AircraftState,
    lead_s: f64,
    time_boot_ms: u32,
    target: (u8, u8),
) -> Option<PositionTarget> {
    let c = advice.command?;
    Some(guidance_target(
        here.origin(),
        own,
        (
            c.heading_rad,
            c.guidance_rate_rad_s,
            c.vertical_speed_m_s.unwrap_or(0.0),
        ),
        lead_s,
        time_boot_ms,
        target,
    ))
}

/// The guidance-mode setpoint (SET_POSITION_TARGET_GLOBAL_INT, MAV_FRAME_GLOBAL_INT) for an
/// autopilot in guided mode that follows position, velocity and yaw-rate targets: the point
/// `lead_s` ahead of the ownship along the commanded heading at its present ground speed, and
/// at its altitude plus what the commanded vertical speed climbs in `lead_s` (0 without a
/// vertical escape: the altitude held); the velocity along that heading at the same speed,
/// with that vertical speed; and the commanded heading rate as the yaw rate. Acceleration and
/// yaw are marked ignored ([`mavlink::GUIDANCE_TYPE_MASK`]).
pub fn guidance_target(
    reference: Geodetic,
    own: &AircraftState,
    (heading_rad, heading_rate_rad_s, vertical_speed_m_s): (f64, f64, f64),
    lead_s: f64,
    time_boot_ms: u32,
    (target_system, target_component): (u8, u8),
) -> PositionTarget {
    let speed = own.ground_speed_m_s();
    let u = heading_unit(heading_rad);
    // In the frame centred on the ownship now, not the DMS's (which a manoeuvre holds back).
    let here = Frame::<Centred>::at(reference);
    let ahead = here.to_geodetic(Local::new([
        u.x * speed * lead_s,
        u.y * speed * lead_s,
        reference.alt_m,
    ]));
    PositionTarget {
        time_boot_ms,
        lat_deg: ahead.lat_deg,
        lon_deg: ahead.lon_deg,
        alt_m: reference.alt_m + vertical_speed_m_s * lead_s,
        // north, east, down
        vel_ned_m_s: [u.x * speed, u.y * speed, -vertical_speed_m_s],
        yaw_rate_rad_s: heading_rate_rad_s,
        type_mask: mavlink::GUIDANCE_TYPE_MASK,
        target_system,
        target_component,
        frame: mavlink::MAV_FRAME_GLOBAL_INT,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cycle::Engine;
    use vfrcas_core::dms::DmsConfig;
    use vfrcas_core::traffic::{Category, Intruder};
    use vfrcas_formats::advise::{advised_report, CycleInput};

    fn head_on() -> CycleInput {
        CycleInput {
            t_s: 12.0,
            ownship: AircraftState::new([0.0, 0.0, 1000.0], [50.0, 0.0, 0.0]),
            airspeed_m_s: None,
            intruders: vec![Intruder {
                id: "4840D6".into(),
                state: AircraftState::new([3000.0, 0.0, 1000.0], [-50.0, 0.0, 0.0]),
                category: Category::Powered,
            }],
            formation_with: Vec::new(),
            heading_rad: None,
        }
    }

    fn advice(ra: Ra, intruder: Option<String>) -> Advice {
        Advice {
            t_s: 0.0,
            ra,
            intruder,
            reports: Vec::new(),
            command: None,
            manoeuvre: None,
            hover: None,
            alert_level: vfrcas_core::dms::AlertLevel::None,
        }
    }

    #[test]
    fn status_texts_fit_in_fifty_characters() {
        let mut engine = Engine::new(DmsConfig::default()).unwrap();
        let a = engine.run(&head_on()).result.unwrap();
        assert_eq!(status_text(&a), "VFRCAS RA RIGHT RIGHT 4840D6 HEAD ON 30S");
        let long = advice(Ra::LeftLeft, Some("X".repeat(80)));
        assert_eq!(status_text(&long).len(), 50);
        assert_eq!(
            status_text(&advice(Ra::None, None)),
            "VFRCAS CLEAR OF CONFLICT"
        );
    }

    /// The announcement and the COLLISION of a real head-on advisory name its action, its
    /// intruder, the encounter and the times, and say what the cycle's output line says: both
    /// come from the one typed result, so a field missing from it fails here rather than
    /// turning into "CLEAR OF CONFLICT" or a zero.
    #[test]
    fn the_announcements_say_what_the_line_says() {
        let mut engine = Engine::new(DmsConfig::default()).unwrap();
        let answer = engine.run(&head_on());
        let a = answer.result.as_ref().unwrap();
        let v = &answer.line;
        let r = advised_report(v).expect("the line names the advised intruder");
        let from_line = format!(
            "VFRCAS RA {} {} {} {:.0}s",
            v["advisory"]["ra"].as_str().unwrap().replace('_', " "),
            v["advisory"]["intruder"].as_str().unwrap(),
            r["encounter"].as_str().unwrap().replace('_', " "),
            r["time_to_collision_s"].as_f64().unwrap()
        )
        .to_uppercase();
        assert_eq!(status_text(a), from_line);
        assert_eq!(from_line, "VFRCAS RA RIGHT RIGHT 4840D6 HEAD ON 30S");
        assert_eq!(status_severity(a), 4);
        let c = collision(a, None).expect("an advisory has a COLLISION");
        assert_eq!((c.id, c.action, c.threat_level), (0x4840D6, 3, 2));
        assert_eq!(
            c.time_to_minimum_delta_s,
            r["time_to_cpa_s"].as_f64().unwrap() as f32
        );
        assert!(c.time_to_minimum_delta_s > 29.0);
        assert_eq!(
            c.altitude_minimum_delta_m,
            r["relative_altitude_m"].as_f64().unwrap() as f32
        );
        assert_eq!(
            c.horizontal_minimum_delta_m,
            r["horizontal_miss_m"].as_f64().unwrap() as f32
        );
        // The end of it names the intruder too.
        let clear = advice(Ra::None, None);
        assert_eq!(collision(&clear, None), None);
        let end = collision(&clear, Some("4840D6")).unwrap();
        assert_eq!((end.id, end.action, end.threat_level), (0x4840D6, 0, 0));
    }

    #[test]
    fn the_guidance_target_is_ahead_on_the_commanded_heading() {
        let reference = Geodetic::new(48.0, 2.0, 1000.0).unwrap();
        let own = AircraftState::new([0.0, 0.0, 1000.0], [50.0, 0.0, 0.0]);
        let t = guidance_target(
            reference,
            &own,
            (std::f64::consts::FRAC_PI_2, 0.2, 0.0),
            10.0,
            5,
            (1, 1),
        );
        let local = Geodetic::new(t.lat_deg, t.lon_deg, 1000.0)
            .unwrap()
            .to_local(reference);
        assert!(
            (local[1] - 500.0).abs() < 0.1 && local[0].abs() < 0.1,
            "{local:?}"
        );
        assert!(t.vel_ned_m_s[0].abs() < 1e-9 && (t.vel_ned_m_s[1] - 50.0).abs() < 1e-9);
        assert_eq!((t.yaw_rate_rad_s, t.alt_m, t.frame), (0.2, 1000.0, 5));
        // a vertical escape's descent: down in NED, the target 25 m lower
        let d = guidance_target(reference, &own, (0.0, 0.0, -2.5), 10.0, 5, (1, 1));
        assert_eq!((d.vel_ned_m_s[2], d.alt_m), (2.5, 975.0));
    }

    /// No command, no setpoint; a command gives the setpoint on its heading.
    #[test]
    fn the_setpoint_follows_the_cycles_command() {
        let here = Frame::<Centred>::at(Geodetic::new(48.0, 2.0, 1000.0).unwrap());
        let own = AircraftState::new([0.0, 0.0, 1000.0], [50.0, 0.0, 0.0]);
        let mut engine = Engine::new(DmsConfig::default()).unwrap();
        let a = engine.run(&head_on()).result.unwrap();
        let c = a.command.expect("a head-on advisory starts a manoeuvre");
        let t = guidance(&a, here, &own, 10.0, 5, (1, 1)).unwrap();
        assert_eq!(t.yaw_rate_rad_s, c.guidance_rate_rad_s);
        assert_eq!(
            guidance(&advice(Ra::None, None), here, &own, 10.0, 5, (1, 1)),
            None
        );
    }
}

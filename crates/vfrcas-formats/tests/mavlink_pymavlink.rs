//! Cross-checks the MAVLink codec against pymavlink (the reference Python implementation):
//! frames pymavlink writes (v1, v2, signed, with extension tails, every message decoded here)
//! must decode to what it packed, and frames this codec writes ([`Encoder`], [`to_v1`],
//! [`Signer`]) must decode in pymavlink, signatures checked with the same key; the CRC extras
//! and lengths of every message known here must be pymavlink's.
//!
//! Skipped with a message when python3 cannot import pymavlink, unless
//! `VFRCAS_REQUIRE_CLIENTS` is set (CI, where `.ci/run` installs it): then it fails.

use serde_json::{json, Value};
use std::io::Write;
use std::process::{Command, Stdio};
use vfrcas_formats::feed::Update;
use vfrcas_formats::mavlink::*;

const SCRIPT: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/clients/mavlink_crosscheck.py"
);

fn pymavlink_available() -> bool {
    let ok = Command::new("python3")
        .args(["-c", "import pymavlink"])
        .status()
        .is_ok_and(|s| s.success());
    if !ok && std::env::var_os("VFRCAS_REQUIRE_CLIENTS").is_some() {
        panic!("VFRCAS_REQUIRE_CLIENTS is set but python3 cannot import pymavlink");
    }
    if !ok {
        eprintln!("skipped: python3 with pymavlink is not installed (.ci/run installs it)");
    }
    ok
}

/// Runs the script with `args` and `stdin`, and parses its JSON output.
fn python(args: &[&str], stdin: &str) -> Value {
    let mut child = Command::new("python3")
        .arg(SCRIPT)
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("python3 runs");
    child
        .stdin
        .take()
        .unwrap()
        .write_all(stdin.as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "{SCRIPT} {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("the script prints JSON")
}

fn hex(b: &[u8]) -> String {
    b.iter().map(|x| format!("{x:02x}")).collect()
}

fn unhex(s: &str) -> Vec<u8> {
    (0..s.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&s[i..i + 2], 16).unwrap())
        .collect()
}

fn num(v: &Value, field: &str) -> f64 {
    v[field]
        .as_f64()
        .unwrap_or_else(|| panic!("{field} in {v}"))
}

fn close(a: f64, b: f64, what: &str) {
    assert!(
        (a - b).abs() <= 1e-9 * b.abs().max(1.0),
        "{what}: {a} != {b}"
    );
}

fn key() -> SigningKey {
    SigningKey::from_passphrase("vfrcas pymavlink test")
}

/// The one frame that `parser` reads from `frame`, with what went wrong if none.
fn one(parser: &mut Parser, frame: &[u8], name: &str) -> Frame {
    let mut f = parser.push(frame);
    assert_eq!(
        f.len(),
        1,
        "{name}: {:?} {:?}",
        parser.stats,
        parser.last_error()
    );
    f.remove(0)
}

#[test]
fn frames_pymavlink_writes_decode_to_what_it_packed() {
    if !pymavlink_available() {
        return;
    }
    let produced = python(&["produce", &key().to_hex()], "");
    let frame = |name: &str| unhex(produced[name]["hex"].as_str().unwrap());
    let fields = |name: &str| produced[name]["fields"].clone();
    let mut p = Parser::new();

    // HEARTBEAT: v1, v2, with a tail, with compat flags; the version of each.
    for (name, version, system_id) in [
        ("heartbeat_v1", Version::V1, 42),
        ("heartbeat_v2", Version::V2, 42),
        ("heartbeat_tail", Version::V2, 1),
        ("heartbeat_compat_ff", Version::V2, 1),
    ] {
        let f = one(&mut p, &frame(name), name);
        let v = fields(name);
        assert_eq!(f.version, version, "{name}");
        assert_eq!(
            f.message,
            Message::Heartbeat {
                mav_type: num(&v, "type") as u8,
                autopilot: num(&v, "autopilot") as u8,
                base_mode: num(&v, "base_mode") as u8,
                custom_mode: num(&v, "custom_mode") as u32,
                system_status: num(&v, "system_status") as u8,
            },
            "{name}"
        );
        assert_eq!((f.system_id, f.component_id), (system_id, 1), "{name}");
    }
    assert!(p.push(&frame("heartbeat_incompat_2")).is_empty());
    assert_eq!(p.stats.unsupported_incompat, 1);

    // STATUSTEXT in v1: the v1 dialect's 51 bytes, and the v2 dialect forced to v1 (54).
    for name in ["statustext_v1", "statustext_v1_full"] {
        let f = one(&mut p, &frame(name), name);
        let v = fields(name);
        assert_eq!(f.version, Version::V1);
        assert_eq!(
            f.message,
            Message::StatusText(StatusText {
                severity: num(&v, "severity") as u8,
                text: v["text"].as_str().unwrap().into(),
            })
        );
    }

    // GPS_RAW_INT with its extension fields (52 bytes; 30 known here).
    let f = one(&mut p, &frame("gps_raw_int_ext"), "gps");
    assert!(f.payload.len() > 30);
    let v = fields("gps_raw_int_ext");
    let Message::GpsRaw(g) = f.message else {
        panic!("{f:?}")
    };
    assert_eq!(g.time_usec, v["time_usec"].as_u64().unwrap());
    assert_eq!(g.fix_type, num(&v, "fix_type") as u8);
    close(g.lat_deg, num(&v, "lat") * 1e-7, "lat");
    close(g.lon_deg, num(&v, "lon") * 1e-7, "lon");
    close(g.alt_msl_m, num(&v, "alt") * 1e-3, "alt");
    close(g.eph.unwrap(), num(&v, "eph") / 100.0, "eph");
    assert_eq!(num(&v, "epv"), 65535.0);
    assert_eq!(g.epv, None);
    close(g.ground_speed_m_s.unwrap(), num(&v, "vel") / 100.0, "vel");
    close(g.course_deg.unwrap(), num(&v, "cog") / 100.0, "cog");
    assert_eq!(
        g.satellites_visible,
        Some(num(&v, "satellites_visible") as u8)
    );

    // ATTITUDE (pymavlink packs f32; compare in f32).
    let f = one(&mut p, &frame("attitude"), "attitude");
    let v = fields("attitude");
    let Message::Attitude(a) = f.message else {
        panic!("{f:?}")
    };
    assert_eq!(a.time_boot_ms, num(&v, "time_boot_ms") as u32);
    for (got, field) in [
        (a.roll_rad, "roll"),
        (a.pitch_rad, "pitch"),
        (a.yaw_rad, "yaw"),
        (a.rollspeed_rad_s, "rollspeed"),
        (a.pitchspeed_rad_s, "pitchspeed"),
        (a.yawspeed_rad_s, "yawspeed"),
    ] {
        assert_eq!(got, num(&v, field) as f32, "{field}");
    }

    // VFR_HUD.
    let f = one(&mut p, &frame("vfr_hud"), "vfr_hud");
    let v = fields("vfr_hud");
    assert_eq!(
        f.message,
        Message::VfrHud(VfrHud {
            airspeed_m_s: num(&v, "airspeed") as f32,
            groundspeed_m_s: num(&v, "groundspeed") as f32,
            heading_deg: num(&v, "heading") as i16,
            throttle_pct: num(&v, "throttle") as u16,
            alt_m: num(&v, "alt") as f32,
            climb_m_s: num(&v, "climb") as f32,
        })
    );

    // COMMAND_INT (param4 NaN), COMMAND_LONG, COMMAND_ACK with its extensions.
    let f = one(&mut p, &frame("command_int"), "command_int");
    let v = fields("command_int");
    let Message::CommandInt(c) = f.message else {
        panic!("{f:?}")
    };
    assert_eq!(v["param4"], "nan");
    assert!(c.params[3].is_nan());
    for (k, field) in ["param1", "param2", "param3"].iter().enumerate() {
        assert_eq!(c.params[k], num(&v, field) as f32, "{field}");
    }
    assert_eq!(
        (
            c.target_system,
            c.target_component,
            c.frame,
            c.command,
            c.x,
            c.y,
            c.z
        ),
        (
            num(&v, "target_system") as u8,
            num(&v, "target_component") as u8,
            num(&v, "frame") as u8,
            num(&v, "command") as u16,
            num(&v, "x") as i32,
            num(&v, "y") as i32,
            num(&v, "z") as f32
        )
    );
    let f = one(&mut p, &frame("command_long"), "command_long");
    let v = fields("command_long");
    let params: [f32; 7] = std::array::from_fn(|k| num(&v, &format!("param{}", k + 1)) as f32);
    assert_eq!(
        f.message,
        Message::CommandLong(CommandLong {
            target_system: num(&v, "target_system") as u8,
            target_component: num(&v, "target_component") as u8,
            command: num(&v, "command") as u16,
            confirmation: num(&v, "confirmation") as u8,
            params,
        })
    );
    let f = one(&mut p, &frame("command_ack"), "command_ack");
    let v = fields("command_ack");
    assert_eq!(
        f.message,
        Message::CommandAck(CommandAck {
            command: num(&v, "command") as u16,
            result: num(&v, "result") as u8,
            progress: num(&v, "progress") as u8,
            result_param2: num(&v, "result_param2") as i32,
            target_system: num(&v, "target_system") as u8,
            target_component: num(&v, "target_component") as u8,
        })
    );

    // GLOBAL_POSITION_INT with relative altitude and heading, and with an unknown heading.
    let f = one(&mut p, &frame("global_position_int"), "gpi");
    let v = fields("global_position_int");
    let Message::GlobalPosition(g) = f.message else {
        panic!("{f:?}")
    };
    close(g.lat_deg, num(&v, "lat") * 1e-7, "lat");
    close(g.alt_msl_m, num(&v, "alt") * 1e-3, "alt");
    close(g.vel_neu_m_s[0], num(&v, "vx") / 100.0, "vx");
    close(g.vel_neu_m_s[2], -num(&v, "vz") / 100.0, "vz");
    let x = f.global_position_extra().unwrap();
    close(
        x.relative_alt_m,
        num(&v, "relative_alt") * 1e-3,
        "relative_alt",
    );
    close(x.heading_deg.unwrap(), num(&v, "hdg") / 100.0, "hdg");
    let f = one(&mut p, &frame("global_position_int_no_hdg"), "gpi");
    assert_eq!(f.global_position_extra().unwrap().heading_deg, None);

    // ADSB_VEHICLE, every flag set, v2 and v1.
    let f = one(&mut p, &frame("adsb_vehicle"), "adsb");
    let v = fields("adsb_vehicle");
    let Message::AdsbVehicle(a) = &f.message else {
        panic!("{f:?}")
    };
    let fl = num(&v, "flags") as u16;
    assert_eq!(a.flags, fl);
    assert!(a.simulated && a.baro_valid && a.source_uat);
    assert_eq!(a.squawk, Some(num(&v, "squawk") as u16));
    let u = &a.update;
    assert_eq!(u.icao, num(&v, "ICAO_address") as u32);
    assert_eq!(u.callsign.as_deref(), v["callsign"].as_str());
    close(
        u.altitude_m.unwrap(),
        num(&v, "altitude") * 1e-3,
        "altitude",
    );
    assert!(u.altitude_is_geometric);
    close(
        u.track_rad.unwrap(),
        (num(&v, "heading") / 100.0).to_radians(),
        "heading",
    );
    close(
        u.ground_speed_m_s.unwrap(),
        num(&v, "hor_velocity") / 100.0,
        "hor_velocity",
    );
    close(
        u.vertical_rate_m_s.unwrap(),
        num(&v, "ver_velocity") / 100.0,
        "ver_velocity",
    );
    assert_eq!((a.emitter_type, a.tslc_s), (2, 1));
    let f = one(&mut p, &frame("adsb_vehicle_v1"), "adsb v1");
    let Message::AdsbVehicle(a) = &f.message else {
        panic!("{f:?}")
    };
    assert_eq!(f.version, Version::V1);
    assert!(!a.simulated && a.squawk.is_none() && a.update.track_rad.is_none());
    assert_eq!(a.update.icao, 0x3C6444);

    // Signed frames: skipped without a key; checked with it; refused with the wrong one.
    let f = one(&mut p, &frame("heartbeat_signed"), "signed, no key");
    assert_eq!(
        f.signature,
        Some(Signature {
            link_id: 5,
            timestamp_10us: produced["heartbeat_signed"]["timestamp"].as_u64().unwrap(),
            verified: false,
        })
    );
    let mut s = Parser::with_signing(key());
    for name in ["heartbeat_signed", "attitude_signed"] {
        let f = one(&mut s, &frame(name), name);
        let sig = f.signature.unwrap();
        assert!(sig.verified, "{name}");
        assert_eq!(
            sig.timestamp_10us,
            produced[name]["timestamp"].as_u64().unwrap()
        );
        assert_eq!((f.system_id, f.component_id), (7, 8));
    }
    assert!(s.push(&frame("heartbeat_signed")).is_empty());
    assert_eq!(s.stats.replayed, 1);
    assert!(s.push(&frame("heartbeat_wrong_key")).is_empty());
    assert_eq!(s.stats.bad_signature, 1);
    assert!(s.push(&frame("heartbeat_v2")).is_empty());
    assert_eq!(s.stats.unsigned_refused, 1);
    // A parser without a key read every frame but the one with the unknown incompat flag.
    assert_eq!(p.stats.bad_checksum, 0, "{:?}", p.last_error());
    assert_eq!(p.stats.bad_payload, 0, "{:?}", p.last_error());
}

#[test]
fn frames_this_codec_writes_decode_in_pymavlink() {
    if !pymavlink_available() {
        return;
    }
    let mut enc = Encoder::new(1, 191);
    let mut signer = Signer::new(key(), 9);
    let ts = signing_timestamp_now();
    let gps = GpsRaw {
        time_usec: 1_700_000_000_123_456,
        fix_type: 3,
        lat_deg: 48.5012345,
        lon_deg: -2.2512345,
        alt_msl_m: 123.456,
        eph: Some(1.21),
        epv: None,
        ground_speed_m_s: Some(50.5),
        course_deg: Some(359.99),
        satellites_visible: Some(12),
    };
    let att = Attitude {
        time_boot_ms: 5000,
        roll_rad: 0.1,
        pitch_rad: -0.2,
        yaw_rad: 3.0,
        rollspeed_rad_s: 0.01,
        pitchspeed_rad_s: 0.0,
        yawspeed_rad_s: -0.05,
    };
    let hud = VfrHud {
        airspeed_m_s: 30.5,
        groundspeed_m_s: 28.25,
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
        autocontinue: 1,
        params: [-1.0, 1.0, 0.0, 2.5],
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
    let own = GlobalPosition {
        time_boot_ms: 123456,
        lat_deg: 48.5,
        lon_deg: 2.25,
        alt_msl_m: 1000.5,
        vel_neu_m_s: [50.0, -1.0, 0.5],
    };
    let extra = GlobalPositionExtra {
        relative_alt_m: 250.5,
        heading_deg: Some(90.25),
    };
    let traffic = Update {
        icao: 0x4840D6,
        lat_lon_deg: Some((48.5, 2.25)),
        altitude_m: Some(1234.5),
        ground_speed_m_s: Some(51.25),
        track_rad: Some(1.5),
        vertical_rate_m_s: Some(-2.5),
        callsign: Some("KLM1023".into()),
        ..Update::default()
    };
    let collision = Collision {
        src: 0,
        id: 0x4840D6,
        action: 3,
        threat_level: 2,
        time_to_minimum_delta_s: 25.0,
        altitude_minimum_delta_m: -30.0,
        horizontal_minimum_delta_m: 12.5,
    };
    let target = PositionTarget {
        time_boot_ms: 77,
        lat_deg: 48.6,
        lon_deg: 2.3,
        alt_m: 1100.0,
        vel_ned_m_s: [40.0, 10.0, 0.0],
        yaw_rate_rad_s: 0.1,
        type_mask: GUIDANCE_TYPE_MASK,
        target_system: 1,
        target_component: 1,
        frame: MAV_FRAME_GLOBAL_INT,
    };
    let mut frames: Vec<(&str, Vec<u8>)> = vec![
        ("heartbeat", enc.heartbeat()),
        ("heartbeat_of", enc.heartbeat_of(1, 3, 0x89, 15)),
        ("gps_raw", enc.gps_raw(&gps)),
        ("attitude", enc.attitude(&att)),
        ("vfr_hud", enc.vfr_hud(&hud)),
        ("command_int", enc.command_int(&ci)),
        ("command_long", enc.command_long(&cl)),
        ("command_ack", enc.command_ack(&ack)),
        ("global_position", enc.global_position_with(&own, &extra)),
        ("adsb_vehicle", enc.adsb_vehicle(&traffic, 2)),
        ("statustext", enc.status_text(4, "VFRCAS RA RIGHT")),
        ("collision", enc.collision(&collision)),
        ("position_target", enc.position_target(&target)),
    ];
    let mut request = Vec::new();
    for (name, f) in &frames {
        request.push(json!({"name": name, "hex": hex(f), "dialect": "v20"}));
        request.push(json!({
            "name": format!("{name}_v1"),
            "hex": hex(&to_v1(f).unwrap()),
            "dialect": "v10",
        }));
        request.push(json!({
            "name": format!("{name}_signed"),
            "hex": hex(&signer.sign(f, ts)),
            "dialect": "v20",
            "signed": true,
        }));
    }
    // Negative control: pymavlink refuses a signature made with another key.
    let forged = Signer::new(SigningKey([0; 32]), 9).sign(&enc.heartbeat(), ts);
    request.push(json!({"name": "forged", "hex": hex(&forged), "signed": true}));
    frames.push(("forged", forged));
    let answer = python(
        &["consume"],
        &json!({
            "key": key().to_hex(),
            "frames": request,
            "spec_ids": KNOWN_MESSAGES,
        })
        .to_string(),
    );
    let d = &answer["decoded"];
    let ok = |name: &str| -> &Value {
        let r = &d[name];
        assert!(
            r["error"].is_null(),
            "{name}: pymavlink says {}",
            r["error"]
        );
        &r["fields"]
    };
    for (name, _) in &frames {
        if *name == "forged" {
            continue;
        }
        for suffix in ["", "_v1", "_signed"] {
            let n = format!("{name}{suffix}");
            ok(&n);
            assert_eq!(d[&n]["src"], json!([1, 191]), "{n}");
        }
        assert_eq!(d[&format!("{name}_signed")]["goodsig"], 1, "{name}");
    }
    assert!(
        d["forged"]["error"]
            .as_str()
            .is_some_and(|e| e.contains("signature")),
        "{}",
        d["forged"]
    );
    assert_eq!(d["heartbeat_signed"]["type"], "HEARTBEAT");
    assert_eq!(
        d["position_target"]["type"],
        "SET_POSITION_TARGET_GLOBAL_INT"
    );

    // Field values, as pymavlink reads them.
    let v = ok("heartbeat_of");
    assert_eq!(
        (
            &v["type"],
            &v["autopilot"],
            &v["base_mode"],
            &v["custom_mode"]
        ),
        (&json!(1), &json!(3), &json!(0x89), &json!(15))
    );
    assert_eq!(v["system_status"], 4);
    let v = ok("gps_raw");
    assert_eq!(v["lat"], 485_012_345);
    assert_eq!(v["lon"], -22_512_345);
    assert_eq!(v["alt"], 123_456);
    assert_eq!((&v["eph"], &v["epv"]), (&json!(121), &json!(65535)));
    assert_eq!((&v["vel"], &v["cog"]), (&json!(5050), &json!(35_999)));
    assert_eq!(v["time_usec"], 1_700_000_000_123_456u64);
    assert_eq!(
        (&v["fix_type"], &v["satellites_visible"]),
        (&json!(3), &json!(12))
    );
    let v = ok("attitude_v1");
    assert_eq!(num(v, "roll") as f32, 0.1);
    assert_eq!(num(v, "yawspeed") as f32, -0.05);
    assert_eq!(v["time_boot_ms"], 5000);
    let v = ok("vfr_hud");
    assert_eq!((num(v, "groundspeed"), &v["heading"]), (28.25, &json!(271)));
    assert_eq!((&v["throttle"], num(v, "alt")), (&json!(64), 1500.25));
    let v = ok("command_int_signed");
    assert_eq!(
        (&v["command"], &v["x"], &v["z"]),
        (&json!(192), &json!(485_000_000), &json!(300.0))
    );
    assert_eq!(
        (&v["frame"], &v["autocontinue"], &v["param4"]),
        (&json!(6), &json!(1), &json!(2.5))
    );
    let v = ok("command_long");
    assert_eq!(
        (&v["command"], &v["param2"], &v["confirmation"]),
        (&json!(511), &json!(200_000.0), &json!(1))
    );
    let v = ok("command_ack");
    assert_eq!(
        (&v["result"], &v["result_param2"], &v["target_component"]),
        (&json!(4), &json!(-7), &json!(190))
    );
    // MAVLink 1 carries no extension fields.
    let v = ok("command_ack_v1");
    assert_eq!((&v["command"], &v["result"]), (&json!(511), &json!(4)));
    assert!(v.get("target_component").is_none_or(|t| t == 0));
    let v = ok("global_position");
    assert_eq!(
        (&v["lat"], &v["alt"], &v["relative_alt"]),
        (&json!(485_000_000), &json!(1_000_500), &json!(250_500))
    );
    assert_eq!(
        (&v["vx"], &v["vz"], &v["hdg"]),
        (&json!(5000), &json!(-50), &json!(9025))
    );
    let v = ok("adsb_vehicle_v1");
    assert_eq!(
        (&v["ICAO_address"], &v["callsign"]),
        (&json!(0x4840D6), &json!("KLM1023"))
    );
    assert_eq!(
        (&v["heading"], &v["hor_velocity"], &v["ver_velocity"]),
        (&json!(8594), &json!(5125), &json!(-250))
    );
    let v = ok("statustext_v1");
    assert_eq!(
        (&v["severity"], &v["text"]),
        (&json!(4), &json!("VFRCAS RA RIGHT"))
    );
    let v = ok("collision_signed");
    assert_eq!(
        (
            &v["id"],
            &v["action"],
            &v["threat_level"],
            &v["horizontal_minimum_delta"]
        ),
        (&json!(0x4840D6), &json!(3), &json!(2), &json!(12.5))
    );
    let v = ok("position_target");
    assert_eq!(
        (&v["lat_int"], &v["type_mask"], &v["coordinate_frame"]),
        (&json!(486_000_000), &json!(GUIDANCE_TYPE_MASK), &json!(5))
    );
    assert_eq!(num(v, "yaw_rate") as f32, 0.1);

    // CRC extras and lengths of every message known here, as pymavlink has them.
    for id in KNOWN_MESSAGES {
        let s = message_spec(id).unwrap();
        let py = &answer["specs"][id.to_string()];
        assert_eq!(py[0], s.crc_extra, "message {id}: CRC extra (v2 dialect)");
        assert_eq!(py[3], s.crc_extra, "message {id}: CRC extra (v1 dialect)");
        assert_eq!(py[1], s.base_len, "message {id}: MAVLink 1 length");
        assert!(
            s.known_len <= py[2].as_u64().unwrap() as usize,
            "message {id}: known length {} beyond pymavlink's {}",
            s.known_len,
            py[2]
        );
    }
}

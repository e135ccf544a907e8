//! `vfrcas serve` on what an autopilot says about itself, over UDP, with the crate's own
//! MAVLink encoder as the client (the pymavlink clients are in `live.rs` and `autopilots.rs`):
//! simulated traffic, the one time base, and a hovering multirotor's protection.

use serde_json::Value;
use std::io::{BufRead, BufReader};
use std::net::UdpSocket;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use vfrcas_formats::feed::Update;
use vfrcas_formats::mavlink::{flags, Encoder, GlobalPosition, Message, Parser};
use vfrcas_live::geodesy::Geodetic;

struct Served {
    child: Child,
    port: u16,
    log: BufReader<std::process::ChildStderr>,
    first: String,
    _dir: tempfile::TempDir,
    out: std::path::PathBuf,
}

fn serve(args: &[&str], duration_s: f64) -> Served {
    let port = UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.jsonl");
    let mut child = Command::new(env!("CARGO_BIN_EXE_vfrcas"))
        .args(["serve", "--mavlink", &format!("127.0.0.1:{port}")])
        .args(["--duration-s", &duration_s.to_string(), "--status-s", "0"])
        .args(args)
        .arg("--out")
        .arg(&out)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut log = BufReader::new(child.stderr.take().unwrap());
    let mut first = String::new();
    log.read_line(&mut first).unwrap();
    assert!(first.contains("MAVLink listening"), "{first}");
    Served {
        child,
        port,
        log,
        first,
        _dir: dir,
        out,
    }
}

impl Served {
    fn finish(mut self) -> (Vec<Value>, String) {
        let mut log = self.first.clone();
        std::io::Read::read_to_string(&mut self.log, &mut log).unwrap();
        assert!(self.child.wait().unwrap().success(), "{log}");
        let lines = std::fs::read_to_string(&self.out)
            .unwrap()
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect();
        (lines, log)
    }
}

fn reference() -> Geodetic {
    Geodetic::new(48.0, 2.0, 1000.0).unwrap()
}

fn intruder(north_m: f64, speed: f64) -> Update {
    let g = Geodetic::from_local([north_m, 0.0, 1000.0], reference());
    Update {
        icao: 0x4840D6,
        lat_lon_deg: Some((g.lat_deg, g.lon_deg)),
        altitude_m: Some(1000.0),
        ground_speed_m_s: Some(speed),
        track_rad: Some(std::f64::consts::PI),
        vertical_rate_m_s: Some(0.0),
        ..Update::default()
    }
}

fn own(t_ms: u32, north_m: f64, vel: [f64; 3]) -> GlobalPosition {
    let g = Geodetic::from_local([north_m, 0.0, 1000.0], reference());
    GlobalPosition {
        time_boot_ms: t_ms,
        lat_deg: g.lat_deg,
        lon_deg: g.lon_deg,
        alt_msl_m: 1000.0,
        vel_neu_m_s: vel,
    }
}

/// Plays an ownship flying north at 50 m/s and a head-on intruder 3 km ahead, its reports
/// flagged with `adsb_flags`, for `seconds`.
fn play_head_on(port: u16, adsb_flags: u16, seconds: f64) {
    let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
    let mut enc = Encoder::new(1, 1);
    let start = Instant::now();
    while start.elapsed().as_secs_f64() < seconds {
        let t = start.elapsed().as_secs_f64();
        let mut d = enc.global_position(&own((t * 1000.0) as u32 + 1, 50.0 * t, [50.0, 0.0, 0.0]));
        d.extend(enc.adsb_vehicle_flagged(&intruder(3000.0 - 50.0 * t, 50.0), 1, adsb_flags));
        sock.send_to(&d, ("127.0.0.1", port)).unwrap();
        std::thread::sleep(Duration::from_millis(100));
    }
}

fn advised(lines: &[Value]) -> bool {
    lines
        .iter()
        .any(|v| v["advisory"]["ra"].as_str().is_some_and(|r| r != "none"))
}

#[test]
fn simulated_traffic_is_ignored_unless_asked_for() {
    let s = serve(&[], 3.0);
    play_head_on(s.port, flags::SIMULATED, 2.5);
    let (lines, log) = s.finish();
    assert!(!advised(&lines), "{log}");
    assert!(log.contains("flagged SIMULATED: ignored"), "{log}");
    let s = serve(&["--simulated-traffic"], 3.0);
    play_head_on(s.port, flags::SIMULATED, 2.5);
    let (lines, log) = s.finish();
    assert!(advised(&lines), "{log}");
}

#[test]
fn serve_times_its_lines_in_unix_seconds() {
    let before = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .unwrap()
        .as_secs_f64();
    let s = serve(&[], 2.0);
    play_head_on(s.port, 0, 1.5);
    let (lines, log) = s.finish();
    let after = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .unwrap()
        .as_secs_f64();
    assert!(!lines.is_empty(), "{log}");
    for v in &lines {
        let t = v["t_s"].as_f64().unwrap();
        assert!(
            (before..=after).contains(&t),
            "{t} not in [{before}, {after}]"
        );
    }
    // the operator's log counts from the start
    assert!(log.contains("vfrcas serve: 0."), "{log}");
}

/// A hovering quadrotor (HEARTBEAT MAV_TYPE_QUADROTOR, ArduPilot, GUIDED) with a head-on
/// intruder: serve protects it with a move, sent as velocity-only setpoints.
#[test]
fn a_hovering_quadrotor_is_protected_by_a_move() {
    let s = serve(&["--mode", "guidance"], 6.0);
    let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
    sock.set_read_timeout(Some(Duration::from_millis(20)))
        .unwrap();
    let mut enc = Encoder::new(1, 1);
    let mut parser = Parser::new();
    let start = Instant::now();
    let (mut velocity_targets, mut east) = (0, 0.0f64);
    let mut k = 0u32;
    while start.elapsed().as_secs_f64() < 5.5 {
        let t = start.elapsed().as_secs_f64();
        let mut d = Vec::new();
        if k % 10 == 0 {
            d.extend(enc.heartbeat_of(2, 3, 0x81, 4));
        }
        d.extend(enc.global_position(&own((t * 1000.0) as u32 + 1, 0.0, [0.0, 0.0, 0.0])));
        // 40 m/s from 2.4 km: 60 s away, inside the hover alerting time
        d.extend(enc.adsb_vehicle(&intruder(2400.0 - 40.0 * t, 40.0), 1));
        sock.send_to(&d, ("127.0.0.1", s.port)).unwrap();
        let mut buf = [0u8; 2048];
        while let Ok(n) = sock.recv(&mut buf) {
            for f in parser.push_datagram(&buf[..n]) {
                if let Message::PositionTarget(p) = f.message {
                    if p.type_mask == 0b0000_0101_1100_0111 {
                        velocity_targets += 1;
                        east = p.vel_ned_m_s[1];
                    }
                }
            }
        }
        k += 1;
        std::thread::sleep(Duration::from_millis(80));
    }
    let (lines, log) = s.finish();
    assert!(log.contains("hover protection on"), "{log}");
    assert!(velocity_targets > 3, "{velocity_targets}\n{log}");
    // away from the head-on intruder's right (its west): east
    assert!(east > 1.0, "{east}");
    let moved = lines
        .iter()
        .find(|v| v.get("hover").is_some())
        .expect("a move");
    assert_eq!(moved["advisory"]["rule"], "hover");
    // 40 m/s from 2.4 km: 10 m/s sideways cannot keep the 2000 ft well clear, so the move keeps
    // the NMAC tier or is a best effort, and says so
    let level = if moved["hover"]["keeps"] == "well_clear" {
        "resolution"
    } else {
        "last_resort"
    };
    assert_eq!(moved["advisory"]["alert_level"], level, "{moved}");
}

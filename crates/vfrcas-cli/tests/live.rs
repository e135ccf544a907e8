//! `vfrcas serve` with real clients: pymavlink as the autopilot and ADS-B receiver over UDP,
//! and an SBS-1 feed served over loopback TCP. Both play a head-on encounter and check the
//! advisories against `advise` on the same encounter.

mod common;

use common::{pymavlink_available, vfrcas};
use serde_json::Value;
use std::io::{BufRead, BufReader, Write};
use std::net::{TcpListener, TcpStream, UdpSocket};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use vfrcas_formats::feed::Update;
use vfrcas_formats::sbs::format_line;
use vfrcas_live::geodesy::Geodetic;

fn lines(path: &std::path::Path) -> Vec<Value> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

/// A fresh file for a test's advisory lines, in a directory removed when the test ends.
fn out_file(test: &str) -> (tempfile::TempDir, std::path::PathBuf) {
    let dir = tempfile::Builder::new()
        .prefix(&format!("vfrcas-live-{test}-"))
        .tempdir()
        .unwrap();
    let file = dir.path().join("advisories.jsonl");
    (dir, file)
}

/// `vfrcas serve` on an SBS-1 feed served by the test, with the ownship 3C6444 a feed track,
/// `args` added and the advisory lines written to `out`; returns it and the feed's socket
/// once serve has connected.
fn serve_on_sbs(args: &[&str], out: &std::path::Path) -> (std::process::Child, TcpStream) {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = listener.local_addr().unwrap().to_string();
    let serve = vfrcas()
        .args(["serve", "--sbs", &addr, "--ownship-icao", "3C6444"])
        .args(args)
        .arg("--out")
        .arg(out)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let (feed, _) = listener.accept().unwrap();
    (serve, feed)
}

/// The `advise` answers to the head-on encounter that a served line describes: the ownship at
/// the origin flying north at 50 m/s, the intruder `range_m` ahead flying south at 50 m/s.
fn advise_same_encounter(served: &[&Value], id: &str) -> Vec<Value> {
    let input: String = served
        .iter()
        .map(|v| {
            let range = v["intruders"][0]["range_m"].as_f64().unwrap();
            format!(
                "{{\"t_s\": {}, \"ownship\": {{\"pos_m\": [0, 0, 1000], \"vel_m_s\": [50, 0, 0]}}, \"intruders\": [{{\"id\": \"{id}\", \"pos_m\": [{range}, 0, 1000], \"vel_m_s\": [-50, 0, 0]}}]}}\n",
                v["t_s"]
            )
        })
        .collect();
    let mut child = vfrcas()
        .arg("advise")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(input.as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

/// What must agree between `serve` and `advise`: the advisory and each intruder's priority,
/// flags and encounter.
fn decision(v: &Value) -> Value {
    let i = &v["intruders"][0];
    serde_json::json!({
        "advisory": v["advisory"],
        "priority": i["priority"],
        "flags": i["flags"],
        "encounter": i["encounter"],
        "manoeuvre": v["manoeuvre"]["kind"],
    })
}

#[test]
fn pymavlink_head_on_gets_statustext_and_guidance() {
    if !pymavlink_available() {
        return;
    }
    let port = UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let (_dir, out) = out_file("mav");
    let mut serve = vfrcas()
        .args(["serve", "--mavlink", &format!("127.0.0.1:{port}")])
        .args(["--mode", "guidance", "--ownship-icao", "3C6444"])
        .args([
            "--duration-s",
            "11",
            "--stale-s",
            "1.5",
            "--status-s",
            "1",
            "--out",
        ])
        .arg(&out)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Wait for serve to say that it listens.
    let mut err = BufReader::new(serve.stderr.take().unwrap());
    let mut first = String::new();
    err.read_line(&mut first).unwrap();
    assert!(first.contains("MAVLink listening"), "{first}");
    let script = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/clients/mavlink_head_on.py"
    );
    let client = Command::new("python3")
        .args([script, &port.to_string(), "4", "4"])
        .output()
        .unwrap();
    assert!(
        client.status.success(),
        "{}",
        String::from_utf8_lossy(&client.stderr)
    );
    let mut log = first;
    std::io::Read::read_to_string(&mut err, &mut log).unwrap();
    assert!(serve.wait().unwrap().success(), "{log}");
    let got: Value = serde_json::from_slice(&client.stdout).unwrap();

    // The pilot's message, as pymavlink decoded it.
    let texts: Vec<&str> = got["statustext"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["text"].as_str().unwrap())
        .collect();
    assert!(
        texts
            .first()
            .is_some_and(|t| t.starts_with("VFRCAS RA RIGHT RIGHT 4840D6 HEAD ON")),
        "{texts:?}\n{log}"
    );
    assert_eq!(got["statustext"][0]["severity"], 4, "MAV_SEVERITY_WARNING");
    // The client stops sending: 1.5 s later the pilot is told there are no advisories.
    let last = got["statustext"].as_array().unwrap().last().unwrap();
    assert_eq!(
        last["text"], "VFRCAS NO OWNSHIP POSITION: NO ADVISORIES",
        "{texts:?}"
    );
    assert_eq!(last["severity"], 2, "MAV_SEVERITY_CRITICAL");
    // MAV_TYPE_ONBOARD_CONTROLLER from MAV_COMP_ID_ONBOARD_COMPUTER, about once a second.
    let hb = got["heartbeats"].as_array().unwrap();
    assert!(hb.len() >= 2, "{hb:?}");
    assert_eq!(hb[0]["type"], 18);
    assert_eq!(hb[0]["component"], 191);
    // COLLISION for the ground station: the intruder, a high threat, move horizontally, about
    // once a second, with the closest approach some 20 s ahead.
    let collisions = got["collisions"].as_array().unwrap();
    assert!(collisions.len() >= 2, "{collisions:?}");
    let c = &collisions[0];
    assert_eq!(
        (&c["src"], &c["id"], &c["action"], &c["threat_level"]),
        (&0.into(), &0x4840D6.into(), &3.into(), &2.into()),
        "{c}"
    );
    let ttc = c["time_to_minimum_delta"].as_f64().unwrap();
    assert!((15.0..26.0).contains(&ttc), "{c}");
    // Guidance: a setpoint to the right of north (east of the ownship), turning right.
    let targets = got["targets"].as_array().unwrap();
    assert!(!targets.is_empty(), "{log}");
    let t = &targets[0];
    assert_eq!(t["frame"], 5);
    assert_eq!(t["type_mask"], 0b0000_0101_1100_0000);
    assert!(t["yaw_rate"].as_f64().unwrap() > 0.0, "{t}");
    // The commanded heading swings right: later setpoints lie east of the ownship's meridian.
    let last = targets.last().unwrap();
    assert!(last["vy"].as_f64().unwrap() > 5.0, "{last}");
    assert!(last["lon_deg"].as_f64().unwrap() > 2.0, "{last}");
    assert!((t["alt_m"].as_f64().unwrap() - 1000.0).abs() < 1.0, "{t}");

    // The JSON Lines: the intruder only (the ownship's own transponder is filtered), and the
    // same decisions as `advise` on the same encounter.
    // Once the client stops, the intruder goes stale before the ownship does (its reports
    // carry tslc = 1 s): those last cycles have no traffic.
    let served = lines(&out);
    let good: Vec<&Value> = served
        .iter()
        .filter(|v| v.get("error").is_none())
        .filter(|v| !v["intruders"].as_array().unwrap().is_empty())
        .collect();
    assert!(good.len() >= 10, "{} cycles\n{log}", good.len());
    for v in &good {
        let ids: Vec<&str> = v["intruders"]
            .as_array()
            .unwrap()
            .iter()
            .map(|i| i["id"].as_str().unwrap())
            .collect();
        assert_eq!(ids, ["4840D6"], "{v}");
    }
    let reference = advise_same_encounter(&good, "4840D6");
    for (s, a) in good.iter().zip(&reference) {
        assert_eq!(decision(s), decision(a), "serve {s}\nadvise {a}");
    }
    assert!(log.contains("advisory: VFRCAS RA RIGHT RIGHT"), "{log}");
    assert!(
        log.contains("tracks 1 ") || log.contains("tracks 2 "),
        "{log}"
    );
}

fn sbs_pair(icao: u32, north_m: f64, track_deg: f64, reference: Geodetic) -> [Update; 2] {
    let g = Geodetic::from_local([north_m, 0.0, 1000.0], reference);
    let position = Update {
        icao,
        lat_lon_deg: Some((g.lat_deg, g.lon_deg)),
        altitude_m: Some(1000.0),
        on_ground: Some(false),
        ..Update::default()
    };
    let velocity = Update {
        icao,
        ground_speed_m_s: Some(50.0),
        track_rad: Some(track_deg.to_radians()),
        vertical_rate_m_s: Some(0.0),
        ..Update::default()
    };
    [position, velocity]
}

#[test]
fn an_sbs_feed_over_tcp_gives_the_advise_decisions_and_a_stopped_feed_none() {
    let (_dir, out) = out_file("sbs");
    let (serve, mut feed) = serve_on_sbs(
        &["--duration-s", "7", "--stale-s", "1.5", "--status-s", "1"],
        &out,
    );
    let reference = Geodetic::new(48.0, 2.0, 1000.0).unwrap();
    let start = Instant::now();
    let mut k = 0u32;
    // 3 s of a head-on encounter at 10 Hz, as dump1090 writes it (MSG,3 position and MSG,4
    // velocity apart), with hostile lines mixed in; then the feed goes silent but stays open.
    while start.elapsed() < Duration::from_secs(3) {
        let t = start.elapsed().as_secs_f64();
        let mut text = String::new();
        for u in sbs_pair(0x3C6444, 50.0 * t, 0.0, reference)
            .iter()
            .chain(&sbs_pair(0x4840D6, 2500.0 - 50.0 * t, 180.0, reference))
        {
            text += &format_line(u, "2026/12/13", "12:00:00.000");
            text += "\r\n";
        }
        match k % 10 {
            3 => text += "MSG,3,1,1,ZZZZZZ,1,,,,,,1000,,,48.0,2.0,,,0,0,0,0\r\n",
            5 => text += &format!("{}\r\n", "\u{1}garbage".repeat(100)),
            7 => text += "MSG,4,1,1,4840D6,1,,,,,,,1500,180,,,0,,0,0,0,0\r\n",
            _ => {}
        }
        feed.write_all(text.as_bytes()).unwrap();
        k += 1;
        std::thread::sleep(Duration::from_millis(100));
    }
    let stopped_at = start.elapsed().as_secs_f64();
    let output = serve.wait_with_output().unwrap();
    drop(feed);
    let log = String::from_utf8_lossy(&output.stderr).to_string();
    assert!(output.status.success(), "{log}");
    let served = lines(&out);
    let good: Vec<&Value> = served.iter().filter(|v| v.get("error").is_none()).collect();
    assert!(good.len() >= 8, "{} cycles\n{log}", good.len());
    assert_eq!(good[0]["advisory"]["ra"], "right_right", "{}", good[0]);
    let reference_answers = advise_same_encounter(&good, "4840D6");
    for (s, a) in good.iter().zip(&reference_answers) {
        assert_eq!(decision(s), decision(a), "serve {s}\nadvise {a}");
    }
    // No advisory from a stale track: once the feed is silent, the cycles stop advising.
    // (`t_s` is Unix time; the test's clock counts from the feed's start.)
    let t0 = served[0]["t_s"].as_f64().unwrap();
    let last_good = good.last().unwrap()["t_s"].as_f64().unwrap() - t0;
    // (serve's clock started a little before the feed's: allow for it)
    assert!(last_good < stopped_at + 3.0, "{last_good} {stopped_at}");
    let stale = served
        .iter()
        .find(|v| v.get("error").is_some())
        .unwrap_or_else(|| panic!("no stale-ownship line\n{log}"));
    assert!(
        stale["error"]
            .as_str()
            .unwrap()
            .contains("ownship: no position"),
        "{stale}"
    );
    assert!(log.contains("stale, removed"), "{log}");
    assert!(log.contains("connected"), "{log}");
    // The hostile lines are counted and the operator is told.
    assert!(log.contains(" bad"), "{log}");
    assert!(
        log.contains("invalid") && !log.contains(" 0 invalid"),
        "{log}"
    );
    assert!(log.contains("dropped: SBS-1 line"), "{log}");
}

#[test]
fn a_thousand_tracks_at_once_are_bounded_counted_and_still_advised() {
    let (_dir, out) = out_file("flood");
    let (serve, mut feed) = serve_on_sbs(
        &[
            "--duration-s",
            "4",
            "--max-tracks",
            "800",
            "--status-s",
            "1",
        ],
        &out,
    );
    let reference = Geodetic::new(48.0, 2.0, 1000.0).unwrap();
    let start = Instant::now();
    let mut x = 0x2545_F491_4F6C_DD1D_u64;
    let mut next = move || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x >> 11) as f64 / (1u64 << 53) as f64
    };
    let crowd: Vec<(u32, [f64; 2], f64)> = (0..1000)
        .map(|k| {
            let (r, b) = (8000.0 + 30_000.0 * next(), next() * std::f64::consts::TAU);
            (0x500000 + k, [r * b.cos(), r * b.sin()], next() * 360.0)
        })
        .collect();
    while start.elapsed() < Duration::from_millis(2500) {
        let t = start.elapsed().as_secs_f64();
        let mut text = String::new();
        let mut line = |u: &Update| {
            let l = format_line(u, "2026/12/13", "12:00:00.000");
            // Every line twice: the second is a duplicate.
            text += &format!("{l}\r\n{l}\r\n");
        };
        for u in sbs_pair(0x3C6444, 50.0 * t, 0.0, reference)
            .iter()
            .chain(&sbs_pair(0x4840D6, 2500.0 - 50.0 * t, 180.0, reference))
        {
            line(u);
        }
        for (icao, p, trk) in &crowd {
            let g = Geodetic::from_local([p[0], p[1], 1500.0], reference);
            line(&Update {
                icao: *icao,
                lat_lon_deg: Some((g.lat_deg, g.lon_deg)),
                altitude_m: Some(1500.0),
                ground_speed_m_s: Some(60.0),
                track_rad: Some(trk.to_radians()),
                vertical_rate_m_s: Some(0.0),
                ..Update::default()
            });
        }
        feed.write_all(text.as_bytes()).unwrap();
        std::thread::sleep(Duration::from_millis(250));
    }
    let output = serve.wait_with_output().unwrap();
    drop(feed);
    let log = String::from_utf8_lossy(&output.stderr).to_string();
    assert!(output.status.success(), "{log}");
    let served = lines(&out);
    let good: Vec<&Value> = served.iter().filter(|v| v.get("error").is_none()).collect();
    // 5 Hz for about 3.5 s once the ownship is heard.
    assert!(good.len() >= 12, "{} cycles\n{log}", good.len());
    let most = good
        .iter()
        .map(|v| v["intruders"].as_array().unwrap().len())
        .max()
        .unwrap();
    assert_eq!(
        most, 799,
        "the table holds 800 tracks, one of them the ownship"
    );
    assert!(good
        .iter()
        .any(|v| v["advisory"]["ra"] == "right_right" && v["advisory"]["intruder"] == "4840D6"));
    let last_status = log
        .lines()
        .rfind(|l| l.contains("feeds:"))
        .unwrap_or_default()
        .to_string();
    assert!(last_status.contains("tracks 800 "), "{last_status}");
    assert!(!last_status.contains(" 0 table full"), "{last_status}");
    assert!(!last_status.contains(" 0 duplicate"), "{last_status}");
}

#[test]
fn the_real_beast_capture_over_tcp_makes_a_track_and_garbage_is_counted() {
    let capture = std::fs::read(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../data/adsb/sample_dump1090.bin"
    ))
    .expect("data/adsb/sample_dump1090.bin");
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = listener.local_addr().unwrap();
    let serve = vfrcas()
        .args([
            "serve",
            "--beast",
            &addr.to_string(),
            "--ownship-icao",
            "3C6444",
        ])
        .args(["--duration-s", "2.5", "--status-s", "1"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let (mut feed, _) = listener.accept().unwrap();
    // Garbage, the capture in odd-sized pieces, and a frame cut short at the end.
    feed.write_all(b"\x00\xffnot beast\x1a\x39").unwrap();
    for piece in capture.chunks(37) {
        feed.write_all(piece).unwrap();
    }
    feed.write_all(&capture[..10]).unwrap();
    let output = serve.wait_with_output().unwrap();
    let log = String::from_utf8_lossy(&output.stderr).to_string();
    assert!(output.status.success(), "{log}");
    // The one ADS-B aircraft of the capture (TRA89M over Toulouse) becomes a track.
    assert!(log.contains("new track 48520A"), "{log}");
    let status = log.lines().rfind(|l| l.contains("feeds:")).unwrap();
    assert!(status.contains("Beast 127.0.0.1:"), "{status}");
    assert!(status.contains("239 frames"), "{status}");
    assert!(!status.contains(" 0 bytes discarded"), "{status}");
    assert!(status.contains("3 positions"), "{status}");
    // No ownship (3C6444 is not in the capture): no advisory line at all.
    assert!(output.stdout.is_empty());
}

/// A guided-mode autopilot in the loop: the test flies the ownship by the
/// SET_POSITION_TARGET_GLOBAL_INT setpoints that `serve --mode guidance` sends (heading from
/// the setpoint's velocity, the yaw rate as feed-forward, at most 0.35 rad/s), reports it with
/// GLOBAL_POSITION_INT, and flies a head-on intruder at it. The guidance must turn it right and
/// keep it well clear.
#[test]
fn a_guided_autopilot_following_the_setpoints_avoids_a_head_on_intruder() {
    use vfrcas_formats::mavlink::{Encoder, GlobalPosition, Message, Parser};
    let port = UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let mut serve = vfrcas()
        .args(["serve", "--mavlink", &format!("127.0.0.1:{port}")])
        .args([
            "--mode",
            "guidance",
            "--duration-s",
            "32",
            "--status-s",
            "0",
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut err = BufReader::new(serve.stderr.take().unwrap());
    let mut first = String::new();
    err.read_line(&mut first).unwrap();
    assert!(first.contains("MAVLink listening"), "{first}");

    let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
    sock.set_nonblocking(true).unwrap();
    let to = format!("127.0.0.1:{port}");
    let reference = Geodetic::new(48.0, 2.0, 1000.0).unwrap();
    let (mut enc, mut parser) = (Encoder::new(1, 1), Parser::new());
    let (mut own, mut heading, speed) = ([0.0f64, 0.0], 0.0f64, 50.0);
    let mut intruder = [2500.0f64, 0.0];
    let mut setpoint: Option<(f64, f64, Instant)> = None; // (heading, yaw rate, when)
    let (mut min_d, mut max_east, mut setpoints) = (f64::INFINITY, 0.0f64, 0);
    let (start, dt) = (Instant::now(), 0.05);
    let mut k = 0u64;
    while start.elapsed() < Duration::from_secs(30) {
        let mut buf = [0u8; 2048];
        while let Ok(n) = sock.recv(&mut buf) {
            for f in parser.push_datagram(&buf[..n]) {
                if let Message::PositionTarget(p) = f.message {
                    setpoints += 1;
                    let h = p.vel_ned_m_s[1].atan2(p.vel_ned_m_s[0]);
                    setpoint = Some((h, p.yaw_rate_rad_s, Instant::now()));
                }
            }
        }
        // The autopilot: follow a fresh setpoint, else hold the heading.
        if let Some((h, rate, _)) = setpoint.filter(|s| s.2.elapsed() < Duration::from_millis(500))
        {
            let err = (h - heading + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
                - std::f64::consts::PI;
            heading += (rate + 1.0 * err).clamp(-0.35, 0.35) * dt;
        }
        own[0] += speed * heading.cos() * dt;
        own[1] += speed * heading.sin() * dt;
        intruder[0] -= 50.0 * dt;
        min_d = min_d.min((own[0] - intruder[0]).hypot(own[1] - intruder[1]));
        max_east = max_east.max(own[1]);
        if k % 2 == 0 {
            let g = Geodetic::from_local([own[0], own[1], 1000.0], reference);
            let t_ms = (start.elapsed().as_secs_f64() * 1000.0) as u32;
            let pos = GlobalPosition {
                time_boot_ms: t_ms,
                lat_deg: g.lat_deg,
                lon_deg: g.lon_deg,
                alt_msl_m: 1000.0,
                vel_neu_m_s: [speed * heading.cos(), speed * heading.sin(), 0.0],
            };
            let gi = Geodetic::from_local([intruder[0], intruder[1], 1000.0], reference);
            let traffic = Update {
                icao: 0x4840D6,
                lat_lon_deg: Some((gi.lat_deg, gi.lon_deg)),
                altitude_m: Some(1000.0),
                ground_speed_m_s: Some(50.0),
                track_rad: Some(std::f64::consts::PI),
                vertical_rate_m_s: Some(0.0),
                ..Update::default()
            };
            let mut datagram = enc.global_position(&pos);
            datagram.extend(enc.adsb_vehicle(&traffic, 1));
            sock.send_to(&datagram, &to).unwrap();
        }
        k += 1;
        // Keep to real time.
        let next = start + Duration::from_secs_f64(k as f64 * dt);
        if let Some(wait) = next.checked_duration_since(Instant::now()) {
            std::thread::sleep(wait);
        }
    }
    let mut log = first;
    std::io::Read::read_to_string(&mut err, &mut log).unwrap();
    assert!(serve.wait().unwrap().success(), "{log}");
    eprintln!("guided loop: {setpoints} setpoints, closest approach {min_d:.0} m, {max_east:.0} m east at most, {:.0} m east at the end", own[1]);
    assert!(setpoints > 50, "{setpoints} setpoints\n{log}");
    assert!(
        max_east > 300.0,
        "the ownship never turned right: {max_east} m\n{log}"
    );
    // The head-on plan clears the collision point by d_c = 500 m (eq. 7).
    assert!(min_d > 450.0, "closest approach {min_d} m\n{log}");
}

//! End-to-end tests of `vfrcas serve --mode guidance` with simulated autopilots that behave
//! like the real ones (issue 12): `tests/clients/autopilot_sim.py` (pymavlink) plays
//! ArduPlane, ArduCopter or PX4 and its ADS-B receiver, flies a point-mass vehicle in real time
//! by what that autopilot does with the commands and setpoints vfrcas sends (the semantics of
//! /work/autopilots-research.md: ArduPlane uses only the altitude of a
//! SET_POSITION_TARGET_GLOBAL_INT, takes DO_REPOSITION only as COMMAND_INT, goes GUIDED on its
//! change-mode flag, flies GUIDED_CHANGE_HEADING only in GUIDED; ArduCopter ignores setpoints
//! outside GUIDED and stops a velocity target after 3 s; PX4 wants DO_REPOSITION param2 = 1 and
//! loiters at the point), answers with COMMAND_ACK as the real one does, and reports what it
//! flew and received. A head-on intruder comes at it; the tests check what was sent to which
//! autopilot, that it went around the intruder on the right side and that its mode was given
//! back.
//!
//! The encounters are shortened by their geometry (a faster intruder, a nearer start), not by
//! the clock: serve runs in real time.

mod common;

use common::{pymavlink_available, vfrcas};
use serde_json::Value;
use std::io::{BufRead, BufReader, Read};
use std::net::UdpSocket;
use std::process::{Command, Stdio};
use std::time::Instant;

/// The NMAC volume: 500 ft horizontally, 100 ft vertically, m.
const NMAC_H_M: f64 = 152.4;
const NMAC_V_M: f64 = 30.48;

/// What a run gave: the simulator's report, serve's output lines and its log.
struct Run {
    sim: Value,
    lines: Vec<Value>,
    log: String,
    wall_s: f64,
}

impl Run {
    /// The commands the autopilot received (COMMAND_INT and COMMAND_LONG), in order.
    fn commands(&self) -> Vec<&Value> {
        self.sim["commands"].as_array().unwrap().iter().collect()
    }

    /// Those with MAV_CMD `id`.
    fn command(&self, id: u64) -> Vec<&Value> {
        self.commands()
            .into_iter()
            .filter(|c| c["command"] == id)
            .collect()
    }

    fn count(&self, message: &str) -> u64 {
        self.sim["messages"][message]["count"].as_u64().unwrap_or(0)
    }

    fn f(&self, key: &str) -> f64 {
        self.sim[key]
            .as_f64()
            .unwrap_or_else(|| panic!("{key} in {}", self.sim))
    }

    /// The modes flown: (when, custom_mode).
    fn modes(&self) -> Vec<(f64, u64)> {
        self.sim["modes"]
            .as_array()
            .unwrap()
            .iter()
            .map(|m| (m[0].as_f64().unwrap(), m[1].as_u64().unwrap()))
            .collect()
    }

    fn texts(&self) -> Vec<&str> {
        self.sim["statustext"]
            .as_array()
            .unwrap()
            .iter()
            .map(|s| s["text"].as_str().unwrap())
            .collect()
    }

    /// What the test tells when it fails: the simulator's summary and serve's log.
    fn story(&self) -> String {
        let mut s = self.sim.clone();
        if let Some(o) = s.as_object_mut() {
            o.remove("setpoints");
            o.remove("collisions");
        }
        format!("simulator: {s}\nserve:\n{}", self.log)
    }

    /// The kinds of manoeuvre in serve's output lines, in order, without repeats.
    fn manoeuvres(&self) -> Vec<String> {
        let mut kinds: Vec<String> = Vec::new();
        for v in &self.lines {
            let k = v["manoeuvre"]["kind"].as_str().unwrap_or("-").to_string();
            if kinds.last() != Some(&k) {
                kinds.push(k);
            }
        }
        kinds
    }
}

/// Runs `vfrcas serve --mode guidance` on a fresh port for at most `serve_s` with `extra`
/// arguments, and the simulator `kind` with `sim_args` against it; serve is stopped when the
/// simulator ends.
fn run(name: &str, serve_s: f64, extra: &[&str], kind: &str, sim_args: &[&str]) -> Run {
    let start = Instant::now();
    let port = UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let dir = tempfile::Builder::new()
        .prefix(&format!("vfrcas-ap-{name}-"))
        .tempdir()
        .unwrap();
    let out = dir.path().join("advisories.jsonl");
    let mut serve = vfrcas()
        .args(["serve", "--mavlink", &format!("127.0.0.1:{port}")])
        .args(["--mode", "guidance", "--status-s", "1"])
        .args(["--duration-s", &serve_s.to_string()])
        .args(extra)
        .arg("--out")
        .arg(&out)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut err = BufReader::new(serve.stderr.take().unwrap());
    let mut first = String::new();
    err.read_line(&mut first).unwrap();
    assert!(first.contains("MAVLink listening"), "{first}");
    // the rest of the log, read as it comes so that the pipe never fills
    let reader = std::thread::spawn(move || {
        let mut rest = String::new();
        let _ = err.read_to_string(&mut rest);
        rest
    });
    let script = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/clients/autopilot_sim.py"
    );
    let client = Command::new("python3")
        .arg(script)
        .args([kind, &port.to_string()])
        .args(sim_args)
        .output()
        .unwrap();
    // serve runs for its duration unless the simulator ended first
    if serve.try_wait().unwrap().is_none() {
        let _ = serve.kill();
    }
    let _ = serve.wait();
    let log = first + &reader.join().unwrap();
    assert!(
        client.status.success(),
        "simulator failed: {}\nserve:\n{log}",
        String::from_utf8_lossy(&client.stderr)
    );
    let sim: Value = serde_json::from_slice(&client.stdout).unwrap_or_else(|e| {
        panic!(
            "simulator output: {e}: {}",
            String::from_utf8_lossy(&client.stdout)
        )
    });
    let lines = std::fs::read_to_string(&out)
        .unwrap_or_default()
        .lines()
        .filter_map(|l| serde_json::from_str(l).ok())
        .collect();
    let r = Run {
        sim,
        lines,
        log,
        wall_s: start.elapsed().as_secs_f64(),
    };
    eprintln!(
        "{name}: {:.0} s; closest {:.0} m horizontally ({:.0} m vertically) at {:.1} s, east {:.0}..{:.0} m; modes {:?}; messages {}; manoeuvres {:?}",
        r.wall_s,
        r.f("min_horizontal_m"),
        r.f("vertical_at_min_horizontal_m"),
        r.f("t_min_horizontal_s"),
        r.f("min_east_m"),
        r.f("max_east_m"),
        r.modes(),
        r.sim["messages"],
        r.manoeuvres(),
    );
    r
}

/// Outside the NMAC volume at every moment.
fn assert_no_nmac(r: &Run) {
    assert!(
        r.sim["nmac"] == false
            && (r.f("min_horizontal_m") > NMAC_H_M
                || r.f("vertical_at_min_horizontal_m") > NMAC_V_M),
        "NMAC\n{}",
        r.story()
    );
}

/// The east offsets of the track flown (the intruder comes from the north: east is the right
/// of a northbound ownship).
fn east_extent(r: &Run) -> (f64, f64) {
    (r.f("min_east_m"), r.f("max_east_m"))
}

/// ArduPlane in AUTO on its mission leg north at 25 m/s; a head-on intruder 3 km ahead at
/// 50 m/s. vfrcas must take it into GUIDED with COMMAND_INT DO_REPOSITION (change-mode flag),
/// then steer it with GUIDED_CHANGE_HEADING (ArduPlane answers FAILED outside GUIDED), never
/// with SET_POSITION_TARGET_GLOBAL_INT (ArduPlane uses only its altitude), turn it right, and
/// give it back AUTO with DO_SET_MODE when the manoeuvre is over. Its streams are set to 5 Hz
/// (SRn_POSITION etc.), see `a_stock_arducopter_gets_its_streams_requested` for the default.
#[test]
fn arduplane_in_auto_is_repositioned_into_guided_steered_by_heading_and_given_back_auto() {
    if !pymavlink_available() {
        return;
    }
    let r = run(
        "arduplane",
        150.0,
        &[],
        "arduplane",
        &[
            "--seconds",
            "120",
            "--intruder-speed",
            "50",
            "--stream-hz",
            "5",
            "--end-when-back",
        ],
    );
    let story = r.story();
    // no lateral guidance by setpoint to a Plane
    assert_eq!(r.count("SET_POSITION_TARGET_GLOBAL_INT"), 0, "{story}");
    // the first guidance: DO_REPOSITION as COMMAND_INT, change-mode flag, AMSL frame, at the
    // ownship's altitude, while in AUTO; accepted
    let repositions = r.command(192);
    let first = repositions.first().unwrap_or_else(|| panic!("{story}"));
    assert_eq!(first["msg"], "COMMAND_INT", "{story}");
    assert_eq!(first["params"][1], 1.0, "{first}");
    assert_eq!(first["frame"], 5, "{first}");
    assert!(
        (first["z"].as_f64().unwrap() - 1000.0).abs() < 5.0,
        "{first}"
    );
    assert_eq!(first["mode"], 10, "{first}");
    assert!(
        repositions
            .iter()
            .all(|c| c["msg"] == "COMMAND_INT" && c["result"] == 0),
        "{story}"
    );
    // its point is ahead and to the right (east of north), at least 200 m away
    let (lat, lon) = (
        first["x"].as_f64().unwrap() * 1e-7,
        first["y"].as_f64().unwrap() * 1e-7,
    );
    assert!(lat > 48.0 + 150.0 / 111_200.0 && lon >= 2.0, "{first}");
    // GUIDED_CHANGE_HEADING only once GUIDED, always accepted, first to the right
    let headings = r.command(43002);
    assert!(!headings.is_empty(), "{story}");
    assert!(
        headings
            .iter()
            .all(|c| c["mode"] == 15 && c["result"] == 0 && c["msg"] == "COMMAND_INT"),
        "{story}"
    );
    let h0 = headings[0]["params"][1].as_f64().unwrap();
    assert!(h0 > 0.0 && h0 < 90.0, "a right turn first: {h0}");
    assert!(
        r.sim["acks"]
            .as_array()
            .unwrap()
            .iter()
            .all(|a| a["result"] == 0),
        "every command accepted\n{story}"
    );
    // into GUIDED by the reposition, back to AUTO by DO_SET_MODE at the end
    let modes = r.modes();
    assert_eq!(modes[1].1, 15, "{story}");
    let back = r.command(176);
    assert!(!back.is_empty(), "{story}");
    assert!(back
        .iter()
        .all(|c| c["params"][0] == 1.0 && c["params"][1] == 10.0));
    assert_eq!(r.sim["final"]["mode"], 10, "given back AUTO\n{story}");
    // right of the intruder, around it: the DMS keeps the small-UAS well clear (2000 ft,
    // 609.6 m). The simulated Plane banks at most 45 degrees (ROLL_LIMIT_DEG) where the DMS
    // plans 60, and its heading loop lags: 100 m less is allowed.
    let (west, east) = east_extent(&r);
    assert!(west > -20.0 && east > 300.0, "turned right\n{story}");
    assert!(r.f("min_horizontal_m") > 509.0, "{story}");
    assert_no_nmac(&r);
    assert!(
        r.texts()[0].starts_with("VFRCAS RA RIGHT RIGHT 4840D6"),
        "{story}"
    );
}

/// The same encounter: the manoeuvre must be flown to its end (escape, return, capture) and
/// the mode given back once, at the end.
#[test]
fn arduplane_flies_the_whole_manoeuvre_without_it_being_dropped() {
    if !pymavlink_available() {
        return;
    }
    let r = run(
        "arduplane-whole",
        150.0,
        &[],
        "arduplane",
        &[
            "--seconds",
            "120",
            "--intruder-speed",
            "50",
            "--stream-hz",
            "5",
            "--end-when-back",
        ],
    );
    let dropped: Vec<&Value> = r
        .lines
        .iter()
        .filter(|v| v.get("manoeuvre_not_flown").is_some())
        .collect();
    assert!(dropped.is_empty(), "{dropped:?}\n{}", r.story());
    assert_eq!(r.command(176).len(), 1, "{}", r.story());
    let kinds = r.manoeuvres();
    assert!(kinds.iter().any(|k| k == "capture"), "{kinds:?}");
}

/// A PX4 quadrotor hovering in Hold, nose north; an intruder 2.4 km north at 60 m/s. PX4 takes
/// no setpoint outside OFFBOARD: vfrcas must move it by COMMAND_INT DO_REPOSITION (param2 = 1,
/// param4 NaN so that its yaw is kept, param1 the move's speed), to the right of the nose.
#[test]
fn px4_multicopter_hovering_in_hold_is_moved_by_repositions() {
    if !pymavlink_available() {
        return;
    }
    let r = run(
        "px4-copter",
        80.0,
        &[],
        "px4-copter",
        &[
            "--seconds",
            "70",
            "--range-m",
            "2400",
            "--intruder-speed",
            "60",
            "--end-when-back",
        ],
    );
    let story = r.story();
    assert_eq!(r.count("SET_POSITION_TARGET_GLOBAL_INT"), 0, "{story}");
    let repositions = r.command(192);
    assert!(repositions.len() > 5, "{story}");
    for c in &repositions {
        assert_eq!(c["msg"], "COMMAND_INT", "{c}");
        assert_eq!(c["params"][1], 1.0, "{c}");
        assert!(c["params"][3].is_null(), "param4 NaN, the yaw kept: {c}");
        let speed = c["params"][0].as_f64().unwrap();
        assert!(speed > 0.0 && speed <= 10.0 + 1e-6, "the move's speed: {c}");
        assert_eq!(c["result"], 0, "{c}");
    }
    let (west, east) = east_extent(&r);
    eprintln!(
        "PX4 multicopter: {} repositions, {east:.0} m east at most, closest {:.0} m",
        repositions.len(),
        r.f("min_horizontal_m")
    );
    assert!(west > -5.0 && east > 250.0, "{story}");
    assert!(r.f("min_horizontal_m") > 300.0, "{story}");
    assert_no_nmac(&r);
}

/// ArduCopter hovering in GUIDED, nose north; an intruder 2.4 km north at 60 m/s. vfrcas must
/// move it sideways with velocity-only SET_POSITION_TARGET_GLOBAL_INT (type_mask 0x05C7,
/// frame 5) at the cycle rate (well inside GUID_TIMEOUT 3 s), to the right of the nose.
#[test]
fn arducopter_hovering_in_guided_moves_sideways_on_velocity_setpoints() {
    if !pymavlink_available() {
        return;
    }
    let r = run(
        "arducopter",
        90.0,
        &[],
        "arducopter",
        &[
            "--seconds",
            "75",
            "--range-m",
            "2400",
            "--intruder-speed",
            "60",
            "--stream-hz",
            "5",
            "--end-when-back",
        ],
    );
    let story = r.story();
    let sps = r.sim["setpoints"].as_array().unwrap();
    assert!(sps.len() > 50, "{story}");
    for s in sps {
        assert_eq!(s["type_mask"], 0x05C7, "{s}");
        assert_eq!(s["frame"], 5, "{s}");
        assert_eq!(s["used"], "velocity", "{s}");
        assert_eq!(s["mode"], 4, "{s}");
        assert_eq!(s["yaw_rate"], 0.0, "the nose is held: {s}");
    }
    assert_eq!(r.sim["setpoints_ignored"], 0, "{story}");
    // sideways to the right (east), level, at up to 10 m/s
    let (west, east) = east_extent(&r);
    assert!(west > -5.0 && east > 300.0, "{story}");
    assert!((r.sim["final"]["alt"].as_f64().unwrap() - 1000.0).abs() < 5.0);
    // Best effort: 10 m/s for ~40 s cannot reach the 609.6 m well clear against a 60 m/s
    // intruder; the DMS predicts about 380 m and the move is flown as predicted.
    assert!(r.f("min_horizontal_m") > 300.0, "{story}");
    assert_no_nmac(&r);
    // no command needed but the stream requests (nothing else is sent to a guided copter)
    assert!(r.commands().iter().all(|c| c["command"] == 511), "{story}");
    // stopped by a zero-velocity setpoint when the move ends, not left to coast until its
    // GUID_TIMEOUT (which then only times out the stop itself)
    let last = sps.last().unwrap();
    assert_eq!(last["v"], serde_json::json!([0.0, 0.0, 0.0]), "{last}");
    assert!(r.sim["guided_timeouts"].as_u64().unwrap() <= 1, "{story}");
    assert_eq!(r.sim["final"]["mode"], 4);
}

/// A stock ArduCopter streams nothing until asked (every SRn_ rate 0): vfrcas must ask for
/// GLOBAL_POSITION_INT on its first HEARTBEAT, or it never has an ownship.
#[test]
fn a_stock_arducopter_gets_its_streams_requested() {
    if !pymavlink_available() {
        return;
    }
    let r = run(
        "arducopter-stock",
        12.0,
        &[],
        "arducopter",
        &[
            "--seconds",
            "10",
            "--range-m",
            "2400",
            "--intruder-speed",
            "60",
        ],
    );
    let asked: Vec<u64> = r
        .command(511)
        .iter()
        .map(|c| c["params"][0].as_f64().unwrap() as u64)
        .collect();
    assert!(
        asked.contains(&33),
        "GLOBAL_POSITION_INT asked for: {asked:?}\n{}",
        r.story()
    );
    assert!(
        r.count("SET_POSITION_TARGET_GLOBAL_INT") > 0,
        "{}",
        r.story()
    );
}

/// ArduCopter in LOITER: setpoints alone would be ignored. vfrcas must first send
/// DO_REPOSITION with the change-mode flag (ACCEPTED, into GUIDED), then velocity setpoints,
/// and give LOITER back at the end.
#[test]
fn arducopter_in_loiter_is_repositioned_into_guided_then_moved_and_given_back_loiter() {
    if !pymavlink_available() {
        return;
    }
    let r = run(
        "arducopter-loiter",
        90.0,
        &[],
        "arducopter-loiter",
        &[
            "--seconds",
            "75",
            "--range-m",
            "2400",
            "--intruder-speed",
            "60",
            "--stream-hz",
            "5",
            "--end-when-back",
        ],
    );
    let story = r.story();
    let repositions = r.command(192);
    let first = repositions.first().unwrap_or_else(|| panic!("{story}"));
    assert_eq!(
        (&first["msg"], &first["mode"], &first["result"]),
        (&"COMMAND_INT".into(), &5.into(), &0.into()),
        "{first}"
    );
    assert_eq!(first["params"][1], 1.0, "{first}");
    let modes = r.modes();
    assert_eq!(modes[1].1, 4, "GUIDED by the reposition\n{story}");
    let sps = r.sim["setpoints"].as_array().unwrap();
    let used = sps.iter().filter(|s| s["used"] == "velocity").count();
    assert!(used > 50, "{story}");
    // setpoints sent before the HEARTBEAT showed GUIDED would be ignored silently
    let ignored = r.sim["setpoints_ignored"].as_u64().unwrap();
    assert!(ignored <= 2, "{ignored} setpoints outside GUIDED\n{story}");
    let back = r.command(176);
    assert!(
        back.iter()
            .any(|c| c["params"][1] == 5.0 && c["result"] == 0),
        "{story}"
    );
    assert_eq!(r.sim["final"]["mode"], 5, "given back LOITER\n{story}");
    let (west, east) = east_extent(&r);
    assert!(west > -5.0 && east > 250.0, "{story}");
    assert!(r.f("min_horizontal_m") > 300.0, "{story}");
    assert_no_nmac(&r);
}

/// PX4 fixed wing in Mission, north at 22 m/s; an intruder 3 km ahead at 50 m/s. PX4 takes no
/// setpoint outside OFFBOARD: vfrcas must send COMMAND_INT DO_REPOSITION with param2 = 1
/// (newer PX4 answers UNSUPPORTED otherwise), which puts it in Hold flying to the point; and
/// give it back Mission (DO_SET_MODE main 4, sub 4).
#[test]
fn px4_fixed_wing_in_mission_is_repositioned_around_the_intruder_and_given_back_its_mission() {
    if !pymavlink_available() {
        return;
    }
    // the whole manoeuvre is flown (the escape, the wait until turning back is clear, the
    // return and the capture) before Mission is given back: about two minutes at 30 m/s
    let r = run(
        "px4-plane",
        190.0,
        &[],
        "px4-plane",
        &[
            "--seconds",
            "175",
            "--own-speed",
            "30",
            "--intruder-speed",
            "50",
            "--end-when-back",
        ],
    );
    let story = r.story();
    assert_eq!(r.count("SET_POSITION_TARGET_GLOBAL_INT"), 0, "{story}");
    let repositions = r.command(192);
    assert!(repositions.len() > 5, "{story}");
    for c in &repositions {
        assert_eq!(c["msg"], "COMMAND_INT", "{c}");
        assert_eq!(c["params"][1], 1.0, "{c}");
        assert_eq!(c["result"], 0, "{c}");
        assert!((c["z"].as_f64().unwrap() - 1000.0).abs() < 5.0, "AMSL: {c}");
    }
    assert_eq!(repositions[0]["mode"], 0x0404_0000, "{story}");
    assert!(r.command(43002).is_empty(), "{story}");
    let modes = r.modes();
    assert_eq!(modes[1].1, 0x0304_0000, "Hold by the reposition\n{story}");
    let back = r.command(176);
    assert!(
        back.iter()
            .any(|c| c["params"][1] == 4.0 && c["params"][2] == 4.0 && c["result"] == 0),
        "{story}"
    );
    assert_eq!(
        r.sim["final"]["mode"], 0x0404_0000,
        "Mission again\n{story}"
    );
    let (west, east) = east_extent(&r);
    assert!(west > -20.0 && east > 300.0, "turned right\n{story}");
    // the 609.6 m well clear, less 100 m for a bank limit of 50 degrees (FW_R_LIM) against the
    // 60 planned and the 1 s between reposition points
    assert!(r.f("min_horizontal_m") > 509.0, "{story}");
    assert_no_nmac(&r);
}

/// No fix from the start: GLOBAL_POSITION_INT at 0, 0 (and no GPS_RAW_INT).
#[test]
fn an_autopilot_at_zero_zero_from_the_start_is_no_ownship_and_no_advisory() {
    if !pymavlink_available() {
        return;
    }
    let r = run(
        "nofix-zero",
        6.0,
        &[],
        "arduplane",
        &[
            "--seconds",
            "5.5",
            "--zero-position",
            "--no-gps-raw",
            "--stream-hz",
            "5",
        ],
    );
    no_fix_checks(&r, "GLOBAL_POSITION_INT at latitude 0, longitude 0", 0.0);
}

/// No fix from the start: GPS_RAW_INT fix type 1 with a real-looking position.
#[test]
fn an_autopilot_without_a_3d_fix_from_the_start_is_no_ownship_and_no_advisory() {
    if !pymavlink_available() {
        return;
    }
    let r = run(
        "nofix-type1",
        6.0,
        &[],
        "arduplane",
        &["--seconds", "5.5", "--gps-fix", "1", "--stream-hz", "5"],
    );
    no_fix_checks(&r, "no 3D GNSS fix (GPS_RAW_INT fix type 1)", 0.0);
}

/// The fix lost during an advisory: GLOBAL_POSITION_INT goes to 0, 0 (no GPS_RAW_INT).
#[test]
fn an_autopilot_falling_to_zero_zero_is_no_ownship_and_no_advisory() {
    if !pymavlink_available() {
        return;
    }
    let r = run(
        "lostfix-zero",
        7.0,
        &[],
        "arduplane",
        &[
            "--seconds",
            "6.5",
            "--zero-position",
            "--no-gps-raw",
            "--stream-hz",
            "5",
            "--no-fix-after",
            "3",
        ],
    );
    no_fix_checks(&r, "GLOBAL_POSITION_INT at latitude 0, longitude 0", 3.0);
}

/// The fix lost during an advisory: GPS_RAW_INT fix type 1, the position still real-looking.
#[test]
fn an_autopilot_losing_its_3d_fix_is_no_ownship_and_no_advisory() {
    if !pymavlink_available() {
        return;
    }
    let r = run(
        "lostfix-type1",
        7.0,
        &[],
        "arduplane",
        &[
            "--seconds",
            "6.5",
            "--gps-fix",
            "1",
            "--stream-hz",
            "5",
            "--no-fix-after",
            "3",
        ],
    );
    no_fix_checks(&r, "no 3D GNSS fix (GPS_RAW_INT fix type 1)", 3.0);
}

/// From `lost_s` on (the simulator's clock): serve's log gives the reason, the output line an
/// error naming the ownship, the pilot the no-ownship text and no advisory text.
fn no_fix_checks(r: &Run, why: &str, lost_s: f64) {
    let story = r.story();
    assert!(r.log.contains("ownship position none: "), "{story}");
    assert!(r.log.contains(why), "{story}");
    let errors: Vec<&str> = r.lines.iter().filter_map(|v| v["error"].as_str()).collect();
    assert!(
        errors
            .iter()
            .any(|e| e.contains("ownship: no position") && e.contains(why)),
        "{errors:?}\n{story}"
    );
    let texts = r.sim["statustext"].as_array().unwrap();
    let lost = texts
        .iter()
        .find(|s| s["text"] == "VFRCAS NO OWNSHIP POSITION: NO ADVISORIES")
        .unwrap_or_else(|| panic!("{story}"));
    let t_lost = lost["t"].as_f64().unwrap();
    assert!(t_lost >= lost_s && t_lost < lost_s + 1.5, "{lost}");
    assert!(
        !texts.iter().any(|s| s["t"].as_f64().unwrap() >= t_lost
            && s["text"].as_str().unwrap().starts_with("VFRCAS RA")),
        "{texts:?}"
    );
    // no guidance after the loss
    assert!(
        r.commands()
            .iter()
            .all(|c| c["command"] == 511 || c["t"].as_f64().unwrap() < t_lost),
        "{story}"
    );
}

/// Traffic without altitude (no ADSB_FLAGS_VALID_ALTITUDE), head-on 2 km ahead: traffic
/// information only, no resolution.
#[test]
fn traffic_without_altitude_gets_traffic_information_and_no_resolution() {
    if !pymavlink_available() {
        return;
    }
    let r = run(
        "noalt",
        6.0,
        &[],
        "arduplane",
        &["--seconds", "5.5", "--range-m", "2000", "--no-altitude"],
    );
    let story = r.story();
    let info: Vec<&Value> = r
        .lines
        .iter()
        .filter_map(|v| v["traffic_without_altitude"].as_array())
        .flatten()
        .collect();
    assert!(!info.is_empty(), "{story}");
    assert!(
        info.iter()
            .all(|i| i["id"] == "4840D6" && i["alert_level"] == "traffic"),
        "{info:?}"
    );
    assert!(
        r.lines
            .iter()
            .all(|v| v["advisory"]["ra"].as_str().is_none_or(|ra| ra == "none")),
        "{story}"
    );
    let texts = r.texts();
    assert!(
        texts
            .iter()
            .any(|t| t.starts_with("VFRCAS TRAFFIC 4840D6 ALT UNKNOWN")),
        "{texts:?}"
    );
    assert!(
        !texts.iter().any(|t| t.starts_with("VFRCAS RA")),
        "{texts:?}"
    );
    let c = &r.sim["collisions"].as_array().unwrap();
    assert!(
        c.iter()
            .any(|c| c["id"] == 0x4840D6 && c["threat_level"] == 1 && c["action"] == 1),
        "{c:?}"
    );
    assert!(!c.iter().any(|c| c["threat_level"] == 2), "{c:?}");
    assert!(r.commands().iter().all(|c| c["command"] == 511), "{story}");
}

/// The ownship stops reporting while a resolution is in force: once it is stale the ground
/// station is told the threat is no longer assessed (COLLISION threat none for the intruder).
#[test]
fn a_stale_ownship_ends_the_threat_report() {
    if !pymavlink_available() {
        return;
    }
    let r = run(
        "stale",
        9.0,
        &["--stale-s", "1.5"],
        "arduplane",
        &[
            "--seconds",
            "8.5",
            "--own-silent-after",
            "4",
            "--stream-hz",
            "5",
        ],
    );
    let story = r.story();
    let c = r.sim["collisions"].as_array().unwrap();
    let threat = c
        .iter()
        .find(|c| c["id"] == 0x4840D6 && c["threat_level"] == 2)
        .unwrap_or_else(|| panic!("{story}"));
    assert!(threat["t"].as_f64().unwrap() < 4.0, "{threat}");
    let end = c
        .iter()
        .find(|c| c["id"] == 0x4840D6 && c["threat_level"] == 0)
        .unwrap_or_else(|| panic!("no threat-none COLLISION\n{story}"));
    // stale 1.5 s after the last position sent (5 Hz), give or take a cycle and the datagrams
    let t = end["t"].as_f64().unwrap();
    let last = r.f("own_last_sent_t");
    assert!(
        (last + 1.3..last + 2.0).contains(&t),
        "stale 1.5 s after {last} s: {t}"
    );
    assert_eq!(end["action"], 0);
    let texts = r.texts();
    assert!(
        texts.contains(&"VFRCAS NO OWNSHIP POSITION: NO ADVISORIES"),
        "{texts:?}"
    );
}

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

use serde_json::Value;
use std::io::{BufRead, BufReader, Read};
use std::net::UdpSocket;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The NMAC volume: 500 ft horizontally, 100 ft vertically, m.
const NMAC_H_M: f64 = 152.4;
const NMAC_V_M: f64 = 30.48;

fn vfrcas() -> Command {
    Command::new(env!("CARGO_BIN_EXE_vfrcas"))
}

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
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/clients/autopilot_sim.py");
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

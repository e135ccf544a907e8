//! The `vfrcas` command as a user runs it: real files, bad files, and the `advise` contract.

use std::io::Write;
use std::path::PathBuf;
use std::process::{Command, Output, Stdio};

fn vfrcas(args: &[&str], stdin: &str) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_vfrcas"))
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary runs");
    // a command that fails before reading its input (a bad --config) may close stdin first
    match child.stdin.take().unwrap().write_all(stdin.as_bytes()) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => {}
        r => r.unwrap(),
    }
    child.wait_with_output().unwrap()
}

/// A fresh directory for one test's outputs, removed when the test ends (pass or fail).
fn tmp(name: &str) -> tempfile::TempDir {
    tempfile::Builder::new()
        .prefix(&format!("vfrcas-cli-{name}-"))
        .tempdir()
        .unwrap()
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

#[test]
fn advise_answers_every_line_and_survives_bad_ones() {
    let good = r#"{"t_s": 0, "ownship": {"pos_m": [0, 0, 500], "vel_m_s": [40, 0, 0]}, "intruders": [{"id": "T1", "pos_m": [1800, 0, 500], "vel_m_s": [-40, 0, 0]}]}"#;
    let later = good.replace("\"t_s\": 0", "\"t_s\": 1");
    let input = format!("{good}\nnot json\n{{}}\n\n{later}\n");
    let out = vfrcas(&["advise"], &input);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let lines: Vec<serde_json::Value> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 4, "one answer per non-blank line");
    assert_eq!(lines[0]["advisory"]["ra"], "right_right");
    assert_eq!(lines[0]["manoeuvre"]["kind"], "head_on");
    assert!(lines[1]["error"].as_str().unwrap().starts_with("not JSON"));
    assert_eq!(lines[2]["error"], "t_s: missing");
    assert_eq!(lines[3]["manoeuvre"]["segment"], 1);
    assert_eq!(lines[3]["manoeuvre"]["started"], false);
}

#[test]
fn advise_with_a_config_file_and_a_bad_one() {
    let dir = tmp("cfg");
    let d = dir.path();
    let good = d.join("good.toml");
    std::fs::write(&good, "[manoeuvre]\nenabled = false\n").unwrap();
    let line = r#"{"t_s": 0, "ownship": {"pos_m": [0, 0, 500], "vel_m_s": [40, 0, 0]}, "intruders": [{"id": "T1", "pos_m": [1800, 0, 500], "vel_m_s": [-40, 0, 0]}]}"#;
    let out = vfrcas(&["advise", "--config", good.to_str().unwrap()], line);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["advisory"]["ra"], "right_right");
    assert_eq!(
        v["manoeuvre"],
        serde_json::Value::Null,
        "advisory-only configuration"
    );
    let bad = d.join("bad.toml");
    std::fs::write(&bad, "[manoeuvre]\nenabled = false\nclearance = 3\n").unwrap();
    let out = vfrcas(&["advise", "--config", bad.to_str().unwrap()], line);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("bad.toml") && err.contains("clearance") && err.contains("line 3"),
        "{err}"
    );
}

/// An implausible time (1e308) is refused with `t_s` named and does not become the
/// "previous" time: the good line after it is answered as if the bad one had not been sent.
#[test]
fn advise_refuses_an_implausible_time_and_answers_the_next_line() {
    let good = r#"{"t_s": 0, "ownship": {"pos_m": [0, 0, 500], "vel_m_s": [40, 0, 0]}, "intruders": [{"id": "T1", "pos_m": [1800, 0, 500], "vel_m_s": [-40, 0, 0]}]}"#;
    let huge = good.replace("\"t_s\": 0", "\"t_s\": 1e308");
    let later = good.replace("\"t_s\": 0", "\"t_s\": 1");
    let out = vfrcas(&["advise"], &format!("{good}\n{huge}\n{later}\n"));
    assert!(out.status.success());
    let lines: Vec<serde_json::Value> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 3);
    let err = lines[1]["error"]
        .as_str()
        .expect("the 1e308 line is refused");
    assert!(
        err.starts_with("t_s: ") && err.contains("plausible"),
        "{err}"
    );
    assert!(lines[2].get("error").is_none(), "{}", lines[2]);
    assert_eq!(lines[2]["t_s"], 1.0);
    assert_eq!(lines[2]["advisory"]["ra"], "right_right");
    assert_eq!(lines[2]["manoeuvre"]["segment"], 1);
    assert_eq!(lines[2]["manoeuvre"]["started"], false);
}

/// A configuration key that sizes an allocation (the manoeuvre time: predicted paths and
/// sampled signals) is bounded: 1e9 s is a clean exit 2 naming the key and its range, not an
/// abort on a 40 GB allocation.
#[test]
fn advise_refuses_a_manoeuvre_time_that_would_exhaust_memory() {
    let dir = tmp("huge-tm");
    let f = dir.path().join("huge.toml");
    std::fs::write(&f, "[manoeuvre]\nmanoeuvre_time_s = 1e9\n").unwrap();
    let line = r#"{"t_s": 0, "ownship": {"pos_m": [0, 0, 500], "vel_m_s": [40, 0, 0]}, "intruders": [{"id": "T1", "pos_m": [1800, 0, 500], "vel_m_s": [-40, 0, 0]}]}"#;
    let out = vfrcas(&["advise", "--config", f.to_str().unwrap()], line);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("manoeuvre.manoeuvre_time_s") && err.contains("(0, 600]"),
        "{err}"
    );
    assert!(out.stdout.is_empty());
}

#[test]
fn simulate_writes_plots_histories_and_summary() {
    let dir = tmp("sim");
    let d = dir.path();
    let scenario = root().join("scenarios/paper-6-2-circle.toml");
    let out = vfrcas(
        &[
            "simulate",
            scenario.to_str().unwrap(),
            "--out",
            d.to_str().unwrap(),
        ],
        "",
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["scenario"], "paper-6-2-circle");
    assert_eq!(summary["manoeuvres"][0]["kind"], "circle");
    assert!((summary["manoeuvres"][0]["periods_s"][0].as_f64().unwrap() - 27.76).abs() < 0.01);
    assert_eq!(summary["checks_passed"], true);
    for f in [
        "paths.svg",
        "uav-attitude.svg",
        "history.csv",
        "profile-uav-1-circle.csv",
        "profile-uav-1-circle.svg",
    ] {
        let text = std::fs::read_to_string(d.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
        assert!(text.len() > 200, "{f} is nearly empty");
    }
    let csv = std::fs::read_to_string(d.join("history.csv")).unwrap();
    assert!(csv.starts_with("t_s,aircraft,x_m,y_m,z_m,heading_rad"));
    assert!(!csv.contains("NaN"));
}

#[test]
fn errors_are_clean_exits_not_panics() {
    let out = vfrcas(&["simulate", "/no/such/file.toml"], "");
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("/no/such/file.toml"));
    let dir = tmp("bad");
    let d = dir.path();
    let f = d.join("s.toml");
    std::fs::write(&f, "name = \"x\"\nduration_s = 10\n[[aircraft]]\nid = \"a\"\nspeed_m_s = -3\npos_m = [0, 0, 0]\n").unwrap();
    let out = vfrcas(&["simulate", f.to_str().unwrap()], "");
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("aircraft[0].speed_m_s"));
    let out = vfrcas(&["show", "nonsense"], "");
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("paper-6-1-rsl") && err.contains("paper-8-1-popup"),
        "{err}"
    );
    // a planner scenario is shipped too, and shown like the others
    let out = vfrcas(&["show", "paper-8-1-popup"], "");
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("kind = \"planner\""));
}

#[test]
fn shown_config_reads_back_and_demo_runs() {
    let out = vfrcas(&["show", "config"], "");
    assert!(out.status.success());
    let dir = tmp("show");
    let d = dir.path();
    let f = d.join("default.toml");
    std::fs::write(&f, &out.stdout).unwrap();
    let line =
        r#"{"t_s": 0, "ownship": {"pos_m": [0, 0, 500], "vel_m_s": [40, 0, 0]}, "intruders": []}"#;
    let back = vfrcas(&["advise", "--config", f.to_str().unwrap()], line);
    assert!(
        back.status.success(),
        "the printed defaults do not read back: {}",
        String::from_utf8_lossy(&back.stderr)
    );
    let demo = vfrcas(&["demo", "--out", d.join("demo").to_str().unwrap()], "");
    assert!(
        demo.status.success(),
        "{}",
        String::from_utf8_lossy(&demo.stderr)
    );
    let table = String::from_utf8(demo.stdout).unwrap();
    assert!(
        table.contains("paper-6-1-rsl")
            && table.contains("three-intruders")
            && !table.contains("FAILED"),
        "{table}"
    );
    assert!(d.join("demo/paper-6-1-rsl/summary.json").exists());
}

#[test]
fn eval_generated_recorded_sharded_and_merged() {
    let dir = tmp("eval");
    let d = dir.path();
    let out = vfrcas(
        &[
            "eval",
            "--encounters",
            "60",
            "--threads",
            "2",
            "--out",
            d.join("all").to_str().unwrap(),
        ],
        "",
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let table = String::from_utf8(out.stdout).unwrap();
    assert!(
        table.contains("autonomous") && table.contains("risk ratio"),
        "{table}"
    );
    let all: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("all/report.json")).unwrap()).unwrap();
    assert_eq!(all["encounters"], 60);
    assert_eq!(all["partial"], false);
    for f in ["separation.svg", "risk_by_type.svg", "worst.svg"] {
        assert!(d.join("all").join(f).exists(), "{f}");
    }
    // two shards, merged, give the whole run's numbers
    let mut shards = Vec::new();
    for k in 1..=2 {
        let dir = d.join(format!("shard{k}"));
        let o = vfrcas(
            &[
                "eval",
                "--encounters",
                "60",
                "--shard",
                &format!("{k}/2"),
                "--out",
                dir.to_str().unwrap(),
            ],
            "",
        );
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        shards.push(dir.join("report.json").to_str().unwrap().to_string());
    }
    let merged = d.join("merged.json");
    let o = vfrcas(
        &[
            "eval",
            "merge",
            &shards[0],
            &shards[1],
            "--out",
            merged.to_str().unwrap(),
        ],
        "",
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&merged).unwrap()).unwrap();
    assert_eq!(m["configurations"], all["configurations"]);
    // the recorded encounters of data/
    let files: Vec<String> = (1..=5)
        .map(|k| {
            root()
                .join(format!("data/encounters/{k}.txt"))
                .to_str()
                .unwrap()
                .to_string()
        })
        .collect();
    let mut args = vec![
        "eval",
        "--out",
        d.join("rec").to_str().unwrap().to_string().leak(),
        "--recorded",
    ];
    args.extend(files.iter().map(String::as_str));
    let o = vfrcas(&args, "");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("rec/report.json")).unwrap()).unwrap();
    assert_eq!(r["encounters"], 5);
    assert_eq!(r["configurations"][0]["nmac_count"], 0);
    assert_eq!(
        r["configurations"][0]["loss_of_well_clear_count"], 3,
        "files 1, 4 and 5 lose well clear"
    );
}

#[test]
fn eval_errors_name_file_line_and_flag() {
    let dir = tmp("evalbad");
    let d = dir.path();
    let cfg = d.join("bad.toml");
    std::fs::write(
        &cfg,
        "seed = 1\n[model]\nhmd_m = { dist = \"uniform\", min = 5, max = 1 }\n",
    )
    .unwrap();
    let o = vfrcas(
        &[
            "eval",
            "--config",
            cfg.to_str().unwrap(),
            "--out",
            d.to_str().unwrap(),
        ],
        "",
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("model.hmd_m"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    std::fs::write(&cfg, "seed = 1\n[model]\nhmd = 3\n").unwrap();
    let o = vfrcas(
        &[
            "eval",
            "--config",
            cfg.to_str().unwrap(),
            "--out",
            d.to_str().unwrap(),
        ],
        "",
    );
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("bad.toml") && e.contains("line 3") && e.contains("hmd"),
        "{e}"
    );
    let o = vfrcas(
        &["eval", "--shard", "3/2", "--out", d.to_str().unwrap()],
        "",
    );
    assert!(String::from_utf8_lossy(&o.stderr).contains("1 <= K <= N"));
    let rec = d.join("rec.txt");
    std::fs::write(&rec, "NAME, east, north, alt, trk, gs, vs, time\nunitless, [ft], [ft], [ft], [rad], [ftps], [ftps], [s]\nOWNSHIP, 0, 0, 100, 0, 10, 0, x\n").unwrap();
    let o = vfrcas(
        &[
            "eval",
            "--recorded",
            rec.to_str().unwrap(),
            "--out",
            d.to_str().unwrap(),
        ],
        "",
    );
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("rec.txt:3: time: 'x'"), "{e}");
}

/// Waits up to 60 s for `child` to end after a signal, and returns its exit status.
fn wait_after_signal(child: &mut std::process::Child, what: &str) -> std::process::ExitStatus {
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return status;
        }
        assert!(
            std::time::Instant::now() < deadline,
            "{what} did not stop after the signal"
        );
        std::thread::sleep(std::time::Duration::from_millis(100));
    }
}

fn send(signal: &str, child: &std::process::Child) {
    let killed = Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
}

/// Ctrl-C (SIGINT) and SIGTERM stop the workers at their next block; what finished is
/// written, marked partial, and the run ends with exit code 0.
#[test]
fn eval_interrupted_writes_a_partial_report() {
    for signal in ["-INT", "-TERM"] {
        let dir = tmp("evalint");
        let d = dir.path();
        let mut child = Command::new(env!("CARGO_BIN_EXE_vfrcas"))
            .args([
                "eval",
                "--encounters",
                "100000000",
                "--out",
                d.to_str().unwrap(),
            ])
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        std::thread::sleep(std::time::Duration::from_millis(1500));
        send(signal, &child);
        let status = wait_after_signal(&mut child, "eval");
        assert!(status.success(), "{signal}: exit {status:?}");
        let r: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(d.join("report.json")).unwrap()).unwrap();
        assert_eq!(r["partial"], true, "{signal}");
        let n = r["encounters"].as_u64().unwrap();
        assert!(n > 0 && n < 100_000_000, "{signal}: {n}");
    }
}

/// `serve` stops cleanly on SIGTERM (systemd, containers) as on Ctrl-C: exit code 0, its
/// advisory file flushed and its final status written.
#[test]
fn serve_ends_cleanly_on_sigterm_and_sigint() {
    for signal in ["-TERM", "-INT"] {
        let dir = tmp("serve-term");
        let out = dir.path().join("advisories.jsonl");
        let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
        let addr = listener.local_addr().unwrap().to_string();
        let mut child = Command::new(env!("CARGO_BIN_EXE_vfrcas"))
            .args(["serve", "--sbs", &addr, "--ownship-icao", "3C6444", "--out"])
            .arg(&out)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let (mut feed, _) = listener.accept().unwrap();
        // The ownship flying north at 100 kt for 1.5 s, then the signal.
        for k in 0..15 {
            let lat = 48.0 + 0.0000463 * k as f64;
            let text = format!(
                "MSG,3,1,1,3C6444,1,,,,,,3000,,,{lat:.7},2.0,,,0,0,0,0\r\n\
                 MSG,4,1,1,3C6444,1,,,,,,,100,0,,,0,,0,0,0,0\r\n"
            );
            std::io::Write::write_all(&mut feed, text.as_bytes()).unwrap();
            std::thread::sleep(std::time::Duration::from_millis(100));
        }
        send(signal, &child);
        let status = wait_after_signal(&mut child, "serve");
        let mut err = String::new();
        std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut err).unwrap();
        assert_eq!(status.code(), Some(0), "{signal}: {err}");
        assert!(
            err.contains("vfrcas serve: stopped after"),
            "{signal}: {err}"
        );
        let lines = std::fs::read_to_string(&out).unwrap();
        assert!(lines.lines().count() > 0, "{signal}: no advisory lines");
        for l in lines.lines() {
            serde_json::from_str::<serde_json::Value>(l).unwrap();
        }
    }
}

/// `vfrcas demo | head -1`: the reader closes the pipe early; the command ends quietly, with no
/// panic (Rust's `println!` would panic on the broken pipe).
#[test]
fn a_closed_output_pipe_is_not_a_panic() {
    let dir = tmp("pipe");
    let d = dir.path();
    for args in [
        vec!["demo", "--out", d.to_str().unwrap()],
        vec!["show", "config"],
    ] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_vfrcas"))
            .args(&args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stdout.take());
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert_eq!(out.status.code(), Some(0), "{args:?}: {err}");
    }
    let mut child = Command::new(env!("CARGO_BIN_EXE_vfrcas"))
        .arg("advise")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let line =
        r#"{"t_s": 0, "ownship": {"pos_m": [0, 0, 500], "vel_m_s": [40, 0, 0]}, "intruders": []}"#;
    let mut stdin = child.stdin.take().unwrap();
    for _ in 0..200 {
        if writeln!(stdin, "{line}").is_err() {
            break;
        }
    }
    drop(stdin);
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "advise: {err}");
    assert_eq!(out.status.code(), Some(0), "advise: {err}");
}

/// A file of the repository's `data/` folder (see data/README.md).
fn data(rel: &str) -> String {
    root().join("data").join(rel).to_str().unwrap().to_string()
}

/// Runs `vfrcas args`, asserts that it succeeded, and returns its stdout and stderr.
fn run_ok(args: &[&str]) -> (String, String) {
    let out = vfrcas(args, "");
    let (stdout, stderr) = (
        String::from_utf8_lossy(&out.stdout).to_string(),
        String::from_utf8_lossy(&out.stderr).to_string(),
    );
    assert!(out.status.success(), "{args:?}: {stderr}");
    (stdout, stderr)
}

#[test]
fn replay_a_real_recording_and_its_pairs() {
    let dir = tmp("replay");
    let d = dir.path();
    let file = data("adsb/quickstart.json.gz");
    let (stdout, _) = run_ok(&[
        "replay",
        &file,
        "--ownship",
        "86e430",
        "--out",
        d.to_str().unwrap(),
    ]);
    assert!(
        stdout.contains("right        3E3AB8   overtaking"),
        "{stdout}"
    );
    let jsonl = std::fs::read_to_string(d.join("advisories.jsonl")).unwrap();
    let csv = std::fs::read_to_string(d.join("advisories.csv")).unwrap();
    assert_eq!(jsonl.lines().count(), csv.lines().count() - 1);
    assert!(std::fs::read_to_string(d.join("traffic.svg"))
        .unwrap()
        .contains("3E3AB8"));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["ownship"], "86E430");
    // The callsign finds the same aircraft.
    let callsign = vfrcas(
        &[
            "replay",
            &file,
            "--ownship",
            "nosuch",
            "--out",
            d.to_str().unwrap(),
        ],
        "",
    );
    assert_eq!(callsign.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&callsign.stderr)
        .contains("ownship 'nosuch' is not in the recording"));

    let (stdout, _) = run_ok(&["replay", &file, "--pairs", "--out", d.to_str().unwrap()]);
    assert!(stdout.contains("pairs within 5556 m and 457 m"), "{stdout}");
    let pairs: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("pairs.json")).unwrap()).unwrap();
    assert!(pairs.as_array().unwrap().len() >= 90);
    assert_eq!(pairs[0]["advised"].as_array().unwrap().len(), 2);
}

#[test]
fn a_simulated_scenario_goes_to_daidalus_and_back() {
    let dir = tmp("daa");
    let d = dir.path();
    let scenario = root().join("scenarios/paper-6-1-rsl.toml");
    run_ok(&[
        "simulate",
        scenario.to_str().unwrap(),
        "--out",
        d.to_str().unwrap(),
    ]);
    let daa = d.join("trajectories.daa");
    let text = std::fs::read_to_string(&daa).unwrap();
    assert!(
        text.starts_with("NAME sx sy sz vx vy vz time\n[none] [m] [m] [m] [m/s] [m/s] [m/s] [s]\n")
    );
    let r = d.join("replay");
    let (stdout, _) = run_ok(&[
        "replay",
        daa.to_str().unwrap(),
        "--out",
        r.to_str().unwrap(),
    ]);
    // The replayed DMS sees what the simulated one saw: the paper's 6.1 right-right.
    assert!(stdout.starts_with("uav: "), "{stdout}");
    assert!(
        stdout.contains("right_right  intruder converging_right"),
        "{stdout}"
    );
    // And the MIT Lincoln Laboratory files replay too.
    let mit = data("encounters/1.txt");
    run_ok(&["replay", &mit, "--out", r.to_str().unwrap()]);
}

#[test]
fn replay_and_serve_errors_say_what_and_where() {
    let dir = tmp("replay-bad");
    let d = dir.path();
    let cases: [(&str, &str, &str); 4] = [
        ("rows.json", r#"[{"timestamp": 1, "icao24": "abc"}, {"timestamp": 2}]"#, "row 1: missing field `icao24`"),
        ("rows.jsonl", "{\"timestamp\": 1, \"icao24\": \"abc\"}\n{\"timestamp\": \"x\", \"icao24\": \"abc\"}\n", "line 2:"),
        ("bad.daa", "NAME sx sy sz vx vy vz time\n[none] [m] [m] [m] [m/s] [m/s] [m/s] [s]\nown, 0, 0, NaN, 1, 0, 0, 0\n", "bad.daa:3"),
        ("empty.json", "  ", "empty"),
    ];
    for (name, text, want) in cases {
        let f = d.join(name);
        std::fs::write(&f, text).unwrap();
        let out = vfrcas(
            &[
                "replay",
                f.to_str().unwrap(),
                "--ownship",
                "abc",
                "--out",
                d.to_str().unwrap(),
            ],
            "",
        );
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{name}: {err}");
        assert!(err.contains(want), "{name}: {err}");
    }
    let f = d.join("ok.json");
    std::fs::write(
        &f,
        r#"[{"timestamp": 1, "icao24": "abc", "latitude": 1, "longitude": 1}]"#,
    )
    .unwrap();
    let out = vfrcas(
        &["replay", f.to_str().unwrap(), "--out", d.to_str().unwrap()],
        "",
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("give --ownship ID"));
    let out = vfrcas(
        &["replay", f.to_str().unwrap(), "--pairs", "--vertical-m=-1"],
        "",
    );
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("--vertical-m: -1 is not a positive number")
    );

    for (args, want) in [
        (vec!["serve"], "no feed"),
        (vec!["serve", "--sbs", "127.0.0.1:1"], "no ownship"),
        (
            vec!["serve", "--sbs", "127.0.0.1:1", "--ownship-icao", "xyz"],
            "--ownship-icao: 'xyz'",
        ),
        (
            vec!["serve", "--mavlink", "127.0.0.1:0", "--mode", "auto"],
            "--mode: 'auto'",
        ),
        (
            vec!["serve", "--mavlink", "127.0.0.1:0", "--rate-hz", "0"],
            "rate: 0 Hz",
        ),
        (
            vec!["serve", "--mavlink", "203.0.113.1:14550"],
            "cannot listen on UDP",
        ),
    ] {
        let out = vfrcas(&args, "");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(want), "{args:?}: {err}");
    }
}

#[test]
fn an_sbs_log_and_a_beast_capture_replay() {
    use vfrcas_formats::feed::Update;
    use vfrcas_live::geodesy::Geodetic;
    let dir = tmp("replay-sbs");
    let d = dir.path();
    // A head-on encounter as dump1090 logs it: MSG,3 positions and MSG,4 velocities, 2 Hz.
    let reference = Geodetic::new(48.0, 2.0, 1000.0).unwrap();
    let mut log = String::new();
    for k in 0..40 {
        let t = k as f64 * 0.5;
        let time = format!("12:00:{:06.3}", t);
        for (icao, north, trk) in [
            (0x3C6444, 50.0 * t, 0.0),
            (0x4840D6, 3000.0 - 50.0 * t, 180.0),
        ] {
            let g = Geodetic::from_local([north, 0.0, 1000.0], reference);
            let position = Update {
                icao,
                lat_lon_deg: Some((g.lat_deg, g.lon_deg)),
                altitude_m: Some(1000.0),
                ..Update::default()
            };
            let velocity = Update {
                icao,
                ground_speed_m_s: Some(50.0),
                track_rad: Some(f64::to_radians(trk)),
                vertical_rate_m_s: Some(0.0),
                ..Update::default()
            };
            for u in [position, velocity] {
                log += &vfrcas_formats::sbs::format_line(&u, "2026/12/13", &time);
                log += "\r\n";
            }
        }
    }
    let f = d.join("dump1090.log");
    std::fs::write(&f, log).unwrap();
    let (stdout, stderr) = run_ok(&[
        "replay",
        f.to_str().unwrap(),
        "--ownship",
        "3c6444",
        "--out",
        d.to_str().unwrap(),
    ]);
    assert!(stdout.contains("right_right  4840D6   head_on"), "{stdout}");
    // The log is timed to the millisecond; the pair search still finds the two.
    let (stdout, _) = run_ok(&[
        "replay",
        f.to_str().unwrap(),
        "--pairs",
        "--out",
        d.to_str().unwrap(),
    ]);
    assert!(stdout.contains("1 pairs within"), "{stdout}");
    assert!(stdout.contains("3C6444   4840D6"), "{stdout}");
    assert!(stderr.contains("(Sbs): 160 rows, 160 used"), "{stderr}");

    let capture = data("adsb/sample_dump1090.bin");
    let (stdout, stderr) = run_ok(&[
        "replay",
        &capture,
        "--ownship",
        "TRA89M",
        "--out",
        d.to_str().unwrap(),
    ]);
    assert!(stdout.starts_with("48520A: 6 cycles"), "{stdout}");
    assert!(stderr.contains("(Beast): 239 rows, 13 used"), "{stderr}");
}

/// One time base (issue 12): the real Beast capture dated with `--beast-start`, and the same
/// capture as rs1090 decoded it into jet1090's JSON Lines (timestamps in seconds, dated the
/// same), give cycles at the same Unix times; an OpenSky state-vector CSV replays in its own
/// Unix seconds; and without `--ownship` the replay stops before reading the file.
#[test]
fn replays_share_one_time_base() {
    let dir = tmp("timebase");
    let first_t = |args: &[&str]| -> (f64, f64) {
        let out = dir.path().join(args[1].replace(['/', '.'], "_"));
        let mut a: Vec<&str> = args.to_vec();
        a.extend(["--out", out.to_str().unwrap()]);
        run_ok(&a);
        let text = std::fs::read_to_string(out.join("advisories.jsonl")).unwrap();
        let ts: Vec<f64> = text
            .lines()
            .map(|l| {
                serde_json::from_str::<serde_json::Value>(l).unwrap()["t_s"]
                    .as_f64()
                    .unwrap()
            })
            .collect();
        (ts[0], *ts.last().unwrap())
    };
    let beast = data("adsb/sample_dump1090.bin");
    let jet = data("adsb/sample_dump1090.rs1090.jsonl");
    let (b0, b1) = first_t(&[
        "replay",
        &beast,
        "--ownship",
        "48520a",
        "--beast-start",
        "2020-02-12T10:07:00Z",
    ]);
    let (j0, j1) = first_t(&["replay", &jet, "--ownship", "48520a"]);
    assert!((b0 - j0).abs() < 1e-3, "{b0} {j0}");
    assert!((1_581_501_600.0..1_581_505_200.0).contains(&b0), "{b0}");
    // seconds, not milliseconds: the 7 s of positions stay 7 s long
    assert!((j1 - j0) > 5.0 && (j1 - j0) < 20.0, "{j0} {j1}");
    assert!((b1 - b0) > 5.0, "{b0} {b1}");
    let csv = data("adsb/quickstart_opensky_states.csv");
    let (c0, _) = first_t(&["replay", &csv, "--ownship", "4401d1"]);
    assert_eq!(c0, 1_633_608_470.0);
    // no --ownship: refused at once, naming the flag
    let out = vfrcas(&["replay", &csv], "");
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--ownship"));
}

/// A log of readsb / tar1090 `aircraft.json` documents (what `while true; do cat
/// aircraft.json; echo; sleep 1; done > log` records) replays like any recording: the head-on
/// intruder draws the right turn, each position taken once with its `now - seen_pos` time.
#[test]
fn an_aircraft_json_log_replays() {
    let dir = tmp("aircraft-json");
    let log = dir.path().join("aircraft.jsonl");
    let mut text = String::new();
    // 3C6444 flies north at 100 kt from 48.0 N; 4840D6 south at 100 kt from 3 km ahead, both at
    // 3000 ft; one document a second, the positions 0.3 s old
    for k in 0..40 {
        let now = 1_700_000_000.0 + f64::from(k);
        let d = 51.4 * (f64::from(k) - 0.3);
        let lat = |north_m: f64| 48.0 + north_m / 111_200.0;
        text += &format!(
            concat!(
                r#"{{"now": {now:.1}, "messages": {k}, "aircraft": ["#,
                r#"{{"hex": "3c6444", "flight": "DLH1    ", "lat": {a:.6}, "lon": 2.0, "alt_baro": 3000, "gs": 100.0, "track": 0.0, "baro_rate": 0, "seen": 0.1, "seen_pos": 0.3, "type": "adsb_icao"}},"#,
                r#"{{"hex": "4840d6", "lat": {b:.6}, "lon": 2.0, "alt_baro": 3000, "gs": 100.0, "track": 180.0, "baro_rate": 0, "seen": 0.1, "seen_pos": 0.3, "category": "A1", "type": "adsb_icao"}},"#,
                r#"{{"hex": "~a00001", "lat": 49.0, "lon": 2.0, "alt_baro": "ground", "seen_pos": 0.3, "type": "tisb_trackfile"}}"#,
                "]}}\n"
            ),
            now = now,
            k = k,
            a = lat(d),
            b = lat(3000.0 - d),
        );
    }
    std::fs::write(&log, text).unwrap();
    let out = dir.path().join("out");
    let (stdout, stderr) = run_ok(&[
        "replay",
        log.to_str().unwrap(),
        "--ownship",
        "3c6444",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(stderr.contains("(AircraftJson)"), "{stderr}");
    assert!(stdout.contains("right_right  4840D6   head_on"), "{stdout}");
    let first: serde_json::Value = serde_json::from_str(
        std::fs::read_to_string(out.join("advisories.jsonl"))
            .unwrap()
            .lines()
            .next()
            .unwrap(),
    )
    .unwrap();
    assert!(
        (first["t_s"].as_f64().unwrap() - 1_699_999_999.7).abs() < 1e-3,
        "{first}"
    );
}

/// `vfrcas advise --config CONFIG` on `input`: its output lines, parsed (it must succeed).
fn advise_with(config: &str, input: &str) -> Vec<serde_json::Value> {
    let out = vfrcas(&["advise", "--config", config], input);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

/// Traffic from the right at 100 m/s, 10 m above, on a collision course 60 s ahead: the
/// ownship gives way to the right. Behind the 12.5 s pilot a turn of the traffic begun in the
/// last 20-odd seconds could not be answered in time, and the right turn is flown with a
/// descent away from it (`vertical_reason` `late_turn`, the rule still `give_way_right`, a
/// resolution, not a last resort); an autonomous ownship answers such a turn, and flies the
/// right turn alone.
#[test]
fn advise_adds_a_descent_to_a_turn_the_delayed_pilot_could_not_revise_in_time() {
    let dir = tmp("late_turn");
    let cfg = |delay: f64| {
        let p = dir.path().join(format!("d{delay}.toml"));
        std::fs::write(&p, format!("[ownship]\nresponse_delay_s = {delay}\n")).unwrap();
        p.to_string_lossy().into_owned()
    };
    let lines = (0..30)
        .map(|k| {
            let t = k as f64;
            format!(
                r#"{{"t_s": {t}, "ownship": {{"pos_m": [{}, 0, 1000], "vel_m_s": [50, 0, 0]}}, "intruders": [{{"id": "T", "pos_m": [3000, {}, 1010], "vel_m_s": [0, -100, 0]}}]}}"#,
                50.0 * t,
                6000.0 - 100.0 * t
            )
        })
        .collect::<Vec<_>>()
        .join("\n");
    let answers = |config: &str| advise_with(config, &lines);
    let delayed = answers(&cfg(12.5));
    assert_eq!(delayed.len(), 30);
    let flown: Vec<_> = delayed
        .iter()
        .filter(|l| !l["manoeuvre"].is_null())
        .collect();
    assert!(flown.len() >= 20, "{}", flown.len());
    for line in flown {
        let adv = &line["advisory"];
        assert_eq!(adv["rule"], "give_way_right", "{line}");
        assert_eq!(adv["alert_level"], "resolution", "{line}");
        assert_eq!(adv["vertical"], "descend", "{line}");
        assert_eq!(adv["vertical_reason"], "late_turn", "{line}");
        assert_eq!(
            line["manoeuvre"]["commanded_vertical_speed_m_s"], -2.5,
            "{line}"
        );
    }
    let autonomous = answers(&cfg(0.0));
    assert!(autonomous
        .iter()
        .any(|l| l["advisory"]["rule"] == "give_way_right" && !l["manoeuvre"].is_null()));
    for line in &autonomous {
        assert!(line["advisory"]["vertical"].is_null(), "{line}");
    }
}

/// Head-on 300 m away, 20 m apart vertically: no turn keeps out of the NMAC volume in the 3 s
/// left, and the best one is flown with a descent away from the traffic above (a climb from
/// traffic below), said as the rule `vertical` with the sense and the commanded vertical
/// speed; the escape goes on in the next cycles. With `vertical_speed_m_s = 0` it is the bare
/// best effort.
#[test]
fn advise_flies_a_vertical_escape_when_no_turn_avoids_the_near_collision() {
    let dir = tmp("vertical");
    let cfg = |rate: f64| {
        let p = dir.path().join(format!("v{rate}.toml"));
        std::fs::write(&p, format!("[resolution]\nvertical_speed_m_s = {rate}\n")).unwrap();
        p.to_string_lossy().into_owned()
    };
    let lines = |dz: f64| {
        (0..3)
            .map(|k| {
                let t = 0.2 * k as f64;
                format!(
                    r#"{{"t_s": {t}, "ownship": {{"pos_m": [{}, 0, 1000], "vel_m_s": [50, 0, 0]}}, "intruders": [{{"id": "T", "pos_m": [{}, 0, {}], "vel_m_s": [-50, 0, 0]}}]}}"#,
                    50.0 * t,
                    300.0 - 50.0 * t,
                    1000.0 + dz
                )
            })
            .collect::<Vec<_>>()
            .join("\n")
    };
    let answers = |config: &str, dz: f64| advise_with(config, &lines(dz));
    for (dz, sense, rate) in [(20.0, "descend", -5.0), (-20.0, "climb", 5.0)] {
        let a = answers(&cfg(5.0), dz);
        assert_eq!(a.len(), 3);
        for line in &a {
            let adv = &line["advisory"];
            assert_eq!(adv["rule"], "vertical", "{line}");
            assert_eq!(adv["vertical"], sense, "{line}");
            assert_eq!(adv["alert_level"], "last_resort", "{line}");
            assert_eq!(adv["vertical_reason"], "no_turn_keeps", "{line}");
            assert_eq!(
                line["manoeuvre"]["commanded_vertical_speed_m_s"], rate,
                "{line}"
            );
        }
    }
    for line in answers(&cfg(0.0), 20.0) {
        assert_eq!(line["advisory"]["rule"], "best_effort", "{line}");
        assert!(line["advisory"]["vertical"].is_null(), "{line}");
        assert!(line["advisory"]["vertical_reason"].is_null(), "{line}");
        assert!(
            line["manoeuvre"]["commanded_vertical_speed_m_s"].is_null(),
            "{line}"
        );
    }
}

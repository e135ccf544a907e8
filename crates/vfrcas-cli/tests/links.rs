//! `vfrcas serve` on the links and receivers the field uses, with real clients: pymavlink over
//! `udpout:`, `tcp:`, `tcpin:` and a serial line (a pseudo-terminal pair), in MAVLink v1 and
//! v2, playing a head-on encounter (`tests/clients/mavlink_link.py`); a tar1090-like HTTP
//! server's `aircraft.json` (`tests/clients/aircraft_json_server.py`) and a readsb-like
//! `--write-json` file; and the errors a user sees for addresses that cannot work.

mod common;

use common::{pymavlink_available, vfrcas};
use serde_json::Value;
use std::io::{BufRead, BufReader};
use std::net::{TcpListener, UdpSocket};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

const CLIENTS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/clients");

fn python_available() -> bool {
    let ok = Command::new("python3")
        .arg("--version")
        .status()
        .is_ok_and(|s| s.success());
    if !ok && std::env::var_os("VFRCAS_REQUIRE_CLIENTS").is_some() {
        panic!("VFRCAS_REQUIRE_CLIENTS is set but there is no python3");
    }
    ok
}

fn free_tcp_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

fn free_udp_port() -> u16 {
    UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// A running `vfrcas serve` whose standard error is collected on a thread; `ready` gets each
/// line as it comes.
struct Serve {
    child: Child,
    lines: mpsc::Receiver<String>,
    log: Vec<String>,
    out: std::path::PathBuf,
    _dir: tempfile::TempDir,
}

impl Serve {
    fn start<S: AsRef<std::ffi::OsStr>>(args: &[S]) -> Serve {
        let dir = tempfile::Builder::new()
            .prefix("vfrcas-links-")
            .tempdir()
            .unwrap();
        let out = dir.path().join("advisories.jsonl");
        let mut child = vfrcas()
            .arg("serve")
            .args(args)
            .args([
                "--ownship-icao",
                "3C6444",
                "--stale-s",
                "1.5",
                "--status-s",
                "1",
            ])
            .arg("--out")
            .arg(&out)
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let err = BufReader::new(child.stderr.take().unwrap());
        let (tx, lines) = mpsc::channel();
        std::thread::spawn(move || {
            for l in err.lines().map_while(Result::ok) {
                if tx.send(l).is_err() {
                    break;
                }
            }
        });
        Serve {
            child,
            lines,
            log: Vec::new(),
            out,
            _dir: dir,
        }
    }

    /// Waits (up to 5 s) for a status line containing `what`.
    fn wait_for(&mut self, what: &str) {
        let end = Instant::now() + Duration::from_secs(5);
        while Instant::now() < end {
            if let Ok(l) = self.lines.recv_timeout(Duration::from_millis(100)) {
                let hit = l.contains(what);
                self.log.push(l);
                if hit {
                    return;
                }
            }
        }
        panic!("serve never said '{what}':\n{}", self.log.join("\n"));
    }

    /// Waits for the end of the run; its log and its advisory lines.
    fn finish(mut self) -> (String, Vec<Value>) {
        let status = self.child.wait().unwrap();
        self.log.extend(self.lines.iter());
        let log = self.log.join("\n");
        assert!(status.success(), "{log}");
        let lines = std::fs::read_to_string(&self.out)
            .unwrap_or_default()
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect();
        (log, lines)
    }
}

/// How the two ends meet: vfrcas's `--mavlink` and pymavlink's connection.
#[derive(Clone, Copy, Debug)]
enum Link {
    /// vfrcas `udpout:` to pymavlink `udpin:`.
    UdpOut,
    /// vfrcas `tcp:` (client) to pymavlink `tcpin:` (server).
    TcpClient,
    /// vfrcas `tcpin:` (server) to pymavlink `tcp:` (client).
    TcpServer,
    /// vfrcas on a pseudo-terminal's slave end, pymavlink on its master end.
    Serial,
}

/// Plays the head-on encounter over `link` in MAVLink `version`; the client's report and
/// serve's log.
fn head_on(link: Link, version: u8) -> Option<(Value, String)> {
    head_on_signed(link, version, None, None)
}

/// [`head_on`], the client signing with `client_key` (hex) and serve with `serve_key`.
fn head_on_signed(
    link: Link,
    version: u8,
    client_key: Option<&str>,
    serve_key: Option<&str>,
) -> Option<(Value, String)> {
    if !pymavlink_available() {
        return None;
    }
    let script = format!("{CLIENTS}/mavlink_link.py");
    let client = |conn: &str| {
        Command::new("python3")
            .args([&script, conn, &version.to_string(), "3"])
            .args(client_key)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    };
    let serve_args = |l: &str| {
        let mut a = vec![
            "--mavlink".to_string(),
            l.to_string(),
            "--duration-s".to_string(),
            "7".to_string(),
        ];
        if let Some(k) = serve_key {
            a.extend(["--mavlink-key".to_string(), k.to_string()]);
            a.extend(["--mavlink-link-id".to_string(), "3".to_string()]);
        }
        a
    };
    let (serve, py) = match link {
        Link::UdpOut => {
            let port = free_udp_port();
            let py = client(&format!("udpin:127.0.0.1:{port}"));
            let a = serve_args(&format!("udpout:127.0.0.1:{port}"));
            let s = Serve::start(&a);
            (s, py)
        }
        Link::TcpClient => {
            let port = free_tcp_port();
            let py = client(&format!("tcpin:127.0.0.1:{port}"));
            // pymavlink listens once it has started; serve reconnects until then.
            let a = serve_args(&format!("tcp:127.0.0.1:{port}"));
            let mut s = Serve::start(&a);
            s.wait_for("connected to 127.0.0.1");
            (s, py)
        }
        Link::TcpServer => {
            let port = free_tcp_port();
            let a = serve_args(&format!("tcpin:127.0.0.1:{port}"));
            let mut s = Serve::start(&a);
            s.wait_for("listening on TCP");
            (s, client(&format!("tcp:127.0.0.1:{port}")))
        }
        Link::Serial => {
            let mut py = client("pty");
            let mut first = String::new();
            let mut stdout = BufReader::new(py.stdout.take().unwrap());
            stdout.read_line(&mut first).unwrap();
            let path = first.trim().to_string();
            assert!(path.starts_with("/dev/"), "{first}");
            let a = serve_args(&format!("{path},57600"));
            let s = Serve::start(&a);
            // The report follows on the same pipe.
            let rest = std::thread::spawn(move || {
                let mut r = String::new();
                std::io::Read::read_to_string(&mut stdout, &mut r).unwrap();
                r
            });
            let st = py.wait_with_output().unwrap();
            let (log, _) = s.finish();
            assert!(
                st.status.success(),
                "{}\n{log}",
                String::from_utf8_lossy(&st.stderr)
            );
            let got: Value = serde_json::from_str(&rest.join().unwrap()).unwrap();
            return Some((got, log));
        }
    };
    let st = py.wait_with_output().unwrap();
    let (log, _) = serve.finish();
    assert!(
        st.status.success(),
        "{}\n{log}",
        String::from_utf8_lossy(&st.stderr)
    );
    let got: Value = serde_json::from_slice(&st.stdout)
        .unwrap_or_else(|e| panic!("{e}: {}", String::from_utf8_lossy(&st.stdout)));
    Some((got, log))
}

/// The client got the right-right advisory, in its own MAVLink version, and heartbeats.
fn check(got: &Value, log: &str, version: u8) {
    let texts = got["statustext"].as_array().unwrap();
    assert!(
        texts.first().is_some_and(|t| t["text"]
            .as_str()
            .unwrap()
            .starts_with("VFRCAS RA RIGHT RIGHT 4840D6 HEAD ON")),
        "{got}\n{log}"
    );
    let magic = if version == 1 { 0xFE } else { 0xFD };
    assert!(
        texts.iter().all(|t| t["magic"] == magic),
        "every STATUSTEXT in v{version}: {got}"
    );
    let hb = got["heartbeats"].as_array().unwrap();
    assert!(!hb.is_empty(), "{got}");
    assert_eq!(hb.last().unwrap()["magic"], magic, "{got}");
    assert!(!got["collisions"].as_array().unwrap().is_empty(), "{got}");
    assert!(log.contains("advisory: VFRCAS RA RIGHT RIGHT"), "{log}");
}

#[test]
fn pymavlink_v2_over_udpout_gets_the_advisory() {
    if let Some((got, log)) = head_on(Link::UdpOut, 2) {
        check(&got, &log, 2);
        assert!(log.contains("MAVLink sending to UDP 127.0.0.1:"), "{log}");
    }
}

#[test]
fn pymavlink_v2_over_tcp_client_gets_the_advisory() {
    if let Some((got, log)) = head_on(Link::TcpClient, 2) {
        check(&got, &log, 2);
    }
}

#[test]
fn pymavlink_v2_over_tcp_server_gets_the_advisory() {
    if let Some((got, log)) = head_on(Link::TcpServer, 2) {
        check(&got, &log, 2);
        assert!(log.contains("client 127.0.0.1:"), "{log}");
    }
}

#[test]
fn pymavlink_v2_over_a_serial_line_gets_the_advisory() {
    if let Some((got, log)) = head_on(Link::Serial, 2) {
        check(&got, &log, 2);
        assert!(log.contains("MAVLink on serial /dev/"), "{log}");
    }
}

#[test]
fn pymavlink_v1_over_udpout_is_answered_in_v1() {
    if let Some((got, log)) = head_on(Link::UdpOut, 1) {
        check(&got, &log, 1);
    }
}

#[test]
fn pymavlink_v1_over_tcp_client_is_answered_in_v1() {
    if let Some((got, log)) = head_on(Link::TcpClient, 1) {
        check(&got, &log, 1);
    }
}

#[test]
fn pymavlink_v1_over_tcp_server_is_answered_in_v1() {
    if let Some((got, log)) = head_on(Link::TcpServer, 1) {
        check(&got, &log, 1);
    }
}

#[test]
fn pymavlink_v1_over_a_serial_line_is_answered_in_v1() {
    if let Some((got, log)) = head_on(Link::Serial, 1) {
        check(&got, &log, 1);
    }
}

const KEY: &str = "00112233445566778899aabbccddeeff00112233445566778899aabbccddeeff";

#[test]
fn a_signing_pymavlink_gets_signed_advisories() {
    if let Some((got, log)) = head_on_signed(Link::TcpServer, 2, Some(KEY), Some(KEY)) {
        // pymavlink with a key drops unsigned or badly signed frames: these were signed.
        check(&got, &log, 2);
        let texts = got["statustext"].as_array().unwrap();
        assert!(texts.iter().all(|t| t["signed"] == true), "{got}");
        let status = log.lines().rfind(|l| l.contains("feeds:")).unwrap();
        assert!(
            status.contains(" 0 unsigned refused, 0 bad signatures"),
            "{status}"
        );
    }
}

#[test]
fn unsigned_frames_are_refused_when_a_key_is_set() {
    if let Some((got, log)) = head_on_signed(Link::UdpOut, 2, None, Some(KEY)) {
        let texts = got["statustext"].as_array().unwrap();
        assert!(
            !texts
                .iter()
                .any(|t| t["text"].as_str().unwrap().contains("RA")),
            "{got}"
        );
        assert!(!got["heartbeats"].as_array().unwrap().is_empty(), "{got}");
        let status = log.lines().rfind(|l| l.contains("feeds:")).unwrap();
        let refused: u64 = status
            .split(" unsigned refused")
            .next()
            .and_then(|h| h.rsplit(' ').next())
            .and_then(|n| n.parse().ok())
            .unwrap_or(0);
        assert!(refused > 20, "{status}");
    }
    // A key that is not one.
    let (ok, err) = run_cli(&["serve", "--mavlink", "127.0.0.1:0", "--mavlink-key", "abc"]);
    assert!(
        !ok && err.contains("--mavlink-key: a MAVLink signing key in hex is 64"),
        "{err}"
    );
    let (ok, err) = run_cli(&[
        "serve",
        "--mavlink",
        "127.0.0.1:0",
        "--mavlink-key-file",
        "/nonexistent/vfrcas.key",
    ]);
    assert!(
        !ok && err.contains("--mavlink-key-file /nonexistent/vfrcas.key: No such file"),
        "{err}"
    );
}

fn run_cli(args: &[&str]) -> (bool, String) {
    let o = vfrcas().args(args).output().unwrap();
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stderr).to_string(),
    )
}

#[test]
fn addresses_that_cannot_work_are_told_once_and_clearly() {
    let (ok, err) = run_cli(&["serve", "--mavlink", "mcast:239.255.145.50:14550"]);
    assert!(!ok);
    assert!(err.contains("unknown scheme 'mcast:'"), "{err}");
    let (ok, err) = run_cli(&["serve", "--mavlink", "udpin:0.0.0.0:145500"]);
    assert!(
        !ok && err.contains("port '145500' is not a number from 0 to 65535"),
        "{err}"
    );
    let (ok, err) = run_cli(&["serve", "--mavlink", "/dev/ttyACM0,12345"]);
    assert!(
        !ok && err.contains("baud rate 12345 is not one termios supports"),
        "{err}"
    );
    let (ok, err) = run_cli(&["serve", "--mavlink", "/dev/vfrcas-no-such-tty,57600"]);
    assert!(!ok);
    assert!(
        err.contains("MAVLink: cannot open /dev/vfrcas-no-such-tty: No such file or directory"),
        "{err}"
    );
    // A port in use: said once, with the address.
    let taken = UdpSocket::bind("127.0.0.1:0").unwrap();
    let addr = taken.local_addr().unwrap().to_string();
    let (ok, err) = run_cli(&["serve", "--mavlink", &addr, "--duration-s", "1"]);
    assert!(!ok);
    assert!(
        err.contains(&format!("cannot listen on UDP {addr}")),
        "{err}"
    );
    assert_eq!(err.matches("Address already in use").count(), 1, "{err}");
    let (ok, err) = run_cli(&[
        "serve",
        "--aircraft-json",
        "https://example.org/data/aircraft.json",
        "--ownship-icao",
        "3C6444",
    ]);
    assert!(!ok && err.contains("https is not supported"), "{err}");
}

/// The head-on advisory of the served lines.
fn right_right(lines: &[Value]) -> Option<&Value> {
    lines
        .iter()
        .find(|v| v["advisory"]["ra"] == "right_right" && v["advisory"]["intruder"] == "4840D6")
}

#[test]
fn a_tar1090_aircraft_json_over_http_gives_the_advisory() {
    if !python_available() {
        eprintln!("skipped: no python3");
        return;
    }
    let mut server = Command::new("python3")
        .args([&format!("{CLIENTS}/aircraft_json_server.py"), "6"])
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdout = BufReader::new(server.stdout.take().unwrap());
    let mut port = String::new();
    stdout.read_line(&mut port).unwrap();
    let url = format!("http://127.0.0.1:{}/data/aircraft.json", port.trim());
    let serve = Serve::start(&[
        "--aircraft-json",
        &url,
        "--aircraft-json-every-s",
        "0.2",
        "--duration-s",
        "4",
    ]);
    let (log, lines) = serve.finish();
    let _ = server.wait();
    let v = right_right(&lines).unwrap_or_else(|| panic!("no right_right:\n{log}"));
    assert_eq!(v["intruders"][0]["id"], "4840D6", "{v}");
    assert!(log.contains("new track 4840D6"), "{log}");
    assert!(
        log.contains("new track ~2D4E1F"),
        "the TIS-B track file: {log}"
    );
    assert!(
        log.contains("dropped: aircraft.json: aircraft 4 (3c4b27): field 'lat'"),
        "{log}"
    );
    // Polled 5 times a second, positions new twice a second: each taken once.
    let status = log.lines().rfind(|l| l.contains("feeds:")).unwrap();
    assert!(
        status.contains(&format!("aircraft.json {url} (")),
        "{status}"
    );
    assert!(status.contains(" 0 failed"), "{status}");
    assert!(status.contains(" 0 duplicate"), "{status}");
}

#[test]
fn a_readsb_write_json_file_is_followed_and_a_404_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("aircraft.json");
    let (lat0, m_per_deg) = (48.0f64, 111_195.0f64);
    let write = |t: f64| {
        let now = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap()
            .as_secs_f64();
        let doc = serde_json::json!({
            "now": now, "messages": 1,
            "aircraft": [
                {"hex": "3c6444", "alt_baro": 3000, "gs": 97.2, "track": 0.0, "baro_rate": 0,
                 "lat": lat0 + 50.0 * t / m_per_deg, "lon": 2.0, "seen": 0.0, "seen_pos": 0.0},
                {"hex": "4840d6", "alt_baro": 3000, "gs": 97.2, "track": 180.0, "baro_rate": 0,
                 "lat": lat0 + (2500.0 - 50.0 * t) / m_per_deg, "lon": 2.0, "seen": 0.0,
                 "seen_pos": 0.0, "category": "A1"},
            ]
        });
        // As readsb does: a temporary file renamed over the old one.
        let tmp = dir.path().join("aircraft.json.tmp");
        std::fs::write(&tmp, doc.to_string()).unwrap();
        std::fs::rename(&tmp, &file).unwrap();
    };
    write(0.0);
    // A 404 from a server that has no aircraft.json there.
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let port = listener.local_addr().unwrap().port();
    std::thread::spawn(move || {
        for s in listener.incoming().flatten() {
            let mut s = s;
            let mut b = [0u8; 1024];
            let _ = std::io::Read::read(&mut s, &mut b);
            let _ = std::io::Write::write_all(
                &mut s,
                b"HTTP/1.1 404 Not Found\r\nContent-Length: 0\r\n\r\n",
            );
        }
    });
    let url = format!("http://127.0.0.1:{port}/skyaware/data/aircraft.json");
    let path = file.to_str().unwrap().to_string();
    let serve = Serve::start(&[
        "--aircraft-json",
        &path,
        "--aircraft-json",
        &url,
        "--duration-s",
        "3",
    ]);
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_millis(2500) {
        std::thread::sleep(Duration::from_millis(500));
        write(t0.elapsed().as_secs_f64());
    }
    let (log, lines) = serve.finish();
    assert!(right_right(&lines).is_some(), "{log}");
    assert!(
        log.contains(&format!(
            "aircraft.json {url}: HTTP 404 Not Found; retrying"
        )),
        "{log}"
    );
    assert_eq!(log.matches("HTTP 404").count(), 1, "told once: {log}");
}

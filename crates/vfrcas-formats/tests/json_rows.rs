//! JSON and CSV rows of the three families read through `recording::read_any`: the `traffic`
//! library's rows (ms), rs1090 / jet1090's one object per message (s), OpenSky's state vectors
//! with its own names (s, SI units), as JSON or CSV.

use vfrcas_formats::feed::icao_id;
use vfrcas_formats::recording::{read_any, read_beast, Format};

const FT_M: f64 = 0.3048;
const KT_M_S: f64 = 1852.0 / 3600.0;

fn data(name: &str) -> (String, Vec<u8>) {
    let path = format!("{}/../../data/adsb/{name}", env!("CARGO_MANIFEST_DIR"));
    let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    (path, bytes)
}

#[test]
fn rs1090_rows_are_seconds_and_velocity_rows_join_the_track() {
    // data/adsb/sample_dump1090.rs1090.jsonl: the 239 frames of sample_dump1090.bin decoded by
    // rs1090 0.7.0 (its JSON is jet1090's), timed from 2020-02-12T10:07:00Z on the capture's
    // 12 MHz clock (data/README.md).
    let (path, bytes) = data("sample_dump1090.rs1090.jsonl");
    let (format, rec) = read_any(&bytes, &path).unwrap();
    assert_eq!(format, Format::AdsbJson);
    assert_eq!(rec.stats.rows, 239);
    let t0 = 1_581_502_020.0;
    assert_eq!(rec.rows[0].t_s, t0);
    // Seconds, not ms: the span is the capture's, 20-odd seconds.
    let span = rec.rows.last().unwrap().t_s - t0;
    let (_, beast) = data("sample_dump1090.bin");
    let b = read_beast(&beast, "sample_dump1090.bin").unwrap();
    assert!(span > 20.0 && span < 24.0, "{span}");
    let ours: Vec<_> = rec
        .rows
        .iter()
        .filter(|r| r.update.icao == 0x48520A)
        .collect();
    // Every velocity (BDS 0,9: 8 frames) is kept, without a position, with rs1090's speed and
    // track; our own Beast decoding gives the same eight.
    let velocities: Vec<_> = ours
        .iter()
        .filter(|r| r.update.ground_speed_m_s.is_some() && r.update.lat_lon_deg.is_none())
        .collect();
    let beast_velocities: Vec<_> = b
        .rows
        .iter()
        .filter(|r| r.update.ground_speed_m_s.is_some())
        .collect();
    assert_eq!(velocities.len(), 8);
    assert_eq!(beast_velocities.len(), 8);
    for (j, bv) in velocities.iter().zip(&beast_velocities) {
        assert!(
            (j.update.ground_speed_m_s.unwrap() - bv.update.ground_speed_m_s.unwrap()).abs() < 1e-9
        );
        assert!((j.update.track_rad.unwrap() - bv.update.track_rad.unwrap()).abs() < 1e-9);
        // The same instant on the two clocks.
        assert!(((j.t_s - t0) - (bv.t_s - beast_first_clock(&beast))).abs() < 1e-5);
    }
    // The three positions rs1090 decoded, the callsign.
    let positions: Vec<_> = ours.iter().filter_map(|r| r.update.lat_lon_deg).collect();
    assert_eq!(positions.len(), 3);
    assert!(
        (positions[0].0 - 43.644_212_6).abs() < 1e-6 && (positions[0].1 - 1.231_515).abs() < 1e-6
    );
    assert!(ours
        .iter()
        .any(|r| r.update.callsign.as_deref() == Some("TRA89M")));
    assert!(rec.stats.without_position > 8);
    assert_eq!(
        rec.stats.used,
        rec.stats.rows - rec.stats.no_position - rec.stats.impossible
    );
}

/// The 12 MHz clock of the capture's first frame, s.
fn beast_first_clock(bytes: &[u8]) -> f64 {
    let mut f = vfrcas_formats::beast::BeastFramer::new();
    f.push(bytes);
    f.next_frame().unwrap().timestamp_s()
}

#[test]
fn one_file_one_time_unit() {
    let row = |t: &str| {
        format!(r#"{{"timestamp": {t}, "icao24": "4840d6", "latitude": 48.0, "longitude": 2.0}}"#)
    };
    for (t, want) in [
        ("1700000000.5", 1_700_000_000.5),
        ("1700000000500", 1_700_000_000.5),
        ("1700000000500000", 1_700_000_000.5),
        ("1700000000500000000", 1_700_000_000.5),
    ] {
        let (_, rec) = read_any(row(t).as_bytes(), "t.jsonl").unwrap();
        assert!(
            (rec.rows[0].t_s - want).abs() < 1e-3,
            "{t}: {}",
            rec.rows[0].t_s
        );
    }
    let mixed = [
        row("1700000000.5"),
        row("1700000001.5"),
        row("1700000002500"),
    ]
    .join("\n");
    let e = read_any(mixed.as_bytes(), "mixed.jsonl")
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("mixed.jsonl: line 3: row 2: timestamp 1700000002500 looks like ms since the epoch, but the file's first row has s"),
        "{e}"
    );
    let list = format!("[{}, {}]", row("1700000000500"), row("1700000001"));
    let e = read_any(list.as_bytes(), "list.json")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("row 1: timestamp 1700000001 looks like s"),
        "{e}"
    );
}

#[test]
fn a_df18_row_with_a_non_icao_address_gets_its_own_track() {
    // A jet1090 row of the CF 1 frame of tests/modes_df18.rs, and an ADS-B row of the same
    // digits.
    let text = r#"{"timestamp": 1700000000.0, "frame": "9140621d58c382d690c8ac0d1e2a", "df": "18", "tisb": "ADSB_ES_NT_ALT", "icao24": "40621d", "bds": "05", "altitude": 38000, "source": "barometric"}
{"timestamp": 1700000000.5, "frame": "8d40621d58c386435cc412692ad6", "df": "17", "icao24": "40621d", "bds": "05", "altitude": 38000, "source": "barometric"}
{"timestamp": 1700000001.0, "df": "18", "tisb": "TISB_ADSB_RELAY", "icao24": "4840d6", "groundspeed": 100.0}
{"timestamp": 1700000002.0, "df": "17", "icao24": "4840d6", "bds": "05", "altitude": 3000, "source": "GNSS", "latitude": 48.0, "longitude": 2.0}
"#;
    let (_, rec) = read_any(text.as_bytes(), "df18.jsonl").unwrap();
    let ids: Vec<String> = rec.rows.iter().map(|r| icao_id(r.update.icao)).collect();
    assert_eq!(ids, ["~40621D", "40621D", "~4840D6", "4840D6"]);
    // jet1090's `source: GNSS` marks the altitude geometric.
    assert!(rec.rows[3].update.altitude_is_geometric);
    assert!(!rec.rows[1].update.altitude_is_geometric);
}

#[test]
fn opensky_state_vectors_with_opensky_names_in_si() {
    let text = r#"[
      {"time": 1633608773, "icao24": "0101de", "lat": 48.48, "lon": 3.83, "velocity": 100.0,
       "heading": 311.0, "vertrate": -4.5, "callsign": "MSR799  ", "onground": false,
       "alert": false, "spi": false, "squawk": "1000", "baroaltitude": 4160.52,
       "geoaltitude": 4300.0, "lastposupdate": 1633608772.9, "lastcontact": 1633608773.0},
      {"time": 1633608774, "icao24": "0101de", "lat": 48.49, "lon": 3.82, "velocity": 100.0,
       "heading": 311.0, "vertrate": null, "callsign": null, "onground": false,
       "baroaltitude": null, "geoaltitude": 4300.0}
    ]"#;
    let (_, rec) = read_any(text.as_bytes(), "states.json").unwrap();
    let u = &rec.rows[0].update;
    assert_eq!(rec.rows[0].t_s, 1_633_608_773.0);
    assert_eq!(u.ground_speed_m_s, Some(100.0));
    assert_eq!(u.vertical_rate_m_s, Some(-4.5));
    assert_eq!(u.altitude_m, Some(4160.52));
    assert!(!u.altitude_is_geometric);
    assert!((u.track_rad.unwrap().to_degrees() - 311.0).abs() < 1e-9);
    assert_eq!(u.callsign.as_deref(), Some("MSR799"));
    // No barometric altitude: the geometric one, said so.
    let u = &rec.rows[1].update;
    assert_eq!(u.altitude_m, Some(4300.0));
    assert!(u.altitude_is_geometric);
}

#[test]
fn opensky_csv_reads_as_the_rows_it_came_from() {
    // data/adsb/quickstart_opensky_states.csv: 80 rows of quickstart.json.gz (0101DE and
    // 4401D1) written back with OpenSky's names and SI units, as the Impala
    // state_vectors_data4 table and the datasets' CSV have them.
    let (path, bytes) = data("quickstart_opensky_states.csv");
    let (format, csv) = read_any(&bytes, &path).unwrap();
    assert_eq!(format, Format::Csv);
    assert_eq!((csv.stats.rows, csv.stats.used), (80, 80));
    let (qpath, qbytes) = data("quickstart.json.gz");
    let (_, quick) = read_any(&qbytes, &qpath).unwrap();
    for r in &csv.rows {
        let q = quick
            .rows
            .iter()
            .find(|q| q.t_s == r.t_s && q.update.icao == r.update.icao)
            .expect("the row it came from");
        let (a, b) = (&r.update, &q.update);
        assert_eq!(a.lat_lon_deg, b.lat_lon_deg);
        let close = |x: Option<f64>, y: Option<f64>| match (x, y) {
            (Some(x), Some(y)) => (x - y).abs() < 1e-9,
            (None, None) => true,
            _ => false,
        };
        assert!(close(a.altitude_m, b.altitude_m));
        assert!(close(a.ground_speed_m_s, b.ground_speed_m_s));
        assert!(close(a.track_rad, b.track_rad));
        assert!(close(a.vertical_rate_m_s, b.vertical_rate_m_s));
        assert_eq!((&a.callsign, a.on_ground), (&b.callsign, b.on_ground));
    }
    // Not ft and kt: 0101DE is at FL136 and 325 kt in the first row.
    let first = csv.rows.iter().find(|r| r.update.icao == 0x0101DE).unwrap();
    assert!((first.update.altitude_m.unwrap() / FT_M - 13_650.0).abs() < 1e-6);
    assert!((first.update.ground_speed_m_s.unwrap() / KT_M_S - 325.0).abs() < 1e-6);
}

#[test]
fn csv_errors_name_the_line_and_the_field() {
    let head = "time,icao24,lat,lon,velocity\n";
    let cases = [
        (
            format!("{head}1633608773,0101de,48.0,3.0\n"),
            "line 2: 4 fields, the header has 5",
        ),
        (
            format!("{head}1633608773,0101de,48.0,3.0,100\n1633608774,0101de,48.0,north,100\n"),
            "line 3: invalid type: string \"north\"",
        ),
        (
            format!("{head}1633608773,zz,48.0,3.0,100\n"),
            "line 2: row 0: icao24 'zz'",
        ),
    ];
    for (text, want) in cases {
        let e = read_any(text.as_bytes(), "s.csv").unwrap_err().to_string();
        assert!(e.contains(want), "{e}");
    }
}

//! SBS-1 logs as receivers really write them, read through `recording::read_any`.
//!
//! The line shapes follow readsb's writer (`net_io.c`, `modesSendSBSOutput`, commit 0c87e59):
//! `MSG,%d,1,1,%06X,1,` then reception date and time (`%04d/%02d/%02d`, `%02d:%02d:%02d.%03u`),
//! the current ones, the callsign, the altitude (`%dH` for GNSS height with `--gnss`), ground
//! speed and track (`%.0f`), latitude and longitude (`%1.6f`), the vertical rate (`%dH` when
//! geometric with `--gnss`), squawk, alert, emergency, SPI, on ground, then CR LF.

use vfrcas_formats::recording::{read_any, Format};

const FT_M: f64 = 0.3048;

#[test]
fn readsb_gnss_altitudes_and_rates_are_read_not_dropped() {
    let log = "MSG,3,1,1,4CA2D6,1,2023/07/01,12:00:00.000,2023/07/01,12:00:00.010,,3125H,,,52.257200,3.919370,,,,,,0\r\n\
               MSG,4,1,1,4CA2D6,1,2023/07/01,12:00:00.500,2023/07/01,12:00:00.510,,,159,183,,,-640H,,,,,0\r\n\
               MSG,3,1,1,4CA2D7,1,2023/07/01,12:00:01.000,2023/07/01,12:00:01.010,,3000,,,52.1,3.9,,,,,,0\r\n";
    let (format, rec) = read_any(log.as_bytes(), "gnss.sbs").unwrap();
    assert_eq!(format, Format::Sbs);
    assert_eq!(
        (rec.stats.rows, rec.stats.used, rec.stats.undecoded),
        (3, 3, 0)
    );
    let p = &rec.rows[0].update;
    assert_eq!(p.lat_lon_deg, Some((52.2572, 3.91937)));
    assert!((p.altitude_m.unwrap() - 3125.0 * FT_M).abs() < 1e-9);
    assert!(p.altitude_is_geometric);
    let v = &rec.rows[1].update;
    assert!((v.vertical_rate_m_s.unwrap() + 640.0 * FT_M / 60.0).abs() < 1e-12);
    assert!(!v.altitude_is_geometric);
    // Without the suffix the altitude is barometric.
    assert!(!rec.rows[2].update.altitude_is_geometric);
}

#[test]
fn field_counts_dates_and_times_that_other_tools_write() {
    let lines = [
        // 21 fields: no on-ground flag.
        "MSG,3,1,1,4CA2D6,1,2023/07/01,12:00:00.000,2023/07/01,12:00:00.000,,38000,,,52.25720,3.91937,,,0,0,0",
        // 23 fields: a trailing comma.
        "MSG,3,1,1,4CA2D6,1,2023/07/01,12:00:01.000,2023/07/01,12:00:01.000,,38000,,,52.25720,3.91937,,,0,0,0,0,",
        // ISO dates.
        "MSG,3,1,1,4CA2D6,1,2023-07-01,12:00:02.000,2023-07-01,12:00:02.000,,38000,,,52.25720,3.91937,,,0,0,0,0",
        // Times without milliseconds.
        "MSG,3,1,1,4CA2D6,1,2023/07/01,12:00:03,2023/07/01,12:00:03,,38000,,,52.25720,3.91937,,,0,0,0,0",
        // 20 fields: refused, and only this line.
        "MSG,3,1,1,4CA2D6,1,2023/07/01,12:00:04,2023/07/01,12:00:04,,38000,,,52.25720,3.91937,,,0,0",
        "MSG,3,1,1,4CA2D6,1,2023/07/01,12:00:05,2023/07/01,12:00:05,,38000,,,52.25720,3.91937,,,0,0,0,0",
    ];
    let log = lines.join("\n");
    let (_, rec) = read_any(log.as_bytes(), "variants.sbs").unwrap();
    assert_eq!(
        (rec.stats.rows, rec.stats.used, rec.stats.undecoded),
        (6, 5, 1)
    );
    // 2023-07-01 12:00:00 UTC.
    let t0 = 1_688_212_800.0;
    let t: Vec<f64> = rec.rows.iter().map(|r| r.t_s - t0).collect();
    assert_eq!(t, [0.0, 1.0, 2.0, 3.0, 5.0]);
    assert_eq!(rec.rows[0].update.on_ground, None);
    assert_eq!(rec.rows[1].update.on_ground, Some(false));
    assert!(rec.rows.iter().all(|r| r.update.lat_lon_deg.is_some()));
}

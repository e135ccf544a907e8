//! A time window of a recording (`vfrcas replay --from T --to T`).

use vfrcas_formats::recording::{sbs_time_s, Row};

/// A time as the replay's `--from` / `--to` take it: a number is seconds on the recording's
/// own clock (since the epoch for ADS-B JSON rows and SBS-1 logs, since the receiver started
/// for a Beast capture, the file's time for a `.daa` file); an ISO 8601 date and time in UTC,
/// `2021-10-07T12:00:00Z` (the `Z` may be left out, a space may replace the `T`, seconds may
/// have a fraction), is seconds since the epoch.
pub fn parse_time(text: &str) -> Result<f64, String> {
    let t = text.trim();
    if let Ok(s) = t.parse::<f64>() {
        return if s.is_finite() {
            Ok(s)
        } else {
            Err(format!("'{t}' is not a time"))
        };
    }
    let iso = t.strip_suffix('Z').unwrap_or(t);
    iso.split_once(['T', ' '])
        .filter(|(date, _)| date.len() == 10 && date.as_bytes()[4] == b'-')
        .and_then(|(date, time)| sbs_time_s(&date.replace('-', "/"), time))
        .ok_or_else(|| {
            format!("'{t}' is neither seconds nor an ISO 8601 UTC time (2021-10-07T12:00:00Z)")
        })
}

/// The rows timed within `[from, to]` (either end open when `None`), for rows in time order.
/// Refuses an empty window or one that holds no row, saying what the recording spans.
pub fn cut(rows: &[Row], from: Option<f64>, to: Option<f64>) -> Result<&[Row], String> {
    let lo = from.unwrap_or(f64::NEG_INFINITY);
    let hi = to.unwrap_or(f64::INFINITY);
    if lo > hi {
        return Err(format!("--from {lo} is after --to {hi}"));
    }
    let start = rows.partition_point(|r| r.t_s < lo);
    let end = rows.partition_point(|r| r.t_s <= hi);
    if start >= end {
        let span = match (rows.first(), rows.last()) {
            (Some(a), Some(b)) => format!("{:.0} to {:.0} s", a.t_s, b.t_s),
            _ => "nothing".into(),
        };
        return Err(format!(
            "no row between {lo} and {hi} s (the recording spans {span})"
        ));
    }
    Ok(&rows[start..end])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn times_are_seconds_or_iso() {
        assert_eq!(parse_time("1633608000"), Ok(1_633_608_000.0));
        assert_eq!(parse_time("12.5"), Ok(12.5));
        assert_eq!(parse_time("2021-10-07T12:00:00Z"), Ok(1_633_608_000.0));
        assert_eq!(parse_time("2021-10-07 12:00:01.5"), Ok(1_633_608_001.5));
        for bad in [
            "",
            "noon",
            "2021-13-07T12:00:00Z",
            "inf",
            "2021/10/07T12:00:00",
        ] {
            assert!(parse_time(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn the_window_keeps_its_rows_and_refuses_an_empty_one() {
        let rows: Vec<Row> = (0..10)
            .map(|k| Row {
                t_s: k as f64,
                update: vfrcas_formats::feed::Update {
                    icao: 1,
                    ..Default::default()
                },
            })
            .collect();
        let w = cut(&rows, Some(2.0), Some(4.0)).unwrap();
        assert_eq!(w.iter().map(|r| r.t_s).collect::<Vec<_>>(), [2.0, 3.0, 4.0]);
        assert_eq!(cut(&rows, None, Some(0.5)).unwrap().len(), 1);
        assert_eq!(cut(&rows, None, None).unwrap().len(), 10);
        assert!(cut(&rows, Some(5.0), Some(1.0))
            .unwrap_err()
            .contains("after"));
        let e = cut(&rows, Some(20.0), None).unwrap_err();
        assert!(e.contains("spans 0 to 9 s"), "{e}");
    }
}

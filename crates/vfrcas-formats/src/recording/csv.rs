//! CSV rows with a header line: OpenSky's state vectors (the Impala `state_vectors_data4`
//! history and the hourly samples of opensky-network.org/datasets/states, columns `time`,
//! `icao24`, `lat`, `lon`, `velocity`, `heading`, `vertrate`, `callsign`, `onground`,
//! `alert`, `spi`, `squawk`, `baroaltitude`, `geoaltitude`, `lastposupdate`,
//! `lastcontact`, sometimes `hour`), or the same names as the JSON rows (`timestamp`,
//! `latitude`, ...): each line becomes the JSON row of its names and goes through the same
//! conversion. Empty fields are null; `true`/`false` are booleans; `icao24`, `callsign` and
//! `squawk` stay text; a time that is not a number may be an ISO 8601 UTC time
//! (`2021-10-07 12:00:00+00:00`, as pandas writes one), read as s since the epoch.

use super::{convert, sbs_time_s, RawRow, Recording, TimeUnit};
use serde_json::{Map, Value};

/// The first line is a header naming `icao24` and a time (`time` or `timestamp`).
pub(super) fn is_header(text: &[u8]) -> bool {
    let line = text
        .split(|&b| b == b'\n')
        .find(|l| !l.iter().all(u8::is_ascii_whitespace));
    let Some(line) = line else { return false };
    let names: Vec<String> = split(&String::from_utf8_lossy(line))
        .into_iter()
        .map(|n| n.trim().to_ascii_lowercase())
        .collect();
    names.len() > 1
        && names.iter().any(|n| n == "icao24")
        && names.iter().any(|n| n == "time" || n == "timestamp")
}

/// Splits a CSV line at commas outside double quotes, and unquotes (`""` is a quote).
fn split(line: &str) -> Vec<String> {
    let line = line.trim_end_matches(['\r', '\n']);
    let mut out = vec![String::new()];
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '"' if quoted && chars.peek() == Some(&'"') => {
                chars.next();
                out.last_mut().unwrap().push('"');
            }
            '"' => quoted = !quoted,
            ',' if !quoted => out.push(String::new()),
            c => out.last_mut().unwrap().push(c),
        }
    }
    out
}

/// An ISO 8601 UTC time as s since the epoch (`2021-10-07 12:00:00`, a `T`, a `Z` or
/// `+00:00` allowed).
fn iso_s(t: &str) -> Option<f64> {
    let t = t.trim();
    let t = t
        .strip_suffix('Z')
        .or_else(|| t.strip_suffix("+00:00"))
        .unwrap_or(t);
    let (date, time) = t.split_once(['T', ' '])?;
    sbs_time_s(date, time)
}

fn value(name: &str, field: &str) -> Value {
    let f = field.trim();
    if f.is_empty() || f.eq_ignore_ascii_case("null") || f.eq_ignore_ascii_case("nan") {
        return Value::Null;
    }
    if matches!(name, "icao24" | "callsign" | "squawk") {
        return Value::String(f.to_string());
    }
    match f.to_ascii_lowercase().as_str() {
        "true" => return Value::Bool(true),
        "false" => return Value::Bool(false),
        _ => {}
    }
    if let Ok(x) = f.parse::<f64>() {
        if let Some(n) = serde_json::Number::from_f64(x) {
            return Value::Number(n);
        }
    }
    if matches!(name, "time" | "timestamp") {
        if let Some(s) = iso_s(f).and_then(serde_json::Number::from_f64) {
            return Value::Number(s);
        }
    }
    Value::String(f.to_string())
}

/// Reads the rows of a CSV file into `rec`; an error names the line (1-based) and the field.
pub(super) fn read_rows(
    text: &[u8],
    rec: &mut Recording,
    unit: &mut Option<TimeUnit>,
) -> Result<(), String> {
    let mut header: Option<Vec<String>> = None;
    for (n, line) in text.split(|&b| b == b'\n').enumerate() {
        if line.iter().all(u8::is_ascii_whitespace) {
            continue;
        }
        let fields = split(&String::from_utf8_lossy(line));
        let Some(names) = &header else {
            header = Some(
                fields
                    .iter()
                    .map(|f| f.trim().to_ascii_lowercase())
                    .collect(),
            );
            continue;
        };
        if fields.len() != names.len() {
            return Err(format!(
                "line {}: {} fields, the header has {}",
                n + 1,
                fields.len(),
                names.len()
            ));
        }
        let map: Map<String, Value> = names
            .iter()
            .zip(&fields)
            .map(|(name, f)| (name.clone(), value(name, f)))
            .collect();
        let index = rec.stats.rows;
        let raw: RawRow = serde_json::from_value(Value::Object(map))
            .map_err(|e| format!("line {}: {e}", n + 1))?;
        rec.stats.rows += 1;
        if let Some(r) =
            convert(raw, index, unit, &mut rec.stats).map_err(|m| format!("line {}: {m}", n + 1))?
        {
            rec.stats.used += 1;
            rec.rows.push(r);
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_split_and_type() {
        assert_eq!(split("a,\"b,c\",\"d\"\"e\",\r"), ["a", "b,c", "d\"e", ""]);
        assert_eq!(value("icao24", "400123"), Value::String("400123".into()));
        assert_eq!(value("onground", "False"), Value::Bool(false));
        assert_eq!(value("lat", ""), Value::Null);
        assert_eq!(
            value("time", "2021-10-07 12:00:00+00:00"),
            serde_json::json!(1_633_608_000.0)
        );
    }
}

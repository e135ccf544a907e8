//! SVG primitives: number formatting, escaping, text width, and the elements every chart is
//! drawn with.

use std::fmt::Write;

pub(crate) const CHAR_W: f64 = 6.8; // pixels per character at 11 px

/// A pixel coordinate, displayed with at most two decimals (clamped, never NaN).
#[derive(Clone, Copy)]
pub(crate) struct P(pub(crate) f64);

impl std::fmt::Display for P {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let v = if self.0.is_finite() {
            self.0.clamp(-1e6, 1e6)
        } else {
            0.0
        };
        let s = format!("{v:.2}");
        let s = trim_zeros(&s);
        f.write_str(if s == "-0" { "0" } else { s })
    }
}

/// Escapes XML special characters and drops characters XML 1.0 forbids.
pub(crate) fn esc(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&apos;"),
            '\t' | '\n' | '\r' => o.push(' '),
            c if c < ' ' || c == '\u{FFFE}' || c == '\u{FFFF}' => {}
            c => o.push(c),
        }
    }
    o
}

pub(crate) fn truncate(s: &str, max: usize) -> String {
    if s.chars().count() <= max {
        return s.to_string();
    }
    s.chars()
        .take(max.saturating_sub(1))
        .chain(Some('…'))
        .collect()
}

pub(crate) fn text_w(s: &str) -> f64 {
    s.chars().count() as f64 * CHAR_W
}

pub(crate) const SUPTITLE: &str =
    r##"text-anchor="middle" font-size="16" font-weight="bold" fill="#111""##;
pub(crate) const TITLE: &str =
    r##"text-anchor="middle" font-size="14" font-weight="bold" fill="#111""##;
pub(crate) const AXIS_LABEL: &str = r##"text-anchor="middle" font-size="12" fill="#111""##;
pub(crate) const TICK_X: &str = r##"text-anchor="middle" font-size="11" fill="#333""##;
pub(crate) const TICK_Y: &str = r##"text-anchor="end" font-size="11" fill="#333""##;
pub(crate) const NOTE: &str = r##"font-size="11" fill="#222""##;
pub(crate) const FRAME: &str = r##"fill="none" stroke="#333" stroke-width="1""##;

pub(crate) fn svg_open(w: f64, h: f64) -> String {
    let (w, h) = (P(w), P(h));
    format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\"{w}\" height=\"{h}\" \
         viewBox=\"0 0 {w} {h}\" font-family=\"Helvetica, Arial, sans-serif\">\n\
         <rect x=\"0\" y=\"0\" width=\"{w}\" height=\"{h}\" fill=\"white\"/>\n"
    )
}

/// Appends a `<text>` element; empty text is skipped.
pub(crate) fn text(out: &mut String, (x, y): (f64, f64), style: &str, s: &str) {
    if !s.trim().is_empty() {
        let (x, y, s) = (P(x), P(y), esc(s));
        let _ = writeln!(out, "<text x=\"{x}\" y=\"{y}\" {style}>{s}</text>");
    }
}

pub(crate) fn rect(out: &mut String, (x, y, w, h): (f64, f64, f64, f64), style: &str) {
    let (x, y, w, h) = (P(x), P(y), P(w), P(h));
    let _ = writeln!(
        out,
        "<rect x=\"{x}\" y=\"{y}\" width=\"{w}\" height=\"{h}\" {style}/>"
    );
}

pub(crate) fn trim_zeros(s: &str) -> &str {
    let t = s.trim_end_matches('0').trim_end_matches('.');
    if s.contains('.') {
        t
    } else {
        s
    }
}

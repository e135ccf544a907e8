//! Dependency-free SVG plots: top views of aircraft paths and time histories.
//!
//! A [`Chart`] holds line [`Series`], point [`Marker`]s, translucent [`Circle`]s
//! (e.g. protection zones) and annotated [`Segment`]s (e.g. closest approach).
//! [`Chart::to_svg`] renders one chart; [`stacked`] and [`grid`] combine several
//! charts into one SVG document. Values that are not finite (or beyond ±1e100)
//! are skipped and break the line; rendering never panics.
#![deny(missing_docs)]
#![forbid(unsafe_code)]

use std::fmt::Write;

/// Okabe-Ito colour-blind-friendly palette (plus grey), in the order used for series.
const PALETTE: [&str; 9] = [
    "#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000", "#999999",
    "#F0E442",
];
const CHAR_W: f64 = 6.8;
const LEGEND_CHARS: usize = 30;
const DEFAULT_W: f64 = 800.0;
const DEFAULT_H: f64 = 600.0;
const MIN_PX: f64 = 120.0;

/// How a series line is stroked.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LineStyle {
    /// Continuous line.
    Solid,
    /// Long dashes.
    Dashed,
    /// Round dots.
    Dotted,
}

/// A polyline in data coordinates with a legend label.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend text; an empty label gives no legend entry.
    pub label: String,
    /// Points `(x, y)`; non-finite points are skipped and break the line.
    pub points: Vec<(f64, f64)>,
    /// Stroke style.
    pub style: LineStyle,
    /// Palette index; `None` takes the next unused colour in order.
    pub colour: Option<usize>,
}

impl Series {
    /// A solid series with an automatic colour.
    pub fn new(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Series {
            label: label.into(),
            points,
            style: LineStyle::Solid,
            colour: None,
        }
    }
    /// Sets the line style.
    pub fn style(mut self, style: LineStyle) -> Self {
        self.style = style;
        self
    }
    /// Sets the palette index (taken modulo the palette length).
    pub fn colour(mut self, index: usize) -> Self {
        self.colour = Some(index);
        self
    }
}

/// Shape of a [`Marker`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MarkerShape {
    /// Filled disc.
    Circle,
    /// Diagonal cross.
    Cross,
    /// Filled square.
    Square,
    /// Filled upward triangle.
    Triangle,
}

/// A labelled point symbol in data coordinates.
#[derive(Clone, Debug)]
pub struct Marker {
    /// X position (data units).
    pub x: f64,
    /// Y position (data units).
    pub y: f64,
    /// Text drawn next to the symbol (may be empty).
    pub label: String,
    /// Symbol shape.
    pub shape: MarkerShape,
}

impl Marker {
    /// A marker at `(x, y)`.
    pub fn new(x: f64, y: f64, label: impl Into<String>, shape: MarkerShape) -> Self {
        Marker {
            x,
            y,
            label: label.into(),
            shape,
        }
    }
}

/// A translucent disc in data coordinates (an ellipse unless the chart has equal aspect).
#[derive(Clone, Debug)]
pub struct Circle {
    /// Centre x (data units).
    pub cx: f64,
    /// Centre y (data units).
    pub cy: f64,
    /// Radius (data units).
    pub r: f64,
    /// Legend text; empty gives no legend entry.
    pub label: String,
}

impl Circle {
    /// A disc centred at `(cx, cy)` with radius `r`.
    pub fn new(cx: f64, cy: f64, r: f64, label: impl Into<String>) -> Self {
        Circle {
            cx,
            cy,
            r,
            label: label.into(),
        }
    }
}

/// A thin line between two data points, labelled at its midpoint.
#[derive(Clone, Debug)]
pub struct Segment {
    /// Start point (data units).
    pub from: (f64, f64),
    /// End point (data units).
    pub to: (f64, f64),
    /// Text drawn at the midpoint (may be empty).
    pub label: String,
}

impl Segment {
    /// A segment from `from` to `to`.
    pub fn new(from: (f64, f64), to: (f64, f64), label: impl Into<String>) -> Self {
        Segment {
            from,
            to,
            label: label.into(),
        }
    }
}

/// One plot: axes, grid, legend and the drawn items.
#[derive(Clone, Debug, Default)]
pub struct Chart {
    /// Title above the plot area (may be empty).
    pub title: String,
    /// Label of the horizontal axis.
    pub x_label: String,
    /// Label of the vertical axis.
    pub y_label: String,
    /// Lines, drawn in order.
    pub series: Vec<Series>,
    /// Point symbols, drawn above the lines.
    pub markers: Vec<Marker>,
    /// Translucent discs, drawn below the lines.
    pub circles: Vec<Circle>,
    /// Annotated thin lines.
    pub segments: Vec<Segment>,
    /// One data unit has the same pixel length on both axes.
    pub equal_aspect: bool,
    /// Width in pixels (non-positive or non-finite: 800; at least 120).
    pub width_px: f64,
    /// Height in pixels (non-positive or non-finite: 600; at least 120).
    pub height_px: f64,
}

impl Chart {
    /// An empty 800x600 chart.
    pub fn new(title: impl Into<String>, x: impl Into<String>, y: impl Into<String>) -> Self {
        let (title, x_label, y_label) = (title.into(), x.into(), y.into());
        let (width_px, height_px) = (DEFAULT_W, DEFAULT_H);
        Chart {
            title,
            x_label,
            y_label,
            width_px,
            height_px,
            ..Default::default()
        }
    }

    /// Renders the chart as a standalone SVG 1.1 document.
    pub fn to_svg(&self) -> String {
        let (w, h) = chart_size(self);
        let (mut out, m) = (svg_open(w, h), margins(self, w, h, true));
        render_panel(&mut out, self, (0.0, 0.0, w, h), &m, 0);
        out + "</svg>\n"
    }
}

/// Charts stacked vertically in one SVG (like subplots sharing a time axis).
///
/// Every panel keeps its own title, y label and legend; plot areas are aligned.
/// An x label equal to the bottom panel's is shown once, under the bottom panel.
pub fn stacked(title: &str, panels: &[Chart], width_px: f64, panel_height_px: f64) -> String {
    layout(title, panels, 1, (width_px, panel_height_px), true)
}

/// Charts laid out in rows of `columns` panels, each `panel_w` x `panel_h` pixels.
///
/// Plot areas are aligned per column (left/right margins) and per row (top/bottom).
pub fn grid(title: &str, panels: &[Chart], columns: usize, panel_w: f64, panel_h: f64) -> String {
    layout(title, panels, columns, (panel_w, panel_h), false)
}

fn layout(title: &str, panels: &[Chart], cols: usize, size: (f64, f64), shared_x: bool) -> String {
    let (n, cols) = (panels.len(), cols.clamp(1, panels.len().max(1)));
    let rows = n.div_ceil(cols).max(1);
    let (pw, ph) = (size_or(size.0, DEFAULT_W), size_or(size.1, DEFAULT_H / 2.0));
    let head = if title.trim().is_empty() { 0.0 } else { 32.0 };
    let mut out = svg_open(pw * cols as f64, head + ph * rows as f64);
    text(&mut out, (pw * cols as f64 / 2.0, 22.0), SUPTITLE, title);
    let show_x = |i: usize| !shared_x || i + 1 == n || panels[i].x_label != panels[n - 1].x_label;
    let ms: Vec<Margins> = (0..n)
        .map(|i| margins(&panels[i], pw, ph, show_x(i)))
        .collect();
    for (i, chart) in panels.iter().enumerate() {
        let (r, c) = (i / cols, i % cols);
        let col = || ms.iter().skip(c).step_by(cols);
        let row = || ms.iter().skip(r * cols).take(cols);
        let mut m = ms[i];
        m.left = col().fold(0.0, |a, m| m.left.max(a));
        m.right = col().fold(0.0, |a, m| m.right.max(a));
        m.top = row().fold(0.0, |a, m| m.top.max(a));
        m.bottom = row().fold(0.0, |a, m| m.bottom.max(a));
        let _ = write!(out, "<g id=\"panel-{i}\">");
        let frame = (c as f64 * pw, head + r as f64 * ph, pw, ph);
        render_panel(&mut out, chart, frame, &m, i);
        out.push_str("</g>\n");
    }
    out + "</svg>\n"
}

/// "Nice" tick values (steps of 1, 2 or 5 times a power of ten) inside `[min, max]`.
///
/// Returns an empty vector for non-finite input; equal bounds are padded first.
pub fn nice_ticks(min: f64, max: f64, target_count: usize) -> Vec<f64> {
    if !min.is_finite() || !max.is_finite() {
        return Vec::new();
    }
    let (lo, hi) = pad_zero(min.min(max), min.max(max));
    nice_step(hi - lo, target_count).map_or(Vec::new(), |step| ticks_in(lo, hi, step))
}

/// Multiples of `step` inside `[lo, hi]`, rounded to the step's decimals.
fn ticks_in(lo: f64, hi: f64, step: f64) -> Vec<f64> {
    let (first, last) = ((lo / step - 1e-9).ceil(), (hi / step + 1e-9).floor());
    if !(last - first).is_finite() || last - first > 10_000.0 {
        return Vec::new();
    }
    let scale = 10f64.powi((-(step.log10() + 1e-9).floor()).clamp(0.0, 300.0) as i32);
    let tick = |k: i64| ((first + k as f64) * step * scale).round() / scale;
    let clean = |v: f64| if v.abs() < step * 1e-6 { 0.0 } else { v };
    (0..=(last - first) as i64)
        .map(|k| clean(tick(k)))
        .collect()
}

/// Pixels per data unit `(x, y)` of a standalone chart's plot area.
#[cfg_attr(not(test), allow(dead_code))] // for tests and crate-internal callers
pub(crate) fn plot_scale(chart: &Chart) -> (f64, f64) {
    let (w, h) = chart_size(chart);
    let ax = axes(chart, (0.0, 0.0, w, h), &margins(chart, w, h, true));
    (ax.w / (ax.x1 - ax.x0), ax.h / (ax.y1 - ax.y0))
}

fn chart_size(c: &Chart) -> (f64, f64) {
    (
        size_or(c.width_px, DEFAULT_W),
        size_or(c.height_px, DEFAULT_H),
    )
}

fn size_or(v: f64, default: f64) -> f64 {
    let ok = v.is_finite() && v > 0.0;
    if ok {
        v.clamp(MIN_PX, 100_000.0)
    } else {
        default
    }
}

/// Data values beyond ±1e100 are treated like NaN: they would overflow the layout maths.
fn usable(v: f64) -> bool {
    v.is_finite() && v.abs() <= 1e100
}

fn nice_step(span: f64, target: usize) -> Option<f64> {
    if !span.is_finite() || span <= 0.0 {
        return None;
    }
    let raw = span / target.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let f = [(1.5, 1.0), (3.0, 2.0), (7.0, 5.0)]
        .iter()
        .find(|(lim, _)| raw / mag < *lim);
    Some(f.map_or(10.0, |(_, f)| *f) * mag).filter(|s| s.is_finite() && *s > 0.0)
}

/// Widens a zero-width range by ±5 % of its magnitude (±1 around zero).
fn pad_zero(lo: f64, hi: f64) -> (f64, f64) {
    let mag = lo.abs().max(hi.abs());
    let pad = if mag > 0.0 { 0.05 * mag } else { 1.0 };
    if hi - lo > mag * 1e-12 {
        (lo, hi)
    } else {
        (lo - pad, hi + pad)
    }
}

/// Tick labels without float noise; exponent notation for huge or tiny values.
fn tick_labels(ticks: &[f64]) -> Vec<String> {
    let step = ticks
        .get(1)
        .zip(ticks.first())
        .map_or(1.0, |(b, a)| (b - a).abs());
    let max_abs = ticks.iter().fold(0.0f64, |a, t| a.max(t.abs()));
    let exp = max_abs >= 1e5 || (max_abs > 0.0 && max_abs < 1e-3);
    // Fewest decimals that represent every tick to well within one step.
    let tol = step.max(f64::MIN_POSITIVE) * 1e-3;
    let p = |d: i32| 10f64.powi(d);
    let exact = |d: i32| {
        ticks
            .iter()
            .all(|t| ((t * p(d)).round() / p(d) - t).abs() < tol)
    };
    let dec = (0..=15).find(|&d| exact(d)).unwrap_or(15) as usize;
    let label = |t: f64| {
        if t.abs() < step * 1e-6 {
            "0".to_string()
        } else if exp {
            let s = format!("{t:.3e}");
            let (mant, e) = s.split_once('e').unwrap_or((&s, "0"));
            format!("{}e{e}", trim_zeros(mant))
        } else {
            trim_zeros(&format!("{t:.dec$}")).to_string()
        }
    };
    ticks.iter().map(|&t| label(t)).collect()
}

fn trim_zeros(s: &str) -> &str {
    let t = s.trim_end_matches('0').trim_end_matches('.');
    if s.contains('.') {
        t
    } else {
        s
    }
}

/// A pixel coordinate, displayed with at most two decimals (clamped, never NaN).
#[derive(Clone, Copy)]
struct P(f64);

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
fn esc(s: &str) -> String {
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

fn truncate(s: &str, max: usize) -> String {
    if s.chars().count() <= max {
        return s.to_string();
    }
    s.chars()
        .take(max.saturating_sub(1))
        .chain(Some('…'))
        .collect()
}

fn text_w(s: &str) -> f64 {
    s.chars().count() as f64 * CHAR_W
}

const SUPTITLE: &str = r##"text-anchor="middle" font-size="16" font-weight="bold" fill="#111""##;
const TITLE: &str = r##"text-anchor="middle" font-size="14" font-weight="bold" fill="#111""##;
const AXIS_LABEL: &str = r##"text-anchor="middle" font-size="12" fill="#111""##;
const TICK_X: &str = r##"text-anchor="middle" font-size="11" fill="#333""##;
const TICK_Y: &str = r##"text-anchor="end" font-size="11" fill="#333""##;
const NOTE: &str = r##"font-size="11" fill="#222""##;
const FRAME: &str = r##"fill="none" stroke="#333" stroke-width="1""##;

fn svg_open(w: f64, h: f64) -> String {
    let (w, h) = (P(w), P(h));
    format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\"{w}\" height=\"{h}\" \
         viewBox=\"0 0 {w} {h}\" font-family=\"Helvetica, Arial, sans-serif\">\n\
         <rect x=\"0\" y=\"0\" width=\"{w}\" height=\"{h}\" fill=\"white\"/>\n"
    )
}

/// Appends a `<text>` element; empty text is skipped.
fn text(out: &mut String, (x, y): (f64, f64), style: &str, s: &str) {
    if !s.trim().is_empty() {
        let (x, y, s) = (P(x), P(y), esc(s));
        let _ = writeln!(out, "<text x=\"{x}\" y=\"{y}\" {style}>{s}</text>");
    }
}

fn rect(out: &mut String, (x, y, w, h): (f64, f64, f64, f64), style: &str) {
    let (x, y, w, h) = (P(x), P(y), P(w), P(h));
    let _ = writeln!(
        out,
        "<rect x=\"{x}\" y=\"{y}\" width=\"{w}\" height=\"{h}\" {style}/>"
    );
}

/// Panel margins around the plot area, in pixels, and whether to draw the x label.
#[derive(Clone, Copy, Debug)]
struct Margins {
    left: f64,
    right: f64,
    top: f64,
    bottom: f64,
    show_x: bool,
}

/// Linear mapping from data limits to a plot rectangle, with the tick steps.
struct Axes {
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
    steps: (Option<f64>, Option<f64>),
    left: f64,
    top: f64,
    w: f64,
    h: f64,
}

impl Axes {
    fn sx(&self, x: f64) -> f64 {
        self.left + (x - self.x0) / (self.x1 - self.x0) * self.w
    }
    fn sy(&self, y: f64) -> f64 {
        self.top + self.h - (y - self.y0) / (self.y1 - self.y0) * self.h
    }
    fn ticks(&self) -> (Vec<f64>, Vec<f64>) {
        let (xs, ys) = self.steps;
        let x = xs.map_or(Vec::new(), |s| ticks_in(self.x0, self.x1, s));
        (x, ys.map_or(Vec::new(), |s| ticks_in(self.y0, self.y1, s)))
    }
}

fn x_target(w: f64) -> usize {
    ((w / 65.0) as usize).clamp(2, 12)
}

fn y_target(h: f64) -> usize {
    ((h / 32.0) as usize).clamp(3, 10)
}

/// Legend entries: labelled series (colour, style) then labelled circles (colour, None).
fn legend_entries(chart: &Chart) -> Vec<(&'static str, Option<LineStyle>, String)> {
    let series = chart.series.iter().zip(series_colours(chart));
    let lines = series.map(|(s, c)| (c, Some(s.style), &s.label));
    let discs = chart
        .circles
        .iter()
        .enumerate()
        .map(|(i, c)| (circle_colour(chart, i), None, &c.label));
    let all = lines.chain(discs).filter(|e| !e.2.trim().is_empty());
    all.map(|(c, s, l)| (c, s, truncate(l, LEGEND_CHARS)))
        .collect()
}

/// Series colours: explicit palette indices, then free palette entries in order.
fn series_colours(chart: &Chart) -> Vec<&'static str> {
    let n = PALETTE.len();
    let taken: Vec<usize> = chart
        .series
        .iter()
        .filter_map(|s| s.colour)
        .map(|c| c % n)
        .collect();
    let mut free: Vec<usize> = (0..n).filter(|i| !taken.contains(i)).collect();
    if free.is_empty() {
        free = (0..n).collect();
    }
    let mut auto = free.into_iter().cycle();
    let mut pick = |s: &Series| s.colour.map_or_else(|| auto.next().unwrap_or(0), |c| c % n);
    chart.series.iter().map(|s| PALETTE[pick(s)]).collect()
}

fn circle_colour(chart: &Chart, i: usize) -> &'static str {
    PALETTE[(chart.series.len() + i) % PALETTE.len()]
}

fn margins(chart: &Chart, w: f64, h: f64, show_x: bool) -> Margins {
    let top = if chart.title.trim().is_empty() {
        14.0
    } else {
        36.0
    };
    let bottom = if show_x && !chart.x_label.trim().is_empty() {
        48.0
    } else {
        30.0
    };
    let chars = legend_entries(chart)
        .iter()
        .map(|e| e.2.chars().count())
        .max();
    let right = chars.map_or(24.0, |n| (46.0 + n as f64 * CHAR_W).min(w * 0.4) + 22.0);
    // Width of the y tick labels, estimated from a preliminary layout.
    let mut m = Margins {
        left: 70.0,
        right,
        top,
        bottom,
        show_x,
    };
    let ax = axes(chart, (0.0, 0.0, w, h), &m);
    let label_w = tick_labels(&ax.ticks().1)
        .iter()
        .map(|l| text_w(l))
        .fold(0.0, f64::max);
    let ylab = if chart.y_label.trim().is_empty() {
        0.0
    } else {
        20.0
    };
    m.left = 14.0 + ylab + label_w + CHAR_W;
    m
}

/// Finite data bounds `[xmin, xmax, ymin, ymax]` of everything drawn.
fn data_bounds(chart: &Chart) -> Option<[f64; 4]> {
    let mut b: Option<[f64; 4]> = None;
    let mut add = |(x, y): (f64, f64)| {
        if usable(x) && usable(y) {
            let v = b.get_or_insert([x, x, y, y]);
            *v = [v[0].min(x), v[1].max(x), v[2].min(y), v[3].max(y)];
        }
    };
    chart
        .series
        .iter()
        .for_each(|s| s.points.iter().for_each(|&p| add(p)));
    chart.markers.iter().for_each(|m| add((m.x, m.y)));
    for s in &chart.segments {
        add(s.from);
        add(s.to);
    }
    for c in chart.circles.iter().filter(|c| usable(c.r)) {
        add((c.cx - c.r.abs(), c.cy - c.r.abs()));
        add((c.cx + c.r.abs(), c.cy + c.r.abs()));
    }
    b
}

/// Widens `[lo, hi]` outwards to multiples of a nice step; returns the step too.
fn snap(lo: f64, hi: f64, target: usize) -> (f64, f64, Option<f64>) {
    match nice_step(hi - lo, target) {
        Some(s) => (
            (lo / s + 1e-9).floor() * s,
            (hi / s - 1e-9).ceil() * s,
            Some(s),
        ),
        None => (lo, hi, None),
    }
}

fn axes(chart: &Chart, (fx, fy, fw, fh): (f64, f64, f64, f64), m: &Margins) -> Axes {
    let w = (fw - m.left - m.right).max(10.0);
    let h = (fh - m.top - m.bottom).max(10.0);
    let b = data_bounds(chart).unwrap_or([0.0, 1.0, 0.0, 1.0]);
    let ((x0, x1), (y0, y1)) = (pad_zero(b[0], b[1]), pad_zero(b[2], b[3]));
    let (x0, x1, y0, y1, steps) = if chart.equal_aspect {
        let pad = 0.05 * (x1 - x0).max(y1 - y0);
        let s = (w / (x1 - x0 + 2.0 * pad)).min(h / (y1 - y0 + 2.0 * pad));
        let (cx, cy, hw, hh) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0, w / s / 2.0, h / s / 2.0);
        // One step on both axes keeps the grid cells square.
        let steps = nice_step(2.0 * hw, x_target(w)).zip(nice_step(2.0 * hh, y_target(h)));
        let step = steps.map(|(a, b)| a.max(b));
        (cx - hw, cx + hw, cy - hh, cy + hh, (step, step))
    } else {
        // x snaps to nice limits (e.g. a time axis); y gets a 5 % margin so
        // lines stay off the frame.
        let (x0, x1, xstep) = snap(x0, x1, x_target(w));
        let (y0, y1) = (y0 - 0.05 * (y1 - y0), y1 + 0.05 * (y1 - y0));
        (x0, x1, y0, y1, (xstep, nice_step(y1 - y0, y_target(h))))
    };
    let (left, top) = (fx + m.left, fy + m.top);
    Axes {
        x0,
        x1,
        y0,
        y1,
        steps,
        left,
        top,
        w,
        h,
    }
}

fn dash(style: LineStyle) -> &'static str {
    match style {
        LineStyle::Solid => "",
        LineStyle::Dashed => " stroke-dasharray=\"7,4\"",
        LineStyle::Dotted => " stroke-dasharray=\"0.5,4\"",
    }
}

/// Path data for a polyline; breaks at unusable points, drops sub-half-pixel steps.
fn path_data(points: &[(f64, f64)], ax: &Axes) -> String {
    let mut d = String::with_capacity(points.len().min(200_000) * 14);
    let (mut last, mut run, mut pending) = ((0.0, 0.0), 0usize, None::<(f64, f64)>);
    let end_run = |d: &mut String, run: usize, pending: Option<(f64, f64)>| match pending {
        Some((x, y)) => drop(write!(d, "L{} {}", P(x), P(y))),
        None if run == 1 => d.push_str("l0.01 0"), // a lone point: round cap draws a dot
        None => {}
    };
    for &(x, y) in points {
        if !usable(x) || !usable(y) {
            end_run(&mut d, run, pending.take());
            run = 0;
            continue;
        }
        let p = (ax.sx(x), ax.sy(y));
        if run > 0 && (p.0 - last.0).abs() < 0.5 && (p.1 - last.1).abs() < 0.5 {
            pending = Some(p);
            continue;
        }
        let cmd = if run == 0 { 'M' } else { 'L' };
        let _ = write!(d, "{cmd}{} {}", P(p.0), P(p.1));
        (last, pending, run) = (p, None, run + 1);
    }
    end_run(&mut d, run, pending);
    d
}

fn marker_svg(out: &mut String, shape: MarkerShape, x: f64, y: f64) {
    let fill = "fill=\"#222\" stroke=\"white\" stroke-width=\"1\"";
    let (px, py) = (P(x), P(y));
    let el = match shape {
        MarkerShape::Circle => format!("<circle cx=\"{px}\" cy=\"{py}\" r=\"4.5\" {fill}/>"),
        MarkerShape::Square => return rect(out, (x - 4.0, y - 4.0, 8.0, 8.0), fill),
        MarkerShape::Triangle => {
            let (l, r, t, b) = (P(x - 5.0), P(x + 5.0), P(y - 5.5), P(y + 3.5));
            format!("<polygon points=\"{px} {t} {l} {b} {r} {b}\" {fill}/>")
        }
        MarkerShape::Cross => {
            let (x, y) = (P(x - 4.5), P(y - 4.5));
            format!("<path d=\"M{x} {y}l9 9m0 -9l-9 9\" stroke=\"#222\" stroke-width=\"2\"/>")
        }
    };
    out.push_str(&el);
    out.push('\n');
}

/// A small label on a translucent white box, offset by `(ox, oy)` pixels from the
/// point `(x, y)` and kept inside the plot area.
fn annotation(out: &mut String, ax: &Axes, (x, y): (f64, f64), (ox, oy): (f64, f64), s: &str) {
    if s.trim().is_empty() {
        return;
    }
    let s = truncate(s, 40);
    let tw = text_w(&s);
    let (right, bottom) = (ax.left + ax.w, ax.top + ax.h);
    let mut bx = match ox {
        _ if ox.abs() < 2.0 => x - tw / 2.0,
        _ if ox > 0.0 => x + ox,
        _ => x + ox - tw,
    };
    if ox > 0.0 && bx + tw > right {
        bx = x - ox - tw; // flip to the left side at the right edge
    }
    let bx = bx.clamp(ax.left + 2.0, (right - tw - 2.0).max(ax.left + 2.0));
    let base = y + oy + [0.0, 4.0, 10.0][(oy >= -2.0) as usize + (oy > 2.0) as usize];
    let base = base.clamp(ax.top + 12.0, (bottom - 4.0).max(ax.top + 12.0));
    let style = "fill=\"white\" fill-opacity=\"0.6\"";
    rect(out, (bx - 2.0, base - 11.0, tw + 4.0, 14.0), style);
    text(out, (bx, base), NOTE, &s);
}

fn segment_ok(s: &Segment) -> bool {
    [s.from.0, s.from.1, s.to.0, s.to.1]
        .iter()
        .all(|&v| usable(v))
}

/// Label anchor and offset for a pixel segment: a long one is labelled 8 px off its
/// midpoint along the normal (upper side); a short one at its upper end, diagonally.
fn segment_label_at(a: (f64, f64), z: (f64, f64)) -> ((f64, f64), (f64, f64)) {
    let (dx, dy) = (z.0 - a.0, z.1 - a.1);
    let len = dx.hypot(dy);
    if len.is_nan() || len < 40.0 {
        return (if a.1 < z.1 { a } else { z }, (7.0, -7.0));
    }
    let n = (-dy / len * 8.0, dx / len * 8.0);
    let flip = n.1 > 0.0 || (n.1 == 0.0 && n.0 < 0.0);
    let mid = ((a.0 + z.0) / 2.0, (a.1 + z.1) / 2.0);
    (mid, if flip { (-n.0, -n.1) } else { n })
}

fn render_panel(out: &mut String, c: &Chart, frame: (f64, f64, f64, f64), m: &Margins, id: usize) {
    let ax = axes(c, frame, m);
    let (xt, yt) = ax.ticks();
    let (l, t, r, b) = (ax.left, ax.top, ax.left + ax.w, ax.top + ax.h);
    let plot = (l, t, ax.w, ax.h);
    let _ = write!(out, "<defs><clipPath id=\"vfrcas-clip-{id}\">");
    rect(out, plot, "");
    out.push_str("</clipPath></defs>\n");
    // Grid lines and tick marks.
    let (mut grid, mut ticks) = (String::new(), String::new());
    for x in xt.iter().map(|&v| P(ax.sx(v))) {
        let _ = write!(grid, "M{x} {}V{}", P(t), P(b));
        let _ = write!(ticks, "M{x} {}v4", P(b));
    }
    for y in yt.iter().map(|&v| P(ax.sy(v))) {
        let _ = write!(grid, "M{} {y}H{}", P(l), P(r));
        let _ = write!(ticks, "M{} {y}h-4", P(l));
    }
    if !grid.is_empty() {
        let _ = writeln!(out, "<path d=\"{grid}\" fill=\"none\" stroke=\"#e4e4e4\"/>");
        let _ = writeln!(out, "<path d=\"{ticks}\" {FRAME}/>");
    }
    let _ = writeln!(out, "<g clip-path=\"url(#vfrcas-clip-{id})\">");
    render_data(out, c, &ax);
    out.push_str("</g>\n");
    for mk in c.markers.iter().filter(|m| usable(m.x) && usable(m.y)) {
        marker_svg(out, mk.shape, ax.sx(mk.x), ax.sy(mk.y));
    }
    for s in c.segments.iter().filter(|s| segment_ok(s)) {
        let (a, z) = (
            (ax.sx(s.from.0), ax.sy(s.from.1)),
            (ax.sx(s.to.0), ax.sy(s.to.1)),
        );
        let (at, offset) = segment_label_at(a, z);
        annotation(out, &ax, at, offset, &s.label);
    }
    for mk in c.markers.iter().filter(|m| usable(m.x) && usable(m.y)) {
        annotation(out, &ax, (ax.sx(mk.x), ax.sy(mk.y)), (7.0, -7.0), &mk.label);
    }
    rect(out, plot, FRAME);
    for (v, lab) in xt.iter().zip(tick_labels(&xt)) {
        text(out, (ax.sx(*v), b + 17.0), TICK_X, &lab);
    }
    for (v, lab) in yt.iter().zip(tick_labels(&yt)) {
        text(out, (l - 7.0, ax.sy(*v) + 4.0), TICK_Y, &lab);
    }
    if m.show_x {
        text(out, (l + ax.w / 2.0, b + 38.0), AXIS_LABEL, &c.x_label);
    }
    let (yx, yy) = (P(frame.0 + 16.0), P(t + ax.h / 2.0));
    let rotated = format!("{AXIS_LABEL} transform=\"rotate(-90 {yx} {yy})\"");
    text(out, (frame.0 + 16.0, t + ax.h / 2.0), &rotated, &c.y_label);
    text(out, (l + ax.w / 2.0, frame.1 + 24.0), TITLE, &c.title);
    legend(out, c, (r + 12.0, t, m.right - 22.0));
}

/// Circles, series and segments, in data coordinates (drawn inside the clip path).
fn render_data(out: &mut String, c: &Chart, ax: &Axes) {
    for (i, z) in c.circles.iter().enumerate() {
        if !(usable(z.cx) && usable(z.cy) && usable(z.r)) {
            continue;
        }
        let (x, y) = (P(ax.sx(z.cx)), P(ax.sy(z.cy)));
        let rx = P(z.r.abs() * ax.w / (ax.x1 - ax.x0));
        let ry = P(z.r.abs() * ax.h / (ax.y1 - ax.y0));
        let col = circle_colour(c, i);
        let _ = writeln!(
            out,
            "<ellipse cx=\"{x}\" cy=\"{y}\" rx=\"{rx}\" ry=\"{ry}\" fill=\"{col}\" fill-opacity=\"0.15\" \
             stroke=\"{col}\" stroke-opacity=\"0.6\"/>"
        );
    }
    for (s, col) in c.series.iter().zip(series_colours(c)) {
        let d = path_data(&s.points, ax);
        if !d.is_empty() {
            let _ = writeln!(
                out,
                "<path d=\"{d}\" fill=\"none\" stroke=\"{col}\" stroke-width=\"1.8\" \
                 stroke-linejoin=\"round\" stroke-linecap=\"round\"{}/>",
                dash(s.style)
            );
        }
    }
    for s in c.segments.iter().filter(|s| segment_ok(s)) {
        let (ax_, ay) = (P(ax.sx(s.from.0)), P(ax.sy(s.from.1)));
        let (zx, zy) = (P(ax.sx(s.to.0)), P(ax.sy(s.to.1)));
        // A thin dashed line with round dots (zero-length round-capped subpaths) at both ends.
        let _ = writeln!(
            out,
            "<path d=\"M{ax_} {ay}L{zx} {zy}\" fill=\"none\" stroke=\"#444\" stroke-dasharray=\"3,2\"/>\n\
             <path d=\"M{ax_} {ay}h0M{zx} {zy}h0\" stroke=\"#444\" stroke-width=\"4\" stroke-linecap=\"round\"/>"
        );
    }
}

/// The legend box at `(x, y)` with width `w`, right of the plot area.
fn legend(out: &mut String, c: &Chart, (x, y, w): (f64, f64, f64)) {
    let entries = legend_entries(c);
    if entries.is_empty() {
        return;
    }
    let style = "rx=\"3\" fill=\"white\" fill-opacity=\"0.85\" stroke=\"#aaa\"";
    let longest = entries
        .iter()
        .map(|e| e.2.chars().count())
        .max()
        .unwrap_or(0);
    let w = w.min(46.0 + longest as f64 * CHAR_W);
    rect(out, (x, y, w, entries.len() as f64 * 18.0 + 8.0), style);
    let max_chars = ((w - 46.0) / CHAR_W).max(3.0) as usize;
    for (k, (col, line, label)) in entries.iter().enumerate() {
        let ey = y + 13.0 + k as f64 * 18.0;
        match line {
            Some(st) => {
                let (sx, sy, d) = (P(x + 8.0), P(ey), dash(*st));
                let attrs = "fill=\"none\" stroke-width=\"2\" stroke-linecap=\"round\"";
                let _ = writeln!(
                    out,
                    "<path d=\"M{sx} {sy}h24\" stroke=\"{col}\" {attrs}{d}/>"
                );
            }
            None => {
                let style = format!("fill=\"{col}\" fill-opacity=\"0.15\" stroke=\"{col}\"");
                rect(out, (x + 8.0, ey - 5.0, 24.0, 10.0), &style);
            }
        }
        text(out, (x + 38.0, ey + 4.0), NOTE, &truncate(label, max_chars));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Minimal XML well-formedness check: one `<svg` root with xmlns, balanced
    /// tags closed in order, quoted attributes, no raw `&` or `<` in text.
    fn check_well_formed(s: &str) -> Result<(), String> {
        if !s.starts_with("<svg") || !s.contains("xmlns=\"http://www.w3.org/2000/svg\"") {
            return Err("missing <svg root with xmlns".into());
        }
        let (mut stack, mut roots, mut rest) = (Vec::<String>::new(), 0, s);
        while let Some(lt) = rest.find('<') {
            let txt = &rest[..lt];
            let ents = ["&amp;", "&lt;", "&gt;", "&quot;", "&apos;"];
            if ents
                .iter()
                .fold(txt.to_string(), |t, e| t.replace(e, ""))
                .contains('&')
            {
                return Err(format!("raw & in text {txt:?}"));
            }
            let gt = rest[lt..].find('>').ok_or("unterminated tag")? + lt;
            let tag = &rest[lt + 1..gt];
            rest = &rest[gt + 1..];
            if let Some(name) = tag.strip_prefix('/') {
                match stack.pop() {
                    Some(open) if open == name => {}
                    other => return Err(format!("</{name}> closes {other:?}")),
                }
                continue;
            }
            let self_closing = tag.ends_with('/');
            let body = tag.trim_end_matches('/');
            let name: String = body.chars().take_while(|c| !c.is_whitespace()).collect();
            if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric()) {
                return Err(format!("bad tag name in <{tag}>"));
            }
            let mut attrs = body[name.len()..].trim();
            while !attrs.is_empty() {
                let eq = attrs
                    .find("=\"")
                    .ok_or(format!("unquoted attribute in <{tag}>"))?;
                if attrs[..eq].contains(|c: char| c.is_whitespace() || c == '"') {
                    return Err(format!("bad attribute name in <{tag}>"));
                }
                let close = attrs[eq + 2..].find('"').ok_or("unclosed quote")? + eq + 2;
                if attrs[eq + 2..close].contains('<') {
                    return Err("< in attribute".into());
                }
                attrs = attrs[close + 1..].trim_start();
            }
            if stack.is_empty() {
                roots += 1;
            }
            if !self_closing {
                stack.push(name);
            }
        }
        if !stack.is_empty() || roots != 1 || !rest.trim().is_empty() {
            return Err(format!(
                "unclosed {stack:?}, {roots} roots, trailing {rest:?}"
            ));
        }
        Ok(())
    }

    fn sample_top_view() -> Chart {
        let a: Vec<(f64, f64)> = (0..=60).map(|i| (i as f64 * 50.0 - 1500.0, 0.0)).collect();
        let b: Vec<(f64, f64)> = (0..=60)
            .map(|i| (200.0 + 5.0 * i as f64, i as f64 * 45.0 - 1400.0))
            .collect();
        let mut c = Chart::new("Top view <A & B>", "East [m]", "North [m]");
        c.series = vec![
            Series::new("A", a),
            Series::new("B", b).style(LineStyle::Dashed),
        ];
        c.markers = vec![
            Marker::new(-1500.0, 0.0, "A start", MarkerShape::Circle),
            Marker::new(200.0, -1400.0, "B start", MarkerShape::Triangle),
            Marker::new(1500.0, 0.0, "A end", MarkerShape::Square),
            Marker::new(500.0, 1300.0, "B end", MarkerShape::Cross),
        ];
        c.circles = vec![Circle::new(0.0, 0.0, 300.0, "A protection zone (300 m)")];
        c.segments = vec![Segment::new((350.0, 0.0), (350.0, -50.0), "CPA 50 m")];
        c.equal_aspect = true;
        c
    }

    fn sample_time_panels() -> Vec<Chart> {
        let t: Vec<f64> = (0..=600).map(|i| i as f64 * 0.1).collect();
        let curve = |f: &dyn Fn(f64) -> f64| t.iter().map(|&t| (t, f(t))).collect::<Vec<_>>();
        let panel = |y: &str, s: Vec<Series>| {
            let mut c = Chart::new("", "Time [s]", y);
            c.series = s;
            c
        };
        let rate = |t: f64| if (10.0..25.0).contains(&t) { 3.0 } else { 0.0 };
        vec![
            panel(
                "Heading rate [deg/s]",
                vec![
                    Series::new("A", curve(&rate)),
                    Series::new("B", curve(&|t| -rate(t) * 0.5)).style(LineStyle::Dashed),
                ],
            ),
            panel(
                "Heading [deg]",
                vec![
                    Series::new("A", curve(&|t| 90.0 + 3.0 * (t.clamp(10.0, 25.0) - 10.0))),
                    Series::new("B", curve(&|t| 5.0 - 1.5 * (t.clamp(10.0, 25.0) - 10.0)))
                        .style(LineStyle::Dashed),
                ],
            ),
            panel(
                "Bank angle [deg]",
                vec![Series::new("A commanded", curve(&|t| rate(t) * 7.5)).style(LineStyle::Dotted)],
            ),
            panel(
                "Speed [kt]",
                vec![
                    Series::new("A", curve(&|_| 250.0)),
                    Series::new("B", curve(&|t| 120.0 + t * 0.25)),
                ],
            ),
        ]
    }

    #[test]
    fn nice_ticks_cases() {
        assert_eq!(nice_ticks(0.0, 1.0, 5), vec![0.0, 0.2, 0.4, 0.6, 0.8, 1.0]);
        assert_eq!(nice_ticks(-3.0, 17.0, 5), vec![0.0, 5.0, 10.0, 15.0]);
        assert_eq!(nice_ticks(17.0, -3.0, 5), vec![0.0, 5.0, 10.0, 15.0]);
        let big = nice_ticks(0.0, 1e6, 5);
        assert_eq!(big, vec![0.0, 2e5, 4e5, 6e5, 8e5, 1e6]);
        assert_eq!(tick_labels(&big), ["0", "2e5", "4e5", "6e5", "8e5", "1e6"]);
        let eq = nice_ticks(5.0, 5.0, 5);
        assert!(eq.len() >= 2 && eq.contains(&5.0), "{eq:?}");
        assert!(nice_ticks(0.0, 0.0, 5).contains(&0.0));
        assert!(nice_ticks(f64::NAN, 1.0, 5).is_empty());
        assert!(nice_ticks(0.0, f64::INFINITY, 5).is_empty());
        assert!(nice_ticks(-f64::MAX, f64::MAX, 5).is_empty());
        assert!(!nice_ticks(0.0, 1.0, 0).is_empty());
    }

    #[test]
    fn tick_labels_have_no_float_noise() {
        let t = nice_ticks(0.1, 0.7, 6);
        assert_eq!(
            tick_labels(&t),
            ["0.1", "0.2", "0.3", "0.4", "0.5", "0.6", "0.7"]
        );
        assert_eq!(
            tick_labels(&[-5.0, -2.5, 0.0, 2.5]),
            ["-5", "-2.5", "0", "2.5"]
        );
        assert_eq!(tick_labels(&[0.0, 0.25, 0.5]), ["0", "0.25", "0.5"]);
        let noisy = [-0.0, 0.1, 0.2, 0.1 + 0.2, 0.7 * 3.0 / 3.0];
        assert_eq!(tick_labels(&noisy), ["0", "0.1", "0.2", "0.3", "0.7"]);
        assert_eq!(tick_labels(&[0.0, 1000.0, 2000.0]), ["0", "1000", "2000"]);
        assert_eq!(tick_labels(&[0.0, 2.5e5]), ["0", "2.5e5"]);
        assert_eq!(tick_labels(&[1e-4, 2e-4]), ["1e-4", "2e-4"]);
    }

    #[test]
    fn output_is_well_formed_and_escaped() {
        assert!(check_well_formed("<svg xmlns=\"http://www.w3.org/2000/svg\"><g></svg>").is_err());
        assert!(check_well_formed("<svg xmlns=\"http://www.w3.org/2000/svg\" a=b></svg>").is_err());
        let mut c = sample_top_view();
        c.series[0].label = "x<y & \"q\" 'z'>".into();
        let svg = c.to_svg();
        check_well_formed(&svg).unwrap();
        assert!(svg.contains("x&lt;y &amp; &quot;q&quot; &apos;z&apos;&gt;"));
        assert!(svg.contains("Top view &lt;A &amp; B&gt;"));
        assert!(!svg.contains("<A"));
    }

    #[test]
    fn non_finite_points_break_the_line() {
        let mut c = Chart::new("t", "x", "y");
        let pts = vec![
            (0.0, 0.0),
            (1.0, 1.0),
            (f64::NAN, 2.0),
            (2.0, f64::INFINITY),
            (3.0, 1.0),
            (4.0, 0.0),
        ];
        c.series.push(Series::new("s", pts));
        c.markers
            .push(Marker::new(f64::NAN, 1.0, "bad", MarkerShape::Cross));
        c.circles.push(Circle::new(0.0, 0.0, f64::NAN, "bad"));
        let svg = c.to_svg();
        check_well_formed(&svg).unwrap();
        assert!(!svg.to_lowercase().contains("nan") && !svg.contains("inf"));
        let d = svg
            .split("<path d=\"")
            .find(|p| p.contains("#0072B2"))
            .unwrap();
        assert_eq!(d.split('"').next().unwrap().matches('M').count(), 2, "{d}");
    }

    #[test]
    fn degenerate_charts_render() {
        let empty = Chart::default();
        let svg = empty.to_svg();
        check_well_formed(&svg).unwrap();
        assert!(svg.contains("width=\"800\" height=\"600\""));
        for pts in [
            vec![(3.0, 7.0)],
            vec![(0.0, 0.0); 3],
            (0..10).map(|i| (i as f64, 250.0)).collect(),
        ] {
            let mut c = Chart::new("", "", "");
            c.width_px = -5.0;
            c.height_px = f64::NAN;
            c.series.push(Series::new("", pts));
            let svg = c.to_svg();
            check_well_formed(&svg).unwrap();
            assert!(svg.matches("<text").count() >= 4, "axis labels missing");
        }
    }

    #[test]
    fn auto_colours_skip_explicit_ones() {
        let mut c = Chart::new("", "", "");
        c.series = vec![Series::new("a", vec![]).colour(0), Series::new("b", vec![])];
        c.series
            .push(Series::new("c", vec![]).colour(PALETTE.len() + 2));
        assert_eq!(series_colours(&c), [PALETTE[0], PALETTE[1], PALETTE[2]]);
        c.series[2].colour = Some(1);
        assert_eq!(series_colours(&c), [PALETTE[0], PALETTE[2], PALETTE[1]]);
    }

    #[test]
    fn equal_aspect_gives_equal_scale() {
        let mut c = sample_top_view();
        c.width_px = 900.0;
        c.height_px = 400.0;
        let (sx, sy) = plot_scale(&c);
        assert!((sx - sy).abs() < 1e-9 * sx, "{sx} vs {sy}");
        c.equal_aspect = false;
        let (sx, sy) = plot_scale(&c);
        assert!(
            (sx - sy).abs() > 0.01 * sx,
            "non-equal chart should differ: {sx} vs {sy}"
        );
    }

    #[test]
    fn stacked_and_grid_have_one_root_and_all_panels() {
        let panels = sample_time_panels();
        let s = stacked("Manoeuvre", &panels, 800.0, 200.0);
        check_well_formed(&s).unwrap();
        assert_eq!(s.matches("<svg").count(), 1);
        assert_eq!(s.matches("<g id=\"panel-").count(), 4);
        assert!(s.contains("height=\"832\""));
        let g = grid("Grid", &panels, 2, 500.0, 250.0);
        check_well_formed(&g).unwrap();
        assert_eq!(g.matches("<g id=\"panel-").count(), 4);
        assert!(g.contains("width=\"1000\" height=\"532\""));
        check_well_formed(&grid("", &[], 0, 0.0, 0.0)).unwrap();
        check_well_formed(&grid("", &panels[..3], 9, 300.0, 200.0)).unwrap();
    }

    #[test]
    fn long_series_is_fast_and_thinned() {
        let pts: Vec<(f64, f64)> = (0..100_000)
            .map(|i| (i as f64 * 0.01, (i as f64 * 0.001).sin()))
            .collect();
        let mut c = Chart::new("long", "t", "y");
        c.series.push(Series::new("sin", pts));
        let start = std::time::Instant::now();
        let svg = c.to_svg();
        assert!(
            start.elapsed().as_millis() < 500,
            "took {:?}",
            start.elapsed()
        );
        assert!(svg.len() < 400_000, "not thinned: {} bytes", svg.len());
        check_well_formed(&svg).unwrap();
    }
}

//! Drawing a chart: margins, axes, the data, annotations and the legend.

use std::fmt::Write;

use crate::chart::{Chart, LineStyle, MarkerShape, Segment, Series, DEFAULT_H, DEFAULT_W};
use crate::svg::*;
use crate::ticks::*;

/// Okabe-Ito colour-blind-friendly palette (plus grey), in the order used for series.
pub(crate) const PALETTE: [&str; 9] = [
    "#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000", "#999999",
    "#F0E442",
];
pub(crate) const LEGEND_CHARS: usize = 30;
/// Longest note shown beside a plot, characters.
pub(crate) const NOTE_CHARS: usize = 44;
pub(crate) const MIN_PX: f64 = 120.0;

impl Chart {
    /// Renders the chart as a standalone SVG 1.1 document.
    pub fn to_svg(&self) -> String {
        let (w, h) = chart_size(self);
        let (mut out, m) = (svg_open(w, h), margins(self, w, h, true));
        render_panel(&mut out, self, (0.0, 0.0, w, h), &m, 0);
        out + "</svg>\n"
    }
}

/// Pixels per data unit `(x, y)` of a standalone chart's plot area.
#[cfg_attr(not(test), allow(dead_code))] // for tests and crate-internal callers
pub(crate) fn plot_scale(chart: &Chart) -> (f64, f64) {
    let (w, h) = chart_size(chart);
    let ax = axes(chart, (0.0, 0.0, w, h), &margins(chart, w, h, true));
    (ax.w / (ax.x1 - ax.x0), ax.h / (ax.y1 - ax.y0))
}

pub(crate) fn chart_size(c: &Chart) -> (f64, f64) {
    (
        size_or(c.width_px, DEFAULT_W),
        size_or(c.height_px, DEFAULT_H),
    )
}

pub(crate) fn size_or(v: f64, default: f64) -> f64 {
    let ok = v.is_finite() && v > 0.0;
    if ok {
        v.clamp(MIN_PX, 100_000.0)
    } else {
        default
    }
}

/// Data values beyond ±1e100 are treated like NaN: they would overflow the layout maths.
pub(crate) fn usable(v: f64) -> bool {
    v.is_finite() && v.abs() <= 1e100
}

/// Panel margins around the plot area, in pixels, and whether to draw the x label.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Margins {
    pub(crate) left: f64,
    pub(crate) right: f64,
    pub(crate) top: f64,
    pub(crate) bottom: f64,
    pub(crate) show_x: bool,
}

/// Linear mapping from data limits to a plot rectangle, with the tick steps.
pub(crate) struct Axes {
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
    pub(crate) steps: (Option<f64>, Option<f64>),
    pub(crate) left: f64,
    pub(crate) top: f64,
    pub(crate) w: f64,
    pub(crate) h: f64,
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

pub(crate) fn x_target(w: f64) -> usize {
    ((w / 65.0) as usize).clamp(2, 12)
}

pub(crate) fn y_target(h: f64) -> usize {
    ((h / 32.0) as usize).clamp(3, 10)
}

/// Legend entries: labelled series (colour, style) then labelled circles (colour, None).
pub(crate) fn legend_entries(chart: &Chart) -> Vec<(&'static str, Option<LineStyle>, String)> {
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
pub(crate) fn series_colours(chart: &Chart) -> Vec<&'static str> {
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

pub(crate) fn circle_colour(chart: &Chart, i: usize) -> &'static str {
    PALETTE[(chart.series.len() + i) % PALETTE.len()]
}

pub(crate) fn margins(chart: &Chart, w: f64, h: f64, show_x: bool) -> Margins {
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
    let notes = chart
        .notes
        .iter()
        .map(|n| n.chars().count().min(NOTE_CHARS));
    let chars = legend_entries(chart)
        .iter()
        .map(|e| e.2.chars().count())
        .chain(notes)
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
pub(crate) fn data_bounds(chart: &Chart) -> Option<[f64; 4]> {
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
pub(crate) fn snap(lo: f64, hi: f64, target: usize) -> (f64, f64, Option<f64>) {
    match nice_step(hi - lo, target) {
        Some(s) => (
            (lo / s + 1e-9).floor() * s,
            (hi / s - 1e-9).ceil() * s,
            Some(s),
        ),
        None => (lo, hi, None),
    }
}

pub(crate) fn axes(chart: &Chart, (fx, fy, fw, fh): (f64, f64, f64, f64), m: &Margins) -> Axes {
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

pub(crate) fn dash(style: LineStyle) -> &'static str {
    match style {
        LineStyle::Solid => "",
        LineStyle::Dashed => " stroke-dasharray=\"7,4\"",
        LineStyle::Dotted => " stroke-dasharray=\"0.5,4\"",
    }
}

/// Path data for a polyline; breaks at unusable points, drops sub-half-pixel steps.
pub(crate) fn path_data(points: &[(f64, f64)], ax: &Axes) -> String {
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

pub(crate) fn marker_svg(out: &mut String, shape: MarkerShape, x: f64, y: f64) {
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

/// A pixel box `(x, y, w, h)`.
pub(crate) type Rect = (f64, f64, f64, f64);

fn overlaps(a: &Rect, b: &Rect) -> bool {
    a.0 < b.0 + b.2 && b.0 < a.0 + a.2 && a.1 < b.1 + b.3 && b.1 < a.1 + a.3
}

/// A small label on a translucent white box, offset by `(ox, oy)` pixels from the
/// point `(x, y)` and kept inside the plot area; left out when its box would overlap one of
/// `placed` (the boxes drawn before it), to which it is added otherwise.
pub(crate) fn annotation(
    out: &mut String,
    ax: &Axes,
    (x, y): (f64, f64),
    (ox, oy): (f64, f64),
    s: &str,
    placed: &mut Vec<Rect>,
) {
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
    let b = (bx - 2.0, base - 11.0, tw + 4.0, 14.0);
    if placed.iter().any(|p| overlaps(p, &b)) {
        return;
    }
    placed.push(b);
    let style = "fill=\"white\" fill-opacity=\"0.6\"";
    rect(out, b, style);
    text(out, (bx, base), NOTE, &s);
}

pub(crate) fn segment_ok(s: &Segment) -> bool {
    [s.from.0, s.from.1, s.to.0, s.to.1]
        .iter()
        .all(|&v| usable(v))
}

/// Label anchor and offset for a pixel segment: a long one is labelled 8 px off its
/// midpoint along the normal (upper side); a short one at its upper end, diagonally.
pub(crate) fn segment_label_at(a: (f64, f64), z: (f64, f64)) -> ((f64, f64), (f64, f64)) {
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

pub(crate) fn render_panel(
    out: &mut String,
    c: &Chart,
    frame: (f64, f64, f64, f64),
    m: &Margins,
    id: usize,
) {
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
    let mut placed = Vec::new();
    for s in c.segments.iter().filter(|s| segment_ok(s)) {
        let (a, z) = (
            (ax.sx(s.from.0), ax.sy(s.from.1)),
            (ax.sx(s.to.0), ax.sy(s.to.1)),
        );
        let (at, offset) = segment_label_at(a, z);
        annotation(out, &ax, at, offset, &s.label, &mut placed);
    }
    for mk in c.markers.iter().filter(|m| usable(m.x) && usable(m.y)) {
        let at = (ax.sx(mk.x), ax.sy(mk.y));
        annotation(out, &ax, at, (7.0, -7.0), &mk.label, &mut placed);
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
    let below = legend(out, c, (r + 12.0, t, m.right - 22.0));
    notes(out, c, (r + 12.0, below, b));
}

/// The chart's notes, one a line from `y` down to `bottom` at `x`; when they do not all fit,
/// the last line says how many were left out.
pub(crate) fn notes(out: &mut String, c: &Chart, (x, y, bottom): (f64, f64, f64)) {
    let fit = ((bottom - y) / 14.0).floor().max(0.0) as usize;
    let n = c.notes.len();
    let shown = if n > fit { fit.saturating_sub(1) } else { n };
    for (k, note) in c.notes.iter().take(shown).enumerate() {
        let ty = y + 12.0 + k as f64 * 14.0;
        text(out, (x, ty), NOTE, &truncate(note, NOTE_CHARS));
    }
    if shown < n && fit > 0 {
        let ty = y + 12.0 + shown as f64 * 14.0;
        text(out, (x, ty), NOTE, &format!("... {} more", n - shown));
    }
}

/// Circles, series and segments, in data coordinates (drawn inside the clip path).
pub(crate) fn render_data(out: &mut String, c: &Chart, ax: &Axes) {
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

/// The legend box at `(x, y)` with width `w`, right of the plot area; returns the y of its
/// bottom edge (`y` when there is no legend).
pub(crate) fn legend(out: &mut String, c: &Chart, (x, y, w): (f64, f64, f64)) -> f64 {
    let entries = legend_entries(c);
    if entries.is_empty() {
        return y;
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
    y + entries.len() as f64 * 18.0 + 8.0 + 6.0
}

//! Dependency-free SVG plots: top views of aircraft paths and time histories.
//!
//! A [`Chart`] holds line [`Series`], point [`Marker`]s, translucent [`Circle`]s
//! (e.g. protection zones) and annotated [`Segment`]s (e.g. closest approach).
//! [`Chart::to_svg`] renders one chart; [`stacked`] and [`grid`] combine several
//! charts into one SVG document. Values that are not finite (or beyond ±1e100)
//! are skipped and break the line; rendering never panics.
#![deny(missing_docs)]
#![forbid(unsafe_code)]

mod chart;
mod render;
mod svg;
mod ticks;

use std::fmt::Write;

pub use chart::{Chart, Circle, LineStyle, Marker, MarkerShape, Segment, Series};
use chart::{DEFAULT_H, DEFAULT_W};
use render::{margins, render_panel, size_or, Margins};
use svg::{svg_open, text, SUPTITLE};
pub use ticks::nice_ticks;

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::*;
    use crate::ticks::*;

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

    /// The label boxes (translucent white rects) of an SVG, `(x, y, w, h)`.
    fn label_boxes(svg: &str) -> Vec<[f64; 4]> {
        svg.lines()
            .filter(|l| l.starts_with("<rect") && l.contains("fill-opacity=\"0.6\""))
            .map(|l| {
                let num = |k: &str| -> f64 {
                    let at = l.find(&format!(" {k}=\"")).unwrap() + k.len() + 3;
                    l[at..].split('"').next().unwrap().parse().unwrap()
                };
                [num("x"), num("y"), num("width"), num("height")]
            })
            .collect()
    }

    #[test]
    fn marker_labels_never_overlap() {
        // 300 labelled markers along a short track, as a whole day of advisories would be.
        let mut c = Chart::new("pile", "x", "y");
        c.series
            .push(Series::new("", vec![(0.0, 0.0), (1000.0, 1000.0)]));
        for k in 0..300 {
            let x = (k % 17) as f64 * 3.0;
            c.markers.push(Marker::new(
                x,
                x,
                format!("{} right", k + 1),
                MarkerShape::Triangle,
            ));
        }
        let svg = c.to_svg();
        check_well_formed(&svg).unwrap();
        let boxes = label_boxes(&svg);
        assert!(!boxes.is_empty() && boxes.len() < 300, "{}", boxes.len());
        for (i, a) in boxes.iter().enumerate() {
            for b in &boxes[i + 1..] {
                let apart = a[0] + a[2] <= b[0]
                    || b[0] + b[2] <= a[0]
                    || a[1] + a[3] <= b[1]
                    || b[1] + b[3] <= a[1];
                assert!(apart, "{a:?} overlaps {b:?}");
            }
        }
        // Every marker is still drawn.
        assert_eq!(svg.matches("<polygon").count(), 300);
    }

    #[test]
    fn notes_are_listed_beside_the_plot_and_cut_with_a_count() {
        let mut c = Chart::new("notes", "x", "y");
        c.series
            .push(Series::new("a", vec![(0.0, 0.0), (1.0, 1.0)]));
        c.notes = (1..=100).map(|k| format!("{k}: note number {k}")).collect();
        c.height_px = 400.0;
        let svg = c.to_svg();
        check_well_formed(&svg).unwrap();
        assert!(svg.contains(">1: note number 1<"));
        assert!(!svg.contains(">100: note number 100<"));
        let shown = (1..=100)
            .filter(|k| svg.contains(&format!(">{k}: note number {k}<")))
            .count();
        assert!(shown > 10, "{shown}");
        assert!(svg.contains(&format!("... {} more", 100 - shown)), "{svg}");
        // Beside the plot, in the right half of the 800 px chart.
        let x: f64 = svg
            .split(">1: note number 1<")
            .next()
            .and_then(|h| h.rsplit("<text x=\"").next())
            .and_then(|t| t.split('"').next())
            .unwrap()
            .parse()
            .unwrap();
        assert!(x > 400.0, "{x}");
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

//! What a chart holds: line series, markers, circles, segments, titles and size.

/// Default chart width, px.
pub(crate) const DEFAULT_W: f64 = 800.0;
/// Default chart height, px.
pub(crate) const DEFAULT_H: f64 = 600.0;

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

/// A labelled point symbol in data coordinates. A label that would overlap a label drawn
/// before it is left out (the symbol is still drawn), so that labels never pile up.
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
    /// Numbered notes listed beside the plot, under the legend (e.g. what each numbered marker
    /// is): the place for long labels, which never pile up there. Those that do not fit the
    /// panel's height are cut off with a count of how many were left out.
    pub notes: Vec<String>,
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
}

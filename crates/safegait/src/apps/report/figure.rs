//! A small declarative figure layer over `plotters` that renders to an SVG string.
//!
//! Every plot of the project is a [`Figure`]: a title, an optional subtitle, a shared legend
//! strip under the title (so a legend never covers data), and rows of [`Panel`]s. A panel
//! is one x-y chart with a title, axis labels (with units) and a list of [`Item`]s: lines,
//! shaded bands, step-wise bound lines, markers, polygons (rectangles, hulls, ellipses),
//! vertical/horizontal reference lines, shaded x-intervals (phases) and text notes.
//!
//! ```no_run
//! use safegait::apps::report::figure::{Figure, Panel};
//! use safegait::apps::report::style;
//! # fn main() -> Result<(), safegait::Error> {
//! let mut p = Panel::new("CoM x", "t (s)", "c_x (m)");
//! p.line("plan", vec![(0.0, 0.0), (1.0, 0.2)], style::main_line(style::COM));
//! p.band("reference ±2σ", vec![(0.0, -0.1, 0.1), (1.0, 0.1, 0.3)], style::reference_band());
//! let mut fig = Figure::new("Example", 900, 500);
//! fig.row(1.0, vec![p]);
//! let svg: String = fig.render()?;
//! # Ok(()) }
//! ```
//!
//! Properties the renderer guarantees:
//! * **Deterministic**: the same figure gives the same bytes (no maps with random order,
//!   no clocks).
//! * **Non-finite values are skipped**: a NaN or infinite sample breaks a line or band into
//!   separate runs, is left out of markers and of the axis ranges; a polygon with a
//!   non-finite vertex is not drawn. A panel without any finite data gets the range [0, 1].
//! * **Axis ranges cover the data** (lines, bands, markers, polygons, reference lines and
//!   spans) plus padding; nothing is clipped. [`Panel::include_x`] / [`Panel::include_y`]
//!   widen a range; [`Panel::equal_aspect`] makes one metre the same length on both axes.
//! * **Drawing errors** come back as [`Error::Input`] naming the figure.
//!
//! Items are drawn in layers regardless of the order they were added — spans, bands,
//! polygons, reference lines, lines, markers, notes — and in insertion order within a
//! layer. The legend lists every labelled item once per distinct label (first occurrence
//! wins), in insertion order over the rows and panels; an empty label means "no entry".

use plotters::coord::Shift;
use plotters::coord::ranged1d::Ranged;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::style::{self, font};
use crate::error::Error;
use crate::model::InputError;

/// Dash pattern of a stroke.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dash {
    /// Continuous.
    Solid,
    /// Dashes of 7 px with 5 px gaps.
    Dashed,
    /// Dots (2 px dashes, 4 px gaps).
    Dotted,
}

/// How a line or outline is stroked.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stroke {
    /// Colour with opacity.
    pub color: RGBAColor,
    /// Width in pixels.
    pub width: u32,
    /// Dash pattern.
    pub dash: Dash,
}

impl Stroke {
    /// A stroke.
    pub fn new(color: RGBAColor, width: u32, dash: Dash) -> Self {
        Stroke { color, width, dash }
    }

    /// The same stroke with another dash pattern.
    pub fn with_dash(mut self, dash: Dash) -> Self {
        self.dash = dash;
        self
    }

    fn shape(&self) -> ShapeStyle {
        ShapeStyle {
            color: self.color,
            filled: false,
            stroke_width: self.width,
        }
    }
}

/// Marker shapes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shape {
    /// Circle of radius `size`.
    Circle,
    /// Axis-aligned square of half-width `size`.
    Square,
    /// Upward triangle.
    Triangle,
    /// Diagonal cross.
    Cross,
}

/// A point marker.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Marker {
    /// Shape.
    pub shape: Shape,
    /// Size in pixels (radius / half-width).
    pub size: u32,
    /// Colour.
    pub color: RGBAColor,
    /// Filled, or outlined with a 2 px stroke.
    pub filled: bool,
}

impl Marker {
    /// A marker.
    pub fn new(shape: Shape, size: u32, color: RGBAColor, filled: bool) -> Self {
        Marker {
            shape,
            size,
            color,
            filled,
        }
    }

    fn shape_style(&self) -> ShapeStyle {
        ShapeStyle {
            color: self.color,
            filled: self.filled,
            stroke_width: 2,
        }
    }
}

/// A coordinate of a note: in data units, or as a fraction of the panel's axis range
/// (0 = lower end, 1 = upper end), e.g. to write at the top of a panel whatever its range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Coord {
    /// Data units.
    Data(f64),
    /// Fraction of the axis range.
    Frac(f64),
}

/// Horizontal alignment of a note relative to its anchor point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HAlign {
    /// Text starts at the point.
    Left,
    /// Text is centred on the point.
    Center,
    /// Text ends at the point.
    Right,
}

/// Vertical alignment of a note relative to its anchor point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VAlign {
    /// Text hangs below the point.
    Top,
    /// Text is centred on the point.
    Center,
    /// Text sits above the point.
    Bottom,
}

/// A text annotation inside a panel.
#[derive(Debug, Clone, PartialEq)]
pub struct Note {
    /// Anchor x.
    pub x: Coord,
    /// Anchor y.
    pub y: Coord,
    /// Text (plain, UTF-8).
    pub text: String,
    /// Colour.
    pub color: RGBAColor,
    /// Font size (plotters units, see [`style::font`]).
    pub size: f64,
    /// Horizontal alignment.
    pub h: HAlign,
    /// Vertical alignment.
    pub v: VAlign,
}

/// One thing drawn in a panel. `label` is the legend text; empty for no legend entry.
#[derive(Debug, Clone, PartialEq)]
pub enum Item {
    /// A polyline through `points` (broken at non-finite points).
    Line {
        /// Legend text.
        label: String,
        /// `(x, y)` points in drawing order.
        points: Vec<(f64, f64)>,
        /// Stroke.
        stroke: Stroke,
    },
    /// The area between a lower and an upper curve, `(x, lower, upper)`.
    Band {
        /// Legend text.
        label: String,
        /// `(x, lower, upper)` in increasing x.
        points: Vec<(f64, f64, f64)>,
        /// Fill colour (use a low opacity).
        fill: RGBAColor,
    },
    /// Markers at points.
    Markers {
        /// Legend text.
        label: String,
        /// Positions.
        points: Vec<(f64, f64)>,
        /// Marker.
        marker: Marker,
    },
    /// A closed polygon, filled and/or outlined.
    Polygon {
        /// Legend text.
        label: String,
        /// Vertices in order (not repeated at the end).
        vertices: Vec<(f64, f64)>,
        /// Fill, if any.
        fill: Option<RGBAColor>,
        /// Outline, if any.
        stroke: Option<Stroke>,
    },
    /// A vertical line over the whole y range.
    VLine {
        /// Legend text.
        label: String,
        /// Position.
        x: f64,
        /// Stroke.
        stroke: Stroke,
    },
    /// A horizontal line over the whole x range.
    HLine {
        /// Legend text.
        label: String,
        /// Position.
        y: f64,
        /// Stroke.
        stroke: Stroke,
    },
    /// A shaded x-interval over the whole y range (e.g. a gait phase).
    XSpan {
        /// Legend text.
        label: String,
        /// Start.
        x0: f64,
        /// End.
        x1: f64,
        /// Fill.
        fill: RGBAColor,
    },
    /// A text note.
    Note(Note),
}

impl Item {
    fn layer(&self) -> u8 {
        match self {
            Item::XSpan { .. } => 0,
            Item::Band { .. } => 1,
            Item::Polygon { .. } => 2,
            Item::VLine { .. } | Item::HLine { .. } => 3,
            Item::Line { .. } => 4,
            Item::Markers { .. } => 5,
            Item::Note(_) => 6,
        }
    }

    fn legend(&self) -> Option<(&str, Glyph)> {
        let (label, glyph) = match self {
            Item::Line { label, stroke, .. } | Item::HLine { label, stroke, .. } => {
                (label, Glyph::Line(*stroke))
            }
            Item::VLine { label, stroke, .. } => (label, Glyph::VLine(*stroke)),
            Item::Band { label, fill, .. } | Item::XSpan { label, fill, .. } => {
                (label, Glyph::Fill(Some(*fill), None))
            }
            Item::Polygon {
                label,
                fill,
                stroke,
                ..
            } => (label, Glyph::Fill(*fill, *stroke)),
            Item::Markers { label, marker, .. } => (label, Glyph::Marker(*marker)),
            Item::Note(_) => return None,
        };
        (!label.is_empty()).then_some((label.as_str(), glyph))
    }
}

/// How a legend entry is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Glyph {
    Line(Stroke),
    VLine(Stroke),
    Fill(Option<RGBAColor>, Option<Stroke>),
    Marker(Marker),
}

/// The extent of some values; non-finite values are ignored.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Extent {
    lo: f64,
    hi: f64,
}

impl Extent {
    const EMPTY: Extent = Extent {
        lo: f64::INFINITY,
        hi: f64::NEG_INFINITY,
    };

    fn add(&mut self, v: f64) {
        if v.is_finite() {
            self.lo = self.lo.min(v);
            self.hi = self.hi.max(v);
        }
    }

    fn is_empty(&self) -> bool {
        self.lo > self.hi
    }

    /// Padded range; degenerate extents are widened so that the axis has some length.
    fn padded(self, below: f64, above: f64) -> (f64, f64) {
        if self.is_empty() {
            return (0.0, 1.0);
        }
        let span = self.hi - self.lo;
        if span <= 1e-12 * self.lo.abs().max(self.hi.abs()).max(1.0) {
            let half = (0.05 * self.lo.abs()).max(1e-3);
            return (self.lo - half, self.hi + half);
        }
        // A hair of extra room so that a tick exactly at an end (t = 2T) is still drawn.
        let eps = 1e-9 * span;
        (self.lo - below * span - eps, self.hi + above * span + eps)
    }
}

/// One x-y chart.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// Title over the chart.
    pub title: String,
    /// x-axis description with unit, e.g. `t (s)`.
    pub x_label: String,
    /// y-axis description with unit, e.g. `c_x (m)`.
    pub y_label: String,
    /// What is drawn.
    pub items: Vec<Item>,
    /// Padding of the x range as fractions of the data span (below, above).
    pub x_pad: (f64, f64),
    /// Padding of the y range as fractions of the data span (below, above).
    pub y_pad: (f64, f64),
    /// Values the x range must include.
    pub x_include: Vec<f64>,
    /// Values the y range must include.
    pub y_include: Vec<f64>,
    /// Same scale (pixels per unit) on both axes; ranges are widened to fit.
    pub equal_aspect: bool,
    /// Number of tick labels to aim for on each axis.
    pub ticks: (usize, usize),
}

impl Panel {
    /// An empty panel. Defaults: no x padding (time axes end at the data), 6 % y padding.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        Panel {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            items: Vec::new(),
            x_pad: (0.0, 0.0),
            y_pad: (0.06, 0.06),
            x_include: Vec::new(),
            y_include: Vec::new(),
            equal_aspect: false,
            ticks: (8, 6),
        }
    }

    /// Add any item.
    pub fn push(&mut self, item: Item) -> &mut Self {
        self.items.push(item);
        self
    }

    /// A line through `points`.
    pub fn line(&mut self, label: &str, points: Vec<(f64, f64)>, stroke: Stroke) -> &mut Self {
        self.push(Item::Line {
            label: label.into(),
            points,
            stroke,
        })
    }

    /// A step-wise line made of `segments` (e.g. a bound that is continuous within each
    /// phase and jumps between phases): consecutive segments are joined by a vertical jump
    /// at the first x of the later segment. Drawn as one line with one legend entry.
    pub fn step_line(
        &mut self,
        label: &str,
        segments: Vec<Vec<(f64, f64)>>,
        stroke: Stroke,
    ) -> &mut Self {
        self.line(label, stepwise(&segments), stroke)
    }

    /// A shaded band between `lower` and `upper` at each x: `(x, lower, upper)`.
    pub fn band(
        &mut self,
        label: &str,
        points: Vec<(f64, f64, f64)>,
        fill: RGBAColor,
    ) -> &mut Self {
        self.push(Item::Band {
            label: label.into(),
            points,
            fill,
        })
    }

    /// Markers at `points`.
    pub fn markers(&mut self, label: &str, points: Vec<(f64, f64)>, marker: Marker) -> &mut Self {
        self.push(Item::Markers {
            label: label.into(),
            points,
            marker,
        })
    }

    /// A closed polygon.
    pub fn polygon(
        &mut self,
        label: &str,
        vertices: Vec<(f64, f64)>,
        fill: Option<RGBAColor>,
        stroke: Option<Stroke>,
    ) -> &mut Self {
        self.push(Item::Polygon {
            label: label.into(),
            vertices,
            fill,
            stroke,
        })
    }

    /// An axis-aligned rectangle `[x0, x1] x [y0, y1]`.
    pub fn rect(
        &mut self,
        label: &str,
        (x0, x1): (f64, f64),
        (y0, y1): (f64, f64),
        fill: Option<RGBAColor>,
        stroke: Option<Stroke>,
    ) -> &mut Self {
        self.polygon(
            label,
            vec![(x0, y0), (x1, y0), (x1, y1), (x0, y1)],
            fill,
            stroke,
        )
    }

    /// The `k_sigma` ellipse of a 2-D Gaussian with `mean` and covariance `cov` (e.g. a GMM
    /// component's marginal in the (t, c) plane, Fig. 7). Returns false (and draws
    /// nothing) when the covariance is not finite and positive definite.
    pub fn ellipse(
        &mut self,
        label: &str,
        mean: (f64, f64),
        cov: [[f64; 2]; 2],
        k_sigma: f64,
        fill: Option<RGBAColor>,
        stroke: Option<Stroke>,
    ) -> bool {
        match ellipse_points(mean, cov, k_sigma, 72) {
            Some(v) => {
                self.polygon(label, v, fill, stroke);
                true
            }
            None => false,
        }
    }

    /// A vertical line at `x`.
    pub fn vline(&mut self, label: &str, x: f64, stroke: Stroke) -> &mut Self {
        self.push(Item::VLine {
            label: label.into(),
            x,
            stroke,
        })
    }

    /// A horizontal line at `y`.
    pub fn hline(&mut self, label: &str, y: f64, stroke: Stroke) -> &mut Self {
        self.push(Item::HLine {
            label: label.into(),
            y,
            stroke,
        })
    }

    /// A shaded x-interval `[x0, x1]` over the whole height.
    pub fn x_span(&mut self, label: &str, x0: f64, x1: f64, fill: RGBAColor) -> &mut Self {
        self.push(Item::XSpan {
            label: label.into(),
            x0,
            x1,
            fill,
        })
    }

    /// A note in the default note style, anchored at `(x, y)`.
    pub fn note(
        &mut self,
        x: Coord,
        y: Coord,
        text: impl Into<String>,
        h: HAlign,
        v: VAlign,
    ) -> &mut Self {
        self.push(Item::Note(Note {
            x,
            y,
            text: text.into(),
            color: style::opaque(style::TEXT),
            size: font::NOTE,
            h,
            v,
        }))
    }

    /// Gait phases: every interval `(name, start, end, shaded)` gets a dashed boundary line
    /// at its start (except the first) and its name at the top of the panel; `shaded`
    /// intervals (double support) are shaded. A name that would not fit a short first or
    /// last interval is aligned to the panel edge instead of centred. The top y padding is
    /// raised so that the names stay clear of the data.
    pub fn phases(&mut self, intervals: &[(String, f64, f64, bool)]) -> &mut Self {
        let t_min = intervals.iter().map(|i| i.1).fold(f64::INFINITY, f64::min);
        let t_max = intervals
            .iter()
            .map(|i| i.2)
            .fold(f64::NEG_INFINITY, f64::max);
        let total = t_max - t_min;
        let last = intervals.len().saturating_sub(1);
        for (k, (name, t0, t1, shaded)) in intervals.iter().enumerate() {
            if *shaded {
                self.x_span("double support", *t0, *t1, style::double_support_fill());
            }
            if k > 0 {
                self.vline("", *t0, style::phase_boundary());
            }
            let narrow = (t1 - t0) < 0.12 * total;
            let (x, h) = if narrow && k == 0 {
                (*t0 + 0.004 * total, HAlign::Left)
            } else if narrow && k == last {
                (*t1 - 0.004 * total, HAlign::Right)
            } else {
                (0.5 * (t0 + t1), HAlign::Center)
            };
            self.note(
                Coord::Data(x),
                Coord::Frac(0.985),
                name.clone(),
                h,
                VAlign::Top,
            );
        }
        self.y_pad.1 = self.y_pad.1.max(0.16);
        self
    }

    /// Widen the x range to include `v`.
    pub fn include_x(&mut self, v: f64) -> &mut Self {
        self.x_include.push(v);
        self
    }

    /// Widen the y range to include `v`.
    pub fn include_y(&mut self, v: f64) -> &mut Self {
        self.y_include.push(v);
        self
    }

    /// Same scale on both axes (top views).
    pub fn equal_aspect(&mut self) -> &mut Self {
        self.equal_aspect = true;
        self
    }

    /// The data extent (x, y) over every item that has coordinates.
    fn extents(&self) -> (Extent, Extent) {
        let (mut ex, mut ey) = (Extent::EMPTY, Extent::EMPTY);
        let mut add = |x: f64, y: f64| {
            if x.is_finite() && y.is_finite() {
                ex.add(x);
                ey.add(y);
            }
        };
        for item in &self.items {
            match item {
                Item::Line { points, .. } | Item::Markers { points, .. } => {
                    points.iter().for_each(|&(x, y)| add(x, y));
                }
                Item::Band { points, .. } => {
                    for &(x, lo, hi) in points {
                        if lo.is_finite() && hi.is_finite() {
                            add(x, lo);
                            add(x, hi);
                        }
                    }
                }
                Item::Polygon { vertices, .. } => {
                    if all_finite(vertices) {
                        vertices.iter().for_each(|&(x, y)| add(x, y));
                    }
                }
                Item::Note(_) | Item::VLine { .. } | Item::HLine { .. } | Item::XSpan { .. } => {}
            }
        }
        for item in &self.items {
            match item {
                Item::VLine { x, .. } => ex.add(*x),
                Item::XSpan { x0, x1, .. } => {
                    ex.add(*x0);
                    ex.add(*x1);
                }
                Item::HLine { y, .. } => ey.add(*y),
                _ => {}
            }
        }
        self.x_include.iter().for_each(|&v| ex.add(v));
        self.y_include.iter().for_each(|&v| ey.add(v));
        (ex, ey)
    }
}

/// A row of panels sharing the figure's width by `widths` (relative; equal if empty).
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Relative height of the row.
    pub weight: f64,
    /// Relative widths of the panels (equal when empty or of the wrong length).
    pub widths: Vec<f64>,
    /// The panels, left to right.
    pub panels: Vec<Panel>,
}

/// A figure: title, subtitle, shared legend, rows of panels.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// Title (mention the paper figure it mirrors).
    pub title: String,
    /// One line of context under the title (frame, footholds, formulation).
    pub subtitle: String,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Draw the shared legend strip under the title.
    pub legend: bool,
    /// Rows, top to bottom.
    pub rows: Vec<Row>,
}

/// Layout constants (pixels).
const MARGIN: i32 = 10;
const X_LABEL_AREA: i32 = 46;
const Y_LABEL_AREA: i32 = 74;
const LEGEND_ROW: i32 = 26;

impl Figure {
    /// An empty figure with a legend.
    pub fn new(title: impl Into<String>, width: u32, height: u32) -> Self {
        Figure {
            title: title.into(),
            subtitle: String::new(),
            width,
            height,
            legend: true,
            rows: Vec::new(),
        }
    }

    /// Set the subtitle.
    pub fn subtitle(&mut self, s: impl Into<String>) -> &mut Self {
        self.subtitle = s.into();
        self
    }

    /// Append a row of equally wide panels with relative height `weight`.
    pub fn row(&mut self, weight: f64, panels: Vec<Panel>) -> &mut Self {
        self.rows.push(Row {
            weight,
            widths: Vec::new(),
            panels,
        });
        self
    }

    /// Append a row of panels with relative widths.
    pub fn row_with_widths(
        &mut self,
        weight: f64,
        widths: Vec<f64>,
        panels: Vec<Panel>,
    ) -> &mut Self {
        self.rows.push(Row {
            weight,
            widths,
            panels,
        });
        self
    }

    /// The distinct legend entries, in order.
    fn legend_entries(&self) -> Vec<(&str, Glyph)> {
        let mut out: Vec<(&str, Glyph)> = Vec::new();
        for row in &self.rows {
            for panel in &row.panels {
                for item in &panel.items {
                    if let Some((label, glyph)) = item.legend()
                        && !out.iter().any(|(l, _)| *l == label)
                    {
                        out.push((label, glyph));
                    }
                }
            }
        }
        out
    }

    /// Render to SVG text.
    pub fn render(&self) -> Result<String, Error> {
        let fail = |e: &dyn std::fmt::Display| {
            Error::Input(InputError::new(format!(
                "drawing plot '{}' failed: {e}",
                self.title
            )))
        };
        if self.width < 200 || self.height < 150 {
            return Err(fail(&format!(
                "figure size {}x{} px is too small (at least 200x150)",
                self.width, self.height
            )));
        }
        let mut svg = String::new();
        {
            let root =
                SVGBackend::with_string(&mut svg, (self.width, self.height)).into_drawing_area();
            root.fill(&WHITE).map_err(|e| fail(&e))?;
            self.draw(&root).map_err(|e| fail(&e))?;
            root.present().map_err(|e| fail(&e))?;
        }
        Ok(svg)
    }

    fn draw(&self, root: &DrawingArea<SVGBackend<'_>, Shift>) -> Result<(), DrawError> {
        let w = self.width as i32;
        let mut y = 8;
        if !self.title.is_empty() {
            root.draw(&Text::new(
                self.title.clone(),
                (w / 2, y),
                text_style(font::TITLE, style::TEXT, true).pos(Pos::new(HPos::Center, VPos::Top)),
            ))?;
            y += px(font::TITLE) + 10;
        }
        if !self.subtitle.is_empty() {
            root.draw(&Text::new(
                self.subtitle.clone(),
                (w / 2, y),
                text_style(font::SUBTITLE, RGBColor(90, 90, 90), false)
                    .pos(Pos::new(HPos::Center, VPos::Top)),
            ))?;
            y += px(font::SUBTITLE) + 10;
        }
        if self.legend {
            let entries = self.legend_entries();
            if !entries.is_empty() {
                y += draw_legend(root, &entries, y, w)?;
            }
        }
        let (_, body) = root.split_vertically(y.min(self.height as i32 - 50).max(0));
        let weights: Vec<f64> = self.rows.iter().map(|r| r.weight).collect();
        let row_areas = split_weighted(&body, &weights, true);
        for (row, area) in self.rows.iter().zip(row_areas) {
            let widths = if row.widths.len() == row.panels.len() {
                row.widths.clone()
            } else {
                vec![1.0; row.panels.len()]
            };
            for (panel, cell) in row.panels.iter().zip(split_weighted(&area, &widths, false)) {
                draw_panel(&cell, panel)?;
            }
        }
        Ok(())
    }
}

type DrawError = DrawingAreaErrorKind<std::io::Error>;

/// Pixel height of a font size (plotters units -> SVG px).
fn px(size: f64) -> i32 {
    (size / 1.24).round() as i32
}

/// Estimated width in pixels of `text` at `size` (DejaVu Sans averages ~0.58 em).
fn text_width(text: &str, size: f64) -> i32 {
    (text.chars().count() as f64 * 0.58 * size / 1.24).ceil() as i32
}

fn text_style(size: f64, color: RGBColor, bold: bool) -> TextStyle<'static> {
    let f = if bold {
        (style::FONT, size, FontStyle::Bold).into_font()
    } else {
        (style::FONT, size).into_font()
    };
    f.color(&color)
}

/// Split `area` into parts proportional to `weights` (vertically: rows; else columns).
fn split_weighted<'a>(
    area: &DrawingArea<SVGBackend<'a>, Shift>,
    weights: &[f64],
    vertical: bool,
) -> Vec<DrawingArea<SVGBackend<'a>, Shift>> {
    let (w, h) = area.dim_in_pixel();
    let total_px = if vertical { h } else { w } as f64;
    let clean: Vec<f64> = weights
        .iter()
        .map(|&v| if v.is_finite() && v > 0.0 { v } else { 1.0 })
        .collect();
    let sum: f64 = clean.iter().sum();
    let mut out = Vec::with_capacity(clean.len());
    let mut rest = area.clone();
    let mut acc = 0.0;
    for (k, v) in clean.iter().enumerate() {
        if k + 1 == clean.len() {
            out.push(rest.clone());
            break;
        }
        let start = (acc / sum * total_px).round();
        acc += v;
        let end = (acc / sum * total_px).round();
        let size = (end - start) as i32;
        let (a, b) = if vertical {
            rest.split_vertically(size)
        } else {
            rest.split_horizontally(size)
        };
        out.push(a);
        rest = b;
    }
    out
}

/// Draw the legend strip at `top`; returns its height.
fn draw_legend(
    root: &DrawingArea<SVGBackend<'_>, Shift>,
    entries: &[(&str, Glyph)],
    top: i32,
    width: i32,
) -> Result<i32, DrawError> {
    const GLYPH: i32 = 30;
    const GAP: i32 = 8;
    const SEP: i32 = 26;
    let widths: Vec<i32> = entries
        .iter()
        .map(|(l, _)| GLYPH + GAP + text_width(l, font::LEGEND))
        .collect();
    // Greedy line breaking.
    let avail = width - 2 * MARGIN - 20;
    let mut lines: Vec<Vec<usize>> = vec![Vec::new()];
    let mut used = 0;
    for (k, &ew) in widths.iter().enumerate() {
        let need = if used == 0 { ew } else { used + SEP + ew };
        if need > avail && used > 0 {
            lines.push(vec![k]);
            used = ew;
        } else {
            if let Some(l) = lines.last_mut() {
                l.push(k);
            }
            used = need;
        }
    }
    let height = lines.len() as i32 * LEGEND_ROW + 12;
    // A light frame around the strip.
    let total: i32 = lines
        .iter()
        .map(|l| l.iter().map(|&k| widths[k]).sum::<i32>() + SEP * (l.len() as i32 - 1).max(0))
        .max()
        .unwrap_or(0);
    let x0 = (width - total) / 2 - 12;
    root.draw(&Rectangle::new(
        [(x0, top), (x0 + total + 24, top + height - 4)],
        ShapeStyle {
            color: style::alpha(style::GRID, 1.0),
            filled: false,
            stroke_width: 1,
        },
    ))?;
    for (li, line) in lines.iter().enumerate() {
        let lw: i32 =
            line.iter().map(|&k| widths[k]).sum::<i32>() + SEP * (line.len() as i32 - 1).max(0);
        let mut x = (width - lw) / 2;
        let cy = top + 4 + li as i32 * LEGEND_ROW + LEGEND_ROW / 2;
        for &k in line {
            let (label, glyph) = entries[k];
            draw_glyph(root, glyph, (x, cy), GLYPH)?;
            root.draw(&Text::new(
                label.to_string(),
                (x + GLYPH + GAP, cy),
                text_style(font::LEGEND, style::TEXT, false)
                    .pos(Pos::new(HPos::Left, VPos::Center)),
            ))?;
            x += widths[k] + SEP;
        }
    }
    Ok(height + 6)
}

fn draw_glyph(
    root: &DrawingArea<SVGBackend<'_>, Shift>,
    glyph: Glyph,
    (x, cy): (i32, i32),
    w: i32,
) -> Result<(), DrawError> {
    match glyph {
        Glyph::Line(s) => draw_pixel_path(root, vec![(x, cy), (x + w, cy)], s),
        Glyph::VLine(s) => draw_pixel_path(root, vec![(x + w / 2, cy - 9), (x + w / 2, cy + 9)], s),
        Glyph::Fill(fill, stroke) => {
            let (a, b) = ((x + 2, cy - 7), (x + w - 2, cy + 7));
            if let Some(c) = fill {
                root.draw(&Rectangle::new(
                    [a, b],
                    ShapeStyle {
                        color: c,
                        filled: true,
                        stroke_width: 0,
                    },
                ))?;
            }
            if let Some(s) = stroke {
                draw_pixel_path(root, vec![a, (b.0, a.1), b, (a.0, b.1), a], s)?;
            }
            Ok(())
        }
        Glyph::Marker(m) => draw_marker(root, m, (x + w / 2, cy)),
    }
}

fn draw_pixel_path(
    root: &DrawingArea<SVGBackend<'_>, Shift>,
    pts: Vec<(i32, i32)>,
    s: Stroke,
) -> Result<(), DrawError> {
    match s.dash {
        Dash::Solid => root.draw(&PathElement::new(pts, s.shape())),
        Dash::Dashed => root.draw(&plotters::element::DashedPathElement::new(
            pts,
            7,
            5,
            s.shape(),
        )),
        Dash::Dotted => root.draw(&plotters::element::DashedPathElement::new(
            pts,
            2,
            4,
            s.shape(),
        )),
    }
}

fn draw_marker<DB: DrawingBackend, CT: CoordTranslate>(
    area: &DrawingArea<DB, CT>,
    m: Marker,
    p: CT::From,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>
where
    CT::From: Clone + 'static,
{
    let st = m.shape_style();
    let s = m.size as i32;
    match m.shape {
        Shape::Circle => area.draw(&Circle::new(p, m.size, st)),
        Shape::Square => area.draw(&(EmptyElement::at(p) + Rectangle::new([(-s, -s), (s, s)], st))),
        Shape::Triangle => area.draw(&TriangleMarker::new(p, m.size, st)),
        Shape::Cross => area.draw(&Cross::new(p, m.size, st)),
    }
}

/// Number of decimals that the tick labels of `range` with about `n` ticks need.
fn tick_decimals(range: (f64, f64), n: usize) -> usize {
    let kp = RangedCoordf64::from(range.0..range.1).key_points(n);
    let step = match kp.as_slice() {
        [a, b, ..] => (b - a).abs(),
        _ => (range.1 - range.0).abs(),
    };
    if !(step.is_finite() && step > 0.0) {
        return 3;
    }
    (-(step.log10() + 1e-9).floor()).clamp(0.0, 9.0) as usize
}

/// A tick label with `decimals` decimals and no negative zero.
fn tick_label(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    match s.strip_prefix('-') {
        Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest.to_string(),
        _ => s,
    }
}

fn draw_panel(area: &DrawingArea<SVGBackend<'_>, Shift>, panel: &Panel) -> Result<(), DrawError> {
    let area = if panel.title.is_empty() {
        area.clone()
    } else {
        area.titled(
            &panel.title,
            text_style(font::PANEL_TITLE, style::TEXT, true),
        )?
    };
    let (ex, ey) = panel.extents();
    let mut xr = ex.padded(panel.x_pad.0, panel.x_pad.1);
    let mut yr = ey.padded(panel.y_pad.0, panel.y_pad.1);
    let (aw, ah) = area.dim_in_pixel();
    let pw = (aw as i32 - 2 * MARGIN - Y_LABEL_AREA).max(10) as f64;
    let ph = (ah as i32 - 2 * MARGIN - X_LABEL_AREA).max(10) as f64;
    if panel.equal_aspect {
        let s = (pw / (xr.1 - xr.0)).min(ph / (yr.1 - yr.0));
        let (cx, cy) = (0.5 * (xr.0 + xr.1), 0.5 * (yr.0 + yr.1));
        xr = (cx - 0.5 * pw / s, cx + 0.5 * pw / s);
        yr = (cy - 0.5 * ph / s, cy + 0.5 * ph / s);
    }
    let mut chart = ChartBuilder::on(&area)
        .margin(MARGIN)
        .margin_right(MARGIN + 8)
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(Y_LABEL_AREA)
        .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)?;
    let (nx, ny) = panel.ticks;
    let (dx, dy) = (tick_decimals(xr, nx), tick_decimals(yr, ny));
    let fx = move |v: &f64| tick_label(*v, dx);
    let fy = move |v: &f64| tick_label(*v, dy);
    chart
        .configure_mesh()
        .x_labels(nx)
        .y_labels(ny)
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .x_desc(panel.x_label.as_str())
        .y_desc(panel.y_label.as_str())
        .label_style(text_style(font::TICK, style::TEXT, false))
        .axis_desc_style(text_style(font::AXIS, style::TEXT, false))
        .bold_line_style(style::GRID)
        .light_line_style(style::GRID_MINOR)
        .axis_style(style::AXIS)
        .max_light_lines(1)
        .draw()?;

    let mut order: Vec<&Item> = panel.items.iter().collect();
    order.sort_by_key(|i| i.layer());
    let frac = |c: Coord, r: (f64, f64)| match c {
        Coord::Data(v) => v,
        Coord::Frac(f) => r.0 + f * (r.1 - r.0),
    };
    for item in order {
        match item {
            Item::Line { points, stroke, .. } => {
                for run in finite_runs(points) {
                    if run.len() >= 2 {
                        draw_data_path(&mut chart, run, *stroke)?;
                    }
                }
            }
            Item::Band { points, fill, .. } => {
                let st = ShapeStyle {
                    color: *fill,
                    filled: true,
                    stroke_width: 0,
                };
                let mut run: Vec<(f64, f64, f64)> = Vec::new();
                let flush = |run: &mut Vec<(f64, f64, f64)>, chart: &mut Chart<'_, '_>| {
                    if run.len() >= 2 {
                        let mut poly: Vec<(f64, f64)> =
                            run.iter().map(|&(x, _, hi)| (x, hi)).collect();
                        poly.extend(run.iter().rev().map(|&(x, lo, _)| (x, lo)));
                        chart.draw_series(std::iter::once(Polygon::new(poly, st)))?;
                    }
                    run.clear();
                    Ok::<(), DrawError>(())
                };
                for &(x, lo, hi) in points {
                    if x.is_finite() && lo.is_finite() && hi.is_finite() {
                        run.push((x, lo, hi));
                    } else {
                        flush(&mut run, &mut chart)?;
                    }
                }
                flush(&mut run, &mut chart)?;
            }
            Item::Markers { points, marker, .. } => {
                for &(x, y) in points {
                    if x.is_finite() && y.is_finite() {
                        draw_marker(chart.plotting_area(), *marker, (x, y))?;
                    }
                }
            }
            Item::Polygon {
                vertices,
                fill,
                stroke,
                ..
            } => {
                if vertices.len() < 2 || !all_finite(vertices) {
                    continue;
                }
                if let Some(c) = fill {
                    chart.draw_series(std::iter::once(Polygon::new(
                        vertices.clone(),
                        ShapeStyle {
                            color: *c,
                            filled: true,
                            stroke_width: 0,
                        },
                    )))?;
                }
                if let Some(s) = stroke {
                    let mut closed = vertices.clone();
                    closed.push(vertices[0]);
                    draw_data_path(&mut chart, closed, *s)?;
                }
            }
            Item::VLine { x, stroke, .. } => {
                if x.is_finite() {
                    draw_data_path(&mut chart, vec![(*x, yr.0), (*x, yr.1)], *stroke)?;
                }
            }
            Item::HLine { y, stroke, .. } => {
                if y.is_finite() {
                    draw_data_path(&mut chart, vec![(xr.0, *y), (xr.1, *y)], *stroke)?;
                }
            }
            Item::XSpan { x0, x1, fill, .. } => {
                if x0.is_finite() && x1.is_finite() {
                    chart.draw_series(std::iter::once(Rectangle::new(
                        [(*x0, yr.0), (*x1, yr.1)],
                        ShapeStyle {
                            color: *fill,
                            filled: true,
                            stroke_width: 0,
                        },
                    )))?;
                }
            }
            Item::Note(n) => {
                let (x, y) = (frac(n.x, xr), frac(n.y, yr));
                if !(x.is_finite() && y.is_finite()) {
                    continue;
                }
                let h = match n.h {
                    HAlign::Left => HPos::Left,
                    HAlign::Center => HPos::Center,
                    HAlign::Right => HPos::Right,
                };
                let v = match n.v {
                    VAlign::Top => VPos::Top,
                    VAlign::Center => VPos::Center,
                    VAlign::Bottom => VPos::Bottom,
                };
                let RGBAColor(r, g, b, _) = n.color;
                let st = (style::FONT, n.size)
                    .into_font()
                    .color(&RGBColor(r, g, b))
                    .pos(Pos::new(h, v));
                chart.draw_series(std::iter::once(Text::new(n.text.clone(), (x, y), st)))?;
            }
        }
    }
    Ok(())
}

type Chart<'a, 'b> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

fn draw_data_path(
    chart: &mut Chart<'_, '_>,
    pts: Vec<(f64, f64)>,
    s: Stroke,
) -> Result<(), DrawError> {
    match s.dash {
        Dash::Solid => chart
            .draw_series(LineSeries::new(pts, s.shape()))
            .map(|_| ()),
        Dash::Dashed => chart
            .draw_series(DashedLineSeries::new(pts, 7, 5, s.shape()))
            .map(|_| ()),
        Dash::Dotted => chart
            .draw_series(DashedLineSeries::new(pts, 2, 4, s.shape()))
            .map(|_| ()),
    }
}

fn all_finite(v: &[(f64, f64)]) -> bool {
    v.iter().all(|(x, y)| x.is_finite() && y.is_finite())
}

/// The maximal runs of consecutive finite points.
fn finite_runs(points: &[(f64, f64)]) -> Vec<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    let mut cur = Vec::new();
    for &(x, y) in points {
        if x.is_finite() && y.is_finite() {
            cur.push((x, y));
        } else if !cur.is_empty() {
            out.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// Join `segments` into one polyline with vertical jumps: before each later segment's first
/// point `(x, y)` the point `(x, y_prev)` is inserted, `y_prev` being the last y so far.
pub fn stepwise(segments: &[Vec<(f64, f64)>]) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = Vec::with_capacity(segments.iter().map(|s| s.len() + 1).sum());
    for seg in segments {
        if let (Some(&(_, y_prev)), Some(&(x0, _))) = (out.last(), seg.first()) {
            out.push((x0, y_prev));
        }
        out.extend_from_slice(seg);
    }
    out
}

/// Points on the `k_sigma` ellipse `{mean + k L u : |u| = 1}` of a 2x2 covariance with
/// Cholesky factor `L`; `None` unless `cov` is finite, symmetric and positive definite.
pub fn ellipse_points(
    mean: (f64, f64),
    cov: [[f64; 2]; 2],
    k_sigma: f64,
    n: usize,
) -> Option<Vec<(f64, f64)>> {
    let [[a, b], [b2, c]] = cov;
    if ![a, b, b2, c, mean.0, mean.1, k_sigma]
        .iter()
        .all(|v| v.is_finite())
    {
        return None;
    }
    let b = 0.5 * (b + b2);
    if a <= 0.0 {
        return None;
    }
    let l11 = a.sqrt();
    let l21 = b / l11;
    let d = c - l21 * l21;
    if d <= 0.0 {
        return None;
    }
    let l22 = d.sqrt();
    let n = n.max(8);
    Some(
        (0..n)
            .map(|k| {
                let th = std::f64::consts::TAU * k as f64 / n as f64;
                let (u, v) = (th.cos(), th.sin());
                (
                    mean.0 + k_sigma * l11 * u,
                    mean.1 + k_sigma * (l21 * u + l22 * v),
                )
            })
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stepwise_inserts_vertical_jumps() {
        let s = stepwise(&[vec![(0.0, 1.0), (1.0, 1.0)], vec![(1.0, 2.0), (2.0, 2.0)]]);
        assert_eq!(
            s,
            vec![(0.0, 1.0), (1.0, 1.0), (1.0, 1.0), (1.0, 2.0), (2.0, 2.0)]
        );
    }

    #[test]
    fn ellipse_rejects_indefinite_and_nan() {
        assert!(ellipse_points((0.0, 0.0), [[1.0, 2.0], [2.0, 1.0]], 2.0, 16).is_none());
        assert!(ellipse_points((0.0, 0.0), [[f64::NAN, 0.0], [0.0, 1.0]], 2.0, 16).is_none());
        let e = ellipse_points((1.0, 2.0), [[4.0, 0.0], [0.0, 1.0]], 2.0, 4).unwrap_or_default();
        // k sigma along the axes of a diagonal covariance: x +- 2*2, y +- 2*1.
        assert!((e[0].0 - 5.0).abs() < 1e-12 && (e[0].1 - 2.0).abs() < 1e-12);
    }

    #[test]
    fn tick_labels_have_no_negative_zero() {
        assert_eq!(tick_label(-0.0001, 2), "0.00");
        assert_eq!(tick_label(-0.25, 2), "-0.25");
        assert_eq!(tick_decimals((0.0, 1.4), 8), 1);
        assert_eq!(tick_decimals((0.55, 0.7), 6), 2);
    }

    #[test]
    fn finite_runs_split_at_nan() {
        let r = finite_runs(&[(0.0, 0.0), (1.0, f64::NAN), (2.0, 1.0), (3.0, 1.0)]);
        assert_eq!(r, vec![vec![(0.0, 0.0)], vec![(2.0, 1.0), (3.0, 1.0)]]);
    }

    #[test]
    fn empty_and_nan_panels_render() {
        let mut p = Panel::new("nan", "t (s)", "y (m)");
        p.line(
            "only nan",
            vec![(f64::NAN, 1.0), (0.5, f64::INFINITY)],
            style::main_line(style::COM),
        );
        p.band(
            "nan band",
            vec![(0.0, f64::NAN, 1.0)],
            style::reference_band(),
        );
        p.polygon(
            "bad",
            vec![(0.0, 0.0), (f64::NAN, 1.0), (1.0, 1.0)],
            None,
            None,
        );
        let mut f = Figure::new("t", 400, 300);
        f.row(1.0, vec![p, Panel::new("", "", "")]);
        let svg = f.render().unwrap_or_default();
        assert!(svg.starts_with("<svg"));
        assert!(!svg.contains("NaN") && !svg.contains("inf"));
    }

    #[test]
    fn too_small_figure_is_an_error() {
        let f = Figure::new("tiny", 10, 10);
        let e = f.render().err().map(|e| e.to_string()).unwrap_or_default();
        assert!(e.contains("drawing plot 'tiny' failed"), "{e}");
    }
}

//! The project's plot style: one colour per quantity, used by every figure, and the font
//! sizes of [`super::figure`].
//!
//! Colours follow the Okabe-Ito palette (distinguishable with the common colour-vision
//! deficiencies). A quantity keeps its colour across figures: the CoM is always blue, the
//! DCM amber, the CoP reddish purple, desired points vermilion, the GMR reference grey.

use plotters::style::{RGBAColor, RGBColor};

use super::figure::{Dash, Marker, Shape, Stroke};

/// Font family of every text, as a CSS list: DejaVu Sans (whose widths the legend layout
/// assumes), then common fallbacks, then the viewer's generic sans-serif face.
pub const FONT: &str = "DejaVu Sans, Arial, Helvetica, sans-serif";

/// Font sizes in plotters units (the SVG `font-size` is this divided by 1.24).
pub mod font {
    /// Figure title.
    pub const TITLE: f64 = 27.0;
    /// Figure subtitle (one line under the title).
    pub const SUBTITLE: f64 = 17.0;
    /// Panel title.
    pub const PANEL_TITLE: f64 = 20.0;
    /// Axis descriptions ("t (s)").
    pub const AXIS: f64 = 17.0;
    /// Tick labels.
    pub const TICK: f64 = 15.0;
    /// Legend entries.
    pub const LEGEND: f64 = 17.0;
    /// Annotations inside a panel (phase names, foot names).
    pub const NOTE: f64 = 15.0;
}

/// Planned CoM (blue).
pub const COM: RGBColor = RGBColor(0, 114, 178);
/// DCM (amber; the paper's Fig. 9 draws it yellow).
pub const DCM: RGBColor = RGBColor(222, 143, 5);
/// Implied CoP (reddish purple).
pub const COP: RGBColor = RGBColor(204, 121, 167);
/// Desired points and the desired DCM (vermilion).
pub const DESIRED: RGBColor = RGBColor(213, 94, 0);
/// GMR reference mean and its band (grey).
pub const REFERENCE: RGBColor = RGBColor(80, 80, 80);
/// Demonstrations (bluish green; green in the paper's Fig. 7).
pub const DEMO: RGBColor = RGBColor(0, 158, 115);
/// GMM components (red; red in the paper's Fig. 7).
pub const GMM: RGBColor = RGBColor(200, 30, 30);
/// Lower bounds.
pub const LOWER: RGBColor = RGBColor(86, 60, 150);
/// Upper bounds.
pub const UPPER: RGBColor = RGBColor(170, 40, 60);
/// Support region (CoP bounds, support hulls; khaki, distinct from the grey phases and
/// the grey reference band).
pub const SUPPORT: RGBColor = RGBColor(150, 120, 50);
/// Previous foothold `d^{i-1}`.
pub const FOOT_PREVIOUS: RGBColor = RGBColor(140, 140, 140);
/// Current (support) foothold `d^i`.
pub const FOOT_CURRENT: RGBColor = RGBColor(0, 114, 178);
/// Next foothold `d^{i+1}`.
pub const FOOT_NEXT: RGBColor = RGBColor(0, 158, 115);
/// Phase boundaries and shading of double support.
pub const PHASE: RGBColor = RGBColor(120, 120, 120);
/// Pushes and the brake in walk plots (black).
pub const PUSH: RGBColor = RGBColor(0, 0, 0);
/// Text.
pub const TEXT: RGBColor = RGBColor(30, 30, 30);
/// Axes.
pub const AXIS: RGBColor = RGBColor(60, 60, 60);
/// Major grid lines.
pub const GRID: RGBColor = RGBColor(222, 222, 222);
/// Minor grid lines.
pub const GRID_MINOR: RGBColor = RGBColor(242, 242, 242);

/// `color` with opacity `alpha` (0 transparent, 1 opaque).
pub fn alpha(color: RGBColor, alpha: f64) -> RGBAColor {
    RGBAColor(color.0, color.1, color.2, alpha)
}

/// An opaque colour.
pub fn opaque(color: RGBColor) -> RGBAColor {
    alpha(color, 1.0)
}

/// The main curve of a figure (the plan), 2 px.
pub fn main_line(color: RGBColor) -> Stroke {
    Stroke::new(opaque(color), 2, Dash::Solid)
}

/// A secondary curve, 1 px.
pub fn thin_line(color: RGBColor) -> Stroke {
    Stroke::new(opaque(color), 1, Dash::Solid)
}

/// The GMR reference mean: grey, dashed.
pub fn reference_line() -> Stroke {
    Stroke::new(opaque(REFERENCE), 2, Dash::Dashed)
}

/// Fill of the GMR reference band (+-2 sigma).
pub fn reference_band() -> RGBAColor {
    alpha(REFERENCE, 0.18)
}

/// A bound line (solid, 2 px).
pub fn bound_line(color: RGBColor) -> Stroke {
    Stroke::new(opaque(color), 2, Dash::Solid)
}

/// A phase boundary: thin grey dashes.
pub fn phase_boundary() -> Stroke {
    Stroke::new(alpha(PHASE, 0.8), 1, Dash::Dashed)
}

/// A push (walk plots): a black solid line, 2 px.
pub fn push_line() -> Stroke {
    Stroke::new(alpha(PUSH, 0.85), 2, Dash::Solid)
}

/// Shading of double-support intervals.
pub fn double_support_fill() -> RGBAColor {
    alpha(PHASE, 0.11)
}

/// Fill of the support region.
pub fn support_fill() -> RGBAColor {
    alpha(SUPPORT, 0.2)
}

/// A desired point: a hollow vermilion circle.
pub fn desired_marker() -> Marker {
    Marker::new(Shape::Circle, 6, opaque(DESIRED), false)
}

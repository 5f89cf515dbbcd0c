//! SVG plots of a walk, in the spirit of the paper's Figs. 13, 14 and 16:
//! - `walk_com.svg`: CoM x, y, z against time (simulated and planned), the desired points
//!   of every executed plan (eqs. 35-44), the support foothold and the pushes;
//! - `walk_dcm.svg`: DCM x and y (simulated and planned) with the capture-region bounds of
//!   the active plan (eqs. 19-22);
//! - `walk_top.svg`: top view of the soles with the CoM and DCM paths;
//! - `walk_side.svg`: side view of the terrain (soles at their heights) and the CoM height.
//!
//! Lines are drawn every 10 ms. Plain `plotters` with its SVG backend, rendered to strings.

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::apps::walk_output::taken;
use crate::walk::runner::WalkResult;
use crate::walk::scenario::Scenario;

/// A plot could not be drawn.
#[derive(Debug, thiserror::Error)]
#[error("plot {name}: {message}")]
pub struct PlotError {
    /// File name of the plot.
    pub name: String,
    /// What went wrong.
    pub message: String,
}

const SIM: RGBColor = RGBColor(31, 119, 180);
const REF: RGBColor = RGBColor(255, 127, 14);
const DESIRED: RGBColor = RGBColor(44, 160, 44);
const UPPER: RGBColor = RGBColor(214, 39, 40);
const LOWER: RGBColor = RGBColor(23, 80, 190);
const FOOT: RGBColor = RGBColor(120, 120, 120);
const PUSH: RGBColor = RGBColor(148, 103, 189);
const DCM: RGBColor = RGBColor(200, 30, 160);

/// Lines every 10 ticks.
const STRIDE: usize = 10;

/// How a series is drawn.
#[derive(Clone, Copy)]
enum Style {
    Line(u32),
    Dots,
}

struct Series {
    name: String,
    color: RGBColor,
    style: Style,
    points: Vec<(f64, f64)>,
}

impl Series {
    fn line(name: &str, color: RGBColor, width: u32, points: Vec<(f64, f64)>) -> Self {
        Series {
            name: name.into(),
            color,
            style: Style::Line(width),
            points,
        }
    }
    fn dots(name: &str, color: RGBColor, points: Vec<(f64, f64)>) -> Self {
        Series {
            name: name.into(),
            color,
            style: Style::Dots,
            points,
        }
    }
}

struct Panel {
    title: String,
    x_label: String,
    y_label: String,
    series: Vec<Series>,
    /// Vertical marker lines (x positions).
    markers: Vec<f64>,
    /// Filled rectangles `[(x0, y0), (x1, y1)]` drawn under the series.
    boxes: Vec<([(f64, f64); 2], RGBColor)>,
}

fn range(panel: &Panel) -> ((f64, f64), (f64, f64)) {
    let mut xs = (f64::INFINITY, f64::NEG_INFINITY);
    let mut ys = (f64::INFINITY, f64::NEG_INFINITY);
    let mut take = |x: f64, y: f64| {
        if x.is_finite() && y.is_finite() {
            xs = (xs.0.min(x), xs.1.max(x));
            ys = (ys.0.min(y), ys.1.max(y));
        }
    };
    for s in &panel.series {
        for &(x, y) in &s.points {
            take(x, y);
        }
    }
    for (b, _) in &panel.boxes {
        take(b[0].0, b[0].1);
        take(b[1].0, b[1].1);
    }
    let pad = |r: (f64, f64), min: f64| {
        if !r.0.is_finite() {
            return (0.0, 1.0);
        }
        let w = (r.1 - r.0).max(min);
        let c = 0.5 * (r.0 + r.1);
        (c - 0.55 * w, c + 0.55 * w)
    };
    (pad(xs, 1e-3), pad(ys, 1e-3))
}

fn draw_panel(
    area: &DrawingArea<SVGBackend, Shift>,
    panel: &Panel,
    ranges: ((f64, f64), (f64, f64)),
) -> Result<(), String> {
    let ((x0, x1), (y0, y1)) = ranges;
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, ("sans-serif", 16))
        .margin(10)
        .x_label_area_size(34)
        .y_label_area_size(60)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc(panel.x_label.as_str())
        .y_desc(panel.y_label.as_str())
        .light_line_style(WHITE.mix(0.0))
        .draw()
        .map_err(|e| e.to_string())?;
    for (b, color) in &panel.boxes {
        chart
            .draw_series(std::iter::once(Rectangle::new(
                *b,
                color.mix(0.35).filled(),
            )))
            .map_err(|e| e.to_string())?;
    }
    for &m in &panel.markers {
        chart
            .draw_series(LineSeries::new(
                vec![(m, y0), (m, y1)],
                PUSH.stroke_width(1),
            ))
            .map_err(|e| e.to_string())?;
    }
    for s in &panel.series {
        let color = s.color;
        match s.style {
            Style::Line(w) => {
                // Break lines at non-finite values.
                let mut segments: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
                for &p in &s.points {
                    if p.0.is_finite() && p.1.is_finite() {
                        if let Some(last) = segments.last_mut() {
                            last.push(p);
                        }
                    } else if segments.last().is_some_and(|l| !l.is_empty()) {
                        segments.push(Vec::new());
                    }
                }
                let mut first = true;
                for seg in segments.into_iter().filter(|s| !s.is_empty()) {
                    let drawn = chart
                        .draw_series(LineSeries::new(seg, color.stroke_width(w)))
                        .map_err(|e| e.to_string())?;
                    if first && !s.name.is_empty() {
                        drawn.label(s.name.as_str()).legend(move |(x, y)| {
                            PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2))
                        });
                    }
                    first = false;
                }
            }
            Style::Dots => {
                let drawn = chart
                    .draw_series(
                        s.points
                            .iter()
                            .filter(|p| p.0.is_finite() && p.1.is_finite())
                            .map(|&p| Circle::new(p, 3, color.filled())),
                    )
                    .map_err(|e| e.to_string())?;
                if !s.name.is_empty() {
                    drawn
                        .label(s.name.as_str())
                        .legend(move |(x, y)| Circle::new((x + 9, y), 3, color.filled()));
                }
            }
        }
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.4))
        .label_font(("sans-serif", 12))
        .draw()
        .map_err(|e| e.to_string())?;
    Ok(())
}

/// Draw panels stacked vertically; `equal` forces the same scale on both axes (one panel).
fn render(
    name: &str,
    size: (u32, u32),
    panels: &[Panel],
    equal: bool,
) -> Result<String, PlotError> {
    let err = |message: String| PlotError {
        name: name.to_string(),
        message,
    };
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
        let areas = root.split_evenly((panels.len().max(1), 1));
        for (area, panel) in areas.iter().zip(panels) {
            let mut r = range(panel);
            if equal {
                let (w, h) = area.dim_in_pixel();
                let (plot_w, plot_h) = ((w as f64 - 80.0).max(1.0), (h as f64 - 70.0).max(1.0));
                let (xr, yr) = (r.0.1 - r.0.0, r.1.1 - r.1.0);
                let scale = (xr / plot_w).max(yr / plot_h);
                let (cx, cy) = (0.5 * (r.0.0 + r.0.1), 0.5 * (r.1.0 + r.1.1));
                r = (
                    (cx - 0.5 * scale * plot_w, cx + 0.5 * scale * plot_w),
                    (cy - 0.5 * scale * plot_h, cy + 0.5 * scale * plot_h),
                );
            }
            draw_panel(area, panel, r).map_err(err)?;
        }
        root.present().map_err(|e| err(e.to_string()))?;
    }
    Ok(buf)
}

fn every<T>(v: &[T]) -> impl Iterator<Item = &T> {
    v.iter().step_by(STRIDE)
}

/// All plots of a walk as `(file name, SVG)`.
pub fn walk_plots(
    scenario: &Scenario,
    result: &WalkResult,
) -> Result<Vec<(String, String)>, PlotError> {
    let s = &result.samples;
    let pushes: Vec<f64> = result.summary.pushes.iter().map(|p| p.time_s).collect();
    let title = format!(
        "{} ({}, {})",
        scenario.name,
        scenario.robot.name,
        result.summary.mode.name().replace('_', " ")
    );

    // CoM against time.
    let mut com = Vec::new();
    for (axis, name) in ["x", "y", "z"].iter().enumerate() {
        let desired: Vec<(f64, f64)> = result
            .plans
            .iter()
            .flat_map(|p| {
                p.desired
                    .iter()
                    .filter(|d| d.0 <= p.executed_s() + 1e-9)
                    .map(|d| (p.start_s + d.0, d.1[axis]))
                    .collect::<Vec<_>>()
            })
            .collect();
        let stance: Vec<(f64, f64)> = every(s).map(|x| (x.t, x.stance[axis])).collect();
        let mut series = vec![
            Series::line("support foothold", FOOT, 1, stance),
            Series::line(
                "planned (Des.)",
                REF,
                2,
                every(s).map(|x| (x.t, x.eta_ref[axis])).collect(),
            ),
            Series::line(
                "simulated (Est.)",
                SIM,
                2,
                every(s).map(|x| (x.t, x.eta[axis])).collect(),
            ),
            Series::dots("desired points", DESIRED, desired),
        ];
        if axis == 2 {
            series[0] = Series::line(
                "support height d_z",
                FOOT,
                1,
                every(s).map(|x| (x.t, x.support_z)).collect(),
            );
        }
        com.push(Panel {
            title: format!("{title}: CoM {name}"),
            x_label: "t [s]".into(),
            y_label: format!("c_{name} [m]"),
            series,
            markers: pushes.clone(),
            boxes: Vec::new(),
        });
    }

    // DCM against time with bounds.
    let mut dcm = Vec::new();
    for (axis, name) in ["x", "y"].iter().enumerate() {
        dcm.push(Panel {
            title: format!("{title}: DCM {name} and capture-region bounds"),
            x_label: "t [s]".into(),
            y_label: format!("xi_{name} [m]"),
            series: vec![
                Series::line(
                    "upper bound",
                    UPPER,
                    1,
                    every(s).map(|x| (x.t, x.dcm_bounds[axis][1])).collect(),
                ),
                Series::line(
                    "lower bound",
                    LOWER,
                    1,
                    every(s).map(|x| (x.t, x.dcm_bounds[axis][0])).collect(),
                ),
                Series::line(
                    "planned DCM",
                    REF,
                    2,
                    every(s).map(|x| (x.t, x.dcm_ref[axis])).collect(),
                ),
                Series::line(
                    "simulated DCM",
                    DCM,
                    2,
                    every(s).map(|x| (x.t, x.dcm[axis])).collect(),
                ),
            ],
            markers: pushes.clone(),
            boxes: Vec::new(),
        });
    }

    // Top view.
    let used = taken(scenario, result);
    let r = &scenario.robot;
    let soles: Vec<([(f64, f64); 2], RGBColor)> = scenario
        .footholds
        .iter()
        .map(|f| {
            let ry = r.foot_y(f.side);
            let p = f.position;
            let color = if f.index < used.len() {
                FOOT
            } else {
                RGBColor(220, 220, 220)
            };
            (
                [
                    (p[0] + r.foot_x_m.min, p[1] + ry.min),
                    (p[0] + r.foot_x_m.max, p[1] + ry.max),
                ],
                color,
            )
        })
        .collect();
    let top = Panel {
        title: format!("{title}: top view"),
        x_label: "x [m]".into(),
        y_label: "y [m]".into(),
        series: vec![
            Series::line(
                "CoM",
                SIM,
                2,
                every(s).map(|x| (x.eta[0], x.eta[1])).collect(),
            ),
            Series::line(
                "DCM",
                DCM,
                1,
                every(s).map(|x| (x.dcm[0], x.dcm[1])).collect(),
            ),
            Series::dots(
                "footholds",
                FOOT,
                used.iter()
                    .map(|f| (f.position[0], f.position[1]))
                    .collect(),
            ),
        ],
        markers: Vec::new(),
        boxes: soles,
    };

    // Side view.
    let terrain: Vec<([(f64, f64); 2], RGBColor)> = used
        .iter()
        .map(|f| {
            let p = f.position;
            (
                [
                    (p[0] + r.foot_x_m.min, p[2] - 0.02),
                    (p[0] + r.foot_x_m.max, p[2]),
                ],
                FOOT,
            )
        })
        .collect();
    let side = Panel {
        title: format!("{title}: side view"),
        x_label: "x [m]".into(),
        y_label: "z [m]".into(),
        series: vec![
            Series::line(
                "planned CoM",
                REF,
                2,
                every(s).map(|x| (x.eta_ref[0], x.eta_ref[2])).collect(),
            ),
            Series::line(
                "simulated CoM",
                SIM,
                2,
                every(s).map(|x| (x.eta[0], x.eta[2])).collect(),
            ),
            Series::dots(
                "nominal height over footholds",
                DESIRED,
                used.iter()
                    .map(|f| (f.position[0], f.position[2] + f.com_height_m))
                    .collect(),
            ),
        ],
        markers: Vec::new(),
        boxes: terrain,
    };

    Ok(vec![
        (
            "walk_com.svg".into(),
            render("walk_com.svg", (1000, 900), &com, false)?,
        ),
        (
            "walk_dcm.svg".into(),
            render("walk_dcm.svg", (1000, 650), &dcm, false)?,
        ),
        (
            "walk_top.svg".into(),
            render("walk_top.svg", (1000, 520), &[top], true)?,
        ),
        (
            "walk_side.svg".into(),
            render("walk_side.svg", (1000, 520), &[side], false)?,
        ),
    ])
}

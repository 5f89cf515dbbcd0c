//! SVG plots of a walk, in the spirit of the paper's Figs. 13, 14 and 16, on the project's
//! figure layer ([`super::figure`], [`super::style`]: the fonts, colours, axis labels
//! `name (unit)` and phase shading of the plan and compare figures):
//! - `walk_com.svg`: CoM x, y, z against time (simulated and planned), the desired points
//!   of every executed plan (eqs. 35-44), the support foothold and the pushes;
//! - `walk_dcm.svg`: DCM x and y (simulated and planned) with the capture-region bounds of
//!   the active plan (eqs. 19-22);
//! - `walk_top.svg`: top view of the soles with the CoM and DCM paths;
//! - `walk_side.svg`: side view of the terrain (soles at their heights) and the CoM height.
//!
//! Double support is shaded and pushes are marked in every plot against time. Lines are
//! drawn every 10 ms.

use crate::apps::walk_output::taken;
use crate::error::Error;
use crate::walk::runner::{Sample, WalkResult};
use crate::walk::scenario::Scenario;

use super::figure::{Dash, Figure, Marker, Panel, Shape, Stroke};
use super::style::{self, alpha, opaque};

/// A plot could not be drawn.
#[derive(Debug, thiserror::Error)]
#[error("plot {name}: {message}")]
pub struct PlotError {
    /// File name of the plot.
    pub name: String,
    /// What went wrong.
    pub message: String,
}

/// Lines every 10 ticks.
const STRIDE: usize = 10;

/// Legend texts of the walk plots.
pub mod labels {
    /// Simulated CoM.
    pub const SIMULATED: &str = "simulated CoM (Est.)";
    /// Planned CoM.
    pub const PLANNED: &str = "planned CoM (Des.)";
    /// Simulated DCM.
    pub const SIM_DCM: &str = "simulated DCM ξ";
    /// Planned DCM.
    pub const PLAN_DCM: &str = "planned DCM ξ";
    /// Desired points.
    pub const DESIRED: &str = "desired points of each plan";
    /// Support foothold.
    pub const SUPPORT: &str = "support foothold";
    /// Support height.
    pub const SUPPORT_Z: &str = "support height d_z";
    /// Pushes.
    pub const PUSH: &str = "push";
    /// Brake.
    pub const BRAKE: &str = "brake";
    /// Double support.
    pub const DS: &str = "double support";
    /// Soles.
    pub const SOLE: &str = "soles (taken)";
    /// Footholds not reached.
    pub const SOLE_UNUSED: &str = "soles (not reached)";
}

fn every<T>(v: &[T]) -> impl Iterator<Item = &T> {
    v.iter().step_by(STRIDE)
}

/// The double-support intervals of a walk, from the phase of every tick.
pub fn double_support_intervals(samples: &[Sample]) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let mut start: Option<f64> = None;
    for w in samples.windows(2) {
        let ds = w[0].phase.starts_with("ds");
        match (ds, start) {
            (true, None) => start = Some(w[0].t),
            (false, Some(t0)) => {
                out.push((t0, w[0].t));
                start = None;
            }
            _ => {}
        }
    }
    if let (Some(t0), Some(last)) = (start, samples.last()) {
        out.push((t0, last.t));
    }
    out
}

/// Shade double support and mark pushes (and the brake) on a panel against time.
pub fn mark_time_events(p: &mut Panel, ds: &[(f64, f64)], pushes: &[f64], brake: Option<f64>) {
    for &(t0, t1) in ds {
        p.x_span(labels::DS, t0, t1, style::double_support_fill());
    }
    for &t in pushes {
        p.vline(labels::PUSH, t, style::push_line());
    }
    if let Some(t) = brake {
        p.vline(labels::BRAKE, t, style::push_line().with_dash(Dash::Dashed));
    }
}

/// The figures of a walk (not yet rendered) as `(file name, figure)`.
pub fn walk_figures(scenario: &Scenario, result: &WalkResult) -> Vec<(String, Figure)> {
    let s = &result.samples;
    let pushes: Vec<f64> = result.summary.pushes.iter().map(|p| p.time_s).collect();
    let brake = result.summary.brake_time_s;
    let ds = double_support_intervals(s);
    let subtitle = format!(
        "scenario {} · robot {} · {} · generator {} · world frame",
        scenario.name,
        scenario.robot.name,
        result.summary.mode.name().replace('_', " "),
        result.summary.generator
    );
    let planned = Stroke::new(opaque(style::REFERENCE), 2, Dash::Dashed);

    // CoM against time.
    let mut com = Figure::new(
        "Walk: CoM against time, simulated and planned — cf. Figs. 13 and 16",
        1500,
        1100,
    );
    com.subtitle(subtitle.clone());
    for (axis, name) in ["x", "y", "z"].iter().enumerate() {
        let mut p = Panel::new(format!("CoM {name}"), "t (s)", format!("c_{name} (m)"));
        mark_time_events(&mut p, &ds, &pushes, brake);
        let foot = Stroke::new(opaque(style::FOOT_PREVIOUS), 1, Dash::Solid);
        if axis == 2 {
            p.line(
                labels::SUPPORT_Z,
                every(s).map(|x| (x.t, x.support_z)).collect(),
                foot,
            );
        } else {
            p.line(
                labels::SUPPORT,
                every(s).map(|x| (x.t, x.stance[axis])).collect(),
                foot,
            );
        }
        p.line(
            labels::PLANNED,
            every(s).map(|x| (x.t, x.eta_ref[axis])).collect(),
            planned,
        );
        p.line(
            labels::SIMULATED,
            every(s).map(|x| (x.t, x.eta[axis])).collect(),
            style::main_line(style::COM),
        );
        let desired: Vec<(f64, f64)> = result
            .plans
            .iter()
            .flat_map(|pl| {
                pl.desired
                    .iter()
                    .filter(|d| d.0 <= pl.executed_s() + 1e-9)
                    .map(|d| (pl.start_s + d.0, d.1[axis]))
                    .collect::<Vec<_>>()
            })
            .collect();
        p.markers(labels::DESIRED, desired, style::desired_marker());
        com.row(1.0, vec![p]);
    }

    // DCM against time with bounds.
    let mut dcm = Figure::new(
        "Walk: DCM inside the capture region of the active plan — cf. Fig. 9",
        1500,
        800,
    );
    dcm.subtitle(subtitle.clone());
    for (axis, name) in ["x", "y"].iter().enumerate() {
        let mut p = Panel::new(
            format!("DCM {name} and capture-region bounds (eqs. 19–22)"),
            "t (s)",
            format!("ξ_{name} (m)"),
        );
        mark_time_events(&mut p, &ds, &pushes, brake);
        p.line(
            super::plots::labels::UPPER,
            every(s).map(|x| (x.t, x.dcm_bounds[axis][1])).collect(),
            style::bound_line(style::UPPER),
        );
        p.line(
            super::plots::labels::LOWER,
            every(s).map(|x| (x.t, x.dcm_bounds[axis][0])).collect(),
            style::bound_line(style::LOWER),
        );
        p.line(
            labels::PLAN_DCM,
            every(s).map(|x| (x.t, x.dcm_ref[axis])).collect(),
            Stroke::new(opaque(style::REFERENCE), 2, Dash::Dashed),
        );
        p.line(
            labels::SIM_DCM,
            every(s).map(|x| (x.t, x.dcm[axis])).collect(),
            style::main_line(style::DCM),
        );
        dcm.row(1.0, vec![p]);
    }

    // Top view.
    let used = taken(scenario, result);
    let r = &scenario.robot;
    let mut top = Panel::new("Top view", "x (m)", "y (m)");
    for fh in &scenario.footholds {
        let ry = r.foot_y(fh.side);
        let p = fh.position;
        let (label, color) = if fh.index < used.len() {
            (labels::SOLE, style::FOOT_CURRENT)
        } else {
            (labels::SOLE_UNUSED, style::FOOT_PREVIOUS)
        };
        top.rect(
            label,
            (p[0] + r.foot_x_m.min, p[0] + r.foot_x_m.max),
            (p[1] + ry.min, p[1] + ry.max),
            Some(alpha(color, 0.14)),
            Some(Stroke::new(opaque(color), 1, Dash::Solid)),
        );
    }
    top.line(
        labels::SIMULATED,
        every(s).map(|x| (x.eta[0], x.eta[1])).collect(),
        style::main_line(style::COM),
    );
    top.line(
        labels::SIM_DCM,
        every(s).map(|x| (x.dcm[0], x.dcm[1])).collect(),
        style::thin_line(style::DCM),
    );
    top.markers(
        "footholds",
        used.iter()
            .map(|fh| (fh.position[0], fh.position[1]))
            .collect(),
        Marker::new(Shape::Cross, 4, opaque(style::TEXT), false),
    );
    top.x_pad = (0.03, 0.03);
    top.y_pad = (0.08, 0.08);
    top.equal_aspect();
    let mut top_fig = Figure::new("Walk: top view of the soles, CoM and DCM", 1500, 700);
    top_fig.subtitle(subtitle.clone());
    top_fig.row(1.0, vec![top]);

    // Side view.
    let mut side = Panel::new("Side view", "x (m)", "z (m)");
    for fh in used {
        let p = fh.position;
        side.rect(
            "terrain under the soles",
            (p[0] + r.foot_x_m.min, p[0] + r.foot_x_m.max),
            (p[2] - 0.02, p[2]),
            Some(alpha(style::SUPPORT, 0.5)),
            Some(Stroke::new(opaque(style::SUPPORT), 1, Dash::Solid)),
        );
    }
    side.line(
        labels::PLANNED,
        every(s).map(|x| (x.eta_ref[0], x.eta_ref[2])).collect(),
        planned,
    );
    side.line(
        labels::SIMULATED,
        every(s).map(|x| (x.eta[0], x.eta[2])).collect(),
        style::main_line(style::COM),
    );
    side.markers(
        "nominal CoM height over footholds",
        used.iter()
            .map(|fh| (fh.position[0], fh.position[2] + fh.com_height_m))
            .collect(),
        style::desired_marker(),
    );
    side.x_pad = (0.03, 0.03);
    let mut side_fig = Figure::new(
        "Walk: side view of the terrain and the CoM height",
        1500,
        620,
    );
    side_fig.subtitle(subtitle);
    side_fig.row(1.0, vec![side]);

    vec![
        ("walk_com.svg".into(), com),
        ("walk_dcm.svg".into(), dcm),
        ("walk_top.svg".into(), top_fig),
        ("walk_side.svg".into(), side_fig),
    ]
}

/// All plots of a walk as `(file name, SVG)`.
pub fn walk_plots(
    scenario: &Scenario,
    result: &WalkResult,
) -> Result<Vec<(String, String)>, PlotError> {
    walk_figures(scenario, result)
        .into_iter()
        .map(|(name, fig)| {
            fig.render()
                .map(|svg| (name.clone(), svg))
                .map_err(|e| PlotError {
                    message: match e {
                        Error::Input(ie) => ie.message,
                        other => other.to_string(),
                    },
                    name,
                })
        })
        .collect()
}

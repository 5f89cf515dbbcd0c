//! Plots (SVG) and tables of results.
//!
//! * [`figure`] — a small declarative figure layer over `plotters` (multi-panel figures,
//!   lines, bands, step-wise bounds, markers, polygons, ellipses, phase shading, a shared
//!   legend) rendering deterministic SVG text. Other reports should build on it.
//! * [`style`] — one colour per quantity and the font sizes, shared by every figure.
//! * [`plots`] — the figures of a plan (paper Figs. 7, 8, 9 and a CoP/top view) and the
//!   panel builders they are made of.

pub mod figure;
pub mod plots;
pub mod style;
pub mod walk_plots;

#[cfg(test)]
mod tests;

use crate::error::Error;
use crate::learn::skill::Skill;
use crate::plan::Plan;

/// The plots of one plan as `(file name, SVG text)`:
///
/// * `demos.svg` — demonstrations and GMM components in the canonical frame (Fig. 7);
/// * `com.svg` — CoM position and velocity with the GMR reference band and the desired
///   points (Fig. 8);
/// * `dcm.svg` — the true DCM inside the capture bounds of each phase (Fig. 9);
/// * `cop.svg` — the implied CoP inside the support region, and a top view;
/// * `summary.svg` — the main panels of the above on one page.
pub fn plan_plots(skill: &Skill, plan: &Plan) -> Result<Vec<(String, String)>, Error> {
    let figures = [
        ("demos.svg", plots::demos_figure(skill)),
        ("com.svg", plots::com_figure(skill, plan)),
        ("dcm.svg", plots::dcm_figure(plan)),
        ("cop.svg", plots::cop_figure(plan)),
        ("summary.svg", plots::summary_figure(skill, plan)),
    ];
    figures
        .into_iter()
        .map(|(name, fig)| {
            fig.render()
                .map(|svg| (name.to_string(), svg))
                .map_err(|e| match e {
                    Error::Input(ie) => Error::Input(crate::model::InputError::new(format!(
                        "{name}: {}",
                        ie.message
                    ))),
                    other => other,
                })
        })
        .collect()
}

//! Push recovery settings: `[step_adjustment]` and `[[stepping_regions]]`.

use crate::constraints::geometry::Foot;

use crate::model::InputError;
use crate::model::robot::{Interval, Robot};

use super::super::footsteps::Foothold;
use super::super::step_adjust::{StepAdjustSettings, SteppingRegion};
use super::file::{Loc, ScenarioFile, counted, ranged};
use crate::model::limits::{
    COORDINATE_RANGE_M, DCM_BAND_RANGE_M, DOUBLE_SUPPORT_RATIO_RANGE, GRID_RANGE_M, MAX_PLANS,
    STEP_TIME_RANGE_S, TOUCHDOWN_BISECTIONS,
};

/// Height difference below which a foothold stands on a region's surface (m).
const ON_SURFACE_M: f64 = 1e-6;

/// The settings, and with stepping regions the check that every foothold the walk steps
/// onto (foothold 2 on) stands with its whole sole on one of them.
pub(super) fn step_adjustment(
    file: &ScenarioFile,
    loc: &Loc,
    footholds: &[Foothold],
    robot: &Robot,
) -> Result<StepAdjustSettings, InputError> {
    let d = StepAdjustSettings::default();
    let t = file.step_adjustment.clone().unwrap_or_default();
    let table = "step_adjustment";
    let mut regions = Vec::new();
    for (i, r) in file.stepping_regions.iter().enumerate() {
        let tn = "stepping_regions";
        let axis = |key: &str, v: [f64; 2]| -> Result<Interval, InputError> {
            let (lo, hi) = (
                ranged(
                    loc,
                    (tn, Some(i), key),
                    v[0],
                    COORDINATE_RANGE_M,
                    "m",
                    "a coordinate",
                )?,
                ranged(
                    loc,
                    (tn, Some(i), key),
                    v[1],
                    COORDINATE_RANGE_M,
                    "m",
                    "a coordinate",
                )?,
            );
            if lo >= hi {
                return Err(loc.err(
                    tn,
                    Some(i),
                    key,
                    format!("must be [min, max] with min < max, got [{lo}, {hi}]"),
                ));
            }
            Ok(Interval::new(lo, hi))
        };
        regions.push(SteppingRegion {
            x_m: axis("x_m", r.x_m)?,
            y_m: axis("y_m", r.y_m)?,
            z_m: ranged(
                loc,
                (tn, Some(i), "z_m"),
                r.z_m,
                COORDINATE_RANGE_M,
                "m",
                "a height",
            )?,
        });
    }
    if !regions.is_empty() {
        for f in footholds.iter().skip(2) {
            let p = f.pos();
            let on = regions.iter().any(|r| {
                r.holds_sole(&Foot {
                    center: p,
                    rect_x: robot.foot_x_m,
                    rect_y: robot.foot_y(f.side),
                    yaw: f.yaw,
                }) && (r.z_m - p.z).abs() <= ON_SURFACE_M
            });
            if !on {
                return Err(loc.err(
                    "stepping_regions",
                    Some(0),
                    "x_m",
                    format!(
                        "foothold {} ({} foot at x = {:.3}, y = {:.3}, z = {:.3} m) does not stand with its sole on any stepping region (at its height)",
                        f.index,
                        f.side.name(),
                        p.x,
                        p.y,
                        p.z
                    ),
                ));
            }
        }
    }
    let in_range = |key: &str, v: f64, range: Interval, unit: &str, what: &str| {
        ranged(loc, (table, None, key), v, range, unit, what)
    };
    Ok(StepAdjustSettings {
        enabled: t.enabled.unwrap_or(d.enabled),
        dcm_band_m: t
            .dcm_band_m
            .map(|v| {
                in_range(
                    "dcm_band_m",
                    v,
                    DCM_BAND_RANGE_M,
                    "m",
                    "the push detection band",
                )
            })
            .transpose()?
            .unwrap_or(d.dcm_band_m),
        grid_m: t
            .grid_m
            .map(|v| in_range("grid_m", v, GRID_RANGE_M, "m", "the candidate grid spacing"))
            .transpose()?
            .unwrap_or(d.grid_m),
        max_plans: t
            .max_plans
            .map(|n| {
                counted(
                    loc,
                    (table, None, "max_plans"),
                    n,
                    MAX_PLANS,
                    "the candidate footholds planned per decision",
                )
            })
            .transpose()?
            .unwrap_or(d.max_plans),
        step_times_s: match &t.step_times_s {
            Some(v) => v
                .iter()
                .map(|&x| in_range("step_times_s", x, STEP_TIME_RANGE_S, "s", "a step duration"))
                .collect::<Result<Vec<_>, _>>()?,
            None => d.step_times_s,
        },
        double_support_ratios: match &t.double_support_ratios {
            Some(v) => v
                .iter()
                .map(|&x| {
                    in_range(
                        "double_support_ratios",
                        x,
                        DOUBLE_SUPPORT_RATIO_RANGE,
                        "",
                        "a double-support ratio",
                    )
                })
                .collect::<Result<Vec<_>, _>>()?,
            None => d.double_support_ratios,
        },
        replan_after_touchdown: t.replan_after_touchdown.unwrap_or(d.replan_after_touchdown),
        choose_by_simulation: t.choose_by_simulation.unwrap_or(d.choose_by_simulation),
        touchdown_bisections: t
            .touchdown_bisections
            .map(|n| {
                counted(
                    loc,
                    (table, None, "touchdown_bisections"),
                    n,
                    TOUCHDOWN_BISECTIONS,
                    "the bisections of the replan after a touchdown",
                )
            })
            .transpose()?
            .unwrap_or(d.touchdown_bisections),
        regions,
    })
}

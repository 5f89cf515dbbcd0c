//! One verifier of any trajectory against the rows of a plan (Section IV: eqs. 19-28 and
//! the CoP rows of the formulation), for generators that do not verify their own.

use crate::constraints::{Constraints, Row};
use crate::model::vhip;

use super::generator::{Trajectory, Verification};
use super::settings::PlannerSettings;

/// Check `trajectory` against every row of `constraints` at the times
/// `0, grid_dt, ..., 2T` and on the dense grid `0, dense_dt, ..., 2T`, and its implied CoP
/// `p = c - ddc / omega^2` (eq. 7, omega of eq. 8) against the support polygon of each
/// phase on the dense grid. `verified` uses the planner's tolerances ([`PlannerSettings`]:
/// 1e-9 on the grid, 1e-6 dense).
pub fn verify_trajectory(
    constraints: &Constraints,
    trajectory: &dyn Trajectory,
    grid_dt: f64,
    dense_dt: f64,
    plan_ms: f64,
) -> Verification {
    let end = constraints.phases.end();
    let mut rows = Vec::new();
    let worst = |t: f64, rows: &mut Vec<Row>| -> (f64, f64) {
        let eta = trajectory.eval(t);
        rows.clear();
        constraints.rows_at(t, rows);
        let v = rows.iter().map(|r| r.violation(&eta)).fold(0.0, f64::max);
        let p = vhip::cop(&eta, constraints.true_omega(t, &eta));
        let p = nalgebra::Vector2::new(p[0], p[1]);
        let cop = if p.iter().all(|x| x.is_finite()) {
            constraints.support_polygon(t).max_violation(p).max(0.0)
        } else {
            f64::INFINITY
        };
        (if v.is_nan() { f64::INFINITY } else { v }, cop)
    };
    let times = |dt: f64| {
        let n = (end / dt).round() as usize;
        (0..=n).map(move |i| (i as f64 * dt).min(end))
    };
    let grid = times(grid_dt)
        .map(|t| worst(t, &mut rows).0)
        .fold(0.0, f64::max);
    let (mut dense, mut cop) = (0.0f64, 0.0f64);
    for t in times(dense_dt) {
        let (v, c) = worst(t, &mut rows);
        dense = dense.max(v);
        cop = cop.max(c);
    }
    let s = PlannerSettings::default();
    Verification {
        verified: grid <= s.constraint_tol && dense <= s.verify_tol,
        violation_max_grid: grid,
        violation_max_dense: dense,
        cop_outside_support_max_m: cop,
        desired_point_error_max_m: 0.0,
        plan_ms,
    }
}

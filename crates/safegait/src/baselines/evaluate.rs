//! One judge for every method (docs/method.md section 11, Tables III-V).
//!
//! - **Safety** (Table V, Fig. 11): zero-step capturability at the second step — over the
//!   second single support `(T + T_d/2, 2T]` the true DCM `xi = c + dc / omega` with omega of
//!   eq. (8) (the trajectory's own `c_z`, `ddc_z` and the support height) must lie in the
//!   zero-step region of eq. (22), the sole of the next foot `d^{i+1} + [r_lo, r_hi]`,
//!   checked on the dense 1 ms grid. Reported yes/no with the worst violation.
//! - **DCM errors** (Tables III, IV): max and mean of `|xi - d^{i+1}|` per horizontal axis
//!   over `t in [T, 2T]` on the 1 ms grid, the true DCM as above — the definition of the
//!   LC-KMP planner's `dcm_error_second_step_m` (same grid, same time window, same omega).

use nalgebra::Vector2;
use serde::Serialize;

use crate::constraints::{ConstraintSpec, Constraints, Family, Phase, dcm};
use crate::learn::skill::time_grid;
use crate::model::footholds::Footholds;
use crate::model::robot::Robot;
use crate::model::state::Eta;
use crate::model::vhip;
use crate::plan::{DcmErrors, Trajectory};

/// Spacing of the evaluation grid (s): the planner's dense verification grid.
pub const DENSE_DT_S: f64 = 0.001;

/// A DCM outside the zero-step region by more than this (m) is a violation (the planner's
/// verification tolerance).
pub const SAFETY_TOL_M: f64 = 1e-6;

/// Zero-step capturability at the second step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Safety {
    /// True when the true DCM stays in the zero-step region over the 2nd single support
    /// (within [`SAFETY_TOL_M`]).
    pub zero_step_capturable: bool,
    /// Largest distance of the true DCM outside the region (m; 0 when inside).
    pub worst_violation_m: f64,
    /// Time of the worst violation, or of the smallest margin when there is none (s).
    pub worst_at_s: f64,
    /// Axis (`"x"`/`"y"`) of the worst violation or smallest margin.
    pub worst_axis: &'static str,
    /// Smallest signed distance to the region's bounds (m; negative when violated).
    pub min_margin_m: f64,
    /// Largest violation of the linearised rows of eq. (22)/(26) (`c + dc/omega_lo` and
    /// `c + dc/omega_hi` in the region), the conservative form LC-KMP enforces (m).
    pub linearized_violation_m: f64,
}

/// Everything measured about a trajectory.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Evaluation {
    /// Zero-step capturability at the second step.
    pub safety: Safety,
    /// DCM errors against `d^{i+1}` over `[T, 2T]`.
    pub dcm_error_second_step_m: DcmErrors,
    /// The desired DCM `d^{i+1}` `[x, y]` (m).
    pub desired_dcm_m: [f64; 2],
    /// CoM velocity at `2T` (m/s).
    pub final_velocity_mps: [f64; 3],
    /// Horizontal distance of the CoM at `2T` from `d^{i+1}` (m): "confined into the support
    /// center" (Section VII-E2).
    pub final_com_offset_m: f64,
    /// Largest distance of the implied CoP (eq. 7, true omega) outside the support region of
    /// its phase over the whole plan (m).
    pub cop_outside_support_max_m: f64,
    /// Smallest omega of eq. (8) over the plan (1/s).
    pub omega_min: f64,
    /// Largest omega of eq. (8) over the plan (1/s).
    pub omega_max: f64,
}

/// The true DCM `[x, y]` (eq. 9 with omega of eq. 8) of a state at time `t`.
pub fn true_dcm(cons: &Constraints, t: f64, eta: &Eta) -> [f64; 2] {
    crate::model::vhip::dcm(eta, cons.true_omega(t, eta))
}

/// The evaluation grid `[0, 2T]` at 1 ms (the planner's dense grid).
pub fn dense_times(robot: &Robot) -> Vec<f64> {
    time_grid(2.0 * robot.step_time_s, DENSE_DT_S)
}

/// Judge a trajectory planned on `footholds` for `robot`.
pub fn evaluate(robot: &Robot, footholds: &Footholds, traj: &dyn Trajectory) -> Evaluation {
    let cons = Constraints::new(robot, footholds, ConstraintSpec::paper());
    let tt = robot.step_time_s;
    let next = [footholds.next.x, footholds.next.y];
    let mut dcm_max = [0.0f64; 2];
    let mut dcm_sum = [0.0f64; 2];
    let mut dcm_n = 0usize;
    let mut worst = f64::INFINITY;
    let mut worst_at = 0.0;
    let mut worst_axis = "x";
    let mut lin_viol: f64 = 0.0;
    let mut cop_out: f64 = 0.0;
    let mut omega_min = f64::INFINITY;
    let mut omega_max: f64 = 0.0;
    let mut rows = Vec::new();
    let nan_inf = |v: f64| if v.is_nan() { f64::INFINITY } else { v };
    for t in dense_times(robot) {
        let e = traj.eval(t);
        let w = cons.true_omega(t, &e);
        omega_min = omega_min.min(nan_inf(w));
        omega_max = omega_max.max(nan_inf(w));
        let xi = vhip::dcm(&e, w);
        let cop = Vector2::from(vhip::cop(&e, w));
        cop_out = cop_out.max(nan_inf(cons.support_polygon(t).distance_outside(cop)));
        if t >= tt - 1e-9 {
            for a in 0..2 {
                let err = nan_inf((xi[a] - next[a]).abs());
                dcm_max[a] = dcm_max[a].max(err);
                dcm_sum[a] += err;
            }
            dcm_n += 1;
        }
        let phase = cons.phases.phase_at(t);
        if phase == Phase::Ss2 {
            for (a, name) in [(0usize, "x"), (1, "y")] {
                let region = dcm::region(&cons, t, phase, a);
                let margin = (xi[a] - region.min).min(region.max - xi[a]);
                let margin = if margin.is_nan() {
                    f64::NEG_INFINITY
                } else {
                    margin
                };
                if margin < worst {
                    worst = margin;
                    worst_at = t;
                    worst_axis = name;
                }
            }
            rows.clear();
            cons.rows_at(t, &mut rows);
            for row in rows.iter().filter(|r| r.label.family == Family::Dcm) {
                lin_viol = lin_viol.max(nan_inf(row.violation(&e)));
            }
        }
    }
    let end = traj.eval(2.0 * tt);
    let violation = (-worst).max(0.0);
    Evaluation {
        safety: Safety {
            zero_step_capturable: violation <= SAFETY_TOL_M,
            worst_violation_m: violation,
            worst_at_s: worst_at,
            worst_axis,
            min_margin_m: worst,
            linearized_violation_m: lin_viol,
        },
        dcm_error_second_step_m: DcmErrors {
            max: dcm_max,
            mean: [
                dcm_sum[0] / dcm_n.max(1) as f64,
                dcm_sum[1] / dcm_n.max(1) as f64,
            ],
        },
        desired_dcm_m: next,
        final_velocity_mps: [end[3], end[4], end[5]],
        final_com_offset_m: ((end[0] - next[0]).powi(2) + (end[1] - next[1]).powi(2)).sqrt(),
        cop_outside_support_max_m: cop_out,
        omega_min,
        omega_max,
    }
}

/// Time series of the true DCM and of the capture region (eqs. 19-22) over `[from, 2T]`
/// on the 1 ms grid, for plots: `(t, xi, [lo, hi] per axis)`.
pub fn dcm_series(
    robot: &Robot,
    footholds: &Footholds,
    traj: &dyn Trajectory,
    from: f64,
) -> Vec<(f64, [f64; 2], [[f64; 2]; 2])> {
    let cons = Constraints::new(robot, footholds, ConstraintSpec::paper());
    dense_times(robot)
        .into_iter()
        .filter(|&t| t >= from - 1e-9)
        .map(|t| {
            let e = traj.eval(t);
            let phase = cons.phases.phase_at(t);
            let b = [0, 1].map(|a| {
                let r = dcm::region(&cons, t, phase, a);
                [r.min, r.max]
            });
            (t, true_dcm(&cons, t, &e), b)
        })
        .collect()
}

//! What is measured about a plan: the report behind `safegait plan --json` (Section VII's
//! criteria: desired points, rows on the grid and on the 1 ms grid, DCM errors of Tables
//! III/IV, the implied CoP, the QP's work and the time it took).

use std::collections::BTreeMap;
use std::fmt;

use serde::Serialize;

/// DCM errors over the second step (Tables III/IV).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DcmErrors {
    /// Maximal absolute error [x, y] (m).
    pub max: [f64; 2],
    /// Mean absolute error [x, y] (m).
    pub mean: [f64; 2],
}

/// Statistics of the QP solve.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct QpStats {
    /// Variables (3 x basis rank).
    pub variables: usize,
    /// Rows that entered the QP.
    pub rows: usize,
    /// Rows active at the solution.
    pub active: usize,
    /// Rounds of lazy row generation.
    pub rounds: usize,
    /// Scans of every row on the coarse (every `coarse_stride`-th) grid.
    pub coarse_scans: usize,
    /// Scans of every row on the 1 ms grid around the active rows only (see
    /// [`PlannerSettings::local_refinement`]).
    pub local_scans: usize,
    /// Scans of every row on the full 1 ms grid.
    pub dense_scans: usize,
    /// Grid times at which the state was evaluated and every row checked, over all scans
    /// (row generation and verification).
    pub evaluations: usize,
    /// Active-set iterations.
    pub iterations: usize,
}

/// Wall-clock times (ms).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Timing {
    /// Learning the skill (once per skill).
    pub learn: f64,
    /// This plan: QP with row generation, dense verification and the report.
    pub plan: f64,
    /// Stages of `plan`.
    pub stages: StageTiming,
}

/// Where a plan's time goes (ms).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct StageTiming {
    /// Checking the request, desired points, the linear term and the rows' templates.
    pub assembly: f64,
    /// Inside the QP solver.
    pub qp: f64,
    /// Scanning for violated rows and adding them (lazy row generation).
    pub generation: f64,
    /// Final check of every row on the dense grid and at the reference times.
    pub verification: f64,
    /// The plan sampled at 1 kHz in the world frame with DCM, CoP and the report's metrics.
    pub evaluation: f64,
}

/// Everything measured about a plan (the JSON keys of `safegait plan --json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlanReport {
    /// Formulation name.
    pub formulation: String,
    /// True when every row holds on the dense grid within the verification tolerance.
    pub verified: bool,
    /// Largest position error at the four desired points (m).
    pub desired_point_error_max_m: f64,
    /// Position errors (achieved - desired) at t = 0, T/2, T, 2T, per axis (m).
    pub desired_point_errors_m: [[f64; 3]; 4],
    /// Largest row violation at the reference times t_n (row units; 0 when none).
    pub violation_max_grid: f64,
    /// Largest row violation on the dense 1 ms grid (row units; 0 when none).
    pub violation_max_dense: f64,
    /// Label of the worst dense-grid violation, if any.
    pub violation_worst: Option<String>,
    /// Largest dense-grid violation per constraint family.
    pub violation_by_family: BTreeMap<String, f64>,
    /// DCM errors against the desired DCM `d^{i+1}` over the second step `[T, 2T]`.
    pub dcm_error_second_step_m: DcmErrors,
    /// CoM velocity at 2T (m/s).
    pub final_velocity_mps: [f64; 3],
    /// Largest distance of the implied CoP (eq. 7, true omega of eq. 8) outside the
    /// support region of its phase (m).
    pub cop_outside_support_max_m: f64,
    /// Labels of the rows active at the solution.
    pub active_constraints: Vec<String>,
    /// QP statistics.
    pub qp: QpStats,
    /// Timings.
    pub timing_ms: Timing,
    /// Things the user should know (e.g. a desired point not met).
    pub warnings: Vec<String>,
}

impl fmt::Display for PlanReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "formulation            {}", self.formulation)?;
        writeln!(f, "verified               {}", self.verified)?;
        writeln!(
            f,
            "desired-point error    {:.3e} m (max over 4 points x 3 axes)",
            self.desired_point_error_max_m
        )?;
        writeln!(f, "violation (grid t_n)   {:.3e}", self.violation_max_grid)?;
        writeln!(
            f,
            "violation (1 ms grid)  {:.3e}{}",
            self.violation_max_dense,
            self.violation_worst
                .as_ref()
                .map(|w| format!("  worst: {w}"))
                .unwrap_or_default()
        )?;
        writeln!(
            f,
            "DCM error, 2nd step    max x {:.4} y {:.4} m, mean x {:.4} y {:.4} m",
            self.dcm_error_second_step_m.max[0],
            self.dcm_error_second_step_m.max[1],
            self.dcm_error_second_step_m.mean[0],
            self.dcm_error_second_step_m.mean[1]
        )?;
        writeln!(
            f,
            "final velocity         [{:.2e}, {:.2e}, {:.2e}] m/s",
            self.final_velocity_mps[0], self.final_velocity_mps[1], self.final_velocity_mps[2]
        )?;
        writeln!(
            f,
            "CoP outside support    {:.3e} m",
            self.cop_outside_support_max_m
        )?;
        writeln!(
            f,
            "QP                     {} variables, {} rows ({} active), {} rounds, {} iterations",
            self.qp.variables, self.qp.rows, self.qp.active, self.qp.rounds, self.qp.iterations
        )?;
        writeln!(
            f,
            "time                   learn {:.1} ms, plan {:.2} ms",
            self.timing_ms.learn, self.timing_ms.plan
        )?;
        for w in &self.warnings {
            writeln!(f, "warning: {w}")?;
        }
        Ok(())
    }
}

/// Names of the four desired points of Section VI, in order.
pub const DESIRED_POINT_NAMES: [&str; 4] = ["t = 0", "t = T/2", "t = T", "t = 2T"];

/// Rows within this time of a desired point count as binding at that point (s).
const BINDING_WINDOW_S: f64 = 0.1;

/// The time of an active row from its label (`... at t=0.123 s`).
fn label_time(label: &str) -> Option<f64> {
    let rest = label.rsplit_once(" at t=")?.1;
    rest.trim_end_matches(" s").trim().parse().ok()
}

/// One warning per desired point missed by more than `tol` (m): which point (t = 0, T/2,
/// T or 2T) and its time, the error per axis, and the active rows that bind near that time
/// (within 0.1 s; else the three nearest in time).
pub fn desired_point_warnings(
    errors: &[[f64; 3]; 4],
    times: [f64; 4],
    active: &[String],
    tol: f64,
) -> Vec<String> {
    let mut out = Vec::new();
    for k in 0..4 {
        let e = errors[k];
        let norm = e.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        if norm <= tol {
            continue;
        }
        let t = times[k];
        let mut timed: Vec<(f64, &str)> = active
            .iter()
            .filter_map(|l| label_time(l).map(|lt| ((lt - t).abs(), l.as_str())))
            .collect();
        timed.sort_by(|a, b| a.0.total_cmp(&b.0));
        let near: Vec<&str> = timed
            .iter()
            .filter(|(d, _)| *d <= BINDING_WINDOW_S)
            .map(|(_, l)| *l)
            .collect();
        let binding = if !near.is_empty() {
            format!(
                "rows binding within {BINDING_WINDOW_S} s: {}",
                near.join("; ")
            )
        } else if !timed.is_empty() {
            let few: Vec<&str> = timed.iter().take(3).map(|(_, l)| *l).collect();
            format!(
                "no row binds within {BINDING_WINDOW_S} s; the nearest active rows: {}",
                few.join("; ")
            )
        } else {
            "no row is active: the GMR reference itself does not reach the point".to_string()
        };
        out.push(format!(
            "the desired point at {} (t = {t:.3} s) is missed by {norm:.4} m (> {:.0} mm): error x {:+.4} m, y {:+.4} m, z {:+.4} m; {binding}",
            DESIRED_POINT_NAMES[k],
            tol * 1e3,
            e[0],
            e[1],
            e[2]
        ));
    }
    out
}

//! The straightforward path of one plan, against which the fast path of [`crate::plan`]
//! is checked (tests and `safegait bench`).
//!
//! The fast path solves LC-KMP (32) lazily: compiled row templates on tabulated basis
//! values, coarse-to-fine scans that add only violated rows, warm starts from the previous
//! plan's active set. The straightforward path does none of that: it builds *every* row of
//! [`Constraints::rows_at`](crate::constraints::Constraints::rows_at) at *every* constraint time, from the constraint definitions and
//! a direct evaluation of the kernel basis, hands them all to the QP solver at once and
//! solves from scratch. Both use the same cost (the skill's Hessian and the request's
//! linear term) and the same tightening margins, so on any request they must give the same
//! trajectory and the same active rows.
//!
//! One decision is written down here because the comparison depends on it: the fast path
//! adds a row once its slack drops below *half* its margin (hysteresis, see
//! `planner::scan`), tightened by the full margin. A row that never dropped below half
//! the margin is absent from the fast QP, and could still be a little short of the full
//! margin at the fast solution; it is then active in the straightforward problem but not
//! in the fast one. [`compare`] reports such rows separately instead of hiding them.

use crate::constraints::{Family, Row};
use crate::learn::kmp::{eta_from_basis, row_from_basis};
use crate::learn::skill::{ConstraintTimes, Skill};
use crate::plan::problem::Problem;
use crate::plan::{PlanError, PlanRequest, PlannerSettings};
#[cfg(feature = "cross-check")]
use crate::qp::solve_reference;
use crate::qp::{ActiveSetSolver, QpError};
#[cfg(feature = "cross-check")]
use nalgebra::DMatrix;

/// Which solver the straightforward path uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Solver {
    /// The planner's Goldfarb-Idnani dual active-set solver, cold, with every row.
    ActiveSet,
    /// Clarabel's interior-point method (independent of the planner's solver; slow;
    /// feature `cross-check`).
    #[cfg(feature = "cross-check")]
    InteriorPoint,
}

/// The solution of the straightforward path.
#[derive(Debug, Clone)]
pub struct Solution {
    /// Coefficients in the skill's kernel basis.
    pub z: Vec<f64>,
    /// Labels of the rows at their bounds (slack below `active_tol` in the row's units),
    /// sorted.
    pub active: Vec<String>,
    /// Rows in the QP.
    pub rows: usize,
}

/// Solve the request's LC-KMP problem with all rows at once (see the module docs).
///
/// `active_tol` decides which rows count as active (slack, after the margin, below it).
///
/// # Errors
/// As [`crate::plan::Planner::plan`] for bad requests; [`PlanError::Qp`] when the
/// solver fails or the rows are infeasible.
pub fn solve(
    skill: &Skill,
    request: &PlanRequest,
    settings: &PlannerSettings,
    solver: Solver,
    active_tol: f64,
) -> Result<Solution, PlanError> {
    let prepared = Problem::new(skill, request, false)?;
    let mut f = Vec::new();
    skill.linear_term(&prepared.desired_mu, &mut f);
    let dense = skill.formulation.constraint_times == ConstraintTimes::Dense;
    let times = if dense {
        skill.dense_times()
    } else {
        skill.grid_times()
    };
    let basis = &skill.basis;
    let r = basis.rank();
    let mut rows: Vec<Row> = Vec::new();
    let mut a_rows: Vec<Vec<f64>> = Vec::new();
    let mut b: Vec<f64> = Vec::new();
    let mut bv = Vec::new();
    for &t in times {
        rows.clear();
        prepared.cons.rows_at(t, &mut rows);
        bv.clear();
        bv.extend(basis.eval(t));
        for row in &rows {
            let mut a = vec![0.0; 3 * r];
            row_from_basis(&row.g, &bv, r, &mut a);
            a_rows.push(a);
            b.push(row.c + margin(settings, dense, row.label.family));
        }
    }
    let z = match solver {
        Solver::ActiveSet => {
            let mut gi = ActiveSetSolver::new(skill.qp(), &f, settings.qp.clone());
            for (a, &c) in a_rows.iter().zip(&b) {
                gi.add_row(a, c);
            }
            gi.solve().map_err(PlanError::Qp)?;
            gi.x().to_vec()
        }
        #[cfg(feature = "cross-check")]
        Solver::InteriorPoint => {
            let a = DMatrix::from_fn(a_rows.len(), 3 * r, |i, j| a_rows[i][j]);
            solve_reference(skill.qp().hessian(), &f, &a, &b, None)
                .map_err(PlanError::Qp)?
                .x
        }
    };
    if z.iter().any(|v| !v.is_finite()) {
        return Err(PlanError::Qp(QpError::SolverFailed(
            "straightforward path: non-finite solution".into(),
        )));
    }
    let active = active_labels(skill, request, settings, &z, active_tol)?;
    Ok(Solution {
        z,
        active,
        rows: b.len(),
    })
}

/// Labels (sorted) of every row, at every constraint time, whose slack after its margin is
/// below `tol` at coefficients `z`: the active set of a solution, whichever path found it.
///
/// # Errors
/// As [`solve`] for bad requests.
pub fn active_labels(
    skill: &Skill,
    request: &PlanRequest,
    settings: &PlannerSettings,
    z: &[f64],
    tol: f64,
) -> Result<Vec<String>, PlanError> {
    let prepared = Problem::new(skill, request, false)?;
    let dense = skill.formulation.constraint_times == ConstraintTimes::Dense;
    let times = if dense {
        skill.dense_times()
    } else {
        skill.grid_times()
    };
    let r = skill.basis.rank();
    let mut rows = Vec::new();
    let mut active = Vec::new();
    for &t in times {
        rows.clear();
        prepared.cons.rows_at(t, &mut rows);
        let eta = eta_from_basis(&skill.basis.eval(t), z, r);
        for row in &rows {
            if row.slack(&eta) - margin(settings, dense, row.label.family) < tol {
                active.push(row.label.to_string());
            }
        }
    }
    active.sort();
    Ok(active)
}

fn margin(settings: &PlannerSettings, dense: bool, family: Family) -> f64 {
    if !dense {
        0.0
    } else if family.unit() == "m" {
        settings.margin_length_m
    } else {
        settings.margin_accel_mps2
    }
}

/// How the fast path's plan compares with the straightforward solution.
#[derive(Debug, Clone)]
pub struct Comparison {
    /// Largest CoM position difference over the dense grid (m).
    pub max_position_difference_m: f64,
    /// Active rows of the straightforward solution missing from the fast one.
    pub missing: Vec<String>,
    /// Active rows of the fast solution that are not active in the straightforward one.
    pub extra: Vec<String>,
}

/// Compare fast coefficients `z_fast` (with its sorted active labels, from
/// [`active_labels`]) against `reference`.
pub fn compare(
    skill: &Skill,
    z_fast: &[f64],
    active_fast: &[String],
    reference: &Solution,
) -> Comparison {
    let basis = &skill.basis;
    let r = basis.rank();
    let mut max: f64 = 0.0;
    for &t in skill.dense_times() {
        let bv = basis.eval(t);
        let a = eta_from_basis(&bv, z_fast, r);
        let b = eta_from_basis(&bv, &reference.z, r);
        for i in 0..3 {
            max = max.max((a[i] - b[i]).abs());
        }
    }
    let missing = reference
        .active
        .iter()
        .filter(|l| active_fast.binary_search(l).is_err())
        .cloned()
        .collect();
    let extra = active_fast
        .iter()
        .filter(|l| reference.active.binary_search(l).is_err())
        .cloned()
        .collect();
    Comparison {
        max_position_difference_m: max,
        missing,
        extra,
    }
}

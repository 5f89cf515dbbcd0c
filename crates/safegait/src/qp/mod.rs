//! Quadratic programming for the planner.
//!
//! Every plan is one strictly convex quadratic program
//!
//! ```text
//! minimise   1/2 x^T H x + f^T x
//! subject to a_i^T x >= b_i      (inequality rows)
//!            e_j^T x  = d_j      (equality rows, optional)
//! ```
//!
//! with a symmetric positive definite Hessian `H` (about 90 variables) and tens to a few
//! thousand dense rows. `H` comes from the learned movement primitive and does not change
//! while the robot walks; only `f` and the rows change from one footstep to the next.
//!
//! # Why a solver of our own
//!
//! These problems are small and dense and share one Hessian, and the planner solves them
//! incrementally: it solves with a few rows, checks a much larger implicit set of
//! constraints itself, adds the violated ones and solves again. A dual active-set method
//! ([`gi`], Goldfarb–Idnani) fits this exactly: it factorises `H` once ([`DenseQp`]), starts
//! from the unconstrained minimiser, and every added row continues from the current
//! dual-feasible state instead of starting over. It can also be warm-started from the
//! active set of the previous footstep. A sparse interior-point method would refactorise a
//! KKT system at every iteration and cannot use either kind of warm start. (Measured on a
//! planner-like problem with n = 90 and 300 rows: 0.3–13 ms for a cold GI solve depending
//! on how many rows end up active, 0.2–1.4 ms warm-started, 40–65 ms for Clarabel.)
//!
//! Clarabel (an interior-point solver) is kept as the straightforward reference
//! (`qp::reference`, feature `cross-check`): the tests compare the active-set solver against it, and
//! [`kkt_residuals`] checks either solution independently of both solvers.

pub mod gi;
pub mod kkt;
#[cfg(feature = "cross-check")]
pub mod reference;

pub use gi::{ActiveSetSolver, DenseQp, GiSettings, GiStatus};
pub use kkt::{KktResiduals, kkt_residuals};
#[cfg(feature = "cross-check")]
pub use reference::{ReferenceSolution, solve_reference};

/// Errors of the QP layer.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum QpError {
    /// The Hessian (or another matrix that must be) is not positive definite.
    #[error("{what} is not positive definite")]
    NotPositiveDefinite {
        /// Which matrix, and where the factorisation broke down.
        what: String,
    },
    /// The Hessian is not symmetric within tolerance.
    #[error("{what} is not symmetric")]
    NotSymmetric {
        /// Which matrix, and the first offending entry pair.
        what: String,
    },
    /// No point satisfies all rows.
    ///
    /// `certificate` lists rows `i` with weights `y_i` (non-negative for inequality rows,
    /// any sign for equality rows) such that `sum_i y_i a_i = 0` while
    /// `sum_i y_i b_i > 0`, which proves that the rows contradict each other: multiplying
    /// each row by its weight and adding gives `0 >= sum_i y_i b_i > 0`. It includes
    /// `violated_row`. The reference solver may return an empty certificate.
    #[error(
        "QP is infeasible: row {violated_row} cannot be satisfied together with the active rows (certificate over {} rows)",
        certificate.len()
    )]
    Infeasible {
        /// The row that was being added when infeasibility was detected.
        violated_row: usize,
        /// Farkas certificate: `(row index, weight)` pairs.
        certificate: Vec<(usize, f64)>,
    },
    /// The iteration limit was reached before every row held.
    #[error("QP solver stopped after {iterations} iterations without converging")]
    MaxIterations {
        /// Iterations performed.
        iterations: usize,
    },
    /// A NaN or infinity in the input.
    #[error("non-finite value in {what}")]
    NonFinite {
        /// Which input held it.
        what: String,
    },
    /// Inputs whose sizes do not fit together.
    #[error("dimension mismatch: {what}")]
    DimensionMismatch {
        /// What was expected and what was given.
        what: String,
    },
    /// The reference solver failed for a reason other than infeasibility.
    #[error("QP solver failed: {0}")]
    SolverFailed(String),
}

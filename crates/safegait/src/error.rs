//! The crate's error: every layer's own error, wrapped from above.
//!
//! Each layer owns its errors (`model::InputError`, `learn::LearnError`, `qp::QpError`,
//! `plan::PlanError`, ...); a low layer never names a high one. [`Error`] is what the
//! crate's top-level functions return, and what the front ends (CLI, Python, C) report.

pub use crate::learn::LearnError;
pub use crate::model::InputError;

/// Anything that can go wrong in the library.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A malformed, inconsistent or physically impossible input.
    #[error(transparent)]
    Input(#[from] InputError),
    /// Learning a skill from demonstrations failed (too few, degenerate, NaN, ...).
    #[error("learning: {0}")]
    Learn(LearnError),
    /// The QP solver failed or the problem is infeasible.
    #[error("QP: {0}")]
    Qp(crate::qp::QpError),
    /// The planner could not produce a plan that satisfies every safety constraint.
    #[error(transparent)]
    Plan(#[from] crate::plan::PlanError),
}

// A variant whose message holds its cause's message has no `source`, so that a report of the
// whole chain (`anyhow`'s `{:#}`) says it once.
impl From<crate::qp::QpError> for Error {
    fn from(e: crate::qp::QpError) -> Self {
        Error::Qp(e)
    }
}

/// Convenience alias used throughout the crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// A learning error keeps its own kind: an input or QP error the learning layer passes on
/// is the crate's input or QP error (same message), anything else is a learning error.
impl From<LearnError> for Error {
    fn from(e: LearnError) -> Self {
        match e {
            LearnError::Input(e) => Error::Input(e),
            LearnError::Qp(e) => Error::Qp(e),
            other => Error::Learn(other),
        }
    }
}

//! Errors of the learning layer.

use crate::model::InputError;
use crate::qp::QpError;

/// Errors while learning a skill.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LearnError {
    /// Fewer demonstrations than the method needs.
    #[error("need at least {needed} demonstrations, got {got}")]
    TooFewDemonstrations { needed: usize, got: usize },
    /// Not enough samples for the requested number of mixture components.
    #[error("GMM with {components} components needs at least {needed} samples, got {got}")]
    TooFewSamples {
        components: usize,
        needed: usize,
        got: usize,
    },
    /// A non-finite value appeared where it must not.
    #[error("non-finite value in {what}")]
    NonFinite { what: String },
    /// A matrix that must be positive definite is not (after regularisation).
    #[error("{what} is not positive definite")]
    NotPositiveDefinite { what: String },
    /// The skill cannot be used (degenerate data, bad hyper-parameters).
    #[error("unusable skill: {0}")]
    Unusable(String),
    /// A learning input is malformed or inconsistent (robot, demonstrations, settings).
    #[error(transparent)]
    Input(#[from] InputError),
    /// The KMP Hessian could not be factorised.
    #[error("QP: {0}")]
    Qp(QpError),
}

// Each error's message already holds its cause's: no `source`, so that a report of the whole
// chain (`anyhow`'s `{:#}`) says it once.
impl From<QpError> for LearnError {
    fn from(e: QpError) -> Self {
        LearnError::Qp(e)
    }
}

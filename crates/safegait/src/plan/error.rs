//! Why no valid plan is returned.

use crate::constraints::diagnose::Infeasibility;
use crate::model::InputError;
use crate::qp::QpError;

use super::report::PlanReport;
#[cfg(doc)]
use super::settings::PlannerSettings;
use super::two_step::Plan;

/// Why no valid plan is returned.
#[derive(Debug, thiserror::Error)]
pub enum PlanError {
    /// A request input is invalid (footholds out of reach, NaN state, ...).
    #[error("{0}")]
    Input(InputError),
    /// The request cannot be planned: the step, phase, time and constraint family that
    /// cannot be met, from a phase-one check of the request (reach, rise, crossing feet, a
    /// state that is not capturable) or from the QP's Farkas certificate (the row that
    /// cannot be met and the rows that prevent it). See [`crate::constraints::diagnose`].
    #[error("infeasible: {0}")]
    Infeasible(Box<Infeasibility>),
    /// The current state cannot be kept: the plan would have to start elsewhere, because
    /// the state violates the constraints at t = 0 (it is not capturable as modelled).
    #[error("the current state is not capturable: the closest safe plan starts {error_m:.4} m away from it; binding at t = 0: {}", binding.join("; "))]
    NotCapturable {
        /// Position distance between the state and the plan at t = 0 (m).
        error_m: f64,
        /// Rows active near t = 0; first, for a projected state
        /// ([`PlannerSettings::project_uncapturable_state`]), the DCM rows that needed the
        /// velocity change, each with the DCM shift it took.
        binding: Vec<String>,
        /// The plan that was found.
        plan: Box<Plan>,
    },
    /// The plan violates a constraint beyond tolerance (returned for inspection only).
    #[error("unsafe plan: {} violated by {:.3e} ({} formulation)", report.violation_worst.map(|l| l.to_string()).as_deref().unwrap_or("a constraint"), report.violation_max_dense, report.formulation)]
    Unsafe {
        /// The violation report.
        report: Box<PlanReport>,
        /// The plan.
        plan: Box<Plan>,
    },
    /// The QP solver failed.
    #[error("QP solver: {0}")]
    Qp(QpError),
}

impl From<InputError> for PlanError {
    fn from(e: InputError) -> Self {
        PlanError::Input(e)
    }
}

//! LC-KMP as a [`Generator`]: a learned skill plans the two steps (Sections IV-VI); a
//! verified plan that cannot start at the requested state is returned as the closest safe
//! plan ([`Outcome::NotCapturable`]).

use std::sync::Arc;

use crate::learn::Skill;
use crate::model::PlanRequest;

use super::error::PlanError;
use super::generator::{Generated, Generator, GeneratorError, Outcome, SolveStats, Verification};
use super::settings::PlannerSettings;
use super::two_step::Plan;

/// The project's planner behind the [`Generator`] interface.
#[derive(Debug, Clone)]
pub struct LcKmp {
    skill: Arc<Skill>,
    settings: PlannerSettings,
}

impl LcKmp {
    /// A generator planning with `skill` and default settings.
    pub fn new(skill: Arc<Skill>) -> Self {
        Self::with_settings(skill, PlannerSettings::default())
    }

    /// A generator planning with `skill` and `settings`.
    pub fn with_settings(skill: Arc<Skill>, settings: PlannerSettings) -> Self {
        LcKmp { skill, settings }
    }

    /// The skill.
    pub fn skill(&self) -> &Arc<Skill> {
        &self.skill
    }
}

/// A plan as a generator's answer, with the planner's own verification.
fn generated(plan: Plan, outcome: Outcome) -> Generated {
    let r = &plan.report;
    let report = Verification {
        verified: r.verified,
        violation_max_grid: r.violation_max_grid,
        violation_max_dense: r.violation_max_dense,
        cop_outside_support_max_m: r.cop_outside_support_max_m,
        desired_point_error_max_m: r.desired_point_error_max_m,
        plan_ms: r.timing_ms.plan,
    };
    let stats = SolveStats {
        variables: r.qp.variables,
        candidate_rows: r.qp.rows,
        rows_in_qp: r.qp.rows,
        active: r.qp.active,
        qp_solves: r.qp.rounds,
        qp_iterations: r.qp.iterations,
        ..SolveStats::default()
    };
    let desired = plan.desired.iter().map(|d| (d.t, d.eta)).collect();
    let footholds = plan.footholds;
    Generated {
        trajectory: Arc::new(plan),
        footholds,
        outcome,
        report: Some(report),
        desired,
        stats,
    }
}

impl Generator for LcKmp {
    fn name(&self) -> &str {
        "lc-kmp"
    }

    fn plans_through_state_at(&self) -> bool {
        true
    }

    fn plan(&self, request: &PlanRequest) -> Result<Generated, GeneratorError> {
        match self.skill.plan_with(request, &self.settings) {
            Ok(plan) => Ok(generated(plan, Outcome::Planned)),
            Err(PlanError::NotCapturable {
                error_m,
                binding,
                plan,
            }) if plan.report.verified => Ok(generated(
                *plan,
                Outcome::NotCapturable { error_m, binding },
            )),
            Err(e) => Err(e.into()),
        }
    }

    fn learn_ms(&self) -> f64 {
        self.skill.learn_ms()
    }
}

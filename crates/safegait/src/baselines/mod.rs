//! Baseline walking generators of the paper's comparisons (Sections VII-C and VII-E2), side by
//! side with LC-KMP, behind one interface a receding-horizon walker can call.
//!
//! | name           | method                                                         | module |
//! |----------------|----------------------------------------------------------------|--------|
//! | `vanilla_lmpc` | robust 3-D linear MPC, Brasseur et al. 2015 (paper ref. [43])   | [`lmpc`] |
//! | `lmpc_safe`    | the same with passive safety, Pajon & Wieber 2019 (ref. [9])    | [`lmpc`] |
//! | `nmpc_sqp`     | NMPC with the nonlinear CoP of the variable-height model, solved by SQP, Ding et al. 2019 (ref. [44]), with the terminal conditions (36), (41), (44) | [`nmpc`] |
//! | `lqr_dcm`      | time-varying DCM with an LQR on the DCM error, Hopkins, Hong & Leonessa 2014 (ref. [30]) | [`lqr_dcm`] |
//! | `lc_kmp`       | the project's planner ([`crate::plan`])                      | [`LcKmp`] |
//!
//! # The walker-facing interface
//!
//! Every generator implements [`Generator`]: given a [`PlanRequest`] (the three footholds,
//! the support side, optionally the robot's current state and per-foothold CoM heights) it
//! returns a [`GeneratedPlan`] whose [`Trajectory`] can be evaluated at any `t in [0, 2T]`
//! (the full 9-D state `eta(t)`, world frame). This is the same request type the LC-KMP
//! planner takes, so a receding-horizon walker drives any method the same way: at the start
//! of each step it builds the request from the measured state and the next three footholds,
//! calls [`Generator::plan`], and samples [`Trajectory::eval`] until the next step starts.
//! Generators hold only footstep-independent precomputation (condensed prediction matrices,
//! Hessian factorisations) and are `Send + Sync`, so one instance serves a whole walk.
//!
//! # Judging
//!
//! [`evaluate`] applies the same checks to every method's trajectory: zero-step
//! capturability over the second single support (the true DCM, with omega of eq. 8, inside
//! the zero-step region of eq. 22) and the DCM errors of Tables III/IV. [`compare`] runs
//! everything for a task, times it and writes the tables and figures. [`walking`] puts any
//! [`Generator`] behind the walk's [`WalkingGenerator`](crate::walk::WalkingGenerator) and
//! runs the brake and robust tasks of Section VII-E2 (Fig. 16) in the simulation.

pub mod evaluate;
pub mod lmpc;
pub mod lqr_dcm;
pub mod mpc;
pub mod nmpc;
pub mod trajectory;
pub mod walking;

use std::fmt;
use std::sync::Arc;

use serde::Serialize;

use crate::learn::skill::Skill;
use crate::model::InputError;
use crate::model::footholds::Footholds;
use crate::model::robot::Robot;
use crate::model::state::Eta;
use crate::plan::desired::desired_points_with_heights;
use crate::plan::{PlanError, PlanRequest};
use crate::qp::QpError;

pub use evaluate::{Evaluation, Safety, evaluate};
pub use lmpc::{Lmpc, LmpcConfig};
pub use lqr_dcm::{LqrDcm, LqrDcmConfig};
pub use mpc::{Horizon, MpcWeights};
pub use nmpc::{Nmpc, NmpcConfig};
pub use trajectory::{PiecewiseJerk, PlanTrajectory, SampledTrajectory, Trajectory};
pub use walking::{BaselineWalking, WalkComparison, compare_walks};

/// The methods of the comparison, named as in `safegait compare --json`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// LC-KMP, the project's planner.
    LcKmp,
    /// Robust 3-D linear MPC without passive safety (ref. [43]).
    VanillaLmpc,
    /// Linear MPC with 3-D zero-step capturability at the end of the horizon (ref. [9]).
    LmpcSafe,
    /// Nonlinear MPC by SQP with the terminal conditions (36), (41), (44) (ref. [44]).
    NmpcSqp,
    /// Time-varying DCM with LQR (ref. [30]).
    LqrDcm,
}

impl Method {
    /// All methods, in table order.
    pub const ALL: [Method; 5] = [
        Method::VanillaLmpc,
        Method::LmpcSafe,
        Method::NmpcSqp,
        Method::LqrDcm,
        Method::LcKmp,
    ];

    /// The JSON key (`lc_kmp`, `vanilla_lmpc`, `lmpc_safe`, `nmpc_sqp`, `lqr_dcm`).
    pub fn key(self) -> &'static str {
        match self {
            Method::LcKmp => "lc_kmp",
            Method::VanillaLmpc => "vanilla_lmpc",
            Method::LmpcSafe => "lmpc_safe",
            Method::NmpcSqp => "nmpc_sqp",
            Method::LqrDcm => "lqr_dcm",
        }
    }

    /// Human-readable name with the paper's reference number.
    pub fn label(self) -> &'static str {
        match self {
            Method::LcKmp => "LC-KMP (ours)",
            Method::VanillaLmpc => "vanilla LMPC [43]",
            Method::LmpcSafe => "LMPC [9]",
            Method::NmpcSqp => "NMPC [44]",
            Method::LqrDcm => "LQR-DCM [30]",
        }
    }

    /// The solver column of Table V.
    pub fn solver(self) -> &'static str {
        match self {
            Method::LcKmp | Method::VanillaLmpc | Method::LmpcSafe => "QP",
            Method::NmpcSqp => "SQP",
            Method::LqrDcm => "LQR (Riccati)",
        }
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.key())
    }
}

/// Why a baseline produced no trajectory.
#[derive(Debug, thiserror::Error)]
pub enum BaselineError {
    /// The request is invalid (unreachable footholds, non-finite state, bad heights).
    #[error("{0}")]
    Input(#[from] InputError),
    /// A QP of the method failed (infeasible constraints, iteration limit).
    #[error("{method}: QP failed: {source}")]
    Qp {
        /// Which method.
        method: Method,
        /// The solver's error.
        #[source]
        source: QpError,
    },
    /// The SQP did not converge within its iteration limit.
    #[error(
        "{method}: SQP did not converge in {iterations} iterations (step {step:.3e}, constraint violation {violation:.3e})"
    )]
    NotConverged {
        /// Which method.
        method: Method,
        /// Iterations performed.
        iterations: usize,
        /// Size of the last step (infinity norm of the jerk change, m/s^3).
        step: f64,
        /// Largest violation of a nonlinear constraint at the last iterate.
        violation: f64,
    },
    /// A quantity became non-finite (e.g. the Riccati equation for omega diverged).
    #[error("{method}: non-finite {what}")]
    NonFinite {
        /// Which method.
        method: Method,
        /// What.
        what: String,
    },
    /// The LC-KMP planner failed.
    #[error("lc_kmp: {0}")]
    Plan(#[from] PlanError),
    /// Drawing a figure failed.
    #[error("plot: {0}")]
    Plot(String),
    /// Learning the LC-KMP skill failed.
    #[error("lc_kmp: {0}")]
    Learn(#[from] crate::learn::LearnError),
}

/// Counters of one solve (what the method spent its time on).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct SolveStats {
    /// Decision variables.
    pub variables: usize,
    /// Inequality rows of the (last) QP, including those never added lazily.
    pub candidate_rows: usize,
    /// Inequality rows that entered the (last) QP.
    pub rows_in_qp: usize,
    /// Equality rows.
    pub equalities: usize,
    /// Rows active at the solution.
    pub active: usize,
    /// QPs solved (1 for the linear MPCs, one per SQP iteration).
    pub qp_solves: usize,
    /// Goldfarb-Idnani iterations, summed over all QPs.
    pub qp_iterations: usize,
    /// SQP iterations (NMPC only).
    pub sqp_iterations: Option<usize>,
    /// Largest KKT residual of the final QP (NMPC only).
    pub kkt_final_qp: Option<f64>,
    /// Largest KKT residual of the nonlinear problem at the solution (NMPC only).
    pub kkt_nonlinear: Option<f64>,
}

/// What a generator returns: a trajectory over `[0, 2T]` and how it was obtained.
#[derive(Debug, Clone)]
pub struct GeneratedPlan {
    /// The method.
    pub method: Method,
    /// The footholds planned on (world frame).
    pub footholds: Footholds,
    /// The CoM trajectory (world frame), evaluable at any `t in [0, 2T]`.
    pub trajectory: Arc<dyn Trajectory>,
    /// Solver counters.
    pub stats: SolveStats,
}

/// A walking generator: footholds and current state in, a two-step CoM trajectory out.
pub trait Generator: Send + Sync {
    /// Which method this is.
    fn method(&self) -> Method;

    /// Plan two steps for `request` (world frame). `request.initial_state` is the robot's
    /// current state; without it the plan starts from the first desired point of Section
    /// VI (eqs. 35-43), the state LC-KMP starts from.
    fn plan(&self, request: &PlanRequest) -> Result<GeneratedPlan, BaselineError>;
}

/// LC-KMP behind the [`Generator`] interface (the project's planner, unchanged).
#[derive(Debug)]
pub struct LcKmp {
    skill: Skill,
}

impl LcKmp {
    /// Wrap a learned skill.
    pub fn new(skill: Skill) -> Self {
        LcKmp { skill }
    }

    /// The skill.
    pub fn skill(&self) -> &Skill {
        &self.skill
    }
}

impl Generator for LcKmp {
    fn method(&self) -> Method {
        Method::LcKmp
    }

    fn plan(&self, request: &PlanRequest) -> Result<GeneratedPlan, BaselineError> {
        let plan = self.skill.plan(request)?;
        let stats = SolveStats {
            variables: plan.report.qp.variables,
            candidate_rows: plan.report.qp.rows,
            rows_in_qp: plan.report.qp.rows,
            active: plan.report.qp.active,
            qp_solves: plan.report.qp.rounds,
            qp_iterations: plan.report.qp.iterations,
            ..SolveStats::default()
        };
        Ok(GeneratedPlan {
            method: Method::LcKmp,
            footholds: plan.footholds,
            trajectory: Arc::new(PlanTrajectory::new(plan)),
            stats,
        })
    }
}

/// What every baseline derives from a request: the checked footholds, the nominal CoM
/// heights over them and the initial state.
#[derive(Debug, Clone, Copy)]
pub struct Prepared {
    /// The footholds (checked reachable).
    pub footholds: Footholds,
    /// Nominal CoM height above `previous`, `current`, `next` (m).
    pub heights: [f64; 3],
    /// State at `t = 0` (world frame).
    pub initial: Eta,
    /// The four desired points of Section VI (world frame), the first replaced by the
    /// current state when one is given.
    pub desired: [crate::plan::desired::DesiredPoint; 4],
}

impl Prepared {
    /// Validate a request the way the LC-KMP planner does and derive the initial state.
    pub fn from_request(robot: &Robot, request: &PlanRequest) -> Result<Prepared, InputError> {
        let footholds = request.footholds;
        footholds.check_reachable(robot)?;
        let heights = request.checked_heights(robot)?;
        let desired =
            desired_points_with_heights(robot, &footholds, heights, request.initial_state.as_ref());
        Ok(Prepared {
            footholds,
            heights,
            initial: desired[0].eta,
            desired,
        })
    }
}

/// Weights of the three footholds `[previous, current, next]` in the support at time `t`:
/// the support foot in single support; in double support the weight moves linearly from one
/// foot to the other across the phase (the 1st DS is the second half of the transfer from
/// `previous` to `current`). This is the interpolation of
/// [`Constraints::support_height`](crate::constraints::Constraints::support_height), which
/// the true omega of eq. (8) uses; the baselines use it for their CoP/CMP and height
/// references so that those agree with how every method is judged.
pub(crate) fn support_weights(phases: &crate::constraints::PhaseTimes, t: f64) -> [f64; 3] {
    use crate::constraints::Phase;
    let phase = phases.phase_at(t);
    let span = phases.span(phase);
    let s = ((t - span.min) / span.width().max(1e-12)).clamp(0.0, 1.0);
    match phase {
        Phase::Ss1 => [0.0, 1.0, 0.0],
        Phase::Ss2 => [0.0, 0.0, 1.0],
        Phase::Ds1 => {
            let w = 0.5 + 0.5 * s;
            [1.0 - w, w, 0.0]
        }
        Phase::Ds2 => [0.0, 1.0 - s, s],
    }
}

/// `sum_j w_j v_j` over the three footholds.
pub(crate) fn mix(w: [f64; 3], v: [f64; 3]) -> f64 {
    w[0] * v[0] + w[1] * v[1] + w[2] * v[2]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::constraints::{ConstraintSpec, Constraints, PhaseTimes};
    use crate::model::footholds::Task;

    #[test]
    fn support_weights_reproduce_the_support_height_of_eq_8() {
        let robot = Robot::walker2();
        let f = Task::Task2.footholds(&robot);
        let cons = Constraints::new(&robot, &f, ConstraintSpec::paper());
        let phases = PhaseTimes::of(&robot);
        for k in 0..=1400 {
            let t = k as f64 * 0.001;
            let w = support_weights(&phases, t);
            assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-15);
            let z = mix(w, [f.previous.z, f.current.z, f.next.z]);
            assert!((z - cons.support_height(t)).abs() < 1e-15, "t={t}");
        }
    }
}

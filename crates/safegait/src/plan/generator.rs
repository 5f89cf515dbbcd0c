//! One interface for every walking generator: LC-KMP ([`LcKmp`](super::LcKmp)) and each
//! baseline of the paper's comparisons implement [`Generator`], and return a
//! [`Trajectory`].
//!
//! A generator is built for one robot (with its step timing) and answers a
//! [`PlanRequest`] — the three footholds `d^{i-1}, d^i, d^{i+1}` with the support side,
//! optionally the robot's current state and the nominal CoM heights, world frame — with a
//! two-step CoM trajectory over `[0, 2T]` and, optionally, its own verification. Where a
//! generator gives none, the caller checks the trajectory against the rows of Section IV
//! with [`verify_trajectory`](super::verify::verify_trajectory), so every method is measured
//! alike. The walk ([`crate::walk`]) drives any generator this way.
//!
//! ```no_run
//! use std::sync::Arc;
//! use safegait::model::{Eta, PlanRequest, Robot};
//! use safegait::plan::generator::{Generated, Generator, GeneratorError, Trajectory};
//! use safegait::walk::{GeneratorSet, Mode, Overrides, Scenario, Walker};
//!
//! /// Stand still over the middle of the current foot (a toy generator).
//! #[derive(Debug)]
//! struct Still(Eta, f64);
//! impl Trajectory for Still {
//!     fn duration(&self) -> f64 { self.1 }
//!     fn eval(&self, _t: f64) -> Eta { self.0 }
//! }
//! struct StandStill(Robot);
//! impl Generator for StandStill {
//!     fn name(&self) -> &str { "stand-still" }
//!     fn plan(&self, req: &PlanRequest) -> Result<Generated, GeneratorError> {
//!         let mut e = Eta::zeros();
//!         let d = req.footholds.current;
//!         e[0] = d.x; e[1] = d.y; e[2] = d.z + self.0.nominal_com_height_m;
//!         let trajectory = Arc::new(Still(e, 2.0 * self.0.step_time_s));
//!         Ok(Generated::new(trajectory, req.footholds))
//!     }
//! }
//! let scenario = Scenario::resolve("stairs", &Overrides::default())?;
//! let generators = GeneratorSet::build(&scenario, "stand-still", |robot| {
//!     Ok(Box::new(StandStill(robot.clone())))
//! })?;
//! let result = Walker::new(&scenario, &generators, Mode::ClosedLoop, false)?.finish();
//! println!("fell: {}", result.summary.fell);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::fmt::Debug;
use std::sync::Arc;

use serde::Serialize;

use crate::model::{Eta, Footholds, PlanRequest};

use super::error::PlanError;
use super::two_step::Plan;

/// A CoM trajectory over `[0, duration]`, evaluable at any time (clamped to the interval).
/// A walk evaluates it at every control tick (1 kHz).
pub trait Trajectory: Debug + Send + Sync {
    /// Length of the trajectory (s); `2T` for a two-step plan.
    fn duration(&self) -> f64;

    /// `eta(t) = [c_x c_y c_z dc_x dc_y dc_z ddc_x ddc_y ddc_z]` (m, m/s, m/s^2) at time
    /// `t` (world frame; clamped to `[0, duration]`).
    fn eval(&self, t: f64) -> Eta;

    /// [`Trajectory::eval`] into a caller's array (implementations that can evaluate
    /// without allocating override it).
    fn eval_into(&self, t: f64, out: &mut [f64; 9]) {
        out.copy_from_slice(self.eval(t).as_slice());
    }
}

impl Trajectory for Plan {
    fn duration(&self) -> f64 {
        Plan::duration(self)
    }

    fn eval(&self, t: f64) -> Eta {
        Plan::eval(self, t)
    }

    fn eval_into(&self, t: f64, out: &mut [f64; 9]) {
        Plan::eval_into(self, t, out)
    }
}

/// Whether the plan starts at the state it was asked to start from.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// A verified plan that starts at the given state.
    Planned,
    /// The state could not be kept (`PlanError::NotCapturable`): the closest safe plan is
    /// returned, and whoever executes it absorbs the gap at its start.
    NotCapturable {
        /// Distance between the state and the plan at t = 0 (m).
        error_m: f64,
        /// Rows binding near t = 0.
        binding: Vec<String>,
    },
}

/// A trajectory's check against the rows of Section IV (the planner's measures, Section
/// VII): a generator's own, or [`verify_trajectory`](super::verify::verify_trajectory)'s.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Verification {
    /// No row violated beyond the tolerances (grid 1e-9, dense 1e-6).
    pub verified: bool,
    /// Largest row violation at the rows' own times (row units).
    pub violation_max_grid: f64,
    /// Largest row violation on the dense 1 ms grid (row units).
    pub violation_max_dense: f64,
    /// Largest distance of the implied CoP (eq. 7) outside the support polygon (m).
    pub cop_outside_support_max_m: f64,
    /// Largest desired-point position error (m); 0 for generators without desired points.
    pub desired_point_error_max_m: f64,
    /// Wall-clock planning time (ms).
    pub plan_ms: f64,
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
    /// QPs solved (1 for the linear MPCs, one per SQP iteration or row-generation round).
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

/// A generator's answer.
#[derive(Debug, Clone)]
pub struct Generated {
    /// The CoM trajectory (world frame) over `[0, 2T]`.
    pub trajectory: Arc<dyn Trajectory>,
    /// The footholds planned on (world frame).
    pub footholds: Footholds,
    /// Whether the requested state could be kept.
    pub outcome: Outcome,
    /// The generator's own verification; `None`: the caller runs
    /// [`verify_trajectory`](super::verify::verify_trajectory).
    pub report: Option<Verification>,
    /// Desired points `(t, eta)` (world frame), for plots; may be empty.
    pub desired: Vec<(f64, Eta)>,
    /// Solver counters.
    pub stats: SolveStats,
}

impl Generated {
    /// A trajectory with nothing else: planned, to be verified by the caller.
    pub fn new(trajectory: Arc<dyn Trajectory>, footholds: Footholds) -> Self {
        Generated {
            trajectory,
            footholds,
            outcome: Outcome::Planned,
            report: None,
            desired: Vec::new(),
            stats: SolveStats::default(),
        }
    }
}

/// Why a generator has no plan.
#[derive(Debug, thiserror::Error)]
pub enum GeneratorError {
    /// The LC-KMP planner failed.
    #[error(transparent)]
    Plan(#[from] PlanError),
    /// Another generator failed.
    #[error("{generator}: {message}")]
    Other {
        /// Generator name.
        generator: String,
        /// What went wrong.
        message: String,
    },
}

/// A walking generator: footholds and current state in, a two-step CoM trajectory out
/// (see the module documentation). Built for one robot and step timing; holds only
/// footstep-independent precomputation, so one instance serves a whole walk.
pub trait Generator: Send + Sync {
    /// Name in reports (`lc-kmp`, `vanilla_lmpc`, `lmpc_safe`, `nmpc_sqp`, `lqr_dcm`, ...).
    fn name(&self) -> &str;

    /// Plan two steps for `request` (world frame). `request.initial_state` is the robot's
    /// current state; without it the plan starts from the first desired point of Section
    /// VI (eqs. 35-43).
    fn plan(&self, request: &PlanRequest) -> Result<Generated, GeneratorError>;

    /// Whether [`PlanRequest::state_at`] is honoured (the plan passes through a state inside
    /// the window, with rows from its time on). A generator that cannot is never asked
    /// with one (the walk's replan after a touchdown is then not made).
    fn plans_through_state_at(&self) -> bool {
        false
    }

    /// Time spent learning or precomputing before the first plan (ms).
    fn learn_ms(&self) -> f64 {
        0.0
    }
}

//! The walking generator behind the receding horizon, as a trait, so that the closed-loop
//! runner ([`super::runner`]) can be driven by another generator than LC-KMP (e.g. the
//! linear / nonlinear MPC or LQR-DCM baselines of the paper's Table V).
//!
//! At the start of every step cycle the runner asks its [`WalkingGenerator`] for a
//! two-step reference from the robot's current state ([`CycleRequest`]: the three
//! footholds `d^{i-1}, d^i, d^{i+1}` of Section IV-C, the state, the step timing and the
//! footholds that follow, for generators with a longer horizon). The answer is a
//! [`Trajectory`] — anything that evaluates `eta(t)` (eq. 9's state vector, 9 values:
//! position, velocity, acceleration) at a local time `t in [0, 2T]` — with, optionally,
//! the generator's own verification report and desired points.
//!
//! Everything is expressed in the *plan frame* of [`super::horizon`]: the world frame
//! shifted down by the current foothold's height (`CycleRequest::z_offset`); the runner
//! shifts back. When a generator gives no report, the runner checks the trajectory itself
//! against the same rows as LC-KMP ([`verify_trajectory`]: every row of Section IV at the
//! reference times and on the 1 ms grid, and the implied CoP of eq. 7 against the support
//! polygon), so walks of different generators are measured alike.
//!
//! [`super::horizon::SkillBank`] (LC-KMP, one learned skill per step timing) is the
//! default implementation.
//!
//! ```no_run
//! use std::sync::Arc;
//! use safegait::plan::generator::{CycleRequest, Generated, GeneratorError, Trajectory, WalkingGenerator};
//! use safegait::walk::{Mode, Overrides, Outcome, Scenario, Walker};
//! use safegait::model::state::Eta;
//!
//! /// Stand still over the middle of the current foot (a toy generator).
//! #[derive(Debug)]
//! struct Still(Eta);
//! impl Trajectory for Still {
//!     fn eval(&self, _t: f64) -> Eta { self.0 }
//! }
//! struct StandStill;
//! impl WalkingGenerator for StandStill {
//!     fn name(&self) -> &str { "stand-still" }
//!     fn plan(&self, req: &CycleRequest<'_>) -> Result<Generated, GeneratorError> {
//!         let mut e = Eta::zeros();
//!         let d = req.request.footholds.current;
//!         e[0] = d.x; e[1] = d.y; e[2] = d.z + req.robot.nominal_com_height_m;
//!         Ok(Generated::new(Arc::new(Still(e))))
//!     }
//! }
//! let scenario = Scenario::resolve("stairs", &Overrides::default())?;
//! let result = Walker::new(&scenario, &StandStill, Mode::ClosedLoop, false)?.finish();
//! println!("fell: {}", result.summary.fell);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::fmt::Debug;
use std::sync::Arc;

use crate::constraints::Constraints;
use crate::model::robot::Robot;
use crate::model::state::Eta;
use crate::plan::{Plan, PlanError, PlanRequest, PlannerSettings};

use crate::walk::footsteps::{Foothold, StepTiming};
use crate::walk::horizon::Outcome;

/// A reference trajectory of one cycle: `eta(t)` at local time `t` (s, `0 <= t <= 2T`),
/// plan frame. The runner evaluates it at every control tick (1 kHz).
pub trait Trajectory: Debug + Send + Sync {
    /// `[c_x c_y c_z dc_x dc_y dc_z ddc_x ddc_y ddc_z]` (m, m/s, m/s^2) at local time `t`.
    fn eval(&self, t: f64) -> Eta;
}

impl Trajectory for Plan {
    fn eval(&self, t: f64) -> Eta {
        Plan::eval(self, t)
    }
}

/// What a generator is asked at the start of cycle `cycle`.
#[derive(Debug, Clone)]
pub struct CycleRequest<'a> {
    /// Cycle number k: the plan covers footholds k, k+1, k+2.
    pub cycle: usize,
    /// The robot, with this cycle's step time T and double-support ratio.
    pub robot: &'a Robot,
    /// The step timing of the cycle (that of the step landing on foothold k+2).
    pub timing: StepTiming,
    /// Footholds `d^{i-1}, d^i, d^{i+1}` with the support side, the state to start from
    /// (`None` only for the first cycle of a walk that starts in the nominal gait) and the
    /// nominal CoM heights above the three footholds (eqs. 42-44), all in the plan frame.
    pub request: PlanRequest,
    /// Footholds after `d^{i+1}` (world frame; subtract `z_offset` for the plan frame).
    pub upcoming: &'a [Foothold],
    /// World z of the plan frame's origin (the current foothold's height, m).
    pub z_offset: f64,
    /// This plan is executed to `2T` and must end at rest over `d^{i+1}` (last plan or brake).
    pub final_plan: bool,
}

/// A generator's verification of its trajectory (the planner's measures, Section VII).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct CycleReport {
    /// No row violated beyond the tolerances (grid 1e-9, dense 1e-6 for LC-KMP).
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

/// A generator's answer.
#[derive(Debug, Clone)]
pub struct Generated {
    /// The reference (plan frame).
    pub trajectory: Arc<dyn Trajectory>,
    /// Whether the requested state could be kept.
    pub outcome: Outcome,
    /// The rows and regions of the plan (plan frame); `None`: built by the runner with
    /// [`Constraints::new`] for the cycle's robot and footholds and the scenario's spec.
    pub constraints: Option<Constraints>,
    /// The generator's own verification; `None`: the runner runs [`verify_trajectory`].
    pub report: Option<CycleReport>,
    /// Desired points `(t, eta)` (plan frame), for plots; may be empty.
    pub desired: Vec<(f64, Eta)>,
    /// The LC-KMP plan, when the generator is LC-KMP.
    pub lckmp: Option<Arc<Plan>>,
}

impl Generated {
    /// A trajectory with nothing else: planned, verified by the runner.
    pub fn new(trajectory: Arc<dyn Trajectory>) -> Self {
        Generated {
            trajectory,
            outcome: Outcome::Planned,
            constraints: None,
            report: None,
            desired: Vec::new(),
            lckmp: None,
        }
    }
}

/// Why a generator has no plan for a cycle.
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

/// A walking generator: plans two steps from the current state (see the module docs).
pub trait WalkingGenerator: Sync {
    /// Name in reports (`lc-kmp` for the default).
    fn name(&self) -> &str;
    /// Plan one cycle.
    fn plan(&self, request: &CycleRequest<'_>) -> Result<Generated, GeneratorError>;
    /// Time spent learning before the walk (ms).
    fn learn_ms(&self) -> f64 {
        0.0
    }
    /// Number of learned skills (LC-KMP: one per step timing).
    fn skills(&self) -> usize {
        0
    }
}

/// Check `trajectory` against every row of `constraints` (Section IV: eqs. 19-28 and the
/// CoP rows of the formulation) at the times `0, grid_dt, ..., 2T` and on the dense grid
/// `0, dense_dt, ..., 2T`, and its implied CoP `p = c - ddc / omega^2` (eq. 7, omega of
/// eq. 8) against the support polygon of each phase on the dense grid. `verified` uses the
/// planner's tolerances ([`PlannerSettings`]: 1e-9 on the grid, 1e-6 dense).
pub fn verify_trajectory(
    constraints: &Constraints,
    trajectory: &dyn Trajectory,
    grid_dt: f64,
    dense_dt: f64,
    plan_ms: f64,
) -> CycleReport {
    let end = constraints.phases.end();
    let mut rows = Vec::new();
    let worst = |t: f64, rows: &mut Vec<_>| -> (f64, f64) {
        let eta = trajectory.eval(t);
        rows.clear();
        constraints.rows_at(t, rows);
        let v = rows
            .iter()
            .map(|r: &crate::constraints::Row| r.violation(&eta))
            .fold(0.0, f64::max);
        let w2 = constraints.true_omega(t, &eta).powi(2);
        let p = nalgebra::Vector2::new(eta[0] - eta[6] / w2, eta[1] - eta[7] / w2);
        let cop = if p.iter().all(|x| x.is_finite()) {
            constraints.support_polygon(t).max_violation(p).max(0.0)
        } else {
            f64::INFINITY
        };
        (if v.is_nan() { f64::INFINITY } else { v }, cop)
    };
    let times = |dt: f64| {
        let n = (end / dt).round() as usize;
        (0..=n).map(move |i| (i as f64 * dt).min(end))
    };
    let grid = times(grid_dt)
        .map(|t| worst(t, &mut rows).0)
        .fold(0.0, f64::max);
    let (mut dense, mut cop) = (0.0f64, 0.0f64);
    for t in times(dense_dt) {
        let (v, c) = worst(t, &mut rows);
        dense = dense.max(v);
        cop = cop.max(c);
    }
    let s = PlannerSettings::default();
    CycleReport {
        verified: grid <= s.constraint_tol && dense <= s.verify_tol,
        violation_max_grid: grid,
        violation_max_dense: dense,
        cop_outside_support_max_m: cop,
        desired_point_error_max_m: 0.0,
        plan_ms,
    }
}

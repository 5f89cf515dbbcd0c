//! The receding horizon (paper Section IV-C: "we plan the CoM motion over the current step
//! and the next step at the beginning of each step cycle"; docs/method.md section 13).
//!
//! Cycle `k` plans two steps on footholds `(k, k+1, k+2)` from the robot's state at the
//! start of the cycle (mid double support): in closed loop the simulated state, in open
//! loop the previous plan's state at `T`. The first step (`T` seconds) is executed, then
//! cycle `k+1` is planned. The last plan, or the first plan after a brake, is executed to
//! `2T`: it ends at rest over its `next` foothold, on one foot (footnote 3).
//!
//! The plans come from the scenario's [`GeneratorSet`] (one generator per step timing);
//! LC-KMP is the default. Everything here is in the world frame: the planner's own frame
//! handles where the ground is.

use nalgebra::{Vector2, Vector3};

use crate::constraints::{ConstraintSpec, Constraints, Phase};
use crate::model::{Eta, Footholds, InputError, Interval, PlanRequest, Robot, TimedState, vhip};
use crate::plan::{
    GeneratorError, Outcome, PlanError, SolveStats, Trajectory, Verification, verify_trajectory,
};

use super::footsteps::Foothold;
use super::generators::GeneratorSet;
use super::scenario::TICK_S;

/// One plan of the walk (world frame).
#[derive(Debug, Clone)]
pub struct CyclePlan {
    /// The reference trajectory.
    pub trajectory: std::sync::Arc<dyn Trajectory>,
    /// Rows, regions and phases of the plan.
    pub constraints: Constraints,
    /// Footholds `d^{i-1}, d^i, d^{i+1}` and the support side.
    pub footholds: Footholds,
    /// Verification of the plan (the planner's report for LC-KMP, else the runner's).
    pub report: Verification,
    /// What solving took (rows, active rows, QP iterations), as the generator reported it.
    pub stats: SolveStats,
    /// Desired points `(t, eta)`.
    pub desired: Vec<(f64, Eta)>,
    /// Cycle number k (plans footholds k, k+1, k+2).
    pub cycle: usize,
    /// Start time in the walk (s).
    pub start_s: f64,
    /// Start tick (ms).
    pub start_tick: u64,
    /// Step duration T of this plan (s).
    pub step_time_s: f64,
    /// Ticks in one step, `T / 1 ms`.
    pub step_ticks: u64,
    /// Executed to `2T` (last plan or brake).
    pub final_plan: bool,
    /// How planning went.
    pub outcome: Outcome,
    /// The state the plan was asked to start from.
    pub requested_state: Option<Eta>,
    /// The state inside the window the plan was asked to pass through (a replan after a
    /// touchdown, docs/method.md section 15); `requested_state` is then its first desired
    /// point only.
    pub requested_at: Option<TimedState>,
}

impl CyclePlan {
    /// `eta(t)` (local time t, clamped to `[0, 2T]`).
    pub fn eval(&self, t: f64) -> Eta {
        self.trajectory
            .eval(t.clamp(0.0, self.constraints.phases.end()))
    }

    /// Phase of eq. (18) at local time t.
    pub fn phase(&self, t: f64) -> Phase {
        self.constraints.phases.phase_at(t)
    }

    /// True DCM (eq. 9, omega of eq. 8) of a state at local time t.
    pub fn dcm(&self, t: f64, eta: &Eta) -> Vector2<f64> {
        Vector2::from(vhip::dcm(eta, self.constraints.true_omega(t, eta)))
    }

    /// Implied CoP (eq. 7) of a state at local time t.
    pub fn cop(&self, t: f64, eta: &Eta) -> Vector2<f64> {
        Vector2::from(vhip::cop(eta, self.constraints.true_omega(t, eta)))
    }

    /// DCM capture region `[x, y]` at local time t (eqs. 19-22).
    pub fn dcm_bounds(&self, t: f64) -> [Interval; 2] {
        let p = self.phase(t);
        [
            crate::constraints::dcm::region(&self.constraints, t, p, 0),
            crate::constraints::dcm::region(&self.constraints, t, p, 1),
        ]
    }

    /// Support height `d_z` used for omega at local time t.
    pub fn support_z(&self, t: f64) -> f64 {
        self.constraints.support_height(t)
    }

    /// The three footholds.
    pub fn footholds(&self) -> [Vector3<f64>; 3] {
        let f = &self.footholds;
        [f.previous, f.current, f.next]
    }

    /// Duration the plan is executed for (s): T, or 2T for the final plan.
    pub fn executed_s(&self) -> f64 {
        if self.final_plan {
            2.0 * self.step_time_s
        } else {
            self.step_time_s
        }
    }
}

/// Why a cycle has no plan.
#[derive(Debug)]
pub struct CycleFailure {
    /// Cycle number.
    pub cycle: usize,
    /// The generator's error.
    pub error: GeneratorError,
}

/// Plan cycle `k` on `footholds[k..k+3]` from `state` with the generator of the cycle's
/// timing. `robot` is the scenario's robot (its T and DS ratio are replaced by the
/// cycle's) and `spec` the rows every plan is checked against.
#[allow(clippy::too_many_arguments)]
pub fn plan_cycle(
    generators: &GeneratorSet,
    robot: &Robot,
    spec: &ConstraintSpec,
    footholds: &[Foothold],
    k: usize,
    state: Option<Eta>,
    start_s: f64,
    start_tick: u64,
    final_plan: bool,
) -> Result<CyclePlan, CycleFailure> {
    plan_cycle_through(
        generators, robot, spec, footholds, k, state, None, start_s, start_tick, final_plan,
    )
}

/// [`plan_cycle`] through the state `state_at` measured inside the window's first step
/// ([`PlanRequest::state_at`]; `state` is then the first desired point only). A generator
/// that cannot plan through it ([`Generator::plans_through_state_at`]) is an input error.
#[allow(clippy::too_many_arguments)]
pub fn plan_cycle_through(
    generators: &GeneratorSet,
    robot: &Robot,
    spec: &ConstraintSpec,
    footholds: &[Foothold],
    k: usize,
    state: Option<Eta>,
    state_at: Option<TimedState>,
    start_s: f64,
    start_tick: u64,
    final_plan: bool,
) -> Result<CyclePlan, CycleFailure> {
    let fail = |error: GeneratorError| CycleFailure { cycle: k, error };
    let input = |m: String| fail(PlanError::Input(InputError::new(m)).into());
    let (a, b, c) = match (footholds.get(k), footholds.get(k + 1), footholds.get(k + 2)) {
        (Some(a), Some(b), Some(c)) => (a, b, c),
        _ => {
            return Err(input(format!(
                "cycle {k} needs footholds {k}..={}, the walk has {}",
                k + 2,
                footholds.len()
            )));
        }
    };
    let timing = c.timing;
    let robot = timing.apply(robot);
    let request = PlanRequest {
        footholds: Footholds {
            previous: a.pos(),
            current: b.pos(),
            next: c.pos(),
            support: b.side,
            yaw: [a.yaw, b.yaw, c.yaw],
        },
        initial_state: state,
        com_heights_m: Some([a.com_height_m, b.com_height_m, c.com_height_m]),
        // A plan that the walk continues at T keeps the next plan's start rows there
        // (recursive feasibility, docs/method.md section 13); a final plan runs to 2T.
        next_step: match (final_plan, footholds.get(k + 3)) {
            (false, Some(d)) => Some(d.timing),
            _ => None,
        },
        state_at,
    };
    let Some(generator) = generators.get(&timing) else {
        return Err(input(format!(
            "no generator for T = {} s, DS ratio {}",
            timing.step_time_s, timing.double_support_ratio
        )));
    };
    if state_at.is_some() && !generator.plans_through_state_at() {
        return Err(input(format!(
            "the {} generator cannot plan through a state inside the window",
            generator.name()
        )));
    }
    let t0 = std::time::Instant::now();
    let g = generator.plan(&request).map_err(fail)?;
    let plan_ms = t0.elapsed().as_secs_f64() * 1e3;
    let constraints = Constraints::new(&robot, &request.footholds, spec.clone());
    let report = g.report.unwrap_or_else(|| {
        verify_trajectory(&constraints, g.trajectory.as_ref(), 0.025, TICK_S, plan_ms)
    });
    Ok(CyclePlan {
        trajectory: g.trajectory,
        constraints,
        footholds: request.footholds,
        report,
        stats: g.stats,
        desired: g.desired,
        cycle: k,
        start_s,
        start_tick,
        step_time_s: timing.step_time_s,
        step_ticks: (timing.step_time_s / TICK_S).round() as u64,
        final_plan,
        outcome: g.outcome,
        requested_state: state,
        requested_at: state_at,
    })
}

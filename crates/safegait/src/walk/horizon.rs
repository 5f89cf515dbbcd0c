//! The receding horizon (paper Section IV-C: "we plan the CoM motion over the current step
//! and the next step at the beginning of each step cycle"; DESIGN.md section 5).
//!
//! Cycle `k` plans two steps on footholds `(k, k+1, k+2)` from the robot's state at the
//! start of the cycle (mid double support): in closed loop the simulated state, in open
//! loop the previous plan's state at `T`. The first step (`T` seconds) is executed, then
//! cycle `k+1` is planned. The last plan, or the first plan after a brake, is executed to
//! `2T`: it ends at rest over its `next` foothold, on one foot (footnote 3).
//!
//! Two things here are not in the planner API:
//! - **One skill per step timing.** A skill is learned for one `(T, T_d / T)`. A plan uses
//!   the timing of the step it starts (the step landing on foothold `k+2`) for both of its
//!   steps; the second step is replanned anyway. For every distinct timing the robot is
//!   cloned with that `T` and DS ratio and the demonstrations are time-scaled to it
//!   (Remark 3 scaling with `DemoSet::scaled_to`, which for the same robot only scales
//!   time), and the skill is cached.
//! - **Planning relative to the support height.** The planner's canonical frame moves x
//!   and y to the current foothold but keeps z absolute, while the demonstrations' CoM
//!   height is absolute above flat ground at z = 0: on raised terrain the GMR reference
//!   pulls the plan down. Measured with Walker2 on flat ground raised to z = 0.4 m: desired
//!   points missed by 3.7 mm in z (0.2 mm at z = 0) and a 0.9 mm gap at t = 0 between the
//!   plan and its initial state (1 mm makes it `NotCapturable`); climbing four 10 cm stairs
//!   the plan on the landing failed with a 1.02 mm gap. Every plan is therefore made in a
//!   frame shifted down by the current foothold's height `d^i_z` (all three footholds and
//!   the state move together; every constraint of Section IV is invariant under a common
//!   vertical shift) and shifted back here. See [`CyclePlan`].
//!
//! The plans come from a [`WalkingGenerator`] ([`super::generator`]); LC-KMP, through the
//! [`SkillBank`], is the default one.

use std::collections::BTreeMap;
use std::sync::Arc;

use nalgebra::{Vector2, Vector3};

use crate::constraints::{ConstraintSpec, Constraints, Phase};
use crate::error::Error;
use crate::learn::skill::Skill;
use crate::model::footholds::Footholds;
use crate::model::robot::{Interval, Robot};
use crate::model::state::Eta;
use crate::plan::{Plan, PlanError, PlanRequest, PlannerSettings};

use super::footsteps::{Foothold, StepTiming};
use super::scenario::{Scenario, TICK_S};
use crate::plan::generator::{
    CycleReport, CycleRequest, Generated, GeneratorError, Trajectory, WalkingGenerator,
    verify_trajectory,
};

/// Skills learned for the walk, one per distinct step timing.
#[derive(Debug, Clone)]
pub struct SkillBank {
    skills: BTreeMap<(u64, u64), Arc<Skill>>,
    /// Time spent learning, ms.
    pub learn_ms: f64,
}

fn key(t: &StepTiming) -> (u64, u64) {
    (
        (t.step_time_s * 1e6).round() as u64,
        t.double_support_ratio.to_bits(),
    )
}

impl SkillBank {
    /// Learn a skill for every timing of `scenario` (in order of first use).
    pub fn learn(scenario: &Scenario) -> Result<SkillBank, Error> {
        let mut skills = BTreeMap::new();
        let mut learn_ms = 0.0;
        for timing in scenario.timings() {
            let mut robot = scenario.robot.clone();
            robot.step_time_s = timing.step_time_s;
            robot.double_support_ratio = timing.double_support_ratio;
            let set = &scenario.demos;
            let demos = if set.source_robot == robot.name
                && (set.step_time_s - robot.step_time_s).abs() < 1e-12
            {
                set.clone()
            } else {
                set.scaled_to(&scenario.source_robot, &robot)
            };
            let skill = Skill::learn(
                &robot,
                &demos,
                &scenario.source_robot,
                &scenario.learn,
                &scenario.formulation,
            )?;
            learn_ms += skill.learn_ms();
            skills.insert(key(&timing), Arc::new(skill));
        }
        Ok(SkillBank { skills, learn_ms })
    }

    /// The skill for a timing.
    pub fn get(&self, timing: &StepTiming) -> Option<&Arc<Skill>> {
        self.skills.get(&key(timing))
    }

    /// Number of skills.
    pub fn len(&self) -> usize {
        self.skills.len()
    }

    /// True if no skill was learned.
    pub fn is_empty(&self) -> bool {
        self.skills.is_empty()
    }
}

/// How a cycle's planning went.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// A verified plan that starts at the given state.
    Planned,
    /// The state could not be kept (`PlanError::NotCapturable`): the closest safe plan is
    /// executed and the controller absorbs the gap at its start.
    NotCapturable {
        /// Distance between the state and the plan at t = 0 (m).
        error_m: f64,
        /// Rows binding near t = 0.
        binding: Vec<String>,
    },
}

/// One plan of the walk, in world coordinates.
///
/// The generator's trajectory lives in a frame shifted down by `z_offset` (the current
/// foothold's height, see the module documentation); every accessor here shifts back.
#[derive(Debug, Clone)]
pub struct CyclePlan {
    /// The reference trajectory (plan frame).
    pub trajectory: Arc<dyn Trajectory>,
    /// Rows, regions and phases of the plan (plan frame).
    pub constraints: Constraints,
    /// Footholds `d^{i-1}, d^i, d^{i+1}` and the support side (plan frame).
    pub footholds: Footholds,
    /// Verification of the plan (the planner's report for LC-KMP, else the runner's).
    pub report: CycleReport,
    /// Desired points `(t, eta)` (plan frame).
    pub desired: Vec<(f64, Eta)>,
    /// The LC-KMP plan, when LC-KMP made it.
    pub lckmp: Option<Arc<Plan>>,
    /// Vertical shift of the plan's frame (m): world z = plan z + `z_offset`.
    pub z_offset: f64,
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
    /// The state the plan was asked to start from (world frame).
    pub requested_state: Option<Eta>,
}

impl CyclePlan {
    /// `eta(t)` in the world frame (local time t, clamped to `[0, 2T]`).
    pub fn eval(&self, t: f64) -> Eta {
        let t = t.clamp(0.0, self.constraints.phases.end());
        let mut e = self.trajectory.eval(t);
        e[2] += self.z_offset;
        e
    }

    fn to_plan(&self, eta: &Eta) -> Eta {
        let mut e = *eta;
        e[2] -= self.z_offset;
        e
    }

    /// Phase of eq. (18) at local time t.
    pub fn phase(&self, t: f64) -> Phase {
        self.constraints.phases.phase_at(t)
    }

    /// True DCM (eq. 9, omega of eq. 8) of a world-frame state at local time t.
    pub fn dcm(&self, t: f64, eta: &Eta) -> Vector2<f64> {
        let w = self.constraints.true_omega(t, &self.to_plan(eta));
        Vector2::new(eta[0] + eta[3] / w, eta[1] + eta[4] / w)
    }

    /// Implied CoP (eq. 7) of a world-frame state at local time t.
    pub fn cop(&self, t: f64, eta: &Eta) -> Vector2<f64> {
        let w = self.constraints.true_omega(t, &self.to_plan(eta));
        Vector2::new(eta[0] - eta[6] / (w * w), eta[1] - eta[7] / (w * w))
    }

    /// DCM capture region `[x, y]` at local time t (eqs. 19-22; x and y do not depend on
    /// the frame's vertical shift).
    pub fn dcm_bounds(&self, t: f64) -> [Interval; 2] {
        let p = self.phase(t);
        [
            crate::constraints::dcm::region(&self.constraints, t, p, 0),
            crate::constraints::dcm::region(&self.constraints, t, p, 1),
        ]
    }

    /// Support height `d_z` used for omega at local time t (world frame).
    pub fn support_z(&self, t: f64) -> f64 {
        self.constraints.support_height(t) + self.z_offset
    }

    /// The three footholds (world frame).
    pub fn footholds(&self) -> [Vector3<f64>; 3] {
        let s = Vector3::new(0.0, 0.0, self.z_offset);
        let f = &self.footholds;
        [f.previous + s, f.current + s, f.next + s]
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

/// LC-KMP as the walk's generator: the skill learned for the cycle's timing plans the
/// two steps ([`Skill::plan_with`], Sections IV-VI); a state that is not capturable as
/// modelled gives the closest safe plan ([`Outcome::NotCapturable`]).
impl WalkingGenerator for SkillBank {
    fn name(&self) -> &str {
        "lc-kmp"
    }

    fn plan(&self, req: &CycleRequest<'_>) -> Result<Generated, GeneratorError> {
        let skill = self.get(&req.timing).ok_or_else(|| {
            PlanError::Input(crate::InputError::new(format!(
                "no skill learned for T = {} s, DS ratio {}",
                req.timing.step_time_s, req.timing.double_support_ratio
            )))
        })?;
        let make = |plan: Plan, outcome| {
            let report = &plan.report;
            let report = CycleReport {
                verified: report.verified,
                violation_max_grid: report.violation_max_grid,
                violation_max_dense: report.violation_max_dense,
                cop_outside_support_max_m: report.cop_outside_support_max_m,
                desired_point_error_max_m: report.desired_point_error_max_m,
                plan_ms: report.timing_ms.plan,
            };
            let plan = Arc::new(plan);
            Generated {
                trajectory: plan.clone(),
                outcome,
                constraints: Some(plan.constraints.clone()),
                report: Some(report),
                desired: plan.desired.iter().map(|d| (d.t, d.eta)).collect(),
                lckmp: Some(plan),
            }
        };
        // A pushed state outside the capture region: plan from the nearest capturable one
        // (closest safe plan) rather than keep the plan the robot was pushed off.
        let settings = PlannerSettings {
            project_uncapturable_state: true,
            ..PlannerSettings::default()
        };
        match skill.plan_with(&req.request, &settings) {
            Ok(plan) => Ok(make(plan, Outcome::Planned)),
            Err(PlanError::NotCapturable {
                error_m,
                binding,
                plan,
            }) if plan.report.verified => {
                Ok(make(*plan, Outcome::NotCapturable { error_m, binding }))
            }
            Err(e) => Err(e.into()),
        }
    }

    fn learn_ms(&self) -> f64 {
        self.learn_ms
    }

    fn skills(&self) -> usize {
        self.len()
    }
}

/// Plan cycle `k` on `footholds[k..k+3]` from `state` (world frame) with `generator`.
/// `robot` is the scenario's robot (its T and DS ratio are replaced by the cycle's) and
/// `spec` the constraint spec used when the generator gives no constraints.
#[allow(clippy::too_many_arguments)]
pub fn plan_cycle(
    generator: &dyn WalkingGenerator,
    robot: &Robot,
    spec: &ConstraintSpec,
    footholds: &[Foothold],
    k: usize,
    state: Option<Eta>,
    start_s: f64,
    start_tick: u64,
    final_plan: bool,
) -> Result<CyclePlan, CycleFailure> {
    let fail = |error: GeneratorError| CycleFailure { cycle: k, error };
    let (a, b, c) = match (footholds.get(k), footholds.get(k + 1), footholds.get(k + 2)) {
        (Some(a), Some(b), Some(c)) => (a, b, c),
        _ => {
            return Err(fail(
                PlanError::Input(crate::InputError::new(format!(
                    "cycle {k} needs footholds {k}..={}, the walk has {}",
                    k + 2,
                    footholds.len()
                )))
                .into(),
            ));
        }
    };
    let timing = c.timing;
    let mut robot = robot.clone();
    robot.step_time_s = timing.step_time_s;
    robot.double_support_ratio = timing.double_support_ratio;
    let oz = b.position[2];
    let shift = Vector3::new(0.0, 0.0, oz);
    let request = PlanRequest {
        footholds: Footholds {
            previous: a.pos() - shift,
            current: b.pos() - shift,
            next: c.pos() - shift,
            support: b.side,
        },
        initial_state: state.map(|mut s| {
            s[2] -= oz;
            s
        }),
        com_heights_m: Some([a.com_height_m, b.com_height_m, c.com_height_m]),
    };
    let req = CycleRequest {
        cycle: k,
        robot: &robot,
        timing,
        request,
        upcoming: footholds.get(k + 3..).unwrap_or(&[]),
        z_offset: oz,
        final_plan,
    };
    let t0 = std::time::Instant::now();
    let g = generator.plan(&req).map_err(fail)?;
    let plan_ms = t0.elapsed().as_secs_f64() * 1e3;
    let constraints = g
        .constraints
        .unwrap_or_else(|| Constraints::new(&robot, &req.request.footholds, spec.clone()));
    let report = g.report.unwrap_or_else(|| {
        verify_trajectory(&constraints, g.trajectory.as_ref(), 0.025, TICK_S, plan_ms)
    });
    Ok(CyclePlan {
        trajectory: g.trajectory,
        constraints,
        footholds: req.request.footholds,
        report,
        desired: g.desired,
        lckmp: g.lckmp,
        z_offset: oz,
        cycle: k,
        start_s,
        start_tick,
        step_time_s: timing.step_time_s,
        step_ticks: (timing.step_time_s / TICK_S).round() as u64,
        final_plan,
        outcome: g.outcome,
        requested_state: state,
    })
}

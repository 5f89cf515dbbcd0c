//! The walk: the receding horizon of [`super::horizon`] driving the VHIP simulation of
//! [`crate::sim`] tick by tick (1 kHz), with the scenario's pushes and brake, until the
//! robot stops, falls, or the hold time after the last plan runs out.
//!
//! A [`Walker`] is the whole state of one walk and can be cloned: `push-sweep` runs the
//! walk to the push time once and continues copies of it with different pushes.

use nalgebra::{Vector2, Vector3};
use serde::Serialize;

use crate::constraints::Phase;
use crate::constraints::geometry::{Foot, Polygon};
use crate::model::InputError;
use crate::model::robot::Interval;
use crate::model::state::Eta;
use crate::sim::controller::{Command, Reference, control};
use crate::sim::fall::{FallReason, StanceInfo, check_fall, is_stopped};
use crate::sim::push::{Push, PushSize};
use crate::sim::vhip::{Vhip, VhipInput, VhipState};

use super::footsteps::Foothold;
use super::generators::GeneratorSet;
use super::horizon::{CyclePlan, plan_cycle};
use super::scenario::{Scenario, StartState, TICK_S};
use super::step_adjust::{
    Criterion, PlanContext, Recovery, StepAdjustment, Survives, plan_adjusted,
    replan_after_touchdown, replan_in_step, soonest_touchdowns,
};
use crate::plan::{GeneratorError, Outcome};

/// Whether replanning starts from the measured (simulated) state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// Every cycle is planned from the simulated state (the paper's receding horizon).
    ClosedLoop,
    /// Every cycle is planned from the previous plan's state at T (nominal plans); the
    /// controller still tracks them.
    OpenLoop,
}

impl Mode {
    /// `closed_loop` / `open_loop`.
    pub fn name(self) -> &'static str {
        match self {
            Mode::ClosedLoop => "closed_loop",
            Mode::OpenLoop => "open_loop",
        }
    }
}

/// Errors of a walk.
#[derive(Debug, thiserror::Error)]
pub enum WalkError {
    /// The scenario or a request is invalid.
    #[error(transparent)]
    Input(#[from] InputError),
    /// Learning a skill failed.
    #[error("learning the skill: {0}")]
    Learn(crate::learn::LearnError),
    /// Building another generator failed.
    #[error("{0}")]
    Generator(String),
    /// The walk cannot start: its first plan failed.
    #[error("the first plan of the walk (cycle 0) failed: {0}")]
    FirstPlan(GeneratorError),
}

// The messages hold their causes' messages: no `source`, so that a report of the whole chain
// (`anyhow`'s `{:#}`) says each once. A learning error about an input is the input error.
impl From<crate::learn::LearnError> for WalkError {
    fn from(e: crate::learn::LearnError) -> Self {
        match e {
            crate::learn::LearnError::Input(e) => WalkError::Input(e),
            other => WalkError::Learn(other),
        }
    }
}

impl WalkError {
    /// True if the error is a plan that failed its safety verification
    /// ([`crate::plan::PlanError::Unsafe`]; the CLI's exit code 3).
    pub fn is_unsafe_plan(&self) -> bool {
        matches!(
            self,
            WalkError::FirstPlan(GeneratorError::Plan(crate::plan::PlanError::Unsafe { .. }))
        )
    }
}

/// A cycle whose planning failed; the robot then executes the previous plan to its end
/// (every plan ends at rest, so this is a stop one step later than asked for).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReplanEvent {
    /// Cycle.
    pub cycle: usize,
    /// Walk time (s).
    pub time_s: f64,
    /// `not_capturable` (closest safe plan executed), `kept_plan` (the current plan continued
    /// instead, because the robot falls with the closest safe plan or the replan), `failed`
    /// (previous plan continued), `after_touchdown` (the window replanned through the
    /// measured state after its touchdown), `after_touchdown_partial` (through a state part
    /// of the way to it, none passing through it) or `after_touchdown_refused` (no such plan;
    /// the active plan goes on).
    pub kind: String,
    /// The planner's message.
    pub message: String,
}

/// A push as it was applied.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AppliedPush {
    /// Time of the tick it was applied at (s).
    pub time_s: f64,
    /// Velocity change (m/s).
    pub delta_v_mps: [f64; 2],
    /// Impulse (N s), when given as one.
    #[serde(rename = "impulse_Ns")]
    pub impulse_ns: Option<f64>,
    /// Direction name.
    pub direction: String,
}

/// One simulation tick, for the trajectory file and the plots.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// Walk time (s).
    pub t: f64,
    /// Cycle of the active plan.
    pub cycle: usize,
    /// `ds1`, `ss1`, `ds2`, `ss2` or `hold`.
    pub phase: &'static str,
    /// Simulated state (position, velocity, applied acceleration).
    pub eta: Eta,
    /// Reference state.
    pub eta_ref: Eta,
    /// Simulated DCM (omega of eq. 8 from the simulated state and commanded force).
    pub dcm: [f64; 2],
    /// Reference DCM.
    pub dcm_ref: [f64; 2],
    /// The plan's DCM capture region `[[x_lo, x_hi], [y_lo, y_hi]]` (eqs. 19-22); the
    /// sole while holding.
    pub dcm_bounds: [[f64; 2]; 2],
    /// Applied CoP.
    pub cop: [f64; 2],
    /// The plan's CoP (eq. 7).
    pub cop_ref: [f64; 2],
    /// Support height `d_z`.
    pub support_z: f64,
    /// omega of eq. (8).
    pub omega: f64,
    /// Left and right foot: x, y, z, contact (1 or 0); a lifted foot keeps its last contact.
    pub feet: [[f64; 4]; 2],
    /// The stance foothold (the foot the robot would step from).
    pub stance: [f64; 3],
}

/// How the simulation ended.
#[derive(Debug, Clone, PartialEq)]
pub enum End {
    /// Stopped on one foot.
    Stopped,
    /// Fell.
    Fell(FallReason),
    /// Neither stopped nor fell within the hold time.
    Timeout,
}

/// Summary statistics of plan times.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MsStats {
    /// Median (ms).
    pub median: f64,
    /// Maximum (ms).
    pub max: f64,
}

/// Largest jumps between a plan's start and the state it was asked to start from.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct Joins {
    /// Position (m, max over axes and replans).
    pub position_m: f64,
    /// Velocity (m/s).
    pub velocity_mps: f64,
    /// Acceleration (m/s^2).
    pub acceleration_mps2: f64,
}

/// One executed plan in the report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlanSummary {
    /// Cycle k (footholds k, k+1, k+2).
    pub cycle: usize,
    /// Start time (s).
    pub start_s: f64,
    /// Step duration (s).
    pub step_time_s: f64,
    /// Executed to 2T.
    pub final_plan: bool,
    /// `planned` or `not_capturable`.
    pub outcome: String,
    /// Footholds previous, current, next (world).
    pub footholds: [[f64; 3]; 3],
    /// Planner report values.
    pub violation_max_grid: f64,
    /// Dense-grid violation.
    pub violation_max_dense: f64,
    /// Implied CoP outside the support (m).
    pub cop_outside_support_max_m: f64,
    /// Desired-point error (m).
    pub desired_point_error_max_m: f64,
    /// Plan time (ms).
    pub plan_ms: f64,
}

/// What a walk measured (the JSON of `safegait walk --json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WalkSummary {
    /// Scenario name.
    pub scenario: String,
    /// Robot name.
    pub robot: String,
    /// Closed or open loop.
    pub mode: Mode,
    /// The walking generator (`lc-kmp` by default, [`GeneratorSet::name`]).
    pub generator: String,
    /// Formulation of the plans (LC-KMP) and of the rows every plan is checked against.
    pub formulation: String,
    /// The robot fell.
    pub fell: bool,
    /// Time and reason of the fall.
    pub fall_time_s: Option<f64>,
    /// Why it fell.
    pub fall_reason: Option<String>,
    /// The robot stopped on one foot.
    pub stopped: bool,
    /// Time of the stop (s).
    pub stop_time_s: Option<f64>,
    /// CoM speed at the end (m/s).
    pub final_speed_mps: f64,
    /// Simulated time (s).
    pub duration_s: f64,
    /// Touchdowns made.
    pub steps: usize,
    /// Plans made and executed.
    pub plans: usize,
    /// Plan times.
    pub plan_ms: MsStats,
    /// Largest row violation at the reference times over the executed plans.
    pub violation_max_grid: f64,
    /// Largest row violation on the dense 1 ms grid over the executed plans.
    pub violation_max_dense: f64,
    /// Largest distance of a plan's implied CoP outside its support (m).
    pub cop_outside_support_max_m: f64,
    /// Largest desired-point error over the plans (m).
    pub desired_point_error_max_m: f64,
    /// Largest gap between a plan's start and the state it started from.
    pub joins: Joins,
    /// Largest distance between simulated and reference CoM (m).
    pub com_tracking_error_max_m: f64,
    /// Largest distance of the simulated DCM outside the active plan's capture region (m).
    pub dcm_outside_plan_bounds_max_m: f64,
    /// Largest distance the controller's CoP had to be clamped by (m).
    pub cop_saturation_max_m: f64,
    /// Cycles planned from a state that was not capturable as modelled.
    pub not_capturable: usize,
    /// Of those, the cycles with a push since the previous replan (the push left a state the
    /// plans could not foresee).
    pub not_capturable_pushed: usize,
    /// Of those, the cycles without a push since the previous replan: with plans that chain
    /// (docs/method.md section 13, recursive feasibility) there are none.
    pub not_capturable_unpushed: usize,
    /// Cycles whose planning failed or was not capturable.
    pub replan_events: Vec<ReplanEvent>,
    /// Pushes applied.
    pub pushes: Vec<AppliedPush>,
    /// Brake time (s).
    pub brake_time_s: Option<f64>,
    /// Skills learned (one per step timing).
    pub skills: usize,
    /// Time spent learning (ms).
    pub learn_ms: f64,
    /// Mass used for impulses (kg).
    pub mass_kg: Option<f64>,
    /// Every executed plan.
    pub plan_details: Vec<PlanSummary>,
    /// Every foothold decision of push recovery ([`super::step_adjust`]).
    pub step_adjustments: Vec<StepAdjustment>,
}

/// A finished walk.
#[derive(Debug, Clone)]
pub struct WalkResult {
    /// Measurements.
    pub summary: WalkSummary,
    /// The executed plans.
    pub plans: Vec<CyclePlan>,
    /// Every tick (empty unless recorded).
    pub samples: Vec<Sample>,
}

#[derive(Debug, Clone, Default)]
struct Metrics {
    tracking: f64,
    dcm_outside: f64,
    saturation: f64,
    steps: usize,
    joins: Joins,
}

/// The state of one walk in progress.
#[derive(Debug, Clone)]
pub struct Walker<'a> {
    scenario: &'a Scenario,
    generators: &'a GeneratorSet,
    mode: Mode,
    vhip: Vhip,
    state: VhipState,
    last_input: Option<VhipInput>,
    tick: u64,
    plans: Vec<CyclePlan>,
    events: Vec<ReplanEvent>,
    pushes: Vec<Push>,
    next_push: usize,
    applied: Vec<AppliedPush>,
    record: bool,
    samples: Vec<Sample>,
    metrics: Metrics,
    end: Option<(u64, End)>,
    /// The footholds as the walk uses them (step adjustment moves them).
    footholds: Vec<Foothold>,
    recovery: Recovery,
}

/// A copy of a walk's simulated state, to simulate the rest of the walk from
/// ([`Walker::falls_with`]).
#[derive(Clone, Copy)]
struct Lookahead<'a> {
    scenario: &'a Scenario,
    generators: &'a GeneratorSet,
    vhip: Vhip,
    state: VhipState,
    last_input: Option<VhipInput>,
    tick: u64,
}

impl Lookahead<'_> {
    /// Whether the robot falls when `plan` is executed from this state on `footholds`: the
    /// rest of the walk, replanning from each plan's state at T (the open loop, so no
    /// look-ahead inside the look-ahead), without the pushes still to come.
    fn falls_with(&self, plan: &CyclePlan, footholds: &[Foothold]) -> bool {
        let mut w = Walker {
            scenario: self.scenario,
            generators: self.generators,
            mode: Mode::OpenLoop,
            vhip: self.vhip,
            state: self.state,
            last_input: self.last_input,
            tick: self.tick,
            plans: vec![plan.clone()],
            events: Vec::new(),
            pushes: Vec::new(),
            next_push: 0,
            applied: Vec::new(),
            record: false,
            samples: Vec::new(),
            metrics: Metrics::default(),
            end: None,
            footholds: footholds.to_vec(),
            recovery: Recovery::default(),
        };
        while w.step() {}
        matches!(w.end, Some((_, End::Fell(_))))
    }
}

fn distance_outside(iv: Interval, v: f64) -> f64 {
    if v < iv.min {
        iv.min - v
    } else if v > iv.max {
        v - iv.max
    } else {
        0.0
    }
}

impl<'a> Walker<'a> {
    /// Plan the first cycle with `generators` ([`GeneratorSet::lc_kmp`] for LC-KMP) and
    /// place the robot at its start. `record` keeps every tick.
    pub fn new(
        scenario: &'a Scenario,
        generators: &'a GeneratorSet,
        mode: Mode,
        record: bool,
    ) -> Result<Walker<'a>, WalkError> {
        let fh = &scenario.footholds;
        let initial = scenario.initial_state();
        let final_plan = scenario.cycles() == 1 || scenario.brake_time_s.is_some_and(|b| b <= 0.0);
        let first = plan_cycle(
            generators,
            &scenario.robot,
            &scenario.formulation.constraints,
            fh,
            0,
            initial,
            0.0,
            0,
            final_plan,
        )
        .map_err(|f| WalkError::FirstPlan(f.error))?;
        // A rest start the first plan cannot start from would begin with a jump of the
        // reference (and, far enough toward the swing foot, a fall): refused before anything
        // is simulated, with the reason (issue 20, item 4).
        if let (StartState::Rest { weight_shift_m }, Outcome::NotCapturable { error_m, .. }) =
            (scenario.start, &first.outcome)
        {
            return Err(WalkError::Input(
                InputError::field(
                    "start.weight_shift_m",
                    format!(
                        "the CoM at rest {} m from the midpoint toward the support foot is not capturable as modelled: no plan starts from it, the closest safe plan starts {} m away (the DCM and CoP rows of the first double support, eqs. 19, 26); shift the weight toward the support foot",
                        crate::model::num(weight_shift_m),
                        crate::model::num(*error_m)
                    ),
                )
                .in_file(&scenario.path),
            ));
        }
        let e0 = initial.unwrap_or_else(|| first.eval(0.0));
        let state = VhipState {
            c: Vector3::new(e0[0], e0[1], e0[2]),
            dc: Vector3::new(e0[3], e0[4], e0[5]),
        };
        let mut w = Walker {
            scenario,
            generators,
            mode,
            vhip: Vhip {
                gravity: scenario.robot.gravity_mps2,
            },
            state,
            last_input: None,
            tick: 0,
            plans: Vec::new(),
            events: Vec::new(),
            pushes: scenario.pushes.clone(),
            next_push: 0,
            applied: Vec::new(),
            record,
            samples: Vec::new(),
            metrics: Metrics::default(),
            end: None,
            footholds: scenario.footholds.clone(),
            recovery: Recovery::default(),
        };
        w.accept(first);
        Ok(w)
    }

    /// The current walk time (s).
    pub fn time_s(&self) -> f64 {
        self.tick as f64 * TICK_S
    }

    /// The current tick.
    pub fn tick(&self) -> u64 {
        self.tick
    }

    /// True once the walk has ended.
    pub fn finished(&self) -> bool {
        self.end.is_some()
    }

    /// The plan being executed.
    pub fn active_plan(&self) -> Option<&CyclePlan> {
        self.plans.last()
    }

    /// The footholds as the walk uses them now (step adjustment moves them).
    pub fn footholds(&self) -> &[Foothold] {
        &self.footholds
    }

    /// Push recovery is on: closed loop and the scenario's step adjustment enabled.
    fn adjusting(&self) -> bool {
        self.mode == Mode::ClosedLoop && self.scenario.step_adjustment.enabled
    }

    /// What a decision plans with: the walk's generators and scenario.
    fn plan_context(&self) -> PlanContext<'a> {
        PlanContext {
            generators: self.generators,
            scenario: self.scenario,
        }
    }

    /// Replan the window through the measured state after its touchdown when the DCM has
    /// left the band ([`replan_after_touchdown`]); kept only if the robot does not fall
    /// with it where it would not with the active plan.
    fn maybe_replan_after_touchdown(&mut self) {
        if !self.adjusting() {
            return;
        }
        let Some(active) = self.plans.last() else {
            return;
        };
        let ctx = self.plan_context();
        let measured = self.measured_state();
        let Some(r) = replan_after_touchdown(
            &ctx,
            &self.footholds,
            active,
            self.tick,
            &measured,
            &mut self.recovery,
        ) else {
            return;
        };
        let cycle = active.cycle;
        let what = format!(
            "after the touchdown (t = {:.3} s in the window) the measured DCM is {:.4} m from the plan's",
            r.tau, r.dcm_error_m
        );
        // The plans made, not their time: the walk's output stays the same bytes run to run.
        let searched = match r.plans {
            1 => "1 plan".to_string(),
            n => format!("{n} plans"),
        };
        // No worse than the active plan: kept unless the robot falls with it and not with
        // the active plan.
        let (kind, message) = match r.plan {
            Ok(p)
                if p.report.verified
                    && (!self.falls_with(&p, &self.footholds)
                        || self.falls_with(active, &self.footholds)) =>
            {
                self.accept(p);
                if r.share >= 1.0 {
                    (
                        "after_touchdown",
                        format!(
                            "{what}: the window is replanned through the measured state ({searched})"
                        ),
                    )
                } else {
                    (
                        "after_touchdown_partial",
                        format!(
                            "{what}: no plan passes through the measured state; the window is replanned through the state {:.0} % of the way from the plan's to it ({searched})",
                            100.0 * r.share
                        ),
                    )
                }
            }
            Ok(p) if p.report.verified => (
                "kept_plan",
                format!(
                    "{what}; with the replan through the measured state the robot falls within the walk and not with the active plan: the active plan goes on"
                ),
            ),
            Ok(_) => (
                "after_touchdown_refused",
                format!(
                    "{what}; the replan through the measured state did not verify ({searched}): the active plan goes on"
                ),
            ),
            Err(f) => (
                "after_touchdown_refused",
                format!(
                    "{what}; no plan passes through the measured state ({}) nor a state between it and the plan's ({searched}): the active plan goes on",
                    f.error
                ),
            ),
        };
        self.events.push(ReplanEvent {
            cycle,
            time_s: self.time_s(),
            kind: kind.into(),
            message,
        });
    }

    /// Replan inside the step when a push is detected ([`replan_in_step`]).
    fn maybe_replan_in_step(&mut self) {
        if !self.adjusting() {
            return;
        }
        let Some(active) = self.plans.last() else {
            return;
        };
        let ctx = self.plan_context();
        let measured = self.measured_state();
        let decided = self.recovery.adjustments.len();
        let Some((p, before)) = replan_in_step(
            &ctx,
            &mut self.footholds,
            active,
            self.tick,
            &measured,
            &mut self.recovery,
        ) else {
            return;
        };
        // No worse than going on with the active plan (issue 20, item 3, as for the cycle
        // replan): when the robot falls with the replan and not with the active plan on the
        // footholds it had, the active plan goes on.
        if !self.falls_with(&p, &self.footholds) {
            self.accept(p);
            return;
        }
        let mut kept_footholds = self.footholds.clone();
        if let Some(slot) = kept_footholds.get_mut(active.cycle + 2) {
            *slot = before;
        }
        if !self.falls_with(active, &kept_footholds) {
            let cycle = active.cycle;
            self.footholds = kept_footholds;
            if let Some(a) = self.recovery.adjustments.get_mut(decided) {
                a.adjusted = None;
                a.step_time_s = a.original_step_time_s;
                a.double_support_ratio = a.original_double_support_ratio;
                a.reason.push_str(
                    "; the robot falls with that replan and not with the active plan: the active plan goes on",
                );
            }
            self.events.push(ReplanEvent {
                cycle,
                time_s: self.time_s(),
                kind: "kept_plan".into(),
                message: "the push is detected, but the active plan is continued: with the replan inside the step the robot falls within the walk (simulated with the same controller)".into(),
            });
            return;
        }
        self.accept(p);
    }

    /// Replace the pushes still to come (those at or after the current time).
    pub fn set_future_pushes(&mut self, mut pushes: Vec<Push>) {
        pushes.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
        self.pushes.truncate(self.next_push);
        self.pushes.extend(pushes);
    }

    fn accept(&mut self, plan: CyclePlan) {
        if let Outcome::NotCapturable { error_m, binding } = &plan.outcome {
            self.events.push(ReplanEvent {
                cycle: plan.cycle,
                time_s: plan.start_s,
                kind: "not_capturable".into(),
                message: format!(
                    "the state is not capturable as modelled: the closest safe plan starts {error_m:.4} m away; binding at t = 0: {}",
                    if binding.is_empty() { "-".to_string() } else { binding.join("; ") }
                ),
            });
        }
        // The join with the state asked for: at the state inside the window when there is
        // one, else at the start.
        let asked = match (plan.requested_at, plan.requested_state) {
            (Some(at), _) => Some((at.t_s, at.state)),
            (None, s) => s.map(|s| (0.0, s)),
        };
        if let Some((t, s)) = asked {
            let e0 = plan.eval(t);
            let m = |r: std::ops::Range<usize>| r.map(|i| (e0[i] - s[i]).abs()).fold(0.0, f64::max);
            let j = &mut self.metrics.joins;
            j.position_m = j.position_m.max(m(0..3));
            j.velocity_mps = j.velocity_mps.max(m(3..6));
            j.acceleration_mps2 = j.acceleration_mps2.max(m(6..9));
        }
        self.plans.push(plan);
    }

    /// The simulated state as `eta` (what closed loop measures), with the acceleration the
    /// last inputs produce at it.
    pub fn measured_state(&self) -> Eta {
        let s = &self.state;
        let a = match &self.last_input {
            Some(u) => self.vhip.acceleration(s, u),
            None => Vector3::zeros(),
        };
        let mut e = Eta::zeros();
        for i in 0..3 {
            e[i] = s.c[i];
            e[3 + i] = s.dc[i];
            e[6 + i] = a[i];
        }
        e
    }

    /// Start the next cycle if the active plan's first step is over.
    fn maybe_replan(&mut self) {
        let Some(active) = self.plans.last() else {
            return;
        };
        if active.final_plan || self.tick - active.start_tick != active.step_ticks {
            return;
        }
        let k = active.cycle + 1;
        let t = self.time_s();
        let state = match self.mode {
            Mode::ClosedLoop => self.measured_state(),
            Mode::OpenLoop => active.eval(active.step_time_s),
        };
        let final_plan = k + 1 == self.scenario.cycles()
            || self.scenario.brake_time_s.is_some_and(|b| b <= t + 1e-9);
        let planned = if self.adjusting() {
            let ctx = self.plan_context();
            // The decision may ask the simulation which of its plans the robot survives.
            let look = self.lookahead();
            let survives = |p: &CyclePlan, f: &[Foothold]| !look.falls_with(p, f);
            plan_adjusted(
                &ctx,
                &mut self.footholds,
                k,
                Some(state),
                t,
                self.tick,
                final_plan,
                Criterion::Capturable,
                "cycle",
                t,
                &mut self.recovery,
                ctx.scenario
                    .step_adjustment
                    .choose_by_simulation
                    .then_some(&survives as Survives<'_>),
            )
        } else {
            plan_cycle(
                self.generators,
                &self.scenario.robot,
                &self.scenario.formulation.constraints,
                &self.footholds,
                k,
                Some(state),
                t,
                self.tick,
                final_plan,
            )
        };
        match planned {
            Ok(p) => {
                let (p, kept) = if self.mode == Mode::ClosedLoop
                    && matches!(p.outcome, Outcome::NotCapturable { .. })
                {
                    self.no_worse_than_keeping_the_plan(p, k, t, final_plan)
                } else {
                    (p, false)
                };
                self.accept(p);
                if kept {
                    self.events.push(ReplanEvent {
                        cycle: k,
                        time_s: t,
                        kind: "kept_plan".into(),
                        message: "the current plan is continued (from its state at T): with the closest safe plan from the measured state the robot falls within the step (simulated with the same controller)".into(),
                    });
                }
            }
            Err(f) => {
                self.events.push(ReplanEvent {
                    cycle: k,
                    time_s: t,
                    kind: "failed".into(),
                    message: format!(
                        "{}; the previous plan is executed to its end instead (it stops on its next foothold)",
                        f.error
                    ),
                });
                if let Some(last) = self.plans.last_mut() {
                    last.final_plan = true;
                }
            }
        }
    }

    /// A replan from the measured state must never be worse than keeping the plan, which is
    /// what the open loop does (issue 20, item 3). When the plan from the measured state is
    /// not capturable (the closest safe plan `from_state`), the plan that continues the
    /// current one (from its state at `T`) is made too, and both are simulated from the
    /// measured state with the same controller, without the pushes still to come, to the end
    /// of the walk (later replans from each plan's state at `T`). The closest safe plan is kept
    /// unless the robot falls with it and not with the continued plan; the continued plan is
    /// then executed from the measured state, reported as not capturable with the gap at its
    /// start.
    fn no_worse_than_keeping_the_plan(
        &self,
        from_state: CyclePlan,
        k: usize,
        t: f64,
        final_plan: bool,
    ) -> (CyclePlan, bool) {
        let Some(active) = self.plans.last() else {
            return (from_state, false);
        };
        let Some(measured) = from_state.requested_state else {
            return (from_state, false);
        };
        let Ok(mut kept) = plan_cycle(
            self.generators,
            &self.scenario.robot,
            &self.scenario.formulation.constraints,
            &self.footholds,
            k,
            Some(active.eval(active.step_time_s)),
            t,
            self.tick,
            final_plan,
        ) else {
            return (from_state, false);
        };
        let falls = |plan: &CyclePlan| self.falls_with(plan, &self.footholds);
        if !falls(&from_state) || falls(&kept) {
            return (from_state, false);
        }
        let e0 = kept.eval(0.0);
        let gap = (0..3)
            .map(|i| (e0[i] - measured[i]).powi(2))
            .sum::<f64>()
            .sqrt();
        kept.outcome = Outcome::NotCapturable {
            error_m: gap,
            binding: Vec::new(),
        };
        kept.requested_state = Some(measured);
        (kept, true)
    }

    /// [`Lookahead::falls_with`] from the current simulated state.
    fn falls_with(&self, plan: &CyclePlan, footholds: &[Foothold]) -> bool {
        self.lookahead().falls_with(plan, footholds)
    }

    /// What [`Walker::falls_with`] simulates from: the simulated state now, apart from the
    /// walker, so a decision can simulate while the walker's footholds are being decided.
    fn lookahead(&self) -> Lookahead<'a> {
        Lookahead {
            scenario: self.scenario,
            generators: self.generators,
            vhip: self.vhip,
            state: self.state,
            last_input: self.last_input,
            tick: self.tick,
        }
    }

    /// Advance one tick. Returns false once the walk has ended.
    pub fn step(&mut self) -> bool {
        if self.end.is_some() {
            return false;
        }
        self.maybe_replan();
        self.maybe_replan_in_step();
        self.maybe_replan_after_touchdown();
        let t = self.time_s();
        while let Some(p) = self.pushes.get(self.next_push) {
            if p.time_s > t + 1e-9 {
                break;
            }
            let dv = p
                .delta_v(self.scenario.mass_kg)
                .unwrap_or_else(Vector2::zeros);
            self.state.dc.x += dv.x;
            self.state.dc.y += dv.y;
            self.applied.push(AppliedPush {
                time_s: t,
                delta_v_mps: [dv.x, dv.y],
                impulse_ns: match p.size {
                    PushSize::ImpulseNs(j) => Some(j),
                    PushSize::VelocityMps(_) => None,
                },
                direction: p.direction.name(),
            });
            self.next_push += 1;
        }
        let Some(plan) = self.plans.last() else {
            self.end = Some((self.tick, End::Timeout));
            return false;
        };
        let cons = &plan.constraints;
        let tau_ticks = self.tick - plan.start_tick;
        let tau = tau_ticks as f64 * TICK_S;
        let tt = plan.step_time_s;
        let end_ticks = 2 * plan.step_ticks;
        let hold = plan.final_plan && tau_ticks >= end_ticks;
        let phase = if hold { Phase::Ss2 } else { plan.phase(tau) };
        let (reference, support): (Reference, &Polygon) = if hold {
            let mut e = plan.eval(2.0 * tt);
            for i in 3..9 {
                e[i] = 0.0;
            }
            let xy = Vector2::new(e[0], e[1]);
            (
                Reference {
                    eta: e,
                    dcm: xy,
                    cop: xy,
                    support_z: cons.next.center.z,
                },
                &cons.polygons[Phase::Ss2.index()],
            )
        } else {
            let e = plan.eval(tau);
            (
                Reference {
                    eta: e,
                    dcm: plan.dcm(tau, &e),
                    cop: plan.cop(tau, &e),
                    support_z: plan.support_z(tau),
                },
                cons.support_polygon(tau),
            )
        };
        let cmd: Command = control(
            &self.state,
            &reference,
            support,
            self.vhip.gravity,
            &self.scenario.gains,
        );

        // Support situation for the fall check (world frame).
        let (prev, cur, next) = (cons.previous, cons.current, cons.next);
        let side = plan.footholds.support;
        let td = cons.phases.touchdown();
        // With push recovery and other step times, the soonest step the walk could still
        // take ([`soonest_step`]): this window's touchdown only while its replan inside
        // the step is still to come.
        let (td_now, td_next, tt_min) = if self.adjusting() {
            soonest_touchdowns(
                &self.scenario.step_adjustment,
                &self.footholds,
                plan,
                tau,
                self.recovery.may_replan(plan.start_tick),
            )
        } else {
            (td, td, tt)
        };
        let (contacts, stance, stance_side, t_left) = match phase {
            Phase::Ds1 => (vec![prev, cur], cur, side, td_now - tau),
            Phase::Ss1 => (vec![cur], cur, side, td_now - tau),
            Phase::Ds2 => (vec![cur, next], next, side.other(), tt + td_next - tau),
            Phase::Ss2 => (
                vec![next],
                next,
                side.other(),
                if hold { 0.0 } else { tt + td_next - tau },
            ),
        };
        let info = StanceInfo {
            support,
            contacts,
            stance,
            stance_side,
            tau: t_left.max(0.0),
            step_time: tt_min,
        };
        let dcm = Some(cmd.dcm).filter(|d| d.iter().all(|v| v.is_finite()));
        let fall = check_fall(
            &self.scenario.robot,
            &info,
            self.scenario.sim.capture_steps,
            self.state.c.z,
            dcm,
        );

        // Metrics.
        let c_ref = Vector3::new(reference.eta[0], reference.eta[1], reference.eta[2]);
        self.metrics.tracking = self.metrics.tracking.max((self.state.c - c_ref).norm());
        self.metrics.saturation = self
            .metrics
            .saturation
            .max((cmd.cop_unclamped - cmd.input.cop).norm());
        // Along the axes of the region's frame (the world's for heading 0, eqs. 19-22).
        let (bounds, bounds_phase) = if hold {
            (next.ranges_in(next.yaw), Phase::Ss2)
        } else {
            (plan.dcm_bounds(tau), phase)
        };
        if let Some(xi) = dcm {
            let d = if crate::constraints::dcm::region_yaw(cons, bounds_phase) == 0.0 {
                distance_outside(bounds[0], xi.x).max(distance_outside(bounds[1], xi.y))
            } else {
                crate::constraints::dcm::distance_outside(cons, bounds_phase, bounds, [xi.x, xi.y])
            };
            self.metrics.dcm_outside = self.metrics.dcm_outside.max(d);
        }
        if !hold && tau_ticks == ((td / TICK_S).round() as u64) {
            self.metrics.steps += 1;
        }

        if self.record {
            let acc = self.vhip.acceleration(&self.state, &cmd.input);
            let mut eta = Eta::zeros();
            for i in 0..3 {
                eta[i] = self.state.c[i];
                eta[3 + i] = self.state.dc[i];
                eta[6 + i] = acc[i];
            }
            let contact = |f: &Foot, on: bool| {
                [
                    f.center.x,
                    f.center.y,
                    f.center.z,
                    if on { 1.0 } else { 0.0 },
                ]
            };
            // Feet of the support side and of the other side.
            let (s_foot, o_foot) = match phase {
                Phase::Ds1 => (contact(&cur, true), contact(&prev, true)),
                Phase::Ss1 => (contact(&cur, true), contact(&prev, false)),
                Phase::Ds2 => (contact(&cur, true), contact(&next, true)),
                Phase::Ss2 => (contact(&cur, false), contact(&next, true)),
            };
            let feet = match side {
                crate::model::robot::Side::Left => [s_foot, o_foot],
                crate::model::robot::Side::Right => [o_foot, s_foot],
            };
            let nan2 = [f64::NAN; 2];
            self.samples.push(Sample {
                t,
                cycle: plan.cycle,
                phase: if hold { "hold" } else { phase.name() },
                eta,
                eta_ref: reference.eta,
                dcm: dcm.map(|d| [d.x, d.y]).unwrap_or(nan2),
                dcm_ref: [reference.dcm.x, reference.dcm.y],
                dcm_bounds: [
                    [bounds[0].min, bounds[0].max],
                    [bounds[1].min, bounds[1].max],
                ],
                cop: [cmd.input.cop.x, cmd.input.cop.y],
                cop_ref: [reference.cop.x, reference.cop.y],
                support_z: reference.support_z,
                omega: cmd.omega,
                feet,
                stance: [
                    info.stance.center.x,
                    info.stance.center.y,
                    info.stance.center.z,
                ],
            });
        }

        if let Some(reason) = fall {
            self.end = Some((self.tick, End::Fell(reason)));
            return false;
        }
        let pushes_pending = self.next_push < self.pushes.len();
        if hold && !pushes_pending {
            if is_stopped(
                &next,
                self.state.dc.norm(),
                dcm,
                self.scenario.sim.stop_speed_mps,
            ) {
                self.end = Some((self.tick, End::Stopped));
                return false;
            }
            let hold_ticks = (self.scenario.sim.max_hold_s / TICK_S).round() as u64;
            if tau_ticks >= end_ticks + hold_ticks {
                self.end = Some((self.tick, End::Timeout));
                return false;
            }
        }
        self.state = self.vhip.step(&self.state, &cmd.input, TICK_S);
        self.last_input = Some(cmd.input);
        self.tick += 1;
        true
    }

    /// Run until the walk time reaches `t` (or the walk ends).
    pub fn run_until(&mut self, t: f64) {
        let target = (t / TICK_S).round() as u64;
        while self.tick < target && self.step() {}
    }

    /// Run to the end and summarise.
    pub fn finish(mut self) -> WalkResult {
        while self.step() {}
        let (end_tick, end) = self.end.clone().unwrap_or((self.tick, End::Timeout));
        let end_t = end_tick as f64 * TICK_S;
        let mut ms: Vec<f64> = self.plans.iter().map(|p| p.report.plan_ms).collect();
        ms.sort_by(f64::total_cmp);
        let median = if ms.is_empty() {
            0.0
        } else if ms.len() % 2 == 1 {
            ms[ms.len() / 2]
        } else {
            0.5 * (ms[ms.len() / 2 - 1] + ms[ms.len() / 2])
        };
        let fold = |f: &dyn Fn(&CyclePlan) -> f64| self.plans.iter().map(f).fold(0.0, f64::max);
        let sc = self.scenario;
        let plan_details = self
            .plans
            .iter()
            .map(|p| {
                let f = p.footholds();
                let r = &p.report;
                PlanSummary {
                    cycle: p.cycle,
                    start_s: p.start_s,
                    step_time_s: p.step_time_s,
                    final_plan: p.final_plan,
                    outcome: match p.outcome {
                        Outcome::Planned => "planned".into(),
                        Outcome::NotCapturable { .. } => "not_capturable".into(),
                    },
                    footholds: f.map(|v| [v.x, v.y, v.z]),
                    violation_max_grid: r.violation_max_grid,
                    violation_max_dense: r.violation_max_dense,
                    cop_outside_support_max_m: r.cop_outside_support_max_m,
                    desired_point_error_max_m: r.desired_point_error_max_m,
                    plan_ms: r.plan_ms,
                }
            })
            .collect();
        // A replan is "pushed" when a push was applied since the previous replan.
        let pushed = |i: usize| {
            let p = &self.plans[i];
            let since = match i.checked_sub(1) {
                Some(j) => self.plans[j].start_s,
                None => f64::NEG_INFINITY,
            };
            self.applied
                .iter()
                .any(|a| a.time_s >= since - 1e-9 && a.time_s <= p.start_s + 1e-9)
        };
        let (mut nc_pushed, mut nc_unpushed) = (0, 0);
        for (i, p) in self.plans.iter().enumerate() {
            if matches!(p.outcome, Outcome::NotCapturable { .. }) {
                if pushed(i) {
                    nc_pushed += 1;
                } else {
                    nc_unpushed += 1;
                }
            }
        }
        let summary = WalkSummary {
            scenario: sc.name.clone(),
            robot: sc.robot.name.clone(),
            mode: self.mode,
            generator: self.generators.name().to_string(),
            formulation: sc.formulation.name.clone(),
            fell: matches!(end, End::Fell(_)),
            fall_time_s: matches!(end, End::Fell(_)).then_some(end_t),
            fall_reason: match &end {
                End::Fell(r) => Some(r.to_string()),
                _ => None,
            },
            stopped: matches!(end, End::Stopped),
            stop_time_s: matches!(end, End::Stopped).then_some(end_t),
            final_speed_mps: self.state.dc.norm(),
            duration_s: end_t,
            steps: self.metrics.steps,
            plans: self.plans.len(),
            plan_ms: MsStats {
                median,
                max: ms.last().copied().unwrap_or(0.0),
            },
            violation_max_grid: fold(&|p| p.report.violation_max_grid),
            violation_max_dense: fold(&|p| p.report.violation_max_dense),
            cop_outside_support_max_m: fold(&|p| p.report.cop_outside_support_max_m),
            desired_point_error_max_m: fold(&|p| p.report.desired_point_error_max_m),
            joins: self.metrics.joins,
            com_tracking_error_max_m: self.metrics.tracking,
            dcm_outside_plan_bounds_max_m: self.metrics.dcm_outside,
            cop_saturation_max_m: self.metrics.saturation,
            not_capturable: nc_pushed + nc_unpushed,
            not_capturable_pushed: nc_pushed,
            not_capturable_unpushed: nc_unpushed,
            replan_events: self.events.clone(),
            pushes: self.applied.clone(),
            brake_time_s: sc.brake_time_s,
            skills: self.generators.skills(),
            learn_ms: self.generators.learn_ms(),
            mass_kg: sc.mass_kg,
            plan_details,
            step_adjustments: self.recovery.adjustments.clone(),
        };
        WalkResult {
            summary,
            plans: self.plans,
            samples: self.samples,
        }
    }
}

/// Learn the skills of `scenario` and walk it once.
pub fn walk(scenario: &Scenario, mode: Mode, record: bool) -> Result<WalkResult, WalkError> {
    let generators = GeneratorSet::lc_kmp(scenario)?;
    walk_with(scenario, &generators, mode, record)
}

/// Walk `scenario` with already learned skills, or with other generators.
pub fn walk_with(
    scenario: &Scenario,
    generators: &GeneratorSet,
    mode: Mode,
    record: bool,
) -> Result<WalkResult, WalkError> {
    Ok(Walker::new(scenario, generators, mode, record)?.finish())
}

//! What to plan: a [`PlanRequest`] (plain data) and its validation into a
//! [`ValidRequest`], the only form in which a request reaches a planner or a baseline.

use super::error::InputError;
use super::footholds::Footholds;
use super::reach::{ReachError, check_reach};
use super::robot::{Robot, StepTiming};
use super::state::{Eta, all_finite};

/// What to plan: three footholds with the support side, optionally the robot's current
/// state, the nominal CoM height over each foothold and the timing of the step the next plan
/// starts with.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanRequest {
    /// The three footholds and the support side.
    pub footholds: Footholds,
    /// The robot's current state (world frame); replaces the first desired point, and the
    /// plan starts at its position and velocity exactly whenever a plan that keeps every
    /// row can (docs/method.md section 13, recursive feasibility).
    pub initial_state: Option<Eta>,
    /// Nominal CoM height above each foothold (previous, current, next) in metres; `None`
    /// uses the robot's `z_c` for all three (eqs. 42-44). Crouching or stretching sets these.
    pub com_heights_m: Option<[f64; 3]>,
    /// In a receding horizon, the timing of the next plan, which starts at this plan's `T`
    /// on `current`, `next` and the foothold after (its step onto that foothold). The plan
    /// then also keeps, at `t = T`, the DCM rows the next plan has at its `t = 0` (eq. 19 on
    /// `current` and `next` with that timing): the state it reaches at `T` is a start the
    /// next plan accepts. `None` (a plan executed to `2T`, or a single plan): no such rows.
    pub next_step: Option<StepTiming>,
    /// A state measured inside the window's first step, after its start (a replan inside
    /// the step, docs/method.md section 15). The plan passes through it exactly, and its
    /// rows are kept and verified from its time on only: the part of the window before it
    /// is past and never executed. `initial_state` is then the first desired point only
    /// (it is not checked for capturability). `None`: the plan starts at `t = 0`.
    pub state_at: Option<TimedState>,
}

/// A state at a local time of the window (world frame), see [`PlanRequest::state_at`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimedState {
    /// Local time of the window, `0 < t_s < T` (s).
    pub t_s: f64,
    /// The state at that time (world frame).
    pub state: Eta,
}

impl PlanRequest {
    /// A request without a current state.
    pub fn new(footholds: Footholds) -> Self {
        PlanRequest {
            footholds,
            initial_state: None,
            com_heights_m: None,
            next_step: None,
            state_at: None,
        }
    }

    /// The same request for a plan that another plan continues at `T`, with the timing
    /// `next` ([`PlanRequest::next_step`]).
    pub fn continued(mut self, next: StepTiming) -> Self {
        self.next_step = Some(next);
        self
    }

    /// The same request starting from the robot's current state (world frame).
    pub fn with_state(mut self, state: Eta) -> Self {
        self.initial_state = Some(state);
        self
    }

    /// The same request passing through `state` (world frame) at local time `t_s` of the
    /// window's first step ([`PlanRequest::state_at`]).
    pub fn with_state_at(mut self, t_s: f64, state: Eta) -> Self {
        self.state_at = Some(TimedState { t_s, state });
        self
    }

    /// The same request with a nominal CoM height over each foothold (previous, current,
    /// next), metres above the foothold.
    pub fn with_com_heights(mut self, heights_m: [f64; 3]) -> Self {
        self.com_heights_m = Some(heights_m);
        self
    }

    /// Check the request for `robot`, once: both steps within reach ([`check_reach`]), a
    /// finite current state, a state inside the window at a time within its first step,
    /// nominal CoM heights within the robot's height limits and the
    /// next step's timing within [`StepTiming::check`]'s bounds.
    pub fn validate(&self, robot: &Robot) -> Result<ValidRequest, RequestError> {
        check_reach(robot, &self.footholds).map_err(RequestError::Reach)?;
        if let Some(next) = &self.next_step {
            next.check()
                .map_err(|e| RequestError::Input(e.with_field("next_step")))?;
        }
        if self.initial_state.as_ref().is_some_and(|s| !all_finite(s)) {
            return Err(RequestError::Input(InputError::field(
                "initial_state",
                "the current state must be finite",
            )));
        }
        if let Some(at) = &self.state_at {
            if !all_finite(&at.state) {
                return Err(RequestError::Input(InputError::field(
                    "state_at",
                    "the state inside the window must be finite",
                )));
            }
            let t = robot.step_time_s;
            if !(at.t_s > 0.0 && at.t_s < t) {
                return Err(RequestError::Input(InputError::field(
                    "state_at",
                    format!(
                        "the time of the state inside the window is {} s; it must lie inside the first step, 0 < t < T = {t} s",
                        at.t_s
                    ),
                )));
            }
        }
        let heights = self
            .com_heights_m
            .unwrap_or([robot.nominal_com_height_m; 3]);
        for (h, name) in heights.iter().zip(["previous", "current", "next"]) {
            if !robot.height_m.contains(*h, 1e-12) {
                return Err(RequestError::Input(InputError::field(
                    "com_heights_m",
                    format!(
                        "nominal CoM height {h} m over the {name} foothold is outside the robot's height limits [{}, {}] m",
                        robot.height_m.min, robot.height_m.max
                    ),
                )));
            }
        }
        Ok(ValidRequest {
            request: self.clone(),
            heights,
        })
    }
}

/// A request that passed [`PlanRequest::validate`] for a robot (it exists only validated).
#[derive(Debug, Clone, PartialEq)]
pub struct ValidRequest {
    request: PlanRequest,
    heights: [f64; 3],
}

impl ValidRequest {
    /// The footholds (both steps within reach).
    pub fn footholds(&self) -> &Footholds {
        &self.request.footholds
    }

    /// The current state, finite, if one was given.
    pub fn initial_state(&self) -> Option<&Eta> {
        self.request.initial_state.as_ref()
    }

    /// The state inside the window, finite and within the first step, if one was given.
    pub fn state_at(&self) -> Option<&TimedState> {
        self.request.state_at.as_ref()
    }

    /// The nominal CoM heights over previous, current and next (the robot's `z_c` where
    /// none were given), within the robot's height limits.
    pub fn heights(&self) -> [f64; 3] {
        self.heights
    }

    /// The request as given.
    pub fn request(&self) -> &PlanRequest {
        &self.request
    }
}

/// Why a request is not valid for a robot.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RequestError {
    /// A step is beyond the robot's reach.
    #[error("{0}")]
    Reach(ReachError),
    /// A value is out of range (non-finite state, CoM height beyond the limits).
    #[error("{0}")]
    Input(InputError),
}

impl RequestError {
    /// As an input error naming the request field (`current`, `next`, `initial_state`,
    /// `com_heights_m`).
    pub fn into_input(self) -> InputError {
        match self {
            RequestError::Reach(e) => InputError::field(e.step.to(), e.reason),
            RequestError::Input(e) => e,
        }
    }
}

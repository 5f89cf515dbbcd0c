//! One request as the canonical-frame problem the planner solves: the request validated
//! once ([`PlanRequest::validate`]), the frame of its support foot, its rows (Sections
//! IV-V on the canonical footholds, built once per plan) and its desired points (Section VI).

use crate::constraints::Constraints;
use crate::constraints::diagnose;
use crate::learn::Skill;
use crate::model::{Eta, Footholds, PlanRequest, RequestError};

use super::desired::{DesiredPoint, desired_points_with_heights};
use super::error::PlanError;
use super::frame::Frame;

/// The canonical-frame problem of one request.
pub(crate) struct Problem {
    /// The footholds as requested (world frame).
    pub(crate) world: Footholds,
    pub(crate) frame: Frame,
    /// The desired points in the canonical frame.
    pub(crate) desired_c: [DesiredPoint; 4],
    /// Their states, for the linear term.
    pub(crate) desired_mu: [Eta; 4],
    /// The rows in the canonical frame.
    pub(crate) cons: Constraints,
    /// The DCM shift (m) and rows of a projected initial state
    /// ([`PlannerSettings::project_uncapturable_state`](super::PlannerSettings)).
    pub(crate) projected: Option<(f64, Vec<String>)>,
    /// The state the plan starts from (canonical frame; projected if it was), if one was
    /// given.
    pub(crate) start: Option<Eta>,
    /// The state inside the window the plan passes through, `(t, eta)` (canonical frame),
    /// if one was given ([`PlanRequest::state_at`]).
    pub(crate) state_at: Option<(f64, Eta)>,
}

impl Problem {
    /// The time the plan's rows begin at (s): that of the state inside the window, else 0.
    pub(crate) fn rows_from_s(&self) -> f64 {
        self.state_at.map_or(0.0, |(t, _)| t)
    }

    /// Validate `request` for the skill's robot and set up its canonical-frame problem. A
    /// current state outside the rows at `t = 0` is refused (phase one), or, with
    /// `project_state`, moved to the nearest capturable state.
    #[cfg(feature = "apps")]
    pub(crate) fn new(
        skill: &Skill,
        request: &PlanRequest,
        project_state: bool,
    ) -> Result<Problem, PlanError> {
        Self::new_in(skill, request, project_state, None)
    }

    /// [`Problem::new`] with the rows built in the buffers of `recycled` (an earlier
    /// problem's), so that a replan allocates nothing here.
    pub(crate) fn new_in(
        skill: &Skill,
        request: &PlanRequest,
        project_state: bool,
        recycled: Option<Constraints>,
    ) -> Result<Problem, PlanError> {
        let robot = &skill.robot;
        let valid = request.validate(robot).map_err(|e| match e {
            RequestError::Reach(e) => PlanError::Infeasible(diagnose::from_reach(robot, e)),
            RequestError::Input(e) => PlanError::Input(e),
        })?;
        let world = *valid.footholds();
        let frame = Frame::of(&world);
        let canon_f = frame.footholds_to_canonical(&world);
        let mut canon_state = valid.initial_state().map(|s| frame.to_canonical(s));
        let spec = &skill.formulation.constraints;
        let mut cons = match recycled {
            Some(mut c) => {
                c.rebuild(robot, &canon_f, spec);
                c
            }
            None => Constraints::new(robot, &canon_f, spec.clone()),
        };
        // A plan that another continues keeps that plan's start rows at T.
        cons.set_next_step(valid.request().next_step.as_ref());
        let mut projected = None;
        let state_at = valid
            .state_at()
            .map(|at| (at.t_s, frame.to_canonical(&at.state)));
        // With a state inside the window, the start is the first desired point only: the
        // part before that state is past, so the start need not be capturable.
        if let Some(state) = canon_state.as_mut().filter(|_| state_at.is_none()) {
            // Phase one: a state outside the rows at t = 0 cannot start any safe plan.
            if let Err(e) = diagnose::check_state(&cons, state) {
                match diagnose::nearest_capturable_state(&cons, state) {
                    Some((near, shift, rows)) if project_state => {
                        *state = near;
                        projected = Some((shift, rows));
                    }
                    _ => return Err(PlanError::Infeasible(e)),
                }
            }
        }
        let desired_c =
            desired_points_with_heights(robot, &canon_f, valid.heights(), canon_state.as_ref());
        let desired_mu = desired_c.map(|d| d.eta);
        Ok(Problem {
            world,
            frame,
            desired_c,
            desired_mu,
            cons,
            projected,
            start: canon_state,
            state_at,
        })
    }
}

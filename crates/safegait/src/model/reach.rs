//! Whether both steps of a plan are within the robot's reach (the step limits of eq. 6
//! that the one-step capture region of eq. 17 is built from, and the rise for which the
//! height bounds (23) can hold on both feet in double support).

use std::fmt;

use super::error::num;
use super::footholds::Footholds;
use super::limits::RISE_CLEARANCE_M;
use super::robot::Robot;

/// Which of a plan's two steps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepOnto {
    /// The step onto `current`, made standing on `previous` (it has just landed at `t = 0`).
    Current,
    /// The step onto `next`, made standing on `current` (it lands at `t = T - T_d/2`).
    Next,
}

impl StepOnto {
    /// The foothold the step lands on (`current`, `next`): the request field to change.
    pub fn to(self) -> &'static str {
        match self {
            StepOnto::Current => "current",
            StepOnto::Next => "next",
        }
    }

    /// The foothold the step is made from (`previous`, `current`).
    pub fn from(self) -> &'static str {
        match self {
            StepOnto::Current => "previous",
            StepOnto::Next => "current",
        }
    }
}

/// Which limit a step breaks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReachLimit {
    /// Step length `l_x` (eq. 6); also non-finite coordinates.
    Length,
    /// Step width `l_y` (eq. 6), including crossing feet.
    Width,
    /// Rise between consecutive footholds (eq. 23 on both feet in double support).
    Rise,
}

/// A step beyond the robot's reach.
#[derive(Debug, Clone, PartialEq)]
pub struct ReachError {
    /// Which step.
    pub step: StepOnto,
    /// Which limit.
    pub limit: ReachLimit,
    /// What is wrong, with the numbers and the limits.
    pub reason: String,
}

impl fmt::Display for ReachError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.reason)
    }
}

impl std::error::Error for ReachError {}

/// Both steps of a plan within the robot's reach: the step onto `current` (made standing on
/// `previous`) and the step onto `next` (made standing on `current`), in length, width
/// (feet must not cross) and rise. Non-finite coordinates are refused as a length error.
pub fn check_reach(robot: &Robot, f: &Footholds) -> Result<(), ReachError> {
    let steps = [
        (StepOnto::Current, f.current - f.previous, f.support.other()),
        (StepOnto::Next, f.next - f.current, f.support),
    ];
    for (step, l, stance) in steps {
        let (from, to) = (step.from(), step.to());
        let fail = |limit, reason: String| ReachError {
            step,
            limit,
            reason,
        };
        if !l.iter().all(|v| v.is_finite()) {
            return Err(fail(
                ReachLimit::Length,
                format!("the footholds `{from}` and `{to}` must have finite coordinates"),
            ));
        }
        let lx = robot.step_length_m;
        if !lx.contains(l.x, 1e-12) {
            return Err(fail(
                ReachLimit::Length,
                format!(
                    "step from `{from}` to `{to}` has length {:.4} m, outside the robot's step length limits [{}, {}] m",
                    l.x, lx.min, lx.max
                ),
            ));
        }
        let ly = robot.step_width(stance);
        if !ly.contains(l.y, 1e-12) {
            let why = if l.y * stance.y_sign() <= 0.0 {
                " (the feet would cross)"
            } else {
                ""
            };
            return Err(fail(
                ReachLimit::Width,
                format!(
                    "step from `{from}` ({} foot) to `{to}` has lateral offset {:.4} m, outside [{}, {}] m{why}",
                    stance.name(),
                    l.y,
                    ly.min,
                    ly.max
                ),
            ));
        }
        // Eq. (23) on both feet of a double support leaves the CoM a height window of
        // `height range - |rise|`, which the planner tightens by its margins on both sides:
        // a rise within `RISE_CLEARANCE_M` of the height range leaves no plan, and is refused
        // here, by name, rather than by the QP with a list of conflicting rows.
        let window = robot.height_m.width() - l.z.abs();
        if l.z.abs() <= robot.max_step_rise_m + 1e-12 && window < RISE_CLEARANCE_M {
            return Err(fail(
                ReachLimit::Rise,
                format!(
                    "step from `{from}` to `{to}` rises {} m, at the robot's limit of {} m: the CoM height window over both feet in double support (eq. 23) would be {} m wide, less than the {} m a plan needs",
                    num(l.z.abs()),
                    num(robot.max_step_rise_m),
                    num(window.max(0.0)),
                    num(RISE_CLEARANCE_M)
                ),
            ));
        }
        if l.z.abs() > robot.max_step_rise_m + 1e-12 {
            return Err(fail(
                ReachLimit::Rise,
                format!(
                    "step from `{from}` to `{to}` rises {:.4} m, beyond the robot's limit of {} m (vertical bounds (23) cannot hold on both feet)",
                    l.z, robot.max_step_rise_m
                ),
            ));
        }
    }
    Ok(())
}

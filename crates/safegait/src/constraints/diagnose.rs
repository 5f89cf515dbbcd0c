//! Why a request cannot be planned: a typed infeasibility that names the step, the phase,
//! the time and the constraint family that cannot be met.
//!
//! Two sources, both exact:
//!
//! - **phase one** ([`check_reach`], [`check_state`]), before any QP is built: conditions that no
//!   trajectory can meet whatever its shape — a step longer, wider or higher than the robot's
//!   limits (the one-step capture region of eq. 17 is built from them, and (23) cannot hold
//!   on both feet in double support for a rise beyond `height.max - height.min`), crossing
//!   feet, and a current state that already violates a DCM or height row at `t = 0` (the
//!   state is not capturable as modelled: eqs. 19, 23, 26 hold at `t = 0` only for states
//!   inside them, and the plan must start at the state);
//! - **the QP's Farkas certificate** ([`from_certificate`]): when the rows are jointly
//!   infeasible, the dual active-set solver returns the row it could not add and the rows
//!   that prevent it; the first row's label carries its phase, time and family.

use std::fmt;

use serde::Serialize;

use crate::constraints::{Constraints, Family, Label, Phase, PhaseTimes};
use crate::model::reach::{self, ReachError, ReachLimit, StepOnto};
use crate::model::{Eta, Footholds, Robot};

/// Slack (row units) by which a given current state may violate a row at `t = 0` before it
/// is refused as not capturable (round-off in a state copied from a previous plan).
pub const STATE_TOL: f64 = 1e-9;

/// Which of the plan's two steps an infeasibility belongs to (docs/method.md section 2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Step {
    /// `[0, T - T_d/2)`: standing on `current` (the step onto `current` has just been made).
    First,
    /// `[T - T_d/2, 2T]`: the swing foot lands on `next` and the robot must stop there.
    Second,
}

impl Step {
    /// The step a phase belongs to.
    pub fn of(phase: Phase) -> Step {
        match phase {
            Phase::Ds1 | Phase::Ss1 => Step::First,
            Phase::Ds2 | Phase::Ss2 => Step::Second,
        }
    }

    /// Human-readable name.
    pub fn name(self) -> &'static str {
        match self {
            Step::First => "first step (on the current foothold)",
            Step::Second => "second step (onto the next foothold)",
        }
    }
}

/// The kind of constraint that cannot be met.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ConstraintFamily {
    /// Step length limits `l_x` (eq. 6, the one-step region of eq. 17).
    StepLength,
    /// Step width limits `l_y` (eq. 6), including crossing feet.
    StepWidth,
    /// Rise between consecutive footholds (eq. 23 on both feet in double support).
    StepRise,
    /// Change of heading between consecutive feet beyond the robot's turning limits.
    StepTurn,
    /// One of the constraint rows of a plan.
    Row(Family),
}

impl ConstraintFamily {
    /// Lower-case name (`step-length`, ..., `dcm`, `cop`, `vertical`, `omega`, `friction`).
    pub fn name(self) -> &'static str {
        match self {
            ConstraintFamily::StepLength => "step-length",
            ConstraintFamily::StepWidth => "step-width",
            ConstraintFamily::StepRise => "step-rise",
            ConstraintFamily::StepTurn => "step-turn",
            ConstraintFamily::Row(f) => f.name(),
        }
    }
}

/// How the infeasibility was established.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Source {
    /// A check of the request before solving (reach, rise, the state at `t = 0`).
    PhaseOne,
    /// The QP's Farkas certificate.
    Certificate,
}

/// A request that cannot be planned, and why.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Infeasibility {
    /// Which step.
    pub step: Step,
    /// Which phase (eq. 18).
    pub phase: Phase,
    /// Time in the plan (s).
    pub t_s: f64,
    /// The family of the constraint that cannot be met.
    pub family: ConstraintFamily,
    /// The constraint: a row label, or the step between two named footholds.
    pub constraint: String,
    /// The request field to change (`previous`, `current`, `next`, `initial_state`), if one.
    pub field: Option<String>,
    /// What is wrong and what would be needed.
    pub reason: String,
    /// Rows that prevent it (from the certificate; empty for phase-one findings).
    pub conflicting: Vec<String>,
    /// How it was found.
    pub source: Source,
}

impl fmt::Display for Infeasibility {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}, phase {} at t = {:.3} s, {} constraint {}: {}",
            self.step.name(),
            self.phase.name(),
            self.t_s,
            self.family.name(),
            self.constraint,
            self.reason
        )?;
        if !self.conflicting.is_empty() {
            let shown = self.conflicting.len().min(SHOWN_CONFLICTS);
            write!(
                f,
                "; together with: {}",
                self.conflicting[..shown].join("; ")
            )?;
            if self.conflicting.len() > shown {
                write!(f, "; and {} more rows", self.conflicting.len() - shown)?;
            }
        }
        Ok(())
    }
}

impl std::error::Error for Infeasibility {}

/// Both steps of a plan within the robot's reach ([`reach::check_reach`]), as an
/// infeasibility that names the step, phase and time: the step onto `current` is the first
/// step's double support at `t = 0`, the step onto `next` lands at `t = T - T_d/2`.
pub fn check_reach(robot: &Robot, f: &Footholds) -> Result<(), Box<Infeasibility>> {
    reach::check_reach(robot, f).map_err(|e| from_reach(robot, e))
}

/// A reach failure ([`reach::check_reach`]) as a phase-one infeasibility.
pub fn from_reach(robot: &Robot, e: ReachError) -> Box<Infeasibility> {
    let (phase, t) = match e.step {
        StepOnto::Current => (Phase::Ds1, 0.0),
        StepOnto::Next => (Phase::Ds2, PhaseTimes::of(robot).touchdown()),
    };
    let family = match e.limit {
        ReachLimit::Length => ConstraintFamily::StepLength,
        ReachLimit::Width => ConstraintFamily::StepWidth,
        ReachLimit::Rise => ConstraintFamily::StepRise,
        ReachLimit::Turn => ConstraintFamily::StepTurn,
    };
    Box::new(Infeasibility {
        step: Step::of(phase),
        phase,
        t_s: t,
        family,
        constraint: format!("step `{}` -> `{}`", e.step.from(), e.step.to()),
        field: Some(e.step.to().to_string()),
        reason: e.reason,
        conflicting: Vec::new(),
        source: Source::PhaseOne,
    })
}

/// The rows a current state must already hold at `t = 0`: DCM and height. Rows that involve
/// the acceleration (CoP, omega, friction) are the plan's to meet.
fn phase_one_rows(cons: &Constraints) -> Vec<crate::constraints::Row> {
    cons.rows(0.0).into_iter().filter(is_phase_one).collect()
}

/// Whether a row at `t = 0` is one of [`phase_one_rows`].
fn is_phase_one(row: &crate::constraints::Row) -> bool {
    matches!(row.label.family, Family::Dcm | Family::Vertical)
}

/// The capturable state nearest to `state` by a change of CoM velocity only, for a state
/// whose DCM lies outside the capture region at `t = 0` ([`check_state`]): each violated
/// DCM row `g^T eta >= c` (eqs. 19, 26; the DCM is `c + dc/omega`) is met, with 1e-6 m to
/// spare, by the least change of the velocity along that row's velocity coefficients;
/// repeated while a row is violated (the x and y rows are independent, the omega variants of
/// one axis are met by the larger of their changes). Returns the new state, the largest DCM
/// shift (m) and the labels of the rows that needed it; `None` when a height row is violated
/// (no velocity change can fix that) or the rows do not hold after a few passes.
pub fn nearest_capturable_state(
    cons: &Constraints,
    state: &Eta,
) -> Option<(Eta, f64, Vec<String>)> {
    let rows = phase_one_rows(cons);
    let mut out = *state;
    let mut shift: f64 = 0.0;
    let mut moved = Vec::new();
    for _ in 0..8 {
        let mut clean = true;
        for row in &rows {
            let slack = row.slack(&out);
            if !slack.is_finite() {
                return None;
            }
            if slack >= -STATE_TOL {
                continue;
            }
            clean = false;
            let gv: f64 = (3..6).map(|k| row.g[k] * row.g[k]).sum();
            if row.label.family != Family::Dcm || gv <= 0.0 {
                return None;
            }
            // Slack after the change: slack + alpha |g_v|^2 = 1e-6 (m, in DCM units).
            let alpha = (1e-6 - slack) / gv;
            for k in 3..6 {
                out[k] += alpha * row.g[k];
            }
            shift = shift.max(1e-6 - slack);
            let name = row.label.to_string();
            if !moved.contains(&name) {
                moved.push(name);
            }
        }
        if clean {
            return Some((out, shift, moved));
        }
    }
    None
}

/// A current state (world frame) that violates a DCM or height row at `t = 0` is not
/// capturable: no plan that starts at it keeps those rows. `cons` are the plan's rows in the
/// same frame as `state`. Rows that involve the acceleration (CoP, omega, friction) are not
/// checked: the plan starts at the state's position, and its acceleration is the planner's
/// to choose.
pub fn check_state(cons: &Constraints, state: &Eta) -> Result<(), Box<Infeasibility>> {
    let mut worst: Option<(f64, Label)> = None;
    // The rows of `phase_one_rows`, without collecting them (a replan checks its state).
    cons.for_each_row(0.0, |row| {
        if !is_phase_one(&row) {
            return;
        }
        // `violation` is `max(0, -slack)`, which hides a NaN slack: test the slack itself.
        let slack = row.slack(state);
        let v = if slack.is_nan() {
            f64::INFINITY
        } else {
            (-slack).max(0.0)
        };
        if v > STATE_TOL && worst.is_none_or(|(w, _)| v > w) {
            worst = Some((v, row.label));
        }
    });
    match worst {
        None => Ok(()),
        Some((v, label)) => {
            let what = match label.family {
                Family::Dcm => {
                    "the state's DCM c + dc/omega lies outside the capture region of the first double support (eqs. 19, 26)"
                }
                _ => {
                    "the state's CoM height over a foot in contact is outside the height limits (eq. 23)"
                }
            };
            Err(Box::new(Infeasibility {
                step: Step::First,
                phase: label.phase,
                t_s: 0.0,
                family: ConstraintFamily::Row(label.family),
                constraint: label.to_string(),
                field: Some("initial_state".into()),
                reason: format!("the current state is not capturable: {what}, by {v:.4} m"),
                conflicting: Vec::new(),
                source: Source::PhaseOne,
            }))
        }
    }
}

/// How many rows of a certificate [`Infeasibility`]'s message shows (all are kept in
/// [`Infeasibility::conflicting`]).
pub const SHOWN_CONFLICTS: usize = 5;

/// The infeasibility named by a QP certificate: the row that could not be added (`violated`,
/// if its label is known) and the rows that prevent it, `(label, row index, weight)`, listed
/// by decreasing weight.
pub fn from_certificate(
    violated: Option<&Label>,
    mut certificate: Vec<(Option<String>, usize, f64)>,
) -> Infeasibility {
    certificate.sort_by(|a, b| b.2.abs().total_cmp(&a.2.abs()).then(a.1.cmp(&b.1)));
    let conflicting: Vec<String> = certificate
        .into_iter()
        .map(|(label, i, w)| match label {
            Some(l) => format!("{l} (weight {w:.3e})"),
            None => format!("row {i} (weight {w:.3e})"),
        })
        .collect();
    match violated {
        Some(l) => Infeasibility {
            step: Step::of(l.phase),
            phase: l.phase,
            t_s: l.t,
            family: ConstraintFamily::Row(l.family),
            constraint: l.to_string(),
            field: None,
            reason: if conflicting.is_empty() {
                // A certificate of the row alone: its coefficients vanish (e.g. a row on
                // the acceleration at 2T, where every plan is at rest) and its bound fails.
                "no trajectory of the skill satisfies this row, whatever the others: it does not depend on the plan at this time and its bound fails".into()
            } else {
                "no trajectory of the skill satisfies this row together with the others".into()
            },
            conflicting,
            source: Source::Certificate,
        },
        None => Infeasibility {
            step: Step::First,
            phase: Phase::Ds1,
            t_s: 0.0,
            family: ConstraintFamily::Row(Family::Dcm),
            constraint: "an unlabelled row".into(),
            field: None,
            reason: "the QP is infeasible".into(),
            conflicting,
            source: Source::Certificate,
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::constraints::ConstraintSpec;
    use crate::model::footholds::Task;

    #[test]
    fn a_pushed_state_is_moved_to_the_nearest_capturable_one_by_its_velocity() {
        let r = Robot::walker2();
        let f = Task::Task1.footholds(&r);
        let cons = Constraints::new(&r, &f, ConstraintSpec::safegait());
        // At rest between the feet, then pushed forward and sideways hard enough that the
        // DCM leaves the first double support's region.
        let mut state = Eta::zeros();
        state[0] = (f.previous.x + f.current.x) / 2.0;
        state[1] = (f.previous.y + f.current.y) / 2.0;
        state[2] = f.current.z + r.nominal_com_height_m;
        assert!(check_state(&cons, &state).is_ok());
        state[3] = 1.2;
        state[4] = -0.9;
        assert!(check_state(&cons, &state).is_err());
        let (near, shift, rows) = nearest_capturable_state(&cons, &state).unwrap();
        assert!(check_state(&cons, &near).is_ok(), "{near:?}");
        assert!(!rows.is_empty() && rows.iter().all(|l| l.starts_with("dcm/ds1/")));
        // Only the horizontal velocity moves, and toward less speed.
        for k in [0, 1, 2, 5, 6, 7, 8] {
            assert_eq!(near[k], state[k], "component {k}");
        }
        assert!(near[3] < state[3] && near[4] > state[4]);
        // Least change: stopping short of it (per axis) is not capturable.
        for axis in [3, 4] {
            let mut short = near;
            short[axis] = state[axis] + 0.99 * (near[axis] - state[axis]);
            assert!(check_state(&cons, &short).is_err(), "axis {axis}");
        }
        // The DCM shift: the velocity change over omega, up to the largest omega bound.
        let dv = (near[3] - state[3]).abs().max((near[4] - state[4]).abs());
        let (wlo, whi) = (r.omega_per_s.min, r.omega_per_s.max);
        assert!(
            shift <= dv / wlo + 1e-9 && shift >= dv / whi - 1e-9,
            "{shift} {dv}"
        );
        // A height outside the limits cannot be fixed by the velocity.
        let mut low = state;
        low[2] = f.current.z + r.height_m.min - 0.05;
        assert!(nearest_capturable_state(&cons, &low).is_none());
    }

    #[test]
    fn reach_failures_name_step_phase_time_and_family() {
        let r = Robot::walker2();
        let mut f = Task::Task1.footholds(&r);
        f.next.x = f.current.x + 0.6;
        let e = check_reach(&r, &f).unwrap_err();
        assert_eq!(e.step, Step::Second);
        assert_eq!(e.phase, Phase::Ds2);
        assert!((e.t_s - 0.63).abs() < 1e-12);
        assert_eq!(e.family, ConstraintFamily::StepLength);
        let mut f = Task::Task1.footholds(&r);
        f.current.y = f.previous.y + 0.01; // onto `current` from the left foot, to its left
        let e = check_reach(&r, &f).unwrap_err();
        assert_eq!(e.family, ConstraintFamily::StepWidth);
        assert_eq!((e.step, e.phase, e.t_s), (Step::First, Phase::Ds1, 0.0));
        assert!(e.reason.contains("cross"), "{e}");
        let mut f = Task::Task1.footholds(&r);
        f.next.z = 0.25;
        let e = check_reach(&r, &f).unwrap_err();
        assert_eq!(e.family, ConstraintFamily::StepRise);
        assert!(check_reach(&r, &Task::Task2.footholds(&r)).is_ok());
    }

    #[test]
    fn a_state_outside_the_capture_region_is_refused_at_t0() {
        let r = Robot::walker2();
        let f = Task::Task1.footholds(&r);
        let cons = Constraints::new(&r, &f, ConstraintSpec::safegait());
        let mut s = Eta::zeros();
        s[0] = (f.previous.x + f.current.x) / 2.0;
        s[1] = (f.previous.y + f.current.y) / 2.0;
        s[2] = r.nominal_com_height_m;
        assert!(check_state(&cons, &s).is_ok());
        s[4] = -3.0;
        let e = check_state(&cons, &s).unwrap_err();
        assert_eq!(e.family, ConstraintFamily::Row(Family::Dcm));
        assert_eq!(e.phase, Phase::Ds1);
        s[4] = 0.0;
        s[2] = 1.5;
        let e = check_state(&cons, &s).unwrap_err();
        assert_eq!(e.family, ConstraintFamily::Row(Family::Vertical));
        s[2] = f64::NAN;
        assert!(check_state(&cons, &s).is_err());
    }
}

//! Labelled linear constraint rows `g^T eta(t) >= c` (Section IV-C and V-A, eqs. 18-28).
//!
//! Every row carries a [`Label`] (family, phase, axis or edge, bound, omega extreme or foot,
//! time) so that violations and active sets are reported by name. The families:
//! - [`dcm`]: capture-region bounds on the DCM, eqs. (19)-(22), linearised by (26)-(28);
//! - [`vertical`]: height (23) and omega viability (24), per foot in contact;
//! - [`friction`]: eq. (25);
//! - [`cop`]: the CoP of eq. (7) inside the support region for both omega extremes (not in
//!   the paper; see docs/method.md section 7, lever L2).
//!
//! A [`Constraints`] value holds everything a plan's rows depend on (robot bounds, the three
//! footholds, the phase times and the options), and produces the rows at any time `t`.

#[doc(hidden)]
pub mod compiled;
pub mod cop;
pub mod dcm;
pub mod diagnose;
pub mod friction;
pub mod geometry;
pub mod vertical;

use std::fmt;

use serde::Serialize;

use crate::model::footholds::Footholds;
use crate::model::robot::{Interval, Robot, Side, StepTiming};
use crate::model::state::Eta;
use geometry::{Foot, Polygon};

/// The constraint families.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Family {
    /// DCM inside the capture region of the phase, eqs. (19)-(22), (26).
    Dcm,
    /// CoP (eq. 7) inside the support region for both omega extremes.
    Cop,
    /// `z_lo <= c_z - d_z <= z_hi`, eq. (23).
    Vertical,
    /// omega viability, eq. (24).
    Omega,
    /// friction, eq. (25).
    Friction,
    /// The plan starts at the requested state: equalities on the position and velocity at
    /// `t = 0` (not one of the rows of Section IV: the planner's exact start,
    /// docs/method.md section 13). Not in [`Family::ALL`] and never a violation.
    Start,
}

impl Family {
    /// Every family of constraint rows, in the order of [`Family::index`] ([`Family::Start`]
    /// is not one).
    pub const ALL: [Family; 5] = [
        Family::Dcm,
        Family::Cop,
        Family::Vertical,
        Family::Omega,
        Family::Friction,
    ];

    /// Index 0..5 in [`Family::ALL`] (per-family tables); 5 for [`Family::Start`].
    pub fn index(self) -> usize {
        self as usize
    }

    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Family::Dcm => "dcm",
            Family::Cop => "cop",
            Family::Vertical => "vertical",
            Family::Omega => "omega",
            Family::Friction => "friction",
            Family::Start => "start",
        }
    }

    /// Unit of the row values of this family.
    pub fn unit(self) -> &'static str {
        match self {
            Family::Dcm | Family::Cop | Family::Vertical | Family::Start => "m",
            Family::Omega | Family::Friction => "m/s^2",
        }
    }
}

/// The four phases of a two-step plan, eq. (18).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Phase {
    /// 1st double support `[0, T_d/2]`: previous and current foot.
    Ds1,
    /// 1st single support `(T_d/2, T - T_d/2)`: current foot.
    Ss1,
    /// 2nd double support `[T - T_d/2, T + T_d/2]`: current and next foot.
    Ds2,
    /// 2nd single support `(T + T_d/2, 2T]`: next foot (zero-step: passive safety).
    Ss2,
}

impl Phase {
    /// All phases in time order.
    pub const ALL: [Phase; 4] = [Phase::Ds1, Phase::Ss1, Phase::Ds2, Phase::Ss2];

    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Phase::Ds1 => "ds1",
            Phase::Ss1 => "ss1",
            Phase::Ds2 => "ds2",
            Phase::Ss2 => "ss2",
        }
    }

    /// Index 0..4.
    pub fn index(self) -> usize {
        self as usize
    }

    /// True for the double-support phases.
    pub fn is_double(self) -> bool {
        matches!(self, Phase::Ds1 | Phase::Ds2)
    }
}

/// Which side of a two-sided bound a row is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Bound {
    /// `value >= lower`.
    Lower,
    /// `value <= upper`.
    Upper,
}

/// One of the three footholds of a plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum FootId {
    /// `d^{i-1}`.
    Previous,
    /// `d^i`.
    Current,
    /// `d^{i+1}`.
    Next,
}

impl FootId {
    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            FootId::Previous => "previous",
            FootId::Current => "current",
            FootId::Next => "next",
        }
    }
}

/// What distinguishes rows of one family, phase and bound.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Variant {
    /// Evaluated with `omega_lo` (eq. 26, first line).
    OmegaLo,
    /// Evaluated with `omega_hi`.
    OmegaHi,
    /// For this foot in contact.
    Foot(FootId),
    /// Nothing further.
    Single,
    /// A DCM row of the next plan's start, imposed at this plan's `T`, with `omega_lo`
    /// ([`Constraints::next_start`]).
    NextStartLo,
    /// The same with `omega_hi`.
    NextStartHi,
    /// A start row ([`Family::Start`]) on the position.
    Position,
    /// A start row on the velocity.
    Velocity,
}

/// Where in the state a row acts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Axis {
    /// x.
    X,
    /// y.
    Y,
    /// z.
    Z,
    /// Edge `k` of a support polygon.
    Edge(u8),
}

impl Axis {
    /// Name (`x`, `y`, `z`, `edge3`).
    pub fn name(self) -> String {
        self.to_string()
    }
}

impl fmt::Display for Axis {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Axis::X => f.write_str("x"),
            Axis::Y => f.write_str("y"),
            Axis::Z => f.write_str("z"),
            Axis::Edge(k) => write!(f, "edge{k}"),
        }
    }
}

/// The name of one constraint row.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Label {
    /// Family.
    pub family: Family,
    /// Phase the row belongs to.
    pub phase: Phase,
    /// Axis or polygon edge.
    pub axis: Axis,
    /// Lower or upper side.
    pub bound: Bound,
    /// Omega extreme or foot.
    pub variant: Variant,
    /// Time of the row (s).
    pub t: f64,
}

impl Label {
    /// The label without its time (identifies the same constraint across times).
    pub fn key(&self) -> (Family, Phase, Axis, Bound, Variant) {
        (self.family, self.phase, self.axis, self.bound, self.variant)
    }
}

impl fmt::Display for Label {
    /// `family/phase/axis/bound (variant) at t=0.123 s`, without temporary strings (the
    /// planner names every active row of every plan).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.family == Family::Start {
            // `start/x/position at t=0.000 s`: an equality has no lower or upper side.
            let what = match self.variant {
                Variant::Velocity => "velocity",
                _ => "position",
            };
            return write!(f, "start/{}/{what} at t={:.3} s", self.axis, self.t);
        }
        let bound = match self.bound {
            Bound::Lower => "lower",
            Bound::Upper => "upper",
        };
        write!(
            f,
            "{}/{}/{}/{bound}",
            self.family.name(),
            self.phase.name(),
            self.axis
        )?;
        match self.variant {
            Variant::OmegaLo => f.write_str(" (omega_lo)")?,
            Variant::OmegaHi => f.write_str(" (omega_hi)")?,
            Variant::Foot(foot) => write!(f, " ({} foot)", foot.name())?,
            Variant::Single | Variant::Position | Variant::Velocity => {}
            Variant::NextStartLo => f.write_str(" (next plan's start, omega_lo)")?,
            Variant::NextStartHi => f.write_str(" (next plan's start, omega_hi)")?,
        }
        write!(f, " at t={:.3} s", self.t)
    }
}

/// One linear row `g^T eta(t) >= c` in the units of its family.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row {
    /// The row's name.
    pub label: Label,
    /// Identifies the row template within its phase: rows with equal keys at different
    /// times are the same constraint sampled at different times.
    pub key: u16,
    /// Coefficients on `eta`.
    pub g: [f64; 9],
    /// Right-hand side.
    pub c: f64,
}

impl Row {
    /// `g^T eta - c`: >= 0 when satisfied.
    pub fn slack(&self, eta: &Eta) -> f64 {
        let mut s = -self.c;
        for k in 0..9 {
            s += self.g[k] * eta[k];
        }
        s
    }

    /// `max(0, c - g^T eta)`.
    pub fn violation(&self, eta: &Eta) -> f64 {
        (-self.slack(eta)).max(0.0)
    }
}

/// How the one-step capture region of the first step is timed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum OneStepTiming {
    /// Eq. (17) as written: `e^{-omega T}` with the whole step duration, at every time.
    StepDuration,
    /// The exact one-step region of Koolen et al. with the time left until the swing foot
    /// touches down, `e^{-omega max(t_td - t, 0)}`, `t_td = T - T_d/2`, before touchdown
    /// (docs/method.md section 7, lever L1).
    TimeToTouchdown,
}

/// Which rows a plan carries and how they are formed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ConstraintSpec {
    /// Timing of the one-step region (eq. 17).
    pub one_step_timing: OneStepTiming,
    /// Steps `N` of the capture region used during the first step (1 in the paper;
    /// Remark 1 allows N-step regions).
    pub capture_steps: usize,
    /// DCM rows (19)-(22).
    pub dcm: bool,
    /// CoP rows for both omega extremes.
    pub cop: bool,
    /// Height rows (23).
    pub vertical: bool,
    /// Omega-viability rows (24).
    pub omega: bool,
    /// Friction rows (25).
    pub friction: bool,
}

impl ConstraintSpec {
    /// Section IV-C exactly as written.
    pub fn paper() -> Self {
        ConstraintSpec {
            one_step_timing: OneStepTiming::StepDuration,
            capture_steps: 1,
            dcm: true,
            cop: false,
            vertical: true,
            omega: true,
            friction: true,
        }
    }

    /// The project's default (docs/method.md section 7): time-to-touchdown one-step region and
    /// CoP rows added.
    pub fn safegait() -> Self {
        ConstraintSpec {
            one_step_timing: OneStepTiming::TimeToTouchdown,
            cop: true,
            ..Self::paper()
        }
    }
}

/// Key of the first of the next plan's start rows ([`Constraints::for_each_next_start_row`]);
/// the rows of a phase have keys below `4 << 10`.
pub const NEXT_START_KEY: u16 = 0xF000;

/// Key of the first of the planner's start rows ([`Family::Start`]).
pub const START_KEY: u16 = 0xF100;

/// The times of the four desired points of Section VI, `{0, T/2, T, 2T}`.
pub fn desired_times(step_time: f64) -> [f64; 4] {
    [0.0, step_time / 2.0, step_time, 2.0 * step_time]
}

/// Phase boundaries of eq. (18).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PhaseTimes {
    /// Step duration T (s).
    pub step_time: f64,
    /// Double-support time T_d (s).
    pub ds_time: f64,
}

impl PhaseTimes {
    /// Tolerance for assigning boundary times to the closed DS intervals.
    const EPS: f64 = 1e-9;

    /// From the robot's T and T_d.
    pub fn of(robot: &Robot) -> Self {
        Self::of_timing(&StepTiming::of(robot))
    }

    /// From a step's T and DS ratio (`T_d = ratio T`).
    pub fn of_timing(timing: &StepTiming) -> Self {
        PhaseTimes {
            step_time: timing.step_time_s,
            ds_time: timing.double_support_ratio * timing.step_time_s,
        }
    }

    /// Phase at time t (DS intervals are closed, eq. 18).
    pub fn phase_at(&self, t: f64) -> Phase {
        let (tt, td) = (self.step_time, self.ds_time);
        if t <= td / 2.0 + Self::EPS {
            Phase::Ds1
        } else if t < tt - td / 2.0 - Self::EPS {
            Phase::Ss1
        } else if t <= tt + td / 2.0 + Self::EPS {
            Phase::Ds2
        } else {
            Phase::Ss2
        }
    }

    /// Touchdown of the swing foot, `t_td = T - T_d/2`.
    pub fn touchdown(&self) -> f64 {
        self.step_time - self.ds_time / 2.0
    }

    /// End of the plan, 2T.
    pub fn end(&self) -> f64 {
        2.0 * self.step_time
    }

    /// Weights of the three footholds `[previous, current, next]` in the support at time
    /// `t`: the support foot in single support; in double support the weight moves linearly
    /// from one foot to the other across the phase (the 1st DS is the second half of the
    /// transfer from `previous` to `current`). The true omega of eq. (8) uses it for the
    /// support height; the baselines for their CoP/CMP and height references, so that those
    /// agree with how every method is judged.
    pub fn support_weights(&self, t: f64) -> [f64; 3] {
        let phase = self.phase_at(t);
        let span = self.span(phase);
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

    /// `[start, end]` of a phase.
    pub fn span(&self, phase: Phase) -> Interval {
        let (tt, td) = (self.step_time, self.ds_time);
        match phase {
            Phase::Ds1 => Interval::new(0.0, td / 2.0),
            Phase::Ss1 => Interval::new(td / 2.0, tt - td / 2.0),
            Phase::Ds2 => Interval::new(tt - td / 2.0, tt + td / 2.0),
            Phase::Ss2 => Interval::new(tt + td / 2.0, 2.0 * tt),
        }
    }
}

/// `sum_j w_j v_j` over the three footholds (weights of [`PhaseTimes::support_weights`]).
pub fn weighted(w: [f64; 3], v: [f64; 3]) -> f64 {
    w[0] * v[0] + w[1] * v[1] + w[2] * v[2]
}

/// Everything the rows of one plan depend on.
#[derive(Debug, Clone)]
pub struct Constraints {
    /// Options.
    pub spec: ConstraintSpec,
    /// Phase times.
    pub phases: PhaseTimes,
    /// `d^{i-1}` with its sole.
    pub previous: Foot,
    /// `d^i` with its sole.
    pub current: Foot,
    /// `d^{i+1}` with its sole.
    pub next: Foot,
    /// Step bounds of the current support (x: length, y: width), eq. (6).
    pub step_x: Interval,
    /// Step width bounds of the current support.
    pub step_y: Interval,
    /// omega bounds (10).
    pub omega: Interval,
    /// Height bounds (23).
    pub height: Interval,
    /// Gravity (m/s^2).
    pub gravity: f64,
    /// Friction coefficient (25).
    pub friction: f64,
    /// Support polygons of the four phases (CoP region).
    pub polygons: [Polygon; 4],
    /// One-step offsets of the 2nd DS, eq. (21) (constant: see [`dcm::second_ds_offsets`]).
    pub ds2_offsets: [Interval; 2],
    /// The DCM region (x, y) of the next plan at its `t = 0`, for a plan that another one
    /// continues at `T` ([`Constraints::set_next_step`], [`dcm::next_start_region`]); its
    /// rows are imposed at `t = T` ([`Constraints::for_each_next_start_row`]). `None`: the
    /// plan is executed to `2T`.
    pub next_start: Option<[Interval; 2]>,
}

impl Constraints {
    /// Rows for a plan on `footholds` (any frame) for `robot`.
    pub fn new(robot: &Robot, footholds: &Footholds, spec: ConstraintSpec) -> Self {
        let [previous, current, next] = feet(robot, footholds);
        let mut c = Constraints {
            spec,
            phases: PhaseTimes::of(robot),
            previous,
            current,
            next,
            step_x: robot.step_length_m,
            step_y: robot.step_width(footholds.support),
            omega: robot.omega_per_s,
            height: robot.height_m,
            gravity: robot.gravity_mps2,
            friction: robot.friction_coefficient,
            polygons: Default::default(),
            ds2_offsets: [Interval::new(0.0, 0.0); 2],
            next_start: None,
        };
        c.place(robot, footholds);
        c
    }

    /// Make the rows those of a plan that a plan with timing `next` continues at `T` (on
    /// `current`, `next` and the foothold after): [`Constraints::next_start`] is its DCM
    /// region at `t = 0`. `None`: a plan executed to `2T`.
    pub fn set_next_step(&mut self, next: Option<&crate::model::StepTiming>) {
        self.next_start = next.map(|n| dcm::next_start_region(self, n));
    }

    /// The DCM rows of the next plan's start ([`Constraints::next_start`]), imposed at
    /// `t = T`: for x and y, both omega extremes (eq. 26) and both sides, 8 rows; none for a
    /// plan without a next step. Their keys are `NEXT_START_KEY + i`.
    pub fn for_each_next_start_row(&self, mut f: impl FnMut(Row)) {
        let Some(region) = self.next_start else {
            return;
        };
        let t = self.phases.step_time;
        let phase = self.phases.phase_at(t);
        let mut key = NEXT_START_KEY;
        let mut push = |label: Label, g: [f64; 9], c: f64| {
            f(Row { label, key, g, c });
            key += 1;
        };
        for (axis_idx, axis) in [(0usize, Axis::X), (1, Axis::Y)] {
            for (w, variant) in [
                (self.omega.min, Variant::NextStartLo),
                (self.omega.max, Variant::NextStartHi),
            ] {
                let mut g = [0.0; 9];
                g[axis_idx] = 1.0;
                g[3 + axis_idx] = 1.0 / w;
                push_two_sided(
                    &mut push,
                    label(Family::Dcm, phase, axis, Bound::Lower, variant, t),
                    g,
                    region[axis_idx],
                );
            }
        }
    }

    /// [`Constraints::new`] in place: the same rows, with the support polygons rebuilt in
    /// their buffers (the planner's hot path allocates nothing here once they have grown).
    pub fn rebuild(&mut self, robot: &Robot, footholds: &Footholds, spec: &ConstraintSpec) {
        self.spec.clone_from(spec);
        self.place(robot, footholds);
        self.next_start = None;
    }

    /// Everything but the options, for `robot` on `footholds`.
    fn place(&mut self, robot: &Robot, footholds: &Footholds) {
        [self.previous, self.current, self.next] = feet(robot, footholds);
        let [p0, p1, p2, p3] = &mut self.polygons;
        p0.set_feet(&self.previous, &self.current);
        p1.set_foot(&self.current);
        p2.set_feet(&self.current, &self.next);
        p3.set_foot(&self.next);
        self.phases = PhaseTimes::of(robot);
        self.step_x = robot.step_length_m;
        self.step_y = robot.step_width(footholds.support);
        self.omega = robot.omega_per_s;
        self.height = robot.height_m;
        self.gravity = robot.gravity_mps2;
        self.friction = robot.friction_coefficient;
        self.ds2_offsets = [Interval::new(0.0, 0.0); 2];
        self.ds2_offsets = dcm::second_ds_offsets(self);
    }

    /// The feet in contact during a phase (one or two; no allocation).
    pub fn feet_in_contact(&self, phase: Phase) -> impl Iterator<Item = (FootId, &Foot)> {
        let (first, second) = match phase {
            Phase::Ds1 => (
                (FootId::Previous, &self.previous),
                Some((FootId::Current, &self.current)),
            ),
            Phase::Ss1 => ((FootId::Current, &self.current), None),
            Phase::Ds2 => (
                (FootId::Current, &self.current),
                Some((FootId::Next, &self.next)),
            ),
            Phase::Ss2 => ((FootId::Next, &self.next), None),
        };
        std::iter::once(first).chain(second)
    }

    /// Support polygon of the phase at time t.
    pub fn support_polygon(&self, t: f64) -> &Polygon {
        &self.polygons[self.phases.phase_at(t).index()]
    }

    /// Height of the ground under the CoM used for the true omega (eq. 8) at time t: the
    /// support foot in single support; in double support the weight moves from one foot to
    /// the other, so the height is interpolated linearly across the phase
    /// ([`PhaseTimes::support_weights`], docs/method.md section 4). Any convex combination
    /// keeps the safety argument, because (23)-(24) hold for both feet.
    pub fn support_height(&self, t: f64) -> f64 {
        let w = self.phases.support_weights(t);
        weighted(
            w,
            [
                self.previous.center.z,
                self.current.center.z,
                self.next.center.z,
            ],
        )
    }

    /// True omega of eq. (8) for a state at time t (NaN if the model is not viable).
    pub fn true_omega(&self, t: f64, eta: &Eta) -> f64 {
        crate::model::vhip::omega(eta, self.support_height(t), self.gravity)
    }

    /// Every row at time t, appended to `out` in a fixed order.
    pub fn rows_at(&self, t: f64, out: &mut Vec<Row>) {
        self.for_each_row(t, |row| out.push(row));
    }

    /// Every row at time t, in the order of [`Constraints::rows_at`], to `f` (no
    /// allocation).
    pub fn for_each_row(&self, t: f64, mut f: impl FnMut(Row)) {
        let phase = self.phases.phase_at(t);
        let mut key = (phase.index() as u16) << 10;
        let mut push = |label: Label, g: [f64; 9], c: f64| {
            f(Row { label, key, g, c });
            key += 1;
        };
        if self.spec.dcm {
            dcm::push_rows(self, t, phase, &mut push);
        }
        if self.spec.cop {
            cop::push_rows(self, t, phase, &mut push);
        }
        if self.spec.vertical {
            vertical::push_height_rows(self, t, phase, &mut push);
        }
        if self.spec.omega {
            vertical::push_omega_rows(self, t, phase, &mut push);
        }
        if self.spec.friction {
            friction::push_rows(self, t, phase, &mut push);
        }
    }

    /// All rows at time t in a new vector.
    pub fn rows(&self, t: f64) -> Vec<Row> {
        let mut v = Vec::new();
        self.rows_at(t, &mut v);
        v
    }
}

/// The soles of previous, current and next for `robot` on `footholds`.
fn feet(robot: &Robot, footholds: &Footholds) -> [Foot; 3] {
    let foot = |center, side: Side, yaw| Foot {
        center,
        rect_x: robot.foot_x_m,
        rect_y: robot.foot_y(side),
        yaw,
    };
    let support = footholds.support;
    let [y0, y1, y2] = footholds.yaw;
    [
        foot(footholds.previous, support.other(), y0),
        foot(footholds.current, support, y1),
        foot(footholds.next, support.other(), y2),
    ]
}

/// Helper for the family modules: a label at time t.
pub(crate) fn label(
    family: Family,
    phase: Phase,
    axis: Axis,
    bound: Bound,
    variant: Variant,
    t: f64,
) -> Label {
    Label {
        family,
        phase,
        axis,
        bound,
        variant,
        t,
    }
}

/// `lo <= g^T eta <= hi` as the two rows `g^T eta >= lo` and `-g^T eta >= -hi`; `base` is
/// the label of both (its bound is set here).
pub(crate) fn push_two_sided(
    push: &mut impl FnMut(Label, [f64; 9], f64),
    base: Label,
    g: [f64; 9],
    range: Interval,
) {
    push(
        Label {
            bound: Bound::Lower,
            ..base
        },
        g,
        range.min,
    );
    let mut neg = g;
    neg.iter_mut().for_each(|v| *v = -*v);
    push(
        Label {
            bound: Bound::Upper,
            ..base
        },
        neg,
        -range.max,
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Labels read as the messages and docs spell them (`docs/bad-input.md`).
    #[test]
    fn labels_read_as_documented() {
        let label = |family, phase, axis, bound, variant, t| Label {
            family,
            phase,
            axis,
            bound,
            variant,
            t,
        };
        let cases = [
            (
                label(
                    Family::Omega,
                    Phase::Ss1,
                    Axis::Z,
                    Bound::Lower,
                    Variant::Foot(FootId::Current),
                    0.14,
                ),
                "omega/ss1/z/lower (current foot) at t=0.140 s",
            ),
            (
                label(
                    Family::Dcm,
                    Phase::Ds1,
                    Axis::Y,
                    Bound::Lower,
                    Variant::OmegaLo,
                    0.0,
                ),
                "dcm/ds1/y/lower (omega_lo) at t=0.000 s",
            ),
            (
                label(
                    Family::Cop,
                    Phase::Ds2,
                    Axis::Edge(3),
                    Bound::Upper,
                    Variant::OmegaHi,
                    0.6655,
                ),
                "cop/ds2/edge3/upper (omega_hi) at t=0.665 s",
            ),
            (
                label(
                    Family::Friction,
                    Phase::Ss2,
                    Axis::Y,
                    Bound::Lower,
                    Variant::Single,
                    1.36,
                ),
                "friction/ss2/y/lower at t=1.360 s",
            ),
        ];
        for (l, want) in cases {
            assert_eq!(l.to_string(), want);
        }
        assert_eq!(Axis::Edge(12).name(), "edge12");
    }
}

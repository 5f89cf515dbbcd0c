//! Push recovery by step adjustment (docs/method.md section 15).
//!
//! Two additions to the receding horizon of [`super::horizon`], both in closed loop only
//! (open loop has no measurement to react to):
//!
//! - **Replanning inside the step.** Every tick before the touchdown on the window's `next`
//!   foothold, the measured DCM (eq. 9, omega of eq. 8) is compared with the active plan's;
//!   when it leaves a band of [`StepAdjustSettings::dcm_band_m`] around it a push is
//!   detected and the current window is replanned at once (at most once per window). The
//!   planner's windows start at mid double support (its desired times `0, T/2, T, 2T` and
//!   the rows' times are those of the skill), so the replan keeps the window's start and
//!   phase clock and re-anchors its first desired point: the plan's own start state with
//!   the horizontal velocity changed by `omega e^{-omega tau} e`, `e` the DCM error measured
//!   at `tau`. Along the unstable mode of the LIP (`d/dt e = omega e` with the CoP
//!   unchanged) this is the DCM error at the window's start that grows into the measured
//!   one at `tau`.
//! - **Step adjustment.** A plan whose `next` foothold is not capturable (the planner
//!   projected the start state, or failed, or did not verify), and every replan inside the
//!   step, decides that foothold anew ([`plan_adjusted`]). The [`candidates`] (a grid over
//!   the robot's reach from the support foot, each on allowed ground, [`SteppingRegion`],
//!   and within reach, `check_reach`, for both steps of the window) are ranked without
//!   planning ([`rank`]) by their distance from the nominal foothold moved by the DCM error
//!   grown to touchdown ([`Prediction::target`]; the nominal foothold itself when the sole
//!   can hold the error); that target clamped to the reach is a candidate too
//!   ([`nearest_allowed`]). Only the best [`StepAdjustSettings::max_plans`] are planned by
//!   the walk's own generator (so each is verified on the 1 ms grid against the rows of
//!   the footholds actually used) and judged by a [`Criterion`]; a plan that does not
//!   verify is never chosen. Optionally other step durations are tried too
//!   ([`StepAdjustSettings::step_times_s`]), inside the step only when the scheduled step
//!   cannot capture the pushed state ([`Prediction::scheduled_captures`]); the walk's fall
//!   check then counts the soonest step ([`soonest_touchdowns`]). The next window does the
//!   same for its own `next` foothold, so a push that one step cannot absorb is recovered
//!   in two or three adjusted steps.
//!
//! A search, not footholds as QP variables: the one- and zero-step rows are linear in the
//! foothold, but the support polygons, the support height of omega (eq. 8), the phase
//! structure of the CoP rows and the frame the skill is expressed in all depend on it, and
//! the planner's per-skill factorisation and row scans assume fixed footholds. A search
//! reuses the planner unchanged (one verifier, the same rows) and is deterministic (fixed
//! candidate order). Ranked, it costs one plan per decision by default, paid only after a
//! push; planning every grid point cost 0.26-1.1 s per decision.

use nalgebra::{Vector2, Vector3};
use serde::Serialize;

use crate::constraints::geometry::{Foot, axis_direction};
use crate::constraints::{Constraints, PhaseTimes};
use crate::model::robot::{Interval, Robot};
use crate::model::{Eta, Footholds, TimedState, reach::check_reach, vhip};
use crate::plan::Outcome;
use crate::sim::fall::{StanceInfo, captures};

use super::footsteps::{Foothold, StepTiming};
use super::generators::GeneratorSet;
use super::horizon::{CycleFailure, CyclePlan, plan_cycle, plan_cycle_through};
use super::scenario::{Scenario, TICK_S};

/// An allowed stepping region: a horizontal rectangle at a height (a stair's tread, a
/// stepping stone). A foothold is on it when its whole sole is inside the rectangle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SteppingRegion {
    /// x extent (m, world).
    pub x_m: Interval,
    /// y extent (m, world).
    pub y_m: Interval,
    /// Height of the surface (m, world); a foothold on it stands at this z.
    pub z_m: f64,
}

impl SteppingRegion {
    /// True when the (possibly turned) sole of `foot` lies inside the rectangle: every
    /// corner of the rotated rectangle is (the region is convex).
    pub fn holds_sole(&self, foot: &Foot) -> bool {
        const TOL: f64 = 1e-9;
        foot.corners().iter().all(|c| {
            c.x >= self.x_m.min - TOL
                && c.x <= self.x_m.max + TOL
                && c.y >= self.y_m.min - TOL
                && c.y <= self.y_m.max + TOL
        })
    }
}

/// Settings of push recovery (`[step_adjustment]` and `[[stepping_regions]]` of a
/// scenario file, docs/formats.md).
#[derive(Debug, Clone, PartialEq)]
pub struct StepAdjustSettings {
    /// Replan inside the step and adjust footholds (closed loop only).
    pub enabled: bool,
    /// Push detection: the measured DCM further than this from the plan's (m, per axis).
    pub dcm_band_m: f64,
    /// Spacing of the candidate grid in the reach region (m).
    pub grid_m: f64,
    /// Candidate footholds planned per decision, best-ranked first ([`rank`]); the
    /// nominal plan of a cycle replan is planned besides them.
    pub max_plans: usize,
    /// Step durations the decision may give the step onto the decided foothold besides the
    /// scheduled one, tried in this order after it (s; each is one more skill learned at
    /// the walk's start). Empty: the scheduled duration only.
    pub step_times_s: Vec<f64>,
    /// Double-support ratios `T_d / T` (eq. 18) the decision may give that step besides the
    /// scheduled one, each with the scheduled duration and with every one of
    /// [`StepAdjustSettings::step_times_s`], tried after those in this order; a timing whose
    /// single support is shorter than the shortest one of the step times at the scheduled
    /// ratio (the robot's fastest swing) is not offered. A longer double support lets the
    /// CoP carry the DCM from one foot to the other before a foot lifts: a push toward the
    /// stance foot leaves the DCM over the stance foot at the touchdown ([`beside_stance`]).
    /// Empty: the scheduled ratio only.
    pub double_support_ratios: Vec<f64>,
    /// After the touchdown on a window's `next` foothold and before the window's end, a
    /// measured DCM outside the band replans the window through the measured state
    /// ([`replan_after_touchdown`]; its rows from that time on, footholds as they are).
    pub replan_after_touchdown: bool,
    /// A cycle decision none of whose plans starts at the measured state simulates its
    /// choice (the best-scoring plan) to the end of the walk; when the robot falls with it,
    /// the other plans are simulated in the order of their scores, the nominal one among
    /// them, and the first the robot survives is taken ([`plan_adjusted`]).
    pub choose_by_simulation: bool,
    /// When no plan passes through the measured state after a touchdown: bisections for
    /// the largest share `lambda` of the way from the plan's state to the measured one
    /// that a plan can pass through (each at most one more plan; 0: the measured state
    /// only). See [`replan_after_touchdown`].
    pub touchdown_bisections: usize,
    /// Allowed stepping regions; empty: the whole floor at the nominal foothold's height.
    pub regions: Vec<SteppingRegion>,
}

impl Default for StepAdjustSettings {
    fn default() -> Self {
        StepAdjustSettings {
            enabled: true,
            dcm_band_m: 0.02,
            grid_m: 0.025,
            max_plans: 1,
            step_times_s: Vec::new(),
            double_support_ratios: Vec::new(),
            replan_after_touchdown: true,
            choose_by_simulation: true,
            touchdown_bisections: 2,
            regions: Vec::new(),
        }
    }
}

/// One decision about a foothold (walk JSON `step_adjustments`, `adjustments.csv`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StepAdjustment {
    /// Cycle of the plan that decided it.
    pub cycle: usize,
    /// Walk time of the decision (s).
    pub time_s: f64,
    /// `push_detected` (a replan inside the step) or `cycle` (the usual replan).
    pub trigger: String,
    /// Number of the foothold decided (the window's `next`).
    pub foothold: usize,
    /// The foothold before the decision (world, m).
    pub original: [f64; 3],
    /// The foothold used; `None` when no candidate was capturable (the nominal is kept).
    pub adjusted: Option<[f64; 3]>,
    /// Duration of the step onto the foothold before the decision (s).
    pub original_step_time_s: f64,
    /// Duration of the step onto the foothold used (s; [`StepAdjustSettings::step_times_s`]).
    pub step_time_s: f64,
    /// Double-support ratio of the step onto the foothold before the decision.
    pub original_double_support_ratio: f64,
    /// Double-support ratio of the step onto the foothold used
    /// ([`StepAdjustSettings::double_support_ratios`]).
    pub double_support_ratio: f64,
    /// Candidates planned (the nominal one included).
    pub candidates: usize,
    /// Candidate footholds ranked (within reach and on allowed ground, the nominal one
    /// included); the best [`StepAdjustSettings::max_plans`] of them were planned.
    pub ranked: usize,
    /// Wall-clock time of the whole decision, every candidate's plan included (ms; not in
    /// `adjustments.csv`, which is reproducible).
    pub search_ms: f64,
    /// Why.
    pub reason: String,
}

/// The recovery state of one walk.
#[derive(Debug, Clone, Default)]
pub struct Recovery {
    /// The start tick of the last window replanned inside its step.
    replanned_window: Option<u64>,
    /// The start tick of the last window replanned after its touchdown.
    touchdown_window: Option<u64>,
    /// Every decision so far.
    pub adjustments: Vec<StepAdjustment>,
}

impl Recovery {
    /// The window starting at `start_tick` may still be replanned inside its step (at
    /// most once per window).
    pub fn may_replan(&self, start_tick: u64) -> bool {
        self.replanned_window != Some(start_tick)
    }
}

/// Whether the robot survives the rest of the walk with a plan on footholds (the walk's
/// simulation, [`plan_adjusted`]'s tie-breaker among plans that are not capturable).
pub type Survives<'f> = &'f dyn Fn(&CyclePlan, &[Foothold]) -> bool;

/// What a plan of the walk needs besides its footholds.
pub struct PlanContext<'s> {
    /// The walk's generators.
    pub generators: &'s GeneratorSet,
    /// The scenario (robot, rows, settings).
    pub scenario: &'s Scenario,
}

/// What a decision knows of the state before planning: the DCM `xi` measured at local
/// time `tau` of the window, its error `error` against the plan the walk was following,
/// omega (eq. 8), and the CoP a saturated DCM controller would hold (the point of the
/// current sole nearest `xi`).
#[derive(Debug, Clone, Copy)]
pub struct Prediction {
    /// Local time of the measurement (s).
    pub tau: f64,
    /// omega at the measurement (1/s).
    pub omega: f64,
    /// Measured DCM (m).
    pub xi: Vector2<f64>,
    /// DCM error against the plan being followed (m).
    pub error: Vector2<f64>,
    /// The CoP can hold `error`: on both axes it is at most half the room the current sole
    /// leaves the plan's CoP ([`Prediction::new`]).
    pub held: bool,
    /// CoP held on the current sole (m).
    pub cop: Vector2<f64>,
    /// Measured CoM height and vertical velocity (m, m/s).
    pub vertical: [f64; 2],
    /// The scheduled step can still capture the measured state: its DCM is inside the
    /// support or the 1-step viable capture region of the fall check with the scheduled
    /// touchdown and the measured omega ([`detect_push`]). When it is, a decision keeps the
    /// scheduled step time; other step times ([`StepAdjustSettings::step_times_s`]) are
    /// tried only when not.
    pub scheduled_captures: bool,
}

impl Prediction {
    /// From the measured state `eta` at `tau` of a window with `constraints`, whose plan
    /// had the DCM `planned` and the CoP `planned_cop` there.
    pub fn new(
        constraints: &Constraints,
        tau: f64,
        eta: &Eta,
        planned: Vector2<f64>,
        planned_cop: Vector2<f64>,
    ) -> Self {
        let omega = constraints.true_omega(tau, eta);
        let xi = Vector2::from(vhip::dcm(eta, omega));
        let sole = &constraints.current;
        let ranges = [sole.x_range(), sole.y_range()];
        let cop = Vector2::new(
            xi.x.clamp(ranges[0].min, ranges[0].max),
            xi.y.clamp(ranges[1].min, ranges[1].max),
        );
        // Whether the CoP can hold the error: with the CoP moved by `dp` from the plan's,
        // `d/dt e = omega (e - dp)`, so an error up to the room between the plan's CoP and
        // the sole's edge (in its direction) stops growing. Half the room counts: the plan's
        // own CoP moves along the sole during the step and takes the rest.
        let error = xi - planned;
        let held = (0..2).all(|axis| {
            let e = error[axis];
            let room = if e > 0.0 {
                ranges[axis].max - planned_cop[axis]
            } else {
                planned_cop[axis] - ranges[axis].min
            };
            e.abs() <= 0.5 * room.max(0.0)
        });
        Prediction {
            tau,
            omega,
            xi,
            error,
            held,
            cop,
            vertical: [eta[2], eta[5]],
            scheduled_captures: true,
        }
    }

    /// The DCM at a touchdown at local time `touchdown`: the LIP (eq. 9 dynamics
    /// `d/dt xi = omega (xi - p)`) with the CoP held at [`Prediction::cop`]. A sole that
    /// holds it makes the state zero-step capturable at touchdown (eq. 4).
    pub fn touchdown_dcm(&self, touchdown: f64) -> Vector2<f64> {
        self.cop + (self.xi - self.cop) * (self.omega * (touchdown - self.tau).max(0.0)).exp()
    }

    /// Where candidates for a touchdown at `touchdown` are ranked from. When the CoP can
    /// hold the error ([`Prediction::held`]), the nominal foothold `nominal` itself:
    /// a small push moves no foot. Otherwise the nominal foothold moved by the DCM error
    /// grown to the touchdown. With the CoP as planned the error of the LIP grows as
    /// `d/dt e = omega e` (eq. 9 and `ddc = omega^2 (c - p)`), so a foothold moved by the
    /// error at touchdown keeps the DCM where the plan had it relative to the foot (the
    /// DCM-offset rule of step adjustment, Khadiv et al. 2016).
    pub fn target(&self, nominal: Vector3<f64>, touchdown: f64) -> Vector2<f64> {
        if self.held {
            return nominal.xy();
        }
        nominal.xy() + self.error * (self.omega * (touchdown - self.tau).max(0.0)).exp()
    }
}

/// How a candidate plan is judged: a plan that failed or did not verify on the 1 ms grid
/// is never chosen; an accepted plan wins at once (candidates in rank order); when none is
/// accepted, the lowest score wins if it beats the nominal plan's.
#[derive(Debug, Clone, Copy)]
pub enum Criterion {
    /// A cycle replan from the measured state: accepted when the plan starts at it (score
    /// 0), else scored by how far the closest safe plan starts from it (`error_m`).
    Capturable,
    /// A replan inside the step, whose window starts before the measurement (module
    /// documentation): accepted when the DCM predicted at the plan's touchdown
    /// ([`Prediction::touchdown_dcm`]) lies on the plan's `next` sole (zero-step capturable
    /// there, eq. 4). Scored by the largest axis distance of that DCM outside the sole plus
    /// the largest axis distance between the plan's DCM at `tau` and the measured one (how
    /// far the reference handed to the controller is from the measured state).
    Touchdown(Prediction),
}

impl Criterion {
    /// The score of a plan (`None`: not a candidate) and whether it is accepted.
    pub fn judge(&self, p: &CyclePlan) -> Option<(f64, bool)> {
        if !p.report.verified {
            return None;
        }
        match self {
            Criterion::Capturable => Some(match &p.outcome {
                Outcome::Planned => (0.0, true),
                Outcome::NotCapturable { error_m, .. } => (*error_m, false),
            }),
            Criterion::Touchdown(pr) => {
                let e = p.eval(pr.tau);
                let vertical =
                    (e[2] - pr.vertical[0]).abs() + (e[5] - pr.vertical[1]).abs() / pr.omega;
                if vertical > VERTICAL_MISMATCH_M {
                    return None;
                }
                let td = pr.touchdown_dcm(p.constraints.phases.touchdown());
                let a = outside_sole(td, &p.constraints.next);
                let d = p.dcm(pr.tau, &e) - pr.xi;
                let b = d.x.abs().max(d.y.abs());
                let s = a + b;
                s.is_finite().then_some((s, a <= 0.0))
            }
        }
    }

    fn describe(&self, score: f64) -> String {
        match self {
            Criterion::Capturable => {
                format!("the closest safe plan starts {score:.4} m from the measured state")
            }
            Criterion::Touchdown(_) => format!(
                "touchdown DCM outside the sole plus the plan's DCM error at the push: {score:.4} m"
            ),
        }
    }
}

/// Largest vertical mismatch `|dc_z| + |d dc_z| / omega` between a replan's state at the
/// push time and the measured one for the replan to be a candidate (m). The re-anchored
/// start corrects the horizontal state only; a plan with another step time compresses the
/// height profile of a step up or down, and a height reference that jumps at the push time
/// asks for a vertical acceleration the tracking cannot give before the touchdown (the
/// height limits, eq. 23, then fail). Moving the foothold alone changes the height
/// profile too (the skill is expressed in the footholds' frame): a forward push on the
/// stairs' landing asked for a foothold 0.25 m ahead whose plan differs by 0.5 mm in
/// height and 25 mm/s in vertical velocity (6.6 mm in all); with 5 mm every such
/// candidate was refused and the walk fell. 1 cm keeps them and still refuses the
/// compressed steps (random-phase pushes, docs/performance.md, "Push recovery"; 5 cm
/// made coman-push fall more often).
const VERTICAL_MISMATCH_M: f64 = 1e-2;

/// Scores below the nominal plan's by less than this do not move a foot (m).
const MIN_GAIN_M: f64 = 1e-3;

/// Largest axis distance of `dcm` outside the (bounding box of the) sole `foot` (m); 0 on it.
fn outside_sole(dcm: Vector2<f64>, foot: &Foot) -> f64 {
    let out = |iv: Interval, v: f64| (iv.min - v).max(v - iv.max).max(0.0);
    out(foot.x_range(), dcm.x).max(out(foot.y_range(), dcm.y))
}

/// Order candidate footholds best first without planning them: by horizontal distance
/// from `target` ([`Prediction::target`]; the nominal foothold without a prediction); ties
/// by x, then y (a fixed order).
pub fn rank(cands: &mut [Vector3<f64>], target: Vector2<f64>) {
    let key = |p: &Vector3<f64>| (p.xy() - target).norm();
    cands.sort_by(|a, b| {
        key(a)
            .total_cmp(&key(b))
            .then(a.x.total_cmp(&b.x))
            .then(a.y.total_cmp(&b.y))
    });
}

/// The candidate footholds for `footholds[k + 2]` (the `next` of window `k`, made from
/// the support `footholds[k + 1]`), nominal one excluded: a grid of spacing `grid_m` over
/// the robot's step limits in the support foot's frame (eq. 6; lateral limits mirrored for
/// a left support; turned with the support foot's heading), with the nominal heading, at
/// the height of the stepping region that holds the sole (the nominal
/// height without regions), kept when both steps of the window are within reach
/// ([`check_reach`]); in grid order (x, then y; [`rank`] orders them).
pub fn candidates(
    robot: &Robot,
    footholds: &[Foothold],
    k: usize,
    settings: &StepAdjustSettings,
) -> Vec<Vector3<f64>> {
    let Some(cur) = footholds.get(k + 1) else {
        return Vec::new();
    };
    let grid = |iv: Interval| -> Vec<f64> {
        let h = settings.grid_m.max(1e-3);
        let count = ((iv.max - iv.min) / h + 1e-9).floor() as usize;
        (0..=count).map(|i| iv.min + i as f64 * h).collect()
    };
    let mut out = Vec::new();
    for lx in grid(robot.step_length_m) {
        for ly in grid(robot.step_width(cur.side)) {
            if let Some(p) = allowed_at(robot, footholds, k, settings, [lx, ly]) {
                out.push(p);
            }
        }
    }
    out
}

/// The point of the robot's step limits nearest `target` (the DCM-offset foothold,
/// [`Prediction::target`]): `target` clamped to the limits in the support foot's frame,
/// which is the nearest point of that rectangle, so no grid candidate of [`candidates`]
/// is nearer. Kept under the same conditions as a grid candidate (a stepping region holds
/// its sole, both steps within reach, not the nominal foothold); `None` otherwise. A
/// decision ranks it with the grid, so the best-ranked foothold does not depend on the
/// grid's spacing when the target's clamp is allowed.
pub fn nearest_allowed(
    robot: &Robot,
    footholds: &[Foothold],
    k: usize,
    settings: &StepAdjustSettings,
    target: Vector2<f64>,
) -> Option<Vector3<f64>> {
    let cur = footholds.get(k + 1)?;
    let c = cur.pos().xy();
    let [ax, ay] = [0, 1].map(|axis| axis_direction(cur.yaw, axis));
    let d = target - c;
    let lx = d.x * ax[0] + d.y * ax[1];
    let ly = d.x * ay[0] + d.y * ay[1];
    let (sx, sy) = (robot.step_length_m, robot.step_width(cur.side));
    let l = [lx.clamp(sx.min, sx.max), ly.clamp(sy.min, sy.max)];
    allowed_at(robot, footholds, k, settings, l)
}

/// The ranking target of a push toward the stance foot: when `target` lies across the
/// narrowest step toward the support foot `footholds[k + 1]` (the DCM-offset rule asks the
/// swing foot to cross over, which the step limits of eq. 6 forbid), this step cannot take
/// the DCM. The swing foot then goes beside the DCM instead: the target's offset along
/// the support foot becomes that of `touchdown_dcm`, the DCM predicted at the touchdown
/// ([`Prediction::touchdown_dcm`]), and its lateral offset is kept (the clamp to the
/// limits, [`nearest_allowed`], puts it at the narrowest step). The double support that
/// follows then holds the DCM between the feet, and a longer one
/// ([`StepAdjustSettings::double_support_ratios`]) can carry it over the new foot before
/// the stance foot lifts. Kept on the nominal step's line, a foot landing ahead left the
/// DCM behind the hull of both soles: coman-push pushed left with 10.6 N s at 4.4 s fell at
/// 4.80 s with the foot at the nominal 0.2 m step and stops with it beside the DCM
/// (docs/method.md section 15). Otherwise `target` unchanged.
pub fn beside_stance(
    robot: &Robot,
    footholds: &[Foothold],
    k: usize,
    target: Vector2<f64>,
    touchdown_dcm: Vector2<f64>,
) -> Vector2<f64> {
    let Some(cur) = footholds.get(k + 1) else {
        return target;
    };
    let c = cur.pos().xy();
    let [ax, ay] = [0, 1].map(|axis| axis_direction(cur.yaw, axis));
    let along = |v: Vector2<f64>| (v - c).x * ax[0] + (v - c).y * ax[1];
    let across = |v: Vector2<f64>| (v - c).x * ay[0] + (v - c).y * ay[1];
    let sy = robot.step_width(cur.side);
    let ly = across(target);
    // The narrowest step is the lateral limit nearest the support foot.
    let crosses = if sy.max.abs() < sy.min.abs() {
        ly > sy.max
    } else {
        ly < sy.min
    };
    if !crosses {
        return target;
    }
    let lx = along(touchdown_dcm);
    Vector2::new(c.x + lx * ax[0] + ly * ay[0], c.y + lx * ax[1] + ly * ay[1])
}

/// The foothold at offset `l` (m, along and across the support foot `footholds[k + 1]`)
/// for `footholds[k + 2]`, when it is allowed: at the height of the stepping region that
/// holds its sole (the nominal height without regions), with both steps of the window
/// within reach ([`check_reach`]), and not the nominal foothold itself.
fn allowed_at(
    robot: &Robot,
    footholds: &[Foothold],
    k: usize,
    settings: &StepAdjustSettings,
    l: [f64; 2],
) -> Option<Vector3<f64>> {
    let (cur, nom) = (footholds.get(k + 1)?, footholds.get(k + 2)?);
    let (c, n) = (cur.pos(), nom.pos());
    let [ax, ay] = [0, 1].map(|axis| axis_direction(cur.yaw, axis));
    let xy = Vector2::new(
        c.x + l[0] * ax[0] + l[1] * ay[0],
        c.y + l[0] * ax[1] + l[1] * ay[1],
    );
    let z = if settings.regions.is_empty() {
        n.z
    } else {
        settings
            .regions
            .iter()
            .find(|r| r.holds_sole(&sole_at(robot, nom, Vector3::new(xy.x, xy.y, r.z_m))))?
            .z_m
    };
    let p = Vector3::new(xy.x, xy.y, z);
    ((p - n).norm() > 1e-12 && within_reach(robot, footholds, k, p)).then_some(p)
}

/// Both steps of window `k` within reach ([`check_reach`]) with `p` as its `next` foothold.
fn within_reach(robot: &Robot, footholds: &[Foothold], k: usize, p: Vector3<f64>) -> bool {
    let (Some(prev), Some(cur), Some(nom)) =
        (footholds.get(k), footholds.get(k + 1), footholds.get(k + 2))
    else {
        return false;
    };
    let window = Footholds {
        previous: prev.pos(),
        current: cur.pos(),
        next: p,
        support: cur.side,
        yaw: [prev.yaw, cur.yaw, nom.yaw],
    };
    check_reach(robot, &window).is_ok()
}

fn sole_at(robot: &Robot, f: &Foothold, p: Vector3<f64>) -> Foot {
    Foot {
        center: p,
        rect_x: robot.foot_x_m,
        rect_y: robot.foot_y(f.side),
        yaw: f.yaw,
    }
}

fn arr(p: Vector3<f64>) -> [f64; 3] {
    [p.x, p.y, p.z]
}

/// The step timings a decision may give a step scheduled as `scheduled`, without repeats:
/// the scheduled one first, then [`StepAdjustSettings::step_times_s`] (with the scheduled
/// DS ratio) in file order, then [`StepAdjustSettings::double_support_ratios`] (with the
/// scheduled duration and each step time) whose single support is no shorter than the
/// shortest single support of the step times (the robot's fastest swing, as the step
/// times given declare it). With a replan inside the step (`after` = its `tau`) the window
/// keeps its phase clock, so another timing moves the touchdown of a swing that lifted off
/// at the scheduled time: only step times whose touchdown is still ahead and sooner than
/// the scheduled one, and whose swing (scheduled lift-off to that touchdown) is no faster
/// than the fastest swing; no other ratio ([`offered`]). With `after = None` these are
/// also the skills a walk learns for push recovery ([`Scenario::timings`]).
pub fn offered_timings(
    scheduled: StepTiming,
    settings: &StepAdjustSettings,
    after: Option<f64>,
) -> Vec<StepTiming> {
    let mut out: Vec<StepTiming> = Vec::new();
    for timing in offered(scheduled, settings, after) {
        if !out.contains(&timing) {
            out.push(timing);
        }
    }
    out
}

/// [`offered_timings`] in file order, repeats included, without allocating (the fall check asks
/// every tick): the scheduled timing, [`StepAdjustSettings::step_times_s`] at the scheduled
/// ratio, then each of [`StepAdjustSettings::double_support_ratios`] with the scheduled
/// duration and each step time, those whose single support is at least the fastest swing.
///
/// Inside the step (`after`) only step times that land sooner than the scheduled one, two
/// ticks ahead at least, and whose swing from the scheduled lift-off is no faster than the
/// fastest swing: the step-time gate asks for another timing only when the scheduled
/// touchdown is too late to capture the state in one step. Other double-support ratios
/// are for a cycle replan, which starts a new step: inside the step they would only move
/// the touchdown a little sooner than the shorter steps do (the stairs' 0.7 s step at 0.5
/// lands at 0.525 s, the 0.5 s step at 0.45 s), and planning them too raised the p99 of a
/// decision from 8.8 to 12.2 ms with no threshold changed (docs/performance.md).
fn offered(
    scheduled: StepTiming,
    settings: &StepAdjustSettings,
    after: Option<f64>,
) -> impl Iterator<Item = StepTiming> + '_ {
    let with = move |t: f64| StepTiming {
        step_time_s: t,
        double_support_ratio: scheduled.double_support_ratio,
    };
    let single = |t: &StepTiming| {
        let p = PhaseTimes::of_timing(t);
        p.step_time - p.ds_time
    };
    let fastest_swing = settings
        .step_times_s
        .iter()
        .map(|&t| single(&with(t)))
        .fold(single(&scheduled), f64::min);
    let lift_off = 0.5 * PhaseTimes::of_timing(&scheduled).ds_time;
    let scheduled_td = PhaseTimes::of_timing(&scheduled).touchdown();
    let durations =
        move || std::iter::once(scheduled.step_time_s).chain(settings.step_times_s.iter().copied());
    let ratios = settings
        .double_support_ratios
        .iter()
        .filter(move |_| after.is_none())
        .flat_map(move |&r| {
            durations().map(move |t| StepTiming {
                step_time_s: t,
                double_support_ratio: r,
            })
        })
        .filter(move |t| single(t) >= fastest_swing - 1e-9);
    let others = settings
        .step_times_s
        .iter()
        .map(move |&t| with(t))
        .filter(move |t| {
            let td = PhaseTimes::of_timing(t).touchdown();
            after.is_none_or(|tau| {
                td > tau + 2.0 * TICK_S
                    && td < scheduled_td
                    && td - lift_off >= fastest_swing - 1e-9
            })
        });
    std::iter::once(scheduled).chain(others).chain(ratios)
}

/// The step the walk could still take soonest, for the fall check
/// ([`crate::sim::fall::check_fall`]: "no footstep it could still take"): the earliest
/// touchdown (local time of a window) and the shortest step duration among the step
/// timings a decision may give a step scheduled as `scheduled`: the scheduled one and
/// [`StepAdjustSettings::step_times_s`]; with `after` the local time of a replan inside
/// the step, only touchdowns still ahead of it whose swing, from the scheduled lift-off,
/// is no shorter than the shortest single support of those timings. Without
/// [`StepAdjustSettings::step_times_s`] this is the scheduled step.
pub fn soonest_step(
    scheduled: StepTiming,
    settings: &StepAdjustSettings,
    after: Option<f64>,
) -> (f64, f64) {
    offered(scheduled, settings, after)
        .map(|t| (PhaseTimes::of_timing(&t).touchdown(), t.step_time_s))
        .fold((f64::INFINITY, f64::INFINITY), |(a, b), (td, tt)| {
            (a.min(td), b.min(tt))
        })
}

/// The soonest steps of window `plan` at its local time `tau` ([`soonest_step`]), on the
/// walk's `footholds`: the touchdown of the window's `next` foothold (its scheduled one
/// unless `open`, the window's replan inside the step still to come), the touchdown of
/// the step after it in the next window's own local time, and the shortest step duration;
/// never later than the plan's own.
pub fn soonest_touchdowns(
    settings: &StepAdjustSettings,
    footholds: &[Foothold],
    plan: &CyclePlan,
    tau: f64,
    open: bool,
) -> (f64, f64, f64) {
    let (td, tt) = (plan.constraints.phases.touchdown(), plan.step_time_s);
    let timing = |i: usize| footholds.get(i).map(|f| f.timing);
    let now = match timing(plan.cycle + 2) {
        Some(t) if open => soonest_step(t, settings, Some(tau)),
        _ => (td, tt),
    };
    let later = timing(plan.cycle + 3)
        .map(|t| soonest_step(t, settings, None))
        .unwrap_or((td, tt));
    (now.0.min(td), later.0.min(td), now.1.min(later.1).min(tt))
}

/// Plan window `k` on `footholds` from `state` and decide its `next` foothold
/// `footholds[k + 2]` (position and, with [`StepAdjustSettings::step_times_s`], the
/// duration of the step onto it):
/// - a cycle replan ([`Criterion::Capturable`]) plans the nominal foothold first and keeps
///   it when the plan starts at the state (so a walk without a push is unchanged);
/// - otherwise, for each step timing (the scheduled one first, then
///   [`StepAdjustSettings::step_times_s`]), the [`candidates`] (with a replan inside the
///   step, the nominal one among them) are ranked without planning ([`rank`], from [`Prediction::target`] at that timing's touchdown)
///   and the best [`StepAdjustSettings::max_plans`] are planned. The first accepted plan
///   wins; when none is, the best-scoring one if it beats the nominal plan's score (when
///   that was planned). `footholds[k + 2]` moves there.
/// - with `survives` (the walk's simulation of the rest of the walk; cycle replans only,
///   [`StepAdjustSettings::choose_by_simulation`]: for the replan inside the step, which
///   has the runner's own "never worse than the active plan" test, it changed no push
///   threshold and no random-phase walk), a choice that was not accepted and with
///   which the robot falls gives way to the first of the other planned candidates, in the
///   order of their scores and the nominal foothold among them, with which it does not.
///   The score (how far the closest safe plan starts from the measured state) does not
///   say which plan the robot can follow: stairs pushed left with 24.3 N s at 0.953 s chose
///   a 0.4 s step (closest safe plan 5.6 cm away) and fell, where the plan with the longer
///   double support (7.0 cm away) stops.
///
/// Every decision is recorded in `recovery` (trigger `trigger`, walk time `time_s`). When
/// nothing beats the nominal foothold it stays (the walk then executes the closest safe
/// plan or the previous plan, and reports the fall it cannot avoid).
#[allow(clippy::too_many_arguments)]
pub fn plan_adjusted(
    ctx: &PlanContext<'_>,
    footholds: &mut [Foothold],
    k: usize,
    state: Option<Eta>,
    start_s: f64,
    start_tick: u64,
    final_plan: bool,
    criterion: Criterion,
    trigger: &str,
    time_s: f64,
    recovery: &mut Recovery,
    survives: Option<Survives<'_>>,
) -> Result<CyclePlan, CycleFailure> {
    let sc = ctx.scenario;
    let settings = &sc.step_adjustment;
    let plan = |f: &[Foothold]| {
        plan_cycle(
            ctx.generators,
            &sc.robot,
            &sc.formulation.constraints,
            f,
            k,
            state,
            start_s,
            start_tick,
            final_plan,
        )
    };
    let t0 = std::time::Instant::now();
    let (nominal, prediction) = match criterion {
        Criterion::Capturable => {
            let nominal = plan(footholds);
            let judged = nominal.as_ref().ok().and_then(|p| criterion.judge(p));
            if judged.is_some_and(|(_, ok)| ok) || footholds.len() < k + 3 {
                return nominal;
            }
            // The closest safe plan's start against the state asked for.
            let prediction = match (&nominal, state) {
                (Ok(p), Some(s)) => {
                    let e0 = p.eval(0.0);
                    Some(Prediction::new(
                        &p.constraints,
                        0.0,
                        &s,
                        p.dcm(0.0, &e0),
                        p.cop(0.0, &e0),
                    ))
                }
                _ => None,
            };
            (Some((nominal, judged.map(|j| j.0))), prediction)
        }
        Criterion::Touchdown(pr) => {
            if footholds.len() < k + 3 {
                return plan(footholds);
            }
            (None, Some(pr))
        }
    };
    let original = footholds[k + 2];
    let after = match criterion {
        Criterion::Touchdown(pr) => Some(pr.tau),
        Criterion::Capturable => None,
    };
    let options = match prediction {
        // The scheduled step can capture the state: no other step time is needed.
        Some(pr) if after.is_some() && pr.scheduled_captures => vec![original.timing],
        _ => offered_timings(original.timing, settings, after),
    };
    let mut cands = candidates(&sc.robot, footholds, k, settings);
    // The nominal position is a candidate too when it is within reach (a moved support
    // foot can leave it out of reach), except with the scheduled timing of a cycle replan,
    // whose plan was made first.
    if (nominal.is_none() || options.len() > 1)
        && within_reach(&sc.robot, footholds, k, original.pos())
    {
        cands.push(original.pos());
    }
    let planned_first = |p: &Vector3<f64>, t: &StepTiming| {
        nominal.is_some() && *t == original.timing && (p - original.pos()).norm() <= 1e-12
    };
    // Candidates ranked (the largest list over the timings), with a cycle replan's nominal
    // plan when it is not among them.
    let with_nominal_first = usize::from(nominal.is_some() && options.len() == 1);
    let mut ranked = cands.len() + with_nominal_first;
    let mut best: Option<(f64, bool, Foothold, CyclePlan)> = None;
    // A replan inside the step that planned the nominal foothold: its score and plan,
    // kept apart from `best` so that a foothold that does not move is never handed the
    // plan of one that does.
    let mut kept: Option<(f64, bool, CyclePlan)> = None;
    // With `survives`, every planned candidate that was not accepted: score, foothold, plan.
    let mut alternatives: Vec<(f64, Foothold, CyclePlan)> = Vec::new();
    let mut nominal_score = nominal.as_ref().and_then(|n| n.1);
    let mut tried = usize::from(nominal.is_some());
    'timings: for timing in &options {
        let target = match prediction {
            Some(pr) => {
                let td = PhaseTimes::of_timing(timing).touchdown();
                let target = pr.target(original.pos(), td);
                beside_stance(&sc.robot, footholds, k, target, pr.touchdown_dcm(td))
            }
            None => original.pos().xy(),
        };
        // The candidates of the previous timing left their last try in `footholds`.
        footholds[k + 2] = original;
        let mut ranked_here = cands.clone();
        if prediction.is_some()
            && let Some(p) = nearest_allowed(&sc.robot, footholds, k, settings, target)
            && ranked_here.iter().all(|q| (q - p).norm() > 1e-9)
        {
            ranked_here.push(p);
        }
        ranked = ranked.max(ranked_here.len() + with_nominal_first);
        rank(&mut ranked_here, target);
        let best_ranked = ranked_here.iter().filter(|p| !planned_first(p, timing));
        for p in best_ranked.take(settings.max_plans.max(1)) {
            tried += 1;
            let mut f = original;
            f.position = arr(*p);
            f.timing = *timing;
            footholds[k + 2] = f;
            let Ok(planned) = plan(footholds) else {
                continue;
            };
            let Some((score, ok)) = criterion.judge(&planned) else {
                continue;
            };
            if f == original {
                nominal_score = Some(score);
                kept = Some((score, ok, planned));
                if ok {
                    break 'timings;
                }
                continue;
            }
            if ok {
                best = Some((score, true, f, planned));
                break 'timings;
            }
            if survives.is_some() {
                alternatives.push((score, f, planned.clone()));
            }
            if best.as_ref().is_none_or(|b| score < b.0) {
                best = Some((score, false, f, planned));
            }
        }
    }
    footholds[k + 2] = original;
    let with_nominal = usize::from(nominal.is_some());
    let why = match &nominal {
        Some((Ok(_), Some(s))) => format!("nominal foothold: {}", criterion.describe(*s)),
        Some((Ok(_), None)) => "the nominal plan did not verify".to_string(),
        Some((Err(f), _)) => format!("the nominal plan failed: {}", f.error),
        None => "push detected".to_string(),
    };
    let gain = |s: f64| nominal_score.is_none_or(|n| s < n - MIN_GAIN_M);
    let where_ = if settings.regions.is_empty() {
        ""
    } else {
        " and inside the stepping regions"
    };
    let record = |adjusted: Option<Foothold>, tried: usize, reason: String| StepAdjustment {
        cycle: k,
        time_s,
        trigger: trigger.into(),
        foothold: k + 2,
        original: original.position,
        adjusted: adjusted.map(|f| f.position),
        original_step_time_s: original.timing.step_time_s,
        step_time_s: adjusted.unwrap_or(original).timing.step_time_s,
        original_double_support_ratio: original.timing.double_support_ratio,
        double_support_ratio: adjusted.unwrap_or(original).timing.double_support_ratio,
        candidates: tried,
        ranked,
        search_ms: t0.elapsed().as_secs_f64() * 1e3,
        reason,
    };
    // `best` never holds the nominal foothold (that is `kept`); an accepted nominal plan
    // wins over any candidate that was not accepted.
    let kept_accepted = kept.as_ref().is_some_and(|k| k.1);
    let mut moved = best.filter(|b| b.1 || (gain(b.0) && !kept_accepted));
    let mut simulated = String::new();
    if let (Some(survives), Criterion::Capturable) = (survives, criterion) {
        let nominal_plan = match &nominal {
            Some((Ok(p), _)) if !matches!(p.outcome, Outcome::Planned) => Some(p),
            _ => None,
        };
        let mut falls = |f: Foothold, p: &CyclePlan| {
            footholds[k + 2] = f;
            let fell = !survives(p, footholds);
            footholds[k + 2] = original;
            fell
        };
        let chosen_falls = match &moved {
            Some((_, ok, f, p)) => !ok && falls(*f, p),
            None => nominal_plan.is_some_and(|p| falls(original, p)),
        };
        if chosen_falls {
            // The others in the order of their scores, the nominal foothold among them.
            let chosen = moved.as_ref().map(|m| m.2);
            let mut order: Vec<(f64, Option<usize>)> = alternatives
                .iter()
                .enumerate()
                .filter(|(_, a)| Some(a.1) != chosen)
                .map(|(i, a)| (a.0, Some(i)))
                .collect();
            if chosen.is_some() && nominal_plan.is_some() {
                order.push((nominal_score.unwrap_or(f64::INFINITY), None));
            }
            order.sort_by(|a, b| a.0.total_cmp(&b.0));
            for (score, i) in order {
                let survived = match i {
                    Some(i) => !falls(alternatives[i].1, &alternatives[i].2),
                    None => nominal_plan.is_some_and(|p| !falls(original, p)),
                };
                if survived {
                    moved = i.map(|i| {
                        let (s, f, p) = alternatives.swap_remove(i);
                        (s, false, f, p)
                    });
                    simulated = format!(
                        "; simulated to the end of the walk, the best-scoring plan falls and this one (score {score:.4} m) does not"
                    );
                    break;
                }
            }
        }
    }
    match (moved, kept) {
        (Some((score, ok, f, plan)), _) => {
            footholds[k + 2] = f;
            let moved = (f.pos() - original.pos()).norm();
            let (now, was) = (f.timing, original.timing);
            let mut timing = String::new();
            if now.step_time_s != was.step_time_s {
                timing += &format!(
                    ", step time {} s instead of {} s",
                    now.step_time_s, was.step_time_s
                );
            }
            if now.double_support_ratio != was.double_support_ratio {
                timing += &format!(
                    ", double-support ratio {} instead of {}",
                    now.double_support_ratio, was.double_support_ratio
                );
            }
            let reason = format!(
                "{why}; moved {moved:.3} m{timing} to the {} ({}){simulated}",
                if ok {
                    "best-ranked accepted foothold"
                } else if simulated.is_empty() {
                    "best-scoring planned foothold"
                } else {
                    "planned foothold"
                },
                criterion.describe(score)
            );
            recovery.adjustments.push(record(Some(f), tried, reason));
            Ok(plan)
        }
        (None, Some((score, _, plan))) => {
            // A replan inside the step whose nominal foothold planned best (or within
            // MIN_GAIN_M of the best): kept, with its own plan.
            let reason = if cands.len() == 1 {
                format!(
                    "{why}; no other candidate foothold within reach{where_}: the nominal one is kept ({})",
                    criterion.describe(score)
                )
            } else {
                format!(
                    "{why}; no other foothold scores better than the nominal one by {} mm ({})",
                    MIN_GAIN_M * 1e3,
                    criterion.describe(score)
                )
            };
            recovery.adjustments.push(record(None, tried, reason));
            Ok(plan)
        }
        (None, None) => {
            let reason = format!(
                "{why}; none of the {} planned of {} candidate footholds within reach{where_}{} does better{simulated}",
                tried - with_nominal,
                cands.len(),
                if options.len() > 1 {
                    format!(" (over {} step times)", options.len())
                } else {
                    String::new()
                }
            );
            let (fallback, tried) = match nominal {
                Some((n, _)) => (n, tried),
                None => (plan(footholds), tried + 1),
            };
            recovery.adjustments.push(record(None, tried, reason));
            fallback
        }
    }
}

/// A push detected inside the step ([`detect_push`]): what the replan of the window starts
/// from and how its candidates are judged.
#[derive(Debug, Clone, Copy)]
pub struct PushReplan {
    /// Local time of the measurement in the active window (s).
    pub tau: f64,
    /// The re-anchored start state of the window (module documentation).
    pub start: Eta,
    /// The criterion of the decision ([`Criterion::Touchdown`]).
    pub criterion: Criterion,
    /// Walk time of the measurement (s).
    pub time_s: f64,
}

/// Push detection: when the measured state `measured` at the active plan's local time
/// `tau` (tick `tick`) has a DCM outside the band around the plan's, and the window's
/// `next` foothold is still ahead (before its touchdown), the replan of the window: the
/// re-anchored start (module documentation) and the touchdown criterion. `None` without a
/// push.
pub fn detect_push(
    scenario: &Scenario,
    active: &CyclePlan,
    tick: u64,
    measured: &Eta,
) -> Option<PushReplan> {
    let settings = &scenario.step_adjustment;
    if tick < active.start_tick {
        return None;
    }
    let tau_ticks = tick - active.start_tick;
    let tau = tau_ticks as f64 * TICK_S;
    if tau_ticks == 0 || tau >= active.constraints.phases.touchdown() {
        return None;
    }
    let planned = active.eval(tau);
    let cons = &active.constraints;
    let mut prediction = Prediction::new(
        cons,
        tau,
        measured,
        active.dcm(tau, &planned),
        active.cop(tau, &planned),
    );
    let err = prediction.error;
    let band = settings.dcm_band_m;
    if !(err.x.abs() > band || err.y.abs() > band) || !err.iter().all(|v| v.is_finite()) {
        return None;
    }
    // The fall check's own test with the scheduled touchdown and one step (no height
    // check here): other step times are worth their plans only when the scheduled step
    // alone cannot capture the state. With the fall check's N steps the recovery failed
    // more often (coman-push, random backward pushes: 16 of 20 survived against 17). It
    // asks with the omega measured now, not over the robot's bounds of eq. (10) as the fall
    // check does: the lowest omega grows the region, and a coman-push state inside it
    // only that way kept the 0.8 s step and fell (tests/step_adjust.rs).
    let scheduled = StanceInfo {
        support: cons.support_polygon(tau),
        contacts: Vec::new(),
        stance: cons.current,
        stance_side: active.footholds.support,
        tau: (cons.phases.touchdown() - tau).max(0.0),
        step_time: active.step_time_s,
    };
    prediction.scheduled_captures = captures(
        &scenario.robot,
        &scheduled,
        1,
        prediction.xi,
        Interval::new(prediction.omega, prediction.omega),
    );
    // The DCM error at the window's start that grows into `err` at tau (d/dt e = omega e).
    let omega = cons.true_omega(tau, &planned);
    let mut start = active.eval(0.0);
    let gain = omega * (-omega * tau).exp();
    start[3] += gain * err.x;
    start[4] += gain * err.y;
    Some(PushReplan {
        tau,
        start,
        criterion: Criterion::Touchdown(prediction),
        time_s: active.start_s + tau,
    })
}

/// The replan inside the step: on a push detected by [`detect_push`], replan the active
/// window from the re-anchored start with [`plan_adjusted`]. At most once per window.
/// Returns the plan and the window's `next` foothold as it was before the decision.
pub fn replan_in_step(
    ctx: &PlanContext<'_>,
    footholds: &mut [Foothold],
    active: &CyclePlan,
    tick: u64,
    measured: &Eta,
    recovery: &mut Recovery,
) -> Option<(CyclePlan, Foothold)> {
    if !recovery.may_replan(active.start_tick) {
        return None;
    }
    let push = detect_push(ctx.scenario, active, tick, measured)?;
    recovery.replanned_window = Some(active.start_tick);
    let before = *footholds.get(active.cycle + 2)?;
    plan_adjusted(
        ctx,
        footholds,
        active.cycle,
        Some(push.start),
        active.start_s,
        active.start_tick,
        active.final_plan,
        push.criterion,
        "push_detected",
        push.time_s,
        recovery,
        None,
    )
    .ok()
    .map(|p| (p, before))
}

/// A replan after the touchdown ([`replan_after_touchdown`]): the DCM error that triggered
/// it and the plan (or why there is none).
#[derive(Debug)]
pub struct TouchdownReplan {
    /// Local time of the measurement in the window (s).
    pub tau: f64,
    /// Largest axis distance between the measured DCM and the plan's (m).
    pub dcm_error_m: f64,
    /// The share of the way from the active plan's state to the measured one that the
    /// plan passes through: 1 for the measured state itself, less when only a state
    /// between them could be planned through (0 with no plan).
    pub share: f64,
    /// Plans made.
    pub plans: usize,
    /// The time they took (ms).
    pub search_ms: f64,
    /// The plan (verified), or the planner's answer for the measured state.
    pub plan: Result<CyclePlan, CycleFailure>,
}

/// The replan after the touchdown on the window's `next` foothold: between that touchdown
/// and the window's end `T` (its double support), when the measured DCM is further than
/// `dcm_band_m` from the active plan's, the window is planned again *through the measured
/// state* at `tau` ([`PlanRequest::state_at`](crate::model::PlanRequest); rows and
/// verification from `tau` on, the footholds as they are: the foot has landed). At most
/// once per window, with a generator that can ([`Generator::plans_through_state_at`]
/// (crate::plan::Generator)). `None` when no replan is due.
///
/// When no plan passes through the measured state (its DCM outside the robust rows just
/// after `tau`, say), the closest state that one does, along the line from the active
/// plan's state at `tau` (`lambda = 0`, which the active plan itself passes through) to the
/// measured one (`lambda = 1`), is found by [`StepAdjustSettings::touchdown_bisections`]
/// bisections on `lambda`: the plan through the largest `lambda` found is the one handed
/// over, like the closest safe plan of a cycle replan. It is safe for the state it passes
/// through; the robot is `(1 - lambda)` of the error away from it.
///
/// Why: the plan a push leaves the controller with (the closest safe plan of the replan
/// inside the step) can start centimetres from the measured state. After the touchdown the
/// DCM law then tracks that stale reference and moves the CoP back toward the old stance
/// foot, while the DCM still sits on the new sole; the next cycle replan, at `T`, comes too
/// late (docs/method.md section 15).
pub fn replan_after_touchdown(
    ctx: &PlanContext<'_>,
    footholds: &[Foothold],
    active: &CyclePlan,
    tick: u64,
    measured: &Eta,
    recovery: &mut Recovery,
) -> Option<TouchdownReplan> {
    let sc = ctx.scenario;
    let settings = &sc.step_adjustment;
    if !settings.replan_after_touchdown
        || tick < active.start_tick
        || recovery.touchdown_window == Some(active.start_tick)
    {
        return None;
    }
    let tau = (tick - active.start_tick) as f64 * TICK_S;
    let cons = &active.constraints;
    // Strictly inside the window's first step: the cycle replan takes over at T.
    if tau < cons.phases.touchdown() || tau > active.step_time_s - 1.5 * TICK_S {
        return None;
    }
    let next = footholds.get(active.cycle + 2)?;
    if !ctx.generators.get(&next.timing)?.plans_through_state_at() {
        return None;
    }
    let planned = active.eval(tau);
    let error = Prediction::new(
        cons,
        tau,
        measured,
        active.dcm(tau, &planned),
        active.cop(tau, &planned),
    )
    .error;
    let dcm_error_m = error.x.abs().max(error.y.abs());
    // A NaN error (a state that is not viable) is no reason to replan either.
    if dcm_error_m.is_nan() || dcm_error_m <= settings.dcm_band_m {
        return None;
    }
    recovery.touchdown_window = Some(active.start_tick);
    let t0 = std::time::Instant::now();
    let through = |lambda: f64| {
        // Position and velocity `lambda` of the way; the measured acceleration (free in the
        // plan: only position and velocity are met).
        let mut state = *measured;
        for i in 0..6 {
            state[i] = planned[i] + lambda * (measured[i] - planned[i]);
        }
        plan_cycle_through(
            ctx.generators,
            &sc.robot,
            &sc.formulation.constraints,
            footholds,
            active.cycle,
            Some(active.eval(0.0)),
            Some(TimedState { t_s: tau, state }),
            active.start_s,
            active.start_tick,
            active.final_plan,
        )
    };
    let verified =
        |p: &Result<CyclePlan, CycleFailure>| p.as_ref().is_ok_and(|p| p.report.verified);
    let mut plan = through(1.0);
    let (mut plans, mut share) = (1, 1.0);
    if !verified(&plan) {
        // Bisection on [share, hi]: `share` is the largest lambda planned through so far.
        share = 0.0;
        let mut hi = 1.0;
        for _ in 0..settings.touchdown_bisections {
            let lambda = 0.5 * (share + hi);
            let p = through(lambda);
            plans += 1;
            if let Some(mut found) = p.ok().filter(|p| p.report.verified) {
                share = lambda;
                // The walk's joins measure the plan against the state the robot is in.
                found.requested_at = Some(TimedState {
                    t_s: tau,
                    state: *measured,
                });
                plan = Ok(found);
            } else {
                hi = lambda;
            }
        }
    }
    Some(TouchdownReplan {
        tau,
        dcm_error_m,
        share,
        plans,
        search_ms: t0.elapsed().as_secs_f64() * 1e3,
        plan,
    })
}

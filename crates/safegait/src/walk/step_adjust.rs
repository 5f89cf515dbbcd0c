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
//!   projected the start state, or failed, or did not verify) is replaced by a search over
//!   candidate footholds ([`candidates`]): a grid over the robot's reach from the support
//!   foot, each candidate on allowed ground ([`SteppingRegion`]) and within reach
//!   (`check_reach`, both steps of the window), ordered by distance from the nominal
//!   foothold; every candidate is planned by the walk's own generator (so it is verified
//!   on the 1 ms grid against the rows of the footholds actually used) and scored by a
//!   [`Criterion`]; a plan that does not verify is never chosen. The next window does
//!   the same for its own `next` foothold, so a push that one step cannot absorb is
//!   recovered in two or three adjusted steps.
//!
//! A search, not footholds as QP variables: the one- and zero-step rows are linear in the
//! foothold, but the support polygons, the support height of omega (eq. 8), the phase
//! structure of the CoP rows and the frame the skill is expressed in all depend on it, and
//! the planner's per-skill factorisation and row scans assume fixed footholds. A search
//! reuses the planner unchanged (one verifier, the same rows), is deterministic (fixed
//! candidate order) and costs one plan per candidate (a few ms from a pushed state),
//! paid only when the nominal foothold fails.

use nalgebra::{Vector2, Vector3};
use serde::Serialize;

use crate::constraints::geometry::{Foot, axis_direction};
use crate::model::robot::{Interval, Robot};
use crate::model::{Eta, Footholds, reach::check_reach};
use crate::plan::Outcome;

use super::footsteps::Foothold;
use super::generators::GeneratorSet;
use super::horizon::{CycleFailure, CyclePlan, plan_cycle};
use super::scenario::Scenario;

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
    /// Allowed stepping regions; empty: the whole floor at the nominal foothold's height.
    pub regions: Vec<SteppingRegion>,
}

impl Default for StepAdjustSettings {
    fn default() -> Self {
        StepAdjustSettings {
            enabled: true,
            dcm_band_m: 0.02,
            grid_m: 0.025,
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
    /// Candidates planned (the nominal one included).
    pub candidates: usize,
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
    /// Every decision so far.
    pub adjustments: Vec<StepAdjustment>,
}

/// What a plan of the walk needs besides its footholds.
pub struct PlanContext<'s> {
    /// The walk's generators.
    pub generators: &'s GeneratorSet,
    /// The scenario (robot, rows, settings).
    pub scenario: &'s Scenario,
}

/// How a candidate plan is judged: a score (`None`: the plan failed or did not verify on
/// the 1 ms grid) that accepts the plan at once when it is at most the threshold; when no
/// candidate is accepted, the lowest score wins if it beats the nominal plan's.
#[derive(Debug, Clone, Copy)]
pub enum Criterion {
    /// The plan starts at the state it was asked to (score 0), or starts `error_m` away
    /// from it (the closest safe plan; score `error_m`). Threshold 0.
    Capturable,
    /// For a replan inside the step, whose window starts before the measurement (module
    /// documentation): the score is the largest axis distance of `dcm`, the DCM predicted
    /// at the touchdown on `next`, outside the plan's `next` sole (a sole that holds it makes
    /// the state zero-step capturable there, eq. 4), plus the largest axis distance between
    /// the plan's DCM at `tau` and the measured one (how far the reference handed to the
    /// controller is from the measured state). Threshold 0: every candidate is planned and
    /// the lowest score wins (ties: the fixed candidate order).
    Touchdown {
        /// Predicted DCM at the touchdown on `next` (m).
        dcm: Vector2<f64>,
        /// Local time of the measurement (s).
        tau: f64,
        /// Measured DCM (m).
        measured: Vector2<f64>,
    },
}

impl Criterion {
    /// The score of a plan (see [`Criterion`]).
    pub fn score(&self, p: &CyclePlan) -> Option<f64> {
        if !p.report.verified {
            return None;
        }
        match *self {
            Criterion::Capturable => Some(match &p.outcome {
                Outcome::Planned => 0.0,
                Outcome::NotCapturable { error_m, .. } => *error_m,
            }),
            Criterion::Touchdown { dcm, tau, measured } => {
                let n = &p.constraints.next;
                let out = |iv: Interval, v: f64| (iv.min - v).max(v - iv.max).max(0.0);
                let a = out(n.x_range(), dcm.x).max(out(n.y_range(), dcm.y));
                let d = p.dcm(tau, &p.eval(tau)) - measured;
                let b = d.x.abs().max(d.y.abs());
                let s = a + b;
                s.is_finite().then_some(s)
            }
        }
    }

    fn threshold(&self) -> f64 {
        0.0
    }

    fn describe(&self, score: f64) -> String {
        match self {
            Criterion::Capturable => {
                format!("the closest safe plan starts {score:.4} m from the measured state")
            }
            Criterion::Touchdown { .. } => {
                format!("the DCM predicted at touchdown is {score:.4} m outside the sole")
            }
        }
    }
}

/// Scores below the nominal plan's by less than this do not move a foot (m).
const MIN_GAIN_M: f64 = 1e-3;

/// The candidate footholds for `footholds[k + 2]` (the `next` of window `k`, made from
/// the support `footholds[k + 1]`), nominal one excluded: a grid of spacing `grid_m` over
/// the robot's step limits in the support foot's frame (eq. 6; lateral limits mirrored for
/// a left support; turned with the support foot's heading), with the nominal heading, at
/// the height of the stepping region that holds the sole (the nominal
/// height without regions), kept when both steps of the window are within reach
/// ([`check_reach`]); ordered by horizontal distance from the nominal foothold, then by x,
/// then by y (a fixed order).
pub fn candidates(
    robot: &Robot,
    footholds: &[Foothold],
    k: usize,
    settings: &StepAdjustSettings,
) -> Vec<Vector3<f64>> {
    let (Some(prev), Some(cur), Some(nom)) =
        (footholds.get(k), footholds.get(k + 1), footholds.get(k + 2))
    else {
        return Vec::new();
    };
    let (c, n) = (cur.pos(), nom.pos());
    let grid = |iv: Interval| -> Vec<f64> {
        let h = settings.grid_m.max(1e-3);
        let count = ((iv.max - iv.min) / h + 1e-9).floor() as usize;
        (0..=count).map(|i| iv.min + i as f64 * h).collect()
    };
    let [ax, ay] = [0, 1].map(|axis| axis_direction(cur.yaw, axis));
    let mut out = Vec::new();
    for lx in grid(robot.step_length_m) {
        for ly in grid(robot.step_width(cur.side)) {
            let xy = Vector2::new(c.x + lx * ax[0] + ly * ay[0], c.y + lx * ax[1] + ly * ay[1]);
            let sole = |z: f64| Foot {
                center: Vector3::new(xy.x, xy.y, z),
                rect_x: robot.foot_x_m,
                rect_y: robot.foot_y(nom.side),
                yaw: nom.yaw,
            };
            let z = if settings.regions.is_empty() {
                Some(n.z)
            } else {
                settings
                    .regions
                    .iter()
                    .find(|r| r.holds_sole(&sole(r.z_m)))
                    .map(|r| r.z_m)
            };
            let Some(z) = z else { continue };
            let p = Vector3::new(xy.x, xy.y, z);
            let window = Footholds {
                previous: prev.pos(),
                current: c,
                next: p,
                support: cur.side,
                yaw: [prev.yaw, cur.yaw, nom.yaw],
            };
            if (p - n).norm() > 1e-12 && check_reach(robot, &window).is_ok() {
                out.push(p);
            }
        }
    }
    let key = |p: &Vector3<f64>| (p.xy() - n.xy()).norm();
    out.sort_by(|a, b| {
        key(a)
            .total_cmp(&key(b))
            .then(a.x.total_cmp(&b.x))
            .then(a.y.total_cmp(&b.y))
    });
    out
}

fn arr(p: Vector3<f64>) -> [f64; 3] {
    [p.x, p.y, p.z]
}

/// Plan window `k` on `footholds` from `state`; when the plan on the nominal `next`
/// foothold is not accepted by `criterion`, search the [`candidates`]: the first accepted
/// plan wins, else the best-scoring one if it beats the nominal plan, and
/// `footholds[k + 2]` moves there. Every search is recorded in `recovery` (trigger
/// `trigger`, walk time `time_s`). When nothing beats the nominal foothold it stays (the
/// walk then executes the closest safe plan or the previous plan, and reports the fall it
/// cannot avoid).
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
) -> Result<CyclePlan, CycleFailure> {
    let sc = ctx.scenario;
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
    let thr = criterion.threshold();
    let t0 = std::time::Instant::now();
    let nominal = plan(footholds);
    let nominal_score = nominal.as_ref().ok().and_then(|p| criterion.score(p));
    if nominal_score.is_some_and(|s| s <= thr) || footholds.len() < k + 3 {
        return nominal;
    }
    let original = footholds[k + 2];
    let why = match (&nominal, nominal_score) {
        (Ok(_), Some(s)) => format!("nominal foothold: {}", criterion.describe(s)),
        (Ok(_), None) => "the nominal plan did not verify".to_string(),
        (Err(f), _) => format!("the nominal plan failed: {}", f.error),
    };
    let cands = candidates(&sc.robot, footholds, k, &sc.step_adjustment);
    let mut best: Option<(f64, Vector3<f64>, CyclePlan)> = None;
    let mut tried = 1;
    for p in &cands {
        tried += 1;
        footholds[k + 2].position = arr(*p);
        let Ok(plan) = plan(footholds) else { continue };
        let Some(score) = criterion.score(&plan) else {
            continue;
        };
        if score <= thr {
            best = Some((score, *p, plan));
            break;
        }
        if best.as_ref().is_none_or(|b| score < b.0) {
            best = Some((score, *p, plan));
        }
    }
    let gain = |s: f64| nominal_score.is_none_or(|n| s < n - MIN_GAIN_M);
    match best {
        Some((score, p, plan)) if score <= thr || gain(score) => {
            footholds[k + 2].position = arr(p);
            recovery.adjustments.push(StepAdjustment {
                cycle: k,
                time_s,
                trigger: trigger.into(),
                foothold: k + 2,
                original: original.position,
                adjusted: Some(arr(p)),
                candidates: tried,
                search_ms: t0.elapsed().as_secs_f64() * 1e3,
                reason: format!(
                    "{why}; moved {:.3} m to the {} ({})",
                    (p - original.pos()).norm(),
                    if score <= thr {
                        "nearest accepted foothold"
                    } else {
                        "best foothold, none accepted"
                    },
                    criterion.describe(score)
                ),
            });
            Ok(plan)
        }
        _ => {
            footholds[k + 2] = original;
            recovery.adjustments.push(StepAdjustment {
                cycle: k,
                time_s,
                trigger: trigger.into(),
                foothold: k + 2,
                original: original.position,
                adjusted: None,
                candidates: tried,
                search_ms: t0.elapsed().as_secs_f64() * 1e3,
                reason: format!(
                    "{why}; none of the {} candidate footholds within reach{} does better",
                    cands.len(),
                    if sc.step_adjustment.regions.is_empty() {
                        ""
                    } else {
                        " and inside the stepping regions"
                    }
                ),
            });
            nominal
        }
    }
}

/// Push detection and the replan inside the step: when the measured state `measured` at
/// the active plan's local time `tau` has a DCM outside the band around the plan's, and the
/// window's `next` foothold is still ahead (before its touchdown, not during a final hold),
/// replan the window from the re-anchored start state (module documentation) with
/// [`plan_adjusted`]. At most once per window.
pub fn replan_in_step(
    ctx: &PlanContext<'_>,
    footholds: &mut [Foothold],
    active: &CyclePlan,
    tick: u64,
    measured: &Eta,
    recovery: &mut Recovery,
) -> Option<CyclePlan> {
    let settings = &ctx.scenario.step_adjustment;
    if recovery.replanned_window == Some(active.start_tick) || tick < active.start_tick {
        return None;
    }
    let tau_ticks = tick - active.start_tick;
    let tau = tau_ticks as f64 * super::scenario::TICK_S;
    if tau_ticks == 0 || tau >= active.constraints.phases.touchdown() {
        return None;
    }
    let planned = active.eval(tau);
    let (xi_plan, xi_meas) = (active.dcm(tau, &planned), active.dcm(tau, measured));
    let err = xi_meas - xi_plan;
    let band = settings.dcm_band_m;
    if !(err.x.abs() > band || err.y.abs() > band) || !err.iter().all(|v| v.is_finite()) {
        return None;
    }
    recovery.replanned_window = Some(active.start_tick);
    // The DCM at the touchdown on `next` (LIP, eq. 9 dynamics d/dt xi = omega (xi - p)),
    // with the CoP held at the point of the support sole nearest the measured DCM, where a
    // saturated DCM controller puts it.
    let sole = &active.constraints.current;
    let omega_m = active.constraints.true_omega(tau, measured);
    let grow = (omega_m * (active.constraints.phases.touchdown() - tau)).exp();
    let cop = Vector2::new(
        xi_meas.x.clamp(sole.x_range().min, sole.x_range().max),
        xi_meas.y.clamp(sole.y_range().min, sole.y_range().max),
    );
    let xi_td = cop + (xi_meas - cop) * grow;
    // The DCM error at the window's start that grows into `err` at tau (d/dt e = omega e).
    let omega = active.constraints.true_omega(tau, &planned);
    let mut start = active.eval(0.0);
    let gain = omega * (-omega * tau).exp();
    start[3] += gain * err.x;
    start[4] += gain * err.y;
    let time_s = active.start_s + tau;
    plan_adjusted(
        ctx,
        footholds,
        active.cycle,
        Some(start),
        active.start_s,
        active.start_tick,
        active.final_plan,
        Criterion::Touchdown {
            dcm: xi_td,
            tau,
            measured: xi_meas,
        },
        "push_detected",
        time_s,
        recovery,
    )
    .ok()
}

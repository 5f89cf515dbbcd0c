//! The planner: a learned [`Skill`] + footholds `(d^{i-1}, d^i, d^{i+1})` + support side +
//! optional current state -> a verified two-step [`Plan`] (Sections IV-VI).
//!
//! One plan is one LC-KMP problem (32): the skill's fixed Hessian, the desired points'
//! linear term, and the rows of [`Constraints`]. Rows are generated lazily: solve, scan the
//! constraint times for violated rows, add the worst row of every violated run, re-solve
//! from the current active set, until nothing is violated. For a convex QP this is exact —
//! the result is the optimum of the problem with *all* rows — while the QP only ever holds
//! the few rows that matter. Afterwards every row is checked on the dense 1 ms grid,
//! always; a plan beyond tolerance is never returned as valid (it comes back inside
//! [`PlanError::Unsafe`] with its report, so it can still be inspected).

use std::collections::BTreeMap;
use std::fmt;
use std::sync::Arc;
use std::time::Instant;

use nalgebra::Vector2;
use serde::Serialize;

use crate::constraints::compiled::{CompiledRows, Template, TimeTable};
use crate::constraints::diagnose::{self, Infeasibility};
use crate::constraints::{ConstraintSpec, Constraints, Family, Label, Phase};
use crate::learn::kmp::{
    BasisTable, EtaBlock, KernelBasis, LANES, eta_from_basis, eta_from_interleaved, interleave,
    row_from_basis,
};
use crate::learn::skill::{ConstraintTimes, Skill};
use crate::model::InputError;
use crate::model::footholds::Footholds;
use crate::model::robot::{Interval, Side};
use crate::model::state::{Eta, all_finite};
use crate::plan::desired::{DesiredPoint, desired_points_with_heights};
use crate::qp::{ActiveSetSolver, GiSettings, QpError};
use crate::util::simd;

/// Tolerances and limits of the planner.
#[derive(Debug, Clone)]
pub struct PlannerSettings {
    /// A row counts as violated (and is added to the QP) above this (row units).
    pub constraint_tol: f64,
    /// A plan is verified when no row on the dense 1 ms grid is violated by more than this.
    pub verify_tol: f64,
    /// Rounds of lazy row generation before giving up.
    pub max_rounds: usize,
    /// Largest position error (m) at t = 0 accepted when a current state is given.
    pub initial_state_tol_m: f64,
    /// A current state whose DCM lies outside the capture region at `t = 0` (the phase-one
    /// check) is, instead of refused, moved to the nearest capturable state by a change of
    /// its CoM velocity only ([`diagnose::nearest_capturable_state`]), planned from, and
    /// returned as [`PlanError::NotCapturable`] with the plan and `error_m` the DCM shift.
    /// Off by default (a request that cannot be kept is an error); the walk turns it on, as
    /// a pushed robot must still act on the closest safe plan rather than on the plan it
    /// was pushed off.
    pub project_uncapturable_state: bool,
    /// Safety margin of rows in metres (DCM, CoP, height) when rows are imposed on the dense
    /// grid: the QP holds `g^T eta >= c + margin` at the 1 ms times so that the trajectory
    /// *between* them stays inside the true row too (a sampled row can only bulge by
    /// `dt^2/8 max |v''|` between samples). Verification always reports the true rows.
    pub margin_length_m: f64,
    /// The same margin for rows in m/s^2 (omega viability, friction), whose values involve
    /// the acceleration and so vary fastest between samples.
    pub margin_accel_mps2: f64,
    /// In dense mode, rows are first searched every `coarse_stride`-th grid time (5 ms), then
    /// on every time; violations are wide runs, so the coarse scans find nearly all of them
    /// at a fifth of the cost.
    pub coarse_stride: usize,
    /// A violated run of one row contributes its worst time from every segment of this many
    /// grid times (fewer rounds of re-solving and re-scanning for wide violations).
    /// Off by default (`usize::MAX`): measured, it added rows without saving rounds.
    pub segment_steps: usize,
    /// With every violated row, also add it at this many neighbouring scanned times on
    /// each side, in coarse scans ...
    pub neighbours_coarse: usize,
    /// ... and in dense scans.
    pub neighbours_dense: usize,
    /// Spacing (in 1 ms steps) of the neighbours added around a coarse-scan violation.
    pub coarse_fill: usize,
    /// With every warm-started row, also add it this many grid times to each side.
    pub warm_neighbours: usize,
    /// After the coarse scans, scan the 1 ms times within `coarse_stride` of each active row
    /// before the whole 1 ms grid: the peaks that fell between coarse times are found
    /// there, at a few per cent of a full scan, so the full scan usually finds nothing left
    /// to add and is needed once, as the check (default true; the result is the same).
    pub local_refinement: bool,
    /// Let a block of times through when every row clears its threshold at all of them
    /// (one comparison per row and block) instead of looking at each row at each time
    /// (same result; a benchmark switch).
    pub screen: bool,
    /// Settings of the active-set QP solver.
    pub qp: GiSettings,
}

impl Default for PlannerSettings {
    fn default() -> Self {
        PlannerSettings {
            constraint_tol: 1e-9,
            verify_tol: 1e-6,
            max_rounds: 60,
            initial_state_tol_m: 1e-3,
            project_uncapturable_state: false,
            margin_length_m: 1e-6,
            margin_accel_mps2: 1e-3,
            coarse_stride: COARSE_STRIDE,
            neighbours_coarse: 1,
            neighbours_dense: 2,
            warm_neighbours: 2,
            coarse_fill: 5,
            segment_steps: usize::MAX,
            local_refinement: true,
            screen: true,
            qp: GiSettings {
                feasibility_tol: 1e-11,
                ..GiSettings::default()
            },
        }
    }
}

/// The default [`PlannerSettings::coarse_stride`]; each skill keeps its basis table at these
/// times too, so coarse scans with it run in blocks like the dense ones.
pub const COARSE_STRIDE: usize = 5;

/// What to plan.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanRequest {
    /// The three footholds and the support side.
    pub footholds: Footholds,
    /// The robot's current state (world frame); replaces the first desired point.
    pub initial_state: Option<Eta>,
    /// Nominal CoM height above each foothold (previous, current, next) in metres; `None`
    /// uses the robot's `z_c` for all three (eqs. 42-44). Crouching or stretching sets these.
    pub com_heights_m: Option<[f64; 3]>,
}

impl PlanRequest {
    /// A request without a current state.
    pub fn new(footholds: Footholds) -> Self {
        PlanRequest {
            footholds,
            initial_state: None,
            com_heights_m: None,
        }
    }

    /// The checks every generator makes of a request besides reach: a finite current
    /// state and nominal CoM heights within the robot's limits. Returns the heights over
    /// `previous`, `current`, `next` (the robot's `z_c` where none are given).
    pub fn checked_heights(
        &self,
        robot: &crate::model::robot::Robot,
    ) -> Result<[f64; 3], InputError> {
        if self.initial_state.as_ref().is_some_and(|s| !all_finite(s)) {
            return Err(InputError::field(
                "initial_state",
                "the current state must be finite",
            ));
        }
        let heights = self
            .com_heights_m
            .unwrap_or([robot.nominal_com_height_m; 3]);
        for (h, name) in heights.iter().zip(["previous", "current", "next"]) {
            if !robot.height_m.contains(*h, 1e-12) {
                return Err(InputError::field(
                    "com_heights_m",
                    format!(
                        "nominal CoM height {h} m over the {name} foothold is outside the robot's height limits [{}, {}] m",
                        robot.height_m.min, robot.height_m.max
                    ),
                ));
            }
        }
        Ok(heights)
    }
}

/// The map between the world frame and the skill's canonical frame (right support, `d^i`
/// at the horizontal origin), DESIGN.md section 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    ox: f64,
    oy: f64,
    sy: f64,
}

impl Frame {
    /// The canonical frame of a plan on `f`.
    pub fn of(f: &Footholds) -> Self {
        Frame {
            ox: f.current.x,
            oy: f.current.y,
            sy: f.support.y_sign(),
        }
    }

    /// World -> canonical.
    pub fn to_canonical(&self, e: &Eta) -> Eta {
        let mut c = *e;
        c[0] -= self.ox;
        c[1] = self.sy * (c[1] - self.oy);
        c[4] *= self.sy;
        c[7] *= self.sy;
        c
    }

    /// [`Frame::to_world`] on a block of `eta` at [`LANES`] times (one lane per time).
    #[inline(always)]
    fn block_to_world(&self, e: &mut EtaBlock) {
        for l in 0..LANES {
            e[0][l] += self.ox;
            e[1][l] = self.sy * e[1][l] + self.oy;
            e[4][l] *= self.sy;
            e[7][l] *= self.sy;
        }
    }

    /// Canonical -> world.
    pub fn to_world(&self, c: &Eta) -> Eta {
        let mut e = *c;
        e[0] += self.ox;
        e[1] = self.sy * e[1] + self.oy;
        e[4] *= self.sy;
        e[7] *= self.sy;
        e
    }

    /// Footholds in the canonical frame (support becomes right).
    pub fn footholds_to_canonical(&self, f: &Footholds) -> Footholds {
        let m = |p: nalgebra::Vector3<f64>| {
            nalgebra::Vector3::new(p.x - self.ox, self.sy * (p.y - self.oy), p.z)
        };
        Footholds {
            previous: m(f.previous),
            current: m(f.current),
            next: m(f.next),
            support: Side::Right,
        }
    }
}

/// DCM errors over the second step (Tables III/IV).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DcmErrors {
    /// Maximal absolute error [x, y] (m).
    pub max: [f64; 2],
    /// Mean absolute error [x, y] (m).
    pub mean: [f64; 2],
}

/// Statistics of the QP solve.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct QpStats {
    /// Variables (3 x basis rank).
    pub variables: usize,
    /// Rows that entered the QP.
    pub rows: usize,
    /// Rows active at the solution.
    pub active: usize,
    /// Rounds of lazy row generation.
    pub rounds: usize,
    /// Scans of every row on the coarse (every `coarse_stride`-th) grid.
    pub coarse_scans: usize,
    /// Scans of every row on the 1 ms grid around the active rows only (see
    /// [`PlannerSettings::local_refinement`]).
    pub local_scans: usize,
    /// Scans of every row on the full 1 ms grid.
    pub dense_scans: usize,
    /// Grid times at which the state was evaluated and every row checked, over all scans
    /// (row generation and verification).
    pub evaluations: usize,
    /// Active-set iterations.
    pub iterations: usize,
}

/// Wall-clock times (ms).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Timing {
    /// Learning the skill (once per skill).
    pub learn: f64,
    /// This plan: QP with row generation, dense verification and the report.
    pub plan: f64,
    /// Stages of `plan`.
    pub stages: StageTiming,
}

/// Where a plan's time goes (ms).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct StageTiming {
    /// Checking the request, desired points, the linear term and the rows' templates.
    pub assembly: f64,
    /// Inside the QP solver.
    pub qp: f64,
    /// Scanning for violated rows and adding them (lazy row generation).
    pub generation: f64,
    /// Final check of every row on the dense grid and at the reference times.
    pub verification: f64,
    /// The plan sampled at 1 kHz in the world frame with DCM, CoP and the report's metrics.
    pub evaluation: f64,
}

/// Everything measured about a plan (the JSON keys of `safegait plan --json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlanReport {
    /// Formulation name.
    pub formulation: String,
    /// True when every row holds on the dense grid within the verification tolerance.
    pub verified: bool,
    /// Largest position error at the four desired points (m).
    pub desired_point_error_max_m: f64,
    /// Position errors (achieved - desired) at t = 0, T/2, T, 2T, per axis (m).
    pub desired_point_errors_m: [[f64; 3]; 4],
    /// Largest row violation at the reference times t_n (row units; 0 when none).
    pub violation_max_grid: f64,
    /// Largest row violation on the dense 1 ms grid (row units; 0 when none).
    pub violation_max_dense: f64,
    /// Label of the worst dense-grid violation, if any.
    pub violation_worst: Option<String>,
    /// Largest dense-grid violation per constraint family.
    pub violation_by_family: BTreeMap<String, f64>,
    /// DCM errors against the desired DCM `d^{i+1}` over the second step `[T, 2T]`.
    pub dcm_error_second_step_m: DcmErrors,
    /// CoM velocity at 2T (m/s).
    pub final_velocity_mps: [f64; 3],
    /// Largest distance of the implied CoP (eq. 7, true omega of eq. 8) outside the
    /// support region of its phase (m).
    pub cop_outside_support_max_m: f64,
    /// Labels of the rows active at the solution.
    pub active_constraints: Vec<String>,
    /// QP statistics.
    pub qp: QpStats,
    /// Timings.
    pub timing_ms: Timing,
    /// Things the user should know (e.g. a desired point not met).
    pub warnings: Vec<String>,
}

/// A two-step plan: evaluates `eta(t)` at any `t in [0, 2T]`, with its DCM, CoP and bounds.
#[derive(Debug, Clone)]
pub struct Plan {
    basis: Arc<KernelBasis>,
    z: Vec<f64>,
    frame: Frame,
    canonical: Constraints,
    /// Footholds (world frame).
    pub footholds: Footholds,
    /// Rows and regions in the world frame (bounds, support polygons).
    pub constraints: Constraints,
    /// The desired points the plan was asked to pass through (world frame).
    pub desired: [DesiredPoint; 4],
    /// Dense sample times (s).
    pub times: Vec<f64>,
    /// `eta` at [`Plan::times`] (world frame).
    pub samples: Vec<Eta>,
    /// What was measured.
    pub report: PlanReport,
}

impl Plan {
    /// Duration 2T (s).
    pub fn duration(&self) -> f64 {
        self.constraints.phases.end()
    }

    /// `eta(t)` in the world frame (t is clamped to `[0, 2T]`).
    pub fn eval(&self, t: f64) -> Eta {
        let t = t.clamp(0.0, self.duration());
        let bv = self.basis.eval(t);
        self.frame
            .to_world(&eta_from_basis(&bv, &self.z, self.basis.rank()))
    }

    /// Phase at t.
    pub fn phase(&self, t: f64) -> Phase {
        self.constraints.phases.phase_at(t)
    }

    /// True omega of eq. (8) at t for a state of this plan.
    pub fn omega(&self, t: f64, eta: &Eta) -> f64 {
        self.constraints.true_omega(t, eta)
    }

    /// True DCM `[x, y]` (eq. 9 with omega of eq. 8).
    pub fn dcm(&self, t: f64, eta: &Eta) -> [f64; 2] {
        let w = self.omega(t, eta);
        [eta[0] + eta[3] / w, eta[1] + eta[4] / w]
    }

    /// Implied CoP `[x, y]` (eq. 7 with omega of eq. 8).
    pub fn cop(&self, t: f64, eta: &Eta) -> [f64; 2] {
        let w = self.omega(t, eta);
        [eta[0] - eta[6] / (w * w), eta[1] - eta[7] / (w * w)]
    }

    /// DCM capture region `[x, y]` at t (world frame, eqs. 19-22).
    pub fn dcm_bounds(&self, t: f64) -> [Interval; 2] {
        let p = self.phase(t);
        [
            crate::constraints::dcm::region(&self.constraints, t, p, 0),
            crate::constraints::dcm::region(&self.constraints, t, p, 1),
        ]
    }

    /// Coefficients in the kernel basis (canonical frame).
    pub fn coefficients(&self) -> &[f64] {
        &self.z
    }

    /// The rows in the skill's canonical frame (same labels as in the world frame).
    pub fn canonical_constraints(&self) -> &Constraints {
        &self.canonical
    }
}

/// Why no valid plan is returned.
#[derive(Debug, thiserror::Error)]
pub enum PlanError {
    /// A request input is invalid (footholds out of reach, NaN state, ...).
    #[error("{0}")]
    Input(InputError),
    /// The request cannot be planned: the step, phase, time and constraint family that
    /// cannot be met, from a phase-one check of the request (reach, rise, crossing feet, a
    /// state that is not capturable) or from the QP's Farkas certificate (the row that
    /// cannot be met and the rows that prevent it). See [`crate::constraints::diagnose`].
    #[error("infeasible: {0}")]
    Infeasible(Box<Infeasibility>),
    /// The current state cannot be kept: the plan would have to start elsewhere, because
    /// the state violates the constraints at t = 0 (it is not capturable as modelled).
    #[error("the current state is not capturable: the closest safe plan starts {error_m:.4} m away from it; binding at t = 0: {}", binding.join("; "))]
    NotCapturable {
        /// Position distance between the state and the plan at t = 0 (m).
        error_m: f64,
        /// Rows active near t = 0; first, for a projected state
        /// ([`PlannerSettings::project_uncapturable_state`]), the DCM rows that needed the
        /// velocity change, each with the DCM shift it took.
        binding: Vec<String>,
        /// The plan that was found.
        plan: Box<Plan>,
    },
    /// The plan violates a constraint beyond tolerance (returned for inspection only).
    #[error("unsafe plan: {} violated by {:.3e} ({} formulation)", report.violation_worst.as_deref().unwrap_or("a constraint"), report.violation_max_dense, report.formulation)]
    Unsafe {
        /// The violation report.
        report: Box<PlanReport>,
        /// The plan.
        plan: Box<Plan>,
    },
    /// The QP solver failed.
    #[error("QP solver: {0}")]
    Qp(QpError),
}

impl From<InputError> for PlanError {
    fn from(e: InputError) -> Self {
        PlanError::Input(e)
    }
}

fn family_index(f: Family) -> usize {
    match f {
        Family::Dcm => 0,
        Family::Cop => 1,
        Family::Vertical => 2,
        Family::Omega => 3,
        Family::Friction => 4,
    }
}

const FAMILIES: [Family; 5] = [
    Family::Dcm,
    Family::Cop,
    Family::Vertical,
    Family::Omega,
    Family::Friction,
];

/// Margins per family (see [`PlannerSettings::margin_length_m`]), indexed like `family_index`.
type Margins = [f64; 5];

fn margins(settings: &PlannerSettings, dense: bool) -> Margins {
    if !dense {
        return [0.0; 5];
    }
    let (m, a) = (settings.margin_length_m, settings.margin_accel_mps2);
    let mut out = [0.0; 5];
    for f in FAMILIES {
        out[family_index(f)] = if f.unit() == "m" { m } else { a };
    }
    out
}

/// Run slots per phase (more than the rows of any phase: at most 8 DCM, 12 CoP hull rows,
/// 4 height, 4 omega and 4 friction rows).
const RUN_SLOTS: usize = 64;

/// Running maximum of one row along consecutive scanned times.
#[derive(Debug, Clone, Copy)]
struct Run {
    best: f64,
    tpl: usize,
    k: usize,
    last_k: usize,
    first_k: usize,
}

/// What a scan measured on the *true* rows.
#[derive(Debug, Clone, Copy, Default)]
struct Stats {
    max: f64,
    /// (phase, template index, time index) of the worst violation.
    worst: Option<(Phase, usize, usize)>,
    by_family: [f64; 5],
}

/// Buffers reused between plans.
#[derive(Debug, Default)]
struct Scratch {
    runs: Vec<Option<Run>>,
    /// Violated rows to add: (phase, template index, time index).
    new_rows: Vec<(Phase, usize, usize)>,
    /// Canonical-frame samples of the last full scan, as the scan's blocks of [`LANES`]
    /// times (one lane per time; lanes past `sample_count` in the last block are unused).
    sample_blocks: Vec<EtaBlock>,
    /// Number of samples in `sample_blocks`.
    sample_count: usize,
    a: Vec<f64>,
    f: Vec<f64>,
    evaluations: usize,
    /// The coefficients of the scan, interleaved (see `kmp::interleave`).
    zi: Vec<[f64; 4]>,
    /// Basis values at one time.
    bv: Vec<f64>,
}

impl Scratch {
    /// Kept sample `k` (see `sample_blocks`).
    #[cfg(test)]
    fn sample(&self, k: usize) -> Eta {
        let e = &self.sample_blocks[k / LANES];
        Eta::from_fn(|c, _| e[c][k % LANES])
    }
}

/// How a scan should look at the rows.
struct ScanMode<'m> {
    /// Every `stride`-th time (the last time is always included).
    stride: usize,
    /// Collect rows violated by more than `tol` after tightening by the margins.
    collect: Option<(&'m Margins, f64)>,
    /// Keep the canonical samples (only meaningful with stride 1).
    keep_samples: bool,
    /// Runs are cut into segments of this many time indices, each contributing its worst row.
    segment: usize,
    /// See [`PlannerSettings::screen`].
    screen: bool,
    /// The table at every `stride`-th time and the last ([`BasisTable::every`]), if there
    /// is one for this stride.
    coarse: Option<&'m BasisTable>,
    /// Only these blocks of [`LANES`] times (ascending; stride 1 only): the local refinement
    /// around the active rows (see [`PlannerSettings::local_refinement`]).
    blocks: Option<&'m [usize]>,
}

/// The scanned time after `k`: every `stride`-th, and always the last.
#[inline]
fn next_time(k: usize, stride: usize, n: usize) -> usize {
    if k + 1 == n {
        n
    } else {
        (k + stride).min(n - 1)
    }
}

/// Time indices `k -+ d * step` for `d = 1..=spread` within the phase of `k` (the neighbours
/// a row is added at around a violation or a warm-started peak).
fn neighbours(
    times: &TimeTable,
    k: usize,
    spread: usize,
    step: usize,
) -> impl Iterator<Item = usize> + '_ {
    let phase = times.phase(k);
    (1..=spread)
        .flat_map(move |d| [k.checked_sub(d * step), Some(k + d * step)])
        .flatten()
        .filter(move |&kk| kk < times.len() && times.phase(kk) == phase)
}

fn emit(run: Run, phase_of: &TimeTable, out: &mut Vec<(Phase, usize, usize)>) {
    out.push((phase_of.phase(run.k), run.tpl, run.k));
}

/// What one scan carries from time to time: the statistics, the open runs (one bit per
/// row and phase) and the thresholds.
struct ScanState<'m> {
    stats: Stats,
    open: [u64; 4],
    thresh: [f64; 5],
    share: f64,
    stride: usize,
    segment: usize,
    collect: Option<(&'m Margins, f64)>,
}

impl ScanState<'_> {
    /// Whether row `i` of phase `pi` needs [`ScanState::look`] at a time with this slack.
    #[inline]
    fn needs_look(&self, pi: usize, i: usize, family: usize, slack: f64) -> bool {
        // NaN slack is looked at too (it is reported as an infinite violation).
        let clear = slack >= self.thresh[family];
        !clear || self.open[pi] & (1u64 << i.min(63)) != 0
    }

    /// Book row `i` of `phase` at time index `k`: statistics on the true row and, in collect
    /// mode, its run of tightened violations. Rows are looked at in time order per row.
    #[allow(clippy::too_many_arguments)]
    fn look(
        &mut self,
        phase: Phase,
        i: usize,
        family: usize,
        k: usize,
        slack: f64,
        runs: &mut [Option<Run>],
        times: &TimeTable,
        out: &mut Vec<(Phase, usize, usize)>,
    ) {
        let pi = phase.index();
        let bit = 1u64 << i.min(63);
        let v = if slack.is_nan() {
            f64::INFINITY
        } else {
            (-slack).max(0.0)
        };
        // Ties go to the earliest time, then the first row: the worst row does not depend
        // on the order in which rows and times are looked at.
        let earlier =
            |w: Option<(Phase, usize, usize)>| w.is_some_and(|(_, wi, wk)| (k, i) < (wk, wi));
        if v > self.stats.max || (v > 0.0 && v == self.stats.max && earlier(self.stats.worst)) {
            self.stats.max = v;
            self.stats.worst = Some((phase, i, k));
        }
        if v > self.stats.by_family[family] {
            self.stats.by_family[family] = v;
        }
        let Some((margins, tol)) = self.collect else {
            return;
        };
        let tight = if slack.is_nan() {
            f64::INFINITY
        } else {
            self.share * margins[family] - slack
        };
        let key = pi * RUN_SLOTS + i.min(RUN_SLOTS - 1);
        if tight > tol {
            match &mut runs[key] {
                Some(run)
                    if run.last_k + self.stride >= k
                        && k / self.segment == run.first_k / self.segment =>
                {
                    run.last_k = k;
                    if tight > run.best {
                        *run = Run {
                            best: tight,
                            tpl: i,
                            k,
                            last_k: k,
                            first_k: run.first_k,
                        };
                    }
                }
                slot => {
                    if let Some(old) = slot.take() {
                        emit(old, times, out);
                    }
                    *slot = Some(Run {
                        best: tight,
                        tpl: i,
                        k,
                        last_k: k,
                        first_k: k,
                    });
                    self.open[pi] |= bit;
                }
            }
        } else if let Some(run) = runs[key].take() {
            self.open[pi] &= !bit;
            emit(run, times, out);
        }
    }
}

/// Evaluate every row at the times of `times`; see [`ScanMode`].
///
/// The hot loop of a plan. Times go in blocks of [`LANES`] with one SIMD lane per time: the
/// block's `eta` is one pass over the basis table ([`BasisTable::block_eta`]), and each row
/// of the phase is one short vector expression and one comparison per block. Rows whose
/// slack is below the collection threshold somewhere in the block (or whose run is open)
/// are then looked at time by time ([`ScanState::look`]); most rows are far from their
/// bounds and never are. Per row the times are looked at in order, so the runs, the rows
/// added and the statistics are those of a time-by-time scan.
///
/// Runs with the CPU's widest vectors ([`simd::dispatch`]); the result does not depend on it.
fn scan(
    table: &BasisTable,
    times: &TimeTable,
    rows: &CompiledRows,
    z: &[f64],
    mode: ScanMode,
    s: &mut Scratch,
) -> Stats {
    simd::dispatch(Scan {
        table,
        times,
        rows,
        z,
        mode,
        s,
    })
}

/// The arguments of [`scan`], for [`simd::dispatch`].
struct Scan<'a, 'm> {
    table: &'a BasisTable,
    times: &'a TimeTable,
    rows: &'a CompiledRows<'a>,
    z: &'a [f64],
    mode: ScanMode<'m>,
    s: &'a mut Scratch,
}

impl simd::Kernel for Scan<'_, '_> {
    type Output = Stats;
    #[inline(always)]
    fn run(self) -> Stats {
        scan_inline(self)
    }
}

/// [`scan`] without choosing the instructions: compiled into the caller.
#[inline(always)]
fn scan_inline(args: Scan) -> Stats {
    let Scan {
        table,
        times,
        rows,
        z,
        mode,
        s,
    } = args;
    let r = table.rank();
    let n = times.len();
    s.new_rows.clear();
    if mode.keep_samples {
        s.sample_blocks.clear();
        s.sample_count = 0;
    }
    s.runs.clear();
    s.runs.resize(4 * RUN_SLOTS, None);
    // Slack below which a row needs a closer look: 0 for the true rows, and in collect mode
    // half the margin (plus the tolerance) for the tightened ones.
    // Hysteresis (coarse scans only): rows enter tightened by the full margin, but only once
    // their slack falls below half of it, so the re-solve's tiny "shoulders" next to an
    // active arc (slack between margin/2 and margin) do not each cost a round. The dense
    // scans accept only the full margin, so a converged plan is the optimum of the problem
    // with every row (`straightforward` checks that).
    let share = if mode.stride > 1 { 0.5 } else { 1.0 };
    let mut thresh = [0.0f64; 5];
    if let Some((margins, tol)) = mode.collect {
        for f in 0..5 {
            thresh[f] = (share * margins[f] - tol).max(0.0);
        }
    }
    let mut st = ScanState {
        stats: Stats::default(),
        open: [0; 4],
        thresh,
        share,
        stride: mode.stride,
        segment: mode.segment,
        collect: mode.collect,
    };
    let stride = mode.stride.max(1);
    let mut e: EtaBlock = [[0.0; LANES]; 9];
    let mut ks = [0usize; LANES];
    if stride > 1 {
        interleave(z, r, &mut s.zi);
        s.bv.resize(3 * r, 0.0);
    }
    let mut k = 0;
    let mut listed = mode.blocks.map(|b| b.iter());
    if let Some(first) = listed.as_mut().and_then(|b| b.next()) {
        k = first * LANES;
    } else if listed.is_some() {
        k = n;
    }
    while k < n {
        // The block: LANES consecutive table times (dense), or the next LANES scanned times
        // (strided), each evaluated alone.
        let m;
        if stride == 1 && k % LANES == 0 {
            table.block_eta(k / LANES, z, &mut e);
            m = LANES.min(n - k);
            for (l, kl) in ks.iter_mut().enumerate().take(m) {
                *kl = k + l;
            }
            k = match listed.as_mut() {
                Some(b) => b.next().map_or(n, |&b| (b * LANES).max(k + m)),
                None => k + m,
            };
        } else if let Some(c) = mode.coarse.filter(|_| k % (LANES * stride) == 0) {
            // The same times from the skill's coarse table, in blocks.
            let b = k / (LANES * stride);
            c.block_eta(b, z, &mut e);
            m = LANES.min(c.len() - b * LANES);
            for (l, kl) in ks.iter_mut().enumerate().take(m) {
                *kl = ((b * LANES + l) * stride).min(n - 1);
            }
            k = next_time(ks[m - 1], stride, n);
        } else {
            // Strided scans without a coarse table: dense ones stay in step with the blocks.
            let mut l = 0;
            while l < LANES && k < n {
                table.values_into(k, &mut s.bv);
                let eta = eta_from_interleaved(&s.bv, &s.zi, r);
                for (c, ec) in e.iter_mut().enumerate() {
                    ec[l] = eta[c];
                }
                ks[l] = k;
                l += 1;
                k = next_time(k, stride, n);
            }
            m = l;
        }
        s.evaluations += m;
        if mode.keep_samples {
            // Kept as the block itself: a copy of the registers, instead of a transposition.
            // Full scans visit the times in order, so lane `l` of block `b` is sample
            // `b * LANES + l`, as `Scratch::sample` reads it.
            debug_assert!(stride == 1 && ks[0] == s.sample_count);
            s.sample_blocks.push(e);
            s.sample_count += m;
        }
        // Lanes of one phase at a time (a block holds at most one phase change per
        // boundary it straddles).
        let mut l0 = 0;
        while l0 < m {
            let phase = times.phase(ks[l0]);
            let mut l1 = l0 + 1;
            while l1 < m && times.phase(ks[l1]) == phase {
                l1 += 1;
            }
            scan_block(rows, times, phase, &ks, l0..l1, &e, mode.screen, &mut st, s);
            l0 = l1;
        }
    }
    if mode.collect.is_some() {
        for run in s.runs.iter().flatten() {
            s.new_rows.push((times.phase(run.k), run.tpl, run.k));
        }
        // Fixed order (time, then template) so identical inputs add identical rows.
        s.new_rows.sort_by(|a, b| a.2.cmp(&b.2).then(a.1.cmp(&b.1)));
    }
    st.stats
}

/// The rows of `phase` at lanes `lanes` of a block (see [`scan`]).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn scan_block(
    rows: &CompiledRows,
    times: &TimeTable,
    phase: Phase,
    ks: &[usize; LANES],
    lanes: std::ops::Range<usize>,
    e: &EtaBlock,
    screen: bool,
    st: &mut ScanState,
    s: &mut Scratch,
) {
    let pi = phase.index();
    let tpls = rows.templates(phase);
    // DCM bounds per time ([lo_x, lo_y, -hi_x, -hi_y]); the other rows' bounds are constants.
    let mut bounds = [[0.0f64; LANES]; 4];
    if rows.has_dcm_rows(phase) {
        for l in lanes.clone() {
            let b = rows.dcm_bounds_at(times, phase, ks[l]);
            for (c, v) in bounds.iter_mut().zip(b) {
                c[l] = v;
            }
        }
    }
    let inside: [bool; LANES] = std::array::from_fn(|l| lanes.contains(&l));
    for (i, tpl) in tpls.iter().enumerate() {
        let slack = block_slack(tpl, e, &bounds);
        let th = st.thresh[tpl.family];
        // Whether some lane of the block's phase has its slack below the threshold (or
        // NaN): a fixed-length OR, which compiles to one vector compare and mask test.
        let mut any_low = false;
        for l in 0..LANES {
            let ok = slack[l] >= th;
            any_low |= inside[l] & !ok;
        }
        if screen && !any_low && st.open[pi] & (1u64 << i.min(63)) == 0 {
            continue;
        }
        look_lanes(tpl, i, phase, ks, lanes.clone(), e, &bounds, st, s, times);
    }
}

/// `slack = g^T eta - c` of a template at the lanes of a block, summed like
/// `Template::value` and `CompiledRows::rhs` (the arms spell out each number of terms, so
/// the block stays in registers).
#[inline(always)]
fn block_slack(tpl: &Template, e: &EtaBlock, bounds: &[[f64; LANES]; 4]) -> [f64; LANES] {
    let (coef, idx, nnz) = tpl.term_arrays();
    let col = |j: usize| &e[usize::from(idx[j]).min(8)];
    let mut slack = [0.0f64; LANES];
    match nnz {
        1 => {
            let c0 = col(0);
            for l in 0..LANES {
                slack[l] = 0.0 + coef[0] * c0[l];
            }
        }
        2 => {
            let (c0, c1) = (col(0), col(1));
            for l in 0..LANES {
                slack[l] = 0.0 + coef[0] * c0[l] + coef[1] * c1[l];
            }
        }
        _ => {
            for j in 0..nnz.min(4) {
                let cj = col(j);
                for l in 0..LANES {
                    slack[l] += coef[j] * cj[l];
                }
            }
        }
    }
    let rhs = match tpl.dcm_bound() {
        None => [tpl.row.c; LANES],
        Some((a, false)) => bounds[a],
        Some((a, true)) => bounds[2 + a],
    };
    for l in 0..LANES {
        slack[l] -= rhs[l];
    }
    slack
}

/// The lanes of a block at which row `i` needs [`ScanState::look`]: the rare path of
/// [`scan_block`], out of line so the screening loop keeps its values in registers. The
/// slack is computed again, with the same operations, so it has the same bits.
#[allow(clippy::too_many_arguments)]
#[inline(never)]
fn look_lanes(
    tpl: &Template,
    i: usize,
    phase: Phase,
    ks: &[usize; LANES],
    lanes: std::ops::Range<usize>,
    e: &EtaBlock,
    bounds: &[[f64; LANES]; 4],
    st: &mut ScanState,
    s: &mut Scratch,
    times: &TimeTable,
) {
    let pi = phase.index();
    let slack = block_slack(tpl, e, bounds);
    for l in lanes {
        if st.needs_look(pi, i, tpl.family, slack[l]) {
            st.look(
                phase,
                i,
                tpl.family,
                ks[l],
                slack[l],
                &mut s.runs,
                times,
                &mut s.new_rows,
            );
        }
    }
}

/// The plan's samples in the world frame and what the report measures on them.
struct World {
    samples: Vec<Eta>,
    /// Largest distance of the implied CoP outside the support polygon (m).
    cop_out: f64,
    /// Largest and summed |DCM - d^{i+1}| per axis over the second step, and the count.
    dcm_max: [f64; 2],
    dcm_sum: [f64; 2],
    dcm_n: usize,
}

/// The evaluation at 1 kHz ([`to_world`]'s arguments, for [`simd::dispatch`]).
struct ToWorld<'a> {
    /// The kept samples ([`Scratch`]'s `sample_blocks`) and their number.
    blocks: &'a [EtaBlock],
    count: usize,
    times: &'a [f64],
    phases: &'a TimeTable,
    frame: &'a Frame,
    /// The world-frame rows (support polygons and heights).
    cons: &'a Constraints,
    /// `d^{i+1}`, the DCM's target over the second step.
    next: &'a nalgebra::Vector3<f64>,
    step_time: f64,
}

impl simd::Kernel for ToWorld<'_> {
    type Output = World;
    #[inline(always)]
    fn run(self) -> World {
        to_world(self)
    }
}

/// The evaluation at 1 kHz: the kept canonical samples to the world frame, with the CoP
/// (eq. 8's omega) against the support polygon and the DCM against the next foothold.
///
/// The samples come as the dense scan's blocks, one lane per time, so the frame change,
/// the square roots and the divisions of a block are vector operations (with the widest
/// instructions, through [`simd::dispatch`]); the polygon is checked per run of lanes of
/// one phase, and the exact distance is computed only for a CoP outside some edge.
#[inline(always)]
fn to_world(args: ToWorld) -> World {
    let ToWorld {
        blocks,
        count,
        times,
        phases,
        frame,
        cons,
        next,
        step_time,
    } = args;
    let n = count
        .min(blocks.len() * LANES)
        .min(times.len())
        .min(phases.len());
    let mut out = World {
        samples: Vec::with_capacity(n),
        cop_out: 0.0,
        dcm_max: [0.0; 2],
        dcm_sum: [0.0; 2],
        dcm_n: 0,
    };
    let nan_inf = |v: f64| if v.is_nan() { f64::INFINITY } else { v };
    for (b, blk) in blocks.iter().enumerate().take(n.div_ceil(LANES)) {
        let k0 = b * LANES;
        let m = LANES.min(n - k0);
        let mut e = *blk;
        frame.block_to_world(&mut e);
        let mut h = [0.0f64; LANES];
        for (l, hl) in h.iter_mut().enumerate().take(m) {
            *hl = cons.support_height(times[k0 + l]);
        }
        // `1 / omega^2` (eq. 8) and `1 / omega`: one division and one root per time, one
        // lane per time. A state that is not viable (`1 / omega^2 < 0` or NaN) gives a
        // NaN CoP and DCM.
        let mut inv_w = [0.0f64; LANES];
        let mut cop = [[0.0f64; LANES]; 2];
        for l in 0..LANES {
            let q = (e[2][l] - h[l]) / (cons.gravity + e[8][l]);
            let q = if q >= 0.0 { q } else { f64::NAN };
            inv_w[l] = q.sqrt();
            cop[0][l] = e[0][l] - e[6][l] * q;
            cop[1][l] = e[1][l] - e[7][l] * q;
        }
        // Lanes of one phase at a time: the polygon's largest signed distance past an edge
        // (`Polygon::max_violation`), and the exact distance only for a CoP outside.
        let mut l0 = 0;
        while l0 < m {
            let phase = phases.phase(k0 + l0);
            let mut l1 = l0 + 1;
            while l1 < m && phases.phase(k0 + l1) == phase {
                l1 += 1;
            }
            let poly = &cons.polygons[phase.index()];
            let mut worst = [f64::NEG_INFINITY; LANES];
            for (nrm, off) in poly.normals.iter().zip(&poly.offsets) {
                for l in 0..LANES {
                    let v = nrm.x * cop[0][l] + nrm.y * cop[1][l] - off;
                    worst[l] = if v > worst[l] { v } else { worst[l] };
                }
            }
            for l in l0..l1 {
                let c = Vector2::new(cop[0][l], cop[1][l]);
                let d = if c.x.is_nan() || c.y.is_nan() {
                    f64::INFINITY
                } else if worst[l] > 0.0 {
                    nan_inf(poly.distance_outside(c))
                } else {
                    0.0
                };
                out.cop_out = out.cop_out.max(d);
            }
            l0 = l1;
        }
        for l in 0..m {
            if times[k0 + l] >= step_time - 1e-9 {
                let xi = [e[0][l] + e[3][l] * inv_w[l], e[1][l] + e[4][l] * inv_w[l]];
                for a in 0..2 {
                    let err = nan_inf((xi[a] - next[a]).abs());
                    out.dcm_max[a] = out.dcm_max[a].max(err);
                    out.dcm_sum[a] += err;
                }
                out.dcm_n += 1;
            }
        }
        out.samples
            .extend((0..m).map(|l| Eta::from_fn(|c, _| e[c][l])));
    }
    out
}

fn ms_since(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

/// The canonical-frame problem of one request (checked inputs, desired points, rows).
pub(crate) struct Prepared {
    pub(crate) world: Footholds,
    pub(crate) frame: Frame,
    pub(crate) desired_c: [DesiredPoint; 4],
    pub(crate) desired_mu: [Eta; 4],
    pub(crate) spec: ConstraintSpec,
    pub(crate) cons: Constraints,
    /// The DCM shift (m) and rows of a projected initial state
    /// ([`PlannerSettings::project_uncapturable_state`]).
    pub(crate) projected: Option<(f64, Vec<String>)>,
}

/// Check a request and set up its canonical-frame problem (Section VI desired points and the
/// constraints of Sections IV-V on the canonical footholds).
pub(crate) fn prepare(
    skill: &Skill,
    request: &PlanRequest,
    project_state: bool,
) -> Result<Prepared, PlanError> {
    let robot = &skill.robot;
    let world = request.footholds;
    diagnose::check_reach(robot, &world).map_err(PlanError::Infeasible)?;
    let heights = request.checked_heights(robot)?;
    let frame = Frame::of(&world);
    let canon_f = frame.footholds_to_canonical(&world);
    let mut canon_state = request.initial_state.map(|s| frame.to_canonical(&s));
    let spec = skill.formulation.constraints.clone();
    let cons = Constraints::new(robot, &canon_f, spec.clone());
    let mut projected = None;
    if let Some(state) = &mut canon_state {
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
    let desired_c = desired_points_with_heights(robot, &canon_f, heights, canon_state.as_ref());
    let desired_mu = desired_c.map(|d| d.eta);
    Ok(Prepared {
        world,
        frame,
        desired_c,
        desired_mu,
        spec,
        cons,
        projected,
    })
}

/// A reusable planner for one skill: it keeps its buffers and the previous plan's active
/// rows, with which it warm-starts the next plan (consecutive plans of a walk, or replans
/// after a push, have nearly the same active set).
pub struct Planner<'s> {
    skill: &'s Skill,
    settings: PlannerSettings,
    solver: ActiveSetSolver<'s>,
    scratch: Scratch,
    /// Active rows of the previous plan: (row key, time index in the constraint table).
    warm: Vec<(u16, usize)>,
    /// Warm-start from the previous plan's active rows (default true).
    pub warm_start: bool,
}

impl std::fmt::Debug for Planner<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Planner")
            .field("warm_rows", &self.warm.len())
            .finish_non_exhaustive()
    }
}

impl Skill {
    /// Plan with default settings.
    pub fn plan(&self, request: &PlanRequest) -> Result<Plan, PlanError> {
        Planner::new(self, PlannerSettings::default()).plan(request)
    }

    /// Plan two steps on `request.footholds` (Sections IV-VI), verify on the dense grid and
    /// report.
    pub fn plan_with(
        &self,
        request: &PlanRequest,
        settings: &PlannerSettings,
    ) -> Result<Plan, PlanError> {
        Planner::new(self, settings.clone()).plan(request)
    }

    /// A reusable, warm-starting planner.
    pub fn planner(&self, settings: PlannerSettings) -> Planner<'_> {
        Planner::new(self, settings)
    }
}

impl<'s> Planner<'s> {
    /// A planner for `skill`.
    pub fn new(skill: &'s Skill, settings: PlannerSettings) -> Self {
        let solver = ActiveSetSolver::new(&skill.qp, &skill.f_reference, settings.qp.clone());
        Planner {
            skill,
            settings,
            solver,
            scratch: Scratch::default(),
            warm: Vec::new(),
            warm_start: true,
        }
    }

    /// Forget the previous plan (the next plan starts cold).
    pub fn forget(&mut self) {
        self.warm.clear();
    }

    /// The settings.
    pub fn settings(&self) -> &PlannerSettings {
        &self.settings
    }

    /// Plan two steps on `request.footholds` (Sections IV-VI), verify on the dense grid and
    /// report.
    pub fn plan(&mut self, request: &PlanRequest) -> Result<Plan, PlanError> {
        let start = Instant::now();
        let skill = self.skill;
        let settings = &self.settings;
        let robot = &skill.robot;
        let mut stages = StageTiming::default();

        // Assembly: request checks, desired points, linear term, compiled rows.
        let Prepared {
            world,
            frame,
            desired_c,
            desired_mu,
            spec,
            cons,
            projected,
        } = prepare(skill, request, settings.project_uncapturable_state)?;
        let compiled = CompiledRows::new(&cons);
        let s = &mut self.scratch;
        skill.linear_term(&desired_mu, &mut s.f);
        self.solver.reset(&s.f);
        let dense_mode = skill.formulation.constraint_times == ConstraintTimes::Dense;
        let (table, times) = if dense_mode {
            (&skill.dense, &skill.dense_times)
        } else {
            (&skill.grid, &skill.grid_times)
        };
        let margin = margins(settings, dense_mode);
        s.evaluations = 0;
        let r = skill.basis.rank();
        s.a.resize(6 * r, 0.0);
        let mut labels: Vec<Label> = Vec::new();
        let mut keys: Vec<(u16, usize)> = Vec::new();
        let add = |solver: &mut ActiveSetSolver,
                   a: &mut Vec<f64>,
                   labels: &mut Vec<Label>,
                   keys: &mut Vec<(u16, usize)>,
                   phase: Phase,
                   i: usize,
                   k: usize| {
            let tpl = &compiled.templates(phase)[i];
            // A row added already (a warm row next to another, or neighbours that overlap)
            // would only be a redundant copy for GI to recognise.
            if let Some(existing) = keys.iter().position(|&e| e == (tpl.row.key, k)) {
                return existing;
            }
            let mut row = compiled.row_at(tpl, times, k);
            row.c += margin[family_index(row.label.family)];
            // `a` holds the row, then (for a table without its values by time) the basis
            // values it is made of.
            let (a, bv) = a.split_at_mut(3 * r);
            let values = match table.values_at(k) {
                Some(v) => v,
                None => {
                    table.values_into(k, bv);
                    &*bv
                }
            };
            row_from_basis(&row.g, values, r, a);
            labels.push(row.label);
            keys.push((row.key, k));
            solver.add_row(a, row.c)
        };
        if self.warm_start && !self.warm.is_empty() {
            let mut idx = Vec::with_capacity(self.warm.len());
            for &(key, k) in &self.warm {
                if k >= times.len() {
                    continue;
                }
                let phase = times.phase(k);
                if let Some(i) = compiled
                    .templates(phase)
                    .iter()
                    .position(|t| t.row.key == key)
                {
                    idx.push(add(
                        &mut self.solver,
                        &mut s.a,
                        &mut labels,
                        &mut keys,
                        phase,
                        i,
                        k,
                    ));
                    // The previous peak moves by a few ms: its neighbours become candidates
                    // (not warm-activated; GI takes them only if they are violated).
                    for kk in neighbours(times, k, settings.warm_neighbours, 1) {
                        add(
                            &mut self.solver,
                            &mut s.a,
                            &mut labels,
                            &mut keys,
                            phase,
                            i,
                            kk,
                        );
                    }
                }
            }
            // A failed warm start only costs time: the cold path below is still exact.
            let _ = self.solver.warm_start(&idx);
        }
        stages.assembly = ms_since(start);

        // LC-KMP with lazy rows, coarse to fine.
        let mut rounds = 0;
        let mut converged = false;
        let mut stride = if dense_mode {
            settings.coarse_stride.max(1)
        } else {
            1
        };
        let mut stats = Stats::default();
        let (mut coarse_scans, mut local_scans, mut dense_scans) = (0, 0, 0);
        // Local refinement: after the coarse scans, the 1 ms times around the active rows.
        let mut local = false;
        let mut local_blocks: Vec<usize> = Vec::new();
        // Whether rows were added since the last solve: a scan that adds none leaves the
        // solution as it is, so the next, finer scan needs no solve before it.
        let mut unsolved = true;
        while rounds < settings.max_rounds {
            rounds += 1;
            let t_qp = Instant::now();
            // The coarse scans' points only guide the search for rows: no drift-free
            // refinement for them. Every 1 ms scan sees a refined point (see below).
            let solved = if !unsolved {
                Ok(())
            } else if stride > 1 {
                self.solver.solve_unrefined().map(|_| ())
            } else {
                self.solver.solve().map(|_| ())
            };
            stages.qp += ms_since(t_qp);
            if let Err(e) = solved {
                self.warm.clear();
                return Err(match e {
                    QpError::Infeasible {
                        violated_row,
                        certificate,
                    } => PlanError::Infeasible(Box::new(diagnose::from_certificate(
                        labels.get(violated_row),
                        certificate
                            .iter()
                            .filter(|(i, _)| *i != violated_row)
                            .map(|&(i, w)| (labels.get(i).map(|l| l.to_string()), i, w))
                            .collect(),
                    ))),
                    other => PlanError::Qp(other),
                });
            }
            let t_gen = Instant::now();
            if local {
                local_blocks.clear();
                let w = settings.coarse_stride;
                for &i in self.solver.active_rows() {
                    if let Some(&(_, k)) = keys.get(i) {
                        let hi = (k + w).min(times.len().saturating_sub(1));
                        local_blocks.extend((k.saturating_sub(w) / LANES)..=(hi / LANES));
                    }
                }
                local_blocks.sort_unstable();
                local_blocks.dedup();
            }
            let mode = ScanMode {
                stride,
                collect: Some((&margin, settings.constraint_tol)),
                keep_samples: stride == 1 && dense_mode && !local,
                segment: settings.segment_steps.max(1),
                screen: settings.screen,
                blocks: local.then_some(&local_blocks[..]),
                coarse: (dense_mode && stride == COARSE_STRIDE).then_some(&skill.coarse),
            };
            if stride > 1 {
                coarse_scans += 1;
            } else if local {
                local_scans += 1;
            } else {
                dense_scans += 1;
            }
            stats = scan(table, times, &compiled, self.solver.x(), mode, s);
            let new_rows = std::mem::take(&mut s.new_rows);
            // A row that touches its bound at an isolated peak moves its peak by a few
            // milliseconds at every re-solve; adding the neighbours too saves those rounds.
            // In coarse scans the true peak lies within a stride of the coarse time, so the
            // neighbours are taken on the 1 ms grid, `fill` apart.
            let (spread, step) = if stride > 1 {
                (
                    settings.neighbours_coarse,
                    settings.coarse_fill.clamp(1, stride),
                )
            } else {
                (settings.neighbours_dense, 1)
            };
            for &(phase, i, k) in &new_rows {
                add(
                    &mut self.solver,
                    &mut s.a,
                    &mut labels,
                    &mut keys,
                    phase,
                    i,
                    k,
                );
                for kk in neighbours(times, k, spread, step) {
                    add(
                        &mut self.solver,
                        &mut s.a,
                        &mut labels,
                        &mut keys,
                        phase,
                        i,
                        kk,
                    );
                }
            }
            s.new_rows = new_rows;
            stages.generation += ms_since(t_gen);
            unsolved = !s.new_rows.is_empty();
            if !s.new_rows.is_empty() {
                continue;
            }
            if stride > 1 {
                stride = 1;
                local = settings.local_refinement;
                // The coarse stage's last solve was unrefined: a solve with no row to add is
                // the refinement alone.
                unsolved = true;
                continue;
            }
            if local {
                local = false;
                continue;
            }
            converged = true;
            break;
        }
        let z = self.solver.x().to_vec();
        self.warm = self
            .solver
            .active_rows()
            .iter()
            .filter_map(|&i| keys.get(i).copied())
            .collect();
        let active: Vec<String> = self
            .solver
            .active_rows()
            .iter()
            .filter_map(|&i| labels.get(i))
            .map(|l| l.to_string())
            .collect();
        let qp_stats = QpStats {
            variables: skill.basis.dim(),
            rows: self.solver.num_rows(),
            active: self.solver.active_rows().len(),
            rounds,
            coarse_scans,
            local_scans,
            dense_scans,
            evaluations: 0,
            iterations: self.solver.iterations(),
        };
        // Named only if the request's state turns out not to be capturable (below).
        let binding_at_start: Vec<Label> = self
            .solver
            .active_rows()
            .iter()
            .filter_map(|&i| labels.get(i))
            .filter(|l| l.t <= 0.05)
            .copied()
            .collect();

        // Verification: every true row on the dense grid (in dense mode the last, converged
        // scan already was that check, with the samples kept) and at the reference times.
        let t_ver = Instant::now();
        let full = ScanMode {
            stride: 1,
            collect: None,
            keep_samples: true,
            segment: usize::MAX,
            screen: settings.screen,
            blocks: None,
            coarse: None,
        };
        let dense = if dense_mode && converged && s.sample_count == skill.dense.len() {
            stats
        } else {
            scan(&skill.dense, &skill.dense_times, &compiled, &z, full, s)
        };
        let grid_mode = ScanMode {
            stride: 1,
            collect: None,
            keep_samples: false,
            segment: usize::MAX,
            screen: settings.screen,
            blocks: None,
            coarse: None,
        };
        let grid = scan(&skill.grid, &skill.grid_times, &compiled, &z, grid_mode, s);
        let label_of = |w: Option<(Phase, usize, usize)>, times: &TimeTable| {
            w.map(|(p, i, k)| compiled.row_at(&compiled.templates(p)[i], times, k).label)
        };
        let dense_worst = label_of(dense.worst, &skill.dense_times);
        stages.verification = ms_since(t_ver);
        let mut qp_stats = qp_stats;
        qp_stats.evaluations = s.evaluations;

        // Evaluation at 1 kHz in the world frame, and the report.
        let t_eval = Instant::now();
        let world_cons = Constraints::new(robot, &world, spec);
        let times_dense = skill.dense.times().to_vec();
        let World {
            samples,
            cop_out,
            dcm_max,
            dcm_sum,
            dcm_n,
        } = simd::dispatch(ToWorld {
            blocks: &s.sample_blocks,
            count: s.sample_count,
            times: &times_dense,
            phases: &skill.dense_times,
            frame: &frame,
            cons: &world_cons,
            next: &world.next,
            step_time: robot.step_time_s,
        });
        let desired_w = desired_c.map(|d| DesiredPoint {
            t: d.t,
            eta: frame.to_world(&d.eta),
        });
        let mut errors = [[0.0; 3]; 4];
        for (k, bv) in skill.desired_basis.iter().enumerate() {
            let ew = frame.to_world(&eta_from_basis(bv, &z, r));
            for a in 0..3 {
                errors[k][a] = ew[a] - desired_w[k].eta[a];
            }
        }
        let err_max = errors.iter().flatten().fold(0.0f64, |m, e| m.max(e.abs()));
        let last = samples.last().copied().unwrap_or_else(Eta::zeros);
        let final_velocity = [last[3], last[4], last[5]];
        let mut warnings = Vec::new();
        if !converged {
            warnings.push(format!(
                "row generation stopped after {rounds} rounds without converging"
            ));
        }
        if err_max > 3e-3 {
            warnings.push(format!(
                "a desired point is missed by {err_max:.4} m (> 3 mm)"
            ));
        }
        let speed = final_velocity.iter().map(|v| v * v).sum::<f64>().sqrt();
        if speed > 1e-3 {
            warnings.push(format!(
                "the plan does not end at rest: |dc(2T)| = {speed:.4} m/s"
            ));
        }
        if cop_out > 5e-3 {
            warnings.push(format!(
                "the implied CoP leaves the support region by {cop_out:.4} m"
            ));
        }
        let verified =
            converged && dense.max <= settings.verify_tol && z.iter().all(|v| v.is_finite());
        let by_family = FAMILIES
            .iter()
            .filter(|f| match f {
                Family::Dcm => cons.spec.dcm,
                Family::Cop => cons.spec.cop,
                Family::Vertical => cons.spec.vertical,
                Family::Omega => cons.spec.omega,
                Family::Friction => cons.spec.friction,
            })
            .map(|f| (f.name().to_string(), dense.by_family[family_index(*f)]))
            .collect();
        stages.evaluation = ms_since(t_eval);
        let report = PlanReport {
            formulation: skill.formulation.name.clone(),
            verified,
            desired_point_error_max_m: err_max,
            desired_point_errors_m: errors,
            violation_max_grid: grid.max,
            violation_max_dense: dense.max,
            violation_worst: dense_worst
                .filter(|_| dense.max > 0.0)
                .map(|l| l.to_string()),
            violation_by_family: by_family,
            dcm_error_second_step_m: DcmErrors {
                max: dcm_max,
                mean: [
                    dcm_sum[0] / dcm_n.max(1) as f64,
                    dcm_sum[1] / dcm_n.max(1) as f64,
                ],
            },
            final_velocity_mps: final_velocity,
            cop_outside_support_max_m: cop_out,
            active_constraints: active,
            qp: qp_stats,
            timing_ms: Timing {
                learn: skill.learn_ms,
                plan: ms_since(start),
                stages,
            },
            warnings,
        };
        drop(compiled);
        let plan = Plan {
            basis: Arc::clone(&skill.basis),
            z,
            frame,
            canonical: cons,
            footholds: world,
            constraints: world_cons,
            desired: desired_w,
            times: times_dense,
            samples,
            report,
        };
        if let Some(state) = request.initial_state {
            let e0 = plan.samples[0];
            let d = ((e0[0] - state[0]).powi(2)
                + (e0[1] - state[1]).powi(2)
                + (e0[2] - state[2]).powi(2))
            .sqrt();
            if d > settings.initial_state_tol_m || (projected.is_some() && plan.report.verified) {
                let mut binding: Vec<String> =
                    binding_at_start.iter().map(|l| l.to_string()).collect();
                if let Some((shift, rows)) = projected {
                    let moved = rows.into_iter().map(|r| {
                        format!("{r} (the state's velocity changed to move its DCM by up to {shift:.4} m)")
                    });
                    binding.splice(0..0, moved);
                }
                return Err(PlanError::NotCapturable {
                    error_m: d,
                    binding,
                    plan: Box::new(plan),
                });
            }
        }
        if !plan.report.verified {
            return Err(PlanError::Unsafe {
                report: Box::new(plan.report.clone()),
                plan: Box::new(plan),
            });
        }
        Ok(plan)
    }
}

impl fmt::Display for PlanReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "formulation            {}", self.formulation)?;
        writeln!(f, "verified               {}", self.verified)?;
        writeln!(
            f,
            "desired-point error    {:.3e} m (max over 4 points x 3 axes)",
            self.desired_point_error_max_m
        )?;
        writeln!(f, "violation (grid t_n)   {:.3e}", self.violation_max_grid)?;
        writeln!(
            f,
            "violation (1 ms grid)  {:.3e}{}",
            self.violation_max_dense,
            self.violation_worst
                .as_ref()
                .map(|w| format!("  worst: {w}"))
                .unwrap_or_default()
        )?;
        writeln!(
            f,
            "DCM error, 2nd step    max x {:.4} y {:.4} m, mean x {:.4} y {:.4} m",
            self.dcm_error_second_step_m.max[0],
            self.dcm_error_second_step_m.max[1],
            self.dcm_error_second_step_m.mean[0],
            self.dcm_error_second_step_m.mean[1]
        )?;
        writeln!(
            f,
            "final velocity         [{:.2e}, {:.2e}, {:.2e}] m/s",
            self.final_velocity_mps[0], self.final_velocity_mps[1], self.final_velocity_mps[2]
        )?;
        writeln!(
            f,
            "CoP outside support    {:.3e} m",
            self.cop_outside_support_max_m
        )?;
        writeln!(
            f,
            "QP                     {} variables, {} rows ({} active), {} rounds, {} iterations",
            self.qp.variables, self.qp.rows, self.qp.active, self.qp.rounds, self.qp.iterations
        )?;
        writeln!(
            f,
            "time                   learn {:.1} ms, plan {:.2} ms",
            self.timing_ms.learn, self.timing_ms.plan
        )?;
        for w in &self.warnings {
            writeln!(f, "warning: {w}")?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learn::skill::Skill;
    use crate::model::footholds::Task;
    use crate::util::rng::Rng;

    /// The default skill, the rows of `task` and the skill's plan of it.
    fn task_problem(task: Task) -> (Skill, Constraints, Plan) {
        let skill = crate::learn::skill::test_skill();
        let robot = &skill.robot;
        let footholds = task.footholds(robot);
        let cons = Constraints::new(robot, &footholds, skill.formulation.constraints.clone());
        let plan = skill.plan(&PlanRequest::new(footholds)).expect("plan");
        (skill, cons, plan)
    }

    fn mode(stride: usize, collect: Option<(&Margins, f64)>, keep: bool) -> ScanMode<'_> {
        ScanMode {
            stride,
            collect,
            keep_samples: keep,
            segment: usize::MAX,
            screen: true,
            blocks: None,
            coarse: None,
        }
    }

    /// The block scan against the definitions, time by time: on coefficients that violate
    /// many rows, the worst violation, its row and time, and the worst per family are
    /// those of `Constraints::rows` evaluated at `eta_from_basis` on every 1 ms time; the
    /// samples are `eta_from_basis` bit for bit; and the wide-vector path gives the same
    /// bits as the baseline one.
    #[test]
    fn the_block_scan_matches_the_rows_time_by_time() {
        let (skill, cons, plan) = task_problem(Task::Task2);
        let compiled = CompiledRows::new(&cons);
        let r = skill.basis.rank();
        let mut rng = Rng::new(11);
        let times = skill.dense.times();
        for trial in 0..6 {
            let z: Vec<f64> = plan
                .coefficients()
                .iter()
                .map(|v| v + 0.02 * trial as f64 * rng.uniform_in(-1.0, 1.0))
                .collect();
            let mut s = Scratch::default();
            let stats = scan(
                &skill.dense,
                &skill.dense_times,
                &compiled,
                &z,
                mode(1, None, true),
                &mut s,
            );
            // Reference, time by time.
            let (mut max, mut worst, mut fam) = (0.0f64, None, [0.0f64; 5]);
            for (k, &t) in times.iter().enumerate() {
                let eta = eta_from_basis(&skill.dense.values(k), &z, r);
                assert_eq!(eta.as_slice(), s.sample(k).as_slice(), "sample at t = {t}");
                for (i, row) in cons.rows(t).iter().enumerate() {
                    let v = (-row.slack(&eta)).max(0.0);
                    if v > max {
                        max = v;
                        worst = Some((i, k));
                    }
                    let f = family_index(row.label.family);
                    fam[f] = fam[f].max(v);
                }
            }
            let rel = |a: f64, b: f64| (a - b).abs() <= 1e-12 * (1.0 + a.abs());
            assert!(rel(stats.max, max), "trial {trial}: {} vs {max}", stats.max);
            for f in 0..5 {
                assert!(rel(stats.by_family[f], fam[f]), "trial {trial} family {f}");
            }
            if trial > 0 {
                assert!(max > 1e-3, "trial {trial} violates too little to test");
                assert_eq!(stats.worst.map(|(_, i, k)| (i, k)), worst, "trial {trial}");
            }
            // The baseline instructions give the same bits.
            let mut s2 = Scratch::default();
            let base = simd::baseline(Scan {
                table: &skill.dense,
                times: &skill.dense_times,
                rows: &compiled,
                z: &z,
                mode: mode(1, None, true),
                s: &mut s2,
            });
            assert_eq!(base.max.to_bits(), stats.max.to_bits());
            assert_eq!(base.worst, stats.worst);
            assert_eq!(s.sample_count, times.len());
            assert_eq!(s2.sample_count, times.len());
            for k in 0..times.len() {
                assert_eq!(s.sample(k), s2.sample(k));
            }
        }
    }

    /// Coarse scans from the skill's coarse table visit the same times and collect the
    /// same rows as coarse scans that evaluate each time alone; local scans of every block
    /// and scans without the block check equal a full scan.
    #[test]
    fn coarse_and_local_scans_match_their_plain_versions() {
        let (skill, cons, plan) = task_problem(Task::Task1);
        let compiled = CompiledRows::new(&cons);
        let margin = margins(&PlannerSettings::default(), true);
        let mut rng = Rng::new(3);
        let z: Vec<f64> = plan
            .coefficients()
            .iter()
            .map(|v| v + 0.05 * rng.uniform_in(-1.0, 1.0))
            .collect();
        let run = |m: ScanMode| {
            let mut s = Scratch::default();
            let st = scan(&skill.dense, &skill.dense_times, &compiled, &z, m, &mut s);
            (st.max.to_bits(), st.worst, s.evaluations, s.new_rows)
        };
        let collect = Some((&margin, 1e-9));
        let plain = run(mode(COARSE_STRIDE, collect, false));
        let tabled = run(ScanMode {
            coarse: Some(&skill.coarse),
            ..mode(COARSE_STRIDE, collect, false)
        });
        assert!(!plain.3.is_empty(), "the perturbed plan violates rows");
        assert_eq!(plain, tabled);
        let all: Vec<usize> = (0..skill.dense.blocks()).collect();
        let full = run(mode(1, collect, false));
        let local = run(ScanMode {
            blocks: Some(&all),
            ..mode(1, collect, false)
        });
        assert_eq!(full, local);
        // Looking at every row at every time gives the same rows as the block check.
        let unscreened = run(ScanMode {
            screen: false,
            ..mode(1, collect, false)
        });
        assert_eq!(full, unscreened);
    }
}

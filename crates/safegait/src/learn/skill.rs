//! A learned walking skill: everything that depends on the demonstrations and the robot but
//! not on the footholds, computed once and reused by every plan (docs/method.md
//! sections 5 and 8.1).
//!
//! Pipeline (Section V-B): demonstrations (scaled to the robot by Remark 3 and brought to
//! right support) -> GMM on `(t, eta)` (eq. 29) -> GMR reference `{t_n, mu_n, Sigma_n}` ->
//! kernel basis of the reference times -> the KMP Hessian `H` with the desired-point weights
//! at their fixed times -> one Cholesky factor of `H`, and the basis tabulated on the
//! reference grid and on the dense 1 ms verification grid. A plan only adds the desired
//! points' linear term and the constraint rows.

use std::sync::Arc;
use std::time::Instant;

use nalgebra::DMatrix;
use serde::Serialize;

use crate::constraints::compiled::TimeTable;
use crate::constraints::desired_times;
use crate::constraints::{ConstraintSpec, Constraints};
use crate::demos::DemoSet;
use crate::learn::LearnError;
use crate::learn::gmm::{Gmm, GmmConfig};
use crate::learn::gmr::Gmr;
use crate::learn::kernel::GaussianKernel;
use crate::learn::kmp::{
    BasisTable, KernelBasis, KmpConfig, accumulate_hessian, accumulate_linear,
};
use crate::learn::reference::Reference;
use crate::model::InputError;
use crate::model::footholds::Task;
use crate::model::robot::{Robot, Side};
use crate::model::state::{Eta, Mat9};
use crate::qp::DenseQp;

/// How desired points enter the reference (Section VI-C).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ViaMode {
    /// Concatenate with the GMR reference, `D~ = D_bar u D_r` (the paper).
    Append,
    /// Replace the GMR point nearest in time (the original KMP's via-point insertion).
    Replace,
}

/// Where the constraint rows are imposed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ConstraintTimes {
    /// At the reference times `t_n` only (eq. 31 as written).
    Reference,
    /// At every time of the dense 1 ms grid; rows are generated lazily, the violated ones
    /// only, until the whole grid holds (docs/method.md section 7, lever L4, made exact).
    Dense,
}

/// The choices that make up a formulation of LC-KMP.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Formulation {
    /// Name shown in reports (`paper`, `safegait`, or a custom name).
    pub name: String,
    /// Which rows and how.
    pub constraints: ConstraintSpec,
    /// Variance of the desired points, `Sigma_bar = v I` (the paper gives no value).
    pub desired_variance: f64,
    /// Append or replace.
    pub via_mode: ViaMode,
    /// Where rows are imposed.
    pub constraint_times: ConstraintTimes,
    /// End at rest exactly: every basis function has zero velocity and acceleration at
    /// `2T` ([`KernelBasis::restricted`]), so every plan has `dc(2T) = ddc(2T) = 0`.
    ///
    /// Not in the paper, where rest at `2T` is only the velocity and acceleration part of
    /// the last desired point (eqs. 36, 41). Near the longest and most diagonal steps that
    /// point cannot be met in full (the CoM cannot come to rest exactly over `d^{i+1}` with
    /// the CoP inside the next sole), and the near-hard desired point then gave way in
    /// velocity as well as in position: 1 % of random requests inside the limits ended at
    /// 1.0-1.9 mm/s. With rest built into the basis only the position gives way, and the
    /// plan stops where the dynamics allow, inside the support (docs/method.md section 7, lever L3). It
    /// also removes 2 of the `r` coefficients per axis, so the QP is smaller.
    pub terminal_rest: bool,
}

impl Formulation {
    /// Sections IV-VI as written: paper rows at the reference times, desired points with
    /// covariance 1e-6 I appended (docs/method.md section 12 measures its shortfalls).
    pub fn paper() -> Self {
        Formulation {
            name: "paper".into(),
            constraints: ConstraintSpec::paper(),
            desired_variance: 1e-6,
            via_mode: ViaMode::Append,
            constraint_times: ConstraintTimes::Reference,
            terminal_rest: false,
        }
    }

    /// The project's default (docs/method.md section 7): time-to-touchdown one-step region,
    /// CoP rows for both omega extremes, near-hard desired points (1e-10) replacing the GMR
    /// point at their time, and rows enforced on the whole 1 ms grid.
    pub fn safegait() -> Self {
        Formulation {
            name: "safegait".into(),
            constraints: ConstraintSpec::safegait(),
            desired_variance: 1e-10,
            via_mode: ViaMode::Replace,
            constraint_times: ConstraintTimes::Dense,
            terminal_rest: true,
        }
    }

    /// By name: `paper` or `safegait`.
    pub fn by_name(name: &str) -> Option<Self> {
        match name {
            "paper" => Some(Self::paper()),
            "safegait" => Some(Self::safegait()),
            _ => None,
        }
    }
}

/// Learning hyper-parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct LearnConfig {
    /// GMM (eq. 29).
    pub gmm: GmmConfig,
    /// KMP (h, lambda, basis rank tolerance).
    pub kmp: KmpConfig,
    /// Spacing of the reference grid `t_n` (s); docs/method.md section 2: 0.025.
    pub reference_dt_s: f64,
    /// Spacing of the dense verification grid (s): 0.001.
    pub dense_dt_s: f64,
}

impl Default for LearnConfig {
    fn default() -> Self {
        LearnConfig {
            gmm: GmmConfig::default(),
            kmp: KmpConfig::default(),
            reference_dt_s: 0.025,
            dense_dt_s: 0.001,
        }
    }
}

/// The stride (in 1 ms steps) of the planner's coarse scans by default: each skill keeps
/// its dense basis table at these times too, so coarse scans run in blocks like the dense
/// ones (the planner's `SearchSettings::coarse_stride`).
pub const COARSE_STRIDE: usize = 5;

/// Evenly spaced times covering `[0, end]` with spacing close to `dt` (both ends included).
pub fn time_grid(end: f64, dt: f64) -> Vec<f64> {
    let n = (end / dt).round().max(1.0) as usize;
    (0..=n).map(|k| end * k as f64 / n as f64).collect()
}

/// A learned skill with all per-skill precomputation.
#[derive(Debug)]
pub struct Skill {
    pub(crate) robot: Arc<Robot>,
    pub(crate) formulation: Formulation,
    pub(crate) config: LearnConfig,
    pub(crate) demos: DemoSet,
    pub(crate) gmm: Gmm,
    pub(crate) reference: Reference,
    pub(crate) basis: Arc<KernelBasis>,
    pub(crate) grid: BasisTable,
    pub(crate) dense: BasisTable,
    /// `dense` at the times of a coarse scan with the default stride
    /// ([`COARSE_STRIDE`], the planner's default coarse stride).
    pub(crate) coarse: BasisTable,
    /// Phases and first-step offsets at the grid and dense times.
    pub(crate) grid_times: TimeTable,
    pub(crate) dense_times: TimeTable,
    /// The dense grid's times (s), shared with every plan.
    pub(crate) dense_times_s: Arc<[f64]>,
    /// Basis values at the four desired times.
    pub(crate) desired_basis: [Vec<f64>; 4],
    /// Precision of the desired points, `Sigma_bar^{-1}`.
    pub(crate) desired_weight: Mat9,
    pub(crate) qp: Arc<DenseQp>,
    /// Linear term of the GMR reference points, `-sum_n B_n^T Sigma_n^{-1} mu_n`.
    pub(crate) f_reference: Vec<f64>,
    pub(crate) learn_ms: f64,
    /// The GMM + GMR part of `learn_ms`; the rest is per-skill precomputation (basis,
    /// Hessian and its factorisation, basis tables, phase tables).
    pub(crate) gmm_gmr_ms: f64,
}

impl Skill {
    /// How to learn a skill for `robot`: by default from the shipped Walker2
    /// demonstrations with the default formulation.
    ///
    /// ```
    /// # fn main() -> Result<(), safegait::Error> {
    /// use safegait::prelude::*;
    /// let skill = Skill::builder(Robot::walker2()).learn()?;
    /// assert_eq!(skill.robot().name, "walker2");
    /// # Ok(()) }
    /// ```
    pub fn builder(robot: Robot) -> SkillBuilder {
        SkillBuilder {
            robot,
            demos: None,
            source: None,
            formulation: Formulation::safegait(),
            config: LearnConfig::default(),
        }
    }

    /// Learn a skill for `robot` from `demos` recorded on `source` (scaled by Remark 3
    /// when the two differ).
    pub fn learn(
        robot: &Robot,
        demos: &DemoSet,
        source: &Robot,
        config: &LearnConfig,
        formulation: &Formulation,
    ) -> Result<Skill, LearnError> {
        let start = Instant::now();
        if !(formulation.desired_variance.is_finite() && formulation.desired_variance > 0.0) {
            return Err(LearnError::Unusable(format!(
                "desired variance must be positive, got {}",
                formulation.desired_variance
            )));
        }
        if demos.demos.len() < 2 {
            return Err(LearnError::TooFewDemonstrations {
                needed: 2,
                got: demos.demos.len(),
            });
        }
        check_learn_inputs(robot, demos, source, config)?;
        let mut demos = demos.for_robot(source, robot)?;
        if demos.support == Side::Left {
            demos = demos.mirrored();
        }
        let end = 2.0 * robot.step_time_s;

        // GMM on (t, eta), eq. (29).
        let n_samples: usize = demos.demos.iter().map(|d| d.t.len()).sum();
        let mut data = DMatrix::zeros(n_samples, 10);
        let mut row = 0;
        for d in &demos.demos {
            for (t, e) in d.t.iter().zip(&d.eta) {
                data[(row, 0)] = *t;
                for k in 0..9 {
                    data[(row, 1 + k)] = e[k];
                }
                row += 1;
            }
        }
        let gmm = Gmm::fit(&data, &config.gmm)?;
        let gmr = Gmr::new(&gmm, 1)?;

        // GMR reference on the grid t_n.
        let grid_times = time_grid(end, config.reference_dt_s);
        let mut reference = Reference {
            t: grid_times.clone(),
            mean: Vec::with_capacity(grid_times.len()),
            cov: Vec::with_capacity(grid_times.len()),
        };
        for &t in &grid_times {
            let (m, c) = gmr.predict(&[t]);
            if m.len() != 9 || c.nrows() != 9 {
                return Err(LearnError::Unusable(
                    "GMR output is not 9-dimensional".into(),
                ));
            }
            let mean = Eta::from_fn(|i, _| m[i]);
            let cov = Mat9::from_fn(|i, j| 0.5 * (c[(i, j)] + c[(j, i)]));
            if !mean.iter().chain(cov.iter()).all(|v| v.is_finite()) {
                return Err(LearnError::NonFinite {
                    what: format!("GMR reference at t = {t:.3} s"),
                });
            }
            reference.mean.push(mean);
            reference.cov.push(cov);
        }

        let gmm_gmr_ms = start.elapsed().as_secs_f64() * 1e3;

        // Kernel basis over the reference times plus any desired time off the grid.
        let dtimes = desired_times(robot.step_time_s);
        let mut centers = grid_times.clone();
        for &t in &dtimes {
            if !centers.iter().any(|c| (c - t).abs() < 1e-9) {
                centers.push(t);
            }
        }
        centers.sort_by(f64::total_cmp);
        let kernel = GaussianKernel::new(config.kmp.h);
        let mut basis = KernelBasis::new(kernel, &centers, config.kmp.rank_tolerance)?;
        if formulation.terminal_rest {
            basis = basis.restricted(dtimes[3], &[1, 2])?;
        }
        let r = basis.rank();
        let n = 3 * r;

        // KMP objective (32): reference points (minus replaced ones) and desired points.
        let lambda = config.kmp.lambda;
        if !(lambda.is_finite() && lambda > 0.0) {
            return Err(LearnError::Unusable(format!(
                "lambda must be positive, got {lambda}"
            )));
        }
        let grid = BasisTable::new(&basis, &grid_times);
        let mut h = DMatrix::identity(n, n) * lambda;
        let mut f_reference = vec![0.0; n];
        let replaced: Vec<usize> = match formulation.via_mode {
            ViaMode::Append => Vec::new(),
            ViaMode::Replace => dtimes.iter().map(|&t| nearest(&grid_times, t)).collect(),
        };
        for (k, &t) in grid_times.iter().enumerate() {
            if replaced.contains(&k) {
                continue;
            }
            let w = reference.cov[k]
                .cholesky()
                .map(|c| c.inverse())
                .ok_or_else(|| LearnError::NotPositiveDefinite {
                    what: format!("GMR covariance at t = {t:.3} s"),
                })?;
            let bv = grid.values(k);
            accumulate_hessian(&mut h, &bv, r, &w);
            accumulate_linear(&mut f_reference, &bv, r, &w, &reference.mean[k]);
        }
        let desired_weight = Mat9::identity() / formulation.desired_variance;
        let desired_basis = dtimes.map(|t| basis.eval(t));
        for bv in &desired_basis {
            accumulate_hessian(&mut h, bv, r, &desired_weight);
        }
        // Exact symmetry for the factorisation.
        let h = (&h + h.transpose()) * 0.5;
        let qp = DenseQp::new(&h)?;
        let dense_t = time_grid(end, config.dense_dt_s);
        let dense = BasisTable::new(&basis, &dense_t);
        let coarse = dense.every(COARSE_STRIDE);
        // Offsets depend on the robot and time only: any footholds will do.
        let probe = Constraints::new(
            robot,
            &Task::Task1.footholds(robot),
            formulation.constraints.clone(),
        );
        let grid_times_table = TimeTable::new(&grid_times, &probe);
        let dense_times = TimeTable::new(&dense_t, &probe);
        Ok(Skill {
            robot: Arc::new(robot.clone()),
            formulation: formulation.clone(),
            config: config.clone(),
            demos,
            gmm,
            reference,
            basis: Arc::new(basis),
            grid,
            dense,
            coarse,
            grid_times: grid_times_table,
            dense_times,
            dense_times_s: dense_t.into(),
            desired_basis,
            desired_weight,
            qp: Arc::new(qp),
            f_reference,
            learn_ms: start.elapsed().as_secs_f64() * 1e3,
            gmm_gmr_ms,
        })
    }

    /// The robot.
    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// The formulation the skill was built for.
    pub fn formulation(&self) -> &Formulation {
        &self.formulation
    }

    /// Learning hyper-parameters.
    pub fn config(&self) -> &LearnConfig {
        &self.config
    }

    /// The demonstrations as learned (scaled to the robot, right support, canonical frame).
    pub fn demos(&self) -> &DemoSet {
        &self.demos
    }

    /// The GMM of eq. (29) over `(t, eta)`.
    pub fn gmm(&self) -> &Gmm {
        &self.gmm
    }

    /// The GMR reference on the grid (canonical frame, right support).
    pub fn reference(&self) -> &Reference {
        &self.reference
    }

    /// Basis functions per axis.
    pub fn basis_rank(&self) -> usize {
        self.basis.rank()
    }

    /// Number of QP variables (3 x rank).
    pub fn variables(&self) -> usize {
        self.basis.dim()
    }

    /// Time spent learning (ms).
    pub fn learn_ms(&self) -> f64 {
        self.learn_ms
    }

    /// The dense verification times (s).
    pub fn dense_times(&self) -> &[f64] {
        self.dense.times()
    }

    /// The reference grid times (s).
    pub fn grid_times(&self) -> &[f64] {
        self.grid.times()
    }

    /// Linear term for a set of desired points (canonical frame): `f_ref - sum_d B_d^T W mu_d`.
    pub(crate) fn linear_term(&self, desired: &[Eta; 4], out: &mut Vec<f64>) {
        out.clear();
        out.extend_from_slice(&self.f_reference);
        let r = self.basis.rank();
        for (bv, mu) in self.desired_basis.iter().zip(desired) {
            accumulate_linear(out, bv, r, &self.desired_weight, mu);
        }
    }

    /// The KMP prediction without constraints for given desired points (coefficients).
    pub fn unconstrained(&self, desired: &[Eta; 4]) -> Vec<f64> {
        let mut f = Vec::new();
        self.linear_term(desired, &mut f);
        let mut z = vec![0.0; f.len()];
        self.qp.unconstrained_minimizer(&f, &mut z);
        z
    }

    /// The orthonormal kernel basis of the skill's QP variables.
    pub fn basis(&self) -> &KernelBasis {
        &self.basis
    }

    /// Of [`Skill::learn_ms`], the time spent on GMM + GMR (ms); the rest is per-skill
    /// precomputation.
    pub fn gmm_gmr_ms(&self) -> f64 {
        self.gmm_gmr_ms
    }

    /// Bytes held by the skill's numerical data (tables, factors, reference, model, data).
    pub fn memory_bytes(&self) -> usize {
        let f = std::mem::size_of::<f64>();
        let n = self.qp.n();
        let samples: usize = self.demos.demos.iter().map(|d| d.t.len() * 10).sum();
        let gmm: usize = self
            .gmm
            .means
            .iter()
            .map(|m| m.len() + m.len() * m.len() + 1)
            .sum();
        (self.grid.values_len() + self.dense.values_len() + self.coarse.values_len()) * f
            + (self.grid_times.len() + self.dense_times.len()) * (f + 4 * f + 1)
            + 3 * n * n * f
            + self.basis.centers().len() * 3 * self.basis.rank() * f
            + self.reference.len() * (9 + 81 + 1) * f
            + gmm * f
            + samples * f
            + (self.f_reference.len() + 4 * self.desired_basis[0].len()) * f
    }

    /// The Hessian's factorisation (for diagnostics and benchmarks).
    pub fn qp(&self) -> &DenseQp {
        &self.qp
    }
}

/// How a skill is learned: the robot, the demonstrations and the robot they were recorded
/// on, the formulation and the learning settings ([`Skill::builder`]).
///
/// Defaults: the shipped Walker2 demonstrations (scaled to the robot by Remark 3 when it is
/// another), the default formulation ([`Formulation::safegait`]) and [`LearnConfig`]'s
/// defaults.
#[derive(Debug, Clone)]
pub struct SkillBuilder {
    robot: Robot,
    demos: Option<DemoSet>,
    source: Option<Robot>,
    formulation: Formulation,
    config: LearnConfig,
}

impl SkillBuilder {
    /// Learn from `demos` (by default recorded on the built-in robot the set names).
    pub fn demos(mut self, demos: DemoSet) -> Self {
        self.demos = Some(demos);
        self
    }

    /// The robot the demonstrations were recorded on (Remark 3 scales them to the robot
    /// when the two differ).
    pub fn source_robot(mut self, source: Robot) -> Self {
        self.source = Some(source);
        self
    }

    /// The LC-KMP formulation (default [`Formulation::safegait`]).
    pub fn formulation(mut self, formulation: Formulation) -> Self {
        self.formulation = formulation;
        self
    }

    /// Learning settings (GMM, KMP, grids).
    pub fn config(mut self, config: LearnConfig) -> Self {
        self.config = config;
        self
    }

    /// Number of GMM components (default 8).
    pub fn components(mut self, components: usize) -> Self {
        self.config.gmm.components = components;
        self
    }

    /// The demonstrations and their source robot as they will be learned from.
    pub fn resolved_demos(&self) -> Result<(DemoSet, Robot), LearnError> {
        let demos = match &self.demos {
            Some(d) => d.clone(),
            None => crate::demos::default_walker2_set()?,
        };
        let source = match &self.source {
            Some(r) => r.clone(),
            None => Robot::resolve_builtin(&demos.source_robot).map_err(|e| {
                InputError::field(
                    "source_robot",
                    format!(
                        "the demonstrations were recorded on {:?}, not a built-in robot: give the robot they were recorded on ({})",
                        demos.source_robot, e.message
                    ),
                )
            })?,
        };
        Ok((demos, source))
    }

    /// Learn the skill ([`Skill::learn`]); it is shared by the planners made from it.
    pub fn learn(self) -> Result<Arc<Skill>, LearnError> {
        let (demos, source) = self.resolved_demos()?;
        Skill::learn(
            &self.robot,
            &demos,
            &source,
            &self.config,
            &self.formulation,
        )
        .map(Arc::new)
    }
}

/// Largest magnitude of a demonstrated state value (m, m/s, m/s^2) a skill accepts: far
/// beyond any walking CoM, small enough that the GMM's sums of squares cannot overflow.
pub const MAX_STATE_MAGNITUDE: f64 = 1e6;

/// The kernel's standard deviation `1/sqrt(2h)` must span at least this many reference
/// spacings (h <= 50 for the default 25 ms grid; the paper's h = 14 spans 7.6).
pub const MIN_KERNEL_SPACINGS: f64 = 4.0;

/// Most times on the dense verification grid a skill accepts (1e6: 1000 s at 1 ms).
pub const MAX_DENSE_TIMES: f64 = 1e6;

/// Learn-time checks of what a library user can hand to [`Skill::learn`] without going
/// through the validated file readers: both robots valid, the demonstrations finite, with
/// strictly increasing times and recorded with the source robot's step time, and usable
/// hyper-parameters. Files are validated where they are read; this repeats the checks
/// that matter for learning so that nothing non-finite reaches the GMM.
fn check_learn_inputs(
    robot: &Robot,
    demos: &DemoSet,
    source: &Robot,
    config: &LearnConfig,
) -> Result<(), LearnError> {
    robot.validate().map_err(|(_, _, e)| e)?;
    source
        .validate()
        .map_err(|(_, _, e)| InputError::new(format!("source robot {:?}: {e}", source.name)))?;
    if demos.source_robot == source.name {
        let tol = 1e-9 * source.step_time_s.max(1.0);
        let diff = (demos.step_time_s - source.step_time_s).abs();
        if diff.is_nan() || diff > tol {
            return Err(InputError::field(
                "step_time_s",
                format!(
                    "the demonstrations' step time {} s disagrees with robot {:?}'s step time {} s, on which they were recorded",
                    demos.step_time_s, source.name, source.step_time_s
                ),
            )
            .into());
        }
    }
    for d in &demos.demos {
        if d.t.len() != d.eta.len() {
            return Err(InputError::field(
                "demos",
                format!(
                    "demonstration {:?} has {} times but {} states",
                    d.name,
                    d.t.len(),
                    d.eta.len()
                ),
            )
            .into());
        }
        if d.t.len() < crate::demos::MIN_SAMPLES {
            return Err(InputError::field(
                "demos",
                format!(
                    "demonstration {:?} has {} samples, fewer than {}",
                    d.name,
                    d.t.len(),
                    crate::demos::MIN_SAMPLES
                ),
            )
            .into());
        }
        for (k, (t, e)) in d.t.iter().zip(&d.eta).enumerate() {
            if !t.is_finite() || e.iter().any(|v| !v.is_finite()) {
                return Err(LearnError::NonFinite {
                    what: format!("demonstration {:?}, sample {}", d.name, k + 1),
                });
            }
            if e.iter().any(|v| v.abs() > MAX_STATE_MAGNITUDE) {
                return Err(LearnError::Unusable(format!(
                    "demonstration {:?}, sample {}: a state value beyond {MAX_STATE_MAGNITUDE:e} (expected m, m/s, m/s^2)",
                    d.name,
                    k + 1
                )));
            }
            if k > 0 && *t <= d.t[k - 1] {
                return Err(InputError::field(
                    "t",
                    format!(
                        "demonstration {:?}: time must increase strictly, sample {} at {t} s after {} s",
                        d.name,
                        k + 1,
                        d.t[k - 1]
                    ),
                )
                .into());
            }
        }
    }
    let end = 2.0 * robot.step_time_s;
    let dt_ok = |dt: f64, max: f64| dt.is_finite() && dt > 0.0 && dt <= max;
    if !dt_ok(config.reference_dt_s, end) {
        return Err(LearnError::Unusable(format!(
            "reference grid spacing must lie in (0, 2T = {end}] s, got {}",
            config.reference_dt_s
        )));
    }
    if !dt_ok(config.dense_dt_s, config.reference_dt_s) || end / config.dense_dt_s > MAX_DENSE_TIMES
    {
        return Err(LearnError::Unusable(format!(
            "dense grid spacing must lie in (0, reference spacing {}] s with at most {MAX_DENSE_TIMES:e} times over 2T, got {}",
            config.reference_dt_s, config.dense_dt_s
        )));
    }
    let k = &config.kmp;
    if !(k.h.is_finite() && k.h > 0.0) {
        return Err(LearnError::Unusable(format!(
            "kernel width h must be positive, got {}",
            k.h
        )));
    }
    // A kernel much narrower than the spacing of its centres (the reference times) leaves
    // the trajectory between them uncontrolled: it oscillates between the 1 ms verification
    // times. Measured (tests/hardening.rs): h = 50 (sigma = 4 spacings) keeps every row
    // between grid times on both tasks, h = 100 violates one by 5.7 mm, h = 1e3 by 3 cm/s^2.
    let sigma = 1.0 / (2.0 * k.h).sqrt();
    if sigma < MIN_KERNEL_SPACINGS * config.reference_dt_s * (1.0 - 1e-12) {
        return Err(LearnError::Unusable(format!(
            "kernel width h = {} is too narrow: its standard deviation 1/sqrt(2h) = {sigma:.4} s must be at least {MIN_KERNEL_SPACINGS} reference spacings ({} s), i.e. h <= {:.1}",
            k.h,
            MIN_KERNEL_SPACINGS * config.reference_dt_s,
            1.0 / (2.0 * (MIN_KERNEL_SPACINGS * config.reference_dt_s).powi(2))
        )));
    }
    if !(k.rank_tolerance.is_finite() && (0.0..1.0).contains(&k.rank_tolerance)) {
        return Err(LearnError::Unusable(format!(
            "basis rank tolerance must lie in [0, 1), got {}",
            k.rank_tolerance
        )));
    }
    if config.gmm.components == 0 {
        return Err(LearnError::Unusable(
            "a GMM needs at least one component".into(),
        ));
    }
    Ok(())
}

fn nearest(times: &[f64], t: f64) -> usize {
    let mut best = 0;
    for (k, &s) in times.iter().enumerate() {
        if (s - t).abs() < (times[best] - t).abs() {
            best = k;
        }
    }
    best
}

/// The default Walker2 skill (shipped demonstrations, `safegait` formulation) for unit tests.
#[cfg(test)]
pub(crate) fn test_skill() -> Arc<Skill> {
    Skill::builder(Robot::walker2()).learn().expect("skill")
}

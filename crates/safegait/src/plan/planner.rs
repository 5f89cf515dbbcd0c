//! The planner: LC-KMP (32) with rows generated lazily (docs/method.md section 8.3).
//!
//! One plan is one QP: the skill's fixed Hessian, the desired points' linear term, and the
//! rows of [`Constraints`]. Rows are generated lazily: solve, scan the constraint times for
//! violated rows, add the worst row of every violated run, re-solve from the current active
//! set, until nothing is violated. For a convex QP this is exact — the result is the
//! optimum of the problem with *all* rows — while the QP only ever holds the few rows that
//! matter. Afterwards every row is checked on the dense 1 ms grid, always; a plan beyond
//! tolerance is never returned as valid (it comes back inside [`PlanError::Unsafe`] with
//! its report, so it can still be inspected).

use std::sync::Arc;
use std::time::Instant;

use crate::constraints::compiled::{CompiledBuffers, CompiledRows, TimeTable};
use crate::constraints::diagnose;
use crate::constraints::{Constraints, Family, Label, NEXT_START_KEY, Phase, START_KEY};
use crate::learn::kmp::{BasisTable, LANES, eta_from_basis, row_from_basis};
use crate::learn::skill::{COARSE_STRIDE, ConstraintTimes, Skill};
use crate::model::{Eta, PlanRequest};
use crate::qp::{ActiveSetSolver, DenseQp, QpError};

use super::desired::DesiredPoint;
use super::error::PlanError;
use super::evaluate::{Evaluate, Measured, WorldSamples, evaluate};
use super::point_rows::{NEXT_START_ROWS, PointRows};
use super::problem::Problem;
use super::report::{DcmErrors, PlanReport, QpStats, StageTiming, Timing, Warning};
use super::scan::{Margins, ScanMode, Scratch, Stats, before, margins, neighbours, scan};
use super::settings::PlannerSettings;
use super::two_step::Plan;

/// A reusable planner for one skill: it owns the skill (shared, [`Arc`]), keeps its buffers
/// and the previous plan's active rows, with which it warm-starts the next plan
/// (consecutive plans of a walk, or replans after a push, have nearly the same active set).
/// Usable from one thread at a time; several planners may share one skill.
pub struct Planner {
    skill: Arc<Skill>,
    core: Core,
}

impl std::fmt::Debug for Planner {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Planner")
            .field("warm_rows", &self.core.warm.len())
            .finish_non_exhaustive()
    }
}

impl Planner {
    /// A planner for `skill`.
    pub fn new(skill: Arc<Skill>, settings: PlannerSettings) -> Self {
        let core = Core::new(&skill, settings);
        Planner { skill, core }
    }

    /// Plan two steps on `request.footholds` (Sections IV-VI), verify on the dense grid and
    /// report: [`Planner::plan_into`] into a new plan.
    pub fn plan(&mut self, request: &PlanRequest) -> Result<Plan, PlanError> {
        let mut plan = Plan::empty(&self.skill);
        self.core
            .plan_into(&self.skill, request, &mut plan)?
            .into_result(plan)
    }

    /// Plan two steps on `request.footholds` into `plan`, reusing its buffers (samples, DCM,
    /// CoP, coefficients, rows, labels): after the first plan into the same `plan`, a
    /// verified replan allocates nothing (for a control loop; `tests/alloc.rs` counts).
    ///
    /// `plan` may come from any planner; it is overwritten whole. On
    /// [`PlanError::NotCapturable`] and [`PlanError::Unsafe`] it holds the plan that was
    /// found (the error carries a copy); after any other error its content is unspecified
    /// (but still a plan that can be read and replanned into).
    pub fn plan_into(&mut self, request: &PlanRequest, plan: &mut Plan) -> Result<(), PlanError> {
        match self.core.plan_into(&self.skill, request, plan)? {
            Verdict::Safe => Ok(()),
            verdict => Err(verdict.into_error(plan.clone())),
        }
    }

    /// Forget the previous plan (the next plan starts cold).
    pub fn forget(&mut self) {
        self.core.warm.clear();
    }

    /// Warm-start from the previous plan's active rows (default true).
    pub fn set_warm_start(&mut self, on: bool) {
        self.core.warm_start = on;
    }

    /// The settings.
    pub fn settings(&self) -> &PlannerSettings {
        &self.core.settings
    }

    /// The skill.
    pub fn skill(&self) -> &Arc<Skill> {
        &self.skill
    }
}

impl Skill {
    /// Plan with default settings (a planner of its own, cold).
    pub fn plan(&self, request: &PlanRequest) -> Result<Plan, PlanError> {
        self.plan_with(request, &PlannerSettings::default())
    }

    /// Plan two steps on `request.footholds` (Sections IV-VI) with `settings`, verify on the
    /// dense grid and report (a planner of its own, cold).
    pub fn plan_with(
        &self,
        request: &PlanRequest,
        settings: &PlannerSettings,
    ) -> Result<Plan, PlanError> {
        let mut plan = Plan::empty(self);
        Core::new(self, settings.clone())
            .plan_into(self, request, &mut plan)?
            .into_result(plan)
    }

    /// A reusable, warm-starting planner with default settings; it shares this skill.
    pub fn planner(self: &Arc<Self>) -> Planner {
        Planner::new(Arc::clone(self), PlannerSettings::default())
    }

    /// A reusable, warm-starting planner with `settings`.
    pub fn planner_with(self: &Arc<Self>, settings: PlannerSettings) -> Planner {
        Planner::new(Arc::clone(self), settings)
    }
}

/// Rows a planner's QP holds before its buffers grow (a warm Task 2 replan adds about 45;
/// at most `n` of them are active).
const ROW_CAPACITY: usize = 512;

/// What a planner keeps between plans: settings, the solver, buffers and warm rows.
struct Core {
    settings: PlannerSettings,
    solver: ActiveSetSolver<Arc<DenseQp>>,
    scratch: Scratch,
    /// The buffers of the compiled rows, kept between plans.
    compiled: CompiledBuffers,
    /// The rows of the plan before the last one (the plan holds the last one's), rebuilt in
    /// place by the next plan: the two sets of buffers take turns.
    spare: Option<Constraints>,
    /// Active rows of the previous plan: (row key, time index in the constraint table).
    warm: Vec<(u16, usize)>,
    warm_start: bool,
    /// Basis values at the time of a state inside the window (kept between plans).
    at_state: Vec<f64>,
}

/// The rows of one plan as the QP sees them: templates, the table and times they are
/// evaluated at, the margins they are tightened by, and the rows at single times (the next
/// plan's start at `T`, the exact start at 0).
struct RowSource<'a> {
    compiled: &'a CompiledRows<'a>,
    table: &'a BasisTable,
    times: &'a TimeTable,
    margin: Margins,
    points: PointRows<'a>,
    /// Rows before this time (s) are not part of the plan: the time of the state inside
    /// the window ([`PlanRequest::state_at`]), else 0.
    from_s: f64,
}

impl RowSource<'_> {
    /// Whether time index `k` lies before the rows of the plan begin.
    fn is_past(&self, k: usize) -> bool {
        self.times
            .times()
            .get(k)
            .is_some_and(|&t| before(t, self.from_s))
    }

    /// Add row `i` of `phase` at time index `k` to the QP (tightened by its family's
    /// margin); returns its index. A row added already (a warm row next to another, or
    /// neighbours that overlap) is not added again: it would only be a redundant copy for
    /// GI to recognise.
    fn add(
        &self,
        solver: &mut ActiveSetSolver<Arc<DenseQp>>,
        s: &mut Scratch,
        phase: Phase,
        i: usize,
        k: usize,
    ) -> usize {
        let tpl = &self.compiled.templates(phase)[i];
        if let Some(existing) = s.keys.iter().position(|&e| e == (tpl.row.key, k)) {
            return existing;
        }
        let mut row = self.compiled.row_at(tpl, self.times, k);
        row.c += self.margin[row.label.family.index()];
        let r = self.table.rank();
        // `a` holds the row, then (for a table without its values by time) the basis
        // values it is made of.
        let (a, bv) = s.a.split_at_mut(3 * r);
        let values = match self.table.values_at(k) {
            Some(v) => v,
            None => {
                self.table.values_into(k, bv);
                &*bv
            }
        };
        row_from_basis(&row.g, values, r, a);
        s.labels.push(row.label);
        s.keys.push((row.key, k));
        solver.add_row(a, row.c)
    }

    /// Add row `i` of `phase` at `k` and at its `spread` neighbours `step` apart on each side
    /// within the phase (an isolated peak moves by a few milliseconds at every re-solve).
    #[allow(clippy::too_many_arguments)]
    fn add_with_neighbours(
        &self,
        solver: &mut ActiveSetSolver<Arc<DenseQp>>,
        s: &mut Scratch,
        phase: Phase,
        i: usize,
        k: usize,
        spread: usize,
        step: usize,
    ) -> usize {
        let idx = self.add(solver, s, phase, i, k);
        for kk in neighbours(self.times, k, spread, step) {
            if !self.is_past(kk) {
                self.add(solver, s, phase, i, kk);
            }
        }
        idx
    }
}

/// How the lazy row generation ended.
struct Generation {
    converged: bool,
    rounds: usize,
    /// The last scan's statistics on the true rows (the dense check when converged).
    stats: Stats,
    coarse_scans: usize,
    local_scans: usize,
    dense_scans: usize,
}

impl Generation {
    /// `self` continued by `later` (its result, with the counts of both).
    fn then(self, later: Generation) -> Generation {
        Generation {
            rounds: self.rounds + later.rounds,
            coarse_scans: self.coarse_scans + later.coarse_scans,
            local_scans: self.local_scans + later.local_scans,
            dense_scans: self.dense_scans + later.dense_scans,
            ..later
        }
    }
}

impl Core {
    fn new(skill: &Skill, settings: PlannerSettings) -> Self {
        let mut solver = ActiveSetSolver::new(
            Arc::clone(&skill.qp),
            &skill.f_reference,
            settings.qp.clone(),
        );
        // Room for the rows of any ordinary plan, so that replans do not allocate (buffers
        // that a plan outgrows still grow, once).
        solver.reserve_rows(ROW_CAPACITY);
        let n = skill.basis.dim();
        let mut scratch = Scratch::default();
        scratch.labels.reserve(ROW_CAPACITY);
        scratch.keys.reserve(ROW_CAPACITY);
        scratch.new_rows.reserve(ROW_CAPACITY);
        scratch.warm_rows.reserve(n);
        scratch.binding.reserve(n);
        scratch.local_blocks.reserve(skill.dense.blocks());
        Core {
            settings,
            solver,
            scratch,
            compiled: CompiledBuffers::default(),
            spare: None,
            warm: Vec::with_capacity(n),
            warm_start: true,
            at_state: Vec::new(),
        }
    }

    /// Plan two steps on `request.footholds` (Sections IV-VI) into `plan`, verify on the
    /// dense grid and report; the verdict says whether the plan is one to return.
    fn plan_into(
        &mut self,
        skill: &Skill,
        request: &PlanRequest,
        plan: &mut Plan,
    ) -> Result<Verdict, PlanError> {
        let start = Instant::now();
        let mut stages = StageTiming::default();
        let mut problem = Problem::new_in(
            skill,
            request,
            self.settings.project_uncapturable_state,
            self.spare.take(),
        )?;
        let compiled = CompiledRows::new_in(&problem.cons, std::mem::take(&mut self.compiled));
        let dense_mode = skill.formulation.constraint_times == ConstraintTimes::Dense;
        let (table, times) = if dense_mode {
            (&skill.dense, &skill.dense_times)
        } else {
            (&skill.grid, &skill.grid_times)
        };
        let margin = margins(&self.settings, dense_mode);
        let t_end = skill.robot.step_time_s;
        let rows = RowSource {
            compiled: &compiled,
            table,
            times,
            margin,
            points: PointRows {
                cons: &problem.cons,
                at_0: &skill.desired_basis[0],
                at_t: &skill.desired_basis[2],
                k_t: nearest_index(times.times(), t_end),
                rank: skill.basis.rank(),
                margin: margin[Family::Dcm.index()],
            },
            from_s: problem.rows_from_s(),
        };
        self.assemble(skill, &problem, &rows);
        // A state inside the window is met exactly from the first solve on: there is no
        // closest safe plan to fall back to (the part before it is past), so a state no
        // plan can pass through is an infeasible QP, reported as such.
        if let Some((t, state)) = &problem.state_at {
            self.at_state.resize(3 * skill.basis.rank(), 0.0);
            skill.basis.eval_into(*t, &mut self.at_state);
            let k = nearest_index(times.times(), *t);
            rows.points.add_state_at(
                &mut self.solver,
                &mut self.scratch,
                state,
                (*t, &self.at_state, k),
            );
        }
        stages.assembly = ms_since(start);
        let mut generation = self.generate(skill, &rows, dense_mode, &mut stages);
        // A plan that misses the requested state is made again from the state exactly
        // (not with a state inside the window: the start is then a desired point only).
        let missed = match (&generation, problem.start.as_ref()) {
            (Ok(g), Some(state)) if g.converged && problem.state_at.is_none() => {
                let (dp, dv) = rows.points.start_miss(self.solver.x(), state);
                (dp > self.settings.exact_start_m || dv > self.settings.exact_start_mps)
                    .then_some(*state)
            }
            _ => None,
        };
        if let Some(state) = missed {
            let again = self.exact_start(skill, &problem, &rows, dense_mode, &state, &mut stages);
            generation = match (generation, again) {
                (Ok(first), Ok(second)) => Ok(first.then(second)),
                (_, again) => again,
            };
        }
        let generation = match generation {
            Ok(g) => g,
            Err(e) => {
                self.warm.clear();
                self.compiled = compiled.into_buffers();
                self.spare = Some(problem.cons);
                return Err(self.qp_failure(e));
            }
        };
        self.measure(
            skill,
            &problem,
            &compiled,
            &rows.points,
            generation,
            stages,
            start,
            plan,
        );
        self.compiled = compiled.into_buffers();
        std::mem::swap(&mut plan.canonical, &mut problem.cons);
        let Problem {
            cons, projected, ..
        } = problem;
        self.spare = Some(cons);
        Ok(verdict(
            plan,
            request,
            projected,
            &self.settings,
            &self.scratch.binding,
        ))
    }

    /// The plan from `state` exactly, after the plan that treated it as a desired point
    /// missed it ([`PlannerSettings::exact_start_m`]): the start's equalities are added to
    /// the converged QP and the rows generated again. If no plan keeps every row from the
    /// state exactly (the QP is infeasible), or the search does not converge, the first plan
    /// is made again: the closest safe one.
    fn exact_start(
        &mut self,
        skill: &Skill,
        problem: &Problem,
        rows: &RowSource,
        dense_mode: bool,
        state: &crate::model::Eta,
        stages: &mut StageTiming,
    ) -> Result<Generation, QpError> {
        rows.points
            .add_start(&mut self.solver, &mut self.scratch, state);
        match self.generate(skill, rows, dense_mode, stages) {
            Ok(g) if g.converged => Ok(g),
            _ => {
                self.assemble(skill, problem, rows);
                self.generate(skill, rows, dense_mode, stages)
            }
        }
    }

    /// Assembly: the linear term of the desired points, the solver reset, and the previous
    /// plan's active rows (each with its neighbours as candidates) as a warm start.
    fn assemble(&mut self, skill: &Skill, problem: &Problem, rows: &RowSource) {
        let s = &mut self.scratch;
        skill.linear_term(&problem.desired_mu, &mut s.f);
        self.solver.reset(&s.f);
        s.evaluations = 0;
        s.a.resize(6 * skill.basis.rank(), 0.0);
        s.labels.clear();
        s.keys.clear();
        s.next_start_in_qp = 0;
        if !self.warm_start || self.warm.is_empty() {
            return;
        }
        let mut idx = std::mem::take(&mut s.warm_rows);
        idx.clear();
        for &(key, k) in &self.warm {
            // Rows at single times: the next plan's start rows come back; the exact start
            // is added only if this plan needs it.
            if key >= START_KEY {
                continue;
            }
            if key >= NEXT_START_KEY {
                let i = usize::from(key - NEXT_START_KEY);
                if i < NEXT_START_ROWS
                    && let Some(row) = rows.points.add_next_start(&mut self.solver, s, i)
                {
                    idx.push(row);
                }
                continue;
            }
            if k >= rows.times.len() || rows.is_past(k) {
                continue;
            }
            let phase = rows.times.phase(k);
            let Some(i) = rows
                .compiled
                .templates(phase)
                .iter()
                .position(|t| t.row.key == key)
            else {
                continue;
            };
            // The previous peak moves by a few ms: its neighbours become candidates (not
            // warm-activated; GI takes them only if they are violated).
            let spread = self.settings.search.warm_neighbours;
            idx.push(rows.add_with_neighbours(&mut self.solver, s, phase, i, k, spread, 1));
        }
        // A failed warm start only costs time: the cold path below is still exact.
        let _ = self.solver.warm_start(&idx);
        self.scratch.warm_rows = idx;
    }

    /// LC-KMP with lazy rows, coarse to fine: coarse scans (every `coarse_stride`-th
    /// time), then the 1 ms times around the active rows (local refinement), then the whole
    /// 1 ms grid, re-solving after every scan that added rows.
    fn generate(
        &mut self,
        skill: &Skill,
        rows: &RowSource,
        dense_mode: bool,
        stages: &mut StageTiming,
    ) -> Result<Generation, QpError> {
        let search = self.settings.search.clone();
        let mut g = Generation {
            converged: false,
            rounds: 0,
            stats: Stats::default(),
            coarse_scans: 0,
            local_scans: 0,
            dense_scans: 0,
        };
        let mut stride = if dense_mode {
            search.coarse_stride.max(1)
        } else {
            1
        };
        // Local refinement: after the coarse scans, the 1 ms times around the active rows.
        let mut local = false;
        // Whether rows were added since the last solve: a scan that adds none leaves the
        // solution as it is, so the next, finer scan needs no solve before it.
        let mut unsolved = true;
        while g.rounds < self.settings.max_rounds {
            g.rounds += 1;
            let t_qp = Instant::now();
            // The coarse scans' points only guide the search for rows: no drift-free
            // refinement for them. Every 1 ms scan sees a refined point (see below).
            if unsolved {
                if stride > 1 {
                    self.solver.solve_unrefined()?;
                } else {
                    self.solver.solve()?;
                }
            }
            stages.qp += ms_since(t_qp);
            let t_gen = Instant::now();
            let added = self.scan_and_add(skill, rows, dense_mode, stride, local, &mut g);
            stages.generation += ms_since(t_gen);
            unsolved = added;
            if added {
                continue;
            }
            if stride > 1 {
                stride = 1;
                local = search.local_refinement;
                // The coarse stage's last solve was unrefined: a solve with no row to add
                // is the refinement alone.
                unsolved = true;
                continue;
            }
            if local {
                local = false;
                continue;
            }
            g.converged = true;
            break;
        }
        Ok(g)
    }

    /// One scan of the rows at the current point (coarse, local or full) and the violated
    /// rows it found added to the QP with their neighbours; returns whether any were.
    fn scan_and_add(
        &mut self,
        skill: &Skill,
        rows: &RowSource,
        dense_mode: bool,
        stride: usize,
        local: bool,
        g: &mut Generation,
    ) -> bool {
        let search = self.settings.search.clone();
        let s = &mut self.scratch;
        if local {
            local_blocks(
                &self.solver,
                &s.keys,
                rows.times.len(),
                search.coarse_stride,
                &mut s.local_blocks,
            );
        }
        let local_blocks = std::mem::take(&mut s.local_blocks);
        let mode = ScanMode {
            stride,
            collect: Some((&rows.margin, self.settings.constraint_tol)),
            keep_samples: stride == 1 && dense_mode && !local,
            segment: search.segment_steps.max(1),
            screen: search.screen,
            blocks: local.then_some(&local_blocks[..]),
            coarse: (dense_mode && stride == COARSE_STRIDE).then_some(&skill.coarse),
            from_s: rows.from_s,
        };
        if stride > 1 {
            g.coarse_scans += 1;
        } else if local {
            g.local_scans += 1;
        } else {
            g.dense_scans += 1;
        }
        g.stats = scan(
            rows.table,
            rows.times,
            rows.compiled,
            self.solver.x(),
            mode,
            s,
        );
        s.local_blocks = local_blocks;
        let new_rows = std::mem::take(&mut s.new_rows);
        // In coarse scans the true peak lies within a stride of the coarse time, so the
        // neighbours are taken on the 1 ms grid, `fill` apart.
        let (spread, step) = if stride > 1 {
            (
                search.neighbours_coarse,
                search.coarse_fill.clamp(1, stride),
            )
        } else {
            (search.neighbours_dense, 1)
        };
        for &(phase, i, k) in &new_rows {
            rows.add_with_neighbours(&mut self.solver, s, phase, i, k, spread, step);
        }
        let mut added = !new_rows.is_empty();
        s.new_rows = new_rows;
        // The next plan's start rows at T, looked at with every scan.
        added |=
            rows.points
                .add_violated_next_start(&mut self.solver, s, self.settings.constraint_tol);
        added
    }

    /// A failed solve as the planner's error: an infeasible QP names the row it could not
    /// add and the rows of its Farkas certificate.
    fn qp_failure(&self, e: QpError) -> PlanError {
        let labels = &self.scratch.labels;
        match e {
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
        }
    }

    /// Verification (every true row on the dense grid and at the reference times), the
    /// evaluation at 1 kHz in the world frame, and the report, into `plan` (its buffers
    /// reused; everything but its rows, which the caller swaps in).
    #[allow(clippy::too_many_arguments)]
    fn measure(
        &mut self,
        skill: &Skill,
        problem: &Problem,
        compiled: &CompiledRows,
        points: &PointRows,
        generation: Generation,
        mut stages: StageTiming,
        start: Instant,
        plan: &mut Plan,
    ) {
        plan.z.clear();
        plan.z.extend_from_slice(self.solver.x());
        let z = &plan.z;
        self.warm.clear();
        let keys = &self.scratch.keys;
        self.warm.extend(
            self.solver
                .active_rows()
                .iter()
                .filter_map(|&i| keys.get(i).copied()),
        );
        let t_ver = Instant::now();
        // A plan through a state inside the window is verified from that state's time on.
        let from_s = problem.rows_from_s();
        let (mut dense, mut grid) = self.verify(skill, compiled, z, &generation, from_s);
        let label_of = |w: Option<(Phase, usize, usize)>, times: &TimeTable| {
            w.map(|(p, i, k)| compiled.row_at(&compiled.templates(p)[i], times, k).label)
        };
        let mut dense_worst = label_of(dense.worst, &skill.dense_times);
        // The next plan's start rows at T are rows of this plan too.
        if let Some((v, label)) = points.next_start_violation(z) {
            let dcm = Family::Dcm.index();
            for stats in [&mut dense, &mut grid] {
                stats.by_family[dcm] = stats.by_family[dcm].max(v);
                stats.max = stats.max.max(v);
            }
            if v > 0.0 && v >= dense.max {
                dense_worst = Some(label);
            }
        }
        stages.verification = ms_since(t_ver);

        let t_eval = Instant::now();
        let s = &self.scratch;
        // The plan's own sample buffers, filled in place.
        let mut world = WorldSamples {
            eta: std::mem::take(&mut plan.samples),
            dcm: std::mem::take(&mut plan.dcm),
            cop: std::mem::take(&mut plan.cop),
        };
        let measured = evaluate(Evaluate {
            blocks: &s.sample_blocks,
            count: s.sample_count,
            times: skill.dense.times(),
            phases: &skill.dense_times,
            frame: &problem.frame,
            cons: &problem.cons,
            from_s,
            out: &mut world,
        });
        plan.samples = world.eta;
        plan.dcm = world.dcm;
        plan.cop = world.cop;
        let desired_w = problem.desired_c.map(|d| DesiredPoint {
            t: d.t,
            eta: problem.frame.to_world(&d.eta),
        });
        let r = skill.basis.rank();
        let mut errors = [[0.0; 3]; 4];
        for (k, bv) in skill.desired_basis.iter().enumerate() {
            // A desired point before a state inside the window is in the past: not measured.
            if desired_w[k].t < from_s {
                continue;
            }
            let ew = problem.frame.to_world(&eta_from_basis(bv, z, r));
            for a in 0..3 {
                errors[k][a] = ew[a] - desired_w[k].eta[a];
            }
        }
        let verified = generation.converged
            && dense.max <= self.settings.verify_tol
            && z.iter().all(|v| v.is_finite());
        let qp = QpStats {
            variables: skill.basis.dim(),
            rows: self.solver.num_rows(),
            active: self.solver.active_rows().len(),
            rounds: generation.rounds,
            coarse_scans: generation.coarse_scans,
            local_scans: generation.local_scans,
            dense_scans: generation.dense_scans,
            evaluations: s.evaluations,
            iterations: self.solver.iterations(),
        };
        let labels = &s.labels;
        let active = &mut plan.report.active_constraints;
        active.clear();
        active.extend(
            self.solver
                .active_rows()
                .iter()
                .filter_map(|&i| labels.get(i))
                .copied(),
        );
        // Named only if the request's state turns out not to be capturable (`verdict`).
        self.scratch.binding.clear();
        let labels = &self.scratch.labels;
        self.scratch.binding.extend(
            self.solver
                .active_rows()
                .iter()
                .filter_map(|&i| labels.get(i))
                .filter(|l| l.t <= 0.05 && l.family != Family::Start)
                .copied(),
        );
        build_report(
            ReportParts {
                skill,
                problem,
                generation: &generation,
                dense: &dense,
                grid: &grid,
                dense_worst,
                measured: &measured,
                errors,
                final_eta: plan.samples.last().copied().unwrap_or_else(Eta::zeros),
                verified,
                qp,
            },
            &mut plan.report,
        );
        stages.evaluation = ms_since(t_eval);
        plan.report.timing_ms = Timing {
            learn: skill.learn_ms,
            plan: ms_since(start),
            stages,
        };
        if !Arc::ptr_eq(&plan.basis, &skill.basis) {
            plan.basis = Arc::clone(&skill.basis);
        }
        if !Arc::ptr_eq(&plan.robot, &skill.robot) {
            plan.robot = Arc::clone(&skill.robot);
        }
        if !Arc::ptr_eq(&plan.times, &skill.dense_times_s) {
            plan.times = Arc::clone(&skill.dense_times_s);
        }
        plan.frame = problem.frame;
        // The world-frame rows of the previous plan, if they were asked for, are stale.
        plan.world.take();
        plan.footholds = problem.world;
        plan.desired = desired_w;
    }

    /// The dense-grid statistics (in dense mode the last, converged scan already was that
    /// check, with the samples kept) and those at the reference times.
    fn verify(
        &mut self,
        skill: &Skill,
        compiled: &CompiledRows,
        z: &[f64],
        generation: &Generation,
        from_s: f64,
    ) -> (Stats, Stats) {
        let s = &mut self.scratch;
        let screen = self.settings.search.screen;
        let full = |keep_samples| ScanMode {
            stride: 1,
            collect: None,
            keep_samples,
            segment: usize::MAX,
            screen,
            blocks: None,
            coarse: None,
            from_s,
        };
        let dense_mode = skill.formulation.constraint_times == ConstraintTimes::Dense;
        let dense = if dense_mode && generation.converged && s.sample_count == skill.dense.len() {
            generation.stats
        } else {
            scan(&skill.dense, &skill.dense_times, compiled, z, full(true), s)
        };
        let grid = scan(&skill.grid, &skill.grid_times, compiled, z, full(false), s);
        (dense, grid)
    }
}

/// Blocks of [`LANES`] times within `coarse_stride` of each active row: where the local
/// refinement looks (ascending, without repeats).
fn local_blocks(
    solver: &ActiveSetSolver<Arc<DenseQp>>,
    keys: &[(u16, usize)],
    n_times: usize,
    coarse_stride: usize,
    out: &mut Vec<usize>,
) {
    out.clear();
    let w = coarse_stride;
    for &i in solver.active_rows() {
        if let Some(&(_, k)) = keys.get(i) {
            let hi = (k + w).min(n_times.saturating_sub(1));
            out.extend((k.saturating_sub(w) / LANES)..=(hi / LANES));
        }
    }
    out.sort_unstable();
    out.dedup();
}

/// What the report is made of.
struct ReportParts<'a> {
    skill: &'a Skill,
    problem: &'a Problem,
    generation: &'a Generation,
    dense: &'a Stats,
    grid: &'a Stats,
    dense_worst: Option<Label>,
    measured: &'a Measured,
    errors: [[f64; 3]; 4],
    final_eta: Eta,
    verified: bool,
    qp: QpStats,
}

/// The report of a plan into `out`, its buffers reused (the active rows and the timings are
/// filled in by the caller).
fn build_report(p: ReportParts, out: &mut PlanReport) {
    let m = p.measured;
    let err_max = p
        .errors
        .iter()
        .flatten()
        .fold(0.0f64, |a, e| a.max(e.abs()));
    let final_velocity = [p.final_eta[3], p.final_eta[4], p.final_eta[5]];
    let warnings = &mut out.warnings;
    warnings.clear();
    if !p.generation.converged {
        warnings.push(Warning::NotConverged {
            rounds: p.generation.rounds,
        });
    }
    super::report::push_desired_point_warnings(
        warnings,
        &p.errors,
        p.problem.desired_c.map(|d| d.t),
        &out.active_constraints,
        3e-3,
    );
    let speed = final_velocity.iter().map(|v| v * v).sum::<f64>().sqrt();
    if speed > 1e-3 {
        warnings.push(Warning::NotAtRest { speed_mps: speed });
    }
    if m.cop_out > 5e-3 {
        warnings.push(Warning::CopOutside {
            distance_m: m.cop_out,
        });
    }
    let spec = &p.problem.cons.spec;
    out.violation_by_family.clear();
    for f in Family::ALL {
        let on = match f {
            Family::Dcm => spec.dcm,
            Family::Cop => spec.cop,
            Family::Vertical => spec.vertical,
            Family::Omega => spec.omega,
            Family::Friction => spec.friction,
            Family::Start => false,
        };
        if on {
            out.violation_by_family.set(f, p.dense.by_family[f.index()]);
        }
    }
    let n = m.dcm_n.max(1) as f64;
    out.formulation.clear();
    out.formulation.push_str(&p.skill.formulation.name);
    out.verified = p.verified;
    out.desired_point_error_max_m = err_max;
    out.desired_point_errors_m = p.errors;
    out.violation_max_grid = p.grid.max;
    out.violation_max_dense = p.dense.max;
    out.violation_worst = p.dense_worst.filter(|_| p.dense.max > 0.0);
    out.dcm_error_second_step_m = DcmErrors {
        max: m.dcm_max,
        mean: [m.dcm_sum[0] / n, m.dcm_sum[1] / n],
    };
    out.final_velocity_mps = final_velocity;
    out.cop_outside_support_max_m = m.cop_out;
    out.qp = p.qp;
    out.timing_ms = Timing {
        learn: 0.0,
        plan: 0.0,
        stages: StageTiming::default(),
    };
}

/// Whether a plan that was made is one to return: a plan that does not start at the
/// requested state ([`PlanError::NotCapturable`]), or one that failed verification
/// ([`PlanError::Unsafe`]), is returned inside an error.
enum Verdict {
    Safe,
    NotCapturable { error_m: f64, binding: Vec<String> },
    Unsafe,
}

impl Verdict {
    /// The error of a plan that is not safe to return (it carries the plan).
    fn into_error(self, plan: Plan) -> PlanError {
        match self {
            Verdict::NotCapturable { error_m, binding } => PlanError::NotCapturable {
                error_m,
                binding,
                plan: Box::new(plan),
            },
            Verdict::Safe | Verdict::Unsafe => PlanError::Unsafe {
                report: Box::new(plan.report.clone()),
                plan: Box::new(plan),
            },
        }
    }

    /// The plan, or the error that carries it.
    fn into_result(self, plan: Plan) -> Result<Plan, PlanError> {
        match self {
            Verdict::Safe => Ok(plan),
            v => Err(v.into_error(plan)),
        }
    }
}

/// The verdict on `plan` for `request` (nothing is allocated for a safe plan).
fn verdict(
    plan: &Plan,
    request: &PlanRequest,
    projected: Option<(f64, Vec<String>)>,
    settings: &PlannerSettings,
    binding_at_start: &[Label],
) -> Verdict {
    // With a state inside the window the start is a desired point only; that state is met
    // by equalities (or the plan fails), so there is nothing to judge here.
    if let (Some(state), None) = (request.initial_state, request.state_at) {
        let e0 = plan.samples.first().copied().unwrap_or_else(Eta::zeros);
        let d =
            ((e0[0] - state[0]).powi(2) + (e0[1] - state[1]).powi(2) + (e0[2] - state[2]).powi(2))
                .sqrt();
        if d > settings.initial_state_tol_m || (projected.is_some() && plan.report.verified) {
            let mut binding: Vec<String> = binding_at_start.iter().map(|l| l.to_string()).collect();
            if let Some((shift, rows)) = projected {
                let moved = rows.into_iter().map(|r| {
                    format!(
                        "{r} (the state's velocity changed to move its DCM by up to {shift:.4} m)"
                    )
                });
                binding.splice(0..0, moved);
            }
            return Verdict::NotCapturable {
                error_m: d,
                binding,
            };
        }
    }
    if !plan.report.verified {
        return Verdict::Unsafe;
    }
    Verdict::Safe
}

/// Index of the time in `times` (ascending) nearest to `t`.
fn nearest_index(times: &[f64], t: f64) -> usize {
    let k = times.partition_point(|&s| s < t);
    match (k.checked_sub(1), times.get(k)) {
        (Some(j), Some(&s)) if (t - times[j]) < (s - t) => j,
        (Some(j), None) => j,
        _ => k,
    }
}

fn ms_since(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

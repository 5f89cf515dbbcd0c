//! Latency measurements of learning and replanning (`safegait bench`, the criterion
//! benches, and the LC-KMP time of `safegait compare` all use these functions).
//!
//! A *replan* is what a robot does at every step or after a push: new footholds and a new
//! current state -> a plan verified on the dense grid and sampled at 1 kHz. The benchmark
//! replays a fixed, seeded sequence of such requests around a task (see [`replan_requests`]),
//! so that every run measures the same work.

use std::sync::Arc;
use std::time::Instant;

use nalgebra::Vector3;
use serde::Serialize;

use crate::apps::straightforward::{self, Solver};
use crate::demos::DemoSet;
use crate::demos::preview::{PreviewConfig, generate};
use crate::error::Error;
use crate::learn::skill::{Formulation, LearnConfig, Skill};
use crate::model::footholds::Task;
use crate::model::robot::Robot;
use crate::plan::{PlanError, PlanRequest, PlannerSettings, StageTiming};
use crate::util::rng::Rng;

/// Median, percentiles and extremes of a sample (ms).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Summary {
    /// Median.
    pub median: f64,
    /// 95th percentile (nearest rank).
    pub p95: f64,
    /// 99th percentile (nearest rank).
    pub p99: f64,
    /// 99.9th percentile (nearest rank; the 10th largest of 10^4).
    pub p999: f64,
    /// Minimum.
    pub min: f64,
    /// Maximum.
    pub max: f64,
    /// Number of samples.
    pub n: usize,
}

impl Summary {
    /// Summarise a sample (empty -> zeros).
    pub fn of(values: &[f64]) -> Summary {
        if values.is_empty() {
            return Summary {
                median: 0.0,
                p95: 0.0,
                p99: 0.0,
                p999: 0.0,
                min: 0.0,
                max: 0.0,
                n: 0,
            };
        }
        let mut v = values.to_vec();
        v.sort_by(f64::total_cmp);
        let rank = |q: f64| v[((q * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1];
        Summary {
            median: rank(0.5),
            p95: rank(0.95),
            p99: rank(0.99),
            p999: rank(0.999),
            min: v[0],
            max: v[v.len() - 1],
            n: v.len(),
        }
    }
}

/// Per-stage summaries of a series of plans.
#[derive(Debug, Clone, Serialize)]
pub struct StageSummary {
    /// Request checks, desired points, linear term, compiled rows.
    pub assembly: Summary,
    /// Inside the QP solver.
    pub qp: Summary,
    /// Lazy row generation (scans + adding rows).
    pub generation: Summary,
    /// Dense-grid and reference-time verification.
    pub verification: Summary,
    /// Sampling at 1 kHz in the world frame and the report.
    pub evaluation: Summary,
}

impl StageSummary {
    fn of(stages: &[StageTiming]) -> Self {
        let pick =
            |f: fn(&StageTiming) -> f64| Summary::of(&stages.iter().map(f).collect::<Vec<_>>());
        StageSummary {
            assembly: pick(|s| s.assembly),
            qp: pick(|s| s.qp),
            generation: pick(|s| s.generation),
            verification: pick(|s| s.verification),
            evaluation: pick(|s| s.evaluation),
        }
    }
}

/// A series of replans.
#[derive(Debug, Clone, Serialize)]
pub struct ReplanBench {
    /// Task around which the requests vary.
    pub task: String,
    /// Whether each plan was warm-started from the previous one.
    pub warm: bool,
    /// Whole plan latency (ms).
    pub replan_ms: Summary,
    /// Stages (ms).
    pub stages: StageSummary,
    /// Latency of the first and last tenth of the series (ms, medians): equal when the cost
    /// of a replan does not depend on how many came before.
    pub first_tenth_median_ms: f64,
    /// See `first_tenth_median_ms`.
    pub last_tenth_median_ms: f64,
    /// QP rows and active rows (medians).
    pub rows_median: f64,
    /// Active rows at the solution (median).
    pub active_median: f64,
    /// Active-set iterations (median).
    pub iterations_median: f64,
    /// Grid-time evaluations (median).
    pub evaluations_median: f64,
    /// Plans that failed verification (target 0).
    pub failures: usize,
}

/// The seeded request sequence around a task: footholds moved by up to 2 cm in x and 0.9 cm
/// in y (so every step width stays within the robot's limits), and as current
/// state the start of that request's own nominal plan with the CoM velocity perturbed by up
/// to 1 cm/s (a state the robot could be in; a perturbed acceleration would move the CoP of
/// t = 0, which may leave the support and make the request a refusal instead of a plan).
pub fn replan_requests(
    robot: &Robot,
    skill: &Skill,
    task: Task,
    count: usize,
    seed: u64,
) -> Vec<PlanRequest> {
    requests_around(skill, task.footholds(robot), count, seed)
}

/// Name of the turning series of [`turning_requests`].
pub const TURNING_SERIES: &str = "task2-turning";

/// The requests of [`replan_requests`] around a turning Task 2 (issue 16): the next foot
/// turned by 10 degrees to the left (a step of the inner foot), and each whole request
/// (footholds and state) turned by 0.6 rad about the vertical axis, so that the support
/// foot has a heading too.
pub fn turning_requests(robot: &Robot, skill: &Skill, count: usize, seed: u64) -> Vec<PlanRequest> {
    let mut f = Task::Task2.footholds(robot);
    f.yaw[2] = 10f64.to_radians();
    // Perturbed in the task's own frame (so every step stays within reach), then turned.
    let angle: f64 = 0.6;
    let (s, c) = angle.sin_cos();
    let turn = |x: f64, y: f64| (c * x - s * y, s * x + c * y);
    requests_around(skill, f, count, seed)
        .into_iter()
        .map(|r| PlanRequest {
            footholds: r.footholds.rotated(angle, Vector3::zeros()),
            initial_state: r.initial_state.map(|mut e| {
                for k in [0, 3, 6] {
                    (e[k], e[k + 1]) = turn(e[k], e[k + 1]);
                }
                e
            }),
            com_heights_m: r.com_heights_m,
            next_step: r.next_step,
            state_at: None,
        })
        .collect()
}

/// The request sequence of [`replan_requests`] around `base`: `current` and `next` moved in
/// the world's x and y.
fn requests_around(
    skill: &Skill,
    base: crate::model::Footholds,
    count: usize,
    seed: u64,
) -> Vec<PlanRequest> {
    let mut rng = Rng::new(seed);
    (0..count)
        .map(|_| {
            let mut f = base;
            for p in [&mut f.current, &mut f.next] {
                *p += Vector3::new(
                    rng.uniform_in(-0.02, 0.02),
                    rng.uniform_in(-0.009, 0.009),
                    0.0,
                );
            }
            let initial_state = skill.plan(&PlanRequest::new(f)).ok().map(|p| {
                let mut s = p.eval(0.0);
                for k in 3..6 {
                    s[k] += rng.uniform_in(-0.01, 0.01);
                }
                s
            });
            PlanRequest {
                footholds: f,
                initial_state,
                com_heights_m: None,
                next_step: None,
                state_at: None,
            }
        })
        .collect()
}

/// Replay `requests` with one planner (warm) or a fresh planner per request (cold).
pub fn bench_replans(
    skill: &Arc<Skill>,
    task: Task,
    requests: &[PlanRequest],
    warm: bool,
) -> ReplanBench {
    bench_replans_with_progress(skill, task, requests, warm, &mut |_, _| {})
}

/// [`bench_replans`], calling `progress(done, total)` after every request.
pub fn bench_replans_with_progress(
    skill: &Arc<Skill>,
    task: Task,
    requests: &[PlanRequest],
    warm: bool,
    progress: &mut dyn FnMut(usize, usize),
) -> ReplanBench {
    let mut planner = skill.planner();
    planner.set_warm_start(warm);
    let mut total = Vec::with_capacity(requests.len());
    let mut stages = Vec::with_capacity(requests.len());
    let mut rows = Vec::new();
    let mut active = Vec::new();
    let mut iters = Vec::new();
    let mut evals = Vec::new();
    let mut failures = 0;
    for (k, req) in requests.iter().enumerate() {
        if k > 0 {
            progress(k, requests.len());
        }
        if !warm {
            planner.forget();
        }
        let t0 = Instant::now();
        let result = planner.plan(req);
        let ms = t0.elapsed().as_secs_f64() * 1e3;
        match result {
            Ok(plan) => {
                total.push(ms);
                stages.push(plan.report.timing_ms.stages);
                rows.push(plan.report.qp.rows as f64);
                active.push(plan.report.qp.active as f64);
                iters.push(plan.report.qp.iterations as f64);
                evals.push(plan.report.qp.evaluations as f64);
            }
            Err(PlanError::Unsafe { plan, .. }) | Err(PlanError::NotCapturable { plan, .. }) => {
                failures += 1;
                total.push(ms);
                stages.push(plan.report.timing_ms.stages);
            }
            Err(_) => failures += 1,
        }
    }
    progress(requests.len(), requests.len());
    let tenth = (total.len() / 10).max(1);
    ReplanBench {
        task: task.name().into(),
        warm,
        replan_ms: Summary::of(&total),
        stages: StageSummary::of(&stages),
        first_tenth_median_ms: Summary::of(&total[..tenth.min(total.len())]).median,
        last_tenth_median_ms: Summary::of(&total[total.len().saturating_sub(tenth)..]).median,
        rows_median: Summary::of(&rows).median,
        active_median: Summary::of(&active).median,
        iterations_median: Summary::of(&iters).median,
        evaluations_median: Summary::of(&evals).median,
        failures,
    }
}

/// A control loop's series of replans: one planner and one plan, every replan into the same
/// plan ([`Planner::plan_into`](crate::plan::Planner::plan_into)), as a 1 kHz loop would run
/// them.
#[derive(Debug, Clone, Serialize)]
pub struct LoopBench {
    /// Task around which the requests vary.
    pub task: String,
    /// Replans timed.
    pub replans: usize,
    /// Whole replan latency (ms), every replan including the first.
    pub replan_ms: Summary,
    /// Heap allocations per replan after the first (mean over the series; target 0), when
    /// the caller counts them (`None` otherwise).
    pub allocations_per_replan: Option<f64>,
    /// The most allocations of one replan after the first.
    pub allocations_max: Option<u64>,
    /// Allocations of the first replan (it sizes the plan's buffers).
    pub allocations_first: Option<u64>,
    /// Plans that failed verification (target 0).
    pub failures: usize,
}

/// Replay `requests` as a control loop would: one warm planner, one plan reused by every
/// replan. `allocations`, if given, reads a count of heap allocations (the program's
/// counting allocator; the library has none of its own) before and after each replan.
pub fn bench_control_loop(
    skill: &Arc<Skill>,
    task: Task,
    requests: &[PlanRequest],
    allocations: Option<&dyn Fn() -> u64>,
) -> LoopBench {
    let mut planner = skill.planner();
    let mut times = Vec::with_capacity(requests.len());
    let mut counts = Vec::with_capacity(requests.len());
    let mut failures = 0;
    let mut plan: Option<crate::plan::Plan> = None;
    for req in requests {
        let a0 = allocations.map(|f| f());
        let t0 = Instant::now();
        let ok = match &mut plan {
            Some(p) => planner.plan_into(req, p).is_ok(),
            None => match planner.plan(req) {
                Ok(p) => {
                    plan = Some(p);
                    true
                }
                Err(PlanError::Unsafe { plan: p, .. })
                | Err(PlanError::NotCapturable { plan: p, .. }) => {
                    plan = Some(*p);
                    false
                }
                Err(_) => false,
            },
        };
        let ms = t0.elapsed().as_secs_f64() * 1e3;
        if let (Some(f), Some(a0)) = (allocations, a0) {
            counts.push(f() - a0);
        }
        times.push(ms);
        if !ok {
            failures += 1;
        }
    }
    let later = counts.get(1..).unwrap_or(&[]);
    LoopBench {
        task: task.name().into(),
        replans: requests.len(),
        replan_ms: Summary::of(&times),
        allocations_per_replan: allocations
            .map(|_| later.iter().sum::<u64>() as f64 / later.len().max(1) as f64),
        allocations_max: allocations.map(|_| later.iter().copied().max().unwrap_or(0)),
        allocations_first: counts.first().copied(),
        failures,
    }
}

/// Learning time (ms) over `repeats` learns, whole and split into its stages.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct LearnBench {
    /// GMM + GMR + all per-skill precomputation (ms).
    pub whole: Summary,
    /// GMM by EM and the GMR reference (ms).
    pub gmm_gmr: Summary,
    /// Per-skill precomputation: kernel basis, Hessian and its factorisation, basis and
    /// phase tables (ms).
    pub precompute: Summary,
}

/// Learning time (ms) over `repeats` learns.
pub fn bench_learn(
    robot: &Robot,
    demos: &DemoSet,
    config: &LearnConfig,
    repeats: usize,
) -> Result<(LearnBench, Skill), Error> {
    let mut times = Vec::with_capacity(repeats);
    let mut gmr = Vec::with_capacity(repeats);
    let mut pre = Vec::with_capacity(repeats);
    let mut last = None;
    for _ in 0..repeats.max(1) {
        let t0 = Instant::now();
        let skill = Skill::learn(robot, demos, robot, config, &Formulation::safegait())?;
        let ms = t0.elapsed().as_secs_f64() * 1e3;
        times.push(ms);
        gmr.push(skill.gmm_gmr_ms());
        pre.push(skill.learn_ms() - skill.gmm_gmr_ms());
        last = Some(skill);
    }
    let skill = last.ok_or_else(|| crate::learn::LearnError::Unusable("no learn ran".into()))?;
    Ok((
        LearnBench {
            whole: Summary::of(&times),
            gmm_gmr: Summary::of(&gmr),
            precompute: Summary::of(&pre),
        },
        skill,
    ))
}

/// The fast path against the straightforward path (every row at every time, solved cold;
/// see [`crate::apps::straightforward`]) on the same requests.
#[derive(Debug, Clone, Serialize)]
pub struct StraightforwardBench {
    /// Requests compared.
    pub requests: usize,
    /// Straightforward path latency (ms).
    pub straightforward_ms: Summary,
    /// Rows the straightforward QP holds.
    pub rows: usize,
    /// Largest CoM position difference between the paths over all requests (m).
    pub max_position_difference_m: f64,
    /// Requests whose active rows differ between the paths (target 0).
    pub active_set_mismatches: usize,
}

/// Compare warm-started fast plans with the straightforward path on `requests`.
pub fn bench_straightforward(skill: &Arc<Skill>, requests: &[PlanRequest]) -> StraightforwardBench {
    let settings = PlannerSettings::default();
    let mut planner = skill.planner_with(settings.clone());
    let mut times = Vec::new();
    let mut max_diff: f64 = 0.0;
    let mut mismatches = 0;
    let mut rows = 0;
    for req in requests {
        let Ok(plan) = planner.plan(req) else {
            mismatches += 1;
            continue;
        };
        let t0 = Instant::now();
        let reference = straightforward::solve(skill, req, &settings, Solver::ActiveSet, 1e-8);
        let ms = t0.elapsed().as_secs_f64() * 1e3;
        let Ok(reference) = reference else {
            mismatches += 1;
            continue;
        };
        times.push(ms);
        rows = reference.rows;
        let active =
            straightforward::active_labels(skill, req, &settings, plan.coefficients(), 1e-8)
                .unwrap_or_default();
        let c = straightforward::compare(skill, plan.coefficients(), &active, &reference);
        max_diff = max_diff.max(c.max_position_difference_m);
        if !c.missing.is_empty() || !c.extra.is_empty() {
            mismatches += 1;
        }
    }
    StraightforwardBench {
        requests: requests.len(),
        straightforward_ms: Summary::of(&times),
        rows,
        max_position_difference_m: max_diff,
        active_set_mismatches: mismatches,
    }
}

/// One point of the scaling study.
#[derive(Debug, Clone, Serialize)]
pub struct ScalingPoint {
    /// Reference-grid spacing (s).
    pub reference_dt_s: f64,
    /// Reference grid points.
    pub grid_points: usize,
    /// Demonstrations.
    pub demonstrations: usize,
    /// QP variables (3 x basis rank).
    pub variables: usize,
    /// Learning (ms).
    pub learn_ms: Summary,
    /// Warm replans of Task 2 (ms).
    pub replan_ms: Summary,
    /// Memory held by the skill (bytes).
    pub skill_bytes: usize,
}

/// Least-squares slope of `log y` against `log x`: the growth exponent.
pub fn growth_exponent(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len().min(y.len()) as f64;
    if n < 2.0 {
        return f64::NAN;
    }
    let lx: Vec<f64> = x.iter().map(|v| v.ln()).collect();
    let ly: Vec<f64> = y.iter().map(|v| v.ln()).collect();
    let mx = lx.iter().sum::<f64>() / n;
    let my = ly.iter().sum::<f64>() / n;
    let sxy: f64 = lx.iter().zip(&ly).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = lx.iter().map(|a| (a - mx) * (a - mx)).sum();
    sxy / sxx
}

/// The scaling study: reference grids of 57, 113, 225 points with 4 demonstrations, and
/// 4, 16, 64 demonstrations on the default grid.
pub fn bench_scaling(
    robot: &Robot,
    replans: usize,
    learn_repeats: usize,
) -> Result<Vec<ScalingPoint>, Error> {
    let mut out = Vec::new();
    let mut cases: Vec<(f64, usize)> = [0.025, 0.0125, 0.00625].iter().map(|&dt| (dt, 4)).collect();
    cases.extend([(0.025, 16), (0.025, 64)]);
    for (dt, count) in cases {
        let demos = if count == 4 && robot.name == "walker2" {
            crate::demos::default_walker2_set()?
        } else {
            let mut cfg = PreviewConfig::for_robot(robot);
            cfg.count = count;
            generate(&cfg)?
        };
        let config = LearnConfig {
            reference_dt_s: dt,
            ..LearnConfig::default()
        };
        let (learn, skill) = bench_learn(robot, &demos, &config, learn_repeats)?;
        let requests = replan_requests(robot, &skill, Task::Task2, replans, 7);
        let skill = Arc::new(skill);
        let replan = bench_replans(&skill, Task::Task2, &requests, true);
        out.push(ScalingPoint {
            reference_dt_s: dt,
            grid_points: skill.grid_times().len(),
            demonstrations: count,
            variables: skill.variables(),
            learn_ms: learn.whole,
            replan_ms: replan.replan_ms,
            skill_bytes: skill.memory_bytes(),
        });
    }
    Ok(out)
}

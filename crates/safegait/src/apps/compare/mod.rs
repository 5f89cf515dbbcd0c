//! `safegait compare`: every method on one task, judged by [`evaluate`], timed, and set
//! beside the paper's Tables III-V; the paper's claims checked on the numbers.

//!
//! - this file: what is run and what it gives (`compare`);
//! - `claims.rs`: the paper's claims judged on the numbers;
//! - `render.rs`: the JSON, Markdown and CSV of `safegait compare`;
//! - `plots.rs`: the paper's Figs. 10 and 11 for every method;
//! - the paper's own numbers come from [`crate::apps::paper`] (`data/paper.toml`).

mod claims;
mod plots;
mod render;

use std::sync::Arc;
use std::time::Instant;

use serde::Serialize;

use crate::apps::bench::{Summary, bench_replans};
pub use crate::apps::paper::{PaperNumbers, paper_numbers};
use crate::baselines::evaluate::{Evaluation, evaluate};
use crate::baselines::lmpc::{Lmpc, LmpcConfig};
use crate::baselines::lqr_dcm::LqrDcm;
use crate::baselines::mpc::{QpSettings, RowStrategy};
use crate::baselines::nmpc::{Nmpc, NmpcConfig};
use crate::baselines::{BaselineError, Method};
use crate::learn::skill::{Formulation, Skill};
use crate::model::footholds::{Footholds, Task};
use crate::model::robot::Robot;
use crate::plan::{Generator, LcKmp, SolveStats, Trajectory};
use crate::plan::{PlanError, PlanRequest};

pub use plots::method_color;

/// A length in metres as the tables print it.
fn f4(v: f64) -> String {
    format!("{v:.4}")
}

/// What to run.
#[derive(Debug, Clone, PartialEq)]
pub struct CompareConfig {
    /// Timed runs per method (median and min-max are reported; at least 20 for the tables).
    pub runs: usize,
    /// How the MPC baselines put rows into their QPs (the optimum is the same).
    pub row_strategy: RowStrategy,
}

impl Default for CompareConfig {
    fn default() -> Self {
        CompareConfig {
            runs: 20,
            row_strategy: RowStrategy::Lazy,
        }
    }
}

/// LC-KMP with the paper's formulation as written (rows at the reference times only, eq.
/// 31; `safegait plan --formulation paper`), timed beside the project's default, to show
/// what enforcing every row on the 1 ms grid costs. Not a method of the tables.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PaperFormulationTiming {
    /// Time per plan (the call returns the plan inside an `Unsafe` error when it fails the
    /// dense verification; the work is the same).
    pub time_ms: Option<TimingStats>,
    /// Whether its plan passes the planner's 1 ms verification.
    pub verified: bool,
    /// Its largest row violation on the 1 ms grid (row units).
    pub violation_max_dense: f64,
    /// Zero-step capturability by the common judge.
    pub zero_step_capturable: Option<bool>,
}

/// Wall-clock time per plan over the timed runs (ms).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TimingStats {
    /// Median.
    pub median: f64,
    /// Fastest run.
    pub min: f64,
    /// Slowest run.
    pub max: f64,
    /// Number of runs.
    pub runs: usize,
}

impl TimingStats {
    /// From a [`Summary`] of `safegait bench` (`None` when empty).
    pub fn from_summary(s: &Summary) -> Option<Self> {
        (s.n > 0).then_some(TimingStats {
            median: s.median,
            min: s.min,
            max: s.max,
            runs: s.n,
        })
    }

    /// The statistics of `safegait bench` ([`Summary::of`]: nearest-rank median) of a
    /// sample of times (ms).
    fn of(ms: Vec<f64>) -> Option<Self> {
        Self::from_summary(&Summary::of(&ms))
    }
}

/// One method's result on the task.
#[derive(Debug, Clone)]
pub struct MethodResult {
    /// The method.
    pub method: Method,
    /// The measurements, unless the method failed.
    pub evaluation: Option<Evaluation>,
    /// Why the method failed, if it did.
    pub error: Option<String>,
    /// Time per plan.
    pub timing: Option<TimingStats>,
    /// Solver counters (of the first run).
    pub stats: SolveStats,
    /// The trajectory (world frame).
    pub trajectory: Option<Arc<dyn Trajectory>>,
    /// The paper's numbers.
    pub paper: PaperNumbers,
}

impl MethodResult {
    /// True when the method produced a trajectory that passes the safety check.
    pub fn is_safe(&self) -> bool {
        self.evaluation
            .is_some_and(|e| e.safety.zero_step_capturable)
    }
}

/// A verdict on one of the paper's claims.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// Our numbers agree with the claim.
    Holds,
    /// Our numbers contradict it.
    DoesNotHold,
    /// A method needed for the claim failed.
    Undetermined,
}

impl Verdict {
    /// Text for the tables.
    pub fn text(self) -> &'static str {
        match self {
            Verdict::Holds => "holds",
            Verdict::DoesNotHold => "does not hold",
            Verdict::Undetermined => "undetermined",
        }
    }
}

/// One of the paper's claims with our verdict.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Claim {
    /// Short identifier.
    pub id: &'static str,
    /// The claim as the paper makes it.
    pub statement: &'static str,
    /// Our verdict.
    pub verdict: Verdict,
    /// The numbers behind it.
    pub evidence: String,
}

/// The whole comparison on one task.
#[derive(Debug, Clone)]
pub struct Comparison {
    /// The task.
    pub task: Task,
    /// The robot.
    pub robot: Robot,
    /// The footholds.
    pub footholds: Footholds,
    /// One result per method, in [`Method::ALL`] order.
    pub results: Vec<MethodResult>,
    /// LC-KMP learning time (ms), once per skill, not part of the time per plan.
    pub lc_kmp_learn_ms: f64,
    /// Timed runs per method.
    pub runs: usize,
    /// Row strategy of the MPC baselines.
    pub row_strategy: RowStrategy,
    /// LC-KMP with the paper's formulation, for reference.
    pub lc_kmp_paper_formulation: Option<PaperFormulationTiming>,
    /// LC-KMP warm-started: one `Planner` replanning the same request (ms). The tables and
    /// the claims use the cold time ([`MethodResult::timing`]); this is its lower bound.
    pub lc_kmp_warm: Option<TimingStats>,
    /// Where LC-KMP's cold time goes (medians over the runs, ms).
    pub lc_kmp_stages_ms: Option<LcKmpStages>,
}

/// Medians of the stages of LC-KMP's cold plans ([`crate::plan::StageTiming`], ms).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LcKmpStages {
    /// Request checks, desired points, linear term, compiled rows.
    pub assembly: f64,
    /// Inside the QP solver.
    pub qp: f64,
    /// Lazy row generation.
    pub generation: f64,
    /// Dense (1 ms) verification of every row — work the baselines do not do.
    pub verification: f64,
    /// Sampling at 1 kHz and the report — work the baselines do not do.
    pub evaluation: f64,
}

/// Run every method on `task` for Walker2 (the paper's robot and tasks).
pub fn compare(task: Task, config: &CompareConfig) -> Result<Comparison, BaselineError> {
    compare_with_progress(task, config, &mut |_, _| {})
}

/// [`compare`], calling `progress(done, total)` after every timed run (and once the warm
/// series is done).
pub fn compare_with_progress(
    task: Task,
    config: &CompareConfig,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Comparison, BaselineError> {
    let robot = Robot::walker2();
    let footholds = task.footholds(&robot);
    let request = PlanRequest::new(footholds);
    let runs = config.runs.max(1);

    // LC-KMP: learned once, like the baselines' footstep-independent precomputation.
    let demos = crate::demos::default_walker2_set()?;
    let skill = Skill::builder(robot.clone()).demos(demos.clone()).learn()?;
    let lc_kmp_learn_ms = skill.learn_ms();

    let paper_skill = Skill::builder(robot.clone())
        .demos(demos)
        .formulation(Formulation::paper())
        .learn()?;
    let paper_plan = match paper_skill.plan(&request) {
        Ok(p) => Some(p),
        Err(PlanError::Unsafe { plan, .. }) => Some(*plan),
        Err(_) => None,
    };
    let mut paper_formulation = paper_plan.map(|p| PaperFormulationTiming {
        time_ms: None,
        verified: p.report.verified,
        violation_max_dense: p.report.violation_max_dense,
        zero_step_capturable: Some(evaluate(&robot, &footholds, &p).safety.zero_step_capturable),
    });

    let qp = QpSettings {
        strategy: config.row_strategy,
        ..QpSettings::default()
    };
    let vanilla = Lmpc::new(
        &robot,
        LmpcConfig {
            qp: qp.clone(),
            ..LmpcConfig::vanilla()
        },
    )?;
    let safe = Lmpc::new(
        &robot,
        LmpcConfig {
            qp: qp.clone(),
            ..LmpcConfig::safe()
        },
    )?;
    let nmpc = Nmpc::new(
        &robot,
        NmpcConfig {
            qp,
            ..NmpcConfig::default()
        },
    )?;
    let lqr = LqrDcm::standard(&robot)?;

    let mut results = Vec::new();
    for method in Method::ALL {
        let paper = paper_numbers(method, task);
        let first: Result<(Arc<dyn Trajectory>, SolveStats), String> = match method {
            Method::LcKmp => LcKmp::new(Arc::clone(&skill))
                .plan(&request)
                .map(|g| (g.trajectory, g.stats))
                .map_err(|e| e.to_string()),
            Method::NmpcSqp => nmpc
                .solve(&request)
                .and_then(|s| {
                    let (qp, nl) = nmpc.kkt(&request, &s)?;
                    let stats = SolveStats {
                        variables: s.u.len(),
                        candidate_rows: s.last_rows.len(),
                        rows_in_qp: s.last_qp.rows_in_qp,
                        equalities: s.equalities.len(),
                        active: s.last_qp.active.len(),
                        qp_solves: s.iterations,
                        qp_iterations: s.qp_iterations,
                        sqp_iterations: Some(s.iterations),
                        kkt_final_qp: Some(qp.max()),
                        kkt_nonlinear: Some(nl.max()),
                    };
                    Ok((Arc::new(s.trajectory) as Arc<dyn Trajectory>, stats))
                })
                .map_err(|e| e.to_string()),
            other => {
                let g: &dyn Generator = match other {
                    Method::VanillaLmpc => &vanilla,
                    Method::LmpcSafe => &safe,
                    _ => &lqr,
                };
                g.plan(&request)
                    .map(|p| (p.trajectory, p.stats))
                    .map_err(|e| e.to_string())
            }
        };
        let result = match first {
            Ok((trajectory, stats)) => MethodResult {
                method,
                evaluation: Some(evaluate(&robot, &footholds, trajectory.as_ref())),
                error: None,
                timing: None,
                stats,
                trajectory: Some(trajectory),
                paper,
            },
            Err(e) => MethodResult {
                method,
                evaluation: None,
                error: Some(e),
                timing: None,
                stats: SolveStats::default(),
                trajectory: None,
                paper,
            },
        };
        results.push(result);
    }

    // Timing: the methods take turns within every run, so that a change of machine load
    // affects all of them alike. LC-KMP is timed by the library code of `safegait bench`
    // ([`bench_replans`]): a cold replan (a fresh `Planner`, no warm start) per run, the same
    // situation as the baselines, which build their QP from scratch at every plan.
    let mut ms: Vec<Vec<f64>> = vec![Vec::with_capacity(runs); results.len()];
    let mut paper_ms = Vec::with_capacity(runs);
    let mut lc_stages: Vec<[f64; 5]> = Vec::with_capacity(runs);
    let one = std::slice::from_ref(&request);
    for run in 0..runs {
        progress(run, runs + 1);
        if paper_formulation.is_some() {
            // The paper's formulation fails the 1 ms verification; `bench_replans` still
            // times the plan (it counts it as a failure).
            let b = bench_replans(&paper_skill, task, one, false);
            if b.replan_ms.n == 1 {
                paper_ms.push(b.replan_ms.median);
            }
        }
        for (i, r) in results.iter().enumerate() {
            if r.evaluation.is_none() {
                continue;
            }
            if r.method == Method::LcKmp {
                let b = bench_replans(&skill, task, one, false);
                if b.failures == 0 && b.replan_ms.n == 1 {
                    ms[i].push(b.replan_ms.median);
                    let st = &b.stages;
                    lc_stages.push([
                        st.assembly.median,
                        st.qp.median,
                        st.generation.median,
                        st.verification.median,
                        st.evaluation.median,
                    ]);
                }
                continue;
            }
            let start = Instant::now();
            let ok = match r.method {
                Method::VanillaLmpc => vanilla.plan(&request).is_ok(),
                Method::LmpcSafe => safe.plan(&request).is_ok(),
                Method::NmpcSqp => nmpc.plan(&request).is_ok(),
                Method::LqrDcm => lqr.plan(&request).is_ok(),
                Method::LcKmp => false,
            };
            if ok {
                ms[i].push(start.elapsed().as_secs_f64() * 1e3);
            }
        }
    }
    for (r, m) in results.iter_mut().zip(ms) {
        if m.len() == runs {
            r.timing = TimingStats::of(m);
        }
    }
    if let Some(p) = paper_formulation.as_mut() {
        p.time_ms = TimingStats::of(paper_ms);
    }
    let lc_ok = results
        .iter()
        .any(|r| r.method == Method::LcKmp && r.evaluation.is_some());
    // Warm: one Planner replans the same request `runs` times, warm-started from the
    // previous plan's active rows (`safegait bench`'s warm series; the first plan is cold).
    progress(runs, runs + 1);
    let lc_kmp_warm = if lc_ok {
        let warm = bench_replans(&skill, task, &vec![request.clone(); runs], true);
        (warm.failures == 0)
            .then(|| TimingStats::from_summary(&warm.replan_ms))
            .flatten()
    } else {
        None
    };
    let lc_kmp_stages_ms = (lc_stages.len() == runs).then(|| {
        let med = |j: usize| {
            TimingStats::of(lc_stages.iter().map(|s| s[j]).collect())
                .map(|t| t.median)
                .unwrap_or(f64::NAN)
        };
        LcKmpStages {
            assembly: med(0),
            qp: med(1),
            generation: med(2),
            verification: med(3),
            evaluation: med(4),
        }
    });
    progress(runs + 1, runs + 1);
    Ok(Comparison {
        task,
        robot,
        footholds,
        results,
        lc_kmp_learn_ms,
        runs,
        row_strategy: config.row_strategy,
        lc_kmp_paper_formulation: paper_formulation,
        lc_kmp_warm,
        lc_kmp_stages_ms,
    })
}

impl Comparison {
    /// The result of a method.
    pub fn get(&self, m: Method) -> Option<&MethodResult> {
        self.results.iter().find(|r| r.method == m)
    }

    fn lc_median(&self) -> Option<f64> {
        self.get(Method::LcKmp)?.timing.map(|t| t.median)
    }

    /// Median time of `m` over LC-KMP's.
    pub fn time_ratio(&self, m: Method) -> Option<f64> {
        let lc = self.lc_median()?;
        Some(self.get(m)?.timing?.median / lc)
    }
}

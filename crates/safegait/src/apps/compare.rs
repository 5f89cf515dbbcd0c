//! `safegait compare`: every method on one task, judged by [`evaluate`], timed, and set
//! beside the paper's Tables III-V; the paper's claims checked on the numbers.

use std::fmt::Write as _;
use std::sync::Arc;
use std::time::Instant;

use serde::Serialize;
use serde_json::{Value, json};

use crate::apps::bench::{Summary, bench_replans};
use crate::apps::report::figure::{Dash, Figure, Panel, Stroke};
use crate::apps::report::style::{self, opaque};
use crate::baselines::evaluate::{Evaluation, dcm_series, evaluate};
use crate::baselines::lmpc::{Lmpc, LmpcConfig};
use crate::baselines::lqr_dcm::LqrDcm;
use crate::baselines::mpc::{QpSettings, RowStrategy};
use crate::baselines::nmpc::{Nmpc, NmpcConfig};
use crate::baselines::{BaselineError, Method};
use crate::constraints::Phase;
use crate::learn::skill::{Formulation, LearnConfig, Skill};
use crate::model::footholds::{Footholds, Task};
use crate::model::robot::Robot;
use crate::plan::{Generator, LcKmp, SolveStats, Trajectory};
use crate::plan::{PlanError, PlanRequest};
use plotters::style::RGBColor;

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

/// The paper's numbers for one method and task (Tables III-V), where it gives them.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PaperNumbers {
    /// Safety column of Table V.
    pub safety: Option<bool>,
    /// Table III: maximal absolute DCM error `[x, y]` at the second step (m).
    pub dcm_max_m: Option<[f64; 2]>,
    /// Table IV: average absolute DCM error `[x, y]` (m).
    pub dcm_mean_m: Option<[f64; 2]>,
    /// Table V: time cost (s), mean and +- spread (MATLAB quadprog).
    pub time_s: Option<[f64; 2]>,
}

/// The paper's numbers (Section VII-C). LQR-DCM [30] appears only in Section VII-E2 (COMAN
/// simulations), without numbers. Note: Table IV's NMPC row equals Table III's "Ours" row
/// digit for digit, most likely a copy error in the paper; it is reproduced as printed.
pub fn paper_numbers(method: Method, task: Task) -> PaperNumbers {
    let t1 = task == Task::Task1;
    let pick = |a: [f64; 2], b: [f64; 2]| Some(if t1 { a } else { b });
    match method {
        Method::VanillaLmpc => PaperNumbers {
            safety: Some(false),
            dcm_max_m: None,
            dcm_mean_m: None,
            time_s: pick([0.34, 0.04], [0.36, 0.04]),
        },
        Method::LmpcSafe => PaperNumbers {
            safety: Some(true),
            dcm_max_m: pick([0.0405, 0.0257], [0.0446, 0.0242]),
            dcm_mean_m: pick([0.0210, 0.0153], [0.0245, 0.0140]),
            time_s: pick([2.40, 1.32], [2.67, 1.53]),
        },
        Method::NmpcSqp => PaperNumbers {
            safety: Some(true),
            dcm_max_m: pick([0.0373, 0.0412], [0.0454, 0.0403]),
            dcm_mean_m: pick([0.0180, 0.0170], [0.0219, 0.0167]),
            time_s: pick([0.96, 0.73], [1.08, 0.76]),
        },
        Method::LcKmp => PaperNumbers {
            safety: Some(true),
            dcm_max_m: pick([0.0180, 0.0170], [0.0219, 0.0167]),
            dcm_mean_m: pick([0.0179, 0.0099], [0.0169, 0.0095]),
            time_s: pick([0.38, 0.03], [0.43, 0.03]),
        },
        Method::LqrDcm => PaperNumbers {
            safety: None,
            dcm_max_m: None,
            dcm_mean_m: None,
            time_s: None,
        },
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
    let robot = Robot::walker2();
    let footholds = task.footholds(&robot);
    let request = PlanRequest::new(footholds);
    let runs = config.runs.max(1);

    // LC-KMP: learned once, like the baselines' footstep-independent precomputation.
    let demos = crate::demos::default_walker2_set()?;
    let skill = Arc::new(Skill::learn(
        &robot,
        &demos,
        &robot,
        &LearnConfig::default(),
        &Formulation::safegait(),
    )?);
    let lc_kmp_learn_ms = skill.learn_ms();

    let paper_skill = Arc::new(Skill::learn(
        &robot,
        &demos,
        &robot,
        &LearnConfig::default(),
        &Formulation::paper(),
    )?);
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
    for _ in 0..runs {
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

const STATEMENT1: &str = "The vanilla LMPC [43] violates zero-step capturability at the second step; LMPC [9], NMPC [44] and LC-KMP obey it (Fig. 11, Table V)";

fn f4(v: f64) -> String {
    format!("{v:.4}")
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

    /// The paper's claims with our verdicts.
    pub fn claims(&self) -> Vec<Claim> {
        let mut out = Vec::new();
        // 1. Vanilla LMPC violates zero-step capturability.
        let c1 = match self.get(Method::VanillaLmpc).and_then(|r| r.evaluation) {
            Some(e) => {
                let s = e.safety;
                Claim {
                    id: "vanilla_violates_zero_step",
                    statement: STATEMENT1,
                    verdict: if s.zero_step_capturable {
                        Verdict::DoesNotHold
                    } else {
                        Verdict::Holds
                    },
                    evidence: if s.zero_step_capturable {
                        format!(
                            "vanilla LMPC keeps the true DCM inside the next foot over the 2nd SS (smallest margin {:.4} m, {} at t = {:.3} s)",
                            s.min_margin_m, s.worst_axis, s.worst_at_s
                        )
                    } else {
                        format!(
                            "vanilla LMPC's true DCM leaves the next foot by {:.4} m ({} at t = {:.3} s)",
                            s.worst_violation_m, s.worst_axis, s.worst_at_s
                        )
                    },
                }
            }
            None => Claim {
                id: "vanilla_violates_zero_step",
                statement: STATEMENT1,
                verdict: Verdict::Undetermined,
                evidence: "the vanilla LMPC failed".into(),
            },
        };
        let mut c1 = c1;
        let others: Vec<String> = [Method::LmpcSafe, Method::NmpcSqp, Method::LcKmp]
            .iter()
            .filter_map(|&m| self.get(m))
            .filter(|r| r.evaluation.is_some() && !r.is_safe())
            .map(|r| r.method.label().to_string())
            .collect();
        if others.is_empty() {
            c1.evidence
                .push_str("; LMPC [9], NMPC [44] and LC-KMP all pass the same check");
        } else {
            let _ = write!(
                c1.evidence,
                "; also violating it: {} (the paper says only the vanilla LMPC does)",
                others.join(", ")
            );
        }
        out.push(c1);

        // 2. LC-KMP has the smallest DCM errors (Tables III, IV: vs LMPC [9] and NMPC [44]).
        let statement2 = "LC-KMP has the smallest maximal and average DCM errors at the second step in both tasks (Tables III, IV; vs LMPC [9] and NMPC [44])";
        let lc = self.get(Method::LcKmp).and_then(|r| r.evaluation);
        let rivals: Vec<(Method, Option<Evaluation>)> = [Method::LmpcSafe, Method::NmpcSqp]
            .iter()
            .map(|&m| (m, self.get(m).and_then(|r| r.evaluation)))
            .collect();
        let c2 = match lc {
            Some(lc) if rivals.iter().all(|(_, e)| e.is_some()) => {
                let mut wins = 0;
                let mut total = 0;
                let mut lost = Vec::new();
                let ours = [
                    lc.dcm_error_second_step_m.max,
                    lc.dcm_error_second_step_m.mean,
                ];
                for (m, e) in &rivals {
                    let Some(e) = e else { continue };
                    let theirs = [
                        e.dcm_error_second_step_m.max,
                        e.dcm_error_second_step_m.mean,
                    ];
                    for (s, stat) in ["max", "mean"].iter().enumerate() {
                        for (a, axis) in ["x", "y"].iter().enumerate() {
                            total += 1;
                            if ours[s][a] < theirs[s][a] {
                                wins += 1;
                            } else {
                                lost.push(format!(
                                    "{stat} {axis}: {} {} <= LC-KMP {}",
                                    m.label(),
                                    f4(theirs[s][a]),
                                    f4(ours[s][a])
                                ));
                            }
                        }
                    }
                }
                let verdict = if wins == total {
                    Verdict::Holds
                } else {
                    Verdict::DoesNotHold
                };
                let mut evidence = format!(
                    "LC-KMP smaller in {wins} of {total} comparisons (max x {} y {}, mean x {} y {} m)",
                    f4(ours[0][0]),
                    f4(ours[0][1]),
                    f4(ours[1][0]),
                    f4(ours[1][1])
                );
                if !lost.is_empty() {
                    let _ = write!(evidence, "; not smaller: {}", lost.join("; "));
                }
                if let Some(e) = self.get(Method::LqrDcm).and_then(|r| r.evaluation) {
                    let d = e.dcm_error_second_step_m;
                    let _ = write!(
                        evidence,
                        "; outside the paper's tables, LQR-DCM [30]: max x {} y {}, mean x {} y {} m",
                        f4(d.max[0]),
                        f4(d.max[1]),
                        f4(d.mean[0]),
                        f4(d.mean[1])
                    );
                }
                Claim {
                    id: "lc_kmp_smallest_dcm_errors",
                    statement: statement2,
                    verdict,
                    evidence,
                }
            }
            _ => Claim {
                id: "lc_kmp_smallest_dcm_errors",
                statement: statement2,
                verdict: Verdict::Undetermined,
                evidence: "a method failed".into(),
            },
        };
        out.push(c2);

        // 3. LC-KMP is the cheapest method with safety (Table V).
        let statement3 =
            "LC-KMP is the most efficient generator when safety constraints are included (Table V)";
        let timed_safe = |ms: &[Method]| -> Vec<(Method, f64)> {
            ms.iter()
                .filter_map(|&m| self.get(m))
                .filter(|r| r.is_safe())
                .filter_map(|r| r.timing.map(|t| (r.method, t.median)))
                .collect()
        };
        // The methods of Table V that impose safety constraints (the vanilla LMPC does not,
        // whether or not its trajectory happens to pass the check).
        let table_v = [Method::LmpcSafe, Method::NmpcSqp, Method::LcKmp];
        let c3 = match self.get(Method::LcKmp) {
            Some(r) if r.timing.is_some() && r.is_safe() => {
                let safe_v = timed_safe(&table_v);
                let lc = r.timing.map(|t| t.median).unwrap_or(f64::NAN);
                let faster: Vec<String> = safe_v
                    .iter()
                    .filter(|(m, t)| *m != Method::LcKmp && *t <= lc)
                    .map(|(m, t)| format!("{} {t:.2} ms", m.label()))
                    .collect();
                let list: Vec<String> = safe_v
                    .iter()
                    .map(|(m, t)| format!("{} {t:.2} ms", m.label()))
                    .collect();
                let verdict = if faster.is_empty() {
                    Verdict::Holds
                } else {
                    Verdict::DoesNotHold
                };
                let mut evidence = format!(
                    "median time per plan (LC-KMP cold) of the methods that impose safety and pass the check: {}",
                    list.join(", ")
                );
                if !faster.is_empty() {
                    let _ = write!(evidence, "; cheaper than LC-KMP: {}", faster.join(", "));
                }
                if let Some(w) = &self.lc_kmp_warm {
                    let beats: Vec<&str> = safe_v
                        .iter()
                        .filter(|(m, t)| *m != Method::LcKmp && *t <= w.median)
                        .map(|(m, _)| m.label())
                        .collect();
                    let _ = write!(
                        evidence,
                        "; LC-KMP warm-started {:.2} ms ({})",
                        w.median,
                        if beats.is_empty() {
                            "cheaper than every other safe method".to_string()
                        } else {
                            format!("still not cheaper than {}", beats.join(", "))
                        }
                    );
                }
                if let Some(v) = self.get(Method::VanillaLmpc).and_then(|r| r.timing) {
                    let _ = write!(
                        evidence,
                        "; the vanilla LMPC [43] (no safety constraints) takes {:.2} ms",
                        v.median
                    );
                }
                if let Some(l) = self.get(Method::LqrDcm) {
                    match (l.is_safe(), l.timing) {
                        (true, Some(t)) => {
                            let _ = write!(
                                evidence,
                                "; outside Table V, LQR-DCM [30] also passes the zero-step check at {:.2} ms ({}), though it bounds neither the CoP nor the final CoM",
                                t.median,
                                if t.median < lc {
                                    "cheaper than LC-KMP"
                                } else {
                                    "not cheaper than LC-KMP"
                                }
                            );
                        }
                        (false, _) => {
                            let _ = write!(
                                evidence,
                                "; LQR-DCM [30] (outside Table V) fails the zero-step check"
                            );
                        }
                        _ => {}
                    }
                }
                Claim {
                    id: "lc_kmp_cheapest_with_safety",
                    statement: statement3,
                    verdict,
                    evidence,
                }
            }
            Some(r) if r.evaluation.is_some() && !r.is_safe() => Claim {
                id: "lc_kmp_cheapest_with_safety",
                statement: statement3,
                verdict: Verdict::DoesNotHold,
                evidence: "LC-KMP itself fails the safety check".into(),
            },
            _ => Claim {
                id: "lc_kmp_cheapest_with_safety",
                statement: statement3,
                verdict: Verdict::Undetermined,
                evidence: "LC-KMP failed".into(),
            },
        };
        out.push(c3);
        out
    }

    /// The JSON object of `safegait compare --json`: one entry per method under its name.
    pub fn json(&self) -> Value {
        let mut obj = serde_json::Map::new();
        obj.insert("task".into(), json!(self.task.name()));
        obj.insert("robot".into(), json!(self.robot.name));
        let f = &self.footholds;
        obj.insert(
            "footholds".into(),
            json!({
                "previous": [f.previous.x, f.previous.y, f.previous.z],
                "current": [f.current.x, f.current.y, f.current.z],
                "next": [f.next.x, f.next.y, f.next.z],
                "support": f.support.name(),
            }),
        );
        obj.insert("horizon_s".into(), json!(2.0 * self.robot.step_time_s));
        obj.insert("interval_s".into(), json!(0.025));
        obj.insert("runs".into(), json!(self.runs));
        obj.insert("lc_kmp_learn_ms".into(), json!(self.lc_kmp_learn_ms));
        obj.insert("row_strategy".into(), json!(self.row_strategy));
        obj.insert(
            "lc_kmp_paper_formulation".into(),
            json!(self.lc_kmp_paper_formulation),
        );
        for r in &self.results {
            let mut m = serde_json::Map::new();
            m.insert("label".into(), json!(r.method.label()));
            m.insert("solver".into(), json!(r.method.solver()));
            m.insert("error".into(), json!(r.error));
            if let Some(e) = &r.evaluation {
                m.insert("safe".into(), json!(e.safety.zero_step_capturable));
                m.insert("safety".into(), json!(e.safety));
                m.insert(
                    "dcm_error_second_step_m".into(),
                    json!(e.dcm_error_second_step_m),
                );
                m.insert("desired_dcm_m".into(), json!(e.desired_dcm_m));
                m.insert("final_velocity_mps".into(), json!(e.final_velocity_mps));
                m.insert("final_com_offset_m".into(), json!(e.final_com_offset_m));
                m.insert(
                    "cop_outside_support_max_m".into(),
                    json!(e.cop_outside_support_max_m),
                );
                m.insert(
                    "omega_range_per_s".into(),
                    json!([e.omega_min, e.omega_max]),
                );
            }
            m.insert("time_ms".into(), json!(r.timing));
            m.insert(
                "time_ratio_to_lc_kmp".into(),
                json!(self.time_ratio(r.method)),
            );
            if r.method == Method::LcKmp {
                m.insert("time_mode".into(), json!("cold"));
                m.insert("time_warm_ms".into(), json!(self.lc_kmp_warm));
                m.insert("time_stages_ms".into(), json!(self.lc_kmp_stages_ms));
            }
            m.insert("stats".into(), json!(r.stats));
            m.insert("paper".into(), json!(r.paper));
            obj.insert(r.method.key().into(), Value::Object(m));
        }
        obj.insert("claims".into(), json!(self.claims()));
        Value::Object(obj)
    }

    /// The Markdown report: a table like Tables III-V with the paper's numbers beside ours,
    /// and the claims.
    pub fn markdown(&self) -> String {
        let mut s = String::new();
        let task_desc = match self.task {
            Task::Task1 => "flat, constant height 0.61 m, step length 0.15 m",
            Task::Task2 => "step lengths 0.25 then 0.20 m, step heights +0.07 then -0.07 m",
        };
        let _ = writeln!(
            s,
            "### {} ({task_desc}) — {}, horizon {:.2} s, interval 0.025 s, {} timed runs per method\n",
            self.task.name(),
            self.robot.name,
            2.0 * self.robot.step_time_s,
            self.runs
        );
        let _ = writeln!(
            s,
            "DCM errors `|xi - d^(i+1)|` over the second step [T, 2T] (m), ours (paper Tables III/IV); time per plan in ms (paper Table V in s, MATLAB quadprog).\n"
        );
        let _ = writeln!(
            s,
            "| Method | Solver | Safety: zero-step at 2nd step (paper) | worst violation (m) | max x | max y | mean x | mean y | time per plan (ms) median [min-max] | ratio to LC-KMP (paper) |"
        );
        let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|");
        let lc_paper = paper_numbers(Method::LcKmp, self.task).time_s;
        for r in &self.results {
            let p = r.paper;
            let paper_safe = match p.safety {
                Some(true) => " (yes)",
                Some(false) => " (no)",
                None => " (—)",
            };
            let cell = |ours: f64, paper: Option<f64>| match paper {
                Some(v) => format!("{} ({})", f4(ours), f4(v)),
                None => format!("{} (—)", f4(ours)),
            };
            let ratio_paper = match (p.time_s, lc_paper) {
                (Some(t), Some(l)) => format!("{:.2}", t[0] / l[0]),
                _ => "—".into(),
            };
            match &r.evaluation {
                Some(e) => {
                    let d = e.dcm_error_second_step_m;
                    let time = r
                        .timing
                        .map(|t| format!("{:.2} [{:.2}-{:.2}]", t.median, t.min, t.max))
                        .unwrap_or_else(|| "—".into());
                    let ratio = self
                        .time_ratio(r.method)
                        .map(|v| format!("{v:.2}"))
                        .unwrap_or_else(|| "—".into());
                    let paper_time = p
                        .time_s
                        .map(|t| format!("; {:.2} ± {:.2} s", t[0], t[1]))
                        .unwrap_or_default();
                    let _ = writeln!(
                        s,
                        "| {} | {} | {}{} | {:.2e} | {} | {} | {} | {} | {}{} | {} ({}) |",
                        r.method.label(),
                        r.method.solver(),
                        if e.safety.zero_step_capturable {
                            "yes"
                        } else {
                            "**no**"
                        },
                        paper_safe,
                        e.safety.worst_violation_m,
                        cell(d.max[0], p.dcm_max_m.map(|v| v[0])),
                        cell(d.max[1], p.dcm_max_m.map(|v| v[1])),
                        cell(d.mean[0], p.dcm_mean_m.map(|v| v[0])),
                        cell(d.mean[1], p.dcm_mean_m.map(|v| v[1])),
                        time,
                        paper_time,
                        ratio,
                        ratio_paper
                    );
                }
                None => {
                    let _ = writeln!(
                        s,
                        "| {} | {} | failed: {} | — | — | — | — | — | — | — ({ratio_paper}) |",
                        r.method.label(),
                        r.method.solver(),
                        r.error.as_deref().unwrap_or("?")
                    );
                }
            }
        }
        let _ = writeln!(
            s,
            "\nTime per plan: wall clock on this machine, every method's plan from the request to the trajectory, the methods taking turns within each run. LC-KMP is timed cold (a fresh `Planner` per plan, by `safegait::bench::bench_replans` as in `safegait bench`), like the baselines, which build and solve their QPs from scratch at every plan; its time includes the 1 ms verification of every row and the 1 kHz sampling, which the baselines do not do."
        );
        if let Some(st) = &self.lc_kmp_stages_ms {
            let _ = writeln!(
                s,
                "LC-KMP cold stages (medians, ms): assembly {:.3}, QP {:.3}, row generation {:.3}, 1 ms verification {:.3}, 1 kHz evaluation {:.3}.",
                st.assembly, st.qp, st.generation, st.verification, st.evaluation
            );
        }
        if let Some(w) = &self.lc_kmp_warm {
            let _ = writeln!(
                s,
                "LC-KMP warm-started (one `Planner` replanning the same request {} times; the first plan is cold): {:.2} ms [{:.2}-{:.2}], ratio of the cold time {:.2}.",
                w.runs,
                w.median,
                w.min,
                w.max,
                self.lc_median().map(|c| w.median / c).unwrap_or(f64::NAN)
            );
        }
        let _ = writeln!(
            s,
            "\nBeyond the tables (same judge for all): CoM speed and offset from `d^(i+1)` at 2T, implied CoP (eq. 7, true omega) outside the support, omega of eq. (8) over the plan.\n"
        );
        let _ = writeln!(
            s,
            "| Method | final speed (m/s) | final CoM offset (m) | CoP outside support (m) | omega range (1/s) | linearised eq. (26) violation (m) | QPs | GI iterations | rows in QP / candidates |"
        );
        let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|");
        for r in &self.results {
            if let Some(e) = &r.evaluation {
                let v = e.final_velocity_mps;
                let st = &r.stats;
                let _ = writeln!(
                    s,
                    "| {} | {:.2e} | {:.4} | {:.4} | {:.2}-{:.2} | {:.2e} | {} | {} | {} / {} |",
                    r.method.label(),
                    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt(),
                    e.final_com_offset_m,
                    e.cop_outside_support_max_m,
                    e.omega_min,
                    e.omega_max,
                    e.safety.linearized_violation_m,
                    st.qp_solves,
                    st.qp_iterations,
                    st.rows_in_qp,
                    st.candidate_rows
                );
            }
        }
        if let Some(p) = &self.lc_kmp_paper_formulation {
            let _ = writeln!(
                s,
                "\nFor reference, LC-KMP with the paper's formulation as written (rows at the 25 ms reference times only, eq. 31): {} per plan; 1 ms-grid verification {} (worst row violation {:.2e}); zero-step check {}.",
                p.time_ms
                    .map(|t| format!("{:.2} ms [{:.2}-{:.2}]", t.median, t.min, t.max))
                    .unwrap_or_else(|| "—".into()),
                if p.verified { "passed" } else { "failed" },
                p.violation_max_dense,
                match p.zero_step_capturable {
                    Some(true) => "passed",
                    Some(false) => "failed",
                    None => "—",
                }
            );
        }
        let _ = writeln!(
            s,
            "MPC rows entered the QPs {} (the optimum does not depend on it).",
            match self.row_strategy {
                RowStrategy::Lazy => "lazily, as LC-KMP's planner does",
                RowStrategy::All => "all at once",
            }
        );
        let _ = writeln!(s, "\nClaims ({}):\n", self.task.name());
        for c in self.claims() {
            let _ = writeln!(
                s,
                "- **{}** — {}: {}.",
                c.verdict.text(),
                c.statement,
                c.evidence
            );
        }
        s
    }

    /// `trajectories.csv`: t and, per method, the CoM and the true DCM on the 1 ms grid.
    pub fn trajectories_csv(&self) -> String {
        let mut s = String::from("t");
        let ok: Vec<&MethodResult> = self
            .results
            .iter()
            .filter(|r| r.trajectory.is_some())
            .collect();
        for r in &ok {
            for c in ["cx", "cy", "cz", "dcm_x", "dcm_y"] {
                let _ = write!(s, ",{}_{c}", r.method.key());
            }
        }
        s.push('\n');
        let cons = crate::constraints::Constraints::new(
            &self.robot,
            &self.footholds,
            crate::constraints::ConstraintSpec::paper(),
        );
        for t in crate::baselines::evaluate::dense_times(&self.robot) {
            let _ = write!(s, "{t:.3}");
            for r in &ok {
                if let Some(tr) = &r.trajectory {
                    let e = tr.eval(t);
                    let xi = crate::baselines::evaluate::true_dcm(&cons, t, &e);
                    let _ = write!(
                        s,
                        ",{:.9},{:.9},{:.9},{:.9},{:.9}",
                        e[0], e[1], e[2], xi[0], xi[1]
                    );
                }
            }
            s.push('\n');
        }
        s
    }

    /// Figures 10 (CoM of every method) and 11 (DCM at the second step with the support
    /// bounds and the desired DCM) as `(file name, SVG)`, drawn with the project's figure
    /// layer ([`crate::apps::report::figure`]).
    pub fn plots(&self) -> Result<Vec<(String, String)>, BaselineError> {
        let times = crate::baselines::evaluate::dense_times(&self.robot);
        let phases = crate::constraints::PhaseTimes::of(&self.robot);
        let intervals: Vec<(String, f64, f64, bool)> = Phase::ALL
            .iter()
            .map(|&p| {
                let sp = phases.span(p);
                let name = match p {
                    Phase::Ds1 => "1st DS",
                    Phase::Ss1 => "1st SS",
                    Phase::Ds2 => "2nd DS",
                    Phase::Ss2 => "2nd SS",
                };
                (name.to_string(), sp.min, sp.max, p.is_double())
            })
            .collect();
        let f = &self.footholds;
        let pt = |v: &nalgebra::Vector3<f64>| format!("({:.2}, {:.2}, {:.2})", v.x, v.y, v.z);
        let subtitle = format!(
            "{} · world frame · footholds previous {} current {} next {} m · horizon {:.2} s, interval 0.025 s",
            self.task.name(),
            pt(&f.previous),
            pt(&f.current),
            pt(&f.next),
            2.0 * self.robot.step_time_s
        );
        let mut com_panels = Vec::new();
        for (a, axis) in ["x", "y", "z"].iter().enumerate() {
            let mut p = Panel::new(format!("CoM {axis}"), "t (s)", format!("c_{axis} (m)"));
            p.phases(&intervals);
            for r in &self.results {
                if let Some(tr) = &r.trajectory {
                    p.line(
                        r.method.label(),
                        times.iter().map(|&t| (t, tr.eval(t)[a])).collect(),
                        method_stroke(r.method),
                    );
                }
            }
            com_panels.push(p);
        }
        let mut fig10 = Figure::new(
            "CoM trajectories generated by different approaches — cf. Fig. 10",
            1500,
            560,
        );
        fig10.subtitle(subtitle.clone());
        fig10.row(1.0, com_panels);
        let fig10 = fig10
            .render()
            .map_err(|e| BaselineError::Plot(e.to_string()))?;

        let tt = self.robot.step_time_s;
        let second: Vec<(String, f64, f64, bool)> = intervals
            .iter()
            .filter(|(_, _, t1, _)| *t1 > tt + 1e-9)
            .map(|(n, t0, t1, d)| (n.clone(), t0.max(tt), *t1, *d))
            .collect();
        let mut dcm_panels = Vec::new();
        for (a, axis) in ["x", "y"].iter().enumerate() {
            let mut p = Panel::new(
                format!("DCM {axis} at the second step"),
                "t (s)",
                format!("ξ_{axis} (m)"),
            );
            p.phases(&second);
            let mut bounds_drawn = false;
            for r in &self.results {
                if let Some(tr) = &r.trajectory {
                    let ser = dcm_series(&self.robot, &self.footholds, tr.as_ref(), tt);
                    if !bounds_drawn {
                        bounds_drawn = true;
                        p.line(
                            "upper bound of the support region (eqs. 21–22)",
                            ser.iter().map(|(t, _, b)| (*t, b[a][1])).collect(),
                            Stroke::new(opaque(style::UPPER), 2, Dash::Dashed),
                        );
                        p.line(
                            "lower bound of the support region (eqs. 21–22)",
                            ser.iter().map(|(t, _, b)| (*t, b[a][0])).collect(),
                            Stroke::new(opaque(style::LOWER), 2, Dash::Dashed),
                        );
                        let d = [self.footholds.next.x, self.footholds.next.y][a];
                        p.line(
                            "desired DCM dⁱ⁺¹",
                            vec![(tt, d), (2.0 * tt, d)],
                            Stroke::new(opaque(style::TEXT), 2, Dash::Dotted),
                        );
                    }
                    p.line(
                        r.method.label(),
                        ser.iter().map(|(t, xi, _)| (*t, xi[a])).collect(),
                        method_stroke(r.method),
                    );
                }
            }
            dcm_panels.push(p);
        }
        let mut fig11 = Figure::new(
            "DCM (ω of eq. 8) at the second step by different approaches — cf. Fig. 11",
            1500,
            600,
        );
        fig11.subtitle(subtitle);
        fig11.row(1.0, dcm_panels);
        let fig11 = fig11
            .render()
            .map_err(|e| BaselineError::Plot(e.to_string()))?;
        Ok(vec![
            ("fig10_com.svg".into(), fig10),
            ("fig11_dcm.svg".into(), fig11),
        ])
    }
}

/// The colour of a method in Figs. 10-11 (Okabe-Ito; LC-KMP in the project's CoM blue).
pub fn method_color(m: Method) -> RGBColor {
    match m {
        Method::VanillaLmpc => RGBColor(230, 159, 0),
        Method::LmpcSafe => RGBColor(86, 180, 233),
        Method::NmpcSqp => RGBColor(0, 158, 115),
        Method::LqrDcm => RGBColor(204, 121, 167),
        Method::LcKmp => style::COM,
    }
}

fn method_stroke(m: Method) -> Stroke {
    let w = if m == Method::LcKmp { 3 } else { 2 };
    Stroke::new(opaque(method_color(m)), w, Dash::Solid)
}

//! Warm Task 2 replans for profiling; prints medians of time, stages and counts.
//!
//! `replan_profile N [coarse_stride warm_neighbours neighbours_dense neighbours_coarse]`;
//! `INTO=1` replans into one plan (`Planner::plan_into`), `TAIL=1` prints every replan,
//! `TASK1=1` replans around Task 1.
//! Instruction counts of the replans alone (learning and the request set excluded):
//! `valgrind --tool=callgrind --toggle-collect='*replay*' target/release/examples/replan_profile 100`.
use safegait::apps::bench::{self, Summary};
use safegait::learn::skill::{Formulation, LearnConfig, Skill};
use safegait::model::footholds::Task;
use safegait::model::robot::Robot;
use safegait::plan::{Plan, PlanRequest, Planner, PlannerSettings};
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<usize> = std::env::args()
        .skip(1)
        .filter_map(|s| s.parse().ok())
        .collect();
    let n = args.first().copied().unwrap_or(200);
    let mut settings = PlannerSettings::default();
    if args.len() >= 5 {
        settings.search.coarse_stride = args[1];
        settings.search.warm_neighbours = args[2];
        settings.search.neighbours_dense = args[3];
        settings.search.neighbours_coarse = args[4];
    }
    let robot = Robot::walker2();
    let demos = safegait::demos::default_walker2_set()?;
    let skill = Skill::learn(
        &robot,
        &demos,
        &robot,
        &LearnConfig::default(),
        &Formulation::safegait(),
    )?;
    // `TASK1=1`: replans around Task 1 instead of Task 2.
    let task = if std::env::var_os("TASK1").is_some() {
        Task::Task1
    } else {
        Task::Task2
    };
    let requests = bench::replan_requests(&robot, &skill, task, n, 1);
    let mut planner = std::sync::Arc::new(skill).planner_with(settings);
    // `REPEAT=k` replays the requests k times (for time profilers, which cannot leave out
    // the cold plans that make the requests).
    let repeat: usize = std::env::var("REPEAT")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1);
    for _ in 1..repeat {
        replay(&mut planner, &requests)?;
    }
    replay(&mut planner, &requests)
}

/// The measured part: one warm planner through every request.
#[inline(never)]
fn replay(
    planner: &mut Planner,
    requests: &[PlanRequest],
) -> Result<(), Box<dyn std::error::Error>> {
    let mut cols: [Vec<f64>; 11] = Default::default();
    // `INTO=1`: every replan into one plan (`Planner::plan_into`, as a control loop runs).
    let into = std::env::var_os("INTO").is_some();
    let mut plan: Option<Plan> = None;
    for req in requests {
        let t0 = Instant::now();
        let p = match (&mut plan, into) {
            (Some(p), true) => {
                planner.plan_into(req, p)?;
                &*p
            }
            _ => &*plan.insert(planner.plan(req)?),
        };
        let r = &p.report;
        let values = [
            t0.elapsed().as_secs_f64() * 1e3,
            r.timing_ms.stages.qp,
            r.timing_ms.stages.generation,
            r.qp.evaluations as f64,
            r.qp.coarse_scans as f64,
            r.qp.dense_scans as f64,
            r.qp.iterations as f64,
            r.qp.local_scans as f64,
            r.timing_ms.stages.assembly,
            r.timing_ms.stages.verification,
            r.timing_ms.stages.evaluation,
        ];
        for (c, v) in cols.iter_mut().zip(values) {
            c.push(v);
        }
    }
    if std::env::var_os("TAIL").is_some() {
        for k in 0..cols[0].len() {
            eprintln!(
                "{:.4} {} {} {} {}",
                cols[0][k], cols[6][k], cols[3][k], cols[5][k], k
            );
        }
    }
    let m: Vec<f64> = cols.iter().map(|c| Summary::of(c).median).collect();
    let all = Summary::of(&cols[0]);
    let dense_mean = cols[5].iter().sum::<f64>() / cols[5].len().max(1) as f64;
    println!(
        "time p95 {:.3} p99 {:.3} p99.9 {:.3} max {:.3} ms; dense scans per plan {:.2}",
        all.p95, all.p99, all.p999, all.max, dense_mean
    );
    println!(
        "median {:.3} ms (qp {:.3}, gen {:.3}), evaluations {}, coarse {} local {} dense {} iterations {}",
        m[0], m[1], m[2], m[3], m[4], m[7], m[5], m[6]
    );
    println!(
        "stages: assembly {:.3} qp {:.3} generation {:.3} verification {:.3} evaluation {:.3} ms",
        m[8], m[1], m[2], m[9], m[10]
    );
    Ok(())
}

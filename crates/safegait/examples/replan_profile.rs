//! Warm Task 2 replans for profiling (`valgrind --tool=callgrind`); prints medians.
//! `replan_profile N [coarse_stride warm_neighbours neighbours_dense neighbours_coarse]`.
use safegait::bench::{self, Summary};
use safegait::footsteps::Task;
use safegait::planner::PlannerSettings;
use safegait::robot::Robot;
use safegait::skill::{Formulation, LearnConfig, Skill};
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<usize> = std::env::args()
        .skip(1)
        .filter_map(|s| s.parse().ok())
        .collect();
    let n = args.first().copied().unwrap_or(200);
    let mut settings = PlannerSettings::default();
    if args.len() >= 5 {
        settings.coarse_stride = args[1];
        settings.warm_neighbours = args[2];
        settings.neighbours_dense = args[3];
        settings.neighbours_coarse = args[4];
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
    let requests = bench::replan_requests(&robot, &skill, Task::Task2, n, 1);
    let mut planner = skill.planner(settings);
    let (mut t, mut ev, mut co, mut de, mut it, mut q, mut g) =
        (vec![], vec![], vec![], vec![], vec![], vec![], vec![]);
    for req in &requests {
        let t0 = Instant::now();
        let p = planner.plan(req)?;
        t.push(t0.elapsed().as_secs_f64() * 1e3);
        let r = &p.report;
        ev.push(r.qp.evaluations as f64);
        co.push(r.qp.coarse_scans as f64);
        de.push(r.qp.dense_scans as f64);
        it.push(r.qp.iterations as f64);
        q.push(r.timing_ms.stages.qp);
        g.push(r.timing_ms.stages.generation);
    }
    let m = |v: &[f64]| Summary::of(v).median;
    println!(
        "median {:.3} ms (qp {:.3}, gen {:.3}), evaluations {}, coarse {} dense {} iterations {}",
        m(&t),
        m(&q),
        m(&g),
        m(&ev),
        m(&co),
        m(&de),
        m(&it)
    );
    Ok(())
}

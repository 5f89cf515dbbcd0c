//! Criterion benchmarks of the paths `safegait bench` measures: learning a skill, a Task 1
//! and Task 2 replan (warm-started and cold), the straightforward path, and evaluating a
//! plan at 1 kHz over the first step. Run with `cargo bench -p safegait`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use safegait::apps::bench::replan_requests;
use safegait::apps::straightforward::{self, Solver};
use safegait::demos::default_walker2_set;
use safegait::learn::skill::{Formulation, LearnConfig, Skill};
use safegait::plan::PlannerSettings;
use safegait::{Robot, Task};

fn learn(robot: &Robot) -> Skill {
    let set = default_walker2_set().expect("shipped demonstrations");
    Skill::learn(
        robot,
        &set,
        robot,
        &LearnConfig::default(),
        &Formulation::safegait(),
    )
    .expect("learn")
}

fn benches(c: &mut Criterion) {
    let robot = Robot::walker2();
    let set = default_walker2_set().expect("shipped demonstrations");
    c.bench_function("learn (4 demonstrations)", |b| {
        b.iter(|| {
            Skill::learn(
                &robot,
                black_box(&set),
                &robot,
                &LearnConfig::default(),
                &Formulation::safegait(),
            )
            .expect("learn")
        })
    });
    let skill = std::sync::Arc::new(learn(&robot));
    for task in [Task::Task1, Task::Task2] {
        let requests = replan_requests(&robot, &skill, task, 64, 7);
        let mut planner = skill.planner();
        let mut i = 0;
        c.bench_function(&format!("{} replan, warm", task.name()), |b| {
            b.iter(|| {
                i = (i + 1) % requests.len();
                planner.plan(black_box(&requests[i])).expect("plan")
            })
        });
        let mut j = 0;
        c.bench_function(&format!("{} replan, cold", task.name()), |b| {
            b.iter(|| {
                j = (j + 1) % requests.len();
                planner.forget();
                planner.plan(black_box(&requests[j])).expect("plan")
            })
        });
    }
    let requests = replan_requests(&robot, &skill, Task::Task2, 8, 7);
    let settings = PlannerSettings::default();
    let mut group = c.benchmark_group("straightforward");
    group.sample_size(10);
    group.bench_function("task2, every row, cold active set", |b| {
        b.iter(|| {
            straightforward::solve(&skill, &requests[0], &settings, Solver::ActiveSet, 1e-8)
                .expect("solve")
        })
    });
    group.finish();
    let plan = skill
        .planner_with(settings)
        .plan(&requests[0])
        .expect("plan");
    let tt = robot.step_time_s;
    c.bench_function("evaluate a plan at 1 kHz over the first step", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            let n = (tt * 1000.0).round() as usize;
            for k in 0..=n {
                acc += plan.eval(k as f64 * 1e-3)[0];
            }
            black_box(acc)
        })
    });
}

criterion_group!(safegait_benches, benches);
criterion_main!(safegait_benches);

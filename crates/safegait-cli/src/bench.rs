//! `safegait bench`: latency of learning and replanning, per stage, and how it scales.

use clap::Args;
use safegait::apps::bench::{self, ReplanBench, Summary, growth_exponent};
use safegait::learn::skill::LearnConfig;
use safegait::{Robot, Task};
use serde_json::json;

#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Replans per series (the first few warm the caches and are included).
    #[arg(long, default_value_t = 500)]
    pub replans: usize,
    /// Warm Task 2 replans of the control-loop series (one plan reused by every replan):
    /// median, p99, p99.9, max and heap allocations per replan.
    #[arg(long, default_value_t = 10_000)]
    pub loop_replans: usize,
    /// Learns per measurement of the learning time.
    #[arg(long, default_value_t = 10)]
    pub learns: usize,
    /// Requests on which the fast path is compared with the straightforward path (every row
    /// at every time, solved cold).
    #[arg(long, default_value_t = 10)]
    pub straightforward: usize,
    /// Repeats of each pushed state in the push-replan series (stairs, pushes of 10-40 N s
    /// in four directions at the sweep time): the replan with step adjustment against the
    /// fixed-foothold replan of the same state. 0 skips the series.
    #[arg(long, default_value_t = 20)]
    pub push_repeats: usize,
    /// Skip the scaling study (grids of 57/113/225 points, 4/16/64 demonstrations).
    #[arg(long)]
    pub no_scaling: bool,
    /// Print one JSON object instead of tables.
    #[arg(long)]
    pub json: bool,
}

fn machine() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let cores = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    format!(
        "{cpu}, {cores} cores, single-threaded run, vectors: {}",
        safegait::util::simd::path()
    )
}

fn row(name: &str, s: &Summary) -> String {
    format!(
        "| {name} | {:.3} | {:.3} | {:.3} | {:.3} |",
        s.median, s.p95, s.p99, s.max
    )
}

fn print_series(b: &ReplanBench) {
    outln!(
        "\n{} replans, {} ({} plans, {} failed verification; medians: {} rows, {} active, {} iterations, {} grid-time evaluations)",
        b.task,
        if b.warm { "warm-started" } else { "cold" },
        b.replan_ms.n,
        b.failures,
        b.rows_median,
        b.active_median,
        b.iterations_median,
        b.evaluations_median
    );
    outln!("| stage (ms) | median | p95 | p99 | max |\n|---|---|---|---|---|");
    outln!("{}", row("whole replan", &b.replan_ms));
    outln!("{}", row("assembly", &b.stages.assembly));
    outln!("{}", row("QP", &b.stages.qp));
    outln!("{}", row("row generation", &b.stages.generation));
    outln!("{}", row("verification", &b.stages.verification));
    outln!("{}", row("evaluation at 1 kHz", &b.stages.evaluation));
    outln!(
        "first tenth median {:.3} ms, last tenth median {:.3} ms",
        b.first_tenth_median_ms,
        b.last_tenth_median_ms
    );
}

pub fn run(args: BenchArgs) -> anyhow::Result<u8> {
    let robot = Robot::walker2();
    let demos = safegait::demos::default_walker2_set()?;
    // The bar counts in replans (5 series of them); learning, the straightforward
    // comparison and the scaling study count as the replans their usual time would buy
    // (measured: a learn ~60 replans, a straightforward request ~240, the scaling study
    // ~15 learns and 60 replans per point).
    let learn_w = 60 * args.learns;
    let sf_w = 240 * args.straightforward;
    let scale_w = if args.no_scaling {
        0
    } else {
        9 * (15 * 60 + 60 * (args.replans / 5).max(20) / 20)
    };
    let total = learn_w + 5 * args.replans + sf_w + scale_w;
    let bar = crate::progress::Bar::new("bench: learning", total);
    let (learn, skill) = bench::bench_learn(&robot, &demos, &LearnConfig::default(), args.learns)?;
    let skill = std::sync::Arc::new(skill);
    let mut done = learn_w;
    bar.set(done, total);
    let mut series = Vec::new();
    for task in [Task::Task1, Task::Task2] {
        let requests = bench::replan_requests(&robot, &skill, task, args.replans, 1);
        for warm in [true, false] {
            bar.label(&format!(
                "bench: {} {}",
                task.name(),
                if warm { "warm" } else { "cold" }
            ));
            series.push(bench::bench_replans_with_progress(
                &skill,
                task,
                &requests,
                warm,
                &mut |k, _| bar.set(done + k, total),
            ));
            done += requests.len();
        }
    }
    // Turning plans beside Task 2 (issue 16): warm, the same number of replans.
    {
        bar.label("bench: task2 turning warm");
        let requests = bench::turning_requests(&robot, &skill, args.replans, 1);
        let mut b = bench::bench_replans_with_progress(
            &skill,
            Task::Task2,
            &requests,
            true,
            &mut |k, _| bar.set(done + k, total),
        );
        b.task = bench::TURNING_SERIES.into();
        series.push(b);
        done += requests.len();
    }
    bar.label("bench: control loop");
    bar.set(done, total);
    let loop_requests = bench::replan_requests(&robot, &skill, Task::Task2, args.loop_replans, 11);
    let counter = crate::alloc_count::allocations;
    let control_loop =
        bench::bench_control_loop(&skill, Task::Task2, &loop_requests, Some(&counter));
    bar.label("bench: straightforward");
    bar.set(done, total);
    let sf_requests = bench::replan_requests(&robot, &skill, Task::Task2, args.straightforward, 3);
    let straight = bench::bench_straightforward(&skill, &sf_requests);
    done += sf_w;
    bar.label("bench: push replans");
    let push = if args.push_repeats == 0 {
        None
    } else {
        let scenario = safegait::walk::Scenario::resolve("stairs", &Default::default())?;
        let generators = safegait::walk::GeneratorSet::lc_kmp(&scenario)?;
        let pushes = safegait::apps::bench_push::push_set(
            safegait::walk::sweep::default_push_time(&scenario),
            &[10.0, 20.0, 30.0, 40.0],
        );
        Some(safegait::apps::bench_push::bench_push_replans(
            &scenario,
            &generators,
            &pushes,
            args.push_repeats,
        )?)
    };
    bar.label("bench: scaling");
    bar.set(done, total);
    let scaling = if args.no_scaling {
        Vec::new()
    } else {
        bench::bench_scaling(&robot, (args.replans / 5).max(20), args.learns.min(5))?
    };
    drop(bar);
    let grid: Vec<&bench::ScalingPoint> =
        scaling.iter().filter(|p| p.demonstrations == 4).collect();
    let demo: Vec<&bench::ScalingPoint> = scaling
        .iter()
        .filter(|p| p.reference_dt_s == 0.025)
        .collect();
    let exp = |pts: &[&bench::ScalingPoint],
               x: fn(&bench::ScalingPoint) -> f64,
               y: fn(&bench::ScalingPoint) -> f64| {
        growth_exponent(
            &pts.iter().map(|p| x(p)).collect::<Vec<_>>(),
            &pts.iter().map(|p| y(p)).collect::<Vec<_>>(),
        )
    };
    let exponents = json!({
        "replan_vs_grid_points": exp(&grid, |p| p.grid_points as f64, |p| p.replan_ms.median),
        "learn_vs_grid_points": exp(&grid, |p| p.grid_points as f64, |p| p.learn_ms.median),
        "replan_vs_demonstrations": exp(&demo, |p| p.demonstrations as f64, |p| p.replan_ms.median),
        "learn_vs_demonstrations": exp(&demo, |p| p.demonstrations as f64, |p| p.learn_ms.median),
    });
    let task2_warm = series.iter().find(|b| b.task == "task2" && b.warm).cloned();
    let turning = series
        .iter()
        .find(|b| b.task == bench::TURNING_SERIES)
        .cloned();
    // Warm median of the turning plans over that of Task 2, same run (issue 16: <= 1.2).
    let turning_ratio = match (&turning, &task2_warm) {
        (Some(t), Some(w)) if w.replan_ms.median > 0.0 => {
            Some(t.replan_ms.median / w.replan_ms.median)
        }
        _ => None,
    };
    if args.json {
        let v = json!({
            "machine": machine(),
            "replan_ms": task2_warm.as_ref().map(|b| b.replan_ms),
            "turning_replan_ms": turning.as_ref().map(|b| b.replan_ms),
            "turning_over_task2_warm_median": turning_ratio,
            "control_loop": control_loop,
            "allocations_per_replan": control_loop.allocations_per_replan,
            "learn_ms": learn.whole,
            "learn_stages_ms": learn,
            "straightforward": straight,
            "push_replan": push,
            "skill_bytes": skill.memory_bytes(),
            "series": series,
            "scaling": scaling,
            "growth_exponents": exponents,
        });
        outln!("{}", serde_json::to_string_pretty(&v)?);
        return Ok(0);
    }
    outln!("machine: {}", machine());
    outln!(
        "learn (GMM + GMR + basis + Hessian factor + tables), {} learns: median {:.1} ms, p95 {:.1} ms, max {:.1} ms",
        learn.whole.n,
        learn.whole.median,
        learn.whole.p95,
        learn.whole.max
    );
    outln!(
        "  of which GMM + GMR: median {:.1} ms; per-skill precompute: median {:.1} ms",
        learn.gmm_gmr.median,
        learn.precompute.median
    );
    outln!(
        "skill memory: {:.2} MiB, QP variables: {}",
        skill.memory_bytes() as f64 / (1024.0 * 1024.0),
        skill.variables()
    );
    for b in &series {
        print_series(b);
    }
    if let Some(r) = turning_ratio {
        outln!("turning plans, warm median over Task 2 warm median: {r:.2}x");
    }
    let l = &control_loop;
    outln!(
        "\ncontrol loop: {} warm {} replans into one plan ({} failed verification): median {:.3} ms, p99 {:.3} ms, p99.9 {:.3} ms, max {:.3} ms; heap allocations per replan after the first: {} (most in one: {}; first: {})",
        l.replans,
        l.task,
        l.failures,
        l.replan_ms.median,
        l.replan_ms.p99,
        l.replan_ms.p999,
        l.replan_ms.max,
        l.allocations_per_replan.unwrap_or(f64::NAN),
        l.allocations_max.unwrap_or(0),
        l.allocations_first.unwrap_or(0)
    );
    if let Some(w) = &task2_warm {
        outln!(
            "\nstraightforward path (Task 2, every row at every 1 ms time = {} rows, cold active set), {} requests: median {:.1} ms ({:.0}x the warm fast path); fast vs straightforward: max CoM difference {:.2e} m, {} requests with a different active set",
            straight.rows,
            straight.requests,
            straight.straightforward_ms.median,
            straight.straightforward_ms.median / w.replan_ms.median,
            straight.max_position_difference_m,
            straight.active_set_mismatches
        );
    }
    if let Some(p) = &push {
        outln!(
            "\npush replans ({}: {} pushed states x {} repeats; medians: {} candidates ranked, {} planned; {} decisions moved the foothold)\n| replan (ms) | median | p95 | p99 | max |\n|---|---|---|---|---|",
            p.scenario,
            p.requests,
            p.repeats,
            p.ranked_median,
            p.plans_median,
            p.moved
        );
        outln!("{}", row("fixed footholds", &p.fixed_ms));
        outln!("{}", row("with step adjustment", &p.adjusted_ms));
        outln!(
            "with step adjustment over fixed footholds: median {:.2}x, p99 {:.2}x (goal: at most 2x)",
            p.median_ratio,
            p.p99_ratio
        );
        outln!(
            "QP of the plan handed over (medians, deterministic): fixed footholds {} GI iterations and {} rows, with step adjustment {} and {}",
            p.fixed_qp_iterations_median,
            p.fixed_rows_median,
            p.adjusted_qp_iterations_median,
            p.adjusted_rows_median
        );
        if let Some(a) = &p.after_touchdown_ms {
            outln!(
                "\nreplan after the touchdown ({} states after a touchdown with the DCM outside the band x {} repeats; plans per replan, bisections included: median {})\n| replan (ms) | median | p95 | p99 | max |\n|---|---|---|---|---|",
                p.touchdown_requests,
                p.repeats,
                p.after_touchdown_plans_median
            );
            outln!("{}", row("after the touchdown", a));
        }
    }
    if !scaling.is_empty() {
        outln!(
            "\nscaling (Task 2, warm replans)\n| grid points | demos | variables | learn median (ms) | replan median (ms) | replan p95 (ms) | skill memory (MiB) |\n|---|---|---|---|---|---|---|"
        );
        for p in &scaling {
            outln!(
                "| {} | {} | {} | {:.1} | {:.3} | {:.3} | {:.2} |",
                p.grid_points,
                p.demonstrations,
                p.variables,
                p.learn_ms.median,
                p.replan_ms.median,
                p.replan_ms.p95,
                p.skill_bytes as f64 / 1048576.0
            );
        }
        outln!("growth exponents (log-log slope): {exponents}");
    }
    Ok(0)
}

//! One pushed state of the stairs walk, replanned again and again, for profiling the
//! push-replan series of `safegait bench` (docs/performance.md, "What a decision costs").
//!
//! `push_replan_profile IMPULSE_NS DIRECTION fixed|decision REPEATS [SETTING=VALUE ...]`:
//! the stairs walk is pushed at the sweep time with `IMPULSE_NS` toward `DIRECTION`
//! (forward, backward, left, right) and stepped until push detection fires; that state is
//! then replanned `REPEATS` times, either on the nominal footholds (`fixed`) or by the
//! whole decision with step adjustment (`decision`). A `SETTING=VALUE` replaces one of the
//! planner's [`SearchSettings`](safegait::plan::SearchSettings): `neighbours_coarse`,
//! `neighbours_dense`, `coarse_fill`, `coarse_stride` (numbers) or `local_refinement`
//! (`true`, `false`), or the planner's `exact_start_m` and `exact_start_mps` (`inf` turns
//! the exact start off: a measure of its cost, not a valid plan).
//! Prints the mean time per replan and the plan's QP (iterations, rows).
//!
//! Instruction counts of the replans alone (the learning and the walk to the push
//! excluded): `valgrind --tool=callgrind --toggle-collect='*replay*'
//! target/release/examples/push_replan_profile 30 forward decision 10`.
use safegait::apps::bench_push::{PushedState, pushed_state};
use safegait::plan::PlannerSettings;
use safegait::sim::push::{Push, PushDirection, PushSize};
use safegait::walk::horizon::{CyclePlan, plan_cycle};
use safegait::walk::step_adjust::{PlanContext, PushReplan, Recovery, plan_adjusted};
use safegait::walk::{Foothold, GeneratorSet, Scenario};
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: push_replan_profile IMPULSE_NS DIRECTION fixed|decision REPEATS [SETTING=VALUE ...]";
    if args.len() < 4 {
        return Err(usage.into());
    }
    let impulse: f64 = args[0].parse()?;
    let direction = match args[1].as_str() {
        "forward" => PushDirection::Forward,
        "backward" => PushDirection::Backward,
        "left" => PushDirection::Left,
        "right" => PushDirection::Right,
        other => return Err(format!("unknown direction {other:?}; {usage}").into()),
    };
    let decision = match args[2].as_str() {
        "fixed" => false,
        "decision" => true,
        other => return Err(format!("unknown replan {other:?}; {usage}").into()),
    };
    let repeats: usize = args[3].parse()?;
    let mut settings = PlannerSettings {
        project_uncapturable_state: true,
        ..PlannerSettings::default()
    };
    for a in &args[4..] {
        let search = &mut settings.search;
        match a.split_once('=') {
            Some(("neighbours_coarse", v)) => search.neighbours_coarse = v.parse()?,
            Some(("neighbours_dense", v)) => search.neighbours_dense = v.parse()?,
            Some(("coarse_fill", v)) => search.coarse_fill = v.parse()?,
            Some(("coarse_stride", v)) => search.coarse_stride = v.parse()?,
            Some(("local_refinement", v)) => search.local_refinement = v.parse()?,
            Some(("exact_start_m", v)) => settings.exact_start_m = v.parse()?,
            Some(("exact_start_mps", v)) => settings.exact_start_mps = v.parse()?,
            _ => return Err(format!("unknown setting {a:?}; {usage}").into()),
        }
    }
    let scenario = Scenario::resolve("stairs", &Default::default())?;
    let generators = GeneratorSet::lc_kmp_with(&scenario, settings)?;
    let push = Push {
        time_s: safegait::walk::sweep::default_push_time(&scenario),
        size: PushSize::ImpulseNs(impulse),
        direction,
    };
    let Some(PushedState {
        footholds,
        active,
        push: replan,
    }) = pushed_state(&scenario, &generators, push)?
    else {
        return Err("the push was not detected before the touchdown".into());
    };
    let ctx = PlanContext {
        generators: &generators,
        scenario: &scenario,
    };
    let t0 = Instant::now();
    let last = replay(&ctx, &footholds, &active, &replan, decision, repeats.max(1));
    let ms = t0.elapsed().as_secs_f64() * 1e3 / repeats.max(1) as f64;
    match last {
        Some(p) => println!(
            "{ms:.3} ms per replan; plan handed over: {} GI iterations, {} rows, {} active",
            p.stats.qp_iterations, p.stats.rows_in_qp, p.stats.active
        ),
        None => println!("{ms:.3} ms per replan; no plan"),
    }
    Ok(())
}

/// The replans (the only code a `--toggle-collect='*replay*'` count sees); the last plan.
#[inline(never)]
fn replay(
    ctx: &PlanContext<'_>,
    footholds: &[Foothold],
    active: &CyclePlan,
    replan: &PushReplan,
    decision: bool,
    repeats: usize,
) -> Option<CyclePlan> {
    let sc = ctx.scenario;
    let mut last = None;
    for _ in 0..repeats {
        let planned = if decision {
            let mut f = footholds.to_vec();
            let mut recovery = Recovery::default();
            plan_adjusted(
                ctx,
                &mut f,
                active.cycle,
                Some(replan.start),
                active.start_s,
                active.start_tick,
                active.final_plan,
                replan.criterion,
                "push_detected",
                replan.time_s,
                &mut recovery,
                None,
            )
        } else {
            plan_cycle(
                ctx.generators,
                &sc.robot,
                &sc.formulation.constraints,
                footholds,
                active.cycle,
                Some(replan.start),
                active.start_s,
                active.start_tick,
                active.final_plan,
            )
        };
        last = planned.ok();
    }
    last
}

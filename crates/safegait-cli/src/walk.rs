//! `safegait walk`: a multi-step walk (receding horizon over the core planner) in the VHIP
//! simulation, on a built-in scenario or a scenario file.

use std::path::PathBuf;

use clap::Args;
use safegait::apps::compare_walks::walking_generators;
use safegait::apps::output::OutputSet;
use safegait::apps::report::walk_plots::walk_plots;
use safegait::apps::walk_output::{footsteps_csv, plans_csv, trajectory_csv, walk_json};
use safegait::baselines::Method;
use safegait::walk::{GeneratorSet, Mode, Overrides, Scenario, WalkResult, Walker};

use crate::EXIT_UNSAFE;

#[derive(Args, Debug)]
pub struct WalkArgs {
    /// Scenario: a built-in name (stone, stairs, stretch, coman-stairs, coman-brake,
    /// coman-push) or a scenario TOML file (see docs/scenarios.md). Default: stairs.
    #[arg(value_name = "SCENARIO", default_value = "stairs")]
    pub scenario: String,
    /// Write trajectory.csv, footsteps.csv, plans.csv, walk.json, SVG plots and index.html
    /// (one page with everything) here.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Print one JSON object with the measurements on stdout (nothing else on stdout).
    #[arg(long)]
    pub json: bool,
    /// Plan every cycle from the previous plan's state instead of the simulated state.
    #[arg(long)]
    pub open_loop: bool,
    /// Replace the scenario's robot (a built-in name or a robot TOML file).
    #[arg(long, value_name = "NAME|FILE")]
    pub robot: Option<String>,
    /// Replace the scenario's demonstrations (a directory with manifest.toml).
    #[arg(long, value_name = "DIR")]
    pub demos: Option<PathBuf>,
    /// Replace the scenario's formulation (safegait or paper).
    #[arg(long, value_name = "NAME")]
    pub formulation: Option<String>,
    /// Do not draw plots with --out.
    #[arg(long)]
    pub no_plots: bool,
    /// The walking generator: lc_kmp (default), lqr_dcm, nmpc_sqp, vanilla_lmpc or
    /// lmpc_safe (the baselines of `safegait compare`, named as its JSON keys).
    #[arg(long, default_value = "lc_kmp", value_name = "NAME")]
    pub generator: String,
}

fn print_summary(scenario: &Scenario, r: &WalkResult) {
    let s = &r.summary;
    outln!(
        "scenario               {} ({})",
        s.scenario,
        scenario.description
    );
    outln!("generator              {}", s.generator);
    outln!(
        "robot                  {} ({} skill{}, learned in {:.0} ms), {}",
        s.robot,
        s.skills,
        if s.skills == 1 { "" } else { "s" },
        s.learn_ms,
        s.mode.name().replace('_', " ")
    );
    match (s.fell, s.stopped) {
        (true, _) => outln!(
            "result                 FELL at t = {:.3} s: {}",
            s.fall_time_s.unwrap_or(f64::NAN),
            s.fall_reason.as_deref().unwrap_or("?")
        ),
        (false, true) => outln!(
            "result                 stopped on one foot at t = {:.3} s (speed {:.2e} m/s)",
            s.stop_time_s.unwrap_or(f64::NAN),
            s.final_speed_mps
        ),
        (false, false) => outln!(
            "result                 did not stop within the hold time (speed {:.3e} m/s at t = {:.3} s)",
            s.final_speed_mps,
            s.duration_s
        ),
    }
    outln!(
        "steps / plans          {} touchdowns, {} plans (median {:.1} ms, max {:.1} ms)",
        s.steps,
        s.plans,
        s.plan_ms.median,
        s.plan_ms.max
    );
    outln!("violation (grid t_n)   {:.3e}", s.violation_max_grid);
    outln!("violation (1 ms grid)  {:.3e}", s.violation_max_dense);
    outln!(
        "CoP outside support    {:.3e} m (plans, eq. 7)",
        s.cop_outside_support_max_m
    );
    outln!(
        "desired-point error    {:.3e} m (max over plans)",
        s.desired_point_error_max_m
    );
    outln!(
        "plan joins             position {:.2e} m, velocity {:.2e} m/s, acceleration {:.2e} m/s^2",
        s.joins.position_m,
        s.joins.velocity_mps,
        s.joins.acceleration_mps2
    );
    outln!(
        "tracking               CoM error max {:.2e} m, DCM outside plan bounds {:.2e} m, CoP clamped by up to {:.3e} m",
        s.com_tracking_error_max_m,
        s.dcm_outside_plan_bounds_max_m,
        s.cop_saturation_max_m
    );
    for p in &s.pushes {
        outln!(
            "push                   t = {:.3} s, {}, dv = ({:.3}, {:.3}) m/s{}",
            p.time_s,
            p.direction,
            p.delta_v_mps[0],
            p.delta_v_mps[1],
            p.impulse_ns
                .map(|j| format!(", {j} N s"))
                .unwrap_or_default()
        );
    }
    if let Some(b) = s.brake_time_s {
        outln!("brake                  t = {b:.3} s");
    }
    for e in &s.replan_events {
        outln!(
            "replan (cycle {}, t = {:.3} s) {}: {}",
            e.cycle,
            e.time_s,
            e.kind,
            e.message
        );
    }
}

/// What each file of `walk --out` holds (docs/outputs.md).
const FILES: [(&str, &str); 9] = [
    (
        "trajectory.csv",
        "every 1 ms tick: simulated and planned CoM, DCM and its bounds, CoP, omega, feet and contacts",
    ),
    (
        "footsteps.csv",
        "every foothold of the scenario, its timing and whether the walk reached it",
    ),
    (
        "plans.csv",
        "one row per executed plan with its measurements",
    ),
    ("walk.json", "the measurements (as --json)"),
    ("walk_com.svg", "CoM against time (cf. Figs. 13, 16)"),
    (
        "walk_dcm.svg",
        "DCM inside the capture region of the active plan",
    ),
    ("walk_top.svg", "top view"),
    ("walk_side.svg", "side view"),
    ("index.html", "this page"),
];

/// Walks longer than this (simulated seconds) show a progress bar.
const LONG_WALK_S: f64 = 4.0;

/// The walk, tick by tick, with a progress bar (in simulated time) for long walks.
fn run_walk(
    scenario: &Scenario,
    generators: &GeneratorSet,
    mode: Mode,
    record: bool,
) -> anyhow::Result<WalkResult> {
    let starts = scenario.cycle_starts();
    let last_t = scenario
        .footholds
        .last()
        .map(|f| f.timing.step_time_s)
        .unwrap_or(0.0);
    let expected = starts.last().copied().unwrap_or(0.0) + 2.0 * last_t + 0.5;
    let mut walker = Walker::new(scenario, generators, mode, record)?;
    if expected > LONG_WALK_S && crate::progress::enabled() {
        let ms = (expected * 1e3).round() as usize;
        let bar = crate::progress::Bar::new(&format!("walk {}", scenario.name), ms);
        while !walker.finished() {
            let t = walker.time_s() + 0.05;
            walker.run_until(t);
            let done = (walker.time_s() * 1e3).round() as usize;
            bar.set(done.min(ms), ms.max(done));
        }
    }
    Ok(walker.finish())
}

pub fn run(args: WalkArgs) -> anyhow::Result<u8> {
    let overrides = Overrides {
        robot: args.robot.clone(),
        demos: args.demos.clone(),
        formulation: args.formulation.clone(),
    };
    let method: Method = args
        .generator
        .parse()
        .map_err(|e| crate::common::as_flag(e, "--generator"))?;
    let scenario =
        Scenario::resolve(&args.scenario, &overrides).map_err(crate::common::override_flags)?;
    let mode = if args.open_loop {
        Mode::OpenLoop
    } else {
        Mode::ClosedLoop
    };
    let generators = match method {
        Method::LcKmp => GeneratorSet::lc_kmp(&scenario)?,
        m => walking_generators(m, &scenario)?,
    };
    let result = run_walk(&scenario, &generators, mode, args.out.is_some())?;
    let report = walk_json(&scenario, &result);
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print_summary(&scenario, &result);
    }
    if let Some(dir) = &args.out {
        let mut out = OutputSet::new();
        out.add("trajectory.csv", trajectory_csv(&result));
        out.add("footsteps.csv", footsteps_csv(&scenario, &result));
        out.add("plans.csv", plans_csv(&result));
        out.add("walk.json", serde_json::to_string_pretty(&report)? + "\n");
        let figures = if args.no_plots {
            Vec::new()
        } else {
            walk_plots(&scenario, &result)?
        };
        for (name, svg) in &figures {
            out.add(name.clone(), svg.clone());
        }
        let files = crate::common::describe(&out, &FILES);
        let inputs = vec![
            ("command".to_string(), crate::common::command_line()),
            (
                "scenario file".to_string(),
                scenario.path.display().to_string(),
            ),
        ];
        let page = safegait::apps::pages::walk_page(&scenario, &result, inputs, &figures, files);
        out.add("index.html", page);
        crate::common::write_outputs(&out, dir, args.json)?;
    }
    let s = &result.summary;
    Ok(if s.fell || !s.stopped { EXIT_UNSAFE } else { 0 })
}

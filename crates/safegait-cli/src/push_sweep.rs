//! `safegait push-sweep`: for pushes forward, backward, left and right at one time, the
//! largest impulse the walk survives (no fall, and it still stops), by bisection, in closed
//! loop and in open loop.

use std::path::PathBuf;

use clap::Args;
use safegait::apps::compare_walks::walking_generators;
use safegait::baselines::Method;
use safegait::sim::push::PushDirection;
use safegait::walk::sweep::{DirectionSweep, SweepSettings, default_push_time, sweep_direction};
use safegait::walk::{GeneratorSet, Mode, Overrides, Scenario};
use serde_json::json;

#[derive(Args, Debug)]
pub struct PushSweepArgs {
    /// Scenario: a built-in name or a scenario TOML file (it needs mass_kg).
    #[arg(value_name = "SCENARIO")]
    pub scenario: String,
    /// Print one JSON object on stdout (nothing else on stdout).
    #[arg(long)]
    pub json: bool,
    /// Push time (s). Default: the scenario's first push, else the middle of the single
    /// support of its middle cycle. The scenario's own pushes are not applied.
    #[arg(long, value_name = "S")]
    pub time: Option<f64>,
    /// Also sweep the push time over the whole cycle that holds `--time`: N push times
    /// evenly spaced from the cycle's start (mid double support), each with every direction
    /// and both loops; reports every phase and the minimum over phases (keys `phases`,
    /// `minimum_over_phases`). 20 or more resolve a cycle to 5 %.
    #[arg(long, value_name = "N")]
    pub times: Option<usize>,
    /// Directions, comma-separated (forward, backward, left, right).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "forward,backward,left,right"
    )]
    pub directions: Vec<String>,
    /// Width of the final bisection bracket (N s).
    #[arg(long, default_value_t = 0.25, value_name = "NS")]
    pub tolerance: f64,
    /// Largest impulse tried (N s).
    #[arg(long, default_value_t = 500.0, value_name = "NS")]
    pub max_impulse: f64,
    /// After the bisection, impulses tried below its boundary, evenly spaced from half of
    /// it up to it: survival need not be monotone in the impulse, and a failure among them
    /// moves the bisection below it (0..=100; 0: the bisection alone)
    #[arg(long, default_value_t = 10, value_name = "N")]
    pub checks: usize,
    /// Write trials.csv (every bisection run), thresholds.csv, thresholds.svg (the
    /// thresholds by direction), push_sweep.json and index.html here.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Replace the scenario's robot.
    #[arg(long, value_name = "NAME|FILE")]
    pub robot: Option<String>,
    /// Replace the scenario's formulation (safegait or paper).
    #[arg(long, value_name = "NAME")]
    pub formulation: Option<String>,
    /// The walking generator: lc_kmp (default), lqr_dcm, nmpc_sqp, vanilla_lmpc or
    /// lmpc_safe (as `walk --generator`).
    #[arg(long, default_value = "lc_kmp", value_name = "NAME")]
    pub generator: String,
    /// Closed loop without push recovery: footholds as the scenario puts them, one replan
    /// per step cycle (docs/method.md section 15).
    #[arg(long)]
    pub no_step_adjustment: bool,
}

fn bad(field: &str, msg: String) -> anyhow::Error {
    anyhow::Error::new(safegait::InputError::field(field.to_string(), msg))
}

pub fn run(args: PushSweepArgs) -> anyhow::Result<u8> {
    let overrides = Overrides {
        robot: args.robot.clone(),
        demos: None,
        formulation: args.formulation.clone(),
    };
    let method: Method = args
        .generator
        .parse()
        .map_err(|e| crate::common::as_flag(e, "--generator"))?;
    let mut scenario =
        Scenario::resolve(&args.scenario, &overrides).map_err(crate::common::override_flags)?;
    if args.no_step_adjustment {
        scenario.step_adjustment.enabled = false;
    }
    let mass = scenario.mass_kg.ok_or_else(|| {
        anyhow::Error::new(
            safegait::InputError::field(
                "mass_kg",
                "a push sweep reports impulses in N s: the scenario needs mass_kg",
            )
            .in_file(&scenario.path),
        )
    })?;
    let mut directions = Vec::new();
    for d in &args.directions {
        directions.push(PushDirection::from_name(d.trim()).ok_or_else(|| {
            bad(
                "--directions",
                format!("unknown direction {d:?}; expected forward, backward, left, right"),
            )
        })?);
    }
    let starts = scenario.cycle_starts();
    let walk_end = starts.last().copied().unwrap_or(0.0)
        + 2.0
            * scenario.footholds[scenario.footholds.len() - 1]
                .timing
                .step_time_s;
    let time = args.time.unwrap_or_else(|| default_push_time(&scenario));
    if !(time.is_finite() && time >= 0.0 && time < walk_end) {
        return Err(bad(
            "--time",
            format!("the push time must lie in [0, {walk_end:.3}) s (the walk), got {time}"),
        ));
    }
    if !(args.tolerance.is_finite() && args.tolerance > 0.0) {
        return Err(bad(
            "--tolerance",
            format!("must be positive, got {}", args.tolerance),
        ));
    }
    if !(args.max_impulse.is_finite() && args.max_impulse > args.tolerance) {
        return Err(bad(
            "--max-impulse",
            format!("must exceed the tolerance, got {}", args.max_impulse),
        ));
    }
    if args.checks > 100 {
        return Err(bad(
            "--checks",
            format!(
                "the impulses checked below the threshold must number 0..=100, got {}",
                args.checks
            ),
        ));
    }
    if let Some(n) = args.times
        && !(1..=200).contains(&n)
    {
        return Err(bad(
            "--times",
            format!("the number of push times per cycle must lie in 1..=200, got {n}"),
        ));
    }
    let settings = SweepSettings {
        time_s: time,
        // 0.1 m/s for this mass, so the first bracket is in the right range for any robot.
        initial_ns: (0.1 * mass).min(args.max_impulse),
        max_ns: args.max_impulse,
        tolerance_ns: args.tolerance,
        checks: args.checks,
    };
    // The walk's error already says that it was learning the skill.
    let bank = match method {
        Method::LcKmp => GeneratorSet::lc_kmp(&scenario)?,
        m => walking_generators(m, &scenario)?,
    };
    let modes = [Mode::ClosedLoop, Mode::OpenLoop];
    // Rough total for the bar: zero, ~6 doublings and ~7 halvings per sweep.
    let per = 14;
    let bar = crate::progress::Bar::new("push sweep", directions.len() * modes.len() * per);
    let mut total = directions.len() * modes.len() * per;
    let mut results: Vec<(PushDirection, Mode, DirectionSweep)> = Vec::new();
    for (i, &d) in directions.iter().enumerate() {
        for (j, &mode) in modes.iter().enumerate() {
            bar.label(&format!(
                "{} push, {}",
                d.name(),
                mode.name().replace('_', " ")
            ));
            let base = (i * modes.len() + j) * per;
            let mut n = 0;
            let r = sweep_direction(&scenario, &bank, mode, d, &settings, &mut |_t| {
                n += 1;
                total = total.max(base + n + 1);
                bar.set(base + n.min(per), total);
            })?;
            bar.set(base + per, total);
            results.push((d, mode, r));
        }
    }
    drop(bar);
    let mut dirs = serde_json::Map::new();
    for &d in &directions {
        let get = |m: Mode| {
            results
                .iter()
                .find(|(x, y, _)| *x == d && *y == m)
                .map(|r| &r.2)
        };
        let (c, o) = (get(Mode::ClosedLoop), get(Mode::OpenLoop));
        let ns = |r: Option<&DirectionSweep>| r.map(|r| r.largest_survived_ns);
        dirs.insert(
            d.name(),
            json!({
                "closed_loop_Ns": ns(c),
                "open_loop_Ns": ns(o),
                "closed_loop_mps": ns(c).map(|j| j / mass),
                "open_loop_mps": ns(o).map(|j| j / mass),
                "closed_loop": c,
                "open_loop": o,
                "capture_ceiling_Ns": c.or(o).and_then(|r| r.capture_ceiling_ns),
                "capture_ceiling_soonest_step_Ns":
                    c.or(o).and_then(|r| r.capture_ceiling_soonest_step_ns),
            }),
        );
    }
    let phases = match args.times {
        Some(n) => Some(sweep_phases(
            &scenario,
            &bank,
            &directions,
            &settings,
            time,
            n,
            mass,
        )?),
        None => None,
    };
    let mut report = json!({
        "scenario": scenario.name,
        "robot": scenario.robot.name,
        "generator": method.key(),
        "formulation": scenario.formulation.name,
        "mass_kg": mass,
        "time_s": time,
        "tolerance_Ns": args.tolerance,
        "max_impulse_Ns": args.max_impulse,
        "checks": args.checks,
        "criterion": "survived = did not fall and stopped on one foot; the threshold is the largest impulse survived with every impulse checked below it, down to half of it, survived",
        "step_adjustment": scenario.step_adjustment.enabled,
        "directions": serde_json::Value::Object(dirs),
    });
    if let (Some((per_phase, minimum)), Some(obj)) = (&phases, report.as_object_mut()) {
        obj.insert("phases".into(), per_phase.clone());
        obj.insert("minimum_over_phases".into(), minimum.clone());
    }
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        outln!(
            "push sweep: {} ({}, {} kg), push at t = {:.3} s, bracket {} N s",
            scenario.name,
            scenario.robot.name,
            mass,
            time,
            args.tolerance
        );
        outln!(
            "closed loop {} step adjustment; ceiling: analytic N-step capture limit (LIP, docs/method.md section 15)",
            if scenario.step_adjustment.enabled {
                "with"
            } else {
                "without"
            }
        );
        outln!("direction   closed loop          open loop            ceiling N=1 / 2 / 3 (N s)");
        for &d in &directions {
            let get = |m: Mode| {
                results
                    .iter()
                    .find(|(x, y, _)| *x == d && *y == m)
                    .map(|r| r.2.largest_survived_ns)
                    .unwrap_or(f64::NAN)
            };
            let (c, o) = (get(Mode::ClosedLoop), get(Mode::OpenLoop));
            let show = |v: [f64; 3]| format!("{:.1} / {:.1} / {:.1}", v[0], v[1], v[2]);
            let sweep = results.iter().find(|(x, _, _)| *x == d).map(|r| &r.2);
            let mut ceiling = sweep
                .and_then(|r| r.capture_ceiling_ns)
                .map(show)
                .unwrap_or_else(|| "-".into());
            if let Some(v) = sweep.and_then(|r| r.capture_ceiling_soonest_step_ns) {
                ceiling = format!("{ceiling}  (soonest step: {})", show(v));
            }
            outln!(
                "{:<10}  {:>6.2} N s ({:.3} m/s)  {:>6.2} N s ({:.3} m/s)  {ceiling}",
                d.name(),
                c,
                c / mass,
                o,
                o / mass
            );
        }
    }
    if let (Some((_, minimum)), false) = (&phases, args.json) {
        outln!(
            "minimum over {} push times in the cycle:",
            args.times.unwrap_or(0)
        );
        for &d in &directions {
            let m = &minimum[d.name().as_str()];
            outln!(
                "{:<10}  {:>6.2} N s (t = {:.3} s)  {:>6.2} N s (t = {:.3} s)",
                d.name(),
                m["closed_loop_Ns"].as_f64().unwrap_or(f64::NAN),
                m["closed_loop_time_s"].as_f64().unwrap_or(f64::NAN),
                m["open_loop_Ns"].as_f64().unwrap_or(f64::NAN),
                m["open_loop_time_s"].as_f64().unwrap_or(f64::NAN)
            );
        }
    }
    if let Some(dir) = &args.out {
        write_out(
            dir,
            &args,
            &scenario,
            mass,
            time,
            &directions,
            &results,
            &report,
        )?;
    }
    Ok(0)
}

/// `--times N`: the thresholds at `n` push times evenly spaced over the cycle that holds
/// `time` (from its start, mid double support), every direction and both loops; returns the
/// phases (`[{time_s, directions: {d: {closed_loop_Ns, open_loop_Ns, capture_ceiling_Ns}}}]`,
/// the ceiling as for the sweep at one time) and, per direction
/// and loop, the minimum over them with its push time, and whether the closed loop survived
/// at least the open loop's push at every time.
fn sweep_phases(
    scenario: &Scenario,
    bank: &GeneratorSet,
    directions: &[PushDirection],
    settings: &SweepSettings,
    time: f64,
    n: usize,
    mass: f64,
) -> anyhow::Result<(serde_json::Value, serde_json::Value)> {
    let starts = scenario.cycle_starts();
    let k = starts.iter().rposition(|&s| s <= time + 1e-9).unwrap_or(0);
    let (t0, tt) = (starts[k], scenario.footholds[k + 2].timing.step_time_s);
    let modes = [Mode::ClosedLoop, Mode::OpenLoop];
    let bar = crate::progress::Bar::new("push times", n * directions.len() * modes.len());
    let mut phases = Vec::with_capacity(n);
    // (direction, mode) -> (minimum N s, its time)
    let mut minimum: Vec<(PushDirection, Mode, f64, f64)> = Vec::new();
    let mut closed_at_least_open = true;
    for i in 0..n {
        // Whole milliseconds: the simulation applies a push at the first tick at or after it.
        let t = ((t0 + tt * i as f64 / n as f64) * 1e3).round() / 1e3;
        let at = SweepSettings {
            time_s: t,
            ..settings.clone()
        };
        let mut dirs = serde_json::Map::new();
        for (a, &d) in directions.iter().enumerate() {
            let mut ns = [0.0; 2];
            let (mut ceiling, mut soonest) = (None, None);
            for (b, &mode) in modes.iter().enumerate() {
                bar.label(&format!("t = {t:.3} s, {} push, {}", d.name(), mode.name()));
                let r = sweep_direction(scenario, bank, mode, d, &at, &mut |_| {})?;
                ns[b] = r.largest_survived_ns;
                ceiling = ceiling.or(r.capture_ceiling_ns);
                soonest = soonest.or(r.capture_ceiling_soonest_step_ns);
                bar.set(
                    (i * directions.len() + a) * modes.len() + b + 1,
                    n * directions.len() * modes.len(),
                );
                match minimum.iter_mut().find(|m| m.0 == d && m.1 == mode) {
                    Some(m) if ns[b] < m.2 => {
                        m.2 = ns[b];
                        m.3 = t;
                    }
                    Some(_) => {}
                    None => minimum.push((d, mode, ns[b], t)),
                }
            }
            // Within the bisection bracket, the closed loop is not worse.
            closed_at_least_open &= ns[0] + settings.tolerance_ns >= ns[1];
            dirs.insert(
                d.name(),
                json!({
                    "closed_loop_Ns": ns[0],
                    "open_loop_Ns": ns[1],
                    "capture_ceiling_Ns": ceiling,
                    "capture_ceiling_soonest_step_Ns": soonest,
                }),
            );
        }
        phases.push(json!({"time_s": t, "directions": serde_json::Value::Object(dirs)}));
    }
    drop(bar);
    let mut min = serde_json::Map::new();
    for &d in directions {
        let get = |m: Mode| {
            minimum
                .iter()
                .find(|x| x.0 == d && x.1 == m)
                .map(|x| (x.2, x.3))
                .unwrap_or((f64::NAN, f64::NAN))
        };
        let (c, o) = (get(Mode::ClosedLoop), get(Mode::OpenLoop));
        min.insert(
            d.name(),
            json!({
                "closed_loop_Ns": c.0,
                "closed_loop_mps": c.0 / mass,
                "closed_loop_time_s": c.1,
                "open_loop_Ns": o.0,
                "open_loop_mps": o.0 / mass,
                "open_loop_time_s": o.1,
            }),
        );
    }
    min.insert(
        "closed_loop_at_least_open_loop_at_every_time".into(),
        json!(closed_at_least_open),
    );
    min.insert("cycle".into(), json!(k));
    min.insert("times".into(), json!(n));
    Ok((
        serde_json::Value::Array(phases),
        serde_json::Value::Object(min),
    ))
}

/// The files of `push-sweep --out`.
#[allow(clippy::too_many_arguments)]
fn write_out(
    dir: &std::path::Path,
    args: &PushSweepArgs,
    scenario: &Scenario,
    mass: f64,
    time: f64,
    directions: &[PushDirection],
    results: &[(PushDirection, Mode, DirectionSweep)],
    report: &serde_json::Value,
) -> anyhow::Result<()> {
    use safegait::apps::output::OutputSet;
    use safegait::apps::push_sweep::{thresholds_csv, thresholds_figure, trials_csv};
    let rows: Vec<(String, String, &DirectionSweep)> = results
        .iter()
        .map(|(d, m, r)| (d.name().to_string(), m.name().to_string(), r))
        .collect();
    let mut out = OutputSet::new();
    out.add("trials.csv", trials_csv(&rows, mass));
    out.add("thresholds.csv", thresholds_csv(&rows, mass));
    let svg = thresholds_figure(&rows, mass, &scenario.name, time)?;
    out.add("thresholds.svg", svg.clone());
    out.add(
        "push_sweep.json",
        serde_json::to_string_pretty(report)? + "\n",
    );
    let files = crate::common::describe(
        &out,
        &[
            (
                "trials.csv",
                "every bisection run: direction, mode, trial, impulse, outcome",
            ),
            (
                "thresholds.csv",
                "the largest push survived and the smallest that failed, per direction and mode",
            ),
            ("thresholds.svg", "the thresholds by direction"),
            ("push_sweep.json", "the measurements (as --json)"),
            ("index.html", "this page"),
        ],
    );
    let inputs = vec![
        ("command".to_string(), crate::common::command_line()),
        (
            "scenario".into(),
            format!("{} ({})", scenario.name, scenario.path.display()),
        ),
        ("robot".into(), scenario.robot.name.clone()),
        ("mass".into(), format!("{mass} kg")),
        ("push time".into(), format!("{time:.3} s")),
        (
            "directions".into(),
            directions
                .iter()
                .map(|d| d.name())
                .collect::<Vec<_>>()
                .join(", "),
        ),
        ("bracket".into(), format!("{} N s", args.tolerance)),
        (
            "largest impulse tried".into(),
            format!("{} N s", args.max_impulse),
        ),
        (
            "criterion".into(),
            "survived = did not fall and stopped on one foot".into(),
        ),
    ];
    let table: Vec<Vec<String>> = rows
        .iter()
        .map(|(d, m, r)| {
            vec![
                d.clone(),
                m.replace('_', " "),
                format!("{:.2}", r.largest_survived_ns),
                format!("{:.3}", r.largest_survived_ns / mass),
                r.smallest_failed_ns
                    .map(|v| format!("{v:.2}"))
                    .unwrap_or_else(|| "—".into()),
                r.trials.len().to_string(),
            ]
        })
        .collect();
    let page = safegait::apps::pages::table_page(
        &format!("safegait push-sweep — {}", scenario.name),
        inputs,
        vec![(
            "Thresholds".to_string(),
            vec![
                "direction".into(),
                "mode".into(),
                "largest survived (N s)".into(),
                "as Δv (m/s)".into(),
                "smallest failed (N s)".into(),
                "trials".into(),
            ],
            table,
        )],
        &[("thresholds.svg".to_string(), svg)],
        files,
    );
    out.add("index.html", page);
    crate::common::write_outputs(&out, dir, args.json)
}

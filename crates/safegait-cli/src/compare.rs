//! `safegait compare`: LC-KMP against the baselines of the paper (Section VII-C, Tables III-V,
//! Figs. 10-11) on one of the paper's tasks.

use std::path::PathBuf;

use anyhow::Context;
use clap::Args;
use safegait::Task;
use safegait::apps::compare::{CompareConfig, compare_with_progress};
use safegait::apps::compare_walks::compare_walks_recorded;
use safegait::apps::compare_walks::{WALK_METHODS, WALK_SCENARIOS};
use safegait::apps::output::OutputSet;
use safegait::baselines::mpc::RowStrategy;
use safegait::walk::{Mode, Overrides, Scenario};

#[derive(Args, Debug)]
pub struct CompareArgs {
    /// A task of the paper: task1 (flat, 0.15 m steps) or task2 (0.25 / 0.20 m steps,
    /// +0.07 / -0.07 m heights).
    #[arg(long, value_name = "task1|task2", required_unless_present = "walk")]
    pub task: Option<String>,
    /// Instead of a task: the brake and robust tasks of Section VII-E2 (Fig. 16) in the
    /// walking simulation. Walks coman-brake and coman-push (closed loop) with LQR-DCM,
    /// NMPC, LC-KMP and the vanilla LMPC (no safety condition) and prints one table per
    /// scenario (fell, stopped, final speed, the runner's violation measures, CoP outside
    /// support, median plan time; on coman-push also the largest push of its kind survived);
    /// with --json one object per scenario with the methods under lqr_dcm, nmpc_sqp,
    /// vanilla_lmpc, lc_kmp. Exit 0 whatever the walks' outcomes.
    #[arg(long, conflicts_with_all = ["task", "rows"])]
    pub walk: bool,
    /// Print one JSON object on stdout (nothing else on stdout): every method under its name
    /// (lc_kmp, vanilla_lmpc, lmpc_safe, nmpc_sqp, lqr_dcm) and the paper's claims.
    #[arg(long)]
    pub json: bool,
    /// Write compare.md, compare.json, compare.csv (every method's trajectory in long
    /// format), trajectories.csv, the figures (fig10_com.svg, fig11_dcm.svg) and index.html
    /// here; with --walk: compare_walk.md, compare_walk.json, walk_trajectories.csv,
    /// fig16_com.svg and index.html.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Timed runs per method (median and min-max are reported; at least 20).
    #[arg(long, default_value_t = 20, value_name = "N")]
    pub runs: usize,
    /// How the MPC baselines put constraint rows into their QPs: `lazy` (default; added when
    /// violated, as LC-KMP's planner does) or `all` (every row from the start). The optimum is
    /// the same; only the time changes.
    #[arg(long, default_value = "lazy", value_name = "lazy|all")]
    pub rows: String,
}

pub fn run(args: CompareArgs) -> anyhow::Result<u8> {
    if args.walk {
        return run_walk(&args);
    }
    let Some(task) = &args.task else {
        return Err(anyhow::Error::new(safegait::InputError::field(
            "--task",
            "give --task task1|task2 or --walk",
        )));
    };
    let task: Task = task.parse()?;
    if args.runs < 20 {
        return Err(anyhow::Error::new(safegait::InputError::field(
            "--runs",
            format!("need at least 20 timed runs per method, got {}", args.runs),
        )));
    }
    let row_strategy = match args.rows.as_str() {
        "lazy" => RowStrategy::Lazy,
        "all" => RowStrategy::All,
        other => {
            return Err(anyhow::Error::new(safegait::InputError::field(
                "--rows",
                format!("unknown row strategy {other:?}; expected lazy or all"),
            )));
        }
    };
    let config = CompareConfig {
        runs: args.runs,
        row_strategy,
    };
    let cmp = {
        let bar = crate::progress::Bar::new(&format!("compare {}", task.name()), args.runs + 1);
        let mut cb = bar.callback();
        compare_with_progress(task, &config, &mut cb).context("running the comparison")?
    };
    let json = cmp.json();
    let markdown = cmp.markdown();
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&json)?);
    } else {
        out!("{markdown}");
    }
    if let Some(dir) = &args.out {
        let mut out = OutputSet::new();
        out.add("compare.md", markdown.clone());
        out.add("compare.json", serde_json::to_string_pretty(&json)? + "\n");
        out.add("compare.csv", cmp.long_csv());
        out.add("trajectories.csv", cmp.trajectories_csv());
        let figures = cmp.plots()?;
        for (name, svg) in &figures {
            out.add(name.clone(), svg.clone());
        }
        let files = crate::common::describe(&out, &FILES);
        let inputs = vec![
            ("command".to_string(), crate::common::command_line()),
            ("task".into(), task.name().to_string()),
            ("robot".into(), "walker2 (the paper's)".into()),
            ("timed runs per method".into(), args.runs.to_string()),
            ("MPC rows".into(), args.rows.clone()),
        ];
        let page = safegait::apps::pages::markdown_page(
            &format!("safegait compare — {}", task.name()),
            inputs,
            &markdown,
            &figures,
            files,
        );
        out.add("index.html", page);
        crate::common::write_outputs(&out, dir, args.json)?;
    }
    Ok(0)
}

/// `compare --walk`: Section VII-E2 in the walking simulation.
fn run_walk(args: &CompareArgs) -> anyhow::Result<u8> {
    let scenarios = WALK_SCENARIOS
        .iter()
        .map(|name| Scenario::resolve(name, &Overrides::default()))
        .collect::<Result<Vec<_>, _>>()?;
    let cmp = {
        let bar = crate::progress::Bar::new("compare --walk", scenarios.len() * WALK_METHODS.len());
        let mut cb = bar.callback();
        compare_walks_recorded(
            &scenarios,
            &WALK_METHODS,
            Mode::ClosedLoop,
            args.out.is_some(),
            &mut cb,
        )
        .context("running the walking comparison")?
    };
    let json = cmp.json();
    let markdown = cmp.markdown();
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&json)?);
    } else {
        out!("{markdown}");
    }
    if let Some(dir) = &args.out {
        let mut out = OutputSet::new();
        out.add("compare_walk.md", markdown.clone());
        out.add(
            "compare_walk.json",
            serde_json::to_string_pretty(&json)? + "\n",
        );
        out.add("walk_trajectories.csv", cmp.trajectories_csv());
        let figures = vec![("fig16_com.svg".to_string(), cmp.fig16()?)];
        for (name, svg) in &figures {
            out.add(name.clone(), svg.clone());
        }
        let files = crate::common::describe(&out, &FILES);
        let inputs = vec![
            ("command".to_string(), crate::common::command_line()),
            ("scenarios".into(), WALK_SCENARIOS.join(", ")),
            ("methods".into(), WALK_METHODS.map(|m| m.label()).join(", ")),
            ("mode".into(), "closed loop".into()),
        ];
        let page = safegait::apps::pages::markdown_page(
            "safegait compare --walk — the brake and robust tasks (Section VII-E2)",
            inputs,
            &markdown,
            &figures,
            files,
        );
        out.add("index.html", page);
        crate::common::write_outputs(&out, dir, args.json)?;
    }
    Ok(0)
}

/// What each file of `compare --out` (and `compare --walk --out`) holds (docs/outputs.md).
const FILES: [(&str, &str); 11] = [
    ("compare.md", "the tables (as printed)"),
    ("compare.json", "the measurements (as --json)"),
    (
        "compare.csv",
        "every method's trajectory in long format: CoM state, DCM, CoP, phase, DCM and support bounds",
    ),
    (
        "trajectories.csv",
        "CoM and DCM of every method, one column per method and quantity",
    ),
    ("fig10_com.svg", "CoM of every method (cf. Fig. 10)"),
    (
        "fig11_dcm.svg",
        "DCM at the second step of every method (cf. Fig. 11)",
    ),
    ("compare_walk.md", "the tables (as printed)"),
    ("compare_walk.json", "the measurements (as --json)"),
    (
        "walk_trajectories.csv",
        "every tick of every walk in long format",
    ),
    (
        "fig16_com.svg",
        "simulated CoM of every method (cf. Fig. 16)",
    ),
    ("index.html", "this page"),
];

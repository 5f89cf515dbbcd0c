//! `safegait plan`: one two-step plan on a built-in task or a footholds file.

use std::path::PathBuf;

use clap::Args;
use safegait::apps::output::{
    OutputSet, footholds_csv, plan_csv, plan_json, reference_csv, support_csv,
};
use safegait::baselines::Method;
use safegait::plan::{Plan, PlanError, PlanRequest};
use safegait::{Footholds, Task};

use crate::EXIT_UNSAFE;
use crate::common::SkillArgs;

#[derive(Args, Debug)]
pub struct PlanArgs {
    /// A task of the paper: task1 (flat, 0.15 m steps) or task2 (0.25 / 0.20 m steps,
    /// +0.07 / -0.07 m heights). Default: task2.
    #[arg(long, value_name = "task1|task2", conflicts_with = "footholds")]
    pub task: Option<String>,
    /// Footholds TOML: previous, current, next = [x, y, z] (m) and support = "right"|"left".
    #[arg(long, value_name = "FILE")]
    pub footholds: Option<PathBuf>,
    #[command(flatten)]
    pub skill: SkillArgs,
    /// Start from this CoM state instead of the first desired point: a TOML or JSON file
    /// with c = [x, y, z] (m), and optionally dc (m/s) and ddc (m/s^2) (default 0), world
    /// frame (docs/outputs.md, "State files").
    #[arg(long, value_name = "FILE")]
    pub state: Option<PathBuf>,
    /// Write plan.csv, support.csv, reference.csv, footholds.csv, report.json, SVG plots
    /// and index.html (one page with everything) here.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Print one JSON object with the measurements on stdout (nothing else on stdout).
    #[arg(long)]
    pub json: bool,
    /// Return (and write) a plan even if it violates a safety constraint; the report says so.
    #[arg(long)]
    pub allow_unsafe: bool,
    /// Do not draw plots with --out.
    #[arg(long)]
    pub no_plots: bool,
}

pub fn run(args: PlanArgs) -> anyhow::Result<u8> {
    let robot = args.skill.robot()?;
    let task = match (&args.task, &args.footholds) {
        (Some(t), _) => Some(t.parse::<Task>()?),
        (None, Some(_)) => None,
        (None, None) => Some(Task::Task2),
    };
    let footholds = match &args.footholds {
        Some(path) => Footholds::from_file(path)?,
        None => task.unwrap_or(Task::Task2).footholds(&robot),
    };
    let state = match &args.state {
        Some(path) => Some(safegait::model::state::read_state_file(path)?),
        None => None,
    };
    let skill = args.skill.learn_for(&robot)?;
    let mut request = PlanRequest::new(footholds);
    if let Some(st) = state {
        request = request.with_state(st);
    }
    // The planner validates the request (reach, rise, crossing feet: the typed error names
    // the step, phase, time and family); an infeasible request names the file it came from.
    let (plan, unsafe_plan) = match skill.plan(&request) {
        Ok(p) => (p, false),
        Err(PlanError::Unsafe { plan, .. }) => (*plan, true),
        Err(e) => {
            let infeasible = matches!(e, PlanError::Infeasible(_));
            let mut e = anyhow::Error::new(safegait::Error::Plan(e)).context("planning");
            if let Some(p) = &args.state {
                e = e.context(format!("from the state in {}", p.display()));
            }
            if infeasible && let Some(p) = &args.footholds {
                e = e.context(p.display().to_string());
            }
            return Err(e);
        }
    };
    let state_source = args
        .state
        .as_ref()
        .map(|p| format!("state file {}", p.display()));
    let report_json = plan_json(&plan, task, &robot.name, state_source.as_deref());
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&report_json)?);
    } else {
        out!("{}", plan.report);
        print_paper_comparison(&plan, task);
    }
    if unsafe_plan && !args.allow_unsafe {
        eprintln!(
            "error: the plan violates a safety constraint ({}, by {:.3e}); nothing written. Pass --allow-unsafe to write it anyway.",
            plan.report
                .violation_worst
                .map(|l| l.to_string())
                .as_deref()
                .unwrap_or("?"),
            plan.report.violation_max_dense
        );
        return Ok(EXIT_UNSAFE);
    }
    if unsafe_plan {
        eprintln!("warning: writing a plan that violates a safety constraint (--allow-unsafe)");
    }
    if let Some(dir) = &args.out {
        let mut out = OutputSet::new();
        out.add("plan.csv", plan_csv(&plan));
        out.add("support.csv", support_csv(&plan));
        out.add("reference.csv", reference_csv(&skill, &plan));
        out.add("footholds.csv", footholds_csv(&plan));
        out.add(
            "report.json",
            serde_json::to_string_pretty(&report_json)? + "\n",
        );
        let figures = if args.no_plots {
            Vec::new()
        } else {
            safegait::apps::report::plan_plots(&skill, &plan)?
        };
        for (name, svg) in &figures {
            out.add(name.clone(), svg.clone());
        }
        let files = crate::common::describe(&out, &FILES);
        let page = safegait::apps::pages::plan_page(
            &plan,
            task,
            page_inputs(&args, task, &robot.name, &plan),
            &figures,
            files,
        );
        out.add("index.html", page);
        crate::common::write_outputs(&out, dir, args.json)?;
    }
    Ok(0)
}

/// What each file of `plan --out` holds (docs/outputs.md).
const FILES: [(&str, &str); 11] = [
    (
        "plan.csv",
        "the plan on the 1 ms grid: CoM state, true DCM, CoP, phase, DCM bounds, omega and its bounds, support id",
    ),
    (
        "support.csv",
        "the vertices of the support polygon of each phase (support_id of plan.csv)",
    ),
    (
        "reference.csv",
        "the GMR reference (mean and covariance) in the world frame",
    ),
    ("footholds.csv", "the three footholds"),
    ("report.json", "the measurements (as --json)"),
    ("demos.svg", "demonstrations and GMM (cf. Fig. 7)"),
    (
        "com.svg",
        "CoM with the GMR reference and the desired points (cf. Fig. 8)",
    ),
    ("dcm.svg", "DCM inside the capture regions (cf. Fig. 9)"),
    (
        "cop.svg",
        "implied CoP inside the support, top view, CoP margin",
    ),
    ("summary.svg", "the main panels on one page"),
    ("index.html", "this page"),
];

/// The inputs and settings shown on the page.
fn page_inputs(
    args: &PlanArgs,
    task: Option<Task>,
    robot: &str,
    plan: &Plan,
) -> Vec<(String, String)> {
    let e = plan
        .samples
        .first()
        .copied()
        .unwrap_or_else(safegait::model::Eta::zeros);
    let v = |a: usize| {
        let f = |x: f64| safegait::util::table::fixed(x, 4);
        format!("[{}, {}, {}]", f(e[a]), f(e[a + 1]), f(e[a + 2]))
    };
    vec![
        ("command".into(), crate::common::command_line()),
        (
            "task".into(),
            match (task, &args.footholds) {
                (Some(t), _) => t.name().to_string(),
                (None, Some(p)) => format!("footholds file {}", p.display()),
                (None, None) => "—".into(),
            },
        ),
        ("robot".into(), robot.to_string()),
        (
            "demonstrations".into(),
            args.skill
                .demos
                .as_ref()
                .map(|d| d.display().to_string())
                .unwrap_or_else(|| "built-in Walker2 set".into()),
        ),
        ("formulation".into(), plan.report.formulation.clone()),
        ("GMM components".into(), args.skill.components.to_string()),
        (
            "initial state".into(),
            match &args.state {
                Some(p) => format!("state file {}", p.display()),
                None => "the first desired point (t = 0)".into(),
            },
        ),
        ("c(0) (m)".into(), v(0)),
        ("dc(0) (m/s)".into(), v(3)),
        ("ddc(0) (m/s^2)".into(), v(6)),
        (
            "support foot".into(),
            plan.footholds.support.name().to_string(),
        ),
    ]
}

fn print_paper_comparison(plan: &Plan, task: Option<Task>) {
    let Some(task) = task else { return };
    let p = safegait::apps::paper::paper_numbers(Method::LcKmp, task);
    let (Some(pmax), Some(pmean)) = (p.dcm_max_m, p.dcm_mean_m) else {
        return;
    };
    let d = &plan.report.dcm_error_second_step_m;
    outln!(
        "DCM error over the second step vs paper Tables III/IV ({}):",
        task.name()
    );
    outln!("                 ours x   paper x   ours y   paper y");
    outln!(
        "  max (m)        {:.4}   {:.4}    {:.4}   {:.4}",
        d.max[0],
        pmax[0],
        d.max[1],
        pmax[1]
    );
    outln!(
        "  mean (m)       {:.4}   {:.4}    {:.4}   {:.4}",
        d.mean[0],
        pmean[0],
        d.mean[1],
        pmean[1]
    );
}

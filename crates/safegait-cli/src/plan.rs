//! `safegait plan`: one two-step plan on a built-in task or a footholds file.

use std::path::PathBuf;

use anyhow::Context;
use clap::Args;
use safegait::apps::output::{OutputSet, footholds_csv, plan_csv, plan_json, reference_csv};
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
    /// Write plan.csv, reference.csv, footholds.csv, report.json and SVG plots here.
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
    let skill = args.skill.learn_for(&robot)?;
    let request = PlanRequest::new(footholds);
    // The planner validates the request (reach, rise, crossing feet: the typed error names
    // the step, phase, time and family); an infeasible request names the file it came from.
    let (plan, unsafe_plan) = match skill.plan(&request) {
        Ok(p) => (p, false),
        Err(PlanError::Unsafe { plan, .. }) => (*plan, true),
        Err(e @ PlanError::Infeasible(_)) => {
            let e = anyhow::Error::new(safegait::Error::Plan(e));
            return Err(match &args.footholds {
                Some(p) => e.context(p.display().to_string()),
                None => e,
            });
        }
        Err(e) => return Err(anyhow::Error::new(safegait::Error::Plan(e))).context("planning"),
    };
    let report_json = plan_json(&plan, task, &robot.name);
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
        out.add("reference.csv", reference_csv(&skill, &plan));
        out.add("footholds.csv", footholds_csv(&plan));
        out.add(
            "report.json",
            serde_json::to_string_pretty(&report_json)? + "\n",
        );
        if !args.no_plots {
            for (name, svg) in safegait::apps::report::plan_plots(&skill, &plan)? {
                out.add(name, svg);
            }
        }
        crate::common::write_outputs(&out, dir, args.json)?;
    }
    Ok(0)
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

//! `safegait levers`: the lever study of docs/method.md section 7 (which departures from the paper
//! are needed to meet every criterion at once).

use clap::Args;
use safegait::Task;
use safegait::apps::study::{self, Levers};

use crate::common::SkillArgs;

#[derive(Args, Debug)]
pub struct LeversArgs {
    /// Tasks to measure (task1, task2); default both.
    #[arg(long, value_name = "task1|task2")]
    pub task: Vec<String>,
    #[command(flatten)]
    pub skill: SkillArgs,
    /// Print the rows as one JSON object instead of a Markdown table.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: LeversArgs) -> anyhow::Result<u8> {
    let robot = args.skill.robot()?;
    let (set, source) = args.skill.demos()?;
    let tasks: Vec<Task> = if args.task.is_empty() {
        vec![Task::Task1, Task::Task2]
    } else {
        args.task
            .iter()
            .map(|t| t.parse())
            .collect::<Result<_, _>>()?
    };
    // Every combination, or only the one the given formulation is made of.
    let combos = match &args.skill.formulation {
        None => Levers::all_combinations(),
        Some(_) => {
            let f = args.skill.formulation()?;
            vec![Levers::of(&f).ok_or_else(|| {
                anyhow::anyhow!(
                    "formulation {:?} is not a combination of the levers",
                    f.name
                )
            })?]
        }
    };
    let rows = study::run(&robot, &set, &source, &tasks, &combos)?;
    if args.json {
        outln!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({ "rows": rows }))?
        );
    } else {
        out!("{}", study::markdown(&rows));
    }
    Ok(0)
}

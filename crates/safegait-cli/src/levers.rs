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
    let rows = study::run(&robot, &set, &source, &tasks, &Levers::all_combinations())?;
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({ "rows": rows }))?
        );
    } else {
        print!("{}", study::markdown(&rows));
    }
    Ok(0)
}

//! Options and helpers shared by the subcommands.

use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::Args;
use safegait::demos::DemoSet;
use safegait::learn::skill::{Formulation, LearnConfig, Skill};
use safegait::plan::PlanError;
use safegait::{Error, Robot};

use crate::{EXIT_INPUT, EXIT_UNSAFE};

/// Robot, demonstrations and formulation: what a skill is learned from.
#[derive(Args, Debug, Clone)]
pub struct SkillArgs {
    /// Robot: a built-in name (walker2, coman) or a robot TOML file.
    #[arg(long, default_value = "walker2", value_name = "NAME|FILE")]
    pub robot: String,
    /// Demonstrations: a directory with manifest.toml and CSV files. Default: the built-in
    /// Walker2 set (the same as data/walker2), scaled to the robot when it differs.
    #[arg(long, value_name = "DIR")]
    pub demos: Option<PathBuf>,
    /// LC-KMP formulation: `safegait` (the default; meets every criterion, see
    /// docs/method.md section 7) or `paper` (Sections IV-VI as written).
    #[arg(long, value_name = "NAME")]
    pub formulation: Option<String>,
    /// Number of GMM components.
    #[arg(long, default_value_t = 8)]
    pub components: usize,
}

impl SkillArgs {
    pub fn robot(&self) -> anyhow::Result<Robot> {
        Ok(Robot::resolve(&self.robot)?)
    }

    pub fn formulation(&self) -> anyhow::Result<Formulation> {
        let name = self.formulation.as_deref().unwrap_or("safegait");
        Formulation::by_name(name).ok_or_else(|| {
            anyhow::Error::new(safegait::InputError::field(
                "--formulation",
                format!("unknown formulation {name:?}; expected safegait or paper"),
            ))
        })
    }

    /// The demonstrations and the robot they were recorded on.
    pub fn demos(&self) -> anyhow::Result<(DemoSet, Robot)> {
        match &self.demos {
            Some(dir) => Ok(DemoSet::load_dir_with_source(dir, Robot::resolve)?),
            None => {
                let set = safegait::demos::default_walker2_set()?;
                let source = source_robot(&set, None)?;
                set.check_step_time(&source)?;
                Ok((set, source))
            }
        }
    }

    /// Learn the skill for `robot` (already resolved from `--robot`).
    pub fn learn_for(&self, robot: &Robot) -> anyhow::Result<Skill> {
        let formulation = self.formulation()?;
        let (set, source) = self.demos()?;
        let mut config = LearnConfig::default();
        config.gmm.components = self.components;
        Skill::learn(robot, &set, &source, &config, &formulation).context("learning the skill")
    }
}

fn source_robot(set: &DemoSet, dir: Option<&Path>) -> anyhow::Result<Robot> {
    Robot::resolve(&set.source_robot).map_err(|e| {
        let e = e.with_field("robot");
        anyhow::Error::new(match dir {
            Some(d) => e.in_file(d.join("manifest.toml")),
            None => e,
        })
    })
}

/// Exit code for an error: 2 for anything the user's input caused (malformed or
/// inconsistent files, unknown names, infeasible requests, states that are not capturable),
/// 3 only for a plan that was computed but failed the dense verification (unsafe).
pub fn exit_code(e: &anyhow::Error) -> u8 {
    for cause in e.chain() {
        if let Some(Error::Plan(PlanError::Unsafe { .. })) = cause.downcast_ref::<Error>() {
            return EXIT_UNSAFE;
        }
        if let Some(PlanError::Unsafe { .. }) = cause.downcast_ref::<PlanError>() {
            return EXIT_UNSAFE;
        }
        if cause
            .downcast_ref::<safegait::walk::WalkError>()
            .is_some_and(|w| w.is_unsafe_plan())
        {
            return EXIT_UNSAFE;
        }
    }
    EXIT_INPUT
}

/// Write `out` into `dir` all at once (nothing appears unless every file is written) and,
/// unless stdout carries JSON, say what was written.
pub fn write_outputs(
    out: &safegait::apps::output::OutputSet,
    dir: &Path,
    json: bool,
) -> anyhow::Result<()> {
    out.write(dir)?;
    if !json {
        outln!(
            "wrote {} files to {}: {}",
            out.names().len(),
            dir.display(),
            out.names().join(", ")
        );
    }
    Ok(())
}

/// An input error about a library field, as the command-line flag that set it.
pub fn as_flag(mut e: safegait::InputError, flag: &str) -> safegait::InputError {
    e.field = Some(flag.to_string());
    e
}

/// A scenario error about a value given on the command line (`overrides.robot`) names the
/// flag that gave it (`--robot`).
pub fn override_flags(mut e: safegait::InputError) -> safegait::InputError {
    if let Some(f) = e
        .field
        .as_deref()
        .and_then(|f| f.strip_prefix("overrides."))
    {
        e.field = Some(format!("--{f}"));
    }
    e
}

/// The files of `out` (and `index.html`, written last) with what each holds, from `known`
/// (`(name, description)`); unknown names get an empty description.
pub fn describe(
    out: &safegait::apps::output::OutputSet,
    known: &[(&str, &str)],
) -> Vec<(String, String)> {
    let mut names: Vec<String> = out.names().iter().map(|s| s.to_string()).collect();
    if !names.iter().any(|n| n == "index.html") {
        names.push("index.html".into());
    }
    names
        .into_iter()
        .map(|n| {
            let d = known
                .iter()
                .find(|(k, _)| *k == n)
                .map(|(_, d)| d.to_string())
                .unwrap_or_default();
            (n, d)
        })
        .collect()
}

/// The command line as the user would type it (`safegait` and the arguments), for reports:
/// the same command gives the same page wherever the binary is.
pub fn command_line() -> String {
    std::iter::once("safegait".to_string())
        .chain(std::env::args().skip(1))
        .collect::<Vec<_>>()
        .join(" ")
}

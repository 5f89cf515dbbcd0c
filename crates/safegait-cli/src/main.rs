//! The `safegait` command-line tool: safe 3-D walking by constrained imitation learning.

/// `println!` on stdout that keeps going quietly once stdout is closed (a pager or `head`
/// quit early): the rest of the output is dropped, the work (and any `--out` files) still
/// completes, and the exit code is that of the work. Other write errors end the program with
/// exit code 2.
macro_rules! outln {
    ($($arg:tt)*) => { $crate::stdout::line(format_args!($($arg)*)) };
}

/// `print!` with the behaviour of [`outln!`].
macro_rules! out {
    ($($arg:tt)*) => { $crate::stdout::text(format_args!($($arg)*)) };
}

mod alloc_count;
mod stdout;

mod bench;
mod common;
mod compare;
mod demos;
mod levers;
mod plan;
mod progress;
mod push_sweep;
mod walk;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Exit code for bad input, impossible requests and infeasible plans.
pub const EXIT_INPUT: u8 = 2;
/// Exit code for a plan that violates a safety constraint (written only with --allow-unsafe).
pub const EXIT_UNSAFE: u8 = 3;

#[derive(Parser, Debug)]
#[command(
    name = "safegait",
    version,
    about = "Safe 3-D walking motions for humanoid robots by constrained imitation learning (LC-KMP with linearised capturability)",
    long_about = "safegait learns a walking skill from a few demonstrations (GMM/GMR + a kernelized movement primitive) \
and plans two-step centre-of-mass trajectories that keep the robot able to stop: the DCM stays in the one-step capture \
region during the first step and in the zero-step region (the next foot) during the second, with height, omega-viability, \
friction and CoP constraints, all checked on a 1 ms grid.\n\n\
Quick start:\n  \
safegait walk --out out                    walk the built-in `stairs` scenario (the main job): CSV, JSON, SVG plots\n  \
safegait walk stone --json                 another built-in scenario, one JSON object on stdout\n  \
safegait walk my.toml                      your scenario (docs/scenarios.md)\n  \
safegait plan --task task2 --out out       one two-step plan on the paper's 3-D task, CSV + SVG plots\n  \
safegait plan --footholds my.toml --json   your own footholds (README, 'File formats')\n  \
safegait push-sweep coman-push             the largest push a walk survives, per direction\n  \
safegait compare --task task2              LC-KMP against the paper's baselines\n\n\
Units: metres, seconds, radians; world frame x forward, y left, z up.\n\
Exit codes: 0 success, 2 bad input / impossible or infeasible request, 3 plan violates a safety constraint."
)]
struct Cli {
    /// No progress bars on stderr (they are also hidden when stderr is not a terminal).
    #[arg(long, global = true)]
    quiet: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Plan two safe steps on the paper's tasks or on your footholds.
    Plan(plan::PlanArgs),
    /// Walk a scenario (multi-step receding horizon) in the VHIP simulation with pushes.
    Walk(walk::WalkArgs),
    /// Largest push the walk survives, per direction, closed loop against open loop.
    PushSweep(push_sweep::PushSweepArgs),
    /// Compare LC-KMP with the baselines of the paper (vanilla LMPC, LMPC with 3-D
    /// capturability, NMPC by SQP, time-varying-DCM LQR) on task1 or task2.
    Compare(compare::CompareArgs),
    /// Generate demonstrations by ZMP preview control (regenerates data/walker2), or
    /// `demos import LOG --out DIR`: cut a continuous walking log into demonstrations.
    Demos(demos::DemosArgs),
    /// Latency of learning and replanning per stage, warm and cold, and how it scales.
    Bench(bench::BenchArgs),
    /// Measure the levers L1-L4 of docs/method.md section 7: all 16 combinations on both
    /// tasks, or with --formulation only that formulation's.
    Levers(levers::LeversArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    progress::set_quiet(cli.quiet);
    let result = match cli.command {
        Command::Plan(args) => plan::run(args),
        Command::Walk(args) => walk::run(args),
        Command::PushSweep(args) => push_sweep::run(args),
        Command::Compare(args) => compare::run(args),
        Command::Levers(args) => levers::run(args),
        Command::Bench(args) => bench::run(args),
        Command::Demos(args) => demos::run(args),
    };
    match result {
        Ok(code) => ExitCode::from(code),
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(common::exit_code(&e))
        }
    }
}

//! `safegait demos`: generate demonstrations by ZMP preview control (Kajita et al. 2003) with
//! the perturbations of docs/method.md section 9. With the defaults it regenerates the shipped
//! `data/walker2` byte for byte.

use std::path::PathBuf;

use clap::Args;
use safegait::Robot;
use safegait::demos::preview::{PreviewConfig, generate};

#[derive(Args, Debug)]
pub struct DemosArgs {
    /// Robot whose nominal gait is demonstrated: built-in name or robot TOML.
    #[arg(long, default_value = "walker2", value_name = "NAME|FILE")]
    pub robot: String,
    /// Number of demonstrations.
    #[arg(long, default_value_t = 4)]
    pub count: usize,
    /// Seed of the perturbations (step length, timing, bobbing, sensor noise).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Directory to write manifest.toml and demo_N.csv into (replaced atomically).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

pub fn run(args: DemosArgs) -> anyhow::Result<u8> {
    let robot = Robot::resolve(&args.robot)?;
    let mut cfg = PreviewConfig::for_robot(&robot);
    cfg.count = args.count;
    cfg.seed = args.seed;
    let set = generate(&cfg)?;
    set.write_dir(&args.out)?;
    outln!(
        "wrote {} demonstrations of {} (T = {} s) to {}",
        set.demos.len(),
        robot.name,
        set.step_time_s,
        args.out.display()
    );
    Ok(0)
}

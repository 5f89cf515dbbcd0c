//! Multi-step walking (paper Sections VII-D and VII-E): scenario files, footstep
//! generators, the receding horizon over the core planner, the closed-loop VHIP
//! simulation with pushes and a brake, and the walk's files and plots.
//!
//! ```no_run
//! use safegait::walk::{Mode, Overrides, Scenario, walk};
//! let scenario = Scenario::resolve("stairs", &Overrides::default())?;
//! let result = walk(&scenario, Mode::ClosedLoop, true)?;
//! assert!(result.summary.stopped && !result.summary.fell);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! - [`scenario`]: the TOML format (`docs/scenarios.md`) and its validation;
//! - [`footsteps`]: footholds and the `straight`, `stairs`, `stones`, `foothold` generators;
//! - [`generator`]: the [`WalkingGenerator`] trait (LC-KMP by default, or another
//!   generator: plan from the current state and the upcoming footholds);
//! - [`horizon`]: one skill per step timing, one plan per cycle, frame handling;
//! - [`runner`]: the tick loop (replanning, pushes, brake, fall and stop);
//! - [`output`]: `trajectory.csv`, `footsteps.csv`, `plans.csv`, the JSON report;
//! - [`plots`]: SVG plots like the paper's Figs. 13, 14 and 16;
//! - [`sweep`]: the largest push a walk survives (bisection on the impulse).

pub mod footsteps;
pub mod horizon;
pub mod runner;
pub mod scenario;
pub mod sweep;

pub use crate::plan::generator::{
    CycleReport, CycleRequest, Generated, GeneratorError, Trajectory, WalkingGenerator,
};
pub use footsteps::{Foothold, Segment, StepTiming};
pub use horizon::{CyclePlan, Outcome, SkillBank};
pub use runner::{
    Mode, ReplanEvent, Sample, WalkError, WalkResult, WalkSummary, Walker, walk, walk_with,
};
pub use scenario::{BUILTIN, Overrides, Scenario, SimSettings, StartState};

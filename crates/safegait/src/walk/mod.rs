//! Multi-step walking (paper Sections VII-D and VII-E): scenario files, footstep
//! generators, the receding horizon over the core planner, the closed-loop VHIP
//! simulation with pushes and a brake, and what it measured (files and plots are
//! the applications' `apps` module, feature `apps`).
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
//! - [`generators`]: one [`Generator`](crate::plan::Generator) per step timing (LC-KMP by
//!   default, or a baseline, or your own);
//! - [`horizon`]: one plan per cycle;
//! - [`runner`]: the tick loop (replanning, pushes, brake, fall and stop);
//! - [`step_adjust`]: push recovery (replanning inside the step, step adjustment);
//! - [`sweep`]: the largest push a walk survives (bisection on the impulse).

pub mod footsteps;
pub mod generators;
pub mod horizon;
pub mod runner;
pub mod scenario;
pub mod step_adjust;
pub mod sweep;

pub use footsteps::{Foothold, Segment, StepTiming};
pub use generators::GeneratorSet;
pub use horizon::CyclePlan;
pub use runner::{
    Mode, ReplanEvent, Sample, WalkError, WalkResult, WalkSummary, Walker, walk, walk_with,
};
pub use scenario::{BUILTIN, Overrides, Scenario, SimSettings, StartState, builtin_text};
pub use step_adjust::{StepAdjustSettings, StepAdjustment, SteppingRegion};

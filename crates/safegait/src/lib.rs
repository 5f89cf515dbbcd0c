//! # safegait
//!
//! Safe 3-D walking for humanoid robots by constrained imitation learning: the method of
//! "Safe and Adaptive 3-D Locomotion via Constrained Task-Space Imitation Learning"
//! (linearised 3-D capturability constraints on a linearly constrained kernelized movement
//! primitive learned from a few demonstrations).
//!
//! Learn a skill from demonstrations once, then plan two steps at a time — three footholds
//! in, a centre-of-mass trajectory out that keeps the robot able to stop on the next foot,
//! checked on a 1 ms grid:
//!
//! ```
//! use safegait::prelude::*;
//!
//! # fn main() -> Result<(), safegait::Error> {
//! // The shipped Walker2 demonstrations, the default formulation.
//! let skill = Skill::builder(Robot::walker2()).learn()?;
//! let mut planner = skill.planner(); // owns a share of the skill; warm-starts replans
//!
//! // The paper's Task 2: steps of 0.25 m and 0.20 m, up 7 cm then down 7 cm.
//! let footholds = Task::Task2.footholds(skill.robot());
//! let plan = planner.plan(&PlanRequest::new(footholds))?;
//! assert!(plan.report.verified);
//!
//! // Sample the CoM at 1 kHz, as a control loop would (no allocation per sample).
//! let mut eta = [0.0; 9]; // [c, dc, ddc] in m, m/s, m/s^2
//! let steps = (plan.duration() * 1000.0).round() as usize;
//! for k in 0..=steps {
//!     plan.eval_into(k as f64 * 1e-3, &mut eta);
//! }
//! // The plan ends at rest over the next foothold.
//! assert!(eta[3].abs() < 1e-9 && eta[4].abs() < 1e-9);
//! assert!((eta[0] - footholds.next.x).abs() < 0.02);
//!
//! // A control loop replans into the same plan: its buffers are reused, and a verified warm
//! // replan allocates nothing (`tests/alloc.rs`).
//! let mut plan = plan;
//! let state = plan.eval(0.0);
//! let replan = PlanRequest { initial_state: Some(state), ..PlanRequest::new(footholds) };
//! planner.plan_into(&replan, &mut plan)?;
//! assert!(plan.report.verified);
//! # Ok(()) }
//! ```
//!
//! Layers, from the bottom (each imports only from those below; `docs/architecture.md`):
//! [`model`] (robot, footholds, state, request) -> [`capture`] and [`constraints`]
//! (capture regions and the rows of Section IV) -> [`demos`] and [`learn`] (Section V) ->
//! [`plan`] (the planner, Sections IV-VI) -> [`sim`] and [`walk`] (the receding horizon in a
//! VHIP simulation) -> [`baselines`] (the paper's comparison methods) -> `apps` (feature
//! `apps`: benchmarks, studies, comparisons, result files and plots).
//!
//! Features: `plots` (SVG figures, with plotters), `cross-check` (the Clarabel reference
//! solver the tests check the planner's solver against), `apps` (implies `plots`). None is
//! on by default; the command-line tool turns them all on.

pub mod baselines;
pub mod capture;
pub mod constraints;
pub mod demos;
pub mod error;
pub mod learn;
pub mod model;
pub mod plan;
pub mod prelude;
pub mod qp;
pub mod sim;
#[doc(hidden)]
pub mod util;
pub mod walk;

#[cfg(feature = "apps")]
pub mod apps;

pub use error::{Error, Result};
pub use learn::{LearnError, Skill};
pub use model::{Eta, Footholds, InputError, Interval, PlanRequest, Robot, Side, Task};
pub use plan::{Plan, PlanError, Planner};

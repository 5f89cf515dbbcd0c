//! The model layer: what a plan is about, before any method is applied.
//!
//! - [`robot`]: the robot's parameters (paper Table I, Section VII-E), support sides,
//!   robot files;
//! - [`footholds`]: the three footholds of a plan `d^{i-1}, d^i, d^{i+1}`, the paper's
//!   tasks and footholds files;
//! - [`state`]: the 9-D CoM state `eta = [c, dc, ddc]` (Section V-A);
//! - [`request`]: a plan request and its validation into a [`ValidRequest`];
//! - [`reach`]: whether both steps of a plan are within the robot's reach;
//! - [`vhip`]: the variable-height inverted pendulum's omega, DCM and CoP (eqs. 7-9);
//! - [`error`]: located input errors (file, line, field);
//! - [`limits`]: the documented range of every number an input file gives;
//! - [`toml_util`]: TOML parsing with located errors, shared by every loader.
//!
//! Nothing here imports from a layer above (see `docs/architecture.md`).

pub mod error;
pub mod footholds;
pub mod limits;
pub mod reach;
pub mod request;
pub mod robot;
pub mod state;
#[doc(hidden)]
pub mod toml_util;
pub mod vhip;

pub use error::{InputError, num};
pub use footholds::{Footholds, Task, yaw_difference};
pub use reach::{ReachError, ReachLimit, StepOnto, check_reach};
pub use request::{PlanRequest, RequestError, TimedState, ValidRequest};
pub use robot::{Interval, Robot, Side, StepTiming, TurnLimits};
pub use state::Eta;

//! # safegait
//!
//! Safe 3-D walking for humanoid robots by constrained imitation learning: the method of
//! "Safe and Adaptive 3-D Locomotion via Constrained Task-Space Imitation Learning"
//! (linearised 3-D capturability constraints on a linearly constrained kernelized movement
//! primitive learned from a few demonstrations).

pub mod baselines;
pub mod capture;
pub mod constraints;
pub mod demos;
pub mod error;
pub mod learn;
pub mod model;
pub mod plan;
pub mod qp;
pub mod sim;
#[doc(hidden)]
pub mod util;
pub mod walk;

#[cfg(feature = "apps")]
pub mod apps;

pub use error::{Error, Result};
pub use learn::LearnError;
pub use model::{Footholds, InputError, Interval, Robot, Side, Task};

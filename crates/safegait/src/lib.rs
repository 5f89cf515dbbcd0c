//! # safegait
//!
//! Safe 3-D walking for humanoid robots by constrained imitation learning: the method of
//! "Safe and Adaptive 3-D Locomotion via Constrained Task-Space Imitation Learning"
//! (linearised 3-D capturability constraints on a linearly constrained kernelized movement
//! primitive learned from a few demonstrations).

pub mod adapt;
pub mod baselines;
pub mod bench;
pub mod capture;
pub mod constraints;
pub mod demos;
pub mod diagnose;
pub mod error;
pub mod footsteps;
pub mod io;
pub mod learn;
pub mod planner;
pub mod qp;
pub mod report;
pub mod rng;
pub mod robot;
pub mod sim;
pub mod simd;
pub mod skill;
pub mod state;
pub mod straightforward;
pub mod study;
pub mod walk;

pub use error::{Error, InputError, LearnError, Result};
pub use footsteps::{Footholds, Task};
pub use robot::{Interval, Robot, Side};

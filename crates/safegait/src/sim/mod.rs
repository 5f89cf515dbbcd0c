//! Closed-loop simulation of the model the method is built on: the variable-height inverted
//! pendulum (VHIP, eqs. 7-8) as a point mass, integrated at 1 kHz.
//!
//! - [`vhip`]: the point-mass dynamics `ddc_xy = omega^2 (c_xy - p)`,
//!   `omega^2 = (g + ddc_z) / (c_z - d_z)` (eqs. 7-8), with the inputs held over one control
//!   period and a classical RK4 step (its error is tested against the LIP closed form).
//! - [`controller`]: the DCM-tracking CoP law of Englsberger et al. 2015 written around the
//!   plan's own CoP, clamped to the support region of the current phase, and a PD height
//!   controller with feed-forward acceleration and a unilateral vertical force.
//! - [`push`]: external pushes as instantaneous velocity changes.
//! - [`fall`]: when the robot has fallen (its DCM left every capture region it can still
//!   reach, or its CoM height left the leg's range) and when it has stopped.
//!
//! The receding-horizon walk that drives this simulation is [`crate::walk`].

pub mod controller;
pub mod fall;
pub mod push;
pub mod vhip;

pub use controller::{Command, Gains, Reference, control, project_onto_polygon};
pub use fall::{
    FallReason, StanceInfo, captures, check_fall, is_stopped, stance_region, stance_region_with,
    viable_capture_region,
};
pub use push::{Push, PushDirection, PushSize};
pub use vhip::{Vhip, VhipInput, VhipState};

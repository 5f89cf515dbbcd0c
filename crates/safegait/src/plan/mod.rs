//! The planning layer: a learned [`Skill`](crate::learn::Skill) + a request -> a verified
//! two-step [`Plan`] (Sections IV-VI).
//!
//! One file per step of a plan: the request as a canonical-frame problem (`problem.rs`,
//! [`frame`], [`desired`]), the lazy row generation (`planner.rs`, with the scans of
//! `scan.rs` and the rows at single times of `point_rows.rs`), the evaluation at 1 kHz (`evaluate.rs`), the report and the errors. The
//! [`generator`] traits are what LC-KMP and every baseline implement, and [`verify`] checks
//! any trajectory against the rows of Section IV.

pub mod desired;
mod error;
mod evaluate;
pub mod frame;
pub mod generator;
mod lckmp;
mod planner;
mod point_rows;
pub(crate) mod problem;
mod report;
mod scan;
mod settings;
mod two_step;
pub mod verify;

pub use desired::{DesiredPoint, desired_points, desired_points_with_heights, desired_times};
pub use error::PlanError;
pub use frame::Frame;
pub use generator::{
    Generated, Generator, GeneratorError, Outcome, SolveStats, Trajectory, Verification,
};
pub use lckmp::LcKmp;
pub use planner::Planner;
pub use report::{DcmErrors, FamilyViolations, PlanReport, QpStats, StageTiming, Timing, Warning};
pub use settings::{PlannerSettings, SearchSettings};
pub use two_step::Plan;
pub use verify::verify_trajectory;

pub use crate::model::PlanRequest;

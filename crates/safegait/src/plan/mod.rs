//! The planning layer: a learned [`Skill`](crate::learn::Skill) + a validated request ->
//! a verified two-step [`Plan`] (Sections IV-VI).

pub mod desired;
pub mod generator;
mod planner;

pub use planner::*;

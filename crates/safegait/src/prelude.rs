//! What a program that plans needs, in one import: `use safegait::prelude::*;`.

pub use crate::demos::DemoSet;
pub use crate::error::{Error, Result};
pub use crate::learn::{Formulation, LearnConfig, LearnError, Skill, SkillBuilder};
pub use crate::model::{Eta, Footholds, InputError, PlanRequest, Robot, Side, Task};
pub use crate::plan::{
    Generated, Generator, GeneratorError, LcKmp, Plan, PlanError, PlanReport, Planner,
    PlannerSettings, Trajectory,
};

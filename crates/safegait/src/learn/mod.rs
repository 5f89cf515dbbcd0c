//! The learning layer (Section V): GMM by EM (eq. 29), GMR, the Gaussian kernel with its
//! derivative blocks, the KMP basis (eqs. 30-34), and the [`Skill`]: everything a plan
//! needs that depends on the demonstrations and the robot but not on the footholds.

pub mod error;
pub mod gmm;
pub mod gmr;
pub mod kernel;
pub mod kmp;
pub mod reference;
pub mod skill;

pub use error::LearnError;
pub use skill::{ConstraintTimes, Formulation, LearnConfig, Skill, SkillBuilder, ViaMode};

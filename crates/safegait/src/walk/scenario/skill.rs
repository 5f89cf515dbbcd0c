//! The robot of a scenario and what its skill is learned from (`robot`, `mass_kg`,
//! `[skill]`).

use std::path::{Path, PathBuf};

use crate::demos::DemoSet;
use crate::learn::skill::{Formulation, LearnConfig};
use crate::model::InputError;
use crate::model::robot::Robot;

use super::Overrides;
use crate::model::limits::{COMPONENTS, MASS_RANGE_KG};

use super::file::{Loc, ScenarioFile, SkillTable, counted, ranged};

/// A path written in the scenario, relative to the scenario's directory (`base_dir`) when
/// such a file exists there; names of built-in robots stay names.
pub(super) fn relative(base_dir: Option<&Path>, s: &str) -> String {
    match base_dir {
        Some(d) if !Path::new(s).is_absolute() && Robot::builtin(s).is_none() => {
            let p = d.join(s);
            if p.exists() {
                p.to_string_lossy().into_owned()
            } else {
                s.to_string()
            }
        }
        _ => s.to_string(),
    }
}

/// The robot (an override replaces the scenario's) and the mass.
pub(super) fn robot(
    file: &ScenarioFile,
    loc: &Loc,
    base_dir: Option<&Path>,
    overrides: &Overrides,
) -> Result<(Robot, Option<f64>), InputError> {
    let rel = |s: &str| relative(base_dir, s);
    // Robot.
    let robot = match &overrides.robot {
        Some(r) => Robot::resolve(r).map_err(|e| e.with_field("overrides.robot"))?,
        None => {
            let name = file.robot.clone().unwrap_or_else(|| "walker2".to_string());
            Robot::resolve(&rel(&name)).map_err(|e| {
                if e.file.is_some() {
                    e
                } else {
                    let m = e.message.clone();
                    loc.err("", None, "robot", m)
                }
            })?
        }
    };
    let mass_kg = match file.mass_kg {
        Some(m) => Some(ranged(
            loc,
            ("", None, "mass_kg"),
            m,
            MASS_RANGE_KG,
            "kg",
            "the robot's mass",
        )?),
        None => None,
    };

    Ok((robot, mass_kg))
}

/// What the skill is learned from.
pub(super) struct SkillSpec {
    pub(super) demos: DemoSet,
    pub(super) source_robot: Robot,
    pub(super) formulation: Formulation,
    pub(super) learn: LearnConfig,
}

/// The `[skill]` table: the demonstrations, the robot they were recorded on, the
/// formulation and the learning settings (overrides replace the scenario's).
pub(super) fn skill(
    skill: Option<SkillTable>,
    loc: &Loc,
    base_dir: Option<&Path>,
    overrides: &Overrides,
) -> Result<SkillSpec, InputError> {
    let rel = |s: &str| relative(base_dir, s);
    // Skill.
    let skill = skill.unwrap_or_default();
    let demos = match (&overrides.demos, skill.demos.as_deref()) {
        (Some(dir), _) => DemoSet::load_dir(dir)?,
        (None, None) | (None, Some("walker2")) => crate::demos::default_walker2_set()?,
        (None, Some(d)) => {
            let dir = match base_dir {
                Some(b) if Path::new(d).is_relative() => b.join(d),
                _ => PathBuf::from(d),
            };
            if !dir.is_dir() {
                return Err(loc.err(
                    "skill",
                    None,
                    "demos",
                    format!(
                        "no demonstration directory {}: give \"walker2\" for the built-in set or a directory with manifest.toml",
                        dir.display()
                    ),
                ));
            }
            DemoSet::load_dir(&dir)?
        }
    };
    let source_name = skill
        .source_robot
        .clone()
        .unwrap_or_else(|| demos.source_robot.clone());
    let source_robot = Robot::resolve(&rel(&source_name)).map_err(|e| {
        let m = e.message.clone();
        loc.err("skill", None, "source_robot", m)
    })?;
    if demos.source_robot != source_robot.name {
        return Err(loc.err(
            "skill",
            None,
            "source_robot",
            format!(
                "the demonstrations were recorded on {:?}, not on {:?}",
                demos.source_robot, source_robot.name
            ),
        ));
    }
    let formulation_name = overrides
        .formulation
        .clone()
        .or(skill.formulation.clone())
        .unwrap_or_else(|| "safegait".into());
    let formulation = Formulation::by_name(&formulation_name).ok_or_else(|| {
        loc.err(
            "skill",
            None,
            "formulation",
            format!("unknown formulation {formulation_name:?}; expected safegait or paper"),
        )
    })?;
    let mut learn = LearnConfig::default();
    if let Some(c) = skill.components {
        learn.gmm.components = counted(
            loc,
            ("skill", None, "components"),
            c,
            COMPONENTS,
            "the number of GMM components (eq. 29)",
        )?;
    }

    Ok(SkillSpec {
        demos,
        source_robot,
        formulation,
        learn,
    })
}

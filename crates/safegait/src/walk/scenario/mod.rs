//! Scenario files: what a walk is (robot, skill, footsteps, timing, height changes, pushes,
//! brake, controller and simulation settings), parsed from TOML and validated completely
//! before anything is learned or simulated. The format is documented, one example per
//! feature, in `docs/scenarios.md`; the built-in scenarios are `scenarios/*.toml`, embedded
//! in the library so that they work from any working directory.
//!
//! Every error names the file, the line (where the key is written in the file) and the
//! field, e.g. `steps[1].length_m` for the second `[[steps]]` table (tables of an array
//! are numbered from 0, as in TOML paths).

mod events;
mod file;
mod regions;
mod skill;
mod steps;

use std::path::{Path, PathBuf};

use crate::demos::DemoSet;
use crate::learn::skill::{Formulation, LearnConfig};
use crate::model::InputError;
use crate::model::robot::Robot;
use crate::model::state::Eta;
use crate::model::toml_util::{parse_toml, read_text};
use crate::sim::controller::Gains;
use crate::sim::push::Push;

use super::footsteps::{Foothold, StepTiming};
use super::step_adjust::{StepAdjustSettings, offered_timings};
use file::{Loc, ScenarioFile};

/// Names of the built-in scenarios.
pub const BUILTIN: [&str; 10] = [
    "stone",
    "stairs",
    "stretch",
    "walk-20",
    "coman-stairs",
    "coman-brake",
    "coman-push",
    "turn",
    "circle",
    "coman-turn",
];

/// The text of a built-in scenario (`scenarios/<name>.toml`, embedded).
pub fn builtin_text(name: &str) -> Option<&'static str> {
    Some(match name {
        "stone" => include_str!("../../../scenarios/stone.toml"),
        "stairs" => include_str!("../../../scenarios/stairs.toml"),
        "stretch" => include_str!("../../../scenarios/stretch.toml"),
        "walk-20" => include_str!("../../../scenarios/walk-20.toml"),
        "coman-stairs" => include_str!("../../../scenarios/coman-stairs.toml"),
        "coman-brake" => include_str!("../../../scenarios/coman-brake.toml"),
        "coman-push" => include_str!("../../../scenarios/coman-push.toml"),
        "turn" => include_str!("../../../scenarios/turn.toml"),
        "circle" => include_str!("../../../scenarios/circle.toml"),
        "coman-turn" => include_str!("../../../scenarios/coman-turn.toml"),
        _ => return None,
    })
}

/// How the walk starts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StartState {
    /// Mid double support in the nominal gait: the first plan's desired state at t = 0
    /// (eqs. 35-44), as if the robot were already walking.
    Walking,
    /// At rest in double support, the CoM `weight_shift_m` from the midpoint toward the
    /// first support foot.
    Rest {
        /// Lateral CoM offset toward the support foot (m).
        weight_shift_m: f64,
    },
}

/// Settings of the simulation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimSettings {
    /// Steps `N` of the viable capture region used to detect a fall ([`crate::sim::fall`]).
    pub capture_steps: usize,
    /// Speed below which the robot counts as stopped (m/s).
    pub stop_speed_mps: f64,
    /// How long the simulation continues after the last plan ends, waiting for the stop (s).
    pub max_hold_s: f64,
}

impl Default for SimSettings {
    fn default() -> Self {
        SimSettings {
            capture_steps: 3,
            stop_speed_mps: 1e-3,
            max_hold_s: 3.0,
        }
    }
}

/// Control period of the simulation (s): 1 kHz. Step times must be whole milliseconds.
pub const TICK_S: f64 = 1e-3;

/// A validated scenario.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// Name.
    pub name: String,
    /// Free text.
    pub description: String,
    /// Where it was read from (`scenarios/<name>.toml` for built-ins).
    pub path: PathBuf,
    /// The robot.
    pub robot: Robot,
    /// Robot the demonstrations were recorded on.
    pub source_robot: Robot,
    /// The demonstrations.
    pub demos: DemoSet,
    /// Formulation of LC-KMP.
    pub formulation: Formulation,
    /// Learning hyper-parameters.
    pub learn: LearnConfig,
    /// Mass (kg), for impulses.
    pub mass_kg: Option<f64>,
    /// Start.
    pub start: StartState,
    /// All footholds, in order.
    pub footholds: Vec<Foothold>,
    /// Pushes, sorted by time.
    pub pushes: Vec<Push>,
    /// Brake time (s).
    pub brake_time_s: Option<f64>,
    /// Controller gains.
    pub gains: Gains,
    /// Simulation settings.
    pub sim: SimSettings,
    /// Push recovery: replanning inside the step and step adjustment, with the allowed
    /// stepping regions.
    pub step_adjustment: StepAdjustSettings,
}

/// Values that replace the scenario's own (from the command line).
#[derive(Debug, Clone, Default)]
pub struct Overrides {
    /// Robot name or file.
    pub robot: Option<String>,
    /// Demonstration directory.
    pub demos: Option<PathBuf>,
    /// Formulation name.
    pub formulation: Option<String>,
}

impl Scenario {
    /// A built-in scenario by name, or a scenario file by path.
    pub fn resolve(name_or_path: &str, overrides: &Overrides) -> Result<Scenario, InputError> {
        if let Some(text) = builtin_text(name_or_path) {
            let path = PathBuf::from(format!("scenarios/{name_or_path}.toml"));
            return Self::from_toml_str(text, &path, None, overrides);
        }
        let p = Path::new(name_or_path);
        if p.is_file() {
            return Self::from_file(p, overrides);
        }
        Err(InputError::field(
            "scenario",
            format!(
                "unknown scenario {name_or_path:?}: not a built-in scenario ({}) and no such file",
                BUILTIN.join(", ")
            ),
        ))
    }

    /// Load and validate a scenario file (relative paths inside it are relative to its
    /// directory).
    pub fn from_file(path: &Path, overrides: &Overrides) -> Result<Scenario, InputError> {
        let text = read_text(path)?;
        let dir = path.parent().map(Path::to_path_buf);
        Self::from_toml_str(&text, path, dir.as_deref(), overrides)
    }

    /// Parse and validate scenario text. `path` labels errors; `base_dir` resolves relative
    /// robot and demonstration paths (`None`: the working directory).
    pub fn from_toml_str(
        text: &str,
        path: &Path,
        base_dir: Option<&Path>,
        overrides: &Overrides,
    ) -> Result<Scenario, InputError> {
        let file: ScenarioFile = parse_toml(text, Some(path))?;
        let loc = Loc { text, path };
        let (robot, mass_kg) = skill::robot(&file, &loc, base_dir, overrides)?;
        let spec = skill::skill(file.skill.clone(), &loc, base_dir, overrides)?;
        let default_timing = steps::default_timing(&file, &loc, &robot, path)?;
        let start = steps::start(file.start.clone(), &loc, &robot)?;
        let footholds = steps::footholds(&file, &loc, path, &start, &robot, default_timing)?;
        let (last_start, walk_end) = timeline(&footholds);
        let sim = events::sim(file.simulation.clone(), &loc)?;
        let pushes = events::pushes(&file.push, &loc, walk_end, &sim, mass_kg)?;
        let brake_time_s = events::brake(file.brake.as_ref(), &loc, last_start)?;
        let gains = events::gains(file.controller.clone(), &loc)?;
        let step_adjustment = regions::step_adjustment(&file, &loc, &footholds, &robot)?;
        let name = file.name.unwrap_or_else(|| {
            path.file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "scenario".into())
        });
        Ok(Scenario {
            name,
            description: file.description.unwrap_or_default(),
            path: path.to_path_buf(),
            robot,
            source_robot: spec.source_robot,
            demos: spec.demos,
            formulation: spec.formulation,
            learn: spec.learn,
            mass_kg,
            start: start.state,
            footholds,
            pushes,
            brake_time_s,
            gains,
            sim,
            step_adjustment,
        })
    }

    /// Number of two-step plans of the walk without a brake (footholds minus 2).
    pub fn cycles(&self) -> usize {
        self.footholds.len() - 2
    }

    /// Start time of every cycle without a brake (s).
    pub fn cycle_starts(&self) -> Vec<f64> {
        let mut t = 0.0;
        let mut out = Vec::with_capacity(self.cycles());
        for k in 0..self.cycles() {
            out.push(t);
            t += self.footholds[k + 2].timing.step_time_s;
        }
        out
    }

    /// The state the first plan starts from: `None` for [`StartState::Walking`] (the first
    /// plan's desired state at t = 0); at rest, the CoM `z_c` above the first foothold,
    /// `weight_shift_m` from the midpoint of the first two footholds toward the second (the
    /// first support foot), with zero velocity and acceleration.
    pub fn initial_state(&self) -> Option<Eta> {
        match self.start {
            StartState::Walking => None,
            StartState::Rest { weight_shift_m } => {
                let (f0, f1) = (&self.footholds[0], &self.footholds[1]);
                let (a, b) = (f0.pos(), f1.pos());
                let mid = (a + b) / 2.0;
                let d = nalgebra::Vector2::new(b.x - mid.x, b.y - mid.y);
                let u = if d.norm() > 0.0 { d / d.norm() } else { d };
                let mut e = Eta::zeros();
                e[0] = mid.x + u.x * weight_shift_m;
                e[1] = mid.y + u.y * weight_shift_m;
                e[2] = a.z + f0.com_height_m;
                Some(e)
            }
        }
    }

    /// The distinct step timings of the walk, in order of first use by a plan, then those
    /// push recovery may give a step (`[step_adjustment] step_times_s` and
    /// `double_support_ratios`, [`offered_timings`] of each timing of
    /// the walk at a cycle replan).
    pub fn timings(&self) -> Vec<StepTiming> {
        let mut out: Vec<StepTiming> = Vec::new();
        for f in self.footholds.iter().skip(2) {
            if !out.contains(&f.timing) {
                out.push(f.timing);
            }
        }
        let walk = out.clone();
        for scheduled in walk {
            for t in offered_timings(scheduled, &self.step_adjustment, None) {
                if !out.contains(&t) {
                    out.push(t);
                }
            }
        }
        out
    }
}

/// When the last plan starts and when the walk without a brake ends: cycle k starts at
/// `sum_{j<k} T_{j+2}`; the last plan runs 2T.
fn timeline(footholds: &[Foothold]) -> (f64, f64) {
    let n_plans = footholds.len() - 2;
    let mut last_start = 0.0;
    for k in 0..n_plans.saturating_sub(1) {
        last_start += footholds[k + 2].timing.step_time_s;
    }
    let walk_end = last_start + 2.0 * footholds[footholds.len() - 1].timing.step_time_s;
    (last_start, walk_end)
}

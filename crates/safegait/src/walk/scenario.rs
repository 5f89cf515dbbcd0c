//! Scenario files: what a walk is (robot, skill, footsteps, timing, height changes, pushes,
//! brake, controller and simulation settings), parsed from TOML and validated completely
//! before anything is learned or simulated. The format is documented, one example per
//! feature, in `docs/scenarios.md`; the built-in scenarios are `scenarios/*.toml`, embedded
//! in the library so that they work from any working directory.
//!
//! Every error names the file, the line (where the key is written in the file) and the
//! field, e.g. `steps[1].length_m` for the second `[[steps]]` table (tables of an array
//! are numbered from 0, as in TOML paths).

use std::path::{Path, PathBuf};

use nalgebra::Vector3;
use serde::Deserialize;

use crate::demos::DemoSet;
use crate::learn::skill::{Formulation, LearnConfig};
use crate::model::InputError;
use crate::model::footholds::Footholds;
use crate::model::robot::{Robot, Side};
use crate::model::toml_util::{key_line, parse_toml, read_text};
use crate::sim::controller::Gains;
use crate::sim::push::{Push, PushDirection, PushSize};

use super::footsteps::{Foothold, Segment, StepTiming, generate};

/// Names of the built-in scenarios.
pub const BUILTIN: [&str; 6] = [
    "stone",
    "stairs",
    "stretch",
    "coman-stairs",
    "coman-brake",
    "coman-push",
];

/// The text of a built-in scenario (`scenarios/<name>.toml`, embedded).
pub fn builtin_text(name: &str) -> Option<&'static str> {
    Some(match name {
        "stone" => include_str!("../../scenarios/stone.toml"),
        "stairs" => include_str!("../../scenarios/stairs.toml"),
        "stretch" => include_str!("../../scenarios/stretch.toml"),
        "coman-stairs" => include_str!("../../scenarios/coman-stairs.toml"),
        "coman-brake" => include_str!("../../scenarios/coman-brake.toml"),
        "coman-push" => include_str!("../../scenarios/coman-push.toml"),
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

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ScenarioFile {
    name: Option<String>,
    description: Option<String>,
    robot: Option<String>,
    mass_kg: Option<f64>,
    skill: Option<SkillTable>,
    start: Option<StartTable>,
    timing: Option<TimingTable>,
    #[serde(default)]
    steps: Vec<StepsTable>,
    #[serde(default)]
    height: Vec<HeightTable>,
    #[serde(default)]
    push: Vec<PushTable>,
    brake: Option<BrakeTable>,
    controller: Option<ControllerTable>,
    simulation: Option<SimulationTable>,
}

#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct SkillTable {
    demos: Option<String>,
    source_robot: Option<String>,
    formulation: Option<String>,
    components: Option<usize>,
}

#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct StartTable {
    support: Option<Side>,
    position_m: Option<[f64; 3]>,
    width_m: Option<f64>,
    state: Option<String>,
    weight_shift_m: Option<f64>,
}

#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct TimingTable {
    step_time_s: Option<f64>,
    double_support_ratio: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct StepsTable {
    kind: String,
    count: Option<usize>,
    length_m: Option<f64>,
    width_m: Option<f64>,
    rise_m: Option<f64>,
    run_m: Option<f64>,
    heights_m: Option<Vec<f64>>,
    x: Option<f64>,
    y: Option<f64>,
    z: Option<f64>,
    side: Option<Side>,
    step_time_s: Option<f64>,
    double_support_ratio: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct HeightTable {
    from_step: usize,
    dz_m: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct PushTable {
    time_s: f64,
    #[serde(rename = "impulse_Ns")]
    impulse_ns: Option<f64>,
    velocity_mps: Option<f64>,
    direction: Option<String>,
    direction_deg: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct BrakeTable {
    time_s: f64,
}

#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct ControllerTable {
    dcm_gain_per_s: Option<f64>,
    height_kp_per_s2: Option<f64>,
    height_kd_per_s: Option<f64>,
}

#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct SimulationTable {
    capture_steps: Option<usize>,
    stop_speed_mps: Option<f64>,
    max_hold_s: Option<f64>,
}

/// Locates errors in the scenario text.
struct Loc<'a> {
    text: &'a str,
    path: &'a Path,
}

impl Loc<'_> {
    /// An error about `key` in table `table` (occurrence `occ` of an array of tables); the
    /// field is `table[occ].key` (or `table.key`, or `key` at the root).
    fn err(
        &self,
        table: &str,
        occ: Option<usize>,
        key: &str,
        msg: impl Into<String>,
    ) -> InputError {
        let field = match (table.is_empty(), occ) {
            (true, _) => key.to_string(),
            (false, Some(i)) => format!("{table}[{i}].{key}"),
            (false, None) => format!("{table}.{key}"),
        };
        let mut e = InputError::field(field, msg).in_file(self.path);
        let line = key_line(self.text, table, occ.unwrap_or(0), key)
            .or_else(|| key_line(self.text, table, occ.unwrap_or(0), "kind"));
        if let Some(l) = line {
            e = e.at_line(l);
        }
        e
    }
}

fn finite_positive(
    loc: &Loc,
    table: &str,
    occ: Option<usize>,
    key: &str,
    v: f64,
) -> Result<f64, InputError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(loc.err(
            table,
            occ,
            key,
            format!("must be a positive number, got {v}"),
        ))
    }
}

fn finite(
    loc: &Loc,
    table: &str,
    occ: Option<usize>,
    key: &str,
    v: f64,
) -> Result<f64, InputError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(loc.err(table, occ, key, format!("must be finite, got {v}")))
    }
}

fn check_timing(
    loc: &Loc,
    table: &str,
    occ: Option<usize>,
    t: Option<f64>,
    r: Option<f64>,
    default: StepTiming,
) -> Result<StepTiming, InputError> {
    let step_time_s = match t {
        Some(t) => {
            let t = finite_positive(loc, table, occ, "step_time_s", t)?;
            let ms = t / TICK_S;
            if (ms - ms.round()).abs() > 1e-6 || ms.round() < 10.0 {
                return Err(loc.err(
                    table,
                    occ,
                    "step_time_s",
                    format!(
                        "must be a whole number of milliseconds (the simulation runs at 1 kHz) and at least 0.01 s, got {t}"
                    ),
                ));
            }
            ms.round() * TICK_S
        }
        None => default.step_time_s,
    };
    let double_support_ratio = match r {
        Some(r) if r.is_finite() && r > 0.0 && r < 1.0 => r,
        Some(r) => {
            return Err(loc.err(
                table,
                occ,
                "double_support_ratio",
                format!("must lie strictly between 0 and 1 (T_d / T, eq. 18), got {r}"),
            ));
        }
        None => default.double_support_ratio,
    };
    Ok(StepTiming {
        step_time_s,
        double_support_ratio,
    })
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
        let rel = |s: &str| -> String {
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
        };

        // Robot.
        let robot = match &overrides.robot {
            Some(r) => Robot::resolve(r).map_err(|e| e.with_field("--robot"))?,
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
            Some(m) => Some(finite_positive(&loc, "", None, "mass_kg", m)?),
            None => None,
        };

        // Skill.
        let skill = file.skill.unwrap_or_default();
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
            if c == 0 {
                return Err(loc.err("skill", None, "components", "must be at least 1"));
            }
            learn.gmm.components = c;
        }

        // Timing.
        let robot_timing = StepTiming {
            step_time_s: robot.step_time_s,
            double_support_ratio: robot.double_support_ratio,
        };
        let tt = file.timing.unwrap_or_default();
        let default_timing = check_timing(
            &loc,
            "timing",
            None,
            tt.step_time_s,
            tt.double_support_ratio,
            robot_timing,
        )?;
        // The robot's own T must be usable at 1 kHz too when it is the default.
        if tt.step_time_s.is_none() {
            let ms = robot.step_time_s / TICK_S;
            if (ms - ms.round()).abs() > 1e-6 {
                return Err(InputError::field(
                    "gait.step_time_s",
                    format!(
                        "robot {:?} has T = {} s, not a whole number of milliseconds; set [timing] step_time_s in the scenario",
                        robot.name, robot.step_time_s
                    ),
                )
                .in_file(path));
            }
        }

        // Start.
        let st = file.start.unwrap_or_default();
        let support = st.support.unwrap_or(Side::Right);
        let start_pos = match st.position_m {
            Some(p) => {
                for v in p {
                    finite(&loc, "start", None, "position_m", v)?;
                }
                Vector3::from(p)
            }
            None => Vector3::zeros(),
        };
        let start_width = match st.width_m {
            Some(w) => finite_positive(&loc, "start", None, "width_m", w)?,
            None => robot.nominal_step_width_m,
        };
        let start = match st.state.as_deref() {
            None | Some("walking") => {
                if st.weight_shift_m.is_some() {
                    return Err(loc.err(
                        "start",
                        None,
                        "weight_shift_m",
                        "is only used with state = \"rest\"",
                    ));
                }
                StartState::Walking
            }
            Some("rest") => StartState::Rest {
                weight_shift_m: finite(
                    &loc,
                    "start",
                    None,
                    "weight_shift_m",
                    st.weight_shift_m.unwrap_or(0.0),
                )?,
            },
            Some(other) => {
                return Err(loc.err(
                    "start",
                    None,
                    "state",
                    format!("unknown start state {other:?}; expected \"walking\" or \"rest\""),
                ));
            }
        };

        // Footstep segments.
        if file.steps.is_empty() {
            return Err(InputError::field(
                "steps",
                "the walk needs at least one [[steps]] table (the footsteps to take)",
            )
            .in_file(path));
        }
        let mut segments = Vec::new();
        let mut timings = Vec::new();
        for (i, s) in file.steps.iter().enumerate() {
            let (seg, timing) = parse_segment(&loc, i, s, start_width, &robot, default_timing)?;
            segments.push(seg);
            timings.push(timing);
        }
        let mut footholds = generate(
            start_pos,
            start_width,
            support,
            &segments,
            &timings,
            default_timing,
            robot.nominal_com_height_m,
        );

        // Height changes (crouch / stretch).
        for (i, h) in file.height.iter().enumerate() {
            let dz = finite(&loc, "height", Some(i), "dz_m", h.dz_m)?;
            if h.from_step >= footholds.len() {
                return Err(loc.err(
                    "height",
                    Some(i),
                    "from_step",
                    format!(
                        "there is no foothold {}: the walk has footholds 0..={}",
                        h.from_step,
                        footholds.len() - 1
                    ),
                ));
            }
            let zc = robot.nominal_com_height_m + dz;
            if !robot.height_m.contains(zc, 1e-12) {
                return Err(loc.err(
                    "height",
                    Some(i),
                    "dz_m",
                    format!(
                        "from foothold {} the nominal CoM height would be z_c + dz = {} + {} = {:.4} m, outside the robot's height limits [{}, {}] m (eq. 23)",
                        h.from_step, robot.nominal_com_height_m, dz, zc, robot.height_m.min, robot.height_m.max
                    ),
                ));
            }
            for f in footholds.iter_mut().skip(h.from_step) {
                f.com_height_m = zc;
            }
        }

        check_footholds(&loc, &file.steps, &footholds, &robot)?;

        // Timeline without a brake: cycle k starts at sum_{j<k} T_{j+2}; the last plan runs 2T.
        let n_plans = footholds.len() - 2;
        let mut last_start = 0.0;
        for k in 0..n_plans.saturating_sub(1) {
            last_start += footholds[k + 2].timing.step_time_s;
        }
        let walk_end = last_start + 2.0 * footholds[footholds.len() - 1].timing.step_time_s;

        // Simulation settings (needed for the push window).
        let simt = file.simulation.unwrap_or_default();
        let sim = SimSettings {
            capture_steps: simt.capture_steps.unwrap_or(3),
            stop_speed_mps: match simt.stop_speed_mps {
                Some(v) => finite_positive(&loc, "simulation", None, "stop_speed_mps", v)?,
                None => 1e-3,
            },
            max_hold_s: match simt.max_hold_s {
                Some(v) => finite_positive(&loc, "simulation", None, "max_hold_s", v)?,
                None => 3.0,
            },
        };

        // Events.
        let mut pushes = Vec::new();
        for (i, p) in file.push.iter().enumerate() {
            if !p.time_s.is_finite() || p.time_s < 0.0 {
                return Err(loc.err(
                    "push",
                    Some(i),
                    "time_s",
                    format!(
                        "a push must happen at a time t >= 0 s (the walk starts at t = 0), got {}",
                        p.time_s
                    ),
                ));
            }
            let horizon = walk_end + sim.max_hold_s;
            if p.time_s > horizon {
                return Err(loc.err(
                    "push",
                    Some(i),
                    "time_s",
                    format!("a push at t = {} s comes after the simulation ends (at most {horizon:.3} s: the walk ends at {walk_end:.3} s, plus max_hold_s)", p.time_s),
                ));
            }
            let size = match (p.impulse_ns, p.velocity_mps) {
                (Some(j), None) => {
                    if !(j.is_finite() && j >= 0.0) {
                        return Err(loc.err(
                            "push",
                            Some(i),
                            "impulse_Ns",
                            format!("must be a non-negative number, got {j}"),
                        ));
                    }
                    if mass_kg.is_none() {
                        return Err(loc.err(
                            "push",
                            Some(i),
                            "impulse_Ns",
                            "an impulse needs the robot's mass: set mass_kg at the top of the scenario (or give velocity_mps)",
                        ));
                    }
                    PushSize::ImpulseNs(j)
                }
                (None, Some(v)) => {
                    if !(v.is_finite() && v >= 0.0) {
                        return Err(loc.err(
                            "push",
                            Some(i),
                            "velocity_mps",
                            format!("must be a non-negative number, got {v}"),
                        ));
                    }
                    PushSize::VelocityMps(v)
                }
                _ => {
                    return Err(loc.err(
                        "push",
                        Some(i),
                        "time_s",
                        "give exactly one of impulse_Ns (N s) or velocity_mps (m/s)",
                    ));
                }
            };
            let direction = match (&p.direction, p.direction_deg) {
                (Some(name), None) => PushDirection::from_name(name).ok_or_else(|| {
                    loc.err(
                        "push",
                        Some(i),
                        "direction",
                        format!("unknown direction {name:?}; expected forward, backward, left, right (or direction_deg)"),
                    )
                })?,
                (None, Some(d)) => PushDirection::Degrees(finite(&loc, "push", Some(i), "direction_deg", d)?),
                _ => {
                    return Err(loc.err(
                        "push",
                        Some(i),
                        "time_s",
                        "give exactly one of direction (forward, backward, left, right) or direction_deg",
                    ));
                }
            };
            pushes.push(Push {
                time_s: p.time_s,
                size,
                direction,
            });
        }
        // Stable sort: equal times keep file order.
        pushes.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
        let brake_time_s = match &file.brake {
            Some(b) => {
                if !b.time_s.is_finite() || b.time_s < 0.0 {
                    return Err(loc.err(
                        "brake",
                        None,
                        "time_s",
                        format!("the brake must happen at a time t >= 0 s, got {}", b.time_s),
                    ));
                }
                if b.time_s >= last_start {
                    return Err(loc.err(
                        "brake",
                        None,
                        "time_s",
                        format!(
                            "a brake at t = {} s has no effect: the last plan (which stops anyway) starts at {last_start:.3} s",
                            b.time_s
                        ),
                    ));
                }
                Some(b.time_s)
            }
            None => None,
        };

        let ct = file.controller.unwrap_or_default();
        let dg = Gains::default();
        let gains = Gains {
            dcm_per_s: match ct.dcm_gain_per_s {
                Some(v) => finite_positive(&loc, "controller", None, "dcm_gain_per_s", v)?,
                None => dg.dcm_per_s,
            },
            height_kp: match ct.height_kp_per_s2 {
                Some(v) => finite_positive(&loc, "controller", None, "height_kp_per_s2", v)?,
                None => dg.height_kp,
            },
            height_kd: match ct.height_kd_per_s {
                Some(v) => finite_positive(&loc, "controller", None, "height_kd_per_s", v)?,
                None => dg.height_kd,
            },
        };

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
            source_robot,
            demos,
            formulation,
            learn,
            mass_kg,
            start,
            footholds,
            pushes,
            brake_time_s,
            gains,
            sim,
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

    /// The distinct step timings of the walk, in order of first use by a plan.
    pub fn timings(&self) -> Vec<StepTiming> {
        let mut out: Vec<StepTiming> = Vec::new();
        for f in self.footholds.iter().skip(2) {
            if !out.contains(&f.timing) {
                out.push(f.timing);
            }
        }
        out
    }
}

/// The keys of a segment that set x, y and z.
fn axis_keys(kind: &str) -> [&'static str; 3] {
    match kind {
        "stairs" => ["run_m", "width_m", "rise_m"],
        "stones" => ["length_m", "width_m", "heights_m"],
        "foothold" => ["x", "y", "z"],
        _ => ["length_m", "width_m", "rise_m"],
    }
}

fn parse_segment(
    loc: &Loc,
    i: usize,
    s: &StepsTable,
    default_width: f64,
    robot: &Robot,
    default_timing: StepTiming,
) -> Result<(Segment, StepTiming), InputError> {
    let t = "steps";
    let o = Some(i);
    let used: &[&str] = match s.kind.as_str() {
        "straight" => &["count", "length_m", "width_m", "rise_m"],
        "stairs" => &["count", "rise_m", "run_m", "width_m"],
        "stones" => &["length_m", "width_m", "heights_m"],
        "foothold" => &["x", "y", "z", "side"],
        other => {
            return Err(loc.err(
                t,
                o,
                "kind",
                format!("unknown kind {other:?}; expected straight, stairs, stones or foothold"),
            ));
        }
    };
    let given: [(&str, bool); 10] = [
        ("count", s.count.is_some()),
        ("length_m", s.length_m.is_some()),
        ("width_m", s.width_m.is_some()),
        ("rise_m", s.rise_m.is_some()),
        ("run_m", s.run_m.is_some()),
        ("heights_m", s.heights_m.is_some()),
        ("x", s.x.is_some()),
        ("y", s.y.is_some()),
        ("z", s.z.is_some()),
        ("side", s.side.is_some()),
    ];
    for (key, present) in given {
        if present && !used.contains(&key) {
            return Err(loc.err(
                t,
                o,
                key,
                format!(
                    "is not used by kind {:?} (its keys: {})",
                    s.kind,
                    used.join(", ")
                ),
            ));
        }
    }
    let width = match s.width_m {
        Some(w) => finite_positive(loc, t, o, "width_m", w)?,
        None => default_width,
    };
    let count = |c: Option<usize>| -> Result<usize, InputError> {
        match c {
            Some(0) => Err(loc.err(t, o, "count", "must be at least 1")),
            Some(c) => Ok(c),
            None => Err(loc.err(t, o, "kind", format!("kind {:?} needs count", s.kind))),
        }
    };
    let need = |v: Option<f64>, key: &str| -> Result<f64, InputError> {
        match v {
            Some(v) => finite(loc, t, o, key, v),
            None => Err(loc.err(t, o, "kind", format!("kind {:?} needs {key}", s.kind))),
        }
    };
    let seg = match s.kind.as_str() {
        "straight" => Segment::Straight {
            count: count(s.count)?,
            length: match s.length_m {
                Some(v) => finite(loc, t, o, "length_m", v)?,
                None => robot.nominal_step_length_m,
            },
            width,
            rise: match s.rise_m {
                Some(v) => finite(loc, t, o, "rise_m", v)?,
                None => 0.0,
            },
        },
        "stairs" => Segment::Stairs {
            count: count(s.count)?,
            rise: need(s.rise_m, "rise_m")?,
            run: need(s.run_m, "run_m")?,
            width,
        },
        "stones" => {
            let heights = s.heights_m.clone().unwrap_or_default();
            if heights.is_empty() {
                return Err(loc.err(
                    t,
                    o,
                    "heights_m",
                    "kind \"stones\" needs a non-empty list heights_m (one stone per step)",
                ));
            }
            for h in &heights {
                finite(loc, t, o, "heights_m", *h)?;
            }
            Segment::Stones {
                length: match s.length_m {
                    Some(v) => finite(loc, t, o, "length_m", v)?,
                    None => robot.nominal_step_length_m,
                },
                width,
                heights,
            }
        }
        _ => Segment::Foothold {
            position: Vector3::new(need(s.x, "x")?, need(s.y, "y")?, need(s.z, "z")?),
        },
    };
    let timing = check_timing(
        loc,
        t,
        o,
        s.step_time_s,
        s.double_support_ratio,
        default_timing,
    )?;
    Ok((seg, timing))
}

/// Describe foothold `f` for messages.
fn describe(f: &Foothold, steps: &[StepsTable]) -> String {
    let p = f.position;
    let at = format!(
        "foothold {} ({} foot at x = {:.3}, y = {:.3}, z = {:.3} m",
        f.index,
        f.side.name(),
        p[0],
        p[1],
        p[2]
    );
    match f.origin.segment {
        Some(s) => {
            format!(
                "{at}, step {} of steps[{s}], kind {:?})",
                f.origin.ordinal + 1,
                steps.get(s).map(|t| t.kind.as_str()).unwrap_or("?")
            )
        }
        None => format!("{at}, an initial foot)"),
    }
}

/// Reach (per plan, with [`Footholds::check_reachable`]), explicit sides and vertical
/// consistency of the nominal heights, each error naming the foothold and the key of the
/// segment that placed it.
fn check_footholds(
    loc: &Loc,
    steps: &[StepsTable],
    footholds: &[Foothold],
    robot: &Robot,
) -> Result<(), InputError> {
    let seg_err = |f: &Foothold, axis: usize, msg: String| -> InputError {
        match f.origin.segment {
            Some(s) => {
                let kind = steps.get(s).map(|t| t.kind.as_str()).unwrap_or("straight");
                loc.err("steps", Some(s), axis_keys(kind)[axis], msg)
            }
            None => loc.err(
                "start",
                None,
                if axis == 1 { "width_m" } else { "position_m" },
                msg,
            ),
        }
    };
    // Explicit sides.
    for f in footholds {
        if let Some(s) = f.origin.segment
            && let Some(side) = steps.get(s).and_then(|st| st.side)
            && side != f.side
        {
            return Err(loc.err(
                "steps",
                Some(s),
                "side",
                format!(
                    "{} must be the {} foot (feet alternate from the start support), not the {} foot",
                    describe(f, steps),
                    f.side.name(),
                    side.name()
                ),
            ));
        }
    }
    // Reach, per plan.
    for k in 0..footholds.len() - 2 {
        let (a, b, c) = (&footholds[k], &footholds[k + 1], &footholds[k + 2]);
        let triple = Footholds {
            previous: a.pos(),
            current: b.pos(),
            next: c.pos(),
            support: b.side,
        };
        if let Err(e) = triple.check_reachable(robot) {
            let (f, from) = if e.field.as_deref() == Some("current") {
                (b, a)
            } else {
                (c, b)
            };
            // Which coordinate is out of reach (for the line of its key).
            let l = f.pos() - from.pos();
            let axis = if !robot.step_length_m.contains(l.x, 1e-12) {
                0
            } else if !robot.step_width(from.side).contains(l.y, 1e-12) {
                1
            } else {
                2
            };
            return Err(seg_err(
                f,
                axis,
                format!(
                    "{} is out of the robot's reach from foothold {}: {} (in the plan on footholds {}, {}, {} as previous, current, next)",
                    describe(f, steps),
                    from.index,
                    e.message,
                    a.index,
                    b.index,
                    c.index
                ),
            ));
        }
    }
    // Vertical consistency in double support: the nominal CoM height over one foot must be
    // reachable from the other foot of the pair too (eq. 23 for both feet, eqs. 42-44).
    for w in footholds.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        for (over, other) in [(a, b), (b, a)] {
            let h = over.position[2] + over.com_height_m - other.position[2];
            if !robot.height_m.contains(h, 1e-9) {
                let f = if b.origin.segment.is_some() { b } else { a };
                return Err(seg_err(
                    f,
                    2,
                    format!(
                        "{}: in the double support between footholds {} and {} the nominal CoM height over foothold {} ({:.4} m) is {:.4} m above foothold {}, outside the robot's height limits [{}, {}] m (eq. 23 must hold for both feet)",
                        describe(f, steps),
                        a.index,
                        b.index,
                        over.index,
                        over.com_height_m,
                        h,
                        other.index,
                        robot.height_m.min,
                        robot.height_m.max
                    ),
                ));
            }
        }
    }
    Ok(())
}

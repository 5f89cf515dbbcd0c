//! Demonstrations: the synthetic preview-control generator, CSV files, mirroring and scaling
//! (docs/method.md section 9).
//!
//! A **demonstration** is one two-step cycle `t in [0, 2T]` of the CoM state
//! `eta = [c_x c_y c_z  dc_x dc_y dc_z  ddc_x ddc_y ddc_z]` (paper Section V-A), starting in
//! the middle of a double support, with the right foot as support during `[0, T]` and the left
//! foot during `[T, 2T]` ([`DemoSet::support`] says which). It is expressed in the canonical
//! frame: horizontally relative to the first support foothold `d^i = (0, 0)` (so the previous
//! left foothold is at `(-l_x, +|l_y|)` and the next at `(+l_x, +|l_y|)`), vertically absolute
//! above flat ground. Left-support demonstrations are the mirror image in y
//! ([`DemoSet::mirrored`]).
//!
//! - [`preview`]: synthetic demonstrations by ZMP preview control (Kajita et al. 2003).
//! - [`csvfile`]: one demonstration per CSV file, full state or positions only.
//! - [`manifest`]: a set on disk, `manifest.toml` plus the CSV files.
//! - [`import`]: demonstrations cut from a continuous walking log.
//! - [`transform`]: mirroring and kinematic scaling to another robot (paper Remark 3).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::model::InputError;
use crate::model::robot::Side;
use crate::model::state::Eta;

pub mod csvfile;
pub mod import;
pub mod manifest;
pub mod preview;
pub mod transform;

#[cfg(test)]
mod tests;

pub use csvfile::{
    DERIVATIVE_WINDOW, MIN_SAMPLES, demonstration_from_rows, estimate_derivatives,
    fill_derivatives, parse_demo_csv, read_demo_csv, write_demo_csv,
};
pub use manifest::MANIFEST;
pub use preview::{
    CartTableRun, CleanWindow, Perturbations, PreviewConfig, PreviewGains, ZmpReference, generate,
    nominal_run, simulate_walk,
};
pub use transform::ScaleFactors;

/// One demonstration: samples `(t_k, eta_k)`, times strictly increasing over `[0, 2T]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Demonstration {
    /// Name (the file stem on disk, e.g. `demo_1`).
    pub name: String,
    /// Sample times (s).
    pub t: Vec<f64>,
    /// CoM state at each time (canonical frame).
    pub eta: Vec<Eta>,
}

impl Demonstration {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// True if there are no samples.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
}

/// How a set was made: the generator, its seed and parameters, and the transforms applied
/// since (docs/method.md section 9: the generator, its seed and its parameters are part
/// of the project).
#[derive(Debug, Clone, PartialEq)]
pub struct GeneratorInfo {
    /// Generator name, e.g. [`preview::METHOD`].
    pub method: String,
    /// Seed of its random perturbations.
    pub seed: u64,
    /// Its parameters by name (SI units in the names).
    pub parameters: BTreeMap<String, f64>,
    /// Per demonstration (in order), the perturbations drawn for it; may be empty.
    pub demos: Vec<BTreeMap<String, f64>>,
    /// Transforms applied after generation, oldest first (`"mirrored"`, `"scaled a -> b ..."`).
    pub transforms: Vec<String>,
}

/// A set of demonstrations of one skill, for one robot and one support side.
#[derive(Debug, Clone, PartialEq)]
pub struct DemoSet {
    /// Robot the demonstrations were recorded on (or scaled to).
    pub source_robot: String,
    /// Step duration T of the demonstrations: each covers `[0, 2T]`.
    pub step_time_s: f64,
    /// Support foot during the first step.
    pub support: Side,
    /// The demonstrations.
    pub demos: Vec<Demonstration>,
    /// How the set was generated, if it was.
    pub generator: Option<GeneratorInfo>,
}

impl DemoSet {
    /// A set of demonstrations held in memory, recorded on `source` (its name and step time
    /// `T`; right foot in support first, in the canonical frame of the module docs), checked
    /// as [`DemoSet::load_dir`] checks a directory ([`DemoSet::check_windows`]: at least 2
    /// demonstrations, each covering `[0, 2T]`).
    pub fn from_demonstrations(
        source: &crate::model::Robot,
        demos: Vec<Demonstration>,
    ) -> Result<DemoSet, InputError> {
        let set = DemoSet {
            source_robot: source.name.clone(),
            step_time_s: source.step_time_s,
            support: Side::Right,
            demos,
            generator: None,
        };
        set.check_windows()?;
        Ok(set)
    }

    /// Number of demonstrations.
    pub fn len(&self) -> usize {
        self.demos.len()
    }

    /// True if the set holds no demonstration.
    pub fn is_empty(&self) -> bool {
        self.demos.is_empty()
    }
}

/// Path of the shipped Walker2 set relative to the workspace root.
pub const WALKER2_DIR: &str = "data/walker2";

const WALKER2_MANIFEST: &str = include_str!("../../data/walker2/manifest.toml");
const WALKER2_FILES: [(&str, &str); 4] = [
    ("demo_1.csv", include_str!("../../data/walker2/demo_1.csv")),
    ("demo_2.csv", include_str!("../../data/walker2/demo_2.csv")),
    ("demo_3.csv", include_str!("../../data/walker2/demo_3.csv")),
    ("demo_4.csv", include_str!("../../data/walker2/demo_4.csv")),
];

/// The shipped Walker2 demonstrations (`data/walker2/`, embedded in the library): exactly
/// what `DemoSet::load_dir("data/walker2")` gives, and what
/// `generate(&PreviewConfig::default())` followed by [`DemoSet::write_dir`] reproduces byte
/// for byte (a test checks this).
pub fn default_walker2_set() -> Result<DemoSet, InputError> {
    let dir = Path::new(WALKER2_DIR);
    DemoSet::from_manifest_text(WALKER2_MANIFEST, &dir.join(MANIFEST), |name| {
        let path: PathBuf = dir.join(name);
        WALKER2_FILES
            .iter()
            .find(|(f, _)| *f == name)
            .map(|(_, text)| (path.clone(), text.to_string()))
            .ok_or_else(|| {
                InputError::new("listed in the manifest but not embedded in the library")
                    .in_file(&path)
            })
    })
}

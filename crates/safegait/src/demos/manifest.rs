//! Demonstration sets on disk: a directory with `manifest.toml` and the CSV files.
//!
//! ```toml
//! robot = "walker2"          # source robot
//! step_time_s = 0.7          # T of the demonstrations: each file covers [0, 2T]
//! support = "right"          # support foot during the first step
//! files = ["demo_1.csv", "demo_2.csv"]
//!
//! [generator]                # optional: how the files were made
//! method = "zmp-preview-control"
//! seed = 1
//! transforms = []            # optional: e.g. "mirrored", "scaled walker2 -> coman"
//! [generator.parameters]     # optional: name = number
//! [[generator.demo]]         # optional: per file, in the order of `files`, name = number
//! ```

use std::collections::BTreeMap;
use std::path::{Component, Path, PathBuf};

use serde::Deserialize;

use crate::model::limits::{STEP_TIME_RANGE_S, check_in_range};
use crate::model::robot::{Robot, Side};
use crate::model::toml_util::{locate, parse_toml, read_text};
use crate::model::{InputError, num};

use super::csvfile::{ParsedCsv, demo_csv_string, parse_demo_csv};
use super::{DemoSet, GeneratorInfo};

/// File name of the manifest inside a set's directory.
pub const MANIFEST: &str = "manifest.toml";

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ManifestFile {
    robot: String,
    step_time_s: f64,
    support: String,
    files: Vec<String>,
    generator: Option<GeneratorTable>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct GeneratorTable {
    method: String,
    seed: u64,
    #[serde(default)]
    parameters: BTreeMap<String, f64>,
    #[serde(default)]
    demo: Vec<BTreeMap<String, f64>>,
    #[serde(default)]
    transforms: Vec<String>,
}

/// True if `name` is a plain relative path inside the set's directory.
fn is_plain_relative(name: &str) -> bool {
    let p = Path::new(name);
    !name.trim().is_empty() && p.components().all(|c| matches!(c, Component::Normal(_)))
}

impl DemoSet {
    /// Load a set from a directory holding `manifest.toml` and the CSV files it lists.
    ///
    /// Checks: the manifest's keys and types (unknown keys are refused with their line), at
    /// least 2 demonstrations, every file readable and well formed (see
    /// [`super::read_demo_csv`]), and every file's time column starting at 0 and ending at
    /// `2 step_time_s`, each within one sample interval.
    pub fn load_dir(dir: &Path) -> Result<DemoSet, InputError> {
        let manifest = dir.join(MANIFEST);
        let text = read_text(&manifest)?;
        Self::from_manifest_text(&text, &manifest, |name| {
            let path = dir.join(name);
            read_text(&path).map(|t| (path, t))
        })
    }

    /// [`DemoSet::load_dir`], then resolve the robot the manifest names with `resolve` and
    /// check that the set was recorded with that robot's step time (README: `step_time_s`
    /// "must equal that robot's T"). Errors name the manifest and the line of `robot` or
    /// `step_time_s`.
    pub fn load_dir_with_source(
        dir: &Path,
        resolve: impl Fn(&str) -> Result<Robot, InputError>,
    ) -> Result<(DemoSet, Robot), InputError> {
        let manifest = dir.join(MANIFEST);
        let text = read_text(&manifest)?;
        Self::from_manifest_text_with_source(
            &text,
            &manifest,
            |name| {
                let path = dir.join(name);
                read_text(&path).map(|t| (path, t))
            },
            resolve,
        )
    }

    /// [`DemoSet::from_manifest_text`], then the source robot and step-time checks of
    /// [`DemoSet::load_dir_with_source`].
    pub fn from_manifest_text_with_source(
        text: &str,
        manifest_path: &Path,
        read: impl FnMut(&str) -> Result<(PathBuf, String), InputError>,
        resolve: impl Fn(&str) -> Result<Robot, InputError>,
    ) -> Result<(DemoSet, Robot), InputError> {
        let set = Self::from_manifest_text(text, manifest_path, read)?;
        // An error from another file (a robot file the manifest names) keeps its location.
        let at = |e: InputError, key: &str| {
            if e.file.is_some() {
                return e;
            }
            locate(e.with_field(key), text, "", 0, key).in_file(manifest_path)
        };
        let source = resolve(&set.source_robot).map_err(|e| at(e, "robot"))?;
        set.check_step_time(&source)
            .map_err(|e| at(e, "step_time_s"))?;
        Ok((set, source))
    }

    /// The set's step time must equal that of `source`, the robot it was recorded on.
    pub fn check_step_time(&self, source: &Robot) -> Result<(), InputError> {
        let tol = 1e-9 * source.step_time_s.abs().max(1.0);
        let diff = (self.step_time_s - source.step_time_s).abs();
        if diff.is_nan() || diff > tol {
            return Err(InputError::field(
                "step_time_s",
                format!(
                    "the demonstrations' step time {} s disagrees with robot {:?}'s step time {} s; expected the T of the robot they were recorded on",
                    num(self.step_time_s),
                    source.name,
                    num(source.step_time_s)
                ),
            ));
        }
        Ok(())
    }

    /// Build a set from manifest text and a function returning `(path, text)` of each listed
    /// file (`manifest_path` and the returned paths only label errors).
    pub fn from_manifest_text(
        text: &str,
        manifest_path: &Path,
        mut read: impl FnMut(&str) -> Result<(PathBuf, String), InputError>,
    ) -> Result<DemoSet, InputError> {
        let m: ManifestFile = parse_toml(text, Some(manifest_path))?;
        let err_at = |key: &str, msg: String| {
            locate(InputError::field(key, msg), text, "", 0, key).in_file(manifest_path)
        };
        if m.robot.trim().is_empty() {
            return Err(err_at("robot", "must name the source robot".into()));
        }
        check_in_range(
            "step_time_s",
            m.step_time_s,
            STEP_TIME_RANGE_S,
            "s",
            "the step duration T",
        )
        .map_err(|e| err_at("step_time_s", e.message))?;
        let support: Side = m
            .support
            .parse()
            .map_err(|e: InputError| err_at("support", e.message))?;
        if m.files.len() < 2 {
            return Err(err_at(
                "files",
                format!(
                    "a demonstration set needs at least 2 demonstrations, got {}",
                    m.files.len()
                ),
            ));
        }
        for f in &m.files {
            if !is_plain_relative(f) {
                return Err(err_at(
                    "files",
                    format!("{f:?} must be a file name relative to the manifest's directory"),
                ));
            }
        }
        let generator = match m.generator {
            None => None,
            Some(g) => {
                if !g.demo.is_empty() && g.demo.len() != m.files.len() {
                    let e = InputError::field(
                        "generator.demo",
                        format!(
                            "{} [[generator.demo]] tables for {} files",
                            g.demo.len(),
                            m.files.len()
                        ),
                    );
                    return Err(locate(e, text, "generator", 0, "method").in_file(manifest_path));
                }
                Some(GeneratorInfo {
                    method: g.method,
                    seed: g.seed,
                    parameters: g.parameters,
                    demos: g.demo,
                    transforms: g.transforms,
                })
            }
        };
        let mut demos = Vec::with_capacity(m.files.len());
        for f in &m.files {
            let (path, csv) = read(f)?;
            let stem = Path::new(f)
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| f.clone());
            let parsed = parse_demo_csv(&csv, &stem).map_err(|e| e.in_file(&path))?;
            check_window(&parsed, m.step_time_s).map_err(|e| e.in_file(&path))?;
            demos.push(parsed.demo);
        }
        Ok(DemoSet {
            source_robot: m.robot,
            step_time_s: m.step_time_s,
            support,
            demos,
            generator,
        })
    }

    /// Write the set as `dir/manifest.toml` plus one CSV per demonstration.
    ///
    /// Everything is rendered in memory first, then written into a temporary sibling
    /// directory that is renamed onto `dir`, so a failure leaves either the old set or the
    /// new one, never a mixture. An existing `dir` is replaced only if it holds nothing but a
    /// manifest and CSV files (it is then a demonstration set), so that a wrong path cannot
    /// wipe unrelated data.
    pub fn write_dir(&self, dir: &Path) -> Result<(), InputError> {
        self.write_dir_with(dir, &[])
    }

    /// [`DemoSet::write_dir`] with extra files beside the set (a report: `index.html` and
    /// `.svg` figures, the only other files a set's directory may hold).
    pub fn write_dir_with(&self, dir: &Path, extra: &[(String, String)]) -> Result<(), InputError> {
        let files = self.file_names()?;
        self.check_windows()?;
        let manifest = self.manifest_string(&files)?;
        let mut contents = Vec::with_capacity(files.len() + 1 + extra.len());
        contents.push((MANIFEST.to_string(), manifest));
        for (f, d) in files.iter().zip(&self.demos) {
            contents.push((
                f.clone(),
                demo_csv_string(d).map_err(|e| e.in_file(dir.join(f)))?,
            ));
        }
        for (name, text) in extra {
            if !is_report_file(name) || files.contains(name) {
                return Err(InputError::new(format!(
                    "{name:?} cannot be written beside a demonstration set (only index.html and .svg files)"
                ))
                .in_file(dir));
            }
            contents.push((name.clone(), text.clone()));
        }

        let io_err = |what: &str, p: &Path, e: std::io::Error| {
            InputError::new(format!("cannot {what}: {e}")).in_file(p)
        };
        let Some(base) = dir.file_name().map(|s| s.to_string_lossy().into_owned()) else {
            return Err(InputError::new("not a directory name").in_file(dir));
        };
        let parent = match dir.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        std::fs::create_dir_all(&parent).map_err(|e| io_err("create directory", &parent, e))?;
        if dir.exists() {
            refuse_foreign_contents(dir)?;
        }
        let pid = std::process::id();
        let tmp = parent.join(format!(".{base}.tmp-{pid}"));
        if tmp.exists() {
            std::fs::remove_dir_all(&tmp).map_err(|e| io_err("remove", &tmp, e))?;
        }
        let write_all = || -> Result<(), InputError> {
            std::fs::create_dir(&tmp).map_err(|e| io_err("create directory", &tmp, e))?;
            for (name, text) in &contents {
                let p = tmp.join(name);
                std::fs::write(&p, text).map_err(|e| io_err("write", &p, e))?;
            }
            if dir.exists() {
                let old = parent.join(format!(".{base}.old-{pid}"));
                if old.exists() {
                    std::fs::remove_dir_all(&old).map_err(|e| io_err("remove", &old, e))?;
                }
                std::fs::rename(dir, &old).map_err(|e| io_err("move aside", dir, e))?;
                if let Err(e) = std::fs::rename(&tmp, dir) {
                    // Put the old set back; report the original failure.
                    let _ = std::fs::rename(&old, dir);
                    return Err(io_err("replace", dir, e));
                }
                std::fs::remove_dir_all(&old).map_err(|e| io_err("remove", &old, e))?;
            } else {
                std::fs::rename(&tmp, dir).map_err(|e| io_err("create", dir, e))?;
            }
            Ok(())
        };
        let result = write_all();
        if result.is_err() && tmp.exists() {
            let _ = std::fs::remove_dir_all(&tmp);
        }
        result
    }

    /// The CSV file name of each demonstration: its name if that is a plain file stem
    /// (letters, digits, `_`, `-`, `.`), else `demo_<k>`; duplicates are refused.
    pub fn file_names(&self) -> Result<Vec<String>, InputError> {
        let mut names: Vec<String> = Vec::with_capacity(self.demos.len());
        for (k, d) in self.demos.iter().enumerate() {
            let safe = !d.name.is_empty()
                && !d.name.starts_with('.')
                && d.name
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'));
            let stem = if safe {
                d.name.clone()
            } else {
                format!("demo_{}", k + 1)
            };
            let file = format!("{stem}.csv");
            if names.contains(&file) || file == MANIFEST {
                return Err(InputError::field(
                    "name",
                    format!("two demonstrations would both be written to {file:?}"),
                ));
            }
            names.push(file);
        }
        Ok(names)
    }

    /// Check the set as [`DemoSet::load_dir`] would (at least 2 demonstrations, each with at
    /// least the minimal number of samples, finite and strictly increasing time over `[0, 2T]`).
    pub fn check_windows(&self) -> Result<(), InputError> {
        if self.demos.len() < 2 {
            return Err(InputError::field(
                "demos",
                format!(
                    "a demonstration set needs at least 2 demonstrations, got {}",
                    self.demos.len()
                ),
            ));
        }
        if !(self.step_time_s.is_finite() && self.step_time_s > 0.0) {
            return Err(InputError::field(
                "step_time_s",
                format!("must be a positive number, got {}", self.step_time_s),
            ));
        }
        for d in &self.demos {
            let text = demo_csv_string(d)?;
            let parsed = parse_demo_csv(&text, &d.name)
                .map_err(|e| InputError::new(format!("demonstration {:?}: {e}", d.name)))?;
            check_window(&parsed, self.step_time_s)
                .map_err(|e| InputError::new(format!("demonstration {:?}: {e}", d.name)))?;
        }
        Ok(())
    }

    /// The manifest text for the given file names (deterministic).
    pub fn manifest_string(&self, files: &[String]) -> Result<String, InputError> {
        let q = |s: &str| toml::Value::String(s.to_string()).to_string();
        let num = |v: f64, field: &str| -> Result<String, InputError> {
            if v.is_finite() {
                Ok(format!("{v:?}"))
            } else {
                Err(InputError::field(field, format!("must be finite, got {v}")))
            }
        };
        let key = |k: &str| {
            if !k.is_empty()
                && k.chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
            {
                k.to_string()
            } else {
                q(k)
            }
        };
        let mut out = String::new();
        out.push_str(
            "# safegait demonstration set (docs/method.md section 9): each file is one two-step cycle\n\
             # t in [0, 2T] of the CoM state, in the canonical frame (support foothold of the\n\
             # first step at the origin, z above flat ground).\n",
        );
        out.push_str(&format!("robot = {}\n", q(&self.source_robot)));
        out.push_str(&format!(
            "step_time_s = {}\n",
            num(self.step_time_s, "step_time_s")?
        ));
        out.push_str(&format!("support = {}\n", q(self.support.name())));
        out.push_str("files = [\n");
        for f in files {
            out.push_str(&format!("    {},\n", q(f)));
        }
        out.push_str("]\n");
        if let Some(g) = &self.generator {
            if g.seed > i64::MAX as u64 {
                return Err(InputError::field(
                    "generator.seed",
                    format!("must be at most {} to fit TOML, got {}", i64::MAX, g.seed),
                ));
            }
            if !g.demos.is_empty() && g.demos.len() != self.demos.len() {
                return Err(InputError::field(
                    "generator.demo",
                    format!(
                        "{} per-demonstration tables for {} demonstrations",
                        g.demos.len(),
                        self.demos.len()
                    ),
                ));
            }
            out.push_str("\n[generator]\n");
            out.push_str(&format!("method = {}\n", q(&g.method)));
            out.push_str(&format!("seed = {}\n", g.seed));
            if !g.transforms.is_empty() {
                let items: Vec<String> = g.transforms.iter().map(|t| q(t)).collect();
                out.push_str(&format!("transforms = [{}]\n", items.join(", ")));
            }
            if !g.parameters.is_empty() {
                out.push_str("\n[generator.parameters]\n");
                for (k, v) in &g.parameters {
                    let v = num(*v, &format!("generator.parameters.{k}"))?;
                    out.push_str(&format!("{} = {v}\n", key(k)));
                }
            }
            for (i, d) in g.demos.iter().enumerate() {
                out.push_str(&format!("\n[[generator.demo]] # {}\n", files[i]));
                for (k, v) in d {
                    let v = num(*v, &format!("generator.demo.{k}"))?;
                    out.push_str(&format!("{} = {v}\n", key(k)));
                }
            }
        }
        Ok(out)
    }
}

/// Refuse to replace a directory that holds anything but a manifest and CSV files.
/// A report file that may sit beside a demonstration set: `index.html` or a `.svg` figure.
fn is_report_file(name: &str) -> bool {
    name == "index.html"
        || (name.ends_with(".svg") && is_plain_relative(name) && !name.contains('/'))
}

fn refuse_foreign_contents(dir: &Path) -> Result<(), InputError> {
    if !dir.is_dir() {
        return Err(InputError::new("exists and is not a directory").in_file(dir));
    }
    let entries = std::fs::read_dir(dir)
        .map_err(|e| InputError::new(format!("cannot list: {e}")).in_file(dir))?;
    for entry in entries {
        let entry = entry.map_err(|e| InputError::new(format!("cannot list: {e}")).in_file(dir))?;
        let name = entry.file_name().to_string_lossy().into_owned();
        let is_file = entry.file_type().map(|t| t.is_file()).unwrap_or(false);
        if !(is_file && (name == MANIFEST || name.ends_with(".csv") || is_report_file(&name))) {
            return Err(InputError::new(format!(
                "refusing to replace this directory: it contains {name:?}, which is not part \
                 of a demonstration set (only {MANIFEST} and .csv files, and a report: index.html, .svg)"
            ))
            .in_file(dir));
        }
    }
    Ok(())
}

/// Check that a file's time column covers `[0, 2T]`: starts at 0 and ends at `2T`, each
/// within one sample interval. Errors name the line of the offending row.
fn check_window(parsed: &ParsedCsv, step_time_s: f64) -> Result<(), InputError> {
    let t = &parsed.demo.t;
    let n = t.len();
    if n < 2 {
        return Err(InputError::new("needs at least 2 samples"));
    }
    let tol = 1e-9;
    let first_gap = t[1] - t[0];
    if t[0].abs() > first_gap + tol {
        return Err(InputError::field(
            "t",
            format!(
                "the time column must start at 0 (within one sample interval, {} s), got {} s",
                num(first_gap),
                num(t[0])
            ),
        )
        .at_line(parsed.lines[0]));
    }
    let end = 2.0 * step_time_s;
    let last_gap = t[n - 1] - t[n - 2];
    if (t[n - 1] - end).abs() > last_gap + tol {
        return Err(InputError::field(
            "t",
            format!(
                "the time column must end at 2T = 2 x step_time_s = {} s (within one sample \
                 interval, {} s), got {} s",
                num(end),
                num(last_gap),
                num(t[n - 1])
            ),
        )
        .at_line(parsed.lines[n - 1]));
    }
    Ok(())
}

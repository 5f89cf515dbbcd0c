//! Result files: `plan.csv`, `reference.csv`, `footholds.csv`, the JSON report of
//! `safegait plan --json` ([`plan_json`]), and an output directory that is filled completely
//! or not at all.
//!
//! Numbers are written with a fixed precision so identical inputs give identical bytes.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde_json::json;

use crate::baselines::Method;
use crate::learn::skill::Skill;
use crate::model::robot::Side;
use crate::model::state::{ETA_COLUMNS, mirror_cov};
use crate::model::{InputError, Task};
use crate::plan::Plan;

/// The paper's Tables II-IV for LC-KMP ("Ours") on a task, as the `paper` key of
/// [`plan_json`] (null without a task).
fn paper_json(task: Option<Task>) -> serde_json::Value {
    let Some(task) = task else {
        return serde_json::Value::Null;
    };
    let p = crate::apps::paper::paper_numbers(Method::LcKmp, task);
    let n = if task == Task::Task1 { 1 } else { 2 };
    json!({
        "source": format!("paper Tables II-IV, LC-KMP (Ours), Task {n}"),
        "desired_point_error_max_m": p.desired_point_error_max_m,
        "dcm_error_second_step_m": {"max": p.dcm_max_m, "mean": p.dcm_mean_m},
    })
}

/// The JSON report of `safegait plan --json` (and `report.json`): the plan's
/// [`PlanReport`](crate::plan::PlanReport) with the robot's name, the task (`task1`,
/// `task2` or null), the footholds and support side, and the paper's numbers for the task.
/// The Python package's `plan.report` is this object.
pub fn plan_json(plan: &Plan, task: Option<Task>, robot: &str) -> serde_json::Value {
    let mut v = serde_json::to_value(&plan.report).unwrap_or(serde_json::Value::Null);
    if let Some(obj) = v.as_object_mut() {
        let f = &plan.footholds;
        obj.insert("robot".into(), json!(robot));
        obj.insert("task".into(), json!(task.map(|t| t.name())));
        obj.insert(
            "footholds".into(),
            json!({
                "previous": [f.previous.x, f.previous.y, f.previous.z],
                "current": [f.current.x, f.current.y, f.current.z],
                "next": [f.next.x, f.next.y, f.next.z],
                "support": f.support.name(),
            }),
        );
        obj.insert("paper".into(), paper_json(task));
    }
    v
}

/// `plan.csv`: the plan on its dense 1 ms grid — t, the 9 of eta, the true DCM x/y (eq. 9
/// with omega of eq. 8), the implied CoP x/y (eq. 7) and the phase (world frame).
pub fn plan_csv(plan: &Plan) -> String {
    let mut s = String::new();
    s.push('t');
    for c in ETA_COLUMNS {
        s.push(',');
        s.push_str(c);
    }
    s.push_str(",dcm_x,dcm_y,cop_x,cop_y,phase\n");
    for (t, e) in plan.times().iter().zip(&plan.samples) {
        let _ = write!(s, "{t:.3}");
        for v in e.iter() {
            let _ = write!(s, ",{v:.9}");
        }
        let xi = plan.dcm(*t, e);
        let p = plan.cop(*t, e);
        let _ = writeln!(
            s,
            ",{:.9},{:.9},{:.9},{:.9},{}",
            xi[0],
            xi[1],
            p[0],
            p[1],
            plan.phase(*t).name()
        );
    }
    s
}

/// `reference.csv`: the GMR reference in the plan's world frame — t, the mean (9), and the
/// covariance (81, row-major `cov_i_j`).
pub fn reference_csv(skill: &Skill, plan: &Plan) -> String {
    let mut s = String::from("t");
    for c in ETA_COLUMNS {
        let _ = write!(s, ",mean_{c}");
    }
    for i in 0..9 {
        for j in 0..9 {
            let _ = write!(s, ",cov_{i}_{j}");
        }
    }
    s.push('\n');
    let r = skill.reference();
    let frame = crate::plan::Frame::of(&plan.footholds);
    for k in 0..r.len() {
        let m = frame.to_world(&r.mean[k]);
        let c = if plan.footholds.support == Side::Left {
            mirror_cov(&r.cov[k])
        } else {
            r.cov[k]
        };
        let _ = write!(s, "{:.3}", r.t[k]);
        for v in m.iter() {
            let _ = write!(s, ",{v:.9}");
        }
        for i in 0..9 {
            for j in 0..9 {
                let _ = write!(s, ",{:.6e}", c[(i, j)]);
            }
        }
        s.push('\n');
    }
    s
}

/// `footholds.csv`: name, x, y, z (m), foot side.
pub fn footholds_csv(plan: &Plan) -> String {
    let f = &plan.footholds;
    let mut s = String::from("name,x,y,z,foot\n");
    for (name, p, side) in [
        ("previous", f.previous, f.support.other()),
        ("current", f.current, f.support),
        ("next", f.next, f.support.other()),
    ] {
        let _ = writeln!(s, "{name},{:.6},{:.6},{:.6},{}", p.x, p.y, p.z, side.name());
    }
    s
}

/// A set of files written into a directory only once all of them are ready: they are
/// staged in a hidden sibling directory and renamed into place, so a failure leaves the
/// target directory as it was.
#[derive(Debug, Default)]
pub struct OutputSet {
    files: Vec<(String, Vec<u8>)>,
}

impl OutputSet {
    /// An empty set.
    pub fn new() -> Self {
        Self::default()
    }

    /// Add a file (name relative to the output directory).
    pub fn add(&mut self, name: impl Into<String>, contents: impl Into<Vec<u8>>) {
        self.files.push((name.into(), contents.into()));
    }

    /// File names in order.
    pub fn names(&self) -> Vec<&str> {
        self.files.iter().map(|(n, _)| n.as_str()).collect()
    }

    /// Write all files into `dir` (created if missing).
    pub fn write(&self, dir: &Path) -> Result<(), InputError> {
        let io =
            |e: std::io::Error, p: &Path| InputError::new(format!("cannot write: {e}")).in_file(p);
        let parent = dir
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        let stem = dir
            .file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "out".into());
        let stage: PathBuf = parent.join(format!(".{stem}.partial-{}", std::process::id()));
        if stage.exists() {
            std::fs::remove_dir_all(&stage).map_err(|e| io(e, &stage))?;
        }
        std::fs::create_dir_all(&stage).map_err(|e| io(e, &stage))?;
        for (name, data) in &self.files {
            let p = stage.join(name);
            if let Err(e) = std::fs::write(&p, data) {
                let _ = std::fs::remove_dir_all(&stage);
                return Err(io(e, &p));
            }
        }
        std::fs::create_dir_all(dir).map_err(|e| io(e, dir))?;
        for (name, _) in &self.files {
            let (from, to) = (stage.join(name), dir.join(name));
            if let Err(e) = std::fs::rename(&from, &to) {
                let _ = std::fs::remove_dir_all(&stage);
                return Err(io(e, &to));
            }
        }
        let _ = std::fs::remove_dir_all(&stage);
        Ok(())
    }
}

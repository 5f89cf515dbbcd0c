//! Result files: `plan.csv`, `support.csv`, `reference.csv`, `footholds.csv`, the JSON
//! report of `safegait plan --json` ([`plan_json`]), and an output directory that is filled
//! completely or not at all. CSV files are written with the `csv` crate in the house format of
//! [`crate::util::table`] (a units line, then the header).
//!
//! Numbers are written with a fixed precision so identical inputs give identical bytes.

use std::path::{Path, PathBuf};

use serde_json::json;

use crate::baselines::Method;
use crate::constraints::Phase;
use crate::learn::skill::Skill;
use crate::model::robot::Side;
use crate::model::state::{ETA_COLUMNS, mirror_cov};
use crate::model::{InputError, Task};
use crate::plan::Plan;
use crate::util::table::{Cell, CsvText, f, s};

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
/// The Python package's `plan.report` is this object. `state_source` says where the
/// initial state came from (`None`: the first desired point, the planner's default).
pub fn plan_json(
    plan: &Plan,
    task: Option<Task>,
    robot: &str,
    state_source: Option<&str>,
) -> serde_json::Value {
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
        obj.insert(
            "initial_state".into(),
            initial_state_json(plan, state_source),
        );
    }
    v
}

/// The state the plan starts from (world frame, `c`, `dc`, `ddc`) and where it came from.
fn initial_state_json(plan: &Plan, state_source: Option<&str>) -> serde_json::Value {
    let e = plan
        .samples
        .first()
        .copied()
        .unwrap_or_else(crate::model::Eta::zeros);
    json!({
        "source": state_source.unwrap_or("the first desired point (t = 0)"),
        "c": [e[0], e[1], e[2]],
        "dc": [e[3], e[4], e[5]],
        "ddc": [e[6], e[7], e[8]],
    })
}

/// `plan.csv`: the plan on its dense 1 ms grid — t, the 9 of eta, the true DCM x/y (eq. 9
/// with omega of eq. 8), the implied CoP x/y (eq. 7) and the phase (world frame).
/// Columns of `plan.csv` with their units: t, the 9 of eta, the true DCM and implied CoP,
/// the phase, then (added after the first release, beside the others) the DCM capture
/// region of the phase at t per axis, the true omega and its bounds, and the id of the
/// support polygon of the phase (its vertices are in `support.csv`).
pub const PLAN_COLUMNS: [(&str, &str); 24] = [
    ("t", "s"),
    ("cx", "m"),
    ("cy", "m"),
    ("cz", "m"),
    ("dcx", "m/s"),
    ("dcy", "m/s"),
    ("dcz", "m/s"),
    ("ddcx", "m/s^2"),
    ("ddcy", "m/s^2"),
    ("ddcz", "m/s^2"),
    ("dcm_x", "m"),
    ("dcm_y", "m"),
    ("cop_x", "m"),
    ("cop_y", "m"),
    ("phase", "-"),
    ("dcm_x_lo", "m"),
    ("dcm_x_hi", "m"),
    ("dcm_y_lo", "m"),
    ("dcm_y_hi", "m"),
    ("omega", "1/s"),
    ("omega_lo", "1/s"),
    ("omega_hi", "1/s"),
    ("support_z", "m"),
    ("support_id", "-"),
];

/// `plan.csv`: the plan on its dense 1 ms grid (world frame), columns [`PLAN_COLUMNS`]:
/// t, the 9 of eta, the true DCM x/y (eq. 9 with omega of eq. 8), the implied CoP x/y
/// (eq. 7), the phase, the DCM capture region of that phase (eqs. 19-22), the true omega
/// (eq. 8) and its bounds (eq. 24), the support height and the support polygon's id
/// (`support.csv`).
pub fn plan_csv(plan: &Plan) -> String {
    let mut out = CsvText::new(&PLAN_COLUMNS);
    let c = plan.constraints();
    let mut row: Vec<Cell> = Vec::with_capacity(PLAN_COLUMNS.len());
    for (t, e) in plan.times().iter().zip(&plan.samples) {
        row.clear();
        row.push(f(*t, 3));
        row.extend(e.iter().map(|v| f(*v, 9)));
        let xi = plan.dcm(*t, e);
        let p = plan.cop(*t, e);
        row.extend([xi[0], xi[1], p[0], p[1]].map(|v| f(v, 9)));
        let phase = plan.phase(*t);
        row.push(s(phase.name()));
        let b = plan.dcm_bounds(*t);
        row.extend([b[0].min, b[0].max, b[1].min, b[1].max].map(|v| f(v, 9)));
        row.push(f(plan.omega(*t, e), 6));
        row.push(f(c.omega.min, 6));
        row.push(f(c.omega.max, 6));
        row.push(f(plan.support_height(*t), 9));
        row.push(Cell::Int(phase.index() as i64));
        out.row(&row);
    }
    out.finish()
}

/// `support.csv`: the vertices of the support polygon of every phase (world frame, in
/// order around the polygon): `support_id` (as in `plan.csv`), the phase, the vertex's
/// index and its x, y (m).
pub fn support_csv(plan: &Plan) -> String {
    let mut out = CsvText::new(&[
        ("support_id", "-"),
        ("phase", "-"),
        ("vertex", "-"),
        ("x", "m"),
        ("y", "m"),
    ]);
    for phase in Phase::ALL {
        for (k, v) in plan.support_polygon(phase).vertices.iter().enumerate() {
            out.row((
                Cell::Int(phase.index() as i64),
                s(phase.name()),
                Cell::Int(k as i64),
                f(v.x, 9),
                f(v.y, 9),
            ));
        }
    }
    out.finish()
}

/// `reference.csv`: the GMR reference in the plan's world frame — t, the mean (9), and the
/// covariance (81, row-major `cov_i_j`, in the units of the product of components i and j).
pub fn reference_csv(skill: &Skill, plan: &Plan) -> String {
    const UNITS: [&str; 9] = [
        "m", "m", "m", "m/s", "m/s", "m/s", "m/s^2", "m/s^2", "m/s^2",
    ];
    let mut names: Vec<(String, String)> = vec![("t".into(), "s".into())];
    for (c, u) in ETA_COLUMNS.iter().zip(UNITS) {
        names.push((format!("mean_{c}"), u.to_string()));
    }
    for i in 0..9 {
        for j in 0..9 {
            let u = if UNITS[i] == UNITS[j] {
                format!("({})^2", UNITS[i])
            } else {
                format!("{}*{}", UNITS[i], UNITS[j])
            };
            names.push((format!("cov_{i}_{j}"), u));
        }
    }
    let cols: Vec<(&str, &str)> = names
        .iter()
        .map(|(a, b)| (a.as_str(), b.as_str()))
        .collect();
    let mut out = CsvText::new(&cols);
    let r = skill.reference();
    let frame = crate::plan::Frame::of(&plan.footholds);
    let mut row: Vec<Cell> = Vec::with_capacity(cols.len());
    for k in 0..r.len() {
        let m = frame.to_world(&r.mean[k]);
        let c = if plan.footholds.support == Side::Left {
            mirror_cov(&r.cov[k])
        } else {
            r.cov[k]
        };
        row.clear();
        row.push(f(r.t[k], 3));
        row.extend(m.iter().map(|v| f(*v, 9)));
        for i in 0..9 {
            for j in 0..9 {
                row.push(Cell::Sci(c[(i, j)], 6));
            }
        }
        out.row(&row);
    }
    out.finish()
}

/// `footholds.csv`: name, x, y, z (m), foot side.
pub fn footholds_csv(plan: &Plan) -> String {
    let fh = &plan.footholds;
    let mut out = CsvText::new(&[
        ("name", "-"),
        ("x", "m"),
        ("y", "m"),
        ("z", "m"),
        ("foot", "-"),
    ]);
    for (name, p, side) in [
        ("previous", fh.previous, fh.support.other()),
        ("current", fh.current, fh.support),
        ("next", fh.next, fh.support.other()),
    ] {
        out.row((s(name), f(p.x, 6), f(p.y, 6), f(p.z, 6), s(side.name())));
    }
    out.finish()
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

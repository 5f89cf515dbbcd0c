//! `walk` (a scenario in the VHIP simulation) and `compare` (LC-KMP against the baselines).

use std::path::{Path, PathBuf};

use pyo3::exceptions::PyAttributeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use safegait::InputError as RsInputError;
use safegait::apps::compare::{CompareConfig, compare as run_compare};
use safegait::apps::compare_walks::walking_generators;
use safegait::apps::walk_output::walk_json;
use safegait::baselines::Method;
use safegait::baselines::mpc::RowStrategy;
use safegait::walk::{Mode, Overrides, Scenario, WalkResult, scenario::builtin_text, walk_with};

use crate::convert::{array1, array2, json_to_py};
use crate::errors::{
    baseline_error, guarded, input_error, panic_error, walk_compare_error, walk_error,
};
use crate::robot::task as task_arg;

/// A finished walk: `summary` (a dict with the keys and values of `safegait walk --json`)
/// and the 1 kHz trajectory as NumPy arrays (`trajectory`, a dict; each array also an
/// attribute: `result.t`, `result.com`, ...).
#[pyclass(frozen, module = "safegait._core", name = "WalkResult")]
pub struct PyWalkResult {
    summary: Py<PyAny>,
    trajectory: Py<PyDict>,
}

/// Names in the order of `trajectory.csv`'s columns (for the docs and the stubs).
const TRAJECTORY_DOC: &str = "t, cycle, phase, com, com_vel, com_acc, com_ref, com_vel_ref, \
com_acc_ref, dcm, dcm_ref, dcm_lo, dcm_hi, cop, cop_ref, support_z, omega, left_foot, \
left_contact, right_foot, right_contact";

fn trajectory<'py>(py: Python<'py>, r: &WalkResult) -> PyResult<Bound<'py, PyDict>> {
    let s = &r.samples;
    let d = PyDict::new(py);
    let col =
        |f: &dyn Fn(&safegait::walk::Sample) -> f64| -> Vec<f64> { s.iter().map(f).collect() };
    let part = |eta_ref: bool, off: usize| -> Vec<[f64; 3]> {
        s.iter()
            .map(|x| {
                let e = if eta_ref { &x.eta_ref } else { &x.eta };
                [e[off], e[off + 1], e[off + 2]]
            })
            .collect()
    };
    d.set_item("t", array1(py, col(&|x| x.t)))?;
    let cycle: Vec<i64> = s.iter().map(|x| x.cycle as i64).collect();
    d.set_item("cycle", numpy::PyArray1::from_vec(py, cycle))?;
    let phases: Vec<&str> = s.iter().map(|x| x.phase).collect();
    let np = py.import("numpy")?;
    d.set_item("phase", np.call_method1("array", (phases,))?)?;
    d.set_item("com", array2(py, &part(false, 0))?)?;
    d.set_item("com_vel", array2(py, &part(false, 3))?)?;
    d.set_item("com_acc", array2(py, &part(false, 6))?)?;
    d.set_item("com_ref", array2(py, &part(true, 0))?)?;
    d.set_item("com_vel_ref", array2(py, &part(true, 3))?)?;
    d.set_item("com_acc_ref", array2(py, &part(true, 6))?)?;
    let pairs = |f: &dyn Fn(&safegait::walk::Sample) -> [f64; 2]| -> Vec<[f64; 2]> {
        s.iter().map(f).collect()
    };
    d.set_item("dcm", array2(py, &pairs(&|x| x.dcm))?)?;
    d.set_item("dcm_ref", array2(py, &pairs(&|x| x.dcm_ref))?)?;
    d.set_item(
        "dcm_lo",
        array2(py, &pairs(&|x| [x.dcm_bounds[0][0], x.dcm_bounds[1][0]]))?,
    )?;
    d.set_item(
        "dcm_hi",
        array2(py, &pairs(&|x| [x.dcm_bounds[0][1], x.dcm_bounds[1][1]]))?,
    )?;
    d.set_item("cop", array2(py, &pairs(&|x| x.cop))?)?;
    d.set_item("cop_ref", array2(py, &pairs(&|x| x.cop_ref))?)?;
    d.set_item("support_z", array1(py, col(&|x| x.support_z)))?;
    d.set_item("omega", array1(py, col(&|x| x.omega)))?;
    for (i, name) in [(0, "left"), (1, "right")] {
        let pos: Vec<[f64; 3]> = s
            .iter()
            .map(|x| [x.feet[i][0], x.feet[i][1], x.feet[i][2]])
            .collect();
        d.set_item(format!("{name}_foot"), array2(py, &pos)?)?;
        let contact: Vec<bool> = s.iter().map(|x| x.feet[i][3] != 0.0).collect();
        d.set_item(
            format!("{name}_contact"),
            numpy::PyArray1::from_vec(py, contact),
        )?;
    }
    Ok(d)
}

#[pymethods]
impl PyWalkResult {
    /// The walk's measurements: the keys and values of `safegait walk --json` (fell,
    /// stopped, final_speed_mps, violation_max_grid, violation_max_dense,
    /// cop_outside_support_max_m, steps, plans, plan_ms {median, max}, plan_details, ...).
    #[getter]
    fn summary(&self, py: Python<'_>) -> Py<PyAny> {
        self.summary.clone_ref(py)
    }

    /// Every 1 ms tick as NumPy arrays (world frame; m, m/s, m/s^2, s): `t` (n,), `cycle`
    /// (n,) int, `phase` (n,) str, `com`/`com_vel`/`com_acc` (n, 3) the simulated CoM
    /// (acceleration as applied), `com_ref`/`com_vel_ref`/`com_acc_ref` (n, 3) the plan's,
    /// `dcm`/`dcm_ref` (n, 2), `dcm_lo`/`dcm_hi` (n, 2) the plan's DCM bounds [x, y],
    /// `cop`/`cop_ref` (n, 2) applied and planned CoP, `support_z` (n,), `omega` (n,) 1/s,
    /// `left_foot`/`right_foot` (n, 3) the current or last contact, `left_contact`/
    /// `right_contact` (n,) bool. The columns of `trajectory.csv`.
    #[getter]
    fn trajectory(&self, py: Python<'_>) -> Py<PyDict> {
        self.trajectory.clone_ref(py)
    }

    fn __getattr__(&self, py: Python<'_>, name: &str) -> PyResult<Py<PyAny>> {
        match self.trajectory.bind(py).get_item(name)? {
            Some(v) => Ok(v.unbind()),
            None => Err(PyAttributeError::new_err(format!(
                "WalkResult has no attribute {name:?} (trajectory arrays: {TRAJECTORY_DOC})"
            ))),
        }
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        let s = self.summary.bind(py);
        let get = |k: &str| {
            s.get_item(k)
                .map(|v| v.to_string())
                .unwrap_or_else(|_| "?".into())
        };
        format!(
            "WalkResult(scenario={}, fell={}, stopped={}, steps={}, plans={})",
            get("scenario"),
            get("fell"),
            get("stopped"),
            get("steps"),
            get("plans")
        )
    }
}

/// A scenario from a name, a path or TOML text.
pub(crate) fn scenario_arg(
    py: Python<'_>,
    obj: &Bound<'_, PyAny>,
    overrides: &Overrides,
) -> PyResult<Scenario> {
    let is_str = obj.is_instance_of::<PyString>();
    let text: Option<String> = if is_str { Some(obj.extract()?) } else { None };
    let result = match &text {
        Some(t) if builtin_text(t).is_none() && !Path::new(t).is_file() && looks_like_toml(t) => {
            Scenario::from_toml_str(t, Path::new("<string>"), None, overrides)
        }
        Some(t) => Scenario::resolve(t, overrides),
        None => {
            let path: PathBuf = obj.extract().map_err(|_| {
                input_error(
                    py,
                    &RsInputError::field(
                        "scenario",
                        "expected a built-in scenario name, a path or TOML text",
                    ),
                )
            })?;
            Scenario::from_file(&path, overrides)
        }
    };
    result.map_err(|e| input_error(py, &e))
}

fn looks_like_toml(s: &str) -> bool {
    s.contains('\n') || s.contains('=')
}

/// Walk a scenario (multi-step receding horizon over the planner, in the VHIP simulation
/// with its pushes and brake; paper Sections VII-D/E). Releases the GIL while walking.
///
/// Args:
///     scenario: a built-in name (`stone`, `stairs`, `stretch`, `coman-stairs`,
///         `coman-brake`, `coman-push`), a scenario TOML file (str or path), or the TOML
///         text itself (docs/scenarios.md).
///     open_loop: plan every cycle from the previous plan's state instead of the simulated
///         state.
///     robot, demos, formulation: replace the scenario's robot (name or file), its
///         demonstrations (a directory) or its formulation (`safegait`, `paper`), as the
///         CLI's `--robot`, `--demos`, `--formulation`.
///     generator: `lc_kmp` (default) or a baseline: `lqr_dcm`, `nmpc_sqp`, `vanilla_lmpc`,
///         `lmpc_safe`.
///
/// Returns:
///     A `WalkResult`: `.summary` (the dict of `safegait walk --json`) and the 1 kHz
///     trajectory (`.trajectory`, also as attributes: `.t`, `.com`, `.dcm`, ...).
///
/// Raises:
///     InputError: an unknown scenario, a malformed scenario file (`file`, `line`,
///         `field`); InfeasibleError: the first plan cannot be made; LearnError.
#[pyfunction]
#[pyo3(signature = (scenario, open_loop = false, *, robot = None, demos = None, formulation = None, generator = "lc_kmp"))]
pub fn walk(
    py: Python<'_>,
    scenario: &Bound<'_, PyAny>,
    open_loop: bool,
    robot: Option<String>,
    demos: Option<PathBuf>,
    formulation: Option<String>,
    generator: &str,
) -> PyResult<PyWalkResult> {
    let overrides = Overrides {
        robot,
        demos,
        formulation,
    };
    let method: Method = generator
        .parse()
        .map_err(|e: RsInputError| input_error(py, &e))?;
    let scenario = scenario_arg(py, scenario, &overrides)?;
    let mode = if open_loop {
        Mode::OpenLoop
    } else {
        Mode::ClosedLoop
    };
    enum Failure {
        Build(safegait::apps::compare_walks::WalkCompareError),
        Walk(safegait::walk::WalkError),
    }
    let result = py
        .detach(|| {
            guarded(|| {
                let generators = walking_generators(method, &scenario).map_err(Failure::Build)?;
                walk_with(&scenario, &generators, mode, true).map_err(Failure::Walk)
            })
        })
        .map_err(panic_error)?
        .map_err(|f| match f {
            Failure::Build(e) => walk_compare_error(py, e),
            Failure::Walk(e) => walk_error(py, e),
        })?;
    let summary = json_to_py(py, &walk_json(&scenario, &result))?;
    let trajectory = trajectory(py, &result)?.unbind();
    Ok(PyWalkResult {
        summary,
        trajectory,
    })
}

/// LC-KMP against the paper's baselines (vanilla LMPC, LMPC with 3-D capturability, NMPC
/// by SQP, LQR-DCM) on one of the paper's tasks (Section VII-C, Tables III-V). Releases the
/// GIL while it runs.
///
/// Args:
///     task: `"task1"` or `"task2"`.
///     runs: timed runs per method (at least 20; median and min-max are reported).
///     rows: how the MPC baselines put rows into their QPs: `"lazy"` (default) or `"all"`.
///
/// Returns:
///     The dict of `safegait compare --task TASK --json`: every method under its name
///     (lc_kmp, vanilla_lmpc, lmpc_safe, nmpc_sqp, lqr_dcm) and the paper's claims.
#[pyfunction]
#[pyo3(signature = (task, runs = 20, rows = "lazy"))]
pub fn compare(py: Python<'_>, task: &str, runs: usize, rows: &str) -> PyResult<Py<PyAny>> {
    let task = task_arg(py, task)?;
    if runs < 20 {
        return Err(input_error(
            py,
            &RsInputError::field(
                "runs",
                format!("need at least 20 timed runs per method, got {runs}"),
            ),
        ));
    }
    let row_strategy = match rows {
        "lazy" => RowStrategy::Lazy,
        "all" => RowStrategy::All,
        other => {
            return Err(input_error(
                py,
                &RsInputError::field(
                    "rows",
                    format!("unknown row strategy {other:?}; expected lazy or all"),
                ),
            ));
        }
    };
    let config = CompareConfig { runs, row_strategy };
    let json = py
        .detach(|| guarded(|| run_compare(task, &config).map(|c| c.json())))
        .map_err(panic_error)?
        .map_err(|e| baseline_error(py, e))?;
    json_to_py(py, &json)
}

//! `Skill`: learning from demonstrations (the shipped set, a directory, or NumPy arrays).

use std::path::PathBuf;
use std::sync::Arc;

use numpy::PyReadonlyArray2;
use pyo3::prelude::*;
use pyo3::types::{PyList, PyString, PyTuple};
use safegait::demos::{DemoSet, Demonstration, demonstration_from_rows};
use safegait::learn::{Formulation, Skill};
use safegait::plan::PlannerSettings;
use safegait::{InputError as RsInputError, Robot};

use crate::convert::{array1, array2};
use crate::errors::{guarded, input_error, learn_error, panic_error};
use crate::plan::{PyPlan, PyPlanner, plan_args, with_state_at};
use crate::robot::PyRobot;

/// A learned walking skill (GMM/GMR reference + the LC-KMP basis, Section V) for one
/// robot. Immutable and shareable between threads; make planners with `skill.planner()`.
#[pyclass(frozen, module = "safegait._core", name = "Skill")]
pub struct PySkill {
    pub inner: Arc<Skill>,
}

/// A robot given as a `Robot` or as a name or path for `Robot.load`.
pub fn robot_arg(py: Python<'_>, obj: &Bound<'_, PyAny>, field: &str) -> PyResult<Robot> {
    if let Ok(r) = obj.cast::<PyRobot>() {
        return Ok((*r.get().inner).clone());
    }
    let path: PathBuf = obj.extract().map_err(|_| {
        input_error(
            py,
            &RsInputError::field(field, "expected a Robot, a built-in robot name or a path"),
        )
    })?;
    Robot::resolve(&path.to_string_lossy()).map_err(|e| input_error(py, &e.with_field(field)))
}

/// One demonstration from an array-like of shape (n, 10) or (n, 4).
fn demo_from_array(
    py: Python<'_>,
    obj: &Bound<'_, PyAny>,
    index: usize,
) -> PyResult<Demonstration> {
    let field = format!("demos[{index}]");
    let bad = |msg: String| input_error(py, &RsInputError::field(field.clone(), msg));
    let np = py.import("numpy")?;
    let kwargs = pyo3::types::PyDict::new(py);
    kwargs.set_item("dtype", np.getattr("float64")?)?;
    let arr = np
        .call_method("ascontiguousarray", (obj,), Some(&kwargs))
        .map_err(|e| bad(format!("expected an array of numbers: {e}")))?;
    let ndim: usize = arr.getattr("ndim")?.extract()?;
    let shape: Vec<usize> = arr.getattr("shape")?.extract()?;
    if ndim != 2 || !(shape[1] == 10 || shape[1] == 4) {
        return Err(bad(format!(
            "expected an array of shape (n, 10) (t, c, dc, ddc) or (n, 4) (t, c), got shape {shape:?}"
        )));
    }
    let arr: PyReadonlyArray2<'_, f64> = arr.extract()?;
    let view = arr.as_array();
    let rows: Vec<Vec<f64>> = view.rows().into_iter().map(|r| r.to_vec()).collect();
    let refs: Vec<&[f64]> = rows.iter().map(|r| r.as_slice()).collect();
    demonstration_from_rows(&format!("demo_{}", index + 1), &refs).map_err(|e| {
        let column = e.field.clone();
        let e = RsInputError {
            field: Some(match column {
                Some(c) => format!("{field}.{c}"),
                None => field.clone(),
            }),
            ..e
        };
        input_error(py, &e)
    })
}

/// The demonstrations to learn from and the robot they were recorded on; `None` for the
/// shipped set (the builder's default).
fn demos_arg(
    py: Python<'_>,
    robot: &Robot,
    demos: Option<&Bound<'_, PyAny>>,
    source: Option<&Robot>,
) -> PyResult<Option<(DemoSet, Robot)>> {
    let Some(obj) = demos.filter(|d| !d.is_none()) else {
        return Ok(None);
    };
    let is_path = obj.is_instance_of::<PyString>() || obj.hasattr("__fspath__").unwrap_or(false);
    if is_path {
        let dir: PathBuf = obj.extract()?;
        return py
            .detach(|| {
                guarded(|| match source {
                    Some(src) => DemoSet::load_dir(&dir).and_then(|set| {
                        set.check_step_time(src)?;
                        Ok(Some((set, src.clone())))
                    }),
                    None => DemoSet::load_dir_with_source(&dir, Robot::resolve).map(Some),
                })
            })
            .map_err(panic_error)?
            .map_err(|e| input_error(py, &e));
    }
    let items: Vec<Bound<'_, PyAny>> = if let Ok(l) = obj.cast::<PyList>() {
        l.iter().collect()
    } else if let Ok(t) = obj.cast::<PyTuple>() {
        t.iter().collect()
    } else {
        return Err(input_error(
            py,
            &RsInputError::field(
                "demos",
                "expected None (the shipped set), a directory with manifest.toml, or a list of arrays of shape (n, 10) or (n, 4)",
            ),
        ));
    };
    let mut list = Vec::with_capacity(items.len());
    for (i, item) in items.iter().enumerate() {
        list.push(demo_from_array(py, item, i)?);
    }
    let source = source.unwrap_or(robot).clone();
    let set = DemoSet::from_demonstrations(&source, list).map_err(|e| input_error(py, &e))?;
    Ok(Some((set, source)))
}

#[pymethods]
impl PySkill {
    /// Learn a walking skill for `robot` (GMM/GMR on the demonstrations, then the LC-KMP
    /// basis and its factorised Hessian, paper Section V). Releases the GIL while learning.
    ///
    /// Args:
    ///     robot: a `Robot`, or a built-in robot name / robot file path for `Robot.load`.
    ///     demos: the demonstrations, each one two-step cycle t in [0, 2T] of the CoM state
    ///         in the canonical frame (first support foothold at the origin, right foot in
    ///         support during [0, T], z above flat ground):
    ///
    ///         - `None`: the shipped Walker2 set (data/walker2), scaled to `robot`;
    ///         - a directory holding `manifest.toml` and CSV files (the README's format);
    ///         - a list of array-likes of shape (n, 10), columns
    ///           `t, cx, cy, cz, dcx, dcy, dcz, ddcx, ddcy, ddcz` (s, m, m/s, m/s^2), or of
    ///           shape (n, 4), columns `t, cx, cy, cz`, whose velocities and accelerations
    ///           are then estimated as for a positions-only CSV file (a local quadratic fit
    ///           over 7 samples). At least 2 arrays of at least 10 rows, time strictly
    ///           increasing from 0 to 2T of `source_robot`.
    ///     formulation: `"safegait"` (default; meets every criterion) or `"paper"`
    ///         (Sections IV-VI as written).
    ///     source_robot: the robot the demonstrations were recorded on (a `Robot` or a
    ///         name/path); they are scaled to `robot` by Remark 3 when it differs. Default:
    ///         the robot the manifest names (shipped set, directory), or `robot` itself
    ///         (arrays).
    ///     components: number of GMM components (default 8).
    ///
    /// Returns:
    ///     The `Skill`.
    ///
    /// Raises:
    ///     InputError: a malformed file or array (`file`, `line` -- for an array its
    ///         1-based row --, `field`), too few demonstrations, an unknown formulation.
    ///     LearnError: the data cannot be learned (`kind`, `needed`, `got`).
    ///
    /// Example:
    ///     >>> import safegait as sg
    ///     >>> skill = sg.Skill.learn(sg.Robot.load("walker2"))
    ///     >>> plan = skill.planner().plan([0, 0.1, 0], [0.15, -0.1, 0], [0.3, 0.1, 0])
    ///     >>> plan.report["verified"]
    ///     True
    #[staticmethod]
    #[pyo3(signature = (robot, demos = None, formulation = "safegait", source_robot = None, components = 8))]
    fn learn(
        py: Python<'_>,
        robot: &Bound<'_, PyAny>,
        demos: Option<&Bound<'_, PyAny>>,
        formulation: &str,
        source_robot: Option<&Bound<'_, PyAny>>,
        components: usize,
    ) -> PyResult<Self> {
        let robot = robot_arg(py, robot, "robot")?;
        let formulation = Formulation::by_name(formulation).ok_or_else(|| {
            input_error(
                py,
                &RsInputError::field(
                    "formulation",
                    format!("unknown formulation {formulation:?}; expected safegait or paper"),
                ),
            )
        })?;
        let source = match source_robot.filter(|s| !s.is_none()) {
            Some(s) => Some(robot_arg(py, s, "source_robot")?),
            None => None,
        };
        let demos = demos_arg(py, &robot, demos, source.as_ref())?;
        let skill = py
            .detach(|| {
                guarded(|| {
                    let mut builder = Skill::builder(robot)
                        .formulation(formulation)
                        .components(components);
                    match (demos, source) {
                        (Some((set, src)), _) => builder = builder.demos(set).source_robot(src),
                        (None, Some(src)) => builder = builder.source_robot(src),
                        (None, None) => {}
                    }
                    builder.learn()
                })
            })
            .map_err(panic_error)?
            .map_err(|e| learn_error(py, &e))?;
        Ok(PySkill { inner: skill })
    }

    /// A reusable, warm-starting planner sharing this skill (use one per thread; a planner
    /// used from several threads serialises their calls).
    ///
    /// Args:
    ///     project_uncapturable_state: what to do with a `state` whose DCM lies outside the
    ///         capture region at t = 0 (a pushed robot). False (default): refuse it
    ///         (`InfeasibleError`). True, as `safegait walk` plans: move it to the nearest
    ///         capturable state by a change of its CoM velocity only, plan from there and
    ///         raise `NotCapturableError`, whose `plan` is that closest safe plan and
    ///         `error_m` the distance of its start from the state.
    #[pyo3(signature = (*, project_uncapturable_state = false))]
    fn planner(&self, project_uncapturable_state: bool) -> PyPlanner {
        let settings = PlannerSettings {
            project_uncapturable_state,
            ..PlannerSettings::default()
        };
        PyPlanner::with_settings(&self.inner, settings)
    }

    /// One plan with a planner of its own (cold start); arguments as `Planner.plan`.
    #[pyo3(signature = (previous = None, current = None, next = None, support = "right", state = None, *, task = None, com_heights = None, state_at = None))]
    #[allow(clippy::too_many_arguments)]
    fn plan(
        &self,
        py: Python<'_>,
        previous: Option<&Bound<'_, PyAny>>,
        current: Option<&Bound<'_, PyAny>>,
        next: Option<&Bound<'_, PyAny>>,
        support: &str,
        state: Option<&Bound<'_, PyAny>>,
        task: Option<&str>,
        com_heights: Option<&Bound<'_, PyAny>>,
        state_at: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyPlan> {
        let planner = PyPlanner::new(&self.inner);
        let (request, task) = plan_args(
            py,
            self.inner.robot(),
            previous,
            current,
            next,
            support,
            state,
            task,
            com_heights,
        )?;
        let request = with_state_at(py, request, state_at)?;
        planner.run(py, request, task)
    }

    /// The robot the skill was learned for.
    #[getter]
    fn robot(&self) -> PyRobot {
        PyRobot::new(self.inner.robot().clone())
    }

    /// The formulation's name (`safegait` or `paper`).
    #[getter]
    fn formulation(&self) -> String {
        self.inner.formulation().name.clone()
    }

    /// Number of demonstrations learned from.
    #[getter]
    fn demonstrations(&self) -> usize {
        self.inner.demos().len()
    }

    /// Number of GMM components.
    #[getter]
    fn components(&self) -> usize {
        self.inner.config().gmm.components
    }

    /// Time it took to learn (ms).
    #[getter]
    fn learn_ms(&self) -> f64 {
        self.inner.learn_ms()
    }

    /// Rank of the kernel basis (the QP has 3 x rank variables).
    #[getter]
    fn basis_rank(&self) -> usize {
        self.inner.basis_rank()
    }

    /// Memory held by the skill's precomputation (bytes).
    #[getter]
    fn memory_bytes(&self) -> usize {
        self.inner.memory_bytes()
    }

    /// The GMR reference in the skill's canonical frame (right support, first support
    /// foothold at the origin): `t` (n,) s, `mean` (n, 9) [c, dc, ddc] in m, m/s, m/s^2,
    /// `cov` (n, 9, 9).
    fn reference(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let r = self.inner.reference();
        let d = pyo3::types::PyDict::new(py);
        d.set_item("t", array1(py, r.t.clone()))?;
        let mean: Vec<[f64; 9]> = r.mean.iter().map(|m| (*m).into()).collect();
        d.set_item("mean", array2(py, &mean)?)?;
        let cov: Vec<[f64; 81]> = r
            .cov
            .iter()
            .map(|c| {
                let mut out = [0.0; 81];
                for i in 0..9 {
                    for j in 0..9 {
                        out[9 * i + j] = c[(i, j)];
                    }
                }
                out
            })
            .collect();
        let cov = array2(py, &cov)?;
        d.set_item(
            "cov",
            cov.bind(py).call_method1("reshape", ((r.t.len(), 9, 9),))?,
        )?;
        Ok(d.into_any().unbind())
    }

    fn __repr__(&self) -> String {
        format!(
            "Skill(robot={:?}, formulation={:?}, demonstrations={}, components={})",
            self.inner.robot().name,
            self.inner.formulation().name,
            self.inner.demos().len(),
            self.inner.config().gmm.components
        )
    }
}

//! `Robot` and `Footholds`: the model layer in Python.

use std::path::PathBuf;
use std::sync::Arc;

use numpy::PyArray1;
use pyo3::prelude::*;
use safegait::model::Interval;
use safegait::{Side, Task};

use crate::convert::finite_array;
use crate::errors::input_error;

/// A biped's parameters (paper Table I): every quantity carries its unit in its name.
///
/// `Robot.load("walker2")` (a built-in robot: walker2, coman) or `Robot.load(path)`;
/// `Robot.from_file(path)`; `Robot.from_toml(text)`. Intervals are `(min, max)` tuples;
/// lateral bounds are for the right foot in support (the swing foot steps to +y).
#[pyclass(frozen, module = "safegait._core", name = "Robot")]
#[derive(Clone)]
pub struct PyRobot {
    pub inner: Arc<safegait::Robot>,
}

fn interval(i: Interval) -> (f64, f64) {
    (i.min, i.max)
}

impl PyRobot {
    pub fn new(robot: safegait::Robot) -> Self {
        PyRobot {
            inner: Arc::new(robot),
        }
    }
}

#[pymethods]
impl PyRobot {
    /// A built-in robot by name (`"walker2"`, `"coman"`) or a robot TOML file by path.
    /// Raises `InputError` (with `file`, `line`, `field`) for a malformed or inconsistent
    /// file and for an unknown name.
    #[staticmethod]
    fn load(py: Python<'_>, name_or_path: PathBuf) -> PyResult<Self> {
        let s = name_or_path.to_string_lossy().into_owned();
        safegait::Robot::resolve(&s)
            .map(Self::new)
            .map_err(|e| input_error(py, &e))
    }

    /// A robot TOML file (see the README's 'File formats'). Raises `InputError` with the
    /// file, line and field of the first problem.
    #[staticmethod]
    fn from_file(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        safegait::Robot::from_file(&path)
            .map(Self::new)
            .map_err(|e| input_error(py, &e))
    }

    /// A robot from TOML text in the robot file format.
    #[staticmethod]
    fn from_toml(py: Python<'_>, text: &str) -> PyResult<Self> {
        safegait::Robot::from_toml_str(text, None)
            .map(Self::new)
            .map_err(|e| input_error(py, &e))
    }

    /// The robot as TOML text in the robot file format.
    fn to_toml(&self) -> String {
        self.inner.to_toml_string()
    }

    /// Short name (`walker2`, `coman`, ...).
    #[getter]
    fn name(&self) -> &str {
        &self.inner.name
    }
    /// Where the numbers come from.
    #[getter]
    fn source(&self) -> &str {
        &self.inner.source
    }
    /// Gravitational acceleration g (m/s^2).
    #[getter]
    fn gravity_mps2(&self) -> f64 {
        self.inner.gravity_mps2
    }
    /// Friction coefficient u of eq. (25) (dimensionless).
    #[getter]
    fn friction_coefficient(&self) -> f64 {
        self.inner.friction_coefficient
    }
    /// Step duration T (s); a plan lasts 2T.
    #[getter]
    fn step_time_s(&self) -> f64 {
        self.inner.step_time_s
    }
    /// Double-support share of a step, T_d / T.
    #[getter]
    fn double_support_ratio(&self) -> f64 {
        self.inner.double_support_ratio
    }
    /// Double-support time T_d (s).
    #[getter]
    fn double_support_time_s(&self) -> f64 {
        self.inner.double_support_time_s()
    }
    /// Nominal LIP height z_c above the support foothold (m).
    #[getter]
    fn nominal_com_height_m(&self) -> f64 {
        self.inner.nominal_com_height_m
    }
    /// Step length of the demonstrated gait (m).
    #[getter]
    fn nominal_step_length_m(&self) -> f64 {
        self.inner.nominal_step_length_m
    }
    /// Step width |l_y| of the demonstrated gait (m).
    #[getter]
    fn nominal_step_width_m(&self) -> f64 {
        self.inner.nominal_step_width_m
    }
    /// Step length bounds l_x (m): (min, max).
    #[getter]
    fn step_length_m(&self) -> (f64, f64) {
        interval(self.inner.step_length_m)
    }
    /// Step width bounds l_y for right support (m): (min, max).
    #[getter]
    fn step_width_right_m(&self) -> (f64, f64) {
        interval(self.inner.step_width_right_m)
    }
    /// Sole rectangle r_x, CoP minus foothold centre in x (m): (min, max).
    #[getter]
    fn foot_x_m(&self) -> (f64, f64) {
        interval(self.inner.foot_x_m)
    }
    /// Sole rectangle r_y of the right foot (m): (min, max).
    #[getter]
    fn foot_y_right_m(&self) -> (f64, f64) {
        interval(self.inner.foot_y_right_m)
    }
    /// Natural-frequency bounds of eq. (10) (1/s): (min, max).
    #[getter]
    fn omega_per_s(&self) -> (f64, f64) {
        interval(self.inner.omega_per_s)
    }
    /// Bounds on c_z - d_z of eq. (23) (m): (min, max).
    #[getter]
    fn height_m(&self) -> (f64, f64) {
        interval(self.inner.height_m)
    }
    /// Largest height difference between consecutive footholds (m).
    #[getter]
    fn max_step_rise_m(&self) -> f64 {
        self.inner.max_step_rise_m
    }
    /// Nominal LIP natural frequency sqrt(g / z_c) (1/s).
    #[getter]
    fn omega0_per_s(&self) -> f64 {
        self.inner.omega0()
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<PyRobot>()
            .map(|o| *o.get().inner == *self.inner)
            .unwrap_or(false)
    }

    fn __repr__(&self) -> String {
        format!(
            "Robot(name={:?}, step_time_s={}, nominal_com_height_m={})",
            self.inner.name, self.inner.step_time_s, self.inner.nominal_com_height_m
        )
    }
}

/// The three footholds of a two-step plan (centres of the soles, world frame, m) and the
/// support side of the first step.
///
/// `previous` (`d^{i-1}`): where the swing foot lifts off; `current` (`d^i`): the support
/// foot during the first step; `next` (`d^{i+1}`): where the swing foot lands and the robot
/// must be able to stop. `support` is `"right"` or `"left"` (the foot on `current`).
/// `Footholds.for_task("task2", robot)` gives one of the paper's tasks (its report then names
/// the task, as `safegait plan --task`).
#[pyclass(frozen, module = "safegait._core", name = "Footholds")]
#[derive(Clone)]
pub struct PyFootholds {
    pub inner: safegait::Footholds,
    /// The paper's task these footholds are, if made by `Footholds.for_task`.
    pub task: Option<Task>,
}

/// A support side from its name.
pub fn side(py: Python<'_>, s: &str) -> PyResult<Side> {
    s.parse::<Side>()
        .map_err(|e: safegait::InputError| input_error(py, &e.with_field("support")))
}

/// A task from its name.
pub fn task(py: Python<'_>, s: &str) -> PyResult<Task> {
    s.parse::<Task>().map_err(|e| input_error(py, &e))
}

fn vec3(py: Python<'_>, v: [f64; 3]) -> Py<PyAny> {
    PyArray1::from_vec(py, v.to_vec()).into_any().unbind()
}

/// A foothold from an array-like of 3 (`[x, y, z]`, heading 0) or 4 (`[x, y, z, yaw]`, the
/// heading in radians).
fn foothold(py: Python<'_>, obj: &Bound<'_, PyAny>, field: &str) -> PyResult<([f64; 3], f64)> {
    let what = "[x, y, z] in metres or [x, y, z, yaw] with yaw in radians";
    if obj.len().ok() == Some(4) {
        let v: [f64; 4] = finite_array(py, obj, field, what)?;
        return Ok(([v[0], v[1], v[2]], v[3]));
    }
    Ok((finite_array(py, obj, field, what)?, 0.0))
}

impl PyFootholds {
    /// Footholds from three array-likes of 3 or 4 and a side name.
    pub fn from_args(
        py: Python<'_>,
        previous: &Bound<'_, PyAny>,
        current: &Bound<'_, PyAny>,
        next: &Bound<'_, PyAny>,
        support: &str,
    ) -> PyResult<Self> {
        let (p, yp) = foothold(py, previous, "previous")?;
        let (c, yc) = foothold(py, current, "current")?;
        let (n, yn) = foothold(py, next, "next")?;
        Ok(PyFootholds {
            inner: safegait::Footholds {
                previous: p.into(),
                current: c.into(),
                next: n.into(),
                support: side(py, support)?,
                yaw: [yp, yc, yn],
            },
            task: None,
        })
    }
}

#[pymethods]
impl PyFootholds {
    #[new]
    #[pyo3(signature = (previous, current, next, support = "right"))]
    fn py_new(
        py: Python<'_>,
        previous: &Bound<'_, PyAny>,
        current: &Bound<'_, PyAny>,
        next: &Bound<'_, PyAny>,
        support: &str,
    ) -> PyResult<Self> {
        Self::from_args(py, previous, current, next, support)
    }

    /// One of the paper's tasks (`"task1"`: flat, 0.15 m steps; `"task2"`: 0.25 then
    /// 0.20 m steps, +0.07 then -0.07 m) for `robot`'s step width, right support.
    #[staticmethod]
    fn for_task(py: Python<'_>, name: &str, robot: &PyRobot) -> PyResult<Self> {
        let t = task(py, name)?;
        Ok(PyFootholds {
            inner: t.footholds(&robot.inner),
            task: Some(t),
        })
    }

    /// A footholds TOML file: `previous`, `current`, `next` = [x, y, z] (m) and
    /// `support = "right"` or `"left"`.
    #[staticmethod]
    fn from_file(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        safegait::Footholds::from_file(&path)
            .map(|inner| PyFootholds { inner, task: None })
            .map_err(|e| input_error(py, &e))
    }

    /// `d^{i-1}` (m), shape (3,).
    #[getter]
    fn previous(&self, py: Python<'_>) -> Py<PyAny> {
        vec3(py, self.inner.previous.into())
    }
    /// `d^i` (m), shape (3,).
    #[getter]
    fn current(&self, py: Python<'_>) -> Py<PyAny> {
        vec3(py, self.inner.current.into())
    }
    /// `d^{i+1}` (m), shape (3,).
    #[getter]
    fn next(&self, py: Python<'_>) -> Py<PyAny> {
        vec3(py, self.inner.next.into())
    }
    /// Headings of previous, current and next (rad about z, 0 = facing +x), shape (3,).
    #[getter]
    fn yaw(&self, py: Python<'_>) -> Py<PyAny> {
        vec3(py, self.inner.yaw)
    }
    /// `"right"` or `"left"`: the foot on `current`.
    #[getter]
    fn support(&self) -> &'static str {
        self.inner.support.name()
    }
    /// `"task1"` / `"task2"` if made by `Footholds.for_task`, else None.
    #[getter]
    fn task(&self) -> Option<&'static str> {
        self.task.map(|t| t.name())
    }

    /// The same footholds mirrored in y (support on the other foot).
    fn mirrored(&self) -> Self {
        PyFootholds {
            inner: self.inner.mirrored(),
            task: None,
        }
    }

    /// The footholds as TOML text in the footholds file format.
    fn to_toml(&self) -> String {
        self.inner.to_toml_string()
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<PyFootholds>()
            .map(|o| o.get().inner == self.inner)
            .unwrap_or(false)
    }

    fn __repr__(&self) -> String {
        let f = &self.inner;
        let v = |p: [f64; 3]| format!("[{}, {}, {}]", p[0], p[1], p[2]);
        format!(
            "Footholds(previous={}, current={}, next={}, support={:?})",
            v(f.previous.into()),
            v(f.current.into()),
            v(f.next.into()),
            f.support.name()
        )
    }
}

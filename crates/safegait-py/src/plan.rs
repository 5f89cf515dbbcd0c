//! `Planner` and `Plan`: two-step plans, sampled into NumPy arrays.

use std::sync::{Arc, Mutex};

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use safegait::InputError as RsInputError;
use safegait::Task;
use safegait::constraints::Phase;
use safegait::learn::Skill;
use safegait::learn::skill::time_grid;
use safegait::model::{Eta, Interval, PlanRequest};
use safegait::plan::{Plan, Planner, PlannerSettings};

use crate::convert::{array1, array2, finite_array, json_to_py, names_array};
use crate::errors::{guarded, input_error, panic_error, plan_error};
use crate::robot::{PyFootholds, PyRobot, task as task_arg};

/// The request of `Planner.plan` / `Skill.plan` from its Python arguments.
#[allow(clippy::too_many_arguments)]
pub fn plan_args(
    py: Python<'_>,
    robot: &safegait::Robot,
    previous: Option<&Bound<'_, PyAny>>,
    current: Option<&Bound<'_, PyAny>>,
    next: Option<&Bound<'_, PyAny>>,
    support: &str,
    state: Option<&Bound<'_, PyAny>>,
    task: Option<&str>,
    com_heights: Option<&Bound<'_, PyAny>>,
) -> PyResult<(PlanRequest, Option<Task>)> {
    let given = |o: Option<&Bound<'_, PyAny>>| o.filter(|o| !o.is_none()).is_some();
    let footholds = match (previous, task) {
        (Some(p), None) if p.cast::<PyFootholds>().is_ok() => {
            if given(current) || given(next) {
                return Err(input_error(
                    py,
                    &RsInputError::field(
                        "current",
                        "give either a Footholds or three footholds, not both",
                    ),
                ));
            }
            let f = p.cast::<PyFootholds>()?.get().clone();
            (f.inner, f.task)
        }
        (None, Some(name)) => {
            if given(current) || given(next) {
                return Err(input_error(
                    py,
                    &RsInputError::field("task", "give either a task or footholds, not both"),
                ));
            }
            let t = task_arg(py, name)?;
            (t.footholds(robot), Some(t))
        }
        (Some(_), Some(_)) => {
            return Err(input_error(
                py,
                &RsInputError::field("task", "give either a task or footholds, not both"),
            ));
        }
        (p, None) => {
            let missing = [("previous", p), ("current", current), ("next", next)]
                .into_iter()
                .find(|(_, v)| v.is_none_or(|v| v.is_none()));
            if let Some((name, _)) = missing {
                return Err(input_error(
                    py,
                    &RsInputError::field(
                        name,
                        "missing: give previous, current and next ([x, y, z] in metres), a Footholds, or task=",
                    ),
                ));
            }
            let (Some(p), Some(c), Some(n)) = (p, current, next) else {
                return Err(input_error(py, &RsInputError::new("missing footholds")));
            };
            let f = PyFootholds::from_args(py, p, c, n, support)?;
            (f.inner, None)
        }
    };
    let mut request = PlanRequest::new(footholds.0);
    if let Some(s) = state.filter(|s| !s.is_none()) {
        let eta: [f64; 9] = finite_array(py, s, "state", "9 values [c, dc, ddc] (m, m/s, m/s^2)")?;
        request = request.with_state(Eta::from(eta));
    }
    if let Some(h) = com_heights.filter(|h| !h.is_none()) {
        let h: [f64; 3] = finite_array(
            py,
            h,
            "com_heights",
            "3 heights (m) over previous, current and next",
        )?;
        request = request.with_com_heights(h);
    }
    Ok((request, footholds.1))
}

/// `state_at=(t_s, state)` of `Planner.plan` and `Skill.plan`: a state inside the window's
/// first step ([`PlanRequest::state_at`]); its shape and finiteness are checked here, its
/// time by the planner (`0 < t_s < T`). Errors name the field `state_at`.
pub fn with_state_at(
    py: Python<'_>,
    request: PlanRequest,
    state_at: Option<&Bound<'_, PyAny>>,
) -> PyResult<PlanRequest> {
    let Some(obj) = state_at.filter(|o| !o.is_none()) else {
        return Ok(request);
    };
    let bad = |m: &str| input_error(py, &RsInputError::field("state_at", m));
    let pair = obj.cast::<pyo3::types::PyTuple>().map_err(|_| {
        bad("expected a tuple (t_s, state): the local time in the window (s) and 9 values [c, dc, ddc]")
    })?;
    if pair.len() != 2 {
        return Err(bad(
            "expected a tuple (t_s, state): the local time in the window (s) and 9 values [c, dc, ddc]",
        ));
    }
    let t: f64 = pair
        .get_item(0)?
        .extract()
        .map_err(|_| bad("the time t_s must be a number (s)"))?;
    let eta: [f64; 9] = finite_array(
        py,
        &pair.get_item(1)?,
        "state_at",
        "9 values [c, dc, ddc] (m, m/s, m/s^2)",
    )?;
    Ok(request.with_state_at(t, Eta::from(eta)))
}

/// A reusable planner for one skill: it keeps its buffers and warm-starts each plan from
/// the previous plan's active rows (consecutive replans of a walk, or after a push). Calls
/// from several threads are serialised; for parallel planning give each thread its own
/// planner (`skill.planner()`), all sharing the skill.
#[pyclass(frozen, module = "safegait._core", name = "Planner")]
pub struct PyPlanner {
    inner: Mutex<Planner>,
    skill: Arc<Skill>,
}

impl PyPlanner {
    pub fn new(skill: &Arc<Skill>) -> Self {
        Self::with_settings(skill, PlannerSettings::default())
    }

    /// A planner with `settings` (e.g. `project_uncapturable_state` on, as the walk plans).
    pub fn with_settings(skill: &Arc<Skill>, settings: PlannerSettings) -> Self {
        PyPlanner {
            inner: Mutex::new(skill.planner_with(settings)),
            skill: Arc::clone(skill),
        }
    }

    /// Plan `request` without the GIL and wrap the result (or raise its error).
    pub fn run(
        &self,
        py: Python<'_>,
        request: PlanRequest,
        task: Option<Task>,
    ) -> PyResult<PyPlan> {
        let from_state = request.initial_state.is_some() || request.state_at.is_some();
        let result = py
            .detach(|| {
                guarded(|| {
                    let mut planner = self.inner.lock().unwrap_or_else(|poisoned| {
                        // A panic inside an earlier plan: start cold again.
                        self.inner.clear_poison();
                        let mut g = poisoned.into_inner();
                        g.forget();
                        g
                    });
                    planner.plan(&request)
                })
            })
            .map_err(panic_error)?;
        let robot = self.skill.robot().name.clone();
        match result {
            Ok(plan) => Ok(PyPlan::new(plan, task, robot, from_state)),
            Err(e) => {
                let wrap = |plan: Plan| -> PyResult<Py<PyAny>> {
                    Ok(Py::new(py, PyPlan::new(plan, task, robot.clone(), from_state))?.into_any())
                };
                let report = |p: &Bound<'_, PyAny>| -> PyResult<Py<PyAny>> {
                    p.cast::<PyPlan>()?.get().report(py)
                };
                Err(plan_error(py, e, wrap, report))
            }
        }
    }
}

#[pymethods]
impl PyPlanner {
    /// Plan two steps (paper Sections IV-VI): the CoM trajectory over [0, 2T] that passes
    /// the four desired points and keeps the DCM in the one-step capture region during the
    /// first step and in the zero-step region (the next foot) during the second, with the
    /// height, omega, friction and CoP rows, every row checked on the 1 ms grid. Releases
    /// the GIL while planning.
    ///
    /// Args:
    ///     previous, current, next: the footholds `d^{i-1}`, `d^i`, `d^{i+1}`: array-likes
    ///         of 3 ([x, y, z], m, world frame), or a `Footholds` as `previous` alone.
    ///     support: `"right"` or `"left"`: the foot on `current` during the first step.
    ///     state: the robot's current state, 9 values [c, dc, ddc] (m, m/s, m/s^2, world
    ///         frame), or None (the plan starts at the first desired point).
    ///     task: instead of footholds, `"task1"` or `"task2"` (the paper's tasks for the
    ///         skill's robot; the report then names the task).
    ///     com_heights: nominal CoM height over previous, current and next (m above each
    ///         foothold); default the robot's z_c.
    ///     state_at: `(t_s, state)`, a state measured inside the window's first step
    ///         (`0 < t_s < T`, 9 values as `state`), e.g. after a touchdown or a push: the
    ///         plan passes through its position and velocity at `t_s`, and its rows are kept
    ///         and verified from `t_s` on only (the part before is past). `state` is then
    ///         only the first desired point. A state no plan can pass through raises
    ///         `InfeasibleError`.
    ///
    /// Returns:
    ///     A verified `Plan`.
    ///
    /// Raises:
    ///     InputError: malformed arguments (`field` names the argument).
    ///     InfeasibleError: a step beyond reach, a state that is not capturable, or rows
    ///         that cannot all hold (`step`, `phase`, `t_s`, `family`, `binding`).
    ///     UnsafePlanError: the plan violates a row on the 1 ms grid (`plan`, `report`).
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
        let (request, task) = plan_args(
            py,
            self.skill.robot(),
            previous,
            current,
            next,
            support,
            state,
            task,
            com_heights,
        )?;
        let request = with_state_at(py, request, state_at)?;
        self.run(py, request, task)
    }

    /// Forget the previous plan: the next plan starts cold.
    fn forget(&self) {
        self.inner
            .lock()
            .unwrap_or_else(|poisoned| {
                self.inner.clear_poison();
                poisoned.into_inner()
            })
            .forget();
    }

    /// The skill's robot.
    #[getter]
    fn robot(&self) -> PyRobot {
        PyRobot::new(self.skill.robot().clone())
    }

    fn __repr__(&self) -> String {
        format!("Planner(robot={:?})", self.skill.robot().name)
    }
}

/// A verified two-step plan: `eta(t) = [c, dc, ddc]` at any t in [0, 2T] (world frame,
/// m, m/s, m/s^2), its samples, DCM, CoP, capture bounds and report.
#[pyclass(frozen, module = "safegait._core", name = "Plan")]
pub struct PyPlan {
    inner: Plan,
    task: Option<Task>,
    robot: String,
    /// True when the plan starts from a state passed to `planner.plan(state=...)`.
    from_state: bool,
}

impl PyPlan {
    fn new(plan: Plan, task: Option<Task>, robot: String, from_state: bool) -> Self {
        PyPlan {
            inner: plan,
            task,
            robot,
            from_state,
        }
    }

    /// The report dict (as `safegait plan --json`).
    pub fn report(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let source = self
            .from_state
            .then_some("the state passed to planner.plan");
        let v = safegait::apps::output::plan_json(&self.inner, self.task, &self.robot, source);
        json_to_py(py, &v)
    }
}

/// The sample times of `sample(dt)` over `[0, duration]`, both ends included (the same grid
/// as the library's), or an error naming `dt` when it is not a positive step giving at most
/// 1e7 samples.
pub(crate) fn sample_times(py: Python<'_>, duration: f64, dt: f64) -> PyResult<Vec<f64>> {
    if !(dt.is_finite() && dt > 0.0 && duration / dt <= 1e7) {
        return Err(input_error(
            py,
            &RsInputError::field(
                "dt",
                format!(
                    "must be a positive time step (s) of at most 1e7 samples over {duration} s, got {dt}"
                ),
            ),
        ));
    }
    Ok(time_grid(duration, dt))
}

/// The columns of `Plan.sample` and `Trajectory.sample`, filled time by time.
pub(crate) struct SampleTable {
    eta: Vec<[f64; 9]>,
    dcm: Vec<[f64; 2]>,
    cop: Vec<[f64; 2]>,
    lo: Vec<[f64; 2]>,
    hi: Vec<[f64; 2]>,
    phase: Vec<i64>,
    support_z: Vec<f64>,
    omega: Vec<f64>,
}

impl SampleTable {
    pub(crate) fn with_capacity(n: usize) -> Self {
        SampleTable {
            eta: Vec::with_capacity(n),
            dcm: Vec::with_capacity(n),
            cop: Vec::with_capacity(n),
            lo: Vec::with_capacity(n),
            hi: Vec::with_capacity(n),
            phase: Vec::with_capacity(n),
            support_z: Vec::with_capacity(n),
            omega: Vec::with_capacity(n),
        }
    }

    /// One time: the state, its DCM and CoP, the DCM bounds per axis, the phase, the
    /// ground height and omega.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn push(
        &mut self,
        e: &Eta,
        dcm: [f64; 2],
        cop: [f64; 2],
        [bx, by]: [Interval; 2],
        phase: Phase,
        support_z: f64,
        omega: f64,
    ) {
        self.eta.push((*e).into());
        self.dcm.push(dcm);
        self.cop.push(cop);
        self.lo.push([bx.min, by.min]);
        self.hi.push([bx.max, by.max]);
        self.phase.push(Phase::index(phase) as i64);
        self.support_z.push(support_z);
        self.omega.push(omega);
    }

    /// The dict of NumPy arrays, with the times `grid`.
    pub(crate) fn into_dict(self, py: Python<'_>, grid: Vec<f64>) -> PyResult<Py<PyAny>> {
        let split = |off: usize| -> Vec<[f64; 3]> {
            self.eta
                .iter()
                .map(|e| [e[off], e[off + 1], e[off + 2]])
                .collect()
        };
        let d = PyDict::new(py);
        d.set_item("t", array1(py, grid))?;
        d.set_item("com", array2(py, &split(0))?)?;
        d.set_item("com_vel", array2(py, &split(3))?)?;
        d.set_item("com_acc", array2(py, &split(6))?)?;
        d.set_item("eta", array2(py, &self.eta)?)?;
        d.set_item("dcm", array2(py, &self.dcm)?)?;
        d.set_item("cop", array2(py, &self.cop)?)?;
        d.set_item("dcm_lo", array2(py, &self.lo)?)?;
        d.set_item("dcm_hi", array2(py, &self.hi)?)?;
        d.set_item("phase", names_array(py, &PHASES, self.phase)?)?;
        d.set_item("support_z", array1(py, self.support_z))?;
        d.set_item("omega", array1(py, self.omega))?;
        Ok(d.into_any().unbind())
    }
}

/// Names of the phases in index order.
pub const PHASES: [&str; 4] = ["ds1", "ss1", "ds2", "ss2"];

#[pymethods]
impl PyPlan {
    /// The measurements, a dict with the keys and values of `safegait plan --json`
    /// (verified, desired_point_error_max_m, violation_max_dense, dcm_error_second_step_m,
    /// timing_ms {learn, plan, stages}, footholds, robot, task, paper, ...). A new dict on
    /// every access.
    #[getter(report)]
    fn py_report(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        self.report(py)
    }

    /// True when every row holds on the 1 ms grid (always, for a returned plan).
    #[getter]
    fn verified(&self) -> bool {
        self.inner.report.verified
    }

    /// Duration 2T (s).
    #[getter]
    fn duration(&self) -> f64 {
        self.inner.duration()
    }

    /// The footholds planned on.
    #[getter]
    fn footholds(&self) -> PyFootholds {
        PyFootholds {
            inner: self.inner.footholds,
            task: self.task,
        }
    }

    /// The task (`"task1"`, `"task2"`) if planned with `task=` or `Footholds.for_task`, else None.
    #[getter]
    fn task(&self) -> Option<&'static str> {
        self.task.map(|t| t.name())
    }

    /// `eta(t) = [cx, cy, cz, dcx, dcy, dcz, ddcx, ddcy, ddcz]` (m, m/s, m/s^2, world frame)
    /// at t (s; clamped to [0, 2T]), shape (9,).
    fn eval<'py>(&self, py: Python<'py>, t: f64) -> Bound<'py, PyArray1<f64>> {
        let mut out = [0.0; 9];
        self.inner.eval_into(t, &mut out);
        PyArray1::from_slice(py, &out)
    }

    /// The phase at t (s): `"ds1"`, `"ss1"`, `"ds2"` or `"ss2"` (eq. 18).
    fn phase(&self, t: f64) -> &'static str {
        self.inner.phase(t).name()
    }

    /// The DCM capture region at t (s), world frame (m, eqs. 19-22):
    /// `((x_lo, x_hi), (y_lo, y_hi))`.
    fn dcm_bounds(&self, t: f64) -> ((f64, f64), (f64, f64)) {
        let [x, y] = self.inner.dcm_bounds(t);
        ((x.min, x.max), (y.min, y.max))
    }

    /// The plan at times spaced `dt` (s) over [0, 2T], both ends included (at the default
    /// 1 ms, the plan's own 1 kHz samples, those of `plan.csv`). A dict of NumPy float64
    /// arrays, world frame:
    ///
    /// - `t` (n,): s;
    /// - `eta` (n, 9): [c, dc, ddc]; `com` (n, 3) m, `com_vel` (n, 3) m/s, `com_acc` (n, 3)
    ///   m/s^2 (its three parts);
    /// - `dcm` (n, 2): the true DCM [x, y] (m; eq. 9 with omega of eq. 8);
    /// - `cop` (n, 2): the implied CoP [x, y] (m; eq. 7);
    /// - `dcm_lo`, `dcm_hi` (n, 2): the DCM capture region's lower and upper bound per axis
    ///   [x, y] (m; eqs. 19-22, the one-step region in the first step, the next foot's
    ///   zero-step region in the second);
    /// - `phase` (n,): `"ds1"`, `"ss1"`, `"ds2"`, `"ss2"` (a NumPy string array);
    /// - `support_z` (n,): the ground height under the CoM (m); `omega` (n,): 1/s (eq. 8).
    #[pyo3(signature = (dt = 0.001))]
    fn sample(&self, py: Python<'_>, dt: f64) -> PyResult<Py<PyAny>> {
        let plan = &self.inner;
        let duration = plan.duration();
        let grid = sample_times(py, duration, dt)?;
        let own =
            grid.len() == plan.times().len() && grid.iter().zip(plan.times()).all(|(a, b)| a == b);
        let mut table = SampleTable::with_capacity(grid.len());
        for (k, &t) in grid.iter().enumerate() {
            let e: Eta = if own {
                plan.samples[k]
            } else {
                let mut out = [0.0; 9];
                plan.eval_into(t, &mut out);
                Eta::from(out)
            };
            let (xi, p) = if own {
                (plan.dcm[k], plan.cop[k])
            } else {
                (plan.dcm(t, &e), plan.cop(t, &e))
            };
            table.push(
                &e,
                xi,
                p,
                plan.dcm_bounds(t),
                plan.phase(t),
                plan.support_height(t),
                plan.omega(t, &e),
            );
        }
        table.into_dict(py, grid)
    }

    fn __repr__(&self) -> String {
        let f = &self.inner.footholds;
        format!(
            "Plan(duration={} s, support={:?}, next=[{}, {}, {}], verified={})",
            self.inner.duration(),
            f.support.name(),
            f.next.x,
            f.next.y,
            f.next.z,
            self.inner.report.verified
        )
    }
}

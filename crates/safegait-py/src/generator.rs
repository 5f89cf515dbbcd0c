//! `Generator` and `Trajectory`: the paper's baselines (vanilla LMPC, LMPC with passive
//! safety, NMPC by SQP, LQR-DCM) as two-step planners callable from Python, behind the
//! library's one `Generator` interface (the one the walk drives).

use std::sync::Arc;

use numpy::PyArray1;
use pyo3::prelude::*;
use safegait::InputError as RsInputError;
use safegait::baselines::{Method, Prepared, build_baseline};
use safegait::constraints::{ConstraintSpec, Constraints, Phase};
use safegait::learn::Formulation;
use safegait::model::{Eta, Footholds, vhip};
use safegait::plan::{Generator, Outcome, SolveStats, Trajectory, Verification, verify_trajectory};

use crate::convert::json_to_py;
use crate::errors::{baseline_error, generator_plan_error, guarded, input_error, panic_error};
use crate::plan::{SampleTable, plan_args, sample_times};
use crate::robot::{PyFootholds, PyRobot};
use crate::skill::robot_arg;

/// Verification grid of the rows at the reference times (s), as the walk's.
const GRID_DT_S: f64 = 0.025;
/// Dense verification grid (s): 1 kHz.
const DENSE_DT_S: f64 = 1e-3;

/// A baseline walking generator of the paper's comparisons for one robot (its step timing):
/// `vanilla_lmpc` (robust 3-D linear MPC, ref. [43]), `lmpc_safe` (the same with 3-D
/// zero-step capturability at the end of the horizon, ref. [9]), `nmpc_sqp` (NMPC with the
/// variable-height CoP by SQP, ref. [44]) or `lqr_dcm` (time-varying DCM with an LQR,
/// ref. [30]), with the standard settings of `safegait compare`. Each plan is checked
/// against the rows of the chosen formulation (`safegait` or `paper`) as the walk checks
/// it. LC-KMP is learned, not built: use `Skill.learn(...).planner()`.
#[pyclass(frozen, module = "safegait._core", name = "Generator")]
pub struct PyGenerator {
    inner: Box<dyn Generator>,
    method: Method,
    robot: Arc<safegait::Robot>,
    spec: ConstraintSpec,
    formulation: String,
}

#[pymethods]
impl PyGenerator {
    /// Build the baseline `method` for `robot` (releases the GIL; the MPCs condense their
    /// prediction matrices here).
    ///
    /// Args:
    ///     method: `"vanilla_lmpc"`, `"lmpc_safe"`, `"nmpc_sqp"` or `"lqr_dcm"`.
    ///     robot: a `Robot`, or a built-in name / robot file path for `Robot.load`.
    ///     formulation: the rows each plan is verified against and whose DCM bounds
    ///         `Trajectory.dcm_bounds` gives: `"safegait"` (default) or `"paper"`.
    ///
    /// Raises:
    ///     InputError: an unknown method or formulation, or `lc_kmp`.
    ///     SafegaitError: the baseline cannot be built for this robot.
    #[new]
    #[pyo3(signature = (method, robot, formulation = "safegait"))]
    fn new(
        py: Python<'_>,
        method: &str,
        robot: &Bound<'_, PyAny>,
        formulation: &str,
    ) -> PyResult<Self> {
        let m: Method = method
            .parse()
            .map_err(|e: RsInputError| input_error(py, &e))?;
        if m == Method::LcKmp {
            return Err(input_error(
                py,
                &RsInputError::field(
                    "method",
                    "LC-KMP is learned, not built: use Skill.learn(robot, ...).planner()",
                ),
            ));
        }
        let f = Formulation::by_name(formulation).ok_or_else(|| {
            input_error(
                py,
                &RsInputError::field(
                    "formulation",
                    format!("unknown formulation {formulation:?}; expected safegait or paper"),
                ),
            )
        })?;
        let robot = robot_arg(py, robot, "robot")?;
        let inner = py
            .detach(|| guarded(|| build_baseline(m, &robot)))
            .map_err(panic_error)?
            .map_err(|e| baseline_error(py, e))?;
        Ok(PyGenerator {
            inner,
            method: m,
            robot: Arc::new(robot),
            spec: f.constraints,
            formulation: f.name,
        })
    }

    /// Plan two steps from `state` (releases the GIL). Arguments as `Planner.plan`: the
    /// footholds `d^{i-1}`, `d^i`, `d^{i+1}` ([x, y, z] in m, world frame, or a `Footholds`
    /// as `previous`), the support side on `current`, the state [c, dc, ddc] (m, m/s,
    /// m/s^2) or None (the first desired point), and the nominal CoM heights over the three
    /// footholds (m).
    ///
    /// Returns:
    ///     A `Trajectory` (verified or not: `report["verified"]` says; a baseline without
    ///     safety constraints may return a plan that violates them).
    ///
    /// Raises:
    ///     InputError: malformed arguments or unreachable footholds (`field`).
    ///     SolverError: the method's QP or SQP failed (infeasible, not converged).
    #[pyo3(signature = (previous = None, current = None, next = None, support = "right", state = None, *, com_heights = None))]
    #[allow(clippy::too_many_arguments)]
    fn plan(
        &self,
        py: Python<'_>,
        previous: Option<&Bound<'_, PyAny>>,
        current: Option<&Bound<'_, PyAny>>,
        next: Option<&Bound<'_, PyAny>>,
        support: &str,
        state: Option<&Bound<'_, PyAny>>,
        com_heights: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyTrajectory> {
        let (request, _) = plan_args(
            py,
            &self.robot,
            previous,
            current,
            next,
            support,
            state,
            None,
            com_heights,
        )?;
        // The request checked as LC-KMP checks it (a baseline reports only a message).
        Prepared::from_request(&self.robot, &request).map_err(|e| input_error(py, &e))?;
        let result = py
            .detach(|| {
                guarded(|| {
                    let t0 = std::time::Instant::now();
                    let g = self.inner.plan(&request)?;
                    let ms = t0.elapsed().as_secs_f64() * 1e3;
                    let constraints =
                        Constraints::new(&self.robot, &request.footholds, self.spec.clone());
                    let report = g.report.unwrap_or_else(|| {
                        verify_trajectory(
                            &constraints,
                            g.trajectory.as_ref(),
                            GRID_DT_S,
                            DENSE_DT_S,
                            ms,
                        )
                    });
                    Ok(PyTrajectory {
                        trajectory: g.trajectory,
                        constraints,
                        footholds: g.footholds,
                        outcome: g.outcome,
                        report,
                        stats: g.stats,
                        generator: self.method.key(),
                        formulation: self.formulation.clone(),
                    })
                })
            })
            .map_err(panic_error)?;
        result.map_err(|e| generator_plan_error(py, e))
    }

    /// The method's key (`vanilla_lmpc`, `lmpc_safe`, `nmpc_sqp`, `lqr_dcm`).
    #[getter]
    fn name(&self) -> &'static str {
        self.method.key()
    }

    /// The method's label with the paper's reference (`vanilla LMPC [43]`, ...).
    #[getter]
    fn label(&self) -> &'static str {
        self.method.label()
    }

    /// The formulation whose rows the plans are verified against.
    #[getter]
    fn formulation(&self) -> String {
        self.formulation.clone()
    }

    /// The robot the generator was built for.
    #[getter]
    fn robot(&self) -> PyRobot {
        PyRobot {
            inner: Arc::clone(&self.robot),
        }
    }

    fn __repr__(&self) -> String {
        format!(
            "Generator({:?}, robot={:?}, formulation={:?})",
            self.method.key(),
            self.robot.name,
            self.formulation
        )
    }
}

/// A baseline's two-step CoM trajectory `eta(t)` over [0, 2T] (world frame, m, m/s,
/// m/s^2) with the phases, DCM bounds and support heights of its rows (Section IV), and
/// the walk's check of it (`report`).
#[pyclass(frozen, module = "safegait._core", name = "Trajectory")]
pub struct PyTrajectory {
    trajectory: Arc<dyn Trajectory>,
    constraints: Constraints,
    footholds: Footholds,
    outcome: Outcome,
    report: Verification,
    stats: SolveStats,
    generator: &'static str,
    formulation: String,
}

impl PyTrajectory {
    fn end(&self) -> f64 {
        self.constraints.phases.end()
    }

    fn eta(&self, t: f64) -> Eta {
        let mut out = [0.0; 9];
        self.trajectory
            .eval_into(t.clamp(0.0, self.end()), &mut out);
        Eta::from(out)
    }

    fn phase_of(&self, t: f64) -> Phase {
        self.constraints.phases.phase_at(t.clamp(0.0, self.end()))
    }

    fn bounds(&self, t: f64) -> [safegait::model::Interval; 2] {
        let t = t.clamp(0.0, self.end());
        let p = self.phase_of(t);
        [
            safegait::constraints::dcm::region(&self.constraints, t, p, 0),
            safegait::constraints::dcm::region(&self.constraints, t, p, 1),
        ]
    }
}

#[pymethods]
impl PyTrajectory {
    /// Duration 2T (s).
    #[getter]
    fn duration(&self) -> f64 {
        self.end()
    }

    /// The generator's key (`vanilla_lmpc`, ...).
    #[getter]
    fn generator(&self) -> &'static str {
        self.generator
    }

    /// The footholds planned on.
    #[getter]
    fn footholds(&self) -> PyFootholds {
        PyFootholds {
            inner: self.footholds,
            task: None,
        }
    }

    /// `"planned"`, or `"not_capturable"` (the state could not be kept: the trajectory
    /// starts `error_m` away from it).
    #[getter]
    fn outcome(&self) -> &'static str {
        match self.outcome {
            Outcome::Planned => "planned",
            Outcome::NotCapturable { .. } => "not_capturable",
        }
    }

    /// Distance between the requested state and the trajectory at t = 0 (m) when not
    /// capturable, else None.
    #[getter]
    fn error_m(&self) -> Option<f64> {
        match self.outcome {
            Outcome::Planned => None,
            Outcome::NotCapturable { error_m, .. } => Some(error_m),
        }
    }

    /// True when no row of the formulation is violated on the 1 ms grid.
    #[getter]
    fn verified(&self) -> bool {
        self.report.verified
    }

    /// The check against the rows of Section IV, as the walk makes it: a dict with
    /// `verified`, `violation_max_grid`, `violation_max_dense`, `cop_outside_support_max_m`,
    /// `desired_point_error_max_m`, `plan_ms`, plus `generator`, `formulation`, `outcome`
    /// and the solver counters under `stats`. A new dict on every access.
    #[getter]
    fn report(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let mut v = serde_json::to_value(self.report).unwrap_or(serde_json::Value::Null);
        if let Some(o) = v.as_object_mut() {
            o.insert("generator".into(), self.generator.into());
            o.insert("formulation".into(), self.formulation.clone().into());
            o.insert("outcome".into(), self.outcome().into());
            o.insert(
                "stats".into(),
                serde_json::to_value(&self.stats).unwrap_or(serde_json::Value::Null),
            );
        }
        json_to_py(py, &v)
    }

    /// `eta(t) = [c, dc, ddc]` (m, m/s, m/s^2, world frame) at t (s; clamped to [0, 2T]),
    /// shape (9,).
    fn eval<'py>(&self, py: Python<'py>, t: f64) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.eta(t).as_slice())
    }

    /// The phase at t (s): `"ds1"`, `"ss1"`, `"ds2"` or `"ss2"` (eq. 18).
    fn phase(&self, t: f64) -> &'static str {
        self.phase_of(t).name()
    }

    /// The DCM capture region at t (s), world frame (m, eqs. 19-22):
    /// `((x_lo, x_hi), (y_lo, y_hi))`.
    fn dcm_bounds(&self, t: f64) -> ((f64, f64), (f64, f64)) {
        let [x, y] = self.bounds(t);
        ((x.min, x.max), (y.min, y.max))
    }

    /// The support height `d_z` under the CoM at t (m), the one omega (eq. 8) uses.
    fn support_z(&self, t: f64) -> f64 {
        self.constraints.support_height(t.clamp(0.0, self.end()))
    }

    /// The trajectory every `dt` seconds over [0, 2T], both ends included: the keys of
    /// `Plan.sample` (`t`, `eta`, `com`, `com_vel`, `com_acc`, `dcm`, `cop`, `dcm_lo`,
    /// `dcm_hi`, `phase`, `support_z`, `omega`), NumPy arrays, world frame.
    #[pyo3(signature = (dt = 0.001))]
    fn sample(&self, py: Python<'_>, dt: f64) -> PyResult<Py<PyAny>> {
        let duration = self.end();
        let grid = sample_times(py, duration, dt)?;
        let mut table = SampleTable::with_capacity(grid.len());
        for &t in &grid {
            let e = self.eta(t);
            let w = self.constraints.true_omega(t, &e);
            table.push(
                &e,
                vhip::dcm(&e, w),
                vhip::cop(&e, w),
                self.bounds(t),
                self.phase_of(t),
                self.constraints.support_height(t),
                w,
            );
        }
        table.into_dict(py, grid)
    }

    fn __repr__(&self) -> String {
        let f = &self.footholds;
        format!(
            "Trajectory(generator={:?}, duration={} s, support={:?}, next=[{}, {}, {}], verified={})",
            self.generator,
            self.end(),
            f.support.name(),
            f.next.x,
            f.next.y,
            f.next.z,
            self.report.verified
        )
    }
}

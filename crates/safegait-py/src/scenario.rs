//! `Scenario`: a walking scenario as the library reads it (the footholds its `[[steps]]`
//! generate, its start, pushes, brake, robot and skill), for walking it with your own
//! simulator and controller.

use std::sync::Arc;

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use safegait::Side;
use safegait::sim::push::PushSize;
use safegait::walk::sweep::default_push_time;
use safegait::walk::{Overrides, Scenario};

use crate::convert::array2;
use crate::robot::PyRobot;
use crate::walk::scenario_arg;

/// A walking scenario (docs/scenarios.md), read and checked by the library: what
/// `safegait walk` walks. For walking it with another simulator: the footholds with their
/// sides, step timing and nominal CoM heights, the start state, the pushes (with their
/// velocity change), the brake time, the robot, and what the skill is learned from.
#[pyclass(frozen, module = "safegait._core", name = "Scenario")]
pub struct PyScenario {
    inner: Arc<Scenario>,
}

#[pymethods]
impl PyScenario {
    /// A built-in scenario by name, a scenario TOML file (str or path), or the TOML text
    /// itself; `robot`, `demos` and `formulation` replace the scenario's (as the CLI's
    /// `--robot`, `--demos`, `--formulation`).
    ///
    /// Raises:
    ///     InputError: an unknown scenario or a malformed file (`file`, `line`, `field`).
    #[staticmethod]
    #[pyo3(signature = (scenario, *, robot = None, demos = None, formulation = None))]
    fn load(
        py: Python<'_>,
        scenario: &Bound<'_, PyAny>,
        robot: Option<String>,
        demos: Option<std::path::PathBuf>,
        formulation: Option<String>,
    ) -> PyResult<Self> {
        let overrides = Overrides {
            robot,
            demos,
            formulation,
        };
        let s = scenario_arg(py, scenario, &overrides)?;
        Ok(PyScenario { inner: Arc::new(s) })
    }

    /// The scenario's name.
    #[getter]
    fn name(&self) -> String {
        self.inner.name.clone()
    }

    /// Its description.
    #[getter]
    fn description(&self) -> String {
        self.inner.description.clone()
    }

    /// Where it was read from.
    #[getter]
    fn path(&self) -> String {
        self.inner.path.display().to_string()
    }

    /// The robot that walks.
    #[getter]
    fn robot(&self) -> PyRobot {
        PyRobot::new(self.inner.robot.clone())
    }

    /// The robot the demonstrations were recorded on (Remark 3 scales them to `robot`).
    #[getter]
    fn source_robot(&self) -> PyRobot {
        PyRobot::new(self.inner.source_robot.clone())
    }

    /// The LC-KMP formulation (`safegait` or `paper`).
    #[getter]
    fn formulation(&self) -> String {
        self.inner.formulation.name.clone()
    }

    /// GMM components of the skill.
    #[getter]
    fn components(&self) -> usize {
        self.inner.learn.gmm.components
    }

    /// The demonstrations the skill is learned from, as recorded on `source_robot`: a list
    /// of arrays of shape (n, 10), columns `t, cx, cy, cz, dcx, dcy, dcz, ddcx, ddcy, ddcz`
    /// (canonical frame, right foot in support first), as `Skill.learn(demos=...)` takes
    /// them.
    fn demonstrations(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let set = if self.inner.demos.support == Side::Left {
            self.inner.demos.mirrored()
        } else {
            self.inner.demos.clone()
        };
        let list = PyList::empty(py);
        for d in &set.demos {
            let rows: Vec<[f64; 10]> =
                d.t.iter()
                    .zip(&d.eta)
                    .map(|(t, e)| {
                        let mut r = [0.0; 10];
                        r[0] = *t;
                        r[1..].copy_from_slice(e.as_slice());
                        r
                    })
                    .collect();
            list.append(array2(py, &rows)?)?;
        }
        Ok(list.into_any().unbind())
    }

    /// Mass for the pushes' impulses (kg), or None.
    #[getter]
    fn mass_kg(&self) -> Option<f64> {
        self.inner.mass_kg
    }

    /// Every foothold in walking order (0 and 1: the initial feet), each a dict: `index`,
    /// `position` [x, y, z] (m, world frame, centre of the sole), `side` (`left`,
    /// `right`), `step_time_s` and `double_support_ratio` of the step that lands there,
    /// `com_height_m` (the nominal CoM height above it). Cycle k plans footholds k, k+1,
    /// k+2 with the support on k+1. The columns of `footsteps.csv`.
    #[getter]
    fn footholds(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let list = PyList::empty(py);
        for f in &self.inner.footholds {
            let d = PyDict::new(py);
            d.set_item("index", f.index)?;
            d.set_item("position", f.position.to_vec())?;
            d.set_item("side", f.side.name())?;
            d.set_item("step_time_s", f.timing.step_time_s)?;
            d.set_item("double_support_ratio", f.timing.double_support_ratio)?;
            d.set_item("com_height_m", f.com_height_m)?;
            list.append(d)?;
        }
        Ok(list.into_any().unbind())
    }

    /// The state the first plan starts from, [c, dc, ddc] shape (9,): at rest, the CoM
    /// `z_c` above the first foothold, shifted toward the first support foot by the
    /// scenario's `weight_shift_m`; None when the walk starts walking (the first plan's
    /// own first desired point).
    #[getter]
    fn initial_state<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.inner
            .initial_state()
            .map(|e| PyArray1::from_slice(py, e.as_slice()))
    }

    /// Number of two-step plans without a brake (footholds minus 2).
    #[getter]
    fn cycles(&self) -> usize {
        self.inner.cycles()
    }

    /// Start time of every cycle without a brake (s).
    #[getter]
    fn cycle_starts(&self) -> Vec<f64> {
        self.inner.cycle_starts()
    }

    /// The brake time (s), or None: the first cycle starting at or after it is the last
    /// plan (executed to its end, 2T, stopping on its `next` foothold).
    #[getter]
    fn brake_time_s(&self) -> Option<f64> {
        self.inner.brake_time_s
    }

    /// The pushes in time order, each a dict: `time_s`, `delta_v_mps` [x, y] (the CoM
    /// velocity change: the impulse divided by `mass_kg`, or the given velocity),
    /// `impulse_Ns` (None for a push given as a velocity) and `direction`.
    #[getter]
    fn pushes(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let list = PyList::empty(py);
        for p in &self.inner.pushes {
            let d = PyDict::new(py);
            d.set_item("time_s", p.time_s)?;
            let dv = p.delta_v(self.inner.mass_kg).map(|v| vec![v.x, v.y]);
            d.set_item("delta_v_mps", dv)?;
            d.set_item(
                "impulse_Ns",
                match p.size {
                    PushSize::ImpulseNs(j) => Some(j),
                    PushSize::VelocityMps(_) => None,
                },
            )?;
            d.set_item("direction", p.direction.name())?;
            list.append(d)?;
        }
        Ok(list.into_any().unbind())
    }

    /// The push time of `safegait push-sweep` (s): the scenario's first push, otherwise the
    /// middle of the single support of its middle cycle.
    #[getter]
    fn push_sweep_time_s(&self) -> f64 {
        default_push_time(&self.inner)
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario({:?}, robot={:?}, footholds={}, pushes={}, brake_time_s={:?})",
            self.inner.name,
            self.inner.robot.name,
            self.inner.footholds.len(),
            self.inner.pushes.len(),
            self.inner.brake_time_s
        )
    }
}

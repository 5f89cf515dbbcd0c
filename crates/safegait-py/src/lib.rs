//! `safegait._core`: the compiled half of the `safegait` Python package (the Python half,
//! `python/safegait/__init__.py`, re-exports it). A thin front end: it converts arguments,
//! calls the library without the GIL, and converts results (NumPy arrays, dicts equal to
//! the CLI's JSON) and errors (exceptions with typed fields). No logic of its own.

mod convert;
mod errors;
mod generator;
mod plan;
mod robot;
mod scenario;
mod skill;
mod walk;

use pyo3::prelude::*;

/// Safe two-step CoM plans for humanoid walking (LC-KMP with linearised capturability).
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("BUILTIN_ROBOTS", safegait::Robot::BUILTIN.to_vec())?;
    m.add("BUILTIN_SCENARIOS", safegait::walk::BUILTIN.to_vec())?;
    m.add("TASKS", vec!["task1", "task2"])?;
    m.add(
        "BASELINES",
        safegait::baselines::Method::ALL
            .iter()
            .filter(|m| **m != safegait::baselines::Method::LcKmp)
            .map(|m| m.key())
            .collect::<Vec<_>>(),
    )?;
    m.add_class::<robot::PyRobot>()?;
    m.add_class::<robot::PyFootholds>()?;
    m.add_class::<skill::PySkill>()?;
    m.add_class::<plan::PyPlanner>()?;
    m.add_class::<plan::PyPlan>()?;
    m.add_class::<walk::PyWalkResult>()?;
    m.add_class::<scenario::PyScenario>()?;
    m.add_class::<generator::PyGenerator>()?;
    m.add_class::<generator::PyTrajectory>()?;
    m.add_function(wrap_pyfunction!(walk::walk, m)?)?;
    m.add_function(wrap_pyfunction!(walk::compare, m)?)?;
    errors::register(m)?;
    Ok(())
}

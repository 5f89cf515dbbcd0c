//! The exceptions of the package and the conversion of every library error into one of
//! them, with its typed fields set as attributes. A panic inside the library never reaches
//! Python as such: [`guarded`] turns it into a `SafegaitError`.

use std::panic::{AssertUnwindSafe, catch_unwind};

use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use safegait::InputError as RsInputError;
use safegait::LearnError as RsLearnError;
use safegait::apps::compare_walks::WalkCompareError;
use safegait::baselines::BaselineError;
use safegait::constraints::diagnose::Infeasibility;
use safegait::plan::{GeneratorError, PlanError};
use safegait::walk::WalkError;

create_exception!(
    safegait,
    SafegaitError,
    PyException,
    "Base class of every error safegait raises."
);
create_exception!(
    safegait,
    InputError,
    SafegaitError,
    "A malformed, inconsistent or out-of-range input, located as precisely as the format \
allows: `file` (str or None), `line` (1-based int or None; for an array, its row), `field` \
(TOML key, CSV column or argument name, or None) and `message`."
);
create_exception!(
    safegait,
    InfeasibleError,
    SafegaitError,
    "A request that cannot be planned: `step` ('first' or 'second'), `phase` ('ds1', 'ss1', \
'ds2', 'ss2'), `t_s` (time in the plan, s), `family` ('step-length', 'step-width', \
'step-rise', 'dcm', 'cop', 'vertical', 'omega', 'friction'), `binding` (the constraint that \
cannot be met, then the rows that prevent it), `constraint` (the first of `binding`), \
`conflicting` (the rest), `field` (the request argument to change, or None), `reason` and \
`source` ('phase_one' or 'certificate')."
);
create_exception!(
    safegait,
    NotCapturableError,
    SafegaitError,
    "The given state cannot start a safe plan: the closest safe plan starts `error_m` metres \
away from it. `binding`: the rows active at t = 0; `plan`: the plan that was found."
);
create_exception!(
    safegait,
    UnsafePlanError,
    SafegaitError,
    "The plan violates a safety constraint beyond tolerance on the 1 ms grid. It is returned \
for inspection only: `plan` (a Plan) and `report` (its dict, as `safegait plan --json`)."
);
create_exception!(
    safegait,
    LearnError,
    SafegaitError,
    "Learning a skill failed: `kind` ('too_few_demonstrations', 'too_few_samples', \
'non_finite', 'not_positive_definite', 'unusable'), and for too few demonstrations or \
samples `needed` and `got`."
);
create_exception!(
    safegait,
    SolverError,
    SafegaitError,
    "A QP solver failed (iteration limit, numerical breakdown)."
);

/// Register the exception types in the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("SafegaitError", py.get_type::<SafegaitError>())?;
    m.add("InputError", py.get_type::<InputError>())?;
    m.add("InfeasibleError", py.get_type::<InfeasibleError>())?;
    m.add("NotCapturableError", py.get_type::<NotCapturableError>())?;
    m.add("UnsafePlanError", py.get_type::<UnsafePlanError>())?;
    m.add("LearnError", py.get_type::<LearnError>())?;
    m.add("SolverError", py.get_type::<SolverError>())?;
    Ok(())
}

/// Set attributes on a freshly made exception.
fn with_attrs<'py>(
    py: Python<'py>,
    err: PyErr,
    attrs: impl FnOnce(&Bound<'py, PyAny>) -> PyResult<()>,
) -> PyErr {
    let value = err.value(py).clone().into_any();
    match attrs(&value) {
        Ok(()) => err,
        Err(e) => e,
    }
}

/// An `InputError` with its fields.
pub fn input_error(py: Python<'_>, e: &RsInputError) -> PyErr {
    let err = InputError::new_err(e.to_string());
    with_attrs(py, err, |v| {
        v.setattr("file", e.file.as_ref().map(|f| f.display().to_string()))?;
        v.setattr("line", e.line)?;
        v.setattr("field", e.field.clone())?;
        v.setattr("message", e.message.clone())
    })
}

/// An `InfeasibleError` with its fields.
pub fn infeasible_error(py: Python<'_>, inf: &Infeasibility) -> PyErr {
    let err = InfeasibleError::new_err(format!("infeasible: {inf}"));
    with_attrs(py, err, |v| {
        let step = match inf.step {
            safegait::constraints::diagnose::Step::First => "first",
            safegait::constraints::diagnose::Step::Second => "second",
        };
        let source = match inf.source {
            safegait::constraints::diagnose::Source::PhaseOne => "phase_one",
            safegait::constraints::diagnose::Source::Certificate => "certificate",
        };
        let mut binding = vec![inf.constraint.clone()];
        binding.extend(inf.conflicting.iter().cloned());
        v.setattr("step", step)?;
        v.setattr("phase", inf.phase.name())?;
        v.setattr("t_s", inf.t_s)?;
        v.setattr("family", inf.family.name())?;
        v.setattr("binding", binding)?;
        v.setattr("constraint", inf.constraint.clone())?;
        v.setattr("conflicting", inf.conflicting.clone())?;
        v.setattr("field", inf.field.clone())?;
        v.setattr("reason", inf.reason.clone())?;
        v.setattr("source", source)
    })
}

/// A `LearnError` (or the `InputError` / `SolverError` it passes on).
pub fn learn_error(py: Python<'_>, e: &RsLearnError) -> PyErr {
    let (kind, counts) = match e {
        RsLearnError::Input(e) => return input_error(py, e),
        RsLearnError::Qp(e) => return SolverError::new_err(format!("QP: {e}")),
        RsLearnError::TooFewDemonstrations { needed, got } => {
            ("too_few_demonstrations", Some((*needed, *got)))
        }
        RsLearnError::TooFewSamples { needed, got, .. } => {
            ("too_few_samples", Some((*needed, *got)))
        }
        RsLearnError::NonFinite { .. } => ("non_finite", None),
        RsLearnError::NotPositiveDefinite { .. } => ("not_positive_definite", None),
        RsLearnError::Unusable(_) => ("unusable", None),
    };
    let err = LearnError::new_err(format!("learning: {e}"));
    with_attrs(py, err, |v| {
        v.setattr("kind", kind)?;
        v.setattr("needed", counts.map(|c| c.0))?;
        v.setattr("got", counts.map(|c| c.1))
    })
}

/// The Python argument a request field of the library is given by.
fn argument(field: &str) -> &str {
    match field {
        "initial_state" => "state",
        "com_heights_m" => "com_heights",
        other => other,
    }
}

/// The exception of a planning error. `make_plan` wraps a plan carried by the error (an
/// unsafe or not capturable plan) as a Python `Plan`.
pub fn plan_error(
    py: Python<'_>,
    e: PlanError,
    make_plan: impl FnOnce(safegait::plan::Plan) -> PyResult<Py<PyAny>>,
    report_of: impl FnOnce(&Bound<'_, PyAny>) -> PyResult<Py<PyAny>>,
) -> PyErr {
    // The library's own message of the error, for the exceptions that carry a plan.
    let message = e.to_string();
    match e {
        PlanError::Input(mut e) => {
            e.field = e.field.map(|f| argument(&f).to_string());
            input_error(py, &e)
        }
        PlanError::Infeasible(mut inf) => {
            inf.field = inf.field.map(|f| argument(&f).to_string());
            infeasible_error(py, &inf)
        }
        PlanError::Qp(e) => SolverError::new_err(format!("QP solver: {e}")),
        PlanError::Unsafe { plan, .. } => {
            let err = UnsafePlanError::new_err(message);
            let plan = match make_plan(*plan) {
                Ok(p) => p,
                Err(e) => return e,
            };
            with_attrs(py, err, |v| {
                let report = report_of(plan.bind(py))?;
                v.setattr("plan", plan)?;
                v.setattr("report", report)
            })
        }
        PlanError::NotCapturable {
            error_m,
            binding,
            plan,
        } => {
            let message = format!(
                "the current state is not capturable: the closest safe plan starts {error_m:.4} m away from it; binding at t = 0: {}",
                binding.join("; ")
            );
            let err = NotCapturableError::new_err(message);
            let plan = match make_plan(*plan) {
                Ok(p) => p,
                Err(e) => return e,
            };
            with_attrs(py, err, |v| {
                v.setattr("error_m", error_m)?;
                v.setattr("binding", binding)?;
                v.setattr("plan", plan)
            })
        }
    }
}

/// The exception of a walking generator's error (no plan carried: a walk reports only
/// whether its first plan could be made).
fn generator_error(py: Python<'_>, e: GeneratorError) -> PyErr {
    match e {
        GeneratorError::Plan(PlanError::Input(e)) => input_error(py, &e),
        GeneratorError::Plan(PlanError::Infeasible(inf)) => infeasible_error(py, &inf),
        other => SafegaitError::new_err(format!("the first plan of the walk failed: {other}")),
    }
}

/// The exception of a baseline generator's plan that failed (`Generator.plan`): input and
/// infeasibility errors as the planner's, a failed QP or SQP as `SolverError`.
pub fn generator_plan_error(py: Python<'_>, e: GeneratorError) -> PyErr {
    match e {
        GeneratorError::Plan(PlanError::Input(e)) => input_error(py, &e),
        GeneratorError::Plan(PlanError::Infeasible(inf)) => infeasible_error(py, &inf),
        GeneratorError::Plan(PlanError::Qp(e)) => SolverError::new_err(format!("QP solver: {e}")),
        GeneratorError::Other { message, .. } => SolverError::new_err(message),
        other => SafegaitError::new_err(other.to_string()),
    }
}

/// The exception of a walk's error.
pub fn walk_error(py: Python<'_>, e: WalkError) -> PyErr {
    match e {
        WalkError::Input(e) => input_error(py, &e),
        WalkError::Learn(e) => learn_error(py, &e),
        WalkError::Generator(msg) => SafegaitError::new_err(msg),
        WalkError::FirstPlan(e) => generator_error(py, e),
    }
}

/// The exception of an error building a baseline's walking generators.
pub fn walk_compare_error(py: Python<'_>, e: WalkCompareError) -> PyErr {
    match e {
        WalkCompareError::Input(e) => input_error(py, &e),
        WalkCompareError::Learn(e) => learn_error(py, &e),
        WalkCompareError::Baseline(e) => baseline_error(py, e),
        WalkCompareError::Walk(e) => walk_error(py, e),
    }
}

/// The exception of a baseline's error.
pub fn baseline_error(py: Python<'_>, e: BaselineError) -> PyErr {
    match e {
        BaselineError::Input(e) => input_error(py, &e),
        other => SafegaitError::new_err(other.to_string()),
    }
}

/// Run library code, turning a panic into an `Err` with its message (the caller raises it
/// as a `SafegaitError`): no panic crosses into Python.
pub fn guarded<T>(f: impl FnOnce() -> T) -> Result<T, String> {
    catch_unwind(AssertUnwindSafe(f)).map_err(|payload| {
        let msg = payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic".into());
        format!("internal error (a bug in safegait, please report it): {msg}")
    })
}

/// The exception of a caught panic.
pub fn panic_error(msg: String) -> PyErr {
    SafegaitError::new_err(msg)
}

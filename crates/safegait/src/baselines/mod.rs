//! Baseline walking generators of the paper's comparisons (Sections VII-C and VII-E2), side by
//! side with LC-KMP, behind one interface a receding-horizon walker can call.
//!
//! | name           | method                                                         | module |
//! |----------------|----------------------------------------------------------------|--------|
//! | `vanilla_lmpc` | robust 3-D linear MPC, Brasseur et al. 2015 (paper ref. \[43\])   | [`lmpc`] |
//! | `lmpc_safe`    | the same with passive safety, Pajon & Wieber 2019 (ref. \[9\])    | [`lmpc`] |
//! | `nmpc_sqp`     | NMPC with the nonlinear CoP of the variable-height model, solved by SQP, Ding et al. 2019 (ref. \[44\]), with the terminal conditions (36), (41), (44) | [`nmpc`] |
//! | `lqr_dcm`      | time-varying DCM with an LQR on the DCM error, Hopkins, Hong & Leonessa 2014 (ref. \[30\]) | [`lqr_dcm`] |
//! | `lc_kmp`       | the project's planner ([`crate::plan`])                      | [`LcKmp`](crate::plan::LcKmp) |
//!
//! # One interface
//!
//! Every baseline implements the planner layer's [`Generator`] (as LC-KMP does,
//! [`LcKmp`](crate::plan::LcKmp)): given a [`PlanRequest`] (the three footholds, the support
//! side, optionally the robot's current state and per-foothold CoM heights) it returns a
//! [`Generated`](crate::plan::Generated) whose [`Trajectory`](crate::plan::Trajectory) can
//! be evaluated at any `t in [0, 2T]` (the full 9-D state `eta(t)`, world frame). A
//! receding-horizon walker drives any method the same way ([`crate::walk::GeneratorSet`]).
//! Generators hold only footstep-independent precomputation (condensed prediction
//! matrices, Hessian factorisations) and are `Send + Sync`, so one instance serves a whole
//! walk. Each also has an inherent `solve` with its method's own solution (iterates,
//! multipliers, KKT residuals).
//!
//! # Judging
//!
//! [`evaluate()`] applies the same checks to every method's trajectory: zero-step
//! capturability over the second single support (the true DCM, with omega of eq. 8, inside
//! the zero-step region of eq. 22) and the DCM errors of Tables III/IV. The comparison
//! itself (tables, figures, the paper's claims) is an application: `crate::apps::compare`.

pub mod evaluate;
pub mod lmpc;
pub mod lqr_dcm;
pub mod mpc;
pub mod nmpc;
pub mod trajectory;

use std::fmt;
use std::str::FromStr;

use serde::Serialize;

use crate::model::InputError;
use crate::model::footholds::Footholds;
use crate::model::robot::Robot;
use crate::model::state::Eta;
use crate::plan::desired::desired_points_with_heights;
use crate::plan::{Generator, GeneratorError, PlanError, PlanRequest};
use crate::qp::QpError;

pub use evaluate::{Evaluation, Safety, evaluate};
pub use lmpc::{Lmpc, LmpcConfig};
pub use lqr_dcm::{LqrDcm, LqrDcmConfig};
pub use mpc::{Horizon, MpcWeights};
pub use nmpc::{Nmpc, NmpcConfig};
pub use trajectory::{PiecewiseJerk, SampledTrajectory};

/// The methods of the comparison, named as in `safegait compare --json`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// LC-KMP, the project's planner.
    LcKmp,
    /// Robust 3-D linear MPC without passive safety (ref. \[43\]).
    VanillaLmpc,
    /// Linear MPC with 3-D zero-step capturability at the end of the horizon (ref. \[9\]).
    LmpcSafe,
    /// Nonlinear MPC by SQP with the terminal conditions (36), (41), (44) (ref. \[44\]).
    NmpcSqp,
    /// Time-varying DCM with LQR (ref. \[30\]).
    LqrDcm,
}

impl Method {
    /// All methods, in table order.
    pub const ALL: [Method; 5] = [
        Method::VanillaLmpc,
        Method::LmpcSafe,
        Method::NmpcSqp,
        Method::LqrDcm,
        Method::LcKmp,
    ];

    /// The JSON key (`lc_kmp`, `vanilla_lmpc`, `lmpc_safe`, `nmpc_sqp`, `lqr_dcm`).
    pub fn key(self) -> &'static str {
        match self {
            Method::LcKmp => "lc_kmp",
            Method::VanillaLmpc => "vanilla_lmpc",
            Method::LmpcSafe => "lmpc_safe",
            Method::NmpcSqp => "nmpc_sqp",
            Method::LqrDcm => "lqr_dcm",
        }
    }

    /// Human-readable name with the paper's reference number.
    pub fn label(self) -> &'static str {
        match self {
            Method::LcKmp => "LC-KMP (ours)",
            Method::VanillaLmpc => "vanilla LMPC [43]",
            Method::LmpcSafe => "LMPC [9]",
            Method::NmpcSqp => "NMPC [44]",
            Method::LqrDcm => "LQR-DCM [30]",
        }
    }

    /// The solver column of Table V.
    pub fn solver(self) -> &'static str {
        match self {
            Method::LcKmp | Method::VanillaLmpc | Method::LmpcSafe => "QP",
            Method::NmpcSqp => "SQP",
            Method::LqrDcm => "LQR (Riccati)",
        }
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.key())
    }
}

/// Why a baseline produced no trajectory.
#[derive(Debug, thiserror::Error)]
pub enum BaselineError {
    /// The request is invalid (unreachable footholds, non-finite state, bad heights).
    #[error(transparent)]
    Input(#[from] InputError),
    /// A QP of the method failed (infeasible constraints, iteration limit).
    #[error("{method}: QP failed: {error}")]
    Qp {
        /// Which method.
        method: Method,
        /// The solver's error (in the message; not a `source`, so that a report of the
        /// whole chain says it once).
        error: QpError,
    },
    /// The SQP did not converge within its iteration limit.
    #[error(
        "{method}: SQP did not converge in {iterations} iterations (step {step:.3e}, constraint violation {violation:.3e})"
    )]
    NotConverged {
        /// Which method.
        method: Method,
        /// Iterations performed.
        iterations: usize,
        /// Size of the last step (infinity norm of the jerk change, m/s^3).
        step: f64,
        /// Largest violation of a nonlinear constraint at the last iterate.
        violation: f64,
    },
    /// A quantity became non-finite (e.g. the Riccati equation for omega diverged).
    #[error("{method}: non-finite {what}")]
    NonFinite {
        /// Which method.
        method: Method,
        /// What.
        what: String,
    },
    /// The baselines are written for axis-aligned feet (as in the paper): their support and
    /// capture regions are boxes along the world axes, so a turned foothold is refused
    /// rather than planned against the wrong regions.
    #[error(
        "{method}: footholds with a heading are not supported by this baseline (the {foot} foothold turns by {yaw_deg:.2} deg); only LC-KMP plans turned feet"
    )]
    Turned {
        /// Which method.
        method: Method,
        /// `previous`, `current` or `next`.
        foot: &'static str,
        /// Its heading (deg).
        yaw_deg: f64,
    },
    /// The LC-KMP planner failed.
    #[error("lc_kmp: {0}")]
    Plan(PlanError),
    /// A generator failed.
    #[error(transparent)]
    Generator(#[from] GeneratorError),
    /// Drawing a figure failed.
    #[error("plot: {0}")]
    Plot(String),
    /// Learning the LC-KMP skill failed.
    #[error("lc_kmp: {0}")]
    Learn(crate::learn::LearnError),
}

// The prefixed variants' messages hold their causes': no `source`, so that a report of the
// whole chain (`anyhow`'s `{:#}`) says each once.
impl From<PlanError> for BaselineError {
    fn from(e: PlanError) -> Self {
        BaselineError::Plan(e)
    }
}

impl From<crate::learn::LearnError> for BaselineError {
    fn from(e: crate::learn::LearnError) -> Self {
        BaselineError::Learn(e)
    }
}

impl BaselineError {
    /// As the error of a [`Generator`]: the method and the message.
    pub fn into_generator(self) -> GeneratorError {
        match self {
            BaselineError::Plan(e) => GeneratorError::Plan(e),
            BaselineError::Generator(e) => e,
            other => GeneratorError::Other {
                generator: other.method_key().to_string(),
                message: other.to_string(),
            },
        }
    }

    /// `Ok` when every foothold of `request` has heading 0, else [`BaselineError::Turned`].
    pub fn require_aligned(method: Method, request: &PlanRequest) -> Result<(), BaselineError> {
        let yaw = request.footholds.yaw;
        match ["previous", "current", "next"]
            .into_iter()
            .zip(yaw)
            .find(|(_, y)| *y != 0.0)
        {
            Some((foot, y)) => Err(BaselineError::Turned {
                method,
                foot,
                yaw_deg: y.to_degrees(),
            }),
            None => Ok(()),
        }
    }

    /// The key of the method the error belongs to (`lc_kmp` where none is named).
    fn method_key(&self) -> &'static str {
        match self {
            BaselineError::Qp { method, .. }
            | BaselineError::NotConverged { method, .. }
            | BaselineError::NonFinite { method, .. }
            | BaselineError::Turned { method, .. } => method.key(),
            _ => Method::LcKmp.key(),
        }
    }
}

/// What every baseline derives from a request: the checked footholds, the nominal CoM
/// heights over them and the initial state.
#[derive(Debug, Clone, Copy)]
pub struct Prepared {
    /// The footholds (checked reachable).
    pub footholds: Footholds,
    /// Nominal CoM height above `previous`, `current`, `next` (m).
    pub heights: [f64; 3],
    /// State at `t = 0` (world frame).
    pub initial: Eta,
    /// The four desired points of Section VI (world frame), the first replaced by the
    /// current state when one is given.
    pub desired: [crate::plan::desired::DesiredPoint; 4],
}

impl Prepared {
    /// Validate a request the way the LC-KMP planner does and derive the initial state.
    pub fn from_request(robot: &Robot, request: &PlanRequest) -> Result<Prepared, InputError> {
        let valid = request.validate(robot).map_err(|e| e.into_input())?;
        let footholds = *valid.footholds();
        let heights = valid.heights();
        let desired =
            desired_points_with_heights(robot, &footholds, heights, valid.initial_state());
        Ok(Prepared {
            footholds,
            heights,
            initial: desired[0].eta,
            desired,
        })
    }
}

impl FromStr for Method {
    type Err = InputError;

    /// The JSON keys: `lc_kmp`, `vanilla_lmpc`, `lmpc_safe`, `nmpc_sqp`, `lqr_dcm`.
    fn from_str(s: &str) -> Result<Method, InputError> {
        Method::ALL
            .into_iter()
            .find(|m| m.key() == s)
            .ok_or_else(|| {
                InputError::field(
                    "generator",
                    format!(
                        "unknown generator {s:?}; expected one of lc_kmp, lqr_dcm, nmpc_sqp, vanilla_lmpc, lmpc_safe"
                    ),
                )
            })
    }
}

/// Build a baseline for `robot` with its standard settings (the ones of `safegait compare`).
pub fn build_baseline(method: Method, robot: &Robot) -> Result<Box<dyn Generator>, BaselineError> {
    Ok(match method {
        Method::LqrDcm => Box::new(LqrDcm::standard(robot)?),
        Method::NmpcSqp => Box::new(Nmpc::new(robot, NmpcConfig::default())?),
        Method::VanillaLmpc => Box::new(Lmpc::new(robot, LmpcConfig::vanilla())?),
        Method::LmpcSafe => Box::new(Lmpc::new(robot, LmpcConfig::safe())?),
        Method::LcKmp => {
            return Err(InputError::new(
                "LC-KMP is learned, not built: use a skill (`plan::LcKmp`, `walk::GeneratorSet::lc_kmp`)",
            )
            .into());
        }
    })
}

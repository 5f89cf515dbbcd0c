//! Linear MPC for 3-D walking: the vanilla scheme of Brasseur, Sherikov, Collette, Dimitrov
//! & Wieber 2015 (paper ref. \[43\]) and its passively safe extension by Pajon & Wieber 2019
//! (ref. \[9\], "Safe 3D bipedal walking through linear MPC with 3D capturability").
//!
//! # \[43\]: robust linear MPC
//! The CoP of the variable-height pendulum is `p = c_xy - zeta ddc_xy` with
//! `zeta = (c_z - d_z) / (g + ddc_z) = 1/omega^2` (eqs. 7-8 of the LC-KMP paper). Brasseur
//! et al. bound `zeta in [zeta_lo, zeta_hi]`, which is linear:
//! `zeta_lo (g + ddc_z) <= c_z - d_z <= zeta_hi (g + ddc_z)`; then `p` is a convex
//! combination of the two extreme CoPs `c_xy - zeta_lo ddc_xy` and `c_xy - zeta_hi ddc_xy`,
//! and requiring **both** inside the (convex) support region keeps the true CoP inside for
//! every admissible height motion — linear constraints, robust to the unknown `zeta`. With
//! kinematic height limits on `c_z - d_z` this gives, at every sampling time `t_k`,
//! `k = 1..n`:
//! - CoP rows for both zeta bounds ([`ConstraintSpec::cop`]: the project's CoP family is
//!   exactly this construction; single support: the sole; double support: the convex hull
//!   of both soles);
//! - zeta bounds ([`ConstraintSpec::omega`], eq. 24 of the LC-KMP paper, which is the same
//!   inequality with `zeta = 1/omega^2`; for every foot in contact in double support);
//! - height limits ([`ConstraintSpec::vertical`], eq. 23).
//!
//! `omega in [3.4, 5.1]` (Table I) gives `zeta in [1/5.1^2, 1/3.4^2] = [0.0384, 0.0865] s^2`,
//! the heights `[0.51, 0.71]` m; the same robot as LC-KMP. No terminal condition: the
//! scheme keeps balance over the horizon but does not ask the robot to be able to stop
//! ("no passive safety", Section VII-C).
//!
//! # \[9\]: with passive safety
//! Pajon & Wieber keep \[43\] and require 3-D capturability at the end of the horizon: the CoM
//! after the horizon follows an exponential with a fixed `omega_f`, `c(t) = xi + (c_N - xi)
//! e^{-omega_f (t - t_N)}`, which the state at `t_N` joins when `ddc_N + omega_f dc_N = 0`
//! (three equalities; `omega_f = sqrt(g / z_c)`, the value of the authors' MATLAB
//! implementation, `zeta_final = h_com / g`); the CoM then converges to its capture point
//! `xi = c_N + dc_N / omega_f`, which must lie in the final support. The LC-KMP paper
//! (Section VII-C) describes these as "two linear DCM constraints" with the omega extremes,
//! so the capture point is bounded for both `omega_lo` and `omega_hi` — the zero-step rows
//! of eq. (22)/(26) at `t = 2T` ([`ConstraintSpec::dcm`] in the second single support) —
//! and its height `c_z + dc_z / omega_f` within the height limits over the final foot (the
//! authors' implementation bounds the 3-D capture point by the kinematic polyhedron).

use std::sync::Arc;

use super::mpc::{
    Horizon, MpcWeights, Prediction, QpSettings, QpSolution, RowSet, TrackingCost, qp_kkt, solve_qp,
};
use super::trajectory::PiecewiseJerk;
use super::{BaselineError, Method, Prepared};
use crate::constraints::{ConstraintSpec, Constraints, OneStepTiming, PhaseTimes};
use crate::model::robot::{Interval, Robot};
use crate::plan::PlanRequest;
use crate::plan::{Generated, Generator, GeneratorError, SolveStats};
use crate::qp::KktResiduals;

/// Settings of the linear MPC.
#[derive(Debug, Clone)]
pub struct LmpcConfig {
    /// Horizon; default [`Horizon::paper`].
    pub horizon: Option<Horizon>,
    /// Objective weights.
    pub weights: MpcWeights,
    /// Add the terminal capturability conditions of \[9\].
    pub passive_safety: bool,
    /// QP tolerances and row strategy.
    pub qp: QpSettings,
}

impl LmpcConfig {
    /// \[43\] as published: no terminal condition.
    pub fn vanilla() -> Self {
        LmpcConfig {
            horizon: None,
            weights: MpcWeights::default(),
            passive_safety: false,
            qp: QpSettings::default(),
        }
    }

    /// \[9\]: \[43\] with 3-D zero-step capturability at the end of the horizon.
    pub fn safe() -> Self {
        LmpcConfig {
            passive_safety: true,
            ..Self::vanilla()
        }
    }
}

/// The constraint families of \[43\] at the sampling times.
pub fn constraint_spec() -> ConstraintSpec {
    ConstraintSpec {
        one_step_timing: OneStepTiming::StepDuration,
        capture_steps: 1,
        dcm: false,
        cop: true,
        vertical: true,
        omega: true,
        friction: false,
    }
}

/// The terminal DCM rows of \[9\]: the zero-step region of eq. (22) for both omega extremes.
pub fn terminal_spec() -> ConstraintSpec {
    ConstraintSpec {
        dcm: true,
        cop: false,
        vertical: false,
        omega: false,
        friction: false,
        ..constraint_spec()
    }
}

/// A linear MPC generator (\[43\] or \[9\]).
#[derive(Debug, Clone)]
pub struct Lmpc {
    robot: Robot,
    config: LmpcConfig,
    pred: Prediction,
    cost: Arc<TrackingCost>,
}

/// Everything one LMPC solve produced (for tests and diagnostics).
#[derive(Debug, Clone)]
pub struct LmpcSolution {
    /// The trajectory.
    pub trajectory: PiecewiseJerk,
    /// The QP solution with multipliers.
    pub qp: QpSolution,
    /// Linear term of the QP objective.
    pub linear: Vec<f64>,
    /// Candidate inequality rows.
    pub rows: RowSet,
    /// Equality rows.
    pub equalities: RowSet,
    /// `omega_f` of the exponential tail (\[9\] only).
    pub omega_final: Option<f64>,
}

impl Lmpc {
    /// Precompute the prediction and factorise the Hessian (footstep-independent).
    pub fn new(robot: &Robot, config: LmpcConfig) -> Result<Self, BaselineError> {
        let method = if config.passive_safety {
            Method::LmpcSafe
        } else {
            Method::VanillaLmpc
        };
        let horizon = config.horizon.unwrap_or_else(|| Horizon::paper(robot));
        horizon.check(robot)?;
        config.weights.check()?;
        let pred = Prediction::new(horizon);
        let cost = TrackingCost::new(&pred, zeta_bounds(robot), config.weights)
            .map_err(|error| BaselineError::Qp { method, error })?;
        Ok(Lmpc {
            robot: robot.clone(),
            config,
            pred,
            cost: Arc::new(cost),
        })
    }

    /// \[43\] with default settings.
    pub fn vanilla(robot: &Robot) -> Result<Self, BaselineError> {
        Self::new(robot, LmpcConfig::vanilla())
    }

    /// \[9\] with default settings.
    pub fn safe(robot: &Robot) -> Result<Self, BaselineError> {
        Self::new(robot, LmpcConfig::safe())
    }

    /// The settings.
    pub fn config(&self) -> &LmpcConfig {
        &self.config
    }

    /// The horizon.
    pub fn horizon(&self) -> Horizon {
        self.pred.horizon()
    }

    fn method(&self) -> Method {
        if self.config.passive_safety {
            Method::LmpcSafe
        } else {
            Method::VanillaLmpc
        }
    }

    /// KKT residuals of a solution's QP, by plain arithmetic ([`crate::qp::kkt_residuals`]).
    pub fn kkt(&self, sol: &LmpcSolution) -> KktResiduals {
        qp_kkt(
            self.cost.qp(),
            &sol.linear,
            &sol.rows,
            &sol.equalities,
            &sol.qp,
        )
    }

    /// Solve for a request, keeping the QP data.
    pub fn solve(&self, request: &PlanRequest) -> Result<LmpcSolution, BaselineError> {
        let method = self.method();
        BaselineError::require_aligned(method, request)?;
        let task = Prepared::from_request(&self.robot, request)?;
        let f = &task.footholds;
        let pred = &self.pred;
        let h = pred.horizon();
        let phases = PhaseTimes::of(&self.robot);
        let cons = Constraints::new(&self.robot, f, constraint_spec());
        let s0 = task.initial;
        let mut rows = RowSet::new(pred.nu());
        let mut eq = RowSet::new(pred.nu());
        let mut buf = Vec::new();
        for k in 1..=h.n {
            buf.clear();
            cons.rows_at(h.t(k), &mut buf);
            for row in &buf {
                rows.push_constraint(pred, k, row, &s0);
            }
        }
        let mut omega_final = None;
        if self.config.passive_safety {
            let tn = h.t(h.n);
            let term = Constraints::new(&self.robot, f, terminal_spec());
            buf.clear();
            term.rows_at(tn, &mut buf);
            for row in &buf {
                rows.push_constraint(pred, h.n, row, &s0);
            }
            let wf = (self.robot.gravity_mps2 / task.heights[2]).sqrt();
            omega_final = Some(wf);
            for a in 0..3 {
                let mut g = [0.0; 9];
                g[3 + a] = wf;
                g[6 + a] = 1.0;
                eq.push_state_row(
                    pred,
                    h.n,
                    &g,
                    0.0,
                    &s0,
                    format!(
                        "tail/{}: ddc + omega_f dc = 0 at t={tn:.3}",
                        ["x", "y", "z"][a]
                    ),
                );
            }
            let zb = self.robot.height_m;
            let mut g = [0.0; 9];
            g[2] = 1.0;
            g[5] = 1.0 / wf;
            rows.push_state_row(
                pred,
                h.n,
                &g,
                zb.min + f.next.z,
                &s0,
                "capture point height/lower",
            );
            let neg = g.map(|v| -v);
            rows.push_state_row(
                pred,
                h.n,
                &neg,
                -(zb.max + f.next.z),
                &s0,
                "capture point height/upper",
            );
        }
        let lin = self.cost.linear_term(pred, &phases, &task);
        let qp = solve_qp(self.cost.qp(), &lin, &rows, &eq, &[], &self.config.qp)
            .map_err(|error| BaselineError::Qp { method, error })?;
        let trajectory = PiecewiseJerk::new(s0, h.dt, pred.jerks(&qp.u));
        Ok(LmpcSolution {
            trajectory,
            qp,
            linear: lin,
            rows,
            equalities: eq,
            omega_final,
        })
    }
}

/// `zeta = 1/omega^2` bounds from the robot's omega bounds (eq. 10, Table I).
pub fn zeta_bounds(robot: &Robot) -> Interval {
    let w = robot.omega_per_s;
    Interval::new(1.0 / (w.max * w.max), 1.0 / (w.min * w.min))
}

impl Generator for Lmpc {
    fn name(&self) -> &str {
        Lmpc::method(self).key()
    }

    fn plan(&self, request: &PlanRequest) -> Result<Generated, GeneratorError> {
        let s = self.solve(request).map_err(|e| e.into_generator())?;
        let stats = SolveStats {
            variables: self.pred.nu(),
            candidate_rows: s.rows.len(),
            rows_in_qp: s.qp.rows_in_qp,
            equalities: s.equalities.len(),
            active: s.qp.active.len(),
            qp_solves: 1,
            qp_iterations: s.qp.iterations,
            ..SolveStats::default()
        };
        Ok(Generated {
            stats,
            ..Generated::new(Arc::new(s.trajectory), request.footholds)
        })
    }
}

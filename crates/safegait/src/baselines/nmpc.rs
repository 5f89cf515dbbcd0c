//! Nonlinear MPC with the CoP of the variable-height pendulum, solved by SQP: Ding, Zhou,
//! Xin, Xiao & Tsagarakis 2019, "Nonlinear model predictive control for robust bipedal
//! locomotion: exploring angular momentum and CoM height changes" (paper ref. \[44\]),
//! improved as in Section VII-C of the LC-KMP paper with the terminal conditions (36), (41)
//! and (44).
//!
//! # Formulation
//! Same triple integrator, horizon and objective as the linear MPCs ([`super::mpc`]). The
//! CoP is the exact one of the variable-height pendulum (Ding et al.'s nonlinear inverted
//! pendulum without the flywheel; eq. 7 with omega of eq. 8):
//! `p = c_xy - (c_z - z_s) ddc_xy / (g + ddc_z)`, `z_s` the support height. For an edge
//! `n . p <= h` of the support polygon and `g + ddc_z > 0`, multiplying by `g + ddc_z`
//! gives the quadratic constraint (Ding et al.: the NMPC becomes a quadratically
//! constrained QP)
//!
//! ```text
//! G(eta) = [(h - n . c_xy)(g + ddc_z) + (c_z - z_s)(n . ddc_xy)] / g  >=  0
//! ```
//!
//! imposed at every sampling time `t_k`, `k = 1..n`, with the unilateral contact
//! `g + ddc_z >= 0` and the height limits (23). Step adjustment and the flywheel (upper-body
//! rotation) of \[44\] are not used: the footholds are fixed by the task, as for every method,
//! and the VHIP model has no angular momentum. The paper's improvement adds the terminal
//! state of the desired points at `2T`: CoM over `d^{i+1}` (36), at rest (41), at height
//! `d_z^{i+1} + z_c` with zero vertical velocity and acceleration (44) — nine equalities.
//!
//! # SQP
//! Each iteration linearises `G` at the current iterate, `G(eta) ~ G(eta_bar) +
//! grad G(eta_bar) (eta - eta_bar)`, and solves the QP with the (fixed, factorised once)
//! objective Hessian and these rows with the project's Goldfarb-Idnani solver, warm-started
//! from the previous active set. The step is globalised by backtracking on the l1 merit
//! function `J(u) + mu sum_i max(0, -G_i(u))` (`mu` above the largest multiplier).
//! Iteration stops when the step is below `step_tol` and every nonlinear constraint holds
//! within `constraint_tol`. [`Nmpc::kkt`] reports the KKT residuals of the last QP and of
//! the nonlinear problem at the solution.

use std::sync::Arc;

use super::mpc::{
    Horizon, MpcWeights, Prediction, QpSettings, QpSolution, RowSet, TrackingCost, qp_kkt, solve_qp,
};
use super::trajectory::PiecewiseJerk;
use super::{BaselineError, Method, Prepared};
use crate::constraints::{ConstraintSpec, Constraints, OneStepTiming, PhaseTimes};
use crate::model::robot::Robot;
use crate::model::state::Eta;
use crate::plan::PlanRequest;
use crate::plan::{Generated, Generator, GeneratorError, SolveStats};
use crate::qp::{KktResiduals, kkt_residuals};

/// Settings of the NMPC.
#[derive(Debug, Clone)]
pub struct NmpcConfig {
    /// Horizon; default [`Horizon::paper`].
    pub horizon: Option<Horizon>,
    /// Objective weights (the same as the linear MPCs).
    pub weights: MpcWeights,
    /// SQP iteration limit.
    pub max_iterations: usize,
    /// Converged when the jerk step (infinity norm, m/s^3) is below this ...
    pub step_tol: f64,
    /// ... and every nonlinear constraint holds within this (m).
    pub constraint_tol: f64,
    /// QP tolerances.
    pub qp: QpSettings,
}

impl Default for NmpcConfig {
    fn default() -> Self {
        NmpcConfig {
            horizon: None,
            weights: MpcWeights::default(),
            max_iterations: 50,
            step_tol: 1e-6,
            constraint_tol: 1e-9,
            qp: QpSettings::default(),
        }
    }
}

/// Height limits (23) for every foot in contact: the linear constraints of the NMPC.
pub fn linear_spec() -> ConstraintSpec {
    ConstraintSpec {
        one_step_timing: OneStepTiming::StepDuration,
        capture_steps: 1,
        dcm: false,
        cop: false,
        vertical: true,
        omega: false,
        friction: false,
    }
}

/// The NMPC generator.
#[derive(Debug, Clone)]
pub struct Nmpc {
    robot: Robot,
    config: NmpcConfig,
    pred: Prediction,
    cost: Arc<TrackingCost>,
}

/// One nonlinear CoP constraint `G(eta(t_k)) >= 0` and its gradient in `eta`.
#[derive(Debug, Clone, Copy)]
pub struct CopConstraint {
    /// Sample index.
    pub k: usize,
    /// Edge of the support polygon.
    pub edge: usize,
    /// `G` (m).
    pub value: f64,
    /// `dG / d eta`.
    pub grad: [f64; 9],
}

/// Everything one NMPC solve produced.
#[derive(Debug, Clone)]
pub struct NmpcSolution {
    /// The trajectory.
    pub trajectory: PiecewiseJerk,
    /// Final jerks.
    pub u: Vec<f64>,
    /// SQP iterations.
    pub iterations: usize,
    /// Last step (infinity norm, m/s^3).
    pub step: f64,
    /// Largest violation of a nonlinear constraint at the solution (m).
    pub violation: f64,
    /// Linear term of the objective.
    pub linear: Vec<f64>,
    /// The last QP's rows (linearised at the previous iterate).
    pub last_rows: RowSet,
    /// Equalities (terminal conditions).
    pub equalities: RowSet,
    /// The last QP's solution.
    pub last_qp: QpSolution,
    /// Number of nonlinear CoP rows (they come first in `last_rows`).
    pub nonlinear_rows: usize,
    /// Goldfarb-Idnani iterations over all QPs.
    pub qp_iterations: usize,
}

impl Nmpc {
    /// Precompute the prediction and factorise the Hessian.
    pub fn new(robot: &Robot, config: NmpcConfig) -> Result<Self, BaselineError> {
        let horizon = config.horizon.unwrap_or_else(|| Horizon::paper(robot));
        horizon.check(robot)?;
        config.weights.check()?;
        let pred = Prediction::new(horizon);
        let cost = TrackingCost::new(&pred, super::lmpc::zeta_bounds(robot), config.weights)
            .map_err(|error| BaselineError::Qp {
                method: Method::NmpcSqp,
                error,
            })?;
        Ok(Nmpc {
            robot: robot.clone(),
            config,
            pred,
            cost: Arc::new(cost),
        })
    }

    /// Default settings.
    pub fn standard(robot: &Robot) -> Result<Self, BaselineError> {
        Self::new(robot, NmpcConfig::default())
    }

    /// The horizon.
    pub fn horizon(&self) -> Horizon {
        self.pred.horizon()
    }

    /// The nonlinear CoP constraints of states at the sampling times (`states[k]`,
    /// `k = 0..=n`; constraints for `k >= 1`).
    pub fn cop_constraints(&self, cons: &Constraints, states: &[Eta]) -> Vec<CopConstraint> {
        let g = self.robot.gravity_mps2;
        let h = self.pred.horizon();
        let mut out = Vec::new();
        for (k, e) in states.iter().enumerate().skip(1).take(h.n) {
            let t = h.t(k);
            let zs = cons.support_height(t);
            let poly = cons.support_polygon(t);
            for (edge, (n, off)) in poly.normals.iter().zip(&poly.offsets).enumerate() {
                let (ncx, nacc) = (n.x * e[0] + n.y * e[1], n.x * e[6] + n.y * e[7]);
                let w = g + e[8];
                let height = e[2] - zs;
                let value = ((off - ncx) * w + height * nacc) / g;
                let mut grad = [0.0; 9];
                grad[0] = -n.x * w / g;
                grad[1] = -n.y * w / g;
                grad[2] = nacc / g;
                grad[6] = height * n.x / g;
                grad[7] = height * n.y / g;
                grad[8] = (off - ncx) / g;
                out.push(CopConstraint {
                    k,
                    edge,
                    value,
                    grad,
                });
            }
        }
        out
    }

    /// Rows of the QP linearised at `states`: the nonlinear CoP rows first, then the linear
    /// ones (height limits, unilateral contact).
    fn rows(
        &self,
        cons: &Constraints,
        lin_cons: &Constraints,
        s0: &Eta,
        states: &[Eta],
    ) -> (RowSet, usize) {
        let pred = &self.pred;
        let h = pred.horizon();
        let mut rows = RowSet::new(pred.nu());
        let cop = self.cop_constraints(cons, states);
        for c in &cop {
            let e = &states[c.k];
            let ge: f64 = (0..9).map(|i| c.grad[i] * e[i]).sum();
            rows.push_state_row(
                pred,
                c.k,
                &c.grad,
                ge - c.value,
                s0,
                format!("cop(nonlinear)/edge{} at t={:.3}", c.edge, h.t(c.k)),
            );
        }
        let n_nl = rows.len();
        let mut buf = Vec::new();
        for k in 1..=h.n {
            buf.clear();
            lin_cons.rows_at(h.t(k), &mut buf);
            for row in &buf {
                rows.push_constraint(pred, k, row, s0);
            }
            let mut g = [0.0; 9];
            g[8] = 1.0;
            rows.push_state_row(
                pred,
                k,
                &g,
                -self.robot.gravity_mps2,
                s0,
                format!("unilateral contact g + ddc_z >= 0 at t={:.3}", h.t(k)),
            );
        }
        (rows, n_nl)
    }

    /// Violation of the nonlinear problem's inequalities at `u`: `(sum, max)` over the
    /// nonlinear CoP constraints and the linear rows.
    fn violation(
        &self,
        cons: &Constraints,
        lin_cons: &Constraints,
        s0: &Eta,
        u: &[f64],
    ) -> (f64, f64) {
        let states = self.pred.states(s0, u);
        let mut sum = 0.0;
        let mut max: f64 = 0.0;
        for c in self.cop_constraints(cons, &states) {
            let v = (-c.value).max(0.0);
            sum += v;
            max = max.max(v);
        }
        let h = self.pred.horizon();
        let mut buf = Vec::new();
        for (k, e) in states.iter().enumerate().skip(1) {
            buf.clear();
            lin_cons.rows_at(h.t(k), &mut buf);
            for row in &buf {
                let v = row.violation(e);
                sum += v;
                max = max.max(v);
            }
            let v = (-(self.robot.gravity_mps2 + e[8])).max(0.0);
            sum += v;
            max = max.max(v);
        }
        (sum, max)
    }

    /// Solve for a request by SQP.
    pub fn solve(&self, request: &PlanRequest) -> Result<NmpcSolution, BaselineError> {
        let method = Method::NmpcSqp;
        BaselineError::require_aligned(method, request)?;
        let task = Prepared::from_request(&self.robot, request)?;
        let f = &task.footholds;
        let pred = &self.pred;
        let h = pred.horizon();
        let phases = PhaseTimes::of(&self.robot);
        let cons = Constraints::new(&self.robot, f, ConstraintSpec::paper());
        let lin_cons = Constraints::new(&self.robot, f, linear_spec());
        let s0 = task.initial;
        let lin = self.cost.linear_term(pred, &phases, &task);

        // Terminal conditions (36), (41), (44) at t = 2T.
        let mut eq = RowSet::new(pred.nu());
        let target = [f.next.x, f.next.y, f.next.z + task.heights[2]];
        let names = ["x", "y", "z"];
        for comp in 0..9 {
            let mut g = [0.0; 9];
            g[comp] = 1.0;
            let value = if comp < 3 { target[comp] } else { 0.0 };
            let eqn = match comp {
                0 | 1 => "(36)",
                2 => "(44)",
                3..=5 => "(41)/(44) velocity",
                _ => "(41)/(44) acceleration",
            };
            eq.push_state_row(
                pred,
                h.n,
                &g,
                value,
                &s0,
                format!("terminal {eqn} {}", names[comp % 3]),
            );
        }

        let mut u = vec![0.0; pred.nu()];
        let mut warm: Vec<usize> = Vec::new();
        let mut mu: f64 = 1.0;
        let mut qp_iterations = 0;
        let mut step = f64::INFINITY;
        for it in 1..=self.config.max_iterations {
            let states = pred.states(&s0, &u);
            let (rows, n_nl) = self.rows(&cons, &lin_cons, &s0, &states);
            let sol = solve_qp(self.cost.qp(), &lin, &rows, &eq, &warm, &self.config.qp)
                .map_err(|error| BaselineError::Qp { method, error })?;
            qp_iterations += sol.iterations;
            let d: Vec<f64> = sol.u.iter().zip(&u).map(|(a, b)| a - b).collect();
            // Backtracking on the l1 merit function.
            let ymax = sol.y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            mu = mu.max(2.0 * ymax);
            let merit = |x: &[f64]| {
                self.cost.objective(&lin, x) + mu * self.violation(&cons, &lin_cons, &s0, x).0
            };
            let phi0 = merit(&u);
            let viol0 = self.violation(&cons, &lin_cons, &s0, &u).0;
            let grad: Vec<f64> = {
                let hu = self.cost.qp().hessian() * nalgebra::DVector::from_column_slice(&u);
                hu.iter().zip(&lin).map(|(a, b)| a + b).collect()
            };
            let dphi: f64 = grad.iter().zip(&d).map(|(a, b)| a * b).sum::<f64>() - mu * viol0;
            let mut alpha = 1.0;
            let mut trial: Vec<f64>;
            loop {
                trial = u.iter().zip(&d).map(|(a, b)| a + alpha * b).collect();
                if merit(&trial) <= phi0 + 1e-4 * alpha * dphi.min(0.0) || alpha < 1e-3 {
                    break;
                }
                alpha *= 0.5;
            }
            step = alpha * d.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            u = trial;
            warm = sol.active.clone();
            let (_, vmax) = self.violation(&cons, &lin_cons, &s0, &u);
            if step <= self.config.step_tol && vmax <= self.config.constraint_tol {
                let (last_rows, nonlinear_rows, last_qp) = (rows, n_nl, sol);
                return Ok(NmpcSolution {
                    trajectory: PiecewiseJerk::new(s0, h.dt, pred.jerks(&u)),
                    u,
                    iterations: it,
                    step,
                    violation: vmax,
                    linear: lin,
                    last_rows,
                    equalities: eq,
                    last_qp,
                    nonlinear_rows,
                    qp_iterations,
                });
            }
        }
        let (_, vmax) = self.violation(&cons, &lin_cons, &s0, &u);
        Err(BaselineError::NotConverged {
            method,
            iterations: self.config.max_iterations,
            step,
            violation: vmax,
        })
    }

    /// KKT residuals `(last QP, nonlinear problem)`, by plain arithmetic
    /// ([`kkt_residuals`]). The nonlinear problem's residuals use the constraint values and
    /// gradients at the solution with the last QP's multipliers: stationarity
    /// `H u + f - J(u)^T y - E^T y_eq`, primal feasibility of `G(u) >= 0` and the linear
    /// rows, complementarity `y_i G_i(u)`.
    pub fn kkt(
        &self,
        request: &PlanRequest,
        sol: &NmpcSolution,
    ) -> Result<(KktResiduals, KktResiduals), BaselineError> {
        let task = Prepared::from_request(&self.robot, request)?;
        let f = &task.footholds;
        let cons = Constraints::new(&self.robot, f, ConstraintSpec::paper());
        let lin_cons = Constraints::new(&self.robot, f, linear_spec());
        let qp = qp_kkt(
            self.cost.qp(),
            &sol.linear,
            &sol.last_rows,
            &sol.equalities,
            &sol.last_qp,
        );
        let states = self.pred.states(&task.initial, &sol.u);
        let (rows, _) = self.rows(&cons, &lin_cons, &task.initial, &states);
        let (a, b) = rows.dense();
        let (e, d) = sol.equalities.dense();
        let nlp = kkt_residuals(
            self.cost.qp().hessian(),
            &sol.linear,
            &a,
            &b,
            Some((&e, &d)),
            &sol.u,
            &sol.last_qp.y,
            &sol.last_qp.y_eq,
        );
        Ok((qp, nlp))
    }
}

impl Generator for Nmpc {
    fn name(&self) -> &str {
        Method::NmpcSqp.key()
    }

    fn plan(&self, request: &PlanRequest) -> Result<Generated, GeneratorError> {
        let s = self.solve(request).map_err(|e| e.into_generator())?;
        let stats = SolveStats {
            variables: self.pred.nu(),
            candidate_rows: s.last_rows.len(),
            rows_in_qp: s.last_qp.rows_in_qp,
            equalities: s.equalities.len(),
            active: s.last_qp.active.len(),
            qp_solves: s.iterations,
            qp_iterations: s.qp_iterations,
            sqp_iterations: Some(s.iterations),
            ..SolveStats::default()
        };
        Ok(Generated {
            stats,
            ..Generated::new(Arc::new(s.trajectory), request.footholds)
        })
    }
}

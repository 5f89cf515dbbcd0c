//! Machinery shared by the MPC baselines ([`super::lmpc`], [`super::nmpc`]).
//!
//! **Model** (Brasseur et al. 2015, "A robust linear MPC approach to online generation of
//! 3D biped walking motion", Section III; the same model in Pajon & Wieber 2019 and, with
//! its nonlinear CoP, Ding et al. 2019): the CoM is a triple integrator per axis,
//! `s = [c, dc, ddc]`, driven by a piecewise-constant jerk over a uniform grid of `n`
//! intervals of `dt`:
//!
//! ```text
//! s_{k+1} = A s_k + B j_k,   A = [1 dt dt^2/2; 0 1 dt; 0 0 1],   B = [dt^3/6; dt^2/2; dt]
//! ```
//!
//! Condensed over the horizon, `s_k = A^k s_0 + sum_{i<k} A^{k-1-i} B j_i`, so every linear
//! function of `eta(t_k)` is affine in the decision vector `u = [j^x_0..j^x_{n-1},
//! j^y_0.., j^z_0..]` (`3n` jerks) and every row `g^T eta(t_k) >= c` of
//! [`crate::constraints`] becomes a row over `u`.
//!
//! **Objective** (the terms of the walking MPCs of Herdt et al. 2010 that Brasseur et al.
//! extend to 3-D, as the INRIA implementation of \[43\] composes them in humoto's `wpg05`
//! module, `setupHierarchy_v1`: CoM velocity tracking, CoP centring, CoM height tracking and
//! jerk minimisation):
//!
//! ```text
//! 1/2 sum_{k=1..n} [ w_v |dc_xy(t_k) - v_ref|^2
//!                  + w_p sum_{zeta in {zeta_lo, zeta_hi}} |c_xy - zeta ddc_xy - p_ref(t_k)|^2
//!                  + w_z (c_z(t_k) - z_ref(t_k))^2 ]
//! + 1/2 w_j sum_{k=0..n-1} |j_k|^2
//! ```
//!
//! The CoP-centring term penalises the CoP for both bounds of `zeta = 1/omega^2` (humoto's
//! `TaskCoPPosRef` selects both extreme CoPs), so the Hessian is fixed; it is factorised
//! once per generator and every plan only changes the linear term and the rows.

use nalgebra::DMatrix;
use serde::Serialize;

use super::Prepared;
use crate::constraints::weighted;
use crate::constraints::{PhaseTimes, Row};
use crate::model::InputError;
use crate::model::robot::{Interval, Robot};
use crate::model::state::Eta;
use crate::qp::{ActiveSetSolver, DenseQp, GiSettings, KktResiduals, QpError, kkt_residuals};

/// The prediction horizon: `n` intervals of `dt` covering the two steps `[0, 2T]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Horizon {
    /// Sampling interval (s).
    pub dt: f64,
    /// Number of intervals.
    pub n: usize,
}

impl Horizon {
    /// The paper's setting (Section VII-C): horizon `2T` (1.4 s for Walker2) and interval
    /// 0.025 s; `dt` is adjusted so that `n dt = 2T` exactly.
    pub fn paper(robot: &Robot) -> Self {
        Self::covering(2.0 * robot.step_time_s, 0.025)
    }

    /// `n = round(duration / dt)` intervals (at least one) spanning `duration` exactly.
    pub fn covering(duration: f64, dt: f64) -> Self {
        let n = ((duration / dt).round() as usize).max(1);
        Horizon {
            dt: duration / n as f64,
            n,
        }
    }

    /// Check the horizon against the robot's plan duration.
    pub fn check(&self, robot: &Robot) -> Result<(), InputError> {
        let total = self.dt * self.n as f64;
        let want = 2.0 * robot.step_time_s;
        if !(self.dt.is_finite() && self.dt > 0.0) || self.n == 0 {
            return Err(InputError::field(
                "horizon",
                format!(
                    "need n >= 1 intervals of positive dt, got n = {} dt = {}",
                    self.n, self.dt
                ),
            ));
        }
        if (total - want).abs() > 1e-9 {
            return Err(InputError::field(
                "horizon",
                format!("the horizon n dt = {total} s must cover the two steps 2T = {want} s"),
            ));
        }
        Ok(())
    }

    /// Sampling time `t_k = k dt`.
    pub fn t(&self, k: usize) -> f64 {
        k as f64 * self.dt
    }
}

/// Weights of the MPC objective (see the module docs), per sample.
///
/// The authors' weights belong to their robots (HRP-2/HRP-4, COMAN) and sampling times
/// (0.1 s) and are not given in a form that transfers. **Our choice** is Bryson's rule:
/// each weight is `1 / scale^2` with the scale a typical size of that term on this task —
/// velocity 0.1 m/s (half the walking speed of Task 1), CoP 0.05 m (about half the sole's
/// half-width), height 0.01 m (the step heights are 0.07 m) and jerk 10 m/s^3 (the jerk of
/// the LIP gait `omega_0^2 dc` at 0.6 m/s lateral-plus-forward speed). The weights are not
/// tuned on the results; `tests/baselines.rs` has a sensitivity study (`--ignored`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MpcWeights {
    /// CoM horizontal velocity tracking `w_v` ((m/s)^-2).
    pub velocity: f64,
    /// CoP centring `w_p` (m^-2), applied to the CoP of both zeta bounds.
    pub cop: f64,
    /// CoM height tracking `w_z` (m^-2).
    pub height: f64,
    /// Jerk `w_j` ((m/s^3)^-2).
    pub jerk: f64,
}

impl Default for MpcWeights {
    fn default() -> Self {
        MpcWeights {
            velocity: 1.0 / (0.1 * 0.1),
            cop: 1.0 / (0.05 * 0.05),
            height: 1.0 / (0.01 * 0.01),
            jerk: 1.0 / (10.0 * 10.0),
        }
    }
}

impl MpcWeights {
    /// Every weight finite and positive (the jerk weight makes the Hessian definite).
    pub fn check(&self) -> Result<(), InputError> {
        for (name, v) in [
            ("velocity", self.velocity),
            ("cop", self.cop),
            ("height", self.height),
            ("jerk", self.jerk),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(InputError::field(
                    format!("weights.{name}"),
                    format!("must be a finite non-negative number, got {v}"),
                ));
            }
        }
        if self.jerk <= 0.0 {
            return Err(InputError::field(
                "weights.jerk",
                "must be positive (it makes the QP strictly convex)",
            ));
        }
        Ok(())
    }
}

/// The condensed triple integrator over a horizon.
#[derive(Debug, Clone)]
pub struct Prediction {
    horizon: Horizon,
    /// `A^k`, `k = 0..=n`.
    powers: Vec<[[f64; 3]; 3]>,
    /// `A^m B`, `m = 0..n-1`.
    impulses: Vec<[f64; 3]>,
}

impl Prediction {
    /// Precompute `A^k` and `A^m B`.
    pub fn new(horizon: Horizon) -> Self {
        let h = horizon.dt;
        let a = [[1.0, h, h * h / 2.0], [0.0, 1.0, h], [0.0, 0.0, 1.0]];
        let b = [h * h * h / 6.0, h * h / 2.0, h];
        let mul = |p: &[[f64; 3]; 3], q: &[[f64; 3]; 3]| {
            let mut r = [[0.0; 3]; 3];
            for i in 0..3 {
                for j in 0..3 {
                    r[i][j] = (0..3).map(|l| p[i][l] * q[l][j]).sum();
                }
            }
            r
        };
        let mut powers = vec![[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]];
        for k in 0..horizon.n {
            let next = mul(&powers[k], &a);
            powers.push(next);
        }
        let impulses = (0..horizon.n)
            .map(|m| {
                let p = &powers[m];
                [0, 1, 2].map(|i| (0..3).map(|l| p[i][l] * b[l]).sum())
            })
            .collect();
        Prediction {
            horizon,
            powers,
            impulses,
        }
    }

    /// The horizon.
    pub fn horizon(&self) -> Horizon {
        self.horizon
    }

    /// Number of decision variables, `3n`.
    pub fn nu(&self) -> usize {
        3 * self.horizon.n
    }

    /// The jerks `[x, y, z]` of interval `i` in `u`.
    pub fn jerk(&self, u: &[f64], i: usize) -> [f64; 3] {
        let n = self.horizon.n;
        [u[i], u[n + i], u[2 * n + i]]
    }

    /// All jerks of `u`.
    pub fn jerks(&self, u: &[f64]) -> Vec<[f64; 3]> {
        (0..self.horizon.n).map(|i| self.jerk(u, i)).collect()
    }

    /// States at every sampling time `k = 0..=n` for initial state `s0` and jerks `u`.
    pub fn states(&self, s0: &Eta, u: &[f64]) -> Vec<Eta> {
        let tr = super::trajectory::PiecewiseJerk::new(*s0, self.horizon.dt, self.jerks(u));
        tr.knots().to_vec()
    }

    /// The row `g^T eta(t_k)` as `coef . u + offset`: writes `coef` (length `3n`) and
    /// returns `offset` (the free response from `s0`).
    pub fn linear_row(&self, k: usize, g: &[f64; 9], s0: &Eta, coef: &mut [f64]) -> f64 {
        let n = self.horizon.n;
        coef.iter_mut().for_each(|v| *v = 0.0);
        let mut offset = 0.0;
        for a in 0..3 {
            let ga = [g[a], g[3 + a], g[6 + a]];
            if ga.iter().all(|v| *v == 0.0) {
                continue;
            }
            let p = &self.powers[k];
            let sa = [s0[a], s0[3 + a], s0[6 + a]];
            for o in 0..3 {
                let free: f64 = (0..3).map(|l| p[o][l] * sa[l]).sum();
                offset += ga[o] * free;
            }
            for i in 0..k {
                let imp = &self.impulses[k - 1 - i];
                coef[a * n + i] = ga[0] * imp[0] + ga[1] * imp[1] + ga[2] * imp[2];
            }
        }
        offset
    }
}

/// A set of linear rows over `u`: `a_i . u >= b_i` (or `= b_i` for equalities), stored
/// row-major, each with a name for diagnostics.
#[derive(Debug, Clone, Default)]
pub struct RowSet {
    nu: usize,
    a: Vec<f64>,
    b: Vec<f64>,
    names: Vec<String>,
    scratch: Vec<f64>,
}

impl RowSet {
    /// An empty set over `nu` variables.
    pub fn new(nu: usize) -> Self {
        RowSet {
            nu,
            ..RowSet::default()
        }
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.b.len()
    }

    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.b.is_empty()
    }

    /// Row `i` as `(a_i, b_i)`.
    pub fn row(&self, i: usize) -> (&[f64], f64) {
        (&self.a[i * self.nu..(i + 1) * self.nu], self.b[i])
    }

    /// Name of row `i`.
    pub fn name(&self, i: usize) -> &str {
        &self.names[i]
    }

    /// Append `a . u >= b`.
    pub fn push(&mut self, a: &[f64], b: f64, name: impl Into<String>) {
        self.a.extend_from_slice(a);
        self.b.push(b);
        self.names.push(name.into());
    }

    /// Append the state row `g^T eta(t_k) >= c` through the prediction.
    pub fn push_state_row(
        &mut self,
        pred: &Prediction,
        k: usize,
        g: &[f64; 9],
        c: f64,
        s0: &Eta,
        name: impl Into<String>,
    ) {
        let mut scratch = std::mem::take(&mut self.scratch);
        scratch.resize(self.nu, 0.0);
        let off = pred.linear_row(k, g, s0, &mut scratch);
        self.push(&scratch, c - off, name);
        self.scratch = scratch;
    }

    /// Append a [`Row`] of [`crate::constraints`] imposed at sample `k`.
    pub fn push_constraint(&mut self, pred: &Prediction, k: usize, row: &Row, s0: &Eta) {
        self.push_state_row(pred, k, &row.g, row.c, s0, row.label.to_string());
    }

    /// `a_i . u - b_i`.
    pub fn slack(&self, i: usize, u: &[f64]) -> f64 {
        let (a, b) = self.row(i);
        a.iter().zip(u).map(|(x, y)| x * y).sum::<f64>() - b
    }

    /// The rows as a dense matrix and right-hand side (for KKT checks).
    pub fn dense(&self) -> (DMatrix<f64>, Vec<f64>) {
        (
            DMatrix::from_row_slice(self.len(), self.nu, &self.a),
            self.b.clone(),
        )
    }
}

/// How rows enter the QP. Both give the same optimum of the convex QP; `Lazy` is the
/// strategy of the LC-KMP planner (solve, add the violated rows, re-solve from the current
/// active set), so the time ratios do not reward one method for a solver trick the other
/// does not get.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RowStrategy {
    /// Every row is in the QP from the start.
    All,
    /// Rows are added when violated.
    Lazy,
}

/// The solution of one QP with its multipliers (for KKT checks).
#[derive(Debug, Clone)]
pub struct QpSolution {
    /// Primal solution.
    pub u: Vec<f64>,
    /// Multiplier of every candidate inequality (0 for rows never added).
    pub y: Vec<f64>,
    /// Multiplier of every equality.
    pub y_eq: Vec<f64>,
    /// Candidate rows active at the solution.
    pub active: Vec<usize>,
    /// Candidate rows that entered the QP.
    pub rows_in_qp: usize,
    /// Goldfarb-Idnani iterations.
    pub iterations: usize,
}

/// Tolerances of the QP layer of the baselines (the LC-KMP planner's values).
#[derive(Debug, Clone)]
pub struct QpSettings {
    /// A candidate row counts as violated above this (row units).
    pub row_tol: f64,
    /// Solver settings.
    pub gi: GiSettings,
    /// Row strategy.
    pub strategy: RowStrategy,
}

impl Default for QpSettings {
    fn default() -> Self {
        QpSettings {
            row_tol: 1e-9,
            gi: GiSettings {
                feasibility_tol: 1e-11,
                ..GiSettings::default()
            },
            strategy: RowStrategy::Lazy,
        }
    }
}

/// Solve `min 1/2 u^T H u + f^T u  s.t.  ineq, eq` with the project's Goldfarb-Idnani solver.
/// `warm` lists candidate rows to activate first (e.g. the previous SQP iterate's active set).
pub fn solve_qp(
    qp: &DenseQp,
    f: &[f64],
    ineq: &RowSet,
    eq: &RowSet,
    warm: &[usize],
    settings: &QpSettings,
) -> Result<QpSolution, QpError> {
    let mut solver = ActiveSetSolver::new(qp, f, settings.gi.clone());
    let mut eq_idx = Vec::with_capacity(eq.len());
    for i in 0..eq.len() {
        let (a, b) = eq.row(i);
        eq_idx.push(solver.add_equality(a, b));
    }
    // Solver row index -> candidate index (`None` for equalities).
    let mut map: Vec<Option<usize>> = vec![None; eq.len()];
    let mut added = vec![false; ineq.len()];
    let add = |i: usize,
               solver: &mut ActiveSetSolver<&DenseQp>,
               map: &mut Vec<Option<usize>>,
               added: &mut Vec<bool>| {
        let (a, b) = ineq.row(i);
        solver.add_row(a, b);
        map.push(Some(i));
        added[i] = true;
    };
    match settings.strategy {
        RowStrategy::All => {
            for i in 0..ineq.len() {
                add(i, &mut solver, &mut map, &mut added);
            }
        }
        RowStrategy::Lazy => {
            let mut warm_rows = Vec::new();
            for &i in warm.iter().filter(|&&i| i < ineq.len()) {
                if !added[i] {
                    warm_rows.push(map.len());
                    add(i, &mut solver, &mut map, &mut added);
                }
            }
            if !warm_rows.is_empty() {
                solver.warm_start(&warm_rows)?;
            }
        }
    }
    loop {
        solver.solve()?;
        if settings.strategy == RowStrategy::All {
            break;
        }
        let x = solver.x().to_vec();
        let violated: Vec<usize> = (0..ineq.len())
            .filter(|&i| !added[i] && ineq.slack(i, &x) < -settings.row_tol)
            .collect();
        if violated.is_empty() {
            break;
        }
        for i in violated {
            add(i, &mut solver, &mut map, &mut added);
        }
    }
    let mut y = vec![0.0; ineq.len()];
    let mut y_eq = vec![0.0; eq.len()];
    for (si, cand) in map.iter().enumerate() {
        match cand {
            Some(i) => y[*i] = solver.multiplier(si),
            None => y_eq[si] = solver.multiplier(si),
        }
    }
    let active = solver
        .active_rows()
        .iter()
        .filter_map(|&si| map.get(si).copied().flatten())
        .collect();
    Ok(QpSolution {
        u: solver.x().to_vec(),
        y,
        y_eq,
        active,
        rows_in_qp: added.iter().filter(|a| **a).count(),
        iterations: solver.iterations(),
    })
}

/// KKT residuals of `sol` for the QP `(qp, f, ineq, eq)`, by plain arithmetic
/// ([`kkt_residuals`]).
pub fn qp_kkt(
    qp: &DenseQp,
    f: &[f64],
    ineq: &RowSet,
    eq: &RowSet,
    sol: &QpSolution,
) -> KktResiduals {
    let (a, b) = ineq.dense();
    let (e, d) = eq.dense();
    kkt_residuals(
        qp.hessian(),
        f,
        &a,
        &b,
        Some((&e, &d)),
        &sol.u,
        &sol.y,
        &sol.y_eq,
    )
}

/// The tracking objective of the MPC baselines over a fixed horizon (module docs).
#[derive(Debug, Clone)]
pub struct TrackingCost {
    weights: MpcWeights,
    zeta: Interval,
    /// Output rows over `u` (without offsets): per sample `k = 1..=n`, in the order
    /// `dc_x, dc_y, c_z, p_x(zeta_lo), p_y(zeta_lo), p_x(zeta_hi), p_y(zeta_hi)`.
    outputs: Vec<(usize, Output, [f64; 9], Vec<f64>)>,
    qp: DenseQp,
}

/// Which output a cost row is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Output {
    /// Horizontal velocity, axis 0/1.
    Velocity(usize),
    /// CoM height.
    Height,
    /// CoP for a zeta bound, axis 0/1.
    Cop(usize),
}

impl TrackingCost {
    /// Build and factorise the Hessian for `pred`, `zeta = 1/omega^2` bounds and weights.
    pub fn new(pred: &Prediction, zeta: Interval, weights: MpcWeights) -> Result<Self, QpError> {
        let n = pred.horizon().n;
        let nu = pred.nu();
        let s0 = Eta::zeros();
        let mut outputs = Vec::new();
        let mut coef = vec![0.0; nu];
        for k in 1..=n {
            let mut rows: Vec<(Output, [f64; 9], f64)> = Vec::new();
            for a in 0..2 {
                let mut g = [0.0; 9];
                g[3 + a] = 1.0;
                rows.push((Output::Velocity(a), g, weights.velocity));
            }
            let mut g = [0.0; 9];
            g[2] = 1.0;
            rows.push((Output::Height, g, weights.height));
            for z in [zeta.min, zeta.max] {
                for a in 0..2 {
                    let mut g = [0.0; 9];
                    g[a] = 1.0;
                    g[6 + a] = -z;
                    rows.push((Output::Cop(a), g, weights.cop));
                }
            }
            for (o, g, w) in rows {
                if w == 0.0 {
                    continue;
                }
                pred.linear_row(k, &g, &s0, &mut coef);
                outputs.push((k, o, g, coef.clone()));
            }
        }
        let mut h = DMatrix::identity(nu, nu) * weights.jerk;
        for (_, o, _, c) in &outputs {
            let w = match o {
                Output::Velocity(_) => weights.velocity,
                Output::Height => weights.height,
                Output::Cop(_) => weights.cop,
            };
            let nz: Vec<usize> = (0..nu).filter(|&i| c[i] != 0.0).collect();
            for &i in &nz {
                for &j in &nz {
                    h[(i, j)] += w * c[i] * c[j];
                }
            }
        }
        let h = (&h + h.transpose()) * 0.5;
        Ok(TrackingCost {
            weights,
            zeta,
            outputs,
            qp: DenseQp::new(&h)?,
        })
    }

    /// The factorised Hessian.
    pub fn qp(&self) -> &DenseQp {
        &self.qp
    }

    /// The weights.
    pub fn weights(&self) -> MpcWeights {
        self.weights
    }

    /// The zeta bounds of the CoP-centring term.
    pub fn zeta(&self) -> Interval {
        self.zeta
    }

    /// Linear term for a plan: initial state and references from the prepared request.
    pub fn linear_term(&self, pred: &Prediction, phases: &PhaseTimes, task: &Prepared) -> Vec<f64> {
        let refs = References::new(phases, task);
        let mut f = vec![0.0; pred.nu()];
        let mut scratch = vec![0.0; pred.nu()];
        for (k, o, g, c) in &self.outputs {
            let t = pred.horizon().t(*k);
            let (w, r) = match o {
                Output::Velocity(a) => (self.weights.velocity, refs.velocity[*a]),
                Output::Height => (self.weights.height, refs.height(t)),
                Output::Cop(a) => (self.weights.cop, refs.cop(t)[*a]),
            };
            let off = pred.linear_row(*k, g, &task.initial, &mut scratch);
            let res = off - r;
            for i in 0..f.len() {
                f[i] += w * c[i] * res;
            }
        }
        f
    }

    /// The objective `1/2 u^T H u + f^T u`.
    pub fn objective(&self, f: &[f64], u: &[f64]) -> f64 {
        self.qp.objective(f, u)
    }
}

/// References of the tracking objective for one plan.
#[derive(Debug, Clone, Copy)]
pub struct References {
    /// `v_ref`: the average horizontal velocity of the two steps, `(d^{i+1} - d^{i-1}) / 2T`
    /// (the walking speed the footholds ask for; Brasseur et al. track a commanded speed).
    pub velocity: [f64; 2],
    phases: PhaseTimes,
    foot_xy: [[f64; 3]; 2],
    foot_height: [f64; 3],
}

impl References {
    /// From the phase times and a prepared request.
    pub fn new(phases: &PhaseTimes, task: &Prepared) -> Self {
        let f = &task.footholds;
        let end = phases.end();
        let velocity = [
            (f.next.x - f.previous.x) / end,
            (f.next.y - f.previous.y) / end,
        ];
        References {
            velocity,
            phases: *phases,
            foot_xy: [
                [f.previous.x, f.current.x, f.next.x],
                [f.previous.y, f.current.y, f.next.y],
            ],
            foot_height: [
                f.previous.z + task.heights[0],
                f.current.z + task.heights[1],
                f.next.z + task.heights[2],
            ],
        }
    }

    /// CoP reference: the foothold of the support foot, moving linearly between the feet in
    /// double support (the CoP the paper's LIP heuristic assumes, Fig. 4).
    pub fn cop(&self, t: f64) -> [f64; 2] {
        let w = self.phases.support_weights(t);
        [weighted(w, self.foot_xy[0]), weighted(w, self.foot_xy[1])]
    }

    /// CoM height reference: nominal height above the support, interpolated in double
    /// support (humoto `TaskCoMHeight`: step height + reference height).
    pub fn height(&self, t: f64) -> f64 {
        weighted(self.phases.support_weights(t), self.foot_height)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn condensed_rows_agree_with_forward_integration() {
        let pred = Prediction::new(Horizon::covering(0.5, 0.05));
        let mut s0 = Eta::zeros();
        for i in 0..9 {
            s0[i] = 0.1 * (i as f64 + 1.0) * if i % 2 == 0 { 1.0 } else { -1.0 };
        }
        let u: Vec<f64> = (0..pred.nu()).map(|i| ((i * 7) % 5) as f64 - 2.0).collect();
        let states = pred.states(&s0, &u);
        let mut coef = vec![0.0; pred.nu()];
        for k in 0..=pred.horizon().n {
            for comp in 0..9 {
                let mut g = [0.0; 9];
                g[comp] = 1.0;
                let off = pred.linear_row(k, &g, &s0, &mut coef);
                let v: f64 = coef.iter().zip(&u).map(|(a, b)| a * b).sum::<f64>() + off;
                assert!((v - states[k][comp]).abs() < 1e-12, "k={k} comp={comp}");
            }
        }
    }

    #[test]
    fn lazy_and_all_rows_give_the_same_optimum() {
        let pred = Prediction::new(Horizon::covering(0.5, 0.05));
        let zeta = Interval::new(0.04, 0.08);
        let cost = TrackingCost::new(&pred, zeta, MpcWeights::default()).expect("cost");
        let nu = pred.nu();
        let f: Vec<f64> = (0..nu).map(|i| (i as f64 * 0.37).sin()).collect();
        let mut rows = RowSet::new(nu);
        let s0 = Eta::zeros();
        for k in 1..=pred.horizon().n {
            for a in 0..3 {
                let mut g = [0.0; 9];
                g[6 + a] = 1.0;
                rows.push_state_row(&pred, k, &g, -0.05, &s0, format!("acc{a}>=-0.05 @{k}"));
                g[6 + a] = -1.0;
                rows.push_state_row(&pred, k, &g, -0.05, &s0, format!("acc{a}<=0.05 @{k}"));
            }
        }
        let eq = RowSet::new(nu);
        let all = QpSettings {
            strategy: RowStrategy::All,
            ..QpSettings::default()
        };
        let a = solve_qp(cost.qp(), &f, &rows, &eq, &[], &all).expect("all");
        let b = solve_qp(cost.qp(), &f, &rows, &eq, &[], &QpSettings::default()).expect("lazy");
        for (x, y) in a.u.iter().zip(&b.u) {
            assert!((x - y).abs() < 1e-7);
        }
        assert!(b.rows_in_qp < rows.len());
        let kkt = qp_kkt(cost.qp(), &f, &rows, &eq, &b);
        assert!(kkt.max() < 1e-7, "{kkt:?}");
    }
}

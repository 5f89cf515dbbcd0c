//! Time-varying DCM with an LQR on the DCM error: Hopkins, Hong & Leonessa 2014, "Humanoid
//! locomotion on uneven terrain using the time-varying divergent component of motion"
//! (paper ref. \[30\]).
//!
//! # Formulation
//! Given a CoM height plan `z(t)` and a CMP (here: CoP) plan `r(t)`, the horizontal CoM of
//! the variable-height pendulum obeys `ddx = omega_0^2(t) (x - r)` with
//! `omega_0^2 = (g + ddz) / (z - z_s)` (eq. 8 of the LC-KMP paper, `z_s` the support height).
//! Hopkins et al. define the time-varying DCM `xi = x + dx / omega(t)` with `omega` solving
//! the Riccati equation
//!
//! ```text
//! d omega / dt = omega^2 - omega_0^2(t)
//! ```
//!
//! which makes the dynamics first order: `dx/dt = -omega (x - xi)` and
//! `d xi / dt = (omega - d omega/dt / omega)(xi - r) = (omega_0^2 / omega)(xi - r)`. The
//! Riccati equation is unstable forward, so it is integrated **backwards** from the end of
//! the plan, where the robot stands (`omega(2T) = omega_0(2T)`); the reference DCM is
//! integrated backwards from `xi_ref(2T) = r(2T)` (the final CMP: the robot comes to rest
//! over it). The DCM error `e = xi - xi_ref` with the CMP offset `u = r - r_ref` as input
//! obeys `de/dt = (omega_0^2 / omega)(e - u)`; with `u` held over each interval of `dt` it is
//! exactly `e_{k+1} = a_k e_k + (1 - a_k) u_k`, `a_k = exp(int omega_0^2 / omega dt)`. A
//! finite-horizon, time-varying LQR with cost `sum q e_k^2 + r u_k^2 + q_N e_N^2` (per
//! horizontal axis) gives `u_k = -K_k e_k` by the backward Riccati recursion [`riccati`]. The
//! CoM follows by integrating `ddx = omega_0^2 (x - r_ref - u)` forwards from the current
//! state.
//!
//! # Inputs (the same task as every method)
//! - Height plan: quintic (C^2) splines through the vertical desired points of eqs. (42)-(44)
//!   at `0, T/2, T, 2T` (positions, velocities and zero accelerations) — the height plan
//!   LC-KMP adapts to, as the input \[30\] expects.
//! - CMP plan: the support foothold, moving linearly between the feet in double support
//!   (the CoP of the paper's LIP heuristic, Fig. 4).
//!
//! The LQR does not constrain the CoP: `r_ref + u` may leave the support, and nothing makes
//! the CoM itself stop over the foot at `2T` ("the ending CoM status was not confined into
//! the support center", Section VII-E2).
//!
//! **Weights (our choice)**, Bryson's rule: DCM error scale 0.01 m (`q = 1e4`), CMP offset
//! scale 0.05 m (`r = 400`; the sole reaches 0.08 m to the side of the foothold),
//! `q_N = q`. Stage length 0.025 s as the MPCs; integration step 1 ms (RK4).

use std::sync::Arc;

use serde::Serialize;

use super::trajectory::SampledTrajectory;
use super::{BaselineError, Method, Prepared};
use crate::constraints::{ConstraintSpec, Constraints, PhaseTimes, weighted};
use crate::model::InputError;
use crate::model::robot::Robot;
use crate::model::state::Eta;
use crate::plan::{Generated, Generator, GeneratorError, PlanRequest, SolveStats};

/// Settings of the LQR-DCM generator.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LqrDcmConfig {
    /// LQR stage length (s); the CMP offset is held over a stage.
    pub stage_dt: f64,
    /// Integration step (s); must divide the stage.
    pub sim_dt: f64,
    /// Weight of the DCM error (m^-2).
    pub q: f64,
    /// Weight of the CMP offset (m^-2).
    pub r: f64,
    /// Terminal weight (m^-2).
    pub q_terminal: f64,
}

impl Default for LqrDcmConfig {
    fn default() -> Self {
        LqrDcmConfig {
            stage_dt: 0.025,
            sim_dt: 0.001,
            q: 1.0 / (0.01 * 0.01),
            r: 1.0 / (0.05 * 0.05),
            q_terminal: 1.0 / (0.01 * 0.01),
        }
    }
}

/// The LQR-DCM generator.
#[derive(Debug, Clone)]
pub struct LqrDcm {
    robot: Robot,
    config: LqrDcmConfig,
}

/// Everything one LQR-DCM plan produced.
#[derive(Debug, Clone)]
pub struct LqrDcmSolution {
    /// The CoM trajectory, sampled on the integration grid.
    pub trajectory: SampledTrajectory,
    /// `omega(t)` of the Riccati equation on the integration grid.
    pub omega: Vec<f64>,
    /// `omega_0(t)` on the integration grid.
    pub omega0: Vec<f64>,
    /// Reference DCM on the integration grid.
    pub xi_ref: Vec<[f64; 2]>,
    /// Integration steps per LQR stage.
    pub substeps: usize,
    /// `a_k` of the discrete error dynamics.
    pub a: Vec<f64>,
    /// Riccati solution `P_k`, `k = 0..=N`.
    pub p: Vec<f64>,
    /// Gains `K_k`.
    pub k: Vec<f64>,
    /// DCM errors `e_k` `[x, y]`, `k = 0..=N` (discrete model).
    pub errors: Vec<[f64; 2]>,
    /// CMP offsets `u_k` `[x, y]`.
    pub inputs: Vec<[f64; 2]>,
}

/// Backward Riccati recursion of the scalar LQR `e_{k+1} = a_k e_k + b_k u_k`, cost
/// `sum_{k<N} (q e_k^2 + r u_k^2) + q_N e_N^2`: returns `(P_0..P_N, K_0..K_{N-1})` with
/// `u_k = -K_k e_k`,
/// `K_k = a_k b_k P_{k+1} / (r + b_k^2 P_{k+1})`,
/// `P_k = q + a_k^2 P_{k+1} - a_k b_k P_{k+1} K_k`.
pub fn riccati(a: &[f64], b: &[f64], q: f64, r: f64, q_n: f64) -> (Vec<f64>, Vec<f64>) {
    let n = a.len().min(b.len());
    let mut p = vec![0.0; n + 1];
    let mut k = vec![0.0; n];
    p[n] = q_n;
    for i in (0..n).rev() {
        let pn = p[i + 1];
        k[i] = a[i] * b[i] * pn / (r + b[i] * b[i] * pn);
        p[i] = q + a[i] * a[i] * pn - a[i] * b[i] * pn * k[i];
    }
    (p, k)
}

/// A quintic on `[t0, t0 + h]` matching position, velocity and acceleration at both ends.
#[derive(Debug, Clone, Copy)]
struct Quintic {
    t0: f64,
    c: [f64; 6],
}

impl Quintic {
    fn new(t0: f64, h: f64, p0: [f64; 3], p1: [f64; 3]) -> Self {
        let ([x0, v0, a0], [x1, v1, a1]) = (p0, p1);
        let (h2, h3, h4, h5) = (h * h, h * h * h, h.powi(4), h.powi(5));
        Quintic {
            t0,
            c: [
                x0,
                v0,
                a0 / 2.0,
                (20.0 * (x1 - x0) - (8.0 * v1 + 12.0 * v0) * h - (3.0 * a0 - a1) * h2) / (2.0 * h3),
                (30.0 * (x0 - x1) + (14.0 * v1 + 16.0 * v0) * h + (3.0 * a0 - 2.0 * a1) * h2)
                    / (2.0 * h4),
                (12.0 * (x1 - x0) - 6.0 * (v1 + v0) * h - (a0 - a1) * h2) / (2.0 * h5),
            ],
        }
    }

    /// `[z, dz, ddz]` at `t`.
    fn eval(&self, t: f64) -> [f64; 3] {
        let s = t - self.t0;
        let c = &self.c;
        [
            c[0] + s * (c[1] + s * (c[2] + s * (c[3] + s * (c[4] + s * c[5])))),
            c[1] + s * (2.0 * c[2] + s * (3.0 * c[3] + s * (4.0 * c[4] + s * 5.0 * c[5]))),
            2.0 * c[2] + s * (6.0 * c[3] + s * (12.0 * c[4] + s * 20.0 * c[5])),
        ]
    }
}

/// The height plan through the vertical desired points.
#[derive(Debug, Clone)]
struct HeightPlan {
    knots: Vec<f64>,
    segments: Vec<Quintic>,
}

impl HeightPlan {
    fn new(task: &Prepared) -> Self {
        let d = &task.desired;
        let knots: Vec<f64> = d.iter().map(|p| p.t).collect();
        let segments = (0..3)
            .map(|i| {
                let (a, b) = (&d[i].eta, &d[i + 1].eta);
                Quintic::new(
                    d[i].t,
                    d[i + 1].t - d[i].t,
                    [a[2], a[5], a[8]],
                    [b[2], b[5], b[8]],
                )
            })
            .collect();
        HeightPlan { knots, segments }
    }

    fn eval(&self, t: f64) -> [f64; 3] {
        let i = (1..3).filter(|&i| t >= self.knots[i]).count();
        self.segments[i].eval(t)
    }
}

impl LqrDcm {
    /// A generator for `robot`.
    pub fn new(robot: &Robot, config: LqrDcmConfig) -> Result<Self, BaselineError> {
        for (name, v) in [
            ("stage_dt", config.stage_dt),
            ("sim_dt", config.sim_dt),
            ("q", config.q),
            ("r", config.r),
            ("q_terminal", config.q_terminal),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(InputError::field(
                    format!("lqr_dcm.{name}"),
                    format!("must be a positive number, got {v}"),
                )
                .into());
            }
        }
        let ratio = config.stage_dt / config.sim_dt;
        if (ratio - ratio.round()).abs() > 1e-9 || ratio < 1.0 {
            return Err(InputError::field(
                "lqr_dcm.sim_dt",
                format!(
                    "must divide the stage length {} s, got {}",
                    config.stage_dt, config.sim_dt
                ),
            )
            .into());
        }
        Ok(LqrDcm {
            robot: robot.clone(),
            config,
        })
    }

    /// Default settings.
    pub fn standard(robot: &Robot) -> Result<Self, BaselineError> {
        Self::new(robot, LqrDcmConfig::default())
    }

    /// The settings.
    pub fn config(&self) -> LqrDcmConfig {
        self.config
    }

    /// Plan for a request, keeping the intermediate quantities.
    pub fn solve(&self, request: &PlanRequest) -> Result<LqrDcmSolution, BaselineError> {
        let method = Method::LqrDcm;
        BaselineError::require_aligned(method, request)?;
        let task = Prepared::from_request(&self.robot, request)?;
        let f = &task.footholds;
        let phases = PhaseTimes::of(&self.robot);
        let cons = Constraints::new(&self.robot, f, ConstraintSpec::paper());
        let end = phases.end();
        let n_stages = ((end / self.config.stage_dt).round() as usize).max(1);
        let sub = (self.config.stage_dt / self.config.sim_dt).round() as usize;
        let m = n_stages * sub;
        let h = end / m as f64;
        let g = self.robot.gravity_mps2;
        let heights = HeightPlan::new(&task);
        let fx = [f.previous.x, f.current.x, f.next.x];
        let fy = [f.previous.y, f.current.y, f.next.y];
        let r_ref = |t: f64| {
            let w = phases.support_weights(t);
            [weighted(w, fx), weighted(w, fy)]
        };
        let w0sq = |t: f64| {
            let z = heights.eval(t);
            (g + z[2]) / (z[0] - cons.support_height(t))
        };
        let times: Vec<f64> = (0..=m).map(|i| i as f64 * h).collect();
        let omega0: Vec<f64> = times.iter().map(|&t| w0sq(t).sqrt()).collect();
        if omega0.iter().any(|w| !w.is_finite()) {
            return Err(BaselineError::NonFinite {
                method,
                what: "omega_0 of the height plan (g + ddz <= 0 or z below the support)".into(),
            });
        }

        // Backwards: omega (Riccati), the reference DCM and L(t) = int_t^{2T} omega_0^2/omega.
        // State y = [omega, xi_x, xi_y, L]; dy/dt as a function of (t, y).
        let rhs = |t: f64, y: [f64; 4]| -> [f64; 4] {
            let w2 = w0sq(t);
            let alpha = w2 / y[0];
            let r = r_ref(t);
            [
                y[0] * y[0] - w2,
                alpha * (y[1] - r[0]),
                alpha * (y[2] - r[1]),
                -alpha,
            ]
        };
        let mut y = [omega0[m], r_ref(end)[0], r_ref(end)[1], 0.0];
        let mut back = vec![[0.0; 4]; m + 1];
        back[m] = y;
        for i in (0..m).rev() {
            let t1 = times[i + 1];
            // RK4 with step -h.
            let add = |y: [f64; 4], k: [f64; 4], s: f64| {
                [
                    y[0] + s * k[0],
                    y[1] + s * k[1],
                    y[2] + s * k[2],
                    y[3] + s * k[3],
                ]
            };
            let k1 = rhs(t1, y);
            let k2 = rhs(t1 - h / 2.0, add(y, k1, -h / 2.0));
            let k3 = rhs(t1 - h / 2.0, add(y, k2, -h / 2.0));
            let k4 = rhs(t1 - h, add(y, k3, -h));
            for j in 0..4 {
                y[j] -= h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
            }
            if !(y.iter().all(|v| v.is_finite()) && y[0] > 0.0) {
                return Err(BaselineError::NonFinite {
                    method,
                    what: format!("omega of the Riccati equation at t = {:.3} s", times[i]),
                });
            }
            back[i] = y;
        }
        let omega: Vec<f64> = back.iter().map(|y| y[0]).collect();
        let xi_ref: Vec<[f64; 2]> = back.iter().map(|y| [y[1], y[2]]).collect();

        // Discrete error dynamics and the LQR.
        let a: Vec<f64> = (0..n_stages)
            .map(|k| (back[k * sub][3] - back[(k + 1) * sub][3]).exp())
            .collect();
        let b: Vec<f64> = a.iter().map(|a| 1.0 - a).collect();
        let (p, kg) = riccati(&a, &b, self.config.q, self.config.r, self.config.q_terminal);
        let s0 = task.initial;
        let xi0 = crate::model::vhip::dcm(&s0, omega[0]);
        let mut errors = vec![[xi0[0] - xi_ref[0][0], xi0[1] - xi_ref[0][1]]];
        let mut inputs = Vec::with_capacity(n_stages);
        for k in 0..n_stages {
            let e = errors[k];
            let u = [-kg[k] * e[0], -kg[k] * e[1]];
            inputs.push(u);
            errors.push([a[k] * e[0] + b[k] * u[0], a[k] * e[1] + b[k] * u[1]]);
        }

        // Forwards: the CoM under the CMP r_ref + u_k (RK4 on the same grid).
        let acc = |t: f64, x: [f64; 2], k: usize| {
            let w2 = w0sq(t);
            let r = r_ref(t);
            [
                w2 * (x[0] - r[0] - inputs[k][0]),
                w2 * (x[1] - r[1] - inputs[k][1]),
            ]
        };
        let mut pos = [s0[0], s0[1]];
        let mut vel = [s0[3], s0[4]];
        let mut samples = Vec::with_capacity(m + 1);
        let sample = |t: f64, pos: [f64; 2], vel: [f64; 2], k: usize| {
            let z = heights.eval(t);
            let ac = acc(t, pos, k);
            let mut e = Eta::zeros();
            e[0] = pos[0];
            e[1] = pos[1];
            e[2] = z[0];
            e[3] = vel[0];
            e[4] = vel[1];
            e[5] = z[1];
            e[6] = ac[0];
            e[7] = ac[1];
            e[8] = z[2];
            e
        };
        for i in 0..m {
            let k = i / sub;
            let t = times[i];
            samples.push(sample(t, pos, vel, k));
            let d = |t: f64, p: [f64; 2], v: [f64; 2]| (v, acc(t, p, k));
            let lin = |p: [f64; 2], dp: [f64; 2], s: f64| [p[0] + s * dp[0], p[1] + s * dp[1]];
            let (k1p, k1v) = d(t, pos, vel);
            let (k2p, k2v) = d(t + h / 2.0, lin(pos, k1p, h / 2.0), lin(vel, k1v, h / 2.0));
            let (k3p, k3v) = d(t + h / 2.0, lin(pos, k2p, h / 2.0), lin(vel, k2v, h / 2.0));
            let (k4p, k4v) = d(t + h, lin(pos, k3p, h), lin(vel, k3v, h));
            for j in 0..2 {
                pos[j] += h / 6.0 * (k1p[j] + 2.0 * k2p[j] + 2.0 * k3p[j] + k4p[j]);
                vel[j] += h / 6.0 * (k1v[j] + 2.0 * k2v[j] + 2.0 * k3v[j] + k4v[j]);
            }
        }
        samples.push(sample(end, pos, vel, n_stages - 1));
        if samples.iter().any(|e| !e.iter().all(|v| v.is_finite())) {
            return Err(BaselineError::NonFinite {
                method,
                what: "CoM trajectory".into(),
            });
        }
        Ok(LqrDcmSolution {
            trajectory: SampledTrajectory::new(times, samples),
            omega,
            omega0,
            xi_ref,
            substeps: sub,
            a,
            p,
            k: kg,
            errors,
            inputs,
        })
    }
}

impl Generator for LqrDcm {
    fn name(&self) -> &str {
        Method::LqrDcm.key()
    }

    fn plan(&self, request: &PlanRequest) -> Result<Generated, GeneratorError> {
        let s = self.solve(request).map_err(|e| e.into_generator())?;
        let stats = SolveStats {
            variables: 2 * s.inputs.len(),
            ..SolveStats::default()
        };
        Ok(Generated {
            stats,
            ..Generated::new(Arc::new(s.trajectory), request.footholds)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quintic_matches_its_boundary_conditions() {
        let q = Quintic::new(0.3, 0.35, [0.61, 0.1, 0.0], [0.68, -0.05, 0.2]);
        let a = q.eval(0.3);
        let b = q.eval(0.65);
        for (x, y) in a.iter().zip([0.61, 0.1, 0.0]) {
            assert!((x - y).abs() < 1e-12);
        }
        for (x, y) in b.iter().zip([0.68, -0.05, 0.2]) {
            assert!((x - y).abs() < 1e-10, "{x} vs {y}");
        }
    }
}

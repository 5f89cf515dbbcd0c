//! Synthetic demonstrations by ZMP preview control on the cart-table model
//! (docs/method.md section 9).
//!
//! The paper's Walker2 logs are not public, so the project makes its own demonstrations with
//! a classical pattern generator that shares nothing with the LC-KMP heuristics it is meant
//! to feed: Kajita et al. 2003, "Biped walking pattern generation by using preview control of
//! zero-moment point" (ICRA 2003).
//!
//! # Model (Kajita 2003, eqs. 4-7)
//! Per horizontal axis the CoM is a cart on a massless table of constant height `z_c`; with
//! the jerk `u` as input and a zero-order hold of period `dt` the discrete model is
//!
//! ```text
//! x_{k+1} = A x_k + B u_k,   x = [c, dc, ddc]^T,
//! A = [[1, dt, dt^2/2], [0, 1, dt], [0, 0, 1]],   B = [dt^3/6, dt^2/2, dt]^T,
//! p_k = C x_k,   C = [1, 0, -z_c/g]            (ZMP of the cart-table, eq. 3)
//! ```
//!
//! # Controller (Kajita 2003, eqs. 8-13; Katayama et al. 1985)
//! The servo (integral-action) preview controller minimises
//! `J = sum_i Q_e e_i^2 + dx_i^T Q_x dx_i + R du_i^2` with `e = p - p_ref` and `Q_x = 0`. On
//! the augmented system `X~ = [e; dx]`,
//!
//! ```text
//! A~ = [[1, C A], [0, A]],  B~ = [C B; B],  I~ = [1; 0],  F~ = [C A; A],  Q~ = diag(Q_e, 0),
//! P  = A~^T P A~ - A~^T P B~ (R + B~^T P B~)^{-1} B~^T P A~ + Q~          (DARE)
//! [G_I  G_x] = (R + B~^T P B~)^{-1} B~^T P A~,
//! A_c = A~ - B~ [G_I G_x],  X~_1 = -A_c^T P I~,  X~_l = A_c^T X~_{l-1},
//! G_d(1) = -G_I,  G_d(l) = (R + B~^T P B~)^{-1} B~^T X~_{l-1}   (l >= 2),
//! u_k = -G_I sum_{i<=k} e_i - G_x x_k - sum_{l=1}^{N_L} G_d(l) p_ref(k + l).
//! ```
//!
//! Choices (Kajita's own numbers, which the paper also uses for Walker2-sized robots):
//! `dt = 5 ms`, `Q_e = 1`, `R = 1e-6`, preview `N_L dt = 1.6 s` (320 samples; by then
//! `|G_d(l)|` has decayed to 0.2 % of its peak, so a longer horizon changes the trajectory by
//! well under a millimetre). The DARE is solved by fixed-point iteration from `P_0 = Q~`
//! until the relative change is below 1e-13: deterministic, about 1100 iterations of a 4x4
//! update for these numbers. With Walker2's numbers the ZMP computed from the stored CoM
//! stays within 2.3 mm (x) and 4.6 mm (y) of its reference in steady state (largest at the
//! corners of the reference, the ends of double support; rms 0.5 mm). A smaller `R` tracks
//! more tightly (1e-7: 2.4 mm) at the price of larger jerks; we keep Kajita's value.
//!
//! # Reference ZMP and windows
//! Standing with the ZMP between the feet, then periodic flat walking: the ZMP stays at the
//! support foothold centre during single support and moves linearly between the two
//! foothold centres during double support (`T_d` centred on each step boundary); the walk
//! ends with a double support onto the midpoint of the last two feet and standing. Step `j`
//! has support foothold `F_j = (j l_x, -+ |l_y|/2)` (right foot for even `j`). A demonstration
//! window starts at the middle of the double support into an even (right-foot) step `j`
//! (`window_step`, default 6, i.e. 4.2 s of walking for Walker2, long past the transient) and
//! lasts two steps; it is expressed relative to `F_j` (docs/method.md section 1).
//!
//! # Perturbations (docs/method.md section 9), all drawn from the seeded [`Rng`]
//! Demonstration `h` gets its own generator `Rng::new(s_h)`, where `s_h` is the `h`-th draw of
//! `Rng::new(seed)`: demonstration `h` is the same whether 4 or 64 are generated.
//! - step length `l_x (1 + a)`, `a ~ U(-0.05, 0.05)`, a separate walk per demonstration;
//! - timing: the demonstration walks with its own step duration `T_h = T (1 + b)`,
//!   `b ~ U(-0.02, 0.02)` (double support `0.2 T_h`); its window `[0, 2 T_h]` is rescaled onto
//!   `[0, 2T]` (`tau = t T / T_h`, velocities times `T_h/T`, accelerations times `(T_h/T)^2`,
//!   so the recorded derivatives stay the derivatives of the recorded positions), as one does
//!   when time-normalising logs of steps of slightly different durations;
//! - sample-time jitter: sample `k` at `k dt_s + j_k dt_s`, `j_k ~ U(-0.2, 0.2)`, except the
//!   first and last, which stay exactly at 0 and 2T; the state is evaluated exactly between
//!   control ticks (the jerk is piecewise constant);
//! - pelvis bobbing `z = z_c - a_z cos(2 pi tau / T + phi)`, `a_z ~ U(2, 4) mm`,
//!   `phi ~ U(-0.2, 0.2)` rad: lowest in mid double support, highest in mid single support,
//!   with its analytic derivatives; it rides on the cart-table motion (which assumes a
//!   constant height), as a real pelvis estimate would;
//! - sensor noise, i.i.d. Gaussian on every sample: 0.5 mm on positions, 2 mm/s on velocities,
//!   0.02 m/s^2 on accelerations.

use std::collections::BTreeMap;

use nalgebra::{Matrix3, Matrix4, RowVector3, RowVector4, Vector3, Vector4};

use crate::model::InputError;
use crate::model::robot::{Robot, Side};
use crate::model::state::Eta;
use crate::util::rng::Rng;

use super::{DemoSet, Demonstration, GeneratorInfo};

/// Name of the generator written into manifests.
pub const METHOD: &str = "zmp-preview-control";

/// Magnitudes of the perturbations that make demonstrations differ (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct Perturbations {
    /// Relative step-length perturbation: `l_x (1 + a)`, `a ~ U(-this, this)`.
    pub step_length_rel: f64,
    /// Relative step-duration perturbation: `T_h = T (1 + b)`, `b ~ U(-this, this)`.
    pub step_time_rel: f64,
    /// Sample-time jitter as a fraction of the sample period (interior samples only).
    pub sample_jitter_rel: f64,
    /// Smallest pelvis-bobbing amplitude (m).
    pub bob_amplitude_min_m: f64,
    /// Largest pelvis-bobbing amplitude (m).
    pub bob_amplitude_max_m: f64,
    /// Bobbing phase perturbation: `phi ~ U(-this, this)` (rad).
    pub bob_phase_rad: f64,
    /// Standard deviation of the position noise (m).
    pub noise_pos_m: f64,
    /// Standard deviation of the velocity noise (m/s).
    pub noise_vel_mps: f64,
    /// Standard deviation of the acceleration noise (m/s^2).
    pub noise_acc_mps2: f64,
}

impl Default for Perturbations {
    fn default() -> Self {
        Perturbations {
            step_length_rel: 0.05,
            step_time_rel: 0.02,
            sample_jitter_rel: 0.2,
            bob_amplitude_min_m: 0.002,
            bob_amplitude_max_m: 0.004,
            bob_phase_rad: 0.2,
            noise_pos_m: 0.0005,
            noise_vel_mps: 0.002,
            noise_acc_mps2: 0.02,
        }
    }
}

impl Perturbations {
    /// No perturbation at all: every demonstration is the clean nominal window.
    pub fn none() -> Self {
        Perturbations {
            step_length_rel: 0.0,
            step_time_rel: 0.0,
            sample_jitter_rel: 0.0,
            bob_amplitude_min_m: 0.0,
            bob_amplitude_max_m: 0.0,
            bob_phase_rad: 0.0,
            noise_pos_m: 0.0,
            noise_vel_mps: 0.0,
            noise_acc_mps2: 0.0,
        }
    }
}

/// Everything [`generate`] needs. [`Default`] is Walker2 (paper Section VII-A), 4
/// demonstrations, seed 1.
#[derive(Debug, Clone, PartialEq)]
pub struct PreviewConfig {
    /// Name of the robot the demonstrations are for (written as the set's source robot).
    pub robot_name: String,
    /// g (m/s^2).
    pub gravity_mps2: f64,
    /// Cart-table height z_c (m), also the mean CoM height of the demonstrations.
    pub com_height_m: f64,
    /// Nominal step duration T (s).
    pub step_time_s: f64,
    /// Double-support share of a step, `T_d / T`.
    pub double_support_ratio: f64,
    /// Nominal step length l_x (m).
    pub step_length_m: f64,
    /// Step width |l_y| (m): lateral distance between the foothold centres.
    pub step_width_m: f64,
    /// Control period of the preview controller (s).
    pub control_period_s: f64,
    /// Preview horizon `N_L dt` (s).
    pub preview_horizon_s: f64,
    /// Weight of the ZMP error, `Q_e`.
    pub q_e: f64,
    /// Weight of the jerk increment, `R`.
    pub r: f64,
    /// Nominal sample period of the demonstrations (s).
    pub sample_period_s: f64,
    /// Standing time before the first step (s).
    pub stand_s: f64,
    /// Index of the first step of the window (even: right-foot support).
    pub window_step: usize,
    /// Number of demonstrations.
    pub count: usize,
    /// Seed of the perturbations.
    pub seed: u64,
    /// Perturbation magnitudes.
    pub perturb: Perturbations,
}

impl Default for PreviewConfig {
    fn default() -> Self {
        Self::for_robot(&Robot::walker2())
    }
}

impl PreviewConfig {
    /// The generator for a robot's nominal gait (T, T_d/T, z_c, l_x, |l_y|, g), with Kajita's
    /// controller settings, 4 demonstrations and seed 1.
    pub fn for_robot(robot: &Robot) -> Self {
        PreviewConfig {
            robot_name: robot.name.clone(),
            gravity_mps2: robot.gravity_mps2,
            com_height_m: robot.nominal_com_height_m,
            step_time_s: robot.step_time_s,
            double_support_ratio: robot.double_support_ratio,
            step_length_m: robot.nominal_step_length_m,
            step_width_m: robot.nominal_step_width_m,
            control_period_s: 0.005,
            preview_horizon_s: 1.6,
            q_e: 1.0,
            r: 1e-6,
            sample_period_s: 0.01,
            stand_s: 1.0,
            window_step: 6,
            count: 4,
            seed: 1,
            perturb: Perturbations::default(),
        }
    }

    /// Number of preview samples `N_L`.
    pub fn preview_steps(&self) -> usize {
        (self.preview_horizon_s / self.control_period_s)
            .round()
            .max(1.0) as usize
    }

    /// Check every number; the error names the field.
    pub fn validate(&self) -> Result<(), InputError> {
        fn positive(v: f64, name: &str) -> Result<(), InputError> {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(InputError::field(
                    name,
                    format!("must be a positive number, got {v}"),
                ))
            }
        }
        fn fraction(v: f64, below: f64, name: &str) -> Result<(), InputError> {
            if v.is_finite() && (0.0..below).contains(&v) {
                Ok(())
            } else {
                Err(InputError::field(
                    name,
                    format!("must lie in [0, {below}), got {v}"),
                ))
            }
        }
        if self.robot_name.trim().is_empty() {
            return Err(InputError::field("robot_name", "must not be empty"));
        }
        positive(self.gravity_mps2, "gravity_mps2")?;
        positive(self.com_height_m, "com_height_m")?;
        positive(self.step_time_s, "step_time_s")?;
        positive(self.step_width_m, "step_width_m")?;
        positive(self.control_period_s, "control_period_s")?;
        positive(self.preview_horizon_s, "preview_horizon_s")?;
        positive(self.q_e, "q_e")?;
        positive(self.r, "r")?;
        positive(self.sample_period_s, "sample_period_s")?;
        if !(self.double_support_ratio > 0.0 && self.double_support_ratio < 1.0) {
            return Err(InputError::field(
                "double_support_ratio",
                format!(
                    "must lie strictly between 0 and 1, got {}",
                    self.double_support_ratio
                ),
            ));
        }
        if !self.step_length_m.is_finite() {
            return Err(InputError::field("step_length_m", "must be finite"));
        }
        if !(self.stand_s.is_finite() && self.stand_s >= 0.0) {
            return Err(InputError::field(
                "stand_s",
                format!("must be a non-negative number, got {}", self.stand_s),
            ));
        }
        if self.control_period_s > 0.1 * self.step_time_s {
            return Err(InputError::field(
                "control_period_s",
                format!(
                    "must be at most a tenth of the step time ({} s), got {}",
                    0.1 * self.step_time_s,
                    self.control_period_s
                ),
            ));
        }
        if self.samples_per_window() < super::csvfile::MIN_SAMPLES - 1 {
            return Err(InputError::field(
                "sample_period_s",
                format!(
                    "gives fewer than {} samples over 2T = {} s",
                    super::csvfile::MIN_SAMPLES,
                    2.0 * self.step_time_s
                ),
            ));
        }
        if !self.window_step.is_multiple_of(2) || self.window_step < 2 {
            return Err(InputError::field(
                "window_step",
                format!(
                    "must be even and at least 2 (even steps have the right foot as support, \
                     and the window needs the previous foothold), got {}",
                    self.window_step
                ),
            ));
        }
        if self.count < 2 {
            return Err(InputError::field(
                "count",
                format!(
                    "a demonstration set needs at least 2 demonstrations, got {}",
                    self.count
                ),
            ));
        }
        let p = &self.perturb;
        fraction(p.step_length_rel, 0.5, "perturb.step_length_rel")?;
        fraction(p.step_time_rel, 0.5, "perturb.step_time_rel")?;
        fraction(p.sample_jitter_rel, 0.5, "perturb.sample_jitter_rel")?;
        fraction(
            p.bob_phase_rad,
            std::f64::consts::PI,
            "perturb.bob_phase_rad",
        )?;
        for (v, name) in [
            (p.bob_amplitude_min_m, "perturb.bob_amplitude_min_m"),
            (p.bob_amplitude_max_m, "perturb.bob_amplitude_max_m"),
            (p.noise_pos_m, "perturb.noise_pos_m"),
            (p.noise_vel_mps, "perturb.noise_vel_mps"),
            (p.noise_acc_mps2, "perturb.noise_acc_mps2"),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(InputError::field(
                    name,
                    format!("must be a non-negative number, got {v}"),
                ));
            }
        }
        if p.bob_amplitude_max_m < p.bob_amplitude_min_m {
            return Err(InputError::field(
                "perturb.bob_amplitude_max_m",
                format!(
                    "must be at least perturb.bob_amplitude_min_m = {}, got {}",
                    p.bob_amplitude_min_m, p.bob_amplitude_max_m
                ),
            ));
        }
        Ok(())
    }

    /// Number of sample intervals over `[0, 2T]`: `round(2T / dt_s)`, at least 1; the actual
    /// nominal spacing is `2T / that`, so that the last sample falls exactly on 2T.
    pub fn samples_per_window(&self) -> usize {
        (2.0 * self.step_time_s / self.sample_period_s)
            .round()
            .max(1.0) as usize
    }

    /// The parameters recorded in the manifest's `[generator.parameters]` table.
    pub fn parameters(&self) -> BTreeMap<String, f64> {
        let p = &self.perturb;
        let entries: [(&str, f64); 24] = [
            ("gravity_mps2", self.gravity_mps2),
            ("com_height_m", self.com_height_m),
            ("step_time_s", self.step_time_s),
            ("double_support_ratio", self.double_support_ratio),
            ("step_length_m", self.step_length_m),
            ("step_width_m", self.step_width_m),
            ("control_period_s", self.control_period_s),
            ("preview_horizon_s", self.preview_horizon_s),
            ("q_e", self.q_e),
            ("r", self.r),
            ("sample_period_s", self.sample_period_s),
            ("stand_s", self.stand_s),
            ("window_step", self.window_step as f64),
            ("count", self.count as f64),
            ("step_length_rel", p.step_length_rel),
            ("step_time_rel", p.step_time_rel),
            ("sample_jitter_rel", p.sample_jitter_rel),
            ("bob_amplitude_min_m", p.bob_amplitude_min_m),
            ("bob_amplitude_max_m", p.bob_amplitude_max_m),
            ("bob_phase_rad", p.bob_phase_rad),
            ("noise_pos_m", p.noise_pos_m),
            ("noise_vel_mps", p.noise_vel_mps),
            ("noise_acc_mps2", p.noise_acc_mps2),
            ("preview_steps", self.preview_steps() as f64),
        ];
        entries
            .into_iter()
            .map(|(k, v)| (k.to_string(), v))
            .collect()
    }
}

/// Discrete cart-table model and optimal preview gains (module docs, Kajita 2003 eqs. 8-13).
#[derive(Debug, Clone, PartialEq)]
pub struct PreviewGains {
    /// State transition `A`.
    pub a: Matrix3<f64>,
    /// Input vector `B` (jerk).
    pub b: Vector3<f64>,
    /// Output row `C = [1, 0, -z_c/g]` (ZMP).
    pub c: RowVector3<f64>,
    /// Integral gain `G_I`.
    pub g_i: f64,
    /// State gain `G_x`.
    pub g_x: RowVector3<f64>,
    /// Preview gains `G_d(l)`, `l = 1..=N_L` (index 0 is `l = 1`).
    pub g_d: Vec<f64>,
    /// Iterations the DARE needed.
    pub riccati_iterations: usize,
}

impl PreviewGains {
    /// Gains for period `dt`, table height `z_c`, gravity `g`, weights `Q_e`, `R` and
    /// `n_preview` preview samples.
    pub fn new(
        dt: f64,
        z_c: f64,
        g: f64,
        q_e: f64,
        r: f64,
        n_preview: usize,
    ) -> Result<Self, InputError> {
        let a = Matrix3::new(1.0, dt, dt * dt / 2.0, 0.0, 1.0, dt, 0.0, 0.0, 1.0);
        let b = Vector3::new(dt * dt * dt / 6.0, dt * dt / 2.0, dt);
        let c = RowVector3::new(1.0, 0.0, -z_c / g);

        let ca = c * a;
        let cb = (c * b)[0];
        let mut at = Matrix4::zeros();
        at[(0, 0)] = 1.0;
        for j in 0..3 {
            at[(0, j + 1)] = ca[j];
            for i in 0..3 {
                at[(i + 1, j + 1)] = a[(i, j)];
            }
        }
        let bt = Vector4::new(cb, b[0], b[1], b[2]);
        let it = Vector4::new(1.0, 0.0, 0.0, 0.0);
        let mut qt = Matrix4::zeros();
        qt[(0, 0)] = q_e;

        const MAX_ITER: usize = 200_000;
        const TOL: f64 = 1e-13;
        let mut p = qt;
        let mut iterations = 0;
        let mut converged = false;
        while iterations < MAX_ITER {
            iterations += 1;
            let pb = p * bt;
            let s = r + (bt.transpose() * pb)[0];
            let atpb = at.transpose() * pb;
            let mut next = at.transpose() * p * at - atpb * atpb.transpose() / s + qt;
            next = (next + next.transpose()) * 0.5;
            let diff = (next - p).abs().max();
            let scale = next.abs().max().max(1.0);
            p = next;
            if !diff.is_finite() {
                break;
            }
            if diff <= TOL * scale {
                converged = true;
                break;
            }
        }
        if !converged {
            return Err(InputError::field(
                "r",
                format!(
                    "the preview-control Riccati equation did not converge in {iterations} \
                     iterations (dt = {dt}, z_c = {z_c}, Q_e = {q_e}, R = {r})"
                ),
            ));
        }
        let s = r + (bt.transpose() * p * bt)[0];
        let k: RowVector4<f64> = (bt.transpose() * p * at) / s;
        let g_i = k[0];
        let g_x = RowVector3::new(k[1], k[2], k[3]);
        let ac = at - bt * k;
        let mut x = -(ac.transpose() * p * it);
        let mut g_d = Vec::with_capacity(n_preview);
        g_d.push(-g_i);
        for _ in 1..n_preview {
            g_d.push((bt.transpose() * x)[0] / s);
            x = ac.transpose() * x;
        }
        Ok(PreviewGains {
            a,
            b,
            c,
            g_i,
            g_x,
            g_d,
            riccati_iterations: iterations,
        })
    }

    /// Gains for a configuration.
    pub fn for_config(cfg: &PreviewConfig) -> Result<Self, InputError> {
        Self::new(
            cfg.control_period_s,
            cfg.com_height_m,
            cfg.gravity_mps2,
            cfg.q_e,
            cfg.r,
            cfg.preview_steps(),
        )
    }
}

/// A piecewise-linear ZMP reference through knots `(t, [p_x, p_y])`, constant outside.
#[derive(Debug, Clone, PartialEq)]
pub struct ZmpReference {
    /// Knots, non-decreasing in time.
    pub knots: Vec<(f64, [f64; 2])>,
}

impl ZmpReference {
    /// The reference at time `t` (linear between knots, held before the first and after the
    /// last).
    pub fn at(&self, t: f64) -> [f64; 2] {
        let Some(first) = self.knots.first() else {
            return [0.0, 0.0];
        };
        if t <= first.0 {
            return first.1;
        }
        // Index of the first knot strictly after t.
        let i = self.knots.partition_point(|k| k.0 <= t);
        if i >= self.knots.len() {
            return self.knots[self.knots.len() - 1].1;
        }
        let (t0, p0) = self.knots[i - 1];
        let (t1, p1) = self.knots[i];
        let span = t1 - t0;
        if span <= 0.0 {
            return p1;
        }
        let s = (t - t0) / span;
        [p0[0] + s * (p1[0] - p0[0]), p0[1] + s * (p1[1] - p0[1])]
    }

    /// Final time of the reference (last knot).
    pub fn end_time(&self) -> f64 {
        self.knots.last().map_or(0.0, |k| k.0)
    }
}

/// One walk of the cart-table model under preview control, in the world frame (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct CartTableRun {
    /// Control period (s).
    pub dt: f64,
    /// Table height z_c (m).
    pub com_height_m: f64,
    /// g (m/s^2).
    pub gravity_mps2: f64,
    /// Step duration of this walk (s).
    pub step_time_s: f64,
    /// Double-support time of this walk (s).
    pub double_support_s: f64,
    /// Step length of this walk (m).
    pub step_length_m: f64,
    /// Step width of this walk (m).
    pub step_width_m: f64,
    /// Time of the middle of the double support into step 0 (s).
    pub walk_start_s: f64,
    /// Support foothold centre `F_j` of step `j` (world x, y); right foot for even `j`.
    pub footholds: Vec<[f64; 2]>,
    /// The ZMP reference.
    pub reference: ZmpReference,
    /// Control tick times `k dt`.
    pub t: Vec<f64>,
    /// `[c, dc, ddc]` along x at each tick.
    pub x: Vec<[f64; 3]>,
    /// `[c, dc, ddc]` along y at each tick.
    pub y: Vec<[f64; 3]>,
    /// Jerk input `[u_x, u_y]` held over `[t_k, t_k + dt)`.
    pub jerk: Vec<[f64; 2]>,
    /// The reference `p_ref(t_k)`.
    pub zmp_ref: Vec<[f64; 2]>,
    /// The controller's output variable `C x_k` (for comparison only; tests recompute it).
    pub zmp_ctrl: Vec<[f64; 2]>,
    /// First step of the demonstration window (even).
    pub window_step: usize,
}

/// The clean two-step window of a walk in the canonical frame (time from 0 to `2 T_run`,
/// horizontally relative to the right support foothold, z = z_c): what a demonstration is
/// before time normalisation, bobbing and noise.
#[derive(Debug, Clone, PartialEq)]
pub struct CleanWindow {
    /// Times from the window start (s).
    pub t: Vec<f64>,
    /// CoM state at those times (canonical frame, time not rescaled).
    pub eta: Vec<Eta>,
    /// ZMP reference at those times (canonical frame).
    pub zmp_ref: Vec<[f64; 2]>,
    /// Step duration of the walk (s).
    pub step_time_s: f64,
    /// `d^{i-1}`, `d^i = (0, 0)`, `d^{i+1}` in the canonical frame.
    pub footholds: [[f64; 2]; 3],
}

impl CartTableRun {
    /// World time of the window start: the middle of the double support into step
    /// `window_step`.
    pub fn window_start_s(&self) -> f64 {
        self.walk_start_s + self.window_step as f64 * self.step_time_s
    }

    /// Exact state `([c_x, dc_x, ddc_x], [c_y, dc_y, ddc_y])` at time `s`: the jerk is constant
    /// over each control period, so the state is a cubic polynomial between ticks.
    pub fn state_at(&self, s: f64) -> ([f64; 3], [f64; 3]) {
        let n = self.t.len();
        if n == 0 {
            return ([0.0; 3], [0.0; 3]);
        }
        let k = ((s / self.dt).floor().max(0.0) as usize).min(n - 1);
        let sig = (s - self.t[k]).max(0.0);
        let step = |st: &[f64; 3], u: f64| {
            [
                st[0] + st[1] * sig + st[2] * sig * sig / 2.0 + u * sig * sig * sig / 6.0,
                st[1] + st[2] * sig + u * sig * sig / 2.0,
                st[2] + u * sig,
            ]
        };
        (
            step(&self.x[k], self.jerk[k][0]),
            step(&self.y[k], self.jerk[k][1]),
        )
    }

    /// The clean window sampled every control period (plus the exact end point), in the
    /// canonical frame.
    pub fn window(&self) -> CleanWindow {
        let j = self.window_step;
        let origin = self.footholds[j];
        let rel = |f: [f64; 2]| [f[0] - origin[0], f[1] - origin[1]];
        let t_w = self.window_start_s();
        let len = 2.0 * self.step_time_s;
        let n = (len / self.dt).round() as usize;
        let mut t = Vec::with_capacity(n + 1);
        let mut eta = Vec::with_capacity(n + 1);
        let mut zmp_ref = Vec::with_capacity(n + 1);
        for k in 0..=n {
            let tau = if k == n {
                len
            } else {
                k as f64 * len / n as f64
            };
            let (sx, sy) = self.state_at(t_w + tau);
            let mut e = Eta::zeros();
            e[0] = sx[0] - origin[0];
            e[1] = sy[0] - origin[1];
            e[2] = self.com_height_m;
            e[3] = sx[1];
            e[4] = sy[1];
            e[6] = sx[2];
            e[7] = sy[2];
            t.push(tau);
            eta.push(e);
            zmp_ref.push(rel(self.reference.at(t_w + tau)));
        }
        CleanWindow {
            t,
            eta,
            zmp_ref,
            step_time_s: self.step_time_s,
            footholds: [
                rel(self.footholds[j - 1]),
                [0.0, 0.0],
                rel(self.footholds[j + 1]),
            ],
        }
    }
}

/// Build the ZMP reference of a walk: stand, `n_steps` periodic steps, stop (module docs).
fn walk_reference(
    cfg: &PreviewConfig,
    step_length: f64,
    step_time: f64,
    n_steps: usize,
) -> (Vec<[f64; 2]>, ZmpReference, f64) {
    let w = cfg.step_width_m;
    let td = cfg.double_support_ratio * step_time;
    let ts = cfg.stand_s + td / 2.0;
    // F_j = (j l_x, -w/2) for even j (right foot), (j l_x, +w/2) for odd j (left foot).
    let footholds: Vec<[f64; 2]> = (0..=n_steps)
        .map(|j| {
            let side = if j % 2 == 0 { Side::Right } else { Side::Left };
            [j as f64 * step_length, -side.y_sign() * w / 2.0]
        })
        .collect();
    let mut knots = vec![(0.0, [0.0, 0.0]), (ts - td / 2.0, [0.0, 0.0])];
    for (j, f) in footholds.iter().take(n_steps).enumerate() {
        let jf = j as f64;
        knots.push((ts + jf * step_time + td / 2.0, *f));
        knots.push((ts + (jf + 1.0) * step_time - td / 2.0, *f));
    }
    let last = footholds[n_steps - 1];
    let land = footholds[n_steps];
    let mid = [(last[0] + land[0]) / 2.0, (last[1] + land[1]) / 2.0];
    let t_stop = ts + n_steps as f64 * step_time + td / 2.0;
    knots.push((t_stop, mid));
    knots.push((t_stop + cfg.preview_horizon_s + 1.0, mid));
    (footholds, ZmpReference { knots }, ts)
}

/// Simulate one walk with step length `step_length_m` and step duration `step_time_s` (the
/// other numbers from `cfg`), long enough that the window `[window_step, window_step + 2)`
/// is followed by a full preview horizon of periodic steps, and stopping afterwards.
pub fn simulate_walk(
    cfg: &PreviewConfig,
    gains: &PreviewGains,
    step_length_m: f64,
    step_time_s: f64,
) -> Result<CartTableRun, InputError> {
    if !(step_time_s.is_finite() && step_time_s > 0.0) {
        return Err(InputError::field(
            "step_time_s",
            format!("must be a positive number, got {step_time_s}"),
        ));
    }
    if !step_length_m.is_finite() {
        return Err(InputError::field("step_length_m", "must be finite"));
    }
    let dt = cfg.control_period_s;
    let after = (cfg.preview_horizon_s / step_time_s).ceil() as usize + 1;
    let n_steps = cfg.window_step + 2 + after;
    let (footholds, reference, walk_start) =
        walk_reference(cfg, step_length_m, step_time_s, n_steps);
    let n_ticks = (reference.end_time() / dt).ceil() as usize + 1;
    let n_preview = gains.g_d.len();
    let refs: Vec<[f64; 2]> = (0..n_ticks + n_preview + 1)
        .map(|k| reference.at(k as f64 * dt))
        .collect();

    let mut state = [
        Vector3::new(refs[0][0], 0.0, 0.0),
        Vector3::new(refs[0][1], 0.0, 0.0),
    ];
    let mut e_sum = [0.0f64; 2];
    let mut run = CartTableRun {
        dt,
        com_height_m: cfg.com_height_m,
        gravity_mps2: cfg.gravity_mps2,
        step_time_s,
        double_support_s: cfg.double_support_ratio * step_time_s,
        step_length_m,
        step_width_m: cfg.step_width_m,
        walk_start_s: walk_start,
        footholds,
        reference,
        t: Vec::with_capacity(n_ticks),
        x: Vec::with_capacity(n_ticks),
        y: Vec::with_capacity(n_ticks),
        jerk: Vec::with_capacity(n_ticks),
        zmp_ref: Vec::with_capacity(n_ticks),
        zmp_ctrl: Vec::with_capacity(n_ticks),
        window_step: cfg.window_step,
    };
    for k in 0..n_ticks {
        let mut u = [0.0; 2];
        let mut p = [0.0; 2];
        for axis in 0..2 {
            let xk = state[axis];
            p[axis] = (gains.c * xk)[0];
            e_sum[axis] += p[axis] - refs[k][axis];
            let preview: f64 = gains
                .g_d
                .iter()
                .enumerate()
                .map(|(l, g)| g * refs[k + l + 1][axis])
                .sum();
            u[axis] = -gains.g_i * e_sum[axis] - (gains.g_x * xk)[0] - preview;
        }
        run.t.push(k as f64 * dt);
        run.x.push([state[0][0], state[0][1], state[0][2]]);
        run.y.push([state[1][0], state[1][1], state[1][2]]);
        run.jerk.push(u);
        run.zmp_ref.push(refs[k]);
        run.zmp_ctrl.push(p);
        for axis in 0..2 {
            state[axis] = gains.a * state[axis] + gains.b * u[axis];
        }
        if !state.iter().all(|s| s.iter().all(|v| v.is_finite())) {
            return Err(InputError::new(format!(
                "the preview-controlled cart-table diverged at t = {} s",
                k as f64 * dt
            )));
        }
    }
    Ok(run)
}

/// The nominal (unperturbed) walk of a configuration: clean cart-table trajectory and its
/// ZMP reference.
pub fn nominal_run(cfg: &PreviewConfig) -> Result<CartTableRun, InputError> {
    cfg.validate()?;
    let gains = PreviewGains::for_config(cfg)?;
    simulate_walk(cfg, &gains, cfg.step_length_m, cfg.step_time_s)
}

/// The perturbations drawn for one demonstration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DrawnPerturbation {
    /// Step length of its walk (m).
    pub step_length_m: f64,
    /// Step duration of its walk before time normalisation (s).
    pub step_time_s: f64,
    /// Bobbing amplitude (m).
    pub bob_amplitude_m: f64,
    /// Bobbing phase (rad).
    pub bob_phase_rad: f64,
}

/// Generate `cfg.count` demonstrations (module docs): same configuration, same bytes.
pub fn generate(cfg: &PreviewConfig) -> Result<DemoSet, InputError> {
    generate_with_progress(cfg, &mut |_, _| {})
}

/// [`generate`], calling `progress(done, total)` before every demonstration and at the end.
pub fn generate_with_progress(
    cfg: &PreviewConfig,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<DemoSet, InputError> {
    cfg.validate()?;
    let gains = PreviewGains::for_config(cfg)?;
    let p = &cfg.perturb;
    let big_t = cfg.step_time_s;
    let n = cfg.samples_per_window();
    let h = 2.0 * big_t / n as f64;
    let bob_w = 2.0 * std::f64::consts::PI / big_t;
    let mut master = Rng::new(cfg.seed);
    let mut demos = Vec::with_capacity(cfg.count);
    let mut drawn_all = Vec::with_capacity(cfg.count);
    for index in 0..cfg.count {
        progress(index, cfg.count);
        let mut rng = Rng::new(master.next_u64());
        let drawn = DrawnPerturbation {
            step_length_m: cfg.step_length_m
                * (1.0 + p.step_length_rel * rng.uniform_in(-1.0, 1.0)),
            step_time_s: big_t * (1.0 + p.step_time_rel * rng.uniform_in(-1.0, 1.0)),
            bob_amplitude_m: rng.uniform_in(p.bob_amplitude_min_m, p.bob_amplitude_max_m),
            bob_phase_rad: p.bob_phase_rad * rng.uniform_in(-1.0, 1.0),
        };
        let run = simulate_walk(cfg, &gains, drawn.step_length_m, drawn.step_time_s)?;
        let origin = run.footholds[run.window_step];
        let t_w = run.window_start_s();
        // Time normalisation: tau = t T / T_h.
        let kt = drawn.step_time_s / big_t;
        let mut t = Vec::with_capacity(n + 1);
        let mut eta = Vec::with_capacity(n + 1);
        for k in 0..=n {
            let tau = if k == 0 {
                0.0
            } else if k == n {
                2.0 * big_t
            } else {
                k as f64 * h + p.sample_jitter_rel * h * rng.uniform_in(-1.0, 1.0)
            };
            let (sx, sy) = run.state_at(t_w + tau * kt);
            let phase = bob_w * tau + drawn.bob_phase_rad;
            let (sin, cos) = phase.sin_cos();
            let a = drawn.bob_amplitude_m;
            let clean = [
                sx[0] - origin[0],
                sy[0] - origin[1],
                cfg.com_height_m - a * cos,
                sx[1] * kt,
                sy[1] * kt,
                a * bob_w * sin,
                sx[2] * kt * kt,
                sy[2] * kt * kt,
                a * bob_w * bob_w * cos,
            ];
            let sd = [p.noise_pos_m, p.noise_vel_mps, p.noise_acc_mps2];
            let mut e = Eta::zeros();
            for (i, v) in clean.iter().enumerate() {
                e[i] = v + sd[i / 3] * rng.normal();
            }
            t.push(tau);
            eta.push(e);
        }
        demos.push(Demonstration {
            name: format!("demo_{}", index + 1),
            t,
            eta,
        });
        drawn_all.push(drawn);
    }
    let per_demo = drawn_all
        .iter()
        .map(|d| {
            BTreeMap::from([
                ("step_length_m".to_string(), d.step_length_m),
                ("step_time_s".to_string(), d.step_time_s),
                ("bob_amplitude_m".to_string(), d.bob_amplitude_m),
                ("bob_phase_rad".to_string(), d.bob_phase_rad),
            ])
        })
        .collect();
    progress(cfg.count, cfg.count);
    Ok(DemoSet {
        source_robot: cfg.robot_name.clone(),
        step_time_s: big_t,
        support: Side::Right,
        demos,
        generator: Some(GeneratorInfo {
            method: METHOD.to_string(),
            seed: cfg.seed,
            parameters: cfg.parameters(),
            demos: per_demo,
            transforms: Vec::new(),
        }),
    })
}

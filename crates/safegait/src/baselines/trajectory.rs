//! The baselines' trajectories: the 9-D CoM state `eta(t)` (world frame) at any time
//! of the plan.

use crate::model::state::Eta;
use crate::plan::Trajectory;

/// The exact trajectory of the jerk-controlled triple integrator of the MPC baselines
/// (Brasseur et al. 2015, Section III): piecewise-constant jerk on a uniform grid, so the
/// position is a piecewise cubic, the velocity quadratic and the acceleration linear.
#[derive(Debug, Clone, PartialEq)]
pub struct PiecewiseJerk {
    dt: f64,
    /// States at the sampling times `k dt`, `k = 0..=n`.
    knots: Vec<Eta>,
    /// Jerk `[x, y, z]` held over `[k dt, (k+1) dt)`, `k = 0..n`.
    jerks: Vec<[f64; 3]>,
}

impl PiecewiseJerk {
    /// Integrate `jerks` from `initial` with sampling time `dt`.
    pub fn new(initial: Eta, dt: f64, jerks: Vec<[f64; 3]>) -> Self {
        let mut knots = Vec::with_capacity(jerks.len() + 1);
        knots.push(initial);
        for j in &jerks {
            let last = knots[knots.len() - 1];
            knots.push(advance(&last, j, dt));
        }
        PiecewiseJerk { dt, knots, jerks }
    }

    /// Sampling time (s).
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// States at the sampling times.
    pub fn knots(&self) -> &[Eta] {
        &self.knots
    }

    /// The jerk inputs (m/s^3).
    pub fn jerks(&self) -> &[[f64; 3]] {
        &self.jerks
    }
}

/// The triple integrator over `tau` seconds with constant jerk `j`.
fn advance(s: &Eta, j: &[f64; 3], tau: f64) -> Eta {
    let mut e = Eta::zeros();
    for a in 0..3 {
        let (c, v, acc) = (s[a], s[3 + a], s[6 + a]);
        e[a] = c + v * tau + acc * tau * tau / 2.0 + j[a] * tau * tau * tau / 6.0;
        e[3 + a] = v + acc * tau + j[a] * tau * tau / 2.0;
        e[6 + a] = acc + j[a] * tau;
    }
    e
}

impl Trajectory for PiecewiseJerk {
    fn duration(&self) -> f64 {
        self.dt * self.jerks.len() as f64
    }

    fn eval(&self, t: f64) -> Eta {
        let n = self.jerks.len();
        if n == 0 {
            return self.knots[0];
        }
        let t = t.clamp(0.0, self.duration());
        let k = ((t / self.dt).floor() as usize).min(n - 1);
        advance(&self.knots[k], &self.jerks[k], t - k as f64 * self.dt)
    }
}

/// A trajectory known at sample times (integrated numerically), interpolated in between:
/// cubic Hermite for position (with the velocities) and for velocity (with the
/// accelerations), linear for acceleration. At the sample times it returns the samples.
#[derive(Debug, Clone, PartialEq)]
pub struct SampledTrajectory {
    times: Vec<f64>,
    samples: Vec<Eta>,
}

impl SampledTrajectory {
    /// From increasing `times` and their `samples` (equal, non-zero lengths).
    ///
    /// # Panics
    /// If the lengths differ or are zero (a bug of the caller, not user input).
    pub fn new(times: Vec<f64>, samples: Vec<Eta>) -> Self {
        assert!(
            !times.is_empty() && times.len() == samples.len(),
            "SampledTrajectory needs as many samples as times"
        );
        SampledTrajectory { times, samples }
    }

    /// Sample times (s).
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// Samples.
    pub fn samples(&self) -> &[Eta] {
        &self.samples
    }
}

impl Trajectory for SampledTrajectory {
    fn duration(&self) -> f64 {
        self.times[self.times.len() - 1]
    }

    fn eval(&self, t: f64) -> Eta {
        let n = self.times.len();
        if n == 1 || t <= self.times[0] {
            return self.samples[0];
        }
        if t >= self.times[n - 1] {
            return self.samples[n - 1];
        }
        // First index with time > t.
        let k = self.times.partition_point(|&s| s <= t).clamp(1, n - 1);
        let (t0, t1) = (self.times[k - 1], self.times[k]);
        let (e0, e1) = (&self.samples[k - 1], &self.samples[k]);
        let h = t1 - t0;
        let s = (t - t0) / h;
        let (h00, h10, h01, h11) = (
            2.0 * s * s * s - 3.0 * s * s + 1.0,
            s * s * s - 2.0 * s * s + s,
            -2.0 * s * s * s + 3.0 * s * s,
            s * s * s - s * s,
        );
        let mut e = Eta::zeros();
        for a in 0..3 {
            e[a] = h00 * e0[a] + h10 * h * e0[3 + a] + h01 * e1[a] + h11 * h * e1[3 + a];
            e[3 + a] =
                h00 * e0[3 + a] + h10 * h * e0[6 + a] + h01 * e1[3 + a] + h11 * h * e1[6 + a];
            e[6 + a] = (1.0 - s) * e0[6 + a] + s * e1[6 + a];
        }
        e
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn piecewise_jerk_is_continuous_and_integrates_the_jerk() {
        let mut s0 = Eta::zeros();
        s0[0] = 0.1;
        s0[3] = 0.2;
        s0[8] = -0.3;
        let jerks = vec![[1.0, -2.0, 0.5], [-3.0, 0.0, 1.0], [0.5, 4.0, -1.0]];
        let tr = PiecewiseJerk::new(s0, 0.1, jerks);
        // Continuity at the knots (left and right limits agree).
        for k in 1..3 {
            let t = 0.1 * k as f64;
            let l = tr.eval(t - 1e-12);
            let r = tr.eval(t + 1e-12);
            for i in 0..9 {
                assert!((l[i] - r[i]).abs() < 1e-9, "k={k} i={i}");
            }
        }
        // Finite differences: velocity is the derivative of position, acceleration of velocity.
        let h = 1e-6;
        for &t in &[0.03, 0.15, 0.27] {
            let (a, b, c) = (tr.eval(t - h), tr.eval(t), tr.eval(t + h));
            for ax in 0..3 {
                assert!(((c[ax] - a[ax]) / (2.0 * h) - b[3 + ax]).abs() < 1e-6);
                assert!(((c[3 + ax] - a[3 + ax]) / (2.0 * h) - b[6 + ax]).abs() < 1e-6);
            }
        }
        assert!((tr.duration() - 0.3).abs() < 1e-15);
    }

    #[test]
    fn sampled_trajectory_reproduces_a_cubic() {
        // c(t) = t^3: Hermite interpolation of position with exact velocities is exact.
        let times: Vec<f64> = (0..=10).map(|k| 0.1 * k as f64).collect();
        let samples: Vec<Eta> = times
            .iter()
            .map(|&t| {
                let mut e = Eta::zeros();
                e[0] = t * t * t;
                e[3] = 3.0 * t * t;
                e[6] = 6.0 * t;
                e
            })
            .collect();
        let tr = SampledTrajectory::new(times, samples);
        for &t in &[0.05, 0.333, 0.91] {
            let e = tr.eval(t);
            assert!((e[0] - t * t * t).abs() < 1e-12);
            assert!((e[6] - 6.0 * t).abs() < 1e-12);
        }
        assert_eq!(tr.eval(-1.0)[0], 0.0);
        assert!((tr.eval(5.0)[0] - 1.0).abs() < 1e-12);
    }
}

//! Capture-region offsets: zero-step (eqs. 3-4, 12), one-step (eqs. 5-6, 16-17) and N-step
//! (Remark 1; Koolen et al. 2012, "Capturability-based analysis and control of legged
//! locomotion, Part 1").
//!
//! For a rectangular foot `[r_lo, r_hi]` and step bounds `[l_lo, l_hi]` the N-step capture
//! region relative to the support foothold is `[r_lo + s_lo, r_hi + s_hi]` with
//! `s = l * sum_{i=1..N} e^{-omega (tau + (i-1) T)}`: the first step lands after `tau`, every
//! further one a step duration `T` later. The paper's one-step offsets (17) are `N = 1`,
//! `tau = T`; Koolen's `d_N = r_max + l_max sum_{i=1..N} e^{-i omega dt}` is `tau = T = dt`.
//! With a varying height omega is only known to lie in `[omega_lo, omega_hi]` (eq. 10), so
//! the region is the intersection over both extremes (eq. 13-15): `s_lo` takes the larger
//! and `s_hi` the smaller of the two values (eq. 17).

use crate::model::robot::Interval;

/// `sum_{i=1..n} e^{-omega (tau + (i-1) step_time)}`.
pub fn decay_sum(omega: f64, n_steps: usize, tau: f64, step_time: f64) -> f64 {
    (0..n_steps)
        .map(|i| (-omega * (tau + i as f64 * step_time)).exp())
        .sum()
}

/// The offsets `[s_lo, s_hi]` of eq. (17), generalised to `n_steps` steps with the first
/// touchdown after `tau` seconds. `n_steps = 0` gives `[0, 0]` (the zero-step region).
pub fn step_offsets(
    l: Interval,
    omega: Interval,
    n_steps: usize,
    tau: f64,
    step_time: f64,
) -> Interval {
    let s_wlo = decay_sum(omega.min, n_steps, tau, step_time);
    let s_whi = decay_sum(omega.max, n_steps, tau, step_time);
    Interval::new(
        (l.min * s_wlo).max(l.min * s_whi),
        (l.max * s_wlo).min(l.max * s_whi),
    )
}

/// The N-step capture region of one axis, relative to the support foothold:
/// `[r_lo + s_lo, r_hi + s_hi]`.
pub fn capture_region(
    foot: Interval,
    l: Interval,
    omega: Interval,
    n_steps: usize,
    tau: f64,
    step_time: f64,
) -> Interval {
    let s = step_offsets(l, omega, n_steps, tau, step_time);
    Interval::new(foot.min + s.min, foot.max + s.max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_step_offsets_are_eq_17() {
        let l = Interval::new(0.18, 0.30);
        let w = Interval::new(3.4, 5.1);
        let t = 0.7;
        let s = step_offsets(l, w, 1, t, t);
        let lo = (0.18 * (-3.4f64 * t).exp()).max(0.18 * (-5.1f64 * t).exp());
        let hi = (0.30 * (-3.4f64 * t).exp()).min(0.30 * (-5.1f64 * t).exp());
        assert_eq!(s, Interval::new(lo, hi));
        // r_hi + s_hi = 0.088 m for Walker2 (docs/method.md section 3).
        assert!((0.08 + s.max - 0.0884).abs() < 1e-3, "{}", 0.08 + s.max);
    }

    #[test]
    fn zero_step_is_the_foot() {
        let f = Interval::new(-0.11, 0.15);
        let r = capture_region(
            f,
            Interval::new(-0.15, 0.35),
            Interval::new(3.4, 5.1),
            0,
            0.3,
            0.7,
        );
        assert_eq!(r, f);
    }

    #[test]
    fn n_step_matches_koolen_closed_form_and_grows() {
        // d_N = r_max + l_max sum_{i=1..N} e^{-i omega dt}, here with a single omega.
        let w = Interval::new(4.0, 4.0);
        let l = Interval::new(-0.2, 0.4);
        let dt = 0.5;
        let mut prev = 0.0;
        for n in 1..6 {
            let r = capture_region(Interval::new(-0.1, 0.1), l, w, n, dt, dt);
            let closed: f64 =
                0.1 + 0.4 * (1..=n).map(|i| (-(i as f64) * 4.0 * dt).exp()).sum::<f64>();
            assert!((r.max - closed).abs() < 1e-15);
            assert!(r.max > prev);
            prev = r.max;
        }
    }

    #[test]
    fn time_to_touchdown_region_widens_towards_touchdown() {
        let l = Interval::new(0.18, 0.30);
        let w = Interval::new(3.4, 5.1);
        let early = step_offsets(l, w, 1, 0.5, 0.7);
        let late = step_offsets(l, w, 1, 0.01, 0.7);
        assert!(late.max > early.max && late.min > early.min);
        let at = step_offsets(l, w, 1, 0.0, 0.7);
        assert_eq!(at, l);
    }
}

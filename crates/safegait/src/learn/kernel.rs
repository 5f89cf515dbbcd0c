//! The Gaussian kernel `k(t, s) = exp(-h (t - s)^2)` of Section VII-A and its derivative
//! blocks (docs/method.md section 5).
//!
//! `eta` stacks position, velocity and acceleration, so the kernel between two trajectory
//! points is the 9x9 block `[d^a/dt^a d^b/ds^b k(t, s)]_{a,b in {0,1,2}} (x) I_3`. With
//! `u = t - s` and `f(u) = exp(-h u^2)` we have `d/ds = -d/du`, hence
//! `d^a/dt^a d^b/ds^b k = (-1)^b f^{(a+b)}(u)`; the derivatives of `f` are Hermite
//! polynomials times `f`. These analytic blocks are exact and keep the Gram matrix positive
//! semi-definite, which finite differences would not.

/// The Gaussian kernel with width parameter `h` (1/s^2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GaussianKernel {
    /// `h` in `exp(-h (t-s)^2)`; the paper uses 14.
    pub h: f64,
}

impl GaussianKernel {
    /// A kernel with the given `h`.
    pub fn new(h: f64) -> Self {
        Self { h }
    }

    /// `f^{(n)}(u)` for `n = 0..=4`, with `f(u) = exp(-h u^2)`.
    pub fn derivatives(&self, u: f64) -> [f64; 5] {
        let h = self.h;
        let f = (-h * u * u).exp();
        let u2 = u * u;
        [
            f,
            -2.0 * h * u * f,
            (4.0 * h * h * u2 - 2.0 * h) * f,
            (-8.0 * h * h * h * u2 * u + 12.0 * h * h * u) * f,
            (16.0 * h.powi(4) * u2 * u2 - 48.0 * h.powi(3) * u2 + 12.0 * h * h) * f,
        ]
    }

    /// The 3x3 derivative block `B[a][b] = d^a/dt^a d^b/ds^b k(t, s)`, `a, b in {0, 1, 2}`.
    pub fn block(&self, t: f64, s: f64) -> [[f64; 3]; 3] {
        let d = self.derivatives(t - s);
        let mut b = [[0.0; 3]; 3];
        for (a, row) in b.iter_mut().enumerate() {
            for (bb, v) in row.iter_mut().enumerate() {
                let sign = if bb % 2 == 1 { -1.0 } else { 1.0 };
                *v = sign * d[a + bb];
            }
        }
        b
    }

    /// The full 9x9 block of eq. (34), `block (x) I_3`, in the `eta` ordering.
    pub fn block9(&self, t: f64, s: f64) -> crate::model::state::Mat9 {
        let b = self.block(t, s);
        crate::model::state::Mat9::from_fn(
            |i, j| if i % 3 == j % 3 { b[i / 3][j / 3] } else { 0.0 },
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;

    #[test]
    fn derivative_blocks_match_finite_differences() {
        let k = GaussianKernel::new(14.0);
        let e = 1e-4;
        for &(t, s) in &[(0.3, 0.1), (0.0, 0.7), (1.2, 1.15), (0.5, 0.5)] {
            let b = k.block(t, s);
            let kf = |t: f64, s: f64| (-14.0 * (t - s) * (t - s)).exp();
            // Each derivative order by central differences of the next-lower analytic entry.
            for a in 0..3 {
                for bb in 0..3 {
                    let fd = if a > 0 {
                        (k.block(t + e, s)[a - 1][bb] - k.block(t - e, s)[a - 1][bb]) / (2.0 * e)
                    } else if bb > 0 {
                        (k.block(t, s + e)[a][bb - 1] - k.block(t, s - e)[a][bb - 1]) / (2.0 * e)
                    } else {
                        kf(t, s)
                    };
                    let tol = 1e-5 * (1.0 + b[a][bb].abs());
                    assert!(
                        (b[a][bb] - fd).abs() < tol,
                        "a={a} b={bb} t={t} s={s}: {} vs {fd}",
                        b[a][bb]
                    );
                }
            }
        }
    }

    #[test]
    fn gram_matrix_is_positive_semidefinite_and_symmetric() {
        let k = GaussianKernel::new(14.0);
        let times: Vec<f64> = (0..30).map(|i| i as f64 * 0.05).collect();
        let n = times.len() * 3;
        let g = DMatrix::from_fn(n, n, |i, j| {
            k.block(times[i / 3], times[j / 3])[i % 3][j % 3]
        });
        assert!((&g - g.transpose()).amax() < 1e-9 * g.amax());
        let eig = g.symmetric_eigen();
        let min = eig.eigenvalues.min();
        assert!(min > -1e-9 * eig.eigenvalues.max(), "min eigenvalue {min}");
    }

    #[test]
    fn block9_is_kronecker_with_identity() {
        let k = GaussianKernel::new(3.0);
        let b = k.block(0.2, 0.6);
        let b9 = k.block9(0.2, 0.6);
        assert_eq!(b9[(3, 6)], b[1][2]);
        assert_eq!(b9[(4, 7)], b[1][2]);
        assert_eq!(b9[(3, 7)], 0.0);
    }
}

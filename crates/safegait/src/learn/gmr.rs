//! Gaussian mixture regression (GMR): the GMM of eq. (29) conditioned on its input
//! coordinates (time, for the paper), giving the reference mean and covariance of the CoM
//! state that KMP imitates (Section V-B).
//!
//! Splitting each component into input (`i`) and output (`o`) blocks,
//!
//! ```text
//! h_m(x)  = pi_m N(x | mu_i,m, S_ii,m) / sum_l pi_l N(x | mu_i,l, S_ii,l)
//! mu_m(x) = mu_o,m + S_oi,m S_ii,m^-1 (x - mu_i,m)
//! S_m     = S_oo,m - S_oi,m S_ii,m^-1 S_io,m
//! mu(x)   = sum_m h_m mu_m(x)
//! S(x)    = sum_m h_m (S_m + mu_m mu_m^T) - mu mu^T
//!         = sum_m h_m (S_m + (mu_m - mu)(mu_m - mu)^T)
//! ```
//!
//! The covariance is the moment-matched single Gaussian of the conditional mixture. It is
//! evaluated in the second, centred form, which is the same quantity but cannot cancel
//! catastrophically (or overflow) when the means are large.
//!
//! # Numerical design (and why)
//!
//! * The weights `h_m` are computed from log-densities with log-sum-exp: far outside the
//!   demonstrated time range every density underflows, and the ratio `0 / 0` would be NaN.
//!   In log space the component that is nearest (relative to its own spread) wins. If even the
//!   exponents overflow, the nearest component in Mahalanobis distance takes all the weight.
//! * Everything that depends only on the mixture (Cholesky factors of the input blocks,
//!   regression matrices, conditional covariances) is computed once in [`Gmr::new`], so a
//!   query costs only a few small triangular solves and products.
//! * Conditional covariances are exactly symmetric by construction and are projected onto
//!   the positive semi-definite cone should rounding make them indefinite; the returned
//!   covariance is a positively weighted sum of such matrices and rank-one terms, and is
//!   symmetrised once more.
//! * Components with prior zero (dropped during EM) take no part.

use nalgebra::{DMatrix, DVector, SymmetricEigen};

use crate::learn::LearnError;
use crate::learn::gmm::{
    Gmm, cholesky_lower, normalise_log_weights, scaled_norm, solve_lower_in_place,
};

/// One mixture component, prepared for conditioning (all matrices row-major).
#[derive(Debug, Clone, PartialEq)]
struct GmrComponent {
    /// Index of the component in the source [`Gmm`].
    index: usize,
    prior: f64,
    /// `ln pi_m - ln det S_ii,m / 2` (the `2 pi` term cancels in `h_m`).
    log_weight: f64,
    /// Input mean `mu_i,m` (length `input_dims`).
    mu_i: Vec<f64>,
    /// Lower Cholesky factor of `S_ii,m` (the input precision is `L^-T L^-1`).
    chol_i: Vec<f64>,
    /// Output mean `mu_o,m` (length `output_dims`).
    mu_o: Vec<f64>,
    /// Regression matrix `S_oi,m S_ii,m^-1` (`output_dims x input_dims`).
    regression: Vec<f64>,
    /// Conditional covariance `S_oo,m - S_oi,m S_ii,m^-1 S_io,m` (`output_dims^2`).
    cond_cov: Vec<f64>,
}

/// A [`Gmm`] prepared for regression on its first `input_dims` coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct Gmr {
    input_dims: usize,
    output_dims: usize,
    /// Number of components of the source mixture (including dropped ones).
    source_components: usize,
    components: Vec<GmrComponent>,
}

impl Gmr {
    /// Prepares `gmm` for conditioning on its first `input_dims` coordinates (1 = time); the
    /// remaining coordinates are the outputs.
    ///
    /// # Errors
    /// * [`LearnError::Unusable`] if the mixture is empty or inconsistent (lengths, shapes,
    ///   negative priors, all priors zero) or `input_dims` is not in `1..gmm.dim()`;
    /// * [`LearnError::NonFinite`] for a non-finite prior, mean or covariance entry;
    /// * [`LearnError::NotPositiveDefinite`] if the input block of a component's covariance
    ///   is not positive definite.
    pub fn new(gmm: &Gmm, input_dims: usize) -> Result<Self, LearnError> {
        let k = gmm.priors.len();
        if k == 0 {
            return Err(LearnError::Unusable(
                "GMR needs a mixture with at least one component".into(),
            ));
        }
        if gmm.means.len() != k || gmm.covariances.len() != k {
            return Err(LearnError::Unusable(format!(
                "GMM has {k} priors but {} means and {} covariances",
                gmm.means.len(),
                gmm.covariances.len()
            )));
        }
        let d = gmm.dim();
        if input_dims == 0 || input_dims >= d {
            return Err(LearnError::Unusable(format!(
                "GMR input_dims must be in 1..{d} for a {d}-D mixture, got {input_dims}"
            )));
        }
        let (di, dout) = (input_dims, d - input_dims);
        for c in 0..k {
            let (p, mean, cov) = (gmm.priors[c], &gmm.means[c], &gmm.covariances[c]);
            if mean.len() != d || cov.shape() != (d, d) {
                return Err(LearnError::Unusable(format!(
                    "GMM component {c} does not have dimension {d}"
                )));
            }
            if !p.is_finite() || mean.iter().chain(cov.iter()).any(|v| !v.is_finite()) {
                return Err(LearnError::NonFinite {
                    what: format!("GMM component {c}"),
                });
            }
            if p < 0.0 {
                return Err(LearnError::Unusable(format!(
                    "GMM component {c} has negative prior {p}"
                )));
            }
        }
        if gmm.priors.iter().sum::<f64>() <= 0.0 {
            return Err(LearnError::Unusable("all GMM priors are zero".into()));
        }

        let mut components = Vec::new();
        for c in 0..k {
            let prior = gmm.priors[c];
            if prior == 0.0 {
                continue;
            }
            let (mean, cov) = (&gmm.means[c], &gmm.covariances[c]);
            let s = |i: usize, j: usize| 0.5 * (cov[(i, j)] + cov[(j, i)]);
            let mut s_ii = vec![0.0; di * di];
            for i in 0..di {
                for j in 0..di {
                    s_ii[i * di + j] = s(i, j);
                }
            }
            let mut chol_i = vec![0.0; di * di];
            let logdet = cholesky_lower(&s_ii, di, &mut chol_i).ok_or_else(|| {
                LearnError::NotPositiveDefinite {
                    what: format!("input block of the covariance of GMM component {c}"),
                }
            })?;
            // B = L^-1 S_io (di x dout, column by column), A^T = L^-T B.
            let mut b = vec![0.0; di * dout];
            let mut regression = vec![0.0; dout * di];
            let mut col = vec![0.0; di];
            for o in 0..dout {
                for (i, v) in col.iter_mut().enumerate() {
                    *v = s(i, di + o);
                }
                solve_lower_in_place(&chol_i, di, &mut col);
                for i in 0..di {
                    b[i * dout + o] = col[i];
                }
                solve_upper_transposed_in_place(&chol_i, di, &mut col);
                regression[o * di..(o + 1) * di].copy_from_slice(&col);
            }
            // S_oo - B^T B: each entry and its mirror use the same products in the same
            // order, so the result is exactly symmetric.
            let mut cond_cov = vec![0.0; dout * dout];
            for p in 0..dout {
                for q in 0..dout {
                    let mut v = s(di + p, di + q);
                    for i in 0..di {
                        v -= b[i * dout + p] * b[i * dout + q];
                    }
                    cond_cov[p * dout + q] = v;
                }
            }
            project_psd(&mut cond_cov, dout);
            components.push(GmrComponent {
                index: c,
                prior,
                log_weight: prior.ln() - 0.5 * logdet,
                mu_i: mean.iter().take(di).copied().collect(),
                chol_i,
                mu_o: mean.iter().skip(di).copied().collect(),
                regression,
                cond_cov,
            });
        }
        Ok(Gmr {
            input_dims: di,
            output_dims: dout,
            source_components: k,
            components,
        })
    }

    /// Number of input coordinates.
    pub fn input_dims(&self) -> usize {
        self.input_dims
    }

    /// Number of output coordinates (`gmm.dim() - input_dims`).
    pub fn output_dims(&self) -> usize {
        self.output_dims
    }

    /// Conditional mean and covariance of the outputs given `input`: the moment-matched
    /// Gaussian of the conditional mixture (see the module documentation). The covariance
    /// is symmetric positive semi-definite. Both stay finite for finite inputs far outside
    /// the data (the nearest component wins); a NaN input gives NaN outputs.
    ///
    /// # Panics
    /// If `input.len() != self.input_dims()`. See [`Gmr::try_predict`] for a checked form.
    pub fn predict(&self, input: &[f64]) -> (DVector<f64>, DMatrix<f64>) {
        assert_eq!(
            input.len(),
            self.input_dims,
            "Gmr::predict: expected {} input coordinates, got {}",
            self.input_dims,
            input.len()
        );
        let (di, dout, m) = (self.input_dims, self.output_dims, self.components.len());
        let h = self.component_weights(input);
        if h.iter().any(|v| v.is_nan()) {
            return (
                DVector::from_element(dout, f64::NAN),
                DMatrix::from_element(dout, dout, f64::NAN),
            );
        }

        // Conditional means mu_m(x) of the components.
        let mut means = vec![0.0; m * dout];
        let mut diff = vec![0.0; di];
        for (c, comp) in self.components.iter().enumerate() {
            for ((dv, &x), &mu) in diff.iter_mut().zip(input).zip(&comp.mu_i) {
                *dv = x - mu;
            }
            for o in 0..dout {
                let row = &comp.regression[o * di..(o + 1) * di];
                let lin: f64 = row.iter().zip(&diff).map(|(a, b)| a * b).sum();
                means[c * dout + o] = comp.mu_o[o] + lin;
            }
        }
        // mu = mu_ref + sum_m h_m (mu_m - mu_ref) around the heaviest component's mean: the
        // same value, but an output on which all components agree (e.g. a constant CoM
        // height) comes out exactly, even though the h_m sum to one only up to rounding.
        let heaviest = (0..m).fold(0, |b, c| if h[c] > h[b] { c } else { b });
        let reference = &means[heaviest * dout..(heaviest + 1) * dout];
        let mut mean = reference.to_vec();
        for (c, &hc) in h.iter().enumerate() {
            if hc > 0.0 && c != heaviest {
                let cm = &means[c * dout..(c + 1) * dout];
                for ((mv, &x), &r) in mean.iter_mut().zip(cm).zip(reference) {
                    *mv += hc * (x - r);
                }
            }
        }
        let mut cov = vec![0.0; dout * dout];
        let mut v = vec![0.0; dout];
        for (c, comp) in self.components.iter().enumerate() {
            let hc = h[c];
            if hc <= 0.0 {
                continue;
            }
            // sqrt(h) (mu_m - mu): the rank-one term cannot overflow before the true
            // value does.
            let sh = hc.sqrt();
            for ((vv, &cm), &mv) in v
                .iter_mut()
                .zip(&means[c * dout..(c + 1) * dout])
                .zip(&mean)
            {
                *vv = sh * (cm - mv);
            }
            for p in 0..dout {
                for q in 0..dout {
                    cov[p * dout + q] += hc * comp.cond_cov[p * dout + q] + v[p] * v[q];
                }
            }
        }
        let mut out = DMatrix::from_row_slice(dout, dout, &cov);
        symmetrise(&mut out);
        (DVector::from_vec(mean), out)
    }

    /// [`Gmr::predict`] with the input checked instead of asserted.
    ///
    /// # Errors
    /// [`LearnError::Unusable`] for a wrong number of input coordinates,
    /// [`LearnError::NonFinite`] for a non-finite input.
    pub fn try_predict(&self, input: &[f64]) -> Result<(DVector<f64>, DMatrix<f64>), LearnError> {
        if input.len() != self.input_dims {
            return Err(LearnError::Unusable(format!(
                "GMR query has {} input coordinates, expected {}",
                input.len(),
                self.input_dims
            )));
        }
        if input.iter().any(|v| !v.is_finite()) {
            return Err(LearnError::NonFinite {
                what: "GMR query".into(),
            });
        }
        Ok(self.predict(input))
    }

    /// The weights `h_m(input)` per component of the source mixture (zero for dropped
    /// components), computed as in [`Gmr::predict`].
    ///
    /// # Panics
    /// If `input.len() != self.input_dims()`.
    pub fn weights(&self, input: &[f64]) -> Vec<f64> {
        assert_eq!(
            input.len(),
            self.input_dims,
            "Gmr::weights: expected {} input coordinates, got {}",
            self.input_dims,
            input.len()
        );
        let mut out = vec![0.0; self.source_components];
        for (comp, hc) in self.components.iter().zip(self.component_weights(input)) {
            out[comp.index] = hc;
        }
        out
    }

    /// `h_m(input)` of the live components, from log-space weights
    /// `ln pi_m + ln N(input | mu_i,m, S_ii,m)` (up to a common constant).
    fn component_weights(&self, input: &[f64]) -> Vec<f64> {
        let (di, m) = (self.input_dims, self.components.len());
        let (mut logw, mut dist, mut priors) = (vec![0.0; m], vec![0.0; m], vec![0.0; m]);
        let mut z = vec![0.0; di];
        for (c, comp) in self.components.iter().enumerate() {
            for ((zv, &x), &mu) in z.iter_mut().zip(input).zip(&comp.mu_i) {
                *zv = x - mu;
            }
            solve_lower_in_place(&comp.chol_i, di, &mut z);
            logw[c] = comp.log_weight - 0.5 * z.iter().map(|v| v * v).sum::<f64>();
            dist[c] = scaled_norm(&z);
            priors[c] = comp.prior;
        }
        let mut h = vec![0.0; m];
        normalise_log_weights(&logw, &dist, &priors, &mut h);
        h
    }
}

/// Solves `L^T x = v` in place for the row-major lower factor `l`.
fn solve_upper_transposed_in_place(l: &[f64], d: usize, v: &mut [f64]) {
    for i in (0..d).rev() {
        let mut s = v[i];
        for j in i + 1..d {
            s -= l[j * d + i] * v[j];
        }
        v[i] = s / l[i * d + i];
    }
}

/// `(A + A^T) / 2` in place.
fn symmetrise(a: &mut DMatrix<f64>) {
    let n = a.nrows();
    for i in 0..n {
        for j in 0..i {
            let v = 0.5 * (a[(i, j)] + a[(j, i)]);
            a[(i, j)] = v;
            a[(j, i)] = v;
        }
    }
}

/// Makes the symmetric row-major `a` positive semi-definite: untouched if it already factors
/// (the usual case, as a Schur complement of a regularised covariance is at least the
/// output ridge), otherwise negative eigenvalues are clipped to zero.
fn project_psd(a: &mut [f64], d: usize) {
    let mut l = vec![0.0; d * d];
    if cholesky_lower(a, d, &mut l).is_some() {
        return;
    }
    let eig = SymmetricEigen::new(DMatrix::from_row_slice(d, d, a));
    let clipped = eig.eigenvalues.map(|v| v.max(0.0));
    let v = &eig.eigenvectors;
    let mut r = v * DMatrix::from_diagonal(&clipped) * v.transpose();
    symmetrise(&mut r);
    for i in 0..d {
        for j in 0..d {
            a[i * d + j] = r[(i, j)];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn psd_projection_clips_negative_eigenvalues() {
        let mut a = vec![1.0, 2.0, 2.0, 1.0]; // eigenvalues 3 and -1
        project_psd(&mut a, 2);
        let e = SymmetricEigen::new(DMatrix::from_row_slice(2, 2, &a)).eigenvalues;
        assert!(e.min() > -1e-12, "{e}");
        assert!((e.max() - 3.0).abs() < 1e-12);
        assert_eq!(a[1], a[2]);
        let mut good = vec![2.0, 0.5, 0.5, 1.0];
        project_psd(&mut good, 2);
        assert_eq!(good, vec![2.0, 0.5, 0.5, 1.0]);
    }

    #[test]
    fn transposed_solve_inverts_the_factor() {
        let l = [2.0, 0.0, 1.0, 3.0];
        let mut v = [4.0, 6.0];
        solve_upper_transposed_in_place(&l, 2, &mut v);
        // L^T = [[2, 1], [0, 3]]: x1 = 2, x0 = (4 - 2) / 2 = 1.
        assert_eq!(v, [1.0, 2.0]);
    }
}

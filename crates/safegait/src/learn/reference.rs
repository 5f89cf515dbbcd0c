//! The probabilistic reference trajectory `D_r = {t_n, mu_n, Sigma_n}` that GMR retrieves
//! from the demonstrations (Section V-B) and that KMP imitates.

use crate::model::state::{Eta, Mat9, mirror_cov, mirror_eta};

/// Means and covariances of `eta` at the reference times.
#[derive(Debug, Clone, PartialEq)]
pub struct Reference {
    /// Reference times `t_n` (s), increasing.
    pub t: Vec<f64>,
    /// GMR means `mu_n`.
    pub mean: Vec<Eta>,
    /// GMR covariances `Sigma_n` (symmetric positive definite).
    pub cov: Vec<Mat9>,
}

impl Reference {
    /// Number of reference points.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// True if there are no points.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// The reference mirrored in y (for the other support side).
    pub fn mirrored(&self) -> Reference {
        Reference {
            t: self.t.clone(),
            mean: self.mean.iter().map(mirror_eta).collect(),
            cov: self.cov.iter().map(mirror_cov).collect(),
        }
    }
}

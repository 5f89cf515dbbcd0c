//! Gaussian mixture model (GMM) of the joint demonstration data, fitted by
//! expectation-maximisation (EM): eq. (29) of the paper.
//!
//! Section V-B models the demonstrations as samples of the joint `(t, eta)`, with `t` the
//! time and `eta` the 9-D centre-of-mass state, and fits
//!
//! ```text
//! p(t, eta) = sum_m pi_m N([t; eta] | mu_m, Sigma_m)                         (29)
//! ```
//!
//! Gaussian mixture regression ([`crate::learn::gmr`]) then conditions this joint density on
//! time to obtain the reference trajectory (mean and covariance) that KMP imitates.
//!
//! # Numerical design (and why)
//!
//! * **E-step in log space.** With 10-D data and tight components the densities
//!   `N(x | mu_m, Sigma_m)` underflow for samples a few standard deviations away; the
//!   responsibilities are therefore computed from log-densities with log-sum-exp, so a sample
//!   far from every component is still assigned (to the nearest one) instead of producing
//!   `0 / 0`.
//! * **Cholesky everywhere.** Each covariance is factored once per iteration; the Mahalanobis
//!   distance comes from a triangular solve and the log-determinant from the factor's
//!   diagonal. No covariance is ever inverted explicitly.
//! * **Regularisation in every M-step.** The diagonal of each covariance gets
//!   `regularization * var_d + VARIANCE_FLOOR`, where `var_d` is the (biased) variance of
//!   coordinate `d` over the whole data set. Relative regularisation keeps the ridge
//!   meaningful whatever the units of each coordinate (seconds, metres, metres per second);
//!   the absolute floor keeps a constant coordinate (e.g. a constant CoM height) positive
//!   definite. Should a factorisation still fail, the ridge is raised tenfold a few times
//!   before [`LearnError::NotPositiveDefinite`] is returned. (With the ridge the M-step no
//!   longer maximises the likelihood exactly, so EM's monotonicity holds only up to an
//!   effect of the order of the ridge; in the tests the log-likelihood never decreases
//!   beyond rounding.)
//! * **Empty components are dropped, not re-seeded.** A component whose total responsibility
//!   falls below [`MIN_COMPONENT_WEIGHT`] effective samples gets prior zero and keeps its last
//!   (finite, positive definite) mean and covariance; it takes no part in later E-steps, in
//!   [`Gmm::log_pdf`] or in regression. Dropping (rather than re-seeding) removes less than
//!   `MIN_COMPONENT_WEIGHT` samples' worth of mass, so EM stays monotone, and the result does
//!   not depend on a restart heuristic. [`FitTrace::dropped`] lists them. (During
//!   initialisation, an empty bin or cluster instead starts from the moments of all data.)
//! * **Exact centring.** The data are shifted by their per-coordinate mean before fitting,
//!   which keeps the sums well conditioned. A coordinate that is exactly constant (e.g. the
//!   CoM height, vertical velocity and acceleration of a constant-height walk) is left out of
//!   EM altogether: EM on it would give exactly its value as every mean, exactly
//!   `VARIANCE_FLOOR` as variance and exactly zero correlation, and it would add the same
//!   constant to every log-density. These are re-inserted in the result (and the constant
//!   in the log-likelihood), so the model is the same while EM works on fewer coordinates.
//! * **Determinism.** All loops run in a fixed order, no threads are used, sums are formed
//!   with a fixed association, no kernel depends on run-time CPU features, and the only
//!   randomness (k-means++ seeding) comes from the project's seeded [`Rng`]. Identical data
//!   and configuration give identical bits (on a given platform's `exp`/`ln`).
//! * **Speed.** The data are stored coordinate-major and processed in chunks of samples
//!   that stay in the L1 cache, so the inner loops run over contiguous memory, vectorise,
//!   and allocate nothing. `exp` is skipped where its result would underflow, and samples
//!   whose responsibility for a component is exactly zero (most of them, for time-local
//!   components) are compacted away before that component's M-step sums — both exact.

use nalgebra::{DMatrix, DVector};

use crate::learn::LearnError;
use crate::util::rng::Rng;

/// Absolute variance added to every covariance diagonal (in squared data units), on top of
/// the relative [`GmmConfig::regularization`]. Keeps constant coordinates positive definite.
pub const VARIANCE_FLOOR: f64 = 1e-12;

/// A component whose total responsibility (effective number of samples) falls below this
/// is dropped: its prior becomes zero (see the module documentation).
pub const MIN_COMPONENT_WEIGHT: f64 = 1e-8;

/// `ln(2 pi)`.
const LN_2PI: f64 = 1.837_877_066_409_345_3;

/// Lloyd iterations after k-means++ seeding.
const KMEANS_MAX_ITERATIONS: usize = 100;

/// How many times the ridge is raised tenfold when a covariance does not factor.
const JITTER_RETRIES: i32 = 8;

/// How EM is initialised.
#[derive(Debug, Clone, PartialEq)]
pub enum GmmInit {
    /// Split the samples into `components` bins of equal width in the first coordinate
    /// (time), as Calinon's `init_GMM_timeBased`, and start from each bin's moments.
    /// Deterministic. If a bin would get fewer than two samples (irregular or constant time
    /// stamps), the samples are instead split into bins of equal count by time rank.
    TimeSplit,
    /// k-means++ seeding (on coordinates standardised by their standard deviation) followed
    /// by Lloyd iterations; the clusters' moments start EM. Deterministic given `seed`.
    KMeansPlusPlus {
        /// Seed of the project's [`Rng`].
        seed: u64,
    },
}

/// Hyper-parameters of the EM fit of eq. (29).
#[derive(Debug, Clone, PartialEq)]
pub struct GmmConfig {
    /// Number of mixture components `M` (default 8).
    pub components: usize,
    /// Maximum number of EM iterations (M-steps) after initialisation (default 500).
    pub max_iterations: usize,
    /// EM stops when the mean log-likelihood changes by at most `tolerance * |previous|`
    /// between iterations (default `1e-10`).
    pub tolerance: f64,
    /// Ridge added to each covariance diagonal, relative to that coordinate's data variance
    /// (default `1e-6`); [`VARIANCE_FLOOR`] is added on top.
    pub regularization: f64,
    /// Initialisation (default [`GmmInit::TimeSplit`]).
    pub init: GmmInit,
}

impl Default for GmmConfig {
    fn default() -> Self {
        Self {
            components: 8,
            max_iterations: 500,
            tolerance: 1e-10,
            regularization: 1e-6,
            init: GmmInit::TimeSplit,
        }
    }
}

/// A fitted Gaussian mixture, eq. (29).
#[derive(Debug, Clone, PartialEq)]
pub struct Gmm {
    /// Mixing weights `pi_m`; they sum to one. A dropped component has prior zero.
    pub priors: Vec<f64>,
    /// Component means `mu_m` (length `dim()`).
    pub means: Vec<DVector<f64>>,
    /// Component covariances `Sigma_m` (`dim() x dim()`, symmetric positive definite,
    /// regularised).
    pub covariances: Vec<DMatrix<f64>>,
    /// Mean log-likelihood per sample of the returned parameters on the training data.
    pub log_likelihood: f64,
    /// Number of EM iterations (M-steps) performed after initialisation.
    pub iterations: usize,
}

/// Diagnostics of an EM run, returned by [`Gmm::fit_traced`].
#[derive(Debug, Clone, PartialEq)]
pub struct FitTrace {
    /// Mean log-likelihood per sample of the initial parameters and after every M-step
    /// (`iterations + 1` entries); the last entry is [`Gmm::log_likelihood`]. EM makes this
    /// non-decreasing (up to rounding and the small effect of the regularisation ridge).
    pub log_likelihoods: Vec<f64>,
    /// Whether the tolerance was met (otherwise `max_iterations` was reached).
    pub converged: bool,
    /// Components dropped because they lost all responsibility, in the order dropped.
    pub dropped: Vec<usize>,
}

impl Gmm {
    /// Fits eq. (29) to `data` (`N` samples as rows, `D` coordinates as columns; for the
    /// paper the first column is time) by EM.
    ///
    /// # Errors
    /// * [`LearnError::Unusable`] for `components == 0`, no columns, or a negative /
    ///   non-finite `tolerance` or `regularization`;
    /// * [`LearnError::TooFewSamples`] for fewer than `2 * components` samples;
    /// * [`LearnError::NonFinite`] for a NaN or infinite value (or data so large that its
    ///   variance overflows);
    /// * [`LearnError::NotPositiveDefinite`] if a covariance cannot be factored even after
    ///   raising the ridge (not expected for finite data).
    pub fn fit(data: &DMatrix<f64>, cfg: &GmmConfig) -> Result<Gmm, LearnError> {
        Self::fit_traced(data, cfg).map(|(gmm, _)| gmm)
    }

    /// Like [`Gmm::fit`], also returning the log-likelihood history and other diagnostics.
    ///
    /// # Errors
    /// As [`Gmm::fit`].
    pub fn fit_traced(data: &DMatrix<f64>, cfg: &GmmConfig) -> Result<(Gmm, FitTrace), LearnError> {
        validate(data, cfg)?;
        let mut ws = Workspace::new(data, cfg.components)?;
        let reg: Vec<f64> = ws
            .global_var
            .iter()
            .map(|&v| cfg.regularization * v + VARIANCE_FLOOR)
            .collect();

        let labels = match &cfg.init {
            GmmInit::TimeSplit => time_split_labels(&ws, cfg.components),
            GmmInit::KMeansPlusPlus { seed } => kmeans_labels(&mut ws, cfg.components, *seed),
        };
        ws.resp.fill(0.0);
        for (i, &c) in labels.iter().enumerate() {
            ws.resp[c * ws.n + i] = 1.0;
        }

        // Constant coordinates are left out of EM (see `Workspace`); each adds the same
        // `ln N(0 | 0, VARIANCE_FLOOR)` to every sample's log-likelihood.
        let constant_ll = (ws.full_d - ws.d) as f64 * -0.5 * (LN_2PI + VARIANCE_FLOOR.ln());
        let mut model = Model::new(cfg.components, ws.d);
        let mut dropped = Vec::new();
        model.m_step(&mut ws, &reg, true, &mut dropped)?;

        let mut history: Vec<f64> = Vec::new();
        let mut iterations = 0;
        let mut converged = false;
        loop {
            let ll = model.e_step(&mut ws) + constant_ll;
            if !ll.is_finite() {
                return Err(LearnError::NonFinite {
                    what: format!("GMM log-likelihood after {iterations} EM iterations"),
                });
            }
            let done = history
                .last()
                .is_some_and(|&prev| (ll - prev).abs() <= cfg.tolerance * prev.abs());
            history.push(ll);
            if done {
                converged = true;
                break;
            }
            if iterations >= cfg.max_iterations {
                break;
            }
            model.m_step(&mut ws, &reg, false, &mut dropped)?;
            iterations += 1;
        }

        let gmm = model.into_gmm(&ws, *history.last().unwrap_or(&f64::NAN), iterations);
        let trace = FitTrace {
            log_likelihoods: history,
            converged,
            dropped,
        };
        Ok((gmm, trace))
    }

    /// Dimension `D` of the modelled space (0 for an empty mixture).
    pub fn dim(&self) -> usize {
        self.means.first().map_or(0, |m| m.len())
    }

    /// Number of components, including dropped ones (prior zero).
    pub fn components(&self) -> usize {
        self.priors.len()
    }

    /// `ln p(x)` of eq. (29), by log-sum-exp over the components, so it stays finite far from
    /// the data where every density underflows (as long as the squared Mahalanobis distance
    /// itself is representable, i.e. roughly `|x| < 1e150` for unit-scale components).
    ///
    /// Returns NaN if `x` contains NaN or if a component with positive prior has a
    /// covariance that is not positive definite (only possible for a hand-built `Gmm`).
    ///
    /// # Panics
    /// If `x.len() != self.dim()`.
    pub fn log_pdf(&self, x: &DVector<f64>) -> f64 {
        match self.log_terms(x) {
            Some((logw, _)) => log_sum_exp(&logw),
            None => f64::NAN,
        }
    }

    /// Posterior probabilities `h_m(x) = pi_m N(x | m) / p(x)` of the components, computed
    /// in log space. If every weighted density overflows the log-space range, the nearest
    /// component (in Mahalanobis distance) gets all the weight. Dropped components get zero.
    ///
    /// NaN entries under the same conditions as [`Gmm::log_pdf`].
    ///
    /// # Panics
    /// If `x.len() != self.dim()`.
    pub fn responsibilities(&self, x: &DVector<f64>) -> Vec<f64> {
        let k = self.components();
        let mut out = vec![f64::NAN; k];
        if let Some((logw, dist)) = self.log_terms(x) {
            normalise_log_weights(&logw, &dist, &self.priors, &mut out);
        }
        out
    }

    /// Per component: `ln pi_m + ln N(x | mu_m, Sigma_m)` and the Mahalanobis distance.
    /// `None` if a live component does not factor.
    fn log_terms(&self, x: &DVector<f64>) -> Option<(Vec<f64>, Vec<f64>)> {
        let d = self.dim();
        assert_eq!(
            x.len(),
            d,
            "Gmm: query has {} coordinates, the mixture has {d}",
            x.len()
        );
        let k = self.components();
        let mut logw = vec![f64::NEG_INFINITY; k];
        let mut dist = vec![f64::INFINITY; k];
        let mut a = vec![0.0; d * d];
        let mut l = vec![0.0; d * d];
        let mut z = vec![0.0; d];
        for c in 0..k {
            let prior = self.priors[c];
            if prior <= 0.0 {
                continue;
            }
            let (mean, cov) = (self.means.get(c)?, self.covariances.get(c)?);
            if mean.len() != d || cov.shape() != (d, d) {
                return None;
            }
            for i in 0..d {
                for j in 0..d {
                    a[i * d + j] = cov[(i, j)];
                }
            }
            let logdet = cholesky_lower(&a, d, &mut l)?;
            for (zi, (xi, mi)) in z.iter_mut().zip(x.iter().zip(mean.iter())) {
                *zi = xi - mi;
            }
            solve_lower_in_place(&l, d, &mut z);
            let maha: f64 = z.iter().map(|v| v * v).sum();
            logw[c] = prior.ln() - 0.5 * (d as f64 * LN_2PI + logdet) - 0.5 * maha;
            dist[c] = scaled_norm(&z);
        }
        Some((logw, dist))
    }
}

/// Checks the configuration and the data before any work.
fn validate(data: &DMatrix<f64>, cfg: &GmmConfig) -> Result<(), LearnError> {
    let k = cfg.components;
    if k == 0 {
        return Err(LearnError::Unusable(
            "a GMM needs at least one component".into(),
        ));
    }
    let (n, d) = data.shape();
    if d == 0 {
        return Err(LearnError::Unusable(
            "GMM data have no coordinates (zero columns)".into(),
        ));
    }
    if !(cfg.tolerance >= 0.0 && cfg.tolerance.is_finite()) {
        return Err(LearnError::Unusable(format!(
            "GMM tolerance must be finite and non-negative, got {}",
            cfg.tolerance
        )));
    }
    if !(cfg.regularization >= 0.0 && cfg.regularization.is_finite()) {
        return Err(LearnError::Unusable(format!(
            "GMM regularization must be finite and non-negative, got {}",
            cfg.regularization
        )));
    }
    let needed = k.saturating_mul(2);
    if n < needed {
        return Err(LearnError::TooFewSamples {
            components: k,
            needed,
            got: n,
        });
    }
    for j in 0..d {
        for i in 0..n {
            if !data[(i, j)].is_finite() {
                return Err(LearnError::NonFinite {
                    what: format!("GMM data (sample {i}, coordinate {j})"),
                });
            }
        }
    }
    Ok(())
}

/// Samples processed together in the inner loops: small enough that a block of centred
/// data (`CHUNK x D`) and its responsibilities stay in the L1 cache, large enough to
/// vectorise.
const CHUNK: usize = 64;

/// Below this, `exp` is treated as zero (its result would be subnormal or underflow, which
/// only costs time).
const EXP_CUTOFF: f64 = -700.0;

/// The shifted data, coordinate-major, and every buffer EM needs (allocated once).
struct Workspace {
    n: usize,
    /// Number of non-constant coordinates, the only ones EM works on.
    d: usize,
    /// Number of coordinates of the data.
    full_d: usize,
    /// The data columns of the non-constant coordinates, in order.
    varying: Vec<usize>,
    /// The first data column (time), for [`GmmInit::TimeSplit`].
    time: Vec<f64>,
    /// `x[r * n + i]`: coordinate `varying[r]` of sample `i`, minus its shift.
    x: Vec<f64>,
    /// Per data column: its mean, or its value if constant.
    shift: Vec<f64>,
    /// Biased variance of each coordinate over all samples.
    global_var: Vec<f64>,
    /// Mean (of the shifted data) and covariance (row-major) of all samples.
    global_mean: Vec<f64>,
    global_cov: Vec<f64>,
    /// `resp[c * n + i]`: responsibility of component `c` for sample `i` (log-densities
    /// during the E-step).
    resp: Vec<f64>,
    /// Per-sample log-likelihood.
    sample_ll: Vec<f64>,
    /// One chunk of centred / solved data, coordinate-major with stride `CHUNK`.
    buf: Vec<f64>,
    /// `buf` weighted by the responsibilities.
    wbuf: Vec<f64>,
    /// Per-sample scratch of one chunk.
    maha: Vec<f64>,
    maxv: Vec<f64>,
    sumv: Vec<f64>,
    /// Row-major `D x D` accumulator.
    acc: Vec<f64>,
    /// Indices, weights and coordinates (coordinate-major, stride `n`) of the samples with
    /// non-zero weight.
    kept: Vec<usize>,
    cw: Vec<f64>,
    cx: Vec<f64>,
}

impl Workspace {
    fn new(data: &DMatrix<f64>, k: usize) -> Result<Self, LearnError> {
        let (n, full_d) = data.shape();
        let mut shift = vec![0.0; full_d];
        let mut varying = Vec::with_capacity(full_d);
        for (j, sh) in shift.iter_mut().enumerate() {
            let col = data.column(j);
            let first = col[0];
            if col.iter().all(|&v| v == first) {
                *sh = first;
            } else {
                // Mean, formed as a mean of deviations from the first value (no overflow
                // for large but finite offsets).
                *sh = first + col.iter().map(|&v| v - first).sum::<f64>() / n as f64;
                varying.push(j);
            }
        }
        let d = varying.len();
        let mut x = vec![0.0; n * d];
        for (r, &j) in varying.iter().enumerate() {
            for (i, &v) in data.column(j).iter().enumerate() {
                x[r * n + i] = v - shift[j];
            }
        }
        let mut ws = Workspace {
            n,
            d,
            full_d,
            varying,
            time: data.column(0).iter().copied().collect(),
            x,
            shift,
            global_var: vec![0.0; d],
            global_mean: vec![0.0; d],
            global_cov: vec![0.0; d * d],
            resp: vec![0.0; k * n],
            sample_ll: vec![0.0; n],
            buf: vec![0.0; CHUNK * d],
            wbuf: vec![0.0; CHUNK * d],
            maha: vec![0.0; CHUNK],
            maxv: vec![0.0; CHUNK],
            sumv: vec![0.0; CHUNK],
            acc: vec![0.0; d * d],
            kept: vec![0; n],
            cw: vec![0.0; n],
            cx: vec![0.0; n * d],
        };
        let ones = vec![1.0; n];
        let mut mean = vec![0.0; d];
        let mut cov = vec![0.0; d * d];
        ws.weighted_moments(&ones, n as f64, &mut mean, &mut cov);
        for j in 0..d {
            ws.global_var[j] = cov[j * d + j];
        }
        if cov.iter().chain(&mean).any(|v| !v.is_finite()) {
            return Err(LearnError::NonFinite {
                what: "GMM data variance (values too large)".into(),
            });
        }
        ws.global_mean = mean;
        ws.global_cov = cov;
        Ok(ws)
    }

    /// Weighted mean and (biased) covariance of the shifted data with weights `w` summing to
    /// `total`, by the two-pass (centred) formula. The covariance is exactly symmetric.
    ///
    /// Samples with weight exactly zero contribute exactly nothing, so they are first
    /// compacted away: with time-localised components most responsibilities underflow to
    /// zero, and this skips most of the work without changing the mathematics.
    fn weighted_moments(&mut self, w: &[f64], total: f64, mean: &mut [f64], cov: &mut [f64]) {
        let (n, d) = (self.n, self.d);
        let mut m = 0;
        for (i, &wv) in w.iter().enumerate() {
            if wv != 0.0 {
                self.kept[m] = i;
                self.cw[m] = wv;
                m += 1;
            }
        }
        for j in 0..d {
            let xj = &self.x[j * n..(j + 1) * n];
            let cj = &mut self.cx[j * n..j * n + m];
            for (c, &i) in cj.iter_mut().zip(&self.kept[..m]) {
                *c = xj[i];
            }
        }
        let w = &self.cw[..m];
        for (j, mv) in mean.iter_mut().enumerate() {
            *mv = dot(w, &self.cx[j * n..j * n + m]) / total;
        }
        self.acc.fill(0.0);
        for start in (0..m).step_by(CHUNK) {
            let len = CHUNK.min(m - start);
            let wc = &w[start..start + len];
            for (j, &m) in mean.iter().enumerate() {
                let xj = &self.cx[j * n + start..j * n + start + len];
                let bj = &mut self.buf[j * CHUNK..j * CHUNK + len];
                let wj = &mut self.wbuf[j * CHUNK..j * CHUNK + len];
                for (((b, wb), &xv), &wv) in bj.iter_mut().zip(wj.iter_mut()).zip(xj).zip(wc) {
                    *b = xv - m;
                    *wb = wv * *b;
                }
            }
            // Lower triangle in 2 x 2 blocks (each loaded row feeds two products); an odd
            // last row goes one entry at a time.
            let wrow = |i: usize| &self.wbuf[i * CHUNK..i * CHUNK + len];
            let brow = |j: usize| &self.buf[j * CHUNK..j * CHUNK + len];
            let mut i = 0;
            while i + 2 <= d {
                let mut j = 0;
                while j <= i {
                    let [a, b, c, e] = dot2x2(wrow(i), wrow(i + 1), brow(j), brow(j + 1));
                    self.acc[i * d + j] += a;
                    self.acc[i * d + j + 1] += b;
                    self.acc[(i + 1) * d + j] += c;
                    self.acc[(i + 1) * d + j + 1] += e;
                    j += 2;
                }
                i += 2;
            }
            if i < d {
                for j in 0..=i {
                    self.acc[i * d + j] += dot(wrow(i), brow(j));
                }
            }
        }
        for i in 0..d {
            for j in 0..=i {
                let v = self.acc[i * d + j] / total;
                cov[i * d + j] = v;
                cov[j * d + i] = v;
            }
        }
    }
}

/// Parameters during EM, in shifted coordinates, flat and row-major.
struct Model {
    k: usize,
    d: usize,
    alive: Vec<bool>,
    priors: Vec<f64>,
    means: Vec<f64>,
    covs: Vec<f64>,
    chols: Vec<f64>,
    /// Reciprocals of the Cholesky factors' diagonals.
    inv_diag: Vec<f64>,
    /// `ln pi_c - (D ln 2 pi + ln det Sigma_c) / 2`.
    log_norm: Vec<f64>,
    weights: Vec<f64>,
    scratch: Vec<f64>,
}

impl Model {
    fn new(k: usize, d: usize) -> Self {
        Model {
            k,
            d,
            alive: vec![true; k],
            priors: vec![0.0; k],
            means: vec![0.0; k * d],
            covs: vec![0.0; k * d * d],
            chols: vec![0.0; k * d * d],
            inv_diag: vec![0.0; k * d],
            log_norm: vec![f64::NEG_INFINITY; k],
            weights: vec![0.0; k],
            scratch: vec![0.0; d * d],
        }
    }

    /// E-step: responsibilities into `ws.resp` by log-sum-exp; returns the mean
    /// log-likelihood per sample of the current parameters.
    fn e_step(&self, ws: &mut Workspace) -> f64 {
        let Workspace {
            n,
            d,
            x,
            resp,
            sample_ll,
            buf,
            maha,
            maxv,
            sumv,
            ..
        } = ws;
        let (n, d, k) = (*n, *d, self.k);
        for start in (0..n).step_by(CHUNK) {
            let len = CHUNK.min(n - start);
            for c in (0..k).filter(|&c| !self.alive[c]) {
                resp[c * n + start..c * n + start + len].fill(f64::NEG_INFINITY);
            }
            for c in (0..k).filter(|&c| self.alive[c]) {
                let out = &mut resp[c * n + start..c * n + start + len];
                let mean = &self.means[c * d..(c + 1) * d];
                let l = &self.chols[c * d * d..(c + 1) * d * d];
                let inv_diag = &self.inv_diag[c * d..(c + 1) * d];
                let c0 = self.log_norm[c];
                for (j, &m) in mean.iter().enumerate() {
                    let src = &x[j * n + start..j * n + start + len];
                    let dst = &mut buf[j * CHUNK..j * CHUNK + len];
                    for (o, &v) in dst.iter_mut().zip(src) {
                        *o = v - m;
                    }
                }
                // Forward substitution L z = x - mu, vectorised over the samples; the
                // squared norm accumulates row by row.
                let maha = &mut maha[..len];
                maha.fill(0.0);
                for i in 0..d {
                    let (done, rest) = buf.split_at_mut(i * CHUNK);
                    let row = &mut rest[..len];
                    let prev = |j: usize| &done[j * CHUNK..j * CHUNK + len];
                    // Four previous rows at a time: one load/store of `row` per four
                    // updates (the association is fixed, so results stay deterministic).
                    let mut j = 0;
                    while j + 4 <= i {
                        let lr = &l[i * d + j..i * d + j + 4];
                        let (p0, p1, p2, p3) = (prev(j), prev(j + 1), prev(j + 2), prev(j + 3));
                        for (n, r) in row.iter_mut().enumerate() {
                            *r -= (lr[0] * p0[n] + lr[1] * p1[n]) + (lr[2] * p2[n] + lr[3] * p3[n]);
                        }
                        j += 4;
                    }
                    while j < i {
                        let lij = l[i * d + j];
                        for (r, &p) in row.iter_mut().zip(prev(j)) {
                            *r -= lij * p;
                        }
                        j += 1;
                    }
                    let inv = inv_diag[i];
                    for (r, m) in row.iter_mut().zip(maha.iter_mut()) {
                        *r *= inv;
                        *m += *r * *r;
                    }
                }
                for (o, &m) in out.iter_mut().zip(maha.iter()) {
                    *o = c0 - 0.5 * m;
                }
            }
            // Log-sum-exp over the components, per sample of the chunk.
            let maxv = &mut maxv[..len];
            let sumv = &mut sumv[..len];
            maxv.fill(f64::NEG_INFINITY);
            for c in (0..k).filter(|&c| self.alive[c]) {
                let r = &resp[c * n + start..c * n + start + len];
                for (mx, &v) in maxv.iter_mut().zip(r) {
                    if v > *mx {
                        *mx = v;
                    }
                }
            }
            sumv.fill(0.0);
            for c in 0..k {
                let r = &mut resp[c * n + start..c * n + start + len];
                if !self.alive[c] {
                    r.fill(0.0);
                    continue;
                }
                for ((v, &mx), s) in r.iter_mut().zip(maxv.iter()).zip(sumv.iter_mut()) {
                    let diff = *v - mx;
                    if diff > EXP_CUTOFF {
                        let e = diff.exp();
                        *v = e;
                        *s += e;
                    } else {
                        *v = 0.0;
                    }
                }
            }
            let ll = &mut sample_ll[start..start + len];
            for ((o, &mx), s) in ll.iter_mut().zip(maxv.iter()).zip(sumv.iter_mut()) {
                *o = mx + s.ln();
                *s = 1.0 / *s;
            }
            for c in (0..k).filter(|&c| self.alive[c]) {
                let r = &mut resp[c * n + start..c * n + start + len];
                for (v, &inv) in r.iter_mut().zip(sumv.iter()) {
                    *v *= inv;
                }
            }
        }
        sum(sample_ll) / n as f64
    }

    /// M-step from the responsibilities in `ws.resp`, regularising every covariance.
    /// With `init`, an empty component starts from the moments of all the data instead of
    /// being dropped.
    fn m_step(
        &mut self,
        ws: &mut Workspace,
        reg: &[f64],
        init: bool,
        dropped: &mut Vec<usize>,
    ) -> Result<(), LearnError> {
        let (n, d, k) = (ws.n, ws.d, self.k);
        let resp = std::mem::take(&mut ws.resp);
        for c in 0..k {
            self.weights[c] = 0.0;
            if !self.alive[c] {
                continue;
            }
            let r = &resp[c * n..(c + 1) * n];
            let nk = sum(r);
            let mean = &mut self.means[c * d..(c + 1) * d];
            let cov = &mut self.covs[c * d * d..(c + 1) * d * d];
            if nk >= MIN_COMPONENT_WEIGHT {
                ws.weighted_moments(r, nk, mean, cov);
                self.weights[c] = nk;
            } else if init {
                mean.copy_from_slice(&ws.global_mean);
                cov.copy_from_slice(&ws.global_cov);
                self.weights[c] = 1.0;
            } else {
                // Keep the last (finite, positive definite) parameters; prior zero.
                self.alive[c] = false;
                dropped.push(c);
                continue;
            }
            for j in 0..d {
                cov[j * d + j] += reg[j];
            }
            let l = &mut self.chols[c * d * d..(c + 1) * d * d];
            let mut logdet = cholesky_lower(cov, d, l);
            let mut attempt = 1;
            while logdet.is_none() && attempt <= JITTER_RETRIES {
                self.scratch.copy_from_slice(cov);
                for (j, &r) in reg.iter().enumerate() {
                    self.scratch[j * d + j] += r * 10f64.powi(attempt);
                }
                logdet = cholesky_lower(&self.scratch, d, l);
                if logdet.is_some() {
                    cov.copy_from_slice(&self.scratch);
                }
                attempt += 1;
            }
            match logdet {
                Some(ld) => {
                    self.log_norm[c] = -0.5 * (d as f64 * LN_2PI + ld);
                    for j in 0..d {
                        self.inv_diag[c * d + j] = 1.0 / l[j * d + j];
                    }
                }
                None => {
                    ws.resp = resp;
                    return Err(LearnError::NotPositiveDefinite {
                        what: format!("covariance of GMM component {c}"),
                    });
                }
            }
        }
        ws.resp = resp;
        let total = sum(&self.weights);
        for c in 0..k {
            if self.alive[c] {
                self.priors[c] = self.weights[c] / total;
                self.log_norm[c] += self.priors[c].ln();
            } else {
                self.priors[c] = 0.0;
                self.log_norm[c] = f64::NEG_INFINITY;
            }
        }
        Ok(())
    }

    /// The mixture in data coordinates: shifted back, with the constant coordinates
    /// re-inserted (their value as mean, `VARIANCE_FLOOR` as variance, no correlation) —
    /// exactly what EM on all coordinates would give for them.
    fn into_gmm(self, ws: &Workspace, log_likelihood: f64, iterations: usize) -> Gmm {
        let (k, d, full_d) = (self.k, self.d, ws.full_d);
        let mut means = Vec::with_capacity(k);
        let mut covariances = Vec::with_capacity(k);
        for c in 0..k {
            let mut mean = DVector::from_column_slice(&ws.shift);
            let mut cov = DMatrix::from_diagonal_element(full_d, full_d, VARIANCE_FLOOR);
            for (r, &i) in ws.varying.iter().enumerate() {
                mean[i] += self.means[c * d + r];
                for (q, &j) in ws.varying.iter().enumerate() {
                    cov[(i, j)] = self.covs[c * d * d + r * d + q];
                }
            }
            means.push(mean);
            covariances.push(cov);
        }
        Gmm {
            priors: self.priors,
            means,
            covariances,
            log_likelihood,
            iterations,
        }
    }
}

/// [`GmmInit::TimeSplit`]: equal-width bins of the first coordinate, falling back to
/// equal-count bins by time rank (ties broken by sample index) if a bin gets fewer than two
/// samples.
fn time_split_labels(ws: &Workspace, k: usize) -> Vec<usize> {
    let n = ws.n;
    let t = &ws.time;
    let (lo, hi) = t
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    let width = hi - lo;
    let mut labels = vec![0usize; n];
    let mut counts = vec![0usize; k];
    if width > 0.0 && width.is_finite() {
        for (label, &v) in labels.iter_mut().zip(t) {
            // In [0, k]; the maximum lands in the last bin.
            let b = ((v - lo) / width * k as f64).floor();
            let b = if b >= 0.0 { (b as usize).min(k - 1) } else { 0 };
            *label = b;
            counts[b] += 1;
        }
    }
    if counts.iter().all(|&c| c >= 2) {
        return labels;
    }
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| t[a].total_cmp(&t[b]).then(a.cmp(&b)));
    for (rank, &i) in order.iter().enumerate() {
        labels[i] = rank * k / n;
    }
    labels
}

/// [`GmmInit::KMeansPlusPlus`]: k-means++ seeding and Lloyd iterations on standardised
/// coordinates. Returns the final hard assignment.
fn kmeans_labels(ws: &mut Workspace, k: usize, seed: u64) -> Vec<usize> {
    let (n, d) = (ws.n, ws.d);
    let scale: Vec<f64> = ws
        .global_var
        .iter()
        .map(|&v| if v > 0.0 { 1.0 / v.sqrt() } else { 0.0 })
        .collect();
    // Standardised copy, sample-major for the distance loops.
    let mut y = vec![0.0; n * d];
    for i in 0..n {
        for j in 0..d {
            y[i * d + j] = ws.x[j * n + i] * scale[j];
        }
    }
    let sq_dist = |a: &[f64], b: &[f64]| -> f64 {
        a.iter().zip(b).map(|(p, q)| (p - q) * (p - q)).sum::<f64>()
    };
    let mut rng = Rng::new(seed);
    let mut centres = vec![0.0; k * d];
    let pick_uniform = |rng: &mut Rng| ((rng.uniform() * n as f64) as usize).min(n - 1);
    let first = pick_uniform(&mut rng);
    centres[..d].copy_from_slice(&y[first * d..(first + 1) * d]);
    let mut best = vec![f64::INFINITY; n];
    for c in 1..k {
        let prev = &centres[(c - 1) * d..c * d];
        for (i, b) in best.iter_mut().enumerate() {
            let dd = sq_dist(&y[i * d..(i + 1) * d], prev);
            if dd < *b {
                *b = dd;
            }
        }
        let total = sum(&best);
        let chosen = if total > 0.0 && total.is_finite() {
            let target = rng.uniform() * total;
            let mut acc = 0.0;
            let mut chosen = n - 1;
            for (i, &b) in best.iter().enumerate() {
                acc += b;
                if acc > target {
                    chosen = i;
                    break;
                }
            }
            chosen
        } else {
            pick_uniform(&mut rng)
        };
        centres[c * d..(c + 1) * d].copy_from_slice(&y[chosen * d..(chosen + 1) * d]);
    }
    let mut labels = vec![usize::MAX; n];
    let mut sums = vec![0.0; k * d];
    let mut counts = vec![0usize; k];
    for _ in 0..KMEANS_MAX_ITERATIONS {
        let mut changed = false;
        for (i, label) in labels.iter_mut().enumerate() {
            let yi = &y[i * d..(i + 1) * d];
            let mut arg = 0;
            let mut bd = f64::INFINITY;
            for c in 0..k {
                let dd = sq_dist(yi, &centres[c * d..(c + 1) * d]);
                if dd < bd {
                    bd = dd;
                    arg = c;
                }
            }
            if *label != arg {
                *label = arg;
                changed = true;
            }
        }
        if !changed {
            break;
        }
        sums.fill(0.0);
        counts.fill(0);
        for (i, &c) in labels.iter().enumerate() {
            counts[c] += 1;
            for j in 0..d {
                sums[c * d + j] += y[i * d + j];
            }
        }
        for c in 0..k {
            if counts[c] > 0 {
                for j in 0..d {
                    centres[c * d + j] = sums[c * d + j] / counts[c] as f64;
                }
            }
        }
    }
    labels
}

/// Cholesky factor `L` (row-major, lower, zero upper) of the symmetric `d x d` row-major
/// matrix `a`; returns `ln det a = 2 sum ln L_ii`, or `None` if `a` is not (numerically)
/// positive definite or not finite.
pub(crate) fn cholesky_lower(a: &[f64], d: usize, l: &mut [f64]) -> Option<f64> {
    l.fill(0.0);
    let mut logdet = 0.0;
    for i in 0..d {
        for j in 0..=i {
            let mut s = a[i * d + j];
            for p in 0..j {
                s -= l[i * d + p] * l[j * d + p];
            }
            if i == j {
                if !(s > 0.0 && s.is_finite()) {
                    return None;
                }
                let r = s.sqrt();
                l[i * d + i] = r;
                logdet += 2.0 * r.ln();
            } else {
                l[i * d + j] = s / l[j * d + j];
            }
        }
    }
    Some(logdet)
}

/// Solves `L z = v` in place for the row-major lower factor `l`.
pub(crate) fn solve_lower_in_place(l: &[f64], d: usize, v: &mut [f64]) {
    for i in 0..d {
        let mut s = v[i];
        for j in 0..i {
            s -= l[i * d + j] * v[j];
        }
        v[i] = s / l[i * d + i];
    }
}

/// Euclidean norm without overflow of the intermediate squares.
pub(crate) fn scaled_norm(z: &[f64]) -> f64 {
    let s = z.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if s == 0.0 || !s.is_finite() {
        return s;
    }
    s * z.iter().map(|v| (v / s) * (v / s)).sum::<f64>().sqrt()
}

/// `ln sum exp(v)`; `-inf` if every term is `-inf`, NaN if any is NaN.
pub(crate) fn log_sum_exp(v: &[f64]) -> f64 {
    if v.iter().any(|x| x.is_nan()) {
        return f64::NAN;
    }
    let max = v.iter().fold(f64::NEG_INFINITY, |m, &x| m.max(x));
    if !max.is_finite() {
        return max;
    }
    max + v.iter().map(|&x| (x - max).exp()).sum::<f64>().ln()
}

/// Turns log-weights into probabilities (softmax). If every log-weight is `-inf` although
/// some component is eligible (`prior > 0`) — the densities' exponents overflowed far from
/// the data — the eligible components at the smallest distance `dist` share the weight
/// ("the nearest component wins"); failing that, the priors are used. NaN in `logw`
/// propagates.
pub(crate) fn normalise_log_weights(logw: &[f64], dist: &[f64], prior: &[f64], out: &mut [f64]) {
    if logw.iter().any(|x| x.is_nan()) {
        out.fill(f64::NAN);
        return;
    }
    let max = logw.iter().fold(f64::NEG_INFINITY, |m, &x| m.max(x));
    if max.is_finite() {
        let mut s = 0.0;
        for (o, &lw) in out.iter_mut().zip(logw) {
            *o = (lw - max).exp();
            s += *o;
        }
        for o in out.iter_mut() {
            *o /= s;
        }
        return;
    }
    let eligible = |c: usize| prior[c] > 0.0;
    let nearest = (0..logw.len())
        .filter(|&c| eligible(c))
        .map(|c| dist[c])
        .fold(f64::INFINITY, f64::min);
    let winners: Vec<bool> = (0..logw.len())
        .map(|c| {
            if nearest.is_finite() {
                eligible(c) && dist[c] == nearest
            } else {
                eligible(c)
            }
        })
        .collect();
    let weight: Vec<f64> = (0..logw.len())
        .map(|c| {
            if !winners[c] {
                0.0
            } else if nearest.is_finite() {
                1.0
            } else {
                prior[c]
            }
        })
        .collect();
    let total: f64 = weight.iter().sum();
    for (o, &w) in out.iter_mut().zip(&weight) {
        *o = if total > 0.0 { w / total } else { f64::NAN };
    }
}

/// Sum with four interleaved accumulators (fixed association, so deterministic; lets the
/// compiler vectorise).
fn sum(a: &[f64]) -> f64 {
    let mut acc = [0.0f64; 4];
    let chunks = a.chunks_exact(4);
    let rem = chunks.remainder();
    for ch in chunks {
        for (s, &v) in acc.iter_mut().zip(ch) {
            *s += v;
        }
    }
    let mut tail = 0.0;
    for &v in rem {
        tail += v;
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

/// The four dot products `a0.b0, a0.b1, a1.b0, a1.b1` in one pass (all slices of the same
/// length), each with two interleaved accumulators.
fn dot2x2(a0: &[f64], a1: &[f64], b0: &[f64], b1: &[f64]) -> [f64; 4] {
    let len = a0.len();
    let (a1, b0, b1) = (&a1[..len], &b0[..len], &b1[..len]);
    // acc[product][lane], products in the order of the result.
    let mut acc = [[0.0f64; 2]; 4];
    let pairs = a0
        .chunks_exact(2)
        .zip(a1.chunks_exact(2))
        .zip(b0.chunks_exact(2).zip(b1.chunks_exact(2)));
    for ((x0, x1), (y0, y1)) in pairs {
        for (lane, ((&p0, &p1), (&q0, &q1))) in x0.iter().zip(x1).zip(y0.iter().zip(y1)).enumerate()
        {
            let [s00, s01, s10, s11] = &mut acc;
            s00[lane] += p0 * q0;
            s01[lane] += p0 * q1;
            s10[lane] += p1 * q0;
            s11[lane] += p1 * q1;
        }
    }
    let mut out = [0.0; 4];
    for (o, a) in out.iter_mut().zip(&acc) {
        *o = a[0] + a[1];
    }
    if len % 2 == 1 {
        let n = len - 1;
        out[0] += a0[n] * b0[n];
        out[1] += a0[n] * b1[n];
        out[2] += a1[n] * b0[n];
        out[3] += a1[n] * b1[n];
    }
    out
}

/// Dot product with four interleaved accumulators (see [`sum`]).
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0f64; 4];
    let ca = a.chunks_exact(4);
    let cb = b.chunks_exact(4);
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for ((s, &p), &q) in acc.iter_mut().zip(x).zip(y) {
            *s += p * q;
        }
    }
    let mut tail = 0.0;
    for (&p, &q) in ra.iter().zip(rb) {
        tail += p * q;
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_matches_reconstruction_and_determinant() {
        let a = [4.0, 2.0, 0.6, 2.0, 5.0, 1.0, 0.6, 1.0, 3.0];
        let mut l = [0.0; 9];
        let logdet = cholesky_lower(&a, 3, &mut l).unwrap();
        for i in 0..3 {
            for j in 0..3 {
                let v: f64 = (0..3).map(|p| l[i * 3 + p] * l[j * 3 + p]).sum();
                assert!((v - a[i * 3 + j]).abs() < 1e-14);
            }
        }
        let det = DMatrix::from_row_slice(3, 3, &a).determinant();
        assert!((logdet - det.ln()).abs() < 1e-13);
        assert!(cholesky_lower(&[1.0, 2.0, 2.0, 1.0], 2, &mut [0.0; 4]).is_none());
        assert!(cholesky_lower(&[f64::NAN], 1, &mut [0.0; 1]).is_none());
    }

    #[test]
    fn sums_and_log_sum_exp() {
        let a: Vec<f64> = (0..11).map(|i| i as f64).collect();
        assert_eq!(sum(&a), 55.0);
        assert_eq!(dot(&a, &a), 385.0);
        assert!((log_sum_exp(&[-1000.0, -1000.0]) - (-1000.0 + 2f64.ln())).abs() < 1e-12);
        assert_eq!(log_sum_exp(&[f64::NEG_INFINITY; 2]), f64::NEG_INFINITY);
        assert!(log_sum_exp(&[0.0, f64::NAN]).is_nan());
        assert!((scaled_norm(&[3e200, 4e200]) - 5e200).abs() < 1e188);
    }

    #[test]
    fn overflowed_weights_go_to_the_nearest_component() {
        let mut out = [0.0; 3];
        let ninf = f64::NEG_INFINITY;
        normalise_log_weights(&[ninf; 3], &[5.0, 2.0, 1.0], &[0.5, 0.5, 0.0], &mut out);
        assert_eq!(out, [0.0, 1.0, 0.0]);
        normalise_log_weights(&[ninf; 3], &[2.0, 2.0, 1.0], &[0.5, 0.5, 0.0], &mut out);
        assert_eq!(out, [0.5, 0.5, 0.0]);
        normalise_log_weights(
            &[-10.0, -10.0 - 2f64.ln(), ninf],
            &[0.0; 3],
            &[1.0; 3],
            &mut out,
        );
        assert!((out[0] - 2.0 / 3.0).abs() < 1e-14 && out[2] == 0.0);
    }

    #[test]
    fn time_split_falls_back_to_ranks_for_constant_time() {
        let data = DMatrix::from_element(10, 2, 3.0);
        let ws = Workspace::new(&data, 5).unwrap();
        assert_eq!(
            time_split_labels(&ws, 5),
            vec![0, 0, 1, 1, 2, 2, 3, 3, 4, 4]
        );
        let t = DMatrix::from_fn(8, 1, |i, _| i as f64);
        let ws = Workspace::new(&t, 4).unwrap();
        assert_eq!(time_split_labels(&ws, 4), vec![0, 0, 1, 1, 2, 2, 3, 3]);
    }
}

//! Integration tests of the GMM (eq. 29) and GMR of `safegait::learn`, against
//! independent computations (explicit inverses and determinants, direct moment formulas).
//! Tests live in modules `gmm` and `gmr` so `cargo test gmm` / `cargo test gmr` select them.

use nalgebra::{DMatrix, DVector, SymmetricEigen};
use safegait::LearnError;
use safegait::learn::gmm::{Gmm, GmmConfig, GmmInit, VARIANCE_FLOOR};
use safegait::learn::gmr::Gmr;
use safegait::util::rng::Rng;

/// Like the paper's data: 4 demonstrations x 141 samples of (t, 9-D CoM state) with
/// t in [0, 1.4] s; the vertical CoM position, velocity and acceleration are exactly
/// constant (a constant-height walk), the horizontal ones smooth with per-demo variation
/// and a little noise.
fn walking_data(seed: u64) -> DMatrix<f64> {
    walking_data_with_height(seed, false)
}

/// [`walking_data`], optionally with a (noisy) CoM height oscillation so that no
/// coordinate is constant.
fn walking_data_with_height(seed: u64, bobbing: bool) -> DMatrix<f64> {
    let mut rng = Rng::new(seed);
    let (demos, steps) = (4, 141);
    let mut data = DMatrix::zeros(demos * steps, 10);
    for demo in 0..demos {
        let a = 1.0 + 0.05 * rng.normal();
        let v = 0.3 + 0.02 * rng.normal();
        for s in 0..steps {
            let row = demo * steps + s;
            let t = s as f64 * 0.01;
            let w = std::f64::consts::PI / 0.7;
            let noise = |rng: &mut Rng| 1e-3 * rng.normal();
            let (x, y) = (v * t, 0.05 * a * (w * t).sin());
            let (dx, dy) = (v, 0.05 * a * w * (w * t).cos());
            let (ddx, ddy) = (0.0, -0.05 * a * w * w * (w * t).sin());
            let b = if bobbing { 0.01 } else { 0.0 };
            let (z, dz, ddz) = (
                0.8 + b * (2.0 * w * t).cos(),
                -2.0 * w * b * (2.0 * w * t).sin(),
                -4.0 * w * w * b * (2.0 * w * t).cos(),
            );
            let zn = |rng: &mut Rng| if bobbing { noise(rng) } else { 0.0 };
            let vals = [
                t,
                x + noise(&mut rng),
                y + noise(&mut rng),
                z + zn(&mut rng),
                dx + noise(&mut rng),
                dy + noise(&mut rng),
                dz + zn(&mut rng),
                ddx + noise(&mut rng),
                ddy + noise(&mut rng),
                ddz + zn(&mut rng),
            ];
            for (j, val) in vals.iter().enumerate() {
                data[(row, j)] = *val;
            }
        }
    }
    data
}

/// Samples of a Gaussian mixture with the given parameters.
fn sample_mixture(
    rng: &mut Rng,
    n: usize,
    priors: &[f64],
    means: &[DVector<f64>],
    covs: &[DMatrix<f64>],
) -> DMatrix<f64> {
    let d = means[0].len();
    let factors: Vec<DMatrix<f64>> = covs
        .iter()
        .map(|c| c.clone().cholesky().unwrap().l())
        .collect();
    let mut data = DMatrix::zeros(n, d);
    for i in 0..n {
        let u = rng.uniform();
        let mut acc = 0.0;
        let mut c = priors.len() - 1;
        for (k, &p) in priors.iter().enumerate() {
            acc += p;
            if u < acc {
                c = k;
                break;
            }
        }
        let z = DVector::from_fn(d, |_, _| rng.normal());
        let x = &means[c] + &factors[c] * z;
        data.set_row(i, &x.transpose());
    }
    data
}

fn sample_mean_cov(data: &DMatrix<f64>) -> (DVector<f64>, DMatrix<f64>) {
    let (n, d) = data.shape();
    let mut mean = DVector::zeros(d);
    for i in 0..n {
        for j in 0..d {
            mean[j] += data[(i, j)];
        }
    }
    mean /= n as f64;
    let mut cov = DMatrix::zeros(d, d);
    for i in 0..n {
        for p in 0..d {
            for q in 0..d {
                cov[(p, q)] += (data[(i, p)] - mean[p]) * (data[(i, q)] - mean[q]);
            }
        }
    }
    cov /= n as f64;
    (mean, cov)
}

/// `ln N(x | mu, S)` through an explicit inverse and determinant.
fn direct_log_gauss(x: &DVector<f64>, mu: &DVector<f64>, s: &DMatrix<f64>) -> f64 {
    let d = x.len() as f64;
    let inv = s.clone().try_inverse().unwrap();
    let diff = x - mu;
    let maha = (diff.transpose() * inv * &diff)[(0, 0)];
    -0.5 * (d * (2.0 * std::f64::consts::PI).ln() + s.determinant().ln() + maha)
}

fn min_max_eigen(m: &DMatrix<f64>) -> (f64, f64) {
    let e = SymmetricEigen::new(m.clone()).eigenvalues;
    (e.min(), e.max())
}

fn assert_spd(m: &DMatrix<f64>) {
    assert!(m.iter().all(|v| v.is_finite()), "non-finite: {m}");
    assert_eq!(m, &m.transpose(), "not symmetric");
    assert!(m.clone().cholesky().is_some(), "not positive definite: {m}");
}

fn assert_sym_psd(m: &DMatrix<f64>) {
    assert!(m.iter().all(|v| v.is_finite()), "non-finite: {m}");
    assert_eq!(m, &m.transpose(), "not symmetric");
    let (lo, hi) = min_max_eigen(m);
    assert!(
        lo >= -1e-12 * hi.abs().max(1e-300),
        "not PSD: min eigenvalue {lo}, max {hi}"
    );
}

fn bits(g: &Gmm) -> Vec<u64> {
    let mut v: Vec<u64> = g.priors.iter().map(|x| x.to_bits()).collect();
    for m in &g.means {
        v.extend(m.iter().map(|x| x.to_bits()));
    }
    for c in &g.covariances {
        v.extend(c.iter().map(|x| x.to_bits()));
    }
    v.push(g.log_likelihood.to_bits());
    v.push(g.iterations as u64);
    v
}

fn cfg(components: usize) -> GmmConfig {
    GmmConfig {
        components,
        ..GmmConfig::default()
    }
}

fn three_d_mixture(seed: u64, n: usize) -> DMatrix<f64> {
    let mut rng = Rng::new(seed);
    let means = [
        DVector::from_vec(vec![0.0, 0.0, 0.0]),
        DVector::from_vec(vec![2.0, 1.0, -1.0]),
        DVector::from_vec(vec![4.0, -1.0, 0.5]),
    ];
    let covs = [
        DMatrix::from_row_slice(3, 3, &[1.0, 0.3, 0.0, 0.3, 0.5, 0.1, 0.0, 0.1, 0.4]),
        DMatrix::from_row_slice(3, 3, &[0.6, -0.2, 0.1, -0.2, 0.8, 0.0, 0.1, 0.0, 0.3]),
        DMatrix::from_row_slice(3, 3, &[0.5, 0.0, 0.0, 0.0, 0.5, 0.2, 0.0, 0.2, 0.6]),
    ];
    sample_mixture(&mut rng, n, &[0.3, 0.3, 0.4], &means, &covs)
}

mod gmm {
    use super::*;

    #[test]
    fn gmm_one_component_is_the_sample_moments_plus_ridge() {
        // Three random coordinates and a constant fourth one.
        let data3 = three_d_mixture(11, 200);
        let data = DMatrix::from_fn(200, 4, |i, j| if j < 3 { data3[(i, j)] } else { -7.5 });
        let (mean, mut cov) = sample_mean_cov(&data);
        let var: Vec<f64> = (0..4).map(|j| cov[(j, j)]).collect();
        for j in 0..4 {
            cov[(j, j)] += 1e-6 * var[j] + VARIANCE_FLOOR;
        }
        for init in [GmmInit::TimeSplit, GmmInit::KMeansPlusPlus { seed: 5 }] {
            let g = Gmm::fit(&data, &GmmConfig { init, ..cfg(1) }).unwrap();
            assert_eq!(g.priors, vec![1.0]);
            assert_eq!(g.means[0][3], -7.5);
            assert_eq!(g.covariances[0][(3, 3)], VARIANCE_FLOOR);
            assert!((&g.means[0] - &mean).amax() < 1e-12);
            assert!((&g.covariances[0] - &cov).amax() < 1e-12);
            let direct_ll = (0..200)
                .map(|i| direct_log_gauss(&data.row(i).transpose(), &mean, &cov))
                .sum::<f64>()
                / 200.0;
            assert!((g.log_likelihood - direct_ll).abs() < 1e-10);
            assert!(g.iterations <= 2, "{}", g.iterations);
        }
    }

    #[test]
    fn gmm_em_recovers_two_separated_gaussians() {
        let mut rng = Rng::new(2024);
        let true_means = [
            DVector::from_vec(vec![0.0, 0.0, 0.0]),
            DVector::from_vec(vec![10.0, -5.0, 3.0]),
        ];
        let true_covs = [
            DMatrix::from_diagonal(&DVector::from_vec(vec![1.0, 0.5, 0.2])),
            DMatrix::from_row_slice(3, 3, &[1.5, 0.6, 0.0, 0.6, 1.0, -0.3, 0.0, -0.3, 0.8]),
        ];
        let data = sample_mixture(&mut rng, 3000, &[0.3, 0.7], &true_means, &true_covs);
        for init in [GmmInit::TimeSplit, GmmInit::KMeansPlusPlus { seed: 9 }] {
            let g = Gmm::fit(&data, &GmmConfig { init, ..cfg(2) }).unwrap();
            for (k, tm) in true_means.iter().enumerate() {
                let c = (0..2)
                    .min_by(|&a, &b| {
                        (&g.means[a] - tm)
                            .norm()
                            .total_cmp(&(&g.means[b] - tm).norm())
                    })
                    .unwrap();
                assert!((&g.means[c] - tm).amax() < 0.12, "mean {k}: {}", g.means[c]);
                assert!(
                    (&g.covariances[c] - &true_covs[k]).amax() < 0.15,
                    "cov {k}: {}",
                    g.covariances[c]
                );
                let p = [0.3, 0.7][k];
                assert!((g.priors[c] - p).abs() < 0.03, "prior {k}: {}", g.priors[c]);
            }
        }
    }

    #[test]
    fn gmm_log_likelihood_is_non_decreasing_and_reruns_agree() {
        let data = three_d_mixture(3, 400);
        let c = GmmConfig {
            init: GmmInit::KMeansPlusPlus { seed: 1 },
            ..cfg(3)
        };
        let (g, trace) = Gmm::fit_traced(&data, &c).unwrap();
        let h = &trace.log_likelihoods;
        assert_eq!(h.len(), g.iterations + 1);
        assert_eq!(*h.last().unwrap(), g.log_likelihood);
        assert!(h.len() > 5, "EM should take a few iterations here: {h:?}");
        for w in h.windows(2) {
            assert!(
                w[1] >= w[0] - 1e-12 * w[0].abs(),
                "decrease {} -> {}",
                w[0],
                w[1]
            );
        }
        assert!(h.last().unwrap() > &h[0]);
        // Stopping early reproduces the prefix of the history, bit for bit.
        for (m, &expected) in h.iter().enumerate().take(6) {
            let gm = Gmm::fit(
                &data,
                &GmmConfig {
                    max_iterations: m,
                    ..c.clone()
                },
            )
            .unwrap();
            assert_eq!(gm.iterations, m);
            assert_eq!(gm.log_likelihood.to_bits(), expected.to_bits());
        }
    }

    #[test]
    fn gmm_one_em_step_matches_an_independent_e_and_m_step() {
        let data = three_d_mixture(17, 300);
        let (n, d) = data.shape();
        let (_, global) = sample_mean_cov(&data);
        for init in [GmmInit::TimeSplit, GmmInit::KMeansPlusPlus { seed: 2 }] {
            let c = GmmConfig { init, ..cfg(3) };
            let g = Gmm::fit(
                &data,
                &GmmConfig {
                    max_iterations: 3,
                    ..c.clone()
                },
            )
            .unwrap();
            let g2 = Gmm::fit(
                &data,
                &GmmConfig {
                    max_iterations: 4,
                    ..c.clone()
                },
            )
            .unwrap();
            assert_eq!((g.iterations, g2.iterations), (3, 4));
            // E-step with explicit inverses and a hand-written log-sum-exp.
            let mut resp = DMatrix::zeros(n, 3);
            for i in 0..n {
                let x = data.row(i).transpose();
                let lw: Vec<f64> = (0..3)
                    .map(|k| {
                        g.priors[k].ln() + direct_log_gauss(&x, &g.means[k], &g.covariances[k])
                    })
                    .collect();
                let mx = lw.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
                let s: f64 = lw.iter().map(|v| (v - mx).exp()).sum();
                for k in 0..3 {
                    resp[(i, k)] = (lw[k] - mx).exp() / s;
                }
            }
            // M-step by the textbook formulas, plus the documented ridge.
            for k in 0..3 {
                let nk: f64 = resp.column(k).sum();
                assert!((g2.priors[k] - nk / n as f64).abs() < 1e-12);
                let mut mean = DVector::zeros(d);
                for i in 0..n {
                    mean += resp[(i, k)] * data.row(i).transpose();
                }
                mean /= nk;
                let mut cov = DMatrix::zeros(d, d);
                for i in 0..n {
                    let e = data.row(i).transpose() - &mean;
                    cov += resp[(i, k)] * &e * e.transpose();
                }
                cov /= nk;
                for j in 0..d {
                    cov[(j, j)] += 1e-6 * global[(j, j)] + VARIANCE_FLOOR;
                }
                assert!((&g2.means[k] - &mean).amax() < 1e-10, "{k}");
                assert!((&g2.covariances[k] - &cov).amax() < 1e-10, "{k}");
            }
        }
    }

    #[test]
    fn gmm_log_likelihood_equals_mean_log_pdf() {
        let data = walking_data(1);
        let g = Gmm::fit(&data, &GmmConfig::default()).unwrap();
        let n = data.nrows();
        let mean_lp = (0..n)
            .map(|i| g.log_pdf(&data.row(i).transpose()))
            .sum::<f64>()
            / n as f64;
        assert!((mean_lp - g.log_likelihood).abs() < 1e-9 * g.log_likelihood.abs());
    }

    #[test]
    fn gmm_log_pdf_and_responsibilities_match_direct_computation() {
        let data = three_d_mixture(8, 300);
        let g = Gmm::fit(&data, &cfg(3)).unwrap();
        let mut rng = Rng::new(4);
        for _ in 0..50 {
            let x = DVector::from_fn(3, |i, _| [2.0, 0.0, 0.0][i] + 2.0 * rng.normal());
            let terms: Vec<f64> = (0..3)
                .map(|k| g.priors[k] * direct_log_gauss(&x, &g.means[k], &g.covariances[k]).exp())
                .collect();
            let p: f64 = terms.iter().sum();
            assert!(
                (g.log_pdf(&x) - p.ln()).abs() < 1e-10,
                "{} vs {}",
                g.log_pdf(&x),
                p.ln()
            );
            let r = g.responsibilities(&x);
            for k in 0..3 {
                assert!((r[k] - terms[k] / p).abs() < 1e-12);
            }
        }
        // Far away every density underflows; the log-space forms stay finite.
        for scale in [1e3, 1e6, 1e100] {
            let x = DVector::from_element(3, scale);
            let lp = g.log_pdf(&x);
            assert!(lp.is_finite() && lp < -1e5, "{scale}: {lp}");
            let r = g.responsibilities(&x);
            assert!(r.iter().all(|v| v.is_finite() && *v >= 0.0));
            assert!((r.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        }
        assert!(g.log_pdf(&DVector::from_element(3, f64::NAN)).is_nan());
    }

    #[test]
    fn gmm_is_deterministic_bit_for_bit() {
        let data = walking_data(7);
        for init in [GmmInit::TimeSplit, GmmInit::KMeansPlusPlus { seed: 42 }] {
            let c = GmmConfig {
                init,
                ..GmmConfig::default()
            };
            let a = Gmm::fit(&data, &c).unwrap();
            let b = Gmm::fit(&data, &c).unwrap();
            assert_eq!(bits(&a), bits(&b));
        }
    }

    #[test]
    fn gmm_identical_samples_give_finite_pd_components() {
        let row = [0.5, -1.25, 3.0, 1e3];
        let data = DMatrix::from_fn(20, 4, |_, j| row[j]);
        for init in [GmmInit::TimeSplit, GmmInit::KMeansPlusPlus { seed: 0 }] {
            let g = Gmm::fit(&data, &GmmConfig { init, ..cfg(4) }).unwrap();
            assert!(g.log_likelihood.is_finite());
            assert!((g.priors.iter().sum::<f64>() - 1.0).abs() < 1e-15);
            for (m, c) in g.means.iter().zip(&g.covariances) {
                assert_eq!(
                    m.as_slice(),
                    &row,
                    "constant data must be reproduced exactly"
                );
                assert_spd(c);
                assert_eq!(c, &(DMatrix::identity(4, 4) * VARIANCE_FLOOR));
            }
            let gmr = Gmr::new(&g, 1).unwrap();
            for t in [0.5, 0.5 + 1e-3, 10.0, -1e6] {
                let (mu, cov) = gmr.predict(&[t]);
                assert!(mu.iter().all(|v| v.is_finite()));
                assert_eq!(mu.as_slice(), &row[1..]);
                assert_sym_psd(&cov);
            }
        }
    }

    #[test]
    fn gmm_constant_coordinates_stay_constant_and_pd() {
        let data = walking_data(3);
        let g = Gmm::fit(&data, &GmmConfig::default()).unwrap();
        assert_eq!(g.components(), 8);
        assert_eq!(g.dim(), 10);
        assert!((g.priors.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        for (m, c) in g.means.iter().zip(&g.covariances) {
            assert_eq!((m[3], m[6], m[9]), (0.8, 0.0, 0.0));
            assert_eq!(c[(3, 3)], VARIANCE_FLOOR);
            assert_spd(c);
        }
        assert!(g.log_likelihood.is_finite());
    }

    #[test]
    fn gmm_drops_components_that_lose_all_responsibility() {
        // Two distinct points, ten copies each, four components: k-means++ leaves two
        // clusters empty; they start from the global moments and lose every sample.
        let data = DMatrix::from_fn(20, 2, |i, j| if i < 10 { 0.0 } else { [1.0, 2.0][j] });
        let c = GmmConfig {
            init: GmmInit::KMeansPlusPlus { seed: 3 },
            ..cfg(4)
        };
        let (g, trace) = Gmm::fit_traced(&data, &c).unwrap();
        assert_eq!(trace.dropped.len(), 2, "{trace:?}");
        for &k in &trace.dropped {
            assert_eq!(g.priors[k], 0.0);
            assert_spd(&g.covariances[k]);
            assert_eq!(
                g.responsibilities(&DVector::from_vec(vec![0.0, 0.0]))[k],
                0.0
            );
        }
        assert!((g.priors.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        assert!(g.log_likelihood.is_finite());
        let gmr = Gmr::new(&g, 1).unwrap();
        let (mu, cov) = gmr.predict(&[1.0]);
        assert!((mu[0] - 2.0).abs() < 1e-9);
        assert_sym_psd(&cov);
        assert_eq!(gmr.weights(&[0.0]).len(), 4);
    }

    #[test]
    fn gmm_rejects_bad_input() {
        let data = three_d_mixture(1, 40);
        let mut nan = data.clone();
        nan[(7, 2)] = f64::NAN;
        assert!(matches!(
            Gmm::fit(&nan, &cfg(2)),
            Err(LearnError::NonFinite { what }) if what.contains("sample 7, coordinate 2")
        ));
        let mut inf = data.clone();
        inf[(0, 0)] = f64::INFINITY;
        assert!(matches!(
            Gmm::fit(&inf, &cfg(2)),
            Err(LearnError::NonFinite { .. })
        ));
        let huge = DMatrix::from_fn(10, 1, |i, _| if i % 2 == 0 { 1e300 } else { -1e300 });
        assert!(matches!(
            Gmm::fit(&huge, &cfg(1)),
            Err(LearnError::NonFinite { .. })
        ));
        assert_eq!(
            Gmm::fit(&data.rows(0, 9).into_owned(), &cfg(5)),
            Err(LearnError::TooFewSamples {
                components: 5,
                needed: 10,
                got: 9
            })
        );
        assert!(Gmm::fit(&data.rows(0, 10).into_owned(), &cfg(5)).is_ok());
        assert!(matches!(
            Gmm::fit(&data, &cfg(0)),
            Err(LearnError::Unusable(_))
        ));
        assert!(matches!(
            Gmm::fit(&DMatrix::zeros(10, 0), &cfg(1)),
            Err(LearnError::Unusable(_))
        ));
        for bad in [
            GmmConfig {
                regularization: -1.0,
                ..cfg(1)
            },
            GmmConfig {
                tolerance: f64::NAN,
                ..cfg(1)
            },
        ] {
            assert!(matches!(
                Gmm::fit(&data, &bad),
                Err(LearnError::Unusable(_))
            ));
        }
    }

    #[test]
    fn paper_sized_fit_is_monotone_and_keeps_every_component() {
        let c = GmmConfig::default();
        for bobbing in [false, true] {
            let data = walking_data_with_height(5, bobbing);
            let (g, trace) = Gmm::fit_traced(&data, &c).unwrap();
            assert!(trace.dropped.is_empty());
            for w in trace.log_likelihoods.windows(2) {
                assert!(
                    w[1] >= w[0] - 1e-12 * w[0].abs(),
                    "decrease {} -> {}",
                    w[0],
                    w[1]
                );
            }
            assert!(g.iterations > 0);
        }
    }
}

mod gmr {
    use super::*;

    /// The Gaussian conditional, computed with explicit inverses.
    fn conditional(
        mu: &DVector<f64>,
        s: &DMatrix<f64>,
        di: usize,
        x: &[f64],
    ) -> (DVector<f64>, DMatrix<f64>) {
        let d = mu.len();
        let dout = d - di;
        let s_ii = s.view((0, 0), (di, di)).into_owned();
        let s_oi = s.view((di, 0), (dout, di)).into_owned();
        let s_io = s.view((0, di), (di, dout)).into_owned();
        let s_oo = s.view((di, di), (dout, dout)).into_owned();
        let inv = s_ii.try_inverse().unwrap();
        let xv = DVector::from_column_slice(x);
        let mean = mu.rows(di, dout) + &s_oi * &inv * (xv - mu.rows(0, di));
        let cov = s_oo - &s_oi * &inv * &s_io;
        (mean, cov)
    }

    #[test]
    fn gmr_one_component_is_the_gaussian_conditional() {
        let data = walking_data(2);
        let g = Gmm::fit(&data, &cfg(1)).unwrap();
        for di in [1, 2, 4] {
            let gmr = Gmr::new(&g, di).unwrap();
            assert_eq!((gmr.input_dims(), gmr.output_dims()), (di, 10 - di));
            let mut rng = Rng::new(di as u64);
            for _ in 0..20 {
                let x: Vec<f64> = (0..di)
                    .map(|j| g.means[0][j] + 3.0 * g.covariances[0][(j, j)].sqrt() * rng.normal())
                    .collect();
                let (m, c) = gmr.predict(&x);
                let (em, ec) = conditional(&g.means[0], &g.covariances[0], di, &x);
                let scale = ec.amax();
                assert!((&m - &em).amax() < 1e-9, "{di}: {m} vs {em}");
                assert!((&c - &ec).amax() < 1e-8 * scale, "{di}: {c} vs {ec}");
                assert_sym_psd(&c);
            }
        }
    }

    #[test]
    fn gmr_mixture_matches_direct_moment_matching() {
        let data = three_d_mixture(21, 500);
        let g = Gmm::fit(&data, &cfg(3)).unwrap();
        let gmr = Gmr::new(&g, 1).unwrap();
        for t in [-1.0, 0.0, 0.7, 1.5, 2.2, 3.0, 4.5, 6.0] {
            // Weights from the input marginals' densities, directly.
            let dens: Vec<f64> = (0..3)
                .map(|k| {
                    let v = g.covariances[k][(0, 0)];
                    let mu = g.means[k][0];
                    g.priors[k] * (-(t - mu) * (t - mu) / (2.0 * v)).exp() / v.sqrt()
                })
                .collect();
            let total: f64 = dens.iter().sum();
            let h: Vec<f64> = dens.iter().map(|p| p / total).collect();
            let mut mean = DVector::zeros(2);
            let mut second = DMatrix::zeros(2, 2);
            for (k, &hk) in h.iter().enumerate() {
                let (mk, ck) = conditional(&g.means[k], &g.covariances[k], 1, &[t]);
                mean += hk * &mk;
                second += hk * (ck + &mk * mk.transpose());
            }
            let cov = second - &mean * mean.transpose();
            let (m, c) = gmr.predict(&[t]);
            assert!((&m - &mean).amax() < 1e-10, "t={t}: {m} vs {mean}");
            assert!((&c - &cov).amax() < 1e-9, "t={t}: {c} vs {cov}");
            let w = gmr.weights(&[t]);
            for k in 0..3 {
                assert!((w[k] - h[k]).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn gmr_tracks_the_demonstrated_mean() {
        let data = walking_data(4);
        let g = Gmm::fit(&data, &GmmConfig::default()).unwrap();
        let gmr = Gmr::new(&g, 1).unwrap();
        // Average of the demonstrations at each time step (they share the time grid).
        for s in (0..141).step_by(7) {
            let rows: Vec<usize> = (0..4).map(|d| d * 141 + s).collect();
            let t = data[(rows[0], 0)];
            let (m, c) = gmr.predict(&[t]);
            assert_sym_psd(&c);
            for j in 1..10 {
                let avg = rows.iter().map(|&r| data[(r, j)]).sum::<f64>() / 4.0;
                let range = data.column(j).max() - data.column(j).min();
                // 5 % of the coordinate's range, plus twice the noise level (the average
                // of four demonstrations still carries noise of std 5e-4).
                assert!(
                    (m[j - 1] - avg).abs() <= 0.05 * range + 2e-3,
                    "t={t} coordinate {j}: {} vs {avg} (range {range})",
                    m[j - 1]
                );
            }
            assert_eq!((m[2], m[5], m[8]), (0.8, 0.0, 0.0));
        }
    }

    #[test]
    fn gmr_far_outside_the_data_is_finite_and_nearest_component_wins() {
        let data = walking_data(6);
        let g = Gmm::fit(&data, &GmmConfig::default()).unwrap();
        let gmr = Gmr::new(&g, 1).unwrap();
        for t in [-50.0, 30.0, 1e6, -1e6, 1e150, 1e160, -1e200] {
            let (m, c) = gmr.predict(&[t]);
            assert!(m.iter().all(|v| v.is_finite()), "t={t}: {m}");
            assert_sym_psd(&c);
            let w = gmr.weights(&[t]);
            assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-12);
            // Far away the component with the widest time spread dominates, whether or not
            // the exponents overflow.
            if t.abs() >= 1e6 {
                let widest = (0..8)
                    .max_by(|&a, &b| g.covariances[a][(0, 0)].total_cmp(&g.covariances[b][(0, 0)]))
                    .unwrap();
                assert_eq!(w[widest], 1.0, "t={t}: {w:?}");
            }
        }
        assert!(gmr.predict(&[f64::NAN]).0.iter().all(|v| v.is_nan()));
    }

    #[test]
    fn gmr_ignores_dropped_components_and_checks_its_input() {
        let good = Gmm::fit(&three_d_mixture(5, 100), &cfg(2)).unwrap();
        let mut g = good.clone();
        g.priors.push(0.0);
        g.means.push(DVector::zeros(3));
        g.covariances.push(DMatrix::from_element(3, 3, -1.0)); // not PD, but unused
        let a = Gmr::new(&good, 1).unwrap();
        let b = Gmr::new(&g, 1).unwrap();
        assert_eq!(a.predict(&[1.0]), b.predict(&[1.0]));
        assert_eq!(b.weights(&[1.0])[2], 0.0);

        assert!(matches!(Gmr::new(&good, 0), Err(LearnError::Unusable(_))));
        assert!(matches!(Gmr::new(&good, 3), Err(LearnError::Unusable(_))));
        let mut bad = good.clone();
        bad.covariances[1][(0, 0)] = -1.0;
        assert!(matches!(
            Gmr::new(&bad, 1),
            Err(LearnError::NotPositiveDefinite { .. })
        ));
        let mut bad = good.clone();
        bad.means[0][1] = f64::NAN;
        assert!(matches!(
            Gmr::new(&bad, 1),
            Err(LearnError::NonFinite { .. })
        ));
        let mut bad = good.clone();
        bad.priors = vec![0.0, 0.0];
        assert!(matches!(Gmr::new(&bad, 1), Err(LearnError::Unusable(_))));
        assert!(matches!(
            a.try_predict(&[1.0, 2.0]),
            Err(LearnError::Unusable(_))
        ));
        assert!(matches!(
            a.try_predict(&[f64::INFINITY]),
            Err(LearnError::NonFinite { .. })
        ));
        assert_eq!(a.try_predict(&[1.0]).unwrap(), a.predict(&[1.0]));
    }

    mod properties {
        use super::*;
        use proptest::prelude::*;
        use safegait::util::rng::Rng;

        proptest! {
            #![proptest_config(ProptestConfig { cases: 48, failure_persistence: None, rng_seed: proptest::test_runner::RngSeed::Fixed(20261216), ..ProptestConfig::default() })]

            /// Any finite data (including constant or duplicated columns) gives a valid
            /// mixture, and GMR of it is finite and PSD at any finite time.
            #[test]
            fn gmr_of_any_fit_is_finite_and_psd(
                n in 8usize..60,
                d in 2usize..5,
                k in 1usize..4,
                seed in any::<u64>(),
                constant_col in 0usize..6,
                spread in prop_oneof![Just(0.0), 1e-6f64..1e3],
                kmeans in any::<bool>(),
                queries in proptest::collection::vec(-1e8f64..1e8, 4),
            ) {
                let mut rng = Rng::new(seed);
                let mut data = DMatrix::from_fn(n, d, |_, _| spread * rng.normal());
                if constant_col < d {
                    data.column_mut(constant_col).fill(2.5);
                }
                if d > 2 {
                    let c0 = data.column(0).clone_owned();
                    data.set_column(d - 1, &(c0 * 3.0));
                }
                let init = if kmeans { GmmInit::KMeansPlusPlus { seed } } else { GmmInit::TimeSplit };
                let g = Gmm::fit(&data, &GmmConfig { components: k, init, ..GmmConfig::default() }).unwrap();
                prop_assert!(g.log_likelihood.is_finite());
                prop_assert!((g.priors.iter().sum::<f64>() - 1.0).abs() < 1e-12);
                for c in &g.covariances {
                    prop_assert!(c.clone().cholesky().is_some());
                }
                let gmr = Gmr::new(&g, 1).unwrap();
                for q in queries {
                    let (m, c) = gmr.predict(&[q]);
                    prop_assert!(m.iter().all(|v| v.is_finite()));
                    prop_assert!(c.iter().all(|v| v.is_finite()));
                    prop_assert_eq!(&c, &c.transpose());
                    let (lo, hi) = min_max_eigen(&c);
                    prop_assert!(lo >= -1e-10 * hi.abs().max(1e-300), "min eig {} max {}", lo, hi);
                }
            }
        }
    }
}

//! Tests of the QP layer: the Goldfarb–Idnani solver against Clarabel and against the KKT
//! conditions evaluated by plain arithmetic.
//!
//! All tests live in module `qp` so that `cargo test -p safegait qp` selects them.

// Index loops mirror the matrix formulas the tests check, which reads better than iterator
// chains over several arrays at once.
#[allow(clippy::needless_range_loop)]
mod qp {
    use nalgebra::DMatrix;
    use proptest::prelude::*;
    use safegait::qp::{
        ActiveSetSolver, DenseQp, GiSettings, QpError, kkt_residuals, solve_reference,
    };

    // ----------------------------------------------------------------------------------
    // Test data
    // ----------------------------------------------------------------------------------

    /// SplitMix64: a tiny self-contained generator so the tests do not depend on any other
    /// module's random streams.
    struct Gen(u64);

    impl Gen {
        fn next_u64(&mut self) -> u64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        }
        fn uniform(&mut self) -> f64 {
            (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
        }
        fn range(&mut self, lo: f64, hi: f64) -> f64 {
            lo + (hi - lo) * self.uniform()
        }
        fn normal(&mut self) -> f64 {
            let u1 = self.uniform().max(1e-300);
            let u2 = self.uniform();
            (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
        }
        fn normal_vec(&mut self, n: usize) -> Vec<f64> {
            (0..n).map(|_| self.normal()).collect()
        }
        fn below(&mut self, n: usize) -> usize {
            (self.next_u64() % n as u64) as usize
        }
    }

    /// A QP `min 1/2 x'Hx + f'x  s.t.  A x >= b,  E x = d`.
    #[derive(Clone)]
    struct Problem {
        h: DMatrix<f64>,
        f: Vec<f64>,
        a: DMatrix<f64>,
        b: Vec<f64>,
        e: DMatrix<f64>,
        d: Vec<f64>,
    }

    impl Problem {
        fn n(&self) -> usize {
            self.h.nrows()
        }
        fn eq(&self) -> Option<(&DMatrix<f64>, &[f64])> {
            if self.e.nrows() > 0 {
                Some((&self.e, &self.d))
            } else {
                None
            }
        }
        fn row(&self, i: usize) -> Vec<f64> {
            self.a.row(i).iter().copied().collect()
        }
        fn eq_row(&self, i: usize) -> Vec<f64> {
            self.e.row(i).iter().copied().collect()
        }
    }

    /// Random SPD matrix `Q diag(lambda) Q^T` with eigenvalues log-uniform in `[1, cond]`
    /// (both ends attained), or a low-rank `c M M^T + I` with the same condition number.
    /// The smallest eigenvalue is 1 so that `x` itself is well determined by the objective
    /// and an x-comparison between solvers is meaningful.
    fn random_spd(g: &mut Gen, n: usize, cond: f64) -> DMatrix<f64> {
        if g.uniform() < 0.3 && n > 2 {
            let k = 1 + g.below(n - 1);
            let m = DMatrix::from_fn(n, k, |_, _| g.normal());
            let mmt = &m * m.transpose();
            let top = mmt.symmetric_eigenvalues().max();
            // Smallest eigenvalue 1, largest cond.
            let h = mmt * ((cond - 1.0) / top) + DMatrix::identity(n, n);
            return (&h + h.transpose()) * 0.5;
        }
        let gm = DMatrix::from_fn(n, n, |_, _| g.normal());
        let q = gm.qr().q();
        let lam: Vec<f64> = (0..n)
            .map(|i| match i {
                0 => 1.0,
                1 => cond,
                _ => cond.powf(g.uniform()),
            })
            .collect();
        let d = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(lam));
        let h = &q * d * q.transpose();
        (&h + h.transpose()) * 0.5
    }

    /// Random feasible problem: rows satisfied at a random `x0` with random slack (about a
    /// third with zero slack, so they are active or weakly active), the unconstrained
    /// minimiser pushed away so that many rows bind.
    fn random_problem(g: &mut Gen, n: usize, m: usize, p: usize, cond: f64) -> Problem {
        let h = random_spd(g, n, cond);
        let x0 = g.normal_vec(n);
        let mut a = DMatrix::zeros(m, n);
        let mut b = vec![0.0; m];
        for i in 0..m {
            let scale = 10f64.powf(g.range(-1.0, 1.0));
            // A third of the rows are zero at the end and a third at the start, as the
            // planner's rows of one axis are (the solver skips such entries).
            let (lo, hi) = match g.below(3) {
                0 => (0, n),
                1 => (0, n.div_ceil(2)),
                _ => (n / 3, n),
            };
            let mut ax0 = 0.0;
            for j in lo..hi {
                a[(i, j)] = scale * g.normal();
                ax0 += a[(i, j)] * x0[j];
            }
            let norm = a.row(i).norm();
            let slack = if g.uniform() < 0.35 {
                0.0
            } else {
                g.uniform() * norm
            };
            b[i] = ax0 - slack;
        }
        let mut e = DMatrix::zeros(p, n);
        let mut d = vec![0.0; p];
        for i in 0..p {
            let mut ex0 = 0.0;
            for j in 0..n {
                e[(i, j)] = g.normal();
                ex0 += e[(i, j)] * x0[j];
            }
            d[i] = ex0;
        }
        // Unconstrained minimiser at x0 + 3 * random direction: f = -H x_u.
        let dir = g.normal_vec(n);
        let xu: Vec<f64> = x0.iter().zip(&dir).map(|(x, v)| x + 3.0 * v).collect();
        let xu = nalgebra::DVector::from_vec(xu);
        let f: Vec<f64> = (-(&h * xu)).iter().copied().collect();
        Problem { h, f, a, b, e, d }
    }

    /// GI result with multipliers in the reference's layout.
    struct GiOut {
        x: Vec<f64>,
        y: Vec<f64>,
        y_eq: Vec<f64>,
        objective: f64,
        iterations: usize,
        active: Vec<usize>,
    }

    /// Rows are added as: equalities first (indices `0..p`), then inequalities.
    fn solve_gi(pr: &Problem) -> Result<GiOut, QpError> {
        let qp = DenseQp::new(&pr.h)?;
        let mut s = ActiveSetSolver::new(&qp, &pr.f, GiSettings::default());
        add_all(&mut s, pr);
        s.solve()?;
        Ok(collect(&s, pr))
    }

    fn add_all(s: &mut ActiveSetSolver<&DenseQp>, pr: &Problem) {
        for i in 0..pr.e.nrows() {
            s.add_equality(&pr.eq_row(i), pr.d[i]);
        }
        for i in 0..pr.a.nrows() {
            s.add_row(&pr.row(i), pr.b[i]);
        }
    }

    fn collect(s: &ActiveSetSolver<&DenseQp>, pr: &Problem) -> GiOut {
        let p = pr.e.nrows();
        let m = pr.a.nrows();
        GiOut {
            x: s.x().to_vec(),
            y: (0..m).map(|i| s.multiplier(p + i)).collect(),
            y_eq: (0..p).map(|i| s.multiplier(i)).collect(),
            objective: s.objective(),
            iterations: s.iterations(),
            active: s.active_rows().to_vec(),
        }
    }

    fn inf_norm(v: &[f64]) -> f64 {
        v.iter().fold(0.0, |m: f64, x| m.max(x.abs()))
    }

    fn max_diff(a: &[f64], b: &[f64]) -> f64 {
        assert_eq!(a.len(), b.len());
        a.iter()
            .zip(b)
            .fold(0.0, |m: f64, (x, y)| m.max((x - y).abs()))
    }

    /// Scaled KKT residuals of a solution: stationarity relative to the size of the terms
    /// that cancel in it, feasibility and complementarity relative to the row scale.
    fn scaled_kkt(pr: &Problem, x: &[f64], y: &[f64], y_eq: &[f64]) -> (f64, f64, f64, f64) {
        let k = kkt_residuals(&pr.h, &pr.f, &pr.a, &pr.b, pr.eq(), x, y, y_eq);
        let n = pr.n();
        let xs = nalgebra::DVector::from_column_slice(x);
        let hx = &pr.h * &xs;
        let mut term: f64 = inf_norm(hx.as_slice()).max(inf_norm(&pr.f)).max(1.0);
        let mut aty = vec![0.0; n];
        for i in 0..pr.a.nrows() {
            for j in 0..n {
                aty[j] += (pr.a[(i, j)] * y[i]).abs();
            }
        }
        for i in 0..pr.e.nrows() {
            for j in 0..n {
                aty[j] += (pr.e[(i, j)] * y_eq[i]).abs();
            }
        }
        term = term.max(inf_norm(&aty));
        let row_scale = (0..pr.a.nrows())
            .map(|i| pr.a.row(i).norm() * (1.0 + inf_norm(x)) + pr.b[i].abs())
            .chain((0..pr.e.nrows()).map(|i| pr.e.row(i).norm() * (1.0 + inf_norm(x))))
            .fold(1.0, f64::max);
        let ymax = inf_norm(y).max(inf_norm(y_eq)).max(1.0);
        (
            k.stationarity / term,
            k.primal_infeasibility / row_scale,
            k.dual_infeasibility / ymax,
            k.complementarity / (row_scale * ymax),
        )
    }

    fn assert_kkt(pr: &Problem, x: &[f64], y: &[f64], y_eq: &[f64], tol: f64) {
        assert!(x.iter().all(|v| v.is_finite()), "non-finite x");
        assert!(y.iter().chain(y_eq).all(|v| v.is_finite()), "non-finite y");
        let (st, pf, df, co) = scaled_kkt(pr, x, y, y_eq);
        assert!(
            st <= tol && pf <= tol && df == 0.0 && co <= tol,
            "KKT residuals too large: stationarity {st:e}, primal {pf:e}, dual {df:e}, compl {co:e}"
        );
    }

    /// How far Clarabel's answer may lie from the optimum, by its own suboptimality.
    ///
    /// For the optimum `x*` with multipliers `y*` (here GI's, whose KKT residuals are
    /// checked separately), strong convexity and `grad(x*) = A^T y* + E^T y_eq*` give, for
    /// any `x`: `1/2 |x - x*|_H^2 <= obj(x) - obj(x*) + sum_i y*_i max(0, b_i - a_i^T x)
    /// + |y_eq*|^T |E x - d|`. Returns `(lhs, rhs)` of that inequality for `x` = Clarabel's
    /// point; `lhs <= rhs` (up to rounding) is a rigorous check that both answers are the
    /// same optimum even where the interior-point iterate is not accurate in `x`.
    fn suboptimality_bound(pr: &Problem, gi: &GiOut, x: &[f64], obj_x: f64) -> (f64, f64) {
        let n = pr.n();
        let dx: Vec<f64> = (0..n).map(|j| x[j] - gi.x[j]).collect();
        let hdx = &pr.h * nalgebra::DVector::from_column_slice(&dx);
        let lhs = 0.5 * dx.iter().zip(hdx.iter()).map(|(a, b)| a * b).sum::<f64>();
        let mut rhs = obj_x - gi.objective;
        for i in 0..pr.a.nrows() {
            let ax: f64 = (0..n).map(|j| pr.a[(i, j)] * x[j]).sum();
            rhs += gi.y[i] * (pr.b[i] - ax).max(0.0);
        }
        for i in 0..pr.e.nrows() {
            let ex: f64 = (0..n).map(|j| pr.e[(i, j)] * x[j]).sum();
            rhs += gi.y_eq[i].abs() * (ex - pr.d[i]).abs();
        }
        (lhs, rhs)
    }

    /// Scale for objective comparisons: the objective is a difference of `1/2 x'Hx` and
    /// `-f'x`, which can both be far larger than their sum, and its rounding error scales
    /// with them.
    fn objective_scale(pr: &Problem, x: &[f64]) -> f64 {
        let xv = nalgebra::DVector::from_column_slice(x);
        let xhx = xv.dot(&(&pr.h * &xv));
        let fx: f64 = x.iter().zip(&pr.f).map(|(a, b)| a * b).sum();
        1.0 + 0.5 * xhx.abs() + fx.abs()
    }

    /// Outcome of comparing GI with Clarabel on one problem.
    struct Comparison {
        /// `|x_gi - x_cl|_inf / (1 + |x_cl|_inf)`.
        dx: f64,
        /// `|obj_gi - obj_cl| / (1 + |x'Hx|/2 + |f'x|)`.
        dobj: f64,
        /// Whether the x-comparison needed the suboptimality bound (Clarabel's point not
        /// polished to better than `x_tol`).
        used_bound: bool,
        /// Clarabel returned an error (only GI's KKT residuals were checked).
        reference_failed: bool,
    }

    /// GI against Clarabel: GI's KKT residuals tiny; x within `x_tol` (relative) of
    /// Clarabel's, or else Clarabel's distance from GI's point explained by Clarabel's own
    /// suboptimality; Clarabel's objective at most `1e-8` (relative) above GI's, and GI's no
    /// worse than Clarabel's up to Clarabel's constraint violation priced at GI's multipliers.
    fn compare_with_reference(pr: &Problem, x_tol: f64) -> Comparison {
        compare_with_reference_tol(pr, x_tol, 1e-8, 1e-9)
    }

    /// [`compare_with_reference`] with a given tolerance on Clarabel's objective excess
    /// (which depends on Clarabel's accuracy only: GI's own optimality is the KKT check).
    /// `kkt_tol` bounds GI's scaled KKT residuals.
    fn compare_with_reference_tol(
        pr: &Problem,
        x_tol: f64,
        obj_tol: f64,
        kkt_tol: f64,
    ) -> Comparison {
        let gi = solve_gi(pr).expect("GI solves a feasible problem");
        assert_kkt(pr, &gi.x, &gi.y, &gi.y_eq, kkt_tol);
        let cl = match solve_reference(&pr.h, &pr.f, &pr.a, &pr.b, pr.eq()) {
            Ok(cl) => cl,
            // Clarabel can fail on feasible problems without a strictly feasible point (the
            // generator makes some whose feasible set is a single point); GI's KKT check is
            // then the whole verdict.
            Err(QpError::Infeasible { .. }) | Err(QpError::SolverFailed(_)) => {
                return Comparison {
                    dx: 0.0,
                    dobj: 0.0,
                    used_bound: false,
                    reference_failed: true,
                };
            }
            Err(e) => panic!("reference solver: {e}"),
        };
        let xscale = 1.0 + inf_norm(&cl.x);
        let objscale = objective_scale(pr, &gi.x);
        let dx = max_diff(&gi.x, &cl.x) / xscale;
        let dobj = (gi.objective - cl.objective).abs() / objscale;
        let (lhs, rhs) = suboptimality_bound(pr, &gi, &cl.x, cl.objective);
        // Rounding allowance: of the objective itself, and of the row residuals (~eps |a||x|
        // even for an exact solution) priced at the multipliers, which can be huge.
        let xinf = inf_norm(&gi.x);
        let mut priced = 0.0;
        for i in 0..pr.a.nrows() {
            let a1: f64 = pr.a.row(i).iter().map(|v| v.abs()).sum();
            priced += gi.y[i].abs() * (a1 * xinf + pr.b[i].abs());
        }
        for i in 0..pr.e.nrows() {
            let e1: f64 = pr.e.row(i).iter().map(|v| v.abs()).sum();
            priced += gi.y_eq[i].abs() * (e1 * xinf + pr.d[i].abs());
        }
        assert!(
            lhs <= rhs + 1e-12 * (objscale + priced),
            "Clarabel's point is farther from GI's than its suboptimality allows: {lhs:e} > {rhs:e}"
        );
        // Beyond x_tol only the bound above vouches for the agreement (Clarabel could not be
        // polished, e.g. on near-duplicate rows, and its iterate is that far off).
        let used_bound = dx > x_tol;
        // Clarabel not much worse than GI (GI much better would mean GI's point is
        // infeasible or its objective wrong); GI not worse than Clarabel is the bound above.
        assert!(
            (cl.objective - gi.objective) / (objscale + 1e-4 * priced) <= obj_tol,
            "Clarabel's objective {} exceeds GI's {} by {dobj:e} (relative)",
            cl.objective,
            gi.objective
        );
        Comparison {
            dx,
            dobj,
            used_bound,
            reference_failed: false,
        }
    }

    /// Check a Farkas certificate by direct arithmetic: non-negative weights on inequality
    /// rows, `sum y_i a_i = 0` (relative to the size of the terms) and `sum y_i b_i > 0`.
    /// `rows` / `rhs` / `is_eq` describe the rows in the solver's index space.
    fn verify_certificate(
        rows: &[Vec<f64>],
        rhs: &[f64],
        is_eq: &[bool],
        violated_row: usize,
        cert: &[(usize, f64)],
    ) {
        assert!(!cert.is_empty(), "empty certificate");
        assert!(
            cert.iter().any(|&(i, _)| i == violated_row),
            "certificate misses the violated row"
        );
        let n = rows[0].len();
        let mut sum_a = vec![0.0; n];
        let mut size = vec![0.0; n];
        let mut sum_b = 0.0;
        let mut size_b = 0.0;
        for &(i, w) in cert {
            assert!(w.is_finite());
            if !is_eq[i] {
                assert!(w >= 0.0, "negative weight {w} on inequality row {i}");
            }
            for j in 0..n {
                sum_a[j] += w * rows[i][j];
                size[j] += (w * rows[i][j]).abs();
            }
            sum_b += w * rhs[i];
            size_b += (w * rhs[i]).abs();
        }
        let res = inf_norm(&sum_a) / inf_norm(&size).max(f64::MIN_POSITIVE);
        assert!(res <= 1e-9, "sum y_i a_i is not zero: relative {res:e}");
        assert!(
            sum_b > 1e-9 * size_b.max(1e-300),
            "sum y_i b_i = {sum_b:e} is not positive"
        );
    }

    // ----------------------------------------------------------------------------------
    // Random problems against Clarabel
    // ----------------------------------------------------------------------------------

    proptest! {
        #![proptest_config(ProptestConfig { cases: 512, failure_persistence: None, rng_seed: proptest::test_runner::RngSeed::Fixed(20261216), ..ProptestConfig::default() })]

        #[test]
        fn gi_matches_clarabel_on_random_qps(
            seed in any::<u64>(),
            n in 2usize..=40,
            m in 0usize..=120,
            with_eq in any::<bool>(),
            log_cond in 0.0f64..8.0,
        ) {
            let mut g = Gen(seed);
            let p = if with_eq { g.below(n / 2 + 1).min(6) } else { 0 };
            let pr = random_problem(&mut g, n, m, p, 10f64.powf(log_cond));
            compare_with_reference(&pr, 1e-6);
        }

        #[test]
        fn incremental_solves_equal_cold_solve(
            seed in any::<u64>(),
            n in 2usize..=30,
            m in 1usize..=100,
            chunks in 1usize..=4,
            log_cond in 0.0f64..6.0,
        ) {
            let mut g = Gen(seed);
            let p = g.below(3).min(n - 1);
            let pr = random_problem(&mut g, n, m, p, 10f64.powf(log_cond));
            let cold = solve_gi(&pr).unwrap();

            let qp = DenseQp::new(&pr.h).unwrap();
            let mut s = ActiveSetSolver::new(&qp, &pr.f, GiSettings::default());
            // Inequalities arrive in chunks; the equalities arrive with the second chunk,
            // i.e. after some inequalities are already active. Indices differ from the cold
            // solve, so compare x and the objective.
            let mut start = 0;
            for c in 0..chunks {
                let end = if c + 1 == chunks { m } else { m * (c + 1) / chunks };
                if c == 1.min(chunks - 1) {
                    for i in 0..p {
                        s.add_equality(&pr.eq_row(i), pr.d[i]);
                    }
                }
                for i in start..end {
                    s.add_row(&pr.row(i), pr.b[i]);
                }
                start = end;
                s.solve().unwrap();
            }
            let xscale = 1.0 + inf_norm(&cold.x);
            let dx = max_diff(s.x(), &cold.x) / xscale;
            prop_assert!(dx <= 1e-9, "incremental x differs from cold by {:e}", dx);
            let dobj = (s.objective() - cold.objective).abs() / objective_scale(&pr, &cold.x);
            prop_assert!(dobj <= 1e-9, "objective differs by {:e} (relative)", dobj);
        }

        #[test]
        fn warm_start_equals_cold_and_saves_iterations(
            seed in any::<u64>(),
            n in 2usize..=40,
            m in 1usize..=120,
            log_cond in 0.0f64..6.0,
        ) {
            let mut g = Gen(seed);
            let p = g.below(3).min(n - 1);
            let pr = random_problem(&mut g, n, m, p, 10f64.powf(log_cond));
            let cold = solve_gi(&pr).unwrap();

            let qp = DenseQp::new(&pr.h).unwrap();
            let mut s = ActiveSetSolver::new(&qp, &pr.f, GiSettings::default());
            add_all(&mut s, &pr);
            s.warm_start(&cold.active).unwrap();
            s.solve().unwrap();
            let warm = collect(&s, &pr);
            let xscale = 1.0 + inf_norm(&cold.x);
            prop_assert!(max_diff(&warm.x, &cold.x) / xscale <= 1e-9);
            if !cold.active.is_empty() {
                prop_assert!(warm.iterations < cold.iterations,
                    "warm {} vs cold {} iterations", warm.iterations, cold.iterations);
            }

            // Warm start from the active set of a *similar* problem (perturbed f): the result
            // must be the cold solution of the perturbed problem.
            let mut pr2 = pr.clone();
            for v in pr2.f.iter_mut() {
                *v += 0.3 * g.normal() * (1.0 + v.abs());
            }
            let cold2 = solve_gi(&pr2).unwrap();
            s.reset(&pr2.f);
            add_all(&mut s, &pr2);
            s.warm_start(&cold.active).unwrap();
            s.solve().unwrap();
            let xscale2 = 1.0 + inf_norm(&cold2.x);
            prop_assert!(max_diff(s.x(), &cold2.x) / xscale2 <= 1e-9);
            let out = collect(&s, &pr2);
            assert_kkt(&pr2, &out.x, &out.y, &out.y_eq, 1e-9);
        }

        #[test]
        fn carried_factorisation_equals_cold_solves(
            seed in any::<u64>(),
            n in 2usize..=30,
            m in 2usize..=100,
            log_cond in 0.0f64..6.0,
        ) {
            // A chain of problems with the same rows and new bounds and linear terms, each
            // warm-started with the previous active set (as the planner replans): the
            // factorisation is carried over, and every solution is the cold one.
            let mut g = Gen(seed);
            let pr = random_problem(&mut g, n, m, 0, 10f64.powf(log_cond));
            let qp = DenseQp::new(&pr.h).unwrap();
            let settings = GiSettings { factor_reuse_limit: 1000, ..GiSettings::default() };
            let mut s = ActiveSetSolver::new(&qp, &pr.f, settings);
            add_all(&mut s, &pr);
            s.solve().unwrap();
            let mut prev = pr.clone();
            for step in 0..20 {
                let mut next = prev.clone();
                for v in next.f.iter_mut() {
                    *v += 0.1 * g.normal() * (1.0 + v.abs());
                }
                for v in next.b.iter_mut() {
                    *v += 0.05 * g.normal() * (1.0 + v.abs());
                }
                let Ok(cold) = solve_gi(&next) else {
                    // An infeasible perturbation: start the chain again from the last one.
                    continue;
                };
                let order = s.active_rows().to_vec();
                s.reset(&next.f);
                add_all(&mut s, &next);
                s.warm_start(&order).unwrap();
                prop_assert_eq!(s.reused_rows(), order.len(), "step {}", step);
                s.solve().unwrap();
                let out = collect(&s, &next);
                let xscale = 1.0 + inf_norm(&cold.x);
                prop_assert!(max_diff(&out.x, &cold.x) / xscale <= 1e-8,
                    "step {}: {}", step, max_diff(&out.x, &cold.x) / xscale);
                assert_kkt(&next, &out.x, &out.y, &out.y_eq, 1e-8);
                prev = next;
            }
        }

        #[test]
        fn unrefined_solves_in_a_row_generation_match_cold_solves(
            seed in any::<u64>(),
            n in 2usize..=30,
            m in 4usize..=100,
            log_cond in 0.0f64..6.0,
        ) {
            // As the planner's coarse scans use it: rows arrive in batches, each batch
            // solved without the drift-free refinement, then one refined solve. Every
            // unrefined point is feasible within the tolerance, and the refined end point
            // is the cold optimum of all rows.
            let mut g = Gen(seed);
            let pr = random_problem(&mut g, n, m, 0, 10f64.powf(log_cond));
            let cold = solve_gi(&pr);
            prop_assume!(cold.is_ok());
            let cold = cold.unwrap();
            let qp = DenseQp::new(&pr.h).unwrap();
            let mut s = ActiveSetSolver::new(&qp, &pr.f, GiSettings::default());
            let batch = m.div_ceil(3);
            for start in (0..m).step_by(batch) {
                for i in start..(start + batch).min(m) {
                    s.add_row(&pr.row(i), pr.b[i]);
                }
                s.solve_unrefined().unwrap();
                let x = s.x().to_vec();
                for i in 0..(start + batch).min(m) {
                    let row = pr.row(i);
                    let slack: f64 = row.iter().zip(&x).map(|(a, v)| a * v).sum::<f64>() - pr.b[i];
                    let scale = 1.0 + pr.b[i].abs() + inf_norm(&x) * inf_norm(&row);
                    prop_assert!(slack >= -1e-8 * scale, "row {}: {}", i, slack);
                }
            }
            s.solve().unwrap();
            let out = collect(&s, &pr);
            let xscale = 1.0 + inf_norm(&cold.x);
            prop_assert!(max_diff(&out.x, &cold.x) / xscale <= 1e-8,
                "{}", max_diff(&out.x, &cold.x) / xscale);
            assert_kkt(&pr, &out.x, &out.y, &out.y_eq, 1e-8);
        }

        #[test]
        fn a_changed_row_stops_the_carried_factorisation(
            seed in any::<u64>(),
            n in 3usize..=20,
            m in 4usize..=60,
        ) {
            let mut g = Gen(seed);
            let pr = random_problem(&mut g, n, m, 0, 100.0);
            let qp = DenseQp::new(&pr.h).unwrap();
            let mut s = ActiveSetSolver::new(&qp, &pr.f, GiSettings::default());
            add_all(&mut s, &pr);
            s.solve().unwrap();
            let order = s.active_rows().to_vec();
            prop_assume!(order.len() >= 2);
            // The second active row moves: only the first keeps its factorisation.
            let mut next = pr.clone();
            let moved = order[1];
            next.a[(moved, 0)] += 0.25;
            let Ok(cold) = solve_gi(&next) else { return Ok(()) };
            s.reset(&next.f);
            add_all(&mut s, &next);
            s.warm_start(&order).unwrap();
            prop_assert_eq!(s.reused_rows(), 1);
            s.solve().unwrap();
            let xscale = 1.0 + inf_norm(&cold.x);
            prop_assert!(max_diff(s.x(), &cold.x) / xscale <= 1e-8);

            // Without a warm start the kept factorisation is dropped, not misused.
            s.reset(&pr.f);
            add_all(&mut s, &pr);
            s.solve().unwrap();
            let cold0 = solve_gi(&pr).unwrap();
            prop_assert!(max_diff(s.x(), &cold0.x) / (1.0 + inf_norm(&cold0.x)) <= 1e-8);
        }

        #[test]
        fn warm_start_between_incremental_solves(
            seed in any::<u64>(),
            n in 2usize..=30,
            m in 2usize..=100,
        ) {
            let mut g = Gen(seed);
            let cond = 10f64.powf(g.range(0.0, 6.0));
            let pr = random_problem(&mut g, n, m, 0, cond);
            let cold = solve_gi(&pr).unwrap();
            let qp = DenseQp::new(&pr.h).unwrap();
            let mut s = ActiveSetSolver::new(&qp, &pr.f, GiSettings::default());
            for i in 0..m / 2 {
                s.add_row(&pr.row(i), pr.b[i]);
            }
            s.solve().unwrap();
            for i in m / 2..m {
                s.add_row(&pr.row(i), pr.b[i]);
            }
            // Same index space as the cold solve (no equalities): activate its rows on top of
            // the current active set, then continue.
            s.warm_start(&cold.active).unwrap();
            s.solve().unwrap();
            let xscale = 1.0 + inf_norm(&cold.x);
            prop_assert!(max_diff(s.x(), &cold.x) / xscale <= 1e-9);
        }

        /// Rows with near-copies (relative perturbation 1e-14..1e-4, consistent right-hand
        /// side): nearly dependent active sets.
        #[test]
        fn near_duplicate_rows(
            seed in any::<u64>(),
            n in 2usize..=25,
            m in 1usize..=40,
        ) {
            let pr = near_duplicate_problem(seed, n, m);
            // Clarabel itself is only accurate to ~1e-8 in the objective on these rows. GI
            // takes a copy independent by less than 1e-8 (`DEPENDENCE_REL_TOL`) as a
            // consequence of its original, which leaves residuals up to ~1e-8 (scaled).
            compare_with_reference_tol(&pr, 1e-6, 1e-6, 1e-7);
        }

        #[test]
        fn random_infeasible_systems_give_valid_certificates(
            seed in any::<u64>(),
            n in 2usize..=20,
            k in 1usize..=8,
            extra in 0usize..=40,
            with_eq in any::<bool>(),
        ) {
            let mut g = Gen(seed);
            let k = k.min(n);
            // Rows a_1..a_k random; a_{k+1} = -sum w_i a_i with b chosen so that
            // sum w_i b_i + b_{k+1} = margin > 0: no x satisfies all k+1 rows.
            let mut rows: Vec<Vec<f64>> = Vec::new();
            let mut rhs = Vec::new();
            let mut is_eq = Vec::new();
            let mut comb = vec![0.0; n];
            let mut wb = 0.0;
            for i in 0..k {
                let a = g.normal_vec(n);
                let bi = g.normal();
                // One of them may be an equality; its weight may have either sign.
                let eq = with_eq && i == 0;
                let w = if eq { g.normal() } else { g.range(0.1, 2.0) };
                for j in 0..n {
                    comb[j] -= w * a[j];
                }
                wb += w * bi;
                rows.push(a);
                rhs.push(bi);
                is_eq.push(eq);
            }
            let margin = g.range(0.01, 1.0);
            rows.push(comb);
            rhs.push(margin - wb);
            is_eq.push(false);
            // Extra rows that are harmless on their own.
            for _ in 0..extra {
                let a = g.normal_vec(n);
                rows.push(a);
                rhs.push(-g.uniform() * 5.0);
                is_eq.push(false);
            }
            // Shuffle the order rows arrive in.
            let mut order: Vec<usize> = (0..rows.len()).collect();
            for i in (1..order.len()).rev() {
                order.swap(i, g.below(i + 1));
            }
            let rows: Vec<Vec<f64>> = order.iter().map(|&i| rows[i].clone()).collect();
            let rhs: Vec<f64> = order.iter().map(|&i| rhs[i]).collect();
            let is_eq: Vec<bool> = order.iter().map(|&i| is_eq[i]).collect();

            let h = random_spd(&mut g, n, 100.0);
            let f = g.normal_vec(n);
            let qp = DenseQp::new(&h).unwrap();
            let mut s = ActiveSetSolver::new(&qp, &f, GiSettings::default());
            for i in 0..rows.len() {
                if is_eq[i] { s.add_equality(&rows[i], rhs[i]); } else { s.add_row(&rows[i], rhs[i]); }
            }
            match s.solve() {
                Err(QpError::Infeasible { violated_row, certificate }) => {
                    verify_certificate(&rows, &rhs, &is_eq, violated_row, &certificate);
                }
                other => prop_assert!(false, "expected Infeasible, got {:?}", other),
            }
            // Sticky: solving again reports the same.
            let again = s.solve();
            prop_assert!(matches!(again, Err(QpError::Infeasible { .. })), "second solve: {:?}", again);

            // Clarabel never claims a solution (it usually reports infeasibility, but on some
            // systems it stalls instead; the reference then fails rather than answering).
            let ineq: Vec<usize> = (0..rows.len()).filter(|&i| !is_eq[i]).collect();
            let eqs: Vec<usize> = (0..rows.len()).filter(|&i| is_eq[i]).collect();
            let a = DMatrix::from_fn(ineq.len(), n, |i, j| rows[ineq[i]][j]);
            let b: Vec<f64> = ineq.iter().map(|&i| rhs[i]).collect();
            let e = DMatrix::from_fn(eqs.len(), n, |i, j| rows[eqs[i]][j]);
            let d: Vec<f64> = eqs.iter().map(|&i| rhs[i]).collect();
            let eq = if eqs.is_empty() { None } else { Some((&e, d.as_slice())) };
            let r = solve_reference(&h, &f, &a, &b, eq);
            prop_assert!(
                matches!(r, Err(QpError::Infeasible { .. }) | Err(QpError::SolverFailed(_))),
                "Clarabel: {:?}",
                r
            );
        }
    }

    fn near_duplicate_problem(seed: u64, n: usize, m: usize) -> Problem {
        let mut g = Gen(seed);
        let cond = 10f64.powf(g.range(0.0, 6.0));
        let base = random_problem(&mut g, n, m, 0, cond);
        // A point that satisfies the base rows: the reference solution does.
        let x0 = solve_reference(&base.h, &base.f, &base.a, &base.b, None)
            .unwrap()
            .x;
        let mut rows = Vec::new();
        let mut rhs = Vec::new();
        for i in 0..m {
            let a = base.row(i);
            rows.push(a.clone());
            rhs.push(base.b[i]);
            for _ in 0..g.below(3) {
                let eps = 10f64.powf(g.range(-14.0, -4.0));
                let a2: Vec<f64> = a.iter().map(|v| v * (1.0 + eps * g.normal())).collect();
                let ax0: f64 = a2.iter().zip(&x0).map(|(u, v)| u * v).sum();
                let slack = if g.uniform() < 0.5 {
                    0.0
                } else {
                    eps * g.uniform()
                };
                rows.push(a2);
                rhs.push(ax0 - slack - 1e-9);
            }
        }
        let a = DMatrix::from_fn(rows.len(), n, |i, j| rows[i][j]);
        Problem { a, b: rhs, ..base }
    }

    // ----------------------------------------------------------------------------------
    // Deterministic cases
    // ----------------------------------------------------------------------------------

    #[test]
    fn unconstrained_and_tiny_cases() {
        // min 1/2 (2 x1^2 + x2^2) - 2 x1 - x2: x = (1, 1).
        let h = DMatrix::from_row_slice(2, 2, &[2.0, 0.0, 0.0, 1.0]);
        let qp = DenseQp::new(&h).unwrap();
        let mut out = [0.0; 2];
        qp.unconstrained_minimizer(&[-2.0, -1.0], &mut out);
        assert!((out[0] - 1.0).abs() < 1e-15 && (out[1] - 1.0).abs() < 1e-15);

        let mut s = ActiveSetSolver::new(&qp, &[-2.0, -1.0], GiSettings::default());
        let st = s.solve().unwrap();
        assert_eq!(st.num_active, 0);
        assert!(max_diff(s.x(), &out) < 1e-15);
        // Add x1 + x2 >= 3: minimiser of 1/2(2x1^2+x2^2) - 2x1 - x2 on x1 + x2 = 3 is
        // x = (4/3, 5/3) with multiplier 2 x1 - 2 = 2/3.
        let r = s.add_row(&[1.0, 1.0], 3.0);
        s.solve().unwrap();
        assert!((s.x()[0] - 4.0 / 3.0).abs() < 1e-14);
        assert!((s.x()[1] - 5.0 / 3.0).abs() < 1e-14);
        assert!((s.multiplier(r) - 2.0 / 3.0).abs() < 1e-14);
        assert_eq!(s.active_rows(), &[r]);
        assert_eq!(s.num_rows(), 1);
        assert_eq!(s.row(r), (&[1.0, 1.0][..], 3.0));
        // Objective by hand: 1/2 (2 * 16/9 + 25/9) - 8/3 - 5/3 = 57/18 - 78/18.
        assert!((s.objective() - (57.0 - 78.0) / 18.0).abs() < 1e-14);

        // Clarabel without any rows.
        let empty = DMatrix::zeros(0, 2);
        let cl = solve_reference(&h, &[-2.0, -1.0], &empty, &[], None).unwrap();
        assert!(max_diff(&cl.x, &out) < 1e-8);
    }

    #[test]
    fn rounding_level_rows_are_constants_not_directions() {
        // min 1/2 |x|^2 - (1, 1)'x with x1 >= 0.5 and a row whose coefficients are rounding
        // noise (1e-17): as a condition it reads 0 >= b.
        let h = DMatrix::identity(2, 2);
        let qp = DenseQp::new(&h).unwrap();
        let f = [-1.0, -1.0];
        // Satisfied (b < 0): ignored, the optimum is the unconstrained one, finite.
        let mut s = ActiveSetSolver::new(&qp, &f, GiSettings::default());
        s.add_row(&[1.0, 0.0], 0.5);
        s.add_row(&[1e-17, -1e-17], -1e-3);
        s.solve().unwrap();
        assert!(max_diff(s.x(), &[1.0, 1.0]) < 1e-14, "{:?}", s.x());
        // Violated (b > 0): infeasible, certified by the row alone; before the guard the
        // solver stepped by b / |a|^2 = 5e30 along it and returned that point.
        let mut s = ActiveSetSolver::new(&qp, &f, GiSettings::default());
        s.add_row(&[1.0, 0.0], 0.5);
        let zero = s.add_row(&[1e-17, -1e-17], 1e-3);
        match s.solve() {
            Err(QpError::Infeasible {
                violated_row,
                certificate,
            }) => {
                assert_eq!(violated_row, zero);
                assert_eq!(certificate, vec![(zero, 1.0)]);
            }
            other => panic!("expected Infeasible, got {other:?}"),
        }
        // The same as an equality 0 = b.
        let mut s = ActiveSetSolver::new(&qp, &f, GiSettings::default());
        s.add_row(&[1.0, 0.0], 0.5);
        let zero = s.add_equality(&[1e-17, 1e-17], -2e-3);
        assert!(matches!(
            s.solve(),
            Err(QpError::Infeasible { violated_row, .. }) if violated_row == zero
        ));
    }

    #[test]
    fn equality_entered_from_above_and_mixed_with_inequalities() {
        // min 1/2 |x|^2 - (5, 5, 0)'x  s.t.  x1 + x2 = 2 (unconstrained point has 10),
        // x3 >= 1, x1 - x2 >= 1.
        let h = DMatrix::identity(3, 3);
        let f = [-5.0, -5.0, 0.0];
        let qp = DenseQp::new(&h).unwrap();
        let mut s = ActiveSetSolver::new(&qp, &f, GiSettings::default());
        let r0 = s.add_row(&[0.0, 0.0, 1.0], 1.0);
        s.solve().unwrap();
        let e = s.add_equality(&[1.0, 1.0, 0.0], 2.0);
        let r1 = s.add_row(&[1.0, -1.0, 0.0], 1.0);
        s.solve().unwrap();
        // On x1 + x2 = 2 the objective 1/2(x1^2+x2^2) - 5(x1+x2) is minimised at x1 = x2 = 1,
        // which violates x1 - x2 >= 1; so x1 - x2 = 1: x = (1.5, 0.5, 1).
        let x = s.x();
        assert!(max_diff(x, &[1.5, 0.5, 1.0]) < 1e-14, "{x:?}");
        // Stationarity: x + f = y0 e3 + y_e (1,1,0) + y1 (1,-1,0):
        // (-3.5, -4.5, 1) => y0 = 1, y_e = -4, y1 = 0.5.
        assert!((s.multiplier(r0) - 1.0).abs() < 1e-13);
        assert!((s.multiplier(e) + 4.0).abs() < 1e-13);
        assert!((s.multiplier(r1) - 0.5).abs() < 1e-13);
    }

    #[test]
    fn equalities_mixed_with_inequalities_match_clarabel() {
        for seed in 0..12u64 {
            let mut g = Gen(1000 + seed);
            let n = 5 + g.below(30);
            let p = 1 + g.below(n / 2);
            let m = g.below(80);
            let cond = 10f64.powf(g.range(0.0, 6.0));
            let pr = random_problem(&mut g, n, m, p, cond);
            compare_with_reference(&pr, 1e-6);
        }
    }

    #[test]
    fn duplicated_and_scaled_duplicate_rows() {
        for seed in 0..6u64 {
            let mut g = Gen(77 + seed);
            let n = 8 + g.below(10);
            let base = random_problem(&mut g, n, 25, 0, 1e4);
            // Every row three times: as is, scaled by 3, and as is again.
            let m = base.a.nrows();
            let mut a = DMatrix::zeros(3 * m, n);
            let mut b = vec![0.0; 3 * m];
            for i in 0..m {
                for (k, s) in [1.0, 3.0, 1.0].iter().enumerate() {
                    for j in 0..n {
                        a[(3 * i + k, j)] = s * base.a[(i, j)];
                    }
                    b[3 * i + k] = s * base.b[i];
                }
            }
            let dup = Problem {
                a,
                b,
                ..base.clone()
            };
            let gi = solve_gi(&dup).unwrap();
            let single = solve_gi(&base).unwrap();
            let cl = solve_reference(&base.h, &base.f, &base.a, &base.b, None).unwrap();
            let xscale = 1.0 + inf_norm(&cl.x);
            assert!(max_diff(&gi.x, &cl.x) / xscale < 1e-6);
            assert!(max_diff(&gi.x, &single.x) / xscale < 1e-9);
            assert_kkt(&dup, &gi.x, &gi.y, &gi.y_eq, 1e-9);
        }
    }

    /// Equalities given several times (as is, negated and scaled), some after the
    /// inequalities: the copies are dependent and consistent, so they must be recognised
    /// as implied rather than as infeasible.
    #[test]
    fn duplicated_equalities() {
        for seed in 0..8u64 {
            let mut g = Gen(300 + seed);
            let n = 6 + g.below(12);
            let base = random_problem(&mut g, n, 30, 3, 1e3);
            let qp = DenseQp::new(&base.h).unwrap();
            let mut s = ActiveSetSolver::new(&qp, &base.f, GiSettings::default());
            for i in 0..3 {
                s.add_equality(&base.eq_row(i), base.d[i]);
            }
            for i in 0..base.a.nrows() {
                s.add_row(&base.row(i), base.b[i]);
            }
            s.solve().unwrap();
            for i in 0..3 {
                let neg: Vec<f64> = base.eq_row(i).iter().map(|v| -2.0 * v).collect();
                s.add_equality(&neg, -2.0 * base.d[i]);
                s.add_equality(&base.eq_row(i), base.d[i]);
            }
            s.solve().unwrap();
            let cl = solve_reference(&base.h, &base.f, &base.a, &base.b, base.eq()).unwrap();
            assert!(max_diff(s.x(), &cl.x) / (1.0 + inf_norm(&cl.x)) < 1e-6);
            // KKT of the full row set (copies included) in GI's own multipliers: the split of
            // an equality's multiplier among its copies is not unique, so this is the check.
            let mut e = DMatrix::zeros(9, n);
            let mut d = vec![0.0; 9];
            let mut y_eq = vec![0.0; 9];
            for r in 0..9 {
                let (src, scale, idx) = if r < 3 {
                    (r, 1.0, r)
                } else {
                    let k = r - 3;
                    (k / 2, if k % 2 == 0 { -2.0 } else { 1.0 }, 33 + k)
                };
                for c in 0..n {
                    e[(r, c)] = scale * base.e[(src, c)];
                }
                d[r] = scale * base.d[src];
                y_eq[r] = s.multiplier(idx);
            }
            let full = Problem {
                e,
                d,
                ..base.clone()
            };
            let y: Vec<f64> = (0..30).map(|i| s.multiplier(3 + i)).collect();
            assert_kkt(&full, s.x(), &y, &y_eq, 1e-9);
        }
    }

    /// A smooth constraint sampled every millisecond: 200 nearly parallel rows, with the
    /// optimum touching the sampled envelope.
    #[test]
    fn two_hundred_nearly_parallel_rows() {
        for seed in 0..4u64 {
            let mut g = Gen(500 + seed);
            let n = 12;
            let h = random_spd(&mut g, n, 1e3);
            let c0 = g.normal_vec(n);
            let c1 = g.normal_vec(n);
            let c2 = g.normal_vec(n);
            let x0 = g.normal_vec(n);
            let tc = g.range(0.05, 0.15);
            let m = 200;
            let mut a = DMatrix::zeros(m, n);
            let mut b = vec![0.0; m];
            for i in 0..m {
                let t = i as f64 * 1e-3;
                let mut ax0 = 0.0;
                for j in 0..n {
                    a[(i, j)] = c0[j] + t * c1[j] + t * t * c2[j];
                    ax0 += a[(i, j)] * x0[j];
                }
                b[i] = ax0 - 50.0 * (t - tc).powi(2);
            }
            // Pull the unconstrained minimiser across the constraint.
            let pull: Vec<f64> = c0.iter().map(|v| -v * 3.0).collect();
            let xu = nalgebra::DVector::from_iterator(n, x0.iter().zip(&pull).map(|(x, p)| x + p));
            let f: Vec<f64> = (-(&h * xu)).iter().copied().collect();
            let pr = Problem {
                h,
                f,
                a,
                b,
                e: DMatrix::zeros(0, n),
                d: vec![],
            };
            let c = compare_with_reference(&pr, 1e-6);
            assert!(!c.reference_failed);
            assert!(c.dx <= 1e-6 && !c.used_bound, "x differs by {:e}", c.dx);
        }
    }

    /// Many rows through one point, which is the optimum: any three of them determine it, all
    /// of them are active (with non-unique multipliers).
    #[test]
    fn more_active_rows_than_variables() {
        for cond in [1.0, 1e4, 1e8] {
            let mut g = Gen(cond as u64 + 3);
            let n = 3;
            let h = random_spd(&mut g, n, cond);
            let xstar = [0.3, -0.7, 1.1];
            let k = 24;
            let mut a = DMatrix::zeros(k, n);
            let mut b = vec![0.0; k];
            for i in 0..k {
                let th = 2.0 * std::f64::consts::PI * i as f64 / k as f64;
                let row = [th.cos(), th.sin(), 2.0];
                for j in 0..n {
                    a[(i, j)] = row[j];
                }
                b[i] = row.iter().zip(&xstar).map(|(r, x)| r * x).sum();
            }
            // Gradient at x* must be a non-negative combination of the rows: H x* + f =
            // sum_i a_i = (0, 0, 2k) (up to rounding), so f = (0, 0, 2k) - H x*.
            let hx = &h * nalgebra::DVector::from_column_slice(&xstar);
            let f: Vec<f64> = (0..n)
                .map(|j| if j == 2 { 2.0 * k as f64 } else { 0.0 } - hx[j])
                .collect();
            let pr = Problem {
                h,
                f,
                a,
                b,
                e: DMatrix::zeros(0, n),
                d: vec![],
            };
            let gi = solve_gi(&pr).unwrap();
            assert!(max_diff(&gi.x, &xstar) < 1e-9, "cond {cond}: {:?}", gi.x);
            assert!(gi.active.len() <= n);
            assert_kkt(&pr, &gi.x, &gi.y, &gi.y_eq, 1e-9);
        }
    }

    #[test]
    fn simple_infeasible_pair_certificate() {
        let h = DMatrix::identity(2, 2);
        let qp = DenseQp::new(&h).unwrap();
        let mut s = ActiveSetSolver::new(&qp, &[0.0, 0.0], GiSettings::default());
        s.add_row(&[1.0, 0.0], 1.0); // x1 >= 1
        s.add_row(&[-1.0, 0.0], 0.0); // -x1 >= 0
        match s.solve() {
            Err(QpError::Infeasible {
                violated_row,
                certificate,
            }) => {
                let rows = vec![vec![1.0, 0.0], vec![-1.0, 0.0]];
                verify_certificate(
                    &rows,
                    &[1.0, 0.0],
                    &[false, false],
                    violated_row,
                    &certificate,
                );
                // Both rows with equal weight.
                assert_eq!(certificate.len(), 2);
                assert!((certificate[0].1 - certificate[1].1).abs() < 1e-15);
            }
            other => panic!("expected Infeasible, got {other:?}"),
        }
        // Contradictory equalities, and a zero row with a positive right-hand side.
        let mut s = ActiveSetSolver::new(&qp, &[0.0, 0.0], GiSettings::default());
        s.add_equality(&[1.0, 1.0], 1.0);
        s.add_equality(&[2.0, 2.0], 3.0);
        let rows = vec![vec![1.0, 1.0], vec![2.0, 2.0]];
        match s.solve() {
            Err(QpError::Infeasible {
                violated_row,
                certificate,
            }) => verify_certificate(
                &rows,
                &[1.0, 3.0],
                &[true, true],
                violated_row,
                &certificate,
            ),
            other => panic!("expected Infeasible, got {other:?}"),
        }
        let mut s = ActiveSetSolver::new(&qp, &[0.0, 0.0], GiSettings::default());
        s.add_row(&[0.0, 0.0], 1.0);
        assert!(matches!(
            s.solve(),
            Err(QpError::Infeasible {
                violated_row: 0,
                ..
            })
        ));
        let a = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, -1.0, 0.0]);
        assert!(matches!(
            solve_reference(&h, &[0.0, 0.0], &a, &[1.0, 0.0], None),
            Err(QpError::Infeasible { .. })
        ));
    }

    /// Builds a problem like the planner's: n = 90, H = 20 I + rank-9 terms of weight 1e10
    /// and of weights 1e4..1e6, and ~300 rows from smooth constraints sampled 1 ms apart.
    fn planner_like_problem(g: &mut Gen, m_families: usize, samples: usize, push: f64) -> Problem {
        let n = 90;
        let mut h = DMatrix::identity(n, n) * 20.0;
        for k in 0..25 {
            let w = if k < 3 {
                1e10
            } else {
                10f64.powf(g.range(4.0, 6.0))
            };
            let bmat = DMatrix::from_fn(9, n, |_, _| g.normal() / (n as f64).sqrt());
            h += bmat.transpose() * bmat * w;
        }
        let h = (&h + h.transpose()) * 0.5;
        let x0: Vec<f64> = g.normal_vec(n).iter().map(|v| 0.1 * v).collect();
        let m = m_families * samples;
        let mut a = DMatrix::zeros(m, n);
        let mut b = vec![0.0; m];
        for fam in 0..m_families {
            let c0 = g.normal_vec(n);
            let c1 = g.normal_vec(n);
            let c2 = g.normal_vec(n);
            let tc = g.range(0.0, samples as f64 * 1e-3);
            for s in 0..samples {
                let i = fam * samples + s;
                let t = s as f64 * 1e-3;
                let mut ax0 = 0.0;
                for j in 0..n {
                    a[(i, j)] = c0[j] + t * c1[j] + t * t * c2[j];
                    ax0 += a[(i, j)] * x0[j];
                }
                b[i] = ax0 - 20.0 * (t - tc).powi(2);
            }
        }
        let xu = nalgebra::DVector::from_iterator(n, x0.iter().map(|v| v + push * g.normal()));
        let f: Vec<f64> = (-(&h * xu)).iter().copied().collect();
        Problem {
            h,
            f,
            a,
            b,
            e: DMatrix::zeros(0, n),
            d: vec![],
        }
    }

    #[test]
    fn ill_conditioned_planner_like_problem() {
        // (families, samples per family, push): few active rows; ~55 active; a full vertex
        // (90 active of 300 rows, each family a single row).
        for (seed, fam, samples, push) in [
            (0u64, 10, 30, 2.0),
            (1, 10, 30, 2.0),
            (2, 100, 3, 5.0),
            (3, 300, 1, 20.0),
        ] {
            let mut g = Gen(9000 + seed);
            let pr = planner_like_problem(&mut g, fam, samples, push);
            let c = compare_with_reference(&pr, 1e-6);
            assert!(!c.reference_failed);
            assert!(
                c.dx < 1e-6 && !c.used_bound,
                "x differs from Clarabel by {:e}",
                c.dx
            );
            let gi = solve_gi(&pr).unwrap();
            assert!(!gi.active.is_empty());
        }
    }

    #[test]
    fn reset_reuses_the_solver() {
        let mut g = Gen(42);
        let p1 = random_problem(&mut g, 10, 30, 1, 1e3);
        let mut p2 = random_problem(&mut g, 10, 40, 2, 1e3);
        p2.h = p1.h.clone();
        let qp = DenseQp::new(&p1.h).unwrap();
        let mut s = ActiveSetSolver::new(&qp, &p1.f, GiSettings::default());
        add_all(&mut s, &p1);
        s.solve().unwrap();
        s.reset(&p2.f);
        assert_eq!(s.num_rows(), 0);
        assert_eq!(s.iterations(), 0);
        add_all(&mut s, &p2);
        s.solve().unwrap();
        let fresh = solve_gi(&p2).unwrap();
        assert!(max_diff(s.x(), &fresh.x) < 1e-12 * (1.0 + inf_norm(&fresh.x)));
    }

    /// The factorisation is carried over at most `factor_reuse_limit` resets in a row, then
    /// rebuilt from `L^{-T}` (which bounds the drift of the orthogonal updates); the result
    /// is the cold one either way.
    #[test]
    fn the_carried_factorisation_is_rebuilt_after_the_limit() {
        let mut g = Gen(7);
        let pr = random_problem(&mut g, 12, 40, 0, 1e3);
        let cold = solve_gi(&pr).unwrap();
        assert!(!cold.active.is_empty(), "the problem needs active rows");
        let qp = DenseQp::new(&pr.h).unwrap();
        let settings = GiSettings {
            factor_reuse_limit: 3,
            ..GiSettings::default()
        };
        let mut s = ActiveSetSolver::new(&qp, &pr.f, settings);
        add_all(&mut s, &pr);
        s.solve().unwrap();
        let mut reused = Vec::new();
        for _ in 0..8 {
            let order = s.active_rows().to_vec();
            s.reset(&pr.f);
            add_all(&mut s, &pr);
            s.warm_start(&order).unwrap();
            reused.push(s.reused_rows() > 0);
            s.solve().unwrap();
            assert!(max_diff(s.x(), &cold.x) < 1e-9 * (1.0 + inf_norm(&cold.x)));
        }
        assert_eq!(
            reused,
            [true, true, true, false, true, true, true, false],
            "carried three times, then rebuilt"
        );
    }

    #[test]
    fn bad_input_is_reported() {
        let not_pd = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]);
        assert!(matches!(
            DenseQp::new(&not_pd),
            Err(QpError::NotPositiveDefinite { .. })
        ));
        let singular = DMatrix::from_row_slice(2, 2, &[1.0, 1.0, 1.0, 1.0]);
        assert!(matches!(
            DenseQp::new(&singular),
            Err(QpError::NotPositiveDefinite { .. })
        ));
        let neg_diag = DMatrix::from_row_slice(2, 2, &[-1.0, 0.0, 0.0, 1.0]);
        assert!(matches!(
            DenseQp::new(&neg_diag),
            Err(QpError::NotPositiveDefinite { .. })
        ));
        let asym = DMatrix::from_row_slice(2, 2, &[2.0, 0.5, 0.0, 2.0]);
        assert!(matches!(
            DenseQp::new(&asym),
            Err(QpError::NotSymmetric { .. })
        ));
        let nonsquare = DMatrix::zeros(2, 3);
        assert!(matches!(
            DenseQp::new(&nonsquare),
            Err(QpError::DimensionMismatch { .. })
        ));
        let mut nan_h = DMatrix::identity(2, 2);
        nan_h[(0, 1)] = f64::NAN;
        assert!(matches!(
            DenseQp::new(&nan_h),
            Err(QpError::NonFinite { .. })
        ));

        let h = DMatrix::identity(2, 2);
        let qp = DenseQp::new(&h).unwrap();
        let mut s = ActiveSetSolver::new(&qp, &[f64::NAN, 0.0], GiSettings::default());
        assert!(matches!(s.solve(), Err(QpError::NonFinite { .. })));
        s.reset(&[1.0, 2.0, 3.0]);
        assert!(matches!(s.solve(), Err(QpError::DimensionMismatch { .. })));
        s.reset(&[1.0, 2.0]);
        s.add_row(&[1.0, 2.0, 3.0], 0.0);
        let r = s.add_row(&[1.0, 0.0], 0.0);
        assert_eq!(r, 1, "row indices stay consistent after a bad row");
        assert!(matches!(s.solve(), Err(QpError::DimensionMismatch { .. })));
        s.reset(&[1.0, 2.0]);
        s.add_row(&[1.0, f64::INFINITY], 0.0);
        assert!(matches!(s.solve(), Err(QpError::NonFinite { .. })));
        s.reset(&[1.0, 2.0]);
        s.add_row(&[1.0, 0.0], f64::NAN);
        assert!(matches!(s.solve(), Err(QpError::NonFinite { .. })));
        s.reset(&[1.0, 2.0]);
        s.add_row(&[1.0, 0.0], 0.0);
        assert!(matches!(
            s.warm_start(&[3]),
            Err(QpError::DimensionMismatch { .. })
        ));
        assert!(s.solve().is_ok());

        // Iteration limit.
        let mut g = Gen(5);
        let pr = random_problem(&mut g, 10, 40, 0, 10.0);
        let qp = DenseQp::new(&pr.h).unwrap();
        let settings = GiSettings {
            max_iterations: 1,
            ..GiSettings::default()
        };
        let mut s = ActiveSetSolver::new(&qp, &pr.f, settings);
        add_all(&mut s, &pr);
        assert!(matches!(
            s.solve(),
            Err(QpError::MaxIterations { iterations: 1 })
        ));

        // Reference solver.
        let a = DMatrix::from_row_slice(1, 2, &[1.0, 0.0]);
        assert!(matches!(
            solve_reference(&h, &[0.0], &a, &[0.0], None),
            Err(QpError::DimensionMismatch { .. })
        ));
        assert!(matches!(
            solve_reference(&h, &[0.0, 0.0], &a, &[0.0, 1.0], None),
            Err(QpError::DimensionMismatch { .. })
        ));
        assert!(matches!(
            solve_reference(&h, &[0.0, f64::NAN], &a, &[0.0], None),
            Err(QpError::NonFinite { .. })
        ));
        // Errors have readable messages.
        let msg = QpError::NotPositiveDefinite { what: "H".into() }.to_string();
        assert!(msg.contains("positive definite"));
    }

    #[test]
    fn kkt_residuals_by_hand() {
        // min 1/2 x^2 - x  s.t.  x >= 2: x = 2, y = 1 (H x + f = 1 = y).
        let h = DMatrix::from_element(1, 1, 1.0);
        let a = DMatrix::from_element(1, 1, 1.0);
        let k = kkt_residuals(&h, &[-1.0], &a, &[2.0], None, &[2.0], &[1.0], &[]);
        assert_eq!(k.max(), 0.0);
        // Wrong point and multiplier: x = 1.5, y = -0.5.
        let k = kkt_residuals(&h, &[-1.0], &a, &[2.0], None, &[1.5], &[-0.5], &[]);
        assert_eq!(k.stationarity, 1.0); // 1.5 - 1 + 0.5
        assert_eq!(k.primal_infeasibility, 0.5);
        assert_eq!(k.dual_infeasibility, 0.5);
        assert_eq!(k.complementarity, 0.25);
        // With an equality 2 x = 5 at x = 2: |4 - 5| = 1; y_eq = 0.5 enters stationarity.
        let e = DMatrix::from_element(1, 1, 2.0);
        let k = kkt_residuals(
            &h,
            &[-1.0],
            &a,
            &[2.0],
            Some((&e, &[5.0])),
            &[2.0],
            &[1.0],
            &[0.5],
        );
        assert_eq!(k.primal_infeasibility, 1.0);
        assert_eq!(k.stationarity, 1.0);
    }

    // ----------------------------------------------------------------------------------
    // Measurements (run with `--ignored --nocapture`)
    // ----------------------------------------------------------------------------------

    /// Beyond the regular suite: conditioning up to 1e10, more planner-like problems, warm
    /// starts on them. Run with `--ignored` after changing the solver.
    #[test]
    #[ignore = "stress run, about 15 s"]
    fn stress_harder_problems() {
        let mut bound_cases = 0;
        let mut failed_cases = 0;
        let mut count = |c: Comparison| {
            if c.used_bound {
                bound_cases += 1;
            }
            if c.reference_failed {
                failed_cases += 1;
            }
        };
        for seed in 0..3000u64 {
            let mut g = Gen(seed ^ 0xABCD);
            let n = 2 + g.below(39);
            let m = g.below(150);
            let p = if g.uniform() < 0.5 {
                g.below(n / 2 + 1).min(6)
            } else {
                0
            };
            let cond = 10f64.powf(g.range(0.0, 10.0));
            let pr = random_problem(&mut g, n, m, p, cond);
            count(compare_with_reference_tol(&pr, 1e-6, 1e-6, 1e-9));
        }
        for seed in 0..1000u64 {
            let mut g = Gen(seed ^ 0x1234);
            let n = 2 + g.below(30);
            let m = 1 + g.below(50);
            let pr = near_duplicate_problem(seed, n, m);
            count(compare_with_reference_tol(&pr, 1e-6, 1e-6, 1e-7));
        }
        for seed in 0..40u64 {
            let mut g = Gen(seed ^ 0x77);
            let fam = [5, 10, 30, 100, 300][g.below(5)];
            let samples = (300 / fam).max(1);
            let push = g.range(1.0, 50.0);
            let pr = planner_like_problem(&mut g, fam, samples, push);
            count(compare_with_reference(&pr, 1e-6));
            let cold = solve_gi(&pr).unwrap();
            let qp = DenseQp::new(&pr.h).unwrap();
            let mut f2 = pr.f.clone();
            for v in f2.iter_mut() {
                *v *= 1.0 + 0.05 * g.normal();
            }
            let mut s = ActiveSetSolver::new(&qp, &f2, GiSettings::default());
            add_all(&mut s, &pr);
            s.warm_start(&cold.active).unwrap();
            s.solve().unwrap();
            let pr2 = Problem {
                f: f2,
                ..pr.clone()
            };
            let out = collect(&s, &pr2);
            assert_kkt(&pr2, &out.x, &out.y, &out.y_eq, 1e-9);
            let cold2 = solve_gi(&pr2).unwrap();
            assert!(max_diff(&out.x, &cold2.x) / (1.0 + inf_norm(&cold2.x)) < 1e-9);
        }
        println!(
            "stress: {bound_cases} comparisons needed the suboptimality bound, Clarabel failed on {failed_cases}"
        );
    }

    #[test]
    #[ignore = "measurement, prints accuracy and timings"]
    fn measure_accuracy_and_timing() {
        use std::time::Instant;
        // Accuracy over random problems.
        let mut worst_dx: f64 = 0.0;
        let mut worst_dx_bound: f64 = 0.0;
        let mut bound_cases = 0;
        let mut failed_cases = 0;
        let mut worst_obj: f64 = 0.0;
        let mut worst_kkt: f64 = 0.0;
        let cases = 1000u64;
        for seed in 0..cases {
            let mut g = Gen(seed);
            let n = 2 + g.below(39);
            let m = g.below(121);
            let p = if g.uniform() < 0.5 {
                g.below(n / 2 + 1).min(6)
            } else {
                0
            };
            let cond = 10f64.powf(g.range(0.0, 8.0));
            let pr = random_problem(&mut g, n, m, p, cond);
            let c = compare_with_reference(&pr, 1e-6);
            let gi = solve_gi(&pr).unwrap();
            let (st, pf, _, co) = scaled_kkt(&pr, &gi.x, &gi.y, &gi.y_eq);
            if c.reference_failed {
                failed_cases += 1;
            }
            if c.used_bound {
                bound_cases += 1;
                worst_dx_bound = worst_dx_bound.max(c.dx);
            } else {
                worst_dx = worst_dx.max(c.dx);
            }
            worst_obj = worst_obj.max(c.dobj);
            worst_kkt = worst_kkt.max(st).max(pf).max(co);
        }
        println!(
            "{cases} random QPs: worst rel x diff {worst_dx:e} ({bound_cases} cases where Clarabel was not polished and differed by up to {worst_dx_bound:e}; {failed_cases} where Clarabel failed), rel obj diff {worst_obj:e}, GI scaled KKT {worst_kkt:e}"
        );

        for (seed, fam, samples, push) in [
            (0u64, 10, 30, 2.0),
            (1, 10, 30, 2.0),
            (2, 100, 3, 5.0),
            (3, 300, 1, 20.0),
            (4, 30, 10, 50.0),
        ] {
            let mut g = Gen(9000 + seed);
            let pr = planner_like_problem(&mut g, fam, samples, push);
            let qp = DenseQp::new(&pr.h).unwrap();
            let reps = 50;
            let mut s = ActiveSetSolver::new(&qp, &pr.f, GiSettings::default());
            let t = Instant::now();
            for _ in 0..reps {
                s.reset(&pr.f);
                add_all(&mut s, &pr);
                s.solve().unwrap();
            }
            let cold_t = t.elapsed().as_secs_f64() / reps as f64;
            let cold_iters = s.iterations();
            let active = s.active_rows().to_vec();
            let gi = collect(&s, &pr);
            let t = Instant::now();
            for _ in 0..reps {
                s.reset(&pr.f);
                add_all(&mut s, &pr);
                s.warm_start(&active).unwrap();
                s.solve().unwrap();
            }
            let warm_t = t.elapsed().as_secs_f64() / reps as f64;
            let warm_iters = s.iterations();
            // Warm start after perturbing f (the next footstep's problem).
            let mut f2 = pr.f.clone();
            for v in f2.iter_mut() {
                *v *= 1.0 + 0.05 * g.normal();
            }
            let t = Instant::now();
            for _ in 0..reps {
                s.reset(&f2);
                add_all(&mut s, &pr);
                s.warm_start(&active).unwrap();
                s.solve().unwrap();
            }
            let warm2_t = t.elapsed().as_secs_f64() / reps as f64;
            let warm2_iters = s.iterations();
            let t = Instant::now();
            for _ in 0..reps {
                s.reset(&f2);
                add_all(&mut s, &pr);
                s.solve().unwrap();
            }
            let cold2_t = t.elapsed().as_secs_f64() / reps as f64;
            let cold2_iters = s.iterations();
            let t = Instant::now();
            for _ in 0..reps {
                s.reset(&f2);
                add_all(&mut s, &pr);
            }
            let add_t = t.elapsed().as_secs_f64() / reps as f64;
            let mut cl_t = f64::INFINITY;
            let mut cl = None;
            for _ in 0..5 {
                let t = Instant::now();
                cl = Some(solve_reference(&pr.h, &pr.f, &pr.a, &pr.b, None).unwrap());
                cl_t = cl_t.min(t.elapsed().as_secs_f64());
            }
            let cl = cl.unwrap();
            let t = Instant::now();
            let _ = DenseQp::new(&pr.h).unwrap();
            let fact_t = t.elapsed().as_secs_f64();
            let dx = max_diff(&gi.x, &cl.x) / (1.0 + inf_norm(&cl.x));
            let (st, pf, _, co) = scaled_kkt(&pr, &gi.x, &gi.y, &gi.y_eq);
            let (cst, cpf, _, cco) = scaled_kkt(&pr, &cl.x, &cl.y, &cl.y_eq);
            println!(
                "n=90 m=300 seed {seed}: active {}, GI cold {:.3} ms ({cold_iters} it), warm same {:.3} ms ({warm_iters} it), perturbed f: cold {:.3} ms ({cold2_iters} it) warm {:.3} ms ({warm2_iters} it), adding rows alone {:.3} ms, factorise {:.3} ms, Clarabel {:.3} ms; rel x diff {dx:e}, rel obj diff {:e}; GI KKT st {st:e} pf {pf:e} co {co:e}; Clarabel KKT st {cst:e} pf {cpf:e} co {cco:e}",
                active.len(),
                cold_t * 1e3,
                warm_t * 1e3,
                cold2_t * 1e3,
                warm2_t * 1e3,
                add_t * 1e3,
                fact_t * 1e3,
                cl_t * 1e3,
                (gi.objective - cl.objective).abs() / objective_scale(&pr, &gi.x),
            );
        }
    }
}

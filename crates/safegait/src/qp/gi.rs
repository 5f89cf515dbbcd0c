//! Dense Goldfarb–Idnani dual active-set QP solver.
//!
//! Solves `min 1/2 x^T H x + f^T x  s.t.  a_i^T x >= b_i,  e_j^T x = d_j` for a fixed
//! symmetric positive definite `H`, following Goldfarb & Idnani (1983), "A numerically
//! stable dual method for solving strictly convex quadratic programs" (the algorithm of
//! quadprog and eiquadprog).
//!
//! # The method in brief
//!
//! The solver always holds an *S-pair*: an active set `A` of linearly independent rows,
//! the point `x` that minimises the objective with the rows of `A` held as equalities, and
//! multipliers `u >= 0` (for inequalities) with `H x + f = N_A u`. Such a pair is dual
//! feasible; it is optimal once no other row is violated. Starting from the unconstrained
//! minimiser (`A` empty), each iteration picks a violated row `p` and moves `x` and `u`
//! along the primal/dual directions that raise `a_p^T x` while keeping `A` tight:
//!
//! * a *full step* makes `p` hold with equality and adds it to `A`;
//! * a *partial step* stops where an active multiplier reaches zero and drops that row;
//! * if `a_p` is linearly dependent on `N_A` the primal direction is zero and only the
//!   multipliers move; if no multiplier can move either, the rows are infeasible and the
//!   step direction itself is a Farkas certificate.
//!
//! Every full step strictly raises the objective, so (in exact arithmetic) no active set
//! repeats and the method terminates. Numerical state: with `H = L L^T`, GI's matrix
//! `J = L^{-T} Q` and upper-triangular `R` satisfy `J^T N_A = [R; 0]`, i.e. `Q = [Q1 Q2]`
//! with `L^{-1} N_A = Q1 R`. Only `Q1` (`n x q`, orthonormal) and `R` are stored: every
//! product GI needs with `J2 = L^{-T} Q2` goes through the projector `Q2 Q2^T = I - Q1 Q1^T`
//! (see `ActiveSetSolver::compute_d`), so `H` is factorised once, `L^{-T}` is never
//! modified, and adding a row costs `O(n^2 / 2 + 4 q n)` instead of the `O(3 n^2)` of
//! updating a full `J`. Adding a row appends a column to `Q1` and `R`; dropping one restores
//! `R`'s triangular form by Givens rotations, applied to the columns of `Q1` as well.
//!
//! # Why incremental use works
//!
//! Adding a row never invalidates an S-pair (the new row is simply not active), so
//! [`ActiveSetSolver::add_row`] followed by [`ActiveSetSolver::solve`] continues from the
//! current state, and the final answer is the unique optimum of all rows added so far.
//! [`ActiveSetSolver::warm_start`] builds an S-pair from a guessed active set directly.
//!
//! # Tolerances and degeneracy
//!
//! * A row holds when its violation is at most [`GiSettings::feasibility_tol`] (absolute,
//!   row units) or, if larger, a rounding floor `64 eps (|a_i| |x| + |b_i|)`.
//! * A row is linearly dependent on the active rows when the part of `L^{-1} a_p` outside
//!   their span is below `1e-11` of the whole (plus a rounding floor). Such a row never
//!   enters the active set, which therefore stays at most `n` rows with `R` reasonably
//!   conditioned; rows that are exact or near copies of active rows, or extra rows through
//!   a vertex, are either recognised as implied by the active rows (their drift-free slack
//!   `r^T b_A - b_p`, with `a_p = N_A r`, is within the feasibility tolerance or within the
//!   rounding error it inherits from the active rows, `64 eps sum |r_k| (|a_k||x| + |b_k|)`;
//!   they are then skipped until the active set changes) or swapped in by a
//!   multiplier-only step. Multipliers are then not unique and the solver reports one valid
//!   choice. At an ill-conditioned degenerate vertex such an implied row may therefore be
//!   violated by slightly more than `feasibility_tol` (check [`GiStatus::max_violation`]).
//! * After the iteration the point and multipliers are recomputed from `Q1`, `R` and the
//!   active set, which removes the drift of many small updates; inequality multipliers
//!   that come out at `-1e-16` are reported as 0.
//! * Infeasibility is declared only for a dependent violated row whose drift-free violation
//!   exceeds that threshold and whose direction no active multiplier can absorb; the
//!   certificate is the step direction itself.

use std::borrow::Borrow;
use std::sync::Arc;

use nalgebra::DMatrix;

use super::QpError;
use crate::util::simd;

/// Marks a row that is not in the active set.
const INACTIVE: usize = usize::MAX;

/// A row is treated as linearly dependent on the active rows when the part of it that the
/// active rows cannot express (in the `H^{-1}` metric) is below this fraction of its whole.
///
/// Taking such a row as independent makes `R` ill-conditioned and moves `x` by its
/// violation over that fraction. At 1e-11 an infeasible plan (friction 0.005,
/// `tests/hardening.rs`) reached an active set of 81 rows with `|x| = 1.5e16`, where every
/// rounding floor is so large that violated rows look redundant, and the solver returned
/// that point instead of the certificate. A row independent by less than 1e-8 is one that no
/// plan of physical size can satisfy by moving out of the span of the others; as dependent
/// it gets a dual step, after which GI drops a blocking row, folds it in as redundant
/// (leaving a residual of that relative size, far below the planner's margins) or
/// certifies infeasibility.
const DEPENDENCE_REL_TOL: f64 = 1e-8;

/// Multiple of the machine epsilon used for rounding-level floors (dependence test and
/// violation floor), see [`ActiveSetSolver::solve`].
const ROUNDING_FACTOR: f64 = 64.0 * f64::EPSILON;

/// A row whose norm is below this fraction of the largest row norm is a constant condition
/// `0 >= b` written with rounding-level coefficients (e.g. a row on the acceleration at a
/// time where every basis function has zero acceleration). Taking a step along it would
/// move `x` by `b / |a|^2`, so a violated one is reported infeasible instead.
const ZERO_ROW_REL: f64 = 1e-10;

/// A strictly convex QP's fixed Hessian, factorised once.
///
/// Holds `H` (symmetrised), its Cholesky factor `L` and `J0 = L^{-T}`, the starting point of
/// every Goldfarb–Idnani solve. All matrices are column-major `n x n`.
#[derive(Debug, Clone)]
pub struct DenseQp {
    n: usize,
    h: DMatrix<f64>,
    /// `L^{-T}` for the lower Cholesky factor `L` of `H` (upper triangular), column-major.
    j0: Vec<f64>,
    /// `L^{-1}` (lower triangular), column-major: the same numbers as `j0`, laid out so that
    /// `L^{-1} a` is a few column updates over the span of a sparse `a`.
    l_inv: Vec<f64>,
    /// Frobenius norm of `J0` (that of every `J = J0 Q`); it bounds the rounding error of
    /// `J^T a` and so sets the floor of the dependence test.
    j_norm: f64,
}

impl DenseQp {
    /// Check and factorise `H`.
    ///
    /// `H` must be square, finite, symmetric (each pair within `1e-9 sqrt(H_ii H_jj)`; the
    /// average of the pair is used) and positive definite (every Cholesky pivot must exceed
    /// a rounding-level fraction of its diagonal entry, so a semidefinite matrix that only
    /// factorises because of rounding is rejected; condition numbers up to ~1e13 pass).
    ///
    /// # Errors
    /// `DimensionMismatch`, `NonFinite`, `NotSymmetric` or `NotPositiveDefinite`.
    pub fn new(h: &DMatrix<f64>) -> Result<Self, QpError> {
        let n = h.nrows();
        if h.ncols() != n {
            return Err(QpError::DimensionMismatch {
                what: format!("H is {}x{}, must be square", n, h.ncols()),
            });
        }
        if n == 0 {
            return Err(QpError::DimensionMismatch {
                what: "H is 0x0, need at least one variable".into(),
            });
        }
        if h.iter().any(|v| !v.is_finite()) {
            return Err(QpError::NonFinite { what: "H".into() });
        }
        for i in 0..n {
            if h[(i, i)] <= 0.0 {
                return Err(QpError::NotPositiveDefinite {
                    what: format!("H (diagonal entry H[{i}][{i}] = {} <= 0)", h[(i, i)]),
                });
            }
        }
        for j in 0..n {
            for i in 0..j {
                let scale = (h[(i, i)] * h[(j, j)]).sqrt();
                if (h[(i, j)] - h[(j, i)]).abs() > 1e-9 * scale {
                    return Err(QpError::NotSymmetric {
                        what: format!(
                            "H (H[{i}][{j}] = {} but H[{j}][{i}] = {})",
                            h[(i, j)],
                            h[(j, i)]
                        ),
                    });
                }
            }
        }
        let hs = DMatrix::from_fn(n, n, |i, j| 0.5 * (h[(i, j)] + h[(j, i)]));

        // Cholesky H = L L^T (column-major, lower), with a relative pivot check.
        let mut l = vec![0.0; n * n];
        for j in 0..n {
            let mut djj = hs[(j, j)];
            for k in 0..j {
                djj -= l[k * n + j] * l[k * n + j];
            }
            if djj.is_nan() || djj <= 1e3 * f64::EPSILON * hs[(j, j)] {
                return Err(QpError::NotPositiveDefinite {
                    what: format!("H (Cholesky pivot {j} is {djj:e})"),
                });
            }
            let ljj = djj.sqrt();
            l[j * n + j] = ljj;
            for i in (j + 1)..n {
                let mut s = hs[(i, j)];
                for k in 0..j {
                    s -= l[k * n + i] * l[k * n + j];
                }
                l[j * n + i] = s / ljj;
            }
        }

        // J0 = L^{-T}: column c of J0 is row c of L^{-1}, i.e. solve L^T y = e_c.
        let mut j0 = vec![0.0; n * n];
        for c in 0..n {
            let col = &mut j0[c * n..(c + 1) * n];
            // Back substitution with L^T (upper triangular); y_i = 0 for i > c.
            for i in (0..=c).rev() {
                let mut s = if i == c { 1.0 } else { 0.0 };
                for k in (i + 1)..=c {
                    s -= l[i * n + k] * col[k];
                }
                col[i] = s / l[i * n + i];
            }
        }
        let j_norm = j0.iter().map(|v| v * v).sum::<f64>().sqrt();
        let mut l_inv = vec![0.0; n * n];
        for c in 0..n {
            for i in 0..=c {
                l_inv[i * n + c] = j0[c * n + i];
            }
        }
        Ok(Self {
            n,
            h: hs,
            j0,
            l_inv,
            j_norm,
        })
    }

    /// Number of variables.
    pub fn n(&self) -> usize {
        self.n
    }

    /// The (symmetrised) Hessian.
    pub fn hessian(&self) -> &DMatrix<f64> {
        &self.h
    }

    /// `out = -H^{-1} f`, from the stored `L^{-T}`.
    ///
    /// # Panics
    /// If `f` or `out` does not have length [`n`](Self::n) (a caller bug, like
    /// `copy_from_slice`).
    pub fn unconstrained_minimizer(&self, f: &[f64], out: &mut [f64]) {
        let n = self.n;
        assert_eq!(f.len(), n, "f must have length n");
        assert_eq!(out.len(), n, "out must have length n");
        let mut ft = vec![0.0; n];
        self.minimizer_into(f, &mut ft, out);
    }

    /// `ft = L^{-1} f` and `out = -H^{-1} f = -L^{-T} ft`.
    #[inline(always)]
    fn minimizer_into(&self, f: &[f64], ft: &mut [f64], out: &mut [f64]) {
        self.l_inv_mul(f, (0, self.n), ft);
        self.l_inv_t_mul(ft, out);
        for v in out.iter_mut() {
            *v = -*v;
        }
    }

    /// `out = L^{-1} a` for an `a` that is zero outside `span = [lo, hi)`: one column update
    /// `out[k..] += a_k L^{-1}[k.., k]` per entry of the span (no reductions, and nothing
    /// for the entries outside it; triangular solves with `L` would instead wait on one
    /// subtraction after the other). Entries before `lo` are zero.
    #[inline(always)]
    fn l_inv_mul(&self, a: &[f64], span: (usize, usize), out: &mut [f64]) {
        let n = self.n;
        let (lo, hi) = span;
        out.fill(0.0);
        for k in lo..hi.min(n) {
            let ak = a[k];
            if ak != 0.0 {
                let col = &self.l_inv[k * n + k..(k + 1) * n];
                for (o, v) in out[k..].iter_mut().zip(col) {
                    *o += ak * v;
                }
            }
        }
    }

    /// `out = L^{-T} w = J0 w`: column updates down the upper-triangular `J0`.
    #[inline(always)]
    fn l_inv_t_mul(&self, w: &[f64], out: &mut [f64]) {
        let n = self.n;
        out.fill(0.0);
        for (c, &wc) in w.iter().enumerate().take(n) {
            if wc != 0.0 {
                let col = &self.j0[c * n..c * n + c + 1];
                for (o, v) in out.iter_mut().zip(col) {
                    *o += wc * v;
                }
            }
        }
    }

    /// `1/2 x^T H x + f^T x`.
    pub fn objective(&self, f: &[f64], x: &[f64]) -> f64 {
        let n = self.n;
        let h = self.h.as_slice();
        let mut obj = 0.0;
        for j in 0..n.min(x.len()) {
            let col = &h[j * n..(j + 1) * n];
            let hx: f64 = col.iter().zip(x).map(|(a, b)| a * b).sum();
            obj += x[j] * (0.5 * hx + f.get(j).copied().unwrap_or(0.0));
        }
        obj
    }
}

/// Settings of the active-set solver.
#[derive(Debug, Clone, PartialEq)]
pub struct GiSettings {
    /// A row counts as satisfied when `a_i^T x - b_i >= -feasibility_tol` (equalities:
    /// `|e_j^T x - d_j| <= feasibility_tol`). Absolute, in the units of the row. The solver
    /// never demands more than rounding allows: the effective tolerance of a row is at
    /// least `64 eps (|a_i| |x| + |b_i|)`, so rows with huge coefficients do not make it
    /// chase rounding noise.
    pub feasibility_tol: f64,
    /// Limit on Goldfarb–Idnani iterations (added or dropped rows) per call of
    /// [`ActiveSetSolver::solve`].
    pub max_iterations: usize,
    /// How many consecutive [`ActiveSetSolver::reset`]s may carry the factorisation of the
    /// active rows over to the next problem (see [`ActiveSetSolver::warm_start`]); 0 never
    /// does. Orthogonal updates are backward stable, so the drift of `Q1^T Q1 = I` grows
    /// slowly with the number of updates (Givens rotations of `Q1`'s columns on drops); the
    /// limit bounds it anyway by starting afresh every so often.
    pub factor_reuse_limit: usize,
}

impl Default for GiSettings {
    fn default() -> Self {
        Self {
            feasibility_tol: 1e-10,
            max_iterations: 50_000,
            factor_reuse_limit: 64,
        }
    }
}

/// Summary of one successful [`ActiveSetSolver::solve`] call.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GiStatus {
    /// Iterations performed by this call.
    pub iterations: usize,
    /// Number of active rows at the solution.
    pub num_active: usize,
    /// Largest violation `max(0, b_i - a_i^T x)` (and `|e_j^T x - d_j|`) over all rows.
    pub max_violation: f64,
    /// Steps in which the entering row was linearly dependent on the active rows (only the
    /// multipliers moved). Non-zero values flag degenerate problems.
    pub dependent_steps: usize,
}

/// Goldfarb–Idnani solver state for one linear term `f` and a growing set of rows.
///
/// Usage: create it (or [`reset`](Self::reset) it) with `f`, add rows with
/// [`add_row`](Self::add_row) / [`add_equality`](Self::add_equality), optionally
/// [`warm_start`](Self::warm_start), then [`solve`](Self::solve). More rows may be added
/// after a solve; the next solve continues from the current state. All buffers are kept
/// across `reset`, so re-solving at every footstep allocates nothing once the buffers
/// have grown.
///
/// Bad input that the infallible methods receive (wrong length, NaN) is remembered and
/// returned by the next `solve` / `warm_start`, so row indices stay consistent.
/// After an `Infeasible` error the solver stays infeasible until `reset` (adding rows
/// cannot repair a contradiction), and `x()` is then not meaningful.
#[derive(Debug, Clone)]
pub struct ActiveSetSolver<Q: Borrow<DenseQp> = Arc<DenseQp>> {
    qp: Q,
    settings: GiSettings,
    f: Vec<f64>,

    // Rows, row-major.
    a: Vec<f64>,
    b: Vec<f64>,
    is_eq: Vec<bool>,
    norms: Vec<f64>,
    /// Largest entry of `norms`.
    max_norm: f64,
    /// Position of each row in the active set, or `INACTIVE`.
    pos: Vec<usize>,

    // S-pair.
    x: Vec<f64>,
    /// `Q1`: orthonormal columns with `L^{-1} N_A = Q1 R` (column-major, `n` entries per
    /// column, the leading `q` columns used; capacity `n x n`).
    q1: Vec<f64>,
    /// `L^{-1} f` for the current `f` (the unconstrained minimiser is `-L^{-T}` of it).
    ft: Vec<f64>,
    /// Upper-triangular `R` (leading `q x q` block used), column-major `n x n`.
    r: Vec<f64>,
    active: Vec<usize>,
    /// Multipliers of the oriented active rows `sign_k a_k`.
    u: Vec<f64>,
    /// Orientation of each active row: `+1`, or `-1` for an equality entered from above.
    sign: Vec<f64>,

    /// Per row, the range `[lo, hi)` outside which it is zero: a constraint of one axis
    /// is zero on the others' coefficients, and the products skip them.
    span: Vec<(usize, usize)>,
    /// The span of the row in `np`.
    np_span: (usize, usize),
    /// `|np|` (the row's norm).
    np_norm: f64,

    // Work buffers.
    np: Vec<f64>,
    /// `L^{-1} np`.
    at: Vec<f64>,
    /// `d1 = Q1^T L^{-1} np` (GI's `J1^T np`) in the leading `q` entries.
    d: Vec<f64>,
    /// `rho = (I - Q1 Q1^T) L^{-1} np`, the part of the row outside the active rows' span
    /// (GI's `Q2 d2`), and its squared norm `|d2|^2` and `|L^{-1} np|` (`|d|`).
    rho: Vec<f64>,
    d2sq: f64,
    dn: f64,
    z: Vec<f64>,
    rdir: Vec<f64>,
    work: Vec<f64>,

    /// The active rows (`q x n`, row-major, in activation order) of the problem before the
    /// last `reset`, whose factorisation `Q1`, `R` still holds (empty: no active row).
    /// Taken up by `warm_start`, dropped by `solve`.
    kept: Vec<f64>,
    /// Consecutive resets that carried the factorisation over.
    carried: usize,
    /// Rows of the last `warm_start` whose factorisation was reused.
    reused: usize,

    iterations: usize,
    /// Incremented whenever the active set changes.
    version: u64,
    /// `redundant_at[i] == version`: row `i` was found to be a consequence of the current
    /// active set (dependent and satisfied), so it is not selected again until the active
    /// set changes; otherwise drift of `x` at rounding level could make it look violated.
    redundant_at: Vec<u64>,
    input_error: Option<QpError>,
    infeasible: Option<QpError>,
}

impl<Q: Borrow<DenseQp>> ActiveSetSolver<Q> {
    /// A solver for linear term `f` with no rows; its state is the unconstrained minimiser.
    /// The factorised Hessian is borrowed (`&DenseQp`) or shared (`Arc<DenseQp>`).
    pub fn new(qp: Q, f: &[f64], settings: GiSettings) -> Self {
        let n = qp.borrow().n;
        let mut s = Self {
            qp,
            settings,
            f: Vec::with_capacity(n),
            a: Vec::new(),
            b: Vec::new(),
            is_eq: Vec::new(),
            norms: Vec::new(),
            max_norm: 0.0,
            pos: Vec::new(),
            x: vec![0.0; n],
            q1: vec![0.0; n * n],
            ft: vec![0.0; n],
            r: vec![0.0; n * n],
            active: Vec::with_capacity(n),
            u: Vec::with_capacity(n),
            sign: Vec::with_capacity(n),
            span: Vec::new(),
            np_span: (0, n),
            np_norm: 0.0,
            np: vec![0.0; n],
            at: vec![0.0; n],
            d: vec![0.0; n],
            rho: vec![0.0; n],
            d2sq: 0.0,
            dn: 0.0,
            z: vec![0.0; n],
            rdir: vec![0.0; n],
            work: vec![0.0; n],
            // At most `n` rows are active (they are linearly independent).
            kept: Vec::with_capacity(n * n),
            carried: 0,
            reused: 0,
            iterations: 0,
            version: 0,
            redundant_at: Vec::new(),
            input_error: None,
            infeasible: None,
        };
        s.reset(f);
        s
    }

    /// Make room for `rows` rows in all, so that adding up to that many after a
    /// [`reset`](Self::reset) allocates nothing (a control loop re-solving at every step).
    pub fn reserve_rows(&mut self, rows: usize) {
        let n = self.qp.borrow().n;
        let more = rows.saturating_sub(self.b.len());
        self.a.reserve(more * n);
        self.b.reserve(more);
        self.is_eq.reserve(more);
        self.norms.reserve(more);
        self.pos.reserve(more);
        self.span.reserve(more);
        self.redundant_at.reserve(more);
    }

    /// Start over with linear term `f`: drop all rows and the active set, keep capacity.
    ///
    /// The factorisation of the dropped active set is kept (up to
    /// [`GiSettings::factor_reuse_limit`] times in a row): `Q1` and `R` depend only on `H`
    /// and the active rows, not on `f` or the bounds, so when the next problem's
    /// [`warm_start`](Self::warm_start) lists the same rows first they are reused instead of
    /// being added again one at a time.
    pub fn reset(&mut self, f: &[f64]) {
        let n = self.qp.borrow().n;
        self.kept.clear();
        self.reused = 0;
        let usable = self.input_error.is_none() && self.infeasible.is_none();
        if usable && !self.active.is_empty() && self.carried < self.settings.factor_reuse_limit {
            // Inequalities in activation order, up to the first equality or reversed row
            // (a later `warm_start` adds its rows as inequalities).
            for k in 0..self.active.len() {
                let row = self.active[k];
                if self.is_eq[row] || self.sign[k] != 1.0 {
                    break;
                }
                self.kept.extend_from_slice(&self.a[row * n..(row + 1) * n]);
            }
        }
        if !self.kept.is_empty() {
            self.carried += 1;
        } else {
            self.carried = 0;
        }
        self.a.clear();
        self.b.clear();
        self.is_eq.clear();
        self.norms.clear();
        self.span.clear();
        self.max_norm = 0.0;
        self.pos.clear();
        self.redundant_at.clear();
        self.version = self.version.wrapping_add(1);
        self.active.clear();
        self.u.clear();
        self.sign.clear();
        self.iterations = 0;
        self.input_error = None;
        self.infeasible = None;
        self.f.clear();
        if f.len() != n {
            self.input_error = Some(QpError::DimensionMismatch {
                what: format!("f has length {}, expected {n}", f.len()),
            });
            self.f.resize(n, 0.0);
        } else if f.iter().any(|v| !v.is_finite()) {
            self.input_error = Some(QpError::NonFinite { what: "f".into() });
            self.f.resize(n, 0.0);
        } else {
            self.f.extend_from_slice(f);
        }
        self.qp
            .borrow()
            .minimizer_into(&self.f, &mut self.ft, &mut self.x);
    }

    /// Forget a factorisation kept by `reset` (the empty active set needs none).
    fn drop_kept(&mut self) {
        if !self.kept.is_empty() {
            self.kept.clear();
            self.carried = 0;
        }
    }

    /// Take up a factorisation kept by `reset` for the longest prefix of `rows` that are
    /// the kept rows, bit for bit and in the same order; returns its length.
    fn adopt_kept(&mut self, rows: &[usize]) -> usize {
        let n = self.qp.borrow().n;
        let kept_q = self.kept.len() / n.max(1);
        let mut m = 0;
        while m < kept_q && m < rows.len() {
            let i = rows[m];
            let same = self.pos[i] == INACTIVE
                && !self.is_eq[i]
                && self.a[i * n..(i + 1) * n] == self.kept[m * n..(m + 1) * n];
            if !same {
                break;
            }
            // Mark it now so a repeated index later in `rows` does not match again.
            self.pos[i] = m;
            m += 1;
        }
        self.reused = m;
        if m == 0 {
            self.drop_kept();
            return 0;
        }
        // The leading `m` columns of `Q1` and `R` factorise the first `m` kept rows.
        for &i in &rows[..m] {
            self.active.push(i);
            self.u.push(0.0);
            self.sign.push(1.0);
        }
        self.kept.clear();
        self.version = self.version.wrapping_add(1);
        m
    }

    /// Add the candidate inequality `a^T x >= b` and return its index. Does not solve.
    pub fn add_row(&mut self, a: &[f64], b: f64) -> usize {
        self.push_row(a, b, false)
    }

    /// Add the equality `a^T x = b` and return its index (same index space as
    /// [`add_row`](Self::add_row)). Does not solve.
    pub fn add_equality(&mut self, a: &[f64], b: f64) -> usize {
        self.push_row(a, b, true)
    }

    fn push_row(&mut self, a: &[f64], b: f64, is_eq: bool) -> usize {
        let n = self.qp.borrow().n;
        let idx = self.b.len();
        if a.len() != n {
            if self.input_error.is_none() {
                self.input_error = Some(QpError::DimensionMismatch {
                    what: format!("row {idx} has length {}, expected {n}", a.len()),
                });
            }
            // Keep the row-major layout intact; the solver refuses to run anyway.
            self.a.resize(self.a.len() + n, 0.0);
            self.b.push(0.0);
        } else {
            if (a.iter().any(|v| !v.is_finite()) || !b.is_finite()) && self.input_error.is_none() {
                self.input_error = Some(QpError::NonFinite {
                    what: format!("row {idx}"),
                });
            }
            self.a.extend_from_slice(a);
            self.b.push(b);
        }
        let row = &self.a[idx * n..(idx + 1) * n];
        let norm = dot(row, row).sqrt();
        let lo = row.iter().position(|v| *v != 0.0).unwrap_or(0);
        let hi = row.iter().rposition(|v| *v != 0.0).map_or(lo, |h| h + 1);
        self.span.push((lo, hi));
        self.max_norm = self.max_norm.max(norm);
        self.norms.push(norm);
        self.is_eq.push(is_eq);
        self.pos.push(INACTIVE);
        self.redundant_at.push(u64::MAX);
        idx
    }

    /// Current primal point.
    pub fn x(&self) -> &[f64] {
        &self.x
    }

    /// Objective `1/2 x^T H x + f^T x` at the current point.
    pub fn objective(&self) -> f64 {
        self.qp.borrow().objective(&self.f, &self.x)
    }

    /// Active row indices (inequalities and equalities), in activation order.
    pub fn active_rows(&self) -> &[usize] {
        &self.active
    }

    /// Multiplier of `row` in the convention `H x + f = sum_i y_i a_i`: `>= 0` for
    /// inequalities, any sign for equalities, `0` for inactive (or unknown) rows.
    pub fn multiplier(&self, row: usize) -> f64 {
        match self.pos.get(row) {
            Some(&k) if k != INACTIVE => {
                let y = self.sign[k] * self.u[k];
                if self.is_eq[row] { y } else { y.max(0.0) }
            }
            _ => 0.0,
        }
    }

    /// Goldfarb–Idnani iterations (steps that add, drop or test a row in
    /// [`solve`](Self::solve)) since `new` / `reset`. The factor updates of
    /// [`warm_start`](Self::warm_start) are not counted: they involve no violation scan or
    /// step, which is where a cold solve spends its time.
    pub fn iterations(&self) -> usize {
        self.iterations
    }

    /// How many rows of the last [`warm_start`](Self::warm_start) took their factorisation
    /// over from the problem before the last [`reset`](Self::reset) (0 after `reset`).
    pub fn reused_rows(&self) -> usize {
        self.reused
    }

    /// Number of rows added since `new` / `reset`.
    pub fn num_rows(&self) -> usize {
        self.b.len()
    }

    /// Row `i` as `(a_i, b_i)`.
    ///
    /// # Panics
    /// If `i >= num_rows()`.
    pub fn row(&self, i: usize) -> (&[f64], f64) {
        let n = self.qp.borrow().n;
        (&self.a[i * n..(i + 1) * n], self.b[i])
    }

    /// Whether row `i` is an equality.
    pub fn is_equality(&self, i: usize) -> bool {
        self.is_eq.get(i).copied().unwrap_or(false)
    }

    /// The deferred input error, if an infallible method received bad input.
    pub fn input_error(&self) -> Option<&QpError> {
        self.input_error.as_ref()
    }

    fn check_usable(&self) -> Result<(), QpError> {
        if let Some(e) = &self.input_error {
            return Err(e.clone());
        }
        if let Some(e) = &self.infeasible {
            return Err(e.clone());
        }
        Ok(())
    }

    /// Activate `rows` (e.g. the active set of the previous, similar problem) before the
    /// next [`solve`](Self::solve).
    ///
    /// Each listed row that is not active and is linearly independent of the rows activated
    /// so far is added to the active set as an equality (no step, no ratio test). Then the
    /// point and multipliers of that working set are computed directly, and while some
    /// inequality has a negative multiplier the most negative one is dropped. What remains
    /// is a valid Goldfarb–Idnani state, so `solve` continues normally and reaches the same
    /// optimum as a cold solve; the work saved is that of finding the active rows one
    /// violation scan at a time. Rows already active (e.g. after a previous solve) stay.
    ///
    /// # Errors
    /// `DimensionMismatch` for an unknown row index; a deferred input error; a previous
    /// `Infeasible`.
    pub fn warm_start(&mut self, rows: &[usize]) -> Result<(), QpError> {
        simd::dispatch(WarmStart(self, rows))
    }

    #[inline(always)]
    fn warm_start_inline(&mut self, rows: &[usize]) -> Result<(), QpError> {
        self.check_usable()?;
        if let Some(&bad) = rows.iter().find(|&&i| i >= self.b.len()) {
            return Err(QpError::DimensionMismatch {
                what: format!(
                    "warm-start row {bad} does not exist ({} rows)",
                    self.b.len()
                ),
            });
        }
        let n = self.qp.borrow().n;
        let reused = self.adopt_kept(rows);
        for &i in &rows[reused..] {
            if self.active.len() >= n {
                break;
            }
            if self.pos[i] != INACTIVE {
                continue;
            }
            for k in 0..n {
                self.np[k] = self.a[i * n + k];
            }
            self.np_span = self.span[i];
            self.np_norm = self.norms[i];
            self.compute_d();
            if self.is_dependent() {
                continue;
            }
            self.add_active(i, 1.0, 0.0);
        }
        loop {
            self.recompute_pair();
            let mut worst = None;
            let mut worst_u = 0.0;
            for k in 0..self.active.len() {
                if !self.is_eq[self.active[k]] && self.u[k] < worst_u {
                    worst_u = self.u[k];
                    worst = Some(k);
                }
            }
            match worst {
                Some(k) => self.drop_active(k),
                None => break,
            }
        }
        Ok(())
    }

    /// Iterate until every row holds within the feasibility tolerance.
    ///
    /// # Errors
    /// `Infeasible` with a Farkas certificate; `MaxIterations`; a deferred input error.
    pub fn solve(&mut self) -> Result<GiStatus, QpError> {
        simd::dispatch(Solve(self, true))
    }

    /// [`solve`](Self::solve) without the final drift-free recomputation of the point and
    /// multipliers: for an intermediate solve whose point only guides the next search for
    /// violated rows (the planner's coarse scans), where drift at the rounding level of the
    /// updates does not matter. The next `solve` continues from it and refines as usual.
    ///
    /// # Errors
    /// As [`solve`](Self::solve).
    pub fn solve_unrefined(&mut self) -> Result<GiStatus, QpError> {
        simd::dispatch(Solve(self, false))
    }

    #[inline(always)]
    fn solve_inline(&mut self, refine: bool) -> Result<GiStatus, QpError> {
        self.check_usable()?;
        self.drop_kept();
        let n = self.qp.borrow().n;
        let mut iters = 0usize;
        let mut dependent_steps = 0usize;
        // The point is recomputed from (Q1, R, A) once the iteration ends, removing the drift
        // of the many small updates; if that reveals a violation, iteration resumes.
        let mut refined = false;
        loop {
            let Some(p) = self.most_violated() else {
                if refine && !refined {
                    self.recompute_pair();
                    self.clamp_multipliers();
                    refined = true;
                    continue;
                }
                return Ok(GiStatus {
                    iterations: iters,
                    num_active: self.active.len(),
                    max_violation: self.max_violation(),
                    dependent_steps,
                });
            };
            refined = false;
            if self.norms[p] <= ZERO_ROW_REL * self.max_norm {
                // `0 >= b_p` (or `0 = b_p`) with `|b_p| > tol`: the row alone, weighted by the
                // sign of `b_p`, is a Farkas certificate.
                let err = QpError::Infeasible {
                    violated_row: p,
                    certificate: vec![(p, self.b[p].signum())],
                };
                self.infeasible = Some(err.clone());
                return Err(err);
            }
            if iters >= self.settings.max_iterations {
                return Err(QpError::MaxIterations { iterations: iters });
            }
            // Orient the entering row so that it is violated from below.
            let row = &self.a[p * n..(p + 1) * n];
            let slack = dot(row, &self.x) - self.b[p];
            let mut sgn = if self.is_eq[p] && slack > 0.0 {
                -1.0
            } else {
                1.0
            };
            for (npk, ak) in self.np.iter_mut().zip(row) {
                *npk = sgn * ak;
            }
            self.np_span = self.span[p];
            self.np_norm = self.norms[p];
            let mut bp = sgn * self.b[p];
            let mut up = 0.0;
            loop {
                iters += 1;
                self.iterations += 1;
                let q = self.active.len();
                self.compute_d();
                let dependent = self.is_dependent();
                self.compute_z();
                self.compute_r();
                // Partial step: largest dual step keeping active inequality multipliers >= 0.
                let rmax = self.rdir[..q].iter().fold(0.0f64, |m, v| m.max(v.abs()));
                let rfloor = if dependent { 1e-13 * rmax } else { 0.0 };
                let mut t1 = f64::INFINITY;
                let mut block = None;
                for k in 0..q {
                    if !self.is_eq[self.active[k]] && self.rdir[k] > rfloor {
                        let t = self.u[k].max(0.0) / self.rdir[k];
                        if t < t1 {
                            t1 = t;
                            block = Some(k);
                        }
                    }
                }
                let sp = dot(&self.np, &self.x) - bp;
                if dependent {
                    dependent_steps += 1;
                    // n_p = N_A r, so at the exact point (active rows tight) the slack of p is
                    // r^T b'_A - b'_p = -sigma, free of the drift in x. If that is within
                    // tolerance, p is redundant with the active rows rather than violated.
                    let (sigma, scale) = self.dependent_slack(bp);
                    let thr = self.settings.feasibility_tol.max(ROUNDING_FACTOR * scale);
                    if self.is_eq[p] && up == 0.0 && sigma < -thr {
                        // The drift-free slack says the equality is violated from the other
                        // side than x suggested: enter it with the opposite orientation.
                        sgn = -sgn;
                        bp = -bp;
                        for v in self.np.iter_mut() {
                            *v = -*v;
                        }
                        continue;
                    }
                    let redundant = if self.is_eq[p] {
                        sigma.abs() <= thr
                    } else {
                        sigma <= thr
                    };
                    // Only before any dual step for p: abandoning p later would undo those
                    // steps and could cycle. Later, a redundant p without a blocking row is
                    // folded in (u_p n_p = N_A (u_p r)) rather than reported as infeasible.
                    if redundant && (up == 0.0 || block.is_none()) {
                        for i in 0..q {
                            self.u[i] += up * self.rdir[i];
                        }
                        self.clamp_multipliers();
                        self.redundant_at[p] = self.version;
                        break;
                    }
                    let Some(k) = block else {
                        let err = self.certificate(p, sgn);
                        self.infeasible = Some(err.clone());
                        return Err(err);
                    };
                    for i in 0..q {
                        self.u[i] -= t1 * self.rdir[i];
                    }
                    up += t1;
                    self.u[k] = 0.0;
                    self.drop_active(k);
                    continue;
                }
                let ztn = self.d2sq;
                let t2 = (-sp).max(0.0) / ztn;
                let t = t1.min(t2);
                for i in 0..n {
                    self.x[i] += t * self.z[i];
                }
                for i in 0..q {
                    self.u[i] -= t * self.rdir[i];
                }
                up += t;
                if t2 <= t1 {
                    // Full step: p now holds with equality; `d` and `rho` are still those of
                    // n_p.
                    self.add_active(p, sgn, up);
                    break;
                }
                let Some(k) = block else {
                    // t1 finite implies a blocking row; unreachable, but never loop on it.
                    break;
                };
                self.u[k] = 0.0;
                self.drop_active(k);
            }
        }
    }

    /// Largest raw violation (`max(0, b_i - a_i^T x)`, `|a_i^T x - b_i|` for equalities)
    /// over all rows, active ones included.
    #[inline(always)]
    fn max_violation(&self) -> f64 {
        let n = self.qp.borrow().n;
        let mut max_viol: f64 = 0.0;
        for i in 0..self.b.len() {
            let (lo, hi) = self.span[i];
            let s = dot(&self.a[i * n + lo..i * n + hi], &self.x[lo..hi]) - self.b[i];
            max_viol = max_viol.max(if self.is_eq[i] { s.abs() } else { -s });
        }
        max_viol
    }

    /// The most violated inactive row (violation measured in distance, `viol / |a_i|`).
    /// Active rows and rows known to be implied by them are skipped before their product
    /// is formed (a fifth of the rows of a replan's QP).
    #[inline(always)]
    fn most_violated(&self) -> Option<usize> {
        let n = self.qp.borrow().n;
        let xnorm = dot(&self.x, &self.x).sqrt();
        let tol = self.settings.feasibility_tol;
        let mut best = None;
        let mut best_score = 0.0;
        for i in 0..self.b.len() {
            if self.pos[i] != INACTIVE || self.redundant_at[i] == self.version {
                continue;
            }
            let (lo, hi) = self.span[i];
            let row = &self.a[i * n + lo..i * n + hi];
            let s = dot(row, &self.x[lo..hi]) - self.b[i];
            let viol = if self.is_eq[i] { s.abs() } else { -s };
            if self.norms[i] <= ZERO_ROW_REL * self.max_norm {
                // A constant condition: judged by its bound alone, not by `a_i^T x`, which
                // is rounding noise times `x`.
                let b = self.b[i];
                let broken = if self.is_eq[i] {
                    b.abs() > tol
                } else {
                    b > tol
                };
                if broken && best_score < f64::INFINITY {
                    best_score = f64::INFINITY;
                    best = Some(i);
                }
                continue;
            }
            let floor = ROUNDING_FACTOR * (self.norms[i] * xnorm + self.b[i].abs());
            if viol > tol.max(floor) {
                let score = viol / self.norms[i].max(f64::MIN_POSITIVE);
                if score > best_score {
                    best_score = score;
                    best = Some(i);
                }
            }
        }
        best
    }

    /// GI's `d = J^T np` for the entering row, without `J`: `at = L^{-1} np` (one
    /// triangular product over the row's span), then `d1 = Q1^T at` and `rho = at - Q1 d1`
    /// by classical Gram–Schmidt, repeated once when the first pass cancelled more than
    /// half of `|at|^2` ("twice is enough": `rho` is then orthogonal to `Q1` to working
    /// precision, so `|rho|`, GI's `|d2|`, is accurate even for a row that is dependent to
    /// 1e-8, which one pass would not resolve; without that cancellation one pass already
    /// is, and the second would change `rho` at the rounding level only).
    #[inline(always)]
    fn compute_d(&mut self) {
        let n = self.qp.borrow().n;
        let q = self.active.len();
        self.qp
            .borrow()
            .l_inv_mul(&self.np, self.np_span, &mut self.at);
        self.rho.copy_from_slice(&self.at);
        self.d[..q].fill(0.0);
        let at_sq = dot(&self.at, &self.at);
        for pass in 0..2 {
            if pass == 1 && dot(&self.rho, &self.rho) > 0.5 * at_sq {
                break;
            }
            for c in 0..q {
                self.work[c] = dot(&self.q1[c * n..(c + 1) * n], &self.rho);
            }
            for c in 0..q {
                let t = self.work[c];
                self.d[c] += t;
                if t != 0.0 {
                    let col = &self.q1[c * n..(c + 1) * n];
                    for (rk, qk) in self.rho.iter_mut().zip(col) {
                        *rk -= t * qk;
                    }
                }
            }
        }
        self.d2sq = dot(&self.rho, &self.rho);
        self.dn = at_sq.sqrt();
    }

    /// Whether `np` (with [`Self::compute_d`] done) is linearly dependent on the active rows:
    /// `|d2|` (the part outside their span, in the `H^{-1}` metric) is at most a small
    /// fraction of `|d|`, or at the rounding level of computing `d` at all.
    #[inline(always)]
    fn is_dependent(&self) -> bool {
        let d2 = self.d2sq.sqrt();
        let npn = self.np_norm;
        let floor = ROUNDING_FACTOR * self.qp.borrow().j_norm * npn;
        d2 <= DEPENDENCE_REL_TOL * self.dn + floor
    }

    /// Primal direction `z = J2 d2 = L^{-T} Q2 Q2^T L^{-1} np = L^{-T} rho`.
    #[inline(always)]
    fn compute_z(&mut self) {
        self.qp.borrow().l_inv_t_mul(&self.rho, &mut self.z);
    }

    /// Dual direction `r = R^{-1} d1`.
    #[inline(always)]
    fn compute_r(&mut self) {
        let n = self.qp.borrow().n;
        let q = self.active.len();
        for i in (0..q).rev() {
            let mut s = self.d[i];
            for k in (i + 1)..q {
                s -= self.r[k * n + i] * self.rdir[k];
            }
            self.rdir[i] = s / self.r[i * n + i];
        }
    }

    /// Append row `p` (oriented by `sgn`, multiplier `up`) to the active set, using
    /// [`Self::compute_d`]'s `d1` and `rho`: `Q1` gains the column `rho / |rho|` and `R` the
    /// column `[d1; |rho|]` (GI's Householder reflection of `d2` onto `|d2| e_1`, which
    /// moves exactly that direction from `Q2` into `Q1`; the diagonal of `R` is positive).
    #[inline(always)]
    fn add_active(&mut self, p: usize, sgn: f64, up: f64) {
        let n = self.qp.borrow().n;
        let q = self.active.len();
        let sigma = self.d2sq.sqrt();
        debug_assert!(sigma > 0.0, "add_active needs an independent row");
        let inv = if sigma > 0.0 { 1.0 / sigma } else { 0.0 };
        for (c, rk) in self.q1[q * n..(q + 1) * n].iter_mut().zip(&self.rho) {
            *c = rk * inv;
        }
        for i in 0..q {
            self.r[q * n + i] = self.d[i];
        }
        self.r[q * n + q] = sigma;
        self.active.push(p);
        self.u.push(up);
        self.sign.push(sgn);
        self.pos[p] = q;
        self.version = self.version.wrapping_add(1);
    }

    /// Remove active position `k`: shift the later columns of `R` left and restore its
    /// triangular form by rotations of rows of `R` (and the matching columns of `Q1`).
    #[inline(always)]
    fn drop_active(&mut self, k: usize) {
        let n = self.qp.borrow().n;
        let q = self.active.len();
        let row = self.active.remove(k);
        self.u.remove(k);
        self.sign.remove(k);
        self.pos[row] = INACTIVE;
        self.version = self.version.wrapping_add(1);
        for (pos, &r) in self.active.iter().enumerate().skip(k) {
            self.pos[r] = pos;
        }
        for c in k..(q - 1) {
            for i in 0..=(c + 1) {
                self.r[c * n + i] = self.r[(c + 1) * n + i];
            }
        }
        for c in k..(q - 1) {
            let (a, b) = (self.r[c * n + c], self.r[c * n + c + 1]);
            if b == 0.0 {
                continue;
            }
            let h = a.hypot(b);
            let (cs, sn) = (a / h, b / h);
            self.r[c * n + c] = h;
            self.r[c * n + c + 1] = 0.0;
            for l in (c + 1)..(q - 1) {
                let (x, y) = (self.r[l * n + c], self.r[l * n + c + 1]);
                self.r[l * n + c] = cs * x + sn * y;
                self.r[l * n + c + 1] = -sn * x + cs * y;
            }
            rotate_columns(&mut self.q1, n, c, c + 1, cs, sn);
        }
    }

    /// Recompute `x` and `u` for the current active set directly from `Q1` and `R`.
    ///
    /// With `x = L^{-T} w` the objective becomes `1/2 |w|^2 + ft^T w` (`ft = L^{-1} f`) and
    /// the active rows `R^T Q1^T w = b_A`, so `Q1^T w = w1 = R^{-T} b_A` and the part of `w`
    /// outside `Q1` is that of `-ft`: `w = Q1 (w1 + Q1^T ft) - ft`. The multipliers solve
    /// `R u = w1 + Q1^T ft`. This removes the drift of many incremental steps.
    #[inline(always)]
    fn recompute_pair(&mut self) {
        let n = self.qp.borrow().n;
        let q = self.active.len();
        // w1 = R^{-T} b_A (forward substitution), stored in `work`.
        for i in 0..q {
            let mut s = self.sign[i] * self.b[self.active[i]];
            for k in 0..i {
                s -= self.r[i * n + k] * self.work[k];
            }
            self.work[i] = s / self.r[i * n + i];
        }
        // rdir = w1 + Q1^T ft; w (in `rho`) = Q1 rdir - ft.
        for i in 0..q {
            self.rdir[i] = self.work[i] + dot(&self.q1[i * n..(i + 1) * n], &self.ft);
        }
        for (w, f) in self.rho.iter_mut().zip(&self.ft) {
            *w = -f;
        }
        for i in 0..q {
            let c = self.rdir[i];
            if c != 0.0 {
                for (w, qk) in self.rho.iter_mut().zip(&self.q1[i * n..(i + 1) * n]) {
                    *w += c * qk;
                }
            }
        }
        self.qp.borrow().l_inv_t_mul(&self.rho, &mut self.x);
        // u = R^{-1} (w1 + Q1^T ft).
        for i in (0..q).rev() {
            let mut s = self.rdir[i];
            for k in (i + 1)..q {
                s -= self.r[k * n + i] * self.u[k];
            }
            self.u[i] = s / self.r[i * n + i];
        }
    }

    /// For an entering row dependent on the active rows (`n_p = N_A r`, `r` in `rdir`):
    /// `sigma = b'_p - r^T b'_A` (its drift-free violation) and the rounding scale of that
    /// inference, `|a_p||x| + |b_p| + sum_k |r_k| (|a_k||x| + |b_k|)`.
    ///
    /// The scale matters at degenerate vertices: each active row holds at `x` only to its
    /// own rounding level, and the slack of `p` inferred through `r` inherits those errors
    /// weighted by `|r_k|`, which grow with the ill-conditioning of the active rows. A
    /// violation below that propagated level is indistinguishable from zero.
    #[inline(always)]
    fn dependent_slack(&self, bp: f64) -> (f64, f64) {
        let xnorm = dot(&self.x, &self.x).sqrt();
        let mut sigma = bp;
        let mut scale = bp.abs() + dot(&self.np, &self.np).sqrt() * xnorm;
        for k in 0..self.active.len() {
            let row = self.active[k];
            let t = self.rdir[k] * self.sign[k] * self.b[row];
            sigma -= t;
            scale += t.abs() + self.rdir[k].abs() * self.norms[row] * xnorm;
        }
        (sigma, scale)
    }

    /// Inequality multipliers that came out slightly negative from rounding are zero.
    #[inline(always)]
    fn clamp_multipliers(&mut self) {
        for k in 0..self.active.len() {
            if !self.is_eq[self.active[k]] && self.u[k] < 0.0 {
                self.u[k] = 0.0;
            }
        }
    }

    /// Farkas certificate when the entering row `p` (orientation `sgn`) is dependent on the
    /// active rows, `n_p = N_A r`, and no active inequality has `r_k > 0`:
    /// `y_p = sgn`, `y_k = -r_k sign_k` gives `sum y_i a_i = n_p - N_A r = 0`, and since the
    /// active rows hold with equality at `x` while `p` is violated,
    /// `sum y_i b_i = b'_p - r^T b'_A = b'_p - n_p^T x > 0`.
    fn certificate(&self, p: usize, sgn: f64) -> QpError {
        let q = self.active.len();
        let mut certificate = Vec::with_capacity(q + 1);
        certificate.push((p, sgn));
        for k in 0..q {
            let row = self.active[k];
            let mut w = -self.rdir[k] * self.sign[k];
            if !self.is_eq[row] {
                // r_k <= rounding floor here; a tiny positive r_k is rounding noise.
                w = w.max(0.0);
            }
            if w != 0.0 {
                certificate.push((row, w));
            }
        }
        QpError::Infeasible {
            violated_row: p,
            certificate,
        }
    }
}

/// [`ActiveSetSolver::solve`] through [`simd::dispatch`].
struct Solve<'s, Q: Borrow<DenseQp>>(&'s mut ActiveSetSolver<Q>, bool);

impl<Q: Borrow<DenseQp>> simd::Kernel for Solve<'_, Q> {
    type Output = Result<GiStatus, QpError>;
    #[inline(always)]
    fn run(self) -> Self::Output {
        self.0.solve_inline(self.1)
    }
}

/// [`ActiveSetSolver::warm_start`] through [`simd::dispatch`].
struct WarmStart<'s, 'r, Q: Borrow<DenseQp>>(&'s mut ActiveSetSolver<Q>, &'r [usize]);

impl<Q: Borrow<DenseQp>> simd::Kernel for WarmStart<'_, '_, Q> {
    type Output = Result<(), QpError>;
    #[inline(always)]
    fn run(self) -> Self::Output {
        self.0.warm_start_inline(self.1)
    }
}

/// `a^T b` with eight running sums (combined pairwise, `((s0 + s1) + (s2 + s3)) + ((s4 +
/// s5) + (s6 + s7))`, plus the tail): one sum in sequence waits for each addition to
/// finish, eight fill one AVX-512 register (two AVX2 ones) and halve the loop trips of the
/// short products with a row's span. A fixed order all the same, so the result does not
/// depend on the machine.
#[inline(always)]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut s = [0.0f64; 8];
    let mut ca = a.chunks_exact(8);
    let mut cb = b.chunks_exact(8);
    for (x, y) in (&mut ca).zip(&mut cb) {
        for l in 0..8 {
            s[l] += x[l] * y[l];
        }
    }
    let mut tail = 0.0;
    for (x, y) in ca.remainder().iter().zip(cb.remainder()) {
        tail += x * y;
    }
    (((s[0] + s[1]) + (s[2] + s[3])) + ((s[4] + s[5]) + (s[6] + s[7]))) + tail
}

/// `[J_a, J_b] <- [c J_a + s J_b, -s J_a + c J_b]` for columns `a`, `b` of a column-major
/// `n x n` matrix.
#[inline(always)]
fn rotate_columns(j: &mut [f64], n: usize, a: usize, b: usize, c: f64, s: f64) {
    debug_assert!(a < b);
    let (left, right) = j.split_at_mut(b * n);
    let ca = &mut left[a * n..(a + 1) * n];
    let cb = &mut right[..n];
    for (x, y) in ca.iter_mut().zip(cb.iter_mut()) {
        let (xa, xb) = (*x, *y);
        *x = c * xa + s * xb;
        *y = -s * xa + c * xb;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Deterministic test data (SplitMix64), independent of other modules.
    struct Gen(u64);
    impl Gen {
        fn normal(&mut self) -> f64 {
            let mut u = || {
                self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
                let mut z = self.0;
                z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
                z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
                ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
            };
            let (u1, u2) = (u().max(1e-300), u());
            (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
        }
    }

    /// With `J1 = L^{-T} Q1` (GI's leading columns of `J`, formed here from scratch):
    /// `J1^T H J1 = I` and `J1^T N_A = R` with `N_A` the oriented active rows, and `N_A` has
    /// no part outside `Q1` (`(I - Q1 Q1^T) L^{-1} N_A = 0`): the invariants every update
    /// must preserve.
    fn check_invariants<Q: std::borrow::Borrow<DenseQp>>(s: &ActiveSetSolver<Q>, tol: f64) {
        let qp: &DenseQp = s.qp.borrow();
        let n = qp.n;
        let q = s.active.len();
        let h = &qp.h;
        let j0 = |i: usize, c: usize| if i <= c { qp.j0[c * n + i] } else { 0.0 };
        let j1: Vec<Vec<f64>> = (0..q)
            .map(|c| {
                (0..n)
                    .map(|i| (0..n).map(|k| j0(i, k) * s.q1[c * n + k]).sum())
                    .collect()
            })
            .collect();
        for c1 in 0..q {
            for c2 in 0..q {
                let mut v = 0.0;
                for i in 0..n {
                    for k in 0..n {
                        v += j1[c1][i] * h[(i, k)] * j1[c2][k];
                    }
                }
                let want = if c1 == c2 { 1.0 } else { 0.0 };
                assert!((v - want).abs() < tol, "J1^T H J1 [{c1},{c2}] = {v}");
            }
        }
        for (col, &row) in s.active.iter().enumerate() {
            let (a, _) = s.row(row);
            let scale = a.iter().map(|v| v * v).sum::<f64>().sqrt() * qp.j_norm;
            for i in 0..q {
                let v: f64 = (0..n).map(|k| j1[i][k] * s.sign[col] * a[k]).sum();
                let want = if i <= col { s.r[col * n + i] } else { 0.0 };
                assert!(
                    (v - want).abs() < tol * scale,
                    "(J1^T N)[{i},{col}] = {v}, R gives {want} (q = {q})"
                );
            }
            // L^{-1} a minus its projection on Q1.
            let la: Vec<f64> = (0..n)
                .map(|i| (0..n).map(|k| j0(k, i) * s.sign[col] * a[k]).sum())
                .collect();
            for k in 0..n {
                let proj: f64 = (0..q)
                    .map(|c| s.q1[c * n + k] * (0..n).map(|m| s.q1[c * n + m] * la[m]).sum::<f64>())
                    .sum();
                assert!(
                    (la[k] - proj).abs() < tol * scale,
                    "row {row} has a part {} outside Q1",
                    la[k] - proj
                );
            }
        }
    }

    #[test]
    fn updates_keep_the_invariants() {
        let mut g = Gen(3);
        let n = 7;
        let m = DMatrix::from_fn(n, n, |_, _| g.normal());
        let h = &m * m.transpose() + DMatrix::identity(n, n);
        let qp = DenseQp::new(&h).unwrap();
        let f: Vec<f64> = (0..n).map(|_| 3.0 * g.normal()).collect();
        let mut s = ActiveSetSolver::new(&qp, &f, GiSettings::default());
        for i in 0..25 {
            // Some rows are zero at the start or the end (their spans skip those entries).
            let a: Vec<f64> = (0..n)
                .map(|k| {
                    if (i % 3 == 1 && k < 2) || (i % 3 == 2 && k + 3 >= n) {
                        0.0
                    } else {
                        g.normal()
                    }
                })
                .collect();
            // x = 0 is feasible, so the problem is.
            s.add_row(&a, -g.normal().abs());
        }
        s.add_equality(&[1.0; 7], 0.0);
        // Activate rows one by one (with drops in between) and check after each change.
        for i in 0..6 {
            for k in 0..n {
                s.np[k] = s.a[i * n + k];
            }
            s.np_span = s.span[i];
            s.np_norm = s.norms[i];
            s.compute_d();
            s.add_active(i, 1.0, 0.0);
            check_invariants(&s, 1e-10);
        }
        s.drop_active(2);
        check_invariants(&s, 1e-10);
        s.drop_active(0);
        check_invariants(&s, 1e-10);
        s.drop_active(s.active.len() - 1);
        check_invariants(&s, 1e-10);
        // A full solve (additions, partial steps and drops) keeps them as well.
        s.active.clone().iter().for_each(|_| s.drop_active(0));
        s.solve().unwrap();
        assert!(
            s.active.len() >= 3,
            "the test should exercise several active rows"
        );
        check_invariants(&s, 1e-10);
        // The recomputed pair is a KKT point of the active set.
        let mut grad: Vec<f64> = (0..n)
            .map(|i| (0..n).map(|k| h[(i, k)] * s.x[k]).sum::<f64>() + f[i])
            .collect();
        for r in 0..s.num_rows() {
            let y = s.multiplier(r);
            let (a, _) = s.row(r);
            for k in 0..n {
                grad[k] -= y * a[k];
            }
        }
        assert!(grad.iter().all(|v| v.abs() < 1e-10), "{grad:?}");
    }

    /// Rows implied by the active set must be recognised from their drift-free slack even
    /// when `x` has drifted (simulated here by moving `x` off the active equality).
    #[test]
    fn drift_does_not_fool_the_dependence_logic() {
        let h = DMatrix::identity(3, 3);
        let qp = DenseQp::new(&h).unwrap();
        let mut s = ActiveSetSolver::new(&qp, &[0.0; 3], GiSettings::default());
        s.add_equality(&[1.0, 1.0, 1.0], 1.0);
        s.solve().unwrap();
        assert_eq!(s.active_rows(), &[0]);

        // A consistent copy (scaled by 2) looks violated at the drifted x: it is implied.
        for v in s.x.iter_mut() {
            *v += 1e-7;
        }
        let copy = s.add_equality(&[2.0, 2.0, 2.0], 2.0);
        let st = s.solve().unwrap();
        assert!(st.dependent_steps >= 1);
        assert_eq!(s.active_rows(), &[0]);
        assert_eq!(s.multiplier(copy), 0.0);
        let sum: f64 = s.x().iter().sum();
        assert!(
            (sum - 1.0).abs() < 1e-15,
            "refined x is back on the equality"
        );

        // An inconsistent copy x1 + x2 + x3 = 1 + 1e-6 whose drifted slack has the wrong
        // sign: the drift-free slack shows the true direction, and the certificate is right.
        for v in s.x.iter_mut() {
            *v += 1e-6;
        }
        let bad = s.add_equality(&[1.0, 1.0, 1.0], 1.0 + 1e-6);
        match s.solve() {
            Err(QpError::Infeasible {
                violated_row,
                certificate,
            }) => {
                assert_eq!(violated_row, bad);
                let w = |r: usize| {
                    certificate
                        .iter()
                        .find(|(i, _)| *i == r)
                        .map_or(0.0, |(_, w)| *w)
                };
                // w_bad * (1, 1, 1) + w_0 * (1, 1, 1) = 0 and w_bad (1 + 1e-6) + w_0 > 0.
                assert!((w(bad) + w(0)).abs() < 1e-15);
                assert!(w(bad) * (1.0 + 1e-6) + w(0) > 0.0);
            }
            other => panic!("expected Infeasible, got {other:?}"),
        }
    }

    /// The wide-vector path ([`simd::dispatch`]) and the baseline one give the same bits:
    /// same iterates, same active set, on a problem with many active rows and drops.
    #[test]
    fn vector_width_does_not_change_the_bits() {
        let mut g = Gen(17);
        let n = 45;
        let m = DMatrix::from_fn(n, n, |_, _| g.normal());
        let h = &m * m.transpose() + DMatrix::identity(n, n);
        let qp = DenseQp::new(&h).unwrap();
        let f: Vec<f64> = (0..n).map(|_| 10.0 * g.normal()).collect();
        let rows: Vec<(Vec<f64>, f64)> = (0..60)
            .map(|i| {
                let a = (0..n)
                    .map(|k| {
                        if i % 2 == 1 && k < 15 {
                            0.0
                        } else {
                            g.normal()
                        }
                    })
                    .collect();
                (a, -g.normal().abs())
            })
            .collect();
        let run = |wide: bool| {
            let mut s = ActiveSetSolver::new(&qp, &f, GiSettings::default());
            for (a, b) in &rows[..30] {
                s.add_row(a, *b);
            }
            let warm = [0, 3, 5, 7];
            if wide {
                simd::dispatch(WarmStart(&mut s, &warm)).unwrap();
                simd::dispatch(Solve(&mut s, true)).unwrap();
            } else {
                simd::baseline(WarmStart(&mut s, &warm)).unwrap();
                simd::baseline(Solve(&mut s, true)).unwrap();
            }
            for (a, b) in &rows[30..] {
                s.add_row(a, *b);
            }
            let status = if wide {
                simd::dispatch(Solve(&mut s, true))
            } else {
                simd::baseline(Solve(&mut s, true))
            }
            .unwrap();
            let bits: Vec<u64> = s.x().iter().map(|v| v.to_bits()).collect();
            (bits, s.active_rows().to_vec(), status.iterations)
        };
        let (wide, base) = (run(true), run(false));
        assert!(
            wide.1.len() >= 5,
            "too few active rows to test: {:?}",
            wide.1
        );
        assert_eq!(wide, base);
    }

    #[test]
    fn one_variable() {
        let h = DMatrix::from_element(1, 1, 4.0);
        let qp = DenseQp::new(&h).unwrap();
        let mut s = ActiveSetSolver::new(&qp, &[0.0], GiSettings::default());
        s.add_row(&[1.0], 1.0);
        let r = s.add_row(&[2.0], 4.0);
        s.add_row(&[-1.0], -3.0);
        s.solve().unwrap();
        assert!((s.x()[0] - 2.0).abs() < 1e-15);
        // 4 x = 2 y  =>  y = 4.
        assert!((s.multiplier(r) - 4.0).abs() < 1e-14);
        assert_eq!(s.active_rows(), &[r]);
    }
}

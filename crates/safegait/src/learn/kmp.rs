//! KMP and LC-KMP (eqs. 30-34) in an orthonormal basis of the kernel span.
//!
//! The paper writes the trajectory as `eta(t) = Theta(t)^T w` (eq. 30) and solves the
//! constrained problem (32) through its dual (33). We solve the same primal (32) directly:
//! by the representer theorem the optimal `w` lies in the span of the feature vectors of
//! the reference points, so with the Gram matrix of the scalar derivative kernel
//! `K_3 = U S U^T` (one axis; the 9x9 kernel is `K_3 (x) I_3`) we write
//! `w = Phi U_r S_r^{-1/2} z`. Then `||w||^2 = z^T z` and every trajectory point is linear in
//! `z`: `eta(t) = B(t) z` with `B(t)` built from `b(t) = S_r^{-1/2} U_r^T kappa(t)`.
//! The Gram matrix is numerically low-rank (about 29 of 183 per axis for h = 14 on a
//! 25 ms grid, docs/method.md section 8.1), so keeping the eigenvalues above a relative tolerance
//! gives a small, well-conditioned QP (`3 r` variables) instead of the ill-conditioned dual
//! with `K + lambda Sigma` of condition 1e9-1e11. Constraints at *any* time are then rows
//! `g^T B(t) z >= c`, which is what lets the planner check and enforce them between the
//! reference times.
//!
//! Objective (32): `sum_n 1/2 (B_n z - mu_n)^T Sigma_n^{-1} (B_n z - mu_n) + lambda/2 z^T z`,
//! i.e. `H = lambda I + sum_n B_n^T Sigma_n^{-1} B_n`, `f = -sum_n B_n^T Sigma_n^{-1} mu_n`.

use nalgebra::DMatrix;

use crate::learn::LearnError;
use crate::learn::kernel::GaussianKernel;
use crate::model::state::{Eta, Mat9};
use crate::util::simd;

/// Hyper-parameters of KMP.
#[derive(Debug, Clone, PartialEq)]
pub struct KmpConfig {
    /// Kernel width `h` (Section VII-A: 14).
    pub h: f64,
    /// Regularisation `lambda` of eq. (32) (Section VII-A: 20).
    pub lambda: f64,
    /// Eigenvalues of the Gram matrix below this fraction of the largest are dropped from
    /// the basis (they carry no representable signal at double precision).
    pub rank_tolerance: f64,
}

impl Default for KmpConfig {
    fn default() -> Self {
        KmpConfig {
            h: 14.0,
            lambda: 20.0,
            rank_tolerance: 1e-13,
        }
    }
}

/// Basis columns formed at a time by [`KernelBasis::eta_into`] (on the stack).
pub const EVAL_CHUNK: usize = 32;

/// An orthonormal basis of the span of the kernel features at a set of centre times.
#[derive(Debug, Clone)]
pub struct KernelBasis {
    kernel: GaussianKernel,
    centers: Vec<f64>,
    /// `U_r S_r^{-1/2}`, `(3 C) x r`, rows ordered `(centre i, derivative b) -> 3 i + b`.
    m: DMatrix<f64>,
    /// `m` row-major (row `3 i + b` at `[(3 i + b) r ..]`), so that evaluation reads
    /// contiguous rows: the basis tables of a skill are most of its learning time.
    m_rows: Vec<f64>,
    eigenvalues: Vec<f64>,
    /// Of a [`KernelBasis::restricted`] basis: the time and the derivative orders that are
    /// zero there. Evaluation returns exact zeros for them: computed, they are the rounding
    /// left of a cancellation between large terms (up to ~1e-10 of the typical value),
    /// and a constraint row built from them would look like a direction to the QP.
    zero_at: Option<(f64, Vec<usize>)>,
}

impl KernelBasis {
    /// Build the basis for the given centres (distinct times).
    pub fn new(
        kernel: GaussianKernel,
        centers: &[f64],
        rank_tolerance: f64,
    ) -> Result<Self, LearnError> {
        if centers.is_empty() {
            return Err(LearnError::Unusable("no reference times".into()));
        }
        if !(kernel.h.is_finite() && kernel.h > 0.0) {
            return Err(LearnError::Unusable(format!(
                "kernel width h must be positive, got {}",
                kernel.h
            )));
        }
        if centers.iter().any(|c| !c.is_finite()) {
            return Err(LearnError::NonFinite {
                what: "reference times".into(),
            });
        }
        let c = centers.len();
        let n = 3 * c;
        let gram = DMatrix::from_fn(n, n, |i, j| {
            kernel.block(centers[i / 3], centers[j / 3])[i % 3][j % 3]
        });
        let eig = gram.symmetric_eigen();
        let mut order: Vec<usize> = (0..n).collect();
        // Descending eigenvalues, ties by index: a fixed order makes the basis reproducible.
        order.sort_by(|&a, &b| {
            eig.eigenvalues[b]
                .total_cmp(&eig.eigenvalues[a])
                .then(a.cmp(&b))
        });
        let max = eig.eigenvalues[order[0]];
        if !(max.is_finite() && max > 0.0) {
            return Err(LearnError::Unusable(
                "kernel Gram matrix has no positive eigenvalue".into(),
            ));
        }
        let kept: Vec<usize> = order
            .into_iter()
            .filter(|&k| eig.eigenvalues[k] > rank_tolerance * max)
            .collect();
        let r = kept.len();
        let mut m = DMatrix::zeros(n, r);
        for (col, &k) in kept.iter().enumerate() {
            let s = eig.eigenvalues[k];
            let v = eig.eigenvectors.column(k);
            let sign = canonical_sign(&v);
            for row in 0..n {
                m[(row, col)] = sign * v[row] / s.sqrt();
            }
        }
        let m_rows = row_major(&m);
        Ok(KernelBasis {
            kernel,
            centers: centers.to_vec(),
            m,
            m_rows,
            eigenvalues: kept.iter().map(|&k| eig.eigenvalues[k]).collect(),
            zero_at: None,
        })
    }

    /// The subspace of this basis whose functions have zero derivatives of the orders in
    /// `derivatives` (each 0, 1 or 2) at time `t`, with an orthonormal basis of its own.
    ///
    /// With `C` the `k x r` values `d^d/dt^d b_j(t)`, the new functions are `N^T b` for an
    /// orthonormal basis `N` (`r x (r - k)`) of the null space of `C`, so they stay
    /// orthonormal in the kernel's norm (`||w||^2 = z^T z` still holds) and every trajectory
    /// of the new basis satisfies the `k` conditions exactly, whatever its coefficients.
    /// `N` comes from the eigenvectors of the projector `I - C^T (C C^T)^{-1} C`.
    ///
    /// # Errors
    /// `Unusable` if the conditions are dependent or leave no function.
    pub fn restricted(&self, t: f64, derivatives: &[usize]) -> Result<Self, LearnError> {
        let r = self.rank();
        let k = derivatives.len();
        if derivatives.iter().any(|&d| d > 2) || k >= r || self.zero_at.is_some() {
            return Err(LearnError::Unusable(format!(
                "cannot restrict a rank-{r} basis by derivatives {derivatives:?}"
            )));
        }
        let bv = self.eval(t);
        let c = DMatrix::from_fn(k, r, |i, j| bv[derivatives[i] * r + j]);
        let cct = &c * c.transpose();
        let e = cct.symmetric_eigenvalues();
        let independent = e.min() > 1e-12 * e.max();
        let Some(inv) = cct.try_inverse().filter(|_| independent) else {
            return Err(LearnError::Unusable(format!(
                "the conditions at t = {t} s on derivatives {derivatives:?} are dependent"
            )));
        };
        let proj = DMatrix::identity(r, r) - c.transpose() * inv * &c;
        let proj = (&proj + proj.transpose()) * 0.5;
        let eig = proj.symmetric_eigen();
        // The eigenvalue-1 eigenvectors in index order, signs fixed (byte-stable outputs).
        let keep: Vec<usize> = (0..r).filter(|&i| eig.eigenvalues[i] > 0.5).collect();
        if keep.len() != r - k {
            return Err(LearnError::Unusable(format!(
                "restricting the basis at t = {t} s left {} functions, expected {}",
                keep.len(),
                r - k
            )));
        }
        let mut nmat = DMatrix::zeros(r, keep.len());
        for (col, &i) in keep.iter().enumerate() {
            let v = eig.eigenvectors.column(i);
            let sign = canonical_sign(&v);
            for row in 0..r {
                nmat[(row, col)] = sign * v[row];
            }
        }
        let m = &self.m * nmat;
        let m_rows = row_major(&m);
        Ok(KernelBasis {
            kernel: self.kernel,
            centers: self.centers.clone(),
            m,
            m_rows,
            eigenvalues: self.eigenvalues.clone(),
            zero_at: Some((t, derivatives.to_vec())),
        })
    }

    /// Number of basis functions per axis `r`.
    pub fn rank(&self) -> usize {
        self.m.ncols()
    }

    /// Number of coefficients of a 3-D trajectory (`3 r`).
    pub fn dim(&self) -> usize {
        3 * self.rank()
    }

    /// The kernel.
    pub fn kernel(&self) -> GaussianKernel {
        self.kernel
    }

    /// The centre times.
    pub fn centers(&self) -> &[f64] {
        &self.centers
    }

    /// Kept eigenvalues of the scalar Gram matrix, descending (of the unrestricted basis
    /// for a [`KernelBasis::restricted`] one).
    pub fn eigenvalues(&self) -> &[f64] {
        &self.eigenvalues
    }

    /// Basis values and their first two time derivatives at `t`:
    /// `out[d * r + j] = d^d/dt^d b_j(t)` for `d in {0, 1, 2}`, `out.len() == 3 r`.
    pub fn eval_into(&self, t: f64, out: &mut [f64]) {
        let r = self.rank();
        debug_assert_eq!(out.len(), 3 * r);
        out.iter_mut().for_each(|v| *v = 0.0);
        for (i, &c) in self.centers.iter().enumerate() {
            let blk = self.kernel.block(t, c);
            for b in 0..3 {
                let row = &self.m_rows[(3 * i + b) * r..(3 * i + b + 1) * r];
                for (d, blk_d) in blk.iter().enumerate() {
                    let kv = blk_d[b];
                    if kv == 0.0 {
                        continue;
                    }
                    let dst = &mut out[d * r..(d + 1) * r];
                    for (o, mv) in dst.iter_mut().zip(row) {
                        *o += kv * mv;
                    }
                }
            }
        }
        for &d in self.zero_derivatives_at(t) {
            out[d * r..(d + 1) * r].iter_mut().for_each(|v| *v = 0.0);
        }
    }

    /// The derivatives that are exactly zero at `t` for a [`KernelBasis::restricted`]
    /// basis (its conditions hold in exact arithmetic; the values are set to zero so they
    /// hold in floating point too); empty at other times and for other bases.
    #[inline]
    fn zero_derivatives_at(&self, t: f64) -> &[usize] {
        match &self.zero_at {
            Some((t0, ds)) if (t - t0).abs() <= 1e-12 * t0.abs().max(1.0) => ds,
            _ => &[],
        }
    }

    /// `eta(t)` for coefficients `z` (`3 r`, axis-major as in [`eta_from_basis`]) without
    /// allocating (the 1 kHz evaluation of a plan in a control loop): the basis values are
    /// formed [`EVAL_CHUNK`] columns at a time on the stack, each exactly as
    /// [`KernelBasis::eval_into`] forms it, and summed in the order of [`eta_from_basis`],
    /// so the result has the same bits as `eta_from_basis(&self.eval(t), z, r)` (the
    /// plan's 1 ms samples come from the same sums).
    pub fn eta_into(&self, t: f64, z: &[f64], out: &mut [f64; 9]) {
        let r = self.rank();
        debug_assert_eq!(z.len(), 3 * r);
        let zero = self.zero_derivatives_at(t);
        let mut acc = [0.0f64; 9];
        let mut j0 = 0;
        while j0 < r {
            let j1 = (j0 + EVAL_CHUNK).min(r);
            let w = j1 - j0;
            let mut vals = [[0.0f64; EVAL_CHUNK]; 3];
            for (i, &c) in self.centers.iter().enumerate() {
                let blk = self.kernel.block(t, c);
                for b in 0..3 {
                    let row = &self.m_rows[(3 * i + b) * r + j0..(3 * i + b) * r + j1];
                    for (d, blk_d) in blk.iter().enumerate() {
                        let kv = blk_d[b];
                        if kv == 0.0 {
                            continue;
                        }
                        for (o, mv) in vals[d][..w].iter_mut().zip(row) {
                            *o += kv * mv;
                        }
                    }
                }
            }
            for &d in zero {
                vals[d] = [0.0; EVAL_CHUNK];
            }
            for (l, j) in (j0..j1).enumerate() {
                let (x, y, zz) = (z[j], z[r + j], z[2 * r + j]);
                for d in 0..3 {
                    let v = vals[d][l];
                    acc[3 * d] += v * x;
                    acc[3 * d + 1] += v * y;
                    acc[3 * d + 2] += v * zz;
                }
            }
            j0 = j1;
        }
        *out = acc;
    }

    /// [`KernelBasis::eval_into`] into a new vector.
    pub fn eval(&self, t: f64) -> Vec<f64> {
        let mut out = vec![0.0; 3 * self.rank()];
        self.eval_into(t, &mut out);
        out
    }
}

/// `+1` or `-1` so that the largest-magnitude entry of `v` becomes positive: eigenvectors are
/// only defined up to sign, and fixing it keeps outputs byte-stable.
fn canonical_sign(v: &nalgebra::DVectorView<'_, f64>) -> f64 {
    if v[v.iamax()] < 0.0 { -1.0 } else { 1.0 }
}

/// `m` as one row-major vector (row `i` at `[i * ncols ..]`).
fn row_major(m: &DMatrix<f64>) -> Vec<f64> {
    // The column-major storage of the transpose.
    m.transpose().as_slice().to_vec()
}

/// Times per block of [`BasisTable::block_eta`]: the scans evaluate this many consecutive
/// times at once, one SIMD lane per time.
pub const LANES: usize = 8;

/// One block of [`BasisTable::block_eta`]: `e[c][l]` is component `c` of `eta` at the block's
/// `l`-th time.
pub type EtaBlock = [[f64; LANES]; 9];

/// Basis values at a fixed list of times, computed once per skill and reused by every plan.
///
/// Stored in blocks of [`LANES`] times with the times innermost: the scans
/// ([`BasisTable::block_eta`]) multiply the values of consecutive times by the same
/// coefficient, one SIMD lane per time. Tables made by [`BasisTable::new`] also keep the
/// values time by time ([`BasisTable::values_at`]): building a row reads one time's values,
/// which in the blocked layout lie one per cache line (243 lines at rank 27), from a table
/// too large to stay in the cache between plans; time by time they are 31 lines, and a row
/// reads only the derivatives it uses.
#[derive(Debug, Clone)]
pub struct BasisTable {
    times: Vec<f64>,
    rank: usize,
    /// `blocked[((b * 3 + d) * r + j) * LANES + l]`: derivative `d` of basis function `j` at
    /// time `b * LANES + l` (zero past the last time).
    blocked: Vec<f64>,
    /// `by_time[k * 3 r + d * r + j]` (layout of [`KernelBasis::eval_into`] per time); empty
    /// for the tables of [`BasisTable::every`], which only the scans read.
    by_time: Vec<f64>,
}

/// Where value `dj = d * r + j` (derivative `d` of basis function `j`) of the `k`-th time
/// sits in [`BasisTable`]'s blocked layout.
#[inline(always)]
fn blocked_index(r: usize, k: usize, dj: usize) -> usize {
    ((k / LANES) * 3 * r + dj) * LANES + k % LANES
}

impl BasisTable {
    /// Tabulate `basis` at `times`.
    ///
    /// Part of learning a skill (1,401 times for the dense grid); it runs with the CPU's
    /// widest vector instructions ([`simd::dispatch`]), with the same bits on every path.
    pub fn new(basis: &KernelBasis, times: &[f64]) -> Self {
        simd::dispatch(Tabulate { basis, times })
    }
}

/// The arguments of [`BasisTable::new`], for [`simd::dispatch`].
struct Tabulate<'a> {
    basis: &'a KernelBasis,
    times: &'a [f64],
}

impl simd::Kernel for Tabulate<'_> {
    type Output = BasisTable;
    #[inline(always)]
    fn run(self) -> BasisTable {
        let Tabulate { basis, times } = self;
        let r = basis.rank();
        let nb = times.len().div_ceil(LANES);
        let mut blocked = vec![0.0; nb * 3 * r * LANES];
        let mut acc: Vec<[f64; LANES]> = vec![[0.0; LANES]; 3 * r];
        let mut kv: Vec<[f64; LANES]> = vec![[0.0; LANES]; 9 * basis.centers.len()];
        for (b, out) in blocked.chunks_exact_mut(3 * r * LANES).enumerate() {
            // The block's times, one per lane (the last block repeats the last time).
            let t: [f64; LANES] =
                std::array::from_fn(|l| times[(b * LANES + l).min(times.len() - 1)]);
            // Kernel values `kv[(3 i + bb) * 3 + d][l]` of centre `i`, row `bb`, derivative
            // `d` at the lanes' times.
            for (i, &c) in basis.centers.iter().enumerate() {
                let blk: [[[f64; 3]; 3]; LANES] =
                    std::array::from_fn(|l| basis.kernel.block(t[l], c));
                for bb in 0..3 {
                    for d in 0..3 {
                        kv[(3 * i + bb) * 3 + d] = std::array::from_fn(|l| blk[l][d][bb]);
                    }
                }
            }
            // `acc[dj][l]` is entry `dj` of `eval_into(t[l])`: one sum per entry and lane,
            // in registers, over the centres' rows in order, so the same terms in the same
            // order and the same bits (a zero kernel value adds a zero to a sum that started
            // at +0 or is nonzero, which is why `eval_into` may skip it). Four entries at a
            // time, so that four chains of additions overlap.
            for d in 0..3 {
                let mut j = 0;
                while j < r {
                    let w = 4.min(r - j);
                    let mut a = [[0.0f64; LANES]; 4];
                    let terms = basis
                        .m_rows
                        .chunks_exact(r)
                        .zip(kv.iter().skip(d).step_by(3));
                    if w == 4 {
                        for (rows, k) in terms {
                            let mv = &rows[j..j + 4];
                            for (aq, &m) in a.iter_mut().zip(mv) {
                                for l in 0..LANES {
                                    aq[l] += k[l] * m;
                                }
                            }
                        }
                    } else {
                        for (rows, k) in terms {
                            for (aq, &m) in a.iter_mut().zip(&rows[j..j + w]) {
                                for l in 0..LANES {
                                    aq[l] += k[l] * m;
                                }
                            }
                        }
                    }
                    acc[d * r + j..d * r + j + w].copy_from_slice(&a[..w]);
                    j += w;
                }
            }
            for (l, &tl) in t.iter().enumerate() {
                for &d in basis.zero_derivatives_at(tl) {
                    for lanes in &mut acc[d * r..(d + 1) * r] {
                        lanes[l] = 0.0;
                    }
                }
            }
            for (o, a) in out.chunks_exact_mut(LANES).zip(&acc) {
                o.copy_from_slice(a);
            }
        }
        let mut by_time = Vec::with_capacity(times.len() * 3 * r);
        for k in 0..times.len() {
            by_time.extend((0..3 * r).map(|dj| blocked[blocked_index(r, k, dj)]));
        }
        // Lanes past the last time hold zeros, as the table always had there.
        for k in times.len()..nb * LANES {
            for dj in 0..3 * r {
                blocked[blocked_index(r, k, dj)] = 0.0;
            }
        }
        BasisTable {
            times: times.to_vec(),
            rank: r,
            blocked,
            by_time,
        }
    }
}

impl BasisTable {
    /// The table at every `stride`-th time and the last (the times a coarse scan visits,
    /// see `planner::next_time`), copied from this one.
    pub fn every(&self, stride: usize) -> Self {
        let n = self.times.len();
        let stride = stride.max(1);
        let picks: Vec<usize> = if n == 0 {
            Vec::new()
        } else {
            (0..n.div_ceil(stride))
                .map(|c| c * stride)
                .chain((!(n - 1).is_multiple_of(stride)).then_some(n - 1))
                .collect()
        };
        let r = self.rank;
        let mut blocked = vec![0.0; picks.len().div_ceil(LANES) * 3 * r * LANES];
        for (c, &k) in picks.iter().enumerate() {
            for dj in 0..3 * r {
                blocked[blocked_index(r, c, dj)] = self.blocked[blocked_index(r, k, dj)];
            }
        }
        BasisTable {
            times: picks.iter().map(|&k| self.times[k]).collect(),
            rank: r,
            blocked,
            by_time: Vec::new(),
        }
    }

    /// Basis values at the `k`-th time into `out` (layout of [`KernelBasis::eval_into`],
    /// length `3 r`).
    pub fn values_into(&self, k: usize, out: &mut [f64]) {
        let r = self.rank;
        if let Some(v) = self.values_at(k) {
            let m = out.len().min(3 * r);
            out[..m].copy_from_slice(&v[..m]);
            return;
        }
        for (dj, o) in out.iter_mut().enumerate().take(3 * r) {
            *o = self.blocked[blocked_index(r, k, dj)];
        }
    }

    /// Basis values at the `k`-th time (layout of [`KernelBasis::eval_into`], length `3 r`),
    /// without copying; `None` for the tables of [`BasisTable::every`].
    #[inline]
    pub fn values_at(&self, k: usize) -> Option<&[f64]> {
        let w = 3 * self.rank;
        self.by_time.get(k * w..(k + 1) * w)
    }

    /// [`BasisTable::values_into`] into a new vector.
    pub fn values(&self, k: usize) -> Vec<f64> {
        let mut out = vec![0.0; 3 * self.rank];
        self.values_into(k, &mut out);
        out
    }

    /// Number of blocks of [`LANES`] times (the last one may be partly past the end).
    pub fn blocks(&self) -> usize {
        self.times.len().div_ceil(LANES)
    }

    /// `eta = B(t) z` at the [`LANES`] times of block `b`, for `z = [z_x, z_y, z_z]`.
    ///
    /// The same sums in the same order as [`eta_from_basis`] (so the same bits), but with one
    /// time per lane: eight times cost about as much as one did.
    #[inline(always)]
    pub fn block_eta(&self, b: usize, z: &[f64], out: &mut EtaBlock) {
        let r = self.rank;
        let blk = &self.blocked[b * 3 * r * LANES..(b + 1) * 3 * r * LANES];
        let (zx, rest) = z.split_at(r);
        let (zy, zz) = rest.split_at(r);
        for d in 0..3 {
            let mut ex = [0.0f64; LANES];
            let mut ey = [0.0f64; LANES];
            let mut ez = [0.0f64; LANES];
            let cols = &blk[d * r * LANES..(d + 1) * r * LANES];
            for (j, col) in cols.chunks_exact(LANES).enumerate() {
                let (x, y, w) = (zx[j], zy[j], zz[j]);
                for l in 0..LANES {
                    ex[l] += col[l] * x;
                    ey[l] += col[l] * y;
                    ez[l] += col[l] * w;
                }
            }
            out[3 * d] = ex;
            out[3 * d + 1] = ey;
            out[3 * d + 2] = ez;
        }
    }

    /// The tabulated times.
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// Number of times.
    pub fn len(&self) -> usize {
        self.times.len()
    }

    /// True if empty.
    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }

    /// Basis functions per axis.
    pub fn rank(&self) -> usize {
        self.rank
    }

    /// Number of stored values.
    pub fn values_len(&self) -> usize {
        self.blocked.len() + self.by_time.len()
    }
}

/// `eta = B(t) z` from basis values `bv` (layout of [`KernelBasis::eval_into`]) and
/// coefficients `z = [z_x, z_y, z_z]` (each of length `r`).
///
/// This is the planner's innermost loop (one call per grid time per scan): the nine sums are
/// accumulated together so they are independent chains the CPU can overlap, instead of nine
/// sequential reductions.
#[inline]
pub fn eta_from_basis(bv: &[f64], z: &[f64], r: usize) -> Eta {
    let (b0, rest) = bv.split_at(r);
    let (b1, b2) = rest.split_at(r);
    let b2 = &b2[..r];
    let (zx, rest) = z.split_at(r);
    let (zy, zz) = rest.split_at(r);
    let zz = &zz[..r];
    let mut acc = [0.0f64; 9];
    for j in 0..r {
        let (x, y, w) = (zx[j], zy[j], zz[j]);
        let (p, v, a) = (b0[j], b1[j], b2[j]);
        acc[0] += p * x;
        acc[1] += p * y;
        acc[2] += p * w;
        acc[3] += v * x;
        acc[4] += v * y;
        acc[5] += v * w;
        acc[6] += a * x;
        acc[7] += a * y;
        acc[8] += a * w;
    }
    Eta::from(acc)
}

/// Coefficients `z = [z_x, z_y, z_z]` interleaved per basis function, `[x_j, y_j, z_j, 0]`,
/// for [`eta_from_interleaved`].
pub fn interleave(z: &[f64], r: usize, out: &mut Vec<[f64; 4]>) {
    out.clear();
    out.extend((0..r).map(|j| [z[j], z[r + j], z[2 * r + j], 0.0]));
}

/// [`eta_from_basis`] with interleaved coefficients ([`interleave`]): the same sums in the
/// same order (so the same bits), but each basis value multiplies one 4-wide vector, which
/// the compiler keeps in SIMD registers; about twice as fast in the planner's scans.
#[inline]
pub fn eta_from_interleaved(bv: &[f64], zi: &[[f64; 4]], r: usize) -> Eta {
    let (b0, rest) = bv.split_at(r);
    let (b1, b2) = rest.split_at(r);
    let b2 = &b2[..r];
    let zi = &zi[..r];
    let mut p = [0.0f64; 4];
    let mut v = [0.0f64; 4];
    let mut a = [0.0f64; 4];
    for j in 0..r {
        let z = zi[j];
        let (bp, bv, ba) = (b0[j], b1[j], b2[j]);
        for l in 0..4 {
            p[l] += bp * z[l];
            v[l] += bv * z[l];
            a[l] += ba * z[l];
        }
    }
    Eta::from([p[0], p[1], p[2], v[0], v[1], v[2], a[0], a[1], a[2]])
}

/// The coefficient-space row `a = B(t)^T g` of a constraint `g^T eta(t) >= c`.
pub fn row_from_basis(g: &[f64; 9], bv: &[f64], r: usize, out: &mut [f64]) {
    out.iter_mut().for_each(|v| *v = 0.0);
    for d in 0..3 {
        let b = &bv[d * r..(d + 1) * r];
        for axis in 0..3 {
            let gv = g[3 * d + axis];
            if gv == 0.0 {
                continue;
            }
            let dst = &mut out[axis * r..(axis + 1) * r];
            for (o, x) in dst.iter_mut().zip(b) {
                *o += gv * x;
            }
        }
    }
}

/// Add the quadratic part `B^T W B` of one reference point to `h` (`3r x 3r`).
pub fn accumulate_hessian(h: &mut DMatrix<f64>, bv: &[f64], r: usize, w: &Mat9) {
    let n = h.nrows();
    let hs = h.as_mut_slice();
    let mut sd = vec![0.0; r];
    for ga in 0..3 {
        for gb in 0..3 {
            // W restricted to (derivative d of axis ga, derivative e of axis gb).
            for d in 0..3 {
                let bd = &bv[d * r..(d + 1) * r];
                for e in 0..3 {
                    let wv = w[(3 * d + ga, 3 * e + gb)];
                    if wv == 0.0 {
                        continue;
                    }
                    for (s, &b) in sd.iter_mut().zip(bd) {
                        *s = wv * b;
                    }
                    // Entry (ga r + j, gb r + k) gains (wv b_d[j]) b_e[k]: down the columns
                    // of the column-major `h`, one term per entry as before (a zero term
                    // leaves an entry's bits as they were, so none needs skipping).
                    let be = &bv[e * r..(e + 1) * r];
                    for (k, &bek) in be.iter().enumerate() {
                        let c0 = (gb * r + k) * n + ga * r;
                        for (hv, &s) in hs[c0..c0 + r].iter_mut().zip(&sd) {
                            *hv += s * bek;
                        }
                    }
                }
            }
        }
    }
}

/// Add the linear part `-B^T W mu` of one reference point to `f`.
pub fn accumulate_linear(f: &mut [f64], bv: &[f64], r: usize, w: &Mat9, mu: &Eta) {
    let wmu = w * mu;
    let mut g = [0.0; 9];
    for (k, v) in g.iter_mut().enumerate() {
        *v = -wmu[k];
    }
    // `f += row_from_basis(g)`, entry by entry with the same sums (no row buffer: a replan
    // forms its linear term on the hot path).
    for axis in 0..3 {
        for j in 0..r.min(f.len().saturating_sub(axis * r)) {
            let mut v = 0.0;
            for d in 0..3 {
                let gv = g[3 * d + axis];
                if gv != 0.0 {
                    v += gv * bv[d * r + j];
                }
            }
            f[axis * r + j] += v;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DVector, SMatrix};

    fn grid(n: usize, dt: f64) -> Vec<f64> {
        (0..n).map(|i| i as f64 * dt).collect()
    }

    #[test]
    fn basis_reproduces_the_gram_matrix() {
        // <phi^(a)(t_i), phi^(b)(t_j)> = sum_k b^(a)_k(t_i) b^(b)_k(t_j) on the kernel span.
        let k = GaussianKernel::new(14.0);
        let c = grid(57, 0.025);
        let basis = KernelBasis::new(k, &c, 1e-13).unwrap();
        let r = basis.rank();
        assert!(r > 15 && r < 60, "rank {r}");
        let mut worst: f64 = 0.0;
        for &(ti, tj) in &[(0.0, 0.0), (0.3, 0.325), (1.4, 0.7), (0.5, 1.0)] {
            let bi = basis.eval(ti);
            let bj = basis.eval(tj);
            let blk = k.block(ti, tj);
            for a in 0..3 {
                for b in 0..3 {
                    let ip: f64 = (0..r).map(|q| bi[a * r + q] * bj[b * r + q]).sum();
                    worst = worst.max((ip - blk[a][b]).abs() / (1.0 + blk[a][b].abs()));
                }
            }
        }
        assert!(worst < 1e-6, "worst relative Gram error {worst}");
    }

    /// The table is tabulated eight times at a time with the widest vector instructions;
    /// its values are those of `eval` (one time at a time, baseline instructions) bit for
    /// bit, in both layouts, also for a basis at rest at a time of the table.
    #[test]
    fn table_values_are_the_bits_of_eval() {
        let full = KernelBasis::new(GaussianKernel::new(14.0), &grid(61, 0.0233), 1e-13).unwrap();
        let times = grid(203, 0.007);
        let rest = full.restricted(times[150], &[1, 2]).unwrap();
        let table_rank_full = full.rank();
        for basis in [full, rest] {
            let table = BasisTable::new(&basis, &times);
            // A copy of every time keeps no values by time, so it reads the blocked layout.
            let blocks_only = table.every(1);
            assert!(blocks_only.values_at(0).is_none());
            for (k, &t) in times.iter().enumerate() {
                let r = basis.rank();
                let want: Vec<u64> = basis.eval(t).iter().map(|v| v.to_bits()).collect();
                let by_time: Vec<u64> = table.values(k).iter().map(|v| v.to_bits()).collect();
                let from_blocks: Vec<u64> =
                    blocks_only.values(k).iter().map(|v| v.to_bits()).collect();
                assert_eq!(by_time, want, "t = {t}");
                assert_eq!(from_blocks, want, "t = {t}");
                if k == 150 && basis.rank() < table_rank_full {
                    assert!(want[r..].iter().all(|&v| v == 0), "not at rest at t = {t}");
                }
            }
        }
    }

    #[test]
    fn basis_derivatives_match_finite_differences() {
        let basis = KernelBasis::new(GaussianKernel::new(14.0), &grid(29, 0.05), 1e-13).unwrap();
        let r = basis.rank();
        let e = 1e-5;
        for &t in &[0.1, 0.77, 1.3] {
            let b = basis.eval(t);
            let bp = basis.eval(t + e);
            let bm = basis.eval(t - e);
            // Central differences err by e^2/6 times the third derivative: compare against the
            // scale of each derivative order.
            let scale = |d: usize| {
                b[d * r..(d + 1) * r]
                    .iter()
                    .fold(1.0f64, |m, v| m.max(v.abs()))
            };
            for j in 0..r {
                let d1 = (bp[j] - bm[j]) / (2.0 * e);
                let d2 = (bp[r + j] - bm[r + j]) / (2.0 * e);
                assert!(
                    (d1 - b[r + j]).abs() < 1e-6 * scale(1),
                    "d1 j={j}: {d1} vs {}",
                    b[r + j]
                );
                assert!(
                    (d2 - b[2 * r + j]).abs() < 1e-6 * scale(2),
                    "d2 j={j}: {d2} vs {}",
                    b[2 * r + j]
                );
            }
        }
    }

    /// Unconstrained KMP through the basis equals the paper's closed form (33) with alpha = 0,
    /// `eta(t*) = k*(K + lambda Sigma)^{-1} mu`, computed with the full 9N x 9N matrices.
    #[test]
    fn unconstrained_kmp_matches_closed_form_33() {
        let kern = GaussianKernel::new(14.0);
        let times = grid(12, 0.1);
        let lambda = 2.0;
        let n = times.len();
        let mut mus = Vec::new();
        let mut covs = Vec::new();
        for (i, &t) in times.iter().enumerate() {
            let mut mu = Eta::zeros();
            for k in 0..9 {
                mu[k] = (t * (k as f64 + 1.0)).sin() * 0.1 + 0.01 * i as f64;
            }
            mus.push(mu);
            let a = SMatrix::<f64, 9, 9>::from_fn(|p, q| ((p * 7 + q * 3 + i) % 11) as f64 * 0.01);
            covs.push(a * a.transpose() * 0.1 + Mat9::identity() * 0.05);
        }
        // Closed form.
        let big_k = DMatrix::from_fn(9 * n, 9 * n, |p, q| {
            kern.block9(times[p / 9], times[q / 9])[(p % 9, q % 9)]
        });
        let mut sig = DMatrix::zeros(9 * n, 9 * n);
        let mut mu = DVector::zeros(9 * n);
        for i in 0..n {
            sig.view_mut((9 * i, 9 * i), (9, 9)).copy_from(&covs[i]);
            mu.rows_mut(9 * i, 9).copy_from(&mus[i]);
        }
        let alpha = (big_k + sig * lambda).lu().solve(&mu).unwrap();
        // Basis form.
        let basis = KernelBasis::new(kern, &times, 1e-14).unwrap();
        let r = basis.rank();
        let mut h = DMatrix::identity(3 * r, 3 * r) * lambda;
        let mut f = vec![0.0; 3 * r];
        for i in 0..n {
            let bv = basis.eval(times[i]);
            let w = covs[i].try_inverse().unwrap();
            accumulate_hessian(&mut h, &bv, r, &w);
            accumulate_linear(&mut f, &bv, r, &w, &mus[i]);
        }
        let z = h.cholesky().unwrap().solve(&(-DVector::from_vec(f)));
        for &ts in &[0.05, 0.33, 0.9] {
            let kstar =
                DMatrix::from_fn(9, 9 * n, |p, q| kern.block9(ts, times[q / 9])[(p, q % 9)]);
            let closed = kstar * &alpha;
            let ours = eta_from_basis(&basis.eval(ts), z.as_slice(), r);
            for k in 0..9 {
                assert!(
                    (closed[k] - ours[k]).abs() < 1e-6 * (1.0 + closed[k].abs()),
                    "t={ts} k={k}: {} vs {}",
                    closed[k],
                    ours[k]
                );
            }
        }
    }

    #[test]
    fn constraint_row_matches_eta() {
        let basis = KernelBasis::new(GaussianKernel::new(14.0), &grid(20, 0.07), 1e-13).unwrap();
        let r = basis.rank();
        let z: Vec<f64> = (0..3 * r)
            .map(|i| ((i * 37) % 13) as f64 * 0.1 - 0.6)
            .collect();
        let bv = basis.eval(0.42);
        let eta = eta_from_basis(&bv, &z, r);
        let g = [0.3, -1.0, 0.2, 0.5, 0.0, 2.0, -0.1, 0.7, 1.5];
        let mut a = vec![0.0; 3 * r];
        row_from_basis(&g, &bv, r, &mut a);
        let lhs: f64 = a.iter().zip(&z).map(|(x, y)| x * y).sum();
        let rhs: f64 = (0..9).map(|k| g[k] * eta[k]).sum();
        assert!((lhs - rhs).abs() < 1e-10);
    }
}

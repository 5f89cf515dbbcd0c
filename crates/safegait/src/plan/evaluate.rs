//! The evaluation at 1 kHz: the converged scan's samples to the world frame, with the
//! implied CoP (eq. 7, omega of eq. 8) against the support polygon of each phase and the
//! true DCM (eq. 9) against the next foothold over the second step (Tables III/IV).

use nalgebra::{Vector2, Vector3};

use crate::constraints::Constraints;
use crate::constraints::compiled::TimeTable;
use crate::learn::kmp::{EtaBlock, LANES};
use crate::model::{Eta, vhip};
use crate::util::simd;

use super::frame::Frame;

/// What the report measures on the samples (distances do not depend on the frame).
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Measured {
    /// Largest distance of the implied CoP outside the support polygon (m).
    pub(super) cop_out: f64,
    /// Largest and summed |DCM - d^{i+1}| per axis over the second step, and the count.
    pub(super) dcm_max: [f64; 2],
    pub(super) dcm_sum: [f64; 2],
    pub(super) dcm_n: usize,
}

/// The samples in the world frame, filled by [`evaluate`] (the plan's buffers, reused).
#[derive(Debug, Default)]
pub(super) struct WorldSamples {
    pub(super) eta: Vec<Eta>,
    pub(super) dcm: Vec<[f64; 2]>,
    pub(super) cop: Vec<[f64; 2]>,
}

/// The evaluation's arguments, for [`simd::dispatch`].
pub(super) struct Evaluate<'a> {
    /// The kept samples of the converged scan (canonical frame) and their number.
    pub(super) blocks: &'a [EtaBlock],
    pub(super) count: usize,
    pub(super) times: &'a [f64],
    pub(super) phases: &'a TimeTable,
    pub(super) frame: &'a Frame,
    /// The canonical rows (support polygons, heights, the next foothold).
    pub(super) cons: &'a Constraints,
    /// Samples before this time (s) are converted but not measured: the past of a plan
    /// through a state inside the window ([`PlanRequest::state_at`](crate::model::PlanRequest)).
    pub(super) from_s: f64,
    pub(super) out: &'a mut WorldSamples,
}

impl simd::Kernel for Evaluate<'_> {
    type Output = Measured;
    #[inline(always)]
    fn run(self) -> Measured {
        evaluate_inline(self)
    }
}

/// The evaluation at 1 kHz ([`Evaluate`]), with the CPU's widest vectors.
pub(super) fn evaluate(args: Evaluate) -> Measured {
    simd::dispatch(args)
}

/// The samples come as the dense scan's blocks, one lane per time, so the square roots and
/// divisions of a block are vector operations; the polygon is checked per run of lanes of
/// one phase, and the exact distance is computed only for a CoP outside some edge. CoP and
/// DCM are measured in the canonical frame (a rigid map, so the distances are the world's)
/// and then mapped to the world with the state.
#[inline(always)]
fn evaluate_inline(args: Evaluate) -> Measured {
    let Evaluate {
        blocks,
        count,
        times,
        phases,
        frame,
        cons,
        from_s,
        out,
    } = args;
    let n = count
        .min(blocks.len() * LANES)
        .min(times.len())
        .min(phases.len());
    out.eta.clear();
    out.dcm.clear();
    out.cop.clear();
    out.eta.reserve(n);
    out.dcm.reserve(n);
    out.cop.reserve(n);
    let mut m = Measured::default();
    let next: Vector3<f64> = cons.next.center;
    let step_time = cons.phases.step_time;
    let nan_inf = |v: f64| if v.is_nan() { f64::INFINITY } else { v };
    for (b, blk) in blocks.iter().enumerate().take(n.div_ceil(LANES)) {
        let k0 = b * LANES;
        let mlanes = LANES.min(n - k0);
        let e = blk;
        let mut h = [0.0f64; LANES];
        for (l, hl) in h.iter_mut().enumerate().take(mlanes) {
            *hl = cons.support_height(times[k0 + l]);
        }
        // `1 / omega^2` (eq. 8) and `1 / omega`: one division and one root per time, one
        // lane per time. A state that is not viable gives a NaN CoP and DCM.
        let mut inv_w = [0.0f64; LANES];
        let mut cop = [[0.0f64; LANES]; 2];
        let mut xi = [[0.0f64; LANES]; 2];
        for l in 0..LANES {
            let q = vhip::inv_omega_sq(e[2][l], e[8][l], h[l], cons.gravity);
            inv_w[l] = q.sqrt();
            cop[0][l] = e[0][l] - e[6][l] * q;
            cop[1][l] = e[1][l] - e[7][l] * q;
            xi[0][l] = e[0][l] + e[3][l] * inv_w[l];
            xi[1][l] = e[1][l] + e[4][l] * inv_w[l];
        }
        // The first lane measured (all of them but for a plan's past).
        let first = (0..mlanes)
            .find(|&l| !super::scan::before(times[k0 + l], from_s))
            .unwrap_or(mlanes);
        measure_cop(cons, phases, k0, first..mlanes, &cop, &mut m, nan_inf);
        for l in first..mlanes {
            if times[k0 + l] >= step_time - 1e-9 {
                for a in 0..2 {
                    let err = nan_inf((xi[a][l] - next[a]).abs());
                    m.dcm_max[a] = m.dcm_max[a].max(err);
                    m.dcm_sum[a] += err;
                }
                m.dcm_n += 1;
            }
        }
        let mut ew = *e;
        frame.block_to_world(&mut ew);
        out.eta
            .extend((0..mlanes).map(|l| Eta::from_fn(|c, _| ew[c][l])));
        out.dcm
            .extend((0..mlanes).map(|l| frame.xy_to_world([xi[0][l], xi[1][l]])));
        out.cop
            .extend((0..mlanes).map(|l| frame.xy_to_world([cop[0][l], cop[1][l]])));
    }
    m
}

/// The polygon's largest signed distance past an edge (`Polygon::max_violation`) for the
/// lanes of a block, phase by phase, and the exact distance only for a CoP outside.
#[inline(always)]
fn measure_cop(
    cons: &Constraints,
    phases: &TimeTable,
    k0: usize,
    lanes: std::ops::Range<usize>,
    cop: &[[f64; LANES]; 2],
    out: &mut Measured,
    nan_inf: impl Fn(f64) -> f64,
) {
    let (mut l0, m) = (lanes.start, lanes.end);
    while l0 < m {
        let phase = phases.phase(k0 + l0);
        let mut l1 = l0 + 1;
        while l1 < m && phases.phase(k0 + l1) == phase {
            l1 += 1;
        }
        let poly = &cons.polygons[phase.index()];
        let mut worst = [f64::NEG_INFINITY; LANES];
        for (nrm, off) in poly.normals.iter().zip(&poly.offsets) {
            for l in 0..LANES {
                let v = nrm.x * cop[0][l] + nrm.y * cop[1][l] - off;
                worst[l] = if v > worst[l] { v } else { worst[l] };
            }
        }
        for l in l0..l1 {
            let c = Vector2::new(cop[0][l], cop[1][l]);
            let d = if c.x.is_nan() || c.y.is_nan() {
                f64::INFINITY
            } else if worst[l] > 0.0 {
                nan_inf(poly.distance_outside(c))
            } else {
                0.0
            };
            out.cop_out = out.cop_out.max(d);
        }
        l0 = l1;
    }
}

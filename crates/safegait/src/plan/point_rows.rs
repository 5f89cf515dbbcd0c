//! Rows at single times, which the scans of the phases do not hold (docs/method.md
//! section 13, recursive feasibility):
//!
//! - **the next plan's start** at `t = T`: the DCM rows the plan that continues this one has
//!   at its `t = 0` ([`Constraints::for_each_next_start_row`]), inequalities added lazily
//!   like every other row, tightened by the DCM margin and verified with the others;
//! - **the exact start** at `t = 0`: equalities `c(0) = c`, `dc(0) = dc` on the requested
//!   state's position and velocity, added when the plan that treats the state as a desired
//!   point misses it ([`PlannerSettings::exact_start_m`](super::PlannerSettings));
//! - **the state inside the window** at its time `t`: the same equalities at `t`
//!   ([`PlanRequest::state_at`](crate::model::PlanRequest)), evaluated with the basis at
//!   `t`.
//!
//! Both are evaluated with the skill's basis at the desired times (`0` and `T`), so they
//! need no table of their own.

use crate::constraints::{
    Axis, Bound, Constraints, Family, Label, NEXT_START_KEY, Row, START_KEY, Variant,
};
use crate::learn::kmp::{eta_from_basis, row_from_basis};
use crate::model::Eta;
use crate::qp::{ActiveSetSolver, DenseQp};

use super::scan::Scratch;

/// Number of next-start rows (2 axes x 2 omega extremes x 2 sides).
pub(super) const NEXT_START_ROWS: usize = 8;

/// What the point rows of one plan are evaluated with.
pub(super) struct PointRows<'a> {
    /// The plan's rows (canonical frame), with [`Constraints::next_start`].
    pub(super) cons: &'a Constraints,
    /// Basis values at `t = 0` and at `t = T` (layout of `KernelBasis::eval_into`).
    pub(super) at_0: &'a [f64],
    pub(super) at_t: &'a [f64],
    /// Time index of `T` in the table of the plan's rows (for the warm start's neighbours
    /// and the local refinement around active rows).
    pub(super) k_t: usize,
    /// Rank of the basis per axis.
    pub(super) rank: usize,
    /// Margin of the DCM rows (m).
    pub(super) margin: f64,
}

impl PointRows<'_> {
    /// Add row `row` (its values at the basis `bv`) to the QP: an inequality tightened by the
    /// margin, or an equality; returns its index.
    fn add(
        &self,
        solver: &mut ActiveSetSolver<std::sync::Arc<DenseQp>>,
        s: &mut Scratch,
        row: &Row,
        bv: &[f64],
        k: usize,
        equality: bool,
    ) -> usize {
        let a = &mut s.a[..3 * self.rank];
        row_from_basis(&row.g, bv, self.rank, a);
        s.labels.push(row.label);
        s.keys.push((row.key, k));
        if equality {
            solver.add_equality(a, row.c)
        } else {
            solver.add_row(a, row.c + self.margin)
        }
    }

    /// Add the next plan's start rows that `solver`'s point violates (tightened by the margin,
    /// beyond `tol`) and that are not in the QP yet; returns whether any was added.
    pub(super) fn add_violated_next_start(
        &self,
        solver: &mut ActiveSetSolver<std::sync::Arc<DenseQp>>,
        s: &mut Scratch,
        tol: f64,
    ) -> bool {
        if self.cons.next_start.is_none() {
            return false;
        }
        let eta = eta_from_basis(self.at_t, solver.x(), self.rank);
        let mut added = false;
        self.cons.for_each_next_start_row(|row| {
            let bit = 1u8 << (row.key - NEXT_START_KEY);
            if s.next_start_in_qp & bit == 0 && row.slack(&eta) - self.margin < -tol {
                self.add(solver, s, &row, self.at_t, self.k_t, false);
                s.next_start_in_qp |= bit;
                added = true;
            }
        });
        added
    }

    /// Add next-start row `i` (a warm-started row of the previous plan); returns its index,
    /// `None` if this plan has no such row or it is in the QP already.
    pub(super) fn add_next_start(
        &self,
        solver: &mut ActiveSetSolver<std::sync::Arc<DenseQp>>,
        s: &mut Scratch,
        i: usize,
    ) -> Option<usize> {
        let mut out = None;
        self.cons.for_each_next_start_row(|row| {
            let bit = 1u8 << (row.key - NEXT_START_KEY);
            if usize::from(row.key - NEXT_START_KEY) == i && s.next_start_in_qp & bit == 0 {
                out = Some(self.add(solver, s, &row, self.at_t, self.k_t, false));
                s.next_start_in_qp |= bit;
            }
        });
        out
    }

    /// The largest violation of the (untightened) next-start rows at coefficients `z`, with
    /// the row's label.
    pub(super) fn next_start_violation(&self, z: &[f64]) -> Option<(f64, Label)> {
        self.cons.next_start?;
        let eta = eta_from_basis(self.at_t, z, self.rank);
        let mut worst: Option<(f64, Label)> = None;
        self.cons.for_each_next_start_row(|row| {
            let v = row.violation(&eta);
            if worst.is_none_or(|(w, _)| v > w) {
                worst = Some((v, row.label));
            }
        });
        worst
    }

    /// How far the plan at coefficients `z` starts from `state`: the largest position and
    /// velocity differences at `t = 0` (m, m/s).
    pub(super) fn start_miss(&self, z: &[f64], state: &Eta) -> (f64, f64) {
        let e0 = eta_from_basis(self.at_0, z, self.rank);
        let d = |r: std::ops::Range<usize>| r.map(|i| (e0[i] - state[i]).abs()).fold(0.0, f64::max);
        (d(0..3), d(3..6))
    }

    /// Add the exact start: the equalities `c(0) = c` and `dc(0) = dc` of `state`.
    pub(super) fn add_start(
        &self,
        solver: &mut ActiveSetSolver<std::sync::Arc<DenseQp>>,
        s: &mut Scratch,
        state: &Eta,
    ) {
        self.add_state_at(solver, s, state, (0.0, self.at_0, 0));
    }

    /// The six equalities `c(t) = c` and `dc(t) = dc` of `state` at local time `t`, with the
    /// basis values `bv` there (layout of `KernelBasis::eval_into`) and `k` the time index
    /// nearest `t` in the plan's table: the exact start (`t = 0`) or the state inside the
    /// window ([`PlanRequest::state_at`](crate::model::PlanRequest)).
    pub(super) fn add_state_at(
        &self,
        solver: &mut ActiveSetSolver<std::sync::Arc<DenseQp>>,
        s: &mut Scratch,
        state: &Eta,
        (t, bv, k): (f64, &[f64], usize),
    ) {
        let phase = self.cons.phases.phase_at(t);
        for i in 0..6 {
            let mut g = [0.0; 9];
            g[i] = 1.0;
            let row = Row {
                label: Label {
                    family: Family::Start,
                    phase,
                    axis: [Axis::X, Axis::Y, Axis::Z][i % 3],
                    bound: Bound::Lower,
                    variant: if i < 3 {
                        Variant::Position
                    } else {
                        Variant::Velocity
                    },
                    t,
                },
                key: START_KEY + i as u16,
                g,
                c: state[i],
            };
            self.add(solver, s, &row, bv, k, true);
        }
    }
}

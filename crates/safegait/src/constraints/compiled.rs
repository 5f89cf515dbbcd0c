//! Rows compiled for fast evaluation on a fixed time grid (the planner's hot path).
//!
//! Within a phase every row is constant except the DCM bounds of the first step, whose
//! one-step offsets change with the time left to touchdown (lever L1). Those offsets depend
//! on the robot and the time only, so a [`TimeTable`] holds them per grid time (built once per
//! skill); [`CompiledRows`] holds, per phase, the rows of one plan as sparse templates taken
//! from [`Constraints::rows_at`] — the reference implementation — so the two cannot drift
//! apart (tested for equality on every grid time).

use super::{Bound, Constraints, Family, Phase, Row, dcm};
use crate::model::robot::Interval;
use crate::model::state::Eta;

/// Phases and first-step one-step offsets at a fixed list of times.
#[derive(Debug, Clone)]
pub struct TimeTable {
    times: Vec<f64>,
    phases: Vec<Phase>,
    s_first: Vec<[Interval; 2]>,
}

impl TimeTable {
    /// Tabulate for `times` with the phases, robot bounds and options of `cons` (its
    /// footholds do not matter).
    pub fn new(times: &[f64], cons: &Constraints) -> Self {
        TimeTable {
            times: times.to_vec(),
            phases: times.iter().map(|&t| cons.phases.phase_at(t)).collect(),
            s_first: times
                .iter()
                .map(|&t| dcm::first_step_offsets(cons, t))
                .collect(),
        }
    }

    /// The times.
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

    /// Phase at time index k.
    pub fn phase(&self, k: usize) -> Phase {
        self.phases[k]
    }
}

/// How a template's right-hand side is found at a time.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Rhs {
    /// `c` of the template.
    Const,
    /// `region.min` of the DCM region along the axis.
    DcmLower(usize),
    /// `-region.max`.
    DcmUpper(usize),
}

/// One row of a phase in sparse form.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Template {
    /// The row at the phase's representative time (label time and DCM bound to be replaced).
    pub row: Row,
    idx: [u8; 4],
    coef: [f64; 4],
    nnz: u8,
    rhs: Rhs,
    /// Index of the row's family (dcm, cop, vertical, omega, friction = 0..5).
    pub family: usize,
}

impl Template {
    /// The non-zero terms `(coefficient, component of eta)` in the order `value` sums them.
    #[inline(always)]
    pub fn terms(&self) -> impl Iterator<Item = (f64, usize)> + '_ {
        (0..self.nnz as usize).map(|j| (self.coef[j], self.idx[j] as usize))
    }

    /// The terms as fixed arrays `(coef, idx, nnz)` (entries past `nnz` unused).
    #[inline(always)]
    pub fn term_arrays(&self) -> (&[f64; 4], &[u8; 4], usize) {
        (&self.coef, &self.idx, self.nnz as usize)
    }

    /// For a DCM row, the axis of its bound and whether it is the upper one (right-hand side
    /// `-region.max`; the lower one's is `region.min`); `None` for a constant bound `c`.
    #[inline(always)]
    pub fn dcm_bound(&self) -> Option<(usize, bool)> {
        match self.rhs {
            Rhs::Const => None,
            Rhs::DcmLower(a) => Some((a, false)),
            Rhs::DcmUpper(a) => Some((a, true)),
        }
    }

    /// `g^T eta`.
    #[inline]
    pub fn value(&self, eta: &Eta) -> f64 {
        let mut v = 0.0;
        for j in 0..self.nnz as usize {
            v += self.coef[j] * eta[self.idx[j] as usize];
        }
        v
    }
}

/// The rows of one plan, per phase, ready to be evaluated at the times of a [`TimeTable`].
#[derive(Debug, Clone)]
pub struct CompiledRows<'c> {
    cons: &'c Constraints,
    phases: [Vec<Template>; 4],
    /// The rows of one phase while compiling (kept as a buffer).
    rows: Vec<Row>,
    /// Per phase, whether some row has a DCM bound.
    dcm: [bool; 4],
    /// Per phase, the DCM bounds in closed form (see [`CompiledRows::dcm_bounds_at`]).
    bounds: [DcmBounds; 4],
}

/// The DCM region of one phase as `[min(p_lo_a, c_lo_a + s_a.min), max(p_hi_a, c_hi_a +
/// s_a.max)]` per axis `a`, with `s` the first step's offsets at the time when `uses_s`
/// (1st DS and SS), and without them otherwise: [`dcm::region_with`] with the footholds'
/// ranges worked out once per plan instead of at every scanned time.
#[derive(Debug, Clone, Copy, PartialEq)]
struct DcmBounds {
    p_lo: [f64; 2],
    c_lo: [f64; 2],
    p_hi: [f64; 2],
    c_hi: [f64; 2],
    uses_s: bool,
}

impl DcmBounds {
    fn of(cons: &Constraints, phase: Phase) -> Self {
        let mut b = DcmBounds {
            p_lo: [f64::INFINITY; 2],
            c_lo: [0.0; 2],
            p_hi: [f64::NEG_INFINITY; 2],
            c_hi: [0.0; 2],
            uses_s: matches!(phase, Phase::Ds1 | Phase::Ss1),
        };
        for a in 0..2 {
            let [prev, cur, _] = dcm::foot_ranges(cons, phase, a);
            match phase {
                Phase::Ds1 => {
                    b.p_lo[a] = prev.min;
                    b.p_hi[a] = prev.max;
                    b.c_lo[a] = cur.min;
                    b.c_hi[a] = cur.max;
                }
                Phase::Ss1 => {
                    b.c_lo[a] = cur.min;
                    b.c_hi[a] = cur.max;
                }
                Phase::Ds2 | Phase::Ss2 => {
                    let r = dcm::region_with(cons, phase, a, Interval::new(0.0, 0.0));
                    b.c_lo[a] = r.min;
                    b.c_hi[a] = r.max;
                }
            }
        }
        b
    }
}

/// The buffers of a [`CompiledRows`], kept between plans so that compiling the rows of the
/// next plan allocates nothing ([`CompiledRows::new_in`], [`CompiledRows::into_buffers`]).
#[derive(Debug, Clone, Default)]
pub struct CompiledBuffers {
    phases: [Vec<Template>; 4],
    rows: Vec<Row>,
}

impl<'c> CompiledRows<'c> {
    /// Compile the rows of `cons`.
    pub fn new(cons: &'c Constraints) -> Self {
        Self::new_in(cons, CompiledBuffers::default())
    }

    /// Compile the rows of `cons` into the buffers of an earlier compilation.
    pub fn new_in(cons: &'c Constraints, buffers: CompiledBuffers) -> Self {
        let CompiledBuffers {
            mut phases,
            mut rows,
        } = buffers;
        for (phase, templates) in Phase::ALL.into_iter().zip(&mut phases) {
            let span = cons.phases.span(phase);
            let t_rep = 0.5 * (span.min + span.max);
            rows.clear();
            cons.rows_at(t_rep, &mut rows);
            templates.clear();
            templates.extend(rows.iter().map(|&row| {
                let mut idx = [0u8; 4];
                let mut coef = [0.0; 4];
                let mut nnz = 0usize;
                for (k, &g) in row.g.iter().enumerate() {
                    if g != 0.0 && nnz < 4 {
                        idx[nnz] = k as u8;
                        coef[nnz] = g;
                        nnz += 1;
                    }
                }
                debug_assert_eq!(
                    row.g.iter().filter(|g| **g != 0.0).count(),
                    nnz,
                    "a row with more than 4 terms"
                );
                let rhs = match (row.label.family, row.label.axis, row.label.bound) {
                    (Family::Dcm, super::Axis::X, Bound::Lower) => Rhs::DcmLower(0),
                    (Family::Dcm, super::Axis::Y, Bound::Lower) => Rhs::DcmLower(1),
                    (Family::Dcm, super::Axis::X, Bound::Upper) => Rhs::DcmUpper(0),
                    (Family::Dcm, super::Axis::Y, Bound::Upper) => Rhs::DcmUpper(1),
                    _ => Rhs::Const,
                };
                // `rows_at` gives rows of the five families of Section IV only.
                let family = row.label.family.index().min(4);
                Template {
                    row,
                    idx,
                    coef,
                    nnz: nnz as u8,
                    rhs,
                    family,
                }
            }));
        }
        let dcm = std::array::from_fn(|p| phases[p].iter().any(|t| t.rhs != Rhs::Const));
        let bounds = Phase::ALL.map(|phase| DcmBounds::of(cons, phase));
        CompiledRows {
            cons,
            phases,
            rows,
            dcm,
            bounds,
        }
    }

    /// The buffers, for the next [`CompiledRows::new_in`].
    pub fn into_buffers(self) -> CompiledBuffers {
        CompiledBuffers {
            phases: self.phases,
            rows: self.rows,
        }
    }

    /// Whether `phase` has rows with a DCM bound (which changes with the time).
    #[inline]
    pub fn has_dcm_rows(&self, phase: Phase) -> bool {
        self.dcm[phase.index()]
    }

    /// The templates of a phase.
    pub fn templates(&self, phase: Phase) -> &[Template] {
        &self.phases[phase.index()]
    }

    /// The DCM regions (x, y) at time index k of `table`.
    #[inline]
    pub fn dcm_regions(&self, table: &TimeTable, k: usize) -> [Interval; 2] {
        let phase = table.phases[k];
        let s = table.s_first[k];
        [
            dcm::region_with(self.cons, phase, 0, s[0]),
            dcm::region_with(self.cons, phase, 1, s[1]),
        ]
    }

    /// The right-hand sides of the DCM rows at time index `k` of `table` (phase `phase`):
    /// `[region_x.min, region_y.min, -region_x.max, -region_y.max]`, the same values as
    /// [`CompiledRows::dcm_regions`] (the planner's scans call this at every time).
    #[inline(always)]
    pub fn dcm_bounds_at(&self, table: &TimeTable, phase: Phase, k: usize) -> [f64; 4] {
        let b = &self.bounds[phase.index()];
        if b.uses_s {
            let s = &table.s_first[k];
            [
                b.p_lo[0].min(b.c_lo[0] + s[0].min),
                b.p_lo[1].min(b.c_lo[1] + s[1].min),
                -b.p_hi[0].max(b.c_hi[0] + s[0].max),
                -b.p_hi[1].max(b.c_hi[1] + s[1].max),
            ]
        } else {
            [b.c_lo[0], b.c_lo[1], -b.c_hi[0], -b.c_hi[1]]
        }
    }

    /// Right-hand side of a template given the DCM regions at its time.
    #[inline]
    pub fn rhs(&self, tpl: &Template, regions: &[Interval; 2]) -> f64 {
        match tpl.rhs {
            Rhs::Const => tpl.row.c,
            Rhs::DcmLower(a) => regions[a].min,
            Rhs::DcmUpper(a) => -regions[a].max,
        }
    }

    /// The full row of a template at time index k.
    pub fn row_at(&self, tpl: &Template, table: &TimeTable, k: usize) -> Row {
        let regions = self.dcm_regions(table, k);
        let mut row = tpl.row;
        row.c = self.rhs(tpl, &regions);
        row.label.t = table.times[k];
        row
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::constraints::ConstraintSpec;
    use crate::model::footholds::Task;
    use crate::model::robot::Robot;

    #[test]
    fn compiled_rows_equal_the_reference_rows_at_every_time() {
        let r = Robot::walker2();
        for spec in [ConstraintSpec::paper(), ConstraintSpec::safegait()] {
            for task in [Task::Task1, Task::Task2] {
                let mut f = task.footholds(&r);
                f.next.y += 0.03;
                let cons = Constraints::new(&r, &f, spec.clone());
                let times: Vec<f64> = (0..=1400).map(|k| k as f64 * 1e-3).collect();
                let table = TimeTable::new(&times, &cons);
                let compiled = CompiledRows::new(&cons);
                for (k, &t) in times.iter().enumerate() {
                    // The scans' closed-form DCM bounds are the regions, bit for bit.
                    let reg = compiled.dcm_regions(&table, k);
                    let fast = compiled.dcm_bounds_at(&table, table.phase(k), k);
                    let slow = [reg[0].min, reg[1].min, -reg[0].max, -reg[1].max];
                    assert_eq!(fast.map(f64::to_bits), slow.map(f64::to_bits), "t={t}");
                    let reference = cons.rows(t);
                    let tpls = compiled.templates(table.phase(k));
                    assert_eq!(reference.len(), tpls.len(), "t={t}");
                    for (a, tpl) in reference.iter().zip(tpls) {
                        let b = compiled.row_at(tpl, &table, k);
                        assert_eq!(a.key, b.key);
                        assert_eq!(a.label, b.label, "t={t}");
                        assert_eq!(a.g, b.g);
                        assert!(
                            (a.c - b.c).abs() <= 1e-15 * (1.0 + a.c.abs()),
                            "{}: {} vs {}",
                            a.label,
                            a.c,
                            b.c
                        );
                    }
                }
            }
        }
    }
}

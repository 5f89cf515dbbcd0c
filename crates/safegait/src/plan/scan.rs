//! The scans of the lazy row generation (lever L4 made exact, docs/method.md section 8.3): every row of the plan evaluated at the constraint times in blocks of [`LANES`]
//! times, one SIMD lane per time, collecting the worst time of every run of violated times
//! and measuring the worst violation on the true rows.

use crate::constraints::compiled::{CompiledRows, Template, TimeTable};
use crate::constraints::{Family, Label, Phase};
use crate::learn::kmp::{BasisTable, EtaBlock, LANES, eta_from_interleaved, interleave};
use crate::util::simd;

use super::settings::PlannerSettings;

/// Margins per family (see [`PlannerSettings::margin_length_m`]), indexed by [`Family::index`].
pub(super) type Margins = [f64; 5];

pub(super) fn margins(settings: &PlannerSettings, dense: bool) -> Margins {
    if !dense {
        return [0.0; 5];
    }
    let (m, a) = (settings.margin_length_m, settings.margin_accel_mps2);
    Family::ALL.map(|f| if f.unit() == "m" { m } else { a })
}

/// Run slots per phase (more than the rows of any phase: at most 8 DCM, 12 CoP hull rows,
/// 4 height, 4 omega and 4 friction rows).
const RUN_SLOTS: usize = 64;

/// Running maximum of one row along consecutive scanned times.
#[derive(Debug, Clone, Copy)]
pub(super) struct Run {
    pub(super) best: f64,
    pub(super) tpl: usize,
    pub(super) k: usize,
    pub(super) last_k: usize,
    pub(super) first_k: usize,
}

/// What a scan measured on the *true* rows.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Stats {
    pub(super) max: f64,
    /// (phase, template index, time index) of the worst violation.
    pub(super) worst: Option<(Phase, usize, usize)>,
    pub(super) by_family: [f64; 5],
}

/// Buffers reused between plans.
#[derive(Debug, Default)]
pub(super) struct Scratch {
    pub(super) runs: Vec<Option<Run>>,
    /// Violated rows to add: (phase, template index, time index).
    pub(super) new_rows: Vec<(Phase, usize, usize)>,
    /// Canonical-frame samples of the last full scan, as the scan's blocks of [`LANES`]
    /// times (one lane per time; lanes past `sample_count` in the last block are unused).
    pub(super) sample_blocks: Vec<EtaBlock>,
    /// Number of samples in `sample_blocks`.
    pub(super) sample_count: usize,
    pub(super) a: Vec<f64>,
    pub(super) f: Vec<f64>,
    pub(super) evaluations: usize,
    /// The coefficients of the scan, interleaved (see `kmp::interleave`).
    pub(super) zi: Vec<[f64; 4]>,
    /// Basis values at one time.
    pub(super) bv: Vec<f64>,
    /// Labels of the rows in the QP, by row index.
    pub(super) labels: Vec<Label>,
    /// Keys of the rows in the QP (row key, time index), by row index.
    pub(super) keys: Vec<(u16, usize)>,
    /// Blocks of the local refinement.
    pub(super) local_blocks: Vec<usize>,
    /// Active rows near `t = 0` of the last plan.
    pub(super) binding: Vec<Label>,
    /// The QP rows of the warm start.
    pub(super) warm_rows: Vec<usize>,
    /// The next plan's start rows in the QP (bit `i`: row `i`).
    pub(super) next_start_in_qp: u8,
}

impl Scratch {
    /// Kept sample `k` (see `sample_blocks`).
    #[cfg(test)]
    pub(super) fn sample(&self, k: usize) -> crate::model::Eta {
        let e = &self.sample_blocks[k / LANES];
        crate::model::Eta::from_fn(|c, _| e[c][k % LANES])
    }
}

/// How a scan should look at the rows.
pub(super) struct ScanMode<'m> {
    /// Every `stride`-th time (the last time is always included).
    pub(super) stride: usize,
    /// Collect rows violated by more than `tol` after tightening by the margins.
    pub(super) collect: Option<(&'m Margins, f64)>,
    /// Keep the canonical samples (only meaningful with stride 1).
    pub(super) keep_samples: bool,
    /// Runs are cut into segments of this many time indices, each contributing its worst row.
    pub(super) segment: usize,
    /// See [`PlannerSettings::screen`].
    pub(super) screen: bool,
    /// The table at every `stride`-th time and the last ([`BasisTable::every`]), if there
    /// is one for this stride.
    pub(super) coarse: Option<&'m BasisTable>,
    /// Only these blocks of [`LANES`] times (ascending; stride 1 only): the local refinement
    /// around the active rows (see [`PlannerSettings::local_refinement`]).
    pub(super) blocks: Option<&'m [usize]>,
    /// Rows at times before this one (s) are not looked at: a plan through a state inside
    /// the window keeps its rows from that state's time on ([`PlanRequest::state_at`]
    /// (crate::model::PlanRequest)). 0 for every other plan.
    pub(super) from_s: f64,
}

/// Whether time `t` (s) lies before `from_s`, the time the rows of a plan through a state
/// inside the window begin at ([`ScanMode::from_s`]). A grid time equal to `from_s` up to
/// rounding is not before it: its rows are kept.
#[inline]
pub(super) fn before(t: f64, from_s: f64) -> bool {
    t < from_s - 1e-9
}

/// The scanned time after `k`: every `stride`-th, and always the last.
#[inline]
pub(super) fn next_time(k: usize, stride: usize, n: usize) -> usize {
    if k + 1 == n {
        n
    } else {
        (k + stride).min(n - 1)
    }
}

/// Time indices `k -+ d * step` for `d = 1..=spread` within the phase of `k` (the neighbours
/// a row is added at around a violation or a warm-started peak).
pub(super) fn neighbours(
    times: &TimeTable,
    k: usize,
    spread: usize,
    step: usize,
) -> impl Iterator<Item = usize> + '_ {
    let phase = times.phase(k);
    (1..=spread)
        .flat_map(move |d| [k.checked_sub(d * step), Some(k + d * step)])
        .flatten()
        .filter(move |&kk| kk < times.len() && times.phase(kk) == phase)
}

pub(super) fn emit(run: Run, phase_of: &TimeTable, out: &mut Vec<(Phase, usize, usize)>) {
    out.push((phase_of.phase(run.k), run.tpl, run.k));
}

/// What one scan carries from time to time: the statistics, the open runs (one bit per
/// row and phase) and the thresholds.
pub(super) struct ScanState<'m> {
    stats: Stats,
    open: [u64; 4],
    thresh: [f64; 5],
    share: f64,
    stride: usize,
    segment: usize,
    collect: Option<(&'m Margins, f64)>,
}

impl ScanState<'_> {
    /// Whether row `i` of phase `pi` needs [`ScanState::look`] at a time with this slack.
    #[inline]
    fn needs_look(&self, pi: usize, i: usize, family: usize, slack: f64) -> bool {
        // NaN slack is looked at too (it is reported as an infinite violation).
        let clear = slack >= self.thresh[family];
        !clear || self.open[pi] & (1u64 << i.min(63)) != 0
    }

    /// Book row `i` of `phase` at time index `k`: statistics on the true row and, in collect
    /// mode, its run of tightened violations. Rows are looked at in time order per row.
    #[allow(clippy::too_many_arguments)]
    fn look(
        &mut self,
        phase: Phase,
        i: usize,
        family: usize,
        k: usize,
        slack: f64,
        runs: &mut [Option<Run>],
        times: &TimeTable,
        out: &mut Vec<(Phase, usize, usize)>,
    ) {
        let pi = phase.index();
        let bit = 1u64 << i.min(63);
        let v = if slack.is_nan() {
            f64::INFINITY
        } else {
            (-slack).max(0.0)
        };
        // Ties go to the earliest time, then the first row: the worst row does not depend
        // on the order in which rows and times are looked at.
        let earlier =
            |w: Option<(Phase, usize, usize)>| w.is_some_and(|(_, wi, wk)| (k, i) < (wk, wi));
        if v > self.stats.max || (v > 0.0 && v == self.stats.max && earlier(self.stats.worst)) {
            self.stats.max = v;
            self.stats.worst = Some((phase, i, k));
        }
        if v > self.stats.by_family[family] {
            self.stats.by_family[family] = v;
        }
        let Some((margins, tol)) = self.collect else {
            return;
        };
        let tight = if slack.is_nan() {
            f64::INFINITY
        } else {
            self.share * margins[family] - slack
        };
        let key = pi * RUN_SLOTS + i.min(RUN_SLOTS - 1);
        if tight > tol {
            match &mut runs[key] {
                Some(run)
                    if run.last_k + self.stride >= k
                        && k / self.segment == run.first_k / self.segment =>
                {
                    run.last_k = k;
                    if tight > run.best {
                        *run = Run {
                            best: tight,
                            tpl: i,
                            k,
                            last_k: k,
                            first_k: run.first_k,
                        };
                    }
                }
                slot => {
                    if let Some(old) = slot.take() {
                        emit(old, times, out);
                    }
                    *slot = Some(Run {
                        best: tight,
                        tpl: i,
                        k,
                        last_k: k,
                        first_k: k,
                    });
                    self.open[pi] |= bit;
                }
            }
        } else if let Some(run) = runs[key].take() {
            self.open[pi] &= !bit;
            emit(run, times, out);
        }
    }
}

/// Evaluate every row at the times of `times`; see [`ScanMode`].
///
/// The hot loop of a plan. Times go in blocks of [`LANES`] with one SIMD lane per time: the
/// block's `eta` is one pass over the basis table ([`BasisTable::block_eta`]), and each row
/// of the phase is one short vector expression and one comparison per block. Rows whose
/// slack is below the collection threshold somewhere in the block (or whose run is open)
/// are then looked at time by time ([`ScanState::look`]); most rows are far from their
/// bounds and never are. Per row the times are looked at in order, so the runs, the rows
/// added and the statistics are those of a time-by-time scan.
///
/// Runs with the CPU's widest vectors ([`simd::dispatch`]); the result does not depend on it.
pub(super) fn scan(
    table: &BasisTable,
    times: &TimeTable,
    rows: &CompiledRows,
    z: &[f64],
    mode: ScanMode,
    s: &mut Scratch,
) -> Stats {
    simd::dispatch(Scan {
        table,
        times,
        rows,
        z,
        mode,
        s,
    })
}

/// The arguments of [`scan`], for [`simd::dispatch`].
pub(super) struct Scan<'a, 'm> {
    table: &'a BasisTable,
    times: &'a TimeTable,
    rows: &'a CompiledRows<'a>,
    z: &'a [f64],
    mode: ScanMode<'m>,
    s: &'a mut Scratch,
}

impl simd::Kernel for Scan<'_, '_> {
    type Output = Stats;
    #[inline(always)]
    fn run(self) -> Stats {
        scan_inline(self)
    }
}

/// [`scan`] without choosing the instructions: compiled into the caller.
#[inline(always)]
pub(super) fn scan_inline(args: Scan) -> Stats {
    let Scan {
        table,
        times,
        rows,
        z,
        mode,
        s,
    } = args;
    let r = table.rank();
    let n = times.len();
    s.new_rows.clear();
    if mode.keep_samples {
        s.sample_blocks.clear();
        s.sample_count = 0;
    }
    s.runs.clear();
    s.runs.resize(4 * RUN_SLOTS, None);
    // Slack below which a row needs a closer look: 0 for the true rows, and in collect mode
    // half the margin (plus the tolerance) for the tightened ones.
    // Hysteresis (coarse scans only): rows enter tightened by the full margin, but only once
    // their slack falls below half of it, so the re-solve's tiny "shoulders" next to an
    // active arc (slack between margin/2 and margin) do not each cost a round. The dense
    // scans accept only the full margin, so a converged plan is the optimum of the problem
    // with every row (`straightforward` checks that).
    let share = if mode.stride > 1 { 0.5 } else { 1.0 };
    let mut thresh = [0.0f64; 5];
    if let Some((margins, tol)) = mode.collect {
        for f in 0..5 {
            thresh[f] = (share * margins[f] - tol).max(0.0);
        }
    }
    let mut st = ScanState {
        stats: Stats::default(),
        open: [0; 4],
        thresh,
        share,
        stride: mode.stride,
        segment: mode.segment,
        collect: mode.collect,
    };
    let stride = mode.stride.max(1);
    let mut e: EtaBlock = [[0.0; LANES]; 9];
    let mut ks = [0usize; LANES];
    if stride > 1 {
        interleave(z, r, &mut s.zi);
        s.bv.resize(3 * r, 0.0);
    }
    let mut k = 0;
    let mut listed = mode.blocks.map(|b| b.iter());
    if let Some(first) = listed.as_mut().and_then(|b| b.next()) {
        k = first * LANES;
    } else if listed.is_some() {
        k = n;
    }
    while k < n {
        // The block: LANES consecutive table times (dense), or the next LANES scanned times
        // (strided), each evaluated alone.
        let m;
        if stride == 1 && k % LANES == 0 {
            table.block_eta(k / LANES, z, &mut e);
            m = LANES.min(n - k);
            for (l, kl) in ks.iter_mut().enumerate().take(m) {
                *kl = k + l;
            }
            k = match listed.as_mut() {
                Some(b) => b.next().map_or(n, |&b| (b * LANES).max(k + m)),
                None => k + m,
            };
        } else if let Some(c) = mode.coarse.filter(|_| k % (LANES * stride) == 0) {
            // The same times from the skill's coarse table, in blocks.
            let b = k / (LANES * stride);
            c.block_eta(b, z, &mut e);
            m = LANES.min(c.len() - b * LANES);
            for (l, kl) in ks.iter_mut().enumerate().take(m) {
                *kl = ((b * LANES + l) * stride).min(n - 1);
            }
            k = next_time(ks[m - 1], stride, n);
        } else {
            // Strided scans without a coarse table: dense ones stay in step with the blocks.
            let mut l = 0;
            while l < LANES && k < n {
                table.values_into(k, &mut s.bv);
                let eta = eta_from_interleaved(&s.bv, &s.zi, r);
                for (c, ec) in e.iter_mut().enumerate() {
                    ec[l] = eta[c];
                }
                ks[l] = k;
                l += 1;
                k = next_time(k, stride, n);
            }
            m = l;
        }
        s.evaluations += m;
        if mode.keep_samples {
            // Kept as the block itself: a copy of the registers, instead of a transposition.
            // Full scans visit the times in order, so lane `l` of block `b` is sample
            // `b * LANES + l`, as `Scratch::sample` reads it.
            debug_assert!(stride == 1 && ks[0] == s.sample_count);
            s.sample_blocks.push(e);
            s.sample_count += m;
        }
        // Lanes of one phase at a time (a block holds at most one phase change per
        // boundary it straddles), from the first time at or after `from_s`.
        let mut l0 = 0;
        while l0 < m && before(times.times()[ks[l0]], mode.from_s) {
            l0 += 1;
        }
        while l0 < m {
            let phase = times.phase(ks[l0]);
            let mut l1 = l0 + 1;
            while l1 < m && times.phase(ks[l1]) == phase {
                l1 += 1;
            }
            scan_block(rows, times, phase, &ks, l0..l1, &e, mode.screen, &mut st, s);
            l0 = l1;
        }
    }
    if mode.collect.is_some() {
        for run in s.runs.iter().flatten() {
            s.new_rows.push((times.phase(run.k), run.tpl, run.k));
        }
        // Fixed order (time, then template) so identical inputs add identical rows.
        s.new_rows.sort_by(|a, b| a.2.cmp(&b.2).then(a.1.cmp(&b.1)));
    }
    st.stats
}

/// The rows of `phase` at lanes `lanes` of a block (see [`scan`]).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(super) fn scan_block(
    rows: &CompiledRows,
    times: &TimeTable,
    phase: Phase,
    ks: &[usize; LANES],
    lanes: std::ops::Range<usize>,
    e: &EtaBlock,
    screen: bool,
    st: &mut ScanState,
    s: &mut Scratch,
) {
    let pi = phase.index();
    let tpls = rows.templates(phase);
    // DCM bounds per time ([lo_x, lo_y, -hi_x, -hi_y]); the other rows' bounds are constants.
    let mut bounds = [[0.0f64; LANES]; 4];
    if rows.has_dcm_rows(phase) {
        for l in lanes.clone() {
            let b = rows.dcm_bounds_at(times, phase, ks[l]);
            for (c, v) in bounds.iter_mut().zip(b) {
                c[l] = v;
            }
        }
    }
    let inside: [bool; LANES] = std::array::from_fn(|l| lanes.contains(&l));
    for (i, tpl) in tpls.iter().enumerate() {
        let slack = block_slack(tpl, e, &bounds);
        let th = st.thresh[tpl.family];
        // Whether some lane of the block's phase has its slack below the threshold (or
        // NaN): a fixed-length OR, which compiles to one vector compare and mask test.
        let mut any_low = false;
        for l in 0..LANES {
            let ok = slack[l] >= th;
            any_low |= inside[l] & !ok;
        }
        if screen && !any_low && st.open[pi] & (1u64 << i.min(63)) == 0 {
            continue;
        }
        look_lanes(tpl, i, phase, ks, lanes.clone(), e, &bounds, st, s, times);
    }
}

/// `slack = g^T eta - c` of a template at the lanes of a block, summed like
/// `Template::value` and `CompiledRows::rhs` (the arms spell out each number of terms, so
/// the block stays in registers).
#[inline(always)]
pub(super) fn block_slack(
    tpl: &Template,
    e: &EtaBlock,
    bounds: &[[f64; LANES]; 4],
) -> [f64; LANES] {
    let (coef, idx, nnz) = tpl.term_arrays();
    let col = |j: usize| &e[usize::from(idx[j]).min(8)];
    let mut slack = [0.0f64; LANES];
    match nnz {
        1 => {
            let c0 = col(0);
            for l in 0..LANES {
                slack[l] = 0.0 + coef[0] * c0[l];
            }
        }
        2 => {
            let (c0, c1) = (col(0), col(1));
            for l in 0..LANES {
                slack[l] = 0.0 + coef[0] * c0[l] + coef[1] * c1[l];
            }
        }
        _ => {
            for j in 0..nnz.min(4) {
                let cj = col(j);
                for l in 0..LANES {
                    slack[l] += coef[j] * cj[l];
                }
            }
        }
    }
    let rhs = match tpl.dcm_bound() {
        None => [tpl.row.c; LANES],
        Some((a, false)) => bounds[a],
        Some((a, true)) => bounds[2 + a],
    };
    for l in 0..LANES {
        slack[l] -= rhs[l];
    }
    slack
}

/// The lanes of a block at which row `i` needs [`ScanState::look`]: the rare path of
/// [`scan_block`], out of line so the screening loop keeps its values in registers. The
/// slack is computed again, with the same operations, so it has the same bits.
#[allow(clippy::too_many_arguments)]
#[inline(never)]
pub(super) fn look_lanes(
    tpl: &Template,
    i: usize,
    phase: Phase,
    ks: &[usize; LANES],
    lanes: std::ops::Range<usize>,
    e: &EtaBlock,
    bounds: &[[f64; LANES]; 4],
    st: &mut ScanState,
    s: &mut Scratch,
    times: &TimeTable,
) {
    let pi = phase.index();
    let slack = block_slack(tpl, e, bounds);
    for l in lanes {
        if st.needs_look(pi, i, tpl.family, slack[l]) {
            st.look(
                phase,
                i,
                tpl.family,
                ks[l],
                slack[l],
                &mut s.runs,
                times,
                &mut s.new_rows,
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::constraints::Constraints;
    use crate::learn::kmp::eta_from_basis;
    use crate::learn::skill::{COARSE_STRIDE, Skill};
    use crate::model::footholds::Task;
    use crate::plan::{Plan, PlanRequest};
    use crate::util::rng::Rng;

    /// The default skill, the rows of `task` and the skill's plan of it.
    fn task_problem(task: Task) -> (std::sync::Arc<Skill>, Constraints, Plan) {
        let skill = crate::learn::skill::test_skill();
        let robot = &skill.robot;
        let footholds = task.footholds(robot);
        let cons = Constraints::new(robot, &footholds, skill.formulation.constraints.clone());
        let plan = skill.plan(&PlanRequest::new(footholds)).expect("plan");
        (skill, cons, plan)
    }

    fn mode(stride: usize, collect: Option<(&Margins, f64)>, keep: bool) -> ScanMode<'_> {
        ScanMode {
            stride,
            collect,
            keep_samples: keep,
            segment: usize::MAX,
            screen: true,
            blocks: None,
            coarse: None,
            from_s: 0.0,
        }
    }

    /// The block scan against the definitions, time by time: on coefficients that violate
    /// many rows, the worst violation, its row and time, and the worst per family are
    /// those of `Constraints::rows` evaluated at `eta_from_basis` on every 1 ms time; the
    /// samples are `eta_from_basis` bit for bit; and the wide-vector path gives the same
    /// bits as the baseline one.
    #[test]
    fn the_block_scan_matches_the_rows_time_by_time() {
        let (skill, cons, plan) = task_problem(Task::Task2);
        let compiled = CompiledRows::new(&cons);
        let r = skill.basis.rank();
        let mut rng = Rng::new(11);
        let times = skill.dense.times();
        for trial in 0..6 {
            let z: Vec<f64> = plan
                .coefficients()
                .iter()
                .map(|v| v + 0.02 * trial as f64 * rng.uniform_in(-1.0, 1.0))
                .collect();
            let mut s = Scratch::default();
            let stats = scan(
                &skill.dense,
                &skill.dense_times,
                &compiled,
                &z,
                mode(1, None, true),
                &mut s,
            );
            // Reference, time by time.
            let (mut max, mut worst, mut fam) = (0.0f64, None, [0.0f64; 5]);
            for (k, &t) in times.iter().enumerate() {
                let eta = eta_from_basis(&skill.dense.values(k), &z, r);
                assert_eq!(eta.as_slice(), s.sample(k).as_slice(), "sample at t = {t}");
                for (i, row) in cons.rows(t).iter().enumerate() {
                    let v = (-row.slack(&eta)).max(0.0);
                    if v > max {
                        max = v;
                        worst = Some((i, k));
                    }
                    let f = row.label.family.index();
                    fam[f] = fam[f].max(v);
                }
            }
            let rel = |a: f64, b: f64| (a - b).abs() <= 1e-12 * (1.0 + a.abs());
            assert!(rel(stats.max, max), "trial {trial}: {} vs {max}", stats.max);
            for f in 0..5 {
                assert!(rel(stats.by_family[f], fam[f]), "trial {trial} family {f}");
            }
            if trial > 0 {
                assert!(max > 1e-3, "trial {trial} violates too little to test");
                assert_eq!(stats.worst.map(|(_, i, k)| (i, k)), worst, "trial {trial}");
            }
            // The baseline instructions give the same bits.
            let mut s2 = Scratch::default();
            let base = simd::baseline(Scan {
                table: &skill.dense,
                times: &skill.dense_times,
                rows: &compiled,
                z: &z,
                mode: mode(1, None, true),
                s: &mut s2,
            });
            assert_eq!(base.max.to_bits(), stats.max.to_bits());
            assert_eq!(base.worst, stats.worst);
            assert_eq!(s.sample_count, times.len());
            assert_eq!(s2.sample_count, times.len());
            for k in 0..times.len() {
                assert_eq!(s.sample(k), s2.sample(k));
            }
        }
    }

    /// Coarse scans from the skill's coarse table visit the same times and collect the
    /// same rows as coarse scans that evaluate each time alone; local scans of every block
    /// and scans without the block check equal a full scan.
    #[test]
    fn coarse_and_local_scans_match_their_plain_versions() {
        let (skill, cons, plan) = task_problem(Task::Task1);
        let compiled = CompiledRows::new(&cons);
        let margin = margins(&PlannerSettings::default(), true);
        let mut rng = Rng::new(3);
        let z: Vec<f64> = plan
            .coefficients()
            .iter()
            .map(|v| v + 0.05 * rng.uniform_in(-1.0, 1.0))
            .collect();
        let run = |m: ScanMode| {
            let mut s = Scratch::default();
            let st = scan(&skill.dense, &skill.dense_times, &compiled, &z, m, &mut s);
            (st.max.to_bits(), st.worst, s.evaluations, s.new_rows)
        };
        let collect = Some((&margin, 1e-9));
        let plain = run(mode(COARSE_STRIDE, collect, false));
        let tabled = run(ScanMode {
            coarse: Some(&skill.coarse),
            ..mode(COARSE_STRIDE, collect, false)
        });
        assert!(!plain.3.is_empty(), "the perturbed plan violates rows");
        assert_eq!(plain, tabled);
        let all: Vec<usize> = (0..skill.dense.blocks()).collect();
        let full = run(mode(1, collect, false));
        let local = run(ScanMode {
            blocks: Some(&all),
            ..mode(1, collect, false)
        });
        assert_eq!(full, local);
        // Looking at every row at every time gives the same rows as the block check.
        let unscreened = run(ScanMode {
            screen: false,
            ..mode(1, collect, false)
        });
        assert_eq!(full, unscreened);
    }
}

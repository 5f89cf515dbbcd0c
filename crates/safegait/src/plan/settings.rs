//! The planner's settings: tolerances and limits a user may change, and the search
//! strategy of the lazy row generation (tuning knobs that change the cost of a plan, not
//! the plan).

use crate::learn::skill::COARSE_STRIDE;
use crate::qp::GiSettings;

/// Tolerances and limits of the planner.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannerSettings {
    /// A row counts as violated (and is added to the QP) above this (row units).
    pub constraint_tol: f64,
    /// A plan is verified when no row on the dense 1 ms grid is violated by more than this.
    pub verify_tol: f64,
    /// Rounds of lazy row generation before giving up.
    pub max_rounds: usize,
    /// Largest position error (m) at t = 0 accepted when a current state is given.
    pub initial_state_tol_m: f64,
    /// A plan from a current state first treats the state as a desired point, near-hard
    /// like the others (Section VI-C, lever L3), which other desired points and the rows can
    /// pull it away from. When that plan misses the state's position by more than this (m)
    /// or its velocity by more than [`PlannerSettings::exact_start_mps`], the start is made
    /// exact: equalities on the position and velocity at `t = 0` are added and the plan is
    /// solved again; the desired points give way instead. Only if no plan keeps every row
    /// from the state exactly is the first plan (the closest safe one) kept
    /// (docs/method.md section 13). `f64::INFINITY` turns this off.
    pub exact_start_m: f64,
    /// The velocity counterpart of [`PlannerSettings::exact_start_m`] (m/s).
    pub exact_start_mps: f64,
    /// A current state whose DCM lies outside the capture region at `t = 0` (the phase-one
    /// check) is, instead of refused, moved to the nearest capturable state by a change of
    /// its CoM velocity only
    /// ([`nearest_capturable_state`](crate::constraints::diagnose::nearest_capturable_state)),
    /// planned from, and returned as [`PlanError::NotCapturable`](super::PlanError) with the
    /// plan and `error_m` the DCM shift. Off by default (a request that cannot be kept is an
    /// error); the walk turns it on, as a pushed robot must still act on the closest safe
    /// plan rather than on the plan it was pushed off.
    pub project_uncapturable_state: bool,
    /// Safety margin of rows in metres (DCM, CoP, height) when rows are imposed on the dense
    /// grid: the QP holds `g^T eta >= c + margin` at the 1 ms times so that the trajectory
    /// *between* them stays inside the true row too (a sampled row can only bulge by
    /// `dt^2/8 max |v''|` between samples). Verification always reports the true rows.
    pub margin_length_m: f64,
    /// The same margin for rows in m/s^2 (omega viability, friction), whose values involve
    /// the acceleration and so vary fastest between samples.
    pub margin_accel_mps2: f64,
    /// Settings of the active-set QP solver.
    pub qp: GiSettings,
    /// How violated rows are searched for (the plan does not depend on these).
    pub search: SearchSettings,
}

impl Default for PlannerSettings {
    fn default() -> Self {
        PlannerSettings {
            constraint_tol: 1e-9,
            verify_tol: 1e-6,
            max_rounds: 60,
            initial_state_tol_m: 1e-3,
            exact_start_m: 1e-4,
            exact_start_mps: 1e-3,
            project_uncapturable_state: false,
            margin_length_m: 1e-6,
            margin_accel_mps2: 1e-3,
            qp: GiSettings {
                feasibility_tol: 1e-11,
                ..GiSettings::default()
            },
            search: SearchSettings::default(),
        }
    }
}

/// The search strategy of the lazy row generation: benchmark switches. A converged plan is
/// the optimum of the problem with every row whatever they are; they change how many
/// rounds, rows and evaluations it takes to get there.
#[derive(Debug, Clone, PartialEq)]
pub struct SearchSettings {
    /// In dense mode, rows are first searched every `coarse_stride`-th grid time (5 ms), then
    /// on every time; violations are wide runs, so the coarse scans find nearly all of them
    /// at a fifth of the cost.
    pub coarse_stride: usize,
    /// A violated run of one row contributes its worst time from every segment of this many
    /// grid times (fewer rounds of re-solving and re-scanning for wide violations).
    /// Off by default (`usize::MAX`): measured, it added rows without saving rounds.
    pub segment_steps: usize,
    /// With every violated row, also add it at this many neighbouring scanned times on
    /// each side, in coarse scans ...
    pub neighbours_coarse: usize,
    /// ... and in dense scans.
    pub neighbours_dense: usize,
    /// Spacing (in 1 ms steps) of the neighbours added around a coarse-scan violation.
    pub coarse_fill: usize,
    /// With every warm-started row, also add it this many grid times to each side.
    pub warm_neighbours: usize,
    /// After the coarse scans, scan the 1 ms times within `coarse_stride` of each active row
    /// before the whole 1 ms grid: the peaks that fell between coarse times are found
    /// there, at a few per cent of a full scan, so the full scan usually finds nothing left
    /// to add and is needed once, as the check (default true; the result is the same).
    pub local_refinement: bool,
    /// Let a block of times through when every row clears its threshold at all of them
    /// (one comparison per row and block) instead of looking at each row at each time
    /// (same result).
    pub screen: bool,
}

impl Default for SearchSettings {
    fn default() -> Self {
        SearchSettings {
            coarse_stride: COARSE_STRIDE,
            segment_steps: usize::MAX,
            neighbours_coarse: 1,
            neighbours_dense: 2,
            coarse_fill: 5,
            warm_neighbours: 2,
            local_refinement: true,
            screen: true,
        }
    }
}

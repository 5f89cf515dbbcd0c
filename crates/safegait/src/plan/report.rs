//! What is measured about a plan: the report behind `safegait plan --json` (Section VII's
//! criteria: desired points, rows on the grid and on the 1 ms grid, DCM errors of Tables
//! III/IV, the implied CoP, the QP's work and the time it took).

use std::fmt;

use serde::{Serialize, Serializer};

use crate::constraints::{Family, Label};

/// DCM errors over the second step (Tables III/IV).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DcmErrors {
    /// Maximal absolute error [x, y] (m).
    pub max: [f64; 2],
    /// Mean absolute error [x, y] (m).
    pub mean: [f64; 2],
}

/// Statistics of the QP solve.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct QpStats {
    /// Variables (3 x basis rank).
    pub variables: usize,
    /// Rows that entered the QP.
    pub rows: usize,
    /// Rows active at the solution.
    pub active: usize,
    /// Rounds of lazy row generation.
    pub rounds: usize,
    /// Scans of every row on the coarse (every `coarse_stride`-th) grid.
    pub coarse_scans: usize,
    /// Scans of every row on the 1 ms grid around the active rows only (see
    /// [`SearchSettings::local_refinement`](super::SearchSettings::local_refinement)).
    pub local_scans: usize,
    /// Scans of every row on the full 1 ms grid.
    pub dense_scans: usize,
    /// Grid times at which the state was evaluated and every row checked, over all scans
    /// (row generation and verification).
    pub evaluations: usize,
    /// Active-set iterations.
    pub iterations: usize,
}

/// Wall-clock times (ms).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Timing {
    /// Learning the skill (once per skill).
    pub learn: f64,
    /// This plan: QP with row generation, dense verification and the report.
    pub plan: f64,
    /// Stages of `plan`.
    pub stages: StageTiming,
}

/// Where a plan's time goes (ms).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct StageTiming {
    /// Checking the request, desired points, the linear term and the rows' templates.
    pub assembly: f64,
    /// Inside the QP solver.
    pub qp: f64,
    /// Scanning for violated rows and adding them (lazy row generation).
    pub generation: f64,
    /// Final check of every row on the dense grid and at the reference times.
    pub verification: f64,
    /// The plan sampled at 1 kHz in the world frame with DCM, CoP and the report's metrics.
    pub evaluation: f64,
}

/// Everything measured about a plan (the JSON keys of `safegait plan --json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlanReport {
    /// Formulation name.
    pub formulation: String,
    /// True when every row holds on the dense grid within the verification tolerance.
    pub verified: bool,
    /// Largest position error at the four desired points (m).
    pub desired_point_error_max_m: f64,
    /// Position errors (achieved - desired) at t = 0, T/2, T, 2T, per axis (m).
    pub desired_point_errors_m: [[f64; 3]; 4],
    /// Largest row violation at the reference times t_n (row units; 0 when none).
    pub violation_max_grid: f64,
    /// Largest row violation on the dense 1 ms grid (row units; 0 when none).
    pub violation_max_dense: f64,
    /// Label of the worst dense-grid violation, if any (written as its name,
    /// `family/phase/axis/bound (variant) at t=... s`).
    #[serde(serialize_with = "label_name")]
    pub violation_worst: Option<Label>,
    /// Largest dense-grid violation per constraint family of the formulation.
    pub violation_by_family: FamilyViolations,
    /// DCM errors against the desired DCM `d^{i+1}` over the second step `[T, 2T]`.
    pub dcm_error_second_step_m: DcmErrors,
    /// CoM velocity at 2T (m/s).
    pub final_velocity_mps: [f64; 3],
    /// Largest distance of the implied CoP (eq. 7, true omega of eq. 8) outside the
    /// support region of its phase (m).
    pub cop_outside_support_max_m: f64,
    /// Labels of the rows active at the solution (written as their names).
    #[serde(serialize_with = "label_names")]
    pub active_constraints: Vec<Label>,
    /// QP statistics.
    pub qp: QpStats,
    /// Timings.
    pub timing_ms: Timing,
    /// Things the user should know (e.g. a desired point not met), written as sentences.
    pub warnings: Vec<Warning>,
}

/// A label as its name (labels are data in a report and become text only when written).
fn label_name<S: Serializer>(label: &Option<Label>, s: S) -> Result<S::Ok, S::Error> {
    match label {
        Some(l) => s.collect_str(l),
        None => s.serialize_none(),
    }
}

/// Labels as their names.
fn label_names<S: Serializer>(labels: &[Label], s: S) -> Result<S::Ok, S::Error> {
    s.collect_seq(labels.iter().map(Named))
}

/// Serialises as its `Display` text.
struct Named<'a, T: fmt::Display>(&'a T);

impl<T: fmt::Display> Serialize for Named<'_, T> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self.0)
    }
}

/// Something the user should know about a plan (data; its `Display` is the sentence that
/// `safegait plan` prints and its JSON writes).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Warning {
    /// The lazy row generation stopped at its round limit without converging.
    NotConverged {
        /// Rounds run.
        rounds: usize,
    },
    /// A desired point is missed by more than the tolerance: which point, its time, the
    /// error per axis and the active rows that bind near that time.
    DesiredPointMissed {
        /// Which point: 0, 1, 2, 3 for t = 0, T/2, T, 2T.
        point: usize,
        /// Its time (s).
        t_s: f64,
        /// Achieved minus desired position per axis (m).
        error_m: [f64; 3],
        /// The tolerance it is missed by more than (m).
        tol_m: f64,
        /// Up to four active rows nearest in time, nearest first.
        nearest: [Option<Label>; NEAREST_ROWS],
    },
    /// The plan does not end at rest (`|dc(2T)| > 1 mm/s`).
    NotAtRest {
        /// `|dc(2T)|` (m/s).
        speed_mps: f64,
    },
    /// The implied CoP leaves the support region by more than 5 mm.
    CopOutside {
        /// The largest distance outside (m).
        distance_m: f64,
    },
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Warning::NotConverged { rounds } => write!(
                f,
                "row generation stopped after {rounds} rounds without converging"
            ),
            Warning::DesiredPointMissed {
                point,
                t_s,
                error_m: e,
                tol_m,
                ref nearest,
            } => {
                let norm = e.iter().fold(0.0f64, |a, v| a.max(v.abs()));
                write!(
                    f,
                    "the desired point at {} (t = {t_s:.3} s) is missed by {norm:.4} m (> {:.0} mm): error x {:+.4} m, y {:+.4} m, z {:+.4} m; ",
                    DESIRED_POINT_NAMES[point.min(3)],
                    tol_m * 1e3,
                    e[0],
                    e[1],
                    e[2]
                )?;
                let rows = || nearest.iter().flatten();
                let within = |l: &&Label| (l.t - t_s).abs() <= BINDING_WINDOW_S;
                let write_rows =
                    |f: &mut fmt::Formatter<'_>, ls: &mut dyn Iterator<Item = &Label>| {
                        for (i, l) in ls.enumerate() {
                            if i > 0 {
                                f.write_str("; ")?;
                            }
                            write!(f, "{l}")?;
                        }
                        Ok(())
                    };
                if rows().any(|l| within(&l)) {
                    write!(f, "rows binding within {BINDING_WINDOW_S} s: ")?;
                    write_rows(f, &mut rows().filter(within))
                } else if rows().next().is_some() {
                    write!(
                        f,
                        "no row binds within {BINDING_WINDOW_S} s; the nearest active rows: "
                    )?;
                    write_rows(f, &mut rows().take(3))
                } else {
                    f.write_str(
                        "no row is active: the GMR reference itself does not reach the point",
                    )
                }
            }
            Warning::NotAtRest { speed_mps } => write!(
                f,
                "the plan does not end at rest: |dc(2T)| = {speed_mps:.4} m/s"
            ),
            Warning::CopOutside { distance_m } => write!(
                f,
                "the implied CoP leaves the support region by {distance_m:.4} m"
            ),
        }
    }
}

impl Serialize for Warning {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

/// The largest dense-grid violation of each constraint family a formulation has (a fixed
/// table, no allocation); written as a map from the family's name, in alphabetical order.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FamilyViolations {
    /// By [`Family::index`]; `None` for a family the formulation does not have.
    values: [Option<f64>; 5],
}

impl FamilyViolations {
    /// The families by name, alphabetically (the order of the map it is written as).
    const BY_NAME: [Family; 5] = [
        Family::Cop,
        Family::Dcm,
        Family::Friction,
        Family::Omega,
        Family::Vertical,
    ];

    /// Set the violation of a family (it becomes one of the formulation's).
    pub fn set(&mut self, family: Family, violation: f64) {
        if let Some(v) = self.values.get_mut(family.index()) {
            *v = Some(violation);
        }
    }

    /// The violation of a family, `None` if the formulation does not have it
    /// ([`Family::Start`] is never a violation).
    pub fn get(&self, family: Family) -> Option<f64> {
        self.values.get(family.index()).copied().flatten()
    }

    /// The violation of a family by its name (`"dcm"`, `"cop"`, ...).
    pub fn get_by_name(&self, name: &str) -> Option<f64> {
        Family::ALL
            .iter()
            .find(|f| f.name() == name)
            .and_then(|&f| self.get(f))
    }

    /// `(family, violation)` of every family the formulation has, alphabetically by name.
    pub fn iter(&self) -> impl Iterator<Item = (Family, f64)> + '_ {
        Self::BY_NAME
            .into_iter()
            .filter_map(|f| self.get(f).map(|v| (f, v)))
    }

    /// Number of families.
    pub fn len(&self) -> usize {
        self.values.iter().flatten().count()
    }

    /// True if no family is set.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Forget every family.
    pub fn clear(&mut self) {
        self.values = [None; 5];
    }
}

impl Serialize for FamilyViolations {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_map(self.iter().map(|(f, v)| (f.name(), v)))
    }
}

impl PlanReport {
    /// The report of a plan not made yet (everything zero, not verified), with room for
    /// `variables` active rows (at most that many are active).
    pub(super) fn empty(variables: usize) -> Self {
        PlanReport {
            formulation: String::new(),
            verified: false,
            desired_point_error_max_m: 0.0,
            desired_point_errors_m: [[0.0; 3]; 4],
            violation_max_grid: 0.0,
            violation_max_dense: 0.0,
            violation_worst: None,
            violation_by_family: FamilyViolations::default(),
            dcm_error_second_step_m: DcmErrors {
                max: [0.0; 2],
                mean: [0.0; 2],
            },
            final_velocity_mps: [0.0; 3],
            cop_outside_support_max_m: 0.0,
            active_constraints: Vec::with_capacity(variables),
            qp: QpStats {
                variables: 0,
                rows: 0,
                active: 0,
                rounds: 0,
                coarse_scans: 0,
                local_scans: 0,
                dense_scans: 0,
                evaluations: 0,
                iterations: 0,
            },
            timing_ms: Timing {
                learn: 0.0,
                plan: 0.0,
                stages: StageTiming::default(),
            },
            // Every kind of warning once.
            warnings: Vec::with_capacity(4),
        }
    }
}

impl fmt::Display for PlanReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "formulation            {}", self.formulation)?;
        writeln!(f, "verified               {}", self.verified)?;
        writeln!(
            f,
            "desired-point error    {:.3e} m (max over 4 points x 3 axes)",
            self.desired_point_error_max_m
        )?;
        writeln!(f, "violation (grid t_n)   {:.3e}", self.violation_max_grid)?;
        writeln!(
            f,
            "violation (1 ms grid)  {:.3e}{}",
            self.violation_max_dense,
            self.violation_worst
                .as_ref()
                .map(|w| format!("  worst: {w}"))
                .unwrap_or_default()
        )?;
        writeln!(
            f,
            "DCM error, 2nd step    max x {:.4} y {:.4} m, mean x {:.4} y {:.4} m",
            self.dcm_error_second_step_m.max[0],
            self.dcm_error_second_step_m.max[1],
            self.dcm_error_second_step_m.mean[0],
            self.dcm_error_second_step_m.mean[1]
        )?;
        writeln!(
            f,
            "final velocity         [{:.2e}, {:.2e}, {:.2e}] m/s",
            self.final_velocity_mps[0], self.final_velocity_mps[1], self.final_velocity_mps[2]
        )?;
        writeln!(
            f,
            "CoP outside support    {:.3e} m",
            self.cop_outside_support_max_m
        )?;
        writeln!(
            f,
            "QP                     {} variables, {} rows ({} active), {} rounds, {} iterations",
            self.qp.variables, self.qp.rows, self.qp.active, self.qp.rounds, self.qp.iterations
        )?;
        writeln!(
            f,
            "time                   learn {:.1} ms, plan {:.2} ms",
            self.timing_ms.learn, self.timing_ms.plan
        )?;
        for w in &self.warnings {
            writeln!(f, "warning: {w}")?;
        }
        Ok(())
    }
}

/// Names of the four desired points of Section VI, in order.
pub const DESIRED_POINT_NAMES: [&str; 4] = ["t = 0", "t = T/2", "t = T", "t = 2T"];

/// Rows within this time of a desired point count as binding at that point (s).
const BINDING_WINDOW_S: f64 = 0.1;

/// Active rows a desired-point warning names.
pub const NEAREST_ROWS: usize = 4;

/// Push one warning per desired point missed by more than `tol` (m): which point (t = 0,
/// T/2, T or 2T) and its time, the error per axis, and the active rows nearest in time
/// (named as binding when within 0.1 s). Allocates nothing beyond the warnings' capacity.
pub fn push_desired_point_warnings(
    out: &mut Vec<Warning>,
    errors: &[[f64; 3]; 4],
    times: [f64; 4],
    active: &[Label],
    tol: f64,
) {
    for k in 0..4 {
        let e = errors[k];
        if e.iter().fold(0.0f64, |a, v| a.max(v.abs())) <= tol {
            continue;
        }
        let t = times[k];
        // The NEAREST_ROWS active rows nearest in time, by insertion into a small array
        // (ties keep the solver's order).
        let mut nearest: [Option<Label>; NEAREST_ROWS] = [None; NEAREST_ROWS];
        for l in active {
            let mut cand = *l;
            for slot in nearest.iter_mut() {
                match slot {
                    None => {
                        *slot = Some(cand);
                        break;
                    }
                    Some(s) if (cand.t - t).abs() < (s.t - t).abs() => {
                        std::mem::swap(s, &mut cand);
                    }
                    Some(_) => {}
                }
            }
        }
        out.push(Warning::DesiredPointMissed {
            point: k,
            t_s: t,
            error_m: e,
            tol_m: tol,
            nearest,
        });
    }
}

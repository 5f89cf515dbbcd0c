//! The lever study of docs/method.md section 7: which departures from the paper as written are
//! needed to meet every criterion of section 8 at once.
//!
//! Four levers, each on or off (the paper's formulation is all off):
//! - L1: one-step region with the time left to touchdown instead of `T` in (17);
//! - L2: CoP rows for both omega extremes;
//! - L3: near-hard desired points (variance 1e-10) replacing the GMR point at their time,
//!   instead of 1e-6 appended;
//! - L4: rows on the whole 1 ms grid (lazily generated) instead of at `t_n` only.
//!
//! Every combination is learned and planned on the built-in tasks, and measured with the
//! planner's own report (which is computed on the dense grid).

use serde::Serialize;

use crate::constraints::{ConstraintSpec, OneStepTiming};
use crate::demos::DemoSet;
use crate::error::Error;
use crate::learn::skill::{ConstraintTimes, Formulation, LearnConfig, Skill, ViaMode};
use crate::model::footholds::Task;
use crate::model::robot::Robot;
use crate::plan::{PlanError, PlanReport, PlanRequest};

/// Which levers are on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Levers {
    /// L1: time-to-touchdown one-step offsets.
    pub l1_time_to_touchdown: bool,
    /// L2: CoP rows.
    pub l2_cop_rows: bool,
    /// L3: near-hard desired points replacing the GMR point.
    pub l3_hard_desired: bool,
    /// L4: rows on the dense 1 ms grid.
    pub l4_dense_rows: bool,
}

impl Levers {
    /// All 16 combinations, from none (the paper) to all (the default formulation).
    pub fn all_combinations() -> Vec<Levers> {
        (0..16u8)
            .map(|m| Levers {
                l1_time_to_touchdown: m & 1 != 0,
                l2_cop_rows: m & 2 != 0,
                l3_hard_desired: m & 4 != 0,
                l4_dense_rows: m & 8 != 0,
            })
            .collect()
    }

    /// The combination a formulation is made of, if it is one of the 16 (names aside):
    /// `none` for [`Formulation::paper`], all four for [`Formulation::safegait`].
    pub fn of(formulation: &Formulation) -> Option<Levers> {
        Self::all_combinations().into_iter().find(|l| {
            let f = l.formulation();
            Formulation {
                name: formulation.name.clone(),
                ..f
            } == *formulation
        })
    }

    /// Short name such as `L1+L3` or `none`.
    pub fn name(&self) -> String {
        let mut parts = Vec::new();
        for (on, n) in [
            (self.l1_time_to_touchdown, "L1"),
            (self.l2_cop_rows, "L2"),
            (self.l3_hard_desired, "L3"),
            (self.l4_dense_rows, "L4"),
        ] {
            if on {
                parts.push(n);
            }
        }
        if parts.is_empty() {
            "none (paper)".into()
        } else {
            parts.join("+")
        }
    }

    /// The formulation with these levers.
    pub fn formulation(&self) -> Formulation {
        let mut constraints = ConstraintSpec::paper();
        if self.l1_time_to_touchdown {
            constraints.one_step_timing = OneStepTiming::TimeToTouchdown;
        }
        constraints.cop = self.l2_cop_rows;
        let (desired_variance, via_mode) = if self.l3_hard_desired {
            (1e-10, ViaMode::Replace)
        } else {
            (1e-6, ViaMode::Append)
        };
        Formulation {
            name: self.name(),
            constraints,
            desired_variance,
            via_mode,
            constraint_times: if self.l4_dense_rows {
                ConstraintTimes::Dense
            } else {
                ConstraintTimes::Reference
            },
            // Rest at 2T held exactly belongs with the near-hard desired points.
            terminal_rest: self.l3_hard_desired,
        }
    }
}

/// Pass/fail of the criteria of docs/method.md section 11.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Criteria {
    /// Desired points met within 3 mm.
    pub desired_points: bool,
    /// Rows hold at their constraint times (<= 1e-9).
    pub rows_at_times: bool,
    /// Rows hold on the dense grid (<= 1e-4).
    pub rows_dense: bool,
    /// Ends at rest (< 1e-3 m/s).
    pub at_rest: bool,
    /// CoP inside the support (within 5 mm).
    pub cop_inside: bool,
}

impl Criteria {
    /// Evaluate the thresholds on a report; `times_max` is the violation at the rows'
    /// own constraint times.
    pub fn of(report: &PlanReport, times_max: f64) -> Self {
        let speed = report
            .final_velocity_mps
            .iter()
            .map(|v| v * v)
            .sum::<f64>()
            .sqrt();
        Criteria {
            desired_points: report.desired_point_error_max_m < 3e-3,
            rows_at_times: times_max <= 1e-9,
            rows_dense: report.violation_max_dense <= 1e-4,
            at_rest: speed < 1e-3,
            cop_inside: report.cop_outside_support_max_m <= 5e-3,
        }
    }

    /// All criteria met.
    pub fn all(&self) -> bool {
        self.desired_points
            && self.rows_at_times
            && self.rows_dense
            && self.at_rest
            && self.cop_inside
    }
}

/// One measured combination on one task.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StudyRow {
    /// The levers.
    pub levers: Levers,
    /// Task name.
    pub task: String,
    /// The plan's report.
    pub report: PlanReport,
    /// Criteria met.
    pub criteria: Criteria,
}

/// Learn and plan every lever combination on `tasks`.
pub fn run(
    robot: &Robot,
    demos: &DemoSet,
    source: &Robot,
    tasks: &[Task],
    combos: &[Levers],
) -> Result<Vec<StudyRow>, Error> {
    let mut rows = Vec::new();
    for levers in combos {
        let formulation = levers.formulation();
        let skill = Skill::learn(robot, demos, source, &LearnConfig::default(), &formulation)?;
        for &task in tasks {
            let request = PlanRequest::new(task.footholds(robot));
            let plan = match skill.plan(&request) {
                Ok(p) => p,
                Err(PlanError::Unsafe { plan, .. }) => *plan,
                Err(e) => return Err(e.into()),
            };
            // Rows' own times: the dense grid when L4 is on, else the reference grid.
            let times_max = if levers.l4_dense_rows {
                plan.report.violation_max_dense
            } else {
                plan.report.violation_max_grid
            };
            rows.push(StudyRow {
                levers: *levers,
                task: task.name().into(),
                criteria: Criteria::of(&plan.report, times_max),
                report: plan.report,
            });
        }
    }
    Ok(rows)
}

/// A Markdown table of the study.
pub fn markdown(rows: &[StudyRow]) -> String {
    let mut s = String::from(
        "| levers | task | desired-point error (m) | violation at row times | violation 1 ms grid | end speed (m/s) | CoP outside (m) | DCM err max x/y (m) | all criteria |\n\
         |---|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let p = &r.report;
        let speed = p
            .final_velocity_mps
            .iter()
            .map(|v| v * v)
            .sum::<f64>()
            .sqrt();
        let times_max = if r.levers.l4_dense_rows {
            p.violation_max_dense
        } else {
            p.violation_max_grid
        };
        let mark = |ok: bool| if ok { "" } else { " ✗" };
        s.push_str(&format!(
            "| {} | {} | {:.1e}{} | {:.1e}{} | {:.1e}{} | {:.1e}{} | {:.1e}{} | {:.3} / {:.3} | {} |\n",
            r.levers.name(),
            r.task,
            p.desired_point_error_max_m,
            mark(r.criteria.desired_points),
            times_max,
            mark(r.criteria.rows_at_times),
            p.violation_max_dense,
            mark(r.criteria.rows_dense),
            speed,
            mark(r.criteria.at_rest),
            p.cop_outside_support_max_m,
            mark(r.criteria.cop_inside),
            p.dcm_error_second_step_m.max[0],
            p.dcm_error_second_step_m.max[1],
            if r.criteria.all() { "yes" } else { "no" }
        ));
    }
    s
}

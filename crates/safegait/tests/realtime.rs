//! The fast path (lazy rows, compiled templates, tabulated basis, warm starts) against the
//! straightforward path (every row at every time, built from the constraint definitions,
//! solved cold): same trajectory within 1e-6 m and the same active rows (issue 5).

use std::sync::{Arc, LazyLock};

mod common;

use common::footholds_strategy;

use proptest::prelude::*;
use safegait::apps::bench::replan_requests;
use safegait::apps::straightforward::{self, Solver};
use safegait::learn::skill::Skill;
use safegait::plan::{PlanError, PlanRequest, PlannerSettings};
use safegait::{Robot, Task};

static ROBOT: LazyLock<Robot> = LazyLock::new(Robot::walker2);
static SKILL: LazyLock<Arc<Skill>> =
    LazyLock::new(|| Skill::builder(ROBOT.clone()).learn().expect("learn"));

/// Slack (after the margin) below which a row counts as active, in the row's units. The QP
/// tolerances are about 1e-11; rows within 1e-8 of their bound are at it.
const ACTIVE_TOL: f64 = 1e-8;

/// The settings both paths use. The straightforward path solves the problem of the rows and
/// the desired points once; the fast path's second solve with the start as equalities, when
/// a plan misses its state (`exact_start_m`, docs/method.md section 13), is not part of it,
/// so it is off here.
fn settings() -> PlannerSettings {
    PlannerSettings {
        exact_start_m: f64::INFINITY,
        exact_start_mps: f64::INFINITY,
        ..PlannerSettings::default()
    }
}

fn check(request: &PlanRequest, z_fast: &[f64], solver: Solver) -> Result<f64, String> {
    let settings = settings();
    let reference = straightforward::solve(&SKILL, request, &settings, solver, ACTIVE_TOL)
        .map_err(|e| format!("straightforward path failed: {e}"))?;
    let active_fast =
        straightforward::active_labels(&SKILL, request, &settings, z_fast, ACTIVE_TOL)
            .map_err(|e| e.to_string())?;
    let c = straightforward::compare(&SKILL, z_fast, &active_fast, &reference);
    if c.max_position_difference_m > 1e-6 {
        return Err(format!(
            "trajectories differ by {:.3e} m",
            c.max_position_difference_m
        ));
    }
    if !c.missing.is_empty() || !c.extra.is_empty() {
        return Err(format!(
            "active sets differ: only straightforward {:?}, only fast {:?}",
            c.missing, c.extra
        ));
    }
    Ok(c.max_position_difference_m)
}

#[test]
fn warm_replans_match_the_straightforward_path() {
    for task in [Task::Task1, Task::Task2] {
        let requests = replan_requests(&ROBOT, &SKILL, task, 12, 7);
        let mut planner = safegait::plan::Planner::new(SKILL.clone(), settings());
        for (i, req) in requests.iter().enumerate() {
            let plan = planner.plan(req).expect("replan");
            if let Err(e) = check(req, plan.coefficients(), Solver::ActiveSet) {
                panic!("{task:?} replan {i}: {e}");
            }
        }
    }
}

#[test]
fn the_interior_point_method_agrees_on_task2() {
    let req = PlanRequest::new(Task::Task2.footholds(&ROBOT));
    let plan = SKILL.plan(&req).expect("plan");
    if let Err(e) = check(&req, plan.coefficients(), Solver::InteriorPoint) {
        panic!("task2: {e}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: std::env::var("SAFEGAIT_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(16), rng_seed: proptest::test_runner::RngSeed::Fixed(20261216), ..ProptestConfig::default() })]

    /// Random footholds within the robot's limits, planned cold and then warm from another
    /// request's active set: both match the straightforward path.
    #[test]
    fn random_footholds_match_the_straightforward_path(f in footholds_strategy()) {
        let req = PlanRequest::new(f);
        let mut planner = SKILL.planner();
        match planner.plan(&req) {
            Ok(plan) => {
                let r = check(&req, plan.coefficients(), Solver::ActiveSet);
                prop_assert!(r.is_ok(), "cold: {}", r.unwrap_err());
            }
            Err(PlanError::Infeasible { .. }) => return Ok(()),
            Err(e) => prop_assert!(false, "unexpected error {}", e),
        }
        // Warm: first plan the paper's Task 2, then this request from its active set.
        planner.forget();
        let _ = planner.plan(&PlanRequest::new(Task::Task2.footholds(&ROBOT)));
        let plan = planner.plan(&req).map_err(|e| TestCaseError::fail(e.to_string()))?;
        let r = check(&req, plan.coefficients(), Solver::ActiveSet);
        prop_assert!(r.is_ok(), "warm: {}", r.unwrap_err());
    }
}

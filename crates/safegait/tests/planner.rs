//! Properties of the core planner, checked against computations written from the paper's
//! equations (`common/`), not against the planner's own report.

use std::sync::LazyLock;

use nalgebra::Vector3;
use proptest::prelude::*;
use safegait::apps::output::plan_csv;
use safegait::demos::default_walker2_set;
use safegait::learn::skill::{Formulation, LearnConfig, Skill};
use safegait::plan::{PlanError, PlanRequest};
use safegait::{Footholds, Robot, Task};

static ROBOT: LazyLock<Robot> = LazyLock::new(Robot::walker2);
static SKILL: LazyLock<std::sync::Arc<Skill>> =
    LazyLock::new(|| Skill::builder(ROBOT.clone()).learn().expect("learn"));

mod common;

use common::{footholds_strategy, speed_at_end, worst_between_grid};

#[test]
fn the_paper_tasks_meet_every_criterion_at_once() {
    let r = &*ROBOT;
    for task in [Task::Task1, Task::Task2] {
        let f = task.footholds(r);
        let plan = SKILL.plan(&PlanRequest::new(f)).expect("verified plan");
        let tt = r.step_time_s;
        // Desired points from eqs. (35), (36), (42), (44), written out here.
        let zc = r.nominal_com_height_m;
        let expect = [
            (0.0, (f.previous + f.current) / 2.0, f.previous.z + zc),
            (tt, (f.current + f.next) / 2.0, f.current.z + zc),
            (2.0 * tt, f.next, f.next.z + zc),
        ];
        for (t, xy, z) in expect {
            let e = plan.eval(t);
            for (k, want) in [(0, xy.x), (1, xy.y), (2, z)] {
                assert!(
                    (e[k] - want).abs() < 3e-3,
                    "{task:?} t={t} axis {k}: {} vs {want}",
                    e[k]
                );
            }
        }
        let (v, at) = worst_between_grid(&plan, r);
        assert!(v <= 1e-4, "{task:?}: independent violation {v} at t = {at}");
        assert!(
            speed_at_end(&plan) < 1e-3,
            "{task:?}: end speed {}",
            speed_at_end(&plan)
        );
        // Every row of the plan at its own (dense) times.
        for (t, e) in plan.times().iter().zip(&plan.samples) {
            for row in plan.constraints().rows(*t) {
                assert!(
                    row.violation(e) <= 1e-9,
                    "{task:?}: {} violated by {}",
                    row.label,
                    row.violation(e)
                );
            }
        }
    }
}

#[test]
fn left_support_is_the_mirror_image_and_translation_only_shifts() {
    let r = &*ROBOT;
    let f = Task::Task2.footholds(r);
    let right = SKILL.plan(&PlanRequest::new(f)).expect("right");
    let left = SKILL.plan(&PlanRequest::new(f.mirrored())).expect("left");
    let shift = Vector3::new(1.3, -0.7, 0.0);
    let moved = Footholds {
        previous: f.previous + shift,
        current: f.current + shift,
        next: f.next + shift,
        ..f
    };
    let shifted = SKILL.plan(&PlanRequest::new(moved)).expect("shifted");
    for t in [0.0, 0.13, 0.5, 0.77, 1.1, 1.4] {
        let (a, b, c) = (right.eval(t), left.eval(t), shifted.eval(t));
        for k in 0..9 {
            let mirrored = if k % 3 == 1 { -b[k] } else { b[k] };
            assert!(
                (a[k] - mirrored).abs() < 1e-9,
                "mirror t={t} k={k}: {} vs {}",
                a[k],
                mirrored
            );
            let offset = if k < 2 { shift[k] } else { 0.0 };
            // Shifted footholds differ from the originals by round-off, which the Hessian's
            // conditioning (~1e9) amplifies: compare relatively.
            let tol = 1e-7 * (1.0 + a[k].abs());
            assert!(
                (a[k] + offset - c[k]).abs() < tol,
                "shift t={t} k={k}: {} vs {}",
                a[k] + offset,
                c[k]
            );
        }
    }
}

#[test]
fn a_given_current_state_is_the_start_of_the_plan() {
    let r = &*ROBOT;
    let f = Task::Task1.footholds(r);
    let base = SKILL.plan(&PlanRequest::new(f)).expect("base");
    let mut s = base.eval(0.0);
    s[3] += 0.03;
    s[4] -= 0.02;
    s[6] += 0.1;
    let req = PlanRequest {
        initial_state: Some(s),
        ..PlanRequest::new(f)
    };
    let plan = SKILL.plan(&req).expect("plan from a state");
    let e = plan.eval(0.0);
    for k in 0..9 {
        assert!((e[k] - s[k]).abs() < 1e-3, "k={k}: {} vs {}", e[k], s[k]);
    }
    assert!(worst_between_grid(&plan, r).0 <= 1e-4);
}

/// A plan through a state inside the window (`PlanRequest::state_at`, a replan after a
/// touchdown): it meets that state's position and velocity exactly, and every row of the
/// window holds at every 1 ms time from its time on (the rows evaluated here from their
/// definitions on the plan's samples), whatever the part before it does.
#[test]
fn a_plan_through_a_state_inside_the_window_meets_it_and_every_row_after_it() {
    let r = &*ROBOT;
    let f = Task::Task2.footholds(r);
    let base = SKILL.plan(&PlanRequest::new(f)).expect("base");
    // Early in the second double support, just after the touchdown.
    let t_s = r.step_time_s * (1.0 - r.double_support_ratio / 2.0) + 0.005;
    for (dvx, dvy) in [(0.0, 0.0), (0.04, 0.0), (0.0, -0.05), (-0.03, 0.03)] {
        let mut s = base.eval(t_s);
        s[3] += dvx;
        s[4] += dvy;
        let req = PlanRequest::new(f)
            .with_state(base.eval(0.0))
            .with_state_at(t_s, s);
        let plan = SKILL.plan(&req).expect("a plan through a nearby state");
        let e = plan.eval(t_s);
        for k in 0..6 {
            assert!(
                (e[k] - s[k]).abs() < 1e-6,
                "dv ({dvx}, {dvy}) k={k}: {} vs {}",
                e[k],
                s[k]
            );
        }
        let mut checked = 0;
        for (t, e) in plan.times().iter().zip(&plan.samples) {
            if *t < t_s {
                continue;
            }
            for row in plan.constraints().rows(*t) {
                assert!(
                    row.violation(e) <= 1e-9,
                    "dv ({dvx}, {dvy}): {} violated by {}",
                    row.label,
                    row.violation(e)
                );
                checked += 1;
            }
        }
        assert!(checked > 1000, "{checked} rows checked");
        assert!(plan.report.verified);
    }
}

/// A state inside the window is refused at its field when it is not finite or not inside
/// the window's first step; a state no plan can pass through is refused, never planned.
#[test]
fn a_state_inside_the_window_is_checked_and_an_impossible_one_refused() {
    let r = &*ROBOT;
    let f = Task::Task2.footholds(r);
    let base = SKILL.plan(&PlanRequest::new(f)).expect("base");
    for t_s in [0.0, -0.1, r.step_time_s, 1.5 * r.step_time_s, f64::NAN] {
        let req = PlanRequest::new(f).with_state_at(t_s, base.eval(0.3));
        match SKILL.plan(&req) {
            Err(PlanError::Input(e)) => assert!(e.to_string().contains("state_at"), "{e}"),
            other => panic!(
                "t = {t_s}: expected an input error, got {:?}",
                other.map(|p| p.report)
            ),
        }
    }
    let mut nan = base.eval(0.3);
    nan[4] = f64::NAN;
    assert!(matches!(
        SKILL.plan(&PlanRequest::new(f).with_state_at(0.3, nan)),
        Err(PlanError::Input(_))
    ));
    // 2.5 m/s sideways after the touchdown: no plan keeps the rows from there.
    let t_s = r.step_time_s * (1.0 - r.double_support_ratio / 2.0) + 0.005;
    let mut s = base.eval(t_s);
    s[4] -= 2.5;
    let req = PlanRequest::new(f)
        .with_state(base.eval(0.0))
        .with_state_at(t_s, s);
    assert!(
        matches!(
            SKILL.plan(&req),
            Err(PlanError::Infeasible(_) | PlanError::Unsafe { .. })
        ),
        "a state no plan can pass through must be refused"
    );
}

#[test]
fn a_state_that_cannot_be_captured_is_refused() {
    let r = &*ROBOT;
    let f = Task::Task1.footholds(r);
    let mut s = SKILL.plan(&PlanRequest::new(f)).expect("base").eval(0.0);
    s[4] = -2.5; // 2.5 m/s towards the outside of the support foot
    let req = PlanRequest {
        initial_state: Some(s),
        ..PlanRequest::new(f)
    };
    match SKILL.plan(&req) {
        Err(PlanError::NotCapturable {
            error_m, binding, ..
        }) => {
            assert!(error_m > 1e-3);
            assert!(!binding.is_empty());
        }
        Err(PlanError::Infeasible(_)) => {}
        other => panic!("expected a refusal, got {:?}", other.map(|p| p.report)),
    }
}

#[test]
fn impossible_friction_is_infeasible_with_named_rows() {
    let mut r = ROBOT.clone();
    r.friction_coefficient = 0.005;
    let set = default_walker2_set().unwrap();
    let skill = Skill::learn(
        &r,
        &set,
        &ROBOT,
        &LearnConfig::default(),
        &Formulation::safegait(),
    )
    .unwrap();
    match skill.plan(&PlanRequest::new(Task::Task1.footholds(&r))) {
        Err(PlanError::Infeasible(inf)) => {
            let all = format!("{} {}", inf.constraint, inf.conflicting.join(" "));
            assert!(all.contains("friction") || all.contains("dcm"), "{all}");
        }
        other => panic!("expected Infeasible, got {:?}", other.map(|p| p.report)),
    }
}

#[test]
fn unreachable_footholds_are_refused_before_planning() {
    let r = &*ROBOT;
    let mut f = Task::Task1.footholds(r);
    f.next.x += 0.4;
    assert!(matches!(
        SKILL.plan(&PlanRequest::new(f)),
        Err(PlanError::Infeasible(_))
    ));
}

#[test]
fn same_inputs_same_bytes() {
    let f = Task::Task2.footholds(&ROBOT);
    let a = plan_csv(&SKILL.plan(&PlanRequest::new(f)).unwrap());
    let set = default_walker2_set().unwrap();
    let other = Skill::learn(
        &ROBOT,
        &set,
        &ROBOT,
        &LearnConfig::default(),
        &Formulation::safegait(),
    )
    .unwrap();
    let b = plan_csv(&other.plan(&PlanRequest::new(f)).unwrap());
    assert!(a == b, "two learns of the same skill gave different plans");
}

#[test]
fn the_paper_formulation_holds_its_rows_at_t_n_and_is_flagged_between_them() {
    let set = default_walker2_set().unwrap();
    let skill = Skill::learn(
        &ROBOT,
        &set,
        &ROBOT,
        &LearnConfig::default(),
        &Formulation::paper(),
    )
    .unwrap();
    match skill.plan(&PlanRequest::new(Task::Task2.footholds(&ROBOT))) {
        Err(PlanError::Unsafe { report, plan }) => {
            assert!(report.violation_max_grid <= 1e-9);
            assert!(report.violation_max_dense > 1e-6);
            for t in skill.grid_times() {
                let e = plan.eval(*t);
                for row in plan.constraints().rows(*t) {
                    assert!(row.violation(&e) <= 1e-9, "{}", row.label);
                }
            }
        }
        other => panic!(
            "expected the paper's plan to be flagged, got {:?}",
            other.map(|p| p.report)
        ),
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: std::env::var("SAFEGAIT_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(48), rng_seed: proptest::test_runner::RngSeed::Fixed(20261216), ..ProptestConfig::default() })]

    /// Random footholds within the robot's limits: every row holds on the dense grid
    /// (checked here independently, between the planner's grid points) and the plan ends at
    /// rest — or the planner says why not, never a silent unsafe plan.
    #[test]
    fn random_footholds_give_safe_plans(f in footholds_strategy()) {
        let r = &*ROBOT;
        match SKILL.plan(&PlanRequest::new(f)) {
            Ok(plan) => {
                let (v, at) = worst_between_grid(&plan, r);
                prop_assert!(v <= 1e-4, "violation {} at t = {}", v, at);
                prop_assert!(speed_at_end(&plan) < 1e-3, "end speed {}", speed_at_end(&plan));
            }
            Err(PlanError::Infeasible(_)) => {}
            Err(e) => prop_assert!(false, "unexpected error {}", e),
        }
    }

    /// Random states inside the window (any time of the first step, velocity kicks up to
    /// 0.35 m/s): a plan that comes back passes through the state and keeps every row at
    /// every 1 ms time after it (rows evaluated here from their definitions); otherwise the
    /// planner refuses with a typed error, never a panic or a plan that misses the state.
    /// (With the fixed seed, 34 of the 48 cases plan and 14 are refused.)
    #[test]
    fn random_states_inside_the_window_are_met_or_refused(
        frac in 0.02f64..0.98,
        dvx in -0.35f64..0.35,
        dvy in -0.35f64..0.35,
    ) {
        let r = &*ROBOT;
        let f = Task::Task2.footholds(r);
        let base = SKILL.plan(&PlanRequest::new(f)).expect("base");
        let t_s = frac * r.step_time_s;
        let mut s = base.eval(t_s);
        s[3] += dvx;
        s[4] += dvy;
        let req = PlanRequest::new(f).with_state(base.eval(0.0)).with_state_at(t_s, s);
        match SKILL.plan(&req) {
            Ok(plan) => {
                let e = plan.eval(t_s);
                for k in 0..6 {
                    prop_assert!((e[k] - s[k]).abs() < 1e-6, "k={} {} vs {}", k, e[k], s[k]);
                }
                for (t, e) in plan.times().iter().zip(&plan.samples) {
                    if *t + 1e-12 < t_s {
                        continue;
                    }
                    for row in plan.constraints().rows(*t) {
                        prop_assert!(row.violation(e) <= 1e-9, "{} by {}", row.label, row.violation(e));
                    }
                }
            }
            Err(PlanError::Infeasible(_) | PlanError::Unsafe { .. }) => {}
            Err(e) => prop_assert!(false, "unexpected error {}", e),
        }
    }
}

//! A plan does not depend on where the ground is: moving the footholds (and the state) by
//! a rigid translation in x, y or z moves the plan with them, and mirroring the footholds
//! in y (the other support side) mirrors the plan. Every row of Section IV is invariant
//! under a common translation of the footholds and the state, and the planner's frame puts
//! the support foot at the origin in all three coordinates (docs/method.md section 1).

mod common;

use std::sync::{Arc, LazyLock};

use nalgebra::Vector3;
use proptest::prelude::*;
use safegait::prelude::*;

static SKILL: LazyLock<Arc<Skill>> =
    LazyLock::new(|| Skill::builder(Robot::walker2()).learn().expect("learn"));

fn shifted(f: &Footholds, d: Vector3<f64>) -> Footholds {
    Footholds {
        previous: f.previous + d,
        current: f.current + d,
        next: f.next + d,
        ..*f
    }
}

/// Largest difference over the 1 ms grid between `b(t)` and `a(t)` moved by `map`: of the
/// CoM position (m), and of velocity and acceleration (m/s, m/s^2), which carry the
/// rounding of the translated coordinates amplified by the time derivatives.
fn max_difference(a: &Plan, b: &Plan, map: impl Fn(&Eta) -> Eta) -> (f64, f64) {
    let (mut pos, mut der) = (0.0f64, 0.0f64);
    for &t in a.times() {
        let (ea, eb) = (map(&a.eval(t)), b.eval(t));
        for i in 0..9 {
            let d = (ea[i] - eb[i]).abs();
            if i < 3 {
                pos = pos.max(d);
            } else {
                der = der.max(d);
            }
        }
    }
    (pos, der)
}

/// The plan of a request: verified, or the closest safe plan of a state that could not be
/// kept (a translated request must give the same answer either way).
fn plan(f: Footholds, state: Option<Eta>) -> Plan {
    let mut req = PlanRequest::new(f);
    req.initial_state = state;
    match SKILL.plan(&req) {
        Ok(p) => p,
        Err(PlanError::NotCapturable { plan, .. }) => *plan,
        Err(e) => panic!("{e}"),
    }
}

/// The reproducer of the house issue: Task 2 one metre up is Task 2 moved up by one metre.
#[test]
fn task2_one_metre_up_is_task2_moved_up() {
    let f = Task::Task2.footholds(SKILL.robot());
    let up = Vector3::new(0.0, 0.0, 1.0);
    let (a, b) = (plan(f, None), plan(shifted(&f, up), None));
    let (d, dv) = max_difference(&a, &b, |e| {
        let mut e = *e;
        e[2] += 1.0;
        e
    });
    eprintln!("Task 2 up 1 m: max CoM position difference {d:e} m, velocity/acceleration {dv:e}");
    assert!(d <= 1e-9, "max CoM position difference {d:e} m");
    assert!(dv <= 1e-7, "max velocity / acceleration difference {dv:e}");
    // The same report, the same rows active.
    assert_eq!(
        a.report.active_constraints.len(),
        b.report.active_constraints.len()
    );
    let (ra, rb) = (&a.report, &b.report);
    assert!((ra.desired_point_error_max_m - rb.desired_point_error_max_m).abs() <= 1e-9);
    for k in 0..2 {
        let (ea, eb) = (ra.dcm_error_second_step_m, rb.dcm_error_second_step_m);
        assert!((ea.max[k] - eb.max[k]).abs() <= 1e-9);
    }
    // Task 2 meets the desired points as on flat ground (no warning about them).
    assert!(
        ra.desired_point_error_max_m < 3e-3,
        "{}",
        ra.desired_point_error_max_m
    );
    assert!(rb.warnings.is_empty(), "{:?}", rb.warnings);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 32, rng_seed: proptest::test_runner::RngSeed::Fixed(20261216), ..ProptestConfig::default() })]

    /// Rigid translations of the footholds and the state move the plan with them.
    #[test]
    fn translations_move_the_plan_with_the_footholds(
        f in common::footholds_strategy(),
        dx in -5.0f64..5.0,
        dy in -5.0f64..5.0,
        dz in -1.0f64..1.0,
        with_state in any::<bool>(),
    ) {
        let d = Vector3::new(dx, dy, dz);
        // A state the plan can start from: the plan's own state at t = 0, pushed a little.
        let state = with_state.then(|| {
            let mut s = plan(f, None).eval(0.0);
            s[3] += 0.01;
            s
        });
        let moved_state = state.map(|mut s| {
            for k in 0..3 {
                s[k] += d[k];
            }
            s
        });
        let (a, b) = (plan(f, state), plan(shifted(&f, d), moved_state));
        let (diff, dv) = max_difference(&a, &b, |e| {
            let mut e = *e;
            for k in 0..3 {
                e[k] += d[k];
            }
            e
        });
        prop_assert!(diff <= 1e-9, "max position difference {diff:e} for {f:?} moved by {d:?}");
        prop_assert!(dv <= 1e-6, "max velocity / acceleration difference {dv:e}");
        prop_assert_eq!(a.report.verified, b.report.verified);
    }

    /// Mirroring the footholds in y (the other support side) mirrors the plan.
    #[test]
    fn mirroring_mirrors_the_plan(f in common::footholds_strategy()) {
        let (a, b) = (plan(f, None), plan(f.mirrored(), None));
        let (diff, dv) = max_difference(&a, &b, |e| {
            let mut e = *e;
            for k in [1, 4, 7] {
                e[k] = -e[k];
            }
            e
        });
        prop_assert!(diff <= 1e-12 && dv <= 1e-12, "max difference {diff:e}, {dv:e}");
    }
}

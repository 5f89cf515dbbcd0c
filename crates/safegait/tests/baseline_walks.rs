//! The baselines in the walking simulation (paper Section VII-E2, Fig. 16): LQR-DCM, NMPC
//! and LC-KMP each drive the brake task, and what the walk reports (fell / stopped, the
//! violation measures) is recomputed here from the recorded ticks and the executed plans,
//! never copied from a run. No outcome is assumed: whichever way a walk ends, the test
//! checks that the report agrees with the recorded data.
//! All tests live in module `baseline_walks` so that `cargo test baseline_walks` selects them.

mod baseline_walks {
    use safegait::apps::compare_walks::{
        WALK_METHODS, compare_walks, walk_method, walking_generators,
    };
    use safegait::baselines::Method;
    use safegait::baselines::build_baseline;
    use safegait::plan::verify_trajectory;
    use safegait::sim::fall::HEIGHT_TOLERANCE_M;
    use safegait::walk::{Mode, Overrides, Scenario, WalkResult};

    fn builtin(name: &str) -> Scenario {
        Scenario::resolve(name, &Overrides::default()).expect("built-in scenario")
    }

    fn run(method: Method, sc: &Scenario) -> WalkResult {
        walk_method(method, sc, Mode::ClosedLoop, true)
            .expect("generator")
            .unwrap_or_else(|e| panic!("{method}: the first plan failed: {e}"))
    }

    /// Koolen's N-step forward reach of the DCM from the stance foot with the time left to
    /// touchdown (the capture region the fall detector uses, recomputed here).
    fn forward_reach(sc: &Scenario, r: &WalkResult, x: &safegait::walk::Sample) -> f64 {
        let robot = &sc.robot;
        let p = r
            .plans
            .iter()
            .rev()
            .find(|p| p.cycle == x.cycle)
            .expect("plan of the sample");
        let tt = p.step_time_s;
        let td = tt - 0.5 * sc.footholds[p.cycle + 2].timing.double_support_ratio * tt;
        let local = x.t - p.start_s;
        let t_td = match x.phase {
            "ds1" | "ss1" => td,
            "hold" => local,
            _ => tt + td,
        };
        let tau = (t_td - local).max(0.0);
        let w = robot.omega_per_s.min;
        robot.foot_x_m.max
            + (0..sc.sim.capture_steps)
                .map(|i| robot.step_length_m.max * (-w * (tau + i as f64 * tt)).exp())
                .sum::<f64>()
    }

    /// The walk's fell / stopped and violation measures agree with the recorded ticks and
    /// with the runner's check of every executed plan, recomputed here.
    fn check_report(method: Method, sc: &Scenario, r: &WalkResult) {
        let s = &r.summary;
        let name = format!("{method} on {}", sc.name);
        assert!(!r.samples.is_empty(), "{name}: no ticks recorded");
        assert!(!(s.fell && s.stopped), "{name}: both fell and stopped");
        let last = r.samples.last().expect("samples");
        assert!((last.t - s.duration_s).abs() < 1e-9, "{name}: end time");

        // Violation measures: the maximum of the runner's check of every executed plan,
        // rebuilt here from the plan's trajectory and rows.
        let (mut grid, mut dense, mut cop) = (0.0f64, 0.0f64, 0.0f64);
        for p in &r.plans {
            let rep = verify_trajectory(&p.constraints, p.trajectory.as_ref(), 0.025, 1e-3, 0.0);
            grid = grid.max(rep.violation_max_grid);
            dense = dense.max(rep.violation_max_dense);
            cop = cop.max(rep.cop_outside_support_max_m);
            if method != Method::LcKmp {
                // A baseline gives no report: the runner's own check is what is reported.
                assert_eq!(
                    rep.violation_max_dense, p.report.violation_max_dense,
                    "{name}"
                );
                assert_eq!(
                    rep.violation_max_grid, p.report.violation_max_grid,
                    "{name}"
                );
            }
        }
        let tol = if method == Method::LcKmp { 1e-6 } else { 0.0 };
        assert!(
            (s.violation_max_dense - dense).abs() <= tol,
            "{name}: dense"
        );
        assert!((s.violation_max_grid - grid).abs() <= tol, "{name}: grid");
        assert!(
            (s.cop_outside_support_max_m - cop).abs() <= tol.max(1e-9),
            "{name}: cop"
        );

        // Every plan starts at the state it was asked to start from (the baselines take the
        // measured state as their initial state).
        if method != Method::LcKmp {
            for p in &r.plans {
                if let Some(st) = p.requested_state {
                    let e0 = p.eval(0.0);
                    for i in 0..6 {
                        assert!((e0[i] - st[i]).abs() < 1e-9, "{name}: cycle {}", p.cycle);
                    }
                }
            }
        }

        if s.fell {
            // A fall is detected and reported: its time is the last tick and it has a reason;
            // at that tick the robot is outside what the detector accepts (height beyond the
            // limits over a contact foot, or the DCM outside the support polygon).
            let reason = s.fall_reason.as_deref().expect("fall reason");
            assert_eq!(s.fall_time_s, Some(last.t), "{name}");
            assert!(!reason.is_empty());
            assert!(!s.stopped && s.stop_time_s.is_none());
            assert_eq!(s.plans, r.plans.len());
            // A forward fall (the brake fails to stop the robot): the DCM at the fall tick is
            // ahead of the stance foot by more than the N-step reach, and was not one tick
            // earlier.
            let n = r.samples.len();
            if reason.starts_with("DCM") && n >= 2 && last.dcm[0] > last.stance[0] {
                let before = &r.samples[n - 2];
                let ahead = |x: &safegait::walk::Sample| x.dcm[0] - x.stance[0];
                let lateral = (last.dcm[1] - last.stance[1]).abs();
                assert!(
                    ahead(last) > forward_reach(sc, r, last)
                        || lateral > sc.robot.foot_y_right_m.max,
                    "{name}: reported a fall at {} with the DCM {:?} inside the reach",
                    last.t,
                    last.dcm
                );
                assert!(ahead(before) <= forward_reach(sc, r, before) + 1e-12 || lateral > 0.0);
            }
        } else {
            // No fall: at every tick the CoM height over each contact foot is within the
            // robot's limits and the DCM is within the forward N-step reach of the stance.
            let hz = sc.robot.height_m;
            for x in &r.samples {
                for f in &x.feet {
                    if f[3] > 0.5 {
                        let h = x.eta[2] - f[2];
                        assert!(
                            hz.contains(h, HEIGHT_TOLERANCE_M),
                            "{name}: height {h} over a contact foot at t = {}",
                            x.t
                        );
                    }
                }
                assert!(x.dcm.iter().all(|v| v.is_finite()), "{name}: t = {}", x.t);
                assert!(
                    x.dcm[0] - x.stance[0] <= forward_reach(sc, r, x) + 1e-12,
                    "{name}: DCM beyond the reach at t = {}",
                    x.t
                );
            }
        }
        if s.stopped {
            // Stopped: the last plan ends the walk (executed to 2T), the robot is slower than
            // the stop speed and its DCM is over the foot it stopped on.
            let plan = r.plans.last().expect("plans");
            assert!(plan.final_plan, "{name}");
            assert_eq!(last.phase, "hold", "{name}");
            let v = (last.eta[3].powi(2) + last.eta[4].powi(2) + last.eta[5].powi(2)).sqrt();
            assert!(v < sc.sim.stop_speed_mps, "{name}: speed {v}");
            assert!((v - s.final_speed_mps).abs() < 0.05 * sc.sim.stop_speed_mps);
            let foot = &plan.constraints.next;
            assert!(
                foot.x_range().contains(last.dcm[0], 0.0)
                    && foot.y_range().contains(last.dcm[1], 0.0),
                "{name}: DCM {:?} not over the final foot",
                last.dcm
            );
            assert_eq!(s.stop_time_s, Some(last.t));
        }
        if !s.fell && !s.stopped {
            // Timeout: the hold time after the final plan ran out.
            let plan = r.plans.last().expect("plans");
            assert!(plan.final_plan);
            assert!(last.t >= plan.start_s + plan.executed_s() + sc.sim.max_hold_s - 1e-9);
        }
    }

    #[test]
    fn each_method_drives_the_brake_task_and_reports_what_the_ticks_show() {
        // LQR-DCM, NMPC, vanilla LMPC and LC-KMP; whichever way each walk ends.
        let sc = builtin("coman-brake");
        for method in WALK_METHODS {
            let r = run(method, &sc);
            let expect_name = if method == Method::LcKmp {
                "lc-kmp"
            } else {
                method.key()
            };
            assert_eq!(r.summary.generator, expect_name);
            // The brake is planned: the walk's last plan is the stopping plan of cycle 6,
            // unless a replan failed (then the previous plan was executed to its end).
            assert!(r.plans.len() >= 2, "{method}: {} plans", r.plans.len());
            let failed = r
                .summary
                .replan_events
                .iter()
                .filter(|e| e.kind == "failed")
                .count();
            assert!(failed > 0 || r.plans.last().is_some_and(|p| p.final_plan));
            check_report(method, &sc, &r);
        }
    }

    #[test]
    fn nmpc_plans_end_at_rest_over_the_next_foothold_in_the_walk() {
        // The terminal conditions (36), (41), (44) of the improved NMPC hold in every cycle
        // the walk plans from the measured state.
        let sc = builtin("coman-brake");
        let r = run(Method::NmpcSqp, &sc);
        for p in &r.plans {
            let end = p.eval(2.0 * p.step_time_s);
            let next = p.footholds()[2];
            assert!((end[0] - next.x).abs() < 1e-6, "cycle {}", p.cycle);
            assert!((end[1] - next.y).abs() < 1e-6, "cycle {}", p.cycle);
            for i in 3..9 {
                assert!(
                    end[i].abs() < 1e-6,
                    "cycle {} eta[{i}] = {}",
                    p.cycle,
                    end[i]
                );
            }
        }
    }

    #[test]
    fn the_walking_comparison_tabulates_each_methods_own_walk() {
        let sc = builtin("coman-brake");
        let cmp = compare_walks(std::slice::from_ref(&sc), &WALK_METHODS, Mode::ClosedLoop)
            .expect("comparison");
        let json = cmp.json();
        let table = cmp.markdown();
        // The comparison keeps every method's footholds fixed (no push recovery).
        let mut fixed = sc.clone();
        fixed.step_adjustment.enabled = false;
        for method in WALK_METHODS {
            let r = run(method, &fixed);
            let v = &json["scenarios"]["coman-brake"][method.key()];
            assert_eq!(v["fell"], r.summary.fell, "{method}");
            assert_eq!(v["stopped"], r.summary.stopped, "{method}");
            assert_eq!(v["plans"], r.summary.plans, "{method}");
            // Deterministic: the same walk gives the same measures.
            assert_eq!(
                v["violation_max_dense"].as_f64(),
                Some(r.summary.violation_max_dense),
                "{method}"
            );
            assert!(table.contains(method.label()), "{table}");
        }
    }

    #[test]
    fn generator_names_are_the_compare_json_keys() {
        for m in Method::ALL {
            assert_eq!(m.key().parse::<Method>().expect("known name"), m);
        }
        let e = "lqr".parse::<Method>().expect_err("unknown name");
        assert_eq!(e.field.as_deref(), Some("generator"));
        assert!(e.to_string().contains("lqr_dcm"), "{e}");
        // LC-KMP is learned, not built from the robot alone.
        let sc = builtin("coman-brake");
        assert!(build_baseline(Method::LcKmp, &sc.robot).is_err());
        let g = walking_generators(Method::LqrDcm, &sc).expect("lqr");
        assert_eq!(g.name(), "lqr_dcm");
    }
}

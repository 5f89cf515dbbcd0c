//! Tests of multi-step walking (`safegait::walk`): every built-in scenario stops without a
//! fall within the core planner's tolerances, plans join continuously, a large push is a
//! fall, bad scenarios are refused with the field and line, and the output is reproducible.
//! Expected values come from the scenario specification (foothold geometry, heights) or are
//! recomputed here from recorded data with the VHIP model, never copied from a run.
//! All tests live in module `walk` so that `cargo test walk` selects them.

mod walk {
    use std::path::Path;

    use nalgebra::{Vector2, Vector3};
    use safegait::apps::walk_output::trajectory_csv;
    use safegait::model::state::Eta;
    use safegait::model::{PlanRequest, Robot};
    use safegait::plan::{Generated, Generator, GeneratorError, Trajectory};
    use safegait::sim::vhip::{Vhip, VhipInput, VhipState};
    use safegait::walk::{GeneratorSet, Mode, Overrides, Scenario, WalkResult, walk, walk_with};

    fn builtin(name: &str) -> Scenario {
        Scenario::resolve(name, &Overrides::default()).expect("built-in scenario")
    }

    fn parse(text: &str) -> Result<Scenario, safegait::InputError> {
        Scenario::from_toml_str(text, Path::new("test.toml"), None, &Overrides::default())
    }

    /// The criteria of the core planner and of the issue, checked on a finished walk.
    fn assert_safe_stop(name: &str, r: &WalkResult) {
        let s = &r.summary;
        assert!(!s.fell, "{name}: fell: {:?}", s.fall_reason);
        assert!(
            s.stopped,
            "{name}: did not stop (speed {})",
            s.final_speed_mps
        );
        assert!(
            s.final_speed_mps < 1e-3,
            "{name}: speed {}",
            s.final_speed_mps
        );
        for p in &r.plans {
            let rep = &p.report;
            assert!(rep.verified, "{name}: cycle {} not verified", p.cycle);
            assert!(
                rep.violation_max_dense <= 1e-4,
                "{name}: cycle {} dense {}",
                p.cycle,
                rep.violation_max_dense
            );
            assert!(
                rep.violation_max_grid <= 1e-9,
                "{name}: cycle {} grid {}",
                p.cycle,
                rep.violation_max_grid
            );
            assert!(
                rep.cop_outside_support_max_m <= 5e-3,
                "{name}: cycle {} cop {}",
                p.cycle,
                rep.cop_outside_support_max_m
            );
        }
        assert_eq!(s.not_capturable, 0, "{name}: {:?}", s.replan_events);
        assert!(s.replan_events.is_empty(), "{name}: {:?}", s.replan_events);
        // The robot ends over the last foothold it planned to stop on.
        let last = r.plans.last().expect("plans");
        let next = last.footholds()[2];
        let end = r.samples.last().expect("samples").eta;
        assert!(last.final_plan);
        let rx = &last.constraints.next;
        assert!(
            rx.x_range().contains(end[0], 0.0) && rx.y_range().contains(end[1], 0.0),
            "{name}: CoM ({}, {}) not over the final foothold {next:?}",
            end[0],
            end[1]
        );
    }

    fn run_builtin(name: &str) -> (Scenario, WalkResult) {
        let sc = builtin(name);
        let r = walk(&sc, Mode::ClosedLoop, true).expect("walk");
        assert_safe_stop(name, &r);
        (sc, r)
    }

    /// Issue 20, item 1: a time-scaled demonstration set is a set of its own, so Walker2
    /// walks at every step time in range, per step (the docs' timing example) or for the
    /// whole walk.
    #[test]
    fn walker2_walks_at_every_step_time() {
        let docs_example = "robot = \"walker2\"\n[[steps]]\nkind = \"straight\"\ncount = 2\nstep_time_s = 0.8\ndouble_support_ratio = 0.25\n[[steps]]\nkind = \"straight\"\ncount = 2\n";
        let sc = parse(docs_example).expect("the docs' timing example");
        assert_eq!(sc.timings().len(), 2);
        let r = walk(&sc, Mode::ClosedLoop, true).expect("walk");
        assert_safe_stop("docs' timing example", &r);
        for t in [0.5, 0.6, 0.8, 1.0] {
            let text = format!(
                "robot = \"walker2\"\n[timing]\nstep_time_s = {t}\n[[steps]]\nkind = \"straight\"\ncount = 3\n"
            );
            let sc = parse(&text).expect("scenario");
            let r = walk(&sc, Mode::ClosedLoop, true).expect("walk");
            assert_safe_stop(&format!("walker2 at T = {t} s"), &r);
            // The plans have the requested timing: the last one lasts 2T.
            let last = r.plans.last().expect("plans");
            assert!((last.step_time_s - t).abs() < 1e-12, "T = {t}");
        }
    }

    #[test]
    fn stone_stops_on_the_stone() {
        let (sc, r) = run_builtin("stone");
        // The 0.2 m step up onto the 5 cm stone is in the scenario and was taken.
        let f = &sc.footholds;
        assert!((f[7].position[0] - f[6].position[0] - 0.2).abs() < 1e-12);
        assert!((f[7].position[2] - 0.05).abs() < 1e-12);
        // It stops with the CoM z_c above the stone it stands on (the last foothold).
        let last = f.last().expect("footholds");
        assert!((last.position[2] - 0.05).abs() < 1e-12);
        let end = r.samples.last().expect("samples").eta;
        assert!(
            (end[2] - (0.05 + sc.robot.nominal_com_height_m)).abs() < 2e-3,
            "{}",
            end[2]
        );
    }

    #[test]
    fn stairs_climbs_and_stops() {
        let (sc, r) = run_builtin("stairs");
        // Stairs geometry from the specification: four 10 cm stairs with a 0.25 m run.
        let f = &sc.footholds;
        for k in 4..8 {
            assert!((f[k].position[2] - f[k - 1].position[2] - 0.1).abs() < 1e-12);
            assert!((f[k].position[0] - f[k - 1].position[0] - 0.25).abs() < 1e-12);
            assert_ne!(f[k].side, f[k - 1].side);
            assert!((f[k].position[1] - f[k - 1].position[1]).abs() - 0.2 < 1e-12);
        }
        assert_eq!(r.summary.steps, f.len() - 2);
        assert_eq!(r.summary.plans, f.len() - 2);
    }

    #[test]
    fn stretch_raises_the_com_by_5_cm() {
        let (sc, r) = run_builtin("stretch");
        let end = r.samples.last().expect("samples").eta;
        let zc = sc.robot.nominal_com_height_m;
        assert!((end[2] - (zc + 0.05)).abs() < 2e-3, "{}", end[2]);
        // Backward steps were walked: the last footholds go back by 0.05 m.
        let f = &sc.footholds;
        assert!((f[20].position[0] - f[19].position[0] + 0.05).abs() < 1e-12);
    }

    #[test]
    fn coman_stairs_crouches() {
        let (sc, r) = run_builtin("coman-stairs");
        assert_eq!(sc.robot.name, "coman");
        let end = r.samples.last().expect("samples").eta;
        let last = sc.footholds.last().expect("footholds");
        assert!(
            (end[2] - last.position[2] - (0.457 - 0.04)).abs() < 2e-3,
            "{}",
            end[2]
        );
    }

    #[test]
    fn coman_brake_stops_one_step_after_the_brake() {
        let (sc, r) = run_builtin("coman-brake");
        let brake = sc.brake_time_s.expect("brake");
        // The first plan starting after the brake is the last one, and it stops on its next
        // foothold; the footholds after it are never used.
        let last = r.plans.last().expect("plans");
        assert!(last.start_s >= brake);
        assert!(r.plans.iter().rev().skip(1).all(|p| p.start_s < brake));
        assert!(last.cycle + 3 < sc.footholds.len());
    }

    #[test]
    fn coman_push_is_survived_in_both_loops() {
        let (sc, r) = run_builtin("coman-push");
        assert_eq!(r.summary.pushes.len(), 1);
        // The applied velocity change is the impulse divided by the mass.
        let dv = r.summary.pushes[0].delta_v_mps[0];
        let expected = 6.0 / sc.mass_kg.expect("mass");
        assert!((dv - expected).abs() < 1e-12);
        let open = walk(&sc, Mode::OpenLoop, true).expect("open loop");
        assert_safe_stop("coman-push open loop", &open);
    }

    #[test]
    fn plans_join_continuously_open_loop() {
        let sc = builtin("stairs");
        let r = walk(&sc, Mode::OpenLoop, false).expect("walk");
        assert!(r.plans.len() > 3);
        for w in r.plans.windows(2) {
            let a = w[0].eval(w[0].step_time_s);
            let b = w[1].eval(0.0);
            let d = |k: std::ops::Range<usize>| k.map(|i| (a[i] - b[i]).abs()).fold(0.0, f64::max);
            // Position within the planner's initial-state tolerance (1 mm); velocity and
            // acceleration jumps far below the motion's own scale (0.5 m/s, 2 m/s^2).
            assert!(
                d(0..3) <= 1e-3,
                "cycle {}: position gap {}",
                w[1].cycle,
                d(0..3)
            );
            assert!(
                d(3..6) <= 1e-3,
                "cycle {}: velocity gap {}",
                w[1].cycle,
                d(3..6)
            );
            assert!(
                d(6..9) <= 1e-2,
                "cycle {}: acceleration gap {}",
                w[1].cycle,
                d(6..9)
            );
        }
    }

    #[test]
    fn plans_join_the_simulated_state_closed_loop() {
        let sc = builtin("stone");
        let r = walk(&sc, Mode::ClosedLoop, true).expect("walk");
        let vhip = Vhip {
            gravity: sc.robot.gravity_mps2,
        };
        for p in r.plans.iter().skip(1) {
            let n = p.start_tick as usize;
            let (now, before) = (&r.samples[n], &r.samples[n - 1]);
            assert!((now.t - p.start_s).abs() < 1e-12);
            // The acceleration just before the replan, recomputed from the recorded state
            // and the inputs of the previous tick with the VHIP model (eq. 7).
            let s = VhipState {
                c: Vector3::new(now.eta[0], now.eta[1], now.eta[2]),
                dc: Vector3::new(now.eta[3], now.eta[4], now.eta[5]),
            };
            let u = VhipInput {
                cop: Vector2::new(before.cop[0], before.cop[1]),
                support_z: before.support_z,
                acc_z: before.eta[8],
            };
            let acc = vhip.acceleration(&s, &u);
            let e0 = p.eval(0.0);
            for i in 0..3 {
                assert!(
                    (e0[i] - now.eta[i]).abs() <= 1e-3,
                    "cycle {} position {i}",
                    p.cycle
                );
                assert!(
                    (e0[3 + i] - now.eta[3 + i]).abs() <= 1e-3,
                    "cycle {} velocity {i}",
                    p.cycle
                );
                assert!(
                    (e0[6 + i] - acc[i]).abs() <= 1e-2,
                    "cycle {} acceleration {i}",
                    p.cycle
                );
            }
        }
    }

    fn with_push(name: &str, push: &str) -> Scenario {
        let text = safegait::walk::scenario::builtin_text(name).expect("text");
        parse(&format!("{text}\n{push}")).expect("scenario with a push")
    }

    #[test]
    fn large_push_is_a_fall() {
        let mut sc = with_push(
            "stairs",
            "[[push]]\ntime_s = 3.15\nvelocity_mps = 1.5\ndirection = \"forward\"\n",
        );
        // The scheduled step times only: the reach below is Koolen's with the time left to
        // the scheduled touchdown (other step times move it, docs/method.md section 15).
        sc.step_adjustment.step_times_s.clear();
        let bank = GeneratorSet::lc_kmp(&sc).expect("skills");
        for mode in [Mode::ClosedLoop, Mode::OpenLoop] {
            let r = walk_with(&sc, &bank, mode, true).expect("walk");
            let s = &r.summary;
            assert!(s.fell, "{mode:?}: a 1.5 m/s push must be a fall");
            assert!(!s.stopped);
            let t = s.fall_time_s.expect("fall time");
            assert!(t >= 3.15 - 1e-9);
            // Independent check of the detector: at the fall tick the DCM is ahead of the
            // stance foot by more than Koolen's N-step reach with the time left to touchdown,
            // r_max + l_max sum_{i<N} e^{-w_lo (tau + i T)}, and at the tick before it was not.
            let robot = &sc.robot;
            let reach = |x: &safegait::walk::Sample| {
                let p = r.plans.iter().find(|p| p.cycle == x.cycle).expect("plan");
                let tt = p.step_time_s;
                let td = tt - 0.5 * sc.footholds[p.cycle + 2].timing.double_support_ratio * tt;
                let local = x.t - p.start_s;
                let t_td = if matches!(x.phase, "ds1" | "ss1") {
                    td
                } else {
                    tt + td
                };
                let tau = (t_td - local).max(0.0);
                let w = robot.omega_per_s.min;
                robot.foot_x_m.max
                    + (0..sc.sim.capture_steps)
                        .map(|i| robot.step_length_m.max * (-w * (tau + i as f64 * tt)).exp())
                        .sum::<f64>()
            };
            let n = r.samples.len();
            let (at, before) = (&r.samples[n - 1], &r.samples[n - 2]);
            assert!(
                at.dcm[0] - at.stance[0] > reach(at),
                "{mode:?}: {:?} {:?} {}",
                at.dcm,
                at.stance,
                reach(at)
            );
            assert!(before.dcm[0] - before.stance[0] <= reach(before) || before.t < 3.15);
        }
    }

    #[test]
    fn small_push_is_survived() {
        let sc = with_push(
            "stairs",
            "[[push]]\ntime_s = 3.15\nvelocity_mps = 0.05\ndirection = \"left\"\n",
        );
        let r = walk(&sc, Mode::ClosedLoop, true).expect("walk");
        assert!(!r.summary.fell && r.summary.stopped);
        assert!((r.summary.pushes[0].delta_v_mps[1] - 0.05).abs() < 1e-15);
    }

    /// A push that leaves the DCM outside the next cycle's capture region at t = 0: the replan
    /// starts from the nearest capturable state (`project_uncapturable_state`) and the robot
    /// stops; keeping the plan it was pushed off instead made it fall (measured: the closed
    /// loop's forward threshold dropped from 40.88 to 37.88 N s, below open loop's 40.69).
    #[test]
    fn a_push_beyond_the_capture_region_is_planned_from_the_nearest_capturable_state() {
        let mut sc = with_push(
            "stairs",
            "[[push]]\ntime_s = 3.15\nimpulse_Ns = 38.25\ndirection = \"forward\"\n",
        );
        // With push recovery the foot moves and the state is capturable: survived too.
        let adjusted = walk(&sc, Mode::ClosedLoop, false).expect("walk");
        assert!(!adjusted.summary.fell && adjusted.summary.stopped);
        // The fixed-foothold path (`--no-step-adjustment`) is what this test is about.
        sc.step_adjustment.enabled = false;
        let r = walk(&sc, Mode::ClosedLoop, true).expect("walk");
        let s = &r.summary;
        assert!(!s.fell && s.stopped, "{:?}", s.replan_events);
        assert!(
            s.replan_events.iter().any(|e| e.kind == "not_capturable"),
            "{:?}",
            s.replan_events
        );
        assert!(s.replan_events.iter().all(|e| e.kind != "failed"));
        // Counted as pushed: the push (3.15 s) came since the previous replan.
        let push_t = s.pushes.first().expect("the push").time_s;
        let pushed = r
            .plans
            .iter()
            .enumerate()
            .filter(|(i, p)| {
                matches!(p.outcome, safegait::plan::Outcome::NotCapturable { .. })
                    && *i > 0
                    && r.plans[i - 1].start_s <= push_t
                    && push_t <= p.start_s
            })
            .count();
        assert!(pushed >= 1);
        assert_eq!(s.not_capturable_pushed, pushed, "{:?}", s.replan_events);
        assert_eq!(s.not_capturable_unpushed, s.not_capturable - pushed);
    }

    /// Issue 20, item 3: stairs with a 24 N s push to the right at 2.0 s fell in closed loop
    /// and not in open loop. The replan from the measured state is not capturable; the walk
    /// now keeps the current plan, with which the robot does not fall.
    #[test]
    fn closed_loop_is_not_worse_than_keeping_the_plan() {
        let mut sc = with_push(
            "stairs",
            "[[push]]\ntime_s = 2.0\nimpulse_Ns = 24.0\ndirection = \"right\"\n",
        );
        let adjusted = walk(&sc, Mode::ClosedLoop, false).expect("walk");
        assert!(!adjusted.summary.fell && adjusted.summary.stopped);
        // The fixed-foothold path (`--no-step-adjustment`) is what this test is about.
        sc.step_adjustment.enabled = false;
        let open = walk(&sc, Mode::OpenLoop, false).expect("walk");
        assert!(!open.summary.fell && open.summary.stopped);
        let closed = walk(&sc, Mode::ClosedLoop, false).expect("walk");
        let s = &closed.summary;
        assert!(!s.fell && s.stopped, "{:?}", s.replan_events);
        assert!(
            s.replan_events.iter().any(|e| e.kind == "kept_plan"),
            "{:?}",
            s.replan_events
        );
        // The kept plan starts where the current plan was at T, not at the measured state.
        let kept = closed
            .plans
            .iter()
            .find(|p| (p.start_s - 2.1).abs() < 1e-9)
            .expect("the replan at 2.1 s");
        let before = closed
            .plans
            .iter()
            .find(|p| (p.start_s - 1.4).abs() < 1e-9)
            .expect("the plan at 1.4 s");
        let (a, b) = (before.eval(before.step_time_s), kept.eval(0.0));
        assert!((0..6).all(|i| (a[i] - b[i]).abs() <= 1e-3));
    }

    /// Issue 20, item 4: a statically stable rest start either walks or is refused before
    /// the simulation, naming the weight shift.
    #[test]
    fn a_rest_start_walks_or_is_refused_with_the_reason() {
        let rest = |ws: f64| {
            parse(&format!(
                "[start]\nstate = \"rest\"\nweight_shift_m = {ws}\n[[steps]]\nkind = \"straight\"\ncount = 3\n"
            ))
            .expect("scenario")
        };
        for ws in [0.0, 0.05] {
            let r = walk(&rest(ws), Mode::ClosedLoop, false).expect("walk");
            assert!(!r.summary.fell && r.summary.stopped, "{ws}");
        }
        for ws in [-0.02, -0.05] {
            match walk(&rest(ws), Mode::ClosedLoop, false) {
                Err(safegait::walk::WalkError::Input(e)) => {
                    assert_eq!(e.field.as_deref(), Some("start.weight_shift_m"), "{e}");
                }
                Err(e) => panic!("{ws}: {e}"),
                Ok(r) => panic!("{ws}: walked, fell = {}", r.summary.fell),
            }
        }
    }

    #[test]
    fn walks_are_reproducible() {
        let sc = builtin("coman-brake");
        let bank = GeneratorSet::lc_kmp(&sc).expect("skills");
        let a = walk_with(&sc, &bank, Mode::ClosedLoop, true).expect("walk");
        let bank2 = GeneratorSet::lc_kmp(&sc).expect("skills");
        let b = walk_with(&sc, &bank2, Mode::ClosedLoop, true).expect("walk");
        assert_eq!(trajectory_csv(&a), trajectory_csv(&b));
    }

    const BASE: &str = "robot = \"walker2\"\nmass_kg = 60.0\n\n[[steps]]\nkind = \"straight\"\ncount = 3\nlength_m = 0.1\n";

    #[test]
    fn step_beyond_reach_is_refused_with_its_foothold_and_line() {
        let text = format!("{BASE}\n[[steps]]\nkind = \"straight\"\ncount = 2\nlength_m = 0.5\n");
        let e = parse(&text).expect_err("unreachable");
        assert_eq!(e.field.as_deref(), Some("steps[1].length_m"));
        assert_eq!(e.line, Some(12));
        assert!(
            e.message.contains("foothold 5") && e.message.contains("0.5000 m"),
            "{e}"
        );
        assert!(e.to_string().starts_with("test.toml:12: "), "{e}");
    }

    #[test]
    fn height_beyond_the_vertical_limits_is_refused() {
        let text = format!("{BASE}\n[[height]]\nfrom_step = 3\ndz_m = 0.15\n");
        let e = parse(&text).expect_err("too high");
        assert_eq!(e.field.as_deref(), Some("height[0].dz_m"));
        assert_eq!(e.line, Some(11));
        assert!(
            e.message.contains("0.76 m") && e.message.contains("[0.51, 0.71]"),
            "{e}"
        );
        // Stairs too high for both feet in double support (eq. 23): rise 0.12 > 0.1.
        let text = "[[steps]]\nkind = \"stairs\"\ncount = 2\nrise_m = 0.12\nrun_m = 0.25\n";
        let e = parse(text).expect_err("stairs too high");
        assert_eq!(e.field.as_deref(), Some("steps[0].rise_m"));
        assert_eq!(e.line, Some(4));
    }

    #[test]
    fn push_at_a_negative_time_is_refused() {
        let text = format!(
            "{BASE}\n[[push]]\ntime_s = -0.5\nimpulse_Ns = 10.0\ndirection = \"forward\"\n"
        );
        let e = parse(&text).expect_err("negative time");
        assert_eq!(e.field.as_deref(), Some("push[0].time_s"));
        assert_eq!(e.line, Some(10));
        assert!(e.message.contains("t >= 0"), "{e}");
        // An impulse needs a mass.
        let text = text.replace("mass_kg = 60.0\n", "").replace("-0.5", "0.5");
        let e = parse(&text).expect_err("no mass");
        assert_eq!(e.field.as_deref(), Some("push[0].impulse_Ns"));
    }

    #[test]
    fn unknown_robot_is_refused() {
        let e = parse(&BASE.replace("walker2", "asimo")).expect_err("unknown robot");
        assert_eq!(e.field.as_deref(), Some("robot"));
        assert_eq!(e.line, Some(1));
        assert!(e.message.contains("asimo"), "{e}");
    }

    #[test]
    fn other_mistakes_are_named() {
        let bad_kind = "[[steps]]\nkind = \"ladder\"\ncount = 2\n";
        assert_eq!(
            parse(bad_kind).expect_err("kind").field.as_deref(),
            Some("steps[0].kind")
        );
        let unused = "[[steps]]\nkind = \"stairs\"\ncount = 2\nrise_m = 0.05\nrun_m = 0.2\nheights_m = [0.1]\n";
        let e = parse(unused).expect_err("unused key");
        assert_eq!(
            (e.field.as_deref(), e.line),
            (Some("steps[0].heights_m"), Some(6))
        );
        let unknown = format!("{BASE}speed = 3\n");
        assert_eq!(parse(&unknown).expect_err("unknown key").line, Some(8));
        let timing = format!("{BASE}step_time_s = 0.7005\n");
        let e = parse(&timing).expect_err("timing");
        assert_eq!(e.field.as_deref(), Some("steps[0].step_time_s"));
        let side = "[[steps]]\nkind = \"foothold\"\nx = 0.1\ny = -0.1\nz = 0.0\nside = \"right\"\n";
        let e = parse(side).expect_err("side");
        assert_eq!(
            (e.field.as_deref(), e.line),
            (Some("steps[0].side"), Some(6))
        );
        let brake = format!("{BASE}\n[brake]\ntime_s = 100.0\n");
        assert_eq!(
            parse(&brake).expect_err("brake").field.as_deref(),
            Some("brake.time_s")
        );
    }

    #[test]
    fn builtins_resolve_without_files_and_unknown_names_are_refused() {
        for name in safegait::walk::BUILTIN {
            let sc = builtin(name);
            assert_eq!(sc.name, name);
            assert!(sc.mass_kg.is_some());
        }
        let e = Scenario::resolve("no-such-scenario", &Overrides::default()).expect_err("unknown");
        assert_eq!(e.field.as_deref(), Some("scenario"));
    }

    /// LC-KMP seen only through its trajectory: the runner must verify it itself.
    struct TrajectoryOnly(Box<dyn Generator>);

    impl Generator for TrajectoryOnly {
        fn name(&self) -> &str {
            "lc-kmp-trajectory-only"
        }
        fn plan(&self, req: &PlanRequest) -> Result<Generated, GeneratorError> {
            let g = self.0.plan(req)?;
            Ok(Generated {
                outcome: g.outcome,
                ..Generated::new(g.trajectory, g.footholds)
            })
        }
    }

    #[test]
    fn another_generator_drives_the_same_walk_and_is_verified_by_the_runner() {
        let sc = builtin("coman-brake");
        let bank = GeneratorSet::lc_kmp(&sc).expect("skills");
        let a = walk_with(&sc, &bank, Mode::ClosedLoop, true).expect("lc-kmp");
        let other = bank.wrap("lc-kmp-trajectory-only", |g| Box::new(TrajectoryOnly(g)));
        let b = walk_with(&sc, &other, Mode::ClosedLoop, true).expect("other");
        assert_eq!(a.summary.generator, "lc-kmp");
        assert_eq!(b.summary.generator, "lc-kmp-trajectory-only");
        // The same trajectories give the same simulation, tick for tick.
        assert_eq!(trajectory_csv(&a), trajectory_csv(&b));
        assert_safe_stop("trajectory only", &b);
        // The runner's own check (rows rebuilt from the robot and footholds, eq. 7 CoP)
        // agrees with the planner's report.
        for (p, q) in a.plans.iter().zip(&b.plans) {
            assert!(q.desired.is_empty());
            assert!(q.report.violation_max_dense <= 1e-4 && q.report.verified);
            assert!(
                (p.report.cop_outside_support_max_m - q.report.cop_outside_support_max_m).abs()
                    <= 1e-6
            );
        }
    }

    /// A generator that ignores the footsteps: the CoM stays over the current foothold.
    #[derive(Debug)]
    struct Still(Eta, f64);
    impl Trajectory for Still {
        fn duration(&self) -> f64 {
            self.1
        }
        fn eval(&self, _t: f64) -> Eta {
            self.0
        }
    }
    struct StandStill(Robot);
    impl Generator for StandStill {
        fn name(&self) -> &str {
            "stand-still"
        }
        fn plan(&self, req: &PlanRequest) -> Result<Generated, GeneratorError> {
            let d = req.footholds.current;
            let mut e = Eta::zeros();
            e[0] = d.x;
            e[1] = d.y;
            e[2] = d.z + self.0.nominal_com_height_m;
            let still = Still(e, 2.0 * self.0.step_time_s);
            Ok(Generated::new(std::sync::Arc::new(still), req.footholds))
        }
    }

    #[test]
    fn an_unsafe_generator_is_caught_by_the_runners_verification() {
        let sc = parse(BASE).expect("scenario");
        let still = GeneratorSet::build(&sc, "stand-still", |robot| {
            Ok(Box::new(StandStill(robot.clone())))
        })
        .expect("generators");
        let r = walk_with(&sc, &still, Mode::ClosedLoop, false).expect("walk");
        // Standing over d^i violates the zero-step rows of the 2nd SS (DCM over d^{i+1},
        // eq. 22) by about the step length.
        let worst = r.summary.violation_max_dense;
        assert!(worst > 0.05, "{worst}");
        assert!(r.plans.iter().all(|p| !p.report.verified));
        assert!(r.summary.fell || !r.summary.stopped);
    }
}

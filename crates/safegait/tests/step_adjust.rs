//! Push recovery by step adjustment (`safegait::walk::step_adjust`, docs/method.md section
//! 15): a push the fixed footholds cannot absorb is survived by moving a foot; every
//! candidate foothold lies inside the stepping regions and the robot's reach, checked here
//! with an independent point-in-polygon test and the step limits written out by hand;
//! walks without a push are the same with and without the feature; stepping regions that
//! leave no capturable foothold give a reported fall, not a crash.

mod step_adjust {
    use std::path::Path;

    use nalgebra::{Vector2, Vector3};
    use safegait::model::robot::Side;
    use safegait::util::rng::Rng;
    use safegait::walk::step_adjust::{
        Prediction, StepAdjustSettings, SteppingRegion, candidates, nearest_allowed, rank,
        soonest_step,
    };
    use safegait::walk::{Foothold, GeneratorSet, Mode, Overrides, Scenario, walk_with};

    fn parse(text: &str) -> Scenario {
        Scenario::from_toml_str(text, Path::new("test.toml"), None, &Overrides::default())
            .expect("scenario")
    }

    /// The built-in stairs with `extra` appended; an `extra` with its own
    /// `[step_adjustment]` replaces the scenario's.
    fn stairs_with(extra: &str) -> Scenario {
        let text = safegait::walk::scenario::builtin_text("stairs").expect("text");
        let text = match extra.contains("[step_adjustment]") {
            true => text.split("[step_adjustment]").next().unwrap_or(text),
            false => text,
        };
        parse(&format!("{text}\n{extra}"))
    }

    const PUSH_44: &str = "[[push]]\ntime_s = 3.15\nimpulse_Ns = 44.0\ndirection = \"forward\"\n";

    /// Point in a convex polygon given counter-clockwise (cross products, no library code).
    fn inside_ccw(poly: &[Vector2<f64>], p: Vector2<f64>) -> bool {
        (0..poly.len()).all(|i| {
            let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
            (b - a).perp(&(p - a)) >= -1e-9
        })
    }

    fn rect(r: &SteppingRegion) -> [Vector2<f64>; 4] {
        [
            Vector2::new(r.x_m.min, r.y_m.min),
            Vector2::new(r.x_m.max, r.y_m.min),
            Vector2::new(r.x_m.max, r.y_m.max),
            Vector2::new(r.x_m.min, r.y_m.max),
        ]
    }

    #[test]
    fn a_push_the_fixed_footholds_cannot_absorb_is_survived_by_stepping() {
        let sc = stairs_with(PUSH_44);
        let bank = GeneratorSet::lc_kmp(&sc).expect("skills");
        let mut fixed = sc.clone();
        fixed.step_adjustment.enabled = false;
        let without = walk_with(&fixed, &bank, Mode::ClosedLoop, false).expect("walk");
        assert!(
            without.summary.fell,
            "44 N s forward must fell the fixed-foothold walk"
        );
        assert!(without.summary.step_adjustments.is_empty());
        let with = walk_with(&sc, &bank, Mode::ClosedLoop, false).expect("walk");
        let s = &with.summary;
        assert!(
            !s.fell && s.stopped,
            "with step adjustment: {:?}",
            s.fall_reason
        );
        let moved: Vec<_> = s
            .step_adjustments
            .iter()
            .filter_map(|a| a.adjusted.map(|p| (a, p)))
            .collect();
        assert!(!moved.is_empty(), "a foot must have moved");
        let first = moved[0].0;
        assert_eq!(first.trigger, "push_detected");
        assert!(
            (first.time_s - 3.15).abs() < 0.01,
            "detected at {}",
            first.time_s
        );
        // Every executed plan keeps its rows on the 1 ms grid (the planner's tolerance), and
        // every plan stands on the footholds the adjustments chose.
        assert!(s.violation_max_dense <= 1e-6, "{}", s.violation_max_dense);
        for (a, p) in &moved {
            assert!(
                s.plan_details.iter().any(|d| d.cycle == a.cycle
                    && d.footholds[2]
                        .iter()
                        .zip(p)
                        .all(|(u, v)| (u - v).abs() < 1e-9)),
                "no plan of cycle {} stands on the adjusted foothold {p:?}",
                a.cycle
            );
        }
        // The adjusted step is within the robot's reach from the support foot (step limits
        // of the robot file written out in the support foot's frame: y mirrored for a left
        // support).
        let r = &sc.robot;
        for d in &s.plan_details {
            let (cur, next) = (Vector3::from(d.footholds[1]), Vector3::from(d.footholds[2]));
            let side = sc.footholds[d.cycle + 1].side;
            let sign = if side == Side::Right { 1.0 } else { -1.0 };
            let l = next - cur;
            assert!(l.x >= r.step_length_m.min - 1e-9 && l.x <= r.step_length_m.max + 1e-9);
            let ly = sign * l.y;
            assert!(
                ly >= r.step_width_right_m.min - 1e-9 && ly <= r.step_width_right_m.max + 1e-9,
                "cycle {}: lateral step {ly}",
                d.cycle
            );
        }
    }

    #[test]
    fn candidates_lie_inside_a_region_and_within_reach() {
        let sc = stairs_with("");
        let robot = &sc.robot;
        let mut rng = Rng::new(17);
        let (mut checked, mut projected) = (0, 0);
        for case in 0..60 {
            let side = if case % 2 == 0 {
                Side::Right
            } else {
                Side::Left
            };
            let sign = if side == Side::Right { 1.0 } else { -1.0 };
            let cur = Vector3::new(rng.uniform_in(-1.0, 1.0), rng.uniform_in(-0.5, 0.5), 0.0);
            // Every other case turns the feet (support and nominal foot alike).
            let yaw = if case % 2 == 0 {
                0.0
            } else {
                rng.uniform_in(-0.5, 0.5)
            };
            let (sy, cy) = yaw.sin_cos();
            let turn = |x: f64, y: f64| Vector3::new(cy * x - sy * y, sy * x + cy * y, 0.0);
            let prev = cur + turn(-0.1, sign * 0.2);
            let nom = cur + turn(0.1, sign * 0.2);
            let mut regions = vec![SteppingRegion {
                x_m: safegait::model::robot::Interval::new(nom.x - 0.2, nom.x + 0.3),
                y_m: safegait::model::robot::Interval::new(nom.y - 0.12, nom.y + 0.12),
                z_m: 0.0,
            }];
            for _ in 0..(case % 4) {
                let (x, y) = (
                    cur.x + rng.uniform_in(-0.3, 0.5),
                    cur.y + rng.uniform_in(-0.4, 0.4),
                );
                let (w, h) = (rng.uniform_in(0.2, 0.8), rng.uniform_in(0.1, 0.5));
                regions.push(SteppingRegion {
                    x_m: safegait::model::robot::Interval::new(x, x + w),
                    y_m: safegait::model::robot::Interval::new(y, y + h),
                    z_m: rng.uniform_in(-0.25, 0.25),
                });
            }
            let fh = |i: usize, p: Vector3<f64>, side: Side| Foothold {
                index: i,
                position: [p.x, p.y, p.z],
                yaw,
                side,
                timing: sc.footholds[2].timing,
                com_height_m: robot.nominal_com_height_m,
                origin: sc.footholds[2].origin,
            };
            let footholds = [
                fh(0, prev, side.other()),
                fh(1, cur, side),
                fh(2, nom, side.other()),
            ];
            let settings = StepAdjustSettings {
                regions: regions.clone(),
                grid_m: 0.025,
                ..StepAdjustSettings::default()
            };
            let mut cands = candidates(robot, &footholds, 0, &settings);
            // Ranked from a target: a permutation, nearest first (brute force: the
            // minimum over the unranked list).
            let target =
                nom.xy() + Vector2::new(rng.uniform_in(-0.2, 0.2), rng.uniform_in(-0.2, 0.2));
            let nearest = cands
                .iter()
                .map(|c| (c.xy() - target).norm())
                .fold(f64::INFINITY, f64::min);
            let before = cands.len();
            rank(&mut cands, target);
            assert_eq!(cands.len(), before);
            if let Some(first) = cands.first() {
                assert_eq!((first.xy() - target).norm(), nearest);
            }
            let mut last = 0.0;
            for c in &cands {
                let d = (c.xy() - target).norm();
                assert!(d >= last - 1e-12);
                last = d;
            }
            // The whole sole inside one region, standing at its height.
            let on_region = |c: &Vector3<f64>| {
                let sole_y = robot.foot_y(side.other());
                let corner = |a: f64, b: f64| {
                    let d = turn(a, b);
                    Vector2::new(c.x + d.x, c.y + d.y)
                };
                let corners = [
                    corner(robot.foot_x_m.min, sole_y.min),
                    corner(robot.foot_x_m.max, sole_y.min),
                    corner(robot.foot_x_m.max, sole_y.max),
                    corner(robot.foot_x_m.min, sole_y.max),
                ];
                regions.iter().any(|r| {
                    (r.z_m - c.z).abs() < 1e-12 && corners.iter().all(|p| inside_ccw(&rect(r), *p))
                })
            };
            // The nearest allowed point: the target clamped to the step limits in the
            // support frame (turned back by the heading, y mirrored for left).
            let w = Vector2::new(target.x - cur.x, target.y - cur.y);
            let l = [
                (cy * w.x + sy * w.y).clamp(robot.step_length_m.min, robot.step_length_m.max),
                (sign * (-sy * w.x + cy * w.y))
                    .clamp(robot.step_width_right_m.min, robot.step_width_right_m.max),
            ];
            let clamped = cur.xy() + turn(l[0], sign * l[1]).xy();
            // `None` when its sole is on no region or a step of the window is out of reach
            // (the grid candidates are refused likewise).
            if let Some(p) = nearest_allowed(robot, &footholds, 0, &settings, target) {
                {
                    assert!(
                        (p.xy() - clamped).norm() < 1e-9,
                        "case {case}: {p:?} {clamped:?}"
                    );
                    assert!((p.xy() - target).norm() <= nearest + 1e-12);
                    assert!(on_region(&p), "case {case}: {p:?} is not on a region");
                    projected += 1;
                }
            }
            for c in &cands {
                assert!(
                    on_region(c),
                    "case {case}: candidate {c:?} is not on a region"
                );
                // Within reach of the support foot (support frame: turned back by its
                // heading, y mirrored for left).
                let w = c - cur;
                let l = Vector3::new(cy * w.x + sy * w.y, -sy * w.x + cy * w.y, w.z);
                assert!(l.x >= robot.step_length_m.min - 1e-9);
                assert!(l.x <= robot.step_length_m.max + 1e-9);
                let ly = sign * l.y;
                assert!(
                    ly >= robot.step_width_right_m.min - 1e-9,
                    "case {case}: {ly}"
                );
                assert!(
                    ly <= robot.step_width_right_m.max + 1e-9,
                    "case {case}: {ly}"
                );
                assert!(l.z.abs() <= robot.max_step_rise_m + 1e-9);
                checked += 1;
            }
        }
        assert!(checked > 100, "only {checked} candidates checked");
        assert!(
            projected > 10,
            "only {projected} nearest allowed points checked"
        );
    }

    /// RK4 of `d/dt x = f(x)` from 0 to `t`.
    fn rk4(mut x: Vector2<f64>, t: f64, f: impl Fn(Vector2<f64>) -> Vector2<f64>) -> Vector2<f64> {
        let n = 20_000;
        let h = t / n as f64;
        for _ in 0..n {
            let k1 = f(x);
            let k2 = f(x + 0.5 * h * k1);
            let k3 = f(x + 0.5 * h * k2);
            let k4 = f(x + h * k3);
            x += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        }
        x
    }

    #[test]
    fn the_touchdown_prediction_and_target_follow_the_lip_integrated_numerically() {
        let mut rng = Rng::new(5);
        for _ in 0..50 {
            let error = Vector2::new(rng.uniform_in(-0.1, 0.1), rng.uniform_in(-0.1, 0.1));
            let p = Prediction {
                tau: rng.uniform_in(0.0, 0.4),
                omega: rng.uniform_in(3.0, 5.0),
                xi: Vector2::new(rng.uniform_in(-0.3, 0.3), rng.uniform_in(-0.3, 0.3)),
                error,
                held: false,
                cop: Vector2::new(rng.uniform_in(-0.1, 0.1), rng.uniform_in(-0.1, 0.1)),
                vertical: [0.6, 0.0],
                scheduled_captures: false,
            };
            let td = p.tau + rng.uniform_in(0.05, 0.5);
            // The DCM with the CoP held: d/dt xi = omega (xi - p) (eq. 9 dynamics).
            let xi = rk4(p.xi, td - p.tau, |x| p.omega * (x - p.cop));
            assert!((p.touchdown_dcm(td) - xi).norm() < 1e-9, "{:?}", p);
            // The DCM error with the CoP as planned: d/dt e = omega e.
            let nominal = Vector3::new(rng.uniform_in(-1.0, 1.0), rng.uniform_in(-1.0, 1.0), 0.2);
            let e = rk4(p.error, td - p.tau, |x| p.omega * x);
            assert!((p.target(nominal, td) - (nominal.xy() + e)).norm() < 1e-9);
            // An error the CoP can hold moves no foot.
            let held = Prediction { held: true, ..p };
            assert_eq!(held.target(nominal, td), nominal.xy());
            // A touchdown already past predicts the measured DCM itself.
            assert!((p.touchdown_dcm(p.tau - 0.1) - p.xi).norm() < 1e-15);
        }
    }

    #[test]
    fn a_push_decision_plans_at_most_max_plans_and_steps_with_the_push() {
        for max_plans in [1, 3] {
            let sc = stairs_with(&format!(
                "{PUSH_44}\n[step_adjustment]\nmax_plans = {max_plans}\n"
            ));
            assert_eq!(sc.step_adjustment.max_plans, max_plans);
            let bank = GeneratorSet::lc_kmp(&sc).expect("skills");
            let res = walk_with(&sc, &bank, Mode::ClosedLoop, false).expect("walk");
            let s = &res.summary;
            assert!(
                !s.fell && s.stopped,
                "max_plans {max_plans}: {:?}",
                s.fall_reason
            );
            let pushed: Vec<_> = s
                .step_adjustments
                .iter()
                .filter(|a| a.trigger == "push_detected")
                .collect();
            assert!(!pushed.is_empty());
            for a in &s.step_adjustments {
                // The nominal plan of a cycle replan, the ranked ones, and a fallback.
                assert!(a.candidates <= max_plans + 2, "{a:?}");
                assert!(a.candidates <= a.ranked + 1, "{a:?}");
            }
            // A forward push moves the first decided foothold forward, not back.
            let first = pushed[0];
            let moved = first.adjusted.expect("the 44 N s push needs a moved foot");
            assert!(moved[0] > first.original[0], "{first:?}");
        }
    }

    #[test]
    fn a_push_the_sole_can_hold_is_detected_but_moves_no_foot() {
        // 6 N s on 60 kg: a DCM error of about 2.5 cm, past the 2 cm band, well inside
        // half the room the stance sole leaves the plan's CoP.
        let push = PUSH_44.replace("44.0", "6.0");
        let sc = stairs_with(&push);
        let bank = GeneratorSet::lc_kmp(&sc).expect("skills");
        let res = walk_with(&sc, &bank, Mode::ClosedLoop, false).expect("walk");
        let s = &res.summary;
        assert!(!s.fell && s.stopped);
        assert!(
            s.step_adjustments
                .iter()
                .any(|a| a.trigger == "push_detected"),
            "{:?}",
            s.step_adjustments
        );
        assert!(
            s.step_adjustments.iter().all(|a| a.adjusted.is_none()),
            "{:?}",
            s.step_adjustments
        );
    }

    /// coman-push with `extra` added and its own push replaced by one of `impulse_ns` at
    /// `time_s` toward `direction`.
    fn coman_push_with(extra: &str, time_s: f64, impulse_ns: f64, direction: &str) -> Scenario {
        let text = safegait::walk::scenario::builtin_text("coman-push").expect("text");
        let cut = text.find("[[push]]").expect("coman-push has a push");
        let file = format!(
            "{}\n{extra}\n[[push]]\ntime_s = {time_s}\nimpulse_Ns = {impulse_ns}\ndirection = \"{direction}\"\n",
            &text[..cut]
        );
        Scenario::from_toml_str(&file, Path::new("t.toml"), None, &Overrides::default())
            .expect("scenario")
    }

    #[test]
    fn a_shorter_step_time_is_used_verified_and_recorded_when_it_helps() {
        // coman-push pushed forward with 19.5 N s at 4.4 s: the cycle replan at 4.8 s finds
        // no capturable foothold at the scheduled 0.8 s and takes a 0.5 s step. (At 19 N s
        // the replan after the touchdown already leaves a state the 0.8 s step captures.)
        let sc = coman_push_with(
            "[step_adjustment]\nstep_times_s = [0.5]\n",
            4.4,
            19.5,
            "forward",
        );
        assert_eq!(sc.step_adjustment.step_times_s, vec![0.5]);
        // One more skill: the scheduled timing and the 0.5 s one.
        assert!(sc.timings().iter().any(|t| t.step_time_s == 0.5));
        let bank = GeneratorSet::lc_kmp(&sc).expect("skills");
        let res = walk_with(&sc, &bank, Mode::ClosedLoop, false).expect("walk");
        let s = &res.summary;
        assert!(!s.fell && s.stopped, "{:?}", s.fall_reason);
        let timed: Vec<_> = s
            .step_adjustments
            .iter()
            .filter(|a| a.step_time_s != a.original_step_time_s)
            .collect();
        assert!(!timed.is_empty(), "{:?}", s.step_adjustments);
        for a in &timed {
            assert_eq!(a.step_time_s, 0.5);
            assert!(a.adjusted.is_some());
            // The plan of that cycle runs with the new step time and is verified.
            let p = s
                .plan_details
                .iter()
                .rev()
                .find(|p| p.cycle == a.cycle)
                .expect("the decided plan");
            assert_eq!(p.step_time_s, 0.5);
            assert_eq!(p.violation_max_dense, 0.0);
        }
    }

    #[test]
    fn a_replan_after_the_touchdown_tracks_the_measured_state_and_saves_the_walk() {
        // coman-push pushed right with 11.5 N s at 4.4 s (toward the swing foot): the
        // replan inside the step moves the right foot to the widest step, but its closest
        // safe plan starts 7.5 cm from the measured DCM. After the touchdown the DCM lies
        // on the new sole; tracking that stale plan moves the CoP back left and the DCM runs
        // past the sole's edge before the cycle replan at 4.8 s. Replanned through the
        // measured state at the touchdown, the walk stops.
        let with = coman_push_with("", 4.4, 11.5, "right");
        assert!(with.step_adjustment.replan_after_touchdown, "on by default");
        let bank = GeneratorSet::lc_kmp(&with).expect("skills");
        let res = walk_with(&with, &bank, Mode::ClosedLoop, false).expect("walk");
        let s = &res.summary;
        assert!(!s.fell && s.stopped, "{:?}", s.fall_reason);
        let ev: Vec<_> = s
            .replan_events
            .iter()
            .filter(|e| e.kind == "after_touchdown")
            .collect();
        assert_eq!(ev.len(), 1, "{:?}", s.replan_events);
        // After the touchdown of cycle 5 (4.72 s) and before its end (4.8 s).
        assert!(
            ev[0].time_s >= 4.72 - 1e-9 && ev[0].time_s < 4.8,
            "{:?}",
            ev[0]
        );
        assert!(s.violation_max_dense <= 1e-9, "{}", s.violation_max_dense);
        // The same walk without it falls.
        let without = coman_push_with(
            "[step_adjustment]\nreplan_after_touchdown = false\n",
            4.4,
            11.5,
            "right",
        );
        let res = walk_with(&without, &bank, Mode::ClosedLoop, false).expect("walk");
        assert!(
            res.summary.fell,
            "without the replan after the touchdown it falls"
        );
        assert!(
            res.summary
                .replan_events
                .iter()
                .all(|e| !e.kind.starts_with("after_touchdown"))
        );
    }

    #[test]
    fn a_state_part_of_the_way_is_planned_through_when_the_measured_one_cannot_be() {
        // coman-push pushed right with 12 N s at 4.4 s: after the touchdown no plan passes
        // through the measured state (its DCM is outside the robust rows just after it).
        // Without bisections the active plan goes on and the walk falls; with the default
        // two, the window is replanned through a state part of the way and the walk stops.
        let bisect = coman_push_with("", 4.4, 12.0, "right");
        assert_eq!(
            bisect.step_adjustment.touchdown_bisections, 2,
            "the default"
        );
        let bank = GeneratorSet::lc_kmp(&bisect).expect("skills");
        let kinds = |s: &safegait::walk::WalkSummary| -> Vec<String> {
            s.replan_events
                .iter()
                .filter(|e| e.kind.starts_with("after_touchdown"))
                .map(|e| e.kind.clone())
                .collect()
        };
        let res = walk_with(&bisect, &bank, Mode::ClosedLoop, false).expect("walk");
        let s = &res.summary;
        assert!(!s.fell && s.stopped, "{:?}", s.fall_reason);
        assert_eq!(
            kinds(s),
            ["after_touchdown_partial"],
            "{:?}",
            s.replan_events
        );
        assert!(s.violation_max_dense <= 1e-9);
        let exact_only = coman_push_with(
            "[step_adjustment]\ntouchdown_bisections = 0\n",
            4.4,
            12.0,
            "right",
        );
        let res = walk_with(&exact_only, &bank, Mode::ClosedLoop, false).expect("walk");
        assert!(res.summary.fell);
        assert_eq!(kinds(&res.summary), ["after_touchdown_refused"]);
    }

    #[test]
    fn a_replan_inside_the_step_that_would_fall_keeps_the_active_plan() {
        // coman-push pushed left with 8.75 N s on the tick of a cycle replan (4.0 s): open
        // loop survives it, and the replan inside the step one tick later would fall, so the
        // active plan goes on and the closed loop survives too (issue 20, item 3).
        let sc = coman_push_with("", 4.0, 8.75, "left");
        let bank = GeneratorSet::lc_kmp(&sc).expect("skills");
        let open = walk_with(&sc, &bank, Mode::OpenLoop, false).expect("walk");
        assert!(!open.summary.fell && open.summary.stopped);
        let closed = walk_with(&sc, &bank, Mode::ClosedLoop, false).expect("walk");
        let s = &closed.summary;
        assert!(!s.fell && s.stopped, "{:?}", s.fall_reason);
        assert!(
            s.replan_events.iter().any(|e| e.kind == "kept_plan"),
            "{:?}",
            s.replan_events
        );
        let a = s
            .step_adjustments
            .iter()
            .find(|a| a.trigger == "push_detected")
            .expect("the push is detected");
        assert!(a.adjusted.is_none(), "{a:?}");
        // The foothold stays where the scenario put it.
        let f = &sc.footholds[a.foothold];
        let used = s
            .plan_details
            .iter()
            .find(|p| p.cycle + 2 == a.foothold)
            .expect("the plan onto it");
        assert_eq!(used.footholds[2], f.position);
    }

    #[test]
    fn walks_without_a_push_are_the_same_with_and_without_the_feature() {
        for name in ["stairs", "stone"] {
            let sc = Scenario::resolve(name, &Overrides::default()).expect("scenario");
            let bank = GeneratorSet::lc_kmp(&sc).expect("skills");
            let mut off = sc.clone();
            off.step_adjustment.enabled = false;
            let a = walk_with(&sc, &bank, Mode::ClosedLoop, true).expect("walk");
            let b = walk_with(&off, &bank, Mode::ClosedLoop, true).expect("walk");
            assert!(a.summary.step_adjustments.is_empty(), "{name}: adjusted");
            assert_eq!(a.samples, b.samples, "{name}: trajectories differ");
            assert_eq!(a.summary.plans, b.summary.plans);
            for (p, q) in a.summary.plan_details.iter().zip(&b.summary.plan_details) {
                assert_eq!(p.footholds, q.footholds);
                assert_eq!(p.violation_max_dense, q.violation_max_dense);
            }
        }
    }

    #[test]
    fn regions_that_leave_no_capturable_foothold_give_a_reported_fall() {
        // Stepping regions: exactly the soles of the scenario's footholds, so there is
        // nowhere else to step.
        let base = stairs_with("");
        let r = &base.robot;
        let mut regions = String::new();
        for f in base.footholds.iter().skip(2) {
            let p = f.pos();
            let y = r.foot_y(f.side);
            regions.push_str(&format!(
                "[[stepping_regions]]\nx_m = [{}, {}]\ny_m = [{}, {}]\nz_m = {}\n",
                p.x + r.foot_x_m.min,
                p.x + r.foot_x_m.max,
                p.y + y.min,
                p.y + y.max,
                p.z
            ));
        }
        // 50 N s forward: on its own footholds the walk survives 44 N s (the replan after
        // the touchdown keeps the reference on the measured state) and falls from 46 N s.
        let push = PUSH_44.replace("44.0", "50.0");
        let sc = stairs_with(&format!("{push}\n{regions}"));
        assert_eq!(sc.step_adjustment.regions.len(), base.footholds.len() - 2);
        let bank = GeneratorSet::lc_kmp(&sc).expect("skills");
        let res = walk_with(&sc, &bank, Mode::ClosedLoop, false).expect("a walk, not an error");
        let s = &res.summary;
        assert!(s.fell, "nowhere to step: the push must fell the robot");
        assert!(s.fall_reason.as_deref().is_some_and(|r| !r.is_empty()));
        assert!(
            s.step_adjustments
                .iter()
                .any(|a| a.adjusted.is_none() && a.reason.contains("stepping regions")),
            "{:?}",
            s.step_adjustments
        );
    }

    #[test]
    fn bad_stepping_regions_are_refused_with_the_field() {
        let text = safegait::walk::scenario::builtin_text("stairs").expect("text");
        let bad =
            format!("{text}\n[[stepping_regions]]\nx_m = [1.0, 0.5]\ny_m = [-1, 1]\nz_m = 0\n");
        let e = Scenario::from_toml_str(&bad, Path::new("t.toml"), None, &Overrides::default())
            .expect_err("min > max");
        assert!(e.to_string().contains("stepping_regions[0].x_m"), "{e}");
        let off = format!("{text}\n[[stepping_regions]]\nx_m = [-5, 5]\ny_m = [-5, 5]\nz_m = 0\n");
        let e = Scenario::from_toml_str(&off, Path::new("t.toml"), None, &Overrides::default())
            .expect_err("the stairs are not on the floor region");
        assert!(e.to_string().contains("does not stand"), "{e}");
        for (line, field) in [
            ("max_plans = 0", "step_adjustment.max_plans"),
            ("step_times_s = [0.1]", "step_adjustment.step_times_s"),
            ("step_times_s = [0.6, 9.0]", "step_adjustment.step_times_s"),
            (
                "double_support_ratios = [0.7]",
                "step_adjustment.double_support_ratios",
            ),
        ] {
            // The scenario's own `[step_adjustment]` replaced by the bad one.
            let own = text.split("[step_adjustment]").next().unwrap_or(text);
            let bad = format!("{own}\n[step_adjustment]\n{line}\n");
            let e = Scenario::from_toml_str(&bad, Path::new("t.toml"), None, &Overrides::default())
                .expect_err(line);
            assert!(e.to_string().contains(field), "{line}: {e}");
        }
    }

    #[test]
    fn the_soonest_step_keeps_the_phase_clock_and_a_swing_no_faster_than_the_fastest_step() {
        // Closed forms of eq. (18) with the window starting at mid double support: a step of
        // duration T and double-support share r touches down at T (1 - r / 2), the swing
        // lifts off at T r / 2 and lasts T (1 - r).
        let sc = Scenario::resolve("stairs", &Overrides::default()).expect("scenario");
        let scheduled = sc.footholds[3].timing;
        let (t0, r) = (scheduled.step_time_s, scheduled.double_support_ratio);
        let td = |t: f64| t * (1.0 - 0.5 * r);
        let near =
            |a: (f64, f64), b: (f64, f64)| (a.0 - b.0).abs() < 1e-12 && (a.1 - b.1).abs() < 1e-12;
        let none = StepAdjustSettings::default();
        assert!(near(
            soonest_step(scheduled, &none, Some(0.1)),
            (td(t0), t0)
        ));
        let fast = StepAdjustSettings {
            step_times_s: vec![0.5, 0.4],
            ..StepAdjustSettings::default()
        };
        // A cycle replan starts a whole new step: the shortest one.
        assert!(near(soonest_step(scheduled, &fast, None), (td(0.4), 0.4)));
        // Inside the step the swing already lifted off at t0 r / 2; it may not last less
        // than the fastest single support offered, 0.4 (1 - r).
        let lift_off = 0.5 * r * t0;
        let fastest = 0.4 * (1.0 - r);
        let mut expected = (td(t0), t0);
        for t in [0.5, 0.4] {
            if td(t) - lift_off >= fastest - 1e-9 && td(t) > 0.1 + 0.002 && td(t) < expected.0 {
                expected = (td(t), t.min(expected.1));
            }
        }
        assert!(
            expected.0 < td(t0),
            "the 0.5 s step must be allowed on the stairs"
        );
        assert!(near(soonest_step(scheduled, &fast, Some(0.1)), expected));
        // A touchdown already due (two ticks) is not offered.
        let late = td(0.5) - 0.001;
        assert!(near(
            soonest_step(scheduled, &fast, Some(late)),
            (td(t0), t0)
        ));
    }

    /// coman-push with step times [0.5, 0.4] pushed backward with `impulse_ns` at
    /// `time_s`, walked in closed loop with samples: it must not fall, must stop and must
    /// violate no row.
    fn survived_with_step_times(
        time_s: f64,
        impulse_ns: f64,
    ) -> (Scenario, safegait::walk::WalkResult) {
        let sc = coman_push_with(
            "[step_adjustment]\nstep_times_s = [0.5, 0.4]\n",
            time_s,
            impulse_ns,
            "backward",
        );
        let bank = GeneratorSet::lc_kmp(&sc).expect("skills");
        let res = walk_with(&sc, &bank, Mode::ClosedLoop, true).expect("walk");
        let s = &res.summary;
        assert!(!s.fell && s.stopped, "{:?}", s.fall_reason);
        assert_eq!(s.violation_max_dense, 0.0);
        (sc, res)
    }

    /// The scheduled step duration of the window holding sample `at`, and the time left
    /// from `at` to its scheduled touchdown (`T (1 - r/2)` after the window's start, eq. 18).
    fn scheduled_step_at(
        sc: &Scenario,
        res: &safegait::walk::WalkResult,
        at: &safegait::walk::Sample,
    ) -> (f64, f64) {
        let p = res
            .plans
            .iter()
            .rev()
            .find(|p| p.cycle == at.cycle && p.start_s <= at.t)
            .expect("its plan");
        let timing = sc.footholds[p.cycle + 2].timing;
        let (tt, r) = (timing.step_time_s, timing.double_support_ratio);
        (tt, tt * (1.0 - 0.5 * r) - (at.t - p.start_s))
    }

    #[test]
    fn a_push_the_scheduled_step_cannot_capture_is_survived_with_a_shorter_step() {
        // coman-push pushed backward with 15.7 N s early in single support (4.12 s): with
        // the scheduled 0.8 s step the pushed state is outside the N-step viable region;
        // a 0.5 s step onto a foothold moved back captures it.
        let fixed = coman_push_with("", 4.12, 15.7, "backward");
        let bank = GeneratorSet::lc_kmp(&fixed).expect("skills");
        let without = walk_with(&fixed, &bank, Mode::ClosedLoop, false).expect("walk");
        assert!(
            without.summary.fell,
            "the scheduled step time cannot capture it"
        );
        let (sc, res) = survived_with_step_times(4.12, 15.7);
        let s = &res.summary;
        // Right after the push the DCM is behind Koolen's N-step reach with the time left
        // to the scheduled touchdown, `r_min + l_min sum_{i<N} e^{-w_lo (tau + i T)}`
        // (written out here, not the crate's region): a fall check that only knew the
        // scheduled step would have declared the fall on the tick of the push.
        let robot = &sc.robot;
        let at = res
            .samples
            .iter()
            .find(|x| x.t >= 4.12 - 1e-9)
            .expect("the sample at the push");
        assert_eq!(at.phase, "ss1", "a push in single support");
        let (tt, tau) = scheduled_step_at(&sc, &res, at);
        let w = robot.omega_per_s.min;
        let reach = robot.foot_x_m.min
            + (0..sc.sim.capture_steps)
                .map(|i| robot.step_length_m.min * (-w * (tau + i as f64 * tt)).exp())
                .sum::<f64>();
        assert!(
            at.dcm[0] - at.stance[0] < reach,
            "DCM {:?}, stance {:?}, scheduled reach {reach}",
            at.dcm,
            at.stance
        );
        let a = s
            .step_adjustments
            .iter()
            .find(|a| a.trigger == "push_detected")
            .expect("the push is detected");
        assert!(a.step_time_s < a.original_step_time_s, "{a:?}");
        let (adjusted, original) = (a.adjusted.expect("a foot moved"), a.original);
        assert!(adjusted[0] < original[0], "stepped back: {a:?}");
        // coman-push's own 6 N s push, which the scheduled step captures: the decision keeps
        // the scheduled step time and plans one foothold (no other step time is tried).
        let own = safegait::walk::scenario::builtin_text("coman-push").expect("text");
        let sc = Scenario::from_toml_str(own, Path::new("t.toml"), None, &Overrides::default())
            .expect("scenario");
        assert_eq!(sc.step_adjustment.step_times_s, vec![0.5, 0.4]);
        let bank = GeneratorSet::lc_kmp(&sc).expect("skills");
        let res = walk_with(&sc, &bank, Mode::ClosedLoop, false).expect("walk");
        let s = &res.summary;
        assert!(!s.fell && s.stopped, "{:?}", s.fall_reason);
        for a in &s.step_adjustments {
            assert_eq!(a.step_time_s, a.original_step_time_s, "{a:?}");
            assert_eq!(a.candidates, 1, "{a:?}");
        }
    }

    #[test]
    fn the_step_time_gate_asks_with_the_measured_omega() {
        // coman-push with its step times [0.5, 0.4], pushed backward with 15.655 N s at
        // 1.093 s. Right after the push the DCM is inside the 1-step region of the
        // scheduled 0.8 s step with the robot's lowest omega (eq. 10), and outside it with
        // the omega measured then: the decision, asking with the measured one, tries the
        // other step times, steps back with a 0.5 s step and the walk stops. (Asked with the
        // lowest omega it kept the 0.8 s step and fell at the touchdown.)
        let (sc, res) = survived_with_step_times(1.093, 15.655);
        let s = &res.summary;
        let a = s
            .step_adjustments
            .iter()
            .find(|a| a.trigger == "push_detected")
            .expect("the push is detected");
        assert_eq!(a.step_time_s, 0.5, "{a:?}");
        assert!(
            a.adjusted.expect("a foot moved")[0] < a.original[0],
            "{a:?}"
        );
        let at = res
            .samples
            .iter()
            .find(|x| (x.t - a.time_s).abs() < 5e-4)
            .expect("the sample of the decision");
        assert_eq!(at.phase, "ss1", "a push in single support");
        let (tt, tau) = scheduled_step_at(&sc, &res, at);
        assert_eq!(tt, 0.8);
        // The back edge of the 1-step region (the sole's back edge plus the longest
        // backward step shrunk by e^{-w tau}), written out here rather than taken from the
        // crate.
        let robot = &sc.robot;
        let back = |w: f64| robot.foot_x_m.min + robot.step_length_m.min * (-w * tau).exp();
        let x = at.dcm[0] - at.stance[0];
        assert!(
            x >= back(robot.omega_per_s.min),
            "inside with the lowest omega: {x} against {}",
            back(robot.omega_per_s.min)
        );
        assert!(
            x < back(at.omega),
            "outside with the measured omega {}: {x} against {}",
            at.omega,
            back(at.omega)
        );
    }

    /// The built-in coman-push (its brake and `[step_adjustment]` kept) with
    /// `double_support_ratios` replaced and its own push replaced by one of `impulse_ns`
    /// at 4.4 s toward `direction`.
    fn coman_push_ratios(ratios: &str, impulse_ns: f64, direction: &str) -> Scenario {
        let text = safegait::walk::scenario::builtin_text("coman-push").expect("text");
        let (head, tail) = text.split_at(text.find("[[push]]").expect("a push"));
        let tail = &tail[tail.find("[brake]").expect("a brake")..];
        let tail: String = tail
            .lines()
            .map(|l| match l.starts_with("double_support_ratios") {
                true => format!("double_support_ratios = {ratios}\n"),
                false => format!("{l}\n"),
            })
            .collect();
        let file = format!(
            "{head}[[push]]\ntime_s = 4.4\nimpulse_Ns = {impulse_ns}\ndirection = \"{direction}\"\n\n{tail}"
        );
        parse(&file)
    }

    #[test]
    fn a_push_toward_the_stance_foot_steps_beside_the_dcm_and_waits_in_a_longer_double_support() {
        // coman-push pushed left with 10.6 N s at 4.4 s, standing on the left foot: the DCM
        // lands 1 cm inside the left sole's outer edge, and the right foot cannot cross over
        // to take it. The decision puts the right foot beside the DCM at the narrowest
        // step; the cycle replan at 4.8 s gives the next step a longer double support, in
        // which the CoP carries the DCM over the right foot before the left one lifts.
        let sc = coman_push_ratios("[0.5]", 10.6, "left");
        assert_eq!(sc.step_adjustment.double_support_ratios, vec![0.5]);
        let bank = GeneratorSet::lc_kmp(&sc).expect("skills");
        let res = walk_with(&sc, &bank, Mode::ClosedLoop, true).expect("walk");
        let s = &res.summary;
        assert!(!s.fell && s.stopped, "{:?}", s.fall_reason);
        assert_eq!(s.violation_max_dense, 0.0);
        // The decision at the push: the right foot (window 5's `next`, foothold 7).
        let a = s
            .step_adjustments
            .iter()
            .find(|a| a.trigger == "push_detected" && a.foothold == 7)
            .expect("the push decision");
        let p = a.adjusted.expect("the foot moved");
        let at = res
            .samples
            .iter()
            .find(|x| (x.t - a.time_s).abs() < 5e-4)
            .expect("the sample of the decision");
        // Beside the DCM along x (the DCM is inside the sole in x, so it stays there as
        // predicted), at the narrowest step across from the left stance foot.
        let stance = sc.footholds[6].position;
        assert!(
            (p[0] - at.dcm[0]).abs() < 5e-3,
            "{p:?} against the DCM {:?}",
            at.dcm
        );
        let narrowest = stance[1]
            - sc.robot
                .step_width_right_m
                .max
                .abs()
                .min(sc.robot.step_width_right_m.min.abs());
        assert!(
            (p[1] - narrowest).abs() < 1e-9,
            "{p:?}, narrowest {narrowest}"
        );
        // A cycle decision lengthened the double support, and its plan verified.
        let longer = s
            .step_adjustments
            .iter()
            .find(|a| a.double_support_ratio == 0.5)
            .expect("a longer double support");
        assert_eq!(longer.original_double_support_ratio, 0.2);
        let plan = s
            .plan_details
            .iter()
            .rev()
            .find(|p| p.cycle == longer.cycle)
            .expect("its plan");
        assert_eq!(plan.violation_max_dense, 0.0);
        // Without the longer double support the same walk falls.
        let without = coman_push_ratios("[]", 10.6, "left");
        let res = walk_with(&without, &bank, Mode::ClosedLoop, false).expect("walk");
        assert!(res.summary.fell, "without a longer double support it falls");
    }

    #[test]
    fn the_offered_timings_follow_eq_18_and_inside_the_step_only_land_sooner() {
        use safegait::walk::StepTiming;
        use safegait::walk::step_adjust::offered_timings;
        let timing = |t: f64, r: f64| StepTiming {
            step_time_s: t,
            double_support_ratio: r,
        };
        let scheduled = timing(0.8, 0.2);
        let settings = StepAdjustSettings {
            step_times_s: vec![0.5, 0.4, 1.2],
            double_support_ratios: vec![0.4],
            ..StepAdjustSettings::default()
        };
        // Single support T (1 - r) (eq. 18); the fastest swing is the shortest one at the
        // scheduled ratio: 0.4 s x 0.8 = 0.32 s. With the ratio 0.4, 0.5 s and 0.4 s steps
        // would swing in 0.30 s and 0.24 s.
        let mut expected = vec![scheduled];
        expected.extend([0.5, 0.4, 1.2].map(|t| timing(t, 0.2)));
        for t in [0.8, 0.5, 0.4, 1.2] {
            if t * (1.0 - 0.4) >= 0.4 * (1.0 - 0.2) - 1e-12 {
                expected.push(timing(t, 0.4));
            }
        }
        assert_eq!(expected.len(), 6);
        assert_eq!(offered_timings(scheduled, &settings, None), expected);
        // Inside the step: touchdown T (1 - r / 2) after the window's start, the swing from
        // the scheduled lift-off 0.8 x 0.2 / 2 = 0.08 s. Only the shorter steps that land
        // sooner, two ticks ahead at least, with a swing no faster than 0.32 s: at 0.1 s the
        // 0.5 s step (lands at 0.45 s, swings 0.37 s); the 0.4 s step would swing 0.28 s,
        // the 1.2 s step lands later, and no other ratio is offered.
        assert_eq!(
            offered_timings(scheduled, &settings, Some(0.1)),
            vec![scheduled, timing(0.5, 0.2)]
        );
        assert_eq!(
            offered_timings(scheduled, &settings, Some(0.449)),
            vec![scheduled]
        );
        let near = |a: (f64, f64), b: (f64, f64)| (a.0 - b.0).abs() < 1e-12 && a.1 == b.1;
        assert!(near(
            soonest_step(scheduled, &settings, Some(0.1)),
            (0.45, 0.5)
        ));
        // A cycle replan starts a new step: the soonest is the 0.4 s step's 0.36 s.
        assert!(near(soonest_step(scheduled, &settings, None), (0.36, 0.4)));
    }

    #[test]
    fn a_target_across_the_narrowest_step_moves_beside_the_dcm_in_the_support_frame() {
        use safegait::walk::step_adjust::beside_stance;
        let sc = stairs_with("");
        let robot = &sc.robot;
        let mut footholds = sc.footholds.clone();
        let k = 2;
        for yaw in [0.0, 0.3, -0.4] {
            footholds[k + 1].yaw = yaw;
            let cur = footholds[k + 1];
            let c = Vector2::new(cur.position[0], cur.position[1]);
            // The support foot's axes, written out: along (cos, sin), across (-sin, cos).
            let (sn, cs) = f64::sin_cos(yaw);
            let world = |along: f64, across: f64| {
                c + Vector2::new(cs * along - sn * across, sn * along + cs * across)
            };
            // The swing foot lies on the other side: offsets of sign `side`.
            let side = if cur.side == Side::Left { -1.0 } else { 1.0 };
            let narrow = robot
                .step_width_right_m
                .min
                .abs()
                .min(robot.step_width_right_m.max.abs());
            let dcm = world(0.07, 0.02 * side);
            // Beyond the narrowest step toward the support foot: the swing foot would cross.
            let across = -0.03 * side;
            assert!(across * side < narrow);
            let t = beside_stance(robot, &footholds, k, world(0.2, across), dcm);
            let e = t - world(0.07, across);
            assert!(e.norm() < 1e-12, "yaw {yaw}: {t:?}");
            // A target the swing foot can reach is not changed.
            let fine = world(0.2, (narrow + 0.05) * side);
            assert!((beside_stance(robot, &footholds, k, fine, dcm) - fine).norm() < 1e-15);
        }
    }

    #[test]
    fn a_cycle_decision_whose_best_scoring_plan_falls_takes_one_the_simulation_survives() {
        // The stairs pushed left with 24.3 N s at 0.953 s, standing on the left foot: the
        // right foot goes beside the DCM. At the cycle replan (1.4 s) no plan starts at the
        // measured state; the best-scoring one (a 0.4 s step) falls, and the plan with the
        // longer double support, simulated next, stops.
        let push = "[[push]]\ntime_s = 0.953\nimpulse_Ns = 24.3\ndirection = \"left\"\n";
        let with = stairs_with(push);
        assert!(with.step_adjustment.choose_by_simulation, "on by default");
        let bank = GeneratorSet::lc_kmp(&with).expect("skills");
        let res = walk_with(&with, &bank, Mode::ClosedLoop, false).expect("walk");
        let s = &res.summary;
        assert!(!s.fell && s.stopped, "{:?}", s.fall_reason);
        assert_eq!(s.violation_max_dense, 0.0);
        let chosen = s
            .step_adjustments
            .iter()
            .find(|a| a.trigger == "cycle" && a.reason.contains("simulated"))
            .expect("a decision made by simulation");
        assert_eq!(chosen.double_support_ratio, 0.5, "{chosen:?}");
        // Without the simulation the same walk takes the best-scoring plan and falls.
        let text = format!(
            "{push}\n[step_adjustment]\nstep_times_s = [0.5, 0.4]\ndouble_support_ratios = [0.5]\nchoose_by_simulation = false\n"
        );
        let without = stairs_with(&text);
        let res = walk_with(&without, &bank, Mode::ClosedLoop, false).expect("walk");
        assert!(res.summary.fell, "without the simulation it falls");
        assert!(
            res.summary
                .step_adjustments
                .iter()
                .all(|a| !a.reason.contains("simulated"))
        );
    }
}

//! Tests of the baselines (`safegait::baselines`): every check is made on the returned
//! trajectory with the constraint definitions, never on the solver's own slack.
//!
//! All tests live in module `baselines` so that `cargo test -p safegait baselines` selects
//! them. Nothing here measures speed.

#[allow(clippy::needless_range_loop)]
mod baselines {
    use nalgebra::{Vector2, Vector3};
    use safegait::apps::compare::{CompareConfig, compare};
    use safegait::baselines::lmpc::{self, Lmpc, LmpcConfig};
    use safegait::baselines::lqr_dcm::{LqrDcm, riccati};
    use safegait::baselines::mpc::{QpSettings, RowStrategy};
    use safegait::baselines::nmpc::{self, Nmpc};
    use safegait::baselines::{MpcWeights, SampledTrajectory, evaluate};
    use safegait::constraints::{ConstraintSpec, Constraints};
    use safegait::learn::skill::{Formulation, Skill};
    use safegait::model::state::Eta;
    use safegait::plan::{Generator, LcKmp, PlanRequest, Trajectory};
    use safegait::{Robot, Task};

    const TASKS: [Task; 2] = [Task::Task1, Task::Task2];

    /// The baselines' regions are boxes along the world axes: a turned foothold is refused
    /// with an error naming the baseline, while the same request with headings 0 plans.
    #[test]
    fn baselines_refuse_turned_footholds_by_name() {
        use safegait::baselines::{Method, build_baseline};
        let (robot, req) = request(Task::Task1);
        let mut turned = req.clone();
        turned.footholds.yaw = [0.0, 0.0, 0.2];
        for m in [
            Method::LqrDcm,
            Method::NmpcSqp,
            Method::VanillaLmpc,
            Method::LmpcSafe,
        ] {
            let g = build_baseline(m, &robot).expect("baseline");
            assert!(g.plan(&req).is_ok(), "{m}: aligned request refused");
            let e = match g.plan(&turned) {
                Ok(_) => panic!("{m}: turned request planned"),
                Err(e) => e.to_string(),
            };
            assert!(e.contains(m.key()) && e.contains("heading"), "{m}: {e}");
            assert!(e.contains("next") && e.contains("11.46 deg"), "{m}: {e}");
        }
    }

    fn request(task: Task) -> (Robot, PlanRequest) {
        let robot = Robot::walker2();
        let f = task.footholds(&robot);
        (robot, PlanRequest::new(f))
    }

    /// Largest violation of `spec`'s rows at the sampling times `k dt`, `k = 1..n`,
    /// re-evaluated from the trajectory.
    fn sampled_violation(
        robot: &Robot,
        req: &PlanRequest,
        spec: ConstraintSpec,
        traj: &dyn Trajectory,
        dt: f64,
        n: usize,
    ) -> f64 {
        let cons = Constraints::new(robot, &req.footholds, spec);
        let mut worst: f64 = 0.0;
        for k in 1..=n {
            let t = k as f64 * dt;
            let e = traj.eval(t);
            for row in cons.rows(t) {
                worst = worst.max(row.violation(&e));
            }
        }
        worst
    }

    #[test]
    fn vanilla_lmpc_satisfies_its_own_constraints() {
        for task in TASKS {
            let (robot, req) = request(task);
            let g = Lmpc::vanilla(&robot).expect("lmpc");
            let s = g.solve(&req).expect("solve");
            let h = g.horizon();
            let v = sampled_violation(
                &robot,
                &req,
                lmpc::constraint_spec(),
                &s.trajectory,
                h.dt,
                h.n,
            );
            assert!(v < 1e-8, "{task:?}: violation {v}");
            let kkt = g.kkt(&s);
            assert!(kkt.max() < 1e-6, "{task:?}: {kkt:?}");
            // Starts at the task's first desired point (the state LC-KMP starts from).
            let d = safegait::plan::desired::desired_points(&robot, &req.footholds, None);
            let e0 = s.trajectory.eval(0.0);
            for i in 0..9 {
                assert!((e0[i] - d[0].eta[i]).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn constraints_bind_when_the_cop_is_not_centred() {
        // Without CoP centring the unconstrained optimum leaves the support: the rows must
        // enter the QP and still hold on the returned trajectory.
        let (robot, req) = request(Task::Task2);
        let cfg = LmpcConfig {
            weights: MpcWeights {
                cop: 0.0,
                ..MpcWeights::default()
            },
            ..LmpcConfig::vanilla()
        };
        let g = Lmpc::new(&robot, cfg).expect("lmpc");
        let s = g.solve(&req).expect("solve");
        assert!(!s.qp.active.is_empty(), "no row active");
        let h = g.horizon();
        let v = sampled_violation(
            &robot,
            &req,
            lmpc::constraint_spec(),
            &s.trajectory,
            h.dt,
            h.n,
        );
        assert!(v < 1e-8, "violation {v}");
        // Lazy row generation and all rows at once give the same optimum.
        let all = Lmpc::new(
            &robot,
            LmpcConfig {
                qp: QpSettings {
                    strategy: RowStrategy::All,
                    ..QpSettings::default()
                },
                ..g.config().clone()
            },
        )
        .expect("lmpc");
        let s2 = all.solve(&req).expect("solve");
        for (a, b) in s.qp.u.iter().zip(&s2.qp.u) {
            assert!((a - b).abs() < 1e-6, "{a} vs {b}");
        }
    }

    #[test]
    fn safe_lmpc_satisfies_its_constraints_and_ends_capturable() {
        for task in TASKS {
            let (robot, req) = request(task);
            let g = Lmpc::safe(&robot).expect("lmpc");
            let s = g.solve(&req).expect("solve");
            let h = g.horizon();
            let tr = &s.trajectory;
            let v = sampled_violation(&robot, &req, lmpc::constraint_spec(), tr, h.dt, h.n);
            assert!(v < 1e-8, "{task:?}: violation {v}");
            assert!(g.kkt(&s).max() < 1e-6);
            let end = 2.0 * robot.step_time_s;
            let e = tr.eval(end);
            // Exponential tail of [9]: ddc + omega_f dc = 0 on every axis.
            let wf = (robot.gravity_mps2 / robot.nominal_com_height_m).sqrt();
            assert_eq!(s.omega_final, Some(wf));
            for a in 0..3 {
                assert!((e[6 + a] + wf * e[3 + a]).abs() < 1e-8, "{task:?} axis {a}");
            }
            // The capture point for both omega extremes inside the next sole (eq. 22/26).
            let f = req.footholds;
            let (fx, fy) = (robot.foot_x_m, robot.foot_y(f.support.other()));
            for w in [robot.omega_per_s.min, robot.omega_per_s.max] {
                let xi = [e[0] + e[3] / w, e[1] + e[4] / w];
                assert!(xi[0] >= f.next.x + fx.min - 1e-8 && xi[0] <= f.next.x + fx.max + 1e-8);
                assert!(xi[1] >= f.next.y + fy.min - 1e-8 && xi[1] <= f.next.y + fy.max + 1e-8);
            }
            // Its height within the limits over the next foot.
            let zc = e[2] + e[5] / wf - f.next.z;
            assert!(robot.height_m.contains(zc, 1e-8), "{zc}");
            // Hence the judge finds it safe at the end of the horizon.
            let ev = evaluate(&robot, &f, tr);
            assert!(ev.safety.zero_step_capturable, "{task:?}: {:?}", ev.safety);
        }
    }

    #[test]
    fn nmpc_converges_and_satisfies_the_nonlinear_cop_constraint() {
        // Default weights (no CoP row active) and without CoP centring (nonlinear CoP rows
        // active at the solution, so the SQP has curvature to iterate on).
        for (task, cop) in [
            (Task::Task1, None),
            (Task::Task2, None),
            (Task::Task1, Some(0.0)),
            (Task::Task2, Some(0.0)),
        ] {
            let (robot, req) = request(task);
            let mut cfg = nmpc::NmpcConfig::default();
            if let Some(w) = cop {
                cfg.weights.cop = w;
            }
            let g = Nmpc::new(&robot, cfg).expect("nmpc");
            let s = g.solve(&req).expect("solve");
            assert!(s.iterations >= 1 && s.iterations < 50);
            let active_nl = s
                .last_qp
                .active
                .iter()
                .filter(|&&i| i < s.nonlinear_rows)
                .count();
            if cop.is_some() {
                assert!(active_nl > 0, "{task:?}: no nonlinear CoP row active");
            }
            let (qp, nl) = g.kkt(&req, &s).expect("kkt");
            assert!(qp.max() < 1e-6, "{task:?} final QP {qp:?}");
            assert!(nl.max() < 1e-6, "{task:?} nonlinear {nl:?}");
            // Re-evaluate the exact CoP of the variable-height pendulum at the samples.
            let f = req.footholds;
            let cons = Constraints::new(&robot, &f, ConstraintSpec::paper());
            let h = g.horizon();
            let gv = robot.gravity_mps2;
            let tr = &s.trajectory;
            for k in 1..=h.n {
                let t = k as f64 * h.dt;
                let e = tr.eval(t);
                assert!(gv + e[8] > 0.0);
                let zeta = (e[2] - cons.support_height(t)) / (gv + e[8]);
                let p = Vector2::new(e[0] - zeta * e[6], e[1] - zeta * e[7]);
                let out = cons.support_polygon(t).max_violation(p);
                assert!(out < 1e-8, "{task:?}: CoP outside by {out} at t={t}");
            }
            let v = sampled_violation(&robot, &req, nmpc::linear_spec(), tr, h.dt, h.n);
            assert!(v < 1e-8, "{task:?}: height {v}");
            // Terminal conditions (36), (41), (44).
            let e = tr.eval(2.0 * robot.step_time_s);
            let target = [f.next.x, f.next.y, f.next.z + robot.nominal_com_height_m];
            for a in 0..3 {
                assert!((e[a] - target[a]).abs() < 1e-8);
                assert!(e[3 + a].abs() < 1e-8 && e[6 + a].abs() < 1e-8);
            }
        }
    }

    #[test]
    fn riccati_recursion_matches_the_closed_form_scalar_case() {
        let (a, b, q, r) = (1.35f64, -0.35f64, 1e4, 400.0);
        // One stage: P_0 = q + a^2 P_1 r / (r + b^2 P_1) and K_0 = a b P_1 / (r + b^2 P_1).
        let (p, k) = riccati(&[a], &[b], q, r, 2e4);
        let p1 = 2e4;
        assert!((k[0] - a * b * p1 / (r + b * b * p1)).abs() < 1e-12);
        assert!((p[0] - (q + a * a * p1 * r / (r + b * b * p1))).abs() < 1e-8 * p[0]);
        // Long horizon: P_0 tends to the positive root of the scalar algebraic Riccati
        // equation b^2 P^2 + (r (1 - a^2) - q b^2) P - q r = 0.
        let n = 400;
        let (p, k) = riccati(&vec![a; n], &vec![b; n], q, r, q);
        let bb = r * (1.0 - a * a) - q * b * b;
        let p_inf = (-bb + (bb * bb + 4.0 * b * b * q * r).sqrt()) / (2.0 * b * b);
        assert!((p[0] - p_inf).abs() < 1e-9 * p_inf, "{} vs {p_inf}", p[0]);
        let k_inf = a * b * p_inf / (r + b * b * p_inf);
        assert!((k[0] - k_inf).abs() < 1e-9 * k_inf.abs());
        // The closed loop a - b K is stable.
        assert!((a - b * k_inf).abs() < 1.0);
    }

    #[test]
    fn lqr_dcm_omega_solves_the_riccati_equation_and_the_error_model_is_exact() {
        for task in TASKS {
            let (robot, req) = request(task);
            let g = LqrDcm::standard(&robot).expect("lqr");
            let s = g.solve(&req).expect("solve");
            let times = s.trajectory.times().to_vec();
            let h = times[1] - times[0];
            // d omega/dt = omega^2 - omega_0^2 (central differences, away from kinks).
            let mut worst: f64 = 0.0;
            for i in 1..times.len() - 1 {
                let d = (s.omega[i + 1] - s.omega[i - 1]) / (2.0 * h);
                let rhs = s.omega[i] * s.omega[i] - s.omega0[i] * s.omega0[i];
                worst = worst.max((d - rhs).abs());
            }
            assert!(worst < 0.05, "{task:?}: Riccati residual {worst}");
            if task == Task::Task1 {
                // Constant height: omega stays at the fixed point omega_0.
                for (w, w0) in s.omega.iter().zip(&s.omega0) {
                    assert!((w - w0).abs() < 1e-12);
                }
            }
            // The DCM of [30] on the simulated CoM minus the reference equals the discrete
            // error e_k of the LQR model.
            let samples = s.trajectory.samples();
            for (k, e) in s.errors.iter().enumerate() {
                let i = k * s.substeps;
                let c = &samples[i];
                for a in 0..2 {
                    let xi = c[a] + c[3 + a] / s.omega[i];
                    let err = xi - s.xi_ref[i][a];
                    assert!(
                        (err - e[a]).abs() < 1e-6,
                        "{task:?} k={k} axis {a}: {err} vs {}",
                        e[a]
                    );
                }
            }
            // The error is driven to (near) zero by the end.
            let last = s.errors[s.errors.len() - 1];
            assert!(last[0].abs() < 1e-3 && last[1].abs() < 1e-3, "{last:?}");
        }
    }

    /// The planner's own evaluation at 1 kHz (the report's CoP and DCM figures) against
    /// the judge's, for a plan whose CoP stays in the support polygon and for the paper's
    /// formulation, whose CoP leaves it (by about 0.1 m) and whose samples come from the
    /// verification scan rather than from the last row-generation scan.
    #[test]
    fn the_judge_reproduces_the_planners_cop_and_dcm_figures() {
        let robot = Robot::walker2();
        let demos = safegait::demos::default_walker2_set().expect("demos");
        for formulation in [Formulation::safegait(), Formulation::paper()] {
            let skill = Skill::builder(robot.clone())
                .demos(demos.clone())
                .formulation(formulation.clone())
                .learn()
                .expect("learn");
            for task in TASKS {
                let f = task.footholds(&robot);
                let plan = match skill.plan(&PlanRequest::new(f)) {
                    Ok(p) => p,
                    Err(safegait::plan::PlanError::Unsafe { plan, .. }) => *plan,
                    Err(e) => panic!("{task:?}: {e}"),
                };
                let rep = plan.report.clone();
                let got = evaluate(&robot, &f, &plan);
                let name = &formulation.name;
                assert!(
                    (got.cop_outside_support_max_m - rep.cop_outside_support_max_m).abs() < 1e-12,
                    "{name} {task:?}: {} vs {}",
                    got.cop_outside_support_max_m,
                    rep.cop_outside_support_max_m
                );
                if name == "paper" {
                    assert!(
                        rep.cop_outside_support_max_m > 0.05,
                        "{task:?}: nothing to test"
                    );
                }
                for a in 0..2 {
                    let (g, w) = (got.dcm_error_second_step_m, rep.dcm_error_second_step_m);
                    assert!((g.max[a] - w.max[a]).abs() < 1e-12, "{name} {task:?}");
                    assert!((g.mean[a] - w.mean[a]).abs() < 1e-12, "{name} {task:?}");
                }
            }
        }
    }

    #[test]
    fn the_judge_reproduces_the_planners_dcm_errors() {
        let robot = Robot::walker2();
        let demos = safegait::demos::default_walker2_set().expect("demos");
        let skill = Skill::builder(robot.clone())
            .demos(demos)
            .learn()
            .expect("learn");
        let lc = LcKmp::new(skill);
        for task in TASKS {
            let f = task.footholds(&robot);
            let plan = lc.skill().plan(&PlanRequest::new(f)).expect("plan");
            let want = plan.report.dcm_error_second_step_m;
            let got = evaluate(&robot, &f, &plan).dcm_error_second_step_m;
            for a in 0..2 {
                assert!((got.max[a] - want.max[a]).abs() < 1e-12, "{task:?}");
                assert!((got.mean[a] - want.mean[a]).abs() < 1e-12, "{task:?}");
            }
            let g = lc.plan(&PlanRequest::new(f)).expect("plan");
            assert_eq!(lc.name(), "lc-kmp");
            assert_eq!(g.footholds, f);
        }
    }

    /// A trajectory at rest at `p` over the whole plan.
    fn at_rest(robot: &Robot, p: Vector3<f64>) -> SampledTrajectory {
        let end = 2.0 * robot.step_time_s;
        let mut e = Eta::zeros();
        e[0] = p.x;
        e[1] = p.y;
        e[2] = p.z;
        SampledTrajectory::new(vec![0.0, end], vec![e, e])
    }

    #[test]
    fn the_safety_check_measures_the_dcm_outside_the_next_foot() {
        let robot = Robot::walker2();
        let f = Task::Task1.footholds(&robot);
        let z = f.next.z + robot.nominal_com_height_m;
        // At rest, the DCM is the CoM: 5 cm beyond the front of the next sole.
        let beyond = f.next.x + robot.foot_x_m.max + 0.05;
        let ev = evaluate(
            &robot,
            &f,
            &at_rest(&robot, Vector3::new(beyond, f.next.y, z)),
        );
        assert!(!ev.safety.zero_step_capturable);
        assert!((ev.safety.worst_violation_m - 0.05).abs() < 1e-12);
        assert_eq!(ev.safety.worst_axis, "x");
        // The DCM error is the distance to d^{i+1}, constant over the second step.
        let d = ev.dcm_error_second_step_m;
        let want = robot.foot_x_m.max + 0.05;
        assert!((d.max[0] - want).abs() < 1e-12 && (d.mean[0] - want).abs() < 1e-12);
        assert!(d.max[1].abs() < 1e-12);
        // At rest over the foothold: safe, with the margin to the nearest edge.
        let ev = evaluate(
            &robot,
            &f,
            &at_rest(&robot, Vector3::new(f.next.x, f.next.y, z)),
        );
        assert!(ev.safety.zero_step_capturable);
        assert!(
            (ev.safety.min_margin_m - 0.08).abs() < 1e-12,
            "{:?}",
            ev.safety
        );
    }

    #[test]
    fn left_support_mirrors_every_baseline() {
        let robot = Robot::walker2();
        let f = Task::Task2.footholds(&robot);
        let m = f.mirrored();
        let gens: Vec<Box<dyn Generator>> = vec![
            Box::new(Lmpc::vanilla(&robot).expect("lmpc")),
            Box::new(Lmpc::safe(&robot).expect("lmpc")),
            Box::new(Nmpc::standard(&robot).expect("nmpc")),
            Box::new(LqrDcm::standard(&robot).expect("lqr")),
        ];
        for g in &gens {
            let a = g.plan(&PlanRequest::new(f)).expect("plan");
            let b = g.plan(&PlanRequest::new(m)).expect("plan mirrored");
            for k in 0..=70 {
                let t = k as f64 * 0.02;
                let (ea, eb) = (a.trajectory.eval(t), b.trajectory.eval(t));
                for i in 0..9 {
                    let s = if i % 3 == 1 { -1.0 } else { 1.0 };
                    assert!((ea[i] - s * eb[i]).abs() < 1e-7, "{} t={t} i={i}", g.name());
                }
            }
        }
    }

    #[test]
    fn a_current_state_is_the_start_of_every_baseline() {
        let (robot, mut req) = request(Task::Task1);
        let mut s = safegait::plan::desired::desired_points(&robot, &req.footholds, None)[0].eta;
        s[4] += 0.05; // a lateral push
        req.initial_state = Some(s);
        let gens: Vec<Box<dyn Generator>> = vec![
            Box::new(Lmpc::safe(&robot).expect("lmpc")),
            Box::new(Nmpc::standard(&robot).expect("nmpc")),
            Box::new(LqrDcm::standard(&robot).expect("lqr")),
        ];
        for g in &gens {
            let p = g.plan(&req).expect("plan");
            let e0 = p.trajectory.eval(0.0);
            for i in 0..6 {
                assert!((e0[i] - s[i]).abs() < 1e-12, "{} i={i}", g.name());
            }
        }
        let mut bad = req.clone();
        bad.initial_state = Some(Eta::from_element(f64::NAN));
        assert!(Lmpc::vanilla(&robot).expect("lmpc").plan(&bad).is_err());
        let mut far = req;
        far.footholds.next.x += 1.0;
        assert!(LqrDcm::standard(&robot).expect("lqr").plan(&far).is_err());
    }

    #[test]
    fn compare_reports_every_method_under_its_name() {
        let cmp = compare(
            Task::Task1,
            &CompareConfig {
                runs: 1,
                ..CompareConfig::default()
            },
        )
        .expect("compare");
        let v = cmp.json();
        for key in ["lc_kmp", "vanilla_lmpc", "lmpc_safe", "nmpc_sqp", "lqr_dcm"] {
            let m = &v[key];
            assert!(m.is_object(), "{key} missing");
            assert!(m["error"].is_null(), "{key}: {}", m["error"]);
            assert!(m["safety"]["zero_step_capturable"].is_boolean());
            assert!(m["dcm_error_second_step_m"]["max"][1].is_number());
            assert!(m["time_ms"]["median"].is_number());
            assert!(m["time_ratio_to_lc_kmp"].is_number());
        }
        assert_eq!(v["lc_kmp"]["time_ratio_to_lc_kmp"], 1.0);
        assert_eq!(v["claims"].as_array().map(|c| c.len()), Some(3));
        let md = cmp.markdown();
        assert!(md.contains("| LMPC [9] | QP |"));
        let plots = cmp.plots().expect("plots");
        assert_eq!(plots.len(), 2);
        assert!(plots.iter().all(|(_, svg)| svg.starts_with("<svg")));
    }

    /// Sensitivity of the results to the MPC weights (not a check; run with
    /// `cargo test --release -p safegait baselines -- --ignored --nocapture`).
    #[test]
    #[ignore]
    fn weight_sensitivity_study() {
        let robot = Robot::walker2();
        println!(
            "| task | scaled weight | factor | vanilla safe (worst m) | LMPC [9] max x/y | NMPC max x/y |"
        );
        println!("|---|---|---|---|---|---|");
        for task in TASKS {
            let f = task.footholds(&robot);
            let req = PlanRequest::new(f);
            for which in ["velocity", "cop", "height", "jerk"] {
                for factor in [0.01, 0.1, 1.0, 10.0, 100.0] {
                    let mut w = MpcWeights::default();
                    match which {
                        "velocity" => w.velocity *= factor,
                        "cop" => w.cop *= factor,
                        "height" => w.height *= factor,
                        _ => w.jerk *= factor,
                    }
                    let van = Lmpc::new(
                        &robot,
                        LmpcConfig {
                            weights: w,
                            ..LmpcConfig::vanilla()
                        },
                    )
                    .map_err(|e| e.to_string())
                    .and_then(|g| g.plan(&req).map_err(|e| e.to_string()));
                    let saf = Lmpc::new(
                        &robot,
                        LmpcConfig {
                            weights: w,
                            ..LmpcConfig::safe()
                        },
                    )
                    .map_err(|e| e.to_string())
                    .and_then(|g| g.plan(&req).map_err(|e| e.to_string()));
                    let nm = Nmpc::new(
                        &robot,
                        nmpc::NmpcConfig {
                            weights: w,
                            ..Default::default()
                        },
                    )
                    .map_err(|e| e.to_string())
                    .and_then(|g| g.plan(&req).map_err(|e| e.to_string()));
                    let cell_safe = match &van {
                        Ok(p) => {
                            let e = evaluate(&robot, &f, p.trajectory.as_ref());
                            format!(
                                "{} ({:.4})",
                                e.safety.zero_step_capturable, e.safety.worst_violation_m
                            )
                        }
                        Err(e) => format!("failed: {e}"),
                    };
                    let cell_err = |r: &Result<safegait::plan::Generated, _>| match r {
                        Ok(p) => {
                            let e = evaluate(&robot, &f, p.trajectory.as_ref());
                            let d = e.dcm_error_second_step_m.max;
                            format!(
                                "{:.4}/{:.4}{}",
                                d[0],
                                d[1],
                                if e.safety.zero_step_capturable {
                                    ""
                                } else {
                                    " unsafe"
                                }
                            )
                        }
                        Err(e) => format!("failed: {e}"),
                    };
                    println!(
                        "| {} | {which} | {factor} | {cell_safe} | {} | {} |",
                        task.name(),
                        cell_err(&saf),
                        cell_err(&nm)
                    );
                }
            }
        }
    }
}

//! Tests of the VHIP simulation (`safegait::sim`) against independent computations: the LIP
//! closed form, its orbital energy, exact polynomial motion, exponential DCM convergence,
//! brute-force polygon distances and Koolen's N-step capture regions (and the library's
//! own `capture` module, written independently of the fall detector).
//! All tests live in module `sim` so that `cargo test sim` selects them.

mod sim {
    use nalgebra::{Vector2, Vector3};
    use safegait::capture::capture_region;
    use safegait::constraints::geometry::{Foot, Polygon};
    use safegait::model::robot::{Interval, Robot, Side};
    use safegait::model::state::Eta;
    use safegait::sim::controller::{Gains, Reference, control, project_onto_polygon};
    use safegait::sim::fall::{FallReason, StanceInfo, check_fall, viable_capture_region};
    use safegait::sim::vhip::{Vhip, VhipInput, VhipState};
    use safegait::util::rng::Rng;

    const G: f64 = 9.81;

    /// LIP closed form for one axis: position and velocity after t with constant omega and CoP.
    fn lip(c0: f64, v0: f64, p: f64, w: f64, t: f64) -> (f64, f64) {
        let (ch, sh) = ((w * t).cosh(), (w * t).sinh());
        (p + (c0 - p) * ch + v0 / w * sh, (c0 - p) * w * sh + v0 * ch)
    }

    fn lip_setup() -> (Vhip, VhipState, VhipInput, f64) {
        let vhip = Vhip { gravity: G };
        let s = VhipState {
            c: Vector3::new(0.03, -0.02, 0.61),
            dc: Vector3::new(0.2, 0.1, 0.0),
        };
        let u = VhipInput {
            cop: Vector2::new(0.01, -0.05),
            support_z: 0.0,
            acc_z: 0.0,
        };
        (vhip, s, u, (G / 0.61f64).sqrt())
    }

    /// Largest position/velocity error against the closed form after `n` steps of `h`.
    fn lip_error(h: f64, n: usize) -> f64 {
        let (vhip, mut s, u, w) = lip_setup();
        let s0 = s;
        for _ in 0..n {
            s = vhip.step(&s, &u, h);
        }
        let t = h * n as f64;
        let mut err: f64 = 0.0;
        for a in 0..2 {
            let (c, v) = lip(s0.c[a], s0.dc[a], u.cop[a], w, t);
            err = err.max((s.c[a] - c).abs()).max((s.dc[a] - v).abs());
        }
        err.max((s.c.z - 0.61).abs()).max(s.dc.z.abs())
    }

    #[test]
    fn integrator_matches_the_lip_closed_form_at_1_khz() {
        // One second at 1 kHz; the state grows by cosh(4) ~ 27, RK4's error is ~1e-11.
        let e = lip_error(1e-3, 1000);
        assert!(e < 1e-9, "error against the closed form {e:e}");
    }

    #[test]
    fn integrator_is_fourth_order() {
        // Halving the step divides the error by ~2^4 (large steps, far from round-off).
        let e1 = lip_error(0.04, 25);
        let e2 = lip_error(0.02, 50);
        let ratio = e1 / e2;
        assert!(
            (13.0..19.0).contains(&ratio),
            "error ratio {ratio} (e1 {e1:e}, e2 {e2:e})"
        );
    }

    #[test]
    fn lip_orbital_energy_is_conserved() {
        // E = dc^2 - omega^2 (c - p)^2 is invariant for a constant omega and CoP.
        let (vhip, mut s, u, w) = lip_setup();
        let energy =
            |s: &VhipState, a: usize| s.dc[a].powi(2) - w * w * (s.c[a] - u.cop[a]).powi(2);
        let e0 = [energy(&s, 0), energy(&s, 1)];
        for _ in 0..2000 {
            s = vhip.step(&s, &u, 1e-3);
        }
        for a in 0..2 {
            let scale = s.dc[a].powi(2);
            assert!(
                (energy(&s, a) - e0[a]).abs() < 1e-9 * scale.max(1.0),
                "axis {a}: {} vs {}",
                energy(&s, a),
                e0[a]
            );
        }
    }

    #[test]
    fn vertical_motion_with_constant_force_is_exact() {
        let vhip = Vhip { gravity: G };
        let mut s = VhipState {
            c: Vector3::new(0.0, 0.0, 0.6),
            dc: Vector3::new(0.0, 0.0, 0.05),
        };
        let u = VhipInput {
            cop: Vector2::zeros(),
            support_z: 0.0,
            acc_z: -0.3,
        };
        for _ in 0..500 {
            s = vhip.step(&s, &u, 1e-3);
        }
        let t = 0.5;
        assert!((s.c.z - (0.6 + 0.05 * t - 0.15 * t * t)).abs() < 1e-13);
        assert!((s.dc.z - (0.05 - 0.3 * t)).abs() < 1e-13);
    }

    #[test]
    fn varying_height_converges_to_a_fine_step_solution() {
        // With a vertical acceleration omega varies within the step; compare 1 ms against
        // 0.01 ms (no closed form): RK4 keeps the 1 ms error tiny.
        let vhip = Vhip { gravity: G };
        let s0 = VhipState {
            c: Vector3::new(0.05, 0.02, 0.62),
            dc: Vector3::new(0.3, -0.1, 0.1),
        };
        let u = VhipInput {
            cop: Vector2::new(0.0, 0.0),
            support_z: 0.05,
            acc_z: 1.5,
        };
        let run = |h: f64, n: usize| {
            let mut s = s0;
            for _ in 0..n {
                s = vhip.step(&s, &u, h);
            }
            s
        };
        let a = run(1e-3, 400);
        let b = run(1e-5, 40000);
        assert!(
            (a.c - b.c).norm() < 1e-10 && (a.dc - b.dc).norm() < 1e-9,
            "{:e}",
            (a.c - b.c).norm()
        );
    }

    fn wide_polygon() -> Polygon {
        Polygon::of_foot(&Foot {
            center: Vector3::zeros(),
            rect_x: Interval::new(-1.0, 1.0),
            rect_y: Interval::new(-1.0, 1.0),
            yaw: 0.0,
        })
    }

    #[test]
    fn on_the_plan_the_controller_commands_the_plans_cop() {
        let mut eta = Eta::zeros();
        eta[0] = 0.02;
        eta[1] = -0.03;
        eta[2] = 0.61;
        eta[3] = 0.3;
        eta[4] = 0.2;
        eta[6] = 0.8;
        eta[7] = -0.4;
        let w = (G / 0.61f64).sqrt();
        let dcm = Vector2::new(eta[0] + eta[3] / w, eta[1] + eta[4] / w);
        let cop = Vector2::new(eta[0] - eta[6] / (w * w), eta[1] - eta[7] / (w * w));
        let r = Reference {
            eta,
            dcm,
            cop,
            support_z: 0.0,
        };
        let s = VhipState {
            c: Vector3::new(eta[0], eta[1], eta[2]),
            dc: Vector3::new(eta[3], eta[4], eta[5]),
        };
        let cmd = control(&s, &r, &wide_polygon(), G, &Gains::default());
        assert!((cmd.input.cop - cop).norm() < 1e-14);
        assert!(cmd.input.acc_z.abs() < 1e-14);
        // and the VHIP then reproduces the plan's acceleration (eq. 7).
        let a = Vhip { gravity: G }.acceleration(&s, &cmd.input);
        assert!((a.x - eta[6]).abs() < 1e-12 && (a.y - eta[7]).abs() < 1e-12);
    }

    #[test]
    fn dcm_error_decays_exponentially_at_the_gain() {
        // Standing reference (xi_ref = p_ref = 0), constant height, unsaturated CoP: the
        // DCM error must follow e^{-k t} (Englsberger et al. 2015).
        let vhip = Vhip { gravity: G };
        let gains = Gains::default();
        let w = (G / 0.61f64).sqrt();
        let mut eta = Eta::zeros();
        eta[2] = 0.61;
        let r = Reference {
            eta,
            dcm: Vector2::zeros(),
            cop: Vector2::zeros(),
            support_z: 0.0,
        };
        let mut s = VhipState {
            c: Vector3::new(0.0, 0.0, 0.61),
            dc: Vector3::new(0.04, -0.02, 0.0),
        };
        let xi0 = Vector2::new(s.dc.x / w, s.dc.y / w);
        let poly = wide_polygon();
        let t_end = 0.5;
        for _ in 0..500 {
            let cmd = control(&s, &r, &poly, G, &gains);
            s = vhip.step(&s, &cmd.input, 1e-3);
        }
        let xi = Vector2::new(s.c.x + s.dc.x / w, s.c.y + s.dc.y / w);
        let expected = xi0 * (-gains.dcm_per_s * t_end).exp();
        // The zero-order hold delays the law by up to one tick: relative error O(k h, w h).
        assert!(
            (xi - expected).norm() < 0.005 * xi0.norm(),
            "{xi:?} vs {expected:?}"
        );
    }

    #[test]
    fn projection_is_the_closest_point_of_the_polygon() {
        let a = Foot {
            center: Vector3::new(0.0, 0.1, 0.0),
            rect_x: Interval::new(-0.11, 0.15),
            rect_y: Interval::new(-0.08, 0.08),
            yaw: 0.0,
        };
        let b = Foot {
            center: Vector3::new(0.2, -0.1, 0.0),
            ..a
        };
        let poly = Polygon::of_feet(&a, &b);
        // Dense samples of the boundary and of the interior.
        let n = poly.vertices.len();
        let mut boundary = Vec::new();
        for k in 0..n {
            let (p, q) = (poly.vertices[k], poly.vertices[(k + 1) % n]);
            for i in 0..=2000 {
                boundary.push(p + (q - p) * (i as f64 / 2000.0));
            }
        }
        let mut rng = Rng::new(7);
        for _ in 0..200 {
            let p = Vector2::new(rng.uniform() * 1.2 - 0.5, rng.uniform() * 1.0 - 0.5);
            let q = project_onto_polygon(&poly, p);
            assert!(poly.max_violation(q) < 1e-12, "projection outside");
            if poly.max_violation(p) <= 0.0 {
                assert_eq!(q, p);
                continue;
            }
            let brute = boundary
                .iter()
                .map(|b| (b - p).norm())
                .fold(f64::INFINITY, f64::min);
            let d = (q - p).norm();
            assert!(d <= brute + 1e-12 && d >= brute - 2e-4, "{d} vs {brute}");
        }
    }

    #[test]
    fn one_step_viable_region_matches_the_capture_module() {
        // With a single omega and one step the hull is the zero-step region united with
        // eq. (6) = capture::capture_region(N = 1).
        let foot = Interval::new(-0.11, 0.15);
        let l = Interval::new(-0.15, 0.35);
        let w = Interval::new(4.0, 4.0);
        for tau in [0.0, 0.1, 0.3, 0.56] {
            let v = viable_capture_region(foot, |_| l, w, 1, tau, 0.7);
            let c = capture_region(foot, l, w, 1, tau, 0.7);
            assert!((v.min - c.min.min(foot.min)).abs() < 1e-15);
            assert!((v.max - c.max.max(foot.max)).abs() < 1e-15);
        }
    }

    #[test]
    fn many_step_viable_region_is_koolens_geometric_series() {
        // d_inf = r + l e^{-w tau} / (1 - e^{-w T}) (Koolen et al. 2012, N -> infinity).
        let foot = Interval::new(-0.11, 0.15);
        let l = Interval::new(-0.15, 0.35);
        let (w, tau, tt) = (3.7, 0.2, 0.7);
        let v = viable_capture_region(foot, |_| l, Interval::new(w, w), 60, tau, tt);
        let k = (-w * tau).exp() / (1.0 - (-w * tt).exp());
        assert!((v.max - (0.15 + 0.35 * k)).abs() < 1e-12);
        assert!((v.min - (-0.11 - 0.15 * k)).abs() < 1e-12);
    }

    #[test]
    fn lateral_region_alternates_sides() {
        // Right stance: the first step goes to +y [0.18, 0.30], the second back to -y; the
        // hull's upper end is the one-step value and its lower end the sole (zero steps).
        let r = Robot::walker2();
        let w = Interval::new(4.0, 4.0);
        let ly = |i: usize| {
            if i.is_multiple_of(2) {
                r.step_width(Side::Right)
            } else {
                r.step_width(Side::Left)
            }
        };
        let v = viable_capture_region(r.foot_y(Side::Right), ly, w, 3, 0.3, 0.7);
        assert!((v.max - (0.08 + 0.30 * (-4.0f64 * 0.3).exp())).abs() < 1e-15);
        assert!((v.min - -0.08).abs() < 1e-15);
    }

    #[test]
    fn fall_detection() {
        let r = Robot::walker2();
        let foot = Foot {
            center: Vector3::new(0.5, -0.1, 0.0),
            rect_x: r.foot_x_m,
            rect_y: r.foot_y(Side::Right),
            yaw: 0.0,
        };
        let poly = Polygon::of_foot(&foot);
        let info = StanceInfo {
            support: &poly,
            contacts: vec![foot],
            stance: foot,
            stance_side: Side::Right,
            tau: 0.3,
            step_time: 0.7,
        };
        // Inside the sole: fine. Just beyond the largest reachable region: a fall.
        assert_eq!(
            check_fall(&r, &info, 3, 0.61, Some(Vector2::new(0.52, -0.1))),
            None
        );
        let reach = 0.15 + 0.35 * (-3.4f64 * 0.3).exp() / (1.0 - (-3.4f64 * 0.7).exp());
        assert_eq!(
            check_fall(
                &r,
                &info,
                40,
                0.61,
                Some(Vector2::new(0.5 + reach - 1e-6, -0.1))
            ),
            None
        );
        assert!(matches!(
            check_fall(
                &r,
                &info,
                40,
                0.61,
                Some(Vector2::new(0.5 + reach + 1e-6, -0.1))
            ),
            Some(FallReason::DcmOutsideCaptureRegion { .. })
        ));
        // Toward the stance side the swing foot cannot cross: only the sole counts.
        assert!(check_fall(&r, &info, 3, 0.61, Some(Vector2::new(0.5, -0.1 - 0.0801))).is_some());
        // Height limits (23).
        assert!(matches!(
            check_fall(&r, &info, 3, 0.49, Some(Vector2::new(0.5, -0.1))),
            Some(FallReason::HeightOutOfLimits { .. })
        ));
    }
}

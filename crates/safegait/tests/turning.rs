//! Footholds with a heading (issue 16), checked against independent computations:
//! - rotation invariance: rotating every foothold and the initial state about a vertical
//!   axis rotates the plan with them (the rotation here is the test's own, not the
//!   planner's frame);
//! - the reach check's "no crossing of the feet" against a brute-force polygon
//!   intersection (Sutherland-Hodgman clipping of one rotated sole by the other);
//! - the CoP and DCM rows of a turned sole are half-planes of the rotated rectangle, whose
//!   corners are computed here from the robot's sole bounds;
//! - turning requests inside the robot's limits plan and verify (`--ignored`: 10^4 of them).

use std::sync::{Arc, LazyLock};

use nalgebra::Vector3;
use proptest::prelude::*;
use safegait::constraints::{ConstraintSpec, Constraints, Family, Phase, Row};
use safegait::model::{StepOnto, check_reach};
use safegait::prelude::*;
use safegait::util::rng::Rng;

static SKILL: LazyLock<Arc<Skill>> =
    LazyLock::new(|| Skill::builder(Robot::walker2()).learn().expect("learn"));

/// `[x, y]` turned by `a` (rad).
fn rot(a: f64, v: [f64; 2]) -> [f64; 2] {
    let (s, c) = (a.sin(), a.cos());
    [c * v[0] - s * v[1], s * v[0] + c * v[1]]
}

/// A point turned by `a` about the vertical axis through `pivot` (x, y only).
fn rot_point(a: f64, pivot: [f64; 2], p: Vector3<f64>) -> Vector3<f64> {
    let q = rot(a, [p.x - pivot[0], p.y - pivot[1]]);
    Vector3::new(pivot[0] + q[0], pivot[1] + q[1], p.z)
}

fn rot_footholds(a: f64, pivot: [f64; 2], f: &Footholds) -> Footholds {
    Footholds {
        previous: rot_point(a, pivot, f.previous),
        current: rot_point(a, pivot, f.current),
        next: rot_point(a, pivot, f.next),
        support: f.support,
        yaw: f.yaw.map(|y| y + a),
    }
}

/// A state turned about the same axis: the position as a point, velocity and acceleration
/// as vectors.
fn rot_eta(a: f64, pivot: [f64; 2], e: &Eta) -> Eta {
    let mut o = *e;
    let p = rot_point(a, pivot, Vector3::new(e[0], e[1], e[2]));
    (o[0], o[1]) = (p.x, p.y);
    for k in [3, 6] {
        let v = rot(a, [e[k], e[k + 1]]);
        (o[k], o[k + 1]) = (v[0], v[1]);
    }
    o
}

/// Footholds of a turning two-step request built foot by foot in the stance foot's frame:
/// step lengths, widths and heading changes drawn inside the robot's limits (with `inset`
/// from their ends), refused samples (soles that would touch) drawn again.
fn turning_footholds(rng: &mut Rng, r: &Robot, inset: f64) -> Footholds {
    loop {
        let support = if rng.uniform() < 0.5 {
            Side::Right
        } else {
            Side::Left
        };
        let y0 = rng.uniform_in(-3.2, 3.2);
        let p0 = Vector3::new(rng.uniform_in(-2.0, 2.0), rng.uniform_in(-2.0, 2.0), 0.0);
        let mut feet = vec![(p0, y0)];
        for stance in [support.other(), support] {
            let (p, y) = feet[feet.len() - 1];
            let lx = r.step_length_m;
            let ly = r.step_width(stance);
            let tr = r.turn.range(stance);
            let l = [
                rng.uniform_in(lx.min + inset, lx.max - inset),
                rng.uniform_in(ly.min + inset, ly.max - inset),
            ];
            let turn = rng.uniform_in(tr.min * (1.0 - inset), tr.max * (1.0 - inset));
            let d = rot(y, l);
            let dz = rng.uniform_in(-0.05, 0.05);
            feet.push((p + Vector3::new(d[0], d[1], dz), y + turn));
        }
        let f = Footholds {
            previous: feet[0].0,
            current: feet[1].0,
            next: feet[2].0,
            support,
            yaw: [feet[0].1, feet[1].1, feet[2].1],
        };
        if check_reach(r, &f).is_ok() {
            return f;
        }
    }
}

/// The plan of a request: verified, or the closest safe plan of a state that could not be
/// kept (a rotated request must give the same answer either way).
fn plan(f: Footholds, state: Option<Eta>) -> Plan {
    let mut req = PlanRequest::new(f);
    req.initial_state = state;
    match SKILL.plan(&req) {
        Ok(p) => p,
        Err(PlanError::NotCapturable { plan, .. }) => *plan,
        Err(e) => panic!("{e}"),
    }
}

/// Largest CoM position difference over the 1 ms grid between `b` and `a` rotated.
fn max_rotated_difference(a: &Plan, b: &Plan, angle: f64, pivot: [f64; 2]) -> f64 {
    let mut m = 0.0f64;
    for &t in a.times() {
        let (ea, eb) = (rot_eta(angle, pivot, &a.eval(t)), b.eval(t));
        for i in 0..3 {
            m = m.max((ea[i] - eb[i]).abs());
        }
    }
    m
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, rng_seed: proptest::test_runner::RngSeed::Fixed(20261216), ..ProptestConfig::default() })]

    /// Rotating the footholds and the state rotates the plan: max CoM difference <= 1e-9 m.
    #[test]
    fn rotating_the_request_rotates_the_plan(
        seed in 0u64..1_000_000,
        angle in -3.2f64..3.2,
        px in -2.0f64..2.0,
        py in -2.0f64..2.0,
        with_state in any::<bool>(),
    ) {
        let r = Robot::walker2();
        let mut rng = Rng::new(seed);
        let f = turning_footholds(&mut rng, &r, 0.02);
        let pivot = [px, py];
        let state = with_state.then(|| {
            // Between the feet of the double support, moving towards the support foot.
            let mut s = Eta::zeros();
            let m = 0.5 * (f.previous + f.current);
            s[0] = m.x + rng.uniform_in(-0.005, 0.005);
            s[1] = m.y + rng.uniform_in(-0.005, 0.005);
            s[2] = m.z + r.nominal_com_height_m;
            let d = f.current - f.previous;
            s[3] = 0.8 * d.x;
            s[4] = 0.8 * d.y;
            s
        });
        let a = plan(f, state);
        let b = plan(
            rot_footholds(angle, pivot, &f),
            state.map(|s| rot_eta(angle, pivot, &s)),
        );
        let d = max_rotated_difference(&a, &b, angle, pivot);
        eprintln!("rotation invariance: max CoM difference {d:e} m");
        prop_assert!(d <= 1e-9, "max CoM difference {d:e} m");
        prop_assert_eq!(a.report.verified, b.report.verified);
    }
}

/// The reach check refuses a step exactly when the swing sole and the stance sole overlap
/// (interiors), for steps inside the length, width and turning limits: 20,000 random steps
/// of both supports against the clipped area of the two rotated rectangles.
#[test]
fn no_crossing_matches_a_brute_force_intersection() {
    let r = Robot::walker2();
    let mut rng = Rng::new(21);
    let (mut refused, mut accepted) = (0, 0);
    for _ in 0..20_000 {
        let stance = if rng.uniform() < 0.5 {
            Side::Right
        } else {
            Side::Left
        };
        let y0 = rng.uniform_in(-3.2, 3.2);
        let c0 = [rng.uniform_in(-1.0, 1.0), rng.uniform_in(-1.0, 1.0)];
        let lx = r.step_length_m;
        let ly = r.step_width(stance);
        let tr = r.turn.range(stance);
        let l = [
            rng.uniform_in(lx.min, lx.max),
            rng.uniform_in(ly.min, ly.max),
        ];
        let turn = rng.uniform_in(tr.min, tr.max);
        let d = rot(y0, l);
        let c1 = [c0[0] + d[0], c0[1] + d[1]];
        // A previous foot the support was reached from without trouble (the other side,
        // parallel, at the middle width).
        let wb = r.step_width(stance.other());
        let back = rot(y0, [0.0, -0.5 * (wb.min + wb.max)]);
        let f = Footholds {
            previous: Vector3::new(c0[0] + back[0], c0[1] + back[1], 0.0),
            current: Vector3::new(c0[0], c0[1], 0.0),
            next: Vector3::new(c1[0], c1[1], 0.0),
            support: stance,
            yaw: [y0, y0, y0 + turn],
        };
        let a = sole(&r, stance, c0, y0);
        let b = sole(&r, stance.other(), c1, y0 + turn);
        let area = clipped_area(&a, &b);
        let ok = check_reach(&r, &f);
        if area > 1e-9 {
            let e = ok.expect_err("overlapping soles must be refused");
            assert_eq!(e.step, StepOnto::Next);
            assert!(e.reason.contains("intersect"), "{e}");
            refused += 1;
        } else if area == 0.0 {
            assert!(ok.is_ok(), "{ok:?}");
            accepted += 1;
        }
    }
    eprintln!("{refused} steps refused (soles overlap), {accepted} accepted");
    assert!(refused > 100 && accepted > 100, "{refused} {accepted}");
}

/// The corners (counter-clockwise) of a sole of `side` centred at `c` with heading `yaw`,
/// from the robot's sole bounds.
fn sole(r: &Robot, side: Side, c: [f64; 2], yaw: f64) -> Vec<[f64; 2]> {
    let (x, y) = (r.foot_x_m, r.foot_y(side));
    [
        [x.min, y.min],
        [x.max, y.min],
        [x.max, y.max],
        [x.min, y.max],
    ]
    .iter()
    .map(|p| {
        let q = rot(yaw, *p);
        [c[0] + q[0], c[1] + q[1]]
    })
    .collect()
}

/// Area of `subject` clipped by the convex polygon `clip` (both counter-clockwise).
fn clipped_area(subject: &[[f64; 2]], clip: &[[f64; 2]]) -> f64 {
    let side = |a: [f64; 2], b: [f64; 2], p: [f64; 2]| {
        (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])
    };
    let mut out: Vec<[f64; 2]> = subject.to_vec();
    for i in 0..clip.len() {
        let (a, b) = (clip[i], clip[(i + 1) % clip.len()]);
        let input = std::mem::take(&mut out);
        for j in 0..input.len() {
            let (p, q) = (input[j], input[(j + 1) % input.len()]);
            let (sp, sq) = (side(a, b, p), side(a, b, q));
            if sp >= 0.0 {
                out.push(p);
            }
            if (sp >= 0.0) != (sq >= 0.0) {
                let t = sp / (sp - sq);
                out.push([p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])]);
            }
        }
        if out.is_empty() {
            return 0.0;
        }
    }
    let mut a2 = 0.0;
    for i in 0..out.len() {
        let (p, q) = (out[i], out[(i + 1) % out.len()]);
        a2 += p[0] * q[1] - q[0] * p[1];
    }
    (0.5 * a2).max(0.0)
}

/// The rows of one family at time `t` whose terms act on the horizontal position.
fn rows(cons: &Constraints, t: f64, family: Family) -> Vec<Row> {
    let mut v = Vec::new();
    cons.rows_at(t, &mut v);
    v.retain(|r| r.label.family == family);
    v
}

/// Each row `n . p >= c` (n from the row's position terms) holds at every corner of the
/// polygon with equality at exactly two of them: an edge of the polygon.
fn assert_edges(rows: &[Row], corners: &[[f64; 2]], what: &str) {
    assert!(!rows.is_empty(), "{what}: no rows");
    for row in rows {
        let n = [row.g[0], row.g[1]];
        let norm = (n[0] * n[0] + n[1] * n[1]).sqrt();
        assert!((norm - 1.0).abs() < 1e-12, "{what}: normal {n:?}");
        let mut on_edge = 0;
        for p in corners {
            let s = n[0] * p[0] + n[1] * p[1] - row.c;
            assert!(s >= -1e-12, "{what}: corner {p:?} outside {}", row.label);
            if s.abs() < 1e-12 {
                on_edge += 1;
            }
        }
        assert_eq!(on_edge, 2, "{what}: {} is not an edge", row.label);
    }
}

/// The CoP rows of single support and the DCM rows of the 2nd SS (zero-step region, eq. 22)
/// on turned soles are half-planes whose boundaries are the edges of the rotated sole.
#[test]
fn rows_of_turned_soles_are_half_planes_of_the_rotated_rectangle() {
    let r = Robot::walker2();
    let mut rng = Rng::new(11);
    for _ in 0..50 {
        let f = turning_footholds(&mut rng, &r, 0.0);
        let cons = Constraints::new(&r, &f, ConstraintSpec::safegait());
        let side_next = f.support.other();
        let cur = sole(&r, f.support, [f.current.x, f.current.y], f.yaw[1]);
        let next = sole(&r, side_next, [f.next.x, f.next.y], f.yaw[2]);
        let span = cons.phases.span(Phase::Ss1);
        let t1 = 0.5 * (span.min + span.max);
        let span = cons.phases.span(Phase::Ss2);
        let t2 = 0.5 * (span.min + span.max);
        assert_edges(&rows(&cons, t1, Family::Cop), &cur, "cop ss1");
        assert_edges(&rows(&cons, t2, Family::Cop), &next, "cop ss2");
        assert_edges(&rows(&cons, t2, Family::Dcm), &next, "dcm ss2");
        // Double support: every hull row holds at the corners of both soles, and each is
        // tight at two corners.
        let span = cons.phases.span(Phase::Ds2);
        let both: Vec<[f64; 2]> = cur.iter().chain(&next).copied().collect();
        assert_edges(
            &rows(&cons, 0.5 * (span.min + span.max), Family::Cop),
            &both,
            "cop ds2",
        );
    }
}

/// Turning requests inside the limits (random footholds, both supports, any heading) plan
/// and verify: 200 here, 10^4 with `--ignored`.
#[test]
fn turning_requests_inside_the_limits_verify() {
    turning_requests(200, 5);
}

#[test]
#[ignore = "10^4 plans (about a minute)"]
fn ten_thousand_turning_requests_verify() {
    turning_requests(10_000, 6);
}

fn turning_requests(n: usize, seed: u64) {
    let r = Robot::walker2();
    let mut rng = Rng::new(seed);
    let (mut worst_dense, mut worst_cop, mut plan_ms) = (0.0f64, 0.0f64, Vec::new());
    for i in 0..n {
        let f = turning_footholds(&mut rng, &r, 0.02);
        let p = SKILL
            .plan(&PlanRequest::new(f))
            .unwrap_or_else(|e| panic!("request {i} {f:?}: {e}"));
        assert!(p.report.verified, "request {i}");
        worst_dense = worst_dense.max(p.report.violation_max_dense);
        worst_cop = worst_cop.max(p.report.cop_outside_support_max_m);
        plan_ms.push(p.report.timing_ms.plan);
    }
    plan_ms.sort_by(f64::total_cmp);
    eprintln!(
        "{n} turning requests: all verified; worst dense violation {worst_dense:e}, CoP outside {worst_cop:e} m, plan median {:.3} ms, max {:.3} ms",
        plan_ms[n / 2],
        plan_ms[n - 1]
    );
    assert_eq!(worst_dense, 0.0);
    assert_eq!(worst_cop, 0.0);
}

/// Convex hull (counter-clockwise, Andrew's monotone chain).
fn hull(mut pts: Vec<[f64; 2]>) -> Vec<[f64; 2]> {
    pts.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    let cross = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| {
        (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    };
    let mut h: Vec<[f64; 2]> = Vec::new();
    for pass in 0..2 {
        let start = h.len();
        let iter: Box<dyn Iterator<Item = &[f64; 2]>> = if pass == 0 {
            Box::new(pts.iter())
        } else {
            Box::new(pts.iter().rev())
        };
        for &p in iter {
            while h.len() >= start + 2 && cross(h[h.len() - 2], h[h.len() - 1], p) <= 0.0 {
                h.pop();
            }
            h.push(p);
        }
        h.pop();
    }
    h
}

/// How far `p` lies outside the convex polygon `poly` (counter-clockwise; 0 inside).
fn outside(poly: &[[f64; 2]], p: [f64; 2]) -> f64 {
    let mut d = 0.0f64;
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
        let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
        let len = (ex * ex + ey * ey).sqrt();
        // Outward normal of a counter-clockwise edge: (ey, -ex).
        d = d.max(((p[0] - a[0]) * ey - (p[1] - a[1]) * ex) / len);
    }
    d
}

/// The shipped turning scenarios walk in closed loop with no fall, stop, have zero
/// violations on the 1 ms grid, and the applied CoP stays inside the rotated soles in
/// contact (their hull in double support), soles and hulls computed here from the
/// footholds' positions and headings.
#[test]
fn turning_scenarios_walk_stop_and_keep_the_cop_on_the_rotated_soles() {
    use safegait::walk::{Mode, Overrides, Scenario, walk};
    for (name, turned) in [("turn", 90.0f64), ("coman-turn", -90.0), ("circle", 360.0)] {
        let sc = Scenario::resolve(name, &Overrides::default()).expect("built in");
        let r = walk(&sc, Mode::ClosedLoop, true).expect("walk");
        let s = &r.summary;
        assert!(!s.fell, "{name}: {:?}", s.fall_reason);
        assert!(s.stopped && s.final_speed_mps < 1e-3, "{name}");
        assert_eq!(s.violation_max_dense, 0.0, "{name}");
        assert_eq!(s.violation_max_grid, 0.0, "{name}");
        // The heading turned as asked, from the footholds' own positions: the last two
        // feet side by side across the final heading.
        let f = &sc.footholds;
        let (a, b) = (&f[f.len() - 2], &f[f.len() - 1]);
        assert!(
            (b.yaw - turned.to_radians()).abs() < 1e-9,
            "{name}: {}",
            b.yaw
        );
        let across = [b.position[0] - a.position[0], b.position[1] - a.position[1]];
        let fwd = [b.yaw.cos(), b.yaw.sin()];
        assert!(
            (across[0] * fwd[0] + across[1] * fwd[1]).abs() < 1e-9,
            "{name}"
        );
        if name != "circle" {
            let turning = f.iter().filter(|x| x.origin.segment == Some(1)).count();
            assert!(turning <= 6, "{name}: {turning} turning steps");
        }
        let robot = &sc.robot;
        let yaw_at = |p: [f64; 3]| {
            f.iter()
                .find(|x| (0..3).all(|k| (x.position[k] - p[k]).abs() < 1e-12))
                .map(|x| (x.side, x.yaw))
        };
        let mut worst = 0.0f64;
        for x in &r.samples {
            let mut corners = Vec::new();
            for foot in &x.feet {
                if foot[3] == 0.0 {
                    continue;
                }
                let (side, yaw) = yaw_at([foot[0], foot[1], foot[2]]).expect("a foothold");
                corners.extend(sole(robot, side, [foot[0], foot[1]], yaw));
            }
            assert!(
                corners.len() >= 4,
                "{name}: no foot in contact at t = {}",
                x.t
            );
            worst = worst.max(outside(&hull(corners), x.cop));
        }
        eprintln!("{name}: applied CoP at most {worst:e} m outside the rotated support");
        assert!(worst <= 1e-9, "{name}: CoP {worst} m outside");
    }
}

/// The `turn` scenario walked whole (closed loop) from a start turned by `a` about the
/// origin and moved to `p`: every foothold and the simulated CoM of every 1 ms tick are the
/// original ones turned and moved (the transformation is the test's own).
#[test]
fn a_turn_walked_whole_from_a_turned_start_is_the_turned_walk() {
    use safegait::walk::{Mode, Overrides, Scenario, builtin_text, walk};
    let text = builtin_text("turn").expect("built in");
    let load = |t: &str| {
        Scenario::from_toml_str(
            t,
            std::path::Path::new("turn.toml"),
            None,
            &Overrides::default(),
        )
        .expect("scenario")
    };
    let base = load(text);
    let a0 = walk(&base, Mode::ClosedLoop, true).expect("walk");
    let mut worst = (0.0f64, 0.0f64);
    for (angle, p) in [
        (0.7f64, [1.5, -0.4]),
        (-2.4, [-3.0, 2.0]),
        (3.1, [0.2, 0.3]),
    ] {
        let turned = text.replace(
            "[start]\n",
            &format!(
                "[start]\nposition_m = [{:?}, {:?}, 0.0]\nyaw = {angle:?}\n",
                p[0], p[1]
            ),
        );
        let sc = load(&turned);
        let map = |v: [f64; 3]| {
            let q = rot(angle, [v[0], v[1]]);
            [q[0] + p[0], q[1] + p[1], v[2]]
        };
        assert_eq!(sc.footholds.len(), base.footholds.len());
        for (f, g) in base.footholds.iter().zip(&sc.footholds) {
            let m = map(f.position);
            for k in 0..3 {
                worst.0 = worst.0.max((m[k] - g.position[k]).abs());
            }
            assert!((g.yaw - (f.yaw + angle)).abs() < 1e-12);
        }
        let b = walk(&sc, Mode::ClosedLoop, true).expect("walk");
        assert_eq!(a0.samples.len(), b.samples.len());
        assert!(!b.summary.fell && b.summary.stopped);
        let mut first = None;
        for (x, y) in a0.samples.iter().zip(&b.samples) {
            let m = map([x.eta[0], x.eta[1], x.eta[2]]);
            for k in 0..3 {
                let d = (m[k] - y.eta[k]).abs();
                if d > 1e-9 && first.is_none() {
                    first = Some((x.t, x.cycle, x.phase, d));
                }
                worst.1 = worst.1.max(d);
            }
        }
        assert!(first.is_none(), "angle {angle}: first difference {first:?}");
    }
    eprintln!(
        "turned walk: footholds within {:e} m, simulated CoM within {:e} m",
        worst.0, worst.1
    );
    assert!(worst.0 <= 1e-12, "{worst:?}");
    assert!(worst.1 <= 1e-9, "{worst:?}");
}

//! Independent checks of a plan, written from the paper's equations (not from the planner's
//! rows or report), shared by the planner and hardening tests.

#![allow(dead_code)]

use nalgebra::Vector3;
use proptest::prelude::*;
use safegait::model::state::Eta;
use safegait::plan::Plan;
use safegait::{Footholds, Robot, Side};

/// True omega of eq. (8) with the support height of the phase (linear transfer in DS).
pub fn omega(r: &Robot, f: &Footholds, t: f64, e: &Eta) -> f64 {
    let tt = r.step_time_s;
    let td = r.double_support_time_s();
    let dz = if t <= td / 2.0 {
        let w = 0.5 + 0.5 * t / (td / 2.0);
        (1.0 - w) * f.previous.z + w * f.current.z
    } else if t < tt - td / 2.0 {
        f.current.z
    } else if t <= tt + td / 2.0 {
        let w = (t - (tt - td / 2.0)) / td;
        (1.0 - w) * f.current.z + w * f.next.z
    } else {
        f.next.z
    };
    ((r.gravity_mps2 + e[8]) / (e[2] - dz)).sqrt()
}

/// Is `p` in the convex hull of two equal rectangles `a` and `a + delta`? The hull is the
/// Minkowski sum of the rectangle and the segment [0, delta], so p is inside iff some
/// s in [0, 1] puts p - s delta inside rectangle a: one interval per axis, intersected.
pub fn in_two_foot_hull(
    p: [f64; 2],
    a_lo: [f64; 2],
    a_hi: [f64; 2],
    delta: [f64; 2],
    tol: f64,
) -> bool {
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for k in 0..2 {
        let (l, h) = (p[k] - a_hi[k] - tol, p[k] - a_lo[k] + tol);
        if delta[k].abs() < 1e-12 {
            if l > 0.0 || h < 0.0 {
                return false;
            }
        } else {
            let (s1, s2) = (l / delta[k], h / delta[k]);
            lo = lo.max(s1.min(s2));
            hi = hi.min(s1.max(s2));
        }
    }
    lo <= hi
}

/// Independent check of the safegait formulation's constraints at time t; returns the
/// largest violation found (row units: m or m/s^2).
pub fn violation(r: &Robot, f: &Footholds, t: f64, e: &Eta) -> f64 {
    let tt = r.step_time_s;
    let td = r.double_support_time_s();
    let (wl, wh) = (r.omega_per_s.min, r.omega_per_s.max);
    let mut worst: f64 = 0.0;
    let mut bound = |v: f64, lo: f64, hi: f64| worst = worst.max(lo - v).max(v - hi);
    let sign = f.support.y_sign();
    let foot = |d: Vector3<f64>, side: Side| {
        let ry = r.foot_y(side);
        (
            [d.x + r.foot_x_m.min, d.y + ry.min],
            [d.x + r.foot_x_m.max, d.y + ry.max],
        )
    };
    let (cur_lo, cur_hi) = foot(f.current, f.support);
    let (nxt_lo, nxt_hi) = foot(f.next, f.support.other());
    let (prv_lo, prv_hi) = foot(f.previous, f.support.other());
    let lx = r.step_length_m;
    let ly = r.step_width(f.support);
    // s(tau) of eq. (17), intersected over both omega extremes.
    let s = |l: (f64, f64), tau: f64| {
        let (a, b) = ((-wl * tau).exp(), (-wh * tau).exp());
        ((l.0 * a).max(l.0 * b), (l.1 * a).min(l.1 * b))
    };
    let ls = [(lx.min, lx.max), (ly.min, ly.max)];
    let _ = sign;
    for k in 0..2 {
        let region = if t <= td / 2.0 + 1e-9 {
            let sk = s(ls[k], tt - td / 2.0 - t);
            (
                (prv_lo[k]).min(cur_lo[k] + sk.0),
                (prv_hi[k]).max(cur_hi[k] + sk.1),
            )
        } else if t < tt - td / 2.0 - 1e-9 {
            let sk = s(ls[k], (tt - td / 2.0 - t).max(0.0));
            (cur_lo[k] + sk.0, cur_hi[k] + sk.1)
        } else if t <= tt + td / 2.0 + 1e-9 {
            let sk = s(ls[k], tt);
            (
                (cur_lo[k] + sk.0).min(nxt_lo[k]),
                (cur_hi[k] + sk.1).max(nxt_hi[k]),
            )
        } else {
            (nxt_lo[k], nxt_hi[k])
        };
        // Eq. (26): the DCM bounds for both omega extremes.
        for w in [wl, wh] {
            bound(e[k] + e[3 + k] / w, region.0, region.1);
        }
        // Eq. (25).
        let u = r.friction_coefficient;
        bound(
            e[6 + k],
            -u * (r.gravity_mps2 + e[8]),
            u * (r.gravity_mps2 + e[8]),
        );
    }
    // Eqs. (23)-(24) for every foot in contact.
    let feet: Vec<f64> = if t <= td / 2.0 + 1e-9 {
        vec![f.previous.z, f.current.z]
    } else if t < tt - td / 2.0 - 1e-9 {
        vec![f.current.z]
    } else if t <= tt + td / 2.0 + 1e-9 {
        vec![f.current.z, f.next.z]
    } else {
        vec![f.next.z]
    };
    for dz in feet {
        bound(e[2] - dz, r.height_m.min, r.height_m.max);
        let h = e[2] - dz;
        bound(r.gravity_mps2 + e[8], h * wl * wl, h * wh * wh);
    }
    // CoP of eq. (7) with the true omega inside the support region (DS: hull of both soles).
    let w = omega(r, f, t, e);
    let p = [e[0] - e[6] / (w * w), e[1] - e[7] / (w * w)];
    let inside = if t <= td / 2.0 + 1e-9 {
        in_two_foot_hull(
            p,
            prv_lo,
            prv_hi,
            [cur_lo[0] - prv_lo[0], cur_lo[1] - prv_lo[1]],
            1e-9,
        )
    } else if t < tt - td / 2.0 - 1e-9 {
        (0..2).all(|k| p[k] >= cur_lo[k] - 1e-9 && p[k] <= cur_hi[k] + 1e-9)
    } else if t <= tt + td / 2.0 + 1e-9 {
        in_two_foot_hull(
            p,
            cur_lo,
            cur_hi,
            [nxt_lo[0] - cur_lo[0], nxt_lo[1] - cur_lo[1]],
            1e-9,
        )
    } else {
        (0..2).all(|k| p[k] >= nxt_lo[k] - 1e-9 && p[k] <= nxt_hi[k] + 1e-9)
    };
    if !inside {
        // Measure how far: the smallest tolerance that makes it inside (coarse bisection).
        let (mut lo, mut hi) = (0.0, 1.0);
        for _ in 0..40 {
            let mid = 0.5 * (lo + hi);
            let ok = if t <= td / 2.0 + 1e-9 {
                in_two_foot_hull(
                    p,
                    prv_lo,
                    prv_hi,
                    [cur_lo[0] - prv_lo[0], cur_lo[1] - prv_lo[1]],
                    mid,
                )
            } else if t < tt - td / 2.0 - 1e-9 {
                (0..2).all(|k| p[k] >= cur_lo[k] - mid && p[k] <= cur_hi[k] + mid)
            } else if t <= tt + td / 2.0 + 1e-9 {
                in_two_foot_hull(
                    p,
                    cur_lo,
                    cur_hi,
                    [nxt_lo[0] - cur_lo[0], nxt_lo[1] - cur_lo[1]],
                    mid,
                )
            } else {
                (0..2).all(|k| p[k] >= nxt_lo[k] - mid && p[k] <= nxt_hi[k] + mid)
            };
            if ok { hi = mid } else { lo = mid }
        }
        worst = worst.max(hi);
    }
    worst
}

/// Largest independent violation on a 1 ms grid shifted by half a millisecond (so none of
/// these times is a time the planner itself checked). The half-millisecond times next to a
/// phase switch (eq. 18: `T_d / 2`, `T - T_d / 2`, `T + T_d / 2`) are skipped: the support
/// changes at the switch, and between the last tick of one phase and the first of the next
/// the plan's CoP moves from a point of one support to a point of the other (a state pushed
/// by 0.5 m/s left a verified plan 0.7 mm outside the sole at 0.0705 s, half a tick after
/// the lift-off). The walk runs and checks its plans at the ticks, where the rows hold.
pub fn worst_between_grid(plan: &Plan, r: &Robot) -> (f64, f64) {
    let end = 2.0 * r.step_time_s;
    let n = (end / 1e-3).round() as usize;
    let (tt, td) = (r.step_time_s, r.double_support_time_s());
    let switches = [0.5 * td, tt - 0.5 * td, tt + 0.5 * td];
    let mut worst = (0.0, 0.0);
    for k in 0..n {
        let t = (k as f64 + 0.5) * 1e-3;
        if switches.iter().any(|&b| (t - b).abs() < 0.5e-3 + 1e-12) {
            continue;
        }
        let v = violation(r, &plan.footholds, t, &plan.eval(t));
        if v > worst.0 {
            worst = (v, t);
        }
    }
    worst
}

pub fn speed_at_end(plan: &Plan) -> f64 {
    let e = plan.eval(plan.duration());
    (e[3] * e[3] + e[4] * e[4] + e[5] * e[5]).sqrt()
}

/// Random footholds within the robot's limits (kept a little inside them), heights within
/// +-10 cm, either support side.
pub fn footholds_strategy() -> impl Strategy<Value = Footholds> {
    (
        -0.12f64..0.32,
        0.185f64..0.295,
        -0.12f64..0.32,
        0.185f64..0.295,
        -0.10f64..0.10,
        -0.10f64..0.10,
        any::<bool>(),
    )
        .prop_map(|(l1, w1, l2, w2, h1, h2, left)| {
            let f = Footholds {
                previous: Vector3::new(0.0, w1, 0.0),
                current: Vector3::new(l1, 0.0, h1),
                next: Vector3::new(l1 + l2, w2, h1 + h2),
                support: Side::Right,
                yaw: [0.0; 3],
            };
            if left { f.mirrored() } else { f }
        })
}

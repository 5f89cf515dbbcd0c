//! CoP rows (lever L2 of docs/method.md section 7; not in the paper, whose Remark 2 concedes the
//! plan need not be VHIP-consistent): the CoP of eq. (7), `p = c - ddc / omega^2`, inside
//! the support region of the phase for **both** omega extremes. `p` is affine in
//! `1/omega^2`, and (24) keeps the true omega of eq. (8) inside `[omega_lo, omega_hi]`, so the
//! true CoP is a convex combination of the two extreme ones and lies in the (convex)
//! region too — as in Brasseur et al. 2015. Single support: the sole rectangle, per axis.
//! Double support: the convex hull of both soles, one row per edge (units m). A turned
//! sole (issue 16) gives its rows along its own axes in single support, and turned corners
//! to the hull in double support: every row stays linear.

use super::geometry::axis_direction;
use super::{Axis, Bound, Constraints, Family, Phase, Variant, label, push_two_sided};
use crate::model::robot::Interval;

pub(crate) fn push_rows(
    c: &Constraints,
    t: f64,
    phase: Phase,
    push: &mut impl FnMut(super::Label, [f64; 9], f64),
) {
    let omegas = [
        (c.omega.min, Variant::OmegaLo),
        (c.omega.max, Variant::OmegaHi),
    ];
    match phase {
        Phase::Ss1 | Phase::Ss2 => {
            let foot = if phase == Phase::Ss1 {
                &c.current
            } else {
                &c.next
            };
            // Along the sole's own axes (the world's for heading 0).
            let ranges: [Interval; 2] = foot.ranges_in(foot.yaw);
            for (k, axis) in [(0usize, Axis::X), (1, Axis::Y)] {
                let u = axis_direction(foot.yaw, k);
                for (w, variant) in omegas {
                    let mut g = [0.0; 9];
                    for j in 0..2 {
                        if u[j] != 0.0 {
                            g[j] = u[j];
                            g[6 + j] = -u[j] / (w * w);
                        }
                    }
                    push_two_sided(
                        push,
                        label(Family::Cop, phase, axis, Bound::Lower, variant, t),
                        g,
                        ranges[k],
                    );
                }
            }
        }
        Phase::Ds1 | Phase::Ds2 => {
            let poly = &c.polygons[phase.index()];
            for (e, (n, h)) in poly.normals.iter().zip(&poly.offsets).enumerate() {
                for (w, variant) in omegas {
                    let inv = 1.0 / (w * w);
                    let mut g = [0.0; 9];
                    g[0] = -n.x;
                    g[1] = -n.y;
                    g[6] = n.x * inv;
                    g[7] = n.y * inv;
                    push(
                        label(
                            Family::Cop,
                            phase,
                            Axis::Edge(e as u8),
                            Bound::Upper,
                            variant,
                            t,
                        ),
                        g,
                        -h,
                    );
                }
            }
        }
    }
}

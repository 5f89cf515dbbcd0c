//! Vertical rows: height limits (23) and omega viability (24), imposed for every foot in
//! contact (in double support `d_z` is ambiguous; requiring both feet is the conservative
//! intersection, docs/method.md section 4).

use super::{Axis, Bound, Constraints, Family, Phase, Variant, label};
use crate::model::robot::Interval;

/// `z_lo + d_z <= c_z <= z_hi + d_z` (eq. 23) for each foot in contact.
pub(crate) fn push_height_rows(
    c: &Constraints,
    t: f64,
    phase: Phase,
    push: &mut impl FnMut(super::Label, [f64; 9], f64),
) {
    for (id, foot) in c.feet_in_contact(phase) {
        let mut g = [0.0; 9];
        g[2] = 1.0;
        let range = Interval::new(c.height.min + foot.center.z, c.height.max + foot.center.z);
        super::push_two_sided(
            push,
            label(
                Family::Vertical,
                phase,
                Axis::Z,
                Bound::Lower,
                Variant::Foot(id),
                t,
            ),
            g,
            range,
        );
    }
}

/// `(c_z - d_z) omega_lo^2 <= g + ddc_z <= (c_z - d_z) omega_hi^2` (eq. 24) for each foot in
/// contact, as `ddc_z - omega_lo^2 c_z >= -g - omega_lo^2 d_z` and
/// `omega_hi^2 c_z - ddc_z >= g + omega_hi^2 d_z` (units m/s^2).
pub(crate) fn push_omega_rows(
    c: &Constraints,
    t: f64,
    phase: Phase,
    push: &mut impl FnMut(super::Label, [f64; 9], f64),
) {
    let (wl2, wh2) = (c.omega.min * c.omega.min, c.omega.max * c.omega.max);
    for (id, foot) in c.feet_in_contact(phase) {
        let dz = foot.center.z;
        let mut g = [0.0; 9];
        g[8] = 1.0;
        g[2] = -wl2;
        push(
            label(
                Family::Omega,
                phase,
                Axis::Z,
                Bound::Lower,
                Variant::Foot(id),
                t,
            ),
            g,
            -c.gravity - wl2 * dz,
        );
        let mut g = [0.0; 9];
        g[8] = -1.0;
        g[2] = wh2;
        push(
            label(
                Family::Omega,
                phase,
                Axis::Z,
                Bound::Upper,
                Variant::Foot(id),
                t,
            ),
            g,
            c.gravity + wh2 * dz,
        );
    }
}

//! DCM capture-region rows: eqs. (19)-(22) per phase, linearised for a varying height by
//! bounding the true DCM `xi = c + dc/omega` (eq. 9) between its values at the omega
//! extremes (eq. 11) and requiring both inside the region (eq. 26-28).
//!
//! **Headings (issue 16).** Each phase's region is a rectangle in the frame of the foot
//! that defines it ([`region_yaw`]): the support foot `d^i` in the 1st DS, 1st SS and 2nd
//! DS (the one-step region of eq. 17 is built in the support foot's frame, where the step
//! limits are), the next foot `d^{i+1}` in the 2nd SS (its sole: the zero-step region).
//! The union of eqs. (19) and (21) is taken, as in the paper, as the interval hull per
//! axis, here per axis of the support foot's frame (a turned sole enters with its bounding
//! box in that frame). The rows are those intervals as half-planes of the world (or
//! canonical) frame, `u . xi >= lo` and `-u . xi >= -hi` with `u` the unit vector of the
//! axis: still linear, and the same rows as before for every heading 0.

use super::geometry::{Foot, axis_direction};
use super::{
    Axis, Bound, Constraints, Family, OneStepTiming, Phase, Variant, label, push_two_sided,
};
use crate::capture::step_offsets;
use crate::model::robot::Interval;

/// Time until the swing foot touches down, as used in the one-step offsets of the first
/// step: the paper's `T` (eq. 17) or the time actually left (lever L1).
pub fn one_step_tau(c: &Constraints, t: f64) -> f64 {
    match c.spec.one_step_timing {
        OneStepTiming::StepDuration => c.phases.step_time,
        OneStepTiming::TimeToTouchdown => (c.phases.touchdown() - t).max(0.0),
    }
}

/// The one-step offsets `[s_lo, s_hi]` (x, y) of the first step at time t: eq. (17) with
/// the timing of the formulation. They depend on the robot and t only, not on the
/// footholds, so a skill tabulates them once per grid time.
pub fn first_step_offsets(c: &Constraints, t: f64) -> [Interval; 2] {
    let tau = one_step_tau(c, t);
    let (n, tt) = (c.spec.capture_steps, c.phases.step_time);
    [
        step_offsets(c.step_x, c.omega, n, tau, tt),
        step_offsets(c.step_y, c.omega, n, tau, tt),
    ]
}

/// The offsets of the 2nd DS (eq. 21): the paper's `T` in every formulation — the swing
/// foot is down, so the region must not grow to the whole step range (docs/method.md section 7, lever L1).
pub fn second_ds_offsets(c: &Constraints) -> [Interval; 2] {
    let (n, tt) = (c.spec.capture_steps, c.phases.step_time);
    [
        step_offsets(c.step_x, c.omega, n, tt, tt),
        step_offsets(c.step_y, c.omega, n, tt, tt),
    ]
}

/// The DCM region (x, y) of the next plan at its `t = 0`, for a plan that a plan with timing
/// `next` continues at `T`: eq. (19) of the plan on `current`, `next` and the foothold after,
/// i.e. the zero-step region of `current` joined with the one-step region of `next`, with the
/// step limits of `next`'s side (the support side changes) and the offsets of the next
/// step's timing (`tau = T' - T_d'/2` with lever L1, `T'` as written; the same `N`). It
/// depends on `current`, `next` and that timing only, so the plan can keep it at `T`.
pub fn next_start_region(c: &Constraints, next: &crate::model::StepTiming) -> [Interval; 2] {
    let tt = next.step_time_s;
    let td = next.double_support_ratio * tt;
    let tau = match c.spec.one_step_timing {
        OneStepTiming::StepDuration => tt,
        OneStepTiming::TimeToTouchdown => (tt - td / 2.0).max(0.0),
    };
    let n = c.spec.capture_steps;
    let s = [
        step_offsets(c.step_x, c.omega, n, tau, tt),
        step_offsets(c.step_y.mirrored(), c.omega, n, tau, tt),
    ];
    let ranges = [
        (c.current.x_range(), c.next.x_range()),
        (c.current.y_range(), c.next.y_range()),
    ];
    std::array::from_fn(|a| {
        let (zero, next) = ranges[a];
        Interval::new(
            zero.min.min(next.min + s[a].min),
            zero.max.max(next.max + s[a].max),
        )
    })
}

/// The capture region of the DCM along `axis` (0 = x, 1 = y) at time t in `phase`:
/// eqs. (19) 1st DS, (20) 1st SS, (21) 2nd DS, (22) 2nd SS.
pub fn region(c: &Constraints, t: f64, phase: Phase, axis: usize) -> Interval {
    let s1 = match phase {
        Phase::Ds1 | Phase::Ss1 => first_step_offsets(c, t)[axis],
        Phase::Ds2 | Phase::Ss2 => Interval::new(0.0, 0.0),
    };
    region_with(c, phase, axis, s1)
}

/// The heading of the frame whose axes the region of `phase` is an interval along: the
/// support foot's (`d^i`) in the 1st DS, 1st SS and 2nd DS, the next foot's in the 2nd SS.
#[inline]
pub fn region_yaw(c: &Constraints, phase: Phase) -> f64 {
    match phase {
        Phase::Ds1 | Phase::Ss1 | Phase::Ds2 => c.current.yaw,
        Phase::Ss2 => c.next.yaw,
    }
}

/// The extents of the soles of previous, current and next along `axis` of the frame of
/// `phase` ([`region_yaw`]; [`Foot::ranges_in`]).
pub fn foot_ranges(c: &Constraints, phase: Phase, axis: usize) -> [Interval; 3] {
    let yaw = region_yaw(c, phase);
    let r = |f: &Foot| f.ranges_in(yaw)[axis];
    [r(&c.previous), r(&c.current), r(&c.next)]
}

/// The corners (counter-clockwise, world or canonical as `c`) of the region of `phase`
/// given its intervals along the axes of its frame (for plots and checks).
pub fn region_corners(c: &Constraints, phase: Phase, region: [Interval; 2]) -> [[f64; 2]; 4] {
    let yaw = region_yaw(c, phase);
    let (u, v) = (axis_direction(yaw, 0), axis_direction(yaw, 1));
    [
        (region[0].min, region[1].min),
        (region[0].max, region[1].min),
        (region[0].max, region[1].max),
        (region[0].min, region[1].max),
    ]
    .map(|(a, b)| [a * u[0] + b * v[0], a * u[1] + b * v[1]])
}

/// How far a DCM `xi` lies outside the region of `phase` (0 inside; the largest distance
/// past an interval along the frame's axes).
pub fn distance_outside(c: &Constraints, phase: Phase, region: [Interval; 2], xi: [f64; 2]) -> f64 {
    let yaw = region_yaw(c, phase);
    (0..2)
        .map(|a| {
            let p = super::geometry::along(yaw, a, xi);
            (region[a].min - p).max(p - region[a].max).max(0.0)
        })
        .fold(0.0, f64::max)
}

/// [`region`] given the first step's offsets `s1` along `axis` (used in the 1st DS and SS).
pub fn region_with(c: &Constraints, phase: Phase, axis: usize, s1: Interval) -> Interval {
    let [prev, cur, next] = foot_ranges(c, phase, axis);
    // One-step region relative to the current foothold: r + s + d^i.
    let one_step = |s: Interval| Interval::new(cur.min + s.min, cur.max + s.max);
    match phase {
        Phase::Ds1 => {
            let r = one_step(s1);
            Interval::new(prev.min.min(r.min), prev.max.max(r.max))
        }
        Phase::Ss1 => one_step(s1),
        Phase::Ds2 => {
            let r = one_step(c.ds2_offsets[axis]);
            Interval::new(r.min.min(next.min), r.max.max(next.max))
        }
        Phase::Ss2 => next,
    }
}

/// Push the 8 DCM rows (2 axes of the phase's frame x 2 omega extremes x 2 sides) at time t.
pub(crate) fn push_rows(
    c: &Constraints,
    t: f64,
    phase: Phase,
    push: &mut impl FnMut(super::Label, [f64; 9], f64),
) {
    let yaw = region_yaw(c, phase);
    for (axis_idx, axis) in [(0usize, Axis::X), (1, Axis::Y)] {
        let range = region(c, t, phase, axis_idx);
        let u = axis_direction(yaw, axis_idx);
        for (w, variant) in [
            (c.omega.min, Variant::OmegaLo),
            (c.omega.max, Variant::OmegaHi),
        ] {
            let mut g = [0.0; 9];
            for k in 0..2 {
                if u[k] != 0.0 {
                    g[k] = u[k];
                    g[3 + k] = u[k] / w;
                }
            }
            push_two_sided(
                push,
                label(Family::Dcm, phase, axis, Bound::Lower, variant, t),
                g,
                range,
            );
        }
    }
}

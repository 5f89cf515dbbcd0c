//! Fall and stop detection.
//!
//! **Fall.** A fall is declared when the robot can no longer be stopped by any footstep it
//! could still take, as the capturability analysis the method rests on models it (Koolen
//! et al. 2012, Part 1; paper Section III and Remark 1), or when the legs cannot hold the
//! CoM height any more:
//! - the DCM `xi = c + dc/omega` (eq. 9, omega of eq. 8 from the simulated state) is outside
//!   the support region of the current phase **and** outside the *viable* capture region
//!   of the stance foot: the interval hull, per horizontal axis, of the `0..=N`-step
//!   capture regions `r + sum_{i=1..n} l_i e^{-omega (tau + (i-1) T)}` with the robot's own
//!   step limits `l_i` (lateral limits alternate with the stance side), the first step
//!   landing after `tau` (the time left to the scheduled touchdown, 0 once it is due; the
//!   walk passes the soonest touchdown push recovery may still choose,
//!   `walk::step_adjust::soonest_touchdowns`),
//!   evaluated at both omega bounds of eq. (10) and united (the largest region of Fig. 2:
//!   a fall declared here is a real loss of capturability, not a conservative flag); or
//! - `c_z - d_z` of a foot in contact is outside the robot's height limits (23) by more
//!   than [`HEIGHT_TOLERANCE_M`].
//!
//! The simulated robot keeps to the scenario's footholds, so a DCM inside this region but
//! outside the feet still diverges; it is then detected as soon as it leaves the region.
//!
//! **Stop.** The robot stands on one foot, its CoM speed is below the stop threshold
//! (1e-3 m/s by default) and its DCM is inside that foot's sole (zero-step capturable,
//! eq. 4): it stays there without another step.

use nalgebra::Vector2;
use serde::Serialize;

use crate::constraints::geometry::{Foot, Polygon};
use crate::model::robot::{Interval, Robot, Side};

/// Tolerance on the height limits (23) before a fall is declared (m): the planner keeps
/// `c_z - d_z` inside the limits to 1e-6 on its dense grid, and the simulation tracks its
/// height to well below a millimetre unless it is falling.
pub const HEIGHT_TOLERANCE_M: f64 = 1e-3;

/// Why the robot fell.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum FallReason {
    /// The DCM left every capture region still reachable.
    DcmOutsideCaptureRegion {
        /// DCM `[x, y]` (m).
        dcm: [f64; 2],
        /// Viable region of the stance foot, x then y (absolute, m; for a turned stance foot
        /// along its axes, about its centre: [`stance_region`]).
        region: [[f64; 2]; 2],
    },
    /// `c_z - d_z` of a foot in contact left the height limits (23).
    HeightOutOfLimits {
        /// `c_z - d_z` (m).
        height_m: f64,
        /// The limits (m).
        limits: [f64; 2],
    },
    /// The pendulum is not viable any more (CoM at or below its support, or no contact
    /// force), so the DCM is undefined.
    NotViable,
}

impl std::fmt::Display for FallReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FallReason::DcmOutsideCaptureRegion { dcm, region } => write!(
                f,
                "DCM ({:.3}, {:.3}) m outside the viable capture region x [{:.3}, {:.3}], y [{:.3}, {:.3}] m and the support region",
                dcm[0], dcm[1], region[0][0], region[0][1], region[1][0], region[1][1]
            ),
            FallReason::HeightOutOfLimits { height_m, limits } => write!(
                f,
                "c_z - d_z = {height_m:.4} m outside the height limits [{}, {}] m (eq. 23)",
                limits[0], limits[1]
            ),
            FallReason::NotViable => write!(
                f,
                "the pendulum is not viable (no contact force or CoM below the support)"
            ),
        }
    }
}

/// The interval hull of the `0..=n_steps`-step capture regions of one axis, relative to the
/// stance foothold, united over the omega extremes (see the module documentation).
/// `step(i)` gives the step limits of the i-th step (0-based).
pub fn viable_capture_region(
    foot: Interval,
    step: impl Fn(usize) -> Interval,
    omega: Interval,
    n_steps: usize,
    tau: f64,
    step_time: f64,
) -> Interval {
    let (mut lo, mut hi) = (foot.min, foot.max);
    for w in [omega.min, omega.max] {
        let (mut s_lo, mut s_hi) = (0.0, 0.0);
        for i in 0..n_steps {
            let e = (-w * (tau.max(0.0) + i as f64 * step_time)).exp();
            let l = step(i);
            s_lo += l.min * e;
            s_hi += l.max * e;
            lo = lo.min(foot.min + s_lo);
            hi = hi.max(foot.max + s_hi);
        }
    }
    Interval::new(lo, hi)
}

/// The support situation at one instant.
#[derive(Debug, Clone)]
pub struct StanceInfo<'a> {
    /// The support region of the phase (sole or hull of both soles).
    pub support: &'a Polygon,
    /// Feet in contact (for the height limits).
    pub contacts: Vec<Foot>,
    /// The foot the robot would step from.
    pub stance: Foot,
    /// Which foot that is.
    pub stance_side: Side,
    /// Time left until the next scheduled touchdown (s, 0 when due).
    pub tau: f64,
    /// Step duration T used for later steps (s).
    pub step_time: f64,
}

/// [`viable_capture_region`] of a stance foot, absolute x and y for a foot of heading 0;
/// for a turned foot, along its own axes about its centre (the region is built in the
/// stance foot's frame and turned with it: a point `p` is inside when `d + R(-yaw)(p - d)`
/// is).
pub fn stance_region(robot: &Robot, info: &StanceInfo<'_>, n_steps: usize) -> [Interval; 2] {
    stance_region_with(robot, info, n_steps, robot.omega_per_s)
}

/// [`stance_region`] united over the omega values of `omega` instead of the robot's bounds
/// of eq. (10) (a single value when omega is measured).
pub fn stance_region_with(
    robot: &Robot,
    info: &StanceInfo<'_>,
    n_steps: usize,
    omega: Interval,
) -> [Interval; 2] {
    let side = info.stance_side;
    let rx = viable_capture_region(
        robot.foot_x_m,
        |_| robot.step_length_m,
        omega,
        n_steps,
        info.tau,
        info.step_time,
    );
    let ry = viable_capture_region(
        robot.foot_y(side),
        |i| {
            if i.is_multiple_of(2) {
                robot.step_width(side)
            } else {
                robot.step_width(side.other())
            }
        },
        omega,
        n_steps,
        info.tau,
        info.step_time,
    );
    let c = info.stance.center;
    [
        Interval::new(c.x + rx.min, c.x + rx.max),
        Interval::new(c.y + ry.min, c.y + ry.max),
    ]
}

/// Check for a fall: `c_z` and the DCM (`None` when omega is not viable) against the
/// support situation.
pub fn check_fall(
    robot: &Robot,
    info: &StanceInfo<'_>,
    n_steps: usize,
    c_z: f64,
    dcm: Option<Vector2<f64>>,
) -> Option<FallReason> {
    for foot in &info.contacts {
        let h = c_z - foot.center.z;
        if !robot.height_m.contains(h, HEIGHT_TOLERANCE_M) {
            return Some(FallReason::HeightOutOfLimits {
                height_m: h,
                limits: [robot.height_m.min, robot.height_m.max],
            });
        }
    }
    let Some(xi) = dcm.filter(|v| v.iter().all(|x| x.is_finite())) else {
        return Some(FallReason::NotViable);
    };
    if captures(robot, info, n_steps, xi, robot.omega_per_s) {
        return None;
    }
    let region = stance_region(robot, info, n_steps);
    Some(FallReason::DcmOutsideCaptureRegion {
        dcm: [xi.x, xi.y],
        region: [
            [region[0].min, region[0].max],
            [region[1].min, region[1].max],
        ],
    })
}

/// The DCM test of [`check_fall`] with omega in `omega`: `xi` is inside the support region
/// or the `n_steps` viable capture region of the stance foot ([`stance_region_with`]).
pub fn captures(
    robot: &Robot,
    info: &StanceInfo<'_>,
    n_steps: usize,
    xi: Vector2<f64>,
    omega: Interval,
) -> bool {
    if info.support.max_violation(xi) <= 0.0 {
        return true;
    }
    let region = stance_region_with(robot, info, n_steps, omega);
    // The region is built in the stance foot's frame (its heading included).
    let q = if info.stance.yaw == 0.0 {
        [xi.x, xi.y]
    } else {
        let c = info.stance.center;
        let l = info.stance.to_local(xi);
        [c.x + l.x, c.y + l.y]
    };
    region[0].contains(q[0], 0.0) && region[1].contains(q[1], 0.0)
}

/// True when the robot has stopped on `foot`: speed below `speed_tol` and the DCM inside
/// the sole.
pub fn is_stopped(foot: &Foot, speed: f64, dcm: Option<Vector2<f64>>, speed_tol: f64) -> bool {
    let Some(xi) = dcm else { return false };
    if foot.yaw != 0.0 {
        return speed < speed_tol && foot.contains(xi, 0.0);
    }
    speed < speed_tol && foot.x_range().contains(xi.x, 0.0) && foot.y_range().contains(xi.y, 0.0)
}

//! Whether both steps of a plan are within the robot's reach (the step limits of eq. 6
//! that the one-step capture region of eq. 17 is built from, and the rise for which the
//! height bounds (23) can hold on both feet in double support).

use std::fmt;

use super::error::num;
use super::footholds::{Footholds, yaw_difference};
use super::limits::RISE_CLEARANCE_M;
use super::robot::Robot;

/// Which of a plan's two steps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepOnto {
    /// The step onto `current`, made standing on `previous` (it has just landed at `t = 0`).
    Current,
    /// The step onto `next`, made standing on `current` (it lands at `t = T - T_d/2`).
    Next,
}

impl StepOnto {
    /// The foothold the step lands on (`current`, `next`): the request field to change.
    pub fn to(self) -> &'static str {
        match self {
            StepOnto::Current => "current",
            StepOnto::Next => "next",
        }
    }

    /// The foothold the step is made from (`previous`, `current`).
    pub fn from(self) -> &'static str {
        match self {
            StepOnto::Current => "previous",
            StepOnto::Next => "current",
        }
    }
}

/// Which limit a step breaks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReachLimit {
    /// Step length `l_x` (eq. 6); also non-finite coordinates.
    Length,
    /// Step width `l_y` (eq. 6), including crossing feet.
    Width,
    /// Rise between consecutive footholds (eq. 23 on both feet in double support).
    Rise,
    /// Change of heading beyond the robot's turning limits.
    Turn,
}

/// A step beyond the robot's reach.
#[derive(Debug, Clone, PartialEq)]
pub struct ReachError {
    /// Which step.
    pub step: StepOnto,
    /// Which limit.
    pub limit: ReachLimit,
    /// What is wrong, with the numbers and the limits.
    pub reason: String,
}

impl fmt::Display for ReachError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.reason)
    }
}

impl std::error::Error for ReachError {}

/// Both steps of a plan within the robot's reach: the step onto `current` (made standing on
/// `previous`) and the step onto `next` (made standing on `current`), measured in the frame
/// of the stance foot (its heading included): length, width, the change of heading
/// (the robot's turning limits, [`crate::model::TurnLimits`]), no crossing of the feet (the
/// swing sole may not intersect the stance sole, both rotated rectangles) and rise.
/// Non-finite coordinates or headings are refused as a length error.
pub fn check_reach(robot: &Robot, f: &Footholds) -> Result<(), ReachError> {
    let steps = [
        (
            StepOnto::Current,
            (f.previous, f.yaw[0]),
            (f.current, f.yaw[1]),
            f.support.other(),
        ),
        (
            StepOnto::Next,
            (f.current, f.yaw[1]),
            (f.next, f.yaw[2]),
            f.support,
        ),
    ];
    for (step, (p_from, yaw_from), (p_to, yaw_to), stance) in steps {
        let (from, to) = (step.from(), step.to());
        let fail = |limit, reason: String| ReachError {
            step,
            limit,
            reason,
        };
        let lw = p_to - p_from;
        if !(lw.iter().all(|v| v.is_finite()) && yaw_from.is_finite() && yaw_to.is_finite()) {
            return Err(fail(
                ReachLimit::Length,
                format!(
                    "the footholds `{from}` and `{to}` must have finite coordinates and headings"
                ),
            ));
        }
        // The step in the stance foot's frame (exactly the world step for yaw 0).
        let l = in_frame(yaw_from, [lw.x, lw.y]);
        let frame = if yaw_from != 0.0 {
            format!(" (in the frame of `{from}`, heading {:.4} rad)", yaw_from)
        } else {
            String::new()
        };
        let lx = robot.step_length_m;
        if !lx.contains(l[0], 1e-12) {
            return Err(fail(
                ReachLimit::Length,
                format!(
                    "step from `{from}` to `{to}` has length {:.4} m{frame}, outside the robot's step length limits [{}, {}] m",
                    l[0], lx.min, lx.max
                ),
            ));
        }
        let ly = robot.step_width(stance);
        if !ly.contains(l[1], 1e-12) {
            let why = if l[1] * stance.y_sign() <= 0.0 {
                " (the feet would cross)"
            } else {
                ""
            };
            return Err(fail(
                ReachLimit::Width,
                format!(
                    "step from `{from}` ({} foot) to `{to}` has lateral offset {:.4} m{frame}, outside [{}, {}] m{why}",
                    stance.name(),
                    l[1],
                    ly.min,
                    ly.max
                ),
            ));
        }
        let turn = yaw_difference(yaw_to, yaw_from);
        let range = robot.turn.range(stance);
        if !range.contains(turn, 1e-12) {
            return Err(fail(
                ReachLimit::Turn,
                format!(
                    "step from `{from}` ({} foot) to `{to}` turns the heading by {:.2} deg, outside the robot's turning limits [{:.2}, {:.2}] deg (inner foot {:.2}, outer foot {:.2} deg)",
                    stance.name(),
                    turn.to_degrees(),
                    range.min.to_degrees(),
                    range.max.to_degrees(),
                    robot.turn.inner_rad.to_degrees(),
                    robot.turn.outer_rad.to_degrees()
                ),
            ));
        }
        let stance_sole = Sole {
            center: [0.0, 0.0],
            yaw: 0.0,
            rect_x: [robot.foot_x_m.min, robot.foot_x_m.max],
            rect_y: {
                let r = robot.foot_y(stance);
                [r.min, r.max]
            },
        };
        let swing_sole = Sole {
            center: l,
            yaw: turn,
            rect_x: stance_sole.rect_x,
            rect_y: {
                let r = robot.foot_y(stance.other());
                [r.min, r.max]
            },
        };
        if soles_overlap(&stance_sole, &swing_sole) {
            return Err(fail(
                ReachLimit::Width,
                format!(
                    "step from `{from}` ({} foot) to `{to}`: the soles would intersect (the feet would cross) at offset ({:.4}, {:.4}) m{frame} turned by {:.2} deg",
                    stance.name(),
                    l[0],
                    l[1],
                    turn.to_degrees()
                ),
            ));
        }
        // Eq. (23) on both feet of a double support leaves the CoM a height window of
        // `height range - |rise|`, which the planner tightens by its margins on both sides:
        // a rise within `RISE_CLEARANCE_M` of the height range leaves no plan, and is refused
        // here, by name, rather than by the QP with a list of conflicting rows.
        let window = robot.height_m.width() - lw.z.abs();
        if lw.z.abs() <= robot.max_step_rise_m + 1e-12 && window < RISE_CLEARANCE_M {
            return Err(fail(
                ReachLimit::Rise,
                format!(
                    "step from `{from}` to `{to}` rises {} m, at the robot's limit of {} m: the CoM height window over both feet in double support (eq. 23) would be {} m wide, less than the {} m a plan needs",
                    num(lw.z.abs()),
                    num(robot.max_step_rise_m),
                    num(window.max(0.0)),
                    num(RISE_CLEARANCE_M)
                ),
            ));
        }
        if lw.z.abs() > robot.max_step_rise_m + 1e-12 {
            return Err(fail(
                ReachLimit::Rise,
                format!(
                    "step from `{from}` to `{to}` rises {:.4} m, beyond the robot's limit of {} m (vertical bounds (23) cannot hold on both feet)",
                    lw.z, robot.max_step_rise_m
                ),
            ));
        }
    }
    Ok(())
}

/// A horizontal vector `[x, y]` of the world in the frame of a foot with heading `yaw`
/// (rotated by `-yaw`); exactly `v` for `yaw = 0`.
pub fn in_frame(yaw: f64, v: [f64; 2]) -> [f64; 2] {
    if yaw == 0.0 {
        return v;
    }
    let (s, c) = yaw.sin_cos();
    [c * v[0] + s * v[1], -s * v[0] + c * v[1]]
}

/// A sole: the rectangle `rect_x x rect_y` (relative to the centre, in the foot's frame)
/// rotated by `yaw` about `center` (horizontal plane, m and rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sole {
    /// Centre `[x, y]`.
    pub center: [f64; 2],
    /// Heading.
    pub yaw: f64,
    /// `[min, max]` along the foot's x.
    pub rect_x: [f64; 2],
    /// `[min, max]` along the foot's y.
    pub rect_y: [f64; 2],
}

impl Sole {
    /// The four corners, counter-clockwise.
    pub fn corners(&self) -> [[f64; 2]; 4] {
        let (s, c) = self.yaw.sin_cos();
        let [x0, x1] = self.rect_x;
        let [y0, y1] = self.rect_y;
        [[x0, y0], [x1, y0], [x1, y1], [x0, y1]].map(|[x, y]| {
            [
                self.center[0] + c * x - s * y,
                self.center[1] + s * x + c * y,
            ]
        })
    }
}

/// Whether two soles share interior points (separating-axis test over the four edge
/// directions; touching edges do not count).
pub fn soles_overlap(a: &Sole, b: &Sole) -> bool {
    let (ca, cb) = (a.corners(), b.corners());
    for yaw in [a.yaw, b.yaw] {
        let (s, c) = yaw.sin_cos();
        for axis in [[c, s], [-s, c]] {
            let proj = |p: &[f64; 2]| axis[0] * p[0] + axis[1] * p[1];
            let (mut alo, mut ahi) = (f64::INFINITY, f64::NEG_INFINITY);
            let (mut blo, mut bhi) = (f64::INFINITY, f64::NEG_INFINITY);
            for p in &ca {
                alo = alo.min(proj(p));
                ahi = ahi.max(proj(p));
            }
            for p in &cb {
                blo = blo.min(proj(p));
                bhi = bhi.max(proj(p));
            }
            if ahi <= blo + 1e-12 || bhi <= alo + 1e-12 {
                return false;
            }
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Task;
    use nalgebra::Vector3;

    /// Overlap against an independent test: points sampled inside one sole found inside the
    /// other, by the inequalities of each rectangle in its own frame.
    #[test]
    fn rotated_soles_overlap_as_sampled() {
        let mut rng = crate::util::rng::Rng::new(7);
        let inside = |s: &Sole, p: [f64; 2]| {
            let d = [p[0] - s.center[0], p[1] - s.center[1]];
            let l = in_frame(s.yaw, d);
            l[0] > s.rect_x[0] && l[0] < s.rect_x[1] && l[1] > s.rect_y[0] && l[1] < s.rect_y[1]
        };
        let (mut yes, mut no) = (0, 0);
        for _ in 0..3000 {
            let a = Sole {
                center: [0.0, 0.0],
                yaw: rng.uniform_in(-1.0, 1.0),
                rect_x: [-0.11, 0.15],
                rect_y: [-0.08, 0.08],
            };
            let b = Sole {
                center: [rng.uniform_in(-0.35, 0.35), rng.uniform_in(-0.35, 0.35)],
                yaw: rng.uniform_in(-3.2, 3.2),
                ..a
            };
            // Sample b densely; any sample inside a proves overlap.
            let mut sampled = false;
            for i in 0..=40 {
                for j in 0..=40 {
                    let x = b.rect_x[0] + (b.rect_x[1] - b.rect_x[0]) * (i as f64 + 0.5) / 41.0;
                    let y = b.rect_y[0] + (b.rect_y[1] - b.rect_y[0]) * (j as f64 + 0.5) / 41.0;
                    let (s, c) = b.yaw.sin_cos();
                    let p = [b.center[0] + c * x - s * y, b.center[1] + s * x + c * y];
                    if inside(&a, p) {
                        sampled = true;
                    }
                }
            }
            let sat = soles_overlap(&a, &b);
            if sampled {
                assert!(sat, "{a:?} {b:?}");
                yes += 1;
            } else if !sat {
                no += 1;
            }
        }
        assert!(yes > 300 && no > 300, "{yes} {no}");
    }

    #[test]
    fn turning_steps_are_checked_in_the_stance_frame() {
        let r = Robot::walker2();
        let f = Task::Task1.footholds(&r);
        // Every foot turned by the same angle about a pivot: still reachable.
        for a in [0.3, -1.0, 2.5, 3.1] {
            check_reach(&r, &f.rotated(a, Vector3::new(0.3, -0.2, 0.0))).expect("rotated");
        }
        // A left foot opening by 20 deg while standing on the right foot: the inner step.
        let mut g = f;
        g.yaw = [0.0, 0.0, 20f64.to_radians()];
        check_reach(&r, &g).expect("inner step of 20 deg");
        g.yaw[2] = -20f64.to_radians();
        let e = check_reach(&r, &g).unwrap_err();
        assert_eq!((e.step, e.limit), (StepOnto::Next, ReachLimit::Turn), "{e}");
        // A toe-in of 14 deg at a narrow width makes the soles touch.
        let mut h = f;
        h.next.x = h.current.x;
        h.next.y = h.current.y + 0.181;
        h.yaw[2] = -14f64.to_radians();
        let e = check_reach(&r, &h).unwrap_err();
        assert_eq!(e.limit, ReachLimit::Width, "{e}");
        assert!(e.reason.contains("intersect"), "{e}");
        // The width is measured across the stance foot: 0.2 m along its y, turned 90 deg.
        let mut k = f;
        k.yaw = [
            0.0,
            std::f64::consts::FRAC_PI_2,
            std::f64::consts::FRAC_PI_2,
        ];
        k.next = k.current + Vector3::new(-0.2, 0.1, 0.0);
        check_reach(&r, &k).expect_err("the step onto current turns by 90 deg");
        k.yaw = [std::f64::consts::FRAC_PI_2; 3];
        k.previous = k.current - Vector3::new(0.2, 0.0, 0.0);
        check_reach(&r, &k).expect("along the heading");
    }
}

//! Task adaptation (Section VI): four desired points per two-step cycle at
//! `t = 0, T/2, T, 2T`, each a full 9-D state.
//!
//! Horizontal (VI-A): relative to the current support `d^i`, the CoM starts midway between
//! the previous and current footholds and is midway between the current and next ones at
//! `T` (eq. 35); between them it follows the LIP with the CoP fixed at `d^i` (eqs. 37-39),
//! which also gives the CoM at `T/2` and every velocity and acceleration (eq. 40); at `2T` it
//! rests over `d^{i+1}` (eqs. 36, 41). Vertical (VI-B): piecewise linear, `z_c` above the
//! footholds (eqs. 42-44). In a multi-step walk the first point is the robot's current state
//! (docs/method.md section 6), so consecutive plans join continuously.

pub use crate::constraints::desired_times;
use crate::model::footholds::Footholds;
use crate::model::robot::Robot;
use crate::model::state::Eta;

/// A desired point of the adapted trajectory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DesiredPoint {
    /// Time (s).
    pub t: f64,
    /// Desired state (same frame as the footholds it was computed from).
    pub eta: Eta,
}

/// LIP with CoP at the origin through `c(0) = c0`, `c(T) = ct` (eqs. 38-39): the initial
/// velocity of eq. (38).
fn lip_initial_velocity(c0: f64, ct: f64, w0: f64, tt: f64) -> f64 {
    w0 * (ct - (w0 * tt).cosh() * c0) / (w0 * tt).sinh()
}

/// `[c, dc, ddc]` of the LIP (eqs. 38, 40) at elapsed time `te`.
fn lip_state(c0: f64, v0: f64, w0: f64, te: f64) -> [f64; 3] {
    let (ch, sh) = ((w0 * te).cosh(), (w0 * te).sinh());
    [
        ch * c0 + sh / w0 * v0,
        w0 * sh * c0 + ch * v0,
        w0 * w0 * ch * c0 + w0 * sh * v0,
    ]
}

/// The four desired points for `footholds` (any frame), optionally replacing the first by
/// the robot's current state, with the robot's nominal height `z_c` above every foothold.
pub fn desired_points(
    robot: &Robot,
    footholds: &Footholds,
    current_state: Option<&Eta>,
) -> [DesiredPoint; 4] {
    let zc = robot.nominal_com_height_m;
    desired_points_with_heights(robot, footholds, [zc; 3], current_state)
}

/// [`desired_points`] with a nominal CoM height per foothold (previous, current, next), for
/// crouching or stretching (Sections VII-D2, VII-E1): eqs. (42)-(44) with `z_c` replaced by
/// the height planned over each foothold. The LIP of eqs. (37)-(40) uses the height over the
/// current support, `omega_0 = sqrt(g / z_c^i)`.
pub fn desired_points_with_heights(
    robot: &Robot,
    footholds: &Footholds,
    heights: [f64; 3],
    current_state: Option<&Eta>,
) -> [DesiredPoint; 4] {
    let tt = robot.step_time_s;
    let w0 = (robot.gravity_mps2 / heights[1]).sqrt();
    let (dp, di, dn) = (footholds.previous, footholds.current, footholds.next);
    let times = desired_times(tt);
    let mut pts = times.map(|t| DesiredPoint {
        t,
        eta: Eta::zeros(),
    });
    for axis in 0..2 {
        // Relative to d^i (eq. 35).
        let c0 = (dp[axis] - di[axis]) / 2.0;
        let ct = (dn[axis] - di[axis]) / 2.0;
        let v0 = lip_initial_velocity(c0, ct, w0, tt);
        for (k, te) in [0.0, tt / 2.0, tt].into_iter().enumerate() {
            let s = lip_state(c0, v0, w0, te);
            pts[k].eta[axis] = di[axis] + s[0];
            pts[k].eta[3 + axis] = s[1];
            pts[k].eta[6 + axis] = s[2];
        }
        // Eq. (36), (41): at rest over the next foothold.
        pts[3].eta[axis] = dn[axis];
    }
    // Vertical, eqs. (42)-(44).
    let (zp, zi, zn) = (dp.z, di.z, dn.z);
    // CoM heights over the footholds: d_z + z_c (eq. 42-44), z_c per foothold.
    let (hp, hi, hn) = (zp + heights[0], zi + heights[1], zn + heights[2]);
    pts[0].eta[2] = hp;
    pts[1].eta[2] = (hp + hi) / 2.0;
    pts[2].eta[2] = hi;
    pts[3].eta[2] = hn;
    pts[0].eta[5] = (hi - hp) / tt;
    pts[1].eta[5] = (hi - hp) / tt;
    pts[2].eta[5] = (hn - hp) / (2.0 * tt);
    if let Some(s) = current_state {
        pts[0].eta = *s;
    }
    pts
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::footholds::Task;

    #[test]
    fn desired_points_satisfy_the_lip_and_the_boundary_conditions() {
        let r = Robot::walker2();
        let f = Task::Task2.footholds(&r);
        let p = desired_points(&r, &f, None);
        let w0 = r.omega0();
        // Eq. (35): midpoints at 0 and T.
        assert!((p[0].eta[0] - (f.previous.x + f.current.x) / 2.0).abs() < 1e-12);
        assert!((p[2].eta[1] - (f.current.y + f.next.y) / 2.0).abs() < 1e-12);
        // LIP with CoP at d^i: ddc = w0^2 (c - d^i) at 0, T/2 and T (eq. 37).
        for k in 0..3 {
            for a in 0..2 {
                let lhs = p[k].eta[6 + a];
                let rhs = w0 * w0 * (p[k].eta[a] - f.current[a]);
                assert!((lhs - rhs).abs() < 1e-9, "k={k} a={a}");
            }
        }
        // Rest at 2T over d^{i+1} (eqs. 36, 41, 44).
        assert!((p[3].eta[0] - f.next.x).abs() < 1e-12 && (p[3].eta[1] - f.next.y).abs() < 1e-12);
        assert!((p[3].eta[2] - (f.next.z + r.nominal_com_height_m)).abs() < 1e-12);
        for k in 3..9 {
            assert_eq!(p[3].eta[k], 0.0);
        }
        // Eq. (42): heights.
        assert!((p[1].eta[2] - (0.035 + 0.61)).abs() < 1e-12);
    }

    #[test]
    fn lip_velocity_reproduces_the_end_position() {
        let (c0, ct, w0, tt) = (-0.1, 0.07, 4.0, 0.7);
        let v0 = lip_initial_velocity(c0, ct, w0, tt);
        let s = lip_state(c0, v0, w0, tt);
        assert!((s[0] - ct).abs() < 1e-12);
    }

    #[test]
    fn current_state_replaces_the_first_point() {
        let r = Robot::walker2();
        let f = Task::Task1.footholds(&r);
        let s = Eta::from_fn(|i, _| i as f64);
        let p = desired_points(&r, &f, Some(&s));
        assert_eq!(p[0].eta, s);
    }
}

//! The tracking controller of the simulated robot.
//!
//! Horizontal: DCM tracking (Englsberger et al., "Three-dimensional bipedal walking control
//! based on divergent component of motion", IEEE T-RO 2015). With `xi = c + dc/omega`
//! (eq. 9) and the VHIP (eq. 7) the DCM obeys `dxi = omega (xi - p)` (up to the `domega`
//! term). Asking for `dxi = dxi_ref - k (xi - xi_ref)` gives the textbook law
//! `p = xi - (dxi_ref - k (xi - xi_ref)) / omega`. The reference of a plan satisfies
//! `dxi_ref = omega (xi_ref - p_ref)` with `p_ref` its implied CoP (eq. 7), so the law is
//! `p = p_ref + (1 + k / omega) (xi - xi_ref)`: on the plan it commands exactly the plan's
//! CoP (the simulation then reproduces the plan up to the integration error), and off the
//! plan the DCM error decays as `e^{-k t}` while `p` stays unclamped. The command is then
//! clamped to the support region of the current phase (the sole in single support, the
//! convex hull of both soles in double support): the robot cannot push outside its feet.
//!
//! Vertical: `ddc_z = ddc_z_ref + k_p (c_z_ref - c_z) + k_d (dc_z_ref - dc_z)` with the plan's
//! acceleration as feed-forward, limited to `ddc_z >= -g` (the ground can only push).

use nalgebra::{Vector2, Vector3};

use crate::constraints::geometry::Polygon;
use crate::model::state::Eta;

use super::vhip::{VhipInput, VhipState};

/// Controller gains.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gains {
    /// DCM error decay rate k (1/s).
    pub dcm_per_s: f64,
    /// Height stiffness k_p (1/s^2).
    pub height_kp: f64,
    /// Height damping k_d (1/s).
    pub height_kd: f64,
}

impl Default for Gains {
    /// `k = 4 /s` (about omega_0 of Walker2: the CoP gain `1 + k/omega` is then 2), and a
    /// critically damped height loop at 20 rad/s (`k_p = 400`, `k_d = 40`), an order of
    /// magnitude faster than a step.
    fn default() -> Self {
        Gains {
            dcm_per_s: 4.0,
            height_kp: 400.0,
            height_kd: 40.0,
        }
    }
}

/// What the controller tracks at one instant (world frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reference {
    /// Reference state `eta_ref`.
    pub eta: Eta,
    /// Reference DCM (eq. 9 with the plan's omega of eq. 8).
    pub dcm: Vector2<f64>,
    /// Reference CoP (eq. 7 with the same omega).
    pub cop: Vector2<f64>,
    /// Support height `d_z` at this instant.
    pub support_z: f64,
}

/// The controller's output at one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command {
    /// The input applied to the VHIP.
    pub input: VhipInput,
    /// The CoP the DCM law asked for before clamping.
    pub cop_unclamped: Vector2<f64>,
    /// omega of eq. (8) with the commanded vertical acceleration (NaN if not viable).
    pub omega: f64,
    /// The measured DCM `c + dc/omega` (eq. 9).
    pub dcm: Vector2<f64>,
}

/// Closest point of a convex polygon to `p` (`p` itself when inside).
pub fn project_onto_polygon(poly: &Polygon, p: Vector2<f64>) -> Vector2<f64> {
    if poly.max_violation(p) <= 0.0 || poly.vertices.is_empty() {
        return p;
    }
    let n = poly.vertices.len();
    let mut best = poly.vertices[0];
    let mut best_d = f64::INFINITY;
    for k in 0..n {
        let a = poly.vertices[k];
        let b = poly.vertices[(k + 1) % n];
        let ab = b - a;
        let t = ((p - a).dot(&ab) / ab.norm_squared().max(1e-300)).clamp(0.0, 1.0);
        let q = a + ab * t;
        let d = (q - p).norm_squared();
        if d < best_d {
            best_d = d;
            best = q;
        }
    }
    best
}

/// The control law of the module documentation for state `s`, reference `r` and support
/// region `support`.
pub fn control(
    s: &VhipState,
    r: &Reference,
    support: &Polygon,
    gravity: f64,
    gains: &Gains,
) -> Command {
    let acc_z =
        (r.eta[8] + gains.height_kp * (r.eta[2] - s.c.z) + gains.height_kd * (r.eta[5] - s.dc.z))
            .max(-gravity);
    let height = s.c.z - r.support_z;
    let w2 = (gravity + acc_z) / height;
    let omega = if w2 > 0.0 && height > 0.0 {
        w2.sqrt()
    } else {
        f64::NAN
    };
    let (dcm, cop_unclamped) = if omega.is_finite() && omega > 1e-9 {
        let xi = Vector2::new(s.c.x + s.dc.x / omega, s.c.y + s.dc.y / omega);
        (xi, r.cop + (xi - r.dcm) * (1.0 + gains.dcm_per_s / omega))
    } else {
        // No horizontal authority (free fall or CoM at the ground): keep the plan's CoP.
        (Vector2::new(f64::NAN, f64::NAN), r.cop)
    };
    let cop = project_onto_polygon(support, cop_unclamped);
    Command {
        input: VhipInput {
            cop,
            support_z: r.support_z,
            acc_z,
        },
        cop_unclamped,
        omega,
        dcm,
    }
}

/// Convenience: the CoM position part of a reference.
pub fn reference_position(r: &Reference) -> Vector3<f64> {
    Vector3::new(r.eta[0], r.eta[1], r.eta[2])
}

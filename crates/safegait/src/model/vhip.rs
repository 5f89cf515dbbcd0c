//! The variable-height inverted pendulum (VHIP) as the method uses it: the true natural
//! frequency omega (eq. 8), the DCM (eq. 9) and the implied CoP (eq. 7). Every report,
//! judge and controller of the crate computes these three through this module.

use super::state::Eta;

/// The true omega of eq. (8), `sqrt((g + ddc_z) / (c_z - d_z))`, for a state over ground
/// at height `support_z` (m); NaN where the model is not viable.
#[inline]
pub fn omega(eta: &Eta, support_z: f64, gravity_mps2: f64) -> f64 {
    ((gravity_mps2 + eta[8]) / (eta[2] - support_z)).sqrt()
}

/// `1 / omega^2 = (c_z - d_z) / (g + ddc_z)` of eq. (8) from its parts, NaN where it is
/// negative (not viable): the form the planner's 1 kHz evaluation uses, one division per
/// time, for the CoP (`c - ddc / omega^2`) and, through its square root, the DCM.
#[inline(always)]
pub fn inv_omega_sq(c_z: f64, ddc_z: f64, support_z: f64, gravity_mps2: f64) -> f64 {
    let q = (c_z - support_z) / (gravity_mps2 + ddc_z);
    if q >= 0.0 { q } else { f64::NAN }
}

/// The DCM `xi = c + dc / omega` (eq. 9), horizontal `[x, y]` (m).
#[inline]
pub fn dcm(eta: &Eta, omega: f64) -> [f64; 2] {
    [eta[0] + eta[3] / omega, eta[1] + eta[4] / omega]
}

/// The implied CoP `p = c - ddc / omega^2` (eq. 7), horizontal `[x, y]` (m).
#[inline]
pub fn cop(eta: &Eta, omega: f64) -> [f64; 2] {
    let w2 = omega * omega;
    [eta[0] - eta[6] / w2, eta[1] - eta[7] / w2]
}

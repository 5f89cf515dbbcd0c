//! The 9-D CoM state `eta = [c_x c_y c_z  dc_x dc_y dc_z  ddc_x ddc_y ddc_z]` (paper Section V-A).

use nalgebra::{SMatrix, SVector, Vector3};

/// CoM position, velocity and acceleration stacked (metres, m/s, m/s^2).
pub type Eta = SVector<f64, 9>;
/// A 9x9 matrix over `Eta` (covariances, precisions).
pub type Mat9 = SMatrix<f64, 9, 9>;

/// Offset of the position block in [`Eta`].
pub const POS: usize = 0;
/// Offset of the velocity block in [`Eta`].
pub const VEL: usize = 3;
/// Offset of the acceleration block in [`Eta`].
pub const ACC: usize = 6;

/// Axis indices.
pub const X: usize = 0;
/// Axis indices.
pub const Y: usize = 1;
/// Axis indices.
pub const Z: usize = 2;

/// Column names of `eta` in CSV files, in order.
pub const ETA_COLUMNS: [&str; 9] = [
    "cx", "cy", "cz", "dcx", "dcy", "dcz", "ddcx", "ddcy", "ddcz",
];

/// Position part of a state.
pub fn pos(eta: &Eta) -> Vector3<f64> {
    Vector3::new(eta[POS], eta[POS + 1], eta[POS + 2])
}

/// Velocity part of a state.
pub fn vel(eta: &Eta) -> Vector3<f64> {
    Vector3::new(eta[VEL], eta[VEL + 1], eta[VEL + 2])
}

/// Acceleration part of a state.
pub fn acc(eta: &Eta) -> Vector3<f64> {
    Vector3::new(eta[ACC], eta[ACC + 1], eta[ACC + 2])
}

/// Build a state from its three parts.
pub fn eta_from(p: Vector3<f64>, v: Vector3<f64>, a: Vector3<f64>) -> Eta {
    let mut e = Eta::zeros();
    for k in 0..3 {
        e[POS + k] = p[k];
        e[VEL + k] = v[k];
        e[ACC + k] = a[k];
    }
    e
}

/// Mirror a state in y (position, velocity and acceleration), for the other support side.
pub fn mirror_eta(eta: &Eta) -> Eta {
    let mut e = *eta;
    e[POS + Y] = -e[POS + Y];
    e[VEL + Y] = -e[VEL + Y];
    e[ACC + Y] = -e[ACC + Y];
    e
}

/// Mirror a 9x9 covariance in y: `S C S` with `S` flipping the y entries.
pub fn mirror_cov(c: &Mat9) -> Mat9 {
    let s = [1.0, -1.0, 1.0, 1.0, -1.0, 1.0, 1.0, -1.0, 1.0];
    Mat9::from_fn(|i, j| s[i] * s[j] * c[(i, j)])
}

/// True if every entry is finite.
pub fn all_finite(eta: &Eta) -> bool {
    eta.iter().all(|v| v.is_finite())
}

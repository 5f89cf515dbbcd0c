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

/// A CoM state file (`safegait plan --state FILE`), TOML or JSON (by the extension
/// `.json`, or a text starting with `{`), world frame:
///
/// ```toml
/// c = [0.0, 0.05, 0.61]    # position (m), required
/// dc = [0.3, -0.1, 0.0]    # velocity (m/s), default 0
/// ddc = [0.0, 0.0, 0.0]    # acceleration (m/s^2), default 0
/// ```
///
/// or `{"c": [0.0, 0.05, 0.61], "dc": [0.3, -0.1, 0.0], "ddc": [0, 0, 0]}`. Errors name the
/// file, the line and the field.
pub fn read_state_file(path: &std::path::Path) -> Result<Eta, crate::model::InputError> {
    let text = crate::model::toml_util::read_text(path)?;
    let json = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("json"))
        || text.trim_start().starts_with('{');
    parse_state(&text, json).map_err(|e| e.in_file(path))
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct StateFile {
    c: Vec<f64>,
    #[serde(default)]
    dc: Option<Vec<f64>>,
    #[serde(default)]
    ddc: Option<Vec<f64>>,
}

/// The line of `"key"` (JSON) or `key =` (TOML) in `text`.
fn state_key_line(text: &str, key: &str, json: bool) -> Option<usize> {
    if !json {
        return crate::model::toml_util::key_line(text, "", 0, key);
    }
    let quoted = format!("\"{key}\"");
    text.lines()
        .position(|l| l.contains(&quoted))
        .map(|i| i + 1)
}

/// Parse the text of a state file ([`read_state_file`]; no file attached to errors).
pub fn parse_state(text: &str, json: bool) -> Result<Eta, crate::model::InputError> {
    use crate::model::InputError;
    let file: StateFile = if json {
        serde_json::from_str(text).map_err(|e| {
            let msg = e.to_string();
            let msg = msg
                .rsplit_once(" at line ")
                .map(|(m, _)| m.to_string())
                .unwrap_or(msg);
            let mut err = InputError::new(msg.clone()).at_line(e.line());
            for key in ["c", "dc", "ddc"] {
                if msg.contains(&format!("`{key}`")) {
                    err = err.with_field(key);
                }
            }
            err
        })?
    } else {
        crate::model::toml_util::parse_toml(text, None)?
    };
    let mut eta = Eta::zeros();
    let parts = [
        ("c", Some(&file.c), "position", "m"),
        ("dc", file.dc.as_ref(), "velocity", "m/s"),
        ("ddc", file.ddc.as_ref(), "acceleration", "m/s^2"),
    ];
    for (k, (key, v, what, unit)) in parts.into_iter().enumerate() {
        let Some(v) = v else { continue };
        let at = |e: InputError| match state_key_line(text, key, json) {
            Some(l) => e.at_line(l),
            None => e,
        };
        if v.len() != 3 {
            return Err(at(InputError::field(
                key,
                format!(
                    "expected 3 numbers [x, y, z], the {what} in {unit}, got {}",
                    v.len()
                ),
            )));
        }
        if let Some(bad) = v.iter().find(|x| !x.is_finite()) {
            return Err(at(InputError::field(
                key,
                format!("must be finite numbers, got {bad}"),
            )));
        }
        for a in 0..3 {
            eta[3 * k + a] = v[a];
        }
    }
    Ok(eta)
}

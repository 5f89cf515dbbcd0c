//! Robot parameters (paper Table I and Section VII-E; docs/method.md section 10) and support sides.
//!
//! A robot file is TOML; every quantity carries its unit in its key. Bounds are given for the
//! **right** foot as the current support (the swing foot steps to +y); [`Robot::step_width`] and
//! [`Robot::foot_y`] mirror them for left support.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::model::InputError;
use crate::model::limits::{DOUBLE_SUPPORT_RATIO_RANGE, STEP_TIME_RANGE_S, check_in_range};
use crate::model::toml_util::{locate, parse_toml, read_text};

/// Which foot carries the robot during the first step of a plan (the foothold `d^i`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Hash)]
#[serde(rename_all = "lowercase")]
pub enum Side {
    /// Right foot in support, the swing (left) foot steps to +y.
    Right,
    /// Left foot in support, the swing (right) foot steps to -y.
    Left,
}

impl Side {
    /// The other foot.
    pub fn other(self) -> Side {
        match self {
            Side::Right => Side::Left,
            Side::Left => Side::Right,
        }
    }

    /// +1 for right support, -1 for left: multiply a right-support lateral quantity by this.
    pub fn y_sign(self) -> f64 {
        match self {
            Side::Right => 1.0,
            Side::Left => -1.0,
        }
    }

    /// Lower-case name (`"right"`, `"left"`).
    pub fn name(self) -> &'static str {
        match self {
            Side::Right => "right",
            Side::Left => "left",
        }
    }
}

impl std::str::FromStr for Side {
    type Err = InputError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "right" | "r" => Ok(Side::Right),
            "left" | "l" => Ok(Side::Left),
            other => Err(InputError::new(format!(
                "support side must be \"right\" or \"left\", got {other:?}"
            ))),
        }
    }
}

/// A closed interval `[min, max]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Interval {
    /// Lower bound.
    pub min: f64,
    /// Upper bound.
    pub max: f64,
}

impl Interval {
    /// `[min, max]`.
    pub const fn new(min: f64, max: f64) -> Self {
        Self { min, max }
    }
    /// `[-max, -min]`: the interval mirrored through zero.
    pub fn mirrored(self) -> Self {
        Self::new(-self.max, -self.min)
    }
    /// True if `min <= v <= max` (with a tolerance).
    pub fn contains(self, v: f64, tol: f64) -> bool {
        v >= self.min - tol && v <= self.max + tol
    }
    /// Width `max - min`.
    pub fn width(self) -> f64 {
        self.max - self.min
    }
}

/// The largest change of heading of one step, by the foot that steps (rad, both positive).
///
/// A step of the foot on the **inside** of a turn opens the feet: the swing foot turns away
/// from the stance foot (toes apart; a left foot turning left, a right foot turning right).
/// A step of the foot on the **outside** closes them: the swing foot turns towards the
/// stance foot (toes together), which the legs and the soles allow less of. Standing on
/// the right foot, the allowed change of heading of the left foot is
/// `[-outer, +inner]`; standing on the left foot, that of the right foot is `[-inner, +outer]`.
/// The paper gives none (it walks straight): the defaults, 25 degrees inner and 15 degrees
/// outer, are the project's stated assumption, written in the shipped robot files.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TurnLimits {
    /// Largest heading change of the inner foot's step (rad).
    pub inner_rad: f64,
    /// Largest heading change of the outer foot's step (rad).
    pub outer_rad: f64,
}

impl TurnLimits {
    /// The defaults (25 and 15 degrees) used when a robot file gives none.
    pub const DEFAULT_INNER_DEG: f64 = 25.0;
    /// See [`TurnLimits::DEFAULT_INNER_DEG`].
    pub const DEFAULT_OUTER_DEG: f64 = 15.0;

    /// The defaults.
    pub fn default_limits() -> Self {
        TurnLimits {
            inner_rad: Self::DEFAULT_INNER_DEG.to_radians(),
            outer_rad: Self::DEFAULT_OUTER_DEG.to_radians(),
        }
    }

    /// The allowed change of heading `yaw(swing) - yaw(stance)` standing on `stance`.
    pub fn range(&self, stance: Side) -> Interval {
        match stance {
            Side::Right => Interval::new(-self.outer_rad, self.inner_rad),
            Side::Left => Interval::new(-self.inner_rad, self.outer_rad),
        }
    }
}

impl Default for TurnLimits {
    fn default() -> Self {
        Self::default_limits()
    }
}

/// The timing of one step: its duration `T` and its double-support share `T_d / T` (eq. 18).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StepTiming {
    /// Step duration T (s).
    pub step_time_s: f64,
    /// `T_d / T`.
    pub double_support_ratio: f64,
}

impl StepTiming {
    /// The robot's own timing.
    pub fn of(robot: &Robot) -> Self {
        StepTiming {
            step_time_s: robot.step_time_s,
            double_support_ratio: robot.double_support_ratio,
        }
    }

    /// `robot` with this step time and double-support ratio.
    pub fn apply(&self, robot: &Robot) -> Robot {
        let mut r = robot.clone();
        r.step_time_s = self.step_time_s;
        r.double_support_ratio = self.double_support_ratio;
        r
    }

    /// Both values within their documented bounds ([`STEP_TIME_RANGE_S`],
    /// [`DOUBLE_SUPPORT_RATIO_RANGE`]); the error names `step_time_s` or
    /// `double_support_ratio`.
    pub fn check(&self) -> Result<(), InputError> {
        check_in_range(
            "step_time_s",
            self.step_time_s,
            STEP_TIME_RANGE_S,
            "s",
            "the step duration T",
        )?;
        check_in_range(
            "double_support_ratio",
            self.double_support_ratio,
            DOUBLE_SUPPORT_RATIO_RANGE,
            "",
            "T_d / T (eq. 18)",
        )?;
        Ok(())
    }
}

/// Physical parameters of one biped, as the method uses them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Robot {
    /// Short name (`walker2`, `coman`).
    pub name: String,
    /// Gravitational acceleration g (m/s^2).
    pub gravity_mps2: f64,
    /// Friction coefficient u of eq. (25) (dimensionless).
    pub friction_coefficient: f64,
    /// Step duration T (s).
    pub step_time_s: f64,
    /// Double-support share of a step, `T_d / T` (eq. 18; the paper uses 0.2).
    pub double_support_ratio: f64,
    /// Nominal LIP height z_c above the support foothold (m), eq. (1), (42)-(44).
    pub nominal_com_height_m: f64,
    /// Step length of the demonstrated/nominal gait (m).
    pub nominal_step_length_m: f64,
    /// Step width |l_y| of the demonstrated/nominal gait (m).
    pub nominal_step_width_m: f64,
    /// Step length bounds l_x (m): next foothold minus support foothold, in x.
    pub step_length_m: Interval,
    /// Step width bounds l_y (m) for right support (positive: swing foot to +y).
    pub step_width_right_m: Interval,
    /// Sole rectangle r_x (m): CoP minus foothold centre, in x.
    pub foot_x_m: Interval,
    /// Sole rectangle r_y (m) of the right foot.
    pub foot_y_right_m: Interval,
    /// Natural-frequency bounds `omega_lo <= omega <= omega_hi` (1/s), eq. (10).
    pub omega_per_s: Interval,
    /// Bounds on `c_z - d_z` (m), eq. (23).
    pub height_m: Interval,
    /// Largest height difference between consecutive footholds (m). Defaults to the width of
    /// [`Robot::height_m`], the most for which (23) can hold over both feet in double support.
    pub max_step_rise_m: f64,
    /// Turning limits per step (rad): the largest change of heading between consecutive
    /// feet, `yaw(swing) - yaw(stance)` measured from the stance foot (issue 16).
    pub turn: TurnLimits,
    /// Free-text provenance of the numbers (which table, which scaling).
    pub source: String,
}

impl Robot {
    /// Double-support time T_d (s).
    pub fn double_support_time_s(&self) -> f64 {
        self.double_support_ratio * self.step_time_s
    }

    /// Nominal LIP natural frequency `omega_0 = sqrt(g / z_c)` (eq. 1).
    pub fn omega0(&self) -> f64 {
        (self.gravity_mps2 / self.nominal_com_height_m).sqrt()
    }

    /// Step width bounds l_y for the given support side.
    pub fn step_width(&self, side: Side) -> Interval {
        match side {
            Side::Right => self.step_width_right_m,
            Side::Left => self.step_width_right_m.mirrored(),
        }
    }

    /// Sole rectangle r_y of the given foot.
    pub fn foot_y(&self, foot: Side) -> Interval {
        match foot {
            Side::Right => self.foot_y_right_m,
            Side::Left => self.foot_y_right_m.mirrored(),
        }
    }

    /// Walker2 with the numbers of Table I (T, z_c and the demonstrated gait from Section
    /// VII-A; u = 0.6 as docs/method.md section 10 decides).
    pub fn walker2() -> Self {
        Robot {
            name: "walker2".into(),
            gravity_mps2: 9.81,
            friction_coefficient: 0.6,
            step_time_s: 0.7,
            double_support_ratio: 0.2,
            nominal_com_height_m: 0.61,
            nominal_step_length_m: 0.1,
            nominal_step_width_m: 0.2,
            step_length_m: Interval::new(-0.15, 0.35),
            step_width_right_m: Interval::new(0.18, 0.30),
            foot_x_m: Interval::new(-0.11, 0.15),
            foot_y_right_m: Interval::new(-0.08, 0.08),
            omega_per_s: Interval::new(3.4, 5.1),
            height_m: Interval::new(0.51, 0.71),
            max_step_rise_m: 0.2,
            turn: TurnLimits::default_limits(),
            source: "paper Table I; T, z_c from Section VII-A; u = 0.6 (docs/method.md section 10)"
                .into(),
        }
    }

    /// The robot files shipped under `robots/`, by name (`walker2`, `coman`).
    pub fn builtin(name: &str) -> Option<Self> {
        let text = match name {
            "walker2" => include_str!("../../robots/walker2.toml"),
            "coman" => include_str!("../../robots/coman.toml"),
            _ => return None,
        };
        Self::from_toml_str(text, Some(Path::new(&format!("robots/{name}.toml")))).ok()
    }

    /// Names of the built-in robots.
    pub const BUILTIN: [&'static str; 2] = ["walker2", "coman"];

    /// A built-in robot by name only (never reads a file), with the error of
    /// [`Robot::resolve`].
    pub fn resolve_builtin(name: &str) -> Result<Self, InputError> {
        Self::builtin(name).ok_or_else(|| {
            InputError::field(
                "robot",
                format!(
                    "unknown robot {name:?}: expected a built-in robot ({})",
                    Self::BUILTIN.join(", ")
                ),
            )
        })
    }

    /// A built-in robot by name, or a robot file by path.
    pub fn resolve(name_or_path: &str) -> Result<Self, InputError> {
        if let Some(r) = Self::builtin(name_or_path) {
            return Ok(r);
        }
        let p = Path::new(name_or_path);
        if p.exists() {
            return Self::from_file(p);
        }
        Err(InputError::field(
            "robot",
            format!(
                "unknown robot {name_or_path:?}: not a built-in robot ({}) and no such file",
                Self::BUILTIN.join(", ")
            ),
        ))
    }

    /// Load and validate a robot file.
    pub fn from_file(path: &Path) -> Result<Self, InputError> {
        let text = read_text(path)?;
        Self::from_toml_str(&text, Some(path))
    }

    /// Parse and validate robot TOML text (`path` only labels errors).
    pub fn from_toml_str(text: &str, path: Option<&Path>) -> Result<Self, InputError> {
        let file: RobotFile = parse_toml(text, path)?;
        let robot = file.into_robot();
        robot.validate().map_err(|(table, key, err)| {
            let err = locate(err, text, table, 0, key);
            match path {
                Some(p) => err.in_file(p),
                None => err,
            }
        })?;
        Ok(robot)
    }

    /// The robot as TOML in the documented file format.
    pub fn to_toml_string(&self) -> String {
        let f = RobotFile::from_robot(self);
        toml::to_string(&f).unwrap_or_default()
    }

    /// Check signs, orderings and the mutual consistency the method relies on. The error
    /// names the TOML table and key of the offending field.
    pub fn validate(&self) -> Result<(), (&'static str, &'static str, InputError)> {
        fn positive(
            v: f64,
            table: &'static str,
            key: &'static str,
        ) -> Result<(), (&'static str, &'static str, InputError)> {
            if !(v.is_finite() && v > 0.0) {
                let name = if table.is_empty() {
                    key.to_string()
                } else {
                    format!("{table}.{key}")
                };
                return Err((
                    table,
                    key,
                    InputError::field(name, format!("must be a positive number, got {v}")),
                ));
            }
            Ok(())
        }
        fn ordered(
            iv: Interval,
            table: &'static str,
            min_key: &'static str,
            max_key: &'static str,
        ) -> Result<(), (&'static str, &'static str, InputError)> {
            for (v, key) in [(iv.min, min_key), (iv.max, max_key)] {
                if !v.is_finite() {
                    return Err((
                        table,
                        key,
                        InputError::field(
                            format!("{table}.{key}"),
                            format!("must be finite, got {v}"),
                        ),
                    ));
                }
            }
            if iv.min >= iv.max {
                return Err((
                    table,
                    max_key,
                    InputError::field(
                        format!("{table}.{max_key}"),
                        format!(
                            "must be greater than {table}.{min_key} = {}, got {}",
                            iv.min, iv.max
                        ),
                    ),
                ));
            }
            Ok(())
        }
        if self.name.trim().is_empty() {
            return Err(("", "name", InputError::field("name", "must not be empty")));
        }
        // Every number within its documented range first (`model::limits`), so that the
        // checks of consistency below only see plausible values.
        use crate::model::limits::{
            FRICTION_RANGE, GRAVITY_RANGE_MPS2, OMEGA_RANGE_PER_S, ROBOT_LENGTH_RANGE_M,
        };
        let (len, om) = (ROBOT_LENGTH_RANGE_M, OMEGA_RANGE_PER_S);
        let ranged: [(f64, &'static str, &'static str, Interval, &str, &str); 20] = [
            (
                self.gravity_mps2,
                "",
                "gravity_mps2",
                GRAVITY_RANGE_MPS2,
                "m/s^2",
                "g",
            ),
            (
                self.friction_coefficient,
                "",
                "friction_coefficient",
                FRICTION_RANGE,
                "",
                "the friction coefficient u (eq. 25)",
            ),
            (
                self.step_time_s,
                "gait",
                "step_time_s",
                STEP_TIME_RANGE_S,
                "s",
                "the step duration T",
            ),
            (
                self.double_support_ratio,
                "gait",
                "double_support_ratio",
                DOUBLE_SUPPORT_RATIO_RANGE,
                "",
                "T_d / T (eq. 18)",
            ),
            (
                self.nominal_com_height_m,
                "gait",
                "nominal_com_height_m",
                len,
                "m",
                "z_c",
            ),
            (
                self.nominal_step_length_m,
                "gait",
                "nominal_step_length_m",
                len,
                "m",
                "a length",
            ),
            (
                self.nominal_step_width_m,
                "gait",
                "nominal_step_width_m",
                len,
                "m",
                "a length",
            ),
            (
                self.step_length_m.min,
                "step_limits",
                "length_min_m",
                len,
                "m",
                "a length",
            ),
            (
                self.step_length_m.max,
                "step_limits",
                "length_max_m",
                len,
                "m",
                "a length",
            ),
            (
                self.step_width_right_m.min,
                "step_limits",
                "width_min_m",
                len,
                "m",
                "a length",
            ),
            (
                self.step_width_right_m.max,
                "step_limits",
                "width_max_m",
                len,
                "m",
                "a length",
            ),
            (
                self.max_step_rise_m,
                "step_limits",
                "max_rise_m",
                len,
                "m",
                "a length",
            ),
            (self.foot_x_m.min, "foot", "x_min_m", len, "m", "a length"),
            (self.foot_x_m.max, "foot", "x_max_m", len, "m", "a length"),
            (
                self.foot_y_right_m.min,
                "foot",
                "y_min_m",
                len,
                "m",
                "a length",
            ),
            (
                self.foot_y_right_m.max,
                "foot",
                "y_max_m",
                len,
                "m",
                "a length",
            ),
            (
                self.omega_per_s.min,
                "omega",
                "min_per_s",
                om,
                "1/s",
                "omega (eq. 10)",
            ),
            (
                self.omega_per_s.max,
                "omega",
                "max_per_s",
                om,
                "1/s",
                "omega (eq. 10)",
            ),
            (
                self.height_m.min,
                "height",
                "min_m",
                len,
                "m",
                "a height (eq. 23)",
            ),
            (
                self.height_m.max,
                "height",
                "max_m",
                len,
                "m",
                "a height (eq. 23)",
            ),
        ];
        for (v, table, key, range, unit, what) in ranged {
            let field = if table.is_empty() {
                key.to_string()
            } else {
                format!("{table}.{key}")
            };
            check_in_range(&field, v, range, unit, what).map_err(|e| (table, key, e))?;
        }
        positive(self.nominal_com_height_m, "gait", "nominal_com_height_m")?;
        positive(self.nominal_step_width_m, "gait", "nominal_step_width_m")?;
        ordered(
            self.step_length_m,
            "step_limits",
            "length_min_m",
            "length_max_m",
        )?;
        ordered(
            self.step_width_right_m,
            "step_limits",
            "width_min_m",
            "width_max_m",
        )?;
        if self.step_width_right_m.min <= 0.0 {
            return Err((
                "step_limits",
                "width_min_m",
                InputError::field(
                    "step_limits.width_min_m",
                    format!(
                        "must be positive (right support steps to +y; feet must not cross), got {}",
                        self.step_width_right_m.min
                    ),
                ),
            ));
        }
        ordered(self.foot_x_m, "foot", "x_min_m", "x_max_m")?;
        ordered(self.foot_y_right_m, "foot", "y_min_m", "y_max_m")?;
        for (iv, a, b) in [
            (self.foot_x_m, "x_min_m", "x_max_m"),
            (self.foot_y_right_m, "y_min_m", "y_max_m"),
        ] {
            if iv.min > 0.0 || iv.max < 0.0 {
                return Err((
                    "foot",
                    a,
                    InputError::field(
                        format!("foot.{a}"),
                        format!(
                            "the sole rectangle [{a}, {b}] = [{}, {}] must contain the foothold centre 0",
                            iv.min, iv.max
                        ),
                    ),
                ));
            }
        }
        ordered(self.omega_per_s, "omega", "min_per_s", "max_per_s")?;
        positive(self.omega_per_s.min, "omega", "min_per_s")?;
        ordered(self.height_m, "height", "min_m", "max_m")?;
        positive(self.height_m.min, "height", "min_m")?;
        positive(self.max_step_rise_m, "step_limits", "max_rise_m")?;
        if self.max_step_rise_m > self.height_m.width() + 1e-12 {
            return Err((
                "step_limits",
                "max_rise_m",
                InputError::field(
                    "step_limits.max_rise_m",
                    format!(
                        "must be at most height.max_m - height.min_m = {:.4} m (a larger rise cannot keep eq. (23) on both feet in double support), got {}",
                        self.height_m.width(),
                        self.max_step_rise_m
                    ),
                ),
            ));
        }
        for (v, key) in [
            (self.turn.inner_rad, "turn_inner_max_deg"),
            (self.turn.outer_rad, "turn_outer_max_deg"),
        ] {
            if !(v.is_finite() && (0.0..=std::f64::consts::FRAC_PI_2).contains(&v)) {
                return Err((
                    "step_limits",
                    key,
                    InputError::field(
                        format!("step_limits.{key}"),
                        format!(
                            "must lie in [0, 90] degrees (the change of heading of one step), got {}",
                            v.to_degrees()
                        ),
                    ),
                ));
            }
        }
        if !self
            .step_length_m
            .contains(self.nominal_step_length_m, 1e-12)
        {
            return Err((
                "gait",
                "nominal_step_length_m",
                InputError::field(
                    "gait.nominal_step_length_m",
                    format!(
                        "the nominal step length {} m must lie inside the step length limits [{}, {}] m",
                        self.nominal_step_length_m, self.step_length_m.min, self.step_length_m.max
                    ),
                ),
            ));
        }
        if !self
            .step_width_right_m
            .contains(self.nominal_step_width_m, 1e-12)
        {
            return Err((
                "gait",
                "nominal_step_width_m",
                InputError::field(
                    "gait.nominal_step_width_m",
                    format!(
                        "the nominal step width {} m must lie inside the step width limits [{}, {}] m",
                        self.nominal_step_width_m,
                        self.step_width_right_m.min,
                        self.step_width_right_m.max
                    ),
                ),
            ));
        }
        let zc = self.nominal_com_height_m;
        if !self.height_m.contains(zc, 0.0) {
            return Err((
                "gait",
                "nominal_com_height_m",
                InputError::field(
                    "gait.nominal_com_height_m",
                    format!(
                        "z_c = {zc} must lie inside height [{}, {}]",
                        self.height_m.min, self.height_m.max
                    ),
                ),
            ));
        }
        let w0 = self.omega0();
        if !self.omega_per_s.contains(w0, 0.0) {
            return Err((
                "omega",
                "min_per_s",
                InputError::field(
                    "omega.min_per_s",
                    format!(
                        "the nominal omega_0 = sqrt(g / z_c) = {w0:.4} 1/s must lie inside [{}, {}] (eq. 10)",
                        self.omega_per_s.min, self.omega_per_s.max
                    ),
                ),
            ));
        }
        Ok(())
    }
}

/// The on-disk layout of a robot file (all units in the key names).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RobotFile {
    name: String,
    #[serde(default)]
    source: String,
    #[serde(default = "default_g")]
    gravity_mps2: f64,
    friction_coefficient: f64,
    gait: GaitTable,
    step_limits: StepTable,
    foot: FootTable,
    omega: OmegaTable,
    height: HeightTable,
}

fn default_g() -> f64 {
    9.81
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct GaitTable {
    step_time_s: f64,
    double_support_ratio: f64,
    nominal_com_height_m: f64,
    nominal_step_length_m: f64,
    nominal_step_width_m: f64,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct StepTable {
    length_min_m: f64,
    length_max_m: f64,
    width_min_m: f64,
    width_max_m: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    max_rise_m: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    turn_inner_max_deg: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    turn_outer_max_deg: Option<f64>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FootTable {
    x_min_m: f64,
    x_max_m: f64,
    y_min_m: f64,
    y_max_m: f64,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct OmegaTable {
    min_per_s: f64,
    max_per_s: f64,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct HeightTable {
    min_m: f64,
    max_m: f64,
}

impl RobotFile {
    fn into_robot(self) -> Robot {
        let height = Interval::new(self.height.min_m, self.height.max_m);
        Robot {
            name: self.name,
            gravity_mps2: self.gravity_mps2,
            friction_coefficient: self.friction_coefficient,
            step_time_s: self.gait.step_time_s,
            double_support_ratio: self.gait.double_support_ratio,
            nominal_com_height_m: self.gait.nominal_com_height_m,
            nominal_step_length_m: self.gait.nominal_step_length_m,
            nominal_step_width_m: self.gait.nominal_step_width_m,
            step_length_m: Interval::new(
                self.step_limits.length_min_m,
                self.step_limits.length_max_m,
            ),
            step_width_right_m: Interval::new(
                self.step_limits.width_min_m,
                self.step_limits.width_max_m,
            ),
            foot_x_m: Interval::new(self.foot.x_min_m, self.foot.x_max_m),
            foot_y_right_m: Interval::new(self.foot.y_min_m, self.foot.y_max_m),
            omega_per_s: Interval::new(self.omega.min_per_s, self.omega.max_per_s),
            max_step_rise_m: self.step_limits.max_rise_m.unwrap_or(height.width()),
            turn: TurnLimits {
                inner_rad: self
                    .step_limits
                    .turn_inner_max_deg
                    .unwrap_or(TurnLimits::DEFAULT_INNER_DEG)
                    .to_radians(),
                outer_rad: self
                    .step_limits
                    .turn_outer_max_deg
                    .unwrap_or(TurnLimits::DEFAULT_OUTER_DEG)
                    .to_radians(),
            },
            height_m: height,
            source: self.source,
        }
    }

    fn from_robot(r: &Robot) -> Self {
        RobotFile {
            name: r.name.clone(),
            source: r.source.clone(),
            gravity_mps2: r.gravity_mps2,
            friction_coefficient: r.friction_coefficient,
            gait: GaitTable {
                step_time_s: r.step_time_s,
                double_support_ratio: r.double_support_ratio,
                nominal_com_height_m: r.nominal_com_height_m,
                nominal_step_length_m: r.nominal_step_length_m,
                nominal_step_width_m: r.nominal_step_width_m,
            },
            step_limits: StepTable {
                length_min_m: r.step_length_m.min,
                length_max_m: r.step_length_m.max,
                width_min_m: r.step_width_right_m.min,
                width_max_m: r.step_width_right_m.max,
                max_rise_m: Some(r.max_step_rise_m),
                turn_inner_max_deg: Some(r.turn.inner_rad.to_degrees()),
                turn_outer_max_deg: Some(r.turn.outer_rad.to_degrees()),
            },
            foot: FootTable {
                x_min_m: r.foot_x_m.min,
                x_max_m: r.foot_x_m.max,
                y_min_m: r.foot_y_right_m.min,
                y_max_m: r.foot_y_right_m.max,
            },
            omega: OmegaTable {
                min_per_s: r.omega_per_s.min,
                max_per_s: r.omega_per_s.max,
            },
            height: HeightTable {
                min_m: r.height_m.min,
                max_m: r.height_m.max,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn walker2_is_valid_and_roundtrips() {
        let r = Robot::walker2();
        assert!(r.validate().is_ok());
        let text = r.to_toml_string();
        let back = Robot::from_toml_str(&text, None).expect("roundtrip");
        assert_eq!(back, r);
    }

    #[test]
    fn shipped_robot_files_load() {
        let w = Robot::builtin("walker2").expect("walker2");
        let mut expected = Robot::walker2();
        expected.source = w.source.clone();
        assert_eq!(w, expected);
        let c = Robot::builtin("coman").expect("coman");
        assert_eq!(c.step_time_s, 0.8);
        assert!(Robot::resolve("no-such-robot").is_err());
    }

    #[test]
    fn unordered_bounds_are_refused_with_line_and_field() {
        let text = Robot::walker2()
            .to_toml_string()
            .replace("x_max_m = 0.15", "x_max_m = -0.2");
        let err = Robot::from_toml_str(&text, Some(Path::new("bad.toml"))).unwrap_err();
        let expected_line = text
            .lines()
            .position(|l| l.starts_with("x_max_m"))
            .map(|i| i + 1);
        assert_eq!(err.line, expected_line);
        assert_eq!(err.field.as_deref(), Some("foot.x_max_m"));
        assert!(err.to_string().starts_with("bad.toml:"), "{err}");
    }

    #[test]
    fn unknown_key_is_refused() {
        let text = Robot::walker2()
            .to_toml_string()
            .replace("[foot]", "[foot]\nheel_m = 0.1");
        let err = Robot::from_toml_str(&text, None).unwrap_err();
        assert!(err.message.contains("heel_m"), "{err}");
        assert!(err.line.is_some());
    }

    #[test]
    fn mirrored_bounds_for_left_support() {
        let r = Robot::walker2();
        assert_eq!(r.step_width(Side::Left), Interval::new(-0.30, -0.18));
        assert_eq!(r.foot_y(Side::Left), Interval::new(-0.08, 0.08));
    }
}

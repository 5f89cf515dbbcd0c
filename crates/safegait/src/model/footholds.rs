//! Footholds of one two-step plan (`d^{i-1}`, `d^i`, `d^{i+1}`, docs/method.md section 1), the
//! built-in tasks of Section VII-B/C, and the footholds file format.

use std::path::Path;

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::model::InputError;
use crate::model::limits::{COORDINATE_RANGE_M, check_in_range};
use crate::model::robot::{Robot, Side};
use crate::model::toml_util::{locate, parse_toml, read_text};

/// The three footholds a plan needs (centres of the soles, world frame, metres), each with
/// a heading `yaw` (radians about z, 0 = the foot faces +x; issue 16).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Footholds {
    /// `d^{i-1}`: where the swing foot lifts off (the other foot than `current`).
    pub previous: Vector3<f64>,
    /// `d^i`: the support foot during the first step.
    pub current: Vector3<f64>,
    /// `d^{i+1}`: where the swing foot lands and where the robot must be able to stop.
    pub next: Vector3<f64>,
    /// Which foot `current` is.
    pub support: Side,
    /// Headings of `previous`, `current` and `next` (rad, about z, 0 = facing +x): the
    /// sole of each foot is its rectangle rotated by its yaw about its centre.
    pub yaw: [f64; 3],
}

/// Built-in tasks of the paper (Section VII-B/C, docs/method.md section 11).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Task {
    /// Flat ground, constant height 0.61 m, step length 0.15 m.
    Task1,
    /// Step lengths 0.25 then 0.20 m, step heights +0.07 then -0.07 m.
    Task2,
}

impl Task {
    /// `task1` / `task2`.
    pub fn name(self) -> &'static str {
        match self {
            Task::Task1 => "task1",
            Task::Task2 => "task2",
        }
    }

    /// The task's footholds for a robot with nominal step width `|l_y|`, right support.
    ///
    /// Resolution (docs/method.md section 11): the paper's "current" and "next" step lengths are
    /// `d^i - d^{i-1}` and `d^{i+1} - d^i`, and likewise for the step heights, so for Task 2
    /// `d^{i-1} = (0, w/2, 0)`, `d^i = (0.25, -w/2, 0.07)`, `d^{i+1} = (0.45, w/2, 0)`.
    pub fn footholds(self, robot: &Robot) -> Footholds {
        let w = robot.nominal_step_width_m;
        let (l1, l2, h1, h2) = match self {
            Task::Task1 => (0.15, 0.15, 0.0, 0.0),
            Task::Task2 => (0.25, 0.20, 0.07, -0.07),
        };
        Footholds {
            previous: Vector3::new(0.0, w / 2.0, 0.0),
            current: Vector3::new(l1, -w / 2.0, h1),
            next: Vector3::new(l1 + l2, w / 2.0, h1 + h2),
            support: Side::Right,
            yaw: [0.0; 3],
        }
    }
}

impl std::str::FromStr for Task {
    type Err = InputError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "task1" => Ok(Task::Task1),
            "task2" => Ok(Task::Task2),
            other => Err(InputError::field(
                "task",
                format!("unknown task {other:?}; expected task1 or task2"),
            )),
        }
    }
}

/// On-disk layout of a footholds file.
#[derive(Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct FootholdsFile {
    previous: Point,
    current: Point,
    next: Point,
    support: Side,
}

/// A foothold in a file: `[x, y, z]` (yaw 0) or `[x, y, z, yaw]` (yaw in radians).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(try_from = "Vec<f64>", into = "Vec<f64>")]
pub struct Point {
    /// `[x, y, z]` (m).
    pub position: [f64; 3],
    /// Heading (rad).
    pub yaw: f64,
}

impl TryFrom<Vec<f64>> for Point {
    type Error = String;
    fn try_from(v: Vec<f64>) -> Result<Self, Self::Error> {
        match v.as_slice() {
            [x, y, z] => Ok(Point {
                position: [*x, *y, *z],
                yaw: 0.0,
            }),
            [x, y, z, yaw] => Ok(Point {
                position: [*x, *y, *z],
                yaw: *yaw,
            }),
            other => Err(format!(
                "a foothold is [x, y, z] in metres or [x, y, z, yaw] with yaw in radians, got {} numbers",
                other.len()
            )),
        }
    }
}

impl From<Point> for Vec<f64> {
    /// Three numbers for yaw 0 (the format before headings), four otherwise.
    fn from(p: Point) -> Self {
        let mut v = p.position.to_vec();
        if p.yaw != 0.0 {
            v.push(p.yaw);
        }
        v
    }
}

/// `a - b` wrapped into `(-pi, pi]` (the change of heading from `b` to `a`).
pub fn yaw_difference(a: f64, b: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let d = a - b;
    if d > -PI && d <= PI {
        return d;
    }
    let w = d.rem_euclid(TAU);
    if w > PI { w - TAU } else { w }
}

impl Footholds {
    /// Load a footholds file: `previous`, `current`, `next` = `[x, y, z]` in metres, or
    /// `[x, y, z, yaw]` with the heading in radians (0 = facing +x), and `support = "right"`
    /// or `"left"`.
    pub fn from_file(path: &Path) -> Result<Self, InputError> {
        let text = read_text(path)?;
        Self::from_toml_str(&text, Some(path))
    }

    /// Parse footholds TOML text (`path` only labels errors). Values are checked for being
    /// finite; reachability is [`Footholds::check_reachable`].
    pub fn from_toml_str(text: &str, path: Option<&Path>) -> Result<Self, InputError> {
        let f: FootholdsFile = parse_toml(text, path)?;
        let label = |e: InputError| match path {
            Some(p) => e.in_file(p),
            None => e,
        };
        for (key, v) in [
            ("previous", f.previous),
            ("current", f.current),
            ("next", f.next),
        ] {
            let all = [v.position[0], v.position[1], v.position[2], v.yaw];
            if let Some(bad) = all.iter().find(|x| !x.is_finite()) {
                return Err(label(locate(
                    InputError::field(key, format!("coordinates must be finite, got {bad}")),
                    text,
                    "",
                    0,
                    key,
                )));
            }
            for x in v.position {
                check_in_range(key, x, COORDINATE_RANGE_M, "m", "a coordinate")
                    .map_err(|e| label(locate(e, text, "", 0, key)))?;
            }
        }
        Ok(Footholds {
            previous: Vector3::from(f.previous.position),
            current: Vector3::from(f.current.position),
            next: Vector3::from(f.next.position),
            support: f.support,
            yaw: [f.previous.yaw, f.current.yaw, f.next.yaw],
        })
    }

    /// Axis-aligned footholds (every yaw 0), as before headings existed.
    pub fn aligned(
        previous: Vector3<f64>,
        current: Vector3<f64>,
        next: Vector3<f64>,
        support: Side,
    ) -> Self {
        Footholds {
            previous,
            current,
            next,
            support,
            yaw: [0.0; 3],
        }
    }

    /// True when some foot has a heading other than 0.
    pub fn has_yaw(&self) -> bool {
        self.yaw.iter().any(|y| *y != 0.0)
    }

    /// The footholds rotated by `angle` (rad) about the vertical axis through `pivot` (only
    /// its x and y matter): positions turned about it and every heading increased by `angle`.
    pub fn rotated(&self, angle: f64, pivot: Vector3<f64>) -> Footholds {
        let (s, c) = angle.sin_cos();
        let r = |v: Vector3<f64>| {
            let (dx, dy) = (v.x - pivot.x, v.y - pivot.y);
            Vector3::new(pivot.x + c * dx - s * dy, pivot.y + s * dx + c * dy, v.z)
        };
        Footholds {
            previous: r(self.previous),
            current: r(self.current),
            next: r(self.next),
            support: self.support,
            yaw: self.yaw.map(|y| y + angle),
        }
    }

    /// The footholds as TOML in the documented format.
    pub fn to_toml_string(&self) -> String {
        let point = |v: Vector3<f64>, yaw: f64| Point {
            position: v.into(),
            yaw,
        };
        let f = FootholdsFile {
            previous: point(self.previous, self.yaw[0]),
            current: point(self.current, self.yaw[1]),
            next: point(self.next, self.yaw[2]),
            support: self.support,
        };
        toml::to_string(&f).unwrap_or_default()
    }

    /// Check that both steps of the plan are within the robot's reach: the step that put
    /// `current` down (made while standing on `previous`) and the step to `next` (made while
    /// standing on `current`), in length, width (feet must not cross) and rise.
    pub fn check_reachable(&self, robot: &Robot) -> Result<(), InputError> {
        super::reach::check_reach(robot, self).map_err(|e| InputError::field(e.step.to(), e.reason))
    }

    /// Footholds mirrored in y (for planning a left-support step in the right-support frame):
    /// headings change sign.
    pub fn mirrored(&self) -> Footholds {
        let m = |v: Vector3<f64>| Vector3::new(v.x, -v.y, v.z);
        Footholds {
            previous: m(self.previous),
            current: m(self.current),
            next: m(self.next),
            support: self.support.other(),
            yaw: self.yaw.map(|y| -y),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tasks_are_reachable_for_walker2() {
        let r = Robot::walker2();
        for t in [Task::Task1, Task::Task2] {
            t.footholds(&r).check_reachable(&r).expect("reachable");
        }
    }

    #[test]
    fn file_roundtrip_and_errors() {
        let r = Robot::walker2();
        let f = Task::Task2.footholds(&r);
        let back = Footholds::from_toml_str(&f.to_toml_string(), None).expect("parse");
        assert_eq!(back, f);
        // Yaw 0 is written as before: three numbers per foothold.
        assert!(!f.has_yaw());
        assert_eq!(
            f.to_toml_string().matches(',').count(),
            6,
            "{}",
            f.to_toml_string()
        );
        // With headings: four numbers, read back as written.
        let mut g = f;
        g.yaw = [0.1, -0.2, 0.3];
        let text = g.to_toml_string();
        assert_eq!(Footholds::from_toml_str(&text, None).expect("parse"), g);
        let f4 = Footholds::from_toml_str(
            "previous = [0,0.1,0]\ncurrent = [0.2,-0.1,0,0.5]\nnext=[0.4,0.1,0,-1.5]\nsupport=\"right\"\n",
            None,
        )
        .expect("parse");
        assert_eq!(f4.yaw, [0.0, 0.5, -1.5]);
        let err = Footholds::from_toml_str(
            "previous = [0,0,0]\ncurrent = [0,0]\nnext=[0,0,0]\nsupport=\"right\"\n",
            Some(Path::new("f.toml")),
        )
        .unwrap_err();
        assert_eq!(err.line, Some(2), "{err}");
        let err = Footholds::from_toml_str(
            "previous = [0,0,0]\ncurrent = [0,0,0,0.1,2]\nnext=[0,0,0]\nsupport=\"right\"\n",
            Some(Path::new("f.toml")),
        )
        .unwrap_err();
        assert_eq!(err.line, Some(2), "{err}");
        assert!(err.message.contains("[x, y, z, yaw]"), "{err}");
        let err = Footholds::from_toml_str(
            "previous = [0,0,0]\ncurrent = [0,0,0]\nnext=[0,0,0]\nsupport=\"up\"\n",
            None,
        )
        .unwrap_err();
        assert_eq!(err.line, Some(4), "{err}");
    }

    #[test]
    fn yaw_differences_wrap() {
        use std::f64::consts::PI;
        assert_eq!(yaw_difference(0.3, 0.1), 0.3 - 0.1);
        assert!((yaw_difference(3.0, -3.0) - (6.0 - 2.0 * PI)).abs() < 1e-15);
        assert!((yaw_difference(-3.0, 3.0) + (6.0 - 2.0 * PI)).abs() < 1e-15);
        assert!((yaw_difference(7.0, 0.0) - (7.0 - 2.0 * PI)).abs() < 1e-15);
        assert_eq!(yaw_difference(PI, 0.0), PI);
    }

    #[test]
    fn unreachable_steps_are_named() {
        let r = Robot::walker2();
        let mut f = Task::Task1.footholds(&r);
        f.next.x = f.current.x + 0.5;
        let err = f.check_reachable(&r).unwrap_err();
        assert_eq!(err.field.as_deref(), Some("next"));
        let mut f = Task::Task1.footholds(&r);
        f.next.y = f.current.y - 0.05;
        let err = f.check_reachable(&r).unwrap_err();
        assert!(err.message.contains("cross"), "{err}");
        let mut f = Task::Task1.footholds(&r);
        f.current.z = 0.3;
        let err = f.check_reachable(&r).unwrap_err();
        assert_eq!(err.field.as_deref(), Some("current"));
    }
}

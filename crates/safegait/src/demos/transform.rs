//! Transforms of demonstrations: mirroring to the other support side (docs/method.md section 1)
//! and kinematic scaling to another robot (paper Remark 3 and Section VII-E, docs/method.md
//! section 9).

use crate::model::InputError;
use crate::model::robot::Robot;
use crate::model::state::{ACC, POS, VEL, mirror_eta};

use super::{DemoSet, Demonstration};

/// Factors of a kinematic scaling: positions `x -> s_x x`, `y -> s_y y`, `z -> s_z z`, time
/// `t -> s_t t`; velocities then scale by `s / s_t` and accelerations by `s / s_t^2`, so that
/// the scaled derivatives are the derivatives of the scaled positions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScaleFactors {
    /// Forward (x) factor.
    pub x: f64,
    /// Lateral (y) factor.
    pub y: f64,
    /// Vertical (z) factor.
    pub z: f64,
    /// Time factor.
    pub t: f64,
}

impl ScaleFactors {
    /// Remark 3 / Section VII-E: x by the nominal step-length ratio, y by the nominal
    /// step-width ratio, z by the `z_c` ratio (heights are absolute above flat ground, so the
    /// whole CoM height scales with the legs) and time by the step-time ratio, from a set
    /// with step time `set_step_time_s` recorded on `source` to `target`.
    ///
    /// A robot whose nominal step length is zero or negative (stepping in place or
    /// backwards) gives no meaningful length ratio; x then scales with the `z_c` ratio (the
    /// leg-length ratio), the natural kinematic default.
    pub fn between(source: &Robot, target: &Robot, set_step_time_s: f64) -> ScaleFactors {
        let z = target.nominal_com_height_m / source.nominal_com_height_m;
        let x = if source.nominal_step_length_m > 0.0 && target.nominal_step_length_m > 0.0 {
            target.nominal_step_length_m / source.nominal_step_length_m
        } else {
            z
        };
        ScaleFactors {
            x,
            y: target.nominal_step_width_m / source.nominal_step_width_m,
            z,
            t: target.step_time_s / set_step_time_s,
        }
    }

    /// The inverse scaling.
    pub fn inverse(&self) -> ScaleFactors {
        ScaleFactors {
            x: 1.0 / self.x,
            y: 1.0 / self.y,
            z: 1.0 / self.z,
            t: 1.0 / self.t,
        }
    }
}

impl Demonstration {
    /// The demonstration for the other support side: y of position, velocity and
    /// acceleration negated (the canonical frame mirrors through the support foothold).
    pub fn mirrored(&self) -> Demonstration {
        Demonstration {
            name: self.name.clone(),
            t: self.t.clone(),
            eta: self.eta.iter().map(mirror_eta).collect(),
        }
    }

    /// The demonstration scaled by `f` (see [`ScaleFactors`]).
    pub fn scaled(&self, f: &ScaleFactors) -> Demonstration {
        let s = [f.x, f.y, f.z];
        let eta = self
            .eta
            .iter()
            .map(|e| {
                let mut o = *e;
                for k in 0..3 {
                    o[POS + k] = e[POS + k] * s[k];
                    o[VEL + k] = e[VEL + k] * s[k] / f.t;
                    o[ACC + k] = e[ACC + k] * s[k] / (f.t * f.t);
                }
                o
            })
            .collect();
        Demonstration {
            name: self.name.clone(),
            t: self.t.iter().map(|t| t * f.t).collect(),
            eta,
        }
    }
}

impl DemoSet {
    /// The set for the other support side ([`Demonstration::mirrored`] on every file).
    pub fn mirrored(&self) -> DemoSet {
        let mut generator = self.generator.clone();
        if let Some(g) = generator.as_mut() {
            g.transforms.push("mirrored".to_string());
        }
        DemoSet {
            source_robot: self.source_robot.clone(),
            step_time_s: self.step_time_s,
            support: self.support.other(),
            demos: self.demos.iter().map(Demonstration::mirrored).collect(),
            generator,
        }
    }

    /// Scale the set, recorded on `source`, kinematically to `target` (paper Remark 3,
    /// [`ScaleFactors::between`]). The time factor is taken from the set's own step time, so
    /// the result covers exactly `[0, 2 T_target]`; the end points `0` and `2T` stay exact.
    pub fn scaled_to(&self, source: &Robot, target: &Robot) -> DemoSet {
        let f = ScaleFactors::between(source, target, self.step_time_s);
        let note = format!(
            "scaled {} -> {} (x {:.6}, y {:.6}, z {:.6}, t {:.6})",
            source.name, target.name, f.x, f.y, f.z, f.t
        );
        self.rescaled(&f, &target.name, target.step_time_s, note)
    }

    /// Every demonstration scaled by `f`, the end point `2T` mapped exactly onto
    /// `2 step_time_s`: a set of `robot` with that step time, `note` among its transforms.
    fn rescaled(&self, f: &ScaleFactors, robot: &str, step_time_s: f64, note: String) -> DemoSet {
        let end = 2.0 * self.step_time_s;
        let new_end = 2.0 * step_time_s;
        let demos = self
            .demos
            .iter()
            .map(|d| {
                let mut s = d.scaled(f);
                for (t, t0) in s.t.iter_mut().zip(&d.t) {
                    if *t0 == end {
                        *t = new_end;
                    }
                }
                s
            })
            .collect();
        let mut generator = self.generator.clone();
        if let Some(g) = generator.as_mut() {
            g.transforms.push(note);
        }
        DemoSet {
            source_robot: robot.to_string(),
            step_time_s,
            support: self.support,
            demos,
            generator,
        }
    }

    /// The same demonstrations, slower or faster: a new set with step time `step_time_s`,
    /// every time multiplied by `step_time_s / self.step_time_s` and every velocity and
    /// acceleration divided by that factor and its square (positions unchanged; the end
    /// points `0` and `2T` stay exact). It keeps the set's robot and support side, records
    /// `time-scaled T -> T' s` among its transforms, and is checked against that timing
    /// like any set: a skill learns from it only for a robot whose step time is
    /// `step_time_s` (the walk's robot with the timing of its steps, docs/method.md
    /// section 13).
    pub fn time_scaled(&self, step_time_s: f64) -> DemoSet {
        if step_time_s == self.step_time_s {
            return self.clone();
        }
        let f = ScaleFactors {
            x: 1.0,
            y: 1.0,
            z: 1.0,
            t: step_time_s / self.step_time_s,
        };
        let note = format!(
            "time-scaled {} -> {} s",
            crate::model::num(self.step_time_s),
            crate::model::num(step_time_s)
        );
        self.rescaled(&f, &self.source_robot, step_time_s, note)
    }

    /// The set as demonstrations for `target`: unchanged if it was recorded on `target` (its
    /// step time must then equal the robot's), otherwise scaled from `source`, which must be
    /// the robot the set names.
    pub fn for_robot(&self, source: &Robot, target: &Robot) -> Result<DemoSet, InputError> {
        if self.source_robot == target.name {
            let tol = 1e-9 * target.step_time_s.abs().max(1.0);
            if (self.step_time_s - target.step_time_s).abs() > tol {
                return Err(InputError::field(
                    "step_time_s",
                    format!(
                        "the demonstrations' step time {} s disagrees with robot {:?}'s step \
                         time {} s; regenerate or rescale the demonstrations, or fix the robot",
                        self.step_time_s, target.name, target.step_time_s
                    ),
                ));
            }
            return Ok(self.clone());
        }
        if self.source_robot != source.name {
            return Err(InputError::field(
                "robot",
                format!(
                    "the demonstrations were recorded on {:?}, but the source robot given for \
                     scaling is {:?}",
                    self.source_robot, source.name
                ),
            ));
        }
        Ok(self.scaled_to(source, target))
    }
}

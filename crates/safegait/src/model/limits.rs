//! The documented range of every number an input file gives (robot, footholds, scenario,
//! demonstration manifest; `docs/bad-input.md`, `docs/scenarios.md`), and the one check that
//! refuses a value outside its range with the field named and the numbers printed by
//! [`num`].
//!
//! Why bounds and not only "finite": a finite but absurd value either exhausts the machine
//! (`count = 1000000000` footholds, `capture_steps = 1000000000`, hours of simulation after
//! `max_hold_s = 1e7`), makes learning or planning cost grow without a word (a step time of
//! 10 s), or is refused later by a check that cannot say which field was wrong (a step time
//! of 1e300 s blamed on the dense grid). Each range below says why it is what it is.

use super::error::{InputError, num};
use super::robot::Interval;

/// Step durations `T` a plan may have (s): the robot's own, a scenario's `[timing]` and every
/// step's. Below 0.4 s the first double support of a plan is too short to start a step from
/// the measured state (walks at 0.3 s replanned from states that were not capturable); above
/// 1.2 s learning and planning grow with the grids (docs/method.md section 9: the reference
/// grid has `2T / 25 ms + 1` times, at most 97, the dense grid `2T / 1 ms + 1`, at most 2401).
pub const STEP_TIME_RANGE_S: Interval = Interval::new(0.4, 1.2);

/// Double-support shares `T_d / T` a step may have (eq. 18; the paper uses 0.2). Below 0.1
/// the first double support (`T_d / 2`) leaves a few milliseconds to move the CoP from one
/// foot to the other; above 0.6 the swing takes less than 40 % of the step and less than
/// two thirds of its double support. Gaits use 0.15-0.25; push recovery may wait longer on
/// both feet (`[step_adjustment] double_support_ratios`, 0.5 on the stairs and coman-push).
pub const DOUBLE_SUPPORT_RATIO_RANGE: Interval = Interval::new(0.1, 0.6);

/// Gravity (m/s²): from the Moon's 1.6 to three times the Earth's.
pub const GRAVITY_RANGE_MPS2: Interval = Interval::new(1.0, 30.0);

/// Friction coefficient u of eq. (25).
pub const FRICTION_RANGE: Interval = Interval::new(0.001, 2.0);

/// Any length of a robot (sole, step limits, nominal step, heights; m): a biped's are below
/// a few metres.
pub const ROBOT_LENGTH_RANGE_M: Interval = Interval::new(-5.0, 5.0);

/// Natural frequencies omega of eq. (10) (1/s): `sqrt(g / z)` for heights from 1 cm to
/// 100 m at 1-30 m/s².
pub const OMEGA_RANGE_PER_S: Interval = Interval::new(0.1, 60.0);

/// World coordinates of footholds and start positions (m). Far beyond any walk, close
/// enough to the origin that a millimetre is still 12 significant digits.
pub const COORDINATE_RANGE_M: Interval = Interval::new(-1e3, 1e3);

/// One step of a scenario (length, width, rise, run, stone height; m): beyond any robot's
/// reach, which the reach check then refuses by foothold.
pub const STEP_RANGE_M: Interval = Interval::new(-10.0, 10.0);

/// Every value of a demonstration CSV (time in s, CoM position in m, velocity in m/s,
/// acceleration in m/s²): a CoM cycle of a biped is far inside; values near `f64::MAX`
/// overflowed the derivative estimate.
pub const DEMO_VALUE_RANGE: Interval = Interval::new(-1e3, 1e3);

/// Steps of one `[[steps]]` table (`count`, the length of `heights_m`).
pub const STEPS_PER_SEGMENT: (usize, usize) = (1, 100);

/// Footholds of a whole walk (two initial feet and every step): a walk of 200 steps takes
/// 200 plans, minutes at the longest step time.
pub const MAX_FOOTHOLDS: usize = 202;

/// GMM components (`[skill] components`): the shipped sets have 4 x 141 samples; beyond 32
/// components EM has fewer than 18 samples per component in 10 dimensions.
pub const COMPONENTS: (usize, usize) = (1, 32);

/// Steps `N` of the fall detector's capture regions (`[simulation] capture_steps`): 0 is the
/// sole alone, which a walking robot leaves in every single support (a fall on a nominal
/// walk); beyond 10 the sum of eq. (16) has converged to 1e-9 m for every robot in range.
pub const CAPTURE_STEPS: (usize, usize) = (1, 10);

/// How long a walk waits for the stop after its last plan (`[simulation] max_hold_s`; s).
pub const MAX_HOLD_RANGE_S: Interval = Interval::new(0.01, 10.0);

/// Speed below which the robot counts as stopped (`[simulation] stop_speed_mps`; m/s).
pub const STOP_SPEED_RANGE_MPS: Interval = Interval::new(1e-6, 0.1);

/// Robot mass (kg), for pushes given as impulses.
pub const MASS_RANGE_KG: Interval = Interval::new(1.0, 1000.0);

/// A push's impulse (N s) and velocity change (m/s): beyond the largest a biped survives
/// many times over.
pub const IMPULSE_RANGE_NS: Interval = Interval::new(0.0, 1000.0);
/// See [`IMPULSE_RANGE_NS`].
pub const PUSH_VELOCITY_RANGE_MPS: Interval = Interval::new(0.0, 10.0);
/// A push's direction (degrees from forward, counter-clockwise).
pub const DIRECTION_RANGE_DEG: Interval = Interval::new(-360.0, 360.0);

/// Controller gains (`[controller]`): DCM gain (1/s), height stiffness (1/s²) and damping
/// (1/s); beyond these the 1 kHz simulation is no longer a faithful integration.
pub const DCM_GAIN_RANGE_PER_S: Interval = Interval::new(0.01, 100.0);
/// See [`DCM_GAIN_RANGE_PER_S`].
pub const HEIGHT_KP_RANGE_PER_S2: Interval = Interval::new(0.01, 1e5);
/// See [`DCM_GAIN_RANGE_PER_S`].
pub const HEIGHT_KD_RANGE_PER_S: Interval = Interval::new(0.01, 1e3);

/// Radius of an `arc` segment (m): tighter than a turn on the spot is a `turn` segment.
pub const ARC_RADIUS_RANGE_M: Interval = Interval::new(0.05, 1e3);

/// Total heading change of a `turn` or `arc` segment (deg): two full turns.
pub const TURN_ANGLE_RANGE_DEG: Interval = Interval::new(-720.0, 720.0);

/// A heading (`yaw` of a foothold, `start.yaw`, rad): two full turns either way.
pub const YAW_RANGE_RAD: Interval =
    Interval::new(-4.0 * std::f64::consts::PI, 4.0 * std::f64::consts::PI);

/// Push detection band of `[step_adjustment] dcm_band_m` (m).
pub const DCM_BAND_RANGE_M: Interval = Interval::new(1e-3, 1.0);

/// Candidate grid spacing of `[step_adjustment] grid_m` (m): finer costs a plan per point.
pub const GRID_RANGE_M: Interval = Interval::new(0.005, 0.5);

/// Candidate footholds planned per decision, `[step_adjustment] max_plans`: each costs a plan.
pub const MAX_PLANS: (usize, usize) = (1, 10_000);

/// Bisections of the replan after a touchdown, `[step_adjustment] touchdown_bisections`
/// (each costs at most one plan; 0: the measured state only).
pub const TOUCHDOWN_BISECTIONS: (usize, usize) = (0, 10);

/// Narrowest CoM height window over both feet of a double support (m) that a step's rise
/// may leave (`height range - |rise|`, eq. 23 on both feet): the planner tightens the
/// vertical rows by 1e-6 m on each side, and a rise exactly at a limit equal to the height
/// range left no plan (issue 20, item 5).
pub const RISE_CLEARANCE_M: f64 = 1e-5;

/// `v` inside `range` (finite), else an error about `field` that prints the value and the
/// range with [`num`] and says what the value is (`what`).
pub fn check_in_range(
    field: &str,
    v: f64,
    range: Interval,
    unit: &str,
    what: &str,
) -> Result<f64, InputError> {
    if v.is_finite() && range.contains(v, 0.0) {
        return Ok(v);
    }
    let u = if unit.is_empty() {
        String::new()
    } else {
        format!(" {unit}")
    };
    Err(InputError::field(
        field,
        format!(
            "{what} must lie in [{}, {}]{u}, got {}",
            num(range.min),
            num(range.max),
            num(v)
        ),
    ))
}

/// `n` inside `min..=max`, else an error about `field` naming the range and `what` it is.
pub fn check_count(
    field: &str,
    n: usize,
    (min, max): (usize, usize),
    what: &str,
) -> Result<usize, InputError> {
    if (min..=max).contains(&n) {
        return Ok(n);
    }
    Err(InputError::field(
        field,
        format!("{what} must lie in {min}..={max}, got {n}"),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_outside_their_range_are_refused_with_the_field_and_short_numbers() {
        assert_eq!(
            check_in_range("a", 0.7, STEP_TIME_RANGE_S, "s", "T"),
            Ok(0.7)
        );
        let e = check_in_range("gait.step_time_s", 1e300, STEP_TIME_RANGE_S, "s", "T")
            .expect_err("1e300");
        assert_eq!(e.field.as_deref(), Some("gait.step_time_s"));
        assert!(e.message.ends_with("got 1e300"), "{e}");
        assert!(check_in_range("a", f64::NAN, STEP_TIME_RANGE_S, "s", "T").is_err());
        assert!(check_count("c", 0, CAPTURE_STEPS, "N").is_err());
        assert_eq!(check_count("c", 10, CAPTURE_STEPS, "N"), Ok(10));
        assert!(check_count("c", 1_000_000_000, CAPTURE_STEPS, "N").is_err());
    }
}

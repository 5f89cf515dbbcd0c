//! Where the feet go: `[start]`, `[timing]`, `[[steps]]` segments and `[[height]]` changes,
//! into the walk's footholds, each checked against the robot's reach.

use std::path::Path;

use nalgebra::Vector3;

use crate::model::InputError;
use crate::model::footholds::Footholds;
use crate::model::robot::{Robot, Side};

use super::super::footsteps::{Foothold, Segment, StepTiming, generate};
use crate::model::limits::{
    ARC_RADIUS_RANGE_M, COORDINATE_RANGE_M, MAX_FOOTHOLDS, STEP_RANGE_M, STEPS_PER_SEGMENT,
    TURN_ANGLE_RANGE_DEG, YAW_RANGE_RAD,
};
use crate::model::num;
use crate::model::robot::Interval;

use super::file::{
    Loc, ScenarioFile, StartTable, StepsTable, check_timing, counted, finite, ranged,
};
use super::{StartState, TICK_S};

/// The walk's default step timing: `[timing]`, else the robot's.
pub(super) fn default_timing(
    file: &ScenarioFile,
    loc: &Loc,
    robot: &Robot,
    path: &Path,
) -> Result<StepTiming, InputError> {
    // Timing.
    let robot_timing = StepTiming {
        step_time_s: robot.step_time_s,
        double_support_ratio: robot.double_support_ratio,
    };
    let tt = file.timing.clone().unwrap_or_default();
    let default_timing = check_timing(
        loc,
        "timing",
        None,
        tt.step_time_s,
        tt.double_support_ratio,
        robot_timing,
    )?;
    // The robot's own T must be usable at 1 kHz too when it is the default.
    if tt.step_time_s.is_none() {
        let ms = robot.step_time_s / TICK_S;
        if (ms - ms.round()).abs() > 1e-6 {
            return Err(InputError::field(
                "gait.step_time_s",
                format!(
                    "robot {:?} has T = {} s, not a whole number of milliseconds; set [timing] step_time_s in the scenario",
                    robot.name, robot.step_time_s
                ),
            )
            .in_file(path));
        }
    }

    Ok(default_timing)
}

/// Where the walk starts.
pub(super) struct Start {
    pub(super) support: Side,
    pub(super) position: Vector3<f64>,
    pub(super) width: f64,
    /// Heading of both initial feet (rad).
    pub(super) yaw: f64,
    pub(super) state: StartState,
}

/// The `[start]` table.
pub(super) fn start(st: Option<StartTable>, loc: &Loc, robot: &Robot) -> Result<Start, InputError> {
    // Start.
    let st = st.unwrap_or_default();
    let support = st.support.unwrap_or(Side::Right);
    let start_pos = match st.position_m {
        Some(p) => {
            for v in p {
                ranged(
                    loc,
                    ("start", None, "position_m"),
                    v,
                    COORDINATE_RANGE_M,
                    "m",
                    "a coordinate",
                )?;
            }
            Vector3::from(p)
        }
        None => Vector3::zeros(),
    };
    let start_width = match st.width_m {
        Some(w) => ranged(
            loc,
            ("start", None, "width_m"),
            w,
            Interval::new(1e-3, STEP_RANGE_M.max),
            "m",
            "the width between the initial feet",
        )?,
        None => robot.nominal_step_width_m,
    };
    let start = match st.state.as_deref() {
        None | Some("walking") => {
            if st.weight_shift_m.is_some() {
                return Err(loc.err(
                    "start",
                    None,
                    "weight_shift_m",
                    "is only used with state = \"rest\"",
                ));
            }
            StartState::Walking
        }
        Some("rest") => {
            // A rest start is statically stable: the CoM over the support polygon of both
            // feet, whose lateral extent is the width between the feet plus each sole's
            // outer half.
            let half = start_width / 2.0 + robot.foot_y_right_m.max.max(-robot.foot_y_right_m.min);
            StartState::Rest {
                weight_shift_m: ranged(
                    loc,
                    ("start", None, "weight_shift_m"),
                    st.weight_shift_m.unwrap_or(0.0),
                    Interval::new(-half, half),
                    "m",
                    "the CoM offset from the midpoint (the CoM at rest over the support polygon of both feet)",
                )?,
            }
        }
        Some(other) => {
            return Err(loc.err(
                "start",
                None,
                "state",
                format!("unknown start state {other:?}; expected \"walking\" or \"rest\""),
            ));
        }
    };

    let yaw = match st.yaw {
        Some(v) => ranged(
            loc,
            ("start", None, "yaw"),
            v,
            YAW_RANGE_RAD,
            "rad",
            "a heading",
        )?,
        None => 0.0,
    };
    Ok(Start {
        support,
        position: start_pos,
        width: start_width,
        yaw,
        state: start,
    })
}

/// The footholds of the `[[steps]]` segments with the `[[height]]` changes, every step
/// checked against the robot's reach.
pub(super) fn footholds(
    file: &ScenarioFile,
    loc: &Loc,
    path: &Path,
    start: &Start,
    robot: &Robot,
    default_timing: StepTiming,
) -> Result<Vec<Foothold>, InputError> {
    let (start_pos, start_width, support) = (start.position, start.width, start.support);
    // Footstep segments.
    if file.steps.is_empty() {
        return Err(InputError::field(
            "steps",
            "the walk needs at least one [[steps]] table (the footsteps to take)",
        )
        .in_file(path));
    }
    let mut segments = Vec::new();
    let mut timings = Vec::new();
    // Two initial feet, then every step; bounded before any foothold is made.
    let mut total = 2usize;
    for (i, s) in file.steps.iter().enumerate() {
        let (seg, timing) = parse_segment(loc, i, s, start_width, robot, default_timing)?;
        total += seg.len();
        if total > MAX_FOOTHOLDS {
            let key = match s.kind.as_str() {
                "stones" => "heights_m",
                "foothold" => "kind",
                _ => "count",
            };
            return Err(loc.err(
                "steps",
                Some(i),
                key,
                format!(
                    "the walk would have {total} footholds with this table; at most {MAX_FOOTHOLDS} (200 steps)"
                ),
            ));
        }
        segments.push(seg);
        timings.push(timing);
    }
    let mut footholds = generate(
        (start_pos, start.yaw),
        start_width,
        support,
        &segments,
        &timings,
        default_timing,
        robot.nominal_com_height_m,
    );

    // Height changes (crouch / stretch).
    for (i, h) in file.height.iter().enumerate() {
        let dz = finite(loc, "height", Some(i), "dz_m", h.dz_m)?;
        if h.from_step >= footholds.len() {
            return Err(loc.err(
                "height",
                Some(i),
                "from_step",
                format!(
                    "there is no foothold {}: the walk has footholds 0..={}",
                    h.from_step,
                    footholds.len() - 1
                ),
            ));
        }
        let zc = robot.nominal_com_height_m + dz;
        if !robot.height_m.contains(zc, 1e-12) {
            return Err(loc.err(
                "height",
                Some(i),
                "dz_m",
                format!(
                    "from foothold {} the nominal CoM height would be z_c + dz = {} + {} = {} m, outside the robot's height limits [{}, {}] m (eq. 23)",
                    h.from_step,
                    num(robot.nominal_com_height_m),
                    num(dz),
                    num(zc),
                    num(robot.height_m.min),
                    num(robot.height_m.max)
                ),
            ));
        }
        for f in footholds.iter_mut().skip(h.from_step) {
            f.com_height_m = zc;
        }
    }

    check_footholds(loc, &file.steps, &footholds, robot)?;

    Ok(footholds)
}

/// The keys of a segment that set x, y and z.
fn axis_keys(kind: &str) -> [&'static str; 3] {
    match kind {
        "stairs" => ["run_m", "width_m", "rise_m"],
        "stones" => ["length_m", "width_m", "heights_m"],
        "foothold" => ["x", "y", "z"],
        "turn" => ["length_m", "width_m", "angle_deg"],
        "arc" => ["radius_m", "width_m", "angle_deg"],
        _ => ["length_m", "width_m", "rise_m"],
    }
}

fn parse_segment(
    loc: &Loc,
    i: usize,
    s: &StepsTable,
    default_width: f64,
    robot: &Robot,
    default_timing: StepTiming,
) -> Result<(Segment, StepTiming), InputError> {
    let t = "steps";
    let o = Some(i);
    let used: &[&str] = match s.kind.as_str() {
        "straight" => &["count", "length_m", "width_m", "rise_m"],
        "stairs" => &["count", "rise_m", "run_m", "width_m"],
        "stones" => &["length_m", "width_m", "heights_m"],
        "foothold" => &["x", "y", "z", "yaw", "side"],
        "turn" => &["count", "angle_deg", "length_m", "width_m"],
        "arc" => &["radius_m", "angle_deg", "width_m", "count"],
        other => {
            return Err(loc.err(
                t,
                o,
                "kind",
                format!(
                    "unknown kind {other:?}; expected straight, stairs, stones, turn, arc or foothold"
                ),
            ));
        }
    };
    let given: [(&str, bool); 13] = [
        ("count", s.count.is_some()),
        ("length_m", s.length_m.is_some()),
        ("width_m", s.width_m.is_some()),
        ("rise_m", s.rise_m.is_some()),
        ("run_m", s.run_m.is_some()),
        ("heights_m", s.heights_m.is_some()),
        ("x", s.x.is_some()),
        ("y", s.y.is_some()),
        ("z", s.z.is_some()),
        ("side", s.side.is_some()),
        ("angle_deg", s.angle_deg.is_some()),
        ("radius_m", s.radius_m.is_some()),
        ("yaw", s.yaw.is_some()),
    ];
    for (key, present) in given {
        if present && !used.contains(&key) {
            return Err(loc.err(
                t,
                o,
                key,
                format!(
                    "is not used by kind {:?} (its keys: {})",
                    s.kind,
                    used.join(", ")
                ),
            ));
        }
    }
    // Lengths within a range beyond any reach (the reach check then names the foothold),
    // absolute coordinates within the world's range.
    let length = |key: &str, v: f64| {
        let range = if s.kind == "foothold" {
            COORDINATE_RANGE_M
        } else {
            STEP_RANGE_M
        };
        ranged(loc, (t, o, key), v, range, "m", "a length")
    };
    let width = match s.width_m {
        Some(w) => ranged(
            loc,
            (t, o, "width_m"),
            w,
            Interval::new(1e-3, STEP_RANGE_M.max),
            "m",
            "a step width",
        )?,
        // Turning on the spot opens the feet by up to the inner limit (the heel of the
        // opening foot swings towards the other sole): by default such steps use the middle
        // of the robot's width range. Arcs turn a little per step and keep the walk's width.
        None if s.kind == "turn" => {
            let r = robot.step_width(Side::Right);
            default_width.max(0.5 * (r.min + r.max))
        }
        None => default_width,
    };
    let count = |c: Option<usize>| -> Result<usize, InputError> {
        match c {
            Some(c) => counted(
                loc,
                (t, o, "count"),
                c,
                STEPS_PER_SEGMENT,
                "the number of steps",
            ),
            None => Err(loc.err(t, o, "kind", format!("kind {:?} needs count", s.kind))),
        }
    };
    let need = |v: Option<f64>, key: &str| -> Result<f64, InputError> {
        match v {
            // Not lengths: the callers check them against their own ranges.
            Some(v) if key == "angle_deg" || key == "radius_m" => Ok(v),
            Some(v) => length(key, v),
            None => Err(loc.err(t, o, "kind", format!("kind {:?} needs {key}", s.kind))),
        }
    };
    // The heading change of a `turn` or `arc` segment (rad).
    let angle = || -> Result<f64, InputError> {
        Ok(ranged(
            loc,
            (t, o, "angle_deg"),
            need(s.angle_deg, "angle_deg")?,
            TURN_ANGLE_RANGE_DEG,
            "deg",
            "a turn",
        )?
        .to_radians())
    };
    // The largest heading change of `n` turning steps that fits the robot's limits whichever
    // of the inner and outer steps comes first (rad).
    let (turn_lo, turn_hi) = (
        robot.turn.inner_rad.min(robot.turn.outer_rad),
        robot.turn.inner_rad.max(robot.turn.outer_rad),
    );
    let max_turn = |n: usize| (n.div_ceil(2) as f64) * turn_lo + ((n / 2) as f64) * turn_hi;
    let seg = match s.kind.as_str() {
        "straight" => Segment::Straight {
            count: count(s.count)?,
            length: match s.length_m {
                Some(v) => length("length_m", v)?,
                None => robot.nominal_step_length_m,
            },
            width,
            rise: match s.rise_m {
                Some(v) => length("rise_m", v)?,
                None => 0.0,
            },
        },
        "stairs" => Segment::Stairs {
            count: count(s.count)?,
            rise: need(s.rise_m, "rise_m")?,
            run: need(s.run_m, "run_m")?,
            width,
        },
        "stones" => {
            let heights = s.heights_m.clone().unwrap_or_default();
            if heights.is_empty() {
                return Err(loc.err(
                    t,
                    o,
                    "heights_m",
                    "kind \"stones\" needs a non-empty list heights_m (one stone per step)",
                ));
            }
            counted(
                loc,
                (t, o, "heights_m"),
                heights.len(),
                STEPS_PER_SEGMENT,
                "the number of stones",
            )?;
            for h in &heights {
                length("heights_m", *h)?;
            }
            Segment::Stones {
                length: match s.length_m {
                    Some(v) => length("length_m", v)?,
                    None => robot.nominal_step_length_m,
                },
                width,
                heights,
            }
        }
        "turn" => {
            let count = count(s.count)?;
            let angle = angle()?;
            // Both orders of inner and outer steps must fit the limits.
            let worst = max_turn(count);
            if angle.abs() > worst + 1e-12 {
                return Err(loc.err(
                    t,
                    o,
                    "count",
                    format!(
                        "{count} steps cannot turn by {:.2} deg within the robot's turning limits (inner {:.2}, outer {:.2} deg per step): at most {:.2} deg",
                        angle.to_degrees(),
                        robot.turn.inner_rad.to_degrees(),
                        robot.turn.outer_rad.to_degrees(),
                        worst.to_degrees()
                    ),
                ));
            }
            Segment::Turn {
                count,
                angle,
                length: match s.length_m {
                    Some(v) => ranged(
                        loc,
                        (t, o, "length_m"),
                        v,
                        STEP_RANGE_M,
                        "m",
                        "a step length",
                    )?,
                    None => 0.0,
                },
                width,
                limits: robot.turn,
            }
        }
        "arc" => {
            let radius = ranged(
                loc,
                (t, o, "radius_m"),
                need(s.radius_m, "radius_m")?,
                ARC_RADIUS_RANGE_M,
                "m",
                "an arc radius",
            )?;
            let angle = angle()?;
            // Fewest steps whose turns fit the limits in either order and whose centre line
            // advances at most the nominal step length per step.
            let fits = |n: usize| {
                max_turn(n) >= angle.abs() - 1e-12
                    && radius * angle.abs() / n as f64 <= robot.nominal_step_length_m.max(1e-3)
            };
            let count = match s.count {
                Some(_) => count(s.count)?,
                None => match (1..=10_000).find(|&n| fits(n)) {
                    Some(n) => n,
                    None => {
                        return Err(loc.err(
                            t,
                            o,
                            "angle_deg",
                            "the arc needs more than 10000 steps; give count",
                        ));
                    }
                },
            };
            Segment::Arc {
                radius,
                angle,
                width,
                count,
                limits: robot.turn,
            }
        }
        _ => Segment::Foothold {
            position: Vector3::new(need(s.x, "x")?, need(s.y, "y")?, need(s.z, "z")?),
            yaw: match s.yaw {
                Some(v) => finite(loc, t, o, "yaw", v)?,
                None => 0.0,
            },
        },
    };
    let timing = check_timing(
        loc,
        t,
        o,
        s.step_time_s,
        s.double_support_ratio,
        default_timing,
    )?;
    Ok((seg, timing))
}

/// Describe foothold `f` for messages.
fn describe(f: &Foothold, steps: &[StepsTable]) -> String {
    let p = f.position;
    let at = format!(
        "foothold {} ({} foot at x = {:.3}, y = {:.3}, z = {:.3} m",
        f.index,
        f.side.name(),
        p[0],
        p[1],
        p[2]
    );
    match f.origin.segment {
        Some(s) => {
            format!(
                "{at}, step {} of steps[{s}], kind {:?})",
                f.origin.ordinal + 1,
                steps.get(s).map(|t| t.kind.as_str()).unwrap_or("?")
            )
        }
        None => format!("{at}, an initial foot)"),
    }
}

/// Reach (per plan, with [`Footholds::check_reachable`]), explicit sides and vertical
/// consistency of the nominal heights, each error naming the foothold and the key of the
/// segment that placed it.
fn check_footholds(
    loc: &Loc,
    steps: &[StepsTable],
    footholds: &[Foothold],
    robot: &Robot,
) -> Result<(), InputError> {
    let seg_err = |f: &Foothold, axis: usize, msg: String| -> InputError {
        match f.origin.segment {
            Some(s) => {
                let kind = steps.get(s).map(|t| t.kind.as_str()).unwrap_or("straight");
                loc.err("steps", Some(s), axis_keys(kind)[axis], msg)
            }
            None => loc.err(
                "start",
                None,
                if axis == 1 { "width_m" } else { "position_m" },
                msg,
            ),
        }
    };
    // Explicit sides.
    for f in footholds {
        if let Some(s) = f.origin.segment
            && let Some(side) = steps.get(s).and_then(|st| st.side)
            && side != f.side
        {
            return Err(loc.err(
                "steps",
                Some(s),
                "side",
                format!(
                    "{} must be the {} foot (feet alternate from the start support), not the {} foot",
                    describe(f, steps),
                    f.side.name(),
                    side.name()
                ),
            ));
        }
    }
    // Reach, per plan.
    for k in 0..footholds.len() - 2 {
        let (a, b, c) = (&footholds[k], &footholds[k + 1], &footholds[k + 2]);
        let triple = Footholds {
            previous: a.pos(),
            current: b.pos(),
            next: c.pos(),
            support: b.side,
            yaw: [a.yaw, b.yaw, c.yaw],
        };
        if let Err(e) = triple.check_reachable(robot) {
            let (f, from) = if e.field.as_deref() == Some("current") {
                (b, a)
            } else {
                (c, b)
            };
            // Which coordinate is out of reach (for the line of its key), in the stance
            // foot's frame.
            let lw = f.pos() - from.pos();
            let lxy = crate::model::reach::in_frame(from.yaw, [lw.x, lw.y]);
            let l = Vector3::new(lxy[0], lxy[1], lw.z);
            let axis = if !robot.step_length_m.contains(l.x, 1e-12) {
                0
            } else if !robot.step_width(from.side).contains(l.y, 1e-12) {
                1
            } else {
                2
            };
            return Err(seg_err(
                f,
                axis,
                format!(
                    "{} is out of the robot's reach from foothold {}: {} (in the plan on footholds {}, {}, {} as previous, current, next)",
                    describe(f, steps),
                    from.index,
                    e.message,
                    a.index,
                    b.index,
                    c.index
                ),
            ));
        }
    }
    // Vertical consistency in double support: the nominal CoM height over one foot must be
    // reachable from the other foot of the pair too (eq. 23 for both feet, eqs. 42-44).
    for w in footholds.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        for (over, other) in [(a, b), (b, a)] {
            let h = over.position[2] + over.com_height_m - other.position[2];
            if !robot.height_m.contains(h, 1e-9) {
                let f = if b.origin.segment.is_some() { b } else { a };
                return Err(seg_err(
                    f,
                    2,
                    format!(
                        "{}: in the double support between footholds {} and {} the nominal CoM height over foothold {} ({:.4} m) is {:.4} m above foothold {}, outside the robot's height limits [{}, {}] m (eq. 23 must hold for both feet)",
                        describe(f, steps),
                        a.index,
                        b.index,
                        over.index,
                        over.com_height_m,
                        h,
                        other.index,
                        robot.height_m.min,
                        robot.height_m.max
                    ),
                ));
            }
        }
    }
    Ok(())
}

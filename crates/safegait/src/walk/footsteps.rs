//! Footstep sequences of a walk and their generators.
//!
//! Footholds are numbered 0, 1, 2, ...: 0 and 1 are the two feet the walk starts on (1 is
//! the support of the first step, 0 the other foot, side by side at the start position), 2
//! is where the first step lands, and so on; sides alternate. The receding horizon
//! ([`crate::walk::horizon`]) plans cycle `k` on footholds `(k, k+1, k+2)`: previous
//! `d^{i-1}`, current `d^i` and next `d^{i+1}` of the paper (docs/method.md section 1).
//!
//! Generators continue from the last foothold (a step from a right foot goes to +y):
//! - `straight`: `count` steps of `length_m` forward (negative: backward) and `rise_m` up;
//! - `stairs`: `count` steps, each onto the next stair: `run_m` forward, `rise_m` up
//!   (step-over-step, one foot per stair);
//! - `stones`: one step per entry of `heights_m`, `length_m` forward, landing at that
//!   absolute height (stepping stones, non-coplanar terrain);
//! - `turn`: `count` steps that turn the heading by `angle` in total, `length_m` forward
//!   each (0: on the spot), the steps of the inner foot (opening the feet) and of the outer
//!   foot (closing them) sharing the angle in proportion to the robot's turning limits;
//! - `arc`: steps along a circle of `radius_m` through `angle`, each a `turn` step whose
//!   length is the chord of the centre line;
//! - `foothold`: one explicit foothold `(x, y, z)` and heading `yaw`, with an optional side
//!   check.
//!
//! Headings (issue 16): every step is made in the frame of the stance foot (its heading
//! included): `straight`, `stairs` and `stones` advance along the stance foot's heading and
//! keep it. With every heading 0 the positions are computed exactly as before headings.

use nalgebra::Vector3;
use serde::Serialize;

use crate::model::robot::Side;

/// One generator segment (validated).
#[derive(Debug, Clone, PartialEq)]
pub enum Segment {
    /// `count` steps of `length` forward, `width` apart laterally, `rise` up each.
    Straight {
        /// Number of steps.
        count: usize,
        /// Forward advance per step (m).
        length: f64,
        /// Lateral distance between consecutive footholds (m).
        width: f64,
        /// Height change per step (m).
        rise: f64,
    },
    /// `count` steps onto consecutive stairs of `rise` and `run`.
    Stairs {
        /// Number of stairs (= steps).
        count: usize,
        /// Stair height (m).
        rise: f64,
        /// Stair depth = forward advance per step (m).
        run: f64,
        /// Lateral distance between consecutive footholds (m).
        width: f64,
    },
    /// One step per stone, landing at the stone's absolute height.
    Stones {
        /// Forward advance per step (m).
        length: f64,
        /// Lateral distance between consecutive footholds (m).
        width: f64,
        /// Absolute heights of the stones (m).
        heights: Vec<f64>,
    },
    /// `count` steps turning the heading by `angle` in total (turns of the inner and outer
    /// foot's steps in `inner : outer`, [`turn_steps`]).
    Turn {
        /// Number of steps.
        count: usize,
        /// Total change of heading (rad, positive = to the left).
        angle: f64,
        /// Advance of the centre line per step (m).
        length: f64,
        /// Lateral distance between the feet (m).
        width: f64,
        /// The robot's turning limits (the share of each foot).
        limits: crate::model::TurnLimits,
    },
    /// Steps along a circle of the centre line (a `Turn` whose step lengths are the chords).
    Arc {
        /// Radius of the centre line (m).
        radius: f64,
        /// Total change of heading (rad, positive = to the left).
        angle: f64,
        /// Lateral distance between the feet (m).
        width: f64,
        /// Number of steps.
        count: usize,
        /// The robot's turning limits (the share of each foot).
        limits: crate::model::TurnLimits,
    },
    /// One explicit foothold.
    Foothold {
        /// Position (m).
        position: Vector3<f64>,
        /// Heading (rad).
        yaw: f64,
    },
}

/// The heading changes of `count` turning steps by `angle` in total, the first made standing
/// on `stance`: a step of the inner foot (the left foot in a left turn) turns by
/// `k inner`, one of the outer foot by `k outer`, with one `k` for the whole turn (so both
/// feet use the same share of their limits). `None` when `k > 1` (the turn needs more
/// steps than `count` within the limits).
pub fn turn_steps(
    count: usize,
    angle: f64,
    stance: Side,
    limits: &crate::model::TurnLimits,
) -> Option<Vec<f64>> {
    // Standing on the right foot, a left turn (angle > 0) is a step of the inner (left)
    // foot; the sides alternate.
    let inner_first = (angle > 0.0) == (stance == Side::Right);
    let lims: Vec<f64> = (0..count)
        .map(|k| {
            if (k % 2 == 0) == inner_first {
                limits.inner_rad
            } else {
                limits.outer_rad
            }
        })
        .collect();
    let total: f64 = lims.iter().sum();
    if angle == 0.0 {
        return Some(vec![0.0; count]);
    }
    let k = angle.abs() / total;
    if !(k.is_finite() && k <= 1.0 + 1e-12) {
        return None;
    }
    Some(lims.iter().map(|l| angle.signum() * k * l).collect())
}

/// `v` turned by `yaw` (exactly `v` for yaw 0).
fn rotate(yaw: f64, v: [f64; 2]) -> [f64; 2] {
    if yaw == 0.0 {
        return v;
    }
    let (s, c) = yaw.sin_cos();
    [c * v[0] - s * v[1], s * v[0] + c * v[1]]
}

impl Segment {
    /// Name of the generator (`kind` in the scenario file).
    pub fn kind(&self) -> &'static str {
        match self {
            Segment::Straight { .. } => "straight",
            Segment::Stairs { .. } => "stairs",
            Segment::Stones { .. } => "stones",
            Segment::Turn { .. } => "turn",
            Segment::Arc { .. } => "arc",
            Segment::Foothold { .. } => "foothold",
        }
    }

    /// Number of footholds the segment generates.
    pub fn len(&self) -> usize {
        match self {
            Segment::Straight { count, .. }
            | Segment::Stairs { count, .. }
            | Segment::Turn { count, .. }
            | Segment::Arc { count, .. } => *count,
            Segment::Stones { heights, .. } => heights.len(),
            Segment::Foothold { .. } => 1,
        }
    }

    /// True if the segment generates no foothold.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

pub use crate::model::StepTiming;

/// Where a foothold came from (for messages).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Origin {
    /// Index of the `[[steps]]` table (`None` for the two initial feet).
    pub segment: Option<usize>,
    /// 0-based position within the segment.
    pub ordinal: usize,
}

/// One foothold of the walk.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Foothold {
    /// Number in the walk (0 and 1: the initial feet).
    pub index: usize,
    /// Centre of the sole (world frame, m).
    pub position: [f64; 3],
    /// Heading (rad about z, 0 = facing +x).
    pub yaw: f64,
    /// Which foot stands here.
    pub side: Side,
    /// Timing of the step that lands here (the initial feet carry the default timing).
    pub timing: StepTiming,
    /// Nominal CoM height above this foothold, `z_c` plus any crouch/stretch (m).
    pub com_height_m: f64,
    /// Generator segment and position in it.
    pub origin: Origin,
}

impl Foothold {
    /// Position as a vector.
    pub fn pos(&self) -> Vector3<f64> {
        Vector3::from(self.position)
    }
}

/// Generate the footholds: the two initial feet at `start = (midpoint, yaw)`, `width` apart
/// across the heading `yaw`, `support` being foothold 1, both with heading `yaw`, then every
/// segment in order. `timing[s]` is
/// the timing of segment `s`; `default` that of the initial feet. Heights are filled with
/// `com_height` (crouch/stretch are applied afterwards).
pub fn generate(
    (start, yaw): (Vector3<f64>, f64),
    width: f64,
    support: Side,
    segments: &[Segment],
    timing: &[StepTiming],
    default: StepTiming,
    com_height: f64,
) -> Vec<Foothold> {
    let mut out = Vec::new();
    // Foothold 1 is `support`: right support stands at -w/2 (docs/method.md section 1).
    let half = support.y_sign() * width / 2.0;
    let push = |out: &mut Vec<Foothold>, p: Vector3<f64>, yaw: f64, side, timing, origin| {
        let index = out.len();
        out.push(Foothold {
            index,
            position: [p.x, p.y, p.z],
            yaw,
            side,
            timing,
            com_height_m: com_height,
            origin,
        });
    };
    let initial = Origin {
        segment: None,
        ordinal: 0,
    };
    let side = rotate(yaw, [0.0, half]);
    let side = Vector3::new(side[0], side[1], 0.0);
    push(
        &mut out,
        start + side,
        yaw,
        support.other(),
        default,
        initial,
    );
    push(
        &mut out,
        start - side,
        yaw,
        support,
        default,
        Origin {
            segment: None,
            ordinal: 1,
        },
    );
    for (s, seg) in segments.iter().enumerate() {
        let tm = timing.get(s).copied().unwrap_or(default);
        // The heading change of each turning step, from the stance of the segment's first
        // step (beyond the limits: shared equally, for the reach check to refuse by name).
        let turns = match seg {
            Segment::Turn {
                count,
                angle,
                limits,
                ..
            }
            | Segment::Arc {
                count,
                angle,
                limits,
                ..
            } => {
                let stance = out.last().map(|f| f.side).unwrap_or(support);
                turn_steps(*count, *angle, stance, limits)
                    .unwrap_or_else(|| vec![*angle / *count as f64; *count])
            }
            _ => Vec::new(),
        };
        for k in 0..seg.len() {
            let Some(last) = out.last().copied() else {
                break;
            };
            let stance = last.side;
            let lp = last.pos();
            let sy = stance.y_sign();
            // A step of (forward, lateral) in the stance foot's frame.
            let step = |fwd: f64, w: f64, dz: f64| {
                let d = rotate(last.yaw, [fwd, sy * w]);
                Vector3::new(lp.x + d[0], lp.y + d[1], lp.z + dz)
            };
            // A turning step: the centre line from the stance foot's side, `fwd` along the
            // mean heading of the two feet, then the swing foot's side of its new heading.
            let turning = |fwd: f64, w: f64, turn: f64| {
                let yaw = last.yaw + turn;
                let a = rotate(last.yaw, [0.0, sy * w / 2.0]);
                let b = rotate(last.yaw + turn / 2.0, [fwd, 0.0]);
                let c = rotate(yaw, [0.0, sy * w / 2.0]);
                (
                    Vector3::new(lp.x + a[0] + b[0] + c[0], lp.y + a[1] + b[1] + c[1], lp.z),
                    yaw,
                )
            };
            let (p, yaw) = match seg {
                Segment::Straight {
                    length,
                    width,
                    rise,
                    ..
                } => (step(*length, *width, *rise), last.yaw),
                Segment::Stairs {
                    rise, run, width, ..
                } => (step(*run, *width, *rise), last.yaw),
                Segment::Stones {
                    length,
                    width,
                    heights,
                } => {
                    let mut p = step(*length, *width, 0.0);
                    p.z = heights[k];
                    (p, last.yaw)
                }
                Segment::Turn { length, width, .. } => turning(*length, *width, turns[k]),
                Segment::Arc { radius, width, .. } => turning(
                    2.0 * radius * (turns[k] / 2.0).sin().abs(),
                    *width,
                    turns[k],
                ),
                Segment::Foothold { position, yaw } => (*position, *yaw),
            };
            push(
                &mut out,
                p,
                yaw,
                stance.other(),
                tm,
                Origin {
                    segment: Some(s),
                    ordinal: k,
                },
            );
        }
    }
    out
}

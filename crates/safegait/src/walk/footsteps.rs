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
//! - `foothold`: one explicit foothold `(x, y, z)` with an optional side check.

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
    /// One explicit foothold.
    Foothold {
        /// Position (m).
        position: Vector3<f64>,
    },
}

impl Segment {
    /// Name of the generator (`kind` in the scenario file).
    pub fn kind(&self) -> &'static str {
        match self {
            Segment::Straight { .. } => "straight",
            Segment::Stairs { .. } => "stairs",
            Segment::Stones { .. } => "stones",
            Segment::Foothold { .. } => "foothold",
        }
    }

    /// Number of footholds the segment generates.
    pub fn len(&self) -> usize {
        match self {
            Segment::Straight { count, .. } | Segment::Stairs { count, .. } => *count,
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

/// Generate the footholds: the two initial feet at `start` (the midpoint between them),
/// `width` apart, `support` being foothold 1, then every segment in order. `timing[s]` is
/// the timing of segment `s`; `default` that of the initial feet. Heights are filled with
/// `com_height` (crouch/stretch are applied afterwards).
pub fn generate(
    start: Vector3<f64>,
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
    let push = |out: &mut Vec<Foothold>, p: Vector3<f64>, side, timing, origin| {
        let index = out.len();
        out.push(Foothold {
            index,
            position: [p.x, p.y, p.z],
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
    push(
        &mut out,
        start + Vector3::new(0.0, half, 0.0),
        support.other(),
        default,
        initial,
    );
    push(
        &mut out,
        start - Vector3::new(0.0, half, 0.0),
        support,
        default,
        Origin {
            segment: None,
            ordinal: 1,
        },
    );
    for (s, seg) in segments.iter().enumerate() {
        let tm = timing.get(s).copied().unwrap_or(default);
        for k in 0..seg.len() {
            let Some(last) = out.last().copied() else {
                break;
            };
            let stance = last.side;
            let lp = last.pos();
            // The swing foot lands on the other side of the stance foot.
            let lateral = |w: f64| lp.y + stance.y_sign() * w;
            let p = match seg {
                Segment::Straight {
                    length,
                    width,
                    rise,
                    ..
                } => Vector3::new(lp.x + length, lateral(*width), lp.z + rise),
                Segment::Stairs {
                    rise, run, width, ..
                } => Vector3::new(lp.x + run, lateral(*width), lp.z + rise),
                Segment::Stones {
                    length,
                    width,
                    heights,
                } => Vector3::new(lp.x + length, lateral(*width), heights[k]),
                Segment::Foothold { position } => *position,
            };
            push(
                &mut out,
                p,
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

//! The map between the world frame and the skill's canonical frame: right support, the
//! current foothold `d^i` at the origin in x, y **and z** (docs/method.md section 1).
//!
//! The demonstrations, and so the GMR reference the plan is pulled towards, are recorded
//! with the support foot's ground at z = 0 (the CoM heights are over the support foot). A
//! plan on footholds 1 m up is therefore the same problem as on footholds at z = 0, moved
//! up: every row of Section IV is invariant under a common translation of the footholds and
//! the state, and so is the reference once z is relative to `d^i`. A frame that kept z
//! absolute made the plan depend on where the ground is (the reference pulled the CoM
//! towards absolute heights).

use nalgebra::Vector3;

use crate::learn::kmp::{EtaBlock, LANES};
use crate::model::{Eta, Footholds, Side};

/// World <-> canonical for one plan.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    ox: f64,
    oy: f64,
    oz: f64,
    sy: f64,
}

impl Frame {
    /// The canonical frame of a plan on `f`: origin at `f.current`, y mirrored for left
    /// support.
    pub fn of(f: &Footholds) -> Self {
        Frame {
            ox: f.current.x,
            oy: f.current.y,
            oz: f.current.z,
            sy: f.support.y_sign(),
        }
    }

    /// World -> canonical.
    pub fn to_canonical(&self, e: &Eta) -> Eta {
        let mut c = *e;
        c[0] -= self.ox;
        c[1] = self.sy * (c[1] - self.oy);
        c[2] -= self.oz;
        c[4] *= self.sy;
        c[7] *= self.sy;
        c
    }

    /// Canonical -> world.
    pub fn to_world(&self, c: &Eta) -> Eta {
        let mut e = *c;
        self.to_world_in_place(e.as_mut_slice());
        e
    }

    /// Canonical -> world, in place, on the 9 values of `eta`.
    #[inline]
    pub fn to_world_in_place(&self, e: &mut [f64]) {
        e[0] += self.ox;
        e[1] = self.sy * e[1] + self.oy;
        e[2] += self.oz;
        e[4] *= self.sy;
        e[7] *= self.sy;
    }

    /// [`Frame::to_world`] on a block of `eta` at [`LANES`] times (one lane per time).
    #[inline(always)]
    pub(crate) fn block_to_world(&self, e: &mut EtaBlock) {
        for l in 0..LANES {
            e[0][l] += self.ox;
            e[1][l] = self.sy * e[1][l] + self.oy;
            e[2][l] += self.oz;
            e[4][l] *= self.sy;
            e[7][l] *= self.sy;
        }
    }

    /// A point (world) in the canonical frame.
    pub fn point_to_canonical(&self, p: &Vector3<f64>) -> Vector3<f64> {
        Vector3::new(p.x - self.ox, self.sy * (p.y - self.oy), p.z - self.oz)
    }

    /// A horizontal point `[x, y]` of the canonical frame in the world.
    pub fn xy_to_world(&self, p: [f64; 2]) -> [f64; 2] {
        [p[0] + self.ox, self.sy * p[1] + self.oy]
    }

    /// Heights of the canonical frame in the world.
    pub fn z_to_world(&self, z: f64) -> f64 {
        z + self.oz
    }

    /// Footholds in the canonical frame (support becomes right).
    pub fn footholds_to_canonical(&self, f: &Footholds) -> Footholds {
        Footholds {
            previous: self.point_to_canonical(&f.previous),
            current: self.point_to_canonical(&f.current),
            next: self.point_to_canonical(&f.next),
            support: Side::Right,
        }
    }

    /// Whether y is mirrored (left support).
    pub fn mirrors_y(&self) -> bool {
        self.sy < 0.0
    }
}

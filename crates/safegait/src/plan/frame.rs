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
//!
//! Headings (issue 16): the canonical frame is also turned by the support foot's heading,
//! so the skill always sees the support foot facing +x, as in its demonstrations.

use nalgebra::Vector3;

use crate::learn::kmp::{EtaBlock, LANES};
use crate::model::{Eta, Footholds, Side};

/// World <-> canonical for one plan: `canonical = M R(-psi) (world - d^i)` for positions and
/// `M R(-psi) v` for velocities and accelerations, with `psi` the heading of the support
/// foot `d^i` (issue 16, docs/method.md section 1) and `M` the mirror in y of a left-support
/// plan. For `psi = 0` no rotation is applied at all (not even by 1 and 0), so the plans of
/// footholds without headings are the same bits as before headings existed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    ox: f64,
    oy: f64,
    oz: f64,
    sy: f64,
    /// Heading of the support foot (rad, world).
    yaw: f64,
    /// `cos psi`, `sin psi`.
    cos: f64,
    sin: f64,
}

impl Frame {
    /// The canonical frame of a plan on `f`: origin at `f.current`, axes along the support
    /// foot's heading, y mirrored for left support.
    pub fn of(f: &Footholds) -> Self {
        let yaw = f.yaw[1];
        let (sin, cos) = if yaw == 0.0 {
            (0.0, 1.0)
        } else {
            yaw.sin_cos()
        };
        Frame {
            ox: f.current.x,
            oy: f.current.y,
            oz: f.current.z,
            sy: f.support.y_sign(),
            yaw,
            cos,
            sin,
        }
    }

    /// The support foot's heading (rad, world): the canonical x axis in the world.
    pub fn yaw(&self) -> f64 {
        self.yaw
    }

    /// A horizontal vector of the world in the support foot's axes, mirrored (`M R(-psi) v`).
    #[inline(always)]
    fn vec_in(&self, x: f64, y: f64) -> (f64, f64) {
        if self.yaw == 0.0 {
            (x, self.sy * y)
        } else {
            (
                self.cos * x + self.sin * y,
                self.sy * (-self.sin * x + self.cos * y),
            )
        }
    }

    /// A horizontal vector of the canonical frame in the world (`R(psi) M v`).
    #[inline(always)]
    fn vec_out(&self, x: f64, y: f64) -> (f64, f64) {
        let y = self.sy * y;
        if self.yaw == 0.0 {
            (x, y)
        } else {
            (self.cos * x - self.sin * y, self.sin * x + self.cos * y)
        }
    }

    /// World -> canonical.
    pub fn to_canonical(&self, e: &Eta) -> Eta {
        let mut c = *e;
        (c[0], c[1]) = self.vec_in(e[0] - self.ox, e[1] - self.oy);
        c[2] -= self.oz;
        (c[3], c[4]) = self.vec_in(e[3], e[4]);
        (c[6], c[7]) = self.vec_in(e[6], e[7]);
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
        let (x, y) = self.vec_out(e[0], e[1]);
        e[0] = x + self.ox;
        e[1] = y + self.oy;
        e[2] += self.oz;
        (e[3], e[4]) = self.vec_out(e[3], e[4]);
        (e[6], e[7]) = self.vec_out(e[6], e[7]);
    }

    /// [`Frame::to_world`] on a block of `eta` at [`LANES`] times (one lane per time).
    #[inline(always)]
    pub(crate) fn block_to_world(&self, e: &mut EtaBlock) {
        for l in 0..LANES {
            let (x, y) = self.vec_out(e[0][l], e[1][l]);
            e[0][l] = x + self.ox;
            e[1][l] = y + self.oy;
            e[2][l] += self.oz;
            (e[3][l], e[4][l]) = self.vec_out(e[3][l], e[4][l]);
            (e[6][l], e[7][l]) = self.vec_out(e[6][l], e[7][l]);
        }
    }

    /// A point (world) in the canonical frame.
    pub fn point_to_canonical(&self, p: &Vector3<f64>) -> Vector3<f64> {
        let (x, y) = self.vec_in(p.x - self.ox, p.y - self.oy);
        Vector3::new(x, y, p.z - self.oz)
    }

    /// A horizontal point `[x, y]` of the canonical frame in the world.
    pub fn xy_to_world(&self, p: [f64; 2]) -> [f64; 2] {
        let (x, y) = self.vec_out(p[0], p[1]);
        [x + self.ox, y + self.oy]
    }

    /// Heights of the canonical frame in the world.
    pub fn z_to_world(&self, z: f64) -> f64 {
        z + self.oz
    }

    /// A heading (world) in the canonical frame: relative to the support foot's, and of
    /// opposite sign when y is mirrored (exactly 0 for the support foot itself).
    pub fn yaw_to_canonical(&self, yaw: f64) -> f64 {
        if yaw == self.yaw {
            return 0.0;
        }
        self.sy * crate::model::yaw_difference(yaw, self.yaw)
    }

    /// Footholds in the canonical frame (support becomes right, the support foot faces +x).
    pub fn footholds_to_canonical(&self, f: &Footholds) -> Footholds {
        Footholds {
            previous: self.point_to_canonical(&f.previous),
            current: self.point_to_canonical(&f.current),
            next: self.point_to_canonical(&f.next),
            support: Side::Right,
            yaw: f.yaw.map(|y| self.yaw_to_canonical(y)),
        }
    }

    /// Whether y is mirrored (left support).
    pub fn mirrors_y(&self) -> bool {
        self.sy < 0.0
    }
}

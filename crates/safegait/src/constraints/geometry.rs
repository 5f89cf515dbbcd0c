//! Support geometry: sole rectangles and the convex support polygon of double support.

use nalgebra::{Vector2, Vector3};

use crate::model::robot::Interval;

/// A foothold with its sole rectangle (`r_lo <= p - d <= r_hi` in the foot's own frame,
/// docs/method.md section 1), turned by the foot's heading `yaw` about its centre.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Foot {
    /// Centre of the sole `d` (m).
    pub center: Vector3<f64>,
    /// Sole extent along the foot's x relative to the centre (m).
    pub rect_x: Interval,
    /// Sole extent along the foot's y relative to the centre (m).
    pub rect_y: Interval,
    /// Heading (rad about z, 0 = facing +x).
    pub yaw: f64,
}

/// The unit vector of axis `axis` (0 = x, 1 = y) of a frame turned by `yaw`: exactly
/// `[1, 0]` and `[0, 1]` for `yaw = 0`.
#[inline]
pub fn axis_direction(yaw: f64, axis: usize) -> [f64; 2] {
    if yaw == 0.0 {
        return if axis == 0 { [1.0, 0.0] } else { [0.0, 1.0] };
    }
    let (s, c) = yaw.sin_cos();
    if axis == 0 { [c, s] } else { [-s, c] }
}

/// The coordinate of `p` along axis `axis` of a frame turned by `yaw` (through the
/// origin): exactly `p[axis]` for `yaw = 0`.
#[inline]
pub fn along(yaw: f64, axis: usize, p: [f64; 2]) -> f64 {
    if yaw == 0.0 {
        return p[axis];
    }
    let d = axis_direction(yaw, axis);
    d[0] * p[0] + d[1] * p[1]
}

impl Foot {
    /// The four sole corners in the horizontal plane, counter-clockwise.
    pub fn corners(&self) -> [Vector2<f64>; 4] {
        let (x, y) = (self.center.x, self.center.y);
        let local = [
            (self.rect_x.min, self.rect_y.min),
            (self.rect_x.max, self.rect_y.min),
            (self.rect_x.max, self.rect_y.max),
            (self.rect_x.min, self.rect_y.max),
        ];
        if self.yaw == 0.0 {
            return local.map(|(a, b)| Vector2::new(x + a, y + b));
        }
        let (s, c) = self.yaw.sin_cos();
        local.map(|(a, b)| Vector2::new(x + (c * a - s * b), y + (s * a + c * b)))
    }

    /// The sole's extent along the axes of a frame turned by `yaw` (coordinates
    /// [`along`] those axes): the rectangle itself when `yaw` is the foot's heading, else
    /// the bounding box of the turned rectangle in that frame. For a foot and a frame of
    /// yaw 0 this is `[d_x + r_x, d_y + r_y]` exactly.
    pub fn ranges_in(&self, yaw: f64) -> [Interval; 2] {
        let c = [self.center.x, self.center.y];
        let (u, v) = (along(yaw, 0, c), along(yaw, 1, c));
        let delta = self.yaw - yaw;
        if delta == 0.0 {
            return [
                Interval::new(u + self.rect_x.min, u + self.rect_x.max),
                Interval::new(v + self.rect_y.min, v + self.rect_y.max),
            ];
        }
        let (s, co) = delta.sin_cos();
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for a in [self.rect_x.min, self.rect_x.max] {
            for b in [self.rect_y.min, self.rect_y.max] {
                let q = [co * a - s * b, s * a + co * b];
                for k in 0..2 {
                    lo[k] = lo[k].min(q[k]);
                    hi[k] = hi[k].max(q[k]);
                }
            }
        }
        [
            Interval::new(u + lo[0], u + hi[0]),
            Interval::new(v + lo[1], v + hi[1]),
        ]
    }

    /// Absolute x range of the sole (world axes; the bounding box of a turned sole).
    pub fn x_range(&self) -> Interval {
        self.ranges_in(0.0)[0]
    }

    /// Absolute y range of the sole (world axes; the bounding box of a turned sole).
    pub fn y_range(&self) -> Interval {
        self.ranges_in(0.0)[1]
    }

    /// `p - d` in the foot's frame (rotated by `-yaw`).
    pub fn to_local(&self, p: Vector2<f64>) -> Vector2<f64> {
        let d = [p.x - self.center.x, p.y - self.center.y];
        Vector2::new(along(self.yaw, 0, d), along(self.yaw, 1, d))
    }

    /// Whether `p` lies on the sole (within `tol` of each edge, in the foot's frame).
    pub fn contains(&self, p: Vector2<f64>, tol: f64) -> bool {
        let l = self.to_local(p);
        self.rect_x.contains(l.x, tol) && self.rect_y.contains(l.y, tol)
    }
}

/// A convex polygon as half-planes `n_k . p <= h_k` (unit outward normals) and its vertices.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Polygon {
    /// Vertices, counter-clockwise.
    pub vertices: Vec<Vector2<f64>>,
    /// Unit outward normals of the edges (edge k runs from vertex k to k+1).
    pub normals: Vec<Vector2<f64>>,
    /// Offsets `h_k = n_k . v_k`.
    pub offsets: Vec<f64>,
}

impl Polygon {
    /// Convex hull of points (Andrew's monotone chain), collinear points removed.
    pub fn hull(points: &[Vector2<f64>]) -> Polygon {
        let mut pts: Vec<Vector2<f64>> = points.to_vec();
        let mut p = Polygon::default();
        p.set_hull(&mut pts);
        p
    }

    /// The convex hull of `pts` (reordered in place) into this polygon, reusing its buffers:
    /// no allocation once they hold as many vertices (the planner rebuilds the support
    /// polygons of every plan in place).
    pub fn set_hull(&mut self, pts: &mut [Vector2<f64>]) {
        // Sorted by x on a 1e-12 m grid, then y: corners of turned soles that lie on one
        // vertical line up to rounding (e.g. two heels after a turn and back) sort as the
        // exactly equal x of unturned soles do, which the chain below relies on (a
        // leftmost point in the middle of a vertical edge would drop a real corner). For
        // soles of heading 0 the order is that of x itself. Unstable sort: elements that
        // compare equal are bit-for-bit equal in practice, and the sort needs no buffer.
        let key = |v: &Vector2<f64>| (v.x * 1e12).round();
        pts.sort_unstable_by(|a, b| key(a).total_cmp(&key(b)).then(a.y.total_cmp(&b.y)));
        // Drop points within 1e-12 of the last one kept (`Vec::dedup_by`).
        let mut m = 0;
        for i in 0..pts.len() {
            if m == 0 || (pts[i] - pts[m - 1]).norm() >= 1e-12 {
                pts[m] = pts[i];
                m += 1;
            }
        }
        let pts = &pts[..m];
        let cross = |o: &Vector2<f64>, a: &Vector2<f64>, b: &Vector2<f64>| {
            (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x)
        };
        let hull = &mut self.vertices;
        hull.clear();
        hull.reserve(2 * pts.len());
        for p in pts.iter() {
            while hull.len() >= 2 && cross(&hull[hull.len() - 2], &hull[hull.len() - 1], p) <= 1e-14
            {
                hull.pop();
            }
            hull.push(*p);
        }
        let lower_len = hull.len() + 1;
        for p in pts.iter().rev().skip(1) {
            while hull.len() >= lower_len
                && cross(&hull[hull.len() - 2], &hull[hull.len() - 1], p) <= 1e-14
            {
                hull.pop();
            }
            hull.push(*p);
        }
        hull.pop();
        self.set_edges();
    }

    /// The sole rectangle of one foot.
    pub fn of_foot(foot: &Foot) -> Polygon {
        let mut p = Polygon::default();
        p.set_foot(foot);
        p
    }

    /// [`Polygon::of_foot`] into this polygon, reusing its buffers.
    pub fn set_foot(&mut self, foot: &Foot) {
        self.vertices.clear();
        self.vertices.extend_from_slice(&foot.corners());
        self.set_edges();
    }

    /// Convex hull of two soles (the double-support region).
    pub fn of_feet(a: &Foot, b: &Foot) -> Polygon {
        let mut p = Polygon::default();
        p.set_feet(a, b);
        p
    }

    /// [`Polygon::of_feet`] into this polygon, reusing its buffers.
    pub fn set_feet(&mut self, a: &Foot, b: &Foot) {
        let (ca, cb) = (a.corners(), b.corners());
        let mut pts = [ca[0], ca[1], ca[2], ca[3], cb[0], cb[1], cb[2], cb[3]];
        self.set_hull(&mut pts);
    }

    /// Normals and offsets of the edges of the counter-clockwise `vertices`.
    fn set_edges(&mut self) {
        let vertices = &self.vertices;
        let n = vertices.len();
        self.normals.clear();
        self.offsets.clear();
        for k in 0..n {
            let a = vertices[k];
            let b = vertices[(k + 1) % n];
            let d = b - a;
            let nrm = Vector2::new(d.y, -d.x);
            let len = nrm.norm();
            let nrm = if len > 0.0 { nrm / len } else { nrm };
            self.normals.push(nrm);
            self.offsets.push(nrm.dot(&a));
        }
    }

    /// Largest edge violation `max_k (n_k . p - h_k)`: <= 0 inside.
    pub fn max_violation(&self, p: Vector2<f64>) -> f64 {
        self.normals
            .iter()
            .zip(&self.offsets)
            .map(|(n, h)| n.dot(&p) - h)
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// Euclidean distance from `p` to the polygon (0 inside).
    pub fn distance_outside(&self, p: Vector2<f64>) -> f64 {
        if self.max_violation(p) <= 0.0 {
            return 0.0;
        }
        let n = self.vertices.len();
        (0..n)
            .map(|k| {
                let a = self.vertices[k];
                let b = self.vertices[(k + 1) % n];
                let ab = b - a;
                let t = ((p - a).dot(&ab) / ab.norm_squared().max(1e-300)).clamp(0.0, 1.0);
                (a + ab * t - p).norm()
            })
            .fold(f64::INFINITY, f64::min)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn foot(x: f64, y: f64) -> Foot {
        Foot {
            center: Vector3::new(x, y, 0.0),
            rect_x: Interval::new(-0.11, 0.15),
            rect_y: Interval::new(-0.08, 0.08),
            yaw: 0.0,
        }
    }

    /// Rotated soles: the corners are the rectangle turned about the centre, the hull of
    /// two turned soles contains both and every point between them, and the ranges in a
    /// frame bound the corners there.
    #[test]
    fn turned_soles_and_their_hull() {
        let mut rng = crate::util::rng::Rng::new(3);
        for _ in 0..200 {
            let mut a = foot(rng.uniform_in(-1.0, 1.0), rng.uniform_in(-1.0, 1.0));
            a.yaw = rng.uniform_in(-3.2, 3.2);
            let mut b = foot(
                a.center.x + rng.uniform_in(-0.3, 0.3),
                a.center.y + rng.uniform_in(-0.3, 0.3),
            );
            b.yaw = rng.uniform_in(-3.2, 3.2);
            // Corners at the rectangle's distances from the centre, and on the sole.
            for (k, c) in a.corners().iter().enumerate() {
                let (lx, ly) = [(-0.11, -0.08), (0.15, -0.08), (0.15, 0.08), (-0.11, 0.08)][k];
                let d = (c - Vector2::new(a.center.x, a.center.y)).norm();
                assert!((d - f64::sqrt(lx * lx + ly * ly)).abs() < 1e-12);
                assert!(a.contains(*c, 1e-12));
            }
            let hull = Polygon::of_feet(&a, &b);
            let pts: Vec<Vector2<f64>> = a.corners().into_iter().chain(b.corners()).collect();
            for p in &pts {
                assert!(hull.max_violation(*p) < 1e-12);
            }
            // Convex combinations of the corners are inside; the hull's vertices are corners.
            for _ in 0..20 {
                let (i, j) = (
                    (rng.uniform() * 8.0) as usize % 8,
                    (rng.uniform() * 8.0) as usize % 8,
                );
                let s = rng.uniform();
                assert!(hull.max_violation(pts[i] * s + pts[j] * (1.0 - s)) < 1e-12);
            }
            for v in &hull.vertices {
                assert!(pts.iter().any(|p| (p - v).norm() < 1e-12));
            }
            let frame = rng.uniform_in(-3.2, 3.2);
            let r = b.ranges_in(frame);
            for c in b.corners() {
                let (u, v) = (along(frame, 0, [c.x, c.y]), along(frame, 1, [c.x, c.y]));
                assert!(r[0].contains(u, 1e-12) && r[1].contains(v, 1e-12));
            }
            // A point just outside an edge of the sole, in its own frame, is not on it.
            let (s, co) = a.yaw.sin_cos();
            let out = Vector2::new(a.center.x + co * 0.151, a.center.y + s * 0.151);
            assert!(!a.contains(out, 0.0) && a.contains(out, 0.002));
        }
    }

    #[test]
    fn hull_of_two_offset_feet_is_a_hexagon_containing_both() {
        let a = foot(0.0, 0.0);
        let b = foot(0.2, 0.2);
        let p = Polygon::of_feet(&a, &b);
        assert_eq!(p.vertices.len(), 6);
        for c in a.corners().iter().chain(b.corners().iter()) {
            assert!(p.max_violation(*c) < 1e-12);
        }
        // The midpoint between the soles is inside; a point beside the diagonal is outside.
        assert!(p.max_violation(Vector2::new(0.1, 0.1)) < 0.0);
        assert!(p.max_violation(Vector2::new(0.15 + 0.05, -0.08 + 0.01)) > 0.0);
        for n in &p.normals {
            assert!((n.norm() - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn aligned_feet_give_a_rectangle_and_distance_is_euclidean() {
        let p = Polygon::of_feet(&foot(0.0, 0.0), &foot(0.0, 0.2));
        assert_eq!(p.vertices.len(), 4);
        let d = p.distance_outside(Vector2::new(0.15 + 0.03, 0.28 + 0.04));
        assert!((d - 0.05).abs() < 1e-12, "{d}");
        assert_eq!(p.distance_outside(Vector2::new(0.0, 0.1)), 0.0);
    }
}

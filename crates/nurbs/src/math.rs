//! The f64 vocabulary: vectors, frames, rigid/affine transforms and bounding boxes.

use std::ops::{Add, AddAssign, Div, Mul, Neg, Sub};

/// A 3D vector (also used for points; see [`Point3`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Vec3 {
    /// x component.
    pub x: f64,
    /// y component.
    pub y: f64,
    /// z component.
    pub z: f64,
}

/// A point in model space. Same representation as [`Vec3`].
pub type Point3 = Vec3;

impl Vec3 {
    /// The zero vector.
    pub const ZERO: Vec3 = Vec3::new(0.0, 0.0, 0.0);
    /// Unit x.
    pub const X: Vec3 = Vec3::new(1.0, 0.0, 0.0);
    /// Unit y.
    pub const Y: Vec3 = Vec3::new(0.0, 1.0, 0.0);
    /// Unit z.
    pub const Z: Vec3 = Vec3::new(0.0, 0.0, 1.0);

    /// Builds a vector from its components.
    pub const fn new(x: f64, y: f64, z: f64) -> Self {
        Vec3 { x, y, z }
    }
    /// Dot product.
    pub fn dot(self, o: Vec3) -> f64 {
        self.x * o.x + self.y * o.y + self.z * o.z
    }
    /// Cross product (right-handed).
    pub fn cross(self, o: Vec3) -> Vec3 {
        Vec3::new(self.y * o.z - self.z * o.y, self.z * o.x - self.x * o.z, self.x * o.y - self.y * o.x)
    }
    /// Euclidean length.
    pub fn length(self) -> f64 {
        self.dot(self).sqrt()
    }
    /// Unit vector in the same direction, or `None` for a zero or non-finite vector.
    pub fn try_normalize(self) -> Option<Vec3> {
        let l = self.length();
        (l > 0.0 && l.is_finite()).then(|| self / l)
    }
    /// Component-wise minimum.
    pub fn min(self, o: Vec3) -> Vec3 {
        Vec3::new(self.x.min(o.x), self.y.min(o.y), self.z.min(o.z))
    }
    /// Component-wise maximum.
    pub fn max(self, o: Vec3) -> Vec3 {
        Vec3::new(self.x.max(o.x), self.y.max(o.y), self.z.max(o.z))
    }
    /// True when every component is finite.
    pub fn is_finite(self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.z.is_finite()
    }
    /// A unit vector perpendicular to `self` (which must be non-zero).
    pub fn any_orthogonal(self) -> Vec3 {
        let a = if self.x.abs() <= self.y.abs() && self.x.abs() <= self.z.abs() {
            Vec3::X
        } else if self.y.abs() <= self.z.abs() {
            Vec3::Y
        } else {
            Vec3::Z
        };
        self.cross(a).try_normalize().unwrap_or(Vec3::X)
    }
    /// Components as an array.
    pub fn to_array(self) -> [f64; 3] {
        [self.x, self.y, self.z]
    }
}

impl Add for Vec3 {
    type Output = Vec3;
    fn add(self, o: Vec3) -> Vec3 {
        Vec3::new(self.x + o.x, self.y + o.y, self.z + o.z)
    }
}
impl AddAssign for Vec3 {
    fn add_assign(&mut self, o: Vec3) {
        *self = *self + o;
    }
}
impl Sub for Vec3 {
    type Output = Vec3;
    fn sub(self, o: Vec3) -> Vec3 {
        Vec3::new(self.x - o.x, self.y - o.y, self.z - o.z)
    }
}
impl Mul<f64> for Vec3 {
    type Output = Vec3;
    fn mul(self, s: f64) -> Vec3 {
        Vec3::new(self.x * s, self.y * s, self.z * s)
    }
}
impl Div<f64> for Vec3 {
    type Output = Vec3;
    fn div(self, s: f64) -> Vec3 {
        Vec3::new(self.x / s, self.y / s, self.z / s)
    }
}
impl Neg for Vec3 {
    type Output = Vec3;
    fn neg(self) -> Vec3 {
        Vec3::new(-self.x, -self.y, -self.z)
    }
}

/// A right-handed orthonormal frame: STEP's `AXIS2_PLACEMENT_3D` (and `_2D`, with `z` = +Z).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    /// Origin (`location`).
    pub origin: Point3,
    /// First in-plane axis (`ref_direction`, made perpendicular to `z`).
    pub x: Vec3,
    /// Second in-plane axis, `z × x`.
    pub y: Vec3,
    /// Main axis (`axis`).
    pub z: Vec3,
}

impl Default for Frame {
    fn default() -> Self {
        Frame { origin: Vec3::ZERO, x: Vec3::X, y: Vec3::Y, z: Vec3::Z }
    }
}

impl Frame {
    /// Builds a frame the way ISO 10303-42 does: `z` from `axis` (default +Z), `x` from
    /// `ref_direction` projected perpendicular to `z` (default: +X, or any perpendicular when
    /// +X is parallel to `z`). Returns `None` for a zero axis or a ref direction parallel to it.
    pub fn from_axis_ref(origin: Point3, axis: Option<Vec3>, ref_dir: Option<Vec3>) -> Option<Frame> {
        let z = axis.unwrap_or(Vec3::Z).try_normalize()?;
        let x = match ref_dir {
            Some(r) => (r - z * r.dot(z)).try_normalize()?,
            None => {
                let r = if z.x.abs() < 0.9 { Vec3::X } else { Vec3::Y };
                (r - z * r.dot(z)).try_normalize()?
            }
        };
        Some(Frame { origin, x, y: z.cross(x), z })
    }
    /// The point `origin + a·x + b·y + c·z`.
    pub fn at(&self, a: f64, b: f64, c: f64) -> Point3 {
        self.origin + self.x * a + self.y * b + self.z * c
    }
    /// This frame as the transform from its local coordinates to the parent's.
    pub fn to_transform(&self) -> Transform {
        Transform {
            m: [
                [self.x.x, self.y.x, self.z.x, self.origin.x],
                [self.x.y, self.y.y, self.z.y, self.origin.y],
                [self.x.z, self.y.z, self.z.z, self.origin.z],
            ],
        }
    }
}

/// An affine transform as a 3×4 row-major matrix: `p' = M[..3] · p + M[3]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    /// Rows of the matrix; column 3 is the translation.
    pub m: [[f64; 4]; 3],
}

impl Default for Transform {
    fn default() -> Self {
        Transform::IDENTITY
    }
}

impl Transform {
    /// The identity.
    pub const IDENTITY: Transform = Transform { m: [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]] };
    /// Uniform scale about the origin.
    pub fn scale(s: f64) -> Transform {
        Transform { m: [[s, 0.0, 0.0, 0.0], [0.0, s, 0.0, 0.0], [0.0, 0.0, s, 0.0]] }
    }
    /// Applies the transform to a point.
    pub fn apply_point(&self, p: Point3) -> Point3 {
        let m = &self.m;
        Vec3::new(
            m[0][0] * p.x + m[0][1] * p.y + m[0][2] * p.z + m[0][3],
            m[1][0] * p.x + m[1][1] * p.y + m[1][2] * p.z + m[1][3],
            m[2][0] * p.x + m[2][1] * p.y + m[2][2] * p.z + m[2][3],
        )
    }
    /// Applies the linear part to a vector.
    pub fn apply_vector(&self, v: Vec3) -> Vec3 {
        let m = &self.m;
        Vec3::new(
            m[0][0] * v.x + m[0][1] * v.y + m[0][2] * v.z,
            m[1][0] * v.x + m[1][1] * v.y + m[1][2] * v.z,
            m[2][0] * v.x + m[2][1] * v.y + m[2][2] * v.z,
        )
    }
    /// `self ∘ other`: applies `other` first, then `self`.
    pub fn then_after(&self, other: &Transform) -> Transform {
        let a = &self.m;
        let b = &other.m;
        let mut m = [[0.0; 4]; 3];
        for (r, row) in m.iter_mut().enumerate() {
            for (c, out) in row.iter_mut().enumerate() {
                let mut s = if c == 3 { a[r][3] } else { 0.0 };
                for (k, brow) in b.iter().enumerate() {
                    s += a[r][k] * brow[c];
                }
                *out = s;
            }
        }
        Transform { m }
    }
    /// Inverse of a transform whose linear part is invertible.
    pub fn try_inverse(&self) -> Option<Transform> {
        let m = &self.m;
        let det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
        if det == 0.0 || !det.is_finite() {
            return None;
        }
        let inv_det = 1.0 / det;
        let mut r = [[0.0; 4]; 3];
        r[0][0] = (m[1][1] * m[2][2] - m[1][2] * m[2][1]) * inv_det;
        r[0][1] = (m[0][2] * m[2][1] - m[0][1] * m[2][2]) * inv_det;
        r[0][2] = (m[0][1] * m[1][2] - m[0][2] * m[1][1]) * inv_det;
        r[1][0] = (m[1][2] * m[2][0] - m[1][0] * m[2][2]) * inv_det;
        r[1][1] = (m[0][0] * m[2][2] - m[0][2] * m[2][0]) * inv_det;
        r[1][2] = (m[0][2] * m[1][0] - m[0][0] * m[1][2]) * inv_det;
        r[2][0] = (m[1][0] * m[2][1] - m[1][1] * m[2][0]) * inv_det;
        r[2][1] = (m[0][1] * m[2][0] - m[0][0] * m[2][1]) * inv_det;
        r[2][2] = (m[0][0] * m[1][1] - m[0][1] * m[1][0]) * inv_det;
        let t = Vec3::new(m[0][3], m[1][3], m[2][3]);
        let lin = Transform {
            m: [[r[0][0], r[0][1], r[0][2], 0.0], [r[1][0], r[1][1], r[1][2], 0.0], [r[2][0], r[2][1], r[2][2], 0.0]],
        };
        let tt = -lin.apply_vector(t);
        r[0][3] = tt.x;
        r[1][3] = tt.y;
        r[2][3] = tt.z;
        Some(Transform { m: r })
    }
    /// True when the transform is the identity exactly.
    pub fn is_identity(&self) -> bool {
        *self == Transform::IDENTITY
    }
}

/// An axis-aligned bounding box; empty when `min > max`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BBox {
    /// Minimum corner.
    pub min: Point3,
    /// Maximum corner.
    pub max: Point3,
}

impl Default for BBox {
    fn default() -> Self {
        BBox::EMPTY
    }
}

impl BBox {
    /// The empty box.
    pub const EMPTY: BBox = BBox {
        min: Vec3::new(f64::INFINITY, f64::INFINITY, f64::INFINITY),
        max: Vec3::new(f64::NEG_INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY),
    };
    /// The largest coordinate a box takes in, in model units: past it a point is a damaged
    /// file's, in any unit (10¹⁵ m even in femtometres, the smallest a STEP file can declare).
    /// One B-spline control point at 10³⁰⁰ gave its part an infinite diagonal, and every face
    /// of the part a chord relative to it. Its squares stay far from overflowing.
    pub const MAX_COORDINATE: f64 = 1e30;

    /// Whether every coordinate of `p` is finite and within [`BBox::MAX_COORDINATE`].
    pub fn is_sane(p: Point3) -> bool {
        [p.x, p.y, p.z].iter().all(|x| x.abs() <= Self::MAX_COORDINATE)
    }
    /// True when nothing was added.
    pub fn is_empty(&self) -> bool {
        self.min.x > self.max.x
    }
    /// Grows the box to hold `p`. Points not finite or farther than [`BBox::MAX_COORDINATE`]
    /// from the origin along an axis are ignored.
    pub fn add(&mut self, p: Point3) {
        if Self::is_sane(p) {
            self.min = self.min.min(p);
            self.max = self.max.max(p);
        }
    }
    /// Grows the box to hold `o`.
    pub fn union(&mut self, o: &BBox) {
        if !o.is_empty() {
            self.add(o.min);
            self.add(o.max);
        }
    }
    /// Length of the diagonal (0 for an empty box).
    pub fn diagonal(&self) -> f64 {
        if self.is_empty() {
            0.0
        } else {
            (self.max - self.min).length()
        }
    }
    /// The box of the 8 transformed corners.
    pub fn transformed(&self, t: &Transform) -> BBox {
        let mut b = BBox::EMPTY;
        if self.is_empty() {
            return b;
        }
        for i in 0..8 {
            let p = Vec3::new(
                if i & 1 == 0 { self.min.x } else { self.max.x },
                if i & 2 == 0 { self.min.y } else { self.max.y },
                if i & 4 == 0 { self.min.z } else { self.max.z },
            );
            b.add(t.apply_point(p));
        }
        b
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_round_trips() {
        let f = Frame::from_axis_ref(Vec3::new(1.0, 2.0, 3.0), Some(Vec3::new(0.0, 1.0, 1.0)), Some(Vec3::X))
            .expect("valid frame");
        let t = f.to_transform();
        let inv = t.try_inverse().expect("rigid transform is invertible");
        let p = Vec3::new(0.3, -4.0, 7.5);
        let q = inv.apply_point(t.apply_point(p));
        assert!((q - p).length() < 1e-12);
        assert!(t
            .then_after(&inv)
            .m
            .iter()
            .flatten()
            .zip(Transform::IDENTITY.m.iter().flatten())
            .all(|(a, b)| (a - b).abs() < 1e-12));
    }

    /// A damaged file's control point (10³⁰⁰, or not finite) does not grow a box.
    #[test]
    fn a_box_ignores_points_past_the_largest_coordinate() {
        let mut b = BBox::EMPTY;
        b.add(Vec3::new(0.0, 0.0, 0.0));
        b.add(Vec3::new(1.0, 2.0, 2.0));
        b.add(Vec3::new(1.0, 1e300, 0.0));
        assert!(!BBox::is_sane(Vec3::new(1.0, 1e300, 0.0)) && BBox::is_sane(Vec3::new(1e29, 0.0, 0.0)));
        b.add(Vec3::new(f64::NAN, 0.0, 0.0));
        b.add(Vec3::new(0.0, 0.0, -2.0 * BBox::MAX_COORDINATE));
        assert_eq!(b.diagonal(), 3.0);
        b.add(Vec3::new(0.0, 0.0, BBox::MAX_COORDINATE));
        assert!(b.diagonal() >= BBox::MAX_COORDINATE);
    }

    #[test]
    fn frame_is_right_handed() {
        let f = Frame::from_axis_ref(Vec3::ZERO, Some(Vec3::Z), Some(Vec3::new(1.0, 1.0, 0.5))).expect("frame");
        assert!((f.x.cross(f.y) - f.z).length() < 1e-12);
        assert!(f.x.dot(f.z).abs() < 1e-12);
    }
}

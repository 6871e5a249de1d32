//! Planar math: [`Vec2`], [`Pose2`] (SE(2)) and angle helpers. All lengths in metres,
//! all angles in radians.

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use std::ops::{Add, AddAssign, Div, Mul, Neg, Sub, SubAssign};

/// A 2-D vector or point, in metres.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Vec2 {
    /// x coordinate.
    pub x: f64,
    /// y coordinate.
    pub y: f64,
}

impl Vec2 {
    /// The zero vector.
    pub const ZERO: Vec2 = Vec2 { x: 0.0, y: 0.0 };

    /// Creates a vector.
    #[inline]
    pub const fn new(x: f64, y: f64) -> Self {
        Self { x, y }
    }
    /// Unit vector at angle `a` from the x axis.
    #[inline]
    pub fn from_angle(a: f64) -> Self {
        Self::new(a.cos(), a.sin())
    }
    /// Dot product.
    #[inline]
    pub fn dot(self, o: Vec2) -> f64 {
        self.x * o.x + self.y * o.y
    }
    /// z component of the 3-D cross product.
    #[inline]
    pub fn cross(self, o: Vec2) -> f64 {
        self.x * o.y - self.y * o.x
    }
    /// Euclidean length.
    #[inline]
    pub fn norm(self) -> f64 {
        // sqrt of the squared norm: several times faster than `hypot`, and lengths in corral
        // (metres on a table) are far from overflow
        (self.x * self.x + self.y * self.y).sqrt()
    }
    /// Squared length.
    #[inline]
    pub fn norm2(self) -> f64 {
        self.x * self.x + self.y * self.y
    }
    /// Squared distance to another point.
    #[inline]
    pub fn dist2(self, o: Vec2) -> f64 {
        (self - o).norm2()
    }
    /// Distance to another point.
    #[inline]
    pub fn dist(self, o: Vec2) -> f64 {
        (self - o).norm()
    }
    /// Unit vector in the same direction, or zero for a zero vector.
    #[inline]
    pub fn normalized(self) -> Vec2 {
        let n = self.norm();
        if n > 0.0 {
            self / n
        } else {
            Vec2::ZERO
        }
    }
    /// Angle from the x axis.
    #[inline]
    pub fn angle(self) -> f64 {
        self.y.atan2(self.x)
    }
    /// Rotated by `a` radians counter-clockwise.
    #[inline]
    pub fn rotated(self, a: f64) -> Vec2 {
        let (s, c) = a.sin_cos();
        Vec2::new(c * self.x - s * self.y, s * self.x + c * self.y)
    }
    /// Perpendicular (rotated by +90°).
    #[inline]
    pub fn perp(self) -> Vec2 {
        Vec2::new(-self.y, self.x)
    }
    /// Both coordinates finite.
    #[inline]
    pub fn is_finite(self) -> bool {
        self.x.is_finite() && self.y.is_finite()
    }
    /// Linear interpolation.
    #[inline]
    pub fn lerp(self, o: Vec2, t: f64) -> Vec2 {
        self + (o - self) * t
    }
}

impl Add for Vec2 {
    type Output = Vec2;
    #[inline]
    fn add(self, o: Vec2) -> Vec2 {
        Vec2::new(self.x + o.x, self.y + o.y)
    }
}
impl AddAssign for Vec2 {
    #[inline]
    fn add_assign(&mut self, o: Vec2) {
        self.x += o.x;
        self.y += o.y;
    }
}
impl Sub for Vec2 {
    type Output = Vec2;
    #[inline]
    fn sub(self, o: Vec2) -> Vec2 {
        Vec2::new(self.x - o.x, self.y - o.y)
    }
}
impl SubAssign for Vec2 {
    #[inline]
    fn sub_assign(&mut self, o: Vec2) {
        self.x -= o.x;
        self.y -= o.y;
    }
}
impl Mul<f64> for Vec2 {
    type Output = Vec2;
    #[inline]
    fn mul(self, s: f64) -> Vec2 {
        Vec2::new(self.x * s, self.y * s)
    }
}
impl Div<f64> for Vec2 {
    type Output = Vec2;
    #[inline]
    fn div(self, s: f64) -> Vec2 {
        Vec2::new(self.x / s, self.y / s)
    }
}
impl Neg for Vec2 {
    type Output = Vec2;
    #[inline]
    fn neg(self) -> Vec2 {
        Vec2::new(-self.x, -self.y)
    }
}

/// A pose in SE(2): position and orientation.
///
/// ```
/// use corral_core::math::{Pose2, Vec2};
/// let p = Pose2::new(1.0, 0.0, std::f64::consts::FRAC_PI_2);
/// let w = p.transform_point(Vec2::new(1.0, 0.0));
/// assert!((w.x - 1.0).abs() < 1e-12 && (w.y - 1.0).abs() < 1e-12);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose2 {
    /// x position (m).
    pub x: f64,
    /// y position (m).
    pub y: f64,
    /// Orientation (rad).
    pub theta: f64,
}

impl Pose2 {
    /// Creates a pose.
    #[inline]
    pub const fn new(x: f64, y: f64, theta: f64) -> Self {
        Self { x, y, theta }
    }
    /// Pose from a position and angle.
    #[inline]
    pub fn from_parts(p: Vec2, theta: f64) -> Self {
        Self::new(p.x, p.y, theta)
    }
    /// The position part.
    #[inline]
    pub fn position(&self) -> Vec2 {
        Vec2::new(self.x, self.y)
    }
    /// Maps a point from this pose's body frame to the world frame.
    #[inline]
    pub fn transform_point(&self, p: Vec2) -> Vec2 {
        p.rotated(self.theta) + self.position()
    }
    /// Maps a world point into this pose's body frame.
    #[inline]
    pub fn inverse_transform_point(&self, p: Vec2) -> Vec2 {
        (p - self.position()).rotated(-self.theta)
    }
    /// Composition `self * other` (other expressed in self's frame).
    #[inline]
    pub fn compose(&self, other: &Pose2) -> Pose2 {
        let p = self.transform_point(other.position());
        Pose2::from_parts(p, wrap_angle(self.theta + other.theta))
    }
    /// Inverse transform.
    #[inline]
    pub fn inverse(&self) -> Pose2 {
        let p = (-self.position()).rotated(-self.theta);
        Pose2::from_parts(p, wrap_angle(-self.theta))
    }
    /// Relative transform `self⁻¹ · other` (paper 002, Sec. III-B: Δs = s⁻¹ · ŝ).
    #[inline]
    pub fn relative(&self, other: &Pose2) -> Pose2 {
        self.inverse().compose(other)
    }
    /// All components finite.
    #[inline]
    pub fn is_finite(&self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.theta.is_finite()
    }
    /// As an `[x, y, theta]` array.
    #[inline]
    pub fn to_array(&self) -> [f64; 3] {
        [self.x, self.y, self.theta]
    }
}

impl From<[f64; 3]> for Pose2 {
    fn from(a: [f64; 3]) -> Self {
        Pose2::new(a[0], a[1], a[2])
    }
}

/// Wraps an angle to (−π, π].
#[inline]
pub fn wrap_angle(a: f64) -> f64 {
    if a > -PI && a <= PI {
        return a;
    }
    let mut r = (a + PI).rem_euclid(2.0 * PI) - PI;
    if r <= -PI {
        r += 2.0 * PI;
    }
    r
}

/// Signed shortest angular difference `b − a`, accounting for an `order`-fold rotational
/// symmetry (`order` 1 = no symmetry, 4 = a square, 0 = fully symmetric such as a disk).
#[inline]
pub fn symmetric_angle_diff(a: f64, b: f64, order: u32) -> f64 {
    if order == 0 {
        return 0.0;
    }
    let period = 2.0 * PI / order as f64;
    let d = (b - a).rem_euclid(period);
    if d > period / 2.0 {
        d - period
    } else {
        d
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_angle_range() {
        for k in -20..20 {
            let a = k as f64 * 0.7;
            let w = wrap_angle(a);
            assert!(w > -PI && w <= PI, "{a} -> {w}");
            assert!(((a - w) / (2.0 * PI)).round() * 2.0 * PI - (a - w) < 1e-9);
        }
    }

    #[test]
    fn compose_inverse_is_identity() {
        let p = Pose2::new(0.3, -0.2, 1.1);
        let q = p.compose(&p.inverse());
        assert!(q.x.abs() < 1e-12 && q.y.abs() < 1e-12 && q.theta.abs() < 1e-12);
        let r = Pose2::new(-0.1, 0.5, -2.0);
        let rel = p.relative(&r);
        let back = p.compose(&rel);
        assert!((back.x - r.x).abs() < 1e-12 && (back.y - r.y).abs() < 1e-12);
        assert!(wrap_angle(back.theta - r.theta).abs() < 1e-12);
    }

    #[test]
    fn symmetric_diff_of_square() {
        assert!(symmetric_angle_diff(0.0, PI / 2.0, 4).abs() < 1e-12);
        assert!((symmetric_angle_diff(0.0, 0.3, 4) - 0.3).abs() < 1e-12);
        assert!((symmetric_angle_diff(0.0, PI / 2.0 - 0.3, 4) + 0.3).abs() < 1e-12);
        assert_eq!(symmetric_angle_diff(0.0, 2.0, 0), 0.0);
    }
}

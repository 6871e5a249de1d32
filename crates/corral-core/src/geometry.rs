//! Convex geometry used by validation, goals and feasibility checks: convex parts (polygons
//! and disks), overlap, distance, ray casting and convex hulls. Independent of the physics
//! engine.

use crate::math::{Pose2, Vec2};

/// A convex part of a shape in world (or body) coordinates.
#[derive(Debug, Clone, PartialEq)]
pub enum Convex {
    /// Convex polygon, counter-clockwise vertices.
    Polygon(Vec<Vec2>),
    /// Disk.
    Circle {
        /// Centre.
        center: Vec2,
        /// Radius (m).
        radius: f64,
    },
}

impl Convex {
    /// This part moved by `pose` (part given in body coordinates).
    pub fn transformed(&self, pose: &Pose2) -> Convex {
        match self {
            Convex::Polygon(v) => {
                // one sin/cos for all vertices (the same arithmetic as `transform_point`)
                let (s, c) = pose.theta.sin_cos();
                let t = pose.position();
                Convex::Polygon(
                    v.iter()
                        .map(|p| Vec2::new(c * p.x - s * p.y, s * p.x + c * p.y) + t)
                        .collect(),
                )
            }
            Convex::Circle { center, radius } => Convex::Circle {
                center: pose.transform_point(*center),
                radius: *radius,
            },
        }
    }

    /// Whether a point lies inside (or on) the part.
    pub fn contains(&self, p: Vec2) -> bool {
        match self {
            Convex::Polygon(v) => polygon_contains(v, p),
            Convex::Circle { center, radius } => center.dist(p) <= *radius,
        }
    }

    /// Distance from a point to the part (0 inside).
    pub fn distance_to_point(&self, p: Vec2) -> f64 {
        match self {
            Convex::Polygon(v) => {
                if polygon_contains(v, p) {
                    0.0
                } else {
                    polygon_boundary_distance(v, p)
                }
            }
            Convex::Circle { center, radius } => (center.dist(p) - radius).max(0.0),
        }
    }

    /// Penetration-free distance between two parts (0 when they touch or overlap).
    pub fn distance(&self, other: &Convex) -> f64 {
        match (self, other) {
            (
                Convex::Circle {
                    center: a,
                    radius: ra,
                },
                Convex::Circle {
                    center: b,
                    radius: rb,
                },
            ) => (a.dist(*b) - ra - rb).max(0.0),
            (Convex::Polygon(v), Convex::Circle { center, radius })
            | (Convex::Circle { center, radius }, Convex::Polygon(v)) => {
                if polygon_contains(v, *center) {
                    0.0
                } else {
                    (polygon_boundary_distance(v, *center) - radius).max(0.0)
                }
            }
            (Convex::Polygon(a), Convex::Polygon(b)) => polygon_distance(a, b),
        }
    }

    /// How deep the two parts overlap (m; 0 or less when they are apart): the depth that
    /// [`Self::overlaps`] compares with its tolerance.
    pub fn penetration(&self, other: &Convex) -> f64 {
        match (self, other) {
            (
                Convex::Circle {
                    center: a,
                    radius: ra,
                },
                Convex::Circle {
                    center: b,
                    radius: rb,
                },
            ) => ra + rb - a.dist(*b),
            (Convex::Polygon(v), Convex::Circle { center, radius })
            | (Convex::Circle { center, radius }, Convex::Polygon(v)) => {
                if polygon_contains(v, *center) {
                    radius + polygon_boundary_distance(v, *center)
                } else {
                    radius - polygon_boundary_distance(v, *center)
                }
            }
            (Convex::Polygon(a), Convex::Polygon(b)) => sat_penetration(a, b),
        }
    }

    /// Whether the two parts overlap by more than `tolerance` (touching is not overlap).
    pub fn overlaps(&self, other: &Convex, tolerance: f64) -> bool {
        match (self, other) {
            (
                Convex::Circle {
                    center: a,
                    radius: ra,
                },
                Convex::Circle {
                    center: b,
                    radius: rb,
                },
            ) => a.dist(*b) < ra + rb - tolerance,
            (Convex::Polygon(v), Convex::Circle { center, radius })
            | (Convex::Circle { center, radius }, Convex::Polygon(v)) => {
                if polygon_contains(v, *center) {
                    true
                } else {
                    polygon_boundary_distance(v, *center) < radius - tolerance
                }
            }
            (Convex::Polygon(a), Convex::Polygon(b)) => sat_penetration(a, b) > tolerance,
        }
    }

    /// Axis-aligned bounds `(min, max)`.
    pub fn aabb(&self) -> (Vec2, Vec2) {
        match self {
            Convex::Polygon(v) => {
                let mut lo = Vec2::new(f64::INFINITY, f64::INFINITY);
                let mut hi = Vec2::new(f64::NEG_INFINITY, f64::NEG_INFINITY);
                for p in v {
                    lo.x = lo.x.min(p.x);
                    lo.y = lo.y.min(p.y);
                    hi.x = hi.x.max(p.x);
                    hi.y = hi.y.max(p.y);
                }
                (lo, hi)
            }
            Convex::Circle { center, radius } => (
                Vec2::new(center.x - radius, center.y - radius),
                Vec2::new(center.x + radius, center.y + radius),
            ),
        }
    }

    /// Points that span the part (polygon vertices, or a 16-gon around a disk), for hulls.
    pub fn hull_points(&self, out: &mut Vec<Vec2>) {
        match self {
            Convex::Polygon(v) => out.extend_from_slice(v),
            Convex::Circle { center, radius } => {
                for k in 0..16 {
                    let a = k as f64 * std::f64::consts::TAU / 16.0;
                    // circumscribed 16-gon, so the hull covers the disk
                    let r = radius / (std::f64::consts::PI / 16.0).cos();
                    out.push(*center + Vec2::from_angle(a) * r);
                }
            }
        }
    }

    /// First intersection of the ray `origin + t·dir` (t ≥ 0, `dir` unit) with the part.
    pub fn ray_cast(&self, origin: Vec2, dir: Vec2) -> Option<f64> {
        match self {
            Convex::Circle { center, radius } => {
                let oc = origin - *center;
                let b = oc.dot(dir);
                let c = oc.norm2() - radius * radius;
                let disc = b * b - c;
                if disc < 0.0 {
                    return None;
                }
                let s = disc.sqrt();
                let t0 = -b - s;
                let t1 = -b + s;
                if t0 >= 0.0 {
                    Some(t0)
                } else if t1 >= 0.0 {
                    Some(0.0)
                } else {
                    None
                }
            }
            Convex::Polygon(v) => {
                if polygon_contains(v, origin) {
                    return Some(0.0);
                }
                let mut best: Option<f64> = None;
                for k in 0..v.len() {
                    let a = v[k];
                    let b = v[(k + 1) % v.len()];
                    if let Some(t) = ray_segment(origin, dir, a, b) {
                        best = Some(best.map_or(t, |bt: f64| bt.min(t)));
                    }
                }
                best
            }
        }
    }
}

/// Ray/segment intersection parameter.
fn ray_segment(o: Vec2, d: Vec2, a: Vec2, b: Vec2) -> Option<f64> {
    let e = b - a;
    let denom = d.cross(e);
    if denom.abs() < 1e-15 {
        return None;
    }
    let ao = a - o;
    let t = ao.cross(e) / denom;
    let u = ao.cross(d) / denom;
    if t >= 0.0 && (-1e-12..=1.0 + 1e-12).contains(&u) {
        Some(t)
    } else {
        None
    }
}

/// Point in convex CCW polygon (boundary counts as inside).
pub fn polygon_contains(v: &[Vec2], p: Vec2) -> bool {
    if v.len() < 3 {
        return false;
    }
    for k in 0..v.len() {
        let a = v[k];
        let b = v[(k + 1) % v.len()];
        if (b - a).cross(p - a) < -1e-12 {
            return false;
        }
    }
    true
}

/// Distance from a point to a segment.
pub fn point_segment_distance(p: Vec2, a: Vec2, b: Vec2) -> f64 {
    let ab = b - a;
    let l2 = ab.norm2();
    if l2 <= 0.0 {
        return p.dist(a);
    }
    let t = ((p - a).dot(ab) / l2).clamp(0.0, 1.0);
    p.dist(a + ab * t)
}

/// Distance from a point to a polygon's boundary.
pub fn polygon_boundary_distance(v: &[Vec2], p: Vec2) -> f64 {
    let mut d = f64::INFINITY;
    for k in 0..v.len() {
        d = d.min(point_segment_distance(p, v[k], v[(k + 1) % v.len()]));
    }
    d
}

/// Smallest penetration depth over the separating axes of two convex polygons; ≤ 0 means
/// separated (or touching).
pub fn sat_penetration(a: &[Vec2], b: &[Vec2]) -> f64 {
    let mut min_pen = f64::INFINITY;
    for (_, (amin, amax), (bmin, bmax)) in sat_axes(a, b) {
        let pen = amax.min(bmax) - amin.max(bmin);
        if pen < min_pen {
            min_pen = pen;
        }
        if min_pen <= 0.0 {
            return min_pen;
        }
    }
    min_pen
}

/// The separating-axis candidates of two convex polygons: each edge normal of `a`, then of
/// `b` (degenerate edges skipped), with both polygons' projections `(min, max)` onto it.
fn sat_axes<'a>(
    a: &'a [Vec2],
    b: &'a [Vec2],
) -> impl Iterator<Item = (Vec2, (f64, f64), (f64, f64))> + 'a {
    [a, b].into_iter().flat_map(move |poly| {
        (0..poly.len()).filter_map(move |k| {
            let e = poly[(k + 1) % poly.len()] - poly[k];
            let n = e.perp().normalized();
            (n != Vec2::ZERO).then(|| (n, project(a, n), project(b, n)))
        })
    })
}

/// The translation that moves convex polygon `a` out of `b` by the least distance (the
/// minimum translation vector over the separating axes), or `None` when they are separated
/// or touching.
///
/// ```
/// # use corral_core::geometry::sat_separation;
/// # use corral_core::math::Vec2;
/// let square = |x: f64| vec![
///     Vec2::new(x, 0.0), Vec2::new(x + 1.0, 0.0), Vec2::new(x + 1.0, 1.0), Vec2::new(x, 1.0),
/// ];
/// let out = sat_separation(&square(0.75), &square(0.0)).unwrap();
/// assert!((out.x - 0.25).abs() < 1e-12 && out.y.abs() < 1e-12);
/// assert!(sat_separation(&square(2.0), &square(0.0)).is_none());
/// ```
pub fn sat_separation(a: &[Vec2], b: &[Vec2]) -> Option<Vec2> {
    let mut best: Option<Vec2> = None;
    for (n, (amin, amax), (bmin, bmax)) in sat_axes(a, b) {
        // `a` moved along +n by `up`, or along −n by `down`, clears `b` on this axis
        let (up, down) = (bmax - amin, amax - bmin);
        if up <= 0.0 || down <= 0.0 {
            return None;
        }
        let t = if up <= down { n * up } else { n * -down };
        if best.is_none_or(|m| t.norm() < m.norm()) {
            best = Some(t);
        }
    }
    best
}

fn project(v: &[Vec2], n: Vec2) -> (f64, f64) {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for p in v {
        let d = p.dot(n);
        lo = lo.min(d);
        hi = hi.max(d);
    }
    (lo, hi)
}

/// Distance between two convex polygons (0 if they overlap).
pub fn polygon_distance(a: &[Vec2], b: &[Vec2]) -> f64 {
    if a.is_empty() || b.is_empty() {
        return f64::INFINITY;
    }
    if sat_penetration(a, b) > 0.0 {
        return 0.0;
    }
    let mut d = f64::INFINITY;
    for k in 0..a.len() {
        let (p, q) = (a[k], a[(k + 1) % a.len()]);
        for &r in b {
            d = d.min(point_segment_distance(r, p, q));
        }
    }
    for k in 0..b.len() {
        let (p, q) = (b[k], b[(k + 1) % b.len()]);
        for &r in a {
            d = d.min(point_segment_distance(r, p, q));
        }
    }
    if a.len() == 1 && b.len() == 1 {
        d = a[0].dist(b[0]);
    }
    d
}

/// Convex hull (Andrew's monotone chain), counter-clockwise, without collinear points.
pub fn convex_hull(points: &[Vec2]) -> Vec<Vec2> {
    let mut pts: Vec<Vec2> = points.iter().copied().filter(|p| p.is_finite()).collect();
    pts.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    pts.dedup();
    if pts.len() < 3 {
        return pts;
    }
    let mut lower: Vec<Vec2> = Vec::with_capacity(pts.len());
    for &p in &pts {
        while lower.len() >= 2
            && (lower[lower.len() - 1] - lower[lower.len() - 2]).cross(p - lower[lower.len() - 2])
                <= 0.0
        {
            lower.pop();
        }
        lower.push(p);
    }
    let mut upper: Vec<Vec2> = Vec::with_capacity(pts.len());
    for &p in pts.iter().rev() {
        while upper.len() >= 2
            && (upper[upper.len() - 1] - upper[upper.len() - 2]).cross(p - upper[upper.len() - 2])
                <= 0.0
        {
            upper.pop();
        }
        upper.push(p);
    }
    lower.pop();
    upper.pop();
    lower.extend(upper);
    lower
}

/// Signed area of a polygon (positive when counter-clockwise).
pub fn signed_area(v: &[Vec2]) -> f64 {
    let mut a = 0.0;
    for k in 0..v.len() {
        a += v[k].cross(v[(k + 1) % v.len()]);
    }
    a / 2.0
}

/// Whether a polygon (any orientation) is strictly convex and non-degenerate.
pub fn is_convex(v: &[Vec2]) -> bool {
    if v.len() < 3 {
        return false;
    }
    let mut sign = 0.0f64;
    let mut turning = 0.0f64;
    for k in 0..v.len() {
        let a = v[k];
        let b = v[(k + 1) % v.len()];
        let c = v[(k + 2) % v.len()];
        let z = (b - a).cross(c - b);
        turning += (b - a).cross(c - b).atan2((b - a).dot(c - b));
        if z.abs() < 1e-14 {
            continue;
        }
        if sign == 0.0 {
            sign = z.signum();
        } else if z.signum() != sign {
            return false;
        }
    }
    // a simple convex polygon turns exactly once; a star polygon turns twice or more
    sign != 0.0
        && signed_area(v).abs() > 1e-12
        && (turning.abs() - std::f64::consts::TAU).abs() < 1e-6
}

/// Distance between two convex hulls given as point sets (0 when they overlap).
pub fn hull_distance(a: &[Vec2], b: &[Vec2]) -> f64 {
    polygon_distance(a, b)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(c: Vec2, h: f64) -> Vec<Vec2> {
        vec![
            c + Vec2::new(-h, -h),
            c + Vec2::new(h, -h),
            c + Vec2::new(h, h),
            c + Vec2::new(-h, h),
        ]
    }

    #[test]
    fn hull_of_square_with_inner_points() {
        let mut pts = square(Vec2::ZERO, 1.0);
        pts.push(Vec2::new(0.1, 0.2));
        pts.push(Vec2::new(1.0, 0.0)); // collinear on an edge
        let h = convex_hull(&pts);
        assert_eq!(h.len(), 4);
        assert!((signed_area(&h) - 4.0).abs() < 1e-12);
    }

    #[test]
    fn polygon_distance_and_overlap() {
        let a = Convex::Polygon(square(Vec2::ZERO, 1.0));
        let b = Convex::Polygon(square(Vec2::new(3.0, 0.0), 1.0));
        assert!((a.distance(&b) - 1.0).abs() < 1e-12);
        assert!(!a.overlaps(&b, 0.0));
        let c = Convex::Polygon(square(Vec2::new(1.5, 0.0), 1.0));
        assert!(a.overlaps(&c, 0.0));
        assert_eq!(a.distance(&c), 0.0);
        let d = Convex::Circle {
            center: Vec2::new(0.0, 2.5),
            radius: 1.0,
        };
        assert!((a.distance(&d) - 0.5).abs() < 1e-12);
    }

    #[test]
    fn ray_hits_square_face() {
        let a = Convex::Polygon(square(Vec2::ZERO, 1.0));
        let t = a
            .ray_cast(Vec2::new(-5.0, 0.0), Vec2::new(1.0, 0.0))
            .unwrap();
        assert!((t - 4.0).abs() < 1e-12);
        assert!(a
            .ray_cast(Vec2::new(-5.0, 3.0), Vec2::new(1.0, 0.0))
            .is_none());
    }

    #[test]
    fn convexity() {
        assert!(is_convex(&square(Vec2::ZERO, 1.0)));
        let l = vec![
            Vec2::new(0.0, 0.0),
            Vec2::new(2.0, 0.0),
            Vec2::new(2.0, 1.0),
            Vec2::new(1.0, 0.5),
            Vec2::new(0.0, 1.0),
        ];
        assert!(!is_convex(&l));
        // a pentagram turns the same way at every vertex but winds twice
        let star: Vec<Vec2> = (0..5)
            .map(|k| Vec2::from_angle(k as f64 * 2.0 * std::f64::consts::TAU / 5.0))
            .collect();
        assert!(!is_convex(&star));
    }
}

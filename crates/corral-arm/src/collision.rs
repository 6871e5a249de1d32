//! Self-collision distance between the capsules of the arm.

use crate::kinematics::Kin;
use crate::model::{checked_link_pair, ArmModel, Joints};
use nalgebra::Vector3;

/// Squared distance between segments `[p1, q1]` and `[p2, q2]` (Ericson, *Real-Time
/// Collision Detection*, 5.1.9).
pub(crate) fn segment_distance2(
    p1: &Vector3<f64>,
    q1: &Vector3<f64>,
    p2: &Vector3<f64>,
    q2: &Vector3<f64>,
) -> f64 {
    const EPS: f64 = 1e-18;
    let d1 = q1 - p1;
    let d2 = q2 - p2;
    let r = p1 - p2;
    let a = d1.dot(&d1);
    let e = d2.dot(&d2);
    let f = d2.dot(&r);
    let (s, t);
    if a <= EPS && e <= EPS {
        return r.dot(&r);
    }
    if a <= EPS {
        s = 0.0;
        t = (f / e).clamp(0.0, 1.0);
    } else {
        let c = d1.dot(&r);
        if e <= EPS {
            t = 0.0;
            s = (-c / a).clamp(0.0, 1.0);
        } else {
            let b = d1.dot(&d2);
            let denom = a * e - b * b;
            let s0 = if denom > EPS {
                ((b * f - c * e) / denom).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let t0 = (b * s0 + f) / e;
            if t0 < 0.0 {
                t = 0.0;
                s = (-c / a).clamp(0.0, 1.0);
            } else if t0 > 1.0 {
                t = 1.0;
                s = ((b - c) / a).clamp(0.0, 1.0);
            } else {
                t = t0;
                s = s0;
            }
        }
    }
    let c1 = p1 + d1 * s;
    let c2 = p2 + d2 * t;
    (c1 - c2).norm_squared()
}

impl ArmModel {
    /// Minimum clearance between the capsules of links that can collide (see
    /// [`checked_link_pair`]): segment–segment distance minus both radii (m; negative when
    /// they overlap), with the pair of capsule frames `(lower, higher)` where it occurs.
    /// `(∞, (0, 0))` if no pair is checked.
    pub fn self_collision_distance(&self, q: &Joints) -> (f64, (usize, usize)) {
        self_collision_of(self, &self.kin(q))
    }
}

/// A capsule in the table frame: frame index, segment ends, radius, and its bounding sphere
/// (centre, radius including the capsule's).
#[derive(Clone, Copy)]
struct WorldCapsule {
    link: usize,
    a: Vector3<f64>,
    b: Vector3<f64>,
    radius: f64,
    centre: Vector3<f64>,
    bound: f64,
}

/// Self-collision clearance from a kinematics pass.
pub(crate) fn self_collision_of(m: &ArmModel, k: &Kin) -> (f64, (usize, usize)) {
    // the capsules in the table frame, on the stack for the usual model size
    const STACK: usize = 24;
    let empty = WorldCapsule {
        link: 0,
        a: Vector3::zeros(),
        b: Vector3::zeros(),
        radius: 0.0,
        centre: Vector3::zeros(),
        bound: 0.0,
    };
    let to_world = |c: &crate::model::Capsule| {
        let (r, p) = (&k.r[c.link], &k.p[c.link]);
        let a = p + r * Vector3::from(c.a);
        let b = p + r * Vector3::from(c.b);
        WorldCapsule {
            link: c.link,
            a,
            b,
            radius: c.radius,
            centre: (a + b) * 0.5,
            bound: 0.5 * (b - a).norm() + c.radius,
        }
    };
    let valid = m.capsules.iter().filter(|c| c.link < k.r.len());
    if m.capsules.len() <= STACK {
        let mut buf = [empty; STACK];
        let mut n = 0;
        for c in valid {
            buf[n] = to_world(c);
            n += 1;
        }
        closest_pair(&buf[..n])
    } else {
        let all: Vec<WorldCapsule> = valid.map(to_world).collect();
        closest_pair(&all)
    }
}

/// Smallest clearance over the checked pairs.
fn closest_pair(all: &[WorldCapsule]) -> (f64, (usize, usize)) {
    let mut best = (f64::INFINITY, (0, 0));
    for (i, ci) in all.iter().enumerate() {
        for cj in &all[i + 1..] {
            if !checked_link_pair(ci.link, cj.link) {
                continue;
            }
            // bounding spheres first: skip pairs that cannot beat the best clearance so far
            let lower = (ci.centre - cj.centre).norm() - ci.bound - cj.bound;
            if lower >= best.0 {
                continue;
            }
            let d = segment_distance2(&ci.a, &ci.b, &cj.a, &cj.b).sqrt() - ci.radius - cj.radius;
            if d < best.0 {
                best = (d, (ci.link.min(cj.link), ci.link.max(cj.link)));
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64, z: f64) -> Vector3<f64> {
        Vector3::new(x, y, z)
    }

    #[test]
    fn segment_distances() {
        // crossing at right angles, 1 apart in z
        let d = segment_distance2(
            &v(-1., 0., 0.),
            &v(1., 0., 0.),
            &v(0., -1., 1.),
            &v(0., 1., 1.),
        );
        assert!((d - 1.0).abs() < 1e-12);
        // parallel, offset
        let d = segment_distance2(
            &v(0., 0., 0.),
            &v(1., 0., 0.),
            &v(0., 2., 0.),
            &v(1., 2., 0.),
        );
        assert!((d - 4.0).abs() < 1e-12);
        // end to end
        let d = segment_distance2(
            &v(0., 0., 0.),
            &v(1., 0., 0.),
            &v(2., 0., 0.),
            &v(3., 0., 0.),
        );
        assert!((d - 1.0).abs() < 1e-12);
        // degenerate: points
        let d = segment_distance2(
            &v(0., 0., 0.),
            &v(0., 0., 0.),
            &v(0., 3., 4.),
            &v(0., 3., 4.),
        );
        assert!((d - 25.0).abs() < 1e-12);
        // point vs segment
        let d = segment_distance2(
            &v(0.5, 1., 0.),
            &v(0.5, 1., 0.),
            &v(0., 0., 0.),
            &v(1., 0., 0.),
        );
        assert!((d - 1.0).abs() < 1e-12);
    }
}

//! The scene: object shapes, objects with typed ids, classes, the workspace and static
//! obstacles, and the [`State`] (arrangement) of all objects.

use crate::geometry::{convex_hull, signed_area, Convex};
use crate::math::{Pose2, Vec2};
use serde::{Deserialize, Serialize};
use std::fmt;

/// A user-visible object id, unique within a task (the `id` field of a task file).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(transparent)]
pub struct ObjectId(pub u32);

impl fmt::Display for ObjectId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.0)
    }
}

/// Index of a class in [`crate::task::Task::classes`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(transparent)]
pub struct ClassId(pub u16);

/// An object class (colour group for sorting).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Class {
    /// Name used in task files.
    pub name: String,
    /// Display colour, `#rrggbb`.
    pub color: String,
}

/// A convex building block of a [`Shape`], in the shape's body frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case")]
pub enum Primitive {
    /// Axis-aligned rectangle centred at the origin.
    Box {
        /// Side lengths `[width, height]` (m).
        size: [f64; 2],
    },
    /// Disk centred at the origin.
    Circle {
        /// Radius (m).
        radius: f64,
    },
    /// Convex polygon, vertices in the body frame (either orientation; stored CCW).
    Polygon {
        /// Vertices `[[x, y], …]` (m).
        points: Vec<[f64; 2]>,
    },
}

impl Primitive {
    /// The primitive as a convex part placed at `offset`.
    pub fn to_convex(&self, offset: &Pose2) -> Convex {
        let local = match self {
            Primitive::Box { size } => {
                let (hx, hy) = (size[0] / 2.0, size[1] / 2.0);
                Convex::Polygon(vec![
                    Vec2::new(-hx, -hy),
                    Vec2::new(hx, -hy),
                    Vec2::new(hx, hy),
                    Vec2::new(-hx, hy),
                ])
            }
            Primitive::Circle { radius } => Convex::Circle {
                center: Vec2::ZERO,
                radius: *radius,
            },
            Primitive::Polygon { points } => {
                let pts: Vec<Vec2> = points.iter().map(|p| Vec2::new(p[0], p[1])).collect();
                Convex::Polygon(convex_hull(&pts))
            }
        };
        local.transformed(offset)
    }
}

/// A part of a compound shape: a primitive at an offset pose in the shape frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Part {
    /// Offset of the part in the shape frame.
    pub offset: Pose2,
    /// The convex primitive.
    pub primitive: Primitive,
}

/// An object's planar shape. Non-convex shapes are compounds of convex parts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Shape {
    /// Convex parts (one for box, circle and polygon shapes).
    pub parts: Vec<Part>,
    /// Order of rotational symmetry (1 = none, 2 = rectangle, 4 = square, 0 = disk).
    pub symmetry: u32,
    /// Convex parts in the body frame (cached).
    #[serde(skip)]
    local: Vec<Convex>,
    /// Radius of the smallest origin-centred disk that contains the shape.
    #[serde(skip)]
    bounding_radius: f64,
}

impl Shape {
    /// Builds a shape from parts with a given symmetry order.
    pub fn new(parts: Vec<Part>, symmetry: u32) -> Self {
        let local: Vec<Convex> = parts
            .iter()
            .map(|p| p.primitive.to_convex(&p.offset))
            .collect();
        let mut r: f64 = 0.0;
        for c in &local {
            match c {
                Convex::Polygon(v) => {
                    for p in v {
                        r = r.max(p.norm());
                    }
                }
                Convex::Circle { center, radius } => r = r.max(center.norm() + radius),
            }
        }
        Self {
            parts,
            symmetry,
            local,
            bounding_radius: r,
        }
    }

    /// A `w × h` box (a cube seen from above when `w == h`).
    pub fn cuboid(w: f64, h: f64) -> Self {
        let sym = if (w - h).abs() < 1e-12 { 4 } else { 2 };
        Self::new(
            vec![Part {
                offset: Pose2::default(),
                primitive: Primitive::Box { size: [w, h] },
            }],
            sym,
        )
    }

    /// A disk.
    pub fn circle(radius: f64) -> Self {
        Self::new(
            vec![Part {
                offset: Pose2::default(),
                primitive: Primitive::Circle { radius },
            }],
            0,
        )
    }

    /// Convex parts in the body frame.
    pub fn local_parts(&self) -> &[Convex] {
        &self.local
    }

    /// Convex parts placed at `pose`.
    pub fn world_parts(&self, pose: &Pose2) -> Vec<Convex> {
        self.local.iter().map(|c| c.transformed(pose)).collect()
    }

    /// Radius of the smallest origin-centred disk containing the shape (m).
    pub fn bounding_radius(&self) -> f64 {
        self.bounding_radius
    }

    /// Footprint area (m²), summing parts (parts are assumed not to overlap).
    pub fn area(&self) -> f64 {
        self.local
            .iter()
            .map(|c| match c {
                Convex::Polygon(v) => signed_area(v).abs(),
                Convex::Circle { radius, .. } => std::f64::consts::PI * radius * radius,
            })
            .sum()
    }

    /// Characteristic size: the larger side of the body-frame bounding box (m).
    pub fn size(&self) -> f64 {
        let (mut lo, mut hi) = (
            Vec2::new(f64::INFINITY, f64::INFINITY),
            Vec2::new(f64::NEG_INFINITY, f64::NEG_INFINITY),
        );
        for c in &self.local {
            let (a, b) = c.aabb();
            lo.x = lo.x.min(a.x);
            lo.y = lo.y.min(a.y);
            hi.x = hi.x.max(b.x);
            hi.y = hi.y.max(b.y);
        }
        (hi.x - lo.x).max(hi.y - lo.y)
    }

    /// Whether the shape at `pose` contains the world point `p`.
    pub fn contains(&self, pose: &Pose2, p: Vec2) -> bool {
        let q = pose.inverse_transform_point(p);
        self.local.iter().any(|c| c.contains(q))
    }

    /// Whether two placed shapes overlap by more than `tolerance`.
    pub fn overlaps(
        &self,
        pose: &Pose2,
        other: &Shape,
        other_pose: &Pose2,
        tolerance: f64,
    ) -> bool {
        if pose.position().dist(other_pose.position())
            > self.bounding_radius + other.bounding_radius
        {
            return false;
        }
        let a = self.world_parts(pose);
        let b = other.world_parts(other_pose);
        a.iter().any(|x| b.iter().any(|y| x.overlaps(y, tolerance)))
    }

    /// Whether the placed shape overlaps a placed convex part by more than `tolerance`.
    pub fn overlaps_convex(&self, pose: &Pose2, part: &Convex, tolerance: f64) -> bool {
        self.world_parts(pose)
            .iter()
            .any(|x| x.overlaps(part, tolerance))
    }

    /// Distance from the placed shape to a world point (0 inside).
    pub fn distance_to_point(&self, pose: &Pose2, p: Vec2) -> f64 {
        let q = pose.inverse_transform_point(p);
        self.local
            .iter()
            .map(|c| c.distance_to_point(q))
            .fold(f64::INFINITY, f64::min)
    }

    /// Points whose convex hull covers the placed shape.
    pub fn hull_points(&self, pose: &Pose2, out: &mut Vec<Vec2>) {
        for c in &self.local {
            c.transformed(pose).hull_points(out);
        }
    }

    /// First hit of a world ray with the placed shape.
    pub fn ray_cast(&self, pose: &Pose2, origin: Vec2, dir: Vec2) -> Option<f64> {
        let o = pose.inverse_transform_point(origin);
        let d = dir.rotated(-pose.theta);
        self.local
            .iter()
            .filter_map(|c| c.ray_cast(o, d))
            .fold(None, |acc: Option<f64>, t| {
                Some(acc.map_or(t, |a| a.min(t)))
            })
    }
}

/// A movable object.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Object {
    /// Unique id from the task file.
    pub id: ObjectId,
    /// Class index.
    pub class: ClassId,
    /// Footprint.
    pub shape: Shape,
    /// Mass (kg).
    pub mass: f64,
    /// Coulomb friction coefficient with other objects and the pusher.
    pub friction: f64,
}

/// The table: an axis-aligned rectangle with an out-of-bounds band inside it.
///
/// Object *positions* must stay inside the inner rectangle (`min + band`, `max − band`);
/// the pusher may use the whole rectangle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Workspace {
    /// Lower-left corner (m).
    pub min: Vec2,
    /// Upper-right corner (m).
    pub max: Vec2,
    /// Width of the out-of-bounds band inside the rectangle (m).
    pub band: f64,
}

impl Workspace {
    /// Inner (valid) rectangle `(min, max)` for object positions.
    pub fn inner(&self) -> (Vec2, Vec2) {
        (
            Vec2::new(self.min.x + self.band, self.min.y + self.band),
            Vec2::new(self.max.x - self.band, self.max.y - self.band),
        )
    }
    /// Whether an object position is valid (inside the inner rectangle).
    pub fn contains(&self, p: Vec2) -> bool {
        let (lo, hi) = self.inner();
        p.x >= lo.x && p.x <= hi.x && p.y >= lo.y && p.y <= hi.y
    }
    /// Whether a point is on the table at all (the pusher's domain).
    pub fn contains_outer(&self, p: Vec2) -> bool {
        p.x >= self.min.x && p.x <= self.max.x && p.y >= self.min.y && p.y <= self.max.y
    }
    /// Signed distance from a point to the inner rectangle's boundary (positive inside).
    pub fn inner_margin(&self, p: Vec2) -> f64 {
        let (lo, hi) = self.inner();
        (p.x - lo.x).min(hi.x - p.x).min(p.y - lo.y).min(hi.y - p.y)
    }
    /// Centre of the rectangle.
    pub fn center(&self) -> Vec2 {
        (self.min + self.max) * 0.5
    }
    /// Area of the whole rectangle (m²).
    pub fn area(&self) -> f64 {
        (self.max.x - self.min.x) * (self.max.y - self.min.y)
    }
    /// Area of the inner rectangle (m²).
    pub fn inner_area(&self) -> f64 {
        let (lo, hi) = self.inner();
        ((hi.x - lo.x) * (hi.y - lo.y)).max(0.0)
    }
}

/// A static obstacle (e.g. a bin wall): a convex polygon in world coordinates.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Obstacle {
    /// Counter-clockwise vertices (m).
    pub polygon: Vec<Vec2>,
}

impl Obstacle {
    /// The obstacle as a convex part.
    pub fn convex(&self) -> Convex {
        Convex::Polygon(self.polygon.clone())
    }
}

/// How the pusher gets from the end of one push to the start of the next (the task file's
/// top-level `transit`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TransitMode {
    /// The pusher lifts above the table and moves in a straight line (paper 002 Sec. VII).
    #[default]
    Lifted,
    /// The pusher stays on the table between pushes and moves along collision-free planar
    /// paths (paper 000's TRANSIT); planners plan those paths.
    Planar,
}

impl TransitMode {
    /// Whether this is the default, [`TransitMode::Lifted`].
    pub fn is_lifted(&self) -> bool {
        *self == TransitMode::Lifted
    }
}

/// The robot's pusher (end-effector footprint on the table).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Pusher {
    /// A round finger.
    Disk {
        /// Radius (m).
        radius: f64,
    },
    /// A flat fence whose pose is SE(2); its long side is along the local y axis and it
    /// pushes along its local x axis.
    Fence {
        /// Length of the flat face (m).
        width: f64,
        /// Thickness (m).
        thickness: f64,
    },
    /// Three round fingers in a row along the local y axis, pushing along the local x axis:
    /// the pusher of Song et al. (IROS 2020; \[20\] in paper 002), which sweeps several
    /// objects at once. The middle finger sits at the pose; the outer ones `spacing` to
    /// either side.
    ThreeFinger {
        /// Radius of each finger (m).
        radius: f64,
        /// Distance between neighbouring finger centres (m).
        spacing: f64,
    },
}

/// The rectangle of half-extents `hx` × `hy` about `pose` (body x along `hx`), its corners
/// counter-clockwise from (−hx, −hy): one sine and cosine for the four corners, the same
/// arithmetic as [`Pose2::transform_point`] on each.
fn rectangle_at(pose: &Pose2, hx: f64, hy: f64) -> Convex {
    let (s, c) = pose.theta.sin_cos();
    let t = pose.position();
    let at = |x: f64, y: f64| Vec2::new(c * x - s * y, s * x + c * y) + t;
    Convex::Polygon(vec![at(-hx, -hy), at(hx, -hy), at(hx, hy), at(-hx, hy)])
}

impl Default for Pusher {
    fn default() -> Self {
        Pusher::Disk { radius: 0.01 }
    }
}

impl Pusher {
    /// A three-finger pusher sized for 2.5 cm cubes: 6 mm fingers 3 cm apart, so the 1.8 cm
    /// gaps between them are narrower than a cube and the row sweeps what it meets.
    pub const THREE_FINGER: Pusher = Pusher::ThreeFinger {
        radius: 0.006,
        spacing: 0.03,
    };

    /// The pusher's footprint at `pose`: one convex part, or one per finger.
    pub fn parts(&self, pose: &Pose2) -> Vec<Convex> {
        match self {
            Pusher::ThreeFinger { radius, spacing } => [-1.0, 0.0, 1.0]
                .iter()
                .map(|k| Convex::Circle {
                    center: pose.transform_point(Vec2::new(0.0, k * spacing)),
                    radius: *radius,
                })
                .collect(),
            _ => vec![self.convex(pose)],
        }
    }

    /// Radius of the smallest circle about the pose that holds the footprint (m).
    pub fn reach(&self) -> f64 {
        match self {
            Pusher::Disk { radius } => *radius,
            Pusher::Fence { width, thickness } => 0.5 * width.hypot(*thickness),
            Pusher::ThreeFinger { radius, spacing } => spacing + radius,
        }
    }

    /// The pusher's footprint at `pose` as one convex part (the convex hull of the fingers
    /// for the three-finger pusher; use [`Pusher::parts`] for contact).
    pub fn convex(&self, pose: &Pose2) -> Convex {
        match self {
            Pusher::ThreeFinger { radius, spacing } => {
                let (hx, hy) = (*radius, spacing + radius);
                rectangle_at(pose, hx, hy)
            }
            Pusher::Disk { radius } => Convex::Circle {
                center: pose.position(),
                radius: *radius,
            },
            Pusher::Fence { width, thickness } => {
                let (hx, hy) = (thickness / 2.0, width / 2.0);
                rectangle_at(pose, hx, hy)
            }
        }
    }
    /// Half-extent along the pushing direction: how far the pusher's centre stays behind
    /// the contact point (m).
    pub fn depth(&self) -> f64 {
        match self {
            Pusher::Disk { radius } => *radius,
            Pusher::Fence { thickness, .. } => thickness / 2.0,
            Pusher::ThreeFinger { radius, .. } => *radius,
        }
    }
    /// Whether the dimensions are positive and finite.
    pub fn is_valid(&self) -> bool {
        match self {
            Pusher::Disk { radius } => radius.is_finite() && *radius > 0.0,
            Pusher::Fence { width, thickness } => {
                width.is_finite() && thickness.is_finite() && *width > 0.0 && *thickness > 0.0
            }
            Pusher::ThreeFinger { radius, spacing } => {
                radius.is_finite()
                    && spacing.is_finite()
                    && *radius > 0.0
                    && *spacing > 2.0 * radius
            }
        }
    }
}

/// An arrangement: one pose per object, in the order of [`crate::task::Task::objects`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct State {
    /// Object poses, aligned with the task's object list.
    pub poses: Vec<Pose2>,
}

impl State {
    /// A state from poses.
    pub fn new(poses: Vec<Pose2>) -> Self {
        Self { poses }
    }
    /// Number of objects.
    pub fn len(&self) -> usize {
        self.poses.len()
    }
    /// Whether there are no objects.
    pub fn is_empty(&self) -> bool {
        self.poses.is_empty()
    }
    /// Position of object `i`.
    pub fn position(&self, i: usize) -> Vec2 {
        self.poses[i].position()
    }
    /// Largest displacement of any object between two states (m).
    pub fn max_displacement(&self, other: &State) -> f64 {
        self.poses
            .iter()
            .zip(&other.poses)
            .map(|(a, b)| a.position().dist(b.position()))
            .fold(0.0, f64::max)
    }
    /// Per object, whether it moved between `self` and `later`: farther than `position` (m)
    /// or turned by more than `angle` (rad, the short way round).
    ///
    /// ```
    /// # use corral_core::{math::Pose2, scene::State};
    /// let a = State::new(vec![Pose2::new(0.0, 0.0, 0.0), Pose2::new(1.0, 0.0, 0.0)]);
    /// let b = State::new(vec![Pose2::new(0.0, 0.0, 0.1), Pose2::new(1.0005, 0.0, 0.0)]);
    /// assert_eq!(a.moved(&b, 0.001, 0.01).collect::<Vec<_>>(), [true, false]);
    /// ```
    pub fn moved<'s>(
        &'s self,
        later: &'s State,
        position: f64,
        angle: f64,
    ) -> impl Iterator<Item = bool> + 's {
        self.poses.iter().zip(&later.poses).map(move |(a, b)| {
            a.position().dist(b.position()) > position
                || crate::math::wrap_angle(a.theta - b.theta).abs() > angle
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn three_fingers_sit_in_a_row_across_the_push_direction() {
        let p = Pusher::THREE_FINGER;
        let pose = Pose2::new(0.1, 0.2, std::f64::consts::FRAC_PI_2);
        let parts = p.parts(&pose);
        assert_eq!(parts.len(), 3);
        // pushing along +y (θ = π/2): the fingers spread along x, 3 cm apart
        let xs: Vec<f64> = parts
            .iter()
            .map(|c| match c {
                Convex::Circle { center, radius } => {
                    assert!((radius - 0.006).abs() < 1e-12);
                    assert!((center.y - 0.2).abs() < 1e-12);
                    center.x
                }
                _ => panic!("a finger is a circle"),
            })
            .collect();
        for (x, want) in xs.iter().zip([0.13, 0.1, 0.07]) {
            assert!((x - want).abs() < 1e-12, "{xs:?}");
        }
        assert!((p.reach() - 0.036).abs() < 1e-12);
        assert_eq!(p.depth(), 0.006);
        assert!(p.is_valid());
        assert!(!Pusher::ThreeFinger {
            radius: 0.02,
            spacing: 0.03
        }
        .is_valid());
        // a point between two fingers is outside the footprint, inside the hull
        let gap = Convex::Circle {
            center: Vec2::new(0.115, 0.2),
            radius: 0.001,
        };
        assert!(!parts.iter().any(|c| c.overlaps(&gap, 0.0)));
        assert!(p.convex(&pose).overlaps(&gap, 0.0));
    }

    #[test]
    fn cube_properties() {
        let s = Shape::cuboid(0.04, 0.04);
        assert_eq!(s.symmetry, 4);
        assert!((s.area() - 0.0016).abs() < 1e-12);
        assert!((s.bounding_radius() - 0.02 * 2f64.sqrt()).abs() < 1e-12);
        assert!((s.size() - 0.04).abs() < 1e-12);
        let p = Pose2::new(0.1, 0.0, 0.3);
        assert!(s.contains(&p, Vec2::new(0.1, 0.0)));
        assert!(!s.contains(&p, Vec2::new(0.2, 0.0)));
        let t = s
            .ray_cast(
                &Pose2::new(0.0, 0.0, 0.0),
                Vec2::new(-1.0, 0.0),
                Vec2::new(1.0, 0.0),
            )
            .unwrap();
        assert!((t - 0.98).abs() < 1e-12);
    }

    #[test]
    fn inner_workspace() {
        let w = Workspace {
            min: Vec2::new(-0.2, -0.2),
            max: Vec2::new(0.2, 0.2),
            band: 0.02,
        };
        assert!(w.contains(Vec2::new(0.17, 0.0)));
        assert!(!w.contains(Vec2::new(0.19, 0.0)));
        assert!(w.contains_outer(Vec2::new(0.19, 0.0)));
        assert!((w.inner_area() - 0.36 * 0.36).abs() < 1e-12);
    }
}

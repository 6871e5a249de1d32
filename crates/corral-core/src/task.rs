//! Task files: the serde [`TaskSpec`] mirrors the TOML file; [`TaskSpec::validate`] checks it
//! once and resolves it into a [`Task`] that planners use (two-stage configuration).
//!
//! See `docs/task-format.md` for the file format with a full example.

use crate::error::TaskError;
use crate::geometry::{is_convex, Convex};
use crate::goal::{ClusterGoal, Goal, GoalTerm, PoseTarget, Region, RegionGroup, RegionMode};
use crate::math::{Pose2, Vec2};
use crate::rng::{stream, stream_with, Stream};
use crate::scene::{
    Class, ClassId, Object, ObjectId, Obstacle, Part, Primitive, Pusher, Shape, State, TransitMode,
    Workspace,
};
use rand::Rng;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, HashSet};
use std::path::Path;

/// Default object mass (kg): a 4 cm wooden cube weighs about 40 g; chosen 0.05.
pub const DEFAULT_MASS: f64 = 0.05;
/// Default object–object / pusher friction coefficient (wood on wood, chosen 0.4).
pub const DEFAULT_FRICTION: f64 = 0.4;
/// Most objects one `[[generate]]` section may ask for.
pub const MAX_GENERATED: u32 = 5000;

/// Fresh starts of random placement before a `[[generate]]` count is reported impossible:
/// sequential placement can jam (the last objects find only slivers of free space), and a
/// restart from another stream of the same seed usually packs them. The first attempt uses
/// the seed's own stream, so every instance that placed at once is unchanged.
pub const GENERATION_RESTARTS: u32 = 32;
/// Overlap tolerance when validating initial poses (m).
pub const OVERLAP_TOLERANCE: f64 = 1e-4;

const PALETTE: [&str; 8] = [
    "#d62728", "#1f77b4", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf",
];

/// The task file, as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskSpec {
    /// Task name (catalog name or free text).
    #[serde(default)]
    pub name: String,
    /// One-line description.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub description: String,
    /// Default seed for `[[generate]]` sections (overridden by `--seed`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// Planning budget the source paper uses for this task (s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub budget_s: Option<f64>,
    /// How the pusher moves between pushes: `"lifted"` (default) or `"planar"`.
    #[serde(default, skip_serializing_if = "TransitMode::is_lifted")]
    pub transit: TransitMode,
    /// Where the pusher's centre may be, `[[xmin, ymin], [xmax, ymax]]` (default: the whole
    /// table): the robot's reachable region ∩ the camera's field of view.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reachable: Option<[[f64; 2]; 2]>,
    /// The table.
    pub workspace: WorkspaceSpec,
    /// Object classes.
    #[serde(default)]
    pub classes: Vec<ClassSpec>,
    /// Static obstacles.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub obstacles: Vec<ObstacleSpec>,
    /// Explicitly placed objects.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub objects: Vec<ObjectSpec>,
    /// Randomly placed objects (seeded).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub generate: Vec<GenerateSpec>,
    /// The goal.
    #[serde(default)]
    pub goal: GoalSpec,
    /// The robot's pusher (default: a disk of radius 1 cm).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pusher: Option<Pusher>,
}

/// `[workspace]`: either `size` (centred at the origin) or `min` and `max`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct WorkspaceSpec {
    /// `[width, height]` (m), centred at the origin.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub size: Option<[f64; 2]>,
    /// Lower-left corner (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min: Option<[f64; 2]>,
    /// Upper-right corner (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max: Option<[f64; 2]>,
    /// Out-of-bounds band inside the rectangle (m).
    #[serde(default)]
    pub out_of_bounds: f64,
}

/// `[[classes]]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClassSpec {
    /// Name referenced by objects and goals.
    pub name: String,
    /// `#rrggbb` display colour.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub color: Option<String>,
}

/// `[[obstacles]]`: a convex polygon.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstacleSpec {
    /// Vertices `[[x, y], …]` (m).
    pub polygon: Vec<[f64; 2]>,
}

/// A shape in a task file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum ShapeSpec {
    /// Rectangle `size = [w, h]`.
    Box {
        /// `[width, height]` (m).
        size: [f64; 2],
    },
    /// Disk.
    Circle {
        /// Radius (m).
        radius: f64,
    },
    /// Convex polygon.
    Polygon {
        /// Vertices (m), body frame.
        points: Vec<[f64; 2]>,
        /// Rotational symmetry order (default 1).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        symmetry: Option<u32>,
    },
    /// Union of convex parts (non-convex shapes such as letters).
    Compound {
        /// Parts.
        parts: Vec<PartSpec>,
        /// Rotational symmetry order (default 1).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        symmetry: Option<u32>,
    },
}

/// One part of a compound shape.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(from = "PartRepr")]
pub struct PartSpec {
    /// The convex primitive (`type = "box" | "circle" | "polygon"`).
    #[serde(flatten)]
    pub primitive: Primitive,
    /// Offset `[x, y, theta]` in the shape frame.
    #[serde(default)]
    pub offset: [f64; 3],
}

/// How a [`PartSpec`] is read: `#[serde(flatten)]` cannot deny unknown fields, so a typo
/// such as `ofset` would be ignored silently; this tagged form rejects it.
#[derive(Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
enum PartRepr {
    Box {
        size: [f64; 2],
        #[serde(default)]
        offset: [f64; 3],
    },
    Circle {
        radius: f64,
        #[serde(default)]
        offset: [f64; 3],
    },
    Polygon {
        points: Vec<[f64; 2]>,
        #[serde(default)]
        offset: [f64; 3],
    },
}

impl From<PartRepr> for PartSpec {
    fn from(p: PartRepr) -> Self {
        let (primitive, offset) = match p {
            PartRepr::Box { size, offset } => (Primitive::Box { size }, offset),
            PartRepr::Circle { radius, offset } => (Primitive::Circle { radius }, offset),
            PartRepr::Polygon { points, offset } => (Primitive::Polygon { points }, offset),
        };
        PartSpec { primitive, offset }
    }
}

/// `[[objects]]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectSpec {
    /// Unique non-negative id.
    pub id: u32,
    /// Class name.
    pub class: String,
    /// Footprint.
    pub shape: ShapeSpec,
    /// Initial pose `[x, y, theta]` (m, m, rad).
    pub pose: [f64; 3],
    /// Mass (kg).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass: Option<f64>,
    /// Friction coefficient.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub friction: Option<f64>,
}

/// `[[generate]]`: `count` objects of one class at random, non-overlapping poses.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GenerateSpec {
    /// Class name.
    pub class: String,
    /// How many objects.
    pub count: u32,
    /// Footprint.
    pub shape: ShapeSpec,
    /// Mass (kg).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass: Option<f64>,
    /// Friction coefficient.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub friction: Option<f64>,
    /// Placement rectangle `[[xmin, ymin], [xmax, ymax]]` (default: the inner workspace).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub region: Option<[[f64; 2]; 2]>,
    /// Minimum gap between generated objects (m, default 0.005).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gap: Option<f64>,
    /// Random orientations (default true); `false` keeps θ = 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotate: Option<bool>,
}

/// `[goal]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct GoalSpec {
    /// `[[goal.regions]]`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub regions: Vec<RegionGroupSpec>,
    /// `[[goal.poses]]`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub poses: Vec<PoseGoalSpec>,
    /// `[goal.clusters]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clusters: Option<ClusterSpec>,
    /// `[goal.slots]`: a list of goal poses, one object each.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slots: Option<SlotsSpec>,
    /// `[goal.random_poses]`: seeded random, non-overlapping goal poses.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub random_poses: Option<RandomPosesSpec>,
}

/// How `[goal.slots]` gives each object its slot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SlotAssign {
    /// Once, when the task is built: the one-to-one assignment of objects to slots with the
    /// least summed distance from the objects' initial positions (paper 000's inside-box).
    #[default]
    Nearest,
    /// The k-th constrained object gets the k-th slot.
    InOrder,
}

/// `[goal.slots]`: goal poses that are assigned to the objects once, when the task is built.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SlotsSpec {
    /// Slot poses `[[x, y, theta], …]`, at least one per constrained object.
    pub poses: Vec<[f64; 3]>,
    /// `"nearest"` (default) or `"in-order"`.
    #[serde(default)]
    pub assign: SlotAssign,
    /// The constrained object ids (default: every object, in task order).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub objects: Option<Vec<u32>>,
    /// Position tolerance (m, default 0.01).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub position_tolerance: Option<f64>,
    /// Rotation tolerance (rad, default 10°).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotation_tolerance: Option<f64>,
}

/// `[goal.random_poses]`: a random goal pose per object, drawn from the task seed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct RandomPosesSpec {
    /// Rectangle `[[xmin, ymin], [xmax, ymax]]` the goal footprints lie in (default: the
    /// inner workspace; clipped to it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub region: Option<[[f64; 2]; 2]>,
    /// Least distance between goal footprints, and to obstacles and other goal poses (m,
    /// default 0.01).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gap: Option<f64>,
    /// The constrained object ids (default: every object).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub objects: Option<Vec<u32>>,
    /// Position tolerance (m, default 0.01).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub position_tolerance: Option<f64>,
    /// Rotation tolerance (rad, default 10°).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotation_tolerance: Option<f64>,
}

/// Default position tolerance of pose goals (m): paper 000's success threshold, 1 cm.
pub const DEFAULT_POSITION_TOLERANCE: f64 = 0.01;
/// Default rotation tolerance of pose goals (rad): paper 000's 10°.
pub const DEFAULT_ROTATION_TOLERANCE: f64 = 10.0 * (std::f64::consts::PI / 180.0);
/// Default gap between random goal poses (m).
pub const DEFAULT_GOAL_GAP: f64 = 0.01;
/// Sub-streams of [`Stream::TaskGeneration`] from this one on draw `[goal.random_poses]`
/// (one per fresh start), apart from the object placement's (0 and its restarts 1…31).
const GOAL_SUBSTREAM: u64 = 0x4000_0000;

/// `[[goal.regions]]`: the objects of a class (or listed ids) must lie in these regions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RegionGroupSpec {
    /// Class whose objects this group constrains.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub class: Option<String>,
    /// Object ids this group constrains (instead of `class`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub objects: Option<Vec<u32>>,
    /// `"any"` (default) or `"assign"`.
    #[serde(default)]
    pub mode: RegionMode,
    /// Circular regions.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub circles: Vec<CircleSpec>,
    /// Convex polygon regions.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub polygons: Vec<Vec<[f64; 2]>>,
}

/// A circle `{ center = [x, y], radius = r }`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CircleSpec {
    /// Centre (m).
    pub center: [f64; 2],
    /// Radius (m).
    pub radius: f64,
}

/// `[[goal.poses]]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseGoalSpec {
    /// Object id.
    pub object: u32,
    /// Goal pose `[x, y, theta]`.
    pub pose: [f64; 3],
    /// Position tolerance (m, default 0.01).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub position_tolerance: Option<f64>,
    /// Rotation tolerance (rad, default 10°).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotation_tolerance: Option<f64>,
    /// Rotational symmetry order (default: the shape's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub symmetry: Option<u32>,
}

/// `[goal.clusters]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClusterSpec {
    /// ε_d (m).
    pub epsilon: f64,
    /// ρ (m; default ε_d + 2 × mean object size).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rho: Option<f64>,
    /// λ (default 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lambda: Option<f64>,
}

/// A validated task: scene, goal and initial arrangement.
#[derive(Debug, Clone)]
pub struct Task {
    /// Name.
    pub name: String,
    /// Description.
    pub description: String,
    /// Table.
    pub workspace: Workspace,
    /// Classes, indexed by [`ClassId`].
    pub classes: Vec<Class>,
    /// Objects; [`State::poses`] is aligned with this list.
    pub objects: Vec<Object>,
    /// Static obstacles.
    pub obstacles: Vec<Obstacle>,
    /// Goal.
    pub goal: Goal,
    /// Initial arrangement.
    pub initial: State,
    /// Planning budget from the source paper (s), if the file gives one.
    pub budget_s: Option<f64>,
    /// The robot's pusher.
    pub pusher: Pusher,
    /// How the pusher moves between pushes.
    pub transit: TransitMode,
    /// Where the pusher's centre may be `(min, max)`, if the task limits it (within the
    /// workspace); see [`Task::pusher_may_be_at`].
    pub reachable: Option<(Vec2, Vec2)>,
    /// Seed used for generated objects.
    pub seed: u64,
    /// The spec this task was built from.
    pub spec: TaskSpec,
}

fn invalid(field: impl Into<String>, message: impl Into<String>) -> TaskError {
    TaskError::Invalid {
        file: None,
        field: field.into(),
        message: message.into(),
    }
}

fn finite(field: &str, vals: &[f64]) -> Result<(), TaskError> {
    if vals.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(invalid(
            field,
            "contains a NaN or infinite number; write a finite value in metres/radians",
        ))
    }
}

impl ShapeSpec {
    /// Validates and builds the shape; `field` names it in errors.
    pub fn build(&self, field: &str) -> Result<Shape, TaskError> {
        let prim = |p: &Primitive, f: &str| -> Result<(), TaskError> {
            match p {
                Primitive::Box { size } => {
                    finite(f, size)?;
                    if size[0] <= 0.0 || size[1] <= 0.0 {
                        return Err(invalid(
                            format!("{f}.size"),
                            format!("box sides must be positive, got {size:?}"),
                        ));
                    }
                }
                Primitive::Circle { radius } => {
                    finite(f, &[*radius])?;
                    if *radius <= 0.0 {
                        return Err(invalid(
                            format!("{f}.radius"),
                            format!("radius must be positive, got {radius}"),
                        ));
                    }
                }
                Primitive::Polygon { points } => {
                    let flat: Vec<f64> = points.iter().flat_map(|p| [p[0], p[1]]).collect();
                    finite(f, &flat)?;
                    let v: Vec<Vec2> = points.iter().map(|p| Vec2::new(p[0], p[1])).collect();
                    if v.len() < 3 || !is_convex(&v) {
                        return Err(invalid(
                            format!("{f}.points"),
                            "polygon must have at least 3 vertices and be convex; split a non-convex shape into parts with type = \"compound\"",
                        ));
                    }
                }
            }
            Ok(())
        };
        match self {
            ShapeSpec::Box { size } => {
                let p = Primitive::Box { size: *size };
                prim(&p, field)?;
                Ok(Shape::cuboid(size[0], size[1]))
            }
            ShapeSpec::Circle { radius } => {
                prim(&Primitive::Circle { radius: *radius }, field)?;
                Ok(Shape::circle(*radius))
            }
            ShapeSpec::Polygon { points, symmetry } => {
                let p = Primitive::Polygon {
                    points: points.clone(),
                };
                prim(&p, field)?;
                Ok(Shape::new(
                    vec![Part {
                        offset: Pose2::default(),
                        primitive: p,
                    }],
                    symmetry.unwrap_or(1),
                ))
            }
            ShapeSpec::Compound { parts, symmetry } => {
                if parts.is_empty() {
                    return Err(invalid(
                        format!("{field}.parts"),
                        "a compound shape needs at least one part",
                    ));
                }
                let mut out = Vec::with_capacity(parts.len());
                for (k, p) in parts.iter().enumerate() {
                    let f = format!("{field}.parts[{k}]");
                    prim(&p.primitive, &f)?;
                    finite(&format!("{f}.offset"), &p.offset)?;
                    out.push(Part {
                        offset: Pose2::from(p.offset),
                        primitive: p.primitive.clone(),
                    });
                }
                Ok(Shape::new(out, symmetry.unwrap_or(1)))
            }
        }
    }
}

impl TaskSpec {
    /// Parses TOML text. `origin` names the file in error messages.
    pub fn from_toml(text: &str, origin: &str) -> Result<TaskSpec, TaskError> {
        toml::from_str(text).map_err(|e| TaskError::Parse {
            file: origin.to_string(),
            message: e.to_string(),
        })
    }

    /// Reads and parses a task file.
    pub fn load(path: &Path) -> Result<TaskSpec, TaskError> {
        let text = std::fs::read_to_string(path).map_err(|e| TaskError::Io {
            file: path.display().to_string(),
            message: e.to_string(),
        })?;
        Self::from_toml(&text, &path.display().to_string())
    }

    /// Serialises back to TOML.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).unwrap_or_else(|e| format!("# could not serialise task: {e}\n"))
    }

    /// Validates the spec and resolves it into a [`Task`]. `seed` overrides the file's
    /// `seed` for `[[generate]]` sections.
    pub fn validate(&self, seed: Option<u64>) -> Result<Task, TaskError> {
        let seed = seed.or(self.seed).unwrap_or(0);
        // --- workspace
        let w = &self.workspace;
        let (min, max) = match (w.size, w.min, w.max) {
            (Some(s), None, None) => {
                finite("workspace.size", &s)?;
                ([-s[0] / 2.0, -s[1] / 2.0], [s[0] / 2.0, s[1] / 2.0])
            }
            (None, Some(a), Some(b)) => {
                finite("workspace.min", &a)?;
                finite("workspace.max", &b)?;
                (a, b)
            }
            _ => {
                return Err(invalid(
                    "workspace",
                    "give either `size = [width, height]` (centred at the origin) or both `min` and `max`",
                ))
            }
        };
        if max[0] <= min[0] || max[1] <= min[1] {
            return Err(invalid(
                "workspace",
                "the workspace rectangle must have positive width and height",
            ));
        }
        finite("workspace.out_of_bounds", &[w.out_of_bounds])?;
        if w.out_of_bounds < 0.0 || 2.0 * w.out_of_bounds >= (max[0] - min[0]).min(max[1] - min[1])
        {
            return Err(invalid(
                "workspace.out_of_bounds",
                "the band must be ≥ 0 and leave a non-empty inner rectangle",
            ));
        }
        let workspace = Workspace {
            min: Vec2::new(min[0], min[1]),
            max: Vec2::new(max[0], max[1]),
            band: w.out_of_bounds,
        };
        // --- classes
        if self.classes.is_empty() {
            return Err(invalid(
                "classes",
                "declare at least one [[classes]] entry with a `name`",
            ));
        }
        let mut class_index: BTreeMap<&str, ClassId> = BTreeMap::new();
        let mut classes = Vec::new();
        for (k, c) in self.classes.iter().enumerate() {
            if c.name.is_empty() {
                return Err(invalid(
                    format!("classes[{k}].name"),
                    "class names must not be empty",
                ));
            }
            if class_index
                .insert(c.name.as_str(), ClassId(k as u16))
                .is_some()
            {
                return Err(invalid(
                    format!("classes[{k}].name"),
                    format!("class `{}` is declared twice", c.name),
                ));
            }
            let color = match &c.color {
                Some(col) => {
                    let ok = col.len() == 7
                        && col.starts_with('#')
                        && col[1..].chars().all(|ch| ch.is_ascii_hexdigit());
                    if !ok {
                        return Err(invalid(
                            format!("classes[{k}].color"),
                            format!("`{col}` is not a colour; write `#rrggbb`"),
                        ));
                    }
                    col.clone()
                }
                None => PALETTE[k % PALETTE.len()].to_string(),
            };
            classes.push(Class {
                name: c.name.clone(),
                color,
            });
        }
        let lookup_class = |name: &str, field: String| -> Result<ClassId, TaskError> {
            class_index.get(name).copied().ok_or_else(|| {
                let known: Vec<&str> = class_index.keys().copied().collect();
                invalid(field, format!("unknown class `{name}`; declared classes are {known:?} — add a [[classes]] entry or fix the name"))
            })
        };
        // --- obstacles
        let mut obstacles = Vec::new();
        for (k, o) in self.obstacles.iter().enumerate() {
            let f = format!("obstacles[{k}].polygon");
            let flat: Vec<f64> = o.polygon.iter().flat_map(|p| [p[0], p[1]]).collect();
            finite(&f, &flat)?;
            let v: Vec<Vec2> = o.polygon.iter().map(|p| Vec2::new(p[0], p[1])).collect();
            if v.len() < 3 || !is_convex(&v) {
                return Err(invalid(f, "an obstacle must be a convex polygon with at least 3 vertices; split others into several obstacles"));
            }
            obstacles.push(Obstacle {
                polygon: crate::geometry::convex_hull(&v),
            });
        }
        // --- explicit objects
        let mut objects: Vec<Object> = Vec::new();
        let mut poses: Vec<Pose2> = Vec::new();
        let mut fields: Vec<String> = Vec::new();
        let mut ids: HashSet<u32> = HashSet::new();
        let check_mass = |m: Option<f64>, f: String| -> Result<f64, TaskError> {
            let m = m.unwrap_or(DEFAULT_MASS);
            if !m.is_finite() || m <= 0.0 {
                return Err(invalid(
                    f,
                    format!("mass must be a positive number of kilograms, got {m}"),
                ));
            }
            Ok(m)
        };
        let check_friction = |mu: Option<f64>, f: String| -> Result<f64, TaskError> {
            let mu = mu.unwrap_or(DEFAULT_FRICTION);
            if !mu.is_finite() || mu < 0.0 {
                return Err(invalid(
                    f,
                    format!("friction must be a number ≥ 0, got {mu}"),
                ));
            }
            Ok(mu)
        };
        for (k, o) in self.objects.iter().enumerate() {
            let f = format!("objects[{k}]");
            if !ids.insert(o.id) {
                return Err(invalid(
                    format!("{f}.id"),
                    format!("id {} is used twice; ids must be unique", o.id),
                ));
            }
            let class = lookup_class(&o.class, format!("{f}.class"))?;
            let shape = o.shape.build(&format!("{f}.shape"))?;
            finite(&format!("{f}.pose"), &o.pose)?;
            let pose = Pose2::from(o.pose);
            if !workspace.contains(pose.position()) {
                let (lo, hi) = workspace.inner();
                return Err(invalid(
                    format!("{f}.pose"),
                    format!(
                        "object {} at ({:.3}, {:.3}) is off the table: positions must lie in [{:.3}, {:.3}] × [{:.3}, {:.3}], the table without its {:.3} m out-of-bounds band; move it inwards",
                        o.id, pose.x, pose.y, lo.x, hi.x, lo.y, hi.y, workspace.band
                    ),
                ));
            }
            let mass = check_mass(o.mass, format!("{f}.mass"))?;
            let friction = check_friction(o.friction, format!("{f}.friction"))?;
            objects.push(Object {
                id: ObjectId(o.id),
                class,
                shape,
                mass,
                friction,
            });
            poses.push(pose);
            fields.push(f);
        }
        // overlap among explicit objects and with obstacles
        let obstacle_parts: Vec<Convex> = obstacles.iter().map(|o| o.convex()).collect();
        for a in 0..objects.len() {
            for b in (a + 1)..objects.len() {
                if objects[a].shape.overlaps(
                    &poses[a],
                    &objects[b].shape,
                    &poses[b],
                    OVERLAP_TOLERANCE,
                ) {
                    return Err(invalid(
                        format!("{}.pose", fields[b]),
                        format!(
                            "object {} overlaps object {} ({}); move one of them so their footprints do not intersect",
                            objects[b].id, objects[a].id, fields[a]
                        ),
                    ));
                }
            }
            for (k, ob) in obstacle_parts.iter().enumerate() {
                if objects[a]
                    .shape
                    .overlaps_convex(&poses[a], ob, OVERLAP_TOLERANCE)
                {
                    return Err(invalid(
                        format!("{}.pose", fields[a]),
                        format!(
                            "object {} overlaps obstacles[{k}]; move it off the obstacle",
                            objects[a].id
                        ),
                    ));
                }
            }
        }
        // --- generated objects
        let explicit = objects.len();
        let explicit_ids = ids.clone();
        'restarts: for restart in 0..GENERATION_RESTARTS {
            let mut rng = if restart == 0 {
                stream(seed, Stream::TaskGeneration)
            } else {
                stream_with(seed, Stream::TaskGeneration, restart as u64)
            };
            objects.truncate(explicit);
            poses.truncate(explicit);
            ids = explicit_ids.clone();
            // saturating/wrapping: an explicit id of u32::MAX must not overflow (free ids below it
            // are found by wrapping around)
            let mut next_id = ids.iter().max().map_or(0, |m| m.saturating_add(1));
            for (k, g) in self.generate.iter().enumerate() {
                let f = format!("generate[{k}]");
                if g.count > MAX_GENERATED {
                    return Err(invalid(
                        format!("{f}.count"),
                        format!(
                            "at most {MAX_GENERATED} objects per [[generate]] section, got {}",
                            g.count
                        ),
                    ));
                }
                let class = lookup_class(&g.class, format!("{f}.class"))?;
                let shape = g.shape.build(&format!("{f}.shape"))?;
                let mass = check_mass(g.mass, format!("{f}.mass"))?;
                let friction = check_friction(g.friction, format!("{f}.friction"))?;
                let gap = g.gap.unwrap_or(0.005);
                finite(&format!("{f}.gap"), &[gap])?;
                if gap < 0.0 {
                    // a negative gap would let generated objects overlap
                    return Err(invalid(
                        format!("{f}.gap"),
                        format!(
                            "the gap must be ≥ 0 m, got {gap}; generated objects must not overlap"
                        ),
                    ));
                }
                let (ilo, ihi) = workspace.inner();
                let (lo, hi) = match g.region {
                    Some(r) => {
                        finite(
                            &format!("{f}.region"),
                            &[r[0][0], r[0][1], r[1][0], r[1][1]],
                        )?;
                        (
                            Vec2::new(r[0][0].max(ilo.x), r[0][1].max(ilo.y)),
                            Vec2::new(r[1][0].min(ihi.x), r[1][1].min(ihi.y)),
                        )
                    }
                    None => (ilo, ihi),
                };
                // keep the whole footprint on the inner table so nothing starts in the band
                let m = shape.bounding_radius();
                let (lo, hi) = (Vec2::new(lo.x + m, lo.y + m), Vec2::new(hi.x - m, hi.y - m));
                if hi.x <= lo.x || hi.y <= lo.y {
                    return Err(invalid(
                        format!("{f}.region"),
                        "the placement region is smaller than one object; enlarge it",
                    ));
                }
                let rotate = g.rotate.unwrap_or(true);
                for n in 0..g.count {
                    let others = objects.iter().map(|o| &o.shape).zip(&poses);
                    let found = sample_clear_pose(
                        &mut rng,
                        &shape,
                        (lo, hi),
                        rotate,
                        gap,
                        others,
                        &obstacle_parts,
                    );
                    let placed = found.is_some();
                    if let Some(p) = found {
                        while ids.contains(&next_id) {
                            next_id = next_id.wrapping_add(1);
                        }
                        ids.insert(next_id);
                        objects.push(Object {
                            id: ObjectId(next_id),
                            class,
                            shape: shape.clone(),
                            mass,
                            friction,
                        });
                        poses.push(p);
                    }
                    if !placed {
                        if restart + 1 < GENERATION_RESTARTS {
                            continue 'restarts;
                        }
                        return Err(invalid(
                        format!("{f}.count"),
                        format!(
                            "could only place {n} of {} objects without overlap (seed {seed}, {GENERATION_RESTARTS} fresh starts); lower `count`, shrink the shapes or enlarge the workspace",
                            g.count
                        ),
                    ));
                    }
                }
            }
            break;
        }
        if objects.is_empty() {
            return Err(invalid(
                "objects",
                "the task has no objects; add [[objects]] or [[generate]] sections",
            ));
        }
        // --- goal
        let index_of = |id: u32| objects.iter().position(|o| o.id.0 == id);
        let mut terms = Vec::new();
        for (k, r) in self.goal.regions.iter().enumerate() {
            let f = format!("goal.regions[{k}]");
            let members: Vec<usize> = match (&r.class, &r.objects) {
                (Some(c), None) => {
                    let cid = lookup_class(c, format!("{f}.class"))?;
                    objects
                        .iter()
                        .enumerate()
                        .filter(|(_, o)| o.class == cid)
                        .map(|(i, _)| i)
                        .collect()
                }
                (None, Some(list)) => {
                    let mut v = Vec::new();
                    for id in list {
                        v.push(index_of(*id).ok_or_else(|| {
                            invalid(format!("{f}.objects"), format!("unknown object id {id}"))
                        })?);
                    }
                    v
                }
                _ => {
                    return Err(invalid(
                        f,
                        "give exactly one of `class = \"name\"` or `objects = [ids]`",
                    ))
                }
            };
            if members.is_empty() {
                return Err(invalid(
                    f,
                    "this goal group constrains no objects (empty goal); check its class or ids",
                ));
            }
            let mut regions = Vec::new();
            for (j, c) in r.circles.iter().enumerate() {
                finite(
                    &format!("{f}.circles[{j}]"),
                    &[c.center[0], c.center[1], c.radius],
                )?;
                if c.radius <= 0.0 {
                    return Err(invalid(
                        format!("{f}.circles[{j}].radius"),
                        "goal radius must be positive",
                    ));
                }
                regions.push(Region::Circle {
                    center: Vec2::new(c.center[0], c.center[1]),
                    radius: c.radius,
                });
            }
            for (j, poly) in r.polygons.iter().enumerate() {
                let v: Vec<Vec2> = poly.iter().map(|p| Vec2::new(p[0], p[1])).collect();
                if v.iter().any(|p| !p.is_finite()) || v.len() < 3 || !is_convex(&v) {
                    return Err(invalid(
                        format!("{f}.polygons[{j}]"),
                        "goal polygons must be convex with ≥ 3 finite vertices",
                    ));
                }
                regions.push(Region::Polygon {
                    points: crate::geometry::convex_hull(&v),
                });
            }
            if regions.is_empty() {
                return Err(invalid(
                    f,
                    "empty goal: give at least one region in `circles` or `polygons`",
                ));
            }
            if r.mode == RegionMode::Assign && regions.len() < members.len() {
                return Err(invalid(
                    format!("{f}.mode"),
                    format!(
                        "`assign` needs one region per object: {} objects but {} regions",
                        members.len(),
                        regions.len()
                    ),
                ));
            }
            terms.push(GoalTerm::Regions(RegionGroup {
                objects: members,
                regions,
                mode: r.mode,
            }));
        }
        // pose goals: `[[goal.poses]]`, `[goal.random_poses]` and `[goal.slots]` make one
        // term; an object may have one goal pose only
        let mut posed: BTreeMap<usize, String> = BTreeMap::new();
        let mut claim = |i: usize, source: String, f: String| -> Result<(), TaskError> {
            match posed.get(&i) {
                Some(first) => Err(invalid(
                    f,
                    format!(
                        "object {} already has a goal pose ({first}); give each object one goal pose (list the others in `objects`)",
                        objects[i].id
                    ),
                )),
                None => {
                    posed.insert(i, source);
                    Ok(())
                }
            }
        };
        let tolerances = |pt: Option<f64>, rt: Option<f64>, f: &str| {
            let pt = pt.unwrap_or(DEFAULT_POSITION_TOLERANCE);
            let rt = rt.unwrap_or(DEFAULT_ROTATION_TOLERANCE);
            if pt > 0.0 && rt > 0.0 && pt.is_finite() && rt.is_finite() {
                Ok((pt, rt))
            } else {
                Err(invalid(
                    f,
                    "tolerances must be positive: position_tolerance in metres, rotation_tolerance in radians",
                ))
            }
        };
        // the objects a slots / random-poses section constrains, as task indices
        let members_of = |list: &Option<Vec<u32>>, f: &str| -> Result<Vec<usize>, TaskError> {
            match list {
                None => Ok((0..objects.len()).collect()),
                Some(ids) => {
                    let mut v: Vec<usize> = Vec::with_capacity(ids.len());
                    for id in ids {
                        let i = index_of(*id).ok_or_else(|| {
                            invalid(
                                format!("{f}.objects"),
                                format!("unknown object id {id}; list ids of [[objects]] or generated objects"),
                            )
                        })?;
                        if v.contains(&i) {
                            return Err(invalid(
                                format!("{f}.objects"),
                                format!("object id {id} is listed twice"),
                            ));
                        }
                        v.push(i);
                    }
                    if v.is_empty() {
                        return Err(invalid(
                            format!("{f}.objects"),
                            "the list is empty; name at least one object or leave `objects` out (all objects)",
                        ));
                    }
                    Ok(v)
                }
            }
        };
        let mut explicit_targets = Vec::new();
        for (k, p) in self.goal.poses.iter().enumerate() {
            let f = format!("goal.poses[{k}]");
            let i = index_of(p.object).ok_or_else(|| {
                invalid(
                    format!("{f}.object"),
                    format!("unknown object id {}", p.object),
                )
            })?;
            finite(&format!("{f}.pose"), &p.pose)?;
            let (pt, rt) = tolerances(p.position_tolerance, p.rotation_tolerance, &f)?;
            claim(i, f.clone(), f)?;
            explicit_targets.push(PoseTarget {
                object: i,
                pose: Pose2::from(p.pose),
                position_tolerance: pt,
                rotation_tolerance: rt,
                symmetry: p.symmetry.unwrap_or(objects[i].shape.symmetry),
            });
        }
        let mut slot_targets = Vec::new();
        if let Some(sl) = &self.goal.slots {
            let f = "goal.slots";
            let members = members_of(&sl.objects, f)?;
            let (pt, rt) = tolerances(sl.position_tolerance, sl.rotation_tolerance, f)?;
            if sl.poses.len() < members.len() {
                return Err(invalid(
                    format!("{f}.poses"),
                    format!(
                        "{} objects but {} slots: give at least one slot per object, or list fewer in `objects`",
                        members.len(),
                        sl.poses.len()
                    ),
                ));
            }
            let mut slots = Vec::with_capacity(sl.poses.len());
            for (j, p) in sl.poses.iter().enumerate() {
                let fj = format!("{f}.poses[{j}]");
                finite(&fj, p)?;
                let q = Pose2::from(*p);
                if !workspace.contains(q.position()) {
                    let (lo, hi) = workspace.inner();
                    return Err(invalid(
                        fj,
                        format!(
                            "slot at ({:.3}, {:.3}) is off the table: goal positions must lie in [{:.3}, {:.3}] × [{:.3}, {:.3}]; move it inwards",
                            q.x, q.y, lo.x, hi.x, lo.y, hi.y
                        ),
                    ));
                }
                slots.push(q);
            }
            let chosen: Vec<usize> = match sl.assign {
                SlotAssign::InOrder => (0..members.len()).collect(),
                SlotAssign::Nearest => {
                    let m = slots.len();
                    let mut cost = Vec::with_capacity(members.len() * m);
                    for &i in &members {
                        let p = poses[i].position();
                        cost.extend(slots.iter().map(|q| p.dist(q.position())));
                    }
                    crate::assignment::min_cost_assignment(&cost, members.len(), m)
                }
            };
            for (&i, &j) in members.iter().zip(&chosen) {
                claim(i, f.to_string(), format!("{f}.objects"))?;
                slot_targets.push((
                    j,
                    PoseTarget {
                        object: i,
                        pose: slots[j],
                        position_tolerance: pt,
                        rotation_tolerance: rt,
                        symmetry: objects[i].shape.symmetry,
                    },
                ));
            }
            // the objects must fit at their slots together
            for (a, (ja, ta)) in slot_targets.iter().enumerate() {
                let sa = &objects[ta.object].shape;
                for (jb, tb) in &slot_targets[..a] {
                    if sa.overlaps(
                        &ta.pose,
                        &objects[tb.object].shape,
                        &tb.pose,
                        OVERLAP_TOLERANCE,
                    ) {
                        return Err(invalid(
                            format!("{f}.poses[{ja}]"),
                            format!(
                                "object {} at this slot would overlap object {} at slot {jb}; space the slots so the objects fit side by side",
                                objects[ta.object].id, objects[tb.object].id
                            ),
                        ));
                    }
                }
                for (k, ob) in obstacle_parts.iter().enumerate() {
                    if sa.overlaps_convex(&ta.pose, ob, OVERLAP_TOLERANCE) {
                        return Err(invalid(
                            format!("{f}.poses[{ja}]"),
                            format!(
                                "object {} at this slot would overlap obstacles[{k}]; move the slot off the obstacle",
                                objects[ta.object].id
                            ),
                        ));
                    }
                }
            }
        }
        let mut random_targets = Vec::new();
        if let Some(rp) = &self.goal.random_poses {
            let f = "goal.random_poses";
            let members = members_of(&rp.objects, f)?;
            let (pt, rt) = tolerances(rp.position_tolerance, rp.rotation_tolerance, f)?;
            for &i in &members {
                claim(i, f.to_string(), format!("{f}.objects"))?;
            }
            let gap = rp.gap.unwrap_or(DEFAULT_GOAL_GAP);
            finite(&format!("{f}.gap"), &[gap])?;
            if gap < 0.0 {
                return Err(invalid(
                    format!("{f}.gap"),
                    format!("the gap must be ≥ 0 m, got {gap}; goal poses must not overlap"),
                ));
            }
            let (ilo, ihi) = workspace.inner();
            let (lo, hi) = match rp.region {
                Some(r) => {
                    finite(
                        &format!("{f}.region"),
                        &[r[0][0], r[0][1], r[1][0], r[1][1]],
                    )?;
                    if r[1][0] <= r[0][0] || r[1][1] <= r[0][1] {
                        return Err(invalid(
                            format!("{f}.region"),
                            "write the region as [[xmin, ymin], [xmax, ymax]] with min < max",
                        ));
                    }
                    (
                        Vec2::new(r[0][0].max(ilo.x), r[0][1].max(ilo.y)),
                        Vec2::new(r[1][0].min(ihi.x), r[1][1].min(ihi.y)),
                    )
                }
                None => (ilo, ihi),
            };
            // goal poses already fixed (explicit and slots) are kept clear of too
            let fixed: Vec<(&Shape, Pose2)> = explicit_targets
                .iter()
                .chain(slot_targets.iter().map(|(_, t)| t))
                .map(|t| (&objects[t.object].shape, t.pose))
                .collect();
            let mut placed: Vec<(&Shape, Pose2)> = Vec::new();
            'goal_restarts: for restart in 0..GENERATION_RESTARTS {
                let mut rng = stream_with(
                    seed,
                    Stream::TaskGeneration,
                    GOAL_SUBSTREAM + restart as u64,
                );
                placed.clear();
                for (n, &i) in members.iter().enumerate() {
                    let shape = &objects[i].shape;
                    let m = shape.bounding_radius();
                    let (a, b) = (Vec2::new(lo.x + m, lo.y + m), Vec2::new(hi.x - m, hi.y - m));
                    if b.x <= a.x || b.y <= a.y {
                        return Err(invalid(
                            format!("{f}.region"),
                            format!(
                                "the region is smaller than object {}; enlarge it (it is clipped to the inner workspace)",
                                objects[i].id
                            ),
                        ));
                    }
                    let others = placed.iter().chain(&fixed).map(|(s2, q)| (*s2, q));
                    let found = sample_clear_pose(
                        &mut rng,
                        shape,
                        (a, b),
                        true,
                        gap,
                        others,
                        &obstacle_parts,
                    );
                    match found {
                        Some(p) => placed.push((shape, p)),
                        None if restart + 1 < GENERATION_RESTARTS => continue 'goal_restarts,
                        None => {
                            return Err(invalid(
                                f,
                                format!(
                                    "could only place {n} of {} goal poses without overlap (seed {seed}, {GENERATION_RESTARTS} fresh starts); enlarge `region`, lower `gap` or constrain fewer objects",
                                    members.len()
                                ),
                            ))
                        }
                    }
                }
                break;
            }
            for (&i, (_, p)) in members.iter().zip(&placed) {
                random_targets.push(PoseTarget {
                    object: i,
                    pose: *p,
                    position_tolerance: pt,
                    rotation_tolerance: rt,
                    symmetry: objects[i].shape.symmetry,
                });
            }
        }
        // file order of `instance_spec`: explicit poses (the random ones become explicit), then slots
        let targets: Vec<PoseTarget> = explicit_targets
            .into_iter()
            .chain(random_targets)
            .chain(slot_targets.into_iter().map(|(_, t)| t))
            .collect();
        if !targets.is_empty() {
            terms.push(GoalTerm::Poses { targets });
        }
        if let Some(c) = &self.goal.clusters {
            finite("goal.clusters.epsilon", &[c.epsilon])?;
            if c.epsilon <= 0.0 {
                return Err(invalid("goal.clusters.epsilon", "ε_d must be positive (m)"));
            }
            let scale = objects.iter().map(|o| o.shape.size()).sum::<f64>() / objects.len() as f64;
            let rho = c.rho.unwrap_or(c.epsilon + 2.0 * scale);
            let lambda = c.lambda.unwrap_or(1.0);
            if !(rho > 0.0 && lambda >= 0.0 && rho.is_finite() && lambda.is_finite()) {
                return Err(invalid("goal.clusters", "rho must be > 0 and lambda ≥ 0"));
            }
            if classes.len() < 2 {
                return Err(invalid(
                    "goal.clusters",
                    "clustering needs at least two classes",
                ));
            }
            terms.push(GoalTerm::Clusters(ClusterGoal {
                epsilon: c.epsilon,
                rho,
                lambda,
                scale,
            }));
        }
        if terms.is_empty() {
            return Err(invalid(
                "goal",
                "empty goal: add [[goal.regions]], [[goal.poses]], [goal.slots], [goal.random_poses] or [goal.clusters]",
            ));
        }
        if let Some(b) = self.budget_s {
            if !(b.is_finite() && b > 0.0) {
                return Err(invalid(
                    "budget_s",
                    "the budget must be a positive number of seconds",
                ));
            }
        }
        let reachable = match self.reachable {
            None => None,
            Some(r) => {
                finite("reachable", &[r[0][0], r[0][1], r[1][0], r[1][1]])?;
                let (lo, hi) = (Vec2::new(r[0][0], r[0][1]), Vec2::new(r[1][0], r[1][1]));
                if hi.x <= lo.x || hi.y <= lo.y {
                    return Err(invalid(
                        "reachable",
                        "write the rectangle as [[xmin, ymin], [xmax, ymax]] with min < max",
                    ));
                }
                let (wl, wh) = (workspace.min, workspace.max);
                if lo.x < wl.x || lo.y < wl.y || hi.x > wh.x || hi.y > wh.y {
                    return Err(invalid(
                        "reachable",
                        format!(
                            "the rectangle must lie on the table [{:.3}, {:.3}] × [{:.3}, {:.3}] (the workspace, band included); shrink it",
                            wl.x, wh.x, wl.y, wh.y
                        ),
                    ));
                }
                Some((lo, hi))
            }
        };
        let pusher = self.pusher.unwrap_or_default();
        if !pusher.is_valid() {
            return Err(invalid(
                "pusher",
                "pusher dimensions must be positive numbers of metres",
            ));
        }
        Ok(Task {
            pusher,
            transit: self.transit,
            reachable,
            name: self.name.clone(),
            description: self.description.clone(),
            workspace,
            classes,
            objects,
            obstacles,
            goal: Goal { terms },
            initial: State::new(poses),
            budget_s: self.budget_s,
            seed,
            spec: self.clone(),
        })
    }
}

/// Rejection sampling of a pose for `shape` uniform in the rectangle `(lo, hi)` (with a
/// uniform orientation when `rotate`, else θ = 0) whose footprint keeps more than `gap` from
/// every shape in `others` and every obstacle part; `None` after 20 000 draws. Used for
/// generated objects and random goal poses alike.
fn sample_clear_pose<'a>(
    rng: &mut crate::rng::Rng,
    shape: &Shape,
    (lo, hi): (Vec2, Vec2),
    rotate: bool,
    gap: f64,
    others: impl Iterator<Item = (&'a Shape, &'a Pose2)> + Clone,
    obstacle_parts: &[Convex],
) -> Option<Pose2> {
    for _attempt in 0..20_000 {
        let p = Pose2::new(
            rng.random_range(lo.x..=hi.x),
            rng.random_range(lo.y..=hi.y),
            if rotate {
                rng.random_range(-std::f64::consts::PI..std::f64::consts::PI)
            } else {
                0.0
            },
        );
        let clash = others.clone().any(|(s2, q)| {
            p.position().dist(q.position()) < shape.bounding_radius() + s2.bounding_radius() + gap
                && min_gap(shape, &p, s2, q) <= gap
        }) || obstacle_parts
            .iter()
            .any(|ob| shape.world_parts(&p).iter().any(|x| x.distance(ob) <= gap));
        if !clash {
            return Some(p);
        }
    }
    None
}

fn min_gap(a: &Shape, pa: &Pose2, b: &Shape, pb: &Pose2) -> f64 {
    let pa_parts = a.world_parts(pa);
    let pb_parts = b.world_parts(pb);
    let mut d = f64::INFINITY;
    for x in &pa_parts {
        for y in &pb_parts {
            d = d.min(x.distance(y));
        }
    }
    d
}

/// Prefix of the `name=value` overrides that change the task rather than the planner or the
/// run (`--param task.pusher=three-finger`).
pub const TASK_OPTION_PREFIX: &str = "task.";

impl Task {
    /// Applies the task options among `overrides` (`task.NAME=VALUE`) and returns the other
    /// overrides. The one option is `task.pusher`: `disk` (the 1 cm default), `three-finger`
    /// ([`Pusher::THREE_FINGER`], the sweeping pusher of \[20\] in paper 002), or a TOML
    /// inline table as in a task file, e.g. `{ type = "fence", width = 0.06, thickness = 0.01 }`.
    ///
    /// ```
    /// use corral_core::{scene::Pusher, task::Task};
    /// let mut task = Task::load("test/sort-4", Some(0)).unwrap();
    /// let rest = task
    ///     .apply_options(&["task.pusher=three-finger".into(), "s_max=50".into()])
    ///     .unwrap();
    /// assert_eq!(task.pusher, Pusher::THREE_FINGER);
    /// assert_eq!(rest, vec!["s_max=50".to_string()]);
    /// ```
    pub fn apply_options(
        &mut self,
        overrides: &[String],
    ) -> Result<Vec<String>, crate::planner::ParamError> {
        use crate::planner::ParamError;
        let mut rest = Vec::new();
        for o in overrides {
            let Some((k, v)) = o.split_once('=') else {
                rest.push(o.clone());
                continue;
            };
            let (k, v) = (k.trim(), v.trim());
            let Some(name) = k.strip_prefix(TASK_OPTION_PREFIX) else {
                rest.push(o.clone());
                continue;
            };
            let bad = |reason: String| ParamError::BadValue {
                name: k.to_string(),
                value: v.to_string(),
                reason,
            };
            match name {
                "pusher" => {
                    let p = match v {
                        "disk" => Pusher::default(),
                        "three-finger" => Pusher::THREE_FINGER,
                        table => {
                            #[derive(Deserialize)]
                            struct One {
                                pusher: Pusher,
                            }
                            toml::from_str::<One>(&format!("pusher = {table}"))
                                .map_err(|e| {
                                    bad(format!(
                                        "use `disk`, `three-finger` or a TOML table such as \
                                         {{ type = \"fence\", width = 0.06, thickness = 0.01 }}: {}",
                                        e.message()
                                    ))
                                })?
                                .pusher
                        }
                    };
                    if !p.is_valid() {
                        return Err(bad(
                            "pusher dimensions must be positive numbers of metres (three-finger: \
                             spacing more than two radii)"
                                .into(),
                        ));
                    }
                    self.pusher = p;
                }
                _ => {
                    return Err(ParamError::Unknown {
                        planner: "task".into(),
                        name: k.to_string(),
                        known: vec!["task.pusher".into()],
                    })
                }
            }
        }
        Ok(rest)
    }

    /// Loads a task from a file path or a catalog name (see [`crate::catalog`]).
    pub fn load(name_or_path: &str, seed: Option<u64>) -> Result<Task, TaskError> {
        let path = Path::new(name_or_path);
        let spec = if path.is_file() {
            TaskSpec::load(path)?
        } else {
            let text = crate::catalog::lookup(name_or_path)?;
            TaskSpec::from_toml(text, &format!("catalog:{name_or_path}"))?
        };
        let origin = if path.is_file() {
            path.display().to_string()
        } else {
            format!("catalog:{name_or_path}")
        };
        spec.validate(seed).map_err(|e| e.in_file(&origin))
    }

    /// The task as JSON: name, workspace (outer and inner rectangle, band), objects (id,
    /// class, shape as in a task file, initial pose, mass, friction), goal terms (object ids,
    /// regions, goal poses with tolerances, cluster separation) and pusher, in SI units. The
    /// planning service's `task` method answers this (docs/protocol.md), and the Python
    /// package's `Task.describe()` returns it.
    pub fn describe_json(&self) -> serde_json::Value {
        use serde_json::json;
        let t = self;
        let arr = |p: Pose2| json!([p.x, p.y, p.theta]);
        let objects: Vec<serde_json::Value> = t
            .objects
            .iter()
            .zip(&t.initial.poses)
            .zip(t.instance_spec().objects)
            .map(|((o, p), spec)| json!({"id": o.id.0, "class": t.classes[o.class.0 as usize].name, "shape": spec.shape, "pose": arr(*p), "mass": o.mass, "friction": o.friction}))
            .collect();
        let ids = |v: &[usize]| v.iter().map(|&i| t.objects[i].id.0).collect::<Vec<_>>();
        let terms: Vec<serde_json::Value> = t
            .goal
            .terms
            .iter()
            .map(|term| match term {
                GoalTerm::Regions(g) => json!({"kind": "regions", "objects": ids(&g.objects), "mode": g.mode, "regions": g.regions}),
                GoalTerm::Poses { targets } => json!({"kind": "poses", "targets": targets.iter().map(|p| json!({
                    "object": t.objects[p.object].id.0, "pose": arr(p.pose), "position_tolerance": p.position_tolerance,
                    "rotation_tolerance": p.rotation_tolerance, "symmetry": p.symmetry})).collect::<Vec<_>>()}),
                GoalTerm::Clusters(c) => json!({"kind": "clusters", "epsilon": c.epsilon}),
            })
            .collect();
        let (lo, hi) = t.workspace.inner();
        json!({
            "name": t.name,
            "workspace": {"min": [t.workspace.min.x, t.workspace.min.y], "max": [t.workspace.max.x, t.workspace.max.y],
                          "out_of_bounds": t.workspace.band, "inner_min": [lo.x, lo.y], "inner_max": [hi.x, hi.y]},
            "objects": objects,
            "goal": {"terms": terms},
            "pusher": t.pusher,
            "units": "SI (m, rad, kg)",
        })
    }

    /// Number of objects.
    pub fn len(&self) -> usize {
        self.objects.len()
    }
    /// Whether the task has no objects (never true for a validated task).
    pub fn is_empty(&self) -> bool {
        self.objects.is_empty()
    }
    /// Index of an object id.
    pub fn index_of(&self, id: ObjectId) -> Option<usize> {
        self.objects.iter().position(|o| o.id == id)
    }
    /// Mean object size (m), the length scale of size-relative parameters.
    pub fn object_scale(&self) -> f64 {
        self.objects.iter().map(|o| o.shape.size()).sum::<f64>() / self.objects.len().max(1) as f64
    }
    /// Packing factor: summed object area over the inner workspace area.
    pub fn packing_factor(&self) -> f64 {
        self.objects.iter().map(|o| o.shape.area()).sum::<f64>() / self.workspace.inner_area()
    }
    /// Whether the pusher's centre may be at `p`: on the table (the workspace's outer
    /// rectangle) and, where the task sets `reachable`, inside that rectangle.
    pub fn pusher_may_be_at(&self, p: Vec2) -> bool {
        self.workspace.contains_outer(p)
            && self
                .reachable
                .is_none_or(|(lo, hi)| p.x >= lo.x && p.x <= hi.x && p.y >= lo.y && p.y <= hi.y)
    }

    /// Whether every object position in `s` is inside the workspace (paper 002 Eq. 3e).
    pub fn valid(&self, s: &State) -> bool {
        s.poses
            .iter()
            .all(|p| self.workspace.contains(p.position()))
    }

    /// This task with its initial arrangement made explicit (no generators): the file
    /// `corral tasks generate` writes. Random goal poses become `[[goal.poses]]`.
    pub fn instance_spec(&self) -> TaskSpec {
        let mut spec = self.spec.clone();
        spec.generate.clear();
        spec.seed = None;
        if spec.goal.random_poses.take().is_some() {
            // the random targets follow the explicit ones in the pose term (see `validate`)
            let explicit = spec.goal.poses.len();
            let slots = self.spec.goal.slots.as_ref().map_or(0, |sl| {
                sl.objects.as_ref().map_or(self.objects.len(), |v| v.len())
            });
            if let Some(GoalTerm::Poses { targets }) = self
                .goal
                .terms
                .iter()
                .find(|t| matches!(t, GoalTerm::Poses { .. }))
            {
                let end = targets.len().saturating_sub(slots);
                for t in targets.get(explicit..end).unwrap_or_default() {
                    spec.goal.poses.push(PoseGoalSpec {
                        object: self.objects[t.object].id.0,
                        pose: [round6(t.pose.x), round6(t.pose.y), round6(t.pose.theta)],
                        position_tolerance: Some(t.position_tolerance),
                        rotation_tolerance: Some(t.rotation_tolerance),
                        symmetry: None,
                    });
                }
            }
        }
        spec.objects = self
            .objects
            .iter()
            .zip(&self.initial.poses)
            .map(|(o, p)| ObjectSpec {
                id: o.id.0,
                class: self.classes[o.class.0 as usize].name.clone(),
                shape: shape_to_spec(&o.shape),
                pose: [round6(p.x), round6(p.y), round6(p.theta)],
                mass: Some(o.mass),
                friction: Some(o.friction),
            })
            .collect();
        spec
    }
}

fn round6(v: f64) -> f64 {
    (v * 1e6).round() / 1e6
}

fn shape_to_spec(s: &Shape) -> ShapeSpec {
    if s.parts.len() == 1 && s.parts[0].offset == Pose2::default() {
        match &s.parts[0].primitive {
            Primitive::Box { size } => return ShapeSpec::Box { size: *size },
            Primitive::Circle { radius } => return ShapeSpec::Circle { radius: *radius },
            Primitive::Polygon { points } => {
                return ShapeSpec::Polygon {
                    points: points.clone(),
                    symmetry: Some(s.symmetry),
                }
            }
        }
    }
    ShapeSpec::Compound {
        parts: s
            .parts
            .iter()
            .map(|p| PartSpec {
                primitive: p.primitive.clone(),
                offset: p.offset.to_array(),
            })
            .collect(),
        symmetry: Some(s.symmetry),
    }
}

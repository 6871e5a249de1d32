use corral_core::math::{wrap_angle, Pose2};
use corral_core::scene::{Primitive, State};
use corral_core::task::Task;
use rapier2d::math::{Pose, Rotation, Vector};
use rapier2d::prelude::*;
use serde::{Deserialize, Serialize};

/// Gravity used for table friction (m/s²).
pub const TABLE_GRAVITY: f64 = 9.81;

/// Parameters of the physics model. Lengths in metres, times in seconds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PhysicsParams {
    /// Integration step (s).
    pub dt: f64,
    /// Speed of the activated object along its waypoints (m/s).
    pub drive_speed: f64,
    /// Angular speed of the activated object (rad/s).
    pub drive_angular_speed: f64,
    /// Coulomb friction coefficient between objects and the table (deceleration μ·g).
    pub table_friction: f64,
    /// Steps allowed after the activated object stops, for the others to come to rest.
    pub max_settle_steps: u32,
    /// Speed below which an object counts as at rest (m/s).
    pub rest_speed: f64,
    /// Velocity-solver iterations per step.
    pub solver_iterations: usize,
    /// Validity margin (m): an object that starts a rollout at least this far inside the
    /// workspace must stay that far inside; others must stay inside the workspace (Eq. 3e).
    /// 0 gives Eq. 3e exactly.
    pub validity_margin: f64,
}

impl Default for PhysicsParams {
    fn default() -> Self {
        Self {
            dt: 1.0 / 30.0,
            drive_speed: 0.25,
            drive_angular_speed: 1.5,
            table_friction: 0.35,
            max_settle_steps: 45,
            rest_speed: 2e-3,
            solver_iterations: 4,
            validity_margin: 0.0,
        }
    }
}

/// Why a rollout ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RolloutEnd {
    /// Motion finished and the scene came to rest with every object in the workspace.
    Completed,
    /// An object left the workspace (paper 002 Eq. 3e); the rollout stopped there.
    OutOfBounds,
}

/// Result of simulating one object motion.
#[derive(Debug, Clone, PartialEq)]
pub struct Rollout {
    /// Arrangement at the end.
    pub state: State,
    /// How it ended.
    pub end: RolloutEnd,
    /// Physics steps taken.
    pub steps: u32,
    /// Index of the first object found outside the workspace, if any.
    pub out_of_bounds: Option<usize>,
}

impl Rollout {
    /// Whether the outcome is valid (every object inside the workspace).
    pub fn valid(&self) -> bool {
        self.end == RolloutEnd::Completed
    }
}

/// Intermediate arrangements of a rollout, for animation.
#[derive(Debug, Clone, Default)]
pub struct Recording {
    /// Record every `every`-th step (0 = nothing).
    pub every: u32,
    /// Recorded arrangements.
    pub frames: Vec<State>,
}

/// The object-centric transition function Π (paper 002, Eq. 2).
pub trait ObjectCentricModel: Send + Sync {
    /// Simulates object `object` following `waypoints` from arrangement `start`.
    fn simulate(
        &self,
        start: &State,
        object: usize,
        waypoints: &[Pose2],
        record: Option<&mut Recording>,
    ) -> Rollout;
}

pub(crate) struct BodyTemplate {
    pub(crate) parts: Vec<(Pose, SharedShape)>,
    pub(crate) density: f32,
    pub(crate) friction: f32,
    /// Angular deceleration per unit of linear deceleration (1/m).
    pub(crate) spin_factor: f64,
}

/// Rapier shapes and material of every object of a task.
pub(crate) fn object_templates(task: &Task) -> Vec<BodyTemplate> {
    task.objects
        .iter()
        .map(|o| {
            let parts: Vec<(Pose, SharedShape)> = o
                .shape
                .parts
                .iter()
                .filter_map(|part| {
                    shared_shape(&part.primitive).map(|s| (to_pose(&part.offset), s))
                })
                .collect();
            let area = o.shape.area().max(1e-9);
            BodyTemplate {
                parts,
                density: (o.mass / area) as f32,
                friction: o.friction as f32,
                // uniform pressure on a square of side a: α/a_lin ≈ 2.3/a
                spin_factor: 2.3 / o.shape.size().max(1e-3),
            }
        })
        .collect()
}

/// Static obstacle shapes of a task.
pub(crate) fn obstacle_shapes(task: &Task) -> Vec<SharedShape> {
    task.obstacles
        .iter()
        .filter_map(|ob| {
            let pts: Vec<Vector> = ob
                .polygon
                .iter()
                .map(|p| Vector::new(p.x as f32, p.y as f32))
                .collect();
            SharedShape::convex_hull(&pts)
        })
        .collect()
}

/// A world with zero gravity (top view) and the given step.
pub(crate) fn empty_world(dt: f64, length_unit: f32, solver_iterations: usize) -> PhysicsWorld {
    let mut world = PhysicsWorld::new();
    world.gravity = Vector::ZERO;
    world.integration_parameters.dt = dt as f32;
    world.integration_parameters.length_unit = length_unit;
    world.integration_parameters.num_solver_iterations = solver_iterations.max(1);
    world
}

/// Inserts an object body with its colliders; `density_scale` and `friction` let the
/// execution world randomise the material.
pub(crate) fn insert_object(
    world: &mut PhysicsWorld,
    t: &BodyTemplate,
    pose: &Pose2,
    kinematic: bool,
    density_scale: f32,
    friction: f32,
) -> RigidBodyHandle {
    let builder = if kinematic {
        RigidBodyBuilder::kinematic_position_based()
    } else {
        RigidBodyBuilder::dynamic()
            .sleeping(true)
            .linear_damping(0.0)
            .angular_damping(0.0)
    };
    let h = world.insert_body(builder.pose(to_pose(pose)));
    for (off, s) in &t.parts {
        let c = ColliderBuilder::new(s.clone())
            .position(*off)
            .density(t.density * density_scale)
            .friction(friction)
            .restitution(0.0);
        world.insert_collider(c, Some(h));
    }
    h
}

/// Coulomb table friction on one body: the linear speed drops by `dv`, the angular speed by
/// `dv · spin_factor`, never below zero.
pub(crate) fn apply_table_friction(b: &mut RigidBody, dv: f64, spin_factor: f64) {
    if b.is_sleeping() {
        return;
    }
    let v = b.linvel();
    let speed = (v.x as f64).hypot(v.y as f64);
    let nv = if speed <= dv {
        Vector::ZERO
    } else {
        v * ((speed - dv) / speed) as f32
    };
    let w = b.angvel() as f64;
    let dw = dv * spin_factor;
    let nw = if w.abs() <= dw {
        0.0
    } else {
        w - dw * w.signum()
    };
    b.set_linvel(nv, false);
    b.set_angvel(nw as f32, false);
}

/// Reads body poses (falls back to `fallback` for missing bodies).
pub(crate) fn read_poses(
    world: &PhysicsWorld,
    handles: &[RigidBodyHandle],
    fallback: &State,
) -> State {
    let mut poses = Vec::with_capacity(handles.len());
    for (k, h) in handles.iter().enumerate() {
        poses.push(world.bodies.get(*h).map_or(fallback.poses[k], body_pose));
    }
    State::new(poses)
}

/// Π on rapier2d.
pub struct RapierObjectModel {
    params: PhysicsParams,
    templates: Vec<BodyTemplate>,
    /// Bounding radius of each object (m), for the contact-free fast path.
    radii: Vec<f64>,
    obstacles: Vec<SharedShape>,
    inner_min: [f64; 2],
    inner_max: [f64; 2],
    length_unit: f32,
}

pub(crate) fn shared_shape(p: &Primitive) -> Option<SharedShape> {
    match p {
        Primitive::Box { size } => Some(SharedShape::cuboid(
            size[0] as f32 / 2.0,
            size[1] as f32 / 2.0,
        )),
        Primitive::Circle { radius } => Some(SharedShape::ball(*radius as f32)),
        Primitive::Polygon { points } => {
            let pts: Vec<Vector> = points
                .iter()
                .map(|p| Vector::new(p[0] as f32, p[1] as f32))
                .collect();
            SharedShape::convex_hull(&pts)
        }
    }
}

pub(crate) fn to_pose(p: &Pose2) -> Pose {
    Pose::new(Vector::new(p.x as f32, p.y as f32), p.theta as f32)
}

/// The pose a world built at `p` reads back for a body that never moves: rapier keeps
/// poses in `f32`, so a world's state gives `p` rounded as its bodies hold it. A planner
/// that reuses a rollout for a state that differs only in untouched objects puts those
/// objects where a rollout of its own would have left them.
///
/// ```
/// use corral_core::math::Pose2;
/// let p = Pose2::new(0.1, 0.2, 0.3);
/// let q = corral_sim::resting_pose(&p);
/// assert!(q.position().dist(p.position()) < 1e-7);
/// ```
pub fn resting_pose(p: &Pose2) -> Pose2 {
    body_pose(&RigidBodyBuilder::dynamic().pose(to_pose(p)).build())
}

/// A body's pose as the planners see it.
fn body_pose(b: &RigidBody) -> Pose2 {
    let t = b.translation();
    let r: &Rotation = b.rotation();
    Pose2::new(t.x as f64, t.y as f64, wrap_angle(r.angle() as f64))
}

impl RapierObjectModel {
    /// Builds the model for a task.
    pub fn new(task: &Task, params: PhysicsParams) -> Self {
        let (lo, hi) = task.workspace.inner();
        Self {
            params,
            templates: object_templates(task),
            radii: task
                .objects
                .iter()
                .map(|o| o.shape.bounding_radius())
                .collect(),
            obstacles: obstacle_shapes(task),
            inner_min: [lo.x, lo.y],
            inner_max: [hi.x, hi.y],
            length_unit: task.object_scale().max(1e-3) as f32,
        }
    }

    /// The model's parameters.
    pub fn params(&self) -> &PhysicsParams {
        &self.params
    }

    /// Signed distance of a position to the inner workspace boundary (positive inside).
    fn margin(&self, x: f64, y: f64) -> f64 {
        (x - self.inner_min[0])
            .min(self.inner_max[0] - x)
            .min(y - self.inner_min[1])
            .min(self.inner_max[1] - y)
    }

    fn build(&self, start: &State, active: usize) -> (PhysicsWorld, Vec<RigidBodyHandle>) {
        let mut world = empty_world(
            self.params.dt,
            self.length_unit,
            self.params.solver_iterations,
        );
        let handles = self
            .templates
            .iter()
            .zip(&start.poses)
            .enumerate()
            .map(|(i, (t, p))| insert_object(&mut world, t, p, i == active, 1.0, t.friction))
            .collect();
        for s in &self.obstacles {
            world.insert_collider(ColliderBuilder::new(s.clone()).friction(0.5), None);
        }
        (world, handles)
    }

    /// Applies table friction: Coulomb deceleration μ·g toward rest.
    fn table_friction(&self, world: &mut PhysicsWorld, handles: &[RigidBodyHandle], active: usize) {
        let dv = self.params.table_friction * TABLE_GRAVITY * self.params.dt;
        for (i, h) in handles.iter().enumerate() {
            if i == active {
                continue;
            }
            if let Some(b) = world.bodies.get_mut(*h) {
                apply_table_friction(b, dv, self.templates[i].spin_factor);
            }
        }
    }

    /// Steps the drive along `waypoints` takes (the same count as the stepped rollout).
    fn drive_steps(&self, start: &Pose2, waypoints: &[Pose2]) -> u32 {
        let p = &self.params;
        let mut current = *start;
        let mut steps = 0;
        for wp in waypoints {
            let dpos = wp.position() - current.position();
            let dth = wrap_angle(wp.theta - current.theta);
            let t = (dpos.norm() / p.drive_speed).max(dth.abs() / p.drive_angular_speed);
            steps += ((t / p.dt).ceil() as u32).max(1);
            current = Pose2::from_parts(wp.position(), current.theta + dth);
        }
        steps
    }

    /// The rollout of a motion that touches nothing, or `None` if it might touch something.
    fn contact_free(&self, start: &State, object: usize, waypoints: &[Pose2]) -> Option<Rollout> {
        const SKIN: f64 = 0.002;
        let ri = self.radii[object];
        let mut a = start.poses[object].position();
        for wp in waypoints {
            let b = wp.position();
            for (j, q) in start.poses.iter().enumerate() {
                if j != object
                    && corral_core::geometry::point_segment_distance(q.position(), a, b)
                        <= ri + self.radii[j] + SKIN
                {
                    return None;
                }
            }
            a = b;
        }
        let steps = self.drive_steps(&start.poses[object], waypoints);
        let mut state = start.clone();
        // (the caller has checked every waypoint against the validity margin: the rectangle is
        // convex, so the straight segments between them are valid too)
        let mut theta = start.poses[object].theta;
        for wp in waypoints {
            theta += wrap_angle(wp.theta - theta);
        }
        if let Some(last) = waypoints.last() {
            state.poses[object] = Pose2::from_parts(last.position(), wrap_angle(theta));
        }
        Some(Rollout {
            state,
            end: RolloutEnd::Completed,
            steps,
            out_of_bounds: None,
        })
    }

    fn read_state(world: &PhysicsWorld, handles: &[RigidBodyHandle], start: &State) -> State {
        read_poses(world, handles, start)
    }

    /// Required inner margin per object: `validity_margin` for objects that start at least
    /// that far inside, the workspace itself (Eq. 3e) for the others, and — for objects
    /// observed outside already — no further out than they start.
    pub(crate) fn required_margins(&self, start: &State) -> Vec<f64> {
        let vm = self.params.validity_margin;
        start
            .poses
            .iter()
            .map(|q| {
                let m = self.margin(q.x, q.y);
                if vm > 0.0 && m >= vm {
                    vm
                } else if m >= 0.0 {
                    0.0
                } else {
                    m - 0.002
                }
            })
            .collect()
    }

    /// Signed distance of a position to the inner workspace boundary (positive inside).
    pub(crate) fn margin_of(&self, x: f64, y: f64) -> f64 {
        self.margin(x, y)
    }

    /// A world with every object dynamic (for the robot-in-the-loop model).
    pub(crate) fn build_all_dynamic(&self, start: &State) -> (PhysicsWorld, Vec<RigidBodyHandle>) {
        self.build(start, usize::MAX)
    }

    /// Bounding radius of object `i` (m).
    pub(crate) fn radius(&self, i: usize) -> f64 {
        self.radii[i]
    }

    /// Angular table-friction factor of object `i`.
    pub(crate) fn spin_factor(&self, i: usize) -> f64 {
        self.templates[i].spin_factor
    }

    /// Whether the task has no static obstacles.
    pub(crate) fn has_no_obstacles(&self) -> bool {
        self.obstacles.is_empty()
    }
}

/// The rapier shape of a pusher (a fence's long side along its local y axis).
pub(crate) fn shared_shape_of_pusher(pusher: &corral_core::scene::Pusher) -> SharedShape {
    match *pusher {
        corral_core::scene::Pusher::Disk { radius } => SharedShape::ball(radius as f32),
        corral_core::scene::Pusher::Fence { width, thickness } => {
            SharedShape::cuboid(thickness as f32 / 2.0, width as f32 / 2.0)
        }
        corral_core::scene::Pusher::ThreeFinger { radius, spacing } => SharedShape::compound(
            [-1.0f32, 0.0, 1.0]
                .iter()
                .map(|k| {
                    (
                        Pose::from_translation(Vector::new(0.0, k * spacing as f32)),
                        SharedShape::ball(radius as f32),
                    )
                })
                .collect(),
        ),
    }
}

impl ObjectCentricModel for RapierObjectModel {
    fn simulate(
        &self,
        start: &State,
        object: usize,
        waypoints: &[Pose2],
        mut record: Option<&mut Recording>,
    ) -> Rollout {
        let p = &self.params;
        // Required inner margin per object: `validity_margin` for objects that start at least
        // that far inside, the workspace itself (Eq. 3e) for the others, and — for objects
        // observed outside already — no further out than they start (so a plan never makes a
        // violation worse, and the rest of the scene can still be planned).
        let required = self.required_margins(start);
        // A trajectory with a non-finite waypoint cannot be followed: invalid, nothing moves.
        if waypoints.iter().any(|w| !w.is_finite()) {
            return Rollout {
                state: start.clone(),
                end: RolloutEnd::OutOfBounds,
                steps: 0,
                out_of_bounds: Some(object),
            };
        }
        // The kinematic object reaches every waypoint exactly, so a waypoint outside its
        // allowed area makes the rollout invalid whatever happens on the way: decide it now
        // (also bounds the work for absurd waypoints).
        if waypoints
            .iter()
            .any(|w| self.margin(w.x, w.y) < required[object])
        {
            return Rollout {
                state: start.clone(),
                end: RolloutEnd::OutOfBounds,
                steps: 0,
                out_of_bounds: Some(object),
            };
        }
        // Contact-free fast path: when the activated object's swept disk stays clear of every
        // other object, nothing else can move (they are at rest and untouched), so the outcome
        // is the kinematic motion alone — exact, without stepping a world.
        if record.is_none() && self.obstacles.is_empty() {
            if let Some(r) = self.contact_free(start, object, waypoints) {
                return r;
            }
        }
        let (mut world, handles) = self.build(start, object);
        let mut steps: u32 = 0;
        let mut current = start.poses[object];
        let check = |world: &PhysicsWorld, handles: &[RigidBodyHandle]| -> Option<usize> {
            handles.iter().enumerate().find_map(|(k, h)| {
                let b = world.bodies.get(*h)?;
                let t = b.translation();
                (self.margin(t.x as f64, t.y as f64) < required[k]).then_some(k)
            })
        };
        let out_of_bounds = |world: &PhysicsWorld, steps: u32, k: usize| Rollout {
            state: Self::read_state(world, &handles, start),
            end: RolloutEnd::OutOfBounds,
            steps,
            out_of_bounds: Some(k),
        };
        let rec = |world: &PhysicsWorld, steps: u32, record: &mut Option<&mut Recording>| {
            if let Some(r) = record.as_deref_mut() {
                if r.every > 0 && steps.is_multiple_of(r.every) {
                    r.frames.push(Self::read_state(world, &handles, start));
                }
            }
        };
        // one physics step: integrate, table friction, record, validity
        let advance = |world: &mut PhysicsWorld,
                       steps: &mut u32,
                       record: &mut Option<&mut Recording>|
         -> Option<Rollout> {
            world.step();
            self.table_friction(world, &handles, object);
            *steps += 1;
            rec(world, *steps, record);
            check(world, &handles).map(|k| out_of_bounds(world, *steps, k))
        };
        rec(&world, 0, &mut record);
        // Drive the activated object waypoint by waypoint at constant speed.
        for wp in waypoints {
            let dpos = wp.position() - current.position();
            let dth = wrap_angle(wp.theta - current.theta);
            let t = (dpos.norm() / p.drive_speed).max(dth.abs() / p.drive_angular_speed);
            let n = ((t / p.dt).ceil() as u32).max(1);
            for k in 1..=n {
                let s = k as f64 / n as f64;
                let q = Pose2::from_parts(current.position() + dpos * s, current.theta + dth * s);
                if let Some(b) = world.bodies.get_mut(handles[object]) {
                    b.set_next_kinematic_position(to_pose(&q));
                }
                if let Some(r) = advance(&mut world, &mut steps, &mut record) {
                    return r;
                }
            }
            current = Pose2::from_parts(wp.position(), current.theta + dth);
        }
        // Let the pushed objects come to rest (quasi-static outcome).
        let rest2 = (p.rest_speed * p.rest_speed) as f32;
        for _ in 0..p.max_settle_steps {
            let moving = handles.iter().enumerate().any(|(k, h)| {
                k != object
                    && world
                        .bodies
                        .get(*h)
                        .is_some_and(|b| !b.is_sleeping() && b.linvel().length_squared() > rest2)
            });
            if !moving {
                break;
            }
            if let Some(r) = advance(&mut world, &mut steps, &mut record) {
                return r;
            }
        }
        if let Some(r) = record {
            if r.every > 0 {
                r.frames.push(Self::read_state(&world, &handles, start));
            }
        }
        let mut state = Self::read_state(&world, &handles, start);
        // The actuated object ends exactly where it was driven.
        state.poses[object] = Pose2::from_parts(current.position(), wrap_angle(current.theta));
        Rollout {
            state,
            end: RolloutEnd::Completed,
            steps,
            out_of_bounds: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use corral_core::task::TaskSpec;

    fn two_cubes() -> Task {
        let toml = r#"
            name = "two"
            [workspace]
            size = [0.5, 0.5]
            [[classes]]
            name = "a"
            [[objects]]
            id = 0
            class = "a"
            shape = { type = "box", size = [0.04, 0.04] }
            pose = [-0.1, 0.0, 0.0]
            [[objects]]
            id = 1
            class = "a"
            shape = { type = "box", size = [0.04, 0.04] }
            pose = [0.0, 0.0, 0.0]
            [[goal.regions]]
            class = "a"
            circles = [{ center = [0.15, 0.0], radius = 0.05 }]
        "#;
        TaskSpec::from_toml(toml, "inline")
            .unwrap()
            .validate(None)
            .unwrap()
    }

    #[test]
    fn activated_object_pushes_the_other() {
        let task = two_cubes();
        let m = RapierObjectModel::new(&task, PhysicsParams::default());
        let r = m.simulate(&task.initial, 0, &[Pose2::new(0.05, 0.0, 0.0)], None);
        assert!(r.valid());
        assert!((r.state.poses[0].x - 0.05).abs() < 1e-6);
        // the second cube was pushed ahead, at least to touching distance
        assert!(r.state.poses[1].x > 0.085, "x = {}", r.state.poses[1].x);
        assert!(r.state.poses[1].y.abs() < 0.01);
    }

    #[test]
    fn untouched_object_stays_put() {
        let task = two_cubes();
        let m = RapierObjectModel::new(&task, PhysicsParams::default());
        let r = m.simulate(&task.initial, 0, &[Pose2::new(-0.1, 0.15, 0.5)], None);
        assert!(r.valid());
        assert!(
            r.state.poses[1]
                .position()
                .dist(task.initial.poses[1].position())
                < 1e-6
        );
        assert!((r.state.poses[0].theta - 0.5).abs() < 1e-6);
    }

    #[test]
    fn contact_free_fast_path_matches_the_stepped_rollout() {
        let task = two_cubes();
        let m = RapierObjectModel::new(&task, PhysicsParams::default());
        let w = [Pose2::new(-0.1, 0.15, 0.5), Pose2::new(-0.2, 0.15, -0.3)];
        let fast = m.simulate(&task.initial, 0, &w, None);
        let mut rec = Recording {
            every: 1000,
            frames: Vec::new(),
        };
        let stepped = m.simulate(&task.initial, 0, &w, Some(&mut rec));
        assert_eq!(fast.end, stepped.end);
        assert_eq!(fast.steps, stepped.steps);
        for (a, b) in fast.state.poses.iter().zip(&stepped.state.poses) {
            assert!(
                a.position().dist(b.position()) < 1e-6
                    && wrap_angle(a.theta - b.theta).abs() < 1e-5,
                "{a:?} {b:?}"
            );
        }
    }

    #[test]
    fn non_finite_or_far_waypoints_end_quickly() {
        let task = two_cubes();
        let m = RapierObjectModel::new(&task, PhysicsParams::default());
        let r = m.simulate(&task.initial, 0, &[Pose2::new(f64::NAN, 0.0, 0.0)], None);
        assert_eq!(r.end, RolloutEnd::OutOfBounds);
        assert_eq!(r.state, task.initial);
        let r = m.simulate(&task.initial, 0, &[Pose2::new(1e300, 0.0, 0.0)], None);
        assert_eq!(r.end, RolloutEnd::OutOfBounds);
        assert!(r.steps < 1000);
    }

    #[test]
    fn leaving_the_workspace_is_invalid() {
        let task = two_cubes();
        let m = RapierObjectModel::new(&task, PhysicsParams::default());
        let r = m.simulate(&task.initial, 1, &[Pose2::new(0.4, 0.0, 0.0)], None);
        assert_eq!(r.end, RolloutEnd::OutOfBounds);
        assert_eq!(r.out_of_bounds, Some(1));
    }

    #[test]
    fn same_input_gives_bit_identical_output() {
        let task = corral_core::task::Task::load("ocp/sort-goals-24", Some(5)).unwrap();
        let m = RapierObjectModel::new(&task, PhysicsParams::default());
        let c = task.initial.position(3);
        let wps = [
            Pose2::new(c.x + 0.08, c.y + 0.02, 1.0),
            Pose2::new(c.x + 0.02, c.y - 0.06, 0.0),
        ];
        let a = m.simulate(&task.initial, 3, &wps, None);
        // an unrelated rollout in between must not influence the next one
        let _ = m.simulate(&task.initial, 7, &[Pose2::new(0.0, 0.0, 0.0)], None);
        let b = m.simulate(&task.initial, 3, &wps, None);
        assert_eq!(a, b);
        for (p, q) in a.state.poses.iter().zip(&b.state.poses) {
            assert_eq!(p.x.to_bits(), q.x.to_bits());
            assert_eq!(p.theta.to_bits(), q.theta.to_bits());
        }
    }
}

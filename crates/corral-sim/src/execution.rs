//! The execution world Γ: the objects plus a pusher moved by velocity commands, with physics
//! that differs from Π on purpose — per-episode randomised table friction, contact friction
//! and mass, and noisy pose observations, all seeded (DESIGN "Two worlds").
//!
//! The pusher lifts above the table between pushes (then it cannot touch anything), moves in
//! a straight line, and lowers only where its footprint is free; while down it is a kinematic
//! body that pushes objects through contact and cannot pass through them. Where a task
//! forbids lifting (`transit = "planar"`, paper 000) the pusher is put down once
//! ([`ExecutionWorld::place_lowered`]) and slides along planned transit paths
//! ([`ExecutionWorld::slide_path`]), touching whatever such a path runs into.

use crate::actuator::PusherActuator;
use crate::world::{
    apply_table_friction, empty_world, insert_object, object_templates, obstacle_shapes,
    read_poses, to_pose, BodyTemplate,
};
use crate::TABLE_GRAVITY;
use corral_arm::{ArmStats, MonitorEvent};
use corral_core::geometry::{sat_separation, Convex};
use corral_core::math::{wrap_angle, Pose2, Vec2};
use corral_core::rng::{stream, Rng, Stream};
use corral_core::scene::{Pusher, State};
use corral_core::task::Task;
use rand::Rng as _;
use rand_distr::{Distribution, Normal};
use rapier2d::prelude::*;
use serde::{Deserialize, Serialize};

/// A closed range `[lo, hi]` sampled uniformly once per episode.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Span {
    /// Lower bound.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
}

impl Span {
    /// A span.
    pub const fn new(lo: f64, hi: f64) -> Self {
        Self { lo, hi }
    }
    fn sample(&self, rng: &mut Rng) -> f64 {
        if self.hi > self.lo {
            rng.random_range(self.lo..=self.hi)
        } else {
            self.lo
        }
    }
}

/// Parameters of Γ. The defaults make Γ honestly different from Π (whose table friction is
/// 0.35, contact friction and mass as in the task file, and observations exact).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WorldParams {
    /// Integration step (s).
    pub dt: f64,
    /// Per-object table friction coefficient, drawn once per episode.
    pub table_friction: Span,
    /// Per-object factor on the task's contact friction.
    pub contact_friction_scale: Span,
    /// Per-object factor on the task's mass.
    pub mass_scale: Span,
    /// Friction coefficient pusher–object.
    pub pusher_friction: f64,
    /// Standard deviation of observed positions (m).
    pub observation_sigma_position: f64,
    /// Standard deviation of observed orientations (rad).
    pub observation_sigma_angle: f64,
    /// Pusher speed while pushing (m/s).
    pub push_speed: f64,
    /// Pusher speed above the table between pushes (m/s).
    pub transit_speed: f64,
    /// Time to lift or to lower the pusher (s, each).
    pub lift_time: f64,
    /// Steps after a push for the pushed objects to come to rest (at most).
    pub max_settle_steps: u32,
    /// How deep the lowered pusher may press an object into a static obstacle (m) before
    /// the motion under way stops and the pusher backs off ([`JAM_RETRACT_STEPS`]), as a
    /// force-limited arm's contact reflex would (counted in [`WorldTotals::jams`]); an
    /// object the retreat leaves deeper than [`JAM_REST_DEPTH`] is set back out of the
    /// obstacle, and the next motion starts from there. The kinematic pusher is infinitely
    /// strong, so without the limit an object squeezed against a thin wall is driven into it
    /// and through it. Normal contact stays below 1 mm.
    #[serde(default = "default_jam_depth")]
    pub jam_depth: f64,
    /// How deep the lowered pusher may press two objects into each other (m) before the
    /// same reflex as [`Self::jam_depth`] stops the motion; `None` (the default): the reflex
    /// watches only the static obstacles. Without it an object pressed against one that a
    /// wall holds is driven a centimetre or more into it (every such motion counts in
    /// [`WorldTotals::squeezes`]). Contacts between two moving objects are softer than
    /// against a static obstacle: a chain pushed across an open table reaches up to 6 mm
    /// ([`SQUEEZE_DEPTH`], the value to set). Off by default because a depth is a poor
    /// stand-in for an arm's force limit here: at 6 mm it stopped pushes that the
    /// policy planners' bin runs succeed with (issue 6, twenty-eighth look).
    #[serde(default)]
    pub squeeze_depth: Option<f64>,
    /// Whether motions that squeeze two objects count in [`WorldTotals::squeezes`]: the
    /// test after every physics step costs a planning model about 8 % of its time, so the
    /// models that plan in this world turn it off (Γ keeps it on).
    #[serde(default = "default_count_squeezes")]
    pub count_squeezes: bool,
    /// The largest contact force the lowered pusher may exert on the objects (N, the sum
    /// over its contacts after a physics step) before the same reflex as
    /// [`Self::jam_depth`] stops the motion, as an arm's force limit would; `None` (the
    /// default): no limit, the kinematic pusher is as strong as it needs to be (the depth
    /// reflex still watches the static obstacles). Every run's strongest push is in
    /// [`WorldTotals::peak_force_n`]. Pushing objects across the table takes a few newtons
    /// (open-space-8: at most 4.1 N over 179 000 motions of the model and Γ); pressing one
    /// against a bin's wall, or two against each other where a wall holds them, tens
    /// (issue 6, twenty-ninth look).
    #[serde(default)]
    pub force_limit: Option<f64>,
}

fn default_count_squeezes() -> bool {
    true
}

fn default_jam_depth() -> f64 {
    0.003
}

/// How deep two objects may be pressed into each other (m) before a motion counts in
/// [`WorldTotals::squeezes`]: deeper than a chain pushed across an open table goes.
pub const SQUEEZE_DEPTH: f64 = 0.006;

impl Default for WorldParams {
    fn default() -> Self {
        Self {
            dt: 1.0 / 60.0,
            table_friction: Span::new(0.25, 0.5),
            contact_friction_scale: Span::new(0.7, 1.3),
            mass_scale: Span::new(0.7, 1.3),
            pusher_friction: 0.3,
            observation_sigma_position: 0.002,
            observation_sigma_angle: 1.0f64.to_radians(),
            push_speed: 0.05,
            transit_speed: 0.2,
            lift_time: 0.4,
            max_settle_steps: 90,
            jam_depth: default_jam_depth(),
            squeeze_depth: None,
            count_squeezes: true,
            force_limit: None,
        }
    }
}

/// The material Γ drew for one object this episode.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DrawnMaterial {
    /// Table friction coefficient.
    pub table_friction: f64,
    /// Contact friction coefficient.
    pub contact_friction: f64,
    /// Mass (kg).
    pub mass: f64,
}

/// Largest turning rate of the pusher during a path push (rad/s); a fence turning in place
/// sweeps objects, so it turns no faster than a slow push moves.
pub const PUSH_ANGULAR_SPEED: f64 = 1.0;

/// Steps the pusher backs off after a jam ([`WorldParams::jam_depth`]): at the push speed of
/// 5 cm/s and Γ's 60 Hz, 5 mm, enough for the pressed object to leave the obstacle.
pub const JAM_RETRACT_STEPS: u64 = 6;

/// How much deeper than when a motion began an object already deeper than
/// [`WorldParams::jam_depth`] in an obstacle may be pressed before the reflex stops the
/// motion (m): an object Γ or an observation left in a wall does not stop every motion
/// elsewhere.
pub const JAM_DEEPER: f64 = 0.001;

/// How deep an object may stay in an obstacle after a jam's retreat (m): a resting contact's
/// depth. A deeper one is set back to it ([`WorldParams::jam_depth`]).
pub const JAM_REST_DEPTH: f64 = 0.0005;

/// Why the pusher could not be lowered.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum LowerError {
    /// An object (index) is under the pusher's footprint.
    Occupied(usize),
    /// A static obstacle is under the footprint.
    Obstacle(usize),
    /// The pusher's centre is off the table.
    OffTable,
    /// The pusher's centre is on the table but outside the task's `reachable` rectangle.
    Unreachable,
    /// The pusher stays on the table (planar transit) and no collision-free path leads to
    /// the pose.
    NoTransitPath,
    /// The arm cannot get the pusher there, or stopped on the way (a monitor event).
    Arm(MonitorEvent),
}

/// One recorded picture of an episode.
#[derive(Debug, Clone, PartialEq)]
pub struct WorldFrame {
    /// The true arrangement.
    pub state: State,
    /// The pusher's pose.
    pub pusher: Pose2,
    /// Whether the pusher is lifted.
    pub lifted: bool,
    /// The arm's joint origins projected on the table (base first), when an arm moves the
    /// pusher.
    pub arm: Option<Vec<Vec2>>,
}

/// Running totals of an episode.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct WorldTotals {
    /// Simulated robot time (s): pushing, transits, lifting and lowering.
    pub time_s: f64,
    /// Pusher path length while pushing (m).
    pub push_travel_m: f64,
    /// Pusher path length between pushes (m): above the table, or sliding on it along
    /// planar transit paths ([`ExecutionWorld::slide_path`]).
    pub transit_travel_m: f64,
    /// Pushes executed.
    pub pushes: u64,
    /// Physics steps.
    pub steps: u64,
    /// Motions stopped because the pusher jammed an object against an obstacle or against
    /// another object, or pushed harder than the force limit ([`WorldParams::jam_depth`],
    /// [`WorldParams::squeeze_depth`], [`WorldParams::force_limit`]).
    #[serde(default)]
    pub jams: u64,
    /// Motions in which the pusher pressed two objects into each other deeper than
    /// [`SQUEEZE_DEPTH`] (or, for two already that deep, [`JAM_DEEPER`] deeper): what a
    /// rigid object and a force-limited arm would not allow, counted whether or not
    /// [`WorldParams::squeeze_depth`] stops them.
    #[serde(default)]
    pub squeezes: u64,
    /// Times the pusher was lifted off the table (a lifted transit from a lowered pusher, or
    /// a monitor event's return); each costs [`WorldParams::lift_time`].
    #[serde(default)]
    pub lifts: u64,
    /// Planar transits ([`ExecutionWorld::slide_path`]) that moved an object by more than
    /// [`BUMP_POSITION`] or [`BUMP_ANGLE`]. A transit is planned clear of every object
    /// (beyond backing out of the contact a push ended in), so each one counted touched an
    /// object on its way (sensing noise, or a path check that missed it) or disturbed one
    /// as the fence left that contact.
    #[serde(default)]
    pub transit_bumps: u64,
    /// The largest contact force of the lowered pusher on the objects after any physics
    /// step of a motion (N): what an arm would have to push with.
    #[serde(default)]
    pub peak_force_n: f64,
}

/// How far an object may move during a planar transit before the transit counts as a bump
/// ([`WorldTotals::transit_bumps`]), m: resting objects do not drift this far.
pub const BUMP_POSITION: f64 = 0.001;
/// How far an object may turn during a planar transit before it counts as a bump, rad.
pub const BUMP_ANGLE: f64 = 0.01;

/// Which total a driven path length counts toward.
#[derive(Clone, Copy)]
enum Travel {
    Push,
    Transit,
}

/// The execution world Γ.
pub struct ExecutionWorld {
    params: WorldParams,
    world: PhysicsWorld,
    handles: Vec<RigidBodyHandle>,
    templates: Vec<BodyTemplate>,
    materials: Vec<DrawnMaterial>,
    pusher: Pusher,
    pusher_body: RigidBodyHandle,
    pusher_collider: ColliderHandle,
    pusher_pose: Pose2,
    lifted: bool,
    obs_rng: Rng,
    totals: WorldTotals,
    initial: State,
    task: Task,
    /// Record the true arrangement and pusher every this many steps (0 = off).
    pub record_every: u32,
    /// Recorded frames.
    pub frames: Vec<WorldFrame>,
    actuator: Box<dyn PusherActuator>,
    arm_stop: Option<MonitorEvent>,
    /// The task's static obstacles, for the contact reflex's check after every step.
    obstacle_parts: Vec<Convex>,
}

/// How deep the parts `a` and `b` overlap at most (m; 0 when apart).
fn deepest_overlap(a: &[Convex], b: &[Convex]) -> f64 {
    a.iter()
        .flat_map(|p| b.iter().map(move |q| p.penetration(q)))
        .fold(0.0, f64::max)
}

/// The depths a motion's jam check starts from ([`ExecutionWorld::depths`]).
struct Depths {
    /// Per object, how deep it lies in a static obstacle (m).
    obstacles: Vec<f64>,
    /// Per pair of objects (`i < j`, row order), how deep they lie in each other (m).
    pairs: Vec<f64>,
}

impl ExecutionWorld {
    /// An episode of Γ for `task` from arrangement `start`; `seed` draws the materials and the
    /// observation noise.
    pub fn new(task: &Task, start: &State, params: WorldParams, seed: u64) -> Self {
        let mut mrng = stream(seed, Stream::WorldParameters);
        let templates = object_templates(task);
        let mut world = empty_world(params.dt, task.object_scale().max(1e-3) as f32, 4);
        let mut materials = Vec::with_capacity(task.len());
        let mut handles = Vec::with_capacity(task.len());
        for (k, (t, p)) in templates.iter().zip(&start.poses).enumerate() {
            let m = DrawnMaterial {
                table_friction: params.table_friction.sample(&mut mrng),
                contact_friction: task.objects[k].friction
                    * params.contact_friction_scale.sample(&mut mrng),
                mass: task.objects[k].mass * params.mass_scale.sample(&mut mrng),
            };
            let scale = (m.mass / task.objects[k].mass) as f32;
            handles.push(insert_object(
                &mut world,
                t,
                p,
                false,
                scale,
                m.contact_friction as f32,
            ));
            materials.push(m);
        }
        for s in obstacle_shapes(task) {
            world.insert_collider(ColliderBuilder::new(s).friction(0.5), None);
        }
        // The pusher starts lifted, parked above the table's lower-left corner.
        let park = Pose2::new(task.workspace.min.x, task.workspace.min.y, 0.0);
        let pusher_body =
            world.insert_body(RigidBodyBuilder::kinematic_position_based().pose(to_pose(&park)));
        let shape = crate::world::shared_shape_of_pusher(&task.pusher);
        let pusher_collider = world.insert_collider(
            ColliderBuilder::new(shape)
                .friction(params.pusher_friction as f32)
                .enabled(false),
            Some(pusher_body),
        );
        Self {
            obs_rng: stream(seed, Stream::Observation),
            params,
            world,
            handles,
            templates,
            materials,
            pusher: task.pusher,
            pusher_body,
            pusher_collider,
            pusher_pose: park,
            lifted: true,
            totals: WorldTotals::default(),
            initial: start.clone(),
            task: task.clone(),
            obstacle_parts: task.obstacles.iter().map(|ob| ob.convex()).collect(),
            record_every: 0,
            frames: Vec::new(),
            actuator: Box::new(()),
            arm_stop: None,
        }
    }

    /// Lets `actuator` execute the pusher's motions from now on (the default is `()`, the
    /// floating pusher). With an arm, a motion the arm refuses or stops is not executed
    /// (see [`Self::arm_stop`]).
    pub fn set_actuator(&mut self, actuator: Box<dyn PusherActuator>) {
        self.actuator = actuator;
        self.arm_stop = None;
    }

    /// The monitor event that stopped or refused the last pusher motion, if any: the arm is
    /// back in the configuration of the push's start and the pusher lifted there. Cleared by
    /// the next transit the arm executes ([`Self::transit_to`], [`Self::place_lowered`]);
    /// until then [`Self::lower`] refuses.
    pub fn arm_stop(&self) -> Option<MonitorEvent> {
        self.arm_stop
    }

    /// The arm's counters (`None` for the floating pusher).
    pub fn arm_stats(&self) -> Option<ArmStats> {
        self.actuator.arm_stats()
    }

    /// The arm's joint origins projected on the table, base first (`None` for the floating
    /// pusher).
    pub fn arm_outline(&self) -> Option<Vec<Vec2>> {
        self.actuator.outline()
    }

    /// Stops the motion under way on a monitor event: the arm went back to the push's start,
    /// so the pusher is lifted and taken there.
    fn stop_on(&mut self, e: MonitorEvent) {
        self.arm_stop = Some(e);
        if !self.lifted {
            self.lifted = true;
            if let Some(c) = self.world.colliders.get_mut(self.pusher_collider) {
                c.set_enabled(false);
            }
            self.totals.time_s += self.params.lift_time;
            self.totals.lifts += 1;
        }
        if let Some(back) = self.actuator.pose() {
            let d = self.pusher_pose.position().dist(back.position());
            self.totals.transit_travel_m += d;
            self.totals.time_s += d / self.params.transit_speed;
            self.pusher_pose = Pose2::from_parts(back.position(), back.theta);
            if let Some(b) = self.world.bodies.get_mut(self.pusher_body) {
                b.set_position(to_pose(&self.pusher_pose), true);
            }
        }
        self.settle();
    }

    /// How deep each object lies in a static obstacle (m; 0 when clear of every one).
    fn obstacle_depths(&self) -> Vec<f64> {
        if self.obstacle_parts.is_empty() {
            return Vec::new();
        }
        let s = self.true_state();
        self.task
            .objects
            .iter()
            .zip(&s.poses)
            .map(|(o, p)| deepest_overlap(&o.shape.world_parts(p), &self.obstacle_parts))
            .collect()
    }

    /// How deep the objects of each pair lie in each other (m; 0 when apart), the pairs
    /// `(i, j)`, `i < j`, in row order: the squeeze of an object pressed into another.
    fn pair_depths(&self) -> Vec<f64> {
        let s = self.true_state();
        let objects = &self.task.objects;
        let n = objects.len();
        // footprints only of objects near another (most pairs are apart)
        let mut parts: Vec<Option<Vec<Convex>>> = vec![None; n];
        let mut out = Vec::with_capacity(n * n.saturating_sub(1) / 2);
        for i in 0..n {
            for j in i + 1..n {
                let reach = objects[i].shape.bounding_radius() + objects[j].shape.bounding_radius();
                if s.poses[i].position().dist(s.poses[j].position()) >= reach {
                    out.push(0.0);
                    continue;
                }
                for k in [i, j] {
                    if parts[k].is_none() {
                        parts[k] = Some(objects[k].shape.world_parts(&s.poses[k]));
                    }
                }
                out.push(deepest_overlap(
                    parts[i].as_deref().unwrap_or_default(),
                    parts[j].as_deref().unwrap_or_default(),
                ));
            }
        }
        out
    }

    /// What a motion's jam check compares with: the depths of the objects in the static
    /// obstacles and in each other when it begins.
    fn depths(&self) -> Depths {
        Depths {
            obstacles: self.obstacle_depths(),
            pairs: if self.watches_pairs() {
                self.pair_depths()
            } else {
                Vec::new()
            },
        }
    }

    /// Whether the jam check tests pairs of objects ([`WorldParams::squeeze_depth`] set, or
    /// [`WorldParams::count_squeezes`]).
    fn watches_pairs(&self) -> bool {
        self.params.squeeze_depth.is_some() || self.params.count_squeezes
    }

    /// Whether the lowered pusher presses an object into a static obstacle by more than
    /// [`WorldParams::jam_depth`], or two objects into each other by more than
    /// [`WorldParams::squeeze_depth`] where set, or, where the two were already that deep
    /// when the motion began (`before`, from [`Self::depths`]), by [`JAM_DEEPER`] more than
    /// then. Also notes in `squeezed` whether two objects are pressed deeper than
    /// [`SQUEEZE_DEPTH`] that way.
    fn jammed(&self, before: &Depths, squeezed: &mut bool) -> bool {
        if self.lifted {
            return false;
        }
        let deeper = |now: &[f64], then: &[f64], limit: f64| {
            now.iter()
                .zip(then)
                .any(|(d, b)| *d > limit.max(b + JAM_DEEPER))
        };
        // once a squeeze is counted, only a set limit still needs the pairs
        let pairs =
            if self.params.squeeze_depth.is_some() || (self.params.count_squeezes && !*squeezed) {
                self.pair_depths()
            } else {
                Vec::new()
            };
        *squeezed |= self.params.count_squeezes && deeper(&pairs, &before.pairs, SQUEEZE_DEPTH);
        (!self.obstacle_parts.is_empty()
            && deeper(
                &self.obstacle_depths(),
                &before.obstacles,
                self.params.jam_depth,
            ))
            || self
                .params
                .squeeze_depth
                .is_some_and(|limit| deeper(&pairs, &before.pairs, limit))
    }

    /// After a jam's retreat: each object left more than [`JAM_REST_DEPTH`] deep in a static
    /// obstacle is set back out of it by the least translation (to that depth), polygon
    /// parts against polygon obstacles. The obstacle is rigid; the physics leaves the
    /// penetration because the squeezed object comes to rest (and sleeps) inside it, and the
    /// next motion's jam check would start from there, pressing it deeper motion by motion.
    fn set_back_from_obstacles(&mut self) {
        let s = self.true_state();
        for (i, p) in s.poses.iter().enumerate() {
            let mut pose = *p;
            for ob in &self.obstacle_parts {
                let Convex::Polygon(obv) = ob else { continue };
                for part in self.task.objects[i].shape.world_parts(&pose) {
                    let Convex::Polygon(v) = &part else { continue };
                    if let Some(t) = sat_separation(v, obv) {
                        let depth = t.norm();
                        if depth > JAM_REST_DEPTH {
                            let out = t * ((depth - JAM_REST_DEPTH) / depth);
                            pose = Pose2::from_parts(pose.position() + out, pose.theta);
                        }
                    }
                }
            }
            if pose != *p {
                if let Some(b) = self
                    .handles
                    .get(i)
                    .and_then(|h| self.world.bodies.get_mut(*h))
                {
                    b.set_position(to_pose(&pose), true);
                }
            }
        }
    }

    /// The contact reflex after a jam: the lowered pusher backs off along the command it
    /// was following (from `cmd`, `steps` steps of `dt` back at `-v`, `-omega`), stays down,
    /// and the scene settles. Returns the (length, time) of the retreat.
    fn retract(&mut self, mut cmd: Pose2, v: Vec2, omega: f64, dt: f64, steps: u64) -> (f64, f64) {
        let mut k = 0;
        while k < steps {
            cmd = Pose2::from_parts(cmd.position() - v * dt, wrap_angle(cmd.theta - omega * dt));
            if !self.step_pusher(&cmd, dt) {
                break;
            }
            k += 1;
        }
        self.settle();
        (v.norm() * dt * k as f64, dt * k as f64)
    }

    /// The contact force of the pusher on the objects after the last physics step (N): the
    /// magnitudes of its contacts' impulses summed, over the step.
    fn pusher_force(&self) -> f64 {
        let impulse: f64 = self
            .world
            .narrow_phase
            .contact_pairs_with(self.pusher_collider)
            .map(|p| f64::from(p.total_impulse_magnitude()))
            .sum();
        impulse / self.params.dt
    }

    /// One physics step with the lowered pusher commanded to `cmd`; `false`, with the
    /// motion stopped ([`Self::stop_on`]), when the actuator refuses it.
    fn step_pusher(&mut self, cmd: &Pose2, dt: f64) -> bool {
        let next = match self.actuator.step(cmd, dt) {
            Ok(p) => p,
            Err(e) => {
                self.stop_on(e);
                return false;
            }
        };
        if let Some(b) = self.world.bodies.get_mut(self.pusher_body) {
            b.set_next_kinematic_position(to_pose(&next));
        }
        self.pusher_pose = next;
        self.step();
        true
    }

    /// The parameters.
    pub fn params(&self) -> &WorldParams {
        &self.params
    }
    /// The materials drawn for this episode.
    pub fn materials(&self) -> &[DrawnMaterial] {
        &self.materials
    }
    /// Counts one push made of several velocity commands (a pushing policy's actions).
    pub fn count_push(&mut self) {
        self.totals.pushes += 1;
    }
    /// Totals so far.
    pub fn totals(&self) -> WorldTotals {
        self.totals
    }
    /// The pusher's pose.
    pub fn pusher_pose(&self) -> Pose2 {
        self.pusher_pose
    }
    /// Whether the pusher is above the table.
    pub fn is_lifted(&self) -> bool {
        self.lifted
    }
    /// The pusher.
    pub fn pusher(&self) -> Pusher {
        self.pusher
    }

    /// The true arrangement (for metrics and tests; a robot only sees [`Self::observe`]).
    pub fn true_state(&self) -> State {
        read_poses(&self.world, &self.handles, &self.initial)
    }

    /// The mean of `frames` noisy observations (a perception filter over several camera
    /// frames; angles averaged on the circle).
    pub fn observe_filtered(&mut self, frames: usize) -> State {
        let frames = frames.max(1);
        let obs: Vec<State> = (0..frames).map(|_| self.observe()).collect();
        let mut out = obs[0].clone();
        for (k, p) in out.poses.iter_mut().enumerate() {
            let (mut x, mut y, mut c, mut s) = (0.0, 0.0, 0.0, 0.0);
            for o in &obs {
                let q = o.poses[k];
                x += q.x;
                y += q.y;
                c += q.theta.cos();
                s += q.theta.sin();
            }
            let n = frames as f64;
            *p = Pose2::new(x / n, y / n, s.atan2(c));
        }
        out
    }

    /// A noisy observation of the arrangement (Gaussian noise on x, y and θ).
    pub fn observe(&mut self) -> State {
        let mut s = self.true_state();
        let np = Normal::new(0.0, self.params.observation_sigma_position.max(0.0)).ok();
        let na = Normal::new(0.0, self.params.observation_sigma_angle.max(0.0)).ok();
        for p in &mut s.poses {
            if let (Some(np), Some(na)) = (&np, &na) {
                p.x += np.sample(&mut self.obs_rng);
                p.y += np.sample(&mut self.obs_rng);
                p.theta = wrap_angle(p.theta + na.sample(&mut self.obs_rng));
            }
        }
        s
    }

    fn record(&mut self) {
        if self.record_every > 0 && self.totals.steps.is_multiple_of(self.record_every as u64) {
            self.push_frame();
        }
    }

    /// Records a frame now (as the recording every `record_every` steps does).
    pub fn push_frame(&mut self) {
        let f = WorldFrame {
            state: self.true_state(),
            pusher: self.pusher_pose,
            lifted: self.lifted,
            arm: self.actuator.outline(),
        };
        self.frames.push(f);
    }

    /// Lifts the pusher (if down) and moves it above the table in a straight line to `pose`.
    /// Returns the transit length (m). An arm that cannot get there leaves the pusher lifted
    /// where it was (0 m) and sets [`Self::arm_stop`].
    pub fn transit_to(&mut self, pose: Pose2) -> f64 {
        let arm = self.actuator.transit(&pose);
        if !self.lifted {
            self.lifted = true;
            if let Some(c) = self.world.colliders.get_mut(self.pusher_collider) {
                c.set_enabled(false);
            }
            self.totals.time_s += self.params.lift_time;
            self.totals.lifts += 1;
        }
        if let Err(e) = arm {
            self.arm_stop = Some(e);
            return 0.0;
        }
        self.arm_stop = None;
        let d = self.pusher_pose.position().dist(pose.position());
        self.totals.transit_travel_m += d;
        self.totals.time_s += d / self.params.transit_speed;
        self.pusher_pose = pose;
        if let Some(b) = self.world.bodies.get_mut(self.pusher_body) {
            b.set_position(to_pose(&pose), true);
        }
        if self.record_every > 0 {
            self.push_frame();
        }
        d
    }

    /// Puts the pusher down at `pose` without a transit: the lifting-free start of an
    /// episode of a planar-transit task. The pusher is taken up if it is down (no time
    /// counted), placed at `pose` (no travel counted) and lowered as by [`Self::lower`]; if
    /// that fails it stays lifted at `pose`.
    pub fn place_lowered(&mut self, pose: Pose2) -> Result<(), LowerError> {
        if !pose.is_finite() {
            return Err(LowerError::OffTable);
        }
        self.arm_stop = None;
        if !self.lifted {
            self.lifted = true;
            if let Some(c) = self.world.colliders.get_mut(self.pusher_collider) {
                c.set_enabled(false);
            }
        }
        self.pusher_pose = pose;
        if let Some(b) = self.world.bodies.get_mut(self.pusher_body) {
            b.set_position(to_pose(&pose), true);
        }
        self.lower()
    }

    /// Moves the lowered pusher along a planar transit path (paper 000's TRANSIT): straight
    /// segments through `path`, turning toward each waypoint's heading, at the transit speed,
    /// turning at most [`PUSH_ANGULAR_SPEED`] rad/s, then the scene settles. The pusher stays
    /// a kinematic body on the table, so a path that runs into an object pushes it (a bad
    /// path shows). Its length counts as transit travel, not push travel, and it is not a
    /// push. The pusher stops before the first waypoint it may not be at (off the table or
    /// outside `reachable`). Returns the length travelled; does nothing while lifted or for
    /// a non-finite waypoint.
    pub fn slide_path(&mut self, path: &[Pose2]) -> f64 {
        if self.lifted || path.iter().any(|w| !w.is_finite()) {
            return 0.0;
        }
        let speed = self.params.transit_speed;
        let mut len = 0.0;
        let before = self.true_state();
        for wp in path {
            if !self.task.pusher_may_be_at(wp.position()) {
                break;
            }
            let d = wp.position() - self.pusher_pose.position();
            let dth = wrap_angle(wp.theta - self.pusher_pose.theta);
            let duration = (d.norm() / speed).max(dth.abs() / PUSH_ANGULAR_SPEED);
            if duration <= 0.0 {
                continue;
            }
            len += self
                .drive(d / duration, dth / duration, duration, Travel::Transit)
                .unwrap_or(0.0);
        }
        self.settle();
        let after = self.true_state();
        if before.moved(&after, BUMP_POSITION, BUMP_ANGLE).any(|m| m) {
            self.totals.transit_bumps += 1;
        }
        len
    }

    /// Lowers the pusher at its current pose if its footprint is free, on the table and, if
    /// the task sets `reachable`, inside it.
    pub fn lower(&mut self) -> Result<(), LowerError> {
        if !self.lifted {
            return Ok(());
        }
        let feet = self.pusher.parts(&self.pusher_pose);
        if !self
            .task
            .workspace
            .contains_outer(self.pusher_pose.position())
        {
            return Err(LowerError::OffTable);
        }
        if !self.task.pusher_may_be_at(self.pusher_pose.position()) {
            return Err(LowerError::Unreachable);
        }
        let s = self.true_state();
        for (j, (o, p)) in self.task.objects.iter().zip(&s.poses).enumerate() {
            if feet.iter().any(|f| o.shape.overlaps_convex(p, f, 0.0)) {
                return Err(LowerError::Occupied(j));
            }
        }
        for (k, ob) in self.task.obstacles.iter().enumerate() {
            if feet.iter().any(|f| ob.convex().overlaps(f, 0.0)) {
                return Err(LowerError::Obstacle(k));
            }
        }
        if let Some(e) = self.arm_stop {
            return Err(LowerError::Arm(e));
        }
        if let Err(e) = self.actuator.lower(&self.pusher_pose) {
            self.arm_stop = Some(e);
            return Err(LowerError::Arm(e));
        }
        self.lifted = false;
        if let Some(c) = self.world.colliders.get_mut(self.pusher_collider) {
            c.set_enabled(true);
        }
        self.totals.time_s += self.params.lift_time;
        Ok(())
    }

    fn step(&mut self) {
        self.world.step();
        let dv = TABLE_GRAVITY * self.params.dt;
        for (i, h) in self.handles.iter().enumerate() {
            if let Some(b) = self.world.bodies.get_mut(*h) {
                apply_table_friction(
                    b,
                    dv * self.materials[i].table_friction,
                    self.templates[i].spin_factor,
                );
            }
        }
        self.totals.steps += 1;
        self.record();
    }

    /// Commands the (lowered) pusher with a planar velocity `v` (m/s) and angular velocity
    /// `omega` (rad/s) for `duration` seconds, then lets the pushed objects come to rest.
    /// Returns the path length travelled. Does nothing while lifted.
    pub fn command_velocity(&mut self, v: Vec2, omega: f64, duration: f64) -> f64 {
        match self.command_velocity_unsettled(v, omega, duration) {
            Some(len) => {
                self.settle();
                len
            }
            None => 0.0,
        }
    }

    /// [`Self::command_velocity`] without the final settling (segments of one push); `None`
    /// when it did nothing (lifted, or a bad command).
    fn command_velocity_unsettled(&mut self, v: Vec2, omega: f64, duration: f64) -> Option<f64> {
        self.drive(v, omega, duration, Travel::Push)
    }

    /// Drives the lowered pusher with `v`, `omega` for `duration`; the path length and the
    /// time go to the push or the transit totals.
    fn drive(&mut self, v: Vec2, omega: f64, duration: f64, travel: Travel) -> Option<f64> {
        if self.lifted
            || duration.is_nan()
            || duration <= 0.0
            || !v.is_finite()
            || !omega.is_finite()
        {
            return None;
        }
        let n = ((duration / self.params.dt).ceil() as u64).max(1);
        let dt = duration / n as f64;
        let mut done = n;
        // (length, time) of a retreat from a jam
        let mut back = (0.0, 0.0);
        let depths = self.depths();
        let mut squeezed = false;
        // the command integrates on its own: an arm's small tracking errors must not add up
        // into the next step's command (for the floating pusher command and pose agree)
        let mut cmd = self.pusher_pose;
        for k in 0..n {
            cmd = Pose2::from_parts(cmd.position() + v * dt, wrap_angle(cmd.theta + omega * dt));
            if !self.step_pusher(&cmd, dt) {
                done = k;
                break;
            }
            let force = self.pusher_force();
            self.totals.peak_force_n = self.totals.peak_force_n.max(force);
            if self.jammed(&depths, &mut squeezed)
                || self.params.force_limit.is_some_and(|limit| force > limit)
            {
                done = k + 1;
                back = self.retract(cmd, v, omega, dt, done.min(JAM_RETRACT_STEPS));
                self.set_back_from_obstacles();
                self.totals.jams += 1;
                break;
            }
        }
        if squeezed {
            self.totals.squeezes += 1;
        }
        let duration = duration * done as f64 / n as f64;
        let len = v.norm() * duration;
        match travel {
            Travel::Push => self.totals.push_travel_m += len + back.0,
            Travel::Transit => self.totals.transit_travel_m += len + back.0,
        }
        self.totals.time_s += duration + back.1;
        Some(len)
    }

    /// A straight push: the lowered pusher moves `distance` along world direction `angle` at
    /// the push speed. Counts one push.
    pub fn push(&mut self, angle: f64, distance: f64) -> f64 {
        if self.lifted {
            return 0.0;
        }
        self.totals.pushes += 1;
        let v = Vec2::from_angle(angle) * self.params.push_speed;
        self.command_velocity(v, 0.0, distance.max(0.0) / self.params.push_speed)
    }

    /// A push along a planned path: the lowered pusher moves through `path` (straight
    /// segments, turning toward each waypoint's heading) at the push speed, turning at most
    /// [`PUSH_ANGULAR_SPEED`] rad/s, then the scene settles. Counts one push; returns the
    /// path length. Does nothing while lifted or for a non-finite waypoint.
    pub fn push_path(&mut self, path: &[Pose2]) -> f64 {
        if self.lifted || path.iter().any(|w| !w.is_finite()) {
            return 0.0;
        }
        self.totals.pushes += 1;
        let mut len = 0.0;
        for wp in path {
            let d = wp.position() - self.pusher_pose.position();
            let dth = wrap_angle(wp.theta - self.pusher_pose.theta);
            let duration = (d.norm() / self.params.push_speed).max(dth.abs() / PUSH_ANGULAR_SPEED);
            if duration <= 0.0 {
                continue;
            }
            len += self
                .command_velocity_unsettled(d / duration, dth / duration, duration)
                .unwrap_or(0.0);
        }
        self.settle();
        len
    }

    /// Steps until every object is (nearly) at rest, at most `max_settle_steps`.
    pub fn settle(&mut self) {
        for _ in 0..self.params.max_settle_steps {
            let moving = self.handles.iter().any(|h| {
                self.world
                    .bodies
                    .get(*h)
                    .is_some_and(|b| !b.is_sleeping() && b.linvel().length_squared() > 1e-6)
            });
            if !moving {
                break;
            }
            self.step();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_push_moves_the_object_ahead_of_the_pusher() {
        let task = Task::load("test/sort-4", Some(0)).unwrap();
        let mut w = ExecutionWorld::new(&task, &task.initial, WorldParams::default(), 1);
        let p = task.initial.poses[0];
        // pusher clear of the (rotated) cube on its left, pushing +x by 5 cm
        w.transit_to(Pose2::new(p.x - 0.045, p.y, 0.0));
        w.lower().unwrap();
        w.push(0.0, 0.05);
        let after = w.true_state().poses[0];
        assert!(after.x - p.x > 0.01, "moved {}", after.x - p.x);
        assert!((after.y - p.y).abs() < 0.015);
        let t = w.totals();
        assert_eq!(t.pushes, 1);
        assert!((t.push_travel_m - 0.05).abs() < 1e-9);
        assert!(t.time_s > 0.05 / 0.05);
    }

    #[test]
    fn cannot_lower_onto_an_object_and_lifted_pusher_touches_nothing() {
        let task = Task::load("test/sort-4", Some(0)).unwrap();
        let mut w = ExecutionWorld::new(&task, &task.initial, WorldParams::default(), 2);
        let p = task.initial.poses[1];
        w.transit_to(p);
        assert_eq!(w.lower(), Err(LowerError::Occupied(1)));
        // moving above an object leaves it where it is
        w.transit_to(Pose2::new(p.x + 0.1, p.y, 0.0));
        assert!(w.true_state().poses[1].position().dist(p.position()) < 1e-6);
    }

    #[test]
    fn the_pusher_is_not_lowered_outside_the_reachable_region() {
        let task = Task::load("nrs/tabletop-2", Some(0)).unwrap();
        let (lo, hi) = task.reachable.unwrap();
        let mut w = ExecutionWorld::new(&task, &task.initial, WorldParams::default(), 1);
        // on the table, right of the reachable rectangle
        w.transit_to(Pose2::new(hi.x + 0.03, 0.0, 0.0));
        assert_eq!(w.lower(), Err(LowerError::Unreachable));
        assert!(w.is_lifted());
        w.transit_to(Pose2::new(0.0, lo.y - 0.02, 0.0));
        assert_eq!(w.lower(), Err(LowerError::Unreachable));
        w.transit_to(Pose2::new(task.workspace.max.x + 0.01, 0.0, 0.0));
        assert_eq!(w.lower(), Err(LowerError::OffTable));
        // inside it, between the start region and the goal grid, the table is free
        w.transit_to(Pose2::new(0.1, 0.0, 0.0));
        assert_eq!(w.lower(), Ok(()));
        assert_eq!(
            w.place_lowered(Pose2::new(hi.x + 0.03, 0.0, 0.0)),
            Err(LowerError::Unreachable)
        );
        assert!(w.is_lifted());
    }

    #[test]
    fn place_lowered_puts_the_pusher_down_without_a_transit() {
        let task = Task::load("test/nrs-2", Some(0)).unwrap();
        let mut w = ExecutionWorld::new(&task, &task.initial, WorldParams::default(), 3);
        let p = task.initial.poses[0];
        assert_eq!(w.place_lowered(p), Err(LowerError::Occupied(0)));
        assert!(w.is_lifted());
        assert_eq!(w.pusher_pose(), p);
        let q = Pose2::new(p.x - 0.1, p.y, 0.0);
        assert_eq!(w.place_lowered(q), Ok(()));
        assert!(!w.is_lifted());
        assert_eq!(w.pusher_pose(), q);
        let t = w.totals();
        assert_eq!(
            (t.transit_travel_m, t.push_travel_m, t.pushes),
            (0.0, 0.0, 0)
        );
        // from down, it is taken up and put down elsewhere, still without travel
        assert_eq!(w.place_lowered(Pose2::new(0.3, 0.3, 1.0)), Ok(()));
        assert_eq!(w.totals().transit_travel_m, 0.0);
        assert_eq!(
            w.place_lowered(Pose2::new(f64::NAN, 0.0, 0.0)),
            Err(LowerError::OffTable)
        );
        assert_eq!(
            w.true_state(),
            ExecutionWorld::new(&task, &task.initial, WorldParams::default(), 3).true_state()
        );
    }

    #[test]
    fn slide_path_is_a_planar_transit_with_contacts() {
        let task = Task::load("test/nrs-2", Some(0)).unwrap();
        let params = WorldParams::default();
        let mut w = ExecutionWorld::new(&task, &task.initial, params.clone(), 4);
        let before = w.true_state();
        // lifted: nothing happens
        assert_eq!(w.slide_path(&[Pose2::new(0.0, 0.0, 0.0)]), 0.0);
        w.place_lowered(Pose2::new(-0.3, -0.3, 0.0)).unwrap();
        let t0 = w.totals();
        // a path around the objects touches nothing, turns the fence on the way
        let path = [
            Pose2::new(0.3, -0.3, 0.0),
            Pose2::new(0.3, 0.3, std::f64::consts::FRAC_PI_2),
        ];
        let len = w.slide_path(&path);
        assert!((len - 1.2).abs() < 1e-9, "{len}");
        let t = w.totals();
        assert!((t.transit_travel_m - t0.transit_travel_m - 1.2).abs() < 1e-9);
        assert_eq!(t.push_travel_m, t0.push_travel_m);
        assert_eq!(t.pushes, t0.pushes, "a transit is not a push");
        assert!(t.time_s - t0.time_s >= 1.2 / params.transit_speed - 1e-9);
        assert!(!w.is_lifted());
        assert!((w.pusher_pose().theta - std::f64::consts::FRAC_PI_2).abs() < 1e-9);
        assert!(w.true_state().max_displacement(&before) < 1e-6);
        assert_eq!(t.transit_bumps, 0, "a clear transit bumps nothing");
        // a path through an object pushes it: a bad path shows, and is counted
        w.place_lowered(Pose2::new(-0.3, -0.1, 0.0)).unwrap();
        w.slide_path(&[Pose2::new(-0.05, -0.1, 0.0)]);
        let after = w.true_state();
        assert!(
            after.poses[0].x - before.poses[0].x > 0.02,
            "{:?}",
            after.poses[0]
        );
        assert_eq!(w.totals().pushes, 0);
        assert_eq!(w.totals().transit_bumps, 1);
        // it stops before a waypoint off the table
        let at = w.pusher_pose();
        let len = w.slide_path(&[Pose2::new(-0.05, -0.35, 0.0), Pose2::new(0.7, -0.35, 0.0)]);
        assert!((len - 0.25).abs() < 1e-9, "{len}");
        assert!(w.pusher_pose().position().dist(Vec2::new(at.x, -0.35)) < 1e-9);
        assert_eq!(w.slide_path(&[Pose2::new(f64::NAN, 0.0, 0.0)]), 0.0);
    }

    #[test]
    fn episodes_are_seeded() {
        let task = Task::load("test/sort-4", Some(0)).unwrap();
        let mut a = ExecutionWorld::new(&task, &task.initial, WorldParams::default(), 5);
        let mut b = ExecutionWorld::new(&task, &task.initial, WorldParams::default(), 5);
        let c = ExecutionWorld::new(&task, &task.initial, WorldParams::default(), 6);
        assert_eq!(a.materials(), b.materials());
        assert_ne!(a.materials(), c.materials());
        assert_eq!(a.observe(), b.observe());
        let o = a.observe();
        let err = o.poses[0].position().dist(task.initial.poses[0].position());
        assert!(err > 0.0 && err < 0.02, "noise {err}");
    }
}

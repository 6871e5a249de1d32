//! The robot-in-the-loop planning model (paper 002 Eq. 1): the same physics as Π, but the
//! actuator is the pusher, not an object. An action is a robot push — the pusher is lowered
//! at a start pose and follows a path on the table — and every object reacts through contact.
//! This is the model the robot-centric planners (kdRRF, ILS, MCTS, NRS's PUSH) search in.
//!
//! Branching is exact as in Π: each rollout builds a fresh world from the stored state.

use crate::world::{
    apply_table_friction, read_poses, shared_shape_of_pusher, to_pose, PhysicsParams,
    RapierObjectModel, Recording, TABLE_GRAVITY,
};
use corral_core::math::{wrap_angle, Pose2};
use corral_core::plan::RobotPush;
use corral_core::scene::{Obstacle, Pusher, Shape, State};
use corral_core::task::Task;
use rapier2d::prelude::*;
use serde::{Deserialize, Serialize};

/// The arrangement in `world`: bodies that never woke up (nothing touched them) keep their
/// exact start pose instead of its f32 round trip, so an untouched object is bit-identical to
/// the input, as on the contact-free shortcut.
fn read_touched(world: &PhysicsWorld, handles: &[RigidBodyHandle], start: &State) -> State {
    let mut s = read_poses(world, handles, start);
    for (k, h) in handles.iter().enumerate() {
        if world.bodies.get(*h).is_some_and(|b| b.is_sleeping()) {
            s.poses[k] = start.poses[k];
        }
    }
    s
}

/// How a push rollout ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PushEnd {
    /// The push was executed and the scene came to rest with every object valid.
    Completed,
    /// An object left the workspace (Eq. 3e); the rollout stopped there.
    OutOfBounds,
    /// The pusher cannot be lowered at the start pose: it overlaps an object or an obstacle,
    /// or it is off the table or outside the task's `reachable` rectangle. Nothing moved.
    BlockedStart,
    /// The path is not a usable push (empty, non-finite, or leaving the table or the task's
    /// `reachable` rectangle). Nothing moved.
    InvalidPath,
}

/// The outcome of one simulated robot push.
#[derive(Debug, Clone, PartialEq)]
pub struct PushRollout {
    /// Arrangement at the end (the start arrangement unless the push ran).
    pub state: State,
    /// How it ended.
    pub end: PushEnd,
    /// Physics steps taken.
    pub steps: u32,
    /// Per object: whether it moved (more than 1 mm or 1°).
    pub moved: Vec<bool>,
    /// Pusher path length on the table (m).
    pub travel_m: f64,
}

impl PushRollout {
    /// Whether the push ran and left every object valid.
    pub fn valid(&self) -> bool {
        self.end == PushEnd::Completed
    }

    /// Whether the pusher touched (moved) any object.
    pub fn touched_any(&self) -> bool {
        self.moved.iter().any(|m| *m)
    }
}

/// The robot-in-the-loop transition function: `s' = f(s, u)` for a robot push `u`.
pub trait RobotCentricModel: Send + Sync {
    /// Simulates `push` from arrangement `start`.
    fn simulate_push(
        &self,
        start: &State,
        push: &RobotPush,
        record: Option<&mut Recording>,
    ) -> PushRollout;
}

/// The robot-in-the-loop model on rapier2d: Π's objects, table friction and validity rule,
/// with the task's pusher as a kinematic body driven at `drive_speed` along the push path.
pub struct RapierPushModel {
    objects: RapierObjectModel,
    shapes: Vec<Shape>,
    obstacles: Vec<Obstacle>,
    pusher: Pusher,
    pusher_shape: SharedShape,
    /// Pusher friction coefficient against objects.
    pusher_friction: f32,
    /// Where the pusher's centre may be: the table ∩ the task's `reachable` rectangle.
    table_min: [f64; 2],
    table_max: [f64; 2],
}

/// Motions below these count as "not moved" (m, rad).
const MOVED_TOLERANCE_M: f64 = 1e-3;
const MOVED_TOLERANCE_RAD: f64 = 1.0_f64.to_radians();

impl RapierPushModel {
    /// Builds the model for a task (its objects, obstacles, workspace and pusher).
    pub fn new(task: &Task, params: PhysicsParams) -> Self {
        Self {
            objects: RapierObjectModel::new(task, params),
            shapes: task.objects.iter().map(|o| o.shape.clone()).collect(),
            obstacles: task.obstacles.clone(),
            pusher: task.pusher,
            pusher_shape: shared_shape_of_pusher(&task.pusher),
            pusher_friction: 0.3,
            table_min: [
                task.workspace
                    .min
                    .x
                    .max(task.reachable.map_or(f64::MIN, |r| r.0.x)),
                task.workspace
                    .min
                    .y
                    .max(task.reachable.map_or(f64::MIN, |r| r.0.y)),
            ],
            table_max: [
                task.workspace
                    .max
                    .x
                    .min(task.reachable.map_or(f64::MAX, |r| r.1.x)),
                task.workspace
                    .max
                    .y
                    .min(task.reachable.map_or(f64::MAX, |r| r.1.y)),
            ],
        }
    }

    /// The physics parameters (shared with Π).
    pub fn params(&self) -> &PhysicsParams {
        self.objects.params()
    }

    fn on_table(&self, p: &Pose2) -> bool {
        p.x >= self.table_min[0]
            && p.x <= self.table_max[0]
            && p.y >= self.table_min[1]
            && p.y <= self.table_max[1]
    }

    fn unchanged(&self, start: &State, end: PushEnd) -> PushRollout {
        PushRollout {
            state: start.clone(),
            end,
            steps: 0,
            moved: vec![false; start.len()],
            travel_m: 0.0,
        }
    }

    fn moved(start: &State, end: &State) -> Vec<bool> {
        start
            .moved(end, MOVED_TOLERANCE_M, MOVED_TOLERANCE_RAD)
            .collect()
    }

    /// Whether the pusher's swept footprint stays clear of every object (then nothing moves).
    fn contact_free(&self, start: &State, push: &RobotPush) -> bool {
        const SKIN: f64 = 0.002;
        let rp = self.pusher_radius();
        let mut a = push.start.position();
        for wp in &push.path {
            let b = wp.position();
            for (j, q) in start.poses.iter().enumerate() {
                if corral_core::geometry::point_segment_distance(q.position(), a, b)
                    <= rp + self.objects.radius(j) + SKIN
                {
                    return false;
                }
            }
            a = b;
        }
        true
    }

    /// Whether the pusher cannot be lowered at `pose`: its footprint overlaps an object or an
    /// obstacle (as the execution world's `lower` decides).
    pub fn blocked(&self, start: &State, pose: &Pose2) -> bool {
        self.pusher.parts(pose).iter().any(|foot| {
            self.shapes
                .iter()
                .zip(&start.poses)
                .any(|(sh, p)| sh.overlaps_convex(p, foot, 0.0))
                || self
                    .obstacles
                    .iter()
                    .any(|ob| ob.convex().overlaps(foot, 0.0))
        })
    }

    fn pusher_radius(&self) -> f64 {
        self.pusher.reach()
    }
}

impl RobotCentricModel for RapierPushModel {
    fn simulate_push(
        &self,
        start: &State,
        push: &RobotPush,
        mut record: Option<&mut Recording>,
    ) -> PushRollout {
        let p = self.objects.params().clone();
        if push.path.is_empty()
            || !push.start.is_finite()
            || push
                .path
                .iter()
                .any(|w| !w.is_finite() || !self.on_table(w))
        {
            return self.unchanged(start, PushEnd::InvalidPath);
        }
        if !self.on_table(&push.start) || self.blocked(start, &push.start) {
            return self.unchanged(start, PushEnd::BlockedStart);
        }
        let travel: f64 = std::iter::once(&push.start)
            .chain(&push.path)
            .collect::<Vec<_>>()
            .windows(2)
            .map(|w| w[0].position().dist(w[1].position()))
            .sum();
        if record.is_none() && self.objects.has_no_obstacles() && self.contact_free(start, push) {
            return PushRollout {
                travel_m: travel,
                ..self.unchanged(start, PushEnd::Completed)
            };
        }
        let required = self.objects.required_margins(start);
        let (mut world, handles) = self.objects.build_all_dynamic(start);
        let pusher_body = world
            .insert_body(RigidBodyBuilder::kinematic_position_based().pose(to_pose(&push.start)));
        world.insert_collider(
            ColliderBuilder::new(self.pusher_shape.clone()).friction(self.pusher_friction),
            Some(pusher_body),
        );
        let finish = |world: &PhysicsWorld, end: PushEnd, steps: u32| {
            let state = read_touched(world, &handles, start);
            PushRollout {
                moved: Self::moved(start, &state),
                state,
                end,
                steps,
                travel_m: travel,
            }
        };
        let dv = p.table_friction * TABLE_GRAVITY * p.dt;
        let mut steps = 0u32;
        let out_of_bounds = |world: &PhysicsWorld| -> bool {
            handles.iter().enumerate().any(|(k, h)| {
                world.bodies.get(*h).is_some_and(|b| {
                    let t = b.translation();
                    self.objects.margin_of(t.x as f64, t.y as f64) < required[k]
                })
            })
        };
        let mut advance = |world: &mut PhysicsWorld, record: &mut Option<&mut Recording>| {
            world.step();
            for (i, h) in handles.iter().enumerate() {
                if let Some(b) = world.bodies.get_mut(*h) {
                    apply_table_friction(b, dv, self.objects.spin_factor(i));
                }
            }
            steps += 1;
            if let Some(r) = record.as_deref_mut() {
                if r.every > 0 && steps.is_multiple_of(r.every) {
                    r.frames.push(read_touched(world, &handles, start));
                }
            }
            out_of_bounds(world)
        };
        let mut current = push.start;
        for wp in &push.path {
            let dpos = wp.position() - current.position();
            let dth = wrap_angle(wp.theta - current.theta);
            let t = (dpos.norm() / p.drive_speed).max(dth.abs() / p.drive_angular_speed);
            let n = ((t / p.dt).ceil() as u32).max(1);
            for k in 1..=n {
                let s = k as f64 / n as f64;
                let q = Pose2::from_parts(current.position() + dpos * s, current.theta + dth * s);
                if let Some(b) = world.bodies.get_mut(pusher_body) {
                    b.set_next_kinematic_position(to_pose(&q));
                }
                if advance(&mut world, &mut record) {
                    return finish(&world, PushEnd::OutOfBounds, steps);
                }
            }
            current = Pose2::from_parts(wp.position(), current.theta + dth);
        }
        let rest2 = (p.rest_speed * p.rest_speed) as f32;
        for _ in 0..p.max_settle_steps {
            let moving = handles.iter().any(|h| {
                world
                    .bodies
                    .get(*h)
                    .is_some_and(|b| !b.is_sleeping() && b.linvel().length_squared() > rest2)
            });
            if !moving {
                break;
            }
            if advance(&mut world, &mut record) {
                return finish(&world, PushEnd::OutOfBounds, steps);
            }
        }
        if let Some(r) = record {
            if r.every > 0 {
                r.frames.push(read_touched(&world, &handles, start));
            }
        }
        finish(&world, PushEnd::Completed, steps)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use corral_core::task::TaskSpec;

    /// Two 4 cm cubes on a 50 cm table (inner 40 cm), a 1 cm disk pusher.
    fn task() -> Task {
        let toml = r#"
            name = "two"
            [workspace]
            size = [0.5, 0.5]
            out_of_bounds = 0.05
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
            pose = [0.1, 0.1, 0.0]
            [[goal.regions]]
            class = "a"
            circles = [{ center = [0.15, 0.0], radius = 0.05 }]
        "#;
        TaskSpec::from_toml(toml, "inline")
            .unwrap()
            .validate(None)
            .unwrap()
    }

    fn push(from: (f64, f64), to: (f64, f64)) -> RobotPush {
        RobotPush {
            object: None,
            start: Pose2::new(from.0, from.1, 0.0),
            path: vec![Pose2::new(to.0, to.1, 0.0)],
        }
    }

    #[test]
    fn a_push_moves_the_touched_cube_along_the_push() {
        let t = task();
        let m = RapierPushModel::new(&t, PhysicsParams::default());
        // pusher starts 1 cm behind cube 0's left face, pushes 10 cm along +x
        let r = m.simulate_push(&t.initial, &push((-0.135, 0.0), (-0.035, 0.0)), None);
        assert_eq!(r.end, PushEnd::Completed);
        assert_eq!(r.moved, vec![true, false]);
        let p = r.state.poses[0];
        // the cube's face ends near the pusher's front (contact after 2.5 cm of travel); some
        // sliding after the pusher stops is allowed, no sideways drift for a centred push
        assert!(p.x > -0.04 && p.x < -0.0, "x = {}", p.x);
        assert!(p.y.abs() < 0.005, "y = {}", p.y);
        assert_eq!(r.state.poses[1], t.initial.poses[1]);
        assert!((r.travel_m - 0.1).abs() < 1e-12);
        assert!(r.steps > 0);
    }

    #[test]
    fn a_push_that_misses_everything_changes_nothing_with_or_without_physics() {
        let t = task();
        let m = RapierPushModel::new(&t, PhysicsParams::default());
        let u = push((-0.15, -0.15), (0.15, -0.15));
        let fast = m.simulate_push(&t.initial, &u, None);
        assert_eq!(fast.end, PushEnd::Completed);
        assert_eq!(fast.steps, 0, "contact-free shortcut");
        assert!(!fast.touched_any());
        // recording forces the stepped world: the same outcome
        let mut rec = Recording {
            every: 1,
            frames: Vec::new(),
        };
        let stepped = m.simulate_push(&t.initial, &u, Some(&mut rec));
        assert!(stepped.steps > 0 && !rec.frames.is_empty());
        assert_eq!(stepped.state, fast.state);
        assert_eq!(stepped.moved, fast.moved);
    }

    #[test]
    fn the_pusher_cannot_start_on_an_object_or_off_the_table() {
        let t = task();
        let m = RapierPushModel::new(&t, PhysicsParams::default());
        let on_cube = m.simulate_push(&t.initial, &push((-0.1, 0.0), (0.0, 0.0)), None);
        assert_eq!(on_cube.end, PushEnd::BlockedStart);
        assert_eq!(on_cube.state, t.initial);
        let off = m.simulate_push(&t.initial, &push((-0.3, 0.0), (-0.2, 0.0)), None);
        assert_eq!(off.end, PushEnd::BlockedStart);
        for bad in [
            RobotPush {
                object: None,
                start: Pose2::new(-0.15, 0.0, 0.0),
                path: vec![],
            },
            push((-0.15, 0.0), (f64::NAN, 0.0)),
            push((-0.15, 0.0), (9.0, 0.0)),
        ] {
            let r = m.simulate_push(&t.initial, &bad, None);
            assert_eq!(r.end, PushEnd::InvalidPath, "{bad:?}");
            assert_eq!(r.state, t.initial);
        }
    }

    #[test]
    fn pushes_outside_the_reachable_region_are_invalid() {
        let mut spec = task().spec;
        spec.reachable = Some([[-0.2, -0.1], [0.2, 0.1]]);
        let t = spec.validate(None).unwrap();
        let m = RapierPushModel::new(&t, PhysicsParams::default());
        // inside: as before
        let ok = m.simulate_push(&t.initial, &push((-0.135, 0.0), (-0.035, 0.0)), None);
        assert_eq!(ok.end, PushEnd::Completed);
        assert!(ok.moved[0]);
        // starting on the table but outside `reachable`
        let r = m.simulate_push(&t.initial, &push((-0.135, -0.15), (-0.035, 0.0)), None);
        assert_eq!(r.end, PushEnd::BlockedStart);
        assert_eq!(r.state, t.initial);
        // a path that leaves it
        let r = m.simulate_push(&t.initial, &push((-0.135, 0.0), (-0.135, 0.15)), None);
        assert_eq!(r.end, PushEnd::InvalidPath);
        assert_eq!(r.state, t.initial);
        // without `reachable` the same path is fine
        let free = RapierPushModel::new(&task(), PhysicsParams::default());
        let r = free.simulate_push(&t.initial, &push((-0.135, 0.0), (-0.135, 0.15)), None);
        assert_eq!(r.end, PushEnd::Completed);
    }

    #[test]
    fn pushing_a_cube_out_of_the_workspace_is_invalid() {
        let t = task();
        let m = RapierPushModel::new(&t, PhysicsParams::default());
        // cube 1 at (0.1, 0.1), inner workspace to 0.2: push it 20 cm toward +y
        let r = m.simulate_push(&t.initial, &push((0.1, 0.065), (0.1, 0.245)), None);
        assert_eq!(r.end, PushEnd::OutOfBounds);
        assert!(!r.valid());
        assert!(r.moved[1]);
    }

    #[test]
    fn push_rollouts_are_bit_identical_across_instances_and_threads() {
        let t = task();
        let u = RobotPush {
            object: None,
            start: Pose2::new(-0.135, 0.01, 0.0),
            path: vec![Pose2::new(-0.06, 0.02, 0.0), Pose2::new(0.0, 0.06, 0.0)],
        };
        let a =
            RapierPushModel::new(&t, PhysicsParams::default()).simulate_push(&t.initial, &u, None);
        let (t2, u2) = (t.clone(), u.clone());
        let b = std::thread::spawn(move || {
            RapierPushModel::new(&t2, PhysicsParams::default()).simulate_push(
                &t2.initial,
                &u2,
                None,
            )
        })
        .join()
        .unwrap();
        assert_eq!(a, b);
        assert!(a.moved[0]);
    }
}

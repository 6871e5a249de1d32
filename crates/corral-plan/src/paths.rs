//! Geometric path planners of paper 000 (Song and Boularias): the RRT* path of an object's
//! footprint that NRS's PUSH pushes it along (Alg. 6 line 8), and the end-effector's
//! collision-free planar TRANSIT (Sec. III).
//!
//! * [`object_path`] — RRT* (Karaman and Frazzoli, \[11\] in paper 000) over the object's
//!   position, its heading interpolated from start to goal. It avoids static obstacles and
//!   the objects already placed, keeps the object inside the workspace, and keeps room for
//!   the end-effector behind it; other movable objects are not obstacles (pushing them is
//!   allowed and simulated). The straight segment is tried first (RRT*'s optimum in free
//!   space), and a found path is shortened by shortcuts before it is resampled into the
//!   small horizons of Alg. 6.
//! * [`transit_path`] — an A* search on a grid over the end-effector's reachable table, its
//!   footprint's bounding disk clear of every object and obstacle, followed by line-of-sight
//!   smoothing; it backs out of contact first and approaches the docking pose straight along
//!   the push direction.

use corral_core::geometry::Convex;
use corral_core::math::{symmetric_angle_diff, wrap_angle, Pose2, Vec2};
use corral_core::planner::Budget;
use corral_core::rng::Rng;
use corral_core::scene::State;
use corral_core::task::Task;
use rand::Rng as _;
use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};

/// Parameters of [`object_path`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RrtStarParams {
    /// Samples drawn at most.
    pub iterations: usize,
    /// Steering step (m).
    pub step: f64,
    /// Probability that a sample is the goal.
    pub goal_bias: f64,
    /// Rewiring radius (m).
    pub rewire_radius: f64,
    /// Spacing of collision checks along a segment (m).
    pub resolution: f64,
    /// Clearance kept from obstacles and placed objects (m).
    pub clearance: f64,
    /// Try the straight path and the staged ones before sampling.
    pub direct_first: bool,
}

impl Default for RrtStarParams {
    fn default() -> Self {
        Self {
            iterations: 600,
            step: 0.08,
            goal_bias: 0.1,
            rewire_radius: 0.2,
            resolution: 0.01,
            clearance: 0.003,
            direct_first: true,
        }
    }
}

/// What a moving footprint must avoid: the task's static obstacles and the objects in
/// `blockers` at their poses in `state`.
#[derive(Debug, Clone, Copy)]
pub struct Blockers<'a> {
    /// The task.
    pub task: &'a Task,
    /// The arrangement.
    pub state: &'a State,
    /// Objects that are obstacles (placed objects for an object path; every object for a
    /// transit).
    pub objects: &'a [usize],
}

/// The footprints of a [`Blockers`]' obstacles and objects where they are ([`Blockers::parts`]).
pub(crate) struct BlockerParts {
    obstacles: Vec<Convex>,
    /// Per object of the task: its world footprint if it is a blocker, else empty.
    objects: Vec<Vec<Convex>>,
}

impl Blockers<'_> {
    /// Whether a convex part comes closer than `clearance` to an obstacle or a blocker
    /// (for `clearance <= 0`: overlaps one by more than `-clearance`).
    fn part_hits(&self, part: &Convex, clearance: f64, skip: Option<usize>) -> bool {
        self.part_hits_with(part, &|_| clearance, skip)
    }

    /// The footprints of the obstacles and blockers, for [`Self::part_hits_among`]: a path
    /// check tests many poses against the same blockers.
    pub(crate) fn parts(&self) -> BlockerParts {
        let t = self.task;
        let mut objects = vec![Vec::new(); t.len()];
        for &j in self.objects {
            objects[j] = t.objects[j].shape.world_parts(&self.state.poses[j]);
        }
        BlockerParts {
            obstacles: t.obstacles.iter().map(|ob| ob.convex()).collect(),
            objects,
        }
    }

    /// [`Self::part_hits`] with a clearance per blocker (`usize::MAX` for obstacles).
    fn part_hits_with(
        &self,
        part: &Convex,
        clearance: &dyn Fn(usize) -> f64,
        skip: Option<usize>,
    ) -> bool {
        self.part_hits_among(part, clearance, skip, None)
    }

    /// [`Self::part_hits_with`], with the footprints of [`Self::parts`] where given (the
    /// same answer, without placing each blocker's footprint again).
    fn part_hits_among(
        &self,
        part: &Convex,
        clearance: &dyn Fn(usize) -> f64,
        skip: Option<usize>,
        parts: Option<&BlockerParts>,
    ) -> bool {
        let t = self.task;
        // `distance` is 0 for touching and overlapping parts alike, so a clearance of zero
        // or less asks for an overlap deeper than −clearance instead
        let hits = |q: &Convex, c: f64| {
            if c > 0.0 {
                q.distance(part) < c
            } else {
                q.overlaps(part, -c)
            }
        };
        // broad phase: a blocker whose bounds stay farther than the clearance from the
        // part's bounds cannot hit it (the exact test only runs near the part)
        let (lo, hi) = part.aabb();
        let gap_to_box = |a: Vec2, b: Vec2| {
            let dx = (a.x - hi.x).max(lo.x - b.x).max(0.0);
            let dy = (a.y - hi.y).max(lo.y - b.y).max(0.0);
            (dx * dx + dy * dy).sqrt()
        };
        let near_obstacle = |ob: &corral_core::scene::Obstacle, c: f64| {
            let mut a = Vec2::new(f64::INFINITY, f64::INFINITY);
            let mut b = Vec2::new(f64::NEG_INFINITY, f64::NEG_INFINITY);
            for v in &ob.polygon {
                a = Vec2::new(a.x.min(v.x), a.y.min(v.y));
                b = Vec2::new(b.x.max(v.x), b.y.max(v.y));
            }
            gap_to_box(a, b) <= c.max(0.0)
        };
        t.obstacles.iter().enumerate().any(|(k, ob)| {
            let c = clearance(usize::MAX);
            near_obstacle(ob, c)
                && match parts {
                    Some(pp) => hits(&pp.obstacles[k], c),
                    None => hits(&ob.convex(), c),
                }
        }) || self.objects.iter().any(|&j| {
            Some(j) != skip && {
                let p = &self.state.poses[j];
                let c = clearance(j);
                let r = t.objects[j].shape.bounding_radius();
                let centre = p.position();
                let far = gap_to_box(centre, centre) > r + c.max(0.0);
                !far && match parts {
                    Some(pp) => pp.objects[j].iter().any(|q| hits(q, c)),
                    None => t.objects[j].shape.world_parts(p).iter().any(|q| hits(q, c)),
                }
            }
        })
    }

    /// The blockers object `i` touches (within 5 mm) where it is in `state`: a chain's rear
    /// object starts in contact with the front one, and may slide along it.
    pub fn touching(&self, i: usize) -> Vec<usize> {
        let t = self.task;
        let parts = t.objects[i].shape.world_parts(&self.state.poses[i]);
        self.objects
            .iter()
            .copied()
            .filter(|&j| {
                j != i
                    && t.objects[j]
                        .shape
                        .world_parts(&self.state.poses[j])
                        .iter()
                        .any(|q| parts.iter().any(|p| q.distance(p) < 0.005))
            })
            .collect()
    }

    /// Whether object `i`'s footprint at `pose` is inside the workspace and clear.
    pub fn object_free(&self, i: usize, pose: &Pose2, clearance: f64) -> bool {
        let t = self.task;
        if !t.workspace.contains(pose.position()) {
            return false;
        }
        t.objects[i]
            .shape
            .world_parts(pose)
            .iter()
            .all(|part| !self.part_hits(part, clearance, Some(i)))
    }

    /// Whether the end-effector's footprint at `pose` may be there and is clear.
    pub fn pusher_free(&self, pose: &Pose2, clearance: f64) -> bool {
        let t = self.task;
        t.pusher_may_be_at(pose.position())
            && t.pusher
                .parts(pose)
                .iter()
                .all(|part| !self.part_hits(part, clearance, None))
    }

    /// Smallest distance from a point to an obstacle or blocker.
    fn point_clearance(&self, p: Vec2) -> f64 {
        let t = self.task;
        let mut d = f64::INFINITY;
        for ob in &t.obstacles {
            d = d.min(ob.convex().distance_to_point(p));
        }
        for &j in self.objects {
            d = d.min(
                t.objects[j]
                    .shape
                    .distance_to_point(&self.state.poses[j], p),
            );
        }
        d
    }
}

/// Whether the end-effector at `pose` may be there and stays clear of the task's static
/// obstacles (within the resting-contact tolerance): the guard on every policy action, since
/// the end-effector passes through walls in the physics and an arm does not.
pub fn pusher_clear_of_obstacles(task: &Task, pose: &Pose2) -> bool {
    task.pusher_may_be_at(pose.position())
        && task.pusher.parts(pose).iter().all(|part| {
            task.obstacles
                .iter()
                .all(|ob| !ob.convex().overlaps(part, -CONTACT))
        })
}

/// The four axes of `pose`'s body frame, +x, −x, +y, −y: the outward normals of a box's
/// faces.
pub(crate) fn body_axes(pose: &Pose2) -> [Vec2; 4] {
    let x = Vec2::from_angle(pose.theta);
    [x, -x, x.perp(), -x.perp()]
}

/// The axis of `pose`'s body frame (±x or ±y) closest to `dir`: the normal of the face
/// a push along `dir` presses on.
pub(crate) fn chain_axis(pose: &Pose2, dir: Vec2) -> Vec2 {
    body_axes(pose)
        .into_iter()
        .max_by(|a, b| a.dot(dir).total_cmp(&b.dot(dir)))
        .unwrap_or(dir)
}

/// How far the end-effector's centre stays behind the rear object's centre when pushing
/// along `dir` (m): the object's extent along the push plus the pusher's half depth and a
/// small gap.
pub fn dock_offset(task: &Task, i: usize, pose: &Pose2, dir: Vec2) -> f64 {
    extent_behind(task, i, pose, dir) + task.pusher.depth() + 0.004
}

/// How far from an axis a push may head and still count as one along it, for
/// [`reach_slack`] (rad): 75°, so that each push moves the object at least
/// cos 75° ≈ 0.26 of its length that way. An object near the reach's edge can be worked
/// back by pushes at a slant; only one that no slanted push moves back is stranded.
const STRAND_ANGLE: f64 = 75.0 * std::f64::consts::PI / 180.0;

/// How much room the fence has to work object `i` at `pose` back toward `goal` (within
/// `tolerance`), m: along each world axis on which the goal lies farther than `tolerance`,
/// the pushes with a component that way (heading within 75° of it) dock the fence behind
/// the object; the room along that axis is the best of them, how far the fence is inside
/// the task's reachable region (negative: outside it; `−∞` where the fence leaves the
/// workspace's outer band, [`Task::pusher_may_be_at`]), and the result is the least room
/// over the axes (`+∞` where the goal lies within `tolerance` on both, or the task has no
/// reachable region and every axis has a fence in the band). The reachable region is a box,
/// so an object beyond its edge on one axis, with its goal back across it, has no room
/// whatever its other coordinate. Static obstacles are not checked: this is about reach.
/// NRS refuses a push that leaves a loose object without room (or, with `strand_margin`,
/// with less than that and less than it had); the closed loop's strand watch stops a push
/// that carries one toward the edge (`ExecParams::strand_watch` in `corral-exec`).
///
/// ```
/// use corral_core::{Pose2, Task, Vec2};
/// use corral_plan::paths::reach_slack;
/// let task = Task::load("nrs/tabletop-2", Some(1)).unwrap();
/// let goal = Vec2::new(0.3025, 0.0);
/// // the fence's centre may not pass x = 0.42 m: beyond the far column nothing pushes back
/// assert!(reach_slack(&task, 0, &Pose2::new(0.1, 0.0, 0.0), goal, 0.01) > 0.2);
/// assert!(reach_slack(&task, 0, &Pose2::new(0.45, 0.0, 0.0), goal, 0.01) < 0.0);
/// // at 0.39 m pushes at a slant still work it back, with under 2 cm to spare
/// let slack = reach_slack(&task, 0, &Pose2::new(0.39, 0.0, 0.0), goal, 0.01);
/// assert!(slack > 0.0 && slack < 0.02, "{slack}");
/// ```
pub fn reach_slack(task: &Task, i: usize, pose: &Pose2, goal: Vec2, tolerance: f64) -> f64 {
    let to = goal - pose.position();
    let steps = [0.0, -1.0 / 3.0, 1.0 / 3.0, -2.0 / 3.0, 2.0 / 3.0, -1.0, 1.0];
    [Vec2::new(1.0, 0.0), Vec2::new(0.0, 1.0)]
        .into_iter()
        .map(|e| e * to.dot(e))
        .filter(|need| need.norm() > tolerance)
        .map(|need| {
            let base = need.angle();
            steps
                .iter()
                .map(|k| {
                    let u = Vec2::from_angle(base + k * STRAND_ANGLE);
                    let fence = pose.position() - u * dock_offset(task, i, pose, u);
                    if !task.workspace.contains_outer(fence) {
                        return f64::NEG_INFINITY;
                    }
                    task.reachable.map_or(f64::INFINITY, |(lo, hi)| {
                        (fence.x - lo.x)
                            .min(hi.x - fence.x)
                            .min(fence.y - lo.y)
                            .min(hi.y - fence.y)
                    })
                })
                .fold(f64::NEG_INFINITY, f64::max)
        })
        .fold(f64::INFINITY, f64::min)
}

/// How far object `i`'s footprint at `pose` reaches behind its centre, against `dir` (m).
pub fn extent_behind(task: &Task, i: usize, pose: &Pose2, dir: Vec2) -> f64 {
    let mut pts = Vec::new();
    task.objects[i].shape.hull_points(pose, &mut pts);
    let c = pose.position();
    pts.iter()
        .map(|q| -(*q - c).dot(dir))
        .fold(0.0f64, f64::max)
}

/// The fence pose behind an object at `q` for a push along `u`: `off` behind its centre
/// ([`dock_offset`]), slid `lateral` along the fence, facing `u`.
pub(crate) fn fence_behind(q: &Pose2, u: Vec2, off: f64, lateral: f64) -> Pose2 {
    Pose2::from_parts(q.position() - u * off + u.perp() * lateral, u.angle())
}

/// The heading of `theta` closest to `reference` among the shape's symmetric equivalents.
pub fn nearest_equivalent(theta: f64, reference: f64, symmetry: u32) -> f64 {
    // symmetric_angle_diff(a, b) is b − a reduced by the symmetry
    reference - symmetric_angle_diff(theta, reference, symmetry)
}

/// Within this distance of where it starts, an object may touch what it leaves (a chain's
/// rear object starts in contact with the front one) (m).
const LEAVING: f64 = 0.02;
/// Overlap tolerated where contact is allowed (m): the physics leaves resting contacts a few
/// millimetres deep.
pub(crate) const CONTACT: f64 = -0.004;
/// Within this distance of its goal, an object's path must leave room for the fence right
/// behind its centre: the policy docks centred, and a slot against a wall or between placed
/// neighbours cannot be entered with the fence off to one side (m).
const APPROACH: f64 = 0.06;
/// The fence's lateral offsets behind the object that must all be free on the approach.
pub(crate) const APPROACH_LATERAL: [f64; 3] = [0.0, -0.01, 0.01];
/// How far before its goal a staged path turns onto the goal's own body axis (m).
const STAGE: f64 = 0.1;

#[allow(clippy::too_many_arguments)]
fn segment_free(
    b: &Blockers<'_>,
    i: usize,
    a: &Pose2,
    z: &Pose2,
    p: &RrtStarParams,
    with_pusher: bool,
    goal: Vec2,
    touching: &[usize],
    parts: &BlockerParts,
) -> bool {
    let d = a.position().dist(z.position());
    let n = ((d / p.resolution).ceil() as usize).max(1);
    let dir = (z.position() - a.position()).normalized();
    let origin = b.state.poses[i].position();
    for k in 0..=n {
        let s = k as f64 / n as f64;
        let q = Pose2::from_parts(
            a.position().lerp(z.position(), s),
            a.theta + wrap_angle(z.theta - a.theta) * s,
        );
        // resting contacts in the physics leave a few millimetres of overlap: near its start,
        // and along what it touches there, the object may slide in contact
        // the same near the goal: packed goal slots sit millimetres apart, and a placed
        // neighbour may be turned within its tolerance
        let leaving = q.position().dist(origin) < LEAVING || q.position().dist(goal) < LEAVING;
        let clearance = |j: usize| {
            if leaving || touching.contains(&j) {
                CONTACT
            } else {
                p.clearance
            }
        };
        if !b.task.workspace.contains(q.position())
            || b.task.objects[i]
                .shape
                .world_parts(&q)
                .iter()
                .any(|part| b.part_hits_among(part, &clearance, Some(i), Some(parts)))
        {
            return false;
        }
        if with_pusher && d > 1e-9 {
            let ee_clear = |j: usize| {
                if leaving || touching.contains(&j) {
                    CONTACT
                } else {
                    0.0
                }
            };
            // the fence faces along the push, or flush on the object's face nearest it (a
            // short correction beside a wall, where the fence turned along the push would
            // reach into the wall)
            let fits_heading = |u: Vec2, off: f64, lat: f64| {
                let ee = fence_behind(&q, u, off, lat);
                b.task.pusher_may_be_at(ee.position())
                    && !b
                        .task
                        .pusher
                        .parts(&ee)
                        .iter()
                        .any(|part| b.part_hits_among(part, &ee_clear, None, Some(parts)))
            };
            let face = chain_axis(&q, dir);
            // the fence's offsets behind the object at the two headings, once per sample
            let off_dir = dock_offset(b.task, i, &q, dir);
            let off_face = std::cell::OnceCell::new();
            let fits = |lat: &f64| {
                fits_heading(dir, off_dir, *lat)
                    || (face.dot(dir) < 1.0 - 1e-9
                        && fits_heading(
                            face,
                            *off_face.get_or_init(|| dock_offset(b.task, i, &q, face)),
                            *lat,
                        ))
            };
            // the fence may sit off-centre behind the object (the policy's contact grid
            // spans ±3 cm); on the approach to the goal it must fit wherever the policy's
            // corrections may put it, far from it somewhere
            // (a correction that starts within `LEAVING` of the goal has no approach)
            let approaching =
                q.position().dist(goal) < APPROACH && q.position().dist(origin) >= LEAVING;
            let room = if approaching {
                APPROACH_LATERAL.iter().all(fits)
            } else {
                [0.0, -0.02, 0.02, -0.03, 0.03].iter().any(fits)
            };
            if !room {
                return false;
            }
        }
    }
    true
}

/// An RRT* path of object `i` from its pose in `blockers.state` to `goal`: positions, start
/// first and `goal` last, with headings interpolated by arc length (the equivalent of the
/// goal heading nearest the start's, for symmetric shapes). `None` when no path was found
/// within `params.iterations` samples or the budget.
pub fn object_path(
    blockers: &Blockers<'_>,
    i: usize,
    goal: &Pose2,
    params: &RrtStarParams,
    rng: &mut Rng,
    budget: &Budget,
) -> Option<Vec<Pose2>> {
    let task = blockers.task;
    let start = blockers.state.poses[i];
    let sym = task.objects[i].shape.symmetry;
    let goal = Pose2::from_parts(
        goal.position(),
        nearest_equivalent(goal.theta, start.theta, sym),
    );
    if !blockers.object_free(i, &goal, CONTACT) {
        return None;
    }
    let gp = goal.position();
    // what the object touches where it starts, for every segment's contact allowance
    let touching = blockers.touching(i);
    let parts = blockers.parts();
    let segment_free = |b: &Blockers<'_>, i, a: &Pose2, z: &Pose2, p, w| {
        segment_free(b, i, a, z, p, w, gp, &touching, &parts)
    };
    let interp = |pts: &[Vec2]| -> Vec<Pose2> {
        let total: f64 = pts.windows(2).map(|w| w[0].dist(w[1])).sum();
        let dth = goal.theta - start.theta;
        let mut acc = 0.0;
        let mut out = vec![start];
        for w in pts.windows(2) {
            acc += w[0].dist(w[1]);
            let s = if total > 0.0 { acc / total } else { 1.0 };
            out.push(Pose2::from_parts(w[1], start.theta + dth * s));
        }
        out
    };
    // the straight push is the optimum where it is free
    if params.direct_first && segment_free(blockers, i, &start, &goal, params, true) {
        return Some(vec![start, goal]);
    }
    // a slot against a wall or between placed neighbours is entered along one of the goal's
    // body axes: try the staged paths through a point `STAGE` before the goal on each,
    // the axis nearest the straight push first
    let mut axes = body_axes(&goal);
    let straight = (goal.position() - start.position()).normalized();
    axes.sort_by(|a, b| b.dot(straight).total_cmp(&a.dot(straight)));
    for axis in axes.into_iter().filter(|_| params.direct_first) {
        let pts = [
            start.position(),
            goal.position() - axis * STAGE,
            goal.position(),
        ];
        let path = interp(&pts);
        if path
            .windows(2)
            .all(|w| segment_free(blockers, i, &w[0], &w[1], params, true))
        {
            return Some(path);
        }
    }
    let (lo, hi) = task.workspace.inner();
    let mut nodes: Vec<(Vec2, usize, f64)> = vec![(start.position(), usize::MAX, 0.0)];
    let pose_at = |p: Vec2| -> Pose2 {
        // heading for collision checks: interpolated by the remaining straight distance
        let total = start.position().dist(p) + p.dist(goal.position());
        let s = if total > 0.0 {
            start.position().dist(p) / total
        } else {
            1.0
        };
        Pose2::from_parts(p, start.theta + (goal.theta - start.theta) * s)
    };
    let mut best_goal: Option<(usize, f64)> = None;
    for _ in 0..params.iterations {
        if budget.time_up() {
            break;
        }
        let sample = if rng.random::<f64>() < params.goal_bias {
            goal.position()
        } else {
            Vec2::new(rng.random_range(lo.x..=hi.x), rng.random_range(lo.y..=hi.y))
        };
        let (near, _) = nodes
            .iter()
            .enumerate()
            .map(|(k, n)| (k, n.0.dist2(sample)))
            .min_by(|a, b| a.1.total_cmp(&b.1))?;
        let from = nodes[near].0;
        let d = from.dist(sample);
        if d < 1e-6 {
            continue;
        }
        let new = if d > params.step {
            from + (sample - from) * (params.step / d)
        } else {
            sample
        };
        let new_pose = pose_at(new);
        if !segment_free(blockers, i, &pose_at(from), &new_pose, params, true) {
            continue;
        }
        // choose the parent minimising cost among neighbours, then rewire them
        let neigh: Vec<usize> = nodes
            .iter()
            .enumerate()
            .filter(|(_, n)| n.0.dist(new) <= params.rewire_radius)
            .map(|(k, _)| k)
            .collect();
        let mut parent = near;
        let mut cost = nodes[near].2 + from.dist(new);
        for &k in &neigh {
            let c = nodes[k].2 + nodes[k].0.dist(new);
            if c < cost && segment_free(blockers, i, &pose_at(nodes[k].0), &new_pose, params, true)
            {
                parent = k;
                cost = c;
            }
        }
        let id = nodes.len();
        nodes.push((new, parent, cost));
        for &k in &neigh {
            let c = cost + new.dist(nodes[k].0);
            if c < nodes[k].2
                && segment_free(blockers, i, &new_pose, &pose_at(nodes[k].0), params, true)
            {
                nodes[k].1 = id;
                nodes[k].2 = c;
            }
        }
        if new.dist(goal.position()) <= params.step
            && segment_free(blockers, i, &new_pose, &goal, params, true)
        {
            let c = cost + new.dist(goal.position());
            if best_goal.is_none_or(|(_, b)| c < b) {
                best_goal = Some((id, c));
            }
        }
    }
    let (mut k, _) = best_goal?;
    let mut pts = vec![goal.position()];
    let mut guard = 0;
    while k != usize::MAX && guard <= nodes.len() {
        pts.push(nodes[k].0);
        k = nodes[k].1;
        guard += 1;
    }
    pts.reverse();
    // shortcut: drop every point the segment from an earlier one can skip
    let mut short = vec![pts[0]];
    let mut a = 0;
    while a + 1 < pts.len() {
        let mut z = pts.len() - 1;
        while z > a + 1
            && !segment_free(
                blockers,
                i,
                &pose_at(pts[a]),
                &pose_at(pts[z]),
                params,
                true,
            )
        {
            z -= 1;
        }
        short.push(pts[z]);
        a = z;
    }
    Some(interp(&short))
}

/// Largest curvature of a [`chain_path`] (1/m): a chain of two pushed along tighter turns
/// slides apart.
pub const CHAIN_MAX_CURVATURE: f64 = 4.0;
/// Points a [`chain_path`] is sampled at, per metre (at least 8).
const CHAIN_SAMPLES_PER_M: f64 = 40.0;

/// A path for a chain whose front object `i` is pushed along `axis` (a unit vector in the
/// world, the chain's line from rear to front): a cubic Bézier curve from the front's pose
/// to `goal`, leaving along `axis` and arriving along the goal's body axis that matches it,
/// with the object's heading turning with the curve's tangent. A chain follows a path only
/// when its objects keep their faces across the push: along a straight path whose heading
/// turns, the front object slides off the rear one; along a curve that the chain turns with,
/// it does not.
///
/// `None` when the curve bends more than [`CHAIN_MAX_CURVATURE`], the goal's orientation has
/// no body axis that the chain can arrive along (more than 90° from the start's), or the
/// object, or the fence behind it, collides on the way (as [`object_path`] checks).
pub fn chain_path(
    blockers: &Blockers<'_>,
    i: usize,
    axis: Vec2,
    goal: &Pose2,
) -> Option<Vec<Pose2>> {
    let task = blockers.task;
    let start = blockers.state.poses[i];
    let sym = task.objects[i].shape.symmetry;
    let (p0, p3) = (start.position(), goal.position());
    let d = p0.dist(p3);
    if d < 1e-6 {
        return None;
    }
    // the axis in the front object's frame, and where it points at the goal (a symmetric
    // shape arrives in whichever equivalent heading sends it forward)
    let local = axis.rotated(-start.theta);
    let theta_g = nearest_equivalent(goal.theta, start.theta, sym);
    let period = std::f64::consts::TAU / f64::from(sym.max(1));
    let arrive = (0..sym.max(1))
        .map(|k| theta_g + period * f64::from(k))
        .map(|t| (t, local.rotated(t)))
        .max_by(|a, b| a.1.dot(p3 - p0).total_cmp(&b.1.dot(p3 - p0)))?;
    let (theta_end, u3) = arrive;
    let turn = symmetric_angle_diff(start.theta, theta_end, 1);
    if turn.abs() > FRAC_PI_2 || u3.dot(p3 - p0) <= 0.0 || axis.dot(p3 - p0) <= 0.0 {
        return None;
    }
    let l = d / 3.0;
    let (p1, p2) = (p0 + axis * l, p3 - u3 * l);
    let n = ((d * CHAIN_SAMPLES_PER_M).ceil() as usize).max(8);
    let at = |t: f64| {
        let m = 1.0 - t;
        let pos =
            p0 * (m * m * m) + p1 * (3.0 * m * m * t) + p2 * (3.0 * m * t * t) + p3 * (t * t * t);
        let d1 = (p1 - p0) * (3.0 * m * m) + (p2 - p1) * (6.0 * m * t) + (p3 - p2) * (3.0 * t * t);
        let d2 = (p2 - p1 * 2.0 + p0) * (6.0 * m) + (p3 - p2 * 2.0 + p1) * (6.0 * t);
        (pos, d1, d2)
    };
    let mut path = vec![start];
    let mut theta = start.theta;
    let mut prev_dir = axis;
    for k in 1..=n {
        let t = k as f64 / n as f64;
        let (pos, d1, d2) = at(t);
        let speed = d1.norm();
        if speed < 1e-9 || d1.cross(d2).abs() / (speed * speed * speed) > CHAIN_MAX_CURVATURE {
            return None;
        }
        let dir = d1 / speed;
        theta += prev_dir.cross(dir).atan2(prev_dir.dot(dir));
        prev_dir = dir;
        path.push(Pose2::from_parts(pos, theta));
    }
    // the accumulated heading ends at an equivalent of `theta_end`
    if let Some(last) = path.last_mut() {
        *last = Pose2::from_parts(p3, theta);
    }
    let params = RrtStarParams::default();
    let touching = blockers.touching(i);
    let parts = blockers.parts();
    path.windows(2)
        .all(|w| {
            segment_free(
                blockers, i, &w[0], &w[1], &params, true, p3, &touching, &parts,
            )
        })
        .then_some(path)
}

/// Resamples a path into waypoints about `spacing` apart by arc length (the small horizons
/// of Alg. 6): the start is dropped, the last waypoint is the path's end.
pub fn resample(path: &[Pose2], spacing: f64) -> Vec<Pose2> {
    let mut out = Vec::new();
    for w in path.windows(2) {
        let (a, b) = (w[0], w[1]);
        let d = a.position().dist(b.position());
        let n = ((d / spacing.max(1e-3)).ceil() as usize).max(1);
        for k in 1..=n {
            let s = k as f64 / n as f64;
            out.push(Pose2::from_parts(
                a.position().lerp(b.position(), s),
                a.theta + (b.theta - a.theta) * s,
            ));
        }
    }
    out
}

/// Length of a polyline of poses (m).
pub fn path_length(path: &[Pose2]) -> f64 {
    path.windows(2)
        .map(|w| w[0].position().dist(w[1].position()))
        .sum()
}

/// Parameters of [`transit_path`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TransitParams {
    /// Grid cell size (m).
    pub cell: f64,
    /// Clearance of the footprint's bounding disk from objects and obstacles (m).
    pub clearance: f64,
    /// Longest back-off out of contact, and longest straight approach to a docking pose (m).
    pub max_backoff: f64,
}

impl Default for TransitParams {
    fn default() -> Self {
        Self {
            cell: 0.02,
            clearance: 0.004,
            max_backoff: 0.2,
        }
    }
}

/// The robot's home pose: where the end-effector starts and ends (paper 000's q_I and
/// q_F): the pose nearest the lower-left corner of the region it may be in (on a 1 cm grid,
/// the fence across or along the table or diagonal) whose footprint keeps 3 cm — in a tight
/// bin 2, then 1 cm — from every obstacle (a bin's walls), from the objects where the task
/// starts them and from their goal poses, so the final transit can end there. The lower-left
/// corner itself when nothing is that clear.
///
/// The pose must also open onto the end-effector's free space: it must join, by a straight
/// move, the main connected part of the transit lattice ([`FreeLattice::joins_main`]: the
/// part that docks at the most objects) with the objects where the task starts them, and
/// the main part with the objects at their goals. A
/// pose nearest the corner may be a pocket between two objects and a bin's wall, which the
/// fence fits into and no transit leaves. Where no pose joins both, one that joins the first
/// will do (the end-effector must first leave home).
pub fn home_pose(task: &Task) -> Pose2 {
    let (lo, hi) = task
        .reachable
        .unwrap_or((task.workspace.min, task.workspace.max));
    let all: Vec<usize> = (0..task.len()).collect();
    let b = Blockers {
        task,
        state: &task.initial,
        objects: &all,
    };
    let goals: Vec<Convex> = task
        .goal
        .pose_targets()
        .flat_map(|g| task.objects[g.object].shape.world_parts(&g.pose))
        .collect();
    // the free space where the task starts and where it ends
    let mut at_goals = task.initial.clone();
    for g in task.goal.pose_targets() {
        at_goals.poses[g.object] = g.pose;
    }
    let end = Blockers {
        task,
        state: &at_goals,
        objects: &all,
    };
    let params = TransitParams::default();
    let lattices = [
        FreeLattice::new(&b, params.cell, params.clearance),
        FreeLattice::new(&end, params.cell, params.clearance),
    ];
    let step = 0.01;
    let headings = [0.0, FRAC_PI_2, FRAC_PI_4, 3.0 * FRAC_PI_4];
    let tries: [&[FreeLattice]; 3] = [&lattices, &lattices[..1], &[]];
    for (open, clearance) in tries
        .iter()
        .flat_map(|o| [0.03, 0.02, 0.01].map(|c| (*o, c)))
    {
        // the whole footprint on the table, `clearance` inside the region's edges
        let r = task.pusher.reach() + clearance;
        let corner = Vec2::new(lo.x + r, lo.y + r);
        let (nx, ny) = (
            ((hi.x - lo.x - 2.0 * r) / step).floor().max(0.0) as usize,
            ((hi.y - lo.y - 2.0 * r) / step).floor().max(0.0) as usize,
        );
        let mut best: Option<(f64, Pose2)> = None;
        for i in 0..=nx {
            for j in 0..=ny {
                let p = corner + Vec2::new(i as f64 * step, j as f64 * step);
                let d = p.dist(corner);
                if best.is_some_and(|(bd, _)| bd <= d) {
                    continue;
                }
                let free = headings.iter().map(|&h| Pose2::from_parts(p, h)).find(|q| {
                    b.pusher_free(q, clearance)
                        && task
                            .pusher
                            .parts(q)
                            .iter()
                            .all(|part| goals.iter().all(|g| g.distance(part) >= clearance))
                        && open.iter().all(|l| l.joins_main(q))
                });
                if let Some(q) = free {
                    best = Some((d, q));
                }
            }
        }
        if let Some((_, q)) = best {
            return q;
        }
    }
    let r = task.pusher.reach();
    Pose2::from_parts(Vec2::new(lo.x + r, lo.y + r), 0.0)
}

/// The lattice of [`lattice_transit`] and [`FreeLattice`] (and, its positions only, of the
/// planar transit's grid): `cell` positions over the
/// transit region (`nx` × `ny`, row-major) × [`LATTICE_HEADINGS`] headings; pose `k` is
/// position `k / nh` at heading bin `k % nh`.
#[derive(Debug, Clone, Copy)]
struct LatticeGrid {
    lo: Vec2,
    cell: f64,
    nx: usize,
    ny: usize,
}

impl LatticeGrid {
    const NH: usize = LATTICE_HEADINGS;
    const DTH: f64 = std::f64::consts::TAU / LATTICE_HEADINGS as f64;

    fn new(task: &Task, cell: f64) -> Self {
        let (lo, hi) = transit_region(task);
        Self {
            lo,
            cell,
            nx: (((hi.x - lo.x) / cell).floor() as usize).max(1) + 1,
            ny: (((hi.y - lo.y) / cell).floor() as usize).max(1) + 1,
        }
    }

    /// Number of lattice poses.
    fn len(&self) -> usize {
        self.nx * self.ny * Self::NH
    }

    /// The centre of position cell `c`.
    fn position(&self, c: usize) -> Vec2 {
        Vec2::new(
            self.lo.x + (c % self.nx) as f64 * self.cell,
            self.lo.y + (c / self.nx) as f64 * self.cell,
        )
    }

    /// Lattice pose `k`.
    fn pose(&self, k: usize) -> Pose2 {
        Pose2::from_parts(
            self.position(k / Self::NH),
            (k % Self::NH) as f64 * Self::DTH,
        )
    }

    /// `p` in cell units from the lattice's origin, and the heading bin at or below its
    /// heading.
    fn locate(&self, p: &Pose2) -> (f64, f64, usize) {
        let h0 = (wrap_angle(p.theta).rem_euclid(std::f64::consts::TAU) / Self::DTH).floor();
        (
            (p.x - self.lo.x) / self.cell,
            (p.y - self.lo.y) / self.cell,
            h0 as usize,
        )
    }
}

/// The end-effector's free space as a lattice, for [`home_pose`]: the poses of
/// [`lattice_transit`]'s lattice (`cell` positions over the transit region × 16 headings)
/// whose footprint is clear of `blockers` by `clearance`, joined to their free neighbours
/// (the 8 cells around at the same heading, a turn by one bin in place) where the move
/// between them is free as [`lattice_transit`] checks it, and labelled by connected part.
/// One flood fill; where the footprint's bounding disk stays clear, poses and moves are free
/// without testing the footprint.
pub struct FreeLattice<'a> {
    blockers: Blockers<'a>,
    grid: LatticeGrid,
    /// The connected part of each lattice pose (`usize::MAX`: not free).
    part: Vec<usize>,
    /// The main part (see [`Self::joins_main`]; `usize::MAX` when no pose is free).
    main: usize,
}

impl<'a> FreeLattice<'a> {
    /// Flood-fills the free lattice of `blockers`.
    pub fn new(blockers: &Blockers<'a>, cell: f64, clearance: f64) -> Self {
        let task = blockers.task;
        let grid = LatticeGrid::new(task, cell);
        let (nx, ny, nh) = (grid.nx, grid.ny, LatticeGrid::NH);
        // the poses and moves as lattice_transit checks them, with the same bounding-disk
        // shortcut
        let mut free = DiskShortcut::new(blockers, grid, clearance);
        let n = grid.len();
        let mut part = vec![usize::MAX; n];
        let mut sizes = Vec::new();
        let mut stack = Vec::new();
        for k0 in 0..n {
            if part[k0] != usize::MAX || !free.pose(k0) {
                continue;
            }
            let id = sizes.len();
            let mut size = 0usize;
            part[k0] = id;
            stack.push(k0);
            while let Some(k) = stack.pop() {
                size += 1;
                let (c, h) = (k / nh, k % nh);
                let turns = [c * nh + (h + 1) % nh, c * nh + (h + nh - 1) % nh];
                let moves = grid_neighbours(c, nx, ny, cell).map(|(nb, _)| nb * nh + h);
                for nb in turns.into_iter().chain(moves) {
                    if part[nb] == usize::MAX && free.pose(nb) && free.step(k, nb) {
                        part[nb] = id;
                        stack.push(nb);
                    }
                }
            }
            sizes.push(size);
        }
        let mut lattice = Self {
            blockers: *blockers,
            grid,
            part,
            main: usize::MAX,
        };
        // the part from which the end-effector docks at the most objects (pushing each
        // along a body axis), then the largest: a part with every pose free may be a band
        // outside a bin's walls, which docks at nothing
        let mut docks = vec![0usize; sizes.len()];
        for &i in blockers.objects {
            let pose = blockers.state.poses[i];
            let mut joined: Vec<usize> = Vec::new();
            for k in 0..4 {
                let dir = Vec2::from_angle(pose.theta + k as f64 * FRAC_PI_2);
                let dock = Pose2::from_parts(
                    pose.position() - dir * dock_offset(task, i, &pose, dir),
                    dir.angle(),
                );
                if blockers.pusher_free(&dock, 0.0) {
                    joined.extend(lattice.part_joined(&dock));
                }
            }
            joined.sort_unstable();
            joined.dedup();
            for p in joined {
                docks[p] += 1;
            }
        }
        lattice.main = (0..sizes.len())
            .max_by_key(|&i| (docks[i], sizes[i], std::cmp::Reverse(i)))
            .unwrap_or(usize::MAX);
        lattice
    }

    /// The part of the lattice that the footprint at `pose` joins by a straight move (clear
    /// by the transit's default clearance) to a lattice pose of the cells around it, at the
    /// nearest heading bins; `None` when it joins none.
    fn part_joined(&self, pose: &Pose2) -> Option<usize> {
        let (g, nh) = (&self.grid, LatticeGrid::NH);
        let (fx, fy, h0) = g.locate(pose);
        let clearance = TransitParams::default().clearance;
        for (x, y) in [
            (fx.floor(), fy.floor()),
            (fx.ceil(), fy.floor()),
            (fx.floor(), fy.ceil()),
            (fx.ceil(), fy.ceil()),
        ] {
            if x < 0.0 || y < 0.0 || x as usize >= g.nx || y as usize >= g.ny {
                continue;
            }
            let c = y as usize * g.nx + x as usize;
            for h in [h0 % nh, (h0 + 1) % nh] {
                let k = c * nh + h;
                if self.part[k] == usize::MAX {
                    continue;
                }
                if move_free(&self.blockers, pose, &g.pose(k), clearance) {
                    return Some(self.part[k]);
                }
            }
        }
        None
    }

    /// Whether the footprint at `pose` joins the main part: the one from which the
    /// end-effector docks at the most objects, the largest of those.
    pub fn joins_main(&self, pose: &Pose2) -> bool {
        self.main != usize::MAX && self.part_joined(pose) == Some(self.main)
    }
}
#[derive(Clone, Copy, PartialEq)]
struct Open {
    f: f64,
    cell: usize,
}
impl Eq for Open {}
impl Ord for Open {
    fn cmp(&self, o: &Self) -> Ordering {
        o.f.total_cmp(&self.f).then(o.cell.cmp(&self.cell))
    }
}
impl PartialOrd for Open {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

/// A collision-free planar path of the end-effector from `from` to `to`, avoiding every
/// object and obstacle in `blockers` (TRANSIT of Sec. III): `from` first, `to` last.
///
/// It first backs out of contact along its own −x (a pusher that just pushed touches the
/// object), then runs A* on a grid of the reachable table with the footprint's bounding disk
/// clear (or the footprint at the docking heading), and ends with a straight approach along
/// `to`'s +x. Where that finds nothing — a tight bin, where the fence can only get by turned
/// edgewise — it searches the lattice of positions and headings instead
/// ([`lattice_transit`]). `None` when neither finds a path.
pub fn transit_path(
    blockers: &Blockers<'_>,
    from: &Pose2,
    to: &Pose2,
    params: &TransitParams,
) -> Option<Vec<Pose2>> {
    grid_transit(blockers, from, to, params).or_else(|| lattice_transit(blockers, from, to, params))
}

/// Whether the end-effector's real footprint stays clear (by `clearance`, see
/// [`Blockers::pusher_free`]) on the straight move from `a` to `b` as the planar transit
/// drives it: moving and turning the short way together, checked every 5 mm of travel or of
/// the footprint's turning rim.
pub fn move_free(blockers: &Blockers<'_>, a: &Pose2, b: &Pose2, clearance: f64) -> bool {
    let turn = wrap_angle(b.theta - a.theta);
    let rim = turn.abs() * blockers.task.pusher.reach();
    let n = ((a.position().dist(b.position()).max(rim) / 0.005).ceil() as usize).max(1);
    (0..=n).all(|k| {
        let s = k as f64 / n as f64;
        let q = Pose2::from_parts(a.position().lerp(b.position(), s), a.theta + turn * s);
        blockers.pusher_free(&q, clearance)
    })
}

/// A pusher that just pushed may have sunk this far into the object it touches (m, as a
/// clearance of [`Blockers::pusher_free`]).
const SUNK: f64 = -0.003;

/// How far a pusher backing straight out of contact may still overlap what it pushed (m):
/// Γ's contacts and its sensing noise can leave the face deeper than [`SUNK`].
const BACK_OUT: f64 = 0.015;

/// Whether the straight move from `a` to `b` (no turn: back along `a`'s −x from what it
/// pushed, or any way out of a wall) leaves contact:
/// poses within [`BACK_OUT`] of `a` may overlap (the face separating from what it pushed),
/// and once the footprint is clear (by [`SUNK`]) it stays clear to `b`.
fn backs_out_of_contact(blockers: &Blockers<'_>, a: &Pose2, b: &Pose2) -> bool {
    let d = a.position().dist(b.position());
    let n = ((d / 0.0025).ceil() as usize).max(1);
    let mut clear = false;
    for k in 0..=n {
        let s = k as f64 / n as f64;
        let q = Pose2::from_parts(a.position().lerp(b.position(), s), a.theta);
        let free = blockers.pusher_free(&q, SUNK);
        if clear && !free {
            return false;
        }
        if !free && d * s > BACK_OUT {
            return false;
        }
        clear |= free;
    }
    clear
}

/// The rectangle a transit searches: the table, cut to the task's `reachable` region.
fn transit_region(task: &Task) -> (Vec2, Vec2) {
    let (w0, w1) = (task.workspace.min, task.workspace.max);
    task.reachable
        .map(|(a, b)| {
            (
                Vec2::new(a.x.max(w0.x), a.y.max(w0.y)),
                Vec2::new(b.x.min(w1.x), b.y.min(w1.y)),
            )
        })
        .unwrap_or((w0, w1))
}

/// The 8 neighbours of cell `c` (row-major, `nx` × `ny` cells of size `cell`) inside the
/// grid, each with the length of the move to it.
fn grid_neighbours(
    c: usize,
    nx: usize,
    ny: usize,
    cell: f64,
) -> impl Iterator<Item = (usize, f64)> {
    let (cx, cy) = ((c % nx) as i64, (c / nx) as i64);
    [
        (1, 0),
        (-1, 0),
        (0, 1),
        (0, -1),
        (1, 1),
        (1, -1),
        (-1, 1),
        (-1, -1),
    ]
    .into_iter()
    .filter_map(move |(dx, dy)| {
        let (x, y) = (cx + dx, cy + dy);
        if x < 0 || y < 0 || x >= nx as i64 || y >= ny as i64 {
            return None;
        }
        let len = if dx != 0 && dy != 0 {
            std::f64::consts::SQRT_2
        } else {
            1.0
        } * cell;
        Some((y as usize * nx + x as usize, len))
    })
}

/// Heading bins of [`lattice_transit`] over a full turn.
const LATTICE_HEADINGS: usize = 16;
/// Cost of one heading bin's turn in [`lattice_transit`] (m of travel): turning is slower
/// than it looks in path length, so a path does not zig-zag its heading.
const TURN_COST: f64 = 0.01;

/// The free-space checks of [`lattice_transit`] and [`FreeLattice`], memoised per lattice
/// pose, with a bounding-disk shortcut: where the disk of the footprint's reach (plus the clearance)
/// about a position is clear of every blocker, each pose there is free, and so is each move
/// from or to it no longer than the disk's spare clearance, without testing the footprint.
/// The shortcut answers only where the full test would answer "free" too (the footprint
/// lies inside that disk, and the region the pusher may be in is a box), so the paths are
/// the full test's; in open parts of the table it skips almost every footprint test.
struct DiskShortcut<'b, 'a> {
    blockers: &'b Blockers<'a>,
    grid: LatticeGrid,
    clearance: f64,
    /// Per lattice pose: 0 untested, 1 free, −1 blocked.
    free: Vec<i8>,
    /// Per position cell: the bounding disk's clearance beyond reach + clearance (negative:
    /// not clear, or the pusher may not be there; NaN: not computed yet).
    spare: Vec<f64>,
}

impl<'b, 'a> DiskShortcut<'b, 'a> {
    fn new(blockers: &'b Blockers<'a>, grid: LatticeGrid, clearance: f64) -> Self {
        Self {
            blockers,
            grid,
            clearance,
            free: vec![0; grid.len()],
            spare: vec![f64::NAN; grid.nx * grid.ny],
        }
    }

    /// The spare clearance of position cell `c`.
    fn spare(&mut self, c: usize) -> f64 {
        if self.spare[c].is_nan() {
            let p = self.grid.position(c);
            let task = self.blockers.task;
            self.spare[c] = if task.pusher_may_be_at(p) {
                self.blockers.point_clearance(p) - task.pusher.reach() - self.clearance
            } else {
                f64::NEG_INFINITY
            };
        }
        self.spare[c]
    }

    /// Whether lattice pose `k` is free ([`Blockers::pusher_free`]).
    fn pose(&mut self, k: usize) -> bool {
        if self.free[k] == 0 {
            let free = self.spare(k / LatticeGrid::NH) >= 0.0
                || self
                    .blockers
                    .pusher_free(&self.grid.pose(k), self.clearance);
            self.free[k] = if free { 1 } else { -1 };
        }
        self.free[k] == 1
    }

    /// Whether the move from lattice pose `a` to lattice pose `b`, both free, is free
    /// ([`move_free`]).
    fn step(&mut self, a: usize, b: usize) -> bool {
        let (ca, cb) = (a / LatticeGrid::NH, b / LatticeGrid::NH);
        let len = self.grid.position(ca).dist(self.grid.position(cb));
        self.spare(ca) >= len
            || self.spare(cb) >= len
            || move_free(
                self.blockers,
                &self.grid.pose(a),
                &self.grid.pose(b),
                self.clearance,
            )
    }
}

/// A* over the lattice of `params.cell` positions × 16 headings of the reachable table:
/// moves to the 8 neighbouring cells at the same heading and turns in place by one bin, every
/// pose and the poses between checked with the real footprint. The start and the goal join
/// the lattice by a straight move (turning on the way, as [`corral_sim`]'s planar transit
/// does) to the nearest cells and headings around them; the path is shortened where a direct
/// move is free. `None` when the lattice has no path.
pub fn lattice_transit(
    blockers: &Blockers<'_>,
    from: &Pose2,
    to: &Pose2,
    params: &TransitParams,
) -> Option<Vec<Pose2>> {
    LatticeSearch::new(blockers, from, params).path_to(to)
}

/// [`lattice_transit`]s from one pose among the same blockers: the lattice's free-space
/// checks are kept from search to search, and once a search has failed — A* then has
/// closed every lattice pose reachable from the start — a later goal that joins none of
/// those poses fails at once. The paths are those of separate [`lattice_transit`] calls.
struct LatticeSearch<'b, 'a> {
    free: DiskShortcut<'b, 'a>,
    from: Pose2,
    params: TransitParams,
    /// The lattice poses the start joins, with the cost of joining each (computed on the
    /// first search).
    starts: Option<Vec<(usize, f64)>>,
    /// Every lattice pose reachable from the start, known after a failed search.
    reachable: Option<Vec<bool>>,
}

impl<'b, 'a> LatticeSearch<'b, 'a> {
    fn new(blockers: &'b Blockers<'a>, from: &Pose2, params: &TransitParams) -> Self {
        let grid = LatticeGrid::new(blockers.task, params.cell);
        Self {
            free: DiskShortcut::new(blockers, grid, params.clearance),
            from: *from,
            params: *params,
            starts: None,
            reachable: None,
        }
    }

    /// Lattice poses around `p`: the 3 × 3 cells nearest it, the two headings either side.
    fn around(&self, p: &Pose2) -> Vec<usize> {
        let grid = &self.free.grid;
        let (nx, ny, nh) = (grid.nx, grid.ny, LatticeGrid::NH);
        let (fx, fy, h0) = grid.locate(p);
        let mut out = Vec::new();
        for dy in -1i64..=1 {
            for dx in -1i64..=1 {
                let (x, y) = (fx.round() as i64 + dx, fy.round() as i64 + dy);
                if x < 0 || y < 0 || x >= nx as i64 || y >= ny as i64 {
                    continue;
                }
                for h in [h0 % nh, (h0 + 1) % nh] {
                    out.push((y as usize * nx + x as usize) * nh + h);
                }
            }
        }
        out
    }

    /// The lattice path from the start to `to`, shortened, or `None`.
    fn path_to(&mut self, to: &Pose2) -> Option<Vec<Pose2>> {
        let blockers = self.free.blockers;
        let from = self.from;
        let clearance = self.params.clearance;
        let grid = self.free.grid;
        let (cell, nx, ny, nh) = (grid.cell, grid.nx, grid.ny, LatticeGrid::NH);
        let pose_of = |k: usize| grid.pose(k);
        let n = grid.len();
        if self.starts.is_none() {
            let mut starts = Vec::new();
            for k in self.around(&from) {
                if self.free.pose(k) && move_free(blockers, &from, &pose_of(k), SUNK) {
                    starts.push((k, from.position().dist(pose_of(k).position())));
                }
            }
            self.starts = Some(starts);
        }
        let mut g = vec![f64::INFINITY; n];
        let mut parent = vec![usize::MAX; n];
        let mut open = BinaryHeap::new();
        let zp = to.position();
        for &(k, c) in self.starts.iter().flatten() {
            if c < g[k] {
                g[k] = c;
                open.push(Open {
                    f: c + pose_of(k).position().dist(zp),
                    cell: k,
                });
            }
        }
        let goals: Vec<usize> = self
            .around(to)
            .into_iter()
            .filter(|&k| self.free.pose(k) && move_free(blockers, &pose_of(k), to, SUNK))
            .collect();
        if goals.is_empty() {
            return None;
        }
        if let Some(reachable) = &self.reachable {
            if !goals.iter().any(|&k| reachable[k]) {
                return None;
            }
        }
        let mut closed = vec![false; n];
        let mut reached = None;
        while let Some(Open { cell: k, .. }) = open.pop() {
            if closed[k] {
                continue;
            }
            closed[k] = true;
            if goals.contains(&k) {
                reached = Some(k);
                break;
            }
            let (c, h) = (k / nh, k % nh);
            let mut next: Vec<(usize, f64)> = vec![
                (c * nh + (h + 1) % nh, TURN_COST),
                (c * nh + (h + nh - 1) % nh, TURN_COST),
            ];
            next.extend(grid_neighbours(c, nx, ny, cell).map(|(nb, len)| (nb * nh + h, len)));
            for (nb, step) in next {
                if closed[nb] || !self.free.pose(nb) {
                    continue;
                }
                let cand = g[k] + step;
                if cand < g[nb] && self.free.step(k, nb) {
                    g[nb] = cand;
                    parent[nb] = k;
                    open.push(Open {
                        f: cand + pose_of(nb).position().dist(zp),
                        cell: nb,
                    });
                }
            }
        }
        let Some(mut k) = reached else {
            // the open set ran dry: `closed` holds every pose the start reaches
            self.reachable = Some(closed);
            return None;
        };
        let mut poses = vec![*to];
        while k != usize::MAX {
            poses.push(pose_of(k));
            k = parent[k];
        }
        poses.push(from);
        poses.reverse();
        // shortcut: from each pose, the farthest later one a direct move reaches
        let mut out = vec![poses[0]];
        let mut a = 0;
        while a + 1 < poses.len() {
            let mut b = poses.len() - 1;
            let last = poses.len() - 1;
            while b > a + 1 && !move_free(blockers, &poses[a], &poses[b], clearance) {
                b -= 1;
            }
            // the joining moves were checked allowing the sunk contact
            debug_assert!(b > a + 1 || a == 0 || b == last || b == a + 1);
            out.push(poses[b]);
            a = b;
        }
        Some(out)
    }
}

/// Planar transits of the end-effector from one pose among the same blockers to several
/// goals ([`transit_path`] to each): a docking search tries pose after pose from where the
/// end-effector is. The lattice search's free-space checks are shared between the goals, and
/// once it has failed for one goal, a goal its start cannot reach fails at once. Each path
/// is the one [`transit_path`] returns.
pub struct Transits<'b, 'a> {
    blockers: &'b Blockers<'a>,
    from: Pose2,
    params: TransitParams,
    lattice: Option<LatticeSearch<'b, 'a>>,
}

impl<'b, 'a> Transits<'b, 'a> {
    /// Transits from `from` among `blockers`.
    pub fn new(blockers: &'b Blockers<'a>, from: &Pose2, params: &TransitParams) -> Self {
        Self {
            blockers,
            from: *from,
            params: *params,
            lattice: None,
        }
    }

    /// [`transit_path`] from the start to `to`.
    pub fn path_to(&mut self, to: &Pose2) -> Option<Vec<Pose2>> {
        grid_transit(self.blockers, &self.from, to, &self.params).or_else(|| {
            self.lattice
                .get_or_insert_with(|| LatticeSearch::new(self.blockers, &self.from, &self.params))
                .path_to(to)
        })
    }
}

/// [`transit_path`]'s first search: back out, A* on positions at the docking heading, and
/// a straight approach.
fn grid_transit(
    blockers: &Blockers<'_>,
    from: &Pose2,
    to: &Pose2,
    params: &TransitParams,
) -> Option<Vec<Pose2>> {
    let task = blockers.task;
    let r = task.pusher.reach() + params.clearance;
    // the search runs at the docking heading: a position is free where the footprint's
    // bounding disk is clear (any heading fits), or the footprint at that heading is
    let foot_clear = |p: Vec2, c: f64| blockers.pusher_free(&Pose2::from_parts(p, to.theta), c);
    // with `extra` (m) to spare
    let free_by = |p: Vec2, extra: f64| {
        task.pusher_may_be_at(p)
            && (blockers.point_clearance(p) >= r + extra || foot_clear(p, params.clearance + extra))
    };
    let disk_free = |p: Vec2| free_by(p, 0.0);
    // where the end-effector may turn from `th0` to the docking heading in place
    let turn_free = |p: Vec2, th0: f64| {
        let dth = symmetric_angle_diff(th0, to.theta, 1);
        let n = ((dth.abs() / 0.15).ceil() as usize).max(1);
        blockers.point_clearance(p) >= r
            || (0..=n).all(|k| {
                blockers.pusher_free(
                    &Pose2::from_parts(p, th0 + dth * k as f64 / n as f64),
                    params.clearance,
                )
            })
    };
    let fine = 0.005;
    // straight moves of the real footprint (turning as they go); a pusher that just pushed
    // may have sunk a little into the object it touches
    let sweep_free = |a: &Pose2, b: &Pose2| move_free(blockers, a, b, SUNK);
    // back off until free with a cell to spare, so the grid search can start
    let spare = |p: Vec2| free_by(p, params.cell);
    // straight out of (or into) a tight spot: back along −x, else edgewise along ±y (the
    // thin fence slides sideways into a gap narrower than its width), else diagonally
    let back = |p: &Pose2, turn: bool| -> Option<Pose2> {
        let x = Vec2::from_angle(p.theta);
        for dir in [
            -x,
            x.perp(),
            -x.perp(),
            (x.perp() - x).normalized(),
            (-x.perp() - x).normalized(),
        ] {
            let mut d = 0.0;
            while d <= params.max_backoff + 1e-9 {
                let q = Pose2::from_parts(p.position() + dir * d, p.theta);
                if spare(q.position()) && (!turn || turn_free(q.position(), p.theta)) {
                    // a move from the start that separates the footprint from what it
                    // touches within a few millimetres: straight back (the first way) from
                    // what it pushed, however deep the physics let it sink; or out of a
                    // wall that a policy action pressed it into (the guard allows resting
                    // contact)
                    let ok = d == 0.0
                        || sweep_free(p, &q)
                        || (turn && backs_out_of_contact(blockers, p, &q));
                    if ok {
                        return Some(q);
                    }
                    break;
                }
                d += fine;
            }
        }
        None
    };
    // already there, or a short straight slide of the real footprint gets there
    if from.position().dist(to.position()) < 0.1 && sweep_free(from, to) {
        return Some(vec![*from, *to]);
    }
    let exit = back(from, true)?;
    let entry = back(to, false)?;
    let mut out = vec![*from];
    if exit != *from {
        out.push(exit);
    }
    // `back` checked the turn to the docking heading in place at the exit: make it there
    out.push(Pose2::from_parts(exit.position(), to.theta));
    // free disk segment check
    let seg_free = |a: Vec2, b: Vec2| {
        let n = ((a.dist(b) / fine).ceil() as usize).max(1);
        (0..=n).all(|k| disk_free(a.lerp(b, k as f64 / n as f64)))
    };
    let middle: Vec<Vec2> = if seg_free(exit.position(), entry.position()) {
        vec![]
    } else {
        let grid = LatticeGrid::new(task, params.cell);
        let (lo, nx, ny) = (grid.lo, grid.nx, grid.ny);
        let center = |c: usize| grid.position(c);
        let cell_of = |p: Vec2| {
            let x = (((p.x - lo.x) / params.cell).round().max(0.0) as usize).min(nx - 1);
            let y = (((p.y - lo.y) / params.cell).round().max(0.0) as usize).min(ny - 1);
            y * nx + x
        };
        let n = nx * ny;
        let mut free = vec![0i8; n]; // 0 unknown, 1 free, -1 blocked
        let mut g = vec![f64::INFINITY; n];
        let mut parent = vec![usize::MAX; n];
        let (s, z) = (cell_of(exit.position()), cell_of(entry.position()));
        let zp = entry.position();
        // per cell, how far the bounding disk is clear beyond `r` (NaN: not computed yet):
        // what both a cell's and a move's test start from
        let mut spare_of = vec![f64::NAN; n];
        let spare = |c: usize, spare_of: &mut Vec<f64>| {
            if spare_of[c].is_nan() {
                spare_of[c] = blockers.point_clearance(center(c)) - r;
            }
            spare_of[c]
        };
        // a cell is free as `disk_free` says: its disk clear, or the footprint at the
        // docking heading
        let is_free = |c: usize, free: &mut Vec<i8>, spare_of: &mut Vec<f64>| {
            if free[c] == 0 {
                let p = center(c);
                let ok = task.pusher_may_be_at(p)
                    && (spare(c, spare_of) >= 0.0 || foot_clear(p, params.clearance));
                free[c] = if ok { 1 } else { -1 };
            }
            free[c] == 1
        };
        // a move between two free cells is free where their disks cover it: every point of
        // a segment of length `len` is within (c_a + c_b − len) / 2 of clearance of its ends'
        // clearances c_a, c_b; elsewhere (a cell free only by the footprint at the docking
        // heading, beside an object) the footprint is checked along the move, since two free
        // cells diagonal to an object's corner can have the corner between them. The
        // footprint at the move's midpoint clear by len / 2 more than the clearance is clear
        // all along (no point of it moves farther than that); else it is tested every 5 mm.
        let edge_free = |a: usize, b: usize, len: f64, spare_of: &mut Vec<f64>| {
            let (pa, pb) = (center(a), center(b));
            (spare(a, spare_of) + spare(b, spare_of) - len) / 2.0 >= 0.0
                || foot_clear(pa.lerp(pb, 0.5), params.clearance + len / 2.0)
                || seg_free(pa, pb)
        };

        g[s] = 0.0;
        let mut open = BinaryHeap::new();
        open.push(Open {
            f: center(s).dist(zp),
            cell: s,
        });
        let mut found = false;
        while let Some(Open { cell, .. }) = open.pop() {
            if cell == z {
                found = true;
                break;
            }
            for (nb, step) in grid_neighbours(cell, nx, ny, params.cell) {
                if nb != z && !is_free(nb, &mut free, &mut spare_of) {
                    continue;
                }
                let cand = g[cell] + step;
                // (the entry's own cell is reached unchecked, as it is entered whether free
                // or not: the path goes on from it to the entry, which `back` found clear)
                if cand < g[nb] && nb != z && !edge_free(cell, nb, step, &mut spare_of) {
                    continue;
                }
                if cand < g[nb] {
                    g[nb] = cand;
                    parent[nb] = cell;
                    open.push(Open {
                        f: cand + center(nb).dist(zp),
                        cell: nb,
                    });
                }
            }
        }
        if !found {
            return None;
        }
        let mut cells = vec![];
        let mut c = z;
        while c != usize::MAX {
            cells.push(center(c));
            c = parent[c];
        }
        cells.reverse();
        // line-of-sight smoothing from the exit point to the entry point
        let mut pts = vec![exit.position()];
        pts.extend(cells);
        pts.push(zp);
        let mut smooth = vec![];
        let mut a = 0;
        while a + 1 < pts.len() {
            let mut b = pts.len() - 1;
            while b > a + 1 && !seg_free(pts[a], pts[b]) {
                b -= 1;
            }
            if b + 1 < pts.len() {
                smooth.push(pts[b]);
            }
            a = b;
        }
        smooth
    };
    out.extend(middle.into_iter().map(|p| Pose2::from_parts(p, to.theta)));
    out.push(Pose2::from_parts(entry.position(), to.theta));
    if entry != *to {
        out.push(*to);
    }
    out.dedup_by(|a, b| a.position().dist(b.position()) < 1e-9 && (a.theta - b.theta).abs() < 1e-9);
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use corral_core::goal::GoalTerm;
    use corral_core::rng::{stream, Stream};

    fn nrs2() -> Task {
        Task::load("test/nrs-2", Some(0)).unwrap()
    }

    /// Object 0 of test/nrs-2 alone at `start` (object 1 moved out of the way).
    fn lone(start: Pose2) -> (Task, State) {
        let task = nrs2();
        let mut s = task.initial.clone();
        s.poses[0] = start;
        s.poses[1] = Pose2::new(0.35, 0.35, 0.0);
        (task, s)
    }

    fn max_turn_per_m(path: &[Pose2]) -> f64 {
        path.windows(2)
            .map(|w| {
                wrap_angle(w[1].theta - w[0].theta).abs() / w[0].position().dist(w[1].position())
            })
            .fold(0.0, f64::max)
    }

    #[test]
    fn a_chain_path_straight_ahead_keeps_the_heading() {
        let (task, s) = lone(Pose2::new(-0.2, -0.1, 0.0));
        let b = Blockers {
            task: &task,
            state: &s,
            objects: &[],
        };
        let goal = Pose2::new(0.2, -0.1, 0.0);
        let path = chain_path(&b, 0, Vec2::new(1.0, 0.0), &goal).expect("a straight path");
        assert!(
            path.iter()
                .all(|p| p.y.abs() - 0.1 < 1e-9 && p.theta.abs() < 1e-9),
            "{path:?}"
        );
        assert!(path.last().unwrap().position().dist(goal.position()) < 1e-9);
    }

    #[test]
    fn a_chain_path_turns_the_object_with_its_tangent_to_the_goal_heading() {
        // pushed along +x, to a goal 40 cm ahead and 10 cm up, turned 20°: the curve leaves
        // along +x and arrives along the goal's x axis, the heading following the tangent
        let (task, s) = lone(Pose2::new(-0.25, -0.15, 0.0));
        let b = Blockers {
            task: &task,
            state: &s,
            objects: &[],
        };
        let goal = Pose2::new(0.15, -0.05, 20f64.to_radians());
        let path = chain_path(&b, 0, Vec2::new(1.0, 0.0), &goal).expect("a gentle curve");
        let end = path.last().unwrap();
        assert!(end.position().dist(goal.position()) < 1e-9);
        assert!(
            symmetric_angle_diff(end.theta, goal.theta, 2).abs() < 1e-6,
            "{}",
            end.theta
        );
        for w in path.windows(2) {
            let tangent = (w[1].position() - w[0].position()).angle();
            // the object's x axis (the push axis) stays along the curve
            assert!(
                wrap_angle(tangent - w[1].theta).abs() < 0.05,
                "{tangent} vs {}",
                w[1].theta
            );
        }
        assert!(max_turn_per_m(&path) <= CHAIN_MAX_CURVATURE * 1.2);
    }

    #[test]
    fn a_chain_path_is_refused_where_the_chain_would_have_to_turn_across_the_push() {
        // the goal's body axes are at 45° to the way there: arriving along either bends the
        // curve beyond the limit (or turns the chain back)
        let (task, s) = lone(Pose2::new(-0.2, -0.1, 0.0));
        let b = Blockers {
            task: &task,
            state: &s,
            objects: &[],
        };
        let goal = Pose2::new(-0.1, -0.1, 45f64.to_radians());
        assert!(chain_path(&b, 0, Vec2::new(1.0, 0.0), &goal).is_none());
        // and a placed object on the way blocks it
        let mut s2 = s.clone();
        s2.poses[1] = Pose2::new(0.0, -0.1, 0.0);
        let b2 = Blockers {
            task: &task,
            state: &s2,
            objects: &[1],
        };
        let goal = Pose2::new(0.2, -0.1, 0.0);
        assert!(chain_path(&b2, 0, Vec2::new(1.0, 0.0), &goal).is_none());
    }

    #[test]
    fn the_home_pose_is_not_a_pocket_that_no_transit_leaves() {
        // `corral plan --task nrs/inside-box-6 --planner mono-nrs --seed 6391776536537696`
        // found no motion at all: the free pose nearest the corner lay between two objects
        // and the bin's wall, and no transit left it for any docking pose
        with_home("nrs/inside-box-6", 6391776536537696, |task, home, b| {
            let mut reached = 0;
            for i in 0..task.len() {
                let pose = task.initial.poses[i];
                let docks = (0..4).any(|k| {
                    let dir = Vec2::from_angle(pose.theta + k as f64 * FRAC_PI_2);
                    let dock = Pose2::from_parts(
                        pose.position() - dir * dock_offset(task, i, &pose, dir),
                        dir.angle(),
                    );
                    b.pusher_free(&dock, 0.0)
                        && transit_path(b, &home, &dock, &TransitParams::default()).is_some()
                });
                reached += usize::from(docks);
            }
            assert!(reached >= 5, "{home:?} docks at {reached} of 6 objects");
        });
    }

    /// Runs `f` on the task `name` (seed `seed`), its home pose, and the blockers of every
    /// object where the task starts them.
    fn with_home(name: &str, seed: u64, f: impl FnOnce(&Task, Pose2, &Blockers<'_>)) {
        let task = Task::load(name, Some(seed)).unwrap();
        let home = home_pose(&task);
        let all: Vec<usize> = (0..task.len()).collect();
        let b = Blockers {
            task: &task,
            state: &task.initial,
            objects: &all,
        };
        f(&task, home, &b);
    }

    #[test]
    fn the_home_pose_in_open_space_is_the_corner() {
        // nothing is boxed in: the flood fills keep the pose nearest the corner
        let task = Task::load("nrs/open-space-6", Some(1)).unwrap();
        let home = home_pose(&task);
        let r = task.pusher.reach() + 0.03;
        let corner = task.workspace.min + Vec2::new(r, r);
        assert!(home.position().dist(corner) < 0.03, "{home:?}");
    }

    #[test]
    fn the_home_pose_is_clear_of_a_bins_walls() {
        let task = Task::load("nrs/inside-box-3", Some(0)).unwrap();
        let home = home_pose(&task);
        let b = Blockers {
            task: &task,
            state: &task.initial,
            objects: &[0, 1, 2],
        };
        assert!(b.pusher_free(&home, 0.005), "{home:?}");
    }

    #[test]
    fn the_home_pose_is_clear_of_the_goal_slots() {
        // with five objects in the bin no spot is 9 cm clear of everything; the home pose
        // used to fall back to the lower-left corner, inside a goal slot and the wall
        with_home("nrs/inside-box-5", 1, |task, home, b| {
            assert!(b.pusher_free(&home, 0.01), "{home:?}");
            let GoalTerm::Poses { targets } = &task.goal.terms[0] else {
                panic!("inside-box has goal poses");
            };
            for g in targets {
                for q in task.objects[g.object].shape.world_parts(&g.pose) {
                    for f in task.pusher.parts(&home) {
                        assert!(q.distance(&f) >= 0.01, "{home:?} by slot {:?}", g.pose);
                    }
                }
            }
        });
    }

    #[test]
    fn a_short_transit_that_turns_sweeps_the_turning_footprint() {
        // regression: a transit shorter than 10 cm was taken as one straight slide when the
        // footprint at the *final* heading was free along it, but the pusher turns while it
        // slides, and in Γ the turning fence swept an object away (inside-box-3, seed 1)
        let task = Task::load("nrs/inside-box-3", Some(1)).unwrap();
        let all: Vec<usize> = (0..task.len()).collect();
        let b = Blockers {
            task: &task,
            state: &task.initial,
            objects: &all,
        };
        let from = Pose2::new(-0.0248, 0.0652, std::f64::consts::FRAC_PI_4);
        let to = Pose2::new(-0.10107, 0.08463, -1.7975);
        assert!(b.pusher_free(&from, 0.0) && b.pusher_free(&to, SUNK));
        assert!(
            !move_free(&b, &from, &to, SUNK),
            "the direct turning slide hits an object"
        );
        let path = transit_path(&b, &from, &to, &TransitParams::default()).expect("a transit");
        assert_eq!((path[0], *path.last().unwrap()), (from, to));
        for w in path.windows(2) {
            assert!(move_free(&b, &w[0], &w[1], SUNK), "{w:?} of {path:?}");
        }
    }

    #[test]
    fn a_grid_transit_does_not_cut_an_objects_corner_between_two_free_cells() {
        // regression (`corral run --task nrs/tabletop-10 --planner nrs --seed
        // 1309264575293061`): after the last push every object was at its goal, and the way
        // home knocked three of them off. The grid search took the diagonal move between two
        // cells where the fence is clear of object 0, but the move between them is not: the
        // object's top-left corner lies between them. Moves between cells were not checked.
        let task = Task::load("nrs/tabletop-10", Some(1309264575293061)).unwrap();
        let mut s = task.initial.clone();
        s.poses = vec![
            Pose2::new(0.2055, 0.1484, -0.0648),
            Pose2::new(0.3023, 0.0732, 3.0828),
            Pose2::new(0.3072, -0.1531, 3.0892),
            Pose2::new(0.1987, -0.1509, 3.0951),
            Pose2::new(0.3073, -0.0753, 0.0242),
            Pose2::new(0.2003, -0.0757, -0.0623),
            Pose2::new(0.1931, 0.0015, -0.0425),
            Pose2::new(0.1979, 0.0806, 3.0189),
            Pose2::new(0.2977, 0.0029, -0.0242),
            Pose2::new(0.3021, 0.1527, -0.0464),
        ];
        let all: Vec<usize> = (0..task.len()).collect();
        let b = Blockers {
            task: &task,
            state: &s,
            objects: &all,
        };
        // where the last push left the fence, on object 0's top face
        let from = Pose2::new(0.1956, 0.2029, -1.9635);
        let to = home_pose(&task);
        let path = transit_path(&b, &from, &to, &TransitParams::default()).expect("a transit");
        assert_eq!((path[0], *path.last().unwrap()), (from, to));
        // out of contact first, then every move clear
        for w in path.windows(2).skip(1) {
            assert!(move_free(&b, &w[0], &w[1], 0.0), "{w:?} of {path:?}");
        }
    }

    #[test]
    fn a_fence_that_a_policy_action_pressed_into_a_bins_wall_still_transits_out() {
        // regression (`corral run --task nrs/inside-box-4 --planner nrs --seed
        // 7441653272740139`): the policy's last action left the fence 4 mm deep in the bin's
        // wall (its guard allows resting contact), beside the object it had pushed; no
        // transit left that pose, so no docking pose was reachable and the run ended stuck
        // after one push with nothing at its goal
        let task = Task::load("nrs/inside-box-4", Some(7441653272740139)).unwrap();
        let mut s = task.initial.clone();
        s.poses[3] = Pose2::new(-0.0643, -0.1325, -std::f64::consts::PI);
        let all: Vec<usize> = (0..task.len()).collect();
        let b = Blockers {
            task: &task,
            state: &s,
            objects: &all,
        };
        let from = Pose2::new(-0.1180, -0.1085, -0.111);
        assert!(
            pusher_clear_of_obstacles(&task, &from),
            "within the guard's contact"
        );
        assert!(
            !b.pusher_free(&from, SUNK),
            "deeper than a transit's start may be"
        );
        let to = home_pose(&task);
        let path = transit_path(&b, &from, &to, &TransitParams::default()).expect("a transit");
        assert_eq!((path[0], *path.last().unwrap()), (from, to));
        for w in path.windows(2).skip(1) {
            assert!(move_free(&b, &w[0], &w[1], SUNK), "{w:?} of {path:?}");
        }
    }

    #[test]
    fn the_lattice_finds_transits_in_a_bin_the_grid_search_cannot() {
        // docking poses behind every object of a crowded bin, toward its goal and turned by
        // up to ±90°: some can only be reached by turning the fence on the way
        let task = Task::load("nrs/inside-box-5", Some(2)).unwrap();
        let all: Vec<usize> = (0..task.len()).collect();
        let b = Blockers {
            task: &task,
            state: &task.initial,
            objects: &all,
        };
        let home = home_pose(&task);
        let GoalTerm::Poses { targets } = &task.goal.terms[0] else {
            panic!("inside-box has goal poses");
        };
        let params = TransitParams::default();
        let (mut grid, mut lattice_only) = (0, 0);
        for g in targets {
            let p = task.initial.poses[g.object];
            let dir = (g.pose.position() - p.position()).normalized();
            for turn in [-1.5, -0.75, 0.0, 0.75, 1.5] {
                let h = dir.angle() + turn;
                let d = Vec2::from_angle(h);
                let off = dock_offset(&task, g.object, &p, d);
                let dock = Pose2::from_parts(p.position() - d * off, h);
                if !b.pusher_free(&dock, 0.0) {
                    continue;
                }
                if grid_transit(&b, &home, &dock, &params).is_some() {
                    grid += 1;
                } else if let Some(path) = lattice_transit(&b, &home, &dock, &params) {
                    lattice_only += 1;
                    for w in path.windows(2) {
                        assert!(move_free(&b, &w[0], &w[1], SUNK), "{w:?}");
                    }
                }
            }
        }
        assert!(lattice_only > 0, "grid {grid}, lattice only {lattice_only}");
    }

    #[test]
    fn transits_from_one_pose_are_the_separate_searches_and_what_a_failed_search_cannot_reach_fails_at_once(
    ) {
        // from home inside a bin: docking poses inside it, and fence poses in the band
        // outside its walls, which no planar transit reaches
        let task = Task::load("nrs/inside-box-5", Some(2)).unwrap();
        let all: Vec<usize> = (0..task.len()).collect();
        let b = Blockers {
            task: &task,
            state: &task.initial,
            objects: &all,
        };
        let home = home_pose(&task);
        let params = TransitParams::default();
        let mut goals: Vec<Pose2> = Vec::new();
        for i in 0..task.len() {
            let p = task.initial.poses[i];
            for k in 0..4 {
                let d = Vec2::from_angle(p.theta + k as f64 * FRAC_PI_2);
                goals.push(Pose2::from_parts(
                    p.position() - d * dock_offset(&task, i, &p, d),
                    d.angle(),
                ));
            }
        }
        let outside = [
            Pose2::new(0.0, 0.2, FRAC_PI_2),
            Pose2::new(0.05, 0.2, FRAC_PI_2),
            Pose2::new(-0.05, -0.2, FRAC_PI_2),
        ];
        for q in outside {
            assert!(b.pusher_free(&q, params.clearance), "{q:?} is free");
        }
        goals.splice(3..3, outside);
        let mut transits = Transits::new(&b, &home, &params);
        let mut lattice = LatticeSearch::new(&b, &home, &params);
        let (mut found, mut failed) = (0, 0);
        for g in &goals {
            let path = transits.path_to(g);
            assert_eq!(path, transit_path(&b, &home, g, &params), "to {g:?}");
            assert_eq!(
                lattice.path_to(g),
                lattice_transit(&b, &home, g, &params),
                "lattice to {g:?}"
            );
            if path.is_some() {
                found += 1;
            } else {
                failed += 1;
            }
        }
        assert!(
            found > 0 && failed >= outside.len(),
            "{found} found, {failed} failed"
        );
        // the first pose outside failed the whole search: the start's reach is known, and it
        // holds none of the poses outside
        let reachable = lattice.reachable.as_ref().expect("a search failed");
        for q in outside {
            assert!(lattice.around(&q).iter().all(|&k| !reachable[k]), "{q:?}");
        }
    }

    #[test]
    fn a_rear_object_in_contact_finds_its_way_around_the_placed_front() {
        let task = nrs2();
        let s = State::new(vec![
            Pose2::new(0.051, 0.111, 0.039),
            Pose2::new(0.1459, 0.1197, 0.040),
        ]);
        let b = Blockers {
            task: &task,
            state: &s,
            objects: &[1],
        };
        let mut rng = stream(0, Stream::Planner);
        let p = object_path(
            &b,
            0,
            &Pose2::new(0.15, -0.1, 0.0),
            &RrtStarParams::default(),
            &mut rng,
            &Budget::unlimited(),
        );
        let p = p.expect("a path around the placed object");
        assert!(p.len() >= 3, "{p:?}");
    }
}

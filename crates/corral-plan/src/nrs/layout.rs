//! Packed goal layouts: goal neighbours, slots shut in or enclosed, the open sides of
//! each goal slot.

use super::*;

/// Goal footprints closer than this make a packed layout (m).
pub(crate) const PACKED_GAP: f64 = 0.02;

/// Whether the goal footprints of objects `a` and `b` lie within [`PACKED_GAP`] of each
/// other, for each pair of objects.
fn goal_footprints_touch(task: &Task, goals: &[PoseGoal]) -> impl Fn(usize, usize) -> bool {
    let parts: Vec<_> = (0..goals.len())
        .map(|k| task.objects[k].shape.world_parts(&goals[k].pose))
        .collect();
    move |a, b| {
        parts[a]
            .iter()
            .any(|p| parts[b].iter().any(|q| p.distance(q) < PACKED_GAP))
    }
}

/// Whether some two goal footprints of `goals` lie within [`PACKED_GAP`] of each other.
pub(crate) fn packed_goals(task: &Task, goals: &[PoseGoal]) -> bool {
    let touch = goal_footprints_touch(task, goals);
    (0..goals.len()).any(|a| (0..a).any(|b| touch(a, b)))
}

/// For each object, the objects whose goal footprints face its own across a gap of less
/// than [`PACKED_GAP`]: side by side, not corner to corner (their centres closer than
/// their mean size plus that gap).
pub(crate) fn goal_neighbours(task: &Task, goals: &[PoseGoal]) -> Vec<Vec<usize>> {
    let touch = goal_footprints_touch(task, goals);
    let size = |k: usize| task.objects[k].shape.size();
    (0..goals.len())
        .map(|a| {
            (0..goals.len())
                .filter(|&b| {
                    let centres = goals[a].pose.position().dist(goals[b].pose.position());
                    b != a && centres < 0.5 * (size(a) + size(b)) + PACKED_GAP && touch(a, b)
                })
                .collect()
        })
        .collect()
}

/// Two filled goal neighbours on sides of a slot this far apart (cosine of the angle
/// between the directions to them, about 120°) shut it in.
const SHUT_IN_COS: f64 = -0.5;

/// Whether object `k`'s goal slot is shut in: two of its goal `neighbours` that `filled`
/// says are placed lie on opposite sides of it (as the two neighbours of a middle slot of a
/// bin's row). An object then has to go in straight, square to the gap, with a few
/// millimetres to spare on either side: the object paths do not find that, and the
/// search spent most of its time on such slots (inside-box-6 seed 4: 860 of the pushes it
/// tried were object 5 to the middle slot between its two placed neighbours).
pub(crate) fn shut_in(
    goals: &[PoseGoal],
    neighbours: &[Vec<usize>],
    k: usize,
    filled: &dyn Fn(usize) -> bool,
) -> bool {
    let g = goals[k].pose.position();
    let dirs: Vec<Vec2> = neighbours[k]
        .iter()
        .filter(|&&j| filled(j))
        .map(|&j| (goals[j].pose.position() - g).normalized())
        .collect();
    opposite(&dirs)
}

/// Whether two of the unit directions `dirs` point to opposite sides ([`SHUT_IN_COS`]).
pub(super) fn opposite(dirs: &[Vec2]) -> bool {
    dirs.iter()
        .enumerate()
        .any(|(i, u)| dirs[..i].iter().any(|v| u.dot(*v) < SHUT_IN_COS))
}

/// Two neighbours lie the same way from a slot when the directions to them are this close
/// (cosine, about 25°): the next slot of a row.
pub(super) const SAME_WAY_COS: f64 = 0.9;

/// Whether object `k`'s empty goal slot will be shut in ([`shut_in`]) whatever the order:
/// along its row it meets, through empty slots only, a filled one on two opposite sides.
/// The empty run between them has to be filled, and its last slot then goes in between
/// two filled neighbours (a bin's row filled at both ends before its middle).
pub(crate) fn walled_in(
    goals: &[PoseGoal],
    neighbours: &[Vec<usize>],
    k: usize,
    filled: &dyn Fn(usize) -> bool,
) -> bool {
    let at = |j: usize| goals[j].pose.position();
    let mut closed: Vec<Vec2> = Vec::new();
    for &n in &neighbours[k] {
        let u = (at(n) - at(k)).normalized();
        let (mut prev, mut next) = (k, n);
        let mut steps = 0;
        let shut = loop {
            if filled(next) {
                break true;
            }
            steps += 1;
            let ahead = neighbours[next].iter().copied().find(|&m| {
                m != prev && m != k && (at(m) - at(next)).normalized().dot(u) > SAME_WAY_COS
            });
            match ahead {
                Some(m) if steps <= goals.len() => (prev, next) = (next, m),
                _ => break false,
            }
        };
        if shut {
            closed.push(u);
        }
    }
    opposite(&closed)
}

/// An open side of a goal slot ([`goal_sides`]).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Side {
    /// The side's direction (one of the goal pose's body axes, pointing out of the slot).
    pub dir: Vec2,
    /// The goal slots whose objects, placed, stand where the fence must pass on the last
    /// centimetres of a push in from this side ([`APPROACH_OUT`] out, at each of the
    /// fence's lateral offsets that the object paths ask for on the approach).
    pub fence_blockers: Vec<usize>,
}

/// How far out of its goal slot an object being pushed in is where [`goal_sides`] checks
/// the fence behind it (m): inside the approach on which the object paths need room for
/// the fence wherever the policy's corrections may put it.
const APPROACH_OUT: f64 = 0.04;

/// For each object's goal slot, the sides (its goal pose's body axes, pointing out) from
/// which an object can be pushed into it at all, whatever is placed: one slot width out that
/// way the object's footprint is inside the workspace and clear of the static obstacles,
/// and the fence behind it, for the push back in, has its centre where the end-effector may
/// be (the task's reachable region). A tabletop grid's far column cannot be entered from
/// beyond it, a bin's slot from its wall. Each side also lists the goal slots whose objects
/// would stand in the fence's way as it pushes the last centimetres in ([`Side`]): the
/// fence is wider than a slot, so a tabletop grid's far slot cannot be filled from the
/// front once a near slot diagonal to it is.
pub(crate) fn goal_sides(task: &Task, goals: &[PoseGoal]) -> Vec<Vec<Side>> {
    // the static obstacles only (no object is checked, so any arrangement serves)
    let statics = Blockers {
        task,
        state: &task.initial,
        objects: &[],
    };
    // each object's footprint at its goal pose, for the fence's way in
    let at_goal: Vec<Vec<Convex>> = goals
        .iter()
        .enumerate()
        .map(|(k, g)| task.objects[k].shape.world_parts(&g.pose))
        .collect();
    goals
        .iter()
        .enumerate()
        .map(|(k, g)| {
            body_axes(&g.pose)
                .into_iter()
                .filter(|&d| {
                    let reach = extent_behind(task, k, &g.pose, -d);
                    let out = Pose2::from_parts(
                        g.pose.position() + d * (2.0 * reach + PACKED_GAP),
                        g.pose.theta,
                    );
                    let fence = out.position() + d * dock_offset(task, k, &out, -d);
                    statics.object_free(k, &out, 0.0) && task.pusher_may_be_at(fence)
                })
                .map(|d| {
                    let q = Pose2::from_parts(g.pose.position() + d * APPROACH_OUT, g.pose.theta);
                    let u = -d;
                    let off = dock_offset(task, k, &q, u);
                    // the fence's footprints at the lateral offsets (only the objects
                    // count: a wall the fence would meet closes no side that is open)
                    let fences: Vec<Vec<Convex>> = APPROACH_LATERAL
                        .iter()
                        .map(|lat| fence_behind(&q, u, off, *lat))
                        .filter(|ee| task.pusher_may_be_at(ee.position()))
                        .map(|ee| task.pusher.parts(&ee))
                        .collect();
                    let fence_blockers = (0..goals.len())
                        .filter(|&j| {
                            j != k
                                && fences.iter().any(|fence| {
                                    fence
                                        .iter()
                                        .any(|f| at_goal[j].iter().any(|o| o.overlaps(f, 0.0)))
                                })
                        })
                        .collect();
                    Side {
                        dir: d,
                        fence_blockers,
                    }
                })
                .collect()
        })
        .collect()
}

/// Whether object `k`'s empty goal slot is closed on every open side ([`goal_sides`]): a
/// goal neighbour that `filled` says is placed lies that way, or stands in the fence's way
/// in. No push can bring an object into it then; the search does not place an object that
/// encloses another's slot.
pub(crate) fn enclosed(
    goals: &[PoseGoal],
    neighbours: &[Vec<usize>],
    sides: &[Vec<Side>],
    k: usize,
    filled: &dyn Fn(usize) -> bool,
) -> bool {
    let g = goals[k].pose.position();
    sides[k].iter().all(|side| {
        side.fence_blockers.iter().any(|&j| filled(j))
            || neighbours[k].iter().any(|&j| {
                filled(j)
                    && (goals[j].pose.position() - g).normalized().dot(side.dir) > SAME_WAY_COS
            })
    })
}

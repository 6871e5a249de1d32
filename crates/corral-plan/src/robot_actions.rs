//! Robot pushes shared by the robot-centric planners (ILS, kdRRF, MCTS): where a push aimed
//! at an object starts, and how far each object is from its goal.

use corral_core::math::{Pose2, Vec2};
use corral_core::plan::RobotPush;
use corral_core::scene::State;
use corral_core::task::Task;
use corral_sim::RapierPushModel;

/// A straight push on object `i` along world direction `dir`, `length` beyond first
/// contact, starting behind the object — its bounding circle, the pusher's depth and
/// `clearance` — with lateral offset `offset` from the line through the object's centre.
pub fn push_behind(
    task: &Task,
    s: &State,
    i: usize,
    dir: f64,
    offset: f64,
    length: f64,
    clearance: f64,
) -> RobotPush {
    let p = s.position(i);
    let u = Vec2::from_angle(dir);
    let back = task.objects[i].shape.bounding_radius() + task.pusher.depth() + clearance;
    let start = p - u * back + u.perp() * offset;
    // the pusher meets the object after about `back − half size`; push `length` beyond
    let travel = back - task.objects[i].shape.size() / 2.0 + length;
    RobotPush {
        object: Some(task.objects[i].id),
        start: Pose2::from_parts(start, dir),
        path: vec![Pose2::from_parts(start + u * travel, dir)],
    }
}

/// Where the pusher cannot be lowered at `u`'s start (its footprint overlaps an object or
/// an obstacle: a wide pusher, or an object among neighbours), moves the start back along
/// the push line by `step` at a time, at most `steps` times, as a robot approaching from
/// farther away would; the path's end stays. Returns whether the start is free.
pub fn back_off_until_free(
    model: &RapierPushModel,
    s: &State,
    u: &mut RobotPush,
    step: f64,
    steps: usize,
) -> bool {
    let Some(end) = u.path.last() else {
        return false;
    };
    let dir = (end.position() - u.start.position()).angle();
    let back = Vec2::from_angle(dir) * step;
    for _ in 0..steps {
        if !model.blocked(s, &u.start) {
            return true;
        }
        u.start = Pose2::from_parts(u.start.position() - back, u.start.theta);
    }
    !model.blocked(s, &u.start)
}

/// How far each object is from where the goal wants it (m): its goal distance
/// ([`Goal::goal_distances`](corral_core::goal::Goal::goal_distances)) when the goal has
/// explicit targets, else — clusters — its distance to its attractor (the centroid of the
/// rest of its class). Used to choose which object to push.
pub fn off_goal(task: &Task, s: &State) -> Vec<f64> {
    task.goal.goal_distances(task, s).unwrap_or_else(|| {
        (0..s.len())
            .map(|i| {
                task.goal
                    .attractor(task, s, i)
                    .map_or(0.0, |a| a.dist(s.position(i)))
            })
            .collect()
    })
}

/// The largest distance any object lies from its pose in `b` (m); the prediction error of
/// a plan whose predicted end is `a` when `b` is observed.
pub fn max_deviation(a: &State, b: &State) -> f64 {
    a.poses
        .iter()
        .zip(&b.poses)
        .map(|(p, q)| p.position().dist(q.position()))
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_push_starts_behind_its_object_and_ends_past_it() {
        let task = Task::load("test/sort-4", Some(0)).unwrap();
        let s = &task.initial;
        let u = push_behind(&task, s, 0, 0.3, 0.0, 0.05, 0.004);
        let p = s.position(0);
        let d0 = u.start.position().dist(p);
        let r = task.objects[0].shape.bounding_radius() + task.pusher.depth();
        assert!((d0 - r - 0.004).abs() < 1e-12);
        let end = u.path[0].position();
        // the path passes through the object's centre along the direction
        assert!((((end - u.start.position()).angle()) - 0.3).abs() < 1e-9);
        // and ends `length` past first contact: the pusher's front then sits `length` beyond
        // where it met the object's near face
        let half = task.objects[0].shape.size() / 2.0;
        assert!(
            (end.dist(p) - (0.05 - half)).abs() < 1e-9,
            "{}",
            end.dist(p)
        );
    }

    #[test]
    fn off_goal_is_zero_at_the_goal_and_defined_for_clusters() {
        let task = Task::load("ocp/sort-nogoal-L2-N20", Some(1)).unwrap();
        let d = off_goal(&task, &task.initial);
        assert_eq!(d.len(), task.len());
        assert!(d.iter().all(|x| x.is_finite() && *x > 0.0));
        let t2 = Task::load("test/sort-4", Some(0)).unwrap();
        let d2 = off_goal(&t2, &t2.initial);
        let at_goal = t2.goal.report(&t2, &t2.initial);
        for (k, ok) in at_goal.at_goal.iter().enumerate() {
            if *ok {
                assert_eq!(d2[k], 0.0);
            }
        }
        assert_eq!(max_deviation(&t2.initial, &t2.initial), 0.0);
    }
}

//! A memo of PUSH's physics rollouts, so that NRS's backtracking does not simulate the same
//! push twice.
//!
//! Alg. 1 backtracks over the order of its placements. In an open scene most placements do
//! not touch one another, so a branch that places objects 3 and 5 before object 2 pushes
//! object 2 exactly as the branch that placed 5 and then 3 did: the same docking pose,
//! the same transit and path, and a model world that differs only in where two objects far
//! away came to rest. Such rollouts made most of NRS's planning time on ten open-space
//! objects (the same failing push of one object simulated 129 times in one search).
//!
//! PUSH checks the end-effector's transit to the docking pose on its own and starts the
//! push's rollout in a world with the end-effector lowered at the docking pose, so a push
//! does not depend on where the end-effector came from. An entry keeps a rollout's inputs
//! (the start state, the chain, its target, the docking pose and the waypoints) and what
//! it returned. A
//! later push with the same inputs, bit for bit, reuses it when every object whose pose
//! differs lies clear of everything the rollout touched, at its old pose and at its new
//! one: farther than [`CLEARANCE`] beyond the end-effector's swept path and the chain
//! ahead of it, and beyond the start-to-end segment of every object the rollout moved.
//! An object that clear of the action was never in contact in the rollout: its body slept
//! throughout, and rapier solves each island of touching bodies on its own, so the reused
//! outcome is the one a new rollout would produce. Those objects keep their new poses, as
//! the world reads them back ([`corral_sim::resting_pose`]).
//!
//! The memo is exact, not an approximation: `nrs_plans_the_same_with_and_without_its_rollout_memo`
//! (in `tests/nrs.rs`) compares whole plans with it on and off, step for step.

use corral_core::geometry::point_segment_distance;
use corral_core::math::{Pose2, Vec2};
use corral_core::scene::State;
use corral_core::task::Task;
use std::collections::HashMap;

/// Room kept between an object whose pose differs from a reused rollout's and anything
/// that rollout touched (m), beyond the object's bounding radius and the reach of the
/// pusher or of the moved object.
pub(crate) const CLEARANCE: f64 = 0.05;

/// At most this many rollouts are kept per planning call; later ones are not memoised.
const CAPACITY: usize = 20_000;

/// What a rollout of PUSH returned.
#[derive(Debug, Clone)]
pub(crate) enum Rolled {
    /// The pusher could not be lowered at the docking pose (`docked_world`).
    NotDocked,
    /// The policy ran.
    Pushed(Pushed),
}

/// The end of a rollout in which the policy pushed.
#[derive(Debug, Clone)]
pub(crate) struct Pushed {
    /// Whether the policy reached the last waypoint.
    pub(crate) reached: bool,
    /// The model world's state at the end.
    pub(crate) state: State,
    /// The end-effector's pose at the end.
    pub(crate) ee: Pose2,
    /// The end-effector's poses after each action.
    pub(crate) ee_path: Vec<Pose2>,
    /// End-effector travel (m): the push's; PUSH adds the transit's.
    pub(crate) travel: f64,
}

/// The inputs of a push's rollout besides the world's state, bit for bit. The transit to
/// the docking pose is not one: it is checked on its own, and the push starts from the
/// docking pose.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub(crate) struct RolloutKey(Vec<u64>);

impl RolloutKey {
    /// The key of pushing `chain` to `target` along `waypoints` from `dock` (`join`: the
    /// push joins the chain to a new object).
    pub(crate) fn new(
        chain: &[usize],
        target: &Pose2,
        join: bool,
        dock: &Pose2,
        waypoints: &[Pose2],
    ) -> Self {
        let mut k = Vec::with_capacity(3 + chain.len() + 3 * (2 + waypoints.len()));
        k.push(chain.len() as u64);
        k.extend(chain.iter().map(|&c| c as u64));
        k.push(u64::from(join));
        for p in [target, dock] {
            push_pose(&mut k, p);
        }
        k.push(waypoints.len() as u64);
        waypoints.iter().for_each(|p| push_pose(&mut k, p));
        Self(k)
    }
}

fn push_pose(k: &mut Vec<u64>, p: &Pose2) {
    k.extend([p.x.to_bits(), p.y.to_bits(), p.theta.to_bits()]);
}

fn same(a: &Pose2, b: &Pose2) -> bool {
    a.x.to_bits() == b.x.to_bits()
        && a.y.to_bits() == b.y.to_bits()
        && a.theta.to_bits() == b.theta.to_bits()
}

/// One memoised rollout.
#[derive(Debug)]
struct Entry {
    /// The state it started from.
    start: Vec<Pose2>,
    outcome: Rolled,
    /// The end-effector's swept path: the docking pose, then the push.
    swept: Vec<Vec2>,
    /// How far from `swept` the rollout may have reached: the pusher's reach and the length
    /// of the chain ahead of it (m).
    reach: f64,
    /// Each object the rollout moved: its start and end positions and bounding radius.
    moved: Vec<(Vec2, Vec2, f64)>,
}

impl Entry {
    /// Whether the objects of `state` whose poses differ from the entry's start all lie clear
    /// of what the rollout touched, at both poses.
    fn fits(&self, task: &Task, state: &State) -> bool {
        self.start.len() == state.len()
            && self
                .start
                .iter()
                .zip(&state.poses)
                .enumerate()
                .all(|(k, (a, b))| {
                    same(a, b) || {
                        let r = task.objects[k].shape.bounding_radius();
                        [a.position(), b.position()]
                            .into_iter()
                            .all(|p| self.clear_of(p, r))
                    }
                })
    }

    /// Whether a disk at `p` of radius `r` lies clear of what the rollout touched.
    fn clear_of(&self, p: Vec2, r: f64) -> bool {
        let swept_clear = match self.swept.as_slice() {
            [] => true,
            [q] => p.dist(*q) > r + self.reach + CLEARANCE,
            s => s
                .windows(2)
                .all(|w| point_segment_distance(p, w[0], w[1]) > r + self.reach + CLEARANCE),
        };
        swept_clear
            && self
                .moved
                .iter()
                .all(|&(a, b, rm)| point_segment_distance(p, a, b) > r + rm + CLEARANCE)
    }
}

/// PUSH's memo of rollouts within one planning call.
#[derive(Debug, Default)]
pub(crate) struct RolloutMemo {
    entries: HashMap<RolloutKey, Vec<Entry>>,
    len: usize,
}

impl RolloutMemo {
    /// The outcome of the rollout with inputs `key` from `state`, if one fits
    /// ([`Entry::fits`]), with the objects whose poses differ where `state` has them.
    pub(crate) fn get(&self, key: &RolloutKey, task: &Task, state: &State) -> Option<Rolled> {
        let entry = self
            .entries
            .get(key)?
            .iter()
            .find(|e| e.fits(task, state))?;
        Some(match &entry.outcome {
            Rolled::NotDocked => Rolled::NotDocked,
            Rolled::Pushed(p) => {
                let mut p = p.clone();
                for (k, (a, b)) in entry.start.iter().zip(&state.poses).enumerate() {
                    if !same(a, b) {
                        p.state.poses[k] = corral_sim::resting_pose(b);
                    }
                }
                Rolled::Pushed(p)
            }
        })
    }

    /// Keeps `outcome`, the rollout with inputs `key` from `state` pushing `chain` from
    /// `dock`.
    pub(crate) fn insert(
        &mut self,
        key: RolloutKey,
        task: &Task,
        state: &State,
        chain: &[usize],
        dock: &Pose2,
        outcome: Rolled,
    ) {
        if self.len >= CAPACITY {
            return;
        }
        let mut swept: Vec<Vec2> = vec![dock.position()];
        let mut moved = Vec::new();
        if let Rolled::Pushed(p) = &outcome {
            swept.extend(p.ee_path.iter().map(Pose2::position));
            for (k, (a, b)) in state.poses.iter().zip(&p.state.poses).enumerate() {
                if !same(&corral_sim::resting_pose(a), b) {
                    let r = task.objects[k].shape.bounding_radius();
                    moved.push((a.position(), b.position(), r));
                }
            }
        }
        let reach = task.pusher.reach()
            + chain
                .iter()
                .map(|&k| 2.0 * task.objects[k].shape.bounding_radius())
                .sum::<f64>();
        self.len += 1;
        self.entries.entry(key).or_default().push(Entry {
            start: state.poses.clone(),
            outcome,
            swept,
            reach,
            moved,
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn task() -> Task {
        Task::load("nrs/open-space-4", Some(1)).expect("catalog task")
    }

    fn pushed(state: &State, ee_path: Vec<Pose2>) -> Rolled {
        Rolled::Pushed(Pushed {
            reached: true,
            state: state.clone(),
            ee: ee_path.last().copied().unwrap_or_default(),
            ee_path,
            travel: 1.0,
        })
    }

    #[test]
    fn a_rollout_is_reused_only_when_the_objects_that_differ_lie_clear_of_it() {
        let task = task();
        let start = State::new(vec![
            Pose2::new(0.0, 0.0, 0.0),
            Pose2::new(0.5, 0.0, 0.0),
            Pose2::new(-0.8, 0.8, 0.0),
            Pose2::new(0.8, -0.8, 0.0),
        ]);
        // object 0 pushed from x = 0 to x = 0.3, the pusher sweeping behind it
        let mut end = State::new(start.poses.iter().map(corral_sim::resting_pose).collect());
        end.poses[0] = Pose2::new(0.3, 0.0, 0.0);
        let sweep: Vec<Pose2> = (0..=30)
            .map(|i| Pose2::new(-0.1 + 0.01 * f64::from(i), 0.0, 0.0))
            .collect();
        let key = RolloutKey::new(&[0], &end.poses[0], false, &sweep[0], &sweep);
        let mut memo = RolloutMemo::default();
        memo.insert(
            key.clone(),
            &task,
            &start,
            &[0],
            &sweep[0],
            pushed(&end, sweep.clone()),
        );

        // the same state: reused as it is
        let Some(Rolled::Pushed(p)) = memo.get(&key, &task, &start) else {
            panic!("an identical rollout is reused");
        };
        assert!(same(&p.state.poses[0], &end.poses[0]));

        // object 2 elsewhere, far from the push: reused, with object 2 where it now is
        let mut far = start.clone();
        far.poses[2] = Pose2::new(-0.7, 0.6, 1.0);
        let Some(Rolled::Pushed(p)) = memo.get(&key, &task, &far) else {
            panic!("a rollout is reused when only far objects differ");
        };
        assert!(same(
            &p.state.poses[2],
            &corral_sim::resting_pose(&far.poses[2])
        ));
        assert!(same(&p.state.poses[0], &end.poses[0]));

        // object 1 moved next to the pushed object's way: not reused
        let mut near = start.clone();
        near.poses[1] = Pose2::new(0.45, 0.1, 0.0);
        assert!(memo.get(&key, &task, &near).is_none());

        // object 3 moved from far away onto the push's path: not reused either
        let mut onto = start.clone();
        onto.poses[3] = Pose2::new(0.2, 0.15, 0.0);
        assert!(memo.get(&key, &task, &onto).is_none());

        // another push (its key differs): not reused
        let other = RolloutKey::new(&[1], &end.poses[0], false, &sweep[0], &sweep);
        assert!(memo.get(&other, &task, &start).is_none());
    }
}

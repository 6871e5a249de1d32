//! krrt's PUSH: a kinodynamic RRT over end-effector controls simulated through physics
//! (King et al., [25] in paper 000), in place of the policy.

use super::*;

impl Pusher<'_> {
    /// krrt's replacement of the policy: a kinodynamic RRT over short end-effector controls
    /// from the docked world, each simulated from a freshly built world (exact branching).
    /// Returns the end-effector path to the node that reached the target, or else to the
    /// node nearest it when that gained `krrt_min_progress`, leaving `w` at its end; `None`
    /// when neither.
    pub(super) fn krrt(
        &mut self,
        w: &mut ExecutionWorld,
        chain: &[usize],
        target: &Pose2,
    ) -> Option<KrrtPath> {
        let front = *chain.last()?;
        let g = self.goals[front];
        let tol_p = g.position_tolerance;
        let tol_r = g.rotation_tolerance;
        struct Node {
            state: State,
            ee: Pose2,
            parent: usize,
        }
        let mut nodes = vec![Node {
            state: w.true_state(),
            ee: w.pusher_pose(),
            parent: usize::MAX,
        }];
        let close = |s: &State| {
            s.poses[front].position().dist(target.position()) <= tol_p
                && symmetric_angle_diff(s.poses[front].theta, target.theta, g.symmetry).abs()
                    <= tol_r
        };
        let metric = |s: &State, q: &Pose2| {
            s.poses[front].position().dist(q.position())
                + KRRT_ANGLE_WEIGHT
                    * symmetric_angle_diff(s.poses[front].theta, q.theta, g.symmetry).abs()
        };
        // the tree's node nearest `q` by `metric` (the root of an empty tree)
        let nearest = |nodes: &[Node], q: &Pose2| {
            (0..nodes.len())
                .min_by(|&a, &b| metric(&nodes[a].state, q).total_cmp(&metric(&nodes[b].state, q)))
                .unwrap_or(0)
        };
        let start_pos = nodes[0].state.poses[front].position();
        let span = start_pos.dist(target.position()) * 0.5 + 0.1;
        let mid = start_pos.lerp(target.position(), 0.5);
        let mut found = None;
        // the tree's least distance to the target, and whether the node that set it is to be
        // expanded toward the target next (`krrt_greedy`)
        let mut best_to_target = metric(&nodes[0].state, target);
        let mut greedy = false;
        for _ in 0..self.params.krrt_nodes {
            if self.budget.exhausted(&self.counters) {
                break;
            }
            let sample = if std::mem::take(&mut greedy) || self.rng.random::<f64>() < KRRT_GOAL_BIAS
            {
                *target
            } else {
                Pose2::new(
                    mid.x + self.rng.random_range(-span..=span),
                    mid.y + self.rng.random_range(-span..=span),
                    self.rng
                        .random_range(-std::f64::consts::PI..std::f64::consts::PI),
                )
            };
            let near = nearest(&nodes, &sample);
            let mut best: Option<(State, Pose2, f64)> = None;
            // the steering control (the end-effector moved so the front object heads for the
            // sample, see `krrt_pursuit`) and random ones; the outcome nearest the sample is kept
            // and, with `krrt_heading_control`, the second control by the heading rule
            let steer = |pursuit: f64| {
                let ee = nodes[near].ee;
                let fp = nodes[near].state.poses[front];
                let rel = (sample.position() - fp.position()).rotated(-ee.theta);
                let heading = symmetric_angle_diff(fp.theta, sample.theta, g.symmetry);
                let (forward, turn) = if pursuit > 0.0 {
                    let far = (rel.norm() / pursuit).min(1.0);
                    (rel.norm(), far * rel.y.atan2(rel.x) + (1.0 - far) * heading)
                } else {
                    (rel.x, heading)
                };
                (
                    forward.clamp(0.005, 0.04),
                    (0.5 * rel.y).clamp(-0.01, 0.01),
                    turn.clamp(-10f64.to_radians(), 10f64.to_radians()),
                )
            };
            let pursuit = self.params.krrt_pursuit;
            let both = pursuit > 0.0 && self.params.krrt_heading_control;
            for c in 0..self.params.krrt_controls {
                let (forward, lateral, rot) = if c == 0 {
                    steer(pursuit)
                } else if c == 1 && both {
                    steer(0.0)
                } else {
                    (
                        self.rng.random_range(0.005..=0.04),
                        self.rng.random_range(-0.01..=0.01),
                        self.rng
                            .random_range(-10f64.to_radians()..=10f64.to_radians()),
                    )
                };
                let mut sim = ExecutionWorld::new(
                    self.task,
                    &nodes[near].state,
                    self.world.clone(),
                    self.seed,
                );
                if !place_down(&mut sim, nodes[near].ee) {
                    continue;
                }
                let ee = nodes[near].ee;
                let v = Vec2::new(forward, lateral).rotated(ee.theta);
                let dur = (v.norm() / sim.params().push_speed)
                    .max(rot.abs())
                    .max(1e-3);
                sim.command_velocity(v / dur, rot / dur, dur);
                self.counters.rollouts += 1;
                self.counters.sim_steps += sim.totals().steps;
                let s = sim.true_state();
                if !self.task.valid(&s) {
                    continue;
                }
                let d = metric(&s, &sample);
                if best.as_ref().is_none_or(|b| d < b.2) {
                    best = Some((s, sim.pusher_pose(), d));
                }
            }
            let Some((s, ee, _)) = best else { continue };
            let done = close(&s);
            let to_target = metric(&s, target);
            if to_target < best_to_target {
                best_to_target = to_target;
                greedy = self.params.krrt_greedy;
            }
            nodes.push(Node {
                state: s,
                ee,
                parent: near,
            });
            self.counters.nodes += 1;
            if done {
                found = Some(nodes.len() - 1);
                break;
            }
        }
        if trace_on() {
            let (mut dp, mut dr) = (f64::INFINITY, f64::INFINITY);
            for n in &nodes {
                let d = n.state.poses[front].position().dist(target.position());
                if d < dp {
                    dp = d;
                    dr = symmetric_angle_diff(n.state.poses[front].theta, target.theta, g.symmetry)
                        .abs();
                }
            }
            trace(format_args!(
                "krrt {chain:?}: {} after {} nodes; nearest {:.3} m, {:.1} deg off; start {:.3} m",
                if found.is_some() { "reached" } else { "failed" },
                nodes.len(),
                dp,
                dr.to_degrees(),
                start_pos.dist(target.position())
            ));
        }
        // a tree that did not reach the target ends at its node nearest it, when that is
        // `krrt_min_progress` nearer than the start: PUSH docks again from there
        let (end, reached) = match found {
            Some(k) => (k, true),
            None => {
                let k = nearest(&nodes, target);
                let gained = metric(&nodes[0].state, target) - metric(&nodes[k].state, target);
                if gained < self.params.krrt_min_progress {
                    return None;
                }
                (k, false)
            }
        };
        let mut k = end;
        let mut path = Vec::new();
        while nodes[k].parent != usize::MAX {
            path.push(nodes[k].ee);
            k = nodes[k].parent;
        }
        path.reverse();
        // replay the controls in the docked world so it ends where the tree did
        w.push_path(&path);
        Some(KrrtPath { path, reached })
    }
}

/// krrt's distance of a state to a target: metres of the front object's position plus this
/// many metres per radian off the target's heading (modulo the goal's symmetry).
const KRRT_ANGLE_WEIGHT: f64 = 0.05;

/// Share of krrt's expansions toward the target itself (goal bias).
const KRRT_GOAL_BIAS: f64 = 0.3;

/// What krrt's kinodynamic RRT returns: the end-effector path to the node it ends at, and
/// whether that node reached the target (else it is the tree's node nearest the target).
pub(super) struct KrrtPath {
    pub(super) path: Vec<Pose2>,
    pub(super) reached: bool,
}

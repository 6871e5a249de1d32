//! MCTS: Monte Carlo tree search (UCT) over robot pushes, after Song, Haustein, Yuan, Hang,
//! Wang, Kragic and Stork, "Multi-object rearrangement with Monte Carlo tree search: a case
//! study on planar nonprehensile sorting" (IROS 2020; \[20\] in paper 002, Sec. VII).
//!
//! Each planning cycle searches from the observed arrangement and returns **one** push —
//! the root's most visited child — which the closed loop executes before searching again,
//! as \[20\] does. One iteration:
//!
//! 1. **Selection** by UCB1, `Q/N + c·√(ln N_parent / N)`, down to a node that may still
//!    grow a child. Children are added by progressive widening: a node visited `N` times
//!    may have `⌈widen_c · N^widen_alpha⌉` children (at most `max_children`), because the
//!    push space is continuous.
//! 2. **Expansion**: a push drawn from the rollout policy, simulated in the
//!    robot-in-the-loop model; invalid pushes (an object leaves the workspace, the pusher
//!    cannot be lowered) are redrawn.
//! 3. **Rollout**: `rollout_depth` pushes of the rollout policy from the new node.
//! 4. **Backup** of the discounted reward `γ^d · R(s)` of the rollout's last arrangement,
//!    where `R(s) = (h(root) − h(s)) / h(root)` clipped to \[−1, 1\] (1 at the goal) and h
//!    is the task's heuristic — for sorting, paper 002's clustering heuristic, which the
//!    paper modelled on \[20\]'s reward.
//!
//! **The rollout policy is hand-written**, not \[20\]'s network learned from images: it
//! picks an object in proportion to how far it is from its goal (its goal distance, or for
//! clusters its distance to the centroid of the rest of its class), and pushes it from
//! behind toward that goal or centroid, with Gaussian noise in direction and contact offset
//! (the tree's expansions use the full noise, rollouts `rollout_noise` of it); of
//! `policy_candidates` such pushes it takes the one whose swept band holds the fewest
//! objects it should not move (another class's, or one already at its goal) and the most
//! same-class objects it may sweep along — geometry only, no physics; where the pusher
//! cannot be lowered right behind the object it starts up to `approach_steps` half object
//! sizes farther back on the same line. For clusters
//! the push stops short of the centroid by `cluster_standoff` object sizes, so it joins
//! the class instead of scattering it. With the task option `pusher = { type =
//! "three-finger", … }` (\[20\]'s pusher) the same push sweeps the neighbours it meets.
//!
//! **Stopping rules** (paper 002 Sec. VII-C, after \[20\]): the planner gives up
//! ([`PlanStatus::GaveUp`]) when no object was touched in `stall_actions` consecutive
//! executed actions (an observed displacement below `touch_tolerance`), or when the
//! relative improvement of the observed reward over the last `reward_window` actions is
//! below `reward_threshold`: the best reward of the last `reward_window` actions is compared
//! with the best before them. The papers give neither the window nor how rewards are
//! compared; a one-action window would stop at the first push that happens not to help,
//! so corral uses the touch rule's 15 and the best values, which Γ's noise does not move.

use crate::params::MctsParams;
use crate::robot_actions::{back_off_until_free, max_deviation, off_goal, push_behind};
use corral_core::goal::GoalTerm;
use corral_core::plan::{Plan, RobotPush};
use corral_core::planner::{
    trivial_outcome, Budget, Counters, PlanObserver, PlanOutcome, PlanStatus, Planner, Problem,
};
use corral_core::rng::{stream_with, weighted_index, Rng, Stream};
use corral_core::scene::State;
use corral_core::task::Task;
use corral_sim::{RapierPushModel, RobotCentricModel};
use rand_distr::{Distribution, Normal};
use std::time::Instant;

/// A node of the search tree.
#[derive(Debug, Clone)]
struct Node {
    state: State,
    push: Option<RobotPush>,
    children: Vec<usize>,
    visits: u32,
    value: f64,
    terminal: bool,
}

/// The MCTS planner. It keeps the observed history of one run for its stopping rules (a
/// cycle numbered 0 starts a new run).
pub struct MctsPlanner {
    params: MctsParams,
    model: RapierPushModel,
    scale: f64,
    /// Observed heuristic at the start of every cycle of this run.
    history: Vec<f64>,
    last_start: Option<State>,
    untouched: usize,
}

impl MctsPlanner {
    /// MCTS for `task`.
    pub fn new(task: &Task, params: MctsParams) -> Self {
        Self {
            model: RapierPushModel::new(task, params.physics.clone()),
            scale: task.object_scale(),
            params,
            history: Vec::new(),
            last_start: None,
            untouched: 0,
        }
    }

    /// The parameters.
    pub fn params(&self) -> &MctsParams {
        &self.params
    }

    /// The hand-written policy: `policy_candidates` pushes on an off-goal object toward its
    /// goal, with the direction and offset noise scaled by `noise`; the one whose swept
    /// band disturbs the fewest objects it should not ([`Self::sweep_score`]) is taken.
    fn policy(&self, task: &Task, s: &State, noise: f64, rng: &mut Rng) -> Option<RobotPush> {
        let d = off_goal(task, s);
        let total = d.iter().filter(|x| **x > 0.0).sum();
        let i = weighted_index(&d, total, rng)?;
        let mut best: Option<(RobotPush, f64)> = None;
        for _ in 0..self.params.policy_candidates.max(1) {
            let (u, free) = self.candidate(task, s, i, noise, rng)?;
            let score = if free {
                Self::sweep_score(task, s, i, &u, &d)
            } else {
                f64::INFINITY
            };
            if best.as_ref().is_none_or(|b| score < b.1) {
                best = Some((u, score));
            }
        }
        best.map(|b| b.0)
    }

    /// A geometric score of push `u` on object `i` (lower is better, no physics): the
    /// objects in the band the pusher sweeps (its reach to either side, from the start to
    /// the end of the path) that the push should leave alone — another class's, for
    /// clusters, or one already at its goal — count 1; off-goal objects of `i`'s class
    /// count −0.5, since sweeping them along is what the three-finger pusher is for.
    fn sweep_score(task: &Task, s: &State, i: usize, u: &RobotPush, d: &[f64]) -> f64 {
        let Some(end) = u.path.last() else {
            return f64::INFINITY;
        };
        let a = u.start.position();
        let v = end.position() - a;
        let len = v.norm();
        if len < 1e-9 {
            return 0.0;
        }
        let (dir, n) = (v / len, v.perp() / len);
        let half = task.pusher.reach();
        let clustered = !task.goal.has_explicit_targets();
        let class = task.objects[i].class;
        let mut score = 0.0;
        for (j, dj) in d.iter().enumerate() {
            if j == i {
                continue;
            }
            let r = task.objects[j].shape.bounding_radius();
            let q = s.position(j) - a;
            let (along, lateral) = (q.dot(dir), q.dot(n).abs());
            if along < -r || along > len + r || lateral > half + r {
                continue;
            }
            let same = task.objects[j].class == class;
            if (clustered && !same) || (!clustered && *dj <= 0.0) {
                score += 1.0;
            } else if same && *dj > 0.0 {
                score -= 0.5;
            }
        }
        score
    }

    /// One noisy push of object `i` toward its goal or class centroid, and whether the
    /// pusher can be lowered at its start.
    fn candidate(
        &self,
        task: &Task,
        s: &State,
        i: usize,
        noise: f64,
        rng: &mut Rng,
    ) -> Option<(RobotPush, bool)> {
        let p = s.position(i);
        let target = task.goal.attractor(task, s, i)?;
        let to = target - p;
        let n_dir = Normal::new(0.0, (self.params.direction_sigma * noise).max(1e-9)).ok()?;
        let n_off = Normal::new(
            0.0,
            (self.params.offset_sigma * noise * self.scale).max(1e-9),
        )
        .ok()?;
        let dir = to.angle() + n_dir.sample(rng);
        let clustered = task
            .goal
            .terms
            .iter()
            .any(|t| matches!(t, GoalTerm::Clusters(_)) && t.involves(i));
        let length = if clustered {
            (to.norm() - self.params.cluster_standoff * self.scale).max(0.25 * self.scale)
        } else {
            to.norm() + self.params.overshoot * self.scale
        }
        .min(self.params.max_push * self.scale);
        let mut u = push_behind(
            task,
            s,
            i,
            dir,
            n_off.sample(rng),
            length,
            self.params.clearance,
        );
        let free = back_off_until_free(
            &self.model,
            s,
            &mut u,
            0.5 * self.scale,
            self.params.approach_steps,
        );
        Some((u, free))
    }

    /// `R(s)`: the relative heuristic improvement over the root, clipped to \[−1, 1\].
    fn reward(task: &Task, h_root: f64, s: &State) -> f64 {
        if task.goal.satisfied(task, s) {
            return 1.0;
        }
        ((h_root - task.goal.heuristic(task, s)) / h_root.max(1e-9)).clamp(-1.0, 1.0)
    }

    /// The Sec. VII-C stopping rules on the observed history; `Some(reason)` to give up.
    fn stopping_rule(&mut self, cycle: u64, task: &Task, start: &State) -> Option<String> {
        if cycle == 0 {
            self.history.clear();
            self.untouched = 0;
            self.last_start = None;
        }
        if let Some(prev) = &self.last_start {
            if prev.len() == start.len() && max_deviation(prev, start) < self.params.touch_tolerance
            {
                self.untouched += 1;
            } else {
                self.untouched = 0;
            }
        }
        self.last_start = Some(start.clone());
        let h = task.goal.heuristic(task, start);
        self.history.push(h);
        if self.untouched >= self.params.stall_actions {
            return Some(format!(
                "MCTS stopping rule: no object touched in {} consecutive actions",
                self.untouched
            ));
        }
        // the best (lowest) heuristic within the last `w` actions against the best before:
        // Γ's pushes undo each other often enough that a comparison of single values would
        // fire on noise
        let w = self.params.reward_window;
        if w > 0 && self.history.len() > w {
            let split = self.history.len() - w;
            let best = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
            let (before, recent) = (best(&self.history[..split]), best(&self.history[split..]));
            let gain = (before - recent) / before.abs().max(1e-9);
            if gain < self.params.reward_threshold {
                return Some(format!(
                    "MCTS stopping rule: the reward improved by {:.2} % over the last {w} \
                     actions (threshold {:.2} %)",
                    100.0 * gain,
                    100.0 * self.params.reward_threshold
                ));
            }
        }
        None
    }

    /// Simulates `u` from `s`, counting it; `None` when the push is invalid.
    fn simulate(&self, s: &State, u: &RobotPush, c: &mut Counters) -> Option<State> {
        let r = self.model.simulate_push(s, u, None);
        c.expansions += 1;
        c.rollouts += 1;
        c.sim_steps += r.steps as u64;
        if r.valid() {
            Some(r.state)
        } else {
            c.invalid_rollouts += 1;
            None
        }
    }

    /// How many children a node visited `visits` times may have.
    fn allowed_children(&self, visits: u32) -> usize {
        let k = (self.params.widen_c * (visits.max(1) as f64).powf(self.params.widen_alpha)).ceil();
        (k as usize).clamp(1, self.params.max_children.max(1))
    }
}

impl Planner for MctsPlanner {
    fn name(&self) -> &'static str {
        "mcts"
    }

    fn solve(
        &mut self,
        problem: &Problem<'_>,
        budget: &Budget,
        observer: &mut dyn PlanObserver,
    ) -> PlanOutcome {
        let t0 = Instant::now();
        let task = problem.task;
        let start = problem.start;
        let mut c = Counters {
            cycles: 1,
            ..Counters::default()
        };
        let finish = |status, plan, h, c, msg| PlanOutcome::timed(status, plan, h, c, t0, msg);
        if let Some(out) = trivial_outcome(task, start, t0) {
            return out;
        }
        let h_root = task.goal.heuristic(task, start);
        if let Some(reason) = self.stopping_rule(problem.cycle, task, start) {
            return finish(PlanStatus::GaveUp, Plan::default(), h_root, c, Some(reason));
        }
        let mut rng = stream_with(problem.seed, Stream::Planner, problem.cycle);
        let mut tree = vec![Node {
            state: start.clone(),
            push: None,
            children: Vec::new(),
            visits: 0,
            value: 0.0,
            terminal: false,
        }];
        c.nodes += 1;
        let p = &self.params;
        let mut in_budget = true;
        'search: for _ in 0..p.iterations {
            // selection with progressive widening
            let mut path = vec![0usize];
            let mut leaf = 0usize;
            loop {
                let n = &tree[leaf];
                if n.terminal {
                    break;
                }
                if n.children.len() < self.allowed_children(n.visits) {
                    let mut child = None;
                    for _ in 0..p.expansion_tries.max(1) {
                        if budget.exhausted(&c) {
                            in_budget = false;
                            break 'search;
                        }
                        let s = tree[leaf].state.clone();
                        let Some(u) = self.policy(task, &s, 1.0, &mut rng) else {
                            break;
                        };
                        if let Some(next) = self.simulate(&s, &u, &mut c) {
                            child = Some((u, next));
                            break;
                        }
                    }
                    if let Some((u, next)) = child {
                        let terminal = task.goal.satisfied(task, &next);
                        tree.push(Node {
                            state: next,
                            push: Some(u),
                            children: Vec::new(),
                            visits: 0,
                            value: 0.0,
                            terminal,
                        });
                        c.nodes += 1;
                        let k = tree.len() - 1;
                        tree[leaf].children.push(k);
                        path.push(k);
                        leaf = k;
                        break;
                    }
                    if tree[leaf].children.is_empty() {
                        break;
                    }
                }
                // UCB1 over the children
                let ln_n = (tree[leaf].visits.max(1) as f64).ln();
                let best = tree[leaf].children.iter().copied().max_by(|&a, &b| {
                    let ucb = |k: usize| {
                        let m = &tree[k];
                        if m.visits == 0 {
                            f64::INFINITY
                        } else {
                            m.value / m.visits as f64
                                + p.exploration * (ln_n / m.visits as f64).sqrt()
                        }
                    };
                    ucb(a).total_cmp(&ucb(b))
                });
                match best {
                    Some(k) => {
                        path.push(k);
                        leaf = k;
                    }
                    None => break,
                }
            }
            // rollout from the leaf with the policy
            let mut s = tree[leaf].state.clone();
            let mut depth = 0usize;
            if !tree[leaf].terminal {
                while depth < p.rollout_depth && !task.goal.satisfied(task, &s) {
                    if budget.exhausted(&c) {
                        in_budget = false;
                        break;
                    }
                    let Some(u) = self.policy(task, &s, p.rollout_noise, &mut rng) else {
                        break;
                    };
                    if let Some(next) = self.simulate(&s, &u, &mut c) {
                        s = next;
                    }
                    depth += 1;
                }
            }
            let value = p.discount.powi(depth as i32) * Self::reward(task, h_root, &s);
            for &k in &path {
                tree[k].visits += 1;
                tree[k].value += value;
            }
            if !in_budget {
                break;
            }
        }
        // the most visited child of the root, ties to the higher mean
        let best = tree[0].children.iter().copied().max_by(|&a, &b| {
            let (x, y) = (&tree[a], &tree[b]);
            x.visits.cmp(&y.visits).then(
                (x.value / x.visits.max(1) as f64).total_cmp(&(y.value / y.visits.max(1) as f64)),
            )
        });
        let plan = Plan::from_pushes(
            best.and_then(|k| Some((tree[k].push.clone()?, tree[k].state.clone()))),
        );
        let end = plan.final_prediction().cloned().unwrap_or(start.clone());
        let h = task.goal.heuristic(task, &end);
        if !plan.is_empty() {
            observer.solution_found(&plan, h);
        }
        // a search cut short by the budget is a timeout, with the best push found so far
        let status = if task.goal.satisfied(task, &end) {
            PlanStatus::Exact
        } else if !in_budget {
            PlanStatus::Timeout
        } else {
            PlanStatus::Approximate
        };
        finish(status, plan, h, c, None)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cycle_returns_one_push_that_helps_in_the_model() {
        let task = Task::load("ocp/sort-nogoal-L2-N20", Some(3)).unwrap();
        let mut p = MctsPlanner::new(&task, MctsParams::default());
        let out = p.solve(
            &Problem {
                task: &task,
                start: &task.initial,
                seed: 1,
                cycle: 0,
                pusher: None,
            },
            &Budget::seconds(30.0),
            &mut (),
        );
        assert_eq!(out.plan.steps.len(), 1, "{out:?}");
        assert!(out.counters.rollouts as usize >= p.params().iterations);
        let h0 = task.goal.heuristic(&task, &task.initial);
        let h1 = task
            .goal
            .heuristic(&task, out.plan.final_prediction().unwrap());
        assert!(h1 < h0, "{h0} -> {h1}");
    }

    #[test]
    fn it_gives_up_when_nothing_is_touched_for_15_actions() {
        let task = Task::load("test/sort-4", Some(0)).unwrap();
        let mut p = MctsPlanner::new(&task, MctsParams::default());
        assert!(p.stopping_rule(0, &task, &task.initial).is_none());
        for k in 1..15 {
            assert!(p.stopping_rule(k, &task, &task.initial).is_none(), "{k}");
        }
        let why = p.stopping_rule(15, &task, &task.initial).unwrap();
        assert!(why.contains("no object touched in 15"), "{why}");
        // a new run starts afresh
        assert!(p.stopping_rule(0, &task, &task.initial).is_none());
    }

    #[test]
    fn it_gives_up_when_the_reward_stalls() {
        let task = Task::load("ocp/sort-goals-24", Some(0)).unwrap();
        let mut p = MctsPlanner::new(
            &task,
            MctsParams {
                stall_actions: 1000,
                ..MctsParams::default()
            },
        );
        // every "action" moves object 0 by 2 cm back and forth: touched, but h does not fall
        let mut s = task.initial.clone();
        let mut why = None;
        for k in 0..40u64 {
            s.poses[0].x += if k % 2 == 0 { 0.02 } else { -0.02 };
            if let Some(w) = p.stopping_rule(k, &task, &s) {
                why = Some((k, w));
                break;
            }
        }
        let (k, w) = why.expect("the reward rule fires");
        assert_eq!(k as usize, p.params().reward_window);
        assert!(w.contains("reward improved"), "{w}");
    }

    #[test]
    fn the_three_finger_pusher_sweeps_several_objects() {
        use corral_core::math::Pose2;
        use corral_core::scene::Pusher;
        let mut task = Task::load("ocp/sort-nogoal-L2-N20", Some(0)).unwrap();
        task.pusher = Pusher::THREE_FINGER;
        // three cubes side by side 3 cm apart, a three-finger sweep through all of them
        for (k, y) in [-0.03, 0.0, 0.03].iter().enumerate() {
            task.initial.poses[k] = Pose2::new(0.0, *y, 0.0);
        }
        for k in 3..task.len() {
            task.initial.poses[k] = Pose2::new(-0.2 + 0.02 * k as f64, 0.2, 0.0);
        }
        let m = RapierPushModel::new(&task, corral_sim::PhysicsParams::default());
        let u = RobotPush {
            object: None,
            start: Pose2::new(-0.05, 0.0, 0.0),
            path: vec![Pose2::new(0.08, 0.0, 0.0)],
        };
        let r = m.simulate_push(&task.initial, &u, None);
        assert!(r.valid());
        assert_eq!(r.moved.iter().filter(|m| **m).count(), 3, "{:?}", r.moved);
        for k in 0..3 {
            assert!(r.state.poses[k].x > 0.03, "{k}: {:?}", r.state.poses[k]);
        }
    }
}

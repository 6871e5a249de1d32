//! kdRRF: a kinodynamic rapidly-exploring random forest over robot pushes, after Ren,
//! Chanurungmaneekul, Kavraki and Hang (ICRA 2023; \[26\] in paper 002: "a forest-based
//! kinodynamic planner that enables concurrent exploration from different subspaces of the
//! problem"), interleaved with execution under a dynamic planning horizon (Ren, Kavraki and
//! Hang, IROS 2022; \[25\]).
//!
//! One planning cycle grows a **forest** from the observed arrangement. Each tree has a
//! *focus*: a subspace of the problem — the objects of one class that are off their goal,
//! largest share first, and one tree for every off-goal object — and only pushes on its
//! focus objects grow it. The trees are grown in turn, so they explore concurrently. One
//! expansion of a tree (kinodynamic RRT):
//!
//! 1. **Sample** a target. With probability `goal_bias` it is goal-directed: a focus object
//!    chosen in proportion to its distance from its goal, the tree's node of lowest
//!    heuristic, and the object's goal attractor. Otherwise it explores: a uniform point
//!    in the workspace, a uniform focus object, and the tree's node where that object lies
//!    nearest the point.
//! 2. **Propagate** `controls` random robot controls from that node — a pusher start pose
//!    behind the object at a uniform angle and lateral offset (moved back along the push
//!    line, up to `approach_steps` half object sizes, where the pusher cannot be lowered:
//!    then it pushes the neighbours in the way first), a straight push whose length
//!    (speed × duration at Γ's push speed) is uniform in \[`min_push`, `max_push`\] —
//!    through the robot-in-the-loop physics model.
//! 3. **Keep** the outcome closest to the target (goal-directed: lowest heuristic) among
//!    those that moved an object and left every object valid, as a new node.
//!
//! **Progress and the dynamic horizon.** A cycle ends as soon as some node within the
//! current horizon `H` (pushes from the root) lowers the heuristic h by the fraction
//! `progress` (or reaches the goal); its path is the plan. If `cycle_nodes` nodes bring no
//! such progress, the cycle returns the path to the best node found (if it lowers h at
//! all), and the next cycle may add twice as many nodes (up to 16 × `cycle_nodes` after
//! four stalled cycles in a row). Between cycles `H` adapts, as \[25\] interleaves planning and execution: it grows
//! by one (up to `horizon_max`) after a cycle that found no progress — the search stalled
//! and must look further — and after a plan whose prediction held, and shrinks by one
//! (down to 1) after a plan whose observed outcome deviated from the prediction by more
//! than `deviation_tolerance`, since a long open-loop push sequence is worth less when the
//! model is off.
//!
//! The heuristic is the task's h (paper 002's, the same OCP uses), so kdRRF runs every goal
//! kind, sorting without goal regions included.

use crate::params::KdrrfParams;
use crate::robot_actions::{back_off_until_free, max_deviation, off_goal, push_behind};
use corral_core::plan::{Plan, RobotPush};
use corral_core::planner::{
    trivial_outcome, Budget, Counters, PlanObserver, PlanOutcome, PlanStatus, Planner, Problem,
};
use corral_core::rng::{stream_with, weighted_index, Rng, Stream};
use corral_core::scene::State;
use corral_core::task::Task;
use corral_sim::{RapierPushModel, RobotCentricModel};
use rand::Rng as _;
use std::f64::consts::PI;
use std::time::Instant;

/// A node of one tree.
#[derive(Debug, Clone)]
struct Node {
    state: State,
    h: f64,
    parent: Option<usize>,
    push: Option<RobotPush>,
    depth: usize,
}

/// One tree of the forest: its focus objects and nodes (node 0 is the root).
#[derive(Debug, Clone)]
struct Tree {
    focus: Vec<usize>,
    nodes: Vec<Node>,
}

impl Tree {
    /// The push sequence from the root to node `k`, each with its predicted arrangement.
    fn path_to(&self, mut k: usize) -> Vec<(RobotPush, State)> {
        let mut out = Vec::new();
        while let (Some(p), Some(u)) = (self.nodes[k].parent, &self.nodes[k].push) {
            out.push((u.clone(), self.nodes[k].state.clone()));
            k = p;
        }
        out.reverse();
        out
    }
}

/// The kdRRF planner. It keeps the dynamic horizon across the cycles of one run (a cycle
/// numbered 0 starts a new run).
pub struct KdrrfPlanner {
    params: KdrrfParams,
    model: RapierPushModel,
    scale: f64,
    horizon: usize,
    last_prediction: Option<State>,
    /// Cycles in a row without progress (0: the last cycle made progress).
    stalls: u32,
}

impl KdrrfPlanner {
    /// kdRRF for `task`.
    pub fn new(task: &Task, params: KdrrfParams) -> Self {
        Self {
            model: RapierPushModel::new(task, params.physics.clone()),
            scale: task.object_scale(),
            horizon: params.horizon,
            params,
            last_prediction: None,
            stalls: 0,
        }
    }

    /// The parameters.
    pub fn params(&self) -> &KdrrfParams {
        &self.params
    }

    /// The current planning horizon (pushes).
    pub fn horizon(&self) -> usize {
        self.horizon
    }

    /// Updates the dynamic horizon from what the last plan predicted and what is observed.
    fn adapt_horizon(&mut self, cycle: u64, start: &State) {
        if cycle == 0 {
            self.horizon = self.params.horizon;
            self.last_prediction = None;
            self.stalls = 0;
            return;
        }
        let deviated = self.last_prediction.as_ref().is_some_and(|p| {
            p.len() == start.len() && max_deviation(p, start) > self.params.deviation_tolerance
        });
        if deviated {
            self.horizon = self.horizon.saturating_sub(1).max(1);
        } else if self.stalls > 0 || self.last_prediction.is_some() {
            self.horizon = (self.horizon + 1).min(self.params.horizon_max.max(1));
        }
    }

    /// The forest's focus subspaces: per class, the off-goal objects of that class (largest
    /// summed distance first), then one tree for all off-goal objects; at most `trees`.
    fn focus_groups(&self, task: &Task, s: &State) -> Vec<Vec<usize>> {
        let d = off_goal(task, s);
        let off: Vec<usize> = (0..s.len()).filter(|&i| d[i] > 0.0).collect();
        let all = if off.is_empty() {
            (0..s.len()).collect()
        } else {
            off
        };
        let mut by_class: Vec<(f64, Vec<usize>)> = Vec::new();
        for c in 0..task.classes.len() {
            let g: Vec<usize> = all
                .iter()
                .copied()
                .filter(|&i| task.objects[i].class.0 as usize == c)
                .collect();
            if !g.is_empty() {
                by_class.push((g.iter().map(|&i| d[i]).sum(), g));
            }
        }
        by_class.sort_by(|a, b| b.0.total_cmp(&a.0));
        let mut groups: Vec<Vec<usize>> = Vec::new();
        if by_class.len() > 1 {
            groups.extend(
                by_class
                    .into_iter()
                    .take(self.params.trees.saturating_sub(1))
                    .map(|(_, g)| g),
            );
        }
        groups.push(all);
        groups
    }

    /// A random robot control on object `i`: a straight push from behind at a uniform
    /// angle and offset, of uniform length, started farther back where the pusher cannot
    /// be lowered right behind the object.
    fn random_control(&self, task: &Task, s: &State, i: usize, rng: &mut Rng) -> RobotPush {
        let dir = rng.random_range(-PI..PI);
        let half = self.params.offset_range * self.scale;
        let off = if half > 0.0 {
            rng.random_range(-half..=half)
        } else {
            0.0
        };
        let (lo, hi) = (
            self.params.min_push * self.scale,
            self.params.max_push.max(self.params.min_push) * self.scale,
        );
        let length = if hi > lo {
            rng.random_range(lo..=hi)
        } else {
            lo
        };
        let mut u = push_behind(task, s, i, dir, off, length, self.params.clearance);
        back_off_until_free(
            &self.model,
            s,
            &mut u,
            0.5 * self.scale,
            self.params.approach_steps,
        );
        u
    }

    /// One expansion of `tree`. Returns the new node's index, or `None` when no control
    /// was valid; `false` in the second field when the budget ran out.
    fn expand(
        &self,
        task: &Task,
        tree: &mut Tree,
        rng: &mut Rng,
        budget: &Budget,
        c: &mut Counters,
    ) -> (Option<usize>, bool) {
        let open: Vec<usize> = (0..tree.nodes.len())
            .filter(|&k| tree.nodes[k].depth < self.horizon)
            .collect();
        if open.is_empty() || tree.focus.is_empty() {
            return (None, true);
        }
        let goal_directed = rng.random::<f64>() < self.params.goal_bias;
        let (from, i, target) = if goal_directed {
            let from = open
                .iter()
                .copied()
                .min_by(|&a, &b| tree.nodes[a].h.total_cmp(&tree.nodes[b].h))
                .unwrap_or(0);
            let s = &tree.nodes[from].state;
            let d = off_goal(task, s);
            let w: Vec<f64> = tree.focus.iter().map(|&i| d[i]).collect();
            let total = w.iter().filter(|x| **x > 0.0).sum();
            let k = weighted_index(&w, total, rng)
                .unwrap_or_else(|| rng.random_range(0..tree.focus.len()));
            let i = tree.focus[k];
            let target = task.goal.attractor(task, s, i).unwrap_or(s.position(i));
            (from, i, target)
        } else {
            let (lo, hi) = task.workspace.inner();
            let x = corral_core::math::Vec2::new(
                rng.random_range(lo.x..=hi.x.max(lo.x)),
                rng.random_range(lo.y..=hi.y.max(lo.y)),
            );
            let i = tree.focus[rng.random_range(0..tree.focus.len())];
            let from = open
                .iter()
                .copied()
                .min_by(|&a, &b| {
                    let da = tree.nodes[a].state.position(i).dist(x);
                    let db = tree.nodes[b].state.position(i).dist(x);
                    da.total_cmp(&db)
                })
                .unwrap_or(0);
            (from, i, x)
        };
        let start = tree.nodes[from].state.clone();
        let mut best: Option<(RobotPush, State, f64, f64)> = None;
        for _ in 0..self.params.controls {
            if budget.exhausted(c) {
                return (None, false);
            }
            let u = self.random_control(task, &start, i, rng);
            let r = self.model.simulate_push(&start, &u, None);
            c.expansions += 1;
            c.rollouts += 1;
            c.sim_steps += r.steps as u64;
            if !r.valid() || !r.touched_any() {
                c.invalid_rollouts += !r.valid() as u64;
                continue;
            }
            let h = task.goal.heuristic(task, &r.state);
            let score = if goal_directed {
                h
            } else {
                r.state.position(i).dist(target)
            };
            if best.as_ref().is_none_or(|b| score < b.3) {
                best = Some((u, r.state, h, score));
            }
        }
        let Some((u, state, h, _)) = best else {
            return (None, true);
        };
        let depth = tree.nodes[from].depth + 1;
        tree.nodes.push(Node {
            state,
            h,
            parent: Some(from),
            push: Some(u),
            depth,
        });
        c.nodes += 1;
        (Some(tree.nodes.len() - 1), true)
    }
}

impl Planner for KdrrfPlanner {
    fn name(&self) -> &'static str {
        "kdrrf"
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
        let h0 = task.goal.heuristic(task, start);
        self.adapt_horizon(problem.cycle, start);
        let mut rng = stream_with(problem.seed, Stream::Planner, problem.cycle);
        let root = Node {
            state: start.clone(),
            h: h0,
            parent: None,
            push: None,
            depth: 0,
        };
        let mut forest: Vec<Tree> = self
            .focus_groups(task, start)
            .into_iter()
            .map(|focus| Tree {
                focus,
                nodes: vec![root.clone()],
            })
            .collect();
        c.nodes += forest.len() as u64;
        let enough = h0 - (self.params.progress * h0).max(1e-9);
        // a stalled search grows a larger forest next time: the node budget doubles with
        // every cycle in a row without progress, up to 16 times
        let node_cap = self.params.cycle_nodes << self.stalls.min(4);
        let mut found: Option<(usize, usize)> = None;
        let mut in_budget = true;
        let mut added = 0usize;
        let mut fruitless = 0usize;
        'grow: while added < node_cap && fruitless < 4 * node_cap {
            let mut any = false;
            for (t, tree) in forest.iter_mut().enumerate() {
                let (new, ok) = self.expand(task, tree, &mut rng, budget, &mut c);
                if !ok {
                    in_budget = false;
                    break 'grow;
                }
                let Some(k) = new else {
                    fruitless += 1;
                    continue;
                };
                any = true;
                added += 1;
                let n = &tree.nodes[k];
                if n.h <= enough || task.goal.satisfied(task, &n.state) {
                    found = Some((t, k));
                    break 'grow;
                }
                if added >= node_cap {
                    break 'grow;
                }
            }
            if !any && forest.iter().all(|t| t.nodes.len() == 1) && fruitless > 16 {
                break;
            }
        }
        // the found node, else the best node of the forest if it lowers h at all
        let pick = found.or_else(|| {
            forest
                .iter()
                .enumerate()
                .flat_map(|(t, tree)| tree.nodes.iter().enumerate().map(move |(k, n)| (t, k, n.h)))
                .filter(|&(_, k, h)| k > 0 && h < h0 - 1e-9)
                .min_by(|a, b| a.2.total_cmp(&b.2))
                .map(|(t, k, _)| (t, k))
        });
        self.stalls = if found.is_some() { 0 } else { self.stalls + 1 };
        let steps = pick.map(|(t, k)| forest[t].path_to(k)).unwrap_or_default();
        self.last_prediction = steps.last().map(|(_, s)| s.clone());
        let end = steps
            .last()
            .map(|(_, s)| s.clone())
            .unwrap_or(start.clone());
        let reached = task.goal.satisfied(task, &end);
        let plan = Plan::from_pushes(steps);
        let h = task.goal.heuristic(task, &end);
        if !plan.is_empty() {
            observer.solution_found(&plan, h);
        }
        // a forest cut short by the budget before it made progress is a timeout, with the
        // best path found so far
        let status = if reached {
            PlanStatus::Exact
        } else if !in_budget && found.is_none() {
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
    use corral_core::plan::PlanStep;

    fn solve(p: &mut KdrrfPlanner, task: &Task, start: &State, cycle: u64) -> PlanOutcome {
        p.solve(
            &Problem {
                task,
                start,
                seed: 4,
                cycle,
                pusher: None,
            },
            &Budget::seconds(30.0),
            &mut (),
        )
    }

    #[test]
    fn a_cycle_makes_progress_within_its_horizon() {
        let task = Task::load("ocp/sort-goals-24", Some(1)).unwrap();
        let mut p = KdrrfPlanner::new(&task, KdrrfParams::default());
        let out = solve(&mut p, &task, &task.initial, 0);
        assert!(!out.plan.is_empty(), "{out:?}");
        assert!(out.plan.steps.len() <= p.horizon());
        let h0 = task.goal.heuristic(&task, &task.initial);
        let h1 = task
            .goal
            .heuristic(&task, out.plan.final_prediction().unwrap());
        assert!(
            h1 <= h0 * (1.0 - p.params().progress) + 1e-9,
            "{h0} -> {h1}"
        );
        for s in &out.plan.steps {
            assert!(matches!(&s.step, PlanStep::Push(u) if u.object.is_some()));
        }
    }

    #[test]
    fn the_forest_has_one_tree_per_off_goal_class_and_one_for_all() {
        let task = Task::load("ocp/sort-nogoal-L3-N20", Some(2)).unwrap();
        let p = KdrrfPlanner::new(&task, KdrrfParams::default());
        let g = p.focus_groups(&task, &task.initial);
        assert_eq!(g.len(), 4);
        assert_eq!(g[3].len(), task.len());
        let classes: std::collections::BTreeSet<u16> = g[..3]
            .iter()
            .map(|grp| {
                let c = task.objects[grp[0]].class.0;
                assert!(grp.iter().all(|&i| task.objects[i].class.0 == c));
                c
            })
            .collect();
        assert_eq!(classes.len(), 3);
    }

    #[test]
    fn the_horizon_shrinks_after_a_deviation_and_grows_after_a_stall() {
        let task = Task::load("ocp/sort-goals-24", Some(1)).unwrap();
        let mut p = KdrrfPlanner::new(&task, KdrrfParams::default());
        let h = p.params().horizon;
        p.adapt_horizon(0, &task.initial);
        assert_eq!(p.horizon(), h);
        // the last plan predicted an arrangement 5 cm off what is observed
        let mut predicted = task.initial.clone();
        predicted.poses[0].x += 0.05;
        p.last_prediction = Some(predicted);
        p.adapt_horizon(1, &task.initial);
        assert_eq!(p.horizon(), (h - 1).max(1));
        // no plan and no progress: the horizon grows
        p.last_prediction = None;
        p.stalls = 1;
        p.adapt_horizon(2, &task.initial);
        assert_eq!(p.horizon(), h.min(p.params().horizon_max));
        // a new run (cycle 0) resets it
        p.horizon = 1;
        p.adapt_horizon(0, &task.initial);
        assert_eq!(p.horizon(), h);
    }
}

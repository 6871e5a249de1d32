//! ILS: iterated local search over robot pushes, after Huang, Jia and Mason, "Large-scale
//! multi-object rearrangement" (ICRA 2019; \[22\] in paper 002, Sec. VII: "locally explores and
//! optimizes robot actions that reduce the distance of objects to their goal regions").
//!
//! The cost of an arrangement is the summed distance of the objects to their goals
//! ([`Goal::goal_distances`](corral_core::goal::Goal::goal_distances)). One planning cycle:
//!
//! 1. **Local search** (descent): from the end of the current push sequence, sample
//!    `candidates` pushes aimed at objects not yet at their goals — an object chosen with
//!    probability proportional to its distance, pushed from behind toward its goal target
//!    with a Gaussian spread in direction and contact offset, over its distance plus an
//!    overshoot — simulate each in the robot-in-the-loop model, and append the one that
//!    lowers the cost most; stop when none lowers it by `min_improvement` or the sequence has
//!    `horizon` pushes.
//! 2. **Perturbation** (`perturbations` rounds): cut the best sequence at a random point,
//!    apply `kick` random pushes (any direction) to objects not at goal, descend again, and
//!    keep the new sequence if its cost is lower (the acceptance criterion of ILS). At a
//!    local minimum — no push improves on doing nothing — the cycle returns the last
//!    perturbed sequence anyway, so the search moves on ("perturb when stuck").
//!
//! The cycle returns the best sequence, every push with the model's prediction. Closed loop
//! executes it and replans; `corral plan` (the model standing in for the world) is ILS's
//! open-loop mode, the setting \[22\]'s numbers were measured in. Goals without explicit
//! targets (sorting without goal regions) have no distance to reduce: the planner answers
//! `unsupported-task`, as paper 002 Sec. VII-C notes.

use crate::params::IlsParams;
use crate::robot_actions::push_behind;
use corral_core::plan::{Plan, RobotPush};
use corral_core::planner::{
    invalid_start, Budget, Counters, PlanObserver, PlanOutcome, PlanStatus, Planner, Problem,
};
use corral_core::rng::{stream_with, weighted_index, Rng, Stream};
use corral_core::scene::State;
use corral_core::task::Task;
use corral_sim::{RapierPushModel, RobotCentricModel};
use rand::Rng as _;
use rand_distr::{Distribution, Normal};
use std::time::Instant;

/// A push sequence with the arrangement it leads to in the model.
#[derive(Debug, Clone)]
struct Sequence {
    steps: Vec<(RobotPush, State)>,
    cost: f64,
}

impl Sequence {
    fn end<'a>(&'a self, start: &'a State) -> &'a State {
        self.steps.last().map(|(_, s)| s).unwrap_or(start)
    }
}

/// The ILS planner.
pub struct IlsPlanner {
    params: IlsParams,
    model: RapierPushModel,
    scale: f64,
}

impl IlsPlanner {
    /// ILS for `task`.
    pub fn new(task: &Task, params: IlsParams) -> Self {
        Self {
            model: RapierPushModel::new(task, params.physics.clone()),
            scale: task.object_scale(),
            params,
        }
    }

    /// The parameters.
    pub fn params(&self) -> &IlsParams {
        &self.params
    }

    fn cost(task: &Task, s: &State) -> f64 {
        task.goal
            .goal_distances(task, s)
            .map(|d| d.iter().sum())
            .unwrap_or(f64::INFINITY)
    }

    /// Picks an object not at its goal, with probability proportional to its distance.
    fn pick(dist: &[f64], rng: &mut Rng) -> Option<usize> {
        let total: f64 = dist.iter().filter(|d| **d > 0.0).sum();
        weighted_index(dist, total, rng)
    }

    /// A goal-directed push for descent, or a random one for a perturbation.
    fn sample(&self, task: &Task, s: &State, rng: &mut Rng, random: bool) -> Option<RobotPush> {
        let dist = task.goal.goal_distances(task, s)?;
        let i = Self::pick(&dist, rng)?;
        let p = s.position(i);
        let target = task.goal.attractor(task, s, i).unwrap_or(p);
        let to_goal = target - p;
        let dir = if random || to_goal.norm() < 1e-9 {
            rng.random_range(-std::f64::consts::PI..std::f64::consts::PI)
        } else {
            let n = Normal::new(0.0, self.params.direction_sigma.max(1e-9)).ok()?;
            to_goal.angle() + n.sample(rng)
        };
        let off = Normal::new(0.0, (self.params.offset_sigma * self.scale).max(1e-9))
            .ok()?
            .sample(rng);
        let max = self.params.max_push * self.scale;
        let length = if random {
            rng.random_range(0.25 * max..=max)
        } else {
            (to_goal.norm() + self.params.overshoot * self.scale).min(max)
        };
        Some(push_behind(
            task,
            s,
            i,
            dir,
            off,
            length,
            self.params.clearance,
        ))
    }

    /// Greedy descent from the end of `seq` until no sampled push improves the cost or the
    /// horizon is reached. Returns `false` when the budget ran out.
    fn descend(
        &self,
        task: &Task,
        start: &State,
        seq: &mut Sequence,
        rng: &mut Rng,
        budget: &Budget,
        c: &mut Counters,
    ) -> bool {
        while seq.steps.len() < self.params.horizon {
            if task.goal.satisfied(task, seq.end(start)) {
                return true;
            }
            let mut best: Option<(RobotPush, State, f64)> = None;
            for _ in 0..self.params.candidates {
                if budget.exhausted(c) {
                    return false;
                }
                let from = seq.end(start);
                let Some(u) = self.sample(task, from, rng, false) else {
                    return true;
                };
                let r = self.model.simulate_push(from, &u, None);
                c.rollouts += 1;
                c.sim_steps += r.steps as u64;
                c.expansions += 1;
                if !r.valid() {
                    c.invalid_rollouts += 1;
                    continue;
                }
                let cost = Self::cost(task, &r.state);
                if best.as_ref().is_none_or(|b| cost < b.2) {
                    best = Some((u, r.state, cost));
                }
            }
            match best {
                Some((u, s, cost)) if cost < seq.cost - self.params.min_improvement => {
                    seq.steps.push((u, s));
                    seq.cost = cost;
                    c.nodes += 1;
                }
                _ => return true,
            }
        }
        true
    }

    /// Random valid pushes appended to `seq` (at most `kick`, fewer if none are valid).
    fn kick(
        &self,
        task: &Task,
        start: &State,
        seq: &mut Sequence,
        rng: &mut Rng,
        c: &mut Counters,
    ) {
        let mut applied = 0;
        let mut tries = 0;
        while applied < self.params.kick
            && tries < 8 * self.params.kick
            && seq.steps.len() < self.params.horizon
        {
            tries += 1;
            let from = seq.end(start).clone();
            let Some(u) = self.sample(task, &from, rng, true) else {
                return;
            };
            let r = self.model.simulate_push(&from, &u, None);
            c.rollouts += 1;
            c.sim_steps += r.steps as u64;
            if !r.valid() || !r.touched_any() {
                c.invalid_rollouts += !r.valid() as u64;
                continue;
            }
            seq.cost = Self::cost(task, &r.state);
            seq.steps.push((u, r.state));
            applied += 1;
        }
    }
}

impl Planner for IlsPlanner {
    fn name(&self) -> &'static str {
        "ils"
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
        if let Some(msg) = invalid_start(task, start) {
            return finish(
                PlanStatus::InvalidStart,
                Plan::default(),
                f64::INFINITY,
                c,
                Some(msg),
            );
        }
        if task.goal.goal_distances(task, start).is_none() {
            return finish(
                PlanStatus::UnsupportedTask,
                Plan::default(),
                f64::INFINITY,
                c,
                Some(
                    "ILS needs explicit goal regions or poses to measure object-goal distances; \
                     this goal is a clustering criterion (sorting without goal regions)"
                        .into(),
                ),
            );
        }
        if task.goal.satisfied(task, start) {
            return finish(PlanStatus::Exact, Plan::default(), 0.0, c, None);
        }
        let mut rng = stream_with(problem.seed, Stream::Planner, problem.cycle);
        let mut best = Sequence {
            steps: Vec::new(),
            cost: Self::cost(task, start),
        };
        let mut in_budget = self.descend(task, start, &mut best, &mut rng, budget, &mut c);
        let mut round = 0;
        let mut stuck_escape: Option<Sequence> = None;
        while in_budget
            && round < self.params.perturbations
            && !task.goal.satisfied(task, best.end(start))
        {
            round += 1;
            let cut = rng.random_range(0..=best.steps.len());
            let mut cand = Sequence {
                steps: best.steps[..cut].to_vec(),
                cost: if cut == 0 {
                    Self::cost(task, start)
                } else {
                    Self::cost(task, &best.steps[cut - 1].1)
                },
            };
            self.kick(task, start, &mut cand, &mut rng, &mut c);
            in_budget = self.descend(task, start, &mut cand, &mut rng, budget, &mut c);
            if cand.cost < best.cost - self.params.min_improvement {
                best = cand;
            } else if !cand.steps.is_empty() {
                stuck_escape = Some(cand);
            }
        }
        // at a local minimum (nothing improves on doing nothing) the cycle takes the last
        // perturbation anyway, so the search moves on instead of replanning the same minimum
        if best.steps.is_empty() {
            if let Some(escape) = stuck_escape {
                best = escape;
            }
        }
        let end = best.end(start).clone();
        let reached = task.goal.satisfied(task, &end);
        let plan = Plan::from_pushes(best.steps);
        let h = task.goal.heuristic(task, &end);
        observer.solution_found(&plan, h);
        let status = if reached {
            PlanStatus::Exact
        } else if !in_budget && plan.is_empty() {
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

    #[test]
    fn sorting_without_goal_regions_is_unsupported_with_a_reason() {
        let task = Task::load("ocp/sort-nogoal-L2-N20", Some(0)).unwrap();
        let mut p = IlsPlanner::new(&task, IlsParams::default());
        let out = p.solve(
            &Problem {
                task: &task,
                start: &task.initial,
                seed: 0,
                cycle: 0,
                pusher: None,
            },
            &Budget::seconds(1.0),
            &mut (),
        );
        assert_eq!(out.status, PlanStatus::UnsupportedTask);
        assert!(out.message.unwrap().contains("goal regions"));
    }

    #[test]
    fn a_cycle_lowers_the_summed_goal_distance_in_the_model() {
        let task = Task::load("ocp/sort-goals-24", Some(1)).unwrap();
        let mut p = IlsPlanner::new(&task, IlsParams::default());
        let out = p.solve(
            &Problem {
                task: &task,
                start: &task.initial,
                seed: 3,
                cycle: 0,
                pusher: None,
            },
            &Budget::seconds(30.0),
            &mut (),
        );
        assert!(!out.plan.is_empty(), "{out:?}");
        assert!(out.plan.steps.len() <= p.params().horizon);
        let before = IlsPlanner::cost(&task, &task.initial);
        let after = IlsPlanner::cost(&task, out.plan.final_prediction().unwrap());
        assert!(after < before - 0.01, "{before} -> {after}");
        // every step is a push aimed at an object, predicted by the model
        for s in &out.plan.steps {
            assert!(matches!(&s.step, PlanStep::Push(u) if u.object.is_some()));
            assert!(s.predicted.is_some());
        }
        assert!(out.counters.rollouts >= out.plan.steps.len() as u64);
    }

    #[test]
    fn pushes_start_clear_of_their_object() {
        let task = Task::load("ocp/separate-25", Some(2)).unwrap();
        let p = IlsPlanner::new(&task, IlsParams::default());
        let mut rng = stream_with(5, Stream::Planner, 0);
        for _ in 0..50 {
            let u = p.sample(&task, &task.initial, &mut rng, false).unwrap();
            let i = task.index_of(u.object.unwrap()).unwrap();
            let d = u.start.position().dist(task.initial.position(i));
            assert!(d >= task.objects[i].shape.bounding_radius() + task.pusher.depth());
        }
    }
}

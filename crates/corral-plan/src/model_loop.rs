//! Alg. 1 of paper 002 with the planning model Π standing in for the world: plan at most
//! D_max motions, "execute" them in Π (their predicted outcome is Π's outcome), observe,
//! replan, until the goal criterion holds or the budget ends. This is what `corral plan`
//! runs; the closed loop in the execution world lives in the execution crate.

use corral_core::math::Pose2;
use corral_core::plan::{Plan, PlanStep};
use corral_core::planner::{Budget, Counters, PlanObserver, PlanStatus, Planner, Problem};
use corral_core::scene::State;
use corral_core::task::Task;
use serde::Serialize;
use serde_json::json;
use std::time::Instant;

/// Result of a whole planning run in Π.
#[derive(Debug, Clone, Serialize)]
pub struct ModelRun {
    /// Exact when the goal holds at the end; otherwise why the run stopped.
    pub status: PlanStatus,
    /// g(s) of the final arrangement.
    pub goal_reached: bool,
    /// All motions, in order, with Π's predicted arrangement after each.
    pub plan: Plan,
    /// Final arrangement.
    pub final_state: State,
    /// h of the final arrangement.
    pub heuristic: f64,
    /// Planning cycles run.
    pub cycles: u64,
    /// Summed counters.
    pub counters: Counters,
    /// Total planner wall time (s).
    pub planning_time_s: f64,
    /// Explanation for a non-exact status.
    pub message: Option<String>,
}

/// Cycles in a row without any motion after which the run gives up (Infeasible).
pub const MAX_EMPTY_CYCLES: u64 = 25;

/// Runs Alg. 1 in the planning model.
pub fn plan_in_model(
    planner: &mut dyn Planner,
    task: &Task,
    start: &State,
    seed: u64,
    budget: &Budget,
    observer: &mut dyn PlanObserver,
) -> ModelRun {
    let t0 = Instant::now();
    let mut state = start.clone();
    let mut plan = Plan::default();
    let mut counters = Counters::default();
    let mut cycle = 0u64;
    let mut empty = 0u64;
    // where the last cycle's plan left the end-effector: the next cycle starts there, as
    // the closed loop's does from the observed pusher (`None`: the robot's home pose)
    let mut pusher: Option<Pose2> = None;
    let done = |status, goal_reached, plan, state: State, counters, cycle, message| {
        let heuristic = task.goal.heuristic(task, &state);
        ModelRun {
            status,
            goal_reached,
            plan,
            final_state: state,
            heuristic,
            cycles: cycle,
            counters,
            planning_time_s: t0.elapsed().as_secs_f64(),
            message,
        }
    };
    loop {
        if task.goal.satisfied(task, &state) {
            return done(PlanStatus::Exact, true, plan, state, counters, cycle, None);
        }
        if budget.time_up() {
            let status = if budget.aborted() {
                PlanStatus::Aborted
            } else {
                PlanStatus::Timeout
            };
            return done(
                status,
                false,
                plan,
                state,
                counters,
                cycle,
                Some("planning budget exhausted".into()),
            );
        }
        let problem = Problem {
            task,
            start: &state,
            seed,
            cycle,
            pusher,
        };
        let out = planner.solve(&problem, budget, observer);
        observer.cycle_finished(cycle, &out);
        counters.add(&out.counters);
        cycle += 1;
        match out.status {
            PlanStatus::InvalidStart | PlanStatus::UnsupportedTask | PlanStatus::GaveUp
                if out.plan.is_empty() =>
            {
                return done(out.status, false, plan, state, counters, cycle, out.message);
            }
            _ => {}
        }
        if let Some(s) = out.plan.final_prediction() {
            state = s.clone();
        }
        if let Some(p) = out.plan.end_effector_poses().last() {
            pusher = Some(*p);
        }
        if out.plan.is_empty() {
            empty += 1;
            if empty >= MAX_EMPTY_CYCLES && !budget.time_up() {
                let msg = format!(
                    "{empty} planning cycles in a row found no motion that lowers the heuristic"
                );
                return done(
                    PlanStatus::Infeasible,
                    false,
                    plan,
                    state,
                    counters,
                    cycle,
                    Some(msg),
                );
            }
        } else {
            empty = 0;
        }
        plan.extend(out.plan);
        if out.status == PlanStatus::Aborted {
            return done(
                PlanStatus::Aborted,
                false,
                plan,
                state,
                counters,
                cycle,
                out.message,
            );
        }
    }
}

fn arr(p: &Pose2) -> [f64; 3] {
    [p.x, p.y, p.theta]
}

/// The one-line summary `corral plan --json` prints for a planning run in Π (the field
/// names are a contract: the Python package returns the same object).
pub fn plan_summary_json(
    task: &Task,
    planner: &str,
    seed: u64,
    budget_s: f64,
    run: &ModelRun,
) -> serde_json::Value {
    let report = task.goal.report(task, &run.final_state);
    json!({
        "task": task.name, "planner": planner, "seed": seed, "budget_s": budget_s,
        "goal_reached": run.goal_reached, "status": run.status, "motions": run.plan.motions(), "pushes": run.plan.pushes(),
        "planning_time_s": run.planning_time_s, "nodes": run.counters.nodes, "cycles": run.cycles,
        "rollouts": run.counters.rollouts, "heuristic": run.heuristic, "objects_at_goal": report.objects_at_goal(),
        "objects": task.len(), "message": run.message, "travel_m": run.plan.travel(),
    })
}

/// The plan file `corral plan --out` writes (and `corral render --plan` reads): the run's
/// status and counters, the start and final arrangements, every object motion with its
/// waypoints and Π's predicted arrangement after it, and the policy pushes.
pub fn plan_file_json(
    task: &Task,
    planner: &str,
    seed: u64,
    params: &[(String, String)],
    start: &State,
    run: &ModelRun,
) -> serde_json::Value {
    let motions: Vec<_> = run
        .plan
        .steps
        .iter()
        .filter_map(|s| match &s.step {
            PlanStep::Motion(m) => Some(json!({
                "object": m.object.0,
                "mode": m.mode,
                "waypoints": m.waypoints.iter().map(arr).collect::<Vec<_>>(),
                "predicted": s.predicted.as_ref().map(|p| p.poses.iter().map(arr).collect::<Vec<_>>()),
            })),
            _ => None,
        })
        .collect();
    json!({
        "task": task.name, "task_seed": task.seed, "planner": planner, "seed": seed,
        "params": params.iter().map(|(k, v)| (k.clone(), serde_json::Value::String(v.clone()))).collect::<serde_json::Map<_, _>>(),
        "status": run.status, "goal_reached": run.goal_reached, "planning_time_s": run.planning_time_s,
        "cycles": run.cycles, "counters": run.counters,
        "start": start.poses.iter().map(arr).collect::<Vec<_>>(),
        "final": run.final_state.poses.iter().map(arr).collect::<Vec<_>>(),
        "object_ids": task.objects.iter().map(|o| o.id.0).collect::<Vec<_>>(),
        "motions": motions,
        "policy_pushes": policy_pushes_json(&run.plan),
    })
}

/// The policy pushes of a plan (NRS and its variants) as JSON: chain (rear first), docking
/// pose and its slide along the rear object's face, transit, the front object's waypoints
/// and the end-effector path in the model.
pub fn policy_pushes_json(plan: &Plan) -> Vec<serde_json::Value> {
    plan.steps
        .iter()
        .filter_map(|s| match &s.step {
            PlanStep::PolicyPush(p) => Some(json!({
                "chain": p.chain.iter().map(|o| o.0).collect::<Vec<_>>(),
                "dock": arr(&p.dock),
                "lateral": p.lateral,
                "transit": p.transit.iter().map(arr).collect::<Vec<_>>(),
                "path": p.path.iter().map(arr).collect::<Vec<_>>(),
                "ee_path": p.ee_path.iter().map(arr).collect::<Vec<_>>(),
                "predicted": s.predicted.as_ref().map(|q| q.poses.iter().map(arr).collect::<Vec<_>>()),
            })),
            _ => None,
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use corral_core::plan::{PlannedStep, Transit};
    use corral_core::planner::PlanOutcome;

    /// Moves the end-effector 10 cm along x in each of its first three cycles, then finds
    /// nothing; records the pusher pose each cycle was given.
    struct Walker {
        given: Vec<Option<Pose2>>,
    }

    impl Planner for Walker {
        fn name(&self) -> &'static str {
            "walker"
        }

        fn solve(
            &mut self,
            problem: &Problem<'_>,
            _budget: &Budget,
            _observer: &mut dyn PlanObserver,
        ) -> PlanOutcome {
            self.given.push(problem.pusher);
            let from = problem.pusher.unwrap_or(Pose2::new(0.0, 0.0, 0.0));
            let to = Pose2::new(from.x + 0.1, from.y, from.theta);
            let walks = self.given.len() <= 3;
            let plan = Plan {
                steps: walks
                    .then(|| PlannedStep {
                        step: PlanStep::Transit(Transit {
                            path: vec![from, to],
                            lifted: false,
                        }),
                        predicted: Some(problem.start.clone()),
                    })
                    .into_iter()
                    .collect(),
            };
            PlanOutcome::timed(
                PlanStatus::Approximate,
                plan,
                1.0,
                Counters::default(),
                Instant::now(),
                None,
            )
        }
    }

    #[test]
    fn each_model_cycle_starts_where_the_last_cycles_plan_left_the_end_effector() {
        // `corral plan` used to start every cycle's plan at the home pose (`pusher: None`),
        // so that a replan's first transit ignored where the previous plan left the fence,
        // unlike the closed loop, and the plan's travel counted a jump between cycles
        let task = Task::load("nrs/open-space-2", Some(1)).unwrap();
        let mut walker = Walker { given: Vec::new() };
        let run = plan_in_model(
            &mut walker,
            &task,
            &task.initial,
            1,
            &Budget::unlimited(),
            &mut (),
        );
        assert_eq!(run.status, PlanStatus::Infeasible);
        let xs: Vec<Option<f64>> = walker.given.iter().map(|p| p.map(|p| p.x)).collect();
        assert_eq!(xs.len() as u64, run.cycles);
        assert_eq!(xs[0], None);
        for (k, x) in xs.iter().enumerate().skip(1) {
            let x = x.expect("a cycle after the first knows the end-effector's pose");
            // an empty plan leaves the end-effector where it was
            let want = 0.1 * k.min(3) as f64;
            assert!((x - want).abs() < 1e-9, "cycle {k} started at x = {x}");
        }
        // one unbroken walk of three 10 cm steps, no jump back between cycles
        assert!(
            (run.plan.travel() - 0.3).abs() < 1e-9,
            "{}",
            run.plan.travel()
        );
    }
}

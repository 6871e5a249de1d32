//! Alg. 1 of paper 002 with the planning model Π standing in for the world: plan at most
//! D_max motions, "execute" them in Π (their predicted outcome is Π's outcome), observe,
//! replan, until the goal criterion holds or the budget ends. This is what `corral plan`
//! runs; the closed loop in the execution world lives in the execution crate.

use corral_core::plan::Plan;
use corral_core::planner::{Budget, Counters, PlanObserver, PlanStatus, Planner, Problem};
use corral_core::scene::State;
use corral_core::task::Task;
use serde::Serialize;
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
            pusher: None,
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

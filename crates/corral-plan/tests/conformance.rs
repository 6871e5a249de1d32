//! The conformance test every registered planner must pass: it solves a tiny task, stops
//! within its budget, and the same seed gives the same plan.

use corral_core::planner::{Budget, Counters, PlanStatus, Problem};
use corral_core::task::Task;
use corral_plan::registry;
use std::time::Instant;

fn tiny() -> Task {
    Task::load("test/sort-4", Some(0)).expect("catalog task test/sort-4")
}

/// The tiny task of a planner: NRS and its variants need a goal pose per object (paper
/// 000's tasks), the others take the sorting task.
fn tiny_for(planner: &str) -> Task {
    if registry::uses_pushing_policy(planner) {
        Task::load("test/nrs-2", Some(0)).expect("catalog task test/nrs-2")
    } else {
        tiny()
    }
}

/// A task that takes a planner well over a second to solve (for the budget checks).
fn hard_for(planner: &str) -> Task {
    if registry::uses_pushing_policy(planner) {
        Task::load("nrs/open-space-8", Some(0)).unwrap()
    } else {
        Task::load("ocp/sort-goals-24", Some(0)).unwrap()
    }
}

#[test]
fn every_planner_solves_a_tiny_task() {
    for info in registry::planners() {
        let task = tiny_for(info.name);
        let mut p = registry::create(info.name, &task, &[]).unwrap();
        let run = corral_plan::plan_in_model(
            p.as_mut(),
            &task,
            &task.initial,
            1,
            &Budget::seconds(60.0),
            &mut (),
        );
        assert!(
            run.goal_reached,
            "{}: {:?} {:?}",
            info.name, run.status, run.message
        );
        assert_eq!(run.status, PlanStatus::Exact);
        assert!(task.goal.satisfied(&task, &run.final_state));
        assert!(
            run.plan.motions() + run.plan.pushes() > 0,
            "{}: the tiny task does not start solved",
            info.name
        );
        // the plan's predictions chain: the last one is the final state
        assert_eq!(run.plan.final_prediction(), Some(&run.final_state));
    }
}

#[test]
fn every_planner_stops_within_its_budget() {
    for info in registry::planners() {
        let task = hard_for(info.name);
        // a deterministic cap: two expansions, fewer than any planner's cycle needs (kdRRF
        // simulates 4 controls per tree expansion, MCTS 48 iterations, ILS 12 candidates)
        let mut p = registry::create(info.name, &task, &[]).unwrap();
        let problem = Problem {
            task: &task,
            start: &task.initial,
            seed: 0,
            cycle: 0,
            pusher: None,
        };
        let out = p.solve(
            &problem,
            &Budget::unlimited().with_max_expansions(2),
            &mut (),
        );
        assert!(
            out.counters.expansions <= 2,
            "{}: {} expansions",
            info.name,
            out.counters.expansions
        );
        assert_eq!(out.status, PlanStatus::Timeout, "{}", info.name);
        // a wall-clock budget: generous slack so a loaded CI machine cannot fail it, but a
        // planner that ignores its budget (30 s to solve this task) would
        let t = Instant::now();
        let run = corral_plan::plan_in_model(
            p.as_mut(),
            &task,
            &task.initial,
            0,
            &Budget::seconds(0.05),
            &mut (),
        );
        let dt = t.elapsed().as_secs_f64();
        assert!(dt < 1.5, "{}: ran {dt:.3} s on a 0.05 s budget", info.name);
        assert!(!run.goal_reached);
        assert_eq!(run.status, PlanStatus::Timeout);
    }
}

/// A cheap configuration of each planner, so the determinism check stays fast.
fn small(planner: &str) -> Vec<String> {
    match planner {
        "ocp" => vec!["s_max=30".to_string()],
        "ils" => vec!["candidates=6".to_string(), "perturbations=1".to_string()],
        "mcts" => vec!["iterations=12".to_string()],
        "krrt" => vec!["krrt_nodes=100".to_string()],
        _ => Vec::new(),
    }
}

#[test]
fn same_seed_gives_the_same_plan() {
    for info in registry::planners() {
        let task = if registry::uses_pushing_policy(info.name) {
            Task::load("test/nrs-2", Some(2)).unwrap()
        } else {
            Task::load("ocp/sort-goals-24", Some(2)).unwrap()
        };
        let plan_once = |seed: u64| {
            let mut p = registry::create(info.name, &task, &small(info.name)).unwrap();
            // cycles capped by expansions, not time, so the result cannot depend on speed
            let mut state = task.initial.clone();
            let mut all = Vec::new();
            let mut counters = Counters::default();
            for cycle in 0..3 {
                let problem = Problem {
                    task: &task,
                    start: &state,
                    seed,
                    cycle,
                    pusher: None,
                };
                let out = p.solve(&problem, &Budget::unlimited(), &mut ());
                counters.add(&out.counters);
                if let Some(s) = out.plan.final_prediction() {
                    state = s.clone();
                }
                all.push(serde_json::to_string(&out.plan).unwrap());
            }
            (all, state, counters)
        };
        let a = plan_once(7);
        let b = plan_once(7);
        assert_eq!(a.0, b.0, "{}: same seed, different plans", info.name);
        assert_eq!(a.1, b.1);
        assert_eq!(a.2, b.2);
        // NRS, mono-NRS and plRS draw random numbers only where a straight object path or the
        // path-oriented docking pose is blocked (RRT*, random docking); krrt always does
        if !registry::uses_pushing_policy(info.name) || info.name == "krrt" {
            let c = plan_once(8);
            assert_ne!(a.0, c.0, "{}: the seed has no effect", info.name);
        }
    }
}

#[test]
fn invalid_start_is_reported_not_panicked() {
    for info in registry::planners() {
        let task = tiny_for(info.name);
        let mut p = registry::create(info.name, &task, &[]).unwrap();
        let mut bad = task.initial.clone();
        bad.poses[0].x = 10.0;
        let out = p.solve(
            &Problem {
                task: &task,
                start: &bad,
                seed: 0,
                cycle: 0,
                pusher: None,
            },
            &Budget::seconds(1.0),
            &mut (),
        );
        assert_eq!(out.status, PlanStatus::InvalidStart, "{}", info.name);
        assert!(out.message.unwrap_or_default().contains("outside"));
        let mut short = task.initial.clone();
        short.poses.pop();
        let out = p.solve(
            &Problem {
                task: &task,
                start: &short,
                seed: 0,
                cycle: 0,
                pusher: None,
            },
            &Budget::seconds(1.0),
            &mut (),
        );
        assert_eq!(out.status, PlanStatus::InvalidStart, "{}", info.name);
    }
}

//! OCP end to end in Π on the paper's task kinds (small budgets, fixed seeds).

use corral_core::plan::{MotionMode, PlanStep};
use corral_core::planner::{Budget, PlanStatus};
use corral_core::task::Task;
use corral_plan::{plan_in_model, OcpParams, OcpPlanner};

fn solve(name: &str, seed: u64, params: OcpParams) -> corral_plan::ModelRun {
    let task = Task::load(name, Some(seed)).unwrap();
    let mut p = OcpPlanner::new(&task, params);
    plan_in_model(
        &mut p,
        &task,
        &task.initial,
        seed,
        &Budget::seconds(60.0),
        &mut (),
    )
}

#[test]
fn sorts_with_goal_regions() {
    let run = solve("ocp/sort-goals-24", 0, OcpParams::default());
    assert!(run.goal_reached, "{:?}", run.message);
    // both exploration modes were used and produced motions
    let modes: Vec<MotionMode> = run.plan.object_motions().map(|m| m.mode).collect();
    assert!(modes.contains(&MotionMode::StraightLine) && modes.contains(&MotionMode::SoftAStar));
}

#[test]
fn sorts_without_goal_regions() {
    let run = solve("ocp/sort-nogoal-L2-N20", 0, OcpParams::default());
    assert!(run.goal_reached, "{:?}", run.message);
}

#[test]
fn mode_one_only_and_mode_two_only_both_run() {
    // p_A* = 0 never calls Soft-A*; p_A* = 1 calls it whenever n.B allows
    let p0 = OcpParams {
        p_astar: 0.0,
        ..OcpParams::default()
    };
    let r0 = solve("test/sort-4", 0, p0);
    assert_eq!(r0.counters.mode2, 0);
    assert!(r0
        .plan
        .object_motions()
        .all(|m| m.mode == MotionMode::StraightLine));
    let p1 = OcpParams {
        p_astar: 1.0,
        ..OcpParams::default()
    };
    let r1 = solve("test/sort-4", 0, p1);
    assert!(r1.counters.mode2 > 0);
    assert!(r1.goal_reached);
}

#[test]
fn every_motion_keeps_objects_in_the_workspace() {
    let task = Task::load("ocp/sort-goals-24", Some(4)).unwrap();
    let mut p = OcpPlanner::new(&task, OcpParams::default());
    let run = plan_in_model(
        &mut p,
        &task,
        &task.initial,
        4,
        &Budget::seconds(60.0),
        &mut (),
    );
    for s in &run.plan.steps {
        assert!(matches!(s.step, PlanStep::Motion(_)));
        assert!(task.valid(s.predicted.as_ref().unwrap()));
    }
    assert!(run.status == PlanStatus::Exact);
}

#[test]
fn horizon_is_at_most_d_max() {
    let task = Task::load("ocp/sort-goals-24", Some(1)).unwrap();
    let params = OcpParams {
        d_max: 2,
        ..OcpParams::default()
    };
    let mut p = OcpPlanner::new(&task, params);
    let out = corral_core::planner::Planner::solve(
        &mut p,
        &corral_core::planner::Problem {
            task: &task,
            start: &task.initial,
            seed: 0,
            cycle: 0,
            pusher: None,
        },
        &Budget::unlimited(),
        &mut (),
    );
    assert!(out.plan.motions() <= 2 && out.plan.motions() >= 1);
    assert!(p.tree.iter().all(|n| n.depth <= 2));
    assert!(p.tree.len() <= OcpParams::default().s_max);
    // the returned plan ends at the tree's least-h node
    let best = p.tree.iter().map(|n| n.h).fold(f64::INFINITY, f64::min);
    assert!((out.heuristic - best).abs() < 1e-12);
}

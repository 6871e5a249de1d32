//! Arm-level execution (issue 8): a Panda executes the closed loop's pushes; an arm that
//! cannot reach stops motions cleanly and the loop goes on with the next object.

use corral_core::task::Task;
use corral_exec::{run_closed_loop, run_summary_json, MotionEnd, RobotKind, RunParams, RunSetup};
use corral_plan::registry;

fn panda() -> RunParams {
    let mut p = RunParams::default();
    p.set("robot.kind", "panda").unwrap();
    p
}

#[test]
fn a_small_task_succeeds_with_the_arm() {
    let task = Task::load("test/sort-4", Some(0)).unwrap();
    let mut planner = registry::create("ocp", &task, &[]).unwrap();
    let run = run_closed_loop(planner.as_mut(), &task, 0, 30.0, &panda(), &mut ());
    assert!(run.report.success, "{:?}", run.report);
    let arm = run.report.arm.as_ref().expect("the arm's report");
    assert_eq!(arm.robot, "panda");
    assert!(arm.joint_path_rad > 0.1, "{arm:?}");
    assert!(arm.control_steps > 1000, "{arm:?}");
    assert!(arm.control_time_s > 0.0 && arm.control_time_s <= arm.run_wall_time_s);
    let json = run_summary_json(&task, "ocp", 0, 30.0, &run.report);
    assert_eq!(json["robot"], "panda");
    assert!(json["joint_path_rad"].as_f64().unwrap() > 0.1);
    assert!(json["monitor_events"]["total"].is_u64());
    // the floating pusher's summary says so and has no arm fields
    let mut planner = registry::create("ocp", &task, &[]).unwrap();
    let free = run_closed_loop(
        planner.as_mut(),
        &task,
        0,
        30.0,
        &RunParams::default(),
        &mut (),
    );
    assert!(free.report.arm.is_none());
    let json = run_summary_json(&task, "ocp", 0, 30.0, &free.report);
    assert_eq!(json["robot"], "floating");
    assert!(json.get("joint_path_rad").is_none());
}

#[test]
fn an_arm_out_of_reach_stops_motions_and_the_run_ends_cleanly() {
    // the base 1.5 m behind the table: nothing is in reach, every motion is refused
    let task = Task::load("test/sort-4", Some(0)).unwrap();
    let mut params = panda();
    params.set("robot.auto_base", "false").unwrap();
    params.set("robot.arm.base.x", "-1.5").unwrap();
    let mut planner = registry::create("ocp", &task, &[]).unwrap();
    let run = run_closed_loop(planner.as_mut(), &task, 0, 5.0, &params, &mut ());
    assert!(!run.report.success);
    assert!(!run.motions.is_empty());
    assert!(run
        .motions
        .iter()
        .filter(|m| !m.guard)
        .all(|m| m.end == MotionEnd::ArmStopped || m.end == MotionEnd::Occluded));
    let arm = run.report.arm.unwrap();
    assert!(
        arm.monitor_events.unreachable > 0 && arm.stopped > 0,
        "{arm:?}"
    );
    // nothing was pushed: every object is where it started
    assert_eq!(run.report.push_travel_m, 0.0);
    // skip to the next object: one cycle's plan tries each object at most once
    let first_cycle: Vec<_> = run.motions.iter().filter(|m| m.cycle == 0).collect();
    let mut objects: Vec<_> = first_cycle.iter().map(|m| m.motion.object).collect();
    objects.dedup();
    assert_eq!(objects.len(), first_cycle.len());
}

#[test]
fn the_robot_is_a_run_parameter() {
    let task = Task::load("test/sort-4", Some(0)).unwrap();
    let s = RunSetup::new("ocp", &task, &["robot.kind=panda".into()]).unwrap();
    assert_eq!(s.params.robot.kind, RobotKind::Panda);
    assert!(s.planner_overrides.is_empty());
    let err = RunSetup::new("ocp", &task, &["robot.kind=kuka".into()])
        .err()
        .unwrap()
        .to_string();
    assert!(err.contains("robot.kind"), "{err}");
    // the base goes behind the middle of the table's -x edge
    let arm = s.params.robot.arm_for(&task);
    assert!(arm.base.x < task.workspace.min.x && arm.base.y.abs() < 1e-12);
}

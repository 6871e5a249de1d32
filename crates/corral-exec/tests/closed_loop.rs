//! The closed loop end to end on small tasks with fixed seeds.

use corral_core::math::Pose2;
use corral_core::task::Task;
use corral_exec::{run_closed_loop, Executor, MotionEnd, RunParams, StopReason};
use corral_plan::registry;

fn run(task: &Task, seed: u64) -> corral_exec::Run {
    let mut p = registry::create("ocp", task, &[]).unwrap();
    run_closed_loop(p.as_mut(), task, seed, 30.0, &RunParams::default(), &mut ())
}

#[test]
fn tiny_task_succeeds_closed_loop() {
    let task = Task::load("test/sort-4", Some(0)).unwrap();
    let r = run(&task, 0);
    assert!(r.report.success, "{:?}", r.report);
    assert_eq!(r.report.stop, StopReason::Goal);
    assert!(r.report.motions >= 1 && r.report.pushes >= r.report.motions);
    assert!(r.report.travel_m > 0.0 && r.report.execution_time_s > 0.0);
    assert!((r.report.travel_m - r.report.push_travel_m - r.report.transit_m).abs() < 1e-9);
    // every planning cycle is recorded, every motion has its pushes
    assert_eq!(r.cycles.len() as u64, r.report.cycles);
    let pushes: usize = r.motions.iter().map(|m| m.pushes.len()).sum();
    assert_eq!(pushes as u64, r.report.pushes);
}

#[test]
fn same_seed_same_run() {
    let task = Task::load("test/sort-4", Some(2)).unwrap();
    let a = run(&task, 5);
    let b = run(&task, 5);
    assert_eq!(a.report.motions, b.report.motions);
    assert_eq!(a.report.pushes, b.report.pushes);
    assert_eq!(a.report.travel_m.to_bits(), b.report.travel_m.to_bits());
    assert_eq!(
        serde_json::to_string(&a.motions).unwrap(),
        serde_json::to_string(&b.motions).unwrap()
    );
}

#[test]
fn execution_differs_from_the_model_and_the_gap_is_measured() {
    let task = Task::load("ocp/sort-goals-24", Some(1)).unwrap();
    let r = run(&task, 1);
    assert!(r.report.success, "{:?}", r.report);
    // Γ's friction, mass and sensing differ from Π: predictions are off by millimetres
    assert!(
        r.report.model_gap_m > 0.001 && r.report.model_gap_m < 0.05,
        "gap {}",
        r.report.model_gap_m
    );
}

#[test]
fn boundary_guard_brings_an_object_back() {
    let task = Task::load("test/sort-4", Some(0)).unwrap();
    let mut ex = Executor::new(&task, &RunParams::default(), 0);
    // an observation with object 0 just past the edge of the workspace
    let (_, hi) = task.workspace.inner();
    let mut obs = task.initial.clone();
    obs.poses[0] = Pose2::new(hi.x + 0.002, 0.0, 0.0);
    let guards = ex.guard_motions(&obs);
    assert_eq!(guards.len(), 1);
    let target = guards[0].waypoints[0].position();
    assert!(target.x < hi.x - 0.03, "the guard pushes toward the centre");
    // and executing it in Γ moves the real object inward
    let mut world_obs = ex.world.observe();
    let p = world_obs.position(0);
    let m = corral_core::plan::ObjectMotion {
        object: task.objects[0].id,
        waypoints: vec![Pose2::from_parts(
            p + corral_core::Vec2::new(-0.04, 0.0),
            0.0,
        )],
        mode: corral_core::plan::MotionMode::Other,
    };
    let rec = ex.execute(0, &m, true, &mut world_obs);
    assert_ne!(rec.end, MotionEnd::Occluded);
    assert!(world_obs.position(0).x < p.x - 0.02, "{:?}", rec.end);
}

#[test]
fn run_parameters_are_set_by_name() {
    let mut p = RunParams::default();
    p.set("exec.guard_margin", "0.3").unwrap();
    assert_eq!(p.exec.guard_margin, 0.3);
    p.set("world.table_friction", r#"{"lo": 0.3, "hi": 0.3}"#)
        .unwrap();
    assert_eq!(p.world.table_friction.lo, 0.3);
    assert!(p
        .set("exec.nope", "1")
        .unwrap_err()
        .contains("unknown run parameter"));
    assert!(p.set("exec.max_motions", "\"many\"").is_err());
    assert!(p.set("world", "1").is_err());
    assert!(RunParams::is_run_param("strategy.horizon") && !RunParams::is_run_param("s_max"));
}

#[test]
fn a_fence_pusher_also_closes_the_loop() {
    let mut spec = corral_core::task::TaskSpec::from_toml(
        corral_core::catalog::source("test/sort-4").unwrap(),
        "test/sort-4",
    )
    .unwrap();
    spec.pusher = Some(corral_core::scene::Pusher::Fence {
        width: 0.05,
        thickness: 0.01,
    });
    let task = spec.validate(Some(0)).unwrap();
    let r = run(&task, 0);
    assert!(r.report.success, "{:?}", r.report);
    assert!(r.report.pushes > 0);
}

#[test]
fn a_resumed_executor_goes_on_with_the_episode() {
    use corral_core::planner::Budget;
    use corral_exec::{execute_steps, RunRecords};
    let task = Task::load("test/sort-4", Some(0)).unwrap();
    let params = RunParams::default();
    let mut p = registry::create("ocp", &task, &[]).unwrap();
    // every motion of a plan in Π, executed in Γ
    let out = corral_plan::plan_in_model(
        p.as_mut(),
        &task,
        &task.initial,
        0,
        &Budget::seconds(30.0),
        &mut (),
    );
    let steps = &out.plan.steps;
    assert!(steps.len() >= 2, "{} steps", steps.len());
    let half = steps.len() / 2;
    // all steps in one executor
    let mut a = Executor::new(&task, &params, 3);
    let mut obs_a = a.world.observe();
    let mut rec_a = RunRecords::default();
    execute_steps(&mut a, 0, steps, &mut obs_a, &mut (), &mut rec_a, None);
    // the same steps split over an executor and its resumed episode
    let mut b = Executor::new(&task, &params, 3);
    let mut obs_b = b.world.observe();
    let mut rec_b = RunRecords::default();
    execute_steps(
        &mut b,
        0,
        &steps[..half],
        &mut obs_b,
        &mut (),
        &mut rec_b,
        None,
    );
    let (world, strategy) = b.into_parts();
    let mut b = Executor::resume(&task, &params, world, strategy);
    execute_steps(
        &mut b,
        0,
        &steps[half..],
        &mut obs_b,
        &mut (),
        &mut rec_b,
        None,
    );
    assert_eq!(rec_a, rec_b);
    assert_eq!(
        serde_json::to_string(&a.world.true_state()).unwrap(),
        serde_json::to_string(&b.world.true_state()).unwrap()
    );
}

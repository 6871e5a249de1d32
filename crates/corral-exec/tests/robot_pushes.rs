//! Plans made of robot pushes (the robot-centric planners' output) execute in Γ: the pusher
//! transits to the start, lowers, follows the path, and the run records every push with
//! the model's prediction beside Γ's outcome.

use corral_core::math::Pose2;
use corral_core::plan::{Plan, PlanStep, PlannedStep, RobotPush};
use corral_core::planner::{
    Budget, Counters, PlanObserver, PlanOutcome, PlanStatus, Planner, Problem,
};
use corral_core::scene::State;
use corral_core::task::Task;
use corral_exec::{execute_guard, run_closed_loop, Executor, RunParams, RunRecords, StopReason};
use corral_sim::LowerError;
use corral_sim::{PhysicsParams, RapierPushModel, RobotCentricModel};

/// Pushes object 0 of the task 6 cm along +x in its first cycle, then plans nothing.
struct OnePush {
    model: RapierPushModel,
}

impl Planner for OnePush {
    fn name(&self) -> &'static str {
        "one-push"
    }
    fn solve(&mut self, p: &Problem<'_>, _b: &Budget, _o: &mut dyn PlanObserver) -> PlanOutcome {
        let mut plan = Plan::default();
        if p.cycle == 0 {
            let push = push_ahead(p.task, p.start);
            let predicted = self.model.simulate_push(p.start, &push, None).state;
            plan.steps.push(PlannedStep {
                step: PlanStep::Push(push),
                predicted: Some(predicted),
            });
        }
        approximate(plan, p)
    }
}

/// A robot push of object 0 along +x, 8 cm from behind it whatever its rotation (its
/// bounding radius, the pusher's depth and 3 mm behind its centre).
fn push_ahead(task: &Task, s: &State) -> RobotPush {
    let o = s.poses[0];
    let back = task.objects[0].shape.bounding_radius() + task.pusher.depth() + 0.003;
    RobotPush {
        object: Some(task.objects[0].id),
        start: Pose2::new(o.x - back, o.y, 0.0),
        path: vec![Pose2::new(o.x - back + 0.08, o.y, 0.0)],
    }
}

/// `plan` as an approximate outcome for `p` (the heuristic of its start).
fn approximate(plan: Plan, p: &Problem<'_>) -> PlanOutcome {
    PlanOutcome {
        status: PlanStatus::Approximate,
        plan,
        heuristic: p.task.goal.heuristic(p.task, p.start),
        counters: Counters::default(),
        planning_time_s: 0.0,
        message: None,
    }
}

#[test]
fn a_planned_robot_push_is_executed_in_the_execution_world() {
    let task = Task::load("test/sort-4", Some(0)).unwrap();
    let mut planner = OnePush {
        model: RapierPushModel::new(&task, PhysicsParams::default()),
    };
    let mut params = RunParams::default();
    params.exec.max_idle_cycles = 2;
    let run = run_closed_loop(&mut planner, &task, 3, 5.0, &params, &mut ());
    assert_eq!(run.robot_pushes.len(), 1, "{:?}", run.report);
    let rec = &run.robot_pushes[0];
    assert!(rec.executed && rec.blocked.is_none());
    let (b, a) = (rec.before.poses[0], rec.actual.poses[0]);
    assert!(
        a.x - b.x > 0.02,
        "object 0 moved {:.3} m along x",
        a.x - b.x
    );
    assert!((a.y - b.y).abs() < 0.02);
    // the model's prediction is close to Γ's outcome (different friction and mass)
    let gap = rec.model_gap_m.unwrap();
    assert!(gap < 0.02, "model gap {gap}");
    assert_eq!(run.report.robot_pushes, 1);
    assert_eq!(run.report.motions, 0);
    assert!(run.report.pushes >= 1 && run.report.push_travel_m > 0.07);
    assert!(run.report.transit_m > 0.0);
    assert_eq!(run.report.stop, StopReason::Stuck);
    // the share-at-goal series has the push in it
    assert_eq!(run.report.at_goal_over_time.len(), 1);
}

#[test]
fn a_push_whose_start_is_occupied_is_recorded_as_blocked() {
    let task = Task::load("test/sort-4", Some(0)).unwrap();
    struct OnTop;
    impl Planner for OnTop {
        fn name(&self) -> &'static str {
            "on-top"
        }
        fn solve(
            &mut self,
            p: &Problem<'_>,
            _b: &Budget,
            _o: &mut dyn PlanObserver,
        ) -> PlanOutcome {
            let mut plan = Plan::default();
            if p.cycle == 0 {
                let o = p.start.poses[1];
                plan.steps.push(PlannedStep {
                    step: PlanStep::Push(RobotPush {
                        object: None,
                        start: o,
                        path: vec![Pose2::new(o.x + 0.05, o.y, 0.0)],
                    }),
                    predicted: None,
                });
            }
            PlanOutcome {
                status: PlanStatus::Approximate,
                plan,
                heuristic: 0.0,
                counters: Counters::default(),
                planning_time_s: 0.0,
                message: None,
            }
        }
    }
    let mut params = RunParams::default();
    params.exec.max_idle_cycles = 1;
    let run = run_closed_loop(&mut OnTop, &task, 1, 5.0, &params, &mut ());
    assert_eq!(run.robot_pushes.len(), 1);
    let rec = &run.robot_pushes[0];
    assert!(!rec.executed);
    assert!(
        matches!(rec.blocked, Some(corral_sim::LowerError::Occupied(1))),
        "{:?}",
        rec.blocked
    );
    assert_eq!(rec.before, rec.actual, "nothing moved");
    assert_eq!(rec.model_gap_m, None);
    assert_eq!(run.report.robot_pushes, 0);
    assert_eq!(run.report.pushes, 0);
}

#[test]
fn a_planner_that_gives_up_stops_the_run_at_once() {
    let task = Task::load("test/sort-4", Some(0)).unwrap();
    struct Quitter(u32);
    impl Planner for Quitter {
        fn name(&self) -> &'static str {
            "quitter"
        }
        fn solve(
            &mut self,
            p: &Problem<'_>,
            _b: &Budget,
            _o: &mut dyn PlanObserver,
        ) -> PlanOutcome {
            self.0 += 1;
            PlanOutcome {
                status: PlanStatus::GaveUp,
                plan: Plan::default(),
                heuristic: p.task.goal.heuristic(p.task, p.start),
                counters: Counters::default(),
                planning_time_s: 0.0,
                message: Some("stopping rule".into()),
            }
        }
    }
    let mut q = Quitter(0);
    let run = run_closed_loop(&mut q, &task, 1, 5.0, &RunParams::default(), &mut ());
    assert_eq!(run.report.stop, StopReason::PlannerGaveUp);
    assert_eq!(q.0, 1, "no replanning after giving up");
    assert!(!run.report.success);
}

#[test]
fn the_robot_centric_baselines_solve_a_small_task_closed_loop() {
    let task = Task::load("test/sort-4", Some(2)).unwrap();
    for (planner, overrides) in [
        ("kdrrf", vec![]),
        ("mcts", vec![]),
        ("mcts", vec!["task.pusher=three-finger".to_string()]),
    ] {
        let mut t = task.clone();
        let rest = t.apply_options(&overrides).unwrap();
        let mut setup = corral_exec::RunSetup::new(planner, &t, &rest).unwrap();
        let run = run_closed_loop(setup.planner.as_mut(), &t, 5, 30.0, &setup.params, &mut ());
        assert!(
            run.report.success,
            "{planner} {overrides:?}: {:?}",
            run.report
        );
        assert!(run.report.robot_pushes > 0 && run.report.motions == 0);
        assert!(run.robot_pushes.iter().all(|p| p.predicted.is_some()));
    }
}

#[test]
fn nrs_plans_open_loop_and_its_policy_pushes_place_both_cuboids_in_the_execution_world() {
    let task = Task::load("test/nrs-2", Some(0)).unwrap();
    for planner in ["nrs", "mono-nrs", "plrs"] {
        let setup = corral_exec::RunSetup::new(planner, &task, &[]).unwrap();
        assert!(setup.params.pushing_policy.is_some(), "{planner}");
        let mut p = setup.planner;
        let run = run_closed_loop(p.as_mut(), &task, 3, 60.0, &setup.params, &mut ());
        assert!(run.report.success, "{planner}: {:?}", run.report.stop);
        assert_eq!(run.report.stop, StopReason::Goal);
        // the first plan reached the goal in NRS's model, and was executed push by push
        assert!(run.report.model_success, "{planner}");
        assert!(!run.robot_pushes.is_empty());
        for r in &run.robot_pushes {
            assert!(
                !r.chain.is_empty(),
                "{planner}: a policy push names its chain"
            );
            assert!(r.placed.is_some());
        }
        // every object within 1 cm / 10° on the true arrangement, after planar transits
        assert_eq!(run.report.goal_pose_errors.len(), 2);
        for e in &run.report.goal_pose_errors {
            assert!(
                e[0] <= 0.01 && e[1] <= 10f64.to_radians(),
                "{planner}: {e:?}"
            );
        }
        assert!(run.report.transit_m > 0.0);
    }
}

#[test]
fn a_policy_push_whose_front_object_is_already_at_its_end_is_not_executed_again() {
    // regression: NRS's model may need a re-docking (two pushes of one chain) where Γ's first
    // push already got there; the second push drove the placed object off its goal again
    let task = Task::load("test/nrs-2", Some(0)).unwrap();
    let setup = corral_exec::RunSetup::new("nrs", &task, &[]).unwrap();
    let mut ex = corral_exec::Executor::new(&task, &setup.params, 0);
    let mut obs = ex.world.observe();
    let here = obs.poses[0];
    let truth = ex.world.true_state();
    let pusher = ex.world.pusher_pose();
    let push = corral_core::plan::PolicyPush {
        chain: vec![task.objects[0].id],
        transit: vec![pusher],
        dock: Pose2::new(here.x - 0.1, here.y, 0.0),
        lateral: 0.0,
        path: vec![Pose2::new(here.x + 0.002, here.y, here.theta)],
        ee_path: Vec::new(),
    };
    let rec = ex.execute_policy_push(0, &push, None, &mut obs);
    assert!(!rec.executed);
    assert_eq!(rec.placed, Some(true));
    assert_eq!(ex.world.pusher_pose(), pusher, "the pusher did not move");
    assert_eq!(ex.world.true_state(), truth);
    // a push that still has somewhere to go is executed
    let far = corral_core::plan::PolicyPush {
        path: vec![Pose2::new(here.x + 0.05, here.y, here.theta)],
        ..push
    };
    let rec = ex.execute_policy_push(0, &far, None, &mut obs);
    assert!(rec.executed);
}

/// Plans nothing, every cycle: a planner that cannot get any closer to the goal.
struct Idle;

impl Planner for Idle {
    fn name(&self) -> &'static str {
        "idle"
    }
    fn solve(&mut self, p: &Problem<'_>, _b: &Budget, _o: &mut dyn PlanObserver) -> PlanOutcome {
        PlanOutcome {
            status: PlanStatus::Approximate,
            plan: Plan::default(),
            heuristic: p.task.goal.heuristic(p.task, p.start),
            counters: Counters::default(),
            planning_time_s: 0.0,
            message: None,
        }
    }
}

/// Regression (nrs-paper sweep at `cfdb38d`, inside-box-7 seed 3857064063457332 and four
/// more runs): every object ended within the task's 1 cm and 10°, but outside the loop's
/// tightened goal, and no push could get it closer; the loop idled until `max_idle_cycles`
/// and the run was reported "stuck", a failure.
#[test]
fn a_run_within_the_tasks_tolerances_that_cannot_get_closer_ends_at_its_goal_not_stuck() {
    let mut task = Task::load("test/nrs-2", Some(0)).unwrap();
    // 8 mm beside each goal: inside the task's 1 cm, outside the loop's 1 cm − 5 mm
    let goals: Vec<Pose2> = task.goal.pose_targets().map(|g| g.pose).collect();
    for (k, g) in goals.iter().enumerate() {
        task.initial.poses[k] = Pose2::new(g.x, g.y + 0.008, g.theta);
    }
    let mut params = RunParams::default();
    params.exec.goal_margin = 0.005;
    params.exec.max_idle_cycles = 3;
    let run = run_closed_loop(&mut Idle, &task, 1, 5.0, &params, &mut ());
    assert!(run.report.success, "{:?}", run.report);
    assert_eq!(run.report.stop, StopReason::Goal, "{:?}", run.report);
    assert!(run.report.observed_success);
    // it ended after the first cycle that changed nothing, not after three
    assert_eq!(run.report.cycles, 1);
    // the tightened goal is still what the loop aims for while it can: 2 cm off is not done
    for (k, g) in goals.iter().enumerate() {
        task.initial.poses[k] = Pose2::new(g.x, g.y + 0.02, g.theta);
    }
    let run = run_closed_loop(&mut Idle, &task, 1, 5.0, &params, &mut ());
    assert!(!run.report.success);
    assert_eq!(run.report.stop, StopReason::Stuck);
}

/// Regression (nrs-paper runs since `cfdb38d`, e.g. inside-box-6 seed 5499040562304551 with
/// mono-NRS, 32 pushes skipped): PUSH docked with the fence slid along the rear object's
/// face where the centred fence overlaps a wall, but Γ's executor docked centred behind the
/// observed object, found no transit to that pose and skipped the push ("no transit
/// path"). The replan chose the same slid dock, and the run ended "stuck".
#[test]
fn a_policy_push_docked_with_the_fence_slid_along_the_face_is_executed_slid() {
    use corral_core::plan::PolicyPush;
    // object 2 flush against the bin's bottom wall, 1.2 cm left of its slot: the only push
    // docks on its left face, and the centred fence overlaps the wall
    let seed = 4307465070749988;
    let mut task = Task::load("nrs/inside-box-3", Some(seed)).unwrap();
    task.initial.poses[0] = Pose2::new(0.05207, -0.12697, 0.12190);
    task.initial.poses[1] = Pose2::new(-0.05394, -0.12829, 0.10137);
    task.initial.poses[2] = Pose2::new(-0.16214, -0.13250, 0.0);
    let setup = corral_exec::RunSetup::new("mono-nrs", &task, &[]).unwrap();
    let mut planner = setup.planner;
    let problem = Problem {
        task: &task,
        start: &task.initial,
        seed,
        cycle: 0,
        pusher: None,
    };
    let out = planner.solve(&problem, &Budget::seconds(60.0), &mut ());
    assert_eq!(out.status, PlanStatus::Exact, "{:?}", out.message);
    let (push, predicted): (&PolicyPush, _) = out
        .plan
        .steps
        .iter()
        .find_map(|s| match &s.step {
            PlanStep::PolicyPush(p) => Some((p, s.predicted.as_ref())),
            _ => None,
        })
        .expect("a policy push");
    assert!(
        push.lateral.abs() >= 0.005,
        "the plan docks slid: {}",
        push.lateral
    );
    // the placed-object watch takes a longer look as the push begins, which draws other
    // observation noise for the policy; with those draws this push, slid 2.5–3 cm off the
    // rear's centre against the wall, ends after one action (the policy's recentring is
    // blocked by the wall), so the slid docking is checked on the draws it was found on
    let mut params = setup.params.clone();
    params.exec.placed_watch = 0.0;
    let mut ex = corral_exec::Executor::new(&task, &params, seed);
    let mut obs = ex.world.observe();
    let goal = task
        .goal
        .pose_targets()
        .find(|g| g.object == 2)
        .unwrap()
        .pose;
    let off = |s: &corral_core::scene::State| s.poses[2].position().dist(goal.position());
    let before = off(&ex.world.true_state());
    let rec = ex.execute_policy_push(0, push, predicted, &mut obs);
    assert!(rec.executed, "{:?}", rec.blocked);
    let after = off(&ex.world.true_state());
    assert!(
        after < before,
        "object 2 went toward its slot: {before} → {after}"
    );
}

/// Regression (nrs-paper tabletop sweep with the placed-object watch, tabletop-10 trial 1,
/// seed 1309264575293061, and tabletop-8 trial 5 at `6e00f7a`): the run stopped "at the
/// goal" with an object turned 10.0° from its slot, just outside the task's 10°. The loop's
/// goal was tightened by 2 mm in position only, so a look that showed the object at 9.9°
/// ended the run. Now its rotation tolerance is tightened too (`goal_margin_angle`, 1°), and
/// the loop turns such an object further in before it stops.
#[test]
fn the_loop_does_not_stop_at_the_goal_on_a_look_that_shows_an_object_just_inside_its_rotation_tolerance(
) {
    let task = Task::load("test/nrs-2", Some(0)).unwrap();
    let mut s = task.initial.clone();
    for g in task.goal.pose_targets() {
        s.poses[g.object] = g.pose;
    }
    let looks = |deg: f64| {
        let mut s = s.clone();
        s.poses[0].theta += deg.to_radians();
        s
    };
    let params = RunParams::default().exec;
    let strict = params.strict_goal(&task.goal);
    let position_only = corral_exec::ExecParams {
        goal_margin_angle: 0.0,
        ..params.clone()
    }
    .strict_goal(&task.goal);
    // seen at 9.9°: the task's goal holds, and held for the loop's before; not now
    assert!(task.goal.satisfied(&task, &looks(9.9)));
    assert!(position_only.satisfied(&task, &looks(9.9)));
    assert!(!strict.satisfied(&task, &looks(9.9)));
    // 1° inside, the loop's goal holds
    assert!(strict.satisfied(&task, &looks(8.9)));
    // the position margin is as it was: 2 mm
    let mut off = looks(0.0);
    off.poses[0].y += 0.0085;
    assert!(!strict.satisfied(&task, &off));
    off.poses[0].y -= 0.001;
    assert!(strict.satisfied(&task, &off));
}

/// Cycle 0 (where the goal is not reached yet): the plan NRS makes when one push places
/// object 0 — the push, then a policy push that fails at once (its chain names no object
/// of the task), then the transit home. Later cycles plan nothing.
struct LastPlacementFails {
    model: RapierPushModel,
}

impl Planner for LastPlacementFails {
    fn name(&self) -> &'static str {
        "last-placement-fails"
    }
    fn solve(&mut self, p: &Problem<'_>, _b: &Budget, _o: &mut dyn PlanObserver) -> PlanOutcome {
        use corral_core::plan::{PolicyPush, Transit};
        let mut plan = Plan::default();
        if p.cycle == 0 {
            let push = push_ahead(p.task, p.start);
            let predicted = self.model.simulate_push(p.start, &push, None).state;
            let end = push.path[0];
            let home = corral_plan::paths::home_pose(p.task);
            plan.steps = vec![
                PlannedStep {
                    step: PlanStep::Push(push),
                    predicted: Some(predicted.clone()),
                },
                PlannedStep {
                    step: PlanStep::PolicyPush(PolicyPush {
                        chain: vec![corral_core::scene::ObjectId(99)],
                        transit: vec![end],
                        dock: end,
                        lateral: 0.0,
                        path: vec![Pose2::new(end.x + 0.05, end.y, 0.0)],
                        ee_path: Vec::new(),
                    }),
                    predicted: Some(predicted.clone()),
                },
                PlannedStep {
                    step: PlanStep::Transit(Transit {
                        path: vec![end, home],
                        lifted: false,
                    }),
                    predicted: Some(predicted),
                },
            ];
        }
        approximate(plan, p)
    }
}

#[test]
fn a_run_whose_last_placement_fails_inside_the_goal_still_ends_with_its_transit_home() {
    // regression: a policy push that left its object within the goal but short of the
    // policy's end tolerances counted as a failed placement, which dropped the rest of the
    // plan, the final transit home (Alg. 1's q_F) with it; the loop then stopped at the goal
    // with the fence beside the object, and the run's travel left out the way home
    let text = corral_core::catalog::source("test/nrs-2").unwrap();
    // object 0's goal 6 cm ahead of it (3 cm, 30°), object 1 at its goal already
    let text = text
        .replace(
            "pose = [0.15, -0.1, 0.0]",
            "pose = [-0.09, -0.1, 0.0]\nposition_tolerance = 0.03\nrotation_tolerance = 0.5",
        )
        .replace("pose = [0.15, 0.12, 0.0]", "pose = [-0.15, 0.1, 0.3]");
    let spec = corral_core::task::TaskSpec::from_toml(&text, "test/nrs-2").unwrap();
    let task = spec.validate(Some(0)).unwrap();
    let setup = corral_exec::RunSetup::new("nrs", &task, &[]).unwrap();
    let mut planner = LastPlacementFails {
        model: RapierPushModel::new(&task, PhysicsParams::default()),
    };
    let run = run_closed_loop(&mut planner, &task, 3, 5.0, &setup.params, &mut ());
    assert_eq!(run.report.stop, StopReason::Goal, "{:?}", run.report);
    assert_eq!(run.report.cycles, 1);
    assert_eq!(run.robot_pushes.len(), 2);
    assert_eq!(run.robot_pushes[1].placed, Some(false));
    // the fence went to the push's start and came back from its end
    let home = corral_plan::paths::home_pose(&task).position();
    let push = push_ahead(&task, &task.initial);
    let there_and_back = push.start.position().dist(home) + push.path[0].position().dist(home);
    assert!(
        run.report.transit_m > there_and_back - 0.01,
        "{} m of transit against {there_and_back:.3} m there and back",
        run.report.transit_m
    );
}

#[test]
fn a_pusher_left_lifted_over_an_object_in_a_planar_task_is_put_down_for_its_next_push() {
    // regression (nrs/open-space-8, seed 3700694205768727): the boundary guard left the
    // fence lifted above an object; a planar transit lowered it where it hovered, which the
    // object refused, so every later push was blocked ("Occupied") until the run was stuck
    let task = Task::load("test/nrs-2", Some(0)).unwrap();
    let mut ex = Executor::new(&task, &RunParams::default(), 1);
    ex.world.transit_to(task.initial.poses[1]);
    assert_eq!(ex.world.lower(), Err(LowerError::Occupied(1)));
    let mut obs = ex.world.observe();
    let push = push_ahead(&task, &obs);
    let rec = ex.execute_push(0, &push, None, &mut obs);
    assert!(rec.executed, "{:?}", rec.blocked);
    assert!(!ex.world.is_lifted());
    assert!(
        obs.poses[0].x > task.initial.poses[0].x + 0.02,
        "object 0 pushed: {:?}",
        obs.poses[0]
    );
}

#[test]
fn the_boundary_guard_of_a_planar_task_slides_to_its_pushes_without_lifting_the_pusher() {
    // regression (the same run): the guard's pushes transited lifted in a task whose
    // end-effector stays on the table; one whose start it could not lower at left the fence
    // hovering there. Object 0's centre 1 cm past the inner square's edge (0.4 m)
    let task = Task::load("test/nrs-2", Some(0)).unwrap();
    let mut start = task.initial.clone();
    start.poses[0] = Pose2::new(0.41, -0.1, 0.0);
    let mut ex = Executor::new_from(&task, &start, &RunParams::default(), 1);
    let mut obs = ex.world.observe();
    let mut records = RunRecords::default();
    assert!(execute_guard(&mut ex, 0, &mut obs, &mut (), &mut records));
    assert_eq!(ex.world.totals().lifts, 0, "the fence never left the table");
    assert!(!ex.world.is_lifted());
    assert!(
        ex.world.totals().transit_travel_m > 0.3,
        "it slid from home"
    );
    assert!(
        obs.poses[0].x < 0.39,
        "object 0 back inside: {:?}",
        obs.poses[0]
    );
}

/// A policy push of object `k`, seen at `here`, alone along +x: the fence docked behind it
/// (slid `lateral` along its face) from where it stands, `n` waypoints `step` apart.
fn push_along_x(
    task: &Task,
    ex: &Executor,
    k: usize,
    here: Pose2,
    step: f64,
    n: usize,
    lateral: f64,
) -> corral_core::plan::PolicyPush {
    corral_core::plan::PolicyPush {
        chain: vec![task.objects[k].id],
        transit: vec![ex.world.pusher_pose()],
        dock: Pose2::new(here.x - 0.06, here.y, 0.0),
        lateral,
        path: (1..=n)
            .map(|i| Pose2::new(here.x + step * i as f64, here.y, 0.0))
            .collect(),
        ee_path: Vec::new(),
    }
}

/// Regression (nrs-paper tabletop-8 trial 7, seed 5984316205739645, nrs at `c03b922`): a
/// policy push of object 0 carried loose object 4 ahead of it 31 cm, where the model had it
/// go 10 cm, past x = 0.42 m − its half-length, the edge of the fence's reach: nothing could
/// push it back, and the run ended "stuck" at 7 of 8. The strand watch now stops such a push
/// while the fence can still get behind the loose object with 3 cm to spare.
#[test]
fn a_push_that_carries_a_loose_object_toward_the_edge_of_the_reach_stops_before_it_strands_it() {
    use corral_plan::paths::reach_slack;
    let task = Task::load("nrs/tabletop-2", Some(1)).unwrap();
    let goal = |k: usize| {
        let g = task
            .goal
            .pose_targets()
            .find(|g| g.object == k)
            .expect("a goal pose");
        (g.pose, g.position_tolerance)
    };
    let (g0, _) = goal(0);
    let (g1, tol1) = goal(1);
    let room = |s: &State| reach_slack(&task, 1, &s.poses[1], g1.position(), tol1);
    // object 0 pushed 40 cm along +x from `x0`, loose object 1 in line ahead of it from
    // `x1`: the chain carries it toward the reach's edge, in `params`
    let push = |x0: f64, x1: f64, params: &RunParams| {
        let mut task = task.clone();
        task.initial.poses[0] = Pose2::new(x0, g0.y, 0.0);
        task.initial.poses[1] = Pose2::new(x1, g0.y, 0.0);
        let mut ex = Executor::new(&task, params, 1);
        let mut obs = ex.world.observe();
        let push = push_along_x(&task, &ex, 0, obs.poses[0], 0.04, 10, 0.0);
        let rec = ex.execute_policy_push(0, &push, None, &mut obs);
        assert!(rec.executed, "{:?}", rec.blocked);
        (rec.disturbed, ex.world.true_state())
    };
    let mut watched = corral_exec::RunSetup::new("nrs", &task, &[])
        .unwrap()
        .params;
    // the strand watch alone: the carry watch would stop this carry as it enters the grid
    watched.exec.carry_watch = 0.0;
    let mut unwatched = watched.clone();
    unwatched.exec.strand_watch = -1.0;
    let margin = watched.exec.strand_watch;
    let id1 = Some(task.objects[1].id);
    // from the left region: unwatched, the push strands object 1 beyond the reach; watched,
    // it stops short of its end with the fence's room behind object 1 near the margin
    let (seen, carried) = push(-0.05, 0.06, &unwatched);
    assert_eq!(seen, None);
    assert!(
        room(&carried) < 0.0,
        "object 1 carried to {:?}",
        carried.poses[1]
    );
    let (seen, stopped) = push(-0.05, 0.06, &watched);
    assert_eq!(seen, id1);
    assert!(
        room(&stopped) > margin - 0.02,
        "object 1 stopped at {:?}, {} m of room",
        stopped.poses[1],
        room(&stopped)
    );
    assert!(stopped.poses[0].x < carried.poses[0].x - 0.02);
    // object 1 already inside the margin as the push begins (x = 0.37 m): stopped 8 mm of
    // room below where it started, still within the fence's reach
    let start = {
        let mut s = task.initial.clone();
        s.poses[1] = Pose2::new(0.37, g0.y, 0.0);
        room(&s)
    };
    assert!(start > 0.0 && start < margin, "{start}");
    let (seen, carried) = push(0.27, 0.37, &unwatched);
    assert_eq!(seen, None);
    assert!(
        room(&carried) < 0.0,
        "object 1 carried to {:?}",
        carried.poses[1]
    );
    let (seen, stopped) = push(0.27, 0.37, &watched);
    assert_eq!(seen, id1);
    assert!(
        room(&stopped) > 0.0 && room(&stopped) < start,
        "object 1 stopped at {:?}, {} m of room (at the start {start} m)",
        stopped.poses[1],
        room(&stopped)
    );
}

/// Regression (nrs-paper inside-box-7 trial 4, seed 3410696076340760, nrs at `7234e3b`):
/// object 6's push brushed loose object 3, 3.5 cm from its slot, and shoved it 4.7 cm on
/// past it into the bin's corner where the model had it move 7 mm; no fence could get
/// behind it there, and the run ended "stuck". The near-slot watch now stops a push that
/// shoves a loose object near its slot and a wall 1.5 cm off the way the model has it go,
/// and the loop replans from there; a shove the model predicts goes on, and a task without
/// walls is not watched.
#[test]
fn a_push_that_shoves_a_loose_neighbour_from_its_slot_stops_where_the_model_did_not_have_it_go() {
    // `by`, 3 cm past its slot along +x and 3.5 cm off it, standing across it (in a bin's
    // bottom row 2.5 cm from the wall), shoved along +x by a push of `ch` from behind it;
    // returns what stopped the push, `by`'s distances from its slot at the start and after,
    // and the arrangement after it
    let shove = |name: &str, by: usize, ch: usize, params: &RunParams, model: Model| {
        let mut task = Task::load(name, Some(0)).unwrap();
        let goal = task
            .goal
            .pose_targets()
            .find(|g| g.object == by)
            .expect("a goal pose")
            .pose;
        task.initial.poses[by] =
            Pose2::new(goal.x + 0.03, goal.y + 0.035, std::f64::consts::FRAC_PI_2);
        task.initial.poses[ch] = Pose2::new(goal.x - 0.06, goal.y + 0.035, 0.0);
        let off = |s: &State| s.poses[by].position().dist(goal.position());
        let mut ex = Executor::new(&task, params, 1);
        let mut obs = ex.world.observe();
        // the 12 cm fence slid 1 cm off the wall (the policy recentres beyond 2 cm)
        let push = push_along_x(&task, &ex, ch, obs.poses[ch], 0.03, 8, 0.01);
        let predicted = match model {
            Model::None => None,
            Model::Stays => Some(task.initial.clone()),
            Model::Has(s) => Some(s),
        };
        let rec = ex.execute_policy_push(0, &push, predicted.as_ref(), &mut obs);
        assert!(rec.executed, "{:?}", rec.blocked);
        let after = ex.world.true_state();
        let seen = rec.disturbed.and_then(|id| task.index_of(id));
        (seen, off(&task.initial), off(&after), after)
    };
    enum Model {
        None,
        Stays,
        Has(State),
    }
    let bin = "nrs/inside-box-2";
    let task = Task::load(bin, Some(0)).unwrap();
    let goal_x = |k: usize| {
        task.goal
            .pose_targets()
            .find(|g| g.object == k)
            .expect("a goal pose")
            .pose
            .x
    };
    // the bystander by the right slot of the bin's bottom row, along its long wall, so
    // that the chain has room behind it
    let (by, ch) = if goal_x(1) > goal_x(0) {
        (1, 0)
    } else {
        (0, 1)
    };
    let watched = corral_exec::RunSetup::new("nrs", &task, &[])
        .unwrap()
        .params;
    assert_eq!(watched.exec.near_watch, 0.015);
    let mut unwatched = watched.clone();
    unwatched.exec.near_watch = 0.0;
    // unwatched, the chain shoves the bystander along the wall to the end of the push
    let (seen, start, unwatched_off, shoved) = shove(bin, by, ch, &unwatched, Model::None);
    assert!(start < corral_exec::NEAR_SLOT);
    assert_eq!(seen, None);
    assert!(unwatched_off > 0.12, "shoved to {:?}", shoved.poses[by]);
    // watched, with a model that has it stay, the push stops once the shove passes the
    // margin on two looks in a row (an action of the policy moves it up to 2 cm)
    let (seen, _, off, _) = shove(bin, by, ch, &watched, Model::Stays);
    assert_eq!(seen, Some(by));
    assert!(
        off > start + 0.015 && off < start + 0.055,
        "stopped {off} m from its slot (started {start} m)"
    );
    // a shove the model predicts is not stopped: the run is the unwatched one
    let (seen, _, off, _) = shove(bin, by, ch, &watched, Model::Has(shoved));
    assert_eq!(seen, None);
    assert!((off - unwatched_off).abs() < 1e-9);
    // in the open (no static obstacles) nothing is watched
    let open = "test/nrs-2";
    let (seen, start, off, _) = shove(open, 1, 0, &watched, Model::Stays);
    assert!(start < corral_exec::NEAR_SLOT);
    assert_eq!(seen, None);
    assert!(off > 0.12, "shoved {off} m from its slot in the open");
}

/// Regression (nrs-paper tabletop-6 trial 10, seed 4257772615239584, nrs at `08b2a6b`): a
/// policy push of object 1 carried loose object 4 along 30 cm into the goal grid, where the
/// model had it brushed 6 cm aside; object 4 wedged between two placed objects in the slot
/// of object 5, where the fence could not get behind it, and the run spent its budget
/// pushing object 5 about (out of budget at 4 of 6). The carry watch now stops a push that
/// carries a loose object 3 cm off the way the model has it go into the goal grid (within
/// 1 cm of a goal footprint), and the loop replans from there; a carry elsewhere, or one
/// the model predicts, goes on, and a task without a reachable region is not watched.
#[test]
fn a_push_that_carries_a_loose_object_into_the_goal_grid_stops_where_the_model_did_not_have_it_go()
{
    // object 0 pushed 24 cm along +x from `x0` toward its slot, loose object 1 in line
    // 11 cm ahead of it: returns what stopped the push, how far object 1 went and the
    // arrangement after it
    let carry = |name: &str, x0: f64, params: &RunParams, model: Option<&State>| {
        let mut task = Task::load(name, Some(1)).unwrap();
        let y = task
            .goal
            .pose_targets()
            .find(|g| g.object == 0)
            .expect("a goal pose")
            .pose
            .y;
        task.initial.poses[0] = Pose2::new(x0, y, 0.0);
        task.initial.poses[1] = Pose2::new(x0 + 0.11, y, 0.0);
        let mut ex = Executor::new(&task, params, 1);
        let mut obs = ex.world.observe();
        let push = push_along_x(&task, &ex, 0, obs.poses[0], 0.04, 6, 0.0);
        let predicted = model.cloned().unwrap_or_else(|| task.initial.clone());
        let rec = ex.execute_policy_push(0, &push, Some(&predicted), &mut obs);
        assert!(rec.executed, "{:?}", rec.blocked);
        let after = ex.world.true_state();
        let went = after.poses[1]
            .position()
            .dist(task.initial.poses[1].position());
        let seen = rec.disturbed.and_then(|id| task.index_of(id));
        (seen, went, after)
    };
    let table = "nrs/tabletop-2";
    let task = Task::load(table, Some(1)).unwrap();
    let watched = corral_exec::RunSetup::new("nrs", &task, &[])
        .unwrap()
        .params;
    assert_eq!(watched.exec.carry_watch, 0.03);
    let mut unwatched = watched.clone();
    unwatched.exec.carry_watch = 0.0;
    // unwatched, the chain carries object 1 into the goal grid, toward object 0's slot
    let (seen, went, carried) = carry(table, -0.05, &unwatched, None);
    assert_eq!(seen, None);
    assert!(went > 0.15, "object 1 carried to {:?}", carried.poses[1]);
    // watched, with a model that has object 1 stay, the push stops as it carries object 1
    // into the grid (on two looks in a row: an action of the policy moves it up to 2 cm)
    let (seen, stopped, _) = carry(table, -0.05, &watched, None);
    assert_eq!(seen, Some(1));
    assert!(stopped < went - 0.02, "object 1 stopped {stopped} m on");
    // a carry the model predicts is not stopped: the run is the unwatched one
    let (seen, went_too, _) = carry(table, -0.05, &watched, Some(&carried));
    assert_eq!(seen, None);
    assert!((went - went_too).abs() < 1e-9);
    // a carry within the left region, far from the goal grid, goes on
    let (seen, went, _) = carry(table, -0.4, &watched, None);
    assert_eq!(seen, None);
    assert!(went > 0.15, "object 1 carried {went} m in the left region");
    // in the open (no reachable region) nothing is watched
    let (seen, went, _) = carry("test/nrs-2", -0.05, &watched, None);
    assert_eq!(seen, None);
    assert!(went > 0.15, "object 1 carried {went} m in the open");
}

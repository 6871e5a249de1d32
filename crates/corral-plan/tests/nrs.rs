//! NRS and its variants (paper 000) in their model: nested pushes save end-effector travel
//! over single pushes, plRS clears blockers, krrt pushes through physics without the policy.

use corral_core::plan::PlanStep;
use corral_core::planner::{Budget, PlanStatus, Problem};
use corral_core::task::{Task, TaskSpec};
use corral_plan::registry;

/// Two cuboids on a 1.2 m open table, the second beside the first one's path, goals in a
/// packed row far ahead: the textbook nested push (paper 000 Fig. 3).
fn beside_the_path() -> Task {
    let toml = r#"
        name = "beside-the-path"
        transit = "planar"
        [workspace]
        size = [1.2, 1.0]
        out_of_bounds = 0.1
        [[classes]]
        name = "c"
        [[objects]]
        id = 0
        class = "c"
        shape = { type = "box", size = [0.095, 0.065] }
        pose = [-0.3, 0.0, 1.5707963]
        mass = 0.2
        friction = 0.5
        [[objects]]
        id = 1
        class = "c"
        shape = { type = "box", size = [0.095, 0.065] }
        pose = [-0.1, 0.15, 1.5707963]
        mass = 0.2
        friction = 0.5
        [[goal.poses]]
        object = 0
        pose = [0.32, 0.0, 1.5707963]
        [[goal.poses]]
        object = 1
        pose = [0.254, 0.0, 1.5707963]
        [pusher]
        type = "fence"
        width = 0.12
        thickness = 0.01
    "#;
    TaskSpec::from_toml(toml, "beside-the-path")
        .unwrap()
        .validate(None)
        .unwrap()
}

fn plan(planner: &str, task: &Task, overrides: &[String]) -> corral_plan::ModelRun {
    plan_seeded(planner, task, overrides, 0)
}

fn plan_seeded(
    planner: &str,
    task: &Task,
    overrides: &[String],
    seed: u64,
) -> corral_plan::ModelRun {
    let mut p = registry::create(planner, task, overrides).unwrap();
    corral_plan::plan_in_model(
        p.as_mut(),
        task,
        &task.initial,
        seed,
        &Budget::seconds(60.0),
        &mut (),
    )
}

#[test]
fn nrs_pushes_a_pair_beside_the_path_together_and_mono_nrs_does_not() {
    let task = beside_the_path();
    let nested = plan("nrs", &task, &[]);
    assert!(
        nested.goal_reached,
        "{:?} {:?}",
        nested.status, nested.message
    );
    let chains: Vec<usize> = nested
        .plan
        .steps
        .iter()
        .filter_map(|s| match &s.step {
            PlanStep::PolicyPush(p) => Some(p.chain.len()),
            _ => None,
        })
        .collect();
    assert!(chains.contains(&2), "no nested push: {chains:?}");
    let mono = plan("mono-nrs", &task, &[]);
    assert!(mono.goal_reached, "{:?} {:?}", mono.status, mono.message);
    assert_eq!(nested_pushes(&mono.plan), 0);
    // the pair pushed together travels less (the comparison over many scenes is the
    // nrs-paper benchmark's, Fig. 5)
    let (t_nested, t_mono) = (nested.plan.travel(), mono.plan.travel());
    assert!(
        t_nested < t_mono,
        "NRS {t_nested:.3} m, mono-NRS {t_mono:.3} m"
    );
}

fn nested_pushes(plan: &corral_core::plan::Plan) -> usize {
    plan.steps
        .iter()
        .filter(|s| matches!(&s.step, PlanStep::PolicyPush(p) if p.chain.len() > 1))
        .count()
}

#[test]
fn nrs_keeps_the_cheaper_of_its_nested_plan_and_the_singles_plan() {
    // `corral plan --task nrs/tabletop-4 --seed 1`: Alg. 1's first plan (`compare_singles`
    // off) nests two pairs; with it on, NRS returns whichever of that plan and mono-NRS's
    // costs less travel (seed 2 nested until the packed slot order of 0fb6d65)
    let task = Task::load("nrs/tabletop-4", Some(1)).unwrap();
    let first = plan_seeded("nrs", &task, &["compare_singles=false".to_string()], 1);
    let best = plan_seeded("nrs", &task, &[], 1);
    let mono = plan_seeded("mono-nrs", &task, &[], 1);
    for run in [&first, &best, &mono] {
        assert_eq!(run.status, PlanStatus::Exact, "{:?}", run.message);
    }
    assert!(nested_pushes(&first.plan) > 0, "Alg. 1's plan did not nest");
    assert_eq!(nested_pushes(&mono.plan), 0);
    let (t_first, t_best, t_mono) = (first.plan.travel(), best.plan.travel(), mono.plan.travel());
    assert!(
        t_best <= t_first.min(t_mono) + 1e-9,
        "NRS {t_best:.3} m, its nested plan {t_first:.3} m, mono-NRS {t_mono:.3} m"
    );
}

#[test]
fn a_singles_search_against_a_nested_plan_in_hand_stops_at_its_share_of_the_time() {
    // `CORRAL_NRS_TRACE=1 corral plan --task nrs/tabletop-10 --seed 862896588176489`: the
    // nested search found its plan in 4 s, and the singles search (`compare_singles`), with
    // no cutoff on its last restart, ran until the 120 s budget was spent and found nothing.
    // It now stops after `singles_time_factor` × the nested search's time; with 0 it does
    // no work at all, and the nested plan is returned as it was found
    let task = Task::load("nrs/tabletop-4", Some(1)).unwrap();
    let first = plan_seeded("nrs", &task, &["compare_singles=false".to_string()], 1);
    let capped = plan_seeded("nrs", &task, &["singles_time_factor=0".to_string()], 1);
    for run in [&first, &capped] {
        assert_eq!(run.status, PlanStatus::Exact, "{:?}", run.message);
    }
    assert!(nested_pushes(&first.plan) > 0, "Alg. 1's plan did not nest");
    assert_eq!(capped.counters.rollouts, first.counters.rollouts);
    assert_eq!(capped.counters.expansions, first.counters.expansions);
    assert_eq!(capped.plan.travel(), first.plan.travel());
}

#[test]
fn a_packed_replan_searches_single_pushes_first_and_keeps_their_plan() {
    // `CORRAL_NRS_TRACE=1 corral run --task nrs/tabletop-10 --planner nrs --seed
    // 7192712553939205 --budget 120`: every replan's nested search found no plan, each
    // taking half the planning time left before the singles search ran, and the run ended
    // out of planning budget at 7 of 10 (mono-NRS: 10 of 10 in 58 s). A replan of a packed
    // layout now searches with single pushes first and keeps the plan it finds. tabletop-4
    // seed 1's first plan nests (see above), so the order shows in the plan: run first
    // (and with `singles_time_factor` 0, which keeps the singles search from competing),
    // the nested search's replan nests.
    let task = Task::load("nrs/tabletop-4", Some(1)).unwrap();
    let replan = |planner: &str, overrides: &[&str]| {
        let overrides: Vec<String> = overrides.iter().map(|o| o.to_string()).collect();
        let mut p = registry::create(planner, &task, &overrides).unwrap();
        let out = p.solve(
            &Problem {
                task: &task,
                start: &task.initial,
                seed: 1,
                cycle: 1,
                pusher: None,
            },
            &Budget::seconds(60.0),
            &mut (),
        );
        assert_eq!(
            out.status,
            PlanStatus::Exact,
            "{planner}: {:?}",
            out.message
        );
        out
    };
    let singles_first = replan("nrs", &[]);
    let nested_first = replan(
        "nrs",
        &["singles_time_factor=0", "replan_singles_first=false"],
    );
    let mono = replan("mono-nrs", &[]);
    assert!(
        nested_pushes(&nested_first.plan) > 0,
        "the nested search's replan did not nest"
    );
    assert_eq!(nested_pushes(&singles_first.plan), 0);
    // the singles search is mono-NRS's (the same random draws)
    assert_eq!(singles_first.plan.travel(), mono.plan.travel());
    assert_eq!(singles_first.plan.steps.len(), mono.plan.steps.len());
}

#[test]
fn nrs_nests_a_pair_into_its_singles_plan_where_the_whole_plan_travels_less() {
    // `CORRAL_NRS_TRACE=1 corral plan --task nrs/open-space-8 --planner nrs --seed 4`: Alg.
    // 1's plan (one nested push, 25.93 m) costs more than the singles plan (23.84 m), which
    // pushes objects 2 and 6 one by one; pushed as a pair in place of the first of the two,
    // the rest of the plan made again in its order, the whole plan costs 23.41 m
    let task = Task::load("nrs/open-space-8", Some(4)).unwrap();
    let nested = plan_seeded("nrs", &task, &[], 4);
    let singles = plan_seeded("nrs", &task, &["nest_tries=0".to_string()], 4);
    for run in [&nested, &singles] {
        assert_eq!(run.status, PlanStatus::Exact, "{:?}", run.message);
    }
    assert_eq!(nested_pushes(&singles.plan), 0, "the kept plan nests");
    assert!(nested_pushes(&nested.plan) > 0, "no pair put into the plan");
    let (t_nested, t_singles) = (nested.plan.travel(), singles.plan.travel());
    assert!(
        t_nested < t_singles,
        "with the pair {t_nested:.3} m, without {t_singles:.3} m"
    );
}

#[test]
fn nrs_returns_a_first_plan_without_nested_pushes_without_searching_again() {
    // `corral plan --task nrs/open-space-6 --seed 1`: Alg. 1's first plan nests no pair, so
    // it is already a plan of single pushes; `compare_singles` used to search again anyway,
    // doubling NRS's planning time
    let task = Task::load("nrs/open-space-6", Some(1)).unwrap();
    let first = plan_seeded("nrs", &task, &["compare_singles=false".to_string()], 1);
    let best = plan_seeded("nrs", &task, &[], 1);
    for run in [&first, &best] {
        assert_eq!(run.status, PlanStatus::Exact, "{:?}", run.message);
    }
    assert_eq!(
        nested_pushes(&first.plan),
        0,
        "the scene's first plan nests"
    );
    assert_eq!(best.counters.rollouts, first.counters.rollouts);
    assert_eq!(best.counters.expansions, first.counters.expansions);
    assert_eq!(best.plan.travel(), first.plan.travel());
}

#[test]
fn every_nrs_variant_places_two_cuboids_in_its_model() {
    let task = Task::load("test/nrs-2", Some(0)).unwrap();
    for planner in ["nrs", "mono-nrs", "plrs", "krrt"] {
        let run = plan(planner, &task, &[]);
        assert!(
            run.goal_reached,
            "{planner}: {:?} {:?}",
            run.status, run.message
        );
        assert_eq!(run.status, PlanStatus::Exact);
        // the end-effector never lifts: every transit is planar
        for s in &run.plan.steps {
            if let PlanStep::Transit(t) = &s.step {
                assert!(!t.lifted, "{planner}");
            }
        }
    }
}

#[test]
fn nrs_refuses_a_task_without_goal_poses() {
    let task = Task::load("test/sort-4", Some(0)).unwrap();
    let run = plan("nrs", &task, &[]);
    assert_eq!(run.status, PlanStatus::UnsupportedTask);
    assert!(run.message.unwrap_or_default().contains("goal pose"));
}

#[test]
fn a_missing_policy_file_is_an_error_naming_it() {
    let task = beside_the_path();
    let err = registry::create("nrs", &task, &["policy=/nonexistent/file.policy".into()])
        .err()
        .expect("a missing policy file is an error");
    assert!(err.to_string().contains("nonexistent"), "{err}");
}

/// Regression (inside-box-4, seed 7907745166328170): after the first push in Γ, object 1 was
/// 1 cm short of its slot, turned 6° and pressed 3.6 mm into the bin's wall, with the fence
/// sunk into it. Every replan was infeasible, so the run stopped "stuck": the fence could not
/// back out of contact, and the short correction toward the slot had no room for the fence
/// turned along it (it reached into the wall) — flush on the object's face it fits.
#[test]
fn a_replan_from_a_fence_sunk_into_an_object_pressed_against_a_wall_is_feasible() {
    use corral_core::math::Pose2;
    use corral_core::planner::Problem;
    let seed = 7907745166328170;
    let task = Task::load("nrs/inside-box-4", Some(seed)).unwrap();
    let mut s = task.initial.clone();
    s.poses[0] = Pose2::new(0.139436, 0.016712, 0.898299);
    s.poses[1] = Pose2::new(-0.140490, -0.131004, 3.030771);
    s.poses[2] = Pose2::new(0.026126, 0.084551, -0.492466);
    s.poses[3] = Pose2::new(0.064459, -0.067044, -0.514298);
    let fence = Pose2::new(-0.139688, -0.096744, -1.856925);
    let mut p = registry::create("nrs", &task, &[]).unwrap();
    let problem = Problem {
        task: &task,
        start: &s,
        seed,
        cycle: 1,
        pusher: Some(fence),
    };
    let out = p.solve(&problem, &Budget::seconds(60.0), &mut ());
    assert_eq!(out.status, PlanStatus::Exact, "{:?}", out.message);
}

#[test]
fn an_object_flush_against_a_bins_wall_is_docked_with_the_fence_slid_along_its_face() {
    // `corral run --task nrs/inside-box-3 --planner mono-nrs --seed 4307465070749988` ended
    // "stuck" at 2/3: in Γ object 2 came to rest flush against the bin's bottom wall, 1.2 cm
    // left of its slot. The only push that fixes it docks on its left face, and the fence
    // (12 cm) centred on that face (6.5 cm) overlaps the wall; every cycle's search failed
    // in 8 ms. Slid 3 cm up along the face, the fence clears the wall and still covers it.
    let task = Task::load("nrs/inside-box-3", Some(4307465070749988)).unwrap();
    let mut stuck = task.initial.clone();
    stuck.poses[0] = corral_core::math::Pose2::new(0.05207, -0.12697, 0.12190);
    stuck.poses[1] = corral_core::math::Pose2::new(-0.05394, -0.12829, 0.10137);
    stuck.poses[2] = corral_core::math::Pose2::new(-0.16214, -0.13250, 0.0);
    let report = task.goal.report(&task, &stuck);
    assert_eq!(report.objects_at_goal(), 2, "the scene is the stuck one");
    let mut p = registry::create("mono-nrs", &task, &[]).unwrap();
    let run = corral_plan::plan_in_model(
        p.as_mut(),
        &task,
        &stuck,
        0,
        &Budget::seconds(60.0),
        &mut (),
    );
    assert_eq!(run.status, PlanStatus::Exact, "{:?}", run.message);
    assert!(run.goal_reached);
}

#[test]
fn a_search_that_places_nothing_releases_the_placed_neighbour_its_pushes_drag() {
    // `corral run --task nrs/open-space-8 --planner mono-nrs --seed 576942929673878` ended
    // "stuck" at 7/8: in Γ object 4 came to rest against placed object 1, 1.3 m from its
    // goal. Every push of 4 dragged 1 along (1.5 to 13 cm in the model), so every search
    // failed. Released, 1 may be nudged up to 3 cm by the first push and is placed again.
    use corral_core::math::Pose2;
    let task = Task::load("nrs/open-space-8", Some(576942929673878)).unwrap();
    let mut stuck = task.initial.clone();
    stuck.poses = vec![
        Pose2::new(0.01274, 0.64135, -1.63106),
        Pose2::new(0.79308, -0.33217, 3.13265),
        Pose2::new(-0.63725, 0.61184, -1.11781),
        Pose2::new(-0.06691, -0.05246, -2.70024),
        Pose2::new(0.77469, -0.39708, 3.12973),
        Pose2::new(-0.55280, -0.11621, -0.63680),
        Pose2::new(0.28054, 0.52486, -1.57624),
        Pose2::new(0.07098, 0.32710, -1.55608),
    ];
    assert_eq!(task.goal.report(&task, &stuck).objects_at_goal(), 7);
    reaches_the_goal_only_with_releases(&task, &stuck);
}

#[test]
fn a_placed_neighbour_turned_into_the_last_slot_is_released_so_the_slot_can_be_filled() {
    // `corral run --task nrs/inside-box-3 --planner mono-nrs --seed 5646294154192653` ended
    // "stuck" at 2/3: in Γ object 2 came to rest in its slot 6 mm off and turned 6°, within
    // its tolerance, and its corner reached into the slot of object 1 beside it. No path of
    // 1 ends in that slot while 2 counts as an obstacle, and no push disturbed 2, so no
    // release was tried: 25 searches in a row failed. Released, 2 may be shoved aside by
    // 1's push into the slot (up to 3 cm), and is placed again.
    use corral_core::math::Pose2;
    let task = Task::load("nrs/inside-box-3", Some(5646294154192653)).unwrap();
    let mut stuck = task.initial.clone();
    stuck.poses = vec![
        Pose2::new(0.04923, -0.13133, -3.13739),
        Pose2::new(-0.07376, -0.07177, -0.24246),
        Pose2::new(-0.14407, -0.12759, 3.03415),
    ];
    assert_eq!(task.goal.report(&task, &stuck).objects_at_goal(), 2);
    reaches_the_goal_only_with_releases(&task, &stuck);
}

/// mono-NRS's model loop from `stuck` reaches the goal with its releases, and not without
/// them (`max_releases=0`).
fn reaches_the_goal_only_with_releases(task: &Task, stuck: &corral_core::scene::State) {
    let plan = |overrides: &[String]| {
        let mut p = registry::create("mono-nrs", task, overrides).unwrap();
        corral_plan::plan_in_model(p.as_mut(), task, stuck, 1, &Budget::seconds(60.0), &mut ())
    };
    let released = plan(&[]);
    assert!(
        released.goal_reached,
        "{:?} {:?}",
        released.status, released.message
    );
    let held = plan(&["max_releases=0".to_string()]);
    assert!(!held.goal_reached, "{:?}", held.status);
}

#[test]
fn nrs_plans_the_same_with_and_without_its_rollout_memo() {
    // `corral plan --task nrs/open-space-4 --planner nrs --seed 2` backtracks: its search
    // pushes the same objects from the same docking poses in several branches, where only
    // objects placed far away differ. The memo answers those rollouts (33 of 60 at this
    // commit); the plan must be the one that simulates every push, step for step.
    let task = Task::load("nrs/open-space-4", Some(2)).unwrap();
    for planner in ["nrs", "mono-nrs"] {
        let with = plan_seeded(planner, &task, &[], 2);
        let without = plan_seeded(planner, &task, &["memo_rollouts=false".into()], 2);
        assert_eq!(with.status, without.status, "{planner}");
        assert_eq!(with.plan, without.plan, "{planner}: the plans differ");
        assert_eq!(with.final_state, without.final_state, "{planner}");
        assert_eq!(without.counters.reused_rollouts, 0, "{planner}");
        if planner == "nrs" {
            assert!(
                with.counters.reused_rollouts > 0,
                "the scene no longer repeats a push: pick one that does"
            );
            assert_eq!(
                with.counters.rollouts + with.counters.reused_rollouts,
                without.counters.rollouts,
                "every push the memo answered is one simulated without it"
            );
        }
    }
}

/// One planning cycle of `planner` from the task's start, capped by its pushes (not by
/// time, so that any machine gives the same answer).
fn first_cycle(
    planner: &str,
    task: &Task,
    seed: u64,
    overrides: &[String],
) -> corral_core::planner::PlanOutcome {
    let mut p = registry::create(planner, task, overrides).unwrap();
    let problem = Problem {
        task,
        start: &task.initial,
        seed,
        cycle: 0,
        pusher: None,
    };
    p.solve(
        &problem,
        &Budget::unlimited().with_max_expansions(3000),
        &mut (),
    )
}

#[test]
fn a_search_stuck_behind_an_object_it_cannot_push_restarts_with_fresh_draws() {
    // `corral plan --task nrs/open-space-10 --planner nrs --seed 8` at 65dc269: object 8's
    // push failed from every docking pose that the first run's draws gave, in each order of
    // the objects placed before it, and the search backtracked through those orders for
    // 81 873 nodes until its 120 s budget ended. A run that gives up after `restart_cutoff`
    // failed candidates starts over with other docking poses and paths.
    let task = Task::load("nrs/open-space-10", Some(8)).unwrap();
    let run = |overrides: &[String]| first_cycle("nrs", &task, 8, overrides);
    let restarting = run(&[]);
    assert_eq!(
        restarting.status,
        PlanStatus::Exact,
        "{:?}",
        restarting.message
    );
    let stuck = run(&["restart_cutoff=0".to_string()]);
    assert_ne!(
        stuck.status,
        PlanStatus::Exact,
        "the scene no longer gets stuck"
    );
}

#[test]
fn a_fence_boxed_in_by_the_objects_pushes_one_aside_before_it_places_any() {
    // `corral plan --task nrs/inside-box-6 --planner nrs --seed 2` pushed nothing in 120 s:
    // from the home pose, between the bin's right wall and objects 0 and 4, the fence
    // reached no docking pose for any object's goal push, so every search failed at once.
    // A preparatory push of one object opens room, and the search places every object
    // after it; without it (`max_opening_pushes=0`) the plan is empty.
    let task = Task::load("nrs/inside-box-6", Some(2)).unwrap();
    let solve = |overrides: &[String]| first_cycle("mono-nrs", &task, 2, overrides);
    let held = solve(&["max_opening_pushes=0".to_string()]);
    assert!(held.plan.is_empty(), "{:?}", held.status);
    let opened = solve(&[]);
    assert_eq!(opened.status, PlanStatus::Exact, "{:?}", opened.message);
    // the first push places nothing: it only makes room
    let first = opened.plan.steps.iter().find_map(|s| match &s.step {
        PlanStep::PolicyPush(_) => s.predicted.as_ref(),
        _ => None,
    });
    let first = first.expect("a policy push");
    assert_eq!(task.goal.report(&task, first).objects_at_goal(), 0);
    let end = opened.plan.final_prediction().unwrap();
    assert!(task.goal.satisfied(&task, end));
}

/// Cuboids standing beyond the reachable region (x > 0), each with its goal inside it, so
/// that no fence gets behind one for a push to its goal and every run of a search fails
/// at once: `objects` are (start, goal) positions, heading 0.
fn out_of_reach(objects: &[([f64; 2], [f64; 2])]) -> Task {
    let mut toml = String::from(
        r#"
        name = "out-of-reach"
        transit = "planar"
        reachable = [[-0.55, -0.45], [0.0, 0.45]]
        [workspace]
        size = [1.2, 1.0]
        out_of_bounds = 0.1
        [pusher]
        type = "fence"
        width = 0.12
        thickness = 0.01
        [[classes]]
        name = "c"
        "#,
    );
    for (id, (start, _)) in objects.iter().enumerate() {
        toml += &format!(
            "[[objects]]\nid = {id}\nclass = \"c\"\nshape = {{ type = \"box\", size = [0.095, 0.065] }}\npose = [{}, {}, 0.0]\nmass = 0.2\nfriction = 0.5\n",
            start[0], start[1]
        );
    }
    for (id, (_, goal)) in objects.iter().enumerate() {
        toml += &format!(
            "[[goal.poses]]\nobject = {id}\npose = [{}, {}, 0.0]\n",
            goal[0], goal[1]
        );
    }
    TaskSpec::from_toml(&toml, "out-of-reach")
        .unwrap()
        .validate(None)
        .unwrap()
}

/// The restarts of one failed planning call (cycle `cycle`) of `planner` on `task`.
fn restarts_of_a_failed_call(planner: &str, task: &Task, overrides: &[String], cycle: u64) -> u64 {
    let mut p = registry::create(planner, task, overrides).unwrap();
    let out = p.solve(
        &Problem {
            task,
            start: &task.initial,
            seed: 1,
            cycle,
            pusher: None,
        },
        &Budget::seconds(60.0),
        &mut (),
    );
    assert_ne!(out.status, PlanStatus::Exact, "{planner}");
    out.counters.restarts
}

#[test]
fn a_replan_restarts_at_most_replan_restarts_times_and_the_first_plan_max_restarts() {
    // regression: with the first plan's 24 restarts in every cycle, a replan that found no
    // full plan kept drawing (its cutoffs doubling) for the rest of the budget — open-space
    // 8 and 10 lost three runs to the 120 s budget that 8 restarts had solved. Object 0
    // stands beyond the reachable region, so that no fence gets behind it for a push to its
    // goal: every run of the search fails at once.
    let task = out_of_reach(&[([0.35, 0.0], [-0.3, 0.0])]);
    // the searches' restarts alone: no releases, preparatory or turning pushes, no singles
    // search beside the nested one
    let overrides: Vec<String> = [
        "max_restarts=5",
        "replan_restarts=2",
        "max_releases=0",
        "max_opening_pushes=0",
        "turning_pushes=false",
        "compare_singles=false",
    ]
    .map(String::from)
    .to_vec();
    for planner in ["nrs", "mono-nrs"] {
        let restarts = |cycle| restarts_of_a_failed_call(planner, &task, &overrides, cycle);
        assert_eq!(restarts(0), 5, "{planner}: the first plan");
        assert_eq!(restarts(1), 2, "{planner}: a replan");
        assert_eq!(restarts(3), 2, "{planner}: a later replan");
    }
}

#[test]
fn a_packed_replan_whose_singles_search_finds_nothing_still_searches_with_nested_pushes() {
    // regression: `corral run --task nrs/tabletop-6 --planner nrs --seed 8802391510443063
    // --budget 120` at 71641e0 ended stuck at 5 of 6: its 91 replans searched with single
    // pushes first, found nothing, and ran no nested search (whose pairs can move what no
    // single push does); the nested-first replans of a9ae6fc reached the goal. Both objects
    // stand beyond the reachable region, their goal slots side by side (a packed layout),
    // so that every search fails and each one shows in the restarts.
    let task = out_of_reach(&[([0.35, 0.0], [-0.3, 0.0]), ([0.35, 0.2], [-0.3, 0.075])]);
    let restarts = |cycle, first: &str| {
        let overrides: Vec<String> = [
            "max_restarts=3",
            "replan_restarts=2",
            "max_releases=0",
            "max_opening_pushes=0",
            "turning_pushes=false",
            first,
        ]
        .map(String::from)
        .to_vec();
        restarts_of_a_failed_call("nrs", &task, &overrides, cycle)
    };
    // the first plan: the nested search, then the singles search with the budget left
    assert_eq!(restarts(0, "replan_singles_first=true"), 6);
    // a replan: the singles search, then the nested search with the budget left, as when
    // the nested search runs first
    assert_eq!(restarts(1, "replan_singles_first=true"), 4);
    assert_eq!(restarts(1, "replan_singles_first=false"), 4);
}

#[test]
fn a_fence_boxed_into_a_bins_corner_slides_out_before_it_pushes_anything_else() {
    // `corral run --task nrs/inside-box-7 --planner nrs --seed 2964602967131240` ended
    // "stuck" with 1 of 7 placed: a push left the fence in the bin's top-left corner, between
    // the walls and objects 0 and 3, where no planar transit leaves; every docking pose was
    // out of reach, and the preparatory and turning pushes, which start with a transit,
    // could not start. The escape push slides the fence out from where it stands.
    use corral_core::math::Pose2;
    use corral_core::planner::Problem;
    let seed = 2964602967131240;
    let task = Task::load("nrs/inside-box-7", Some(seed)).unwrap();
    let mut s = task.initial.clone();
    s.poses = [
        (-0.160202, 0.009947, -0.269331),
        (0.144417, -0.127397, 0.1156),
        (-0.04199, 0.032395, -0.595214),
        (-0.134419, 0.095288, 0.885107),
        (0.16776, 0.081309, 2.002948),
        (-0.021052, -0.104244, 0.050835),
        (0.064854, 0.069262, -1.139121),
    ]
    .iter()
    .map(|&(x, y, th)| Pose2::new(x, y, th))
    .collect();
    let fence = Pose2::new(-0.201736, 0.115953, -0.818954);
    let solve = |overrides: &[&str]| {
        let overrides: Vec<String> = overrides.iter().map(|o| o.to_string()).collect();
        let mut p = registry::create("nrs", &task, &overrides).unwrap();
        let problem = Problem {
            task: &task,
            start: &s,
            seed,
            cycle: 2,
            pusher: Some(fence),
        };
        p.solve(&problem, &Budget::seconds(60.0), &mut ())
    };
    let quick = [
        "replan_restarts=1",
        "max_releases=0",
        "turning_pushes=false",
    ];
    let held = solve(&[&quick[..], &["max_opening_pushes=0"]].concat());
    assert!(held.plan.is_empty(), "{:?}", held.status);
    let out = solve(&quick);
    let Some(PlanStep::Push(first)) = out.plan.steps.first().map(|s| &s.step) else {
        panic!("a robot push first: {:?}", out.plan.steps.first());
    };
    assert_eq!(first.start, fence, "it starts where the fence stands");
    assert!(first.object.is_none());
    // then it gets somewhere: a policy push follows
    assert!(
        out.plan
            .steps
            .iter()
            .any(|s| matches!(s.step, PlanStep::PolicyPush(_))),
        "{:?}",
        out.status
    );
}

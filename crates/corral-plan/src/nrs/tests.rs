//! Unit tests of NRS, mono-NRS and krrt.

use super::krrt::KrrtPath;
use super::recovery::*;
use super::*;
use std::f64::consts::{FRAC_PI_2, PI};

#[test]
fn a_segments_placements_follow_its_steps_and_travel_when_joined_and_cut() {
    let cfg = |x: f64| Config {
        ee: Pose2::new(x, 0.0, 0.0),
        state: State::new(Vec::new()),
    };
    let step = || PlannedStep {
        step: PlanStep::Transit(Transit {
            path: vec![Pose2::new(0.0, 0.0, 0.0)],
            lifted: false,
        }),
        predicted: None,
    };
    let one = |k: usize, x: f64, cost: f64| {
        Segment {
            steps: vec![step(), step()],
            cost,
            ..Segment::default()
        }
        .placing(&[k], &cfg(x))
    };
    let joined = one(3, 0.0, 1.5)
        .then(one(5, 1.0, 2.0))
        .then(one(7, 2.0, 0.5));
    let at: Vec<(usize, usize, f64)> = joined
        .placements
        .iter()
        .map(|p| (p.objects[0], p.step, p.cost_before))
        .collect();
    assert_eq!(at, vec![(3, 0, 0.0), (5, 2, 1.5), (7, 4, 3.5)]);
    assert_eq!(joined.placements[1].start.ee.x, 1.0);
    let p = &joined.placements[2];
    let head = joined.truncated(p.step, p.cost_before);
    assert_eq!(head.steps.len(), 4);
    assert_eq!(head.cost, 3.5);
    assert_eq!(head.placements.len(), 2);
}

#[test]
fn the_restart_cutoff_doubles_from_run_to_run_and_the_last_run_has_none() {
    assert_eq!(restart_cutoff(40, 0, 8), Some(40));
    assert_eq!(restart_cutoff(40, 1, 8), Some(80));
    assert_eq!(restart_cutoff(40, 7, 8), Some(40 << 7));
    assert_eq!(
        restart_cutoff(40, 8, 8),
        None,
        "the last run searches to the end"
    );
    assert_eq!(restart_cutoff(40, 0, 0), None, "no restarts: no cutoff");
    assert_eq!(restart_cutoff(0, 3, 8), None, "0 turns the cutoff off");
    assert_eq!(restart_cutoff(usize::MAX / 2, 5, 10_000), Some(usize::MAX));
    assert_eq!(restart_cutoff(1, 200, 10_000), Some(usize::MAX));
}

fn goals_at(poses: &[Pose2]) -> Vec<PoseGoal> {
    poses
        .iter()
        .map(|p| PoseGoal {
            pose: *p,
            position_tolerance: 0.01,
            rotation_tolerance: 10f64.to_radians(),
            symmetry: 2,
        })
        .collect()
}

#[test]
fn only_nrs_searches_singles_again_krrt_runs_alg_1_as_written() {
    let policy = crate::registry::nrs_setup(&[]).unwrap().1;
    let params = NrsParams::default();
    assert!(compares_singles(NrsVariant::Nrs, &params, &policy));
    for v in [NrsVariant::Krrt, NrsVariant::MonoNrs, NrsVariant::Plrs] {
        assert!(!compares_singles(v, &params, &policy), "{v:?}");
    }
    let off = NrsParams {
        compare_singles: false,
        ..NrsParams::default()
    };
    assert!(!compares_singles(NrsVariant::Nrs, &off, &policy));
}

#[test]
fn a_pair_whose_rear_object_must_go_back_from_behind_the_front_one_saves_nothing() {
    let task = Task::load("test/nrs-2", Some(0)).unwrap();
    let mut s = task.initial.clone();
    // front 0 pushed along +x from (−0.3, 0) to (0.3, 0); rear 1 beside its path
    s.poses[0] = Pose2::new(-0.3, 0.0, 0.0);
    s.poses[1] = Pose2::new(-0.1, 0.12, 0.0);
    // the rear's goal right behind the front's: the chain leaves it there
    let behind = goals_at(&[Pose2::new(0.3, 0.0, 0.0), Pose2::new(0.2, 0.0, 0.0)]);
    assert!(expected_saving(&task, &s, &behind, 1, 0) > 0.05);
    // the rear's goal 40 cm back and to the side: it would be pushed back from against
    // the placed front object
    let back = goals_at(&[Pose2::new(0.3, 0.0, 0.0), Pose2::new(-0.1, -0.15, 0.0)]);
    assert_eq!(expected_saving(&task, &s, &back, 1, 0), f64::NEG_INFINITY);
    // regression: the chain arrives along the goal's body axis (here 40° up from its
    // straight way), and a rear goal 30 cm below the front's lies behind that, though
    // not behind the straight line the rule used to measure along
    let turned = goals_at(&[Pose2::new(0.3, 0.0, 0.7), Pose2::new(0.3, -0.3, 0.7)]);
    assert_eq!(expected_saving(&task, &s, &turned, 1, 0), f64::NEG_INFINITY);
    // the same goal straight beside the chain's arrival is fine
    let beside = goals_at(&[Pose2::new(0.3, 0.0, 0.7), Pose2::new(0.41, -0.18, 0.7)]);
    assert!(expected_saving(&task, &s, &beside, 1, 0) > 0.05);
}

#[test]
fn a_chain_turns_as_far_as_the_front_objects_axes_are_from_its_way() {
    let task = Task::load("test/nrs-2", Some(0)).unwrap();
    let mut s = task.initial.clone();
    s.poses[0] = Pose2::new(-0.3, 0.0, 0.0);
    // a cuboid's half-turn is the same pose: arriving turned by π is no turn
    let aligned = goals_at(&[Pose2::new(0.3, 0.0, PI), Pose2::default()]);
    assert!(chain_turn(&task, &s, &aligned, 0) < 1e-9);
    let turned = goals_at(&[Pose2::new(0.3, 0.0, 0.6), Pose2::default()]);
    assert!((chain_turn(&task, &s, &turned, 0) - 0.6).abs() < 1e-9);
    s.poses[0].theta = -0.3;
    assert!((chain_turn(&task, &s, &aligned, 0) - 0.3).abs() < 1e-9);
    // regression: the chain is lined up along the objects' x axes, so a goal turned a
    // right angle must be reached turning a right angle, though the goal's y axis points
    // along the way (the nearest axis at each end was measured alone: 0)
    s.poses[0].theta = 0.0;
    let across = goals_at(&[Pose2::new(0.3, 0.0, FRAC_PI_2), Pose2::default()]);
    assert!((chain_turn(&task, &s, &across, 0) - FRAC_PI_2).abs() < 1e-9);
}

#[test]
fn packed_goal_layouts_are_told_from_spread_out_ones() {
    for (name, packed) in [
        ("nrs/tabletop-6", true),
        ("nrs/inside-box-4", true),
        ("nrs/open-space-6", false),
        ("test/nrs-2", false),
    ] {
        let task = Task::load(name, Some(1)).unwrap();
        let goals = pose_goals(&task).unwrap();
        assert_eq!(packed_goals(&task, &goals), packed, "{name}");
    }
}

#[test]
fn a_turning_push_never_slides_the_fence_through_a_bins_wall() {
    // regression (`corral run --task nrs/inside-box-7 --planner nrs --seed
    // 2964602967131240`): the turning push of object 0, standing on end in the bin's
    // left corner, slid the fence 6 cm straight into the left wall, which the kinematic
    // fence passes through in the physics; it ended with its centre inside the wall,
    // where no later transit or slide could start
    let scene = [
        (-0.191277, -0.060937, -0.966981),
        (0.15114, -0.132497, -0.0),
        (0.051471, -0.12875, -0.081309),
        (-0.099641, 0.125781, -0.018194),
        (0.09583, 0.127189, 3.072953),
        (-0.094922, -0.111018, -1.325471),
        (-0.001688, 0.130189, -0.046878),
    ];
    let ee = Pose2::new(0.015123, -0.085698, -1.375244);
    with_scene(
        "nrs/inside-box-7",
        2964602967131240,
        &scene,
        Some(ee),
        |p, cfg, placed, rem| {
            assert_eq!(rem, [0, 5], "the scene is the run's");
            let (seg, _) = p.turning_push(cfg, rem, placed).expect("a turning push");
            let Some(PlanStep::Push(push)) = seg.steps.last().map(|s| &s.step) else {
                panic!("a robot push");
            };
            let end = push.path[0];
            let d = end.position() - push.start.position();
            assert!(
                slide_clear(p.task, &push.start, d.normalized(), d.norm()),
                "{:?} -> {end:?}",
                push.start
            );
        },
    );
}

#[test]
fn a_turning_push_does_not_shove_its_object_past_its_slot_against_a_wall() {
    // regression (`corral run --task nrs/inside-box-6 --planner nrs --seed
    // 4606579465978459`): object 4, standing on end beside its slot, was turned by the
    // push that turned it most, which also shoved it 3.5 cm right of its slot, 1.3 cm
    // from the bin's wall; no fence gets between them to push it back, and the run
    // ended "stuck" at 5 of 6
    let scene = [
        (-0.053686, -0.130039, 0.047571),
        (0.046923, -0.132144, 0.00693),
        (-0.10258, 0.129035, 0.001079),
        (-0.152018, -0.125782, 0.14581),
        (0.154614, -0.117022, 1.585495),
        (-0.002552, 0.1325, PI),
    ];
    with_scene(
        "nrs/inside-box-6",
        4606579465978459,
        &scene,
        None,
        |p, cfg, placed, rem| {
            assert_eq!(rem, [4], "the scene is the run's");
            let (_, next) = p.turning_push(cfg, rem, placed).expect("a turning push");
            let goal = p.goals[4].pose.position();
            let drift = next.state.position(4).dist(goal) - cfg.state.position(4).dist(goal);
            assert!(
                drift <= TURN_MAX_DRIFT || p.dockable(&next, 4),
                "{:.1} cm farther from its slot, where the fence cannot dock: {:?}",
                drift * 100.0,
                next.state.poses[4]
            );
        },
    );
}

#[test]
fn a_turning_push_does_not_turn_its_object_into_a_corner_it_cannot_be_pushed_out_of() {
    // regression (`corral run --task nrs/inside-box-7 --planner nrs --seed
    // 2072141870805148`): object 6, 2.9 cm from its slot and turned 26 deg, was turned
    // square by a push that also carried it 1.6 cm farther, into the corner of the
    // bin's bottom and right walls. A docking pose was free there (a slanted push into
    // the bottom wall), but no push moves the object out of the corner, and the run
    // ended "stuck" at 6 of 7
    let scene = [
        (-0.142397, -0.126163, 0.062819),
        (0.050278, -0.126611, 3.137391),
        (-0.045034, -0.125926, 3.128843),
        (0.099385, 0.123556, -3.094570),
        (-0.094824, 0.127483, -3.050750),
        (0.001527, 0.130264, -3.093795),
        (0.176150, -0.114893, 0.456378),
    ];
    let ee = Pose2::new(0.210271, -0.060601, -2.731053);
    with_scene(
        "nrs/inside-box-7",
        2072141870805148,
        &scene,
        Some(ee),
        |p, cfg, placed, rem| {
            assert_eq!(rem, [6], "the scene is the run's");
            if let Some((_, next)) = p.turning_push(cfg, rem, placed) {
                let off = next.state.position(6).dist(p.goals[6].pose.position());
                assert!(
                    p.heading_error(6, &next.state) >= TURN_MIN_ERROR
                        || off <= WORK_NEAR
                        || (p.way_back_clear(&next, 6) && p.dockable(&next, 6)),
                    "no push moves object 6 toward its slot after the turning push: {:?}",
                    next.state.poses[6]
                );
            }
        },
    );
}

#[test]
fn an_object_wedged_in_its_slot_turned_just_past_its_tolerance_is_settled_by_a_short_push() {
    // regression (`corral run --task nrs/tabletop-10 --planner mono-nrs --seed
    // 1755632562409634`): object 0 came to rest in its near-column slot between placed
    // objects 7 and 1, 6 mm off and turned 10.2 deg (the tolerance is 10). No object path
    // leaves the slot and comes back, the only free dock is on its open side, and it is
    // turned too little for a pivot: the run ended "stuck" at 9 of 10
    let scene = [
        (0.199297, 0.081065, -0.178752),
        (0.202724, 0.006709, 2.972676),
        (0.305676, -0.147445, 3.093088),
        (0.204779, -0.080677, 0.046485),
        (0.304297, 0.146368, -3.103153),
        (0.301555, -0.078677, -0.005156),
        (0.302130, 0.076662, 3.135791),
        (0.198468, 0.153637, -0.002405),
        (0.301870, 0.004640, 3.114285),
        (0.197657, -0.147409, -3.066582),
    ];
    with_scene(
        "nrs/tabletop-10",
        1755632562409634,
        &scene,
        None,
        |p, cfg, placed, rem| {
            assert_eq!(rem, [0], "the scene is the run's");
            assert!(p.heading_error(0, &cfg.state) < TURN_MIN_ERROR);
            let (seg, next) = p.turning_push(cfg, rem, placed).expect("a settling push");
            assert!(
                matches!(seg.steps.last().map(|s| &s.step), Some(PlanStep::Push(_))),
                "a robot push"
            );
            assert_settled(p, &next, &[0], placed);
        },
    );
}

#[test]
fn a_settling_push_does_not_knock_a_loose_neighbour_where_the_fence_cannot_get_behind_it() {
    // regression (`corral run --task nrs/tabletop-10 --planner nrs --seed
    // 1755632562409634`): objects 0, 6 and 8 seen just off their slots, the fence
    // settled 6 with a push that also shoved its loose neighbour 8 against placed object
    // 1, 1.4 cm short of its slot; no fence gets between the two to push it back, and
    // the run ended "stuck" at 9 of 10. (The arrangement before that push, with 6 and 8
    // shifted 3 mm, as the observation had them off their slots.)
    let scene = [
        (0.209374, 0.074741, 0.009829),
        (0.199062, 0.000995, -3.085692),
        (0.298717, -0.143626, -3.096687),
        (0.199487, -0.075836, 0.008056),
        (0.303192, 0.153663, -3.045415),
        (0.304344, -0.074260, -0.053955),
        (0.304339, 0.063800, -3.123874),
        (0.198017, 0.150030, -0.078449),
        (0.291668, 0.000581, -3.101765),
        (0.193832, -0.154096, 3.059065),
    ];
    let ee = Pose2::new(0.146285, 0.006073, 0.058157);
    with_scene(
        "nrs/tabletop-10",
        1755632562409634,
        &scene,
        Some(ee),
        |p, cfg, placed, rem| {
            assert_eq!(rem, [0, 6, 8], "the scene is the run's");
            let (_, next) = p.turning_push(cfg, rem, placed).expect("a settling push");
            for &j in rem {
                let goal = p.goals[j].pose.position();
                let farther = next.state.position(j).dist(goal) - cfg.state.position(j).dist(goal);
                assert!(
                    farther <= KNOCK_SLIP || p.at_goal(j, &next.state) || p.dockable(&next, j),
                    "loose object {j} knocked {:.1} mm farther from its slot, where the fence cannot get behind it: {:?}",
                    farther * 1000.0,
                    next.state.poses[j]
                );
            }
        },
    );
}

#[test]
fn a_bin_row_shifted_along_its_wall_is_settled_by_a_slid_fence() {
    // regression (`corral run --task nrs/inside-box-6 --planner nrs --seed
    // 4524540930312494`, the 6b000ec sweep's trial 19): objects 0 and 3 came to rest in
    // the far row, square to their slots but 4.6 and 4.9 cm along the wall from them,
    // touching. The fence centred on 3's far face overlaps the wall, a fence slid
    // farther than the policy's grid reaches cannot dock for a policy push, and nothing
    // fits between 0 and 3: the run ended "stuck" at 4 of 6
    let scene = [
        (-0.046079, 0.131054, 0.030625),
        (0.046199, -0.132477, 0.000184),
        (-0.048945, -0.133391, 3.137926),
        (0.049041, 0.131049, 0.030877),
        (-0.147791, -0.121970, -0.023324),
        (0.150046, -0.127905, 0.096427),
    ];
    with_scene(
        "nrs/inside-box-6",
        4524540930312494,
        &scene,
        None,
        |p, cfg, placed, rem| {
            assert_eq!(rem, [0, 3], "the scene is the run's");
            let off = cfg.state.position(3).dist(p.goals[3].pose.position());
            assert!(off > WORK_NEAR, "3 is {off} m off its goal");
            let (seg, next) = p.turning_push(cfg, rem, placed).expect("a settling push");
            assert!(
                matches!(seg.steps.last().map(|s| &s.step), Some(PlanStep::Push(_))),
                "a robot push"
            );
            // 3 pushed along the wall to its slot shoves 0 ahead of it into its own
            assert_settled(p, &next, &[0, 3], placed);
        },
    );
}

#[test]
fn an_object_pressed_against_a_neighbour_short_of_its_slot_is_settled_through_the_neighbour() {
    // regression (`corral run --task nrs/tabletop-8 --planner nrs --seed
    // 4645762000204033`, the 54723a2 sweep's trial 4): object 7 came to rest 1.3 cm
    // right of its slot in the grid's left column, pressed against placed object 6 in the
    // right column. Only a push from its right moves it toward its slot, and the 12 cm
    // fence cannot get between the two: every later cycle found no plan and the run ended
    // "stuck" at 7 of 8. Pushing 6 from its open right side moves 7 as far.
    let scene = [
        (0.192768, 0.000812, 0.012887),
        (0.299988, -0.154354, 3.128851),
        (0.299632, -0.074862, -0.052337),
        (0.199485, -0.076291, -0.07868),
        (0.300585, 0.151529, -0.027172),
        (0.297331, 0.001536, 0.109775),
        (0.302029, 0.077289, -3.113235),
        (0.206269, 0.067115, -3.105649),
    ];
    with_scene(
        "nrs/tabletop-8",
        4645762000204033,
        &scene,
        None,
        |p, cfg, placed, rem| {
            assert_eq!(rem, [7], "the scene is the run's");
            let off = cfg.state.position(7).dist(p.goals[7].pose.position());
            assert!(off > 0.01, "7 is {off} m off its goal");
            assert!(
                !p.dockable(cfg, 7),
                "the fence cannot get behind 7 to push it to its slot"
            );
            let (seg, next) = p.turning_push(cfg, rem, placed).expect("a settling push");
            let Some(PlanStep::Push(push)) = seg.steps.last().map(|s| &s.step) else {
                panic!("a robot push");
            };
            // the fence starts beyond 6, on the far side from 7
            let (at6, at7) = (cfg.state.position(6), cfg.state.position(7));
            assert!(
                (push.start.position() - at6).dot(at6 - at7) > 0.0,
                "the fence starts behind 6: {:?}",
                push.start
            );
            assert_settled(p, &next, &[7], placed);
        },
    );
}

/// Asserts that `objects` and every placed object are at their goals after a settling push.
fn assert_settled(p: &Pusher<'_>, next: &Config, objects: &[usize], placed: &[usize]) {
    for &k in objects {
        assert!(
            p.at_goal(k, &next.state),
            "object {k} left off its goal: {:?}",
            next.state.poses[k]
        );
    }
    for &j in placed {
        assert!(p.at_goal(j, &next.state), "placed object {j} knocked off");
    }
}

/// `f` on the pusher of a [`test_search`] of `task` by NRS with its defaults and the
/// bundled policy, without a time limit.
fn with_pusher<R>(task: &Task, f: impl FnOnce(&mut Pusher<'_>) -> R) -> R {
    let planner = NrsPlanner::new(
        NrsVariant::Nrs,
        NrsParams::default(),
        Arc::new(corral_mdp::bundled().unwrap()),
    );
    let goals = pose_goals(task).unwrap();
    let budget = Budget::unlimited();
    let mut search = test_search(task, &planner, &budget, goals);
    f(&mut search.pusher)
}

/// `f` on the pusher of [`with_pusher`] for catalog task `name` (seed `seed`) with its
/// objects at the (x, y, θ) poses `scene` and the end-effector at `ee` (default: the
/// home pose), given that configuration, the objects at their goals and the others.
fn with_scene<R>(
    name: &str,
    seed: u64,
    scene: &[(f64, f64, f64)],
    ee: Option<Pose2>,
    f: impl FnOnce(&mut Pusher<'_>, &Config, &[usize], &[usize]) -> R,
) -> R {
    let task = Task::load(name, Some(seed)).unwrap();
    let mut state = task.initial.clone();
    state.poses = poses(scene);
    with_pusher(&task, |p| {
        let cfg = Config {
            ee: ee.unwrap_or_else(|| home_pose(&task)),
            state,
        };
        let (placed, rem): (Vec<usize>, Vec<usize>) =
            (0..task.len()).partition(|&j| p.at_goal(j, &cfg.state));
        f(p, &cfg, &placed, &rem)
    })
}

/// Poses from (x, y, θ) triples.
fn poses(list: &[(f64, f64, f64)]) -> Vec<Pose2> {
    list.iter()
        .map(|&(x, y, th)| Pose2::new(x, y, th))
        .collect()
}

/// A mono-NRS search of `task` from its start, for the tests of its candidate order.
fn test_search<'a>(
    task: &'a Task,
    planner: &'a NrsPlanner,
    budget: &'a Budget,
    goals: Vec<PoseGoal>,
) -> Search<'a> {
    Search {
        packed: packed_goals(task, &goals),
        neighbours: goal_neighbours(task, &goals),
        sides: goal_sides(task, &goals),
        pusher: Pusher {
            task,
            params: &planner.params,
            policy: &planner.policy,
            world: &planner.world,
            goals,
            variant: NrsVariant::MonoNrs,
            budget,
            rng: stream_with(0, Stream::Planner, 0),
            counters: Counters::default(),
            seed: 0,
            restart: 0,
            max_restarts: NrsParams::default().max_restarts,
            disturbed: vec![0; task.len()],
            released: Vec::new(),
            memo: RolloutMemo::default(),
        },
        prefix: Segment::default(),
        best: None,
        home: home_pose(task),
        singles_only: false,
        release: Vec::new(),
        failures: 0,
        at_start: 0,
        pair_failures: Default::default(),
        settle: None,
    }
}

fn mono_nrs() -> NrsPlanner {
    NrsPlanner::new(
        NrsVariant::MonoNrs,
        NrsParams::default(),
        Arc::new(corral_mdp::bundled().unwrap()),
    )
}

/// Regression (`corral run --task nrs/inside-box-7 --planner nrs --seed
/// 1179680774479056` ended "stuck" at 6/7 after 33 cycles): Γ left the last object
/// standing on end beside its slot, 88° from its goal heading, between two placed
/// neighbours (the arrangement read from the run's trace). No object path turns it into
/// the slot, so every search failed; a turning push pivots it toward its goal heading
/// with the placed objects left at their goals.
#[test]
fn an_object_standing_on_end_beside_its_slot_is_pivoted_toward_its_goal_heading() {
    let task = Task::load("nrs/inside-box-7", Some(1179680774479056)).unwrap();
    let mut stuck = task.initial.clone();
    stuck.poses = vec![
        Pose2::new(0.029065, -0.108497, -1.610970),
        Pose2::new(-0.147752, -0.132386, 3.139361),
        Pose2::new(-0.094473, 0.126247, -0.126356),
        Pose2::new(0.149287, -0.125327, 3.069352),
        Pose2::new(-0.052765, -0.132395, -0.002212),
        Pose2::new(0.101526, 0.124618, 0.003053),
        Pose2::new(0.006457, 0.132478, -3.141132),
    ];
    with_pusher(&task, |p| {
        let cfg = Config {
            ee: home_pose(&task),
            state: stuck,
        };
        let placed: Vec<usize> = (1..7).collect();
        assert!(placed.iter().all(|&j| p.at_goal(j, &cfg.state)));
        // the premise: no push gets it into its slot from there
        let goal = p.goals[0].pose;
        assert!(p.push(&cfg, &[0], &goal, &placed).is_none());
        let before = p.heading_error(0, &cfg.state);
        let (seg, next) = p.turning_push(&cfg, &[0], &placed).expect("a turning push");
        let after = p.heading_error(0, &next.state);
        assert!(
            after <= before - TURN_MIN_GAIN,
            "{:.1}° -> {:.1}°",
            before.to_degrees(),
            after.to_degrees()
        );
        assert!(placed.iter().all(|&j| p.at_goal(j, &next.state)));
        assert!(matches!(
            seg.steps.last().map(|s| &s.step),
            Some(PlanStep::Push(RobotPush {
                object: Some(_),
                ..
            }))
        ));
        assert!(seg.cost > 0.0);
    });
}

/// krrt's tree on test/nrs-2 (seed 0) for object 0, docked for a push toward the
/// origin, its random draws from `seed`: the tree's outcome for a target `dist` that
/// way, turned by `turn`, and the object's distance to the target before and after.
fn krrt_tree(params: NrsParams, seed: u64, dist: f64, turn: f64) -> (Option<KrrtPath>, f64, f64) {
    let task = Task::load("test/nrs-2", Some(0)).unwrap();
    let goals = pose_goals(&task).unwrap();
    let budget = Budget::unlimited();
    let start = task.initial.poses[0];
    let dir = (Vec2::new(0.0, 0.0) - start.position()).normalized();
    let target = Pose2::from_parts(start.position() + dir * dist, start.theta + turn);
    let dock = corral_mdp::bundled()
        .unwrap()
        .dock_pose(&start, dock_heading(&start, dir, 1));
    let cfg = Config {
        ee: dock,
        state: task.initial.clone(),
    };
    let planner = NrsPlanner::new(
        NrsVariant::Krrt,
        params,
        Arc::new(corral_mdp::bundled().unwrap()),
    );
    let mut search = test_search(&task, &planner, &budget, goals);
    search.pusher.variant = NrsVariant::Krrt;
    search.pusher.rng = stream_with(seed, Stream::Planner, 0);
    let mut w = search.pusher.docked_world(&cfg, &dock).unwrap();
    let out = search.pusher.krrt(&mut w, &[0], &target);
    let after = w.true_state().poses[0].position().dist(target.position());
    (out, start.position().dist(target.position()), after)
}

/// krrt's tree, too small to reach a target half a metre away, ends the push at its node
/// nearest the target (which PUSH docks again from) when that gained
/// `krrt_min_progress`, and fails the push when the progress asked for is more than the
/// table.
#[test]
fn a_krrt_tree_that_misses_its_target_ends_at_its_nearest_node_when_that_gained_enough() {
    for progress in [0.05, 100.0] {
        let params = NrsParams {
            krrt_nodes: 40,
            krrt_min_progress: progress,
            ..NrsParams::default()
        };
        let (out, before, after) = krrt_tree(params, 0, 0.5, 0.0);
        if progress > 1.0 {
            assert!(out.is_none(), "progress {progress}");
            continue;
        }
        let out = out.expect("a partial push");
        assert!(!out.reached && !out.path.is_empty());
        assert!(after < before - 0.04, "{before} -> {after}");
    }
}

/// A krrt search past its settling time stops at its best partial plan only when that
/// places more objects than were at their goals at the start.
#[test]
fn a_search_settles_past_its_time_only_with_a_plan_that_places_something() {
    let task = Task::load("test/nrs-2", Some(0)).unwrap();
    let planner = mono_nrs();
    let goals = pose_goals(&task).unwrap();
    let budget = Budget::unlimited();
    let mut search = test_search(&task, &planner, &budget, goals);
    search.at_start = 1;
    let partial = |placed| Some((placed, 1.0, Segment::default()));
    for (settle, best, settled) in [
        (None, partial(2), false),
        (Some(0.0), None, false),
        (Some(0.0), partial(1), false),
        (Some(0.0), partial(2), true),
        (Some(3600.0), partial(2), false),
    ] {
        search.settle = settle.map(Budget::seconds);
        search.best = best;
        assert_eq!(search.settled(), settled, "{settle:?}");
    }
}

/// krrt's steering control turns the fence toward a far target (pure pursuit) and the
/// tree runs greedily for the target while it gains: a 30 cm push that also turns its
/// object by 45° is reached from most seeds, where the rule before (turn by the missing
/// heading only, no greedy expansion) reached it from none of them.
#[test]
fn krrt_steers_by_pure_pursuit_and_runs_greedily_for_its_target() {
    let reached = |params: &NrsParams| {
        (0..8)
            .filter(|&seed| {
                let (out, _, _) = krrt_tree(params.clone(), seed, 0.3, 45f64.to_radians());
                out.is_some_and(|o| o.reached)
            })
            .count()
    };
    let now = reached(&NrsParams::default());
    let before = reached(&NrsParams {
        krrt_pursuit: 0.0,
        krrt_greedy: false,
        ..NrsParams::default()
    });
    assert!(
        now >= 4 && before <= 1,
        "reached {now} of 8 (before: {before})"
    );
}

#[test]
fn a_packed_layout_is_filled_from_the_slot_farthest_from_home() {
    let task = Task::load("nrs/tabletop-6", Some(1)).unwrap();
    let planner = mono_nrs();
    let goals = pose_goals(&task).unwrap();
    let home = home_pose(&task);
    let budget = Budget::unlimited();
    let search = test_search(&task, &planner, &budget, goals.clone());
    assert!(search.packed);
    let cfg = Config {
        ee: home,
        state: task.initial.clone(),
    };
    let all: Vec<usize> = (0..task.len()).collect();
    let order: Vec<f64> = search
        .candidates(&cfg, &all)
        .iter()
        .map(|c| goals[c[0]].pose.position().dist(home.position()))
        .collect();
    let farthest = order.iter().cloned().fold(0.0, f64::max);
    assert_eq!(order[0], farthest, "{order:?}");
}

#[test]
fn a_pair_that_failed_max_pair_failures_times_gives_its_place_to_a_singleton() {
    // regression: `CORRAL_NRS_TRACE=1 corral run --task nrs/tabletop-10 --planner nrs
    // --seed 7192712553939205`: the first call's nested search tried the pair [6, 8] 275
    // times in its 60 s and found no plan (the singles search then did in 26 s), each try
    // also taking one of a level's `max_branching` places from a singleton
    let task = Task::load("nrs/open-space-8", Some(4)).unwrap();
    let planner = mono_nrs();
    let goals = pose_goals(&task).unwrap();
    let budget = Budget::unlimited();
    let mut search = test_search(&task, &planner, &budget, goals);
    search.pusher.variant = NrsVariant::Nrs;
    let cfg = Config {
        ee: search.home,
        state: task.initial.clone(),
    };
    let all: Vec<usize> = (0..task.len()).collect();
    let split = |c: Vec<Vec<usize>>| -> (Vec<Vec<usize>>, usize) {
        let singles = c.iter().filter(|l| l.len() == 1).count();
        (c.into_iter().filter(|l| l.len() == 2).collect(), singles)
    };
    let (pairs, singles) = split(search.candidates(&cfg, &all));
    assert!(!pairs.is_empty(), "the scene has no pair to try");
    let max = planner.params.max_pair_failures;
    let key = (pairs[0][0], pairs[0][1]);
    search.pair_failures.insert(key, max - 1);
    let (kept, _) = split(search.candidates(&cfg, &all));
    assert_eq!(kept, pairs, "a pair short of its failures is still tried");
    search.pair_failures.insert(key, max);
    let (left, singles_now) = split(search.candidates(&cfg, &all));
    assert!(!left.contains(&pairs[0]), "{left:?}");
    assert_eq!(
        left.len() + singles_now,
        pairs.len() + singles,
        "the level's places stay filled"
    );
    // the search counts each pair's failures, and tries none past the limit
    search.pair_failures.clear();
    assert!(search.search_restarting(&cfg, &all).is_some());
    assert!(
        !search.pair_failures.is_empty(),
        "no pair failed in this search"
    );
    assert!(
        search.pair_failures.values().all(|&n| n <= max),
        "{:?}",
        search.pair_failures
    );
}

/// The objects of `task` whose goals are the slots at `xs` along the row at `y`.
fn slots_at(goals: &[PoseGoal], y: f64, xs: &[f64]) -> Vec<usize> {
    xs.iter()
        .map(|&x| {
            let at = Vec2::new(x, y);
            (0..goals.len())
                .find(|&k| goals[k].pose.position().dist(at) < 1e-9)
                .expect("a goal slot there")
        })
        .collect()
}

#[test]
fn a_bins_goal_slots_neighbour_the_slots_beside_them_in_their_row() {
    let task = Task::load("nrs/inside-box-7", Some(1)).unwrap();
    let goals = pose_goals(&task).unwrap();
    let bottom = slots_at(&goals, -0.1275, &[-0.15, -0.05, 0.05, 0.15]);
    let top = slots_at(&goals, 0.1275, &[-0.10, 0.0, 0.10]);
    let n = goal_neighbours(&task, &goals);
    let sorted = |mut v: Vec<usize>| {
        v.sort_unstable();
        v
    };
    assert_eq!(n[bottom[0]], vec![bottom[1]]);
    assert_eq!(n[bottom[1]], sorted(vec![bottom[0], bottom[2]]));
    assert_eq!(n[bottom[3]], vec![bottom[2]]);
    assert_eq!(
        n[top[1]],
        sorted(vec![top[0], top[2]]),
        "19 cm between the rows"
    );
}

#[test]
fn a_slot_between_two_filled_neighbours_is_shut_in_and_a_row_filled_at_both_ends_walls_in_its_middle(
) {
    let task = Task::load("nrs/inside-box-4", Some(1)).unwrap();
    let goals = pose_goals(&task).unwrap();
    let s = slots_at(&goals, -0.1275, &[-0.15, -0.05, 0.05, 0.15]);
    let n = goal_neighbours(&task, &goals);
    let of = |filled: Vec<usize>| move |j: usize| filled.contains(&j);
    assert!(shut_in(&goals, &n, s[1], &of(vec![s[0], s[2]])));
    assert!(!shut_in(&goals, &n, s[1], &of(vec![s[0]])));
    assert!(!shut_in(&goals, &n, s[0], &of(vec![s[1], s[2], s[3]])));
    assert!(walled_in(&goals, &n, s[1], &of(vec![s[0], s[3]])));
    assert!(walled_in(&goals, &n, s[2], &of(vec![s[0], s[3]])));
    assert!(!walled_in(&goals, &n, s[1], &of(vec![s[0]])));
    assert!(!walled_in(&goals, &n, s[2], &of(vec![s[1]])));
    assert!(!walled_in(&goals, &n, s[0], &of(vec![s[1], s[3]])));
}

#[test]
fn a_tabletop_slot_is_not_enclosed_by_its_neighbours_and_the_edge_of_the_reach() {
    // `corral run --task nrs/tabletop-10 --seed 7192712553939205`: the search placed the
    // grid's far middle slot's two column neighbours and then the slot in front of it;
    // the reach ends 7 cm beyond the far column, so no push could bring an object into
    // that slot any more, and the search tried other orders below it until the budget
    // ran out
    let task = Task::load("nrs/tabletop-10", Some(7192712553939205)).unwrap();
    let planner = mono_nrs();
    let goals = pose_goals(&task).unwrap();
    let budget = Budget::unlimited();
    let search = test_search(&task, &planner, &budget, goals.clone());
    let far = slots_at(&goals, 0.0, &[0.3025])[0];
    let [up, down] = [
        slots_at(&goals, 0.075, &[0.3025])[0],
        slots_at(&goals, -0.075, &[0.3025])[0],
    ];
    let front = slots_at(&goals, 0.0, &[0.1975])[0];
    // open toward the front and along its column, not from beyond the reach
    let sides = &search.sides[far];
    assert_eq!(sides.len(), 3, "{sides:?}");
    assert!(sides.iter().all(|d| d.dir.x < 0.5), "{sides:?}");
    let far_enclosed = |filled: &[usize]| {
        enclosed(&goals, &search.neighbours, &search.sides, far, &|j| {
            filled.contains(&j)
        })
    };
    assert!(!far_enclosed(&[up, down]));
    assert!(far_enclosed(&[up, down, front]));
    // the front slot is not a candidate while the far one is empty between its two
    // placed neighbours; the others are
    let rem: Vec<usize> = (0..task.len()).filter(|&k| k != up && k != down).collect();
    assert!(search.encloses_a_slot(&rem, &[front]));
    let mut state = task.initial.clone();
    state.poses[up] = goals[up].pose;
    state.poses[down] = goals[down].pose;
    let cfg = Config {
        ee: search.home,
        state,
    };
    let tried: Vec<usize> = search.candidates(&cfg, &rem).iter().map(|c| c[0]).collect();
    assert!(!tried.contains(&front), "{tried:?}");
    assert!(tried.contains(&far), "{tried:?}");
    // a bin's slot against its wall is not open from the wall
    let bin = Task::load("nrs/inside-box-4", Some(1)).unwrap();
    let bin_goals = pose_goals(&bin).unwrap();
    let corner = slots_at(&bin_goals, -0.1275, &[-0.15])[0];
    let bin_sides = goal_sides(&bin, &bin_goals);
    assert_eq!(bin_sides[corner].len(), 2, "{:?}", bin_sides[corner]);
    // the fence is wider than a bin's slot, but it pushes the last centimetres in from
    // the bin's inside beyond the row, and along the row only the neighbour that way
    // stands in its way (which closes that side already): the fence's way closes no
    // side of a bin's slot that was open
    let mut along = 0;
    for (k, sides) in bin_sides.iter().enumerate() {
        for side in sides {
            for &j in &side.fence_blockers {
                let to = (bin_goals[j].pose.position() - bin_goals[k].pose.position()).normalized();
                assert!(to.dot(side.dir) > SAME_WAY_COS, "slot {k} side {side:?}");
                along += 1;
            }
        }
    }
    assert!(along > 0);
}

#[test]
fn a_tabletop_far_slot_is_enclosed_once_a_near_slot_diagonal_to_it_is_filled() {
    // `corral run --task nrs/tabletop-10 --seed 416803478966969` with the placed-object
    // watch: the far column's slot below the middle stayed empty with the near column's
    // middle slot filled; the 12 cm fence behind an object going in from the front
    // overlaps that near slot's object (slots are 7.5 cm apart), no object path into it
    // was found, and every cycle of the run planned nothing ("stuck" at 7 of 10)
    let task = Task::load("nrs/tabletop-10", Some(416803478966969)).unwrap();
    let planner = mono_nrs();
    let goals = pose_goals(&task).unwrap();
    let budget = Budget::unlimited();
    let search = test_search(&task, &planner, &budget, goals.clone());
    let far = slots_at(&goals, -0.075, &[0.3025])[0];
    let [up, down] = [
        slots_at(&goals, 0.0, &[0.3025])[0],
        slots_at(&goals, -0.15, &[0.3025])[0],
    ];
    let [front, near_up, near_down] = [
        slots_at(&goals, -0.075, &[0.1975])[0],
        slots_at(&goals, 0.0, &[0.1975])[0],
        slots_at(&goals, -0.15, &[0.1975])[0],
    ];
    // from the front, the fence passes over the near slot in front of it and both near
    // slots diagonal to it
    let front_side = search.sides[far]
        .iter()
        .find(|s| s.dir.x < -0.5)
        .expect("open from the front");
    let mut blockers = front_side.fence_blockers.clone();
    blockers.sort_unstable();
    let mut near = vec![front, near_up, near_down];
    near.sort_unstable();
    assert_eq!(blockers, near);
    let far_enclosed = |filled: &[usize]| {
        enclosed(&goals, &search.neighbours, &search.sides, far, &|j| {
            filled.contains(&j)
        })
    };
    assert!(!far_enclosed(&[up, down]));
    assert!(far_enclosed(&[up, down, near_up]));
    // the slot in front of it is entered from the front, past nothing
    let front_open = search.sides[front]
        .iter()
        .find(|s| s.dir.x < -0.5)
        .expect("open from the front");
    assert!(front_open.fence_blockers.is_empty(), "{front_open:?}");
    // so with the far slot's column neighbours placed, the near slot diagonal to it is
    // not a candidate, and the far slot's object is
    let rem: Vec<usize> = (0..task.len()).filter(|&k| k != up && k != down).collect();
    assert!(search.encloses_a_slot(&rem, &[near_up]));
    assert!(!search.encloses_a_slot(&rem, &[far]));
}

#[test]
fn an_object_carried_past_the_tabletops_reach_cannot_be_pushed_back_toward_its_goal() {
    // `corral run --task nrs/tabletop-8 --seed 3306932916761368`: a push of object 2
    // carried object 3 ahead of it to x = 0.38 m, beyond the far column, and later pushes
    // to x = 0.43 m; the fence's centre may not pass x = 0.42 m, so nothing could push
    // it back, and the run ended stuck at 7 of 8. Such a push is now rejected in the
    // model (at 0.38 m pushes at a slant could still work it back)
    let task = Task::load("nrs/tabletop-8", Some(3306932916761368)).unwrap();
    // without `strand_margin` first (the check as it was found)
    let mut planner = mono_nrs();
    planner.params.strand_margin = 0.0;
    let goals = pose_goals(&task).unwrap();
    let budget = Budget::unlimited();
    let search = test_search(&task, &planner, &budget, goals.clone());
    let mut state = task.initial.clone();
    let beyond = Pose2::new(0.43, 0.127, 0.0);
    state.poses[3] = beyond;
    assert!(
        goals[3].pose.position().x < beyond.x,
        "its goal lies back toward the robot"
    );
    assert!(search.pusher.room(3, &state) < 0.0);
    // where it was first carried to, pushes at a slant still work it back
    state.poses[3] = Pose2::new(0.378, 0.066, 0.0);
    assert!(search.pusher.room(3, &state) >= 0.0);
    state.poses[3] = Pose2::new(0.1, 0.066, 0.0);
    assert!(search.pusher.room(3, &state) >= 0.0);
    // a push that carries it there strands it; with the default margin (3 cm), one
    // that leaves it at 0.378 m strands it too, unless it had less room before
    let mut after = state.clone();
    after.poses[3] = beyond;
    assert!(search.pusher.strands(3, &state, &after));
    after.poses[3] = Pose2::new(0.378, 0.066, 0.0);
    assert!(!search.pusher.strands(3, &state, &after));
    let room = search.pusher.room(3, &after);
    assert!(room > 0.0 && room < 0.03, "{room}");
    let default = mono_nrs();
    assert_eq!(default.params.strand_margin, 0.03);
    let search = test_search(&task, &default, &budget, goals.clone());
    assert!(search.pusher.strands(3, &state, &after));
    let mut nearer_edge = after.clone();
    nearer_edge.poses[3].x = 0.39;
    assert!(!search.pusher.strands(3, &nearer_edge, &after));
}

#[test]
fn a_bins_row_is_not_filled_so_that_a_slot_gets_shut_in() {
    let task = Task::load("nrs/inside-box-4", Some(1)).unwrap();
    let planner = mono_nrs();
    let goals = pose_goals(&task).unwrap();
    let budget = Budget::unlimited();
    let search = test_search(&task, &planner, &budget, goals.clone());
    let mut s = slots_at(&goals, -0.1275, &[-0.15, -0.05, 0.05, 0.15]);
    // the farthest slot from home is tried first: make it the one that would shut a
    // slot in (the row's far end, with the second slot from the near end filled)
    if search.home.position().x > 0.0 {
        s.reverse();
    }
    let mut state = task.initial.clone();
    state.poses[s[1]] = goals[s[1]].pose;
    let rem = vec![s[0], s[2], s[3]];
    assert!(search.keeps_slots_open(&rem, &[s[0]]));
    assert!(search.keeps_slots_open(&rem, &[s[2]]));
    assert!(
        !search.keeps_slots_open(&rem, &[s[3]]),
        "walls in the slot between"
    );
    assert!(
        !search.keeps_slots_open(&rem, &[s[2], s[3]]),
        "shuts the rear one in"
    );
    let cfg = Config {
        ee: search.home,
        state,
    };
    let order: Vec<usize> = search.candidates(&cfg, &rem).iter().map(|c| c[0]).collect();
    assert_eq!(order.last(), Some(&s[3]), "{order:?} of {s:?}");
}

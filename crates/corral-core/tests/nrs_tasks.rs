//! The task families of paper 000 (Sec. V-B): `nrs/open-space-N`, `nrs/tabletop-N`,
//! `nrs/inside-box-N`, the fields they use (`transit`, `reachable`, `[goal.slots]`,
//! `[goal.random_poses]`) and `test/nrs-2`.

use corral_core::catalog::{self, FAMILIES};
use corral_core::geometry::Convex;
use corral_core::goal::{GoalTerm, PoseTarget};
use corral_core::scene::{Primitive, Pusher, TransitMode};
use corral_core::task::{Task, TaskSpec};
use corral_core::{Pose2, State, TaskError, Vec2};

const SEEDS: [u64; 4] = [0, 1, 7, 1234];

fn load(name: &str, seed: u64) -> Task {
    Task::load(name, Some(seed)).unwrap_or_else(|e| panic!("{name} seed {seed}: {e}"))
}

fn targets(t: &Task) -> Vec<PoseTarget> {
    let mut v = Vec::new();
    for term in &t.goal.terms {
        match term {
            GoalTerm::Poses { targets } => v.extend(targets.iter().cloned()),
            other => panic!("{}: unexpected goal term {other:?}", t.name),
        }
    }
    v
}

/// The goal arrangement: every object at its target.
fn goal_state(t: &Task) -> State {
    let mut poses = t.initial.poses.clone();
    for tg in targets(t) {
        poses[tg.object] = tg.pose;
    }
    State::new(poses)
}

fn footprint_inside(t: &Task, i: usize, p: &Pose2, lo: Vec2, hi: Vec2, margin: f64) -> bool {
    let mut pts = Vec::new();
    t.objects[i].shape.hull_points(p, &mut pts);
    pts.iter().all(|q| {
        q.x >= lo.x + margin - 1e-9
            && q.x <= hi.x - margin + 1e-9
            && q.y >= lo.y + margin - 1e-9
            && q.y <= hi.y - margin + 1e-9
    })
}

fn min_distance(t: &Task, s: &State, i: usize, j: usize) -> f64 {
    let a = t.objects[i].shape.world_parts(&s.poses[i]);
    let b = t.objects[j].shape.world_parts(&s.poses[j]);
    a.iter()
        .flat_map(|x| b.iter().map(move |y| x.distance(y)))
        .fold(f64::INFINITY, f64::min)
}

fn obstacle_distance(t: &Task, s: &State, i: usize) -> f64 {
    let a = t.objects[i].shape.world_parts(&s.poses[i]);
    t.obstacles
        .iter()
        .flat_map(|o| a.iter().map(move |x| x.distance(&o.convex())))
        .fold(f64::INFINITY, f64::min)
}

/// Objects (in `s`) pairwise at least `gap` apart and `gap` from obstacles.
#[track_caller]
fn assert_spaced(t: &Task, s: &State, gap: f64, what: &str) {
    for i in 0..t.len() {
        for j in i + 1..t.len() {
            let d = min_distance(t, s, i, j);
            assert!(
                d >= gap - 1e-6,
                "{} {what}: objects {i} and {j} only {d:.4} m apart",
                t.name
            );
        }
        if !t.obstacles.is_empty() {
            let d = obstacle_distance(t, s, i);
            assert!(
                d >= gap - 1e-6,
                "{} {what}: object {i} only {d:.4} m from a wall",
                t.name
            );
        }
    }
}

/// What every NRS task shares (Sec. V-B, the brief's values).
#[track_caller]
fn check_common(t: &Task, n: u32) {
    assert_eq!(t.len(), n as usize, "{}", t.name);
    assert_eq!(t.transit, TransitMode::Planar, "{}", t.name);
    assert_eq!(t.budget_s, Some(600.0), "{}", t.name);
    assert_eq!(
        t.pusher,
        Pusher::Fence {
            width: 0.12,
            thickness: 0.01
        }
    );
    for o in &t.objects {
        assert_eq!(o.shape.parts.len(), 1);
        assert_eq!(
            o.shape.parts[0].primitive,
            Primitive::Box {
                size: [0.095, 0.065]
            }
        );
        assert_eq!(o.shape.symmetry, 2);
        assert_eq!((o.mass, o.friction), (0.2, 0.5));
    }
    let tg = targets(t);
    assert_eq!(tg.len(), t.len(), "{}: one goal pose per object", t.name);
    let mut seen = vec![false; t.len()];
    for x in &tg {
        assert!(!seen[x.object], "{}: object {} twice", t.name, x.object);
        seen[x.object] = true;
        assert_eq!(x.position_tolerance, 0.01);
        assert!((x.rotation_tolerance - 10f64.to_radians()).abs() < 1e-15);
        assert_eq!(x.symmetry, 2);
    }
    // the start is valid; the goal arrangement is valid, satisfies the goal and is spaced
    assert!(t.valid(&t.initial));
    let g = goal_state(t);
    assert!(t.valid(&g), "{}: a goal position is off the table", t.name);
    assert!(t.goal.satisfied(t, &g), "{}", t.name);
    assert_spaced(t, &g, 0.004, "goals");
    let (lo, hi) = t.workspace.inner();
    for (i, p) in g.poses.iter().enumerate() {
        assert!(
            footprint_inside(t, i, p, lo, hi, 0.0),
            "{}: goal footprint {i} leaves the inner table",
            t.name
        );
    }
    // the pusher can stand behind every object at its start and at its goal, along either
    // side (its centre 2 cm beyond the object's faces)
    for s in [&t.initial, &g] {
        for p in &s.poses {
            for k in 0..4 {
                let d = if k % 2 == 0 { 0.0475 } else { 0.0325 } + 0.02;
                let q =
                    p.transform_point(Vec2::from_angle(k as f64 * std::f64::consts::FRAC_PI_2) * d);
                assert!(
                    t.pusher_may_be_at(q),
                    "{}: the pusher cannot reach {q:?} behind an object",
                    t.name
                );
            }
        }
    }
}

#[test]
fn every_size_of_every_family_loads_and_listed_names_are_in_range() {
    for f in FAMILIES {
        for n in f.min..=f.max {
            let name = f.name_for(n);
            let t = load(&name, 0);
            assert_eq!(t.name, name);
            assert!(
                t.description.contains("paper 000") && t.description.contains(&n.to_string()),
                "{name}: {}",
                t.description
            );
            check_common(&t, n);
        }
        for n in f.listed {
            assert!((f.min..=f.max).contains(n));
            assert!(catalog::names().contains(&f.name_for(*n)));
        }
    }
    // every listed name loads (what `corral tasks list` does)
    for name in catalog::names() {
        Task::load(&name, None).unwrap_or_else(|e| panic!("{name}: {e}"));
    }
}

#[test]
fn families_load_for_several_seeds_at_a_few_sizes() {
    let sizes = [
        ("nrs/open-space", &[1u32, 2, 10, 30][..]),
        ("nrs/tabletop", &[1, 5, 10]),
        ("nrs/inside-box", &[1, 4, 7]),
    ];
    for (family, ns) in sizes {
        for &n in ns {
            let name = format!("{family}-{n}");
            for seed in SEEDS {
                let t = load(&name, seed);
                check_common(&t, n);
                let gap = match family {
                    "nrs/open-space" => 0.05,
                    "nrs/tabletop" => 0.03,
                    _ => 0.025,
                };
                assert_spaced(&t, &t.initial, gap - 1e-4, "start");
            }
        }
    }
}

#[test]
fn open_space_is_a_2_m_square_without_obstacles_with_random_goals() {
    let t = load("nrs/open-space-12", 3);
    let (lo, hi) = t.workspace.inner();
    assert!((hi.x - lo.x - 2.0).abs() < 1e-12 && (hi.y - lo.y - 2.0).abs() < 1e-12);
    assert!(
        t.workspace.band >= 0.1,
        "a band for the pusher behind edge objects"
    );
    assert!(t.obstacles.is_empty() && t.reachable.is_none());
    // goals are drawn from their own stream: not the start poses, and seeded
    let g = goal_state(&t);
    assert!(g.poses.iter().zip(&t.initial.poses).all(|(a, b)| a != b));
    let again = load("nrs/open-space-12", 3);
    assert_eq!(targets(&t), targets(&again));
    assert_eq!(t.initial, again.initial);
    let other = load("nrs/open-space-12", 4);
    assert_ne!(targets(&t)[0].pose, targets(&other)[0].pose);
    assert_ne!(t.initial, other.initial);
    // orientations are random, not all 0
    assert!(targets(&t).iter().any(|x| x.pose.theta.abs() > 0.1));
    // the goal and start of a smaller instance with the same seed are the same draws
    let small = load("nrs/open-space-5", 3);
    assert_eq!(small.initial.poses[..], t.initial.poses[..5]);
}

#[test]
fn inside_box_objects_start_in_the_bin_and_take_the_nearest_slots_one_to_one() {
    let (bin_lo, bin_hi) = (Vec2::new(-0.245, -0.165), Vec2::new(0.245, 0.165));
    for n in 1..=7u32 {
        for seed in SEEDS {
            let t = load(&format!("nrs/inside-box-{n}"), seed);
            assert_eq!(t.obstacles.len(), 4, "four walls");
            let (ilo, ihi) = t.workspace.inner();
            assert!(
                ilo.dist(bin_lo) < 1e-12 && ihi.dist(bin_hi) < 1e-12,
                "the inner table is the bin"
            );
            // starts inside the bin, 2.5 cm from the walls and each other
            for (i, p) in t.initial.poses.iter().enumerate() {
                assert!(footprint_inside(&t, i, p, bin_lo, bin_hi, 0.025 - 1e-4));
            }
            assert_spaced(&t, &t.initial, 0.025 - 1e-4, "start");
            // slots inside the bin, 5 mm from the walls, not overlapping
            let g = goal_state(&t);
            for (i, p) in g.poses.iter().enumerate() {
                assert!(footprint_inside(&t, i, p, bin_lo, bin_hi, 0.005 - 1e-9));
            }
            assert_spaced(&t, &g, 0.005 - 1e-9, "slots");
            // the assignment is the first n slots, one each, of least summed distance
            let spec = TaskSpec::from_toml(
                catalog::source(&format!("nrs/inside-box-{n}")).unwrap(),
                "x",
            )
            .unwrap();
            let slots: Vec<Pose2> = spec
                .goal
                .slots
                .as_ref()
                .unwrap()
                .poses
                .iter()
                .map(|p| Pose2::from(*p))
                .collect();
            assert_eq!(slots.len(), n as usize);
            let tg = targets(&t);
            let mut used: Vec<usize> = tg
                .iter()
                .map(|x| slots.iter().position(|s| *s == x.pose).expect("a slot"))
                .collect();
            let cost = |perm: &[usize]| -> f64 {
                perm.iter()
                    .enumerate()
                    .map(|(i, &j)| t.initial.poses[i].position().dist(slots[j].position()))
                    .sum()
            };
            let mut by_object = vec![0; n as usize];
            for (x, &j) in tg.iter().zip(&used) {
                by_object[x.object] = j;
            }
            let best = best_permutation_cost(n as usize, &cost);
            assert!(
                (cost(&by_object) - best).abs() < 1e-9,
                "n {n} seed {seed}: not the least summed distance"
            );
            used.sort();
            used.dedup();
            assert_eq!(used.len(), n as usize, "one slot per object");
        }
    }
}

fn best_permutation_cost(n: usize, cost: &dyn Fn(&[usize]) -> f64) -> f64 {
    fn rec(k: usize, perm: &mut Vec<usize>, n: usize, cost: &dyn Fn(&[usize]) -> f64) -> f64 {
        if k == n {
            return cost(perm);
        }
        let mut best = f64::INFINITY;
        for i in k..n {
            perm.swap(k, i);
            best = best.min(rec(k + 1, perm, n, cost));
            perm.swap(k, i);
        }
        best
    }
    rec(0, &mut (0..n).collect(), n, cost)
}

#[test]
fn tabletop_starts_left_packs_right_and_limits_the_pusher() {
    for n in [1u32, 3, 10] {
        for seed in SEEDS {
            let t = load(&format!("nrs/tabletop-{n}"), seed);
            let (ws_lo, ws_hi) = (t.workspace.min, t.workspace.max);
            assert!(((ws_hi.x - ws_lo.x) - 1.0).abs() < 1e-12);
            assert!(((ws_hi.y - ws_lo.y) - 0.8).abs() < 1e-12);
            let (rlo, rhi) = t.reachable.expect("a reachable region");
            assert!(rlo.x > ws_lo.x || rlo.y > ws_lo.y || rhi.x < ws_hi.x || rhi.y < ws_hi.y);
            assert!(!t.pusher_may_be_at(Vec2::new(0.48, 0.0)));
            assert!(!t.pusher_may_be_at(Vec2::new(0.0, -0.38)));
            assert!(!t.pusher_may_be_at(Vec2::new(-0.49, 0.0)));
            assert!(t.pusher_may_be_at(Vec2::new(0.0, 0.0)));
            for (i, p) in t.initial.poses.iter().enumerate() {
                assert!(footprint_inside(
                    &t,
                    i,
                    p,
                    Vec2::new(-0.42, -0.30),
                    Vec2::new(0.05, 0.30),
                    0.0
                ));
            }
            let g = goal_state(&t);
            for (i, p) in g.poses.iter().enumerate() {
                assert!(p.x > 0.15 && footprint_inside(&t, i, p, rlo, rhi, 0.05));
                assert_eq!(p.theta, 0.0);
            }
            // packed: neighbours 1 cm apart
            if n == 10 {
                let mut least = f64::INFINITY;
                for i in 0..t.len() {
                    for j in i + 1..t.len() {
                        least = least.min(min_distance(&t, &g, i, j));
                    }
                }
                assert!((least - 0.01).abs() < 1e-9, "{least}");
            }
            // the first slots are the far column's middle rows
            if n == 1 {
                assert_eq!(targets(&t)[0].pose, Pose2::new(0.3025, 0.0, 0.0));
            }
        }
    }
}

#[test]
fn the_test_task_is_two_cuboids_with_explicit_goals_30_cm_away() {
    let t = load("test/nrs-2", 5);
    check_common_small(&t);
    let a = load("test/nrs-2", 9);
    assert_eq!(t.initial, a.initial, "fixed arrangement");
    for x in targets(&t) {
        let d = x.pose.position().dist(t.initial.poses[x.object].position());
        assert!((0.25..=0.35).contains(&d), "{d}");
    }
}

fn check_common_small(t: &Task) {
    assert_eq!(t.len(), 2);
    assert_eq!(t.transit, TransitMode::Planar);
    assert!(matches!(t.pusher, Pusher::Fence { width, .. } if width == 0.12));
    assert!(t.goal.satisfied(t, &goal_state(t)));
    assert!(!t.goal.satisfied(t, &t.initial));
}

#[test]
fn bad_sizes_name_the_valid_range() {
    for (name, range) in [
        ("nrs/open-space-0", "from 1 to 30"),
        ("nrs/open-space-31", "from 1 to 30"),
        ("nrs/tabletop-11", "from 1 to 10"),
        ("nrs/inside-box-8", "from 1 to 7"),
        ("nrs/inside-box", "from 1 to 7"),
        ("nrs/inside-box-", "from 1 to 7"),
        ("nrs/inside-box-07", "from 1 to 7"),
        ("nrs/inside-box-x", "from 1 to 7"),
        ("nrs/tabletop-99999999999999999999", "from 1 to 10"),
    ] {
        let err = Task::load(name, None).unwrap_err();
        assert!(
            matches!(err, TaskError::CatalogSize { .. }),
            "{name}: {err:?}"
        );
        let msg = err.to_string();
        assert!(msg.contains(range) && msg.contains(name), "{msg}");
        assert!(catalog::source(name).is_none());
    }
    // a name that is no family at all lists the catalog, the families' sizes included
    let msg = Task::load("nrs/in-box-3", None).unwrap_err().to_string();
    assert!(
        msg.contains("nrs/inside-box-7") && msg.contains("nrs/open-space-30"),
        "{msg}"
    );
}

// ---------------------------------------------------------------------------------------
// The new fields on small hand-written tasks.

const HEAD: &str = r#"
[workspace]
size = [1.0, 1.0]
out_of_bounds = 0.1

[[classes]]
name = "c"

[[objects]]
id = 3
class = "c"
shape = { type = "box", size = [0.095, 0.065] }
pose = [-0.2, 0.0, 0.0]

[[objects]]
id = 5
class = "c"
shape = { type = "box", size = [0.095, 0.065] }
pose = [0.2, 0.0, 0.0]
"#;

fn task(top: &str, goal: &str) -> Result<Task, TaskError> {
    TaskSpec::from_toml(&format!("{top}\n{HEAD}\n{goal}"), "t.toml").and_then(|s| s.validate(None))
}

#[track_caller]
fn invalid(top: &str, goal: &str, field: &str, words: &[&str]) {
    match task(top, goal) {
        Err(TaskError::Invalid {
            field: f, message, ..
        }) => {
            assert_eq!(f, field, "{message}");
            for w in words {
                assert!(message.contains(w), "`{w}` not in: {message}");
            }
        }
        other => panic!("expected an error at {field}, got {other:?}"),
    }
}

#[track_caller]
fn parse_error(top: &str, goal: &str, words: &[&str]) {
    match task(top, goal) {
        Err(e @ TaskError::Parse { .. }) => {
            let m = e.to_string();
            for w in words {
                assert!(m.contains(w), "`{w}` not in: {m}");
            }
        }
        other => panic!("expected a parse error, got {other:?}"),
    }
}

const SLOTS: &str = "[goal.slots]\nposes = [[0.3, 0.3, 0.0], [-0.3, 0.3, 1.0]]\n";

#[test]
fn transit_and_reachable_fields() {
    let t = task("", SLOTS).unwrap();
    assert_eq!(t.transit, TransitMode::Lifted, "lifted by default");
    assert_eq!(t.reachable, None);
    assert!(t.pusher_may_be_at(Vec2::new(0.49, -0.49)));
    assert!(!t.pusher_may_be_at(Vec2::new(0.51, 0.0)));
    let t = task(
        "transit = \"planar\"\nreachable = [[-0.4, -0.3], [0.45, 0.3]]",
        SLOTS,
    )
    .unwrap();
    assert_eq!(t.transit, TransitMode::Planar);
    assert_eq!(
        t.reachable,
        Some((Vec2::new(-0.4, -0.3), Vec2::new(0.45, 0.3)))
    );
    assert!(t.pusher_may_be_at(Vec2::new(0.45, 0.3)));
    assert!(!t.pusher_may_be_at(Vec2::new(0.46, 0.0)));
    assert!(!t.pusher_may_be_at(Vec2::new(0.0, -0.31)));
    // round trip keeps both
    let back = TaskSpec::from_toml(&t.instance_spec().to_toml(), "i")
        .unwrap()
        .validate(None)
        .unwrap();
    assert_eq!((back.transit, back.reachable), (t.transit, t.reachable));
    // the default is not written out
    assert!(!task("", SLOTS).unwrap().spec.to_toml().contains("transit"));

    parse_error(
        "transit = \"flying\"",
        SLOTS,
        &["flying", "lifted", "planar"],
    );
    invalid(
        "reachable = [[0.4, -0.3], [0.1, 0.3]]",
        SLOTS,
        "reachable",
        &["min < max"],
    );
    invalid(
        "reachable = [[-0.6, -0.3], [0.1, 0.3]]",
        SLOTS,
        "reachable",
        &["on the table", "shrink"],
    );
    invalid(
        "reachable = [[-0.1, -0.3], [nan, 0.3]]",
        SLOTS,
        "reachable",
        &["NaN"],
    );
}

fn poses_of(t: &Task) -> Vec<(u32, Pose2)> {
    targets(t)
        .iter()
        .map(|x| (t.objects[x.object].id.0, x.pose))
        .collect()
}

#[test]
fn slots_assign_nearest_in_order_and_subsets() {
    // nearest: object 3 (left) takes the left slot, object 5 the right one
    let t = task("", SLOTS).unwrap();
    assert_eq!(
        poses_of(&t),
        vec![
            (3, Pose2::new(-0.3, 0.3, 1.0)),
            (5, Pose2::new(0.3, 0.3, 0.0))
        ]
    );
    let x = &targets(&t)[0];
    assert_eq!(x.position_tolerance, 0.01);
    assert!((x.rotation_tolerance - 10f64.to_radians()).abs() < 1e-15);
    assert_eq!(x.symmetry, 2);
    // in order: object k gets slot k
    let t = task("", &format!("{SLOTS}assign = \"in-order\"\n")).unwrap();
    assert_eq!(
        poses_of(&t),
        vec![
            (3, Pose2::new(0.3, 0.3, 0.0)),
            (5, Pose2::new(-0.3, 0.3, 1.0))
        ]
    );
    // a subset, more slots than objects, own tolerances
    let t = task(
        "",
        "[goal.slots]\nobjects = [5]\nposes = [[-0.3, 0.3, 0.0], [0.25, 0.1, 0.0]]\nposition_tolerance = 0.02\nrotation_tolerance = 0.3\n",
    )
    .unwrap();
    assert_eq!(poses_of(&t), vec![(5, Pose2::new(0.25, 0.1, 0.0))]);
    assert_eq!(targets(&t)[0].position_tolerance, 0.02);
    assert_eq!(targets(&t)[0].rotation_tolerance, 0.3);
    // slots and explicit poses together, for different objects
    let t = task(
        "",
        "[[goal.poses]]\nobject = 3\npose = [0.0, -0.3, 0.0]\n[goal.slots]\nobjects = [5]\nposes = [[0.3, 0.3, 0.0]]\n",
    )
    .unwrap();
    assert_eq!(poses_of(&t).len(), 2);
}

#[test]
fn slot_errors_are_helpful() {
    invalid(
        "",
        "[goal.slots]\nposes = [[0.3, 0.3, 0.0]]\n",
        "goal.slots.poses",
        &["2 objects but 1 slots"],
    );
    invalid(
        "",
        "[goal.slots]\nobjects = [9]\nposes = [[0.3, 0.3, 0.0]]\n",
        "goal.slots.objects",
        &["unknown object id 9"],
    );
    invalid(
        "",
        "[goal.slots]\nobjects = [3, 3]\nposes = [[0.3, 0.3, 0.0], [0.0, 0.3, 0.0]]\n",
        "goal.slots.objects",
        &["twice"],
    );
    invalid(
        "",
        "[goal.slots]\nposes = [[0.3, 0.3, 0.0], [0.45, 0.3, 0.0]]\n",
        "goal.slots.poses[1]",
        &["off the table"],
    );
    invalid(
        "",
        "[goal.slots]\nposes = [[0.3, 0.3, 0.0], [0.3, 0.32, 0.0]]\nassign = \"in-order\"\n",
        "goal.slots.poses[1]",
        &["overlap object 3"],
    );
    invalid(
        "",
        "[goal.slots]\nposes = [[0.3, 0.3, 0.0], [0.3, 0.1, inf]]\n",
        "goal.slots.poses[1]",
        &["infinite"],
    );
    invalid(
        "",
        "[goal.slots]\nposes = [[0.3, 0.3, 0.0], [0.3, 0.1, 0.0]]\nposition_tolerance = -1.0\n",
        "goal.slots",
        &["positive"],
    );
    invalid(
        "",
        "[[goal.poses]]\nobject = 3\npose = [0.0, -0.3, 0.0]\n[goal.slots]\nposes = [[0.3, 0.3, 0.0], [0.3, 0.1, 0.0]]\n",
        "goal.slots.objects",
        &["object 3 already has a goal pose (goal.poses[0])"],
    );
    parse_error(
        "",
        "[goal.slots]\nposes = [[0.3, 0.3, 0.0]]\nassign = \"random\"\n",
        &["random", "nearest", "in-order"],
    );
    parse_error(
        "",
        "[goal.slots]\nposes = [[0.3, 0.3, 0.0]]\ntolerance = 0.1\n",
        &["tolerance"],
    );
}

#[test]
fn random_goal_poses_are_seeded_spaced_and_inside_their_region() {
    let goal = "[goal.random_poses]\nregion = [[0.0, -0.4], [0.4, 0.4]]\ngap = 0.02\n";
    let spec = TaskSpec::from_toml(&format!("{HEAD}\n{goal}"), "t").unwrap();
    let a = spec.validate(Some(1)).unwrap();
    let b = spec.validate(Some(1)).unwrap();
    let c = spec.validate(Some(2)).unwrap();
    assert_eq!(poses_of(&a), poses_of(&b), "same seed, same goals");
    assert_ne!(poses_of(&a), poses_of(&c));
    let g = goal_state(&a);
    for (i, p) in g.poses.iter().enumerate() {
        assert!(footprint_inside(
            &a,
            i,
            p,
            Vec2::new(0.0, -0.4),
            Vec2::new(0.4, 0.4),
            0.0
        ));
    }
    assert_spaced(&a, &g, 0.02, "goals");
    // the explicit instance keeps the goals, without the seed
    let inst = a.instance_spec();
    assert!(inst.goal.random_poses.is_none() && inst.goal.poses.len() == 2);
    let back = TaskSpec::from_toml(&inst.to_toml(), "i").unwrap();
    for seed in [None, Some(9)] {
        let t = back.validate(seed).unwrap();
        for ((ia, pa), (ib, pb)) in poses_of(&a).iter().zip(poses_of(&t)) {
            assert_eq!(*ia, ib);
            assert!(pa.position().dist(pb.position()) < 1e-5 && (pa.theta - pb.theta).abs() < 1e-5);
        }
    }
    // a subset with explicit poses for the rest; the random one keeps clear of the fixed one
    let t = task(
        "",
        "[[goal.poses]]\nobject = 3\npose = [0.0, 0.0, 0.0]\n[goal.random_poses]\nobjects = [5]\nregion = [[-0.2, -0.2], [0.2, 0.2]]\ngap = 0.0\n",
    )
    .unwrap();
    assert_spaced(&t, &goal_state(&t), 0.0, "goals");

    invalid(
        "",
        "[goal.random_poses]\nregion = [[0.0, 0.0], [0.05, 0.05]]\n",
        "goal.random_poses.region",
        &["smaller than object"],
    );
    invalid(
        "",
        "[goal.random_poses]\nregion = [[0.0, 0.0], [0.13, 0.16]]\n",
        "goal.random_poses",
        &["could only place 1 of 2 goal poses"],
    );
    invalid(
        "",
        "[goal.random_poses]\ngap = -0.01\n",
        "goal.random_poses.gap",
        &["≥ 0"],
    );
    invalid(
        "",
        "[goal.random_poses]\nregion = [[0.2, 0.0], [0.1, 0.2]]\n",
        "goal.random_poses.region",
        &["min < max"],
    );
    invalid(
        "",
        "[goal.slots]\nposes = [[0.3, 0.3, 0.0], [0.3, 0.1, 0.0]]\n[goal.random_poses]\n",
        "goal.random_poses.objects",
        &["already has a goal pose (goal.slots)"],
    );
    parse_error("", "[goal.random_poses]\ncount = 3\n", &["count"]);
}

#[test]
fn family_instances_round_trip_with_their_goals() {
    for name in ["nrs/open-space-6", "nrs/tabletop-4", "nrs/inside-box-5"] {
        let t = load(name, 2);
        let back = TaskSpec::from_toml(&t.instance_spec().to_toml(), "i")
            .unwrap()
            .validate(Some(77))
            .unwrap();
        assert_eq!(back.transit, t.transit);
        assert_eq!(back.reachable, t.reachable);
        for (a, b) in targets(&t).iter().zip(targets(&back)) {
            assert_eq!(a.object, b.object, "{name}");
            assert!(a.pose.position().dist(b.pose.position()) < 1e-5, "{name}");
        }
        assert!(t
            .initial
            .poses
            .iter()
            .zip(&back.initial.poses)
            .all(|(a, b)| a.position().dist(b.position()) < 1e-5));
    }
}

#[test]
fn the_bin_walls_are_thin_convex_polygons_around_the_inner_table() {
    let t = load("nrs/inside-box-3", 0);
    for o in &t.obstacles {
        let Convex::Polygon(v) = o.convex() else {
            panic!("a polygon")
        };
        let (mut lo, mut hi) = (Vec2::new(9.0, 9.0), Vec2::new(-9.0, -9.0));
        for p in &v {
            lo = Vec2::new(lo.x.min(p.x), lo.y.min(p.y));
            hi = Vec2::new(hi.x.max(p.x), hi.y.max(p.y));
        }
        assert!(
            ((hi.x - lo.x).min(hi.y - lo.y) - 0.01).abs() < 1e-12,
            "1 cm thick"
        );
        assert!(t.workspace.contains_outer(lo) && t.workspace.contains_outer(hi));
    }
}

#[test]
fn the_documented_nrs_example_validates() {
    let doc = include_str!("../../../docs/task-format.md");
    let start = doc
        .find("```toml\nname = \"example/small-bin\"")
        .expect("docs/task-format.md has the NRS example")
        + "```toml\n".len();
    let end = start + doc[start..].find("\n```").unwrap() + 1;
    let spec = TaskSpec::from_toml(&doc[start..end], "docs").unwrap_or_else(|e| panic!("{e}"));
    for seed in SEEDS {
        let t = spec.validate(Some(seed)).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(t.transit, TransitMode::Planar);
        assert!(t.reachable.is_some());
        assert_eq!(targets(&t).len(), 2);
        assert!(t.goal.satisfied(&t, &goal_state(&t)));
        assert_spaced(&t, &goal_state(&t), 0.005 - 1e-9, "slots");
    }
    // every family is documented with its range
    for f in FAMILIES {
        assert!(
            doc.contains(&format!("`{}-N`, N = {} … {}", f.name, f.min, f.max)),
            "docs/task-format.md does not list {}",
            f.name
        );
    }
}

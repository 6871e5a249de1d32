//! The catalog tasks hold the values their paper states: the benchmark scenes of paper 002
//! Sec. VIII (packing factors, goal circles, fixed arrangements), the parameter study's fixed
//! arrangement (Sec. VII-B) and the shape tasks of Sec. VII-E.

use corral_core::goal::{GoalTerm, Region, RegionGroup, RegionMode};
use corral_core::scene::Primitive;
use corral_core::{Pose2, State, Task, TaskSpec, Vec2};

const INCH: f64 = 0.0254;

fn spec(name: &str) -> TaskSpec {
    let src = corral_core::catalog::source(name).unwrap_or_else(|| panic!("{name} not in catalog"));
    TaskSpec::from_toml(src, name).unwrap_or_else(|e| panic!("{e}"))
}

fn task(name: &str) -> Task {
    spec(name)
        .validate(None)
        .unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn region_groups(t: &Task) -> Vec<&RegionGroup> {
    t.goal
        .terms
        .iter()
        .filter_map(|g| match g {
            GoalTerm::Regions(r) => Some(r),
            _ => None,
        })
        .collect()
}

fn circle(r: &Region) -> (Vec2, f64) {
    match r {
        Region::Circle { center, radius } => (*center, *radius),
        other => panic!("expected a circle, got {other:?}"),
    }
}

fn class_name(t: &Task, object: usize) -> &str {
    &t.classes[t.objects[object].class.0 as usize].name
}

/// Objects per class, in class order.
fn class_counts(t: &Task) -> Vec<usize> {
    (0..t.classes.len())
        .map(|c| t.objects.iter().filter(|o| o.class.0 as usize == c).count())
        .collect()
}

/// One benchmark scene of paper 002 Sec. VIII.
struct Scene {
    name: &'static str,
    /// The stated rectangle (m).
    size: [f64; 2],
    /// Cubes per class.
    counts: &'static [usize],
    /// Packing factor as printed, and its rounding unit.
    packing_factor: f64,
    unit: f64,
}

const SCENES: [Scene; 5] = [
    Scene {
        name: "bench/scene-1",
        size: [0.33, 0.30],
        counts: &[6, 6],
        packing_factor: 0.10,
        unit: 0.01,
    },
    Scene {
        name: "bench/scene-2",
        size: [0.33, 0.30],
        counts: &[5, 5, 5],
        packing_factor: 0.13,
        unit: 0.01,
    },
    Scene {
        name: "bench/scene-3",
        size: [0.394, 0.33],
        counts: &[8, 8, 8, 8],
        packing_factor: 0.20,
        unit: 0.01,
    },
    Scene {
        name: "bench/scene-4",
        size: [0.30, 0.30],
        counts: &[5, 5],
        packing_factor: 0.095,
        unit: 0.001,
    },
    Scene {
        name: "bench/scene-5",
        size: [0.30, 0.30],
        counts: &[4, 4, 4, 4],
        packing_factor: 0.15,
        unit: 0.01,
    },
];

#[test]
fn benchmark_scenes_reproduce_the_papers_packing_factors() {
    for Scene {
        name,
        size,
        counts,
        packing_factor: paper_pf,
        unit,
    } in SCENES
    {
        let t = task(name);
        // objects stay 2 cm inside the stated rectangle (the paper's band); the table
        // extends 6 cm beyond it for the pusher only
        let w = &t.workspace;
        let (lo, hi) = w.inner();
        assert!(
            (hi.x - lo.x - (size[0] - 0.04)).abs() < 1e-9
                && (hi.y - lo.y - (size[1] - 0.04)).abs() < 1e-9,
            "{name}: object area {lo:?}..{hi:?} is not the stated {size:?} less its 2 cm band"
        );
        assert!(
            (w.max.x - w.min.x - (size[0] + 0.12)).abs() < 1e-9
                && (w.max.y - w.min.y - (size[1] + 0.12)).abs() < 1e-9,
            "{name}: table {:?}..{:?} is not the stated {size:?} plus the 6 cm pusher band",
            w.min,
            w.max
        );
        assert!(
            (w.band - 0.08).abs() < 1e-12,
            "{name}: out-of-bounds band 2 + 6 cm"
        );
        assert_eq!(class_counts(&t), counts, "{name}: cubes per class");
        for (i, o) in t.objects.iter().enumerate() {
            assert_eq!(
                o.shape.parts.len(),
                1,
                "{name}: object {i} is not a single box"
            );
            assert_eq!(
                o.shape.parts[0].primitive,
                Primitive::Box { size: [INCH, INCH] },
                "{name}: object {i} is not a 1-inch cube"
            );
            assert_eq!((o.mass, o.friction), (0.05, 0.4), "{name}: object {i}");
        }
        let cubes: f64 = t.objects.iter().map(|o| o.shape.area()).sum();
        let pf = cubes / w.inner_area();
        assert!(
            (pf - paper_pf).abs() <= unit / 2.0,
            "{name}: packing factor {pf:.4} does not round to the paper's {paper_pf}"
        );
        assert!((t.packing_factor() - pf).abs() < 1e-12);
        // the band is inside the stated rectangle: over the whole stated rectangle the
        // factor would not round to the paper's value
        let outer = cubes / (size[0] * size[1]);
        assert!(
            (outer - paper_pf).abs() > unit / 2.0,
            "{name}: {outer:.4} over the whole rectangle also matches"
        );
    }
}

#[test]
fn fixed_arrangements_do_not_depend_on_the_seed() {
    let names = SCENES.iter().map(|s| s.name).chain(["ocp/params-32"]);
    for name in names {
        let s = spec(name);
        assert!(
            s.generate.is_empty(),
            "{name}: must list its objects explicitly"
        );
        let a = s.validate(Some(0)).unwrap();
        for seed in [1, 17, 12345] {
            assert_eq!(
                a.initial,
                s.validate(Some(seed)).unwrap().initial,
                "{name}: seed {seed} changed the initial arrangement"
            );
        }
    }
    // the parameter study keeps its values: 4 classes x 8 cubes of 4 cm, 0.6 m, goal circles
    let t = task("ocp/params-32");
    assert_eq!(class_counts(&t), [8, 8, 8, 8]);
    assert!((t.workspace.inner_area() - 0.36).abs() < 1e-12);
    for g in region_groups(&t) {
        let (c, r) = circle(&g.regions[0]);
        assert_eq!(r, 0.135);
        assert_eq!((c.x.abs(), c.y.abs()), (0.135, 0.135));
    }
}

/// Places the objects of each `assign` group at the centres of their regions (in order) and
/// checks the goal holds there.
fn satisfied_at_slot_centres(t: &Task) -> State {
    let mut poses = t.initial.poses.clone();
    for g in region_groups(t) {
        assert_eq!(
            g.mode,
            RegionMode::Assign,
            "{}: one cube per circle",
            t.name
        );
        assert_eq!(
            g.objects.len(),
            g.regions.len(),
            "{}: one circle per cube",
            t.name
        );
        for (&i, r) in g.objects.iter().zip(&g.regions) {
            let (c, _) = circle(r);
            poses[i] = Pose2::new(c.x, c.y, 0.0);
        }
    }
    let s = State::new(poses);
    assert!(t.valid(&s));
    assert!(
        t.goal.satisfied(t, &s),
        "{}: goal not satisfied at the slot centres",
        t.name
    );
    for a in 0..t.len() {
        for b in a + 1..t.len() {
            assert!(
                !t.objects[a]
                    .shape
                    .overlaps(&s.poses[a], &t.objects[b].shape, &s.poses[b], 0.0),
                "{}: objects {a} and {b} overlap at their slots",
                t.name
            );
        }
    }
    s
}

#[test]
fn scene_4_has_the_papers_goal_circles() {
    let t = task("bench/scene-4");
    let groups = region_groups(&t);
    assert_eq!(groups.len(), 2);
    let expect = [
        [(9.0, 9.0), (3.0, 9.0), (-3.0, 9.0), (9.0, 3.0), (9.0, -3.0)],
        [
            (-9.0, -9.0),
            (-9.0, -3.0),
            (-9.0, 3.0),
            (-3.0, -9.0),
            (3.0, -9.0),
        ],
    ];
    for (g, centres) in groups.iter().zip(expect) {
        let class = class_name(&t, g.objects[0]);
        assert!(g.objects.iter().all(|&i| class_name(&t, i) == class));
        assert_eq!(g.objects.len(), 5);
        for (r, (x, y)) in g.regions.iter().zip(centres) {
            let (c, radius) = circle(r);
            assert_eq!(radius, 0.02);
            assert!((c.x - x / 100.0).abs() < 1e-12 && (c.y - y / 100.0).abs() < 1e-12);
        }
    }
    satisfied_at_slot_centres(&t);
}

#[test]
fn scene_5_slots_are_adjacent_per_class_and_may_overlap() {
    let t = task("bench/scene-5");
    let groups = region_groups(&t);
    assert_eq!(groups.len(), 4);
    let mut angles = Vec::new();
    for g in &groups {
        let class = class_name(&t, g.objects[0]);
        assert!(g.objects.iter().all(|&i| class_name(&t, i) == class));
        assert_eq!(g.regions.len(), 4);
        for r in &g.regions {
            let (c, radius) = circle(r);
            assert_eq!(radius, 0.02);
            assert!(
                (c.norm() - 0.10).abs() < 1e-6,
                "centre off the 10 cm circle"
            );
            angles.push(c.y.atan2(c.x).rem_euclid(std::f64::consts::TAU));
        }
    }
    // 16 centres evenly spaced, in file order: each class's four slots are consecutive
    let step = std::f64::consts::TAU / 16.0;
    for k in 1..16 {
        let d = (angles[k] - angles[k - 1]).rem_euclid(std::f64::consts::TAU);
        assert!(
            (d - step).abs() < 1e-5,
            "slots {} and {k} are not neighbours",
            k - 1
        );
    }
    // neighbouring circles overlap slightly (3.9 cm apart, radius 2 cm), and that is valid
    let gap = 2.0 * 0.10 * (step / 2.0).sin();
    assert!((gap - 0.039).abs() < 5e-4 && gap < 0.04, "{gap}");
    satisfied_at_slot_centres(&t);
}

#[test]
fn scene_3_has_one_goal_circle_per_class_near_a_corner() {
    let t = task("bench/scene-3");
    let groups = region_groups(&t);
    assert_eq!(groups.len(), 4);
    let (lo, hi) = t.workspace.inner();
    let mut quadrants = Vec::new();
    for g in groups {
        assert_eq!(g.objects.len(), 8);
        assert_eq!(g.regions.len(), 1);
        let (c, r) = circle(&g.regions[0]);
        assert!(c.x - r >= lo.x && c.x + r <= hi.x && c.y - r >= lo.y && c.y + r <= hi.y);
        quadrants.push((c.x > 0.0, c.y > 0.0));
    }
    quadrants.sort();
    quadrants.dedup();
    assert_eq!(quadrants.len(), 4, "one circle per corner");
}

#[test]
fn tro_letters_are_non_convex_and_their_goal_spells_the_word_without_overlap() {
    let t = task("shapes/tro");
    assert_eq!(t.len(), 3);
    let targets = t
        .goal
        .terms
        .iter()
        .find_map(|g| match g {
            GoalTerm::Poses { targets } => Some(targets.clone()),
            _ => None,
        })
        .expect("pose goals");
    assert_eq!(targets.len(), 3);
    let mut goal_poses = t.initial.poses.clone();
    for (k, (letter, tg)) in ["T", "R", "O"].iter().zip(&targets).enumerate() {
        assert_eq!(class_name(&t, tg.object), *letter);
        assert!(
            t.objects[tg.object].shape.parts.len() >= 2,
            "{letter} is a compound"
        );
        let size = t.objects[tg.object].shape.size();
        assert!((0.06..=0.08).contains(&size), "{letter} is {size} m tall");
        assert_eq!(tg.position_tolerance, 0.015);
        assert!((tg.rotation_tolerance - 15f64.to_radians()).abs() < 1e-6);
        goal_poses[tg.object] = tg.pose;
        // left to right, upright
        assert_eq!(tg.pose.theta, 0.0);
        if k > 0 {
            assert!(tg.pose.x > targets[k - 1].pose.x);
        }
    }
    let s = State::new(goal_poses);
    assert!(t.goal.satisfied(&t, &s));
    let (lo, hi) = t.workspace.inner();
    let mut pts = Vec::new();
    for a in 0..3 {
        pts.clear();
        t.objects[a].shape.hull_points(&s.poses[a], &mut pts);
        assert!(pts
            .iter()
            .all(|p| p.x > lo.x && p.x < hi.x && p.y > lo.y && p.y < hi.y));
        for b in a + 1..3 {
            assert!(
                !t.objects[a]
                    .shape
                    .overlaps(&s.poses[a], &t.objects[b].shape, &s.poses[b], 0.0),
                "letters {a} and {b} overlap in the word"
            );
        }
    }
    // the O's hole: its centre is not covered
    let o = targets[2].object;
    assert!(!t.objects[o]
        .shape
        .contains(&s.poses[o], s.poses[o].position()));
}

#[test]
fn mixed_shapes_are_three_colour_classes_of_four_to_seven_cm() {
    let t = task("shapes/mixed");
    assert_eq!(t.classes.len(), 3);
    assert!((9..=12).contains(&t.len()));
    assert!(t
        .goal
        .terms
        .iter()
        .all(|g| matches!(g, GoalTerm::Clusters(_))));
    let compounds = t
        .objects
        .iter()
        .filter(|o| o.shape.parts.len() >= 2)
        .count();
    assert!(compounds >= 6, "hearts and stars are compounds");
    for o in &t.objects {
        let s = o.shape.size();
        assert!(
            (0.04 - 1e-9..=0.07 + 1e-9).contains(&s),
            "object {} is {s} m",
            o.id.0
        );
    }
    // the instance changes with the seed (random start poses)
    let sp = spec("shapes/mixed");
    assert_ne!(
        sp.validate(Some(0)).unwrap().initial,
        sp.validate(Some(1)).unwrap().initial
    );
}

//! Goals: heuristic values (Eq. 9, 11), analytic gradients against finite differences,
//! goal criteria and per-object reports, and the helpers the planners use to find g*.

use corral_core::goal::{GoalTerm, PoseGrad, RegionGroup};
use corral_core::math::{Pose2, Vec2};
use corral_core::scene::State;
use corral_core::task::{Task, TaskSpec};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;

fn task(text: &str) -> Task {
    TaskSpec::from_toml(text, "inline.toml")
        .and_then(|s| s.validate(Some(0)))
        .unwrap_or_else(|e| panic!("{e}"))
}

/// Inner workspace [-0.2, 0.2]², classes `red`, `blue`, `green`, then `body`.
fn with_header(body: &str) -> String {
    format!(
        r#"
[workspace]
size = [0.5, 0.5]
out_of_bounds = 0.05

[[classes]]
name = "red"

[[classes]]
name = "blue"

[[classes]]
name = "green"
{body}"#
    )
}

/// `n` small disks of `class`, ids from `first`, in a row along y = `y`.
fn disks(class: &str, first: u32, n: u32, y: f64) -> String {
    (0..n)
        .map(|k| {
            format!(
                "\n[[objects]]\nid = {}\nclass = \"{class}\"\nshape = {{ type = \"circle\", radius = 0.005 }}\npose = [{:.3}, {y}, 0.0]\n",
                first + k,
                -0.15 + 0.03 * k as f64
            )
        })
        .collect()
}

fn state_at(positions: &[(f64, f64)]) -> State {
    State::new(
        positions
            .iter()
            .map(|&(x, y)| Pose2::new(x, y, 0.0))
            .collect(),
    )
}

fn random_state(t: &Task, rng: &mut ChaCha8Rng) -> State {
    let (lo, hi) = t.workspace.inner();
    State::new(
        (0..t.len())
            .map(|_| {
                Pose2::new(
                    rng.random_range(lo.x..hi.x),
                    rng.random_range(lo.y..hi.y),
                    rng.random_range(-PI..PI),
                )
            })
            .collect(),
    )
}

fn regions_of(t: &Task) -> Vec<&RegionGroup> {
    t.goal
        .terms
        .iter()
        .filter_map(|g| {
            if let GoalTerm::Regions(r) = g {
                Some(r)
            } else {
                None
            }
        })
        .collect()
}

/// Whether every object constrained by a region group is at least `margin` outside all of
/// the group's regions.
fn outside_all_regions(t: &Task, s: &State, margin: f64) -> bool {
    regions_of(t).iter().all(|g| {
        g.objects.iter().all(|&i| {
            let p = s.position(i);
            g.regions.iter().all(|r| {
                // probe a ring of points around p: none may be inside
                !r.contains(p)
                    && (0..16)
                        .all(|k| !r.contains(p + Vec2::from_angle(k as f64 * PI / 8.0) * margin))
            })
        })
    })
}

fn bumped(s: &State, i: usize, c: usize, h: f64) -> State {
    let mut s = s.clone();
    match c {
        0 => s.poses[i].x += h,
        1 => s.poses[i].y += h,
        _ => s.poses[i].theta += h,
    }
    s
}

fn component(g: &PoseGrad, c: usize) -> f64 {
    [g.x, g.y, g.theta][c]
}

/// Compares the analytic gradient with central differences of `heuristic` in x, y (and θ).
/// Returns false (sample skipped) where the two step sizes disagree, i.e. at a kink of the
/// piecewise-smooth heuristic.
fn gradient_matches(t: &Task, s: &State, with_theta: bool, what: &str) -> bool {
    let mut grad = Vec::new();
    let h = t.goal.heuristic_and_gradient(t, s, &mut grad);
    assert_eq!(grad.len(), t.len());
    assert!(
        (h - t.goal.heuristic(t, s)).abs() <= 1e-12 * h.abs().max(1.0),
        "{what}: h differs"
    );
    let fd = |i: usize, c: usize, e: f64| {
        (t.goal.heuristic(t, &bumped(s, i, c, e)) - t.goal.heuristic(t, &bumped(s, i, c, -e)))
            / (2.0 * e)
    };
    let dims = if with_theta { 3 } else { 2 };
    let mut checks = Vec::new();
    for (i, g) in grad.iter().enumerate() {
        for c in 0..dims {
            let (f1, f2) = (fd(i, c, 1e-6), fd(i, c, 5e-7));
            let tol = |a: f64, b: f64| 1e-4 * a.abs().max(b.abs()).max(1.0);
            if (f1 - f2).abs() > tol(f1, f2) {
                return false; // a kink or jump within 1e-6
            }
            checks.push((i, c, f1, component(g, c)));
        }
    }
    for (i, c, f, a) in checks {
        assert!(
            (f - a).abs() <= 1e-4 * f.abs().max(a.abs()).max(1.0),
            "{what}: ∂h/∂{} of object {i}: analytic {a}, finite differences {f} at {s:?}",
            ["x", "y", "θ"][c]
        );
    }
    true
}

fn check_gradients(
    t: &Task,
    with_theta: bool,
    samples: usize,
    what: &str,
    accept: impl Fn(&State) -> bool,
) {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let (mut checked, mut tries) = (0, 0);
    while checked < samples {
        tries += 1;
        assert!(
            tries < 50 * samples,
            "{what}: could not find {samples} smooth sample points"
        );
        let s = random_state(t, &mut rng);
        if !accept(&s) {
            continue;
        }
        let h = t.goal.heuristic(t, &s);
        assert!(h.is_finite() && h > 0.0, "{what}: h = {h}");
        if gradient_matches(t, &s, with_theta, what) {
            checked += 1;
        }
    }
}

// ---------------------------------------------------------------------------------------
// Gradients against finite differences.

const ANY_GOAL: &str = r#"
[[goal.regions]]
class = "red"
circles = [{ center = [-0.1, 0.1], radius = 0.04 }, { center = [0.12, 0.1], radius = 0.06 }]
polygons = [[[0.05, -0.15], [0.15, -0.15], [0.15, -0.05]]]

[[goal.regions]]
class = "blue"
mode = "any"
polygons = [[[-0.2, -0.2], [-0.1, -0.2], [-0.1, -0.1], [-0.2, -0.1]]]
"#;

#[test]
fn gradient_of_any_mode_regions() {
    let t = task(&with_header(&format!(
        "{}{}{ANY_GOAL}",
        disks("red", 0, 3, 0.0),
        disks("blue", 10, 2, -0.05)
    )));
    check_gradients(&t, false, 25, "regions/any", |s| {
        outside_all_regions(&t, s, 1e-3)
    });
}

#[test]
fn gradient_of_assign_mode_regions() {
    let goal = r#"
[[goal.regions]]
class = "red"
mode = "assign"
circles = [{ center = [-0.1, 0.1], radius = 0.015 }, { center = [0.0, 0.1], radius = 0.015 }, { center = [0.1, 0.1], radius = 0.02 }]
polygons = [[[0.05, -0.15], [0.15, -0.15], [0.15, -0.05], [0.05, -0.05]]]
"#;
    let t = task(&with_header(&format!("{}{goal}", disks("red", 0, 4, 0.0))));
    let group = regions_of(&t)[0].clone();
    // stable assignment within the finite-difference steps
    let stable = |s: &State| {
        let a = group.assign(s);
        (0..t.len()).all(|i| {
            (0..2).all(|c| {
                [-1e-6, -5e-7, 5e-7, 1e-6]
                    .iter()
                    .all(|&e| group.assign(&bumped(s, i, c, e)) == a)
            })
        })
    };
    check_gradients(&t, false, 25, "regions/assign", |s| {
        outside_all_regions(&t, s, 1e-3) && stable(s)
    });
}

#[test]
fn gradient_of_pose_goals_with_symmetry() {
    let body = r#"
[[objects]]
id = 1
class = "red"
shape = { type = "box", size = [0.04, 0.04] }
pose = [-0.1, 0.0, 0.0]

[[objects]]
id = 2
class = "blue"
shape = { type = "polygon", points = [[0.0, 0.0], [0.04, 0.0], [0.0, 0.02]] }
pose = [0.0, 0.0, 0.0]

[[objects]]
id = 3
class = "green"
shape = { type = "box", size = [0.04, 0.02] }
pose = [0.1, 0.0, 0.0]

[[goal.poses]]
object = 1
pose = [0.1, 0.1, 0.3]

[[goal.poses]]
object = 2
pose = [-0.1, -0.1, -2.0]
position_tolerance = 0.02
rotation_tolerance = 0.2

[[goal.poses]]
object = 3
pose = [0.0, 0.15, 1.0]
symmetry = 2
"#;
    let t = task(&with_header(body));
    let GoalTerm::Poses { targets } = &t.goal.terms[0] else {
        panic!("a pose goal")
    };
    assert_eq!(
        targets.iter().map(|p| p.symmetry).collect::<Vec<_>>(),
        vec![4, 1, 2],
        "symmetry from the shape, or given"
    );
    let far = |s: &State| {
        targets
            .iter()
            .all(|p| s.position(p.object).dist(p.pose.position()) > p.position_tolerance + 1e-3)
    };
    check_gradients(&t, true, 30, "poses", far);
}

#[test]
fn gradient_of_clusters() {
    let goal = "\n[goal.clusters]\nepsilon = 0.02\nrho = 0.12\nlambda = 0.7\n";
    let t = task(&with_header(&format!(
        "{}{}{}{goal}",
        disks("red", 0, 3, 0.0),
        disks("blue", 10, 3, 0.05),
        disks("green", 20, 2, -0.05)
    )));
    let GoalTerm::Clusters(c) = &t.goal.terms[0] else {
        panic!("a cluster goal")
    };
    assert_eq!((c.epsilon, c.rho, c.lambda), (0.02, 0.12, 0.7));
    assert!((c.scale - 0.01).abs() < 1e-12, "ℓ is the mean object size");
    // the separation term must be active somewhere
    let active = |s: &State| {
        (0..t.len()).any(|i| {
            (0..i).any(|j| {
                t.objects[i].class != t.objects[j].class && s.position(i).dist(s.position(j)) < 0.12
            })
        })
    };
    check_gradients(&t, false, 25, "clusters", active);
    // the default ρ is ε + 2ℓ
    let t = task(&with_header(&format!(
        "{}{}\n[goal.clusters]\nepsilon = 0.02\n",
        disks("red", 0, 2, 0.0),
        disks("blue", 10, 2, 0.05)
    )));
    let GoalTerm::Clusters(c) = &t.goal.terms[0] else {
        panic!()
    };
    assert!((c.rho - 0.04).abs() < 1e-12 && c.lambda == 1.0);
}

#[test]
fn gradient_of_a_conjunction() {
    let goal = format!("{ANY_GOAL}\n[[goal.poses]]\nobject = 20\npose = [0.0, 0.0, 0.5]\n\n[goal.clusters]\nepsilon = 0.02\nrho = 0.1\n");
    let t = task(&with_header(&format!(
        "{}{}{}{goal}",
        disks("red", 0, 2, 0.0),
        disks("blue", 10, 2, 0.05),
        disks("green", 20, 1, -0.05)
    )));
    assert_eq!(t.goal.terms.len(), 4);
    let far = |s: &State| s.position(4).norm() > 0.02;
    check_gradients(&t, false, 20, "conjunction", |s| {
        outside_all_regions(&t, s, 1e-3) && far(s)
    });
}

// ---------------------------------------------------------------------------------------
// Eq. 11.

#[test]
fn eq11_single_object_and_circle() {
    let (cx, cy, r) = (0.05, -0.02, 0.04);
    let goal = format!("\n[[goal.regions]]\nclass = \"red\"\ncircles = [{{ center = [{cx}, {cy}], radius = {r} }}]\n");
    let t = task(&with_header(&format!("{}{goal}", disks("red", 0, 1, 0.1))));
    let mut grad = Vec::new();
    for (k, d) in [0.041, 0.05, 0.1, 0.2].into_iter().enumerate() {
        let a = 0.7 + k as f64;
        let p = Vec2::new(cx, cy) + Vec2::from_angle(a) * d;
        let s = state_at(&[(p.x, p.y)]);
        let h = t.goal.heuristic_and_gradient(&t, &s, &mut grad);
        assert!(
            (h - d * d / (r * r)).abs() < 1e-12 * h,
            "h = {h}, d²/r² = {}",
            d * d / (r * r)
        );
        let expect = (p - Vec2::new(cx, cy)) * (2.0 / (r * r));
        assert!(
            (grad[0].x - expect.x).abs() < 1e-9
                && (grad[0].y - expect.y).abs() < 1e-9
                && grad[0].theta == 0.0
        );
        assert!(!t.goal.satisfied(&t, &s));
    }
    for d in [0.0, 0.01, 0.039, 0.04] {
        let s = state_at(&[(cx + d, cy)]);
        assert_eq!(
            t.goal.heuristic_and_gradient(&t, &s, &mut grad),
            0.0,
            "inside at d = {d}"
        );
        assert_eq!(grad[0], PoseGrad::default());
        assert!(t.goal.satisfied(&t, &s));
        assert_eq!(t.goal.report(&t, &s).at_goal, vec![true]);
    }
}

#[test]
fn eq11_polygon_size_is_the_equal_area_radius() {
    // a 0.1 m square centred at (0.05, 0.05): r_G = 0.1 / √π
    let goal = "\n[[goal.regions]]\nclass = \"red\"\npolygons = [[[0.0, 0.0], [0.1, 0.0], [0.1, 0.1], [0.0, 0.1]]]\n";
    let t = task(&with_header(&format!("{}{goal}", disks("red", 0, 1, 0.15))));
    let s = state_at(&[(-0.1, 0.05)]);
    let r2 = 0.01 / PI;
    let h = t.goal.heuristic(&t, &s);
    assert!((h - 0.15 * 0.15 / r2).abs() < 1e-9 * h, "{h}");
    assert_eq!(t.goal.candidate_positions(0).len(), 1);
    let c = t.goal.candidate_positions(0)[0];
    assert!(
        (c.x - 0.05).abs() < 1e-12 && (c.y - 0.05).abs() < 1e-12,
        "centroid {c:?}"
    );
}

// ---------------------------------------------------------------------------------------
// Assignment (separate-style slots).

fn permutations_of(n: usize, m: usize) -> Vec<Vec<usize>> {
    fn rec(k: usize, n: usize, m: usize, cur: &mut Vec<usize>, out: &mut Vec<Vec<usize>>) {
        if k == n {
            out.push(cur.clone());
            return;
        }
        for j in 0..m {
            if !cur.contains(&j) {
                cur.push(j);
                rec(k + 1, n, m, cur, out);
                cur.pop();
            }
        }
    }
    let mut out = Vec::new();
    rec(0, n, m, &mut Vec::new(), &mut out);
    out
}

#[test]
fn assign_mode_uses_the_min_summed_distance_assignment() {
    let goal = r#"
[[goal.regions]]
class = "red"
mode = "assign"
circles = [{ center = [-0.1, 0.1], radius = 0.015 }, { center = [0.0, 0.1], radius = 0.015 }, { center = [0.1, 0.1], radius = 0.015 }, { center = [-0.1, 0.0], radius = 0.015 }, { center = [0.1, -0.1], radius = 0.025 }]
"#;
    let t = task(&with_header(&format!("{}{goal}", disks("red", 0, 4, 0.0))));
    let g = regions_of(&t)[0];
    let perms = permutations_of(4, 5);
    assert_eq!(perms.len(), 120);
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut compared = 0;
    while compared < 200 {
        let s = random_state(&t, &mut rng);
        if !outside_all_regions(&t, &s, 0.0) {
            continue;
        }
        let dist = |i: usize, k: usize| s.position(i).dist(g.regions[k].centroid());
        let cost = |p: &Vec<usize>| (0..4).map(|i| dist(i, p[i])).sum::<f64>();
        let mut sorted: Vec<(f64, &Vec<usize>)> = perms.iter().map(|p| (cost(p), p)).collect();
        sorted.sort_by(|a, b| a.0.total_cmp(&b.0));
        if sorted[1].0 - sorted[0].0 < 1e-9 {
            continue; // tie
        }
        let best = sorted[0].1;
        assert_eq!(&g.assign(&s), best);
        let expect: f64 = (0..4)
            .map(|i| {
                let r = &g.regions[best[i]];
                (s.position(i) - r.centroid()).norm2() / (r.size() * r.size())
            })
            .sum();
        let h = t.goal.heuristic(&t, &s);
        assert!(
            (h - expect).abs() <= 1e-12 * expect,
            "h = {h}, brute force {expect}"
        );
        // interchangeable: permuting the objects permutes nothing in h
        let mut p2 = s.clone();
        p2.poses.rotate_left(1);
        assert!((t.goal.heuristic(&t, &p2) - h).abs() <= 1e-12 * h);
        compared += 1;
    }
    // all slots filled (any order) ⇒ satisfied, h = 0
    let s = state_at(&[(0.1, -0.1), (-0.1, 0.0), (-0.1, 0.1), (0.0, 0.1)]);
    assert!(t.goal.satisfied(&t, &s));
    assert_eq!(t.goal.heuristic(&t, &s), 0.0);
    // two objects in the same slot ⇒ not satisfied
    let s = state_at(&[(0.1, -0.1), (0.105, -0.1), (-0.1, 0.1), (0.0, 0.1)]);
    assert!(!t.goal.satisfied(&t, &s));
    assert!(t.goal.heuristic(&t, &s) > 0.0);
    let r = t.goal.report(&t, &s);
    assert!(!r.satisfied && r.objects_at_goal() == 3, "{r:?}");
}

#[test]
fn assign_mode_is_satisfied_by_distinct_regions_even_when_they_overlap() {
    // circles A = (0, 0; 0.03) and B = (0.03, 0; 0.03) overlap around x = 0.015
    let goal = r#"
[[goal.regions]]
class = "red"
mode = "assign"
circles = [{ center = [0.0, 0.0], radius = 0.03 }, { center = [0.03, 0.0], radius = 0.03 }]
"#;
    let t = task(&with_header(&format!("{}{goal}", disks("red", 0, 2, 0.1))));
    let cases: &[(&[(f64, f64)], bool)] = &[
        (&[(0.015, 0.005), (0.015, -0.005)], true), // both in the overlap
        (&[(-0.02, 0.0), (0.015, 0.0)], true),      // A only, and the overlap
        (&[(0.015, 0.0), (-0.02, 0.0)], true),      // same, other order
        (&[(0.04, 0.01), (0.015, 0.0)], true),      // B only, and the overlap
        (&[(0.015, 0.0), (0.1, 0.1)], false),       // overlap, and outside both
        (&[(-0.02, 0.0), (-0.02, 0.01)], false),    // both in A only
        (&[(0.05, 0.0), (0.045, -0.01)], false),    // both in B only
        (&[(-0.02, 0.0), (0.05, 0.0)], true),       // A only and B only
    ];
    for (pos, ok) in cases {
        let s = state_at(pos);
        let r = t.goal.report(&t, &s);
        assert_eq!(t.goal.satisfied(&t, &s), *ok, "{pos:?}");
        assert_eq!(r.satisfied, *ok, "{pos:?}");
        if *ok {
            assert_eq!(r.heuristic, 0.0, "{pos:?}");
            assert_eq!(r.at_goal, vec![true, true], "{pos:?}");
        } else {
            assert!(r.heuristic > 0.0, "{pos:?}");
            assert!(r.objects_at_goal() < 2, "{pos:?}: {r:?}");
        }
    }
}

// ---------------------------------------------------------------------------------------
// Eq. 9 clusters.

fn cubes(class: &str, first: u32, poses: &[(f64, f64)]) -> String {
    poses
        .iter()
        .enumerate()
        .map(|(k, (x, y))| {
            format!("\n[[objects]]\nid = {}\nclass = \"{class}\"\nshape = {{ type = \"box\", size = [0.02, 0.02] }}\npose = [{x}, {y}, 0.0]\n", first + k as u32)
        })
        .collect()
}

#[test]
fn eq9_cluster_criterion() {
    let red = [(-0.12, 0.0), (-0.12, 0.03), (-0.09, 0.0)];
    let blue = [(0.1, 0.0), (0.1, 0.03), (0.13, 0.0)];
    let green = [(0.0, -0.15), (0.03, -0.15)];
    let t = task(&with_header(&format!(
        "{}{}{}\n[goal.clusters]\nepsilon = 0.03\n",
        cubes("red", 0, &red),
        cubes("blue", 10, &blue),
        cubes("green", 20, &green)
    )));
    let s = t.initial.clone();
    // red's hull ends at x = -0.08, blue's starts at 0.09: 0.17 > ε
    assert!(t.goal.satisfied(&t, &s));
    let r = t.goal.report(&t, &s);
    assert!(r.satisfied && r.at_goal.iter().all(|b| *b), "{r:?}");

    // a red cube between the clusters: the red hull reaches x = 0.075, 0.015 from blue's
    let mut s2 = s.clone();
    s2.poses[2].x = 0.065;
    assert!(!t.goal.satisfied(&t, &s2));
    let r = t.goal.report(&t, &s2);
    assert!(!r.satisfied);
    let classes: Vec<&str> = t
        .objects
        .iter()
        .map(|o| t.classes[o.class.0 as usize].name.as_str())
        .collect();
    for (i, c) in classes.iter().enumerate() {
        assert_eq!(
            r.at_goal[i],
            *c == "green",
            "object {i} ({c}): only green stays separated"
        );
    }
    // just farther than ε again
    s2.poses[2].x = 0.045; // hull ends at 0.055, gap 0.035
    assert!(t.goal.satisfied(&t, &s2));
    s2.poses[2].x = 0.055; // gap 0.025 < ε
    assert!(!t.goal.satisfied(&t, &s2));
    // consistency of report with satisfied over random arrangements
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for _ in 0..200 {
        let s = random_state(&t, &mut rng);
        let r = t.goal.report(&t, &s);
        assert_eq!(r.satisfied, t.goal.satisfied(&t, &s));
        assert_eq!(r.satisfied, r.at_goal.iter().all(|b| *b), "{r:?}");
        assert_eq!(r.heuristic, t.goal.heuristic(&t, &s));
    }
}

#[test]
fn eq9_cluster_heuristic_prefers_clustered_arrangements() {
    let xs = [-0.15, -0.1, -0.05, 0.0, 0.05, 0.1];
    let red: Vec<(f64, f64)> = xs.iter().map(|&x| (x, 0.0)).collect();
    let blue: Vec<(f64, f64)> = xs.iter().map(|&x| (x, 0.05)).collect();
    let t = task(&with_header(&format!(
        "{}{}\n[goal.clusters]\nepsilon = 0.02\n",
        cubes("red", 0, &red),
        cubes("blue", 10, &blue)
    )));
    // clustered: red on the left, blue on the right, each in a 2×3 block
    let block = |x0: f64| {
        (0..6)
            .map(move |k| (x0 + 0.03 * (k % 3) as f64, 0.03 * (k / 3) as f64))
            .collect::<Vec<_>>()
    };
    let mut clustered = block(-0.15);
    clustered.extend(block(0.08));
    // mixed: a checkerboard of the two classes
    let mixed: Vec<(f64, f64)> = (0..12)
        .map(|k| {
            (
                -0.09 + 0.03 * (k % 6) as f64 + if k < 6 { 0.0 } else { 0.015 },
                if (k % 2 == 0) == (k < 6) { 0.0 } else { 0.03 },
            )
        })
        .collect();
    let (hc, hm) = (
        t.goal.heuristic(&t, &state_at(&clustered)),
        t.goal.heuristic(&t, &state_at(&mixed)),
    );
    assert!(hc < hm, "clustered h = {hc} should be below mixed h = {hm}");
    assert!(t.goal.satisfied(&t, &state_at(&clustered)));
    assert!(!t.goal.satisfied(&t, &state_at(&mixed)));
    // the documented formula
    let c = match &t.goal.terms[0] {
        GoalTerm::Clusters(c) => c.clone(),
        _ => unreachable!(),
    };
    for pos in [&clustered, &mixed] {
        let cent = |cls: usize| {
            let v: Vec<Vec2> = (0..12)
                .filter(|i| i / 6 == cls)
                .map(|i| Vec2::new(pos[i].0, pos[i].1))
                .collect();
            v.iter().fold(Vec2::ZERO, |a, b| a + *b) / v.len() as f64
        };
        let mut h = 0.0;
        for i in 0..12 {
            h += (Vec2::new(pos[i].0, pos[i].1) - cent(i / 6)).norm2();
            for j in (i + 1)..12 {
                if i / 6 != j / 6 {
                    let d = Vec2::new(pos[i].0, pos[i].1).dist(Vec2::new(pos[j].0, pos[j].1));
                    h += c.lambda * (c.rho - d).max(0.0).powi(2);
                }
            }
        }
        h /= c.scale * c.scale;
        let got = t.goal.heuristic(&t, &state_at(pos));
        assert!((got - h).abs() <= 1e-9 * h, "formula {h}, heuristic {got}");
    }
    assert!(!t.goal.has_explicit_targets());
    assert!(t.goal.candidate_positions(0).is_empty());
}

// ---------------------------------------------------------------------------------------
// Any-mode (singulate corners) and poses.

#[test]
fn any_mode_accepts_any_region() {
    let goal = r#"
[[goal.regions]]
class = "blue"
circles = [{ center = [0.0, 0.0], radius = 0.02 }]

[[goal.regions]]
class = "red"
mode = "any"
polygons = [
    [[-0.20, 0.06], [-0.06, 0.06], [-0.06, 0.20], [-0.20, 0.20]],
    [[0.06, 0.06], [0.20, 0.06], [0.20, 0.20], [0.06, 0.20]],
    [[0.06, -0.20], [0.20, -0.20], [0.20, -0.06], [0.06, -0.06]],
    [[-0.20, -0.20], [-0.06, -0.20], [-0.06, -0.06], [-0.20, -0.06]],
]
"#;
    let t = task(&with_header(&format!(
        "{}{}{goal}",
        disks("red", 0, 4, 0.1),
        disks("blue", 10, 1, -0.1)
    )));
    // every red object in some corner (two share one), the target in the centre
    let s = state_at(&[
        (-0.1, 0.1),
        (0.1, -0.1),
        (0.15, -0.15),
        (-0.15, -0.1),
        (0.005, 0.0),
    ]);
    assert!(t.goal.satisfied(&t, &s));
    let r = t.goal.report(&t, &s);
    assert_eq!((r.heuristic, r.objects_at_goal()), (0.0, 5));
    // one red object between corners
    let mut s2 = s.clone();
    s2.poses[1] = Pose2::new(0.1, 0.0, 0.0);
    let r = t.goal.report(&t, &s2);
    assert!(
        !r.satisfied && r.at_goal == vec![true, false, true, true, true],
        "{r:?}"
    );
    // its heuristic is Eq. 11 to the nearest corner (either right corner: same distance)
    let rg = (0.14f64 * 0.14 / PI).sqrt();
    assert!(
        (r.heuristic - (0.03 * 0.03 + 0.13 * 0.13) / (rg * rg)).abs() < 1e-9,
        "{}",
        r.heuristic
    );
    // the target outside its circle
    let mut s3 = s.clone();
    s3.poses[4] = Pose2::new(0.05, 0.0, 0.0);
    let r = t.goal.report(&t, &s3);
    assert!(!r.satisfied && r.objects_at_goal() == 4);
    // candidate positions: the four corner centroids for red, the circle centre for blue
    let c = t.goal.candidate_positions(0);
    assert_eq!(c.len(), 4);
    assert!(
        c.iter()
            .any(|p| (p.x - 0.13).abs() < 1e-12 && (p.y + 0.13).abs() < 1e-12),
        "{c:?}"
    );
    assert_eq!(t.goal.candidate_positions(4), vec![Vec2::ZERO]);
}

#[test]
fn pose_goals_respect_symmetry() {
    let body = r#"
[[objects]]
id = 1
class = "red"
shape = { type = "box", size = [0.04, 0.04] }
pose = [-0.1, 0.0, 0.0]

[[objects]]
id = 2
class = "blue"
shape = { type = "box", size = [0.06, 0.03] }
pose = [0.1, 0.0, 0.0]

[[objects]]
id = 3
class = "green"
shape = { type = "polygon", points = [[0.0, 0.0], [0.04, 0.0], [0.0, 0.02]] }
pose = [0.0, 0.1, 0.0]

[[goal.poses]]
object = 1
pose = [0.0, 0.0, 0.2]

[[goal.poses]]
object = 2
pose = [0.1, 0.1, 0.2]

[[goal.poses]]
object = 3
pose = [-0.1, 0.1, 0.2]
"#;
    let t = task(&with_header(body));
    let at = |th: [f64; 3]| {
        let s = State::new(vec![
            Pose2::new(0.0, 0.0, th[0]),
            Pose2::new(0.1, 0.1, th[1]),
            Pose2::new(-0.1, 0.1, th[2]),
        ]);
        t.goal.report(&t, &s)
    };
    let (q, h) = (PI / 2.0, PI / 4.0);
    assert!(at([0.2, 0.2, 0.2]).satisfied);
    // the cube (symmetry 4) is at goal rotated by any multiple of 90°, not by 45°
    for k in -4..=4 {
        assert!(
            at([0.2 + k as f64 * q, 0.2, 0.2]).at_goal[0],
            "cube rotated by {k} × 90°"
        );
    }
    assert!(!at([0.2 + h, 0.2, 0.2]).at_goal[0]);
    // the rectangle (symmetry 2) at 180°, not at 90°
    assert!(at([0.2, 0.2 + PI, 0.2]).at_goal[1]);
    assert!(at([0.2, 0.2 - PI, 0.2]).at_goal[1]);
    assert!(!at([0.2, 0.2 + q, 0.2]).at_goal[1]);
    // the triangle (no symmetry) only at 0 (mod 2π)
    assert!(at([0.2, 0.2, 0.2 + 2.0 * PI]).at_goal[2]);
    assert!(!at([0.2, 0.2, 0.2 + PI]).at_goal[2]);
    assert!(!at([0.2, 0.2, 0.2 + q]).at_goal[2]);
    // within the default tolerances (0.01 m, 10°)
    let s = State::new(vec![
        Pose2::new(0.009, 0.0, 0.2 + 0.17),
        Pose2::new(0.1, 0.1, 0.2),
        Pose2::new(-0.1, 0.1, 0.2),
    ]);
    assert!(t.goal.satisfied(&t, &s));
    assert_eq!(t.goal.heuristic(&t, &s), 0.0);
    let s = State::new(vec![
        Pose2::new(0.011, 0.0, 0.2),
        Pose2::new(0.1, 0.1, 0.2),
        Pose2::new(-0.1, 0.1, 0.2),
    ]);
    assert!(!t.goal.satisfied(&t, &s));
    let s = State::new(vec![
        Pose2::new(0.0, 0.0, 0.2 + 0.18),
        Pose2::new(0.1, 0.1, 0.2),
        Pose2::new(-0.1, 0.1, 0.2),
    ]);
    assert!(!t.goal.satisfied(&t, &s));
    // h of a pose error: |Δp|²/tp² + Δθ²/tr² (symmetric Δθ)
    let s = State::new(vec![
        Pose2::new(0.02, 0.0, 0.2 + q + 0.3),
        Pose2::new(0.1, 0.1, 0.2),
        Pose2::new(-0.1, 0.1, 0.2),
    ]);
    let tr = 10f64.to_radians();
    let expect = (0.02f64 / 0.01).powi(2) + (0.3 / tr).powi(2);
    assert!((t.goal.heuristic(&t, &s) - expect).abs() < 1e-9 * expect);
}

// ---------------------------------------------------------------------------------------
// Helpers for g*: candidate positions and the heuristic restricted to one object.

#[test]
fn heuristic_involving_has_the_same_argmin_as_heuristic() {
    let goal = r#"
[[goal.regions]]
class = "red"
mode = "any"
circles = [{ center = [-0.1, 0.1], radius = 0.03 }, { center = [0.1, 0.12], radius = 0.05 }]

[[goal.regions]]
class = "blue"
mode = "assign"
circles = [{ center = [0.0, -0.1], radius = 0.02 }, { center = [0.08, -0.12], radius = 0.02 }, { center = [-0.12, -0.12], radius = 0.03 }]

[[goal.poses]]
object = 20
pose = [0.15, 0.0, 0.0]
position_tolerance = 0.02
"#;
    let t = task(&with_header(&format!(
        "{}{}{}{goal}",
        disks("red", 0, 3, 0.0),
        disks("blue", 10, 2, 0.05),
        disks("green", 20, 2, -0.05)
    )));
    let clusters = task(&with_header(&format!(
        "{}{}{}\n[goal.clusters]\nepsilon = 0.02\n",
        disks("red", 0, 3, 0.0),
        disks("blue", 10, 2, 0.05),
        disks("green", 20, 2, -0.05)
    )));
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let n = 41;
    for (t, explicit) in [(&t, true), (&clusters, false)] {
        let (lo, hi) = t.workspace.inner();
        for _ in 0..3 {
            let s = random_state(t, &mut rng);
            for i in 0..t.len() {
                let mut best_inv = (f64::INFINITY, 0);
                let mut best_h = (f64::INFINITY, 0);
                let mut hs = Vec::with_capacity(n * n);
                let mut scratch = s.clone();
                for k in 0..n * n {
                    let p = Vec2::new(
                        lo.x + (hi.x - lo.x) * (k % n) as f64 / (n - 1) as f64,
                        lo.y + (hi.y - lo.y) * (k / n) as f64 / (n - 1) as f64,
                    );
                    scratch.poses[i].x = p.x;
                    scratch.poses[i].y = p.y;
                    let hi_ = t.goal.heuristic_involving(t, &scratch, i);
                    let h = t.goal.heuristic(t, &scratch);
                    hs.push(h);
                    if hi_ < best_inv.0 {
                        best_inv = (hi_, k);
                    }
                    if h < best_h.0 {
                        best_h = (h, k);
                    }
                }
                // the same cell (or one of equal h)
                assert!(
                    hs[best_inv.1] <= best_h.0 + 1e-9 * best_h.0.max(1.0),
                    "object {i}: argmin differs ({} vs {})",
                    best_inv.1,
                    best_h.1
                );
                if !explicit {
                    continue;
                }
                let cands = t.goal.candidate_positions(i);
                let involved = t.goal.terms.iter().any(|g| g.involves(i));
                assert_eq!(cands.is_empty(), !involved, "object {i}");
                // for terms of its own (any-mode regions, poses) a candidate attains the minimum
                let own = matches!(i, 0..=2 | 5);
                if own && involved {
                    let at_cand = cands
                        .iter()
                        .map(|c| {
                            let mut s2 = s.clone();
                            s2.poses[i].x = c.x;
                            s2.poses[i].y = c.y;
                            t.goal.heuristic(t, &s2)
                        })
                        .fold(f64::INFINITY, f64::min);
                    assert!(
                        at_cand <= best_h.0 + 1e-12,
                        "object {i}: best candidate h = {at_cand}, grid minimum {}",
                        best_h.0
                    );
                }
            }
        }
    }
}

#[test]
fn attractors_point_at_the_goal() {
    let goal = "\n[[goal.regions]]\nclass = \"red\"\nmode = \"assign\"\ncircles = [{ center = [-0.1, 0.1], radius = 0.02 }, { center = [0.1, 0.1], radius = 0.02 }]\n";
    let t = task(&with_header(&format!(
        "{}{}{goal}",
        disks("red", 0, 2, 0.0),
        disks("blue", 10, 1, -0.1)
    )));
    let s = state_at(&[(0.09, 0.0), (-0.09, 0.0), (0.0, -0.1)]);
    assert_eq!(t.goal.attractor(&t, &s, 0), Some(Vec2::new(0.1, 0.1)));
    assert_eq!(t.goal.attractor(&t, &s, 1), Some(Vec2::new(-0.1, 0.1)));
    assert_eq!(t.goal.attractor(&t, &s, 2), None);
    assert!(t.goal.has_explicit_targets());
}

/// `report` agrees with `satisfied` and `heuristic`, and g(s) holds exactly when every object
/// is at its goal.
fn assert_report_consistent(t: &Task, samples: usize, seed: u64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    for _ in 0..samples {
        let s = random_state(t, &mut rng);
        let r = t.goal.report(t, &s);
        assert_eq!(r.satisfied, t.goal.satisfied(t, &s));
        assert_eq!(r.heuristic, t.goal.heuristic(t, &s));
        assert_eq!(r.at_goal.len(), t.len());
        assert_eq!(r.satisfied, r.at_goal.iter().all(|b| *b), "{r:?} at {s:?}");
    }
}

#[test]
fn reports_are_consistent_for_every_goal_kind() {
    // large regions so that random arrangements are often (partly) at goal
    let goal = r#"
[[goal.regions]]
class = "red"
mode = "assign"
circles = [{ center = [-0.1, 0.1], radius = 0.12 }, { center = [0.0, 0.1], radius = 0.12 }, { center = [0.1, 0.1], radius = 0.12 }]

[[goal.regions]]
class = "blue"
polygons = [[[-0.2, -0.2], [0.2, -0.2], [0.2, 0.0], [-0.2, 0.0]]]
"#;
    let t = task(&with_header(&format!(
        "{}{}{goal}",
        disks("red", 0, 2, 0.0),
        disks("blue", 10, 2, -0.05)
    )));
    assert_report_consistent(&t, 500, 1);
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let satisfied = (0..500)
        .filter(|_| t.goal.satisfied(&t, &random_state(&t, &mut rng)))
        .count();
    assert!(satisfied > 10 && satisfied < 490, "{satisfied}");
    // regions and clusters from the catalog
    for name in [
        "test/sort-4",
        "ocp/singulate-33",
        "ocp/separate-25",
        "ocp/sort-nogoal-L3-N20",
    ] {
        let t = Task::load(name, Some(0)).unwrap();
        assert_report_consistent(&t, 50, 3);
        let r = t.goal.report(&t, &t.initial);
        assert!(!r.satisfied, "{name} starts at its goal");
    }
}

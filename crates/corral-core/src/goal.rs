//! Goals and heuristics.
//!
//! A [`Goal`] is a conjunction of [`GoalTerm`]s; the goal criterion g(s) holds when every
//! term holds and the heuristic h(s) is the sum of the terms' heuristics. Each term has an
//! analytic gradient per object ([`PoseGrad`]), which OCP uses to activate objects (paper 002,
//! Eq. 5) and to aim Mode I motions.
//!
//! * [`RegionGroup`] — goal regions (paper 002 Eq. 10/11): each object of the group must lie
//!   in a region; [`RegionMode::Any`] accepts any region of the group (singulate's corners),
//!   [`RegionMode::Assign`] assigns interchangeable objects to distinct regions by minimum
//!   summed distance (Hungarian algorithm), recomputed for every arrangement.
//! * [`PoseTarget`] — an explicit goal pose with position/rotation tolerance and symmetry.
//! * [`ClusterGoal`] — class clusters without goal regions (Eq. 9): the convex hulls of the
//!   classes pairwise farther apart than ε_d. Heuristic: see [`ClusterGoal`].

use crate::assignment::{min_cost_assignment, perfect_matching_exists};
use crate::geometry::{convex_hull, hull_distance, polygon_contains, signed_area};
use crate::math::{symmetric_angle_diff, Pose2, Vec2};
use crate::scene::State;
use crate::task::Task;
use serde::{Deserialize, Serialize};

/// Gradient of h with respect to one object's pose.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct PoseGrad {
    /// ∂h/∂x.
    pub x: f64,
    /// ∂h/∂y.
    pub y: f64,
    /// ∂h/∂θ.
    pub theta: f64,
}

impl PoseGrad {
    /// |∇_{s^i} h|, the magnitude used by object activation.
    pub fn norm(&self) -> f64 {
        (self.x * self.x + self.y * self.y + self.theta * self.theta).sqrt()
    }
    /// Positional part.
    pub fn position(&self) -> Vec2 {
        Vec2::new(self.x, self.y)
    }
}

/// A goal region.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case")]
pub enum Region {
    /// A disk.
    Circle {
        /// Centre (m).
        center: Vec2,
        /// Radius (m).
        radius: f64,
    },
    /// A convex polygon (CCW).
    Polygon {
        /// Vertices (m).
        points: Vec<Vec2>,
    },
}

impl Region {
    /// Whether a position lies in the region.
    pub fn contains(&self, p: Vec2) -> bool {
        match self {
            Region::Circle { center, radius } => center.dist(p) <= *radius,
            Region::Polygon { points } => polygon_contains(points, p),
        }
    }
    /// Whether a position lies in the region at least `margin` from its boundary.
    pub fn contains_inset(&self, p: Vec2, margin: f64) -> bool {
        match self {
            Region::Circle { center, radius } => center.dist(p) <= radius - margin,
            Region::Polygon { points } => {
                polygon_contains(points, p)
                    && crate::geometry::polygon_boundary_distance(points, p) >= margin
            }
        }
    }
    /// Distance from `p` to the region (0 inside).
    pub fn distance(&self, p: Vec2) -> f64 {
        if self.contains(p) {
            return 0.0;
        }
        match self {
            Region::Circle { center, radius } => (p.dist(*center) - radius).max(0.0),
            Region::Polygon { points } => {
                let n = points.len();
                (0..n)
                    .map(|k| {
                        crate::geometry::point_segment_distance(p, points[k], points[(k + 1) % n])
                    })
                    .fold(f64::INFINITY, f64::min)
            }
        }
    }
    /// Centroid p^G.
    pub fn centroid(&self) -> Vec2 {
        match self {
            Region::Circle { center, .. } => *center,
            Region::Polygon { points } => polygon_centroid(points),
        }
    }
    /// Size r_G of Eq. 11: the radius, or for a polygon the radius of the disk of equal area.
    pub fn size(&self) -> f64 {
        match self {
            Region::Circle { radius, .. } => *radius,
            Region::Polygon { points } => (signed_area(points).abs() / std::f64::consts::PI).sqrt(),
        }
    }
}

fn polygon_centroid(v: &[Vec2]) -> Vec2 {
    let a = signed_area(v);
    if a.abs() < 1e-15 {
        let n = v.len().max(1) as f64;
        return v.iter().fold(Vec2::ZERO, |s, p| s + *p) / n;
    }
    let mut c = Vec2::ZERO;
    for k in 0..v.len() {
        let p = v[k];
        let q = v[(k + 1) % v.len()];
        let w = p.cross(q);
        c += (p + q) * w;
    }
    c / (6.0 * a)
}

/// How the objects of a [`RegionGroup`] relate to its regions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum RegionMode {
    /// Each object may be in any region of the group (regions may be shared).
    #[default]
    Any,
    /// Objects are interchangeable and each needs a distinct region; the assignment is the
    /// one of minimum summed object–region distance, recomputed per arrangement.
    Assign,
}

/// Objects that must lie in regions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RegionGroup {
    /// Object indices.
    pub objects: Vec<usize>,
    /// Candidate regions.
    pub regions: Vec<Region>,
    /// Any-of or assignment semantics.
    pub mode: RegionMode,
}

/// An explicit goal pose for one object.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PoseTarget {
    /// Object index.
    pub object: usize,
    /// Goal pose.
    pub pose: Pose2,
    /// Position tolerance (m).
    pub position_tolerance: f64,
    /// Rotation tolerance (rad).
    pub rotation_tolerance: f64,
    /// Rotational symmetry order used when comparing angles (1 none, 4 square, 0 any).
    pub symmetry: u32,
}

/// Class clusters without goal regions (paper 002 Eq. 9).
///
/// Criterion: the convex hulls CH_j of every class (covering the objects' footprints) are
/// pairwise farther apart than `epsilon`.
///
/// Heuristic, with p_i the object positions, c_k the centroid of class k, ℓ the mean object
/// size and d_ij = |p_i − p_j|:
///
/// h = ( Σ_i |p_i − c_{k(i)}|² + λ Σ_{i<j, k(i)≠k(j)} max(0, ρ − d_ij)² ) / ℓ²
///
/// The first sum is intra-class compactness, the second penalises objects of different
/// classes closer than ρ (inter-class separation). Its gradient is
/// ∂h/∂p_i = 2/ℓ² ( (p_i − c_{k(i)}) − λ Σ_{j: k(j)≠k(i)} max(0, ρ − d_ij) (p_i − p_j)/d_ij ),
/// where the centroid's own dependence on p_i cancels because Σ_{i∈k}(p_i − c_k) = 0.
/// The optimal cell g* of Soft-A* is found by search over the grid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClusterGoal {
    /// ε_d: required hull separation (m).
    pub epsilon: f64,
    /// ρ: separation below which objects of different classes repel (m).
    pub rho: f64,
    /// λ: weight of the separation term.
    pub lambda: f64,
    /// ℓ: length scale (mean object size, m).
    pub scale: f64,
}

/// One conjunct of a goal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum GoalTerm {
    /// Goal regions.
    Regions(RegionGroup),
    /// Explicit goal poses.
    Poses {
        /// Targets.
        targets: Vec<PoseTarget>,
    },
    /// Class clusters.
    Clusters(ClusterGoal),
}

/// The goal of a task: all terms must hold.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct Goal {
    /// Conjuncts.
    pub terms: Vec<GoalTerm>,
}

/// Per-object goal status used by metrics, rendering and the service.
#[derive(Debug, Clone, PartialEq)]
pub struct GoalReport {
    /// g(s).
    pub satisfied: bool,
    /// h(s).
    pub heuristic: f64,
    /// Whether each object individually meets its part of the goal.
    pub at_goal: Vec<bool>,
}

impl GoalReport {
    /// Number of objects at their goal.
    pub fn objects_at_goal(&self) -> usize {
        self.at_goal.iter().filter(|b| **b).count()
    }
}

impl Goal {
    /// g(s): whether the arrangement satisfies every term.
    pub fn satisfied(&self, task: &Task, s: &State) -> bool {
        self.terms.iter().all(|t| t.satisfied(task, s))
    }

    /// h(s).
    pub fn heuristic(&self, task: &Task, s: &State) -> f64 {
        self.terms.iter().map(|t| t.evaluate(task, s, None)).sum()
    }

    /// h(s) and its gradient per object (`grad` is resized to the object count).
    pub fn heuristic_and_gradient(&self, task: &Task, s: &State, grad: &mut Vec<PoseGrad>) -> f64 {
        grad.clear();
        grad.resize(s.len(), PoseGrad::default());
        self.terms
            .iter()
            .map(|t| t.evaluate(task, s, Some(grad)))
            .sum()
    }

    /// The part of h(s) that depends on object `i`'s pose (the sum of the terms that involve
    /// `i`). Minimising it over `i`'s position minimises h, at a fraction of the cost; the
    /// Soft-A* search for g* uses it.
    pub fn heuristic_involving(&self, task: &Task, s: &State, i: usize) -> f64 {
        self.terms
            .iter()
            .filter(|t| t.involves(i))
            .map(|t| t.evaluate(task, s, None))
            .sum()
    }

    /// Full report: criterion, heuristic and per-object status.
    pub fn report(&self, task: &Task, s: &State) -> GoalReport {
        let mut at_goal = vec![true; s.len()];
        for t in &self.terms {
            t.mark_at_goal(task, s, &mut at_goal);
        }
        GoalReport {
            satisfied: self.satisfied(task, s),
            heuristic: self.heuristic(task, s),
            at_goal,
        }
    }

    /// A point the goal draws object `i` toward in arrangement `s` (its assigned region's
    /// centre, its goal position or its class centroid); used to break ties between cells
    /// of equal heuristic value.
    pub fn attractor(&self, task: &Task, s: &State, i: usize) -> Option<Vec2> {
        self.terms.iter().find_map(|t| t.attractor(task, s, i))
    }

    /// Every explicit goal pose of the goal's `Poses` terms, in term order.
    pub fn pose_targets(&self) -> impl Iterator<Item = &PoseTarget> {
        self.terms.iter().flat_map(|t| match t {
            GoalTerm::Poses { targets } => targets.as_slice(),
            _ => &[],
        })
    }

    /// Analytic minimisers of the heuristic for object `i` alone (paper 002 Sec. V-D: "for
    /// simple-formed heuristic functions, analytically finding the optimal g* is easy"): the
    /// centroids of the regions `i` may occupy and `i`'s goal position. Empty for clusters,
    /// whose optimum is found by search over the grid.
    pub fn candidate_positions(&self, i: usize) -> Vec<Vec2> {
        let mut out = Vec::new();
        for t in &self.terms {
            match t {
                GoalTerm::Regions(g) if g.objects.contains(&i) => {
                    out.extend(g.regions.iter().map(|r| r.centroid()))
                }
                GoalTerm::Poses { targets } => out.extend(
                    targets
                        .iter()
                        .filter(|t| t.object == i)
                        .map(|t| t.pose.position()),
                ),
                _ => {}
            }
        }
        out
    }

    /// The goal regions object `i` may end in (empty when its goal has no regions).
    pub fn regions_for(&self, i: usize) -> Vec<&Region> {
        self.terms
            .iter()
            .filter_map(|t| match t {
                GoalTerm::Regions(g) if g.objects.contains(&i) => Some(g.regions.iter()),
                _ => None,
            })
            .flatten()
            .collect()
    }

    /// The goal made stricter by `margin` (m): regions shrunk (circles by `margin`, polygons
    /// scaled about their centroid by as much), pose tolerances reduced, cluster separation
    /// raised. Nothing shrinks below half its size. A robot that can only estimate poses plans
    /// and checks against the tightened goal so that the true arrangement meets the real one.
    pub fn tightened(&self, margin: f64) -> Goal {
        self.tightened_by(margin, 0.0)
    }

    /// [`Self::tightened`], with the rotation tolerances of pose targets also reduced, by
    /// `rotation_margin` (rad; not below half): a look at an object turned just inside its
    /// tolerance does not show the real one within it.
    pub fn tightened_by(&self, margin: f64, rotation_margin: f64) -> Goal {
        let m = margin.max(0.0);
        let mr = rotation_margin.max(0.0);
        let terms = self
            .terms
            .iter()
            .map(|t| match t {
                GoalTerm::Regions(g) => {
                    let regions = g
                        .regions
                        .iter()
                        .map(|r| match r {
                            Region::Circle { center, radius } => Region::Circle {
                                center: *center,
                                radius: (radius - m).max(radius / 2.0),
                            },
                            Region::Polygon { points } => {
                                let c = r.centroid();
                                let k = (1.0 - m / r.size().max(1e-9)).max(0.5);
                                Region::Polygon {
                                    points: points.iter().map(|p| c + (*p - c) * k).collect(),
                                }
                            }
                        })
                        .collect();
                    GoalTerm::Regions(RegionGroup {
                        objects: g.objects.clone(),
                        regions,
                        mode: g.mode,
                    })
                }
                GoalTerm::Poses { targets } => GoalTerm::Poses {
                    targets: targets
                        .iter()
                        .map(|t| PoseTarget {
                            position_tolerance: (t.position_tolerance - m)
                                .max(t.position_tolerance / 2.0),
                            rotation_tolerance: (t.rotation_tolerance - mr)
                                .max(t.rotation_tolerance / 2.0),
                            ..t.clone()
                        })
                        .collect(),
                },
                GoalTerm::Clusters(c) => GoalTerm::Clusters(ClusterGoal {
                    epsilon: c.epsilon + m,
                    ..c.clone()
                }),
            })
            .collect();
        Goal { terms }
    }

    /// Per object, how far it is from its goal (m): the distance from its position to its
    /// assigned region (0 inside; the nearest region for "any", the minimum summed-distance
    /// assignment for "assign"), or for a pose target the position error beyond its
    /// tolerance plus the rotation error beyond its tolerance times half the object's size.
    /// Objects without a goal get 0. `None` when the goal has cluster terms, which fix no
    /// place to measure from. This is the cost the distance-guided local search of ILS
    /// (\[22\] in paper 002) reduces.
    pub fn goal_distances(&self, task: &Task, s: &State) -> Option<Vec<f64>> {
        let mut d = vec![0.0; s.len()];
        for t in &self.terms {
            match t {
                GoalTerm::Clusters(_) => return None,
                GoalTerm::Regions(g) => {
                    let a = g.assign(s);
                    for (k, &i) in g.objects.iter().enumerate() {
                        d[i] += g.regions[a[k]].distance(s.position(i));
                    }
                }
                GoalTerm::Poses { targets } => {
                    for t in targets {
                        let (_, dp, dth) = pose_error(t, s);
                        let half = task.objects[t.object].shape.size() / 2.0;
                        d[t.object] += (dp.norm() - t.position_tolerance).max(0.0)
                            + (dth.abs() - t.rotation_tolerance).max(0.0) * half;
                    }
                }
            }
        }
        Some(d)
    }

    /// Whether the goal fixes where objects go (regions or poses) rather than only their
    /// relative arrangement (clusters).
    pub fn has_explicit_targets(&self) -> bool {
        self.terms
            .iter()
            .any(|t| !matches!(t, GoalTerm::Clusters(_)))
    }
}

/// Eq. 11 term for one object and region.
#[inline]
fn region_cost(p: Vec2, r: &Region) -> f64 {
    if r.contains(p) {
        0.0
    } else {
        let s = r.size();
        (p - r.centroid()).norm2() / (s * s)
    }
}

impl RegionGroup {
    /// Region index for each object: nearest (by Eq. 11 cost) for `Any`, the minimum
    /// summed-distance assignment for `Assign`.
    pub fn assign(&self, s: &State) -> Vec<usize> {
        match self.mode {
            RegionMode::Any => self
                .objects
                .iter()
                .map(|&i| {
                    let p = s.position(i);
                    let mut best = (f64::INFINITY, 0);
                    for (k, r) in self.regions.iter().enumerate() {
                        let c = region_cost(p, r);
                        if c < best.0 {
                            best = (c, k);
                        }
                    }
                    best.1
                })
                .collect(),
            RegionMode::Assign => {
                let (n, m) = (self.objects.len(), self.regions.len());
                let mut cost = Vec::with_capacity(n * m);
                for &i in &self.objects {
                    let p = s.position(i);
                    for r in &self.regions {
                        cost.push(p.dist(r.centroid()));
                    }
                }
                min_cost_assignment(&cost, n, m)
            }
        }
    }

    fn satisfied(&self, s: &State) -> bool {
        match self.mode {
            RegionMode::Any => self
                .objects
                .iter()
                .all(|&i| self.regions.iter().any(|r| r.contains(s.position(i)))),
            RegionMode::Assign => {
                let (n, m) = (self.objects.len(), self.regions.len());
                let mut allowed = Vec::with_capacity(n * m);
                for &i in &self.objects {
                    for r in &self.regions {
                        allowed.push(r.contains(s.position(i)));
                    }
                }
                perfect_matching_exists(&allowed, n, m)
            }
        }
    }
}

impl GoalTerm {
    /// Whether the term depends on object `i`.
    pub fn involves(&self, i: usize) -> bool {
        match self {
            GoalTerm::Regions(g) => g.objects.contains(&i),
            GoalTerm::Poses { targets } => targets.iter().any(|t| t.object == i),
            GoalTerm::Clusters(_) => true,
        }
    }

    /// Whether this term holds.
    pub fn satisfied(&self, task: &Task, s: &State) -> bool {
        match self {
            GoalTerm::Regions(g) => g.satisfied(s),
            GoalTerm::Poses { targets } => targets.iter().all(|t| pose_error(t, s).0),
            GoalTerm::Clusters(c) => cluster_separations(task, s, c.epsilon).iter().all(|b| *b),
        }
    }

    /// The term's heuristic value, adding its gradient into `grad` when given.
    pub fn evaluate(&self, task: &Task, s: &State, mut grad: Option<&mut Vec<PoseGrad>>) -> f64 {
        match self {
            GoalTerm::Regions(g) => {
                if g.mode == RegionMode::Assign && g.satisfied(s) {
                    return 0.0;
                }
                let a = g.assign(s);
                let mut h = 0.0;
                for (k, &i) in g.objects.iter().enumerate() {
                    let r = &g.regions[a[k]];
                    let p = s.position(i);
                    if r.contains(p) {
                        continue;
                    }
                    let sz = r.size();
                    let d = p - r.centroid();
                    h += d.norm2() / (sz * sz);
                    if let Some(gr) = grad.as_deref_mut() {
                        gr[i].x += 2.0 * d.x / (sz * sz);
                        gr[i].y += 2.0 * d.y / (sz * sz);
                    }
                }
                h
            }
            GoalTerm::Poses { targets } => {
                let mut h = 0.0;
                for t in targets {
                    let (ok, dp, dth) = pose_error(t, s);
                    if ok {
                        continue;
                    }
                    let tp = t.position_tolerance;
                    let tr = t.rotation_tolerance;
                    h += dp.norm2() / (tp * tp) + dth * dth / (tr * tr);
                    if let Some(gr) = grad.as_deref_mut() {
                        gr[t.object].x += 2.0 * dp.x / (tp * tp);
                        gr[t.object].y += 2.0 * dp.y / (tp * tp);
                        // dth = target − current (symmetric), so ∂/∂θ of dth² is −2·dth.
                        gr[t.object].theta += -2.0 * dth / (tr * tr);
                    }
                }
                h
            }
            GoalTerm::Clusters(c) => cluster_heuristic(task, s, c, grad),
        }
    }

    fn mark_at_goal(&self, task: &Task, s: &State, at_goal: &mut [bool]) {
        match self {
            GoalTerm::Regions(g) => {
                if g.mode == RegionMode::Assign && g.satisfied(s) {
                    return;
                }
                match g.mode {
                    RegionMode::Any => {
                        for &i in &g.objects {
                            if !g.regions.iter().any(|r| r.contains(s.position(i))) {
                                at_goal[i] = false;
                            }
                        }
                    }
                    RegionMode::Assign => {
                        let a = g.assign(s);
                        for (k, &i) in g.objects.iter().enumerate() {
                            if !g.regions[a[k]].contains(s.position(i)) {
                                at_goal[i] = false;
                            }
                        }
                    }
                }
            }
            GoalTerm::Poses { targets } => {
                for t in targets {
                    if !pose_error(t, s).0 {
                        at_goal[t.object] = false;
                    }
                }
            }
            GoalTerm::Clusters(c) => {
                let ok = cluster_separations(task, s, c.epsilon);
                for (i, o) in task.objects.iter().enumerate() {
                    if !ok[o.class.0 as usize] {
                        at_goal[i] = false;
                    }
                }
            }
        }
    }

    fn attractor(&self, task: &Task, s: &State, i: usize) -> Option<Vec2> {
        match self {
            GoalTerm::Regions(g) => {
                let k = g.objects.iter().position(|&j| j == i)?;
                let a = g.assign(s);
                Some(g.regions[a[k]].centroid())
            }
            GoalTerm::Poses { targets } => targets
                .iter()
                .find(|t| t.object == i)
                .map(|t| t.pose.position()),
            GoalTerm::Clusters(_) => {
                let class = task.objects[i].class;
                let (mut c, mut n) = (Vec2::ZERO, 0.0);
                for (j, o) in task.objects.iter().enumerate() {
                    if o.class == class && j != i {
                        c += s.position(j);
                        n += 1.0;
                    }
                }
                (n > 0.0).then(|| c / n)
            }
        }
    }
}

/// (within tolerance, goal − position, signed symmetric angle goal − current).
fn pose_error(t: &PoseTarget, s: &State) -> (bool, Vec2, f64) {
    let p = s.poses[t.object];
    let dp = p.position() - t.pose.position();
    let dth = symmetric_angle_diff(p.theta, t.pose.theta, t.symmetry);
    let ok = dp.norm() <= t.position_tolerance && dth.abs() <= t.rotation_tolerance;
    (ok, dp, dth)
}

/// For each class index, whether its hull is farther than `eps` from every other class's
/// hull (classes without objects count as separated).
pub fn cluster_separations(task: &Task, s: &State, eps: f64) -> Vec<bool> {
    let hulls = class_hulls(task, s);
    let n = hulls.len();
    let mut ok = vec![true; n];
    for a in 0..n {
        for b in (a + 1)..n {
            if hulls[a].is_empty() || hulls[b].is_empty() {
                continue;
            }
            if hull_distance(&hulls[a], &hulls[b]) <= eps {
                ok[a] = false;
                ok[b] = false;
            }
        }
    }
    ok
}

/// Convex hull CH_j(s) of each class's object footprints, indexed by class.
pub fn class_hulls(task: &Task, s: &State) -> Vec<Vec<Vec2>> {
    let mut pts: Vec<Vec<Vec2>> = vec![Vec::new(); task.classes.len()];
    for (i, o) in task.objects.iter().enumerate() {
        o.shape
            .hull_points(&s.poses[i], &mut pts[o.class.0 as usize]);
    }
    pts.iter().map(|p| convex_hull(p)).collect()
}

fn cluster_heuristic(
    task: &Task,
    s: &State,
    c: &ClusterGoal,
    mut grad: Option<&mut Vec<PoseGrad>>,
) -> f64 {
    let nc = task.classes.len();
    let mut cent = vec![Vec2::ZERO; nc];
    let mut cnt = vec![0.0; nc];
    for (i, o) in task.objects.iter().enumerate() {
        cent[o.class.0 as usize] += s.position(i);
        cnt[o.class.0 as usize] += 1.0;
    }
    for k in 0..nc {
        if cnt[k] > 0.0 {
            cent[k] = cent[k] / cnt[k];
        }
    }
    let l2 = c.scale * c.scale;
    let mut h = 0.0;
    for (i, o) in task.objects.iter().enumerate() {
        let d = s.position(i) - cent[o.class.0 as usize];
        h += d.norm2();
        if let Some(g) = grad.as_deref_mut() {
            g[i].x += 2.0 * d.x / l2;
            g[i].y += 2.0 * d.y / l2;
        }
    }
    let n = task.objects.len();
    for i in 0..n {
        let pi = s.position(i);
        for j in (i + 1)..n {
            if task.objects[i].class == task.objects[j].class {
                continue;
            }
            let dv = pi - s.position(j);
            let d = dv.norm();
            if d >= c.rho {
                continue;
            }
            let gap = c.rho - d;
            h += c.lambda * gap * gap;
            if let Some(g) = grad.as_deref_mut() {
                if d > 1e-12 {
                    let f = 2.0 * c.lambda * gap / (d * l2);
                    g[i].x -= f * dv.x;
                    g[i].y -= f * dv.y;
                    g[j].x += f * dv.x;
                    g[j].y += f * dv.y;
                }
            }
        }
    }
    h / l2
}

//! OCP, the object-centric sampling-based planner of paper 002 (Sec. V, Alg. 2–3).
//!
//! One call of [`OcpPlanner::solve`] is one planning cycle: grow a motion tree from the
//! observed arrangement with at most S_max nodes and depth D_max, and return the object
//! motions leading to the first node that satisfies the goal or, when none does, to the node
//! of least heuristic. [`crate::model_loop`] runs Alg. 1 around it.

use crate::params::OcpParams;
use crate::soft_astar::{Grid, GridParams};
use corral_core::goal::PoseGrad;
use corral_core::math::{wrap_angle, Pose2, Vec2};
use corral_core::plan::{MotionMode, ObjectMotion, Plan, PlanStep, PlannedStep};
use corral_core::planner::{
    invalid_start, Budget, Counters, PlanObserver, PlanOutcome, PlanStatus, Planner, Problem,
};
use corral_core::rng::{stream_with, Rng, Stream};
use corral_core::scene::State;
use corral_core::task::Task;
use corral_push::{first_push_feasible, PushParams};
use corral_sim::{ObjectCentricModel, RapierObjectModel};
use rand::Rng as _;
use std::f64::consts::{FRAC_PI_4, PI};
use std::time::Instant;

/// A node of the motion tree.
#[derive(Debug, Clone)]
pub struct Node {
    /// Arrangement n.s.
    pub state: State,
    /// Parent index (None for the root).
    pub parent: Option<usize>,
    /// The edge from the parent: (activated object index, trajectory).
    pub motion: Option<ObjectMotion>,
    /// Depth n.D.
    pub depth: usize,
    /// Number of children n.N_c.
    pub children: usize,
    /// h(n.s).
    pub h: f64,
    /// The set n.B of objects already expanded under Mode II from this node.
    pub mode2_done: Vec<bool>,
    /// Cached activation distribution (Eq. 5), as a cumulative sum.
    activation_cdf: Option<Vec<f64>>,
    /// Cached heuristic gradient.
    grad: Option<Vec<PoseGrad>>,
}

/// Node weight w(n) of Eq. 4.
#[inline]
pub fn node_weight(depth: usize, children: usize, d_max: usize) -> f64 {
    if depth < d_max {
        1.0 / (children as f64 + 1.0)
    } else {
        0.0
    }
}

/// Activation probabilities P(i) of Eq. 5: a mixture of Gaussians centred on the objects,
/// weighted by the stretched gradient magnitudes f(|∇_{s^i} h|) = |∇_{s^i} h|^k.
/// Falls back to uniform when every gradient vanishes.
pub fn activation_probabilities(
    positions: &[Vec2],
    grad: &[PoseGrad],
    k: f64,
    sigma: f64,
) -> Vec<f64> {
    let n = positions.len();
    let f: Vec<f64> = grad.iter().map(|g| g.norm().powf(k)).collect();
    let inv = 1.0 / (2.0 * sigma * sigma);
    let mut p = vec![0.0; n];
    for i in 0..n {
        let mut s = f[i];
        for j in 0..n {
            if j != i && f[j] > 0.0 {
                s += f[j] * (-(positions[i] - positions[j]).norm2() * inv).exp();
            }
        }
        p[i] = s;
    }
    let z: f64 = p.iter().sum();
    if !(z > 0.0 && z.is_finite()) {
        return vec![1.0 / n as f64; n];
    }
    p.iter_mut().for_each(|x| *x /= z);
    p
}

fn sample_cdf(cdf: &[f64], rng: &mut Rng) -> usize {
    let total = *cdf.last().unwrap_or(&0.0);
    let u = rng.random::<f64>() * total;
    cdf.partition_point(|&c| c <= u)
        .min(cdf.len().saturating_sub(1))
}

/// The OCP planner over an object-centric model `M` (Π on rapier2d by default).
pub struct OcpPlanner<M: ObjectCentricModel = RapierObjectModel> {
    /// Parameters.
    pub params: OcpParams,
    /// Push parameterisation used by FEASIBLE(u₀).
    pub push: PushParams,
    model: M,
    /// The most recent tree (kept for inspection and drawing).
    pub tree: Vec<Node>,
}

impl OcpPlanner<RapierObjectModel> {
    /// OCP for a task, with Π built from `params.physics`.
    pub fn new(task: &Task, params: OcpParams) -> Self {
        let mut physics = params.physics.clone();
        physics.validity_margin = physics
            .validity_margin
            .max(params.boundary_margin * task.object_scale());
        let model = RapierObjectModel::new(task, physics);
        Self::with_model(model, params)
    }
}

/// What one expansion produced.
enum Expansion {
    Node(usize),
    Failed,
}

impl<M: ObjectCentricModel> OcpPlanner<M> {
    /// OCP over a given model.
    pub fn with_model(model: M, params: OcpParams) -> Self {
        Self {
            params,
            push: PushParams::default(),
            model,
            tree: Vec::new(),
        }
    }

    /// The model.
    pub fn model(&self) -> &M {
        &self.model
    }

    fn new_node(
        &self,
        task: &Task,
        state: State,
        parent: Option<usize>,
        motion: Option<ObjectMotion>,
        depth: usize,
    ) -> Node {
        let h = task.goal.heuristic(task, &state);
        let n = state.len();
        Node {
            state,
            parent,
            motion,
            depth,
            children: 0,
            h,
            mode2_done: vec![false; n],
            activation_cdf: None,
            grad: None,
        }
    }

    /// SAMPLENODE (Sec. V-A): a node drawn with probability w(n)/Σw.
    fn sample_node(&self, weights: &[f64], total: f64, rng: &mut Rng) -> Option<usize> {
        corral_core::rng::weighted_index(weights, total, rng)
    }

    /// ACTIVATEOBJECT (Sec. V-B).
    fn activate(&mut self, task: &Task, node: usize, scale: f64, rng: &mut Rng) -> usize {
        let n = &mut self.tree[node];
        if n.activation_cdf.is_none() {
            let mut g = Vec::new();
            task.goal.heuristic_and_gradient(task, &n.state, &mut g);
            let pos: Vec<Vec2> = n.state.poses.iter().map(|p| p.position()).collect();
            let p = activation_probabilities(&pos, &g, self.params.k, self.params.sigma * scale);
            let mut acc = 0.0;
            n.activation_cdf = Some(
                p.iter()
                    .map(|x| {
                        acc += x;
                        acc
                    })
                    .collect(),
            );
            n.grad = Some(g);
        }
        sample_cdf(n.activation_cdf.as_deref().unwrap_or(&[]), rng)
    }

    /// Mode I (Sec. V-C 1): ε-greedy straight line with rotation.
    fn mode1(
        &self,
        task: &Task,
        s: &State,
        i: usize,
        grad: &PoseGrad,
        scale: f64,
        rng: &mut Rng,
    ) -> Vec<Pose2> {
        let p = &self.params;
        let g = grad.position();
        let gamma = if rng.random::<f64>() < p.epsilon || g.norm() < 1e-12 {
            rng.random_range(-PI..PI)
        } else {
            // descent direction −∇h (the paper writes the gradient; the motion must lower h)
            (-g).angle() + rng.random_range(-FRAC_PI_4..=FRAC_PI_4)
        };
        let len = if p.l_max > p.l_min {
            rng.random_range(p.l_min..=p.l_max)
        } else {
            p.l_min
        } * scale;
        let dth = if p.max_rotation > 0.0 {
            rng.random_range(-p.max_rotation..=p.max_rotation)
        } else {
            0.0
        };
        let start = s.poses[i];
        let dir = Vec2::from_angle(gamma);
        // keep the end point on the table (shortening the line, never turning it)
        let (lo, hi) = task.workspace.inner();
        let m = task.objects[i].shape.size() / 2.0;
        let mut t = len;
        for (c, d, a, b) in [
            (start.x, dir.x, lo.x + m, hi.x - m),
            (start.y, dir.y, lo.y + m, hi.y - m),
        ] {
            if d > 1e-12 {
                t = t.min(((b - c) / d).max(0.0));
            } else if d < -1e-12 {
                t = t.min(((a - c) / d).max(0.0));
            }
        }
        let end = start.position() + dir * t;
        vec![Pose2::from_parts(end, wrap_angle(start.theta + dth))]
    }

    /// Mode II (Sec. V-D): Soft-A* to the optimal cell g*.
    fn mode2(&self, task: &Task, s: &State, i: usize, scale: f64) -> Option<Vec<Pose2>> {
        let p = &self.params;
        let gp = GridParams {
            cell: p.grid * scale,
            c_min: p.c_min * scale,
            c_max: p.c_max * scale,
        };
        let grid = Grid::build(task, s, i, &gp);
        let mut scratch = s.clone();
        let theta = s.poses[i].theta;
        let attractor = task.goal.attractor(task, s, i);
        let extra = task.goal.candidate_positions(i);
        let value_at = |c: Vec2| {
            let d = s
                .poses
                .iter()
                .enumerate()
                .filter(|(j, _)| *j != i)
                .map(|(_, q)| c.dist(q.position()))
                .fold(f64::INFINITY, f64::min);
            crate::soft_astar::cell_value(d, gp.c_min, gp.c_max)
        };
        // Region goals: g* lies in one of i's regions whenever such a place is free (Eq. 11
        // is zero there and positive outside), so search the region centres and the cells
        // inside the regions first, and the whole grid only when they are all blocked.
        let regions = task.goal.regions_for(i);
        // (cells at least `region_inset` inside a region, so that placed objects do not sit on
        // a region's rim where execution errors and sensing noise put them outside)
        let inset = p.region_inset * scale;
        let inside = |c: Vec2| regions.iter().any(|r| r.contains_inset(c, inset));
        let mut h_at = |c: Vec2| {
            scratch.poses[i] = Pose2::from_parts(c, theta);
            task.goal.heuristic_involving(task, &scratch, i)
        };
        let target = if regions.is_empty() {
            None
        } else {
            grid.optimal_position(&mut h_at, &extra, value_at, attractor, Some(&inside))
        };
        let target = match target {
            Some(t) => t,
            None => grid.optimal_position(&mut h_at, &extra, value_at, attractor, None)?,
        };
        let start_cell = grid.cell_of(s.position(i));
        let goal_cell = grid.cell_of(target);
        if start_cell == goal_cell {
            // already in g*'s cell: move onto g* if that is a real move
            return (target.dist(s.position(i)) > 0.1 * gp.cell)
                .then(|| vec![Pose2::from_parts(target, theta)]);
        }
        let (path, _cost) = grid.soft_astar(start_cell, goal_cell)?;
        let mut wps = grid.waypoints(&path, theta);
        // end exactly on g* (the centre of the last cell when g* is a cell centre)
        if let Some(last) = wps.last_mut() {
            *last = Pose2::from_parts(target, theta);
        }
        (!wps.is_empty()).then_some(wps)
    }

    fn backtrace(&self, mut node: usize) -> Plan {
        let mut steps = Vec::new();
        while let Some(parent) = self.tree[node].parent {
            let n = &self.tree[node];
            if let Some(m) = &n.motion {
                steps.push(PlannedStep {
                    step: PlanStep::Motion(m.clone()),
                    predicted: Some(n.state.clone()),
                });
            }
            node = parent;
        }
        steps.reverse();
        Plan { steps }
    }

    /// EXPANDTREE (Alg. 3) from `node` with activated object `i`.
    fn expand(
        &mut self,
        task: &Task,
        node: usize,
        i: usize,
        scale: f64,
        rng: &mut Rng,
        c: &mut Counters,
    ) -> Expansion {
        let s = self.tree[node].state.clone();
        let use_mode2 = rng.random::<f64>() <= self.params.p_astar && self.params.p_astar > 0.0;
        let (waypoints, mode) = if !use_mode2 || self.tree[node].mode2_done[i] {
            if use_mode2 {
                c.mode2_repeats += 1;
            }
            c.mode1 += 1;
            let g = self.tree[node]
                .grad
                .as_ref()
                .map(|g| g[i])
                .unwrap_or_default();
            (
                self.mode1(task, &s, i, &g, scale, rng),
                MotionMode::StraightLine,
            )
        } else {
            c.mode2 += 1;
            let t = self.mode2(task, &s, i, scale);
            self.tree[node].mode2_done[i] = true;
            match t {
                Some(t) => (t, MotionMode::SoftAStar),
                None => {
                    c.astar_failures += 1;
                    return Expansion::Failed;
                }
            }
        };
        // FEASIBLE(u0): the pusher must fit at the start of the first push (lazy check)
        if first_push_feasible(task, &s, i, &waypoints[0], &self.push).is_err() {
            c.infeasible_pushes += 1;
            return Expansion::Failed;
        }
        let r = self.model.simulate(&s, i, &waypoints, None);
        c.rollouts += 1;
        c.sim_steps += r.steps as u64;
        if !r.valid() {
            c.invalid_rollouts += 1;
            return Expansion::Failed;
        }
        let motion = ObjectMotion {
            object: task.objects[i].id,
            waypoints,
            mode,
        };
        let depth = self.tree[node].depth + 1;
        let child = self.new_node(task, r.state, Some(node), Some(motion), depth);
        self.tree[node].children += 1;
        self.tree.push(child);
        c.nodes += 1;
        Expansion::Node(self.tree.len() - 1)
    }
}

impl<M: ObjectCentricModel> Planner for OcpPlanner<M> {
    fn name(&self) -> &'static str {
        "ocp"
    }

    fn solve(
        &mut self,
        problem: &Problem<'_>,
        budget: &Budget,
        observer: &mut dyn PlanObserver,
    ) -> PlanOutcome {
        let t0 = Instant::now();
        let task = problem.task;
        let mut c = Counters {
            cycles: 1,
            ..Counters::default()
        };
        let finish = |status, plan: Plan, h, c: Counters, msg: Option<String>| PlanOutcome {
            status,
            plan,
            heuristic: h,
            counters: c,
            planning_time_s: t0.elapsed().as_secs_f64(),
            message: msg,
        };
        self.tree.clear();
        // objects observed outside the workspace but on the table are tolerated: Π then
        // requires that no motion moves them further out (see corral-sim)
        if let Some(msg) = invalid_start(task, problem.start) {
            return finish(
                PlanStatus::InvalidStart,
                Plan::default(),
                f64::INFINITY,
                c,
                Some(msg),
            );
        }
        let root = self.new_node(task, problem.start.clone(), None, None, 0);
        let root_h = root.h;
        observer.node_added(None, 0, &root.state, root.h);
        self.tree.push(root);
        c.nodes = 1;
        if task.goal.satisfied(task, problem.start) {
            return finish(PlanStatus::Exact, Plan::default(), root_h, c, None);
        }
        let mut rng = stream_with(problem.seed, Stream::Planner, problem.cycle);
        let scale = task.object_scale();
        let d_max = self.params.d_max;
        let mut weights = vec![node_weight(0, 0, d_max)];
        let mut total: f64 = weights[0];
        let mut best = 0usize;
        let mut attempts = 0usize;
        let mut timed_out = false;
        while self.tree.len() < self.params.s_max {
            if budget.exhausted(&c) {
                timed_out = true;
                break;
            }
            if attempts >= self.params.max_attempts {
                break;
            }
            attempts += 1;
            c.expansions += 1;
            let Some(n) = self.sample_node(&weights, total, &mut rng) else {
                break;
            };
            let i = self.activate(task, n, scale, &mut rng);
            if let Expansion::Node(k) = self.expand(task, n, i, scale, &mut rng, &mut c) {
                // Eq. 4 weights change for the parent and the new node
                let old = weights[n];
                weights[n] = node_weight(self.tree[n].depth, self.tree[n].children, d_max);
                let wk = node_weight(self.tree[k].depth, 0, d_max);
                weights.push(wk);
                total += weights[n] - old + wk;
                let (state, h) = (&self.tree[k].state, self.tree[k].h);
                observer.node_added(Some(n), k, state, h);
                if h < self.tree[best].h {
                    best = k;
                }
                if task.goal.satisfied(task, &self.tree[k].state) {
                    let plan = self.backtrace(k);
                    observer.solution_found(&plan, h);
                    return finish(PlanStatus::Exact, plan, h, c, None);
                }
            }
        }
        let plan = self.backtrace(best);
        let h = self.tree[best].h;
        observer.solution_found(&plan, h);
        if budget.aborted() {
            return finish(PlanStatus::Aborted, plan, h, c, Some("aborted".into()));
        }
        if timed_out {
            return finish(
                PlanStatus::Timeout,
                plan,
                h,
                c,
                Some("budget exhausted before the tree was full".into()),
            );
        }
        if self.tree.len() == 1 {
            let msg = format!("no valid motion in {attempts} expansion attempts (all pushes infeasible or all outcomes invalid)");
            return finish(PlanStatus::Infeasible, plan, h, c, Some(msg));
        }
        finish(PlanStatus::Approximate, plan, h, c, None)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use corral_core::goal::PoseGrad;
    use rand::SeedableRng;

    #[test]
    fn eq4_weights() {
        assert_eq!(node_weight(0, 0, 3), 1.0);
        assert_eq!(node_weight(1, 3, 3), 0.25);
        assert_eq!(node_weight(3, 0, 3), 0.0);
    }

    #[test]
    fn node_sampling_follows_weights() {
        let task = Task::load("test/sort-4", Some(0)).unwrap();
        let planner = OcpPlanner::new(&task, OcpParams::default());
        let weights = [1.0, 0.5, 0.0, 0.25];
        let total: f64 = weights.iter().sum();
        let mut rng = Rng::seed_from_u64(1);
        let mut hist = [0usize; 4];
        let n = 40_000;
        for _ in 0..n {
            hist[planner.sample_node(&weights, total, &mut rng).unwrap()] += 1;
        }
        assert_eq!(
            hist[2], 0,
            "zero-weight nodes (depth D_max) are never sampled"
        );
        for k in [0, 1, 3] {
            let f = hist[k] as f64 / n as f64;
            assert!((f - weights[k] / total).abs() < 0.01, "node {k}: {f}");
        }
    }

    #[test]
    fn activation_mixture_lifts_neighbours_of_a_stuck_object() {
        // Fig. 5: object 2 has a large gradient, its neighbours 1 and 3 none, object 0 is far.
        let pos = [
            Vec2::new(-1.0, 0.0),
            Vec2::new(0.0, 0.05),
            Vec2::new(0.0, 0.0),
            Vec2::new(0.05, 0.0),
        ];
        let g = [
            PoseGrad::default(),
            PoseGrad::default(),
            PoseGrad {
                x: 2.0,
                y: 0.0,
                theta: 0.0,
            },
            PoseGrad::default(),
        ];
        let p = activation_probabilities(&pos, &g, 2.0, 0.05);
        assert!((p.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        assert!(p[2] > p[1] && p[1] > 0.2 && p[3] > 0.2, "{p:?}");
        assert!(p[0] < 1e-6);
        // Eq. 5b exactly: P(1) ∝ 0 + f(2)·exp(−d²/2σ²)
        let f2 = 4.0;
        let expect1 = f2 * (-(0.05f64 * 0.05) / (2.0 * 0.05 * 0.05)).exp();
        assert!((p[1] / p[2] - expect1 / f2).abs() < 1e-12);
        // stretching with larger k sharpens the preference
        let g2 = [
            PoseGrad {
                x: 1.0,
                ..Default::default()
            },
            PoseGrad {
                x: 2.0,
                ..Default::default()
            },
        ];
        let far = [Vec2::new(0.0, 0.0), Vec2::new(10.0, 0.0)];
        let pk1 = activation_probabilities(&far, &g2, 1.0, 0.05);
        let pk3 = activation_probabilities(&far, &g2, 3.0, 0.05);
        assert!(pk3[1] > pk1[1]);
        // all-zero gradients: uniform
        let pu = activation_probabilities(&far, &[PoseGrad::default(); 2], 2.0, 0.05);
        assert_eq!(pu, vec![0.5, 0.5]);
    }

    #[test]
    fn mode1_descends_and_stays_on_table() {
        let task = Task::load("test/sort-4", Some(0)).unwrap();
        let params = OcpParams {
            epsilon: 0.0,
            ..OcpParams::default()
        };
        let planner = OcpPlanner::new(&task, params);
        let s = &task.initial;
        let mut g = Vec::new();
        task.goal.heuristic_and_gradient(&task, s, &mut g);
        let mut rng = Rng::seed_from_u64(3);
        for (i, gi) in g.iter().enumerate() {
            for _ in 0..50 {
                let w = planner.mode1(&task, s, i, gi, task.object_scale(), &mut rng);
                let d = w[0].position() - s.position(i);
                assert!(task.workspace.contains(w[0].position()));
                if d.norm() > 1e-9 && gi.position().norm() > 0.0 {
                    // within ±π/4 of −∇h
                    let cos = d.normalized().dot(-gi.position().normalized());
                    assert!(cos >= (FRAC_PI_4).cos() - 1e-9, "cos {cos}");
                }
            }
        }
    }

    #[test]
    fn mode2_reaches_the_goal_region() {
        let task = Task::load("test/sort-4", Some(0)).unwrap();
        let planner = OcpPlanner::new(&task, OcpParams::default());
        let s = &task.initial;
        for i in 0..s.len() {
            let report = task.goal.report(&task, s);
            if report.at_goal[i] {
                continue;
            }
            if let Some(w) = planner.mode2(&task, s, i, task.object_scale()) {
                let mut moved = s.clone();
                moved.poses[i] = *w.last().unwrap();
                assert!(
                    task.goal.report(&task, &moved).at_goal[i],
                    "object {i} should end inside its region"
                );
            }
        }
    }
}

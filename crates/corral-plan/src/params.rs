//! Planner parameters as plain structs with `Default`, settable by name
//! (`--param name=value`) and self-describing for docs and benchmark records.

use corral_core::planner::{ParamError, ParamInfo};
use corral_sim::PhysicsParams;
use serde::{Deserialize, Serialize};

/// Parses and range-checks one value.
fn parse_in<T: std::str::FromStr + PartialOrd + Copy + std::fmt::Display>(
    name: &str,
    value: &str,
    lo: T,
    hi: T,
) -> Result<T, ParamError> {
    let v: T = value.parse().map_err(|_| ParamError::BadValue {
        name: name.to_string(),
        value: value.to_string(),
        reason: "not a number".to_string(),
    })?;
    // NaN fails both comparisons and is rejected here as well
    if !(v >= lo && v <= hi) {
        return Err(ParamError::BadValue {
            name: name.to_string(),
            value: value.to_string(),
            reason: format!("must lie in [{lo}, {hi}]"),
        });
    }
    Ok(v)
}

/// Defines a parameter struct with `Default`, `describe()` and `set()`, from one table.
macro_rules! define_params {
    (
        $(#[$meta:meta])* $name:ident, $planner:literal {
            $( $(#[$fmeta:meta])* $field:ident : $ty:ty = $default:expr, [$lo:expr, $hi:expr], $unit:literal, $doc:literal, $source:literal; )*
        }
        $( physics: $phys:ident )?
    ) => {
        $(#[$meta])*
        #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
        pub struct $name {
            $( $(#[$fmeta])* pub $field: $ty, )*
            $(
            /// Physics model parameters (`physics.*`).
            pub $phys: PhysicsParams,
            )?
        }

        impl Default for $name {
            fn default() -> Self {
                Self { $( $field: $default, )* $( $phys: PhysicsParams::default(), )? }
            }
        }

        impl $name {
            /// Every parameter with its default, unit, range, meaning and source.
            pub fn describe() -> Vec<ParamInfo> {
                let d = Self::default();
                #[allow(unused_mut)]
                let mut v = vec![ $( ParamInfo {
                    name: stringify!($field),
                    default: d.$field.to_string(),
                    unit: $unit,
                    range: concat!("[", stringify!($lo), ", ", stringify!($hi), "]"),
                    doc: $doc,
                    source: $source,
                }, )* ];
                $( v.extend(physics_describe(&d.$phys)); )?
                v
            }

            /// Sets a parameter from text.
            pub fn set(&mut self, name: &str, value: &str) -> Result<(), ParamError> {
                let backup = self.clone();
                match name {
                    $( stringify!($field) => { self.$field = parse_in::<$ty>(name, value, $lo, $hi)?; } )*
                    other => {
                        let _ = other;
                        $( if let Some(p) = other.strip_prefix("physics.") {
                            return physics_set(&mut self.$phys, p, value);
                        } )?
                        return Err(ParamError::Unknown {
                            planner: $planner.to_string(),
                            name: name.to_string(),
                            known: Self::describe().iter().map(|p| p.name.to_string()).collect(),
                        });
                    }
                }
                self.check().inspect_err(|_| *self = backup)
            }

            /// Current values as `(name, value)` pairs, for records.
            pub fn values(&self) -> Vec<(String, String)> {
                #[allow(unused_mut)]
                let mut v = vec![ $( (stringify!($field).to_string(), self.$field.to_string()), )* ];
                $( v.extend(physics_values(&self.$phys)); )?
                v
            }
        }
    };
}

define_params! {
    /// Parameters of OCP (paper 002). Lengths marked "× object size" are multiples of the
    /// task's mean object size, so one set of defaults works from 2.5 cm to 7 cm objects.
    OcpParams, "ocp" {
        /// S_max: maximum motion-tree size (nodes).
        s_max: usize = 60, [2, 100000], "nodes", "S_max, maximum number of tree nodes per planning cycle (Alg. 2)", "paper 002 Sec. VII-B studies 20–500; chosen 60: in closed loop over 12 seeds sort-goals-24 and separate-25 need as few motions as with 100 (75 vs 75, 48 vs 44) at 35–45 % less planning time; singulate-33 needs more (95 vs 75)";
        /// D_max: maximum tree depth = motions per planning cycle.
        d_max: usize = 4, [1, 1000], "motions", "D_max, planning horizon: maximum depth of the tree and motions per cycle (Eq. 3b, Eq. 4)", "chosen 4: short enough that Γ's deviations stay small before replanning, long enough to clear a path then place an object (paper leaves it open)";
        /// p_A*: probability of Mode II.
        p_astar: f64 = 0.5, [0.0, 1.0], "probability", "p_A*, probability of a Mode II (Soft-A*) expansion (Alg. 3)", "paper 002 Fig. 9 studies 0–1; chosen 0.5";
        /// ε of the ε-greedy Mode I.
        epsilon: f64 = 0.2, [0.0, 1.0], "probability", "ε, probability that Mode I picks a uniformly random direction instead of the descent direction (Sec. V-C)", "chosen 0.2 (paper leaves it open)";
        /// k of the stretching function f(x) = x^k.
        k: f64 = 2.0, [1.0, 10.0], "-", "k > 1, exponent of the stretching function f(x) = x^k in the activation mixture (Eq. 5)", "chosen 2 (paper: k > 1)";
        /// σ of the activation Gaussians.
        sigma: f64 = 0.75, [0.01, 100.0], "× object size", "σ of the Gaussian mixture for object activation (Eq. 5b)", "chosen 0.75 object sizes: a touching neighbour gets weight e^{-0.89} ≈ 0.41, one two sizes away e^{-3.6} ≈ 0.03; in Π over 8 seeds it needs 24 % fewer motions on singulate-33 and 8–22 % fewer on sort-goals-24 and separate-25 than σ = 1.5 (sweep of 0.5–1.5)";
        /// l_min of Mode I.
        l_min: f64 = 1.0, [0.0, 100.0], "× object size", "l_min, shortest Mode I straight line (Sec. V-C)", "chosen 1 object size (paper: chosen by workspace and problem scale)";
        /// l_max of Mode I.
        l_max: f64 = 2.0, [0.0, 100.0], "× object size", "l_max, longest Mode I straight line (Sec. V-C)", "chosen 2 object sizes: in closed loop over 12 seeds singulate-33 needs 11 % fewer motions and 29 % less planning than with 3, sort-goals-24 and separate-25 are unchanged or better";
        /// Largest |Δθ| of Mode I.
        max_rotation: f64 = std::f64::consts::PI, [0.0, std::f64::consts::PI], "rad", "bound of the Mode I rotation Δθ ∈ [−max, max] (Sec. V-C)", "paper 002 Sec. V-C: Δθ ∈ [−π, π]";
        /// Δ: Soft-A* cell size.
        grid: f64 = 1.0, [0.1, 20.0], "× object size", "Δ, Soft-A* grid cell size (Sec. V-D)", "paper 002 Sec. V-D: a cell similar to the object size works well";
        /// C_min of Eq. 6a.
        c_min: f64 = 0.75, [0.0, 20.0], "× object size", "C_min, distance to the nearest other object below which a cell is unacceptable (Eq. 6a)", "chosen 0.75: centres closer than ¾ of a side always overlap for cubes";
        /// C_max of Eq. 6a.
        c_max: f64 = 1.5, [0.0, 40.0], "× object size", "C_max, distance above which a cell is free (Eq. 6a)", "chosen 1.5: beyond the diagonal (≈1.41) two cubes cannot touch";
        /// Inset of the cells searched for g* inside goal regions.
        region_inset: f64 = 0.25, [0.0, 10.0], "× object size", "Mode II searches g* first among the region centres and the cells at least this far inside a goal region", "chosen 0.25 (1 cm for 4 cm cubes): an object placed on a region's rim would leave it at the first execution error";
        /// Planning margin to the workspace boundary.
        boundary_margin: f64 = 0.0, [0.0, 10.0], "× object size", "objects that start a motion at least this far inside the workspace must stay so in Π (others must stay inside, Eq. 3e); 0 is Eq. 3e exactly", "paper 002 Eq. 3e (0); a margin of 0.25 made singulate-33 need 70 % more planning time in closed loop with no gain in success once the boundary monitor runs after every push";
        /// Cap on expansion attempts per cycle.
        max_attempts: usize = 2000, [1, 100000000], "attempts", "expansion attempts per cycle before giving up on filling the tree (Alg. 2 loops until S_max nodes)", "chosen 20 × S_max so a cycle whose expansions are all infeasible still ends without the budget";
    }
    physics: physics
}

define_params! {
    /// Parameters of ILS, the iterated local search over robot pushes of Huang, Jia and
    /// Mason (\[22\] in paper 002). Lengths marked "× object size" are multiples of the task's
    /// mean object size.
    IlsParams, "ils" {
        /// Pushes sampled per local-search step.
        candidates: usize = 12, [1, 10000], "pushes", "pushes sampled and simulated per local-search step; the one that lowers the summed object–goal distance most is kept", "chosen 12, not tuned: [22] samples several pushes per object and keeps the best";
        /// Pushes per planning cycle.
        horizon: usize = 4, [1, 100000], "pushes", "longest push sequence planned per cycle (closed loop replans after executing it)", "chosen 4, as OCP's D_max: short enough that Γ's deviations stay small";
        /// Perturbation rounds per cycle.
        perturbations: usize = 4, [0, 100000], "rounds", "iterated-local-search rounds per cycle: cut the best sequence at a random point, apply random pushes, descend again, keep the result if it is better", "chosen 4";
        /// Random pushes per perturbation.
        kick: usize = 2, [1, 100], "pushes", "random pushes applied by one perturbation", "chosen 2: one push is often undone by the next descent";
        /// Standard deviation of the push direction around the object-to-goal direction.
        direction_sigma: f64 = 0.35, [0.0, 3.2], "rad", "σ of the push direction around the direction from the object to its goal", "chosen 0.35 rad (20°)";
        /// Standard deviation of the lateral contact offset.
        offset_sigma: f64 = 0.2, [0.0, 2.0], "× object size", "σ of the pusher's lateral offset from the line through the object's centre", "chosen 0.2: off-centre pushes turn the object, which the goal distance does not reward";
        /// Longest push.
        max_push: f64 = 2.5, [0.05, 100.0], "× object size", "longest push path, measured from first contact", "chosen 2.5: long enough to cross a 40 cm table in a few pushes, short enough for the model to stay accurate";
        /// Overshoot beyond the goal.
        overshoot: f64 = 0.25, [0.0, 10.0], "× object size", "how far past the object's distance to its goal target a push aims", "chosen 0.25, to land inside rather than on the edge of a region";
        /// Smallest improvement a step must make.
        min_improvement: f64 = 0.001, [0.0, 1.0], "m", "a local-search step is taken only if it lowers the summed distance by this much", "chosen 1 mm: below Γ's observation noise";
        /// Clearance between pusher and object at the push start.
        clearance: f64 = 0.004, [0.0, 0.1], "m", "gap between the pusher and the object's bounding circle where the push starts", "chosen 4 mm: the pusher lowers clear of the object under 2 mm observation noise";
    }
    physics: physics
}

define_params! {
    /// Parameters of kdRRF, the kinodynamic rapidly-exploring random forest of Ren et al.
    /// (\[26\] in paper 002) with the dynamic planning horizon of \[25\]. Lengths marked
    /// "× object size" are multiples of the task's mean object size.
    KdrrfParams, "kdrrf" {
        /// Trees in the forest.
        trees: usize = 4, [1, 64], "trees", "most trees grown concurrently per cycle: one per class with off-goal objects (largest share first), plus one over all off-goal objects", "chosen 4: the sorting tasks have 2–4 classes";
        /// Controls propagated per expansion.
        controls: usize = 4, [1, 1000], "controls", "random robot controls simulated per expansion; the outcome closest to the sampled target is kept (kinodynamic RRT's best-of-M)", "chosen 4";
        /// Probability of a goal-directed expansion.
        goal_bias: f64 = 0.5, [0.0, 1.0], "probability", "probability that an expansion extends the tree's best node toward an object's goal instead of toward a uniform sample", "chosen 0.5: progress-guided, as [26] grows toward the goal";
        /// Progress that ends a cycle.
        progress: f64 = 0.03, [0.0, 1.0], "fraction of h", "a cycle ends at the first node that lowers the heuristic by this fraction of its value at the root; its path is executed", "chosen 0.03: [25] executes as soon as the plan makes progress";
        /// Nodes added per cycle before the best is returned.
        cycle_nodes: usize = 48, [1, 1000000], "nodes", "nodes added to the forest per cycle before it returns the path to the best node found", "chosen 48 (12 per tree)";
        /// Initial planning horizon.
        horizon: usize = 2, [1, 1000], "pushes", "initial dynamic planning horizon: deepest node (pushes from the root) the forest may grow", "chosen 2";
        /// Largest planning horizon.
        horizon_max: usize = 5, [1, 1000], "pushes", "the dynamic horizon grows up to this many pushes when the search stalls or predictions hold", "chosen 5";
        /// Prediction error that shrinks the horizon.
        deviation_tolerance: f64 = 0.01, [0.0, 1.0], "m", "the horizon shrinks by one when an object ends farther than this from where the last plan predicted", "chosen 1 cm: several times Γ's observation noise";
        /// Shortest push.
        min_push: f64 = 0.25, [0.0, 100.0], "× object size", "shortest sampled push, measured from first contact (speed × duration at Γ's push speed)", "chosen 0.25";
        /// Longest push.
        max_push: f64 = 2.0, [0.0, 100.0], "× object size", "longest sampled push, measured from first contact", "chosen 2, as OCP's l_max";
        /// Range of the lateral contact offset.
        offset_range: f64 = 0.4, [0.0, 2.0], "× object size", "the pusher's lateral offset from the line through the object's centre is uniform in ±this", "chosen 0.4: off-centre pushes turn the object";
        /// Clearance between pusher and object at the push start.
        clearance: f64 = 0.004, [0.0, 0.1], "m", "gap between the pusher and the object's bounding circle where the push starts", "as ILS: 4 mm clears 2 mm observation noise";
        /// Steps back when the pusher cannot be lowered behind the object.
        approach_steps: usize = 4, [0, 100], "steps", "where the pusher's footprint overlaps something right behind the object, the start moves back along the push line by half an object size at a time, at most this often (the push then moves the neighbours in the way first)", "chosen 4 (up to two object sizes): an object enclosed by others can still be pushed out";
    }
    physics: physics
}

define_params! {
    /// Parameters of MCTS, the UCT search over robot pushes of Song et al. (\[20\] in
    /// paper 002), with a hand-written rollout policy. Lengths marked "× object size" are
    /// multiples of the task's mean object size.
    MctsParams, "mcts" {
        /// Search iterations per action.
        iterations: usize = 48, [1, 1000000], "iterations", "UCT iterations (selection, expansion, rollout, backup) per executed action", "chosen 48: [20] spends 2.16 s per action on 8 threads; 48 iterations of 1 + rollout_depth pushes keep corral near 0.1–0.3 s on one";
        /// Pushes per rollout.
        rollout_depth: usize = 3, [0, 1000], "pushes", "rollout-policy pushes simulated from a new node", "chosen 3";
        /// UCB1 exploration constant.
        exploration: f64 = 0.5, [0.0, 100.0], "-", "c of UCB1, Q/N + c·√(ln N_parent / N), for rewards in [−1, 1]", "chosen 0.5";
        /// Discount per rollout push.
        discount: f64 = 0.95, [0.0, 1.0], "-", "γ: a rollout's reward is γ^depth · R(s), so fewer pushes to the same arrangement score higher", "chosen 0.95";
        /// Progressive-widening factor.
        widen_c: f64 = 2.0, [0.1, 1000.0], "children", "a node visited N times may have ⌈widen_c · N^widen_alpha⌉ children", "chosen 2";
        /// Progressive-widening exponent.
        widen_alpha: f64 = 0.5, [0.0, 1.0], "-", "exponent of progressive widening", "chosen 0.5";
        /// Most children per node.
        max_children: usize = 10, [1, 10000], "children", "upper bound on a node's children", "chosen 10";
        /// Redraws of an invalid expansion.
        expansion_tries: usize = 3, [1, 100], "pushes", "policy pushes drawn until one is valid when a node grows a child", "chosen 3";
        /// Candidate pushes the policy scores geometrically.
        policy_candidates: usize = 4, [1, 1000], "pushes", "noisy pushes the hand-written policy draws for its object; it keeps the one whose swept band disturbs the fewest objects it should leave alone (geometry only)", "chosen 4";
        /// Noise of rollout pushes relative to expansions.
        rollout_noise: f64 = 0.5, [0.0, 10.0], "×", "the rollout policy's direction and offset noise as a fraction of the expansion policy's", "chosen 0.5: rollouts estimate the value of a good continuation, expansions explore";
        /// σ of the policy's push direction.
        direction_sigma: f64 = 0.4, [0.0, 3.2], "rad", "σ of the policy's push direction around the direction from the object to its goal or class centroid", "chosen 0.4 rad (23°)";
        /// σ of the policy's contact offset.
        offset_sigma: f64 = 0.25, [0.0, 2.0], "× object size", "σ of the policy's lateral contact offset", "chosen 0.25";
        /// Longest push.
        max_push: f64 = 3.0, [0.05, 100.0], "× object size", "longest policy push, measured from first contact", "chosen 3";
        /// Overshoot beyond an explicit goal.
        overshoot: f64 = 0.0, [0.0, 10.0], "× object size", "how far past an explicit goal target a policy push aims", "chosen 0: over 6 trials each, singulate-33 succeeded 6 times with 0 and twice with 0.25 (the target's 2 cm circle is smaller than the overshoot)";
        /// Steps back when the pusher cannot be lowered behind the object.
        approach_steps: usize = 4, [0, 100], "steps", "where the pusher's footprint overlaps something right behind the object, the start moves back along the push line by half an object size at a time, at most this often", "chosen 4 (up to two object sizes), for the 6.6 cm three-finger pusher among neighbours";
        /// Stand-off from the class centroid for cluster goals.
        cluster_standoff: f64 = 1.0, [0.0, 10.0], "× object size", "for sorting without goal regions a policy push stops this short of the rest of its class's centroid", "chosen 1: the object joins the cluster instead of scattering it";
        /// Clearance between pusher and object at the push start.
        clearance: f64 = 0.004, [0.0, 0.1], "m", "gap between the pusher and the object's bounding circle where the push starts", "as ILS: 4 mm";
        /// Stopping rule: untouched actions.
        stall_actions: usize = 15, [1, 1000000], "actions", "the planner gives up when no object was touched in this many consecutive executed actions", "paper 002 Sec. VII-C, after [20]: 15";
        /// Displacement that counts as touched.
        touch_tolerance: f64 = 0.003, [0.0, 1.0], "m", "an action touched an object when some object's observed position changed by more than this", "chosen 3 mm: above Γ's filtered observation noise";
        /// Stopping rule: reward window.
        reward_window: usize = 15, [0, 1000000], "actions", "window of the reward stopping rule (0 turns the rule off)", "not given by [20] or paper 002; chosen 15, the touch rule's window";
        /// Stopping rule: relative reward change.
        reward_threshold: f64 = 0.01, [0.0, 1.0], "fraction", "the planner gives up when the observed reward improved by less than this fraction over the last reward_window actions", "paper 002 Sec. VII-C: \"smaller than a threshold\"; chosen 1 %";
    }
    physics: physics
}

fn physics_describe(p: &PhysicsParams) -> Vec<ParamInfo> {
    vec![
        ParamInfo { name: "physics.dt", default: p.dt.to_string(), unit: "s", range: "(0, 0.1]", doc: "integration step of Π", source: "chosen 1/30 s: with 0.25 m/s drive, pushed cubes land 5.5 mm (mean) from a 1/120 s, 5 cm/s reference, at 2.5× the speed of 1/60 s (example model_accuracy)" },
        ParamInfo { name: "physics.drive_speed", default: p.drive_speed.to_string(), unit: "m/s", range: "(0, 10]", doc: "speed of the activated object along its waypoints in Π", source: "chosen 0.25 m/s with dt = 1/30 s (5–8 mm per step, below a fifth of a 4 cm cube; see physics.dt)" },
        ParamInfo { name: "physics.drive_angular_speed", default: p.drive_angular_speed.to_string(), unit: "rad/s", range: "(0, 100]", doc: "angular speed of the activated object in Π", source: "chosen 1.5 rad/s" },
        ParamInfo { name: "physics.table_friction", default: p.table_friction.to_string(), unit: "-", range: "[0, 5]", doc: "Coulomb friction coefficient object–table (deceleration μ·g)", source: "chosen 0.35, wood on a laminate table" },
        ParamInfo { name: "physics.max_settle_steps", default: p.max_settle_steps.to_string(), unit: "steps", range: "[0, 10000]", doc: "steps after the motion for pushed objects to come to rest", source: "chosen 45 (1.5 s at dt = 1/30 s), far more than μg = 3.4 m/s² needs to stop 0.5 m/s" },
        ParamInfo { name: "physics.rest_speed", default: p.rest_speed.to_string(), unit: "m/s", range: "[0, 1]", doc: "speed below which an object counts as at rest", source: "chosen 2 mm/s" },
        ParamInfo { name: "physics.solver_iterations", default: p.solver_iterations.to_string(), unit: "-", range: "[1, 100]", doc: "velocity-solver iterations per step", source: "rapier's default 4" },
        ParamInfo { name: "physics.validity_margin", default: p.validity_margin.to_string(), unit: "m", range: "[0, 1]", doc: "validity margin of Π in metres (OCP sets it from boundary_margin)", source: "0 = Eq. 3e exactly" },
    ]
}

fn physics_values(p: &PhysicsParams) -> Vec<(String, String)> {
    physics_describe(p)
        .into_iter()
        .map(|i| (i.name.to_string(), i.default))
        .collect()
}

fn physics_set(p: &mut PhysicsParams, name: &str, value: &str) -> Result<(), ParamError> {
    let full = format!("physics.{name}");
    match name {
        "dt" => p.dt = parse_in(&full, value, 1e-5, 0.1)?,
        "drive_speed" => p.drive_speed = parse_in(&full, value, 1e-4, 10.0)?,
        "drive_angular_speed" => p.drive_angular_speed = parse_in(&full, value, 1e-4, 100.0)?,
        "table_friction" => p.table_friction = parse_in(&full, value, 0.0, 5.0)?,
        "max_settle_steps" => p.max_settle_steps = parse_in(&full, value, 0, 10000)?,
        "rest_speed" => p.rest_speed = parse_in(&full, value, 0.0, 1.0)?,
        "solver_iterations" => p.solver_iterations = parse_in(&full, value, 1, 100)?,
        "validity_margin" => p.validity_margin = parse_in(&full, value, 0.0, 1.0)?,
        _ => {
            return Err(ParamError::Unknown {
                planner: "physics".to_string(),
                name: full,
                known: physics_describe(p)
                    .iter()
                    .map(|i| i.name.to_string())
                    .collect(),
            })
        }
    }
    Ok(())
}

impl OcpParams {
    fn check(&self) -> Result<(), ParamError> {
        if self.l_min > self.l_max {
            return Err(ParamError::BadValue {
                name: "l_min".into(),
                value: self.l_min.to_string(),
                reason: format!("l_min must not exceed l_max = {}", self.l_max),
            });
        }
        if self.c_min > self.c_max {
            return Err(ParamError::BadValue {
                name: "c_min".into(),
                value: self.c_min.to_string(),
                reason: format!("c_min must not exceed c_max = {}", self.c_max),
            });
        }
        Ok(())
    }
}

define_params! {
    /// Parameters of NRS, the nested rearrangement search of paper 000 (Song and Boularias),
    /// and of its variants `mono-nrs` and `krrt` (Sec. V-A). The model NRS plans in is the
    /// execution world with the pushing policy's fitted friction and mass and no noise, so
    /// there are no `physics.*` parameters; the pushing policy is chosen with
    /// `policy=FILE` (default: the bundled table).
    NrsParams, "nrs" {
        /// Longest chain pushed together.
        max_chain: usize = 2, [1, 2], "objects", "longest chain of objects pushed together (Alg. 3's N); the policy needs a table for each length", "paper 000 Sec. IV-B: nesting is practical only for chains of up to two";
        /// Length of a small horizon.
        horizon_length: f64 = 0.025, [0.005, 0.2], "m", "the front object's path is cut into waypoints π(t + 1/H) this far apart (Alg. 6)", "chosen 2.5 cm: inside the policy's ±3 cm target grid";
        /// Policy actions per small horizon.
        steps_per_horizon: u32 = 8, [1, 100], "actions", "policy actions per small horizon (Alg. 6's horizon), plus one per centimetre of the waypoint's distance", "chosen 8, the policy's own default: a 2.5 cm horizon takes 2–3 actions of 1–2 cm, the rest corrects errors";
        /// ε of Alg. 6.
        epsilon: f64 = 0.03, [0.001, 1.0], "m", "ε of Alg. 6: PUSH fails when the front object ends a small horizon farther than this from its waypoint", "chosen 3 cm, the policy grid's half-size";
        /// Share of the goal tolerances a placement must reach in the model.
        goal_margin: f64 = 0.75, [0.1, 1.0], "× tolerance", "a push to an object's goal pose succeeds in the model only within this share of the goal's position and rotation tolerances (7.5 mm and 7.5° for the nrs tasks)", "chosen 0.75: a margin for Γ's friction, mass and observation noise";
        /// Docking attempts of Alg. 6.
        max_attempts: usize = 4, [1, 100], "attempts", "docking attempts of Alg. 6 (max_attempts): the first docks path-oriented (Alg. 4), the others in random directions within ±45° of the path", "chosen 4 (Alg. 6 leaves it undeclared)";
        /// Re-dockings within one PUSH.
        max_redocks: usize = 2, [0, 100], "dockings", "when the policy loses the chain or strays beyond ε, PUSH docks again from where the objects are and follows a new path, at most this often, before it fails (Alg. 6 fails at once)", "chosen 2: the policy is trained for short horizons; re-docking is what a robot does when a push slips";
        /// Fresh starts of the search after it fails.
        max_restarts: usize = 24, [0, 10000], "restarts", "when Alg. 1's search fails at its top level, or a run of it reaches its restart_cutoff, it starts over with fresh random draws — docking in random directions, RRT* paths in place of the straight and staged ones every other time — at most this often within the budget, in a loop's first planning call (its replans: replan_restarts); the best partial plan is kept", "PUSH is randomised, and a failure in one draw is rarely one in the next; chosen 24 (8 before 2026-12-21): with 8, the model searches of inside-box-7 (seeds 1–10, 60 s) that failed gave up after 5–22 s; with 24, Γ's first look at inside-box 2–7 was planned exactly in 52 of 60 trials instead of 46 and 48 of the 60 runs succeeded (47), tabletop 6–10 ending as often as with 8 (docs/benchmarks.md, nineteenth look; those runs replanned with 24 too)";
        /// Restarts of a replanning call.
        replan_restarts: usize = 8, [0, 10000], "restarts", "max_restarts for a replanning call: a closed-loop or model-loop cycle after the first (Problem::cycle > 0), which plans from where a plan's execution left the objects", "corral's: fewer restarts let a replan that finds no full plan return its partial plan sooner, so that the loop acts and looks again; more let it find one where objects are boxed in. Γ at 120 s, nrs, 8 against 24: open-space 49/50 against 47/50 (two replans had drawn for the rest of the budget), inside-box 2-7 47/60 against 48/60 with 13.4 s of planning per run against 19.5, tabletop 21/30 both; chosen 8, the count before 2026-12-21 (docs/benchmarks.md, twentieth look)";
        /// Failed candidates before a run of the search starts over.
        restart_cutoff: usize = 20, [0, 100000000], "failed candidates", "a run of Alg. 1's search gives up and starts over (a restart, see max_restarts) once this many of its candidate subsets failed — a push that failed, or one below which the rest could not be placed — doubled from run to run; the last run allowed (the max_restarts-th restart) searches to the end; 0 for no cutoff (Alg. 1 as written restarts only when its whole tree failed)", "corral's: the search's time is heavy-tailed (an object whose push fails from every docking pose of one draw makes it backtrack through the orders of the objects placed before it); chosen 20: against none, open-space-8 (seeds 1–10) planned in 2.0 s on average instead of 7.1 and open-space-10 in 9 scenes of 10 instead of 7 within 120 s; counting only the failures below a successful push (backtracks) was slower (docs/benchmarks.md, tenth look)";
        /// Placements a failed search may release.
        max_releases: usize = 2, [0, 100], "objects", "when the search (with its restarts) places nothing beyond the objects already at their goals, it searches again with one of them released — not counted as placed, so that the first push may move it by up to 3 cm and the plan places it again — trying first the placed objects that reach into the goal slot of an object still to place (that object's path may then run into it), then the objects that rejected pushes disturbed most often; at most this many of them, one at a time", "corral's (the paper does not say how its closed loop recovers): in Γ an object can come to rest against a placed neighbour so that every push of it drags the neighbour along, or within its own tolerance but turned into the slot beside it; chosen 2";
        /// Preparatory pushes a failed search may make.
        max_opening_pushes: usize = 2, [0, 100], "pushes", "when the search (with its restarts and releases) places nothing beyond the objects already at their goals and the fence reaches a docking pose for the goal pushes of only some of the objects left, or none, it first pushes one loose object 5 or 10 cm in one of 16 directions — of the pushes it can dock for, the one after which it docks for the most objects, the shortest on a tie — and searches again; at most this many such pushes per planning call (turning and escape pushes included), the closed loop replanning after them", "corral's (the paper's planar TRANSIT cannot leave a fence boxed in between a bin's wall and the objects, and Alg. 1 has no move that places nothing): chosen 2; 0 is Alg. 1 as written";
        /// Turning pushes of objects turned far off their goals.
        turning_pushes: bool = true, [false, true], "-", "when the search (with its restarts and releases) places nothing beyond the objects already at their goals and no preparatory push opens a docking pose, one loose object turned 20° or more from its goal heading is pushed straight by the fence against one end of a face (the fence put against it in 16 directions, square to its faces and onto its corners, covering a quarter, half or three quarters of the face from either end, pushed 2, 4 or 6 cm), so that it pivots: the push simulated in the model that turns it most toward its goal heading — at least 10°, the placed objects undisturbed — and the search runs again; these count toward max_opening_pushes. When no such push is taken, an object within 6 cm of its goal, turned less than 20° and not at it, gets a settling push: 0.5, 1, 2 or 3 cm (and the rest of the way from farther off) with the fence square to its goal's faces or at 22.5° steps from them, centred or slid up to 4 cm along the face — or behind a placed neighbour that touches it from behind, pushing the two as a chain —, the one that leaves it nearest its goal and at it", "corral's: in Γ a bin's last object can come to rest near its slot but turned 80–90° from it, standing on end between placed neighbours, where no object path turns it (an object path turns it evenly along the way, and there is no room to), a tabletop's object can come to rest in its slot turned just past its tolerance with no free dock but on its open side, a bin's row can come to rest shifted along its wall, where the fence centred on the far face overlaps the wall, and a tabletop's object can come to rest pressed against a neighbour a centimetre or two short of its slot, where the fence cannot get between them; false leaves such scenes stuck";
        /// Subsets tried per level of the search.
        max_branching: usize = 6, [1, 100000], "subsets", "subsets P tried per level of Alg. 1's recursion before it backtracks one level", "chosen 6: bounds the powerset search; pairs ordered by expected saving come first";
        /// Smallest expected saving of a nested pair.
        min_saving: f64 = 0.05, [0.0, 100.0], "m", "an ordered pair is tried as a nested push only when its expected saving in end-effector travel over two single pushes exceeds this", "chosen 5 cm, about half an object";
        /// Failures after which a nested pair is no longer tried in a planning call.
        max_pair_failures: usize = 2, [1, 1000000], "failures", "an ordered pair that failed this many times as a nested push in one planning call (its chain, a joining push, a push after it, or a travel no less than the single pushes'), in any branch or restart of the search, is no longer tried in that call, and its place among the max_branching subsets of a level goes to a singleton", "corral's: Alg. 1 tries every subset in every branch; in a packed layout one pair can fail hundreds of times (tabletop-10 seed 7192712553939205: [6, 8] 275 times in the 60 s of a first call's nested search, which found no plan while the singles search found one in 26 s), each failure also taking one of a level's max_branching places from a singleton; a large value is Alg. 1 as written";
        /// Largest turn of a nested pair's chain.
        max_chain_turn_deg: f64 = 25.0, [0.0, 90.0], "°", "an ordered pair is tried as a nested push only when its front object's body axis nearest the straight line to its goal lies within this angle of that line at the start, and the same body axis (or its symmetric equivalent) within this angle of it at the goal: a chain is lined up along that axis and turns only gently with it", "chosen 25°: the m = 2 policy follows straight chains and gentle curves (curvature ≤ 1 /m) but loses chains that must turn across the push";
        /// NEAREST-POSE by RRT* instead of projection.
        nearest_rrt: bool = false, [false, true], "-", "NEAREST-POSE variant: false projects the new object onto π_main; true takes, among the path points nearest it, the one with the shortest RRT* path", "paper 000 Sec. IV-B offers both; projection is the faster";
        /// Prefer object paths clear of the other loose objects.
        clear_paths_first: bool = true, [false, true], "-", "PUSH first tries the straight and staged paths of the front object clear of every object outside the chain (no RRT*), and only then the paths that run into loose objects (Alg. 6: collisions with movable objects allowed and simulated)", "chosen true: a push that knocks a loose object is where the model and Γ differ most; false is Alg. 6 as written";
        /// Also plan with single pushes only and keep the cheaper plan.
        compare_singles: bool = true, [false, true], "-", "nrs only (krrt, the paper's baseline, runs Alg. 1 as written: its kinodynamic PUSH is too slow to search twice; with it, krrt placed 0 of 5 open-space-4 scenes in Γ against 3 of 10 without): when its search returns a plan with a nested push, or none, NRS searches again with single pushes only, as mono-NRS does (the same random draws, with the budget left), and returns the complete plan of less end-effector travel (the singles plan also when the nested search found none); a first plan without nested pushes is returned as it is", "corral's: Alg. 1 returns its first plan, and a nested push that saves travel where it is made can leave the objects and the end-effector where the rest costs more; false is Alg. 1 as written";
        /// Share of the time left that the nested search may use under `compare_singles`.
        nested_share: f64 = 0.5, [0.05, 1.0], "× time left", "nrs only, with compare_singles: the search with nested pushes stops after this share of the planning time left (a wall-clock budget only), so that the search with single pushes keeps the rest", "chosen 0.5: the nested search's failed pairs cost time, and at c15bf03 NRS ran out of budget in 11 of its 53 failures against mono-NRS's 6 of 44; 1.0 lets the nested search use it all";
        /// How long the singles search of `compare_singles` may take against a plan in hand.
        singles_time_factor: f64 = 1.0, [0.0, 1000.0], "× nested search time", "nrs only, with compare_singles: when the nested search has found a plan, the search with single pushes stops after this many times the time the nested search took (within the budget), and the nested plan is kept if it has not found a cheaper one; when the nested search found none, the singles search has the whole budget left", "chosen 1.0, at most doubling a planning call: at 7852e56 the singles search of tabletop-10 seed 862896588176489 ran on its restarts for the last 116 s of the 120 s budget and found nothing, after the nested search's plan of 4 s (5 of the 10 tabletop-10 trials in Γ ran out of planning budget); open-space-8 seeds 1–10 plan the same with 1 and with 1000";
        /// Search single pushes first in a packed layout's replanning call.
        replan_singles_first: bool = true, [false, true], "-", "nrs only, with compare_singles, packed goal layouts (a bin, the tabletop's grid): a replanning call (Problem::cycle > 0) searches with single pushes first, as mono-NRS does, with the whole budget left, and returns its plan; only when it finds none does the search with nested pushes run, with the rest of the budget (its pairs may move what no single push does); false searches with nested pushes first, as a first planning call does", "corral's: a replan starts from where a plan's execution left the objects, most of them placed, and in a packed layout the nested search rarely finds a plan there: tabletop-10 seeds 7192712553939205 and 2201725671619154 had no nested plan in any of the 11 replans of their runs in Γ, each of which gave the nested search half the planning time left before the singles search ran; of eight traced replans (seeds 2201725671619154, 862896588176489) whose singles search found a plan, a nested search run after it found a cheaper one in none, and doubled the call's time";
        /// Pairs tried as nested pushes in place of single ones of the plan found.
        nest_tries: usize = 12, [0, 100000], "pairs", "nrs only, with compare_singles, goals spread out (not a packed layout, whose order keeps its slots open): after the searches, for two objects that the plan places one by one, the ordered pair of the larger expected saving (where the first of the two starts) is pushed as a nested push in place of that placement, the other placement dropped and the ones after it made again in their order; the new plan is kept when its whole travel is less; at most this many pairs per planning call", "corral's: Alg. 1's search takes the pair of the largest saving wherever it lies and its greedy order after it, which loses more travel than the nested push saves; starting from the singles plan keeps the end-effector's tour; chosen 12; on packed tabletop goals the tries doubled NRS's planning time in Γ and lost 4 of 30 scenes, so they are left out there; 0 returns the searches' plan";
        /// Tolerance of a joining push.
        join_tolerance: f64 = 0.75, [0.1, 1.0], "× policy tolerance", "a push that brings an object to the back of a chain (DOCKING-POSE, NEAREST-POSE) must end within this share of the policy's final tolerances (1 cm and 10°)", "chosen 0.75 (7.5 mm, 7.5°): the m = 2 policy sees the front object only 2 cm across the rear one's face (its edge cells to 3 cm), and a chain formed 1 cm off starts halfway to that edge";
        /// RRT* samples per object path.
        rrt_iterations: usize = 600, [1, 1000000], "samples", "RRT* samples per object path (Alg. 6 line 8); the straight path is tried first", "chosen 600";
        /// RRT* steering step.
        rrt_step: f64 = 0.08, [0.005, 10.0], "m", "RRT* steering step", "chosen 8 cm, under one object length";
        /// Reuse rollouts of identical pushes.
        memo_rollouts: bool = true, [false, true], "-", "nrs, mono-nrs and plrs: a push with the same chain, target, docking pose, transit and path as one already simulated in this planning call, from a state that differs only in objects clear of everything that rollout touched, reuses its outcome instead of simulating it again (the plan is the same either way: rapier solves untouched objects apart)", "corral's: Alg. 1's backtracking pushes the same objects the same way in many branches; false simulates every push";
        /// Margin inside the reachable region for the stranding check.
        strand_margin: f64 = 0.03, [0.0, 1.0], "m", "a push is refused when it leaves a loose object (one it moved, not at its goal) where no push within 75° of an axis its goal lies along has the fence, docked behind the object, within the end-effector's reach; with a margin, also when it leaves one with less room than this for the fence inside the task's reachable region, and less than it had before the push (0: anywhere in it)", "chosen 3 cm: tabletop traces at c03b922 (tabletop-8 trial 7, tabletop-10 trials 5 and 6) ended stuck with a loose object the model had pushed to x ≈ 0.40 m, where only pushes at a slant reach back; tabletop 6/8/10 at 120 s, 10 trials each: nrs 21/30 with 0, 22/30 with 1.5 cm and with 3 cm (10, 9, 3 against 9, 7, 5), mono-NRS 22/30 and plRS 24/30 with 3 cm (20/30 and 23/30 at 3e50216); bins and open-space have no reachable region and are unaffected";
        /// Nodes of krrt's kinodynamic RRT.
        krrt_nodes: usize = 400, [1, 1000000], "nodes", "krrt only: nodes of the kinodynamic RRT that replaces PUSH, per push", "chosen 400";
        /// Controls per krrt expansion.
        krrt_controls: usize = 4, [1, 1000], "controls", "krrt only: end-effector controls simulated per expansion — one steering the front object toward the sample, the others random (one by the heading rule with krrt_heading_control); the outcome nearest the sample is kept", "chosen 4, as kdRRF";
        /// Distance below which krrt's steering control turns to the sample's heading.
        krrt_pursuit: f64 = 0.1, [0.0, 100.0], "m", "krrt only: the steering control advances the fence by the distance from the front object to the sample (0.5–4 cm) and turns it (at most 10°) toward the sample's position while the object is farther than this from it — the object turns with the fence and heads for it (pure pursuit) — and, blending linearly as it nears, by the heading still missing; 0 turns by the missing heading only and advances by the sample's distance along the fence's heading (the rule before 2026-12-21)", "corral's: an object pushed by a fence's face moves like a car that cannot go sideways, and with the heading rule a tree reached 4 of 48 push targets 30 cm away (straight, turned 45° or −80°, or 30° to the side; 400 nodes, seeds 0–11, test/nrs-2) against 21 of 48 with pure pursuit at 10 cm and krrt_greedy (19 at 5 cm, 9 at 5 cm without krrt_greedy); neither pursuit setting reached one 50 cm away, turned 30° and 20° to the side; chosen 10 cm";
        /// Steer krrt's second control of each expansion by the heading rule.
        krrt_heading_control: bool = false, [false, true], "-", "krrt only: with krrt_pursuit above 0, the second of the krrt_controls of each expansion steers by the heading rule (krrt_pursuit = 0's: turn by the heading still missing, advance along the fence's heading) instead of at random, so that every expansion tries both steering rules", "corral's, off: meant for the bins, where pure pursuit turns objects off square on their way into a slot (inside-box-6/-7 at 120 s: 6 of 20 with pursuit, 10 of 20 without, at 8085e8c/7706ed1); with it on (f006af7, 10 trials per cell at 120 s) the bins 2–7 held at 37/60, open-space-8/-10 went 14/20 → 18/20 and tabletop-6 4/10 → 6/10 (+6 over the ten cells, within the noise of 100 paired runs), while trees for 30 cm targets (test/nrs-2, seeds 0–11, four targets) reached 3 of 48 against 18 of 48 without it (not traced further); so it stays off";
        /// Extend a krrt node that came nearest the target so far toward it next.
        krrt_greedy: bool = true, [false, true], "-", "krrt only: a node that comes nearer the push's target than any before (position plus 0.05 m per radian) is expanded toward the target by the next expansion, instead of toward a random sample, as long as such nodes keep coming", "corral's: a tree then runs for a target it can reach instead of spreading (with the heading rule alone, an 8 cm straight push took 5 nodes on average instead of 72, but 30 cm targets were reached 1 time in 48); with krrt_pursuit, 30 cm targets 21 times in 48 against 9 without it (see there); in the tabletop-6 search (seed 1580114448354255, 30 s) trees for pushes longer than 10 cm reached their target 50 times in 125 with both against 9 in 94 with neither";
        /// Share of a planning call's budget after which krrt returns a partial plan.
        krrt_settle_share: f64 = 0.5, [0.05, 1.0], "× time left", "krrt only: once a planning call has used this share of the planning time left when it started (a wall-clock budget only) and its best partial plan places more objects than were at their goals, the search stops there — no further candidates, no restarts — and the call returns that plan (approximate), so that a closed loop executes it and replans; 1.0 searches (and restarts, up to max_restarts) until the budget ends", "corral's: krrt's kinodynamic PUSH costs about 0.25 s per failed tree, and at 120 s every one of 20 tabletop-6/-8 runs planned once, the first call's restarts using the whole budget, so that the loop never replanned; the policy planners' calls finish their restarts in seconds and do not need it; chosen 0.5";
        /// Progress a krrt tree that missed its target must make to end the push there.
        krrt_min_progress: f64 = 0.05, [0.0, 100.0], "m", "krrt only: a kinodynamic RRT that does not reach its target within its nodes ends the push at its node nearest the target (position plus 0.05 m per radian of heading) when that is at least this much nearer than the start, and PUSH docks again from there (max_redocks, as the policy's pushes do); a larger value than the table ends every such tree as a failed push", "corral's: the tree's controls move the pusher forward from where it touches the object, so a tree whose object slid off the pusher's face cannot recover, and in the model a failed tree was 95 of 100 on open-space-2 seed 1; chosen 5 cm";
    }
}

impl NrsParams {
    fn check(&self) -> Result<(), ParamError> {
        Ok(())
    }
}

impl IlsParams {
    /// Cross-parameter constraints: ILS's parameters are independent (each range is
    /// checked by `set`), so every combination is valid.
    fn check(&self) -> Result<(), ParamError> {
        Ok(())
    }
}

impl KdrrfParams {
    fn check(&self) -> Result<(), ParamError> {
        if self.horizon > self.horizon_max {
            return Err(ParamError::BadValue {
                name: "horizon".into(),
                value: self.horizon.to_string(),
                reason: format!("horizon must not exceed horizon_max = {}", self.horizon_max),
            });
        }
        if self.min_push > self.max_push {
            return Err(ParamError::BadValue {
                name: "min_push".into(),
                value: self.min_push.to_string(),
                reason: format!("min_push must not exceed max_push = {}", self.max_push),
            });
        }
        Ok(())
    }
}

impl MctsParams {
    /// Cross-parameter constraints: MCTS's parameters are independent (each range is
    /// checked by `set`), so every combination is valid.
    fn check(&self) -> Result<(), ParamError> {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn set_and_reject() {
        let mut p = OcpParams::default();
        p.set("s_max", "200").unwrap();
        assert_eq!(p.s_max, 200);
        p.set("physics.dt", "0.01").unwrap();
        assert_eq!(p.physics.dt, 0.01);
        assert!(matches!(
            p.set("s_max", "x"),
            Err(ParamError::BadValue { .. })
        ));
        assert!(matches!(
            p.set("p_astar", "1.5"),
            Err(ParamError::BadValue { .. })
        ));
        assert!(matches!(
            p.set("p_astar", "NaN"),
            Err(ParamError::BadValue { .. })
        ));
        assert!(matches!(
            p.set("nope", "1"),
            Err(ParamError::Unknown { .. })
        ));
        assert!(matches!(
            p.set("l_min", "50"),
            Err(ParamError::BadValue { .. })
        ));
        let names: Vec<_> = OcpParams::describe().iter().map(|d| d.name).collect();
        assert!(names.contains(&"s_max") && names.contains(&"physics.table_friction"));
    }
}

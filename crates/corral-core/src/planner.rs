//! The planner interface, in the spirit of OMPL's `Planner`: a planner gets a [`Problem`]
//! and a termination condition ([`Budget`]), returns a [`PlanOutcome`] whose
//! [`PlanStatus`] is a closed enum, and reports solutions to a [`PlanObserver`] the moment
//! it finds them.

use crate::plan::Plan;
use crate::scene::State;
use crate::task::Task;
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};
use thiserror::Error;

/// What to plan: a task, the observed arrangement and a seed.
#[derive(Debug, Clone, Copy)]
pub struct Problem<'a> {
    /// The task (scene and goal).
    pub task: &'a Task,
    /// Observed arrangement to plan from.
    pub start: &'a State,
    /// Seed; with `cycle` it fixes every random choice.
    pub seed: u64,
    /// Index of this planning cycle in a closed loop (0 for the first).
    pub cycle: u64,
    /// The end-effector's pose, when the caller knows it (a closed loop does; planners
    /// whose cost includes the end-effector's travel, such as NRS, start from it). `None`:
    /// the planner assumes the robot's home pose.
    pub pusher: Option<crate::math::Pose2>,
}

/// A termination condition: wall-clock deadline, expansion and simulation-step caps, and an
/// abort flag. Checking it is cheap (one `Instant::now` at most), so planners check it in
/// inner loops and a 20 ms budget stops in about 20 ms.
#[derive(Debug, Clone)]
pub struct Budget {
    start: Instant,
    deadline: Option<Instant>,
    /// Maximum tree expansions (attempted), if any.
    pub max_expansions: Option<u64>,
    /// Maximum physics steps, if any.
    pub max_sim_steps: Option<u64>,
    abort: Option<Arc<AtomicBool>>,
}

impl Budget {
    /// No limits.
    pub fn unlimited() -> Self {
        Self {
            start: Instant::now(),
            deadline: None,
            max_expansions: None,
            max_sim_steps: None,
            abort: None,
        }
    }
    /// A wall-clock limit from now.
    pub fn seconds(s: f64) -> Self {
        let mut b = Self::unlimited();
        // NaN, negative, or too large for a deadline (beyond `Instant`'s range) means no
        // deadline rather than a panic
        if let Ok(d) = Duration::try_from_secs_f64(s) {
            b.deadline = b.start.checked_add(d);
        }
        b
    }
    /// Adds an expansion cap.
    pub fn with_max_expansions(mut self, n: u64) -> Self {
        self.max_expansions = Some(n);
        self
    }
    /// Adds an abort flag another thread may set.
    pub fn with_abort(mut self, flag: Arc<AtomicBool>) -> Self {
        self.abort = Some(flag);
        self
    }
    /// The same limits, restarted: the deadline becomes `min(own deadline, now + s)`.
    pub fn capped(&self, s: f64) -> Self {
        let mut b = self.clone();
        let now = Instant::now();
        if let Some(d) = Duration::try_from_secs_f64(s)
            .ok()
            .and_then(|d| now.checked_add(d))
        {
            b.deadline = Some(b.deadline.map_or(d, |x| x.min(d)));
        }
        b
    }
    /// Seconds since the budget was created.
    pub fn elapsed(&self) -> f64 {
        self.start.elapsed().as_secs_f64()
    }
    /// Seconds left before the deadline (`None` when unlimited).
    pub fn remaining(&self) -> Option<f64> {
        self.deadline
            .map(|d| d.saturating_duration_since(Instant::now()).as_secs_f64())
    }
    /// Whether the deadline passed or the abort flag is set.
    #[inline]
    pub fn time_up(&self) -> bool {
        if let Some(a) = &self.abort {
            if a.load(Ordering::Relaxed) {
                return true;
            }
        }
        self.deadline.is_some_and(|d| Instant::now() >= d)
    }
    /// Whether any limit is reached given the counters so far.
    #[inline]
    pub fn exhausted(&self, c: &Counters) -> bool {
        self.max_expansions.is_some_and(|m| c.expansions >= m)
            || self.max_sim_steps.is_some_and(|m| c.sim_steps >= m)
            || self.time_up()
    }
    /// Whether the abort flag is set.
    pub fn aborted(&self) -> bool {
        self.abort
            .as_ref()
            .is_some_and(|a| a.load(Ordering::Relaxed))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn budget_never_panics_on_odd_seconds() {
        for s in [f64::NAN, -1.0, 0.0, 1e308, f64::INFINITY, 1e-9] {
            let b = Budget::seconds(s);
            let _ = b.remaining();
            let _ = b.capped(s);
        }
        assert!(Budget::seconds(0.0).time_up());
        assert!(!Budget::seconds(1e308).time_up());
        assert!(Budget::seconds(1e308).remaining().is_none());
    }
}

/// Outcome class of a planning call (closed).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PlanStatus {
    /// The plan reaches the goal in the planner's model.
    Exact,
    /// The plan lowers the heuristic but does not reach the goal (horizon reached).
    Approximate,
    /// The budget ran out; the plan is the best found so far (possibly empty).
    Timeout,
    /// The start arrangement is invalid (objects off the table, wrong object count).
    InvalidStart,
    /// The planner cannot handle this kind of task.
    UnsupportedTask,
    /// No valid motion could be found from the start.
    Infeasible,
    /// The abort flag was set.
    Aborted,
    /// The planner's own stopping rule declared the task failed (e.g. MCTS's rules in
    /// paper 002 Sec. VII-C: no object touched for 15 actions, or the reward stalled); the
    /// closed loop stops instead of replanning.
    GaveUp,
}

impl PlanStatus {
    /// Short name as used in JSON.
    pub fn as_str(&self) -> &'static str {
        match self {
            PlanStatus::Exact => "exact",
            PlanStatus::Approximate => "approximate",
            PlanStatus::Timeout => "timeout",
            PlanStatus::InvalidStart => "invalid-start",
            PlanStatus::UnsupportedTask => "unsupported-task",
            PlanStatus::Infeasible => "infeasible",
            PlanStatus::Aborted => "aborted",
            PlanStatus::GaveUp => "gave-up",
        }
    }
}

/// Counters kept apart from planner logic.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Counters {
    /// Tree nodes created (including roots).
    pub nodes: u64,
    /// Expansion attempts.
    pub expansions: u64,
    /// Physics rollouts.
    pub rollouts: u64,
    /// Physics steps.
    pub sim_steps: u64,
    /// Mode I motions tried.
    pub mode1: u64,
    /// Mode II motions tried.
    pub mode2: u64,
    /// Mode II skipped because the node's set B already had the object.
    pub mode2_repeats: u64,
    /// Soft-A* searches with infinite cost.
    pub astar_failures: u64,
    /// First pushes rejected by FEASIBLE(u0).
    pub infeasible_pushes: u64,
    /// Rollouts that left an object outside the workspace.
    pub invalid_rollouts: u64,
    /// Planning cycles (calls of the planner in a loop).
    pub cycles: u64,
    /// Rollouts answered from a planner's memo of rollouts already simulated, in place of
    /// simulating them again (NRS's `memo_rollouts`); not counted in `rollouts`.
    #[serde(default)]
    pub reused_rollouts: u64,
    /// Fresh starts of a randomised search after it failed or reached its cutoff (NRS's
    /// restarts, `max_restarts` and `replan_restarts`).
    #[serde(default)]
    pub restarts: u64,
}

impl Counters {
    /// Adds another set of counters.
    pub fn add(&mut self, o: &Counters) {
        self.nodes += o.nodes;
        self.expansions += o.expansions;
        self.rollouts += o.rollouts;
        self.sim_steps += o.sim_steps;
        self.mode1 += o.mode1;
        self.mode2 += o.mode2;
        self.mode2_repeats += o.mode2_repeats;
        self.astar_failures += o.astar_failures;
        self.infeasible_pushes += o.infeasible_pushes;
        self.invalid_rollouts += o.invalid_rollouts;
        self.cycles += o.cycles;
        self.reused_rollouts += o.reused_rollouts;
        self.restarts += o.restarts;
    }
}

/// What a planning call returns.
#[derive(Debug, Clone)]
pub struct PlanOutcome {
    /// Status.
    pub status: PlanStatus,
    /// The plan (may be empty, e.g. on timeout or invalid start).
    pub plan: Plan,
    /// h of the plan's predicted final arrangement (of the start if the plan is empty).
    pub heuristic: f64,
    /// Counters.
    pub counters: Counters,
    /// Wall time spent (s).
    pub planning_time_s: f64,
    /// Why, for statuses that need an explanation.
    pub message: Option<String>,
}

impl PlanOutcome {
    /// An outcome whose planning time runs from `t0` to now.
    pub fn timed(
        status: PlanStatus,
        plan: Plan,
        heuristic: f64,
        counters: Counters,
        t0: std::time::Instant,
        message: Option<String>,
    ) -> Self {
        Self {
            status,
            plan,
            heuristic,
            counters,
            planning_time_s: t0.elapsed().as_secs_f64(),
            message,
        }
    }
}

/// What a planner answers before it searches, or `None` when there is something to plan:
/// [`PlanStatus::InvalidStart`] with [`invalid_start`]'s reason, or [`PlanStatus::Exact`]
/// with an empty plan when `start` already satisfies the goal.
pub fn trivial_outcome(task: &Task, start: &State, t0: std::time::Instant) -> Option<PlanOutcome> {
    let c = Counters {
        cycles: 1,
        ..Counters::default()
    };
    if let Some(msg) = invalid_start(task, start) {
        return Some(PlanOutcome::timed(
            PlanStatus::InvalidStart,
            Plan::default(),
            f64::INFINITY,
            c,
            t0,
            Some(msg),
        ));
    }
    task.goal.satisfied(task, start).then(|| {
        let h = task.goal.heuristic(task, start);
        PlanOutcome::timed(PlanStatus::Exact, Plan::default(), h, c, t0, None)
    })
}

/// Why a planner cannot plan from `start` (its status is then [`PlanStatus::InvalidStart`]),
/// or `None`: the arrangement must have one finite pose per object, each on the table.
/// Objects observed outside the workspace but on the table are tolerated (the physics
/// models then only forbid moving them further out).
pub fn invalid_start(task: &Task, start: &State) -> Option<String> {
    if start.len() != task.objects.len() {
        return Some(format!(
            "the arrangement has {} poses but the task has {} objects",
            start.len(),
            task.objects.len()
        ));
    }
    start
        .poses
        .iter()
        .position(|p| !p.is_finite() || !task.workspace.contains_outer(p.position()))
        .map(|k| {
            format!(
                "object {} is outside the workspace, off the table",
                task.objects[k].id
            )
        })
}

/// Observer hooks; every method has a no-op default and `()` observes nothing.
pub trait PlanObserver {
    /// A tree node was added (`parent` is `None` for a root).
    fn node_added(&mut self, _parent: Option<usize>, _node: usize, _state: &State, _h: f64) {}
    /// A plan reaching the goal (or the best plan of a cycle) is available.
    fn solution_found(&mut self, _plan: &Plan, _h: f64) {}
    /// A planning cycle of a loop finished.
    fn cycle_finished(&mut self, _cycle: u64, _outcome: &PlanOutcome) {}
}

impl PlanObserver for () {}

/// A planner. Implementations must honour the budget promptly and be deterministic given
/// the problem's seed and cycle (when the budget does not cut them short).
pub trait Planner: Send {
    /// Registered name.
    fn name(&self) -> &'static str;
    /// Plans one cycle from `problem.start`.
    fn solve(
        &mut self,
        problem: &Problem<'_>,
        budget: &Budget,
        observer: &mut dyn PlanObserver,
    ) -> PlanOutcome;
}

/// Description of one tunable parameter, for `--param`, docs and benchmark records.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParamInfo {
    /// Name used with `--param name=value`.
    pub name: &'static str,
    /// Default value.
    pub default: String,
    /// Unit.
    pub unit: &'static str,
    /// Allowed range.
    pub range: &'static str,
    /// Meaning.
    pub doc: &'static str,
    /// Where the value comes from (paper section or "chosen, because …").
    pub source: &'static str,
}

/// A bad `--param` or parameter file entry.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ParamError {
    /// No such parameter.
    #[error("unknown parameter `{name}` for planner `{planner}`; known parameters: {}", known.join(", "))]
    Unknown {
        /// Planner.
        planner: String,
        /// Name given.
        name: String,
        /// Valid names.
        known: Vec<String>,
    },
    /// The value does not parse or is out of range.
    #[error("parameter `{name}`: `{value}` is not valid: {reason}")]
    BadValue {
        /// Name.
        name: String,
        /// Value given.
        value: String,
        /// Why and the allowed range.
        reason: String,
    },
    /// Not of the form `name=value`.
    #[error("`{0}` is not of the form name=value (e.g. --param s_max=200)")]
    Syntax(String),
}

/// Splits `name=value`.
pub fn split_param(s: &str) -> Result<(&str, &str), ParamError> {
    s.split_once('=')
        .map(|(a, b)| (a.trim(), b.trim()))
        .ok_or_else(|| ParamError::Syntax(s.to_string()))
}

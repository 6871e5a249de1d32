//! # corral-exec
//!
//! Closed-loop execution (paper 002 Alg. 1 and Alg. 4, Sec. III-B, VI): a planner plans at
//! most D_max object motions from the observed arrangement, a pusher executes each motion in
//! the execution world Γ with the closed-loop pushing strategy, the arrangement is observed
//! again, and the planner replans — until the goal criterion holds on the observation or a
//! budget ends. A boundary guard pushes objects that drift toward the out-of-bounds band back
//! toward the centre (Sec. VI).
//!
//! ```no_run
//! use corral_core::task::Task;
//! use corral_exec::{run_closed_loop, RunParams};
//! let task = Task::load("ocp/sort-goals-24", Some(0)).unwrap();
//! let mut planner = corral_plan::registry::create("ocp", &task, &[]).unwrap();
//! let run = run_closed_loop(planner.as_mut(), &task, 0, 30.0, &RunParams::default(), &mut ());
//! println!("success {} in {} motions, {} pushes", run.report.success, run.report.motions, run.report.pushes);
//! ```
#![warn(missing_docs)]

use corral_arm::{default_base_for, ArmParams, ArmTracker, EventCounts};
use corral_core::geometry::point_segment_distance;
use corral_core::math::{symmetric_angle_diff, Pose2, Vec2};
use corral_core::plan::{
    MotionMode, ObjectMotion, PlanStep, PlannedStep, PolicyPush, RobotPush, Transit,
};
use corral_core::planner::{Budget, PlanOutcome, PlanStatus, Planner, Problem};
use corral_core::scene::{ObjectId, State, TransitMode};
use corral_core::task::Task;
use corral_mdp::{follow_path_watched, FollowEnd, FollowParams, Policy};
use corral_plan::paths::{home_pose, transit_path, Blockers, TransitParams};
use corral_push::{ClosedLoopPusher, PushCommand, PushParams, StrategyParams};
use corral_sim::{
    ArmActuator, ExecutionWorld, LowerError, ObjectCentricModel, PhysicsParams, RapierObjectModel,
    WorldFrame, WorldParams,
};
use serde::{Deserialize, Serialize};
use std::sync::Arc;
use std::time::Instant;

/// Execution parameters (Alg. 4 and the loop around it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExecParams {
    /// Distance at which the last waypoint of a motion counts as reached (m).
    pub final_tolerance: f64,
    /// Distance at which an intermediate waypoint counts as reached (m).
    pub waypoint_tolerance: f64,
    /// Orientation tolerance for the last waypoint, when orientation is tracked (rad).
    pub angle_tolerance: f64,
    /// Track the waypoints' orientation (default: only for tasks with goal poses).
    pub track_orientation: Option<bool>,
    /// Most pushes spent on one waypoint.
    pub max_pushes_per_waypoint: u32,
    /// Pushes in a row without `min_progress` after which a waypoint is given up.
    pub stall_pushes: u32,
    /// Progress that resets the stall count (m).
    pub min_progress: f64,
    /// The boundary guard acts on objects closer than this to the inner boundary (× object size).
    pub guard_margin: f64,
    /// How far the guard pushes such an object toward the centre (× object size).
    pub guard_distance: f64,
    /// No transit when the pusher is already this close to the next start, heading alike (m).
    pub continuation_tolerance: f64,
    /// Simulated execution time after which the run stops (s).
    pub max_execution_s: f64,
    /// Executed motions after which the run stops.
    pub max_motions: u64,
    /// Safety margin of the goal the loop plans for and checks (m): regions shrunk, tolerances
    /// tightened by it ([`corral_core::goal::Goal::tightened`]), so that an arrangement the
    /// noisy observation shows at the goal is at the real goal too. The run ends at the goal
    /// when the tightened goal holds, or when the task's own goal holds and the loop cannot
    /// get closer (a cycle changed nothing, or a limit ends the run). Success is always
    /// judged on the true arrangement against the task's own goal.
    pub goal_margin: f64,
    /// Observations averaged before each planning cycle and goal check (a perception
    /// filter; single observations are used between pushes).
    pub observation_frames: usize,
    /// Planning cycles in a row that change nothing (no motion or every push blocked) after
    /// which the run stops.
    pub max_idle_cycles: u32,
    /// A correcting policy push (its front object starts within 3 cm of the goal pose it
    /// ends at) follows until the front object is within this share of the loop's goal
    /// tolerances: the loop decides on a noisy look whether to push again, so a correction
    /// that stops right at the loop's threshold gets planned again and again (each time with
    /// a transit) as the noise flips the decision.
    #[serde(default = "default_policy_final_share")]
    pub policy_final_share: f64,
    /// A policy push stops when an object that was at its goal as it began (and is not in
    /// the chain) is observed this far from where it was (m; 0: never): the chain, pushed
    /// off the model's prediction, has started to shove a placed neighbour, and the loop
    /// replans from where the objects are instead of pushing on. Where they were is a
    /// longer look (`observation_frames`) as the push begins; they are checked on the single
    /// observations the policy decides each action on, and one must be seen moved on two in
    /// a row.
    #[serde(default = "default_placed_watch")]
    pub placed_watch: f64,
    /// A policy push stops when a loose object (not at its goal, not in the chain) is seen
    /// where the fence has less than this room inside the task's reachable region to get
    /// behind it for pushes back toward its goal ([`corral_plan::paths::reach_slack`]; m,
    /// negative: never): the chain, off the model's prediction, is carrying it toward the
    /// edge of the end-effector's reach, beyond which nothing can push it back. An object
    /// that starts with less room, or that the model has end with less, is stopped where
    /// its room falls 8 mm below that. Checked like `placed_watch`, on two single
    /// observations in a row, once the object is 8 mm from where it was. Tasks without a
    /// reachable region are not watched.
    #[serde(default = "default_strand_watch")]
    pub strand_watch: f64,
    /// A policy push stops when a loose object (not at its goal, not in the chain) that
    /// starts within [`NEAR_SLOT`] of its goal is seen this far (m; 0 or less: never) from
    /// the line between where it was and where the model has it end, more than
    /// [`NEAR_PLACED`] from its goal and within [`NEAR_WALL`] of a static obstacle: the
    /// chain, off the model's prediction, is shoving a neighbour near its slot against a
    /// wall — in a bin, into a corner past its slot where the fence cannot get behind it.
    /// Checked like `placed_watch`, on two single observations in a row, once the object
    /// is 8 mm from where it was. Tasks without static obstacles are not watched.
    #[serde(default = "default_near_watch")]
    pub near_watch: f64,
    /// A policy push stops when a loose object (not at its goal, not in the chain) is seen
    /// this far (m; 0 or less: never) from the line between where it was and where the model
    /// has it end, within [`CARRY_SLOT`] of a goal footprint (its own or another object's):
    /// the chain, off the model's prediction, is carrying a neighbour into the goal grid,
    /// where it can wedge between placed objects in a slot that is not its own. Checked like
    /// `placed_watch`, on two single observations in a row, once the object is 8 mm from
    /// where it was. Only tasks with a reachable region (the tabletop) are watched: in a bin
    /// the near-slot watch looks after objects near their slots, and in the open the fence
    /// can get at a carried object from any side.
    #[serde(default = "default_carry_watch")]
    pub carry_watch: f64,
    /// The rotation margin of the goal the loop plans for and checks (rad): pose targets'
    /// rotation tolerances are tightened by it as `goal_margin` tightens their position
    /// tolerances, so that a look that shows an object just inside its rotation tolerance
    /// does not end the run with the real one just outside.
    #[serde(default = "default_goal_margin_angle")]
    pub goal_margin_angle: f64,
}

fn default_goal_margin_angle() -> f64 {
    1f64.to_radians()
}

impl ExecParams {
    /// The goal the loop plans for and checks: `goal` tightened by `goal_margin` and
    /// `goal_margin_angle` ([`corral_core::goal::Goal::tightened_by`]).
    pub fn strict_goal(&self, goal: &corral_core::goal::Goal) -> corral_core::goal::Goal {
        goal.tightened_by(self.goal_margin, self.goal_margin_angle)
    }
}

fn default_placed_watch() -> f64 {
    0.008
}

fn default_strand_watch() -> f64 {
    0.05
}

fn default_near_watch() -> f64 {
    0.015
}

fn default_carry_watch() -> f64 {
    0.03
}

/// How near its goal a loose object must start for the near-slot watch to look after it
/// (m; [`ExecParams::near_watch`]): the range in which the planners' settling pushes work
/// an object into its slot.
pub const NEAR_SLOT: f64 = 0.06;

/// A loose object the near-slot watch sees within this of its goal is not stopped for (m):
/// a shove that all but places it (the tasks' position tolerance).
pub const NEAR_PLACED: f64 = 0.01;

/// How near a static obstacle the near-slot watch's loose object must be seen for a push
/// to stop (m; its footprint's gap): a shove against a wall can leave it where no fence
/// gets behind it, one in the open can be pushed back from any side.
pub const NEAR_WALL: f64 = 0.03;

/// How far the strand watch's loose object must be seen from where it was, at least, to
/// count as carried (m): four times the noise σ of a single look, as `placed_watch`.
const STRAND_MOVED: f64 = 0.008;

/// How near a goal footprint (its own or another object's) the carry watch's loose object
/// must be seen for a push to stop (m; [`ExecParams::carry_watch`]): the gap between a
/// packed grid's slots.
pub const CARRY_SLOT: f64 = 0.01;

/// A policy push whose front object starts this close to the push's end is a correction (m).
const CORRECTION_RANGE: f64 = 0.03;

fn default_policy_final_share() -> f64 {
    0.6
}

impl Default for ExecParams {
    fn default() -> Self {
        Self {
            final_tolerance: 0.01,
            waypoint_tolerance: 0.02,
            angle_tolerance: 10f64.to_radians(),
            track_orientation: None,
            max_pushes_per_waypoint: 12,
            stall_pushes: 4,
            min_progress: 0.002,
            guard_margin: 0.0,
            guard_distance: 1.0,
            continuation_tolerance: 0.004,
            max_execution_s: 36000.0,
            max_motions: 2000,
            max_idle_cycles: 25,
            observation_frames: 4,
            goal_margin: 0.002,
            policy_final_share: default_policy_final_share(),
            placed_watch: default_placed_watch(),
            strand_watch: default_strand_watch(),
            near_watch: default_near_watch(),
            carry_watch: default_carry_watch(),
            goal_margin_angle: default_goal_margin_angle(),
        }
    }
}

/// The pushing policy that executes a planner's policy pushes in Γ (paper 000's MDP policy,
/// [`PlanStep::PolicyPush`]), with the parameters of Alg. 6's execution.
#[derive(Clone)]
pub struct PolicyHandle {
    /// The policy table.
    pub policy: Arc<Policy>,
    /// How it follows a path.
    pub follow: FollowParams,
}

impl std::fmt::Debug for PolicyHandle {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PolicyHandle")
            .field("max_chain", &self.policy.max_chain())
            .finish_non_exhaustive()
    }
}

impl PartialEq for PolicyHandle {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.policy, &other.policy)
    }
}

/// What moves the pusher in Γ.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RobotKind {
    /// The floating pusher the planners assume: it reaches every pose.
    #[default]
    Floating,
    /// A 7-DoF Franka Emika Panda moves the pusher ([`corral_arm`]): inverse kinematics for
    /// transits and push starts, Eq. 8's null-space control along pushes, and the joint-limit,
    /// singularity and self-collision monitors at the control rate.
    Panda,
}

impl RobotKind {
    /// The name (`--robot`).
    pub fn name(self) -> &'static str {
        match self {
            RobotKind::Floating => "floating",
            RobotKind::Panda => "panda",
        }
    }
}

/// The robot that executes in Γ (`robot.*` run parameters).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RobotParams {
    /// `floating` (default) or `panda` (`--robot`).
    pub kind: RobotKind,
    /// Put the arm's base behind the middle of the table's −x edge, at the distance
    /// [`corral_arm::default_base_for`] computes for the task's workspace (default); `false`
    /// uses `arm.base`.
    pub auto_base: bool,
    /// The arm: base pose (table frame), tool, Eq. 8 gains, IK, monitor thresholds, control
    /// rate and heights.
    pub arm: ArmParams,
}

impl Default for RobotParams {
    fn default() -> Self {
        Self {
            kind: RobotKind::Floating,
            auto_base: true,
            arm: ArmParams::default(),
        }
    }
}

impl RobotParams {
    /// The arm's parameters for `task` (the base placed for its workspace with `auto_base`).
    pub fn arm_for(&self, task: &Task) -> ArmParams {
        let mut a = self.arm;
        if self.auto_base {
            let size = task.workspace.max - task.workspace.min;
            let mut base = default_base_for(size.x, size.y);
            // the table need not be centred at the origin
            let c = (task.workspace.min + task.workspace.max) * 0.5;
            base.x += c.x;
            base.y += c.y;
            a.base = base;
        }
        a
    }
}

/// Everything a closed-loop run is configured by.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct RunParams {
    /// The execution world Γ.
    pub world: WorldParams,
    /// The pushing strategy.
    pub strategy: StrategyParams,
    /// Push parameterisation.
    pub push: PushParams,
    /// Execution.
    pub exec: ExecParams,
    /// Π used to measure the model gap (should match the planner's).
    pub model: PhysicsParams,
    /// The robot executing the pushes (floating pusher or Panda arm).
    #[serde(default)]
    pub robot: RobotParams,
    /// The pushing policy for policy pushes (set by [`RunSetup`] for the NRS family).
    #[serde(skip)]
    pub pushing_policy: Option<PolicyHandle>,
}

impl RunParams {
    /// Sets a field by dotted name, e.g. `exec.guard_margin=0.2`, `world.push_speed=0.08`,
    /// `strategy.horizon=1`, `push.clearance=0.004`, `model.dt=0.02`. Values are JSON literals
    /// (numbers, booleans; `{"lo": 0.2, "hi": 0.4}` for ranges) and must keep the field's type.
    pub fn set(&mut self, name: &str, value: &str) -> Result<(), String> {
        let mut root = serde_json::to_value(&*self).map_err(|e| e.to_string())?;
        let mut slot = &mut root;
        for part in name.split('.') {
            slot = slot
                .get_mut(part)
                .ok_or_else(|| format!("unknown run parameter `{name}` (see docs/parameters.md: world.*, strategy.*, push.*, exec.*, model.*, robot.*)"))?;
        }
        if slot.is_object() && !value.trim_start().starts_with('{') {
            return Err(format!("`{name}` is a group; set one of its fields"));
        }
        // a bare word is a string (`robot.kind=panda`)
        let parsed: serde_json::Value = serde_json::from_str(value).or_else(|_| {
            if !value.is_empty()
                && value
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
            {
                Ok(serde_json::Value::String(value.to_string()))
            } else {
                Err(format!(
                    "`{name}`: `{value}` is not a number, boolean or JSON value"
                ))
            }
        })?;
        *slot = parsed;
        let mut updated: RunParams =
            serde_json::from_value(root).map_err(|e| format!("`{name}` = `{value}`: {e}"))?;
        updated.pushing_policy = self.pushing_policy.take();
        *self = updated;
        Ok(())
    }

    /// Whether a `name=value` override is for the run (world, strategy, push, exec, model,
    /// robot) rather than for the planner.
    pub fn is_run_param(name: &str) -> bool {
        ["world.", "strategy.", "push.", "exec.", "model.", "robot."]
            .iter()
            .any(|p| name.starts_with(p))
    }
}

/// A closed-loop run configured from a planner name and `name=value` overrides, as
/// `corral run --planner P --param …` and `corral bench` build it.
pub struct RunSetup {
    /// The planner, created for the task.
    pub planner: Box<dyn Planner>,
    /// The run's parameters (Γ, strategy, execution, Π for the model gap).
    pub params: RunParams,
    /// The overrides that went to the planner (the rest configured the run).
    pub planner_overrides: Vec<String>,
}

/// Why a run could not be configured.
#[derive(Debug, thiserror::Error)]
pub enum SetupError {
    /// Unknown planner or bad planner parameter.
    #[error(transparent)]
    Planner(#[from] corral_plan::registry::RegistryError),
    /// A bad `name=value` override.
    #[error(transparent)]
    Param(#[from] corral_core::planner::ParamError),
    /// A bad run parameter (`world.*`, `strategy.*`, `push.*`, `exec.*`, `model.*`).
    #[error("{0}")]
    RunParam(String),
}

impl RunSetup {
    /// Splits `overrides` into run parameters ([`RunParams::is_run_param`]) and planner
    /// parameters, creates the planner and, for OCP, measures the model gap against the
    /// planner's own Π.
    pub fn new(planner: &str, task: &Task, overrides: &[String]) -> Result<Self, SetupError> {
        // task options (`task.*`) were applied to `task` by `Task::apply_options`
        let overrides: Vec<String> = overrides
            .iter()
            .filter(|o| {
                !o.trim_start()
                    .starts_with(corral_core::task::TASK_OPTION_PREFIX)
            })
            .cloned()
            .collect();
        let (run_overrides, planner_overrides): (Vec<String>, Vec<String>) =
            overrides.iter().cloned().partition(|o| {
                o.split_once('=')
                    .is_some_and(|(k, _)| RunParams::is_run_param(k.trim()))
            });
        let (created, pushing) =
            corral_plan::registry::create_with_policy(planner, task, &planner_overrides)?;
        let mut params = RunParams {
            model: corral_plan::registry::physics(planner, &planner_overrides)?,
            ..RunParams::default()
        };
        for o in &run_overrides {
            let (k, v) = corral_core::planner::split_param(o)?;
            params.set(k, v).map_err(SetupError::RunParam)?;
        }
        if let Some(corral_plan::registry::PushingSetup { params: p, policy }) = pushing {
            params.pushing_policy = Some(PolicyHandle {
                policy,
                follow: FollowParams {
                    steps_per_horizon: p.steps_per_horizon,
                    epsilon: p.epsilon,
                    ..FollowParams::default()
                },
            });
        }
        Ok(Self {
            planner: created,
            params,
            planner_overrides,
        })
    }
}

/// One push as executed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PushRecord {
    /// Pusher start pose.
    pub start: [f64; 3],
    /// World direction (rad).
    pub direction: f64,
    /// Distance (m).
    pub distance: f64,
    /// Whether the pusher had to transit (lift, move, lower) to the start.
    pub transit: bool,
}

/// How a motion ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MotionEnd {
    /// Every waypoint reached.
    Reached,
    /// Alg. 4 line 3: the first push's start was occluded; skipped to the next object.
    Occluded,
    /// A waypoint was given up (no progress, push limit, or every push blocked).
    GaveUp,
    /// The arm refused a push or a monitor stopped it (Sec. VI): it went back to the push's
    /// start and the executor skips to the next object.
    ArmStopped,
}

/// One robot push planned by a robot-centric planner and executed in Γ.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RobotPushRecord {
    /// Planning cycle.
    pub cycle: u64,
    /// The push as planned.
    pub push: RobotPush,
    /// Whether the pusher could be lowered at the start and pushed.
    pub executed: bool,
    /// Why not, when it could not; or the arm's monitor event ([`LowerError::Arm`]) that
    /// stopped an executed push on the way.
    pub blocked: Option<LowerError>,
    /// True arrangement before.
    pub before: State,
    /// The planner's predicted arrangement after, if it gave one.
    pub predicted: Option<State>,
    /// True arrangement after.
    pub actual: State,
    /// Mean prediction error over the objects that moved in Γ or in the prediction (m), when
    /// there is a prediction.
    pub model_gap_m: Option<f64>,
    /// Simulated robot time at the end (s).
    pub time_s: f64,
    /// Objects at goal after (observed).
    pub objects_at_goal: usize,
    /// For a policy push: the chain, rear first (empty for a planned push).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub chain: Vec<ObjectId>,
    /// For a policy push: whether the policy brought the front object to its last waypoint
    /// within the final tolerances (a failed placement makes the loop replan).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub placed: Option<bool>,
    /// For a policy push that the placed-object watch ([`ExecParams::placed_watch`]), the
    /// strand watch ([`ExecParams::strand_watch`]), the near-slot watch
    /// ([`ExecParams::near_watch`]) or the carry watch ([`ExecParams::carry_watch`])
    /// stopped: the placed object seen moved, the loose object seen carried toward the edge
    /// of the reach, the one seen shoved from its slot, or the one seen carried along.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub disturbed: Option<ObjectId>,
}

/// `[position error, rotation error]` of every object with an explicit goal pose, in `s`.
pub fn goal_pose_errors(task: &Task, s: &State) -> Vec<[f64; 2]> {
    let mut out = Vec::new();
    for g in task.goal.pose_targets() {
        if let Some(p) = s.poses.get(g.object) {
            out.push([
                p.position().dist(g.pose.position()),
                symmetric_angle_diff(p.theta, g.pose.theta, g.symmetry).abs(),
            ]);
        }
    }
    out
}

impl RobotPushRecord {
    /// Whether any object moved more than 1 mm in Γ during the push.
    pub fn moved_anything(&self) -> bool {
        self.before
            .poses
            .iter()
            .zip(&self.actual.poses)
            .any(|(a, b)| a.position().dist(b.position()) > 1e-3)
    }
}

/// Mean distance between `predicted` and `actual` over the objects that moved (more than
/// 2 mm from `before`) in either; 0 when none moved.
fn model_gap(before: &State, predicted: &State, actual: &State) -> f64 {
    let mut gap = 0.0;
    let mut moved = 0usize;
    for j in 0..actual.len() {
        let b = before.position(j);
        if predicted.position(j).dist(b) > 0.002 || actual.position(j).dist(b) > 0.002 {
            gap += predicted.position(j).dist(actual.position(j));
            moved += 1;
        }
    }
    if moved > 0 {
        gap / moved as f64
    } else {
        0.0
    }
}

/// One executed object motion.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MotionRecord {
    /// Planning cycle.
    pub cycle: u64,
    /// The motion.
    pub motion: ObjectMotion,
    /// Whether the boundary guard issued it.
    pub guard: bool,
    /// How it ended.
    pub end: MotionEnd,
    /// Pushes.
    pub pushes: Vec<PushRecord>,
    /// Observed arrangement before.
    pub before: State,
    /// Π's prediction of the arrangement after, from `before`.
    pub predicted: State,
    /// True arrangement of Γ after.
    pub actual: State,
    /// Mean distance between predicted and actual positions over the objects that moved (m).
    pub model_gap_m: f64,
    /// Simulated time at the end (s).
    pub time_s: f64,
    /// Objects at goal after (observed).
    pub objects_at_goal: usize,
}

/// One planning cycle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CycleRecord {
    /// Planner status.
    pub status: PlanStatus,
    /// Motions planned.
    pub motions: usize,
    /// Planner wall time (s).
    pub planning_time_s: f64,
    /// h of the observed arrangement the cycle planned from.
    pub start_heuristic: f64,
}

/// Why a run stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StopReason {
    /// The goal criterion held on the observed arrangement: the loop's tightened goal, or
    /// the task's own goal once the loop could get no closer ([`ExecParams::goal_margin`]).
    Goal,
    /// The planning budget was used up.
    PlanningBudget,
    /// The simulated execution time limit was reached.
    ExecutionLimit,
    /// The motion limit was reached.
    MotionLimit,
    /// Cycles in a row changed nothing.
    Stuck,
    /// The planner reported an invalid start or an unsupported task.
    PlannerError,
    /// The observer's wall-clock deadline passed (e.g. a benchmark's per-trial time limit).
    Deadline,
    /// The planner's own stopping rule declared the task failed ([`PlanStatus::GaveUp`]).
    PlannerGaveUp,
}

/// The summary of a closed-loop run (`corral run --json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunReport {
    /// Goal criterion on the true final arrangement.
    pub success: bool,
    /// The task's goal criterion on the last observation (what the robot believed).
    pub observed_success: bool,
    /// Why the run stopped.
    pub stop: StopReason,
    /// Object-centric actions executed (trajectories, including guard motions).
    pub motions: u64,
    /// Motions issued by the boundary guard.
    pub guard_motions: u64,
    /// Motions skipped because the first push was occluded.
    pub skipped_motions: u64,
    /// Robot pushes (those of the pushing strategy and those planned directly).
    pub pushes: u64,
    /// Robot pushes planned directly by a robot-centric planner and executed (its actions).
    #[serde(default)]
    pub robot_pushes: u64,
    /// Total planner wall time (s).
    pub planning_time_s: f64,
    /// Planner wall time per executed motion (s).
    pub planning_time_per_motion_s: f64,
    /// Planner wall time per action: per executed motion plus planned push (s).
    #[serde(default)]
    pub planning_time_per_action_s: f64,
    /// Simulated robot time (s).
    pub execution_time_s: f64,
    /// Pusher path length, pushes plus transits (m).
    pub travel_m: f64,
    /// Pusher path length while pushing (m).
    pub push_travel_m: f64,
    /// Transit length above the table (m).
    pub transit_m: f64,
    /// Motions the contact reflex stopped: the pusher pressed an object into a static
    /// obstacle by more than `world.jam_depth` (or two objects into each other by more than
    /// `world.squeeze_depth`, or pushed harder than `world.force_limit`, where set) and
    /// backed off.
    #[serde(default)]
    pub jams: u64,
    /// Motions in Γ that pressed two objects into each other deeper than
    /// `corral_sim::SQUEEZE_DEPTH` (`WorldTotals::squeezes`): the kinematic fence's
    /// strength, which neither a rigid object nor a force-limited arm has.
    #[serde(default)]
    pub squeezes: u64,
    /// Planar transits that moved an object in Γ (`WorldTotals::transit_bumps`): each was
    /// planned clear of the observed objects, beyond backing out of a push's contact.
    #[serde(default)]
    pub transit_bumps: u64,
    /// The largest contact force of the pusher on the objects in Γ over the run (N,
    /// `WorldTotals::peak_force_n`): what an arm would have had to push with.
    #[serde(default)]
    pub peak_force_n: f64,
    /// Objects at their goal at the end (true arrangement).
    pub objects_at_goal: usize,
    /// Objects in the task.
    pub objects: usize,
    /// Mean Π-vs-Γ end-position error per motion (m).
    pub model_gap_m: f64,
    /// Planning cycles.
    pub cycles: u64,
    /// h of the true final arrangement.
    pub final_heuristic: f64,
    /// (execution time s, share of objects at goal) after each motion.
    pub at_goal_over_time: Vec<(f64, f64)>,
    /// Whether the first planning cycle's plan reached the goal in the planner's own model
    /// (status `exact`): "success in the model" for the planners that plan open-loop (NRS).
    #[serde(default)]
    pub model_success: bool,
    /// For every object with a goal pose: `[position error m, rotation error rad]` of the
    /// true final arrangement (rotation modulo the goal's symmetry), in object order. Paper
    /// 000's Table I counts successes by position and by rotation from these.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub goal_pose_errors: Vec<[f64; 2]>,
    /// What the arm did, when an arm executed the run (`--robot panda`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub arm: Option<ArmReport>,
}

/// The arm's part of a run's summary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ArmReport {
    /// The robot (`panda`).
    pub robot: String,
    /// Joint-space path length (rad): Σ ‖Δq‖ over transits, pushes and returns.
    pub joint_path_rad: f64,
    /// Monitor events by kind (each stopped or refused one motion).
    pub monitor_events: EventCounts,
    /// Control steps run (at the arm's control rate).
    pub control_steps: u64,
    /// Wall time spent in the arm's control, IK and monitors (s).
    pub control_time_s: f64,
    /// Wall time of the whole run (s), for the share the arm costs.
    pub run_wall_time_s: f64,
    /// Motions and pushes the arm stopped or refused.
    pub stopped: u64,
}

/// The summary `corral run --json` prints for a closed-loop run of planner `planner` on
/// `task` seeded by `seed` with a total planning budget `budget_s` (the field names are a
/// contract: the Python package returns the same object).
pub fn run_summary_json(
    task: &Task,
    planner: &str,
    seed: u64,
    budget_s: f64,
    r: &RunReport,
) -> serde_json::Value {
    let mut out = serde_json::json!({
        "task": task.name, "planner": planner, "seed": seed, "budget_s": budget_s,
        "success": r.success, "observed_success": r.observed_success, "stop": r.stop,
        "motions": r.motions, "pushes": r.pushes, "robot_pushes": r.robot_pushes, "guard_motions": r.guard_motions, "skipped_motions": r.skipped_motions,
        "planning_time_s": r.planning_time_s, "planning_time_per_motion_s": r.planning_time_per_motion_s,
        "planning_time_per_action_s": r.planning_time_per_action_s,
        "execution_time_s": r.execution_time_s, "travel_m": r.travel_m, "push_travel_m": r.push_travel_m, "transit_m": r.transit_m, "jams": r.jams, "squeezes": r.squeezes, "transit_bumps": r.transit_bumps, "peak_force_n": r.peak_force_n,
        "objects_at_goal": r.objects_at_goal, "objects": r.objects, "model_gap_m": r.model_gap_m, "cycles": r.cycles,
        "final_heuristic": r.final_heuristic,
        "robot": r.arm.as_ref().map_or("floating", |a| a.robot.as_str()),
    });
    if let (Some(a), Some(obj)) = (&r.arm, out.as_object_mut()) {
        obj.insert("joint_path_rad".into(), a.joint_path_rad.into());
        let mut events = serde_json::to_value(a.monitor_events).unwrap_or_default();
        if let Some(e) = events.as_object_mut() {
            e.insert("total".into(), a.monitor_events.total().into());
        }
        obj.insert("monitor_events".into(), events);
        obj.insert("arm_stopped".into(), a.stopped.into());
        obj.insert("arm_control_time_s".into(), a.control_time_s.into());
        obj.insert(
            "arm_control_share".into(),
            (a.control_time_s / a.run_wall_time_s.max(1e-9)).into(),
        );
    }
    out
}

/// A complete run: summary, per-cycle and per-motion records, and recorded frames.
#[derive(Debug, Clone, Serialize)]
pub struct Run {
    /// Summary.
    pub report: RunReport,
    /// Cycles.
    pub cycles: Vec<CycleRecord>,
    /// Motions.
    pub motions: Vec<MotionRecord>,
    /// Robot pushes planned by a robot-centric planner.
    pub robot_pushes: Vec<RobotPushRecord>,
    /// Recorded frames, when requested.
    #[serde(skip)]
    pub frames: Vec<WorldFrame>,
}

/// Observer hooks of a run (no-op defaults; `()` observes nothing).
pub trait RunObserver {
    /// A planning cycle returned.
    fn cycle_planned(&mut self, _cycle: u64, _outcome: &PlanOutcome) {}
    /// A motion was executed.
    fn motion_executed(&mut self, _record: &MotionRecord, _task: &Task) {}
    /// A robot push planned by a robot-centric planner was executed.
    fn push_executed(&mut self, _record: &RobotPushRecord, _task: &Task) {}
    /// A wall-clock instant after which the run stops ([`StopReason::Deadline`]); planning
    /// cycles are budgeted so that they end by then. `None` (the default): no deadline.
    fn deadline(&self) -> Option<Instant> {
        None
    }
}

impl RunObserver for () {}

/// Executes object motions in Γ with the closed-loop strategy (Alg. 4).
pub struct Executor<'a> {
    /// The task.
    pub task: &'a Task,
    /// The world.
    pub world: ExecutionWorld,
    /// The strategy (keeps each object's push history).
    pub strategy: ClosedLoopPusher,
    /// Parameters.
    pub params: ExecParams,
    model: RapierObjectModel,
    track_orientation: bool,
    pushing: Option<PolicyHandle>,
}

impl<'a> Executor<'a> {
    /// An executor for an episode of Γ seeded by `seed`.
    pub fn new(task: &'a Task, params: &RunParams, seed: u64) -> Self {
        Self::new_from(task, &task.initial, params, seed)
    }

    /// An executor for an episode of Γ seeded by `seed` that starts from arrangement
    /// `start` instead of the task's initial one.
    pub fn new_from(task: &'a Task, start: &State, params: &RunParams, seed: u64) -> Self {
        let mut world = ExecutionWorld::new(task, start, params.world.clone(), seed);
        if params.robot.kind == RobotKind::Panda {
            world.set_actuator(Box::new(ArmActuator::new(
                ArmTracker::new(params.robot.arm_for(task)),
                matches!(task.pusher, corral_core::scene::Pusher::Disk { .. }),
            )));
        }
        if task.transit == TransitMode::Planar {
            // the end-effector never lifts: it starts down at the robot's home pose
            let _ = world.place_lowered(home_pose(task));
        }
        let strategy = ClosedLoopPusher::new(params.strategy.clone(), params.push);
        Self::resume(task, params, world, strategy)
    }

    /// An executor that goes on with an episode of Γ: `world` and `strategy` (with the push
    /// responses it has learned) as [`Executor::into_parts`] gave them back. Lets a caller
    /// that keeps an episode between calls (an environment stepped from Python) execute
    /// plans in it.
    pub fn resume(
        task: &'a Task,
        params: &RunParams,
        world: ExecutionWorld,
        mut strategy: ClosedLoopPusher,
    ) -> Self {
        let has_poses = task
            .goal
            .terms
            .iter()
            .any(|t| matches!(t, corral_core::goal::GoalTerm::Poses { .. }));
        let track_orientation = params.exec.track_orientation.unwrap_or(has_poses);
        if track_orientation && strategy.params.orientation_weight == 0.0 {
            strategy.params.orientation_weight = 1.0;
        }
        Self {
            task,
            world,
            strategy,
            params: params.exec.clone(),
            model: RapierObjectModel::new(task, params.model.clone()),
            track_orientation,
            pushing: params.pushing_policy.clone(),
        }
    }

    /// Ends the executor and gives back the episode: the world and the strategy.
    pub fn into_parts(self) -> (ExecutionWorld, ClosedLoopPusher) {
        (self.world, self.strategy)
    }

    /// Moves the end-effector to `target`: lifted in a straight line, or along a planar
    /// collision-free path planned from the observation `obs` where the task forbids lifting
    /// (then it stays down). Returns whether it got there and is down.
    fn move_to(&mut self, obs: &State, target: Pose2) -> Result<(), LowerError> {
        if self.task.transit != TransitMode::Planar {
            self.world.transit_to(target);
            return self.world.lower();
        }
        if self.world.is_lifted() && self.world.place_lowered(self.world.pusher_pose()).is_err() {
            // lifted above an object or off the table (a monitor event's return, an object
            // that moved under it): a planar path cannot start there, so the pusher is put
            // down at the target, a straight move above the table
            self.world.transit_to(target);
            return self.world.lower();
        }
        let here = self.world.pusher_pose();
        if !self.world.is_lifted()
            && here.position().dist(target.position()) < 1e-6
            && corral_core::math::wrap_angle(here.theta - target.theta).abs() < 1e-6
        {
            // already there (a push planned from where the pusher stands)
            return Ok(());
        }
        let all: Vec<usize> = (0..self.task.len()).collect();
        let blockers = Blockers {
            task: self.task,
            state: obs,
            objects: &all,
        };
        // planned on a noisy observation: where the planned clearance finds no way in a
        // tight spot, a millimetre of it does
        let path = transit_path(&blockers, &here, &target, &TransitParams::default())
            .or_else(|| {
                let tight = TransitParams {
                    clearance: 0.001,
                    ..TransitParams::default()
                };
                transit_path(&blockers, &here, &target, &tight)
            })
            .ok_or(LowerError::NoTransitPath)?;
        self.world.slide_path(path.get(1..).unwrap_or(&[]));
        Ok(())
    }

    /// Executes a planned transit step: to its last pose (lifted, or along a planar path
    /// re-planned from the observation).
    pub fn execute_transit(&mut self, t: &Transit, obs: &State) -> bool {
        match t.path.last() {
            Some(p) if self.task.transit == TransitMode::Planar => self.move_to(obs, *p).is_ok(),
            Some(p) => {
                self.world.transit_to(*p);
                true
            }
            None => true,
        }
    }

    /// Executes a policy push (paper 000 Alg. 6 in Γ): the end-effector docks behind the
    /// observed rear object — the docking pose recomputed from the observation, the transit
    /// re-planned — and the pushing policy drives the chain along the planned path, acting
    /// on noisy observations.
    pub fn execute_policy_push(
        &mut self,
        cycle: u64,
        push: &PolicyPush,
        predicted: Option<&State>,
        obs: &mut State,
    ) -> RobotPushRecord {
        let before = self.world.true_state();
        let chain: Vec<usize> = push
            .chain
            .iter()
            .filter_map(|id| self.task.index_of(*id))
            .collect();
        let front = push.chain.last().copied();
        let record = |ex: &mut Self,
                      executed: bool,
                      blocked,
                      placed,
                      ee_path: Vec<Pose2>,
                      disturbed: Option<usize>,
                      obs: &mut State| {
            let actual = ex.world.true_state();
            *obs = ex.world.observe();
            RobotPushRecord {
                cycle,
                push: RobotPush {
                    object: front,
                    start: push.dock,
                    path: ee_path,
                },
                executed,
                blocked,
                model_gap_m: predicted.map(|p| model_gap(&before, p, &actual)),
                before: before.clone(),
                predicted: predicted.cloned(),
                actual,
                time_s: ex.world.totals().time_s,
                objects_at_goal: ex.task.goal.report(ex.task, obs).objects_at_goal(),
                chain: push.chain.clone(),
                placed: Some(placed),
                disturbed: disturbed.map(|j| ex.task.objects[j].id),
            }
        };
        let (Some(handle), Some(&rear)) = (self.pushing.clone(), chain.first()) else {
            return record(self, false, None, false, Vec::new(), None, obs);
        };
        if chain.len() != push.chain.len() {
            return record(self, false, None, false, Vec::new(), None, obs);
        }
        // a push that ends at the front object's goal pose must get there within the goal the
        // loop checks (the task's, tightened by `goal_margin` and `goal_margin_angle`), or
        // the loop would plan it again and again
        let mut follow = handle.follow.clone();
        let (Some(&f), Some(end)) = (chain.last(), push.path.last()) else {
            return record(self, false, None, false, Vec::new(), None, obs);
        };
        let strict = self.params.strict_goal(&self.task.goal);
        let mut ends_at_goal = false;
        for g in strict.pose_targets().filter(|g| g.object == f) {
            if g.pose.position().dist(end.position()) < 1e-6 {
                ends_at_goal = true;
                follow.final_position_tolerance =
                    follow.final_position_tolerance.min(g.position_tolerance);
                follow.final_angle_tolerance =
                    follow.final_angle_tolerance.min(g.rotation_tolerance);
            }
        }
        // the model may have needed a re-docking (a second push of the same chain) where Γ's
        // first push already got the front object to the end: it is not pushed again
        let p = obs.poses[f];
        let sym = self.task.objects[f].shape.symmetry;
        if p.position().dist(end.position()) <= follow.final_position_tolerance
            && symmetric_angle_diff(p.theta, end.theta, sym).abs() <= follow.final_angle_tolerance
        {
            return record(self, false, None, true, Vec::new(), None, obs);
        }
        // a correction (the front object starts near its goal pose) it was decided to make
        // goes well inside the goal, not just to its edge
        if ends_at_goal && p.position().dist(end.position()) < CORRECTION_RANGE {
            let share = self.params.policy_final_share.clamp(0.05, 1.0);
            follow.final_position_tolerance *= share;
            follow.final_angle_tolerance *= share;
        }
        // docked as planned: the planned docking heading (path-oriented, or the random one
        // PUSH fell back to) and the planned slide along the rear object's face, behind the
        // rear object where it is observed
        let dock = handle
            .policy
            .slid_dock_pose(&obs.poses[rear], push.dock.theta, push.lateral);
        if let Err(e) = self.move_to(obs, dock) {
            return record(self, false, Some(e), false, Vec::new(), None, obs);
        }
        self.world.count_push();
        let task = self.task;
        // the objects at their goals as the push begins (the chain's aside), where a longer
        // look sees them: the watch stops the push when one of them is seen moved on two
        // observations in a row (one noisy frame alone is not enough)
        let watch_m = self.params.placed_watch;
        let watched: Vec<(usize, Vec2)> = if watch_m > 0.0 {
            let look = self.world.observe_filtered(self.params.observation_frames);
            let at_goal = task.goal.report(task, &look).at_goal;
            (0..task.len())
                .filter(|j| at_goal.get(*j).copied().unwrap_or(false) && !chain.contains(j))
                .map(|j| (j, look.poses[j].position()))
                .collect()
        } else {
            Vec::new()
        };
        // the loose objects the strand watch looks after, each with the fence's room
        // (`reach_slack`) below which it is seen carried toward the edge of the reach: the
        // watch's margin, or less where the object starts with less or the model has it end
        // with less (by STRAND_MOVED, so that the noise of a look at one standing still
        // stops nothing)
        let strand_m = self.params.strand_watch;
        // which objects the observation the push begins on has at their goals (the strand and
        // near-slot watches look after the others)
        let at_goal_now = task.goal.report(task, obs).at_goal;
        let loose_now =
            |j: usize| !chain.contains(&j) && !at_goal_now.get(j).copied().unwrap_or(false);
        let slack = |j: usize, p: &Pose2| {
            strict
                .pose_targets()
                .find(|g| g.object == j)
                .map_or(f64::INFINITY, |g| {
                    corral_plan::paths::reach_slack(
                        task,
                        j,
                        p,
                        g.pose.position(),
                        g.position_tolerance,
                    )
                })
        };
        let loose: Vec<(usize, Vec2, f64)> = if strand_m >= 0.0 && task.reachable.is_some() {
            (0..task.len())
                .filter(|&j| loose_now(j))
                .map(|j| {
                    let planned = predicted.map_or(f64::INFINITY, |p| slack(j, &p.poses[j]));
                    let least = strand_m
                        .min(slack(j, &obs.poses[j]) - STRAND_MOVED)
                        .min(planned - STRAND_MOVED);
                    (j, obs.poses[j].position(), least)
                })
                .filter(|(_, _, least)| least.is_finite())
                .collect()
        } else {
            Vec::new()
        };
        // where loose object `j` is as the push begins and where the model has it end (the
        // near-slot and carry watches stop a push for one seen off the line between them)
        let course = |j: usize| {
            let here = obs.poses[j].position();
            let planned = predicted
                .and_then(|p| p.poses.get(j))
                .map_or(here, |p| p.position());
            (here, planned)
        };
        let off_course = |q: Vec2, here: Vec2, planned: Vec2, margin: f64| {
            q.dist(here) > STRAND_MOVED && point_segment_distance(q, here, planned) > margin
        };
        // the loose objects near their slots that the near-slot watch looks after: where each
        // is, where the model has it end, and its goal
        let near_m = self.params.near_watch;
        let near: Vec<(usize, Vec2, Vec2, Vec2)> = if near_m > 0.0 && !task.obstacles.is_empty() {
            strict
                .pose_targets()
                .filter(|g| loose_now(g.object))
                .filter(|g| g.object < obs.poses.len())
                .filter_map(|g| {
                    let j = g.object;
                    let goal = g.pose.position();
                    let (here, planned) = course(j);
                    (here.dist(goal) <= NEAR_SLOT).then_some((j, here, planned, goal))
                })
                .collect()
        } else {
            Vec::new()
        };
        // the loose objects the carry watch looks after: where each is and where the model has
        // it end; and the goal grid, every object's goal footprint
        let carry_m = self.params.carry_watch;
        let carry_watched = carry_m > 0.0 && task.reachable.is_some();
        let slots: Vec<Vec<corral_core::geometry::Convex>> = if carry_watched {
            strict
                .pose_targets()
                .map(|g| task.objects[g.object].shape.world_parts(&g.pose))
                .collect()
        } else {
            Vec::new()
        };
        let in_the_grid = |j: usize, p: &Pose2| {
            let parts = task.objects[j].shape.world_parts(p);
            slots.iter().any(|slot| {
                parts
                    .iter()
                    .any(|a| slot.iter().any(|b| a.distance(b) < CARRY_SLOT))
            })
        };
        let carried: Vec<(usize, Vec2, Vec2)> = if carry_watched {
            (0..task.len())
                .filter(|&j| loose_now(j))
                .map(|j| {
                    let (here, planned) = course(j);
                    (j, here, planned)
                })
                .collect()
        } else {
            Vec::new()
        };
        let seen_moved = std::cell::Cell::new(None);
        let watch = |seen: &State| {
            let moved = watched
                .iter()
                .find(|(j, p)| seen.poses[*j].position().dist(*p) > watch_m)
                .map(|(j, _)| *j)
                .or_else(|| {
                    loose
                        .iter()
                        .find(|(j, p, least)| {
                            seen.poses[*j].position().dist(*p) > STRAND_MOVED
                                && slack(*j, &seen.poses[*j]) < *least
                        })
                        .map(|(j, _, _)| *j)
                })
                .or_else(|| {
                    near.iter()
                        .find(|(j, here, planned, goal)| {
                            let q = seen.poses[*j].position();
                            q.dist(*goal) > NEAR_PLACED
                                && off_course(q, *here, *planned, near_m)
                                && !corral_plan::paths::Blockers {
                                    task,
                                    state: seen,
                                    objects: &[],
                                }
                                .object_free(
                                    *j,
                                    &seen.poses[*j],
                                    NEAR_WALL,
                                )
                        })
                        .map(|(j, ..)| *j)
                })
                .or_else(|| {
                    carried
                        .iter()
                        .find(|(j, here, planned)| {
                            let q = seen.poses[*j].position();
                            off_course(q, *here, *planned, carry_m)
                                && in_the_grid(*j, &seen.poses[*j])
                        })
                        .map(|(j, ..)| *j)
                });
            let twice = moved.filter(|j| seen_moved.get() == Some(*j));
            seen_moved.set(moved);
            twice
        };
        let out = follow_path_watched(
            &mut self.world,
            &handle.policy,
            &chain,
            &push.path,
            &follow,
            &|p| corral_plan::paths::pusher_clear_of_obstacles(task, p),
            &watch,
        );
        let stop = self.world.arm_stop().map(LowerError::Arm);
        let placed = out.end == FollowEnd::Reached && stop.is_none();
        let disturbed = match out.end {
            FollowEnd::Disturbed { object, .. } => Some(object),
            _ => None,
        };
        record(self, true, stop, placed, out.ee_path, disturbed, obs)
    }

    fn reached(&self, pose: &Pose2, wp: &Pose2, last: bool, symmetry: u32) -> bool {
        let tol = if last {
            self.params.final_tolerance
        } else {
            self.params.waypoint_tolerance
        };
        let ok = pose.position().dist(wp.position()) <= tol;
        if ok && last && self.track_orientation {
            symmetric_angle_diff(pose.theta, wp.theta, symmetry).abs()
                <= self.params.angle_tolerance
        } else {
            ok
        }
    }

    fn do_push(&mut self, cmd: &PushCommand, obs: &State) -> Option<PushRecord> {
        let here = self.world.pusher_pose();
        let cont = !self.world.is_lifted()
            && here.position().dist(cmd.start.position()) <= self.params.continuation_tolerance
            && corral_core::math::wrap_angle(here.theta - cmd.start.theta).abs() < 0.2;
        if !cont {
            if self.task.transit == TransitMode::Planar {
                // the end-effector stays on the table (paper 000's tasks), for the boundary
                // guard's pushes too: lifted there, a guard that could not lower left it
                // hovering over an object, where no later push could start
                if !self.task.pusher_may_be_at(cmd.start.position()) {
                    return None;
                }
                self.move_to(obs, cmd.start).ok()?;
            } else {
                self.world.transit_to(cmd.start);
                if self.world.lower().is_err() {
                    return None;
                }
            }
        }
        self.world.push(cmd.direction, cmd.distance);
        Some(PushRecord {
            start: cmd.start.to_array(),
            direction: cmd.direction,
            distance: cmd.distance,
            transit: !cont,
        })
    }

    /// Executes one motion from observation `obs` (updated in place) and returns its record.
    pub fn execute(
        &mut self,
        cycle: u64,
        motion: &ObjectMotion,
        guard: bool,
        obs: &mut State,
    ) -> MotionRecord {
        let task = self.task;
        let i = task.index_of(motion.object).unwrap_or(0);
        let symmetry = task.objects[i].shape.symmetry;
        let before = obs.clone();
        let predicted = self
            .model
            .simulate(&before, i, &motion.waypoints, None)
            .state;
        let mut pushes = Vec::new();
        let mut end = MotionEnd::Reached;
        let before_near = self.near_boundary(obs);
        // Alg. 4 lines 1–5: skip the object when the first push cannot start; otherwise that
        // push is the first one executed (the observation is unchanged until then)
        let first = motion
            .waypoints
            .first()
            .and_then(|w| self.strategy.next_push(task, obs, i, w).ok());
        if first.is_none() {
            end = MotionEnd::Occluded;
        } else {
            let mut first = first;
            'waypoints: for (k, wp) in motion.waypoints.iter().enumerate() {
                if k > 0 {
                    first = None; // computed for waypoint 0 only
                }
                let last = k + 1 == motion.waypoints.len();
                let mut best = obs.poses[i].position().dist(wp.position());
                let (mut n, mut stall) = (0u32, 0u32);
                while !self.reached(&obs.poses[i], wp, last, symmetry) {
                    if n >= self.params.max_pushes_per_waypoint || stall >= self.params.stall_pushes
                    {
                        end = MotionEnd::GaveUp;
                        break 'waypoints;
                    }
                    let cmd = match first.take() {
                        Some(c) => c,
                        None => match self.strategy.next_push(task, obs, i, wp) {
                            Ok(c) => c,
                            Err(_) => {
                                end = MotionEnd::GaveUp;
                                break 'waypoints;
                            }
                        },
                    };
                    let Some(rec) = self.do_push(&cmd, obs) else {
                        end = if self.world.arm_stop().is_some() {
                            MotionEnd::ArmStopped
                        } else {
                            MotionEnd::GaveUp
                        };
                        break 'waypoints;
                    };
                    pushes.push(rec);
                    // Sec. VI: a monitor stopped the push; the arm is back at its start
                    if self.world.arm_stop().is_some() {
                        *obs = self.world.observe();
                        end = MotionEnd::ArmStopped;
                        break 'waypoints;
                    }
                    let new_obs = self.world.observe();
                    self.strategy
                        .record(task, i, &cmd, &obs.poses[i], &new_obs.poses[i]);
                    *obs = new_obs;
                    n += 1;
                    // boundary monitor (Sec. VI): stop this motion as soon as an object that
                    // was inside comes near the edge; the guard then pushes it back
                    if self
                        .near_boundary(obs)
                        .iter()
                        .any(|j| !before_near.contains(j))
                    {
                        end = MotionEnd::GaveUp;
                        break 'waypoints;
                    }
                    let d = obs.poses[i].position().dist(wp.position());
                    if d < best - self.params.min_progress {
                        best = d;
                        stall = 0;
                    } else {
                        stall += 1;
                    }
                }
            }
        }
        let actual = self.world.true_state();
        let gap = model_gap(&before, &predicted, &actual);
        let objects_at_goal = task.goal.report(task, obs).objects_at_goal();
        MotionRecord {
            cycle,
            motion: motion.clone(),
            guard,
            end,
            pushes,
            before,
            predicted,
            actual,
            model_gap_m: gap,
            time_s: self.world.totals().time_s,
            objects_at_goal,
        }
    }

    /// Executes a robot push planned by a robot-centric planner: the pusher transits lifted
    /// to the start pose, lowers (if the footprint is free) and follows the path; `obs` is
    /// updated with a fresh observation.
    pub fn execute_push(
        &mut self,
        cycle: u64,
        push: &RobotPush,
        predicted: Option<&State>,
        obs: &mut State,
    ) -> RobotPushRecord {
        let before = self.world.true_state();
        let mut blocked = self.move_to(obs, push.start).err();
        let executed = blocked.is_none();
        if executed {
            self.world.push_path(&push.path);
            // a monitor stopped it on the way (the arm went back to the start)
            blocked = self.world.arm_stop().map(LowerError::Arm);
        }
        let actual = self.world.true_state();
        *obs = self.world.observe();
        RobotPushRecord {
            cycle,
            push: push.clone(),
            executed,
            blocked,
            model_gap_m: predicted.map(|p| model_gap(&before, p, &actual)),
            before,
            predicted: predicted.cloned(),
            actual,
            time_s: self.world.totals().time_s,
            objects_at_goal: self.task.goal.report(self.task, obs).objects_at_goal(),
            chain: Vec::new(),
            disturbed: None,
            placed: None,
        }
    }
    /// Indices of the objects closer to the workspace boundary than the guard margin.
    pub fn near_boundary(&self, obs: &State) -> Vec<usize> {
        let m = self.params.guard_margin * self.task.object_scale();
        (0..obs.len())
            .filter(|&j| self.task.workspace.inner_margin(obs.position(j)) < m)
            .collect()
    }

    /// Boundary guard (Sec. VI): motions that push objects near the out-of-bounds band back
    /// toward the workspace centre.
    pub fn guard_motions(&self, obs: &State) -> Vec<ObjectMotion> {
        let task = self.task;
        let scale = task.object_scale();
        let c = task.workspace.center();
        let mut out = Vec::new();
        for (j, p) in obs.poses.iter().enumerate() {
            if task.workspace.inner_margin(p.position()) < self.params.guard_margin * scale {
                let dir = (c - p.position()).normalized();
                let target = p.position() + dir * (self.params.guard_distance * scale);
                out.push(ObjectMotion {
                    object: task.objects[j].id,
                    waypoints: vec![Pose2::from_parts(target, p.theta)],
                    mode: MotionMode::Other,
                });
            }
        }
        out
    }
}

/// Executes one motion, reports it to the observer and records it; returns whether any push
/// was made.
#[allow(clippy::too_many_arguments)]
fn execute_recorded(
    ex: &mut Executor<'_>,
    cycle: u64,
    m: &ObjectMotion,
    guard: bool,
    obs: &mut State,
    observer: &mut dyn RunObserver,
    motions: &mut Vec<MotionRecord>,
    over_time: &mut Vec<(f64, f64)>,
) -> bool {
    let rec = ex.execute(cycle, m, guard, obs);
    let pushed = !rec.pushes.is_empty();
    observer.motion_executed(&rec, ex.task);
    over_time.push((
        rec.time_s,
        rec.objects_at_goal as f64 / ex.task.len() as f64,
    ));
    motions.push(rec);
    pushed
}

/// What a closed loop records while it executes.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RunRecords {
    /// Every executed motion (planned and guard motions).
    pub motions: Vec<MotionRecord>,
    /// Every robot push planned by a robot-centric planner (planned and policy pushes).
    pub robot_pushes: Vec<RobotPushRecord>,
    /// (execution time s, share of objects at goal) after each motion and push.
    pub at_goal_over_time: Vec<(f64, f64)>,
}

/// The boundary guard (Sec. VI): executes a guard motion for every object observed closer
/// to the out-of-bounds band than the guard margin ([`Executor::guard_motions`]); returns
/// whether anything was pushed.
pub fn execute_guard(
    ex: &mut Executor<'_>,
    cycle: u64,
    obs: &mut State,
    observer: &mut dyn RunObserver,
    records: &mut RunRecords,
) -> bool {
    let mut changed = false;
    for m in ex.guard_motions(obs) {
        changed |= execute_recorded(
            ex,
            cycle,
            &m,
            true,
            obs,
            observer,
            &mut records.motions,
            &mut records.at_goal_over_time,
        );
    }
    changed
}

/// Executes the steps of one planning cycle's plan in Γ as the closed loop does: object
/// motions with the closed-loop strategy, robot pushes and policy pushes (the rest of the
/// plan is dropped when a policy push fails to place its object; [`run_closed_loop`] still
/// drives its final transit home if the run then ends at the goal), transits, and the boundary
/// guard after every motion or push. Stops early at the execution time limit or at
/// `deadline`. `obs` is the observation, updated as execution goes; returns whether anything
/// was pushed.
pub fn execute_steps(
    ex: &mut Executor<'_>,
    cycle: u64,
    steps: &[PlannedStep],
    obs: &mut State,
    observer: &mut dyn RunObserver,
    records: &mut RunRecords,
    deadline: Option<Instant>,
) -> bool {
    let task = ex.task;
    let mut changed = false;
    // Sec. VI: after a monitor event the executor skips to the next object
    let mut skipped: Vec<ObjectId> = Vec::new();
    for step in steps {
        match &step.step {
            PlanStep::Motion(m) if skipped.contains(&m.object) => continue,
            PlanStep::Motion(m) => {
                changed |= execute_recorded(
                    ex,
                    cycle,
                    m,
                    false,
                    obs,
                    observer,
                    &mut records.motions,
                    &mut records.at_goal_over_time,
                );
                if records
                    .motions
                    .last()
                    .is_some_and(|r| r.end == MotionEnd::ArmStopped)
                {
                    skipped.push(m.object);
                }
            }
            PlanStep::Push(_) | PlanStep::PolicyPush(_) => {
                let rec = match &step.step {
                    PlanStep::PolicyPush(p) => {
                        ex.execute_policy_push(cycle, p, step.predicted.as_ref(), obs)
                    }
                    PlanStep::Push(p) => ex.execute_push(cycle, p, step.predicted.as_ref(), obs),
                    _ => unreachable!("matched a push above"),
                };
                changed |= rec.executed && rec.moved_anything();
                // paper 000 plans open-loop: a policy push whose placement fails in Γ
                // invalidates the rest of the plan, so the loop replans from the
                // observation
                let failed = rec.placed == Some(false);
                observer.push_executed(&rec, task);
                records
                    .at_goal_over_time
                    .push((rec.time_s, rec.objects_at_goal as f64 / task.len() as f64));
                records.robot_pushes.push(rec);
                if failed {
                    break;
                }
            }
            PlanStep::Transit(t) => {
                ex.execute_transit(t, obs);
                continue;
            }
        }
        // the boundary is monitored throughout execution (Sec. VI), not only between cycles
        changed |= execute_guard(ex, cycle, obs, observer, records);
        if ex.world.totals().time_s >= ex.params.max_execution_s
            || deadline.is_some_and(|d| Instant::now() >= d)
        {
            break;
        }
    }
    changed
}

/// A plan's final transit (Alg. 1's move to the home pose q_F) where [`execute_steps`]
/// dropped it: the plan's last push was recorded in `cycle` as a failed placement, and only
/// transits follow it. A policy push can leave its object within the goal but short of the
/// policy's end tolerances; the loop then stops at the goal, and without this the run ended
/// with the end-effector beside the last object and its travel left out the way home that
/// every other run's includes.
fn dropped_way_home(steps: &[PlannedStep], records: &RunRecords, cycle: u64) -> Option<Transit> {
    let is_push = |s: &PlannedStep| matches!(s.step, PlanStep::Push(_) | PlanStep::PolicyPush(_));
    let PlanStep::Transit(home) = &steps.last()?.step else {
        return None;
    };
    let last_push = steps.iter().rposition(is_push)?;
    if !steps[last_push + 1..]
        .iter()
        .all(|s| matches!(s.step, PlanStep::Transit(_)))
    {
        return None;
    }
    let pushes = steps.iter().filter(|s| is_push(s)).count();
    let ran: Vec<&RobotPushRecord> = records
        .robot_pushes
        .iter()
        .filter(|r| r.cycle == cycle)
        .collect();
    (ran.len() == pushes && ran.last()?.placed == Some(false)).then(|| home.clone())
}

/// Runs Alg. 1 closed loop: plan from the observation, execute every planned motion in Γ,
/// observe, replan, until the goal holds on the observation or a budget ends.
/// `planning_budget_s` limits the planner's total wall time; `record_every` > 0 records
/// frames every that many physics steps (for animations).
pub fn run_closed_loop(
    planner: &mut dyn Planner,
    task: &Task,
    seed: u64,
    planning_budget_s: f64,
    params: &RunParams,
    observer: &mut dyn RunObserver,
) -> Run {
    run_closed_loop_recorded(planner, task, seed, planning_budget_s, params, observer, 0)
}

/// [`run_closed_loop`] with frame recording.
pub fn run_closed_loop_recorded(
    planner: &mut dyn Planner,
    task: &Task,
    seed: u64,
    planning_budget_s: f64,
    params: &RunParams,
    observer: &mut dyn RunObserver,
    record_every: u32,
) -> Run {
    let started = Instant::now();
    // the loop plans for and checks a slightly stricter goal than the task's (see goal_margin)
    let mut strict = task.clone();
    strict.goal = params.exec.strict_goal(&task.goal);
    let planning_task = &strict;
    let mut ex = Executor::new(task, params, seed);
    ex.world.record_every = record_every;
    if record_every > 0 {
        ex.world.frames.push(WorldFrame {
            state: ex.world.true_state(),
            pusher: ex.world.pusher_pose(),
            lifted: true,
            arm: ex.world.arm_outline(),
        });
    }
    let frames_per_look = ex.params.observation_frames;
    let mut obs = ex.world.observe_filtered(frames_per_look);
    let mut cycles = Vec::new();
    let mut records = RunRecords::default();
    let mut planning = 0.0f64;
    let mut idle = 0u32;
    let mut cycle = 0u64;
    // the last plan's final transit home, while a failed placement has left it undriven
    let mut way_home: Option<Transit> = None;
    let stop;
    loop {
        if planning_task.goal.satisfied(planning_task, &obs) {
            // confirm with a longer look before declaring success (a robot would too): a
            // borderline object that noise put inside is re-planned
            obs = ex.world.observe_filtered(4 * frames_per_look);
            if planning_task.goal.satisfied(planning_task, &obs) {
                stop = StopReason::Goal;
                break;
            }
        }
        let deadline = observer.deadline();
        let limit = if planning >= planning_budget_s {
            Some(StopReason::PlanningBudget)
        } else if ex.world.totals().time_s >= ex.params.max_execution_s {
            Some(StopReason::ExecutionLimit)
        } else if records.motions.len() as u64 >= ex.params.max_motions {
            Some(StopReason::MotionLimit)
        } else if idle >= ex.params.max_idle_cycles {
            Some(StopReason::Stuck)
        } else if deadline.is_some_and(|d| Instant::now() >= d) {
            Some(StopReason::Deadline)
        } else {
            None
        };
        // the loop aims for the tightened goal; once it cannot get closer (a cycle changed
        // nothing, or a limit ends the run) the task's own goal is what decides, confirmed
        // with the same longer look
        if (idle > 0 || limit.is_some()) && task.goal.satisfied(task, &obs) {
            let look = ex.world.observe_filtered(4 * frames_per_look);
            if task.goal.satisfied(task, &look) {
                obs = look;
                stop = StopReason::Goal;
                break;
            }
        }
        if let Some(limit) = limit {
            stop = limit;
            break;
        }
        // the boundary guard first, then plan from what is observed
        let mut changed = execute_guard(&mut ex, cycle, &mut obs, observer, &mut records);
        if changed {
            obs = ex.world.observe_filtered(frames_per_look);
        }
        let t0 = Instant::now();
        let mut budget_s = (planning_budget_s - planning).max(0.0);
        if let Some(d) = deadline {
            budget_s = budget_s.min(d.saturating_duration_since(Instant::now()).as_secs_f64());
        }
        let budget = Budget::seconds(budget_s);
        let out = planner.solve(
            &Problem {
                task: planning_task,
                start: &obs,
                seed,
                cycle,
                pusher: Some(ex.world.pusher_pose()),
            },
            &budget,
            &mut (),
        );
        planning += t0.elapsed().as_secs_f64();
        observer.cycle_planned(cycle, &out);
        cycles.push(CycleRecord {
            status: out.status,
            motions: out.plan.motions(),
            planning_time_s: out.planning_time_s,
            start_heuristic: planning_task.goal.heuristic(planning_task, &obs),
        });
        if out.status == PlanStatus::UnsupportedTask {
            stop = StopReason::PlannerError;
            break;
        }
        if out.status == PlanStatus::GaveUp && out.plan.is_empty() {
            stop = StopReason::PlannerGaveUp;
            break;
        }
        // InvalidStart: an object is observed outside the workspace; the boundary guard
        // brings it back before the next cycle (or the idle count ends the run).
        changed |= execute_steps(
            &mut ex,
            cycle,
            &out.plan.steps,
            &mut obs,
            observer,
            &mut records,
            deadline,
        );
        way_home = dropped_way_home(&out.plan.steps, &records, cycle);
        idle = if changed { 0 } else { idle + 1 };
        cycle += 1;
        obs = ex.world.observe_filtered(frames_per_look);
    }
    // the run ends at the goal where its plan does: with the end-effector home
    if stop == StopReason::Goal {
        if let Some(t) = way_home {
            ex.execute_transit(&t, &obs);
        }
    }
    let RunRecords {
        motions,
        robot_pushes,
        at_goal_over_time: over_time,
    } = records;
    let truth = ex.world.true_state();
    let report_true = task.goal.report(task, &truth);
    let totals = ex.world.totals();
    let executed: Vec<&MotionRecord> = motions
        .iter()
        .filter(|m| m.end != MotionEnd::Occluded)
        .collect();
    let n = executed.len() as u64;
    let pushed: Vec<&RobotPushRecord> = robot_pushes.iter().filter(|p| p.executed).collect();
    let gaps: Vec<f64> = executed
        .iter()
        .map(|m| m.model_gap_m)
        .chain(pushed.iter().filter_map(|p| p.model_gap_m))
        .collect();
    let gap = if gaps.is_empty() {
        0.0
    } else {
        gaps.iter().sum::<f64>() / gaps.len() as f64
    };
    let actions = n + pushed.len() as u64;
    let report = RunReport {
        success: report_true.satisfied,
        observed_success: task.goal.satisfied(task, &obs),
        stop,
        motions: n,
        guard_motions: executed.iter().filter(|m| m.guard).count() as u64,
        skipped_motions: motions.len() as u64 - n,
        pushes: totals.pushes,
        planning_time_s: planning,
        planning_time_per_motion_s: if n > 0 { planning / n as f64 } else { planning },
        robot_pushes: pushed.len() as u64,
        planning_time_per_action_s: if actions > 0 {
            planning / actions as f64
        } else {
            planning
        },
        execution_time_s: totals.time_s,
        travel_m: totals.push_travel_m + totals.transit_travel_m,
        push_travel_m: totals.push_travel_m,
        transit_m: totals.transit_travel_m,
        jams: totals.jams,
        squeezes: totals.squeezes,
        transit_bumps: totals.transit_bumps,
        peak_force_n: totals.peak_force_n,
        objects_at_goal: report_true.objects_at_goal(),
        objects: task.len(),
        model_gap_m: gap,
        cycles: cycle,
        final_heuristic: report_true.heuristic,
        at_goal_over_time: over_time,
        model_success: cycles
            .first()
            .is_some_and(|c| c.status == PlanStatus::Exact),
        goal_pose_errors: goal_pose_errors(task, &truth),
        arm: ex.world.arm_stats().map(|a| ArmReport {
            robot: params.robot.kind.name().to_string(),
            joint_path_rad: a.joint_path_rad,
            monitor_events: a.events,
            control_steps: a.control_steps,
            control_time_s: a.control_time_s,
            run_wall_time_s: started.elapsed().as_secs_f64(),
            stopped: motions
                .iter()
                .filter(|m| m.end == MotionEnd::ArmStopped)
                .count() as u64
                + robot_pushes
                    .iter()
                    .filter(|p| matches!(p.blocked, Some(LowerError::Arm(_))))
                    .count() as u64,
        }),
    };
    if record_every > 0 {
        // the end as it is, whatever the stride
        ex.world.push_frame();
    }
    let frames = std::mem::take(&mut ex.world.frames);
    Run {
        report,
        cycles,
        motions,
        robot_pushes,
        frames,
    }
}

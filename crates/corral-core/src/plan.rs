//! Plans: what every planner produces. A [`Plan`] is a sequence of [`PlanStep`]s, so the
//! executor, metrics, renderer and service treat object-centric planners (OCP: object
//! motions) and robot-centric ones (pushes, end-effector paths with transits) alike.

use crate::math::Pose2;
use crate::scene::{ObjectId, State};
use serde::{Deserialize, Serialize};

/// How an OCP motion was generated (paper 002 Sec. V-C).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MotionMode {
    /// Mode I: ε-greedy straight line.
    StraightLine,
    /// Mode II: Soft-A* path to the optimal cell.
    SoftAStar,
    /// Any other generator (later planners, boundary guard).
    Other,
}

/// One object's desired trajectory 𝒯^i (an object-centric action).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObjectMotion {
    /// The activated object.
    pub object: ObjectId,
    /// Waypoints ŝ_1 … ŝ_K in SE(2).
    pub waypoints: Vec<Pose2>,
    /// Which exploration mode produced it.
    pub mode: MotionMode,
}

/// A robot push: the pusher goes (lifted) to `start`, lowers, and follows `path` on the table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RobotPush {
    /// The object the push is aimed at, if any.
    pub object: Option<ObjectId>,
    /// End-effector pose where the push starts.
    pub start: Pose2,
    /// End-effector poses along the push (on the table).
    pub path: Vec<Pose2>,
}

/// A pusher move between pushes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Transit {
    /// End-effector poses.
    pub path: Vec<Pose2>,
    /// Whether the pusher is lifted above the table (otherwise it moves planar and must
    /// avoid objects).
    pub lifted: bool,
}

/// A push executed by a closed-loop pushing policy (paper 000's PUSH, Alg. 6): the
/// end-effector reaches a docking pose behind the chain's rear object, then the policy drives
/// it so that the chain's front object follows `path`, one small horizon per waypoint.
///
/// A chain of one object is a single push; longer chains are nested pushes (Alg. 3): the
/// rear object pushes the next one, and so on to the front.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PolicyPush {
    /// The pushed objects in chain order, rear (touching the end-effector) first and the
    /// front object last (paper 000's list L).
    pub chain: Vec<ObjectId>,
    /// The end-effector's path to the docking pose, planned in the planner's model: a
    /// collision-free planar path where the task forbids lifting, otherwise the straight
    /// lifted move (then just the docking pose).
    pub transit: Vec<Pose2>,
    /// Docking pose of the end-effector, behind the rear object.
    pub dock: Pose2,
    /// How far `dock` is slid along the rear object's face from the centred docking pose,
    /// along the fence (m; positive to the fence's left, `dock`'s +y). 0 for a centred dock;
    /// PUSH slides the fence where the centred one would overlap a wall or a neighbour.
    /// Execution docks behind the rear object where it is observed, slid by as much.
    #[serde(default)]
    pub lateral: f64,
    /// The front object's waypoints π(t + 1/H), t = 0, 1/H, …; the last is where the push
    /// must bring it.
    pub path: Vec<Pose2>,
    /// The end-effector poses the policy produced in the planner's model (for rendering and
    /// travel; execution re-runs the policy on observations).
    pub ee_path: Vec<Pose2>,
}

/// One step of a plan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum PlanStep {
    /// Object-centric motion.
    Motion(ObjectMotion),
    /// Robot push.
    Push(RobotPush),
    /// Pusher transit.
    Transit(Transit),
    /// A push (possibly nested) by a closed-loop pushing policy.
    PolicyPush(PolicyPush),
}

/// A step with the arrangement the planner's model predicts after it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlannedStep {
    /// The step.
    #[serde(flatten)]
    pub step: PlanStep,
    /// Predicted arrangement after the step (in the planner's model).
    pub predicted: Option<State>,
}

/// A plan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct Plan {
    /// Steps in execution order.
    pub steps: Vec<PlannedStep>,
}

impl Plan {
    /// A plan of robot pushes, each with the arrangement the planner's model predicts after
    /// it (what the robot-centric planners return).
    pub fn from_pushes(pushes: impl IntoIterator<Item = (RobotPush, State)>) -> Self {
        Self {
            steps: pushes
                .into_iter()
                .map(|(u, s)| PlannedStep {
                    step: PlanStep::Push(u),
                    predicted: Some(s),
                })
                .collect(),
        }
    }

    /// Number of object-centric motions.
    pub fn motions(&self) -> usize {
        self.steps
            .iter()
            .filter(|s| matches!(s.step, PlanStep::Motion(_)))
            .count()
    }
    /// Number of robot pushes (planned pushes and policy pushes).
    pub fn pushes(&self) -> usize {
        self.steps
            .iter()
            .filter(|s| matches!(s.step, PlanStep::Push(_) | PlanStep::PolicyPush(_)))
            .count()
    }
    /// The object motions in order.
    pub fn object_motions(&self) -> impl Iterator<Item = &ObjectMotion> {
        self.steps.iter().filter_map(|s| match &s.step {
            PlanStep::Motion(m) => Some(m),
            _ => None,
        })
    }
    /// The last predicted arrangement, if any.
    pub fn final_prediction(&self) -> Option<&State> {
        self.steps.iter().rev().find_map(|s| s.predicted.as_ref())
    }
    /// Appends another plan.
    pub fn extend(&mut self, other: Plan) {
        self.steps.extend(other.steps);
    }
    /// Whether the plan has no steps.
    pub fn is_empty(&self) -> bool {
        self.steps.is_empty()
    }

    /// The end-effector poses the plan passes through, in order: each push's start and
    /// path, each policy push's transit, docking pose and the policy's path in the
    /// planner's model, each transit's path (object motions have none).
    pub fn end_effector_poses(&self) -> impl Iterator<Item = &Pose2> {
        self.steps
            .iter()
            .flat_map(|s| -> Box<dyn Iterator<Item = &Pose2> + '_> {
                match &s.step {
                    PlanStep::Push(u) => Box::new(std::iter::once(&u.start).chain(&u.path)),
                    PlanStep::PolicyPush(p) => Box::new(
                        p.transit
                            .iter()
                            .chain(std::iter::once(&p.dock))
                            .chain(&p.ee_path),
                    ),
                    PlanStep::Transit(t) => Box::new(t.path.iter()),
                    PlanStep::Motion(_) => Box::new(std::iter::empty()),
                }
            })
    }

    /// The end-effector's travel in the planner's model (m): the length of the polyline
    /// through [`Self::end_effector_poses`] — pushes and transits, paper 000's cost.
    ///
    /// ```
    /// use corral_core::math::Pose2;
    /// use corral_core::plan::{Plan, PlanStep, PlannedStep, Transit};
    /// let step = PlannedStep {
    ///     step: PlanStep::Transit(Transit {
    ///         path: vec![Pose2::new(0.0, 0.0, 0.0), Pose2::new(0.3, 0.4, 0.0)],
    ///         lifted: false,
    ///     }),
    ///     predicted: None,
    /// };
    /// assert!((Plan { steps: vec![step] }.travel() - 0.5).abs() < 1e-12);
    /// ```
    pub fn travel(&self) -> f64 {
        let mut poses = self.end_effector_poses().map(Pose2::position);
        let Some(mut at) = poses.next() else {
            return 0.0;
        };
        let mut sum = 0.0;
        for p in poses {
            sum += at.dist(p);
            at = p;
        }
        sum
    }
}

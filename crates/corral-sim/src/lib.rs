//! # corral-sim
//!
//! Physics for corral, on rapier2d (pinned) behind corral's own types.
//!
//! * [`ObjectCentricModel`] — the object-centric transition function Π of paper 002
//!   (Eq. 2): `s' = Π(s, i, 𝒯^i)`. The activated object is driven along its waypoints as a
//!   kinematic body (the virtual actuator of Sec. IV-A); the other objects react through
//!   contacts and come to rest under table friction (quasi-static).
//! * [`RapierObjectModel`] — the rapier2d implementation.
//! * [`RobotCentricModel`] / [`RapierPushModel`] — the robot-in-the-loop model (Eq. 1): the
//!   same physics with the task's pusher as the actuator; an action is a robot push.
//! * [`ExecutionWorld`] — the execution world Γ: a pusher moved by velocity commands, with
//!   per-episode randomised friction and mass and noisy observations.
//! * [`PusherActuator`] — what moves Γ's pusher: `()` the floating pusher, [`ArmActuator`] a
//!   Panda arm whose monitors can stop a push (issue 8).
//!
//! Branching is exact: every rollout builds a fresh rapier world from the stored
//! [`State`](corral_core::State) (poses only; objects are at rest between motions), so no
//! contact cache or solver warm start leaks from one branch to another, and the same input
//! gives a bit-identical output.
#![warn(missing_docs)]

mod actuator;
mod execution;
mod robot;
mod world;

pub use actuator::{ArmActuator, PusherActuator};
pub use execution::{
    DrawnMaterial, ExecutionWorld, LowerError, Span, WorldFrame, WorldParams, WorldTotals,
    BUMP_ANGLE, BUMP_POSITION, JAM_DEEPER, JAM_REST_DEPTH, JAM_RETRACT_STEPS, PUSH_ANGULAR_SPEED,
    SQUEEZE_DEPTH,
};

pub use robot::{PushEnd, PushRollout, RapierPushModel, RobotCentricModel};
pub use world::{
    resting_pose, ObjectCentricModel, PhysicsParams, RapierObjectModel, Recording, Rollout,
    RolloutEnd, TABLE_GRAVITY,
};

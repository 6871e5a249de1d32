//! # corral-arm
//!
//! Kinematic model and controller of a 7-DoF Franka Emika Panda that executes pusher motions
//! (paper 002, Sec. VI).
//!
//! * [`ArmModel`]: the Panda as data (modified DH table [`PANDA_DH`], limits
//!   [`PANDA_LIMITS`], capsules [`PANDA_CAPSULES`]) with a cylindrical [`Tool`] at the
//!   flange, placed on the table by a [`BasePose`]; forward kinematics
//!   ([`ArmModel::frames`], [`ArmModel::fk`]), the geometric [`ArmModel::jacobian`],
//!   manipulability and joint-limit cost with their gradients, self-collision distance,
//!   the pusher pose conventions ([`ArmModel::pusher_target`], [`ArmModel::pusher_pose`]).
//! * Eq. 8 ([`ArmModel::joint_velocity`]): `q̇ = J⁺ v + λ (I − J⁺J) ∇w` with
//!   `∇w = w_m ∇m − w_l ∇H` ([`ControlParams`]).
//! * [`ArmModel::ik`]: damped least squares with the same null-space term, deterministic
//!   restarts ([`IkParams`]).
//! * Monitors ([`ArmModel::check`], [`MonitorParams`], [`MonitorEvent`]): joint limits,
//!   singularity (`√det(J Jᵀ)`), self-collision.
//! * [`ArmTracker`]: what the executor calls every control tick.
//!
//! ## Frames and conventions
//!
//! Everything is in the **table frame** (corral's world frame, metres, radians; the table
//! surface is z = 0, z up). The base sits at [`BasePose`] `(x, y, z)` turned by `yaw` about
//! the vertical. The tool tip frame is the flange frame moved `tool.length` along the flange
//! z axis. A planar pusher pose `(x, y, θ)` means the tip at `(x, y, height)` with the tool
//! pointing straight down and the tool x axis at `(cos θ, sin θ, 0)`; at q = 0 the tool x axis
//! is the base x axis, at [`PANDA_READY`] it is at yaw −π/4 relative to the base.
//! Twists are `[v; ω]` of the tool tip in the table frame. Joint indices in events are
//! 0-based (0 = joint 1); capsule/frame indices are those of [`ArmModel::frames`]
//! (0 base, 1–7 links, [`FLANGE`] = 8 hand, [`TOOL`] = 9 tool).
//!
//! ## Measured
//!
//! * One [`ArmTracker::track`] control step (Eq. 8, integration, all three monitors) on the
//!   development VM (`cargo bench -p corral-arm`, `track: table pushes`: 12 pushes of
//!   10–20 cm across a 0.4 m table at 0.05 m/s, one call per 1/60 s, base from
//!   `default_base_for(0.56, 0.56)`, best of 7 sessions): ≈ 0.31 µs (0.43 µs with
//!   [`ControlParams::nullspace_period`] = 1), i.e. ≈ 0.03 % of a 1 kHz control period; it
//!   was ≈ 1.9 µs with everything recomputed every step. The saving: one kinematics pass
//!   and one `J Jᵀ` factorisation per step shared by the monitors and Eq. 8, trig by angle
//!   addition, the null-space gradient held for 10 steps, and the capsule test skipped
//!   while provably clear (≈ 1 full test per 100 steps); see [`ArmTracker::track`].
//!   A `move_to` (IK) costs ≈ 8 µs.
//! * Manipulability over a 0.45 m × 0.42 m table (tool down at 1 cm): 0.006–0.123, median
//!   0.059; threshold 0.005 (see [`MonitorParams::manipulability_min`]).
//! * Reach with the default tool pointing down: 0.27–0.80 m from the base axis; tables up
//!   to ≈ 0.45 m × 0.45 m are fully reachable from [`default_base_for`].
//! * A 10 cm push at 0.1 m/s at 1 kHz is followed within 0.1 mm.
#![warn(missing_docs)]

mod collision;
mod control;
mod ik;
mod kinematics;
mod model;
mod monitor;
mod step;
mod tracker;

pub use control::ControlParams;
pub use ik::{ArmError, IkParams};
pub use kinematics::N_FRAMES;
pub use model::{
    checked_link_pair, panda_ready, rigid_body, ArmModel, BasePose, Capsule, DhRow, JointLimits,
    Joints, Matrix6x7, Tool, FLANGE, N_JOINTS, PANDA_CAPSULES, PANDA_DH, PANDA_FLANGE,
    PANDA_IGNORED_LINK_PAIRS, PANDA_LIMITS, PANDA_READY, TOOL,
};
pub use monitor::{MonitorEvent, MonitorParams};
pub use tracker::{
    default_base_for, ArmParams, ArmStats, ArmTracker, EventCounts, MAX_TRACK_DT, REACH_MAX,
    REACH_MIN,
};

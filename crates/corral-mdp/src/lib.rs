//! # corral-mdp
//!
//! Paper 000's pushing policy with receding horizons (Song & Boularias, Sec. IV-C, Alg. 6):
//! a flat fence end-effector pushes a chain of `m` objects lined up in front of it
//! (`L = [rear object touching the fence, …, front object]`) so that the FRONT object follows
//! a path of waypoints a few centimetres apart. Each small horizon is a local Markov decision
//! process around the end-effector, solved once offline by value iteration and stored as a
//! lookup table (one per chain length `m`).
//!
//! ## What the MDP is
//!
//! Everything is expressed in the end-effector frame `E` (fence centre, `+x` the pushing
//! direction). A state is the product of
//!
//! * the **contact configuration** of the chain ([`grid::ChainGrid`]): the rear object's
//!   lateral offset from the fence centre (`m = 1`: ±3 cm at 5 mm, 13 cells; `m ≥ 2`: ±2 cm,
//!   9 cells), its angle relative to the fence folded by the shape's symmetry (10° bins: 18
//!   for a cuboid), its gap in front of the fence (`m = 1`: in contact `< 4 mm` / a little
//!   ahead `< 15 mm`; `m ≥ 2`: one bin `< 15 mm`), and for each further object its offset
//!   from the object behind it — coarser: 3 cells of 1 cm *across the face it is pushed with*
//!   (so a chain that turns as a whole keeps its cell) and 3 angle bins of 10° (±15°; chains
//!   share their orientation, as Alg. 4–5 keep the frontal object's rotation). One cell
//!   beyond each lateral edge still counts as the edge cell ([`grid::EDGE_MARGIN_CELLS`]);
//! * the **target**: the next waypoint relative to the front object, in `E`: position on a
//!   ±3 cm grid at 5 mm (13 × 13 cells) and heading relative to the front object in 10° bins
//!   folded by the symmetry (the paper's 36 arcs of the unit circle; 18 for a cuboid, whose θ
//!   and θ + π are the same pose).
//!
//! Default sizes: `m = 1` 468 configurations × 3 042 targets = 1.42 M states; `m = 2`
//! 1 458 × 3 042 = 4.44 M states. The tables hold one `u8` action per state, stored
//! PackBits-compressed (the bundled file is 2.2 MB).
//!
//! **Actions** ([`default_actions`]): 23 small end-effector motions in `E` — forward 1 and
//! 2 cm, combined with lateral shifts of ±1/±2 cm or rotations of ±5°/±10°, rotations in place,
//! lateral slides of ±1 cm and a 1 cm retreat — each executed with
//! [`ExecutionWorld::command_velocity`](corral_sim::ExecutionWorld::command_velocity) at the
//! world's push speed (turning at most [`corral_sim::PUSH_ANGULAR_SPEED`]), which settles
//! the scene afterwards.
//!
//! **Reward**: −1 per action; *goal* states (target in the centre cell or one of its four
//! neighbours, i.e. within ≈ 8 mm, and the heading in the landmark bin, within 5°) are
//! absorbing with value 0; a chain that leaves the configuration grid, or a target that
//! leaves the target grid, is an absorbing failure with value −100 (worse than any run of
//! steps at discount 0.98, whose worst value is −50).
//!
//! **Transitions** ([`train`]): first the nominal table friction, contact-friction factor and
//! mass factor of the training model are *fitted* (a 6 × 5 × 5 grid search over Γ's spans)
//! so that a set of probe pushes (single objects centred, off-centre, turned; chains of two)
//! ends, in the model, where it ends on average in the execution world Γ over 8 randomised
//! episodes. With the default Γ this gives table friction 0.30, contact friction × 0.85,
//! mass × 1.0 (the probes cannot see mass: a kinematic fence and a mass-independent table
//! friction make outcomes mass-free, so the tie-break keeps it nominal). Then, for every
//! (contact configuration, action) pair, 12 rollouts in a small world holding only the chain
//! and the fence, each with the materials drawn ±25 % around the fitted values (Γ's own spread
//! is about ±33 %; ±10 % left chains of two brittle in Γ) and the start poses drawn uniformly
//! inside the configuration's cell, give samples of the next configuration, the front
//! object's displacement and its rotation. Because the target part of the state moves
//! deterministically given that displacement and the fence's (commanded, exact) rotation, no
//! rollout is needed per target: value iteration composes each sample with every target cell
//! (with a per-sample sub-cell dither, so that small displacements are not rounded away — in
//! expectation the model is the cell average; identical samples are merged). Value iteration
//! (Jacobi sweeps, split over threads, bit-identical for any thread count) runs to a
//! max-norm residual below 0.05 (≈ 110–130 sweeps; by then under 0.02 % of the greedy actions
//! still change per sweep).
//!
//! **Following a path** ([`follow_path`], Alg. 6 lines 9–16): for each waypoint, up to
//! `steps_per_horizon` policy actions (plus one per centimetre of distance) from observations,
//! with a *carrot* (the waypoint itself, or the point 2.5 cm toward it when it lies beyond the
//! grid) as the MDP's target; an intermediate waypoint is passed as soon as the front object is
//! within the final tolerances; then fail when it is farther than ε; at the last waypoint act
//! until within 1 cm and 10° (decisions near the end and the acceptance use the mean of 3
//! observation frames). No separate alignment phase is needed: the heading is part of the
//! goal.
//!
//! Why these choices: the configuration grid holds the poses a flat fence actually produces
//! (objects flush with the fence drift laterally and turn slowly), the target grid is the
//! "small horizon" of Alg. 6, and the decomposition (rollouts per configuration, not per
//! state) cuts the paper's nine CPU hours to about 80 s on two cores (0.1 ms per rollout,
//! 0.53 M rollouts; value iteration is most of the time).
//!
//! Measured with `examples/mdp_eval.rs` (bundled policy, 50 seeds each, success = true pose
//! within 1 cm and 10°): one cuboid, waypoint 10 cm ahead: 49/50 in the noise-free model,
//! 49/50 in Γ; three waypoints on a curve: 46/50 and 46/50; chains of two, 10 cm ahead with
//! the heading kept: 50/50 and 44/50, with heading changes up to ±17°: 39/50 and 33/50.
//!
//! ```no_run
//! use corral_mdp::{train, Policy, TrainParams, TrainSetup};
//! let policy = train(&TrainSetup::default(), &TrainParams::quick(), &mut ()).unwrap();
//! policy.save(std::path::Path::new("fence.policy")).unwrap();
//! let again = Policy::load(std::path::Path::new("fence.policy")).unwrap();
//! assert_eq!(again.max_chain(), policy.max_chain());
//! ```
#![warn(missing_docs)]

mod actions;
mod fit;
mod follow;
pub mod grid;
mod physics;
mod policy;
mod train;
mod vi;

pub use actions::{default_actions, execute_action, EeAction};
pub use fit::FittedParams;
pub use follow::{
    follow_path, follow_path_guarded, follow_path_watched, model_world_params, FollowEnd,
    FollowOutcome, FollowParams,
};
pub use grid::{Cell, GridParams, GridSpec, OffGrid};
pub use policy::{ChainStats, Policy, PolicyHeader, SetupSummary, FORMAT_VERSION, MAGIC};
pub use train::{train, TrainParams, TrainProgress};

use corral_core::scene::{Pusher, Shape};
use corral_core::task::Task;
use corral_sim::WorldParams;
use thiserror::Error;

/// Errors of the MDP crate; messages name the file or field and what to do.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum MdpError {
    /// A policy file could not be read or written.
    #[error("{file}: {message}")]
    Io {
        /// File path.
        file: String,
        /// OS error.
        message: String,
    },
    /// A policy file (or byte buffer) is not a valid policy.
    #[error("{file}: not a usable corral policy file: {reason}")]
    BadFile {
        /// File path (`<bytes>` for [`Policy::from_bytes`]).
        file: String,
        /// What is wrong.
        reason: String,
    },
    /// The training setup cannot be used.
    #[error("training setup: {field}: {message}")]
    InvalidSetup {
        /// Field.
        field: String,
        /// What is wrong and how to fix it.
        message: String,
    },
    /// A training parameter is out of range.
    #[error("training parameter `{name}`: {message}")]
    InvalidParams {
        /// Parameter name.
        name: String,
        /// What is wrong and how to fix it.
        message: String,
    },
}

/// The objects and end-effector a policy is trained for, and the execution world Γ whose
/// mean behaviour the training model is fitted to.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainSetup {
    /// Footprint of every object of the chain.
    pub object: Shape,
    /// Nominal mass (kg).
    pub mass: f64,
    /// Nominal contact friction coefficient (object–object, object–pusher).
    pub friction: f64,
    /// The end-effector.
    pub pusher: Pusher,
    /// The execution world Γ the model is fitted to.
    pub world: WorldParams,
}

/// Paper 000's objects (Sec. V-B): 9.5 × 6.5 cm cuboids.
pub const PAPER_CUBOID: [f64; 2] = [0.095, 0.065];
/// The fence end-effector the bundled policy is trained for.
pub const PAPER_FENCE: Pusher = Pusher::Fence {
    width: 0.12,
    thickness: 0.01,
};

impl Default for TrainSetup {
    /// 9.5 × 6.5 cm cuboids of 0.2 kg, friction 0.5, pushed by a 12 cm fence in the default Γ.
    fn default() -> Self {
        Self {
            object: Shape::cuboid(PAPER_CUBOID[0], PAPER_CUBOID[1]),
            mass: 0.2,
            friction: 0.5,
            pusher: PAPER_FENCE,
            world: WorldParams::default(),
        }
    }
}

impl TrainSetup {
    /// The task's pusher and its first object's shape, mass and friction, in the default Γ.
    pub fn from_task(task: &Task) -> Result<Self, MdpError> {
        let o = task.objects.first().ok_or_else(|| MdpError::InvalidSetup {
            field: "objects".into(),
            message: "the task has no objects; give it at least one object to train for".into(),
        })?;
        let s = Self {
            object: o.shape.clone(),
            mass: o.mass,
            friction: o.friction,
            pusher: task.pusher,
            world: WorldParams::default(),
        };
        s.validate()?;
        Ok(s)
    }

    /// Checks that the values are usable.
    pub fn validate(&self) -> Result<(), MdpError> {
        let bad = |field: &str, message: &str| {
            Err(MdpError::InvalidSetup {
                field: field.into(),
                message: message.into(),
            })
        };
        if self.object.parts.is_empty() || self.object.area() <= 0.0 {
            return bad(
                "object",
                "the shape has no area; use a box, disk or polygon",
            );
        }
        if !(self.mass.is_finite() && self.mass > 0.0) {
            return bad("mass", "must be a positive number of kilograms");
        }
        if !(self.friction.is_finite() && self.friction >= 0.0) {
            return bad("friction", "must be a non-negative finite coefficient");
        }
        if !self.pusher.is_valid() {
            return bad(
                "pusher",
                "pusher dimensions must be positive numbers of metres",
            );
        }
        let w = &self.world;
        if !(w.dt.is_finite() && w.dt > 0.0 && w.push_speed.is_finite() && w.push_speed > 0.0) {
            return bad("world", "dt and push_speed must be positive");
        }
        Ok(())
    }
}

/// The bundled policy (`policies/fence-cuboid.policy`): [`TrainParams::default`] for
/// [`TrainSetup::default`] (9.5 × 6.5 cm cuboids, 12 cm fence), chains of 1 and 2 objects.
pub fn bundled() -> Result<Policy, MdpError> {
    static BYTES: &[u8] = include_bytes!("../../../policies/fence-cuboid.policy");
    Policy::from_bytes_named(BYTES, "bundled:policies/fence-cuboid.policy")
}

//! # corral-core
//!
//! The physics-free core of corral: planar math, scenes with typed object ids, task files
//! ([`task::TaskSpec`] → [`task::Task`]), goals with heuristics and analytic gradients,
//! plans, the [`planner::Planner`] interface with its [`planner::Budget`], and seeded
//! random streams.
//!
//! ```
//! use corral_core::task::Task;
//! let task = Task::load("ocp/sort-goals-24", Some(3)).unwrap();
//! assert_eq!(task.objects.len(), 24);
//! let h = task.goal.heuristic(&task, &task.initial);
//! assert!(h > 0.0);
//! ```
#![warn(missing_docs)]

pub mod assignment;
pub mod catalog;
pub mod error;
pub mod geometry;
pub mod goal;
pub mod math;
pub mod plan;
pub mod planner;
pub mod rng;
pub mod scene;
pub mod task;

pub use error::TaskError;
pub use math::{Pose2, Vec2};
pub use scene::{ObjectId, State};
pub use task::{Task, TaskSpec};

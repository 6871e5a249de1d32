//! # corral-plan
//!
//! Planners behind the [`corral_core::planner::Planner`] interface:
//!
//! * [`ocp`] — OCP, the object-centric planner of paper 002 (Alg. 2–3), with
//!   [`soft_astar`] (Sec. V-D);
//! * [`ils`], [`kdrrf`] and [`mcts`] — the robot-centric baselines of paper 002 Sec. VII
//!   (\[22\], \[26\], \[20\]), searching over robot pushes in the robot-in-the-loop model;
//! * [`nrs`] — NRS of paper 000 (Alg. 1–6) and its variants mono-NRS and kinodynamic RRT,
//!   pushing chains of objects with the MDP policy of `corral-mdp` along paths from
//!   [`paths`];
//! * [`model_loop`] — Alg. 1 run in the planning model Π;
//! * [`registry`] — names to constructors and parameter lists.
//!
//! ```no_run
//! use corral_core::{planner::Budget, task::Task};
//! let task = Task::load("ocp/sort-goals-24", Some(0)).unwrap();
//! let mut planner = corral_plan::registry::create("ocp", &task, &[]).unwrap();
//! let run = corral_plan::model_loop::plan_in_model(planner.as_mut(), &task, &task.initial, 0, &Budget::seconds(30.0), &mut ());
//! println!("goal reached: {}, motions: {}", run.goal_reached, run.plan.motions());
//! ```
#![warn(missing_docs)]

pub mod ils;
pub mod kdrrf;
pub mod mcts;
pub mod model_loop;
pub mod nrs;
pub mod ocp;
pub mod params;
pub mod paths;
pub mod plrs;
pub mod registry;
pub mod robot_actions;
mod rollout_memo;
pub mod soft_astar;

pub use ils::IlsPlanner;
pub use kdrrf::KdrrfPlanner;
pub use mcts::MctsPlanner;
pub use model_loop::{plan_in_model, ModelRun};
pub use nrs::{NrsPlanner, NrsVariant};
pub use ocp::OcpPlanner;
pub use params::{IlsParams, KdrrfParams, MctsParams, NrsParams, OcpParams};

//! The planner registry: names to constructors with their parameter lists.

use crate::ils::IlsPlanner;
use crate::kdrrf::KdrrfPlanner;
use crate::mcts::MctsPlanner;
use crate::ocp::OcpPlanner;
use crate::params::{IlsParams, KdrrfParams, MctsParams, OcpParams};
use corral_core::planner::{split_param, ParamError, ParamInfo, Planner};
use corral_core::task::Task;
use thiserror::Error;

/// A registered planner.
#[derive(Debug, Clone)]
pub struct PlannerInfo {
    /// Name used on the command line.
    pub name: &'static str,
    /// One line.
    pub description: &'static str,
    /// Source.
    pub paper: &'static str,
    /// Parameters.
    pub params: fn() -> Vec<ParamInfo>,
}

/// Every registered planner.
pub fn planners() -> Vec<PlannerInfo> {
    vec![PlannerInfo {
        name: "ocp",
        description: "object-centric kinodynamic planner: motion tree of object trajectories in Π, Mode I straight lines and Mode II Soft-A*",
        paper: "Ren et al., paper 002, Alg. 1–3",
        params: OcpParams::describe,
    },
    PlannerInfo {
        name: "ils",
        description: "iterated local search over robot pushes: greedy descent of the summed object-goal distance in the robot-in-the-loop model, random perturbations when stuck (needs goal regions or poses)",
        paper: "Huang, Jia, Mason, ICRA 2019 ([22] in paper 002, Sec. VII)",
        params: IlsParams::describe,
    },
    PlannerInfo {
        name: "kdrrf",
        description: "kinodynamic rapidly-exploring random forest: trees focused on different object groups grown concurrently with random robot controls through physics, progress-guided, with a dynamic planning horizon",
        paper: "Ren et al., ICRA 2023 ([26] in paper 002) and IROS 2022 ([25])",
        params: KdrrfParams::describe,
    },
    PlannerInfo {
        name: "mcts",
        description: "Monte Carlo tree search (UCT, progressive widening) over robot pushes with a hand-written rollout policy; one push per cycle; gives up by the Sec. VII-C stopping rules",
        paper: "Song et al., IROS 2020 ([20] in paper 002, Sec. VII)",
        params: MctsParams::describe,
    }]
}

/// Could not create a planner.
#[derive(Debug, Error)]
pub enum RegistryError {
    /// No planner by that name.
    #[error("unknown planner `{name}`; registered planners: {}", known.join(", "))]
    UnknownPlanner {
        /// Name given.
        name: String,
        /// Registered names.
        known: Vec<String>,
    },
    /// A bad parameter.
    #[error(transparent)]
    Param(#[from] ParamError),
}

/// OCP's parameters with `name=value` overrides applied.
pub fn ocp_params(overrides: &[String]) -> Result<OcpParams, RegistryError> {
    let mut p = OcpParams::default();
    for o in overrides {
        let (k, v) = split_param(o)?;
        p.set(k, v)?;
    }
    Ok(p)
}

/// ILS's parameters with `name=value` overrides applied.
pub fn ils_params(overrides: &[String]) -> Result<IlsParams, RegistryError> {
    let mut p = IlsParams::default();
    for o in overrides {
        let (k, v) = split_param(o)?;
        p.set(k, v)?;
    }
    Ok(p)
}

/// kdRRF's parameters with `name=value` overrides applied.
pub fn kdrrf_params(overrides: &[String]) -> Result<KdrrfParams, RegistryError> {
    let mut p = KdrrfParams::default();
    for o in overrides {
        let (k, v) = split_param(o)?;
        p.set(k, v)?;
    }
    Ok(p)
}

/// MCTS's parameters with `name=value` overrides applied.
pub fn mcts_params(overrides: &[String]) -> Result<MctsParams, RegistryError> {
    let mut p = MctsParams::default();
    for o in overrides {
        let (k, v) = split_param(o)?;
        p.set(k, v)?;
    }
    Ok(p)
}

/// Creates planner `name` for `task`, applying `name=value` parameter overrides.
///
/// ```
/// use corral_core::task::Task;
/// let task = Task::load("test/sort-4", Some(0)).unwrap();
/// let p = corral_plan::registry::create("ocp", &task, &["s_max=50".to_string()]).unwrap();
/// assert_eq!(p.name(), "ocp");
/// assert!(corral_plan::registry::create("nope", &task, &[]).is_err());
/// ```
pub fn create(
    name: &str,
    task: &Task,
    overrides: &[String],
) -> Result<Box<dyn Planner>, RegistryError> {
    match name {
        "ocp" => Ok(Box::new(OcpPlanner::new(task, ocp_params(overrides)?))),
        "ils" => Ok(Box::new(IlsPlanner::new(task, ils_params(overrides)?))),
        "kdrrf" => Ok(Box::new(KdrrfPlanner::new(task, kdrrf_params(overrides)?))),
        "mcts" => Ok(Box::new(MctsPlanner::new(task, mcts_params(overrides)?))),
        _ => Err(RegistryError::UnknownPlanner {
            name: name.to_string(),
            known: planners().iter().map(|p| p.name.to_string()).collect(),
        }),
    }
}

/// The physics model parameters (`physics.*`) planner `name` plans with after overrides:
/// Π for OCP, the robot-in-the-loop model for the others. Used to measure the model gap
/// and to animate plans with the planner's own model.
pub fn physics(
    name: &str,
    overrides: &[String],
) -> Result<corral_sim::PhysicsParams, RegistryError> {
    match name {
        "ocp" => Ok(ocp_params(overrides)?.physics),
        "ils" => Ok(ils_params(overrides)?.physics),
        "kdrrf" => Ok(kdrrf_params(overrides)?.physics),
        "mcts" => Ok(mcts_params(overrides)?.physics),
        _ => Err(RegistryError::UnknownPlanner {
            name: name.to_string(),
            known: planners().iter().map(|p| p.name.to_string()).collect(),
        }),
    }
}

/// Resolved parameter values of planner `name` after overrides (for records and `--json`).
pub fn resolved_params(
    name: &str,
    overrides: &[String],
) -> Result<Vec<(String, String)>, RegistryError> {
    match name {
        "ocp" => Ok(ocp_params(overrides)?.values()),
        "ils" => Ok(ils_params(overrides)?.values()),
        "kdrrf" => Ok(kdrrf_params(overrides)?.values()),
        "mcts" => Ok(mcts_params(overrides)?.values()),
        _ => Err(RegistryError::UnknownPlanner {
            name: name.to_string(),
            known: planners().iter().map(|p| p.name.to_string()).collect(),
        }),
    }
}

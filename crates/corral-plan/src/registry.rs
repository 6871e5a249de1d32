//! The planner registry: names to constructors with their parameter lists.

use crate::ils::IlsPlanner;
use crate::kdrrf::KdrrfPlanner;
use crate::mcts::MctsPlanner;
use crate::nrs::{NrsPlanner, NrsVariant};
use crate::ocp::OcpPlanner;
use crate::params::{IlsParams, KdrrfParams, MctsParams, NrsParams, OcpParams};
use corral_core::planner::{split_param, ParamError, ParamInfo, Planner};
use corral_core::task::Task;
use corral_mdp::{MdpError, Policy};
use std::sync::{Arc, OnceLock};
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
    },
    PlannerInfo {
        name: "nrs",
        description: "nested rearrangement search: depth-first search with backtracking over groups of objects pushed together along one RRT* path by the MDP pushing policy, docking and rendezvous poses, planar transits; plans open-loop in its model",
        paper: "Song and Boularias, paper 000, Alg. 1–6",
        params: nrs_describe,
    },
    PlannerInfo {
        name: "mono-nrs",
        description: "NRS pushing one object at a time (the powerset of Alg. 1 line 4 replaced by the singletons)",
        paper: "Song and Boularias, paper 000, Sec. V-A",
        params: nrs_describe,
    },
    PlannerInfo {
        name: "plrs",
        description: "plRS with pushing: tree search with backtracking over the order of single-object pushes along collision-free paths; objects blocking a path are first pushed to the nearest free pose",
        paper: "Krontiris and Bekris, RSS 2015 ([2] in paper 000), extended to pushing as paper 000 Sec. V-A",
        params: nrs_describe,
    },
    PlannerInfo {
        name: "krrt",
        description: "NRS with its PUSH replaced by a kinodynamic RRT over random end-effector controls simulated through physics",
        paper: "King et al., ICRA 2015 ([25] in paper 000), as paper 000 Sec. V-A uses it",
        params: nrs_describe,
    }]
}

/// The NRS family's parameters, with the `policy` file entry.
fn nrs_describe() -> Vec<ParamInfo> {
    let mut v = NrsParams::describe();
    v.push(ParamInfo {
        name: "policy",
        default: "bundled".to_string(),
        unit: "file",
        range: "a file written by `corral mdp train`",
        doc: "the MDP pushing-policy table PUSH uses (Sec. IV-C); `bundled` is policies/fence-cuboid.policy, trained for the fence pusher and the 9.5 × 6.5 cm cuboids of the nrs/* tasks",
        source: "paper 000 Sec. IV-C (trained offline, stored as a lookup table)",
    });
    v
}

fn bundled_policy() -> Result<Arc<Policy>, MdpError> {
    static BUNDLED: OnceLock<Arc<Policy>> = OnceLock::new();
    if let Some(p) = BUNDLED.get() {
        return Ok(p.clone());
    }
    let p = Arc::new(corral_mdp::bundled()?);
    Ok(BUNDLED.get_or_init(|| p).clone())
}

/// The NRS family's parameters and pushing policy after `name=value` overrides:
/// `policy=FILE` loads a table written by `corral mdp train` (`policy=bundled`, the default,
/// is the one shipped with corral).
pub fn nrs_setup(overrides: &[String]) -> Result<(NrsParams, Arc<Policy>, String), RegistryError> {
    let (p, policy) = nrs_params(overrides)?;
    let table = if policy == "bundled" {
        bundled_policy()?
    } else {
        Arc::new(Policy::load(std::path::Path::new(&policy))?)
    };
    if p.max_chain > table.max_chain() {
        return Err(RegistryError::Param(ParamError::BadValue {
            name: "max_chain".into(),
            value: p.max_chain.to_string(),
            reason: format!(
                "the pushing policy `{policy}` has tables for chains of up to {} objects; train one with `corral mdp train --max-chain {}` or lower max_chain",
                table.max_chain(),
                p.max_chain
            ),
        }));
    }
    Ok((p, table, policy))
}

/// The NRS family's parameters and the name of its policy (`bundled` or a file), without
/// loading the policy.
fn nrs_params(overrides: &[String]) -> Result<(NrsParams, String), RegistryError> {
    let mut p = NrsParams::default();
    let mut policy = "bundled".to_string();
    for o in overrides {
        let (k, v) = split_param(o)?;
        if k == "policy" {
            policy = v.to_string();
        } else {
            p.set(k, v)?;
        }
    }
    Ok((p, policy))
}

/// Whether planner `name` plans policy pushes that Γ executes with a pushing policy
/// ([`nrs_setup`] gives it).
pub fn uses_pushing_policy(name: &str) -> bool {
    nrs_variant(name).is_some()
}

fn nrs_variant(name: &str) -> Option<NrsVariant> {
    match name {
        "nrs" => Some(NrsVariant::Nrs),
        "mono-nrs" => Some(NrsVariant::MonoNrs),
        "krrt" => Some(NrsVariant::Krrt),
        "plrs" => Some(NrsVariant::Plrs),
        _ => None,
    }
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
    /// The pushing policy could not be loaded (the message names the file).
    #[error("pushing policy: {0}")]
    Policy(MdpError),
}

impl From<MdpError> for RegistryError {
    fn from(e: MdpError) -> Self {
        RegistryError::Policy(e)
    }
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
    create_with_policy(name, task, overrides).map(|(p, _)| p)
}

/// What a planner of the NRS family pushes with.
#[derive(Debug, Clone)]
pub struct PushingSetup {
    /// The planner's parameters (the policy's horizons and ε among them).
    pub params: NrsParams,
    /// The pushing policy.
    pub policy: Arc<Policy>,
}

/// [`create`], and for the NRS family also the parameters and pushing policy the planner
/// pushes with (what a closed loop needs to execute its policy pushes), loaded once.
pub fn create_with_policy(
    name: &str,
    task: &Task,
    overrides: &[String],
) -> Result<(Box<dyn Planner>, Option<PushingSetup>), RegistryError> {
    if let Some(v) = nrs_variant(name) {
        let (params, policy, _) = nrs_setup(overrides)?;
        let planner = Box::new(NrsPlanner::new(v, params.clone(), policy.clone()));
        return Ok((planner, Some(PushingSetup { params, policy })));
    }
    let planner: Box<dyn Planner> = match name {
        "ocp" => Box::new(OcpPlanner::new(task, ocp_params(overrides)?)),
        "ils" => Box::new(IlsPlanner::new(task, ils_params(overrides)?)),
        "kdrrf" => Box::new(KdrrfPlanner::new(task, kdrrf_params(overrides)?)),
        "mcts" => Box::new(MctsPlanner::new(task, mcts_params(overrides)?)),
        _ => {
            return Err(RegistryError::UnknownPlanner {
                name: name.to_string(),
                known: planners().iter().map(|p| p.name.to_string()).collect(),
            })
        }
    };
    Ok((planner, None))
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
        // the NRS family plans in the execution world with the policy's fitted parameters;
        // its predictions are recorded with each step, so the default model stands in here
        n if nrs_variant(n).is_some() => {
            nrs_params(overrides)?;
            Ok(corral_sim::PhysicsParams::default())
        }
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
        n if nrs_variant(n).is_some() => {
            let (p, _, policy) = nrs_setup(overrides)?;
            let mut v = p.values();
            v.push(("policy".to_string(), policy));
            Ok(v)
        }
        _ => Err(RegistryError::UnknownPlanner {
            name: name.to_string(),
            known: planners().iter().map(|p| p.name.to_string()).collect(),
        }),
    }
}

//! # corral (Python)
//!
//! The native module `corral._corral` of the Python package `corral`, built from the same
//! crates as the `corral` CLI: tasks ([`task::PyTask`]), planning in the physics model Π
//! ([`plan`], what `corral plan` runs), the closed loop in the execution world Γ ([`run`],
//! what `corral run` runs), and the environment core behind `corral.Env` ([`env::EnvCore`]).
//!
//! Every long call (loading, planning, running, stepping, rendering) releases the GIL
//! ([`Python::detach`]), so Python threads plan in parallel. Inputs are checked before they
//! reach the libraries, and corral's errors become `CorralError` subclasses carrying
//! corral's messages; a panic (a bug) is caught and raised as `CorralError` as well.
#![warn(missing_docs)]

mod convert;
mod env;
mod errors;
mod task;

use convert::{json_to_py, poses_to_py};
use corral_core::plan::PlanStep;
use corral_core::planner::Budget;
use corral_core::task::Task;
use corral_exec::{run_closed_loop, RunSetup};
use corral_plan::registry;
use errors::{guarded, internal_error, planner_error, task_error};
use pyo3::prelude::*;
use serde_json::{json, Value};
use task::PyTask;

/// One object motion of a plan: the object, its waypoints and Π's prediction.
#[pyclass(frozen, module = "corral", name = "Motion")]
struct PyMotion {
    object: u32,
    index: usize,
    mode: String,
    waypoints: Vec<corral_core::math::Pose2>,
    predicted: Option<Vec<corral_core::math::Pose2>>,
}

#[pymethods]
impl PyMotion {
    /// The id (task file) of the moved object.
    #[getter]
    fn object(&self) -> u32 {
        self.object
    }
    /// The index of the moved object (into `task.object_ids` and pose arrays).
    #[getter]
    fn index(&self) -> usize {
        self.index
    }
    /// How OCP generated it: `"straight-line"` (Mode I), `"soft-a-star"` (Mode II) or
    /// `"other"`.
    #[getter]
    fn mode(&self) -> &str {
        &self.mode
    }
    /// The object's waypoints: float64 array of shape `(k, 3)`, rows `(x, y, theta)`.
    #[getter]
    fn waypoints<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        poses_to_py(py, &self.waypoints).into_any()
    }
    /// Π's predicted arrangement after the motion, `(n, 3)`, or `None`.
    #[getter]
    fn predicted<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyAny>> {
        self.predicted
            .as_ref()
            .map(|p| poses_to_py(py, p).into_any())
    }
    fn __len__(&self) -> usize {
        self.waypoints.len()
    }
    fn __repr__(&self) -> String {
        format!(
            "Motion(object={}, mode={:?}, waypoints={})",
            self.object,
            self.mode,
            self.waypoints.len()
        )
    }
}

/// A plan found in the physics model Π: what `corral plan` reports.
#[pyclass(frozen, module = "corral", name = "Plan")]
struct PyPlan {
    summary: Value,
    file: Value,
    motions: Vec<Py<PyMotion>>,
    start: Vec<corral_core::math::Pose2>,
    final_state: Vec<corral_core::math::Pose2>,
}

#[pymethods]
impl PyPlan {
    /// Exact when the goal holds at the end; otherwise why planning stopped: one of
    /// `"exact"`, `"approximate"`, `"timeout"`, `"invalid-start"`, `"unsupported-task"`,
    /// `"infeasible"`, `"aborted"`, `"gave-up"`.
    #[getter]
    fn status(&self) -> String {
        self.summary["status"]
            .as_str()
            .unwrap_or_default()
            .to_string()
    }
    /// Whether the goal holds on the final arrangement (in Π).
    #[getter]
    fn goal_reached(&self) -> bool {
        self.summary["goal_reached"].as_bool().unwrap_or(false)
    }
    /// Total planner wall time (s).
    #[getter]
    fn planning_time_s(&self) -> f64 {
        self.summary["planning_time_s"].as_f64().unwrap_or(f64::NAN)
    }
    /// The object motions, in order.
    #[getter]
    fn motions(&self, py: Python<'_>) -> Vec<Py<PyMotion>> {
        self.motions.iter().map(|m| m.clone_ref(py)).collect()
    }
    /// The policy pushes (NRS family) as dicts: `chain` (object ids, rear first), `dock`,
    /// `lateral` (the dock's slide along the rear object's face, m), `transit`, `path`,
    /// `ee_path` (lists of `[x, y, theta]`) and `predicted`.
    #[getter]
    fn policy_pushes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_py(py, &self.file["policy_pushes"])
    }
    /// The arrangement planned from, `(n, 3)`.
    #[getter]
    fn start_poses<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        poses_to_py(py, &self.start).into_any()
    }
    /// Π's final arrangement, `(n, 3)`.
    #[getter]
    fn final_poses<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        poses_to_py(py, &self.final_state).into_any()
    }
    /// Planner statistics: the counters (`nodes`, `expansions`, `rollouts`, `sim_steps`,
    /// `mode1`, `mode2`, …) plus `cycles`, `planning_time_s`, `heuristic` (h of the final
    /// arrangement), `objects_at_goal`, `objects`, `motions` and `pushes` (counts).
    #[getter]
    fn statistics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let mut m = self.file["counters"]
            .as_object()
            .cloned()
            .unwrap_or_default();
        for k in [
            "cycles",
            "planning_time_s",
            "heuristic",
            "objects_at_goal",
            "objects",
            "motions",
            "pushes",
        ] {
            m.insert(k.to_string(), self.summary[k].clone());
        }
        json_to_py(py, &Value::Object(m))
    }
    /// The summary `corral plan --json` prints (same fields, same values).
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_py(py, &self.summary)
    }
    /// The plan file `corral plan --out` writes, as a dict (`corral render --plan` reads
    /// it).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_py(py, &self.file)
    }
    /// The plan file as JSON text, formatted as `corral plan --out` writes it.
    fn to_json(&self) -> PyResult<String> {
        serde_json::to_string_pretty(&self.file)
            .map_err(|e| errors::CorralError::new_err(e.to_string()))
    }
    fn __repr__(&self) -> String {
        format!(
            "Plan(task={}, planner={}, status={:?}, goal_reached={}, motions={}, planning_time_s={:.3})",
            self.summary["task"],
            self.summary["planner"],
            self.status(),
            self.goal_reached(),
            self.motions.len(),
            self.planning_time_s()
        )
    }
}

/// Checks a planning budget as the CLI does.
fn budget_of(task: &Task, budget_s: Option<f64>) -> PyResult<f64> {
    let b = budget_s.or(task.budget_s).unwrap_or(30.0);
    if !(b.is_finite() && b > 0.0) {
        return Err(planner_error(format!(
            "budget_s must be a positive number of seconds, got {b}"
        )));
    }
    Ok(b)
}

/// What `plan` computes without the GIL.
struct PlanResult {
    summary: Value,
    file: Value,
    motions: Vec<PyMotion>,
    start: Vec<corral_core::math::Pose2>,
    final_state: Vec<corral_core::math::Pose2>,
}

/// Plans `task` in the physics model Π (`corral plan`); see the Python docstring.
#[pyfunction]
#[pyo3(signature = (task, planner = "ocp".to_string(), seed = Some(0), budget_s = Some(30.0), params = Vec::new()))]
fn plan(
    py: Python<'_>,
    task: &PyTask,
    planner: String,
    seed: Option<u64>,
    budget_s: Option<f64>,
    params: Vec<String>,
) -> PyResult<PyPlan> {
    let shared = task.inner.clone();
    let r: PyResult<PlanResult> = py
        .detach(move || {
            guarded(|| {
                // `task.*` options (task.pusher=…) change the task itself, as in the CLI
                let mut task = (*shared).clone();
                let planner_params = task.apply_options(&params).map_err(planner_error)?;
                let seed = seed.unwrap_or(task.seed);
                let budget_s = budget_of(&task, budget_s)?;
                let mut p =
                    registry::create(&planner, &task, &planner_params).map_err(planner_error)?;
                let resolved =
                    registry::resolved_params(&planner, &planner_params).map_err(planner_error)?;
                let run = corral_plan::plan_in_model(
                    p.as_mut(),
                    &task,
                    &task.initial,
                    seed,
                    &Budget::seconds(budget_s),
                    &mut (),
                );
                let summary = corral_plan::model_loop::plan_summary_json(
                    &task, &planner, seed, budget_s, &run,
                );
                let file = corral_plan::model_loop::plan_file_json(
                    &task,
                    &planner,
                    seed,
                    &resolved,
                    &task.initial,
                    &run,
                );
                let motions = run
                    .plan
                    .steps
                    .iter()
                    .filter_map(|s| match &s.step {
                        PlanStep::Motion(m) => Some(PyMotion {
                            object: m.object.0,
                            index: task.index_of(m.object).unwrap_or(usize::MAX),
                            mode: json!(m.mode).as_str().unwrap_or("other").to_string(),
                            waypoints: m.waypoints.clone(),
                            predicted: s.predicted.as_ref().map(|p| p.poses.clone()),
                        }),
                        _ => None,
                    })
                    .collect();
                Ok(PlanResult {
                    summary,
                    file,
                    motions,
                    start: task.initial.poses.clone(),
                    final_state: run.final_state.poses,
                })
            })
        })
        .map_err(internal_error)?;
    let r = r?;
    let motions = r
        .motions
        .into_iter()
        .map(|m| Py::new(py, m))
        .collect::<PyResult<Vec<_>>>()?;
    Ok(PyPlan {
        summary: r.summary,
        file: r.file,
        motions,
        start: r.start,
        final_state: r.final_state,
    })
}

/// Plans and executes `task` closed loop (`corral run`); returns the `corral run --json`
/// summary.
#[pyfunction]
#[pyo3(signature = (task, planner = "ocp".to_string(), seed = Some(0), budget_s = Some(30.0), params = Vec::new()))]
fn run<'py>(
    py: Python<'py>,
    task: &PyTask,
    planner: String,
    seed: Option<u64>,
    budget_s: Option<f64>,
    params: Vec<String>,
) -> PyResult<Bound<'py, PyAny>> {
    let shared = task.inner.clone();
    let v: PyResult<Value> = py
        .detach(move || {
            guarded(|| {
                let mut task = (*shared).clone();
                task.apply_options(&params).map_err(planner_error)?;
                let seed = seed.unwrap_or(task.seed);
                let budget_s = budget_of(&task, budget_s)?;
                // `world.*`, `strategy.*`, `push.*`, `exec.*`, `model.*` configure the run,
                // the rest the planner
                let mut setup = RunSetup::new(&planner, &task, &params).map_err(planner_error)?;
                let run = run_closed_loop(
                    setup.planner.as_mut(),
                    &task,
                    seed,
                    budget_s,
                    &setup.params,
                    &mut (),
                );
                Ok(corral_exec::run_summary_json(
                    &task,
                    &planner,
                    seed,
                    budget_s,
                    &run.report,
                ))
            })
        })
        .map_err(internal_error)?;
    json_to_py(py, &v?)
}

/// The registered planners: what `corral planners --json` prints.
#[pyfunction]
fn planners<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
    let v: Vec<Value> = registry::planners()
        .iter()
        .map(|p| json!({"name": p.name, "description": p.description, "paper": p.paper, "params": (p.params)()}))
        .collect();
    json_to_py(py, &Value::Array(v))
}

/// The task catalog: what `corral tasks list --json` prints.
#[pyfunction]
fn tasks<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
    let rows: PyResult<Vec<Value>> = py
        .detach(|| {
            guarded(|| {
                corral_core::catalog::names()
                    .into_iter()
                    .map(|n| {
                        let t = Task::load(&n, None).map_err(task_error)?;
                        Ok(json!({"name": n, "description": t.description, "objects": t.len(), "classes": t.classes.len(), "budget_s": t.budget_s}))
                    })
                    .collect()
            })
        })
        .map_err(internal_error)?;
    json_to_py(py, &Value::Array(rows?))
}

/// The native module `corral._corral`.
#[pymodule]
fn _corral(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("CorralError", py.get_type::<errors::CorralError>())?;
    m.add("TaskError", py.get_type::<errors::TaskError>())?;
    m.add("PlannerError", py.get_type::<errors::PlannerError>())?;
    m.add("ActionError", py.get_type::<errors::ActionError>())?;
    m.add_class::<PyTask>()?;
    m.add_class::<PyPlan>()?;
    m.add_class::<PyMotion>()?;
    m.add_class::<env::EnvCore>()?;
    m.add_function(wrap_pyfunction!(plan, m)?)?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(planners, m)?)?;
    m.add_function(wrap_pyfunction!(tasks, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}

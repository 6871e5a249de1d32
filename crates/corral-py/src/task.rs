//! `corral.Task`: a validated task (scene, goal, initial arrangement).

use crate::convert::{json_to_py, poses_to_py, rgb_to_py, state_from_py};
use crate::errors::{guarded, internal_error, task_error};
use corral_core::scene::State;
use corral_core::task::{Task, TaskSpec};
use corral_viz::{Frame, RenderOptions};
use numpy::PyArray1;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyTuple;
use std::sync::Arc;

/// A rearrangement task: the table, the objects with their initial arrangement, the goal,
/// the pusher and the planning budget of its source paper.
///
/// Load one with `Task.load("ocp/sort-goals-24", seed=0)` (a catalog name, see
/// `corral.tasks()`) or `Task.load("my-task.toml")` (a task file, docs/task-format.md).
/// Tasks are immutable and can be shared between threads. Units are SI: metres, radians,
/// kilograms. Poses are `(x, y, theta)` rows in the order of `object_ids`.
#[pyclass(frozen, module = "corral", name = "Task")]
pub struct PyTask {
    pub inner: Arc<Task>,
}

impl PyTask {
    /// Wraps a task.
    pub fn new(task: Task) -> Self {
        Self {
            inner: Arc::new(task),
        }
    }

    fn state_arg(&self, poses: Option<&Bound<'_, PyAny>>) -> PyResult<State> {
        match poses {
            Some(p) => state_from_py(p, self.inner.len(), "poses"),
            None => Ok(self.inner.initial.clone()),
        }
    }
}

#[pymethods]
impl PyTask {
    /// Loads a task from a file path or a catalog name (`corral.tasks()` lists them).
    ///
    /// `seed` places the task's generated objects (and random goal poses); `None` takes the
    /// file's `seed`, else 0, as the CLI does. Raises `TaskError` with corral's message
    /// (the file, the field and what to change) when the task cannot be used.
    #[staticmethod]
    #[pyo3(signature = (name_or_path, seed = Some(0)))]
    fn load(py: Python<'_>, name_or_path: String, seed: Option<u64>) -> PyResult<Self> {
        let t = py
            .detach(move || guarded(|| Task::load(&name_or_path, seed)))
            .map_err(internal_error)?
            .map_err(task_error)?;
        Ok(Self::new(t))
    }

    /// Builds a task from the text of a task file (TOML, docs/task-format.md).
    #[staticmethod]
    #[pyo3(signature = (text, seed = Some(0)))]
    fn from_toml(py: Python<'_>, text: String, seed: Option<u64>) -> PyResult<Self> {
        let t = py
            .detach(move || {
                guarded(|| {
                    TaskSpec::from_toml(&text, "<string>")
                        .and_then(|s| s.validate(seed).map_err(|e| e.in_file("<string>")))
                })
            })
            .map_err(internal_error)?
            .map_err(task_error)?;
        Ok(Self::new(t))
    }

    /// The task's name.
    #[getter]
    fn name(&self) -> &str {
        &self.inner.name
    }

    /// One-line description.
    #[getter]
    fn description(&self) -> &str {
        &self.inner.description
    }

    /// The seed that placed the generated objects.
    #[getter]
    fn seed(&self) -> u64 {
        self.inner.seed
    }

    /// The planning budget of the task's source paper (s), if the file gives one.
    #[getter]
    fn budget_s(&self) -> Option<f64> {
        self.inner.budget_s
    }

    /// Number of objects.
    fn __len__(&self) -> usize {
        self.inner.len()
    }

    /// The object ids of the task file, in object order (int64 array of shape `(n,)`).
    #[getter]
    fn object_ids<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        let ids: Vec<i64> = self.inner.objects.iter().map(|o| o.id.0 as i64).collect();
        PyArray1::from_vec(py, ids)
    }

    /// The class names, in class order.
    #[getter]
    fn classes(&self) -> Vec<String> {
        self.inner.classes.iter().map(|c| c.name.clone()).collect()
    }

    /// The initial arrangement: float64 array of shape `(n, 3)`, rows `(x, y, theta)`.
    #[getter]
    fn initial_poses<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        poses_to_py(py, &self.inner.initial.poses).into_any()
    }

    /// The objects as dicts: `id`, `class`, `shape` (as in a task file), `pose`
    /// (`[x, y, theta]`, initial), `mass` (kg), `friction`.
    #[getter]
    fn objects<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let v = self.inner.describe_json();
        json_to_py(py, &v["objects"])
    }

    /// The goal: `{"terms": [...]}`, each term a dict with `kind` `"regions"` (object ids,
    /// `mode` `"any"`/`"assign"`, regions), `"poses"` (targets with object id, pose and
    /// tolerances) or `"clusters"` (hull separation `epsilon`).
    #[getter]
    fn goal<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let v = self.inner.describe_json();
        json_to_py(py, &v["goal"])
    }

    /// The table: `min`, `max` (outer rectangle, m), `out_of_bounds` (band width, m),
    /// `inner_min`, `inner_max` (where object positions must stay).
    #[getter]
    fn workspace<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let v = self.inner.describe_json();
        json_to_py(py, &v["workspace"])
    }

    /// The pusher as in a task file, e.g. `{"type": "disk", "radius": 0.01}`.
    #[getter]
    fn pusher<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let v = self.inner.describe_json();
        json_to_py(py, &v["pusher"])
    }

    /// Everything above in one dict, as the planning service's `task` method answers
    /// (docs/protocol.md).
    fn describe<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_py(py, &self.inner.describe_json())
    }

    /// The task as a task file (TOML) with every object placed explicitly: the concrete
    /// instance, as `corral tasks generate` writes it. `Task.from_toml(task.to_toml())`
    /// gives the same task back.
    fn to_toml(&self) -> String {
        self.inner.instance_spec().to_toml()
    }

    /// The goal heuristic h of an arrangement (0 at the goal for region and pose goals);
    /// `poses`: `(n, 3)` array, default the initial arrangement.
    #[pyo3(signature = (poses = None))]
    fn heuristic(&self, poses: Option<&Bound<'_, PyAny>>) -> PyResult<f64> {
        let s = self.state_arg(poses)?;
        Ok(self.inner.goal.heuristic(&self.inner, &s))
    }

    /// Whether an arrangement satisfies the goal (default: the initial arrangement).
    #[pyo3(signature = (poses = None))]
    fn goal_satisfied(&self, poses: Option<&Bound<'_, PyAny>>) -> PyResult<bool> {
        let s = self.state_arg(poses)?;
        Ok(self.inner.goal.satisfied(&self.inner, &s))
    }

    /// How many objects of an arrangement are at their goal (default: the initial one).
    #[pyo3(signature = (poses = None))]
    fn objects_at_goal(&self, poses: Option<&Bound<'_, PyAny>>) -> PyResult<usize> {
        let s = self.state_arg(poses)?;
        Ok(self.inner.goal.report(&self.inner, &s).objects_at_goal())
    }

    /// Draws an arrangement (default: the initial one) with the goal regions, as
    /// `corral render` does: a uint8 RGB array of shape `(height, width, 3)`.
    #[pyo3(signature = (poses = None, width = 640))]
    fn render<'py>(
        &self,
        py: Python<'py>,
        poses: Option<&Bound<'py, PyAny>>,
        width: u32,
    ) -> PyResult<Bound<'py, PyAny>> {
        if !(32..=8192).contains(&width) {
            return Err(PyValueError::new_err(format!(
                "width must be 32 to 8192 pixels, got {width}"
            )));
        }
        let s = self.state_arg(poses)?;
        let task = self.inner.clone();
        let (w, h, px) = py
            .detach(move || {
                guarded(|| {
                    let opts = RenderOptions {
                        width_px: width,
                        ..RenderOptions::default()
                    };
                    corral_viz::rgb_frame(&task, &Frame::new(s), &opts)
                })
            })
            .map_err(internal_error)?;
        rgb_to_py(py, w, h, px)
    }

    /// Pickling (multiprocessing, Ray): the task file as parsed (JSON, exact) and the seed.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        let py = slf.py();
        let me = slf.get();
        let spec = serde_json::to_string(&me.inner.spec)
            .map_err(|e| task_error(format!("cannot pickle the task: {e}")))?;
        let ctor = slf.get_type().getattr("_from_spec_json")?;
        let args = PyTuple::new(
            py,
            [
                spec.into_pyobject(py)?.into_any(),
                me.inner.seed.into_pyobject(py)?.into_any(),
            ],
        )?;
        PyTuple::new(py, [ctor, args.into_any()])
    }

    /// Rebuilds a pickled task (see `__reduce__`).
    #[staticmethod]
    fn _from_spec_json(py: Python<'_>, spec: String, seed: u64) -> PyResult<Self> {
        let t = py
            .detach(move || {
                guarded(|| {
                    serde_json::from_str::<TaskSpec>(&spec)
                        .map_err(|e| task_error(format!("cannot unpickle the task: {e}")))
                        .and_then(|s| s.validate(Some(seed)).map_err(task_error))
                })
            })
            .map_err(internal_error)??;
        Ok(Self::new(t))
    }

    fn __repr__(&self) -> String {
        format!(
            "Task(name={:?}, objects={}, seed={})",
            self.inner.name,
            self.inner.len(),
            self.inner.seed
        )
    }
}

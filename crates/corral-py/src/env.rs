//! The core of `corral.Env`: an episode of the execution world Γ stepped by pushes (or by
//! planning cycles of a planner). The Gymnasium-shaped wrapper (spaces, action parsing) is
//! the Python class `corral.Env` in `python/corral/_env.py`.

use crate::convert::{json_to_py, pose_to_py, poses_to_py, rgb_to_py, state_from_py};
use crate::errors::{action_error, guarded, internal_error, planner_error};
use crate::task::PyTask;
use corral_core::math::{wrap_angle, Pose2, Vec2};
use corral_core::planner::{split_param, Budget, PlanStatus, Planner, Problem};
use corral_core::scene::{Pusher, State};
use corral_core::task::Task;
use corral_exec::{execute_guard, execute_steps, Executor, RunParams, RunRecords, RunSetup};
use corral_push::{check_start, ClosedLoopPusher, PushAction, PushCommand};
use corral_sim::{ExecutionWorld, LowerError};
use corral_viz::{ArmDraw, Frame, PusherDraw, PusherShape, RenderOptions};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use serde_json::{json, Value};
use std::sync::{Arc, Mutex};
use std::time::Instant;

/// One episode of Γ.
struct Episode {
    world: ExecutionWorld,
    strategy: ClosedLoopPusher,
    /// The last observation (what the agent sees).
    obs: State,
    /// h of the true arrangement after the last step.
    h: f64,
    steps: u64,
    cycle: u64,
    planning_s: f64,
    seed: u64,
    /// The last push (object index, start pose, distance), drawn by `render`.
    last_push: Option<(usize, Pose2, f64)>,
    records: RunRecords,
}

struct Inner {
    task: Arc<Task>,
    /// The task with the loop's tightened goal, what the planner plans for (as in
    /// `corral run`).
    planning_task: Task,
    params: RunParams,
    planner: Option<Box<dyn Planner>>,
    budget_s: f64,
    max_steps: u64,
    max_push_distance: f64,
    success_reward: f64,
    next_seed: u64,
    episode: Option<Episode>,
}

/// What a reset or step gives back, computed without the GIL.
struct StepOut {
    obs: State,
    pusher: Pose2,
    truth: State,
    reward: f64,
    terminated: bool,
    truncated: bool,
    info: serde_json::Map<String, Value>,
}

fn lower_error_message(e: LowerError) -> String {
    match e {
        LowerError::Occupied(j) => {
            format!("the pusher cannot be lowered at the push start: object index {j} is under its footprint")
        }
        LowerError::Obstacle(k) => {
            format!("the pusher cannot be lowered at the push start: obstacle {k} is under its footprint")
        }
        LowerError::OffTable => "the push start is off the table".to_string(),
        LowerError::Unreachable => {
            "the push start is outside the area the task lets the pusher reach".to_string()
        }
        LowerError::NoTransitPath => "no collision-free transit path to the push start".to_string(),
        LowerError::Arm(e) => format!("the arm cannot execute the push: {e}"),
    }
}

impl Inner {
    fn out(&self, ep: &Episode, reward: f64, extra: serde_json::Map<String, Value>) -> StepOut {
        let truth = ep.world.true_state();
        let report = self.task.goal.report(&self.task, &truth);
        let terminated = report.satisfied;
        let mut truncated = self.max_steps > 0 && ep.steps >= self.max_steps;
        if self.planner.is_some() && ep.planning_s >= self.budget_s {
            truncated = true;
        }
        let totals = ep.world.totals();
        let mut info = extra;
        info.insert("step".into(), json!(ep.steps));
        info.insert("seed".into(), json!(ep.seed));
        info.insert("heuristic".into(), json!(report.heuristic));
        info.insert("objects_at_goal".into(), json!(report.objects_at_goal()));
        info.insert("goal_reached".into(), json!(report.satisfied));
        info.insert("robot_time_s".into(), json!(totals.time_s));
        info.insert("pushes".into(), json!(totals.pushes));
        info.insert("push_travel_m".into(), json!(totals.push_travel_m));
        info.insert("transit_m".into(), json!(totals.transit_travel_m));
        info.insert("planning_time_s".into(), json!(ep.planning_s));
        if let Some(a) = ep.world.arm_stats() {
            info.insert("joint_path_rad".into(), json!(a.joint_path_rad));
            info.insert("monitor_events".into(), json!(a.events.total()));
            info.insert(
                "arm_stop".into(),
                json!(ep.world.arm_stop().map(|e| e.to_string())),
            );
        }
        StepOut {
            obs: ep.obs.clone(),
            pusher: ep.world.pusher_pose(),
            truth,
            reward,
            terminated,
            truncated,
            info,
        }
    }

    fn reset(&mut self, seed: Option<u64>, start: Option<State>) -> StepOut {
        let seed = seed.unwrap_or(self.next_seed);
        self.next_seed = seed.wrapping_add(1);
        let task = self.task.clone();
        let start = start.unwrap_or_else(|| task.initial.clone());
        let mut ex = Executor::new_from(&task, &start, &self.params, seed);
        let obs = ex
            .world
            .observe_filtered(self.params.exec.observation_frames);
        let h = task.goal.heuristic(&task, &ex.world.true_state());
        let (world, strategy) = ex.into_parts();
        let ep = Episode {
            world,
            strategy,
            obs,
            h,
            steps: 0,
            cycle: 0,
            planning_s: 0.0,
            seed,
            last_push: None,
            records: RunRecords::default(),
        };
        let out = self.out(&ep, 0.0, serde_json::Map::new());
        self.episode = Some(ep);
        out
    }

    fn finish(&self, ep: &mut Episode, mut extra: serde_json::Map<String, Value>) -> StepOut {
        ep.steps += 1;
        let truth = ep.world.true_state();
        let h = self.task.goal.heuristic(&self.task, &truth);
        let mut reward = ep.h - h;
        if !reward.is_finite() {
            reward = 0.0;
        }
        ep.h = h;
        if self.task.goal.satisfied(&self.task, &truth) {
            reward += self.success_reward;
        }
        extra.insert("reward_heuristic_decrease".into(), json!(reward));
        self.out(ep, reward, extra)
    }

    fn push(
        &mut self,
        object: i64,
        alpha: f64,
        beta: f64,
        distance: f64,
    ) -> Result<StepOut, String> {
        let n = self.task.len();
        if object < 0 || object as u64 >= n as u64 {
            return Err(format!(
                "object {object} is not an object index of task {} (0 to {})",
                self.task.name,
                n - 1
            ));
        }
        if !alpha.is_finite() || !beta.is_finite() {
            return Err(format!(
                "alpha and beta must be finite angles in radians, got alpha = {alpha}, beta = {beta}"
            ));
        }
        if !(distance.is_finite() && (0.0..=self.max_push_distance).contains(&distance)) {
            return Err(format!(
                "distance must be from 0 to max_push_distance = {} m, got {distance}",
                self.max_push_distance
            ));
        }
        let i = object as usize;
        let Some(mut ep) = self.episode.take() else {
            return Err("call reset() before step()".to_string());
        };
        let task = self.task.clone();
        let u = PushAction {
            alpha: wrap_angle(alpha),
            beta: wrap_angle(beta),
        };
        let mut extra = serde_json::Map::new();
        let mut blocked = None;
        let mut start_pose = None;
        // the contact point and the start are computed on the observation, as a robot
        // would; lowering is checked against the true arrangement
        match check_start(&task, &ep.obs, i, u, &self.params.push) {
            Err(e) => blocked = Some(e.to_string()),
            Ok(start) => {
                start_pose = Some(start);
                let here = ep.world.pusher_pose();
                let cont = !ep.world.is_lifted()
                    && here.position().dist(start.position())
                        <= self.params.exec.continuation_tolerance
                    && wrap_angle(here.theta - start.theta).abs() < 0.2;
                if !cont {
                    ep.world.transit_to(start);
                    if let Err(e) = ep.world.lower() {
                        blocked = Some(lower_error_message(e));
                    }
                }
                if blocked.is_none() {
                    let before = ep.obs.poses[i];
                    ep.world.push(start.theta, distance);
                    ep.obs = ep.world.observe();
                    let cmd = PushCommand {
                        u,
                        start,
                        direction: start.theta,
                        distance,
                        predicted: before,
                    };
                    // the strategy learns the object's response (used by planner steps)
                    ep.strategy
                        .record(&task, i, &cmd, &before, &ep.obs.poses[i]);
                    ep.last_push = Some((i, start, distance));
                }
            }
        }
        if blocked.is_some() {
            ep.obs = ep.world.observe();
        }
        extra.insert("executed".into(), json!(blocked.is_none()));
        extra.insert("blocked".into(), json!(blocked));
        extra.insert(
            "push_start".into(),
            json!(start_pose.map(|p| [p.x, p.y, p.theta])),
        );
        let out = self.finish(&mut ep, extra);
        self.episode = Some(ep);
        Ok(out)
    }

    fn plan_step(&mut self) -> Result<StepOut, String> {
        let Some(mut ep) = self.episode.take() else {
            return Err("call reset() before step()".to_string());
        };
        let Some(planner) = self.planner.as_mut() else {
            self.episode = Some(ep);
            return Err(
                "the action None (a planning cycle) needs Env(..., planner_in_loop=True)"
                    .to_string(),
            );
        };
        let task = self.task.clone();
        let frames = self.params.exec.observation_frames;
        let mut ex = Executor::resume(&task, &self.params, ep.world, ep.strategy);
        let mut obs = ex.world.observe_filtered(frames);
        let cycle = ep.cycle;
        let mut changed = execute_guard(&mut ex, cycle, &mut obs, &mut (), &mut ep.records);
        if changed {
            obs = ex.world.observe_filtered(frames);
        }
        let remaining = (self.budget_s - ep.planning_s).max(0.0);
        let t0 = Instant::now();
        let out = planner.solve(
            &Problem {
                task: &self.planning_task,
                start: &obs,
                seed: ep.seed,
                cycle,
                pusher: Some(ex.world.pusher_pose()),
            },
            &Budget::seconds(remaining),
            &mut (),
        );
        ep.planning_s += t0.elapsed().as_secs_f64();
        let motions_before = ep.records.motions.len();
        let pushes_before = ep.records.robot_pushes.len();
        if out.status != PlanStatus::UnsupportedTask {
            changed |= execute_steps(
                &mut ex,
                cycle,
                &out.plan.steps,
                &mut obs,
                &mut (),
                &mut ep.records,
                None,
            );
        }
        obs = ex.world.observe_filtered(frames);
        let (world, strategy) = ex.into_parts();
        ep.world = world;
        ep.strategy = strategy;
        ep.obs = obs;
        ep.cycle += 1;
        ep.last_push = None;
        let mut extra = serde_json::Map::new();
        extra.insert("executed".into(), json!(changed));
        extra.insert("blocked".into(), Value::Null);
        extra.insert("push_start".into(), Value::Null);
        extra.insert("planner_status".into(), json!(out.status));
        extra.insert("planner_message".into(), json!(out.message));
        extra.insert("planned_motions".into(), json!(out.plan.motions()));
        extra.insert("planned_pushes".into(), json!(out.plan.pushes()));
        extra.insert(
            "executed_motions".into(),
            json!(ep.records.motions.len() - motions_before),
        );
        extra.insert(
            "executed_pushes".into(),
            json!(ep.records.robot_pushes.len() - pushes_before),
        );
        extra.insert("cycle_planning_time_s".into(), json!(out.planning_time_s));
        let out = self.finish(&mut ep, extra);
        self.episode = Some(ep);
        Ok(out)
    }

    fn render(&self, width: u32) -> (u32, u32, Vec<u8>) {
        let task = &self.task;
        let mut opts = RenderOptions {
            width_px: width,
            ..RenderOptions::default()
        };
        let Some(ep) = &self.episode else {
            return corral_viz::rgb_frame(task, &Frame::new(task.initial.clone()), &opts);
        };
        let truth = ep.world.true_state();
        let mut f = Frame::new(truth.clone());
        let shape = match task.pusher {
            Pusher::Disk { radius } => PusherShape::Disk { radius },
            Pusher::Fence { width, thickness } => PusherShape::Fence { width, thickness },
            Pusher::ThreeFinger { radius, spacing } => PusherShape::ThreeFinger { radius, spacing },
        };
        f.pusher = Some(PusherDraw {
            pose: ep.world.pusher_pose(),
            shape,
            lifted: ep.world.is_lifted(),
        });
        if let Some(points) = ep.world.arm_outline() {
            opts.include = points.clone();
            f.arm = Some(ArmDraw { points });
        }
        if let Some((i, start, d)) = ep.last_push {
            f.active = Some(i);
            f.path = vec![
                start.position(),
                start.position() + Vec2::from_angle(start.theta) * d,
            ];
        }
        let at = task.goal.report(task, &truth).objects_at_goal();
        f.caption = format!(
            "{}  step {}  {at}/{} at goal",
            task.name,
            ep.steps,
            task.len()
        );
        corral_viz::rgb_frame(task, &f, &opts)
    }
}

/// The native core of `corral.Env` (use `corral.Env`, which adds the Gymnasium spaces and
/// action parsing).
#[pyclass(frozen, module = "corral")]
pub struct EnvCore {
    inner: Mutex<Inner>,
    n: usize,
    workspace: (Vec2, Vec2),
    task: Py<PyTask>,
}

impl EnvCore {
    /// Runs `f` on the environment without the GIL (a second thread waits for the first
    /// without holding the GIL, so nothing deadlocks).
    fn with<T: Send>(&self, py: Python<'_>, f: impl FnOnce(&mut Inner) -> T + Send) -> PyResult<T> {
        py.detach(|| {
            let mut g = match self.inner.lock() {
                Ok(g) => g,
                Err(p) => p.into_inner(),
            };
            guarded(|| f(&mut g))
        })
        .map_err(internal_error)
    }
}

fn out_to_py<'py>(py: Python<'py>, o: StepOut, full: bool) -> PyResult<Bound<'py, PyTuple>> {
    let obs = PyDict::new(py);
    obs.set_item("poses", poses_to_py(py, &o.obs.poses))?;
    obs.set_item("pusher", pose_to_py(py, &o.pusher))?;
    let info = json_to_py(py, &Value::Object(o.info))?;
    if let Ok(d) = info.cast::<PyDict>() {
        d.set_item("true_poses", poses_to_py(py, &o.truth.poses))?;
    }
    if full {
        PyTuple::new(
            py,
            [
                obs.into_any(),
                o.reward.into_pyobject(py)?.into_any(),
                pyo3::types::PyBool::new(py, o.terminated)
                    .to_owned()
                    .into_any(),
                pyo3::types::PyBool::new(py, o.truncated)
                    .to_owned()
                    .into_any(),
                info,
            ],
        )
    } else {
        PyTuple::new(py, [obs.into_any(), info])
    }
}

#[pymethods]
impl EnvCore {
    /// See `corral.Env`.
    #[new]
    #[pyo3(signature = (task, planner_in_loop = false, seed = 0, planner = "ocp".to_string(), params = Vec::new(), budget_s = None, max_steps = 200, max_push_distance = 0.1, success_reward = 1.0, robot = "floating".to_string()))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        task: Bound<'_, PyTask>,
        planner_in_loop: bool,
        seed: u64,
        planner: String,
        params: Vec<String>,
        budget_s: Option<f64>,
        max_steps: u64,
        max_push_distance: f64,
        success_reward: f64,
        robot: String,
    ) -> PyResult<Self> {
        if robot != "floating" && robot != "panda" {
            return Err(PyValueError::new_err(format!(
                "robot must be \"floating\" or \"panda\", got {robot:?}"
            )));
        }
        let mut params = params;
        params.push(format!("robot.kind={robot}"));
        if !(max_push_distance.is_finite() && max_push_distance > 0.0) {
            return Err(PyValueError::new_err(format!(
                "max_push_distance must be a positive number of metres, got {max_push_distance}"
            )));
        }
        if !success_reward.is_finite() {
            return Err(PyValueError::new_err("success_reward must be finite"));
        }
        let shared = task.get().inner.clone();
        let built: PyResult<Inner> = py
            .detach(move || {
                guarded(|| {
                    let mut t = (*shared).clone();
                    t.apply_options(&params).map_err(planner_error)?;
                    let budget_s = budget_s.or(t.budget_s).unwrap_or(30.0);
                    if !(budget_s.is_finite() && budget_s > 0.0) {
                        return Err(planner_error(format!(
                            "budget_s must be a positive number of seconds, got {budget_s}"
                        )));
                    }
                    let (planner, run_params) = if planner_in_loop {
                        let s = RunSetup::new(&planner, &t, &params).map_err(planner_error)?;
                        (Some(s.planner), s.params)
                    } else {
                        let mut p = RunParams::default();
                        for o in params.iter().filter(|o| {
                            !o.trim_start()
                                .starts_with(corral_core::task::TASK_OPTION_PREFIX)
                        }) {
                            let (k, v) = split_param(o).map_err(planner_error)?;
                            if !RunParams::is_run_param(k) {
                                return Err(planner_error(format!(
                                    "`{k}` is a planner parameter, and this environment has no planner (pass planner_in_loop=True); run parameters are world.*, strategy.*, push.*, exec.*, model.*, robot.*"
                                )));
                            }
                            p.set(k, v).map_err(planner_error)?;
                        }
                        (None, p)
                    };
                    let mut planning_task = t.clone();
                    planning_task.goal = run_params.exec.strict_goal(&t.goal);
                    Ok(Inner {
                        task: Arc::new(t),
                        planning_task,
                        params: run_params,
                        planner,
                        budget_s,
                        max_steps,
                        max_push_distance,
                        success_reward,
                        next_seed: seed,
                        episode: None,
                    })
                })
            })
            .map_err(internal_error)?;
        let inner = built?;
        let n = inner.task.len();
        let workspace = (inner.task.workspace.min, inner.task.workspace.max);
        let t = if Arc::ptr_eq(&inner.task, &task.get().inner) {
            task.unbind()
        } else {
            Py::new(
                py,
                PyTask {
                    inner: inner.task.clone(),
                },
            )?
        };
        Ok(Self {
            inner: Mutex::new(inner),
            n,
            workspace,
            task: t,
        })
    }

    /// Starts an episode; returns `(obs, info)`.
    #[pyo3(signature = (seed = None, poses = None))]
    fn reset<'py>(
        &self,
        py: Python<'py>,
        seed: Option<u64>,
        poses: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let start = match poses {
            Some(p) => {
                let s = state_from_py(p, self.n, "options[\"poses\"]")?;
                let (lo, hi) = self.workspace;
                if let Some(k) = s
                    .poses
                    .iter()
                    .position(|q| q.x < lo.x || q.x > hi.x || q.y < lo.y || q.y > hi.y)
                {
                    return Err(PyValueError::new_err(format!(
                        "options[\"poses\"]: object index {k} at ({:.3}, {:.3}) is off the table [{}, {}] x [{}, {}]",
                        s.poses[k].x, s.poses[k].y, lo.x, hi.x, lo.y, hi.y
                    )));
                }
                Some(s)
            }
            None => None,
        };
        let o = self.with(py, move |e| e.reset(seed, start))?;
        out_to_py(py, o, false)
    }

    /// One push: `(obs, reward, terminated, truncated, info)`.
    fn push<'py>(
        &self,
        py: Python<'py>,
        object: i64,
        alpha: f64,
        beta: f64,
        distance: f64,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let o = self
            .with(py, move |e| e.push(object, alpha, beta, distance))?
            .map_err(action_error)?;
        out_to_py(py, o, true)
    }

    /// One planning cycle of the planner, executed in Γ.
    fn plan_step<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let o = self.with(py, |e| e.plan_step())?.map_err(action_error)?;
        out_to_py(py, o, true)
    }

    /// The current true arrangement and pusher as an RGB array `(height, width, 3)`.
    #[pyo3(signature = (width = 480))]
    fn render<'py>(&self, py: Python<'py>, width: u32) -> PyResult<Bound<'py, PyAny>> {
        if !(32..=8192).contains(&width) {
            return Err(PyValueError::new_err(format!(
                "width must be 32 to 8192 pixels, got {width}"
            )));
        }
        let (w, h, px) = self.with(py, move |e| e.render(width))?;
        rgb_to_py(py, w, h, px)
    }

    /// The task the environment runs (after `task.*` options).
    #[getter]
    fn task(&self, py: Python<'_>) -> Py<PyTask> {
        self.task.clone_ref(py)
    }

    /// Number of objects.
    #[getter]
    fn n_objects(&self) -> usize {
        self.n
    }

    /// The table's outer rectangle `((min_x, min_y), (max_x, max_y))`.
    #[getter]
    fn workspace(&self) -> ((f64, f64), (f64, f64)) {
        let (lo, hi) = self.workspace;
        ((lo.x, lo.y), (hi.x, hi.y))
    }

    /// Longest push distance an action may ask for (m).
    #[getter]
    fn max_push_distance(&self, py: Python<'_>) -> PyResult<f64> {
        self.with(py, |e| e.max_push_distance)
    }

    /// Whether a planner runs in the loop.
    #[getter]
    fn planner_in_loop(&self, py: Python<'_>) -> PyResult<bool> {
        self.with(py, |e| e.planner.is_some())
    }

    /// Whether an episode was started.
    #[getter]
    fn started(&self, py: Python<'_>) -> PyResult<bool> {
        self.with(py, |e| e.episode.is_some())
    }
}

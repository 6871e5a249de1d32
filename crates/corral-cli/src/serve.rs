//! `corral serve`: the planning service for robot stacks. JSON-RPC 2.0, one JSON object per
//! line on stdin, one per line on stdout, logs on stderr; SI units in the task file's world
//! frame. Protocol reference: docs/protocol.md.

use anyhow::Result;
use clap::Args;
use corral_core::math::Pose2;
use corral_core::planner::{Budget, Planner, Problem};
use corral_core::scene::{ObjectId, State};
use corral_core::task::Task;
use corral_plan::registry;
use corral_push::{ClosedLoopPusher, PushCommand};
use serde_json::{json, Map, Value};
use std::collections::HashMap;
use std::io::{BufRead, Write};
use std::time::Instant;

/// `corral serve …`
#[derive(Debug, Args)]
pub struct ServeArgs {
    /// Task file or catalog name.
    #[arg(long)]
    pub task: String,
    /// Planner answering `plan`.
    #[arg(long, default_value = "ocp")]
    pub planner: String,
    /// Seed for generated objects and the planner (default: the task file's `seed`, else 0).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Planner parameter override, repeatable.
    #[arg(long = "param", value_name = "NAME=VALUE")]
    pub params: Vec<String>,
}

/// JSON-RPC error codes.
pub mod code {
    /// Invalid JSON.
    pub const PARSE_ERROR: i64 = -32700;
    /// Not a valid request object.
    pub const INVALID_REQUEST: i64 = -32600;
    /// No such method.
    pub const METHOD_NOT_FOUND: i64 = -32601;
    /// Bad parameters.
    pub const INVALID_PARAMS: i64 = -32602;
}

/// An error answer.
#[derive(Debug)]
pub struct RpcError {
    code: i64,
    message: String,
    field: Option<String>,
}

fn bad(field: &str, message: impl Into<String>) -> RpcError {
    RpcError {
        code: code::INVALID_PARAMS,
        message: message.into(),
        field: Some(field.to_string()),
    }
}

/// The service state: task, planner, and each object's push history.
pub struct Service {
    task: Task,
    planner: Box<dyn Planner>,
    seed: u64,
    cycle: u64,
    pusher: ClosedLoopPusher,
    /// The last push returned for each object and the pose it was computed from.
    pending: HashMap<ObjectId, (PushCommand, Pose2)>,
    /// Set by `shutdown`.
    pub stopped: bool,
}

fn num(v: &Value, field: &str) -> Result<f64, RpcError> {
    match v.as_f64() {
        Some(x) if x.is_finite() => Ok(x),
        Some(_) => Err(bad(field, format!("`{field}` must be a finite number"))),
        None => Err(bad(field, format!("`{field}` must be a number, got {v}"))),
    }
}

fn pose3(v: &Value, field: &str) -> Result<Pose2, RpcError> {
    let a = v.as_array().filter(|a| a.len() == 3).ok_or_else(|| {
        bad(
            field,
            format!("`{field}` must be [x, y, theta] (m, m, rad)"),
        )
    })?;
    Ok(Pose2::new(
        num(&a[0], &format!("{field}[0]"))?,
        num(&a[1], &format!("{field}[1]"))?,
        num(&a[2], &format!("{field}[2]"))?,
    ))
}

fn arr(p: Pose2) -> Value {
    json!([p.x, p.y, p.theta])
}

impl Service {
    /// A service for a task.
    pub fn new(task: Task, planner: Box<dyn Planner>, seed: u64) -> Self {
        Self {
            task,
            planner,
            seed,
            cycle: 0,
            pusher: ClosedLoopPusher::default(),
            pending: HashMap::new(),
            stopped: false,
        }
    }

    /// Parses `params.objects` into an arrangement aligned with the task.
    fn objects(&self, params: &Value) -> Result<State, RpcError> {
        let list = params.get("objects").ok_or_else(|| {
            bad(
                "objects",
                "missing field `objects`: give [{id, x, y, theta}, …] for every object of the task",
            )
        })?;
        let list = list
            .as_array()
            .ok_or_else(|| bad("objects", "`objects` must be an array of {id, x, y, theta}"))?;
        let n = self.task.len();
        let mut poses: Vec<Option<Pose2>> = vec![None; n];
        for (k, o) in list.iter().enumerate() {
            let f = format!("objects[{k}]");
            if !o.is_object() {
                return Err(bad(
                    &f,
                    format!("`{f}` must be an object {{id, x, y, theta}}"),
                ));
            }
            let idv = o
                .get("id")
                .ok_or_else(|| bad(&format!("{f}.id"), format!("missing field `{f}.id`")))?;
            let id = idv
                .as_u64()
                .filter(|v| *v <= u32::MAX as u64)
                .ok_or_else(|| {
                    bad(
                        &format!("{f}.id"),
                        format!("`{f}.id` must be a non-negative integer object id, got {idv}"),
                    )
                })?;
            let i = self.task.index_of(ObjectId(id as u32)).ok_or_else(|| {
                let ids: Vec<u32> = self.task.objects.iter().map(|o| o.id.0).collect();
                bad(
                    &format!("{f}.id"),
                    format!("unknown object id {id}; the task's ids are {ids:?}"),
                )
            })?;
            let get = |name: &str| -> Result<f64, RpcError> {
                let fld = format!("{f}.{name}");
                let v = o
                    .get(name)
                    .ok_or_else(|| bad(&fld, format!("missing field `{fld}`")))?;
                num(v, &fld)
            };
            let p = Pose2::new(get("x")?, get("y")?, get("theta")?);
            if !self.task.workspace.contains_outer(p.position()) {
                let w = &self.task.workspace;
                return Err(bad(
                    &f,
                    format!("object {id} at ({:.3}, {:.3}) is off the table [{:.3}, {:.3}] × [{:.3}, {:.3}]", p.x, p.y, w.min.x, w.max.x, w.min.y, w.max.y),
                ));
            }
            if poses[i].is_some() {
                return Err(bad(&f, format!("object {id} appears twice in `objects`")));
            }
            poses[i] = Some(p);
        }
        let missing: Vec<u32> = poses
            .iter()
            .enumerate()
            .filter(|(_, p)| p.is_none())
            .map(|(i, _)| self.task.objects[i].id.0)
            .collect();
        if !missing.is_empty() {
            return Err(bad("objects", format!("`objects` does not match the task: missing ids {missing:?} (every object of the task must be reported)")));
        }
        Ok(State::new(
            poses.into_iter().map(|p| p.unwrap_or_default()).collect(),
        ))
    }

    fn object_index(&self, params: &Value) -> Result<usize, RpcError> {
        let v = params.get("object").ok_or_else(|| {
            bad(
                "object",
                "missing field `object` (the id of the object to push)",
            )
        })?;
        let id = v
            .as_u64()
            .filter(|x| *x <= u32::MAX as u64)
            .ok_or_else(|| bad("object", format!("`object` must be an object id, got {v}")))?;
        self.task
            .index_of(ObjectId(id as u32))
            .ok_or_else(|| bad("object", format!("unknown object id {id}")))
    }

    fn describe_task(&self) -> Value {
        self.task.describe_json()
    }

    fn call(&mut self, method: &str, params: &Value) -> Result<Value, RpcError> {
        match method {
            "task" => Ok(self.describe_task()),
            "check" => {
                let s = self.objects(params)?;
                let r = self.task.goal.report(&self.task, &s);
                let at: Vec<u32> = r
                    .at_goal
                    .iter()
                    .enumerate()
                    .filter(|(_, b)| **b)
                    .map(|(i, _)| self.task.objects[i].id.0)
                    .collect();
                Ok(
                    json!({"goal_reached": r.satisfied, "heuristic": r.heuristic, "objects_at_goal": r.objects_at_goal(), "at_goal": at}),
                )
            }
            "plan" => {
                let s = self.objects(params)?;
                let budget_s = match params.get("budget_s") {
                    None | Some(Value::Null) => self.task.budget_s.unwrap_or(30.0),
                    Some(v) => {
                        let b = num(v, "budget_s")?;
                        if b <= 0.0 {
                            return Err(bad("budget_s", "`budget_s` must be positive (seconds)"));
                        }
                        b
                    }
                };
                let t0 = Instant::now();
                let out = self.planner.solve(
                    &Problem {
                        task: &self.task,
                        start: &s,
                        seed: self.seed,
                        cycle: self.cycle,
                        pusher: None,
                    },
                    &Budget::seconds(budget_s),
                    &mut (),
                );
                self.cycle += 1;
                let end = out.plan.final_prediction().cloned().unwrap_or(s);
                let motions: Vec<Value> = out
                    .plan
                    .object_motions()
                    .map(|m| json!({"object": m.object.0, "waypoints": m.waypoints.iter().map(|w| arr(*w)).collect::<Vec<_>>(), "mode": m.mode}))
                    .collect();
                // robot-centric planners (kdrrf, mcts, ils) plan the pusher's own pushes: the
                // robot lowers the pusher at `start` and follows `path`
                let robot_pushes: Vec<Value> = out
                    .plan
                    .steps
                    .iter()
                    .filter_map(|st| match &st.step {
                        corral_core::plan::PlanStep::Push(u) => Some(json!({
                            "object": u.object.map(|o| o.0), "start": arr(u.start),
                            "path": u.path.iter().map(|w| arr(*w)).collect::<Vec<_>>(),
                            "predicted": st.predicted.as_ref().map(|p| p.poses.iter().map(|q| arr(*q)).collect::<Vec<_>>()),
                        })),
                        _ => None,
                    })
                    .collect();
                // NRS and its variants plan policy pushes: the robot docks behind the chain
                // and runs the pushing policy so the front object follows `path`
                let policy_pushes = crate::commands::policy_pushes_json(&out.plan);
                Ok(json!({
                    "status": out.status, "goal_reached": self.task.goal.satisfied(&self.task, &end), "motions": motions,
                    "robot_pushes": robot_pushes, "policy_pushes": policy_pushes,
                    "planning_time_s": t0.elapsed().as_secs_f64(), "heuristic": out.heuristic, "message": out.message,
                }))
            }
            "push" => {
                let s = self.objects(params)?;
                let i = self.object_index(params)?;
                let target = pose3(
                    params.get("target").ok_or_else(|| {
                        bad(
                            "target",
                            "missing field `target` ([x, y, theta] of the waypoint)",
                        )
                    })?,
                    "target",
                )?;
                let executed = match params.get("executed") {
                    None => true,
                    Some(v) => v
                        .as_bool()
                        .ok_or_else(|| bad("executed", "`executed` must be true or false"))?,
                };
                let id = self.task.objects[i].id;
                // learn from the previous push on this object, now that its outcome is observed
                if let Some((cmd, before)) = self.pending.remove(&id) {
                    if executed {
                        self.pusher
                            .record(&self.task, i, &cmd, &before, &s.poses[i]);
                    }
                }
                match self.pusher.next_push(&self.task, &s, i, &target) {
                    Ok(cmd) => {
                        self.pending.insert(id, (cmd, s.poses[i]));
                        Ok(json!({
                            "feasible": true, "start": [cmd.start.x, cmd.start.y], "direction": cmd.direction, "distance": cmd.distance,
                            "start_pose": arr(cmd.start), "alpha": cmd.u.alpha, "beta": cmd.u.beta, "predicted": arr(cmd.predicted),
                            "pushes_learned": self.pusher.history_len(id),
                        }))
                    }
                    Err(e) => Ok(json!({"feasible": false, "reason": e.to_string()})),
                }
            }
            "shutdown" => {
                self.stopped = true;
                Ok(json!({"ok": true}))
            }
            other => Err(RpcError {
                code: code::METHOD_NOT_FOUND,
                message: format!(
                    "unknown method `{other}`; methods are task, plan, push, check, shutdown"
                ),
                field: None,
            }),
        }
    }

    /// Handles one line; returns the response line, or `None` for a notification.
    pub fn handle_line(&mut self, line: &str) -> Option<String> {
        let reply = |id: Value, r: Result<Value, RpcError>| -> String {
            let v = match r {
                Ok(result) => json!({"jsonrpc": "2.0", "id": id, "result": result}),
                Err(e) => {
                    let mut err = Map::new();
                    err.insert("code".into(), json!(e.code));
                    err.insert("message".into(), json!(e.message));
                    if let Some(f) = e.field {
                        err.insert("data".into(), json!({"field": f}));
                    }
                    json!({"jsonrpc": "2.0", "id": id, "error": err})
                }
            };
            v.to_string()
        };
        let req: Value = match serde_json::from_str(line) {
            Ok(v) => v,
            Err(e) => {
                let nonfinite = ["NaN", "Infinity", "-Infinity"]
                    .iter()
                    .any(|t| line.contains(t));
                let msg = if nonfinite {
                    "NaN and Infinity are not valid JSON numbers; send finite numbers (m, rad)"
                        .to_string()
                } else {
                    format!("invalid JSON: {e}")
                };
                return Some(reply(
                    Value::Null,
                    Err(RpcError {
                        code: code::PARSE_ERROR,
                        message: msg,
                        field: None,
                    }),
                ));
            }
        };
        let Some(obj) = req.as_object() else {
            return Some(reply(
                Value::Null,
                Err(RpcError {
                    code: code::INVALID_REQUEST,
                    message: "a request must be a JSON object".into(),
                    field: None,
                }),
            ));
        };
        let id = obj.get("id").cloned();
        let rid = id.clone().unwrap_or(Value::Null);
        if obj.get("jsonrpc").and_then(|v| v.as_str()) != Some("2.0") {
            return Some(reply(
                rid,
                Err(RpcError {
                    code: code::INVALID_REQUEST,
                    message: "`jsonrpc` must be \"2.0\"".into(),
                    field: Some("jsonrpc".into()),
                }),
            ));
        }
        let Some(method) = obj.get("method").and_then(|m| m.as_str()) else {
            return Some(reply(
                rid,
                Err(RpcError {
                    code: code::INVALID_REQUEST,
                    message: "missing `method` (a string)".into(),
                    field: Some("method".into()),
                }),
            ));
        };
        let empty = Value::Object(Map::new());
        let params = obj.get("params").unwrap_or(&empty);
        if !params.is_object() {
            return Some(reply(
                rid,
                Err(RpcError {
                    code: code::INVALID_PARAMS,
                    message: "`params` must be an object".into(),
                    field: Some("params".into()),
                }),
            ));
        }
        let t0 = Instant::now();
        let result = self.call(method, params);
        match &result {
            Ok(_) => eprintln!(
                "corral serve: {method} ok in {:.1} ms",
                t0.elapsed().as_secs_f64() * 1e3
            ),
            Err(e) => eprintln!("corral serve: {method} error {}: {}", e.code, e.message),
        }
        id.map(|id| reply(id, result))
    }
}

/// Runs the service on stdin/stdout until `shutdown` or end of input.
pub fn serve(a: ServeArgs) -> Result<()> {
    let task = Task::load(&a.task, a.seed)?;
    let seed = task.seed;
    let planner = registry::create(&a.planner, &task, &a.params)?;
    eprintln!("corral serve: task {} ({} objects), planner {}, seed {}; JSON-RPC 2.0, one object per line", task.name, task.len(), a.planner, seed);
    let mut svc = Service::new(task, planner, seed);
    let stdin = std::io::stdin();
    let mut out = std::io::stdout().lock();
    for line in stdin.lock().lines() {
        let line = line?;
        if line.trim().is_empty() {
            continue;
        }
        if let Some(resp) = svc.handle_line(&line) {
            writeln!(out, "{resp}")?;
            out.flush()?;
        }
        if svc.stopped {
            break;
        }
    }
    eprintln!("corral serve: bye");
    Ok(())
}

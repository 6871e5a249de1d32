//! The planning service driven as a subprocess: a full closed loop in which this test plays
//! the robot (with the execution world Γ), then every kind of bad input.

use corral_core::math::Pose2;
use corral_core::task::Task;
use corral_sim::{ExecutionWorld, WorldParams};
use serde_json::{json, Value};
use std::io::{BufRead, BufReader, Write};
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};

struct Svc {
    child: Child,
    stdin: ChildStdin,
    stdout: BufReader<ChildStdout>,
    next_id: u64,
}

impl Svc {
    fn start(task: &str) -> Svc {
        Self::start_with(task, &[])
    }
    fn start_with(task: &str, extra: &[&str]) -> Svc {
        let mut child = Command::new(env!("CARGO_BIN_EXE_corral"))
            .args(["serve", "--task", task, "--seed", "0"])
            .args(extra)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .expect("start corral serve");
        let stdin = child.stdin.take().unwrap();
        let stdout = BufReader::new(child.stdout.take().unwrap());
        Svc {
            child,
            stdin,
            stdout,
            next_id: 1,
        }
    }
    fn raw(&mut self, line: &str) -> Value {
        writeln!(self.stdin, "{line}").unwrap();
        self.stdin.flush().unwrap();
        let mut resp = String::new();
        self.stdout.read_line(&mut resp).unwrap();
        serde_json::from_str(&resp).unwrap_or_else(|e| panic!("not JSON ({e}): {resp}"))
    }
    fn call(&mut self, method: &str, params: Value) -> Value {
        let id = self.next_id;
        self.next_id += 1;
        let r = self.raw(
            &json!({"jsonrpc": "2.0", "id": id, "method": method, "params": params}).to_string(),
        );
        assert_eq!(r["id"], id);
        assert_eq!(r["jsonrpc"], "2.0");
        r
    }
    fn ok(&mut self, method: &str, params: Value) -> Value {
        let r = self.call(method, params);
        assert!(r.get("error").is_none(), "{method} failed: {r}");
        r["result"].clone()
    }
}

fn objects_json(task: &Task, s: &corral_core::scene::State) -> Value {
    Value::Array(
        task.objects
            .iter()
            .zip(&s.poses)
            .map(|(o, p)| json!({"id": o.id.0, "x": p.x, "y": p.y, "theta": p.theta}))
            .collect(),
    )
}

#[test]
fn a_robot_closes_the_loop_through_the_service() {
    let task = Task::load("test/sort-4", Some(0)).unwrap();
    let mut svc = Svc::start("test/sort-4");
    let t = svc.ok("task", json!({}));
    assert_eq!(t["objects"].as_array().unwrap().len(), task.len());
    assert!(t["workspace"]["min"].is_array() && t["pusher"]["type"] == "disk");
    assert!(t["goal"]["terms"].as_array().unwrap().len() >= 2);
    let mut world = ExecutionWorld::new(&task, &task.initial, WorldParams::default(), 3);
    let mut learned = 0;
    let mut reached = false;
    for _cycle in 0..40 {
        let obs = world.observe_filtered(4);
        let c = svc.ok("check", json!({"objects": objects_json(&task, &obs)}));
        if c["goal_reached"] == true {
            reached = true;
            break;
        }
        let plan = svc.ok(
            "plan",
            json!({"objects": objects_json(&task, &obs), "budget_s": 5.0}),
        );
        assert!(plan["planning_time_s"].as_f64().unwrap() >= 0.0);
        for m in plan["motions"].as_array().unwrap() {
            let id = m["object"].as_u64().unwrap();
            let i = task.index_of(corral_core::ObjectId(id as u32)).unwrap();
            let wps = m["waypoints"].as_array().unwrap();
            'wp: for (k, w) in wps.iter().enumerate() {
                let wp = Pose2::new(
                    w[0].as_f64().unwrap(),
                    w[1].as_f64().unwrap(),
                    w[2].as_f64().unwrap(),
                );
                let tol = if k + 1 == wps.len() { 0.01 } else { 0.02 };
                for _ in 0..12 {
                    let obs = world.observe();
                    if obs.poses[i].position().dist(wp.position()) < tol {
                        continue 'wp;
                    }
                    let p = svc.ok("push", json!({"objects": objects_json(&task, &obs), "object": id, "target": [wp.x, wp.y, wp.theta]}));
                    if p["feasible"] != true {
                        assert!(p["reason"].is_string());
                        break 'wp;
                    }
                    learned = learned.max(p["pushes_learned"].as_u64().unwrap());
                    let s = p["start"].as_array().unwrap();
                    let dir = p["direction"].as_f64().unwrap();
                    world.transit_to(Pose2::new(
                        s[0].as_f64().unwrap(),
                        s[1].as_f64().unwrap(),
                        dir,
                    ));
                    if world.lower().is_err() {
                        break 'wp;
                    }
                    world.push(dir, p["distance"].as_f64().unwrap());
                }
            }
        }
    }
    assert!(reached, "the robot loop did not reach the goal");
    assert!(
        task.goal.satisfied(&task, &world.true_state())
            || task
                .goal
                .report(&task, &world.true_state())
                .objects_at_goal()
                >= 3
    );
    assert!(learned > 0, "the service never learned from a push");
    assert_eq!(svc.ok("shutdown", json!({}))["ok"], true);
    let status = svc.child.wait().unwrap();
    assert!(status.success());
}

#[test]
fn every_bad_input_gets_an_error_and_the_service_keeps_serving() {
    let task = Task::load("test/sort-4", Some(0)).unwrap();
    let good = objects_json(&task, &task.initial);
    let mut svc = Svc::start("test/sort-4");
    let err = |r: &Value, code: i64, needle: &str| {
        let e = &r["error"];
        assert_eq!(e["code"], code, "{r}");
        let msg = e["message"].as_str().unwrap();
        assert!(msg.contains(needle), "message `{msg}` lacks `{needle}`");
    };
    let r = svc.raw("{\"jsonrpc\": \"2.0\", \"id\": 1, \"method\": ");
    err(&r, -32700, "invalid JSON");
    assert_eq!(r["id"], Value::Null);
    let r = svc.raw("[1, 2, 3]");
    err(&r, -32600, "JSON object");
    let r = svc.raw(r#"{"jsonrpc": "1.0", "id": 5, "method": "task"}"#);
    err(&r, -32600, "2.0");
    let r = svc.raw(r#"{"jsonrpc": "2.0", "id": 6}"#);
    err(&r, -32600, "method");
    err(&svc.call("teleport", json!({})), -32601, "unknown method");
    err(
        &svc.call("check", json!({})),
        -32602,
        "missing field `objects`",
    );
    err(&svc.call("check", json!({"objects": 3})), -32602, "array");
    let mut o = good.clone();
    o[0]["x"] = json!("left");
    err(
        &svc.call("check", json!({"objects": o})),
        -32602,
        "must be a number",
    );
    let mut o = good.clone();
    o[1].as_object_mut().unwrap().remove("theta");
    err(
        &svc.call("check", json!({"objects": o})),
        -32602,
        "missing field `objects[1].theta`",
    );
    let line = r#"{"jsonrpc": "2.0", "id": 9, "method": "check", "params": {"objects": [{"id": 0, "x": NaN, "y": 0, "theta": 0}]}}"#;
    err(&svc.raw(line), -32700, "NaN");
    let line = r#"{"jsonrpc": "2.0", "id": 10, "method": "check", "params": {"objects": [{"id": 0, "x": Infinity, "y": 0, "theta": 0}]}}"#;
    err(&svc.raw(line), -32700, "Infinity");
    let mut o = good.clone();
    o[2]["id"] = json!(99);
    err(
        &svc.call("check", json!({"objects": o})),
        -32602,
        "unknown object id 99",
    );
    let mut o = good.clone();
    o[0]["x"] = json!(5.0);
    err(
        &svc.call("check", json!({"objects": o})),
        -32602,
        "off the table",
    );
    let mut o = good.clone();
    o.as_array_mut().unwrap().pop();
    err(
        &svc.call("check", json!({"objects": o})),
        -32602,
        "does not match the task",
    );
    let mut o = good.clone();
    o[1]["id"] = o[0]["id"].clone();
    err(&svc.call("check", json!({"objects": o})), -32602, "twice");
    err(
        &svc.call("push", json!({"objects": good, "object": 0})),
        -32602,
        "missing field `target`",
    );
    err(
        &svc.call(
            "push",
            json!({"objects": good, "object": 0, "target": [0.0, 0.0]}),
        ),
        -32602,
        "[x, y, theta]",
    );
    err(
        &svc.call(
            "push",
            json!({"objects": good, "object": 77, "target": [0.0, 0.0, 0.0]}),
        ),
        -32602,
        "unknown object id 77",
    );
    err(
        &svc.call("plan", json!({"objects": good, "budget_s": -1})),
        -32602,
        "budget_s",
    );
    err(
        &svc.call("plan", json!({"objects": good, "budget_s": "soon"})),
        -32602,
        "budget_s",
    );
    // errors carry the offending field
    assert_eq!(
        svc.call("check", json!({}))["error"]["data"]["field"],
        "objects"
    );
    // still serving
    let c = svc.ok("check", json!({"objects": good}));
    assert!(c["heuristic"].as_f64().unwrap() >= 0.0);
    // a notification (no id) gets no answer: the next answer belongs to the next request
    writeln!(
        svc.stdin,
        r#"{{"jsonrpc": "2.0", "method": "check", "params": {{"objects": []}}}}"#
    )
    .unwrap();
    let r = svc.ok("task", json!({}));
    assert_eq!(r["objects"].as_array().unwrap().len(), task.len());
    svc.ok("shutdown", json!({}));
    assert!(svc.child.wait().unwrap().success());
}

#[test]
fn a_robot_centric_planner_returns_its_pushes() {
    let task = Task::load("test/sort-4", Some(0)).unwrap();
    let mut svc = Svc::start_with("test/sort-4", &["--planner", "kdrrf"]);
    let r = svc.ok(
        "plan",
        json!({"objects": objects_json(&task, &task.initial)}),
    );
    assert_eq!(r["motions"].as_array().unwrap().len(), 0, "{r}");
    let pushes = r["robot_pushes"].as_array().unwrap();
    assert!(!pushes.is_empty(), "{r}");
    for p in pushes {
        assert_eq!(p["start"].as_array().unwrap().len(), 3);
        assert!(!p["path"].as_array().unwrap().is_empty());
        assert_eq!(p["predicted"].as_array().unwrap().len(), task.len());
    }
}

//! The `corral` binary end to end.

use std::path::PathBuf;
mod common;

use common::corral;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("corral-cli-test-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

#[test]
fn tasks_list_has_the_catalog() {
    let (code, out, _) = corral(&["tasks", "list"]);
    assert_eq!(code, 0);
    for name in [
        "ocp/sort-goals-24",
        "ocp/singulate-33",
        "ocp/separate-25",
        "ocp/sort-nogoal-L2-N20",
    ] {
        assert!(out.contains(name), "{name} missing in:\n{out}");
    }
}

#[test]
fn tasks_show_json() {
    let (code, out, _) = corral(&["tasks", "show", "ocp/separate-25", "--seed", "4", "--json"]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["objects"].as_array().unwrap().len(), 25);
    assert_eq!(v["seed"], 4);
}

#[test]
fn generate_then_plan_from_the_file_with_json_out_and_gif() {
    let file = tmp("sort4.toml");
    let (code, _, err) = corral(&[
        "tasks",
        "generate",
        "test/sort-4",
        "--seed",
        "3",
        "--out",
        file.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let plan = tmp("plan.json");
    let gif = tmp("plan.gif");
    let (code, out, err) = corral(&[
        "plan",
        "--task",
        file.to_str().unwrap(),
        "--planner",
        "ocp",
        "--seed",
        "1",
        "--budget",
        "30",
        "--out",
        plan.to_str().unwrap(),
        "--render",
        gif.to_str().unwrap(),
        "--json",
        "--param",
        "s_max=60",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    for key in [
        "goal_reached",
        "status",
        "motions",
        "planning_time_s",
        "nodes",
    ] {
        assert!(v.get(key).is_some(), "--json lacks `{key}`: {out}");
    }
    assert_eq!(v["goal_reached"], true);
    assert_eq!(v["status"], "exact");
    let saved: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&plan).unwrap()).unwrap();
    assert_eq!(
        saved["motions"].as_array().unwrap().len() as u64,
        v["motions"].as_u64().unwrap()
    );
    assert_eq!(saved["params"]["s_max"], "60");
    let bytes = std::fs::read(&gif).unwrap();
    assert!(bytes.starts_with(b"GIF89a"));
    // the saved plan renders again
    let svg = tmp("again.gif");
    let (code, _, err) = corral(&[
        "render",
        "--task",
        file.to_str().unwrap(),
        "--plan",
        plan.to_str().unwrap(),
        "--out",
        svg.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
}

#[test]
fn human_summary_and_svg() {
    let svg = tmp("final.svg");
    let (code, out, err) = corral(&[
        "plan",
        "--task",
        "test/sort-4",
        "--seed",
        "2",
        "--render",
        svg.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("goal reached"), "{out}");
    assert!(
        std::fs::read_to_string(&svg).unwrap().starts_with("<svg")
            || std::fs::read_to_string(&svg).unwrap().contains("<svg")
    );
}

#[test]
fn bad_inputs_get_messages_not_panics() {
    let bad = tmp("bad.toml");
    std::fs::write(
        &bad,
        "[workspace]\nsize = [0.3, 0.3]\n[[classes]]\nname = \"a\"\n[[objects]]\nid = 0\nclass = \"b\"\nshape = { type = \"box\", size = [0.04, 0.04] }\npose = [0.0, 0.0, 0.0]\n[[goal.regions]]\nclass = \"a\"\ncircles = [{ center = [0.0, 0.0], radius = 0.05 }]\n",
    )
    .unwrap();
    let (code, _, err) = corral(&["plan", "--task", bad.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(
        err.contains("bad.toml")
            && err.contains("objects[0].class")
            && err.contains("unknown class"),
        "{err}"
    );
    let (code, _, err) = corral(&["plan", "--task", "no/such-task"]);
    assert_eq!(code, 2);
    assert!(err.contains("catalog names"), "{err}");
    let (code, _, err) = corral(&["plan", "--task", "test/sort-4", "--planner", "nope"]);
    assert_eq!(code, 2);
    assert!(err.contains("unknown planner"), "{err}");
    let (code, _, err) = corral(&["plan", "--task", "test/sort-4", "--param", "s_max=-3"]);
    assert_eq!(code, 2);
    assert!(err.contains("s_max"), "{err}");
    let (code, _, err) = corral(&["plan", "--task", "test/sort-4", "--param", "s_max"]);
    assert_eq!(code, 2);
    assert!(err.contains("name=value"), "{err}");
    let (code, _, err) = corral(&["plan", "--task", "test/sort-4", "--budget", "-1"]);
    assert_eq!(code, 2);
    assert!(err.contains("budget"), "{err}");
    assert!(!err.contains("panicked"));
}

#[test]
fn planners_lists_parameters() {
    let (code, out, _) = corral(&["planners", "--json"]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let ocp = v
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["name"] == "ocp")
        .unwrap();
    let names: Vec<&str> = ocp["params"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["name"].as_str().unwrap())
        .collect();
    for n in [
        "s_max", "d_max", "p_astar", "epsilon", "k", "sigma", "l_min", "l_max", "grid", "c_min",
        "c_max",
    ] {
        assert!(names.contains(&n), "{n}");
    }
}

#[test]
fn parameters_doc_lists_every_parameter() {
    let doc = include_str!("../../../docs/parameters.md");
    for info in corral_plan::registry::planners() {
        for p in (info.params)() {
            assert!(
                doc.contains(&format!("`{}`", p.name)),
                "docs/parameters.md lacks `{}` of {}",
                p.name,
                info.name
            );
            assert!(
                doc.contains(&format!("| {} |", p.default)),
                "docs/parameters.md has a stale default for `{}` (now {})",
                p.name,
                p.default
            );
        }
    }
}

#[test]
fn run_json_trace_and_animation() {
    let trace = tmp("run.json");
    let gif = tmp("run.gif");
    let (code, out, err) = corral(&[
        "run",
        "--task",
        "test/sort-4",
        "--seed",
        "1",
        "--json",
        "--trace",
        trace.to_str().unwrap(),
        "--render",
        gif.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    for key in [
        "success",
        "motions",
        "pushes",
        "planning_time_s",
        "planning_time_per_motion_s",
        "execution_time_s",
        "travel_m",
        "objects_at_goal",
        "model_gap_m",
    ] {
        assert!(v.get(key).is_some(), "--json lacks `{key}`: {out}");
    }
    assert_eq!(v["success"], true);
    assert!(v["pushes"].as_u64().unwrap() >= v["motions"].as_u64().unwrap());
    let t: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&trace).unwrap()).unwrap();
    assert_eq!(
        t["motions"].as_array().unwrap().len() as u64,
        v["motions"].as_u64().unwrap() + v["skipped_motions"].as_u64().unwrap()
    );
    assert!(std::fs::read(&gif).unwrap().starts_with(b"GIF89a"));
    // run parameters by name, and a bad one
    let (code, out, _) = corral(&[
        "run",
        "--task",
        "test/sort-4",
        "--json",
        "--param",
        "world.observation_sigma_position=0.0",
        "--param",
        "s_max=40",
    ]);
    assert_eq!(code, 0);
    assert!(out.contains("\"success\":true"));
    let (code, _, err) = corral(&["run", "--task", "test/sort-4", "--param", "exec.nope=1"]);
    assert_eq!(code, 2);
    assert!(err.contains("unknown run parameter"), "{err}");
}

#[test]
fn demo_writes_its_animation() {
    let gif = tmp("demo.gif");
    let (code, out, err) = corral(&[
        "demo",
        "--task",
        "test/sort-4",
        "--out",
        gif.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("SUCCESS") && out.contains("animation:"),
        "{out}"
    );
    assert!(std::fs::read(&gif).unwrap().starts_with(b"GIF89a"));
}

#[test]
fn the_baselines_run_closed_loop_and_a_bad_task_option_is_named() {
    for args in [
        vec!["--planner", "kdrrf"],
        vec!["--planner", "mcts", "--param", "task.pusher=three-finger"],
    ] {
        let mut a = vec!["run", "--task", "test/sort-4", "--seed", "2", "--json"];
        a.extend(&args);
        let (code, out, err) = corral(&a);
        assert_eq!(code, 0, "{args:?}: {err}");
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        assert_eq!(v["success"], true, "{args:?}: {out}");
        assert!(v["robot_pushes"].as_u64().unwrap() > 0);
    }
    let (code, _, err) = corral(&[
        "run",
        "--task",
        "test/sort-4",
        "--planner",
        "mcts",
        "--param",
        "task.pusher=trident",
    ]);
    assert_ne!(code, 0);
    assert!(
        err.contains("task.pusher") && err.contains("three-finger"),
        "{err}"
    );
}

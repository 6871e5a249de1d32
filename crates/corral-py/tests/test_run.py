import json
import subprocess

import pytest

import corral

RUN_JSON_KEYS = {
    "task", "planner", "seed", "budget_s", "success", "observed_success", "stop", "motions",
    "pushes", "robot_pushes", "guard_motions", "skipped_motions", "planning_time_s",
    "planning_time_per_motion_s", "planning_time_per_action_s", "execution_time_s",
    "travel_m", "push_travel_m", "transit_m", "jams", "squeezes", "transit_bumps", "peak_force_n", "objects_at_goal", "objects", "model_gap_m",
    "cycles", "final_heuristic", "robot",
}
ARM_JSON_KEYS = {"joint_path_rad", "monitor_events", "arm_stopped", "arm_control_time_s", "arm_control_share"}
TIMES = {"planning_time_s", "planning_time_per_motion_s", "planning_time_per_action_s"}


def test_run_closed_loop():
    t = corral.Task.load("test/sort-4", seed=0)
    r = corral.run(t, planner="ocp", seed=0, budget_s=5.0)
    assert set(r) == RUN_JSON_KEYS
    assert r["success"] is True and r["stop"] == "goal"
    assert r["objects_at_goal"] == r["objects"] == 4
    assert r["pushes"] > 0 and r["motions"] > 0
    again = corral.run(t, planner="ocp", seed=0, budget_s=5.0)
    assert {k: v for k, v in r.items() if k not in TIMES} == {k: v for k, v in again.items() if k not in TIMES}


def test_run_with_the_panda_arm():
    t = corral.Task.load("test/sort-4", seed=0)
    r = corral.run(t, planner="ocp", seed=0, budget_s=5.0, params=["robot.kind=panda"])
    assert set(r) == RUN_JSON_KEYS | ARM_JSON_KEYS
    assert r["robot"] == "panda" and r["success"] is True
    assert r["joint_path_rad"] > 0.0 and 0.0 < r["arm_control_share"] < 1.0
    assert set(r["monitor_events"]) == {"joint_limit", "singularity", "self_collision", "unreachable", "total"}
    assert corral.run(t, planner="ocp", seed=0, budget_s=5.0)["robot"] == "floating"


def test_run_params_and_errors():
    t = corral.Task.load("test/sort-4", seed=0)
    r = corral.run(t, seed=1, budget_s=5.0, params={"exec.guard_margin": 0.2, "world.push_speed": 0.08})
    assert r["seed"] == 1
    with pytest.raises(corral.PlannerError, match="unknown run parameter"):
        corral.run(t, budget_s=5.0, params={"exec.no_such": 1})
    with pytest.raises(corral.PlannerError, match="unknown planner"):
        corral.run(t, planner="nope")


def test_run_matches_cli(corral_bin):
    out = subprocess.run(
        [corral_bin, "run", "--task", "test/sort-4", "--seed", "0", "--budget", "5", "--json"],
        check=True, capture_output=True, text=True,
    ).stdout
    cli = json.loads(out)
    py = corral.run(corral.Task.load("test/sort-4", seed=0), seed=0, budget_s=5.0)
    assert set(cli) == set(py)
    assert {k: v for k, v in cli.items() if k not in TIMES} == {k: v for k, v in py.items() if k not in TIMES}

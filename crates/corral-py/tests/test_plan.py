import json
import subprocess

import numpy as np
import pytest

import corral

PLAN_JSON_KEYS = {
    "task", "planner", "seed", "budget_s", "goal_reached", "status", "motions", "pushes",
    "planning_time_s", "nodes", "cycles", "rollouts", "heuristic", "objects_at_goal",
    "objects", "message", "travel_m",
}
PLAN_FILE_KEYS = {
    "task", "task_seed", "planner", "seed", "params", "status", "goal_reached",
    "planning_time_s", "cycles", "counters", "start", "final", "object_ids", "motions",
    "policy_pushes",
}
# wall-clock fields differ from call to call
TIMES = {"planning_time_s"}


@pytest.fixture(scope="module")
def task():
    return corral.Task.load("test/sort-4", seed=0)


def test_plan_ocp(task):
    p = corral.plan(task, planner="ocp", seed=0, budget_s=5.0)
    assert p.status == "exact" and p.goal_reached
    assert len(p.motions) >= 1
    for m in p.motions:
        assert m.waypoints.ndim == 2 and m.waypoints.shape[1] == 3 and len(m) == m.waypoints.shape[0]
        assert m.object in set(task.object_ids)
        assert task.object_ids[m.index] == m.object
        assert m.mode in {"straight-line", "soft-a-star", "other"}
        assert m.predicted.shape == (4, 3)
    assert task.goal_satisfied(p.final_poses)
    np.testing.assert_array_equal(p.start_poses, task.initial_poses)
    assert set(p.summary) == PLAN_JSON_KEYS
    assert set(p.to_dict()) == PLAN_FILE_KEYS
    assert json.loads(p.to_json()) == p.to_dict()
    s = p.statistics
    assert s["nodes"] > 0 and s["rollouts"] > 0 and s["motions"] == len(p.motions)
    assert p.planning_time_s > 0


def test_plan_is_reproducible(task):
    a = corral.plan(task, seed=7, budget_s=5.0)
    b = corral.plan(task, seed=7, budget_s=5.0)
    assert len(a.motions) == len(b.motions)
    for x, y in zip(a.motions, b.motions):
        np.testing.assert_array_equal(x.waypoints, y.waypoints)
    np.testing.assert_array_equal(a.final_poses, b.final_poses)


def test_params_dict_and_list(task):
    a = corral.plan(task, seed=0, budget_s=5.0, params={"s_max": 50, "p_astar": 1.0})
    b = corral.plan(task, seed=0, budget_s=5.0, params=["s_max=50", "p_astar=1"])
    assert a.to_dict()["params"]["s_max"] == "50"
    assert [m.object for m in a.motions] == [m.object for m in b.motions]


def test_bad_planner_inputs(task):
    with pytest.raises(corral.PlannerError, match="unknown planner `nope`; registered planners: ocp"):
        corral.plan(task, planner="nope")
    with pytest.raises(corral.PlannerError, match="unknown parameter `s_maxx`"):
        corral.plan(task, params={"s_maxx": 1})
    with pytest.raises(corral.PlannerError):
        corral.plan(task, params={"s_max": "lots"})
    with pytest.raises(corral.PlannerError, match="positive number of seconds"):
        corral.plan(task, budget_s=0.0)
    with pytest.raises(corral.PlannerError, match="positive number of seconds"):
        corral.plan(task, budget_s=float("nan"))
    with pytest.raises(TypeError):
        corral.plan(task, params="s_max=3")
    with pytest.raises(corral.PlannerError):
        corral.plan(task, params=["no-equals-sign"])


def test_nrs_policy_pushes():
    t = corral.Task.load("test/nrs-2", seed=0)
    p = corral.plan(t, planner="nrs", seed=0, budget_s=10.0)
    assert p.status in {"exact", "approximate", "timeout", "infeasible"}
    for pp in p.policy_pushes:
        assert {"chain", "dock", "lateral", "transit", "path", "ee_path", "predicted"} == set(pp)


def test_plan_matches_cli(task, corral_bin):
    out = subprocess.run(
        [corral_bin, "plan", "--task", "test/sort-4", "--seed", "0", "--budget", "5", "--json"],
        check=True, capture_output=True, text=True,
    ).stdout
    cli = json.loads(out)
    py = corral.plan(task, seed=0, budget_s=5.0).summary
    assert set(cli) == set(py)
    assert {k: v for k, v in cli.items() if k not in TIMES} == {k: v for k, v in py.items() if k not in TIMES}


def test_plan_file_renders_with_cli(task, corral_bin, tmp_path):
    p = corral.plan(task, seed=0, budget_s=5.0)
    f = tmp_path / "plan.json"
    f.write_text(p.to_json())
    subprocess.run(
        [corral_bin, "render", "--task", "test/sort-4", "--plan", str(f), "--out", str(tmp_path / "p.svg")],
        check=True, capture_output=True,
    )
    assert (tmp_path / "p.svg").stat().st_size > 0

import numpy as np
import pytest

import corral


def test_load_catalog_task():
    t = corral.Task.load("test/sort-4", seed=0)
    assert t.name == "test/sort-4"
    assert len(t) == 4
    assert t.seed == 0
    assert t.object_ids.dtype == np.int64 and t.object_ids.shape == (4,)
    assert t.initial_poses.shape == (4, 3) and t.initial_poses.dtype == np.float64
    assert t.classes == ["red", "blue"]
    objs = t.objects
    assert [o["id"] for o in objs] == list(t.object_ids)
    assert set(objs[0]) == {"id", "class", "shape", "pose", "mass", "friction"}
    np.testing.assert_allclose([o["pose"] for o in objs], t.initial_poses)
    kinds = [term["kind"] for term in t.goal["terms"]]
    assert kinds == ["regions", "regions"]
    ws = t.workspace
    assert ws["min"] == [-0.2, -0.2] and ws["max"] == [0.2, 0.2]
    assert t.pusher["type"] == "disk"
    assert "Task(" in repr(t)


def test_seed_places_generated_objects():
    a = corral.Task.load("ocp/sort-goals-24", seed=0)
    b = corral.Task.load("ocp/sort-goals-24", seed=1)
    c = corral.Task.load("ocp/sort-goals-24", seed=0)
    assert len(a) == 24
    assert not np.allclose(a.initial_poses, b.initial_poses)
    np.testing.assert_array_equal(a.initial_poses, c.initial_poses)


def test_to_toml_round_trip(tmp_path):
    t = corral.Task.load("ocp/sort-goals-24", seed=3)
    text = t.to_toml()
    # the instance is written in micrometres and microradians, as `corral tasks generate` does
    again = corral.Task.from_toml(text)
    np.testing.assert_allclose(again.initial_poses, t.initial_poses, atol=1e-6)
    f = tmp_path / "instance.toml"
    f.write_text(text)
    from_file = corral.Task.load(str(f))
    np.testing.assert_allclose(from_file.initial_poses, t.initial_poses, atol=1e-6)
    assert len(from_file.goal["terms"]) == len(t.goal["terms"])


def test_goal_queries_and_render():
    t = corral.Task.load("test/sort-4")
    h0 = t.heuristic()
    assert h0 > 0 and not t.goal_satisfied()
    assert t.objects_at_goal(t.initial_poses) <= 4
    img = t.render(width=200)
    assert img.dtype == np.uint8 and img.ndim == 3 and img.shape[1] == 200 and img.shape[2] == 3
    with pytest.raises(ValueError, match=r"shape \(4, 3\)|4 rows"):
        t.heuristic(np.zeros((3, 3)))
    with pytest.raises(ValueError, match="not finite"):
        t.heuristic(np.full((4, 3), np.nan))


def test_bad_tasks_raise_task_error(tmp_path):
    with pytest.raises(corral.TaskError, match="neither a task file nor a catalog name"):
        corral.Task.load("no/such-task")
    bad = tmp_path / "bad.toml"
    bad.write_text("[workspace]\nsize = [0.4, 0.4]\n[[objects]]\nid = 0\n")
    with pytest.raises(corral.TaskError) as e:
        corral.Task.load(str(bad))
    assert "bad.toml" in str(e.value)
    with pytest.raises(corral.TaskError, match="TOML parse error|unknown field"):
        corral.Task.from_toml("this is not toml = = =")
    assert issubclass(corral.TaskError, corral.CorralError)


def test_catalog_lists():
    names = [t["name"] for t in corral.tasks()]
    assert "ocp/sort-goals-24" in names and "test/sort-4" in names
    row = next(t for t in corral.tasks() if t["name"] == "test/sort-4")
    assert set(row) == {"name", "description", "objects", "classes", "budget_s"}
    ps = corral.planners()
    assert [p["name"] for p in ps][:1] == ["ocp"]
    assert {"nrs", "kdrrf", "mcts", "ils"} <= {p["name"] for p in ps}
    ocp = ps[0]
    assert {"name", "description", "paper", "params"} == set(ocp)
    assert any(p["name"] == "s_max" for p in ocp["params"])


def test_pickle_round_trip():
    import pickle

    t = corral.Task.load("ocp/sort-goals-24", seed=4)
    u = pickle.loads(pickle.dumps(t))
    assert u.name == t.name and u.seed == 4
    np.testing.assert_array_equal(u.initial_poses, t.initial_poses)
    assert u.goal == t.goal
    # a plan of the copy is the plan of the original
    a = corral.plan(t, seed=0, budget_s=30.0, params={"s_max": 50})
    b = corral.plan(u, seed=0, budget_s=30.0, params={"s_max": 50})
    np.testing.assert_array_equal(a.final_poses, b.final_poses)

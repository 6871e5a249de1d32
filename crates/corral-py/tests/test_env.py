import math

import numpy as np
import pytest

import corral


def centred_push(obs, i, direction, distance=0.03):
    """A push through the centre of object i toward world direction `direction`."""
    theta = obs["poses"][i][2]
    beta = direction - theta
    return {"object": i, "alpha": beta + math.pi, "beta": beta, "distance": distance}


def test_episode_with_pushes():
    env = corral.Env(corral.Task.load("test/sort-4"), seed=0)
    obs, info = env.reset(seed=0)
    assert obs["poses"].shape == (4, 3) and obs["pusher"].shape == (3,)
    assert info["step"] == 0 and info["true_poses"].shape == (4, 3)
    before = info["true_poses"][0].copy()
    obs, reward, terminated, truncated, info = env.step(centred_push(obs, 0, 0.0))
    assert info["executed"] and info["blocked"] is None
    moved = info["true_poses"][0] - before
    assert moved[0] > 0.005 and abs(moved[1]) < 0.01  # pushed along +x
    assert isinstance(reward, float) and isinstance(terminated, bool) and isinstance(truncated, bool)
    assert info["pushes"] == 1 and info["step"] == 1
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.shape[2] == 3 and frame.shape[1] == 480


def test_reward_is_heuristic_decrease():
    env = corral.Env("test/sort-4", seed=0, success_reward=0.0)
    obs, info = env.reset(seed=3)
    h0 = info["heuristic"]
    obs, reward, _, _, info = env.step((1, math.pi, 0.0, 0.02))
    assert reward == pytest.approx(h0 - info["heuristic"])


def test_sequence_action_and_blocked_push():
    env = corral.Env("test/sort-4", seed=0)
    obs, _ = env.reset()
    # a tuple works like a dict; a push from far outside the table is not made
    out = env.step(np.array([2, 0.0, math.pi, 0.01]))
    assert len(out) == 5
    poses = np.array([[0.17, 0.0, 0.0], [-0.05, 0.05, 0.0], [0.05, -0.05, 0.0], [0.0, 0.1, 0.0]])
    obs, info = env.reset(seed=0, options={"poses": poses})
    np.testing.assert_allclose(info["true_poses"][:, :2], poses[:, :2], atol=1e-3)
    # contact on the +x side of object 0 at x = 0.17: the pusher would start beyond the table
    obs, r, te, tr, info = env.step({"object": 0, "alpha": 0.0, "beta": math.pi, "distance": 0.02})
    assert info["executed"] is False and "off the table" in info["blocked"]


def test_bad_actions():
    env = corral.Env("test/sort-4", seed=0)
    with pytest.raises(corral.ActionError, match="reset"):
        env.step((0, 0.0, 0.0, 0.01))
    env.reset()
    with pytest.raises(corral.ActionError, match="not an object index"):
        env.step((4, 0.0, 0.0, 0.01))
    with pytest.raises(corral.ActionError, match="not an object index"):
        env.step((-1, 0.0, 0.0, 0.01))
    with pytest.raises(corral.ActionError, match="finite"):
        env.step((0, float("inf"), 0.0, 0.01))
    with pytest.raises(corral.ActionError, match="max_push_distance"):
        env.step((0, 0.0, 0.0, 0.5))
    with pytest.raises(corral.ActionError, match="max_push_distance"):
        env.step((0, 0.0, 0.0, -0.01))
    with pytest.raises(corral.ActionError, match="missing"):
        env.step({"object": 0})
    with pytest.raises(corral.ActionError):
        env.step("push it")
    with pytest.raises(corral.ActionError, match="planner_in_loop"):
        env.step(None)
    with pytest.raises(ValueError, match="unknown"):
        env.reset(options={"nope": 1})
    with pytest.raises(ValueError, match="off the table"):
        env.reset(options={"poses": np.full((4, 3), 5.0)})
    with pytest.raises(corral.PlannerError, match="planner parameter"):
        corral.Env("test/sort-4", params={"s_max": 10})
    with pytest.raises(ValueError):
        corral.Env("test/sort-4", max_push_distance=-1)


def test_reset_is_seeded():
    env = corral.Env("ocp/sort-goals-24", seed=0)
    a, _ = env.reset(seed=5)
    a2 = env.step((0, math.pi, 0.0, 0.03))[0]
    b, _ = env.reset(seed=5)
    b2 = env.step((0, math.pi, 0.0, 0.03))[0]
    np.testing.assert_array_equal(a["poses"], b["poses"])
    np.testing.assert_array_equal(a2["poses"], b2["poses"])
    c, _ = env.reset(seed=6)
    assert not np.array_equal(a["poses"], c["poses"])  # other observation noise


def test_planner_in_loop_reaches_goal():
    env = corral.Env("test/sort-4", planner_in_loop=True, seed=0, budget_s=5.0, max_steps=20)
    obs, info = env.reset(seed=0)
    terminated = truncated = False
    steps = 0
    while not (terminated or truncated):
        obs, reward, terminated, truncated, info = env.step(None)
        steps += 1
        assert info["planner_status"] in {"exact", "approximate", "timeout", "infeasible", "invalid-start"}
    assert terminated and info["goal_reached"] and info["objects_at_goal"] == 4
    assert steps <= 20


def test_max_steps_truncates():
    env = corral.Env("test/sort-4", seed=0, max_steps=2)
    env.reset()
    assert env.step((0, 0.0, math.pi, 0.0))[3] is False
    assert env.step((0, 0.0, math.pi, 0.0))[3] is True


@pytest.mark.filterwarnings("ignore:.*not having a spec")
def test_gymnasium_spaces_and_checker():
    gym = pytest.importorskip("gymnasium")
    from gymnasium.utils.env_checker import check_env

    env = corral.Env("test/sort-4", seed=0)
    assert isinstance(env, gym.Env)
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    env.action_space.seed(0)
    for _ in range(20):
        obs, *_ = env.step(env.action_space.sample())
        assert env.observation_space.contains(obs)
    check_env(env, skip_render_check=False)
    # through gymnasium.make, so that the checker finds the environment's spec
    made = gym.make("corral/Push-v0", task="test/sort-4", seed=0, disable_env_checker=True)
    check_env(made.unwrapped, skip_render_check=False)
    check_env(corral.Env("test/sort-4", planner_in_loop=True, seed=1, budget_s=5.0))


def test_gymnasium_make():
    gym = pytest.importorskip("gymnasium")
    env = gym.make("corral/Push-v0", task="test/sort-4", seed=0, max_episode_steps=3)
    obs, info = env.reset(seed=0)
    assert obs["poses"].shape == (4, 3)
    truncated = False
    for _ in range(3):
        obs, r, terminated, truncated, info = env.step(env.action_space.sample())
    assert truncated
    assert env.render().ndim == 3
    env.close()


def test_panda_executes_pushes_and_draws_the_arm():
    env = corral.Env("test/sort-4", seed=0, robot="panda")
    obs, info = env.reset(seed=0)
    before = info["true_poses"][0].copy()
    obs, reward, terminated, truncated, info = env.step(centred_push(obs, 0, 0.0))
    assert info["executed"] and info["blocked"] is None
    assert info["true_poses"][0][0] - before[0] > 0.005
    assert info["joint_path_rad"] > 0.0 and info["monitor_events"] == 0
    # the arm's base stands off the table (-x): the view takes it in, so the same width
    # shows more and the picture is less tall than the floating pusher's
    floating = corral.Env("test/sort-4", seed=0)
    floating.reset(seed=0)
    assert env.render().shape[0] < floating.render().shape[0]
    with pytest.raises(ValueError, match="robot"):
        corral.Env("test/sort-4", robot="kuka")

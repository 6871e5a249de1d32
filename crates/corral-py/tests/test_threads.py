import threading
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np

import corral


def test_plan_releases_the_gil():
    task = corral.Task.load("ocp/sort-goals-24", seed=0)
    done = threading.Event()
    result = {}

    def work():
        result["plan"] = corral.plan(task, seed=0, budget_s=30.0, params={"s_max": 400})
        done.set()

    th = threading.Thread(target=work)
    th.start()
    ticks = 0
    t0 = time.perf_counter()
    while not done.is_set():
        ticks += 1  # runs only while the planner thread does not hold the GIL
    elapsed = time.perf_counter() - t0
    th.join()
    assert result["plan"].motions
    # with the GIL held by the planner, the loop could not have run for the plan's duration
    assert ticks > 1000 and elapsed > 0


def test_parallel_plans_match_sequential():
    task = corral.Task.load("test/sort-4", seed=0)
    seeds = [0, 1, 2, 3]
    seq = [corral.plan(task, seed=s, budget_s=10.0) for s in seeds]
    with ThreadPoolExecutor(max_workers=4) as ex:
        par = list(ex.map(lambda s: corral.plan(task, seed=s, budget_s=10.0), seeds))
    for a, b in zip(seq, par):
        np.testing.assert_array_equal(a.final_poses, b.final_poses)
        assert [m.object for m in a.motions] == [m.object for m in b.motions]


def test_env_shared_between_threads():
    env = corral.Env("test/sort-4", seed=0)
    env.reset(seed=0)
    errors = []

    def pushes():
        try:
            for _ in range(20):
                env.step((0, 3.14159, 0.0, 0.005))
        except Exception as e:  # pragma: no cover
            errors.append(e)

    ths = [threading.Thread(target=pushes) for _ in range(3)]
    for t in ths:
        t.start()
    for t in ths:
        t.join()
    assert not errors
    obs, r, te, tr, info = env.step((0, 3.14159, 0.0, 0.005))
    assert info["step"] == 61


def _plan_in_worker(args):
    task, seed = args
    p = corral.plan(task, seed=seed, budget_s=10.0)
    return p.status, p.final_poses


def test_multiprocessing_pool():
    import multiprocessing as mp

    task = corral.Task.load("test/sort-4", seed=0)
    ctx = mp.get_context("spawn")
    with ctx.Pool(2) as pool:
        out = pool.map(_plan_in_worker, [(task, 0), (task, 1)])
    for (status, final), seed in zip(out, [0, 1]):
        here = corral.plan(task, seed=seed, budget_s=10.0)
        assert status == here.status
        np.testing.assert_array_equal(final, here.final_poses)

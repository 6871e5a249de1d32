"""Planning through Python vs the CLI, and the cost of an Env step.

    python crates/corral-py/bench/bench_plan.py --cli target/release/corral [--seeds 0-9] [--repeats 3]

1. ``ocp/sort-goals-24``, seeds S: ``corral plan --task ocp/sort-goals-24 --seed S --json``
   (the CLI's process, its reported ``planning_time_s`` and its wall time) against
   ``corral.plan(Task.load(..., seed=S), seed=S, budget_s=30)`` (reported
   ``planning_time_s`` and the call's wall time, task loading included, as in the CLI).
   Both report the same plan (checked: same motions, nodes, rollouts). Each (seed, side) pair is
   run ``--repeats`` times, alternating CLI and Python, and the minimum is kept (the
   machine is shared; the minimum is the least disturbed).
2. Threads: the same plans one after another and on two threads.
3. ``corral.Env`` on ``ocp/sort-goals-24`` (24 objects): mean wall time of ``env.step``
   over N random pushes (from ``action_space``-like sampling, of which only some are
   feasible) and over N centred 3 cm pushes that are executed (physics runs).
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import statistics
import subprocess
import time

import numpy as np

import corral

TASK = "ocp/sort-goals-24"


def seeds_arg(s: str):
    if "-" in s:
        a, b = s.split("-")
        return list(range(int(a), int(b) + 1))
    return [int(x) for x in s.split(",")]


def cli_plan(cli: str, seed: int):
    t0 = time.perf_counter()
    out = subprocess.run(
        [cli, "plan", "--task", TASK, "--seed", str(seed), "--budget", "30", "--json"],
        check=True, capture_output=True, text=True,
    ).stdout
    wall = time.perf_counter() - t0
    return json.loads(out), wall


def py_plan(seed: int):
    t0 = time.perf_counter()
    task = corral.Task.load(TASK, seed=seed)
    p = corral.plan(task, planner="ocp", seed=seed, budget_s=30.0)
    wall = time.perf_counter() - t0
    return p.summary, wall


def bench_plan(cli: str, seeds, repeats: int):
    rows = []
    for s in seeds:
        c_plan, c_wall, p_plan, p_wall = [], [], [], []
        for _ in range(repeats):
            c, cw = cli_plan(cli, s)
            p, pw = py_plan(s)
            same = {k: v for k, v in c.items() if k != "planning_time_s"} == {
                k: v for k, v in p.items() if k != "planning_time_s"
            }
            if not same:
                raise SystemExit(f"seed {s}: the CLI and Python plans differ:\n{c}\n{p}")
            c_plan.append(c["planning_time_s"]); c_wall.append(cw)
            p_plan.append(p["planning_time_s"]); p_wall.append(pw)
        rows.append((s, c["motions"], min(c_plan), min(p_plan), min(c_wall), min(p_wall)))
    return rows


def bench_env(n: int):
    env = corral.Env(TASK, seed=0, max_steps=0)
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    t0 = time.perf_counter()
    executed = 0
    for _ in range(n):
        a = (int(rng.integers(24)), float(rng.uniform(-math.pi, math.pi)),
             float(rng.uniform(-math.pi, math.pi)), float(rng.uniform(0, 0.1)))
        executed += env.step(a)[4]["executed"]
    random_ms = (time.perf_counter() - t0) / n * 1e3
    obs, _ = env.reset(seed=1)
    executed2 = 0
    times = []
    t0 = time.perf_counter()
    for k in range(n):
        b = float(rng.uniform(-math.pi, math.pi))
        t1 = time.perf_counter()
        obs, r, te, tr, info = env.step((k % 24, b + math.pi, b, 0.03))
        if info["executed"]:
            times.append(time.perf_counter() - t1)
        executed2 += info["executed"]
    centred_ms = (time.perf_counter() - t0) / n * 1e3
    if times:
        print(f"  (executed centred pushes alone: mean {np.mean(times) * 1e3:.3f} ms, "
              f"p95 {np.percentile(times, 95) * 1e3:.3f} ms per step)")
    return random_ms, executed, centred_ms, executed2


def bench_threads(seeds):
    """The same plans one after another and on two threads (the GIL is released)."""
    from concurrent.futures import ThreadPoolExecutor

    tasks = [corral.Task.load(TASK, seed=s) for s in seeds]
    t0 = time.perf_counter()
    seq = [corral.plan(t, seed=s, budget_s=30.0).summary for t, s in zip(tasks, seeds)]
    t_seq = time.perf_counter() - t0
    t0 = time.perf_counter()
    with ThreadPoolExecutor(max_workers=2) as ex:
        par = list(ex.map(lambda ts: corral.plan(ts[0], seed=ts[1], budget_s=30.0).summary, zip(tasks, seeds)))
    t_par = time.perf_counter() - t0
    same = all(a["motions"] == b["motions"] and a["nodes"] == b["nodes"] for a, b in zip(seq, par))
    return t_seq, t_par, same


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cli", default="target/release/corral")
    ap.add_argument("--seeds", type=seeds_arg, default=seeds_arg("0-9"))
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--env-steps", type=int, default=2000)
    a = ap.parse_args()
    print(f"machine: {platform.processor() or platform.machine()}, python {platform.python_version()}, corral {corral.__version__}")
    rows = bench_plan(a.cli, a.seeds, a.repeats)
    print(f"\n{TASK}, planner ocp, budget 30 s, min of {a.repeats} runs per seed (same plans on both sides)\n")
    print("| seed | motions | CLI planning_time_s | Python planning_time_s | ratio | CLI wall s | Python wall s | ratio |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for s, m, cp, pp, cw, pw in rows:
        print(f"| {s} | {m} | {cp:.4f} | {pp:.4f} | {pp / cp:.3f} | {cw:.4f} | {pw:.4f} | {pw / cw:.3f} |")
    cp = sum(r[2] for r in rows); pp = sum(r[3] for r in rows)
    cw = sum(r[4] for r in rows); pw = sum(r[5] for r in rows)
    print(f"| all | {sum(r[1] for r in rows)} | {cp:.4f} | {pp:.4f} | {pp / cp:.3f} | {cw:.4f} | {pw:.4f} | {pw / cw:.3f} |")
    print(f"\nmedian per-seed ratio: planning {statistics.median(r[3] / r[2] for r in rows):.3f}, wall {statistics.median(r[5] / r[4] for r in rows):.3f}")
    t_seq, t_par, same = bench_threads(a.seeds)
    print(f"\n{len(a.seeds)} plans one after another: {t_seq:.3f} s; on 2 threads: {t_par:.3f} s "
          f"(speed-up {t_seq / t_par:.2f}x, same plans: {same})")
    random_ms, ex1, centred_ms, ex2 = bench_env(a.env_steps)
    print(f"\ncorral.Env on {TASK} (24 objects), {a.env_steps} steps each:")
    print(f"  random pushes: {random_ms:.3f} ms per step ({ex1} of {a.env_steps} executed)")
    print(f"  centred 3 cm pushes: {centred_ms:.3f} ms per step ({ex2} of {a.env_steps} executed)")


if __name__ == "__main__":
    main()

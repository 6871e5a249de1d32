"""Planning `ocp/sort-goals-24` through Python against the CLI with a fresh process per plan
on both sides (so neither side keeps a warm, long-lived heap): the planner's own
`planning_time_s`, minimum of `--repeats` alternated runs per seed.

    python crates/corral-py/bench/bench_fresh.py --cli target/release/corral --repeats 5
"""
import argparse
import json
import subprocess
import sys


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--cli", default="target/release/corral")
    ap.add_argument("--python", default=sys.executable)
    ap.add_argument("--task", default="ocp/sort-goals-24")
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--repeats", type=int, default=5)
    a = ap.parse_args()
    rows = []
    print("| seed | CLI planning_time_s | Python planning_time_s | ratio |")
    print("| --- | --- | --- | --- |")
    for seed in range(a.seeds):
        cli, py = [], []
        for _ in range(a.repeats):
            out = subprocess.run(
                [a.cli, "plan", "--task", a.task, "--seed", str(seed), "--budget", "30", "--json"],
                capture_output=True, text=True, check=True,
            ).stdout
            cli.append(json.loads(out)["planning_time_s"])
            code = (
                "import corral; "
                f"t = corral.Task.load({a.task!r}, seed={seed}); "
                f"print(corral.plan(t, seed={seed}, budget_s=30.0).planning_time_s)"
            )
            out = subprocess.run([a.python, "-c", code], capture_output=True, text=True, check=True).stdout
            py.append(float(out))
        c, p = min(cli), min(py)
        rows.append((c, p))
        print(f"| {seed} | {c:.4f} | {p:.4f} | {p / c:.3f} |", flush=True)
    ratios = sorted(p / c for c, p in rows)
    n = len(ratios)
    median = ratios[n // 2] if n % 2 else 0.5 * (ratios[n // 2 - 1] + ratios[n // 2])
    total = sum(p for _, p in rows) / sum(c for c, _ in rows)
    print(f"\nmedian per-seed ratio {median:.3f}, ratio of the sums {total:.3f}")


if __name__ == "__main__":
    main()

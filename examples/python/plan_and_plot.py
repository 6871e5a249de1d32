# %% [markdown]
# # Plan a pushing rearrangement from Python and plot it
#
# Loads a catalog task, plans it with OCP in the physics model, and draws the objects, the
# goal regions and every planned object motion with matplotlib. Run it as a script
# (`python examples/python/plan_and_plot.py [task] [seed]`, writes `plan_and_plot.png`) or
# cell by cell in Jupyter / VS Code (the `# %%` markers).
#
# Needs `pip install ./crates/corral-py matplotlib`.

# %%
import sys

import matplotlib

if not hasattr(sys, "ps1") and "ipykernel" not in sys.modules:
    matplotlib.use("Agg")  # no display: write a PNG
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Circle, Polygon, Rectangle

import corral

task_name = sys.argv[1] if len(sys.argv) > 1 and not sys.argv[1].startswith("-") else "ocp/sort-goals-24"
seed = int(sys.argv[2]) if len(sys.argv) > 2 else 0

# %% Load the task
task = corral.Task.load(task_name, seed=seed)
print(task, "-", task.description)
print("classes:", task.classes, " budget:", task.budget_s, "s")

# %% Plan in the physics model Π
plan = corral.plan(task, planner="ocp", seed=seed, budget_s=30.0)
print(plan)
print("statistics:", {k: plan.statistics[k] for k in ("nodes", "rollouts", "cycles", "objects_at_goal")})

# %% Plot: start (faint), final arrangement, goal regions and the motions' waypoints
colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
class_of = {o["id"]: task.classes.index(o["class"]) for o in task.objects}
shapes = {o["id"]: o["shape"] for o in task.objects}


def footprint(shape, pose, **kw):
    x, y, th = pose
    if shape["type"] == "circle":
        return Circle((x, y), shape["radius"], **kw)
    if shape["type"] == "box":
        w, h = shape["size"]
        c, s = np.cos(th), np.sin(th)
        corners = np.array([[-w / 2, -h / 2], [w / 2, -h / 2], [w / 2, h / 2], [-w / 2, h / 2]])
        return Polygon(corners @ np.array([[c, s], [-s, c]]) + [x, y], closed=True, **kw)
    return Circle((x, y), 0.01, **kw)  # other shapes: a marker


fig, ax = plt.subplots(figsize=(7, 7))
ws = task.workspace
ax.add_patch(Rectangle(ws["min"], ws["max"][0] - ws["min"][0], ws["max"][1] - ws["min"][1], fill=False, lw=1.5))
ax.add_patch(
    Rectangle(ws["inner_min"], ws["inner_max"][0] - ws["inner_min"][0], ws["inner_max"][1] - ws["inner_min"][1],
              fill=False, ls=":", lw=0.8, color="grey")
)
for term in task.goal["terms"]:
    if term["kind"] != "regions":
        continue
    k = class_of[term["objects"][0]]
    for r in term["regions"]:
        if r["type"] == "circle":
            ax.add_patch(Circle((r["center"]["x"], r["center"]["y"]), r["radius"], color=colors[k % 10], alpha=0.15))
        else:
            ax.add_patch(Polygon([(p["x"], p["y"]) for p in r["points"]], color=colors[k % 10], alpha=0.15))
for oid, start, end in zip(task.object_ids, plan.start_poses, plan.final_poses):
    c = colors[class_of[oid] % 10]
    ax.add_patch(footprint(shapes[oid], start, color=c, alpha=0.2))
    ax.add_patch(footprint(shapes[oid], end, color=c, alpha=0.9))
for m in plan.motions:
    c = colors[class_of[m.object] % 10]
    ax.plot(m.waypoints[:, 0], m.waypoints[:, 1], "-o", color=c, ms=2.5, lw=1)
ax.set_aspect("equal")
ax.set_xlim(ws["min"][0] - 0.02, ws["max"][0] + 0.02)
ax.set_ylim(ws["min"][1] - 0.02, ws["max"][1] + 0.02)
ax.set_title(f"{task.name} (seed {seed}): {plan.status}, {len(plan.motions)} motions, "
             f"{plan.planning_time_s:.2f} s planning")
ax.set_xlabel("x (m)")
ax.set_ylabel("y (m)")

# %% Show or save
if matplotlib.get_backend().lower() == "agg":
    out = "plan_and_plot.png"
    fig.savefig(out, dpi=120, bbox_inches="tight")
    print("wrote", out)
else:
    plt.show()

# %% The same task closed loop in the execution world (what `corral run --json` prints)
summary = corral.run(task, planner="ocp", seed=seed, budget_s=30.0)
print({k: summary[k] for k in ("success", "stop", "motions", "pushes", "planning_time_s", "objects_at_goal")})

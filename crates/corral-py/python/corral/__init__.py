"""corral: pushing rearrangement planning for many objects on a table.

Built from the same Rust crates as the ``corral`` command-line tool (not a wrapper around
it):

* :class:`Task` -- load a task file or catalog name (``Task.load("ocp/sort-goals-24")``);
* :func:`plan` -- plan in the physics model (``corral plan``), returns a :class:`Plan`
  whose motions hold NumPy arrays of waypoints;
* :func:`run` -- plan and execute closed loop in the execution world (``corral run``),
  returns the ``corral run --json`` summary;
* :class:`Env` -- a Gymnasium-shaped environment stepped by pushes;
* :func:`planners`, :func:`tasks` -- what is registered.

Long calls release the GIL, so threads plan in parallel. Errors are :class:`CorralError`
subclasses carrying corral's messages. Units are SI (metres, radians, kilograms); poses are
``(x, y, theta)`` rows in the order of ``task.object_ids``.
"""

from __future__ import annotations

import json as _json
from typing import Any, Dict, List, Mapping, Optional, Sequence, Union

from . import _corral
from ._corral import (
    ActionError,
    CorralError,
    Motion,
    Plan,
    PlannerError,
    Task,
    TaskError,
    __version__,
)

Params = Union[None, Mapping[str, Any], Sequence[str]]


def _param_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (dict, list, tuple)):
        return _json.dumps(v)
    return str(v)


def _params(params: Params) -> List[str]:
    """``{"s_max": 200, "exec.guard_margin": 0.2}`` or ``["s_max=200"]`` as ``NAME=VALUE`` strings."""
    if params is None:
        return []
    if isinstance(params, str):
        raise TypeError('params: expected a dict {"name": value} or a list of "name=value" strings, got a str')
    if isinstance(params, Mapping):
        return [f"{k}={_param_value(v)}" for k, v in params.items()]
    out = []
    for p in params:
        if not isinstance(p, str):
            raise TypeError(f'params: expected "name=value" strings, got {p!r}')
        out.append(p)
    return out


def _task(task: Union[Task, str]) -> Task:
    if isinstance(task, Task):
        return task
    if isinstance(task, str):
        return Task.load(task)
    raise TypeError(f"task: expected a corral.Task or a task name, got {type(task).__name__}")


def plan(
    task: Union[Task, str],
    planner: str = "ocp",
    seed: Optional[int] = 0,
    budget_s: Optional[float] = 30.0,
    params: Params = None,
) -> Plan:
    """Plans ``task`` in the physics model Π, as ``corral plan`` does.

    Alg. 1 of paper 002 with Π standing in for the world: the planner plans from the task's
    initial arrangement, its plan's predicted outcome becomes the next start, until the goal
    holds or the budget ends.

    Args:
        task: a :class:`Task` (or a catalog name / file path, loaded with seed 0).
        planner: a registered planner (:func:`planners`): ``"ocp"``, ``"nrs"``, ``"kdrrf"``, …
        seed: fixes every planner choice; ``None`` takes ``task.seed``. To reproduce
            ``corral plan --task T --seed S``, load with ``seed=S`` and plan with ``seed=S``.
        budget_s: wall-clock planning budget (s); ``None`` takes the task's paper budget,
            else 30 s.
        params: planner parameter overrides, ``{"s_max": 200}`` or ``["s_max=200"]``
            (``corral planners`` lists them), and task options (``"task.pusher"``).

    Returns:
        A :class:`Plan`: ``status``, ``goal_reached``, ``motions`` (each with a
        ``waypoints`` array of shape ``(k, 3)``), ``statistics``, ``summary`` (the
        ``corral plan --json`` object) and ``to_dict()`` (the ``corral plan --out`` file).

    Raises:
        PlannerError: unknown planner, bad parameter or budget.
    """
    return _corral.plan(_task(task), planner, seed, budget_s, _params(params))


def run(
    task: Union[Task, str],
    planner: str = "ocp",
    seed: Optional[int] = 0,
    budget_s: Optional[float] = 30.0,
    params: Params = None,
) -> Dict[str, Any]:
    """Plans and executes ``task`` closed loop, as ``corral run`` does.

    A pusher executes every planned motion in the execution world Γ (friction, mass and
    sensing differ from Π, drawn from ``seed``), the planner replans from what it observes,
    until the goal holds on the observation or a budget ends.

    Args:
        task: a :class:`Task` (or a catalog name / file path, loaded with seed 0).
        planner: a registered planner (:func:`planners`).
        seed: the planner's and the execution world's seed; ``None`` takes ``task.seed``.
        budget_s: total planning budget (s); ``None``: the task's paper budget, else 30 s.
        params: planner parameters (``"s_max"``) and run parameters (``"exec.guard_margin"``,
            ``"world.push_speed"``, ``"strategy.horizon"``, ``"push.clearance"``,
            ``"model.dt"``), and task options (``"task.pusher"``).

    Returns:
        The summary ``corral run --json`` prints, as a dict with the same keys and values
        (``success``, ``stop``, ``motions``, ``pushes``, ``planning_time_s``, …).
    """
    return _corral.run(_task(task), planner, seed, budget_s, _params(params))


def planners() -> List[Dict[str, Any]]:
    """The registered planners with their parameters (``corral planners --json``)."""
    return _corral.planners()


def tasks() -> List[Dict[str, Any]]:
    """The task catalog (``corral tasks list --json``): name, description, objects, classes, budget_s."""
    return _corral.tasks()


from ._env import Env  # noqa: E402  (needs the names above)

__all__ = [
    "ActionError",
    "CorralError",
    "Env",
    "Motion",
    "Plan",
    "PlannerError",
    "Task",
    "TaskError",
    "__version__",
    "plan",
    "planners",
    "run",
    "tasks",
]

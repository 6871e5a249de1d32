"""``corral.Env``: a Gymnasium-shaped environment over corral's execution world Γ."""

from __future__ import annotations

import math
from numbers import Integral
from typing import Any, Dict, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _corral
from ._corral import ActionError, Task

try:  # Gymnasium is optional: with it, Env is a gymnasium.Env with spaces
    import gymnasium as _gym
    from gymnasium import spaces as _spaces
except ImportError:  # pragma: no cover - exercised only without gymnasium
    _gym = None
    _spaces = None

_Base: Any = _gym.Env if _gym is not None else object


def _params(params: Any):
    from . import _params as p

    return p(params)


class Env(_Base):
    """A pushing-rearrangement environment with Gymnasium's interface.

    An episode is an episode of corral's execution world Γ: rapier2d physics whose table
    friction, contact friction and masses are drawn per episode from the seed, a pusher that
    moves lifted between pushes and pushes objects on the table, and noisy pose
    observations (2 mm, 1°), exactly as in ``corral run``.

    **Action** -- one push ``(object, alpha, beta, distance)``, given as a dict
    ``{"object": i, "alpha": a, "beta": b, "distance": d}`` or a sequence of the four:

    * ``object``: the object's *index* (``0 … n-1``, the order of ``task.object_ids`` and of
      the pose arrays; not its file id).
    * ``alpha`` (rad): the contact angle, in the object's body frame. The contact point P is
      where a ray coming from body direction ``alpha`` toward the object's centre first hits
      the object's boundary: ``alpha = 0`` is the object's local +x side, ``pi/2`` its +y
      side (paper 002, Sec. III-B, Fig. 3; ``corral_push::contact_point``).
    * ``beta`` (rad): the pushing direction, in the object's body frame (world direction
      ``theta + beta``, theta the object's observed orientation). A push through the centre
      from behind has ``alpha = beta + pi``; an offset contact turns the object.
    * ``distance`` (m): how far the pusher moves along ``beta``, ``0 … max_push_distance``.

    The pusher is placed behind P by its own depth plus a clearance (``push.clearance``,
    5 mm), facing ``theta + beta``, computed from the *observed* pose as a robot would; it
    transits there lifted, is lowered if its footprint is free (checked against the true
    arrangement), and moves ``distance`` at the push speed, then the objects settle. A push
    whose start is off the table, occluded by another object or an obstacle is not made:
    ``info["executed"]`` is False and ``info["blocked"]`` says why (no exception: such an
    action is legal, just useless). Malformed actions (unknown object, non-finite values,
    distance out of range) raise :class:`ActionError`.

    With ``planner_in_loop=True``, ``step(None)`` runs one planning cycle of ``planner``
    from the observation and executes its plan in Γ (the loop of ``corral run``, one cycle
    per step: boundary guard, planning for the loop's tightened goal, execution of every
    motion with the closed-loop pushing strategy, which also learns from the agent's
    pushes); push actions still work in between. Agent pushes always transit lifted, also
    on tasks whose pusher stays on the table (``transit = "planar"``); planner steps follow
    the task's transit mode.

    **Observation** -- ``{"poses": float64 (n, 3) observed (x, y, theta) per object,
    "pusher": float64 (3,) pusher pose}``.

    **Reward** -- the decrease of the goal heuristic h on the true arrangement,
    ``h(before) - h(after)``, plus ``success_reward`` on a step after which the goal holds.
    **terminated** -- the goal holds on the true arrangement (the task's own goal).
    **truncated** -- ``max_steps`` steps were taken (or, with a planner in the loop, its
    planning budget is used up).

    **info** -- ``executed``, ``blocked``, ``push_start`` (pusher start pose or None),
    ``heuristic``, ``objects_at_goal``, ``goal_reached``, ``true_poses`` ((n, 3) array),
    ``step``, ``seed``, ``robot_time_s``, ``pushes``, ``push_travel_m``, ``transit_m``,
    ``planning_time_s`` and, after planner steps, ``planner_status``, ``planned_motions``,
    ``executed_motions``, …

    Args:
        task: a :class:`Task` or a catalog name / file path.
        planner_in_loop: run ``planner`` on ``step(None)``.
        seed: the first episode's seed (materials and observation noise); later
            ``reset()`` calls without a seed take the next integers.
        planner: the planner for ``planner_in_loop``.
        params: run parameters (``world.*``, ``strategy.*``, ``push.*``, ``exec.*``,
            ``model.*``), task options (``task.pusher``) and, with a planner in the loop,
            planner parameters.
        budget_s: the planner's total planning budget per episode (default: the task's
            paper budget, else 30 s).
        max_steps: steps after which an episode is truncated (0: never).
        max_push_distance: longest push an action may ask for (m).
        success_reward: reward added on reaching the goal.
        render_mode: ``"rgb_array"`` (``render()`` returns an RGB frame) or None.
        render_width: width of rendered frames in pixels.
        robot: ``"floating"`` (the planners' floating pusher, default) or ``"panda"``: a
            7-DoF Franka Emika Panda executes every push and transit (inverse kinematics,
            Eq. 8 null-space control, joint-limit, singularity and self-collision monitors,
            base behind the table's -x edge; ``robot.*`` params for the rest). A push the
            arm refuses or stops is reported in ``info["blocked"]``; ``info`` adds
            ``joint_path_rad``, ``monitor_events`` and ``arm_stop``, and ``render()`` draws
            the arm's projection.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}

    def __init__(
        self,
        task: Union[Task, str],
        planner_in_loop: bool = False,
        seed: int = 0,
        *,
        planner: str = "ocp",
        params: Any = None,
        budget_s: Optional[float] = None,
        max_steps: int = 200,
        max_push_distance: float = 0.1,
        success_reward: float = 1.0,
        render_mode: Optional[str] = "rgb_array",
        render_width: int = 480,
        robot: str = "floating",
    ) -> None:
        if isinstance(task, str):
            task = Task.load(task)
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f'render_mode must be "rgb_array" or None, got {render_mode!r}')
        self._core = _corral.EnvCore(
            task,
            bool(planner_in_loop),
            int(seed),
            planner,
            _params(params),
            budget_s,
            int(max_steps),
            float(max_push_distance),
            float(success_reward),
            str(robot),
        )
        self.task: Task = self._core.task
        self.n_objects: int = self._core.n_objects
        self.max_push_distance: float = float(max_push_distance)
        self.planner_in_loop: bool = bool(planner_in_loop)
        self.render_mode = render_mode
        self.render_width = int(render_width)
        self.action_space = None
        self.observation_space = None
        if _spaces is not None:
            (x0, y0), (x1, y1) = self._core.workspace
            # generous bounds: an object pushed over the table's edge still lies inside
            wx, wy = x1 - x0, y1 - y0
            lo = np.array([x0 - wx, y0 - wy, -math.pi], dtype=np.float64)
            hi = np.array([x1 + wx, y1 + wy, math.pi], dtype=np.float64)
            n = self.n_objects
            self.observation_space = _spaces.Dict(
                {
                    "poses": _spaces.Box(np.tile(lo, (n, 1)), np.tile(hi, (n, 1)), dtype=np.float64),
                    "pusher": _spaces.Box(lo, hi, dtype=np.float64),
                }
            )
            self.action_space = _spaces.Dict(
                {
                    "object": _spaces.Discrete(n),
                    "alpha": _spaces.Box(-math.pi, math.pi, shape=(), dtype=np.float64),
                    "beta": _spaces.Box(-math.pi, math.pi, shape=(), dtype=np.float64),
                    "distance": _spaces.Box(0.0, self.max_push_distance, shape=(), dtype=np.float64),
                }
            )

    # -- Gymnasium API -------------------------------------------------------------------

    def reset(
        self, seed: Optional[int] = None, options: Optional[Mapping[str, Any]] = None
    ) -> Tuple[Dict[str, np.ndarray], Dict[str, Any]]:
        """Starts an episode: ``(obs, info)``.

        ``seed`` fixes the episode's materials and observation noise (None: the next seed).
        ``options={"poses": array (n, 3)}`` starts from that arrangement instead of the
        task's initial one.
        """
        if _gym is not None:
            super().reset(seed=seed)
        poses = None
        if options:
            unknown = set(options) - {"poses"}
            if unknown:
                raise ValueError(f"reset options: unknown {sorted(unknown)}; the one option is 'poses'")
            if options.get("poses") is not None:
                poses = np.ascontiguousarray(options["poses"], dtype=np.float64)
        if seed is not None and (isinstance(seed, bool) or not isinstance(seed, Integral) or seed < 0):
            raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
        obs, info = self._core.reset(None if seed is None else int(seed), poses)
        return obs, info

    def step(self, action: Any) -> Tuple[Dict[str, np.ndarray], float, bool, bool, Dict[str, Any]]:
        """One push (or, with ``action=None`` and a planner in the loop, one planning
        cycle): ``(obs, reward, terminated, truncated, info)``."""
        if action is None:
            return self._core.plan_step()
        obj, alpha, beta, distance = _parse_action(action)
        return self._core.push(obj, alpha, beta, distance)

    def render(self) -> Optional[np.ndarray]:
        """The true arrangement, the pusher and the last push as an RGB array
        ``(height, width, 3)`` of uint8 (None when ``render_mode`` is None)."""
        if self.render_mode is None:
            return None
        return self._core.render(self.render_width)

    def close(self) -> None:
        """Nothing to release (the world is freed with the environment)."""

    def __repr__(self) -> str:
        return f"<corral.Env task={self.task.name!r} objects={self.n_objects} planner_in_loop={self.planner_in_loop}>"


def _scalar(v: Any, name: str) -> float:
    try:
        x = float(np.asarray(v, dtype=np.float64).reshape(()))
    except (TypeError, ValueError) as e:
        raise ActionError(f"action {name}: expected a number, got {v!r}") from e
    return x


def _parse_action(action: Any) -> Tuple[int, float, float, float]:
    if isinstance(action, Mapping):
        missing = [k for k in ("object", "alpha", "beta", "distance") if k not in action]
        if missing:
            raise ActionError(
                f"action: missing {missing}; a push is {{'object': index, 'alpha': rad, 'beta': rad, 'distance': m}}"
            )
        parts: Sequence[Any] = (action["object"], action["alpha"], action["beta"], action["distance"])
    else:
        try:
            parts = list(np.asarray(action, dtype=object).reshape(-1)) if not isinstance(action, (str, bytes)) else []
        except Exception:
            parts = []
        if len(parts) != 4:
            raise ActionError(
                f"action: expected a push (object, alpha, beta, distance) or a dict with those keys, got {action!r}"
            )
    obj = parts[0]
    if isinstance(obj, bool):
        raise ActionError(f"action object: expected an object index, got {obj!r}")
    if isinstance(obj, Integral):
        index = int(obj)
    else:
        x = _scalar(obj, "object")
        if not (math.isfinite(x) and x.is_integer()):
            raise ActionError(f"action object: expected an object index, got {obj!r}")
        index = int(x)
    if not -(2**63) <= index < 2**63:
        raise ActionError(f"action object: {index} is not an object index")
    return index, _scalar(parts[1], "alpha"), _scalar(parts[2], "beta"), _scalar(parts[3], "distance")


if _gym is not None and "corral/Push-v0" not in _gym.registry:
    # gymnasium.make("corral/Push-v0", task="ocp/sort-goals-24", seed=0)
    _gym.register(id="corral/Push-v0", entry_point="corral._env:Env")

"""Type stubs of the corral package (pushing rearrangement planning).

Units are SI (metres, radians, kilograms). Poses are ``(x, y, theta)`` rows, one per object,
in the order of ``Task.object_ids``.
"""

from typing import Any, Dict, List, Literal, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

FloatArray = npt.NDArray[np.float64]
Params = Union[None, Mapping[str, Any], Sequence[str]]
PushAction = Union[Mapping[str, Any], Sequence[float], FloatArray]
PlanStatus = Literal[
    "exact", "approximate", "timeout", "invalid-start", "unsupported-task", "infeasible", "aborted", "gave-up"
]

class CorralError(Exception):
    """Base class of the errors corral raises; the message is corral's own."""

class TaskError(CorralError):
    """A task file or catalog name that cannot be used."""

class PlannerError(CorralError):
    """An unknown planner, a bad planner or run parameter, or a bad planning budget."""

class ActionError(CorralError):
    """An environment action that is not a push (unknown object, non-finite, out of range, before reset)."""

class Task:
    """A rearrangement task: table, objects and initial arrangement, goal, pusher. Immutable."""

    @staticmethod
    def load(name_or_path: str, seed: Optional[int] = 0) -> Task:
        """Loads a task file or catalog name; ``seed`` places generated objects (None: the file's seed, else 0).

        Raises TaskError with corral's message.
        """
    @staticmethod
    def from_toml(text: str, seed: Optional[int] = 0) -> Task:
        """Builds a task from the text of a task file (docs/task-format.md)."""
    @property
    def name(self) -> str: ...
    @property
    def description(self) -> str: ...
    @property
    def seed(self) -> int:
        """The seed that placed the generated objects."""
    @property
    def budget_s(self) -> Optional[float]:
        """The planning budget of the task's source paper (s), if any."""
    @property
    def object_ids(self) -> npt.NDArray[np.int64]:
        """Object ids of the task file, in object order, shape (n,)."""
    @property
    def classes(self) -> List[str]: ...
    @property
    def initial_poses(self) -> FloatArray:
        """Initial arrangement, shape (n, 3)."""
    @property
    def objects(self) -> List[Dict[str, Any]]:
        """Objects: id, class, shape (as in a task file), pose ([x, y, theta]), mass, friction."""
    @property
    def goal(self) -> Dict[str, Any]:
        """``{"terms": [...]}``; each term has ``kind`` "regions", "poses" or "clusters"."""
    @property
    def workspace(self) -> Dict[str, Any]:
        """min, max (outer rectangle), out_of_bounds (band), inner_min, inner_max."""
    @property
    def pusher(self) -> Dict[str, Any]:
        """The pusher as in a task file, e.g. ``{"type": "disk", "radius": 0.01}``."""
    def describe(self) -> Dict[str, Any]:
        """All of the above in one dict (the planning service's ``task`` answer)."""
    def to_toml(self) -> str:
        """The concrete instance as a task file (``corral tasks generate``)."""
    def heuristic(self, poses: Optional[npt.ArrayLike] = None) -> float:
        """The goal heuristic h of an arrangement (default: the initial one)."""
    def goal_satisfied(self, poses: Optional[npt.ArrayLike] = None) -> bool: ...
    def objects_at_goal(self, poses: Optional[npt.ArrayLike] = None) -> int: ...
    def render(self, poses: Optional[npt.ArrayLike] = None, width: int = 640) -> npt.NDArray[np.uint8]:
        """An RGB picture (height, width, 3) of an arrangement with the goal."""
    def __len__(self) -> int: ...

class Motion:
    """One object motion of a plan."""

    @property
    def object(self) -> int:
        """Id of the moved object."""
    @property
    def index(self) -> int:
        """Index of the moved object (into object_ids and pose arrays)."""
    @property
    def mode(self) -> Literal["straight-line", "soft-a-star", "other"]: ...
    @property
    def waypoints(self) -> FloatArray:
        """The object's waypoints, shape (k, 3)."""
    @property
    def predicted(self) -> Optional[FloatArray]:
        """Π's predicted arrangement after the motion, shape (n, 3)."""
    def __len__(self) -> int: ...

class Plan:
    """A plan found in the physics model Π (what ``corral plan`` reports)."""

    @property
    def status(self) -> PlanStatus: ...
    @property
    def goal_reached(self) -> bool: ...
    @property
    def planning_time_s(self) -> float: ...
    @property
    def motions(self) -> List[Motion]: ...
    @property
    def policy_pushes(self) -> List[Dict[str, Any]]:
        """NRS-family policy pushes: chain, dock, lateral, transit, path, ee_path, predicted."""
    @property
    def start_poses(self) -> FloatArray: ...
    @property
    def final_poses(self) -> FloatArray: ...
    @property
    def statistics(self) -> Dict[str, Any]:
        """Counters (nodes, expansions, rollouts, sim_steps, mode1, mode2, …), cycles,
        planning_time_s, heuristic, objects_at_goal, objects, motions, pushes."""
    @property
    def summary(self) -> Dict[str, Any]:
        """The object ``corral plan --json`` prints."""
    def to_dict(self) -> Dict[str, Any]:
        """The plan file ``corral plan --out`` writes."""
    def to_json(self) -> str:
        """The plan file as JSON text (``corral render --plan`` reads it)."""

def plan(
    task: Union[Task, str],
    planner: str = "ocp",
    seed: Optional[int] = 0,
    budget_s: Optional[float] = 30.0,
    params: Params = None,
) -> Plan:
    """Plans in the physics model Π (``corral plan``). Releases the GIL.

    seed None: task.seed; budget_s None: the task's paper budget, else 30 s; params: planner
    parameters and task options, ``{"s_max": 200}`` or ``["s_max=200"]``.
    Raises PlannerError.
    """

def run(
    task: Union[Task, str],
    planner: str = "ocp",
    seed: Optional[int] = 0,
    budget_s: Optional[float] = 30.0,
    params: Params = None,
) -> Dict[str, Any]:
    """Plans and executes closed loop in the execution world (``corral run``); returns the
    ``corral run --json`` summary. Releases the GIL. Raises PlannerError."""

def planners() -> List[Dict[str, Any]]:
    """The registered planners and their parameters (``corral planners --json``)."""

def tasks() -> List[Dict[str, Any]]:
    """The task catalog (``corral tasks list --json``)."""

Obs = Dict[str, FloatArray]

class Env:
    """A Gymnasium-shaped environment over the execution world Γ (a ``gymnasium.Env`` when
    Gymnasium is installed; registered as ``"corral/Push-v0"``).

    Action: a push ``(object, alpha, beta, distance)`` (dict or sequence). ``object`` is the
    object's index; ``alpha`` the contact angle in the object's body frame (the contact point
    is where a ray from body direction alpha toward the centre meets the boundary; 0 is the
    object's local +x side); ``beta`` the push direction in the body frame (world direction
    theta + beta); ``distance`` the pusher's travel in metres, 0 to ``max_push_distance``.
    A centred push from behind has ``alpha = beta + pi``. ``None`` (with
    ``planner_in_loop=True``): one planning cycle of the planner, executed in Γ.

    Observation: ``{"poses": (n, 3) observed poses, "pusher": (3,) pusher pose}``.
    Reward: decrease of the goal heuristic on the true arrangement, plus ``success_reward``
    on reaching the goal. terminated: the goal holds; truncated: ``max_steps`` reached (or
    the planner's budget used up).

    ``robot="panda"``: a 7-DoF Franka Emika Panda executes every push (inverse kinematics,
    null-space control, joint-limit, singularity and self-collision monitors); a push it
    cannot execute is not made (``info["blocked"]``), and ``info`` adds ``joint_path_rad``,
    ``monitor_events`` and ``arm_stop``. The default is the floating pusher.
    """

    metadata: Dict[str, Any]
    task: Task
    n_objects: int
    max_push_distance: float
    planner_in_loop: bool
    render_mode: Optional[str]
    render_width: int
    action_space: Any
    observation_space: Any

    def __init__(
        self,
        task: Union[Task, str],
        planner_in_loop: bool = False,
        seed: int = 0,
        *,
        planner: str = "ocp",
        params: Params = None,
        budget_s: Optional[float] = None,
        max_steps: int = 200,
        max_push_distance: float = 0.1,
        success_reward: float = 1.0,
        render_mode: Optional[str] = "rgb_array",
        render_width: int = 480,
        robot: str = "floating",
    ) -> None: ...
    def reset(
        self, seed: Optional[int] = None, options: Optional[Mapping[str, Any]] = None
    ) -> Tuple[Obs, Dict[str, Any]]:
        """Starts an episode; ``options={"poses": (n, 3)}`` sets the start arrangement."""
    def step(self, action: Optional[PushAction]) -> Tuple[Obs, float, bool, bool, Dict[str, Any]]:
        """One push (or one planning cycle for ``None``); raises ActionError for a malformed action."""
    def render(self) -> Optional[npt.NDArray[np.uint8]]:
        """RGB frame (height, width, 3) of the true arrangement, the pusher and the last push."""
    def close(self) -> None: ...

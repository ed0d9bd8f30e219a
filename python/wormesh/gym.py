"""``wormesh.gym.MeshEnv``: a Gymnasium environment whose step is one gait cycle.

Registered as ``wormesh/Mesh-v0`` on import::

    import gymnasium as gym
    import wormesh.gym
    env = gym.make("wormesh/Mesh-v0", gait="fig9a", reward="speed", direction_deg=90)

One episode is one simulation (``wormesh_study::cycles``): an action sets the next cycle's
gait, blended in phase-continuously over ``blend`` of a cycle from the cycle's start
(``GaitSequence``), and the shape engine's body model of a gait is built once and kept
while the gait is. The run is deterministic: the same seed and actions give bit-identical
observations.

Actions (``action=``):

- ``"gait"`` (default): ``[A_v, A_h, beta, sigma]`` of every active JM, rad, in the start
  gait's basis, within the formation's joint limits (pitch, yaw) and [0, 2 pi] for the
  phases. The period (``w``) and the active chains stay the start gait's. With the linear
  mechanism on the firmware drive (``rapier-firmware``), A_h > A_v is refused by name.
- ``"velocity"``: ``[v_x, v_y, omega]`` in the body frame (m/s, rad/s), turned into a gait of
  the controller's table (``controller=``, as ``wormesh follow --controller``) each cycle;
  bounded by the table's longest stride and largest turn per cycle.

An action outside the space raises :class:`wormesh.errors.OutOfRangeError` naming the
parameter (never clipped).

Observation (float64): ``[x, y, cos heading, sin heading, v_x, v_y, omega, A_v, A_h, beta,
sigma]``: the mesh pose (ground frame of the start, m; the mesh frame's heading), the
body-frame velocity over the last cycle (m/s, rad/s) and the gait in effect (rad).

Rewards (``reward=``):

- ``"speed"``: the COM's speed along ``direction_deg`` (ground frame, degrees from +x) over
  the cycle, mm/s.
- ``"goal"``: the decrease of the distance to the goal over the cycle, mm; the episode
  terminates within ``goal_tolerance_mm`` of it. ``goal_mm=None`` draws the goal from the
  seeded generator on a circle of ``goal_radius_mm``.

The episode is truncated after ``max_cycles`` cycles.
"""

import math
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import gymnasium
import numpy as np
from gymnasium import spaces

from . import _core
from .errors import InputError, OutOfRangeError
from .specs import Formation, Gait, Terrain, _formation, _gait, _src, _terrain

__all__ = ["MeshEnv", "make_vec", "ENV_ID"]

ENV_ID = "wormesh/Mesh-v0"

_ACTIONS = ("gait", "velocity")
_REWARDS = ("speed", "goal")


class MeshEnv(gymnasium.Env):
    """A WORMESH-II mesh steered one gait cycle a step (see the module's doc)."""

    metadata: Dict[str, Any] = {"render_modes": []}

    def __init__(
        self,
        gait: Union[Gait, str] = "fig9a",
        formation: Union[None, Formation, str] = None,
        terrain: Union[None, Terrain, str] = None,
        engine: str = "shape",
        action: str = "gait",
        reward: str = "speed",
        direction_deg: float = 90.0,
        goal_mm: Optional[Sequence[float]] = (0.0, 100.0),
        goal_radius_mm: float = 100.0,
        goal_tolerance_mm: float = 10.0,
        max_cycles: int = 50,
        blend: float = 0.1,
        dt: Optional[float] = None,
        controller: str = "builtin",
        substep: Optional[float] = None,
        iterations: Optional[int] = None,
        render_mode: Optional[str] = None,
    ) -> None:
        super().__init__()
        if action not in _ACTIONS:
            raise InputError(
                f"`action` = {action!r} is unknown: allowed {', '.join(_ACTIONS)}", "action", action,
                ", ".join(_ACTIONS))
        if reward not in _REWARDS:
            raise InputError(
                f"`reward` = {reward!r} is unknown: allowed {', '.join(_REWARDS)}", "reward", reward,
                ", ".join(_REWARDS))
        if render_mode is not None:
            raise InputError(f"`render_mode` = {render_mode!r}: this environment does not render",
                             "render_mode", render_mode, "None")
        for name, value, low in (("direction_deg", direction_deg, -math.inf),
                                 ("goal_radius_mm", goal_radius_mm, 0.0),
                                 ("goal_tolerance_mm", goal_tolerance_mm, 0.0)):
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= low):
                raise OutOfRangeError(f"`{name}` = {value!r} is out of range: allowed a finite number"
                                      + (f" >= {low}" if low > -math.inf else ""), name, repr(value))
        if goal_mm is not None:
            goal = [float(v) for v in goal_mm]
            if len(goal) != 2 or not all(math.isfinite(v) for v in goal):
                raise OutOfRangeError(f"`goal_mm` = {goal_mm!r} is out of range: allowed (x, y) in mm",
                                      "goal_mm", repr(goal_mm))
        self.render_mode = render_mode
        self._gait = _gait(gait)
        self._formation = _formation(formation)
        self._terrain = _terrain(terrain)
        self._engine = engine
        self._action_kind = action
        self._reward_kind = reward
        self._direction = math.radians(direction_deg)
        self._goal_mm = None if goal_mm is None else (float(goal_mm[0]), float(goal_mm[1]))
        self._goal_radius = goal_radius_mm * 1e-3
        self._tolerance = goal_tolerance_mm * 1e-3
        self._settings = (int(max_cycles), float(blend), dt,
                          controller if action == "velocity" else None, substep, iterations)
        self._run = self._new_run()
        bounds = np.array(self._run.bounds(), dtype=np.float64)
        if action == "gait":
            self.action_space = spaces.Box(bounds[:, 0], bounds[:, 1], dtype=np.float64)
        else:
            reach = self._run.reach()
            stride, turn = reach if reach is not None else (0.0, 0.0)
            v = stride / self._run.period
            w = turn / self._run.period
            high = np.array([v, v, w], dtype=np.float64)
            self.action_space = spaces.Box(-high, high, dtype=np.float64)
        inf = np.full(7, np.inf)
        low = np.concatenate([-inf, bounds[:, 0]])
        high = np.concatenate([inf, bounds[:, 1]])
        low[2:4], high[2:4] = -1.0, 1.0
        self.observation_space = spaces.Box(low, high, dtype=np.float64)
        self._goal = np.zeros(2)
        self._last = np.zeros(3)

    def _new_run(self) -> "_core.CycleRunner":
        max_cycles, blend, dt, controller, substep, iterations = self._settings
        return _core.CycleRunner(
            self._gait._src, list(self._gait._sets), _src(self._formation), _src(self._terrain),
            self._engine, substep, iterations, max_cycles, blend, dt, controller)

    @property
    def period(self) -> float:
        """The length of a step: one gait cycle, s."""
        return float(self._run.period)

    @property
    def goal(self) -> np.ndarray:
        """The goal of the episode (``reward="goal"``), ground frame, m."""
        return self._goal.copy()

    def _observation(self) -> np.ndarray:
        x, y, theta = self._run.pose()
        params = self._run.params()
        obs = np.array([x, y, math.cos(theta), math.sin(theta), *self._last, *params],
                       dtype=np.float64)
        return obs

    def _info(self) -> Dict[str, Any]:
        x, y, theta = self._run.pose()
        return {
            "cycle": self._run.cycles,
            "time_s": self._run.time,
            "pose": (x, y, theta),
            "distance_to_goal_m": float(np.hypot(*(self._goal - (x, y)))),
        }

    def reset(self, *, seed: Optional[int] = None,
              options: Optional[Dict[str, Any]] = None) -> Tuple[np.ndarray, Dict[str, Any]]:
        """A new episode: a new run in the start gait (its body model built anew)."""
        super().reset(seed=seed)
        self._run = self._new_run()
        self._last = np.zeros(3)
        if self._goal_mm is not None:
            self._goal = np.array(self._goal_mm) * 1e-3
        else:
            angle = float(self.np_random.uniform(0.0, 2.0 * math.pi))
            self._goal = self._goal_radius * np.array([math.cos(angle), math.sin(angle)])
        return self._observation(), self._info()

    def step(self, action: Any) -> Tuple[np.ndarray, float, bool, bool, Dict[str, Any]]:
        """One gait cycle with ``action`` (see the module's doc)."""
        a = np.asarray(action, dtype=np.float64).reshape(-1)
        if a.shape != self.action_space.shape:
            raise OutOfRangeError(
                f"`action` has shape {a.shape}: allowed {self.action_space.shape}", "action",
                repr(a.shape), repr(self.action_space.shape))
        if self._action_kind == "gait":
            start, end, stride, changed = self._run.step([float(v) for v in a])
        else:
            low, high = self.action_space.low, self.action_space.high
            for k, name in enumerate(("v_x", "v_y", "omega")):
                if not (low[k] <= a[k] <= high[k]):
                    raise OutOfRangeError(
                        f"`{name}` = {a[k]} is out of range: allowed [{low[k]}, {high[k]}] "
                        "(the controller's reach per cycle)", name, repr(a[k]),
                        f"[{low[k]}, {high[k]}]")
            start, end, stride, changed = self._run.step_velocity([float(v) for v in a])
        period = self._run.period
        self._last = np.array(stride) / period
        dx, dy = end[0] - start[0], end[1] - start[1]
        terminated = False
        if self._reward_kind == "speed":
            along = dx * math.cos(self._direction) + dy * math.sin(self._direction)
            reward = 1e3 * along / period
        else:
            before = float(np.hypot(*(self._goal - start[:2])))
            after = float(np.hypot(*(self._goal - end[:2])))
            reward = 1e3 * (before - after)
            terminated = after <= self._tolerance
        truncated = bool(self._run.done) and not terminated
        info = self._info()
        info["gait_changed"] = changed
        return self._observation(), float(reward), terminated, truncated, info


def make_vec(num_envs: int, vectorization_mode: str = "sync", **kwargs: Any) -> gymnasium.vector.VectorEnv:
    """``num_envs`` copies of :class:`MeshEnv` (``kwargs``) as one vector environment:
    ``sync`` (one process) or ``async`` (a process each: the cores used in parallel)."""
    if vectorization_mode not in ("sync", "async"):
        raise InputError(f"`vectorization_mode` = {vectorization_mode!r} is unknown: allowed sync, async",
                         "vectorization_mode", vectorization_mode, "sync, async")
    if not (isinstance(num_envs, int) and num_envs >= 1):
        raise OutOfRangeError(f"`num_envs` = {num_envs!r} is out of range: allowed an integer >= 1",
                              "num_envs", repr(num_envs), ">= 1")
    fns: List[Any] = [lambda: MeshEnv(**kwargs) for _ in range(num_envs)]
    if vectorization_mode == "sync":
        return gymnasium.vector.SyncVectorEnv(fns)
    return gymnasium.vector.AsyncVectorEnv(fns)


def _register() -> None:
    if ENV_ID not in gymnasium.registry:
        gymnasium.register(id=ENV_ID, entry_point="wormesh.gym:MeshEnv")


_register()

"""The one-gait runs (``simulate``, ``predict``, ``shape``) and the closed loop
(``follow``, ``goto``): the CLI's commands, with NumPy results.

Each returns a result whose ``summary`` is the dict the CLI prints with ``--json`` (its
keys also attributes: ``r.v_y_mm_s``) and whose arrays are NumPy (SI: m, rad, s). Nothing
is written unless ``out`` names a folder (then the CLI's files: CSV, ``summary.json``,
plots, ``run.json``). The GIL is released during a run; Ctrl-C stops it (the finished
part of an ``out`` folder is kept, marked interrupted) and raises ``KeyboardInterrupt``.
"""

import json
import os
import tempfile
from typing import Any, Dict, Iterator, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _core
from ._arrays import arrays
from .specs import Formation, Gait, Terrain, _formation, _gait, _src, _terrain

__all__ = [
    "Result",
    "SimulationResult",
    "PredictionResult",
    "ShapeResult",
    "FollowResult",
    "simulate",
    "predict",
    "shape",
    "follow",
    "goto",
]

PathLike = Union[str, "os.PathLike[str]"]


def _command(name: str, **kw: Any) -> Sequence[str]:
    """The provenance's command: the call, as ``wormesh.simulate`` and its arguments."""
    return [f"python:wormesh.{name}"] + [f"{k}={v!r}" for k, v in kw.items() if v is not None]


class Result(Mapping[str, Any]):
    """A run's summary (a read-only mapping, keys also attributes) and its arrays."""

    def __init__(self, summary_json: str, raw: Dict[str, Any]) -> None:
        self._summary: Dict[str, Any] = json.loads(summary_json)
        # A run that wrote no files names none (the CLI's runs always write them).
        for key in ("trajectory_csv", "shape_csv"):
            if self._summary.get(key) == "":
                self._summary[key] = None
        self._arrays = arrays(raw)

    @property
    def summary(self) -> Dict[str, Any]:
        """The summary, as ``--json`` prints it (a copy)."""
        return json.loads(json.dumps(self._summary))

    def __getattr__(self, name: str) -> Any:
        if name.startswith("_"):
            raise AttributeError(name)
        if name in self._arrays:
            return self._arrays[name]
        try:
            return self._summary[name]
        except KeyError:
            raise AttributeError(
                f"{type(self).__name__} has no attribute {name!r} (summary keys: "
                f"{', '.join(sorted(self._summary))})"
            ) from None

    def __getitem__(self, key: str) -> Any:
        return self._summary[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._summary)

    def __len__(self) -> int:
        return len(self._summary)

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {len(self._summary)} summary keys>"


class _Trajectory(Result):
    @property
    def t(self) -> np.ndarray:
        """Sample times, s, shape (N,)."""
        return self._arrays["t"]

    @property
    def heading(self) -> np.ndarray:
        """The body heading at each sample (the gait frame of the active chains), rad, (N,)."""
        return self._arrays["heading"]

    @property
    def com(self) -> np.ndarray:
        """The centre of mass in the ground frame, m, (N, 2)."""
        return self._arrays["com"]

    @property
    def com_pose(self) -> np.ndarray:
        """The COM pose: x, y (m) and the heading (rad), (N, 3)."""
        return np.column_stack([self.com, self.heading])

    @property
    def cms(self) -> np.ndarray:
        """Every CM's position in the ground frame, m, (N, CMs, 2), CMs in ``bodies[1:]``' order."""
        return self._arrays["cms"]

    @property
    def bodies(self) -> Sequence[str]:
        """The bodies of the trajectory: ``COM`` then the CMs."""
        return list(self._arrays["bodies"])


class SimulationResult(_Trajectory):
    """The result of :func:`simulate` (the summary of ``wormesh simulate --json``)."""

    @property
    def joint_angles(self) -> np.ndarray:
        """The commanded joint angles (Eq. 1) of every JM at each sample: pitch and yaw per
        universal joint, rad, (N, JMs, 2); zero for inactive JMs. The engines do not report
        their joints' measured angles (see ``joint_tracking_rms_deg`` for rapier's error)."""
        return self._arrays["joint_angles"]

    @property
    def jms(self) -> Sequence[str]:
        """The JMs' names, in ``joint_angles``' order."""
        return list(self._arrays["jms"])

    @property
    def contact_forces(self) -> None:
        """Per-contact forces are not reported by the engines: None. The summary gives their
        range (``normal_force_range_n``) and counts (``loaded_contacts_range``)."""
        return None


class PredictionResult(SimulationResult):
    """The result of :func:`predict` (the summary of ``wormesh predict --json``)."""


class ShapeResult(Result):
    """The result of :func:`shape` (the summary of ``wormesh shape --json``)."""

    @property
    def t(self) -> np.ndarray:
        """The instants of the cycle, s, (N,)."""
        return self._arrays["t"]

    @property
    def poses(self) -> np.ndarray:
        """Every CM's pose in the mesh frame: x, y, z (m), roll, pitch, yaw (rad), (N, CMs, 6)."""
        return self._arrays["poses"]

    @property
    def residual(self) -> np.ndarray:
        """The closure residual of each instant, m, (N,)."""
        return self._arrays["residual"]

    @property
    def energy(self) -> np.ndarray:
        """The spring energy of each instant, J, (N,)."""
        return self._arrays["energy"]

    @property
    def joint_angles(self) -> np.ndarray:
        """The commanded joint angles at each instant, rad, (N, JMs, 2)."""
        return self._arrays["joint_angles"]

    @property
    def bodies(self) -> Sequence[str]:
        """The CMs, in ``poses``' order."""
        return list(self._arrays["bodies"])


class FollowResult(_Trajectory):
    """The result of :func:`follow` and :func:`goto` (the summary of ``wormesh follow --json``)."""


def _out(out: Optional[PathLike]) -> Optional[str]:
    return None if out is None else os.fspath(out)


def simulate(
    gait: Union[Gait, str] = "table3",
    formation: Union[None, Formation, str] = None,
    terrain: Union[None, Terrain, str] = None,
    engine: str = "shape",
    cycles: float = 5.0,
    skip_cycles: Optional[int] = None,
    dt: Optional[float] = None,
    substep: Optional[float] = None,
    iterations: Optional[int] = None,
    out: Optional[PathLike] = None,
    force: bool = False,
) -> SimulationResult:
    """``wormesh simulate``: the contact simulation of a gait.

    ``engine``: ``shape`` (quasi-static, the default), ``shape-inertial``, ``rapier``,
    ``rapier-firmware``; ``substep`` (s) and ``iterations`` set the rapier solver.
    ``cycles`` wave cycles, the first ``skip_cycles`` (default 1 when 2 or more) left out of
    the averages; ``dt`` the time step, s (default: the engine's).
    """
    g, f, t = _gait(gait), _formation(formation), _terrain(terrain)
    command = _command("simulate", gait=g, formation=f, terrain=t, engine=engine, cycles=cycles,
                       skip_cycles=skip_cycles, dt=dt, substep=substep, iterations=iterations)
    summary, raw = _core.simulate(
        g._src, list(g._sets), _src(f), _src(t), engine, float(cycles), skip_cycles, dt,
        substep, iterations, _out(out), force, list(command),
    )
    return SimulationResult(summary, raw)


def predict(
    gait: Union[Gait, str] = "table3",
    formation: Union[None, Formation, str] = None,
    cycles: float = 10.0,
    samples_per_cycle: int = 20,
    model: Optional[PathLike] = None,
    strict: bool = False,
    out: Optional[PathLike] = None,
    force: bool = False,
) -> PredictionResult:
    """``wormesh predict``: the kinematic model (Eqs. 2-9); ``model`` a calibrated
    side-velocity model (JSON of ``wormesh calibrate model``), ``strict`` refusing a gait
    outside its fitted domain."""
    g, f = _gait(gait), _formation(formation)
    command = _command("predict", gait=g, formation=f, cycles=cycles,
                       samples_per_cycle=samples_per_cycle, model=model)
    summary, raw = _core.predict(
        g._src, list(g._sets), _src(f), float(cycles), int(samples_per_cycle),
        None if model is None else os.fspath(model), strict, _out(out), force, list(command),
    )
    return PredictionResult(summary, raw)


def shape(
    gait: Union[Gait, str] = "table3",
    formation: Union[None, Formation, str] = None,
    samples: int = 32,
    out: Optional[PathLike] = None,
    force: bool = False,
) -> ShapeResult:
    """``wormesh shape``: the closed mesh shape of a gait at ``samples`` instants of a cycle."""
    g, f = _gait(gait), _formation(formation)
    command = _command("shape", gait=g, formation=f, samples=samples)
    summary, raw = _core.shape(
        g._src, list(g._sets), _src(f), int(samples), _out(out), force, list(command)
    )
    return ShapeResult(summary, raw)


def _steer(
    name: str,
    target: Tuple[str, Sequence[float]],
    heading: Optional[str],
    formation: Union[None, Formation, str],
    terrain: Union[None, Terrain, str],
    engine: str,
    substep: Optional[float],
    iterations: Optional[int],
    controller: str,
    mocap: Tuple[float, float, float, float, int, Optional[float]],
    pose_timeout: float,
    max_cycles: int,
    blend: float,
    out: Optional[PathLike],
    force: bool,
    command: Sequence[str],
) -> FollowResult:
    f, t = _formation(formation), _terrain(terrain)
    args = (name, (target[0], [float(x) for x in target[1]]), heading, _src(f), _src(t), engine,
            substep, iterations, controller, mocap, float(pose_timeout), int(max_cycles),
            float(blend))
    if out is not None:
        summary, raw = _core.steer(*args, os.fspath(out), force, list(command))
        return FollowResult(summary, raw)
    # The closed loop streams its files as it runs: into a folder removed afterwards.
    with tempfile.TemporaryDirectory(prefix="wormesh-") as tmp:
        summary, raw = _core.steer(*args, os.path.join(tmp, "run"), False, list(command))
    result = FollowResult(summary, raw)
    for key in ("trajectory_csv", "cycles_csv"):
        result._summary[key] = None
    return result


def follow(
    path: str,
    heading: Optional[str] = None,
    formation: Union[None, Formation, str] = None,
    terrain: Union[None, Terrain, str] = None,
    engine: str = "shape",
    substep: Optional[float] = None,
    iterations: Optional[int] = None,
    controller: str = "builtin",
    mocap_rate: float = 10.0,
    mocap_latency: float = 0.05,
    mocap_noise_mm: float = 1.0,
    mocap_noise_deg: float = 0.5,
    seed: int = 1,
    mocap_dropout: Optional[float] = None,
    pose_timeout: float = 1.0,
    max_cycles: int = 400,
    blend: float = 0.1,
    out: Optional[PathLike] = None,
    force: bool = False,
) -> FollowResult:
    """``wormesh follow``: the closed loop along ``path`` (``square``, ``circle``,
    ``figure8``, ``slalom`` or a waypoint TOML file); ``heading`` one of ``hold``,
    ``tangent``, ``waypoints``, ``free``. The options are the CLI's (docs/control.md)."""
    command = _command("follow", path=path, heading=heading, engine=engine, controller=controller,
                       seed=seed, max_cycles=max_cycles)
    mocap = (float(mocap_rate), float(mocap_latency), float(mocap_noise_mm),
             float(mocap_noise_deg), int(seed), mocap_dropout)
    return _steer("follow", (path, []), heading, formation, terrain, engine, substep, iterations,
                  controller, mocap, pose_timeout, max_cycles, blend, out, force, command)


def goto(
    x_mm: float,
    y_mm: float,
    heading: Optional[float] = None,
    formation: Union[None, Formation, str] = None,
    terrain: Union[None, Terrain, str] = None,
    engine: str = "shape",
    substep: Optional[float] = None,
    iterations: Optional[int] = None,
    controller: str = "builtin",
    mocap_rate: float = 10.0,
    mocap_latency: float = 0.05,
    mocap_noise_mm: float = 1.0,
    mocap_noise_deg: float = 0.5,
    seed: int = 1,
    mocap_dropout: Optional[float] = None,
    pose_timeout: float = 1.0,
    max_cycles: int = 400,
    blend: float = 0.1,
    out: Optional[PathLike] = None,
    force: bool = False,
) -> FollowResult:
    """``wormesh goto``: the closed loop to the goal (``x_mm``, ``y_mm``; ground frame at the
    start), with the heading at the goal (deg) when given."""
    command = _command("goto", x_mm=x_mm, y_mm=y_mm, heading=heading, engine=engine,
                       controller=controller, seed=seed, max_cycles=max_cycles)
    goal = [x_mm, y_mm] + ([heading] if heading is not None else [])
    mocap = (float(mocap_rate), float(mocap_latency), float(mocap_noise_mm),
             float(mocap_noise_deg), int(seed), mocap_dropout)
    return _steer("goto", ("goal", goal), None, formation, terrain, engine, substep, iterations,
                  controller, mocap, pose_timeout, max_cycles, blend, out, force, command)

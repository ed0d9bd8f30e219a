"""wormesh: WORMESH-II flatworm-like mesh robots from Python.

The toolkit's formations, gaits (Eq. 1, Tables 1-4), kinematic model (Eqs. 2-9), contact
engines and closed-loop controller, through the same library calls as the ``wormesh``
command, with NumPy results::

    import wormesh
    r = wormesh.simulate(wormesh.Gait.preset("table3"), cycles=5)
    r.v_x_mm_s, r.v_y_mm_s     # the summary of `wormesh simulate --json`
    r.com                      # (N, 2) COM path, m

``wormesh.gym.MeshEnv`` (``wormesh/Mesh-v0``) is a Gymnasium environment whose step is
one gait cycle (needs ``gymnasium``). Units: SI in arrays (m, rad, s); the summaries'
keys say theirs (``_mm_s``, ``_deg``) as the CLI's JSON does.
"""

from . import errors
from ._core import SOURCE_NAMES, version
from .errors import InputError, OutOfRangeError, SimulationError, WormeshError
from .runs import (
    FollowResult,
    PredictionResult,
    Result,
    ShapeResult,
    SimulationResult,
    follow,
    goto,
    predict,
    shape,
    simulate,
)
from .specs import Formation, Gait, Terrain, formation_presets, gait_presets

__version__ = version()

__all__ = [
    "Formation",
    "Gait",
    "Terrain",
    "gait_presets",
    "formation_presets",
    "simulate",
    "predict",
    "shape",
    "follow",
    "goto",
    "Result",
    "SimulationResult",
    "PredictionResult",
    "ShapeResult",
    "FollowResult",
    "errors",
    "WormeshError",
    "InputError",
    "OutOfRangeError",
    "SimulationError",
    "SOURCE_NAMES",
    "__version__",
]

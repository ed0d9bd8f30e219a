"""Arrays from the native core: little-endian float64 bytes and a shape."""

from typing import Any, Dict

import numpy as np


def arrays(raw: Dict[str, Any]) -> Dict[str, Any]:
    """The NumPy arrays (read-only views) of the core's ``(bytes, shape)`` pairs; other
    items as they are."""
    out: Dict[str, Any] = {}
    for key, value in raw.items():
        if isinstance(value, tuple) and len(value) == 2 and isinstance(value[0], bytes):
            data, shape = value
            out[key] = np.frombuffer(data, dtype="<f8").reshape(tuple(shape))
        else:
            out[key] = value
    return out

"""Formations, gaits and terrains: from presets, TOML files or keyword arguments.

Each is checked when it is made, by the same code and with the same messages as the
``wormesh`` command (``--formation``, ``--gait`` with ``--set``, ``--terrain``); a bad
value raises an :class:`wormesh.errors.InputError` naming the field.
"""

import json
import math
import os
from typing import Any, Dict, Mapping, Optional, Sequence, Tuple, Union

from . import _core

__all__ = ["Formation", "Gait", "Terrain", "gait_presets", "formation_presets"]

Source = Tuple[str, str]
Angle = Union[str, float, int]


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        if isinstance(v, float) and not math.isfinite(v):
            # TOML's own spelling, so that the core names the field and its range.
            return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf")
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"a TOML value must be a number, a string, a bool or a list, not {v!r}")


def _toml(fields: Mapping[str, Any]) -> str:
    """TOML text of flat keys, tables (dicts) and arrays of tables (lists of dicts)."""
    lines = []
    tables = []
    for key, value in fields.items():
        if isinstance(value, Mapping):
            tables.append((key, value, False))
        elif isinstance(value, (list, tuple)) and value and all(isinstance(x, Mapping) for x in value):
            tables.append((key, value, True))
        elif value is not None:
            lines.append(f"{json.dumps(key)} = {_toml_value(value)}")
    for key, value, many in tables:
        for one in value if many else [value]:
            lines.append(f"[[{json.dumps(key)}]]" if many else f"[{json.dumps(key)}]")
            for k, v in one.items():
                if v is not None:
                    lines.append(f"{json.dumps(k)} = {_toml_value(v)}")
    return "\n".join(lines) + "\n"


def _angle(name: str, value: Angle) -> str:
    """``NAME=VALUE`` of an override: text as it is (``1.5pi``, ``30deg``), numbers in rad."""
    if isinstance(value, bool) or not isinstance(value, (str, int, float)):
        raise TypeError(f"`{name}`: give an angle as text ('1.5pi', 'pi/60', '30deg') or radians, not {value!r}")
    return f"{name}={value if isinstance(value, str) else repr(float(value))}"


def gait_presets() -> Dict[str, str]:
    """The gait presets (the paper's gaits): name -> description."""
    return dict(_core.presets())


def formation_presets() -> Sequence[str]:
    """The formation presets (``imc``, ``wormesh2-prototype``)."""
    return list(_core.formation_presets())


class Formation:
    """A mesh formation: a preset (``imc``, the default 3x3 isotropic composition, or
    ``wormesh2-prototype``), a TOML file, or keyword arguments (the formation spec's
    fields, docs/specs.md: ``Formation(rows=2, columns=4)``)."""

    def __init__(self, **fields: Any) -> None:
        if fields:
            self._src: Optional[Source] = ("text", _toml(fields))
        else:
            self._src = None
        self._record = json.loads(_core.formation_record(self._src))

    @classmethod
    def _of(cls, src: Optional[Source]) -> "Formation":
        f = cls.__new__(cls)
        f._src = src
        f._record = json.loads(_core.formation_record(src))
        return f

    @classmethod
    def preset(cls, name: str = "imc") -> "Formation":
        """A formation preset by name."""
        return cls._of(("preset", name))

    @classmethod
    def from_toml(cls, path: Union[str, "os.PathLike[str]"]) -> "Formation":
        """The formation of a TOML file."""
        return cls._of(("file", os.fspath(path)))

    @classmethod
    def from_text(cls, text: str) -> "Formation":
        """The formation of TOML text."""
        return cls._of(("text", text))

    @property
    def record(self) -> Dict[str, Any]:
        """The formation as the summaries record it (``inputs.formation``)."""
        return dict(self._record)

    @property
    def name(self) -> str:
        """The formation's name."""
        return str(self._record.get("name", ""))

    def __repr__(self) -> str:
        return f"Formation({self.name!r})"


class Gait:
    """A gait: a preset (``Gait.preset("table3")``), a TOML file, or keyword arguments,
    with overrides as the CLI's ``--set`` takes them::

        Gait.preset("table3").with_(sigma="1.5pi", A_h="pi/60")
        Gait.preset("fig9a").with_({"Mjy3.A_h": 0.05})        # radians
        Gait(preset="table4", beta="pi")
        Gait(w="0.5pi", beta="1.5pi", A_v="pi/40", A_h="pi/60")

    Angles are text (``1.5pi``, ``pi/60``, ``30deg``) or radians. The spec is checked at
    once; its resolution against a formation (joint limits, JM names) when it is run or
    by :meth:`resolve`.
    """

    def __init__(self, preset: Optional[str] = None, **params: Angle) -> None:
        if preset is not None:
            src: Source = ("preset", preset)
            sets = tuple(_angle(k, v) for k, v in params.items())
        else:
            src = ("text", _toml(params))
            sets = ()
        self._init(src, sets)

    def _init(self, src: Source, sets: Tuple[str, ...]) -> None:
        self._src = src
        self._sets = sets
        self._spec = _core.gait_spec(src, list(sets))

    @classmethod
    def _of(cls, src: Source, sets: Tuple[str, ...] = ()) -> "Gait":
        g = cls.__new__(cls)
        g._init(src, sets)
        return g

    @classmethod
    def preset(cls, name: str) -> "Gait":
        """A gait preset by name (:func:`gait_presets` lists them)."""
        return cls._of(("preset", name))

    @classmethod
    def from_toml(cls, path: Union[str, "os.PathLike[str]"]) -> "Gait":
        """The gait of a TOML file (``preset = "table3"`` then any override)."""
        return cls._of(("file", os.fspath(path)))

    @classmethod
    def from_text(cls, text: str) -> "Gait":
        """The gait of TOML text."""
        return cls._of(("text", text))

    def with_(self, overrides: Optional[Mapping[str, Angle]] = None, **params: Angle) -> "Gait":
        """This gait with overrides (``--set NAME=VALUE``): ``w``, ``beta``, ``sigma``,
        ``A_v``, ``A_h``, ``Delta``, per position (``A_h1``) or JM (``{"Mjy3.A_h": ...}``),
        ``basis``, ``active``, ``mechanism``, ``name``."""
        sets = list(self._sets)
        for k, v in list((overrides or {}).items()) + list(params.items()):
            if k in ("basis", "active", "mechanism", "name"):
                sets.append(f"{k}={v}")
            else:
                sets.append(_angle(k, v))
        return Gait._of(self._src, tuple(sets))

    def set(self, *assignments: str) -> "Gait":
        """This gait with ``NAME=VALUE`` overrides, exactly as ``--set`` takes them."""
        return Gait._of(self._src, self._sets + tuple(assignments))

    @property
    def spec(self) -> str:
        """The gait spec as TOML (overrides applied, ``preset`` inherited)."""
        return str(self._spec)

    @property
    def overrides(self) -> Tuple[str, ...]:
        """The ``NAME=VALUE`` overrides, in order."""
        return self._sets

    def resolve(self, formation: Optional[Formation] = None) -> Dict[str, Any]:
        """The gait resolved on ``formation`` (default ``imc``): every value, SI, as the
        summaries record it (``inputs.gait``)."""
        return json.loads(_core.gait_record(self._src, list(self._sets), _src(formation)))

    @property
    def name(self) -> str:
        """The gait's name (a changed preset is named after its overrides)."""
        return str(self.resolve().get("name", ""))

    def __repr__(self) -> str:
        extra = "".join(f".set({s!r})" for s in self._sets)
        kind, value = self._src
        base = f"Gait.preset({value!r})" if kind == "preset" else f"Gait.from_{kind}(...)"
        return base + extra


class Terrain:
    """A ground: flat with the defaults (``Terrain()``), keyword arguments (the terrain
    spec's fields, docs/specs.md: ``Terrain(friction=0.3)``, ``Terrain(kind="slope",
    angle_deg=5, uphill_deg=90)``) or a TOML file (``Terrain.from_toml(path)``; a height
    field's file is found beside it)."""

    def __init__(self, **fields: Any) -> None:
        self._src: Optional[Source] = ("text", _toml(fields)) if fields else None
        self._record = json.loads(_core.terrain_record(self._src))

    @classmethod
    def _of(cls, src: Optional[Source]) -> "Terrain":
        t = cls.__new__(cls)
        t._src = src
        t._record = json.loads(_core.terrain_record(src))
        return t

    @classmethod
    def flat(cls) -> "Terrain":
        """Flat ground with the defaults (mu = 0.5)."""
        return cls._of(None)

    @classmethod
    def from_toml(cls, path: Union[str, "os.PathLike[str]"]) -> "Terrain":
        """The terrain of a TOML file."""
        return cls._of(("file", os.fspath(path)))

    @classmethod
    def from_text(cls, text: str) -> "Terrain":
        """The terrain of TOML text (a height field's file is not found from text: use
        :meth:`from_toml`)."""
        return cls._of(("text", text))

    @property
    def record(self) -> Dict[str, Any]:
        """The terrain as the summaries record it (``inputs.terrain``)."""
        return dict(self._record)

    def __repr__(self) -> str:
        return f"Terrain({self._record.get('name', '')!r})"


def _src(x: Union[None, Formation, Terrain]) -> Optional[Source]:
    return None if x is None else x._src


def _gait(g: Union[Gait, str]) -> Gait:
    if isinstance(g, Gait):
        return g
    if isinstance(g, str):
        return Gait._of(("preset", g))
    raise TypeError(f"`gait`: give a Gait or a preset name or gait file, not {g!r}")


def _formation(f: Union[None, Formation, str]) -> Optional[Formation]:
    if f is None or isinstance(f, Formation):
        return f
    if isinstance(f, str):
        return Formation._of(("preset", f))
    raise TypeError(f"`formation`: give a Formation or a preset name or file, not {f!r}")


def _terrain(t: Union[None, Terrain, str]) -> Optional[Terrain]:
    if t is None or isinstance(t, Terrain):
        return t
    if isinstance(t, str):
        return Terrain.from_toml(t)
    raise TypeError(f"`terrain`: give a Terrain or a terrain file, not {t!r}")

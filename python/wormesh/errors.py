"""The exceptions of wormesh: the CLI's messages, raised as Python exceptions.

Bad input (a spec, an override, a setting out of range, a file that cannot be read)
raises an :class:`InputError`, a ``ValueError``, whose message is the one the ``wormesh``
command prints and whose ``field`` names the field (``--set sigma``, ``--cycles``,
``w``, a spec file). A run that cannot go on raises :class:`SimulationError`. Ctrl-C
raises ``KeyboardInterrupt`` once the run has stopped.
"""

from typing import Optional

__all__ = [
    "WormeshError",
    "InputError",
    "OutOfRangeError",
    "UnknownNameError",
    "SpecFileError",
    "InputFileError",
    "SimulationError",
    "OutputError",
]


class WormeshError(Exception):
    """Any wormesh error: ``str(e)`` is the CLI's message.

    Attributes: ``field`` (the field or setting, as the CLI names it, when known),
    ``value`` (the value given), ``allowed`` (what is allowed, or the names expected).
    """

    def __init__(
        self,
        message: str,
        field: Optional[str] = None,
        value: Optional[str] = None,
        allowed: Optional[str] = None,
    ) -> None:
        super().__init__(message)
        self.field = field
        self.value = value
        self.allowed = allowed


class InputError(WormeshError, ValueError):
    """Bad input: a spec, an override, an option or a file that cannot be used."""


class OutOfRangeError(InputError):
    """A value outside its allowed range (``allowed`` says which)."""


class UnknownNameError(InputError):
    """A name that is not one of the names expected (``allowed`` lists them)."""


class SpecFileError(InputError):
    """A malformed spec (TOML syntax, an unknown key, a wrong type), with its line."""


class InputFileError(InputError):
    """A file that could not be read (``field`` is its path)."""


class SimulationError(WormeshError, RuntimeError):
    """A run that could not go on (the simulation became unstable)."""


class OutputError(WormeshError):
    """An output that could not be written."""

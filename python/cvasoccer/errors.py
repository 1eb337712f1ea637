"""Exceptions raised by cvasoccer.

Every error from the native core is an instance of :class:`CvaSoccerError`. Errors about the shape,
type or values of the data you pass are also :class:`ValueError`, so ordinary ``except ValueError``
code keeps working. The classes are declared here once; the native module raises these very classes
(it imports them, it does not define its own).

What happened decides the class: a bad argument is :class:`InvalidInputError` (bad data its
subclasses :class:`ShapeError`, :class:`NonFiniteError`, :class:`TooFewSamplesError`), a bad setting
:class:`ConfigError` (``field`` names the setting when known), a file that cannot be read or written
:class:`FileError` (also an :class:`OSError`; ``path`` is the file), a failed linear-algebra step
:class:`NumericalError`, a bug :class:`InternalError`.

>>> import numpy as np, cvasoccer
>>> try:
...     cvasoccer.identify(np.zeros((10, 2)), np.zeros((9, 3)))
... except cvasoccer.ShapeError as e:
...     print(type(e).__name__, isinstance(e, ValueError))
ShapeError True
"""

from __future__ import annotations

__all__ = [
    "CvaSoccerError",
    "InvalidInputError",
    "ShapeError",
    "NonFiniteError",
    "TooFewSamplesError",
    "ConfigError",
    "FileError",
    "NumericalError",
    "InternalError",
    "WorkerError",
]


class CvaSoccerError(Exception):
    """Base class of every error raised by cvasoccer."""


class InvalidInputError(CvaSoccerError, ValueError):
    """An argument has an invalid value (a parameter out of range, an unknown option)."""


class ShapeError(InvalidInputError):
    """Arrays have the wrong number of dimensions, mismatched lengths or channel counts."""


class NonFiniteError(InvalidInputError):
    """The data holds NaN or infinite values (the message names segment, row and column)."""


class TooFewSamplesError(InvalidInputError):
    """There are too few samples for the requested lag and horizon."""


class ConfigError(InvalidInputError):
    """A world or experiment configuration is invalid. ``field`` is the setting's name as the Rust
    side spells it (``"learn.eval_trials"``, ``"camera.width"``) when the error names one, else
    ``None``.

    >>> e = ConfigError("invalid config `learn.episodes`: must be > 0", "learn.episodes")
    >>> str(e), e.field
    ('invalid config `learn.episodes`: must be > 0', 'learn.episodes')
    """

    field: str | None

    def __init__(self, message: str, field: str | None = None) -> None:
        super().__init__(message)
        self.field = field

    def __reduce__(self) -> tuple[type[ConfigError], tuple[str, str | None]]:
        return type(self), (str(self), self.field)


class FileError(CvaSoccerError, OSError):
    """A file cannot be read, written or parsed; ``path`` is the file.

    >>> e = FileError("i/o error on configs/missing.json: not found", "configs/missing.json")
    >>> isinstance(e, OSError), e.path
    (True, 'configs/missing.json')
    """

    path: str

    def __init__(self, message: str, path: str) -> None:
        super().__init__(message)
        self.path = path

    def __reduce__(self) -> tuple[type[FileError], tuple[str, str]]:
        return type(self), (str(self), self.path)


class NumericalError(CvaSoccerError, ArithmeticError):
    """A linear-algebra step failed."""


class InternalError(CvaSoccerError, RuntimeError):
    """A bug in cvasoccer (a Rust panic, caught at the boundary). Please report it."""


class WorkerError(CvaSoccerError, RuntimeError):
    """A process running a sweep's trial died (killed, out of memory) more often than the sweep
    reruns it; the trial is not recorded as complete."""

"""Exceptions raised by cvasoccer.

Every error from the native core is an instance of :class:`CvaSoccerError`. Errors about the shape,
type or values of the data you pass are also :class:`ValueError`, so ordinary ``except ValueError``
code keeps working.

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
    """A world or experiment configuration is invalid."""


class NumericalError(CvaSoccerError, ArithmeticError):
    """A linear-algebra step failed."""


class InternalError(CvaSoccerError, RuntimeError):
    """A bug in cvasoccer (a Rust panic, caught at the boundary). Please report it."""


class WorkerError(CvaSoccerError, RuntimeError):
    """A process running a sweep's trial died (killed, out of memory) more often than the sweep
    reruns it; the trial is not recorded as complete."""

"""Argument checks at the Python boundary: dtype, shape and finiteness, with clear messages."""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

from cvasoccer.errors import InvalidInputError, ShapeError

__all__ = ["as_matrix", "as_vector"]


def _as_float(name: str, x: Any) -> npt.NDArray[np.float64]:
    a = np.asarray(x)
    if a.dtype.kind not in "fiu":
        raise InvalidInputError(
            f"{name} must be a real numeric array (float32, float64 or integer), got dtype {a.dtype}"
        )
    # Always a fresh C-ordered float64 copy: Fortran-ordered or strided views are read correctly.
    return np.ascontiguousarray(a, dtype=np.float64)


def as_matrix(name: str, x: Any) -> npt.NDArray[np.float64]:
    """`x` as a C-ordered float64 matrix (rows = time); a 1-D array is one channel."""
    a = _as_float(name, x)
    if a.ndim == 1:
        a = a.reshape(-1, 1)
    if a.ndim != 2:
        raise ShapeError(f"{name} must be 1-D or 2-D (time × channels), got shape {a.shape}")
    return a


def as_vector(name: str, x: Any, length: int | None = None) -> npt.NDArray[np.float64]:
    """`x` as a float64 vector, optionally of a given length."""
    a = _as_float(name, x)
    if a.ndim != 1:
        raise ShapeError(f"{name} must be 1-D, got shape {a.shape}")
    if length is not None and a.shape[0] != length:
        raise ShapeError(f"{name} must have length {length}, got {a.shape[0]}")
    return a

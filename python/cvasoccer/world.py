"""The soccer world: physics, both robots' cameras and their image features.

Configurations are plain dicts with the Rust defaults (:func:`default_config`); give only the
fields you change, nested as in the default.

>>> import cvasoccer
>>> world = cvasoccer.Soccer(seed=0)
>>> world.frame(0).shape, world.frame(0).dtype.name
((120, 160, 3), 'uint8')
>>> events = world.step(2, 0)          # shooter forward, passer stops
>>> world.features(0).shape
(23,)
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

from cvasoccer import _cvasoccer
from cvasoccer.errors import InvalidInputError, ShapeError

__all__ = [
    "ACTIONS",
    "FEATURE_NAMES",
    "Soccer",
    "SoccerBatch",
    "Snapshot",
    "default_config",
    "default_task_config",
]

#: Constants shared with the native side, read from their Rust definitions.
_CONSTANTS: dict[str, Any] = _cvasoccer.constants()

#: The 7 actions as (v, φ): index i is ``ACTIONS[i]``.
ACTIONS: tuple[tuple[int, int], ...] = tuple(
    (int(v), int(phi)) for v, phi in _CONSTANTS["actions"]
)

#: Names of the 23 feature values returned by ``features()``.
FEATURE_NAMES: tuple[str, ...] = tuple(_CONSTANTS["feature_names"])

Snapshot = _cvasoccer.Snapshot


def default_config() -> dict[str, Any]:
    """The default world, camera and vision configuration as a nested dict."""
    cfg: dict[str, Any] = json.loads(_cvasoccer.default_world_config())
    return cfg


#: The two tasks.
from cvasoccer._names import Task as Task


def default_task_config(kind: Task = "shoot") -> dict[str, Any]:
    """The default settings of task ``kind`` (``"shoot"`` or ``"pass"``)."""
    cfg: dict[str, Any] = json.loads(_cvasoccer.default_task_config(kind))
    return cfg


def merge_config(base: Mapping[str, Any], over: Mapping[str, Any]) -> dict[str, Any]:
    """``over`` merged into ``base`` key by key by the native merge, the one every config of the
    package goes through: a nested setting left out keeps its value in ``base``, an enum setting
    of another variant (``{"k_means": {...}}`` for ``{"Bins": {...}}``) replaces it whole, a
    variant may be spelt in snake_case; a key ``base`` lacks is a :class:`ConfigError` naming
    its path (``field``)."""
    merged: dict[str, Any] = json.loads(_cvasoccer.merge_config(json.dumps(base), json.dumps(over)))
    return merged


def config_json(config: Mapping[str, Any] | None) -> str | None:
    """``config`` as JSON for the native side, which merges it into its defaults and checks it."""
    if config is None:
        return None
    if not isinstance(config, Mapping):
        raise InvalidInputError(f"config must be a dict, got {type(config).__name__}")
    return json.dumps(dict(config))


def _action(name: str, a: Any) -> int:
    i = int(a)
    if i != a or not 0 <= i < 7:
        raise InvalidInputError(f"{name} must be an action index in 0..7, got {a!r}")
    return i


class Soccer:
    """The soccer world with both robots' cameras (robot 0: shooter, robot 1: passer): the Rust
    ``cvasoccer_sim::perception::Soccer``, physics and both eyes.

    ``step`` releases the GIL, so worlds in different threads step in parallel. One world is
    not shared: a call made from another thread while a step runs raises ``RuntimeError``
    ("Already borrowed"); give each thread its own world.
    """

    def __init__(self, config: dict[str, Any] | None = None, seed: int = 0) -> None:
        self._native = _cvasoccer.Soccer(config_json(config), seed)

    def reset(self, seed: int = 0) -> None:
        """Back to the start state; ``seed`` drives the start jitter and the camera noise."""
        self._native.reset(seed)

    def step(self, shooter: int, passer: int) -> dict[str, Any]:
        """One 1/30 s step with both robots' action indices; returns the physics events."""
        return self._native.step(_action("shooter", shooter), _action("passer", passer))

    def frame(self, robot: int) -> npt.NDArray[np.uint8]:
        """Robot ``robot``'s camera frame, H × W × 3 ``uint8``."""
        return self._native.frame(robot)

    def features(self, robot: int) -> npt.NDArray[np.float32]:
        """Robot ``robot``'s image features (see :data:`FEATURE_NAMES`); out of view: zeros."""
        return self._native.features(robot)

    @property
    def poses(self) -> npt.NDArray[np.float64]:
        """True (x, y, heading) of both robots, 2 × 3 (m, rad)."""
        return self._native.poses

    @property
    def ball(self) -> npt.NDArray[np.float64]:
        """True ball (x, y, vx, vy) (m, m/s)."""
        return self._native.ball

    @property
    def steps(self) -> int:
        """Steps since the last reset."""
        return self._native.steps

    @property
    def time(self) -> float:
        """Simulated seconds since the last reset."""
        return self._native.time

    @property
    def config(self) -> dict[str, Any]:
        """The full configuration in use."""
        cfg: dict[str, Any] = json.loads(self._native.config_json())
        return cfg

    def place_ball(self, x: float, y: float, vx: float = 0.0, vy: float = 0.0) -> None:
        """Puts the ball at (x, y) with velocity (vx, vy); errors if it would leave the field."""
        self._native.place_ball(x, y, vx, vy)

    def place_robot(self, robot: int, x: float, y: float, heading: float) -> None:
        """Puts robot ``robot`` at (x, y) facing ``heading``, at rest."""
        self._native.place_robot(robot, x, y, heading)

    def snapshot(self) -> _cvasoccer.Snapshot:
        """The complete state (picklable); :meth:`restore` continues bit for bit."""
        return self._native.snapshot()

    def restore(self, snapshot: _cvasoccer.Snapshot) -> None:
        """Restores a state from :meth:`snapshot`."""
        self._native.restore(snapshot)


class SoccerBatch:
    """``n`` worlds stepped in one call, without Python work per world.

    Like :class:`Soccer`, a batch belongs to one thread at a time: a call from another thread
    while one runs raises ``RuntimeError`` ("Already borrowed"). A batch whose estimated
    memory (about 16 bytes per camera pixel and 100 kB per world) exceeds 8 GiB is refused
    with :class:`ConfigError` before anything is allocated.

    >>> import numpy as np, cvasoccer
    >>> batch = cvasoccer.SoccerBatch(4, seed=0)
    >>> batch.step(np.full((4, 2), 2)).shape
    (4, 2, 23)
    """

    def __init__(self, n: int, config: dict[str, Any] | None = None, seed: int = 0) -> None:
        if n < 1:
            raise InvalidInputError(f"n must be >= 1, got {n}")
        self._native = _cvasoccer.SoccerBatch(n, config_json(config), seed)
        self.n = n

    def __len__(self) -> int:
        return self.n

    def reset(self, seed: int = 0) -> None:
        """Resets world i with seed ``seed + i``."""
        self._native.reset(seed)

    def step(self, actions: Any) -> npt.NDArray[np.float32]:
        """Steps every world with ``actions`` (n × 2 indices); returns features, n × 2 × 23."""
        a = np.asarray(actions)
        if a.dtype.kind not in "iu":
            raise InvalidInputError(f"actions must be integers, got dtype {a.dtype}")
        if a.shape != (self.n, 2):
            raise ShapeError(f"actions must have shape ({self.n}, 2), got {a.shape}")
        return self._native.step(np.ascontiguousarray(a, dtype=np.int64).reshape(-1))


#: The former names of :class:`Soccer` and :class:`SoccerBatch`, kept for existing code.
World = Soccer
WorldBatch = SoccerBatch

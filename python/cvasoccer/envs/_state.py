"""Exploration, per-object identification and the online CVA state of the learner.

The pipeline of the paper, on the Python side: the learner of a task takes random actions, each
held for a few steps, and logs its input and what its camera sees (:func:`explore`); one local
predictive model is identified per observed object from the in-view segments of the log
(:func:`identify_objects`); online, a :class:`StateTracker` pushes every observation through the
objects' estimators and returns the concatenated state estimates with one visibility flag each
(it runs the native state builder of the Rust experiments, so both build the same vectors).

Input convention: the input logged with observation y(t) is the command executed during the step
that produced it, u(t) = a(t−1) as (v, φ); (0, 0) at the start of an episode.

Out of view: an object that is not visible coasts for up to ``coast_steps`` steps (its estimator
runs on the model's own predictions, :meth:`cvasoccer.Estimator.coast`, and the flag is 0.5); after
that, or with ``coast_steps=0`` (the paper's reading), it contributes zeros and its flag 0, and its
estimator restarts (the missing past is the mean) when it comes back. Identification never uses a
window that straddles a gap.

>>> import cvasoccer.envs as E
>>> log = E.explore("shoot", episodes=2, seed=0)
>>> len(log.u), log.u[0].shape[1], log.features[0].shape[1]
(2, 2, 23)
"""

from __future__ import annotations

import functools
import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal, cast

import numpy as np
import numpy.typing as npt

from cvasoccer import _cvasoccer
from cvasoccer.errors import InvalidInputError, ShapeError
from cvasoccer.identification import Model, identify
from cvasoccer.world import ACTIONS, Task, config_json, default_config, default_task_config

__all__ = [
    "TASKS",
    "OBJECTS",
    "OBJECT_SLICES",
    "OBJECT_FLAGS",
    "MIN_SEGMENT",
    "ExplorationLog",
    "FLAG_LOST",
    "FLAG_PREDICTED",
    "FLAG_SEEN",
    "StateTracker",
    "default_coast_steps",
    "explore",
    "identify_objects",
    "native_batch",
    "native_task",
    "state_models",
]

TaskName = Literal["shoot", "pass"]

#: The two tasks.
TASKS: tuple[str, ...] = ("shoot", "pass")

_CONSTANTS: dict[str, Any] = _cvasoccer.constants()

#: The objects the learner of each task observes (shooter: ball and goal; passer: ball and robot).
OBJECTS: dict[str, tuple[str, ...]] = {k: tuple(v) for k, v in _CONSTANTS["objects"].items()}

#: Where each object's features sit in the 23-value feature vector.
OBJECT_SLICES: dict[str, slice] = {k: slice(a, b) for k, (a, b) in _CONSTANTS["object_slices"].items()}

#: Index of each object's visibility flag in the feature vector.
OBJECT_FLAGS: dict[str, int] = dict(_CONSTANTS["object_flags"])

#: Shortest in-view segment used for identification (the Rust pipeline's).
MIN_SEGMENT: int = _CONSTANTS["min_segment"]

#: The input (v, φ) of every action index, as a float64 table.
ACTION_INPUTS: npt.NDArray[np.float64] = np.asarray(ACTIONS, dtype=np.float64)


def check_task(task: str) -> Task:
    """Returns ``task`` if it names a task, else raises :class:`InvalidInputError`."""
    if task not in TASKS:
        raise InvalidInputError(f"task must be 'shoot' or 'pass', got {task!r}")
    return cast(Task, task)


def native_task(
    task: str,
    world_config: dict[str, Any] | None = None,
    task_config: dict[str, Any] | None = None,
    seed: int = 0,
) -> _cvasoccer.TaskEnv:
    """The native task environment, with configs validated against the Rust defaults."""
    kind = check_task(task)
    return _cvasoccer.TaskEnv(
        kind,
        config_json(world_config, default_config()),
        config_json(task_config, default_task_config(kind)),
        seed,
    )


def native_batch(
    n: int,
    task: str,
    world_config: dict[str, Any] | None = None,
    task_config: dict[str, Any] | None = None,
    *,
    autoreset: str = "next_step",
    frames: bool = False,
) -> _cvasoccer.TaskBatch:
    """``n`` native tasks stepped as one batch (see :class:`cvasoccer._cvasoccer.TaskBatch`),
    with configs validated against the Rust defaults."""
    kind = check_task(task)
    return _cvasoccer.TaskBatch(
        n,
        kind,
        config_json(world_config, default_config()),
        config_json(task_config, default_task_config(kind)),
        0,
        # The native side checks the spelling.
        cast(Literal["next_step", "same_step", "disabled"], autoreset),
        frames,
    )


def _object_names(objects: Sequence[str]) -> list[Literal["ball", "goal", "robot"]]:
    """``objects`` for the native state builder, which checks the names."""
    return cast(list[Literal["ball", "goal", "robot"]], list(objects))


def object_dim(obj: str) -> int:
    """Number of image features of object ``obj``."""
    s = OBJECT_SLICES[obj]
    return int(s.stop - s.start)


@dataclass(frozen=True)
class ExplorationLog:
    """What the learner logged while exploring: per episode, u (T × 2) and features (T × 23)."""

    task: str
    u: list[npt.NDArray[np.float64]]
    features: list[npt.NDArray[np.float32]]

    @property
    def n_steps(self) -> int:
        """Total number of logged steps."""
        return sum(len(x) for x in self.u)

    def segments(
        self, obj: str, min_len: int = MIN_SEGMENT
    ) -> list[tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]]:
        """The in-view runs of object ``obj`` as (u, y) segments of at least ``min_len`` steps."""
        if obj not in OBJECT_SLICES:
            raise InvalidInputError(f"object must be 'ball', 'goal' or 'robot', got {obj!r}")
        sl, flag = OBJECT_SLICES[obj], OBJECT_FLAGS[obj]
        out: list[tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]] = []
        for u, f in zip(self.u, self.features, strict=True):
            visible = f[:, flag] > 0.5
            # Runs of consecutive visible steps: boundaries where the flag changes.
            edges = np.flatnonzero(np.diff(np.concatenate(([0], visible.astype(np.int8), [0]))))
            for start, stop in zip(edges[::2], edges[1::2], strict=True):
                if stop - start >= min_len:
                    out.append(
                        (
                            np.ascontiguousarray(u[start:stop]),
                            np.ascontiguousarray(f[start:stop, sl], dtype=np.float64),
                        )
                    )
        return out


def explore(
    task: str = "shoot",
    *,
    episodes: int = 20,
    hold: tuple[int, int] = (2, 8),
    seed: int = 0,
    world_config: dict[str, Any] | None = None,
    task_config: dict[str, Any] | None = None,
) -> ExplorationLog:
    """Runs ``episodes`` episodes of ``task`` with random actions, each held ``hold[0]..=hold[1]``
    steps; episode ``e`` starts with seed ``seed + e``, the actions follow from ``seed``.
    """
    check_task(task)
    if episodes < 1:
        raise InvalidInputError(f"episodes must be >= 1, got {episodes}")
    lo, hi = int(hold[0]), int(hold[1])
    if lo < 1 or hi < lo:
        raise InvalidInputError(f"hold must be (lo, hi) with 1 <= lo <= hi, got {hold!r}")
    env = native_task(task, world_config, task_config, seed)
    rng = np.random.default_rng(seed)
    us: list[npt.NDArray[np.float64]] = []
    fs: list[npt.NDArray[np.float32]] = []
    for e in range(episodes):
        env.reset(seed + e)
        u_rows: list[int] = []
        f_rows: list[npt.NDArray[np.float32]] = []
        prev = 0  # the stop action: u = (0, 0) at the start
        action, left = 0, 0
        while True:
            u_rows.append(prev)
            f_rows.append(env.features())
            if left == 0:
                action = int(rng.integers(0, 7))
                left = int(rng.integers(lo, hi + 1))
            left -= 1
            _, outcome = env.step(action)
            prev = action
            if outcome is not None:
                break
        us.append(ACTION_INPUTS[np.asarray(u_rows)])
        fs.append(np.stack(f_rows))
    return ExplorationLog(task, us, fs)


def identify_objects(log: ExplorationLog, *, max_lag: int = 5, **kwargs: Any) -> dict[str, Model]:
    """One model per object the learner of ``log.task`` observes, from its in-view segments.

    Extra keyword arguments go to :func:`cvasoccer.identify`; ``lag_rule`` defaults to
    ``"parsimonious"``, ``order_rule`` to ``"search"`` and ``centre`` to ``"always"``, the
    experiments' settings (the lag search's order, refitted with the VARX past for the Kalman
    gain, every channel centred).
    """
    kwargs.setdefault("lag_rule", "parsimonious")
    kwargs.setdefault("order_rule", "search")
    kwargs.setdefault("centre", "always")
    models: dict[str, Model] = {}
    for obj in OBJECTS[log.task]:
        segs = log.segments(obj)
        if not segs:
            raise InvalidInputError(
                f"the {obj} was never in view for {MIN_SEGMENT} consecutive steps during "
                f"exploration ({log.n_steps} steps); explore longer"
            )
        models[obj] = identify(segs, max_lag=max_lag, **kwargs)
    return models


def check_models(task: str, models: Mapping[str, Model]) -> dict[str, Model]:
    """Checks that ``models`` has one model of the right shape per object of ``task``."""
    want = OBJECTS[task]
    if not isinstance(models, Mapping) or set(models) != set(want):
        got = sorted(models) if isinstance(models, Mapping) else type(models).__name__
        raise InvalidInputError(f"models for task {task!r} must be a dict with keys {want}, got {got}")
    out: dict[str, Model] = {}
    for obj in want:
        m = models[obj]
        if not isinstance(m, Model):
            raise InvalidInputError(f"models[{obj!r}] must be a cvasoccer.Model, got {type(m).__name__}")
        if m.n_inputs != 2 or m.n_outputs != object_dim(obj):
            raise ShapeError(
                f"models[{obj!r}] must have 2 inputs and {object_dim(obj)} outputs, got "
                f"{m.n_inputs} and {m.n_outputs}"
            )
        out[obj] = m
    return out


def state_models(
    task: str,
    models: Mapping[str, Model] | None,
    *,
    explore_episodes: int,
    explore_hold: tuple[int, int],
    explore_seed: int,
    max_lag: int,
    world_config: dict[str, Any] | None,
    task_config: dict[str, Any] | None,
) -> dict[str, Model]:
    """The checked models of a ``"state"`` observation: ``models`` if given, or else explored and
    identified (the environments' shared set-up)."""
    if models is None:
        log = explore(
            task,
            episodes=explore_episodes,
            hold=explore_hold,
            seed=explore_seed,
            world_config=world_config,
            task_config=task_config,
        )
        models = identify_objects(log, max_lag=max_lag)
    return check_models(task, models)


#: Visibility flag of an object in view.
FLAG_SEEN: float = _CONSTANTS["flags"]["seen"]
#: Visibility flag of an object out of view whose state the model predicts.
FLAG_PREDICTED: float = _CONSTANTS["flags"]["predicted"]
#: Visibility flag of an object out of view with no state (zeros).
FLAG_LOST: float = _CONSTANTS["flags"]["lost"]


@functools.cache
def default_coast_steps() -> int:
    """The experiments' default ``learn.coast_steps``."""
    return int(json.loads(_cvasoccer.default_run_config())["learn"]["coast_steps"])


class StateTracker:
    """The learner's CVA state online: per object, the leading state estimates and a flag.

    The vector is, for each object in turn, ``min(order, max_state_dims)`` state values followed
    by the object's visibility flag: 1 in view; 0.5 out of view for at most ``coast_steps``
    consecutive steps, with the state the model predicts; 0 after that, with zeros for the state.
    ``coast_steps=None`` takes the default of the experiments (``learn.coast_steps`` of
    :func:`cvasoccer.experiments.default_run_config`), so that the state matches the one the
    paper's experiments learn on. ``hold_steps`` (default 0) is the experiments' ablation of
    memory without a model: through up to that many missing steps, once coasting has ended,
    the last state seen is held (flag 0.5).

    The vectors are built by the native state builder the experiments use, so they are the
    ones the experiments' learner sees. :meth:`StateTracker.current` gives the baseline's
    vectors (current features) the same way.
    """

    def __init__(
        self,
        objects: Sequence[str],
        models: Mapping[str, Model],
        max_state_dims: int | None = None,
        coast_steps: int | None = None,
        hold_steps: int = 0,
    ) -> None:
        if max_state_dims is not None and max_state_dims < 1:
            raise InvalidInputError(f"max_state_dims must be >= 1 or None, got {max_state_dims}")
        if coast_steps is None:
            coast_steps = default_coast_steps()
        self.coast_steps: int = _steps("coast_steps", coast_steps, none_ok=True)
        self.hold_steps: int = _steps("hold_steps", hold_steps)
        self.objects = tuple(objects)
        missing = [o for o in self.objects if o not in models]
        if missing:
            raise InvalidInputError(f"no model for {missing}; models has {sorted(models)}")
        native = [models[o]._native for o in self.objects]
        self._set_native(
            _cvasoccer.StateBuilder("cva", _object_names(self.objects), native, max_state_dims, self.coast_steps, self.hold_steps)
        )

    @classmethod
    def current(cls, objects: Sequence[str], hold_steps: int = 0) -> StateTracker:
        """The paper's baseline: per object its current features and its visibility flag (the
        ball's 4 features, the goal's centre and area, the other robot's 5 features); an
        object out of view is zeros with flag 0, or, with ``hold_steps``, its last seen features
        with flag 0.5 for up to that many steps. No models, no coasting."""
        tracker = cls.__new__(cls)
        tracker.coast_steps = 0
        tracker.hold_steps = _steps("hold_steps", hold_steps)
        tracker.objects = tuple(objects)
        tracker._set_native(_cvasoccer.StateBuilder("current", _object_names(tracker.objects), [], None, 0, tracker.hold_steps))
        return tracker

    def _set_native(self, native: _cvasoccer.StateBuilder) -> None:
        self._native = native
        self._dims = tuple(length - 1 for _, length in native.blocks)

    @property
    def dim(self) -> int:
        """Length of the state vector."""
        return int(self._native.dim)

    @property
    def dims(self) -> tuple[int, ...]:
        """State values kept per object (without the flag)."""
        return self._dims

    def reset(self) -> None:
        """Forgets the past (start of an episode)."""
        self._native.reset()

    def push(self, u: npt.NDArray[np.float64], features: npt.NDArray[np.float32]) -> npt.NDArray[np.float32]:
        """The state after observing ``features``, with ``u`` the input that led to them."""
        u64 = np.asarray(u, dtype=np.float64)
        f32 = np.asarray(features, dtype=np.float32)
        return self._native.push(u64, f32).astype(np.float32)


def _steps(name: str, value: Any, *, none_ok: bool = False) -> int:
    """``value`` as a count of steps >= 0, or :class:`InvalidInputError` naming ``name``."""
    integral = isinstance(value, (int, np.integer)) and not isinstance(value, bool)
    if not integral or value < 0:
        accepted = "an integer >= 0 or None" if none_ok else "an integer >= 0"
        raise InvalidInputError(f"{name} must be {accepted}, got {value!r}")
    return int(value)

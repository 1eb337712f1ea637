"""Exploration, per-object identification and the online CVA state of the learner.

The pipeline of the paper, on the Python side: the learner of a task takes random actions, each
held for a few steps, and logs its input and what its camera sees (:func:`explore`); one local
predictive model is identified per observed object from the in-view segments of the log
(:func:`identify_objects`); online, a :class:`StateBuilder` pushes every observation through the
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
from cvasoccer._names import Autoreset, Object
from cvasoccer.errors import InvalidInputError, ShapeError
from cvasoccer.identification import Model
from cvasoccer.world import ACTIONS, Task, config_json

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
    "StateBuilder",
    "default_coast_steps",
    "default_measure_every",
    "explore",
    "exploration_seed",
    "identify_objects",
    "native_batch",
    "native_task",
    "state_models",
]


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
        config_json(world_config),
        config_json(task_config),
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
        config_json(world_config),
        config_json(task_config),
        0,
        # The native side checks the spelling.
        cast(Autoreset, autoreset),
        frames,
    )


def _object_names(objects: Sequence[str]) -> list[Object]:
    """``objects`` for the native state builder, which checks the names."""
    return cast(list[Object], list(objects))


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
    steps; episode ``e`` starts, and draws its actions, from seed ``seed + e``.

    This is the Rust pipeline's exploration: a run of the experiments with seed ``s`` explores
    from seed ``exploration_seed(s)`` and logs the same steps (:func:`run_exploration`).
    """
    kind = check_task(task)
    if isinstance(episodes, bool) or not isinstance(episodes, (int, np.integer)) or episodes < 1:
        raise InvalidInputError(f"episodes must be an integer >= 1, got {episodes!r}")
    lo, hi = int(hold[0]), int(hold[1])
    if lo < 1 or hi < lo:
        raise InvalidInputError(f"hold must be (lo, hi) with 1 <= lo <= hi, got {hold!r}")
    episodes_log = _cvasoccer.explore_task(
        kind, int(episodes), (lo, hi), _seed(seed), config_json(world_config), config_json(task_config)
    )
    return _log(task, episodes_log)


def _seed(seed: Any) -> int:
    """``seed`` as a native seed, or :class:`InvalidInputError`."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= seed < 2**64:
        raise InvalidInputError(f"seed must be an integer in 0..2**64, got {seed!r}")
    return int(seed)


def _log(task: str, episodes: list[tuple[npt.NDArray[np.float64], npt.NDArray[np.float32]]]) -> ExplorationLog:
    """The native side's (u, features) episodes as an :class:`ExplorationLog`."""
    return ExplorationLog(task, [u for u, _ in episodes], [f for _, f in episodes])


def identify_objects(log: ExplorationLog, *, max_lag: int = 5, **search: Any) -> dict[str, Model]:
    """One model per object the learner of ``log.task`` observes, from its in-view segments of
    at least :data:`MIN_SEGMENT` steps, identified by the Rust pipeline as a run of the
    experiments identifies them.

    The search settings are the experiments' (``search`` of
    :func:`cvasoccer.experiments.default_run_config`: the parsimonious lag rule, the lag
    search's order refitted with the VARX past, every channel centred); keyword arguments
    override them by name (``order_rule="innovation"``, ``past=10``, ``max_order=4``), spelt
    as for :func:`cvasoccer.identify`; a name that is not a search setting is a
    :class:`~cvasoccer.errors.ConfigError`.
    """
    if not isinstance(log, ExplorationLog):
        raise InvalidInputError(f"log must be an ExplorationLog, got {type(log).__name__}")
    settings: dict[str, Any] = {"max_lag": max_lag, **search}
    past = settings.get("past")
    if isinstance(past, (int, np.integer)) and not isinstance(past, bool):
        settings["past"] = {"fixed": int(past)}
    episodes = [
        (np.ascontiguousarray(u, dtype=np.float64), np.ascontiguousarray(f, dtype=np.float32))
        for u, f in zip(log.u, log.features, strict=True)
    ]
    native = _cvasoccer.identify_log(check_task(log.task), episodes, json.dumps(settings))
    return {obj: Model(m) for obj, m in native}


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
def _learn_defaults() -> dict[str, Any]:
    learn: dict[str, Any] = json.loads(_cvasoccer.default_run_config())["learn"]
    return learn


def default_coast_steps() -> int:
    """The experiments' default ``learn.coast_steps``."""
    return int(_learn_defaults()["coast_steps"])


def default_measure_every() -> int:
    """One frame in how many the experiments' CVA estimators and memory measure:
    ``learn.action_repeat`` with ``learn.estimator_frames = "decisions"`` (the default: the
    frames the learner decides at), 1 with ``"every"``."""
    learn = _learn_defaults()
    return int(learn["action_repeat"]) if learn["estimator_frames"] == "decisions" else 1


def default_max_state_dims() -> int:
    """The experiments' default ``learn.max_state_dims``."""
    return int(_learn_defaults()["max_state_dims"])


class StateBuilder:
    """The learner's CVA state online: per object, the leading state estimates and a flag.

    The vector is, for each object in turn, ``min(order, max_state_dims)`` state values followed
    by the object's visibility flag: 1 in view; 0.5 out of view for at most ``coast_steps``
    consecutive steps, with the state the model predicts; 0 after that, with zeros for the state.
    ``max_state_dims=None`` and ``coast_steps=None`` take the defaults of the experiments
    (``learn.max_state_dims`` and ``learn.coast_steps`` of
    :func:`cvasoccer.experiments.default_run_config`), so that, measured as they measure (see
    ``measure_every``), the state matches the one the paper's experiments learn on; ``max_state_dims="all"`` keeps every state. ``hold_steps`` (default 0) is the experiments' ablation of
    memory without a model: through up to that many missing steps, once coasting has ended,
    the last state seen is held (flag 0.5).

    ``measure_every`` (default 1: every frame is pushed) is the rhythm of the frames the caller
    measures: :meth:`push` one frame in that many (and every frame while :attr:`starting`),
    :meth:`skip` the others; each Kalman estimator then corrects with the steady-state gain of
    that rhythm. The experiments' learner measures the frames it decides at,
    ``measure_every=default_measure_every()`` (3); with that and the same pushes and skips the
    vectors are the runs' own.

    The vectors are built by the native state builder the experiments use, so they are the
    ones the experiments' learner sees. :meth:`StateBuilder.current` gives the baseline's
    vectors (current features) the same way.
    """

    def __init__(
        self,
        objects: Sequence[str],
        models: Mapping[str, Model],
        max_state_dims: int | Literal["all"] | None = None,
        coast_steps: int | None = None,
        hold_steps: int = 0,
        measure_every: int = 1,
    ) -> None:
        dims: int | None
        if max_state_dims is None:
            dims = default_max_state_dims()
        elif max_state_dims == "all":
            dims = None
        elif isinstance(max_state_dims, (int, np.integer)) and not isinstance(max_state_dims, bool) and max_state_dims >= 1:
            dims = int(max_state_dims)
        else:
            raise InvalidInputError(f"max_state_dims must be an integer >= 1, 'all' or None, got {max_state_dims!r}")
        if coast_steps is None:
            coast_steps = default_coast_steps()
        self.coast_steps: int = _steps("coast_steps", coast_steps, none_ok=True)
        self.hold_steps: int = _steps("hold_steps", hold_steps)
        self.measure_every: int = _measure_every(measure_every)
        self.objects = tuple(objects)
        missing = [o for o in self.objects if o not in models]
        if missing:
            raise InvalidInputError(f"no model for {missing}; models has {sorted(models)}")
        native = [models[o]._native for o in self.objects]
        self._set_native(
            _cvasoccer.StateBuilder(
                "cva", _object_names(self.objects), native, dims, self.coast_steps, self.hold_steps, self.measure_every
            )
        )

    @classmethod
    def current(cls, objects: Sequence[str], hold_steps: int = 0, measure_every: int = 1) -> StateBuilder:
        """The paper's baseline: per object its current features and its visibility flag (the
        ball's 4 features, the goal's centre and area, the other robot's 5 features); an
        object out of view is zeros with flag 0, or, with ``hold_steps``, its last seen features
        with flag 0.5 for up to that many steps. No models, no coasting.

        With ``hold_steps``, ``measure_every`` is the rhythm of the measured frames as for the CVA
        states: the block held is the last one seen at a pushed frame, and each :meth:`skip`
        counts one more step out of view (the experiments' memory measures the frames the
        learner decides at). Without a hold the vector is of the frame pushed alone, and
        ``measure_every`` changes nothing."""
        tracker = cls.__new__(cls)
        tracker.coast_steps = 0
        tracker.hold_steps = _steps("hold_steps", hold_steps)
        tracker.measure_every = _measure_every(measure_every)
        tracker.objects = tuple(objects)
        tracker._set_native(
            _cvasoccer.StateBuilder(
                "current", _object_names(tracker.objects), [], None, 0, tracker.hold_steps, tracker.measure_every
            )
        )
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

    def skip(self, u: npt.NDArray[np.float64]) -> npt.NDArray[np.float32]:
        """A frame not measured, ``u`` the input that led to it: each estimator makes the time
        update alone, the flags stay and a held block's steps out of view go on (see
        ``measure_every``). Returns the state after it."""
        return self._native.skip(np.asarray(u, dtype=np.float64)).astype(np.float32)

    @property
    def starting(self) -> bool:
        """Whether the next frame is to be measured although it is not one of the rhythm's (an
        estimator is starting); always false with ``measure_every`` 1."""
        return bool(self._native.starting)


def _measure_every(value: Any) -> int:
    """``value`` as the rhythm of the measured frames (an integer >= 1), or
    :class:`InvalidInputError` naming ``measure_every``."""
    if _steps("measure_every", value) < 1:
        raise InvalidInputError(f"measure_every must be an integer >= 1, got {value!r}")
    return int(value)


def _steps(name: str, value: Any, *, none_ok: bool = False) -> int:
    """``value`` as a count of steps >= 0, or :class:`InvalidInputError` naming ``name``."""
    integral = isinstance(value, (int, np.integer)) and not isinstance(value, bool)
    if not integral or value < 0:
        accepted = "an integer >= 0 or None" if none_ok else "an integer >= 0"
        raise InvalidInputError(f"{name} must be {accepted}, got {value!r}")
    return int(value)


@dataclass(frozen=True)
class RunExploration:
    """What a learning run explores and identifies before it learns
    (:func:`run_exploration`): its log, its models and, when asked, the state vectors its
    learner builds from the log."""

    log: ExplorationLog
    models: dict[str, Model]
    states: npt.NDArray[np.float64] | None


def run_exploration(
    task: Task = "shoot",
    seed: int = 0,
    config: Mapping[str, Any] | None = None,
    state: str | None = None,
) -> RunExploration:
    """The exploration log and the models of run ``seed`` of ``task`` under the run settings
    ``config`` (:func:`cvasoccer.experiments.run`'s), computed by the Rust pipeline as that run
    computes them; with ``state`` (``"cva"``, ``"current"``, ...), also the state vectors its
    learner of that kind builds from the log, one row per logged step (``states``).

    :func:`explore`, :func:`identify_objects` and :class:`StateBuilder` give the same log,
    models and vectors from the run's settings (a test checks it).
    """
    check_task(task)
    episodes, native, states = _cvasoccer.run_exploration(task, _seed(seed), config_json(config), state)
    log = _log(task, episodes)
    return RunExploration(log, {obj: Model(m) for obj, m in native}, states)


def exploration_seed(seed: int) -> int:
    """The seed of a run's first exploration episode: run ``seed`` explores from
    ``exploration_seed(seed) + e`` (episode ``e``), a block apart from every other run's."""
    return _cvasoccer.exploration_seed(_seed(seed))


#: The former name of :class:`StateBuilder` (before the Python and Rust names were made one).
StateTracker = StateBuilder

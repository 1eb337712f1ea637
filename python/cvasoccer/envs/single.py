"""Gymnasium environments of the two tasks: shooting (learner: shooter) and passing (learner:
passer), on the native task.

Observation modes:

- ``"features"``: the learner's 23 image features (float32; see :data:`cvasoccer.FEATURE_NAMES`),
- ``"image"``: the learner's camera frame (H × W × 3 ``uint8``),
- ``"state"``: the CVA-estimated state (float32): per observed object, its leading state
  estimates followed by its visibility flag (1 seen, 0.5 predicted by the model while out of
  view for up to ``coast_steps`` steps, 0 lost; see :class:`cvasoccer.envs.StateBuilder`). The
  models come from ``models=`` or, if not given, from an exploration with random held actions
  run when the environment is built.

Reward 1 on success; ``terminated`` on success or when the ball leaves play, ``truncated`` at the
task's step limit.

>>> import gymnasium as gym, cvasoccer.envs
>>> env = gym.make("cvasoccer/Shoot-v0")
>>> obs, info = env.reset(seed=0)
>>> obs.shape, obs.dtype.name
((23,), 'float32')
>>> obs, reward, terminated, truncated, info = env.step(2)
>>> float(reward), terminated, truncated
(0.0, False, False)
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Literal, TypedDict

import gymnasium as gym
import numpy as np
import numpy.typing as npt
from gymnasium import spaces

from cvasoccer import _cvasoccer
from cvasoccer.pipeline import (
    ACTION_INPUTS,
    OBJECTS,
    StateBuilder,
    check_task,
    native_task,
    state_models,
)
from cvasoccer.errors import InvalidInputError
from cvasoccer.identification import Model
from cvasoccer.world import default_config, default_task_config

if TYPE_CHECKING:
    from typing_extensions import Unpack

__all__ = [
    "ENV_DEFAULTS",
    "EnvOptions",
    "SoccerEnv",
    "ShootEnv",
    "PassEnv",
    "feature_space",
    "image_space",
    "action_index",
]

from cvasoccer._names import ObservationMode
OBSERVATION_MODES: tuple[str, ...] = ("features", "image", "state")

_F32_MAX = float(np.finfo(np.float32).max)


def camera_size(world_config: dict[str, Any] | None) -> tuple[int, int]:
    """(width, height) of the cameras under ``world_config`` (defaults filled in)."""
    cam = dict(default_config()["camera"])
    if world_config is not None and isinstance(world_config.get("camera"), dict):
        cam.update(world_config["camera"])
    return int(cam["width"]), int(cam["height"])


def feature_space(width: int, height: int, noise: float = 0.0) -> spaces.Box:
    """The Box of the 23 features of a ``width`` × ``height`` camera.

    Without measurement noise, positions lie in the image (x in [0, W], y in [0, H]), areas in
    [0, W·H], sizes in [0, max(W, H)], flags in [0, 1]. With Gaussian measurement noise of
    standard deviation ``noise`` pixels (the task's ``feature_noise``), positions and sizes may
    move by up to 10 σ and areas by 10 σ times the largest perimeter 2·sqrt(π·W·H); sizes and
    areas stay non-negative.
    """
    w, h, s = float(width), float(height), float(max(width, height))
    m = 10.0 * max(float(noise), 0.0)
    ma = m * 2.0 * float(np.sqrt(np.pi * w * h))
    pos_lo, pos_x, pos_y = -m, w + m, h + m
    low = np.array(
        [pos_lo, pos_lo, 0.0, 0.0]  # ball: cx, cy, area, radius
        + [pos_lo, pos_lo] * 4  # goal corners
        + [pos_lo, pos_lo, 0.0]  # goal: cx, cy, area
        + [pos_lo, pos_lo, 0.0, 0.0, 0.0]  # robot: cx, cy, area, width, height
        + [0.0, 0.0, 0.0],  # flags
        dtype=np.float32,
    )
    high = np.array(
        [pos_x, pos_y, w * h + ma, s + m]
        + [pos_x, pos_y] * 4
        + [pos_x, pos_y, w * h + ma]
        + [pos_x, pos_y, w * h + ma, w + m, h + m]
        + [1.0, 1.0, 1.0],
        dtype=np.float32,
    )
    return spaces.Box(low=low, high=high, dtype=np.float32)


def feature_noise(task: str, task_config: dict[str, Any] | None) -> float:
    """The task's feature measurement noise (pixels), defaults filled in."""
    cfg = default_task_config(check_task(task))
    if task_config is not None and "feature_noise" in task_config:
        cfg["feature_noise"] = task_config["feature_noise"]
    return float(cfg.get("feature_noise", 0.0))


def image_space(width: int, height: int) -> spaces.Box:
    """The Box of a ``width`` × ``height`` RGB frame."""
    return spaces.Box(low=0, high=255, shape=(height, width, 3), dtype=np.uint8)


def action_index(action: Any) -> int:
    """``action`` as an index in 0..7, or :class:`InvalidInputError`."""
    try:
        i = int(action)
    except (TypeError, ValueError):
        raise InvalidInputError(f"action must be an integer in 0..7, got {action!r}") from None
    if i != action or not 0 <= i < 7:
        raise InvalidInputError(f"action must be an integer in 0..7, got {action!r}")
    return i


class Observer:
    """What one environment copy observes: its features, its frame, or its tracked state."""

    def __init__(self, mode: str, tracker: StateBuilder | None) -> None:
        self.mode = mode
        self.tracker = tracker

    def reset(self) -> None:
        """Forgets the tracked state (a new episode)."""
        if self.tracker is not None:
            self.tracker.reset()

    def __call__(self, native: _cvasoccer.TaskEnv, u: npt.NDArray[np.float64]) -> npt.NDArray[Any]:
        """The observation of task ``native`` after the learner's input ``u``."""
        if self.mode == "features":
            return native.features()
        if self.mode == "image":
            return native.frame()
        assert self.tracker is not None
        return self.tracker.push(u, native.features())


class EnvOptions(TypedDict, total=False):
    """The keyword settings of every soccer environment, declared once: :class:`SoccerEnv`,
    :class:`ShootEnv`, :class:`PassEnv` and :class:`~cvasoccer.envs.SoccerVectorEnv` take exactly
    these (typed, so that a checker catches a misspelt or mistyped one; at run time an unknown
    one is a ``TypeError`` naming it). :data:`ENV_DEFAULTS` holds the default of each.

    ``render_mode``: ``None`` or ``"rgb_array"``. ``world_config``, ``task_config``: partial
    configs merged into the defaults (:func:`cvasoccer.default_config`,
    :func:`cvasoccer.default_task_config`). In the ``"state"`` observation: ``models`` (a dict
    from object name — ``"ball"`` and ``"goal"`` when shooting, ``"ball"`` and ``"robot"`` when
    passing — to :class:`cvasoccer.Model`), or else the environment explores
    ``explore_episodes`` episodes (actions held ``explore_hold`` steps, seed ``explore_seed``)
    and identifies them with lags up to ``max_lag``; ``max_state_dims`` keeps at most that many
    leading states per object (``None``: the experiments' default, ``"all"``: every state);
    ``coast_steps`` is the longest run of steps out of view through which an object's state is
    predicted by its model (``None``: the experiments' default; see
    :class:`cvasoccer.pipeline.StateBuilder`).
    """

    render_mode: str | None
    world_config: dict[str, Any] | None
    task_config: dict[str, Any] | None
    models: Mapping[str, Model] | None
    max_state_dims: int | Literal["all"] | None
    coast_steps: int | None
    explore_episodes: int
    explore_hold: tuple[int, int]
    explore_seed: int
    max_lag: int


#: The default of every key of :class:`EnvOptions`.
ENV_DEFAULTS: dict[str, Any] = {
    "render_mode": None,
    "world_config": None,
    "task_config": None,
    "models": None,
    "max_state_dims": None,
    "coast_steps": None,
    "explore_episodes": 30,
    "explore_hold": (2, 8),
    "explore_seed": 0,
    "max_lag": 5,
}


def env_options(owner: str, given: Mapping[str, Any]) -> dict[str, Any]:
    """``given`` (keyword settings of environment ``owner``) with the defaults filled in; a key
    that is not an :class:`EnvOptions` setting is a ``TypeError`` naming it."""
    unknown = sorted(set(given) - set(ENV_DEFAULTS))
    if unknown:
        raise TypeError(
            f"{owner}() got an unexpected keyword argument {unknown[0]!r}; the settings are "
            f"{', '.join(ENV_DEFAULTS)}"
        )
    return {**ENV_DEFAULTS, **given}


class ObservationSetup:
    """The checked observation settings shared by the environments: the mode, the space of one
    copy's observation and, in the ``"state"`` mode, the models that every copy's
    :class:`StateBuilder` runs. ``options`` are the filled-in :class:`EnvOptions`."""

    def __init__(self, task: str, observation: str, options: Mapping[str, Any]) -> None:
        self.task = check_task(task)
        if observation not in OBSERVATION_MODES:
            raise InvalidInputError(
                f"observation must be one of {OBSERVATION_MODES}, got {observation!r}"
            )
        render_mode = options["render_mode"]
        if render_mode is not None and render_mode != "rgb_array":
            raise InvalidInputError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        world_config, task_config = options["world_config"], options["task_config"]
        self.mode = observation
        self.models: dict[str, Model] | None = None
        self._tracker_args = (options["max_state_dims"], options["coast_steps"])
        width, height = camera_size(world_config)
        if observation == "features":
            self.space = feature_space(width, height, feature_noise(task, task_config))
        elif observation == "image":
            self.space = image_space(width, height)
        else:
            self.models = state_models(
                task,
                options["models"],
                explore_episodes=options["explore_episodes"],
                explore_hold=options["explore_hold"],
                explore_seed=options["explore_seed"],
                max_lag=options["max_lag"],
                world_config=world_config,
                task_config=task_config,
            )
            dim = self._tracker().dim
            self.space = spaces.Box(low=-_F32_MAX, high=_F32_MAX, shape=(dim,), dtype=np.float32)

    def _tracker(self) -> StateBuilder:
        assert self.models is not None
        # An environment measures every frame it steps (measure_every 1, the default).
        return StateBuilder(OBJECTS[self.task], self.models, *self._tracker_args)

    def tracker(self) -> StateBuilder | None:
        """A new state tracker in the ``"state"`` mode, ``None`` in the others."""
        return None if self.models is None else self._tracker()

    def observer(self) -> Observer:
        """A new observer, with a state tracker of its own in the ``"state"`` mode."""
        return Observer(self.mode, self.tracker())


class SoccerEnv(gym.Env[npt.NDArray[Any], np.int64]):
    """One of the paper's tasks as a Gymnasium environment with ``Discrete(7)`` actions.

    ``task`` is ``"shoot"`` or ``"pass"``; ``observation`` one of ``"features"``, ``"image"``,
    ``"state"``; the keyword settings are those of :class:`EnvOptions` (world and task configs,
    and for ``"state"`` the models or how to identify them).
    """

    metadata: dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": 30}

    def __init__(
        self, task: str = "shoot", observation: str = "features", **options: Unpack[EnvOptions]
    ) -> None:
        opts = env_options(type(self).__name__, options)
        setup = ObservationSetup(task, observation, opts)
        self.task = setup.task
        self.observation_mode = observation
        self.render_mode = opts["render_mode"]
        self._native = native_task(task, opts["world_config"], opts["task_config"], 0)
        self.action_space = spaces.Discrete(7)
        self.observation_space = setup.space
        self._models = setup.models
        self._observer = setup.observer()
        self._done = False

    # Properties ----------------------------------------------------------------------------
    @property
    def models(self) -> dict[str, Model] | None:
        """The per-object models of the ``"state"`` observation (``None`` in other modes)."""
        return None if self._models is None else dict(self._models)

    @property
    def objects(self) -> tuple[str, ...]:
        """The objects the learner observes, in the order of the state vector."""
        return OBJECTS[self.task]

    @property
    def learner(self) -> int:
        """Index of the learning robot in the world (0 shooter, 1 passer)."""
        return self._native.learner

    @property
    def max_steps(self) -> int:
        """The task's episode step limit."""
        return self._native.max_steps

    @property
    def poses(self) -> npt.NDArray[np.float64]:
        """True (x, y, heading) of both robots, 2 × 3."""
        return self._native.poses

    @property
    def ball(self) -> npt.NDArray[np.float64]:
        """True ball (x, y, vx, vy)."""
        return self._native.ball

    # Gymnasium API -------------------------------------------------------------------------
    def _observe(self, u: npt.NDArray[np.float64]) -> npt.NDArray[Any]:
        return self._observer(self._native, u)

    def _info(self, outcome: str | None) -> dict[str, Any]:
        return {"outcome": outcome, "steps": self._native.steps}

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[npt.NDArray[Any], dict[str, Any]]:
        """Starts an episode; its start placement and camera noise follow from ``np_random``."""
        super().reset(seed=seed)
        self._native.reset(int(self.np_random.integers(0, 2**63 - 1)))
        self._done = False
        self._observer.reset()
        return self._observe(ACTION_INPUTS[0]), self._info(None)

    def step(
        self, action: np.int64 | int
    ) -> tuple[npt.NDArray[Any], float, bool, bool, dict[str, Any]]:
        """One 1/30 s step with the learner's action; the other robot stands still."""
        a = action_index(action)
        if self._done:
            raise InvalidInputError("the episode has ended; call reset() first")
        reward, outcome = self._native.step(a)
        self._done = outcome is not None
        obs = self._observe(ACTION_INPUTS[a])
        terminated = outcome in ("success", "out_of_play")
        truncated = outcome == "timeout"
        return obs, float(reward), terminated, truncated, self._info(outcome)

    def render(self) -> npt.NDArray[np.uint8] | None:
        """The learner's camera frame (``render_mode="rgb_array"``), else ``None``."""
        if self.render_mode == "rgb_array":
            return self._native.frame()
        return None


class ShootEnv(SoccerEnv):
    """The shooting task (``cvasoccer/Shoot-v0``): drive the rolling ball into the goal."""

    def __init__(self, observation: str = "features", **kwargs: Unpack[EnvOptions]) -> None:
        super().__init__("shoot", observation, **kwargs)


class PassEnv(SoccerEnv):
    """The passing task (``cvasoccer/Pass-v0``): push the ball to the waiting shooter."""

    def __init__(self, observation: str = "features", **kwargs: Unpack[EnvOptions]) -> None:
        super().__init__("pass", observation, **kwargs)

"""Many task environments stepped as one Gymnasium vector environment.

:class:`SoccerVectorEnv` holds ``num_envs`` native tasks and steps them with no Gymnasium wrapper
per environment. Seeding and autoreset follow :class:`gymnasium.vector.SyncVectorEnv` over
:class:`~cvasoccer.envs.SoccerEnv` (seed ``s`` gives environment ``i`` the seed ``s + i``;
autoreset on the next step), so both give the same observations for the same seeds.

>>> import numpy as np, cvasoccer.envs
>>> envs = cvasoccer.envs.SoccerVectorEnv(4, task="shoot")
>>> obs, infos = envs.reset(seed=0)
>>> obs.shape, obs.dtype.name
((4, 23), 'float32')
>>> obs, rewards, terminated, truncated, infos = envs.step(np.full(4, 2))
>>> rewards.shape, terminated.dtype.name
((4,), 'bool')
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from cvasoccer.envs._state import ACTION_INPUTS, native_task
from cvasoccer.envs.single import ObservationSetup
from cvasoccer.errors import InvalidInputError, ShapeError
from cvasoccer.identification import Model

__all__ = ["SoccerVectorEnv"]


class SoccerVectorEnv(VectorEnv[npt.NDArray[Any], npt.NDArray[np.int64], npt.NDArray[Any]]):
    """``num_envs`` copies of a task as one vector environment (actions: one index per copy).

    The arguments are those of :class:`~cvasoccer.envs.SoccerEnv`; in the ``"state"`` mode the
    models (given or identified once) are shared by every copy, each with its own estimators.
    """

    metadata: dict[str, Any] = {
        "render_modes": ["rgb_array"],
        "render_fps": 30,
        "autoreset_mode": AutoresetMode.NEXT_STEP,
    }

    def __init__(
        self,
        num_envs: int,
        task: str = "shoot",
        observation: str = "features",
        *,
        render_mode: str | None = None,
        world_config: dict[str, Any] | None = None,
        task_config: dict[str, Any] | None = None,
        models: Mapping[str, Model] | None = None,
        max_state_dims: int | None = None,
        coast_steps: int | None = None,
        explore_episodes: int = 30,
        explore_hold: tuple[int, int] = (2, 8),
        explore_seed: int = 0,
        max_lag: int = 5,
    ) -> None:
        if int(num_envs) != num_envs or num_envs < 1:
            raise InvalidInputError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        setup = ObservationSetup(
            task,
            observation,
            render_mode,
            world_config=world_config,
            task_config=task_config,
            models=models,
            max_state_dims=max_state_dims,
            coast_steps=coast_steps,
            explore_episodes=explore_episodes,
            explore_hold=explore_hold,
            explore_seed=explore_seed,
            max_lag=max_lag,
        )
        self.task = setup.task
        self.num_envs = int(num_envs)
        self.observation_mode = observation
        self.render_mode = render_mode
        self._envs = [native_task(task, world_config, task_config, 0) for _ in range(self.num_envs)]
        self._observers = [setup.observer() for _ in range(self.num_envs)]
        single = setup.space
        self.single_observation_space = single
        self.single_action_space = spaces.Discrete(7)
        self.observation_space = batch_space(single, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._rngs: list[np.random.Generator] = [
            seeding.np_random()[0] for _ in range(self.num_envs)
        ]
        self._done = np.zeros(self.num_envs, dtype=bool)
        self._started = False

    def _observe(self, i: int, action: int) -> npt.NDArray[Any]:
        return self._observers[i](self._envs[i], ACTION_INPUTS[action])

    def _reset_one(self, i: int) -> npt.NDArray[Any]:
        self._envs[i].reset(int(self._rngs[i].integers(0, 2**63 - 1)))
        self._observers[i].reset()
        self._done[i] = False
        return self._observe(i, 0)

    def reset(
        self,
        *,
        seed: int | Sequence[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[npt.NDArray[Any], dict[str, Any]]:
        """Resets every copy; ``seed`` is ``None``, an int ``s`` (copy i gets ``s + i``) or a
        list of per-copy seeds."""
        if seed is None:
            seeds: list[int | None] = [None] * self.num_envs
        elif isinstance(seed, (int, np.integer)):
            seeds = [int(seed) + i for i in range(self.num_envs)]
            self._np_random, self._np_random_seed = seeding.np_random(int(seed))
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ShapeError(f"give {self.num_envs} seeds, got {len(seeds)}")
        for i, s in enumerate(seeds):
            if s is not None or not self._started:
                self._rngs[i] = seeding.np_random(s)[0]
        self._started = True
        obs = np.stack([self._reset_one(i) for i in range(self.num_envs)])
        return obs, {"steps": np.zeros(self.num_envs, dtype=np.int64)}

    def step(
        self, actions: npt.NDArray[np.int64]
    ) -> tuple[
        npt.NDArray[Any],
        npt.NDArray[np.float64],
        npt.NDArray[np.bool_],
        npt.NDArray[np.bool_],
        dict[str, Any],
    ]:
        """Steps every copy; a copy whose episode ended on the previous step is reset instead
        (reward 0, not terminated, not truncated)."""
        if not self._started:
            raise InvalidInputError("call reset() before step()")
        a = np.asarray(actions)
        if a.dtype.kind not in "iu":
            raise InvalidInputError(f"actions must be integers, got dtype {a.dtype}")
        if a.shape != (self.num_envs,):
            raise ShapeError(f"actions must have shape ({self.num_envs},), got {a.shape}")
        if np.any((a < 0) | (a >= 7)):
            raise InvalidInputError("actions must be integers in 0..7")
        n = self.num_envs
        rewards = np.zeros(n, dtype=np.float64)
        terminated = np.zeros(n, dtype=bool)
        truncated = np.zeros(n, dtype=bool)
        outcome = np.full(n, "", dtype=object)
        ended = np.zeros(n, dtype=bool)
        obs = []
        for i in range(n):
            if self._done[i]:
                obs.append(self._reset_one(i))
                continue
            act = int(a[i])
            reward, out = self._envs[i].step(act)
            rewards[i] = reward
            if out is not None:
                self._done[i] = True
                ended[i] = True
                outcome[i] = out
                terminated[i] = out in ("success", "out_of_play")
                truncated[i] = out == "timeout"
            obs.append(self._observe(i, act))
        steps = np.array([e.steps for e in self._envs], dtype=np.int64)
        infos = {"steps": steps, "_steps": np.ones(n, dtype=bool), "outcome": outcome, "_outcome": ended}
        return np.stack(obs), rewards, terminated, truncated, infos

    def render(self) -> tuple[npt.NDArray[np.uint8], ...] | None:
        """Every copy's learner frame (``render_mode="rgb_array"``), else ``None``."""
        if self.render_mode == "rgb_array":
            return tuple(e.frame() for e in self._envs)
        return None

"""The shooter and the passer as a PettingZoo parallel environment (needs ``pettingzoo``).

Both robots act at every 1/30 s step on the native world; each observes its own 23 image
features. The reward is shared: 1 to both when the ball goes into the goal, which ends the
episode (``terminated``); after ``max_cycles`` steps the episode is ``truncated``.

>>> from cvasoccer.envs.parallel import SoccerParallelEnv
>>> env = SoccerParallelEnv(max_cycles=10)
>>> obs, infos = env.reset(seed=0)
>>> sorted(obs), obs["shooter"].shape
(['passer', 'shooter'], (23,))
>>> obs, rewards, terminated, truncated, infos = env.step({"shooter": 2, "passer": 0})
>>> rewards
{'shooter': 0.0, 'passer': 0.0}
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt
from gymnasium import spaces
from gymnasium.utils import seeding
from pettingzoo import ParallelEnv  # type: ignore[import-untyped]

from cvasoccer.envs.single import _F32_MAX, action_index, camera_size, feature_space
from cvasoccer.errors import InvalidInputError
from cvasoccer.world import Soccer

__all__ = ["SoccerParallelEnv", "AGENTS", "parallel_env"]

#: The agents, in the world's robot order (robot 0 shooter, robot 1 passer).
AGENTS: tuple[str, ...] = ("shooter", "passer")


class SoccerParallelEnv(ParallelEnv):  # type: ignore[misc]
    """Shooter and passer acting together on the soccer world; shared reward 1 on a goal.

    ``max_cycles`` is the episode length limit in steps; ``world_config`` as for
    :class:`cvasoccer.Soccer`. Each reset draws the world's seed from the generator seeded by
    ``reset(seed=...)``; that seed moves the start positions by up to ``start_jitter`` (m) and
    the headings by up to ``start_heading_jitter`` (rad) around the world's kick-off placement
    (these two override the same fields of ``world_config``; the world's own default is no
    jitter, which would make every episode start alike).
    """

    metadata: dict[str, Any] = {
        "name": "cvasoccer_soccer_v0",
        "render_modes": ["rgb_array"],
        "render_fps": 30,
        "is_parallelizable": True,
    }

    def __init__(
        self,
        *,
        max_cycles: int = 600,
        world_config: dict[str, Any] | None = None,
        render_mode: str | None = None,
        start_jitter: float = 0.15,
        start_heading_jitter: float = 0.3,
    ) -> None:
        if int(max_cycles) != max_cycles or max_cycles < 1:
            raise InvalidInputError(f"max_cycles must be an integer >= 1, got {max_cycles!r}")
        if render_mode is not None and render_mode != "rgb_array":
            raise InvalidInputError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.max_cycles = int(max_cycles)
        self.render_mode = render_mode
        if world_config is not None and not isinstance(world_config, dict):
            raise InvalidInputError(
                f"world_config must be a dict, got {type(world_config).__name__}"
            )
        cfg = dict(world_config or {})
        cfg["world"] = {
            **cfg.get("world", {}),
            "start_jitter": float(start_jitter),
            "start_heading_jitter": float(start_heading_jitter),
        }
        self._world = Soccer(cfg, 0)
        width, height = camera_size(world_config)
        self.possible_agents: list[str] = list(AGENTS)
        self.agents: list[str] = []
        self.observation_spaces: dict[str, spaces.Box] = {
            a: feature_space(width, height) for a in AGENTS
        }
        self.action_spaces: dict[str, spaces.Discrete] = {a: spaces.Discrete(7) for a in AGENTS}
        self.state_space = spaces.Box(low=-_F32_MAX, high=_F32_MAX, shape=(10,), dtype=np.float32)
        self._np_random: np.random.Generator | None = None
        self._cycles = 0

    def observation_space(self, agent: str) -> spaces.Box:
        """The 23-feature Box of ``agent`` (the same object at every call)."""
        return self.observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Discrete:
        """``Discrete(7)`` for ``agent`` (the same object at every call)."""
        return self.action_spaces[agent]

    @property
    def world(self) -> Soccer:
        """The underlying world (to place the ball or robots in scripted set-ups)."""
        return self._world

    def _observations(self) -> dict[str, npt.NDArray[np.float32]]:
        return {a: self._world.features(i) for i, a in enumerate(AGENTS)}

    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, npt.NDArray[np.float32]], dict[str, dict[str, Any]]]:
        """Starts an episode with both agents."""
        if seed is not None or self._np_random is None:
            self._np_random = seeding.np_random(seed)[0]
        self._world.reset(int(self._np_random.integers(0, 2**63 - 1)))
        self.agents = list(AGENTS)
        self._cycles = 0
        return self._observations(), {a: {} for a in AGENTS}

    def step(self, actions: dict[str, Any]) -> tuple[
        dict[str, npt.NDArray[np.float32]],
        dict[str, float],
        dict[str, bool],
        dict[str, bool],
        dict[str, dict[str, Any]],
    ]:
        """One step with an action for each live agent."""
        if not self.agents:
            raise InvalidInputError("the episode has ended; call reset() first")
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise InvalidInputError(f"actions are missing for {missing}")
        unknown = [a for a in actions if a not in AGENTS]
        if unknown:
            raise InvalidInputError(f"unknown agents {unknown}; the agents are {list(AGENTS)}")
        events = self._world.step(
            action_index(actions["shooter"]), action_index(actions["passer"])
        )
        self._cycles += 1
        goal = bool(events["goal"] or events["ball_in_goal"])
        timeout = self._cycles >= self.max_cycles
        reward = 1.0 if goal else 0.0
        obs = self._observations()
        rewards = {a: reward for a in AGENTS}
        terminated = {a: goal for a in AGENTS}
        truncated = {a: timeout and not goal for a in AGENTS}
        infos: dict[str, dict[str, Any]] = {a: {"events": events} for a in AGENTS}
        if goal or timeout:
            self.agents = []
        return obs, rewards, terminated, truncated, infos

    def state(self) -> npt.NDArray[np.float32]:
        """The true global state: both robots' (x, y, heading) then the ball's (x, y, vx, vy)."""
        return np.concatenate([self._world.poses.reshape(-1), self._world.ball]).astype(np.float32)

    def render(self) -> npt.NDArray[np.uint8] | None:
        """Both cameras side by side, shooter left (``render_mode="rgb_array"``), else ``None``."""
        if self.render_mode == "rgb_array":
            return np.concatenate([self._world.frame(0), self._world.frame(1)], axis=1)
        return None

    def close(self) -> None:
        """Nothing to release."""


def parallel_env(**kwargs: Any) -> SoccerParallelEnv:
    """A :class:`SoccerParallelEnv` (the PettingZoo constructor convention)."""
    return SoccerParallelEnv(**kwargs)

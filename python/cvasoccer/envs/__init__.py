"""Reinforcement-learning environments on the soccer world (needs ``gymnasium``; the
multi-agent environment also needs ``pettingzoo``).

Importing this module registers ``cvasoccer/Shoot-v0`` and ``cvasoccer/Pass-v0`` with Gymnasium
(:class:`SoccerEnv`; ``gymnasium.make_vec`` builds a :class:`SoccerVectorEnv`, which steps all
its copies in one native call, in any of Gymnasium's three autoreset modes). The shooter and
the passer together form the PettingZoo environment :class:`SoccerParallelEnv`
(:func:`parallel_env`), exported here when ``pettingzoo`` is installed.

>>> import gymnasium as gym, cvasoccer.envs
>>> env = gym.make("cvasoccer/Pass-v0", observation="image", render_mode="rgb_array")
>>> obs, _ = env.reset(seed=1)
>>> obs.shape, env.render().shape
((120, 160, 3), (120, 160, 3))
"""

from __future__ import annotations

import gymnasium as gym

from cvasoccer.pipeline import (
    ACTION_INPUTS,
    FLAG_LOST,
    FLAG_PREDICTED,
    FLAG_SEEN,
    MIN_SEGMENT,
    OBJECT_FLAGS,
    OBJECT_SLICES,
    OBJECTS,
    ExplorationLog,
    StateBuilder,
    explore,
    identify_objects,
)
from cvasoccer.envs.single import (
    ENV_DEFAULTS,
    EnvOptions,
    PassEnv,
    ShootEnv,
    SoccerEnv,
    feature_space,
    image_space,
)
from cvasoccer.envs.vector import SoccerVectorEnv

try:  # the multi-agent environment needs pettingzoo
    from cvasoccer.envs.parallel import SoccerParallelEnv, parallel_env
except ImportError:  # pragma: no cover - pettingzoo is not installed
    pass

__all__ = [
    "ACTION_INPUTS",
    "FLAG_LOST",
    "FLAG_PREDICTED",
    "FLAG_SEEN",
    "ENV_DEFAULTS",
    "MIN_SEGMENT",
    "OBJECTS",
    "OBJECT_FLAGS",
    "OBJECT_SLICES",
    "EnvOptions",
    "ExplorationLog",
    "PassEnv",
    "ShootEnv",
    "SoccerEnv",
    "SoccerParallelEnv",
    "SoccerVectorEnv",
    "StateBuilder",
    "explore",
    "feature_space",
    "identify_objects",
    "image_space",
    "parallel_env",
    "register_envs",
]


def register_envs() -> None:
    """Registers ``cvasoccer/Shoot-v0`` and ``cvasoccer/Pass-v0`` (idempotent)."""
    for env_id, task in (
        ("cvasoccer/Shoot-v0", "shoot"),
        ("cvasoccer/Pass-v0", "pass"),
    ):
        if env_id not in gym.registry:
            gym.register(
                id=env_id,
                entry_point="cvasoccer.envs.single:SoccerEnv",
                vector_entry_point="cvasoccer.envs.vector:SoccerVectorEnv",
                kwargs={"task": task},
            )


register_envs()

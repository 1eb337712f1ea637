"""The paper's experiments: one learning run, or the tables, as plain Python results.

Every call releases the GIL and can be stopped with Ctrl-C (``KeyboardInterrupt``).

>>> import cvasoccer.experiments as ex
>>> cfg = ex.default_run_config()
>>> sorted(cfg)
['explore', 'learn', 'search', 'soccer']
"""

from __future__ import annotations

import json
from typing import Any, Literal

from cvasoccer import _cvasoccer
from cvasoccer.world import config_json

__all__ = ["default_run_config", "run"]

Task = Literal["shoot", "pass"]
State = Literal["current", "cva"]


def default_run_config() -> dict[str, Any]:
    """Default settings of a learning run: world, exploration, identification, learning."""
    cfg: dict[str, Any] = json.loads(_cvasoccer.default_run_config())
    return cfg


def run(
    task: Task = "shoot",
    state: State = "cva",
    seed: int = 0,
    config: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """Explores, identifies the object models, learns with Q-learning and evaluates the greedy
    policy. ``state="current"`` is the paper's baseline (current image features only).

    Returns a dict with ``success_rate``, the learning curve (``train.curve``: pairs of episodes
    done and success rate), ``input_dim`` and the models' ``(object, lag, order, log|R|)``.
    """
    result: dict[str, Any] = json.loads(
        _cvasoccer.run_experiment(task, state, seed, config_json(config, default_run_config()))
    )
    return result

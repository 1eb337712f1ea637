"""The paper's experiments: one learning run, or the tables, as plain Python results.

Every call releases the GIL and can be stopped with Ctrl-C (``KeyboardInterrupt``).

>>> import cvasoccer.experiments as ex
>>> cfg = ex.default_run_config()
>>> sorted(cfg)
['explore', 'learn', 'pass', 'search', 'shoot', 'soccer']
>>> sorted(ex.default_table_config("table2"))
['first_seed', 'run', 'seeds', 'tasks']
"""

from __future__ import annotations

import json
from typing import Any, Literal

import numpy as np

from cvasoccer import _cvasoccer
from cvasoccer.errors import InvalidInputError
from cvasoccer.world import config_json

__all__ = [
    "default_run_config",
    "default_table_config",
    "fig5",
    "run",
    "table1",
    "table2",
    "table3",
    "with_episodes",
]

Task = Literal["shoot", "pass"]
State = Literal["current", "cva"]
Table = Literal["table1", "table2", "table3", "fig5"]


def default_run_config() -> dict[str, Any]:
    """Default settings of a learning run: world, exploration, identification, learning."""
    cfg: dict[str, Any] = json.loads(_cvasoccer.default_run_config())
    return cfg


def with_episodes(config: dict[str, Any] | None, episodes: int) -> dict[str, Any]:
    """The run settings ``config`` (defaults filled in) for ``episodes`` training episodes, with
    the decay schedules of α, ε and the temperature scaled in proportion, so that they end at the
    same fraction of the training.

    >>> cfg = with_episodes({"learn": {"eval_trials": 50}}, 1000)
    >>> l = cfg["learn"]
    >>> l["episodes"], l["q"]["epsilon_decay_episodes"], l["q"]["alpha_decay_episodes"], l["eval_trials"]
    (1000, 700, 1000, 50)
    """
    integral = isinstance(episodes, (int, np.integer)) and not isinstance(episodes, bool)
    if not integral or episodes < 1:
        raise InvalidInputError(f"episodes must be an integer >= 1, got {episodes!r}")
    merged = config_json(config, default_run_config()) or _cvasoccer.default_run_config()
    out: dict[str, Any] = json.loads(_cvasoccer.run_config_with_episodes(merged, int(episodes)))
    return out


def run(
    task: Task = "shoot",
    state: State = "cva",
    seed: int = 0,
    config: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """Explores, identifies the object models, learns (Sarsa(λ) by default, ``learn.q.sarsa``
    false for the paper's Q-learning) and evaluates the greedy
    policy. ``state="current"`` is the paper's baseline (current image features only).

    Returns a dict with ``success_rate``, the learning curve (``train.curve``: pairs of episodes
    done and success rate), ``input_dim``, the models' ``(object, lag, order, log|R|)`` and
    ``outcomes``, how the evaluation episodes ended (``success``, ``touched_out_of_play``,
    ``touched_timeout``, ``untouched_out_of_play``, ``untouched_timeout``: counts; "touched"
    means the learner touched the ball).
    With policy selection (``learn.select_every`` > 0), ``train.checks`` holds the validation
    scores (episodes done, success rate) and ``train.kept`` the check whose policy was evaluated.
    """
    result: dict[str, Any] = json.loads(
        _cvasoccer.run_experiment(task, state, seed, config_json(config, default_run_config()))
    )
    return result


def default_table_config(name: Table) -> dict[str, Any]:
    """Default settings of ``"table1"``, ``"table2"``, ``"table3"`` or ``"fig5"``."""
    cfg: dict[str, Any] = json.loads(_cvasoccer.default_table_config(name))
    return cfg


def _table(name: Table, seed: int, config: dict[str, Any] | None) -> dict[str, Any]:
    cfg = config_json(config, default_table_config(name))
    result: dict[str, Any] = json.loads(_cvasoccer.run_table(name, seed, cfg))
    return result


def table1(seed: int = 0, config: dict[str, Any] | None = None) -> dict[str, Any]:
    """The paper's Table 1: l, n, log|R̂| and AIC of the goal, the ball, a random-walk and a
    move-to-the-ball robot, with the paper's values (``rows``, ``paper``) and the search curves
    (``search``: per agent, (lag, order, log|R̂|, criterion) of every fit); ``short_hold_rows``
    repeats the rows from explorations whose random actions are held ``short_hold`` steps
    (config ``short_hold``, default ``[1, 3]``; ``None`` skips them)."""
    return _table("table1", seed, config)


def table2(config: dict[str, Any] | None = None) -> dict[str, Any]:
    """The paper's Table 2: success rates of shooting and passing, current features against CVA
    states, over the seeds of the config (every run's result and the learning curves)."""
    return _table("table2", 0, config)


def table3(seed: int = 0, config: dict[str, Any] | None = None) -> dict[str, Any]:
    """The paper's Table 3 (the noisy camera, from the shooter's and the passer's viewpoints) and
    the model swap (``swap``: one-step errors of each robot's models on the other's data)."""
    return _table("table3", seed, config)


def fig5(seed: int = 0, config: dict[str, Any] | None = None) -> dict[str, Any]:
    """The paper's Fig. 5: one-step prediction errors (pixels) of the ball's y and of the goal's
    top-left corner y, as numpy arrays ``ball_y`` and ``goal_corner_y``."""
    result = _table("fig5", seed, config)
    for key in ("ball_y", "goal_corner_y"):
        result[key] = np.asarray(result[key], dtype=np.float64)
    return result

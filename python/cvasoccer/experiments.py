"""The paper's experiments: one learning run, or the tables, as plain Python results.

Every call releases the GIL and can be stopped with Ctrl-C (``KeyboardInterrupt``).

>>> import cvasoccer.experiments as ex
>>> cfg = ex.default_run_config()
>>> sorted(cfg)
['explore', 'learn', 'pass', 'search', 'shoot', 'soccer']
>>> sorted(ex.default_table_config("table2"))
['first_seed', 'protocol', 'run', 'seeds', 'states', 'tasks']
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any, Literal, cast, overload

import numpy as np

from cvasoccer import _cvasoccer, _sweep
from cvasoccer._sweep import Runner as Runner
from cvasoccer._sweep import State as State
from cvasoccer.errors import InvalidInputError
from cvasoccer.world import Task as Task
from cvasoccer.world import config_json

__all__ = [
    "DiagnosticConfig",
    "DiagnosticResult",
    "ExploreConfig",
    "Fig5Config",
    "Fig5Result",
    "Fig6Config",
    "Fig6Pair",
    "Fig6Result",
    "LearnConfig",
    "ObjectStateDims",
    "Outcomes",
    "QConfig",
    "ReproduceConfig",
    "RunConfig",
    "RunResult",
    "SearchConfig",
    "SpeedCurvesConfig",
    "SpeedCurvesResult",
    "Table",
    "Table1Config",
    "Table1Result",
    "Table2Cell",
    "Table2Config",
    "Table2Result",
    "Table3Config",
    "Table3Result",
    "TrainResult",
    "TruthViews",
    "check_config",
    "default_run_config",
    "default_table_config",
    "diagnostic",
    "fig5",
    "fig6",
    "read_config",
    "speed_curves",
    "run",
    "sweep",
    "table1",
    "table2",
    "table3",
    "with_episodes",
]

from cvasoccer._names import Table
from cvasoccer._types import (
    DiagnosticConfig,
    DiagnosticResult,
    ExploreConfig,
    Fig5Config,
    Fig5Result,
    Fig6Config,
    Fig6Pair,
    Fig6Result,
    LearnConfig,
    ObjectStateDims,
    Outcomes,
    QConfig,
    ReproduceConfig,
    RunConfig,
    RunResult,
    SearchConfig,
    SpeedCurve,
    SpeedCurvesConfig,
    SpeedCurvesResult,
    Table1Config,
    Table1Result,
    Table2Cell,
    Table2Config,
    Table2Result,
    Table3Config,
    Table3Result,
    TrainResult,
    TruthViews,
)


def default_run_config() -> RunConfig:
    """Default settings of a learning run: world, exploration, identification, learning."""
    return cast(RunConfig, json.loads(_cvasoccer.default_run_config()))


def check_config(config: Mapping[str, Any] | None = None) -> RunConfig:
    """The run settings ``config`` merged into the defaults key by key and checked as a run checks
    them before it starts: every field filled in, enum settings as the Rust side spells them
    (``"Parsimonious"`` for a given ``"parsimonious"``). A key that is not a setting or a value
    out of range is a :class:`~cvasoccer.errors.ConfigError` naming it.

    >>> check_config({"search": {"lag_rule": "paper"}})["search"]["lag_rule"]
    'Paper'
    """
    text = config_json(config) or _cvasoccer.default_run_config()
    return cast(RunConfig, json.loads(_cvasoccer.check_run_config(text)))


def with_episodes(config: RunConfig | None, episodes: int) -> RunConfig:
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
    merged = config_json(config) or _cvasoccer.default_run_config()
    return cast(RunConfig, json.loads(_cvasoccer.run_config_with_episodes(merged, int(episodes))))


def run(
    task: Task = "shoot",
    state: State = "cva",
    seed: int = 0,
    config: RunConfig | None = None,
) -> RunResult:
    """Explores, identifies the object models, learns (Sarsa(λ) by default, ``learn.q.sarsa``
    false for the paper's Q-learning) and evaluates the greedy
    policy. ``state="current"`` is the paper's baseline (current image features only);
    ``state="truth"`` learns on the world's true state, a reference no robot has
    (``learn.truth_view`` hides parts of it as the camera would).

    Returns a dict with ``success_rate``, the learning curve (``train.curve``: pairs of episodes
    done and success rate), ``input_dim``, the models' ``(object, lag, order, log|R|)`` and
    ``outcomes``, how the evaluation episodes ended (``success``, ``touched_out_of_play``,
    ``touched_timeout``, ``untouched_out_of_play``, ``untouched_timeout``: counts; "touched"
    means the learner touched the ball).
    With policy selection (``learn.select_every`` > 0), ``train.checks`` holds the validation
    scores (episodes done, success rate) and ``train.kept`` the check whose policy was evaluated.
    """
    text = _cvasoccer.run_experiment(task, state, seed, config_json(config))
    return cast(RunResult, json.loads(text))


@overload
def default_table_config(name: Literal["table1"]) -> Table1Config: ...
@overload
def default_table_config(name: Literal["table2"]) -> Table2Config: ...
@overload
def default_table_config(name: Literal["table3"]) -> Table3Config: ...
@overload
def default_table_config(name: Literal["fig5"]) -> Fig5Config: ...
@overload
def default_table_config(name: Literal["fig6"]) -> Fig6Config: ...
@overload
def default_table_config(name: Literal["diagnostic"]) -> DiagnosticConfig: ...
def default_table_config(
    name: Table,
) -> Table1Config | Table2Config | Table3Config | Fig5Config | Fig6Config | DiagnosticConfig:
    """Default settings of ``"table1"``, ``"table2"``, ``"table3"``, ``"fig5"``, ``"fig6"`` or
    ``"diagnostic"``."""
    cfg: Any = json.loads(_cvasoccer.default_table_config(name))
    return cast(Table1Config, cfg)


def read_config(path: str | os.PathLike[str]) -> ReproduceConfig:
    """The settings of a reproduction from a JSON file, as ``reproduce --config FILE`` reads
    them: a run's ``config.json`` or any part of one (``configs/paper.json``), merged into the
    defaults key by key. Each section is the config of its table: ``table2(read_config(f)["table2"])``.

    A file that cannot be read, or is not valid JSON settings, is a :class:`~cvasoccer.FileError`
    (an ``OSError``) whose ``path`` is the file; a key that is not a setting a
    :class:`~cvasoccer.ConfigError`.

    >>> read_config("no/such/config.json")
    Traceback (most recent call last):
    ...
    cvasoccer.errors.FileError: i/o error on no/such/config.json: No such file or directory (os error 2)
    """
    return cast(ReproduceConfig, json.loads(_cvasoccer.read_reproduce_config(os.fspath(path))))


def _table(name: Table, seed: int, config: Mapping[str, Any] | None) -> Any:
    return json.loads(_cvasoccer.run_table(name, seed, config_json(config)))


def table1(seed: int = 0, config: Table1Config | None = None) -> Table1Result:
    """The paper's Table 1: l, n, log|R̂| and AIC of the goal, the ball, a random-walk and a
    move-to-the-ball robot, with the paper's values (``rows``, ``paper``) and the search curves
    (``search``: per agent, (lag, order, log|R̂|, criterion) of every fit); ``short_hold_rows``
    repeats the rows from explorations whose random actions are held ``short_hold`` steps
    (config ``short_hold``, default ``[1, 3]``; ``None`` skips them)."""
    return cast(Table1Result, _table("table1", seed, config))


def table2(config: Table2Config | None = None) -> Table2Result:
    """The paper's Table 2: success rates of shooting and passing, current features against CVA
    states, over the seeds of the config (every run's result and the learning curves)."""
    return cast(Table2Result, _table("table2", 0, config))


def table3(seed: int = 0, config: Table3Config | None = None) -> Table3Result:
    """The paper's Table 3 (the noisy camera, from the shooter's and the passer's viewpoints) and
    the model swap (``swap``: one-step errors of each robot's models on the other's data)."""
    return cast(Table3Result, _table("table3", seed, config))


def fig5(seed: int = 0, config: Fig5Config | None = None) -> Fig5Result:
    """The paper's Fig. 5: one-step prediction errors (pixels) of the ball's y and of the goal's
    top-left corner y, as numpy arrays ``ball_y`` and ``goal_corner_y``."""
    result = _table("fig5", seed, config)
    for key in ("ball_y", "goal_corner_y"):
        result[key] = np.asarray(result[key], dtype=np.float64)
    return cast(Fig5Result, result)


def fig6(config: Fig6Config | None = None) -> Fig6Result:
    """Fig. 6: both learned policies together (the passer's and the shooter's learners, each
    trained in its own task), over ``trials`` joint episodes: ``success`` (%: passed, touched by
    the shooter, goal), ``passed``, ``received``, ``outcomes`` and each learner's ``alone`` score;
    with ``seeds`` > 1 one pair of learners per seed, each pair's figures in ``pairs``. The
    animated episode is written by the ``fig6`` binary."""
    return cast(Fig6Result, _table("fig6", 0, config))


def diagnostic(config: DiagnosticConfig | None = None) -> DiagnosticResult:
    """The task diagnostic: scripted shooters (``policies``: reactive, memory, oracle) over a
    grid of kick speeds and visibility gaps; ``points`` holds each grid point's ``speed``, ``gap``
    and ``success`` (%, one per policy)."""
    return cast(DiagnosticResult, _table("diagnostic", 0, config))


def speed_curves(
    config: SpeedCurvesConfig | None = None, grid: DiagnosticConfig | None = None
) -> SpeedCurvesResult:
    """The learners against the kick speed: one shooting learner per state kind of ``config``
    (default: all five, trained in the anticipation setting, run seed 1), scored greedily at every
    point of the diagnostic's grid ``grid`` over ``trials`` episodes each, to set beside
    :func:`diagnostic`'s scripted shooters on the same grid."""
    text = _cvasoccer.run_speed_curves(config_json(config), config_json(grid))
    return cast(SpeedCurvesResult, json.loads(text))


def sweep(
    grid: Mapping[str, Iterable[Any]] | Iterable[Mapping[str, Any]],
    seeds: Iterable[int],
    out: str | os.PathLike[str],
    *,
    task: Task = "shoot",
    state: State = "cva",
    config: RunConfig | None = None,
    executor: object = None,
    max_workers: int | None = None,
    retries: int = 2,
    runner: Runner | None = None,
    progress: bool = True,
) -> list[dict[str, Any]]:
    """Learning runs (:func:`run`) over a grid of settings × ``seeds``, in parallel, saved in the
    folder ``out`` as they finish; a second call with the same arguments runs only what is
    missing.

    ``grid`` is a dict of setting paths to lists of values, whose Cartesian product is taken
    (the last key varies fastest), or a list of override dicts, one per point. A path is dotted
    (``"learn.q.lambda"``; an enum setting takes its whole value, ``"learn.quantizer":
    {"Bins": {...}}``); ``"task"`` and ``"state"`` vary the task and the state kind (otherwise
    ``task`` and ``state``), and ``"episodes"`` the training length through
    :func:`with_episodes`. Each point is applied over ``config`` (defaults filled in), and a
    trial is a point and a seed. Every trial's config is checked before any runs: a key that is
    not a setting, or a value a run would refuse, is a ``ConfigError`` naming it.

    ``executor``: ``None`` (a pool of ``max_workers`` processes, default one per CPU, each
    single-threaded), any ``concurrent.futures.Executor``, a ``dask.distributed.Client``,
    ``"ray"`` (``ray.init()`` unless Ray is initialised; ``RAY_ADDRESS`` selects a cluster) or
    the ``ray`` module. Results come back to this process, which writes every file, so workers
    need no shared disk. A trial whose worker dies is rerun up to ``retries`` times (by Ray
    itself on Ray; on Dask by the scheduler, up to its ``allowed-failures``), then the sweep
    raises ``WorkerError``. A trial that raises stops the sweep with that error: what has not
    started is cancelled (on Ray what runs too), what finishes is recorded. ``runner`` is what
    each trial calls instead of :func:`run`: a picklable function with its signature.

    Files: ``out/trials/<task>-<state>-seed<seed>-<hash>/config.json`` (the full config, written
    before the trial starts) and ``results.json`` (the overrides, seed, run time and the run's
    whole result), written when the trial has finished, so a folder without it is rerun;
    ``out/results.jsonl`` holds the table, rewritten (also after an error or Ctrl-C) from the
    finished trials, in grid order. Every file is replaced atomically. The hash is that of the
    task, state, seed and full config, so a changed setting is a new trial.

    Returns the table: per trial, in grid order (points outer, seeds inner), a dict of the
    trial's folder name, its overrides, ``task``, ``state``, ``seed``, ``success_rate``,
    ``outcomes``, ``episodes``, ``kept`` (the episode whose policy was evaluated),
    ``input_dim`` and ``models``, the values exactly as the run returned them. Progress goes to
    stderr, one line per finished trial, unless ``progress`` is false. A script that uses the
    default pool must guard its entry point with ``if __name__ == "__main__":``.

    Example (a script)::

        import cvasoccer.experiments as ex
        rows = ex.sweep({"learn.q.lambda": [0.9, 1.0], "state": ["current", "cva"]},
                        seeds=range(1, 11), out="sweeps/lambda")

    Bad input is refused before anything is written:

    >>> sweep({"learn.episodez": [1, 2]}, seeds=[1], out="unused")
    Traceback (most recent call last):
    ...
    cvasoccer.errors.ConfigError: grid point 0 {'learn.episodez': 1}: invalid config: unknown setting `learn.episodez`
    """
    if not isinstance(retries, int) or isinstance(retries, bool) or retries < 0:
        raise InvalidInputError(f"retries must be an integer >= 0, got {retries!r}")
    trials = _sweep.expand(grid, seeds, task, state, config)
    make_backend = _sweep.backend(executor, max_workers, retries)
    return _sweep.run_sweep(
        trials, Path(out), make_backend, runner or run, retries, progress
    )

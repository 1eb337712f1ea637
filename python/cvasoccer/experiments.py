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
from typing import Any, Literal, TypedDict, cast, overload

import numpy as np
import numpy.typing as npt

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
    "Fig6Result",
    "LearnConfig",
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

# The settings and results as the Rust side writes them (`cvasoccer-experiments`' serde types).
# Settings are partial (``total=False``): what a config leaves out takes the default. Enum
# settings are the Rust variant names (``"Parsimonious"``); a tuple of the Rust side is a list.
# The world's and the tasks' settings are those of :func:`cvasoccer.default_config` and
# :func:`cvasoccer.default_task_config`.


class ExploreConfig(TypedDict, total=False):
    """Exploration: ``episodes`` of random actions, each held ``hold`` = [lo, hi] steps."""

    episodes: int
    hold: list[int]


class SearchConfig(TypedDict, total=False):
    """The lag and order search of the identification (see :func:`cvasoccer.identify`)."""

    max_lag: int
    max_order: int | None
    horizon: int | None
    criterion: str
    param_count: str
    lag_rule: str
    lag_tolerance: float
    method: str
    regularization: float
    drop_tolerance: float
    past: str
    max_past: int
    order_rule: str
    estimator: str
    gain: str
    centre: str


#: The learner: step size, discount, traces (``lambda``), exploration schedules, Sarsa or
#: Q-learning. (The functional form, as ``lambda`` is a Python keyword.)
QConfig = TypedDict(
    "QConfig",
    {
        "alpha": float,
        "alpha_end": "float | None",
        "alpha_decay_episodes": int,
        "gamma": float,
        "lambda": float,
        "initial_q": float,
        "exploration": str,
        "epsilon_start": float,
        "epsilon_end": float,
        "epsilon_decay_episodes": int,
        "temperature_start": float,
        "temperature_end": float,
        "temperature_decay_episodes": int,
        "random_ties": bool,
        "trace_threshold": float,
        "cut_traces": bool,
        "sarsa": bool,
    },
    total=False,
)


class LearnConfig(TypedDict, total=False):
    """Learning and evaluation. ``quantizer`` is one variant, ``{"KMeans": {...}}``."""

    episodes: int
    eval_trials: int
    q: QConfig
    quantizer: dict[str, Any]
    per_state: list[dict[str, Any]]
    curve_points: int
    max_state_dims: int
    action_repeat: int
    hold_until_state_changes: bool
    max_hold: int
    eval_epsilon: float
    coast_steps: int
    hold_steps: int
    select_every: int
    select_from: int
    select_trials: int


#: Everything one learning run needs: the world (``soccer``), the exploration, the identification
#: (``search``), the learning, and the two tasks (``shoot``, ``pass``; the functional form, as
#: ``pass`` is a Python keyword).
RunConfig = TypedDict(
    "RunConfig",
    {
        "soccer": dict[str, Any],
        "explore": ExploreConfig,
        "search": SearchConfig,
        "learn": LearnConfig,
        "shoot": dict[str, Any],
        "pass": dict[str, Any],
    },
    total=False,
)


class Outcomes(TypedDict):
    """How the evaluation episodes ended (counts; "touched": the learner touched the ball)."""

    success: int
    touched_out_of_play: int
    touched_timeout: int
    untouched_out_of_play: int
    untouched_timeout: int


class TrainResult(TypedDict):
    """The learning curve ([episodes done, success rate] per block), the episodes and steps, and
    the policy selection's checks ([episodes done, validation score]) and kept episode count."""

    curve: list[list[float]]
    episodes: int
    steps: int
    checks: list[list[float]]
    kept: int


class RunResult(TypedDict):
    """One learning run: ``models`` holds [object, lag, order, log|R|] of each model used."""

    task: str
    state: str
    seed: int
    success_rate: float
    outcomes: Outcomes
    train: TrainResult
    input_dim: int
    models: list[list[Any]]


class Table1Config(TypedDict, total=False):
    """Table 1: the run settings, the agent explorations, the short-hold repeat, the seeds."""

    run: RunConfig
    agents: dict[str, Any]
    short_hold: list[int] | None
    seeds: int


class Table2Config(TypedDict, total=False):
    """Table 2: the run settings, the seeds, the tasks and state kinds compared."""

    run: RunConfig
    seeds: int
    first_seed: int
    tasks: list[str]
    states: list[str]
    protocol: dict[str, Any]


class Table3Config(TypedDict, total=False):
    """Table 3: the run settings, the noisy camera's exploration, the seeds."""

    run: RunConfig
    episodes: int
    steps: int
    feature_noise: float
    seeds: int


class Fig5Config(TypedDict, total=False):
    """Fig. 5: the run settings and the steps traced."""

    run: RunConfig
    steps: int


class Fig6Config(TypedDict, total=False):
    """Fig. 6: the run settings, the state kind, the seed, the joint trials and the animation."""

    run: RunConfig
    state: str
    seed: int
    trials: int
    animated_trial: int
    frame_every: int


class DiagnosticConfig(TypedDict, total=False):
    """The task diagnostic: the world, the task, the grid of kick speeds and gaps, the trials."""

    soccer: dict[str, Any]
    task: dict[str, Any]
    speeds: list[float]
    spread: float
    gaps: list[list[list[int]]]
    trials: int
    first_seed: int


class SpeedCurvesConfig(TypedDict, total=False):
    """The learners on the diagnostic's grid: the run they train in, the state kinds (one
    learner each), the run seed and the evaluation episodes per grid point."""

    run: RunConfig
    states: list[str]
    seed: int
    trials: int


class ReproduceConfig(TypedDict, total=False):
    """The settings of a whole reproduction (the ``reproduce`` binary's ``config.json``): the
    seed of the identification experiments and each experiment's config (``anticipation`` and
    ``paper``, the other two Table 2 settings, ``None`` when not run)."""

    seed: int
    table1: Table1Config
    table2: Table2Config
    table3: Table3Config
    fig5: Fig5Config
    fig6: Fig6Config
    diagnostic: DiagnosticConfig
    speed_curves: SpeedCurvesConfig | None
    anticipation: Table2Config | None
    paper: Table2Config | None


class Table1Result(TypedDict):
    """Table 1: ``rows`` (agent, lag, order, log|R|, AIC, ...), the paper's, the search curves
    ([agent, points]), the short-hold rows, the seeds and each row's ``spread`` over them."""

    rows: list[dict[str, Any]]
    paper: list[dict[str, Any]]
    search: list[list[Any]]
    short_hold_rows: list[dict[str, Any]]
    short_hold: list[int] | None
    seeds: list[int]
    spread: list[dict[str, Any]]


class Table2Cell(TypedDict):
    """One task and state kind of Table 2 over the seeds."""

    task: str
    state: str
    success: list[float]
    mean: float
    std: float
    curve: list[list[float]]
    seconds: float
    outcomes: Outcomes


class Table2Result(TypedDict):
    """Table 2: the cells, every run, the paper's values ([task, mean, std]), the seed range
    and its role in the protocol."""

    cells: list[Table2Cell]
    runs: list[RunResult]
    paper: list[list[Any]]
    seeds: list[int]
    seed_role: str


class Table3Result(TypedDict):
    """Table 3: both robots' model rows beside the paper's, the model swap, and the spreads."""

    shooter: list[dict[str, Any]]
    passer: list[dict[str, Any]]
    paper_shooter: list[dict[str, Any]]
    paper_passer: list[dict[str, Any]]
    swap: list[dict[str, Any]]
    seeds: list[int]
    shooter_spread: list[dict[str, Any]]
    passer_spread: list[dict[str, Any]]
    swap_spread: list[dict[str, Any]]


class Fig5Result(TypedDict):
    """Fig. 5: the one-step prediction errors (pixels) and their RMS values."""

    ball_y: npt.NDArray[np.float64]
    goal_corner_y: npt.NDArray[np.float64]
    rms: list[float]


class Fig6Result(TypedDict):
    """Fig. 6: both learned policies together over ``trials`` joint episodes."""

    state: str
    trials: int
    success: float
    passer_scored: float
    shooter_alone_scored: float
    passed: float
    received: float
    outcomes: Outcomes
    alone: list[float]
    animated_seed: int
    animated_steps: int


class DiagnosticResult(TypedDict):
    """The diagnostic: its settings, the scripted policies and each grid point's ``speed``,
    ``gap`` and ``success`` (%, one per policy)."""

    config: DiagnosticConfig
    policies: list[str]
    points: list[dict[str, Any]]


class SpeedCurve(TypedDict):
    """One learner's greedy success (%) at every grid point."""

    state: str
    success: list[float]


class SpeedCurvesResult(TypedDict):
    """The learners' speed curves: the settings, the grid points ([gap, kick speed], gap-major)
    and one curve per state kind."""

    config: SpeedCurvesConfig
    points: list[list[Any]]
    curves: list[SpeedCurve]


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
    policy. ``state="current"`` is the paper's baseline (current image features only).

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
    the shooter, goal), ``passed``, ``received``, ``outcomes`` and each learner's ``alone`` score.
    The animated episode is written by the ``fig6`` binary."""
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

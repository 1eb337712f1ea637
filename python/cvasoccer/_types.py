"""The settings and results of the experiments as typed dicts (the Rust side's serde types).

Settings are partial (``total=False``): what a config leaves out takes the default. Enum settings
are written as the Rust side serialises them (``"Parsimonious"``; the snake_case spelling
``"parsimonious"`` is accepted too); a tuple of the Rust side is a list. The world's and the
tasks' settings are those of :func:`cvasoccer.default_config` and
:func:`cvasoccer.default_task_config`. :mod:`cvasoccer.experiments` re-exports every one.
"""

from __future__ import annotations

from typing import Any, TypedDict

import numpy as np
import numpy.typing as npt

from cvasoccer._names import EstimatorFrames, TruthViewKind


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
    past_factor: float
    short_record: int
    short_past_factor: float
    order_rule: str
    innovation_criterion: str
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


class TruthViews(TypedDict, total=False):
    """How a ``"truth"`` learner sees each object's true block (default ``"always"``)."""

    ball: TruthViewKind
    goal: TruthViewKind
    robot: TruthViewKind


class ObjectStateDims(TypedDict, total=False):
    """Leading CVA states of one object's model in place of ``max_state_dims`` (``None``: that)."""

    ball: int | None
    goal: int | None
    robot: int | None


class LearnConfig(TypedDict, total=False):
    """Learning and evaluation. ``quantizer`` is one variant, ``{"KMeans": {...}}``."""

    episodes: int
    eval_trials: int
    q: QConfig
    quantizer: dict[str, Any]
    per_state: list[dict[str, Any]]
    curve_points: int
    max_state_dims: int
    state_dims: ObjectStateDims
    action_repeat: int
    hold_until_state_changes: bool
    max_hold: int
    eval_epsilon: float
    coast_steps: int
    estimator_frames: EstimatorFrames
    hold_steps: int
    truth_view: TruthViews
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
    """Fig. 6: the run settings, the state kind, the first seed and the number of pairs of
    learners (``seeds``), the joint trials and the animation."""

    run: RunConfig
    state: str
    seed: int
    seeds: int
    trials: int
    animated_trial: int
    frame_every: int


class DiagnosticConfig(TypedDict, total=False):
    """The task diagnostic: the world, the task, the grid of kick directions, gaps and speeds,
    the trials (``kick_angles`` empty: the task's own direction only)."""

    soccer: dict[str, Any]
    task: dict[str, Any]
    speeds: list[float]
    spread: float
    gaps: list[list[list[int]]]
    trials: int
    first_seed: int
    kick_angles: list[list[float]]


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


class Fig6Pair(TypedDict):
    """Fig. 6: one pair of learners' seed, joint success, passes, receptions (%) and each
    learner's own success in its own task."""

    seed: int
    success: float
    passed: float
    received: float
    alone: list[float]


class Fig6Result(TypedDict):
    """Fig. 6: both learned policies together over ``trials`` joint episodes; every field but
    ``pairs`` is the first pair's (seed ``seed``), ``pairs`` has one entry per seed of
    ``seeds``."""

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
    pairs: list[Fig6Pair]


class DiagnosticResult(TypedDict):
    """The diagnostic: its settings, the scripted policies and each grid point's ``speed``,
    ``gap``, ``kick_angle`` and ``success`` (%, one per policy)."""

    config: DiagnosticConfig
    policies: list[str]
    points: list[dict[str, Any]]


class SpeedCurve(TypedDict):
    """One learner's greedy success (%) at every grid point."""

    state: str
    success: list[float]


class SpeedCurvesResult(TypedDict):
    """The learners' speed curves: the settings, the grid points ([gap, kick speed], gap-major,
    in the task's own kick direction) and one curve per state kind."""

    config: SpeedCurvesConfig
    points: list[list[Any]]
    curves: list[SpeedCurve]

"""Sweeps: learning runs over a grid of settings × seeds, resumable from their output folder.

The public entry point is :func:`cvasoccer.experiments.sweep`; this module holds the grid
expansion, the output files and the executors (a local process pool, any
``concurrent.futures.Executor``, a Dask ``Client``, Ray).
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import hashlib
import importlib
import itertools
import json
import multiprocessing
import os
import sys
import tempfile
import time
import types
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal, cast

import numpy as np

from cvasoccer import _cvasoccer
from cvasoccer.errors import ConfigError, InvalidInputError, WorkerError
from cvasoccer.world import Task, merge_config

from cvasoccer._types import RunConfig

from cvasoccer._names import State as State
#: What a trial calls: ``run``'s signature (task, state, seed, full config) -> result dict.
Runner = Callable[[Task, State, int, "RunConfig"], Mapping[str, Any]]

_TASKS: tuple[Task, ...] = ("shoot", "pass")
_STATES: tuple[State, ...] = ("current", "current_full", "memory", "window", "cva", "truth")
#: Grid keys that are not config paths: the task, the state and the training length (applied
#: with ``with_episodes``, so the decay schedules scale with it).
_SPECIAL = ("task", "state", "episodes")
#: Thread-count variables set to 1 in the processes that run trials.
_THREAD_VARS = ("RAYON_NUM_THREADS", "OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS")
RESULTS = "results.jsonl"
TRIALS = "trials"


@dataclass(frozen=True)
class Trial:
    """One learning run of a sweep: a grid point and a seed, with the full merged config."""

    overrides: dict[str, Any]
    task: Task
    state: State
    seed: int
    config: dict[str, Any]
    name: str


# ---------------------------------------------------------------------------------------------
# The grid


def _points(grid: object) -> list[dict[str, Any]]:
    """The grid's points as flat override dicts, in order (the last key varies fastest)."""
    empty = "grid is empty: give at least one setting with its values ([{}] runs the defaults)"
    if isinstance(grid, Mapping):
        if not grid:
            raise InvalidInputError(empty)
        keys, columns = [], []
        for key, values in grid.items():
            _check_key(key)
            if isinstance(values, (str, bytes, Mapping)) or not isinstance(values, Iterable):
                raise InvalidInputError(
                    f"grid[{key!r}] must be a list of values, got {type(values).__name__}"
                )
            column = list(values)
            if not column:
                raise InvalidInputError(f"grid[{key!r}] has no values")
            keys.append(key)
            columns.append(column)
        return [dict(zip(keys, combo)) for combo in itertools.product(*columns)]
    if isinstance(grid, (str, bytes)) or not isinstance(grid, Iterable):
        raise InvalidInputError(
            "grid must be a dict of setting -> list of values, or a list of override dicts; "
            f"got {type(grid).__name__}"
        )
    points = list(grid)
    if not points:
        raise InvalidInputError(empty)
    out = []
    for i, point in enumerate(points):
        if not isinstance(point, Mapping):
            raise InvalidInputError(
                f"grid[{i}] must be a dict of overrides, got {type(point).__name__}"
            )
        for key in point:
            _check_key(key)
        out.append(dict(point))
    return out


def _check_key(key: object) -> None:
    if not isinstance(key, str) or not key or any(not part for part in key.split(".")):
        raise ConfigError(f"grid key {key!r} is not a setting path such as 'learn.q.lambda'")


def _nest(key: str, value: Any) -> dict[str, Any]:
    """``"learn.q.lambda", 0.9`` -> ``{"learn": {"q": {"lambda": 0.9}}}``."""
    out: dict[str, Any] = {}
    node = out
    *parents, leaf = key.split(".")
    for part in parents:
        node[part] = {}
        node = node[part]
    node[leaf] = value
    return out


def _numpy_scalar(value: object) -> object:
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"Object of type {type(value).__name__} is not JSON serializable")


def _json_value(what: str, value: Any) -> Any:
    """``value`` as JSON gives it back (tuples become lists, numpy scalars Python numbers);
    refused if it is not JSON."""
    try:
        return json.loads(json.dumps(value, allow_nan=False, default=_numpy_scalar))
    except (TypeError, ValueError) as e:
        raise InvalidInputError(f"{what} is not a JSON value: {e}") from None


def _seeds(seeds: Iterable[int]) -> list[int]:
    if isinstance(seeds, (str, bytes)) or not isinstance(seeds, Iterable):
        raise InvalidInputError(f"seeds must be a list of integers, got {type(seeds).__name__}")
    out: list[int] = []
    seen: set[int] = set()
    for s in seeds:
        integral = isinstance(s, (int, np.integer)) and not isinstance(s, bool)
        if not integral or not 0 <= s < 2**64:
            raise InvalidInputError(f"a seed must be an integer in [0, 2**64), got {s!r}")
        if int(s) in seen:
            raise InvalidInputError(f"seed {int(s)} is given twice")
        seen.add(int(s))
        out.append(int(s))
    if not out:
        raise InvalidInputError("seeds is empty: give at least one seed")
    return out


def _choice(what: str, value: object, allowed: tuple[str, ...]) -> str:
    if value not in allowed:
        options = ", ".join(map(repr, allowed))
        raise InvalidInputError(f"{what} must be one of {options}, got {value!r}")
    return value


def expand(
    grid: object,
    seeds: Iterable[int],
    task: Task,
    state: State,
    config: Mapping[str, Any] | None,
) -> list[Trial]:
    """Every trial of the sweep in grid order (grid points outer, seeds inner), each config
    merged with the defaults and checked as a run checks it; raises before anything runs."""
    seed_list = _seeds(seeds)
    points = _points(grid)
    defaults: dict[str, Any] = json.loads(_cvasoccer.default_run_config())
    base = defaults
    if config is not None:
        if not isinstance(config, Mapping):
            raise InvalidInputError(f"config must be a dict, got {type(config).__name__}")
        try:
            base = merge_config(defaults, _json_value("config", dict(config)))
        except ConfigError as e:
            raise ConfigError(f"config: {e}", e.field) from None
    trials: list[Trial] = []
    for i, raw in enumerate(points):
        point = _json_value(f"grid point {i}", raw)
        where = f"grid point {i} {point!r}"
        point_task = cast(Task, _choice(f"{where}: task", point.get("task", task), _TASKS))
        point_state = cast(State, _choice(f"{where}: state", point.get("state", state), _STATES))
        merged = base
        for key, value in point.items():
            if key in _SPECIAL:
                continue
            try:
                merged = merge_config(merged, _nest(key, value))
            except ConfigError as e:
                raise ConfigError(f"{where}: {e}", e.field) from None
        try:
            text = json.dumps(merged)
            if "episodes" in point:
                episodes = point["episodes"]
                if not isinstance(episodes, int) or isinstance(episodes, bool) or episodes < 1:
                    raise InvalidInputError(f"episodes must be an integer >= 1, got {episodes!r}")
                text = _cvasoccer.run_config_with_episodes(text, episodes)
            full: dict[str, Any] = json.loads(_cvasoccer.check_run_config(text))
        except ConfigError as e:
            raise ConfigError(f"{where}: {e}", e.field) from None
        except InvalidInputError as e:
            raise InvalidInputError(f"{where}: {e}") from None
        for seed in seed_list:
            trials.append(_trial(point, point_task, point_state, seed, full))
    return trials


def _trial(
    point: dict[str, Any], task: Task, state: State, seed: int, config: dict[str, Any]
) -> Trial:
    identity = json.dumps(
        {"task": task, "state": state, "seed": seed, "config": config},
        sort_keys=True,
        separators=(",", ":"),
    )
    digest = hashlib.sha256(identity.encode()).hexdigest()[:12]
    return Trial(point, task, state, seed, config, f"{task}-{state}-seed{seed}-{digest}")


# ---------------------------------------------------------------------------------------------
# Files


def write_atomic(path: Path, text: str) -> None:
    """Writes ``text`` to a temporary file beside ``path``, then renames it over ``path``: a
    reader sees the old file or the whole new one, never a part."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def load_done(folder: Path) -> dict[str, Any] | None:
    """A finished trial's ``results.json`` content, or None when the trial has not finished."""
    try:
        done = json.loads((folder / "results.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if isinstance(done, dict) and isinstance(done.get("result"), dict):
        return done
    return None


def record(trial: Trial, result: dict[str, Any]) -> dict[str, Any]:
    """The table row of a finished trial: its overrides, task, state, seed and the result's
    figures, as the run returned them."""
    train = result.get("train", {})
    row: dict[str, Any] = {"trial": trial.name}
    row.update((k, v) for k, v in trial.overrides.items() if k not in ("task", "state"))
    row.update(
        task=trial.task,
        state=trial.state,
        seed=trial.seed,
        success_rate=result["success_rate"],
        outcomes=result.get("outcomes"),
        episodes=train.get("episodes"),
        kept=train.get("kept"),
        input_dim=result.get("input_dim"),
        models=result.get("models"),
    )
    return row


# ---------------------------------------------------------------------------------------------
# Executors: each turns a trial into a concurrent.futures.Future of (result, seconds).


def _single_thread_worker() -> None:
    """Initialiser of the local pool's processes: one thread per trial."""
    for var in _THREAD_VARS:
        os.environ[var] = "1"


def call(
    runner: Runner, task: Task, state: State, seed: int, config: dict[str, Any]
) -> tuple[dict[str, Any], float]:
    """Runs one trial where it was sent; returns its result and its run time in seconds."""
    start = time.perf_counter()
    result = dict(runner(task, state, seed, cast("RunConfig", config)))
    return result, time.perf_counter() - start


def call_single_threaded(
    runner: Runner, task: Task, state: State, seed: int, config: dict[str, Any]
) -> tuple[dict[str, Any], float]:
    """:func:`call` in a worker of a cluster: thread counts default to 1 (set ones are kept)."""
    for var in _THREAD_VARS:
        os.environ.setdefault(var, "1")
    return call(runner, task, state, seed, config)


Outcome = tuple[dict[str, Any], float]


class Backend:
    """Where trials run. ``restart`` replaces dead workers when the backend owns them."""

    description = "an executor"

    def submit(self, runner: Runner, trial: Trial) -> cf.Future[Outcome]:
        raise NotImplementedError

    def is_worker_failure(self, exc: BaseException) -> bool:
        return isinstance(exc, cf.BrokenExecutor)

    def restart(self) -> bool:
        return False

    def cancel(self, futures: Iterable[cf.Future[Outcome]]) -> None:
        for f in futures:
            f.cancel()

    def close(self, interrupted: bool) -> None:
        pass


class ExecutorBackend(Backend):
    """Any ``concurrent.futures.Executor`` (not shut down here: it belongs to the caller)."""

    def __init__(self, executor: cf.Executor, description: str, single_threaded: bool = False):
        self.executor = executor
        self.description = description
        self.fn = call_single_threaded if single_threaded else call

    def submit(self, runner: Runner, trial: Trial) -> cf.Future[Outcome]:
        t = trial
        return self.executor.submit(self.fn, runner, t.task, t.state, t.seed, t.config)


class LocalPool(ExecutorBackend):
    """A process pool of our own ('spawn' processes, one thread each), restarted when a worker
    dies."""

    def __init__(self, workers: int):
        self.workers = workers
        super().__init__(self._pool(), f"a local pool of {workers} process{'es' * (workers > 1)}")

    def _pool(self) -> cf.ProcessPoolExecutor:
        return cf.ProcessPoolExecutor(
            max_workers=self.workers,
            mp_context=multiprocessing.get_context("spawn"),
            initializer=_single_thread_worker,
        )

    def restart(self) -> bool:
        self.executor.shutdown(wait=True, cancel_futures=True)
        self.executor = self._pool()
        return True

    def close(self, interrupted: bool) -> None:
        pool = cast(cf.ProcessPoolExecutor, self.executor)
        if interrupted:
            # Trials still running are not recorded; stop them rather than wait for them.
            for process in list((getattr(pool, "_processes", None) or {}).values()):
                with contextlib.suppress(Exception):
                    process.terminate()
        pool.shutdown(wait=True, cancel_futures=True)


class DaskBackend(ExecutorBackend):
    """A ``dask.distributed.Client``: the scheduler reruns the tasks of a worker that dies (up to
    its ``allowed-failures``), then fails them with ``KilledWorker``."""

    def __init__(self, client: Any):
        distributed: Any = _optional("distributed", "dask")
        self.killed = distributed.KilledWorker
        address = getattr(getattr(client, "scheduler", None), "address", None)
        super().__init__(client.get_executor(pure=False), f"Dask at {address}", True)

    def is_worker_failure(self, exc: BaseException) -> bool:
        return isinstance(exc, self.killed) or super().is_worker_failure(exc)


class RayBackend(Backend):
    """Ray tasks of one CPU each, which Ray reruns up to ``retries`` times when their worker
    dies. ``ray.init()`` is called if Ray is not initialised (at ``RAY_ADDRESS`` when set), and
    ``ray.shutdown()`` at the end in that case only."""

    def __init__(self, ray: Any, retries: int):
        self.ray = ray
        self.owned = not ray.is_initialized()
        if self.owned:
            ray.init()
        self.retries = retries
        self.remote: Any = None
        self.refs: dict[cf.Future[Outcome], Any] = {}
        address = os.environ.get("RAY_ADDRESS")
        self.description = f"Ray at {address}" if address else "Ray"

    def submit(self, runner: Runner, trial: Trial) -> cf.Future[Outcome]:
        if self.remote is None:
            options = self.ray.remote(num_cpus=1, max_retries=self.retries, retry_exceptions=False)
            self.remote = options(call_single_threaded)
        ref = self.remote.remote(runner, trial.task, trial.state, trial.seed, trial.config)
        future: cf.Future[Outcome] = ref.future()
        self.refs[future] = ref
        return future

    def is_worker_failure(self, exc: BaseException) -> bool:
        errors = self.ray.exceptions
        return isinstance(exc, errors.RayError) and not isinstance(exc, errors.RayTaskError)

    def cancel(self, futures: Iterable[cf.Future[Outcome]]) -> None:
        for f in futures:
            if not f.done() and f in self.refs:
                with contextlib.suppress(Exception):
                    self.ray.cancel(self.refs[f])

    def close(self, interrupted: bool) -> None:
        if self.owned:
            self.ray.shutdown()


def _optional(module: str, extra: str) -> types.ModuleType:
    try:
        return importlib.import_module(module)
    except ImportError as e:
        raise ImportError(
            f"executor needs the optional package {module!r}: pip install 'cvasoccer[{extra}]'"
        ) from e


def backend(executor: object, workers: int | None, retries: int) -> Callable[[int], Backend]:
    """The backend for ``sweep``'s ``executor`` argument, made when there is work for it (from the
    number of trials to run); the arguments are checked (and Ray or Dask imported) at once."""
    integral = isinstance(workers, int) and not isinstance(workers, bool)
    if workers is not None and (not integral or workers < 1):
        raise InvalidInputError(f"max_workers must be an integer >= 1, got {workers!r}")
    if executor is None or executor == "local":
        cpus = os.cpu_count() or 1
        return lambda pending: LocalPool(workers or min(max(pending, 1), cpus))
    if executor == "ray":
        ray = _optional("ray", "ray")
        return lambda pending: RayBackend(ray, retries)
    if isinstance(executor, types.ModuleType) and executor.__name__ == "ray":
        return lambda pending: RayBackend(executor, retries)
    kind = type(executor)
    if kind.__module__.split(".")[0] == "distributed" and kind.__name__ == "Client":
        _optional("distributed", "dask")
        return lambda pending: DaskBackend(executor)
    if isinstance(executor, cf.Executor):
        user = executor
        return lambda pending: ExecutorBackend(user, f"a {kind.__name__}")
    raise InvalidInputError(
        "executor must be None or 'local' (a local process pool), 'ray' or the ray module, "
        f"a dask.distributed.Client or a concurrent.futures.Executor; got {executor!r}"
    )


# ---------------------------------------------------------------------------------------------
# The sweep


def _label(trial: Trial) -> str:
    shown = [(k, v) for k, v in trial.overrides.items() if k not in ("task", "state")]
    settings = ", ".join(f"{k}={v!r}" for k, v in shown)
    return f"{trial.task} {trial.state} seed {trial.seed}" + (f" ({settings})" if settings else "")


def run_sweep(
    trials: list[Trial],
    out: Path,
    make_backend: Callable[[int], Backend],
    runner: Runner,
    retries: int,
    progress: bool,
) -> list[dict[str, Any]]:
    """Runs the trials of ``trials`` that have no ``results.json`` yet and returns the table."""
    root = out / TRIALS
    root.mkdir(parents=True, exist_ok=True)
    # One run per distinct trial (two grid points may merge to the same config).
    unique: dict[str, Trial] = {}
    for t in trials:
        unique.setdefault(t.name, t)
    done: dict[str, dict[str, Any]] = {}
    for name in unique:
        previous = load_done(root / name)
        if previous is not None:
            done[name] = previous["result"]
    pending = [t for name, t in unique.items() if name not in done]
    say = _reporter(progress)
    try:
        if pending:
            for t in pending:
                folder = root / t.name
                folder.mkdir(exist_ok=True)
                write_atomic(folder / "config.json", json.dumps(t.config, indent=2) + "\n")
            chosen = make_backend(len(pending))
            say(
                f"{len(unique)} trials ({len(done)} already complete), running {len(pending)} "
                f"on {chosen.description}"
            )
            _execute(chosen, runner, pending, root, retries, done, say)
        else:
            say(f"{len(unique)} trials, all already complete")
    finally:
        table = [record(t, done[t.name]) for t in trials if t.name in done]
        text = "".join(json.dumps(row, sort_keys=False) + "\n" for row in table)
        write_atomic(out / RESULTS, text)
    return table


def _reporter(progress: bool) -> Callable[[str], None]:
    def say(message: str) -> None:
        if progress:
            print(f"sweep: {message}", file=sys.stderr, flush=True)

    return say


def _execute(
    chosen: Backend,
    runner: Runner,
    pending: list[Trial],
    root: Path,
    retries: int,
    done: dict[str, dict[str, Any]],
    say: Callable[[str], None],
) -> None:
    total = len(done) + len(pending)
    attempts: dict[str, int] = {}
    queue = pending
    interrupted = False
    try:
        while queue:
            futures = {chosen.submit(runner, t): t for t in queue}
            queue = []
            died: list[tuple[Trial, BaseException]] = []
            error: BaseException | None = None
            try:
                for future in cf.as_completed(futures):
                    trial = futures[future]
                    if future.cancelled():
                        continue
                    exc = future.exception()
                    if exc is not None:
                        if chosen.is_worker_failure(exc):
                            died.append((trial, exc))
                        elif error is None:
                            # Queued trials are cancelled; those that finish anyway are
                            # recorded.
                            error = exc
                            _note(exc, f"in sweep trial {trial.name}: {_label(trial)}")
                            chosen.cancel(f for f in futures if not f.done())
                        continue
                    result, seconds = future.result()
                    _save(root / trial.name, trial, result, seconds)
                    done[trial.name] = result
                    say(
                        f"[{len(done)}/{total}] {_label(trial)}: success rate "
                        f"{result['success_rate']:.3f} ({seconds:.1f} s)"
                    )
            except BaseException:
                chosen.cancel(futures)
                raise
            if error is not None:
                raise error
            if died:
                names = ", ".join(t.name for t, _ in died)
                for t, _ in died:
                    attempts[t.name] = attempts.get(t.name, 0) + 1
                again = all(attempts[t.name] <= retries for t, _ in died)
                if again and chosen.restart():
                    say(f"a worker died ({died[0][1]!r}); rerunning {len(died)} trial(s): {names}")
                    queue = [t for t, _ in died]
                else:
                    raise WorkerError(
                        f"a worker died running {len(died)} trial(s), which are not recorded "
                        f"(rerun the sweep to resume): {names}"
                    ) from died[0][1]
    except KeyboardInterrupt:
        interrupted = True
        raise
    finally:
        chosen.close(interrupted)


def _note(exc: BaseException, note: str) -> None:
    add_note = getattr(exc, "add_note", None)
    if add_note is not None:
        add_note(note)


def _save(folder: Path, trial: Trial, result: dict[str, Any], seconds: float) -> None:
    done = {
        "task": trial.task,
        "state": trial.state,
        "seed": trial.seed,
        "overrides": trial.overrides,
        "seconds": seconds,
        "result": result,
    }
    write_atomic(folder / "results.json", json.dumps(done, indent=2) + "\n")

"""Sweeps over a grid × seeds: the table and its files, resuming, the same results on a local
pool, threads, Ray and Dask, bad input, and workers that die."""

from __future__ import annotations

import concurrent.futures as cf
import json
import os
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

import cvasoccer
import cvasoccer.experiments as ex

ROOT = Path(__file__).resolve().parents[2]
GRID = {"learn.eval_trials": [6, 10]}
SEEDS = [1, 2]
CRASH_DIR = "CVASOCCER_TEST_CRASH_DIR"
Config = dict[str, Any]
#: The small sweep's table on the local pool, and its results.jsonl.
Reference = tuple[list[Config], bytes]


def tiny() -> ex.RunConfig:
    return {
        "explore": {"episodes": 12},
        "search": {"max_lag": 3},
        "learn": {
            "episodes": 20,
            "quantizer": {"KMeans": {"k": 8, "max_iter": 5, "leading_dims": None}},
        },
    }


def small_sweep(out: Path, **kwargs: Any) -> list[Config]:
    return ex.sweep(
        GRID, SEEDS, out, task="shoot", state="cva", config=tiny(), progress=False, **kwargs
    )


def results_files(out: Path) -> list[Path]:
    return sorted((out / "trials").glob("*/results.json"))


def crash_once(task: ex.Task, state: ex.State, seed: int, config: ex.RunConfig) -> ex.RunResult:
    """A runner whose process dies the first time it meets seed 2 with 10 evaluation trials
    (a marker file in $CVASOCCER_TEST_CRASH_DIR remembers)."""
    marker = Path(os.environ[CRASH_DIR]) / "crashed"
    if seed == 2 and config["learn"]["eval_trials"] == 10 and not marker.exists():
        marker.touch()
        os._exit(1)
    return ex.run(task, state, seed, config)


@pytest.fixture(scope="module")
def reference(tmp_path_factory: pytest.TempPathFactory) -> Reference:
    """The small sweep on the default local pool, two processes."""
    out = tmp_path_factory.mktemp("local")
    rows = small_sweep(out, max_workers=2)
    return rows, (out / "results.jsonl").read_bytes()


@pytest.fixture(scope="module")
def ray() -> Iterator[Any]:
    ray = pytest.importorskip("ray")
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield ray
    ray.shutdown()


def test_local_pool_writes_the_table_and_each_trial(reference: Reference, tmp_path: Path) -> None:
    rows, jsonl = reference
    # Grid order: points outer, seeds inner; the values are the run's own.
    assert [(r["learn.eval_trials"], r["seed"]) for r in rows] == [(6, 1), (6, 2), (10, 1), (10, 2)]
    assert all(r["task"] == "shoot" and r["state"] == "cva" and r["episodes"] == 20 for r in rows)
    for r in rows:
        assert sum(r["outcomes"].values()) == r["learn.eval_trials"]
        assert r["outcomes"]["success"] / r["learn.eval_trials"] == r["success_rate"]
    # The seeds differ, so equal tables elsewhere are not equal by accident.
    assert len({r["success_rate"] for r in rows}) > 1
    cfg = tiny()
    cfg["learn"]["eval_trials"] = 10
    direct = ex.run("shoot", "cva", seed=2, config=cfg)
    assert rows[3]["success_rate"] == direct["success_rate"]
    assert rows[3]["models"] == direct["models"] and rows[3]["outcomes"] == direct["outcomes"]
    assert [json.loads(line) for line in jsonl.decode().splitlines()] == rows
    # The trial's folder: the full config, and the whole result.
    out = tmp_path / "again"
    with cf.ThreadPoolExecutor(2) as threads:
        small_sweep(out, executor=threads)
    assert (out / "results.jsonl").read_bytes() == jsonl
    folder = out / "trials" / rows[3]["trial"]
    saved = json.loads((folder / "config.json").read_text())
    assert saved == ex.with_episodes(cfg, 20) and saved["learn"]["eval_trials"] == 10
    done = json.loads((folder / "results.json").read_text())
    assert done["result"] == direct and done["seed"] == 2
    assert done["overrides"] == {"learn.eval_trials": 10}
    assert not list(out.rglob("*.tmp"))


def test_resume_runs_only_the_trials_without_results(tmp_path: Path) -> None:
    calls: list[int] = []

    def counting(task: ex.Task, state: ex.State, seed: int, config: ex.RunConfig) -> ex.RunResult:
        calls.append(seed)
        return ex.run(task, state, seed, config)

    with cf.ThreadPoolExecutor(2) as pool:
        first = small_sweep(tmp_path, executor=pool, runner=counting)
        assert len(calls) == 4
        stamps = {p: p.stat().st_mtime_ns for p in results_files(tmp_path)}
        assert len(stamps) == 4
        # Everything complete: nothing runs, nothing is rewritten.
        assert small_sweep(tmp_path, executor=pool, runner=counting) == first
        assert len(calls) == 4
        assert {p: p.stat().st_mtime_ns for p in results_files(tmp_path)} == stamps
        # A trial with its config but no results did not finish: it alone runs again.
        unfinished = tmp_path / "trials" / first[1]["trial"]
        (unfinished / "results.json").unlink()
        assert small_sweep(tmp_path, executor=pool, runner=counting) == first
        assert calls == [*calls[:4], 2]
        # A larger grid reuses the trials it shares with the first.
        grid = {"learn.eval_trials": [6, 10, 12]}
        rows = ex.sweep(
            grid, SEEDS, tmp_path, config=tiny(), executor=pool, runner=counting, progress=False
        )
        assert rows[:4] == first and len(rows) == 6 and len(calls) == 7


def test_grid_forms_and_special_keys(tmp_path: Path) -> None:
    calls: list[tuple[str, str, int, int]] = []

    def fake(task: ex.Task, state: ex.State, seed: int, config: ex.RunConfig) -> Config:
        calls.append((task, state, seed, config["learn"]["episodes"]))
        episodes = config["learn"]["episodes"]
        return {"success_rate": seed / 10, "train": {"episodes": episodes, "kept": 0}}

    grid = [{"state": "current", "episodes": 40}, {"task": "pass", "learn.q.sarsa": False}]
    with cf.ThreadPoolExecutor(1) as pool:
        rows = ex.sweep(
            grid, [3, 4], tmp_path, config=tiny(), executor=pool, runner=fake, progress=False
        )
    assert sorted(calls) == [
        ("pass", "cva", 3, 20),
        ("pass", "cva", 4, 20),
        ("shoot", "current", 3, 40),
        ("shoot", "current", 4, 40),
    ]
    assert [(r["task"], r["state"], r["seed"], r["success_rate"]) for r in rows] == [
        ("shoot", "current", 3, 0.3),
        ("shoot", "current", 4, 0.4),
        ("pass", "cva", 3, 0.3),
        ("pass", "cva", 4, 0.4),
    ]
    # "episodes" scales the schedules as with_episodes does.
    folder = tmp_path / "trials" / rows[0]["trial"]
    assert json.loads((folder / "config.json").read_text()) == ex.with_episodes(tiny(), 40)
    assert rows[2]["learn.q.sarsa"] is False and "learn.q.sarsa" not in rows[0]


def test_ray_and_dask_give_the_local_pool_results(
    reference: Reference, ray: Any, tmp_path: Path
) -> None:
    rows, jsonl = reference
    assert small_sweep(tmp_path / "ray", executor=ray) == rows
    assert (tmp_path / "ray" / "results.jsonl").read_bytes() == jsonl
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster, distributed.Client(cluster) as client:
        assert small_sweep(tmp_path / "dask", executor=client) == rows
    assert (tmp_path / "dask" / "results.jsonl").read_bytes() == jsonl


def test_a_ray_worker_that_dies_is_retried_or_reported(
    reference: Reference, ray: Any, tmp_path: Path
) -> None:
    rows, jsonl = reference
    marker = tmp_path / "crashed"

    def crash_first(task: ex.Task, state: ex.State, seed: int, config: ex.RunConfig) -> ex.RunResult:
        if seed == 2 and config["learn"]["eval_trials"] == 10 and not marker.exists():
            marker.touch()
            os._exit(1)
        return ex.run(task, state, seed, config)

    # Retried by Ray: the same table as the local pool's. ("ray" joins the running instance
    # and leaves it running.)
    assert small_sweep(tmp_path / "retried", executor="ray", runner=crash_first) == rows
    assert marker.exists() and ray.is_initialized()
    assert (tmp_path / "retried" / "results.jsonl").read_bytes() == jsonl
    # No retries: a clear error, and the dead trial is not recorded as complete.
    marker.unlink()
    out = tmp_path / "reported"
    with pytest.raises(cvasoccer.WorkerError, match=rows[3]["trial"]):
        small_sweep(out, executor=ray, runner=crash_first, retries=0)
    assert marker.exists()
    dead = out / "trials" / rows[3]["trial"]
    assert (dead / "config.json").exists() and not (dead / "results.json").exists()
    table = [json.loads(line) for line in (out / "results.jsonl").read_text().splitlines()]
    assert table == rows[:3] and len(results_files(out)) == 3


def test_a_local_worker_that_dies_is_rerun(
    reference: Reference, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # The pool's fresh processes import this module to find the runner.
    monkeypatch.syspath_prepend(str(ROOT))
    monkeypatch.setenv(CRASH_DIR, str(tmp_path))
    rows, _ = reference
    assert small_sweep(tmp_path / "out", max_workers=2, runner=crash_once) == rows
    assert (tmp_path / "crashed").exists()
    (tmp_path / "crashed").unlink()
    out = tmp_path / "reported"
    with pytest.raises(cvasoccer.WorkerError, match="not recorded"):
        small_sweep(out, max_workers=2, runner=crash_once, retries=0)
    assert not (out / "trials" / rows[3]["trial"] / "results.json").exists()
    assert len(results_files(out)) == len((out / "results.jsonl").read_text().splitlines()) < 4


def test_a_trial_that_raises_stops_the_sweep_with_its_error(tmp_path: Path) -> None:
    def failing(task: ex.Task, state: ex.State, seed: int, config: ex.RunConfig) -> Config:
        if seed == 2:
            raise cvasoccer.NumericalError("singular")
        return {"success_rate": 0.5, "train": {}}

    fails = pytest.raises(cvasoccer.NumericalError, match="singular")
    with cf.ThreadPoolExecutor(1) as pool, fails as info:
        ex.sweep([{}], [1, 2, 3], tmp_path, executor=pool, runner=failing, progress=False)
    assert any("seed 2" in note for note in getattr(info.value, "__notes__", []))
    # Seed 1 finished before the error and is recorded; seed 3 was cancelled or finished.
    table = [json.loads(line) for line in (tmp_path / "results.jsonl").read_text().splitlines()]
    assert [r["seed"] for r in table] in ([1], [1, 3])
    assert len(results_files(tmp_path)) == len(table)


def test_bad_input_is_refused_before_anything_runs(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "out"
    with pytest.raises(cvasoccer.ConfigError, match="'learn.episodez'"):
        ex.sweep({"learn.episodez": [1, 2]}, SEEDS, out)
    with pytest.raises(cvasoccer.ConfigError, match="`explore.holds`"):
        ex.sweep([{"learn.eval_trials": 5}, {"explore": {"holds": [2, 8]}}], SEEDS, out)
    # A value a run refuses, found by the run's own checks.
    with pytest.raises(cvasoccer.ConfigError, match="learn.eval_trials"):
        ex.sweep({"learn.eval_trials": [5, 0]}, SEEDS, out)
    with pytest.raises(cvasoccer.ConfigError, match="config: invalid config: unknown setting `lern`"):
        ex.sweep({"learn.eval_trials": [5]}, SEEDS, out, config={"lern": {}})  # type: ignore[arg-type]
    empty: tuple[dict[str, list[int]], list[Config]] = ({}, [])
    for grid in empty:
        with pytest.raises(cvasoccer.InvalidInputError, match="grid is empty"):
            ex.sweep(grid, SEEDS, out)
    with pytest.raises(cvasoccer.InvalidInputError, match="has no values"):
        ex.sweep({"learn.eval_trials": []}, SEEDS, out)
    with pytest.raises(cvasoccer.InvalidInputError, match="list of values"):
        ex.sweep({"state": "cva"}, SEEDS, out)
    with pytest.raises(cvasoccer.InvalidInputError, match="seeds is empty"):
        ex.sweep(GRID, [], out)
    with pytest.raises(cvasoccer.InvalidInputError, match="given twice"):
        ex.sweep(GRID, [1, 1], out)
    with pytest.raises(cvasoccer.InvalidInputError, match="task"):
        ex.sweep({"task": ["dribble"]}, SEEDS, out)
    with pytest.raises(cvasoccer.InvalidInputError, match="episodes must be an integer"):
        ex.sweep({"episodes": [0]}, SEEDS, out)
    with pytest.raises(cvasoccer.InvalidInputError, match="executor must be"):
        ex.sweep(GRID, SEEDS, out, executor="slurm")
    with pytest.raises(cvasoccer.InvalidInputError, match="retries"):
        ex.sweep(GRID, SEEDS, out, retries=-1)
    with pytest.raises(cvasoccer.InvalidInputError, match="max_workers"):
        ex.sweep(GRID, SEEDS, out, max_workers=0)
    # An optional executor that is not installed names its extra.
    monkeypatch.setitem(sys.modules, "ray", None)
    with pytest.raises(ImportError, match=r"cvasoccer\[ray\]"):
        ex.sweep(GRID, SEEDS, out, executor="ray")
    assert not out.exists()

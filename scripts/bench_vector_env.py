"""Throughput of the vector environment against stepping the same tasks in Rust.

Four ways of stepping ``--envs`` copies of the shooting task (features observation, default
world and task settings, autoreset on the next step) with the same random actions (uniform in
0..7, a fresh one every step), in environment steps per second:

1. ``rollout``: ``TaskBatch.rollout``, all ``--steps`` batch steps in one native call, with no
   Python at all between steps: the Rust anchor;
2. ``TaskBatch.step``: the native batch stepped from a bare Python loop, one call per batch step;
3. ``SoccerVectorEnv``: the Gymnasium vector environment (input checks, seeds, infos) over the
   native batch;
4. ``SyncVectorEnv``: Gymnasium's ``SyncVectorEnv`` over ``SoccerEnv``, a Python loop over
   one native task per copy (what the vector environment replaces).

The runs interleave and the best of ``--repeats`` is kept for each. The tasks run on the rayon
pool (``RAYON_NUM_THREADS``; the results do not depend on it). Run on a release build:

    VIRTUAL_ENV=$PWD/.venv .venv/bin/maturin develop --release
    RAYON_NUM_THREADS=2 .venv/bin/python scripts/bench_vector_env.py
"""

from __future__ import annotations

import argparse
import json
import os
import time
from collections.abc import Callable

import numpy as np
import numpy.typing as npt
from gymnasium.vector import SyncVectorEnv

from cvasoccer.envs import SoccerEnv, SoccerVectorEnv
from cvasoccer.pipeline import native_batch

SEED_BOUND = 2**63 - 1


def bench_rollout(n: int, acts: npt.NDArray[np.int64], seeds: npt.NDArray[np.uint64]) -> Callable[[], float]:
    batch = native_batch(n, "shoot")

    def run() -> float:
        batch.reset(seeds[0])
        t0 = time.perf_counter()
        batch.rollout(acts, seeds)
        return time.perf_counter() - t0

    return run


def bench_batch_step(n: int, acts: npt.NDArray[np.int64], seeds: npt.NDArray[np.uint64]) -> Callable[[], float]:
    batch = native_batch(n, "shoot")

    def run() -> float:
        batch.reset(seeds[0])
        t0 = time.perf_counter()
        for a, s in zip(acts, seeds, strict=True):
            batch.step(a, s)
        return time.perf_counter() - t0

    return run


def bench_vector(n: int, acts: npt.NDArray[np.int64]) -> Callable[[], float]:
    envs = SoccerVectorEnv(n, "shoot")

    def run() -> float:
        envs.reset(seed=0)
        t0 = time.perf_counter()
        for a in acts:
            envs.step(a)
        return time.perf_counter() - t0

    return run


def bench_sync(n: int, acts: npt.NDArray[np.int64]) -> Callable[[], float]:
    envs = SyncVectorEnv([lambda: SoccerEnv("shoot") for _ in range(n)])

    def run() -> float:
        envs.reset(seed=0)
        t0 = time.perf_counter()
        for a in acts:
            envs.step(a)
        return time.perf_counter() - t0

    return run


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--envs", type=int, default=16, help="copies of the task")
    p.add_argument("--steps", type=int, default=300, help="batch steps per timed run")
    p.add_argument("--repeats", type=int, default=5, help="timed runs; the best is reported")
    p.add_argument("--no-sync", action="store_true", help="skip SyncVectorEnv (the slowest)")
    p.add_argument("--json", action="store_true", help="print one JSON line instead of text")
    args = p.parse_args()
    for name in ("envs", "steps", "repeats"):
        if getattr(args, name) < 1:
            p.error(f"--{name} must be >= 1")
    n, steps = args.envs, args.steps
    rng = np.random.default_rng(0)
    acts = rng.integers(0, 7, size=(steps, n)).astype(np.int64)
    seeds = rng.integers(0, SEED_BOUND, size=(steps, n)).astype(np.uint64)
    runs: dict[str, Callable[[], float]] = {
        "rollout": bench_rollout(n, acts, seeds),
        "batch_step": bench_batch_step(n, acts, seeds),
        "vector_env": bench_vector(n, acts),
    }
    if not args.no_sync:
        runs["sync_vector_env"] = bench_sync(n, acts)
    for run in runs.values():  # warm-up
        run()
    best = dict.fromkeys(runs, float("inf"))
    for _ in range(args.repeats):
        for name, run in runs.items():
            best[name] = min(best[name], run())
    rate = {name: n * steps / t for name, t in best.items()}
    threads = os.environ.get("RAYON_NUM_THREADS", f"all {os.cpu_count()} cores")
    if args.json:
        print(json.dumps({"envs": n, "steps": steps, "rayon_threads": threads, "steps_per_s": rate}))
        return
    labels = {
        "rollout": "TaskBatch.rollout (Rust, one call)",
        "batch_step": "TaskBatch.step from Python",
        "vector_env": "SoccerVectorEnv",
        "sync_vector_env": "SyncVectorEnv over SoccerEnv",
    }
    print(f"{n} shooting tasks, features, {steps} batch steps, rayon threads: {threads}")
    for name, r in rate.items():
        print(f"{labels[name]:36s} {r:10.0f} env steps/s  ({r / rate['rollout']:.2f}x Rust)")
    print(f"SoccerVectorEnv / Rust rollout = {rate['vector_env'] / rate['rollout']:.2f}  (target >= 0.8)")


if __name__ == "__main__":
    main()

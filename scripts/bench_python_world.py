"""Soccer steps per second from Python, with the features observation of both robots.

Measures (1) one world stepped from Python: ``Soccer.step`` followed by both robots'
``features`` at every step, (2) a ``SoccerBatch`` of ``--batch`` worlds stepped in one call
(the features of every world come back as one array), and (3) the passing task's
``StateTracker.push`` (the learner's CVA state vector) over recorded features. Both robots take random driving actions,
each held for 5-30 steps; every step renders both cameras and runs the vision.

Give ``--rust-steps-per-s`` (the same work measured from Rust, one world, one thread) to print
the ratios. Run on a release build of the extension:

    VIRTUAL_ENV=$PWD/.venv .venv/bin/maturin develop --release
    .venv/bin/python scripts/bench_python_world.py --rust-steps-per-s 6000
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
import numpy.typing as npt

import cvasoccer


def driving_actions(steps: int, worlds: int, seed: int) -> npt.NDArray[np.int64]:
    """steps × worlds × 2 action indices: random driving actions (never stop) held 5-30 steps."""
    rng = np.random.default_rng(seed)
    out = np.empty((steps, worlds, 2), dtype=np.int64)
    current = rng.integers(1, 7, size=(worlds, 2))
    left = rng.integers(5, 31, size=(worlds, 2))
    for t in range(steps):
        expired = left == 0
        current[expired] = rng.integers(1, 7, size=int(expired.sum()))
        left[expired] = rng.integers(5, 31, size=int(expired.sum()))
        left -= 1
        out[t] = current
    return out


def bench_single(steps: int, repeats: int) -> float:
    """Best steps/s of one Soccer: step + both robots' features."""
    acts = driving_actions(steps, 1, 0)[:, 0, :].tolist()
    world = cvasoccer.Soccer(seed=0)
    best = 0.0
    for _ in range(repeats):
        world.reset(0)
        t0 = time.perf_counter()
        for a, b in acts:
            world.step(a, b)
            world.features(0)
            world.features(1)
        best = max(best, steps / (time.perf_counter() - t0))
    return best


def bench_batch(n: int, steps: int, repeats: int) -> float:
    """Best world steps/s of a SoccerBatch of n worlds (n world steps per call)."""
    acts = driving_actions(steps, n, 1)
    batch = cvasoccer.SoccerBatch(n, seed=0)
    best = 0.0
    for _ in range(repeats):
        batch.reset(0)
        t0 = time.perf_counter()
        for t in range(steps):
            batch.step(acts[t])
        best = max(best, n * steps / (time.perf_counter() - t0))
    return best


def bench_tracker(steps: int, repeats: int) -> float:
    """Best pushes/s of a passing-task StateTracker (CVA states of the ball and the receiver,
    coasting on) over recorded features of random play."""
    from cvasoccer.envs import ACTION_INPUTS, OBJECTS, SoccerEnv, StateTracker, explore, identify_objects

    models = identify_objects(explore("pass", episodes=10, seed=0), max_lag=5)
    env = SoccerEnv("pass")
    rng = np.random.default_rng(0)
    frames, inputs = [], []
    f, _ = env.reset(seed=0)
    a = 0
    for t in range(steps):
        frames.append(f)
        inputs.append(ACTION_INPUTS[a])
        a = int(rng.integers(0, 7))
        f, _, terminated, truncated, _ = env.step(a)
        if terminated or truncated:
            f, _ = env.reset(seed=t)
            a = 0
    best = 0.0
    for _ in range(repeats):
        tracker = StateTracker(OBJECTS["pass"], models)
        t0 = time.perf_counter()
        for u, x in zip(inputs, frames, strict=True):
            tracker.push(u, x)
        best = max(best, steps / (time.perf_counter() - t0))
    return best


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--steps", type=int, default=3000, help="steps per timed run (single world)")
    p.add_argument("--batch", type=int, default=64, help="worlds in the batch")
    p.add_argument("--batch-steps", type=int, default=100, help="batch steps per timed run")
    p.add_argument("--repeats", type=int, default=5, help="timed runs; the best is reported")
    p.add_argument("--rust-steps-per-s", type=float, default=None, help="the Rust figure")
    p.add_argument("--json", action="store_true", help="print one JSON line instead of text")
    args = p.parse_args()
    for name in ("steps", "batch", "batch_steps", "repeats"):
        if getattr(args, name) < 1:
            p.error(f"--{name.replace('_', '-')} must be >= 1")

    bench_single(200, 1)  # warm-up
    single = bench_single(args.steps, args.repeats)
    batched = bench_batch(args.batch, args.batch_steps, args.repeats)
    tracked = bench_tracker(args.steps, args.repeats)
    rust = args.rust_steps_per_s
    if args.json:
        print(
            json.dumps(
                {
                    "single_steps_per_s": single,
                    "batch": args.batch,
                    "batch_steps_per_s": batched,
                    "rust_steps_per_s": rust,
                    "tracker_pushes_per_s": tracked,
                }
            )
        )
        return
    print(f"single world (step + features of both robots): {single:10.0f} steps/s")
    print(f"SoccerBatch of {args.batch:3d} worlds:                 {batched:10.0f} steps/s")
    print(f"StateTracker.push (passing, CVA):              {tracked:10.0f} pushes/s")
    if rust is not None:
        print(f"Rust, one world:                               {rust:10.0f} steps/s")
        print(f"Rust / single  = {rust / single:.2f}x")
        print(f"Rust / batched = {rust / batched:.2f}x  (target <= 1.5x)")


if __name__ == "__main__":
    main()

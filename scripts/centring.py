#!/usr/bin/env python3
"""Which offsets ``identify``'s ``centre`` options remove, and what each costs in prediction.

Systems come from ``bench_sippy.py``'s generator (zero-mean, known order). Part one: the
script's 7 systems and 20 random ones from each of ``--zero-seeds`` (default 7 8 9 10), as
generated. Part two: 20 random systems from ``--offset-seed`` (default 11), in turn given an
output bias of 0.3 standard deviations on about half the outputs, inputs shifted by 1 (the
outputs following through the system's static gain), or nothing. Each record is identified with
``centre="never"``, ``"always"`` and ``"auto"``; the table shows the chosen order and the
held-out one-step Δ log det against the true predictor (on data carrying the same offsets).

Usage:

    .venv/bin/python scripts/centring.py [--zero-seeds 7 8 9 10] [--offset-seed 11]
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from typing import Literal

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("RAYON_NUM_THREADS", "1")

import numpy as np  # noqa: E402

import cvasoccer  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bench_sippy as bs  # noqa: E402

Array = np.ndarray
CENTRES: tuple[Literal["never", "always", "auto"], ...] = ("never", "always", "auto")
VALIDATION = 20_000


def deltas(
    system: bs.System,
    record: tuple[Array, Array],
    validation: tuple[Array, Array],
    u_shift: float = 0.0,
    y_offset: Array | None = None,
) -> dict[str, tuple[int, float]]:
    """(order, held-out Δ log det) of each centring. The records carry `u_shift` on every input
    and `y_offset` on the outputs; the true predictor runs on the records without them and adds
    the output offset back."""
    (u, y), (uv, yv) = record, validation
    off = np.zeros(y.shape[1]) if y_offset is None else y_offset
    s = system
    truth = bs.one_step_predictions(s.a, s.b, s.c, s.d, s.k, uv - u_shift, yv - off) + off
    true_ld = bs.error_log_det(yv, truth)
    out: dict[str, tuple[int, float]] = {}
    for centre in CENTRES:
        model = cvasoccer.identify(u, y, centre=centre)
        pred = np.asarray(model.predict(uv, yv, steps=1), dtype=np.float64)
        out[centre] = (model.order, bs.error_log_det(yv, pred) - true_ld)
    return out


def row(label: str, case: bs.Case, res: dict[str, tuple[int, float]]) -> str:
    cells = "  ".join(f"{res[c][0]:>2} {res[c][1]:+.4f}" for c in CENTRES)
    return f"{label:<8} ({case.n}, {case.q:>2}, {case.samples:>5})  {cells}"


def summary(name: str, rows: list[tuple[bs.Case, dict[str, tuple[int, float]]]]) -> str:
    parts = []
    for c in CENTRES:
        orders = sum(r[c][0] == case.n for case, r in rows)
        mean = float(np.mean([r[c][1] for _, r in rows]))
        parts.append(f"{c}: order {orders}/{len(rows)}, mean Δ {mean:+.4f}")
    best = sum(
        r["auto"][1] <= min(r["never"][1], r["always"][1]) + 1e-9 for _, r in rows
    )
    return f"{name}: " + "; ".join(parts) + f"; auto the best of the three on {best}/{len(rows)}"


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--zero-seeds", type=int, nargs="*", default=[7, 8, 9, 10])
    p.add_argument("--offset-seed", type=int, default=11)
    args = p.parse_args(argv)
    header = f"{'setting':<8} {'(n, q, N)':<15}  " + "  ".join(f"{c:>10}" for c in CENTRES)
    print(header)
    zero: list[tuple[bs.Case, dict[str, tuple[int, float]]]] = []
    for seed in args.zero_seeds:
        cases = (list(bs.DEFAULT_CASES) if seed == 7 else []) + bs.random_cases(20, seed)
        for case in cases:
            rng = np.random.default_rng(case.seed)
            system = bs.random_system(case.n, case.q, bs.INPUTS, rng)
            u, y = bs.record(system, case.samples, rng)
            uv, yv = bs.record(system, VALIDATION, rng)
            res = deltas(system, (u, y), (uv, yv))
            zero.append((case, res))
            print(row(f"zero/{seed}", case, res), flush=True)
    shifted: dict[str, list[tuple[bs.Case, dict[str, tuple[int, float]]]]] = {}
    for i, case in enumerate(bs.random_cases(20, args.offset_seed)):
        rng = np.random.default_rng(case.seed)
        system = bs.random_system(case.n, case.q, bs.INPUTS, rng)
        u, y = bs.record(system, case.samples, rng)
        uv, yv = bs.record(system, VALIDATION, rng)
        kind = ("bias", "input", "none")[i % 3]
        u_shift, y_offset = 0.0, np.zeros(case.q)
        if kind == "bias":
            half = case.q // 2 + 1
            y_offset[:half] = 0.3 * y.std(axis=0)[:half]
        elif kind == "input":
            # Every input shifted by 1; the outputs follow through the static gain.
            s = system
            gain = s.c @ np.linalg.solve(np.eye(case.n) - s.a, s.b) + s.d
            u_shift, y_offset = 1.0, gain @ np.ones(bs.INPUTS)
        res = deltas(
            system,
            (u + u_shift, y + y_offset),
            (uv + u_shift, yv + y_offset),
            u_shift,
            y_offset,
        )
        shifted.setdefault(kind, []).append((case, res))
        print(row(kind, case, res), flush=True)
    print(summary("zero-mean", zero))
    for kind, rows in shifted.items():
        print(summary(kind, rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

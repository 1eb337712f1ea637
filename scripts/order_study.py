#!/usr/bin/env python3
"""How `cvasoccer.identify` chooses the order and the past, measured on random known-order systems.

The systems, inputs and held-out records are `bench_sippy.py`'s (`--random` cases of its seeds), so
no SIPPY is needed. Two tables:

1. **Order penalties.** The default order rule minimises N_eff·ln|R̂_n| + λ(n)·c over the orders
   of the refitted model, with c = 2 ln ln N_eff (Hannan–Quinn). The identification's
   `order_criterion` gives N_eff·ln|R̂_n| back (N_eff = N − p − f + 1), so every other penalty
   per parameter c is scored on the same fits: how often each takes the true order, and the
   cases it misses.
2. **Past length.** The order is chosen on the refit at the VARX order p̂ of smallest AIC
   (k = 1, `identify(..., short_record=0)`). Each multiplier k refits the model at that order
   with p = ⌈k·p̂⌉ within the search's cap and p̂'s horizon (`identify(..., past_factor=k,
   short_record=0)`), and the default (`identify(u, y)`: k = 1.5 on records of at most
   `short_record` = 5000 samples, 1 above) is scored too: the held-out one-step Δ log det
   against the true predictor (as `bench_sippy.py` does), per record length, with the time of
   the identification call relative to k = 1's on the same cases (one thread).

Usage:

    .venv/bin/python scripts/order_study.py [--seeds 1001-1015] [--per-seed 20]
        [--multipliers 1.25,1.5,1.75,2] [--json FILE]
"""

from __future__ import annotations

import os

os.environ["OPENBLAS_NUM_THREADS"] = "1"
os.environ["OMP_NUM_THREADS"] = "1"
os.environ["RAYON_NUM_THREADS"] = "1"

import argparse  # noqa: E402
import dataclasses  # noqa: E402
import functools  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from collections.abc import Callable, Sequence  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_sippy as bs  # noqa: E402

import cvasoccer  # noqa: E402



def hannan_quinn(n: float) -> float:
    """The default `innovation_criterion`'s price of one parameter (0 below e windows)."""
    return 2.0 * max(math.log(math.log(n)), 0.0) if n > 1.0 else 0.0


DEFAULT_PENALTY = hannan_quinn

#: The past table's key of `identify`'s defaults (the short-record rule on).
DEFAULT = "default"

PENALTIES: dict[str, Callable[[float], float]] = {
    "Hannan-Quinn (default)": hannan_quinn,
    "BIC": math.log,
    "0.8 BIC": lambda n: 0.8 * math.log(n),
    "0.6 BIC": lambda n: 0.6 * math.log(n),
    "AIC": lambda n: 2.0,
}


@dataclasses.dataclass
class Result:
    n: int
    q: int
    samples: int
    seed: int
    past: int
    horizon: int
    order: int
    fit: list[float]  # N_eff ln|R̂_n|, n = 1, 2, ...
    n_eff: int
    kept: tuple[int, int]  # (inputs, outputs) kept after dropping constant channels
    log_det_r: float  # ln|R̂| of the chosen order
    delta: dict[str, float]  # multiplier -> held-out Δ log det
    ms: dict[str, float]  # multiplier -> identification time
    order_at: dict[str, int]  # multiplier -> chosen order
    past_at: dict[str, int]  # multiplier -> the refit's past p


def params(n: int, q: int, m: int) -> int:
    """Larimore's count λ(n), the default `param_count`."""
    return n * (2 * q + m) + q * m + q * (q + 1) // 2


def timed(fn: Callable[[], cvasoccer.Model]) -> tuple[cvasoccer.Model, float]:
    times = []
    model = fn()
    for _ in range(3):
        t0 = time.perf_counter()
        model = fn()
        times.append(time.perf_counter() - t0)
    return model, 1e3 * statistics.median(times)


def held_out(
    case: bs.Case, val_samples: int
) -> tuple[bs.Array, bs.Array, Callable[[cvasoccer.Model], float]]:
    """`case`'s identification record (u, y), as `bench_sippy.py` draws it, and the held-out Δ
    log det of a model: on `val_samples` fresh rows, against the true predictor."""
    rng = np.random.default_rng(case.seed)
    s = bs.random_system(case.n, case.q, bs.INPUTS, rng)
    u, y = bs.record(s, case.samples, rng)
    u_val, y_val = bs.record(s, val_samples, rng)
    true = bs.error_log_det(y_val, bs.one_step_predictions(s.a, s.b, s.c, s.d, s.k, u_val, y_val))

    def delta(model: cvasoccer.Model) -> float:
        yhat = np.asarray(model.predict(u_val, y_val, steps=1), dtype=np.float64)
        return bs.error_log_det(y_val, yhat) - true

    return u, y, delta


def run_case(case: bs.Case, multipliers: Sequence[float], val_samples: int) -> Result:
    u, y, delta = held_out(case, val_samples)
    # p̂'s own fit, on which the order is chosen: its N_eff and log|R̂| are the criterion's.
    model, ms = timed(lambda: cvasoccer.identify(u, y, short_record=0))
    m = model.n_inputs - len(model.dropped_inputs)
    q = model.n_outputs - len(model.dropped_outputs)
    n_eff = case.samples - model.lag - model.horizon + 1
    crit = np.asarray(model.order_criterion, dtype=np.float64)
    fit = [
        float(c) - params(k, q, m) * DEFAULT_PENALTY(n_eff) for k, c in enumerate(crit, start=1)
    ]
    out = Result(
        case.n, case.q, case.samples, case.seed, model.lag, model.horizon, model.order, fit,
        n_eff, (m, q), model.log_det_r, {"1": delta(model)}, {"1": ms}, {"1": model.order},
        {"1": model.lag},
    )
    fits = {f"{k:g}": functools.partial(cvasoccer.identify, u, y, past_factor=k, short_record=0)
            for k in multipliers}
    fits[DEFAULT] = functools.partial(cvasoccer.identify, u, y)
    for key, fit in fits.items():
        refit, ms_k = timed(fit)
        out.delta[key], out.ms[key], out.order_at[key] = delta(refit), ms_k, refit.order
        out.past_at[key] = refit.lag
    return out


def pick(r: Result, penalty: Callable[[float], float]) -> int:
    m, q = r.kept
    values = [f + params(k, q, m) * penalty(r.n_eff) for k, f in enumerate(r.fit, start=1)]
    return int(np.argmin(values)) + 1


def report(results: Sequence[Result], multipliers: Sequence[float]) -> str:
    lines = [f"{len(results)} systems", "", "Order penalties (c per parameter):", ""]
    lines.append("| penalty | right order | misses (n, q, N → chosen) |")
    lines.append("|---|---|---|")
    for name, pen in PENALTIES.items():
        misses = [(r.n, r.q, r.samples, pick(r, pen)) for r in results if pick(r, pen) != r.n]
        shown = ", ".join(f"({n}, {q}, {s} → {c})" for n, q, s, c in misses[:8])
        more = f" and {len(misses) - 8} more" if len(misses) > 8 else ""
        lines.append(f"| {name} | {len(results) - len(misses)}/{len(results)} | {shown}{more} |")
    lines += [
        "",
        "The default's misses, each order's gain N_eff·(ln|R̂_n| − ln|R̂_(n−1)|) around the"
        " true n, and BIC's misses:",
    ]
    for r in results:
        if r.order != r.n or pick(r, math.log) != r.n:
            gains = np.diff(r.fit)
            at = ", ".join(
                f"n={k + 2}: {gains[k]:.1f}" for k in range(max(0, r.n - 3), min(len(gains), r.n + 1))
            )
            price = (2 * r.kept[1] + r.kept[0]) * np.array([DEFAULT_PENALTY(r.n_eff), math.log(r.n_eff)])
            lines.append(
                f"- ({r.n}, {r.q}, {r.samples}), p = {r.past}: {at}; price per order HQ"
                f" {price[0]:.1f}, BIC {price[1]:.1f}; chosen HQ {r.order}, BIC {pick(r, math.log)}"
            )
    keys = ["1"] + [f"{k:g}" for k in multipliers] + [DEFAULT]
    lines += [
        "",
        "Past length p = ⌈k·p̂⌉, the order chosen at p̂ (default: k = 1.5 up to N = 5000, 1"
        " above), held-out Δ log det:",
        "",
    ]
    lines.append("| k | right order | mean Δ | vs k = 1 | cases > 0.01 better / worse | time vs k = 1 |")
    lines.append("|---|---|---|---|---|---|")
    base = np.array([r.delta["1"] for r in results])
    base_ms = sum(r.ms["1"] for r in results)
    for key in keys:
        d = np.array([r.delta[key] for r in results])
        right = sum(r.order_at[key] == r.n for r in results)
        diff = d - base
        ratio = sum(r.ms[key] for r in results) / base_ms
        lines.append(
            f"| {key} | {right}/{len(results)} | {d.mean():.4f} | {diff.mean():+.4f} | "
            f"{int((diff < -0.01).sum())} / {int((diff > 0.01).sum())} | {ratio:.2f}× |"
        )
    lines += ["", "Mean Δ against k = 1, per record length:", ""]
    sizes = sorted({r.samples for r in results})
    lines.append("| k | " + " | ".join(f"N = {s} ({sum(r.samples == s for r in results)})" for s in sizes) + " |")
    lines.append("|---|" + "---|" * len(sizes))
    for key in keys[1:]:
        cells = [
            f"{np.mean([r.delta[key] - r.delta['1'] for r in results if r.samples == s]):+.4f}"
            for s in sizes
        ]
        lines.append(f"| {key} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def seed_range(text: str) -> list[int]:
    lo, _, hi = text.partition("-")
    first, last = int(lo), int(hi or lo)
    if last < first:
        raise argparse.ArgumentTypeError(f"empty seed range {text!r}")
    return list(range(first, last + 1))


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=seed_range, default=seed_range("1001-1015"))
    ap.add_argument("--per-seed", type=int, default=20)
    ap.add_argument("--multipliers", default="1.25,1.5,1.75,2")
    ap.add_argument("--val-samples", type=int, default=20_000)
    ap.add_argument("--json", type=Path)
    args = ap.parse_args(argv)
    multipliers = [float(k) for k in args.multipliers.split(",") if k]
    if args.per_seed < 1 or any(not 1.0 <= k <= 10.0 for k in multipliers):
        ap.error("--per-seed must be positive and every multiplier in [1, 10] (past_factor)")
    results = []
    for seed in args.seeds:
        for case in bs.random_cases(args.per_seed, seed):
            results.append(run_case(case, multipliers, args.val_samples))
        print(f"  seed {seed} done", file=sys.stderr, flush=True)
    print(report(results, multipliers))
    if args.json:
        args.json.write_text(json.dumps([dataclasses.asdict(r) for r in results]))
    return 0


if __name__ == "__main__":
    sys.exit(main())

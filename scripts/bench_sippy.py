#!/usr/bin/env python3
"""cvasoccer.identify against SIPPY's CVA, side by side, on known-order systems.

Each case draws a stable order-n system in innovation form

    x(t+1) = A x + B u + K e,    y = C x + D u + e,    e ~ N(0, R) white,

with m = 2 piecewise-constant inputs in {-1, 0, 1}, records N samples for identification and an
independent validation record (``--val-samples``, default 20,000) after a 200-step burn-in, and
identifies it twice in the same run, single-threaded: ``cvasoccer.identify(u, y)`` at its
defaults, and SIPPY's ``system_identification(y.T, u.T, "CVA", IC="AIC", SS_orders=[1, 10],
SS_f=20)``. Both models and the true predictor (the generating A, B, C, D, K) give one-step
predictions of the validation record; Δ log det is the log-determinant of a method's one-step
error covariance minus the true predictor's, over the same rows t ≥ 100 (the second moment of
the errors, so a bias counts against a method). Times are medians of the identification call
alone (``--repeat`` calls for cvasoccer, ``--sippy-repeat`` for SIPPY).

This is a report: it exits 0 whatever the numbers say, unless ``--check`` is given, which exits
1 when cvasoccer misses the true order on any case, fails on any case, or has a Δ log det more
than 0.01 above SIPPY's on any case. It exits 2 when SIPPY is not installed.

Usage:

    .venv/bin/pip install sippy-unipi          # the PyPI package `sippy` is an unrelated one
    .venv/bin/python scripts/bench_sippy.py [--repeat 5] [--sippy-repeat 1]
        [--random K --seed S] [--val-samples 20000] [--json FILE] [--check]
"""

from __future__ import annotations

import os

os.environ["OPENBLAS_NUM_THREADS"] = "1"
os.environ["OMP_NUM_THREADS"] = "1"
os.environ["MKL_NUM_THREADS"] = "1"
os.environ["RAYON_NUM_THREADS"] = "1"

import argparse  # noqa: E402
import contextlib  # noqa: E402
import dataclasses  # noqa: E402
import importlib  # noqa: E402
import io  # noqa: E402
import json  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from collections.abc import Callable, Sequence  # noqa: E402
from typing import Any, TypeVar  # noqa: E402

import numpy as np  # noqa: E402
import numpy.typing as npt  # noqa: E402

import cvasoccer  # noqa: E402

Array = npt.NDArray[np.float64]
T = TypeVar("T")

INPUTS = 2
BURN_IN = 200
SKIP = 100  # validation rows t < SKIP are left out for every method
TOLERANCE = 0.01  # cvasoccer "not worse" when its Δ log det ≤ SIPPY's + TOLERANCE
RADIUS_AK_MAX = 0.97  # spectral radius bound on A - K C
SIPPY_ORDERS = [1, 10]
SIPPY_HORIZON = 20
RANDOM_ORDERS = (2, 8)
RANDOM_OUTPUTS = (4, 11)
RANDOM_SAMPLES = (1000, 2000, 5000, 10_000, 20_000)
SIPPY_MISSING = (
    "bench_sippy: SIPPY is not installed in this environment ({python}).\n"
    "Install it with\n\n    {python} -m pip install sippy-unipi\n\n"
    "(the PyPI package `sippy` is an unrelated one; the import name is `sippy_unipi`)."
)


@dataclasses.dataclass(frozen=True)
class Case:
    """One benchmark case: true order n, q outputs, N identification samples, its seed."""

    n: int
    q: int
    samples: int
    seed: int


DEFAULT_CASES = (
    Case(2, 4, 5000, seed=101),
    Case(3, 6, 10_000, seed=102),
    Case(4, 11, 10_000, seed=103),
    Case(5, 8, 20_000, seed=104),
    Case(6, 11, 5000, seed=105),
    Case(8, 10, 20_000, seed=106),
    Case(6, 6, 1000, seed=107),
)


@dataclasses.dataclass(frozen=True)
class System:
    """An innovation-form system x(t+1) = A x + B u + K e, y = C x + D u + e, cov(e) = R."""

    a: Array
    b: Array
    c: Array
    d: Array
    k: Array
    r: Array


@dataclasses.dataclass(frozen=True)
class Outcome:
    """One method on one case; fields it did not get to are None, and ``error`` says why."""

    order: int | None
    delta_log_det: float | None
    ms: float | None
    error: str | None


@dataclasses.dataclass(frozen=True)
class Row:
    """One case: both methods, the true predictor's log det and the time ratio SIPPY/cvasoccer."""

    n: int
    q: int
    samples: int
    seed: int
    true_log_det: float
    cvasoccer: Outcome
    sippy: Outcome
    ratio: float | None


@dataclasses.dataclass(frozen=True)
class Summary:
    cases: int
    cvasoccer_right_order: int
    sippy_right_order: int
    cvasoccer_not_worse: int
    cvasoccer_errors: int
    sippy_errors: int
    min_ratio: float | None
    median_ratio: float | None

    @property
    def passed(self) -> bool:
        """What ``--check`` asks: the right order and Δ ≤ SIPPY's + TOLERANCE on every case."""
        return self.cvasoccer_right_order == self.cases and self.cvasoccer_not_worse == self.cases


# System generator ---------------------------------------------------------------------------


def spectral_radius(a: Array) -> float:
    return float(np.max(np.abs(np.linalg.eigvals(a))))


def random_state_matrix(n: int, rng: np.random.Generator) -> Array:
    """T Λ T⁻¹ with Λ real block-diagonal: complex pairs and real poles of radius 0.5-0.95."""
    lam = np.zeros((n, n))
    pairs = int(rng.integers(0, n // 2 + 1))
    for p in range(pairs):
        radius = rng.uniform(0.5, 0.95)
        angle = rng.uniform(0.1 * np.pi, 0.9 * np.pi)
        cs, sn = radius * np.cos(angle), radius * np.sin(angle)
        lam[2 * p : 2 * p + 2, 2 * p : 2 * p + 2] = [[cs, sn], [-sn, cs]]
    for i in range(2 * pairs, n):
        lam[i, i] = rng.choice([-1.0, 1.0]) * rng.uniform(0.5, 0.95)
    while True:
        t = rng.standard_normal((n, n))
        if np.linalg.cond(t) < 1e3:
            break
    return np.asarray(t @ lam @ np.linalg.inv(t), dtype=np.float64)


def random_system(n: int, q: int, m: int, rng: np.random.Generator) -> System:
    """A stable order-n system with D = 0 whose predictor A - K C has spectral radius < 0.97."""
    a = random_state_matrix(n, rng)
    b = rng.standard_normal((n, m))
    c = rng.standard_normal((q, n))
    d = np.zeros((q, m))
    scale = 0.5 / np.sqrt(q)
    while True:
        k = scale * rng.standard_normal((n, q))
        if spectral_radius(a - k @ c) < RADIUS_AK_MAX:
            break
        scale *= 0.8
    el = np.eye(q) + 0.3 * rng.standard_normal((q, q))
    r = 0.25 * el @ el.T / q + 0.05 * np.eye(q)
    return System(a, b, c, d, k, r)


def piecewise_inputs(samples: int, m: int, rng: np.random.Generator) -> Array:
    """m channels, each a level in {-1, 0, 1} held for a random 1-8 steps."""
    u = np.zeros((samples, m))
    for j in range(m):
        t = 0
        while t < samples:
            hold = int(rng.integers(1, 9))
            u[t : t + hold, j] = rng.integers(-1, 2)
            t += hold
    return u


def record(system: System, samples: int, rng: np.random.Generator) -> tuple[Array, Array]:
    """(u, y) of `samples` rows, recorded after BURN_IN steps from x = 0."""
    total = BURN_IN + samples
    n, m = system.b.shape
    q = system.c.shape[0]
    u = piecewise_inputs(total, m, rng)
    e = rng.standard_normal((total, q)) @ np.linalg.cholesky(system.r).T
    drive = u @ system.b.T + e @ system.k.T
    xs = np.empty((total, n))
    x = np.zeros(n)
    for t in range(total):
        xs[t] = x
        x = system.a @ x + drive[t]
    y = xs @ system.c.T + u @ system.d.T + e
    return u[BURN_IN:], y[BURN_IN:]


# Predictors and scores ----------------------------------------------------------------------


def one_step_predictions(
    a: Array, b: Array, c: Array, d: Array, k: Array, u: Array, y: Array
) -> Array:
    """ŷ(t) = C x̂ + D u(t), x̂(t+1) = A x̂ + B u(t) + K (y(t) - C x̂ - D u(t)), x̂(0) = 0."""
    ak = a - k @ c
    drive = u @ (b - k @ d).T + y @ k.T
    xs = np.empty((len(y), a.shape[0]))
    x = np.zeros(a.shape[0])
    for t in range(len(y)):
        xs[t] = x
        x = ak @ x + drive[t]
    return np.asarray(xs @ c.T + u @ d.T, dtype=np.float64)


def error_log_det(y: Array, yhat: Array) -> float:
    """log det of the one-step error second moment over rows t ≥ SKIP; raises on NaN or a
    singular matrix rather than hiding it."""
    if yhat.shape != y.shape:
        raise ValueError(f"predictions have shape {yhat.shape}, expected {y.shape}")
    err = (y - yhat)[SKIP:]
    bad = int(np.count_nonzero(~np.isfinite(err).all(axis=1)))
    if bad:
        raise ValueError(f"{bad} non-finite predictions in validation rows t >= {SKIP}")
    sign, logdet = np.linalg.slogdet(err.T @ err / len(err))
    if sign <= 0:
        raise ValueError("the one-step error covariance is singular")
    return float(logdet)


def timed(fn: Callable[[], T], repeat: int) -> tuple[T, float]:
    """The last result of `repeat` calls and the median wall time in ms."""
    t0 = time.perf_counter()
    result = fn()
    times = [time.perf_counter() - t0]
    for _ in range(repeat - 1):
        t0 = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t0)
    return result, 1e3 * statistics.median(times)


def describe(exc: BaseException) -> str:
    return f"{type(exc).__name__}: {exc}"


# The two methods ----------------------------------------------------------------------------


def run_cvasoccer(
    u: Array, y: Array, u_val: Array, y_val: Array, true_log_det: float, repeat: int
) -> Outcome:
    try:
        model, ms = timed(lambda: cvasoccer.identify(u, y), repeat)
    except Exception as exc:  # a report: the failure goes in the table
        return Outcome(None, None, None, describe(exc))
    try:
        yhat = np.asarray(model.predict(u_val, y_val, steps=1), dtype=np.float64)
        delta = error_log_det(y_val, yhat) - true_log_det
    except Exception as exc:
        return Outcome(model.order, None, ms, describe(exc))
    return Outcome(model.order, delta, ms, None)


def run_sippy(
    sysid: Callable[..., Any],
    u: Array,
    y: Array,
    u_val: Array,
    y_val: Array,
    true_log_det: float,
    repeat: int,
) -> Outcome:
    def call() -> Any:
        return sysid(y.T, u.T, "CVA", IC="AIC", SS_orders=SIPPY_ORDERS, SS_f=SIPPY_HORIZON)

    try:
        with contextlib.redirect_stdout(io.StringIO()):
            model, ms = timed(call, repeat)
    except Exception as exc:
        return Outcome(None, None, None, describe(exc))
    order = int(np.asarray(model.A).shape[0])
    try:
        a, b, c, d, k = (np.asarray(getattr(model, x), dtype=np.float64) for x in "ABCDK")
        if k.shape != (order, y.shape[1]):  # SIPPY leaves K = [] when its DARE fails
            raise ValueError(f"SIPPY returned no Kalman gain (K has shape {k.shape})")
        yhat = one_step_predictions(a, b, c, d, k, u_val, y_val)
        delta = error_log_det(y_val, yhat) - true_log_det
    except Exception as exc:
        return Outcome(order, None, ms, describe(exc))
    return Outcome(order, delta, ms, None)


def load_sippy() -> Callable[..., Any] | None:
    """SIPPY's system_identification, or None when sippy_unipi is not installed."""
    try:
        from sippy_unipi import system_identification  # type: ignore[import-untyped]
    except ImportError:
        return None
    # system_identification imports its subspace module on the first call; import it now so
    # that the first case's timing does not include it.
    importlib.import_module("sippy_unipi.OLSims_methods")
    fn: Callable[..., Any] = system_identification
    return fn


# Cases, table, summary ----------------------------------------------------------------------


def random_cases(count: int, seed: int) -> list[Case]:
    rng = np.random.default_rng(seed)
    return [
        Case(
            n=int(rng.integers(RANDOM_ORDERS[0], RANDOM_ORDERS[1] + 1)),
            q=int(rng.integers(RANDOM_OUTPUTS[0], RANDOM_OUTPUTS[1] + 1)),
            samples=int(rng.choice(RANDOM_SAMPLES)),
            seed=int(rng.integers(2**31)),
        )
        for _ in range(count)
    ]


def run_case(
    case: Case, sysid: Callable[..., Any], val_samples: int, repeat: int, sippy_repeat: int
) -> Row:
    rng = np.random.default_rng(case.seed)
    system = random_system(case.n, case.q, INPUTS, rng)
    u, y = record(system, case.samples, rng)
    u_val, y_val = record(system, val_samples, rng)
    s = system
    true_yhat = one_step_predictions(s.a, s.b, s.c, s.d, s.k, u_val, y_val)
    true_log_det = error_log_det(y_val, true_yhat)
    cva = run_cvasoccer(u, y, u_val, y_val, true_log_det, repeat)
    sip = run_sippy(sysid, u, y, u_val, y_val, true_log_det, sippy_repeat)
    ratio = None if cva.ms is None or sip.ms is None or cva.ms <= 0 else sip.ms / cva.ms
    return Row(case.n, case.q, case.samples, case.seed, true_log_det, cva, sip, ratio)


def summarise(rows: Sequence[Row]) -> Summary:
    def not_worse(row: Row) -> bool:
        cva, sip = row.cvasoccer.delta_log_det, row.sippy.delta_log_det
        return cva is not None and (sip is None or cva <= sip + TOLERANCE)

    ratios = [row.ratio for row in rows if row.ratio is not None]
    return Summary(
        cases=len(rows),
        cvasoccer_right_order=sum(row.cvasoccer.order == row.n for row in rows),
        sippy_right_order=sum(row.sippy.order == row.n for row in rows),
        cvasoccer_not_worse=sum(not_worse(row) for row in rows),
        cvasoccer_errors=sum(row.cvasoccer.error is not None for row in rows),
        sippy_errors=sum(row.sippy.error is not None for row in rows),
        min_ratio=min(ratios) if ratios else None,
        median_ratio=statistics.median(ratios) if ratios else None,
    )


def fmt(value: float | int | None, spec: str, suffix: str = "") -> str:
    return "-" if value is None else f"{value:{spec}}{suffix}"


def fmt_order(outcome: Outcome, n: int) -> str:
    """The order, starred when it is not the true one."""
    return "-" if outcome.order is None else f"{outcome.order}{'' if outcome.order == n else '*'}"


def table(rows: Sequence[Row]) -> str:
    head = ("case (n, q, N)", "n cva", "n sippy", "Δ cva", "Δ sippy", "cva ms", "sippy ms", "ratio")
    body = [
        (
            f"({row.n}, {row.q}, {row.samples})",
            fmt_order(row.cvasoccer, row.n),
            fmt_order(row.sippy, row.n),
            fmt(row.cvasoccer.delta_log_det, "+.4f"),
            fmt(row.sippy.delta_log_det, "+.4f"),
            fmt(row.cvasoccer.ms, ".1f"),
            fmt(row.sippy.ms, ".1f"),
            fmt(row.ratio, ".1f", "x"),
        )
        for row in rows
    ]
    widths = [max(len(line[i]) for line in [head, *body]) for i in range(len(head))]
    lines = [
        "  ".join([line[0].ljust(widths[0])] + [c.rjust(w) for c, w in zip(line[1:], widths[1:])])
        for line in [head, *body]
    ]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def summary_line(s: Summary) -> str:
    errors = ""
    if s.cvasoccer_errors or s.sippy_errors:
        errors = f"; errors: cvasoccer {s.cvasoccer_errors}, SIPPY {s.sippy_errors}"
    return (
        f"right order: cvasoccer {s.cvasoccer_right_order}/{s.cases}, "
        f"SIPPY {s.sippy_right_order}/{s.cases}; "
        f"cvasoccer Δ ≤ SIPPY Δ + {TOLERANCE}: {s.cvasoccer_not_worse}/{s.cases}; "
        f"time ratio SIPPY/cvasoccer: min {fmt(s.min_ratio, '.1f', 'x')}, "
        f"median {fmt(s.median_ratio, '.1f', 'x')}{errors}"
    )


def write_json(path: str, payload: dict[str, Any]) -> None:
    """Writes atomically: a temporary file in the same directory, then os.replace."""
    directory, name = os.path.split(os.path.abspath(path))
    tmp = os.path.join(directory, f".{name}.{os.getpid()}.tmp")  # opened below with the umask
    try:
        with open(tmp, "x", encoding="utf-8") as f:
            json.dump(payload, f, indent=2, ensure_ascii=False, allow_nan=False)
            f.write("\n")
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def positive_int(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {value}")
    return value


def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(
        description=(__doc__ or "").splitlines()[0],
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    ap.add_argument("--repeat", type=positive_int, default=5, help="timed cvasoccer calls per case")
    ap.add_argument("--sippy-repeat", type=positive_int, default=1, help="timed SIPPY calls")
    ap.add_argument("--random", type=int, default=0, metavar="K", help="extra random cases")
    ap.add_argument("--seed", type=int, default=0, metavar="S", help="seed of the random cases")
    ap.add_argument(
        "--val-samples", type=positive_int, default=20_000, help="validation record length"
    )
    ap.add_argument("--json", metavar="FILE", help="also write the rows and summary as JSON")
    ap.add_argument(
        "--check",
        action="store_true",
        help="exit 1 unless cvasoccer has the right order and Δ <= SIPPY's + 0.01 on every case",
    )
    args = ap.parse_args(argv)
    if args.random < 0:
        ap.error("--random must be >= 0")
    if args.val_samples <= SKIP:
        ap.error(f"--val-samples must be larger than {SKIP}")
    if args.json and not os.path.isdir(os.path.dirname(os.path.abspath(args.json))):
        ap.error(f"--json: no directory for {args.json}")
    return args


def main(argv: Sequence[str] | None = None) -> int:
    args = parse_args(argv)
    sysid = load_sippy()
    if sysid is None:
        print(SIPPY_MISSING.format(python=sys.executable), file=sys.stderr)
        return 2
    cases = [*DEFAULT_CASES, *random_cases(args.random, args.seed)]
    print(
        f"cvasoccer {cvasoccer.__version__} vs SIPPY CVA (IC=AIC, orders {SIPPY_ORDERS}, "
        f"f={SIPPY_HORIZON}); m = {INPUTS}, validation N = {args.val_samples}, rows t >= {SKIP}; "
        f"median of {args.repeat} (cvasoccer) / {args.sippy_repeat} (SIPPY) runs, one thread",
        flush=True,
    )
    rows = []
    for i, case in enumerate(cases, 1):
        print(f"  [{i}/{len(cases)}] {case}", file=sys.stderr, flush=True)
        rows.append(run_case(case, sysid, args.val_samples, args.repeat, args.sippy_repeat))
    summary = summarise(rows)
    print()
    print(table(rows))
    print("(* wrong order; Δ = log det of the one-step error covariance minus the true one's)")
    for row in rows:
        for name, outcome in (("cvasoccer", row.cvasoccer), ("SIPPY", row.sippy)):
            if outcome.error is not None:
                print(f"error: ({row.n}, {row.q}, {row.samples}) {name}: {outcome.error}")
    print(summary_line(summary))
    if args.json:
        write_json(
            args.json,
            {
                "settings": {
                    "repeat": args.repeat,
                    "sippy_repeat": args.sippy_repeat,
                    "val_samples": args.val_samples,
                    "skip": SKIP,
                    "inputs": INPUTS,
                    "tolerance": TOLERANCE,
                    "cvasoccer_version": cvasoccer.__version__,
                },
                "rows": [dataclasses.asdict(row) for row in rows],
                "summary": {**dataclasses.asdict(summary), "passed": summary.passed},
            },
        )
    if args.check and not summary.passed:
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())

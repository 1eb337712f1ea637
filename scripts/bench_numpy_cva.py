#!/usr/bin/env python3
"""Plain numpy CVA with AIC order search over lags 1..5, timed, for comparison with the Rust
identification benchmark (``cargo bench -p cvasoccer-benches --bench identification``).

The steps follow section 2 of Uchibe, Asada and Hosoda (ICCV 1998): explicit block-Hankel past
and future matrices, covariances, Cholesky whitening, SVD, least squares for Θ, and
AIC(n) = N_eff·log|R̂| + 2λ(n) with Larimore's λ(n) = n(2q+m) + qm + q(q+1)/2. Like the Rust
default, future inputs are projected out before the CCA and every lag uses the common sample of
the largest lag and horizon.

Usage: python3 scripts/bench_numpy_cva.py [--samples 10000] [--rust-ms 1.2]
"""

import os

os.environ["OPENBLAS_NUM_THREADS"] = "1"
os.environ["OMP_NUM_THREADS"] = "1"
os.environ["MKL_NUM_THREADS"] = "1"

import argparse  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402


def random_system(n, q, m, rng):
    """A stable order-n system with well separated complex poles (as in benches/src/lib.rs)."""
    lam = np.zeros((n, n))
    pairs = n // 2
    for p in range(pairs):
        r = 0.55 + 0.35 * rng.random()
        th = 0.3 + 1.3 * (p + 0.2 + 0.6 * rng.random()) / pairs
        i = 2 * p
        lam[i : i + 2, i : i + 2] = r * np.array([[np.cos(th), np.sin(th)], [-np.sin(th), np.cos(th)]])
    if n % 2:
        lam[-1, -1] = 0.3 + 0.5 * rng.random()
    t, _ = np.linalg.qr(rng.standard_normal((n, n)))
    a = t @ lam @ t.T
    return a, rng.standard_normal((n, m)), rng.standard_normal((q, n)), 0.5 * rng.standard_normal((q, m))


def generate(samples, q, m, rng, n=4, sigma=0.3):
    a, b, c, d = random_system(n, q, m, rng)
    u = np.zeros((samples, m))
    for j in range(m):
        t = 0
        while t < samples:
            hold = rng.integers(1, 9)
            u[t : t + hold, j] = rng.integers(-1, 2)
            t += hold
    x = np.zeros(n)
    y = np.zeros((samples, q))
    for t in range(samples):
        y[t] = c @ x + d @ u[t] + sigma * rng.standard_normal(q)
        x = a @ x + b @ u[t] + sigma * rng.standard_normal(n)
    return u, y


def hankel(z, rows, offsets):
    """Rows t in `rows`, columns z(t + o) for o in `offsets`, stacked."""
    return np.hstack([z[rows + o] for o in offsets])


def identify(u, y, max_lag=5, max_order=10, eps=1e-10):
    """Full lag + order search; returns (best lag, best order, best AIC)."""
    u = (u - u.mean(0)) / u.std(0)
    y = (y - y.mean(0)) / y.std(0)
    n_samples, m = u.shape
    q = y.shape[1]
    horizon = lambda l: max(l, -(-max_order // q))  # noqa: E731
    k_max = max(horizon(l) for l in range(1, max_lag + 1))
    rows = np.arange(max_lag, n_samples - k_max + 1)
    n_eff = len(rows)

    def reg_chol(s):
        s = 0.5 * (s + s.T)
        return np.linalg.cholesky(s + eps * np.trace(s) / len(s) * np.eye(len(s)))

    best = (None, None, np.inf)
    for l in range(1, max_lag + 1):
        k = horizon(l)
        past = np.hstack([hankel(u, rows, range(-1, -l - 1, -1)), hankel(y, rows, range(-1, -l - 1, -1))])
        past_next = np.hstack([hankel(u, rows, range(0, -l, -1)), hankel(y, rows, range(0, -l, -1))])
        fut = hankel(y, rows, range(k))
        uf = hankel(u, rows, range(k))
        spp = past.T @ past / n_eff
        spf = past.T @ fut / n_eff
        sff = fut.T @ fut / n_eff
        luu = reg_chol(uf.T @ uf / n_eff)
        xp = np.linalg.solve(luu, uf.T @ past / n_eff)
        xf = np.linalg.solve(luu, uf.T @ fut / n_eff)
        lpp = reg_chol(spp - xp.T @ xp)
        lff = reg_chol(sff - xf.T @ xf)
        w = np.linalg.solve(lff, np.linalg.solve(lpp, spf - xp.T @ xf).T).T
        uaux, _, _ = np.linalg.svd(w, full_matrices=False)
        n_hi = min(max_order, l * (m + q), k * q)
        kfull = np.linalg.solve(lpp.T, uaux[:, :n_hi]).T
        mu_all = past @ kfull.T
        mu_next_all = past_next @ kfull.T
        u0, y0 = u[rows], y[rows]
        for n in range(1, n_hi + 1):
            phi = np.hstack([mu_all[:, :n], u0])
            target = np.hstack([mu_next_all[:, :n], y0])
            theta, *_ = np.linalg.lstsq(phi, target, rcond=None)
            e = y0 - phi @ theta[:, n:]
            r = e.T @ e / n_eff
            aic = n_eff * np.linalg.slogdet(r)[1] + 2 * (n * (2 * q + m) + q * m + q * (q + 1) // 2)
            if aic < best[2]:
                best = (l, n, aic)
    return best


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=10_000)
    ap.add_argument("--outputs", type=int, default=11)
    ap.add_argument("--inputs", type=int, default=2)
    ap.add_argument("--repeats", type=int, default=10)
    ap.add_argument("--rust-ms", type=float, default=None, help="Rust full-search time in ms")
    args = ap.parse_args()
    rng = np.random.default_rng(7)
    u, y = generate(args.samples, args.outputs, args.inputs, rng)
    identify(u, y)  # warm-up
    times = []
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        lag, order, aic = identify(u, y)
        times.append(time.perf_counter() - t0)
    ms = 1e3 * min(times)
    print(
        f"numpy full search (l = 1..5, n = 1..10), N = {args.samples}, q = {args.outputs}, "
        f"m = {args.inputs}: best {ms:.2f} ms, median {1e3 * float(np.median(times)):.2f} ms "
        f"(selected l = {lag}, n = {order}, AIC = {aic:.1f})"
    )
    if args.rust_ms is not None:
        print(f"Rust {args.rust_ms:.3f} ms: numpy / Rust = {ms / args.rust_ms:.1f}x")


if __name__ == "__main__":
    main()

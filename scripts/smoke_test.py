"""Smoke test of an installed cvasoccer (wheel or sdist) in a clean virtualenv.

Run from outside the source tree, with only the package's declared dependencies installed (and
the ``envs`` extra). Fails unless the package comes from the virtualenv, Rust is not on ``PATH``
(with ``--no-rust``), identification recovers a known order, the world steps and the Gymnasium
environment runs an episode step.
"""

from __future__ import annotations

import argparse
import shutil
import sys
from pathlib import Path

import numpy as np


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--no-rust", action="store_true", help="require no cargo/rustc on PATH")
    args = parser.parse_args()
    if args.no_rust:
        found = [tool for tool in ("cargo", "rustc") if shutil.which(tool)]
        assert not found, f"Rust on PATH: {found}"

    import cvasoccer

    origin = Path(cvasoccer.__file__).resolve()
    assert Path(sys.prefix).resolve() in origin.parents, f"cvasoccer imported from {origin}"

    # A known second-order system with two inputs held for a few steps, as the robots' actions.
    rng = np.random.default_rng(0)
    n_samples = 3000
    u = np.repeat(rng.integers(-1, 2, size=(n_samples // 5, 2)), 5, axis=0).astype(float)
    a = np.array([[0.8, 0.3], [-0.3, 0.8]])
    b = np.array([[1.0, 0.0], [0.5, 1.0]])
    c = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    x = np.zeros(2)
    y = np.empty((n_samples, 3))
    for t in range(n_samples):
        y[t] = c @ x + 0.05 * rng.standard_normal(3)
        x = a @ x + b @ u[t]
    model = cvasoccer.identify(u, y)
    assert model.order == 2, f"identified order {model.order}, expected 2"

    world = cvasoccer.Soccer(seed=0)
    world.step(2, 1)
    features = world.features(0)
    assert features.shape == (23,) and np.all(np.isfinite(features))

    import gymnasium as gym

    import cvasoccer.envs  # noqa: F401  (registers the environments)

    env = gym.make("cvasoccer/Shoot-v0")
    obs, _ = env.reset(seed=0)
    obs, reward, terminated, truncated, _ = env.step(2)
    assert obs.shape == (23,) and np.all(np.isfinite(obs))
    env.close()
    print(f"smoke test passed: cvasoccer {cvasoccer.__version__} from {origin.parent}, "
          f"Python {sys.version.split()[0]}")


if __name__ == "__main__":
    main()

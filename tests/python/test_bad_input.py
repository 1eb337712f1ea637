"""Regression tests named after the bad or extreme inputs that once crashed, hung or misled.

Each input class of the reliability checklist in ``docs/reliability.md`` has a test here or names
the test elsewhere that covers it.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

import cvasoccer
import cvasoccer.experiments as ex

#: The ``reseal`` fixture of conftest.py.
Reseal = Callable[[str, Callable[[dict[str, Any]], None]], str]


def small_model() -> cvasoccer.Model:
    rng = np.random.default_rng(0)
    u = rng.choice([-1.0, 0.0, 1.0], size=(800, 2))
    y = np.cumsum(u, axis=0)[:, :1] * 0.1 + rng.normal(size=(800, 2)) * 0.1
    return cvasoccer.identify(u, y, max_lag=3)


def test_a_markov_parameter_of_a_huge_index_is_computed_by_squaring() -> None:
    model = small_model()
    h = model.markov_parameter(2**62)
    assert h.shape == (model.n_outputs, model.n_inputs) and np.all(np.isfinite(h))


def test_a_model_file_with_a_zero_or_negative_scale_is_refused() -> None:
    model = small_model()
    for bad in (0.0, -1.0):
        doc: dict[str, Any] = json.loads(model.to_json())
        doc["model"]["scaling"]["y_std"][0] = bad
        with pytest.raises(ValueError, match="standard deviation"):
            cvasoccer.Model.from_json(json.dumps(doc))


def test_a_nan_initial_state_is_refused_by_simulate() -> None:
    model = small_model()
    with pytest.raises(cvasoccer.NonFiniteError, match="x0"):
        model.simulate(np.zeros((5, 2)), x0=[np.nan] * model.order)


def test_finite_outputs_of_extreme_magnitude_are_not_reported_constant() -> None:
    rng = np.random.default_rng(1)
    u = rng.choice([-1.0, 0.0, 1.0], size=(1500, 2))
    y = np.cumsum(u, axis=0)[:, :2] * 0.1 + rng.normal(size=(1500, 2)) * 0.1
    for scale in (1e200, 1e-200):
        model = cvasoccer.identify(u, y * scale, max_lag=3)
        assert model.n_outputs == 2 and model.order >= 1


def test_an_exploration_too_long_for_memory_is_refused_before_it_starts() -> None:
    with pytest.raises(cvasoccer.ConfigError, match="explore"):
        ex.run("shoot", "cva", seed=0, config={"explore": {"episodes": 10**12}})


def test_a_world_batch_too_large_for_memory_is_refused() -> None:
    with pytest.raises(cvasoccer.ConfigError, match="limit"):
        cvasoccer.SoccerBatch(10**5)


def test_a_tampered_snapshot_is_refused_and_never_reaches_the_physics(reseal: Reseal) -> None:
    world = cvasoccer.Soccer({"camera": {"width": 32, "height": 24}}, seed=2)
    for _ in range(5):
        world.step(2, 1)
    # rapier's internals are not part of a snapshot: smuggling them in is an unknown field.
    def smuggle(state: dict[str, Any]) -> None:
        state["world"]["physics"] = {"bvh": [1, 2, 3]}

    with pytest.raises(cvasoccer.ConfigError, match="unknown field"):
        cvasoccer.Snapshot.from_json(reseal(world.snapshot().to_json(), smuggle))


def test_a_finished_episode_refuses_steps_with_a_clear_error() -> None:
    env = cvasoccer._cvasoccer.TaskEnv("shoot", None, json.dumps({"max_steps": 1}), 0)
    env.step(0)
    with pytest.raises(cvasoccer.InvalidInputError, match="episode"):
        env.step(0)


def test_unknown_keys_in_a_native_config_are_named() -> None:
    with pytest.raises(cvasoccer.ConfigError, match="unknown setting `camera.widht`"):
        cvasoccer._cvasoccer.Soccer(json.dumps({"camera": {"widht": 10}}), 0)

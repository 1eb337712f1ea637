"""The Python pipeline (explore, identify_objects, StateBuilder) against the Rust run's own."""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt
import pytest

import cvasoccer
import cvasoccer.experiments as ex
from cvasoccer import pipeline as pl
from cvasoccer.world import Task

# A small run: 12 exploration episodes, as a run of the experiments would explore them.
SMALL: dict[str, Any] = {"explore": {"episodes": 12, "hold": [2, 6]}}


@pytest.mark.parametrize("task", ["shoot", "pass"])
def test_python_pipeline_gives_the_runs_log_models_and_states(task: Task) -> None:
    seed = 5
    run = pl.run_exploration(task, seed, SMALL, state="cva")
    cfg = ex.check_config(SMALL)

    # The same log: the run explores from its stream's seed with its settings.
    log = pl.explore(
        task,
        episodes=cfg["explore"]["episodes"],
        hold=(cfg["explore"]["hold"][0], cfg["explore"]["hold"][1]),
        seed=pl.exploration_seed(seed),
    )
    assert len(log.u) == len(run.log.u) == 12
    for a, b in zip(log.u, run.log.u, strict=True):
        np.testing.assert_array_equal(a, b)
    for f, g in zip(log.features, run.log.features, strict=True):
        np.testing.assert_array_equal(f, g)
    assert log.n_steps > 300

    # The same models: identify_objects uses the run's search settings.
    models = pl.identify_objects(log)
    assert set(models) == set(run.models) == set(pl.OBJECTS[task])
    for obj in models:
        mine, theirs = models[obj], run.models[obj]
        assert (mine.order, mine.lag) == (theirs.order, theirs.lag)
        np.testing.assert_array_equal(mine.A, theirs.A)
        np.testing.assert_array_equal(mine.K, theirs.K)

    # The same state vectors: StateBuilder at the experiments' rhythm is the run's CVA builder,
    # which measures one frame in measure_every (and each frame while an estimator starts).
    builder = pl.StateBuilder(pl.OBJECTS[task], models, measure_every=pl.default_measure_every())
    assert builder.measure_every == 3
    rows, starts, _ = _measured(builder, log.u, log.features)
    assert starts > 0
    assert run.states is not None
    assert run.states.shape == (len(rows), builder.dim)
    assert len(rows) < log.n_steps
    np.testing.assert_array_equal(np.asarray(rows), run.states.astype(np.float32))
    # Coasting and flags were exercised: some step is out of view with a predicted state.
    flags = run.states[:, [a + n - 1 for a, n in _blocks(builder)]]
    assert (flags == pl.FLAG_PREDICTED).any() and (flags == pl.FLAG_SEEN).any()


@pytest.mark.parametrize("task", ["shoot", "pass"])
def test_held_current_features_at_the_runs_rhythm_are_the_runs_memory(task: Task) -> None:
    # The current features held through 7 steps out of view, measured as the run measures
    # them (the decision frames): the run's replayed rows, one per measured frame.
    hold = 7
    config: dict[str, Any] = {**SMALL, "learn": {"hold_steps": hold}}
    run = pl.run_exploration(task, 5, config, state="current")
    every = pl.default_measure_every()
    builder = pl.StateBuilder.current(pl.OBJECTS[task], hold_steps=hold, measure_every=every)
    assert builder.measure_every == every == 3
    rows, _, starting = _measured(builder, run.log.u, run.log.features)
    assert starting == 0, "memory has no estimator to start"
    assert run.states is not None
    assert len(rows) < run.log.n_steps
    np.testing.assert_array_equal(np.asarray(rows), run.states.astype(np.float32))
    flags = run.states[:, [a + n - 1 for a, n in _blocks(builder)]]
    assert (flags == pl.FLAG_PREDICTED).any() and (flags == pl.FLAG_LOST).any()
    # Without a hold the rhythm changes nothing: every frame's own features.
    plain = pl.StateBuilder.current(pl.OBJECTS[task], measure_every=every)
    lazy = [plain.push(u[t], f[t]) for u, f in zip(run.log.u, run.log.features, strict=True) for t in range(len(u))]
    again = pl.StateBuilder.current(pl.OBJECTS[task])
    eager = [again.push(u[t], f[t]) for u, f in zip(run.log.u, run.log.features, strict=True) for t in range(len(u))]
    np.testing.assert_array_equal(np.asarray(lazy), np.asarray(eager))
    with pytest.raises(cvasoccer.InvalidInputError, match="measure_every"):
        pl.StateBuilder.current(pl.OBJECTS[task], hold_steps=hold, measure_every=0)


def _measured(
    builder: pl.StateBuilder, us: list[npt.NDArray[np.float64]], features: list[npt.NDArray[np.float32]]
) -> tuple[list[npt.NDArray[np.float32]], int, int]:
    """Each episode pushed as the runs push it: one frame in ``measure_every`` and each frame
    while an estimator starts, the others skipped. The vectors pushed, how many frames outside
    the rhythm were pushed for a start, and at how many frames :attr:`starting` was true."""
    rows: list[npt.NDArray[np.float32]] = []
    starts = starting = 0
    for u, f in zip(us, features, strict=True):
        builder.reset()
        for t in range(len(u)):
            starting += builder.starting
            if t % builder.measure_every == 0 or builder.starting:
                starts += t % builder.measure_every != 0
                rows.append(builder.push(u[t], f[t]))
            else:
                builder.skip(u[t])
    return rows, starts, starting


def _blocks(builder: pl.StateBuilder) -> list[tuple[int, int]]:
    return [tuple(b) for b in builder._native.blocks]  # type: ignore[misc]


def test_explore_is_seeded_and_checks_its_arguments() -> None:
    a = pl.explore("shoot", episodes=2, seed=9)
    b = pl.explore("shoot", episodes=2, seed=9)
    c = pl.explore("shoot", episodes=2, seed=10)
    for x, y in zip(a.u, b.u, strict=True):
        np.testing.assert_array_equal(x, y)
    for f, g in zip(a.features, b.features, strict=True):
        np.testing.assert_array_equal(f, g)
    # Episode e starts from seed + e: the second episode of seed 9 is the first of seed 10.
    np.testing.assert_array_equal(a.features[1], c.features[0])
    for bad in ({"episodes": 0}, {"hold": (3, 2)}, {"seed": -1}):
        with pytest.raises(cvasoccer.InvalidInputError):
            pl.explore("shoot", **bad)
    # Refused before anything runs, not an exploration that fills the memory.
    with pytest.raises(cvasoccer.ConfigError, match="explore.episodes"):
        pl.explore("shoot", episodes=10**12)
    with pytest.raises(cvasoccer.ConfigError, match="unknown setting `camera.widht`") as e:
        pl.explore("shoot", episodes=1, world_config={"camera": {"widht": 3}})
    assert e.value.field == "camera.widht"


def test_identify_objects_takes_search_overrides_by_name() -> None:
    log = pl.explore("shoot", episodes=12, seed=2)
    capped = pl.identify_objects(log, max_order=2, order_rule="search")
    assert all(m.order <= 2 for m in capped.values())
    fixed = pl.identify_objects(log, past=4, lag_rule="common_sample")
    assert all(m.horizon == 4 for m in fixed.values())
    with pytest.raises(cvasoccer.ConfigError, match="unknown setting `max_ordr`"):
        pl.identify_objects(log, max_ordr=2)
    with pytest.raises(cvasoccer.ConfigError, match="lag_rule"):
        pl.identify_objects(log, lag_rule="shortest")


def test_state_builder_takes_the_experiments_dimension_default() -> None:
    log = pl.explore("shoot", episodes=12, seed=2)
    models = pl.identify_objects(log)
    default = ex.default_run_config()["learn"]["max_state_dims"]
    orders = [models[o].order for o in pl.OBJECTS["shoot"]]
    assert pl.StateBuilder(pl.OBJECTS["shoot"], models).dims == tuple(min(n, default) for n in orders)
    assert pl.StateBuilder(pl.OBJECTS["shoot"], models, max_state_dims="all").dims == tuple(orders)
    for bad in (0, -1, 2.5, "some"):
        with pytest.raises(cvasoccer.InvalidInputError, match="max_state_dims"):
            pl.StateBuilder(pl.OBJECTS["shoot"], models, max_state_dims=bad)  # type: ignore[arg-type]


def test_snake_case_variants_are_accepted_and_merged() -> None:
    cfg = ex.check_config(
        {
            "search": {"lag_rule": "common_sample", "order_rule": "innovation"},
            "learn": {"quantizer": {"by_task": {"shoot": {"tiles": {"tiles_per_dim": 5}}}}},
        }
    )
    assert cfg["search"]["lag_rule"] == "CommonSample"
    assert cfg["search"]["order_rule"] == "Innovation"
    # A snake_case variant of the default's variant changes its fields and keeps the rest.
    by_task = cfg["learn"]["quantizer"]["ByTask"]
    assert by_task["shoot"]["Tiles"]["tiles_per_dim"] == 5
    assert by_task["shoot"]["Tiles"]["n_tilings"] == 8
    assert by_task["pass"]["Tiles"]["tiles_per_dim"] == 8
    # Another variant replaces the default whole.
    bins = ex.check_config({"learn": {"quantizer": {"bins": {"bins_per_dim": 3, "leading_dims": 2}}}})
    assert bins["learn"]["quantizer"] == {"Bins": {"bins_per_dim": 3, "leading_dims": 2}}
    with pytest.raises(cvasoccer.ConfigError, match="unknown setting `learn.quantizer.by_task.shop`"):
        ex.check_config({"learn": {"quantizer": {"by_task": {"shop": {}}}}})

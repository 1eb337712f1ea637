"""Property-based tests: any input gets a result or a cvasoccer error, never a crash, a hang or a
non-finite result. Bounded in ``make test`` (see conftest.py); ``make fuzz`` draws many more."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import cvasoccer

# Finite values across magnitudes, and the special ones.
values = st.one_of(
    st.floats(min_value=-1e6, max_value=1e6, allow_nan=False),
    st.sampled_from([0.0, -0.0, 1e-300, -1e300, 1e300, 5e-324, math.nan, math.inf, -math.inf]),
)


@st.composite
def io_arrays(draw: Any) -> tuple[np.ndarray[Any, Any], np.ndarray[Any, Any]]:
    n = draw(st.integers(min_value=0, max_value=80))
    m = draw(st.integers(min_value=0, max_value=2))
    q = draw(st.integers(min_value=1, max_value=3))
    rng = np.random.default_rng(draw(st.integers(min_value=0, max_value=2**32 - 1)))
    u = rng.choice([-1.0, 0.0, 1.0], size=(n, m))
    y = rng.normal(size=(n, q)) * draw(st.sampled_from([1.0, 1e-200, 1e200]))
    # A few cells replaced by drawn values (NaN, inf, huge, tiny, ...).
    for _ in range(draw(st.integers(min_value=0, max_value=3))):
        if n:
            y[draw(st.integers(0, n - 1)), draw(st.integers(0, q - 1))] = draw(values)
    return u, y


@given(io_arrays())
def test_identify_gives_a_model_or_a_named_error(data: tuple[Any, Any]) -> None:
    u, y = data
    try:
        model = cvasoccer.identify(u, y, max_lag=2)
    except cvasoccer.CvaSoccerError:
        return
    assert model.order >= 1
    for part in (model.A, model.B, model.C, model.D, model.K):
        assert np.all(np.isfinite(part))


world_overrides = st.fixed_dictionaries(
    {},
    optional={
        "dt": values,
        "substeps": st.integers(min_value=-1, max_value=100),
        "friction": values,
        "ball": st.fixed_dictionaries(
            {}, optional={"restitution": values, "mass": values, "radius": values}
        ),
        "robots": st.lists(
            st.fixed_dictionaries(
                {},
                optional={
                    "speed": values,
                    "mass": values,
                    "max_steer": values,
                    "camera_tilt_deg": values,
                },
            ),
            min_size=2,
            max_size=2,
        ),
        "ball_start_velocity": st.lists(values, min_size=2, max_size=2),
    },
)


@given(world_overrides, st.integers(min_value=0, max_value=6))
def test_an_accepted_world_config_keeps_every_body_inside(
    overrides: dict[str, Any], action: int
) -> None:
    try:
        world = cvasoccer.Soccer({"world": overrides, "camera": {"width": 32, "height": 24}})
    except (cvasoccer.ConfigError, cvasoccer.InvalidInputError):
        return
    field = world.config["world"]["field"]
    half_length = field["length"] / 2 + field["goal_depth"] + field["wall_thickness"]
    half_width = field["width"] / 2 + field["wall_thickness"]
    for _ in range(30):
        world.step(action, (action + 3) % 7)
    for x, y in [world.ball[:2], world.poses[0, :2], world.poses[1, :2]]:
        assert math.isfinite(x) and math.isfinite(y)
        assert abs(x) <= half_length and abs(y) <= half_width


@pytest.fixture(scope="module")
def model_json() -> str:
    rng = np.random.default_rng(0)
    u = rng.choice([-1.0, 0.0, 1.0], size=(400, 1))
    y = np.cumsum(rng.normal(size=(400, 2)), axis=0) * 0.1 + u
    return cvasoccer.identify(u, y, max_lag=2).to_json()


@given(st.data())
def test_a_mutated_model_json_loads_or_is_refused(model_json: str, data: Any) -> None:
    text = list(model_json)
    for _ in range(data.draw(st.integers(min_value=1, max_value=4))):
        i = data.draw(st.integers(min_value=0, max_value=len(text) - 1))
        text[i] = data.draw(st.sampled_from(list('0123456789-.e",:{}[]nul')))
    try:
        model = cvasoccer.Model.from_json("".join(text))
    except cvasoccer.CvaSoccerError:
        return
    u = np.zeros((20, model.n_inputs))
    try:
        y = model.simulate(u)
    except cvasoccer.CvaSoccerError:
        return
    assert np.all(np.isfinite(y))


@given(st.data())
def test_a_mutated_snapshot_is_refused(data: Any) -> None:
    world = cvasoccer.Soccer({"camera": {"width": 32, "height": 24}}, seed=1)
    world.step(2, 1)
    text = list(world.snapshot().to_json())
    original = "".join(text)
    for _ in range(data.draw(st.integers(min_value=1, max_value=3))):
        i = data.draw(st.integers(min_value=0, max_value=len(text) - 1))
        text[i] = data.draw(st.sampled_from(list('0123456789-.e",:{}[]')))
    mutated = "".join(text)
    if mutated == original:
        return
    with pytest.raises(cvasoccer.ConfigError):
        cvasoccer._cvasoccer.Snapshot.from_json(mutated)


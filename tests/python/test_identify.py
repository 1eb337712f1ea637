"""identify() and Model against systems with known poles, and every bad input."""

from __future__ import annotations

import json
import math
import pickle

import numpy as np
import numpy.typing as npt
import pytest

import cvasoccer


def simulate_system(
    n_samples: int, seed: int, poles: tuple[float, float] = (0.9, 0.6), noise: float = 0.05
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """A 2-state, 2-input, 3-output system with motor-like inputs in {-1, 0, 1}."""
    rng = np.random.default_rng(seed)
    a = np.diag(poles)
    b = np.array([[1.0, 0.5], [0.0, 1.0]])
    c = np.array([[1.0, 0.0], [0.5, 1.0], [0.0, 2.0]])
    u = rng.choice([-1.0, 0.0, 1.0], size=(n_samples, 2))
    x = np.zeros(2)
    y = np.empty((n_samples, 3))
    for t in range(n_samples):
        y[t] = c @ x + noise * rng.standard_normal(3)
        x = a @ x + b @ u[t] + 0.02 * rng.standard_normal(2)
    return u, y


def test_recovers_order_and_poles() -> None:
    u, y = simulate_system(4000, seed=3)
    model = cvasoccer.identify(u, y, max_lag=4)
    assert model.order == 2
    poles = np.sort(model.poles().real)
    np.testing.assert_allclose(poles, [0.6, 0.9], atol=0.03)
    assert model.A.shape == (2, 2) and model.B.shape == (2, 2)
    assert model.C.shape == (3, 2) and model.D.shape == (3, 2) and model.R.shape == (3, 3)
    # The lag search's pick (the paper's l) is within max_lag; the order is chosen on the refit
    # at the VARX order p̂ minimising AIC (past="arx"), whose horizon it keeps; on a record of
    # at most short_record = 5000 samples the model's past is ⌈1.5 p̂⌉.
    p = int(np.argmin(model.past_criterion)) + 1
    assert 1 <= model.search_lag <= 4 and model.horizon >= model.order_past == p
    assert model.lag == math.ceil(1.5 * p)
    assert cvasoccer.identify(u, y, max_lag=4, short_record=3999).lag == p
    table = model.table
    # aic is the search's criterion at its own (l, n), here (common sample) the table's minimum,
    # although the model's past is the refit's, which the search never evaluated.
    assert model.lag > 4 and math.isfinite(model.aic)
    assert model.aic == min(table["criterion"])
    chosen = (table["lag"] == model.search_lag) & (table["order"] == model.search_order)
    assert model.aic == table["criterion"][chosen][-1]
    paper = cvasoccer.identify(u, y, max_lag=4, lag_rule="paper")
    rows = paper.table
    at = (rows["lag"] == paper.search_lag) & (rows["order"] == paper.search_order)
    assert math.isfinite(paper.aic) and paper.aic == rows["criterion"][at][-1]
    # Past rules without a VARX past choose the order on the model's own fit.
    search = cvasoccer.identify(u, y, max_lag=4, past="search")
    assert search.order_past == search.lag == search.search_lag
    fixed = cvasoccer.identify(u, y, max_lag=4, past=7)
    assert fixed.order_past == fixed.lag == 7
    # A model saved before order_past was recorded reads its own past there.
    doc = json.loads(model.to_json())
    del doc["order_past"]
    old = cvasoccer.Model.from_json(json.dumps(doc))
    assert old.order_past == old.lag == model.lag and np.array_equal(old.K, model.K)
    assert set(table) >= {"lag", "order", "log_det_r", "criterion", "n_eff"}
    assert len(table["lag"]) == len(table["criterion"]) >= 4
    assert np.all(np.diff(model.canonical_correlations) <= 1e-12)


def test_one_step_prediction_near_noise_floor() -> None:
    u, y = simulate_system(4000, seed=4)
    model = cvasoccer.identify(u[:3000], y[:3000], max_lag=4)
    pred = model.predict(u[3000:], y[3000:])
    err = (y[3000:] - pred)[model.lag :]
    assert not np.isnan(err).any()
    # innovation variance is at least the measurement noise 0.05² and not much more
    assert np.all(err.var(axis=0) < 3 * 0.05**2 + 0.02)


def test_fortran_order_and_float32_are_read_correctly() -> None:
    u, y = simulate_system(1500, seed=5)
    ref = cvasoccer.identify(u, y, max_lag=3)
    fort = cvasoccer.identify(np.asfortranarray(u), np.asfortranarray(y), max_lag=3)
    np.testing.assert_array_equal(ref.A, fort.A)
    f32 = cvasoccer.identify(u.astype(np.float32), y.astype(np.float32), max_lag=3)
    assert f32.order == ref.order


def test_segments_and_estimator_match_batch_states() -> None:
    u, y = simulate_system(2000, seed=6)
    model = cvasoccer.identify([(u[:1000], y[:1000]), (u[1000:], y[1000:])], max_lag=3)
    states = model.states(u[:200], y[:200])
    est = model.estimator()
    for t in range(199):
        mu = est.push(u[t], y[t])
        np.testing.assert_allclose(mu, states[t + 1], rtol=1e-9, atol=1e-9)
    assert est.is_ready


def test_coasting_follows_the_one_step_prediction_and_checks_input() -> None:
    u, y = simulate_system(2000, seed=6)
    kalman = cvasoccer.identify(u, y, max_lag=3)
    assert kalman.estimator_kind == "kalman"
    # The window part of this test is about the paper's finite-window estimator.
    model = kalman.with_estimator("window")
    for m in (model, kalman):
        pred = m.predict(u[:300], y[:300])
        est = m.estimator()
        for t in range(250):
            est.push(u[t], y[t])
        # The first missing sample is predicted exactly as the batch one-step prediction.
        np.testing.assert_allclose(est.predict_output(u[250]), pred[250], rtol=1e-9, atol=1e-9)
        mu = est.coast(u[250])
        assert mu.shape == (est.state_dim,)
    # Window: back on real data, a full window later the estimator is on the batch states again.
    est = model.estimator()
    for t in range(250):
        est.push(u[t], y[t])
    est.coast(u[250])
    states = model.states(u[:300], y[:300])
    for t in range(251, 251 + model.lag):
        mu = est.push(u[t], y[t])
    np.testing.assert_allclose(mu, states[251 + model.lag], rtol=1e-9, atol=1e-9)
    # Kalman: the gap to the batch states left by the coasted step then decays exactly as
    # d(t+1) = (A - K C) d(t), the predictor's error dynamics.
    k_est = kalman.estimator()
    for t in range(250):
        k_est.push(u[t], y[t])
    k_states = kalman.states(u[:300], y[:300])
    gap = k_est.coast(u[250]) - k_states[251]
    assert np.abs(gap).max() > 1e-4
    f = kalman.A - kalman.K @ kalman.C
    for t in range(251, 270):
        nxt = k_est.push(u[t], y[t]) - k_states[t + 1]
        np.testing.assert_allclose(nxt, f @ gap, rtol=1e-9, atol=1e-12)
        gap = nxt
    assert np.abs(gap).max() < 1e-3 * np.abs(k_states[251:270]).max()
    # A coasted step is a push of the predicted output.
    for m in (model, kalman):
        est, twin = m.estimator(), m.estimator()
        for t in range(251, 260):
            twin.push(u[t], y[t])
            est.push(u[t], y[t])
        for t in range(260, 270):
            y_hat = twin.predict_output(u[t])
            np.testing.assert_allclose(
                est.coast(u[t]), twin.push(u[t], y_hat), rtol=1e-12, atol=1e-12
            )
        with pytest.raises(ValueError, match="non-finite value NaN in u"):
            est.coast(np.array([np.nan, 0.0]))


def test_pickle_round_trip_and_determinism() -> None:
    u, y = simulate_system(1500, seed=7)
    model = cvasoccer.identify(u, y, max_lag=3)
    clone = pickle.loads(pickle.dumps(model))
    np.testing.assert_array_equal(model.predict(u, y), clone.predict(u, y))
    again = cvasoccer.identify(u, y, max_lag=3)
    np.testing.assert_array_equal(model.A, again.A)


def test_simulate_and_markov_parameters() -> None:
    u, y = simulate_system(3000, seed=8)
    model = cvasoccer.identify(u, y, max_lag=3)
    ysim = model.simulate(u[:50])
    assert ysim.shape == (50, 3)
    assert model.markov_parameter(1).shape == (3, 2)


def test_constant_input_channel_is_dropped() -> None:
    u, y = simulate_system(2000, seed=9)
    u3 = np.column_stack([u, np.ones(len(u))])
    model = cvasoccer.identify(u3, y, max_lag=3)
    assert model.dropped_inputs == [2]
    assert model.order == 2


@pytest.mark.parametrize(
    ("u", "y", "error", "match"),
    [
        (np.zeros((10, 2)), np.zeros((9, 3)), cvasoccer.ShapeError, "rows"),
        (np.zeros((10, 2, 1)), np.zeros((10, 3)), cvasoccer.ShapeError, "1-D or 2-D"),
        (np.array([["a", "b"]] * 10), np.zeros((10, 3)), cvasoccer.InvalidInputError, "dtype"),
    ],
)
def test_bad_shapes(u: object, y: object, error: type[Exception], match: str) -> None:
    with pytest.raises(error, match=match):
        cvasoccer.identify(u, y)


def test_nan_is_reported_with_position() -> None:
    u, y = simulate_system(500, seed=10)
    y[123, 1] = np.nan
    with pytest.raises(cvasoccer.NonFiniteError, match="row 123") as info:
        cvasoccer.identify(u, y)
    assert isinstance(info.value, ValueError)


def test_too_few_samples() -> None:
    u, y = simulate_system(6, seed=11)
    with pytest.raises(cvasoccer.TooFewSamplesError, match="lag"):
        cvasoccer.identify(u, y, max_lag=5)


def test_invalid_options() -> None:
    u, y = simulate_system(300, seed=12)
    with pytest.raises(cvasoccer.InvalidInputError, match="criterion"):
        cvasoccer.identify(u, y, criterion="xyz")  # type: ignore[arg-type]
    with pytest.raises(cvasoccer.InvalidInputError, match="max_lag"):
        cvasoccer.identify(u, y, max_lag=0)
    model = cvasoccer.identify(u, y, max_lag=2)
    with pytest.raises(cvasoccer.ShapeError, match="inputs"):
        model.predict(u[:, :1], y)
    with pytest.raises(ValueError, match="steps"):
        model.predict(u, y, steps=0)


def slow_noisy(n_samples: int, seed: int) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """A slow first-order system seen through heavy noise: every extra lag helps a little."""
    rng = np.random.default_rng(seed)
    u = np.repeat(rng.choice([-1.0, 0.0, 1.0], size=(n_samples // 4 + 1, 1)), 4, axis=0)[:n_samples]
    x = 0.0
    y = np.empty((n_samples, 2))
    for t in range(n_samples):
        y[t] = np.array([1.0, 2.0]) * x + rng.standard_normal(2)
        x = 0.97 * x + 0.2 * u[t, 0] + 0.1 * rng.standard_normal()
    return u, y


def test_parsimonious_lag_rule_takes_the_shortest_lag_within_tolerance() -> None:
    u, y = slow_noisy(40_000, seed=3)
    aic = cvasoccer.identify(u, y)
    lean = cvasoccer.identify(u, y, lag_rule="parsimonious")
    assert aic.search_lag == 5
    assert lean.stop_reason == "WithinTolerance"
    t = lean.table
    best_per_lag = []
    for lag in range(1, 6):
        rows = t["lag"] == lag
        best_per_lag.append(t["log_det_r"][rows][np.argmin(t["criterion"][rows])])
    bound = min(best_per_lag) + 0.1 * 2
    assert best_per_lag[lean.search_lag - 1] <= bound
    assert all(v > bound for v in best_per_lag[: lean.search_lag - 1])
    assert lean.search_lag < aic.search_lag
    # A tolerance so wide that l = 1 qualifies.
    assert cvasoccer.identify(u, y, lag_rule="parsimonious", lag_tolerance=10.0).search_lag == 1
    with pytest.raises(cvasoccer.InvalidInputError, match="lag_tolerance"):
        cvasoccer.identify(u, y, lag_rule="parsimonious", lag_tolerance=-1.0)
    with pytest.raises(cvasoccer.InvalidInputError, match="parsimonious"):
        cvasoccer.identify(u, y, lag_rule="shortest")  # type: ignore[arg-type]


def test_from_json_rejects_a_model_whose_parts_do_not_fit() -> None:
    import json

    u, y = simulate_system(1500, seed=7)
    model = cvasoccer.identify(u, y, max_lag=3)
    back = cvasoccer.Model.from_json(model.to_json())
    np.testing.assert_array_equal(back.A, model.A)
    doc = json.loads(model.to_json())
    doc["model"]["d"]["cols"] += 1
    with pytest.raises(ValueError, match="not a consistent model.*d"):
        cvasoccer.Model.from_json(json.dumps(doc))


def test_ctrl_c_interrupts_identify() -> None:
    import _thread
    import signal
    import threading

    rng = np.random.default_rng(3)
    u = rng.choice([-1.0, 0.0, 1.0], size=(1_000_000, 2))
    y = rng.normal(size=(1_000_000, 11)) + np.cumsum(u, axis=0)[:, :1] * 0.01
    # A process started in the background inherits SIGINT ignored, and interrupt_main then does
    # nothing: install Python's own handler for the test.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    timer = threading.Timer(0.05, _thread.interrupt_main)
    timer.start()
    try:
        # The simulation order rule's long search, so that the call outlasts the timer on a fast
        # machine (the default one-step rule can finish within it).
        with pytest.raises(KeyboardInterrupt):
            cvasoccer.identify(u, y, order_rule="simulation")
    finally:
        timer.cancel()
        signal.signal(signal.SIGINT, previous)


def test_auto_centres_an_output_offset_and_leaves_input_means_alone() -> None:
    rng = np.random.default_rng(21)
    a = np.array([[0.9, 0.0], [0.0, -0.6]])
    b = np.array([[1.0, 0.5], [0.0, 1.0]])
    c = np.array([[1.0, 0.0], [0.5, 1.0], [0.0, 2.0]])

    def record(n: int, shift: float) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        u = np.repeat(rng.choice([-1.0, 0.0, 1.0], size=(n // 4 + 1, 2)), 4, axis=0)[:n] + shift
        x = np.zeros(2)
        y = np.empty((n, 3))
        for t in range(n):
            y[t] = c @ x + 0.1 * rng.standard_normal(3)
            x = a @ x + b @ u[t] + 0.05 * rng.standard_normal(2)
        return u, y

    def held_out_mse(model: cvasoccer.Model, uv: npt.NDArray[np.float64], yv: npt.NDArray[np.float64]) -> float:
        return float(np.mean((yv - model.predict(uv, yv))[50:] ** 2))

    # A sensor bias on one output: "auto" centres as "always" does and keeps the true order,
    # where "never" spends a state on the offset.
    bias = np.array([0.0, 0.5, 0.0])
    (u, y), (uv, yv) = record(4000, 0.0), record(4000, 0.0)
    auto = cvasoccer.identify(u, y + bias, centre="auto")
    always = cvasoccer.identify(u, y + bias, centre="always")
    never = cvasoccer.identify(u, y + bias, centre="never")
    np.testing.assert_array_equal(auto.A, always.A)
    assert auto.order == 2 and never.order == 3
    assert held_out_mse(auto, uv, yv + bias) < held_out_mse(never, uv, yv + bias)
    # Zero-mean data, and inputs with a mean the outputs follow through the dynamics: no offset,
    # "auto" is "never".
    for shift in (0.0, 1.0):
        u, y = record(4000, shift)
        auto = cvasoccer.identify(u, y, centre="auto")
        never = cvasoccer.identify(u, y, centre="never")
        np.testing.assert_array_equal(auto.A, never.A)
        np.testing.assert_array_equal(auto.C, never.C)

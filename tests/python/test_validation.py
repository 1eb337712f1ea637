"""Model validation against known innovation-form systems: the noise path (K), held-out
prediction, ``compare``, ``residuals``, ``estimate_x0``, ``missing="split"``, the two state
estimators and a diverging simulation.

Every system here is simulated exactly in innovation form

    x(t+1) = A x(t) + B u(t) + K e(t),    y(t) = C x(t) + e(t),    e white N(0, R),

from x(0) = 0 with inputs held piecewise constant in {-1, 0, 1}, so the true one-step predictor's
error on a record is e itself. Tolerances were measured over 20-30 seeds and are quoted beside
each bound; the tests use one fixed seed each.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import numpy as np
import numpy.typing as npt
import pytest

import cvasoccer

Array = npt.NDArray[np.float64]


@dataclass(frozen=True)
class System:
    a: Array
    b: Array
    c: Array
    k: Array
    r: Array

    @property
    def n_inputs(self) -> int:
        return int(self.b.shape[1])

    def noise_markov(self, count: int = 4) -> Array:
        """C A^j K for j = 0 .. count-1 (basis-free)."""
        return np.stack([self.c @ np.linalg.matrix_power(self.a, j) @ self.k for j in range(count)])


def two_state() -> System:
    """n = 2, m = 2, q = 3; poles 0.8 and 0.7, predictor poles (A − KC) 0.48 and 0.27."""
    return System(
        a=np.array([[0.9, 0.2], [-0.1, 0.6]]),
        b=np.array([[1.0, 0.5], [0.0, 1.0]]),
        c=np.array([[1.0, 0.0], [0.5, 1.0], [0.0, 2.0]]),
        k=np.array([[0.3, 0.1, 0.0], [0.0, 0.2, 0.1]]),
        r=0.05**2 * np.eye(3),
    )


def three_state(noise: float = 0.05) -> System:
    """n = 3, m = 1, q = 2: a slow real pole 0.95 and a complex pair 0.7 ± 0.3i."""
    return System(
        a=np.array([[0.95, 0.0, 0.0], [0.0, 0.7, 0.3], [0.0, -0.3, 0.7]]),
        b=np.array([[0.3], [1.0], [0.5]]),
        c=np.array([[1.0, 1.0, 0.0], [0.0, 0.5, 1.0]]),
        k=np.array([[0.2, 0.0], [0.1, 0.3], [0.0, 0.2]]),
        r=noise**2 * np.eye(2),
    )


def held_inputs(n_samples: int, m: int, rng: np.random.Generator, hold: int = 3) -> Array:
    """Inputs in {-1, 0, 1}, each value held for ``hold`` steps."""
    levels = rng.choice([-1.0, 0.0, 1.0], size=(n_samples // hold + 1, m))
    return np.repeat(levels, hold, axis=0)[:n_samples]


def record(sys: System, n_samples: int, rng: np.random.Generator) -> tuple[Array, Array, Array]:
    """(u, y, e): a fresh input, the output and the innovations that made it."""
    u = held_inputs(n_samples, sys.n_inputs, rng)
    q = sys.c.shape[0]
    e = rng.standard_normal((n_samples, q)) @ np.linalg.cholesky(sys.r).T
    x = np.zeros(sys.a.shape[0])
    y = np.empty((n_samples, q))
    for t in range(n_samples):
        y[t] = sys.c @ x + e[t]
        x = sys.a @ x + sys.b @ u[t] + sys.k @ e[t]
    return u, y, e


def noise_markov_original(model: cvasoccer.Model, y_std: Array, count: int = 4) -> Array:
    """The model's C A^j K in original units: diag(σ_y) C A^j K diag(1/σ_y)."""
    s = np.diag(y_std)
    s_inv = np.diag(1.0 / y_std)
    return np.stack(
        [s @ model.C @ np.linalg.matrix_power(model.A, j) @ model.K @ s_inv for j in range(count)]
    )


def log_det_cov(err: Array) -> float:
    sign, value = np.linalg.slogdet(np.cov(err.T))
    assert sign > 0
    return float(value)


def nrmse_fit(y: Array, y_hat: Array) -> Array:
    """MATLAB's fit: 100 (1 − ‖y − ŷ‖ / ‖y − ȳ‖) per column."""
    return np.asarray(
        100.0 * (1.0 - np.linalg.norm(y - y_hat, axis=0) / np.linalg.norm(y - y.mean(0), axis=0)),
        dtype=np.float64,
    )


# The noise path: K ----------------------------------------------------------------------------


@pytest.mark.parametrize("gain", ["regression", "riccati"])
def test_noise_markov_parameters_match_the_true_kalman_gain(
    gain: Literal["regression", "riccati"],
) -> None:
    sys = two_state()
    u, y, _ = record(sys, 3000, np.random.default_rng(0))
    model = cvasoccer.identify(u, y, gain=gain)
    assert model.order == 2
    assert model.K.shape == (2, 3) and model.Q.shape == (2, 2) and model.S.shape == (2, 3)
    # The scaling the model was fitted on is the training data's population deviation.
    y_std = y.std(axis=0)
    scaling = json.loads(model.to_json())["model"]["scaling"]
    np.testing.assert_allclose(scaling["y_std"], y_std, rtol=1e-12)
    truth = sys.noise_markov()
    est = noise_markov_original(model, y_std)
    rel = np.linalg.norm(est - truth) / np.linalg.norm(truth)
    # Over 30 seeds at N = 3000 this is 0.035-0.091 (regression) and 0.036-0.094 (riccati), and
    # it shrinks as 1/√N (0.062 → 0.035 → 0.014 at N = 3000, 12000, 48000): sampling error.
    # Forgetting the σ_y conversion gives 0.20-0.25, K = 0 gives 1.
    assert rel < 0.15
    # Each Markov parameter on its own, entrywise: the largest entry error over 30 seeds is
    # 0.038 (0.026-0.030 here), against entries of up to 0.4.
    for j in range(4):
        np.testing.assert_allclose(est[j], truth[j], atol=0.06)
    # The innovation covariance in original units (relative error 0.020-0.063 over 30 seeds).
    r_orig = np.diag(y_std) @ model.R @ np.diag(y_std)
    assert np.linalg.norm(r_orig - sys.r) / np.linalg.norm(sys.r) < 0.12


# Held-out prediction ---------------------------------------------------------------------------


def test_held_out_one_step_prediction_is_as_good_as_the_true_predictor() -> None:
    sys = two_state()
    rng = np.random.default_rng(4)
    u, y, _ = record(sys, 5000, rng)
    model = cvasoccer.identify(u, y)
    u_new, y_new, e_new = record(sys, 5000, rng)  # a fresh record from x(0) = 0
    pred = model.predict(u_new, y_new)
    # Both estimators predict from the first full past on; the Kalman recursion starts there.
    first = model.lag
    assert np.isnan(pred[:first]).all() and not np.isnan(pred[first:]).any()
    assert first < 20
    # Skip the first rows (the predictor's poles are below 0.5, so 20 rows is ample).
    true_ld = log_det_cov(e_new[20:])
    gap = log_det_cov((y_new - pred)[20:]) - true_ld
    # Measured 0.001-0.008 over 20 seeds; below zero only by sampling luck (min seen +0.001).
    assert -0.01 < gap < 0.05
    # The paper's finite window is a little worse but still close (0.008-0.018 over 20 seeds).
    window = model.with_estimator("window").predict(u_new, y_new)
    gap_window = log_det_cov((y_new - window)[20:]) - true_ld
    assert -0.01 < gap_window < 0.05


# compare() -------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def noisy_three_state() -> tuple[System, Array, Array, Array, Array, Array]:
    """A 3-state system with innovation σ = 0.2: training (u, y) and held-out (u, y, e)."""
    sys = three_state(noise=0.2)
    rng = np.random.default_rng(0)
    u, y, _ = record(sys, 3000, rng)
    u_new, y_new, e_new = record(sys, 2000, rng)
    return sys, u, y, u_new, y_new, e_new


def test_compare_fit_of_the_true_order_is_high_and_beats_order_one(
    noisy_three_state: tuple[System, Array, Array, Array, Array, Array],
) -> None:
    _, u, y, u_new, y_new, e_new = noisy_three_state
    model = cvasoccer.identify(u, y)
    small = cvasoccer.identify(u, y, max_order=1)
    assert model.order == 3 and small.order == 1
    res = model.compare(u_new, y_new)
    res_small = small.compare(u_new, y_new)
    fit, fit_small = np.asarray(res["fit"]), np.asarray(res_small["fit"])
    # The true predictor's fit on this record: its one-step error is e.
    fit_true = nrmse_fit(y_new, y_new - e_new)
    # Over 10 seeds the identified model's fit is within 0.05 points of the truth's
    # (92.4-93.3 % and 84.5-86.0 % per output); the order-1 model's is 40-84 % and 16-21 %.
    np.testing.assert_allclose(fit, fit_true, atol=0.5)
    assert np.all(fit > [90.0, 80.0])
    assert np.all(fit > fit_small + 5.0)
    # Noise-free simulation cannot use the measured outputs: below the one-step fit on noisy
    # data (by 7.5 and 1.5 points here), and the 5-step fit lies in between.
    fit_sim = np.asarray(res["fit_simulation"])
    assert np.all(fit_sim < fit - 0.5)
    fit5 = np.asarray(model.compare(u_new, y_new, steps=5)["fit"])
    assert np.all(fit5 < fit) and np.all(fit5 > fit_sim)


def test_compare_returns_its_predictions_and_the_fit_is_their_nrmse(
    noisy_three_state: tuple[System, Array, Array, Array, Array, Array],
) -> None:
    _, u, y, u_new, y_new, _ = noisy_three_state
    model = cvasoccer.identify(u, y)
    n_rows, q = y_new.shape
    for steps in (1, 3):
        res = model.compare(u_new, y_new, steps=steps)
        assert set(res) == {"fit", "fit_simulation", "predicted", "simulated", "first_row", "steps"}
        assert res["steps"] == steps and res["first_row"] == steps - 1
        predicted, simulated = np.asarray(res["predicted"]), np.asarray(res["simulated"])
        assert predicted.shape == simulated.shape == (n_rows, q)
        assert np.asarray(res["fit"]).shape == np.asarray(res["fit_simulation"]).shape == (q,)
        first = int(res["first_row"])
        assert np.isnan(predicted[:first]).all() and not np.isnan(predicted[first:]).any()
        np.testing.assert_allclose(
            res["fit"], nrmse_fit(y_new[first:], predicted[first:]), rtol=1e-12
        )
        np.testing.assert_allclose(
            res["fit_simulation"], nrmse_fit(y_new[first:], simulated[first:]), rtol=1e-12
        )
        # The simulation starts from the least-squares initial state of the simulation form.
        x0 = model.estimate_x0(u_new, y_new, form="simulation")
        np.testing.assert_allclose(simulated, model.simulate(u_new, x0=x0), rtol=1e-12)
        # The prediction starts from an estimated state, predict() from zero: they meet once
        # the predictor's transient has died out.
        np.testing.assert_allclose(
            predicted[50:], model.predict(u_new, y_new, steps=steps)[50:], atol=1e-4
        )


def test_compare_and_residuals_name_a_nan_and_check_arguments(
    noisy_three_state: tuple[System, Array, Array, Array, Array, Array],
) -> None:
    _, u, y, u_new, y_new, _ = noisy_three_state
    model = cvasoccer.identify(u, y)
    bad = y_new[:500].copy()
    bad[321, 1] = np.nan
    with pytest.raises(cvasoccer.NonFiniteError, match="row 321, column 1"):
        model.compare(u_new[:500], bad)
    with pytest.raises(cvasoccer.NonFiniteError, match="row 321, column 1"):
        model.residuals(u_new[:500], bad)
    with pytest.raises(cvasoccer.NonFiniteError, match="row 321, column 1"):
        model.estimate_x0(u_new[:500], bad)
    with pytest.raises(ValueError, match="steps"):
        model.compare(u_new, y_new, steps=0)
    with pytest.raises(ValueError, match="max_lag"):
        model.residuals(u_new, y_new, max_lag=0)
    with pytest.raises(ValueError, match="samples"):
        model.estimate_x0(u_new, y_new, samples=0)
    with pytest.raises(cvasoccer.ShapeError, match="outputs"):
        model.compare(u_new, y_new[:, :1])
    with pytest.raises(cvasoccer.ShapeError, match="rows"):
        model.compare(u_new, y_new[:-1])
    with pytest.raises(cvasoccer.InvalidInputError, match="max_lag.*104 residuals.*gives"):
        model.residuals(u_new[:30], y_new[:30], max_lag=25)
    with pytest.raises(cvasoccer.InvalidInputError, match="steps.*fewer than 2 predicted rows"):
        model.compare(u_new[:30], y_new[:30], steps=40)


# residuals() -----------------------------------------------------------------------------------


@pytest.mark.parametrize(("system", "true_order"), [(two_state, 2), (three_state, 3)])
def test_residuals_are_white_for_the_true_order_and_not_one_order_below(
    system: Callable[[], System], true_order: int
) -> None:
    sys = system()
    rng = np.random.default_rng(1)
    u, y, _ = record(sys, 3000, rng)
    u_new, y_new, _ = record(sys, 2000, rng)
    model = cvasoccer.identify(u, y)
    small = cvasoccer.identify(u, y, max_order=true_order - 1)
    assert model.order == true_order and small.order == true_order - 1
    res, res_small = model.residuals(u_new, y_new), small.residuals(u_new, y_new)
    q, m = y.shape[1], u.shape[1]
    # Over 8 seeds the right model's portmanteau statistic is 85-135 (limit 135.8, 100 dof) for
    # the 3-state system and 225-263 (limit 277.3, 225 dof) for the 2-state one; one order
    # too few gives 3000-6000 and 1450-1680.
    assert res["white"] is True and res["portmanteau"] < res["portmanteau_limit"]
    assert res_small["white"] is False and res_small["portmanteau"] > 5 * res_small["portmanteau_limit"]
    assert res["portmanteau_dof"] == q * q * 25
    # Input independence: cross-correlations peak at 0.060-0.084 (limit 0.087-0.093) for the
    # right model and at 0.44-0.77 for the small one.
    assert res["independent"] is True and res["cross_max"] < res["cross_limit"]
    assert res_small["independent"] is False and res_small["cross_max"] > 3 * res_small["cross_limit"]
    for r in (res, res_small):
        assert r["samples"] == len(y_new) and r["max_lag"] == 25
        assert r["outputs"] == list(range(q)) and r["inputs"] == list(range(m))
        # The 99 % band of a white sequence's sample correlation.
        assert r["band"] == pytest.approx(2.576 / np.sqrt(r["samples"]), rel=1e-4)
        assert r["cross_max"] == pytest.approx(float(np.abs(r["cross_correlation"]).max()))
        assert r["cross_limit"] > r["band"]


def test_residual_statistics_follow_their_definitions(
    noisy_three_state: tuple[System, Array, Array, Array, Array, Array],
) -> None:
    _, u, y, u_new, y_new, _ = noisy_three_state
    model = cvasoccer.identify(u, y)
    max_lag = 10
    res = model.residuals(u_new, y_new, max_lag=max_lag)
    q, m = y.shape[1], u.shape[1]
    np.testing.assert_array_equal(res["lags"], np.arange(max_lag + 1))
    np.testing.assert_array_equal(res["cross_lags"], np.arange(-max_lag, max_lag + 1))
    auto, cross = np.asarray(res["autocorrelation"]), np.asarray(res["cross_correlation"])
    assert auto.shape == (max_lag + 1, q, q) and cross.shape == (2 * max_lag + 1, m, q)
    # The residuals are compare()'s one-step errors.
    err = y_new - np.asarray(model.compare(u_new, y_new)["predicted"])
    n_rows = len(err)
    ec = err - err.mean(0)
    cov = [ec[: n_rows - k].T @ ec[k:] / n_rows for k in range(max_lag + 1)]  # E e(t) e(t+k)'
    sd = np.sqrt(np.diag(cov[0]))
    np.testing.assert_allclose(auto, np.stack(cov) / np.outer(sd, sd), atol=1e-12)
    np.testing.assert_allclose(np.diagonal(auto[0]), 1.0, rtol=1e-12)
    # Hosking's portmanteau statistic N² Σ_k tr(C_k' C_0⁻¹ C_k C_0⁻¹) / (N − k).
    c0_inv = np.linalg.inv(cov[0])
    hosking = n_rows**2 * sum(
        np.trace(cov[k].T @ c0_inv @ cov[k] @ c0_inv) / (n_rows - k) for k in range(1, max_lag + 1)
    )
    assert res["portmanteau"] == pytest.approx(hosking, rel=1e-10)
    dof = res["portmanteau_dof"]
    assert dof == q * q * max_lag
    # The limit is the χ² 99 % quantile (Wilson-Hilferty, within 0.1 % of the exact one).
    z = 2.3263478740408408  # the standard normal 99 % quantile
    wilson_hilferty = dof * (1.0 - 2.0 / (9 * dof) + z * np.sqrt(2.0 / (9 * dof))) ** 3
    assert res["portmanteau_limit"] == pytest.approx(wilson_hilferty, rel=1e-3)
    assert res["white"] == (res["portmanteau"] < res["portmanteau_limit"])
    # Cross-correlation at lag k: corr(u(t − k), e(t)) (positive k: the input leads).
    uc = u_new - u_new.mean(0)
    su = uc.std(0)
    for i, k in enumerate(range(-max_lag, max_lag + 1)):
        if k >= 0:
            expected = uc[: n_rows - k].T @ ec[k:] / n_rows
        else:
            expected = uc[-k:].T @ ec[: n_rows + k] / n_rows
        np.testing.assert_allclose(cross[i], expected / np.outer(su, sd), atol=1e-12)
    assert res["independent"] == (res["cross_max"] < res["cross_limit"])


# estimate_x0() ---------------------------------------------------------------------------------


def test_estimate_x0_recovers_the_state_of_a_noise_free_simulation() -> None:
    sys = two_state()
    rng = np.random.default_rng(2)
    u, y, _ = record(sys, 3000, rng)
    model = cvasoccer.identify(u, y)
    u_new = held_inputs(300, 2, rng)
    x0_true = np.array([1.5, -2.0])  # the training states' deviations are about 1.0 and 1.2
    y_sim = model.simulate(u_new, x0=x0_true)
    # The initial state matters: it moves the first outputs by several units.
    assert np.abs(y_sim - model.simulate(u_new))[0].max() > 1.0
    # The simulation's state, and — the data being noise-free, so every innovation zero — the
    # predictor's too, whatever the number of rows used (errors measured ~4e-16).
    for form in ("simulation", "predictor"):
        for samples in (None, 10, 300):
            x0 = model.estimate_x0(u_new, y_sim, form=form, samples=samples)
            np.testing.assert_allclose(x0, x0_true, rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(
        model.estimate_x0(u_new, model.simulate(u_new), form="simulation"), 0.0, atol=1e-9
    )
    with pytest.raises(cvasoccer.NonFiniteError, match="x0"):
        model.simulate(u_new, x0=[np.nan, 0.0])


# missing="split" -------------------------------------------------------------------------------


def test_missing_split_identifies_the_model_of_the_two_segments() -> None:
    sys = two_state()
    u, y, _ = record(sys, 4000, np.random.default_rng(3))
    explicit = cvasoccer.identify([(u[:1800], y[:1800]), (u[1850:], y[1850:])])
    assert explicit.gaps == []
    full_nan = y.copy()
    full_nan[1800:1850] = np.nan
    one_column = y.copy()
    one_column[1800:1850, 1] = np.nan
    u_nan = u.copy()
    u_nan[1800:1850, 0] = np.nan
    for uu, yy in ((u, full_nan), (u, one_column), (u_nan, y)):
        split = cvasoccer.identify(uu, yy, missing="split")
        assert split.gaps == [(1800, 1850)]
        assert (split.order, split.lag, split.search_lag) == (
            explicit.order,
            explicit.lag,
            explicit.search_lag,
        )
        np.testing.assert_allclose(
            np.sort_complex(split.poles()), np.sort_complex(explicit.poles()), rtol=1e-9, atol=1e-9
        )
        # Basis-free: the input and the noise paths' Markov parameters, and R.
        for j in range(1, 5):
            np.testing.assert_allclose(
                split.markov_parameter(j), explicit.markov_parameter(j), rtol=1e-9, atol=1e-12
            )
        ones = np.ones(y.shape[1])
        np.testing.assert_allclose(
            noise_markov_original(split, ones), noise_markov_original(explicit, ones), atol=1e-9
        )
        np.testing.assert_allclose(split.R, explicit.R, rtol=1e-9)
    # Gaps at both ends and several in the middle.
    ends = y.copy()
    ends[:10] = np.nan
    ends[100] = np.nan
    ends[2000:2003, 2] = np.nan
    ends[-5:] = np.nan
    assert cvasoccer.identify(u, ends, missing="split").gaps == [
        (0, 10),
        (100, 101),
        (2000, 2003),
        (3995, 4000),
    ]
    # The default refuses the NaN and names where it is.
    with pytest.raises(cvasoccer.NonFiniteError, match="row 1800, column 0"):
        cvasoccer.identify(u, full_nan)
    with pytest.raises(cvasoccer.NonFiniteError, match="in u .*row 1800"):
        cvasoccer.identify(u_nan, y)
    # Only NaN is missing: an infinity is still an error, and nothing left is an error.
    inf = y.copy()
    inf[7, 0] = np.inf
    with pytest.raises(cvasoccer.NonFiniteError, match="row 7"):
        cvasoccer.identify(u, inf, missing="split")
    with pytest.raises(cvasoccer.ShapeError, match="missing"):
        cvasoccer.identify(u, np.full_like(y, np.nan), missing="split")
    with pytest.raises(ValueError, match="missing"):
        cvasoccer.identify(u, y, missing="drop")  # type: ignore[arg-type]


# The two state estimators ----------------------------------------------------------------------


def test_both_estimators_predict_from_the_first_full_past_and_differ_after_it() -> None:
    sys = two_state()
    rng = np.random.default_rng(5)
    u, y, _ = record(sys, 3000, rng)
    kalman = cvasoccer.identify(u, y)
    window = kalman.with_estimator("window")
    assert (kalman.estimator_kind, window.estimator_kind) == ("kalman", "window")
    assert window.with_estimator("kalman").estimator_kind == "kalman"
    np.testing.assert_array_equal(window.A, kalman.A)
    np.testing.assert_array_equal(window.K, kalman.K)
    assert window.lag == kalman.lag
    u_new, y_new, _ = record(sys, 300, rng)
    for steps in (1, 3):
        pw = window.predict(u_new, y_new, steps=steps)
        pk = kalman.predict(u_new, y_new, steps=steps)
        blank = window.lag + steps - 1
        assert np.isnan(pw[:blank]).all() and not np.isnan(pw[blank:]).any()
        # The Kalman recursion starts from the window estimate of the first full past.
        assert np.isnan(pk[:blank]).all() and not np.isnan(pk[blank:]).any()
        np.testing.assert_allclose(pk[blank], pw[blank], rtol=1e-9, atol=1e-12)
        # Two estimates of the same state: near each other, not equal (max gap ~0.02 here,
        # against one-step errors of ~0.03).
        gap = np.abs(pw - pk)[blank:].max()
        assert 1e-6 < gap < 0.1
    # The kind survives JSON.
    assert cvasoccer.Model.from_json(window.to_json()).estimator_kind == "window"
    with pytest.raises(cvasoccer.InvalidInputError, match="estimator"):
        kalman.with_estimator("bogus")  # type: ignore[arg-type]


# A diverging simulation and a broken scaling ---------------------------------------------------


def test_simulating_an_unstable_model_raises_and_a_zero_deviation_is_rejected() -> None:
    sys = two_state()
    rng = np.random.default_rng(6)
    u, y, _ = record(sys, 3000, rng)
    model = cvasoccer.identify(u, y)
    doc = json.loads(model.to_json())
    a_doc = doc["model"]["a"]
    a = np.asarray(a_doc["data"], dtype=np.float64).reshape(a_doc["rows"], a_doc["cols"])
    np.testing.assert_array_equal(a, model.A)
    lam, vec = np.linalg.eig(a)
    assert np.all(lam.imag == 0.0)
    big = int(np.argmax(np.abs(lam)))
    lam = lam.real.copy()
    lam[big] = 1.5 * np.sign(lam[big])
    a_doc["data"] = (vec.real @ np.diag(lam) @ np.linalg.inv(vec.real)).ravel().tolist()
    unstable = cvasoccer.Model.from_json(json.dumps(doc))
    assert np.abs(unstable.poles()).max() == pytest.approx(1.5, rel=1e-9)
    # A short run is fine and grows like 1.5^t: the free response C A^t x0 is the difference
    # of two simulations (the inputs' part cancels).
    u_new = held_inputs(60, 2, rng)
    x0 = np.array([1.0, 1.0])
    free = unstable.simulate(u_new, x0=x0) - unstable.simulate(u_new)
    assert np.isfinite(free).all()
    np.testing.assert_allclose(free[50:] / free[49:-1], 1.5, rtol=1e-6)
    # A long one overflows: refused, with the reason (it diverged at row 568 here).
    with pytest.raises(cvasoccer.NumericalError, match=r"diverged at row \d+.*spectral radius 1\.5"):
        unstable.simulate(held_inputs(2000, 2, rng))
    # A scaling with a zero standard deviation is not a model.
    for key, channel in (("y_std", 1), ("u_std", 0)):
        broken = json.loads(model.to_json())
        broken["model"]["scaling"][key][channel] = 0.0
        with pytest.raises(cvasoccer.InvalidInputError, match="standard deviation 0"):
            cvasoccer.Model.from_json(json.dumps(broken))

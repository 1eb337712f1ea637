"""Plotting helpers: the artists drawn carry the model's and the frame's numbers."""

from __future__ import annotations

import sys

import matplotlib

matplotlib.use("Agg")

import numpy as np
import numpy.typing as npt
import pytest
from matplotlib.figure import Figure, SubFigure
from matplotlib.image import AxesImage
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Polygon, Rectangle

import cvasoccer
from cvasoccer.plotting import (
    plot_compare,
    plot_prediction_errors,
    plot_residuals,
    plot_search,
    show_frame,
)


@pytest.fixture(scope="module")
def data() -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    # Two outputs of a second-order system driven by a random binary input.
    rng = np.random.default_rng(0)
    n = 600
    u = rng.choice([-1.0, 1.0], size=(n, 1))
    x = np.zeros(2)
    y = np.empty((n, 2))
    a = np.array([[0.9, 0.2], [-0.2, 0.7]])
    for t in range(n):
        y[t] = x + 0.05 * rng.standard_normal(2)
        x = a @ x + np.array([1.0, 0.5]) * u[t, 0]
    return u, y


@pytest.fixture(scope="module")
def model(data: tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]) -> cvasoccer.Model:
    return cvasoccer.identify(*data, max_lag=3)


def test_plot_search_draws_every_lag_and_marks_the_choice(model: cvasoccer.Model) -> None:
    fig = plot_search(model)
    assert isinstance(fig, Figure)
    table = model.table
    lags = np.unique(table["lag"])
    for ax, key in zip(fig.axes, ("log_det_r", "criterion"), strict=True):
        lines = [ln for ln in ax.get_lines() if str(ln.get_label()).startswith("l = ")]
        assert [ln.get_label() for ln in lines] == [f"l = {lag}" for lag in lags]
        for ln, lag in zip(lines, lags, strict=True):
            rows = table["lag"] == lag
            np.testing.assert_array_equal(ln.get_xdata(), table["order"][rows])
            np.testing.assert_array_equal(ln.get_ydata(), table[key][rows])
        # The table is the lag search's: the star marks the search's (l, n).
        (star,) = [ln for ln in ax.get_lines() if str(ln.get_label()).startswith("selected")]
        assert star.get_label() == f"selected (l = {model.search_lag}, n = {model.search_order})"
        np.testing.assert_array_equal(np.asarray(star.get_xdata()), [model.search_order])
        chosen = (table["lag"] == model.search_lag) & (table["order"] == model.search_order)
        np.testing.assert_array_equal(np.asarray(star.get_ydata()), table[key][chosen])
    # The selected order minimises the criterion on the chosen lag's curve.
    rows = table["lag"] == model.search_lag
    assert table["order"][rows][np.argmin(table["criterion"][rows])] == model.search_order


def test_plot_prediction_errors_are_y_minus_one_step_prediction(
    data: tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]], model: cvasoccer.Model
) -> None:
    u, y = data
    fig = plot_prediction_errors(model, u, y, channels=[1], names=["x1", "x2"])
    assert len(fig.axes) == 1
    (line,) = [ln for ln in fig.axes[0].get_lines() if ln.get_label() == "x2"]
    expected = y[:, 1] - model.predict(u, y)[:, 1]
    np.testing.assert_array_equal(line.get_ydata(), expected)
    np.testing.assert_array_equal(line.get_xdata(), np.arange(len(y)))
    err = np.asarray(line.get_ydata(), dtype=np.float64)
    valid = err[np.isfinite(err)]
    assert len(valid) > 550
    # One-step errors of a well identified model are near the measurement noise (0.05).
    assert float(np.sqrt(np.mean(valid**2))) < 0.1
    assert "1-step" in fig.axes[0].get_title()
    both = plot_prediction_errors(model, u, y, steps=2)
    assert len(both.axes) == 2 and "2-step" in both.axes[0].get_title()


def test_plot_prediction_errors_rejects_bad_channels(
    data: tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]], model: cvasoccer.Model
) -> None:
    u, y = data
    with pytest.raises(cvasoccer.InvalidInputError, match="channels"):
        plot_prediction_errors(model, u, y, channels=[2])
    with pytest.raises(cvasoccer.InvalidInputError, match="channels"):
        plot_prediction_errors(model, u, y, channels=[])
    with pytest.raises(cvasoccer.ShapeError, match="names"):
        plot_prediction_errors(model, u, y, names=["only one"])
    with pytest.raises(cvasoccer.ShapeError):
        plot_prediction_errors(model, u, y[:, :1])
    with pytest.raises(cvasoccer.InvalidInputError, match="Model"):
        plot_search("not a model")  # type: ignore[arg-type]


def test_plot_compare_draws_measured_predicted_and_simulated_per_output(
    data: tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]], model: cvasoccer.Model
) -> None:
    u, y = data
    res = model.compare(u, y, steps=2)
    fig = plot_compare(res, y, names=["x1", "x2"])
    assert isinstance(fig, Figure) and len(fig.axes) == 2
    for c, ax in enumerate(fig.axes):
        lines = ax.get_lines()
        assert len(lines) == 3
        measured, predicted, simulated = lines
        assert measured.get_label() == "measured"
        assert predicted.get_label() == f"2-step prediction (fit {res['fit'][c]:.1f} %)"
        assert simulated.get_label() == f"simulation (fit {res['fit_simulation'][c]:.1f} %)"
        np.testing.assert_array_equal(measured.get_ydata(), y[:, c])
        np.testing.assert_array_equal(predicted.get_ydata(), res["predicted"][:, c])
        np.testing.assert_array_equal(simulated.get_ydata(), res["simulated"][:, c])
        np.testing.assert_array_equal(measured.get_xdata(), np.arange(len(y)))
        assert ax.get_ylabel() == ["x1", "x2"][c]
        legend = ax.get_legend()
        assert legend is not None and len(legend.get_texts()) == 3
    # The first steps − 1 rows have no prediction: drawn as a gap.
    assert np.isnan(np.asarray(fig.axes[0].get_lines()[1].get_ydata())[:1]).all()
    # One channel: one panel; into a given axes: that axes, its figure returned.
    one = plot_compare(res, y, channel=1)
    assert len(one.axes) == 1
    np.testing.assert_array_equal(one.axes[0].get_lines()[0].get_ydata(), y[:, 1])
    host = Figure()
    ax = host.add_subplot()
    assert plot_compare(res, y, ax, channel=0) is host
    assert len(ax.get_lines()) == 3 and len(host.axes) == 1
    sub = host.subfigures(1, 1)
    assert isinstance(sub, SubFigure)
    sub_ax = sub.add_subplot()
    assert plot_compare(res, y, sub_ax, channel=0) is host


def test_plot_compare_checks_its_input(
    data: tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]], model: cvasoccer.Model
) -> None:
    u, y = data
    res = model.compare(u, y)
    with pytest.raises(cvasoccer.InvalidInputError, match="channel"):
        plot_compare(res, y, Figure().add_subplot())  # two outputs, one axes
    with pytest.raises(cvasoccer.InvalidInputError, match="channel"):
        plot_compare(res, y, channel=2)
    with pytest.raises(cvasoccer.ShapeError, match="y must"):
        plot_compare(res, y[:-1])
    with pytest.raises(cvasoccer.ShapeError, match="names"):
        plot_compare(res, y, names=["one"])
    with pytest.raises(cvasoccer.InvalidInputError, match="Model.compare"):
        plot_compare(model.residuals(u, y), y)
    with pytest.raises(cvasoccer.InvalidInputError, match="Axes"):
        plot_compare(res, y, "axes", channel=0)  # type: ignore[arg-type]


def test_plot_residuals_draws_the_correlations_inside_their_band(
    data: tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]], model: cvasoccer.Model
) -> None:
    u, y = data
    res = model.residuals(u, y, max_lag=12)
    fig = plot_residuals(res)
    assert isinstance(fig, Figure) and len(fig.axes) == 2
    ax_auto, ax_cross = fig.axes
    band = res["band"]

    def horizontal(ax: object, label: str) -> list[float]:
        assert hasattr(ax, "get_lines")
        levels = []
        for ln in ax.get_lines():
            if str(ln.get_label()).lstrip("_") == label:
                y0, y1 = np.asarray(ln.get_ydata(), dtype=np.float64)
                assert y0 == y1
                levels.append(float(y0))
        return sorted(levels)

    # q = 2 outputs: two auto-correlation curves over lags 1..12, + the two band lines and zero.
    curves = [ln for ln in ax_auto.get_lines() if str(ln.get_label()).startswith("y[")]
    assert [ln.get_label() for ln in curves] == ["y[0]", "y[1]"]
    for i, ln in enumerate(curves):
        np.testing.assert_array_equal(ln.get_xdata(), np.arange(1, 13))
        np.testing.assert_array_equal(ln.get_ydata(), res["autocorrelation"][1:, i, i])
    assert len(ax_auto.get_lines()) == 2 + 3
    assert sorted(horizontal(ax_auto, "99 % band") + horizontal(ax_auto, "band")) == [-band, band]
    # m × q = 2 cross-correlation curves over lags −12..12, the band, zero and the limit lines.
    pairs = [ln for ln in ax_cross.get_lines() if str(ln.get_label()).startswith("u[")]
    assert [ln.get_label() for ln in pairs] == ["u[0] → y[0]", "u[0] → y[1]"]
    for i, ln in enumerate(pairs):
        np.testing.assert_array_equal(ln.get_xdata(), np.arange(-12, 13))
        np.testing.assert_array_equal(ln.get_ydata(), res["cross_correlation"][:, 0, i])
    assert len(ax_cross.get_lines()) == 2 + 3 + 2
    assert sorted(horizontal(ax_cross, "99 % band") + horizontal(ax_cross, "band")) == [-band, band]
    limit = res["cross_limit"]
    assert sorted(horizontal(ax_cross, "independence limit") + horizontal(ax_cross, "limit")) == [
        -limit,
        limit,
    ]
    # The verdicts are in the titles.
    white = "white" if res["white"] else "not white"
    independent = "independent" if res["independent"] else "not independent"
    assert f"auto-correlation: {white} " in ax_auto.get_title()
    assert f"cross-correlation: {independent} " in ax_cross.get_title()


def test_plot_residuals_titles_say_not_white_for_a_too_small_model(
    data: tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]],
) -> None:
    u, y = data
    small = cvasoccer.identify(u, y, max_lag=3, max_order=1)
    res = small.residuals(u, y)
    assert res["white"] is False
    host = Figure()
    axes = host.subplots(1, 2)
    assert plot_residuals(res, list(axes)) is host
    assert "auto-correlation: not white " in axes[0].get_title()
    assert "cross-correlation: not independent " in axes[1].get_title()
    with pytest.raises(cvasoccer.InvalidInputError, match="two axes"):
        plot_residuals(res, [axes[0]])
    with pytest.raises(cvasoccer.InvalidInputError, match="Model.residuals"):
        plot_residuals(small.compare(u, y))


def test_show_frame_draws_the_features_where_they_are() -> None:
    world = cvasoccer.Soccer(seed=0)
    frame, f = world.frame(0), world.features(0)
    assert f[20] == f[21] == f[22] == 1.0  # the kick-off view shows all three objects
    fig = show_frame(frame, f)
    ax = fig.axes[0]
    (image,) = [a for a in ax.get_children() if isinstance(a, AxesImage)]
    np.testing.assert_array_equal(np.asarray(image.get_array()), frame)
    assert tuple(image.get_extent()) == (0.0, 160.0, 120.0, 0.0)
    patches = {p.get_label(): p for p in ax.patches}
    ball, goal, robot = patches["ball"], patches["goal"], patches["robot"]
    assert isinstance(ball, Circle) and isinstance(goal, Polygon) and isinstance(robot, Rectangle)
    np.testing.assert_allclose(ball.center, f[0:2], rtol=1e-6)
    assert ball.radius == pytest.approx(float(f[3]))
    np.testing.assert_allclose(goal.get_xy()[:4], f[4:12].reshape(4, 2), rtol=1e-6)
    assert robot.get_width() == pytest.approx(float(f[18]))
    assert robot.get_height() == pytest.approx(float(f[19]))
    assert robot.get_x() + robot.get_width() / 2 == pytest.approx(float(f[15]))
    centres = {ln.get_label(): ln for ln in ax.get_lines() if isinstance(ln, Line2D)}
    np.testing.assert_allclose(np.asarray(centres["goal centre"].get_xdata()), [f[12]], rtol=1e-6)


def test_show_frame_skips_objects_out_of_view_and_checks_input() -> None:
    world = cvasoccer.Soccer(seed=0)
    f = world.features(1).copy()  # the passer sees the ball only
    assert f[20] == 1.0 and f[21] == f[22] == 0.0
    fig = show_frame(world.frame(1), f)
    assert [p.get_label() for p in fig.axes[0].patches] == ["ball"]
    assert len(show_frame(world.frame(1)).axes[0].patches) == 0
    with pytest.raises(cvasoccer.ShapeError):
        show_frame(np.zeros((10, 10), dtype=np.uint8))
    with pytest.raises(cvasoccer.InvalidInputError, match="uint8"):
        show_frame(np.zeros((10, 10, 3)))
    with pytest.raises(cvasoccer.ShapeError, match="23"):
        show_frame(world.frame(0), f[:20])


def test_missing_matplotlib_gives_a_clear_import_error(
    monkeypatch: pytest.MonkeyPatch, model: cvasoccer.Model
) -> None:
    monkeypatch.setitem(sys.modules, "matplotlib.figure", None)
    with pytest.raises(ImportError, match=r"pip install 'cvasoccer\[plot\]'"):
        plot_search(model)

"""Plotting helpers: the artists drawn carry the model's and the frame's numbers."""

from __future__ import annotations

import sys

import matplotlib

matplotlib.use("Agg")

import numpy as np
import numpy.typing as npt
import pytest
from matplotlib.figure import Figure
from matplotlib.image import AxesImage
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Polygon, Rectangle

import cvasoccer
from cvasoccer.plotting import plot_prediction_errors, plot_search, show_frame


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
        (star,) = [ln for ln in ax.get_lines() if str(ln.get_label()).startswith("selected")]
        np.testing.assert_array_equal(np.asarray(star.get_xdata()), [model.order])
        chosen = (table["lag"] == model.lag) & (table["order"] == model.order)
        np.testing.assert_array_equal(np.asarray(star.get_ydata()), table[key][chosen])
    # The selected order minimises the criterion on the chosen lag's curve.
    rows = table["lag"] == model.lag
    assert table["order"][rows][np.argmin(table["criterion"][rows])] == model.order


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


def test_show_frame_draws_the_features_where_they_are() -> None:
    world = cvasoccer.World(seed=0)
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
    world = cvasoccer.World(seed=0)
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

"""Plots of the identification and of what the cameras see (needs ``matplotlib``:
``pip install 'cvasoccer[plot]'``).

Every function returns a :class:`matplotlib.figure.Figure` built without ``pyplot``, so nothing
is shown or kept in a global state: save it with ``fig.savefig(...)`` or display it in a notebook.

>>> import numpy as np, cvasoccer
>>> from cvasoccer.plotting import plot_search, plot_prediction_errors, show_frame
>>> from cvasoccer.plotting import plot_compare, plot_residuals
>>> rng = np.random.default_rng(0)
>>> u = rng.choice([-1.0, 1.0], size=(400, 1))
>>> y = np.convolve(u[:, 0], [0.0, 1.0, 0.5], mode="full")[:400, None]
>>> y += 0.05 * rng.standard_normal(y.shape)
>>> model = cvasoccer.identify(u, y, max_lag=3)
>>> len(plot_search(model).axes)
2
>>> len(plot_prediction_errors(model, u, y).axes)
1
>>> len(plot_compare(model.compare(u, y), y).axes)
1
>>> len(plot_residuals(model.residuals(u, y, max_lag=10)).axes)
2
>>> world = cvasoccer.Soccer(seed=0)
>>> fig = show_frame(world.frame(0), world.features(0))
>>> sorted(p.get_label() for p in fig.axes[0].patches)
['ball', 'goal', 'robot']
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from cvasoccer.errors import InvalidInputError, ShapeError
from cvasoccer.identification import Model

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["plot_search", "plot_prediction_errors", "plot_compare", "plot_residuals", "show_frame"]

_MISSING = "cvasoccer.plotting needs matplotlib; install it with: pip install 'cvasoccer[plot]'"


def _new_figure(**kwargs: Any) -> Figure:
    try:
        from matplotlib.figure import Figure
    except ImportError as e:  # pragma: no cover - exercised by hiding matplotlib in a test
        raise ImportError(_MISSING) from e
    return Figure(**kwargs)


def _figure_of(ax: Any) -> Figure:
    """The figure an axes given by the caller is drawn in (the root one for a subfigure)."""
    try:
        from matplotlib.axes import Axes
        from matplotlib.figure import Figure
    except ImportError as e:  # pragma: no cover - exercised by hiding matplotlib in a test
        raise ImportError(_MISSING) from e
    if not isinstance(ax, Axes):
        raise InvalidInputError(f"ax must be a matplotlib Axes, got {type(ax).__name__}")
    fig = ax.figure
    return fig if isinstance(fig, Figure) else fig.figure


def _result(result: Any, keys: tuple[str, ...], what: str) -> Mapping[str, Any]:
    if not isinstance(result, Mapping):
        raise InvalidInputError(
            f"result must be the dict returned by {what}, got {type(result).__name__}"
        )
    missing = [k for k in keys if k not in result]
    if missing:
        raise InvalidInputError(f"result is not from {what}: it lacks {', '.join(missing)}")
    return result


def plot_search(model: Model) -> Figure:
    """The lag and order search: log|R̂| (left) and the criterion (right) against the order n,
    one line per lag l; the search's choice (``search_lag``, ``search_order``) is marked with a
    star (the returned model may then be refitted with another past length and order).
    """
    if not isinstance(model, Model):
        raise InvalidInputError(f"model must be a cvasoccer.Model, got {type(model).__name__}")
    table = model.table
    lags, orders = np.asarray(table["lag"]), np.asarray(table["order"])
    fig = _new_figure(figsize=(9.0, 3.6), layout="constrained")
    ax_r, ax_c = fig.subplots(1, 2)
    for key, ax, label in (
        ("log_det_r", ax_r, "log |R̂|"),
        ("criterion", ax_c, "criterion"),
    ):
        values = np.asarray(table[key], dtype=np.float64)
        for lag in np.unique(lags):
            rows = lags == lag
            ax.plot(orders[rows], values[rows], marker="o", markersize=3, label=f"l = {lag}")
        chosen = (lags == model.search_lag) & (orders == model.search_order)
        if chosen.any():
            ax.plot(
                orders[chosen],
                values[chosen],
                linestyle="none",
                marker="*",
                markersize=14,
                color="black",
                label=f"selected (l = {model.search_lag}, n = {model.search_order})",
            )
        ax.set_xlabel("order n")
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    ax_r.set_title("prediction error covariance")
    ax_c.set_title("order selection")
    ax_c.legend(fontsize="small")
    return fig


def plot_prediction_errors(
    model: Model,
    u: Any,
    y: Any,
    *,
    channels: Sequence[int] | None = None,
    names: Sequence[str] | None = None,
    steps: int = 1,
) -> Figure:
    """Prediction errors y(t) − ŷ(t) over time, one panel per output channel (the paper's Fig. 5).

    ``u`` (N × m) and ``y`` (N × q) are one recorded sequence in original units; ``channels``
    picks output columns (default: all), ``names`` labels them, ``steps`` is the prediction
    horizon (1: one-step errors). The first rows, without a full past, are not drawn.
    """
    if not isinstance(model, Model):
        raise InvalidInputError(f"model must be a cvasoccer.Model, got {type(model).__name__}")
    y_arr = np.asarray(y, dtype=np.float64)
    if y_arr.ndim == 1:
        y_arr = y_arr.reshape(-1, 1)
    pred = np.asarray(model.predict(u, y, steps=steps))
    q = model.n_outputs
    chans = list(range(q)) if channels is None else [int(c) for c in channels]
    if not chans:
        raise InvalidInputError("channels is empty")
    bad = [c for c in chans if not 0 <= c < q]
    if bad:
        raise InvalidInputError(f"channels must be in 0..{q}, got {bad}")
    if names is not None and len(names) != q:
        raise ShapeError(f"names must give one name per output channel ({q}), got {len(names)}")
    err = y_arr - pred
    t = np.arange(err.shape[0])
    fig = _new_figure(figsize=(8.0, 1.0 + 1.8 * len(chans)), layout="constrained")
    axes = fig.subplots(len(chans), 1, sharex=True, squeeze=False)[:, 0]
    for ax, c in zip(axes, chans, strict=True):
        name = names[c] if names is not None else f"y[{c}]"
        ax.plot(t, err[:, c], linewidth=0.8, label=name)
        ax.axhline(0.0, color="grey", linewidth=0.5)
        ax.set_ylabel("error")
        ax.set_title(f"{steps}-step prediction error of {name}", fontsize="medium")
    axes[-1].set_xlabel("time steps (1/30 s)")
    return fig


def plot_compare(
    result: Mapping[str, Any],
    y: Any,
    ax: Axes | None = None,
    *,
    channel: int | None = None,
    names: Sequence[str] | None = None,
) -> Figure:
    """Measured outputs against the model's predictions and noise-free simulation, from the
    dict returned by :meth:`Model.compare` (MATLAB's ``compare`` plot).

    ``y`` (N × q) is the measured record passed to ``compare``. One panel per output channel,
    or only ``channel``; with ``ax`` the one channel (``channel``, or the only output) is drawn
    into that axes and its figure returned. Legends carry the fit percentages; ``names`` labels
    the q outputs. Rows without a prediction (the first ``steps − 1``) are left blank.
    """
    keys = ("predicted", "simulated", "fit", "fit_simulation", "steps")
    res = _result(result, keys, "Model.compare")
    predicted = np.asarray(res["predicted"], dtype=np.float64)
    simulated = np.asarray(res["simulated"], dtype=np.float64)
    fit = np.asarray(res["fit"], dtype=np.float64).reshape(-1)
    fit_sim = np.asarray(res["fit_simulation"], dtype=np.float64).reshape(-1)
    y_arr = np.asarray(y, dtype=np.float64)
    if y_arr.ndim == 1:
        y_arr = y_arr.reshape(-1, 1)
    if predicted.ndim != 2 or simulated.shape != predicted.shape:
        raise ShapeError(
            f"result's predicted and simulated outputs must be N × q arrays of one shape, got "
            f"{predicted.shape} and {simulated.shape}"
        )
    q = predicted.shape[1]
    if y_arr.shape != predicted.shape:
        raise ShapeError(
            f"y must be the compared record, shape {predicted.shape}, got {y_arr.shape}"
        )
    if fit.shape != (q,) or fit_sim.shape != (q,):
        raise ShapeError(f"result's fit and fit_simulation must have {q} values")
    if names is not None and len(names) != q:
        raise ShapeError(f"names must give one name per output channel ({q}), got {len(names)}")
    if channel is not None and not 0 <= int(channel) < q:
        raise InvalidInputError(f"channel must be in 0..{q}, got {channel}")
    if ax is not None and channel is None and q != 1:
        raise InvalidInputError(
            f"drawing into one axes needs a channel (the result has {q} outputs)"
        )
    chans = list(range(q)) if channel is None else [int(channel)]
    if ax is None:
        fig = _new_figure(figsize=(8.0, 1.0 + 2.0 * len(chans)), layout="constrained")
        axes = list(fig.subplots(len(chans), 1, sharex=True, squeeze=False)[:, 0])
    else:
        fig = _figure_of(ax)
        axes = [ax]
    steps = int(res["steps"])
    t = np.arange(predicted.shape[0])
    for a, c in zip(axes, chans, strict=True):
        name = names[c] if names is not None else f"y[{c}]"
        a.plot(t, y_arr[:, c], color="black", linewidth=0.8, label="measured")
        pred_label = f"{steps}-step prediction (fit {fit[c]:.1f} %)"
        a.plot(t, predicted[:, c], linewidth=0.8, label=pred_label)
        a.plot(t, simulated[:, c], linewidth=0.8, label=f"simulation (fit {fit_sim[c]:.1f} %)")
        a.set_ylabel(name)
        a.set_title(f"{name}: measured and model output", fontsize="medium")
        a.legend(fontsize="small", loc="upper right")
    axes[-1].set_xlabel("time steps")
    return fig


def plot_residuals(result: Mapping[str, Any], ax: Sequence[Axes] | None = None) -> Figure:
    """Residual tests from the dict returned by :meth:`Model.residuals` (MATLAB's ``resid``
    plot): the auto-correlation of each output's one-step error over lags 1..M (left) and the
    cross-correlation of each input with each output's error over lags −M..M (right), both
    with the ±``band`` lines of a white sequence's 99 % band; the cross panel also marks the
    (wider, multiple-test) limit the independence verdict uses. Titles give the verdicts.

    With ``ax``, a pair of axes (auto, cross) to draw into; their figure is returned.
    """
    res = _result(
        result,
        (
            "lags",
            "cross_lags",
            "autocorrelation",
            "cross_correlation",
            "band",
            "white",
            "independent",
            "portmanteau",
            "portmanteau_limit",
            "cross_max",
            "cross_limit",
            "outputs",
            "inputs",
        ),
        "Model.residuals",
    )
    lags = np.asarray(res["lags"])
    cross_lags = np.asarray(res["cross_lags"])
    auto = np.asarray(res["autocorrelation"], dtype=np.float64)
    cross = np.asarray(res["cross_correlation"], dtype=np.float64)
    outputs, inputs = list(res["outputs"]), list(res["inputs"])
    q, m = len(outputs), len(inputs)
    if auto.shape != (len(lags), q, q) or cross.shape != (len(cross_lags), m, q):
        raise ShapeError(
            f"result's correlations have shapes {auto.shape} and {cross.shape}, expected "
            f"{(len(lags), q, q)} and {(len(cross_lags), m, q)}"
        )
    if ax is None:
        fig = _new_figure(figsize=(10.0, 3.6), layout="constrained")
        ax_auto, ax_cross = fig.subplots(1, 2)
    else:
        if len(ax) != 2:
            raise InvalidInputError(f"ax must be two axes (auto, cross), got {len(ax)}")
        ax_auto, ax_cross = ax
        fig = _figure_of(ax_auto)
        _figure_of(ax_cross)
    band = float(res["band"])
    positive = lags >= 1
    for i, ch in enumerate(outputs):
        ax_auto.plot(
            lags[positive], auto[positive, i, i], marker="o", markersize=3, label=f"y[{ch}]"
        )
    for j, u_ch in enumerate(inputs):
        for i, ch in enumerate(outputs):
            label = f"u[{u_ch}] → y[{ch}]"
            ax_cross.plot(cross_lags, cross[:, j, i], linewidth=0.9, label=label)
    limit = float(res["cross_limit"])
    for a in (ax_auto, ax_cross):
        # Labels starting with "_" stay out of the legend: one entry per pair of lines.
        for sign, name in ((1.0, "99 % band"), (-1.0, "_band")):
            a.axhline(sign * band, color="grey", linestyle="--", linewidth=0.8, label=name)
        a.axhline(0.0, color="grey", linewidth=0.5, label="_zero")
        a.set_xlabel("lag")
        a.grid(True, alpha=0.3)
    for sign, name in ((1.0, "independence limit"), (-1.0, "_limit")):
        ax_cross.axhline(sign * limit, color="red", linestyle=":", linewidth=0.8, label=name)
    white = "white" if res["white"] else "not white"
    statistic, bound = float(res["portmanteau"]), float(res["portmanteau_limit"])
    ax_auto.set_title(
        f"output auto-correlation: {white} (portmanteau {statistic:.1f}, limit {bound:.1f})",
        fontsize="medium",
    )
    independent = "independent" if res["independent"] else "not independent"
    ax_cross.set_title(
        f"input-error cross-correlation: {independent} "
        f"(max {float(res['cross_max']):.3f}, limit {limit:.3f})",
        fontsize="medium",
    )
    ax_auto.set_ylabel("correlation")
    ax_auto.legend(fontsize="small")
    ax_cross.legend(fontsize="small")
    return fig


def show_frame(frame: Any, features: Any = None) -> Figure:
    """A camera frame (H × W × 3 ``uint8``) with its image features drawn on: the ball's circle,
    the goal's corner polygon and centre, the other robot's width × height box around its
    centroid (each only when in view).

    ``features`` is a 23-value vector as returned by ``Soccer.features``; pixel coordinates have
    the origin at the top-left corner of the image.
    """
    img = np.asarray(frame)
    if img.ndim != 3 or img.shape[2] != 3:
        raise ShapeError(f"frame must be H × W × 3, got shape {img.shape}")
    if img.dtype != np.uint8:
        raise InvalidInputError(f"frame must be uint8, got dtype {img.dtype}")
    f = None
    if features is not None:
        f = np.asarray(features, dtype=np.float64)
        if f.shape != (23,):
            raise ShapeError(f"features must have 23 values, got shape {f.shape}")
    try:
        from matplotlib.patches import Circle, Polygon, Rectangle
    except ImportError as e:  # pragma: no cover - exercised by hiding matplotlib in a test
        raise ImportError(_MISSING) from e

    h, w = img.shape[:2]
    fig = _new_figure(figsize=(w / 40.0, h / 40.0), layout="constrained")
    ax = fig.subplots()
    # Extent in pixel-corner coordinates, so that feature coordinates land where they belong.
    ax.imshow(img, extent=(0.0, float(w), float(h), 0.0), interpolation="nearest")
    if f is not None:
        if f[20] > 0.5:
            cx, cy, _, r = f[0:4]
            ax.add_patch(Circle((cx, cy), r, fill=False, color="cyan", linewidth=1.5, label="ball"))
            ax.plot([cx], [cy], marker="+", color="cyan", label="ball centre")
        if f[21] > 0.5:
            corners = f[4:12].reshape(4, 2)
            ax.add_patch(
                Polygon(corners, closed=True, fill=False, color="magenta", linewidth=1.5, label="goal")
            )
            ax.plot([f[12]], [f[13]], marker="x", color="magenta", label="goal centre")
        if f[22] > 0.5:
            cx, cy, _, bw, bh = f[15:20]
            ax.add_patch(
                Rectangle(
                    (cx - bw / 2.0, cy - bh / 2.0),
                    bw,
                    bh,
                    fill=False,
                    color="yellow",
                    linewidth=1.5,
                    label="robot",
                )
            )
            ax.plot([cx], [cy], marker="+", color="yellow", label="robot centre")
    ax.set_xlim(0.0, float(w))
    ax.set_ylim(float(h), 0.0)
    ax.set_axis_off()
    return fig

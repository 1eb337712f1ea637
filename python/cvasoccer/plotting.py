"""Plots of the identification and of what the cameras see (needs ``matplotlib``:
``pip install 'cvasoccer[plot]'``).

Every function returns a :class:`matplotlib.figure.Figure` built without ``pyplot``, so nothing
is shown or kept in a global state: save it with ``fig.savefig(...)`` or display it in a notebook.

>>> import numpy as np, cvasoccer
>>> from cvasoccer.plotting import plot_search, plot_prediction_errors, show_frame
>>> rng = np.random.default_rng(0)
>>> u = rng.choice([-1.0, 1.0], size=(400, 1))
>>> y = np.convolve(u[:, 0], [0.0, 1.0, 0.5], mode="full")[:400, None]
>>> y += 0.05 * rng.standard_normal(y.shape)
>>> model = cvasoccer.identify(u, y, max_lag=3)
>>> len(plot_search(model).axes)
2
>>> len(plot_prediction_errors(model, u, y).axes)
1
>>> world = cvasoccer.World(seed=0)
>>> fig = show_frame(world.frame(0), world.features(0))
>>> sorted(p.get_label() for p in fig.axes[0].patches)
['ball', 'goal', 'robot']
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from cvasoccer.errors import InvalidInputError, ShapeError
from cvasoccer.identification import Model

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["plot_search", "plot_prediction_errors", "show_frame"]

_MISSING = "cvasoccer.plotting needs matplotlib; install it with: pip install 'cvasoccer[plot]'"


def _new_figure(**kwargs: Any) -> Figure:
    try:
        from matplotlib.figure import Figure
    except ImportError as e:  # pragma: no cover - exercised by hiding matplotlib in a test
        raise ImportError(_MISSING) from e
    return Figure(**kwargs)


def plot_search(model: Model) -> Figure:
    """The lag and order search: log|R̂| (left) and the criterion (right) against the order n,
    one line per lag l; the selected (l, n) is marked with a star.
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
        chosen = (lags == model.lag) & (orders == model.order)
        if chosen.any():
            ax.plot(
                orders[chosen],
                values[chosen],
                linestyle="none",
                marker="*",
                markersize=14,
                color="black",
                label=f"selected (l = {model.lag}, n = {model.order})",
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


def show_frame(frame: Any, features: Any = None) -> Figure:
    """A camera frame (H × W × 3 ``uint8``) with its image features drawn on: the ball's circle,
    the goal's corner polygon and centre, the other robot's width × height box around its
    centroid (each only when in view).

    ``features`` is a 23-value vector as returned by ``World.features``; pixel coordinates have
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

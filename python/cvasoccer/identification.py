"""Identification: canonical variate analysis with AIC order selection and the lag search.

>>> import numpy as np, cvasoccer
>>> rng = np.random.default_rng(0)
>>> u = rng.choice([-1.0, 0.0, 1.0], size=(2000, 1))
>>> x, y = 0.0, np.empty((2000, 1))
>>> for t in range(2000):          # y(t) = x(t) + noise, x(t+1) = 0.8 x(t) + u(t)
...     y[t, 0] = x + 0.1 * rng.standard_normal()
...     x = 0.8 * x + u[t, 0]
>>> model = cvasoccer.identify(u, y, max_lag=3)
>>> model.order
1
>>> bool(abs(model.poles()[0].real - 0.8) < 0.05)
True
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

from cvasoccer import _cvasoccer
from cvasoccer._validate import as_matrix, as_vector
from cvasoccer.errors import ShapeError

__all__ = ["identify", "Model", "Estimator"]

Segments = list[tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]]
Criterion = Literal["aic", "aicc", "bic"]
ParamCount = Literal["larimore", "full"]
LagRule = Literal["common_sample", "paper", "parsimonious"]
Method = Literal["future_inputs_removed", "paper_literal"]


def _segments(u: Any, y: Any) -> tuple[Segments, bool]:
    """Normalises (u, y) or a list of (u, y) pairs; returns the segments and whether one was given."""
    if y is None:
        if not isinstance(u, Sequence) or isinstance(u, np.ndarray):
            raise ShapeError("give u and y, or a list of (u, y) segments as the only argument")
        if len(u) == 0:
            raise ShapeError("the list of segments is empty")
        segs: Segments = []
        for i, seg in enumerate(u):
            if not isinstance(seg, Sequence) or len(seg) != 2:
                raise ShapeError(f"segment {i} must be a (u, y) pair")
            segs.append((as_matrix(f"u of segment {i}", seg[0]), as_matrix(f"y of segment {i}", seg[1])))
        return segs, False
    return [(as_matrix("u", u), as_matrix("y", y))], True


class Estimator:
    """Online state estimator: feed u(t), y(t) one step at a time, get the state μ(t+1).

    >>> import numpy as np, cvasoccer
    >>> rng = np.random.default_rng(1)
    >>> u = rng.choice([-1.0, 1.0], size=(500, 1)); y = np.cumsum(u, axis=0) * 0.1
    >>> y += 0.01 * rng.standard_normal(y.shape)
    >>> est = cvasoccer.identify(u, y, max_lag=2).estimator()
    >>> est.push(u[0], y[0]).shape == (est.state_dim,)
    True
    """

    def __init__(self, native: _cvasoccer.Estimator, m: int, q: int) -> None:
        self._native = native
        self._m = m
        self._q = q

    def push(self, u: Any, y: Any) -> npt.NDArray[np.float64]:
        """Consumes u(t) (length m) and y(t) (length q); returns μ(t+1)."""
        return self._native.push(as_vector("u", u, self._m), as_vector("y", y, self._q))

    def coast(self, u: Any) -> npt.NDArray[np.float64]:
        """Consumes u(t) for a step whose y(t) is missing (say, the object is out of view) and
        returns μ(t+1); the model's prediction :meth:`predict_output` stands in for y(t)."""
        return self._native.coast(as_vector("u", u, self._m))

    def predict_output(self, u: Any) -> npt.NDArray[np.float64]:
        """The model's prediction ŷ(t) = C μ(t) + D u(t) of the next output, given u(t)."""
        return self._native.predict_output(as_vector("u", u, self._m))

    @property
    def state(self) -> npt.NDArray[np.float64]:
        """The current state estimate."""
        return self._native.state

    @property
    def state_dim(self) -> int:
        """State dimension n."""
        return self._native.state_dim

    @property
    def is_ready(self) -> bool:
        """Whether l samples have arrived (before that the missing past is the mean)."""
        return self._native.is_ready

    def reset(self) -> None:
        """Forgets the past."""
        self._native.reset()


class Model:
    """An identified local predictive model x(t+1) = A x + B u, y = C x + D u (+ innovations).

    A, B, C, D and R act on the standardised scale (each channel minus its mean, divided by its
    standard deviation); ``predict``, ``states`` and ``simulate`` take and return original units.
    """

    def __init__(self, native: _cvasoccer.Model) -> None:
        self._native = native

    # Matrices ------------------------------------------------------------------------------
    @property
    def A(self) -> npt.NDArray[np.float64]:  # noqa: N802
        """State matrix (n × n)."""
        return self._native.A

    @property
    def B(self) -> npt.NDArray[np.float64]:  # noqa: N802
        """Input matrix (n × m kept inputs)."""
        return self._native.B

    @property
    def C(self) -> npt.NDArray[np.float64]:  # noqa: N802
        """Output matrix (q kept outputs × n)."""
        return self._native.C

    @property
    def D(self) -> npt.NDArray[np.float64]:  # noqa: N802
        """Feed-through (q × m)."""
        return self._native.D

    @property
    def R(self) -> npt.NDArray[np.float64]:  # noqa: N802
        """Innovation covariance (q × q)."""
        return self._native.R

    @property
    def estimator_matrix(self) -> npt.NDArray[np.float64]:
        """K in μ(t) = K p(t), p the standardised past [u(t-1..t-l); y(t-1..t-l)]."""
        return self._native.estimator_matrix

    # Scalars -------------------------------------------------------------------------------
    @property
    def order(self) -> int:
        """State dimension n chosen by the criterion."""
        return self._native.order

    @property
    def lag(self) -> int:
        """Lag l."""
        return self._native.lag

    @property
    def horizon(self) -> int:
        """Future horizon k."""
        return self._native.horizon

    @property
    def n_inputs(self) -> int:
        """Number of input channels m."""
        return self._native.n_inputs

    @property
    def n_outputs(self) -> int:
        """Number of output channels q."""
        return self._native.n_outputs

    @property
    def log_det_r(self) -> float:
        """log|R̂| on the standardised scale (the paper's lag rule reads its sign)."""
        return self._native.log_det_r

    @property
    def aic(self) -> float:
        """Criterion value of the selected (l, n)."""
        return self._native.aic

    @property
    def canonical_correlations(self) -> npt.NDArray[np.float64]:
        """Canonical correlations at the selected lag, largest first."""
        return self._native.canonical_correlations

    @property
    def dropped_inputs(self) -> list[int]:
        """Input channels dropped as constant."""
        return self._native.dropped_inputs

    @property
    def dropped_outputs(self) -> list[int]:
        """Output channels dropped as constant (predicted as their mean)."""
        return self._native.dropped_outputs

    @property
    def stop_reason(self) -> str:
        """Which rule ended the lag search."""
        return self._native.stop_reason

    @property
    def table(self) -> dict[str, npt.NDArray[Any]]:
        """Every (l, n) evaluated: ``lag, horizon, order, n_eff, params, log_det_r, criterion``."""
        return self._native.table

    # Analysis ------------------------------------------------------------------------------
    def poles(self) -> npt.NDArray[np.complex128]:
        """Eigenvalues of A (basis-invariant)."""
        return self._native.poles()

    def markov_parameter(self, j: int) -> npt.NDArray[np.float64]:
        """C A^(j-1) B for j ≥ 1, D for j = 0 (standardised scale; basis-invariant)."""
        if j < 0:
            raise ValueError(f"j must be >= 0, got {j}")
        return self._native.markov_parameter(j)

    def _check(self, segs: Segments) -> None:
        for i, (u, y) in enumerate(segs):
            if u.shape[1] != self.n_inputs or y.shape[1] != self.n_outputs:
                raise ShapeError(
                    f"segment {i}: the model has {self.n_inputs} inputs and {self.n_outputs} "
                    f"outputs, got u with {u.shape[1]} and y with {y.shape[1]} columns"
                )

    def predict(self, u: Any, y: Any = None, *, steps: int = 1) -> Any:
        """`steps`-ahead predictions of y in original units; rows without a full past are NaN.

        Give (u, y) arrays (returns one array) or a list of (u, y) segments (returns a list).
        """
        if steps < 1:
            raise ValueError(f"steps must be >= 1, got {steps}")
        segs, single = _segments(u, y)
        self._check(segs)
        out = self._native.predict_segments(segs, steps)
        return out[0] if single else out

    def states(self, u: Any, y: Any = None) -> Any:
        """The state μ(t) of every row (rows t < l use a past padded with the mean)."""
        segs, single = _segments(u, y)
        self._check(segs)
        out = self._native.states_segments(segs)
        return out[0] if single else out

    def simulate(self, u: Any, x0: Any = None) -> npt.NDArray[np.float64]:
        """Noise-free output (original units) driven by inputs u from state x0 (default 0)."""
        um = as_matrix("u", u)
        if um.shape[1] != self.n_inputs:
            raise ShapeError(f"u must have {self.n_inputs} columns, got {um.shape[1]}")
        x = None if x0 is None else as_vector("x0", x0, self.order)
        return self._native.simulate(um, x)

    def estimator(self) -> Estimator:
        """A fresh online state estimator."""
        return Estimator(self._native.estimator(), self.n_inputs, self.n_outputs)

    # Persistence ---------------------------------------------------------------------------
    def to_json(self) -> str:
        """The model and its search table as JSON."""
        return self._native.to_json()

    @classmethod
    def from_json(cls, s: str) -> Model:
        """A model from :meth:`to_json`."""
        return cls(_cvasoccer.Model.from_json(s))

    def __getstate__(self) -> str:
        return self.to_json()

    def __setstate__(self, state: str) -> None:
        self._native = _cvasoccer.Model.from_json(state)

    def __repr__(self) -> str:
        return repr(self._native)


def identify(
    u: Any,
    y: Any = None,
    *,
    max_lag: int = 5,
    horizon: int | None = None,
    max_order: int | None = None,
    criterion: Criterion = "aic",
    param_count: ParamCount = "larimore",
    lag_rule: LagRule = "common_sample",
    lag_tolerance: float = 0.1,
    method: Method = "future_inputs_removed",
) -> Model:
    """Identifies a state-space model of y driven by u by CVA, choosing the order and the lag.

    ``u`` (N × m) and ``y`` (N × q) are arrays (float32/float64/int, any memory order), or pass a
    list of ``(u, y)`` segments as the only argument: windows never straddle two segments.
    ``lag_rule="paper"`` and ``method="paper_literal"`` give the paper's recipe literally; the
    defaults compare lags on a common sample and remove the future inputs before the CCA, which
    predicts better (see the README). ``lag_rule="parsimonious"`` (what the experiments use)
    takes the smallest lag whose log|R̂| is within ``lag_tolerance`` nats per output of the best
    lag's, where AIC over thousands of windows keeps taking ``max_lag``.
    """
    segs, _ = _segments(u, y)
    return Model(
        _cvasoccer.identify_segments(
            segs,
            max_lag=max_lag,
            horizon=horizon,
            max_order=max_order,
            criterion=criterion,
            param_count=param_count,
            lag_rule=lag_rule,
            lag_tolerance=lag_tolerance,
            method=method,
        )
    )

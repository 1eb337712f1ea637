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
from cvasoccer._names import (
    Centre,
    Criterion,
    EstimatorKind,
    Gain,
    LagRule,
    Method,
    Missing,
    OrderRule,
    ParamCount,
    Past,
    X0Form,
)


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
    """Online state estimator: feed u(t), y(t) one step at a time, get the next state.

    With the model's default Kalman kind it runs the recursive predictor
    x̂(t+1) = A x̂ + B u + K (y − C x̂ − D u); :meth:`coast` is the time update alone, for a step
    whose y(t) is missing. With the window kind (the paper's) the state is J p(t) over the last
    l samples.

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
        """Consumes u(t) (length m) and y(t) (length q); returns the state that predicts y(t+1)."""
        return self._native.push(as_vector("u", u, self._m), as_vector("y", y, self._q))

    def coast(self, u: Any) -> npt.NDArray[np.float64]:
        """Consumes u(t) for a step whose y(t) is missing (say, the object is out of view) and
        returns the next state: the time update x̂ ← A x̂ + B u (Kalman kind), or the window with
        the prediction :meth:`predict_output` standing in for y(t) (window kind)."""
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
    """An identified model in innovation form x(t+1) = A x + B u + K ε, y = C x + D u + ε.

    A, B, C, D, K and R act on the standardised scale (each channel minus its mean, divided by its
    standard deviation); ``predict``, ``states``, ``simulate``, ``compare`` and ``residuals`` take
    and return original units. ``estimator_kind`` says how states are estimated from data: the
    recursive Kalman predictor (``"kalman"``, the default) or the paper's finite window
    μ(t) = J p(t) (``"window"``, see :meth:`with_estimator`).
    """

    def __init__(self, native: _cvasoccer.Model, gaps: list[tuple[int, int]] | None = None) -> None:
        self._native = native
        self.gaps: list[tuple[int, int]] = gaps or []
        """Row ranges (start, end) cut out as missing by ``identify(..., missing="split")``."""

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
    def K(self) -> npt.NDArray[np.float64]:  # noqa: N802
        """Steady-state Kalman gain (n × q) of the innovation form."""
        return self._native.K

    @property
    def Q(self) -> npt.NDArray[np.float64]:  # noqa: N802
        """Covariance of the state equation's residual (n × n)."""
        return self._native.Q

    @property
    def S(self) -> npt.NDArray[np.float64]:  # noqa: N802
        """Cross covariance of the state residual and the innovation (n × q)."""
        return self._native.S

    @property
    def estimator_matrix(self) -> npt.NDArray[np.float64]:
        """J in the window estimate μ(t) = J p(t), p the standardised past
        [u(t-1..t-l); y(t-1..t-l)]."""
        return self._native.estimator_matrix

    @property
    def estimator_kind(self) -> EstimatorKind:
        """How states are estimated from data: ``"kalman"`` or ``"window"``."""
        kind = self._native.estimator_kind
        return "window" if kind == "window" else "kalman"

    @property
    def search_lag(self) -> int:
        """The lag chosen by the lag rule: the paper's Table 1 quantity (``lag`` is the model's
        own past length, which equals it with ``past="search"``)."""
        return self._native.search_lag

    @property
    def search_order(self) -> int:
        """The order the lag rule chose at ``search_lag``."""
        return self._native.search_order

    @property
    def order_past(self) -> int:
        """The past length of the fit the order was chosen on: the VARX order p̂ with
        ``past="arx"`` (the search's lag should p̂'s windows not fit the segments), equal to
        ``lag`` unless a past factor lengthened the model's past (the order is chosen on p̂'s
        fit, then the model refitted at it with the longer past). A model saved before this was
        recorded reads its own ``lag``."""
        return self._native.order_past

    @property
    def past_criterion(self) -> npt.NDArray[np.float64]:
        """VARX AIC for past lengths p = 1, 2, … (empty unless ``past="arx"``)."""
        return self._native.past_criterion

    @property
    def order_criterion(self) -> npt.NDArray[np.float64]:
        """The order rule's criterion for orders n = 1, 2, … (the one-step
        ``innovation_criterion``, HQ by default, with the default ``order_rule="innovation"``,
        simulation AIC with ``"simulation"``, empty with ``"search"``; inf for an order not
        evaluated, past the search's stop, or whose simulation diverged)."""
        return self._native.order_criterion

    # Scalars -------------------------------------------------------------------------------
    @property
    def order(self) -> int:
        """State dimension n chosen by the criterion."""
        return self._native.order

    @property
    def lag(self) -> int:
        """Past length l of the model's state fit (and of its window estimator)."""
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
        """The lag search's criterion (``criterion``, AIC by default) at the (l, n) it chose,
        ``search_lag`` and ``search_order``, whatever the model's own past and order (the
        refit's, which the search never evaluated, or the order rule's). Raises
        ``NumericalError`` if the search table lacks that row."""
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

    def with_estimator(self, kind: EstimatorKind) -> Model:
        """The same model with another state estimator: ``"window"`` is the paper's finite past,
        ``"kalman"`` the recursive predictor."""
        return Model(self._native.with_estimator(kind), self.gaps)

    def estimate_x0(
        self, u: Any, y: Any, *, form: X0Form = "predictor", samples: int | None = None
    ) -> npt.NDArray[np.float64]:
        """Least-squares initial state (standardised state scale) from the first ``samples`` rows
        (default min(N, 200)): of the Kalman predictor's free response (``"predictor"``) or of
        the noise-free simulation (``"simulation"``, the state to pass to :meth:`simulate`)."""
        if samples is not None and samples < 1:
            raise ValueError(f"samples must be >= 1, got {samples}")
        segs, _ = _segments(u, y)
        self._check(segs)
        return self._native.estimate_x0(segs[0][0], segs[0][1], form, samples)

    def compare(self, u: Any, y: Any, *, steps: int = 1) -> dict[str, Any]:
        """Fit % (NRMSE, 100 = perfect) per output for ``steps``-ahead prediction (``"fit"``)
        and for the noise-free simulation (``"fit_simulation"``), with the predicted and
        simulated outputs (``"predicted"``, ``"simulated"``) and ``"first_row"``, the first row
        predicted; initial states are estimated from the data, as MATLAB's ``compare`` does."""
        if steps < 1:
            raise ValueError(f"steps must be >= 1, got {steps}")
        segs, _ = _segments(u, y)
        self._check(segs)
        return self._native.compare(segs[0][0], segs[0][1], steps)

    def residuals(self, u: Any, y: Any, *, max_lag: int = 25) -> dict[str, Any]:
        """Residual tests as MATLAB's ``resid``: ``"autocorrelation"`` (lags 0..max_lag × q × q)
        and ``"cross_correlation"`` (lags −max_lag..max_lag × m × q) of the one-step errors,
        the 99 % ``"band"``, Hosking's portmanteau test (``"portmanteau"``,
        ``"portmanteau_limit"``, verdict ``"white"``) and the input independence verdict
        (``"independent"``). Channels are the model's kept ones (``"outputs"``, ``"inputs"``)."""
        if max_lag < 1:
            raise ValueError(f"max_lag must be >= 1, got {max_lag}")
        segs, _ = _segments(u, y)
        self._check(segs)
        return self._native.residuals(segs[0][0], segs[0][1], max_lag)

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
        """Noise-free output (original units) driven by inputs u from state x0 (default 0; see
        :meth:`estimate_x0`). Raises ``NumericalError`` when the simulation diverges."""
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

    def __getstate__(self) -> tuple[str, list[tuple[int, int]]]:
        return self.to_json(), list(self.gaps)

    def __setstate__(self, state: str | tuple[str, list[tuple[int, int]]]) -> None:
        # A bare JSON string is the state of models pickled before `gaps` existed.
        text, gaps = (state, []) if isinstance(state, str) else state
        self._native = _cvasoccer.Model.from_json(text)
        self.gaps = [(int(a), int(b)) for a, b in gaps]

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
    past: Past | int = "arx",
    max_past: int = 20,
    past_factor: float = 1.0,
    short_record: int = 5000,
    short_past_factor: float = 1.5,
    order_rule: OrderRule = "innovation",
    innovation_criterion: Criterion = "hq",
    estimator: EstimatorKind = "kalman",
    gain: Gain = "regression",
    missing: Missing = "error",
    centre: Centre = "auto",
) -> Model:
    """Identifies a state-space model of y driven by u by CVA, choosing the order and the lag.

    ``u`` (N × m) and ``y`` (N × q) are arrays (float32/float64/int, any memory order), or pass a
    list of ``(u, y)`` segments as the only argument: windows never straddle two segments.
    ``lag_rule="paper"`` and ``method="paper_literal"`` give the paper's recipe literally; the
    defaults compare lags on a common sample and remove the future inputs before the CCA, which
    predicts better (see the README). ``lag_rule="parsimonious"`` (what the experiments use)
    takes the smallest lag whose log|R̂| is within ``lag_tolerance`` nats per output of the best
    lag's, where AIC over thousands of windows keeps taking ``max_lag``.

    The lag search gives the paper's (l, n) (``search_lag``, ``search_order``). The returned model
    is then refitted with a longer past: ``past="arx"`` (default) takes p = the VARX order that
    minimises AIC up to ``max_past``, an integer fixes p, ``"search"`` keeps the search's own
    fit; the horizon f = max(p, ⌈max_order/q⌉) unless ``horizon`` fixes it. With ``"arx"``, the
    order is chosen on the fit at p (``order_past``), and ``past_factor`` (in [1, 10], default
    1) refits the model at that order with the past ⌈past_factor·p⌉ within the same cap (the
    longest shorter past that fits, should the segments be too short for its windows), keeping
    p's horizon: a longer past is a longer memory for the predictor. Records of at most
    ``short_record`` samples (default 5000) get the larger of ``past_factor`` and
    ``short_past_factor`` (default 1.5), so there ``past_factor=1`` does not keep p: pass
    ``short_record=0`` for that. The longer past lowers the held-out one-step log det by about
    0.03 at N = 1,000 and 0.006 at 5,000 in ``scripts/order_study.py``, for 1.1–1.4× the time.
    ``order_rule="innovation"`` (default) picks n by ``innovation_criterion`` (default ``"hq"``,
    Hannan–Quinn: N·ln|R̂| + 2λ·ln ln N; ``"bic"`` the rule before it) on the one-step
    residual of the fit at ``order_past``, ``"simulation"`` by AIC on the noise-free simulation error (SIPPY's
    criterion), ``"search"`` keeps the search's n. The gain K comes from
    regressing the state residual on the innovation (``gain="regression"``) or from the Riccati
    equation (``"riccati"``). ``missing="split"`` cuts a single (u, y) record at rows holding a
    NaN into segments (see ``Model.gaps``); the default ``"error"`` names the first NaN.
    ``centre="auto"`` centres every channel when the data need an offset and none otherwise:
    when adding a constant to the VARX model of the chosen past, fitted to the uncentred data,
    raises its likelihood beyond the 99.9 % quantile of χ²(q). Centring a zero-mean channel on
    its sample mean biases every prediction (slow channels have sample means far from zero);
    an output mean that the inputs' means explain through the dynamics needs no offset.
    ``"always"`` centres every channel (what the experiments do), ``"never"`` none.
    """
    if missing not in ("error", "split"):
        raise ValueError(f"missing must be 'error' or 'split', got {missing!r}")
    gaps: list[tuple[int, int]] = []
    if missing == "split":
        if y is None:
            raise ShapeError("missing='split' takes one (u, y) record, not a list of segments")
        um, ym = as_matrix("u", u), as_matrix("y", y)
        segs, gaps = _cvasoccer.split_missing(um, ym)
    else:
        segs, _ = _segments(u, y)
    return Model(
        _cvasoccer.identify_segments(
            segs,
            past=str(past),
            max_past=max_past,
            past_factor=past_factor,
            short_record=short_record,
            short_past_factor=short_past_factor,
            order_rule=order_rule,
            innovation_criterion=innovation_criterion,
            estimator=estimator,
            gain=gain,
            centre=centre,
            max_lag=max_lag,
            horizon=horizon,
            max_order=max_order,
            criterion=criterion,
            param_count=param_count,
            lag_rule=lag_rule,
            lag_tolerance=lag_tolerance,
            method=method,
        ),
        gaps,
    )

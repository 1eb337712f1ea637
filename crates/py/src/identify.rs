//! `identify`, the identified `Model` and its online `Estimator`.

use cvasoccer_core::cva::{Centring, CvaMethod, GainMethod, IoData, IoSegment};
use cvasoccer_core::model::{EstimatorKind, StateEstimator, StateSpaceModel, X0Form};
use cvasoccer_core::order::{
    Criterion, Identification, LagRule, OrderRule, ParamCount, PastRule, SearchParams,
    identify_cancellable,
};
use cvasoccer_core::validation::{compare, residuals};
use numpy::ndarray::Array1;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{to_mat, to_numpy};
use crate::errors::{cancellable, core_err, detached, guard, internal_err, to_json, value_err};

fn parse_criterion(s: &str) -> PyResult<Criterion> {
    match s.to_ascii_lowercase().as_str() {
        "aic" => Ok(Criterion::Aic),
        "aicc" => Ok(Criterion::Aicc),
        "bic" => Ok(Criterion::Bic),
        "hq" => Ok(Criterion::Hq),
        _ => Err(value_err(format!("criterion must be 'aic', 'aicc', 'bic' or 'hq', got {s:?}"))),
    }
}

fn parse_param_count(s: &str) -> PyResult<ParamCount> {
    match s.to_ascii_lowercase().as_str() {
        "larimore" => Ok(ParamCount::Larimore),
        "full" => Ok(ParamCount::Full),
        _ => Err(value_err(format!("param_count must be 'larimore' or 'full', got {s:?}"))),
    }
}

fn parse_lag_rule(s: &str) -> PyResult<LagRule> {
    match s.to_ascii_lowercase().as_str() {
        "common_sample" => Ok(LagRule::CommonSample),
        "paper" => Ok(LagRule::Paper),
        "parsimonious" => Ok(LagRule::Parsimonious),
        _ => Err(value_err(format!(
            "lag_rule must be 'common_sample', 'paper' or 'parsimonious', got {s:?}"
        ))),
    }
}

fn parse_method(s: &str) -> PyResult<CvaMethod> {
    match s.to_ascii_lowercase().as_str() {
        "future_inputs_removed" => Ok(CvaMethod::FutureInputsRemoved),
        "paper_literal" => Ok(CvaMethod::PaperLiteral),
        _ => Err(value_err(format!(
            "method must be 'future_inputs_removed' or 'paper_literal', got {s:?}"
        ))),
    }
}

fn parse_past(s: &str) -> PyResult<PastRule> {
    match s.to_ascii_lowercase().as_str() {
        "arx" | "auto" => Ok(PastRule::Arx),
        "search" => Ok(PastRule::Search),
        other => match other.parse::<usize>() {
            Ok(p) => Ok(PastRule::Fixed(p)),
            Err(_) => Err(value_err(format!(
                "past must be 'arx', 'search' or a positive integer, got {s:?}"
            ))),
        },
    }
}

fn parse_order_rule(s: &str) -> PyResult<OrderRule> {
    match s.to_ascii_lowercase().as_str() {
        "innovation" => Ok(OrderRule::Innovation),
        "simulation" => Ok(OrderRule::Simulation),
        "search" => Ok(OrderRule::Search),
        _ => Err(value_err(format!(
            "order_rule must be 'innovation', 'simulation' or 'search', got {s:?}"
        ))),
    }
}

pub(crate) fn parse_estimator(s: &str) -> PyResult<EstimatorKind> {
    match s.to_ascii_lowercase().as_str() {
        "kalman" => Ok(EstimatorKind::Kalman),
        "window" => Ok(EstimatorKind::Window),
        _ => Err(value_err(format!("estimator must be 'kalman' or 'window', got {s:?}"))),
    }
}

fn parse_gain(s: &str) -> PyResult<GainMethod> {
    match s.to_ascii_lowercase().as_str() {
        "regression" => Ok(GainMethod::Regression),
        "riccati" => Ok(GainMethod::Riccati),
        _ => Err(value_err(format!("gain must be 'regression' or 'riccati', got {s:?}"))),
    }
}

fn parse_centre(s: &str) -> PyResult<Centring> {
    match s.to_ascii_lowercase().as_str() {
        "auto" => Ok(Centring::Auto),
        "always" => Ok(Centring::Always),
        "never" => Ok(Centring::Never),
        _ => Err(value_err(format!("centre must be 'auto', 'always' or 'never', got {s:?}"))),
    }
}

fn estimator_name(k: EstimatorKind) -> &'static str {
    match k {
        EstimatorKind::Kalman => "kalman",
        EstimatorKind::Window => "window",
    }
}

/// Cuts one record at its rows with a NaN (missing samples) into segments; returns the
/// segments' (u, y) pairs and the (start, end) row ranges cut out.
#[pyfunction]
#[allow(clippy::type_complexity)]
pub fn split_missing<'py>(
    py: Python<'py>,
    u: PyReadonlyArray2<'py, f64>,
    y: PyReadonlyArray2<'py, f64>,
) -> PyResult<(Vec<(Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>)>, Vec<(usize, usize)>)> {
    let (u, y) = (to_mat(&u), to_mat(&y));
    let (data, gaps) = guard(|| IoData::split_missing(u.as_ref(), y.as_ref()).map_err(core_err))?;
    let segs = data.segments().iter().map(|s| (to_numpy(py, &s.u), to_numpy(py, &s.y))).collect();
    Ok((segs, gaps.iter().map(|g| (g.start, g.end)).collect()))
}

/// Builds identification data from (u, y) pairs of float64 arrays.
pub fn io_data(
    segments: &[(PyReadonlyArray2<'_, f64>, PyReadonlyArray2<'_, f64>)],
) -> PyResult<IoData> {
    let segs = segments.iter().map(|(u, y)| IoSegment { u: to_mat(u), y: to_mat(y) }).collect();
    IoData::new(segs).map_err(core_err)
}

/// Identifies a state-space model (see `cvasoccer.identify`).
#[pyfunction]
#[pyo3(signature = (segments, *, max_lag, horizon, max_order, criterion, param_count, lag_rule, lag_tolerance, method, past="arx", max_past=20, past_factor=1.0, short_record=5000, short_past_factor=1.5, order_rule="innovation", innovation_criterion="hq", estimator="kalman", gain="regression", centre="auto"))]
#[allow(clippy::too_many_arguments)]
pub fn identify_segments(
    py: Python<'_>,
    segments: Vec<(PyReadonlyArray2<'_, f64>, PyReadonlyArray2<'_, f64>)>,
    max_lag: usize,
    horizon: Option<usize>,
    max_order: Option<usize>,
    criterion: &str,
    param_count: &str,
    lag_rule: &str,
    lag_tolerance: f64,
    method: &str,
    past: &str,
    max_past: usize,
    past_factor: f64,
    short_record: usize,
    short_past_factor: f64,
    order_rule: &str,
    innovation_criterion: &str,
    estimator: &str,
    gain: &str,
    centre: &str,
) -> PyResult<Model> {
    let params = SearchParams {
        centre: parse_centre(centre)?,
        past: parse_past(past)?,
        max_past,
        past_factor,
        short_record,
        short_past_factor,
        order_rule: parse_order_rule(order_rule)?,
        innovation_criterion: parse_criterion(innovation_criterion)?,
        estimator: parse_estimator(estimator)?,
        gain: parse_gain(gain)?,
        max_lag,
        horizon,
        max_order,
        criterion: parse_criterion(criterion)?,
        param_count: parse_param_count(param_count)?,
        lag_rule: parse_lag_rule(lag_rule)?,
        lag_tolerance,
        method: parse_method(method)?,
        ..SearchParams::default()
    };
    let data = guard(|| io_data(&segments))?;
    // Ctrl-C interrupts a long identification (KeyboardInterrupt).
    let id = cancellable(py, |cancel| {
        identify_cancellable(&data, &params, Some(cancel)).map_err(core_err)
    })?;
    Ok(Model { id })
}

/// An identified model with its search table.
#[pyclass(module = "cvasoccer._cvasoccer", frozen)]
#[derive(Debug)]
pub struct Model {
    pub(crate) id: Identification,
}

impl Model {
    pub(crate) fn model(&self) -> &StateSpaceModel {
        &self.id.model
    }
}

fn segments_of<'py>(
    model: &StateSpaceModel,
    segments: &[(PyReadonlyArray2<'py, f64>, PyReadonlyArray2<'py, f64>)],
) -> PyResult<IoData> {
    let data = io_data(segments)?;
    if data.n_inputs() != model.n_inputs() || data.n_outputs() != model.n_outputs() {
        return Err(crate::errors::shape_err(format!(
            "the model has {} inputs and {} outputs, the data have {} and {}",
            model.n_inputs(),
            model.n_outputs(),
            data.n_inputs(),
            data.n_outputs()
        )));
    }
    Ok(data)
}

#[pymethods]
impl Model {
    /// State matrix A (n × n).
    #[getter(A)]
    fn a<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        to_numpy(py, &self.model().a())
    }
    /// Input matrix B (n × m).
    #[getter(B)]
    fn b<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        to_numpy(py, &self.model().b())
    }
    /// Output matrix C (q × n), standardised scale.
    #[getter(C)]
    fn c<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        to_numpy(py, &self.model().c())
    }
    /// Feed-through D (q × m), standardised scale.
    #[getter(D)]
    fn d<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        to_numpy(py, &self.model().d())
    }
    /// Innovation covariance R̂ (q × q), standardised scale.
    #[getter(R)]
    fn r<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        to_numpy(py, &self.model().r())
    }
    /// Kalman gain K (n × q) of the innovation form, standardised scale.
    #[getter(K)]
    fn k<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        to_numpy(py, &self.model().k())
    }
    /// Covariance Q of the state residual (n × n), standardised scale.
    #[getter(Q)]
    fn q_noise<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        to_numpy(py, &self.model().q_noise())
    }
    /// Cross covariance S of state residual and innovation (n × q), standardised scale.
    #[getter(S)]
    fn s_noise<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        to_numpy(py, &self.model().s_noise())
    }
    /// How the model estimates its state: 'kalman' or 'window'.
    #[getter]
    fn estimator_kind(&self) -> &'static str {
        estimator_name(self.model().estimator_kind())
    }
    /// The lag the lag rule chose (the paper's Table 1 quantity).
    #[getter]
    fn search_lag(&self) -> usize {
        self.id.search_lag
    }
    /// The order the lag rule chose at its lag.
    #[getter]
    fn search_order(&self) -> usize {
        self.id.search_order
    }
    /// The past length of the fit the order was chosen on (p̂ with past = 'arx', the search's
    /// lag should p̂'s windows not fit; the model's own `lag` unless a past factor lengthened
    /// it).
    #[getter]
    fn order_past(&self) -> usize {
        self.id.order_past
    }
    /// The past-length criterion (VARX AIC) for p = 1, 2, … (empty unless past = 'arx').
    #[getter]
    fn past_criterion<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.id.past_criterion.clone().into_pyarray(py)
    }
    /// The order rule's criterion for n = 1, 2, … (`innovation_criterion`, HQ by default, of
    /// the one-step residual with order_rule = 'innovation', simulation AIC with 'simulation',
    /// empty with 'search'; inf for an order not evaluated or whose simulation diverged).
    #[getter]
    fn order_criterion<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let v: Vec<f64> =
            self.id.order_criterion.iter().map(|c| c.unwrap_or(f64::INFINITY)).collect();
        v.into_pyarray(py)
    }
    /// The same model with another state estimator ('kalman' or 'window').
    fn with_estimator(&self, kind: &str) -> PyResult<Model> {
        let kind = parse_estimator(kind)?;
        let mut id = self.id.clone();
        id.model = id.model.with_estimator(kind);
        Ok(Model { id })
    }
    /// Least-squares initial state from the first `samples` rows of (u, y).
    #[pyo3(signature = (u, y, form="predictor", samples=None))]
    fn estimate_x0<'py>(
        &self,
        py: Python<'py>,
        u: PyReadonlyArray2<'py, f64>,
        y: PyReadonlyArray2<'py, f64>,
        form: &str,
        samples: Option<usize>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let form = match form {
            "predictor" => X0Form::Predictor,
            "simulation" => X0Form::Simulation,
            _ => {
                return Err(value_err(format!(
                    "form must be 'predictor' or 'simulation', got {form:?}"
                )));
            }
        };
        let (u, y) = (to_mat(&u), to_mat(&y));
        let x0 = guard(|| {
            self.model().estimate_x0(u.as_ref(), y.as_ref(), form, samples).map_err(core_err)
        })?;
        Ok(x0.into_pyarray(py))
    }
    /// Fit % of k-step prediction and of simulation (MATLAB's `compare`).
    fn compare<'py>(
        &self,
        py: Python<'py>,
        u: PyReadonlyArray2<'py, f64>,
        y: PyReadonlyArray2<'py, f64>,
        steps: usize,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (u, y) = (to_mat(&u), to_mat(&y));
        let c = detached(py, || {
            compare(self.model(), u.as_ref(), y.as_ref(), steps).map_err(core_err)
        })?;
        let d = PyDict::new(py);
        d.set_item("steps", c.steps)?;
        d.set_item("fit", c.fit_prediction.into_pyarray(py))?;
        d.set_item("fit_simulation", c.fit_simulation.into_pyarray(py))?;
        d.set_item("predicted", to_numpy(py, &c.predicted))?;
        d.set_item("simulated", to_numpy(py, &c.simulated))?;
        d.set_item("first_row", c.first_row)?;
        Ok(d)
    }
    /// Residual auto- and cross-correlation tests (MATLAB's `resid`).
    fn residuals<'py>(
        &self,
        py: Python<'py>,
        u: PyReadonlyArray2<'py, f64>,
        y: PyReadonlyArray2<'py, f64>,
        max_lag: usize,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (u, y) = (to_mat(&u), to_mat(&y));
        let r = detached(py, || {
            residuals(self.model(), u.as_ref(), y.as_ref(), max_lag).map_err(core_err)
        })?;
        let (q, m, l) = (r.outputs.len(), r.inputs.len(), r.max_lag);
        let auto = numpy::ndarray::Array3::from_shape_vec((l + 1, q, q), r.autocorrelation)
            .map_err(|e| internal_err(e.to_string()))?;
        let cross = numpy::ndarray::Array3::from_shape_vec((2 * l + 1, m, q), r.cross_correlation)
            .map_err(|e| internal_err(e.to_string()))?;
        let d = PyDict::new(py);
        d.set_item("max_lag", l)?;
        d.set_item("lags", Array1::from_iter(0..=l as i64).into_pyarray(py))?;
        d.set_item("cross_lags", Array1::from_iter(-(l as i64)..=l as i64).into_pyarray(py))?;
        d.set_item("outputs", r.outputs)?;
        d.set_item("inputs", r.inputs)?;
        d.set_item("samples", r.samples)?;
        d.set_item("autocorrelation", auto.into_pyarray(py))?;
        d.set_item("cross_correlation", cross.into_pyarray(py))?;
        d.set_item("band", r.band)?;
        d.set_item("portmanteau", r.portmanteau)?;
        d.set_item("portmanteau_limit", r.portmanteau_limit)?;
        d.set_item("portmanteau_dof", r.portmanteau_dof)?;
        d.set_item("white", r.white)?;
        d.set_item("cross_max", r.cross_max)?;
        d.set_item("cross_limit", r.cross_limit)?;
        d.set_item("independent", r.independent)?;
        Ok(d)
    }
    /// Estimator matrix J: μ(t) = J p(t) on the standardised past (the window estimator).
    #[getter]
    fn estimator_matrix<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        to_numpy(py, &self.model().estimator_matrix())
    }
    /// State dimension n.
    #[getter]
    fn order(&self) -> usize {
        self.model().order()
    }
    /// Lag l.
    #[getter]
    fn lag(&self) -> usize {
        self.model().lag()
    }
    /// Horizon k.
    #[getter]
    fn horizon(&self) -> usize {
        self.model().horizon()
    }
    /// Number of input channels m.
    #[getter]
    fn n_inputs(&self) -> usize {
        self.model().n_inputs()
    }
    /// Number of output channels q.
    #[getter]
    fn n_outputs(&self) -> usize {
        self.model().n_outputs()
    }
    /// log|R̂| on the standardised scale.
    #[getter]
    fn log_det_r(&self) -> f64 {
        self.model().log_det_r()
    }
    /// The lag search's criterion (AIC by default) at the (l, n) it chose (`search_lag`,
    /// `search_order`), whatever the model's own past and order (the refit's, which the search
    /// never evaluated, or the order rule's). NumericalError if the table lacks that row.
    #[getter]
    fn aic(&self) -> PyResult<f64> {
        let (l, n) = (self.id.search_lag, self.id.search_order);
        let row = self.id.table.iter().rev().find(|r| r.lag == l && r.order == n);
        row.map(|r| r.criterion).ok_or_else(|| {
            let what = format!("the search table holds no row for (l, n) = ({l}, {n})");
            core_err(cvasoccer_core::error::Error::Numerical(what))
        })
    }
    /// Canonical correlations at the selected lag.
    #[getter]
    fn canonical_correlations<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.model().canonical_correlations().to_vec().into_pyarray(py)
    }
    /// Input channels dropped as constant.
    #[getter]
    fn dropped_inputs(&self) -> Vec<usize> {
        self.model().dropped_inputs().to_vec()
    }
    /// Output channels dropped as constant (predicted as their mean).
    #[getter]
    fn dropped_outputs(&self) -> Vec<usize> {
        self.model().dropped_outputs().to_vec()
    }
    /// Why the lag search stopped.
    #[getter]
    fn stop_reason(&self) -> String {
        format!("{:?}", self.id.stop)
    }
    /// Every (l, n) evaluated: dict of equal-length numpy arrays.
    #[getter]
    fn table<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let t = &self.id.table;
        let d = PyDict::new(py);
        let ints = |f: fn(&cvasoccer_core::order::SearchRow) -> usize| {
            Array1::from_iter(t.iter().map(|r| f(r) as i64))
        };
        let floats =
            |f: fn(&cvasoccer_core::order::SearchRow) -> f64| Array1::from_iter(t.iter().map(f));
        d.set_item("lag", ints(|r| r.lag).into_pyarray(py))?;
        d.set_item("horizon", ints(|r| r.horizon).into_pyarray(py))?;
        d.set_item("order", ints(|r| r.order).into_pyarray(py))?;
        d.set_item("n_eff", ints(|r| r.n_eff).into_pyarray(py))?;
        d.set_item("params", ints(|r| r.params).into_pyarray(py))?;
        d.set_item("log_det_r", floats(|r| r.log_det_r).into_pyarray(py))?;
        d.set_item("criterion", floats(|r| r.criterion).into_pyarray(py))?;
        Ok(d)
    }
    /// Eigenvalues of A as a complex array.
    fn poles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<numpy::Complex64>>> {
        let p = guard(|| self.model().poles().map_err(core_err))?;
        Ok(p.into_iter()
            .map(|(re, im)| numpy::Complex64::new(re, im))
            .collect::<Vec<_>>()
            .into_pyarray(py))
    }
    /// Markov parameter C A^(j-1) B (j ≥ 1) or D (j = 0).
    fn markov_parameter<'py>(
        &self,
        py: Python<'py>,
        j: usize,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let h = guard(|| Ok(self.model().markov_parameters(j)))?;
        Ok(to_numpy(py, &h))
    }
    /// k-step-ahead predictions of every segment (rows without a full past are NaN).
    fn predict_segments<'py>(
        &self,
        py: Python<'py>,
        segments: Vec<(PyReadonlyArray2<'py, f64>, PyReadonlyArray2<'py, f64>)>,
        steps: usize,
    ) -> PyResult<Vec<Bound<'py, PyArray2<f64>>>> {
        let data = guard(|| segments_of(self.model(), &segments))?;
        let out = detached(py, || self.model().predict(&data, steps).map_err(core_err))?;
        Ok(out.iter().map(|m| to_numpy(py, m)).collect())
    }
    /// States μ(t) of every segment.
    fn states_segments<'py>(
        &self,
        py: Python<'py>,
        segments: Vec<(PyReadonlyArray2<'py, f64>, PyReadonlyArray2<'py, f64>)>,
    ) -> PyResult<Vec<Bound<'py, PyArray2<f64>>>> {
        let data = guard(|| segments_of(self.model(), &segments))?;
        let out = detached(py, || self.model().states(&data).map_err(core_err))?;
        Ok(out.iter().map(|m| to_numpy(py, m)).collect())
    }
    /// Noise-free output from inputs u (N × m), from state x0 (default zero).
    #[pyo3(signature = (u, x0=None))]
    fn simulate<'py>(
        &self,
        py: Python<'py>,
        u: PyReadonlyArray2<'py, f64>,
        x0: Option<PyReadonlyArray1<'py, f64>>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let u = to_mat(&u);
        let x0: Option<Vec<f64>> = x0.map(|x| x.as_array().to_vec());
        let y =
            detached(py, || self.model().simulate(u.as_ref(), x0.as_deref()).map_err(core_err))?;
        Ok(to_numpy(py, &y))
    }
    /// An online state estimator.
    fn estimator(&self) -> Estimator {
        Estimator { inner: self.model().estimator() }
    }
    /// The model and search table as JSON.
    fn to_json(&self) -> PyResult<String> {
        to_json(&self.id)
    }
    /// A model from [`Model::to_json`].
    #[staticmethod]
    fn from_json(s: &str) -> PyResult<Model> {
        let mut id: Identification = serde_json::from_str(s)
            .map_err(|e| value_err(format!("not a serialised model: {e}")))?;
        // A model saved before `order_past` was recorded chose its order on its own fit.
        if id.order_past == 0 {
            id.order_past = id.model.lag();
        }
        id.model.validate().map_err(|e| value_err(format!("not a consistent model: {e}")))?;
        Ok(Model { id })
    }
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        let cls = slf.get_type().getattr("from_json")?;
        Ok((cls, (slf.get().to_json()?,)))
    }
    fn __repr__(&self) -> String {
        let m = self.model();
        format!(
            "Model(order={}, lag={}, horizon={}, inputs={}, outputs={}, log_det_r={:.4})",
            m.order(),
            m.lag(),
            m.horizon(),
            m.n_inputs(),
            m.n_outputs(),
            m.log_det_r()
        )
    }
}

/// Online state estimator: feed u(t), y(t), get μ(t+1).
#[pyclass(module = "cvasoccer._cvasoccer")]
#[derive(Debug)]
pub struct Estimator {
    inner: StateEstimator,
}

#[pymethods]
impl Estimator {
    /// Consumes u(t) and y(t) (original units) and returns μ(t+1).
    fn push<'py>(
        &mut self,
        py: Python<'py>,
        u: PyReadonlyArray1<'py, f64>,
        y: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (u, y) = (u.as_array().to_vec(), y.as_array().to_vec());
        let mu = guard(|| self.inner.push(&u, &y).map(<[f64]>::to_vec).map_err(core_err))?;
        Ok(mu.into_pyarray(py))
    }
    /// Consumes u(t) for a step whose y(t) is missing and returns the next state: the time
    /// update alone (Kalman kind) or the model's prediction standing in for y(t) (window kind).
    fn coast<'py>(
        &mut self,
        py: Python<'py>,
        u: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let u = u.as_array().to_vec();
        let mu = guard(|| self.inner.coast(&u).map(<[f64]>::to_vec).map_err(core_err))?;
        Ok(mu.into_pyarray(py))
    }
    /// The model's prediction of y(t) given the next input u(t) (original units).
    fn predict_output<'py>(
        &self,
        py: Python<'py>,
        u: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let u = u.as_array().to_vec();
        let y = guard(|| self.inner.predict_output(&u).map_err(core_err))?;
        Ok(y.into_pyarray(py))
    }
    /// The current state.
    #[getter]
    fn state<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.state().to_vec().into_pyarray(py)
    }
    /// State dimension n.
    #[getter]
    fn state_dim(&self) -> usize {
        self.inner.state_dim()
    }
    /// Whether l samples have arrived.
    #[getter]
    fn is_ready(&self) -> bool {
        self.inner.is_ready()
    }
    /// Forgets the past.
    fn reset(&mut self) {
        self.inner.reset();
    }
}

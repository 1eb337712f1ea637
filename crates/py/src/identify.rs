//! `identify`, the identified `Model` and its online `Estimator`.

use cvasoccer_core::cva::{CvaMethod, IoData, IoSegment};
use cvasoccer_core::model::{StateEstimator, StateSpaceModel};
use cvasoccer_core::order::{
    Criterion, Identification, LagRule, ParamCount, SearchParams, identify,
};
use numpy::ndarray::Array1;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{to_mat, to_numpy};
use crate::errors::{core_err, detached, guard, value_err};

fn parse_criterion(s: &str) -> PyResult<Criterion> {
    match s.to_ascii_lowercase().as_str() {
        "aic" => Ok(Criterion::Aic),
        "aicc" => Ok(Criterion::Aicc),
        "bic" => Ok(Criterion::Bic),
        _ => Err(value_err(format!("criterion must be 'aic', 'aicc' or 'bic', got {s:?}"))),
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

/// Builds identification data from (u, y) pairs of float64 arrays.
pub fn io_data(
    segments: &[(PyReadonlyArray2<'_, f64>, PyReadonlyArray2<'_, f64>)],
) -> PyResult<IoData> {
    let segs = segments.iter().map(|(u, y)| IoSegment { u: to_mat(u), y: to_mat(y) }).collect();
    IoData::new(segs).map_err(core_err)
}

/// Identifies a state-space model (see `cvasoccer.identify`).
#[pyfunction]
#[pyo3(signature = (segments, *, max_lag, horizon, max_order, criterion, param_count, lag_rule, lag_tolerance, method))]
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
) -> PyResult<Model> {
    let params = SearchParams {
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
    let id = detached(py, || identify(&data, &params).map_err(core_err))?;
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
    /// Estimator matrix K: μ(t) = K p(t) on the standardised past.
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
    /// Criterion value (AIC by default) of the selected (l, n).
    #[getter]
    fn aic(&self) -> f64 {
        let (l, n) = (self.model().lag(), self.model().order());
        self.id
            .table
            .iter()
            .rev()
            .find(|r| r.lag == l && r.order == n)
            .map_or(f64::NAN, |r| r.criterion)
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
    fn markov_parameter<'py>(&self, py: Python<'py>, j: usize) -> Bound<'py, PyArray2<f64>> {
        to_numpy(py, &self.model().markov_parameters(j))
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
        let y = guard(|| self.model().simulate(u.as_ref(), x0.as_deref()).map_err(core_err))?;
        Ok(to_numpy(py, &y))
    }
    /// An online state estimator.
    fn estimator(&self) -> Estimator {
        Estimator { inner: self.model().estimator() }
    }
    /// The model and search table as JSON.
    fn to_json(&self) -> PyResult<String> {
        serde_json::to_string(&self.id).map_err(|e| value_err(format!("cannot serialise: {e}")))
    }
    /// A model from [`Model::to_json`].
    #[staticmethod]
    fn from_json(s: &str) -> PyResult<Model> {
        let id: Identification = serde_json::from_str(s)
            .map_err(|e| value_err(format!("not a serialised model: {e}")))?;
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
    /// Consumes u(t) for a step whose y(t) is missing and returns μ(t+1); the model's
    /// prediction stands in for y(t).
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

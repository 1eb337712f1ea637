//! The identified state-space model, its predictions and the online [`StateEstimator`].
//!
//! # Scales
//! The model lives in the standardised scale of [`crate::cva`]: μ(t+1) = A μ(t) + B ũ(t),
//! ỹ(t) = C μ(t) + D ũ(t), with ũ, ỹ the standardised kept channels. The matrices returned by
//! [`StateSpaceModel::a`] … [`StateSpaceModel::r`] are in that scale. Everything that takes or
//! returns data ([`StateSpaceModel::predict`], [`StateSpaceModel::simulate`],
//! [`StateSpaceModel::markov_parameters`], [`StateEstimator::push`], …) works in original units
//! and with all channels: dropped inputs are ignored, dropped outputs are predicted as their
//! (constant) mean.
//!
//! # The state
//! The model is in innovation form: x(t+1) = A x + B ũ + K ε, ỹ = C x + D ũ + ε, with ε the
//! innovation (covariance R̂) and K the steady-state Kalman gain ([`crate::cva::GainMethod`]).
//! How the state is estimated from data is the model's [`EstimatorKind`]:
//!
//! - [`EstimatorKind::Kalman`] (the default): the recursive predictor
//!   x̂(t+1) = A x̂(t) + B ũ(t) + K (ỹ(t) − C x̂(t) − D ũ(t)), started at x̂(0) = 0 (the state of
//!   a past at the channels' offsets, see [`crate::data::Centring`]) and reset at t = l to the window estimate J p(l) of the first full
//!   past, so that it does not spend a slow transient forgetting the zero start. Its memory is
//!   infinite, as the optimal predictor's is. A missing observation is the time update alone,
//!   x̂(t+1) = A x̂ + B ũ ([`StateEstimator::coast`]).
//! - [`EstimatorKind::Window`] (the paper's): μ(t) = J p(t), J the n × l(m+q) estimator matrix
//!   (rows: the leading canonical directions) on the finite past
//!   p(t) = [ũ(t−1..t−l); ỹ(t−1..t−l)]. Before l samples exist (start of a segment, or a fresh
//!   [`StateEstimator`]) the missing past is taken as the mean (zero in the standardised scale).
//!
//! [`StateSpaceModel::states`], [`StateSpaceModel::predict`] and the [`StateEstimator`] follow
//! the model's kind and agree with one another.
//!
//! # Storage
//! Matrices are stored as row-major [`Matrix`] values so the model round-trips through serde
//! (e.g. JSON) exactly; accessors return faer [`Mat`].

use faer::{Mat, MatRef};
use serde::{Deserialize, Serialize};

use crate::data::{IoData, IoSegment, Scaling};
use crate::error::{Error, Result};
use crate::kalman::{all_finite, spectral_radius};
use crate::linalg::mm;

/// Which canonical correlation analysis defines the state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum CvaMethod {
    /// Larimore's CVA for systems with inputs: the future inputs are projected out of past and
    /// future before the CCA (conditional covariances Σpp|uf, Σpf|uf, Σff|uf).
    #[default]
    #[serde(alias = "future_inputs_removed")]
    FutureInputsRemoved,
    /// The paper's steps 1–5 literally: CCA of p(t) and f(t).
    #[serde(alias = "paper_literal")]
    PaperLiteral,
}

/// How a model estimates its state from data (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum EstimatorKind {
    /// The recursive Kalman predictor of the innovation form (infinite memory).
    #[default]
    #[serde(alias = "kalman")]
    Kalman,
    /// The paper's finite-window estimate μ(t) = J p(t) over the last l samples.
    #[serde(alias = "window")]
    Window,
}

/// True when a state left the range of finite numbers of moderate size (NaN included).
fn out_of_range(x: &[f64]) -> bool {
    x.iter().any(|v| v.is_nan() || v.abs() > DIVERGED)
}

/// Which free response [`StateSpaceModel::estimate_x0`] fits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum X0Form {
    /// The Kalman predictor's: x(0) for [`StateSpaceModel::predict`]-like use.
    #[default]
    #[serde(alias = "predictor")]
    Predictor,
    /// The noise-free simulation's: x(0) for [`StateSpaceModel::simulate`].
    #[serde(alias = "simulation")]
    Simulation,
}

/// Largest magnitude a simulated or predicted state may reach (standardised scale) before the
/// run is declared divergent.
const DIVERGED: f64 = 1e100;

/// A dense row-major matrix, the serialisable form of a faer [`Mat`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Matrix {
    /// Number of rows.
    pub rows: usize,
    /// Number of columns.
    pub cols: usize,
    /// Entries, row after row.
    pub data: Vec<f64>,
}

impl Matrix {
    /// Copies a faer matrix.
    pub fn from_mat(m: MatRef<'_, f64>) -> Self {
        let (rows, cols) = (m.nrows(), m.ncols());
        let mut data = Vec::with_capacity(rows * cols);
        for i in 0..rows {
            for j in 0..cols {
                data.push(m[(i, j)]);
            }
        }
        Self { rows, cols, data }
    }

    /// Converts to a faer matrix.
    pub fn to_mat(&self) -> Mat<f64> {
        Mat::from_fn(self.rows, self.cols, |i, j| self.data[i * self.cols + j])
    }

    #[inline]
    fn at(&self, i: usize, j: usize) -> f64 {
        self.data[i * self.cols + j]
    }
}

/// Everything the fit produces, handed to [`StateSpaceModel::from_parts`].
#[derive(Debug)]
pub(crate) struct ModelParts {
    pub(crate) a: Mat<f64>,
    pub(crate) b: Mat<f64>,
    pub(crate) c: Mat<f64>,
    pub(crate) d: Mat<f64>,
    pub(crate) k: Mat<f64>,
    pub(crate) q_noise: Mat<f64>,
    pub(crate) s_noise: Mat<f64>,
    pub(crate) estimator_kind: EstimatorKind,
    pub(crate) r: Mat<f64>,
    pub(crate) estimator: Mat<f64>,
    pub(crate) lag: usize,
    pub(crate) horizon: usize,
    pub(crate) scaling: Scaling,
    pub(crate) canonical_correlations: Vec<f64>,
    pub(crate) log_det_r: f64,
    pub(crate) n_eff: usize,
    pub(crate) method: CvaMethod,
}

/// A state-space model identified by CVA (see the module documentation for scales).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StateSpaceModel {
    a: Matrix,
    b: Matrix,
    c: Matrix,
    d: Matrix,
    /// Kalman gain K (n × q').
    k: Matrix,
    /// Covariance Q of the state residual (n × n).
    q_noise: Matrix,
    /// Cross covariance S of state residual and innovation (n × q').
    s_noise: Matrix,
    /// How the state is estimated from data.
    estimator_kind: EstimatorKind,
    r: Matrix,
    estimator: Matrix,
    order: usize,
    lag: usize,
    horizon: usize,
    scaling: Scaling,
    canonical_correlations: Vec<f64>,
    log_det_r: f64,
    n_eff: usize,
    method: CvaMethod,
}

impl StateSpaceModel {
    pub(crate) fn from_parts(p: ModelParts) -> Self {
        Self {
            order: p.a.nrows(),
            a: Matrix::from_mat(p.a.as_ref()),
            b: Matrix::from_mat(p.b.as_ref()),
            c: Matrix::from_mat(p.c.as_ref()),
            d: Matrix::from_mat(p.d.as_ref()),
            k: Matrix::from_mat(p.k.as_ref()),
            q_noise: Matrix::from_mat(p.q_noise.as_ref()),
            s_noise: Matrix::from_mat(p.s_noise.as_ref()),
            estimator_kind: p.estimator_kind,
            r: Matrix::from_mat(p.r.as_ref()),
            estimator: Matrix::from_mat(p.estimator.as_ref()),
            lag: p.lag,
            horizon: p.horizon,
            scaling: p.scaling,
            canonical_correlations: p.canonical_correlations,
            log_det_r: p.log_det_r,
            n_eff: p.n_eff,
            method: p.method,
        }
    }

    /// Checks that the parts fit together (matrix shapes, scaling lengths, channel indices):
    /// a model from [`crate::cva::fit`] always does; one read from an edited or foreign file may
    /// not, and would otherwise fail later, when its matrices are sliced.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the first part that does not fit.
    pub fn validate(&self) -> Result<()> {
        let s = &self.scaling;
        let bad =
            |name: &'static str, reason: String| Err(Error::InvalidParameter { name, reason });
        let (n, m, q) = (self.order, s.kept_inputs.len(), s.kept_outputs.len());
        let (mf, qf) = (s.u_mean.len(), s.y_mean.len());
        if s.u_std.len() != mf || s.y_std.len() != qf {
            return bad("scaling", "means and standard deviations differ in length".into());
        }
        if s.kept_inputs.iter().any(|&c| c >= mf) || s.kept_outputs.iter().any(|&c| c >= qf) {
            return bad("scaling", "a kept channel index is out of range".into());
        }
        if q == 0 || self.lag == 0 {
            return bad("model", "needs a kept output and a lag of at least 1".into());
        }
        let shapes = [
            ("a", &self.a, n, n),
            ("b", &self.b, n, m),
            ("c", &self.c, q, n),
            ("d", &self.d, q, m),
            ("r", &self.r, q, q),
            ("k", &self.k, n, q),
            ("q_noise", &self.q_noise, n, n),
            ("s_noise", &self.s_noise, n, q),
            ("estimator", &self.estimator, n, self.lag * (m + q)),
        ];
        for (name, mat, rows, cols) in shapes {
            if mat.rows != rows || mat.cols != cols || mat.data.len() != rows * cols {
                return bad(
                    name,
                    format!(
                        "must be {rows}×{cols} for order {n}, lag {}, {m} inputs and {q} outputs \
                         kept; got {}×{} with {} entries",
                        self.lag,
                        mat.rows,
                        mat.cols,
                        mat.data.len()
                    ),
                );
            }
            if let Some(v) = mat.data.iter().find(|v| !v.is_finite()) {
                return bad(name, format!("holds the non-finite value {v}"));
            }
        }
        for (what, means, stds) in [("input", &s.u_mean, &s.u_std), ("output", &s.y_mean, &s.y_std)]
        {
            if let Some(c) = (0..means.len())
                .find(|&c| !(means[c].is_finite() && stds[c].is_finite() && stds[c] > 0.0))
            {
                return bad(
                    "scaling",
                    format!(
                        "{what} channel {c} has mean {} and standard deviation {}: the mean must \
                         be finite and the deviation finite and positive",
                        means[c], stds[c]
                    ),
                );
            }
        }
        Ok(())
    }

    /// State dimension n.
    pub fn order(&self) -> usize {
        self.order
    }
    /// Lag l (length of the past window).
    pub fn lag(&self) -> usize {
        self.lag
    }
    /// Future horizon k used in the CCA.
    pub fn horizon(&self) -> usize {
        self.horizon
    }
    /// A (n×n, standardised scale).
    pub fn a(&self) -> Mat<f64> {
        self.a.to_mat()
    }
    /// B (n×m', kept inputs, standardised scale).
    pub fn b(&self) -> Mat<f64> {
        self.b.to_mat()
    }
    /// C (q'×n, kept outputs, standardised scale).
    pub fn c(&self) -> Mat<f64> {
        self.c.to_mat()
    }
    /// D (q'×m', standardised scale).
    pub fn d(&self) -> Mat<f64> {
        self.d.to_mat()
    }
    /// R̂, the residual covariance of the output equation (q'×q', standardised scale): the
    /// innovation covariance of the innovation form.
    pub fn r(&self) -> Mat<f64> {
        self.r.to_mat()
    }
    /// K, the steady-state Kalman gain of the innovation form (n×q', standardised scale). A
    /// window-kind model whose fit has no stable predictor gain keeps K = 0.
    pub fn k(&self) -> Mat<f64> {
        self.k.to_mat()
    }
    /// Q, the covariance of the state equation's residual (n×n, standardised scale).
    pub fn q_noise(&self) -> Mat<f64> {
        self.q_noise.to_mat()
    }
    /// S, the cross covariance of the state equation's residual and the innovation (n×q').
    pub fn s_noise(&self) -> Mat<f64> {
        self.s_noise.to_mat()
    }
    /// How the state is estimated from data.
    pub fn estimator_kind(&self) -> EstimatorKind {
        self.estimator_kind
    }
    /// The same model with another state estimator (e.g. [`EstimatorKind::Window`], the paper's).
    #[must_use]
    pub fn with_estimator(mut self, kind: EstimatorKind) -> Self {
        self.estimator_kind = kind;
        self
    }
    /// The window estimator matrix J (n × l(m'+q')) acting on the standardised past
    /// p(t) = [ũ(t−1..t−l); ỹ(t−1..t−l)].
    pub fn estimator_matrix(&self) -> Mat<f64> {
        self.estimator.to_mat()
    }
    /// Standardisation and dropped channels.
    pub fn scaling(&self) -> &Scaling {
        &self.scaling
    }
    /// Indices of constant input channels that the model ignores.
    pub fn dropped_inputs(&self) -> &[usize] {
        &self.scaling.dropped_inputs
    }
    /// Indices of constant output channels, predicted as their mean.
    pub fn dropped_outputs(&self) -> &[usize] {
        &self.scaling.dropped_outputs
    }
    /// All canonical correlations of the fit, largest first.
    pub fn canonical_correlations(&self) -> &[f64] {
        &self.canonical_correlations
    }
    /// log|R̂| in the standardised scale.
    pub fn log_det_r(&self) -> f64 {
        self.log_det_r
    }
    /// Number of windows the model was fitted on.
    pub fn n_eff(&self) -> usize {
        self.n_eff
    }
    /// The CCA variant used.
    pub fn method(&self) -> CvaMethod {
        self.method
    }
    /// Number of input channels of the data (including dropped ones).
    pub fn n_inputs(&self) -> usize {
        self.scaling.u_mean.len()
    }
    /// Number of output channels of the data (including dropped ones).
    pub fn n_outputs(&self) -> usize {
        self.scaling.y_mean.len()
    }

    fn check_data(&self, data: &IoData) -> Result<()> {
        if data.n_inputs() != self.n_inputs() {
            return Err(Error::DimensionMismatch {
                what: "input channels",
                expected: self.n_inputs(),
                got: data.n_inputs(),
            });
        }
        if data.n_outputs() != self.n_outputs() {
            return Err(Error::DimensionMismatch {
                what: "output channels",
                expected: self.n_outputs(),
                got: data.n_outputs(),
            });
        }
        Ok(())
    }

    /// Standardised kept inputs of one row (`u` full width, original units) into `out`.
    fn std_u(&self, u: impl Fn(usize) -> f64, out: &mut [f64]) {
        let s = &self.scaling;
        for (o, &c) in out.iter_mut().zip(&s.kept_inputs) {
            *o = (u(c) - s.u_mean[c]) / s.u_std[c];
        }
    }

    /// Original-unit output row from standardised kept outputs.
    fn unstd_y(&self, yk: &[f64], out: &mut [f64]) {
        let s = &self.scaling;
        out.copy_from_slice(&s.y_mean);
        for (&v, &c) in yk.iter().zip(&s.kept_outputs) {
            out[c] = s.y_mean[c] + s.y_std[c] * v;
        }
    }

    /// The state of every row of every segment (N_s × n each): row t holds the state that
    /// predicts y(t) from the data before t, x̂(t) of the Kalman predictor or μ(t) = J p(t) of
    /// the window (rows t < l with a past padded with the mean), as the model's
    /// [`EstimatorKind`] says. The Kalman recursion starts at x̂(0) = 0 and is reset to the
    /// window estimate μ(l) at row l, the first with a full past; from there on it runs on.
    ///
    /// # Errors
    /// [`Error::DimensionMismatch`] when the data have other channel counts than the model;
    /// [`Error::Numerical`] when the Kalman predictor diverges (A − K C not stable).
    pub fn states(&self, data: &IoData) -> Result<Vec<Mat<f64>>> {
        self.check_data(data)?;
        match self.estimator_kind {
            EstimatorKind::Kalman => {
                data.segments().iter().map(|seg| self.kalman_states(seg, None)).collect()
            }
            EstimatorKind::Window => Ok(self.window_states(data)),
        }
    }

    /// Kalman predictor states x̂(t), t = 0..N (N+1 rows: the last one follows the last
    /// sample), from x̂(0) = `x0` (default zero).
    fn kalman_states_full(&self, seg: &IoSegment, x0: Option<&[f64]>) -> Result<Mat<f64>> {
        let (n, m, q) =
            (self.order, self.scaling.kept_inputs.len(), self.scaling.kept_outputs.len());
        let nr = seg.y.nrows();
        let z = self.scaling.standardise(seg);
        let d = m + q;
        let mut x = x0.map_or_else(|| vec![0.0; n], <[f64]>::to_vec);
        let mut xn = vec![0.0; n];
        let mut e = vec![0.0; q];
        let mut out = Mat::zeros(nr + 1, n);
        for t in 0..nr {
            for i in 0..n {
                out[(t, i)] = x[i];
            }
            let (ut, yt) = z[t * d..(t + 1) * d].split_at(m);
            self.output(&x, ut, &mut e);
            for (ei, yi) in e.iter_mut().zip(yt) {
                *ei = yi - *ei;
            }
            self.step(&x, ut, &mut xn);
            for (i, xi) in xn.iter_mut().enumerate() {
                for (j, ej) in e.iter().enumerate() {
                    *xi += self.k.at(i, j) * ej;
                }
            }
            if out_of_range(&xn) {
                return Err(self.diverged("the Kalman predictor", t, true));
            }
            // Without a given initial state, the first full past window starts the recursion
            // from the window estimate J p(l): the best state the first l samples give, instead
            // of a slow transient from x̂(0) = 0.
            if x0.is_none() && t + 1 == self.lag {
                self.window_state_at(&z, d, self.lag, &mut xn);
            }
            std::mem::swap(&mut x, &mut xn);
        }
        for i in 0..n {
            out[(nr, i)] = x[i];
        }
        Ok(out)
    }

    /// μ(t) = J p(t) from the standardised row-major segment `z` (t ≥ l) into `out`.
    fn window_state_at(&self, z: &[f64], d: usize, t: usize, out: &mut [f64]) {
        let (m, q, l) = (self.scaling.kept_inputs.len(), self.scaling.kept_outputs.len(), self.lag);
        for (i, o) in out.iter_mut().enumerate() {
            let mut v = 0.0;
            for lag in 1..=l {
                let row = &z[(t - lag) * d..(t - lag + 1) * d];
                for c in 0..m {
                    v += self.estimator.at(i, (lag - 1) * m + c) * row[c];
                }
                for c in 0..q {
                    v += self.estimator.at(i, l * m + (lag - 1) * q + c) * row[m + c];
                }
            }
            *o = v;
        }
    }

    /// The predictor's states x̂(t) of one record (N × n), from x̂(0) = `x0` when given (else
    /// from zero, reset to the window estimate at row l; see [`StateSpaceModel::states`]).
    pub(crate) fn kalman_states(&self, seg: &IoSegment, x0: Option<&[f64]>) -> Result<Mat<f64>> {
        let full = self.kalman_states_full(seg, x0)?;
        Ok(full.as_ref().submatrix(0, 0, seg.y.nrows(), self.order).to_owned())
    }

    /// The error for a run that left the range of finite numbers, naming the unstable matrix.
    fn diverged(&self, what: &str, row: usize, predictor: bool) -> Error {
        let (name, mat) = if predictor {
            ("A − K C", self.a.to_mat() - mm(self.k.to_mat().as_ref(), self.c.to_mat().as_ref()))
        } else {
            ("A", self.a.to_mat())
        };
        let rho = spectral_radius(mat.as_ref())
            .map_or_else(|_| "unknown".to_string(), |r| format!("{r:.4}"));
        Error::Numerical(format!(
            "{what} diverged at row {row}: {name} has spectral radius {rho} (must be below 1)"
        ))
    }

    fn window_states(&self, data: &IoData) -> Vec<Mat<f64>> {
        let (m, q, l) = (self.scaling.kept_inputs.len(), self.scaling.kept_outputs.len(), self.lag);
        let d = m + q;
        let k = self.estimator.to_mat();
        let mut out = Vec::with_capacity(data.segments().len());
        for seg in data.segments() {
            let n = seg.y.nrows();
            let z = self.scaling.standardise(seg);
            let p = Mat::from_fn(n, l * d, |t, col| {
                let (i, c, off) = if col < l * m {
                    (col / m.max(1) + 1, col % m.max(1), 0)
                } else {
                    let cc = col - l * m;
                    (cc / q + 1, cc % q, m)
                };
                if t >= i { z[(t - i) * d + off + c] } else { 0.0 }
            });
            out.push(mm(p.as_ref(), k.transpose()));
        }
        out
    }

    /// First row of a segment that [`StateSpaceModel::predict`] fills for `steps`-ahead
    /// prediction: l + steps − 1, for both kinds (the Kalman predictor starts from the window
    /// estimate of the first full past, see [`StateSpaceModel::states`]).
    pub fn first_predicted_row(&self, steps: usize) -> usize {
        self.lag + steps.max(1) - 1
    }

    /// `steps`-ahead prediction of y (original units, all channels) for every segment: row t
    /// holds the prediction of y(t) from the data up to t − steps and the inputs up to t
    /// (the state of row t − steps + 1 propagated with the known inputs). Rows before
    /// [`StateSpaceModel::first_predicted_row`] are NaN.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for `steps = 0`, [`Error::DimensionMismatch`] for data with
    /// other channel counts, [`Error::Numerical`] when the predictor diverges.
    pub fn predict(&self, data: &IoData, steps: usize) -> Result<Vec<Mat<f64>>> {
        if steps == 0 {
            return Err(Error::InvalidParameter {
                name: "steps",
                reason: "must be at least 1".into(),
            });
        }
        let states = self.states(data)?;
        let first = self.first_predicted_row(steps);
        let mut out = Vec::with_capacity(states.len());
        for (seg, mu) in data.segments().iter().zip(&states) {
            out.push(self.predict_from_states(seg, mu, steps, first)?);
        }
        Ok(out)
    }

    /// `steps`-ahead predictions of one record from its states, rows from `first` on.
    pub(crate) fn predict_from_states(
        &self,
        seg: &IoSegment,
        mu: &Mat<f64>,
        steps: usize,
        first: usize,
    ) -> Result<Mat<f64>> {
        let (n, mk, qk, qf) = (
            self.order,
            self.scaling.kept_inputs.len(),
            self.scaling.kept_outputs.len(),
            self.n_outputs(),
        );
        let mut x = vec![0.0; n];
        let mut xn = vec![0.0; n];
        let mut ut = vec![0.0; mk];
        let mut yk = vec![0.0; qk];
        let mut row = vec![0.0; qf];
        let nr = seg.y.nrows();
        let mut pred = Mat::from_fn(nr, qf, |_, _| f64::NAN);
        for t in first..nr {
            let t0 = t + 1 - steps;
            for i in 0..n {
                x[i] = mu[(t0, i)];
            }
            for s in t0..t {
                self.std_u(|c| seg.u[(s, c)], &mut ut);
                self.step(&x, &ut, &mut xn);
                std::mem::swap(&mut x, &mut xn);
            }
            if out_of_range(&x) {
                return Err(self.diverged("the multi-step prediction", t, false));
            }
            self.std_u(|c| seg.u[(t, c)], &mut ut);
            self.output(&x, &ut, &mut yk);
            self.unstd_y(&yk, &mut row);
            for (c, v) in row.iter().enumerate() {
                pred[(t, c)] = *v;
            }
        }
        Ok(pred)
    }

    /// x⁺ = A x + B u (standardised).
    fn step(&self, x: &[f64], u: &[f64], out: &mut [f64]) {
        for (i, o) in out.iter_mut().enumerate() {
            let mut v = 0.0;
            for (j, xj) in x.iter().enumerate() {
                v += self.a.at(i, j) * xj;
            }
            for (j, uj) in u.iter().enumerate() {
                v += self.b.at(i, j) * uj;
            }
            *o = v;
        }
    }

    /// ỹ = C x + D u (standardised).
    fn output(&self, x: &[f64], u: &[f64], out: &mut [f64]) {
        for (i, o) in out.iter_mut().enumerate() {
            let mut v = 0.0;
            for (j, xj) in x.iter().enumerate() {
                v += self.c.at(i, j) * xj;
            }
            for (j, uj) in u.iter().enumerate() {
                v += self.d.at(i, j) * uj;
            }
            *o = v;
        }
    }

    /// Noise-free response to the inputs `u` (N×m, original units, all channels) from the state
    /// `x0` (default zero, the state of a past at the mean; [`StateSpaceModel::estimate_x0`]
    /// estimates one from data). Returns N×q outputs in original units.
    ///
    /// # Errors
    /// [`Error::DimensionMismatch`] for a wrong number of input columns or a wrong `x0` length,
    /// [`Error::NonFinite`] for a NaN or infinite input or `x0` entry, [`Error::Numerical`] when
    /// the simulation diverges (A has a pole outside the unit circle).
    pub fn simulate(&self, u: MatRef<'_, f64>, x0: Option<&[f64]>) -> Result<Mat<f64>> {
        if u.ncols() != self.n_inputs() {
            return Err(Error::DimensionMismatch {
                what: "input columns",
                expected: self.n_inputs(),
                got: u.ncols(),
            });
        }
        let n = self.order;
        let mut x = match x0 {
            Some(x0) if x0.len() != n => {
                return Err(Error::DimensionMismatch { what: "x0", expected: n, got: x0.len() });
            }
            Some(x0) => {
                if let Some((col, &value)) = x0.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                    return Err(Error::NonFinite { what: "x0", segment: 0, row: 0, col, value });
                }
                x0.to_vec()
            }
            None => vec![0.0; n],
        };
        for row in 0..u.nrows() {
            for col in 0..u.ncols() {
                let value = u[(row, col)];
                if !value.is_finite() {
                    return Err(Error::NonFinite { what: "u", segment: 0, row, col, value });
                }
            }
        }
        let (mk, qk, qf) =
            (self.scaling.kept_inputs.len(), self.scaling.kept_outputs.len(), self.n_outputs());
        let mut xn = vec![0.0; n];
        let mut ut = vec![0.0; mk];
        let mut yk = vec![0.0; qk];
        let mut row = vec![0.0; qf];
        let mut y = Mat::zeros(u.nrows(), qf);
        for t in 0..u.nrows() {
            self.std_u(|c| u[(t, c)], &mut ut);
            self.output(&x, &ut, &mut yk);
            self.unstd_y(&yk, &mut row);
            for (c, v) in row.iter().enumerate() {
                y[(t, c)] = *v;
            }
            self.step(&x, &ut, &mut xn);
            if out_of_range(&xn) {
                return Err(self.diverged("the simulation", t, false));
            }
            std::mem::swap(&mut x, &mut xn);
        }
        Ok(y)
    }

    /// Least-squares estimate of the initial state x(0) (standardised state scale, length n) from
    /// the first `samples` rows (default min(N, 200)) of one record: the x(0) whose free response
    /// best explains the output. `form` says which response: that of the Kalman predictor
    /// (C (A − K C)ᵗ x(0), robust to noise and to an unstable A) or of the noise-free
    /// simulation (C Aᵗ x(0)), the initial state for [`StateSpaceModel::simulate`].
    ///
    /// # Errors
    /// [`Error::DimensionMismatch`] for data with other channel counts, [`Error::Empty`] for no
    /// rows, [`Error::Numerical`] when the response diverges or the least-squares problem is
    /// singular beyond repair (an unobservable state direction gets zero, not an error).
    pub fn estimate_x0(
        &self,
        u: MatRef<'_, f64>,
        y: MatRef<'_, f64>,
        form: X0Form,
        samples: Option<usize>,
    ) -> Result<Vec<f64>> {
        let data = IoData::single(u.to_owned(), y.to_owned())?;
        self.check_data(&data)?;
        let seg = &data.segments()[0];
        let nr = seg.y.nrows();
        let rows = samples.unwrap_or(200).min(nr).max(1);
        let (n, m, q) =
            (self.order, self.scaling.kept_inputs.len(), self.scaling.kept_outputs.len());
        let z = self.scaling.standardise(seg);
        let d = m + q;
        // Residual of the response from x(0) = 0, and the free response Φ(t) = C Fᵗ of each
        // unit initial state (F = A − K C or A); the residual is linear in x(0).
        let a = self.a.to_mat();
        let c = self.c.to_mat();
        let f = match form {
            X0Form::Predictor => &a - mm(self.k.to_mat().as_ref(), c.as_ref()),
            X0Form::Simulation => a,
        };
        let mut x = vec![0.0; n];
        let mut xn = vec![0.0; n];
        let mut e = vec![0.0; q];
        let mut resid = Mat::<f64>::zeros(rows * q, 1);
        let mut phi = Mat::<f64>::zeros(rows * q, n);
        let mut free = Mat::<f64>::identity(n, n); // Fᵗ
        for t in 0..rows {
            let (ut, yt) = z[t * d..(t + 1) * d].split_at(m);
            self.output(&x, ut, &mut e);
            for (i, (ei, yi)) in e.iter_mut().zip(yt).enumerate() {
                *ei = yi - *ei;
                resid[(t * q + i, 0)] = *ei;
            }
            let cf = mm(c.as_ref(), free.as_ref());
            for i in 0..q {
                for j in 0..n {
                    phi[(t * q + i, j)] = cf[(i, j)];
                }
            }
            self.step(&x, ut, &mut xn);
            if form == X0Form::Predictor {
                for (i, xi) in xn.iter_mut().enumerate() {
                    for (j, ej) in e.iter().enumerate() {
                        *xi += self.k.at(i, j) * ej;
                    }
                }
            }
            std::mem::swap(&mut x, &mut xn);
            free = mm(f.as_ref(), free.as_ref());
            if !all_finite(free.as_ref()) || out_of_range(&x) {
                return Err(self.diverged(
                    "the initial-state response",
                    t,
                    form == X0Form::Predictor,
                ));
            }
        }
        // Minimum-norm least squares through the SVD: directions the data cannot see get zero.
        let svd =
            phi.thin_svd().map_err(|_| Error::Numerical("SVD for the initial state".into()))?;
        let s = svd.S().column_vector();
        let top = (0..s.nrows()).map(|i| s[i]).fold(0.0, f64::max);
        let utr = mm(svd.U().transpose(), resid.as_ref());
        let mut x0 = vec![0.0; n];
        for k in 0..s.nrows() {
            if s[k] > 1e-10 * top && s[k] > 0.0 {
                let coef = utr[(k, 0)] / s[k];
                for j in 0..n {
                    x0[j] += svd.V()[(j, k)] * coef;
                }
            }
        }
        if x0.iter().any(|v| !v.is_finite()) {
            return Err(Error::Numerical("least squares for the initial state".into()));
        }
        Ok(x0)
    }

    /// The j-th Markov parameter in original units (q×m, zero rows/columns for dropped
    /// channels): D for j = 0, C A^{j−1} B for j ≥ 1. These do not depend on the state basis.
    /// A^{j−1} is formed by repeated squaring; for an unstable A and a large j the entries
    /// overflow to infinity, which is the true value's limit, never NaN from a finite model.
    pub fn markov_parameters(&self, j: usize) -> Mat<f64> {
        let s = &self.scaling;
        let std_h = if j == 0 {
            self.d.to_mat()
        } else {
            // A^(j−1) by repeated squaring: O(log j) products, so any j returns at once.
            let mut power = Mat::<f64>::identity(self.order, self.order);
            let mut base = self.a.to_mat();
            let mut e = j - 1;
            while e > 0 {
                if e & 1 == 1 {
                    power = mm(power.as_ref(), base.as_ref());
                }
                e >>= 1;
                if e > 0 {
                    base = mm(base.as_ref(), base.as_ref());
                }
            }
            mm(mm(self.c.to_mat().as_ref(), power.as_ref()).as_ref(), self.b.to_mat().as_ref())
        };
        let mut h = Mat::zeros(self.n_outputs(), self.n_inputs());
        for (i, &ro) in s.kept_outputs.iter().enumerate() {
            for (jj, &ci) in s.kept_inputs.iter().enumerate() {
                h[(ro, ci)] = std_h[(i, jj)] * s.y_std[ro] / s.u_std[ci];
            }
        }
        h
    }

    /// Eigenvalues of A as (real, imaginary) pairs; they do not depend on the state basis or
    /// the scaling.
    ///
    /// # Errors
    /// [`Error::Numerical`] if the eigenvalue iteration does not converge.
    pub fn poles(&self) -> Result<Vec<(f64, f64)>> {
        let ev = self
            .a
            .to_mat()
            .eigenvalues()
            .map_err(|_| Error::Numerical("eigenvalues of A".into()))?;
        Ok(ev.iter().map(|c| (c.re, c.im)).collect())
    }

    /// A fresh online estimator for this model.
    pub fn estimator(&self) -> StateEstimator {
        StateEstimator::new(self)
    }

    /// A fresh online estimator for measurements at one frame in `every` (the others coasted,
    /// [`StateEstimator::coast`]): the Kalman kind's gain at a measured frame is the
    /// steady-state one of that rhythm instead of K. With the innovation form's noises
    /// (w = K e: Q = K R Kᵀ, S = K R), the state r = `every` frames on is
    /// x(t+r) = Aʳ x(t) + (inputs) + Σᵢ Aⁱ K e(t+r−1−i), measured by y = C x + D u + e; [`dare`]
    /// for (Aʳ, C, Σᵢ₌₀..ᵣ₋₁ Aⁱ K R Kᵀ Aⁱᵀ, Aʳ⁻¹ K R, R) gives the prediction error covariance P
    /// at the measured frames, and the gain there is G = (A P Cᵀ + K R)(C P Cᵀ + R)⁻¹ (the
    /// following r − 1 time updates then carry the estimate to the next measured frame).
    /// `every` = 1 is [`StateSpaceModel::estimator`], K itself; the window kind ignores the
    /// rhythm.
    ///
    /// [`dare`]: crate::kalman::dare
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for `every` = 0; [`Error::Numerical`] when the Riccati
    /// equation of the rhythm has no stabilising solution.
    pub fn estimator_measuring_every(&self, every: usize) -> Result<StateEstimator> {
        if every == 0 {
            return Err(Error::InvalidParameter {
                name: "every",
                reason: "an estimator measures one frame in `every` >= 1, got 0".into(),
            });
        }
        let mut e = StateEstimator::new(self);
        if every == 1 || self.estimator_kind != EstimatorKind::Kalman || self.order == 0 {
            return Ok(e);
        }
        let (a, c, k, r) = (self.a(), self.c(), self.k(), self.r());
        let kr = mm(k.as_ref(), r.as_ref());
        let krk = mm(kr.as_ref(), k.transpose());
        let (n, q) = (self.order, c.nrows());
        // Σᵢ₌₀..ᵣ₋₁ Aⁱ K R Kᵀ Aⁱᵀ, with `power` = Aⁱ; after the loop `before` is Aʳ⁻¹ and
        // `power` Aʳ.
        let mut power = Mat::<f64>::identity(n, n);
        let mut before = power.clone();
        let mut noise = Mat::<f64>::zeros(n, n);
        for _ in 0..every {
            noise += mm(mm(power.as_ref(), krk.as_ref()).as_ref(), power.transpose());
            before = power;
            power = mm(a.as_ref(), before.as_ref());
        }
        let cross = mm(before.as_ref(), kr.as_ref());
        let noise = crate::kalman::sym(&noise);
        let sol = crate::kalman::dare(
            power.as_ref(),
            c.as_ref(),
            noise.as_ref(),
            cross.as_ref(),
            r.as_ref(),
        )
        .map_err(|err| {
            Error::Numerical(format!("the gain for one measured frame in {every}: {err}"))
        })?;
        let apc = mm(mm(a.as_ref(), sol.p.as_ref()).as_ref(), c.transpose()) + kr;
        let inv = crate::kalman::spd_inverse(sol.innovation.as_ref(), "the innovation covariance")?;
        let gain = mm(apc.as_ref(), inv.as_ref());
        for i in 0..n {
            for j in 0..q {
                e.k[i * q + j] = gain[(i, j)];
            }
        }
        Ok(e)
    }

    /// Covariance (original units, q×q) of the one-step prediction error y(t) − ŷ(t) over all
    /// rows t ≥ l of all segments.
    ///
    /// # Errors
    /// [`Error::DimensionMismatch`] for data with other channel counts, [`Error::TooFewSamples`]
    /// when no segment is longer than l.
    pub fn one_step_error_covariance(&self, data: &IoData) -> Result<Mat<f64>> {
        let pred = self.predict(data, 1)?;
        let q = self.n_outputs();
        let mut cov = Mat::<f64>::zeros(q, q);
        let mut count = 0usize;
        let mut e = vec![0.0; q];
        for (seg, p) in data.segments().iter().zip(&pred) {
            for t in self.lag..seg.y.nrows() {
                for c in 0..q {
                    e[c] = seg.y[(t, c)] - p[(t, c)];
                }
                for i in 0..q {
                    for j in 0..q {
                        cov[(i, j)] += e[i] * e[j];
                    }
                }
                count += 1;
            }
        }
        if count == 0 {
            return Err(Error::TooFewSamples { needed: 1, got: 0, lag: self.lag, horizon: 1 });
        }
        let s = 1.0 / count as f64;
        crate::linalg::scale_in_place(&mut cov, s);
        Ok(cov)
    }
}

/// Online state estimator, allocation-free after construction. With the Kalman kind (the
/// default) it runs the recursive predictor x̂(t+1) = A x̂ + B ũ + K (ỹ − C x̂ − D ũ) on each
/// sample ([`StateEstimator::push`]) and the time update alone for a missing one
/// ([`StateEstimator::coast`]); after its first l samples its state is reset to their window
/// estimate, as in [`StateSpaceModel::states`]. With the window kind (the paper's) it keeps the
/// l most recent standardised (u, y) in a ring buffer and returns μ(t+1) = J p(t+1).
#[derive(Debug, Clone)]
pub struct StateEstimator {
    kind: EstimatorKind,
    /// Window estimator matrix stored column by column (column `col` at `col*n..(col+1)*n`).
    kcols: Vec<f64>,
    n: usize,
    lag: usize,
    m_full: usize,
    q_full: usize,
    kept_u: Vec<usize>,
    kept_y: Vec<usize>,
    u_mean: Vec<f64>,
    u_inv_std: Vec<f64>,
    y_mean: Vec<f64>,
    y_std: Vec<f64>,
    y_inv_std: Vec<f64>,
    /// A (n × n), B (n × m'), C (q' × n), D (q' × m') and K (n × q'), row-major, standardised.
    a: Vec<f64>,
    b: Vec<f64>,
    c: Vec<f64>,
    d: Vec<f64>,
    k: Vec<f64>,
    /// Standardised kept input of the sample being pushed (scratch).
    u_std_buf: Vec<f64>,
    /// Innovation or predicted output (scratch, q').
    e_buf: Vec<f64>,
    /// Next state (scratch, n).
    next: Vec<f64>,
    /// One ring slot (scratch, m' + q'), kept to undo a diverged window step.
    slot_buf: Vec<f64>,
    /// Ring of l standardised samples [ũ; ỹ] (kept channels; the Kalman kind fills it only
    /// for its first l samples, whose window estimate starts its recursion).
    ring: Vec<f64>,
    /// Slot of the most recent sample.
    latest: usize,
    count: usize,
    state: Vec<f64>,
}

impl StateEstimator {
    fn new(model: &StateSpaceModel) -> Self {
        let s = &model.scaling;
        let n = model.order;
        let cols = model.estimator.cols;
        let mut kcols = vec![0.0; n * cols];
        for col in 0..cols {
            for i in 0..n {
                kcols[col * n + i] = model.estimator.at(i, col);
            }
        }
        let d = s.kept_inputs.len() + s.kept_outputs.len();
        Self {
            kind: model.estimator_kind,
            kcols,
            n,
            lag: model.lag,
            m_full: s.u_mean.len(),
            q_full: s.y_mean.len(),
            kept_u: s.kept_inputs.clone(),
            kept_y: s.kept_outputs.clone(),
            u_mean: s.u_mean.clone(),
            u_inv_std: s.u_std.iter().map(|v| 1.0 / v).collect(),
            y_mean: s.y_mean.clone(),
            y_std: s.y_std.clone(),
            y_inv_std: s.y_std.iter().map(|v| 1.0 / v).collect(),
            a: model.a.data.clone(),
            b: model.b.data.clone(),
            c: model.c.data.clone(),
            d: model.d.data.clone(),
            k: model.k.data.clone(),
            u_std_buf: vec![0.0; s.kept_inputs.len()],
            e_buf: vec![0.0; s.kept_outputs.len()],
            next: vec![0.0; n],
            slot_buf: vec![0.0; d],
            ring: vec![0.0; model.lag * d],
            latest: model.lag - 1,
            count: 0,
            state: vec![0.0; n],
        }
    }

    /// State dimension n.
    pub fn state_dim(&self) -> usize {
        self.n
    }

    /// How this estimator works (the model's [`EstimatorKind`]).
    pub fn kind(&self) -> EstimatorKind {
        self.kind
    }

    /// True once l samples (pushed or coasted) have been seen. Before that the window kind
    /// takes the missing past as the mean (zero in the standardised scale), exactly as
    /// [`StateSpaceModel::states`] at the start of a segment, and the Kalman kind is still in
    /// its start-up transient from x̂(0) = 0.
    pub fn is_ready(&self) -> bool {
        self.count >= self.lag
    }

    /// The current state (zero before the first push).
    pub fn state(&self) -> &[f64] {
        &self.state
    }

    /// Forgets the past.
    pub fn reset(&mut self) {
        self.ring.iter_mut().for_each(|x| *x = 0.0);
        self.state.iter_mut().for_each(|x| *x = 0.0);
        self.latest = self.lag - 1;
        self.count = 0;
    }

    /// Consumes u(t), y(t) (original units, all channels) and returns the state that predicts
    /// y(t+1).
    ///
    /// # Errors
    /// [`Error::DimensionMismatch`] for wrong slice lengths, [`Error::NonFinite`] for a NaN or
    /// infinite value (row = number of samples pushed so far), [`Error::Numerical`] when the
    /// state leaves the range of finite numbers (an unstable A − K C); the estimator is
    /// unchanged then.
    pub fn push(&mut self, u: &[f64], y: &[f64]) -> Result<&[f64]> {
        self.check_u(u)?;
        if y.len() != self.q_full {
            return Err(Error::DimensionMismatch {
                what: "y",
                expected: self.q_full,
                got: y.len(),
            });
        }
        if let Some((col, &value)) = y.iter().enumerate().find(|(_, x)| !x.is_finite()) {
            return Err(Error::NonFinite { what: "y", segment: 0, row: self.count, col, value });
        }
        match self.kind {
            EstimatorKind::Kalman => {
                self.std_input(u);
                self.predicted_output();
                for (i, &c) in self.kept_y.iter().enumerate() {
                    self.e_buf[i] = (y[c] - self.y_mean[c]) * self.y_inv_std[c] - self.e_buf[i];
                }
                self.time_update();
                let (n, q) = (self.n, self.kept_y.len());
                for i in 0..n {
                    let ki = &self.k[i * q..(i + 1) * q];
                    self.next[i] += ki.iter().zip(&self.e_buf).map(|(k, e)| k * e).sum::<f64>();
                }
                self.check_next()?;
                self.kalman_commit(u, Some(y));
            }
            EstimatorKind::Window => self.window_step(u, Some(y))?,
        }
        Ok(&self.state)
    }

    /// Consumes u(t) for a step whose y(t) was not observed (the object is out of view), and
    /// returns the state that predicts y(t+1). The Kalman kind makes the time update without
    /// the measurement update, x̂(t+1) = A x̂(t) + B ũ(t): the state moves on as the model
    /// expects (an object that rolled out of view keeps rolling, one the robot turned away from
    /// keeps its place relative to the robot's motion). The window kind puts the prediction
    /// ŷ(t) = C μ(t) + D u(t) into its past in place of the missing sample.
    ///
    /// # Errors
    /// As [`StateEstimator::push`] for `u`; the estimator is unchanged then.
    pub fn coast(&mut self, u: &[f64]) -> Result<&[f64]> {
        self.check_u(u)?;
        match self.kind {
            EstimatorKind::Kalman => {
                self.std_input(u);
                self.time_update();
                self.check_next()?;
                self.kalman_commit(u, None);
            }
            EstimatorKind::Window => self.window_step(u, None)?,
        }
        Ok(&self.state)
    }

    /// Takes `next` as the Kalman state. During the first l samples the window is filled too
    /// (see [`StateEstimator::fill_slot`]), and the l-th sample starts the recursion from the
    /// window estimate, as [`StateSpaceModel::states`] does.
    fn kalman_commit(&mut self, u: &[f64], y: Option<&[f64]>) {
        if self.count >= self.lag {
            std::mem::swap(&mut self.state, &mut self.next);
            self.count += 1;
            return;
        }
        self.fill_slot(u, y);
        if self.count == self.lag {
            self.update_window_state();
        } else {
            std::mem::swap(&mut self.state, &mut self.next);
        }
    }

    /// Moves the ring on and writes the sample into the new slot: the standardised `y`, or for
    /// `None` (a missing sample) the prediction ŷ = C x̂ + D ũ from the current state.
    fn fill_slot(&mut self, u: &[f64], y: Option<&[f64]>) {
        let m = self.kept_u.len();
        if y.is_none() {
            self.std_input(u);
            self.predicted_output();
        }
        let base = self.advance(u);
        match y {
            Some(y) => {
                for (i, &c) in self.kept_y.iter().enumerate() {
                    self.ring[base + m + i] = (y[c] - self.y_mean[c]) * self.y_inv_std[c];
                }
            }
            None => {
                for i in 0..self.kept_y.len() {
                    self.ring[base + m + i] = self.e_buf[i];
                }
            }
        }
    }

    /// One window-kind step: the sample (or, for `None`, the predicted output) into the ring and
    /// μ = J p from it; if μ leaves the range of finite numbers, everything is put back.
    fn window_step(&mut self, u: &[f64], y: Option<&[f64]>) -> Result<()> {
        let (m, q) = (self.kept_u.len(), self.kept_y.len());
        let d = m + q;
        let (latest, count) = (self.latest, self.count);
        let slot = (self.latest + 1) % self.lag;
        self.slot_buf.copy_from_slice(&self.ring[slot * d..(slot + 1) * d]);
        self.next.copy_from_slice(&self.state);
        self.fill_slot(u, y);
        self.update_window_state();
        if out_of_range(&self.state) {
            self.ring[slot * d..(slot + 1) * d].copy_from_slice(&self.slot_buf);
            self.state.copy_from_slice(&self.next);
            (self.latest, self.count) = (latest, count);
            return Err(Error::Numerical(format!(
                "the window state estimate diverged after {count} samples (coasting an unstable \
                 model?)"
            )));
        }
        Ok(())
    }

    /// The model's prediction ŷ(t) = C x̂(t) + D u(t) of the next output, in original units
    /// and all channels (dropped outputs as their mean), given the next input `u` = u(t);
    /// x̂(t) is [`StateEstimator::state`].
    ///
    /// # Errors
    /// As [`StateEstimator::push`] for `u`.
    pub fn predict_output(&self, u: &[f64]) -> Result<Vec<f64>> {
        self.check_u(u)?;
        let ut: Vec<f64> =
            self.kept_u.iter().map(|&k| (u[k] - self.u_mean[k]) * self.u_inv_std[k]).collect();
        let mut y = self.y_mean.clone();
        let (m, n) = (self.kept_u.len(), self.n);
        for (i, &c) in self.kept_y.iter().enumerate() {
            let ci = &self.c[i * n..(i + 1) * n];
            let di = &self.d[i * m..(i + 1) * m];
            let v = ci.iter().zip(&self.state).map(|(c, x)| c * x).sum::<f64>()
                + di.iter().zip(&ut).map(|(d, u)| d * u).sum::<f64>();
            y[c] = self.y_mean[c] + self.y_std[c] * v;
        }
        Ok(y)
    }

    fn check_u(&self, u: &[f64]) -> Result<()> {
        if u.len() != self.m_full {
            return Err(Error::DimensionMismatch {
                what: "u",
                expected: self.m_full,
                got: u.len(),
            });
        }
        if let Some((col, &value)) = u.iter().enumerate().find(|(_, x)| !x.is_finite()) {
            return Err(Error::NonFinite { what: "u", segment: 0, row: self.count, col, value });
        }
        Ok(())
    }

    /// Standardised kept inputs of `u` into `u_std_buf`.
    fn std_input(&mut self, u: &[f64]) {
        for (i, &c) in self.kept_u.iter().enumerate() {
            self.u_std_buf[i] = (u[c] - self.u_mean[c]) * self.u_inv_std[c];
        }
    }

    /// ŷ = C x̂ + D ũ (standardised) into `e_buf`.
    fn predicted_output(&mut self) {
        let (m, n) = (self.kept_u.len(), self.n);
        for i in 0..self.kept_y.len() {
            let ci = &self.c[i * n..(i + 1) * n];
            let di = &self.d[i * m..(i + 1) * m];
            self.e_buf[i] = ci.iter().zip(&self.state).map(|(c, x)| c * x).sum::<f64>()
                + di.iter().zip(&self.u_std_buf).map(|(d, u)| d * u).sum::<f64>();
        }
    }

    /// `next` = A x̂ + B ũ.
    fn time_update(&mut self) {
        let (m, n) = (self.kept_u.len(), self.n);
        for i in 0..n {
            let ai = &self.a[i * n..(i + 1) * n];
            let bi = &self.b[i * m..(i + 1) * m];
            self.next[i] = ai.iter().zip(&self.state).map(|(a, x)| a * x).sum::<f64>()
                + bi.iter().zip(&self.u_std_buf).map(|(b, u)| b * u).sum::<f64>();
        }
    }

    /// An error if `next` diverged (the estimator is then unchanged).
    fn check_next(&self) -> Result<()> {
        if out_of_range(&self.next) {
            return Err(Error::Numerical(format!(
                "the state estimate diverged after {} samples: the model's predictor is unstable",
                self.count
            )));
        }
        Ok(())
    }

    /// Moves the ring on by one slot, writes the standardised kept inputs of `u` into it (and
    /// into `u_std_buf`) and returns the slot's offset.
    fn advance(&mut self, u: &[f64]) -> usize {
        let d = self.kept_u.len() + self.kept_y.len();
        self.latest = (self.latest + 1) % self.lag;
        let base = self.latest * d;
        for (i, &c) in self.kept_u.iter().enumerate() {
            let v = (u[c] - self.u_mean[c]) * self.u_inv_std[c];
            self.u_std_buf[i] = v;
            self.ring[base + i] = v;
        }
        self.count += 1;
        base
    }

    /// μ = J p from the ring.
    fn update_window_state(&mut self) {
        let (m, q, l, n) = (self.kept_u.len(), self.kept_y.len(), self.lag, self.n);
        let d = m + q;
        self.state.iter_mut().for_each(|x| *x = 0.0);
        // p(t+1) = [ũ(t), …, ũ(t−l+1); ỹ(t), …, ỹ(t−l+1)]: lag i ↔ i−1 samples back.
        for i in 1..=l {
            let slot = (self.latest + l - (i - 1)) % l;
            let z = &self.ring[slot * d..(slot + 1) * d];
            for c in 0..m {
                let col = (i - 1) * m + c;
                let v = z[c];
                let kc = &self.kcols[col * n..(col + 1) * n];
                for (s, k) in self.state.iter_mut().zip(kc) {
                    *s += k * v;
                }
            }
            for c in 0..q {
                let col = l * m + (i - 1) * q + c;
                let v = z[m + c];
                let kc = &self.kcols[col * n..(col + 1) * n];
                for (s, k) in self.state.iter_mut().zip(kc) {
                    *s += k * v;
                }
            }
        }
    }
}

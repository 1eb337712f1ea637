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
//! μ(t) = K p(t), with K the n × l(m+q) estimator matrix (rows: the leading canonical directions)
//! and p(t) = [ũ(t−1..t−l); ỹ(t−1..t−l)]. Before l samples exist (start of a segment, or a fresh
//! [`StateEstimator`]) the missing past is taken as the mean (zero in the standardised scale);
//! [`StateSpaceModel::states`] and the estimator agree on this.
//!
//! # Storage
//! Matrices are stored as row-major [`Matrix`] values so the model round-trips through serde
//! (e.g. JSON) exactly; accessors return faer [`Mat`].

use faer::{Mat, MatRef};
use serde::{Deserialize, Serialize};

use crate::cva::{CvaMethod, IoData, Scaling, mm};
use crate::error::{Error, Result};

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
    /// R̂, the residual covariance of the output equation (q'×q', standardised scale).
    pub fn r(&self) -> Mat<f64> {
        self.r.to_mat()
    }
    /// The estimator matrix K (n × l(m'+q')) acting on the standardised past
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

    /// The state μ(t) for every row of every segment (N_s × n each). Rows t < l use a past
    /// padded with the mean (see the module documentation).
    ///
    /// # Errors
    /// [`Error::DimensionMismatch`] when the data have other channel counts than the model.
    pub fn states(&self, data: &IoData) -> Result<Vec<Mat<f64>>> {
        self.check_data(data)?;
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
        Ok(out)
    }

    /// First row of a segment that [`StateSpaceModel::predict`] fills for `steps`-ahead
    /// prediction: l + steps − 1.
    pub fn first_predicted_row(&self, steps: usize) -> usize {
        self.lag + steps.max(1) - 1
    }

    /// `steps`-ahead prediction of y (original units, all channels) for every segment: row t
    /// holds the prediction of y(t) from the past up to t − steps and the inputs up to t
    /// (μ(t−steps+1) propagated with the known inputs). Rows before
    /// [`StateSpaceModel::first_predicted_row`] have no full past window and are NaN.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for `steps = 0`, [`Error::DimensionMismatch`] for data with
    /// other channel counts.
    pub fn predict(&self, data: &IoData, steps: usize) -> Result<Vec<Mat<f64>>> {
        if steps == 0 {
            return Err(Error::InvalidParameter {
                name: "steps",
                reason: "must be at least 1".into(),
            });
        }
        let states = self.states(data)?;
        let (n, mk, qk, qf) = (
            self.order,
            self.scaling.kept_inputs.len(),
            self.scaling.kept_outputs.len(),
            self.n_outputs(),
        );
        let first = self.first_predicted_row(steps);
        let mut out = Vec::with_capacity(states.len());
        let mut x = vec![0.0; n];
        let mut xn = vec![0.0; n];
        let mut ut = vec![0.0; mk];
        let mut yk = vec![0.0; qk];
        let mut row = vec![0.0; qf];
        for (seg, mu) in data.segments().iter().zip(&states) {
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
                self.std_u(|c| seg.u[(t, c)], &mut ut);
                self.output(&x, &ut, &mut yk);
                self.unstd_y(&yk, &mut row);
                for (c, v) in row.iter().enumerate() {
                    pred[(t, c)] = *v;
                }
            }
            out.push(pred);
        }
        Ok(out)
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
    /// `x0` (default zero, the state of a past at the mean). Returns N×q outputs in original units.
    ///
    /// # Errors
    /// [`Error::DimensionMismatch`] for a wrong number of input columns or a wrong `x0` length,
    /// [`Error::NonFinite`] for a NaN or infinite input.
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
            Some(x0) => x0.to_vec(),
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
            std::mem::swap(&mut x, &mut xn);
        }
        Ok(y)
    }

    /// The j-th Markov parameter in original units (q×m, zero rows/columns for dropped
    /// channels): D for j = 0, C A^{j−1} B for j ≥ 1. These do not depend on the state basis.
    pub fn markov_parameters(&self, j: usize) -> Mat<f64> {
        let s = &self.scaling;
        let std_h = if j == 0 {
            self.d.to_mat()
        } else {
            let mut x = self.b.to_mat();
            let a = self.a.to_mat();
            for _ in 1..j {
                x = mm(a.as_ref(), x.as_ref());
            }
            mm(self.c.to_mat().as_ref(), x.as_ref())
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
        crate::cva::scale_in_place(&mut cov, s);
        Ok(cov)
    }
}

/// Online state estimator: keeps the l most recent standardised (u, y) in a preallocated ring
/// buffer and returns μ(t+1) = K p(t+1) after each sample, without allocating.
#[derive(Debug, Clone)]
pub struct StateEstimator {
    /// Estimator matrix stored column by column (column `col` at `col*n..(col+1)*n`).
    kcols: Vec<f64>,
    n: usize,
    lag: usize,
    m_full: usize,
    q_full: usize,
    kept_u: Vec<usize>,
    kept_y: Vec<usize>,
    u_mean: Vec<f64>,
    u_std: Vec<f64>,
    y_mean: Vec<f64>,
    y_std: Vec<f64>,
    /// C (kept outputs × n) and D (kept outputs × kept inputs), row-major, standardised: the
    /// output prediction used by [`StateEstimator::coast`].
    c: Vec<f64>,
    d: Vec<f64>,
    /// Standardised kept input of the sample being pushed (scratch).
    u_std_buf: Vec<f64>,
    /// Ring of l standardised samples [ũ; ỹ] (kept channels).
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
            kcols,
            n,
            lag: model.lag,
            m_full: s.u_mean.len(),
            q_full: s.y_mean.len(),
            kept_u: s.kept_inputs.clone(),
            kept_y: s.kept_outputs.clone(),
            u_mean: s.u_mean.clone(),
            u_std: s.u_std.clone(),
            y_mean: s.y_mean.clone(),
            y_std: s.y_std.clone(),
            c: model.c.data.clone(),
            d: model.d.data.clone(),
            u_std_buf: vec![0.0; s.kept_inputs.len()],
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

    /// True once l samples have been pushed. Before that the missing past is the mean (zero in
    /// the standardised scale), exactly as in [`StateSpaceModel::states`] at the start of a
    /// segment.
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

    /// Consumes u(t), y(t) (original units, all channels) and returns μ(t+1), the state that
    /// predicts y(t+1).
    ///
    /// # Errors
    /// [`Error::DimensionMismatch`] for wrong slice lengths, [`Error::NonFinite`] for a NaN or
    /// infinite value (row = number of samples pushed so far); the estimator is unchanged then.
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
        let m = self.kept_u.len();
        let base = self.advance(u);
        for (i, &c) in self.kept_y.iter().enumerate() {
            self.ring[base + m + i] = (y[c] - self.y_mean[c]) / self.y_std[c];
        }
        self.update_state();
        Ok(&self.state)
    }

    /// Consumes u(t) for a step whose y(t) was not observed (the object is out of view), and
    /// returns μ(t+1). The missing y(t) is replaced by the model's prediction
    /// ŷ(t) = C μ(t) + D u(t), so the state moves on as the model expects (an object that rolled
    /// out of view keeps rolling, one the robot turned away from keeps its place relative to the
    /// robot's motion), and when the object comes back the past window holds predicted samples
    /// for the missing ones.
    ///
    /// # Errors
    /// As [`StateEstimator::push`] for `u`; the estimator is unchanged then.
    pub fn coast(&mut self, u: &[f64]) -> Result<&[f64]> {
        self.check_u(u)?;
        let m = self.kept_u.len();
        let base = self.advance(u);
        for i in 0..self.kept_y.len() {
            self.ring[base + m + i] = self.output_std(i, &self.u_std_buf);
        }
        self.update_state();
        Ok(&self.state)
    }

    /// The model's prediction ŷ(t) = C μ(t) + D u(t) of the next output, in original units and
    /// all channels (dropped outputs as their mean), given the next input `u` = u(t); μ(t) is
    /// [`StateEstimator::state`]. It is the value [`StateEstimator::coast`] puts in for a
    /// missing observation.
    ///
    /// # Errors
    /// As [`StateEstimator::push`] for `u`.
    pub fn predict_output(&self, u: &[f64]) -> Result<Vec<f64>> {
        self.check_u(u)?;
        let ut: Vec<f64> =
            self.kept_u.iter().map(|&k| (u[k] - self.u_mean[k]) / self.u_std[k]).collect();
        let mut y = self.y_mean.clone();
        for (i, &c) in self.kept_y.iter().enumerate() {
            y[c] = self.y_mean[c] + self.y_std[c] * self.output_std(i, &ut);
        }
        Ok(y)
    }

    /// Kept output `i` of ỹ = C μ + D ũ (standardised), for the current state μ and the
    /// standardised kept inputs `ut`.
    fn output_std(&self, i: usize, ut: &[f64]) -> f64 {
        let (m, n) = (self.kept_u.len(), self.n);
        let ci = &self.c[i * n..(i + 1) * n];
        let di = &self.d[i * m..(i + 1) * m];
        ci.iter().zip(&self.state).map(|(c, x)| c * x).sum::<f64>()
            + di.iter().zip(ut).map(|(d, u)| d * u).sum::<f64>()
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

    /// Moves the ring on by one slot, writes the standardised kept inputs of `u` into it (and
    /// into `u_std_buf`) and returns the slot's offset.
    fn advance(&mut self, u: &[f64]) -> usize {
        let d = self.kept_u.len() + self.kept_y.len();
        self.latest = (self.latest + 1) % self.lag;
        let base = self.latest * d;
        for (i, &c) in self.kept_u.iter().enumerate() {
            let v = (u[c] - self.u_mean[c]) / self.u_std[c];
            self.u_std_buf[i] = v;
            self.ring[base + i] = v;
        }
        self.count += 1;
        base
    }

    /// μ = K p from the ring.
    fn update_state(&mut self) {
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

//! Canonical variate analysis (CVA) of input/output data: section 2.2 of Uchibe, Asada and Hosoda
//! (ICCV 1998), after Larimore.
//!
//! # Data
//! Input/output records come as an [`IoData`]: one or more [`IoSegment`]s (rows are time steps,
//! `u` is N×m, `y` is N×q). A window of past and future never straddles two segments, so a gap in
//! the observations (an object out of view) is expressed by cutting the record into segments. A
//! segment too short for the lag l and horizon k is skipped.
//!
//! # Standardised scale
//! Every channel is standardised (mean and population standard deviation over all segments) before
//! identification, and the scaling is stored in the model so that predictions come back in original
//! units. All covariances, the residual covariance R̂ and log|R̂| are in the standardised scale:
//! log|R̂| < 0 then means "the one-step prediction error is smaller than the signal", which makes
//! the paper's lag rule independent of pixel units. A channel whose standard deviation is at most
//! [`CvaParams::drop_tolerance`] times its largest magnitude (an unused motor, a goal corner that
//! never moves) carries no information; it is dropped from the identification and reported in
//! [`Scaling`]. The model predicts a dropped output as its constant mean.
//!
//! # Past, future and horizon
//! p(t) = [u(t−1); …; u(t−l); y(t−1); …; y(t−l)] (kept channels, this order) and
//! f(t) = [y(t); …; y(t+k−1)]. A segment of N samples gives the N − k − l + 1 windows t = l..=N−k
//! (0-based). The horizon defaults to k = l, raised to ⌈n/q⌉ when that is larger so that the
//! requested order n is reachable (the canonical correlations number min(l(m+q), kq)).
//!
//! # Regularisation
//! Σpp and Σff are whitened by their Cholesky factors after adding ε·trace/dim·I
//! ([`CvaParams::regularization`], default 1e-10). This is far below the sampling noise of any
//! covariance estimate, so it changes nothing measurable on well-posed data, and it keeps
//! near-singular covariances (collinear channels) from producing NaN. The least-squares normal
//! equations and R̂ receive the same relative regularisation.
//!
//! # Methods
//! [`CvaMethod::PaperLiteral`] follows the paper's steps 1–5: the CCA of p(t) and f(t). With inputs,
//! the future outputs f(t) contain the response to the future inputs u(t..t+k−1), which the state
//! cannot know; the CCA then spends canonical directions on that part and the state estimate is
//! biased. [`CvaMethod::FutureInputsRemoved`] (the default, Larimore's CVA for systems with inputs)
//! projects the future inputs out of both the past and the future first, i.e. performs the CCA on the
//! conditional covariances Σpp|uf, Σpf|uf, Σff|uf. The estimator matrix is then applied to the raw
//! past, and Θ = [A B; C D] is fitted by least squares on [μ(t+1); y(t)] = Θ [μ(t); u(t)] in both
//! methods.
//!
//! # Canonical correlations
//! The canonical correlations are the singular values of W = Lpp⁻¹ Σpf Lff⁻ᵀ. They and the leading
//! left singular vectors are obtained from the symmetric eigendecomposition of the smaller of WᵀW
//! and WWᵀ (about twice as fast as a thin SVD at the sizes of the lag search); the thin SVD is the
//! fallback when a needed singular value is below 1e-6 of the largest, where U = W V Σ⁻¹ would lose
//! accuracy.
//!
//! # Fast covariances
//! Every block of every covariance (and of the least-squares normal equations, since
//! μ(t) = K p(t) and μ(t+1) = K p(t+1)) is a sum Σ_t z(t+α) z(t+β)ᵀ of the standardised data
//! z = [u; y]. These are all obtained from the lagged products Γ(τ) = Σ_s z(s) z(s+τ)ᵀ, computed
//! once per segment for τ = 0..l_max+k_max−1 by one matrix product, minus a few exact boundary
//! outer products (kept as cumulative head and tail sums). Each (l, n) then costs only small dense
//! algebra on matrices of size l(m+q) and k(m+q). [`covariances_direct`] builds the explicit
//! block-Hankel matrices instead and serves as the reference.

use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatRef, Par, Side};
use serde::{Deserialize, Serialize};

pub use crate::data::{Centring, Gap, IoData, IoSegment, Scaling};
use crate::error::{Error, Result};
use crate::kalman::{dare, spd_inverse, spectral_radius};
pub(crate) use crate::linalg::{
    chol_lower, log_det_spd, mm, scale_in_place, solve_l, solve_lt, sub,
};
pub use crate::model::CvaMethod;
use crate::model::{EstimatorKind, StateSpaceModel};

/// How the steady-state Kalman gain K of the innovation form is obtained from the residuals
/// w(t) = μ(t+1) − A μ(t) − B u(t) and e(t) = y(t) − C μ(t) − D u(t) of the fit, with sample
/// covariances Q = E[w wᵀ], S = E[w eᵀ], R = E[e eᵀ].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum GainMethod {
    /// K = S R⁻¹, the regression of the state residual on the innovation (SIPPY's PARSIM
    /// reading; exact when μ is the steady-state Kalman state). If A − K C is not stable, the
    /// Riccati gain is taken instead.
    #[default]
    #[serde(alias = "regression")]
    Regression,
    /// K from the stabilising solution of the Riccati equation of (A, C, Q, S, R)
    /// ([`crate::kalman::dare`]), as SIPPY's CVA does.
    #[serde(alias = "riccati")]
    Riccati,
}

/// Settings of one CVA fit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct CvaParams {
    /// Which CCA defines the state.
    pub method: CvaMethod,
    /// Future horizon k; `None` means k = max(l, ⌈n/q⌉).
    pub horizon: Option<usize>,
    /// Relative ridge ε added as ε·trace/dim·I to covariances before Cholesky factorisation.
    pub regularization: f64,
    /// A channel with std ≤ `drop_tolerance`·max|x| is treated as constant and dropped.
    pub drop_tolerance: f64,
    /// How the model estimates its state from data (default: the recursive Kalman predictor).
    pub estimator: EstimatorKind,
    /// How the Kalman gain is obtained from the fit's residuals.
    pub gain: GainMethod,
    /// Which channel offsets are removed.
    pub centre: Centring,
}

impl Default for CvaParams {
    fn default() -> Self {
        Self {
            method: CvaMethod::default(),
            horizon: None,
            regularization: 1e-10,
            drop_tolerance: 1e-10,
            estimator: EstimatorKind::default(),
            gain: GainMethod::default(),
            centre: Centring::default(),
        }
    }
}

impl CvaParams {
    /// Checks the parameters before any numerics.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for a zero horizon or a regularisation / drop tolerance that is
    /// negative, not finite, or not below 1.
    pub fn validate(&self) -> Result<()> {
        if self.horizon == Some(0) {
            return Err(Error::InvalidParameter {
                name: "horizon",
                reason: "must be at least 1".into(),
            });
        }
        for (name, v) in
            [("regularization", self.regularization), ("drop_tolerance", self.drop_tolerance)]
        {
            if !(v.is_finite() && (0.0..1.0).contains(&v)) {
                return Err(Error::InvalidParameter {
                    name,
                    reason: format!("must be in [0, 1), got {v}"),
                });
            }
        }
        Ok(())
    }
}

/// The default future horizon for lag `l` and largest order `n_max` with `q` kept outputs:
/// k = max(l, ⌈n_max/q⌉).
pub fn default_horizon(lag: usize, n_max: usize, q: usize) -> usize {
    lag.max(n_max.div_ceil(q.max(1)))
}

/// Sample covariances of one (l, k) in the standardised scale, divided by the number of windows.
/// The past is ordered as p(t) = [u(t−1..t−l); y(t−1..t−l)], the future inputs as
/// [u(t); …; u(t+k−1)] (kept channels only).
#[derive(Debug, Clone, PartialEq)]
pub struct Covariances {
    /// Σpp, l(m+q) square.
    pub pp: Mat<f64>,
    /// Σpf, l(m+q)×kq.
    pub pf: Mat<f64>,
    /// Σff, kq square.
    pub ff: Mat<f64>,
    /// Σp,uf: past against future inputs, l(m+q)×km.
    pub pu: Mat<f64>,
    /// Σuf,uf, km square.
    pub uu: Mat<f64>,
    /// Σf,uf, kq×km.
    pub fu: Mat<f64>,
    /// Number of windows N_eff summed over the segments used.
    pub n_eff: usize,
}

/// Covariances of one (l, k) by the fast lagged-product path.
///
/// # Errors
/// [`Error::InvalidParameter`] for zero lag or horizon, [`Error::TooFewSamples`] when the data
/// have fewer windows than the window dimension + 1, [`Error::Empty`] when all outputs are constant.
pub fn covariances(data: &IoData, lag: usize, horizon: usize) -> Result<Covariances> {
    check_lag_horizon(lag, horizon)?;
    let scaling = Scaling::from_data(data, CvaParams::default().drop_tolerance)?;
    let engine = Engine::new(data, scaling, lag, horizon);
    let (g, n_eff) = engine.gram(lag, horizon, false)?;
    let ix = Indices::new(engine.m, engine.q, lag, horizon);
    let s = 1.0 / n_eff as f64;
    Ok(Covariances {
        pp: sub(g.as_ref(), &ix.p, &ix.p, s),
        pf: sub(g.as_ref(), &ix.p, &ix.f, s),
        ff: sub(g.as_ref(), &ix.f, &ix.f, s),
        pu: sub(g.as_ref(), &ix.p, &ix.uf, s),
        uu: sub(g.as_ref(), &ix.uf, &ix.uf, s),
        fu: sub(g.as_ref(), &ix.f, &ix.uf, s),
        n_eff,
    })
}

/// Covariances of one (l, k) from explicit block-Hankel matrices (the reference for
/// [`covariances`]; slower, same results to rounding).
///
/// # Errors
/// As [`covariances`].
pub fn covariances_direct(data: &IoData, lag: usize, horizon: usize) -> Result<Covariances> {
    check_lag_horizon(lag, horizon)?;
    let scaling = Scaling::from_data(data, CvaParams::default().drop_tolerance)?;
    let (m, q) = (scaling.kept_inputs.len(), scaling.kept_outputs.len());
    let d = m + q;
    let (l, k) = (lag, horizon);
    let n_eff: usize =
        data.segments().iter().map(|s| (s.y.nrows() + 1).saturating_sub(k + l)).sum();
    let needed = (l + k) * d + 1;
    if n_eff < needed {
        return Err(Error::TooFewSamples { needed, got: n_eff, lag, horizon });
    }
    let mut p = Mat::<f64>::zeros(n_eff, l * d);
    let mut f = Mat::<f64>::zeros(n_eff, k * q);
    let mut uf = Mat::<f64>::zeros(n_eff, k * m);
    let mut row = 0;
    for seg in data.segments() {
        let n = seg.y.nrows();
        if n + 1 < k + l + 1 {
            continue;
        }
        let z = scaling.standardise(seg);
        for t in l..=n - k {
            for i in 1..=l {
                for c in 0..m {
                    p[(row, (i - 1) * m + c)] = z[(t - i) * d + c];
                }
                for c in 0..q {
                    p[(row, l * m + (i - 1) * q + c)] = z[(t - i) * d + m + c];
                }
            }
            for j in 0..k {
                for c in 0..q {
                    f[(row, j * q + c)] = z[(t + j) * d + m + c];
                }
                for c in 0..m {
                    uf[(row, j * m + c)] = z[(t + j) * d + c];
                }
            }
            row += 1;
        }
    }
    let s = 1.0 / n_eff as f64;
    let cov = |a: &Mat<f64>, b: &Mat<f64>| {
        let mut out = mm(a.transpose(), b.as_ref());
        scale_in_place(&mut out, s);
        out
    };
    Ok(Covariances {
        pp: cov(&p, &p),
        pf: cov(&p, &f),
        ff: cov(&f, &f),
        pu: cov(&p, &uf),
        uu: cov(&uf, &uf),
        fu: cov(&f, &uf),
        n_eff,
    })
}

/// Fits one model with lag `lag` and order `order`, on all windows of the data.
///
/// # Errors
/// [`Error::InvalidParameter`] for a zero lag, zero order or invalid `params`;
/// [`Error::OrderOutOfRange`] when `order` exceeds min(l(m+q), kq) (kept channels);
/// [`Error::TooFewSamples`]; [`Error::Empty`] when every output is constant.
pub fn fit(data: &IoData, lag: usize, order: usize, params: &CvaParams) -> Result<StateSpaceModel> {
    params.validate()?;
    if lag == 0 {
        return Err(Error::InvalidParameter { name: "lag", reason: "must be at least 1".into() });
    }
    if order == 0 {
        return Err(Error::OrderOutOfRange { order, max: 0 });
    }
    let horizon = |q: usize| params.horizon.unwrap_or_else(|| default_horizon(lag, order, q));
    let (engine, _) = crate::order::centred_engine(
        data,
        params.centre,
        params.drop_tolerance,
        crate::order::TestPast::Fixed(lag),
        params.regularization,
        |q| (lag, horizon(q)),
    )?;
    let (m, q) = (engine.m, engine.q);
    let k = horizon(q);
    let max = (lag * (m + q)).min(k * q);
    if order > max {
        return Err(Error::OrderOutOfRange { order, max });
    }
    let lf = engine.lag_fit(lag, k, false, order, params.method, params.regularization)?;
    let of = lf.order_fit(order, params.regularization)?;
    engine.model(&lf, &of, params.method, params.estimator, params.gain)
}

fn check_lag_horizon(lag: usize, horizon: usize) -> Result<()> {
    if lag == 0 {
        return Err(Error::InvalidParameter { name: "lag", reason: "must be at least 1".into() });
    }
    if horizon == 0 {
        return Err(Error::InvalidParameter {
            name: "horizon",
            reason: "must be at least 1".into(),
        });
    }
    Ok(())
}

/// `col` += `a`·`scale`, entry by entry.
fn add_scaled(col: &mut [f64], a: &[f64], scale: f64) {
    for (v, &ai) in col.iter_mut().zip(a) {
        *v += ai * scale;
    }
}

/// All singular values of `w` (descending) and its leading `r_max` left singular vectors.
///
/// The singular vectors come from the symmetric eigendecomposition of the smaller Gram matrix
/// (WᵀW or WWᵀ), which costs about half a thin SVD at the sizes of the lag search; when a needed
/// singular value is too small for U = W V Σ⁻¹ to be accurate (below 1e-6 of the largest), the
/// thin SVD is used instead.
fn leading_singular(w: MatRef<'_, f64>, r_max: usize) -> Result<(Vec<f64>, Mat<f64>)> {
    let (p, f) = (w.nrows(), w.ncols());
    let r = r_max.min(p.min(f));
    let fail = || Error::Numerical("eigendecomposition of the whitened Σpf".into());
    if f <= p {
        // WᵀW = V Σ² Vᵀ, U = W V Σ⁻¹.
        let g = mm(w.transpose(), w);
        let evd = g.self_adjoint_eigen(Side::Lower).map_err(|_| fail())?;
        let (vals, vecs) = (evd.S().column_vector(), evd.U());
        let canon: Vec<f64> = (0..f).rev().map(|i| vals[i].max(0.0).sqrt()).collect();
        let top = canon.first().copied().unwrap_or(0.0);
        if r == 0 || canon[r - 1] > 1e-6 * top {
            let v = Mat::from_fn(f, r, |i, j| vecs[(i, f - 1 - j)] / canon[j]);
            return Ok((canon, mm(w, v.as_ref())));
        }
    } else {
        // WWᵀ = U Σ² Uᵀ directly.
        let g = mm(w, w.transpose());
        let evd = g.self_adjoint_eigen(Side::Lower).map_err(|_| fail())?;
        let (vals, vecs) = (evd.S().column_vector(), evd.U());
        let canon: Vec<f64> = (0..p).rev().take(f).map(|i| vals[i].max(0.0).sqrt()).collect();
        return Ok((canon, Mat::from_fn(p, r, |i, j| vecs[(i, p - 1 - j)])));
    }
    let svd = w.thin_svd().map_err(|_| Error::Numerical("SVD of the whitened Σpf".into()))?;
    let canon: Vec<f64> = svd.S().column_vector().iter().copied().collect();
    Ok((canon, svd.U().submatrix(0, 0, p, r).to_owned()))
}

// ---------------------------------------------------------------------------------------------
// The identification engine shared by `fit` and `order::identify`.

/// Index lists into the window Gram matrix of w(t) = [z(t−l); …; z(t+k−1)].
struct Indices {
    p: Vec<usize>,
    p_next: Vec<usize>,
    f: Vec<usize>,
    uf: Vec<usize>,
}

impl Indices {
    /// Adds `offset` to every index (the same window inside a longer one).
    fn shift(&mut self, offset: usize) {
        for v in [&mut self.p, &mut self.p_next, &mut self.f, &mut self.uf] {
            for i in v.iter_mut() {
                *i += offset;
            }
        }
    }

    fn new(m: usize, q: usize, l: usize, k: usize) -> Self {
        let d = m + q;
        // Block b of the window holds z(t + b − l).
        let past = |shift: usize| {
            let mut v = Vec::with_capacity(l * d);
            for i in 1..=l {
                let b = l + shift - i;
                v.extend((0..m).map(|c| b * d + c));
            }
            for i in 1..=l {
                let b = l + shift - i;
                v.extend((0..q).map(|c| b * d + m + c));
            }
            v
        };
        let mut f = Vec::with_capacity(k * q);
        let mut uf = Vec::with_capacity(k * m);
        for j in 0..k {
            f.extend((0..q).map(|c| (l + j) * d + m + c));
            uf.extend((0..m).map(|c| (l + j) * d + c));
        }
        Self { p: past(0), p_next: past(1), f, uf }
    }
}

/// The Gram matrix of the common sample of an [`Engine`] ([`Engine::common_gram`]).
pub(crate) struct CommonGram {
    g: Mat<f64>,
    n_eff: usize,
    l_max: usize,
    k_max: usize,
}

/// Cumulative boundary sums: per τ, one buffer of d×d column-major blocks, block `count` at
/// `count·d²`.
type CumulativeSums = Vec<Vec<f64>>;

/// Lagged products of one segment.
struct SegProducts {
    n: usize,
    /// Γ(τ) = Σ_{s=0}^{n−1−τ} z(s) z(s+τ)ᵀ, τ = 0..=τ_max.
    gamma: Vec<Mat<f64>>,
    /// head[τ], block c = Σ_{s<c} z(s) z(s+τ)ᵀ.
    head: CumulativeSums,
    /// tail[τ], block c = Σ over the last c terms of Γ(τ).
    tail: CumulativeSums,
}

/// Standardised data and lagged products, ready for any (l ≤ l_max, k ≤ k_max). The products do
/// not depend on (l_max, k_max), only on how far they reach: [`Engine::reshape`] moves the common
/// sample to another (l_max, k_max) and computes only the lagged products not yet there, so the
/// lag search, the VARX past search and the state fit share one set.
pub(crate) struct Engine {
    pub(crate) scaling: Scaling,
    pub(crate) m: usize,
    pub(crate) q: usize,
    l_max: usize,
    k_max: usize,
    /// Standardised data of every segment, row-major N×(m+q).
    zs: Vec<Vec<f64>>,
    /// Largest τ and boundary count the products reach.
    tau_max: usize,
    c_max: usize,
    segs: Vec<SegProducts>,
}

impl std::fmt::Debug for Engine {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Engine").field("m", &self.m).field("q", &self.q).finish_non_exhaustive()
    }
}

impl Engine {
    /// Standardises the data and computes the lagged products for all l ≤ `l_max`, k ≤ `k_max`.
    pub(crate) fn new(data: &IoData, scaling: Scaling, l_max: usize, k_max: usize) -> Self {
        let (m, q) = (scaling.kept_inputs.len(), scaling.kept_outputs.len());
        let d = m + q;
        let tau_max = l_max + k_max - 1;
        let c_max = l_max + k_max - 1;
        let zs: Vec<Vec<f64>> = data.segments().iter().map(|s| scaling.standardise(s)).collect();
        let segs = zs
            .iter()
            .map(|z| {
                let n = z.len() / d.max(1);
                if n < l_max + k_max {
                    // No window for the largest (l, k); smaller ones may still fit.
                    Self::products_small(z, n, d, tau_max, c_max)
                } else {
                    Self::products(z, n, d, tau_max, c_max)
                }
            })
            .collect();
        Self { scaling, m, q, l_max, k_max, zs, tau_max, c_max, segs }
    }

    /// Moves the common sample to (l_max, k_max), extending the products if they do not reach.
    pub(crate) fn reshape(&mut self, l_max: usize, k_max: usize) {
        let need = l_max + k_max - 1;
        let d = self.m + self.q;
        if need > self.tau_max || need > self.c_max {
            for (seg, z) in self.segs.iter_mut().zip(&self.zs) {
                let n = seg.n;
                let from = seg.gamma.len();
                if n > need && from <= need {
                    seg.gamma.extend(Self::lagged(z, n, d, from, need));
                }
                for tau in seg.gamma.len()..=need {
                    let rows = n.saturating_sub(tau);
                    let g = if rows == 0 {
                        Mat::zeros(d, d)
                    } else {
                        let x = MatRef::from_row_major_slice(&z[..rows * d], rows, d);
                        let y = MatRef::from_row_major_slice(&z[tau * d..n * d], rows, d);
                        mm(x.transpose(), y)
                    };
                    seg.gamma.push(g);
                }
                let (head, tail) = Self::heads_tails(z, n, d, need, need);
                seg.head = head;
                seg.tail = tail;
            }
            self.tau_max = self.tau_max.max(need);
            self.c_max = self.c_max.max(need);
        }
        self.l_max = l_max;
        self.k_max = k_max;
    }

    /// The standardised data of every segment (row-major N×(m+q)).
    pub(crate) fn standardised(&self) -> &[Vec<f64>] {
        &self.zs
    }

    /// Σ z(t) z(t)ᵀ over every sample of every segment (standardised, d×d).
    pub(crate) fn zero_lag_products(&self) -> Mat<f64> {
        let d = self.m + self.q;
        let mut s = Mat::<f64>::zeros(d, d);
        for seg in &self.segs {
            s += &seg.gamma[0];
        }
        s
    }

    /// acc += z(s) z(s+τ)ᵀ.
    fn outer_add(acc: &mut Mat<f64>, z: &[f64], d: usize, s: usize, tau: usize) {
        let (a, b) = (&z[s * d..(s + 1) * d], &z[(s + tau) * d..(s + tau + 1) * d]);
        for (j, &bj) in b.iter().enumerate() {
            add_scaled(acc.col_as_slice_mut(j), a, bj);
        }
    }

    /// `block` (d×d, column-major, contiguous) += z(s) z(s+τ)ᵀ, the same sums as
    /// [`Engine::outer_add`].
    fn outer_add_block(block: &mut [f64], z: &[f64], d: usize, s: usize, tau: usize) {
        let (a, b) = (&z[s * d..(s + 1) * d], &z[(s + tau) * d..(s + tau + 1) * d]);
        for (col, &bj) in block.chunks_exact_mut(d).zip(b) {
            add_scaled(col, a, bj);
        }
    }

    fn heads_tails(
        z: &[f64],
        n: usize,
        d: usize,
        tau_max: usize,
        c_max: usize,
    ) -> (CumulativeSums, CumulativeSums) {
        let dd = d * d;
        // Block c + 1 is block c plus the outer product of sample `at(c)`.
        let cumulative = |cm: usize, at: &dyn Fn(usize) -> usize, tau: usize| {
            let mut sums = vec![0.0; (cm + 1) * dd];
            for c in 0..cm {
                let (done, next) = sums.split_at_mut((c + 1) * dd);
                let next = &mut next[..dd];
                next.copy_from_slice(&done[c * dd..]);
                Self::outer_add_block(next, z, d, at(c), tau);
            }
            sums
        };
        let mut head = Vec::with_capacity(tau_max + 1);
        let mut tail = Vec::with_capacity(tau_max + 1);
        for tau in 0..=tau_max {
            let avail = n.saturating_sub(tau);
            let cm = c_max.min(avail);
            head.push(cumulative(cm, &|c| c, tau));
            tail.push(cumulative(cm, &|c| avail - 1 - c, tau));
        }
        (head, tail)
    }

    /// Γ(τ) for τ = `from`..=`to` of a segment of n > `to` samples. The common range s < n − to
    /// in one product Xᵀ·Y, where Y is an overlapping strided view whose row s is
    /// [z(s+from), …, z(s+to)]; the remaining terms of each τ added one by one.
    fn lagged(z: &[f64], n: usize, d: usize, from: usize, to: usize) -> Vec<Mat<f64>> {
        let n0 = n - to;
        let width = d * (to - from + 1);
        let x = MatRef::from_row_major_slice(&z[..n0 * d], n0, d);
        let y = MatRef::from_row_major_slice_with_stride(&z[from * d..], n0, width, d);
        let all = mm(x.transpose(), y);
        (from..=to)
            .map(|tau| {
                let mut g = all.as_ref().submatrix(0, (tau - from) * d, d, d).to_owned();
                for s in n0..n - tau {
                    Self::outer_add(&mut g, z, d, s, tau);
                }
                g
            })
            .collect()
    }

    fn products(z: &[f64], n: usize, d: usize, tau_max: usize, c_max: usize) -> SegProducts {
        let gamma = Self::lagged(z, n, d, 0, tau_max);
        let (head, tail) = Self::heads_tails(z, n, d, tau_max, c_max);
        SegProducts { n, gamma, head, tail }
    }

    fn products_small(z: &[f64], n: usize, d: usize, tau_max: usize, c_max: usize) -> SegProducts {
        let mut gamma = Vec::with_capacity(tau_max + 1);
        for tau in 0..=tau_max {
            let mut g = Mat::<f64>::zeros(d, d);
            for s in 0..n.saturating_sub(tau) {
                Self::outer_add(&mut g, z, d, s, tau);
            }
            gamma.push(g);
        }
        let (head, tail) = Self::heads_tails(z, n, d, tau_max, c_max);
        SegProducts { n, gamma, head, tail }
    }

    /// Gram matrix Σ_t w(t) w(t)ᵀ of the window w(t) = [z(t−l); …; z(t+k−1)], over t = l..=N−k of
    /// each segment (`common = false`) or over the range t = l_max..=N−k_max valid for the largest
    /// lag and horizon (`common = true`). Returns the Gram matrix and the number of windows.
    pub(crate) fn gram(&self, l: usize, k: usize, common: bool) -> Result<(Mat<f64>, usize)> {
        let d = self.m + self.q;
        let nb = l + k;
        let mut g = Mat::<f64>::zeros(nb * d, nb * d);
        let mut n_eff = 0;
        let (start, end_k) = if common { (self.l_max, self.k_max) } else { (l, k) };
        for seg in &self.segs {
            let n = seg.n;
            if n + 1 < start + end_k + 1 {
                continue;
            }
            let a = start;
            let b = n - end_k + 1;
            n_eff += b - a;
            for i in 0..nb {
                for j in i..nb {
                    // α = i − l, β = j − l; head count a + α, tail count n − b − β.
                    let tau = j - i;
                    let h = a + i - l;
                    let e = n + l - b - j;
                    let gm = &seg.gamma[tau];
                    let hm = &seg.head[tau][h * d * d..(h + 1) * d * d];
                    let tm = &seg.tail[tau][e * d * d..(e + 1) * d * d];
                    for c in 0..d {
                        let out = &mut g.col_as_slice_mut(j * d + c)[i * d..(i + 1) * d];
                        let gc = gm.col_as_slice(c);
                        let (hc, tc) = (&hm[c * d..(c + 1) * d], &tm[c * d..(c + 1) * d]);
                        for r in 0..d {
                            out[r] += gc[r] - hc[r] - tc[r];
                        }
                    }
                }
            }
        }
        let needed = nb * d + 1;
        if n_eff < needed {
            let (lag, horizon) = if common { (self.l_max, self.k_max) } else { (l, k) };
            return Err(Error::TooFewSamples { needed, got: n_eff, lag, horizon });
        }
        for i in 0..nb {
            for j in i + 1..nb {
                for r in 0..d {
                    for c in 0..d {
                        g[(j * d + c, i * d + r)] = g[(i * d + r, j * d + c)];
                    }
                }
            }
        }
        Ok((g, n_eff))
    }

    /// AIC of VARX models y(t) = Σ_{i=1..p} (α_i u(t−i) + β_i y(t−i)) + D u(t) + e(t) for
    /// p = 1..=`l_max` of this engine (built with horizon 1), all on the common windows
    /// t = l_max..N−1: N_eff·log|R̂_p| + 2q(p(m+q) + m). One Cholesky factor of the joint
    /// covariance of [u(t); z(t−1); …; z(t−l_max); y(t)] gives every nested R̂_p.
    pub(crate) fn arx_criteria(&self, eps: f64) -> Result<Vec<f64>> {
        let p_max = self.l_max;
        let (g, n_eff) = self.gram(p_max, 1, true)?;
        let (m, q) = (self.m, self.q);
        let d = m + q;
        let mut idx = Vec::with_capacity(p_max * d + m + q);
        idx.extend((0..m).map(|c| p_max * d + c));
        for i in 1..=p_max {
            let b = p_max - i;
            idx.extend((0..d).map(|c| b * d + c));
        }
        idx.extend((0..q).map(|c| p_max * d + m + c));
        let s = sub(g.as_ref(), &idx, &idx, 1.0 / n_eff as f64);
        let l = chol_lower(s.as_ref(), eps, "the VARX normal matrix")?;
        let tot = idx.len();
        let y0 = tot - q;
        let mut out = Vec::with_capacity(p_max);
        for p in 1..=p_max {
            let kp = m + p * d;
            let ly = l.as_ref().submatrix(y0, kp, q, tot - kp);
            let r = mm(ly, ly.transpose());
            let ld = log_det_spd(r.as_ref(), eps);
            out.push(n_eff as f64 * ld + 2.0 * (q * (p * d + m)) as f64);
        }
        Ok(out)
    }

    /// The likelihood-ratio statistic of an intercept in the VARX model of order `p` (≤ the
    /// engine's `l_max`, built with horizon 1) on [`Engine::arx_criteria`]'s windows:
    /// N_eff·(log|R̂_p| − log|R̂_p,c|), R̂_p,c the residual covariance with a constant regressor
    /// added. Asymptotically χ²_q when the data need no offset: one the inputs' means explain
    /// through the dynamics needs none, so only an offset of the outputs' own makes it large.
    /// One Cholesky factor of the second moments of [u(t); z(t−1); …; z(t−p); 1; y(t)] gives both.
    pub(crate) fn arx_offset_statistic(&self, p: usize, eps: f64) -> Result<f64> {
        let l = self.l_max;
        if p == 0 || p > l || self.k_max != 1 {
            return Err(Error::InvalidParameter {
                name: "past",
                reason: format!(
                    "the intercept test needs 1 <= p <= {l} on an engine of horizon 1, got p = \
                     {p}, horizon {}",
                    self.k_max
                ),
            });
        }
        let (g, n_eff) = self.gram(l, 1, true)?;
        let (m, q) = (self.m, self.q);
        let d = m + q;
        // Per block i (z(t − l + i) on the windows t = l..n−1: rows i..=n−1−l+i) and channel,
        // the sum over the windows: the segment's total less its first i rows and its last
        // l − i.
        let mut sums = vec![0.0; (l + 1) * d];
        let mut total = vec![0.0; d];
        for (seg, z) in self.segs.iter().zip(&self.zs) {
            let n = seg.n;
            if n < l + 1 {
                continue;
            }
            total.fill(0.0);
            for row in z.chunks_exact(d) {
                for (t, &v) in total.iter_mut().zip(row) {
                    *t += v;
                }
            }
            for i in 0..=l {
                for c in 0..d {
                    let head: f64 = (0..i).map(|s| z[s * d + c]).sum();
                    let tail: f64 = (n - l + i..n).map(|s| z[s * d + c]).sum();
                    sums[i * d + c] += total[c] - head - tail;
                }
            }
        }
        // Gram indices of [u(t); z(t−1); …; z(t−p)], then the constant, then y(t).
        let mut idx = Vec::with_capacity(m + p * d + q);
        idx.extend((0..m).map(|c| l * d + c));
        for i in 1..=p {
            idx.extend((0..d).map(|c| (l - i) * d + c));
        }
        let kp = idx.len();
        // The joint vector's Gram indices: the regressors, the constant (None), then y(t).
        let joint: Vec<Option<usize>> = idx
            .into_iter()
            .map(Some)
            .chain([None])
            .chain((0..q).map(|c| Some(l * d + m + c)))
            .collect();
        let inv = 1.0 / n_eff as f64;
        let tot = joint.len();
        let s = Mat::from_fn(tot, tot, |i, j| match (joint[i], joint[j]) {
            (Some(a), Some(b)) => g[(a, b)] * inv,
            (Some(a), None) | (None, Some(a)) => sums[a] * inv,
            (None, None) => 1.0,
        });
        let lf = chol_lower(s.as_ref(), eps, "the VARX normal matrix with an intercept")?;
        let y0 = kp + 1;
        let residual = |from: usize| {
            let ly = lf.as_ref().submatrix(y0, from, q, tot - from);
            log_det_spd(mm(ly, ly.transpose()).as_ref(), eps)
        };
        Ok(n_eff as f64 * (residual(kp) - residual(kp + 1)))
    }

    /// Canonical correlations, estimator and least-squares products for one (l, k); orders up to
    /// `n_cap` can then be fitted cheaply with [`LagFit::order_fit`].
    pub(crate) fn lag_fit(
        &self,
        l: usize,
        k: usize,
        common: bool,
        n_cap: usize,
        method: CvaMethod,
        eps: f64,
    ) -> Result<LagFit> {
        if common {
            let cg = self.common_gram()?;
            return self.lag_fit_common(&cg, l, k, n_cap, method, eps, true);
        }
        let (g, n_eff) = self.gram(l, k, false)?;
        let ix = Indices::new(self.m, self.q, l, k);
        self.lag_fit_in(g.as_ref(), n_eff, &ix, l, k, n_cap, method, eps, true)
    }

    /// The Gram matrix of the common sample for the largest lag and horizon, l_max and k_max
    /// (see [`Engine::gram`]). The window of any l ≤ l_max, k ≤ k_max on the common sample is a
    /// run of its blocks, so its Gram matrix is a principal submatrix of this one, entry for
    /// entry the same sums.
    pub(crate) fn common_gram(&self) -> Result<CommonGram> {
        let (g, n_eff) = self.gram(self.l_max, self.k_max, true)?;
        Ok(CommonGram { g, n_eff, l_max: self.l_max, k_max: self.k_max })
    }

    /// [`Engine::lag_fit`] on the common sample, reading the window Gram matrix from `cg`;
    /// without `state_equation` the fit serves only [`LagFit::order_log_dets`] and its
    /// canonical correlations (the moments of the next state are not formed).
    pub(crate) fn lag_fit_common(
        &self,
        cg: &CommonGram,
        l: usize,
        k: usize,
        n_cap: usize,
        method: CvaMethod,
        eps: f64,
        state_equation: bool,
    ) -> Result<LagFit> {
        if l > cg.l_max || k > cg.k_max {
            return Err(Error::InvalidParameter {
                name: "lag",
                reason: format!(
                    "lag {l} and horizon {k} exceed the common sample's {} and {}",
                    cg.l_max, cg.k_max
                ),
            });
        }
        let needed = (l + k) * (self.m + self.q) + 1;
        if cg.n_eff < needed {
            return Err(Error::TooFewSamples { needed, got: cg.n_eff, lag: l, horizon: k });
        }
        let mut ix = Indices::new(self.m, self.q, l, k);
        ix.shift((cg.l_max - l) * (self.m + self.q));
        self.lag_fit_in(cg.g.as_ref(), cg.n_eff, &ix, l, k, n_cap, method, eps, state_equation)
    }

    /// [`Engine::lag_fit`] from a Gram matrix `g` of `n_eff` windows, its blocks at `ix`.
    fn lag_fit_in(
        &self,
        g: MatRef<'_, f64>,
        n_eff: usize,
        ix: &Indices,
        l: usize,
        k: usize,
        n_cap: usize,
        method: CvaMethod,
        eps: f64,
        state_equation: bool,
    ) -> Result<LagFit> {
        let (m, q) = (self.m, self.q);
        let s = 1.0 / n_eff as f64;
        let spp = sub(g, &ix.p, &ix.p, s);
        let mut spf = sub(g, &ix.p, &ix.f, s);
        let mut sff = sub(g, &ix.f, &ix.f, s);
        let mut spp_c = spp.clone();
        if method == CvaMethod::FutureInputsRemoved && m > 0 {
            let suu = sub(g, &ix.uf, &ix.uf, s);
            let lu = chol_lower(suu.as_ref(), eps, "Σuf,uf")?;
            let mut xp = sub(g, &ix.uf, &ix.p, s);
            let mut xf = sub(g, &ix.uf, &ix.f, s);
            solve_l(lu.as_ref(), &mut xp);
            solve_l(lu.as_ref(), &mut xf);
            matmul(spp_c.as_mut(), Accum::Add, xp.transpose(), xp.as_ref(), -1.0, Par::Seq);
            matmul(spf.as_mut(), Accum::Add, xp.transpose(), xf.as_ref(), -1.0, Par::Seq);
            matmul(sff.as_mut(), Accum::Add, xf.transpose(), xf.as_ref(), -1.0, Par::Seq);
        }
        let lpp = chol_lower(spp_c.as_ref(), eps, "Σpp")?;
        let lff = chol_lower(sff.as_ref(), eps, "Σff")?;
        // W = Lpp⁻¹ Σpf Lff⁻ᵀ; Wᵀ = Lff⁻¹ (Lpp⁻¹ Σpf)ᵀ.
        solve_l(lpp.as_ref(), &mut spf);
        let mut wt = spf.transpose().to_owned();
        solve_l(lff.as_ref(), &mut wt);
        let w = wt.transpose().to_owned();
        let (canon, mut kt) = leading_singular(w.as_ref(), n_cap)?;
        // Kᵀ = Lpp⁻ᵀ U_aux[:, ..r]
        solve_lt(lpp.as_ref(), &mut kt);
        let kf = kt.transpose().to_owned();
        let u0: Vec<usize> = ix.uf[..m].to_vec();
        let y0: Vec<usize> = ix.f[..q].to_vec();
        let spu = sub(g, &ix.p, &u0, s);
        let syp = sub(g, &y0, &ix.p, s);
        let kpk = mm(kf.as_ref(), mm(spp.as_ref(), kt.as_ref()).as_ref());
        let kpu = mm(kf.as_ref(), spu.as_ref());
        let yk = mm(syp.as_ref(), kt.as_ref());
        let dynamics = state_equation.then(|| {
            let sp1p = sub(g, &ix.p_next, &ix.p, s);
            let sp1u = sub(g, &ix.p_next, &u0, s);
            let sp1p1 = sub(g, &ix.p_next, &ix.p_next, s);
            let sp1y = sub(g, &ix.p_next, &y0, s);
            StateMoments {
                k1k: mm(kf.as_ref(), mm(sp1p.as_ref(), kt.as_ref()).as_ref()),
                k1u: mm(kf.as_ref(), sp1u.as_ref()),
                k1k1: mm(kf.as_ref(), mm(sp1p1.as_ref(), kt.as_ref()).as_ref()),
                k1y: mm(kf.as_ref(), sp1y.as_ref()),
            }
        });
        Ok(LagFit {
            dynamics,
            lag: l,
            horizon: k,
            n_eff,
            canon,
            kf,
            kpk,
            kpu,
            yk,
            yu: sub(g, &y0, &u0, s),
            yy: sub(g, &y0, &y0, s),
            uu: sub(g, &u0, &u0, s),
        })
    }

    /// Builds the model of one fitted (l, n), with its innovation form.
    ///
    /// # Errors
    /// [`Error::Numerical`] when no stable predictor gain exists for the fit (see
    /// [`GainMethod`]).
    pub(crate) fn model(
        &self,
        lf: &LagFit,
        of: &OrderFit,
        method: CvaMethod,
        estimator: EstimatorKind,
        gain: GainMethod,
    ) -> Result<StateSpaceModel> {
        let n = of.order;
        let m = self.m;
        let th = of.theta.as_ref();
        let a = th.submatrix(0, 0, n, n).to_owned();
        let c = th.submatrix(n, 0, self.q, n).to_owned();
        let noise = lf.noise(of)?;
        let (k, qn, sn) = match innovation_gain(a.as_ref(), c.as_ref(), &noise, gain) {
            Ok((k, qn, sn, _)) => (k, qn, sn),
            // The window estimator never uses K: a model without a stable predictor gain keeps
            // K = 0 (the noise-free simulation) rather than failing.
            Err(Error::Numerical(_)) if estimator == EstimatorKind::Window => (
                Mat::zeros(n, self.q),
                noise.as_ref().submatrix(0, 0, n, n).to_owned(),
                noise.as_ref().submatrix(0, n, n, self.q).to_owned(),
            ),
            Err(e) => return Err(e),
        };
        Ok(StateSpaceModel::from_parts(crate::model::ModelParts {
            a,
            b: th.submatrix(0, n, n, m).to_owned(),
            c,
            d: th.submatrix(n, n, self.q, m).to_owned(),
            k,
            q_noise: qn,
            s_noise: sn,
            estimator_kind: estimator,
            r: of.r.clone(),
            estimator: lf.kf.as_ref().submatrix(0, 0, n, lf.kf.ncols()).to_owned(),
            lag: lf.lag,
            horizon: lf.horizon,
            scaling: self.scaling.clone(),
            canonical_correlations: lf.canon.clone(),
            log_det_r: of.log_det_r,
            n_eff: lf.n_eff,
            method,
        }))
    }
}

/// The part of a fit that depends only on (l, k): canonical correlations, the estimator rows for
/// all orders up to the cap, and the least-squares products in the canonical basis.
#[derive(Debug, Clone)]
pub(crate) struct LagFit {
    pub(crate) lag: usize,
    pub(crate) horizon: usize,
    pub(crate) n_eff: usize,
    pub(crate) canon: Vec<f64>,
    kf: Mat<f64>,
    kpk: Mat<f64>,
    kpu: Mat<f64>,

    yk: Mat<f64>,
    yu: Mat<f64>,
    yy: Mat<f64>,
    uu: Mat<f64>,
    /// The moments of the next state, for the state equation; `None` for a fit made only for
    /// its canonical correlations and output residuals ([`LagFit::order_log_dets`]).
    dynamics: Option<StateMoments>,
}

/// Moments of the next state μ(t+1) = K p(t+1) in the canonical basis.
#[derive(Debug, Clone)]
struct StateMoments {
    /// K Σ(p⁺, p) Kᵀ and K Σ(p⁺, u): the targets of the state equation.
    k1k: Mat<f64>,
    k1u: Mat<f64>,
    /// K Σ(p⁺, p⁺) Kᵀ and K Σ(p⁺, y): second moments of the next state, for the noise
    /// covariances of the innovation form.
    k1k1: Mat<f64>,
    k1y: Mat<f64>,
}

/// Θ and R̂ of one order.
#[derive(Debug, Clone)]
pub(crate) struct OrderFit {
    pub(crate) order: usize,
    pub(crate) theta: Mat<f64>,
    /// E[[μ⁺; y] φᵀ], φ = [μ; u].
    tphi: Mat<f64>,
    r: Mat<f64>,
    pub(crate) log_det_r: f64,
}

impl LagFit {
    /// Whether the fit holds the moments of the next state (the state equation) and can fit
    /// models.
    pub(crate) fn has_state_moments(&self) -> bool {
        self.dynamics.is_some()
    }

    /// Largest order available from this fit.
    pub(crate) fn max_order(&self) -> usize {
        self.kf.nrows()
    }

    /// log|R̂| of the output equation y(t) = C μ(t) + D u(t) + e(t) for every order n = 1..=`n_max`
    /// (at most [`LagFit::max_order`]), from one Cholesky factor L of the joint covariance of
    /// [u; μ_1; …; μ_{n_max}; y]: the residual covariance of y given u and μ_1..μ_n is
    /// R̂_n = Σ_{j ≥ m+n} L_y,j L_y,jᵀ over the columns j of L's y rows, formed downwards from
    /// n_max by rank-one updates. The same R̂ as [`LagFit::order_fit`] to rounding.
    pub(crate) fn order_log_dets(&self, n_max: usize, eps: f64) -> Result<Vec<f64>> {
        let n_max = n_max.min(self.max_order());
        let (m, q) = (self.uu.nrows(), self.yy.nrows());
        let tot = m + n_max + q;
        // Joint covariance, blocks ordered u, μ, y.
        let joint = Mat::from_fn(tot, tot, |i, j| {
            let block = |k: usize| {
                if k < m {
                    0
                } else if k < m + n_max {
                    1
                } else {
                    2
                }
            };
            let (bi, bj) = (block(i), block(j));
            let (a, b) = (i - [0, m, m + n_max][bi], j - [0, m, m + n_max][bj]);
            match (bi, bj) {
                (0, 0) => self.uu[(a, b)],
                (0, 1) => self.kpu[(b, a)],
                (1, 0) => self.kpu[(a, b)],
                (1, 1) => self.kpk[(a, b)],
                (2, 0) => self.yu[(a, b)],
                (0, 2) => self.yu[(b, a)],
                (2, 1) => self.yk[(a, b)],
                (1, 2) => self.yk[(b, a)],
                _ => self.yy[(a, b)],
            }
        });
        let l =
            chol_lower(joint.as_ref(), eps, "the joint covariance of inputs, states and outputs")?;
        let y0 = m + n_max;
        // R̂ of order n_max: the y rows' own block of L.
        let lyy = l.as_ref().submatrix(y0, y0, q, q);
        let mut r = mm(lyy, lyy.transpose());
        let mut out = vec![0.0; n_max];
        for n in (1..=n_max).rev() {
            out[n - 1] = log_det_spd(r.as_ref(), eps);
            // Add back the part of y explained by μ_n.
            let col = l.as_ref().col(m + n - 1);
            for j in 0..q {
                for i in 0..q {
                    r[(i, j)] += col[y0 + i] * col[y0 + j];
                }
            }
        }
        Ok(out)
    }

    /// Least squares for Θ in [μ(t+1); y(t)] = Θ [μ(t); u(t)] with μ = K_n p, and the residual
    /// covariance R̂ of the output equation.
    pub(crate) fn order_fit(&self, n: usize, eps: f64) -> Result<OrderFit> {
        if n == 0 || n > self.max_order() {
            return Err(Error::OrderOutOfRange { order: n, max: self.max_order() });
        }
        let Some(dy) = &self.dynamics else {
            return Err(Error::Numerical(
                "internal: a lag fit without its state moments cannot fit a model".into(),
            ));
        };
        let m = self.uu.nrows();
        let q = self.yy.nrows();
        let nm = n + m;
        // Normal matrix S = E[φ φᵀ], φ = [μ; u]; targets T = E[[μ⁺; y] φᵀ].
        let sphi = Mat::from_fn(nm, nm, |i, j| match (i < n, j < n) {
            (true, true) => self.kpk[(i, j)],
            (true, false) => self.kpu[(i, j - n)],
            (false, true) => self.kpu[(j, i - n)],
            (false, false) => self.uu[(i - n, j - n)],
        });
        let tphi = Mat::from_fn(n + q, nm, |i, j| match (i < n, j < n) {
            (true, true) => dy.k1k[(i, j)],
            (true, false) => dy.k1u[(i, j - n)],
            (false, true) => self.yk[(i - n, j)],
            (false, false) => self.yu[(i - n, j - n)],
        });
        let l = chol_lower(sphi.as_ref(), eps, "the least-squares normal matrix")?;
        // Θᵀ = S⁻¹ Tᵀ
        let mut tht = tphi.transpose().to_owned();
        solve_l(l.as_ref(), &mut tht);
        solve_lt(l.as_ref(), &mut tht);
        let theta = tht.transpose().to_owned();
        // R̂ = E[yyᵀ] − Θ_y T_yᵀ
        let mut r = self.yy.clone();
        matmul(
            r.as_mut(),
            Accum::Add,
            theta.as_ref().submatrix(n, 0, q, nm),
            tphi.as_ref().submatrix(n, 0, q, nm).transpose(),
            -1.0,
            Par::Seq,
        );
        let r = Mat::from_fn(q, q, |i, j| 0.5 * (r[(i, j)] + r[(j, i)]));
        let log_det_r = log_det_spd(r.as_ref(), eps);
        Ok(OrderFit { order: n, theta, tphi, r, log_det_r })
    }

    /// Residual covariance of [μ(t+1); y(t)] after the fit of `of`, (n+q) square: Q, S, R of the
    /// innovation form in its blocks.
    /// `of` comes from [`LagFit::order_fit`] of this fit, which requires the state moments.
    pub(crate) fn noise(&self, of: &OrderFit) -> Result<Mat<f64>> {
        let Some(dy) = &self.dynamics else {
            return Err(Error::Numerical(
                "internal: a lag fit without its state moments has no noise covariances".into(),
            ));
        };
        let (n, q) = (of.order, self.yy.nrows());
        let stt = Mat::from_fn(n + q, n + q, |i, j| match (i < n, j < n) {
            (true, true) => dy.k1k1[(i, j)],
            (true, false) => dy.k1y[(i, j - n)],
            (false, true) => dy.k1y[(j, i - n)],
            (false, false) => self.yy[(i - n, j - n)],
        });
        let mut res = stt;
        matmul(res.as_mut(), Accum::Add, of.theta.as_ref(), of.tphi.transpose(), -1.0, Par::Seq);
        Ok(Mat::from_fn(n + q, n + q, |i, j| 0.5 * (res[(i, j)] + res[(j, i)])))
    }
}

/// K, Q, S and R of [`innovation_gain`].
pub(crate) type GainAndNoise = (Mat<f64>, Mat<f64>, Mat<f64>, Mat<f64>);

/// The Kalman gain of a fit (see [`GainMethod`]) and the noise covariances Q, S, R it came from.
pub(crate) fn innovation_gain(
    a: MatRef<'_, f64>,
    c: MatRef<'_, f64>,
    noise: &Mat<f64>,
    method: GainMethod,
) -> Result<GainAndNoise> {
    let (n, q) = (a.nrows(), c.nrows());
    let qn = noise.as_ref().submatrix(0, 0, n, n).to_owned();
    let sn = noise.as_ref().submatrix(0, n, n, q).to_owned();
    let rn = noise.as_ref().submatrix(n, n, q, q).to_owned();
    let riccati = || dare(a, c, qn.as_ref(), sn.as_ref(), rn.as_ref()).map(|s| s.k);
    let k = match method {
        GainMethod::Riccati => riccati()?,
        GainMethod::Regression => {
            let rinv = spd_inverse(rn.as_ref(), "the innovation covariance R̂")?;
            let k = mm(sn.as_ref(), rinv.as_ref());
            let closed = a - mm(k.as_ref(), c);
            if spectral_radius(closed.as_ref())? < 1.0 { k } else { riccati()? }
        }
    };
    Ok((k, qn, sn, rn))
}

//! Model validation, as MATLAB's `compare` and `resid`: fit percentages of k-step prediction and
//! of simulation, and residual correlation tests.
//!
//! # Fit
//! fit = 100·(1 − ‖y − ŷ‖ / ‖y − ȳ‖) per output channel (NRMSE fit; 100 is perfect, 0 is no
//! better than the channel's mean, and it can be negative). A channel that is constant in the
//! data has ‖y − ȳ‖ = 0: its fit is 100 when the prediction matches it to rounding and −∞
//! otherwise (the limit of the formula), never NaN. The initial state of each comparison is
//! estimated from the data ([`StateSpaceModel::estimate_x0`]), as `compare` does.
//!
//! # Residual tests
//! The one-step prediction errors ε(t) of the kept outputs, standardised, give the normalised
//! auto-correlations r_εε(τ), τ = 0..=M, and the input-residual cross-correlations r_uε(τ),
//! τ = −M..=M (ε(t+τ) against u(t)); under the hypothesis of white residuals independent of the
//! inputs each is about N(0, 1/N), so the 99 % band is ±2.576/√N.
//!
//! - Whiteness: the multivariate portmanteau statistic of Hosking (1980),
//!   Q = N² Σ_{τ=1..M} tr(Ĉτᵀ Ĉ0⁻¹ Ĉτ Ĉ0⁻¹)/(N − τ), against χ² with q²M degrees of freedom;
//!   white when Q is below the 99 % quantile.
//! - Independence: every |r_uε(τ)| within the band for a familywise level of 1 % (Bonferroni over
//!   the (2M+1)·q·m values; the values are correlated through the input's own correlation, which
//!   makes this conservative, unlike a χ² sum that would assume white inputs).

use faer::{Mat, MatRef};
use serde::{Deserialize, Serialize};

use crate::cva::{IoData, mm};
use crate::error::{Error, Result};
use crate::model::{EstimatorKind, StateSpaceModel, X0Form};

/// Result of [`compare`].
#[derive(Debug, Clone)]
pub struct Comparison {
    /// Prediction horizon k of [`Comparison::fit_prediction`].
    pub steps: usize,
    /// Fit % per output channel of the k-step prediction.
    pub fit_prediction: Vec<f64>,
    /// Fit % per output channel of the noise-free simulation.
    pub fit_simulation: Vec<f64>,
    /// The k-step predictions (N × q, original units; rows before the first predicted one NaN,
    /// as in [`StateSpaceModel::predict`]).
    pub predicted: Mat<f64>,
    /// The simulated outputs (N × q, original units).
    pub simulated: Mat<f64>,
    /// First row of `predicted` that holds a prediction (the fits are over rows from here).
    pub first_row: usize,
}

/// Fit % of k-step prediction and of simulation on one record (see the module documentation).
///
/// # Errors
/// [`Error::InvalidParameter`] for `steps = 0`; [`Error::NonFinite`] naming the first NaN or
/// infinite value of `u` or `y`; [`Error::DimensionMismatch`] for other channel counts;
/// [`Error::InvalidParameter`] for fewer than two predicted rows; [`Error::Numerical`] when the model
/// diverges on the data.
pub fn compare(
    model: &StateSpaceModel,
    u: MatRef<'_, f64>,
    y: MatRef<'_, f64>,
    steps: usize,
) -> Result<Comparison> {
    if steps == 0 {
        return Err(Error::InvalidParameter { name: "steps", reason: "must be at least 1".into() });
    }
    let data = IoData::single(u.to_owned(), y.to_owned())?;
    let seg = &data.segments()[0];
    if data.n_inputs() != model.n_inputs() || data.n_outputs() != model.n_outputs() {
        return Err(Error::DimensionMismatch {
            what: "channels (inputs + outputs)",
            expected: model.n_inputs() + model.n_outputs(),
            got: data.n_inputs() + data.n_outputs(),
        });
    }
    let (predicted, first_row) = match model.estimator_kind() {
        EstimatorKind::Kalman => {
            let x0 = model.estimate_x0(u, y, X0Form::Predictor, None)?;
            let states = model.kalman_states(seg, Some(&x0))?;
            (model.predict_from_states(seg, &states, steps, steps - 1)?, steps - 1)
        }
        EstimatorKind::Window => {
            let p = model.predict(&data, steps)?;
            (
                p.into_iter().next().unwrap_or_else(|| Mat::zeros(0, 0)),
                model.first_predicted_row(steps),
            )
        }
    };
    if first_row + 2 > y.nrows() {
        return Err(Error::InvalidParameter {
            name: "steps",
            reason: format!(
                "{steps}-step prediction of a record of {} rows leaves fewer than 2 predicted \
                 rows to compare (the first predicted row is {first_row})",
                y.nrows()
            ),
        });
    }
    let x0s = model.estimate_x0(u, y, X0Form::Simulation, None)?;
    let simulated = model.simulate(u, Some(&x0s))?;
    Ok(Comparison {
        steps,
        fit_prediction: fits(y, predicted.as_ref(), first_row),
        fit_simulation: fits(y, simulated.as_ref(), first_row),
        predicted,
        simulated,
        first_row,
    })
}

/// NRMSE fit % per column over rows `first..`.
fn fits(y: MatRef<'_, f64>, yhat: MatRef<'_, f64>, first: usize) -> Vec<f64> {
    (0..y.ncols())
        .map(|c| {
            let rows = first..y.nrows();
            let n = rows.len() as f64;
            let mean = rows.clone().map(|t| y[(t, c)]).sum::<f64>() / n;
            let (mut num, mut den, mut mag) = (0.0, 0.0, 0.0_f64);
            for t in rows {
                num += (y[(t, c)] - yhat[(t, c)]).powi(2);
                den += (y[(t, c)] - mean).powi(2);
                mag = mag.max(y[(t, c)].abs());
            }
            if den > 0.0 {
                100.0 * (1.0 - (num / den).sqrt())
            } else if num.sqrt() <= 1e-9 * (1.0 + mag) * n.sqrt() {
                100.0
            } else {
                f64::NEG_INFINITY
            }
        })
        .collect()
}

/// Result of [`residuals`].
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ResidualTest {
    /// Largest lag M.
    pub max_lag: usize,
    /// Output channels tested (the model's kept outputs).
    pub outputs: Vec<usize>,
    /// Input channels tested (the model's kept inputs).
    pub inputs: Vec<usize>,
    /// Number of residual samples N used.
    pub samples: usize,
    /// r_εε(τ)\[i\]\[j\] = corr(ε_i(t), ε_j(t+τ)), τ = 0..=M: (M+1) × q' × q', row-major.
    pub autocorrelation: Vec<f64>,
    /// r_uε(τ)\[j\]\[i\] = corr(u_j(t), ε_i(t+τ)), τ = −M..=M: (2M+1) × m' × q', row-major.
    pub cross_correlation: Vec<f64>,
    /// Half-width 2.576/√N of the 99 % band of a single correlation.
    pub band: f64,
    /// Hosking's portmanteau statistic Q and its 99 % χ² quantile (q'²M degrees of freedom).
    pub portmanteau: f64,
    /// The 99 % quantile Q is compared with.
    pub portmanteau_limit: f64,
    /// Degrees of freedom of the portmanteau test.
    pub portmanteau_dof: usize,
    /// Q below its limit: no evidence against white residuals at the 1 % level.
    pub white: bool,
    /// Largest |r_uε(τ)| and the familywise 1 % limit it is compared with.
    pub cross_max: f64,
    /// Bonferroni limit for the cross-correlations.
    pub cross_limit: f64,
    /// Every cross-correlation within its limit (vacuously true without kept inputs).
    pub independent: bool,
}

/// Residual auto- and cross-correlation tests of the one-step predictor on one record (see the
/// module documentation).
///
/// # Errors
/// [`Error::InvalidParameter`] for `max_lag = 0`; as [`compare`] for the data;
/// [`Error::InvalidParameter`] when fewer than 4·(M+1) residuals remain.
pub fn residuals(
    model: &StateSpaceModel,
    u: MatRef<'_, f64>,
    y: MatRef<'_, f64>,
    max_lag: usize,
) -> Result<ResidualTest> {
    if max_lag == 0 {
        return Err(Error::InvalidParameter {
            name: "max_lag",
            reason: "must be at least 1".into(),
        });
    }
    let cmp = compare(model, u, y, 1)?;
    let s = model.scaling();
    let (kept_y, kept_u) = (s.kept_outputs.clone(), s.kept_inputs.clone());
    let (q, m) = (kept_y.len(), kept_u.len());
    let first = cmp.first_row;
    let n = y.nrows() - first;
    if n < 4 * (max_lag + 1) {
        return Err(Error::InvalidParameter {
            name: "max_lag",
            reason: format!(
                "correlations up to lag {max_lag} need at least {} residuals, the record gives {n}",
                4 * (max_lag + 1)
            ),
        });
    }
    // Centred residuals and inputs, each scaled to unit variance.
    let centred = |f: &dyn Fn(usize) -> f64| -> Result<Vec<f64>> {
        let v: Vec<f64> = (first..y.nrows()).map(f).collect();
        let mean = v.iter().sum::<f64>() / n as f64;
        let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        if !(var > 0.0 && var.is_finite()) {
            return Err(Error::Numerical("a residual or input channel without variation".into()));
        }
        let inv = 1.0 / var.sqrt();
        Ok(v.iter().map(|x| (x - mean) * inv).collect())
    };
    let e: Vec<Vec<f64>> = kept_y
        .iter()
        .map(|&c| centred(&|t| y[(t, c)] - cmp.predicted[(t, c)]))
        .collect::<Result<_>>()?;
    let us: Vec<Vec<f64>> =
        kept_u.iter().map(|&c| centred(&|t| u[(t, c)])).collect::<Result<_>>()?;
    let corr = |a: &[f64], b: &[f64], tau: isize| -> f64 {
        // Σ_t a(t) b(t+τ) / N
        let mut acc = 0.0;
        for t in 0..n {
            let j = t as isize + tau;
            if j >= 0 && (j as usize) < n {
                acc += a[t] * b[j as usize];
            }
        }
        acc / n as f64
    };
    let mut auto = vec![0.0; (max_lag + 1) * q * q];
    for tau in 0..=max_lag {
        for i in 0..q {
            for j in 0..q {
                auto[(tau * q + i) * q + j] = corr(&e[i], &e[j], tau as isize);
            }
        }
    }
    let mut cross = vec![0.0; (2 * max_lag + 1) * m * q];
    for (k, tau) in (-(max_lag as isize)..=max_lag as isize).enumerate() {
        for j in 0..m {
            for i in 0..q {
                cross[(k * m + j) * q + i] = corr(&us[j], &e[i], tau);
            }
        }
    }
    // Hosking's portmanteau: Q = N² Σ tr(Cτᵀ C0⁻¹ Cτ C0⁻¹)/(N − τ).
    let c0 = Mat::from_fn(q, q, |i, j| auto[i * q + j]);
    let c0inv = crate::kalman::spd_inverse(c0.as_ref(), "the residual covariance")?;
    let mut qstat = 0.0;
    for tau in 1..=max_lag {
        let ct = Mat::from_fn(q, q, |i, j| auto[(tau * q + i) * q + j]);
        let left = mm(ct.transpose(), c0inv.as_ref());
        let right = mm(ct.as_ref(), c0inv.as_ref());
        let prod = mm(left.as_ref(), right.as_ref());
        let tr: f64 = (0..q).map(|i| prod[(i, i)]).sum();
        qstat += tr / (n - tau) as f64;
    }
    qstat *= (n * n) as f64;
    let dof = q * q * max_lag;
    let limit = chi2_quantile(0.99, dof as f64);
    let cross_max = cross.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
    let count = cross.len().max(1) as f64;
    let cross_limit = normal_quantile(1.0 - 0.005 / count) / (n as f64).sqrt();
    Ok(ResidualTest {
        max_lag,
        outputs: kept_y,
        inputs: kept_u,
        samples: n,
        autocorrelation: auto,
        cross_correlation: cross,
        band: 2.575_829_303_548_901 / (n as f64).sqrt(),
        portmanteau: qstat,
        portmanteau_limit: limit,
        portmanteau_dof: dof,
        white: qstat <= limit,
        cross_max,
        cross_limit,
        independent: cross_max <= cross_limit,
    })
}

/// Quantile of the standard normal distribution (Acklam's rational approximation, relative
/// error below 1.2e-9), for p in (0, 1).
pub fn normal_quantile(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] = [
        7.784_695_709_041_462e-3,
        3.224_671_290_700_398e-1,
        2.445_134_137_142_996,
        3.754_408_661_907_416,
    ];
    let p = p.clamp(1e-300, 1.0 - 1e-16);
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    if p < 0.02425 {
        tail((-2.0 * p.ln()).sqrt())
    } else if p > 1.0 - 0.02425 {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    }
}

/// Quantile of the χ² distribution with `dof` degrees of freedom (Wilson–Hilferty; within 1 %
/// for dof ≥ 3 at the 99 % level, closer for the large dof of the residual tests).
pub fn chi2_quantile(p: f64, dof: f64) -> f64 {
    let z = normal_quantile(p);
    let h = 2.0 / (9.0 * dof);
    dof * (1.0 - h + z * h.sqrt()).powi(3)
}

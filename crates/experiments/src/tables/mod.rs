//! The paper's experiments: Table 1 (identified dimensions in simulation), Table 2 (success
//! rates, current features against CVA states), Table 3 (identification with the noisy camera
//! from both robots' viewpoints, and the model swap) and Fig. 5 (one-step prediction errors).
//!
//! Every function takes an explicit seed, returns a plain serialisable result and honours an
//! optional cancel flag. Seeds run in parallel on the current rayon pool; each run draws only
//! from generators seeded from its own seed, so the results do not depend on the thread count.

use cvasoccer_core::cva::IoData;
use cvasoccer_core::order::Identification;
use serde::{Deserialize, Serialize};

use cvasoccer_sim::error::Result;

mod agents;
mod fig5;
mod table1;
mod table2;
mod table3;

pub use agents::*;
pub use fig5::*;
pub use table1::*;
pub use table2::*;
pub use table3::*;

// ------------------------------------------------------------------------------------------------
// Identification summaries

/// One identified model, as the paper's tables show it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelRow {
    /// What was identified ("goal", "ball", "random walk", …).
    pub agent: String,
    /// Lag l.
    pub lag: usize,
    /// Order n.
    pub order: usize,
    /// log|R̂| of the standardised outputs (what the lag and order search uses).
    pub log_det_r: f64,
    /// log|R̂| in pixel units (areas in pixels²): the scale of the paper's tables.
    pub log_det_r_pixels: f64,
    /// The criterion (AIC by default) of the chosen (l, n) in the search.
    pub aic: f64,
    /// The lag of the smallest criterion in the search table: what
    /// [`LagRule::CommonSample`](cvasoccer_core::order::LagRule::CommonSample) would take.
    #[serde(default)]
    pub min_criterion_lag: usize,
    /// Effective sample count N − k − l + 1 summed over segments.
    pub n_eff: usize,
    /// Output channels dropped as constant.
    pub dropped_outputs: Vec<usize>,
}

impl ModelRow {
    /// Summarises `id`, identified on `data`.
    pub fn of(agent: &str, id: &Identification, data: &IoData) -> Result<Self> {
        let m = &id.model;
        // The lag search's own row: the paper's (l, n), AIC and log|R̂|.
        let row = id.table.iter().find(|r| r.lag == id.search_lag && r.order == id.search_order);
        let aic = row.map_or(f64::NAN, |r| r.criterion);
        let min_criterion_lag = id.criterion_minimum().map_or(0, |r| r.lag);
        let cov = m.one_step_error_covariance(data)?;
        Ok(Self {
            agent: agent.to_owned(),
            lag: id.search_lag,
            order: id.search_order,
            log_det_r: row.map_or(m.log_det_r(), |r| r.log_det_r),
            log_det_r_pixels: log_det_kept(cov.nrows(), |i, j| cov[(i, j)], m.dropped_outputs()),
            aic,
            min_criterion_lag,
            n_eff: row.map_or(m.n_eff(), |r| r.n_eff),
            dropped_outputs: m.dropped_outputs().to_vec(),
        })
    }
}

/// log det of the covariance restricted to the channels not in `dropped` (Cholesky; −∞ if it is
/// not positive definite).
fn log_det_kept(dim: usize, cov: impl Fn(usize, usize) -> f64, dropped: &[usize]) -> f64 {
    let keep: Vec<usize> = (0..dim).filter(|i| !dropped.contains(i)).collect();
    let n = keep.len();
    let mut a = vec![0.0; n * n];
    for (i, &ki) in keep.iter().enumerate() {
        for (j, &kj) in keep.iter().enumerate() {
            a[i * n + j] = cov(ki, kj);
        }
    }
    // In-place Cholesky: log det = 2 Σ log L_ii.
    let mut log_det = 0.0;
    for j in 0..n {
        let mut d = a[j * n + j];
        for k in 0..j {
            d -= a[j * n + k] * a[j * n + k];
        }
        if d.is_nan() || d <= 0.0 {
            return f64::NEG_INFINITY;
        }
        let l = d.sqrt();
        a[j * n + j] = l;
        log_det += 2.0 * l.ln();
        for i in j + 1..n {
            let mut s = a[i * n + j];
            for k in 0..j {
                s -= a[i * n + k] * a[j * n + k];
            }
            a[i * n + j] = s / l;
        }
    }
    log_det
}

/// Trace of the one-step prediction error covariance (pixels²): the mean squared error summed
/// over the channels.
fn mse(dim: usize, cov: impl Fn(usize, usize) -> f64) -> f64 {
    (0..dim).map(|i| cov(i, i)).sum()
}

/// A paper's table row (l, n, log|R̂|, AIC).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PaperRow {
    /// Lag l.
    pub lag: usize,
    /// Order n.
    pub order: usize,
    /// log|R̂|.
    pub log_det_r: f64,
    /// AIC.
    pub aic: f64,
}

const fn paper(lag: usize, order: usize, log_det_r: f64, aic: f64) -> PaperRow {
    PaperRow { lag, order, log_det_r, aic }
}

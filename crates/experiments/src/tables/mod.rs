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
mod fig6;
mod speed;
mod table1;
mod table2;
mod table3;

pub use agents::*;
pub use fig5::*;
pub use fig6::*;
pub use speed::*;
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
    /// The largest order the search tried at the chosen lag: an `order` equal to it sits at the
    /// search's cap, and the criterion's minimum may lie beyond.
    #[serde(default)]
    pub order_cap: usize,
}

impl ModelRow {
    /// Whether the chosen order is the largest the search tried at the chosen lag.
    #[must_use]
    pub fn at_cap(&self) -> bool {
        self.order_cap > 0 && self.order >= self.order_cap
    }
}

impl ModelRow {
    /// Summarises `id`, identified on `data`.
    pub fn of(agent: &str, id: &Identification, data: &IoData) -> Result<Self> {
        let m = &id.model;
        // The lag search's own row: the paper's (l, n), AIC and log|R̂|.
        let row = id.table.iter().find(|r| r.lag == id.search_lag && r.order == id.search_order);
        let aic = row.map_or(f64::NAN, |r| r.criterion);
        let min_criterion_lag = id.criterion_minimum().map_or(0, |r| r.lag);
        let order_cap =
            id.table.iter().filter(|r| r.lag == id.search_lag).map(|r| r.order).max().unwrap_or(0);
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
            order_cap,
        })
    }
}

/// Mean and sample standard deviation (0 for fewer than two values; non-finite values skipped).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MeanStd {
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation.
    pub std: f64,
    /// How many finite values went in.
    pub n: usize,
}

impl MeanStd {
    /// Of the finite values in `values` (NaN mean if there are none).
    #[must_use]
    pub fn of(values: impl IntoIterator<Item = f64>) -> Self {
        let v: Vec<f64> = values.into_iter().filter(|x| x.is_finite()).collect();
        let n = v.len();
        let mean = if n == 0 { f64::NAN } else { v.iter().sum::<f64>() / n as f64 };
        let std = if n < 2 {
            0.0
        } else {
            (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
        };
        Self { mean, std, n }
    }
}

/// One table row over seeds: the chosen lag and order of every seed, and log|R̂| and AIC as
/// mean ± std.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RowSpread {
    /// What was identified.
    pub agent: String,
    /// The chosen lag l of each seed, in seed order.
    pub lags: Vec<usize>,
    /// The chosen order n of each seed.
    pub orders: Vec<usize>,
    /// The search's order cap at the chosen lag of each seed ([`ModelRow::order_cap`]).
    pub order_caps: Vec<usize>,
    /// Seeds whose chosen order sits at the cap.
    pub at_cap: usize,
    /// log|R̂| (standardised outputs).
    pub log_det_r: MeanStd,
    /// log|R̂| in pixel units.
    pub log_det_r_pixels: MeanStd,
    /// The criterion of the chosen (l, n).
    pub aic: MeanStd,
}

impl RowSpread {
    /// Row `i` of every seed's table (`tables[seed][i]`); `None` if some table lacks it.
    #[must_use]
    pub fn of(tables: &[Vec<ModelRow>], i: usize) -> Option<Self> {
        let rows: Vec<&ModelRow> = tables.iter().map(|t| t.get(i)).collect::<Option<_>>()?;
        let first = rows.first()?;
        Some(Self {
            agent: first.agent.clone(),
            lags: rows.iter().map(|r| r.lag).collect(),
            orders: rows.iter().map(|r| r.order).collect(),
            order_caps: rows.iter().map(|r| r.order_cap).collect(),
            at_cap: rows.iter().filter(|r| r.at_cap()).count(),
            log_det_r: MeanStd::of(rows.iter().map(|r| r.log_det_r)),
            log_det_r_pixels: MeanStd::of(rows.iter().map(|r| r.log_det_r_pixels)),
            aic: MeanStd::of(rows.iter().map(|r| r.aic)),
        })
    }

    /// Every row of the seeds' tables.
    #[must_use]
    pub fn all(tables: &[Vec<ModelRow>]) -> Vec<Self> {
        let n = tables.first().map_or(0, Vec::len);
        (0..n).filter_map(|i| Self::of(tables, i)).collect()
    }

    /// (value, count) of `values`, ascending by value.
    #[must_use]
    pub fn counts(values: &[usize]) -> Vec<(usize, usize)> {
        let mut out: Vec<(usize, usize)> = Vec::new();
        let mut v = values.to_vec();
        v.sort_unstable();
        for x in v {
            match out.last_mut() {
                Some((y, c)) if *y == x => *c += 1,
                _ => out.push((x, 1)),
            }
        }
        out
    }

    /// (min, median, max) of `values` (the lower median for an even count); `None` if empty.
    #[must_use]
    pub fn min_median_max(values: &[usize]) -> Option<(usize, usize, usize)> {
        let mut v = values.to_vec();
        v.sort_unstable();
        Some((*v.first()?, v[(v.len() - 1) / 2], *v.last()?))
    }
}

/// The order cap of Table 1's and Table 3's searches (`search.max_order`): above the default 10,
/// at which the goal's order sat in every seed (AIC's minimum for the goal lies at n = 12).
pub const TABLE_MAX_ORDER: usize = 20;

/// `run` with the order cap of Tables 1 and 3 ([`TABLE_MAX_ORDER`]).
#[must_use]
pub fn with_table_order_cap(mut run: crate::RunConfig) -> crate::RunConfig {
    run.search.max_order = Some(TABLE_MAX_ORDER);
    run
}

/// Most seeds Table 1 or Table 3 may ask for.
pub const MAX_TABLE_SEEDS: usize = 1000;

/// The seeds `seed, seed + 1, …` of a multi-seed table, or an error naming `field` if `n` is 0
/// or above [`MAX_TABLE_SEEDS`].
pub(crate) fn seed_list(field: &'static str, seed: u64, n: usize) -> Result<Vec<u64>> {
    if n == 0 || n > MAX_TABLE_SEEDS {
        return Err(cvasoccer_sim::error::Error::InvalidConfig {
            field,
            reason: format!("must be in 1..={MAX_TABLE_SEEDS}, got {n}"),
        });
    }
    Ok((0..n as u64).map(|k| seed.wrapping_add(k)).collect())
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

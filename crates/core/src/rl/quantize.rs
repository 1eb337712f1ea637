//! Quantizers: per-dimension quantile bins and k-means vector quantization.

use faer::MatRef;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// The largest state count a quantizer may produce. A Q-table over more states than this (times
/// the number of actions) would take gigabytes, so fitting such a quantizer is an error.
pub const MAX_STATES: usize = 1 << 22;

/// Maps a continuous input vector to a discrete state index in `0..n_states()`.
pub trait Quantizer {
    /// Length of the input vectors this quantizer accepts.
    fn input_dim(&self) -> usize;
    /// Number of discrete states; every index returned by [`Quantizer::quantize`] is below it.
    fn n_states(&self) -> usize;
    /// The state of `x`.
    ///
    /// # Errors
    /// [`Error::DimensionMismatch`] if `x.len() != self.input_dim()`, [`Error::NonFinite`] if an
    /// entry is NaN or infinite.
    fn quantize(&self, x: &[f64]) -> Result<usize>;
}

/// Exploration data validated and stored row-major.
#[derive(Debug, Clone)]
pub(crate) struct Rows {
    pub(crate) n: usize,
    pub(crate) d: usize,
    pub(crate) flat: Vec<f64>,
}

impl Rows {
    pub(crate) fn from_mat(data: MatRef<'_, f64>) -> Result<Self> {
        let (n, d) = (data.nrows(), data.ncols());
        Self::check_shape(n, d)?;
        let mut flat = Vec::with_capacity(n * d);
        for i in 0..n {
            for j in 0..d {
                let v = data[(i, j)];
                check_value(v, "exploration data", i, j)?;
                flat.push(v);
            }
        }
        Ok(Self { n, d, flat })
    }

    pub(crate) fn from_rows(rows: &[Vec<f64>]) -> Result<Self> {
        let n = rows.len();
        let d = rows.first().map_or(0, Vec::len);
        Self::check_shape(n, d)?;
        let mut flat = Vec::with_capacity(n * d);
        for (i, row) in rows.iter().enumerate() {
            if row.len() != d {
                return Err(Error::DimensionMismatch {
                    what: "exploration data row",
                    expected: d,
                    got: row.len(),
                });
            }
            for (j, &v) in row.iter().enumerate() {
                check_value(v, "exploration data", i, j)?;
                flat.push(v);
            }
        }
        Ok(Self { n, d, flat })
    }

    fn check_shape(n: usize, d: usize) -> Result<()> {
        if n == 0 {
            return Err(Error::Empty("exploration data has no rows".into()));
        }
        if d == 0 {
            return Err(Error::Empty("exploration data has no columns".into()));
        }
        Ok(())
    }

    pub(crate) fn row(&self, i: usize) -> &[f64] {
        &self.flat[i * self.d..(i + 1) * self.d]
    }

    /// The sorted values of column `j`.
    fn sorted_column(&self, j: usize) -> Vec<f64> {
        let mut c: Vec<f64> = (0..self.n).map(|i| self.flat[i * self.d + j]).collect();
        c.sort_by(f64::total_cmp);
        c
    }
}

fn check_value(v: f64, what: &'static str, row: usize, col: usize) -> Result<()> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(Error::NonFinite { what, segment: 0, row, col, value: v })
    }
}

/// Checks an input vector handed to a quantizer or learner: its length and that it is finite.
pub(crate) fn check_input(x: &[f64], dim: usize) -> Result<()> {
    if x.len() != dim {
        return Err(Error::DimensionMismatch { what: "input vector", expected: dim, got: x.len() });
    }
    for (j, &v) in x.iter().enumerate() {
        check_value(v, "input vector", 0, j)?;
    }
    Ok(())
}

/// The settings check shared by every scheme with a `leading_dims` field: `Some(0)` is an error.
pub(crate) fn check_leading_dims(leading_dims: Option<usize>) -> Result<()> {
    if leading_dims == Some(0) {
        return Err(Error::InvalidParameter {
            name: "leading_dims",
            reason: "must be at least 1".into(),
        });
    }
    Ok(())
}

/// Resolves an optional "use only the leading dims" setting against the data dimension.
pub(crate) fn leading(leading_dims: Option<usize>, d: usize) -> Result<usize> {
    match leading_dims {
        None => Ok(d),
        Some(m) if (1..=d).contains(&m) => Ok(m),
        Some(m) => Err(Error::InvalidParameter {
            name: "leading_dims",
            reason: format!("must be in 1..={d} (the data dimension), got {m}"),
        }),
    }
}

/// Per-dimension affine standardisation `z = (x − mean) · scale`, fitted on exploration data.
///
/// `scale` is `1 / std` (population standard deviation). A dimension whose data is constant
/// (std ≤ 1e-12 · max(1, |mean|)) gets `scale = 0`: it carries no information the quantizer could
/// use, and later deviations in it are ignored rather than blown up.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Standardizer {
    /// Mean of each dimension.
    pub mean: Vec<f64>,
    /// Multiplier of each dimension (`1 / std`, or 0 for a constant dimension).
    pub scale: Vec<f64>,
}

impl Standardizer {
    /// Fits on the first `dims` columns of `rows`.
    pub(crate) fn fit(rows: &Rows, dims: usize) -> Self {
        let n = rows.n as f64;
        let mut mean = vec![0.0; dims];
        let mut scale = vec![0.0; dims];
        for j in 0..dims {
            let m = (0..rows.n).map(|i| rows.flat[i * rows.d + j]).sum::<f64>() / n;
            let var = (0..rows.n).map(|i| (rows.flat[i * rows.d + j] - m).powi(2)).sum::<f64>() / n;
            let sd = var.sqrt();
            mean[j] = m;
            scale[j] = if sd > 1e-12 * m.abs().max(1.0) { 1.0 / sd } else { 0.0 };
        }
        Self { mean, scale }
    }

    /// Number of dimensions.
    pub fn dim(&self) -> usize {
        self.mean.len()
    }

    /// Writes the standardised leading `self.dim()` entries of `x` into `out`.
    pub(crate) fn apply_into(&self, x: &[f64], out: &mut [f64]) {
        for j in 0..self.mean.len() {
            out[j] = (x[j] - self.mean[j]) * self.scale[j];
        }
    }
}

// ------------------------------------------------------------------------------------------------
// Bins

/// Settings of a [`BinQuantizer`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct BinConfig {
    /// Bins per dimension (≥ 1). A dimension whose quantiles coincide (constant or heavily tied
    /// data) gets fewer bins.
    pub bins_per_dim: usize,
    /// Quantize only the first `d` input dimensions (`None`: all of them). The input vectors must
    /// still have the full dimension of the exploration data.
    pub leading_dims: Option<usize>,
}

impl Default for BinConfig {
    fn default() -> Self {
        Self { bins_per_dim: 4, leading_dims: None }
    }
}

impl BinConfig {
    /// Checks the settings that do not depend on the data.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] if `bins_per_dim == 0` or `leading_dims == Some(0)`.
    pub fn validate(&self) -> Result<()> {
        if self.bins_per_dim == 0 {
            return Err(Error::InvalidParameter {
                name: "bins_per_dim",
                reason: "must be at least 1".into(),
            });
        }
        check_leading_dims(self.leading_dims)
    }
}

/// Per-dimension bins with edges at quantiles of the exploration data; the state is the cell of
/// the product grid (row-major over the dimensions, the first dimension varying slowest).
///
/// For `b` bins over `n` exploration values of a dimension, sorted as `x₍₀₎ ≤ … ≤ x₍ₙ₋₁₎`, the
/// candidate edges are the empirical quantiles `x₍⌈jn/b⌉₎`, `j = 1, …, b−1`, so each bin holds
/// about `n/b` values. Edges that coincide, or that equal the minimum of the data, are dropped;
/// since every edge is itself a data value, no bin of a dimension is empty of exploration data,
/// and a constant dimension gets a single bin. A value `v` falls in bin `#{edges ≤ v}`; values outside the
/// data range fall in the first or last bin.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BinQuantizer {
    input_dim: usize,
    edges: Vec<Vec<f64>>,
    strides: Vec<usize>,
    n_states: usize,
}

impl BinQuantizer {
    /// Fits on exploration data, one observation per row.
    ///
    /// # Errors
    /// [`Error::Empty`] for no rows or columns, [`Error::NonFinite`] for NaN or infinite data,
    /// [`Error::InvalidParameter`] for bad settings or more than [`MAX_STATES`] states.
    pub fn fit(config: &BinConfig, data: MatRef<'_, f64>) -> Result<Self> {
        Self::fit_data(config, &Rows::from_mat(data)?)
    }

    /// As [`BinQuantizer::fit`], with the data as a slice of rows.
    ///
    /// # Errors
    /// As [`BinQuantizer::fit`], plus [`Error::DimensionMismatch`] for rows of unequal length.
    pub fn fit_rows(config: &BinConfig, rows: &[Vec<f64>]) -> Result<Self> {
        Self::fit_data(config, &Rows::from_rows(rows)?)
    }

    pub(crate) fn fit_data(config: &BinConfig, rows: &Rows) -> Result<Self> {
        config.validate()?;
        let dims = leading(config.leading_dims, rows.d)?;
        let b = config.bins_per_dim;
        let mut edges = Vec::with_capacity(dims);
        for j in 0..dims {
            let sorted = rows.sorted_column(j);
            let min = sorted[0];
            let n = sorted.len();
            let mut e: Vec<f64> = Vec::with_capacity(b.saturating_sub(1));
            for t in 1..b {
                let q = sorted[(t * n).div_ceil(b).min(n - 1)];
                if q > min && e.last().is_none_or(|&last| q > last) {
                    e.push(q);
                }
            }
            edges.push(e);
        }
        let mut strides = vec![1; dims];
        let mut n_states: usize = 1;
        for j in (0..dims).rev() {
            strides[j] = n_states;
            n_states = n_states
                .checked_mul(edges[j].len() + 1)
                .filter(|&s| s <= MAX_STATES)
                .ok_or_else(|| Error::InvalidParameter {
                    name: "bins_per_dim",
                    reason: format!(
                        "{b} bins over {dims} dimensions exceeds the limit of {MAX_STATES} states"
                    ),
                })?;
        }
        Ok(Self { input_dim: rows.d, edges, strides, n_states })
    }

    /// Interior bin edges of each quantized dimension (strictly increasing).
    pub fn edges(&self) -> &[Vec<f64>] {
        &self.edges
    }

    /// Number of bins of each quantized dimension.
    pub fn bins(&self) -> Vec<usize> {
        self.edges.iter().map(|e| e.len() + 1).collect()
    }

    /// Bin of each quantized dimension for `x`, without validation.
    fn cell(&self, x: &[f64]) -> usize {
        self.edges
            .iter()
            .zip(&self.strides)
            .enumerate()
            .map(|(j, (e, s))| e.partition_point(|&edge| edge <= x[j]) * s)
            .sum()
    }
}

impl Quantizer for BinQuantizer {
    fn input_dim(&self) -> usize {
        self.input_dim
    }

    fn n_states(&self) -> usize {
        self.n_states
    }

    fn quantize(&self, x: &[f64]) -> Result<usize> {
        check_input(x, self.input_dim)?;
        Ok(self.cell(x))
    }
}

// ------------------------------------------------------------------------------------------------
// k-means

/// Settings of a [`KMeansQuantizer`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct KMeansConfig {
    /// Number of codewords (states), in `1..=` the number of data rows and ≤ [`MAX_STATES`].
    pub k: usize,
    /// Maximum number of Lloyd iterations (≥ 1); it stops earlier once no assignment changes.
    pub max_iter: usize,
    /// Use only the first `d` input dimensions (`None`: all of them).
    pub leading_dims: Option<usize>,
}

impl Default for KMeansConfig {
    fn default() -> Self {
        Self { k: 64, max_iter: 100, leading_dims: None }
    }
}

impl KMeansConfig {
    /// Checks the settings that do not depend on the data.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] if `k` is 0 or above [`MAX_STATES`], `max_iter == 0`, or
    /// `leading_dims == Some(0)`.
    pub fn validate(&self) -> Result<()> {
        if self.k == 0 || self.k > MAX_STATES {
            return Err(Error::InvalidParameter {
                name: "k",
                reason: format!("must be in 1..={MAX_STATES}, got {}", self.k),
            });
        }
        if self.max_iter == 0 {
            return Err(Error::InvalidParameter {
                name: "max_iter",
                reason: "must be at least 1".into(),
            });
        }
        check_leading_dims(self.leading_dims)
    }
}

/// Vector quantization: the state is the nearest of `k` codewords in standardised coordinates.
///
/// Fitting standardises the (leading) dimensions ([`Standardizer`]), seeds the codewords by
/// k-means++ (each new codeword drawn with probability proportional to the squared distance to
/// the nearest one already chosen) and runs Lloyd iterations until no assignment changes or
/// `max_iter` is reached. A codeword that loses all its points is moved to the point farthest from
/// its current codeword. Distance ties go to the lowest codeword index.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct KMeansQuantizer {
    input_dim: usize,
    standardizer: Standardizer,
    /// `k × dims`, row-major, standardised coordinates.
    centres: Vec<f64>,
    k: usize,
    inertia: f64,
    iterations: usize,
}

impl KMeansQuantizer {
    /// Fits on exploration data, one observation per row.
    ///
    /// # Errors
    /// [`Error::Empty`] for no rows or columns, [`Error::NonFinite`] for NaN or infinite data,
    /// [`Error::InvalidParameter`] for bad settings or `k` above the number of rows.
    pub fn fit(config: &KMeansConfig, data: MatRef<'_, f64>, rng: &mut ChaCha8Rng) -> Result<Self> {
        Self::fit_data(config, &Rows::from_mat(data)?, rng)
    }

    /// As [`KMeansQuantizer::fit`], with the data as a slice of rows.
    ///
    /// # Errors
    /// As [`KMeansQuantizer::fit`], plus [`Error::DimensionMismatch`] for rows of unequal length.
    pub fn fit_rows(
        config: &KMeansConfig,
        rows: &[Vec<f64>],
        rng: &mut ChaCha8Rng,
    ) -> Result<Self> {
        Self::fit_data(config, &Rows::from_rows(rows)?, rng)
    }

    pub(crate) fn fit_data(
        config: &KMeansConfig,
        rows: &Rows,
        rng: &mut ChaCha8Rng,
    ) -> Result<Self> {
        config.validate()?;
        let dims = leading(config.leading_dims, rows.d)?;
        let (n, k) = (rows.n, config.k);
        if k > n {
            return Err(Error::InvalidParameter {
                name: "k",
                reason: format!("{k} codewords need at least {k} data rows, got {n}"),
            });
        }
        let standardizer = Standardizer::fit(rows, dims);
        let mut z = vec![0.0; n * dims];
        for i in 0..n {
            standardizer.apply_into(rows.row(i), &mut z[i * dims..(i + 1) * dims]);
        }
        let zr = |i: usize| &z[i * dims..(i + 1) * dims];

        // k-means++ seeding.
        let mut centres = Vec::with_capacity(k * dims);
        let first = rng.random_range(0..n);
        centres.extend_from_slice(zr(first));
        let mut d2: Vec<f64> = (0..n).map(|i| sq_dist(zr(i), &centres[..dims])).collect();
        for c in 1..k {
            let total: f64 = d2.iter().sum();
            let pick = if total > 0.0 {
                let target = rng.random::<f64>() * total;
                let mut acc = 0.0;
                let mut chosen = n - 1;
                for (i, &w) in d2.iter().enumerate() {
                    acc += w;
                    if acc > target && w > 0.0 {
                        chosen = i;
                        break;
                    }
                }
                chosen
            } else {
                // Every point coincides with a codeword: fewer distinct points than k.
                rng.random_range(0..n)
            };
            centres.extend_from_slice(zr(pick));
            let new = &centres[c * dims..(c + 1) * dims];
            for i in 0..n {
                d2[i] = d2[i].min(sq_dist(zr(i), new));
            }
        }

        // Lloyd iterations.
        let mut assign = vec![usize::MAX; n];
        let mut dist = vec![0.0; n];
        let mut iterations = 0;
        let mut sums = vec![0.0; k * dims];
        let mut counts = vec![0usize; k];
        for _ in 0..config.max_iter {
            iterations += 1;
            let mut changed = false;
            for i in 0..n {
                let (c, d) = nearest(&centres, dims, zr(i));
                dist[i] = d;
                if assign[i] != c {
                    assign[i] = c;
                    changed = true;
                }
            }
            if !changed {
                break;
            }
            sums.fill(0.0);
            counts.fill(0);
            for i in 0..n {
                let c = assign[i];
                counts[c] += 1;
                for (s, v) in sums[c * dims..(c + 1) * dims].iter_mut().zip(zr(i)) {
                    *s += v;
                }
            }
            for c in 0..k {
                let centre = &mut centres[c * dims..(c + 1) * dims];
                if counts[c] > 0 {
                    for (m, s) in centre.iter_mut().zip(&sums[c * dims..(c + 1) * dims]) {
                        *m = s / counts[c] as f64;
                    }
                } else {
                    let far = (0..n).fold(0, |b, i| if dist[i] > dist[b] { i } else { b });
                    centre.copy_from_slice(zr(far));
                    dist[far] = 0.0;
                }
            }
        }
        let inertia = (0..n).map(|i| nearest(&centres, dims, zr(i)).1).sum();
        Ok(Self { input_dim: rows.d, standardizer, centres, k, inertia, iterations })
    }

    /// Codewords in the original (unstandardised) units of the quantized dimensions, one per row.
    /// A constant dimension shows its mean.
    pub fn centres(&self) -> Vec<Vec<f64>> {
        let dims = self.standardizer.dim();
        (0..self.k)
            .map(|c| {
                (0..dims)
                    .map(|j| {
                        let s = self.standardizer.scale[j];
                        let z = self.centres[c * dims + j];
                        self.standardizer.mean[j] + if s > 0.0 { z / s } else { 0.0 }
                    })
                    .collect()
            })
            .collect()
    }

    /// The standardisation applied before the distance computation.
    pub fn standardizer(&self) -> &Standardizer {
        &self.standardizer
    }

    /// Sum of squared standardised distances of the fitting data to their codewords.
    pub fn inertia(&self) -> f64 {
        self.inertia
    }

    /// Number of Lloyd iterations run.
    pub fn iterations(&self) -> usize {
        self.iterations
    }
}

fn sq_dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

/// Index of and squared distance to the nearest centre; ties go to the lowest index.
fn nearest(centres: &[f64], dims: usize, z: &[f64]) -> (usize, f64) {
    let mut best = (0, f64::INFINITY);
    for (c, centre) in centres.chunks_exact(dims).enumerate() {
        let d = sq_dist(centre, z);
        if d < best.1 {
            best = (c, d);
        }
    }
    best
}

impl Quantizer for KMeansQuantizer {
    fn input_dim(&self) -> usize {
        self.input_dim
    }

    fn n_states(&self) -> usize {
        self.k
    }

    fn quantize(&self, x: &[f64]) -> Result<usize> {
        check_input(x, self.input_dim)?;
        let dims = self.standardizer.dim();
        let mut stack = [0.0; 32];
        let mut heap = Vec::new();
        let z: &mut [f64] = if dims <= stack.len() {
            &mut stack[..dims]
        } else {
            heap.resize(dims, 0.0);
            &mut heap
        };
        self.standardizer.apply_into(x, z);
        Ok(nearest(&self.centres, dims, z).0)
    }
}

// ------------------------------------------------------------------------------------------------
// Choice by configuration

/// A quantizer chosen by configuration, so an experiment can store which one it used.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum QuantizerConfig {
    /// [`BinQuantizer`].
    Bins(BinConfig),
    /// [`KMeansQuantizer`].
    KMeans(KMeansConfig),
}

impl Default for QuantizerConfig {
    fn default() -> Self {
        Self::Bins(BinConfig::default())
    }
}

impl QuantizerConfig {
    /// Fits the configured quantizer (`rng` is used only by k-means).
    ///
    /// # Errors
    /// As [`BinQuantizer::fit`] or [`KMeansQuantizer::fit`].
    pub fn fit(&self, data: MatRef<'_, f64>, rng: &mut ChaCha8Rng) -> Result<AnyQuantizer> {
        self.fit_data(&Rows::from_mat(data)?, rng)
    }

    /// As [`QuantizerConfig::fit`], with the data as a slice of rows.
    ///
    /// # Errors
    /// As [`QuantizerConfig::fit`], plus [`Error::DimensionMismatch`] for rows of unequal length.
    pub fn fit_rows(&self, rows: &[Vec<f64>], rng: &mut ChaCha8Rng) -> Result<AnyQuantizer> {
        self.fit_data(&Rows::from_rows(rows)?, rng)
    }

    fn fit_data(&self, rows: &Rows, rng: &mut ChaCha8Rng) -> Result<AnyQuantizer> {
        Ok(match self {
            Self::Bins(c) => AnyQuantizer::Bins(BinQuantizer::fit_data(c, rows)?),
            Self::KMeans(c) => AnyQuantizer::KMeans(KMeansQuantizer::fit_data(c, rows, rng)?),
        })
    }
}

/// One of the fitted quantizers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum AnyQuantizer {
    /// Quantile bins.
    Bins(BinQuantizer),
    /// k-means codewords.
    KMeans(KMeansQuantizer),
}

impl Quantizer for AnyQuantizer {
    fn input_dim(&self) -> usize {
        match self {
            Self::Bins(q) => q.input_dim(),
            Self::KMeans(q) => q.input_dim(),
        }
    }

    fn n_states(&self) -> usize {
        match self {
            Self::Bins(q) => q.n_states(),
            Self::KMeans(q) => q.n_states(),
        }
    }

    fn quantize(&self, x: &[f64]) -> Result<usize> {
        match self {
            Self::Bins(q) => q.quantize(x),
            Self::KMeans(q) => q.quantize(x),
        }
    }
}

//! Tile coding: several offset grids over the standardised leading input dimensions.

use faer::MatRef;
use serde::{Deserialize, Serialize};

use super::quantize::{Rows, Standardizer, check_input, check_leading_dims, leading};
use crate::error::{Error, Result};

/// Settings of a [`TileCoder`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct TileConfig {
    /// Number of offset grids (tilings), ≥ 1. Each input activates one tile in each.
    pub n_tilings: usize,
    /// Tiles per dimension of each grid over the data range (≥ 1); the offset grids carry one
    /// extra tile per dimension.
    pub tiles_per_dim: usize,
    /// Tile only the first `d` input dimensions (`None`: all of them).
    pub leading_dims: Option<usize>,
    /// Largest number of features (≥ 1). If the grids have more tiles than this in total, tile
    /// coordinates are hashed into `memory_size` features (collisions share a weight).
    pub memory_size: usize,
    /// Which dimensions share a grid: all of them (the default), each object's block alone, or
    /// each pair of object blocks. The last two need the blocks ([`TileCoder::fit_blocks`]).
    pub groups: TileGroups,
    /// Fraction q of the exploration data left outside each grid at either end, in [0, 0.25):
    /// a dimension's grid spans its q and 1 − q quantiles instead of its minimum and maximum
    /// (0, the default), so a few far values do not widen every tile; inputs beyond are clamped
    /// to the border tiles. A dimension with at most 3 distinct values (a visibility flag) keeps
    /// its whole range.
    pub range_quantile: f64,
}

/// Distinct values up to which a dimension keeps its whole range ([`TileConfig::range_quantile`]).
const DISCRETE_VALUES: usize = 3;

/// Which input dimensions are tiled together (see [`TileConfig::groups`]).
///
/// With several groups each has its own `n_tilings` grids; the active features of all groups add
/// up in the linear Q function, so a learner generalises across what one group does not see: with
/// [`TileGroups::Pairs`] the value of a (ball, goal) situation is learned whatever the third
/// object does. Grouped features are always hashed into `memory_size`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TileGroups {
    /// One grid over every tiled dimension.
    #[default]
    Whole,
    /// One grid per object block.
    Objects,
    /// One grid per pair of object blocks (one block alone when there is only one).
    Pairs,
}

impl Default for TileConfig {
    fn default() -> Self {
        Self {
            n_tilings: 8,
            tiles_per_dim: 8,
            leading_dims: None,
            memory_size: 1 << 16,
            groups: TileGroups::Whole,
            range_quantile: 0.0,
        }
    }
}

impl TileConfig {
    /// Checks the settings that do not depend on the data.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the offending field.
    pub fn validate(&self) -> Result<()> {
        let bad = |name, reason: &str| Err(Error::InvalidParameter { name, reason: reason.into() });
        if self.n_tilings == 0 {
            return bad("n_tilings", "must be at least 1");
        }
        if self.tiles_per_dim == 0 {
            return bad("tiles_per_dim", "must be at least 1");
        }
        if self.memory_size == 0 || self.memory_size > super::MAX_STATES {
            return bad("memory_size", "must be in 1..=MAX_STATES");
        }
        if !(0.0..0.25).contains(&self.range_quantile) {
            return bad("range_quantile", "must be in [0, 0.25)");
        }
        check_leading_dims(self.leading_dims)
    }
}

/// Maps an input to one active binary feature per tiling.
///
/// The leading dimensions are standardised ([`Standardizer`]); each grid spans the range of the
/// standardised exploration data with `tiles_per_dim` tiles per dimension. Tiling `t` is shifted
/// in dimension `j` by `((t · (2j + 1)) mod n_tilings) / n_tilings` of a tile (asymmetric offsets,
/// which avoid the diagonal artefacts of shifting every dimension alike). Inputs outside the data
/// range are clamped to the border tiles. Constant dimensions are ignored. Feature indices are
/// dense (tiling-major) when all tiles fit in `memory_size`, and hashed otherwise.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TileCoder {
    input_dim: usize,
    standardizer: Standardizer,
    low: Vec<f64>,
    width: Vec<f64>,
    /// Indices of the non-constant tiled dimensions of each group (one group: all of them).
    groups: Vec<Vec<usize>>,
    /// Grids per group.
    n_tilings: usize,
    tiles_per_dim: usize,
    n_features: usize,
    /// Tiles of one grid when dense (`None`: hashed).
    dense_per_tiling: Option<usize>,
}

impl TileCoder {
    /// Fits the grid ranges on exploration data, one observation per row.
    ///
    /// # Errors
    /// [`Error::Empty`] for no rows or columns, [`Error::NonFinite`] for NaN or infinite data,
    /// [`Error::InvalidParameter`] for bad settings.
    pub fn fit(config: &TileConfig, data: MatRef<'_, f64>) -> Result<Self> {
        Self::fit_data(config, &Rows::from_mat(data)?, None)
    }

    /// As [`TileCoder::fit`], with the data as a slice of rows.
    ///
    /// # Errors
    /// As [`TileCoder::fit`], plus [`Error::DimensionMismatch`] for rows of unequal length.
    pub fn fit_rows(config: &TileConfig, rows: &[Vec<f64>]) -> Result<Self> {
        Self::fit_data(config, &Rows::from_rows(rows)?, None)
    }

    /// As [`TileCoder::fit_rows`], for inputs made of object blocks `(start, length)` (in order,
    /// covering the row), which [`TileConfig::groups`] may tile apart.
    ///
    /// # Errors
    /// As [`TileCoder::fit_rows`], plus [`Error::InvalidParameter`] for blocks that do not cover
    /// the row in order.
    pub fn fit_blocks(
        config: &TileConfig,
        rows: &[Vec<f64>],
        blocks: &[(usize, usize)],
    ) -> Result<Self> {
        Self::fit_data(config, &Rows::from_rows(rows)?, Some(blocks))
    }

    fn fit_data(
        config: &TileConfig,
        rows: &Rows,
        blocks: Option<&[(usize, usize)]>,
    ) -> Result<Self> {
        config.validate()?;
        if let Some(blocks) = blocks {
            let mut next = 0;
            for &(start, len) in blocks {
                if start != next || len == 0 {
                    return Err(Error::InvalidParameter {
                        name: "blocks",
                        reason: format!(
                            "each block must start where the previous one ends and be non-empty, \
                             got ({start}, {len}) after {next}"
                        ),
                    });
                }
                next = start + len;
            }
            if next != rows.d {
                return Err(Error::InvalidParameter {
                    name: "blocks",
                    reason: format!("the blocks cover {next} of the {} columns", rows.d),
                });
            }
        }
        let dims = leading(config.leading_dims, rows.d)?;
        let standardizer = Standardizer::fit(rows, dims);
        let mut low = vec![f64::INFINITY; dims];
        let mut high = vec![f64::NEG_INFINITY; dims];
        let mut z = vec![0.0; dims];
        for i in 0..rows.n {
            standardizer.apply_into(rows.row(i), &mut z);
            for j in 0..dims {
                low[j] = low[j].min(z[j]);
                high[j] = high[j].max(z[j]);
            }
        }
        if config.range_quantile > 0.0 {
            quantile_ranges(rows, &standardizer, config.range_quantile, &mut low, &mut high);
        }
        let active_dims: Vec<usize> = (0..dims).filter(|&j| standardizer.scale[j] > 0.0).collect();
        let block_dims = |&(start, len): &(usize, usize)| -> Vec<usize> {
            active_dims.iter().copied().filter(|&j| j >= start && j < start + len).collect()
        };
        let groups: Vec<Vec<usize>> = match (config.groups, blocks) {
            (TileGroups::Whole, _) => vec![active_dims.clone()],
            (_, None) => {
                return Err(Error::InvalidParameter {
                    name: "groups",
                    reason: format!(
                        "{:?} tiles object blocks apart and needs them (fit_blocks)",
                        config.groups
                    ),
                });
            }
            (TileGroups::Objects, Some(b)) => b.iter().map(block_dims).collect(),
            (TileGroups::Pairs, Some(b)) if b.len() < 2 => b.iter().map(block_dims).collect(),
            (TileGroups::Pairs, Some(b)) => {
                let mut g = Vec::new();
                for i in 0..b.len() {
                    for k in i + 1..b.len() {
                        let mut d = block_dims(&b[i]);
                        d.extend(block_dims(&b[k]));
                        g.push(d);
                    }
                }
                g
            }
        };
        let groups: Vec<Vec<usize>> = groups.into_iter().filter(|g| !g.is_empty()).collect();
        let groups = if groups.is_empty() { vec![Vec::new()] } else { groups };
        let width: Vec<f64> = (0..dims)
            .map(|j| {
                let w = (high[j] - low[j]) / config.tiles_per_dim as f64;
                if w > 0.0 { w } else { 1.0 }
            })
            .collect();
        let per_tiling =
            active_dims.iter().try_fold(1usize, |acc, _| acc.checked_mul(config.tiles_per_dim + 1));
        let dense_per_tiling = per_tiling
            .and_then(|p| p.checked_mul(config.n_tilings).map(|total| (p, total)))
            .filter(|&(_, total)| total <= config.memory_size && groups.len() == 1)
            .map(|(p, _)| p);
        let n_features = match dense_per_tiling {
            Some(p) => p * config.n_tilings,
            None => config.memory_size,
        };
        Ok(Self {
            input_dim: rows.d,
            standardizer,
            low,
            width,
            groups,
            n_tilings: config.n_tilings,
            tiles_per_dim: config.tiles_per_dim,
            n_features,
            dense_per_tiling,
        })
    }

    /// Length of the input vectors accepted.
    pub fn input_dim(&self) -> usize {
        self.input_dim
    }

    /// Number of tilings over all groups, which is the number of active features of every input.
    pub fn n_tilings(&self) -> usize {
        self.n_tilings * self.groups.len()
    }

    /// Number of distinct features; every index written by [`TileCoder::features_into`] is below it.
    pub fn n_features(&self) -> usize {
        self.n_features
    }

    /// Whether feature indices are hashed (the grids have more tiles than `memory_size`).
    pub fn is_hashed(&self) -> bool {
        self.dense_per_tiling.is_none()
    }

    /// Writes the active feature of each tiling into `out` (`out.len()` must be `n_tilings()`).
    ///
    /// # Errors
    /// [`Error::DimensionMismatch`] for a wrong input or output length, [`Error::NonFinite`] for a
    /// NaN or infinite input.
    pub fn features_into(&self, x: &[f64], out: &mut [usize]) -> Result<()> {
        check_input(x, self.input_dim)?;
        if out.len() != self.n_tilings() {
            return Err(Error::DimensionMismatch {
                what: "tile feature buffer",
                expected: self.n_tilings(),
                got: out.len(),
            });
        }
        let max_tile = self.tiles_per_dim as f64;
        let nt = self.n_tilings;
        for (slot_index, slot) in out.iter_mut().enumerate() {
            let (g, t) = (slot_index / nt, slot_index % nt);
            let mut dense = 0usize;
            // One group keeps the hash of the ungrouped coder; group g > 0 seeds its own.
            let mut hash: u64 = 0xcbf2_9ce4_8422_2325
                ^ (t as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15)
                ^ (g as u64).wrapping_mul(0xd6e8_feb8_6659_fd93);
            for &j in &self.groups[g] {
                let z = (x[j] - self.standardizer.mean[j]) * self.standardizer.scale[j];
                let offset = ((t * (2 * j + 1)) % nt) as f64 / nt as f64;
                let c = ((z - self.low[j]) / self.width[j] + offset).floor().clamp(0.0, max_tile);
                let c = c as usize;
                dense = dense * (self.tiles_per_dim + 1) + c;
                hash = mix(hash ^ c as u64);
            }
            *slot = match self.dense_per_tiling {
                Some(p) => t * p + dense,
                None => (mix(hash) % self.n_features as u64) as usize,
            };
        }
        Ok(())
    }

    /// The active feature of each tiling, as a new vector.
    ///
    /// # Errors
    /// As [`TileCoder::features_into`].
    pub fn features(&self, x: &[f64]) -> Result<Vec<usize>> {
        let mut out = vec![0; self.n_tilings()];
        self.features_into(x, &mut out)?;
        Ok(out)
    }
}

/// Narrows each dimension's `[low, high]` (standardised) to its `q` and `1 − q` quantiles, except
/// for dimensions with at most [`DISCRETE_VALUES`] distinct values or whose quantiles coincide.
fn quantile_ranges(
    rows: &Rows,
    standardizer: &Standardizer,
    q: f64,
    low: &mut [f64],
    high: &mut [f64],
) {
    let mut z = vec![0.0; low.len()];
    let mut columns: Vec<Vec<f64>> = vec![Vec::with_capacity(rows.n); low.len()];
    for i in 0..rows.n {
        standardizer.apply_into(rows.row(i), &mut z);
        for (c, &v) in columns.iter_mut().zip(&z) {
            c.push(v);
        }
    }
    for (j, c) in columns.iter_mut().enumerate() {
        c.sort_unstable_by(f64::total_cmp);
        let distinct = 1 + c.windows(2).filter(|w| w[0] != w[1]).take(DISCRETE_VALUES).count();
        if distinct <= DISCRETE_VALUES {
            continue;
        }
        let last = c.len() - 1;
        let at = |p: f64| c[((p * last as f64).round() as usize).min(last)];
        let (lo, hi) = (at(q), at(1.0 - q));
        if hi > lo {
            low[j] = lo;
            high[j] = hi;
        }
    }
}

/// A 64-bit mixing step (splitmix64 finaliser): deterministic across platforms and runs.
fn mix(mut h: u64) -> u64 {
    h = h.wrapping_add(0x9e37_79b9_7f4a_7c15);
    h = (h ^ (h >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    h = (h ^ (h >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    h ^ (h >> 31)
}

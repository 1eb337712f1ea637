//! Per-object quantisation: one quantiser per observed object (a k-means codebook, or quantile
//! bins with an out-of-view cell), the state being the tuple of the objects' cells.
//!
//! A single codebook over the concatenated vector spends its codewords on every object alike;
//! here each object gets its own budget (for example most of it on the ball, whose motion decides
//! the task, and a few codewords on the goal, which mostly tells where the shooter faces). The
//! state count is the product of the budgets.

use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::{BinConfig, BinQuantizer, KMeansConfig, KMeansQuantizer, Quantizer};
use crate::error::{Error, Result};

/// Visibility flag of an object in view.
pub const FLAG_SEEN: f64 = 1.0;
/// Visibility flag of an object out of view whose state a model predicts (coasting).
pub const FLAG_PREDICTED: f64 = 0.5;
/// Visibility flag of an object out of view with no state.
pub const FLAG_LOST: f64 = 0.0;

/// What a visibility flag says.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FlagKind {
    /// In view ([`FLAG_SEEN`]).
    Seen,
    /// Out of view, its state predicted ([`FLAG_PREDICTED`]).
    Predicted,
    /// Out of view with no state ([`FLAG_LOST`]).
    Lost,
}

impl FlagKind {
    /// The kind of `flag` (nearest of [`FLAG_SEEN`], [`FLAG_PREDICTED`], [`FLAG_LOST`]).
    #[must_use]
    pub fn of(flag: f64) -> Self {
        if flag > 0.5 * (FLAG_SEEN + FLAG_PREDICTED) {
            FlagKind::Seen
        } else if flag > 0.5 * (FLAG_PREDICTED + FLAG_LOST) {
            FlagKind::Predicted
        } else {
            FlagKind::Lost
        }
    }
}

/// Settings of an [`ObjectQuantizer`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ObjectKMeansConfig {
    /// Codewords per object, in the order of the learner's objects (ball first).
    pub k: Vec<usize>,
    /// Lloyd iterations (≥ 1).
    pub max_iter: usize,
}

impl Default for ObjectKMeansConfig {
    fn default() -> Self {
        Self { k: vec![40, 5], max_iter: 50 }
    }
}

/// How the input vector splits into object blocks, and how the blocks' cells combine into one
/// state: the mixed-radix index, the first block varying slowest. Shared by the per-object
/// quantisers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct BlockCells {
    blocks: Vec<(usize, usize)>,
    cells: Vec<usize>,
    input_dim: usize,
    n_states: usize,
}

impl BlockCells {
    /// Checks that `config` gives one entry per block (`field`, `len`).
    fn check_per_object(field: &'static str, len: usize, blocks: &[(usize, usize)]) -> Result<()> {
        if len == blocks.len() {
            return Ok(());
        }
        Err(Error::InvalidParameter {
            name: field,
            reason: format!("needs one entry per object ({}), got {len}", blocks.len()),
        })
    }

    /// The layout of `blocks` with `cells[i]` cells in block `i`; `field` names the setting
    /// blamed if the product overflows.
    fn new(blocks: &[(usize, usize)], cells: Vec<usize>, field: &'static str) -> Result<Self> {
        let input_dim = blocks.iter().map(|b| b.0 + b.1).max().unwrap_or(0);
        let n_states = cells.iter().try_fold(1usize, |n, &c| n.checked_mul(c)).ok_or(
            Error::InvalidParameter {
                name: field,
                reason: "the product of the cell counts overflows".into(),
            },
        )?;
        Ok(Self { blocks: blocks.to_vec(), cells, input_dim, n_states })
    }

    /// The state of `x`, with `cell(i, block)` the cell of block `i`.
    fn state(
        &self,
        x: &[f64],
        mut cell: impl FnMut(usize, &[f64]) -> Result<usize>,
    ) -> Result<usize> {
        if x.len() != self.input_dim {
            return Err(Error::DimensionMismatch {
                what: "quantizer input",
                expected: self.input_dim,
                got: x.len(),
            });
        }
        let mut s = 0usize;
        for (i, (&(start, len), &cells)) in self.blocks.iter().zip(&self.cells).enumerate() {
            s = s * cells + cell(i, &x[start..start + len])?;
        }
        Ok(s)
    }
}

/// One k-means codebook per block of the input vector; the state is the mixed-radix index of the
/// blocks' codewords (the first block varies slowest).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObjectQuantizer {
    layout: BlockCells,
    codebooks: Vec<KMeansQuantizer>,
}

impl ObjectQuantizer {
    /// Fits one codebook per block `(start, len)` of `rows` with `config.k[i]` codewords.
    pub fn fit(
        config: &ObjectKMeansConfig,
        blocks: &[(usize, usize)],
        rows: &[Vec<f64>],
        rng: &mut ChaCha8Rng,
    ) -> Result<Self> {
        BlockCells::check_per_object("quantizer.k", config.k.len(), blocks)?;
        let mut codebooks = Vec::with_capacity(blocks.len());
        for (&(start, len), &k) in blocks.iter().zip(&config.k) {
            let sub: Vec<Vec<f64>> =
                rows.iter().map(|r| r.get(start..start + len).unwrap_or(&[]).to_vec()).collect();
            codebooks.push(KMeansQuantizer::fit_rows(
                &KMeansConfig { k, max_iter: config.max_iter, leading_dims: None },
                &sub,
                rng,
            )?);
        }
        let cells = codebooks.iter().map(Quantizer::n_states).collect();
        Ok(Self { layout: BlockCells::new(blocks, cells, "quantizer.k")?, codebooks })
    }
}

impl Quantizer for ObjectQuantizer {
    fn input_dim(&self) -> usize {
        self.layout.input_dim
    }

    fn n_states(&self) -> usize {
        self.layout.n_states
    }

    fn quantize(&self, x: &[f64]) -> Result<usize> {
        self.layout.state(x, |i, block| self.codebooks[i].quantize(block))
    }
}

/// Settings of an [`ObjectBinQuantizer`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ObjectBinsConfig {
    /// Bins per quantised dimension of each object, in the order of the learner's objects.
    pub bins: Vec<usize>,
    /// Leading dimensions quantised of each object (0: only whether it is in view).
    pub dims: Vec<usize>,
}

impl Default for ObjectBinsConfig {
    fn default() -> Self {
        Self { bins: vec![6, 3], dims: vec![3, 1] }
    }
}

/// Per-object quantile bins on the leading dimensions of each object's block, with one extra
/// cell for "out of view"; the state is the mixed-radix index of the blocks' cells (the first
/// block varies slowest).
///
/// Each block ends with the object's visibility flag (see
/// `StateBuilder::blocks` of the experiments). The bin edges are quantiles of the
/// in-view rows only, so no resolution is spent on the zeros that stand for "out of view", and
/// a CVA state near zero is never confused with an object out of view. If the fitting rows hold
/// predicted states of an object (flag ½, see the experiments' `StateBuilder::coasting`),
/// its block gets a second set of cells with the same edges for them: "predicted to be there"
/// stays apart from "seen there". Taking the leading dimensions is the paper's priority of the
/// state vectors: CVA states come ordered by canonical correlation, so a few carry most of what
/// the past says about the future.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObjectBinQuantizer {
    layout: BlockCells,
    bins: Vec<Option<BinQuantizer>>,
    /// Per block: whether predicted states get their own cells.
    #[serde(default)]
    predicted: Vec<bool>,
}

impl ObjectBinQuantizer {
    /// Fits the bins of each block `(start, len)` of `rows` (the last entry of a block is its
    /// visibility flag).
    pub fn fit(
        config: &ObjectBinsConfig,
        blocks: &[(usize, usize)],
        rows: &[Vec<f64>],
    ) -> Result<Self> {
        BlockCells::check_per_object("quantizer.bins", config.bins.len(), blocks)?;
        BlockCells::check_per_object("quantizer.dims", config.dims.len(), blocks)?;
        let mut bins = Vec::with_capacity(blocks.len());
        let mut predicted = Vec::with_capacity(blocks.len());
        for ((&(start, len), &b), &d) in blocks.iter().zip(&config.bins).zip(&config.dims) {
            if d + 1 > len {
                return Err(Error::InvalidParameter {
                    name: "quantizer.dims",
                    reason: format!("an object block has {} states, asked for {d}", len - 1),
                });
            }
            let flag = start + len - 1;
            let kind = |r: &Vec<f64>| r.get(flag).map_or(FlagKind::Lost, |&f| FlagKind::of(f));
            predicted.push(rows.iter().any(|r| kind(r) == FlagKind::Predicted));
            let quantizer = if d == 0 {
                None
            } else {
                let seen: Vec<Vec<f64>> = rows
                    .iter()
                    .filter(|r| kind(r) == FlagKind::Seen)
                    .map(|r| r[start..start + d].to_vec())
                    .collect();
                if seen.is_empty() {
                    return Err(Error::Empty(
                        "an object was never in view in the quantiser's fitting data".into(),
                    ));
                }
                Some(BinQuantizer::fit_rows(
                    &BinConfig { bins_per_dim: b, leading_dims: None },
                    &seen,
                )?)
            };
            bins.push(quantizer);
        }
        // Cell 0 of a block is "out of view"; an object with no quantised dimensions has one
        // in-view cell (and one predicted cell).
        let cells = bins
            .iter()
            .zip(&predicted)
            .map(|(q, &p)| seen_cells(q.as_ref()) * (1 + usize::from(p)) + 1)
            .collect();
        Ok(Self { layout: BlockCells::new(blocks, cells, "quantizer.bins")?, bins, predicted })
    }
}

/// In-view cells of a block: its bins, or one for an object with no quantised dimensions (the
/// same count again when predicted states get their own cells).
fn seen_cells(bins: Option<&BinQuantizer>) -> usize {
    bins.map_or(1, Quantizer::n_states)
}

impl Quantizer for ObjectBinQuantizer {
    fn input_dim(&self) -> usize {
        self.layout.input_dim
    }

    fn n_states(&self) -> usize {
        self.layout.n_states
    }

    fn quantize(&self, x: &[f64]) -> Result<usize> {
        self.layout.state(x, |i, block| {
            let offset = match FlagKind::of(block[block.len() - 1]) {
                FlagKind::Seen => 1,
                FlagKind::Predicted if self.predicted.get(i).copied().unwrap_or(false) => {
                    1 + seen_cells(self.bins[i].as_ref())
                }
                _ => return Ok(0),
            };
            Ok(offset
                + match &self.bins[i] {
                    Some(q) => q.quantize(&block[..q.input_dim()])?,
                    None => 0,
                })
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two objects: a 2-state block and a 1-state block, each followed by its visibility flag.
    fn rows() -> (Vec<(usize, usize)>, Vec<Vec<f64>>) {
        let blocks = vec![(0, 3), (3, 2)];
        let mut rows = Vec::new();
        for i in 0..40 {
            let a = f64::from(i);
            // The first object is out of view in every fourth row (zeros, flag 0).
            let first = if i % 4 == 0 { [0.0, 0.0, 0.0] } else { [a, -a, 1.0] };
            rows.push(vec![first[0], first[1], first[2], 100.0 + a, 1.0]);
        }
        (blocks, rows)
    }

    #[test]
    fn object_bins_count_cells_and_keep_out_of_view_apart() {
        let (blocks, rows) = rows();
        let config = ObjectBinsConfig { bins: vec![3, 2], dims: vec![1, 1] };
        let q = ObjectBinQuantizer::fit(&config, &blocks, &rows).unwrap();
        // (3 bins + out of view) × (2 bins + out of view).
        assert_eq!(q.n_states(), 4 * 3);
        assert_eq!(q.input_dim(), 5);
        // Out of view is cell 0 of its block, whatever the (zero) states say; an in-view state
        // of value 0 (below every in-view quantile) falls in bin 0, cell 1.
        let out = q.quantize(&[0.0, 0.0, 0.0, 139.0, 1.0]).unwrap();
        let low = q.quantize(&[0.0, 0.0, 1.0, 139.0, 1.0]).unwrap();
        assert_eq!(out / 3, 0);
        assert_eq!(low / 3, 1);
        // The edges are quantiles of the in-view rows only: the three bins of the first object
        // split its 30 in-view values into thirds.
        let cells: Vec<usize> =
            rows.iter().filter(|r| r[2] > 0.5).map(|r| q.quantize(r).unwrap() / 3).collect();
        for cell in 1..=3 {
            assert_eq!(cells.iter().filter(|&&c| c == cell).count(), 10, "cell {cell}");
        }
        // Only the leading dimension counts: the second state is ignored.
        assert_eq!(
            q.quantize(&[5.0, 1e9, 1.0, 139.0, 1.0]).unwrap(),
            q.quantize(&[5.0, -1e9, 1.0, 139.0, 1.0]).unwrap()
        );
        // The second object's flag at 0 gives its cell 0.
        assert_eq!(q.quantize(&[5.0, 0.0, 1.0, 0.0, 0.0]).unwrap() % 3, 0);
    }

    #[test]
    fn predicted_states_get_their_own_cells_with_the_seen_edges() {
        let (blocks, mut rows) = rows();
        // Every fourth row of the first object is now a predicted state (flag ½) rather than
        // out of view, with values that would fall in the top in-view bin.
        for r in rows.iter_mut().step_by(4) {
            r[..3].copy_from_slice(&[1000.0, 0.0, 0.5]);
        }
        rows.push(vec![0.0, 0.0, 0.0, 100.0, 1.0]);
        let config = ObjectBinsConfig { bins: vec![3, 2], dims: vec![1, 1] };
        let q = ObjectBinQuantizer::fit(&config, &blocks, &rows).unwrap();
        // (out of view + 3 seen + 3 predicted) × (out of view + 2 seen): the second object was
        // never predicted, so it gets no predicted cells.
        assert_eq!(q.n_states(), 7 * 3);
        let cell = |x: [f64; 3]| q.quantize(&[x[0], x[1], x[2], 139.0, 1.0]).unwrap() / 3;
        // The edges are still the thirds of the 30 seen values (1..39 without multiples of 4):
        // the predicted rows did not move them.
        assert_eq!(cell([1.0, 0.0, 1.0]), 1);
        assert_eq!(cell([38.0, 0.0, 1.0]), 3);
        assert_eq!(cell([1.0, 0.0, 0.5]), 4);
        assert_eq!(cell([38.0, 0.0, 0.5]), 6);
        assert_eq!(cell([1000.0, 0.0, 0.5]), 6);
        assert_eq!(cell([38.0, 0.0, 0.0]), 0);
        // A predicted flag on a block fitted without predictions counts as out of view.
        assert_eq!(q.quantize(&[1.0, 0.0, 1.0, 139.0, 0.5]).unwrap() % 3, 0);
    }

    #[test]
    fn object_bins_with_no_dims_see_only_the_flag() {
        let (blocks, rows) = rows();
        let config = ObjectBinsConfig { bins: vec![4, 4], dims: vec![0, 0] };
        let q = ObjectBinQuantizer::fit(&config, &blocks, &rows).unwrap();
        assert_eq!(q.n_states(), 4);
        assert_eq!(q.quantize(&[7.0, 7.0, 1.0, 7.0, 1.0]).unwrap(), 3);
        assert_eq!(q.quantize(&[7.0, 7.0, 0.0, 7.0, 1.0]).unwrap(), 1);
    }

    #[test]
    fn object_bins_reject_bad_settings_and_inputs() {
        let (blocks, rows) = rows();
        let err = |c: ObjectBinsConfig| ObjectBinQuantizer::fit(&c, &blocks, &rows).unwrap_err();
        let e = err(ObjectBinsConfig { bins: vec![3], dims: vec![1, 1] });
        assert!(matches!(e, Error::InvalidParameter { name: "quantizer.bins", .. }), "{e:?}");
        let e = err(ObjectBinsConfig { bins: vec![3, 3], dims: vec![3, 1] });
        assert!(matches!(e, Error::InvalidParameter { name: "quantizer.dims", .. }), "{e:?}");
        let never: Vec<Vec<f64>> = rows.iter().map(|r| vec![r[0], r[1], 0.0, r[3], r[4]]).collect();
        let c = ObjectBinsConfig { bins: vec![3, 3], dims: vec![1, 1] };
        assert!(ObjectBinQuantizer::fit(&c, &blocks, &never).is_err());
        let q = ObjectBinQuantizer::fit(&c, &blocks, &rows).unwrap();
        assert!(q.quantize(&[1.0, 2.0]).is_err());
    }
}

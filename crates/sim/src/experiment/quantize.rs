//! Per-object vector quantisation: one k-means codebook per observed object, the state being the
//! tuple of codewords.
//!
//! A single codebook over the concatenated vector spends its codewords on every object alike;
//! here each object gets its own budget (for example most of it on the ball, whose motion decides
//! the task, and a few codewords on the goal, which mostly tells where the shooter faces). The
//! state count is the product of the budgets.

use cvasoccer_core::rl::{KMeansConfig, KMeansQuantizer, Quantizer};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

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

/// One k-means codebook per block of the input vector; the state is the mixed-radix index of the
/// blocks' codewords (the first block varies slowest).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObjectQuantizer {
    blocks: Vec<(usize, usize)>,
    codebooks: Vec<KMeansQuantizer>,
    input_dim: usize,
    n_states: usize,
}

impl ObjectQuantizer {
    /// Fits one codebook per block `(start, len)` of `rows` with `config.k[i]` codewords.
    pub fn fit(
        config: &ObjectKMeansConfig,
        blocks: &[(usize, usize)],
        rows: &[Vec<f64>],
        rng: &mut ChaCha8Rng,
    ) -> Result<Self> {
        if config.k.len() != blocks.len() {
            return Err(Error::InvalidConfig {
                field: "quantizer.k",
                reason: format!(
                    "needs one budget per object ({}), got {}",
                    blocks.len(),
                    config.k.len()
                ),
            });
        }
        let input_dim = blocks.iter().map(|b| b.0 + b.1).max().unwrap_or(0);
        let mut codebooks = Vec::with_capacity(blocks.len());
        let mut n_states = 1usize;
        for (&(start, len), &k) in blocks.iter().zip(&config.k) {
            let sub: Vec<Vec<f64>> =
                rows.iter().map(|r| r.get(start..start + len).unwrap_or(&[]).to_vec()).collect();
            let km = KMeansQuantizer::fit_rows(
                &KMeansConfig { k, max_iter: config.max_iter, leading_dims: None },
                &sub,
                rng,
            )?;
            n_states = n_states.checked_mul(km.n_states()).ok_or(Error::InvalidConfig {
                field: "quantizer.k",
                reason: "the product of the budgets overflows".into(),
            })?;
            codebooks.push(km);
        }
        Ok(Self { blocks: blocks.to_vec(), codebooks, input_dim, n_states })
    }
}

impl Quantizer for ObjectQuantizer {
    fn input_dim(&self) -> usize {
        self.input_dim
    }

    fn n_states(&self) -> usize {
        self.n_states
    }

    fn quantize(&self, x: &[f64]) -> cvasoccer_core::Result<usize> {
        if x.len() != self.input_dim {
            return Err(cvasoccer_core::Error::DimensionMismatch {
                what: "quantizer input",
                expected: self.input_dim,
                got: x.len(),
            });
        }
        let mut s = 0usize;
        for (&(start, len), km) in self.blocks.iter().zip(&self.codebooks) {
            s = s * km.n_states() + km.quantize(&x[start..start + len])?;
        }
        Ok(s)
    }
}

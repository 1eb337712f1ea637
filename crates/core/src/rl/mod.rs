//! State quantization and Q-learning on continuous observations.
//!
//! The learner of the paper (section 3 and 5) observes a continuous vector — the concatenated
//! CVA-estimated states of the ball, the goal and the other robot, or, for the baseline, the
//! current image features — takes one of a few discrete actions and receives a sparse episodic
//! reward (1 on success, 0 otherwise). Q-learning needs a finite state set, and the paper only says
//! that a quantizer is needed. This module provides the quantizers, the learners built on them and
//! the exploration policies.
//!
//! # Quantizers
//!
//! All quantizers are fitted on exploration data (rows of a [`faer::MatRef`], or a slice of rows via
//! the `fit_rows` constructors) and map an input vector to a state index in `0..n_states()`.
//!
//! - [`BinQuantizer`] (the baseline the paper implies): each of the leading `d` dimensions is cut
//!   into bins whose edges are quantiles of the exploration data, and the state is the cell of the
//!   product grid. Its state count grows as `bins^d`, and the grid is axis-aligned: when the
//!   features are correlated or redundant (image features such as a blob's centre, area and radius
//!   all encode the same distance; CVA states of several agents share the learner's own motion),
//!   most cells of the product are never visited, so the budget buys little resolution where the
//!   data actually lies.
//! - [`KMeansQuantizer`] (vector quantization): the data is standardised per dimension, `k`
//!   codewords are placed by k-means++ seeding (from an explicitly passed seeded generator) and
//!   refined by Lloyd iterations; the state is the nearest codeword. Codewords go where the data
//!   is, so a budget of `k` states buys about `k^(1/m)` cells per direction of the `m`-dimensional
//!   set the data actually occupies rather than `k^(1/d)` per input dimension, and every state is
//!   populated by construction. This is why it matches or beats the bins at the same state budget
//!   (pinned by `tests/rl_tasks.rs` on redundant features).
//! - [`TileCoder`] (for [`LinearTileQ`]): several grids over the standardised leading dimensions,
//!   each offset by a different fraction of a tile (asymmetric offsets), dense when the tiles fit
//!   the memory budget and hashed otherwise. A point activates one tile per grid; a linear Q over
//!   these binary features generalises between neighbouring inputs while keeping a fine
//!   resolution, which the hard cells of a tabular quantizer cannot do.
//!
//! # Learners
//!
//! [`Learner`] is the common interface the experiments drive: [`TabularQ`] (any [`Quantizer`] plus a
//! Q-table) and [`LinearTileQ`] (linear Q over tile features). Both run one-step Q-learning or
//! Watkins' Q(λ) with replacing eligibility traces (`lambda > 0` in [`QConfig`]; traces are cut
//! whenever [`Learner::act`] returns an exploratory action), with ε-greedy or Boltzmann exploration
//! on a linear schedule over episodes.
//!
//! Every input vector is checked (length and finiteness) on each call, and bad input comes back as
//! an [`Error`](crate::Error), never a panic. All randomness comes from a caller-supplied
//! [`rand_chacha::ChaCha8Rng`]: the same seed gives the same Q-values bit for bit.

mod config;
mod learner;
pub mod objects;
mod quantize;
mod tiles;
mod traces;

pub use config::{Exploration, QConfig, argmax_with_random_ties};
pub use learner::{Learner, LinearTileQ, TabularQ};
pub use objects::{
    FLAG_LOST, FLAG_PREDICTED, FLAG_SEEN, FlagKind, ObjectBinQuantizer, ObjectBinsConfig,
    ObjectKMeansConfig, ObjectQuantizer,
};
pub use quantize::{
    AnyQuantizer, BinConfig, BinQuantizer, KMeansConfig, KMeansQuantizer, MAX_STATES, Quantizer,
    QuantizerConfig, Standardizer,
};
pub use tiles::{TileCoder, TileConfig, TileGroups};

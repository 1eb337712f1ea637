//! The paper's pipeline, stage by stage, and the experiments built from it.
//!
//! 1. [`explore`]: the learner takes random actions (each held for a few steps) in its task and
//!    logs, at every step, its input u(t) and what its camera sees.
//! 2. [`identify_objects`]: one local predictive model per observed object (ball, goal, other
//!    robot) by CVA with the lag search and AIC, from the in-view segments of the log.
//! 3. [`StateBuilder`]: online, the learner turns each observation into the vector it learns on —
//!    the concatenated CVA states μ(t+1) of the objects (the [`StateKind::Cva`] method), or the
//!    current image features only (the paper's baseline, [`StateKind::Current`]) — plus one
//!    visibility flag per object. [`StateKind::Truth`] reads the world's true state instead
//!    ([`StateBuilder::push_with_truth`]): a reference no robot has.
//! 4. [`train`] and [`evaluate`]: Sarsa(λ) (or the paper's Q-learning) on the quantised vectors,
//!    then the greedy policy over many trials. The learner decides every
//!    [`LearnConfig::action_repeat`] camera frames (see [`Decisions`]).
//!
//! The paper's experiments (Tables 1–3, Fig. 5) are in [`tables`]; [`report`] runs them all and
//! writes the report. The per-object quantisers (codebooks and bins) are in `cvasoccer_core::rl::objects`.
//!
//! ## The input convention
//! The input logged with observation y(t) is the command executed during the step that produced
//! it, u(t) = a(t−1). The past p(t+1) = [u(t..t−l+1); y(t..t−l+1)] is then known when the learner
//! picks a(t), so the estimated state μ(t+1) can be the learner's state with no look-ahead, and D
//! carries the immediate effect of the last motion on the image.
//!
//! ## Out of view
//! Each object's block ends with a visibility flag. An object in view has flag 1. When it leaves
//! the view, its CVA estimator coasts for up to [`LearnConfig::coast_steps`] steps: the Kalman
//! predictor makes its time update without the measurement update ([`cvasoccer_core::model::StateEstimator::coast`]),
//! so a ball that rolled out of view keeps rolling in the state and the goal keeps its place
//! relative to the robot's turns; the flag is ½. After that the block is zeros with flag 0, and the estimator restarts when the
//! object comes back (from the zero state, the mean). With `coast_steps = 0` (the paper's reading)
//! the restart is immediate. The baseline's current features of an object out of view are zeros
//! with flag 0. [`LearnConfig::hold_steps`] instead holds the last seen block, for either state
//! kind (memory without a model, to tell what coasting owes to the model). Identification uses
//! only in-view segments.

pub mod cli;
mod config;
mod diagnostic;
mod explore;
mod identify;
mod learn;
pub mod plot;
pub mod report;
mod run;
mod state;
pub mod tables;

pub use config::*;
pub use diagnostic::*;
pub use explore::*;
pub use identify::*;
pub use learn::*;
pub use run::*;
pub use state::*;

pub use cvasoccer_core::rl::{FLAG_LOST, FLAG_PREDICTED, FLAG_SEEN};
pub(crate) use learn::{cancelled, greedy_action};
pub(crate) use run::{AGENTS_STREAM, FRESH_STREAM, PAIR_STREAM};

//! One learning run end to end (explore, identify, learn, evaluate) and its random streams.

use std::sync::atomic::AtomicBool;

use serde::{Deserialize, Serialize};

use crate::*;
use cvasoccer_sim::error::Result;
use cvasoccer_sim::task::{Task, TaskKind};

/// Seed streams of one run, kept apart so that exploration, training and evaluation never
/// share an episode start ([`episode_block`]).
pub(crate) const EXPLORE_STREAM: u64 = 1 << 40;
const TRAIN_STREAM: u64 = 2 << 40;
pub(crate) const EVAL_STREAM: u64 = 3 << 40;
const SELECT_STREAM: u64 = 4 << 40;
/// Streams of the tables' own explorations (the other robot's, the robot pair's).
pub(crate) const AGENTS_STREAM: u64 = 5 << 40;
pub(crate) const PAIR_STREAM: u64 = 6 << 40;
/// Fig. 5's fresh data.
pub(crate) const FRESH_STREAM: u64 = 7 << 40;

/// SplitMix64's output function: a bijection of `u64` that spreads nearby inputs far apart.
const fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The seed of the first episode of stream `stream` of run `seed`; episode i starts from this
/// plus i. Each (run, stream) pair's block of consecutive episode seeds starts at a pseudo-random
/// point of the 64-bit seed space, so that the blocks of different runs (seeds 1 and 2, say)
/// and of one run's streams do not share episodes: ten thousand blocks of a million episodes
/// meet with a probability below 10⁻⁵. (Blocks at `seed + i` from a common offset, as before,
/// shared all but one episode between consecutive seeds.)
#[must_use]
pub const fn episode_block(seed: u64, stream: u64) -> u64 {
    mix(mix(seed) ^ stream)
}

/// The seed of the first exploration episode of run `seed` (episode i starts from this + i).
#[must_use]
pub const fn exploration_seed(seed: u64) -> u64 {
    episode_block(seed, EXPLORE_STREAM)
}

/// The seed of the first evaluation episode of run `seed` (episode i starts from this + i).
#[must_use]
pub const fn evaluation_seed(seed: u64) -> u64 {
    episode_block(seed, EVAL_STREAM)
}

/// Result of one learning run (one task, one state kind, one seed).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunResult {
    /// The task.
    pub task: TaskKind,
    /// What the learner learned on.
    pub state: StateKind,
    /// The run's seed.
    pub seed: u64,
    /// Greedy success rate over the evaluation trials.
    pub success_rate: f64,
    /// How the evaluation trials ended.
    #[serde(default)]
    pub outcomes: Outcomes,
    /// Learning curve.
    pub train: TrainResult,
    /// Dimension of the learner's input vector.
    pub input_dim: usize,
    /// (object, lag, order, log|R̂|) of the models used (CVA runs).
    pub models: Vec<(Object, usize, usize, f64)>,
}

/// Explores and identifies the models of `task` for `seed` (shared by both state kinds).
pub fn explore_and_identify(
    config: &RunConfig,
    task: TaskKind,
    seed: u64,
) -> Result<(ExplorationLog, ObjectModels)> {
    let log = explore(&config.soccer, &config.task(task), &config.explore, exploration_seed(seed))?;
    let models = identify_objects(&log, Object::observed_in(task), &config.search)?;
    Ok((log, models))
}

/// A trained learner with what it needs to act: its state builder, its quantiser copy and the
/// task it trained in.
pub struct Trained {
    /// The learner after training.
    pub learner: Box<dyn cvasoccer_core::rl::Learner + Send>,
    /// Its state builder.
    pub builder: StateBuilder,
    /// The quantiser copy of a tabular learner holding its action until the state changes.
    pub key: Option<StateKey>,
    /// The learning curve.
    pub train: TrainResult,
    /// The task the learner trained in (evaluation goes on in it).
    pub env: Task,
}

impl Trained {
    /// The greedy policy over `learn.eval_trials` evaluation episodes of run `seed`, in the task it
    /// trained in, with the decision settings of `learn`.
    pub fn evaluate(
        &mut self,
        learn: &LearnConfig,
        seed: u64,
        cancel: Option<&AtomicBool>,
    ) -> Result<Outcomes> {
        let decisions = decisions(learn, self.key.as_deref());
        evaluate(
            &mut self.env,
            &mut self.builder,
            self.learner.as_mut(),
            &decisions,
            learn.eval_trials,
            learn.eval_epsilon,
            evaluation_seed(seed),
            cancel,
        )
    }
}

impl std::fmt::Debug for Trained {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Trained").field("input_dim", &self.builder.dim()).finish_non_exhaustive()
    }
}

/// The state builder a run of `state` on `task` learns with: its models, dimensions, coasting,
/// holding and measured frames as `config.learn` sets them for that state kind.
///
/// # Errors
/// As [`StateBuilder::measuring_at_decisions`].
pub fn run_builder(
    config: &RunConfig,
    task: TaskKind,
    state: StateKind,
    models: &ObjectModels,
) -> Result<StateBuilder> {
    let learn = config.learn.for_state(state);
    let builder = StateBuilder::new(state, task, models, learn.max_state_dims, learn.coast_steps)
        .coasting(learn.coast_steps)
        .viewing_truth(learn.truth_view)
        .with_object_dims(learn.state_dims);
    let builder = if learn.hold_steps > 0 { builder.holding(learn.hold_steps) } else { builder };
    // Holding until the state changes looks at every frame after the first `action_repeat`
    // of a hold, each a possible decision: those runs measure every frame.
    match learn.estimator_frames {
        EstimatorFrames::Decisions if !learn.hold_until_state_changes => {
            builder.measuring_at_decisions(learn.action_repeat)
        }
        _ => Ok(builder),
    }
}

/// Trains a learner of `state` on `task` from an existing exploration log and models.
pub fn train_learner(
    config: &RunConfig,
    task: TaskKind,
    state: StateKind,
    seed: u64,
    log: &ExplorationLog,
    models: &ObjectModels,
    cancel: Option<&AtomicBool>,
) -> Result<Trained> {
    let learn = &config.learn.for_state(state);
    let mut builder = run_builder(config, task, state, models)?;
    let rows = builder.replay(log)?;
    let (mut learner, key) = fit_learner(learn, task, &rows, &builder.blocks(), seed)?;
    let decisions = decisions(&config.learn, key.as_deref());
    let mut env = Task::new(config.soccer.clone(), config.task(task), seed)?;
    let selection = config.learn.selection(episode_block(seed, SELECT_STREAM));
    let train = train(
        &mut env,
        &mut builder,
        learner.as_mut(),
        &decisions,
        config.learn.episodes,
        config.learn.curve_points,
        episode_block(seed, TRAIN_STREAM),
        selection.as_ref(),
        cancel,
    )?;
    Ok(Trained { learner, builder, key, train, env })
}

/// The decision settings of `learn`, with `key` the quantiser of a tabular learner.
#[must_use]
pub fn decisions<'a>(
    learn: &LearnConfig,
    key: Option<&'a (dyn cvasoccer_core::rl::Quantizer + Send + Sync)>,
) -> Decisions<'a> {
    Decisions {
        repeat: learn.action_repeat,
        max_hold: learn.max_hold,
        key: if learn.hold_until_state_changes { key } else { None },
    }
}

/// One learning run on an existing exploration log and models.
pub fn learn_with(
    config: &RunConfig,
    task: TaskKind,
    state: StateKind,
    seed: u64,
    log: &ExplorationLog,
    models: &ObjectModels,
    cancel: Option<&AtomicBool>,
) -> Result<RunResult> {
    let mut trained = train_learner(config, task, state, seed, log, models, cancel)?;
    let outcomes = trained.evaluate(&config.learn, seed, cancel)?;
    let success_rate = outcomes.success_rate();
    let models = if state.uses_models() {
        models
            .models
            .iter()
            .map(|(o, id)| (*o, id.model.lag(), id.model.order(), id.model.log_det_r()))
            .collect()
    } else {
        Vec::new()
    };
    Ok(RunResult {
        task,
        state,
        seed,
        success_rate,
        outcomes,
        input_dim: trained.builder.dim(),
        train: trained.train,
        models,
    })
}

/// The whole pipeline for one task, state kind and seed.
pub fn run(
    config: &RunConfig,
    task: TaskKind,
    state: StateKind,
    seed: u64,
    cancel: Option<&AtomicBool>,
) -> Result<RunResult> {
    config.validate()?;
    let (log, models) = explore_and_identify(config, task, seed)?;
    learn_with(config, task, state, seed, &log, &models, cancel)
}

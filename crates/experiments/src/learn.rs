//! Stage 4: the learner, the episode loop, training with policy selection, and greedy evaluation.

use std::sync::atomic::{AtomicBool, Ordering};

use cvasoccer_core::rl::{
    BinQuantizer, KMeansQuantizer, Learner, LinearTileQ, Quantizer, TabularQ, TileCoder,
    argmax_with_random_ties,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::*;
use cvasoccer_sim::error::{Error, Result};
use cvasoccer_sim::robot::Action;
use cvasoccer_sim::task::{Outcome, Task, TaskKind};

/// Builds the learner chosen by `config` on the fitting `rows`, whose per-object blocks are
/// `blocks` (see [`StateBuilder::blocks`]).
pub fn make_learner(
    config: &LearnConfig,
    task: TaskKind,
    rows: &[Vec<f64>],
    blocks: &[(usize, usize)],
    seed: u64,
) -> Result<Box<dyn Learner + Send>> {
    Ok(fit_learner(config, task, rows, blocks, seed)?.0)
}

/// A copy of a tabular learner's quantizer, to see when the discrete state changes.
pub type StateKey = Box<dyn Quantizer + Send + Sync>;

/// As [`make_learner`], also returning a copy of the quantizer of a tabular learner.
pub fn fit_learner(
    config: &LearnConfig,
    task: TaskKind,
    rows: &[Vec<f64>],
    blocks: &[(usize, usize)],
    seed: u64,
) -> Result<(Box<dyn Learner + Send>, Option<StateKey>)> {
    let n = Action::COUNT;
    let q = config.q.clone();
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x4B4D);
    Ok(match config.quantizer.for_task(task) {
        QuantizerKind::Bins(c) => {
            let qz = BinQuantizer::fit_rows(c, rows)?;
            (Box::new(TabularQ::new(qz.clone(), n, q)?), Some(Box::new(qz)))
        }
        QuantizerKind::KMeans(c) => {
            let qz = KMeansQuantizer::fit_rows(c, rows, &mut rng)?;
            (Box::new(TabularQ::new(qz.clone(), n, q)?), Some(Box::new(qz)))
        }
        QuantizerKind::Tiles(c) => {
            (Box::new(LinearTileQ::new(TileCoder::fit_blocks(c, rows, blocks)?, n, q)?), None)
        }
        QuantizerKind::PerObject(c) => {
            let qz = cvasoccer_core::rl::objects::ObjectQuantizer::fit(c, blocks, rows, &mut rng)?;
            (Box::new(TabularQ::new(qz.clone(), n, q)?), Some(Box::new(qz)))
        }
        QuantizerKind::ObjectBins(c) => {
            let qz = cvasoccer_core::rl::objects::ObjectBinQuantizer::fit(c, blocks, rows)?;
            (Box::new(TabularQ::new(qz.clone(), n, q)?), Some(Box::new(qz)))
        }
        QuantizerKind::ByTask { .. } => {
            return Err(Error::InvalidConfig {
                field: "learn.quantizer",
                reason: "for_task resolves every per-task scheme; none should remain".into(),
            });
        }
    })
}

/// When the learner decides.
#[derive(Clone, Copy)]
pub struct Decisions<'a> {
    /// Each action is held at least this many steps (≥ 1).
    pub repeat: u32,
    /// With a key: hold on until the discrete state changes, at most this many steps.
    pub max_hold: u32,
    /// The learner's quantizer (`None`: decide every `repeat` steps).
    pub key: Option<&'a (dyn Quantizer + Send + Sync)>,
}

impl std::fmt::Debug for Decisions<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Decisions")
            .field("repeat", &self.repeat)
            .field("max_hold", &self.max_hold)
            .field("key", &self.key.map(|k| k.n_states()))
            .finish()
    }
}

impl Decisions<'_> {
    /// A decision every `repeat` steps.
    #[must_use]
    pub fn every(repeat: u32) -> Self {
        Self { repeat, max_hold: repeat, key: None }
    }
}

pub(crate) fn cancelled(cancel: Option<&AtomicBool>) -> Result<()> {
    if cancel.is_some_and(|c| c.load(Ordering::Relaxed)) { Err(Error::Cancelled) } else { Ok(()) }
}

/// The greedy action with ties broken uniformly by `rng`, as the exploring policy breaks them
/// during training. (Breaking them by the lowest index instead sends every state the learner has
/// not told apart — unvisited cells all hold the initial value — to `Stop`, a policy it was never
/// trained on.)
pub(crate) fn greedy_action(
    learner: &dyn Learner,
    x: &[f64],
    rng: &mut ChaCha8Rng,
) -> Result<usize> {
    let q = learner.q_values(x)?;
    let best = q.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    Ok(argmax_with_random_ties(&q, best, rng))
}

/// Runs one episode; learns when `learn` is set (exploring actions), else acts greedily. The
/// learner decides as `decisions` says; the reward of the held steps is summed. Returns how the
/// episode ended and whether the learner touched the ball.
fn episode(
    env: &mut Task,
    builder: &mut StateBuilder,
    learner: &mut dyn Learner,
    rng: &mut ChaCha8Rng,
    learn: bool,
    decisions: &Decisions<'_>,
    eval_epsilon: f64,
    x: &mut Vec<f64>,
) -> Result<(Outcome, bool)> {
    builder.reset();
    let me = env.learner();
    let mut touched = false;
    x.clear();
    x.extend_from_slice(builder.push_with_truth(
        &[0.0, 0.0],
        env.features(),
        &env.true_state(me),
    )?);
    let repeat = decisions.repeat.max(1);
    let max_hold = decisions.max_hold.max(repeat);
    let looks = builder.looks();
    // Sarsa picks the next decision's action before its update (`Learner::learn_step`).
    let mut chosen: Option<usize> = None;
    loop {
        let a = if let Some(a) = chosen.take() {
            a
        } else if learn {
            learner.act(x, rng)?
        } else if eval_epsilon > 0.0 && rng.random_bool(eval_epsilon.min(1.0)) {
            rng.random_range(0..Action::COUNT)
        } else {
            greedy_action(learner, x, rng)?
        };
        let action = Action::from_index(a).unwrap_or(Action::Stop);
        let start = match decisions.key {
            Some(k) => Some(k.quantize(x)?),
            None => None,
        };
        let mut reward = 0.0;
        let mut outcome = None;
        for held in 1..=max_hold {
            // The vector is used at the end of the hold, and after `repeat` steps with a key
            // (whether the state changed); a builder without memory needs no other step.
            let used = held >= repeat;
            let t = env.step_unseen(action)?;
            touched |= t.events.ball_touched[me];
            reward += t.reward;
            let measure = builder.measures(used || t.outcome.is_some());
            if looks == Looks::EveryStep || (measure && looks != Looks::Never) {
                env.look()?;
            }
            if !measure {
                builder.skip(&action.input())?;
                continue;
            }
            let now =
                builder.push_with_truth(&action.input(), env.features(), &env.true_state(me))?;
            if t.outcome.is_some() {
                outcome = t.outcome;
                break;
            }
            if held >= repeat {
                match (decisions.key, start) {
                    (Some(k), Some(s)) if k.quantize(now)? == s => {}
                    _ => break,
                }
            }
        }
        let next = builder.last();
        if learn {
            // A timeout is not a terminal state: it bootstraps on `next`.
            let terminal = outcome.is_some_and(|o| o != Outcome::Timeout);
            let b = learner.learn_step(x, a, reward, (!terminal).then_some(next), rng)?;
            chosen = b.filter(|_| outcome.is_none());
        }
        if let Some(outcome) = outcome {
            if learn {
                learner.end_episode();
            }
            return Ok((outcome, touched));
        }
        x.clear();
        x.extend_from_slice(next);
    }
}

/// Training result: the learning curve.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct TrainResult {
    /// (episodes done, success rate over the last block of episodes).
    pub curve: Vec<(usize, f64)>,
    /// Training episodes run.
    pub episodes: usize,
    /// Environment steps taken.
    pub steps: u64,
    /// Policy selection: (episodes done, greedy success rate on the validation episodes) at
    /// each check; empty without selection.
    pub checks: Vec<(usize, f64)>,
    /// The training episode count whose values the learner holds at the end: `episodes`
    /// without selection, else the best check (the later one on a tie).
    pub kept: usize,
}

/// Policy selection during [`train`]: see [`LearnConfig::select_every`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Selection {
    /// Episodes between checks (> 0).
    pub every: usize,
    /// First check after this many episodes.
    pub from: usize,
    /// Validation episodes per check.
    pub trials: usize,
    /// First seed of the validation episodes.
    pub seed: u64,
    /// Evaluation ε (see [`LearnConfig::eval_epsilon`]).
    pub epsilon: f64,
}

impl Selection {
    /// True if a training of `episodes` episodes has a check before its end, hence a choice.
    #[must_use]
    pub fn chooses_in(&self, episodes: usize) -> bool {
        self.from < episodes
    }

    fn checks_after(&self, done: usize, episodes: usize) -> bool {
        done == episodes
            || (done >= self.from && (done - self.from).is_multiple_of(self.every.max(1)))
    }
}

/// Trains `learner` on `task` for `episodes` episodes (episode `e` starts from seed
/// `seed + e`). With `select`, the learner ends holding the values of its best check; a
/// selection whose first check would come at or after the end has nothing to choose from and
/// is skipped.
pub fn train(
    env: &mut Task,
    builder: &mut StateBuilder,
    learner: &mut dyn Learner,
    decisions: &Decisions<'_>,
    episodes: usize,
    curve_points: usize,
    seed: u64,
    select: Option<&Selection>,
    cancel: Option<&AtomicBool>,
) -> Result<TrainResult> {
    let select = select.filter(|s| s.chooses_in(episodes));
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x7EA1);
    let block = (episodes / curve_points.max(1)).max(1);
    let (mut wins, mut curve, mut steps) = (0usize, Vec::new(), 0u64);
    let mut checks = Vec::new();
    // (score, episodes done, values) of the best check so far.
    let mut best: Option<(f64, usize, Vec<f64>)> = None;
    let mut x = Vec::with_capacity(builder.dim());
    for e in 0..episodes {
        if e % 64 == 0 {
            cancelled(cancel)?;
        }
        env.reset(seed.wrapping_add(e as u64))?;
        let (outcome, _) = episode(env, builder, learner, &mut rng, true, decisions, 0.0, &mut x)?;
        steps += u64::from(env.steps());
        wins += usize::from(outcome == Outcome::Success);
        if (e + 1) % block == 0 || e + 1 == episodes {
            let n = (e % block) + 1;
            curve.push((e + 1, wins as f64 / n as f64));
            wins = 0;
        }
        if let Some(sel) = select.filter(|s| s.checks_after(e + 1, episodes)) {
            let score = evaluate(
                env,
                builder,
                learner,
                decisions,
                sel.trials,
                sel.epsilon,
                sel.seed,
                cancel,
            )?
            .success_rate();
            checks.push((e + 1, score));
            if best.as_ref().is_none_or(|b| score >= b.0) {
                best = Some((score, e + 1, learner.values().to_vec()));
            }
        }
    }
    let kept = match best {
        Some((_, at, values)) => {
            if at != episodes {
                learner.set_values(&values)?;
            }
            at
        }
        None => episodes,
    };
    Ok(TrainResult { curve, episodes, steps, checks, kept })
}

/// How the evaluation episodes ended. Failures are split by whether the learner touched the
/// ball (in shooting: reached it; in passing: kicked it) and by how the episode ended.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Outcomes {
    /// Goals (shooting) or passes received (passing).
    pub success: usize,
    /// The learner touched the ball, then the ball left play.
    pub touched_out_of_play: usize,
    /// The learner touched the ball, then the step limit was reached.
    pub touched_timeout: usize,
    /// The ball left play without the learner touching it.
    pub untouched_out_of_play: usize,
    /// The step limit was reached without the learner touching the ball.
    pub untouched_timeout: usize,
}

impl Outcomes {
    /// Counts one episode.
    pub fn record(&mut self, outcome: Outcome, touched: bool) {
        let slot = match (outcome, touched) {
            (Outcome::Success, _) => &mut self.success,
            (Outcome::OutOfPlay, true) => &mut self.touched_out_of_play,
            (Outcome::Timeout, true) => &mut self.touched_timeout,
            (Outcome::OutOfPlay, false) => &mut self.untouched_out_of_play,
            (Outcome::Timeout, false) => &mut self.untouched_timeout,
        };
        *slot += 1;
    }

    /// Adds the counts of `other`.
    pub fn add(&mut self, other: &Self) {
        self.success += other.success;
        self.touched_out_of_play += other.touched_out_of_play;
        self.touched_timeout += other.touched_timeout;
        self.untouched_out_of_play += other.untouched_out_of_play;
        self.untouched_timeout += other.untouched_timeout;
    }

    /// Episodes counted.
    #[must_use]
    pub fn trials(&self) -> usize {
        self.success
            + self.touched_out_of_play
            + self.touched_timeout
            + self.untouched_out_of_play
            + self.untouched_timeout
    }

    /// Successes over episodes (0 when none were counted).
    #[must_use]
    pub fn success_rate(&self) -> f64 {
        self.success as f64 / self.trials().max(1) as f64
    }

    /// (name, fraction of the episodes) of every outcome, success first.
    #[must_use]
    pub fn fractions(&self) -> [(&'static str, f64); 5] {
        let n = self.trials().max(1) as f64;
        [
            ("success", self.success as f64 / n),
            ("touched, then out of play", self.touched_out_of_play as f64 / n),
            ("touched, then timeout", self.touched_timeout as f64 / n),
            ("untouched, out of play", self.untouched_out_of_play as f64 / n),
            ("untouched, timeout", self.untouched_timeout as f64 / n),
        ]
    }
}

/// How the greedy policy's `trials` episodes (seeds `seed + i`) ended.
pub fn evaluate(
    env: &mut Task,
    builder: &mut StateBuilder,
    learner: &mut dyn Learner,
    decisions: &Decisions<'_>,
    trials: usize,
    eval_epsilon: f64,
    seed: u64,
    cancel: Option<&AtomicBool>,
) -> Result<Outcomes> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut outcomes = Outcomes::default();
    let mut x = Vec::with_capacity(builder.dim());
    for i in 0..trials {
        if i % 64 == 0 {
            cancelled(cancel)?;
        }
        env.reset(seed.wrapping_add(i as u64))?;
        let (outcome, touched) =
            episode(env, builder, learner, &mut rng, false, decisions, eval_epsilon, &mut x)?;
        outcomes.record(outcome, touched);
    }
    Ok(outcomes)
}

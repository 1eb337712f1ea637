//! Learning settings and the exploration policies.

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// How [`Learner::act`](super::Learner::act) explores.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Exploration {
    /// With probability ε a uniformly random action, otherwise a greedy one.
    #[default]
    EpsilonGreedy,
    /// Softmax over the action values with temperature τ: `P(a) ∝ exp((Q(a) − max Q) / τ)`.
    Boltzmann,
}

/// Settings of Q-learning and its exploration. Schedules are linear in the number of finished
/// episodes: `value(e) = start + (end − start) · min(e / decay_episodes, 1)` (`end` at once if
/// `decay_episodes == 0`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct QConfig {
    /// Learning rate α in (0, 1] at episode 0. For [`LinearTileQ`](super::LinearTileQ) it is
    /// divided by the number of tilings.
    pub alpha: f64,
    /// Learning rate after `alpha_decay_episodes` (`None`: α stays constant). A falling α lets
    /// the values settle: with states that alias several situations, a constant α keeps them
    /// moving as the policy changes, and the greedy policy with them.
    pub alpha_end: Option<f64>,
    /// Episodes over which α goes from `alpha` to `alpha_end`.
    pub alpha_decay_episodes: usize,
    /// Discount factor γ in [0, 1].
    pub gamma: f64,
    /// Trace decay λ in [0, 1] of Q(λ) (Watkins' or Peng's, see `cut_traces`); 0 is one-step
    /// Q-learning.
    pub lambda: f64,
    /// Initial action value (a value above the reachable returns is optimistic and drives
    /// exploration of unvisited states).
    pub initial_q: f64,
    /// Exploration policy.
    pub exploration: Exploration,
    /// ε at episode 0, in [0, 1].
    pub epsilon_start: f64,
    /// ε after `epsilon_decay_episodes`, in [0, 1].
    pub epsilon_end: f64,
    /// Episodes over which ε goes from start to end.
    pub epsilon_decay_episodes: usize,
    /// Boltzmann temperature at episode 0 (> 0).
    pub temperature_start: f64,
    /// Boltzmann temperature after `temperature_decay_episodes` (> 0).
    pub temperature_end: f64,
    /// Episodes over which the temperature goes from start to end.
    pub temperature_decay_episodes: usize,
    /// Break ties among greedy actions in [`Learner::act`](super::Learner::act) uniformly with the
    /// caller's generator (`true`) or by the lowest index (`false`).
    /// [`Learner::greedy`](super::Learner::greedy) always takes the lowest index.
    pub random_ties: bool,
    /// Eligibility traces below this are dropped (in [0, 1); only used when `lambda > 0`).
    pub trace_threshold: f64,
    /// Cut the eligibility traces after an exploratory action (Watkins' Q(λ), `true`), or keep
    /// them (Peng's "naive" Q(λ), `false`). Keeping them lets a reward reach back over the
    /// exploratory steps of a long episode; with states that alias several situations (a
    /// memoryless policy on partial observations) the longer traces make the learning far more
    /// stable (Loch and Singh, ICML 1998).
    pub cut_traces: bool,
    /// Bootstrap on the value of the action the learner takes next, Sarsa(λ) (`true`), instead
    /// of the best action's, Q-learning (`false`, the paper's). Sarsa learns the values of the
    /// policy it follows, which on aliased states is what Loch and Singh found to reach good
    /// memoryless policies; its traces are never cut (`cut_traces` is ignored). The caller
    /// picks the next action first and passes it to
    /// [`Learner::update_sarsa`](super::Learner::update_sarsa).
    pub sarsa: bool,
}

impl Default for QConfig {
    fn default() -> Self {
        Self {
            alpha: 0.1,
            alpha_end: None,
            alpha_decay_episodes: 0,
            gamma: 0.95,
            lambda: 0.0,
            initial_q: 0.0,
            exploration: Exploration::EpsilonGreedy,
            epsilon_start: 0.3,
            epsilon_end: 0.05,
            epsilon_decay_episodes: 500,
            temperature_start: 1.0,
            temperature_end: 0.02,
            temperature_decay_episodes: 500,
            random_ties: true,
            trace_threshold: 1e-4,
            cut_traces: true,
            sarsa: false,
        }
    }
}

fn in_range(name: &'static str, v: f64, lo: f64, hi: f64, lo_open: bool) -> Result<()> {
    let ok = v.is_finite() && (if lo_open { v > lo } else { v >= lo }) && v <= hi;
    if ok {
        Ok(())
    } else {
        let open = if lo_open { "(" } else { "[" };
        Err(Error::InvalidParameter {
            name,
            reason: format!("must be in {open}{lo}, {hi}], got {v}"),
        })
    }
}

impl QConfig {
    /// Checks every field.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the first field out of range.
    pub fn validate(&self) -> Result<()> {
        in_range("alpha", self.alpha, 0.0, 1.0, true)?;
        if let Some(end) = self.alpha_end {
            in_range("alpha_end", end, 0.0, 1.0, true)?;
        }
        in_range("gamma", self.gamma, 0.0, 1.0, false)?;
        in_range("lambda", self.lambda, 0.0, 1.0, false)?;
        if !self.initial_q.is_finite() {
            return Err(Error::InvalidParameter {
                name: "initial_q",
                reason: format!("must be finite, got {}", self.initial_q),
            });
        }
        in_range("epsilon_start", self.epsilon_start, 0.0, 1.0, false)?;
        in_range("epsilon_end", self.epsilon_end, 0.0, 1.0, false)?;
        in_range("temperature_start", self.temperature_start, 0.0, f64::MAX, true)?;
        in_range("temperature_end", self.temperature_end, 0.0, f64::MAX, true)?;
        in_range("trace_threshold", self.trace_threshold, 0.0, 1.0, false)?;
        if self.trace_threshold >= 1.0 {
            return Err(Error::InvalidParameter {
                name: "trace_threshold",
                reason: "must be below 1".into(),
            });
        }
        Ok(())
    }

    /// True if an exploratory action cuts the eligibility traces: Watkins' Q(λ) (`cut_traces`,
    /// and not Sarsa, whose traces are never cut).
    pub fn cuts_traces(&self) -> bool {
        self.cut_traces && !self.sarsa
    }

    /// Learning rate after `episode` finished episodes.
    pub fn alpha(&self, episode: usize) -> f64 {
        match self.alpha_end {
            Some(end) => schedule(self.alpha, end, self.alpha_decay_episodes, episode),
            None => self.alpha,
        }
    }

    /// ε after `episode` finished episodes.
    pub fn epsilon(&self, episode: usize) -> f64 {
        schedule(self.epsilon_start, self.epsilon_end, self.epsilon_decay_episodes, episode)
    }

    /// Boltzmann temperature after `episode` finished episodes.
    pub fn temperature(&self, episode: usize) -> f64 {
        schedule(
            self.temperature_start,
            self.temperature_end,
            self.temperature_decay_episodes,
            episode,
        )
    }

    /// Chooses an action from the action values `q`; returns it and whether it is greedy (has the
    /// maximal value). `q` must be non-empty.
    pub(crate) fn select(&self, q: &[f64], episode: usize, rng: &mut ChaCha8Rng) -> (usize, bool) {
        let max = q.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let a = match self.exploration {
            Exploration::EpsilonGreedy => {
                let eps = self.epsilon(episode);
                if eps > 0.0 && rng.random::<f64>() < eps {
                    rng.random_range(0..q.len())
                } else {
                    self.exploit(q, max, rng)
                }
            }
            Exploration::Boltzmann => {
                let tau = self.temperature(episode);
                let total: f64 = q.iter().map(|&v| ((v - max) / tau).exp()).sum();
                let target = rng.random::<f64>() * total;
                let mut acc = 0.0;
                let mut chosen = None;
                for (a, &v) in q.iter().enumerate() {
                    acc += ((v - max) / tau).exp();
                    if acc > target {
                        chosen = Some(a);
                        break;
                    }
                }
                // Rounding can leave `acc` a hair below `target`: fall back to a greedy action.
                chosen.unwrap_or_else(|| greedy_index(q))
            }
        };
        (a, q[a] == max)
    }

    fn exploit(&self, q: &[f64], max: f64, rng: &mut ChaCha8Rng) -> usize {
        if self.random_ties { argmax_with_random_ties(q, max, rng) } else { greedy_index(q) }
    }
}

/// An index of a maximal entry of `q` (whose maximum is `max`), uniformly among ties; draws from
/// `rng` only when there is a tie. This is how [`Learner::act`](super::Learner::act) breaks ties
/// with [`QConfig::random_ties`]; a greedy evaluation that should behave like the trained policy
/// can use it on [`Learner::q_values`](super::Learner::q_values).
pub fn argmax_with_random_ties(q: &[f64], max: f64, rng: &mut ChaCha8Rng) -> usize {
    let ties = q.iter().filter(|&&v| v == max).count();
    if ties <= 1 {
        return greedy_index(q);
    }
    let pick = rng.random_range(0..ties);
    q.iter().enumerate().filter(|&(_, &v)| v == max).nth(pick).map_or(0, |(a, _)| a)
}

fn schedule(start: f64, end: f64, decay: usize, episode: usize) -> f64 {
    if decay == 0 {
        return end;
    }
    let f = (episode as f64 / decay as f64).min(1.0);
    start + (end - start) * f
}

/// The first index of the largest value (`q` non-empty).
pub(crate) fn greedy_index(q: &[f64]) -> usize {
    let mut best = 0;
    for (a, &v) in q.iter().enumerate() {
        if v > q[best] {
            best = a;
        }
    }
    best
}

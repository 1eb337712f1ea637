//! The learners: tabular Q-learning over a quantizer, and linear Q over tile features.

use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::config::{QConfig, greedy_index};
use super::quantize::{MAX_STATES, Quantizer};
use super::tiles::TileCoder;
use super::traces::Traces;
use crate::error::{Error, Result};

/// The largest weight table (entries, i.e. states or features times actions) a learner allocates.
const MAX_TABLE: usize = 1 << 26;

/// The interface the experiments drive. Every method that takes an input vector checks its length
/// and finiteness and returns an error for bad input; an action index out of range or a
/// non-finite reward is an error too.
///
/// One episode is: `act` on the current input, apply the action, `update` with the reward and the
/// next input (`None` when the episode ended in a terminal state), repeat, then `end_episode`.
/// With `lambda > 0` the eligibility traces are cut whenever `act` returns a non-greedy action
/// (Watkins' Q(λ)), so `update` should be called with the action `act` returned.
pub trait Learner {
    /// Number of discrete actions.
    fn n_actions(&self) -> usize;
    /// Length of the input vectors accepted.
    fn input_dim(&self) -> usize;
    /// Number of finished episodes (drives the exploration schedules).
    fn episode(&self) -> usize;
    /// The exploring action for `x` under the configured policy and schedule.
    ///
    /// # Errors
    /// [`Error::DimensionMismatch`] or [`Error::NonFinite`] for a bad input.
    fn act(&mut self, x: &[f64], rng: &mut ChaCha8Rng) -> Result<usize>;
    /// The greedy action for `x` (ties go to the lowest index).
    ///
    /// # Errors
    /// As [`Learner::act`].
    fn greedy(&self, x: &[f64]) -> Result<usize>;
    /// The action values of `x`, one per action.
    ///
    /// # Errors
    /// As [`Learner::act`].
    fn q_values(&self, x: &[f64]) -> Result<Vec<f64>>;
    /// One Q-learning step for the transition `x --a--> next` with reward `r`; `next = None`
    /// means `x, a` ended the episode in a terminal state (no bootstrap).
    ///
    /// # Errors
    /// As [`Learner::act`] for `x` or `next`; [`Error::InvalidParameter`] for `a` out of range or
    /// a non-finite `r`.
    fn update(&mut self, x: &[f64], a: usize, r: f64, next: Option<&[f64]>) -> Result<()> {
        self.td_update(x, a, r, next.map(|xn| (xn, None)))
    }
    /// One Sarsa step for `x --a--> next`: as [`Learner::update`], bootstrapping on the value
    /// of the action `b` the learner takes in `next = Some((x', b))` rather than on the best
    /// one.
    ///
    /// # Errors
    /// As [`Learner::update`]; [`Error::InvalidParameter`] for `b` out of range.
    fn update_sarsa(
        &mut self,
        x: &[f64],
        a: usize,
        r: f64,
        next: Option<(&[f64], usize)>,
    ) -> Result<()> {
        self.td_update(x, a, r, next.map(|(xn, b)| (xn, Some(b))))
    }
    /// One learning step after `x --a--> next` with reward `r`, on- or off-policy as the
    /// settings say ([`QConfig::sarsa`]): Sarsa first picks the action `b` it will take in
    /// `next` (with [`Learner::act`]) and bootstraps on it, Q-learning bootstraps on the best
    /// action. `next = None` for a terminal transition. Returns `b` (Sarsa, not terminal):
    /// the action to take next, or `None`.
    ///
    /// # Errors
    /// As [`Learner::update_sarsa`].
    fn learn_step(
        &mut self,
        x: &[f64],
        a: usize,
        r: f64,
        next: Option<&[f64]>,
        rng: &mut ChaCha8Rng,
    ) -> Result<Option<usize>> {
        if self.q_config().sarsa {
            let b = match next {
                Some(xn) => Some(self.act(xn, rng)?),
                None => None,
            };
            self.update_sarsa(x, a, r, next.zip(b))?;
            Ok(b)
        } else {
            self.update(x, a, r, next)?;
            Ok(None)
        }
    }
    /// The TD step behind [`Learner::update`] and [`Learner::update_sarsa`]: `next` is
    /// `Some((x', None))` to bootstrap on the best action of `x'`, `Some((x', Some(b)))` on
    /// action `b`, `None` for a terminal transition.
    ///
    /// # Errors
    /// As [`Learner::update_sarsa`].
    fn td_update(
        &mut self,
        x: &[f64],
        a: usize,
        r: f64,
        next: Option<(&[f64], Option<usize>)>,
    ) -> Result<()>;
    /// The settings.
    fn q_config(&self) -> &QConfig;
    /// Ends the episode: drops the eligibility traces and advances the schedules.
    fn end_episode(&mut self);
    /// The learned values the greedy policy reads (the Q-table, or the linear weights): with
    /// [`Learner::set_values`], a snapshot of the policy to return to.
    fn values(&self) -> &[f64];
    /// Puts back values taken with [`Learner::values`] and drops the eligibility traces; the
    /// visit counts and the episode count (the schedules) stay as they are.
    ///
    /// # Errors
    /// [`Error::DimensionMismatch`] for a length other than that of [`Learner::values`],
    /// [`Error::NonFinite`] for a non-finite value.
    fn set_values(&mut self, values: &[f64]) -> Result<()>;
}

/// Checks `new` against the current `values` and copies it over them.
fn replace_values(values: &mut [f64], new: &[f64], what: &'static str) -> Result<()> {
    if new.len() != values.len() {
        return Err(Error::DimensionMismatch { what, expected: values.len(), got: new.len() });
    }
    if let Some((i, &v)) = new.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(Error::NonFinite { what, segment: 0, row: i, col: 0, value: v });
    }
    values.copy_from_slice(new);
    Ok(())
}

/// Checks the action `a`, the reward `r` and the next action of a TD step.
fn check_step<T>(
    a: usize,
    r: f64,
    next: Option<(T, Option<usize>)>,
    n_actions: usize,
) -> Result<()> {
    if a >= n_actions {
        return Err(Error::InvalidParameter {
            name: "action",
            reason: format!("must be below {n_actions}, got {a}"),
        });
    }
    if !r.is_finite() {
        return Err(Error::InvalidParameter {
            name: "reward",
            reason: format!("must be finite, got {r}"),
        });
    }
    match next {
        Some((_, Some(b))) if b >= n_actions => Err(Error::InvalidParameter {
            name: "next action",
            reason: format!("must be below {n_actions}, got {b}"),
        }),
        _ => Ok(()),
    }
}

/// The behaviour policy's action for the action values `q`; an exploratory choice cuts `traces`
/// when the learner is Watkins' Q(λ) ([`QConfig::cuts_traces`]).
fn behave(
    config: &QConfig,
    q: &[f64],
    episode: usize,
    traces: &mut Traces,
    rng: &mut ChaCha8Rng,
) -> usize {
    let (a, greedy) = config.select(q, episode, rng);
    if !greedy && config.cuts_traces() {
        traces.clear();
    }
    a
}

/// The TD(λ) step both learners share, on values linear in binary features: `active` are the
/// features of the visited input (a table has one, the state's row; tile coding one per
/// tiling), `values[f * na + b]` the weight of feature f for action b. Moves each active
/// feature's weight for action `a` by `step` (λ = 0), or, with traces, replaces the active
/// features' traces (1 for `a`, 0 for the other actions) and moves every traced weight by
/// `step` times its trace; a terminal transition ends the traces.
#[allow(clippy::too_many_arguments)]
fn td_step(
    values: &mut [f64],
    traces: &mut Traces,
    config: &QConfig,
    active: &[usize],
    na: usize,
    a: usize,
    step: f64,
    terminal: bool,
) {
    if config.lambda == 0.0 {
        for &f in active {
            values[f * na + a] += step;
        }
        return;
    }
    if traces.len() != values.len() {
        *traces = Traces::new(values.len());
    }
    for &f in active {
        for b in 0..na {
            if b != a {
                traces.zero(f * na + b);
            }
        }
        traces.set_one(f * na + a);
    }
    traces.apply_and_decay(values, step, config.gamma * config.lambda, config.trace_threshold);
    if terminal {
        traces.clear();
    }
}

/// The bootstrap value of a TD step from the action values `q` of the next input: action `b`'s
/// (Sarsa), or the best (Q-learning).
fn bootstrap(q: &[f64], b: Option<usize>) -> f64 {
    match b {
        Some(b) => q[b],
        None => q.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    }
}

fn table_len(rows: usize, n_actions: usize) -> Result<usize> {
    if n_actions == 0 {
        return Err(Error::InvalidParameter {
            name: "n_actions",
            reason: "must be at least 1".into(),
        });
    }
    rows.checked_mul(n_actions).filter(|&n| n <= MAX_TABLE).ok_or_else(|| Error::InvalidParameter {
        name: "n_actions",
        reason: format!("{rows} rows × {n_actions} actions exceeds the table limit of {MAX_TABLE}"),
    })
}

/// The last two inputs and what was computed from them (a state, or tile features): in the usual
/// act/update loop every input is then processed once.
#[derive(Debug, Clone)]
struct InputCache<T> {
    keys: [Vec<f64>; 2],
    values: [Option<T>; 2],
    next: usize,
}

impl<T> Default for InputCache<T> {
    fn default() -> Self {
        Self { keys: [Vec::new(), Vec::new()], values: [None, None], next: 0 }
    }
}

impl<T> InputCache<T> {
    /// The slot holding `x`, if any.
    fn find(&self, x: &[f64]) -> Option<usize> {
        (0..2).find(|&k| {
            let key = &self.keys[k];
            self.values[k].is_some()
                && key.len() == x.len()
                && key.iter().zip(x).all(|(a, b)| a.to_bits() == b.to_bits())
        })
    }

    fn get(&self, x: &[f64]) -> Option<&T> {
        self.find(x).and_then(|k| self.values[k].as_ref())
    }

    /// Stores `value` for `x` in the older slot and returns the slot.
    fn put(&mut self, x: &[f64], value: T) -> usize {
        let k = self.next;
        self.keys[k].clear();
        self.keys[k].extend_from_slice(x);
        self.values[k] = Some(value);
        self.next = 1 - k;
        k
    }
}

// ------------------------------------------------------------------------------------------------
// Tabular

/// Q-learning over the states of a [`Quantizer`]: a table of `n_states × n_actions` values.
///
/// Serialises with its quantizer, table, visit counts and episode count (not its traces, which
/// are empty between episodes); deserialising checks that the table fits the quantizer.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(try_from = "TabularParts<Qz>", bound(deserialize = "Qz: Quantizer + Deserialize<'de>"))]
pub struct TabularQ<Qz> {
    quantizer: Qz,
    config: QConfig,
    n_actions: usize,
    q: Vec<f64>,
    visits: Vec<u64>,
    episode: usize,
    #[serde(skip)]
    traces: Traces,
    #[serde(skip)]
    cache: InputCache<usize>,
}

#[derive(Deserialize)]
struct TabularParts<Qz> {
    quantizer: Qz,
    config: QConfig,
    n_actions: usize,
    q: Vec<f64>,
    visits: Vec<u64>,
    episode: usize,
}

impl<Qz: Quantizer> TryFrom<TabularParts<Qz>> for TabularQ<Qz> {
    type Error = Error;

    fn try_from(p: TabularParts<Qz>) -> Result<Self> {
        let mut t = Self::new(p.quantizer, p.n_actions, p.config)?;
        for (what, got) in [("Q-table", p.q.len()), ("visit table", p.visits.len())] {
            if got != t.q.len() {
                return Err(Error::DimensionMismatch { what, expected: t.q.len(), got });
            }
        }
        if let Some(&v) = p.q.iter().find(|v| !v.is_finite()) {
            return Err(Error::NonFinite { what: "Q-table", segment: 0, row: 0, col: 0, value: v });
        }
        t.q = p.q;
        t.visits = p.visits;
        t.episode = p.episode;
        Ok(t)
    }
}

impl<Qz: Quantizer> TabularQ<Qz> {
    /// A learner with every action value at `config.initial_q`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for an invalid `config`, `n_actions == 0`, or a table too large.
    pub fn new(quantizer: Qz, n_actions: usize, config: QConfig) -> Result<Self> {
        config.validate()?;
        let n_states = quantizer.n_states();
        if n_states == 0 || n_states > MAX_STATES {
            return Err(Error::InvalidParameter {
                name: "quantizer",
                reason: format!("state count must be in 1..={MAX_STATES}, got {n_states}"),
            });
        }
        let len = table_len(n_states, n_actions)?;
        Ok(Self {
            quantizer,
            n_actions,
            q: vec![config.initial_q; len],
            visits: vec![0; len],
            episode: 0,
            traces: Traces::default(),
            cache: InputCache::default(),
            config,
        })
    }

    /// The quantizer.
    pub fn quantizer(&self) -> &Qz {
        &self.quantizer
    }

    /// The settings.
    pub fn config(&self) -> &QConfig {
        &self.config
    }

    /// Number of states of the quantizer.
    pub fn n_states(&self) -> usize {
        self.quantizer.n_states()
    }

    /// The Q-table, `n_states × n_actions` row-major.
    pub fn table(&self) -> &[f64] {
        &self.q
    }

    /// How often each state-action pair was updated, `n_states × n_actions` row-major.
    pub fn visits(&self) -> &[u64] {
        &self.visits
    }

    /// The state of `x`.
    ///
    /// # Errors
    /// As [`Quantizer::quantize`].
    pub fn state(&self, x: &[f64]) -> Result<usize> {
        match self.cache.get(x) {
            Some(&s) => Ok(s),
            None => self.quantizer.quantize(x),
        }
    }

    fn state_cached(&mut self, x: &[f64]) -> Result<usize> {
        if let Some(&s) = self.cache.get(x) {
            return Ok(s);
        }
        let s = self.quantizer.quantize(x)?;
        self.cache.put(x, s);
        Ok(s)
    }

    /// The row of the Q-table for the state of `x`.
    ///
    /// # Errors
    /// As [`Quantizer::quantize`].
    pub fn q_row(&self, x: &[f64]) -> Result<&[f64]> {
        let s = self.state(x)?;
        Ok(self.row(s))
    }

    fn row(&self, s: usize) -> &[f64] {
        &self.q[s * self.n_actions..(s + 1) * self.n_actions]
    }
}

impl<Qz: Quantizer> Learner for TabularQ<Qz> {
    fn n_actions(&self) -> usize {
        self.n_actions
    }

    fn input_dim(&self) -> usize {
        self.quantizer.input_dim()
    }

    fn episode(&self) -> usize {
        self.episode
    }

    fn act(&mut self, x: &[f64], rng: &mut ChaCha8Rng) -> Result<usize> {
        let s = self.state_cached(x)?;
        let row = &self.q[s * self.n_actions..(s + 1) * self.n_actions];
        Ok(behave(&self.config, row, self.episode, &mut self.traces, rng))
    }

    fn greedy(&self, x: &[f64]) -> Result<usize> {
        Ok(greedy_index(self.q_row(x)?))
    }

    fn q_values(&self, x: &[f64]) -> Result<Vec<f64>> {
        Ok(self.q_row(x)?.to_vec())
    }

    fn td_update(
        &mut self,
        x: &[f64],
        a: usize,
        r: f64,
        next: Option<(&[f64], Option<usize>)>,
    ) -> Result<()> {
        check_step(a, r, next, self.n_actions)?;
        let s = self.state_cached(x)?;
        let bootstrap = match next {
            Some((xn, b)) => {
                let sn = self.state_cached(xn)?;
                bootstrap(self.row(sn), b)
            }
            None => 0.0,
        };
        let na = self.n_actions;
        let idx = s * na + a;
        let delta = r + self.config.gamma * bootstrap - self.q[idx];
        self.visits[idx] += 1;
        let step = self.config.alpha(self.episode) * delta;
        td_step(&mut self.q, &mut self.traces, &self.config, &[s], na, a, step, next.is_none());
        Ok(())
    }

    fn q_config(&self) -> &QConfig {
        &self.config
    }

    fn end_episode(&mut self) {
        self.traces.clear();
        self.episode += 1;
    }

    fn values(&self) -> &[f64] {
        &self.q
    }

    fn set_values(&mut self, values: &[f64]) -> Result<()> {
        replace_values(&mut self.q, values, "Q-table")?;
        self.traces.clear();
        Ok(())
    }
}

// ------------------------------------------------------------------------------------------------
// Linear over tiles

/// Q-learning with a linear action-value function over tile-coded features:
/// `Q(x, a) = Σ_t w[f_t(x), a]`, one active feature per tiling, step size `alpha / n_tilings`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(try_from = "LinearParts")]
pub struct LinearTileQ {
    coder: TileCoder,
    config: QConfig,
    n_actions: usize,
    w: Vec<f64>,
    episode: usize,
    #[serde(skip)]
    traces: Traces,
    #[serde(skip)]
    cache: InputCache<Vec<usize>>,
    #[serde(skip)]
    qbuf: Vec<f64>,
}

#[derive(Deserialize)]
struct LinearParts {
    coder: TileCoder,
    config: QConfig,
    n_actions: usize,
    w: Vec<f64>,
    episode: usize,
}

impl TryFrom<LinearParts> for LinearTileQ {
    type Error = Error;

    fn try_from(p: LinearParts) -> Result<Self> {
        let mut t = Self::new(p.coder, p.n_actions, p.config)?;
        if p.w.len() != t.w.len() {
            return Err(Error::DimensionMismatch {
                what: "weight table",
                expected: t.w.len(),
                got: p.w.len(),
            });
        }
        if let Some(&v) = p.w.iter().find(|v| !v.is_finite()) {
            return Err(Error::NonFinite {
                what: "weight table",
                segment: 0,
                row: 0,
                col: 0,
                value: v,
            });
        }
        t.w = p.w;
        t.episode = p.episode;
        Ok(t)
    }
}

/// The features held in a cache slot.
fn cached(cache: &InputCache<Vec<usize>>, slot: usize) -> &[usize] {
    cache.values[slot].as_deref().unwrap_or(&[])
}

impl LinearTileQ {
    /// A learner with every action value at `config.initial_q`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for an invalid `config`, `n_actions == 0`, or a table too large.
    pub fn new(coder: TileCoder, n_actions: usize, config: QConfig) -> Result<Self> {
        config.validate()?;
        let len = table_len(coder.n_features(), n_actions)?;
        let nt = coder.n_tilings();
        Ok(Self {
            w: vec![config.initial_q / nt as f64; len],
            n_actions,
            episode: 0,
            traces: Traces::default(),
            cache: InputCache::default(),
            qbuf: vec![0.0; n_actions],
            coder,
            config,
        })
    }

    /// The tile coder.
    pub fn coder(&self) -> &TileCoder {
        &self.coder
    }

    /// The settings.
    pub fn config(&self) -> &QConfig {
        &self.config
    }

    /// The weights, `n_features × n_actions` row-major.
    pub fn weights(&self) -> &[f64] {
        &self.w
    }

    /// The cache slot holding the features of `x`, computing them if needed.
    fn features_cached(&mut self, x: &[f64]) -> Result<usize> {
        if let Some(k) = self.cache.find(x) {
            return Ok(k);
        }
        let k = self.cache.next;
        let mut f = self.cache.values[k].take().unwrap_or_default();
        f.resize(self.coder.n_tilings(), 0);
        self.coder.features_into(x, &mut f)?;
        Ok(self.cache.put(x, f))
    }

    fn values_into(w: &[f64], n_actions: usize, feats: &[usize], out: &mut [f64]) {
        out.fill(0.0);
        for &f in feats {
            for (o, v) in out.iter_mut().zip(&w[f * n_actions..(f + 1) * n_actions]) {
                *o += v;
            }
        }
    }
}

impl Learner for LinearTileQ {
    fn n_actions(&self) -> usize {
        self.n_actions
    }

    fn input_dim(&self) -> usize {
        self.coder.input_dim()
    }

    fn episode(&self) -> usize {
        self.episode
    }

    fn act(&mut self, x: &[f64], rng: &mut ChaCha8Rng) -> Result<usize> {
        let k = self.features_cached(x)?;
        self.qbuf.resize(self.n_actions, 0.0);
        Self::values_into(&self.w, self.n_actions, cached(&self.cache, k), &mut self.qbuf);
        Ok(behave(&self.config, &self.qbuf, self.episode, &mut self.traces, rng))
    }

    fn greedy(&self, x: &[f64]) -> Result<usize> {
        Ok(greedy_index(&self.q_values(x)?))
    }

    fn q_values(&self, x: &[f64]) -> Result<Vec<f64>> {
        let feats = self.coder.features(x)?;
        let mut out = vec![0.0; self.n_actions];
        Self::values_into(&self.w, self.n_actions, &feats, &mut out);
        Ok(out)
    }

    fn td_update(
        &mut self,
        x: &[f64],
        a: usize,
        r: f64,
        next: Option<(&[f64], Option<usize>)>,
    ) -> Result<()> {
        check_step(a, r, next, self.n_actions)?;
        let na = self.n_actions;
        let k = self.features_cached(x)?;
        let bootstrap = match next {
            Some((xn, b)) => {
                let kn = self.features_cached(xn)?;
                self.qbuf.resize(na, 0.0);
                Self::values_into(&self.w, na, cached(&self.cache, kn), &mut self.qbuf);
                bootstrap(&self.qbuf, b)
            }
            None => 0.0,
        };
        // `next` may have evicted `x` only if both missed the cache; look `x` up again then.
        let k = if self.cache.find(x) == Some(k) { k } else { self.features_cached(x)? };
        let feats = self.cache.values[k].take().unwrap_or_default();
        let q_sa: f64 = feats.iter().map(|&f| self.w[f * na + a]).sum();
        let delta = r + self.config.gamma * bootstrap - q_sa;
        let step = self.config.alpha(self.episode) / self.coder.n_tilings() as f64 * delta;
        td_step(&mut self.w, &mut self.traces, &self.config, &feats, na, a, step, next.is_none());
        self.cache.values[k] = Some(feats);
        Ok(())
    }

    fn q_config(&self) -> &QConfig {
        &self.config
    }

    fn end_episode(&mut self) {
        self.traces.clear();
        self.episode += 1;
    }

    fn values(&self) -> &[f64] {
        &self.w
    }

    fn set_values(&mut self, values: &[f64]) -> Result<()> {
        replace_values(&mut self.w, values, "weights")?;
        self.traces.clear();
        Ok(())
    }
}

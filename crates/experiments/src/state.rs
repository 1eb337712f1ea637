//! Stage 3: the state the learner sees — CVA states or current features, per object with its
//! visibility flag, coasting out of view.

use cvasoccer_core::model::{StateEstimator, StateSpaceModel};
use cvasoccer_core::rl::{FLAG_LOST, FLAG_PREDICTED, FLAG_SEEN, FlagKind};

use crate::*;
use cvasoccer_sim::error::{Error, Result};
use cvasoccer_sim::task::{TaskKind, TrueState};
use cvasoccer_sim::vision::{Features, GOAL_DIM};

/// Turns observations into the learner's input vectors, online.
#[derive(Debug, Clone)]
pub struct StateBuilder {
    kind: StateKind,
    objects: Vec<Object>,
    estimators: Vec<StateEstimator>,
    /// [`StateKind::Cva`]: the model of each object (its estimator's source).
    models: Vec<StateSpaceModel>,
    max_dims: usize,
    /// Longest run of missing observations an estimator coasts through (0: reset at once).
    coast_steps: u32,
    /// Longest run of missing observations through which the last seen block is held.
    hold_steps: u32,
    /// The last block built while each object was in view (held only while the object's flag
    /// has not fallen to [`FLAG_LOST`] since).
    last_seen: Vec<f64>,
    /// Consecutive steps each object has been out of view.
    unseen: Vec<u32>,
    /// [`StateKind::Window`]: each object's lag l (empty for the other kinds).
    lags: Vec<usize>,
    /// [`StateKind::Truth`]: how each object's true block is seen.
    truth_view: TruthViews,
    /// [`StateKind::Cva`]: a state count of its own for some objects (else `max_dims`).
    object_dims: ObjectStateDims,
    /// Look at every step, needed or not ([`StateBuilder::looking_every_step`]).
    look_always: bool,
    /// The frames the learner decides at, one in this many
    /// ([`StateBuilder::measuring_at_decisions`]): the builders that carry a past across frames
    /// (CVA's estimators, a held block) measure only those; `None`: every frame.
    decision_repeat: Option<u32>,
    y: Vec<f64>,
    out: Vec<f64>,
}

/// At which steps a [`StateBuilder`] needs the learner's features: the steps it is not pushed
/// at, the learner need not look ([`cvasoccer_sim::task::Task::step_unseen`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Looks {
    /// Every step: the vector carries the past (an estimator, a window, a held block).
    EveryStep,
    /// Only at the steps whose vector is used: it is a function of that step's features and the
    /// true state alone.
    WhenUsed,
    /// Never: the vector is built from the true state alone (the features given are ignored).
    Never,
}

/// Goal features kept by the baseline: centre and area (the corners add no information a
/// 3-parameter view of a fixed panel does not have, and would outweigh the ball in the quantiser).
const GOAL_CURRENT: [usize; 3] = [8, 9, 10];

impl StateBuilder {
    /// The baseline: current features of `objects`.
    #[must_use]
    pub fn current(objects: &[Object]) -> Self {
        Self::with(StateKind::Current, objects.to_vec(), Vec::new(), usize::MAX)
    }

    /// A state of `kind` that needs no model ([`StateKind::Current`], [`StateKind::CurrentFull`],
    /// [`StateKind::Memory`], the last holding for `memory_steps` steps), or `None` for a kind
    /// built from models.
    #[must_use]
    pub fn without_models(kind: StateKind, objects: &[Object], memory_steps: u32) -> Option<Self> {
        match kind {
            StateKind::Current | StateKind::CurrentFull | StateKind::Truth => {
                Some(Self::with(kind, objects.to_vec(), Vec::new(), usize::MAX))
            }
            StateKind::Memory => Some(
                Self::with(kind, objects.to_vec(), Vec::new(), usize::MAX).holding(memory_steps),
            ),
            StateKind::Window | StateKind::Cva => None,
        }
    }

    /// [`StateKind::Window`]: the stacked past of each object over its lag in `models` (the
    /// lag search's l).
    #[must_use]
    pub fn window(models: &ObjectModels) -> Self {
        let mut b = Self::with(
            StateKind::Window,
            models.models.iter().map(|(o, _)| *o).collect(),
            Vec::new(),
            usize::MAX,
        );
        b.set_lags(models.models.iter().map(|(_, id)| id.search_lag.max(1)).collect());
        b
    }

    /// [`StateKind::Window`] over the given lag of each object (each at least 1).
    pub fn window_with(objects: &[(Object, usize)]) -> Result<Self> {
        if let Some((o, _)) = objects.iter().find(|(_, l)| *l == 0 || *l > 100) {
            return Err(Error::InvalidConfig {
                field: "lags",
                reason: format!("the {} window's lag must be in 1..=100", o.name()),
            });
        }
        let mut b = Self::with(
            StateKind::Window,
            objects.iter().map(|(o, _)| *o).collect(),
            Vec::new(),
            usize::MAX,
        );
        b.set_lags(objects.iter().map(|(_, l)| *l).collect());
        Ok(b)
    }

    fn set_lags(&mut self, lags: Vec<usize>) {
        self.lags = lags;
        self.size_buffers();
    }

    /// The paper's method: the leading `max_dims` CVA states of every identified object.
    #[must_use]
    pub fn cva(models: &ObjectModels, max_dims: usize) -> Self {
        let mut b = Self::with(
            StateKind::Cva,
            models.models.iter().map(|(o, _)| *o).collect(),
            models.models.iter().map(|(_, id)| id.model.estimator()).collect(),
            max_dims.max(1),
        );
        b.models = models.models.iter().map(|(_, id)| id.model.clone()).collect();
        b
    }

    /// CVA states from a model per object, in the order given (for models identified or
    /// loaded elsewhere). Each model must take the 2 inputs (v, φ) and give its object's
    /// outputs (4 for the ball, 11 for the goal, 5 for a robot).
    pub fn cva_with(objects: &[(Object, &StateSpaceModel)], max_dims: usize) -> Result<Self> {
        for (o, m) in objects {
            if m.n_inputs() != 2 || m.n_outputs() != o.dim() {
                return Err(Error::InvalidConfig {
                    field: "models",
                    reason: format!(
                        "the {} model must have 2 inputs and {} outputs, has {} and {}",
                        o.name(),
                        o.dim(),
                        m.n_inputs(),
                        m.n_outputs()
                    ),
                });
            }
        }
        let mut b = Self::with(
            StateKind::Cva,
            objects.iter().map(|(o, _)| *o).collect(),
            objects.iter().map(|(_, m)| m.estimator()).collect(),
            max_dims.max(1),
        );
        b.models = objects.iter().map(|(_, m)| (*m).clone()).collect();
        Ok(b)
    }

    fn with(
        kind: StateKind,
        objects: Vec<Object>,
        estimators: Vec<StateEstimator>,
        max_dims: usize,
    ) -> Self {
        let n = objects.len();
        let mut b = Self {
            kind,
            objects,
            estimators,
            models: Vec::new(),
            max_dims,
            coast_steps: 0,
            hold_steps: 0,
            last_seen: Vec::new(),
            unseen: vec![0; n],
            lags: Vec::new(),
            truth_view: TruthViews::default(),
            object_dims: ObjectStateDims::default(),
            look_always: false,
            decision_repeat: None,
            y: Vec::with_capacity(GOAL_DIM),
            out: Vec::new(),
        };
        b.size_buffers();
        b
    }

    /// Builds a vector of `kind` for the objects of `task` (at most `max_dims` states per
    /// object for [`StateKind::Cva`]; [`StateKind::Memory`] holds the last seen features for
    /// `memory_steps` steps).
    #[must_use]
    pub fn new(
        kind: StateKind,
        task: TaskKind,
        models: &ObjectModels,
        max_dims: usize,
        memory_steps: u32,
    ) -> Self {
        match kind {
            StateKind::Cva => Self::cva(models, max_dims),
            StateKind::Window => Self::window(models),
            other => Self::without_models(other, Object::observed_in(task), memory_steps)
                .expect("a kind without models"),
        }
    }

    /// Lets each CVA estimator coast through up to `steps` consecutive missing observations
    /// ([`StateEstimator::coast`]): the object's block then holds the model's predicted state
    /// and the flag [`FLAG_PREDICTED`]. After that, or with `steps` = 0 (the paper's reading),
    /// the estimator restarts and the block is zeros with [`FLAG_LOST`]. The baseline has no
    /// model and ignores this. A new builder does not coast; the experiments set
    /// [`LearnConfig::coast_steps`] (default 60).
    #[must_use]
    pub fn coasting(mut self, steps: u32) -> Self {
        self.coast_steps = steps;
        self
    }

    /// Holds an object's last seen block (with the flag [`FLAG_PREDICTED`]) through up to
    /// `steps` consecutive missing observations, for either state kind: memory without a model.
    /// An ablation of [`StateBuilder::coasting`], which takes precedence for CVA states (a
    /// longer hold then holds the last seen block once coasting ends); with it the baseline's
    /// current features become "the last features seen". The CVA estimator restarts when the
    /// object comes back.
    #[must_use]
    pub fn holding(mut self, steps: u32) -> Self {
        self.hold_steps = steps;
        self
    }

    /// Sizes the vector and the last-seen copy to [`StateBuilder::dim`], all zeros (after the
    /// blocks' sizes are set or changed).
    fn size_buffers(&mut self) {
        self.out = vec![0.0; self.dim()];
        self.last_seen = self.out.clone();
    }

    /// [`StateKind::Truth`]: sees each object's true block as `view` says (the other kinds
    /// ignore it). A new builder sees the truth always.
    #[must_use]
    pub fn viewing_truth(mut self, view: TruthViews) -> Self {
        self.truth_view = view;
        self
    }

    /// [`StateKind::Cva`]: takes the leading `dims` states of the objects it names (at least
    /// one each) instead of the builder's common count (the other kinds ignore it).
    #[must_use]
    pub fn with_object_dims(mut self, dims: ObjectStateDims) -> Self {
        self.object_dims = dims;
        self.size_buffers();
        self
    }

    fn block_dim(&self, k: usize) -> usize {
        match self.kind {
            StateKind::Cva => {
                let own = self.object_dims.of(self.objects[k]).map(|d| d.max(1));
                self.estimators[k].state_dim().min(own.unwrap_or(self.max_dims))
            }
            StateKind::Current => match self.objects[k] {
                Object::Goal => GOAL_CURRENT.len(),
                o => o.dim(),
            },
            StateKind::CurrentFull | StateKind::Memory => self.objects[k].dim(),
            StateKind::Truth => self.objects[k].truth_dim(),
            // Until the lags are set (during construction), an empty window.
            StateKind::Window => self.lags.get(k).map_or(0, |l| l * (2 + self.objects[k].dim())),
        }
    }

    /// (start, length) of each object's block (its states and its visibility flag).
    #[must_use]
    pub fn blocks(&self) -> Vec<(usize, usize)> {
        let mut at = 0;
        (0..self.objects.len())
            .map(|k| {
                let len = self.block_dim(k) + 1;
                at += len;
                (at - len, len)
            })
            .collect()
    }

    /// Length of the vectors built.
    #[must_use]
    pub fn dim(&self) -> usize {
        (0..self.objects.len()).map(|k| self.block_dim(k) + 1).sum()
    }

    /// Which kind of state is built.
    #[must_use]
    pub fn kind(&self) -> StateKind {
        self.kind
    }

    /// At which steps this builder needs the learner's features ([`Looks`]).
    #[must_use]
    pub fn looks(&self) -> Looks {
        if self.look_always { Looks::EveryStep } else { self.needs() }
    }

    /// Whether every step is to be pushed (the vector carries the past of every frame): else
    /// only the steps whose vector is used, and those [`StateBuilder::starting`] asks for, the
    /// others [`StateBuilder::skip`]ped. [`StateBuilder::looking_every_step`] does not change it.
    #[must_use]
    pub fn measures_every_step(&self) -> bool {
        self.needs() == Looks::EveryStep
    }

    /// The steps this builder needs features at, [`StateBuilder::looking_every_step`] aside.
    fn needs(&self) -> Looks {
        match self.kind {
            StateKind::Current | StateKind::CurrentFull if self.hold_steps == 0 => Looks::WhenUsed,
            StateKind::Truth => {
                let views = self.objects.iter().map(|&o| self.truth_view.of(o));
                if views.clone().any(|v| v == TruthView::Held) {
                    Looks::EveryStep
                } else if views.clone().all(|v| v == TruthView::Always) {
                    Looks::Never
                } else {
                    Looks::WhenUsed
                }
            }
            _ if self.at_decisions().is_some() => Looks::WhenUsed,
            _ => Looks::EveryStep,
        }
    }

    /// The rhythm this builder measures at ([`StateBuilder::measuring_at_decisions`]), if it is
    /// one that carries a past across frames (CVA states, or a kind that holds the last seen
    /// block: memory); `None` for every frame, and for the kinds without such a past (the
    /// current features, whose vector is of the step it is used at; the window, whose vector is
    /// of consecutive frames; the true state).
    fn at_decisions(&self) -> Option<u32> {
        self.decision_repeat.filter(|_| self.carries_past())
    }

    /// Whether the vector carries a past that a skipped frame moves on: CVA's estimators, or
    /// a held block of the features (memory).
    fn carries_past(&self) -> bool {
        match self.kind {
            StateKind::Cva => true,
            StateKind::Current | StateKind::CurrentFull | StateKind::Memory => self.hold_steps > 0,
            StateKind::Window | StateKind::Truth => false,
        }
    }

    /// The builders that carry a past across frames measure only the frames the learner
    /// decides at, every `repeat` steps ([`crate::EstimatorFrames::Decisions`]): the CVA
    /// estimators, and a held block ([`StateBuilder::holding`], memory), which then holds the
    /// last block seen at a measured frame. The caller pushes those frames and
    /// [`StateBuilder::skip`]s the others, and [`StateBuilder::looks`] says
    /// [`Looks::WhenUsed`]. [`StateBuilder::replay`] measures one step in `repeat` of each
    /// logged episode, from its first. The other kinds ignore it (the current features'
    /// vector is of the step it is used at already; the window's is of consecutive frames; the
    /// true state's is not seen).
    ///
    /// Each Kalman estimator's gain at the measured frames becomes the steady-state gain of
    /// that rhythm ([`StateSpaceModel::estimator_measuring_every`]).
    ///
    /// # Errors
    /// As [`StateSpaceModel::estimator_measuring_every`]: a model without a stabilising gain
    /// for the rhythm.
    pub fn measuring_at_decisions(mut self, repeat: u32) -> Result<Self> {
        let every = repeat.max(1);
        if self.kind == StateKind::Cva {
            self.estimators = self
                .models
                .iter()
                .map(|m| m.estimator_measuring_every(every as usize))
                .collect::<std::result::Result<_, _>>()?;
        }
        self.decision_repeat = Some(every);
        Ok(self)
    }

    /// With [`StateBuilder::measuring_at_decisions`]: whether some object's estimator is
    /// starting (its object was in view at the last measured frame, but the estimator has not
    /// yet had the l samples its start needs), so that the next frame is to be measured even if
    /// the learner does not decide there. False for the other kinds and every frame.
    #[must_use]
    pub fn starting(&self) -> bool {
        if self.kind != StateKind::Cva || self.at_decisions().is_none() {
            return false;
        }
        let mut at = 0;
        for k in 0..self.objects.len() {
            let d = self.block_dim(k);
            if FlagKind::of(self.out[at + d]) == FlagKind::Seen && !self.estimators[k].is_ready() {
                return true;
            }
            at += d + 1;
        }
        false
    }

    /// Whether a step is to be pushed (else [`StateBuilder::skip`]ped): a step whose vector is
    /// `used`, every step of a builder that measures every one
    /// ([`StateBuilder::measures_every_step`]), and every step while an estimator starts
    /// ([`StateBuilder::starting`]).
    #[must_use]
    pub fn measures(&self, used: bool) -> bool {
        used || self.measures_every_step() || self.starting()
    }

    /// A step the learner did not look at, `u` the command that led to it: each CVA estimator
    /// that is tracking its object (in view or coasting) makes the time update alone
    /// ([`StateEstimator::coast`]), every object's flag stays what the last measured frame
    /// made it, and an object out of view then counts the step as one more out of view (its
    /// coasting and holding are limited in steps). A restarted estimator (a lost or held
    /// object) stays restarted, and a held block stays held. A builder that holds blocks
    /// without a model (memory) counts the steps out of view alone; for the kinds without a
    /// past nothing changes.
    ///
    /// # Errors
    /// As [`StateEstimator::coast`].
    pub fn skip(&mut self, u: &[f64; 2]) -> Result<()> {
        if !self.carries_past() {
            return Ok(());
        }
        let mut at = 0;
        for k in 0..self.objects.len() {
            let d = self.block_dim(k);
            if self.unseen[k] > 0 {
                self.unseen[k] = self.unseen[k].saturating_add(1);
            }
            // A ready estimator is tracking (in view, or coasting); one that is not has been
            // restarted (a lost or held object) and starts again from the next measurement.
            if self.estimators.get(k).is_some_and(StateEstimator::is_ready) {
                let mu = self.estimators[k].coast(u)?;
                self.out[at..at + d].copy_from_slice(&mu[..d]);
            }
            at += d + 1;
        }
        Ok(())
    }

    /// The same builder, asking for the learner's features at every step ([`Looks::EveryStep`])
    /// even when it needs them at fewer: the same vectors at the full camera cost (it still
    /// measures only the steps it did, [`StateBuilder::measures_every_step`]).
    #[must_use]
    pub fn looking_every_step(mut self) -> Self {
        self.look_always = true;
        self
    }

    /// Forgets the past (start of an episode).
    pub fn reset(&mut self) {
        self.estimators.iter_mut().for_each(StateEstimator::reset);
        self.unseen.iter_mut().for_each(|c| *c = 0);
        self.out.iter_mut().for_each(|v| *v = 0.0);
    }

    /// The learner's vector after observing `features`, with `u` the command that led to them
    /// (for every kind but [`StateKind::Truth`], which needs [`StateBuilder::push_with_truth`]).
    pub fn push(&mut self, u: &[f64; 2], features: &Features) -> Result<&[f64]> {
        self.observe(u, features, None)
    }

    /// [`StateBuilder::push`] with the world's true state in the learner's frame, which
    /// [`StateKind::Truth`] is built from (the other kinds ignore it).
    pub fn push_with_truth(
        &mut self,
        u: &[f64; 2],
        features: &Features,
        truth: &TrueState,
    ) -> Result<&[f64]> {
        self.observe(u, features, Some(truth))
    }

    /// [`StateKind::Truth`]: each object's true block, as [`StateBuilder::viewing_truth`] says.
    fn observe_truth(&mut self, features: &Features, truth: Option<&TrueState>) -> Result<()> {
        let truth = truth.ok_or_else(|| Error::InvalidConfig {
            field: "state",
            reason: "the 'truth' state is built from the world's true state, and none was given \
                     (a log or a caller with image features only)"
                .into(),
        })?;
        let mut at = 0;
        for &object in &self.objects {
            let t = object.truth(truth);
            let (block, flag) = self.out[at..=at + t.len()].split_at_mut(t.len());
            let seen = object.features(features).is_some();
            let view = self.truth_view.of(object);
            match view {
                TruthView::InView | TruthView::Held if !seen => {
                    let held = view == TruthView::Held && FlagKind::of(flag[0]) != FlagKind::Lost;
                    if held {
                        flag[0] = FLAG_PREDICTED;
                    } else {
                        block.iter_mut().for_each(|v| *v = 0.0);
                        flag[0] = FLAG_LOST;
                    }
                }
                _ => {
                    for (slot, &v) in block.iter_mut().zip(t) {
                        *slot = f64::from(v);
                    }
                    flag[0] = FLAG_SEEN;
                }
            }
            at += t.len() + 1;
        }
        Ok(())
    }

    fn observe(
        &mut self,
        u: &[f64; 2],
        features: &Features,
        truth: Option<&TrueState>,
    ) -> Result<&[f64]> {
        if self.kind == StateKind::Truth {
            self.observe_truth(features, truth)?;
            return Ok(&self.out);
        }
        let mut at = 0;
        for k in 0..self.objects.len() {
            let d = self.block_dim(k);
            let object = self.objects[k];
            match object.features(features) {
                Some(f) => {
                    match self.kind {
                        StateKind::Cva => {
                            self.y.clear();
                            self.y.extend(f.iter().map(|&v| f64::from(v)));
                            let mu = self.estimators[k].push(u, &self.y)?;
                            self.out[at..at + d].copy_from_slice(&mu[..d]);
                        }
                        StateKind::Current => {
                            for (j, slot) in self.out[at..at + d].iter_mut().enumerate() {
                                let idx = if object == Object::Goal { GOAL_CURRENT[j] } else { j };
                                *slot = f64::from(f[idx]);
                            }
                        }
                        // Built from the true state (`observe_truth`), never here.
                        StateKind::Truth => {}
                        StateKind::CurrentFull | StateKind::Memory => {
                            for (slot, &v) in self.out[at..at + d].iter_mut().zip(f) {
                                *slot = f64::from(v);
                            }
                        }
                        StateKind::Window => {
                            // Newest first: shift the window by one step and write u(t), y(t).
                            let w = 2 + f.len();
                            let fresh = FlagKind::of(self.out[at + d]) != FlagKind::Seen;
                            let block = &mut self.out[at..at + d];
                            if fresh {
                                // Back in view: the past before it is unknown, zeros.
                                block.iter_mut().for_each(|v| *v = 0.0);
                            }
                            block.copy_within(0..d - w, w);
                            block[0] = u[0];
                            block[1] = u[1];
                            for (slot, &v) in block[2..w].iter_mut().zip(f) {
                                *slot = f64::from(v);
                            }
                        }
                    }
                    self.out[at + d] = FLAG_SEEN;
                    self.unseen[k] = 0;
                    if self.hold_steps > 0 {
                        self.last_seen[at..at + d].copy_from_slice(&self.out[at..at + d]);
                    }
                }
                None => {
                    self.unseen[k] = self.unseen[k].saturating_add(1);
                    let coast = self.unseen[k] <= self.coast_steps;
                    // The previous step's flag: lost since the object was last seen, or not.
                    let held = FlagKind::of(self.out[at + d]) != FlagKind::Lost;
                    let hold = held && self.unseen[k] <= self.hold_steps;
                    match self.estimators.get_mut(k) {
                        Some(e) if coast && e.is_ready() => {
                            let mu = e.coast(u)?;
                            self.out[at..at + d].copy_from_slice(&mu[..d]);
                            self.out[at + d] = FLAG_PREDICTED;
                        }
                        other => {
                            // The estimator restarts when the object comes back.
                            if let Some(e) = other {
                                e.reset();
                            }
                            if hold {
                                self.out[at..at + d].copy_from_slice(&self.last_seen[at..at + d]);
                                self.out[at + d] = FLAG_PREDICTED;
                            } else {
                                self.out[at..at + d].iter_mut().for_each(|v| *v = 0.0);
                                self.out[at + d] = FLAG_LOST;
                            }
                        }
                    }
                }
            }
            at += d + 1;
        }
        Ok(&self.out)
    }

    /// The last vector built.
    #[must_use]
    pub fn last(&self) -> &[f64] {
        &self.out
    }

    /// Replays the exploration log and returns every vector built (the quantiser's fitting data):
    /// one per step, or with [`StateBuilder::measuring_at_decisions`] one per measured step.
    pub fn replay(&mut self, log: &ExplorationLog) -> Result<Vec<Vec<f64>>> {
        let mut rows = Vec::with_capacity(log.n_steps());
        let every = self.at_decisions().unwrap_or(1) as usize;
        for episode in &log.episodes {
            self.reset();
            for (i, step) in episode.iter().enumerate() {
                if self.measures(i % every == 0) {
                    rows.push(self.observe(&step.u, &step.features, step.truth.as_ref())?.to_vec());
                } else {
                    self.skip(&step.u)?;
                }
            }
        }
        Ok(rows)
    }
}

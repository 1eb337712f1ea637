//! The paper's pipeline, stage by stage, and the experiments built from it.
//!
//! 1. [`explore`]: the learner takes random actions (each held for a few steps) in its task and
//!    logs, at every step, its input u(t) and what its camera sees.
//! 2. [`identify_objects`]: one local predictive model per observed object (ball, goal, other
//!    robot) by CVA with the lag search and AIC, from the in-view segments of the log.
//! 3. [`StateBuilder`]: online, the learner turns each observation into the vector it learns on —
//!    the concatenated CVA states μ(t+1) of the objects (the [`StateKind::Cva`] method), or the
//!    current image features only (the paper's baseline, [`StateKind::Current`]) — plus one
//!    visibility flag per object.
//! 4. [`train`] and [`evaluate`]: Sarsa(λ) (or the paper's Q-learning) on the quantised vectors,
//!    then the greedy policy over many trials. The learner decides every
//!    [`LearnConfig::action_repeat`] camera frames (see [`Decisions`]).
//!
//! The paper's experiments (Tables 1–3, Fig. 5) are in [`tables`]; [`report`] runs them all and
//! writes the report; [`quantize`] holds the per-object quantisers (codebooks and bins).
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
//! predictor makes its time update without the measurement update ([`StateEstimator::coast`]),
//! so a ball that rolled out of view keeps rolling in the state and the goal keeps its place
//! relative to the robot's turns; the flag is ½. After that the block is zeros with flag 0, and the estimator restarts when the
//! object comes back (from the zero state, the mean). With `coast_steps = 0` (the paper's reading)
//! the restart is immediate. The baseline's current features of an object out of view are zeros
//! with flag 0. [`LearnConfig::hold_steps`] instead holds the last seen block, for either state
//! kind (memory without a model, to tell what coasting owes to the model). Identification uses
//! only in-view segments.

pub mod cli;
pub mod plot;
pub mod quantize;
pub mod report;
pub mod tables;

use std::sync::atomic::{AtomicBool, Ordering};

use cvasoccer_core::cva::Centring;
use cvasoccer_core::cva::IoData;
use cvasoccer_core::model::{StateEstimator, StateSpaceModel};
use cvasoccer_core::order::{Identification, LagRule, OrderRule, PastRule, SearchParams, identify};
use cvasoccer_core::rl::{
    BinConfig, BinQuantizer, KMeansConfig, KMeansQuantizer, Learner, LinearTileQ, QConfig,
    Quantizer, TabularQ, TileCoder, TileConfig, argmax_with_random_ties,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use cvasoccer_sim::agents::{Agent, AgentView, RandomWalk};
use cvasoccer_sim::error::{Error, Result};
use cvasoccer_sim::perception::SoccerConfig;
use cvasoccer_sim::robot::Action;
use cvasoccer_sim::task::{Outcome, Task, TaskConfig, TaskKind};
use cvasoccer_sim::vision::{BALL_DIM, Features, GOAL_DIM, ROBOT_DIM};

/// An object a robot observes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Object {
    /// The ball: (cx, cy, area, radius).
    Ball,
    /// The goal: 4 corners, centre, area.
    Goal,
    /// The other robot: (cx, cy, area, width, height).
    Robot,
}

impl Object {
    /// Number of image features of the object.
    #[must_use]
    pub const fn dim(self) -> usize {
        match self {
            Object::Ball => BALL_DIM,
            Object::Goal => GOAL_DIM,
            Object::Robot => ROBOT_DIM,
        }
    }

    /// Lowercase name.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Object::Ball => "ball",
            Object::Goal => "goal",
            Object::Robot => "robot",
        }
    }

    /// The object's features in `f`, or `None` when it is out of view.
    #[must_use]
    pub fn features(self, f: &Features) -> Option<&[f32]> {
        match self {
            Object::Ball => f.ball_visible.then_some(&f.ball[..]),
            Object::Goal => f.goal_visible.then_some(&f.goal[..]),
            Object::Robot => f.robot_visible.then_some(&f.robot[..]),
        }
    }

    /// The objects a learner of `task` observes: the ball and the goal when shooting, the ball
    /// and the shooter when passing.
    #[must_use]
    pub const fn observed_in(task: TaskKind) -> [Object; 2] {
        match task {
            TaskKind::Shoot => [Object::Ball, Object::Goal],
            TaskKind::Pass => [Object::Ball, Object::Robot],
        }
    }
}

/// What the learner learns on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum StateKind {
    /// The paper's baseline: the current image features only.
    Current,
    /// The concatenated CVA state estimates (the paper's method).
    Cva,
}

impl StateKind {
    /// Both kinds, baseline first.
    pub const ALL: [StateKind; 2] = [StateKind::Current, StateKind::Cva];

    /// Lowercase name.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            StateKind::Current => "current",
            StateKind::Cva => "cva",
        }
    }

    /// Its name in tables and plots ("current features", "CVA states").
    #[must_use]
    pub const fn label(self) -> &'static str {
        match self {
            StateKind::Current => "current features",
            StateKind::Cva => "CVA states",
        }
    }
}

/// How the continuous vectors become Q-learning states.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum QuantizerKind {
    /// Per-dimension bins at quantiles of the exploration data (the baseline scheme).
    Bins(BinConfig),
    /// Vector quantisation: k-means codewords on the standardised exploration vectors.
    KMeans(KMeansConfig),
    /// Tile coding with a linear Q function.
    Tiles(TileConfig),
    /// One k-means codebook per observed object; the state is the tuple of codewords.
    PerObject(quantize::ObjectKMeansConfig),
    /// Per-object quantile bins on the leading dimensions of each object, plus "out of view".
    ObjectBins(quantize::ObjectBinsConfig),
    /// One scheme per task.
    ByTask {
        /// The shooting task's scheme.
        shoot: Box<QuantizerKind>,
        /// The passing task's scheme.
        pass: Box<QuantizerKind>,
    },
}

impl QuantizerKind {
    /// Lowercase name.
    #[must_use]
    pub const fn name(&self) -> &'static str {
        match self {
            QuantizerKind::Bins(_) => "bins",
            QuantizerKind::KMeans(_) => "kmeans",
            QuantizerKind::Tiles(_) => "tiles",
            QuantizerKind::PerObject(_) => "per_object",
            QuantizerKind::ObjectBins(_) => "object_bins",
            QuantizerKind::ByTask { .. } => "by_task",
        }
    }

    /// The scheme used for `task`.
    #[must_use]
    pub fn for_task(&self, task: TaskKind) -> &QuantizerKind {
        match (self, task) {
            (QuantizerKind::ByTask { shoot, .. }, TaskKind::Shoot) => shoot.for_task(task),
            (QuantizerKind::ByTask { pass, .. }, TaskKind::Pass) => pass.for_task(task),
            (q, _) => q,
        }
    }
}

impl Default for QuantizerKind {
    /// Tile coding with a linear Q function over the whole state vector for both tasks: 8
    /// tilings of 6 tiles per dimension when shooting, of 8 when passing.
    ///
    /// Shooting, 3000 training episodes, decisions every 3 frames, current / CVA (%), seeds
    /// 1–10: 6 tiles 81.6 ± 3.5 / 88.3 ± 2.8, the CVA states ahead on every seed (seeds
    /// 11–20: 83.3 ± 3.6 / 88.7 ± 4.8, again on every seed); 5 tiles 83.0 / 86.9; 8 tiles
    /// 77.7 / 85.7.
    /// The current features do best with coarser tiles: 3 tiles 86.3 / 84.0, 4 tiles
    /// 86.9 / 81.8 (seeds 11–20: 85.9 / 86.8). The earlier default, 5 quantile bins on the
    /// ball's leading state plus "out of view" and the goal's visibility, gave 80.1 / 82.3 with
    /// decisions every 6 frames and 74.8 / 83.0 every 3.
    fn default() -> Self {
        QuantizerKind::ByTask {
            shoot: Box::new(QuantizerKind::Tiles(TileConfig {
                tiles_per_dim: 6,
                ..TileConfig::default()
            })),
            pass: Box::new(QuantizerKind::Tiles(TileConfig::default())),
        }
    }
}

/// Checks that an action hold `[lo, hi]` (steps) has `1 <= lo <= hi`.
/// Most steps one exploration may log (episodes × steps per episode): about 1.2 GB of log.
/// Larger settings are refused before anything is allocated.
pub const MAX_LOGGED_STEPS: usize = 10_000_000;

/// `episodes` and `steps` positive, their product at most [`MAX_LOGGED_STEPS`].
pub(crate) fn check_steps(field: &'static str, episodes: usize, steps: usize) -> Result<()> {
    let total = episodes.checked_mul(steps);
    if episodes == 0 || steps == 0 || total.is_none_or(|t| t > MAX_LOGGED_STEPS) {
        return Err(Error::InvalidConfig {
            field,
            reason: format!(
                "{episodes} episodes of {steps} steps: both must be > 0 and their product at most \
                 {MAX_LOGGED_STEPS}"
            ),
        });
    }
    Ok(())
}

pub(crate) fn check_hold(field: &'static str, hold: [u32; 2]) -> Result<()> {
    if hold[0] >= 1 && hold[0] <= hold[1] {
        Ok(())
    } else {
        Err(Error::InvalidConfig {
            field,
            reason: format!("must be [lo, hi] with 1 <= lo <= hi steps, got {hold:?}"),
        })
    }
}

/// Exploration settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ExploreConfig {
    /// Exploration episodes of the task.
    pub episodes: usize,
    /// Each random action is held for `hold[0]..=hold[1]` steps (persistent excitation with
    /// realistic motor commands).
    pub hold: [u32; 2],
}

impl Default for ExploreConfig {
    fn default() -> Self {
        Self { episodes: 150, hold: [2, 8] }
    }
}

/// Learning and evaluation settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct LearnConfig {
    /// Training episodes.
    pub episodes: usize,
    /// Greedy evaluation trials.
    pub eval_trials: usize,
    /// Learner settings: Sarsa(λ) by default, the paper's Q-learning with `q.sarsa = false`.
    pub q: QConfig,
    /// State quantisation.
    pub quantizer: QuantizerKind,
    /// Points of the learning curve (success rate over the episodes between them).
    pub curve_points: usize,
    /// The learner uses at most this many leading canonical states of each object's model (the
    /// CVA states come ordered by canonical correlation: the paper's "priority of the state
    /// vectors"). Default 3: passing with Sarsa(λ 0.9), seeds 1–20, 71.0 % against 66.4 % with 4
    /// (seeds 1–10: 70.4 against 66.7; 11–20: 71.5 against 66.0).
    pub max_state_dims: usize,
    /// The learner decides every `action_repeat` steps and holds its action in between (≥ 1).
    /// One camera frame moves the image by a fraction of a pixel, so a decision per frame gives
    /// Q-learning differences it cannot resolve; the estimator still sees every frame. Default
    /// 3 (seeds 1–10, 3000 episodes, current / CVA, %): shooting (8 × 6 tiles) 81.6 / 88.3,
    /// against 82.5 / 88.6 with 2 and 84.4 / 88.0 with 4 (and 4500 episodes); passing
    /// 66.7 / 75.4, against 65.8 / 73.9 with 4 and 65.3 / 73.0 with 6.
    pub action_repeat: u32,
    /// With a tabular learner, hold each action (after the first `action_repeat` steps) until the
    /// discrete state changes, at most `max_hold` steps: one decision per state transition, the
    /// action-based state space of Asada et al.'s vision-based learning (the paper's ref. \[6\]).
    /// A frame-rate decision in a coarse state repeats the same state many times, which smears
    /// its values over the actions and makes waiting look costly.
    pub hold_until_state_changes: bool,
    /// Longest hold (steps) when `hold_until_state_changes` is set.
    pub max_hold: u32,
    /// Probability of a uniformly random action at each decision of the evaluation (0: the
    /// greedy policy). On aliased states a deterministic policy can lock into a loop (standing
    /// still while the ball is out of view never changes the state); a little randomness
    /// breaks it. Reported with the results.
    pub eval_epsilon: f64,
    /// With CVA states, each object's estimator coasts through up to this many consecutive
    /// steps out of view, on the Kalman time update (see [`StateBuilder::coasting`]); 0
    /// restarts it as soon as the object is lost, the paper's reading. Default 60 (2 s). With
    /// Peng's Q(λ) and 4 states it lifted passing from 59 to 67 %, where the receiver is out of
    /// view while the passer turns to the ball (30 or 150 steps gave 63 %); with the default
    /// Sarsa(λ 0.9) and 3 states the gain is 1.3 points (seeds 1–20: 71.0 against 69.7 %).
    pub coast_steps: u32,
    /// Both state kinds hold an object's last seen block through up to this many consecutive
    /// steps out of view (see [`StateBuilder::holding`]): memory without a model, an ablation of
    /// `coast_steps`, which takes precedence for CVA states. 0 (the default) holds nothing.
    pub hold_steps: u32,
    /// Policy selection: from episode `select_from` on, every `select_every` training episodes
    /// and at the end, the greedy policy is scored on `select_trials` validation episodes (a
    /// seed stream of their own, the same episodes at every check) and the best-scoring values
    /// are the ones evaluated. Training itself is not changed by it. 0 (the default) turns it
    /// off: the final values are evaluated, the paper's reading. Shooting, seeds 1–10, with
    /// checks every 300 episodes from 1500 on 100 validation episodes: current / CVA
    /// 76.8 / 75.5 % against 75.4 / 75.5 % without, for 20 % more time; the seeds that do
    /// badly do so at every check.
    pub select_every: usize,
    /// First training episode count at which the policy is scored (see `select_every`).
    pub select_from: usize,
    /// Validation episodes per check (see `select_every`).
    pub select_trials: usize,
}

impl LearnConfig {
    /// The same settings for `episodes` training episodes, with the decay schedules of α, ε
    /// and the temperature stretched or shrunk in proportion, so that they end at the same
    /// fraction of the training (the defaults: ε over the first 70 %, α over all of it).
    #[must_use]
    pub fn with_episodes(mut self, episodes: usize) -> Self {
        let old = self.episodes.max(1);
        let scale = |n: usize| (n as u128 * episodes as u128 / old as u128) as usize;
        self.q.alpha_decay_episodes = scale(self.q.alpha_decay_episodes);
        self.q.epsilon_decay_episodes = scale(self.q.epsilon_decay_episodes);
        self.q.temperature_decay_episodes = scale(self.q.temperature_decay_episodes);
        if self.select_every > 0 {
            self.select_every = scale(self.select_every).max(1);
        }
        self.select_from = scale(self.select_from);
        self.episodes = episodes;
        self
    }

    /// The policy selection these settings ask for, its validation episodes starting from seed
    /// `seed`; `None` when `select_every` is 0 or no check comes before the end of training.
    #[must_use]
    pub fn selection(&self, seed: u64) -> Option<Selection> {
        let s = Selection {
            every: self.select_every,
            from: self.select_from,
            trials: self.select_trials,
            seed,
            epsilon: self.eval_epsilon,
        };
        (self.select_every > 0 && s.chooses_in(self.episodes)).then_some(s)
    }
}

impl Default for LearnConfig {
    fn default() -> Self {
        Self {
            // Shooting (current / CVA, %): 84.0 / 91.0 on seeds 1–10 and 85.6 / 89.9 on
            // seeds 11–20, against 81.6 / 88.3 and 83.3 / 88.7 after 3000 episodes and
            // 86.9 / 90.6 and 86.0 / 89.8 after 6000 (the schedules in proportion).
            episodes: 4500,
            eval_trials: 500,
            q: QConfig {
                alpha: 0.1,
                gamma: 0.97,
                // λ = 1 (Monte Carlo returns through the traces), seeds 1–10, current / CVA,
                // with the earlier shooting bins and decisions every 6 frames: shooting
                // 80.1 / 82.3 % against 78.8 / 79.8 % with λ 0.9, passing 65.3 / 73.0 %
                // against 57.0 / 71.2 %; shooting seeds 11–20: 77.8 / 81.1 % against
                // 76.8 / 72.4 %.
                lambda: 1.0,
                initial_q: 0.3,
                epsilon_start: 0.3,
                epsilon_end: 0.02,
                epsilon_decay_episodes: 3150,
                alpha_end: Some(0.01),
                alpha_decay_episodes: 4500,
                cut_traces: false,
                // Sarsa(λ) (λ 0.9): shooting, seeds 1–20, current / CVA 77.8 / 79.8 % against
                // 76.1 / 74.0 % for Peng's Q(λ); passing level (seeds 1–10). `false` is the
                // paper's Q-learning.
                sarsa: true,
                ..QConfig::default()
            },
            quantizer: QuantizerKind::default(),
            curve_points: 20,
            max_state_dims: 3,
            action_repeat: 3,
            hold_until_state_changes: false,
            max_hold: 30,
            eval_epsilon: 0.0,
            coast_steps: 60,
            hold_steps: 0,
            select_every: 0,
            select_from: 1500,
            select_trials: 100,
        }
    }
}

/// Everything one learning run needs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct RunConfig {
    /// World, cameras and vision.
    pub soccer: SoccerConfig,
    /// Exploration.
    pub explore: ExploreConfig,
    /// Identification (lag and order search); the default takes the lag by
    /// [`LagRule::Parsimonious`].
    pub search: SearchParams,
    /// Learning and evaluation.
    pub learn: LearnConfig,
    /// The shooting task's settings (its `kind` is ignored).
    pub shoot: TaskConfig,
    /// The passing task's settings (its `kind` is ignored).
    pub pass: TaskConfig,
}

impl Default for RunConfig {
    fn default() -> Self {
        Self {
            soccer: SoccerConfig::default(),
            explore: ExploreConfig::default(),
            // The smallest lag within 0.1 nats per output of the best: l = 2 for every object of
            // the world, where AIC alone takes `max_lag` (see the report's Table 1 notes). The
            // model keeps the search's order n and is refitted with the VARX-chosen past for an
            // accurate Kalman gain; its states come from the recursive Kalman predictor, which
            // also carries an object through missing views.
            search: SearchParams {
                lag_rule: LagRule::Parsimonious,
                past: PastRule::Arx,
                order_rule: OrderRule::Search,
                centre: Centring::Always,
                ..SearchParams::default()
            },
            learn: LearnConfig::default(),
            shoot: TaskConfig::of(TaskKind::Shoot),
            pass: TaskConfig::of(TaskKind::Pass),
        }
    }
}

impl RunConfig {
    /// The settings of task `kind`.
    #[must_use]
    pub fn task(&self, kind: TaskKind) -> TaskConfig {
        let base = match kind {
            TaskKind::Shoot => &self.shoot,
            TaskKind::Pass => &self.pass,
        };
        TaskConfig { kind, ..base.clone() }
    }

    /// Checks every setting before anything runs.
    pub fn validate(&self) -> Result<()> {
        self.soccer.validate()?;
        self.search.validate()?;
        self.learn.q.validate()?;
        self.shoot.validate()?;
        self.pass.validate()?;
        let longest = self.shoot.max_steps.max(self.pass.max_steps) as usize;
        check_steps("explore.episodes", self.explore.episodes, longest)?;
        check_hold("explore.hold", self.explore.hold)?;
        if !(0.0..=1.0).contains(&self.learn.eval_epsilon) {
            return Err(Error::InvalidConfig {
                field: "learn.eval_epsilon",
                reason: format!("must be in [0, 1], got {}", self.learn.eval_epsilon),
            });
        }
        if self.learn.eval_trials == 0 {
            return Err(Error::InvalidConfig {
                field: "learn.eval_trials",
                reason: "must be > 0".into(),
            });
        }
        if self.learn.episodes == 0 {
            return Err(Error::InvalidConfig {
                field: "learn.episodes",
                reason: "must be > 0".into(),
            });
        }
        if self.learn.select_every > 0 && self.learn.select_trials == 0 {
            return Err(Error::InvalidConfig {
                field: "learn.select_trials",
                reason: "must be > 0 when learn.select_every > 0 (0 turns selection off)".into(),
            });
        }
        Ok(())
    }
}

/// One logged step: the input that led to the observation, and the observation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LoggedStep {
    /// u(t) = a(t−1) as (v, φ); (0, 0) at the first step of an episode.
    pub u: [f64; 2],
    /// What the camera saw.
    pub features: Features,
}

/// The exploration log: one sequence of steps per episode.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ExplorationLog {
    /// Episodes, each a sequence of steps.
    pub episodes: Vec<Vec<LoggedStep>>,
}

impl ExplorationLog {
    /// Total number of logged steps.
    #[must_use]
    pub fn n_steps(&self) -> usize {
        self.episodes.iter().map(Vec::len).sum()
    }

    /// The in-view segments of `object` as identification data (segments shorter than
    /// `min_len` are left out).
    pub fn io_data(&self, object: Object, min_len: usize) -> Result<IoData> {
        let q = object.dim();
        let mut parts: Vec<(Vec<f64>, Vec<f64>)> = Vec::new();
        let mut flush = |u: &mut Vec<f64>, y: &mut Vec<f64>| {
            if u.len() / 2 >= min_len {
                parts.push((std::mem::take(u), std::mem::take(y)));
            } else {
                u.clear();
                y.clear();
            }
        };
        for episode in &self.episodes {
            let (mut u, mut y) = (Vec::new(), Vec::new());
            for step in episode {
                if let Some(f) = object.features(&step.features) {
                    u.extend_from_slice(&step.u);
                    y.extend(f.iter().map(|&v| f64::from(v)));
                } else {
                    flush(&mut u, &mut y);
                }
            }
            flush(&mut u, &mut y);
        }
        if parts.is_empty() {
            return Err(Error::Core(cvasoccer_core::Error::Empty(format!(
                "the {} was never in view for {min_len} consecutive steps during exploration",
                object.name()
            ))));
        }
        let views: Vec<(&[f64], &[f64])> =
            parts.iter().map(|(u, y)| (u.as_slice(), y.as_slice())).collect();
        Ok(IoData::from_row_major_segments(&views, 2, q)?)
    }
}

/// Runs `episodes` exploration episodes of `task` with held random actions; episode `e` uses
/// seed `seed + e`.
pub fn explore(
    soccer: &SoccerConfig,
    task: &TaskConfig,
    config: &ExploreConfig,
    seed: u64,
) -> Result<ExplorationLog> {
    check_hold("explore.hold", config.hold)?;
    let mut env = Task::new(soccer.clone(), task.clone(), seed)?;
    let mut policy = RandomWalk::with_hold(seed ^ 0xE1A0, config.hold[0], config.hold[1]);
    let mut log = ExplorationLog::default();
    for e in 0..config.episodes {
        let episode_seed = seed.wrapping_add(e as u64);
        env.reset(episode_seed)?;
        policy.reset(episode_seed ^ 0xE1A0);
        let mut steps = Vec::with_capacity(env.config().max_steps as usize + 1);
        let mut u = [0.0, 0.0];
        loop {
            steps.push(LoggedStep { u, features: *env.features() });
            let view = AgentView::of(env.soccer().world(), env.learner());
            let action = policy.act(&view);
            let t = env.step(action)?;
            u = action.input();
            if t.done() {
                break;
            }
        }
        log.episodes.push(steps);
    }
    Ok(log)
}

/// The identified model of each observed object.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObjectModels {
    /// (object, identification result), in the order of [`Object::observed_in`].
    pub models: Vec<(Object, Identification)>,
}

/// Shortest in-view segment used for identification.
pub const MIN_SEGMENT: usize = 12;

/// Identifies one model per object from the exploration log.
pub fn identify_objects(
    log: &ExplorationLog,
    objects: &[Object],
    search: &SearchParams,
) -> Result<ObjectModels> {
    let mut models = Vec::with_capacity(objects.len());
    for &object in objects {
        let data = log.io_data(object, MIN_SEGMENT)?;
        models.push((object, identify(&data, search)?));
    }
    Ok(ObjectModels { models })
}

/// Turns observations into the learner's input vectors, online.
#[derive(Debug, Clone)]
pub struct StateBuilder {
    kind: StateKind,
    objects: Vec<Object>,
    estimators: Vec<StateEstimator>,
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
    y: Vec<f64>,
    out: Vec<f64>,
}

/// Visibility flag of an object in view.
pub const FLAG_SEEN: f64 = 1.0;
/// Visibility flag of an object out of view whose state the model predicts (coasting).
pub const FLAG_PREDICTED: f64 = 0.5;
/// Visibility flag of an object out of view with no state.
pub const FLAG_LOST: f64 = 0.0;

/// What a visibility flag says.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum FlagKind {
    Seen,
    Predicted,
    Lost,
}

impl FlagKind {
    /// The kind of `flag` (nearest of [`FLAG_SEEN`], [`FLAG_PREDICTED`], [`FLAG_LOST`]).
    pub(crate) fn of(flag: f64) -> Self {
        if flag > 0.5 * (FLAG_SEEN + FLAG_PREDICTED) {
            FlagKind::Seen
        } else if flag > 0.5 * (FLAG_PREDICTED + FLAG_LOST) {
            FlagKind::Predicted
        } else {
            FlagKind::Lost
        }
    }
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

    /// The paper's method: the leading `max_dims` CVA states of every identified object.
    #[must_use]
    pub fn cva(models: &ObjectModels, max_dims: usize) -> Self {
        Self::with(
            StateKind::Cva,
            models.models.iter().map(|(o, _)| *o).collect(),
            models.models.iter().map(|(_, id)| id.model.estimator()).collect(),
            max_dims.max(1),
        )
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
        Ok(Self::with(
            StateKind::Cva,
            objects.iter().map(|(o, _)| *o).collect(),
            objects.iter().map(|(_, m)| m.estimator()).collect(),
            max_dims.max(1),
        ))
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
            max_dims,
            coast_steps: 0,
            hold_steps: 0,
            last_seen: Vec::new(),
            unseen: vec![0; n],
            y: Vec::with_capacity(GOAL_DIM),
            out: Vec::new(),
        };
        b.out = vec![0.0; b.dim()];
        b.last_seen = b.out.clone();
        b
    }

    /// Builds a vector of `kind` for the objects of `task` (at most `max_dims` states per
    /// object for [`StateKind::Cva`]).
    #[must_use]
    pub fn new(kind: StateKind, task: TaskKind, models: &ObjectModels, max_dims: usize) -> Self {
        match kind {
            StateKind::Current => Self::current(&Object::observed_in(task)),
            StateKind::Cva => Self::cva(models, max_dims),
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

    fn block_dim(&self, k: usize) -> usize {
        match self.kind {
            StateKind::Cva => self.estimators[k].state_dim().min(self.max_dims),
            StateKind::Current => match self.objects[k] {
                Object::Goal => GOAL_CURRENT.len(),
                o => o.dim(),
            },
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

    /// Forgets the past (start of an episode).
    pub fn reset(&mut self) {
        self.estimators.iter_mut().for_each(StateEstimator::reset);
        self.unseen.iter_mut().for_each(|c| *c = 0);
        self.out.iter_mut().for_each(|v| *v = 0.0);
    }

    /// The learner's vector after observing `features`, with `u` the command that led to them.
    pub fn push(&mut self, u: &[f64; 2], features: &Features) -> Result<&[f64]> {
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

    /// Replays the exploration log and returns every vector built (the quantiser's fitting data).
    pub fn replay(&mut self, log: &ExplorationLog) -> Result<Vec<Vec<f64>>> {
        let mut rows = Vec::with_capacity(log.n_steps());
        for episode in &log.episodes {
            self.reset();
            for step in episode {
                rows.push(self.push(&step.u, &step.features)?.to_vec());
            }
        }
        Ok(rows)
    }
}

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
            (Box::new(LinearTileQ::new(TileCoder::fit_rows(c, rows)?, n, q)?), None)
        }
        QuantizerKind::PerObject(c) => {
            let qz = quantize::ObjectQuantizer::fit(c, blocks, rows, &mut rng)?;
            (Box::new(TabularQ::new(qz.clone(), n, q)?), Some(Box::new(qz)))
        }
        QuantizerKind::ObjectBins(c) => {
            let qz = quantize::ObjectBinQuantizer::fit(c, blocks, rows)?;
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

fn cancelled(cancel: Option<&AtomicBool>) -> Result<()> {
    if cancel.is_some_and(|c| c.load(Ordering::Relaxed)) { Err(Error::Cancelled) } else { Ok(()) }
}

/// The greedy action with ties broken uniformly by `rng`, as the exploring policy breaks them
/// during training. (Breaking them by the lowest index instead sends every state the learner has
/// not told apart — unvisited cells all hold the initial value — to `Stop`, a policy it was never
/// trained on.)
fn greedy_action(learner: &dyn Learner, x: &[f64], rng: &mut ChaCha8Rng) -> Result<usize> {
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
    x.extend_from_slice(builder.push(&[0.0, 0.0], env.features())?);
    let repeat = decisions.repeat.max(1);
    let max_hold = decisions.max_hold.max(repeat);
    let sarsa = learn && learner.q_config().sarsa;
    // Sarsa picks the next decision's action before its update.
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
            let t = env.step(action)?;
            touched |= t.events.ball_touched[me];
            let now = builder.push(&action.input(), env.features())?;
            reward += t.reward;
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
            let terminal = outcome.is_some_and(|o| o != Outcome::Timeout);
            if sarsa {
                // A timeout is not a terminal state: it bootstraps on the action the learner
                // would take there.
                let b = if terminal { None } else { Some(learner.act(next, rng)?) };
                learner.update_sarsa(x, a, reward, b.map(|b| (next, b)))?;
                chosen = b.filter(|_| outcome.is_none());
            } else {
                let bootstrap = if terminal { None } else { Some(next) };
                learner.update(x, a, reward, bootstrap)?;
            }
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

/// Seed streams of one run, kept apart so that exploration, training and evaluation never
/// share an episode start.
const EXPLORE_STREAM: u64 = 1 << 40;
const TRAIN_STREAM: u64 = 2 << 40;
const EVAL_STREAM: u64 = 3 << 40;
const SELECT_STREAM: u64 = 4 << 40;

/// The seed of the first evaluation episode of run `seed` (episode i starts from this + i).
#[must_use]
pub const fn evaluation_seed(seed: u64) -> u64 {
    seed | EVAL_STREAM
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
    let log = explore(&config.soccer, &config.task(task), &config.explore, seed | EXPLORE_STREAM)?;
    let models = identify_objects(&log, &Object::observed_in(task), &config.search)?;
    Ok((log, models))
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
    let mut builder = StateBuilder::new(state, task, models, config.learn.max_state_dims)
        .coasting(config.learn.coast_steps)
        .holding(config.learn.hold_steps);
    let rows = builder.replay(log)?;
    let (mut learner, key) = fit_learner(&config.learn, task, &rows, &builder.blocks(), seed)?;
    let decisions = Decisions {
        repeat: config.learn.action_repeat,
        max_hold: config.learn.max_hold,
        key: if config.learn.hold_until_state_changes { key.as_deref() } else { None },
    };
    let mut env = Task::new(config.soccer.clone(), config.task(task), seed)?;
    let selection = config.learn.selection(seed | SELECT_STREAM);
    let train = train(
        &mut env,
        &mut builder,
        learner.as_mut(),
        &decisions,
        config.learn.episodes,
        config.learn.curve_points,
        seed | TRAIN_STREAM,
        selection.as_ref(),
        cancel,
    )?;
    let outcomes = evaluate(
        &mut env,
        &mut builder,
        learner.as_mut(),
        &decisions,
        config.learn.eval_trials,
        config.learn.eval_epsilon,
        evaluation_seed(seed),
        cancel,
    )?;
    let success_rate = outcomes.success_rate();
    let models = match state {
        StateKind::Cva => models
            .models
            .iter()
            .map(|(o, id)| (*o, id.model.lag(), id.model.order(), id.model.log_det_r()))
            .collect(),
        StateKind::Current => Vec::new(),
    };
    Ok(RunResult {
        task,
        state,
        seed,
        success_rate,
        outcomes,
        train,
        input_dim: builder.dim(),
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

//! The settings of a learning run: the objects, the state kinds and quantisers, exploration and
//! learning, and their checks.

use cvasoccer_core::cva::Centring;
use cvasoccer_core::order::{LagRule, OrderRule, PastRule, SearchParams};
use cvasoccer_core::rl::{BinConfig, KMeansConfig, QConfig, TileConfig};
use serde::{Deserialize, Serialize};

use crate::*;
use cvasoccer_sim::error::{Error, Result};
use cvasoccer_sim::perception::SoccerConfig;
use cvasoccer_sim::task::{
    TRUE_BALL_DIM, TRUE_GOAL_DIM, TRUE_ROBOT_DIM, TaskConfig, TaskKind, TrueState,
};
use cvasoccer_sim::vision::{BALL_DIM, Features, GOAL_DIM, ROBOT_DIM};

/// An object a robot observes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Object {
    /// The ball: (cx, cy, area, radius).
    #[serde(alias = "ball")]
    Ball,
    /// The goal: 4 corners, centre, area.
    #[serde(alias = "goal")]
    Goal,
    /// The other robot: (cx, cy, area, width, height).
    #[serde(alias = "robot")]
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

    /// The object's block of the true state `t` ([`TrueState`]).
    #[must_use]
    pub fn truth(self, t: &TrueState) -> &[f32] {
        match self {
            Object::Ball => &t.ball,
            Object::Goal => &t.goal,
            Object::Robot => &t.robot,
        }
    }

    /// Numbers in the object's block of the true state.
    #[must_use]
    pub const fn truth_dim(self) -> usize {
        match self {
            Object::Ball => TRUE_BALL_DIM,
            Object::Goal => TRUE_GOAL_DIM,
            Object::Robot => TRUE_ROBOT_DIM,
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

    /// The objects a learner of `task` observes: the ball, the goal and the passer when
    /// shooting, the ball and the receiver when passing.
    #[must_use]
    pub const fn observed_in(task: TaskKind) -> &'static [Object] {
        match task {
            TaskKind::Shoot => &[Object::Ball, Object::Goal, Object::Robot],
            TaskKind::Pass => &[Object::Ball, Object::Robot],
        }
    }
}

/// What the learner learns on: the paper's baseline, the CVA states, and the baselines that tell
/// what CVA adds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StateKind {
    /// The paper's baseline: the current image features as the paper had them, the position
    /// and size of each object (the goal by its centre and area).
    #[serde(alias = "Current")]
    Current,
    /// Every current image feature of each observed object (the goal's corners too).
    CurrentFull,
    /// [`StateKind::CurrentFull`] with last-seen memory: an object out of view keeps its last
    /// seen features (flagged) for as many steps as the CVA states coast
    /// ([`LearnConfig::coast_steps`]).
    Memory,
    /// The raw stacked past window p(t) of each object, [u(t), y(t), …, u(t−l+1), y(t−l+1)] over
    /// its identified lag l: the information the CVA states compress, uncompressed.
    Window,
    /// The concatenated CVA state estimates (the paper's method).
    #[serde(alias = "Cva")]
    Cva,
    /// The world's true state in the learner's frame ([`TrueState`]: the ball's position and
    /// velocity, the goal's position, the other robot's pose and speed), in view or not: no
    /// robot has it, so it is not in [`StateKind::ALL`]; it tells what a perfect state estimate
    /// would give the same learner.
    Truth,
}

impl StateKind {
    /// Every kind, the paper's baseline first and the CVA states last.
    pub const ALL: [StateKind; 5] = [
        StateKind::Current,
        StateKind::CurrentFull,
        StateKind::Memory,
        StateKind::Window,
        StateKind::Cva,
    ];

    /// Every kind a robot can build from its camera ([`StateKind::ALL`]) and the true state.
    pub const WITH_TRUTH: [StateKind; 6] = [
        StateKind::Current,
        StateKind::CurrentFull,
        StateKind::Memory,
        StateKind::Window,
        StateKind::Cva,
        StateKind::Truth,
    ];

    /// The two kinds of the paper's Table 2.
    pub const PAPER: [StateKind; 2] = [StateKind::Current, StateKind::Cva];

    /// Lowercase name.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            StateKind::Current => "current",
            StateKind::CurrentFull => "current_full",
            StateKind::Memory => "memory",
            StateKind::Window => "window",
            StateKind::Cva => "cva",
            StateKind::Truth => "truth",
        }
    }

    /// Its name in tables and plots ("current features", "CVA states", …).
    #[must_use]
    pub const fn label(self) -> &'static str {
        match self {
            StateKind::Current => "current features",
            StateKind::CurrentFull => "all current features",
            StateKind::Memory => "current + last seen",
            StateKind::Window => "past window",
            StateKind::Cva => "CVA states",
            StateKind::Truth => "true state",
        }
    }

    /// Whether the kind is built from the identified models (their states or lags).
    #[must_use]
    pub const fn uses_models(self) -> bool {
        matches!(self, StateKind::Window | StateKind::Cva)
    }

    /// The kind named `name` ([`StateKind::name`]).
    #[must_use]
    pub fn from_name(name: &str) -> Option<Self> {
        Self::WITH_TRUTH.into_iter().find(|k| k.name() == name)
    }
}

/// How the continuous vectors become Q-learning states.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum QuantizerKind {
    /// Per-dimension bins at quantiles of the exploration data (the baseline scheme).
    #[serde(alias = "bins")]
    Bins(BinConfig),
    /// Vector quantisation: k-means codewords on the standardised exploration vectors.
    #[serde(alias = "k_means")]
    KMeans(KMeansConfig),
    /// Tile coding with a linear Q function.
    #[serde(alias = "tiles")]
    Tiles(TileConfig),
    /// One k-means codebook per observed object; the state is the tuple of codewords.
    #[serde(alias = "per_object")]
    PerObject(cvasoccer_core::rl::objects::ObjectKMeansConfig),
    /// Per-object quantile bins on the leading dimensions of each object, plus "out of view".
    #[serde(alias = "object_bins")]
    ObjectBins(cvasoccer_core::rl::objects::ObjectBinsConfig),
    /// One scheme per task.
    #[serde(alias = "by_task")]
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

/// Errors naming `field` if an item of `items` is listed twice (`name` names it).
pub(crate) fn check_no_repeats<T: PartialEq>(
    field: &'static str,
    items: &[T],
    name: impl Fn(&T) -> String,
) -> Result<()> {
    match items.iter().enumerate().find(|(i, t)| items[..*i].contains(t)) {
        Some((_, t)) => {
            Err(Error::InvalidConfig { field, reason: format!("{} is listed twice", name(t)) })
        }
        None => Ok(()),
    }
}

/// Checks that an action hold `[lo, hi]` (steps) has `1 <= lo <= hi`.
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
    /// Quantisation of particular state kinds, in place of `quantizer`: under the protocol each
    /// kind has its own best resolution, chosen on the tuning seeds ([`TUNED_TILES`], the
    /// default). It applies while `quantizer` keeps its default; a `quantizer` set to anything
    /// else applies to every kind (a `per_state` other than the default beside it is refused).
    pub per_state: Vec<StateQuantizer>,
    /// Points of the learning curve (success rate over the episodes between them).
    pub curve_points: usize,
    /// The learner uses at most this many leading canonical states of each object's model (the
    /// CVA states come ordered by canonical correlation: the paper's "priority of the state
    /// vectors"). Default 3: passing with Sarsa(λ 0.9), seeds 1–20, 71.0 % against 66.4 % with 4
    /// (seeds 1–10: 70.4 against 66.7; 11–20: 71.5 against 66.0).
    pub max_state_dims: usize,
    /// Leading CVA states of one object's model in place of `max_state_dims` (`None`: that).
    pub state_dims: ObjectStateDims,
    /// The learner decides every `action_repeat` steps and holds its action in between (≥ 1).
    /// One camera frame moves the image by a fraction of a pixel, so a decision per frame gives
    /// Q-learning differences it cannot resolve (what the CVA estimators measure in between:
    /// [`LearnConfig::estimator_frames`]). Default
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
    /// Which camera frames a CVA estimator measures: only those the learner decides at (the
    /// default, [`EstimatorFrames::Decisions`]: the frames the current features see), the
    /// Kalman time update alone between them with the gain of that rhythm, or every one
    /// ([`EstimatorFrames::Every`], the paper's: its past window is of consecutive frames).
    /// Memory (a held block, [`StateKind::Memory`] or `hold_steps`) follows it too: at the
    /// decision frames it holds the last block seen at one, so that every kind but the raw
    /// window sees the same images. The other kinds ignore it. Tuning seeds 101–120, CVA
    /// states, decisions / every (%): default shooting 82.7 / 84.7, passing 79.4 / 76.9;
    /// anticipation shooting 62.0 / 62.4, passing 77.0 / 77.0 (level on average, +0.03), for
    /// two thirds of a run's time.
    pub estimator_frames: EstimatorFrames,
    /// Both state kinds hold an object's last seen block through up to this many consecutive
    /// steps out of view (see [`StateBuilder::holding`]): memory without a model, an ablation of
    /// `coast_steps`, which takes precedence for CVA states. 0 (the default) holds nothing.
    pub hold_steps: u32,
    /// How a [`StateKind::Truth`] learner sees each object's true block: always (the default,
    /// the reference), or only as its camera would ([`TruthView`]). The other kinds ignore it.
    pub truth_view: TruthViews,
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

/// How a [`StateKind::Truth`] learner sees one object's true block ([`LearnConfig::truth_view`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TruthView {
    /// At every step, in view or not: what a perfect estimator would give.
    #[default]
    Always,
    /// Only while the learner's camera sees the object; out of view the block is zeros with the
    /// flag 0: perfect current features.
    InView,
    /// As [`TruthView::InView`], but out of view the block holds the last value seen (flag ½)
    /// until the object comes back: perfect current features with a perfect memory. Never
    /// seen since the episode began, it is zeros with the flag 0.
    Held,
}

/// Which camera frames a CVA estimator, or memory's held block, measures
/// ([`LearnConfig::estimator_frames`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EstimatorFrames {
    /// Every frame: the learner looks at every step, whether it decides there or not (the
    /// paper's reading).
    Every,
    /// Only the frames the learner decides at (every [`LearnConfig::action_repeat`] steps, an
    /// episode's last, and each frame while an estimator starts, [`StateBuilder::starting`]):
    /// between them each estimator makes the Kalman time update alone ([`StateBuilder::skip`]),
    /// and at them it corrects with the steady-state gain of that rhythm
    /// ([`cvasoccer_core::model::StateSpaceModel::estimator_measuring_every`]; the every-frame
    /// gain K, measuring one frame in three, lets the estimate drift off or diverge). Memory
    /// holds the last block seen at a measured frame, its hold counted in steps. The learner
    /// then sees the images the current features see, at their camera cost. With
    /// [`LearnConfig::hold_until_state_changes`] every frame after a hold's first
    /// `action_repeat` is a possible decision, and every frame is measured.
    #[default]
    Decisions,
}

/// The number of leading CVA states the learner takes of each object's model
/// ([`LearnConfig::state_dims`]; `None`: [`LearnConfig::max_state_dims`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ObjectStateDims {
    /// The ball.
    pub ball: Option<usize>,
    /// The goal.
    pub goal: Option<usize>,
    /// The other robot.
    pub robot: Option<usize>,
}

impl ObjectStateDims {
    /// The count of `object`, if set.
    #[must_use]
    pub const fn of(&self, object: Object) -> Option<usize> {
        match object {
            Object::Ball => self.ball,
            Object::Goal => self.goal,
            Object::Robot => self.robot,
        }
    }
}

/// [`TruthView`] of each object.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TruthViews {
    /// The ball.
    pub ball: TruthView,
    /// The goal.
    pub goal: TruthView,
    /// The other robot.
    pub robot: TruthView,
}

impl TruthViews {
    /// Every object seen as `view`.
    #[must_use]
    pub const fn all(view: TruthView) -> Self {
        Self { ball: view, goal: view, robot: view }
    }

    /// The view of `object`.
    #[must_use]
    pub const fn of(&self, object: Object) -> TruthView {
        match object {
            Object::Ball => self.ball,
            Object::Goal => self.goal,
            Object::Robot => self.robot,
        }
    }
}

/// The quantisation of one state kind (see [`LearnConfig::per_state`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StateQuantizer {
    /// The state kind.
    pub state: StateKind,
    /// Its scheme (may differ by task with `ByTask`).
    pub quantizer: QuantizerKind,
}

/// Tiles per dimension of each state kind's tile coder, (shooting, passing), chosen under the
/// protocol: on tuning seeds 101–104 in the anticipation setting, every kind with the same
/// grid (3, 4, 6 and 8 tiles shooting; 4 and 8 passing) and the same budget (4500 training
/// episodes, 500 greedy trials), the resolution with the best mean success. The figures:
/// `docs/experiments.md`, "The protocol's choice".
pub const TUNED_TILES: [(StateKind, usize, usize); 6] = [
    (StateKind::Current, 4, 4),
    (StateKind::CurrentFull, 4, 4),
    (StateKind::Memory, 3, 4),
    (StateKind::Window, 3, 4),
    (StateKind::Cva, 8, 4),
    (StateKind::Truth, 4, 4),
];

/// Weights per action of every state kind's tile coder, (shooting, passing); a coder whose grids
/// have more tiles hashes them into these. Chosen on tuning seeds, every kind with the same
/// table: passing with 2²⁰ weights against 2¹⁶, seeds 117–140, current and CVA states in both
/// settings, +0.80 ± 0.39 points over 96 paired runs, every row ahead; shooting lost 2.7
/// points in the anticipation setting with 2²⁰ (seeds 101–112), so it keeps 2¹⁶, whose
/// collisions share values between far-apart tiles. The figures: `docs/experiments.md`, "The
/// tile coder's capacity".
pub const TUNED_MEMORY: (usize, usize) = (1 << 16, 1 << 20);

/// [`LearnConfig::per_state`]'s default: [`TUNED_TILES`] as 8 tilings of tile coding, in
/// tables of [`TUNED_MEMORY`] weights.
#[must_use]
pub fn tuned_per_state() -> Vec<StateQuantizer> {
    let tiles = |n, memory_size| {
        Box::new(QuantizerKind::Tiles(TileConfig {
            tiles_per_dim: n,
            memory_size,
            ..TileConfig::default()
        }))
    };
    let (shoot_memory, pass_memory) = TUNED_MEMORY;
    TUNED_TILES
        .iter()
        .map(|&(state, shoot, pass)| StateQuantizer {
            state,
            quantizer: QuantizerKind::ByTask {
                shoot: tiles(shoot, shoot_memory),
                pass: tiles(pass, pass_memory),
            },
        })
        .collect()
}

impl LearnConfig {
    /// The settings a learner on `state` uses: these, with the quantiser of `state` from
    /// [`LearnConfig::per_state`] if it has one and `quantizer` keeps its default.
    #[must_use]
    pub fn for_state(&self, state: StateKind) -> LearnConfig {
        let mut c = self.clone();
        if self.quantizer == QuantizerKind::default()
            && let Some(q) = self.per_state.iter().find(|q| q.state == state)
        {
            c.quantizer = q.quantizer.clone();
        }
        c
    }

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
            per_state: tuned_per_state(),
            curve_points: 20,
            max_state_dims: 3,
            state_dims: ObjectStateDims::default(),
            action_repeat: 3,
            hold_until_state_changes: false,
            max_hold: 30,
            eval_epsilon: 0.0,
            coast_steps: 60,
            estimator_frames: EstimatorFrames::Decisions,
            hold_steps: 0,
            truth_view: TruthViews::default(),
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
                // The learners gained nothing from a longer past (the notebook's p = 20 study):
                // every record keeps p̂.
                short_record: 0,
                ..SearchParams::default()
            },
            learn: LearnConfig::default(),
            shoot: TaskConfig::of(TaskKind::Shoot),
            pass: TaskConfig::of(TaskKind::Pass),
        }
    }
}

impl RunConfig {
    /// The defaults in the anticipation setting of both tasks ([`TaskConfig::anticipation`]).
    #[must_use]
    pub fn anticipation() -> Self {
        Self::default().in_anticipation()
    }

    /// These settings with both tasks in the anticipation setting ([`TaskConfig::anticipation`]).
    #[must_use]
    pub fn in_anticipation(self) -> Self {
        Self {
            shoot: TaskConfig::anticipation(TaskKind::Shoot),
            pass: TaskConfig::anticipation(TaskKind::Pass),
            ..self
        }
    }

    /// The paper's recipe end to end: its lag rule, the literal CVA with the lag search's own
    /// past, the window estimator, one-step Watkins Q-learning (λ = 0, traces cut), every one
    /// of the n* states of each model, no coasting (an object out of view restarts its
    /// estimator), and every frame measured. The rest (exploration, quantiser, training length)
    /// as the defaults.
    #[must_use]
    pub fn paper() -> Self {
        // No refit, so no short-record rule; written out as the run's own default has it.
        let search = SearchParams { short_record: 0, ..SearchParams::paper() };
        let mut c = Self { search, ..Self::default() };
        c.learn.q.sarsa = false;
        c.learn.q.lambda = 0.0;
        c.learn.q.cut_traces = true;
        c.learn.max_state_dims = 1000;
        c.learn.coast_steps = 0;
        c.learn.estimator_frames = EstimatorFrames::Every;
        c
    }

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
        let states: Vec<StateKind> = self.learn.per_state.iter().map(|q| q.state).collect();
        check_no_repeats("learn.per_state", &states, |k| k.name().to_owned())?;
        if self.learn.quantizer != QuantizerKind::default()
            && !self.learn.per_state.is_empty()
            && self.learn.per_state != tuned_per_state()
        {
            return Err(Error::InvalidConfig {
                field: "learn.per_state",
                reason: "a learn.quantizer of its own applies to every state kind; set either it \
                         or learn.per_state, not both"
                    .into(),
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
        for (o, d) in [
            ("ball", self.learn.state_dims.ball),
            ("goal", self.learn.state_dims.goal),
            ("robot", self.learn.state_dims.robot),
        ] {
            if d == Some(0) {
                return Err(Error::InvalidConfig {
                    field: "learn.state_dims",
                    reason: format!("the {o}'s state count must be >= 1 or null, got 0"),
                });
            }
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

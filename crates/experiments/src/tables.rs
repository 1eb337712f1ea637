//! The paper's experiments: Table 1 (identified dimensions in simulation), Table 2 (success
//! rates, current features against CVA states), Table 3 (identification with the noisy camera
//! from both robots' viewpoints, and the model swap) and Fig. 5 (one-step prediction errors).
//!
//! Every function takes an explicit seed, returns a plain serialisable result and honours an
//! optional cancel flag. Seeds run in parallel on the current rayon pool; each run draws only
//! from generators seeded from its own seed, so the results do not depend on the thread count.

use std::sync::atomic::AtomicBool;

use cvasoccer_core::cva::IoData;
use cvasoccer_core::order::{Identification, SearchParams, identify};
use indicatif::ProgressBar;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::{
    ExplorationLog, LoggedStep, MIN_SEGMENT, Object, Outcomes, RunConfig, RunResult, StateKind,
    cancelled, explore_and_identify, learn_with,
};
use cvasoccer_sim::agents::{Agent, AgentView, MoveToBall, Passer, RandomWalk};
use cvasoccer_sim::camera::NoiseMode;
use cvasoccer_sim::error::{Error, Result};
use cvasoccer_sim::perception::{Soccer, SoccerConfig, Viewers};
use cvasoccer_sim::robot::Action;
use cvasoccer_sim::scene::Pose2;
use cvasoccer_sim::task::{TaskKind, add_feature_noise};
use cvasoccer_sim::world::{NUM_ROBOTS, PASSER, SHOOTER};

// ------------------------------------------------------------------------------------------------
// Identification summaries

/// One identified model, as the paper's tables show it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelRow {
    /// What was identified ("goal", "ball", "random walk", …).
    pub agent: String,
    /// Lag l.
    pub lag: usize,
    /// Order n.
    pub order: usize,
    /// log|R̂| of the standardised outputs (what the lag and order search uses).
    pub log_det_r: f64,
    /// log|R̂| in pixel units (areas in pixels²): the scale of the paper's tables.
    pub log_det_r_pixels: f64,
    /// The criterion (AIC by default) of the chosen (l, n) in the search.
    pub aic: f64,
    /// The lag of the smallest criterion in the search table: what
    /// [`LagRule::CommonSample`](cvasoccer_core::order::LagRule::CommonSample) would take.
    #[serde(default)]
    pub min_criterion_lag: usize,
    /// Effective sample count N − k − l + 1 summed over segments.
    pub n_eff: usize,
    /// Output channels dropped as constant.
    pub dropped_outputs: Vec<usize>,
}

impl ModelRow {
    /// Summarises `id`, identified on `data`.
    pub fn of(agent: &str, id: &Identification, data: &IoData) -> Result<Self> {
        let m = &id.model;
        // The lag search's own row: the paper's (l, n), AIC and log|R̂|.
        let row = id.table.iter().find(|r| r.lag == id.search_lag && r.order == id.search_order);
        let aic = row.map_or(f64::NAN, |r| r.criterion);
        let min_criterion_lag = id.criterion_minimum().map_or(0, |r| r.lag);
        let cov = m.one_step_error_covariance(data)?;
        Ok(Self {
            agent: agent.to_owned(),
            lag: id.search_lag,
            order: id.search_order,
            log_det_r: row.map_or(m.log_det_r(), |r| r.log_det_r),
            log_det_r_pixels: log_det_kept(cov.nrows(), |i, j| cov[(i, j)], m.dropped_outputs()),
            aic,
            min_criterion_lag,
            n_eff: row.map_or(m.n_eff(), |r| r.n_eff),
            dropped_outputs: m.dropped_outputs().to_vec(),
        })
    }
}

/// log det of the covariance restricted to the channels not in `dropped` (Cholesky; −∞ if it is
/// not positive definite).
fn log_det_kept(dim: usize, cov: impl Fn(usize, usize) -> f64, dropped: &[usize]) -> f64 {
    let keep: Vec<usize> = (0..dim).filter(|i| !dropped.contains(i)).collect();
    let n = keep.len();
    let mut a = vec![0.0; n * n];
    for (i, &ki) in keep.iter().enumerate() {
        for (j, &kj) in keep.iter().enumerate() {
            a[i * n + j] = cov(ki, kj);
        }
    }
    // In-place Cholesky: log det = 2 Σ log L_ii.
    let mut log_det = 0.0;
    for j in 0..n {
        let mut d = a[j * n + j];
        for k in 0..j {
            d -= a[j * n + k] * a[j * n + k];
        }
        if d.is_nan() || d <= 0.0 {
            return f64::NEG_INFINITY;
        }
        let l = d.sqrt();
        a[j * n + j] = l;
        log_det += 2.0 * l.ln();
        for i in j + 1..n {
            let mut s = a[i * n + j];
            for k in 0..j {
                s -= a[i * n + k] * a[j * n + k];
            }
            a[i * n + j] = s / l;
        }
    }
    log_det
}

/// Trace of the one-step prediction error covariance (pixels²): the mean squared error summed
/// over the channels.
fn mse(dim: usize, cov: impl Fn(usize, usize) -> f64) -> f64 {
    (0..dim).map(|i| cov(i, i)).sum()
}

/// A paper's table row (l, n, log|R̂|, AIC).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PaperRow {
    /// Lag l.
    pub lag: usize,
    /// Order n.
    pub order: usize,
    /// log|R̂|.
    pub log_det_r: f64,
    /// AIC.
    pub aic: f64,
}

const fn paper(lag: usize, order: usize, log_det_r: f64, aic: f64) -> PaperRow {
    PaperRow { lag, order, log_det_r, aic }
}

// ------------------------------------------------------------------------------------------------
// Observing another robot

/// What the observed robot does while the observer explores (Table 1's last two rows).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum OtherBehaviour {
    /// Held random actions.
    RandomWalk,
    /// Drives to the ball and pushes it.
    MoveToBall,
}

/// Settings of the other-robot exploration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct AgentExploreConfig {
    /// Episodes.
    pub episodes: usize,
    /// Steps per episode.
    pub steps: usize,
    /// The observer's random actions are held for `hold[0]..=hold[1]` steps.
    pub hold: [u32; 2],
    /// Measurement noise (pixels) on the observer's features, see
    /// [`cvasoccer_sim::task::add_feature_noise`].
    pub feature_noise: f32,
}

impl AgentExploreConfig {
    /// Checks the settings (`field` names them in errors): episodes and steps positive and
    /// within [`super::MAX_LOGGED_STEPS`] together, a valid hold, a finite non-negative noise.
    ///
    /// # Errors
    /// [`Error::InvalidConfig`] naming the first bad setting.
    pub fn validate(&self, field: &'static str) -> Result<()> {
        super::check_steps(field, self.episodes, self.steps)?;
        super::check_hold(field, self.hold)?;
        cvasoccer_sim::config::non_negative(field, self.feature_noise)
    }
}

impl Default for AgentExploreConfig {
    fn default() -> Self {
        Self {
            episodes: 120,
            steps: 150,
            hold: [2, 8],
            feature_noise: cvasoccer_sim::task::TaskConfig::default().feature_noise,
        }
    }
}

/// The shooter (observer) explores with held random actions while the passer behaves as
/// `behaviour`; logs the observer's input and camera features. Each episode starts with the
/// other robot 0.9–1.5 m ahead of the observer, in view, and the ball beyond it.
pub fn explore_other(
    soccer: &SoccerConfig,
    behaviour: OtherBehaviour,
    config: &AgentExploreConfig,
    seed: u64,
    cancel: Option<&AtomicBool>,
) -> Result<ExplorationLog> {
    super::check_hold("agents.hold", config.hold)?;
    let mut world = Soccer::new(soccer.clone(), seed)?;
    let robot = soccer.world.robot.clone();
    let mut log = ExplorationLog::default();
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x07E5);
    for e in 0..config.episodes {
        cancelled(cancel)?;
        let episode_seed = seed.wrapping_add(e as u64);
        world.reset(episode_seed)?;
        place_pair(&mut world, &mut rng)?;
        let mut observer =
            RandomWalk::with_hold(episode_seed ^ 0xA11, config.hold[0], config.hold[1]);
        let mut other: Box<dyn Agent> = match behaviour {
            OtherBehaviour::RandomWalk => {
                Box::new(RandomWalk::with_hold(episode_seed ^ 0xB22, 5, 20))
            }
            OtherBehaviour::MoveToBall => Box::new(MoveToBall::new(robot.clone())),
        };
        let mut steps = Vec::with_capacity(config.steps);
        let mut noise = ChaCha8Rng::seed_from_u64(episode_seed ^ 0x0B5E_4015);
        let mut u = [0.0, 0.0];
        for _ in 0..config.steps {
            let f = world.features(SHOOTER).copied().unwrap_or_default();
            let f = add_feature_noise(&f, config.feature_noise, &mut noise);
            steps.push(LoggedStep { u, features: f });
            let a0 = observer.act(&AgentView::of(world.world(), SHOOTER));
            let a1 = other.act(&AgentView::of(world.world(), PASSER));
            world.step([a0, a1], Viewers::Only(SHOOTER))?;
            u = a0.input();
        }
        log.episodes.push(steps);
    }
    Ok(log)
}

/// Places the shooter in the own half facing +x, the passer 0.9–1.5 m ahead of it and the ball
/// 0.5–1.0 m beyond the passer.
fn place_pair(world: &mut Soccer, rng: &mut ChaCha8Rng) -> Result<()> {
    let field = world.config().world.field.clone();
    let (hl, hw) = (field.length / 2.0 - 0.4, field.width / 2.0 - 0.4);
    let mut last = None;
    for _ in 0..200 {
        let sx = rng.random_range(-hl..=0.0);
        let sy = rng.random_range(-hw * 0.6..=hw * 0.6);
        let h = rng.random_range(-0.4_f32..=0.4);
        let d = rng.random_range(0.9_f32..=1.5);
        let b = h + rng.random_range(-0.35_f32..=0.35);
        let (px, py) = (sx + d * b.cos(), sy + d * b.sin());
        let ph = rng.random_range(-std::f32::consts::PI..std::f32::consts::PI);
        let db = rng.random_range(0.5_f32..=1.0);
        let bb = rng.random_range(-std::f32::consts::PI..std::f32::consts::PI);
        let ball = [px + db * bb.cos(), py + db * bb.sin()];
        let robots = [Pose2::new(sx, sy, h), Pose2::new(px, py, ph)];
        match world.world_mut().place(ball, [0.0, 0.0], robots) {
            Ok(()) => return world.observe(Viewers::All),
            Err(e) => last = Some(e),
        }
    }
    Err(last
        .unwrap_or(Error::InvalidConfig { field: "placement", reason: "no valid start".into() }))
}

// ------------------------------------------------------------------------------------------------
// Table 1

/// Settings of Table 1.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Table1Config {
    /// World, exploration (ball and goal rows) and identification settings.
    pub run: RunConfig,
    /// Exploration with another robot in view (the robot rows).
    pub agents: AgentExploreConfig,
    /// The table once more, with the observer's random actions held `short_hold[0]..=
    /// short_hold[1]` steps (in all four rows) instead of `run.explore.hold` and `agents.hold`;
    /// `None` skips it. Default 1–3 steps: the goal's lag depends on how long exploratory
    /// actions are held (see [`Table1::short_hold_rows`]).
    pub short_hold: Option<[u32; 2]>,
}

impl Default for Table1Config {
    fn default() -> Self {
        Self {
            run: RunConfig::default(),
            agents: AgentExploreConfig::default(),
            short_hold: Some([1, 3]),
        }
    }
}

impl Table1Config {
    /// Checks every setting before anything runs.
    ///
    /// # Errors
    /// [`Error::InvalidConfig`] naming the first bad setting.
    pub fn validate(&self) -> Result<()> {
        self.run.validate()?;
        self.agents.validate("table1.agents")?;
        if let Some(hold) = self.short_hold {
            super::check_hold("table1.short_hold", hold)?;
        }
        Ok(())
    }
}

/// One evaluated (lag, order, log|R̂|, criterion) of a search.
pub type SearchPoint = (usize, usize, f64, f64);

/// Table 1: identified dimensions of the goal, the ball, a random-walk and a move-to-ball robot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Table1 {
    /// Our rows: goal, ball, random walk, move to the ball.
    pub rows: Vec<ModelRow>,
    /// The paper's rows, in the same order.
    pub paper: Vec<PaperRow>,
    /// Search curves: (agent, [(lag, order, log|R̂|, criterion)]) for the plots.
    pub search: Vec<(String, Vec<SearchPoint>)>,
    /// The same rows from explorations whose actions are held [`Table1Config::short_hold`]
    /// steps (empty if that is `None`). The goal's image moves only with the observer's own
    /// actions; while an action is held, the goal's last image displacement predicts the next,
    /// which a second lag lets a linear model use. With actions held 1–3 steps the goal takes the
    /// paper's l = 1 and the ball keeps l = 2.
    #[serde(default)]
    pub short_hold_rows: Vec<ModelRow>,
    /// The hold (steps) of `short_hold_rows`' explorations.
    #[serde(default)]
    pub short_hold: Option<[u32; 2]>,
}

/// The paper's Table 1.
pub const PAPER_TABLE1: [PaperRow; 4] = [
    paper(1, 2, -0.001, 121.0),
    paper(2, 4, 0.232, 138.0),
    paper(3, 6, 1.22, 232.0),
    paper(3, 6, -0.463, 79.0),
];

fn search_curve(id: &Identification) -> Vec<SearchPoint> {
    id.table.iter().map(|r| (r.lag, r.order, r.log_det_r, r.criterion)).collect()
}

fn identify_row(
    agent: &str,
    log: &ExplorationLog,
    object: Object,
    search: &SearchParams,
) -> Result<(ModelRow, Identification)> {
    let data = log.io_data(object, MIN_SEGMENT)?;
    let id = identify(&data, search)?;
    Ok((ModelRow::of(agent, &id, &data)?, id))
}

/// Runs Table 1 with `seed`.
pub fn table1(config: &Table1Config, seed: u64, cancel: Option<&AtomicBool>) -> Result<Table1> {
    config.validate()?;
    let mut rows = Vec::new();
    let mut search = Vec::new();
    for (row, id) in table1_rows(&config.run, &config.agents, seed, cancel)? {
        search.push((row.agent.clone(), search_curve(&id)));
        rows.push(row);
    }
    let short_hold_rows = match config.short_hold {
        Some(hold) => {
            let mut run = config.run.clone();
            run.explore.hold = hold;
            let agents = AgentExploreConfig { hold, ..config.agents.clone() };
            table1_rows(&run, &agents, seed, cancel)?.into_iter().map(|(row, _)| row).collect()
        }
        None => Vec::new(),
    };
    let short_hold = config.short_hold;
    Ok(Table1 { rows, paper: PAPER_TABLE1.to_vec(), search, short_hold_rows, short_hold })
}

/// Table 1's four identifications: goal, ball, random walk, move to the ball.
fn table1_rows(
    run: &RunConfig,
    agents: &AgentExploreConfig,
    seed: u64,
    cancel: Option<&AtomicBool>,
) -> Result<Vec<(ModelRow, Identification)>> {
    let log = super::explore(
        &run.soccer,
        &cvasoccer_sim::task::TaskConfig::of(TaskKind::Shoot),
        &run.explore,
        seed | super::EXPLORE_STREAM,
    )?;
    cancelled(cancel)?;
    let jobs: [(&str, Option<OtherBehaviour>, Object); 4] = [
        ("goal", None, Object::Goal),
        ("ball", None, Object::Ball),
        ("random walk", Some(OtherBehaviour::RandomWalk), Object::Robot),
        ("move to the ball", Some(OtherBehaviour::MoveToBall), Object::Robot),
    ];
    let results: Vec<Result<(ModelRow, Identification)>> = jobs
        .par_iter()
        .map(|&(name, behaviour, object)| match behaviour {
            None => identify_row(name, &log, object, &run.search),
            Some(b) => {
                let other = explore_other(&run.soccer, b, agents, seed ^ 0x7AB1E1, cancel)?;
                identify_row(name, &other, object, &run.search)
            }
        })
        .collect();
    results.into_iter().collect()
}

// ------------------------------------------------------------------------------------------------
// Table 2

/// Settings of Table 2.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Table2Config {
    /// The settings of every run.
    pub run: RunConfig,
    /// Number of seeds (runs per task and state kind).
    pub seeds: usize,
    /// First seed.
    pub first_seed: u64,
    /// The tasks.
    pub tasks: Vec<TaskKind>,
}

/// Most learning seeds one Table 2 may ask for.
pub const MAX_SEEDS: usize = 100_000;

impl Table2Config {
    /// Checks every setting before anything runs: seeds in 1..=[`MAX_SEEDS`] and one task at
    /// least, each at most once (an empty table would read as a finished run).
    ///
    /// # Errors
    /// [`Error::InvalidConfig`] naming the first bad setting.
    pub fn validate(&self) -> Result<()> {
        self.run.validate()?;
        if self.seeds == 0 || self.seeds > MAX_SEEDS {
            return Err(Error::InvalidConfig {
                field: "table2.seeds",
                reason: format!("must be in 1..={MAX_SEEDS}, got {}", self.seeds),
            });
        }
        if self.first_seed.checked_add(self.seeds as u64).is_none() {
            return Err(Error::InvalidConfig {
                field: "table2.first_seed",
                reason: format!("{} + {} seeds overflows", self.first_seed, self.seeds),
            });
        }
        if self.tasks.is_empty() {
            return Err(Error::InvalidConfig {
                field: "table2.tasks",
                reason: "must name at least one task".into(),
            });
        }
        for (i, t) in self.tasks.iter().enumerate() {
            if self.tasks[..i].contains(t) {
                return Err(Error::InvalidConfig {
                    field: "table2.tasks",
                    reason: format!("{t:?} is listed twice"),
                });
            }
        }
        Ok(())
    }
}

impl Default for Table2Config {
    fn default() -> Self {
        Self { run: RunConfig::default(), seeds: 10, first_seed: 1, tasks: TaskKind::ALL.to_vec() }
    }
}

/// Success rates of one task and state kind over the seeds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Table2Cell {
    /// The task.
    pub task: TaskKind,
    /// The state kind.
    pub state: StateKind,
    /// Success rate of each seed, in seed order.
    pub success: Vec<f64>,
    /// Mean over the seeds.
    pub mean: f64,
    /// Sample standard deviation over the seeds (0 for one seed).
    pub std: f64,
    /// Mean learning curve over the seeds: (episodes, success rate of the block).
    pub curve: Vec<(usize, f64)>,
    /// Mean wall time of a run's learning and evaluation (s).
    pub seconds: f64,
    /// How the evaluation trials of all seeds ended.
    #[serde(default)]
    pub outcomes: Outcomes,
}

/// Table 2: success of shooting and passing with current features and with CVA states.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Table2 {
    /// One cell per task and state kind.
    pub cells: Vec<Table2Cell>,
    /// Every run.
    pub runs: Vec<RunResult>,
    /// The paper's success rates (%): (task, current, CVA).
    pub paper: Vec<(TaskKind, f64, f64)>,
}

impl Table2 {
    /// The cell of `task` and `state`.
    #[must_use]
    pub fn cell(&self, task: TaskKind, state: StateKind) -> Option<&Table2Cell> {
        self.cells.iter().find(|c| c.task == task && c.state == state)
    }
}

/// The paper's Table 2 (%).
pub const PAPER_TABLE2: [(TaskKind, f64, f64); 2] =
    [(TaskKind::Shoot, 10.2, 78.5), (TaskKind::Pass, 9.8, 53.2)];

/// Mean and sample standard deviation.
#[must_use]
pub fn mean_std(v: &[f64]) -> (f64, f64) {
    if v.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    if v.len() < 2 {
        return (mean, 0.0);
    }
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, var.sqrt())
}

/// Runs Table 2: for every task and seed, one exploration and identification, then one learning
/// run per state kind on it. `progress` (if any) ticks once per finished run.
pub fn table2(
    config: &Table2Config,
    progress: Option<&ProgressBar>,
    cancel: Option<&AtomicBool>,
) -> Result<Table2> {
    config.validate()?;
    let jobs: Vec<(TaskKind, u64)> = config
        .tasks
        .iter()
        .flat_map(|&t| (0..config.seeds as u64).map(move |s| (t, config.first_seed + s)))
        .collect();
    let results: Vec<Result<Vec<(RunResult, f64)>>> = jobs
        .par_iter()
        .map(|&(task, seed)| {
            cancelled(cancel)?;
            let (log, models) = explore_and_identify(&config.run, task, seed)?;
            let mut out = Vec::new();
            for state in StateKind::ALL {
                let t = std::time::Instant::now();
                let r = learn_with(&config.run, task, state, seed, &log, &models, cancel)?;
                out.push((r, t.elapsed().as_secs_f64()));
                if let Some(p) = progress {
                    p.inc(1);
                }
            }
            Ok(out)
        })
        .collect();
    let mut runs = Vec::new();
    let mut seconds = Vec::new();
    for r in results {
        for (run, s) in r? {
            runs.push(run);
            seconds.push(s);
        }
    }
    let mut cells = Vec::new();
    for &task in &config.tasks {
        for state in StateKind::ALL {
            let idx: Vec<usize> = (0..runs.len())
                .filter(|&i| runs[i].task == task && runs[i].state == state)
                .collect();
            let success: Vec<f64> = idx.iter().map(|&i| runs[i].success_rate).collect();
            let (mean, std) = mean_std(&success);
            let curve = mean_curve(idx.iter().map(|&i| &runs[i].train.curve[..]));
            let secs = idx.iter().map(|&i| seconds[i]).sum::<f64>() / idx.len().max(1) as f64;
            let mut outcomes = Outcomes::default();
            idx.iter().for_each(|&i| outcomes.add(&runs[i].outcomes));
            cells.push(Table2Cell {
                task,
                state,
                success,
                mean,
                std,
                curve,
                seconds: secs,
                outcomes,
            });
        }
    }
    Ok(Table2 { cells, runs, paper: PAPER_TABLE2.to_vec() })
}

fn mean_curve<'a>(curves: impl Iterator<Item = &'a [(usize, f64)]>) -> Vec<(usize, f64)> {
    let mut acc: Vec<(usize, f64)> = Vec::new();
    let mut n = 0usize;
    for c in curves {
        if acc.is_empty() {
            acc = c.to_vec();
        } else {
            for (a, b) in acc.iter_mut().zip(c) {
                a.1 += b.1;
            }
        }
        n += 1;
    }
    acc.iter_mut().for_each(|a| a.1 /= n.max(1) as f64);
    acc
}

// ------------------------------------------------------------------------------------------------
// Table 3 and the model swap

/// Settings of Table 3.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Table3Config {
    /// World and identification settings; the camera is switched to [`NoiseMode::Real`].
    pub run: RunConfig,
    /// Episodes (both robots move, both cameras record).
    pub episodes: usize,
    /// Steps per episode.
    pub steps: usize,
    /// Measurement noise (pixels) on both robots' features, on top of the noisy camera.
    pub feature_noise: f32,
}

impl Table3Config {
    /// Checks every setting before anything runs.
    ///
    /// # Errors
    /// [`Error::InvalidConfig`] naming the first bad setting.
    pub fn validate(&self) -> Result<()> {
        self.run.validate()?;
        super::check_steps("table3", self.episodes, self.steps)?;
        cvasoccer_sim::config::non_negative("table3.feature_noise", self.feature_noise)
    }
}

impl Default for Table3Config {
    fn default() -> Self {
        Self {
            run: RunConfig::default(),
            episodes: 120,
            steps: 150,
            feature_noise: cvasoccer_sim::task::TaskConfig::default().feature_noise,
        }
    }
}

/// Table 3 and the model swap.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Table3 {
    /// From the shooter: ball, goal, passer.
    pub shooter: Vec<ModelRow>,
    /// From the passer: ball, shooter.
    pub passer: Vec<ModelRow>,
    /// The paper's rows from the shooter (ball, goal, passer).
    pub paper_shooter: Vec<PaperRow>,
    /// The paper's rows from the passer (ball, shooter).
    pub paper_passer: Vec<PaperRow>,
    /// Model swap: one row per (object, model owner → data owner).
    pub swap: Vec<SwapRow>,
}

/// One-step prediction error of a model on one robot's observations.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SwapRow {
    /// "ball" or "other robot".
    pub object: String,
    /// Whose model ("shooter" or "passer").
    pub model_of: String,
    /// Whose observations.
    pub data_of: String,
    /// Mean squared one-step error summed over the channels (pixels²).
    pub mse: f64,
    /// log det of the error covariance (pixels).
    pub log_det: f64,
}

/// The paper's Table 3, from the shooter (ball, goal, passer).
pub const PAPER_TABLE3_SHOOTER: [PaperRow; 3] =
    [paper(4, 4, 1.88, 284.0), paper(1, 3, -1.73, -817.0), paper(5, 4, 3.43, 329.0)];
/// The paper's Table 3, from the passer (ball, shooter).
pub const PAPER_TABLE3_PASSER: [PaperRow; 2] = [paper(4, 4, 1.36, 173.0), paper(5, 4, 2.17, 284.0)];

/// Both robots move — the shooter with held random actions, the passer passing the ball to it
/// with the scripted [`Passer`] — and both cameras record. Returns the shooter's and the
/// passer's logs.
pub fn explore_pair(
    soccer: &SoccerConfig,
    config: &Table3Config,
    seed: u64,
    cancel: Option<&AtomicBool>,
) -> Result<[ExplorationLog; NUM_ROBOTS]> {
    let mut world = Soccer::new(soccer.clone(), seed)?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x7AB3);
    let mut logs = [ExplorationLog::default(), ExplorationLog::default()];
    let (robot, radius) = (soccer.world.robot.clone(), soccer.world.ball.radius);
    for e in 0..config.episodes {
        cancelled(cancel)?;
        let s = seed.wrapping_add(e as u64);
        world.reset(s)?;
        place_pair(&mut world, &mut rng)?;
        let mut agents: [Box<dyn Agent>; NUM_ROBOTS] = [
            Box::new(RandomWalk::with_hold(s ^ 0xC33, 2, 8)),
            Box::new(Passer::new(robot.clone(), radius, s ^ 0xD44)),
        ];
        let mut eps = [Vec::new(), Vec::new()];
        let mut noise = [
            ChaCha8Rng::seed_from_u64(s ^ 0x0B5E_4015),
            ChaCha8Rng::seed_from_u64(s ^ 0x0B5E_4016),
        ];
        let mut u = [[0.0, 0.0]; NUM_ROBOTS];
        for _ in 0..config.steps {
            let mut actions = [Action::Stop; NUM_ROBOTS];
            for i in 0..NUM_ROBOTS {
                let f = world.features(i).copied().unwrap_or_default();
                let f = add_feature_noise(&f, config.feature_noise, &mut noise[i]);
                eps[i].push(LoggedStep { u: u[i], features: f });
                actions[i] = agents[i].act(&AgentView::of(world.world(), i));
            }
            world.step(actions, Viewers::All)?;
            for i in 0..NUM_ROBOTS {
                u[i] = actions[i].input();
            }
        }
        for i in 0..NUM_ROBOTS {
            logs[i].episodes.push(std::mem::take(&mut eps[i]));
        }
    }
    Ok(logs)
}

/// Runs Table 3 and the model swap with `seed`.
pub fn table3(config: &Table3Config, seed: u64, cancel: Option<&AtomicBool>) -> Result<Table3> {
    config.validate()?;
    let mut soccer = config.run.soccer.clone();
    soccer.camera.noise = NoiseMode::Real;
    let [shooter_log, passer_log] = explore_pair(&soccer, config, seed, cancel)?;
    let search = &config.run.search;
    type View<'a> = (&'a str, &'a ExplorationLog, Vec<(&'a str, Object)>);
    let views: [View<'_>; 2] = [
        (
            "shooter",
            &shooter_log,
            vec![("ball", Object::Ball), ("goal", Object::Goal), ("passer", Object::Robot)],
        ),
        ("passer", &passer_log, vec![("ball", Object::Ball), ("shooter", Object::Robot)]),
    ];
    let mut tables: Vec<Vec<(ModelRow, Identification, Object)>> = Vec::new();
    for (_, log, objects) in &views {
        let mut rows = Vec::new();
        for &(name, object) in objects {
            cancelled(cancel)?;
            let (row, id) = identify_row(name, log, object, search)?;
            rows.push((row, id, object));
        }
        tables.push(rows);
    }
    // The swap: the ball and the other robot, each model on both robots' data.
    let mut swap = Vec::new();
    for (object, label) in [(Object::Ball, "ball"), (Object::Robot, "other robot")] {
        for (mi, model_of) in ["shooter", "passer"].iter().enumerate() {
            let Some((_, id, _)) = tables[mi].iter().find(|(_, _, o)| *o == object) else {
                continue;
            };
            for (di, data_of) in ["shooter", "passer"].iter().enumerate() {
                let data = views[di].1.io_data(object, MIN_SEGMENT)?;
                let cov = id.model.one_step_error_covariance(&data)?;
                swap.push(SwapRow {
                    object: label.to_owned(),
                    model_of: (*model_of).to_owned(),
                    data_of: (*data_of).to_owned(),
                    mse: mse(cov.nrows(), |i, j| cov[(i, j)]),
                    log_det: log_det_kept(
                        cov.nrows(),
                        |i, j| cov[(i, j)],
                        id.model.dropped_outputs(),
                    ),
                });
            }
        }
    }
    let strip =
        |v: &Vec<(ModelRow, Identification, Object)>| v.iter().map(|r| r.0.clone()).collect();
    Ok(Table3 {
        shooter: strip(&tables[0]),
        passer: strip(&tables[1]),
        paper_shooter: PAPER_TABLE3_SHOOTER.to_vec(),
        paper_passer: PAPER_TABLE3_PASSER.to_vec(),
        swap,
    })
}

// ------------------------------------------------------------------------------------------------
// Fig. 5

/// Settings of Fig. 5.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Fig5Config {
    /// World, exploration and identification settings; the camera is switched to
    /// [`NoiseMode::Real`] as in the paper's figure.
    pub run: RunConfig,
    /// Length of the traces (steps).
    pub steps: usize,
}

impl Fig5Config {
    /// Checks every setting before anything runs (a trace of 0 steps would report an RMS of 0,
    /// which reads as a perfect prediction).
    ///
    /// # Errors
    /// [`Error::InvalidConfig`] naming the first bad setting.
    pub fn validate(&self) -> Result<()> {
        self.run.validate()?;
        super::check_steps("fig5.steps", 1, self.steps)
    }
}

impl Default for Fig5Config {
    fn default() -> Self {
        Self { run: RunConfig::default(), steps: 300 }
    }
}

/// Fig. 5: one-step prediction errors over `steps` steps of fresh data (in-view stretches of new
/// exploration episodes, placed end to end).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Fig5 {
    /// Error (pixels) of the ball's image y, one per step.
    pub ball_y: Vec<f64>,
    /// Error (pixels) of the goal's top-left corner y, one per step.
    pub goal_corner_y: Vec<f64>,
    /// RMS of each trace (pixels).
    pub rms: [f64; 2],
}

/// One-step errors of channel `channel` of `object` on `log`, up to `steps` values.
fn error_trace(
    id: &Identification,
    log: &ExplorationLog,
    object: Object,
    channel: usize,
    steps: usize,
) -> Result<Vec<f64>> {
    let data = log.io_data(object, MIN_SEGMENT)?;
    let pred = id.model.predict(&data, 1)?;
    let first = id.model.first_predicted_row(1);
    let mut out = Vec::with_capacity(steps);
    for (seg, p) in data.segments().iter().zip(&pred) {
        for t in first..p.nrows() {
            if out.len() == steps {
                return Ok(out);
            }
            out.push(seg.y[(t, channel)] - p[(t, channel)]);
        }
    }
    Ok(out)
}

fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|x| x * x).sum::<f64>() / v.len().max(1) as f64).sqrt()
}

/// Runs Fig. 5 with `seed`: identify on one exploration, trace the errors on another.
pub fn fig5(config: &Fig5Config, seed: u64, cancel: Option<&AtomicBool>) -> Result<Fig5> {
    config.validate()?;
    let mut run = config.run.clone();
    run.soccer.camera.noise = NoiseMode::Real;
    let (_, models) = explore_and_identify(&run, TaskKind::Shoot, seed)?;
    cancelled(cancel)?;
    let fresh = super::explore(
        &run.soccer,
        &cvasoccer_sim::task::TaskConfig::of(TaskKind::Shoot),
        &run.explore,
        seed.wrapping_add(0x0F15) | super::EVAL_STREAM,
    )?;
    let find = |o: Object| {
        models.models.iter().find(|(m, _)| *m == o).map(|(_, id)| id).ok_or_else(|| {
            Error::InvalidConfig { field: "fig5", reason: format!("no {} model", o.name()) }
        })
    };
    // Ball y is channel 1; the goal's top-left corner y is channel 1 of the goal features.
    let ball_y = error_trace(find(Object::Ball)?, &fresh, Object::Ball, 1, config.steps)?;
    let goal_corner_y = error_trace(find(Object::Goal)?, &fresh, Object::Goal, 1, config.steps)?;
    let rms = [rms(&ball_y), rms(&goal_corner_y)];
    Ok(Fig5 { ball_y, goal_corner_y, rms })
}

//! Quick probes of the tasks and the learning pipeline, for tuning and diagnosis.
//!
//! ```text
//! cargo run --release -p cvasoccer-experiments --bin probe -- shoot 3000   # or pass; every state kind
//! cargo run --release -p cvasoccer-experiments --bin probe -- learn --task pass 3000
//! cargo run --release -p cvasoccer-experiments --bin probe -- ceiling      # scripted-policy ceilings
//! cargo run --release -p cvasoccer-experiments --bin probe -- ceiling2     # image steering vs launch timing
//! cargo run --release -p cvasoccer-experiments --bin probe -- oracle       # tabular Q on hand-made states
//! cargo run --release -p cvasoccer-experiments --bin probe -- table2 pass  # Table 2 for one task
//! cargo run --release -p cvasoccer-experiments --bin probe -- fails        # how greedy shooting episodes end
//! cargo run --release -p cvasoccer-experiments --bin probe -- ident        # identification variants
//! cargo run --release -p cvasoccer-experiments --bin probe -- rewrite DIR  # report from results.json
//! ```
//! Every setting is a flag (`probe help SUBCOMMAND` lists them); a flag left out keeps the
//! built-in default. `learn`, `table2` and `fails` take the learning flags (`--alpha`,
//! `--lambda`, `--sarsa false`, the quantiser: `--k`, `--bins`, `--kb`, `--object-bins`,
//! `--tiles`, ...) and, with `ceiling`, `ceiling2` and `oracle`, the shooting task's ranges
//! (`--kick-angle LO,HI`, `--kick-speed LO,HI`, ...). A bad value is refused with a message
//! naming the flag (exit code 2); a run that fails prints its error (exit code 1).

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use clap::{Args, Parser, Subcommand, ValueEnum};
use cvasoccer_core::order::{LagRule, SearchParams};
use cvasoccer_core::rl::objects::{ObjectBinsConfig, ObjectKMeansConfig};
use cvasoccer_core::rl::{BinConfig, KMeansConfig, TileConfig};
use cvasoccer_experiments::*;
use cvasoccer_sim::agents::*;
use cvasoccer_sim::error::{Error, Result};
use cvasoccer_sim::perception::SoccerConfig;
use cvasoccer_sim::robot::Action;
use cvasoccer_sim::task::*;

/// Probes of the tasks and the learning pipeline, for tuning and diagnosis.
#[derive(Debug, Parser)]
#[command(name = "probe")]
struct Cli {
    #[command(subcommand)]
    command: Probe,
}

#[derive(Debug, Subcommand)]
enum Probe {
    /// Explores, identifies and learns on one task with every state kind; prints the models, each
    /// state kind's success rate and learning curve.
    Learn {
        /// The task.
        #[arg(long, value_enum, default_value_t = TaskArg::Shoot)]
        task: TaskArg,
        #[command(flatten)]
        run: LearnRun,
    },
    /// `learn --task shoot`.
    Shoot(LearnRun),
    /// `learn --task pass`.
    Pass(LearnRun),
    /// Success counts of scripted policies on the shooting task (move-to-ball, random,
    /// forward, stop, the best wait-then-forward, image-x steering).
    Ceiling(CeilingArgs),
    /// Ceilings of launch-timing policies: image steering after a position-only or a
    /// velocity-aware launch.
    Ceiling2(CeilingArgs),
    /// Tabular Q on hand-made states (ground truth or chosen image features), to separate what
    /// the learner can do from what the state carries.
    Oracle(OracleArgs),
    /// Table 2 for one task over several seeds, with the learning flags.
    Table2(Table2Args),
    /// How greedy shooting episodes end (success, and the failures split by whether the shooter
    /// touched the ball), for the learned policies of both state kinds and the scripted image-x
    /// steering, on the same evaluation starts.
    Fails(FailsArgs),
    /// Identification on one shooting exploration log: the noise and criterion variants, or with
    /// `--max-lag` the best criterion at every lag up to it.
    Ident(IdentArgs),
    /// Rewrites the report files of a finished reproduction from its `results.json`.
    Rewrite {
        /// The reproduction's output directory.
        #[arg(default_value = "results", value_parser = directory)]
        dir: PathBuf,
    },
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum TaskArg {
    Shoot,
    Pass,
}

impl From<TaskArg> for TaskKind {
    fn from(t: TaskArg) -> Self {
        match t {
            TaskArg::Shoot => TaskKind::Shoot,
            TaskArg::Pass => TaskKind::Pass,
        }
    }
}

/// The settings of a `learn` run.
#[derive(Debug, Clone, PartialEq, Args)]
struct LearnRun {
    /// Training episodes (the decay schedules scale with them).
    #[arg(default_value_t = 1000, value_parser = positive)]
    episodes: usize,
    /// Evaluation trials.
    #[arg(long, default_value_t = 300, value_parser = positive)]
    eval: usize,
    /// The run's seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    #[command(flatten)]
    learning: LearningArgs,
    #[command(flatten)]
    task: TaskArgs,
    #[command(flatten)]
    search: SearchArgs,
}

/// Learning settings over the defaults (a flag left out keeps the default).
#[derive(Debug, Clone, PartialEq, Args)]
struct LearningArgs {
    /// Learning rate α (the first one when it decays).
    #[arg(long, value_parser = finite)]
    alpha: Option<f64>,
    /// Final learning rate; 0 keeps α constant.
    #[arg(long, value_parser = non_negative)]
    alpha_end: Option<f64>,
    /// Trace decay λ.
    #[arg(long, value_parser = finite)]
    lambda: Option<f64>,
    /// Discount γ.
    #[arg(long, value_parser = finite)]
    gamma: Option<f64>,
    /// Cut the traces after an exploring action (Watkins), `true` or `false`.
    #[arg(long)]
    cut_traces: Option<bool>,
    /// Sarsa(λ) (`true`) or Q-learning (`false`).
    #[arg(long)]
    sarsa: Option<bool>,
    /// Initial action value.
    #[arg(long, value_parser = finite)]
    q0: Option<f64>,
    /// Initial exploration ε.
    #[arg(long, value_parser = finite)]
    epsilon: Option<f64>,
    /// Evaluation ε (random actions of the greedy policy).
    #[arg(long, value_parser = finite)]
    eval_epsilon: Option<f64>,
    /// Camera frames each action is held (≥ 1).
    #[arg(long, value_parser = positive_u32)]
    repeat: Option<u32>,
    /// Largest number of state dimensions taken from each model.
    #[arg(long, value_parser = positive)]
    dims: Option<usize>,
    /// Hold an action until the discrete state changes, `true` or `false`.
    #[arg(long)]
    hold: Option<bool>,
    /// With `--hold true`: hold at most this many frames.
    #[arg(long)]
    max_hold: Option<u32>,
    /// Steps an object out of view is coasted by its estimator.
    #[arg(long)]
    coast: Option<u32>,
    /// Steps the last seen block is held after an object leaves the view.
    #[arg(long)]
    hold_last: Option<u32>,
    /// Policy selection: episodes between checks (0 turns selection off).
    #[arg(long)]
    select_every: Option<usize>,
    /// Policy selection: first check after this many episodes.
    #[arg(long)]
    select_from: Option<usize>,
    /// Policy selection: validation trials per check.
    #[arg(long)]
    select_trials: Option<usize>,
    #[command(flatten)]
    quantizer: QuantizerArgs,
}

/// The quantiser and its settings (none given: the configured one).
#[derive(Debug, Clone, PartialEq, Args)]
#[group(skip)]
struct QuantizerArgs {
    #[command(flatten)]
    choice: QuantizerChoice,
    /// Per-object leading dimensions binned per object, comma-separated (with `--object-bins`).
    #[arg(long, value_delimiter = ',', requires = "object_bins")]
    object_dims: Option<Vec<usize>>,
    /// With `--bins`: bin only the leading dimensions (0: all).
    #[arg(long, requires = "bins")]
    lead: Option<usize>,
    /// With `--kb`: the goal's codewords.
    #[arg(long, default_value_t = 5, requires = "kb", value_parser = positive)]
    kg: usize,
    /// With `--tiles`: number of tilings.
    #[arg(long, requires = "tiles", value_parser = positive)]
    n_tilings: Option<usize>,
    /// With `--tiles`: tiles per dimension.
    #[arg(long, requires = "tiles", value_parser = positive)]
    tiles_per_dim: Option<usize>,
}

/// At most one quantiser.
#[derive(Debug, Clone, Default, PartialEq, Args)]
#[group(id = "quantizer", multiple = false)]
struct QuantizerChoice {
    /// k-means with this many codewords.
    #[arg(long, value_parser = positive)]
    k: Option<usize>,
    /// Quantile bins per dimension.
    #[arg(long, value_parser = positive)]
    bins: Option<usize>,
    /// Per-object k-means: the ball's codewords (the goal's: `--kg`).
    #[arg(long, value_parser = positive)]
    kb: Option<usize>,
    /// Per-object bins per object, comma-separated (with `--object-dims`).
    #[arg(long, value_delimiter = ',', requires = "object_dims", value_parser = positive)]
    object_bins: Option<Vec<usize>>,
    /// Tile coding.
    #[arg(long)]
    tiles: bool,
}

/// The shooting task's ranges over its defaults (`LO,HI`; a flag left out keeps the default).
#[derive(Debug, Clone, Default, PartialEq, Args)]
struct TaskArgs {
    /// Kick angle range.
    #[arg(long, value_name = "LO,HI", value_parser = range)]
    kick_angle: Option<[f32; 2]>,
    /// Kick speed range.
    #[arg(long, value_name = "LO,HI", value_parser = range)]
    kick_speed: Option<[f32; 2]>,
    /// Range of the crossing point ahead of the shooter.
    #[arg(long, value_name = "LO,HI", value_parser = range)]
    cross_ahead: Option<[f32; 2]>,
    /// Passer distance range.
    #[arg(long, value_name = "LO,HI", value_parser = range)]
    passer_distance: Option<[f32; 2]>,
    /// Weak-kick shortfall range.
    #[arg(long, value_name = "LO,HI", value_parser = range)]
    weak_kick_short: Option<[f32; 2]>,
    /// Shooter distance range.
    #[arg(long, value_name = "LO,HI", value_parser = range)]
    shooter_distance: Option<[f32; 2]>,
    /// Weak-kick fraction (`ceiling`: default 0).
    #[arg(long, value_parser = finite_f32)]
    weak: Option<f32>,
    /// Step limit of an episode.
    #[arg(long, value_parser = positive_u32)]
    max_steps: Option<u32>,
}

/// The lag search over its defaults.
#[derive(Debug, Clone, Default, PartialEq, Args)]
struct SearchArgs {
    /// Largest lag searched.
    #[arg(long, value_parser = positive)]
    max_lag: Option<usize>,
    /// The parsimonious lag rule's tolerance (nats per output).
    #[arg(long, value_parser = non_negative)]
    lag_tolerance: Option<f64>,
    /// Take the lag at AIC's minimum on the common sample instead of the parsimonious rule.
    #[arg(long)]
    aic_lag: bool,
}

#[derive(Debug, Clone, PartialEq, Args)]
struct CeilingArgs {
    /// Episodes per policy.
    #[arg(long, default_value_t = 100, value_parser = positive_u64)]
    n: u64,
    #[command(flatten)]
    task: TaskArgs,
}

/// The hand-made states of the `oracle` probe.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum OracleState {
    /// Ground truth: the ball's position and velocity relative to the robot, the goal's bearing.
    Gt,
    /// Ground truth without the ball's velocity.
    Gtpos,
    /// The ball's image x and its visibility.
    Img1,
    /// The ball's image x and y, its visibility and the goal's centre x.
    Img,
    /// Six cells: ball out of view, or in one of five image-x bands.
    Imgx,
    /// As `imgx`, with the ball's image-x velocity in three bands.
    Imgxv,
}

#[derive(Debug, Clone, PartialEq, Args)]
struct OracleArgs {
    /// The state.
    #[arg(long, value_enum, default_value_t = OracleState::Gt)]
    state: OracleState,
    /// Training episodes (≥ 10: the curve has ten points).
    #[arg(long, default_value_t = 3000, value_parser = clap::value_parser!(u64).range(10..))]
    episodes: u64,
    /// Camera frames each action is held.
    #[arg(long, default_value_t = 6, value_parser = positive_u32)]
    repeat: u32,
    /// Quantile bins per dimension (the continuous states).
    #[arg(long, default_value_t = 5, value_parser = positive)]
    bins: usize,
    /// k-means with this many codewords instead of bins (0: bins).
    #[arg(long, default_value_t = 0)]
    k: usize,
    /// The indexed states (`imgx`, `imgxv`) times three goal-x bands.
    #[arg(long)]
    goal: bool,
    /// The seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Learning rate α.
    #[arg(long, value_parser = finite)]
    alpha: Option<f64>,
    /// Trace decay λ.
    #[arg(long, value_parser = finite)]
    lambda: Option<f64>,
    /// Cut the traces after an exploring action, `true` or `false`.
    #[arg(long)]
    cut_traces: Option<bool>,
    #[command(flatten)]
    task: TaskArgs,
}

#[derive(Debug, Clone, PartialEq, Args)]
struct Table2Args {
    /// The task.
    #[arg(value_enum, default_value_t = TaskArg::Shoot)]
    task: TaskArg,
    /// Number of seeds.
    #[arg(long, default_value_t = 10, value_parser = positive)]
    seeds: usize,
    /// First seed.
    #[arg(long, default_value_t = 1)]
    first_seed: u64,
    /// Training episodes (default: Table 2's).
    #[arg(long, value_parser = positive)]
    episodes: Option<usize>,
    #[command(flatten)]
    learning: LearningArgs,
    #[command(flatten)]
    task_ranges: TaskArgs,
    #[command(flatten)]
    search: SearchArgs,
}

#[derive(Debug, Clone, PartialEq, Args)]
struct FailsArgs {
    /// The run's seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Training episodes (default: the run's).
    #[arg(long, value_parser = positive)]
    episodes: Option<usize>,
    /// Evaluation trials (default: the run's).
    #[arg(long, value_parser = positive)]
    trials: Option<usize>,
    /// Only count the quantiser's cells of each state kind.
    #[arg(long)]
    cells: bool,
    #[command(flatten)]
    learning: LearningArgs,
    #[command(flatten)]
    task: TaskArgs,
}

#[derive(Debug, Clone, PartialEq, Args)]
struct IdentArgs {
    /// The best criterion at every lag up to this one, for the ball and the goal (instead of the
    /// noise and criterion variants).
    #[arg(long, value_parser = positive)]
    max_lag: Option<usize>,
    /// The exploration's seed.
    #[arg(long, default_value_t = 7)]
    seed: u64,
    /// With `--max-lag`: feature measurement noise (pixels; default: the task's).
    #[arg(long, requires = "max_lag", value_parser = non_negative_f32)]
    feature_noise: Option<f32>,
    /// With `--max-lag`: the parsimonious lag rule's tolerance.
    #[arg(long, requires = "max_lag", value_parser = non_negative)]
    lag_tolerance: Option<f64>,
    /// With `--max-lag`: AIC's lag on the common sample instead of the parsimonious rule.
    #[arg(long, requires = "max_lag")]
    aic_lag: bool,
    /// With `--max-lag`: how long each random exploring action is held (steps, `LO,HI`).
    #[arg(long, value_name = "LO,HI", requires = "max_lag", value_parser = hold_range)]
    explore_hold: Option<[u32; 2]>,
}

fn positive(v: &str) -> std::result::Result<usize, String> {
    match v.parse::<usize>() {
        Ok(n) if n > 0 => Ok(n),
        _ => Err(format!("needs a positive integer, got {v:?}")),
    }
}

fn positive_u32(v: &str) -> std::result::Result<u32, String> {
    match v.parse::<u32>() {
        Ok(n) if n > 0 => Ok(n),
        _ => Err(format!("needs a positive integer, got {v:?}")),
    }
}

fn positive_u64(v: &str) -> std::result::Result<u64, String> {
    match v.parse::<u64>() {
        Ok(n) if n > 0 => Ok(n),
        _ => Err(format!("needs a positive integer, got {v:?}")),
    }
}

fn finite(v: &str) -> std::result::Result<f64, String> {
    match v.parse::<f64>() {
        Ok(x) if x.is_finite() => Ok(x),
        _ => Err(format!("needs a finite number, got {v:?}")),
    }
}

fn non_negative(v: &str) -> std::result::Result<f64, String> {
    match finite(v) {
        Ok(x) if x >= 0.0 => Ok(x),
        _ => Err(format!("needs a number >= 0, got {v:?}")),
    }
}

fn finite_f32(v: &str) -> std::result::Result<f32, String> {
    match v.parse::<f32>() {
        Ok(x) if x.is_finite() => Ok(x),
        _ => Err(format!("needs a finite number, got {v:?}")),
    }
}

fn non_negative_f32(v: &str) -> std::result::Result<f32, String> {
    match finite_f32(v) {
        Ok(x) if x >= 0.0 => Ok(x),
        _ => Err(format!("needs a number >= 0, got {v:?}")),
    }
}

/// `LO,HI` with LO ≤ HI.
fn pair<T: std::str::FromStr + PartialOrd + Copy>(
    v: &str,
    ok: impl Fn(T) -> bool,
    what: &str,
) -> std::result::Result<[T; 2], String> {
    let bad = || format!("needs LO,HI ({what}, LO <= HI), got {v:?}");
    let (lo, hi) = v.split_once(',').ok_or_else(bad)?;
    let lo: T = lo.trim().parse().map_err(|_| bad())?;
    let hi: T = hi.trim().parse().map_err(|_| bad())?;
    if ok(lo) && ok(hi) && lo <= hi { Ok([lo, hi]) } else { Err(bad()) }
}

fn range(v: &str) -> std::result::Result<[f32; 2], String> {
    pair(v, f32::is_finite, "finite numbers")
}

fn hold_range(v: &str) -> std::result::Result<[u32; 2], String> {
    pair(v, |n: u32| n > 0, "positive integers")
}

fn directory(v: &str) -> std::result::Result<PathBuf, String> {
    if v.is_empty() { Err("needs a directory".into()) } else { Ok(PathBuf::from(v)) }
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    match run(cli.command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run(probe: Probe) -> Result<()> {
    match probe {
        Probe::Learn { task, run } => learn(task.into(), &run),
        Probe::Shoot(run) => learn(TaskKind::Shoot, &run),
        Probe::Pass(run) => learn(TaskKind::Pass, &run),
        Probe::Ceiling(a) => ceiling(&a),
        Probe::Ceiling2(a) => ceiling2(&a),
        Probe::Oracle(a) => oracle(&a),
        Probe::Table2(a) => table2_probe(&a),
        Probe::Fails(a) => fails(&a),
        Probe::Ident(a) => ident(&a),
        Probe::Rewrite { dir } => rewrite(&dir),
    }
}

fn io_err(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Io { path: path.display().to_string(), message: e.to_string() }
}

/// Rewrites the report files of a finished reproduction from its results.json.
fn rewrite(dir: &Path) -> Result<()> {
    let path = dir.join("results.json");
    let text = std::fs::read_to_string(&path).map_err(|e| io_err(&path, e))?;
    let report: cvasoccer_experiments::report::Report =
        serde_json::from_str(&text).map_err(|e| io_err(&path, e))?;
    cvasoccer_experiments::report::write_report(&report, dir)
}

impl SearchArgs {
    /// These settings over `s`.
    fn apply(&self, s: &mut SearchParams) {
        if let Some(l) = self.max_lag {
            s.max_lag = l;
        }
        if let Some(t) = self.lag_tolerance {
            s.lag_tolerance = t;
        }
        if self.aic_lag {
            s.lag_rule = LagRule::CommonSample;
        }
    }
}

fn set<T>(slot: &mut T, value: Option<T>) {
    if let Some(v) = value {
        *slot = v;
    }
}

impl LearningArgs {
    /// These settings over `l`.
    fn apply(&self, l: &mut LearnConfig) {
        set(&mut l.q.alpha, self.alpha);
        if let Some(end) = self.alpha_end {
            l.q.alpha_end = (end > 0.0).then_some(end);
        }
        set(&mut l.q.lambda, self.lambda);
        set(&mut l.q.gamma, self.gamma);
        set(&mut l.q.cut_traces, self.cut_traces);
        set(&mut l.q.sarsa, self.sarsa);
        set(&mut l.q.initial_q, self.q0);
        set(&mut l.q.epsilon_start, self.epsilon);
        set(&mut l.eval_epsilon, self.eval_epsilon);
        set(&mut l.action_repeat, self.repeat);
        set(&mut l.max_state_dims, self.dims);
        set(&mut l.hold_until_state_changes, self.hold);
        set(&mut l.max_hold, self.max_hold);
        set(&mut l.coast_steps, self.coast);
        set(&mut l.hold_steps, self.hold_last);
        set(&mut l.select_every, self.select_every);
        set(&mut l.select_from, self.select_from);
        set(&mut l.select_trials, self.select_trials);
        if let Some(q) = self.quantizer.kind() {
            l.quantizer = q;
        }
    }
}

impl QuantizerArgs {
    /// The quantiser these flags ask for (`None`: keep the configured one).
    fn kind(&self) -> Option<QuantizerKind> {
        let c = &self.choice;
        if let Some(bins) = &c.object_bins {
            return Some(QuantizerKind::ObjectBins(ObjectBinsConfig {
                bins: bins.clone(),
                dims: self.object_dims.clone().unwrap_or_default(),
            }));
        }
        if let Some(bins) = c.bins {
            return Some(QuantizerKind::Bins(BinConfig {
                bins_per_dim: bins,
                leading_dims: self.lead.filter(|&d| d > 0),
            }));
        }
        if let Some(kb) = c.kb {
            return Some(QuantizerKind::PerObject(ObjectKMeansConfig {
                k: vec![kb, self.kg],
                max_iter: 50,
            }));
        }
        if let Some(k) = c.k {
            return Some(QuantizerKind::KMeans(KMeansConfig {
                k,
                max_iter: 50,
                leading_dims: None,
            }));
        }
        if c.tiles {
            let d = TileConfig::default();
            return Some(QuantizerKind::Tiles(TileConfig {
                n_tilings: self.n_tilings.unwrap_or(d.n_tilings),
                tiles_per_dim: self.tiles_per_dim.unwrap_or(d.tiles_per_dim),
                ..d
            }));
        }
        None
    }
}

impl TaskArgs {
    /// The shooting task with these ranges over its defaults.
    fn shooting(&self) -> TaskConfig {
        let mut tc = TaskConfig::of(TaskKind::Shoot);
        set(&mut tc.kick_angle, self.kick_angle);
        set(&mut tc.kick_speed, self.kick_speed);
        set(&mut tc.cross_ahead, self.cross_ahead);
        set(&mut tc.passer_distance, self.passer_distance);
        set(&mut tc.weak_kick_short, self.weak_kick_short);
        set(&mut tc.shooter_distance, self.shooter_distance);
        set(&mut tc.max_steps, self.max_steps);
        set(&mut tc.weak_kick_fraction, self.weak);
        tc
    }
}

fn learn(task: TaskKind, a: &LearnRun) -> Result<()> {
    let mut cfg = RunConfig::default();
    cfg.learn = cfg.learn.with_episodes(a.episodes);
    // The task flags set the shooting task's ranges (as the other probes); `pass` keeps its own.
    cfg.shoot = a.task.shooting();
    cfg.learn.eval_trials = a.eval;
    a.learning.apply(&mut cfg.learn);
    a.search.apply(&mut cfg.search);
    cfg.validate()?;
    let seed = a.seed;
    let t = Instant::now();
    let (log, models) = explore_and_identify(&cfg, task, seed)?;
    println!("explore+identify {:.2}s steps {}", t.elapsed().as_secs_f64(), log.n_steps());
    for (o, id) in &models.models {
        println!(
            "{:?} l={} n={} logdet={:.3} dropped={:?} cc={:?}",
            o,
            id.model.lag(),
            id.model.order(),
            id.model.log_det_r(),
            id.model.dropped_outputs(),
            &id.model.canonical_correlations()[..id.model.order().min(8)]
        );
    }
    for state in StateKind::ALL {
        let t = Instant::now();
        let r = learn_with(&cfg, task, state, seed, &log, &models, None)?;
        println!(
            "{:?}: success {:.3} dim {} steps {} time {:.1}s curve {:?}",
            state,
            r.success_rate,
            r.input_dim,
            r.train.steps,
            t.elapsed().as_secs_f64(),
            r.train.curve.iter().map(|c| (c.1 * 100.0).round()).collect::<Vec<_>>()
        );
    }
    Ok(())
}

fn run_policy(
    env: &mut Task,
    seed: u64,
    mut policy: impl FnMut(&Task, u32) -> Action,
) -> Result<Outcome> {
    env.reset(seed)?;
    loop {
        let a = policy(env, env.steps());
        if let Some(o) = env.step(a)?.outcome {
            return Ok(o);
        }
    }
}

/// 1 if `policy` scores from start `seed`, else 0.
fn score(env: &mut Task, seed: u64, policy: impl FnMut(&Task, u32) -> Action) -> Result<usize> {
    Ok(usize::from(run_policy(env, seed, policy)? == Outcome::Success))
}

/// Drives at the ball by its current image x (forward, turning when it is off centre by more
/// than 15 px); `out_of_view` while the ball is not seen.
fn image_steer(e: &Task, out_of_view: Action) -> Action {
    let f = e.features();
    if !f.ball_visible {
        return out_of_view;
    }
    let cx = f.ball[0];
    if cx < 65.0 {
        Action::ForwardLeft
    } else if cx > 95.0 {
        Action::ForwardRight
    } else {
        Action::Forward
    }
}

fn ceiling(a: &CeilingArgs) -> Result<()> {
    let n = a.n;
    let kind = TaskKind::Shoot;
    let mut tc = a.task.shooting();
    tc.weak_kick_fraction = a.task.weak.unwrap_or(0.0);
    let mut env = Task::new(SoccerConfig::default(), tc, 0)?;
    let robot = env.soccer().config().world.robots[env.learner()].clone();
    let mut agent = MoveToBall::new(robot);
    let mut rw = RandomActions::new(3);
    let (mut mtb, mut rnd, mut fwd, mut stop, mut best_wait) = (0, 0, 0, 0, 0);
    let mut vis = (0usize, 0usize);
    let (mut img_wait, mut img_go) = (0, 0);
    for i in 0..n {
        let s = 1000 + i;
        mtb +=
            score(&mut env, s, |e, _| agent.act(&AgentView::of(e.soccer().world(), e.learner())))?;
        rnd += score(&mut env, s, |e, _| rw.act(&AgentView::of(e.soccer().world(), e.learner())))?;
        fwd += score(&mut env, s, |_, _| Action::Forward)?;
        stop += score(&mut env, s, |e, _| {
            vis.0 += 1;
            vis.1 += usize::from(e.features().ball_visible);
            Action::Stop
        })?;
        let mut any = false;
        for k in (0..60).step_by(3) {
            if score(&mut env, s, |_, t| if t < k { Action::Stop } else { Action::Forward })? > 0 {
                any = true;
                break;
            }
        }
        best_wait += usize::from(any);
        let img = |e: &Task, wait: bool| {
            image_steer(e, if wait { Action::Stop } else { Action::Forward })
        };
        img_wait += score(&mut env, s, |e, _| img(e, true))?;
        img_go += score(&mut env, s, |e, _| img(e, false))?;
        env.reset(s)?;
        vis.0 += 1;
        vis.1 += usize::from(env.features().ball_visible);
    }
    println!(
        "{kind:?} n={n}: move-to-ball {mtb} random {rnd} forward {fwd} stop {stop} best-wait-then-forward {best_wait} image-steer(wait) {img_wait} image-steer(go) {img_go}  ball visible at start {:.2}",
        vis.1 as f64 / vis.0 as f64
    );
    Ok(())
}

fn ident(a: &IdentArgs) -> Result<()> {
    use cvasoccer_core::order::{Criterion, ParamCount};
    use cvasoccer_sim::camera::NoiseMode;
    if let Some(max_lag) = a.max_lag {
        // The best criterion at each lag on the common sample, for the Table 1 objects.
        let mut cfg = RunConfig::default();
        cfg.search.max_lag = max_lag;
        let mut tc = TaskConfig::of(TaskKind::Shoot);
        set(&mut tc.feature_noise, a.feature_noise);
        cfg.search.lag_rule = if a.aic_lag { LagRule::CommonSample } else { LagRule::Parsimonious };
        set(&mut cfg.search.lag_tolerance, a.lag_tolerance);
        set(&mut cfg.explore.hold, a.explore_hold);
        cfg.validate()?;
        let log = explore(&cfg.soccer, &tc, &cfg.explore, a.seed)?;
        let m = identify_objects(&log, &[Object::Ball, Object::Goal], &cfg.search)?;
        for (o, id) in &m.models {
            let per_lag: Vec<String> = (1..=cfg.search.max_lag)
                .filter_map(|l| {
                    let rows = id.table.iter().filter(|r| r.lag == l);
                    let best = rows.min_by(|a, b| a.criterion.total_cmp(&b.criterion))?;
                    Some(format!(
                        "l{l}: n{} ld {:.3} aic {:.0}",
                        best.order, best.log_det_r, best.criterion
                    ))
                })
                .collect();
            println!(
                "{} chosen l={} n={} (N_eff {})\n  {}",
                o.name(),
                id.model.lag(),
                id.model.order(),
                id.table.first().map_or(0, |r| r.n_eff),
                per_lag.join("\n  ")
            );
        }
        return Ok(());
    }
    for fnoise in [0.5f32, 1.0, 2.0] {
        for noise in [NoiseMode::Sim] {
            let mut cfg = RunConfig::default();
            cfg.soccer.camera.noise = noise;
            let mut tc = TaskConfig::of(TaskKind::Shoot);
            tc.feature_noise = fnoise;
            let log = explore(&cfg.soccer, &tc, &cfg.explore, a.seed)?;
            for rule in [LagRule::CommonSample] {
                for crit in [Criterion::Aic] {
                    for pc in [ParamCount::Larimore, ParamCount::Full] {
                        let mut s = cfg.search.clone();
                        s.lag_rule = rule;
                        s.criterion = crit;
                        s.param_count = pc;
                        let m = identify_objects(&log, &[Object::Ball, Object::Goal], &s)?;
                        let txt: Vec<String> = m
                            .models
                            .iter()
                            .map(|(o, id)| {
                                format!(
                                    "{} l={} n={} ld={:.2}",
                                    o.name(),
                                    id.model.lag(),
                                    id.model.order(),
                                    id.model.log_det_r()
                                )
                            })
                            .collect();
                        println!(
                            "{fnoise} {noise:?} {rule:?} {crit:?} {pc:?}: {}",
                            txt.join(" | ")
                        );
                    }
                }
            }
        }
    }
    Ok(())
}

/// Ceilings of launch-timing policies: position-only thresholds vs velocity-aware timing.
fn ceiling2(a: &CeilingArgs) -> Result<()> {
    let n = a.n;
    let mut env = Task::new(SoccerConfig::default(), a.task.shooting(), 0)?;
    let steer = |e: &Task| image_steer(e, Action::Forward);
    let count = |env: &mut Task, p: &mut dyn FnMut(&Task, &mut bool) -> Action| -> Result<usize> {
        let mut wins = 0;
        for i in 0..n {
            let mut launched = false;
            wins += score(env, 1000 + i, |e, _| p(e, &mut launched))?;
        }
        Ok(wins)
    };
    let fwd = count(&mut env, &mut |_, _| Action::Forward)?;
    let pursuit = count(&mut env, &mut |e, _| steer(e))?;
    let wait_pursuit = count(&mut env, &mut |e, _| {
        if e.features().ball_visible { steer(e) } else { Action::Stop }
    })?;
    let mut pos_best = (0, 0.0);
    for t in [5.0f32, 10.0, 15.0, 20.0, 25.0, 30.0, 40.0, 50.0, 60.0, 80.0] {
        let s = count(&mut env, &mut |e, l| {
            let f = e.features();
            if !*l && f.ball_visible && (f.ball[0] - 80.0).abs() < t {
                *l = true;
            }
            if *l { steer(e) } else { Action::Stop }
        })?;
        if s > pos_best.0 {
            pos_best = (s, t);
        }
    }
    let mut vel_best = (0, 0.0);
    for tau in [-0.3f32, -0.2, -0.1, 0.0, 0.1, 0.2, 0.3, 0.5] {
        let s = count(&mut env, &mut |e, l| {
            let w = e.soccer().world();
            let p = w.robot_pose(e.learner());
            let [bx, by] = w.ball_position();
            let [vx, vy] = w.ball_velocity();
            let (c, sn) = (p.heading.cos(), p.heading.sin());
            let ys = -(bx - p.x) * sn + (by - p.y) * c;
            let vys = -vx * sn + vy * c;
            let xs = (bx - p.x) * c + (by - p.y) * sn;
            let vxs = vx * c + vy * sn;
            let tcross = if ys * vys < 0.0 {
                -ys / vys
            } else if ys.abs() < 0.1 {
                0.0
            } else {
                f32::INFINITY
            };
            let reach = ((xs + vxs * tcross.min(5.0)) - 0.3).max(0.0) / 0.5;
            let still = vx.hypot(vy) < 0.05;
            if !*l && (tcross <= reach + tau || still) {
                *l = true;
            }
            if *l { steer(e) } else { Action::Stop }
        })?;
        if s > vel_best.0 {
            vel_best = (s, tau);
        }
    }
    println!(
        "n={n} forward {fwd} pursuit {pursuit} wait+pursuit {wait_pursuit} position-launch {} (T={}) velocity-launch {} (tau={})",
        pos_best.0, pos_best.1, vel_best.0, vel_best.1
    );
    Ok(())
}

/// Tabular Q on hand-made states (ground truth or chosen image features), to separate what the
/// learner can do from what the state carries. Its episode loop is its own: the library's
/// ([`train`], [`evaluate`]) builds the learner's input with a [`StateBuilder`] from the
/// camera's features, and these states are read from the world.
fn oracle(a: &OracleArgs) -> Result<()> {
    use cvasoccer_core::rl::{
        BinQuantizer, KMeansQuantizer, Learner, TabularQ, argmax_with_random_ties,
    };
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    let which = a.state;
    let episodes = a.episodes as usize;
    let rep = a.repeat;
    let k = a.k;
    let last = std::cell::Cell::new((0.0f32, false, 0u32));
    let goal_bins = a.goal;
    let indexed = matches!(which, OracleState::Imgx | OracleState::Imgxv);
    let with_velocity = which == OracleState::Imgxv;
    let n_index: usize = (if with_velocity { 21 } else { 6 }) * if goal_bins { 3 } else { 1 };
    let state = |e: &Task| -> Vec<f64> {
        if indexed {
            let f = e.features();
            let (pcx, pvis, pt) = last.get();
            let t = e.steps();
            let bin5 = |cx: f32| ((cx / 32.0).floor().clamp(0.0, 4.0)) as usize;
            let mut idx = if !f.ball_visible {
                0
            } else if with_velocity && pvis && t > pt {
                let d = (f.ball[0] - pcx) / (t - pt) as f32;
                let b3 = if d < -1.5 {
                    0
                } else if d > 1.5 {
                    2
                } else {
                    1
                };
                1 + bin5(f.ball[0]) * 3 + b3
            } else if with_velocity {
                16 + bin5(f.ball[0])
            } else {
                1 + bin5(f.ball[0])
            };
            if t == 0 || t > pt {
                last.set((f.ball[0], f.ball_visible, t));
            }
            if goal_bins {
                let g = if !f.goal_visible {
                    1
                } else if f.goal[8] < 60.0 {
                    0
                } else if f.goal[8] > 100.0 {
                    2
                } else {
                    1
                };
                idx = idx * 3 + g;
            }
            return vec![idx as f64];
        }
        let w = e.soccer().world();
        let p = w.robot_pose(e.learner());
        let (c, s) = (p.heading.cos(), p.heading.sin());
        let rel = |x: f32, y: f32| ((x - p.x) * c + (y - p.y) * s, -(x - p.x) * s + (y - p.y) * c);
        let [bx, by] = w.ball_position();
        let [vx, vy] = w.ball_velocity();
        let (xs, ys) = rel(bx, by);
        let (vxs, vys) = (vx * c + vy * s, -vx * s + vy * c);
        let (gx, gy) = rel(2.0, 0.0);
        let f = e.features();
        let v = match which {
            OracleState::Gt => vec![xs, ys, vxs, vys, gy.atan2(gx)],
            OracleState::Gtpos => vec![xs, ys, gy.atan2(gx)],
            OracleState::Img1 => vec![f.ball[0], f32::from(u8::from(f.ball_visible))],
            OracleState::Img | OracleState::Imgx | OracleState::Imgxv => {
                vec![f.ball[0], f.ball[1], f32::from(u8::from(f.ball_visible)), f.goal[8]]
            }
        };
        v.into_iter().map(f64::from).collect()
    };
    let mut env = Task::new(SoccerConfig::default(), a.task.shooting(), 0)?;
    // Fitting rows from random exploration.
    let mut rw = RandomWalk::with_hold(5, 2, 8);
    let mut rows = Vec::new();
    for i in 0..150 {
        env.reset(900_000 + i)?;
        loop {
            rows.push(state(&env));
            let a = rw.act(&AgentView::of(env.soccer().world(), env.learner()));
            if env.step(a)?.done() {
                break;
            }
        }
    }
    if indexed {
        rows = (0..n_index).map(|i| vec![i as f64]).collect();
    }
    let bins = if indexed { n_index } else { a.bins };
    let seed = a.seed;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut q = LearnConfig::default().q;
    q.epsilon_decay_episodes = episodes * 7 / 10;
    set(&mut q.alpha, a.alpha);
    set(&mut q.lambda, a.lambda);
    set(&mut q.cut_traces, a.cut_traces);
    let mut learner: Box<dyn Learner> = if k > 0 {
        let qz = KMeansQuantizer::fit_rows(
            &KMeansConfig { k, max_iter: 50, leading_dims: None },
            &rows,
            &mut rng,
        )?;
        Box::new(TabularQ::new(qz, Action::COUNT, q)?)
    } else {
        let qz =
            BinQuantizer::fit_rows(&BinConfig { bins_per_dim: bins, leading_dims: None }, &rows)?;
        Box::new(TabularQ::new(qz, Action::COUNT, q)?)
    };
    let run = |env: &mut Task,
               learner: &mut Box<dyn Learner>,
               seed: u64,
               learn: bool,
               rng: &mut ChaCha8Rng|
     -> Result<bool> {
        env.reset(seed)?;
        let mut x = state(env);
        let sarsa = learn && learner.q_config().sarsa;
        let mut chosen: Option<usize> = None;
        loop {
            let a = if let Some(a) = chosen.take() {
                a
            } else if learn {
                learner.act(&x, rng)?
            } else {
                let qv = learner.q_values(&x)?;
                let best = qv.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                argmax_with_random_ties(&qv, best, rng)
            };
            let action = Action::from_index(a).unwrap_or(Action::Stop);
            let mut r = 0.0;
            let mut out = None;
            for _ in 0..rep {
                let t = env.step(action)?;
                r += t.reward;
                if t.outcome.is_some() {
                    out = t.outcome;
                    break;
                }
            }
            let xn = state(env);
            if learn {
                let term = out.is_some_and(|o| o != Outcome::Timeout);
                if sarsa {
                    let b = if term { None } else { Some(learner.act(&xn, rng)?) };
                    learner.update_sarsa(&x, a, r, b.map(|b| (xn.as_slice(), b)))?;
                    chosen = b.filter(|_| out.is_none());
                } else {
                    learner.update(&x, a, r, if term { None } else { Some(&xn) })?;
                }
            }
            if let Some(o) = out {
                if learn {
                    learner.end_episode();
                }
                return Ok(o == Outcome::Success);
            }
            x = xn;
        }
    };
    let mut curve = Vec::new();
    let mut wins = 0;
    let block = episodes / 10;
    for e in 0..episodes {
        wins += usize::from(run(
            &mut env,
            &mut learner,
            (seed << 20 | 1 << 41) + e as u64,
            true,
            &mut rng,
        )?);
        if (e + 1) % block == 0 {
            curve.push(wins * 1000 / episodes);
            wins = 0;
        }
    }
    let mut ev = 0;
    for i in 0..300 {
        ev += usize::from(run(&mut env, &mut learner, 3 << 40 | i, false, &mut rng)?);
    }
    let name = which.to_possible_value().map_or_else(String::new, |v| v.get_name().to_owned());
    println!("{name} bins {bins} k {k}: greedy {:.3} curve {curve:?}", ev as f64 / 300.0);
    if indexed {
        for i in 0..n_index {
            let qv = learner.q_values(&[i as f64])?;
            let best = (0..qv.len()).max_by(|&a, &b| qv[a].total_cmp(&qv[b])).unwrap_or(0);
            println!(
                "  state {i}: {:?}  q {:?}",
                Action::from_index(best).unwrap_or(Action::Stop),
                qv.iter().map(|v| (v * 1000.0).round() / 1000.0).collect::<Vec<_>>()
            );
        }
    }
    Ok(())
}

/// Table 2 for one task over `--seeds` seeds, with the learning flags.
fn table2_probe(a: &Table2Args) -> Result<()> {
    use cvasoccer_experiments::tables::{Table2Config, table2};
    let mut cfg = Table2Config { tasks: vec![a.task.into()], ..Table2Config::default() };
    cfg.seeds = a.seeds;
    cfg.first_seed = a.first_seed;
    let episodes = a.episodes.unwrap_or(cfg.run.learn.episodes);
    cfg.run.learn = cfg.run.learn.clone().with_episodes(episodes);
    a.learning.apply(&mut cfg.run.learn);
    cfg.run.shoot = a.task_ranges.shooting();
    a.search.apply(&mut cfg.run.search);
    let t = Instant::now();
    let r = table2(&cfg, None, None)?;
    for c in &r.cells {
        println!(
            "{:?} {:?}: {:.1} ± {:.1}  {:?}",
            c.task,
            c.state,
            c.mean * 100.0,
            c.std * 100.0,
            c.success.iter().map(|v| (v * 100.0).round()).collect::<Vec<_>>()
        );
        println!("    {}", outcome_line(&c.outcomes));
    }
    println!("{:.0} s", t.elapsed().as_secs_f64());
    Ok(())
}

/// The outcome fractions of `o` in % on one line.
fn outcome_line(o: &Outcomes) -> String {
    let parts: Vec<String> =
        o.fractions().iter().map(|(k, f)| format!("{k} {:.1}", 100.0 * f)).collect();
    parts.join(", ")
}

/// How greedy shooting episodes end: success, and the failures split by whether the shooter
/// ever touched the ball; for the learned policies of both state kinds and the scripted
/// image-x steering, on the same evaluation starts.
fn fails(a: &FailsArgs) -> Result<()> {
    let seed = a.seed;
    let mut run = RunConfig::default();
    let episodes = a.episodes.unwrap_or(run.learn.episodes);
    run.learn = run.learn.clone().with_episodes(episodes);
    set(&mut run.learn.eval_trials, a.trials);
    a.learning.apply(&mut run.learn);
    run.shoot = a.task.shooting();
    run.validate()?;
    let task = TaskKind::Shoot;
    let (log, models) = explore_and_identify(&run, task, seed)?;
    let tally = |name: &str, o: &Outcomes| {
        println!("{name:>8} ({} trials): {}", o.trials(), outcome_line(o))
    };
    for state in [StateKind::Current, StateKind::Cva] {
        if a.cells {
            let mut builder = StateBuilder::new(state, task, &models, run.learn.max_state_dims, 0)
                .coasting(run.learn.coast_steps)
                .holding(run.learn.hold_steps);
            let rows = builder.replay(&log)?;
            let (_, key) = fit_learner(&run.learn, task, &rows, &builder.blocks(), seed)?;
            println!("{state:?}: {} cells", key.map_or(0, |k| k.n_states()));
            continue;
        }
        // Table 2's run: the same training and the same evaluation episodes.
        let r = learn_with(&run, task, state, seed, &log, &models, None)?;
        tally(&format!("{state:?}"), &r.outcomes);
    }
    // The scripted image-x steering on the same evaluation starts.
    let mut env = Task::new(run.soccer.clone(), run.task(task), seed)?;
    let mut o = Outcomes::default();
    let first = evaluation_seed(seed);
    for i in 0..run.learn.eval_trials as u64 {
        env.reset(first.wrapping_add(i))?;
        let mut touched = false;
        let outcome = loop {
            let t = env.step(image_steer(&env, Action::Stop))?;
            touched |= t.events.ball_touched[env.learner()];
            if let Some(outcome) = t.outcome {
                break outcome;
            }
        };
        o.record(outcome, touched);
    }
    tally("image-x", &o);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;
    use clap::error::ErrorKind;

    fn parse(args: &[&str]) -> std::result::Result<Probe, clap::Error> {
        Cli::try_parse_from(std::iter::once("probe").chain(args.iter().copied())).map(|c| c.command)
    }

    #[test]
    fn command_is_well_formed() {
        Cli::command().debug_assert();
    }

    #[test]
    fn learn_defaults_are_the_old_environment_defaults() {
        let Ok(Probe::Shoot(run)) = parse(&["shoot"]) else { panic!("shoot did not parse") };
        assert_eq!((run.episodes, run.eval, run.seed), (1000, 300, 1));
        assert_eq!(run.learning.quantizer.kind(), None);
        assert_eq!(run.task, TaskArgs::default());
        assert_eq!(run.search, SearchArgs::default());
        // No flag: the run's own learning and search settings, the shooting task's defaults.
        let mut l = LearnConfig::default();
        run.learning.apply(&mut l);
        assert_eq!(l, LearnConfig::default());
        assert_eq!(run.task.shooting(), TaskConfig::of(TaskKind::Shoot));
        let mut s = RunConfig::default().search;
        run.search.apply(&mut s);
        assert_eq!(s, RunConfig::default().search);
    }

    #[test]
    fn learn_flags_set_their_settings() {
        let Ok(Probe::Learn { task, run }) = parse(&[
            "learn",
            "--task",
            "pass",
            "3000",
            "--alpha",
            "0.2",
            "--alpha-end",
            "0",
            "--lambda",
            "0.5",
            "--sarsa",
            "false",
            "--repeat",
            "4",
            "--kb",
            "7",
            "--kg",
            "3",
            "--kick-speed",
            "1.5,2.5",
            "--max-lag",
            "4",
            "--aic-lag",
        ]) else {
            panic!("learn did not parse")
        };
        assert_eq!((task, run.episodes), (TaskArg::Pass, 3000));
        let mut l = LearnConfig::default();
        run.learning.apply(&mut l);
        assert_eq!((l.q.alpha, l.q.alpha_end, l.q.lambda), (0.2, None, 0.5));
        assert!(!l.q.sarsa);
        assert_eq!(l.action_repeat, 4);
        assert_eq!(
            l.quantizer,
            QuantizerKind::PerObject(ObjectKMeansConfig { k: vec![7, 3], max_iter: 50 })
        );
        assert_eq!(run.task.shooting().kick_speed, [1.5, 2.5]);
        let mut s = RunConfig::default().search;
        run.search.apply(&mut s);
        assert_eq!((s.max_lag, s.lag_rule), (4, LagRule::CommonSample));
        assert!(matches!(parse(&["pass", "20"]), Ok(Probe::Pass(LearnRun { episodes: 20, .. }))));
    }

    #[test]
    fn every_subcommand_parses_its_flags() {
        let Ok(Probe::Ceiling(c)) = parse(&["ceiling", "--n", "20", "--weak", "0.3"]) else {
            panic!("ceiling")
        };
        assert_eq!((c.n, c.task.weak), (20, Some(0.3)));
        let Ok(Probe::Ceiling2(c)) = parse(&["ceiling2", "--max-steps", "90"]) else {
            panic!("ceiling2")
        };
        assert_eq!((c.n, c.task.shooting().max_steps), (100, 90));
        let Ok(Probe::Oracle(o)) = parse(&["oracle"]) else { panic!("oracle") };
        assert_eq!(
            (o.state, o.episodes, o.repeat, o.bins, o.k, o.goal, o.seed),
            (OracleState::Gt, 3000, 6, 5, 0, false, 1)
        );
        let Ok(Probe::Oracle(o)) = parse(&[
            "oracle",
            "--state",
            "imgxv",
            "--goal",
            "--episodes",
            "50",
            "--cut-traces",
            "true",
        ]) else {
            panic!("oracle with flags")
        };
        assert_eq!(
            (o.state, o.goal, o.episodes, o.cut_traces),
            (OracleState::Imgxv, true, 50, Some(true))
        );
        let Ok(Probe::Table2(t)) = parse(&["table2"]) else { panic!("table2") };
        assert_eq!((t.task, t.seeds, t.first_seed, t.episodes), (TaskArg::Shoot, 10, 1, None));
        let Ok(Probe::Table2(t)) = parse(&[
            "table2",
            "pass",
            "--seeds",
            "3",
            "--first-seed",
            "101",
            "--bins",
            "4",
            "--lead",
            "2",
        ]) else {
            panic!("table2 with flags")
        };
        assert_eq!((t.task, t.seeds, t.first_seed), (TaskArg::Pass, 3, 101));
        assert_eq!(
            t.learning.quantizer.kind(),
            Some(QuantizerKind::Bins(BinConfig { bins_per_dim: 4, leading_dims: Some(2) }))
        );
        let Ok(Probe::Fails(f)) = parse(&[
            "fails",
            "--cells",
            "--trials",
            "50",
            "--object-bins",
            "3,2",
            "--object-dims",
            "2,1",
        ]) else {
            panic!("fails")
        };
        assert_eq!((f.seed, f.cells, f.trials), (1, true, Some(50)));
        assert_eq!(
            f.learning.quantizer.kind(),
            Some(QuantizerKind::ObjectBins(ObjectBinsConfig {
                bins: vec![3, 2],
                dims: vec![2, 1]
            }))
        );
        let Ok(Probe::Ident(i)) = parse(&["ident"]) else { panic!("ident") };
        assert_eq!((i.max_lag, i.seed), (None, 7));
        let Ok(Probe::Ident(i)) =
            parse(&["ident", "--max-lag", "10", "--explore-hold", "2,8", "--feature-noise", "0.5"])
        else {
            panic!("ident with flags")
        };
        assert_eq!(
            (i.max_lag, i.explore_hold, i.feature_noise),
            (Some(10), Some([2, 8]), Some(0.5))
        );
        let Ok(Probe::Rewrite { dir }) = parse(&["rewrite"]) else { panic!("rewrite") };
        assert_eq!(dir, PathBuf::from("results"));
        let Ok(Probe::Rewrite { dir }) = parse(&["rewrite", "out/run1"]) else {
            panic!("rewrite DIR")
        };
        assert_eq!(dir, PathBuf::from("out/run1"));
        let Ok(Probe::Learn { run, .. }) = parse(&["learn", "--tiles", "--n-tilings", "4"]) else {
            panic!("tiles")
        };
        assert_eq!(
            run.learning.quantizer.kind(),
            Some(QuantizerKind::Tiles(TileConfig { n_tilings: 4, ..TileConfig::default() }))
        );
    }

    /// The message of a refused command line, and that it is a usage error (exit code 2).
    fn refused(args: &[&str]) -> (ErrorKind, String) {
        let e = parse(args).err().unwrap_or_else(|| panic!("{args:?} was accepted"));
        assert!(e.use_stderr());
        assert_eq!(e.exit_code(), 2);
        (e.kind(), e.to_string())
    }

    #[test]
    fn bad_values_are_refused_naming_the_flag() {
        let (kind, msg) = refused(&["shoot", "--alpha", "fast"]);
        assert_eq!(kind, ErrorKind::ValueValidation);
        assert!(msg.contains("--alpha") && msg.contains("needs a finite number"), "{msg}");
        let (_, msg) = refused(&["shoot", "0"]);
        assert!(msg.contains("needs a positive integer"), "{msg}");
        let (_, msg) = refused(&["ceiling", "--kick-angle", "0.5"]);
        assert!(msg.contains("--kick-angle") && msg.contains("LO,HI"), "{msg}");
        let (_, msg) = refused(&["ceiling", "--kick-angle", "0.5,0.1"]);
        assert!(msg.contains("LO <= HI"), "{msg}");
        let (_, msg) = refused(&["oracle", "--state", "truth"]);
        assert!(msg.contains("truth") && msg.contains("gtpos"), "{msg}");
        let (_, msg) = refused(&["oracle", "--episodes", "5"]);
        assert!(msg.contains("--episodes"), "{msg}");
        let (_, msg) = refused(&["shoot", "--sarsa", "maybe"]);
        assert!(msg.contains("--sarsa"), "{msg}");
    }

    #[test]
    fn inconsistent_flags_are_refused() {
        // Two quantisers.
        assert_eq!(refused(&["shoot", "--k", "10", "--bins", "4"]).0, ErrorKind::ArgumentConflict);
        // A setting of a quantiser that was not chosen.
        assert_eq!(refused(&["shoot", "--lead", "2"]).0, ErrorKind::MissingRequiredArgument);
        assert_eq!(
            refused(&["fails", "--object-bins", "3,2"]).0,
            ErrorKind::MissingRequiredArgument
        );
        assert_eq!(refused(&["ident", "--aic-lag"]).0, ErrorKind::MissingRequiredArgument);
        // The old environment-variable spelling is no subcommand, and there is no default one.
        assert_eq!(refused(&["K=10"]).0, ErrorKind::InvalidSubcommand);
        assert_eq!(refused(&[]).0, ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand);
    }
}

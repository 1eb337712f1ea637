//! The probes' flags: one clap struct per group of settings, each applied onto the defaults.

use super::*;

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum TaskArg {
    Shoot,
    Pass,
}

/// The settings of a `learn` run.
#[derive(Debug, Clone, PartialEq, Args)]
pub(crate) struct LearnRun {
    /// Training episodes (the decay schedules scale with them).
    #[arg(default_value_t = 1000, value_parser = positive)]
    pub(crate) episodes: usize,
    /// Evaluation trials.
    #[arg(long, default_value_t = 300, value_parser = positive)]
    pub(crate) eval: usize,
    /// The run's seed.
    #[arg(long, default_value_t = 1)]
    pub(crate) seed: u64,
    #[command(flatten)]
    pub(crate) learning: LearningArgs,
    #[command(flatten)]
    pub(crate) task: TaskArgs,
    #[command(flatten)]
    pub(crate) search: SearchArgs,
}

/// Learning settings over the defaults (a flag left out keeps the default).
#[derive(Debug, Clone, PartialEq, Args)]
pub(crate) struct LearningArgs {
    /// Learning rate α (the first one when it decays).
    #[arg(long, value_parser = finite)]
    pub(crate) alpha: Option<f64>,
    /// Final learning rate; 0 keeps α constant.
    #[arg(long, value_parser = non_negative)]
    pub(crate) alpha_end: Option<f64>,
    /// Trace decay λ.
    #[arg(long, value_parser = finite)]
    pub(crate) lambda: Option<f64>,
    /// Discount γ.
    #[arg(long, value_parser = finite)]
    pub(crate) gamma: Option<f64>,
    /// Cut the traces after an exploring action (Watkins), `true` or `false`.
    #[arg(long)]
    pub(crate) cut_traces: Option<bool>,
    /// Sarsa(λ) (`true`) or Q-learning (`false`).
    #[arg(long)]
    pub(crate) sarsa: Option<bool>,
    /// Initial action value.
    #[arg(long, value_parser = finite)]
    pub(crate) q0: Option<f64>,
    /// Initial exploration ε.
    #[arg(long, value_parser = finite)]
    pub(crate) epsilon: Option<f64>,
    /// Evaluation ε (random actions of the greedy policy).
    #[arg(long, value_parser = finite)]
    pub(crate) eval_epsilon: Option<f64>,
    /// Camera frames each action is held (≥ 1).
    #[arg(long, value_parser = positive_u32)]
    pub(crate) repeat: Option<u32>,
    /// Largest number of state dimensions taken from each model.
    #[arg(long, value_parser = positive)]
    pub(crate) dims: Option<usize>,
    /// Hold an action until the discrete state changes, `true` or `false`.
    #[arg(long)]
    pub(crate) hold: Option<bool>,
    /// With `--hold true`: hold at most this many frames.
    #[arg(long)]
    pub(crate) max_hold: Option<u32>,
    /// Steps an object out of view is coasted by its estimator.
    #[arg(long)]
    pub(crate) coast: Option<u32>,
    /// Steps the last seen block is held after an object leaves the view.
    #[arg(long)]
    pub(crate) hold_last: Option<u32>,
    /// Policy selection: episodes between checks (0 turns selection off).
    #[arg(long)]
    pub(crate) select_every: Option<usize>,
    /// Policy selection: first check after this many episodes.
    #[arg(long)]
    pub(crate) select_from: Option<usize>,
    /// Policy selection: validation trials per check.
    #[arg(long)]
    pub(crate) select_trials: Option<usize>,
    #[command(flatten)]
    pub(crate) quantizer: QuantizerArgs,
}

/// The quantiser and its settings (none given: the configured one).
#[derive(Debug, Clone, PartialEq, Args)]
#[group(skip)]
pub(crate) struct QuantizerArgs {
    #[command(flatten)]
    pub(crate) choice: QuantizerChoice,
    /// Per-object leading dimensions binned per object, comma-separated (with `--object-bins`).
    #[arg(long, value_delimiter = ',', requires = "object_bins")]
    pub(crate) object_dims: Option<Vec<usize>>,
    /// With `--bins`: bin only the leading dimensions (0: all).
    #[arg(long, requires = "bins")]
    pub(crate) lead: Option<usize>,
    /// With `--kb`: the goal's codewords.
    #[arg(long, default_value_t = 5, requires = "kb", value_parser = positive)]
    pub(crate) kg: usize,
    /// With `--tiles`: number of tilings.
    #[arg(long, requires = "tiles", value_parser = positive)]
    pub(crate) n_tilings: Option<usize>,
    /// With `--tiles`: tiles per dimension.
    #[arg(long, requires = "tiles", value_parser = positive)]
    pub(crate) tiles_per_dim: Option<usize>,
}

/// At most one quantiser.
#[derive(Debug, Clone, Default, PartialEq, Args)]
#[group(id = "quantizer", multiple = false)]
pub(crate) struct QuantizerChoice {
    /// k-means with this many codewords.
    #[arg(long, value_parser = positive)]
    pub(crate) k: Option<usize>,
    /// Quantile bins per dimension.
    #[arg(long, value_parser = positive)]
    pub(crate) bins: Option<usize>,
    /// Per-object k-means: the ball's codewords (the goal's: `--kg`).
    #[arg(long, value_parser = positive)]
    pub(crate) kb: Option<usize>,
    /// Per-object bins per object, comma-separated (with `--object-dims`).
    #[arg(long, value_delimiter = ',', requires = "object_dims", value_parser = positive)]
    pub(crate) object_bins: Option<Vec<usize>>,
    /// Tile coding.
    #[arg(long)]
    pub(crate) tiles: bool,
}

/// The shooting task's ranges over its defaults (`LO,HI`; a flag left out keeps the default).
#[derive(Debug, Clone, Default, PartialEq, Args)]
pub(crate) struct TaskArgs {
    /// Kick angle range.
    #[arg(long, value_name = "LO,HI", value_parser = range)]
    pub(crate) kick_angle: Option<[f32; 2]>,
    /// Kick speed range.
    #[arg(long, value_name = "LO,HI", value_parser = range)]
    pub(crate) kick_speed: Option<[f32; 2]>,
    /// Range of the crossing point ahead of the shooter.
    #[arg(long, value_name = "LO,HI", value_parser = range)]
    pub(crate) cross_ahead: Option<[f32; 2]>,
    /// Passer distance range.
    #[arg(long, value_name = "LO,HI", value_parser = range)]
    pub(crate) passer_distance: Option<[f32; 2]>,
    /// Weak-kick shortfall range.
    #[arg(long, value_name = "LO,HI", value_parser = range)]
    pub(crate) weak_kick_short: Option<[f32; 2]>,
    /// Shooter distance range.
    #[arg(long, value_name = "LO,HI", value_parser = range)]
    pub(crate) shooter_distance: Option<[f32; 2]>,
    /// Weak-kick fraction (`ceiling`: default 0).
    #[arg(long, value_parser = finite_f32)]
    pub(crate) weak: Option<f32>,
    /// Step limit of an episode.
    #[arg(long, value_parser = positive_u32)]
    pub(crate) max_steps: Option<u32>,
}

/// The lag search over its defaults.
#[derive(Debug, Clone, Default, PartialEq, Args)]
pub(crate) struct SearchArgs {
    /// Largest lag searched.
    #[arg(long, value_parser = positive)]
    pub(crate) max_lag: Option<usize>,
    /// The parsimonious lag rule's tolerance (nats per output).
    #[arg(long, value_parser = non_negative)]
    pub(crate) lag_tolerance: Option<f64>,
    /// Take the lag at AIC's minimum on the common sample instead of the parsimonious rule.
    #[arg(long)]
    pub(crate) aic_lag: bool,
}

#[derive(Debug, Clone, PartialEq, Args)]
pub(crate) struct CeilingArgs {
    /// Episodes per policy.
    #[arg(long, default_value_t = 100, value_parser = positive_u64)]
    pub(crate) n: u64,
    #[command(flatten)]
    pub(crate) task: TaskArgs,
}

/// The hand-made states of the `oracle` probe.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum OracleState {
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
pub(crate) struct OracleArgs {
    /// The state.
    #[arg(long, value_enum, default_value_t = OracleState::Gt)]
    pub(crate) state: OracleState,
    /// Training episodes (≥ 10: the curve has ten points).
    #[arg(long, default_value_t = 3000, value_parser = clap::value_parser!(u64).range(10..))]
    pub(crate) episodes: u64,
    /// Camera frames each action is held.
    #[arg(long, default_value_t = 6, value_parser = positive_u32)]
    pub(crate) repeat: u32,
    /// Quantile bins per dimension (the continuous states).
    #[arg(long, default_value_t = 5, value_parser = positive)]
    pub(crate) bins: usize,
    /// k-means with this many codewords instead of bins (0: bins).
    #[arg(long, default_value_t = 0)]
    pub(crate) k: usize,
    /// The indexed states (`imgx`, `imgxv`) times three goal-x bands.
    #[arg(long)]
    pub(crate) goal: bool,
    /// The seed.
    #[arg(long, default_value_t = 1)]
    pub(crate) seed: u64,
    /// Learning rate α.
    #[arg(long, value_parser = finite)]
    pub(crate) alpha: Option<f64>,
    /// Trace decay λ.
    #[arg(long, value_parser = finite)]
    pub(crate) lambda: Option<f64>,
    /// Cut the traces after an exploring action, `true` or `false`.
    #[arg(long)]
    pub(crate) cut_traces: Option<bool>,
    #[command(flatten)]
    pub(crate) task: TaskArgs,
}

#[derive(Debug, Clone, PartialEq, Args)]
pub(crate) struct Table2Args {
    /// The task.
    #[arg(value_enum, default_value_t = TaskArg::Shoot)]
    pub(crate) task: TaskArg,
    /// Number of seeds.
    #[arg(long, default_value_t = 10, value_parser = positive)]
    pub(crate) seeds: usize,
    /// First seed.
    #[arg(long, default_value_t = 1)]
    pub(crate) first_seed: u64,
    /// Training episodes (default: Table 2's).
    #[arg(long, value_parser = positive)]
    pub(crate) episodes: Option<usize>,
    #[command(flatten)]
    pub(crate) learning: LearningArgs,
    #[command(flatten)]
    pub(crate) task_ranges: TaskArgs,
    #[command(flatten)]
    pub(crate) search: SearchArgs,
}

#[derive(Debug, Clone, PartialEq, Args)]
pub(crate) struct FailsArgs {
    /// The run's seed.
    #[arg(long, default_value_t = 1)]
    pub(crate) seed: u64,
    /// Training episodes (default: the run's).
    #[arg(long, value_parser = positive)]
    pub(crate) episodes: Option<usize>,
    /// Evaluation trials (default: the run's).
    #[arg(long, value_parser = positive)]
    pub(crate) trials: Option<usize>,
    /// Only count the quantiser's cells of each state kind.
    #[arg(long)]
    pub(crate) cells: bool,
    #[command(flatten)]
    pub(crate) learning: LearningArgs,
    #[command(flatten)]
    pub(crate) task: TaskArgs,
}

#[derive(Debug, Clone, PartialEq, Args)]
pub(crate) struct IdentArgs {
    /// The best criterion at every lag up to this one, for the ball and the goal (instead of the
    /// noise and criterion variants).
    #[arg(long, value_parser = positive)]
    pub(crate) max_lag: Option<usize>,
    /// The exploration's seed.
    #[arg(long, default_value_t = 7)]
    pub(crate) seed: u64,
    /// With `--max-lag`: feature measurement noise (pixels; default: the task's).
    #[arg(long, requires = "max_lag", value_parser = non_negative_f32)]
    pub(crate) feature_noise: Option<f32>,
    /// With `--max-lag`: the parsimonious lag rule's tolerance.
    #[arg(long, requires = "max_lag", value_parser = non_negative)]
    pub(crate) lag_tolerance: Option<f64>,
    /// With `--max-lag`: AIC's lag on the common sample instead of the parsimonious rule.
    #[arg(long, requires = "max_lag")]
    pub(crate) aic_lag: bool,
    /// With `--max-lag`: how long each random exploring action is held (steps, `LO,HI`).
    #[arg(long, value_name = "LO,HI", requires = "max_lag", value_parser = hold_range)]
    pub(crate) explore_hold: Option<[u32; 2]>,
}

pub(crate) fn positive(v: &str) -> std::result::Result<usize, String> {
    match v.parse::<usize>() {
        Ok(n) if n > 0 => Ok(n),
        _ => Err(format!("needs a positive integer, got {v:?}")),
    }
}

pub(crate) fn positive_u32(v: &str) -> std::result::Result<u32, String> {
    match v.parse::<u32>() {
        Ok(n) if n > 0 => Ok(n),
        _ => Err(format!("needs a positive integer, got {v:?}")),
    }
}

pub(crate) fn positive_u64(v: &str) -> std::result::Result<u64, String> {
    match v.parse::<u64>() {
        Ok(n) if n > 0 => Ok(n),
        _ => Err(format!("needs a positive integer, got {v:?}")),
    }
}

pub(crate) fn finite(v: &str) -> std::result::Result<f64, String> {
    match v.parse::<f64>() {
        Ok(x) if x.is_finite() => Ok(x),
        _ => Err(format!("needs a finite number, got {v:?}")),
    }
}

pub(crate) fn non_negative(v: &str) -> std::result::Result<f64, String> {
    match finite(v) {
        Ok(x) if x >= 0.0 => Ok(x),
        _ => Err(format!("needs a number >= 0, got {v:?}")),
    }
}

pub(crate) fn finite_f32(v: &str) -> std::result::Result<f32, String> {
    match v.parse::<f32>() {
        Ok(x) if x.is_finite() => Ok(x),
        _ => Err(format!("needs a finite number, got {v:?}")),
    }
}

pub(crate) fn non_negative_f32(v: &str) -> std::result::Result<f32, String> {
    match finite_f32(v) {
        Ok(x) if x >= 0.0 => Ok(x),
        _ => Err(format!("needs a number >= 0, got {v:?}")),
    }
}

/// `LO,HI` with LO ≤ HI.
pub(crate) fn pair<T: std::str::FromStr + PartialOrd + Copy>(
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

pub(crate) fn range(v: &str) -> std::result::Result<[f32; 2], String> {
    pair(v, f32::is_finite, "finite numbers")
}

pub(crate) fn hold_range(v: &str) -> std::result::Result<[u32; 2], String> {
    pair(v, |n: u32| n > 0, "positive integers")
}

pub(crate) fn directory(v: &str) -> std::result::Result<PathBuf, String> {
    if v.is_empty() { Err("needs a directory".into()) } else { Ok(PathBuf::from(v)) }
}

impl SearchArgs {
    /// These settings over `s`.
    pub(crate) fn apply(&self, s: &mut SearchParams) {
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

pub(crate) fn set<T>(slot: &mut T, value: Option<T>) {
    if let Some(v) = value {
        *slot = v;
    }
}

impl LearningArgs {
    /// These settings over `l`.
    pub(crate) fn apply(&self, l: &mut LearnConfig) {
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
    pub(crate) fn kind(&self) -> Option<QuantizerKind> {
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
    pub(crate) fn shooting(&self) -> TaskConfig {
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

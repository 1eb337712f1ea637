//! Table 2: success rates of the two tasks, current features against CVA states, over seeds.

use std::sync::atomic::AtomicBool;

use indicatif::ProgressBar;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::{
    Outcomes, RunConfig, RunResult, StateKind, cancelled, explore_and_identify, learn_with,
};
use cvasoccer_sim::error::{Error, Result};
use cvasoccer_sim::task::TaskKind;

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
    /// The state kinds compared (default: the paper's two, [`StateKind::PAPER`]).
    pub states: Vec<StateKind>,
    /// The seed ranges of the protocol: Table 2 says which its seeds belong to.
    pub protocol: Protocol,
}

/// The seeds of the protocol: every default is chosen on the tuning seeds, with the same budget
/// for every state kind, and the reported tables run on the report seeds, which played no part
/// in any choice. The two ranges are disjoint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Protocol {
    /// First and last tuning seed (inclusive).
    pub tuning: [u64; 2],
    /// First and last report seed (inclusive).
    pub report: [u64; 2],
}

impl Default for Protocol {
    fn default() -> Self {
        Self { tuning: [101, 140], report: [1, 20] }
    }
}

impl Protocol {
    /// Checks that both ranges are ordered and disjoint.
    pub fn validate(&self) -> Result<()> {
        let [a, b] = self.tuning;
        let [c, d] = self.report;
        if a > b || c > d || (a <= d && c <= b) {
            return Err(Error::InvalidConfig {
                field: "table2.protocol",
                reason: format!(
                    "tuning seeds {a}..={b} and report seeds {c}..={d} must be ordered, \
                     disjoint ranges"
                ),
            });
        }
        Ok(())
    }

    /// Which range seeds `first..first + n` belong to: `"report"`, `"tuning"`, or `"other"`
    /// (partly or wholly outside both).
    #[must_use]
    pub fn role(&self, first: u64, n: usize) -> &'static str {
        let last = first.saturating_add((n as u64).saturating_sub(1));
        let inside = |r: [u64; 2]| first >= r[0] && last <= r[1];
        if inside(self.report) {
            "report"
        } else if inside(self.tuning) {
            "tuning"
        } else {
            "other"
        }
    }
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
        self.protocol.validate()?;
        if self.states.is_empty() {
            return Err(Error::InvalidConfig {
                field: "table2.states",
                reason: "must name at least one state kind".into(),
            });
        }
        crate::check_no_repeats("table2.states", &self.states, |k| k.name().to_owned())?;
        if self.tasks.is_empty() {
            return Err(Error::InvalidConfig {
                field: "table2.tasks",
                reason: "must name at least one task".into(),
            });
        }
        crate::check_no_repeats("table2.tasks", &self.tasks, |t| format!("{t:?}"))?;
        Ok(())
    }
}

impl Default for Table2Config {
    fn default() -> Self {
        let protocol = Protocol::default();
        Self {
            run: RunConfig::default(),
            seeds: (protocol.report[1] - protocol.report[0] + 1) as usize,
            first_seed: protocol.report[0],
            tasks: TaskKind::ALL.to_vec(),
            states: StateKind::PAPER.to_vec(),
            protocol,
        }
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
    /// The seeds run: first and last.
    #[serde(default)]
    pub seeds: [u64; 2],
    /// Which seeds of the protocol these are: `"report"`, `"tuning"` or `"other"`.
    #[serde(default)]
    pub seed_role: String,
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
            for &state in &config.states {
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
        for &state in &config.states {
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
    Ok(Table2 {
        cells,
        runs,
        paper: PAPER_TABLE2.to_vec(),
        seeds: [config.first_seed, config.first_seed + config.seeds as u64 - 1],
        seed_role: config.protocol.role(config.first_seed, config.seeds).to_string(),
    })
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

//! Table 1: the identified lag, order and log|R̂| of each observed object in simulation.

use std::sync::atomic::AtomicBool;

use cvasoccer_core::order::{Identification, SearchParams, identify};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::*;
use crate::{ExplorationLog, MIN_SEGMENT, Object, RunConfig, cancelled};
use cvasoccer_sim::error::Result;
use cvasoccer_sim::task::TaskKind;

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
    /// Seeds of the table (`seed`, `seed + 1`, …; run in parallel); default 10. The main rows,
    /// the search curves and the short-hold rows are those of the first seed; every row's lag,
    /// order and log|R̂| are also summarised over all seeds ([`Table1::spread`]).
    pub seeds: usize,
}

impl Default for Table1Config {
    fn default() -> Self {
        Self {
            run: with_table_order_cap(RunConfig::default()),
            agents: AgentExploreConfig::default(),
            short_hold: Some([1, 3]),
            seeds: 10,
        }
    }
}

impl Table1Config {
    /// Checks every setting before anything runs.
    ///
    /// # Errors
    /// [`cvasoccer_sim::Error::InvalidConfig`] naming the first bad setting.
    pub fn validate(&self) -> Result<()> {
        self.run.validate()?;
        self.agents.validate("table1.agents")?;
        if let Some(hold) = self.short_hold {
            crate::check_hold("table1.short_hold", hold)?;
        }
        seed_list("table1.seeds", 0, self.seeds)?;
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
    /// The seeds the table ran with; `rows` are those of the first.
    #[serde(default)]
    pub seeds: Vec<u64>,
    /// Every row over all seeds: the chosen lags and orders, log|R̂| as mean ± std.
    #[serde(default)]
    pub spread: Vec<RowSpread>,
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

pub(crate) fn identify_row(
    agent: &str,
    log: &ExplorationLog,
    object: Object,
    search: &SearchParams,
) -> Result<(ModelRow, Identification)> {
    let data = log.io_data(object, MIN_SEGMENT)?;
    let id = identify(&data, search)?;
    Ok((ModelRow::of(agent, &id, &data)?, id))
}

/// Runs Table 1 with the seeds `seed`, `seed + 1`, … ([`Table1Config::seeds`]), in parallel.
pub fn table1(config: &Table1Config, seed: u64, cancel: Option<&AtomicBool>) -> Result<Table1> {
    config.validate()?;
    let seeds = seed_list("table1.seeds", seed, config.seeds)?;
    let per_seed: Vec<Result<Vec<(ModelRow, Identification)>>> =
        seeds.par_iter().map(|&s| table1_rows(&config.run, &config.agents, s, cancel)).collect();
    let per_seed: Vec<Vec<(ModelRow, Identification)>> =
        per_seed.into_iter().collect::<Result<_>>()?;
    let tables: Vec<Vec<ModelRow>> =
        per_seed.iter().map(|t| t.iter().map(|(r, _)| r.clone()).collect()).collect();
    let spread = RowSpread::all(&tables);
    let mut rows = Vec::new();
    let mut search = Vec::new();
    for (row, id) in per_seed.into_iter().next().unwrap_or_default() {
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
    Ok(Table1 {
        rows,
        paper: PAPER_TABLE1.to_vec(),
        search,
        short_hold_rows,
        short_hold,
        seeds,
        spread,
    })
}

/// Table 1's four identifications: goal, ball, random walk, move to the ball.
fn table1_rows(
    run: &RunConfig,
    agents: &AgentExploreConfig,
    seed: u64,
    cancel: Option<&AtomicBool>,
) -> Result<Vec<(ModelRow, Identification)>> {
    let log = crate::explore(
        &run.soccer,
        &cvasoccer_sim::task::TaskConfig::of(TaskKind::Shoot),
        &run.explore,
        crate::exploration_seed(seed),
    )?;
    cancelled(cancel)?;
    let jobs: [(&str, Option<OtherBehaviour>, Object); 4] = [
        ("goal", None, Object::Goal),
        ("ball", None, Object::Ball),
        ("random walk", Some(OtherBehaviour::RandomWalk), Object::Robot),
        ("move to the ball", Some(OtherBehaviour::MoveToBall), Object::Robot),
    ];
    // Both behaviours of the other robot from the same episode starts.
    let block = crate::episode_block(seed, crate::AGENTS_STREAM);
    let results: Vec<Result<(ModelRow, Identification)>> = jobs
        .par_iter()
        .map(|&(name, behaviour, object)| match behaviour {
            None => identify_row(name, &log, object, &run.search),
            Some(b) => {
                let other = explore_other(&run.soccer, b, agents, block, cancel)?;
                identify_row(name, &other, object, &run.search)
            }
        })
        .collect();
    results.into_iter().collect()
}

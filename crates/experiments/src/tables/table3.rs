//! Table 3: identification with the noisy camera from both robots' viewpoints, and the model swap.

use std::sync::atomic::AtomicBool;

use cvasoccer_core::order::Identification;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::*;
use crate::{ExplorationLog, LoggedStep, MIN_SEGMENT, Object, RunConfig, cancelled};
use cvasoccer_sim::agents::{Agent, AgentView, Passer, RandomWalk};
use cvasoccer_sim::camera::NoiseMode;
use cvasoccer_sim::error::Result;
use cvasoccer_sim::perception::{Soccer, SoccerConfig, Viewers};
use cvasoccer_sim::robot::Action;
use cvasoccer_sim::task::add_feature_noise;
use cvasoccer_sim::world::{NUM_ROBOTS, PASSER};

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
    /// Seeds of the table (`seed`, `seed + 1`, …; run in parallel); default 10. The main rows and
    /// swap rows are those of the first seed; [`Table3`]'s spreads summarise all seeds.
    pub seeds: usize,
}

impl Table3Config {
    /// Checks every setting before anything runs.
    ///
    /// # Errors
    /// [`cvasoccer_sim::Error::InvalidConfig`] naming the first bad setting.
    pub fn validate(&self) -> Result<()> {
        self.run.validate()?;
        crate::check_steps("table3", self.episodes, self.steps)?;
        seed_list("table3.seeds", 0, self.seeds)?;
        cvasoccer_sim::config::non_negative("table3.feature_noise", self.feature_noise)
    }
}

impl Default for Table3Config {
    fn default() -> Self {
        Self {
            run: with_table_order_cap(RunConfig::default()),
            episodes: 120,
            steps: 150,
            feature_noise: cvasoccer_sim::task::TaskConfig::default().feature_noise,
            seeds: 10,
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
    /// The seeds the table ran with; the rows above are those of the first.
    #[serde(default)]
    pub seeds: Vec<u64>,
    /// From the shooter, over all seeds.
    #[serde(default)]
    pub shooter_spread: Vec<RowSpread>,
    /// From the passer, over all seeds.
    #[serde(default)]
    pub passer_spread: Vec<RowSpread>,
    /// The swap over all seeds, in the order of `swap`.
    #[serde(default)]
    pub swap_spread: Vec<SwapSpread>,
}

/// One swap row over seeds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SwapSpread {
    /// "ball" or "other robot".
    pub object: String,
    /// Whose model.
    pub model_of: String,
    /// Whose observations.
    pub data_of: String,
    /// The summed MSE (pixels²).
    pub mse: MeanStd,
    /// log det of the error covariance (pixels).
    pub log_det: MeanStd,
    /// Seeds in which this model's log det on these data exceeds that of the data owner's own
    /// model (0 for the owner's own rows): the swap predicts worse.
    pub worse_than_own: usize,
    /// Seeds with both rows (this one and the owner's own).
    pub compared: usize,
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
    let (robot, radius) = (soccer.world.robots[PASSER].clone(), soccer.world.ball.radius);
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
                eps[i].push(LoggedStep { u: u[i], features: f, truth: None });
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

/// One seed's Table 3: the rows from the shooter, from the passer, and the swap.
type Table3Once = (Vec<ModelRow>, Vec<ModelRow>, Vec<SwapRow>);

/// Runs Table 3 and the model swap with the seeds `seed`, `seed + 1`, …
/// ([`Table3Config::seeds`]), in parallel.
pub fn table3(config: &Table3Config, seed: u64, cancel: Option<&AtomicBool>) -> Result<Table3> {
    config.validate()?;
    let mut soccer = config.run.soccer.clone();
    soccer.camera.noise = NoiseMode::Real;
    let seeds = seed_list("table3.seeds", seed, config.seeds)?;
    let runs: Vec<Result<Table3Once>> =
        seeds.par_iter().map(|&s| table3_once(config, &soccer, s, cancel)).collect();
    let runs: Vec<Table3Once> = runs.into_iter().collect::<Result<_>>()?;
    let shooter_tables: Vec<Vec<ModelRow>> = runs.iter().map(|r| r.0.clone()).collect();
    let passer_tables: Vec<Vec<ModelRow>> = runs.iter().map(|r| r.1.clone()).collect();
    let swaps: Vec<&Vec<SwapRow>> = runs.iter().map(|r| &r.2).collect();
    let swap_spread = swap_spread(&swaps);
    let (shooter, passer, swap) = runs.into_iter().next().unwrap_or_default();
    Ok(Table3 {
        shooter,
        passer,
        paper_shooter: PAPER_TABLE3_SHOOTER.to_vec(),
        paper_passer: PAPER_TABLE3_PASSER.to_vec(),
        swap,
        seeds,
        shooter_spread: RowSpread::all(&shooter_tables),
        passer_spread: RowSpread::all(&passer_tables),
        swap_spread,
    })
}

/// The swap rows of every seed summarised, in the first seed's row order.
fn swap_spread(swaps: &[&Vec<SwapRow>]) -> Vec<SwapSpread> {
    let Some(first) = swaps.first() else { return Vec::new() };
    let find = |v: &Vec<SwapRow>, object: &str, model_of: &str, data_of: &str| {
        v.iter()
            .find(|r| r.object == object && r.model_of == model_of && r.data_of == data_of)
            .cloned()
    };
    first
        .iter()
        .map(|r| {
            let same: Vec<SwapRow> =
                swaps.iter().filter_map(|v| find(v, &r.object, &r.model_of, &r.data_of)).collect();
            let (mut worse, mut compared) = (0, 0);
            for v in swaps {
                if let (Some(this), Some(own)) = (
                    find(v, &r.object, &r.model_of, &r.data_of),
                    find(v, &r.object, &r.data_of, &r.data_of),
                ) {
                    compared += 1;
                    worse += usize::from(this.log_det > own.log_det);
                }
            }
            SwapSpread {
                object: r.object.clone(),
                model_of: r.model_of.clone(),
                data_of: r.data_of.clone(),
                mse: MeanStd::of(same.iter().map(|x| x.mse)),
                log_det: MeanStd::of(same.iter().map(|x| x.log_det)),
                worse_than_own: worse,
                compared,
            }
        })
        .collect()
}

fn table3_once(
    config: &Table3Config,
    soccer: &SoccerConfig,
    seed: u64,
    cancel: Option<&AtomicBool>,
) -> Result<Table3Once> {
    let block = crate::episode_block(seed, crate::PAIR_STREAM);
    let [shooter_log, passer_log] = explore_pair(soccer, config, block, cancel)?;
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
    Ok((strip(&tables[0]), strip(&tables[1]), swap))
}

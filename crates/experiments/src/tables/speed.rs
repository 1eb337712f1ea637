//! The learners against the kick speed: one learner per state kind, trained in the shooting
//! task of a run, scored at every point of the task diagnostic's grid beside the scripted
//! shooters.

use std::sync::atomic::AtomicBool;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::{
    DiagnosticConfig, RunConfig, StateKind, cancelled, explore_and_identify, train_learner,
};
use cvasoccer_sim::error::{Error, Result};
use cvasoccer_sim::task::{Task, TaskKind};

/// Settings of the learners' speed curves.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SpeedCurvesConfig {
    /// The run the learners train in (its shooting task); default the anticipation setting.
    pub run: RunConfig,
    /// The state kinds, one learner each (default: all of them).
    pub states: Vec<StateKind>,
    /// The run seed (exploration, identification and training; default 1, a report seed).
    pub seed: u64,
    /// Greedy evaluation episodes per grid point (the grid itself is the diagnostic's).
    pub trials: usize,
}

impl Default for SpeedCurvesConfig {
    fn default() -> Self {
        Self {
            run: RunConfig::anticipation(),
            states: StateKind::ALL.to_vec(),
            seed: 1,
            trials: 100,
        }
    }
}

impl SpeedCurvesConfig {
    /// Checks the run, the state kinds (at least one, no repeats) and the trial count.
    pub fn validate(&self) -> Result<()> {
        self.run.validate()?;
        crate::check_no_repeats("speed_curves.states", &self.states, |s| s.name().to_owned())?;
        if self.states.is_empty() {
            return Err(Error::InvalidConfig {
                field: "speed_curves.states",
                reason: "needs at least one state kind".into(),
            });
        }
        if self.trials == 0 || self.trials > 100_000 {
            return Err(Error::InvalidConfig {
                field: "speed_curves.trials",
                reason: format!("must be in 1..=100000, got {}", self.trials),
            });
        }
        Ok(())
    }
}

/// One learner's success at every grid point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SpeedCurve {
    /// The learner's state kind.
    pub state: StateKind,
    /// Its greedy success rate (%) at each point of [`SpeedCurves::points`], in order.
    pub success: Vec<f64>,
}

/// The learners' speed curves.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SpeedCurves {
    /// The settings they ran with.
    pub config: SpeedCurvesConfig,
    /// The grid points (gap, kick speed) of [`DiagnosticConfig::own_direction`], gap-major as
    /// [`DiagnosticConfig::grid`].
    pub points: Vec<([[u32; 2]; 2], f32)>,
    /// One curve per state kind.
    pub curves: Vec<SpeedCurve>,
}

/// Trains one shooting learner per state kind of `config` (one exploration and identification
/// shared by all), then scores each greedily at every point of `grid`'s grid in its own kick
/// direction ([`DiagnosticConfig::own_direction`]), over
/// `config.trials` episodes per point (the evaluation episodes of the run's seed). Learners
/// train in parallel.
pub fn speed_curves(
    config: &SpeedCurvesConfig,
    grid: &DiagnosticConfig,
    cancel: Option<&AtomicBool>,
) -> Result<SpeedCurves> {
    config.validate()?;
    grid.validate()?;
    let run = &config.run;
    let (log, models) = explore_and_identify(run, TaskKind::Shoot, config.seed)?;
    let own = grid.own_direction();
    let points: Vec<_> = grid.grid().into_iter().filter(|g| g.kick_angle == own).collect();
    let curves = config
        .states
        .par_iter()
        .map(|&state| {
            cancelled(cancel)?;
            let mut trained =
                train_learner(run, TaskKind::Shoot, state, config.seed, &log, &models, cancel)?;
            let learn = crate::LearnConfig { eval_trials: config.trials, ..run.learn.clone() };
            let mut success = Vec::with_capacity(points.len());
            for g in &points {
                cancelled(cancel)?;
                trained.env = Task::new(run.soccer.clone(), g.task.clone(), config.seed)?;
                let outcomes = trained.evaluate(&learn, config.seed, cancel)?;
                success.push(100.0 * outcomes.success_rate());
            }
            Ok(SpeedCurve { state, success })
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(SpeedCurves {
        config: config.clone(),
        points: points.into_iter().map(|g| (g.gap, g.speed)).collect(),
        curves,
    })
}

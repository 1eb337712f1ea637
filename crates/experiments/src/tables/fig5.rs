//! Fig. 5: one-step prediction errors of the identified models on fresh data.

use std::sync::atomic::AtomicBool;

use cvasoccer_core::order::Identification;
use serde::{Deserialize, Serialize};

use crate::{ExplorationLog, MIN_SEGMENT, Object, RunConfig, cancelled, explore_and_identify};
use cvasoccer_sim::camera::NoiseMode;
use cvasoccer_sim::error::{Error, Result};
use cvasoccer_sim::task::TaskKind;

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
        crate::check_steps("fig5.steps", 1, self.steps)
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
    let fresh = crate::explore(
        &run.soccer,
        &cvasoccer_sim::task::TaskConfig::of(TaskKind::Shoot),
        &run.explore,
        crate::episode_block(seed, crate::FRESH_STREAM),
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

//! Stage 1: exploration — the learner's random held actions in its task, logged step by step.

use cvasoccer_core::cva::IoData;
use serde::{Deserialize, Serialize};

use crate::*;
use cvasoccer_sim::agents::{Agent, AgentView, RandomWalk};
use cvasoccer_sim::error::{Error, Result};
use cvasoccer_sim::perception::SoccerConfig;
use cvasoccer_sim::task::{Task, TaskConfig, TrueState};
use cvasoccer_sim::vision::Features;

/// One logged step: the input that led to the observation, and the observation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LoggedStep {
    /// u(t) = a(t−1) as (v, φ); (0, 0) at the first step of an episode.
    pub u: [f64; 2],
    /// What the camera saw.
    pub features: Features,
    /// The world's true state in the learner's frame (for [`StateKind::Truth`]; `None` in a
    /// log built from features alone).
    #[serde(default)]
    pub truth: Option<TrueState>,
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
    check_steps("explore.episodes", config.episodes, task.max_steps as usize)?;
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
            steps.push(LoggedStep {
                u,
                features: *env.features(),
                truth: Some(env.true_state(env.learner())),
            });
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

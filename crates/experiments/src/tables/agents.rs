//! Scripted other robots: exploring with another robot in view (Table 1's robot rows, Table 3).

use std::sync::atomic::AtomicBool;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::{ExplorationLog, LoggedStep, cancelled};
use cvasoccer_sim::agents::{Agent, AgentView, MoveToBall, RandomWalk};
use cvasoccer_sim::error::{Error, Result};
use cvasoccer_sim::perception::{Soccer, SoccerConfig, Viewers};
use cvasoccer_sim::scene::Pose2;
use cvasoccer_sim::task::add_feature_noise;
use cvasoccer_sim::world::{PASSER, SHOOTER};

// ------------------------------------------------------------------------------------------------
// Observing another robot

/// What the observed robot does while the observer explores (Table 1's last two rows).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum OtherBehaviour {
    /// Held random actions.
    #[serde(alias = "random_walk")]
    RandomWalk,
    /// Drives to the ball and pushes it.
    #[serde(alias = "move_to_ball")]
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
    /// within [`crate::MAX_LOGGED_STEPS`] together, a valid hold, a finite non-negative noise.
    ///
    /// # Errors
    /// [`Error::InvalidConfig`] naming the first bad setting.
    pub fn validate(&self, field: &'static str) -> Result<()> {
        crate::check_steps(field, self.episodes, self.steps)?;
        crate::check_hold(field, self.hold)?;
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
    crate::check_hold("agents.hold", config.hold)?;
    let mut world = Soccer::new(soccer.clone(), seed)?;
    // The passer moves with its own body (speed and steering limit).
    let robot = soccer.world.robots[PASSER].clone();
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
            steps.push(LoggedStep { u, features: f, truth: None });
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
pub(crate) fn place_pair(world: &mut Soccer, rng: &mut ChaCha8Rng) -> Result<()> {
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

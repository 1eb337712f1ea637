//! Fig. 6: both learned policies together. The passer's learner (trained on passing) pushes
//! the resting ball, and the shooter's learner (trained on shooting a ball kicked by the scripted
//! passer) shoots it; an animated episode shows the top view and both cameras.

use std::sync::atomic::AtomicBool;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::{
    Outcomes, RunConfig, StateKind, Trained, cancelled, evaluation_seed, explore_and_identify,
    greedy_action, train_learner,
};
use cvasoccer_core::rl::Learner;
use cvasoccer_sim::camera::Frame;
use cvasoccer_sim::error::{Error, Result};
use cvasoccer_sim::image_io::draw_top_down;
use cvasoccer_sim::robot::Action;
use cvasoccer_sim::task::{Outcome, PassStyle, Task, TaskConfig, TaskKind};
use cvasoccer_sim::world::{NUM_ROBOTS, PASSER, SHOOTER};

/// Settings of Fig. 6.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Fig6Config {
    /// The settings both learners train with (each on its own task).
    pub run: RunConfig,
    /// What both learners learn on.
    pub state: StateKind,
    /// The seed of both training runs (the first pair's, with `seeds` > 1).
    pub seed: u64,
    /// How many pairs of learners are trained and scored: seeds `seed..seed + seeds`, each pair
    /// on its own joint episodes; the animation is the first pair's. Default 1.
    pub seeds: usize,
    /// Joint episodes scored.
    pub trials: usize,
    /// Which joint episode is animated (0: the first).
    pub animated_trial: usize,
    /// Every how many steps the animation takes a frame.
    pub frame_every: usize,
}

impl Default for Fig6Config {
    fn default() -> Self {
        Self {
            run: RunConfig::default(),
            state: StateKind::Cva,
            seed: 1,
            seeds: 1,
            trials: 500,
            animated_trial: 0,
            frame_every: 2,
        }
    }
}

impl Fig6Config {
    /// Checks every setting.
    pub fn validate(&self) -> Result<()> {
        self.run.validate()?;
        let bad = |field, reason: String| Err(Error::InvalidConfig { field, reason });
        if self.trials == 0 || self.trials > 1_000_000 {
            return bad("fig6.trials", format!("must be in 1..=1000000, got {}", self.trials));
        }
        if self.seeds == 0 || self.seeds > 1000 {
            return bad("fig6.seeds", format!("must be in 1..=1000, got {}", self.seeds));
        }
        if self.seed.checked_add(self.seeds as u64).is_none() {
            return bad(
                "fig6.seed",
                format!("seed {} + {} seeds overflows", self.seed, self.seeds),
            );
        }
        if self.animated_trial >= self.trials {
            return bad(
                "fig6.animated_trial",
                format!("must be below fig6.trials ({}), got {}", self.trials, self.animated_trial),
            );
        }
        if self.frame_every == 0 || self.frame_every > 1000 {
            return bad(
                "fig6.frame_every",
                format!("must be in 1..=1000, got {}", self.frame_every),
            );
        }
        Ok(())
    }

    /// The joint episodes' task: the shooting start, the passer driven by its learner.
    #[must_use]
    pub fn joint_task(&self) -> TaskConfig {
        TaskConfig { pass_style: PassStyle::Pushed, ..self.run.task(TaskKind::Shoot) }
    }
}

/// One pair of learners' joint figures ([`Fig6::pairs`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Fig6Pair {
    /// The seed both learners trained with.
    pub seed: u64,
    /// Joint success (%), as [`Fig6::success`].
    pub success: f64,
    /// Episodes (%) in which the passer pushed the ball.
    pub passed: f64,
    /// Episodes (%) in which the shooter touched the ball after the passer had.
    pub received: f64,
    /// Each learner's own greedy success (%) in its own task, as [`Fig6::alone`].
    pub alone: [f64; NUM_ROBOTS],
}

/// Fig. 6's results: every field but `pairs` is the first pair's (seed [`Fig6Config::seed`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Fig6 {
    /// What both learners learned on.
    pub state: StateKind,
    /// Joint episodes.
    pub trials: usize,
    /// Joint success (%): the passer pushed the ball, the shooter touched it after that, and it
    /// went into the goal.
    pub success: f64,
    /// Episodes (%) in which the ball went into the goal from the passer's push alone, the
    /// shooter never touching it after the pass (not counted as joint successes).
    pub passer_scored: f64,
    /// Episodes (%) in which the shooter scored with a ball the passer never touched (it drove to
    /// the resting ball itself).
    pub shooter_alone_scored: f64,
    /// Episodes (%) in which the passer pushed the ball at all.
    pub passed: f64,
    /// Episodes (%) in which the shooter touched the ball after the passer had.
    pub received: f64,
    /// How the joint episodes ended (the shooter's view of the task: a goal is a success).
    pub outcomes: Outcomes,
    /// Each learner's own greedy success (%) in its own task, on its evaluation episodes: the
    /// shooter with the scripted passer, the passer with the patrolling receiver.
    pub alone: [f64; NUM_ROBOTS],
    /// The seed of the animated episode.
    pub animated_seed: u64,
    /// Steps in the animated episode.
    pub animated_steps: usize,
    /// Every pair's figures, in seed order (one per [`Fig6Config::seeds`]; empty in results
    /// written before it existed).
    #[serde(default)]
    pub pairs: Vec<Fig6Pair>,
}

impl Fig6 {
    /// The joint success (%) over the pairs: mean and sample standard deviation (0 for one;
    /// both 0 for results without pairs).
    #[must_use]
    pub fn success_spread(&self) -> (f64, f64) {
        if self.pairs.is_empty() {
            return (0.0, 0.0);
        }
        let v: Vec<f64> = self.pairs.iter().map(|p| p.success).collect();
        super::mean_std(&v)
    }
}

/// A learner acting in the joint episode: its state and decision rhythm.
struct Player {
    trained: Trained,
    robot: usize,
    action: Action,
    held: u32,
}

impl Player {
    fn reset(&mut self) {
        self.trained.builder.reset();
        self.action = Action::Stop;
        self.held = 0;
    }

    /// Observes, and returns the action for this step (a new decision every `repeat` steps).
    fn act(&mut self, task: &Task, repeat: u32, rng: &mut ChaCha8Rng) -> Result<Action> {
        let builder = &mut self.trained.builder;
        if builder.measures(self.held == 0) {
            let x = builder.push_with_truth(
                &self.action.input(),
                task.features_of(self.robot),
                &task.true_state(self.robot),
            )?;
            if self.held == 0 {
                let learner: &dyn Learner = self.trained.learner.as_ref();
                let a = greedy_action(learner, x, rng)?;
                self.action = Action::from_index(a).unwrap_or(Action::Stop);
                self.held = repeat.max(1);
            }
        } else {
            // A frame between decisions, which a builder that does not look at every step
            // does not measure (as in training).
            builder.skip(&self.action.input())?;
        }
        self.held -= 1;
        Ok(self.action)
    }
}

/// One frame of the animation: the top view with both cameras beside it (the shooter's above
/// the passer's).
fn composite(task: &Task) -> Result<Frame> {
    let soccer = task.soccer();
    let cfg = soccer.config();
    let top = draw_top_down(soccer.scene(), &cfg.camera, &cfg.world.robots, 60.0)?;
    let cams: Vec<&Frame> = (0..NUM_ROBOTS)
        .filter_map(|i| soccer.eye(i).map(cvasoccer_sim::perception::Eye::frame))
        .collect();
    let cam_w = cams.iter().map(|f| f.width).max().unwrap_or(0);
    let cam_h: usize = cams.iter().map(|f| f.height).sum();
    let (w, h) = (top.width + cam_w, top.height.max(cam_h));
    let mut out = Frame::black(w, h);
    let mut blit = |f: &Frame, x0: usize, y0: usize| {
        for y in 0..f.height {
            let src = &f.rgb[y * f.width * 3..(y + 1) * f.width * 3];
            let at = ((y0 + y) * w + x0) * 3;
            out.rgb[at..at + src.len()].copy_from_slice(src);
        }
    };
    blit(&top, 0, 0);
    let mut y = 0;
    for f in cams {
        blit(f, top.width, y);
        y += f.height;
    }
    Ok(out)
}

/// Trains both learners (each in its own task, from its own exploration), then plays the joint
/// episodes; with [`Fig6Config::seeds`] > 1, one pair per seed (in parallel). Returns the results
/// and the first pair's animated episode's frames.
pub fn fig6(config: &Fig6Config, cancel: Option<&AtomicBool>) -> Result<(Fig6, Vec<Frame>)> {
    use rayon::prelude::*;
    config.validate()?;
    let mut all = (0..config.seeds as u64)
        .into_par_iter()
        .map(|k| {
            let seed = config.seed + k;
            fig6_pair(config, seed, (k == 0).then_some(config.animated_trial), cancel)
        })
        .collect::<Result<Vec<_>>>()?;
    let pairs = all
        .iter()
        .zip(config.seed..)
        .map(|((f, _), seed)| Fig6Pair {
            seed,
            success: f.success,
            passed: f.passed,
            received: f.received,
            alone: f.alone,
        })
        .collect();
    let (mut fig, frames) = all.swap_remove(0);
    fig.pairs = pairs;
    Ok((fig, frames))
}

/// One pair of learners trained with `seed`; `animated`: the joint episode to animate, if any.
fn fig6_pair(
    config: &Fig6Config,
    seed: u64,
    animated: Option<usize>,
    cancel: Option<&AtomicBool>,
) -> Result<(Fig6, Vec<Frame>)> {
    let train = |task: TaskKind| -> Result<(Trained, f64)> {
        let (log, models) = explore_and_identify(&config.run, task, seed)?;
        let mut t = train_learner(&config.run, task, config.state, seed, &log, &models, cancel)?;
        let alone = t.evaluate(&config.run.learn, seed, cancel)?;
        Ok((t, 100.0 * alone.success_rate()))
    };
    let (shooter, passer) = rayon::join(|| train(TaskKind::Shoot), || train(TaskKind::Pass));
    let (shooter, passer) = (shooter?, passer?);
    let alone = [shooter.1, passer.1];
    let mut players = [
        Player { trained: shooter.0, robot: SHOOTER, action: Action::Stop, held: 0 },
        Player { trained: passer.0, robot: PASSER, action: Action::Stop, held: 0 },
    ];
    let mut task = Task::new(config.run.soccer.clone(), config.joint_task(), seed)?;
    let repeat = config.run.learn.action_repeat;
    let first = evaluation_seed(seed) ^ 0x0F16;
    let mut rng = ChaCha8Rng::seed_from_u64(first);
    let (mut goals, mut passed, mut received) = (0usize, 0usize, 0usize);
    let (mut passer_goals, mut shooter_goals) = (0usize, 0usize);
    let mut outcomes = Outcomes::default();
    let mut frames = Vec::new();
    let mut animated_steps = 0;
    for i in 0..config.trials {
        if i % 32 == 0 {
            cancelled(cancel)?;
        }
        task.reset(first.wrapping_add(i as u64))?;
        task.observe_both()?;
        players.iter_mut().for_each(Player::reset);
        let animate = animated == Some(i);
        let (mut pushed, mut got, mut touched) = (false, false, false);
        let mut steps = 0;
        let outcome = loop {
            if animate && steps % config.frame_every == 0 {
                frames.push(composite(&task)?);
            }
            let a_shoot = players[0].act(&task, repeat, &mut rng)?;
            let a_pass = players[1].act(&task, repeat, &mut rng)?;
            let t = task.step_both([a_shoot, a_pass])?;
            steps += 1;
            pushed |= t.events.ball_touched[PASSER];
            got |= pushed && t.events.ball_touched[SHOOTER];
            touched |= t.events.ball_touched[SHOOTER];
            if let Some(o) = t.outcome {
                break o;
            }
        };
        if animate {
            frames.push(composite(&task)?);
            animated_steps = steps;
        }
        goals += usize::from(outcome == Outcome::Success && got);
        passer_goals += usize::from(outcome == Outcome::Success && pushed && !got);
        shooter_goals += usize::from(outcome == Outcome::Success && !pushed);
        passed += usize::from(pushed);
        received += usize::from(got);
        outcomes.record(outcome, touched);
    }
    let pct = |n: usize| 100.0 * n as f64 / config.trials as f64;
    let fig = Fig6 {
        state: config.state,
        trials: config.trials,
        success: pct(goals),
        passer_scored: pct(passer_goals),
        shooter_alone_scored: pct(shooter_goals),
        passed: pct(passed),
        received: pct(received),
        outcomes,
        alone,
        animated_seed: first.wrapping_add(config.animated_trial as u64),
        animated_steps,
        pairs: Vec::new(),
    };
    Ok((fig, frames))
}

//! The paper's two tasks as episodes: shooting a rolling ball and passing.
//!
//! - **Shooting** ([`TaskKind::Shoot`]): the learner is the shooter (robot 0). Each episode starts
//!   the moment the passer (robot 1) has kicked: the passer stands 0.9–1.3 m away, ahead and to one
//!   side of the shooter, and the ball leaves it rolling at 0.5–0.9 m/s towards a point just ahead
//!   of the shooter (with aiming noise). The shooter must drive the rolling ball into the goal.
//!   Reward 1 on a goal.
//! - **Passing** ([`TaskKind::Pass`]): the learner is the passer (robot 1). The ball lies in front of
//!   it and the shooter (robot 0) waits 1.0–1.6 m away; the passer must push the ball so that it
//!   reaches the shooter (the ball touches the shooter or its centre comes within
//!   [`TaskConfig::pass_radius`] of the shooter's centre). Reward 1 on a completed pass.
//!
//! An episode ends on success, when the ball leaves play (touches a wall outside the goal mouth, or
//! goes into the goal when passing), or after [`TaskConfig::max_steps`] steps. The other robot
//! stands still. Only the learner's camera is rendered at each step.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::config::positive;
use crate::error::{Error, Result};
use crate::perception::{Soccer, SoccerConfig, Viewers};
use crate::robot::Action;
use crate::scene::Pose2;
use crate::vision::Features;
use crate::world::{NUM_ROBOTS, PASSER, SHOOTER, StepEvents};

/// Which task.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
pub enum TaskKind {
    /// Shoot the rolling ball into the goal (learner: shooter).
    #[default]
    Shoot,
    /// Pass the ball to the shooter (learner: passer).
    Pass,
}

impl TaskKind {
    /// Both tasks.
    pub const ALL: [TaskKind; 2] = [TaskKind::Shoot, TaskKind::Pass];

    /// The robot that learns.
    #[must_use]
    pub const fn learner(self) -> usize {
        match self {
            TaskKind::Shoot => SHOOTER,
            TaskKind::Pass => PASSER,
        }
    }

    /// A short lowercase name (`"shoot"`, `"pass"`).
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            TaskKind::Shoot => "shoot",
            TaskKind::Pass => "pass",
        }
    }
}

/// Episode settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct TaskConfig {
    /// Which task.
    pub kind: TaskKind,
    /// Episode length limit in steps (1/30 s each); default 120 (4 s).
    pub max_steps: u32,
    /// Range of the kick speed (m/s) in the shooting task.
    pub kick_speed: [f32; 2],
    /// Standard deviation (m) of the kick's aiming error, across the kick direction.
    pub aim_noise: f32,
    /// Shooting: region (x_min, x_max, y_min, y_max) of the shooter's start position (m).
    pub shooter_region: [f32; 4],
    /// Shooting: half-range (rad) of the shooter's start heading around the goal direction.
    pub shooter_heading_spread: f32,
    /// Passing: the ball counts as received within this distance (m) of the shooter's centre.
    pub pass_radius: f32,
}

impl Default for TaskConfig {
    fn default() -> Self {
        Self {
            kind: TaskKind::Shoot,
            max_steps: 120,
            kick_speed: [0.5, 0.9],
            aim_noise: 0.10,
            shooter_region: [0.5, 1.1, -0.4, 0.4],
            shooter_heading_spread: 0.25,
            pass_radius: 0.40,
        }
    }
}

impl TaskConfig {
    /// The default settings of task `kind`.
    #[must_use]
    pub fn of(kind: TaskKind) -> Self {
        Self { kind, ..Self::default() }
    }

    /// Checks every setting; returns the first problem found.
    pub fn validate(&self) -> Result<()> {
        if self.max_steps == 0 {
            return Err(Error::InvalidConfig { field: "task.max_steps", reason: "must be > 0".into() });
        }
        positive("task.kick_speed[0]", self.kick_speed[0])?;
        positive("task.kick_speed[1]", self.kick_speed[1])?;
        if self.kick_speed[0] > self.kick_speed[1] {
            return Err(Error::InvalidConfig {
                field: "task.kick_speed",
                reason: format!("min must not exceed max, got {:?}", self.kick_speed),
            });
        }
        crate::config::non_negative("task.aim_noise", self.aim_noise)?;
        crate::config::non_negative("task.shooter_heading_spread", self.shooter_heading_spread)?;
        positive("task.pass_radius", self.pass_radius)?;
        let [x0, x1, y0, y1] = self.shooter_region;
        if !(x0.is_finite() && x1.is_finite() && y0.is_finite() && y1.is_finite()) || x0 > x1 || y0 > y1
        {
            return Err(Error::InvalidConfig {
                field: "task.shooter_region",
                reason: format!("must be finite (x_min, x_max, y_min, y_max), got {:?}", self.shooter_region),
            });
        }
        Ok(())
    }
}

/// How an episode ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Outcome {
    /// The task was achieved (goal, or pass received).
    Success,
    /// The ball left play.
    OutOfPlay,
    /// The step limit was reached.
    Timeout,
}

/// The result of one step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Transition {
    /// 1 on success, 0 otherwise.
    pub reward: f64,
    /// Set when the episode has ended.
    pub outcome: Option<Outcome>,
    /// What the physics reported.
    pub events: StepEvents,
}

impl Transition {
    /// Whether the episode has ended.
    #[must_use]
    pub fn done(&self) -> bool {
        self.outcome.is_some()
    }
}

/// Largest number of attempts at drawing a valid start placement.
const MAX_PLACEMENT_TRIES: usize = 200;

/// A running task: the soccer world, the episode's step count and the start generator.
#[derive(Debug)]
pub struct Task {
    soccer: Soccer,
    config: TaskConfig,
    steps: u32,
    done: bool,
}

impl Task {
    /// Builds the world and starts the first episode with `seed`.
    pub fn new(soccer: SoccerConfig, config: TaskConfig, seed: u64) -> Result<Self> {
        config.validate()?;
        let soccer = Soccer::new(soccer, seed)?;
        let mut task = Self { soccer, config, steps: 0, done: false };
        task.reset(seed)?;
        Ok(task)
    }

    /// Starts a new episode whose start placement and camera noise follow from `seed`.
    pub fn reset(&mut self, seed: u64) -> Result<()> {
        self.soccer.reset(seed)?;
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5EED_7A5C);
        let mut last_err = None;
        for _ in 0..MAX_PLACEMENT_TRIES {
            let (ball, velocity, robots) = match self.config.kind {
                TaskKind::Shoot => self.shoot_start(&mut rng),
                TaskKind::Pass => self.pass_start(&mut rng),
            };
            match self.soccer.world_mut().place(ball, velocity, robots) {
                Ok(()) => {
                    last_err = None;
                    break;
                }
                Err(e) => last_err = Some(e),
            }
        }
        if let Some(e) = last_err {
            return Err(e);
        }
        self.steps = 0;
        self.done = false;
        self.soccer.observe(Viewers::Only(self.learner()))
    }

    fn shoot_start(&self, rng: &mut ChaCha8Rng) -> ([f32; 2], [f32; 2], [Pose2; NUM_ROBOTS]) {
        let field = &self.soccer.config().world.field;
        let c = &self.config;
        let [x0, x1, y0, y1] = c.shooter_region;
        let sx = rng.random_range(x0..=x1);
        let sy = rng.random_range(y0..=y1);
        let goal_dir = (0.0 - sy).atan2(field.length / 2.0 - sx);
        let heading = goal_dir + rng.random_range(-1.0..=1.0) * c.shooter_heading_spread;
        let side = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
        let bearing = heading + side * rng.random_range(0.6_f32..=1.2);
        let dist = rng.random_range(0.9_f32..=1.3);
        let (px, py) = (sx + dist * bearing.cos(), sy + dist * bearing.sin());
        // The kick aims just ahead of the shooter, with a lateral error.
        let ahead = 0.30;
        let (tx0, ty0) = (sx + ahead * heading.cos(), sy + ahead * heading.sin());
        let kick = (ty0 - py).atan2(tx0 - px);
        let err: f32 = rng.sample::<f32, _>(rand_distr::StandardNormal) * c.aim_noise;
        let (tx, ty) = (tx0 - err * kick.sin(), ty0 + err * kick.cos());
        let dir = (ty - py).atan2(tx - px);
        let gap = 0.5 * self.soccer.config().world.robot.length + 0.02;
        let radius = self.soccer.config().world.ball.radius;
        let (bx, by) = (px + (gap + radius) * dir.cos(), py + (gap + radius) * dir.sin());
        let speed = rng.random_range(c.kick_speed[0]..=c.kick_speed[1]);
        let robots = [Pose2::new(sx, sy, heading), Pose2::new(px, py, dir)];
        ([bx, by], [speed * dir.cos(), speed * dir.sin()], robots)
    }

    fn pass_start(&self, rng: &mut ChaCha8Rng) -> ([f32; 2], [f32; 2], [Pose2; NUM_ROBOTS]) {
        let world = &self.soccer.config().world;
        let (hl, hw) = (world.field.length / 2.0, world.field.width / 2.0);
        let px = rng.random_range(-hl + 0.5..=hl - 1.2);
        let py = rng.random_range(-hw + 0.5..=hw - 0.5);
        let heading = rng.random_range(-std::f32::consts::PI..std::f32::consts::PI);
        let d = rng.random_range(0.35_f32..=0.6);
        let lateral = rng.random_range(-0.12_f32..=0.12);
        let (c, s) = (heading.cos(), heading.sin());
        let (bx, by) = (px + d * c - lateral * s, py + d * s + lateral * c);
        let bearing = heading + rng.random_range(-0.8_f32..=0.8);
        let dist = rng.random_range(1.0_f32..=1.6);
        let (sx, sy) = (bx + dist * bearing.cos(), by + dist * bearing.sin());
        let shooter_heading = (by - sy).atan2(bx - sx);
        let robots = [Pose2::new(sx, sy, shooter_heading), Pose2::new(px, py, heading)];
        ([bx, by], [0.0, 0.0], robots)
    }

    /// The learner's action for one step; the other robot stands still.
    ///
    /// Stepping a finished episode is an error (call [`Task::reset`]).
    pub fn step(&mut self, action: Action) -> Result<Transition> {
        if self.done {
            return Err(Error::InvalidConfig {
                field: "task",
                reason: "the episode has ended; call reset() first".into(),
            });
        }
        let learner = self.learner();
        let mut actions = [Action::Stop; NUM_ROBOTS];
        actions[learner] = action;
        let events = self.soccer.step(actions, Viewers::Only(learner))?;
        self.steps += 1;
        let outcome = self.judge(&events);
        self.done = outcome.is_some();
        let reward = if outcome == Some(Outcome::Success) { 1.0 } else { 0.0 };
        Ok(Transition { reward, outcome, events })
    }

    fn judge(&self, events: &StepEvents) -> Option<Outcome> {
        let world = self.soccer.world();
        let success = match self.config.kind {
            TaskKind::Shoot => events.goal || events.ball_in_goal,
            TaskKind::Pass => {
                let [bx, by] = world.ball_position();
                let s = world.robot_pose(SHOOTER);
                events.ball_touched[SHOOTER]
                    || (bx - s.x).hypot(by - s.y) < self.config.pass_radius
            }
        };
        if success {
            Some(Outcome::Success)
        } else if events.ball_in_goal || self.ball_at_wall() {
            Some(Outcome::OutOfPlay)
        } else if self.steps >= self.config.max_steps {
            Some(Outcome::Timeout)
        } else {
            None
        }
    }

    /// The ball touches a wall outside the goal mouth.
    fn ball_at_wall(&self) -> bool {
        let cfg = &self.soccer.config().world;
        let [x, y] = self.soccer.world().ball_position();
        let r = cfg.ball.radius + 0.01;
        let (hl, hw) = (cfg.field.length / 2.0, cfg.field.width / 2.0);
        y.abs() > hw - r || x < -hl + r || (x > hl - r && y.abs() > cfg.field.goal_width / 2.0)
    }

    /// The learner robot's index.
    #[must_use]
    pub fn learner(&self) -> usize {
        self.config.kind.learner()
    }

    /// What the learner sees now.
    #[must_use]
    pub fn features(&self) -> &Features {
        // The learner index is always a valid robot.
        self.soccer.eye(self.learner()).map_or(&NO_FEATURES, |e| e.features())
    }

    /// Steps taken in this episode.
    #[must_use]
    pub fn steps(&self) -> u32 {
        self.steps
    }

    /// Whether the episode has ended.
    #[must_use]
    pub fn is_done(&self) -> bool {
        self.done
    }

    /// The task settings.
    #[must_use]
    pub fn config(&self) -> &TaskConfig {
        &self.config
    }

    /// The world with both robots' eyes.
    #[must_use]
    pub fn soccer(&self) -> &Soccer {
        &self.soccer
    }
}

static NO_FEATURES: Features = Features {
    ball: [0.0; 4],
    goal: [0.0; 11],
    robot: [0.0; 5],
    ball_visible: false,
    goal_visible: false,
    robot_visible: false,
};

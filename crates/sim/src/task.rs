//! The paper's two tasks as episodes: shooting a rolling ball and passing.
//!
//! - **Shooting** ([`TaskKind::Shoot`]): the learner is the shooter (robot 0), and the passer
//!   (robot 1) passes the ball to it. The shooter stands 0.9–1.3 m from the goal centre (off the
//!   goal axis by up to ±0.3 rad of bearing), facing the goal (±0.15 rad). The ball lies to one
//!   side, 0.6–0.9 m from a point 0.40–0.55 m ahead of the shooter, and the passer stands behind
//!   it on the line to that point, 0.15–0.45 m back ([`PassStyle::RunUp`], the default): it drives
//!   at the ball and at its first touch kicks it across the shooter's path through the point
//!   (kick direction 1.22–1.92 rad from the shooter's heading, 0.6–0.9 m/s, 5 cm aiming noise),
//!   then stops. The ball comes into the shooter's view only shortly before it crosses; if nobody
//!   touches it, it rolls on into the side wall. The shooter must meet the rolling ball and push it
//!   into the goal. Reward 1 on a goal. [`PassStyle::Launched`] starts the ball rolling at the first
//!   step instead, from a passer that stands still. Optionally
//!   ([`TaskConfig::weak_kick_fraction`]) some kicks are weak and the ball stops beside the path.
//! - **Passing** ([`TaskKind::Pass`]): the learner is the passer (robot 1). The ball lies in front of
//!   it and the shooter (robot 0) waits 1.0–1.6 m away; the passer must push the ball so that it
//!   reaches the shooter (the ball touches the shooter or its centre comes within
//!   [`TaskConfig::pass_radius`] of the shooter's centre). Reward 1 on a completed pass. The
//!   receiver stands side-on to the ball and patrols to and fro across the line of fire
//!   ([`Receiver::Patrol`], the default; [`Receiver::Still`]: it stands still, facing the ball).
//!
//! An episode ends on success, when the ball leaves play (touches a wall outside the goal mouth, or
//! goes into the goal when passing), or after [`TaskConfig::max_steps`] steps. Only the learner's
//! camera is rendered at each step (or only when asked: [`Task::step_unseen`], [`Task::look`]),
//! and the learner measures its features with [`TaskConfig::feature_noise`] pixels of noise
//! ([`add_feature_noise`]), drawn from a stream of each step's own: what the learner measures at
//! a step does not depend on whether it looked at the steps before. A visibility gap
//! ([`TaskConfig::gap_start`], [`TaskConfig::gap_length`]) hides the ball from the learner for a
//! few steps of every episode.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::agents::{Agent, AgentView, Patrol};
use crate::camera::NoiseMode;
use crate::config::positive;
use crate::error::{Error, Result};
use crate::perception::{Soccer, SoccerConfig, Viewers};
use crate::robot::{Action, wrap_angle};
use crate::scene::Pose2;
use crate::vision::Features;
use crate::world::{NUM_ROBOTS, PASSER, SHOOTER, StepEvents};

/// Which task.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
pub enum TaskKind {
    /// Shoot the rolling ball into the goal (learner: shooter).
    #[default]
    #[serde(alias = "shoot")]
    Shoot,
    /// Pass the ball to the shooter (learner: passer).
    #[serde(alias = "pass")]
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

/// How the ball comes to the shooter in a shooting episode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PassStyle {
    /// The passer runs up to the resting ball and kicks it: the ball lies in front of the
    /// passer, which drives straight at it from [`TaskConfig::run_up`] away; at its first touch
    /// the ball leaves with the episode's kick velocity, and the passer stops. The shooter acts
    /// from the first step and can see the passer coming.
    #[default]
    #[serde(alias = "RunUp")]
    RunUp,
    /// The ball rolls from the first step, from in front of a passer that stands still.
    #[serde(alias = "Launched")]
    Launched,
    /// The run-up's start with no scripted kick: the caller drives the passer too
    /// ([`Task::step_both`]), and the ball leaves when the passer pushes it (both learned
    /// policies together, Fig. 6).
    #[serde(alias = "Pushed")]
    Pushed,
}

/// What the receiver (the shooter) does in a passing episode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Receiver {
    /// It drives to and fro across the passer's line of fire ([`Patrol`]): it starts side-on
    /// to the ball and the passer has to lead it.
    #[default]
    #[serde(alias = "Patrol")]
    Patrol,
    /// It stands still, facing the ball.
    #[serde(alias = "Still")]
    Still,
}

/// Episode settings. Ranges `[lo, hi]` are sampled uniformly at every episode start.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct TaskConfig {
    /// Which task.
    pub kind: TaskKind,
    /// Episode length limit in steps (1/30 s each); default 150 (5 s).
    pub max_steps: u32,
    /// Shooting: range of the kick speed (m/s).
    pub kick_speed: [f32; 2],
    /// Shooting: standard deviation (m) of the kick's aiming error, across the kick direction.
    pub aim_noise: f32,
    /// Shooting: range of the shooter's distance (m) from the goal centre.
    pub shooter_distance: [f32; 2],
    /// Shooting: half-range (rad) of the shooter's bearing from the goal, around the goal axis.
    pub shooter_bearing_spread: f32,
    /// Shooting: half-range (rad) of the shooter's start heading around the goal direction.
    pub shooter_heading_spread: f32,
    /// Shooting: range of the distance (m) ahead of the shooter's centre at which the kick
    /// crosses the shooter's heading line.
    pub cross_ahead: [f32; 2],
    /// Shooting: range of the passer's distance (m) from that crossing point.
    pub passer_distance: [f32; 2],
    /// Shooting: range of the angle (rad) between the shooter's heading and the direction from
    /// the crossing point to the passer (π/2: the kick comes square across the shooter's path;
    /// less: the passer stands ahead and the ball comes in diagonally, in view of the shooter).
    pub kick_angle: [f32; 2],
    /// Shooting: fraction of weak kicks, whose ball stops before it reaches the shooter's path.
    pub weak_kick_fraction: f32,
    /// Shooting: range of the distance (m, along the kick) before the path at which a weakly
    /// kicked ball stops.
    pub weak_kick_short: [f32; 2],
    /// Shooting: how the ball comes to the shooter.
    pub pass_style: PassStyle,
    /// Shooting with [`PassStyle::RunUp`]: range of the gap (m) between the passer's front and
    /// the resting ball at the start.
    pub run_up: [f32; 2],
    /// Passing: the receiver's behaviour.
    pub receiver: Receiver,
    /// Passing with [`Receiver::Patrol`]: range of the number of steps the receiver drives in one
    /// direction before it turns back.
    pub patrol_hold: [u32; 2],
    /// Passing: the ball counts as received within this distance (m) of the shooter's centre.
    pub pass_radius: f32,
    /// Range of the first step of a visibility gap: the learner sees no ball over
    /// `gap_length` steps from there, as if it were hidden. Drawn for every episode.
    pub gap_start: [u32; 2],
    /// Range of the length (steps) of the visibility gap; `[0, 0]` (the default): no gap.
    pub gap_length: [u32; 2],
    /// Shooting with [`PassStyle::RunUp`]: count [`TaskConfig::gap_start`] from the passer's
    /// kick instead of the episode start, so that the learner sees the ball set off and then
    /// loses it while it rolls (the gap does not hide the kick itself). Default `false`.
    pub gap_after_kick: bool,
    /// Standard deviation (pixels) of the measurement noise added to the learner's image
    /// features, see [`add_feature_noise`]; 0 for the bare vision output.
    pub feature_noise: f32,
}

impl Default for TaskConfig {
    fn default() -> Self {
        Self {
            kind: TaskKind::Shoot,
            max_steps: 150,
            kick_speed: [0.6, 0.9],
            aim_noise: 0.05,
            shooter_distance: [0.9, 1.3],
            shooter_bearing_spread: 0.3,
            shooter_heading_spread: 0.15,
            cross_ahead: [0.40, 0.55],
            passer_distance: [0.6, 0.9],
            kick_angle: [1.22, 1.92],
            weak_kick_fraction: 0.0,
            weak_kick_short: [0.15, 0.35],
            pass_style: PassStyle::RunUp,
            run_up: [0.15, 0.45],
            receiver: Receiver::Patrol,
            patrol_hold: [15, 30],
            pass_radius: 0.40,
            gap_start: [0, 0],
            gap_length: [0, 0],
            gap_after_kick: false,
            feature_noise: 1.0,
        }
    }
}

/// Draws uniformly from `[lo, hi]`.
fn uniform(rng: &mut ChaCha8Rng, range: [f32; 2]) -> f32 {
    if range[1] > range[0] { rng.random_range(range[0]..=range[1]) } else { range[0] }
}

fn check_range(field: &'static str, range: [f32; 2]) -> Result<()> {
    if range[0].is_finite() && range[1].is_finite() && range[0] >= 0.0 && range[0] <= range[1] {
        Ok(())
    } else {
        Err(Error::InvalidConfig {
            field,
            reason: format!("must be finite [lo, hi] with 0 <= lo <= hi, got {range:?}"),
        })
    }
}

fn check_steps_range(field: &'static str, range: [u32; 2], lo: u32) -> Result<()> {
    if range[0] >= lo && range[0] <= range[1] && range[1] <= MAX_TASK_STEPS {
        Ok(())
    } else {
        Err(Error::InvalidConfig {
            field,
            reason: format!(
                "must be [lo, hi] steps with {lo} <= lo <= hi <= {MAX_TASK_STEPS}, got {range:?}"
            ),
        })
    }
}

/// Largest accepted step count in a task's step ranges (patrol holds, visibility gaps).
pub const MAX_TASK_STEPS: u32 = 1_000_000;

impl TaskConfig {
    /// The default settings of task `kind`.
    #[must_use]
    pub fn of(kind: TaskKind) -> Self {
        Self { kind, ..Self::default() }
    }

    /// The anticipation setting of task `kind`: kicks of 0.55–0.8 m/s, and the ball hidden
    /// from the learner for 30–50 steps from step 10–20 of every episode, while it rolls. It
    /// was fixed from scripted shooters alone, before any learner ran: a shooter steering by
    /// the current image scores about a third of its shots here, one that knows the ball's
    /// motion most of them (the `diagnose` binary with `configs/diagnostic.json`
    /// measures both; `configs/diagnostic_gaps.json` the gaps it was chosen from).
    #[must_use]
    pub fn anticipation(kind: TaskKind) -> Self {
        Self {
            kick_speed: [0.55, 0.8],
            gap_start: [10, 20],
            gap_length: [30, 50],
            ..Self::of(kind)
        }
    }

    /// Checks every setting; returns the first problem found.
    pub fn validate(&self) -> Result<()> {
        if self.max_steps == 0 {
            return Err(Error::InvalidConfig {
                field: "task.max_steps",
                reason: "must be > 0".into(),
            });
        }
        check_range("task.kick_speed", self.kick_speed)?;
        positive("task.kick_speed[0]", self.kick_speed[0])?;
        crate::config::within(
            "task.kick_speed[1]",
            self.kick_speed[1],
            0.0,
            crate::config::MAX_BALL_SPEED,
        )?;
        crate::config::non_negative("task.aim_noise", self.aim_noise)?;
        check_range("task.shooter_distance", self.shooter_distance)?;
        positive("task.shooter_distance[0]", self.shooter_distance[0])?;
        crate::config::non_negative("task.shooter_bearing_spread", self.shooter_bearing_spread)?;
        crate::config::non_negative("task.shooter_heading_spread", self.shooter_heading_spread)?;
        check_range("task.cross_ahead", self.cross_ahead)?;
        check_range("task.passer_distance", self.passer_distance)?;
        check_range("task.kick_angle", self.kick_angle)?;
        if !(0.0..=1.0).contains(&self.weak_kick_fraction) {
            return Err(Error::InvalidConfig {
                field: "task.weak_kick_fraction",
                reason: format!("must be in [0, 1], got {}", self.weak_kick_fraction),
            });
        }
        check_range("task.weak_kick_short", self.weak_kick_short)?;
        check_range("task.run_up", self.run_up)?;
        crate::config::within("task.run_up[1]", self.run_up[1], 0.0, 2.0)?;
        check_steps_range("task.patrol_hold", self.patrol_hold, 1)?;
        check_steps_range("task.gap_start", self.gap_start, 0)?;
        check_steps_range("task.gap_length", self.gap_length, 0)?;
        if self.gap_after_kick
            && (self.kind != TaskKind::Shoot || self.pass_style != PassStyle::RunUp)
        {
            return Err(Error::InvalidConfig {
                field: "task.gap_after_kick",
                reason: format!(
                    "counts the gap from the passer's scripted kick, which only shooting with \
                     pass_style RunUp has (here {:?} with {:?})",
                    self.kind, self.pass_style
                ),
            });
        }
        positive("task.pass_radius", self.pass_radius)?;
        crate::config::non_negative("task.feature_noise", self.feature_noise)?;
        Ok(())
    }
}

/// How an episode ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Outcome {
    /// The task was achieved (goal, or pass received).
    #[serde(alias = "success")]
    Success,
    /// The ball left play.
    #[serde(alias = "out_of_play")]
    OutOfPlay,
    /// The step limit was reached.
    #[serde(alias = "timeout")]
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

/// An episode's start: the placement and the kick waiting for the passer's touch.
struct Start {
    ball: [f32; 2],
    velocity: [f32; 2],
    robots: [Pose2; NUM_ROBOTS],
    kick: Option<[f32; 2]>,
}

/// Draws uniformly from `lo..=hi` steps.
fn uniform_steps(rng: &mut ChaCha8Rng, range: [u32; 2]) -> u32 {
    if range[1] > range[0] { rng.random_range(range[0]..=range[1]) } else { range[0] }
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
    /// The episode's measurement noise: step `t`'s draws come from its stream `2 t` (the
    /// learner) and `2 t + 1` (the other robot), each from its start.
    noise_rng: ChaCha8Rng,
    features: Features,
    /// Whether `features` are the current step's (false after [`Task::step_unseen`] until
    /// [`Task::look`]).
    looked: bool,
    /// The kick velocity waiting for the passer's first touch ([`PassStyle::RunUp`]).
    kick: Option<[f32; 2]>,
    /// The receiver's behaviour when passing with [`Receiver::Patrol`].
    patrol: Option<Patrol>,
    /// Steps `[from, to)` of the episode in which the learner sees no ball.
    gap: (u32, u32),
    /// With [`TaskConfig::gap_after_kick`], the gap (start after the kick, length) until the
    /// kick places it.
    gap_after_kick: Option<(u32, u32)>,
    /// The other robot's measured features, when [`Task::step_both`] drives both robots.
    other_features: Features,
}

impl Task {
    /// Builds the world and starts the first episode with `seed`.
    pub fn new(soccer: SoccerConfig, config: TaskConfig, seed: u64) -> Result<Self> {
        config.validate()?;
        let soccer = Soccer::new(soccer, seed)?;
        let mut task = Self {
            soccer,
            config,
            steps: 0,
            done: false,
            noise_rng: ChaCha8Rng::seed_from_u64(seed),
            features: Features::default(),
            looked: false,
            kick: None,
            patrol: None,
            gap: (0, 0),
            gap_after_kick: None,
            other_features: Features::default(),
        };
        task.reset(seed)?;
        Ok(task)
    }

    /// Starts a new episode whose start placement and camera noise follow from `seed`.
    pub fn reset(&mut self, seed: u64) -> Result<()> {
        self.soccer.reset(seed)?;
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5EED_7A5C);
        let mut last_err = None;
        for _ in 0..MAX_PLACEMENT_TRIES {
            let start = match self.config.kind {
                TaskKind::Shoot => self.shoot_start(&mut rng),
                TaskKind::Pass => self.pass_start(&mut rng),
            };
            match self.soccer.world_mut().place(start.ball, start.velocity, start.robots) {
                Ok(()) => {
                    last_err = None;
                    self.kick = start.kick;
                    break;
                }
                Err(e) => last_err = Some(e),
            }
        }
        if let Some(e) = last_err {
            return Err(e);
        }
        let c = &self.config;
        self.patrol = (c.kind == TaskKind::Pass && c.receiver == Receiver::Patrol)
            .then(|| Patrol::new(c.patrol_hold, seed ^ 0x0FA7_0001));
        let from = uniform_steps(&mut rng, c.gap_start);
        let length = uniform_steps(&mut rng, c.gap_length);
        if c.gap_after_kick && self.kick.is_some() {
            self.gap = (0, 0);
            self.gap_after_kick = Some((from, length));
        } else {
            self.gap = (from, from.saturating_add(length));
            self.gap_after_kick = None;
        }
        self.steps = 0;
        self.done = false;
        self.noise_rng = ChaCha8Rng::seed_from_u64(seed ^ 0x0B5E_4015);
        self.soccer.observe(Viewers::Only(self.learner()))?;
        self.measure();
        Ok(())
    }

    /// Sets the noise generator to the start of step `steps`' stream for robot slot `slot` (0:
    /// the learner, 1: the other robot).
    fn noise_stream(&mut self, slot: u64) -> &mut ChaCha8Rng {
        self.noise_rng.set_stream(2 * u64::from(self.steps) + slot);
        self.noise_rng.set_word_pos(0);
        &mut self.noise_rng
    }

    /// The learner's measured features: its eye's output plus the measurement noise of this
    /// step's stream, without the ball during the episode's visibility gap.
    fn measure(&mut self) {
        let eye = self.soccer.features(self.learner()).copied().unwrap_or_default();
        let sigma = self.config.feature_noise;
        self.features = add_feature_noise(&eye, sigma, self.noise_stream(0));
        self.looked = true;
        if (self.gap.0..self.gap.1).contains(&self.steps) {
            self.features.ball = Default::default();
            self.features.ball_visible = false;
        }
    }

    fn shoot_start(&self, rng: &mut ChaCha8Rng) -> Start {
        let world = &self.soccer.config().world;
        let c = &self.config;
        let goal_x = world.field.length / 2.0;
        // The shooter faces the goal from `shooter_distance`, off the goal axis by a bearing.
        let dist = uniform(rng, c.shooter_distance);
        let bearing = rng.random_range(-1.0..=1.0) * c.shooter_bearing_spread;
        let (sx, sy) = (goal_x - dist * bearing.cos(), dist * bearing.sin());
        let goal_dir = (0.0 - sy).atan2(goal_x - sx);
        let heading = goal_dir + rng.random_range(-1.0..=1.0) * c.shooter_heading_spread;
        // The ball will cross the shooter's heading line `ahead` in front of its centre.
        let ahead = uniform(rng, c.cross_ahead);
        let (cx, cy) = (sx + ahead * heading.cos(), sy + ahead * heading.sin());
        // The passer stands to one side and kicks across the shooter's path.
        let side = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
        let kick_from = heading + side * uniform(rng, c.kick_angle);
        let pd = uniform(rng, c.passer_distance);
        let (px, py) = (cx + pd * kick_from.cos(), cy + pd * kick_from.sin());
        let kick = (cy - py).atan2(cx - px);
        let err: f32 = rng.sample::<f32, _>(rand_distr::StandardNormal) * c.aim_noise;
        let (tx, ty) = (cx - err * kick.sin(), cy + err * kick.cos());
        let dir = (ty - py).atan2(tx - px);
        let gap = 0.5 * world.robots[PASSER].length + 0.02;
        let radius = world.ball.radius;
        let (bx, by) = (px + (gap + radius) * dir.cos(), py + (gap + radius) * dir.sin());
        let mut speed = uniform(rng, c.kick_speed);
        if rng.random_bool(f64::from(c.weak_kick_fraction.clamp(0.0, 1.0))) {
            // A weak kick: the ball stops `short` before the shooter's path, in its view.
            let travel = ((tx - bx).hypot(ty - by) - uniform(rng, c.weak_kick_short)).max(0.05);
            speed = world.ball.damping.max(1e-3) * travel;
        }
        let velocity = [speed * dir.cos(), speed * dir.sin()];
        match c.pass_style {
            PassStyle::Launched => Start {
                ball: [bx, by],
                velocity,
                robots: [Pose2::new(sx, sy, heading), Pose2::new(px, py, dir)],
                kick: None,
            },
            PassStyle::RunUp | PassStyle::Pushed => {
                // The same ball start, at rest; the passer stands `run_up` further back.
                let back = uniform(rng, c.run_up);
                let (qx, qy) = (px - back * dir.cos(), py - back * dir.sin());
                Start {
                    ball: [bx, by],
                    velocity: [0.0, 0.0],
                    robots: [Pose2::new(sx, sy, heading), Pose2::new(qx, qy, dir)],
                    kick: (c.pass_style == PassStyle::RunUp).then_some(velocity),
                }
            }
        }
    }

    fn pass_start(&self, rng: &mut ChaCha8Rng) -> Start {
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
        let mut shooter_heading = (by - sy).atan2(bx - sx);
        if self.config.receiver == Receiver::Patrol {
            // Side-on to the ball: its patrol runs across the line of fire.
            let side = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
            shooter_heading = wrap_angle(shooter_heading + side * std::f32::consts::FRAC_PI_2);
        }
        let robots = [Pose2::new(sx, sy, shooter_heading), Pose2::new(px, py, heading)];
        Start { ball: [bx, by], velocity: [0.0, 0.0], robots, kick: None }
    }

    /// The learner's action for one step; the other robot acts by the task's script (the
    /// passer's run-up and kick, the receiver's patrol) or stands still.
    ///
    /// Stepping a finished episode is an error (call [`Task::reset`]).
    pub fn step(&mut self, action: Action) -> Result<Transition> {
        let t = self.step_unseen(action)?;
        self.look()?;
        Ok(t)
    }

    /// [`Task::step`] without the learner's look: its camera is not rendered (in
    /// [`crate::camera::NoiseMode::Sim`]; the `real` mode's camera noise is a stream over frames,
    /// and renders at once) until [`Task::look`], and [`Task::features`] keep the last look's
    /// features until then. The step, its reward and its outcome are those of [`Task::step`],
    /// and so are the features a later look measures: a learner that needs the features only at
    /// some steps looks only then.
    ///
    /// Stepping a finished episode is an error (call [`Task::reset`]).
    pub fn step_unseen(&mut self, action: Action) -> Result<Transition> {
        if self.done {
            return Err(Error::EpisodeOver);
        }
        let learner = self.learner();
        let mut actions = [Action::Stop; NUM_ROBOTS];
        if self.kick.is_some() {
            actions[PASSER] = Action::Forward;
        }
        if let Some(patrol) = &mut self.patrol {
            actions[SHOOTER] = patrol.act(&AgentView::of(self.soccer.world(), SHOOTER));
        }
        actions[learner] = action;
        let sim = self.soccer.config().camera.noise == NoiseMode::Sim;
        let viewers = if sim { Viewers::None } else { Viewers::Only(learner) };
        let events = self.soccer.step(actions, viewers)?;
        self.looked = false;
        if events.ball_touched[PASSER]
            && let Some(velocity) = self.kick.take()
        {
            self.soccer.world_mut().kick(velocity)?;
            if let Some((from, length)) = self.gap_after_kick.take() {
                let start = (self.steps + 1).saturating_add(from);
                self.gap = (start, start.saturating_add(length));
            }
        }
        self.steps += 1;
        if !sim {
            self.measure();
        }
        let outcome = self.judge(&events);
        self.done = outcome.is_some();
        let reward = if outcome == Some(Outcome::Success) { 1.0 } else { 0.0 };
        Ok(Transition { reward, outcome, events })
    }

    /// The learner looks (its camera renders, unless it already has this step) and measures
    /// its features; the same features [`Task::step`] gives.
    pub fn look(&mut self) -> Result<&Features> {
        if !self.looked {
            self.soccer.observe(Viewers::Only(self.learner()))?;
            self.measure();
        }
        Ok(&self.features)
    }

    /// Whether [`Task::features`] are this step's (false after [`Task::step_unseen`] until
    /// [`Task::look`]).
    #[must_use]
    pub fn has_looked(&self) -> bool {
        self.looked
    }

    fn judge(&self, events: &StepEvents) -> Option<Outcome> {
        let world = self.soccer.world();
        let success = match self.config.kind {
            TaskKind::Shoot => events.goal || events.ball_in_goal,
            TaskKind::Pass => {
                let [bx, by] = world.ball_position();
                let s = world.robot_pose(SHOOTER);
                events.ball_touched[SHOOTER] || (bx - s.x).hypot(by - s.y) < self.config.pass_radius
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

    /// What the learner measured at its last look (its camera's features plus the measurement
    /// noise): this step's, unless [`Task::step_unseen`] has stepped since (see
    /// [`Task::has_looked`]).
    #[must_use]
    pub fn features(&self) -> &Features {
        &self.features
    }

    /// Both robots' actions for one step, for a caller that drives both (no scripted kick
    /// or patrol acts); both cameras render and both robots measure their features (the
    /// learner's noise as in [`Task::step`], the other's from a stream of its own). The episode is judged as
    /// the task's. Call [`Task::observe_both`] after [`Task::reset`] for the other robot's
    /// first features.
    ///
    /// Stepping a finished episode is an error (call [`Task::reset`]).
    pub fn step_both(&mut self, actions: [Action; NUM_ROBOTS]) -> Result<Transition> {
        if self.done {
            return Err(Error::EpisodeOver);
        }
        let events = self.soccer.step(actions, Viewers::All)?;
        self.steps += 1;
        self.measure();
        self.measure_other();
        let outcome = self.judge(&events);
        self.done = outcome.is_some();
        let reward = if outcome == Some(Outcome::Success) { 1.0 } else { 0.0 };
        Ok(Transition { reward, outcome, events })
    }

    /// Renders the other robot's camera too and measures its features (after a reset, before
    /// [`Task::step_both`]).
    pub fn observe_both(&mut self) -> Result<()> {
        self.soccer.observe(Viewers::All)?;
        self.measure_other();
        Ok(())
    }

    fn measure_other(&mut self) {
        let other = (self.learner() + 1) % NUM_ROBOTS;
        let eye = self.soccer.features(other).copied().unwrap_or_default();
        let sigma = self.config.feature_noise;
        self.other_features = add_feature_noise(&eye, sigma, self.noise_stream(1));
    }

    /// What robot `robot` measures now: the learner's features, or the other robot's as last
    /// measured by [`Task::step_both`] or [`Task::observe_both`].
    #[must_use]
    pub fn features_of(&self, robot: usize) -> &Features {
        if robot == self.learner() { &self.features } else { &self.other_features }
    }

    /// Whether the passer's kick is still to come ([`PassStyle::RunUp`]).
    #[must_use]
    pub fn kick_pending(&self) -> bool {
        self.kick.is_some()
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

/// What robot `robot` would know if it saw the world as it is, in its own frame (x ahead, y to
/// its left): a reference state for learners, an upper bound on what any estimate from images
/// can give. Every number is there at every step, in view or not.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct TrueState {
    /// The ball's position (m) and velocity (m/s): (x, y, vx, vy).
    pub ball: [f32; TRUE_BALL_DIM],
    /// The goal centre's position (m) and the robot's heading on the field (rad, 0 facing the
    /// goal's side): (x, y, heading).
    pub goal: [f32; TRUE_GOAL_DIM],
    /// The other robot's position (m), its heading relative to this robot's as (cos, sin), and
    /// its speed along its heading (m/s).
    pub robot: [f32; TRUE_ROBOT_DIM],
}

/// Numbers in [`TrueState::ball`].
pub const TRUE_BALL_DIM: usize = 4;
/// Numbers in [`TrueState::goal`].
pub const TRUE_GOAL_DIM: usize = 3;
/// Numbers in [`TrueState::robot`].
pub const TRUE_ROBOT_DIM: usize = 5;

impl Task {
    /// The true state of the world as robot `robot` (0 or 1) would see it ([`TrueState`]).
    ///
    /// # Panics
    /// If `robot >= NUM_ROBOTS` (an index bug in the caller, like slice indexing).
    #[must_use]
    pub fn true_state(&self, robot: usize) -> TrueState {
        let world = self.soccer.world();
        let me = world.robot_pose(robot);
        let (c, s) = (me.heading.cos(), me.heading.sin());
        let frame = |x: f32, y: f32| (x * c + y * s, -x * s + y * c);
        let [bx, by] = world.ball_position();
        let [vx, vy] = world.ball_velocity();
        let (bx, by) = frame(bx - me.x, by - me.y);
        let (vx, vy) = frame(vx, vy);
        let (gx, gy) = frame(0.5 * world.config().field.length - me.x, -me.y);
        let other = (robot + 1) % NUM_ROBOTS;
        let them = world.robot_pose(other);
        let (ox, oy) = frame(them.x - me.x, them.y - me.y);
        let turn = wrap_angle(them.heading - me.heading);
        let ([ux, uy], _) = world.robot_velocity(other);
        let speed = ux * them.heading.cos() + uy * them.heading.sin();
        TrueState {
            ball: [bx, by, vx, vy],
            goal: [gx, gy, wrap_angle(me.heading)],
            robot: [ox, oy, turn.cos(), turn.sin(), speed],
        }
    }
}

/// Adds independent Gaussian measurement noise to the features of the objects in view.
///
/// Every coordinate and length (centres, corners, radius, width, height) gets noise of standard
/// deviation `sigma` pixels; an area A gets `sigma` times its perimeter 2·sqrt(π·A), the first-order
/// effect of a boundary that is uncertain by `sigma`. The vision output is a deterministic
/// function of the pose (the radius is exactly sqrt(area/π), the goal's 11 numbers come from a
/// 3-DOF view), so without noise the outputs are collinear and every log|R̂| is dominated by those
/// exact relations rather than by the prediction error; a pixel of noise is what a real blob
/// extractor shows, and it puts log|R̂| on the paper's scale. Out-of-view objects stay zero.
/// `sigma = 0` returns the features unchanged and draws nothing.
pub fn add_feature_noise(f: &Features, sigma: f32, rng: &mut ChaCha8Rng) -> Features {
    let mut out = *f;
    if sigma <= 0.0 {
        return out;
    }
    let n = |rng: &mut ChaCha8Rng, scale: f32| -> f32 {
        sigma * scale * rng.sample::<f32, _>(rand_distr::StandardNormal)
    };
    let perimeter = |area: f32| 2.0 * (std::f32::consts::PI * area.max(0.0)).sqrt();
    if f.ball_visible {
        for (i, v) in out.ball.iter_mut().enumerate() {
            let scale = if i == 2 { perimeter(f.ball[2]) } else { 1.0 };
            *v += n(rng, scale);
        }
        out.ball[2] = out.ball[2].max(0.0);
        out.ball[3] = out.ball[3].max(0.0);
    }
    if f.goal_visible {
        for (i, v) in out.goal.iter_mut().enumerate() {
            let scale = if i == 10 { perimeter(f.goal[10]) } else { 1.0 };
            *v += n(rng, scale);
        }
        out.goal[10] = out.goal[10].max(0.0);
    }
    if f.robot_visible {
        for (i, v) in out.robot.iter_mut().enumerate() {
            let scale = if i == 2 { perimeter(f.robot[2]) } else { 1.0 };
            *v += n(rng, scale);
        }
        for i in 2..5 {
            out.robot[i] = out.robot[i].max(0.0);
        }
    }
    out
}

//! Scripted behaviours for the robots.
//!
//! Scripted agents see the true state ([`AgentView`]): they may cheat with ground truth, the learner
//! does not. Every random choice is drawn from a [`ChaCha8Rng`] seeded by [`Agent::reset`] (or the
//! constructor), so an agent's decisions are reproducible.
//!
//! - [`Stationary`]: always [`Action::Stop`].
//! - [`RandomWalk`]: a random action held for a random 5–30 steps.
//! - [`RandomActions`]: a uniformly random action at every step (for exploration).
//! - [`MoveToBall`]: steers towards the ball.
//! - [`Passer`]: approaches the ball from behind (as seen from the other robot), then pushes it
//!   towards the other robot with a random aiming error.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::config::RobotConfig;
use crate::robot::Action;
use crate::scene::Pose2;
use crate::world::{NUM_ROBOTS, World};

/// Ground truth given to a scripted agent at each step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AgentView {
    /// The agent's own pose.
    pub own: Pose2,
    /// The other robot's pose.
    pub other: Pose2,
    /// Ball centre (m).
    pub ball: [f32; 2],
    /// Ball velocity (m/s).
    pub ball_velocity: [f32; 2],
}

impl AgentView {
    /// The view of robot `i` in `world`.
    ///
    /// # Panics
    /// If `i >= NUM_ROBOTS`.
    #[must_use]
    pub fn of(world: &World, i: usize) -> AgentView {
        AgentView {
            own: world.robot_pose(i),
            other: world.robot_pose((i + 1) % NUM_ROBOTS),
            ball: world.ball_position(),
            ball_velocity: world.ball_velocity(),
        }
    }
}

/// A scripted robot behaviour.
pub trait Agent: Send {
    /// The action for the current step.
    fn act(&mut self, obs: &AgentView) -> Action;
    /// Forgets the episode's internal state and reseeds the generator.
    fn reset(&mut self, seed: u64);
}

/// Always stops.
#[derive(Debug, Clone, Default)]
pub struct Stationary;

impl Agent for Stationary {
    fn act(&mut self, _obs: &AgentView) -> Action {
        Action::Stop
    }

    fn reset(&mut self, _seed: u64) {}
}

/// A uniformly random action at every step.
#[derive(Debug, Clone)]
pub struct RandomActions {
    rng: ChaCha8Rng,
}

impl RandomActions {
    /// A random agent seeded with `seed`.
    #[must_use]
    pub fn new(seed: u64) -> Self {
        Self { rng: ChaCha8Rng::seed_from_u64(seed) }
    }
}

impl Agent for RandomActions {
    fn act(&mut self, _obs: &AgentView) -> Action {
        Action::ALL[self.rng.random_range(0..Action::COUNT)]
    }

    fn reset(&mut self, seed: u64) {
        self.rng = ChaCha8Rng::seed_from_u64(seed);
    }
}

/// A random action held for a random number of steps in `min_hold..=max_hold` (default 5–30).
#[derive(Debug, Clone)]
pub struct RandomWalk {
    rng: ChaCha8Rng,
    min_hold: u32,
    max_hold: u32,
    current: Action,
    left: u32,
}

impl RandomWalk {
    /// Holds each action for 5 to 30 steps.
    #[must_use]
    pub fn new(seed: u64) -> Self {
        Self::with_hold(seed, 5, 30)
    }

    /// Holds each action for `min_hold..=max_hold` steps (bounds sorted; at least 1 step).
    #[must_use]
    pub fn with_hold(seed: u64, min_hold: u32, max_hold: u32) -> Self {
        let (lo, hi) = (min_hold.min(max_hold).max(1), max_hold.max(min_hold).max(1));
        Self {
            rng: ChaCha8Rng::seed_from_u64(seed),
            min_hold: lo,
            max_hold: hi,
            current: Action::Stop,
            left: 0,
        }
    }
}

impl Agent for RandomWalk {
    fn act(&mut self, _obs: &AgentView) -> Action {
        if self.left == 0 {
            self.current = Action::ALL[self.rng.random_range(0..Action::COUNT)];
            self.left = self.rng.random_range(self.min_hold..=self.max_hold);
        }
        self.left -= 1;
        self.current
    }

    fn reset(&mut self, seed: u64) {
        self.rng = ChaCha8Rng::seed_from_u64(seed);
        self.current = Action::Stop;
        self.left = 0;
    }
}

/// The target point `target` in the robot frame of `pose`: (ahead, left).
fn to_robot_frame(pose: Pose2, target: [f32; 2]) -> (f32, f32) {
    let (s, c) = pose.heading.sin_cos();
    let (dx, dy) = (target[0] - pose.x, target[1] - pose.y);
    (c * dx + s * dy, -s * dx + c * dy)
}

/// One step of a go-to-point controller for the car.
///
/// Drives forward, steering towards `target` when its bearing exceeds `straight_tolerance` (rad).
/// A target inside one of the two minimum turning circles cannot be reached by driving forward, so
/// the car then backs up with the opposite steering, which swings its nose towards the target.
#[must_use]
pub fn steer_towards(
    pose: Pose2,
    target: [f32; 2],
    cfg: &RobotConfig,
    straight_tolerance: f32,
) -> Action {
    let (ahead, left) = to_robot_frame(pose, target);
    let bearing = left.atan2(ahead);
    if bearing.abs() <= straight_tolerance {
        return Action::Forward;
    }
    let radius = cfg.turning_radius();
    // Centre of the turning circle on the target's side, in the robot frame: (0, ±R).
    let side = if left >= 0.0 { 1.0 } else { -1.0 };
    let inside = ahead * ahead + (left - side * radius).powi(2) < radius * radius;
    match (inside, side > 0.0) {
        (false, true) => Action::ForwardLeft,
        (false, false) => Action::ForwardRight,
        // Backing up with the wheels turned right turns the heading counter-clockwise.
        (true, true) => Action::BackwardRight,
        (true, false) => Action::BackwardLeft,
    }
}

/// Drives towards the ball and pushes it.
#[derive(Debug, Clone)]
pub struct MoveToBall {
    robot: RobotConfig,
    /// Bearing (rad) under which the robot drives straight.
    pub straight_tolerance: f32,
}

impl MoveToBall {
    /// A move-to-ball agent for robots with configuration `robot`.
    #[must_use]
    pub fn new(robot: RobotConfig) -> Self {
        Self { robot, straight_tolerance: 0.1 }
    }
}

impl Agent for MoveToBall {
    fn act(&mut self, obs: &AgentView) -> Action {
        steer_towards(obs.own, obs.ball, &self.robot, self.straight_tolerance)
    }

    fn reset(&mut self, _seed: u64) {}
}

/// Settings of the [`Passer`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct PasserConfig {
    /// Half-width (rad) of the uniform aiming error drawn for each pass; default 0.15.
    pub aim_noise: f32,
    /// Distance (m) behind the ball of the staging point the passer drives to before pushing;
    /// default 0.45.
    pub staging_distance: f32,
    /// Distance (m) from the staging point at which the passer starts its push; default 0.12.
    pub staging_tolerance: f32,
    /// Clearance (m) kept between the robot centre and the ball while moving around it; default
    /// 0.4.
    pub clearance: f32,
    /// The passer waits while the ball is faster than this (m/s); default 0.15.
    pub rest_speed: f32,
    /// Bearing (rad) under which the robot drives straight; default 0.08.
    pub straight_tolerance: f32,
}

impl Default for PasserConfig {
    fn default() -> Self {
        Self {
            aim_noise: 0.15,
            staging_distance: 0.45,
            staging_tolerance: 0.12,
            clearance: 0.4,
            rest_speed: 0.15,
            straight_tolerance: 0.08,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum PassPhase {
    /// Driving to the staging point behind the ball.
    Approach,
    /// Driving through the ball along the aiming line.
    Push,
    /// The ball was kicked and is rolling: stand still until it slows down.
    Wait,
}

/// Passes the ball to the other robot: drives to a staging point behind the ball on the line from
/// the other robot (rotated by a random aiming error drawn for each pass), then drives through the
/// ball along that line. While the ball rolls faster than `rest_speed` after a kick it stops; then
/// it starts a new pass.
#[derive(Debug, Clone)]
pub struct Passer {
    robot: RobotConfig,
    config: PasserConfig,
    ball_radius: f32,
    rng: ChaCha8Rng,
    phase: PassPhase,
    aim_error: f32,
}

impl Passer {
    /// A passer with default settings, for robots `robot` and a ball of radius `ball_radius`.
    #[must_use]
    pub fn new(robot: RobotConfig, ball_radius: f32, seed: u64) -> Self {
        Self::with_config(robot, ball_radius, PasserConfig::default(), seed)
    }

    /// A passer with the given settings.
    #[must_use]
    pub fn with_config(
        robot: RobotConfig,
        ball_radius: f32,
        config: PasserConfig,
        seed: u64,
    ) -> Self {
        let mut p = Self {
            robot,
            config,
            ball_radius,
            rng: ChaCha8Rng::seed_from_u64(seed),
            phase: PassPhase::Approach,
            aim_error: 0.0,
        };
        p.draw_aim();
        p
    }

    fn draw_aim(&mut self) {
        let n = self.config.aim_noise.abs();
        self.aim_error = if n > 0.0 { self.rng.random_range(-n..=n) } else { 0.0 };
    }

    /// The aiming error (rad) of the current pass.
    #[must_use]
    pub fn aim_error(&self) -> f32 {
        self.aim_error
    }

    /// Unit direction of the current pass: from the ball towards the receiver, rotated by the
    /// aiming error.
    fn pass_direction(&self, obs: &AgentView) -> [f32; 2] {
        let (dx, dy) = (obs.other.x - obs.ball[0], obs.other.y - obs.ball[1]);
        let angle = dy.atan2(dx) + self.aim_error;
        [angle.cos(), angle.sin()]
    }
}

impl Agent for Passer {
    fn act(&mut self, obs: &AgentView) -> Action {
        let speed = obs.ball_velocity[0].hypot(obs.ball_velocity[1]);
        let dir = self.pass_direction(obs);
        let [bx, by] = obs.ball;
        let (px, py) = (obs.own.x, obs.own.y);
        match self.phase {
            PassPhase::Wait => {
                if speed > self.config.rest_speed {
                    return Action::Stop;
                }
                self.draw_aim();
                self.phase = PassPhase::Approach;
                return self.act(obs);
            }
            PassPhase::Push => {
                // The kick is done when the ball runs away from the robot along the pass.
                let away = obs.ball_velocity[0] * dir[0] + obs.ball_velocity[1] * dir[1];
                if away > self.robot.speed * 1.05 {
                    self.phase = PassPhase::Wait;
                    return Action::Stop;
                }
                // Lost the ball (it is no longer ahead of the robot): approach again.
                let (ahead, left) = to_robot_frame(obs.own, obs.ball);
                if ahead < 0.0 || left.abs() > 0.5 * self.robot.width + self.ball_radius {
                    self.phase = PassPhase::Approach;
                } else {
                    // Aim at a point beyond the ball on the pass line, which keeps the robot
                    // pushing the ball along it.
                    let k = self.robot.length;
                    let target = [bx + dir[0] * k, by + dir[1] * k];
                    return steer_towards(
                        obs.own,
                        target,
                        &self.robot,
                        self.config.straight_tolerance,
                    );
                }
            }
            PassPhase::Approach => {}
        }
        // Approach: go to the staging point behind the ball; go around the ball if it is in the way.
        let d = self.config.staging_distance;
        let staging = [bx - dir[0] * d, by - dir[1] * d];
        let to_staging = (staging[0] - px).hypot(staging[1] - py);
        if to_staging < self.config.staging_tolerance {
            let (ahead, left) = to_robot_frame(obs.own, obs.ball);
            if ahead > 0.0 && left.atan2(ahead).abs() < 0.5 {
                self.phase = PassPhase::Push;
                return steer_towards(
                    obs.own,
                    obs.ball,
                    &self.robot,
                    self.config.straight_tolerance,
                );
            }
        }
        let target = detour([px, py], staging, obs.ball, self.config.clearance);
        steer_towards(obs.own, target, &self.robot, self.config.straight_tolerance)
    }

    fn reset(&mut self, seed: u64) {
        self.rng = ChaCha8Rng::seed_from_u64(seed);
        self.phase = PassPhase::Approach;
        self.draw_aim();
    }
}

/// The point to head for on the way from `from` to `to` without passing within `clearance` of
/// `obstacle`: `to` itself if the straight segment is clear, otherwise a point beside the obstacle
/// on the side of `from`.
fn detour(from: [f32; 2], to: [f32; 2], obstacle: [f32; 2], clearance: f32) -> [f32; 2] {
    let (sx, sy) = (to[0] - from[0], to[1] - from[1]);
    let len2 = sx * sx + sy * sy;
    if len2 < 1e-12 {
        return to;
    }
    let (ox, oy) = (obstacle[0] - from[0], obstacle[1] - from[1]);
    let t = ((ox * sx + oy * sy) / len2).clamp(0.0, 1.0);
    let (cx, cy) = (from[0] + t * sx - obstacle[0], from[1] + t * sy - obstacle[1]);
    if cx * cx + cy * cy >= clearance * clearance {
        return to;
    }
    // Side of the obstacle to pass on: the side of the segment the obstacle is not on.
    let len = len2.sqrt();
    let (nx, ny) = (-sy / len, sx / len);
    let side = if ox * nx + oy * ny > 0.0 { -1.0 } else { 1.0 };
    let margin = 1.25 * clearance;
    [obstacle[0] + side * nx * margin, obstacle[1] + side * ny * margin]
}

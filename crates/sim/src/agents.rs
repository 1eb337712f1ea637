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
    /// Distance (m) behind the ball of the staging point the passer heads for first; default 0.9.
    pub staging_distance: f32,
    /// Distance (m) from the staging point (or a detour waypoint) at which it counts as reached;
    /// default 0.2.
    pub staging_tolerance: f32,
    /// Look-ahead (m) of the pursuit of the pass line from the staging point; default 0.35.
    pub lookahead: f32,
    /// Field length (m), to keep waypoints inside the field; default 4.0.
    pub field_length: f32,
    /// Field width (m); default 3.0.
    pub field_width: f32,
    /// Waypoints are kept this far (m) from the walls; default 0.3.
    pub wall_margin: f32,
    /// Clearance (m) kept between the robot centre and the ball while moving around it; default
    /// 0.4.
    pub clearance: f32,
    /// The passer waits while the ball is faster than this (m/s); default 0.15.
    pub rest_speed: f32,
    /// Bearing (rad) under which the robot drives straight; default 0.08.
    pub straight_tolerance: f32,
    /// Once the robot backs up (to turn, or to get free of a wall) it keeps backing up for this
    /// many steps; default 12.
    pub reverse_steps: u32,
}

impl Default for PasserConfig {
    fn default() -> Self {
        Self {
            aim_noise: 0.15,
            staging_distance: 0.9,
            staging_tolerance: 0.2,
            lookahead: 0.35,
            field_length: 4.0,
            field_width: 3.0,
            wall_margin: 0.3,
            clearance: 0.4,
            rest_speed: 0.15,
            straight_tolerance: 0.08,
            reverse_steps: 12,
        }
    }
}

/// Passes the ball to the other robot.
///
/// The pass line runs from the ball towards the other robot, rotated by a random aiming error
/// drawn anew for each pass. The passer
///
/// 1. heads for a staging point `staging_distance` behind the ball on the pass line, going around
///    the ball through a waypoint at `clearance` when the ball is in the way (waypoints are kept
///    `wall_margin` inside the field);
/// 2. from there pursues the pass line (a point `lookahead` ahead of its projection on the line)
///    through the ball, which pushes the ball along the line; if it passes the ball without
///    kicking it or drifts off the line, it starts again at 1;
/// 3. stops while the ball rolls faster than `rest_speed` (it was just kicked), then starts a new
///    pass.
///
/// When the controller backs up (a target inside the turning circle) or the robot is stuck against
/// a wall, it commits to backing up for `reverse_steps` steps.
#[derive(Debug, Clone)]
pub struct Passer {
    robot: RobotConfig,
    config: PasserConfig,
    ball_radius: f32,
    rng: ChaCha8Rng,
    aim_error: f32,
    /// Whether the last ball was rolling (a kick in progress).
    waiting: bool,
    /// Driving at the ball from the staging point.
    pushing: bool,
    /// A committed detour waypoint around the ball.
    waypoint: Option<[f32; 2]>,
    reverse_left: u32,
    reverse_action: Action,
    last: Option<(Pose2, Action)>,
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
            aim_error: 0.0,
            waiting: false,
            pushing: false,
            waypoint: None,
            reverse_left: 0,
            reverse_action: Action::Backward,
            last: None,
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

    /// Clamps a point into the field, `margin` away from the walls.
    fn inside(&self, p: [f32; 2]) -> [f32; 2] {
        let c = &self.config;
        let hx = (0.5 * c.field_length - c.wall_margin).max(0.0);
        let hy = (0.5 * c.field_width - c.wall_margin).max(0.0);
        [p[0].clamp(-hx, hx), p[1].clamp(-hy, hy)]
    }

    /// The target point for this step, by the rules in the type docs.
    fn target(&mut self, obs: &AgentView) -> [f32; 2] {
        let dir = self.pass_direction(obs);
        let [bx, by] = obs.ball;
        let own = [obs.own.x, obs.own.y];
        let (rx, ry) = (own[0] - bx, own[1] - by);
        // Distance behind the ball along the pass line, and offset across it.
        let behind = -(rx * dir[0] + ry * dir[1]);
        let across = (-rx * dir[1] + ry * dir[0]).abs();
        let c = &self.config;
        if self.pushing {
            if behind > -(0.5 * self.robot.length + self.ball_radius) && across < c.clearance + 0.2
            {
                // Pursue the pass line through a point `lookahead` ahead of the robot's
                // projection on it, through the ball and beyond.
                let along = (behind - c.lookahead).max(-self.robot.length);
                return [bx - dir[0] * along, by - dir[1] * along];
            }
            // Passed the ball without kicking it, or drifted off the line: approach again.
            self.pushing = false;
        }
        let d = c.staging_distance;
        let staging = self.inside([bx - dir[0] * d, by - dir[1] * d]);
        if (staging[0] - own[0]).hypot(staging[1] - own[1]) < c.staging_tolerance {
            self.pushing = true;
            self.waypoint = None;
            let along = (behind - c.lookahead).max(-self.robot.length);
            return [bx - dir[0] * along, by - dir[1] * along];
        }
        if let Some(w) = self.waypoint {
            if (w[0] - own[0]).hypot(w[1] - own[1]) > c.staging_tolerance {
                return w;
            }
            self.waypoint = None;
        }
        let t = detour(own, staging, obs.ball, c.clearance);
        if t != staging {
            let t = self.inside(t);
            self.waypoint = Some(t);
            return t;
        }
        staging
    }
}

impl Agent for Passer {
    fn act(&mut self, obs: &AgentView) -> Action {
        let speed = obs.ball_velocity[0].hypot(obs.ball_velocity[1]);
        if speed > self.config.rest_speed {
            self.waiting = true;
            self.reverse_left = 0;
            self.last = None;
            return Action::Stop;
        }
        if self.waiting {
            // The ball has come to rest after a kick: a new pass, with a new aiming error.
            self.waiting = false;
            self.pushing = false;
            self.waypoint = None;
            self.draw_aim();
        }
        // Stuck: commanded to drive last step but did not move (against a wall or the robot).
        if let Some((pose, action)) = self.last
            && action != Action::Stop
            && self.reverse_left == 0
            && (obs.own.x - pose.x).hypot(obs.own.y - pose.y) < 0.1 * self.robot.speed / 30.0
        {
            self.reverse_left = self.config.reverse_steps;
            self.reverse_action = match action.drive() {
                crate::robot::Drive::Backward => Action::Forward,
                _ => Action::Backward,
            };
        }
        let action = if self.reverse_left > 0 {
            self.reverse_left -= 1;
            self.reverse_action
        } else {
            let target = self.target(obs);
            let a = steer_towards(obs.own, target, &self.robot, self.config.straight_tolerance);
            if matches!(a, Action::BackwardLeft | Action::BackwardRight) {
                self.reverse_left = self.config.reverse_steps.saturating_sub(1);
                self.reverse_action = a;
            }
            a
        };
        self.last = Some((obs.own, action));
        action
    }

    fn reset(&mut self, seed: u64) {
        self.rng = ChaCha8Rng::seed_from_u64(seed);
        self.waiting = false;
        self.pushing = false;
        self.waypoint = None;
        self.reverse_left = 0;
        self.last = None;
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

/// Drives to and fro along its heading line: forward for a random `hold[0]..=hold[1]` steps, then
/// backward for as many, and so on, from a random phase. A receiver that keeps moving across the
/// passer's line of fire.
#[derive(Debug, Clone)]
pub struct Patrol {
    rng: ChaCha8Rng,
    hold: [u32; 2],
    forward: bool,
    left: u32,
}

impl Patrol {
    /// A patrol holding each direction for `hold` steps (bounds sorted, at least 1 step).
    #[must_use]
    pub fn new(hold: [u32; 2], seed: u64) -> Self {
        let hold = [hold[0].min(hold[1]).max(1), hold[0].max(hold[1]).max(1)];
        let mut p = Self { rng: ChaCha8Rng::seed_from_u64(seed), hold, forward: true, left: 0 };
        p.reset(seed);
        p
    }
}

impl Agent for Patrol {
    fn act(&mut self, _obs: &AgentView) -> Action {
        if self.left == 0 {
            self.forward = !self.forward;
            self.left = self.rng.random_range(self.hold[0]..=self.hold[1]);
        }
        self.left -= 1;
        if self.forward { Action::Forward } else { Action::Backward }
    }

    fn reset(&mut self, seed: u64) {
        self.rng = ChaCha8Rng::seed_from_u64(seed);
        self.forward = self.rng.random_bool(0.5);
        // Start part-way through the first leg, so the receiver is not always at a turn.
        self.left = self.rng.random_range(1..=self.hold[1]);
    }
}

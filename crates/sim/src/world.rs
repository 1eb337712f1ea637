//! The physical soccer world: a walled field with a goal, a ball and two car-like robots, simulated
//! top-down by rapier2d with zero gravity.
//!
//! - The field is the rectangle |x| ≤ length/2, |y| ≤ width/2, closed by four static walls. The +x
//!   wall has a gap of `goal_width` centred on y = 0: the goal mouth, closed `goal_depth` behind the
//!   wall by the goal's back wall and two side walls, so the ball can roll into the goal. The goal
//!   walls act as a net: the ball does not bounce off them.
//! - The ball is a dynamic disc with continuous collision detection. It is moved only by contacts
//!   (a push by a robot is a kick). Its linear damping is calibrated so that a free ball's speed
//!   decays as exactly exp(−damping · t) at the step times; it bounces off walls and robots with the
//!   configured restitution.
//! - Robot 0 is the shooter, robot 1 the passer. Each is a dynamic box driven every physics step by
//!   setting its velocity to the car model's command (see [`crate::robot`]): forward speed along the
//!   heading, no lateral velocity, yaw rate ω = 2 v tan(δ) / L. The linear velocity is the chord
//!   of the car's arc over the step, so on an empty floor the body follows [`car_step`] to
//!   floating-point accuracy. The solver then resolves contacts with walls, the ball and the other
//!   robot, so a robot cannot leave the field (it may drive into the goal mouth).
//!
//! Everything is deterministic: the same configuration and seed give the same trajectory bit for
//! bit, and [`World::snapshot`] / [`World::restore`] capture the complete state (every rapier
//! structure, including the solver's warm-start impulses in the contact manifolds, the step
//! counter and the random generator), so a restored world continues bit-identically.
//!
//! Because the state after a reset depends only on the configuration and the seed, a world also
//! keeps a journal of what happened since its last reset (every step's actions and every
//! placement). A serialised snapshot ([`WorldRecord`]) carries that journal instead of rapier's
//! internal structures: reading one builds a fresh world through the public API and replays the
//! journal, so no byte of it reaches the physics unchecked, and the replayed state must match the
//! body states recorded with it bit for bit.

use std::fmt;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rapier2d::prelude::{
    CCDSolver, CoefficientCombineRule, ColliderBuilder, ColliderHandle, ColliderSet,
    DefaultBroadPhase, ImpulseJointSet, IntegrationParameters, IslandManager, MultibodyJointSet,
    NarrowPhase, PhysicsPipeline, RigidBodyBuilder, RigidBodyHandle, RigidBodySet, SoftBodySet,
    Vector,
};
use serde::{Deserialize, Serialize};

use crate::config::{
    BallConfig, FieldConfig, MAX_BALL_SPEED, MAX_DAMPING, RobotConfig, non_negative, positive,
};
use crate::error::{Error, Result};
use crate::robot::{Action, arc_displacement, car_step};
use crate::scene::{Pose2, Scene};

/// Number of robots in the world: index 0 is the shooter, index 1 the passer.
pub const NUM_ROBOTS: usize = 2;
/// Index of the shooter robot.
pub const SHOOTER: usize = 0;
/// Index of the passer robot.
pub const PASSER: usize = 1;

/// Largest number of physics substeps per world step accepted by [`WorldConfig::validate`].
pub const MAX_SUBSTEPS: u32 = 64;
/// Longest accepted world step (s).
pub const MAX_DT: f32 = 0.1;

/// Everything needed to build a [`World`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct WorldConfig {
    /// The field, walls and goal.
    pub field: FieldConfig,
    /// The ball.
    pub ball: BallConfig,
    /// Each robot's body, drive and camera mount: `[shooter, passer]` (robot 0, robot 1). In JSON
    /// a list of two objects, each merged into that robot's own defaults
    /// ([`RobotConfig::shooter`], [`RobotConfig::passer`]): `[{}, {"speed": 0.3}]` changes only
    /// the passer's speed.
    #[serde(deserialize_with = "crate::config::deserialize_robots")]
    pub robots: [RobotConfig; NUM_ROBOTS],
    /// Duration of one world step (s); default 1/30 s, the camera rate.
    pub dt: f32,
    /// Physics steps per world step (each of `dt / substeps`); default 1. The robots' commands are
    /// re-applied at every substep.
    pub substeps: u32,
    /// Coulomb friction coefficient of every contact (ball, robots, walls); default 0.2.
    pub friction: f32,
    /// Angular damping of the ball (1/s); default 1.0.
    pub ball_angular_damping: f32,
    /// Start pose of the shooter (robot 0).
    pub shooter_start: Pose2,
    /// Start pose of the passer (robot 1).
    pub passer_start: Pose2,
    /// Start position of the ball centre (m).
    pub ball_start: [f32; 2],
    /// Start velocity of the ball (m/s).
    pub ball_start_velocity: [f32; 2],
    /// Half-width (m) of the uniform jitter added to every start position by [`World::new`] and
    /// [`World::reset`]; default 0. A jittered placement that leaves the field or overlaps another
    /// body is redrawn (up to 64 times, then the nominal placement is used).
    pub start_jitter: f32,
    /// Half-width (rad) of the uniform jitter added to both start headings; default 0.
    pub start_heading_jitter: f32,
}

impl Default for WorldConfig {
    fn default() -> Self {
        Self {
            field: FieldConfig::default(),
            ball: BallConfig::default(),
            robots: crate::config::default_robots(),
            dt: 1.0 / 30.0,
            substeps: 1,
            friction: 0.2,
            ball_angular_damping: 1.0,
            shooter_start: Pose2::new(-1.0, 0.0, 0.0),
            passer_start: Pose2::new(0.5, 0.8, -std::f32::consts::FRAC_PI_2),
            ball_start: [0.0, 0.0],
            ball_start_velocity: [0.0, 0.0],
            start_jitter: 0.0,
            start_heading_jitter: 0.0,
        }
    }
}

impl WorldConfig {
    /// Checks the sub-configurations, the time step and the start placement (ball and robots
    /// inside the field, no two bodies overlapping); returns the first problem found.
    pub fn validate(&self) -> Result<()> {
        self.field.validate()?;
        self.ball.validate()?;
        for (i, robot) in self.robots.iter().enumerate() {
            robot.validate_as(Some(i))?;
        }
        positive("world.dt", self.dt)?;
        if self.dt > MAX_DT {
            return Err(invalid(
                "world.dt",
                format!("must be at most {MAX_DT} s, got {}", self.dt),
            ));
        }
        if self.substeps == 0 || self.substeps > MAX_SUBSTEPS {
            return Err(invalid(
                "world.substeps",
                format!("must be in 1..={MAX_SUBSTEPS}, got {}", self.substeps),
            ));
        }
        crate::config::within("world.friction", self.friction, 0.0, MAX_DAMPING)?;
        crate::config::within(
            "world.ball_angular_damping",
            self.ball_angular_damping,
            0.0,
            MAX_DAMPING,
        )?;
        // The robots have no continuous collision detection: one substep must not carry a
        // robot further than half of its own half-width or of a wall's thickness, so that
        // it cannot pass through a wall, the goal or the other robot.
        for (i, robot) in self.robots.iter().enumerate() {
            let travel = robot.speed * self.dt / self.substeps as f32;
            let limit = 0.5 * (0.5 * robot.width.min(robot.length)).min(self.field.wall_thickness);
            if travel > limit {
                return Err(invalid(
                    crate::config::robot_field!(Some(i), "speed"),
                    format!(
                        "{} m/s moves robot {i} {travel:.4} m per physics step of {:.4} s, more \
                         than {limit:.4} m (half the smaller of its half-width and the wall \
                         thickness); lower the speed or raise world.substeps",
                        robot.speed,
                        self.dt / self.substeps as f32
                    ),
                ));
            }
        }
        check_ball_velocity("world.ball_start_velocity", self.ball_start_velocity)?;
        non_negative("world.start_jitter", self.start_jitter)?;
        non_negative("world.start_heading_jitter", self.start_heading_jitter)?;
        let robots = [self.shooter_start, self.passer_start];
        check_placement(&self.field, &self.ball, &self.robots, self.ball_start, &robots)
            .map_err(|(field, reason)| invalid(field, reason))
    }

    /// Yaw rate (rad/s) of robot `i` at full steering: speed / turning radius.
    ///
    /// # Panics
    /// If `i >= NUM_ROBOTS`.
    #[must_use]
    pub fn max_yaw_rate(&self, i: usize) -> f32 {
        Action::ForwardLeft.velocity(&self.robots[i]).1
    }
}

/// A ball velocity finite and at most [`MAX_BALL_SPEED`] in magnitude.
pub(crate) fn check_ball_velocity(field: &'static str, v: [f32; 2]) -> Result<()> {
    let speed = v[0].hypot(v[1]);
    if speed.is_finite() && speed <= MAX_BALL_SPEED {
        Ok(())
    } else {
        Err(invalid(
            field,
            format!("must be finite with a speed of at most {MAX_BALL_SPEED} m/s, got {v:?}"),
        ))
    }
}

fn invalid(field: &'static str, reason: String) -> Error {
    Error::InvalidConfig { field, reason }
}

/// What happened during one [`World::step`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct StepEvents {
    /// The ball centre crossed the goal line x = length/2 during this step, at |y| < goal_width/2 −
    /// radius.
    pub goal: bool,
    /// The ball centre is behind the goal line (inside the goal) at the end of the step: the ball is
    /// out of play. (The walled field has no other way out.)
    pub ball_in_goal: bool,
    /// Robot i was in contact with the ball during this step (closest points within
    /// [`TOUCH_DISTANCE`] at the start of a physics step).
    pub ball_touched: [bool; NUM_ROBOTS],
    /// Robot i was in contact with a wall (field or goal) during this step.
    pub robot_hit_wall: [bool; NUM_ROBOTS],
    /// The two robots were in contact during this step.
    pub robots_collided: bool,
}

/// Handles of the bodies and colliders; identical for every world built from the same config.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Handles {
    ball: RigidBodyHandle,
    ball_collider: ColliderHandle,
    robots: [RigidBodyHandle; NUM_ROBOTS],
    robot_colliders: [ColliderHandle; NUM_ROBOTS],
}

/// The rapier structures that carry simulation state (everything except the pipeline's workspace).
#[derive(Clone)]
struct Physics {
    integration_parameters: IntegrationParameters,
    islands: IslandManager,
    broad_phase: DefaultBroadPhase,
    narrow_phase: NarrowPhase,
    bodies: RigidBodySet,
    colliders: ColliderSet,
    impulse_joints: ImpulseJointSet,
    multibody_joints: MultibodyJointSet,
    soft_bodies: SoftBodySet,
    ccd_solver: CCDSolver,
}

/// Most steps since the last reset that a world journals for serialised snapshots (about two
/// and a half hours of simulated time at the default `dt`). A world that steps further without a
/// reset still snapshots and restores in memory, but [`WorldSnapshot::record`] refuses it.
pub const MAX_JOURNAL_STEPS: usize = 1 << 18;
/// Most placements ([`World::set_ball`], [`World::set_robot_pose`], [`World::place`]) journaled
/// since the last reset.
pub const MAX_JOURNAL_EDITS: usize = 1 << 12;

/// A placement, journaled with the number of steps taken before it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "snake_case", tag = "kind")]
enum Edit {
    /// [`World::set_ball`].
    Ball { at: u64, position: [f32; 2], velocity: [f32; 2] },
    /// [`World::set_robot_pose`].
    Robot { at: u64, robot: usize, pose: Pose2 },
    /// [`World::place`].
    Place { at: u64, ball: [f32; 2], velocity: [f32; 2], robots: [Pose2; NUM_ROBOTS] },
    /// [`World::kick`].
    Kick { at: u64, velocity: [f32; 2] },
}

impl Edit {
    fn at(&self) -> u64 {
        match *self {
            Edit::Ball { at, .. }
            | Edit::Robot { at, .. }
            | Edit::Place { at, .. }
            | Edit::Kick { at, .. } => at,
        }
    }
}

/// What happened since the last reset: each step's action pair (7 a₀ + a₁) and each placement.
/// It stops recording (and empties) once it would pass [`MAX_JOURNAL_STEPS`] or
/// [`MAX_JOURNAL_EDITS`].
#[derive(Debug, Clone, PartialEq)]
struct Journal {
    actions: Vec<u8>,
    edits: Vec<Edit>,
    complete: bool,
}

impl Journal {
    fn new() -> Self {
        Journal { actions: Vec::new(), edits: Vec::new(), complete: true }
    }

    fn overflow(&mut self) {
        *self = Journal { actions: Vec::new(), edits: Vec::new(), complete: false };
    }

    fn step(&mut self, actions: [Action; NUM_ROBOTS]) {
        if !self.complete {
            return;
        }
        if self.actions.len() == MAX_JOURNAL_STEPS {
            self.overflow();
            return;
        }
        self.actions.push((actions[0].index() * Action::COUNT + actions[1].index()) as u8);
    }

    fn edit(&mut self, edit: Edit) {
        if !self.complete {
            return;
        }
        if self.edits.len() == MAX_JOURNAL_EDITS {
            self.overflow();
            return;
        }
        self.edits.push(edit);
    }
}

/// The complete state of a [`World`], restorable with [`World::restore`].
///
/// Holds clones of every rapier structure (bodies, colliders, island manager, broad and narrow
/// phase with the contact manifolds and their warm-start impulses, joints, CCD solver, integration
/// parameters), the configuration, the step counter, the random generator state and the journal
/// since the last reset. It lives in memory only; [`WorldSnapshot::record`] gives its
/// serialisable form.
#[derive(Clone)]
pub struct WorldSnapshot {
    config: WorldConfig,
    seed: u64,
    rng: ChaCha8Rng,
    steps: u64,
    handles: Handles,
    physics: Physics,
    journal: Journal,
}

/// Positions and velocities of the ball and the robots, recorded with a [`WorldRecord`] so that
/// a replay that does not reproduce them (a record from another build of the physics, or an
/// edited one) is refused.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct BodyStates {
    /// x, y, vx, vy.
    ball: [f32; 4],
    /// x, y, heading, vx, vy, yaw rate.
    robots: [[f32; 6]; NUM_ROBOTS],
}

impl BodyStates {
    fn bits(&self) -> Vec<u32> {
        self.ball.iter().chain(self.robots.iter().flatten()).map(|x| x.to_bits()).collect()
    }
}

/// The serialisable form of a [`WorldSnapshot`]: the configuration, the seed of the last reset,
/// the journal since (one pair of action digits per step, and the placements), the random
/// generator state and the body states at the end. [`WorldRecord::replay`] rebuilds the
/// snapshot from it through the world's public API.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorldRecord {
    config: WorldConfig,
    seed: u64,
    rng: ChaCha8Rng,
    actions: String,
    edits: Vec<Edit>,
    end: BodyStates,
}

impl WorldSnapshot {
    /// The serialisable form: the journal since the last reset instead of rapier's structures.
    ///
    /// # Errors
    /// [`Error::InvalidConfig`] when the world took more than [`MAX_JOURNAL_STEPS`] steps or
    /// [`MAX_JOURNAL_EDITS`] placements since its last reset.
    pub fn record(&self) -> Result<WorldRecord> {
        if !self.journal.complete {
            return Err(invalid(
                "snapshot",
                format!(
                    "the world took more than {MAX_JOURNAL_STEPS} steps or {MAX_JOURNAL_EDITS} \
                     placements since its last reset, and a serialised snapshot replays them; \
                     reset the world more often, or keep the snapshot in memory"
                ),
            ));
        }
        let mut actions = String::with_capacity(2 * self.journal.actions.len());
        for &pair in &self.journal.actions {
            actions.push(char::from(b'0' + pair / Action::COUNT as u8));
            actions.push(char::from(b'0' + pair % Action::COUNT as u8));
        }
        Ok(WorldRecord {
            config: self.config.clone(),
            seed: self.seed,
            rng: self.rng.clone(),
            actions,
            edits: self.journal.edits.clone(),
            end: body_states(&self.physics, &self.handles),
        })
    }

    /// The step counter at the time of the snapshot.
    #[must_use]
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The configuration of the world the snapshot was taken from.
    #[must_use]
    pub fn config(&self) -> &WorldConfig {
        &self.config
    }
}

impl WorldRecord {
    /// The configuration of the recorded world.
    #[must_use]
    pub fn config(&self) -> &WorldConfig {
        &self.config
    }

    /// Rebuilds the snapshot: validates the configuration, builds a world from it and the seed,
    /// replays every placement (checked as [`World::place`] and friends check them) and every
    /// step, restores the random generator, and requires the replayed body states to equal the
    /// recorded ones bit for bit. Takes about as long as stepping the world that many times
    /// without cameras.
    ///
    /// # Errors
    /// [`Error::InvalidConfig`] naming the first problem: the configuration, a malformed or too
    /// long journal, a placement the world refuses, or a replay that ends elsewhere.
    pub fn replay(&self) -> Result<WorldSnapshot> {
        let bad = |reason: String| invalid("snapshot", reason);
        let mut world = World::new(self.config.clone(), self.seed)?;
        let digits = self.actions.as_bytes();
        let steps = digits.len() / 2;
        if !digits.len().is_multiple_of(2) || steps > MAX_JOURNAL_STEPS {
            return Err(bad(format!(
                "the journal holds {} action digits: expected an even number, at most {}",
                digits.len(),
                2 * MAX_JOURNAL_STEPS
            )));
        }
        let action = |d: u8| {
            d.checked_sub(b'0').and_then(|i| Action::from_index(usize::from(i))).ok_or_else(|| {
                bad(format!(
                    "the journal has the action {:?}; actions are the digits 0 to 6",
                    char::from(d)
                ))
            })
        };
        let pairs: Vec<[Action; NUM_ROBOTS]> = digits
            .chunks_exact(2)
            .map(|p| Ok([action(p[0])?, action(p[1])?]))
            .collect::<Result<_>>()?;
        if self.edits.len() > MAX_JOURNAL_EDITS {
            return Err(bad(format!(
                "the journal holds {} placements, more than {MAX_JOURNAL_EDITS}",
                self.edits.len()
            )));
        }
        if self.edits.windows(2).any(|w| w[0].at() > w[1].at())
            || self.edits.last().is_some_and(|e| e.at() > steps as u64)
        {
            return Err(bad(format!(
                "the journal's placements are not in step order within its {steps} steps"
            )));
        }
        let mut edits = self.edits.iter().peekable();
        for t in 0..=steps {
            while let Some(edit) = edits.next_if(|e| e.at() == t as u64) {
                let placed = match *edit {
                    Edit::Ball { position, velocity, .. } => world.set_ball(position, velocity),
                    Edit::Robot { robot, pose, .. } => world.set_robot_pose(robot, pose),
                    Edit::Place { ball, velocity, robots, .. } => {
                        world.place(ball, velocity, robots)
                    }
                    Edit::Kick { velocity, .. } => world.kick(velocity),
                };
                placed.map_err(|e| bad(format!("the placement before step {t} fails: {e}")))?;
            }
            if let Some(&pair) = pairs.get(t) {
                world.step(pair);
            }
        }
        world.rng = self.rng.clone();
        if body_states(&world.physics, &world.handles).bits() != self.end.bits() {
            return Err(bad(
                "replaying its journal does not reproduce its recorded body states (an edited \
                 snapshot, or one from another build of the physics)"
                    .into(),
            ));
        }
        Ok(world.snapshot())
    }
}

fn body_states(physics: &Physics, handles: &Handles) -> BodyStates {
    let ball = &physics.bodies[handles.ball];
    let (t, v) = (ball.translation(), ball.linvel());
    let robot = |i: usize| {
        let b = &physics.bodies[handles.robots[i]];
        let (t, v) = (b.translation(), b.linvel());
        [t.x, t.y, b.rotation().angle(), v.x, v.y, b.angvel()]
    };
    BodyStates { ball: [t.x, t.y, v.x, v.y], robots: [robot(0), robot(1)] }
}

impl fmt::Debug for WorldSnapshot {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("WorldSnapshot")
            .field("seed", &self.seed)
            .field("steps", &self.steps)
            .finish_non_exhaustive()
    }
}

/// The simulated soccer world. See the [module docs](self).
pub struct World {
    config: WorldConfig,
    seed: u64,
    rng: ChaCha8Rng,
    steps: u64,
    handles: Handles,
    physics: Physics,
    journal: Journal,
    /// Workspace only (no simulation state); reused across steps, resets and restores.
    pipeline: PhysicsPipeline,
}

impl fmt::Debug for World {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("World")
            .field("seed", &self.seed)
            .field("steps", &self.steps)
            .field("ball", &self.ball_position())
            .field("robots", &[self.robot_pose(0), self.robot_pose(1)])
            .finish_non_exhaustive()
    }
}

impl World {
    /// Builds the world from a validated `config`; `seed` drives the start jitter (if any).
    pub fn new(config: WorldConfig, seed: u64) -> Result<World> {
        config.validate()?;
        let mut pipeline = PhysicsPipeline::new();
        pipeline.counters.disable();
        let (physics, handles, rng) = build(&config, seed);
        Ok(World {
            config,
            seed,
            rng,
            steps: 0,
            handles,
            physics,
            journal: Journal::new(),
            pipeline,
        })
    }

    /// Rebuilds the world in its start state, as [`World::new`] with the same config and `seed`
    /// would (bit for bit).
    pub fn reset(&mut self, seed: u64) {
        let (physics, handles, rng) = build(&self.config, seed);
        self.physics = physics;
        self.handles = handles;
        self.rng = rng;
        self.seed = seed;
        self.steps = 0;
        self.journal = Journal::new();
    }

    /// The configuration.
    #[must_use]
    pub fn config(&self) -> &WorldConfig {
        &self.config
    }

    /// The seed given to the last [`World::new`] or [`World::reset`].
    #[must_use]
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// Number of [`World::step`] calls since the last reset.
    #[must_use]
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Simulated time since the last reset (s): `steps · dt`.
    #[must_use]
    pub fn time(&self) -> f64 {
        self.steps as f64 * f64::from(self.config.dt)
    }

    /// Advances the world by `dt`: robot `i` drives `actions[i]`, then the solver resolves all
    /// contacts. Allocation-free apart from the journal (one byte per step, grown amortised).
    pub fn step(&mut self, actions: [Action; NUM_ROBOTS]) -> StepEvents {
        let before = self.ball_position();
        let mut events = StepEvents::default();
        let h = self.physics.integration_parameters.dt;
        for _ in 0..self.config.substeps {
            for (i, action) in actions.iter().enumerate() {
                let (speed, omega) = action.velocity(&self.config.robots[i]);
                let body = &mut self.physics.bodies[self.handles.robots[i]];
                let heading = body.rotation().angle();
                let (dx, dy, _) = arc_displacement(heading, speed, omega, h);
                body.set_linvel(Vector::new(dx / h, dy / h), true);
                body.set_angvel(omega, true);
            }
            let p = &mut self.physics;
            self.pipeline.step(
                Vector::ZERO,
                &p.integration_parameters,
                &mut p.islands,
                &mut p.broad_phase,
                &mut p.narrow_phase,
                &mut p.bodies,
                &mut p.colliders,
                &mut p.impulse_joints,
                &mut p.multibody_joints,
                &mut p.soft_bodies,
                &mut p.ccd_solver,
                &(),
                &(),
            );
            self.collect_contacts(&mut events);
        }
        let after = self.ball_position();
        let line = 0.5 * self.config.field.length;
        if before[0] < line && after[0] >= line {
            let t = (line - before[0]) / (after[0] - before[0]);
            let y = before[1] + t * (after[1] - before[1]);
            events.goal = y.abs() < 0.5 * self.config.field.goal_width - self.config.ball.radius;
        }
        events.ball_in_goal = after[0] > line;
        self.steps = self.steps.saturating_add(1);
        self.journal.step(actions);
        events
    }

    fn collect_contacts(&self, events: &mut StepEvents) {
        let cfg = &self.config;
        let poses = self.robot_poses();
        let ball = self.ball_position();
        let walls = wall_boxes(&cfg.field);
        for (i, &pose) in poses.iter().enumerate() {
            let rc = &cfg.robots[i];
            let gap = disc_robot_distance(ball, pose, rc) - cfg.ball.radius;
            events.ball_touched[i] |= gap <= TOUCH_DISTANCE;
            // Only a robot whose bounding circle reaches the field boundary can touch a wall.
            let reach = 0.5 * rc.length.hypot(rc.width) + TOUCH_DISTANCE;
            let near_wall = pose.x.abs() + reach >= 0.5 * cfg.field.length
                || pose.y.abs() + reach >= 0.5 * cfg.field.width;
            if near_wall && !events.robot_hit_wall[i] {
                let rb = RobotBox::new(pose, rc);
                events.robot_hit_wall[i] =
                    walls.iter().any(|w| rb.gap(&RobotBox::aabb(*w)) <= TOUCH_DISTANCE);
            }
        }
        let [r0, r1] = &cfg.robots;
        let reach = 0.5 * (r0.length.hypot(r0.width) + r1.length.hypot(r1.width)) + TOUCH_DISTANCE;
        if (poses[0].x - poses[1].x).hypot(poses[0].y - poses[1].y) <= reach {
            let a = RobotBox::new(poses[0], r0);
            let b = RobotBox::new(poses[1], r1);
            events.robots_collided |= a.gap(&b) <= TOUCH_DISTANCE;
        }
    }

    /// Centre of the ball (m).
    #[must_use]
    pub fn ball_position(&self) -> [f32; 2] {
        let t = self.physics.bodies[self.handles.ball].translation();
        [t.x, t.y]
    }

    /// Velocity of the ball (m/s).
    #[must_use]
    pub fn ball_velocity(&self) -> [f32; 2] {
        let v = self.physics.bodies[self.handles.ball].linvel();
        [v.x, v.y]
    }

    /// Speed of the ball (m/s).
    #[must_use]
    pub fn ball_speed(&self) -> f32 {
        self.physics.bodies[self.handles.ball].linvel().length()
    }

    /// Whether the ball centre is behind the goal line (inside the goal).
    #[must_use]
    pub fn ball_in_goal(&self) -> bool {
        self.ball_position()[0] > 0.5 * self.config.field.length
    }

    /// Pose of robot `i` (0 = shooter, 1 = passer); heading in (−π, π].
    ///
    /// # Panics
    /// If `i >= NUM_ROBOTS` (an index bug in the caller, like slice indexing).
    #[must_use]
    pub fn robot_pose(&self, i: usize) -> Pose2 {
        let body = &self.physics.bodies[self.handles.robots[i]];
        let t = body.translation();
        Pose2::new(t.x, t.y, body.rotation().angle())
    }

    /// Poses of both robots.
    #[must_use]
    pub fn robot_poses(&self) -> [Pose2; NUM_ROBOTS] {
        [self.robot_pose(0), self.robot_pose(1)]
    }

    /// Linear velocity (m/s) and yaw rate (rad/s) of robot `i` after the last step.
    ///
    /// # Panics
    /// If `i >= NUM_ROBOTS`.
    #[must_use]
    pub fn robot_velocity(&self, i: usize) -> ([f32; 2], f32) {
        let body = &self.physics.bodies[self.handles.robots[i]];
        let v = body.linvel();
        ([v.x, v.y], body.angvel())
    }

    /// The geometry a camera sees now.
    #[must_use]
    pub fn scene(&self) -> Scene {
        Scene::with_bodies(
            &self.config.field,
            &self.config.ball,
            &self.config.robots,
            self.ball_position(),
            &self.robot_poses(),
        )
    }

    /// Writes [`World::scene`] into `scene`, reusing its storage.
    pub fn scene_into(&self, scene: &mut Scene) {
        scene.set_bodies(
            &self.config.field,
            &self.config.ball,
            &self.config.robots,
            self.ball_position(),
            &self.robot_poses(),
        );
    }

    /// Places the ball at `position` with velocity `velocity` (a "kick" start). Errors if the ball
    /// would not be fully inside the field or would overlap a robot; the world is unchanged then.
    pub fn set_ball(&mut self, position: [f32; 2], velocity: [f32; 2]) -> Result<()> {
        check_ball_velocity("ball velocity", velocity)?;
        check_placement(
            &self.config.field,
            &self.config.ball,
            &self.config.robots,
            position,
            &self.robot_poses(),
        )
        .map_err(|(field, reason)| invalid(field, reason))?;
        let body = &mut self.physics.bodies[self.handles.ball];
        body.set_translation(Vector::new(position[0], position[1]), true);
        body.set_linvel(Vector::new(velocity[0], velocity[1]), true);
        body.set_angvel(0.0, true);
        self.journal.edit(Edit::Ball { at: self.steps, position, velocity });
        Ok(())
    }

    /// Gives the ball velocity `velocity` where it is (a kick: the ball may be touching a robot,
    /// unlike [`World::set_ball`], which checks a new placement). Errors if the velocity is not
    /// finite or faster than [`MAX_BALL_SPEED`]; the world is
    /// unchanged then.
    pub fn kick(&mut self, velocity: [f32; 2]) -> Result<()> {
        check_ball_velocity("kick velocity", velocity)?;
        let body = &mut self.physics.bodies[self.handles.ball];
        body.set_linvel(Vector::new(velocity[0], velocity[1]), true);
        body.set_angvel(0.0, true);
        self.journal.edit(Edit::Kick { at: self.steps, velocity });
        Ok(())
    }

    /// Places robot `i` at `pose`, at rest. Errors if `i` is not a robot index, or the robot would
    /// not be fully inside the field or would overlap the ball or the other robot.
    pub fn set_robot_pose(&mut self, i: usize, pose: Pose2) -> Result<()> {
        if i >= NUM_ROBOTS {
            return Err(invalid("robot index", format!("must be < {NUM_ROBOTS}, got {i}")));
        }
        let mut poses = self.robot_poses();
        poses[i] = pose;
        check_placement(
            &self.config.field,
            &self.config.ball,
            &self.config.robots,
            self.ball_position(),
            &poses,
        )
        .map_err(|(field, reason)| invalid(field, reason))?;
        self.place_robot(i, pose);
        self.journal.edit(Edit::Robot { at: self.steps, robot: i, pose });
        Ok(())
    }

    /// Places the ball (with velocity) and both robots at once, checked together, so a new start
    /// can be set up regardless of where the bodies are now.
    pub fn place(
        &mut self,
        ball: [f32; 2],
        ball_velocity: [f32; 2],
        robots: [Pose2; NUM_ROBOTS],
    ) -> Result<()> {
        check_ball_velocity("ball velocity", ball_velocity)?;
        check_placement(&self.config.field, &self.config.ball, &self.config.robots, ball, &robots)
            .map_err(|(field, reason)| invalid(field, reason))?;
        for (i, pose) in robots.into_iter().enumerate() {
            self.place_robot(i, pose);
        }
        let body = &mut self.physics.bodies[self.handles.ball];
        body.set_translation(Vector::new(ball[0], ball[1]), true);
        body.set_linvel(Vector::new(ball_velocity[0], ball_velocity[1]), true);
        body.set_angvel(0.0, true);
        self.journal.edit(Edit::Place { at: self.steps, ball, velocity: ball_velocity, robots });
        Ok(())
    }

    fn place_robot(&mut self, i: usize, pose: Pose2) {
        let body = &mut self.physics.bodies[self.handles.robots[i]];
        body.set_position(pose_of(pose), true);
        body.set_linvel(Vector::ZERO, true);
        body.set_angvel(0.0, true);
    }

    /// The complete state; see [`WorldSnapshot`].
    #[must_use]
    pub fn snapshot(&self) -> WorldSnapshot {
        WorldSnapshot {
            config: self.config.clone(),
            seed: self.seed,
            rng: self.rng.clone(),
            steps: self.steps,
            handles: self.handles,
            physics: self.physics.clone(),
            journal: self.journal.clone(),
        }
    }

    /// Restores the state captured by [`World::snapshot`] (including its configuration); the world
    /// then continues exactly as the snapshotted one would have.
    pub fn restore(&mut self, snapshot: &WorldSnapshot) {
        if self.config != snapshot.config {
            self.config = snapshot.config.clone();
        }
        self.seed = snapshot.seed;
        self.rng = snapshot.rng.clone();
        self.steps = snapshot.steps;
        self.handles = snapshot.handles;
        self.physics.clone_from(&snapshot.physics);
        self.journal.clone_from(&snapshot.journal);
    }

    /// Draws a uniform number in `[0, 1)` from the world's seeded generator (advances its state;
    /// part of the snapshot). For tasks that randomise starts from the world's seed.
    pub fn random_unit(&mut self) -> f32 {
        self.rng.random::<f32>()
    }
}

/// Two bodies touch when the gap between their shapes is at most this (m), measured on the
/// positions after each physics step. (The solver's speculative and recycled contact manifolds
/// reach further than actual touching, so the world measures the geometry itself.)
pub const TOUCH_DISTANCE: f32 = 0.005;

fn pose_of(p: Pose2) -> rapier2d::math::Pose {
    rapier2d::math::Pose::new(Vector::new(p.x, p.y), p.heading)
}

/// Index in [`wall_boxes`] of the first of the three goal walls.
const FIRST_GOAL_WALL: usize = 5;

/// Wall rectangles as (centre x, centre y, half-extent x, half-extent y), in insertion order.
fn wall_boxes(field: &FieldConfig) -> [[f32; 4]; 8] {
    let hl = 0.5 * field.length;
    let hw = 0.5 * field.width;
    let t = field.wall_thickness;
    let g = 0.5 * field.goal_width;
    let d = field.goal_depth;
    // +x wall pieces run from the goal post (|y| = g) to the corner (|y| = hw + t).
    let post_len = 0.5 * (hw + t - g);
    let post_c = g + post_len;
    [
        // -x wall, full width including the corners.
        [-hl - 0.5 * t, 0.0, 0.5 * t, hw + t],
        // ±y walls.
        [0.0, hw + 0.5 * t, hl + t, 0.5 * t],
        [0.0, -hw - 0.5 * t, hl + t, 0.5 * t],
        // +x wall, two pieces either side of the goal mouth.
        [hl + 0.5 * t, post_c, 0.5 * t, post_len],
        [hl + 0.5 * t, -post_c, 0.5 * t, post_len],
        // Goal: back wall and two side walls.
        [hl + d + 0.5 * t, 0.0, 0.5 * t, g + t],
        [hl + 0.5 * (d + t), g + 0.5 * t, 0.5 * (d + t), 0.5 * t],
        [hl + 0.5 * (d + t), -g - 0.5 * t, 0.5 * (d + t), 0.5 * t],
    ]
}

/// The rapier linear damping whose per-step factor 1 / (1 + h c') equals exp(−c h).
fn calibrated_damping(c: f32, h: f32) -> f32 {
    (f64::from(c) * f64::from(h)).exp_m1() as f32 / h
}

fn build(config: &WorldConfig, seed: u64) -> (Physics, Handles, ChaCha8Rng) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (ball_start, robot_starts) = draw_start(config, &mut rng);

    let mut integration_parameters = IntegrationParameters::default();
    let h = config.dt / config.substeps as f32;
    integration_parameters.dt = h;
    let mut bodies = RigidBodySet::new();
    let mut colliders = ColliderSet::new();

    for (k, [x, y, hx, hy]) in wall_boxes(&config.field).into_iter().enumerate() {
        // The goal walls are a net: the ball does not bounce off them (the geometric mean of 0
        // and the ball's restitution, and this rule outranks the ball's `Max`).
        let rule = if k >= FIRST_GOAL_WALL {
            CoefficientCombineRule::GeometricMean
        } else {
            CoefficientCombineRule::Average
        };
        colliders.insert(
            ColliderBuilder::cuboid(hx, hy)
                .translation(Vector::new(x, y))
                .friction(config.friction)
                .restitution(0.0)
                .restitution_combine_rule(rule),
        );
    }

    let bc = &config.ball;
    let ball = bodies.insert(
        RigidBodyBuilder::dynamic()
            .translation(Vector::new(ball_start[0], ball_start[1]))
            .linvel(Vector::new(config.ball_start_velocity[0], config.ball_start_velocity[1]))
            .linear_damping(calibrated_damping(bc.damping, h))
            .angular_damping(config.ball_angular_damping)
            .ccd_enabled(true),
    );
    let ball_collider = colliders.insert_with_parent(
        ColliderBuilder::ball(bc.radius)
            .mass(bc.mass)
            .friction(config.friction)
            .restitution(bc.restitution)
            .restitution_combine_rule(CoefficientCombineRule::Max),
        ball,
        &mut bodies,
    );

    let mut robots = [ball; NUM_ROBOTS];
    let mut robot_colliders = [ball_collider; NUM_ROBOTS];
    for (i, (pose, rc)) in robot_starts.iter().zip(&config.robots).enumerate() {
        robots[i] =
            bodies.insert(RigidBodyBuilder::dynamic().pose(pose_of(*pose)).can_sleep(false));
        robot_colliders[i] = colliders.insert_with_parent(
            ColliderBuilder::cuboid(0.5 * rc.length, 0.5 * rc.width)
                .mass(rc.mass)
                .friction(config.friction)
                .restitution(0.0),
            robots[i],
            &mut bodies,
        );
    }

    let physics = Physics {
        integration_parameters,
        islands: IslandManager::new(),
        broad_phase: DefaultBroadPhase::default(),
        narrow_phase: NarrowPhase::new(),
        bodies,
        colliders,
        impulse_joints: ImpulseJointSet::new(),
        multibody_joints: MultibodyJointSet::new(),
        soft_bodies: SoftBodySet::new(),
        ccd_solver: CCDSolver::new(),
    };
    let handles = Handles { ball, ball_collider, robots, robot_colliders };
    (physics, handles, rng)
}

/// The start placement: nominal, or jittered and redrawn until valid.
fn draw_start(config: &WorldConfig, rng: &mut ChaCha8Rng) -> ([f32; 2], [Pose2; NUM_ROBOTS]) {
    let nominal = (config.ball_start, [config.shooter_start, config.passer_start]);
    let (j, jh) = (config.start_jitter, config.start_heading_jitter);
    if j == 0.0 && jh == 0.0 {
        return nominal;
    }
    let mut u = |half: f32| if half > 0.0 { rng.random_range(-half..=half) } else { 0.0 };
    for _ in 0..64 {
        let ball = [nominal.0[0] + u(j), nominal.0[1] + u(j)];
        let mut robots = nominal.1;
        for r in &mut robots {
            *r = Pose2::new(r.x + u(j), r.y + u(j), crate::robot::wrap_angle(r.heading + u(jh)));
        }
        if check_placement(&config.field, &config.ball, &config.robots, ball, &robots).is_ok() {
            return (ball, robots);
        }
    }
    nominal
}

/// Corners of a robot's box at `pose`.
#[must_use]
pub fn robot_corners(pose: Pose2, robot: &RobotConfig) -> [[f32; 2]; 4] {
    let (s, c) = pose.heading.sin_cos();
    let (a, b) = (0.5 * robot.length, 0.5 * robot.width);
    [[a, b], [-a, b], [-a, -b], [a, -b]]
        .map(|[u, v]| [pose.x + c * u - s * v, pose.y + s * u + c * v])
}

/// Distance from the point `p` to the robot box at `pose` (0 inside).
fn disc_robot_distance(p: [f32; 2], pose: Pose2, robot: &RobotConfig) -> f32 {
    let (s, c) = pose.heading.sin_cos();
    let (dx, dy) = (p[0] - pose.x, p[1] - pose.y);
    let (u, v) = (c * dx + s * dy, -s * dx + c * dy);
    let (a, b) = (0.5 * robot.length, 0.5 * robot.width);
    (u - u.clamp(-a, a)).hypot(v - v.clamp(-b, b))
}

/// Whether a disc of radius `r` at `p` overlaps the robot box at `pose`.
fn disc_hits_robot(p: [f32; 2], r: f32, pose: Pose2, robot: &RobotConfig) -> bool {
    disc_robot_distance(p, pose, robot) < r
}

/// An oriented box as its corners and its two unit axes, for separating-axis tests.
struct RobotBox {
    corners: [[f32; 2]; 4],
    axes: [[f32; 2]; 2],
}

impl RobotBox {
    fn new(pose: Pose2, robot: &RobotConfig) -> Self {
        let (s, c) = pose.heading.sin_cos();
        Self { corners: robot_corners(pose, robot), axes: [[c, s], [-s, c]] }
    }

    /// An axis-aligned box (centre x, centre y, half-extent x, half-extent y).
    fn aabb([x, y, hx, hy]: [f32; 4]) -> Self {
        Self {
            corners: [[x + hx, y + hy], [x - hx, y + hy], [x - hx, y - hy], [x + hx, y - hy]],
            axes: [[1.0, 0.0], [0.0, 1.0]],
        }
    }

    /// The largest separation of the two boxes along the four candidate axes: positive if they are
    /// apart (a lower bound of their distance), zero or negative if they overlap.
    fn gap(&self, other: &RobotBox) -> f32 {
        let project = |cs: &[[f32; 2]; 4], [ax, ay]: [f32; 2]| {
            cs.iter().fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), c| {
                let d = c[0] * ax + c[1] * ay;
                (lo.min(d), hi.max(d))
            })
        };
        self.axes.iter().chain(other.axes.iter()).fold(f32::NEG_INFINITY, |best, &axis| {
            let ((lo1, hi1), (lo2, hi2)) =
                (project(&self.corners, axis), project(&other.corners, axis));
            best.max(lo2 - hi1).max(lo1 - hi2)
        })
    }
}

/// Separating-axis test between two robot boxes.
fn robots_overlap(p: Pose2, q: Pose2, robots: &[RobotConfig; NUM_ROBOTS]) -> bool {
    RobotBox::new(p, &robots[0]).gap(&RobotBox::new(q, &robots[1])) < 0.0
}

/// Checks a placement; returns the offending item and a reason.
fn check_placement(
    field: &FieldConfig,
    ball: &BallConfig,
    robot_configs: &[RobotConfig; NUM_ROBOTS],
    ball_xy: [f32; 2],
    robots: &[Pose2; NUM_ROBOTS],
) -> std::result::Result<(), (&'static str, String)> {
    let (hl, hw) = (0.5 * field.length, 0.5 * field.width);
    let r = ball.radius;
    if !(ball_xy[0].is_finite() && ball_xy[1].is_finite())
        || ball_xy[0].abs() > hl - r
        || ball_xy[1].abs() > hw - r
    {
        return Err((
            "ball position",
            format!(
                "ball of radius {r} at {ball_xy:?} is not inside the {}x{} field",
                field.length, field.width
            ),
        ));
    }
    const NAMES: [&str; NUM_ROBOTS] = ["shooter pose", "passer pose"];
    for (i, (pose, robot)) in robots.iter().zip(robot_configs).enumerate() {
        let finite = pose.x.is_finite() && pose.y.is_finite() && pose.heading.is_finite();
        if !finite || robot_corners(*pose, robot).iter().any(|c| c[0].abs() > hl || c[1].abs() > hw)
        {
            return Err((
                NAMES[i],
                format!(
                    "robot at {pose:?} is not inside the {}x{} field",
                    field.length, field.width
                ),
            ));
        }
        if disc_hits_robot(ball_xy, r, *pose, robot) {
            return Err((NAMES[i], format!("robot at {pose:?} overlaps the ball at {ball_xy:?}")));
        }
    }
    if robots_overlap(robots[0], robots[1], robot_configs) {
        return Err((
            "passer pose",
            format!("robots at {:?} and {:?} overlap", robots[0], robots[1]),
        ));
    }
    Ok(())
}

/// The pose robot `i` would reach from `pose` on an empty floor after one world step of `action`
/// (its car model integrated over the configured substeps).
///
/// # Panics
/// If `i >= NUM_ROBOTS`.
#[must_use]
pub fn predicted_pose(config: &WorldConfig, i: usize, pose: Pose2, action: Action) -> Pose2 {
    let h = config.dt / config.substeps as f32;
    (0..config.substeps).fold(pose, |p, _| car_step(p, action, &config.robots[i], h))
}

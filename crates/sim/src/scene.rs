//! What a camera can see: the world's geometry at one instant, as plain data.
//!
//! The world fills a [`Scene`] after each step ([`crate::world::World::scene`]); the camera renders it
//! from a robot's viewpoint ([`crate::camera`]). Keeping this a plain struct keeps the camera free of
//! physics.

use serde::{Deserialize, Serialize};

use crate::config::{BallConfig, FieldConfig, RobotConfig};

/// A planar pose in the world frame: position (m) and heading (rad, counter-clockwise from +x).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose2 {
    pub x: f32,
    pub y: f32,
    pub heading: f32,
}

impl Pose2 {
    #[must_use]
    pub const fn new(x: f32, y: f32, heading: f32) -> Self {
        Self { x, y, heading }
    }
}

/// The ball: centre on the floor plane (its centre is `radius` above the floor).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BallState {
    pub x: f32,
    pub y: f32,
    pub radius: f32,
}

/// A robot's yellow box body.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RobotBody {
    pub pose: Pose2,
    /// Along the heading (m).
    pub length: f32,
    /// Across the heading (m).
    pub width: f32,
    /// Height above the floor (m).
    pub height: f32,
}

/// Everything a camera renders: static field geometry plus the moving bodies.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Scene {
    /// Field, walls and goal (the goal is the blue panel on the +x wall, spanning
    /// y in [-goal_width/2, goal_width/2], z in [0, goal_height], at x = length/2).
    pub field: FieldConfig,
    pub ball: BallState,
    /// All robots, indexed like the world's robots; a camera skips its own body.
    pub robots: Vec<RobotBody>,
}

impl Scene {
    /// A scene with the ball at `ball` and robots at `poses`, all with the body `robot`.
    #[must_use]
    pub fn new(
        field: &FieldConfig,
        ball: &BallConfig,
        robot: &RobotConfig,
        ball_xy: [f32; 2],
        poses: &[Pose2],
    ) -> Self {
        Self::with_bodies(field, ball, std::slice::from_ref(robot), ball_xy, poses)
    }

    /// A scene with the ball at `ball` and robot `i` at `poses[i]` with the body `robots[i]`
    /// (the last body for any robot beyond `robots`; `robots` must not be empty).
    ///
    /// # Panics
    /// If `robots` is empty and `poses` is not.
    #[must_use]
    pub fn with_bodies(
        field: &FieldConfig,
        ball: &BallConfig,
        robots: &[RobotConfig],
        ball_xy: [f32; 2],
        poses: &[Pose2],
    ) -> Self {
        let mut scene = Self {
            field: field.clone(),
            ball: BallState { x: ball_xy[0], y: ball_xy[1], radius: ball.radius },
            robots: Vec::with_capacity(poses.len()),
        };
        scene.set_bodies(field, ball, robots, ball_xy, poses);
        scene
    }

    /// Makes this scene [`Scene::with_bodies`]'s, reusing its storage.
    ///
    /// # Panics
    /// If `robots` is empty and `poses` is not.
    pub fn set_bodies(
        &mut self,
        field: &FieldConfig,
        ball: &BallConfig,
        robots: &[RobotConfig],
        ball_xy: [f32; 2],
        poses: &[Pose2],
    ) {
        self.field.clone_from(field);
        self.ball = BallState { x: ball_xy[0], y: ball_xy[1], radius: ball.radius };
        self.robots.clear();
        self.robots.extend(poses.iter().enumerate().map(|(i, &pose)| {
            let robot = &robots[i.min(robots.len() - 1)];
            RobotBody { pose, length: robot.length, width: robot.width, height: robot.height }
        }));
    }

    /// The four corners of the goal panel in world coordinates (x, y, z), in the order the image
    /// features use for a camera facing +x: top-left, top-right, bottom-right, bottom-left.
    /// (Facing +x, "left" in the image is +y.)
    #[must_use]
    pub fn goal_corners(&self) -> [[f32; 3]; 4] {
        let x = self.field.length / 2.0;
        let hw = self.field.goal_width / 2.0;
        let h = self.field.goal_height;
        [[x, hw, h], [x, -hw, h], [x, -hw, 0.0], [x, hw, 0.0]]
    }
}

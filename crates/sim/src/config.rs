//! Geometry and physical constants of the soccer world, with documented defaults.
//!
//! All lengths in metres, times in seconds, angles in radians, masses in kilograms.
//! World frame: x towards the goal, y to the left, z up, origin at the field centre.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// The walled field and the goal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct FieldConfig {
    /// Length of the field along x (m). The goal is on the +x wall.
    pub length: f32,
    /// Width of the field along y (m).
    pub width: f32,
    /// Height of the white walls (m).
    pub wall_height: f32,
    /// Thickness of the walls (m), used by the physics only.
    pub wall_thickness: f32,
    /// Width of the goal mouth along y (m), centred on y = 0.
    pub goal_width: f32,
    /// Height of the blue goal panel (m).
    pub goal_height: f32,
    /// Depth of the goal behind the +x wall (m): a ball that crosses x = length/2 between the posts
    /// is a goal.
    pub goal_depth: f32,
    /// Draw white field lines (centre line) on the floor.
    pub field_lines: bool,
}

impl Default for FieldConfig {
    fn default() -> Self {
        Self {
            length: 4.0,
            width: 3.0,
            wall_height: 0.15,
            wall_thickness: 0.05,
            goal_width: 1.0,
            goal_height: 0.40,
            goal_depth: 0.20,
            field_lines: false,
        }
    }
}

/// The ball.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct BallConfig {
    /// Radius (m).
    pub radius: f32,
    /// Mass (kg).
    pub mass: f32,
    /// Linear damping (1/s): rolling friction, the speed decays as exp(-damping t).
    pub damping: f32,
    /// Restitution against walls and robots.
    pub restitution: f32,
}

impl Default for BallConfig {
    fn default() -> Self {
        Self { radius: 0.10, mass: 0.45, damping: 0.4, restitution: 0.6 }
    }
}

/// A car-like robot with four-wheel steering and a camera.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct RobotConfig {
    /// Length along the heading (m).
    pub length: f32,
    /// Width across the heading (m).
    pub width: f32,
    /// Height of the yellow body as seen by the other camera (m).
    pub height: f32,
    /// Mass (kg).
    pub mass: f32,
    /// Wheelbase between front and rear axles (m).
    pub wheelbase: f32,
    /// Forward speed for v = +1 (m/s); backward uses the same magnitude.
    pub speed: f32,
    /// Steering angle of the front wheels for |φ| = 1 (rad); the rear wheels steer the opposite way.
    pub max_steer: f32,
    /// Camera height above the floor (m).
    pub camera_height: f32,
    /// Camera position ahead of the robot centre (m).
    pub camera_forward: f32,
}

impl Default for RobotConfig {
    fn default() -> Self {
        Self {
            length: 0.40,
            width: 0.30,
            height: 0.25,
            mass: 3.0,
            wheelbase: 0.28,
            speed: 0.5,
            max_steer: 0.35,
            camera_height: 0.30,
            camera_forward: 0.15,
        }
    }
}

impl RobotConfig {
    /// Minimum turning radius (m) of the four-wheel-steering car: R = L / (2 tan δ).
    #[must_use]
    pub fn turning_radius(&self) -> f32 {
        self.wheelbase / (2.0 * self.max_steer.tan())
    }
}

pub(crate) fn positive(name: &'static str, value: f32) -> Result<()> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(Error::InvalidConfig {
            field: name,
            reason: format!("must be finite and > 0, got {value}"),
        })
    }
}

pub(crate) fn non_negative(name: &'static str, value: f32) -> Result<()> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(Error::InvalidConfig {
            field: name,
            reason: format!("must be finite and >= 0, got {value}"),
        })
    }
}

impl FieldConfig {
    /// Checks every size; returns the first problem found.
    pub fn validate(&self) -> Result<()> {
        positive("field.length", self.length)?;
        positive("field.width", self.width)?;
        positive("field.wall_height", self.wall_height)?;
        positive("field.wall_thickness", self.wall_thickness)?;
        positive("field.goal_width", self.goal_width)?;
        positive("field.goal_height", self.goal_height)?;
        positive("field.goal_depth", self.goal_depth)?;
        if self.goal_width >= self.width {
            return Err(Error::InvalidConfig {
                field: "field.goal_width",
                reason: format!(
                    "must be smaller than the field width {}, got {}",
                    self.width, self.goal_width
                ),
            });
        }
        Ok(())
    }
}

impl BallConfig {
    /// Checks every size; returns the first problem found.
    pub fn validate(&self) -> Result<()> {
        positive("ball.radius", self.radius)?;
        positive("ball.mass", self.mass)?;
        non_negative("ball.damping", self.damping)?;
        non_negative("ball.restitution", self.restitution)?;
        Ok(())
    }
}

impl RobotConfig {
    /// Checks every size; returns the first problem found.
    pub fn validate(&self) -> Result<()> {
        positive("robot.length", self.length)?;
        positive("robot.width", self.width)?;
        positive("robot.height", self.height)?;
        positive("robot.mass", self.mass)?;
        positive("robot.wheelbase", self.wheelbase)?;
        positive("robot.speed", self.speed)?;
        positive("robot.max_steer", self.max_steer)?;
        positive("robot.camera_height", self.camera_height)?;
        non_negative("robot.camera_forward", self.camera_forward)?;
        if self.max_steer >= std::f32::consts::FRAC_PI_2 {
            return Err(Error::InvalidConfig {
                field: "robot.max_steer",
                reason: format!("must be below pi/2, got {}", self.max_steer),
            });
        }
        Ok(())
    }
}

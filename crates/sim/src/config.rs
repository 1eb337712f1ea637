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

/// Largest accepted ball speed (m/s): at the start, when placed, or kicked.
pub const MAX_BALL_SPEED: f32 = 10.0;
/// Largest accepted body mass (kg); the smallest is [`MIN_MASS`].
pub const MAX_MASS: f32 = 10.0;
/// Smallest accepted body mass (kg).
pub const MIN_MASS: f32 = 0.1;
/// Largest accepted field length or width (m).
pub const MAX_FIELD_SIZE: f32 = 100.0;
/// Largest accepted damping (1/s) and friction coefficient.
pub const MAX_DAMPING: f32 = 100.0;

/// `value` finite and in `lo..=hi`.
pub(crate) fn within(name: &'static str, value: f32, lo: f32, hi: f32) -> Result<()> {
    if value.is_finite() && (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(Error::InvalidConfig {
            field: name,
            reason: format!("must be in [{lo}, {hi}], got {value}"),
        })
    }
}

/// `Ok` if `value` is finite and > 0, else an [`Error::InvalidConfig`] naming `name`.
///
/// # Errors
/// As described.
pub fn positive(name: &'static str, value: f32) -> Result<()> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(Error::InvalidConfig {
            field: name,
            reason: format!("must be finite and > 0, got {value}"),
        })
    }
}

/// `Ok` if `value` is finite and ≥ 0, else an [`Error::InvalidConfig`] naming `name`.
///
/// # Errors
/// As described.
pub fn non_negative(name: &'static str, value: f32) -> Result<()> {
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
    /// How far the point (x, y) lies outside the walled area, the field and the goal box
    /// behind its mouth (m; negative inside).
    #[must_use]
    pub fn outside(&self, x: f32, y: f32) -> f32 {
        let (hl, hw) = (0.5 * self.length, 0.5 * self.width);
        let in_mouth = x > hl && y.abs() < 0.5 * self.goal_width;
        let x_out = if in_mouth { x - hl - self.goal_depth } else { x.abs() - hl };
        x_out.max(y.abs() - hw)
    }

    /// Checks every size; returns the first problem found.
    pub fn validate(&self) -> Result<()> {
        positive("field.length", self.length)?;
        positive("field.width", self.width)?;
        within("field.length", self.length, 0.0, MAX_FIELD_SIZE)?;
        within("field.width", self.width, 0.0, MAX_FIELD_SIZE)?;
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
        within("ball.mass", self.mass, MIN_MASS, MAX_MASS)?;
        within("ball.damping", self.damping, 0.0, MAX_DAMPING)?;
        // Above 1 a bounce adds energy and the ball speeds up without bound.
        within("ball.restitution", self.restitution, 0.0, 1.0)?;
        Ok(())
    }
}

impl RobotConfig {
    /// Checks every size; returns the first problem found.
    pub fn validate(&self) -> Result<()> {
        positive("robot.length", self.length)?;
        positive("robot.width", self.width)?;
        positive("robot.height", self.height)?;
        within("robot.mass", self.mass, MIN_MASS, MAX_MASS)?;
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

/// Merges `over` into `base` key by key; an object of another enum variant replaces the
/// default whole. Returns the path of the first key of `over` that `base` lacks.
pub fn merge_json(
    base: &mut serde_json::Value,
    over: &serde_json::Value,
    at: &str,
) -> std::result::Result<(), String> {
    use serde_json::Value;
    // The variant name of a serialised enum value (`{"KMeans": {...}}`).
    fn variant(v: &Value) -> Option<&str> {
        match v {
            Value::Object(m) if m.len() == 1 => {
                m.keys().next().filter(|k| k.starts_with(|c: char| c.is_ascii_uppercase()))
            }
            _ => None,
        }
        .map(String::as_str)
    }
    let (Value::Object(b), Value::Object(o)) = (&mut *base, over) else {
        *base = over.clone();
        return Ok(());
    };
    for (key, v) in o {
        let path = if at.is_empty() { key.clone() } else { format!("{at}.{key}") };
        let Some(slot) = b.get_mut(key) else {
            return Err(path);
        };
        match (variant(slot), variant(v)) {
            (Some(old), Some(new)) if old != new => *slot = v.clone(),
            _ if slot.is_object() && v.is_object() => merge_json(slot, v, &path)?,
            _ => *slot = v.clone(),
        }
    }
    Ok(())
}

/// Settings of type `T` from JSON: fields left out take `T`'s defaults, and a key that is not a
/// setting is an error naming its path (a typo would otherwise be ignored silently).
///
/// # Errors
/// The JSON error, or ``unknown setting `path` ``.
pub fn from_json_checked<T: Serialize + serde::de::DeserializeOwned + Default>(
    text: &str,
) -> std::result::Result<T, String> {
    let given: serde_json::Value = serde_json::from_str(text).map_err(|e| e.to_string())?;
    let mut base = serde_json::to_value(T::default()).map_err(|e| e.to_string())?;
    merge_json(&mut base, &given, "").map_err(|key| format!("unknown setting `{key}`"))?;
    serde_json::from_value(given).map_err(|e| e.to_string())
}

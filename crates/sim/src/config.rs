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

/// A car-like robot with four-wheel steering and a camera: its own body, drive and camera mount.
///
/// Each robot of the world has its own (`WorldConfig::robots`). The two default bodies differ in
/// motor speed, steering limit and camera tilt, as the paper's two physical robots did (section
/// 5.2 gives those differences as the reason a model identified from one robot's view does not
/// fit the other's): [`RobotConfig::shooter`] and [`RobotConfig::passer`].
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
    /// Pitch of the camera's optical axis (degrees); negative looks down. In (−90, 90).
    pub camera_tilt_deg: f32,
}

impl Default for RobotConfig {
    /// The shooter's body ([`RobotConfig::shooter`]).
    fn default() -> Self {
        Self::shooter()
    }
}

impl RobotConfig {
    /// The shooter (robot 0): 0.5 m/s, 0.35 rad steering (turning radius 0.384 m), camera tilted
    /// −26° as in the paper.
    #[must_use]
    pub fn shooter() -> Self {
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
            camera_tilt_deg: -26.0,
        }
    }

    /// The passer (robot 1): the shooter's body with a 20 % slower motor (0.4 m/s), a larger
    /// steering limit (0.40 rad: turning radius 0.329 m, so that the slower car still turns
    /// around the ball near a wall) and a camera tilted 4° further down (−30°: the top of the
    /// image is the horizon, the ball it pushes stays longer in view).
    #[must_use]
    pub fn passer() -> Self {
        Self { speed: 0.4, max_steer: 0.40, camera_tilt_deg: -30.0, ..Self::shooter() }
    }

    /// The default body of robot `i` (0 = shooter, any other = passer).
    #[must_use]
    pub fn default_for(i: usize) -> Self {
        if i == 0 { Self::shooter() } else { Self::passer() }
    }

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

/// The name of robot setting `field` for error messages: `robots[0].field`, `robots[1].field`, or
/// `robot.field` for a robot outside a world.
macro_rules! robot_field {
    ($which:expr, $field:literal) => {
        match $which {
            Some(0) => concat!("robots[0].", $field),
            Some(1) => concat!("robots[1].", $field),
            _ => concat!("robot.", $field),
        }
    };
}
pub(crate) use robot_field;

impl RobotConfig {
    /// Checks every setting; returns the first problem found, naming the field `robot.<name>`.
    pub fn validate(&self) -> Result<()> {
        self.validate_as(None)
    }

    /// As [`RobotConfig::validate`], naming the field `robots[i].<name>` for `which = Some(i)`.
    pub fn validate_as(&self, which: Option<usize>) -> Result<()> {
        positive(robot_field!(which, "length"), self.length)?;
        positive(robot_field!(which, "width"), self.width)?;
        positive(robot_field!(which, "height"), self.height)?;
        within(robot_field!(which, "mass"), self.mass, MIN_MASS, MAX_MASS)?;
        positive(robot_field!(which, "wheelbase"), self.wheelbase)?;
        positive(robot_field!(which, "speed"), self.speed)?;
        positive(robot_field!(which, "max_steer"), self.max_steer)?;
        positive(robot_field!(which, "camera_height"), self.camera_height)?;
        non_negative(robot_field!(which, "camera_forward"), self.camera_forward)?;
        if self.max_steer >= std::f32::consts::FRAC_PI_2 {
            return Err(Error::InvalidConfig {
                field: robot_field!(which, "max_steer"),
                reason: format!("must be below pi/2, got {}", self.max_steer),
            });
        }
        if !(self.camera_tilt_deg.is_finite() && self.camera_tilt_deg.abs() < 90.0) {
            return Err(Error::InvalidConfig {
                field: robot_field!(which, "camera_tilt_deg"),
                reason: format!("must be finite and in (-90, 90), got {}", self.camera_tilt_deg),
            });
        }
        Ok(())
    }
}

/// The default bodies of both robots: `[shooter, passer]`.
#[must_use]
pub fn default_robots() -> [RobotConfig; 2] {
    [RobotConfig::shooter(), RobotConfig::passer()]
}

/// Deserialises `WorldConfig::robots`: a list of exactly two objects, each merged key by key
/// into that robot's own default body, so `[{}, {"speed": 0.3}]` changes only the passer's speed
/// and keeps its other defaults. A key that is not a robot setting is an error naming it.
pub(crate) fn deserialize_robots<'de, D>(d: D) -> std::result::Result<[RobotConfig; 2], D::Error>
where
    D: serde::Deserializer<'de>,
{
    use serde::de::Error as _;
    let given = Vec::<serde_json::Value>::deserialize(d)?;
    if given.len() != 2 {
        return Err(D::Error::custom(format!(
            "robots: must list exactly 2 robots (shooter, passer), got {}",
            given.len()
        )));
    }
    let mut out = default_robots();
    for (i, (slot, over)) in out.iter_mut().zip(&given).enumerate() {
        let mut base = serde_json::to_value(&*slot).map_err(D::Error::custom)?;
        merge_json(&mut base, over, &format!("robots[{i}]"))
            .map_err(|key| D::Error::custom(format!("unknown setting `{key}`")))?;
        *slot = serde_json::from_value(base).map_err(D::Error::custom)?;
    }
    Ok(out)
}

/// Merges `over` into `base` key by key; an object of another enum variant replaces the
/// default whole. A variant may be spelt as serialised (`"KMeans"`) or in snake_case
/// (`"k_means"`): both name the same variant, so `{"tiles": {...}}` changes fields of a default
/// `{"Tiles": {...}}`. Returns the path of the first key of `over` that `base` lacks.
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
    // The only key of a one-key object: a variant name when the default is a variant.
    fn only_key(v: &Value) -> Option<&str> {
        match v {
            Value::Object(m) if m.len() == 1 => m.keys().next().map(String::as_str),
            _ => None,
        }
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
        match (variant(slot).map(str::to_owned), only_key(v)) {
            (Some(old), Some(new)) if old == new => merge_json(slot, v, &path)?,
            (Some(old), Some(new)) if same_variant(&old, new) => {
                let inner = &v[new];
                merge_json(&mut slot[old.as_str()], inner, &format!("{path}.{new}"))?;
            }
            (Some(_), Some(_)) => *slot = v.clone(),
            _ if slot.is_object() && v.is_object() => merge_json(slot, v, &path)?,
            _ => *slot = v.clone(),
        }
    }
    Ok(())
}

/// Whether two spellings name the same enum variant: `KMeans`, `k_means` and `kmeans` do.
#[must_use]
pub fn same_variant(a: &str, b: &str) -> bool {
    let fold = |s: &str| -> String {
        s.chars().filter(|&c| c != '_').map(|c| c.to_ascii_lowercase()).collect()
    };
    fold(a) == fold(b)
}

/// Why settings given as JSON were refused: the path of the setting when one is to blame.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct JsonConfigError {
    /// The setting's path (`learn.episodez`) when one is to blame.
    pub field: Option<String>,
    /// Whether `field` is a key that is not a setting (else a setting with a wrong value).
    pub unknown_key: bool,
    /// What is wrong, naming the setting.
    pub message: String,
}

impl std::fmt::Display for JsonConfigError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for JsonConfigError {}

/// Settings of type `T` from JSON merged into `base` key by key ([`merge_json`]): a nested
/// setting left out keeps its value in `base` (not the bare default of its type), a key that
/// is not a setting is an error naming its path.
///
/// # Errors
/// The JSON error, ``unknown setting `path` ``, or ``path: what is wrong`` for a wrong value
/// (`field` is the path in both).
pub fn from_json_onto<T: Serialize + serde::de::DeserializeOwned>(
    base: &T,
    text: &str,
) -> std::result::Result<T, JsonConfigError> {
    let plain = |message: String| JsonConfigError { field: None, unknown_key: false, message };
    let given: serde_json::Value = serde_json::from_str(text).map_err(|e| plain(e.to_string()))?;
    if !given.is_object() {
        return Err(plain("the settings must be a JSON object".into()));
    }
    let mut merged = serde_json::to_value(base).map_err(|e| plain(e.to_string()))?;
    merge_json(&mut merged, &given, "").map_err(|key| JsonConfigError {
        message: format!("unknown setting `{key}`"),
        field: Some(key),
        unknown_key: true,
    })?;
    serde_path_to_error::deserialize(merged).map_err(|e| {
        // The message names the path whenever it is known (`table2.seeds: invalid type ...`).
        let message = e.to_string();
        let field = (message != e.inner().to_string()).then(|| e.path().to_string());
        JsonConfigError { field, unknown_key: false, message }
    })
}

/// Settings of type `T` from JSON: fields left out take `T`'s defaults ([`from_json_onto`]
/// onto `T::default()`), and a key that is not a setting is an error naming its path (a typo
/// would otherwise be ignored silently).
///
/// # Errors
/// As [`from_json_onto`].
pub fn from_json_checked<T: Serialize + serde::de::DeserializeOwned + Default>(
    text: &str,
) -> std::result::Result<T, String> {
    from_json_onto(&T::default(), text).map_err(|e| e.message)
}

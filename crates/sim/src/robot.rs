//! The four-wheel-steering car and its seven actions.
//!
//! Each robot of the paper is a car whose front and rear wheels steer by the same angle in
//! opposite directions. With front steering angle δ and wheelbase L, the instantaneous centre of
//! rotation lies on the line through the robot centre perpendicular to the heading, at distance
//! R = L / (2 tan δ), so the yaw rate is ω = 2 v tan(δ) / L for forward speed v, and the robot centre
//! has no lateral velocity.
//!
//! An action is the paper's input u = (v, φ) with v, φ ∈ {−1, 0, 1}: the forward speed is
//! `v · RobotConfig::speed` and the front steering angle is δ = `φ · RobotConfig::max_steer`.
//!
//! # Steering sign convention
//!
//! φ = +1 ([`Steer::Left`]) turns the wheels to the left, exactly like a car's steering wheel. Driving
//! forward with the wheels turned left turns the heading counter-clockwise (ω > 0). Driving
//! *backward* with the wheels turned left turns the heading clockwise (ω < 0): the robot backs
//! along the same left-hand circle, as a car reversing with the steering wheel turned left does. In
//! both cases the centre of rotation is on the robot's left. The formula ω = 2 v tan(δ) / L covers
//! all cases with signed v.

use serde::{Deserialize, Serialize};

use crate::config::RobotConfig;
use crate::scene::Pose2;

/// The sign of the drive speed, the paper's v ∈ {−1, 0, 1}.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Drive {
    /// v = −1.
    #[serde(alias = "backward")]
    Backward,
    /// v = 0.
    #[serde(alias = "stopped")]
    Stopped,
    /// v = +1.
    #[serde(alias = "forward")]
    Forward,
}

/// The steering direction, the paper's φ ∈ {−1, 0, 1} (+1 = wheels turned left).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Steer {
    /// φ = −1: front wheels turned right (clockwise), rear wheels left.
    #[serde(alias = "right")]
    Right,
    /// φ = 0.
    #[serde(alias = "straight")]
    Straight,
    /// φ = +1: front wheels turned left (counter-clockwise), rear wheels right.
    #[serde(alias = "left")]
    Left,
}

/// One of the seven motor commands of a robot.
///
/// A stopped car does not turn whatever its steering, so v = 0 with φ ≠ 0 is the same as
/// [`Action::Stop`]; that is why there are 7 actions and not 9.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Action {
    /// v = 0, φ = 0.
    #[serde(alias = "stop")]
    Stop,
    /// v = +1, φ = +1.
    #[serde(alias = "forward_left")]
    ForwardLeft,
    /// v = +1, φ = 0.
    #[serde(alias = "forward")]
    Forward,
    /// v = +1, φ = −1.
    #[serde(alias = "forward_right")]
    ForwardRight,
    /// v = −1, φ = +1 (wheels left; the heading turns clockwise, see the module docs).
    #[serde(alias = "backward_left")]
    BackwardLeft,
    /// v = −1, φ = 0.
    #[serde(alias = "backward")]
    Backward,
    /// v = −1, φ = −1 (wheels right; the heading turns counter-clockwise).
    #[serde(alias = "backward_right")]
    BackwardRight,
}

impl Action {
    /// All actions, in the order of [`Action::index`].
    pub const ALL: [Action; 7] = [
        Action::Stop,
        Action::ForwardLeft,
        Action::Forward,
        Action::ForwardRight,
        Action::BackwardLeft,
        Action::Backward,
        Action::BackwardRight,
    ];

    /// The number of actions.
    pub const COUNT: usize = 7;

    /// Position of this action in [`Action::ALL`], in `0..7`.
    #[must_use]
    pub const fn index(self) -> usize {
        match self {
            Action::Stop => 0,
            Action::ForwardLeft => 1,
            Action::Forward => 2,
            Action::ForwardRight => 3,
            Action::BackwardLeft => 4,
            Action::Backward => 5,
            Action::BackwardRight => 6,
        }
    }

    /// The action at position `i` of [`Action::ALL`], or `None` if `i >= 7`.
    #[must_use]
    pub const fn from_index(i: usize) -> Option<Action> {
        if i < Self::COUNT { Some(Self::ALL[i]) } else { None }
    }

    /// The action with drive `drive` and steering `steer` (any steering with
    /// [`Drive::Stopped`] gives [`Action::Stop`]).
    #[must_use]
    pub const fn from_parts(drive: Drive, steer: Steer) -> Action {
        match (drive, steer) {
            (Drive::Stopped, _) => Action::Stop,
            (Drive::Forward, Steer::Left) => Action::ForwardLeft,
            (Drive::Forward, Steer::Straight) => Action::Forward,
            (Drive::Forward, Steer::Right) => Action::ForwardRight,
            (Drive::Backward, Steer::Left) => Action::BackwardLeft,
            (Drive::Backward, Steer::Straight) => Action::Backward,
            (Drive::Backward, Steer::Right) => Action::BackwardRight,
        }
    }

    /// The drive part of the action.
    #[must_use]
    pub const fn drive(self) -> Drive {
        match self {
            Action::Stop => Drive::Stopped,
            Action::ForwardLeft | Action::Forward | Action::ForwardRight => Drive::Forward,
            Action::BackwardLeft | Action::Backward | Action::BackwardRight => Drive::Backward,
        }
    }

    /// The steering part of the action.
    #[must_use]
    pub const fn steer(self) -> Steer {
        match self {
            Action::Stop | Action::Forward | Action::Backward => Steer::Straight,
            Action::ForwardLeft | Action::BackwardLeft => Steer::Left,
            Action::ForwardRight | Action::BackwardRight => Steer::Right,
        }
    }

    /// The paper's input vector u = (v, φ), each in {−1, 0, 1}.
    #[must_use]
    pub const fn input(self) -> [f64; 2] {
        let v = match self.drive() {
            Drive::Backward => -1.0,
            Drive::Stopped => 0.0,
            Drive::Forward => 1.0,
        };
        let phi = match self.steer() {
            Steer::Right => -1.0,
            Steer::Straight => 0.0,
            Steer::Left => 1.0,
        };
        [v, phi]
    }

    /// Commanded forward speed (m/s) and yaw rate (rad/s) of a robot with configuration `cfg`.
    #[must_use]
    pub fn velocity(self, cfg: &RobotConfig) -> (f32, f32) {
        let [v, phi] = self.input();
        let speed = v as f32 * cfg.speed;
        let delta = phi as f32 * cfg.max_steer;
        let omega = 2.0 * speed * delta.tan() / cfg.wheelbase;
        (speed, omega)
    }
}

/// Wraps an angle to (−π, π].
#[must_use]
pub fn wrap_angle(a: f32) -> f32 {
    use std::f32::consts::{PI, TAU};
    let mut w = a % TAU;
    if w <= -PI {
        w += TAU;
    } else if w > PI {
        w -= TAU;
    }
    w
}

/// The displacement (dx, dy) in the world frame and the heading change of a car starting at heading
/// `heading` that drives at forward speed `speed` and yaw rate `omega` for `dt`, exactly along its
/// arc.
#[must_use]
pub fn arc_displacement(heading: f32, speed: f32, omega: f32, dt: f32) -> (f32, f32, f32) {
    let dtheta = omega * dt;
    // The chord of the arc has length 2 (v/ω) sin(ωdt/2) and points along heading + ωdt/2.
    let half = 0.5 * dtheta;
    let chord = if half.abs() < 1e-6 {
        speed * dt * (1.0 - half * half / 6.0)
    } else {
        2.0 * speed * half.sin() / omega
    };
    let dir = heading + half;
    (chord * dir.cos(), chord * dir.sin(), dtheta)
}

/// Pure kinematics of the car: the pose after driving `action` for `dt` from `pose` on an empty
/// floor (no walls, no contacts). The heading of the result is wrapped to (−π, π].
///
/// The world uses the same arc for its commanded velocities, so on an empty field it follows this
/// model to floating-point accuracy.
#[must_use]
pub fn car_step(pose: Pose2, action: Action, cfg: &RobotConfig, dt: f32) -> Pose2 {
    let (speed, omega) = action.velocity(cfg);
    let (dx, dy, dtheta) = arc_displacement(pose.heading, speed, omega, dt);
    Pose2::new(pose.x + dx, pose.y + dy, wrap_angle(pose.heading + dtheta))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn index_round_trip() {
        for (i, a) in Action::ALL.iter().enumerate() {
            assert_eq!(a.index(), i);
            assert_eq!(Action::from_index(i), Some(*a));
            assert_eq!(Action::from_parts(a.drive(), a.steer()), *a);
        }
        assert_eq!(Action::from_index(7), None);
        assert_eq!(Action::from_parts(Drive::Stopped, Steer::Left), Action::Stop);
    }

    #[test]
    fn inputs_are_distinct_and_in_range() {
        let mut seen = Vec::new();
        for a in Action::ALL {
            let u = a.input();
            assert!(u.iter().all(|&c| c == -1.0 || c == 0.0 || c == 1.0));
            assert!(!seen.contains(&u));
            seen.push(u);
        }
        assert_eq!(Action::ForwardLeft.input(), [1.0, 1.0]);
        assert_eq!(Action::BackwardRight.input(), [-1.0, -1.0]);
    }

    #[test]
    fn steering_signs() {
        let cfg = RobotConfig::default();
        let (v, w) = Action::ForwardLeft.velocity(&cfg);
        assert!(v > 0.0 && w > 0.0);
        let (v, w) = Action::BackwardLeft.velocity(&cfg);
        assert!(v < 0.0 && w < 0.0);
        let (v, w) = Action::BackwardRight.velocity(&cfg);
        assert!(v < 0.0 && w > 0.0);
        let expected = cfg.speed / cfg.turning_radius();
        assert!((Action::ForwardRight.velocity(&cfg).1 + expected).abs() < 1e-6);
    }

    #[test]
    fn wrap_angle_range() {
        use std::f32::consts::PI;
        for k in -20..=20 {
            let a = k as f32 * 0.7;
            let w = wrap_angle(a);
            assert!(w > -PI - 1e-6 && w <= PI + 1e-6, "{a} -> {w}");
            let d = a - w;
            assert!((d - (d / (2.0 * PI)).round() * 2.0 * PI).abs() < 1e-4);
        }
    }
}

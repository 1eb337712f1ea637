//! The camera: configuration checks, projection, rasterized content, noise and determinism.

use cvasoccer_sim::Error;
use cvasoccer_sim::camera::{
    BALL_RGB, Camera, CameraConfig, FLOOR_RGB, Frame, GOAL_RGB, NoiseMode, SKY_RGB, WALL_RGB,
};
use cvasoccer_sim::config::{BallConfig, FieldConfig, RobotConfig};
use cvasoccer_sim::scene::{Pose2, Scene};
use rand::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn scene(ball: [f32; 2], poses: &[Pose2]) -> Scene {
    Scene::new(
        &FieldConfig::default(),
        &BallConfig::default(),
        &RobotConfig::default(),
        ball,
        poses,
    )
}

fn camera(noise: NoiseMode) -> Camera {
    Camera::new(&CameraConfig { noise, ..CameraConfig::default() }, &RobotConfig::default())
        .unwrap()
}

/// FNV-1a over the bytes of a frame.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes
        .iter()
        .fold(0xcbf2_9ce4_8422_2325, |h, &b| (h ^ u64::from(b)).wrapping_mul(0x1000_0000_01b3))
}

fn invalid_field(cfg: &CameraConfig) -> &'static str {
    match Camera::new(cfg, &RobotConfig::default()) {
        Err(Error::InvalidConfig { field, .. }) => field,
        other => panic!("expected InvalidConfig, got {other:?}"),
    }
}

#[test]
fn bad_configs_are_rejected_with_the_field_named() {
    let d = CameraConfig::default();
    assert!(d.validate().is_ok());
    assert_eq!(invalid_field(&CameraConfig { width: 0, ..d.clone() }), "camera.width");
    assert_eq!(invalid_field(&CameraConfig { height: 0, ..d.clone() }), "camera.height");
    assert_eq!(invalid_field(&CameraConfig { hfov_deg: 180.0, ..d.clone() }), "camera.hfov_deg");
    assert_eq!(invalid_field(&CameraConfig { hfov_deg: 0.0, ..d.clone() }), "camera.hfov_deg");
    assert_eq!(invalid_field(&CameraConfig { vfov_deg: f32::NAN, ..d.clone() }), "camera.vfov_deg");
    assert_eq!(invalid_field(&CameraConfig { near: 0.0, ..d.clone() }), "camera.near");
    assert_eq!(
        invalid_field(&CameraConfig { pixel_noise: -1.0, ..d.clone() }),
        "camera.pixel_noise"
    );
    assert_eq!(
        invalid_field(&CameraConfig { colour_jitter: 1.5, ..d.clone() }),
        "camera.colour_jitter"
    );
    let bad_robot = RobotConfig { camera_height: f32::NAN, ..RobotConfig::default() };
    assert!(matches!(Camera::new(&d, &bad_robot), Err(Error::InvalidConfig { .. })));
    let bad_tilt = RobotConfig { camera_tilt_deg: f32::INFINITY, ..RobotConfig::default() };
    assert!(matches!(
        Camera::new(&d, &bad_tilt),
        Err(Error::InvalidConfig { field: "robot.camera_tilt_deg", .. })
    ));
}

#[test]
fn config_round_trips_through_json() {
    let cfg = CameraConfig { noise: NoiseMode::Real, width: 80, ..CameraConfig::default() };
    let text = serde_json::to_string(&cfg).unwrap();
    let back: CameraConfig = serde_json::from_str(&text).unwrap();
    assert_eq!(back, cfg);
    let partial: CameraConfig = serde_json::from_str(r#"{"width": 64}"#).unwrap();
    assert_eq!(partial.width, 64);
    assert_eq!(partial.height, 120);
}

#[test]
fn intrinsics_follow_the_field_of_view() {
    let cam = camera(NoiseMode::Sim);
    let (fx, fy, cx, cy) = cam.intrinsics();
    assert!((fx - 80.0 / 33.5f32.to_radians().tan()).abs() < 1e-3, "fx {fx}");
    assert!((fy - 60.0 / 30.0f32.to_radians().tan()).abs() < 1e-3, "fy {fy}");
    assert_eq!((cx, cy), (80.0, 60.0));
}

#[test]
fn projection_of_known_points() {
    let cam = camera(NoiseMode::Sim);
    let robot = RobotConfig::default();
    let pose = Pose2::new(0.5, -0.2, 0.7);
    let o = cam.position(&pose);
    assert!((o[0] - (0.5 + robot.camera_forward * 0.7f32.cos())).abs() < 1e-6);
    assert!((o[2] - robot.camera_height).abs() < 1e-6);
    // A point on the optical axis lands on the principal point.
    let t = 26.0f32.to_radians();
    let d = 1.3;
    let p =
        [o[0] + d * t.cos() * 0.7f32.cos(), o[1] + d * t.cos() * 0.7f32.sin(), o[2] - d * t.sin()];
    let q = cam.project(&pose, p).unwrap();
    assert!((q[0] - 80.0).abs() < 1e-3 && (q[1] - 60.0).abs() < 1e-3, "{q:?}");
    // A far point at camera height, straight ahead, lies on the horizon row cy - fy tan(26 deg).
    let (_, fy, _, cy) = cam.intrinsics();
    let far = [o[0] + 100.0 * 0.7f32.cos(), o[1] + 100.0 * 0.7f32.sin(), o[2]];
    let h = cam.project(&pose, far).unwrap();
    assert!((h[1] - (cy - fy * t.tan())).abs() < 1e-2, "{h:?}");
    assert!((h[0] - 80.0).abs() < 1e-2);
    // Points to the robot's left appear on the image left; behind the camera: none.
    let left = [
        o[0] + 1.0 * 0.7f32.cos() - 0.3 * 0.7f32.sin(),
        o[1] + 1.0 * 0.7f32.sin() + 0.3 * 0.7f32.cos(),
        0.0,
    ];
    assert!(cam.project(&pose, left).unwrap()[0] < 80.0);
    let behind = [o[0] - 0.5 * 0.7f32.cos(), o[1] - 0.5 * 0.7f32.sin(), 0.0];
    assert!(cam.project(&pose, behind).is_none());
}

#[test]
fn rendered_colours_are_where_the_geometry_says() {
    let mut cam = camera(NoiseMode::Sim);
    let viewer = Pose2::new(-1.0, 0.0, 0.0);
    let s = scene([0.0, 0.3], &[viewer, Pose2::new(-1.8, 1.3, 0.0)]);
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let frame = cam.render(&s, 0, &mut rng).unwrap().clone();
    let at = |p: [f32; 2]| frame.pixel(p[0] as usize, p[1] as usize).unwrap();
    // Ball centre: red, shaded between the ambient and full colour.
    let b = cam.project(&viewer, [0.0, 0.3, 0.1]).unwrap();
    let px = at(b);
    assert!(px[0] >= (f32::from(BALL_RGB[0]) * 0.6) as u8 && px[1] <= BALL_RGB[1], "{px:?}");
    // The goal centre is blue, the floor between the viewer and the ball is green.
    let g = cam.project(&viewer, [2.0, 0.0, 0.2]).unwrap();
    assert_eq!(at(g), GOAL_RGB);
    let f = cam.project(&viewer, [-0.3, -0.2, 0.0]).unwrap();
    assert_eq!(at(f), FLOOR_RGB);
    // A point on the far wall, and the sky above everything.
    let w = cam.project(&viewer, [2.0, -0.9, 0.07]).unwrap();
    assert_eq!(at(w), WALL_RGB);
    assert_eq!(frame.pixel(2, 0).unwrap(), SKY_RGB);
    // Inverse depth at the ball centre: 1 / (depth of the ball's front surface along the axis).
    let k = (b[1] as usize) * 160 + b[0] as usize;
    let inv = cam.inverse_depth()[k];
    let z_centre = 1.0 / inv;
    let o = cam.position(&viewer);
    let dist = ((0.0 - o[0]).powi(2) + 0.3f32.powi(2) + (0.1 - o[2]).powi(2)).sqrt();
    assert!(z_centre > 0.7 * (dist - 0.1) && z_centre < dist, "z {z_centre} dist {dist}");
}

#[test]
fn bad_viewer_and_non_finite_scene_are_errors() {
    let mut cam = camera(NoiseMode::Sim);
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let s = scene([0.0, 0.0], &[Pose2::new(-1.0, 0.0, 0.0)]);
    assert!(matches!(
        cam.render(&s, 1, &mut rng),
        Err(Error::InvalidConfig { field: "viewer", .. })
    ));
    let mut bad = s.clone();
    bad.ball.x = f32::NAN;
    assert!(cam.render(&bad, 0, &mut rng).is_err());
    let mut bad = s.clone();
    bad.robots[0].pose.heading = f32::INFINITY;
    assert!(cam.render(&bad, 0, &mut rng).is_err());
    // The unchecked path never panics on garbage.
    let frame = cam.render_from(&bad, &Pose2::new(f32::NAN, 0.0, 0.0), None, &mut rng);
    assert_eq!(frame.rgb.len(), 160 * 120 * 3);
}

#[test]
fn near_plane_clipping_close_to_walls_and_robots() {
    let mut cam = camera(NoiseMode::Sim);
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    // Close to the side wall: the wall fills the image centre, the sky shows above it.
    let viewer = Pose2::new(0.0, -1.0, -std::f32::consts::FRAC_PI_2);
    let s = scene([1.5, 1.0], &[viewer, Pose2::new(-1.8, 1.3, 0.0)]);
    let frame = cam.render(&s, 0, &mut rng).unwrap();
    assert_eq!(frame.pixel(80, 60).unwrap(), WALL_RGB);
    assert_eq!(frame.pixel(80, 2).unwrap(), SKY_RGB);
    assert_eq!(frame.pixel(80, 119).unwrap(), FLOOR_RGB);
    // Nose at the goal: the panel extends past both image sides and the top.
    let viewer = Pose2::new(1.6, 0.0, 0.0);
    let s = scene([-1.5, 1.0], &[viewer, Pose2::new(-1.8, 1.3, 0.0)]);
    let frame = cam.render(&s, 0, &mut rng).unwrap();
    for (x, y) in [(0, 0), (159, 0), (80, 40), (0, 60), (159, 60)] {
        assert_eq!(frame.pixel(x, y).unwrap(), GOAL_RGB, "pixel ({x}, {y})");
    }
    assert_eq!(frame.pixel(80, 119).unwrap(), FLOOR_RGB);
    // Another robot straddling the near plane right in front: yellow at the bottom centre, and its
    // top face never covers the sky above the horizon.
    let viewer = Pose2::new(-1.0, 0.0, 0.0);
    let s = scene([1.5, 1.0], &[viewer, Pose2::new(-0.7, 0.0, 0.3)]);
    let frame = cam.render(&s, 0, &mut rng).unwrap();
    let px = frame.pixel(80, 115).unwrap();
    assert!(px[0] > 150 && px[1] > 130 && px[2] < 60, "{px:?}");
    assert_eq!(frame.pixel(80, 0).unwrap(), SKY_RGB);
}

#[test]
fn field_lines_are_drawn_when_enabled() {
    let mut cam = camera(NoiseMode::Sim);
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let viewer = Pose2::new(-1.0, 0.0, 0.0);
    let mut s = scene([1.5, 1.0], &[viewer, Pose2::new(-1.8, 1.3, 0.0)]);
    let p = cam.project(&viewer, [0.0, 0.4, 0.0]).unwrap();
    let before = cam.render(&s, 0, &mut rng).unwrap().pixel(p[0] as usize, p[1] as usize);
    assert_eq!(before, Some(FLOOR_RGB));
    s.field.field_lines = true;
    let after = cam.render(&s, 0, &mut rng).unwrap().pixel(p[0] as usize, p[1] as usize);
    assert_eq!(after, Some(cvasoccer_sim::camera::LINE_RGB));
}

#[test]
fn sim_frames_are_pinned_and_draw_nothing_from_the_rng() {
    let mut cam = camera(NoiseMode::Sim);
    let s = scene([0.1, 0.2], &[Pose2::new(-1.0, 0.1, 0.05), Pose2::new(1.0, -0.8, 2.76)]);
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let first = cam.render(&s, 0, &mut rng).unwrap().clone();
    let ptr = cam.frame().rgb.as_ptr();
    assert_eq!(rng.next_u64(), ChaCha8Rng::seed_from_u64(42).next_u64());
    let mut other = ChaCha8Rng::seed_from_u64(7);
    let second = cam.render(&s, 0, &mut other).unwrap();
    assert_eq!(second, &first);
    // The frame buffer is reused, not reallocated.
    assert_eq!(second.rgb.as_ptr(), ptr);
    assert_eq!(fnv1a(&first.rgb), GOLDEN_SIM);
    let passer = cam.render(&s, 1, &mut rng).unwrap();
    assert_eq!(fnv1a(&passer.rgb), GOLDEN_SIM_PASSER);
}

/// FNV-1a of pinned frames; a change means the rendered pixels changed.
const GOLDEN_SIM: u64 = 13774615355378849452;
const GOLDEN_SIM_PASSER: u64 = 10345890364857643846;
const GOLDEN_REAL: u64 = 15978423633835375871;

#[test]
fn real_frames_depend_only_on_the_seed() {
    let mut cam = camera(NoiseMode::Real);
    let s = scene([0.1, 0.2], &[Pose2::new(-1.0, 0.1, 0.05), Pose2::new(1.0, -0.8, 2.76)]);
    let a = cam.render(&s, 0, &mut ChaCha8Rng::seed_from_u64(3)).unwrap().clone();
    let b = cam.render(&s, 0, &mut ChaCha8Rng::seed_from_u64(3)).unwrap().clone();
    let c = cam.render(&s, 0, &mut ChaCha8Rng::seed_from_u64(4)).unwrap().clone();
    assert_eq!(a, b);
    assert_ne!(a, c);
    assert_eq!(fnv1a(&a.rgb), GOLDEN_REAL);
    // Noise is small: the mean absolute difference from the clean frame is a few levels.
    let mut sim = camera(NoiseMode::Sim);
    let clean = sim.render(&s, 0, &mut ChaCha8Rng::seed_from_u64(3)).unwrap();
    let mad = a.rgb.iter().zip(&clean.rgb).map(|(&x, &y)| f64::from(x.abs_diff(y))).sum::<f64>()
        / a.rgb.len() as f64;
    assert!(mad > 1.0 && mad < 15.0, "mean abs difference {mad}");
}

#[test]
fn frames_are_checked() {
    assert!(Frame::new(2, 2, vec![0; 12]).is_ok());
    assert!(Frame::new(2, 2, vec![0; 11]).is_err());
    assert!(Frame::new(0, 2, vec![]).is_err());
    assert!(Frame::new(usize::MAX, 2, vec![]).is_err());
    let f = Frame::new(2, 1, vec![1, 2, 3, 4, 5, 6]).unwrap();
    assert_eq!(f.pixel(1, 0), Some([4, 5, 6]));
    assert_eq!(f.pixel(2, 0), None);
}

//! The fused path (the camera paints the pixels' colour classes, the vision measures them) against
//! the image path (render the RGB frame, classify and measure it): the same labels pixel for pixel
//! and the same features bit for bit, over random views and under vision settings that take the
//! fused path's every branch (a floor that is not background, a ball whose dark side is not ball,
//! field lines, the real noise mode).

use cvasoccer_sim::camera::{Camera, CameraConfig, NoiseMode};
use cvasoccer_sim::config::{BallConfig, FieldConfig, RobotConfig};
use cvasoccer_sim::perception::{Eye, SoccerConfig};
use cvasoccer_sim::scene::{Pose2, Scene};
use cvasoccer_sim::vision::{ColourLut, HsvRange, Vision, VisionConfig};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A random scene: the viewer anywhere on the field, the other robot and the ball often just in
/// front of it (close enough to fill the view or to cross the near plane); with `beyond`, those
/// two may also stand up to half a metre behind the walls (where the walls hide them).
fn random_scene(rng: &mut ChaCha8Rng, field: &FieldConfig, beyond: bool) -> Scene {
    let (hl, hw) = (field.length / 2.0 - 0.1, field.width / 2.0 - 0.1);
    let inside = |rng: &mut ChaCha8Rng| [rng.random_range(-hl..hl), rng.random_range(-hw..hw)];
    let v = inside(rng);
    let reach = if beyond { 0.6 } else { 0.0 };
    let (hl, hw) = (hl + reach, hw + reach);
    let inside = |rng: &mut ChaCha8Rng| [rng.random_range(-hl..hl), rng.random_range(-hw..hw)];
    let heading = rng.random_range(-std::f32::consts::PI..std::f32::consts::PI);
    let ahead = |rng: &mut ChaCha8Rng, lo: f32, hi: f32| {
        let d = rng.random_range(lo..hi);
        let side = rng.random_range(-0.5..0.5) * d;
        let (s, c) = heading.sin_cos();
        [(v[0] + d * c - side * s).clamp(-hl, hl), (v[1] + d * s + side * c).clamp(-hw, hw)]
    };
    let other = if rng.random_bool(0.5) { ahead(rng, 0.25, 1.5) } else { inside(rng) };
    let ball = if rng.random_bool(0.6) { ahead(rng, 0.0, 1.2) } else { inside(rng) };
    let other_heading = rng.random_range(-3.0..3.0);
    Scene::new(
        field,
        &BallConfig::default(),
        &RobotConfig::default(),
        ball,
        &[Pose2::new(v[0], v[1], heading), Pose2::new(other[0], other[1], other_heading)],
    )
}

fn check(vision_config: &VisionConfig, field: &FieldConfig, noise: NoiseMode, seed: u64) {
    check_scenes(vision_config, field, noise, seed, false);
}

fn check_scenes(
    vision_config: &VisionConfig,
    field: &FieldConfig,
    noise: NoiseMode,
    seed: u64,
    beyond: bool,
) {
    let robot = RobotConfig::default();
    let camera_config = CameraConfig { noise, ..CameraConfig::default() };
    let mut image_camera = Camera::new(&camera_config, &robot).unwrap();
    let mut label_camera = Camera::new(&camera_config, &robot).unwrap();
    let mut image_vision = Vision::new(vision_config).unwrap();
    let mut label_vision = Vision::new(vision_config).unwrap();
    let soccer_config = SoccerConfig {
        camera: camera_config.clone(),
        vision: vision_config.clone(),
        ..SoccerConfig::default()
    };
    let mut eye = Eye::new(&soccer_config, 0, seed).unwrap();
    let mut eye_rng = ChaCha8Rng::seed_from_u64(seed);
    let lut = ColourLut::new(vision_config);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut seen_ball, mut seen_robot) = (0, 0);
    for k in 0..400 {
        let scene = random_scene(&mut rng, field, beyond);
        let viewer = k % 2;
        let (mut a, mut b) =
            (ChaCha8Rng::seed_from_u64(k as u64), ChaCha8Rng::seed_from_u64(k as u64));
        let frame = image_camera.render(&scene, viewer, &mut a).unwrap().clone();
        let labels = label_camera.render_labels(&scene, viewer, &lut, &mut b).unwrap().to_vec();
        let (pixels, _) = frame.rgb.as_chunks::<3>();
        for (p, (&px, &l)) in pixels.iter().zip(&labels).enumerate() {
            assert_eq!(l, lut.get(px) as u8, "view {k}, pixel {p} of colour {px:?}");
        }
        // Both paths drew the same numbers from the generator.
        assert_eq!(a.random::<u64>(), b.random::<u64>(), "view {k}");
        let want = image_vision.process(&frame).unwrap();
        let got = label_vision.process_labels(frame.width, frame.height, &labels).unwrap();
        assert_eq!(want.as_array().map(f32::to_bits), got.as_array().map(f32::to_bits), "view {k}");
        assert_eq!(image_vision.labels(), label_vision.labels(), "view {k}");
        // An eye gives the features of the image path, and the image itself on request.
        let expected = image_camera.render(&scene, viewer, &mut eye_rng).unwrap().clone();
        let features = eye.observe(&scene, viewer).unwrap();
        let want = image_vision.process(&expected).unwrap();
        assert_eq!(want.as_array().map(f32::to_bits), features.as_array().map(f32::to_bits));
        assert_eq!(eye.vision().labels(), image_vision.labels(), "view {k}");
        assert_eq!(eye.frame(), &expected, "view {k}");
        seen_ball += usize::from(want.ball_visible);
        seen_robot += usize::from(want.robot_visible);
    }
    assert!(
        seen_ball > 100 && seen_robot > 100,
        "ball in {seen_ball}, robot in {seen_robot} views"
    );
}

#[test]
fn fused_path_matches_the_image_path() {
    check(&VisionConfig::default(), &FieldConfig::default(), NoiseMode::Sim, 1);
}

#[test]
fn fused_path_matches_with_field_lines_and_in_real_mode() {
    let lines = FieldConfig { field_lines: true, ..FieldConfig::default() };
    check(&VisionConfig::default(), &lines, NoiseMode::Sim, 2);
    check(&VisionConfig::default(), &FieldConfig::default(), NoiseMode::Real, 3);
}

#[test]
fn fused_path_matches_when_the_floor_is_an_object_colour() {
    // Green (the floor, hue about 130°) counted as a robot: the floor is painted row by row.
    let robot = HsvRange { hue_min_deg: 35.0, hue_max_deg: 150.0, sat_min: 0.5, val_min: 0.3 };
    let vision = VisionConfig { robot, ..VisionConfig::default() };
    check(&vision, &FieldConfig::default(), NoiseMode::Sim, 4);
}

#[test]
fn fused_path_matches_when_the_ball_shades_differ_in_class() {
    // The unlit side of the ball too dark to be ball: every ball pixel is looked up.
    let mut vision = VisionConfig::default();
    vision.ball.val_min = 0.7;
    check(&vision, &FieldConfig::default(), NoiseMode::Sim, 5);
}

#[test]
fn fused_path_matches_with_bodies_behind_the_walls() {
    // The walls' depth hides what stands behind them.
    check_scenes(&VisionConfig::default(), &FieldConfig::default(), NoiseMode::Sim, 6, true);
    let lines = FieldConfig { field_lines: true, ..FieldConfig::default() };
    check_scenes(&VisionConfig::default(), &lines, NoiseMode::Sim, 7, true);
}

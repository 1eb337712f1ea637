//! Features from rendered frames against ground truth from projecting the true 3-D geometry.

use cvasoccer_sim::camera::{Camera, CameraConfig, NoiseMode};
use cvasoccer_sim::config::{BallConfig, FieldConfig, RobotConfig};
use cvasoccer_sim::scene::{Pose2, Scene};
use cvasoccer_sim::vision::{Features, Vision, VisionConfig};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Far away behind everything, used to park a robot or the ball out of view.
const PARKED: Pose2 = Pose2::new(-1.8, 1.3, 0.0);

fn scene(ball: [f32; 2], viewer: Pose2, other: Pose2) -> Scene {
    Scene::new(
        &FieldConfig::default(),
        &BallConfig::default(),
        &RobotConfig::default(),
        ball,
        &[viewer, other],
    )
}

fn camera(noise: NoiseMode) -> Camera {
    Camera::new(&CameraConfig { noise, ..CameraConfig::default() }, &RobotConfig::default())
        .unwrap()
}

fn features(cam: &mut Camera, scene: &Scene, seed: u64) -> Features {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let frame = cam.render(scene, 0, &mut rng).unwrap().clone();
    Vision::new(&VisionConfig::default()).unwrap().process(&frame).unwrap()
}

/// Shoelace area and centroid of a simple polygon.
fn polygon_area_centroid(p: &[[f32; 2]]) -> (f32, [f32; 2]) {
    let (mut a, mut cx, mut cy) = (0.0f64, 0.0f64, 0.0f64);
    for k in 0..p.len() {
        let (x0, y0) = (f64::from(p[k][0]), f64::from(p[k][1]));
        let q = p[(k + 1) % p.len()];
        let (x1, y1) = (f64::from(q[0]), f64::from(q[1]));
        let c = x0 * y1 - x1 * y0;
        a += c;
        cx += (x0 + x1) * c;
        cy += (y0 + y1) * c;
    }
    ((a / 2.0).abs() as f32, [(cx / (3.0 * a)) as f32, (cy / (3.0 * a)) as f32])
}

/// The projected outline of the ball: the projection of the sphere's contour circle.
fn ball_outline(cam: &Camera, viewer: &Pose2, scene: &Scene) -> Vec<[f32; 2]> {
    let o = cam.position(viewer);
    let r = scene.ball.radius;
    let c = [scene.ball.x, scene.ball.y, r];
    let d = [c[0] - o[0], c[1] - o[1], c[2] - o[2]];
    let l2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    let k = 1.0 - r * r / l2;
    let centre = [o[0] + d[0] * k, o[1] + d[1] * k, o[2] + d[2] * k];
    let rho = r * k.sqrt();
    let l = l2.sqrt();
    let n = [d[0] / l, d[1] / l, d[2] / l];
    // u = n x z (horizontal), v = n x u.
    let u = {
        let u = [n[1], -n[0], 0.0];
        let m = (u[0] * u[0] + u[1] * u[1]).sqrt();
        [u[0] / m, u[1] / m, 0.0]
    };
    let v = [n[1] * u[2] - n[2] * u[1], n[2] * u[0] - n[0] * u[2], n[0] * u[1] - n[1] * u[0]];
    (0..512)
        .map(|s| {
            let t = s as f32 / 512.0 * std::f32::consts::TAU;
            let (st, ct) = t.sin_cos();
            let p = [
                centre[0] + rho * (ct * u[0] + st * v[0]),
                centre[1] + rho * (ct * u[1] + st * v[1]),
                centre[2] + rho * (ct * u[2] + st * v[2]),
            ];
            cam.project(viewer, p).unwrap()
        })
        .collect()
}

fn in_image(p: &[[f32; 2]], margin: f32) -> bool {
    p.iter()
        .all(|q| q[0] > margin && q[0] < 160.0 - margin && q[1] > margin && q[1] < 120.0 - margin)
}

#[test]
fn ball_centroid_within_1px_and_area_within_5_percent() {
    let mut cam = camera(NoiseMode::Sim);
    let viewer = Pose2::new(-1.0, 0.0, 0.0);
    let cases = [[-0.3, 0.0], [0.0, 0.0], [0.5, 0.3], [0.2, -0.35], [-0.4, 0.15], [1.0, -0.5]];
    for ball in cases {
        let s = scene(ball, viewer, PARKED);
        let outline = ball_outline(&cam, &viewer, &s);
        assert!(in_image(&outline, 1.0), "ball {ball:?} not fully in view");
        let (area, centre) = polygon_area_centroid(&outline);
        let f = features(&mut cam, &s, 0);
        assert!(f.ball_visible);
        let err = ((f.ball[0] - centre[0]).powi(2) + (f.ball[1] - centre[1]).powi(2)).sqrt();
        assert!(err < 1.0, "ball {ball:?}: centre {:?} vs {centre:?}", &f.ball[..2]);
        let rel = (f.ball[2] - area).abs() / area;
        assert!(rel < 0.05, "ball {ball:?}: area {} vs {area}", f.ball[2]);
        assert!((f.ball[3] - (f.ball[2] / std::f32::consts::PI).sqrt()).abs() < 1e-4);
    }
}

#[test]
fn goal_corners_within_1_5px_from_several_poses() {
    let mut cam = camera(NoiseMode::Sim);
    let poses = [
        Pose2::new(-1.0, 0.0, 0.0),
        Pose2::new(-0.6, -0.3, 0.05),
        Pose2::new(-0.5, 0.6, -0.2),
        Pose2::new(-1.2, -0.8, 0.3),
        Pose2::new(-1.5, -0.4, 0.1),
        Pose2::new(-1.6, 0.9, -0.25),
    ];
    for viewer in poses {
        let s = scene([-1.9, -1.4], viewer, PARKED);
        let truth: Vec<[f32; 2]> =
            s.goal_corners().iter().map(|&c| cam.project(&viewer, c).unwrap()).collect();
        assert!(in_image(&truth, 1.0), "goal not fully in view from {viewer:?}: {truth:?}");
        let f = features(&mut cam, &s, 0);
        assert!(f.goal_visible);
        assert!(!f.ball_visible && !f.robot_visible, "{f:?}");
        for k in 0..4 {
            let (dx, dy) = (f.goal[2 * k] - truth[k][0], f.goal[2 * k + 1] - truth[k][1]);
            assert!(
                (dx * dx + dy * dy).sqrt() < 1.5,
                "pose {viewer:?} corner {k}: {:?} vs {:?}",
                &f.goal[2 * k..2 * k + 2],
                truth[k]
            );
        }
        let (area, centre) = polygon_area_centroid(&truth);
        assert!((f.goal[8] - centre[0]).abs() < 1.0 && (f.goal[9] - centre[1]).abs() < 1.0);
        assert!((f.goal[10] - area).abs() / area < 0.05, "goal area {} vs {area}", f.goal[10]);
    }
}

/// Convex hull (monotone chain) of the box's projected corners: its silhouette.
fn hull(mut p: Vec<[f32; 2]>) -> Vec<[f32; 2]> {
    p.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let cross = |o: [f32; 2], a: [f32; 2], b: [f32; 2]| {
        (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    };
    let mut out: Vec<[f32; 2]> = Vec::new();
    for pass in 0..2 {
        let start = out.len();
        let iter: Box<dyn Iterator<Item = &[f32; 2]>> =
            if pass == 0 { Box::new(p.iter()) } else { Box::new(p.iter().rev()) };
        for &q in iter {
            while out.len() >= start + 2 && cross(out[out.len() - 2], out[out.len() - 1], q) <= 0.0
            {
                out.pop();
            }
            out.push(q);
        }
        out.pop();
    }
    out
}

#[test]
fn robot_centroid_area_and_extent_match_the_projected_box() {
    let mut cam = camera(NoiseMode::Sim);
    let viewer = Pose2::new(-1.0, 0.0, 0.0);
    let others = [
        Pose2::new(0.5, 0.0, 1.0),
        Pose2::new(1.0, -0.8, 2.76),
        Pose2::new(0.2, 0.25, -0.4),
        Pose2::new(1.4, 0.4, 0.0),
    ];
    let robot = RobotConfig::default();
    for other in others {
        let s = scene([-1.9, -1.4], viewer, other);
        let (sn, cs) = other.heading.sin_cos();
        let mut corners = Vec::new();
        for (u, v) in [(1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0)] {
            let (u, v) = (u * robot.length / 2.0, v * robot.width / 2.0);
            for z in [0.0, robot.height] {
                let p = [other.x + u * cs - v * sn, other.y + u * sn + v * cs, z];
                corners.push(cam.project(&viewer, p).unwrap());
            }
        }
        let outline = hull(corners);
        assert!(in_image(&outline, 1.0), "robot {other:?} not in view: {outline:?}");
        let (area, centre) = polygon_area_centroid(&outline);
        let f = features(&mut cam, &s, 0);
        assert!(f.robot_visible);
        assert!(
            (f.robot[0] - centre[0]).abs() < 1.0 && (f.robot[1] - centre[1]).abs() < 1.0,
            "robot {other:?}: {:?} vs {centre:?}",
            &f.robot[..2]
        );
        assert!((f.robot[2] - area).abs() / area < 0.05, "area {} vs {area}", f.robot[2]);
        let xs = outline.iter().map(|p| p[0]);
        let ys = outline.iter().map(|p| p[1]);
        let width = xs.clone().fold(f32::MIN, f32::max) - xs.fold(f32::MAX, f32::min);
        let height = ys.clone().fold(f32::MIN, f32::max) - ys.fold(f32::MAX, f32::min);
        assert!((f.robot[3] - width).abs() <= 1.5, "width {} vs {width}", f.robot[3]);
        assert!((f.robot[4] - height).abs() <= 1.5, "height {} vs {height}", f.robot[4]);
    }
}

#[test]
fn objects_behind_the_camera_or_out_of_view_are_not_visible_and_zeroed() {
    let mut cam = camera(NoiseMode::Sim);
    // Facing -x: the goal and the ball at +x are behind; the other robot behind too.
    let viewer = Pose2::new(0.0, 0.0, std::f32::consts::PI);
    let s = scene([0.8, 0.0], viewer, Pose2::new(1.2, 0.3, 0.0));
    assert!(cam.project(&viewer, [0.8, 0.0, 0.1]).is_none());
    let f = features(&mut cam, &s, 0);
    assert!(!f.ball_visible && !f.goal_visible && !f.robot_visible);
    assert_eq!(f.as_array(), [0.0; 23]);
    // Facing +x with the ball far to the side (outside the 67 degree field of view).
    let viewer = Pose2::new(-1.0, 0.0, 0.0);
    let s = scene([-0.7, 1.2], viewer, PARKED);
    let p = cam.project(&viewer, [-0.7, 1.2, 0.1]).unwrap();
    assert!(p[0] < -20.0, "ball should project far left of the image, got {p:?}");
    let f = features(&mut cam, &s, 0);
    assert!(!f.ball_visible && f.goal_visible);
    assert_eq!(f.ball, [0.0; 4]);
}

#[test]
fn a_robot_in_front_of_the_ball_hides_part_of_it() {
    let mut cam = camera(NoiseMode::Sim);
    let viewer = Pose2::new(-1.0, 0.0, 0.0);
    let ball = [0.5, 0.0];
    let clear = features(&mut cam, &scene(ball, viewer, PARKED), 0);
    // A robot between the viewer and the ball, shifted sideways so that it covers about half of it.
    let blocker = Pose2::new(0.0, 0.15, 0.0);
    let blocked = features(&mut cam, &scene(ball, viewer, blocker), 0);
    assert!(clear.ball_visible && blocked.ball_visible && blocked.robot_visible);
    assert!(
        blocked.ball[2] < 0.8 * clear.ball[2] && blocked.ball[2] > 0.1 * clear.ball[2],
        "occluded area {} vs clear {}",
        blocked.ball[2],
        clear.ball[2]
    );
    // The visible part is on the side away from the blocker (+y is image left, so it is right).
    assert!(blocked.ball[0] > clear.ball[0] + 1.0);
    // Fully behind the robot: the ball disappears.
    let hidden = features(&mut cam, &scene(ball, viewer, Pose2::new(0.0, 0.0, 0.0)), 0);
    assert!(!hidden.ball_visible, "{hidden:?}");
}

#[test]
fn real_noise_changes_features_but_stays_within_a_few_px_of_sim() {
    let mut sim = camera(NoiseMode::Sim);
    let mut real = camera(NoiseMode::Real);
    let viewer = Pose2::new(-1.0, 0.1, 0.05);
    let s = scene([0.1, 0.05], viewer, Pose2::new(1.0, -0.8, 2.76));
    let clean = features(&mut sim, &s, 0);
    for seed in 0..5 {
        let noisy = features(&mut real, &s, seed);
        assert!(noisy.ball_visible && noisy.goal_visible && noisy.robot_visible);
        assert_ne!(noisy, clean);
        let (a, b) = (clean.as_array(), noisy.as_array());
        // Positions: ball cx, cy; goal corners and centroid; robot cx, cy.
        for k in [0, 1, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 15, 16] {
            assert!((a[k] - b[k]).abs() < 4.0, "seed {seed} feature {k}: {} vs {}", a[k], b[k]);
        }
        for k in [2, 14, 17] {
            assert!(
                (a[k] - b[k]).abs() / a[k] < 0.15,
                "seed {seed} area {k}: {} vs {}",
                a[k],
                b[k]
            );
        }
    }
}

//! Camera rendering and colour vision at the default 160×120 resolution: the image path (render
//! the RGB frame, then segment it) and the fused path an eye takes in the sim noise mode (render
//! the pixels' colour classes, then measure the blobs), on a view with the ball, the goal and the
//! other robot, and on a close ball filling much of the image.

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use cvasoccer_sim::camera::{Camera, CameraConfig, NoiseMode};
use cvasoccer_sim::config::{BallConfig, FieldConfig, RobotConfig};
use cvasoccer_sim::perception::{Eye, SoccerConfig};
use cvasoccer_sim::scene::{Pose2, Scene};
use cvasoccer_sim::vision::{Vision, VisionConfig};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn scene(ball: [f32; 2]) -> Scene {
    let shooter = Pose2::new(-1.0, 0.0, 0.0);
    let passer = Pose2::new(1.0, -0.8, (0.8f32).atan2(-2.0));
    Scene::new(
        &FieldConfig::default(),
        &BallConfig::default(),
        &RobotConfig::default(),
        ball,
        &[shooter, passer],
    )
}

fn bench(c: &mut Criterion) {
    let s = scene([0.0, 0.0]);
    let robot = RobotConfig::default();
    let mut group = c.benchmark_group("vision_160x120");
    group.throughput(Throughput::Elements(1));
    for noise in [NoiseMode::Sim, NoiseMode::Real] {
        let cfg = CameraConfig { noise, ..CameraConfig::default() };
        let mut cam = Camera::new(&cfg, &robot).unwrap();
        let mut vision = Vision::new(&VisionConfig::default()).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let tag = format!("{noise:?}").to_lowercase();
        group.bench_function(format!("render_{tag}"), |b| {
            b.iter(|| black_box(cam.render(black_box(&s), 0, &mut rng).unwrap().rgb[0]));
        });
        let frame = cam.render(&s, 0, &mut rng).unwrap().clone();
        group.bench_function(format!("vision_{tag}"), |b| {
            b.iter(|| black_box(vision.process(black_box(&frame)).unwrap()));
        });
        group.bench_function(format!("render_vision_{tag}"), |b| {
            b.iter(|| {
                let frame = cam.render(black_box(&s), 0, &mut rng).unwrap();
                black_box(vision.process(frame).unwrap())
            });
        });
    }
    // The fused path of an eye (sim mode), on the view above and on a close ball.
    for (tag, ball) in [("", [0.0, 0.0]), ("_close_ball", [-0.75, 0.02])] {
        let s = scene(ball);
        let mut eye = Eye::new(&SoccerConfig::default(), 0, 0).unwrap();
        group.bench_function(format!("observe_sim{tag}"), |b| {
            b.iter(|| black_box(eye.observe(black_box(&s), 0).unwrap()));
        });
        if tag.is_empty() {
            continue; // the image path of this view is render_vision_sim above
        }
        let mut cam = Camera::new(&CameraConfig::default(), &robot).unwrap();
        let mut vision = Vision::new(&VisionConfig::default()).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        group.bench_function(format!("render_vision_sim{tag}"), |b| {
            b.iter(|| {
                let frame = cam.render(black_box(&s), 0, &mut rng).unwrap();
                black_box(vision.process(frame).unwrap())
            });
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

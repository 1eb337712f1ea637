//! Pinned hashes of what both robots see over a seeded run: every frame's pixels and every
//! feature vector, in both noise modes. The run covers the views the experiments meet (the ball
//! near and far, rolling across the view and leaving it, the other robot close, walls clipped at
//! the near plane), so a change to the renderer or the segmentation that is meant to leave the
//! pixels alone must leave these hashes alone. If a change of the images is intended, record the
//! new values and say why in the commit.

use cvasoccer_sim::agents::{Agent, AgentView, MoveToBall, Passer};
use cvasoccer_sim::camera::NoiseMode;
use cvasoccer_sim::perception::{Soccer, SoccerConfig, Viewers};

const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;

fn fnv1a(h: &mut u64, bytes: &[u8]) {
    for &b in bytes {
        *h = (*h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3);
    }
}

/// (frames hash, features hash, frames in which the ball / the other robot was seen).
fn run(noise: NoiseMode, seed: u64, steps: usize) -> (u64, u64, [usize; 2]) {
    let mut config = SoccerConfig::default();
    config.camera.noise = noise;
    let mut soccer = Soccer::new(config, seed).unwrap();
    let [shooter, passer_body] = soccer.config().world.robots.clone();
    let radius = soccer.config().world.ball.radius;
    let mut chaser = MoveToBall::new(shooter);
    let mut passer = Passer::new(passer_body, radius, seed);
    let (mut frames, mut features) = (FNV_OFFSET, FNV_OFFSET);
    let mut seen = [0; 2];
    for _ in 0..steps {
        let world = soccer.world();
        let actions = [chaser.act(&AgentView::of(world, 0)), passer.act(&AgentView::of(world, 1))];
        soccer.step(actions, Viewers::All).unwrap();
        for i in 0..2 {
            fnv1a(&mut frames, &soccer.eye(i).unwrap().frame().rgb);
            let f = soccer.features(i).unwrap();
            for v in f.as_array() {
                fnv1a(&mut features, &v.to_bits().to_le_bytes());
            }
            seen[0] += usize::from(f.ball_visible);
            seen[1] += usize::from(f.robot_visible);
        }
    }
    (frames, features, seen)
}

#[test]
fn sim_frames_and_features_of_a_seeded_run_are_pinned() {
    let (frames, features, seen) = run(NoiseMode::Sim, 5, 300);
    // The run is worth pinning only if it shows the objects.
    assert!(seen[0] > 300 && seen[1] > 250, "ball / robot seen in {seen:?} of 600 frames");
    assert_eq!(
        (frames, features),
        (GOLDEN_SIM_FRAMES, GOLDEN_SIM_FEATURES),
        "hashes changed: {frames:#018x}, {features:#018x}"
    );
}

#[test]
fn real_frames_and_features_of_a_seeded_run_are_pinned() {
    let (frames, features, seen) = run(NoiseMode::Real, 5, 150);
    assert!(seen[0] > 150 && seen[1] > 100, "ball / robot seen in {seen:?} of 300 frames");
    assert_eq!(
        (frames, features),
        (GOLDEN_REAL_FRAMES, GOLDEN_REAL_FEATURES),
        "hashes changed: {frames:#018x}, {features:#018x}"
    );
}

const GOLDEN_SIM_FRAMES: u64 = 0xdec3_9ee0_e951_5433;
const GOLDEN_SIM_FEATURES: u64 = 0x2acd_970d_2e91_f1c0;
const GOLDEN_REAL_FRAMES: u64 = 0xdf38_9ad5_718a_4330;
const GOLDEN_REAL_FEATURES: u64 = 0x4d8b_7909_d43e_5932;

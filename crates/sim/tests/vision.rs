//! Colour classification, the lookup table, blobs and the feature layout.

use cvasoccer_sim::camera::{
    BALL_AMBIENT, BALL_RGB, Camera, CameraConfig, FLOOR_RGB, Frame, GOAL_RGB, LINE_RGB, NoiseMode,
    ROBOT_RGB, SKY_RGB, WALL_RGB,
};
use cvasoccer_sim::config::{BallConfig, FieldConfig, RobotConfig};
use cvasoccer_sim::scene::{Pose2, Scene};
use cvasoccer_sim::vision::{
    BALL_DIM, ColourClass, ColourLut, FEATURE_DIM, GOAL_DIM, LUT_SIZE, ROBOT_DIM, Vision,
    VisionConfig, rgb_to_hsv,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn close(a: [f32; 3], b: [f32; 3]) -> bool {
    a.iter().zip(&b).all(|(x, y)| (x - y).abs() < 1e-4)
}

#[test]
fn hsv_of_primary_colours() {
    assert!(close(rgb_to_hsv([255, 0, 0]), [0.0, 1.0, 1.0]));
    assert!(close(rgb_to_hsv([0, 255, 0]), [120.0, 1.0, 1.0]));
    assert!(close(rgb_to_hsv([0, 0, 255]), [240.0, 1.0, 1.0]));
    assert!(close(rgb_to_hsv([255, 255, 0]), [60.0, 1.0, 1.0]));
    assert!(close(rgb_to_hsv([255, 0, 255]), [300.0, 1.0, 1.0]));
    assert!(close(rgb_to_hsv([128, 128, 128]), [0.0, 0.0, 128.0 / 255.0]));
    assert!(close(rgb_to_hsv([0, 0, 0]), [0.0, 0.0, 0.0]));
    // Just below red going round through magenta.
    let h = rgb_to_hsv([255, 0, 10])[0];
    assert!(h > 357.0 && h < 360.0, "{h}");
}

#[test]
fn palette_colours_get_their_labels_by_rule_and_table() {
    let cfg = VisionConfig::default();
    let lut = ColourLut::new(&cfg);
    let shade = |c: [u8; 3], s: f32| c.map(|v| (f32::from(v) * s + 0.5) as u8);
    let cases = [
        (BALL_RGB, ColourClass::Ball),
        (shade(BALL_RGB, BALL_AMBIENT), ColourClass::Ball),
        (GOAL_RGB, ColourClass::Goal),
        (ROBOT_RGB, ColourClass::Robot),
        (shade(ROBOT_RGB, 0.7), ColourClass::Robot),
        (FLOOR_RGB, ColourClass::Background),
        (WALL_RGB, ColourClass::Background),
        (LINE_RGB, ColourClass::Background),
        (SKY_RGB, ColourClass::Background),
    ];
    for (rgb, class) in cases {
        assert_eq!(cfg.classify(rgb), class, "{rgb:?}");
        assert_eq!(lut.get(rgb), class, "{rgb:?}");
    }
}

#[test]
fn every_table_cell_is_the_float_rule_at_its_centre() {
    let cfg = VisionConfig::default();
    let lut = ColourLut::new(&cfg);
    assert_eq!(lut.table().len(), LUT_SIZE);
    let mut counts = [0usize; 4];
    for k in 0..LUT_SIZE {
        let centre = ColourLut::cell_centre(k);
        assert_eq!(ColourLut::index(centre), k);
        assert_eq!(lut.table()[k], cfg.classify(centre) as u8, "cell {k} {centre:?}");
        counts[lut.table()[k] as usize] += 1;
    }
    // Every class owns a fair share of colour space.
    assert!(counts.iter().all(|&n| n > 300), "{counts:?}");
    // A different rule gives a different table: the table follows the config.
    let narrow = VisionConfig {
        ball: cvasoccer_sim::vision::HsvRange { sat_min: 0.95, ..cfg.ball },
        ..cfg.clone()
    };
    let other = ColourLut::new(&narrow);
    assert!(lut.table().iter().zip(other.table()).any(|(a, b)| a != b));
}

#[test]
fn table_agrees_with_the_float_rule_on_noisy_rendered_pixels() {
    let cfg = VisionConfig::default();
    let lut = ColourLut::new(&cfg);
    let cam_cfg = CameraConfig { noise: NoiseMode::Real, ..CameraConfig::default() };
    let robot = RobotConfig::default();
    let mut cam = Camera::new(&cam_cfg, &robot).unwrap();
    let s = Scene::new(
        &FieldConfig::default(),
        &BallConfig::default(),
        &robot,
        [0.0, 0.0],
        &[Pose2::new(-1.0, 0.0, 0.0), Pose2::new(1.0, -0.8, 2.76)],
    );
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let (mut agree, mut total, mut objects) = (0usize, 0usize, 0usize);
    for viewer in [0, 1] {
        let frame = cam.render(&s, viewer, &mut rng).unwrap();
        for px in frame.rgb.chunks_exact(3) {
            let rgb = [px[0], px[1], px[2]];
            let c = cfg.classify(rgb);
            agree += usize::from(lut.get(rgb) == c);
            objects += usize::from(c != ColourClass::Background);
            total += 1;
        }
    }
    assert!(objects > 1000, "{objects} object pixels");
    assert!(agree as f64 / total as f64 > 0.999, "{agree} of {total}");
}

/// A frame of background with the given pixels painted.
fn frame_with(w: usize, h: usize, pixels: &[(usize, usize, [u8; 3])]) -> Frame {
    let mut f = Frame::new(w, h, FLOOR_RGB.repeat(w * h)).unwrap();
    for &(x, y, c) in pixels {
        f.rgb[(y * w + x) * 3..(y * w + x) * 3 + 3].copy_from_slice(&c);
    }
    f
}

fn rect(x0: usize, y0: usize, x1: usize, y1: usize, c: [u8; 3]) -> Vec<(usize, usize, [u8; 3])> {
    (y0..y1).flat_map(|y| (x0..x1).map(move |x| (x, y, c))).collect()
}

#[test]
fn rectangle_features_are_exact() {
    let mut px = rect(10, 5, 30, 15, GOAL_RGB);
    px.extend(rect(40, 20, 46, 26, BALL_RGB));
    px.extend(rect(2, 30, 9, 34, ROBOT_RGB));
    let f =
        Vision::new(&VisionConfig::default()).unwrap().process(&frame_with(64, 40, &px)).unwrap();
    assert!(f.goal_visible && f.ball_visible && f.robot_visible);
    assert_eq!(
        f.goal,
        [10.0, 5.0, 30.0, 5.0, 30.0, 15.0, 10.0, 15.0, 20.0, 10.0, 200.0],
        "corners are the outer pixel corners, clockwise from top-left"
    );
    assert_eq!(f.ball[..3], [43.0, 23.0, 36.0]);
    assert!((f.ball[3] - (36.0f32 / std::f32::consts::PI).sqrt()).abs() < 1e-5);
    assert_eq!(f.robot, [5.5, 32.0, 28.0, 7.0, 4.0]);
}

#[test]
fn largest_blob_wins_and_diagonal_pixels_connect() {
    // A diagonal staircase of 12 red pixels (8-connected) and a separate 3x3 red square (9 pixels).
    let mut px: Vec<_> = (0..12).map(|k| (5 + k, 2 + k, BALL_RGB)).collect();
    px.extend(rect(40, 3, 43, 6, BALL_RGB));
    let mut vision = Vision::new(&VisionConfig::default()).unwrap();
    let f = vision.process(&frame_with(50, 20, &px)).unwrap();
    assert_eq!(f.ball[2], 12.0, "the diagonal is one blob");
    assert_eq!(f.ball[..2], [10.5 + 0.5, 7.5 + 0.5]);
    let blob = vision.blob(ColourClass::Ball).unwrap();
    assert_eq!(blob.bbox, [5, 2, 17, 14]);
}

#[test]
fn a_u_shape_is_merged_into_one_blob() {
    // Two arms joined only at the bottom row: the union must happen after both arms started.
    let mut px = rect(2, 2, 4, 10, ROBOT_RGB);
    px.extend(rect(10, 2, 12, 10, ROBOT_RGB));
    px.extend(rect(2, 10, 12, 11, ROBOT_RGB));
    // Interleaved blue run between the arms on one row must not disturb the merge.
    px.extend(rect(5, 4, 9, 5, GOAL_RGB));
    let mut vision = Vision::new(&VisionConfig::default()).unwrap();
    let f = vision.process(&frame_with(20, 14, &px)).unwrap();
    assert_eq!(f.robot[2], 16.0 + 16.0 + 10.0);
    assert_eq!(f.robot[3..], [10.0, 9.0]);
    assert_eq!(f.goal[10], 4.0);
    // The label mask matches the painted pixels.
    let mut mask = Vec::new();
    vision.mask(ColourClass::Robot, &mut mask);
    assert_eq!(mask.iter().filter(|&&m| m == 255).count(), 42);
    assert_eq!(vision.labels()[10 * 20 + 5], ColourClass::Robot as u8);
    assert_eq!(vision.labels()[4 * 20 + 6], ColourClass::Goal as u8);
}

#[test]
fn small_blobs_are_not_visible_and_zeroed() {
    let cfg = VisionConfig { min_area: 5, ..VisionConfig::default() };
    let px = rect(3, 3, 5, 5, BALL_RGB);
    let mut vision = Vision::new(&cfg).unwrap();
    let f = vision.process(&frame_with(10, 10, &px)).unwrap();
    assert!(!f.ball_visible);
    assert_eq!(f.ball, [0.0; 4]);
    assert_eq!(vision.blob(ColourClass::Ball).unwrap().area, 4);
}

#[test]
fn feature_array_layout() {
    assert_eq!((BALL_DIM, GOAL_DIM, ROBOT_DIM, FEATURE_DIM), (4, 11, 5, 23));
    let px = rect(1, 1, 4, 4, BALL_RGB);
    let f = Vision::new(&VisionConfig::default()).unwrap().process(&frame_with(8, 8, &px)).unwrap();
    let a = f.as_array();
    assert_eq!(a[..4], f.ball);
    assert_eq!(a[4..15], [0.0; 11]);
    assert_eq!(a[20..], [1.0, 0.0, 0.0]);
}

#[test]
fn bad_frames_and_configs_are_errors() {
    let mut vision = Vision::new(&VisionConfig::default()).unwrap();
    let bad = Frame { width: 4, height: 4, rgb: vec![0; 10] };
    assert!(vision.process(&bad).is_err());
    let cfg = VisionConfig { min_area: 0, ..VisionConfig::default() };
    assert!(Vision::new(&cfg).is_err());
    let mut cfg = VisionConfig::default();
    cfg.goal.sat_min = f32::NAN;
    assert!(Vision::new(&cfg).is_err());
    cfg = VisionConfig::default();
    cfg.ball.hue_max_deg = 400.0;
    assert!(Vision::new(&cfg).is_err());
    // Changing the image size between frames works (buffers grow).
    let small = frame_with(8, 8, &rect(1, 1, 4, 4, BALL_RGB));
    let big = frame_with(30, 20, &rect(10, 10, 20, 15, BALL_RGB));
    assert_eq!(vision.process(&small).unwrap().ball[2], 9.0);
    assert_eq!(vision.process(&big).unwrap().ball[2], 50.0);
    assert_eq!(vision.size(), (30, 20));
}

/// The largest 8-connected component of `class` in `labels` (width `w`), by flood fill: area and
/// centroid (pixel centres at `i + 0.5`).
fn largest_component(labels: &[u8], w: usize, class: u8) -> Option<(u32, [f64; 2])> {
    let h = labels.len() / w;
    let mut seen = vec![false; labels.len()];
    let mut best: Option<(u32, [f64; 2])> = None;
    for start in 0..labels.len() {
        if seen[start] || labels[start] != class {
            continue;
        }
        seen[start] = true;
        let (mut stack, mut area, mut sx, mut sy) = (vec![start], 0u32, 0.0, 0.0);
        while let Some(k) = stack.pop() {
            let (x, y) = (k % w, k / w);
            area += 1;
            sx += x as f64 + 0.5;
            sy += y as f64 + 0.5;
            for (dx, dy) in (-1i64..=1).flat_map(|dx| (-1i64..=1).map(move |dy| (dx, dy))) {
                let (nx, ny) = (x as i64 + dx, y as i64 + dy);
                if nx < 0 || ny < 0 || nx >= w as i64 || ny >= h as i64 {
                    continue;
                }
                let n = ny as usize * w + nx as usize;
                if !seen[n] && labels[n] == class {
                    seen[n] = true;
                    stack.push(n);
                }
            }
        }
        if best.is_none_or(|(a, _)| area > a) {
            best = Some((area, [sx / f64::from(area), sy / f64::from(area)]));
        }
    }
    best
}

#[test]
fn labels_and_largest_blobs_match_a_pixel_by_pixel_reference() {
    let robot = RobotConfig::default();
    let lut = ColourLut::new(&VisionConfig::default());
    let mut vision = Vision::new(&VisionConfig::default()).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let mut frames = Vec::new();
    // Rendered frames, clean and noisy, with the ball near (large, shaded) and far.
    for noise in [NoiseMode::Sim, NoiseMode::Real] {
        let mut cam =
            Camera::new(&CameraConfig { noise, ..CameraConfig::default() }, &robot).unwrap();
        for ball in [[-0.75, 0.02], [0.0, 0.1]] {
            let s = Scene::new(
                &FieldConfig::default(),
                &BallConfig::default(),
                &robot,
                ball,
                &[Pose2::new(-1.0, 0.0, 0.0), Pose2::new(0.3, -0.5, 2.5)],
            );
            frames.push(cam.render(&s, 0, &mut rng).unwrap().clone());
        }
    }
    // Stretches of palette colours of every length from 1 to 40 on an odd width, and pure noise.
    let palette = [FLOOR_RGB, BALL_RGB, GOAL_RGB, ROBOT_RGB, WALL_RGB, SKY_RGB];
    let (w, h) = (37, 23);
    let mut rgb = Vec::with_capacity(3 * w * h);
    let mut len = 1;
    while rgb.len() < 3 * w * h {
        let c = palette[rng.random_range(0..palette.len())];
        for _ in 0..len {
            rgb.extend_from_slice(&c);
        }
        len = len % 40 + 1;
    }
    rgb.truncate(3 * w * h);
    frames.push(Frame::new(w, h, rgb).unwrap());
    frames.push(Frame::new(w, h, (0..3 * w * h).map(|_| rng.random()).collect()).unwrap());
    let mut compared = 0;
    for frame in &frames {
        vision.process(frame).unwrap();
        for (k, px) in frame.rgb.chunks_exact(3).enumerate() {
            assert_eq!(vision.labels()[k], lut.get([px[0], px[1], px[2]]) as u8, "pixel {k}");
        }
        for class in [ColourClass::Ball, ColourClass::Goal, ColourClass::Robot] {
            let reference = largest_component(vision.labels(), frame.width, class as u8);
            let blob = vision.blob(class);
            assert_eq!(blob.map(|b| b.area), reference.map(|r| r.0), "{class:?}");
            if let (Some(b), Some((_, c))) = (blob, reference) {
                assert!((f64::from(b.centroid[0]) - c[0]).abs() < 1e-3, "{class:?}");
                assert!((f64::from(b.centroid[1]) - c[1]).abs() < 1e-3, "{class:?}");
                compared += 1;
            }
        }
    }
    assert!(compared >= 12, "only {compared} blobs compared");
}

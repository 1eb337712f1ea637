//! Each robot has its own body: per-robot defaults that differ, JSON entries merged into each
//! robot's own defaults, every new setting validated by name, and the camera tilt moving the goal
//! in the image.

use cvasoccer_sim::Error;
use cvasoccer_sim::config::{RobotConfig, from_json_checked};
use cvasoccer_sim::perception::{Soccer, SoccerConfig, Viewers};
use cvasoccer_sim::scene::Pose2;
use cvasoccer_sim::world::WorldConfig;

#[test]
fn json_robot_entries_merge_into_each_robots_own_defaults() {
    let c: WorldConfig = from_json_checked(r#"{"robots": [{}, {"speed": 0.3}]}"#).unwrap();
    assert_eq!(c.robots[0], RobotConfig::shooter());
    assert_eq!(c.robots[1], RobotConfig { speed: 0.3, ..RobotConfig::passer() });
    // Leaving the list out keeps both defaults; the round trip is exact.
    let d: WorldConfig = from_json_checked("{}").unwrap();
    assert_eq!(d, WorldConfig::default());
    let back: WorldConfig = serde_json::from_str(&serde_json::to_string(&c).unwrap()).unwrap();
    assert_eq!(back, c);
    // A list of the wrong length and a key that is no robot setting are refused, named.
    let e = from_json_checked::<WorldConfig>(r#"{"robots": [{}]}"#).unwrap_err();
    assert!(e.contains("exactly 2 robots"), "{e}");
    let e = from_json_checked::<WorldConfig>(r#"{"robots": [{}, {"sped": 0.3}]}"#).unwrap_err();
    assert!(e.contains("robots[1].sped"), "{e}");
    // The old shared `robot` key is not a setting any more.
    let e = from_json_checked::<WorldConfig>(r#"{"robot": {"speed": 0.3}}"#).unwrap_err();
    assert!(e.contains("`robot`"), "{e}");
}

#[test]
fn every_robot_setting_of_either_robot_is_validated_by_name() {
    let names: Vec<String> = match serde_json::to_value(RobotConfig::default()).unwrap() {
        serde_json::Value::Object(m) => m.keys().cloned().collect(),
        _ => unreachable!(),
    };
    assert!(names.iter().any(|n| n == "camera_tilt_deg"));
    for i in 0..2 {
        for name in &names {
            let mut v = serde_json::to_value(WorldConfig::default()).unwrap();
            // Negative and huge: outside every robot setting's range.
            v["robots"][i][name] = serde_json::json!(-1e30);
            let c: WorldConfig = serde_json::from_value(v).unwrap();
            let field = match c.validate() {
                Err(Error::InvalidConfig { field, .. }) => field,
                other => panic!("robots[{i}].{name} = -1e30 was not refused: {other:?}"),
            };
            assert_eq!(field, format!("robots[{i}].{name}"));
        }
    }
}

/// Mean row of the goal's two bottom corners in robot `i`'s image with both robots facing the
/// goal side by side, and the mean row the pinhole model predicts for them. (The bottom edge,
/// because the panel's top is above the cameras and leaves the passer's image at its top.)
fn goal_rows(config: SoccerConfig) -> [(f32, f32); 2] {
    let mut soccer = Soccer::new(config, 0).unwrap();
    let poses = [Pose2::new(-1.0, -0.4, 0.0), Pose2::new(-1.0, 0.4, 0.0)];
    soccer.world_mut().place([0.0, 1.2], [0.0, 0.0], poses).unwrap();
    soccer.observe(Viewers::All).unwrap();
    let corners = soccer.scene().goal_corners();
    let mut out = [(0.0, 0.0); 2];
    for (i, slot) in out.iter_mut().enumerate() {
        let f = soccer.features(i).unwrap();
        assert!(f.goal_visible, "robot {i} does not see the goal");
        let camera = soccer.eye(i).unwrap().camera();
        let row = |k: usize| camera.project(&poses[i], corners[k]).unwrap()[1];
        // Corners clockwise from top-left: (x, y) pairs, bottom-right then bottom-left.
        *slot = (0.5 * (f.goal[5] + f.goal[7]), 0.5 * (row(2) + row(3)));
    }
    out
}

#[test]
fn the_camera_tilt_moves_the_goal_in_the_image() {
    let [(seen0, model0), (seen1, model1)] = goal_rows(SoccerConfig::default());
    let tilt = WorldConfig::default().robots.map(|r| r.camera_tilt_deg);
    assert!(tilt[1] < tilt[0], "the passer's camera looks further down: {tilt:?}");
    // Looking further down moves the goal up the image (smaller row), by what the pinhole
    // model predicts.
    assert!(seen1 < seen0 - 4.0, "goal rows {seen0} (shooter) and {seen1} (passer)");
    assert!(
        ((seen1 - seen0) - (model1 - model0)).abs() < 1.0,
        "shift {} px, the model predicts {} px",
        seen1 - seen0,
        model1 - model0
    );
    // With the same tilt on both robots, both see the goal at the same height.
    let mut same = SoccerConfig::default();
    same.world.robots[1].camera_tilt_deg = same.world.robots[0].camera_tilt_deg;
    let [(a, _), (b, _)] = goal_rows(same);
    assert!((a - b).abs() < 0.5, "goal rows {a} and {b} under the same tilt");
}

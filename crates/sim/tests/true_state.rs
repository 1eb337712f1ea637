//! The true state a robot would know if it saw the world as it is, in its own frame: its
//! geometry against the world's poses and against what the camera sees.

use cvasoccer_sim::perception::SoccerConfig;
use cvasoccer_sim::robot::Action;
use cvasoccer_sim::task::{Task, TaskConfig, TaskKind};
use cvasoccer_sim::world::NUM_ROBOTS;

/// Plays `steps` steps of seeded episodes with a fixed cycle of actions and calls `check` with the
/// task after each, for either robot's true state.
fn each_step(kind: TaskKind, episodes: u64, mut check: impl FnMut(&Task)) {
    let mut env = Task::new(SoccerConfig::default(), TaskConfig::of(kind), 0).unwrap();
    let cycle = [Action::Forward, Action::ForwardLeft, Action::Stop, Action::ForwardRight];
    for seed in 0..episodes {
        env.reset(seed).unwrap();
        check(&env);
        for t in 0.. {
            if env.step(cycle[(t / 7) % cycle.len()]).unwrap().done() {
                break;
            }
            check(&env);
        }
    }
}

#[test]
fn the_true_state_is_the_world_seen_from_the_robot() {
    let mut steps = 0;
    each_step(TaskKind::Shoot, 6, |env| {
        let w = env.soccer().world();
        for robot in 0..NUM_ROBOTS {
            let t = env.true_state(robot);
            let me = w.robot_pose(robot);
            let (hx, hy) = (me.heading.cos(), me.heading.sin());
            let [bx, by] = w.ball_position();
            let (dx, dy) = (bx - me.x, by - me.y);
            // Ahead is the heading, left is the heading turned a quarter to the left.
            assert!((t.ball[0] - (dx * hx + dy * hy)).abs() < 1e-5, "{t:?}");
            assert!((t.ball[1] - (dy * hx - dx * hy)).abs() < 1e-5, "{t:?}");
            let [vx, vy] = w.ball_velocity();
            assert!((t.ball[2].hypot(t.ball[3]) - vx.hypot(vy)).abs() < 1e-5);
            assert!((t.ball[2] - (vx * hx + vy * hy)).abs() < 1e-5);
            let half = 0.5 * w.config().field.length;
            assert!((t.goal[0].hypot(t.goal[1]) - (half - me.x).hypot(me.y)).abs() < 1e-5);
            assert!(t.goal[2].abs() <= std::f32::consts::PI);
            let other = w.robot_pose((robot + 1) % NUM_ROBOTS);
            assert!(
                (t.robot[0].hypot(t.robot[1]) - (other.x - me.x).hypot(other.y - me.y)).abs()
                    < 1e-5
            );
            assert!((t.robot[2].hypot(t.robot[3]) - 1.0).abs() < 1e-5);
            let ([ux, uy], _) = w.robot_velocity((robot + 1) % NUM_ROBOTS);
            assert!(t.robot[4].abs() <= ux.hypot(uy) + 1e-5);
        }
        steps += 1;
    });
    assert!(steps > 300, "{steps} steps checked");
}

#[test]
fn the_true_bearing_agrees_with_where_the_camera_sees_the_ball() {
    let (mut agree, mut seen) = (0, 0);
    let centre = 0.5 * SoccerConfig::default().camera.width as f32;
    each_step(TaskKind::Shoot, 40, |env| {
        let f = env.features();
        let t = env.true_state(env.learner());
        let bearing = t.ball[1].atan2(t.ball[0]);
        // A ball in view is ahead; one clearly off the axis is on the side the image shows it
        // (the image's x grows to the right, the frame's y to the left).
        if f.ball_visible && bearing.abs() > 0.1 {
            seen += 1;
            assert!(t.ball[0] > 0.0, "a ball in view is ahead: {t:?}");
            if (f.ball[0] < centre) == (bearing > 0.0) {
                agree += 1;
            }
        }
    });
    assert!(seen > 100, "{seen} views");
    assert_eq!(agree, seen, "the image and the true bearing agree on the side");
}

#[test]
fn the_passers_true_state_sees_the_shooter_and_the_goal_from_its_own_pose() {
    let mut env = Task::new(SoccerConfig::default(), TaskConfig::of(TaskKind::Pass), 0).unwrap();
    for seed in 0..10 {
        env.reset(seed).unwrap();
        let w = env.soccer().world();
        let a = env.true_state(0);
        let b = env.true_state(1);
        // Each robot sees the other at the same distance, and their relative headings are
        // opposite.
        assert!((a.robot[0].hypot(a.robot[1]) - b.robot[0].hypot(b.robot[1])).abs() < 1e-5);
        assert!((a.robot[3] + b.robot[3]).abs() < 1e-5 && (a.robot[2] - b.robot[2]).abs() < 1e-5);
        assert!((b.goal[2] - w.robot_pose(1).heading).abs() < 1e-5 || b.goal[2].abs() > 3.0);
    }
}

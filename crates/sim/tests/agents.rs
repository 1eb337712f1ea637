//! Scripted agents: they do what their names say, reproducibly.

use std::f32::consts::PI;

use cvasoccer_sim::agents::{
    Agent, AgentView, MoveToBall, Passer, RandomActions, RandomWalk, Stationary, steer_towards,
};
use cvasoccer_sim::robot::Action;
use cvasoccer_sim::scene::Pose2;
use cvasoccer_sim::world::{World, WorldConfig};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn view() -> AgentView {
    AgentView {
        own: Pose2::new(0.0, 0.0, 0.0),
        other: Pose2::new(1.0, 0.0, 0.0),
        ball: [0.5, 0.5],
        ball_velocity: [0.0, 0.0],
    }
}

#[test]
fn stationary_always_stops() {
    let mut a = Stationary;
    for _ in 0..10 {
        assert_eq!(a.act(&view()), Action::Stop);
    }
}

#[test]
fn random_walk_holds_actions_and_covers_them() {
    let mut a = RandomWalk::new(11);
    let seq: Vec<Action> = (0..600).map(|_| a.act(&view())).collect();
    let mut runs = Vec::new();
    let mut len = 1;
    for k in 1..seq.len() {
        if seq[k] == seq[k - 1] {
            len += 1;
        } else {
            runs.push(len);
            len = 1;
        }
    }
    // Every completed run lasts at least 5 steps (consecutive draws of the same action merge).
    assert!(runs.iter().all(|&r| r >= 5), "runs {runs:?}");
    let mean = runs.iter().sum::<usize>() as f64 / runs.len() as f64;
    assert!((12.0..=30.0).contains(&mean), "mean hold {mean}");
    let distinct = Action::ALL.iter().filter(|x| seq.contains(x)).count();
    assert!(distinct >= 6, "only {distinct} distinct actions");
    // Reset replays the same sequence.
    a.reset(11);
    let again: Vec<Action> = (0..600).map(|_| a.act(&view())).collect();
    assert_eq!(seq, again);
    let mut b = RandomWalk::new(12);
    let other: Vec<Action> = (0..600).map(|_| b.act(&view())).collect();
    assert_ne!(seq, other);
}

#[test]
fn random_actions_are_uniform() {
    let mut a = RandomActions::new(3);
    let n = 7000;
    let mut counts = [0usize; 7];
    let seq: Vec<Action> = (0..n).map(|_| a.act(&view())).collect();
    for x in &seq {
        counts[x.index()] += 1;
    }
    // Binomial(7000, 1/7): mean 1000, sd ~29; allow 5 sd.
    assert!(counts.iter().all(|&c| c.abs_diff(1000) < 150), "{counts:?}");
    let changes = seq.windows(2).filter(|w| w[0] != w[1]).count();
    assert!(changes > n * 3 / 4, "the action changes only {changes} times");
    a.reset(3);
    assert!(seq.iter().take(100).all(|&x| x == a.act(&view())));
}

#[test]
fn steering_controller_turns_the_right_way() {
    for cfg in WorldConfig::default().robots {
        let at = Pose2::new(0.0, 0.0, 0.0);
        assert_eq!(steer_towards(at, [1.0, 0.0], &cfg, 0.1), Action::Forward);
        assert_eq!(steer_towards(at, [1.0, 1.0], &cfg, 0.1), Action::ForwardLeft);
        assert_eq!(steer_towards(at, [1.0, -1.0], &cfg, 0.1), Action::ForwardRight);
        assert_eq!(steer_towards(at, [-1.0, 0.5], &cfg, 0.1), Action::ForwardLeft);
        // Inside the left turning circle: back up, swinging the nose to the left.
        let r = cfg.turning_radius();
        assert_eq!(steer_towards(at, [0.05, 0.9 * r], &cfg, 0.1), Action::BackwardRight);
        assert_eq!(steer_towards(at, [0.05, -0.9 * r], &cfg, 0.1), Action::BackwardLeft);
    }
}

#[test]
fn move_to_ball_reaches_the_ball_from_several_starts_with_either_body() {
    let cfg = WorldConfig::default();
    let far = Pose2::new(1.6, -1.2, 0.0);
    for i in 0..2 {
        let starts = [
            Pose2::new(-1.0, 0.0, 0.0),       // facing the ball
            Pose2::new(-1.0, 0.0, PI),        // facing away
            Pose2::new(0.35, 0.3, 0.0),       // ball behind on the right
            Pose2::new(0.0, -0.35, 0.0),      // ball inside the left turning circle
            Pose2::new(1.0, 1.0, PI / 2.0),   // far, facing a wall
            Pose2::new(-1.6, 1.1, -PI / 4.0), // from a corner
        ];
        for start in starts {
            let mut w = World::new(cfg.clone(), 0).unwrap();
            let mut poses = [far; 2];
            poses[i] = start;
            w.place([0.0, 0.0], [0.0, 0.0], poses).unwrap();
            let mut agent = MoveToBall::new(cfg.robots[i].clone());
            let reached = (0..300).find(|_| {
                let mut a = [Action::Stop; 2];
                a[i] = agent.act(&AgentView::of(&w, i));
                w.step(a).ball_touched[i]
            });
            assert!(reached.is_some(), "robot {i} never reached the ball from {start:?}");
            eprintln!("robot {i} from {start:?}: {} steps", reached.unwrap());
        }
    }
}

/// One passing trial: random placement from `seed`; whether the ball reached the shooter (within
/// 0.5 m of its centre, or touching it) within 20 s.
fn pass_trial(seed: u64) -> bool {
    let cfg = WorldConfig::default();
    let mut w = World::new(cfg.clone(), seed).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    loop {
        // The ball in the middle of the field, the shooter 1.0-1.6 m away, the passer anywhere.
        let ball = [rng.random_range(-1.2..1.2), rng.random_range(-0.8..0.8)];
        let (bearing, dist) = (rng.random_range(-PI..PI), rng.random_range(1.0..1.6));
        let (sx, sy) = (ball[0] + dist * bearing.cos(), ball[1] + dist * bearing.sin());
        let shooter = Pose2::new(sx, sy, (ball[1] - sy).atan2(ball[0] - sx));
        let passer = Pose2::new(
            rng.random_range(-1.6..1.6),
            rng.random_range(-1.1..1.1),
            rng.random_range(-PI..PI),
        );
        let d_passer = (ball[0] - passer.x).hypot(ball[1] - passer.y);
        if d_passer > 0.5 && w.place(ball, [0.0, 0.0], [shooter, passer]).is_ok() {
            break;
        }
    }
    let mut passer = Passer::new(cfg.robots[1].clone(), cfg.ball.radius, seed);
    for _ in 0..600 {
        let a = passer.act(&AgentView::of(&w, 1));
        let ev = w.step([Action::Stop, a]);
        let [bx, by] = w.ball_position();
        let s = w.robot_pose(0);
        if ev.ball_touched[0] || (bx - s.x).hypot(by - s.y) < 0.5 {
            return true;
        }
    }
    false
}

#[test]
fn passer_delivers_the_ball_to_the_shooter() {
    let results: Vec<bool> = (0..20).map(pass_trial).collect();
    let successes = results.iter().filter(|&&ok| ok).count();
    eprintln!("passes {successes}/20: {results:?}");
    assert!(successes >= 14, "only {successes} of 20 passes arrived: {results:?}");
}

#[test]
fn passer_is_deterministic_and_aims_with_noise() {
    let cfg = WorldConfig::default();
    let mut a = Passer::new(cfg.robots[1].clone(), cfg.ball.radius, 5);
    let mut b = Passer::new(cfg.robots[1].clone(), cfg.ball.radius, 5);
    assert_eq!(a.aim_error(), b.aim_error());
    let noise = cfg.robots[1].clone();
    let errors: Vec<f32> =
        (0..50).map(|s| Passer::new(noise.clone(), cfg.ball.radius, s).aim_error()).collect();
    assert!(errors.iter().all(|e| e.abs() <= 0.15));
    assert!(errors.iter().any(|&e| e > 0.05) && errors.iter().any(|&e| e < -0.05));
    let mut w1 = World::new(cfg.clone(), 0).unwrap();
    let mut w2 = World::new(cfg.clone(), 0).unwrap();
    for _ in 0..300 {
        let x = a.act(&AgentView::of(&w1, 1));
        let y = b.act(&AgentView::of(&w2, 1));
        assert_eq!(x, y);
        w1.step([Action::Stop, x]);
        w2.step([Action::Stop, y]);
    }
    assert_eq!(w1.ball_position(), w2.ball_position());
    // The default start is a pass from the passer at (0.5, 0.8) over the ball at the origin to the
    // shooter at (-1, 0): after 10 s the ball has been kicked towards the shooter.
    assert!(w1.ball_position()[0] < -0.3, "ball at {:?}", w1.ball_position());
}

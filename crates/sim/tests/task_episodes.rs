//! The shooting and passing episodes: start placements, outcomes, determinism, validation and the
//! feature measurement noise.

use cvasoccer_sim::perception::SoccerConfig;
use cvasoccer_sim::robot::Action;
use cvasoccer_sim::task::{
    Outcome, PassStyle, Receiver, Task, TaskConfig, TaskKind, add_feature_noise,
};
use cvasoccer_sim::vision::Features;
use cvasoccer_sim::world::{PASSER, SHOOTER};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn task(kind: TaskKind) -> Task {
    Task::new(SoccerConfig::default(), TaskConfig::of(kind), 0).unwrap()
}

fn run(env: &mut Task, seed: u64, action: Action) -> Outcome {
    env.reset(seed).unwrap();
    loop {
        if let Some(o) = env.step(action).unwrap().outcome {
            return o;
        }
    }
}

#[test]
fn launched_shooting_starts_with_the_ball_rolling_across_the_shooters_path() {
    let c = TaskConfig { pass_style: PassStyle::Launched, ..TaskConfig::default() };
    let mut env = Task::new(SoccerConfig::default(), c.clone(), 0).unwrap();
    for seed in 0..40 {
        env.reset(seed).unwrap();
        let w = env.soccer().world();
        let s = w.robot_pose(SHOOTER);
        let [bx, by] = w.ball_position();
        let [vx, vy] = w.ball_velocity();
        let speed = vx.hypot(vy);
        assert!(speed >= c.kick_speed[0] - 1e-3 && speed <= c.kick_speed[1] + 1e-3, "{speed}");
        // The shooter faces the goal.
        let goal_dir = (-s.y).atan2(2.0 - s.x);
        assert!((s.heading - goal_dir).abs() <= c.shooter_heading_spread + 1e-4);
        let d = (2.0 - s.x).hypot(s.y);
        assert!(d >= c.shooter_distance[0] - 1e-3 && d <= c.shooter_distance[1] + 1e-3);
        // In the shooter's frame the ball starts to one side and rolls towards its heading line,
        // crossing it ahead of the shooter within the configured range (up to the aiming noise).
        let (ch, sh) = (s.heading.cos(), s.heading.sin());
        let (ahead, left) = ((bx - s.x) * ch + (by - s.y) * sh, -(bx - s.x) * sh + (by - s.y) * ch);
        let (va, vl) = (vx * ch + vy * sh, -vx * sh + vy * ch);
        assert!(left.abs() > 0.2, "ball starts beside the path, got lateral {left}");
        assert!(left * vl < 0.0, "ball rolls towards the path");
        let cross = ahead - left * va / vl;
        assert!(cross > c.cross_ahead[0] - 0.35 && cross < c.cross_ahead[1] + 0.35, "{cross}");
        // The passer stands behind the ball, on the side it came from.
        let p = w.robot_pose(PASSER);
        assert!((p.x - bx) * vx + (p.y - by) * vy < 0.0);
    }
}

/// The ball at the moment of the kick, the steps until then, and whether it then crossed the
/// shooter's heading line ahead of the shooter, with the shooter standing still.
fn kick_and_cross(env: &mut Task, seed: u64) -> Option<(u32, f32, bool)> {
    env.reset(seed).unwrap();
    let s = env.soccer().world().robot_pose(SHOOTER);
    let (ch, sh) = (s.heading.cos(), s.heading.sin());
    let lateral = |b: [f32; 2]| -(b[0] - s.x) * sh + (b[1] - s.y) * ch;
    let ahead = |b: [f32; 2]| (b[0] - s.x) * ch + (b[1] - s.y) * sh;
    let start = lateral(env.soccer().world().ball_position());
    let mut kick = None;
    loop {
        let t = env.step(Action::Stop).unwrap();
        let w = env.soccer().world();
        if kick.is_none() && !env.kick_pending() {
            kick = Some((env.steps(), w.ball_speed()));
        }
        let b = w.ball_position();
        if kick.is_some() && lateral(b) * start <= 0.0 {
            return kick.map(|(k, v)| (k, v, ahead(b) > 0.0));
        }
        if t.done() {
            return kick.map(|(k, v)| (k, v, false));
        }
    }
}

#[test]
fn the_passer_runs_up_and_kicks_the_ball_across_the_shooters_path() {
    let mut env = task(TaskKind::Shoot);
    let c = TaskConfig::default();
    assert_eq!(c.pass_style, PassStyle::RunUp);
    let (mut crossed, n) = (0, 60);
    for seed in 0..n {
        env.reset(seed).unwrap();
        let w = env.soccer().world();
        assert_eq!(w.ball_velocity(), [0.0, 0.0], "the ball rests until the kick");
        assert!(env.kick_pending());
        // The passer faces the ball from behind, run_up plus a small gap away.
        let p = w.robot_pose(PASSER);
        let [bx, by] = w.ball_position();
        let (ahead, left) = (
            (bx - p.x) * p.heading.cos() + (by - p.y) * p.heading.sin(),
            -(bx - p.x) * p.heading.sin() + (by - p.y) * p.heading.cos(),
        );
        assert!(left.abs() < 1e-3, "{left}");
        let front = 0.5 * w.config().robots[PASSER].length + w.config().ball.radius;
        assert!(ahead > front + c.run_up[0] && ahead < front + c.run_up[1] + 0.05, "{ahead}");
        let v = env.soccer().world().config().robots[PASSER].speed;
        let (steps, speed, cross) = kick_and_cross(&mut env, seed).expect("the passer kicks");
        // The run-up takes run_up / speed (plus the 2 cm gap and a few steps to get going); the
        // kick leaves at the configured speed.
        let fps = 30.0;
        let (lo, hi) =
            ((c.run_up[0] / v * fps) as u32, ((c.run_up[1] + 0.02) / v * fps) as u32 + 4);
        assert!(
            (lo..=hi).contains(&steps),
            "kick after {steps} steps, not {lo}..={hi} (seed {seed})"
        );
        assert!(speed >= c.kick_speed[0] - 0.02 && speed <= c.kick_speed[1] + 0.02, "{speed}");
        crossed += usize::from(cross);
    }
    assert!(crossed * 10 >= n as usize * 9, "{crossed}/{n} kicks crossed ahead of the shooter");
}

#[test]
fn the_receiver_patrols_across_the_line_of_fire() {
    let mut env = task(TaskKind::Pass);
    assert_eq!(TaskConfig::default().receiver, Receiver::Patrol);
    let mut spans = Vec::new();
    for seed in 0..10 {
        env.reset(seed).unwrap();
        let s0 = env.soccer().world().robot_pose(SHOOTER);
        let [bx, by] = env.soccer().world().ball_position();
        // Side-on to the ball.
        let to_ball = (by - s0.y).atan2(bx - s0.x);
        let off = cvasoccer_sim::robot::wrap_angle(s0.heading - to_ball).abs();
        assert!((off - std::f32::consts::FRAC_PI_2).abs() < 1e-3, "{off}");
        let (mut lo, mut hi) = (0.0_f32, 0.0_f32);
        for _ in 0..90 {
            if env.step(Action::Stop).unwrap().done() {
                break;
            }
            let s = env.soccer().world().robot_pose(SHOOTER);
            let along = (s.x - s0.x) * s0.heading.cos() + (s.y - s0.y) * s0.heading.sin();
            (lo, hi) = (lo.min(along), hi.max(along));
        }
        spans.push(hi - lo);
    }
    // It moves both ways along its heading, by tenths of a metre, within the field.
    assert!(spans.iter().all(|&d| d > 0.15 && d < 2.0), "{spans:?}");
    let still = TaskConfig { receiver: Receiver::Still, ..TaskConfig::of(TaskKind::Pass) };
    let mut env = Task::new(SoccerConfig::default(), still, 0).unwrap();
    let s0 = env.soccer().world().robot_pose(SHOOTER);
    for _ in 0..30 {
        env.step(Action::Stop).unwrap();
    }
    let s = env.soccer().world().robot_pose(SHOOTER);
    assert!((s.x - s0.x).hypot(s.y - s0.y) < 1e-4);
}

#[test]
fn a_visibility_gap_hides_the_ball_and_nothing_else() {
    let gap =
        TaskConfig { gap_start: [3, 3], gap_length: [5, 5], ..TaskConfig::of(TaskKind::Pass) };
    let mut a = Task::new(SoccerConfig::default(), gap, 1).unwrap();
    let mut b = Task::new(SoccerConfig::default(), TaskConfig::of(TaskKind::Pass), 1).unwrap();
    for t in 1..=12 {
        a.step(Action::Stop).unwrap();
        b.step(Action::Stop).unwrap();
        let (fa, fb) = (a.features(), b.features());
        assert!(fb.ball_visible);
        assert_eq!(fa.ball_visible, !(3..8).contains(&t), "step {t}");
        if fa.ball_visible {
            assert_eq!(fa.ball, fb.ball, "the noise after a gap is the same (step {t})");
        }
        assert_eq!(fa.robot, fb.robot);
    }
}

#[test]
fn a_gap_after_the_kick_shows_the_ball_set_off_then_hides_it() {
    let after = TaskConfig {
        gap_start: [2, 2],
        gap_length: [6, 6],
        gap_after_kick: true,
        ..TaskConfig::of(TaskKind::Shoot)
    };
    let mut a = Task::new(SoccerConfig::default(), after, 3).unwrap();
    let mut b = Task::new(SoccerConfig::default(), TaskConfig::of(TaskKind::Shoot), 3).unwrap();
    let mut kicked_at = None;
    for t in 1..=80 {
        a.step(Action::Stop).unwrap();
        b.step(Action::Stop).unwrap();
        if kicked_at.is_none() && !a.kick_pending() {
            kicked_at = Some(t);
        }
        let (fa, fb) = (a.features(), b.features());
        assert_eq!(fa.robot, fb.robot);
        // Hidden from 2 steps after the kick's step, for 6 steps; seen before and after.
        let hidden = kicked_at.is_some_and(|k| (k + 2..k + 8).contains(&t));
        assert_eq!(fa.ball_visible, fb.ball_visible && !hidden, "step {t}, kick {kicked_at:?}");
        if !hidden {
            assert_eq!(fa.ball, fb.ball, "step {t}");
        }
    }
    let k = kicked_at.expect("the passer kicks within 80 steps");
    assert!(k > 5, "the run-up comes first: kick at step {k}");
    // Only the scripted kick can place the gap.
    for bad in [
        TaskConfig { gap_after_kick: true, ..TaskConfig::of(TaskKind::Pass) },
        TaskConfig {
            gap_after_kick: true,
            pass_style: PassStyle::Launched,
            ..TaskConfig::of(TaskKind::Shoot)
        },
    ] {
        let e = Task::new(SoccerConfig::default(), bad, 1).unwrap_err();
        assert!(e.to_string().contains("task.gap_after_kick"), "{e}");
    }
}

#[test]
fn timing_matters_when_shooting() {
    let mut env = task(TaskKind::Shoot);
    let (mut stop, mut forward) = (0, 0);
    for seed in 100..124 {
        let o = run(&mut env, seed, Action::Stop);
        assert_ne!(o, Outcome::Success, "a standing shooter never scores (seed {seed})");
        stop += usize::from(o == Outcome::Success);
        forward += usize::from(run(&mut env, seed, Action::Forward) == Outcome::Success);
    }
    assert_eq!(stop, 0);
    // Driving straight at once mostly meets the ball too early; waiting the right number of
    // steps first (different for every episode) scores far more often.
    let mut timed = 0;
    for seed in 100..124 {
        timed += usize::from((0..60).step_by(3).any(|wait| {
            env.reset(seed).unwrap();
            loop {
                let a = if env.steps() < wait { Action::Stop } else { Action::Forward };
                if let Some(o) = env.step(a).unwrap().outcome {
                    return o == Outcome::Success;
                }
            }
        }));
    }
    assert!(forward < 8, "forward at once scored {forward}/24");
    assert!(timed >= forward + 8, "the best wait scored {timed}/24, forward at once {forward}");
}

#[test]
fn passing_starts_with_a_still_ball_in_front_of_the_passer() {
    let mut env = task(TaskKind::Pass);
    assert_eq!(env.learner(), PASSER);
    for seed in 0..30 {
        env.reset(seed).unwrap();
        let w = env.soccer().world();
        assert_eq!(w.ball_velocity(), [0.0, 0.0]);
        let p = w.robot_pose(PASSER);
        let [bx, by] = w.ball_position();
        let ahead = (bx - p.x) * p.heading.cos() + (by - p.y) * p.heading.sin();
        assert!(ahead > 0.3 && ahead < 0.65, "{ahead}");
        let s = w.robot_pose(SHOOTER);
        let d = (s.x - bx).hypot(s.y - by);
        assert!((0.99..=1.61).contains(&d), "{d}");
        assert!(env.features().ball_visible, "the passer sees the ball at the start");
    }
}

#[test]
fn episodes_end_and_a_finished_episode_cannot_be_stepped() {
    let mut cfg = TaskConfig::of(TaskKind::Pass);
    cfg.max_steps = 5;
    let mut env = Task::new(SoccerConfig::default(), cfg, 3).unwrap();
    let mut last = None;
    for _ in 0..5 {
        last = env.step(Action::Stop).unwrap().outcome;
    }
    assert_eq!(last, Some(Outcome::Timeout));
    assert!(env.is_done());
    assert!(env.step(Action::Stop).is_err());
    env.reset(4).unwrap();
    assert!(!env.is_done());
    assert_eq!(env.steps(), 0);
}

#[test]
fn same_seed_same_episode_bit_for_bit() {
    let trace = |seed: u64| {
        let mut env = task(TaskKind::Shoot);
        env.reset(seed).unwrap();
        let mut out = Vec::new();
        for k in 0..40 {
            let a = Action::ALL[(k / 5) % Action::COUNT];
            let t = env.step(a).unwrap();
            out.extend(env.features().as_array().iter().map(|v| v.to_bits()));
            if t.done() {
                break;
            }
        }
        out
    };
    assert_eq!(trace(11), trace(11));
    assert_ne!(trace(11), trace(12));
}

/// A step without the learner's look changes nothing but when the camera renders: looking at
/// some steps only measures there what looking at every step measures, in both noise modes, and
/// the steps, rewards and outcomes are the same.
#[test]
fn looking_later_measures_what_looking_at_once_measures() {
    use cvasoccer_sim::camera::NoiseMode;
    for (kind, noise) in [
        (TaskKind::Shoot, NoiseMode::Sim),
        (TaskKind::Pass, NoiseMode::Sim),
        (TaskKind::Shoot, NoiseMode::Real),
    ] {
        let mut soccer = SoccerConfig::default();
        soccer.camera.noise = noise;
        let config = TaskConfig { gap_start: [4, 4], gap_length: [6, 6], ..TaskConfig::of(kind) };
        let mut eager = Task::new(soccer.clone(), config.clone(), 3).unwrap();
        let mut lazy = Task::new(soccer, config, 3).unwrap();
        let (mut looks, mut seen) = (0, 0);
        for k in 0..60 {
            let a = Action::ALL[(k / 4) % Action::COUNT];
            let te = eager.step(a).unwrap();
            let tl = lazy.step_unseen(a).unwrap();
            assert_eq!((te.reward, te.outcome, te.events), (tl.reward, tl.outcome, tl.events));
            let stale = *lazy.features();
            if noise == NoiseMode::Sim {
                assert!(!lazy.has_looked(), "step {k}");
            }
            if k % 3 == 2 || te.done() {
                let f = *lazy.look().unwrap();
                assert!(lazy.has_looked());
                assert_eq!(
                    f.as_array().map(f32::to_bits),
                    eager.features().as_array().map(f32::to_bits)
                );
                assert_eq!(f.ball_visible, eager.features().ball_visible);
                // A second look renders nothing new.
                assert_eq!(lazy.look().unwrap().as_array(), f.as_array());
                looks += 1;
                seen += usize::from(f.ball_visible || f.goal_visible);
            } else if noise == NoiseMode::Sim {
                // Until it looks, the learner keeps its last look's features.
                assert_eq!(lazy.features().as_array(), stale.as_array());
            }
            if te.done() {
                break;
            }
        }
        assert!(looks >= 5 && seen >= 3, "{kind:?} {noise:?}: {looks} looks, {seen} with objects");
    }
}

#[test]
fn bad_settings_are_rejected() {
    let bad = |f: &dyn Fn(&mut TaskConfig)| {
        let mut c = TaskConfig::default();
        f(&mut c);
        assert!(c.validate().is_err(), "{c:?}");
        assert!(Task::new(SoccerConfig::default(), c, 0).is_err());
    };
    bad(&|c| c.max_steps = 0);
    bad(&|c| c.kick_speed = [0.9, 0.5]);
    bad(&|c| c.kick_speed = [0.0, 0.5]);
    bad(&|c| c.aim_noise = -1.0);
    bad(&|c| c.shooter_distance = [f32::NAN, 1.0]);
    bad(&|c| c.cross_ahead = [0.5, 0.4]);
    bad(&|c| c.pass_radius = 0.0);
    bad(&|c| c.feature_noise = -0.1);
    assert!(TaskConfig::default().validate().is_ok());
}

#[test]
fn feature_noise_has_the_documented_size_and_spares_unseen_objects() {
    let f = Features { ball: [80.0, 60.0, 314.0, 10.0], ball_visible: true, ..Features::default() };
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    assert_eq!(add_feature_noise(&f, 0.0, &mut rng), f);
    let n = 4000;
    let (mut s1, mut s2, mut sa) = (0.0f64, 0.0f64, 0.0f64);
    for _ in 0..n {
        let g = add_feature_noise(&f, 1.5, &mut rng);
        assert_eq!(g.goal, [0.0; 11]);
        assert_eq!(g.robot, [0.0; 5]);
        let e = f64::from(g.ball[0] - f.ball[0]);
        s1 += e;
        s2 += e * e;
        sa += f64::from(g.ball[2] - f.ball[2]).powi(2);
    }
    let (mean, sd) = (s1 / n as f64, (s2 / n as f64).sqrt());
    assert!(mean.abs() < 0.1, "{mean}");
    assert!((sd - 1.5).abs() < 0.1, "{sd}");
    // The area's noise is sigma times the perimeter 2·sqrt(π·A) = 2π·10 for A = 100π.
    let sd_area = (sa / n as f64).sqrt();
    let expected = 1.5 * 2.0 * (std::f64::consts::PI * 314.0).sqrt();
    assert!((sd_area / expected - 1.0).abs() < 0.06, "{sd_area} vs {expected}");
}

//! Fig. 6: both learned policies in one episode.

use cvasoccer_experiments::tables::{Fig6Config, fig6};
use cvasoccer_sim::perception::SoccerConfig;
use cvasoccer_sim::robot::Action;
use cvasoccer_sim::task::{PassStyle, Task, TaskConfig, TaskKind};
use cvasoccer_sim::world::{PASSER, SHOOTER};

#[test]
fn in_the_joint_task_the_ball_waits_for_the_passer_and_both_robots_see() {
    let c = TaskConfig { pass_style: PassStyle::Pushed, ..TaskConfig::of(TaskKind::Shoot) };
    let mut task = Task::new(SoccerConfig::default(), c, 5).unwrap();
    task.observe_both().unwrap();
    assert!(!task.kick_pending(), "no scripted kick");
    for _ in 0..40 {
        task.step_both([Action::Stop, Action::Stop]).unwrap();
    }
    assert_eq!(task.soccer().world().ball_velocity(), [0.0, 0.0], "nobody pushed it");
    // The passer starts facing the ball: driving at it pushes it.
    let mut touched = false;
    for _ in 0..60 {
        let t = task.step_both([Action::Stop, Action::Forward]).unwrap();
        touched |= t.events.ball_touched[PASSER];
        if t.done() {
            break;
        }
    }
    assert!(touched && task.soccer().world().ball_speed() > 0.1);
    assert!(task.features_of(PASSER).ball_visible || task.features_of(SHOOTER).ball_visible);
}

#[test]
fn both_learners_play_together_and_the_counts_add_up() {
    let mut c = Fig6Config::default();
    c.run.explore.episodes = 60;
    c.run.learn = c.run.learn.with_episodes(80);
    c.run.learn.eval_trials = 10;
    c.trials = 12;
    c.animated_trial = 1;
    c.frame_every = 3;
    let (f, frames) = fig6(&c, None).unwrap();
    assert_eq!(f.trials, 12);
    assert_eq!(f.outcomes.trials(), 12);
    assert!(f.success <= f.received + 1e-9 && f.received <= f.passed + 1e-9, "{f:?}");
    assert!(f.alone.iter().all(|a| (0.0..=100.0).contains(a)));
    assert_eq!(frames.len(), f.animated_steps.div_ceil(3) + 1);
    assert!(
        frames
            .iter()
            .all(|fr| fr.width == frames[0].width && fr.rgb.len() == fr.width * fr.height * 3)
    );
    assert_eq!(f.pairs.len(), 1);
    assert_eq!(
        (f.pairs[0].seed, f.pairs[0].success, f.pairs[0].alone),
        (c.seed, f.success, f.alone)
    );
    assert_eq!(f.success_spread(), (f.success, 0.0));
    // Results written before `pairs` existed still read, with no pairs.
    let mut old = serde_json::to_value(&f).unwrap();
    old.as_object_mut().unwrap().remove("pairs");
    let back: cvasoccer_experiments::tables::Fig6 = serde_json::from_value(old).unwrap();
    assert!(back.pairs.is_empty() && back.success == f.success);
    let bad = Fig6Config { animated_trial: 12, ..c.clone() };
    assert!(fig6(&bad, None).unwrap_err().to_string().contains("fig6.animated_trial"));
    let bad = Fig6Config { seeds: 0, ..c.clone() };
    assert!(fig6(&bad, None).unwrap_err().to_string().contains("fig6.seeds"));
    let bad = Fig6Config { seed: u64::MAX, seeds: 2, ..c.clone() };
    assert!(fig6(&bad, None).unwrap_err().to_string().contains("overflows"));
    // Three pairs: the first is the single pair's run bit for bit (animation included), each
    // other one its own seed's single run.
    let three = Fig6Config { seeds: 3, ..c.clone() };
    let (g, frames3) = fig6(&three, None).unwrap();
    assert_eq!(g.pairs.len(), 3);
    assert_eq!(g.pairs[0], f.pairs[0]);
    assert_eq!(
        (g.success, g.outcomes.trials(), g.animated_steps),
        (f.success, 12, f.animated_steps)
    );
    assert_eq!(frames3.len(), frames.len());
    assert!(frames3.iter().zip(&frames).all(|(a, b)| a.rgb == b.rgb));
    let (third, _) = fig6(&Fig6Config { seed: c.seed + 2, ..c.clone() }, None).unwrap();
    assert_eq!(g.pairs[2], third.pairs[0]);
    assert_eq!(
        g.pairs.iter().map(|p| p.seed).collect::<Vec<_>>(),
        [c.seed, c.seed + 1, c.seed + 2]
    );
    let (mean, std) = g.success_spread();
    let v: Vec<f64> = g.pairs.iter().map(|p| p.success).collect();
    assert!((mean - v.iter().sum::<f64>() / 3.0).abs() < 1e-12);
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / 2.0;
    assert!((std - var.sqrt()).abs() < 1e-12);
}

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
    let bad = Fig6Config { animated_trial: 12, ..c };
    assert!(fig6(&bad, None).unwrap_err().to_string().contains("fig6.animated_trial"));
}

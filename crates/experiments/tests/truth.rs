//! The true-state reference learner: its vectors, its views of the truth, its errors, and what
//! it learns against the current features where anticipation is needed.

use cvasoccer_experiments::{
    ExplorationLog, FLAG_LOST, FLAG_PREDICTED, FLAG_SEEN, Object, RunConfig, StateBuilder,
    StateKind, TruthView, TruthViews, explore, run,
};
use cvasoccer_sim::task::{TaskConfig, TaskKind, TrueState};
use cvasoccer_sim::vision::Features;

fn truth(k: f32) -> TrueState {
    TrueState {
        ball: [k, 2.0 * k, 3.0 * k, 4.0 * k],
        goal: [-k, -2.0 * k, 0.5],
        robot: [10.0 + k, 11.0, 0.0, 1.0, 0.25],
    }
}

fn seeing(ball: bool, goal: bool) -> Features {
    Features { ball_visible: ball, goal_visible: goal, ..Features::default() }
}

fn builder(view: TruthViews) -> StateBuilder {
    StateBuilder::without_models(StateKind::Truth, &[Object::Ball, Object::Goal], 0)
        .unwrap()
        .viewing_truth(view)
}

#[test]
fn the_true_state_is_copied_in_view_or_not() {
    let mut b = builder(TruthViews::default());
    assert_eq!(b.dim(), 4 + 1 + 3 + 1);
    assert_eq!(b.blocks(), vec![(0, 5), (5, 4)]);
    let x = b.push_with_truth(&[1.0, 0.0], &seeing(false, false), &truth(1.0)).unwrap();
    assert_eq!(x, [1.0, 2.0, 3.0, 4.0, FLAG_SEEN, -1.0, -2.0, 0.5, FLAG_SEEN]);
    // The passer's block of the shooting task.
    let mut all =
        StateBuilder::without_models(StateKind::Truth, Object::observed_in(TaskKind::Shoot), 0)
            .unwrap();
    let x = all.push_with_truth(&[0.0, 0.0], &seeing(true, true), &truth(2.0)).unwrap();
    assert_eq!(&x[9..], &[12.0, 11.0, 0.0, 1.0, 0.25, FLAG_SEEN]);
}

#[test]
fn the_camera_views_of_the_truth_hide_and_hold_what_is_out_of_view() {
    let view =
        TruthViews { ball: TruthView::Held, goal: TruthView::InView, ..TruthViews::default() };
    let mut b = builder(view);
    // Never seen since the reset: held or not, nothing to hold.
    let x = b.push_with_truth(&[0.0, 0.0], &seeing(false, false), &truth(1.0)).unwrap().to_vec();
    assert_eq!(x, [0.0, 0.0, 0.0, 0.0, FLAG_LOST, 0.0, 0.0, 0.0, FLAG_LOST]);
    let x = b.push_with_truth(&[0.0, 0.0], &seeing(true, true), &truth(2.0)).unwrap().to_vec();
    assert_eq!(x, [2.0, 4.0, 6.0, 8.0, FLAG_SEEN, -2.0, -4.0, 0.5, FLAG_SEEN]);
    // Out of view: the ball keeps its last true value however long, the goal is lost at once.
    for k in 3..10 {
        let x = b
            .push_with_truth(&[0.0, 0.0], &seeing(false, false), &truth(k as f32))
            .unwrap()
            .to_vec();
        assert_eq!(x, [2.0, 4.0, 6.0, 8.0, FLAG_PREDICTED, 0.0, 0.0, 0.0, FLAG_LOST], "step {k}");
    }
    let x = b.push_with_truth(&[0.0, 0.0], &seeing(true, false), &truth(7.0)).unwrap().to_vec();
    assert_eq!(&x[..5], &[7.0, 14.0, 21.0, 28.0, FLAG_SEEN]);
    // A new episode forgets the held value.
    b.reset();
    let x = b.push_with_truth(&[0.0, 0.0], &seeing(false, false), &truth(1.0)).unwrap().to_vec();
    assert_eq!(&x[..5], &[0.0, 0.0, 0.0, 0.0, FLAG_LOST]);
}

#[test]
fn the_true_state_without_a_truth_is_an_error_naming_it() {
    let mut b = builder(TruthViews::default());
    let err = b.push(&[0.0, 0.0], &seeing(true, true)).unwrap_err().to_string();
    assert!(err.contains("'truth' state") && err.contains("none was given"), "{err}");
    // A log of features alone (as one built from arrays) cannot fit a true-state learner.
    let mut cfg = RunConfig::default();
    cfg.explore.episodes = 2;
    let log = explore(&cfg.soccer, &cfg.task(TaskKind::Shoot), &cfg.explore, 1).unwrap();
    assert!(log.episodes.iter().flatten().all(|s| s.truth.is_some()));
    assert!(b.replay(&log).is_ok());
    let mut stripped = ExplorationLog { episodes: log.episodes.clone() };
    stripped.episodes[1][3].truth = None;
    let err = b.replay(&stripped).unwrap_err().to_string();
    assert!(err.contains("'truth' state"), "{err}");
    // The other kinds never need it.
    let mut cur = StateBuilder::without_models(StateKind::Current, &[Object::Ball], 0).unwrap();
    assert!(cur.replay(&stripped).is_ok());
}

#[test]
fn with_the_true_state_the_learner_anticipates_where_the_current_features_cannot() {
    // The anticipation setting: the passer's run-up and kick happen mostly out of the shooter's
    // view, and the rolling ball is hidden for 30-50 steps. One tuning seed, a short training.
    let mut cfg = RunConfig::default();
    cfg.shoot = TaskConfig::anticipation(TaskKind::Shoot);
    cfg.learn = cfg.learn.with_episodes(3000);
    cfg.learn.eval_trials = 200;
    let seed = 101;
    let truth = run(&cfg, TaskKind::Shoot, StateKind::Truth, seed, None).unwrap().success_rate;
    let current = run(&cfg, TaskKind::Shoot, StateKind::Current, seed, None).unwrap().success_rate;
    assert!(truth >= 0.85, "the true state: {truth}");
    assert!(truth >= current + 0.15, "the true state {truth} against current features {current}");
    // Seen only as the camera sees it, the truth is worth no more than the current features.
    cfg.learn.truth_view = TruthViews::all(TruthView::InView);
    let in_view = run(&cfg, TaskKind::Shoot, StateKind::Truth, seed, None).unwrap().success_rate;
    assert!(in_view <= truth - 0.15, "the truth in view {in_view} against always {truth}");
}

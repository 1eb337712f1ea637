//! The task diagnostic: the scripted shooters tell the default task from the anticipation
//! setting.

use cvasoccer_experiments::tables::{SpeedCurvesConfig, speed_curves};
use cvasoccer_experiments::{DiagnosticConfig, RunConfig, Scripted, StateKind, diagnose};
use cvasoccer_sim::task::{TaskConfig, TaskKind};

/// 40 episodes of each shooter at kicks of 0.55–0.8 m/s and `task`'s visibility gap.
fn quick(task: TaskConfig) -> DiagnosticConfig {
    DiagnosticConfig {
        gaps: vec![[task.gap_start, task.gap_length]],
        task,
        speeds: vec![0.675],
        spread: 0.125,
        trials: 40,
        ..Default::default()
    }
}

#[test]
fn the_anticipation_setting_defeats_the_reactive_shooter_but_not_the_oracle() {
    let d = diagnose(&quick(TaskConfig::anticipation(TaskKind::Shoot)), None).unwrap();
    let (reactive, oracle) =
        (d.success(0, Scripted::Reactive).unwrap(), d.success(0, Scripted::Oracle).unwrap());
    assert!(oracle >= reactive + 30.0, "oracle {oracle} %, reactive {reactive} %");
    assert!(reactive <= 50.0, "reactive {reactive} %");
    // The same kicks without the gap: steering by the current image is enough.
    let d = diagnose(&quick(TaskConfig::of(TaskKind::Shoot)), None).unwrap();
    let reactive = d.success(0, Scripted::Reactive).unwrap();
    assert!(reactive >= 80.0, "reactive {reactive} % in the default task");
}

#[test]
fn the_kick_direction_is_an_axis_of_the_grid() {
    let config = DiagnosticConfig {
        kick_angles: vec![[0.6, 1.0], [2.2, 2.6]],
        ..quick(TaskConfig::of(TaskKind::Shoot))
    };
    let d = diagnose(&config, None).unwrap();
    assert_eq!(d.points.len(), 2);
    assert_eq!(d.points[0].kick_angle, Some([0.6, 1.0]));
    assert_eq!(d.points[1].kick_angle, Some([2.2, 2.6]));
    let score = |i, p| d.success(i, p).unwrap();
    // A ball passed from ahead stays in view as it comes: the current image suffices. One from
    // behind defeats the reactive shooter and the oracle's interception alike.
    let (ahead, behind) = (score(0, Scripted::Reactive), score(1, Scripted::Reactive));
    assert!(
        ahead >= 85.0 && ahead >= behind + 30.0,
        "reactive: ahead {ahead} %, behind {behind} %"
    );
    let (ahead, behind) = (score(0, Scripted::Oracle), score(1, Scripted::Oracle));
    assert!(ahead >= 85.0 && behind <= 40.0, "oracle: ahead {ahead} %, behind {behind} %");
    // Without directions, the grid plays the task's own.
    let d = diagnose(&quick(TaskConfig::of(TaskKind::Shoot)), None).unwrap();
    assert_eq!(d.points[0].kick_angle, Some(TaskConfig::of(TaskKind::Shoot).kick_angle));
}

#[test]
fn bad_diagnostic_settings_are_refused() {
    for (c, field) in [
        (DiagnosticConfig { speeds: vec![], ..Default::default() }, "diagnostic.speeds"),
        (DiagnosticConfig { speeds: vec![f32::NAN], ..Default::default() }, "diagnostic.speeds"),
        (DiagnosticConfig { speeds: vec![50.0], ..Default::default() }, "diagnostic.speeds"),
        (DiagnosticConfig { spread: -1.0, ..Default::default() }, "diagnostic.spread"),
        (DiagnosticConfig { trials: 0, ..Default::default() }, "diagnostic.trials"),
        (DiagnosticConfig { gaps: vec![], ..Default::default() }, "diagnostic.gaps"),
        (
            DiagnosticConfig { gaps: vec![[[5, 2], [0, 0]]], ..Default::default() },
            "diagnostic.gaps",
        ),
        (
            DiagnosticConfig { kick_angles: vec![[2.0, 1.0]], ..Default::default() },
            "diagnostic.kick_angles",
        ),
        (
            DiagnosticConfig { kick_angles: vec![[0.6, 1.0]; 11], ..Default::default() },
            "diagnostic.kick_angles",
        ),
    ] {
        let e = diagnose(&c, None).unwrap_err().to_string();
        assert!(e.contains(field), "{e}");
    }
}

#[test]
fn the_learners_are_scored_at_every_point_of_the_grid() {
    // A short training: enough for the learners to score in the default task, far from the
    // report's budget.
    let mut run = RunConfig::default();
    run.explore.episodes = 40;
    run.learn = run.learn.with_episodes(600);
    let config = SpeedCurvesConfig {
        run,
        states: vec![StateKind::Current, StateKind::Cva],
        seed: 3,
        trials: 30,
    };
    // Two directions: the learners play the task's own (the second here) only.
    let grid = DiagnosticConfig {
        speeds: vec![0.5, 1.0],
        gaps: vec![[[0, 0], [0, 0]], [[10, 20], [30, 50]]],
        trials: 10,
        kick_angles: vec![[0.6, 1.0], TaskConfig::of(TaskKind::Shoot).kick_angle],
        ..Default::default()
    };
    let s = speed_curves(&config, &grid, None).unwrap();
    assert_eq!(s.points.len(), 4);
    assert_eq!(s.points[0], ([[0, 0], [0, 0]], 0.5));
    assert_eq!(s.points[3], ([[10, 20], [30, 50]], 1.0));
    assert_eq!(s.curves.iter().map(|c| c.state).collect::<Vec<_>>(), config.states);
    for c in &s.curves {
        assert_eq!(c.success.len(), 4);
        assert!(c.success.iter().all(|&p| (0.0..=100.0).contains(&p)), "{c:?}");
        // Trained without a gap, every learner scores at the slower kicks in view.
        assert!(c.success[0] >= 20.0, "{c:?}");
    }
    // The same settings give the same curves.
    assert_eq!(speed_curves(&config, &grid, None).unwrap(), s);
    for (bad, field) in [
        (SpeedCurvesConfig { trials: 0, ..config.clone() }, "speed_curves.trials"),
        (SpeedCurvesConfig { states: vec![], ..config.clone() }, "speed_curves.states"),
        (
            SpeedCurvesConfig { states: vec![StateKind::Cva, StateKind::Cva], ..config.clone() },
            "speed_curves.states",
        ),
    ] {
        let e = speed_curves(&bad, &grid, None).unwrap_err().to_string();
        assert!(e.contains(field), "{e}");
    }
}

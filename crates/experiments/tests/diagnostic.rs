//! The task diagnostic: the scripted shooters tell the default task from the anticipation
//! setting.

use cvasoccer_experiments::{DiagnosticConfig, Scripted, diagnose};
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
    ] {
        let e = diagnose(&c, None).unwrap_err().to_string();
        assert!(e.contains(field), "{e}");
    }
}

//! The committed configs under `configs/` are valid settings, and the anticipation config is the
//! anticipation setting of the code.

use std::path::Path;

use cvasoccer_experiments::report::ReproduceConfig;
use cvasoccer_sim::task::{TaskConfig, TaskKind};

fn configs() -> Vec<std::path::PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    files.sort();
    files
}

#[test]
fn every_committed_config_is_valid() {
    let files = configs();
    assert!(files.len() >= 3, "{files:?}");
    for f in files {
        let c = ReproduceConfig::from_json_file(&f).unwrap_or_else(|e| panic!("{f:?}: {e}"));
        c.validate().unwrap_or_else(|e| panic!("{f:?}: {e}"));
    }
}

#[test]
fn the_anticipation_config_is_the_anticipation_setting() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs");
    let c = ReproduceConfig::from_json_file(&dir.join("table2_anticipation.json")).unwrap();
    for kind in TaskKind::ALL {
        let want = TaskConfig::anticipation(kind);
        assert_eq!(c.table2.run.task(kind), want, "{kind:?}");
    }
    // The diagnostic's gapped rows use the same gap.
    let d = ReproduceConfig::from_json_file(&dir.join("diagnostic.json")).unwrap().diagnostic;
    let a = TaskConfig::anticipation(TaskKind::Shoot);
    assert!(d.gaps.contains(&[a.gap_start, a.gap_length]));
    assert_eq!(d.gaps, ReproduceConfig::default().diagnostic.gaps);
}

#[test]
fn the_paper_preset_runs_end_to_end() {
    use cvasoccer_core::model::{CvaMethod, EstimatorKind};
    use cvasoccer_core::order::{LagRule, PastRule};
    use cvasoccer_experiments::{StateKind, run};
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs");
    let mut c = ReproduceConfig::from_json_file(&dir.join("paper.json")).unwrap().table2.run;
    // The paper's recipe: its lag rule, the literal CVA, the window estimator, one-step Watkins
    // Q-learning (λ = 0, traces cut), all n* states, no coasting.
    assert_eq!(c.search.lag_rule, LagRule::Paper);
    assert_eq!(c.search.method, CvaMethod::PaperLiteral);
    assert_eq!(c.search.past, PastRule::Search);
    assert_eq!(c.search.estimator, EstimatorKind::Window);
    assert!(!c.learn.q.sarsa && c.learn.q.lambda == 0.0 && c.learn.q.cut_traces);
    assert_eq!(c.learn.coast_steps, 0);
    assert_eq!(
        c,
        cvasoccer_experiments::RunConfig::paper(),
        "configs/paper.json is RunConfig::paper()"
    );
    c.explore.episodes = 60;
    c.learn = c.learn.with_episodes(60);
    c.learn.eval_trials = 20;
    for task in TaskKind::ALL {
        let r = run(&c, task, StateKind::Cva, 3, None).unwrap();
        assert_eq!(r.outcomes.trials(), 20);
        assert!((0.0..=1.0).contains(&r.success_rate));
        // Every object contributes all n* of its states, plus its flag.
        let states: usize = r.models.iter().map(|m| m.2).sum();
        assert_eq!(r.input_dim, states + r.models.len(), "{task:?}: {:?}", r.models);
    }
}

#[test]
fn every_state_kind_has_its_tuned_quantiser_unless_one_is_set_for_all() {
    use cvasoccer_core::rl::TileConfig;
    use cvasoccer_experiments::{QuantizerKind, RunConfig, StateKind, TUNED_MEMORY, TUNED_TILES};
    let run = RunConfig::default();
    let (shoot_memory, pass_memory) = TUNED_MEMORY;
    for (kind, shoot, pass) in TUNED_TILES {
        let q = run.learn.for_state(kind).quantizer;
        for (task, tiles, memory) in
            [(TaskKind::Shoot, shoot, shoot_memory), (TaskKind::Pass, pass, pass_memory)]
        {
            match q.for_task(task) {
                QuantizerKind::Tiles(t) => {
                    assert_eq!(t.tiles_per_dim, tiles, "{kind:?} {task:?}");
                    assert_eq!(t.memory_size, memory, "{kind:?} {task:?}");
                    assert_eq!(t.n_tilings, 8, "{kind:?} {task:?}");
                }
                other => panic!("{kind:?}: {other:?}"),
            }
        }
    }
    let kinds: Vec<StateKind> = TUNED_TILES.iter().map(|t| t.0).collect();
    assert_eq!(kinds, StateKind::WITH_TRUTH.to_vec(), "one tuned resolution per kind, in order");
    // A quantiser of one's own applies to every kind, through a JSON config too.
    let c = ReproduceConfig::from_json(
        r#"{"table2": {"run": {"learn": {"quantizer": {"Tiles": {"tiles_per_dim": 5}}}}}}"#,
    )
    .unwrap();
    c.validate().unwrap();
    for kind in StateKind::WITH_TRUTH {
        let q = c.table2.run.learn.for_state(kind).quantizer;
        assert_eq!(
            q,
            QuantizerKind::Tiles(TileConfig { tiles_per_dim: 5, ..TileConfig::default() })
        );
    }
    // Both set: refused, naming the setting.
    let mut both = RunConfig::default();
    both.learn.quantizer = QuantizerKind::Tiles(TileConfig::default());
    both.learn.per_state.truncate(1);
    let e = both.validate().unwrap_err().to_string();
    assert!(e.contains("learn.per_state"), "{e}");
}

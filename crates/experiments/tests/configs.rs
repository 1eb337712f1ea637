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

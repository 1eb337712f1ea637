//! Settings from JSON: one merge, snake_case variant names, errors that name the setting.

use cvasoccer_sim::camera::NoiseMode;
use cvasoccer_sim::config::{from_json_checked, from_json_onto, merge_json, same_variant};
use cvasoccer_sim::perception::SoccerConfig;
use cvasoccer_sim::task::{TaskConfig, TaskKind};

#[test]
fn variants_are_accepted_in_snake_case_as_in_their_serialised_spelling() {
    for spelling in ["Real", "real"] {
        let c: SoccerConfig =
            from_json_checked(&format!(r#"{{"camera": {{"noise": "{spelling}"}}}}"#)).unwrap();
        assert_eq!(c.camera.noise, NoiseMode::Real);
    }
    for spelling in ["Pass", "pass"] {
        let t: TaskConfig = from_json_checked(&format!(r#"{{"kind": "{spelling}"}}"#)).unwrap();
        assert_eq!(t.kind, TaskKind::Pass);
    }
    assert!(same_variant("KMeans", "k_means") && same_variant("ByTask", "bytask"));
    assert!(!same_variant("Tiles", "bins"));
}

#[test]
fn a_partial_config_keeps_the_values_of_its_base_not_the_bare_defaults() {
    let base = TaskConfig::of(TaskKind::Pass);
    assert_ne!(base, TaskConfig::default());
    let t: TaskConfig = from_json_onto(&base, r#"{"max_steps": 77}"#).unwrap();
    assert_eq!(t.max_steps, 77);
    assert_eq!(TaskConfig { max_steps: base.max_steps, ..t }, base);
}

#[test]
fn a_snake_case_variant_merges_into_the_default_variant_and_another_replaces_it() {
    let mut base = serde_json::json!({"q": {"Tiles": {"n": 8, "m": 6}}, "r": 1});
    merge_json(&mut base, &serde_json::json!({"q": {"tiles": {"m": 4}}}), "").unwrap();
    assert_eq!(base, serde_json::json!({"q": {"Tiles": {"n": 8, "m": 4}}, "r": 1}));
    merge_json(&mut base, &serde_json::json!({"q": {"bins": {"k": 3}}}), "").unwrap();
    assert_eq!(base, serde_json::json!({"q": {"bins": {"k": 3}}, "r": 1}));
    let mut base = serde_json::json!({"q": {"Tiles": {"n": 8}}});
    let e = merge_json(&mut base, &serde_json::json!({"q": {"tiles": {"nn": 1}}}), "");
    assert_eq!(e, Err("q.tiles.nn".to_owned()));
}

#[test]
fn errors_name_the_setting_by_its_path() {
    let e = from_json_onto(&SoccerConfig::default(), r#"{"camera": {"widht": 3}}"#).unwrap_err();
    assert_eq!(e.field.as_deref(), Some("camera.widht"));
    assert_eq!(e.message, "unknown setting `camera.widht`");
    let e =
        from_json_onto(&SoccerConfig::default(), r#"{"camera": {"noise": "loud"}}"#).unwrap_err();
    assert_eq!(e.field.as_deref(), Some("camera.noise"));
    assert!(e.message.starts_with("camera.noise: unknown variant `loud`"), "{}", e.message);
    let e = from_json_onto(&SoccerConfig::default(), "[1]").unwrap_err();
    assert_eq!((e.field, e.message.as_str()), (None, "the settings must be a JSON object"));
}

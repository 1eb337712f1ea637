//! Serialised snapshots are checked before they reach the physics: an intact one continues bit
//! for bit, an edited, corrupted, oversized or mismatched one is refused with an error naming
//! the problem, and random mutations never panic.

use cvasoccer_sim::perception::{
    MAX_SNAPSHOT_BYTES, Soccer, SoccerConfig, SoccerSnapshot, Viewers,
};
use cvasoccer_sim::robot::Action;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn run(soccer: &mut Soccer, steps: usize) -> Vec<f32> {
    let mut out = Vec::new();
    for t in 0..steps {
        let a = Action::ALL[t % Action::COUNT];
        soccer.step([a, Action::ALL[(3 * t) % Action::COUNT]], Viewers::All).expect("step");
        for i in 0..2 {
            let p = soccer.world().robot_pose(i);
            out.extend([p.x, p.y, p.heading]);
        }
        out.extend(soccer.world().ball_position());
    }
    out
}

fn live() -> Soccer {
    let mut soccer = Soccer::new(SoccerConfig::default(), 3).expect("world");
    run(&mut soccer, 40);
    soccer
}

/// The envelope with `edit` applied to its state and the checksum made to match again.
fn resealed(json: &str, edit: impl FnOnce(&mut serde_json::Value)) -> String {
    let mut env: serde_json::Value = serde_json::from_str(json).expect("envelope");
    let mut state: serde_json::Value =
        serde_json::from_str(env["state"].as_str().expect("state")).expect("state json");
    edit(&mut state);
    let text = state.to_string();
    env["crc32"] = crc32fast::hash(text.as_bytes()).into();
    env["state"] = text.into();
    env.to_string()
}

#[test]
fn an_intact_snapshot_continues_bit_for_bit() {
    let mut a = live();
    let json = a.snapshot().to_json().expect("to_json");
    let expected = run(&mut a, 60);
    let snap = SoccerSnapshot::from_json(&json).expect("from_json");
    let mut b = Soccer::new(snap.config(), 99).expect("world");
    b.restore(&snap).expect("restore");
    assert_eq!(run(&mut b, 60), expected);
}

#[test]
fn edited_or_mismatched_snapshots_are_refused_naming_the_problem() {
    let json = live().snapshot().to_json().expect("to_json");
    // One changed digit anywhere in the state: the checksum.
    let pos = json.find("\\\"steps\\\":").expect("steps") + 10;
    let mut edited = json.clone().into_bytes();
    edited[pos] = if edited[pos] == b'1' { b'2' } else { b'1' };
    let err = SoccerSnapshot::from_json(std::str::from_utf8(&edited).unwrap()).unwrap_err();
    assert!(err.to_string().contains("checksum"), "{err}");
    // Edits with a matching checksum still have to fit the world their config builds.
    let cases: Vec<(String, &str)> = vec![
        (resealed(&json, |s| s["world"]["config"]["dt"] = 0.0.into()), "world.dt"),
        (resealed(&json, |s| s["camera"]["width"] = 0.into()), "width"),
        (
            resealed(&json, |s| {
                s["world"]["physics"]["integration_parameters"]["num_solver_iterations"] =
                    u64::MAX.into();
            }),
            "solver parameters",
        ),
        (
            resealed(&json, |s| {
                s["world"]["handles"]["ball"] = serde_json::json!({"index": 7, "generation": 0});
            }),
            "handles",
        ),
        (
            resealed(&json, |s| {
                s["world"]["physics"]["bodies"]["bodies"]["len"] = 2.into();
            }),
            "snapshot",
        ),
    ];
    for (text, what) in cases {
        let err = SoccerSnapshot::from_json(&text).expect_err(what).to_string();
        assert!(err.contains(what), "{what}: {err}");
    }
    // Another format version, something that is not a snapshot, and too many bytes.
    let other = json.replacen("\"version\":1", "\"version\":2", 1);
    assert!(SoccerSnapshot::from_json(&other).unwrap_err().to_string().contains("version 2"));
    assert!(
        SoccerSnapshot::from_json("[1, 2]").unwrap_err().to_string().contains("not a serialised")
    );
    let huge = " ".repeat(MAX_SNAPSHOT_BYTES + 1);
    assert!(SoccerSnapshot::from_json(&huge).unwrap_err().to_string().contains("limit"));
    // A snapshot restores only into a world of its own configuration.
    let snap = SoccerSnapshot::from_json(&json).expect("from_json");
    let mut config = SoccerConfig::default();
    config.camera.width = 80;
    config.camera.height = 60;
    let mut other_world = Soccer::new(config, 0).expect("world");
    let err = other_world.restore(&snap).unwrap_err().to_string();
    assert!(err.contains("camera"), "{err}");
}

#[test]
fn random_mutations_never_panic() {
    let json = live().snapshot().to_json().expect("to_json");
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut accepted = 0;
    // `make fuzz` raises the count.
    let cases =
        std::env::var("CVASOCCER_FUZZ_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(2000);
    for _ in 0..cases {
        let mut bytes = json.clone().into_bytes();
        for _ in 0..rng.random_range(1..4) {
            let i = rng.random_range(0..bytes.len());
            bytes[i] = b"0123456789-.e\",:{}[]ab"[rng.random_range(0..22)];
        }
        let Ok(text) = String::from_utf8(bytes) else { continue };
        if text == json {
            continue;
        }
        if let Ok(snap) = SoccerSnapshot::from_json(&text) {
            accepted += 1;
            let mut w = Soccer::new(snap.config(), 0).expect("world");
            w.restore(&snap).expect("restore");
            run(&mut w, 5);
        }
    }
    assert_eq!(accepted, 0, "mutated snapshots accepted");
}

//! Serialised snapshots never reach the physics unchecked: an intact one replays and continues bit
//! for bit; an edited, corrupted, oversized or mismatched one is refused with an error naming the
//! problem; random mutations of the text, and of its values with the checksum made to match, never
//! panic, and what is accepted steps normally.

mod common;

use cvasoccer_sim::perception::{
    MAX_SNAPSHOT_BYTES, Soccer, SoccerConfig, SoccerSnapshot, Viewers,
};
use cvasoccer_sim::robot::Action;
use cvasoccer_sim::world::MAX_JOURNAL_STEPS;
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
    run(&mut soccer, 20);
    soccer.world_mut().set_ball([0.5, 0.2], [-1.0, 0.3]).expect("set_ball");
    run(&mut soccer, 20);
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
    let pos = json.find("\\\"actions\\\":\\\"").expect("actions") + 15;
    let mut edited = json.clone().into_bytes();
    edited[pos] = if edited[pos] == b'1' { b'2' } else { b'1' };
    let err = SoccerSnapshot::from_json(std::str::from_utf8(&edited).unwrap()).unwrap_err();
    assert!(err.to_string().contains("checksum"), "{err}");
    // Edits with a matching checksum are checked as the world checks its own input, and the replay
    // must end where the recorded bodies are.
    let actions = |s: &serde_json::Value| s["world"]["actions"].as_str().unwrap().to_string();
    let cases: Vec<(String, &str)> = vec![
        (resealed(&json, |s| s["world"]["config"]["dt"] = 0.0.into()), "world.dt"),
        (resealed(&json, |s| s["camera"]["width"] = 0.into()), "width"),
        (resealed(&json, |s| s["world"]["actions"] = "09".into()), "digits 0 to 6"),
        (resealed(&json, |s| s["world"]["actions"] = "012".into()), "even number"),
        (
            resealed(&json, |s| {
                s["world"]["actions"] = "00".repeat(MAX_JOURNAL_STEPS + 1).into();
            }),
            "at most",
        ),
        (
            resealed(&json, |s| {
                let a = actions(s);
                let flipped = if a.starts_with('2') { "3" } else { "2" };
                s["world"]["actions"] = format!("{flipped}{}", &a[1..]).into();
            }),
            "does not reproduce",
        ),
        (resealed(&json, |s| s["world"]["end"]["ball"][0] = 0.25.into()), "does not reproduce"),
        (
            resealed(&json, |s| s["world"]["edits"][0]["position"] = serde_json::json!([9.0, 0.0])),
            "placement before step 20",
        ),
        (resealed(&json, |s| s["world"]["edits"][0]["at"] = 41.into()), "step order"),
        (resealed(&json, |s| s["world"]["physics"] = 0.into()), "unknown field"),
        (resealed(&json, |s| s["features"][0]["ball"][0] = 1e39.into()), "out of range"),
    ];
    for (text, what) in cases {
        let err = SoccerSnapshot::from_json(&text).expect_err(what).to_string();
        assert!(err.contains(what), "{what}: {err}");
    }
    // Another format version, something that is not a snapshot, and too many bytes.
    let other = json.replacen("\"version\":2", "\"version\":1", 1);
    assert!(SoccerSnapshot::from_json(&other).unwrap_err().to_string().contains("version 1"));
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
    let cases = common::cases(2000);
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

#[test]
fn resealed_value_mutations_never_panic_and_what_is_accepted_steps() {
    let json = live().snapshot().to_json().expect("to_json");
    let env: serde_json::Value = serde_json::from_str(&json).expect("envelope");
    let state: serde_json::Value = serde_json::from_str(env["state"].as_str().unwrap()).unwrap();
    let all = common::pointers(&state);
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let cases = common::cases(10_000);
    let (mut accepted, mut refused) = (0, 0);
    for _ in 0..cases {
        let text = resealed(&json, |s| *s = common::mutated(s, &all, &mut rng));
        match SoccerSnapshot::from_json(&text) {
            Ok(snap) => {
                accepted += 1;
                let mut w = Soccer::new(snap.config(), 0).expect("world");
                w.restore(&snap).expect("restore");
                let out = run(&mut w, 5);
                assert!(out.iter().all(|x| x.is_finite()));
            }
            Err(e) => {
                refused += 1;
                assert!(e.to_string().starts_with("invalid config"), "{e}");
            }
        }
    }
    eprintln!("{cases} resealed snapshots: {accepted} accepted and stepped, {refused} refused");
    // Some mutations are harmless (a noise generator's state, a recorded feature) and must be
    // accepted; anything that changes the physics is refused.
    assert!(accepted > 0 && refused > cases / 2, "{accepted} accepted, {refused} refused");
}

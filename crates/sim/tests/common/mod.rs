//! Mutation helpers shared by the fuzzing tests.

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde_json::{Value, json};

/// A random JSON value: numbers at the extremes, strings, the wrong types.
pub fn random_value(rng: &mut ChaCha8Rng) -> Value {
    match rng.random_range(0..12) {
        0 => json!(null),
        1 => json!(rng.random_bool(0.5)),
        2 => json!(rng.random_range(-3.0..3.0)),
        3 => json!(1e30 * rng.random_range(-1.0..1.0)),
        4 => json!(rng.random::<u64>()),
        5 => json!(-rng.random_range(0..10)),
        6 => json!(u32::MAX),
        7 => json!("0123456"[rng.random_range(0..7)..].to_string()),
        8 => json!([]),
        9 => json!({}),
        10 => json!(1e-40),
        _ => json!(rng.random_range(0..8)),
    }
}

/// `v` changed the way a user's typo or a sweep's extreme would change it: a number scaled,
/// negated or nudged (most of the time), or any [`random_value`].
pub fn mutate(v: &Value, rng: &mut ChaCha8Rng) -> Value {
    match v.as_f64() {
        Some(x) if rng.random_bool(0.7) => {
            let factor = [0.0, 0.5, 0.9, 1.1, 2.0, 10.0, 1e3, -1.0][rng.random_range(0..8)];
            let y = if rng.random_bool(0.2) { x + 1e-6 } else { x * factor };
            if v.is_u64() && y >= 0.0 { json!(y.round() as u64) } else { json!(y) }
        }
        _ => random_value(rng),
    }
}

/// Every leaf (and container) of `v` except the root, as JSON pointers.
pub fn pointers(v: &Value) -> Vec<String> {
    fn walk(v: &Value, at: String, out: &mut Vec<String>) {
        match v {
            Value::Object(m) => m.iter().for_each(|(k, x)| walk(x, format!("{at}/{k}"), out)),
            Value::Array(a) => {
                a.iter().enumerate().for_each(|(i, x)| walk(x, format!("{at}/{i}"), out));
            }
            _ => {}
        }
        if !at.is_empty() {
            out.push(at);
        }
    }
    let mut out = Vec::new();
    walk(v, String::new(), &mut out);
    out
}

/// `value` with one to three of the places in `at` mutated by [`mutate`].
pub fn mutated(value: &Value, at: &[String], rng: &mut ChaCha8Rng) -> Value {
    let mut v = value.clone();
    for _ in 0..rng.random_range(1..4) {
        let p = &at[rng.random_range(0..at.len())];
        if let Some(slot) = v.pointer_mut(p) {
            *slot = mutate(slot, rng);
        }
    }
    v
}

/// How many cases a fuzzing test runs: `CVASOCCER_FUZZ_CASES` (what `make fuzz` raises) or
/// `default`.
pub fn cases(default: usize) -> usize {
    std::env::var("CVASOCCER_FUZZ_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

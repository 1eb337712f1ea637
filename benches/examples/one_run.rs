//! One learning run with the experiments' default settings, for timing the whole pipeline as a
//! process (`/usr/bin/time`):
//!
//! ```text
//! cargo run --release -p cvasoccer-benches --example one_run -- [shoot|pass] [current|cva] [SEED]
//! ```
//! Prints the success rate and the wall time of the run.

use std::time::Instant;

use cvasoccer_experiments::{RunConfig, StateKind, run};
use cvasoccer_sim::task::TaskKind;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let task = match args.get(1).map(String::as_str) {
        Some("pass") => TaskKind::Pass,
        _ => TaskKind::Shoot,
    };
    let state = match args.get(2).map(String::as_str) {
        Some("current") => StateKind::Current,
        _ => StateKind::Cva,
    };
    let seed = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(1);
    let start = Instant::now();
    let result = run(&RunConfig::default(), task, state, seed, None).expect("run");
    println!(
        "{task:?} {state:?} seed {seed}: success {:.4}, {:.2} s",
        result.success_rate,
        start.elapsed().as_secs_f64()
    );
}

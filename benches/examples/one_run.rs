//! One learning run with the experiments' default settings, for timing the whole pipeline as a
//! process (`/usr/bin/time`):
//!
//! ```text
//! cargo run --release -p cvasoccer-benches --example one_run -- [shoot|pass] [STATE] [SEED] [anticipation]
//! ```
//! STATE is a state kind (`current`, `current_full`, `memory`, `window`, `cva`; default `cva`);
//! `anticipation` runs the anticipation setting instead of the default task.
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
    let state = match args.get(2) {
        Some(name) => match StateKind::from_name(name) {
            Some(kind) => kind,
            None => {
                eprintln!("unknown state kind {name:?}");
                std::process::exit(2);
            }
        },
        None => StateKind::Cva,
    };
    let seed = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(1);
    let start = Instant::now();
    let config = match args.get(4).map(String::as_str) {
        Some("anticipation") => RunConfig::anticipation(),
        _ => RunConfig::default(),
    };
    let result = run(&config, task, state, seed, None).expect("run");
    println!(
        "{task:?} {state:?} seed {seed}: success {:.4}, {:.2} s",
        result.success_rate,
        start.elapsed().as_secs_f64()
    );
}

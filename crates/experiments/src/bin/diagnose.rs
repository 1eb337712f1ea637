//! The task diagnostic: scripted shooters (reactive, last-seen memory, oracle) against the kick
//! speed, before any learner runs.
//!
//! ```text
//! cargo run --release -p cvasoccer-experiments --bin diagnose -- [--quick | --config FILE] [--out DIR] [--threads N]
//! ```
//! Prints the table of `REPORT.md` and writes `DIR/diagnostic.json`, `DIR/diagnostic.csv`,
//! `DIR/diagnostic.png` (with several kick directions, `DIR/diagnostic_kick<k>.png` for the k-th
//! from 2) and the settings used as `DIR/config.json`.

use std::process::ExitCode;

use cvasoccer_experiments::cli::CliArgs;
use cvasoccer_experiments::diagnose;
use cvasoccer_experiments::report::{diagnostic_markdown, write_diagnostic, write_json};

fn main() -> ExitCode {
    CliArgs::run_main(
        "diagnose",
        "The task diagnostic: scripted shooters' success against the kick speed",
        |args| {
            let config = args.start()?;
            let d = diagnose(&config.diagnostic, None)?;
            // The report's table: a row per grid point (kick direction, speed, gap).
            print!("{}", diagnostic_markdown(&d));
            write_json(&args.out.join("diagnostic.json"), &d)?;
            write_diagnostic(&d, &args.out)?;
            args.finish(&config)
        },
    )
}

//! The task diagnostic: scripted shooters (reactive, last-seen memory, oracle) against the kick
//! speed, before any learner runs.
//!
//! ```text
//! cargo run --release -p cvasoccer-experiments --bin diagnose -- [--quick | --config FILE] [--out DIR] [--threads N]
//! ```
//! Writes `DIR/diagnostic.json`, `DIR/diagnostic.csv`, `DIR/diagnostic.png` and the settings used
//! as `DIR/config.json`.

use std::process::ExitCode;

use cvasoccer_experiments::cli::CliArgs;
use cvasoccer_experiments::diagnose;
use cvasoccer_experiments::report::{write_diagnostic, write_json};

fn main() -> ExitCode {
    CliArgs::run_main(
        "diagnose",
        "The task diagnostic: scripted shooters' success against the kick speed",
        |args| {
            let config = args.start()?;
            let d = diagnose(&config.diagnostic, None)?;
            print!("speed (m/s)");
            for p in &d.policies {
                print!("  {:>8}", p.name());
            }
            println!();
            for point in &d.points {
                print!("{:>11.2}", point.speed);
                for s in &point.success {
                    print!("  {s:>7.1}%");
                }
                println!();
            }
            write_json(&args.out.join("diagnostic.json"), &d)?;
            write_diagnostic(&d, &args.out)?;
            args.finish(&config)
        },
    )
}

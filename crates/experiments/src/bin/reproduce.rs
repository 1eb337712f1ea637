//! Runs every experiment of the paper (Tables 1–3, Fig. 5) and writes `REPORT.md` with our
//! figures beside the paper's, `results.json` with every number, `config.json` with the settings,
//! CSV traces and PNG plots.
//!
//! ```text
//! cargo run --release -p cvasoccer-experiments --bin reproduce -- [--quick | --config FILE] [--out DIR] [--seeds N] [--threads N]
//! ```
//! `--quick` runs a small version (under a minute on two cores).

use std::process::ExitCode;
use std::time::Instant;

use cvasoccer_experiments::cli::CliArgs;
use cvasoccer_experiments::report::{reproduce, table2_markdown};

fn main() -> ExitCode {
    let t = Instant::now();
    CliArgs::run_main(
        "reproduce",
        "Every experiment of the paper (Tables 1-3, Fig. 5) and the report, results/REPORT.md",
        |args| {
            let report = reproduce(&args.config()?, &args.out, true, None)?;
            println!("{}", table2_markdown(&report.table2));
            println!(
                "report written to {} in {:.1} s",
                args.out.join("REPORT.md").display(),
                t.elapsed().as_secs_f64()
            );
            Ok(())
        },
    )
}

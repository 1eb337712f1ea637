//! Table 3: identification in the real noise mode from the shooter's and the passer's
//! viewpoints, and the model swap (each robot's models on the other's observations).
//!
//! ```text
//! cargo run --release -p cvasoccer-experiments --bin table3 -- [--quick | --config FILE] [--out DIR] [--threads N]
//! ```
//! Writes `DIR/table3.json` and the settings used as `DIR/config.json`.

use std::process::ExitCode;

use cvasoccer_experiments::cli::CliArgs;
use cvasoccer_experiments::report::{table3_markdown, write_json};
use cvasoccer_experiments::tables::table3;

fn main() -> ExitCode {
    CliArgs::run_main(
        "table3",
        "Table 3: identification in the real noise mode from both viewpoints, and the model swap",
        |args| {
            let config = args.start()?;
            let t = table3(&config.table3, config.seed, None)?;
            println!("{}", table3_markdown(&t));
            write_json(&args.out.join("table3.json"), &t)?;
            args.finish(&config)
        },
    )
}

//! Table 1: identified lag, order, log|R̂| and AIC of the goal, the ball, a random-walk robot and
//! a move-to-the-ball robot, beside the paper's values.
//!
//! ```text
//! cargo run --release -p cvasoccer-experiments --bin table1 -- [--quick | --config FILE] [--out DIR] [--threads N]
//! ```
//! Writes `DIR/table1.json`, the settings used as `DIR/config.json` and the search curves
//! `DIR/search_*.png`.

use std::process::ExitCode;

use cvasoccer_experiments::cli::CliArgs;
use cvasoccer_experiments::report::{table1_markdown, write_json, write_search_curves};
use cvasoccer_experiments::tables::table1;

fn main() -> ExitCode {
    CliArgs::run_main(
        "table1",
        "Table 1: the identified lag and order of each object's model",
        |args| {
            let config = args.start()?;
            let t = table1(&config.table1, config.seed, None)?;
            println!("{}", table1_markdown(&t));
            write_json(&args.out.join("table1.json"), &t)?;
            write_search_curves(&t, config.table1.run.search.criterion.name(), &args.out)?;
            args.finish(&config)
        },
    )
}

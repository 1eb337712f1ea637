//! Table 2: success rates of shooting and passing with the current image features and with the
//! CVA states, mean ± std over seeds, beside the paper's.
//!
//! ```text
//! cargo run --release -p cvasoccer-experiments --bin table2 -- [--quick | --config FILE] [--out DIR] [--seeds N] [--threads N]
//! ```
//! Writes `DIR/table2.json`, the settings used as `DIR/config.json` and the learning curves
//! `DIR/learning_*.png`.

use std::process::ExitCode;

use cvasoccer_experiments::cli::CliArgs;
use cvasoccer_experiments::report::{
    progress_bar, summarize_table2, table2_markdown, write_json, write_learning_curves,
};
use cvasoccer_experiments::tables::table2;

fn main() -> ExitCode {
    CliArgs::run_main(
        "table2",
        "Table 2: success rates with the current image features and with the CVA states",
        |args| {
            let config = args.start()?;
            let t2 = &config.table2;
            let n = (t2.seeds * t2.tasks.len() * t2.states.len()) as u64;
            let bar = progress_bar(n, "table 2 runs");
            let t = table2(t2, Some(&bar), None)?;
            bar.finish_and_clear();
            println!("{}", table2_markdown(&t));
            write_json(&args.out.join("table2.json"), &(summarize_table2(&t), &t))?;
            write_learning_curves(&t, &args.out)?;
            args.finish(&config)
        },
    )
}

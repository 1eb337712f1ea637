//! Fig. 6: both learned policies together (the passer passes, the shooter shoots), a joint
//! success rate, and an animated episode.
//!
//! ```text
//! cargo run --release -p cvasoccer-experiments --bin fig6 -- [--quick | --config FILE] [--out DIR] [--threads N]
//! ```
//! Writes `DIR/fig6.json`, `DIR/fig6.gif` (the top view with both cameras) and the settings used
//! as `DIR/config.json`.

use std::process::ExitCode;

use cvasoccer_experiments::cli::CliArgs;
use cvasoccer_experiments::report::{fig6_markdown, write_gif, write_json};
use cvasoccer_experiments::tables::fig6;

fn main() -> ExitCode {
    CliArgs::run_main("fig6", "Fig. 6: both learned policies together", |args| {
        let config = args.start()?;
        let (f, frames) = fig6(&config.fig6, None)?;
        print!("{}", fig6_markdown(&f, &config.fig6));
        write_json(&args.out.join("fig6.json"), &f)?;
        write_gif(&frames, &args.out.join("fig6.gif"))?;
        args.finish(&config)
    })
}

//! Fig. 5: one-step prediction error traces of the ball's image y and the goal's top-left corner
//! y over 300 steps, as CSV and PNG.
//!
//! ```text
//! cargo run --release -p cvasoccer-experiments --bin fig5 -- [--quick | --config FILE] [--out DIR] [--threads N]
//! ```
//! Writes `DIR/fig5.csv`, `DIR/fig5_ball_y.png`, `DIR/fig5_goal_corner_y.png`, `DIR/fig5.json`
//! and the settings used as `DIR/config.json`.

use std::process::ExitCode;

use cvasoccer_experiments::cli::CliArgs;
use cvasoccer_experiments::report::{write_fig5, write_json};
use cvasoccer_experiments::tables::fig5;

fn main() -> ExitCode {
    CliArgs::run_main(
        "fig5",
        "Fig. 5: one-step prediction error traces of the ball's and the goal's image features",
        |args| {
            let config = args.start()?;
            let f = fig5(&config.fig5, config.seed, None)?;
            println!(
                "one-step prediction error RMS over {} steps: ball y {:.2} px, goal top-left corner y {:.2} px",
                f.ball_y.len(),
                f.rms[0],
                f.rms[1]
            );
            write_json(&args.out.join("fig5.json"), &f)?;
            write_fig5(&f, &args.out)?;
            args.finish(&config)
        },
    )
}

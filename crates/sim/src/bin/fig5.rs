//! Fig. 5: one-step prediction error traces of the ball's image y and the goal's top-left corner
//! y over 300 steps, as CSV and PNG.
//!
//! ```text
//! cargo run --release -p cvasoccer-sim --bin fig5 -- [--quick | --config FILE] [--out DIR] [--threads N]
//! ```
//! Writes `DIR/fig5.csv`, `DIR/fig5_ball_y.png`, `DIR/fig5_goal_corner_y.png`, `DIR/fig5.json`
//! and the settings used as `DIR/config.json`.

use std::process::ExitCode;

use cvasoccer_sim::experiment::report::{CliArgs, write_fig5, write_json};
use cvasoccer_sim::experiment::tables::fig5;

fn main() -> ExitCode {
    CliArgs::run_main(|args| {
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
    })
}

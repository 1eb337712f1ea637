//! Soak test of the world: many steps of several worlds with both cameras and random held
//! actions, checking after every step that nothing became non-finite and no body left the walls.
//!
//! ```text
//! cargo run --release -p cvasoccer-experiments --bin soak -- [--steps N] [--worlds K] [--seed S]
//! ```
//! Prints steps/s, the number of non-finite states and of escapes (a body centre outside the
//! field and goal box), and the deepest overlap of the ball with a wall; exits 1 if any state
//! was non-finite or any body escaped. Default 10,000,000 steps over 8 worlds (`make soak`).

use std::process::ExitCode;
use std::time::Instant;

use clap::Parser;
use cvasoccer_sim::perception::{Soccer, SoccerConfig, Viewers};
use cvasoccer_sim::robot::Action;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

/// Steps per episode before a reset (a goal resets at once).
const EPISODE: u64 = 600;

#[derive(Debug, Default, Clone, Copy)]
struct Tally {
    steps: u64,
    non_finite: u64,
    escapes: u64,
    /// Deepest overlap of the ball with a side or end wall (m).
    overlap: f32,
    goals: u64,
}

/// Soak test of the world with both cameras: NaNs, escapes, wall overlap, steps/s.
#[derive(Debug, Parser)]
#[command(name = "soak")]
struct Args {
    /// World steps in all.
    #[arg(long, default_value_t = 10_000_000, value_parser = clap::value_parser!(u64).range(1..))]
    steps: u64,
    /// Worlds stepped in parallel.
    #[arg(long, default_value_t = 8, value_parser = clap::value_parser!(u64).range(1..=1024))]
    worlds: u64,
    /// Seed of the first world (world k gets seed + k).
    #[arg(long, default_value_t = 0)]
    seed: u64,
}

fn soak(config: &SoccerConfig, steps: u64, seed: u64) -> cvasoccer_sim::Result<Tally> {
    let mut soccer = Soccer::new(config.clone(), seed)?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let field = &config.world.field;
    let (hl, hw) = (0.5 * field.length, 0.5 * field.width);
    let radius = config.world.ball.radius;
    let mut tally = Tally::default();
    let mut actions = [Action::Forward; 2];
    let mut hold = [0u32; 2];
    let mut since_reset = 0;
    for t in 0..steps {
        for i in 0..2 {
            if hold[i] == 0 {
                actions[i] = Action::ALL[rng.random_range(0..Action::COUNT)];
                hold[i] = rng.random_range(2..=20);
            }
            hold[i] -= 1;
        }
        soccer.step(actions, Viewers::All)?;
        tally.steps += 1;
        since_reset += 1;
        let world = soccer.world();
        let [bx, by] = world.ball_position();
        let poses = world.robot_poses();
        let finite = bx.is_finite()
            && by.is_finite()
            && poses.iter().all(|p| p.x.is_finite() && p.y.is_finite() && p.heading.is_finite());
        if !finite {
            tally.non_finite += 1;
        } else if poses.iter().any(|p| field.outside(p.x, p.y) > 0.0) || field.outside(bx, by) > 0.0
        {
            tally.escapes += 1;
        }
        if bx.abs() <= hl {
            tally.overlap = tally.overlap.max(by.abs() + radius - hw);
        }
        if by.abs() <= 0.5 * field.goal_width - radius && bx < 0.0 {
            tally.overlap = tally.overlap.max(-bx + radius - hl);
        }
        let goal = bx > hl;
        tally.goals += u64::from(goal);
        if goal || !finite || since_reset >= EPISODE {
            soccer.reset(seed.wrapping_add(t))?;
            since_reset = 0;
        }
    }
    Ok(tally)
}

fn main() -> ExitCode {
    let Args { steps, worlds, seed } = Args::parse();
    let config = SoccerConfig::default();
    let t = Instant::now();
    let per = steps.div_ceil(worlds);
    let tallies: cvasoccer_sim::Result<Vec<Tally>> =
        (0..worlds).into_par_iter().map(|w| soak(&config, per, seed.wrapping_add(w))).collect();
    let tallies = match tallies {
        Ok(t) => t,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    let total = tallies.iter().fold(Tally::default(), |a, b| Tally {
        steps: a.steps + b.steps,
        non_finite: a.non_finite + b.non_finite,
        escapes: a.escapes + b.escapes,
        overlap: a.overlap.max(b.overlap),
        goals: a.goals + b.goals,
    });
    let secs = t.elapsed().as_secs_f64();
    println!(
        "{} steps of {worlds} worlds with both cameras in {secs:.1} s ({:.0} steps/s, {} threads): \
         {} non-finite, {} escapes, {} goals, deepest ball-wall overlap {:.4} m",
        total.steps,
        total.steps as f64 / secs,
        rayon::current_num_threads(),
        total.non_finite,
        total.escapes,
        total.goals,
        total.overlap.max(0.0)
    );
    if total.non_finite > 0 || total.escapes > 0 { ExitCode::FAILURE } else { ExitCode::SUCCESS }
}

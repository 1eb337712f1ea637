//! Soak test of the world: many steps of several worlds with both cameras and random held
//! actions, checking after every step that nothing became non-finite and no body left the walls.
//!
//! ```text
//! cargo run --release -p cvasoccer-sim --bin soak -- [--steps N] [--worlds K] [--seed S]
//! ```
//! Prints steps/s, the number of non-finite states and of escapes (a body centre outside the
//! field and goal box), and the deepest overlap of the ball with a wall; exits 1 if any state
//! was non-finite or any body escaped. Default 10,000,000 steps over 8 worlds (`make soak`).

use std::process::ExitCode;
use std::time::Instant;

use cvasoccer_sim::perception::{Soccer, SoccerConfig, Viewers};
use cvasoccer_sim::robot::Action;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

const USAGE: &str = "usage: soak [--steps N] [--worlds K] [--seed S]";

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

fn parse_args() -> Result<(u64, usize, u64), String> {
    let (mut steps, mut worlds, mut seed) = (10_000_000u64, 8usize, 0u64);
    let mut it = std::env::args().skip(1);
    let number = |flag: &str, v: Option<String>| -> Result<u64, String> {
        let v = v.ok_or_else(|| format!("{flag} needs a number"))?;
        match v.parse::<u64>() {
            Ok(n) if n > 0 => Ok(n),
            _ => Err(format!("{flag} needs a positive integer, got {v:?}")),
        }
    };
    while let Some(arg) = it.next() {
        match arg.as_str() {
            "--steps" => steps = number("--steps", it.next())?,
            "--worlds" => {
                worlds = usize::try_from(number("--worlds", it.next())?)
                    .map_err(|e| e.to_string())?
                    .min(1024);
            }
            "--seed" => seed = number("--seed", it.next())?,
            "-h" | "--help" => return Err(USAGE.to_owned()),
            other => return Err(format!("unknown argument {other:?}\n{USAGE}")),
        }
    }
    Ok((steps, worlds, seed))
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
    let (steps, worlds, seed) = match parse_args() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::from(2);
        }
    };
    let config = SoccerConfig::default();
    let t = Instant::now();
    let per = steps.div_ceil(worlds as u64);
    let tallies: cvasoccer_sim::Result<Vec<Tally>> =
        (0..worlds as u64).into_par_iter().map(|w| soak(&config, per, seed + w)).collect();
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

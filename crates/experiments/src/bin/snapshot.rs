//! Runs the live world for a few steps (a move-to-ball shooter, a passer) and writes each robot's
//! camera view, its colour masks and a top-down view as PNG files.
//!
//! ```text
//! cargo run --release -p cvasoccer-experiments --bin snapshot -- --out DIR [--real] [--seed N] [--steps N]
//! ```

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use clap::builder::TypedValueParser as _;
use cvasoccer_sim::agents::{Agent, AgentView, MoveToBall, Passer};
use cvasoccer_sim::camera::NoiseMode;
use cvasoccer_sim::image_io::{draw_top_down, write_mask_png, write_rgb_png};
use cvasoccer_sim::perception::{Soccer, SoccerConfig, Viewers};
use cvasoccer_sim::scene::Pose2;
use cvasoccer_sim::vision::ColourClass;
use cvasoccer_sim::world::{PASSER, SHOOTER};

/// Runs the live world for a few steps and writes each robot's camera view, its colour masks
/// and a top-down view as PNG files.
#[derive(Debug, Parser)]
#[command(name = "snapshot")]
struct Args {
    /// Output directory.
    #[arg(long, value_name = "DIR", value_parser = clap::builder::NonEmptyStringValueParser::new().map(PathBuf::from))]
    out: PathBuf,
    /// The camera's `real` noise mode (default: `sim`).
    #[arg(long)]
    real: bool,
    /// Seed of the world and the passer.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Steps before the pictures are taken.
    #[arg(long, default_value_t = 0)]
    steps: u32,
}

fn run(args: &Args) -> cvasoccer_sim::Result<()> {
    std::fs::create_dir_all(&args.out).map_err(|e| cvasoccer_sim::Error::Io {
        path: args.out.display().to_string(),
        message: e.to_string(),
    })?;
    let mut config = SoccerConfig::default();
    let (px, py) = (1.0f32, -0.8f32);
    let shooter = config.world.shooter_start;
    config.world.passer_start = Pose2::new(px, py, (shooter.y - py).atan2(shooter.x - px));
    config.camera.noise = if args.real { NoiseMode::Real } else { NoiseMode::Sim };
    let robots = config.world.robots.clone();
    let ball_radius = config.world.ball.radius;
    let mut soccer = Soccer::new(config, args.seed)?;
    let mut chaser = MoveToBall::new(robots[SHOOTER].clone());
    let mut passer = Passer::new(robots[PASSER].clone(), ball_radius, args.seed);
    for _ in 0..args.steps {
        let w = soccer.world();
        let actions =
            [chaser.act(&AgentView::of(w, SHOOTER)), passer.act(&AgentView::of(w, PASSER))];
        soccer.step(actions, Viewers::None)?;
    }
    soccer.observe(Viewers::All)?;
    let mut mask = Vec::new();
    for (k, name) in ["shooter", "passer"].iter().enumerate() {
        let Some(eye) = soccer.eye(k) else { continue };
        let frame = eye.frame();
        write_rgb_png(
            args.out.join(format!("{name}_view.png")),
            frame.width,
            frame.height,
            &frame.rgb,
        )?;
        println!("{name}: {:?}", eye.features());
        for (class, label) in [
            (ColourClass::Ball, "ball"),
            (ColourClass::Goal, "goal"),
            (ColourClass::Robot, "robot"),
        ] {
            eye.vision().mask(class, &mut mask);
            let path = args.out.join(format!("{name}_mask_{label}.png"));
            write_mask_png(&path, frame.width, frame.height, &mask)?;
        }
    }
    let top = draw_top_down(soccer.scene(), &soccer.config().camera, &robots, 100.0)?;
    write_rgb_png(args.out.join("top_down.png"), top.width, top.height, &top.rgb)?;
    println!("wrote PNGs to {} after {} steps", args.out.display(), args.steps);
    Ok(())
}

fn main() -> ExitCode {
    let args = Args::parse();
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("snapshot: {e}");
            ExitCode::FAILURE
        }
    }
}

//! Runs the live world for a few steps (a move-to-ball shooter, a passer) and writes each robot's
//! camera view, its colour masks and a top-down view as PNG files.
//!
//! ```text
//! cargo run --release -p cvasoccer-sim --bin snapshot -- --out DIR [--real] [--seed N] [--steps N]
//! ```

use std::path::PathBuf;
use std::process::ExitCode;

use cvasoccer_sim::agents::{Agent, AgentView, MoveToBall, Passer};
use cvasoccer_sim::camera::NoiseMode;
use cvasoccer_sim::image_io::{draw_top_down, write_mask_png, write_rgb_png};
use cvasoccer_sim::perception::{Soccer, SoccerConfig, Viewers};
use cvasoccer_sim::scene::Pose2;
use cvasoccer_sim::vision::ColourClass;
use cvasoccer_sim::world::{PASSER, SHOOTER};

const USAGE: &str = "usage: snapshot --out DIR [--real] [--seed N] [--steps N]";

struct Args {
    out: PathBuf,
    real: bool,
    seed: u64,
    steps: u32,
}

fn parse_args() -> Result<Args, String> {
    let mut out = None;
    let mut real = false;
    let mut seed = 0u64;
    let mut steps = 0u32;
    let mut it = std::env::args().skip(1);
    while let Some(arg) = it.next() {
        match arg.as_str() {
            "--out" => out = Some(PathBuf::from(it.next().ok_or("--out needs a directory")?)),
            "--real" => real = true,
            "--seed" => {
                let v = it.next().ok_or("--seed needs a number")?;
                seed = v.parse().map_err(|e| format!("bad --seed {v:?}: {e}"))?;
            }
            "--steps" => {
                let v = it.next().ok_or("--steps needs a number")?;
                steps = v.parse().map_err(|e| format!("bad --steps {v:?}: {e}"))?;
            }
            "-h" | "--help" => return Err(USAGE.to_owned()),
            other => return Err(format!("unknown argument {other:?}\n{USAGE}")),
        }
    }
    let out = out.ok_or_else(|| format!("missing --out\n{USAGE}"))?;
    Ok(Args { out, real, seed, steps })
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
    let robot = config.world.robot.clone();
    let ball_radius = config.world.ball.radius;
    let mut soccer = Soccer::new(config, args.seed)?;
    let mut chaser = MoveToBall::new(robot.clone());
    let mut passer = Passer::new(robot.clone(), ball_radius, args.seed);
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
    let top = draw_top_down(soccer.scene(), &soccer.config().camera, &robot, 100.0)?;
    write_rgb_png(args.out.join("top_down.png"), top.width, top.height, &top.rgb)?;
    println!("wrote PNGs to {} after {} steps", args.out.display(), args.steps);
    Ok(())
}

fn main() -> ExitCode {
    let args = match parse_args() {
        Ok(a) => a,
        Err(msg) => {
            eprintln!("{msg}");
            return ExitCode::from(2);
        }
    };
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("snapshot: {e}");
            ExitCode::FAILURE
        }
    }
}

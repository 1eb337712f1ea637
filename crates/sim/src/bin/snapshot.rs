//! Renders a default scene and writes each robot's camera view, its colour masks and a top-down view
//! as PNG files.
//!
//! ```text
//! cargo run --release -p cvasoccer-sim --bin snapshot -- --out DIR [--real] [--seed N]
//! ```

use std::path::PathBuf;
use std::process::ExitCode;

use cvasoccer_sim::camera::{Camera, CameraConfig, NoiseMode};
use cvasoccer_sim::config::{BallConfig, FieldConfig, RobotConfig};
use cvasoccer_sim::image_io::{draw_top_down, write_mask_png, write_rgb_png};
use cvasoccer_sim::scene::{Pose2, Scene};
use cvasoccer_sim::vision::{ColourClass, Vision, VisionConfig};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

const USAGE: &str = "usage: snapshot --out DIR [--real] [--seed N]";

struct Args {
    out: PathBuf,
    real: bool,
    seed: u64,
}

fn parse_args() -> Result<Args, String> {
    let mut out = None;
    let mut real = false;
    let mut seed = 0u64;
    let mut it = std::env::args().skip(1);
    while let Some(arg) = it.next() {
        match arg.as_str() {
            "--out" => out = Some(PathBuf::from(it.next().ok_or("--out needs a directory")?)),
            "--real" => real = true,
            "--seed" => {
                let v = it.next().ok_or("--seed needs a number")?;
                seed = v.parse().map_err(|e| format!("bad --seed {v:?}: {e}"))?;
            }
            "-h" | "--help" => return Err(USAGE.to_owned()),
            other => return Err(format!("unknown argument {other:?}\n{USAGE}")),
        }
    }
    let out = out.ok_or_else(|| format!("missing --out\n{USAGE}"))?;
    Ok(Args { out, real, seed })
}

fn run(args: &Args) -> cvasoccer_sim::Result<()> {
    std::fs::create_dir_all(&args.out).map_err(|e| cvasoccer_sim::Error::Io {
        path: args.out.display().to_string(),
        message: e.to_string(),
    })?;
    let field = FieldConfig::default();
    let robot = RobotConfig::default();
    let shooter = Pose2::new(-1.0, 0.0, 0.0);
    let passer_xy = [1.0f32, -0.8];
    let passer = Pose2::new(
        passer_xy[0],
        passer_xy[1],
        (shooter.y - passer_xy[1]).atan2(shooter.x - passer_xy[0]),
    );
    let scene = Scene::new(&field, &BallConfig::default(), &robot, [0.0, 0.0], &[shooter, passer]);
    let cam_cfg = CameraConfig {
        noise: if args.real { NoiseMode::Real } else { NoiseMode::Sim },
        ..CameraConfig::default()
    };
    let mut camera = Camera::new(&cam_cfg, &robot)?;
    let mut vision = Vision::new(&VisionConfig::default())?;
    let mut rng = ChaCha8Rng::seed_from_u64(args.seed);
    let mut mask = Vec::new();
    for (k, name) in ["shooter", "passer"].iter().enumerate() {
        let frame = camera.render(&scene, k, &mut rng)?.clone();
        let path = args.out.join(format!("{name}_view.png"));
        write_rgb_png(&path, frame.width, frame.height, &frame.rgb)?;
        let features = vision.process(&frame)?;
        println!("{name}: {features:?}");
        for (class, label) in [
            (ColourClass::Ball, "ball"),
            (ColourClass::Goal, "goal"),
            (ColourClass::Robot, "robot"),
        ] {
            vision.mask(class, &mut mask);
            let path = args.out.join(format!("{name}_mask_{label}.png"));
            write_mask_png(&path, frame.width, frame.height, &mask)?;
        }
    }
    let top = draw_top_down(&scene, &cam_cfg, &robot, 100.0)?;
    write_rgb_png(args.out.join("top_down.png"), top.width, top.height, &top.rgb)?;
    println!("wrote PNGs to {}", args.out.display());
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

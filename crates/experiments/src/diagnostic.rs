//! A task diagnostic that runs before any learner: scripted shooters with different information,
//! over a family of task settings, to tell whether a setting needs anticipation.
//!
//! - [`Scripted::Reactive`]: the current image only. It drives at the ball by the ball's image
//!   x and stands still while no ball is in view: what a learner on the current features can
//!   represent at best.
//! - [`Scripted::Memory`]: the same, but it keeps steering by the last seen image x for up to
//!   [`MEMORY_STEPS`] steps out of view.
//! - [`Scripted::Oracle`]: the ball's true position and velocity, its own pose and whether the
//!   passer has kicked. It steers for a point just behind the ball's predicted position on the
//!   ball's line to the goal.
//!
//! A setting in which the reactive shooter fails and the oracle succeeds needs what the current
//! image lacks: the ball's motion. [`diagnose`] scores every policy over a grid of kick
//! directions, visibility gaps and kick speeds.

use std::sync::atomic::AtomicBool;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::cancelled;
use cvasoccer_sim::error::{Error, Result};
use cvasoccer_sim::perception::SoccerConfig;
use cvasoccer_sim::robot::Action;
use cvasoccer_sim::task::{Outcome, Task, TaskConfig, TaskKind};

/// Steps the [`Scripted::Memory`] shooter keeps steering by a ball it no longer sees (1 s).
pub const MEMORY_STEPS: u32 = 30;

/// A scripted shooter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Scripted {
    /// Steers by the ball's current image x; stands still while the ball is out of view.
    Reactive,
    /// Steers by the last seen image x of the ball, for up to [`MEMORY_STEPS`] out of view.
    Memory,
    /// Knows the ball's true position and velocity; intercepts it behind the goal line.
    Oracle,
}

impl Scripted {
    /// All three, least informed first.
    pub const ALL: [Scripted; 3] = [Scripted::Reactive, Scripted::Memory, Scripted::Oracle];

    /// Lowercase name.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Scripted::Reactive => "reactive",
            Scripted::Memory => "memory",
            Scripted::Oracle => "oracle",
        }
    }
}

/// Image x (pixels) beyond which the image-steering shooters turn, either side of the centre.
const STEER_BAND: f32 = 15.0;

/// The per-episode state of a scripted shooter.
#[derive(Debug, Clone, Default)]
struct ScriptState {
    /// The last seen ball image x and the steps since.
    last_seen: Option<(f32, u32)>,
}

fn image_steer(cx: f32, centre: f32) -> Action {
    if cx < centre - STEER_BAND {
        Action::ForwardLeft
    } else if cx > centre + STEER_BAND {
        Action::ForwardRight
    } else {
        Action::Forward
    }
}

/// The oracle's action: it waits for the passer's kick, then steers by the bearing of a point
/// [`ORACLE_BEHIND`] ball radii behind the ball's predicted position on its line to the goal,
/// predicted [`ORACLE_LEAD`] of the way to the time it needs to get there (the speed of a free
/// ball decays as exp(−damping t)), turning as the image-steering shooters do.
fn oracle_action(task: &Task) -> Action {
    if task.kick_pending() {
        return Action::Stop;
    }
    let world = task.soccer().world();
    let cfg = world.config();
    let me = world.robot_pose(task.learner());
    let [bx, by] = world.ball_position();
    let [vx, vy] = world.ball_velocity();
    let k = cfg.ball.damping.max(1e-6);
    let (c, s) = (me.heading.cos(), me.heading.sin());
    let (xs, ys) = ((bx - me.x) * c + (by - me.y) * s, -(bx - me.x) * s + (by - me.y) * c);
    let (vxs, vys) = (vx * c + vy * s, -vx * s + vy * c);
    let lead = ORACLE_LEAD * xs.hypot(ys) / cfg.robots[task.learner()].speed.max(1e-3);
    let travel = (1.0 - (-k * lead).exp()) / k;
    let (px, py) = (xs + vxs * travel, ys + vys * travel);
    // The goal centre in the robot frame, and a point behind the predicted ball on its line.
    let (gx0, gy0) = (0.5 * cfg.field.length - me.x, -me.y);
    let (gx, gy) = (gx0 * c + gy0 * s - px, -gx0 * s + gy0 * c - py);
    let g = gx.hypot(gy).max(1e-6);
    let back = ORACLE_BEHIND * cfg.ball.radius;
    let bearing = (py - back * gy / g).atan2(px - back * gx / g);
    if bearing > ORACLE_BAND {
        Action::ForwardLeft
    } else if bearing < -ORACLE_BAND {
        Action::ForwardRight
    } else {
        Action::Forward
    }
}

/// The fraction of the time to reach the ball by which the oracle looks ahead.
const ORACLE_LEAD: f32 = 0.5;
/// How far behind the predicted ball, on its line to the goal, the oracle aims (ball radii).
const ORACLE_BEHIND: f32 = 1.0;
/// Bearing (rad) beyond which the oracle turns.
const ORACLE_BAND: f32 = 0.1;

fn act(kind: Scripted, state: &mut ScriptState, task: &Task) -> Action {
    let f = task.features();
    let centre = 0.5 * task.soccer().config().camera.width as f32;
    match kind {
        Scripted::Oracle => oracle_action(task),
        Scripted::Reactive => {
            if f.ball_visible {
                image_steer(f.ball[0], centre)
            } else {
                Action::Stop
            }
        }
        Scripted::Memory => {
            if f.ball_visible {
                state.last_seen = Some((f.ball[0], 0));
                image_steer(f.ball[0], centre)
            } else if let Some((cx, n)) = state.last_seen.as_mut()
                && *n < MEMORY_STEPS
            {
                *n += 1;
                image_steer(*cx, centre)
            } else {
                Action::Stop
            }
        }
    }
}

/// Plays one shooting episode from `seed` with the scripted shooter `kind`.
pub fn play(task: &mut Task, kind: Scripted, seed: u64) -> Result<Outcome> {
    task.reset(seed)?;
    let mut state = ScriptState::default();
    loop {
        let a = act(kind, &mut state, task);
        if let Some(outcome) = task.step(a)?.outcome {
            return Ok(outcome);
        }
    }
}

/// The success rate (%) of `kind` over `trials` episodes from seeds `first_seed..`.
pub fn success_rate(
    soccer: &SoccerConfig,
    task: &TaskConfig,
    kind: Scripted,
    first_seed: u64,
    trials: usize,
) -> Result<f64> {
    let mut t = Task::new(soccer.clone(), TaskConfig { kind: TaskKind::Shoot, ..task.clone() }, 0)?;
    let mut wins = 0usize;
    for i in 0..trials as u64 {
        wins += usize::from(play(&mut t, kind, first_seed.wrapping_add(i))? == Outcome::Success);
    }
    Ok(100.0 * wins as f64 / trials.max(1) as f64)
}

/// Settings of the diagnostic.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DiagnosticConfig {
    /// World, cameras and vision.
    pub soccer: SoccerConfig,
    /// The shooting task; its `kick_speed` is replaced at every grid point.
    pub task: TaskConfig,
    /// Kick speeds (m/s) of the grid; each point draws its kicks from `[v − spread, v + spread]`.
    pub speeds: Vec<f32>,
    /// Half-width (m/s) of each grid point's speed range.
    pub spread: f32,
    /// The visibility gaps of the grid, each `[gap_start, gap_length]` (see
    /// [`TaskConfig::gap_start`]); every speed runs with each. `[[0, 0], [0, 0]]`: no gap.
    pub gaps: Vec<[[u32; 2]; 2]>,
    /// Episodes per policy and grid point.
    pub trials: usize,
    /// First episode seed; every policy plays the same episodes.
    pub first_seed: u64,
    /// The kick directions of the grid, each a [`TaskConfig::kick_angle`] range (rad): every
    /// gap and speed runs with each, direction first. Empty: the task's own only.
    pub kick_angles: Vec<[f32; 2]>,
}

/// Kicks square across the shooter's path (the task's default), from ahead of it and from
/// behind: the [`DiagnosticConfig::kick_angles`] of `make reproduce`.
pub const KICK_DIRECTIONS: [[f32; 2]; 3] = [[1.22, 1.92], [0.6, 1.0], [2.2, 2.6]];

/// One point of the diagnostic's grid.
#[derive(Debug, Clone, PartialEq)]
pub struct GridPoint {
    /// The kick direction, a [`TaskConfig::kick_angle`] range.
    pub kick_angle: [f32; 2],
    /// The visibility gap, `[gap_start, gap_length]`.
    pub gap: [[u32; 2]; 2],
    /// The kick speed: the centre of the point's range.
    pub speed: f32,
    /// The shooting task's settings at this point.
    pub task: TaskConfig,
}

impl Default for DiagnosticConfig {
    fn default() -> Self {
        Self {
            soccer: SoccerConfig::default(),
            task: TaskConfig::of(TaskKind::Shoot),
            speeds: vec![0.3, 0.5, 0.675, 0.85, 1.0, 1.25, 1.5, 2.0],
            spread: 0.125,
            gaps: vec![[[0, 0], [0, 0]], [[10, 20], [30, 50]]],
            trials: 200,
            first_seed: 900_000,
            kick_angles: Vec::new(),
        }
    }
}

impl DiagnosticConfig {
    /// Checks every setting.
    pub fn validate(&self) -> Result<()> {
        self.soccer.validate()?;
        self.task.validate()?;
        let bad = |field, reason: String| Err(Error::InvalidConfig { field, reason });
        if self.speeds.is_empty() || self.speeds.len() > 100 {
            return bad(
                "diagnostic.speeds",
                format!("needs 1 to 100 speeds, got {}", self.speeds.len()),
            );
        }
        if !(self.spread.is_finite() && self.spread >= 0.0) {
            return bad(
                "diagnostic.spread",
                format!("must be finite and >= 0, got {}", self.spread),
            );
        }
        for &v in &self.speeds {
            let range = self.range(v);
            TaskConfig { kick_speed: range, ..self.task.clone() }.validate().map_err(|e| {
                Error::InvalidConfig {
                    field: "diagnostic.speeds",
                    reason: format!("speed {v} m/s: {e}"),
                }
            })?;
        }
        if self.trials == 0 || self.trials > 1_000_000 {
            return bad(
                "diagnostic.trials",
                format!("must be in 1..=1000000, got {}", self.trials),
            );
        }
        if self.gaps.is_empty() || self.gaps.len() > 100 {
            return bad("diagnostic.gaps", format!("needs 1 to 100 gaps, got {}", self.gaps.len()));
        }
        for g in &self.gaps {
            self.with_gap(&self.task, *g).validate().map_err(|e| Error::InvalidConfig {
                field: "diagnostic.gaps",
                reason: format!("gap {g:?}: {e}"),
            })?;
        }
        if self.kick_angles.len() > 10 {
            return bad(
                "diagnostic.kick_angles",
                format!("at most 10 directions, got {}", self.kick_angles.len()),
            );
        }
        for &a in &self.kick_angles {
            TaskConfig { kick_angle: a, ..self.task.clone() }.validate().map_err(|e| {
                Error::InvalidConfig {
                    field: "diagnostic.kick_angles",
                    reason: format!("direction {a:?}: {e}"),
                }
            })?;
        }
        Ok(())
    }

    /// The kick directions of the grid: [`DiagnosticConfig::kick_angles`], or the task's own.
    #[must_use]
    pub fn directions(&self) -> Vec<[f32; 2]> {
        if self.kick_angles.is_empty() {
            vec![self.task.kick_angle]
        } else {
            self.kick_angles.clone()
        }
    }

    /// The direction the learners' speed curves play: the task's own if the grid has it, else
    /// the grid's first.
    #[must_use]
    pub fn own_direction(&self) -> [f32; 2] {
        let all = self.directions();
        if all.contains(&self.task.kick_angle) { self.task.kick_angle } else { all[0] }
    }

    /// The grid, direction-major, then gap-major: each point's kick direction, visibility gap,
    /// kick speed and shooting task settings.
    #[must_use]
    pub fn grid(&self) -> Vec<GridPoint> {
        let mut points = Vec::new();
        for kick_angle in self.directions() {
            for &gap in &self.gaps {
                for &speed in &self.speeds {
                    let task = TaskConfig {
                        kind: TaskKind::Shoot,
                        kick_speed: self.range(speed),
                        kick_angle,
                        ..self.with_gap(&self.task, gap)
                    };
                    points.push(GridPoint { kick_angle, gap, speed, task });
                }
            }
        }
        points
    }

    fn with_gap(&self, task: &TaskConfig, gap: [[u32; 2]; 2]) -> TaskConfig {
        TaskConfig { gap_start: gap[0], gap_length: gap[1], ..task.clone() }
    }

    fn range(&self, v: f32) -> [f32; 2] {
        [(v - self.spread).max(0.01), v + self.spread]
    }
}

/// One grid point of the diagnostic: a kick speed range, a visibility gap and a kick direction.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DiagnosticPoint {
    /// The centre of the point's kick speed range (m/s).
    pub speed: f32,
    /// The point's visibility gap, `[gap_start, gap_length]`.
    pub gap: [[u32; 2]; 2],
    /// The point's kick direction, a [`TaskConfig::kick_angle`] range (rad); absent from the
    /// results of versions without the direction axis, which ran the task's own.
    #[serde(default)]
    pub kick_angle: Option<[f32; 2]>,
    /// Success rate (%) of each policy of [`Scripted::ALL`], in that order.
    pub success: Vec<f64>,
}

/// The diagnostic's results.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Diagnostic {
    /// The settings it ran with.
    pub config: DiagnosticConfig,
    /// The policies, in the order of every point's `success`.
    pub policies: Vec<Scripted>,
    /// One point per speed.
    pub points: Vec<DiagnosticPoint>,
}

impl Diagnostic {
    /// Success rate (%) of `policy` at grid point `i`.
    #[must_use]
    pub fn success(&self, i: usize, policy: Scripted) -> Option<f64> {
        let j = self.policies.iter().position(|&p| p == policy)?;
        self.points.get(i)?.success.get(j).copied()
    }
}

/// Scores every scripted policy at every direction, gap and speed of the grid, in parallel over
/// the points.
pub fn diagnose(config: &DiagnosticConfig, cancel: Option<&AtomicBool>) -> Result<Diagnostic> {
    config.validate()?;
    let points = config
        .grid()
        .par_iter()
        .map(|g| {
            let success = Scripted::ALL
                .iter()
                .map(|&p| {
                    cancelled(cancel)?;
                    success_rate(&config.soccer, &g.task, p, config.first_seed, config.trials)
                })
                .collect::<Result<Vec<_>>>()?;
            Ok(DiagnosticPoint {
                speed: g.speed,
                gap: g.gap,
                kick_angle: Some(g.kick_angle),
                success,
            })
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(Diagnostic { config: config.clone(), policies: Scripted::ALL.to_vec(), points })
}

//! The whole reproduction in one call: every table and figure, `REPORT.md` with our figures
//! beside the paper's, `results.json` with every number of the report, the serialised settings,
//! CSV traces and PNG line plots. Also the command-line options shared by the binaries.

use std::fmt::Write as _;
use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};
use serde::{Deserialize, Serialize};

use super::plot::{LinePlot, PLOT_COLOURS};
use super::tables::{
    Fig5, Fig5Config, Fig6, Fig6Config, ModelRow, PaperRow, RowSpread, SpeedCurves,
    SpeedCurvesConfig, Table1, Table1Config, Table2, Table2Cell, Table2Config, Table3,
    Table3Config, fig5, fig6, speed_curves, table1, table2, table3,
};
use super::{
    Diagnostic, DiagnosticConfig, Object, Outcomes, QuantizerKind, RunConfig, StateKind, diagnose,
};
use cvasoccer_sim::camera::Frame;
use cvasoccer_sim::error::{Error, Result};
use cvasoccer_sim::task::TaskKind;

fn io_err(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Io { path: path.display().to_string(), message: e.to_string() }
}

/// Removes `dir/config.json` if there is one (see [`crate::cli::CliArgs::start`]).
pub(crate) fn remove_config(dir: &Path) -> Result<()> {
    let path = dir.join("config.json");
    match std::fs::remove_file(&path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(io_err(&path, e)),
        _ => Ok(()),
    }
}

pub(crate) fn create_dir(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| io_err(dir, e))
}

/// Writes `text` to `path`, whole or not at all ([`cvasoccer_sim::image_io::write_atomic`]).
pub fn write_text(path: &Path, text: &str) -> Result<()> {
    cvasoccer_sim::image_io::write_atomic(path, |w| std::io::Write::write_all(w, text.as_bytes()))
}

/// Writes `value` as pretty JSON to `path`.
pub fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<()> {
    let text = serde_json::to_string_pretty(value).map_err(|e| io_err(path, e))?;
    write_text(path, &text)
}

/// A progress bar for `n` runs (hidden when stderr is not a terminal).
#[must_use]
pub fn progress_bar(n: u64, what: &str) -> ProgressBar {
    let bar = ProgressBar::new(n);
    if let Ok(style) =
        ProgressStyle::with_template("{msg} [{elapsed_precise}] {bar:40} {pos}/{len} (eta {eta})")
    {
        bar.set_style(style);
    }
    bar.set_message(what.to_owned());
    bar
}

// ------------------------------------------------------------------------------------------------
// The reproduction

/// Settings of the whole reproduction.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ReproduceConfig {
    /// Seed of the identification experiments (Table 1, Table 3, Fig. 5).
    pub seed: u64,
    /// Table 1.
    pub table1: Table1Config,
    /// Table 2.
    pub table2: Table2Config,
    /// Table 2 in the anticipation setting ([`RunConfig::anticipation`]); `None`: not run.
    pub anticipation: Option<Table2Config>,
    /// Table 2 with the paper's recipe ([`RunConfig::paper`]); `None` (the default): not run.
    pub paper: Option<Table2Config>,
    /// Table 3.
    pub table3: Table3Config,
    /// Fig. 5.
    pub fig5: Fig5Config,
    /// The scripted-shooter diagnostic of the task settings.
    pub diagnostic: DiagnosticConfig,
    /// The learners on the diagnostic's grid, beside the scripted shooters; `None`: not run.
    pub speed_curves: Option<SpeedCurvesConfig>,
    /// Fig. 6: both learned policies together.
    pub fig6: Fig6Config,
}

impl Default for ReproduceConfig {
    fn default() -> Self {
        Self {
            seed: 1,
            table1: Table1Config::default(),
            table2: Table2Config::default(),
            anticipation: Some(Table2Config {
                run: RunConfig::anticipation(),
                ..Table2Config::default()
            }),
            paper: None,
            table3: Table3Config::default(),
            fig5: Fig5Config::default(),
            diagnostic: DiagnosticConfig::default(),
            speed_curves: Some(SpeedCurvesConfig::default()),
            fig6: Fig6Config::default(),
        }
    }
}

impl ReproduceConfig {
    /// Checks every part ([`Table1Config::validate`] and the others) before anything runs.
    ///
    /// # Errors
    /// [`Error::InvalidConfig`] naming the first bad setting.
    pub fn validate(&self) -> Result<()> {
        self.table1.validate()?;
        self.table2.validate()?;
        if let Some(t) = &self.anticipation {
            t.validate()?;
        }
        if let Some(t) = &self.paper {
            t.validate()?;
        }
        self.table3.validate()?;
        self.fig5.validate()?;
        self.fig6.validate()?;
        if let Some(s) = &self.speed_curves {
            s.validate()?;
        }
        self.diagnostic.validate()
    }

    /// The whole protocol (`--protocol`, `make protocol`): every state kind of
    /// [`StateKind::ALL`] in the default task and the anticipation setting, and the paper's
    /// recipe ([`RunConfig::paper`]) with its two kinds, all on the report seeds.
    #[must_use]
    pub fn protocol() -> Self {
        let mut c = Self::default();
        c.table2.states = StateKind::ALL.to_vec();
        c.anticipation = Some(Table2Config {
            run: RunConfig::anticipation(),
            states: StateKind::ALL.to_vec(),
            ..Table2Config::default()
        });
        c.paper = Some(Table2Config { run: RunConfig::paper(), ..Table2Config::default() });
        c
    }

    /// The small version (`--quick`): fewer seeds, episodes and trials.
    #[must_use]
    pub fn quick() -> Self {
        let mut run = RunConfig::default();
        run.explore.episodes = 60;
        run.learn = run.learn.with_episodes(1000);
        run.learn.eval_trials = 120;
        let mut c = Self::default();
        c.table1.run = crate::tables::with_table_order_cap(run.clone());
        c.table1.agents.episodes = 40;
        c.table2.run = run.clone();
        c.table2.seeds = 2;
        let anticipation = run.clone().in_anticipation();
        c.anticipation =
            Some(Table2Config { run: anticipation, seeds: 2, ..Table2Config::default() });
        c.table3.run = crate::tables::with_table_order_cap(run.clone());
        c.table3.episodes = 40;
        c.table1.seeds = 3;
        c.table3.seeds = 3;
        c.fig5.run = run.clone();
        c.diagnostic.trials = 40;
        c.speed_curves = Some(SpeedCurvesConfig {
            run: run.clone().in_anticipation(),
            states: vec![StateKind::Current, StateKind::Cva],
            trials: 30,
            ..SpeedCurvesConfig::default()
        });
        c.fig6.run = run;
        c.fig6.trials = 60;
        c
    }

    /// Reads settings from a JSON file: a run's `config.json`, or any part of one, the rest
    /// taking the built-in defaults.
    ///
    /// # Errors
    /// [`Error::Io`] if the file cannot be read or parsed (the message gives the line of a syntax
    /// error, or the path of a value of the wrong type), [`Error::InvalidConfig`] naming the
    /// first key that is not a setting (a typo would otherwise be ignored silently).
    pub fn from_json_file(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| io_err(path, e))?;
        Self::from_json(&text).map_err(|e| match e {
            Error::Io { message, .. } => io_err(path, message),
            other => other,
        })
    }

    /// [`ReproduceConfig::from_json_file`] on a string. The file's values are merged into the
    /// defaults key by key, as in Python: a nested setting left out keeps the default of its
    /// place (the experiments' learner settings, say, not the bare `QConfig` defaults), and an
    /// enum setting given as another variant (`{"KMeans": {...}}` for `{"Bins": {...}}`)
    /// replaces the default whole.
    ///
    /// # Errors
    /// As [`ReproduceConfig::from_json_file`].
    pub fn from_json(text: &str) -> Result<Self> {
        let invalid = |message: String| Error::Io {
            path: "config".to_owned(),
            message: format!("not a valid configuration: {message}"),
        };
        let given: serde_json::Value =
            serde_json::from_str(text).map_err(|e| invalid(e.to_string()))?;
        if !given.is_object() {
            return Err(invalid("the settings must be a JSON object".into()));
        }
        let mut merged =
            serde_json::to_value(Self::default()).map_err(|e| invalid(e.to_string()))?;
        cvasoccer_sim::config::merge_json(&mut merged, &given, "").map_err(|key| {
            Error::InvalidConfig { field: "--config", reason: format!("{key} is not a setting") }
        })?;
        // A wrong value is named by its path (`table2.seeds: invalid type ...`).
        serde_path_to_error::deserialize(merged).map_err(|e| invalid(e.to_string()))
    }

    /// A tiny version for smoke tests (seconds even without optimisation).
    #[must_use]
    pub fn tiny() -> Self {
        let mut run = RunConfig::default();
        run.explore.episodes = 25;
        run.learn = run.learn.with_episodes(150);
        run.learn.eval_trials = 30;
        run.learn.curve_points = 5;
        let mut c = Self::default();
        c.table1.run = crate::tables::with_table_order_cap(run.clone());
        c.table1.agents.episodes = 15;
        c.table1.agents.steps = 100;
        c.table2.run = run.clone();
        c.table2.seeds = 1;
        c.table3.run = crate::tables::with_table_order_cap(run.clone());
        c.table3.episodes = 15;
        c.table3.steps = 100;
        c.table1.seeds = 2;
        c.table3.seeds = 2;
        c.fig5.run = run.clone();
        c.fig5.steps = 100;
        let anticipation = run.clone().in_anticipation();
        c.anticipation =
            Some(Table2Config { run: anticipation, seeds: 1, ..Table2Config::default() });
        c.diagnostic.trials = 5;
        c.diagnostic.speeds = vec![0.5, 1.0];
        c.speed_curves = Some(SpeedCurvesConfig {
            run: run.clone().in_anticipation(),
            states: vec![StateKind::Cva],
            trials: 4,
            ..SpeedCurvesConfig::default()
        });
        c.fig6.run = run;
        c.fig6.trials = 6;
        c
    }
}

/// Mean and std of one task and state kind (the machine-readable Table 2).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SuccessSummary {
    /// Mean success rate over the seeds (0–1).
    pub mean: f64,
    /// Sample standard deviation over the seeds.
    pub std: f64,
    /// Number of seeds.
    pub seeds: usize,
    /// The paper's success rate (0–1).
    pub paper: f64,
}

/// Per task, per state kind: the success summary.
pub type Table2Summary =
    std::collections::BTreeMap<String, std::collections::BTreeMap<String, SuccessSummary>>;

/// Everything the report shows.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Report {
    /// The settings used.
    pub config: ReproduceConfig,
    /// Table 1.
    pub table1: Table1,
    /// Table 2, summary: task → state kind → mean, std.
    pub table2_summary: Table2Summary,
    /// Table 2, every run.
    pub table2: Table2,
    /// Table 2 in the anticipation setting, if it ran.
    pub table2_anticipation: Option<Table2>,
    /// Table 2 with the paper's recipe, if it ran.
    pub table2_paper: Option<Table2>,
    /// Table 3 and the model swap.
    pub table3: Table3,
    /// Fig. 5.
    pub fig5: Fig5,
    /// The scripted-shooter diagnostic of the task settings.
    pub diagnostic: Diagnostic,
    /// The learners on the diagnostic's grid, if they ran.
    #[serde(default)]
    pub speed_curves: Option<SpeedCurves>,
    /// Fig. 6.
    pub fig6: Fig6,
    /// Wall time (s) of each part.
    pub seconds: std::collections::BTreeMap<String, f64>,
}

/// The summary of Table 2.
#[must_use]
pub fn summarize_table2(t: &Table2) -> Table2Summary {
    let mut out = Table2Summary::new();
    for c in &t.cells {
        let paper = t
            .paper
            .iter()
            .find(|p| p.0 == c.task)
            .map_or(f64::NAN, |p| if c.state == StateKind::Cva { p.2 } else { p.1 } / 100.0);
        out.entry(c.task.name().to_owned()).or_default().insert(
            c.state.name().to_owned(),
            SuccessSummary { mean: c.mean, std: c.std, seeds: c.success.len(), paper },
        );
    }
    out
}

/// Runs every experiment, then writes the report into `out`.
pub fn reproduce(
    config: &ReproduceConfig,
    out: &Path,
    progress: bool,
    cancel: Option<&AtomicBool>,
) -> Result<Report> {
    config.validate()?;
    create_dir(out)?;
    remove_config(out)?;
    let mut seconds = std::collections::BTreeMap::new();
    let t = Instant::now();
    let diagnostic = diagnose(&config.diagnostic, cancel)?;
    seconds.insert("diagnostic".to_owned(), t.elapsed().as_secs_f64());
    let t = Instant::now();
    let t1 = table1(&config.table1, config.seed, cancel)?;
    seconds.insert("table1".to_owned(), t.elapsed().as_secs_f64());
    let t = Instant::now();
    let run_table2 = |c: &Table2Config, what: &str| -> Result<Table2> {
        let runs = (c.seeds * c.tasks.len() * c.states.len()) as u64;
        let bar = progress.then(|| progress_bar(runs, what));
        let t2 = table2(c, bar.as_ref(), cancel)?;
        if let Some(b) = &bar {
            b.finish_and_clear();
        }
        Ok(t2)
    };
    let t2 = run_table2(&config.table2, "table 2 runs")?;
    seconds.insert("table2".to_owned(), t.elapsed().as_secs_f64());
    let t = Instant::now();
    let t2a = config
        .anticipation
        .as_ref()
        .map(|c| run_table2(c, "table 2 runs, anticipation setting"))
        .transpose()?;
    if t2a.is_some() {
        seconds.insert("table2_anticipation".to_owned(), t.elapsed().as_secs_f64());
    }
    let t = Instant::now();
    let t2p =
        config.paper.as_ref().map(|c| run_table2(c, "table 2 runs, paper's recipe")).transpose()?;
    if t2p.is_some() {
        seconds.insert("table2_paper".to_owned(), t.elapsed().as_secs_f64());
    }
    let t = Instant::now();
    let t3 = table3(&config.table3, config.seed, cancel)?;
    seconds.insert("table3".to_owned(), t.elapsed().as_secs_f64());
    let t = Instant::now();
    let f5 = fig5(&config.fig5, config.seed, cancel)?;
    seconds.insert("fig5".to_owned(), t.elapsed().as_secs_f64());
    let t = Instant::now();
    let (f6, frames) = fig6(&config.fig6, cancel)?;
    create_dir(out)?;
    write_gif(&frames, &out.join("fig6.gif"))?;
    seconds.insert("fig6".to_owned(), t.elapsed().as_secs_f64());
    let t = Instant::now();
    let speed = config
        .speed_curves
        .as_ref()
        .map(|c| speed_curves(c, &config.diagnostic, cancel))
        .transpose()?;
    if speed.is_some() {
        seconds.insert("speed_curves".to_owned(), t.elapsed().as_secs_f64());
    }
    let report = Report {
        config: config.clone(),
        table1: t1,
        table2_summary: summarize_table2(&t2),
        table2: t2,
        table2_anticipation: t2a,
        table2_paper: t2p,
        table3: t3,
        fig5: f5,
        diagnostic,
        speed_curves: speed,
        fig6: f6,
        seconds,
    };
    write_report(&report, out)?;
    Ok(report)
}

/// Writes `results.json`, `REPORT.md`, the CSV and the PNG plots into `out`, and `config.json`
/// last: a directory with a `config.json` holds a complete run (see [`crate::cli::CliArgs::start`]).
pub fn write_report(report: &Report, out: &Path) -> Result<()> {
    create_dir(out)?;
    remove_config(out)?;
    write_json(&out.join("results.json"), report)?;
    write_fig5(&report.fig5, out)?;
    write_diagnostic(&report.diagnostic, out)?;
    if let Some(s) = &report.speed_curves {
        write_speed_curves(s, &report.diagnostic, out)?;
    }
    write_learning_curves(&report.table2, out)?;
    if let Some(t) = &report.table2_anticipation {
        write_learning_curves_named(t, out, "learning_anticipation", ", anticipation setting")?;
    }
    if let Some(t) = &report.table2_paper {
        write_learning_curves_named(t, out, "learning_paper", ", paper's recipe")?;
    }
    let criterion = report.config.table1.run.search.criterion.name();
    write_search_curves(&report.table1, criterion, out)?;
    write_text(&out.join("REPORT.md"), &markdown(report))?;
    write_json(&out.join("config.json"), &report.config)
}

/// Writes `fig5.csv`, `fig5_ball_y.png` and `fig5_goal_corner_y.png`.
pub fn write_fig5(f: &Fig5, out: &Path) -> Result<()> {
    let mut csv = String::from("step,ball_y_error_px,goal_top_left_y_error_px\n");
    let n = f.ball_y.len().max(f.goal_corner_y.len());
    for t in 0..n {
        let a = f.ball_y.get(t).map_or(String::new(), |v| format!("{v:.4}"));
        let b = f.goal_corner_y.get(t).map_or(String::new(), |v| format!("{v:.4}"));
        let _ = writeln!(csv, "{t},{a},{b}");
    }
    write_text(&out.join("fig5.csv"), &csv)?;
    let pts = |v: &[f64]| v.iter().enumerate().map(|(t, &e)| (t as f64, e)).collect::<Vec<_>>();
    LinePlot::new(640, 240)
        .title("Fig. 5: one-step prediction error of the ball's y")
        .labels("step (1/30 s)", "error (px)")
        .with("", pts(&f.ball_y), PLOT_COLOURS[0])
        .y_range(-10.0, 10.0)
        .write(&out.join("fig5_ball_y.png"))?;
    LinePlot::new(640, 240)
        .title("Fig. 5: one-step prediction error of the goal's top-left corner y")
        .labels("step (1/30 s)", "error (px)")
        .with("", pts(&f.goal_corner_y), PLOT_COLOURS[1])
        .y_range(-6.0, 14.0)
        .write(&out.join("fig5_goal_corner_y.png"))
}

/// A CSV of the diagnostic's grid: one row per (gap, kick speed) point, one success column
/// (%) per name.
fn grid_csv<'a>(
    names: impl Iterator<Item = &'a str>,
    rows: impl Iterator<Item = ([[u32; 2]; 2], f32, Vec<f64>)>,
) -> String {
    let mut csv =
        String::from("kick_speed_m_s,gap_start_lo,gap_start_hi,gap_length_lo,gap_length_hi");
    for name in names {
        let _ = write!(csv, ",{name}_success_pct");
    }
    csv.push('\n');
    for ([[a, b], [c, e]], v, success) in rows {
        let _ = write!(csv, "{v:.3},{a},{b},{c},{e}");
        for x in success {
            let _ = write!(csv, ",{x:.2}");
        }
        csv.push('\n');
    }
    csv
}

/// The gaps of a grid, each once, in the order they first come.
fn distinct_gaps(points: impl Iterator<Item = [[u32; 2]; 2]>) -> Vec<[[u32; 2]; 2]> {
    let mut gaps = Vec::new();
    for g in points {
        if !gaps.contains(&g) {
            gaps.push(g);
        }
    }
    gaps
}

/// Writes `diagnostic.csv` (one row per kick speed, one column per scripted shooter) and
/// `diagnostic.png` (success against kick speed).
pub fn write_diagnostic(d: &Diagnostic, out: &Path) -> Result<()> {
    let csv = grid_csv(
        d.policies.iter().map(|p| p.name()),
        d.points.iter().map(|q| (q.gap, q.speed, q.success.clone())),
    );
    write_text(&out.join("diagnostic.csv"), &csv)?;
    let mut plot = LinePlot::new(640, 360)
        .title("Scripted shooters against the kick speed")
        .labels("kick speed (m/s)", "success (%)")
        .y_range(0.0, 100.0);
    let gaps = distinct_gaps(d.points.iter().map(|q| q.gap));
    // Identical curves (the oracle does not look at the image, so a gap leaves it alone; the
    // memory shooter is the reactive one while the ball stays in view) are drawn once, under
    // one label naming them all.
    let mut series: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
    for gap in &gaps {
        let tag = if gap[1] == [0, 0] {
            String::new()
        } else {
            format!(", hidden {}-{} steps", gap[1][0], gap[1][1])
        };
        for (j, p) in d.policies.iter().enumerate() {
            let pts: Vec<(f64, f64)> = d
                .points
                .iter()
                .filter(|q| q.gap == *gap)
                .map(|q| (f64::from(q.speed), q.success[j]))
                .collect();
            let name = format!("{}{tag}", p.name());
            match series.iter_mut().find(|(_, q)| *q == pts) {
                Some((label, _)) => *label = format!("{label} = {name}"),
                None => series.push((name, pts)),
            }
        }
    }
    for ((label, pts), colour) in series.into_iter().zip(PLOT_COLOURS.iter().cycle()) {
        plot = plot.with(label, pts, *colour);
    }
    plot.write(&out.join("diagnostic.png"))
}

/// Writes `frames` as an animated GIF at 15 frames/s (each frame's own palette), looping.
pub fn write_gif(frames: &[Frame], path: &Path) -> Result<()> {
    let Some(first) = frames.first() else {
        return Err(Error::InvalidConfig { field: "frames", reason: "no frames to write".into() });
    };
    let size = |v: usize| {
        u16::try_from(v).map_err(|_| Error::InvalidConfig {
            field: "frames",
            reason: format!("a frame side of {v} pixels is too large for a GIF"),
        })
    };
    let (w, h) = (size(first.width)?, size(first.height)?);
    let tmp = path.with_extension("gif.part");
    let write = || -> std::result::Result<(), String> {
        let file = std::fs::File::create(&tmp).map_err(|e| e.to_string())?;
        let mut enc = gif::Encoder::new(std::io::BufWriter::new(file), w, h, &[])
            .map_err(|e| e.to_string())?;
        enc.set_repeat(gif::Repeat::Infinite).map_err(|e| e.to_string())?;
        for f in frames {
            if (f.width, f.height) != (first.width, first.height) {
                return Err("frames of different sizes".into());
            }
            let mut g = gif::Frame::from_rgb_speed(w, h, &f.rgb, 10);
            g.delay = 7;
            enc.write_frame(&g).map_err(|e| e.to_string())?;
        }
        Ok(())
    };
    write().map_err(|message| Error::Io { path: path.display().to_string(), message })?;
    std::fs::rename(&tmp, path).map_err(|e| io_err(path, e))
}

/// The Markdown of Fig. 6.
#[must_use]
pub fn fig6_markdown(f: &Fig6, c: &Fig6Config) -> String {
    let o = f.outcomes.fractions();
    let ended =
        o.iter().map(|(k, v)| format!("{k} {:.1} %", 100.0 * v)).collect::<Vec<_>>().join(", ");
    format!(
        "Both learners on {} (seed {}), together: the passer's (trained on passing) pushes the \
         resting ball, the shooter's (trained on shooting a ball kicked by the scripted passer) \
         shoots it. Over {} joint episodes the passer pushed the ball in {:.1} %, the shooter \
         touched it after that in {:.1} %, and it went into the goal in **{:.1} %** (from the \
         passer's push alone, the shooter not touching it, in {:.1} %; by the shooter with a ball \
         the passer never touched, in {:.1} %). Alone, in \
         their own tasks, the shooter scores {:.1} % and the passer passes {:.1} %. How the \
         joint episodes ended: {ended}. `fig6.gif` animates episode seed {} ({} steps): the top \
         view, with the shooter's camera above the passer's.\n",
        f.state.label(),
        c.seed,
        f.trials,
        f.passed,
        f.received,
        f.success,
        f.passer_scored,
        f.shooter_alone_scored,
        f.alone[0],
        f.alone[1],
        f.animated_seed,
        f.animated_steps
    )
}

/// Writes `speed_learners.csv` (one row per grid point, one column per learner) and
/// `diagnostic_learners.png`: the learners' success against the kick speed, under each gap of
/// the grid, with the reactive shooter and the oracle of `d` (the same grid) for reference.
pub fn write_speed_curves(s: &SpeedCurves, d: &Diagnostic, out: &Path) -> Result<()> {
    let csv = grid_csv(
        s.curves.iter().map(|c| c.state.name()),
        s.points
            .iter()
            .enumerate()
            .map(|(i, &(gap, v))| (gap, v, s.curves.iter().map(|c| c.success[i]).collect())),
    );
    write_text(&out.join("speed_learners.csv"), &csv)?;
    let mut plot = LinePlot::new(640, 360)
        .title("Learners against the kick speed")
        .labels("kick speed (m/s)", "success (%)")
        .y_range(0.0, 100.0);
    let gaps = distinct_gaps(s.points.iter().map(|&(g, _)| g));
    let mut colours = PLOT_COLOURS.iter().cycle();
    for gap in &gaps {
        let tag = if gap[1] == [0, 0] {
            String::new()
        } else {
            format!(", hidden {}-{}", gap[1][0], gap[1][1])
        };
        let at = |f: &dyn Fn(usize) -> f64| -> Vec<(f64, f64)> {
            s.points
                .iter()
                .enumerate()
                .filter(|(_, (g, _))| g == gap)
                .map(|(i, (_, v))| (f64::from(*v), f(i)))
                .collect()
        };
        for c in &s.curves {
            let pts = at(&|i| c.success[i]);
            plot = plot.with(
                format!("{}{tag}", c.state.name()),
                pts,
                *colours.next().unwrap_or(&PLOT_COLOURS[0]),
            );
        }
        for p in [crate::Scripted::Reactive, crate::Scripted::Oracle] {
            let pts: Vec<(f64, f64)> = d
                .points
                .iter()
                .enumerate()
                .filter(|(_, q)| q.gap == *gap)
                .filter_map(|(i, q)| Some((f64::from(q.speed), d.success(i, p)?)))
                .collect();
            if !pts.is_empty() {
                plot = plot.with(
                    format!("{} (scripted){tag}", p.name()),
                    pts,
                    *colours.next().unwrap_or(&PLOT_COLOURS[0]),
                );
            }
        }
    }
    plot.write(&out.join("diagnostic_learners.png"))
}

/// The Markdown of the learners' speed curves: success (%) per grid point, one column per
/// learner.
#[must_use]
pub fn speed_curves_markdown(s: &SpeedCurves) -> String {
    let mut md = String::from("| kick speed (m/s) | ball hidden (steps) |");
    for c in &s.curves {
        let _ = write!(md, " {} |", c.state.name());
    }
    md.push_str("\n|---|---|");
    md.push_str(&"---|".repeat(s.curves.len()));
    md.push('\n');
    for (i, (gap, v)) in s.points.iter().enumerate() {
        let hidden = if gap[1] == [0, 0] {
            "—".to_owned()
        } else {
            format!("{}–{} from step {}–{}", gap[1][0], gap[1][1], gap[0][0], gap[0][1])
        };
        let _ = write!(md, "| {v:.2} | {hidden} |");
        for c in &s.curves {
            let _ = write!(md, " {:.1} |", c.success[i]);
        }
        md.push('\n');
    }
    md
}

/// The Markdown of the diagnostic: success (%) per kick speed, one column per policy and gap.
#[must_use]
pub fn diagnostic_markdown(d: &Diagnostic) -> String {
    let mut s = format!(
        "**Scripted shooters, success (%) over {} episodes per point (episode seeds from {})**\n\n",
        d.config.trials, d.config.first_seed
    );
    s.push_str("| kick speed (m/s) | visibility gap (start, length; steps) |");
    for p in &d.policies {
        let _ = write!(s, " {} |", p.name());
    }
    s.push_str("\n|---|---|");
    s.push_str(&"---|".repeat(d.policies.len()));
    s.push('\n');
    for q in &d.points {
        let [[a, b], [c, e]] = q.gap;
        let gap =
            if [c, e] == [0, 0] { "none".to_owned() } else { format!("{a}–{b}, {c}–{e}") };
        let _ = write!(s, "| {:.2} ± {:.2} | {gap} |", q.speed, d.config.spread);
        for v in &q.success {
            let _ = write!(s, " {v:.1} |");
        }
        s.push('\n');
    }
    s
}

/// Writes `learning_<task>.png`: mean success per block of training episodes, one line per state
/// kind.
pub fn write_learning_curves(t: &Table2, out: &Path) -> Result<()> {
    write_learning_curves_named(t, out, "learning", "")
}

/// [`write_learning_curves`] into `<prefix>_<task>.png`, `what` added to the titles.
pub fn write_learning_curves_named(t: &Table2, out: &Path, prefix: &str, what: &str) -> Result<()> {
    for task in TaskKind::ALL {
        let mut plot = LinePlot::new(480, 300)
            .title(format!("Learning: {}{what}", task.name()))
            .labels("training episode", "success rate")
            .y_range(0.0, 1.0);
        let mut any = false;
        for (state, colour) in StateKind::ALL.into_iter().zip(PLOT_COLOURS) {
            if let Some(c) = t.cell(task, state) {
                let curve = c.curve.iter().map(|&(e, s)| (e as f64, s)).collect();
                plot = plot.with(state.label(), curve, colour);
                any = true;
            }
        }
        if any {
            plot.write(&out.join(format!("{prefix}_{}.png", task.name())))?;
        }
    }
    Ok(())
}

/// Writes `search_<agent>.png`: the criterion (named `criterion` on the y axis) against the
/// order, one line per lag.
pub fn write_search_curves(t: &Table1, criterion: &str, out: &Path) -> Result<()> {
    for (agent, rows) in &t.search {
        let mut plot = LinePlot::new(480, 300)
            .title(format!("Lag and order search: {agent}"))
            .labels("state dimension n", criterion);
        let max_lag = rows.iter().map(|r| r.0).max().unwrap_or(0);
        for lag in 1..=max_lag {
            let pts: Vec<(f64, f64)> =
                rows.iter().filter(|r| r.0 == lag).map(|r| (r.1 as f64, r.3)).collect();
            plot =
                plot.with(format!("l = {lag}"), pts, PLOT_COLOURS[(lag - 1) % PLOT_COLOURS.len()]);
        }
        plot.write(&out.join(format!("search_{}.png", agent.replace(' ', "_"))))?;
    }
    Ok(())
}

fn model_table(title: &str, rows: &[ModelRow], paper: &[PaperRow]) -> String {
    let mut s = format!("**{title}**\n\n");
    s.push_str("| agent | l | n | log\\|R̂\\| (standardised) | log\\|R̂\\| (pixels) | AIC | l at min AIC | paper l | paper n | paper log\\|R\\| | paper AIC |\n");
    s.push_str("|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (i, r) in rows.iter().enumerate() {
        let p = paper.get(i);
        let _ = writeln!(
            s,
            "| {} | {} | {} | {:.3} | {:.3} | {:.0} | {} | {} | {} | {} | {} |",
            r.agent,
            r.lag,
            r.order,
            r.log_det_r,
            r.log_det_r_pixels,
            r.aic,
            r.min_criterion_lag,
            p.map_or("–".into(), |p| p.lag.to_string()),
            p.map_or("–".into(), |p| p.order.to_string()),
            p.map_or("–".into(), |p| format!("{:.3}", p.log_det_r)),
            p.map_or("–".into(), |p| format!("{:.0}", p.aic)),
        );
    }
    s
}

/// The spread over seeds of a table's rows: the chosen lags counted, the orders' min / median /
/// max and how many sit at the search's order cap, log|R̂| as mean ± std.
fn spread_table(title: &str, seeds: &[u64], rows: &[RowSpread], paper: &[PaperRow]) -> String {
    type R = RowSpread;
    let mut s = format!(
        "**{title}, over {} seeds ({}–{})**\n\n",
        seeds.len(),
        seeds.first().copied().unwrap_or(0),
        seeds.last().copied().unwrap_or(0)
    );
    s.push_str("| agent | l (value×seeds) | n min / median / max | n at the order cap | log\\|R̂\\| (standardised) | log\\|R̂\\| (pixels) | AIC | paper l | paper n |\n");
    s.push_str("|---|---|---|---|---|---|---|---|---|\n");
    let counts = |v: &[usize]| {
        R::counts(v).iter().map(|(x, c)| format!("{x}×{c}")).collect::<Vec<_>>().join(", ")
    };
    for (i, r) in rows.iter().enumerate() {
        let p = paper.get(i);
        let (lo, med, hi) = R::min_median_max(&r.orders).unwrap_or((0, 0, 0));
        let cap = match R::min_median_max(&r.order_caps) {
            Some((a, _, b)) if a == b => format!("{} (cap {a})", r.at_cap),
            Some((a, _, b)) => format!("{} (cap {a}–{b})", r.at_cap),
            None => "–".into(),
        };
        let _ = writeln!(
            s,
            "| {} | {} | {lo} / {med} / {hi} | {cap} | {:.3} ± {:.3} | {:.3} ± {:.3} | {:.0} ± {:.0} | {} | {} |",
            r.agent,
            counts(&r.lags),
            r.log_det_r.mean,
            r.log_det_r.std,
            r.log_det_r_pixels.mean,
            r.log_det_r_pixels.std,
            r.aic.mean,
            r.aic.std,
            p.map_or("–".into(), |p| p.lag.to_string()),
            p.map_or("–".into(), |p| p.order.to_string()),
        );
    }
    let capped: usize = rows.iter().map(|r| r.at_cap).sum();
    if capped > 0 {
        let _ = writeln!(
            s,
            "\n{capped} of the chosen orders above sit at the search's order cap (the largest order \
             tried at the chosen lag): the criterion may keep falling beyond it \
             (`search.max_order`)."
        );
    } else {
        s.push_str("\nNo chosen order sits at the search's order cap.\n");
    }
    s
}

/// The Markdown of Table 1.
#[must_use]
pub fn table1_markdown(t: &Table1) -> String {
    let mut s = model_table(
        &format!(
            "Table 1: estimated dimensions (simulation), seed {}",
            t.seeds.first().copied().unwrap_or(0)
        ),
        &t.rows,
        &t.paper,
    );
    if !t.spread.is_empty() {
        s.push('\n');
        s.push_str(&spread_table("Table 1", &t.seeds, &t.spread, &t.paper));
    }
    if let (Some([lo, hi]), false) = (t.short_hold, t.short_hold_rows.is_empty()) {
        let title = format!(
            "The same, from explorations whose random actions are held {lo}–{hi} steps \
             (`table1.short_hold`), first seed only"
        );
        s.push('\n');
        s.push_str(&model_table(&title, &t.short_hold_rows, &t.paper));
    }
    s
}

/// The Markdown of Table 2.
#[must_use]
pub fn table2_markdown(t: &Table2) -> String {
    let mut s = format!(
        "**Table 2: success rates (%) of the greedy policy, mean ± std over seeds {}–{} ({} \
         seeds of the protocol)**\n\n",
        t.seeds[0], t.seeds[1], t.seed_role
    );
    s.push_str("| task | current features (ours) | CVA states (ours) | paper current | paper CVA | seeds | s per run (current / CVA) |\n|---|---|---|---|---|---|---|\n");
    for &(task, pc, pv) in &t.paper {
        let (Some(c), Some(v)) = (t.cell(task, StateKind::Current), t.cell(task, StateKind::Cva))
        else {
            continue;
        };
        let _ = writeln!(
            s,
            "| {} | {:.1} ± {:.1} | {:.1} ± {:.1} | {pc} | {pv} | {} | {:.1} / {:.1} |",
            task.name(),
            100.0 * c.mean,
            100.0 * c.std,
            100.0 * v.mean,
            100.0 * v.std,
            c.success.len(),
            c.seconds,
            v.seconds
        );
    }
    s.push_str(&kinds_markdown(t));
    s.push_str(&outcomes_markdown(t));
    s
}

/// Every state kind run, one row each, with the per-seed success rates (seed by seed, in seed
/// order, so the kinds pair up by column): the baselines beside the paper's two kinds.
fn kinds_markdown(t: &Table2) -> String {
    let kinds: Vec<StateKind> =
        StateKind::ALL.into_iter().filter(|&k| t.cells.iter().any(|c| c.state == k)).collect();
    let mut s = String::from("\n| task | state | success (%) | per seed |\n|---|---|---|---|\n");
    for task in TaskKind::ALL {
        for &k in &kinds {
            if let Some(c) = t.cell(task, k) {
                let per: Vec<String> =
                    c.success.iter().map(|v| format!("{:.0}", 100.0 * v)).collect();
                let _ = writeln!(
                    s,
                    "| {} | {} | {:.1} ± {:.1} | {} |",
                    task.name(),
                    k.label(),
                    100.0 * c.mean,
                    100.0 * c.std,
                    per.join(" ")
                );
            }
        }
    }
    s
}

/// How the evaluation episodes ended, per task and state kind (% of all trials over the seeds).
fn outcomes_markdown(t: &Table2) -> String {
    let cells: Vec<&Table2Cell> = t.cells.iter().filter(|c| c.outcomes.trials() > 0).collect();
    if cells.is_empty() {
        return String::new();
    }
    let mut s = String::from(
        "\n**How the evaluation episodes ended (% of all trials over the seeds; \"touched\": the \
         learner touched the ball)**\n\n| task | state |",
    );
    let names = Outcomes::default().fractions().map(|(name, _)| name);
    for name in names {
        let _ = write!(s, " {name} |");
    }
    s.push_str("\n|---|---|");
    s.push_str(&"---|".repeat(names.len()));
    s.push('\n');
    for c in cells {
        let _ = write!(s, "| {} | {} |", c.task.name(), c.state.label());
        for (_, f) in c.outcomes.fractions() {
            let _ = write!(s, " {:.1} |", 100.0 * f);
        }
        s.push('\n');
    }
    s
}

/// The Markdown of Table 3 and the swap.
#[must_use]
pub fn table3_markdown(t: &Table3) -> String {
    let first = t.seeds.first().copied().unwrap_or(0);
    let mut s = model_table(
        &format!("Table 3 (real noise mode), from the shooter, seed {first}"),
        &t.shooter,
        &t.paper_shooter,
    );
    s.push('\n');
    s.push_str(&model_table(
        &format!("Table 3 (real noise mode), from the passer, seed {first}"),
        &t.passer,
        &t.paper_passer,
    ));
    if !t.shooter_spread.is_empty() {
        s.push('\n');
        s.push_str(&spread_table(
            "Table 3 from the shooter",
            &t.seeds,
            &t.shooter_spread,
            &t.paper_shooter,
        ));
        s.push('\n');
        s.push_str(&spread_table(
            "Table 3 from the passer",
            &t.seeds,
            &t.passer_spread,
            &t.paper_passer,
        ));
    }
    if !t.swap_spread.is_empty() {
        let _ = write!(
            s,
            "\n**Model swap over {} seeds: one-step prediction error of each robot's model on each \
             robot's observations (mean ± std)**\n\n",
            t.seeds.len()
        );
        s.push_str("| object | model of | data of | MSE (pixels²) | log det (pixels) | seeds where worse than the data owner's own model |\n|---|---|---|---|---|---|\n");
        for r in &t.swap_spread {
            let worse = if r.model_of == r.data_of {
                "(own model)".to_owned()
            } else {
                format!("{} / {}", r.worse_than_own, r.compared)
            };
            let _ = writeln!(
                s,
                "| {} | {} | {} | {:.2} ± {:.2} | {:.2} ± {:.2} | {worse} |",
                r.object,
                r.model_of,
                r.data_of,
                r.mse.mean,
                r.mse.std,
                r.log_det.mean,
                r.log_det.std
            );
        }
    }
    s.push_str("\n**Model swap, first seed: one-step prediction error of each robot's model on each robot's observations**\n\n");
    s.push_str("| object | model of | data of | MSE (pixels², summed over channels; dominated by the areas) | log det of the error covariance (pixels) |\n|---|---|---|---|---|\n");
    for r in &t.swap {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {:.2} | {:.2} |",
            r.object, r.model_of, r.data_of, r.mse, r.log_det
        );
    }
    s
}

fn markdown(r: &Report) -> String {
    let mut s = String::from("# cvasoccer: results beside the paper's\n\n");
    s.push_str("Uchibe, Asada & Hosoda (ICCV 1998), *State Space Construction for Behavior Acquisition in Multi Agent Environments with Vision and Action*. Every number below is in `results.json`; the settings are in `config.json`.\n\n");
    let _ = writeln!(
        s,
        "Wall time: {}.\n",
        r.seconds.iter().map(|(k, v)| format!("{k} {v:.1} s")).collect::<Vec<_>>().join(", ")
    );
    s.push_str("## The task diagnostic\n\n");
    s.push_str(&diagnostic_markdown(&r.diagnostic));
    s.push_str(DIAGNOSTIC_NOTES);
    if let Some(sc) = &r.speed_curves {
        let c = &sc.config;
        let task = &c.run.shoot;
        let _ = write!(
            s,
            "\n### The learners on the same grid\n\nOne shooting learner per state kind, run seed {} \
             ({} seed), trained with kicks of {}–{} m/s and the ball hidden for {}–{} steps from \
             step {}–{}{}, then scored greedily at every point of the grid above over {} episodes \
             each (`speed_learners.csv`, `diagnostic_learners.png`, which draws the reactive and \
             oracle shooters beside them). One seed per kind: a single run's spread is that of \
             Table 2's seeds.\n\n",
            c.seed,
            r.config.table2.protocol.role(c.seed, 1),
            task.kick_speed[0],
            task.kick_speed[1],
            task.gap_length[0],
            task.gap_length[1],
            task.gap_start[0],
            task.gap_start[1],
            if task.gap_after_kick { " after the kick" } else { "" },
            c.trials
        );
        s.push_str(&speed_curves_markdown(sc));
        s.push('\n');
    }
    s.push_str("## Table 1\n\n");
    s.push_str(&table1_markdown(&r.table1));
    s.push_str(TABLE1_NOTES);
    s.push_str("\nSearch curves (criterion against the order n, one line per lag l): ");
    s.push_str(
        &r.table1
            .search
            .iter()
            .map(|(a, _)| format!("`search_{}.png`", a.replace(' ', "_")))
            .collect::<Vec<_>>()
            .join(", "),
    );
    s.push_str("\n\n## Table 2\n\n");
    s.push_str(&table2_markdown(&r.table2));
    s.push_str(&table2_settings(&r.config.table2.run));
    if let Some(t) = &r.table2_anticipation {
        let c =
            r.config.anticipation.as_ref().map_or_else(RunConfig::anticipation, |a| a.run.clone());
        let _ = write!(
            s,
            "\n### In the anticipation setting\n\nThe same learners, with kicks of {}–{} m/s and the ball hidden from the learner for {}–{} steps from step {}–{} of each episode (see the task diagnostic above; `TaskConfig::anticipation`).\n\n",
            c.shoot.kick_speed[0],
            c.shoot.kick_speed[1],
            c.shoot.gap_length[0],
            c.shoot.gap_length[1],
            c.shoot.gap_start[0],
            c.shoot.gap_start[1]
        );
        s.push_str(&table2_markdown(t));
        s.push_str(
            "\nLearning curves: `learning_anticipation_shoot.png`, `learning_anticipation_pass.png`.\n",
        );
    }
    if let Some(t) = &r.table2_paper {
        s.push_str("\n### With the paper's recipe\n\nThe paper's lag rule, the literal CVA, the window estimator, one-step Watkins Q-learning (λ = 0, traces cut), all n* states and no coasting (`RunConfig::paper`, `configs/paper.json`).\n\n");
        s.push_str(&table2_markdown(t));
    }
    s.push_str(TABLE2_NOTES);
    s.push_str("\nLearning curves (success rate of the exploring policy per block of training episodes, mean over seeds): `learning_shoot.png`, `learning_pass.png`.\n\n");
    s.push_str("## Table 3\n\n");
    s.push_str(&table3_markdown(&r.table3));
    s.push_str(&bodies_markdown(&r.config.table3.run.soccer.world.robots));
    s.push_str(TABLE3_NOTES);
    s.push_str("\n## Fig. 6\n\n");
    s.push_str(&fig6_markdown(&r.fig6, &r.config.fig6));
    s.push_str("\n## Fig. 5\n\n");
    let _ = writeln!(
        s,
        "One-step prediction errors on fresh data (real noise mode), {} steps: RMS {:.2} px for the ball's y (`fig5_ball_y.png`, y axis −10…10 px), {:.2} px for the goal's top-left corner y (`fig5_goal_corner_y.png`, −6…14 px as in the paper). Traces in `fig5.csv`.",
        r.fig5.ball_y.len(),
        r.fig5.rms[0],
        r.fig5.rms[1]
    );
    s
}

const TABLE1_NOTES: &str = "
Where ours differs and why:
- Scale. Our search runs on standardised outputs (each channel divided by its standard
  deviation), so \"log|R̂| < 0\" means \"prediction error smaller than the signal\" whatever the
  units. The pixel column is the same residual in image units (areas in pixels²), where the area
  channels dominate the determinant.
- Collinear features. The ball's 4, the goal's 11 and the robot's 5 numbers are generated by 2–3
  degrees of freedom, so the standardised R̂ is nearly singular and its log det strongly
  negative; the feature noise of the task (`TaskConfig::feature_noise`) keeps it well
  conditioned without removing the collinearity.
- Orders. With thousands of samples AIC's penalty is small beside N·Δlog|R̂|, so the order grows
  until the linear model captures much of the camera's nonlinear projection.
- Lags. The column \"l at min AIC\" is AIC's own choice on a common sample
  (`LagRule::CommonSample`); the experiments take the smallest lag whose log|R̂| is within
  `lag_tolerance` nats per output of the best lag's (`LagRule::Parsimonious`). The measurements
  behind this choice are in `docs/experiments.md`.
- Compare the random-walk and move-to-the-ball rows for the paper's pattern (a purposeful robot
  is better predicted than a random one); where the numbers do not show it, it did not hold in
  this run.
";

/// The learner's settings in words, from the configuration the run used.
fn table2_settings(run: &RunConfig) -> String {
    let l = &run.learn;
    let q = &l.q;
    let mut s = String::from("\nSettings (all in `config.json`): ");
    let _ = write!(
        s,
        "the learner decides every `action_repeat` = {} camera frames and holds its action in \
         between. {}, which {} the eligibility traces over exploratory actions (`cut_traces` {}): \
         α {}{}, γ {}, λ {}, ε {} → {} over {} episodes, initial value {}, {} training episodes. \
         The evaluation {}. ",
        l.action_repeat,
        match (q.sarsa, q.cut_traces) {
            (true, _) => "Sarsa(λ) (`sarsa` true: it bootstraps on the action it takes next)",
            (false, true) => "Watkins' Q(λ)",
            (false, false) => "Peng's Q(λ)",
        },
        if q.cuts_traces() { "cuts" } else { "keeps" },
        q.cuts_traces(),
        q.alpha,
        q.alpha_end.map_or(String::new(), |end| format!(
            " falling linearly to {end} over {} episodes",
            q.alpha_decay_episodes
        )),
        q.gamma,
        q.lambda,
        q.epsilon_start,
        q.epsilon_end,
        q.epsilon_decay_episodes,
        q.initial_q,
        l.episodes,
        if l.eval_epsilon > 0.0 {
            format!("takes a random action with probability {}", l.eval_epsilon)
        } else {
            "is greedy (`eval_epsilon` 0)".into()
        },
    );
    if l.selection(0).is_some() {
        let _ = write!(
            s,
            "It evaluates the best of the policies checked every `select_every` = {} episodes \
             from episode {} on and at the end, each scored on {} validation episodes. ",
            l.select_every, l.select_from, l.select_trials
        );
    } else {
        s.push_str("It evaluates the policy at the end of the training (`select_every` 0). ");
    }
    let kinds: Vec<StateKind> =
        StateKind::ALL.into_iter().filter(|k| l.for_state(*k).quantizer != l.quantizer).collect();
    for (task, name) in [(TaskKind::Shoot, "Shooting"), (TaskKind::Pass, "Passing")] {
        if kinds.is_empty() {
            let _ = write!(
                s,
                "{name} quantiser: {}. ",
                quantizer_words(l.quantizer.for_task(task), task)
            );
        } else {
            let each: Vec<String> = StateKind::ALL
                .into_iter()
                .map(|k| {
                    let q = l.for_state(k).quantizer;
                    format!("{} {}", k.name(), quantizer_words(q.for_task(task), task))
                })
                .collect();
            let _ = write!(s, "{name} quantisers, per state kind: {}. ", each.join("; "));
        }
    }
    let names = |task: TaskKind| {
        Object::observed_in(task).iter().map(|o| o.name()).collect::<Vec<_>>().join(", ")
    };
    let _ = write!(
        s,
        "Objects: {} when shooting, {} when passing. CVA: the leading {} canonical states of \
         each object's model plus a visibility flag; baseline: each object's current features \
         (the goal by its centre and area), with visibility flags. ",
        names(TaskKind::Shoot),
        names(TaskKind::Pass),
        l.max_state_dims
    );
    if l.coast_steps > 0 {
        let _ = write!(
            s,
            "Out of view, each CVA estimator coasts for up to `coast_steps` = {} steps ({:.1} s) \
             on its model's time update (the Kalman predictor without the measurement update; \
             the window estimator on its own predicted outputs), with the flag ½; then the \
             object is lost (zeros, flag 0). ",
            l.coast_steps,
            f64::from(l.coast_steps) / 30.0
        );
    } else {
        s.push_str("Out of view, an object is lost at once (zeros, flag 0; the paper's reading). ");
    }
    if l.hold_steps > 0 {
        let _ = write!(
            s,
            "An object's last seen block is held (flag ½) for up to `hold_steps` = {} steps. ",
            l.hold_steps
        );
    } else {
        s.push_str("The baseline has no model: an object out of view is lost at once. ");
    }
    s.push('\n');
    s
}

/// A quantiser of task `task` in words.
fn quantizer_words(q: &QuantizerKind, task: TaskKind) -> String {
    match q {
        QuantizerKind::ObjectBins(c) => {
            let per: Vec<String> = Object::observed_in(task)
                .iter()
                .zip(c.bins.iter().zip(&c.dims))
                .map(|(o, (&b, &d))| match d {
                    0 => format!("{}: in view or not", o.name()),
                    1 => format!("{}: {b} quantile bins on its leading state", o.name()),
                    _ => {
                        format!("{}: {b} quantile bins on each of its {d} leading states", o.name())
                    }
                })
                .collect();
            format!(
                "per-object bins ({}; the baseline's leading states are its first features), plus \
                 an out-of-view cell per object and, with coasting, cells for predicted states",
                per.join("; ")
            )
        }
        QuantizerKind::Tiles(c) => format!(
            "tile coding with a linear Q function ({} tilings of {} tiles per dimension over {}, \
             hashed into {} weights per action)",
            c.n_tilings,
            c.tiles_per_dim,
            c.leading_dims
                .map_or("the whole vector".to_string(), |d| format!("the leading {d} dimensions")),
            c.memory_size
        ),
        QuantizerKind::Bins(c) => format!("{} quantile bins per dimension", c.bins_per_dim),
        QuantizerKind::KMeans(c) => format!("k-means with {} codewords", c.k),
        QuantizerKind::PerObject(c) => {
            format!("per-object k-means codebooks of {:?} codewords", c.k)
        }
        QuantizerKind::ByTask { .. } => "per task (see `config.json`)".into(),
    }
}

const DIAGNOSTIC_NOTES: &str = "
Before any learner runs: scripted shooters on the shooting task (the passer runs up and kicks),
one steering by the ball's current image x and standing still while it sees no ball
(reactive), one that keeps steering by the last seen image x for up to 1 s (memory), and one
that knows the ball's true position and velocity and steers for a point just behind its
predicted position on its line to the goal (oracle). A setting in which the reactive shooter
fails and the oracle does not needs the ball's motion, which the current image lacks; the rows
with a visibility gap (the ball hidden from the shooter for a stretch of steps while it rolls)
are such a setting. `diagnostic.png` draws the table.

";

const TABLE2_NOTES: &str = "
The outcome table above shows where the episodes are lost. The ablations behind the defaults
(training length, quantiser resolution, decision interval, λ, Sarsa against Q-learning, states
per object, coasting) are in `docs/experiments.md`, each with the settings that regenerate it.
";

/// The two robots' bodies in words, from the configuration the run used.
fn bodies_markdown(robots: &[cvasoccer_sim::config::RobotConfig]) -> String {
    let mut s = String::from(
        "\nThe two robots' bodies (`world.robots` in `config.json`), which the swap puts to the \
         test: ",
    );
    let parts: Vec<String> = robots
        .iter()
        .zip(["shooter", "passer"])
        .map(|(r, name)| {
            format!(
                "{name} {} m/s, steering limit {} rad (turning radius {:.3} m), camera tilt {}°",
                r.speed,
                r.max_steer,
                r.turning_radius(),
                r.camera_tilt_deg
            )
        })
        .collect();
    s.push_str(&parts.join("; "));
    s.push_str(".\n");
    s
}

const TABLE3_NOTES: &str = "
Both robots move (the shooter with held random actions, the passer with its scripted pass
behaviour) and both cameras render in the real noise mode (pixel noise, colour jitter, vibration,
ball eccentricity) on top of the task's feature noise. A model is specific to the robot that
identified it: its inputs are that robot's own motor commands. Compare each model's log det on
the other robot's data with the owner's own: the swap is worse when it is larger. The summed MSE
is dominated by the area channels, whose spread differs between the two robots' views, so it
compares data sets as much as models; the log det is the paper's measure. The lags are chosen
by the experiments' rule (`LagRule::Parsimonious`, see Table 1's notes); the paper found longer
lags in the real mode than in simulation (ball 4, other robot 5): compare our l column with
Table 1's.
";

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_settings_paragraph_reads_the_run_configuration() {
        use cvasoccer_core::rl::objects::ObjectBinsConfig;
        let mut run = RunConfig::default();
        let text = table2_settings(&run);
        assert!(text.contains("`action_repeat` = 3"), "{text}");
        assert!(
            text.contains("Sarsa(λ) (`sarsa` true") && text.contains("falling linearly to 0.01"),
            "{text}"
        );
        // Each kind's tuned resolution (TUNED_TILES), shooting then passing.
        let shooting = text.split("Passing quantisers").next().unwrap_or_default();
        let passing = text.split("Passing quantisers").nth(1).unwrap_or_default();
        assert!(
            text.contains("Shooting quantisers, per state kind: current tile coding"),
            "{text}"
        );
        for (part, kind, tiles) in [
            (shooting, "cva", 8),
            (shooting, "memory", 3),
            (shooting, "current_full", 4),
            (passing, "cva", 4),
            (passing, "window", 4),
        ] {
            assert!(
                part.contains(&format!(
                    "{kind} tile coding with a linear Q function (8 tilings of {tiles} tiles per \
                     dimension over the whole vector"
                )),
                "{kind}: {text}"
            );
        }
        assert!(
            text.contains(&format!("coasts for up to `coast_steps` = {}", run.learn.coast_steps))
        );
        assert!(text.contains("the policy at the end of the training"), "{text}");
        run.learn.max_state_dims = 2;
        run.learn.select_every = 250;
        run.learn.coast_steps = 0;
        run.learn.q.cut_traces = true;
        run.learn.q.sarsa = false;
        run.learn.q.alpha_end = None;
        run.learn.quantizer = QuantizerKind::Tiles(cvasoccer_core::rl::TileConfig {
            n_tilings: 4,
            ..Default::default()
        });
        let text = table2_settings(&run);
        assert!(text.contains("the leading 2 canonical states"), "{text}");
        assert!(
            text.contains("every `select_every` = 250 episodes from episode 1500 on and at the end, each scored on 100"),
            "{text}"
        );
        assert!(text.contains("lost at once (zeros, flag 0; the paper's reading)"), "{text}");
        assert!(text.contains("Watkins' Q(λ), which cuts") && !text.contains("falling"), "{text}");
        assert!(
            text.contains("Shooting quantiser: tile coding with a linear Q function (4 tilings")
        );
        run.learn.q.cut_traces = false;
        run.learn.quantizer =
            QuantizerKind::ObjectBins(ObjectBinsConfig { bins: vec![5, 1], dims: vec![1, 0] });
        let text = table2_settings(&run);
        assert!(text.contains("Peng's Q(λ), which keeps"), "{text}");
        assert!(text.contains("ball: 5 quantile bins on its leading state; goal: in view or not"));
    }
}

//! The whole reproduction in one call: every table and figure, `REPORT.md` with our figures
//! beside the paper's, `results.json` with every number of the report, the serialised settings,
//! CSV traces and PNG line plots (`files`), the Markdown (`markdown`), the settings (`config`).

mod config;
mod files;
mod markdown;

pub use config::*;
pub use files::*;
pub use markdown::*;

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
    Diagnostic, DiagnosticConfig, DiagnosticPoint, Object, Outcomes, QuantizerKind, RunConfig,
    StateKind, diagnose,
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
        assert!(text.contains("measure the frames the learner decides at (one in 3"), "{text}");
        assert!(text.contains("memory holds the last block seen at those frames"), "{text}");
        let mut every = run.clone();
        every.learn.estimator_frames = crate::EstimatorFrames::Every;
        assert!(table2_settings(&every).contains("memory measure every camera frame"));
        run.learn.max_state_dims = 2;
        run.learn.state_dims.ball = Some(1);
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
        assert!(
            text.contains("the leading 2 canonical states of each object's model (the ball 1)"),
            "{text}"
        );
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

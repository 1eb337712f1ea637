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
    Fig5, Fig5Config, ModelRow, PaperRow, Table1, Table1Config, Table2, Table2Cell, Table2Config,
    Table3, Table3Config, fig5, table1, table2, table3,
};
use super::{Object, Outcomes, QuantizerKind, RunConfig, StateKind};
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
    /// Table 3.
    pub table3: Table3Config,
    /// Fig. 5.
    pub fig5: Fig5Config,
}

impl Default for ReproduceConfig {
    fn default() -> Self {
        Self {
            seed: 1,
            table1: Table1Config::default(),
            table2: Table2Config::default(),
            table3: Table3Config::default(),
            fig5: Fig5Config::default(),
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
        self.table3.validate()?;
        self.fig5.validate()
    }

    /// The small version (`--quick`): fewer seeds, episodes and trials.
    #[must_use]
    pub fn quick() -> Self {
        let mut run = RunConfig::default();
        run.explore.episodes = 60;
        run.learn = run.learn.with_episodes(1000);
        run.learn.eval_trials = 120;
        let mut c = Self::default();
        c.table1.run = run.clone();
        c.table1.agents.episodes = 40;
        c.table2.run = run.clone();
        c.table2.seeds = 2;
        c.table3.run = run.clone();
        c.table3.episodes = 40;
        c.fig5.run = run;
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
        c.table1.run = run.clone();
        c.table1.agents.episodes = 15;
        c.table1.agents.steps = 100;
        c.table2.run = run.clone();
        c.table2.seeds = 1;
        c.table3.run = run.clone();
        c.table3.episodes = 15;
        c.table3.steps = 100;
        c.fig5.run = run;
        c.fig5.steps = 100;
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
    /// Table 3 and the model swap.
    pub table3: Table3,
    /// Fig. 5.
    pub fig5: Fig5,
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
    let t1 = table1(&config.table1, config.seed, cancel)?;
    seconds.insert("table1".to_owned(), t.elapsed().as_secs_f64());
    let t = Instant::now();
    let runs = (config.table2.seeds * config.table2.tasks.len() * StateKind::ALL.len()) as u64;
    let bar = progress.then(|| progress_bar(runs, "table 2 runs"));
    let t2 = table2(&config.table2, bar.as_ref(), cancel)?;
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    seconds.insert("table2".to_owned(), t.elapsed().as_secs_f64());
    let t = Instant::now();
    let t3 = table3(&config.table3, config.seed, cancel)?;
    seconds.insert("table3".to_owned(), t.elapsed().as_secs_f64());
    let t = Instant::now();
    let f5 = fig5(&config.fig5, config.seed, cancel)?;
    seconds.insert("fig5".to_owned(), t.elapsed().as_secs_f64());
    let report = Report {
        config: config.clone(),
        table1: t1,
        table2_summary: summarize_table2(&t2),
        table2: t2,
        table3: t3,
        fig5: f5,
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
    write_learning_curves(&report.table2, out)?;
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

/// Writes `learning_<task>.png`: mean success per block of training episodes, one line per state
/// kind.
pub fn write_learning_curves(t: &Table2, out: &Path) -> Result<()> {
    for task in TaskKind::ALL {
        let mut plot = LinePlot::new(480, 300)
            .title(format!("Learning: {}", task.name()))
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
            plot.write(&out.join(format!("learning_{}.png", task.name())))?;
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

/// The Markdown of Table 1.
#[must_use]
pub fn table1_markdown(t: &Table1) -> String {
    let mut s = model_table("Table 1: estimated dimensions (simulation)", &t.rows, &t.paper);
    if let (Some([lo, hi]), false) = (t.short_hold, t.short_hold_rows.is_empty()) {
        let title = format!(
            "The same, from explorations whose random actions are held {lo}–{hi} steps \
             (`table1.short_hold`)"
        );
        s.push('\n');
        s.push_str(&model_table(&title, &t.short_hold_rows, &t.paper));
    }
    s
}

/// The Markdown of Table 2.
#[must_use]
pub fn table2_markdown(t: &Table2) -> String {
    let mut s = String::from(
        "**Table 2: success rates (%) of the greedy policy, mean ± std over seeds**\n\n",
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
    s.push_str(&outcomes_markdown(t));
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
    let mut s =
        model_table("Table 3 (real noise mode), from the shooter", &t.shooter, &t.paper_shooter);
    s.push('\n');
    s.push_str(&model_table(
        "Table 3 (real noise mode), from the passer",
        &t.passer,
        &t.paper_passer,
    ));
    s.push_str("\n**Model swap: one-step prediction error of each robot's model on each robot's observations**\n\n");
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
    s.push_str(TABLE2_NOTES);
    s.push_str("\nLearning curves (success rate of the exploring policy per block of training episodes, mean over seeds): `learning_shoot.png`, `learning_pass.png`.\n\n");
    s.push_str("## Table 3\n\n");
    s.push_str(&table3_markdown(&r.table3));
    s.push_str(TABLE3_NOTES);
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
  units. The pixel column is the same residual in image units (areas in pixels²); it is not near
  the paper's values because the area channels, measured in pixels², carry errors of tens of
  pixels² and dominate the determinant.
- Collinear features. The ball's 4, the goal's 11 and the robot's 5 numbers are generated by 2–3
  degrees of freedom (the radius is sqrt(area/π); the goal's corners, centre and area all follow
  from the camera pose), so the standardised R̂ is nearly singular and its log det is strongly
  negative. We add 1 pixel of measurement noise to every feature (`TaskConfig::feature_noise`,
  areas by σ times the perimeter), as a real blob extractor has; it keeps R̂ well conditioned but
  does not remove the collinearity, so log|R̂| stays far below 0.
- Orders. With thousands of samples AIC's penalty 2λ(n) is small beside N·Δlog|R̂|, so the
  order grows until the linear model captures much of the camera's nonlinear projection: our
  models are larger than the paper's. The paper's lag rule (stop at the first lag with
  log|R̂| < 0) would stop at l = 1 for every object on our standardised scale.
- Lags. AIC alone (`LagRule::CommonSample`, which removes the paper's bias of comparing AIC
  over different sample counts) takes `max_lag` for every object: the column \"l at min AIC\".
  We searched lags up to 10 on one exploration log (the shooting task's, seed 7;
  `probe ident` with `MAXLAG`). Both objects gain most from l = 1 to l = 2: log|R̂| falls by
  0.97 for the ball and 1.37 for the goal. After that it falls by at most 0.19 per lag, and by
  0.005–0.013 per lag beyond l = 5. Over the 4888 (ball) and 12544 (goal) windows, even those
  small steps lower AIC by 33–171 per lag, so AIC takes l = 10 when it may. Counting the
  l(m+q)·n entries of the past-to-state map in λ would still pick l = 5 for both.
- So the experiments choose the lag with `LagRule::Parsimonious`: on the same common-sample
  table, the smallest lag whose log|R̂| (at the criterion's best order) is within
  `lag_tolerance` = 0.1 nats per output of the best lag's, that is, longer pasts would lower
  the geometric-mean one-step error variance per output by less than about 10 %. It takes
  l = 2 for every object of Table 1: the ball's lag as in the paper, the goal's 2 where the
  paper found 1, the robots' 2 where it found 3. At l = 1 the ball's best order is n = 4, the
  paper's; at l = 2 it is 6.
- Held actions and the goal's lag (the second table). The goal is still, so its image moves
  only with the observer's own actions. Our explorations hold each random action 2–8 steps
  (`explore.hold`, `agents.hold`). While an action is held, the goal's last image displacement
  predicts the next one, which a second lag lets a linear model use, and the rule takes
  l = 2. Per output, the second lag lowers the goal's log|R̂| by 0.05 nats when the action
  changes at every step, 0.07 with holds of 1–3 steps and 0.12 with 4 or 2–8 (the shooting
  log of seed 7; the rule's tolerance is 0.1). With 1–3 steps the goal takes the paper's
  l = 1 and the ball keeps l = 2, on each of seeds 1–6; the robots stay at l = 2 (the
  paper's 3), the move-to-the-ball robot better predicted than the random walk.
  Learning from 1–3 step explorations (λ = 0.9, seeds 1–10, current / CVA, %): shooting
  75.1 ± 8.2 / 80.0 ± 6.1, passing 50.4 ± 1.7 / 68.5 ± 1.5, against 78.8 ± 7.6 / 79.8 ± 7.1
  and 57.0 ± 3.6 / 71.2 ± 2.8 with the 2–8 step holds. The current features lose too,
  because their bins are fitted on the exploration data. The learner then held each action
  6 frames (`action_repeat`; 3 now); explorations holding every action exactly 6 steps gave
  passing 57.3 ± 1.9 / 71.0 ± 1.4 %, level with the 2–8 step holds, which the experiments keep.
- What the shorter past does to learning (with λ = 0.9; CVA states, %, mean ± std; the
  current features do not use the models and are unchanged):

  | task, seeds | l = 2 (the rule) | l = 5 (AIC) |
  |---|---|---|
  | shooting, 1–10 | 79.8 ± 7.1 | 78.8 ± 7.7 |
  | shooting, 11–20 | 72.4 ± 12.2 | 80.8 ± 5.0 |
  | shooting, 21–26 | 81.7 ± 4.9 | 82.3 ± 6.5 |
  | shooting, 27–40 | 76.2 ± 8.1 | 78.2 ± 7.9 |
  | passing, 1–10 | 71.2 ± 2.8 | 70.4 ± 3.0 |
  | passing, 11–20 | 71.5 ± 1.5 | 71.5 ± 2.9 |

  Passing learns as well with half the spread. Shooting is lower on seeds 11–20, where one
  seed (19) falls to 43 % (the others: 68–87 %); over seeds 1–40, 77.0 against 79.6 %. On
  seed 19 the l = 5 models give 74.6 % (the current features 72.6 %); with l = 2 the greedy
  policy never reaches the ball in 32 % of the episodes. The per-seed pairs go both ways: on
  seeds 21–40 the difference (l = 2 minus l = 5) is −1.7 ± 11.9 points, far inside the
  seed-to-seed spread (the current features on seeds 27–40: 79.4 ± 6.7 %).
- Compare the random-walk and move-to-the-ball rows for the paper's pattern (a purposeful robot
  is better predicted than a random one); where the numbers do not show it, it did not hold in
  our run.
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
    for (task, name) in [(TaskKind::Shoot, "Shooting"), (TaskKind::Pass, "Passing")] {
        let _ =
            write!(s, "{name} quantiser: {}. ", quantizer_words(l.quantizer.for_task(task), task));
    }
    let _ = write!(
        s,
        "CVA: the leading {} canonical states of each object's model plus a visibility flag; \
         baseline: the current ball features and the goal's centre and area (the other robot's \
         features when passing), with visibility flags. ",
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

const TABLE2_NOTES: &str = "
Where ours differs and why. The CVA states pass the paper's shooting and passing figures and
beat the current features on every seed of 1–20 when shooting and of 1–10 when passing: by
about 6 and 8 points, where the paper found 68 and 43. When shooting, the size of the gap
depends on the tiles' resolution (below): each state kind has its own best, and at those the
CVA states lead by about 2 points (with 3000 episodes and with 4500). The outcome table above
shows where the episodes are lost.

- Training length (the schedules of ε and α in proportion; current / CVA, %): shooting
  84.0 ± 4.5 / 91.0 ± 2.8 on seeds 1–10 and 85.6 ± 2.9 / 89.9 ± 2.9 on seeds 11–20 after
  4500 episodes (the default), 81.6 / 88.3 and 83.3 / 88.7 after 3000, 86.9 / 90.6 and
  86.0 / 89.8 after 6000; passing (seeds 1–10) 68.9 ± 1.7 / 76.5 ± 2.1 after 4500,
  66.7 / 75.4 after 3000, 70.2 / 78.2 after 6000. Longer training raises both kinds; at 6000
  the shooting gap narrows to about 4 points. 4500 keeps `reproduce` within 10 minutes here.
  With 4500 episodes the current features' best resolution (4 tiles) gives 88.5 / 88.3 on
  seeds 1–10 and 88.9 / 88.2 on seeds 11–20: each kind at its own best, 88.7 against 90.5 %
  over seeds 1–20.

- Shooting's quantiser and decision interval (λ = 1, l = 2, 3000 training episodes; current /
  CVA, %, mean over the seeds; 8 tilings over the whole vector and a decision every 3 frames
  unless said):

  | shooting quantiser | seeds 1–10 | seeds 11–20 |
  |---|---|---|
  | 3 tiles per dimension | 86.3 / 84.0 | |
  | 4 tiles | 86.9 / 81.8 | 85.9 / 86.8 |
  | 5 tiles | 83.0 / 86.9 | 85.2 / 86.3 |
  | 6 tiles (the default) | 81.6 / 88.3 | 83.3 / 88.7 |
  | 7 tiles | 81.6 / 85.4 | |
  | 8 tiles | 77.7 / 85.7 | |
  | 16 tilings of 6 tiles | 81.8 / 86.0 | |
  | 6 tiles, a decision every 2 frames | 82.5 / 88.6 | |
  | 6 tiles, every 4 frames, 4500 episodes | 84.4 / 88.0 | |
  | 8 tiles, every 4 frames | 78.8 / 84.8 | |
  | 8 tiles, every 6 frames | 75.8 / 80.4 | |
  | per-object bins, every 6 frames (the earlier default) | 80.1 / 82.3 | 77.8 / 81.1 |
  | the same bins, every 3 frames | 74.8 / 83.0 | |
  | the same with 7 bins, every 6 frames | 80.4 / 82.8 | |
  | 5 bins on each of the ball's 2 leading states, every 6 frames | 82.0 / 82.7 | |
  | the same with 3 bins on the goal's leading state, every 6 frames | 81.5 / 83.7 | |
  | the same, every 4 frames | 81.8 / 81.0 | |
  | the earlier default, keeping the best of the policies checked every 250 episodes | 80.8 / 84.8 | |

  The earlier default: 5 quantile bins on the ball's leading state (its image x for the
  current features) plus \"out of view\", and whether the goal is in view.

  On seeds 21–40: 6 tiles 82.9 ± 3.8 / 87.3 ± 3.6 (the CVA states ahead on 16 of the 20),
  4 tiles 85.1 ± 4.5 / 87.1 ± 3.7 (14 of 20). Each row is one `table2 --config FILE` run; for
  4 tiles on seeds 11–20 the file is `{\"table2\": {\"tasks\": [\"Shoot\"], \"first_seed\": 11,
  \"run\": {\"learn\": {\"quantizer\": {\"ByTask\": {\"shoot\": {\"Tiles\": {\"tiles_per_dim\":
  4}}}}}}}}` (what it leaves out keeps its default).

  The bins see only the ball's leading state and whether the goal is in view; the tiles see
  every dimension of both objects. The current features learn best with coarse tiles (3–4 per
  dimension), the CVA states with finer ones (6); we did not test why (one guess: the CVA
  state's further dimensions carry the ball's motion, which only finer cells tell apart). A
  shared quantiser can therefore favour either kind: at 4 tiles the current features lead on
  seeds 1–10, and over the 40 seeds the two are level there (85.8 against 85.7 %). Each kind at its own best, over the 40 seeds: 85.8 %
  (4 tiles) against 87.9 % (6 tiles). The default takes the CVA states' best, since they are
  the method under study, and Table 2 compares both kinds on it, quantised the same way.
- Passing with a decision every 3 frames (the default): 66.7 ± 2.6 / 75.4 ± 2.2 on seeds
  1–10 and 66.1 ± 2.2 / 76.0 ± 1.9 on seeds 11–20, the CVA states ahead on every seed;
  against 65.8 / 73.9 every 4 frames and 65.3 / 73.0 every 6 (the earlier default).

The items below were measured with the earlier shooting quantiser (per-object bins), a
decision every 6 frames and 3000 training episodes.
- Full returns (λ = 1, the default) against λ = 0.9 (seeds 1–10 unless said, current / CVA,
  %): shooting 80.1 ± 7.5 / 82.3 ± 4.7 against 78.8 ± 7.6 / 79.8 ± 7.1; shooting seeds
  11–20 77.8 ± 9.1 / 81.1 ± 6.7 against 76.8 ± 3.6 / 72.4 ± 12.2 (seed 19 no longer falls
  to 43 %); passing 65.3 ± 2.4 / 73.0 ± 1.5 against 57.0 ± 3.6 / 71.2 ± 2.8 (seeds 11–20:
  65.2 ± 2.0 / 72.5 ± 1.8, against 56.7 / 71.5). Every cell gains; the current features gain
  most when passing. Shooting seeds 21–40 with λ = 1: 83.2 ± 7.0 / 80.8 ± 6.3, so over the
  40 seeds the two state kinds are level (81.1 / 81.3; λ = 0.9 gave the CVA states 77.0).
  With AIC's l = 5 models (λ = 1, shooting, seeds 1–10) the CVA states score 80.6 ± 5.2.
  This is what one expects on aliased states: a λ below 1 bootstraps on the values of cells
  that lump together situations with different futures, while the episode's full return does
  not. (With Q-learning, λ = 1 collapsed: below.)

The comparisons below were measured with λ = 0.9, the default before the item above, and
before the experiments' lag rule changed, with AIC's lag l = 5 (see Table 1's notes; the
current features' figures do not depend on the lag) unless they say otherwise.
- The learner: Sarsa(λ) (the default) against the paper's Q-learning (Peng's Q(λ), `sarsa`
  false; everything else the same, 4 CVA states per object), current / CVA (%):

  | task, seeds | Sarsa(λ) | Peng's Q(λ) |
  |---|---|---|
  | shooting, 1–10 | 78.8 / 78.8 | 75.4 / 75.5 |
  | shooting, 11–20 | 76.8 / 80.8 | 76.8 / 72.4 |
  | passing, 1–10 | 57.0 / 66.7 | 53.9 / 67.4 |
  | passing, 11–20 | 56.7 / 66.0 | 55.7 / 67.7 |

  On aliased states Q-learning's max bootstraps on values that no policy of those states
  attains; Sarsa learns the values of the policy it follows (Loch and Singh, ICML 1998).
  Shooting gains 5.8 points for the CVA states over seeds 1–20, and the seed spread narrows
  (std 5.0 against 9.1 on seeds 11–20). Monte Carlo targets (λ = 1,
  Q-learning) collapse: 53.1 / 23.0 % shooting, seeds 1–10. Keeping the best of the greedy
  policies checked every 300 episodes from episode 1500 (100 validation episodes each,
  `select_every`, Q-learning) gives 76.8 / 75.5 % shooting against 75.4 / 75.5 % for the final
  policy: the seeds that do badly do so at every check. Passing with Sarsa(λ) and 5000
  training episodes (seeds 1–10): 61.5 / 68.6 %; the baseline gains more than the CVA states.
- The CVA states per object (`max_state_dims`), passing with Sarsa(λ), CVA: 3 (the default)
  70.4 ± 3.0 % on seeds 1–10 and 71.5 ± 2.9 % on seeds 11–20; 4: 66.7 ± 2.4 and 66.0 ± 2.8 %.
  With Peng's Q(λ), 3 states had let one seed of 11–20 fall to 41 %. With these defaults,
  coasting adds little: the paper's restart (`coast_steps` 0) gives 69.2 and 70.1 % on the two
  seed sets, 1.3 points below coasting on average; with Peng's Q(λ) and 4 states it was 8
  points (below).
- Where the learned shooting policies lose against the scripted steering by the ball's
  current image x (90 % on the same starts). Greedy episodes over 500 starts (not Table 2's
  evaluation starts), seeds 1 and 2, split by outcome (%), current / CVA:

  | outcome | seed 1 | seed 2 | image-x steering |
  |---|---|---|---|
  | goal | 75.8 / 73.2 | 87.8 / 76.0 | 90.0 |
  | touched the ball, then time ran out | 9.4 / 14.8 | 1.4 / 12.0 | 1.0 |
  | touched the ball, then it left play | 13.8 / 9.2 | 7.4 / 8.6 | 8.8 |
  | never touched the ball | 1.0 / 2.8 | 3.4 / 3.4 | 0.2 |

  Both learners nearly always meet the ball. What the CVA states lose is stalls: the ball lies
  still within about 0.2 m of the goal line, the shooter faces away from it and keeps to an
  action that leaves the state unchanged. The shooting quantiser has few cells: 12 for the
  current features, 33 for the CVA states (the ball seen in 5 bins, predicted in 5, or out of
  view, times the goal seen, predicted or out of view). It lumps these states together with
  the approach. Finer cells do not help the CVA states: 4 × 4 bins on the two leading ball
  dimensions give 83.9 ± 6.3 / 80.9 ± 1.1 % (seeds 1–4).
- The learner is what stands between these few cells and the scripted 90 %, not missing
  information. Tabular Sarsa(λ) on hand-made states (seeds 1–3, 3000 episodes):
  - image x in 5 bins plus out of view, the cells the scripted policy uses: 73.3, 75.0 and
    90.7 %;
  - adding the sign of the ball's image velocity (21 cells): 68.7–81.7 %;
  - 8000 episodes on the 6 cells: 66.7 and 91.7 % (seeds 1–2);
  - λ 0.97: 60.0–71.3 %;
  - λ 1: 68.7–91.7 %.

  The low seeds settle on policies that are not the image steering. For example, one of them
  turns right for a ball left of centre. TD learning on aliased states has such fixed points,
  and no setting we tried avoids them on every seed.
- The λ = 0.9 policies (l = 2 models) were such fixed points, not unfinished learning nor a
  tuned schedule (shooting, seeds 1–10, current / CVA, %): 3000 more training episodes at
  the schedules' floor (ε 0.02, α 0.01) give 78.8 ± 7.6 / 79.8 ± 7.2, against 78.8 ± 7.6 /
  79.8 ± 7.1 after 3000, with nearly the same outcomes; the schedules stretched over 6000
  episodes give 78.5 ± 8.5 / 78.4 ± 9.8, and shrunk to half (ε over 1000 episodes, α over
  1500) 77.9 ± 5.3 / 77.9 ± 9.6.

The measurements below were taken with Peng's Q(λ), while building the tasks (shooting;
scripted policies over 100–200 episodes, learners over 3–6 seeds of 3000 episodes):
- The ball's velocity is not needed to shoot well in our task. Scripted policies: driving at
  the ball with its true position 92 %; steering by the ball's current image x alone (stop
  while it is out of view) 90–92 %; driving straight at once 56 %; random actions 10 %;
  standing still 0 %.
  Closed-loop steering on the image makes up for not knowing the velocity. In every kick variant
  we tried, steering at the ball's image stays within a few points of a launch timed from the
  true velocity: kicks from ahead, wider speed ranges, balls that stop on the path. The one
  exception is fast kicks (1.2–2 m/s, faster than the robot), where no scripted policy we tried
  passes 56 %.
- Learning confirms this. Tabular Q on the ball's image x in 5 bins scores 63–88 %. Adding the
  sign of its image velocity scores 56–82 %. In the two variants (speeds 0.3–1.5 m/s; fast
  kicks), the two score 36–42 vs 39–46 % and 61–67 vs 56–68 %. With ground-truth ball positions,
  which the learner also has out of view, velocity does help: 81 % against 56 %.
- What limits the learners is the quantisation. Shooting, seeds 1–3, current / CVA (%), with
  the default learner before coasting:

  | quantiser | current | CVA |
  |---|---|---|
  | per-dimension quantile bins, 3 per dimension (the baseline scheme) | 61.6 | 52.0 |
  | k-means, 200 codewords over the whole vector | 54.2 | 58.7 |
  | tile coding (8 tilings of 8 tiles per dimension) with linear Q | 70.7 | 70.8 |
  | per-object bins: 5 on the leading ball state (the default) | 72.3 | 83.0 |

  The falling learning rate removed the collapse of single seeds (10–22 %) of the per-object
  bins once ε reaches its floor. More bins (8), a second ball dimension, or goal bins are no
  better. With k-means on the passing task the falling rate cost about 5 points (10 seeds,
  current / CVA: constant α 48.4 / 53.0 %, falling to 0.03 45.2 / 51.8 %, to 0.01
  43.7 / 46.9 %); one schedule serves both tasks.
- Learner changes, measured on 3 seeds with k-means:
  - Peng's instead of Watkins' Q(λ), λ 0.9 and 6-frame decisions lifted both kinds from 43–52 %
    to 56–70 %.
  - One decision per frame gives flat curves (15–30 %).
  - A discount closer to 1, or λ = 0, does worse.
  - A 5 % random action in the evaluation, 8-frame decisions, or holding an action until the
    discrete state changes are within the seed spread.
- Passing, 10 seeds, current / CVA, without coasting: k-means (200 codewords) 43.7 / 46.9 %;
  tile coding with linear Q 53.9 / 59.2 % (the default quantiser). Per-object bins do badly
  (1–53 % on single seeds; the receiver's position needs more than one dimension). Scripted
  passers score 43–45 %.
- Coasting is what the CVA states gain most from when passing: the receiver is often out of
  view while the passer turns to the ball. CVA, seeds 1–10, by `coast_steps`: 0 (the paper's
  restart) 59.2 %, 10: 60.5 %, 30: 63.3 %, 60: 67.4 %, 90: 67.8 %, 150: 63.3 %. On seeds 11–20
  (not used to choose): 60: 67.7 %, 90: 66.5 %, against 55.7 % for the current
  features. Part of the gain is memory alone: holding each object's last seen block for 90
  steps instead (`hold_steps`, no model) gives 63.1 % for the CVA states and 57.4 % for the
  current features. When shooting, coasting neither helps nor hurts: CVA 77.0 % (0),
  71.8 % (15), 75.5 % (60), 75.3 % (90), within the seed spread.
- Shooting on seeds 11–20 (not used to choose anything): current 76.8 ± 8.7 %, CVA
  72.4 ± 9.1 % (with Sarsa(λ): 76.8 ± 3.6 / 80.8 ± 5.0 %). The two kinds are level within the
  seed spread. The quantiser's bin count moves
  the comparison either way. On seeds 1–10, 4 bins give 67.8 / 76.8 % and 6 bins
  67.8 / 80.1 %. On seeds 11–20, 6 bins give 77.4 / 74.2 %. 4500 training episodes give
  72.6 / 76.0 % (seeds 1–10).
- Shooting variants where the ball's velocity might matter more (seeds 1–3, current / CVA):
  kicks at 1.2–1.6 m/s 34.2 / 34.8 %, at 1.5–2.0 m/s 18.7 / 21.4 %; kicks from ahead (the passer
  0.6–0.9 rad off the shooter's heading) 89.5 / 92.6 %, and at 1.0–1.4 m/s 76.0 / 75.6 %; half
  the kicks weak (the ball stops short of the path) 47.5 / 43.6 %, with 4 × 4 bins on two ball
  dimensions 42.4 / 51.1 %, with tile coding 41.9 / 43.5 %; decisions every 12 frames
  76.2 / 77.1 %. None opens a gap beyond the seed spread.
- Passing, other settings (seeds 1–4, current / CVA; the default gives 54.0 / 66.2 % there):
  5000 training episodes 57.8 / 70.0 %; 16 tilings 46.0 / 64.2 %; 6 tiles per dimension
  60.5 / 66.0 %. CVA with 2, 3 or 6 leading states per object instead of 4: 66.3, 71.4 and
  50.4 %. With 3, seeds 1–10 give 70.2 %, but seeds 11–20 give 67.6 ± 10.3 % (one seed fell to
  41 %) against 67.7 ± 1.4 % with 4, so 4 stayed the default for Q-learning (Sarsa(λ) takes 3,
  above).
";

const TABLE3_NOTES: &str = "
Both robots move (the shooter with held random actions, the passer with its scripted pass
behaviour) and both cameras render in the real noise mode (pixel noise, colour jitter, vibration,
ball eccentricity) on top of the 1-pixel feature noise. A model is specific to the robot that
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
        use crate::quantize::ObjectBinsConfig;
        let mut run = RunConfig::default();
        let text = table2_settings(&run);
        assert!(text.contains("`action_repeat` = 3"), "{text}");
        assert!(
            text.contains("Sarsa(λ) (`sarsa` true") && text.contains("falling linearly to 0.01"),
            "{text}"
        );
        assert!(text.contains(
            "Shooting quantiser: tile coding with a linear Q function (8 tilings of 6 tiles per \
             dimension over the whole vector"
        ));
        assert!(text.contains(
            "Passing quantiser: tile coding with a linear Q function (8 tilings of 8 tiles per \
             dimension over the whole vector"
        ));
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

//! Quick probes of the tasks and the learning pipeline, for tuning and diagnosis.
//!
//! ```text
//! cargo run --release -p cvasoccer-experiments --bin probe -- shoot 3000   # or pass; every state kind
//! cargo run --release -p cvasoccer-experiments --bin probe -- learn --task pass 3000
//! cargo run --release -p cvasoccer-experiments --bin probe -- ceiling      # scripted-policy ceilings
//! cargo run --release -p cvasoccer-experiments --bin probe -- ceiling2     # image steering vs launch timing
//! cargo run --release -p cvasoccer-experiments --bin probe -- oracle       # tabular Q on hand-made states
//! cargo run --release -p cvasoccer-experiments --bin probe -- table2 pass  # Table 2 for one task
//! cargo run --release -p cvasoccer-experiments --bin probe -- fails        # how greedy shooting episodes end
//! cargo run --release -p cvasoccer-experiments --bin probe -- ident        # identification variants
//! cargo run --release -p cvasoccer-experiments --bin probe -- rewrite DIR  # report from results.json
//! ```
//! Every setting is a flag (`probe help SUBCOMMAND` lists them); a flag left out keeps the
//! built-in default. `learn`, `table2` and `fails` take the learning flags (`--alpha`,
//! `--lambda`, `--sarsa false`, the quantiser: `--k`, `--bins`, `--kb`, `--object-bins`,
//! `--tiles`, ...) and, with `ceiling`, `ceiling2` and `oracle`, the shooting task's ranges
//! (`--kick-angle LO,HI`, `--kick-speed LO,HI`, ...). A bad value is refused with a message
//! naming the flag (exit code 2); a run that fails prints its error (exit code 1).

mod args;
mod ident;
mod learners;
mod policies;

use args::*;
use ident::*;
use learners::*;
use policies::*;

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use clap::{Args, Parser, Subcommand, ValueEnum};
use cvasoccer_core::order::{LagRule, SearchParams};
use cvasoccer_core::rl::objects::{ObjectBinsConfig, ObjectKMeansConfig};
use cvasoccer_core::rl::{BinConfig, KMeansConfig, TileConfig};
use cvasoccer_experiments::*;
use cvasoccer_sim::agents::*;
use cvasoccer_sim::error::{Error, Result};
use cvasoccer_sim::perception::SoccerConfig;
use cvasoccer_sim::robot::Action;
use cvasoccer_sim::task::*;

/// Probes of the tasks and the learning pipeline, for tuning and diagnosis.
#[derive(Debug, Parser)]
#[command(name = "probe")]
struct Cli {
    #[command(subcommand)]
    command: Probe,
}

#[derive(Debug, Subcommand)]
enum Probe {
    /// Explores, identifies and learns on one task with every state kind; prints the models, each
    /// state kind's success rate and learning curve.
    Learn {
        /// The task.
        #[arg(long, value_enum, default_value_t = TaskArg::Shoot)]
        task: TaskArg,
        #[command(flatten)]
        run: LearnRun,
    },
    /// `learn --task shoot`.
    Shoot(LearnRun),
    /// `learn --task pass`.
    Pass(LearnRun),
    /// Success counts of scripted policies on the shooting task (move-to-ball, random,
    /// forward, stop, the best wait-then-forward, image-x steering).
    Ceiling(CeilingArgs),
    /// Ceilings of launch-timing policies: image steering after a position-only or a
    /// velocity-aware launch.
    Ceiling2(CeilingArgs),
    /// Tabular Q on hand-made states (ground truth or chosen image features), to separate what
    /// the learner can do from what the state carries.
    Oracle(OracleArgs),
    /// Table 2 for one task over several seeds, with the learning flags.
    Table2(Table2Args),
    /// How greedy shooting episodes end (success, and the failures split by whether the shooter
    /// touched the ball), for the learned policies of both state kinds and the scripted image-x
    /// steering, on the same evaluation starts.
    Fails(FailsArgs),
    /// Identification on one shooting exploration log: the noise and criterion variants, or with
    /// `--max-lag` the best criterion at every lag up to it.
    Ident(IdentArgs),
    /// Rewrites the report files of a finished reproduction from its `results.json`.
    Rewrite {
        /// The reproduction's output directory.
        #[arg(default_value = "results", value_parser = directory)]
        dir: PathBuf,
    },
}

impl From<TaskArg> for TaskKind {
    fn from(t: TaskArg) -> Self {
        match t {
            TaskArg::Shoot => TaskKind::Shoot,
            TaskArg::Pass => TaskKind::Pass,
        }
    }
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    match run(cli.command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run(probe: Probe) -> Result<()> {
    match probe {
        Probe::Learn { task, run } => learn(task.into(), &run),
        Probe::Shoot(run) => learn(TaskKind::Shoot, &run),
        Probe::Pass(run) => learn(TaskKind::Pass, &run),
        Probe::Ceiling(a) => ceiling(&a),
        Probe::Ceiling2(a) => ceiling2(&a),
        Probe::Oracle(a) => oracle(&a),
        Probe::Table2(a) => table2_probe(&a),
        Probe::Fails(a) => fails(&a),
        Probe::Ident(a) => ident(&a),
        Probe::Rewrite { dir } => rewrite(&dir),
    }
}

fn io_err(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Io { path: path.display().to_string(), message: e.to_string() }
}

/// Rewrites the report files of a finished reproduction from its results.json.
fn rewrite(dir: &Path) -> Result<()> {
    let path = dir.join("results.json");
    let text = std::fs::read_to_string(&path).map_err(|e| io_err(&path, e))?;
    let report: cvasoccer_experiments::report::Report =
        serde_json::from_str(&text).map_err(|e| io_err(&path, e))?;
    cvasoccer_experiments::report::write_report(&report, dir)
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;
    use clap::error::ErrorKind;

    fn parse(args: &[&str]) -> std::result::Result<Probe, clap::Error> {
        Cli::try_parse_from(std::iter::once("probe").chain(args.iter().copied())).map(|c| c.command)
    }

    #[test]
    fn command_is_well_formed() {
        Cli::command().debug_assert();
    }

    #[test]
    fn learn_defaults_are_the_old_environment_defaults() {
        let Ok(Probe::Shoot(run)) = parse(&["shoot"]) else { panic!("shoot did not parse") };
        assert_eq!((run.episodes, run.eval, run.seed), (1000, 300, 1));
        assert_eq!(run.learning.quantizer.kind(), None);
        assert_eq!(run.task, TaskArgs::default());
        assert_eq!(run.search, SearchArgs::default());
        // No flag: the run's own learning and search settings, the shooting task's defaults.
        let mut l = LearnConfig::default();
        run.learning.apply(&mut l);
        assert_eq!(l, LearnConfig::default());
        assert_eq!(run.task.shooting(), TaskConfig::of(TaskKind::Shoot));
        let mut s = RunConfig::default().search;
        run.search.apply(&mut s);
        assert_eq!(s, RunConfig::default().search);
    }

    #[test]
    fn learn_flags_set_their_settings() {
        let Ok(Probe::Learn { task, run }) = parse(&[
            "learn",
            "--task",
            "pass",
            "3000",
            "--alpha",
            "0.2",
            "--alpha-end",
            "0",
            "--lambda",
            "0.5",
            "--sarsa",
            "false",
            "--repeat",
            "4",
            "--kb",
            "7",
            "--kg",
            "3",
            "--kick-speed",
            "1.5,2.5",
            "--max-lag",
            "4",
            "--aic-lag",
        ]) else {
            panic!("learn did not parse")
        };
        assert_eq!((task, run.episodes), (TaskArg::Pass, 3000));
        let mut l = LearnConfig::default();
        run.learning.apply(&mut l);
        assert_eq!((l.q.alpha, l.q.alpha_end, l.q.lambda), (0.2, None, 0.5));
        assert!(!l.q.sarsa);
        assert_eq!(l.action_repeat, 4);
        assert_eq!(
            l.quantizer,
            QuantizerKind::PerObject(ObjectKMeansConfig { k: vec![7, 3], max_iter: 50 })
        );
        assert_eq!(run.task.shooting().kick_speed, [1.5, 2.5]);
        let mut s = RunConfig::default().search;
        run.search.apply(&mut s);
        assert_eq!((s.max_lag, s.lag_rule), (4, LagRule::CommonSample));
        assert!(matches!(parse(&["pass", "20"]), Ok(Probe::Pass(LearnRun { episodes: 20, .. }))));
    }

    #[test]
    fn every_subcommand_parses_its_flags() {
        let Ok(Probe::Ceiling(c)) = parse(&["ceiling", "--n", "20", "--weak", "0.3"]) else {
            panic!("ceiling")
        };
        assert_eq!((c.n, c.task.weak), (20, Some(0.3)));
        let Ok(Probe::Ceiling2(c)) = parse(&["ceiling2", "--max-steps", "90"]) else {
            panic!("ceiling2")
        };
        assert_eq!((c.n, c.task.shooting().max_steps), (100, 90));
        let Ok(Probe::Oracle(o)) = parse(&["oracle"]) else { panic!("oracle") };
        assert_eq!(
            (o.state, o.episodes, o.repeat, o.bins, o.k, o.goal, o.seed),
            (OracleState::Gt, 3000, 6, 5, 0, false, 1)
        );
        let Ok(Probe::Oracle(o)) = parse(&[
            "oracle",
            "--state",
            "imgxv",
            "--goal",
            "--episodes",
            "50",
            "--cut-traces",
            "true",
        ]) else {
            panic!("oracle with flags")
        };
        assert_eq!(
            (o.state, o.goal, o.episodes, o.cut_traces),
            (OracleState::Imgxv, true, 50, Some(true))
        );
        let Ok(Probe::Table2(t)) = parse(&["table2"]) else { panic!("table2") };
        assert_eq!((t.task, t.seeds, t.first_seed, t.episodes), (TaskArg::Shoot, 10, 1, None));
        let Ok(Probe::Table2(t)) = parse(&[
            "table2",
            "pass",
            "--seeds",
            "3",
            "--first-seed",
            "101",
            "--bins",
            "4",
            "--lead",
            "2",
        ]) else {
            panic!("table2 with flags")
        };
        assert_eq!((t.task, t.seeds, t.first_seed), (TaskArg::Pass, 3, 101));
        assert_eq!(
            t.learning.quantizer.kind(),
            Some(QuantizerKind::Bins(BinConfig { bins_per_dim: 4, leading_dims: Some(2) }))
        );
        let Ok(Probe::Fails(f)) = parse(&[
            "fails",
            "--cells",
            "--trials",
            "50",
            "--object-bins",
            "3,2",
            "--object-dims",
            "2,1",
        ]) else {
            panic!("fails")
        };
        assert_eq!((f.seed, f.cells, f.trials), (1, true, Some(50)));
        assert_eq!(
            f.learning.quantizer.kind(),
            Some(QuantizerKind::ObjectBins(ObjectBinsConfig {
                bins: vec![3, 2],
                dims: vec![2, 1]
            }))
        );
        let Ok(Probe::Ident(i)) = parse(&["ident"]) else { panic!("ident") };
        assert_eq!((i.max_lag, i.seed), (None, 7));
        let Ok(Probe::Ident(i)) =
            parse(&["ident", "--max-lag", "10", "--explore-hold", "2,8", "--feature-noise", "0.5"])
        else {
            panic!("ident with flags")
        };
        assert_eq!(
            (i.max_lag, i.explore_hold, i.feature_noise),
            (Some(10), Some([2, 8]), Some(0.5))
        );
        let Ok(Probe::Rewrite { dir }) = parse(&["rewrite"]) else { panic!("rewrite") };
        assert_eq!(dir, PathBuf::from("results"));
        let Ok(Probe::Rewrite { dir }) = parse(&["rewrite", "out/run1"]) else {
            panic!("rewrite DIR")
        };
        assert_eq!(dir, PathBuf::from("out/run1"));
        let Ok(Probe::Learn { run, .. }) = parse(&["learn", "--tiles", "--n-tilings", "4"]) else {
            panic!("tiles")
        };
        assert_eq!(
            run.learning.quantizer.kind(),
            Some(QuantizerKind::Tiles(TileConfig { n_tilings: 4, ..TileConfig::default() }))
        );
    }

    /// The message of a refused command line, and that it is a usage error (exit code 2).
    fn refused(args: &[&str]) -> (ErrorKind, String) {
        let e = parse(args).err().unwrap_or_else(|| panic!("{args:?} was accepted"));
        assert!(e.use_stderr());
        assert_eq!(e.exit_code(), 2);
        (e.kind(), e.to_string())
    }

    #[test]
    fn bad_values_are_refused_naming_the_flag() {
        let (kind, msg) = refused(&["shoot", "--alpha", "fast"]);
        assert_eq!(kind, ErrorKind::ValueValidation);
        assert!(msg.contains("--alpha") && msg.contains("needs a finite number"), "{msg}");
        let (_, msg) = refused(&["shoot", "0"]);
        assert!(msg.contains("needs a positive integer"), "{msg}");
        let (_, msg) = refused(&["ceiling", "--kick-angle", "0.5"]);
        assert!(msg.contains("--kick-angle") && msg.contains("LO,HI"), "{msg}");
        let (_, msg) = refused(&["ceiling", "--kick-angle", "0.5,0.1"]);
        assert!(msg.contains("LO <= HI"), "{msg}");
        let (_, msg) = refused(&["oracle", "--state", "truth"]);
        assert!(msg.contains("truth") && msg.contains("gtpos"), "{msg}");
        let (_, msg) = refused(&["oracle", "--episodes", "5"]);
        assert!(msg.contains("--episodes"), "{msg}");
        let (_, msg) = refused(&["shoot", "--sarsa", "maybe"]);
        assert!(msg.contains("--sarsa"), "{msg}");
    }

    #[test]
    fn inconsistent_flags_are_refused() {
        // Two quantisers.
        assert_eq!(refused(&["shoot", "--k", "10", "--bins", "4"]).0, ErrorKind::ArgumentConflict);
        // A setting of a quantiser that was not chosen.
        assert_eq!(refused(&["shoot", "--lead", "2"]).0, ErrorKind::MissingRequiredArgument);
        assert_eq!(
            refused(&["fails", "--object-bins", "3,2"]).0,
            ErrorKind::MissingRequiredArgument
        );
        assert_eq!(refused(&["ident", "--aic-lag"]).0, ErrorKind::MissingRequiredArgument);
        // The old environment-variable spelling is no subcommand, and there is no default one.
        assert_eq!(refused(&["K=10"]).0, ErrorKind::InvalidSubcommand);
        assert_eq!(refused(&[]).0, ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand);
    }
}

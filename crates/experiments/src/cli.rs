//! The command line shared by the experiment binaries (`reproduce`, `table1`…`fig5`), parsed by
//! clap: `[--quick | --config FILE] [--out DIR] [--seeds N] [--threads N]`.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, Command, FromArgMatches};
use cvasoccer_sim::error::{Error, Result};

use crate::report::{ReproduceConfig, create_dir, remove_config, write_json};

/// Options shared by the experiment binaries.
#[derive(Debug, Clone, PartialEq, Eq, Args)]
pub struct CliArgs {
    /// The small configuration (about 30 s for `reproduce`).
    #[arg(long, conflicts_with_all = ["config", "protocol"])]
    pub quick: bool,
    /// The whole protocol: every state kind in both settings, the paper's recipe and Fig. 6
    /// over ten pairs of learners, on the report seeds (several times `reproduce`'s defaults).
    #[arg(long, conflicts_with = "config")]
    pub protocol: bool,
    /// Output directory.
    #[arg(long, value_name = "DIR", default_value = "results", value_parser = directory)]
    pub out: PathBuf,
    /// Number of learning seeds (Table 2).
    #[arg(long, value_name = "N", value_parser = positive)]
    pub seeds: Option<usize>,
    /// Size of the thread pool (default: all cores); results do not depend on it.
    #[arg(long, value_name = "N", value_parser = positive)]
    pub threads: Option<usize>,
    /// The settings as JSON: a run's `config.json`, or any part of one (what it leaves out takes
    /// the built-in default; a key that is not a setting is an error naming it).
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
}

fn positive(v: &str) -> std::result::Result<usize, String> {
    match v.parse::<usize>() {
        Ok(n) if n > 0 => Ok(n),
        _ => Err(format!("needs a positive integer, got {v:?}")),
    }
}

fn directory(v: &str) -> std::result::Result<PathBuf, String> {
    if v.is_empty() { Err("--out needs a directory".into()) } else { Ok(PathBuf::from(v)) }
}

fn command(name: &'static str, about: &'static str) -> Command {
    CliArgs::augment_args(Command::new(name)).about(about)
}

impl CliArgs {
    /// Parses the arguments after the program name.
    ///
    /// # Errors
    /// clap's message (the usage included) for a bad or unknown argument.
    pub fn parse(args: impl IntoIterator<Item = String>) -> std::result::Result<Self, String> {
        let argv = std::iter::once("experiment".to_owned()).chain(args);
        command("experiment", "")
            .try_get_matches_from(argv)
            .and_then(|m| CliArgs::from_arg_matches(&m))
            .map_err(|e| e.render().to_string())
    }

    /// The whole life of an experiment binary `name`: parses the process arguments (`--help`
    /// prints `about` and the options; a bad argument exits with code 2 and the usage),
    /// prepares the output directory and thread pool, runs `body`, and reports an error on
    /// stderr with exit code 1.
    pub fn run_main(
        name: &'static str,
        about: &'static str,
        body: impl FnOnce(&CliArgs) -> Result<()>,
    ) -> ExitCode {
        let args = match command(name, about)
            .try_get_matches()
            .and_then(|m| CliArgs::from_arg_matches(&m))
        {
            Ok(a) => a,
            Err(e) => {
                let code = if e.use_stderr() { 2 } else { 0 };
                let _ = e.print();
                return ExitCode::from(code);
            }
        };
        match args.prepare().and_then(|()| body(&args)) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::FAILURE
            }
        }
    }

    /// Sets up the rayon pool (if `--threads` was given) and creates the output directory.
    ///
    /// # Errors
    /// [`Error::InvalidConfig`] if the pool cannot be built, [`Error::Io`] if the directory
    /// cannot be created.
    pub fn prepare(&self) -> Result<()> {
        if let Some(n) = self.threads {
            rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build_global()
                .map_err(|e| Error::InvalidConfig { field: "--threads", reason: e.to_string() })?;
        }
        create_dir(&self.out)
    }

    /// The reproduction settings these options ask for: the `--config` file's, the small ones
    /// (`--quick`), the whole protocol (`--protocol`) or the defaults, with `--seeds` applied
    /// (to every Table 2).
    ///
    /// # Errors
    /// [`Error::Io`] if the file cannot be read or is not a valid configuration (the message
    /// says where), [`Error::InvalidConfig`] naming a key that is not a setting. The values
    /// are checked when the experiment runs.
    pub fn config(&self) -> Result<ReproduceConfig> {
        let mut c = match (&self.config, self.quick, self.protocol) {
            (Some(path), _, _) => ReproduceConfig::from_json_file(path)?,
            (None, true, _) => ReproduceConfig::quick(),
            (None, false, true) => ReproduceConfig::protocol(),
            (None, false, false) => ReproduceConfig::default(),
        };
        if let Some(s) = self.seeds {
            c.table2.seeds = s;
            for t in [&mut c.anticipation, &mut c.paper].into_iter().flatten() {
                t.seeds = s;
            }
        }
        Ok(c)
    }

    /// [`CliArgs::config`], checked ([`ReproduceConfig::validate`]), before a run: removes the
    /// output directory's `config.json`, which [`CliArgs::finish`] writes again once every
    /// result is written. A directory holds a complete run exactly when it has a
    /// `config.json`, and `--config DIR/config.json` runs that experiment again.
    ///
    /// # Errors
    /// As [`CliArgs::config`], [`Error::InvalidConfig`] naming a bad value, and [`Error::Io`]
    /// if the old `config.json` cannot be removed.
    pub fn start(&self) -> Result<ReproduceConfig> {
        let config = self.config()?;
        config.validate()?;
        remove_config(&self.out)?;
        Ok(config)
    }

    /// Marks the run in the output directory complete: writes its `config.json`.
    ///
    /// # Errors
    /// [`Error::Io`] if the file cannot be written.
    pub fn finish(&self, config: &ReproduceConfig) -> Result<()> {
        write_json(&self.out.join("config.json"), config)
    }
}

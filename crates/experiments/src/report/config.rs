//! The settings of a reproduction: which tables and figures, their configs, and how a
//! partial JSON file is merged into them.

use super::*;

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
            diagnostic: DiagnosticConfig {
                kick_angles: crate::diagnostic::KICK_DIRECTIONS.to_vec(),
                ..DiagnosticConfig::default()
            },
            speed_curves: Some(SpeedCurvesConfig::default()),
            fig6: Fig6Config::default(),
        }
    }
}

/// Pairs of learners `make protocol` plays Fig. 6 with (report seeds 1–10): one pair's joint
/// success varies several-fold from seed to seed.
pub const PROTOCOL_FIG6_PAIRS: usize = 10;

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
    /// [`StateKind::ALL`] and the true-state reference ([`StateKind::Truth`]) in the default
    /// task and the anticipation setting, the paper's recipe ([`RunConfig::paper`]) with its
    /// two kinds, and Fig. 6 over [`PROTOCOL_FIG6_PAIRS`] pairs of learners, all on the report
    /// seeds.
    #[must_use]
    pub fn protocol() -> Self {
        let mut c = Self::default();
        c.table2.states = StateKind::WITH_TRUTH.to_vec();
        c.anticipation = Some(Table2Config {
            run: RunConfig::anticipation(),
            states: StateKind::WITH_TRUTH.to_vec(),
            ..Table2Config::default()
        });
        c.paper = Some(Table2Config { run: RunConfig::paper(), ..Table2Config::default() });
        c.fig6.seeds = PROTOCOL_FIG6_PAIRS;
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
        c.diagnostic.kick_angles = Vec::new();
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
        cvasoccer_sim::config::from_json_onto(&Self::default(), text).map_err(|e| match e.field {
            Some(key) if e.unknown_key => Error::InvalidConfig {
                field: "--config",
                reason: format!("{key} is not a setting"),
            },
            _ => Error::Io {
                path: "config".to_owned(),
                message: format!("not a valid configuration: {}", e.message),
            },
        })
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
        c.table3.episodes = 30;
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

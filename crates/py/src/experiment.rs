//! The paper's experiments for Python: results come back as JSON (parsed by the package).

use cvasoccer_sim::experiment::{RunConfig, StateKind, run};
use pyo3::prelude::*;

use crate::errors::{cancellable, sim_err, value_err};
use crate::world::parse_kind;

fn parse_state(s: &str) -> PyResult<StateKind> {
    match s {
        "current" => Ok(StateKind::Current),
        "cva" => Ok(StateKind::Cva),
        _ => Err(value_err(format!("state must be 'current' or 'cva', got {s:?}"))),
    }
}

/// Default configuration of one learning run, as JSON.
#[pyfunction]
pub fn default_run_config() -> PyResult<String> {
    serde_json::to_string(&RunConfig::default()).map_err(|e| value_err(e.to_string()))
}

/// One learning run (explore, identify, learn, evaluate); returns the result as JSON.
/// Releases the GIL; Ctrl-C cancels it.
#[pyfunction]
#[pyo3(signature = (task, state, seed, config_json=None))]
pub fn run_experiment(
    py: Python<'_>,
    task: &str,
    state: &str,
    seed: u64,
    config_json: Option<&str>,
) -> PyResult<String> {
    let task = parse_kind(task)?;
    let state = parse_state(state)?;
    let config: RunConfig = match config_json {
        None => RunConfig::default(),
        Some(s) => serde_json::from_str(s)
            .map_err(|e| crate::errors::raise("ConfigError", format!("invalid config: {e}")))?,
    };
    cancellable(py, |cancel| {
        let result = run(&config, task, state, seed, Some(cancel)).map_err(sim_err)?;
        serde_json::to_string(&result).map_err(|e| value_err(e.to_string()))
    })
}

//! The paper's experiments for Python: results come back as JSON (parsed by the package).

use cvasoccer_sim::experiment::tables::{
    Fig5Config, Table1Config, Table2Config, Table3Config, fig5, table1, table2, table3,
};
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

/// The default settings of one of the paper's tables (`table1`, `table2`, `table3`, `fig5`).
#[pyfunction]
pub fn default_table_config(name: &str) -> PyResult<String> {
    let json = match name {
        "table1" => serde_json::to_string(&Table1Config::default()),
        "table2" => serde_json::to_string(&Table2Config::default()),
        "table3" => serde_json::to_string(&Table3Config::default()),
        "fig5" => serde_json::to_string(&Fig5Config::default()),
        _ => return Err(unknown_table(name)),
    };
    json.map_err(|e| value_err(e.to_string()))
}

fn unknown_table(name: &str) -> PyErr {
    value_err(format!("table must be 'table1', 'table2', 'table3' or 'fig5', got {name:?}"))
}

fn parse<T: serde::de::DeserializeOwned + Default>(json: Option<&str>) -> PyResult<T> {
    match json {
        None => Ok(T::default()),
        Some(s) => serde_json::from_str(s)
            .map_err(|e| crate::errors::raise("ConfigError", format!("invalid config: {e}"))),
    }
}

fn to_json<T: serde::Serialize>(r: cvasoccer_sim::Result<T>) -> PyResult<String> {
    serde_json::to_string(&r.map_err(sim_err)?).map_err(|e| value_err(e.to_string()))
}

/// Runs one of the paper's tables and returns its result as JSON (GIL released; Ctrl-C
/// cancels). `seed` is ignored by `table2`, whose config holds its seeds.
#[pyfunction]
#[pyo3(signature = (name, seed, config_json=None))]
pub fn run_table(
    py: Python<'_>,
    name: &str,
    seed: u64,
    config_json: Option<&str>,
) -> PyResult<String> {
    match name {
        "table1" => {
            let c: Table1Config = parse(config_json)?;
            cancellable(py, |cancel| to_json(table1(&c, seed, Some(cancel))))
        }
        "table2" => {
            let c: Table2Config = parse(config_json)?;
            cancellable(py, |cancel| to_json(table2(&c, None, Some(cancel))))
        }
        "table3" => {
            let c: Table3Config = parse(config_json)?;
            cancellable(py, |cancel| to_json(table3(&c, seed, Some(cancel))))
        }
        "fig5" => {
            let c: Fig5Config = parse(config_json)?;
            cancellable(py, |cancel| to_json(fig5(&c, seed, Some(cancel))))
        }
        _ => Err(unknown_table(name)),
    }
}

//! The paper's experiments for Python: results come back as JSON (parsed by the package).

use cvasoccer_experiments::report::ReproduceConfig;
use cvasoccer_experiments::tables::{
    Fig5Config, Fig6Config, SpeedCurvesConfig, Table1Config, Table2Config, Table3Config, fig5,
    fig6, speed_curves, table1, table2, table3,
};
use cvasoccer_experiments::{
    DiagnosticConfig, Object, RunConfig, StateBuilder as SimStateBuilder, StateKind, diagnose, run,
};
use cvasoccer_sim::vision::{FEATURE_DIM, Features};
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;

use crate::errors::{
    cancellable, guard, internal_err, parse_config, shape_err, sim_err, to_json, value_err,
};
use crate::identify::Model;
use crate::world::parse_kind;

fn parse_state(s: &str) -> PyResult<StateKind> {
    StateKind::from_name(s).ok_or_else(|| {
        let names: Vec<String> = StateKind::ALL.iter().map(|k| format!("'{}'", k.name())).collect();
        value_err(format!("state must be one of {}, got {s:?}", names.join(", ")))
    })
}

/// Default configuration of one learning run, as JSON.
#[pyfunction]
pub fn default_run_config() -> PyResult<String> {
    to_json(&RunConfig::default())
}

/// The run configuration `config_json` for `episodes` training episodes, its decay schedules
/// scaled in proportion (`LearnConfig::with_episodes`), as JSON.
#[pyfunction]
pub fn run_config_with_episodes(config_json: &str, episodes: usize) -> PyResult<String> {
    let mut config: RunConfig = parse_config(Some(config_json))?;
    config.learn = config.learn.with_episodes(episodes);
    to_json(&config)
}

/// The run configuration `config_json` with every field filled in, as JSON, after the checks a
/// run makes before it starts (`RunConfig::validate`): an unknown key or a value out of range is
/// a `ConfigError` naming it.
#[pyfunction]
pub fn check_run_config(config_json: &str) -> PyResult<String> {
    let config: RunConfig = parse_config(Some(config_json))?;
    config.validate().map_err(sim_err)?;
    to_json(&config)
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
    let config: RunConfig = parse_config(config_json)?;
    cancellable(py, |cancel| {
        let result = run(&config, task, state, seed, Some(cancel)).map_err(sim_err)?;
        to_json(&result)
    })
}

/// The default settings of one of the paper's tables (`table1`, `table2`, `table3`, `fig5`).
#[pyfunction]
pub fn default_table_config(name: &str) -> PyResult<String> {
    match name {
        "table1" => to_json(&Table1Config::default()),
        "table2" => to_json(&Table2Config::default()),
        "table3" => to_json(&Table3Config::default()),
        "fig5" => to_json(&Fig5Config::default()),
        "fig6" => to_json(&Fig6Config::default()),
        "diagnostic" => to_json(&DiagnosticConfig::default()),
        _ => Err(unknown_table(name)),
    }
}

fn unknown_table(name: &str) -> PyErr {
    value_err(format!(
        "table must be 'table1', 'table2', 'table3', 'fig5', 'fig6' or 'diagnostic', got {name:?}"
    ))
}

fn result_json<T: serde::Serialize>(r: cvasoccer_sim::Result<T>) -> PyResult<String> {
    to_json(&r.map_err(sim_err)?)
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
            let c: Table1Config = parse_config(config_json)?;
            cancellable(py, |cancel| result_json(table1(&c, seed, Some(cancel))))
        }
        "table2" => {
            let c: Table2Config = parse_config(config_json)?;
            cancellable(py, |cancel| result_json(table2(&c, None, Some(cancel))))
        }
        "table3" => {
            let c: Table3Config = parse_config(config_json)?;
            cancellable(py, |cancel| result_json(table3(&c, seed, Some(cancel))))
        }
        "fig5" => {
            let c: Fig5Config = parse_config(config_json)?;
            cancellable(py, |cancel| result_json(fig5(&c, seed, Some(cancel))))
        }
        "fig6" => {
            let c: Fig6Config = parse_config(config_json)?;
            cancellable(py, |cancel| result_json(fig6(&c, Some(cancel)).map(|(f, _frames)| f)))
        }
        "diagnostic" => {
            let c: DiagnosticConfig = parse_config(config_json)?;
            cancellable(py, |cancel| result_json(diagnose(&c, Some(cancel))))
        }
        _ => Err(unknown_table(name)),
    }
}

/// The default settings of the learners' speed curves, as JSON.
#[pyfunction]
pub fn default_speed_curves_config() -> PyResult<String> {
    to_json(&SpeedCurvesConfig::default())
}

/// The learners' speed curves (one shooting learner per state kind of `config_json`, scored at
/// every point of the diagnostic grid `grid_json`), as JSON (GIL released; Ctrl-C cancels).
#[pyfunction]
#[pyo3(signature = (config_json=None, grid_json=None))]
pub fn run_speed_curves(
    py: Python<'_>,
    config_json: Option<&str>,
    grid_json: Option<&str>,
) -> PyResult<String> {
    let c: SpeedCurvesConfig = parse_config(config_json)?;
    let g: DiagnosticConfig = parse_config(grid_json)?;
    cancellable(py, |cancel| result_json(speed_curves(&c, &g, Some(cancel))))
}

/// The settings of a reproduction (`reproduce --config FILE`) from the JSON file `path` (a run's
/// `config.json`, or any part of one), merged into the defaults key by key, as JSON.
#[pyfunction]
pub fn read_reproduce_config(path: std::path::PathBuf) -> PyResult<String> {
    guard(|| to_json(&ReproduceConfig::from_json_file(&path).map_err(sim_err)?))
}

fn parse_object(s: &str) -> PyResult<Object> {
    match s {
        "ball" => Ok(Object::Ball),
        "goal" => Ok(Object::Goal),
        "robot" => Ok(Object::Robot),
        _ => Err(value_err(format!("object must be 'ball', 'goal' or 'robot', got {s:?}"))),
    }
}

/// The learner's state vector online, as the experiments build it: per object its leading CVA
/// states (or its current features) and its visibility flag.
#[pyclass(module = "cvasoccer._cvasoccer")]
#[derive(Debug)]
pub struct StateBuilder {
    inner: SimStateBuilder,
}

#[pymethods]
impl StateBuilder {
    #[new]
    #[pyo3(signature = (state, objects, models, max_state_dims=None, coast_steps=0, hold_steps=0))]
    fn new(
        state: &str,
        objects: Vec<String>,
        models: Vec<PyRef<'_, Model>>,
        max_state_dims: Option<usize>,
        coast_steps: u32,
        hold_steps: u32,
    ) -> PyResult<Self> {
        let objects = objects.iter().map(|o| parse_object(o)).collect::<PyResult<Vec<_>>>()?;
        let dims = max_state_dims.unwrap_or(usize::MAX);
        if dims == 0 {
            return Err(value_err("max_state_dims must be >= 1 or None, got 0".into()));
        }
        let kind = parse_state(state)?;
        let inner = match kind {
            StateKind::Window => {
                return Err(value_err(
                    "the 'window' state needs each object's identified lag: run it through a \
                     run config (learn.state), not a StateBuilder"
                        .into(),
                ));
            }
            StateKind::Current | StateKind::CurrentFull | StateKind::Memory => {
                if !models.is_empty() {
                    return Err(value_err(format!("the {state:?} state takes no models")));
                }
                SimStateBuilder::without_models(kind, &objects, hold_steps).ok_or_else(|| {
                    internal_err(format!("no builder for the {state:?} state without models"))
                })?
            }
            StateKind::Cva => {
                if models.len() != objects.len() {
                    return Err(value_err(format!(
                        "give one model per object: {} objects, {} models",
                        objects.len(),
                        models.len()
                    )));
                }
                let given: Vec<_> =
                    objects.iter().copied().zip(models.iter().map(|m| m.model())).collect();
                SimStateBuilder::cva_with(&given, dims).map_err(sim_err)?
            }
        };
        Ok(Self { inner: inner.coasting(coast_steps).holding(hold_steps) })
    }

    /// The vector after observing `features` (the 23 image features), with `u` = (v, φ) the
    /// input that led to them.
    fn push<'py>(
        &mut self,
        py: Python<'py>,
        u: PyReadonlyArray1<'py, f64>,
        features: PyReadonlyArray1<'py, f32>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (u, f) = (u.as_array(), features.as_array());
        let u: [f64; 2] =
            u.iter().copied().collect::<Vec<_>>().try_into().map_err(|v: Vec<f64>| {
                shape_err(format!("u must have 2 values, got {}", v.len()))
            })?;
        let f: [f32; FEATURE_DIM] =
            f.iter().copied().collect::<Vec<_>>().try_into().map_err(|v: Vec<f32>| {
                shape_err(format!("features must have {FEATURE_DIM} values, got {}", v.len()))
            })?;
        let out = guard(|| {
            self.inner.push(&u, &Features::from_array(&f)).map(<[f64]>::to_vec).map_err(sim_err)
        })?;
        Ok(out.into_pyarray(py))
    }

    /// Forgets the past (start of an episode).
    fn reset(&mut self) {
        self.inner.reset();
    }

    /// Length of the vectors built.
    #[getter]
    fn dim(&self) -> usize {
        self.inner.dim()
    }

    /// (start, length) of each object's block: its states, then its flag.
    #[getter]
    fn blocks(&self) -> Vec<(usize, usize)> {
        self.inner.blocks()
    }
}

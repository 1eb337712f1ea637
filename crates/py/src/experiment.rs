//! The paper's experiments for Python: results come back as JSON (parsed by the package).

use cvasoccer_experiments::report::ReproduceConfig;
use cvasoccer_experiments::tables::{
    Fig5Config, Fig6Config, SpeedCurvesConfig, Table1Config, Table2Config, Table3Config, fig5,
    fig6, speed_curves, table1, table2, table3,
};
use cvasoccer_experiments::{
    DiagnosticConfig, ExplorationLog, ExploreConfig, LoggedStep, Object, ObjectModels, RunConfig,
    StateBuilder as SimStateBuilder, StateKind, diagnose, explore, explore_and_identify,
    identify_objects, run, run_builder,
};
use cvasoccer_sim::vision::{FEATURE_DIM, Features};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;

use crate::errors::{
    cancellable, config_err, detached, guard, internal_err, parse_config, parse_config_onto,
    shape_err, sim_err, to_json, value_err,
};
use crate::identify::Model;
use crate::world::{parse_kind, task_configs};

fn parse_state(s: &str) -> PyResult<StateKind> {
    StateKind::from_name(s).ok_or_else(|| {
        let names: Vec<String> =
            StateKind::WITH_TRUTH.iter().map(|k| format!("'{}'", k.name())).collect();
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

/// The `N` values of the vector `what` (a step's input u = (v, φ), its features), or a shape
/// error naming its length.
fn values<T: numpy::Element + Copy, const N: usize>(
    a: &PyReadonlyArray1<'_, T>,
    what: &str,
) -> PyResult<[T; N]> {
    a.as_array()
        .iter()
        .copied()
        .collect::<Vec<_>>()
        .try_into()
        .map_err(|v: Vec<T>| shape_err(format!("{what} must have {N} values, got {}", v.len())))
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
    #[pyo3(signature = (state, objects, models, max_state_dims=None, coast_steps=0, hold_steps=0, measure_every=1))]
    fn new(
        state: &str,
        objects: Vec<String>,
        models: Vec<PyRef<'_, Model>>,
        max_state_dims: Option<usize>,
        coast_steps: u32,
        hold_steps: u32,
        measure_every: u32,
    ) -> PyResult<Self> {
        if measure_every == 0 {
            return Err(value_err("measure_every must be >= 1, got 0".into()));
        }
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
            StateKind::Truth => {
                return Err(value_err(
                    "the 'truth' state is built from the world's true state, which image \
                     features do not carry: run it through a run config (learn.state), not a \
                     StateBuilder"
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
        let inner = inner.coasting(coast_steps).holding(hold_steps);
        let inner = if measure_every > 1 {
            guard(|| inner.measuring_at_decisions(measure_every).map_err(sim_err))?
        } else {
            inner
        };
        Ok(Self { inner })
    }

    /// A frame not measured (one between decisions, `u` the input that led to it): the CVA
    /// estimators make the time update alone, the flags stay, and a held block's steps out of
    /// view go on (nothing changes for the current features without a hold). Returns the
    /// vector after it.
    fn skip<'py>(
        &mut self,
        py: Python<'py>,
        u: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let u = values::<f64, 2>(&u, "u")?;
        let out = guard(|| {
            self.inner.skip(&u).map_err(sim_err)?;
            Ok(self.inner.last().to_vec())
        })?;
        Ok(out.into_pyarray(py))
    }

    /// Whether the next frame is to be measured although no decision falls on it (an
    /// estimator is starting); always false when every frame is measured.
    #[getter]
    fn starting(&self) -> bool {
        self.inner.starting()
    }

    /// The vector after observing `features` (the 23 image features), with `u` = (v, φ) the
    /// input that led to them.
    fn push<'py>(
        &mut self,
        py: Python<'py>,
        u: PyReadonlyArray1<'py, f64>,
        features: PyReadonlyArray1<'py, f32>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let u = values::<f64, 2>(&u, "u")?;
        let f = values::<f32, FEATURE_DIM>(&features, "features")?;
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

/// One logged episode as numpy arrays: u (T × 2, float64) and the features (T × 23, float32).
type EpisodeArrays<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f32>>);

fn log_arrays<'py>(py: Python<'py>, log: &ExplorationLog) -> PyResult<Vec<EpisodeArrays<'py>>> {
    log.episodes
        .iter()
        .map(|episode| {
            let t = episode.len();
            let u: Vec<f64> = episode.iter().flat_map(|s| s.u).collect();
            let f: Vec<f32> = episode.iter().flat_map(|s| s.features.as_array()).collect();
            let u = Array2::from_shape_vec((t, 2), u).map_err(|e| internal_err(e.to_string()))?;
            let f = Array2::from_shape_vec((t, FEATURE_DIM), f)
                .map_err(|e| internal_err(e.to_string()))?;
            Ok((u.into_pyarray(py), f.into_pyarray(py)))
        })
        .collect()
}

fn log_of(
    episodes: &[(PyReadonlyArray2<'_, f64>, PyReadonlyArray2<'_, f32>)],
) -> PyResult<ExplorationLog> {
    let mut log = ExplorationLog::default();
    for (i, (u, f)) in episodes.iter().enumerate() {
        let (u, f) = (u.as_array(), f.as_array());
        if u.ncols() != 2 || f.ncols() != FEATURE_DIM || u.nrows() != f.nrows() {
            return Err(shape_err(format!(
                "episode {i}: u must be T x 2 and features T x {FEATURE_DIM} with the same T, got \
                 {:?} and {:?}",
                u.shape(),
                f.shape()
            )));
        }
        let steps = u
            .rows()
            .into_iter()
            .zip(f.rows())
            .map(|(u, f)| {
                let mut a = [0.0_f32; FEATURE_DIM];
                a.iter_mut().zip(f.iter()).for_each(|(d, s)| *d = *s);
                LoggedStep { u: [u[0], u[1]], features: Features::from_array(&a), truth: None }
            })
            .collect();
        log.episodes.push(steps);
    }
    Ok(log)
}

fn object_models<'py>(
    py: Python<'py>,
    models: ObjectModels,
) -> PyResult<Vec<(&'static str, Py<Model>)>> {
    models.models.into_iter().map(|(o, id)| Ok((o.name(), Py::new(py, Model { id })?))).collect()
}

/// The Rust pipeline's exploration (`explore`): `episodes` episodes of `task` with random actions
/// held `hold` steps; episode `e` starts with seed `seed + e`. One (u, features) pair per episode.
#[pyfunction]
#[pyo3(signature = (task, episodes, hold, seed, world_config_json=None, task_config_json=None))]
pub fn explore_task<'py>(
    py: Python<'py>,
    task: &str,
    episodes: usize,
    hold: (u32, u32),
    seed: u64,
    world_config_json: Option<&str>,
    task_config_json: Option<&str>,
) -> PyResult<Vec<EpisodeArrays<'py>>> {
    let (soccer, task) = task_configs(task, world_config_json, task_config_json)?;
    let config = ExploreConfig { episodes, hold: [hold.0, hold.1] };
    let log = detached(py, || explore(&soccer, &task, &config, seed).map_err(sim_err))?;
    log_arrays(py, &log)
}

/// The Rust pipeline's identification (`identify_objects`): one model per object the learner of
/// `task` observes, from the in-view segments of `log`, with the search settings
/// `search_json` merged into the experiments' (`RunConfig.search`).
#[pyfunction]
#[pyo3(signature = (task, log, search_json=None))]
pub fn identify_log<'py>(
    py: Python<'py>,
    task: &str,
    log: Vec<(PyReadonlyArray2<'py, f64>, PyReadonlyArray2<'py, f32>)>,
    search_json: Option<&str>,
) -> PyResult<Vec<(&'static str, Py<Model>)>> {
    let kind = parse_kind(task)?;
    let defaults = RunConfig::default().search;
    let search = match search_json {
        Some(json) => parse_config_onto(&defaults, json)?,
        None => defaults,
    };
    let log = log_of(&log)?;
    let models = detached(py, || {
        identify_objects(&log, Object::observed_in(kind), &search).map_err(sim_err)
    })?;
    object_models(py, models)
}

/// What run `seed` of `task` under `config_json` explores and identifies before it learns
/// (`explore_and_identify`): its exploration log and its models; with `state`, also the state
/// vectors its learner of that kind builds from the log (`run_builder` replayed over it).
#[pyfunction]
#[pyo3(signature = (task, seed, config_json=None, state=None))]
#[allow(clippy::type_complexity)]
pub fn run_exploration<'py>(
    py: Python<'py>,
    task: &str,
    seed: u64,
    config_json: Option<&str>,
    state: Option<&str>,
) -> PyResult<(
    Vec<EpisodeArrays<'py>>,
    Vec<(&'static str, Py<Model>)>,
    Option<Bound<'py, PyArray2<f64>>>,
)> {
    let kind = parse_kind(task)?;
    let state = state.map(parse_state).transpose()?;
    let config: RunConfig = parse_config(config_json)?;
    config.validate().map_err(sim_err)?;
    let (log, models, rows) = detached(py, || {
        let (log, models) = explore_and_identify(&config, kind, seed).map_err(sim_err)?;
        let rows = match state {
            Some(state) => Some(
                run_builder(&config, kind, state, &models)
                    .and_then(|mut b| b.replay(&log))
                    .map_err(sim_err)?,
            ),
            None => None,
        };
        Ok((log, models, rows))
    })?;
    let rows = rows
        .map(|rows| {
            let dim = rows.first().map_or(0, Vec::len);
            let flat: Vec<f64> = rows.iter().flatten().copied().collect();
            Array2::from_shape_vec((rows.len(), dim), flat)
                .map(|a| a.into_pyarray(py))
                .map_err(|e| internal_err(e.to_string()))
        })
        .transpose()?;
    Ok((log_arrays(py, &log)?, object_models(py, models)?, rows))
}

/// `over_json` merged into `base_json` key by key, the merge every config of the package goes
/// through (an enum setting of another variant replaces the default whole; a variant may be spelt
/// in snake_case); a key of `over_json` that `base_json` lacks is a `ConfigError` naming its path.
#[pyfunction]
pub fn merge_config(base_json: &str, over_json: &str) -> PyResult<String> {
    let parse = |what: &str, text: &str| {
        serde_json::from_str::<serde_json::Value>(text)
            .map_err(|e| config_err(format!("invalid config: {what}: {e}"), None))
    };
    let mut base = parse("base", base_json)?;
    let over = parse("over", over_json)?;
    cvasoccer_sim::config::merge_json(&mut base, &over, "").map_err(|key| {
        config_err(format!("invalid config: unknown setting `{key}`"), Some(&key))
    })?;
    to_json(&base)
}

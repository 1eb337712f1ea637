//! Python bindings of cvasoccer: the `cvasoccer._cvasoccer` extension module.
//!
//! Bindings only: conversions (`convert`), the one error mapping (`errors`, onto the exception
//! classes of `cvasoccer.errors`), and thin classes over the core and the simulator. The Python
//! package `cvasoccer` wraps these with validation and documentation.

mod constants;
mod convert;
mod errors;
mod experiment;
mod identify;
mod task_batch;
mod world;

use pyo3::prelude::*;

#[pymodule]
fn _cvasoccer(m: &Bound<'_, PyModule>) -> PyResult<()> {
    errors::check_classes(m.py())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(constants::constants, m)?)?;
    m.add_function(wrap_pyfunction!(constants::exploration_seed, m)?)?;
    m.add_function(wrap_pyfunction!(identify::identify_segments, m)?)?;
    m.add_function(wrap_pyfunction!(identify::split_missing, m)?)?;
    m.add_class::<identify::Model>()?;
    m.add_class::<identify::Estimator>()?;
    m.add_function(wrap_pyfunction!(world::default_world_config, m)?)?;
    m.add_function(wrap_pyfunction!(world::default_task_config, m)?)?;
    m.add_class::<world::World>()?;
    m.add_class::<world::Snapshot>()?;
    m.add_class::<world::WorldBatch>()?;
    m.add_class::<world::TaskEnv>()?;
    m.add_class::<task_batch::TaskBatch>()?;
    m.add_function(wrap_pyfunction!(experiment::default_run_config, m)?)?;
    m.add_function(wrap_pyfunction!(experiment::run_experiment, m)?)?;
    m.add_function(wrap_pyfunction!(experiment::run_config_with_episodes, m)?)?;
    m.add_function(wrap_pyfunction!(experiment::check_run_config, m)?)?;
    m.add_function(wrap_pyfunction!(experiment::default_table_config, m)?)?;
    m.add_function(wrap_pyfunction!(experiment::run_table, m)?)?;
    m.add_function(wrap_pyfunction!(experiment::run_speed_curves, m)?)?;
    m.add_function(wrap_pyfunction!(experiment::default_speed_curves_config, m)?)?;
    m.add_function(wrap_pyfunction!(experiment::read_reproduce_config, m)?)?;
    m.add_function(wrap_pyfunction!(experiment::merge_config, m)?)?;
    m.add_function(wrap_pyfunction!(experiment::explore_task, m)?)?;
    m.add_function(wrap_pyfunction!(experiment::identify_log, m)?)?;
    m.add_function(wrap_pyfunction!(experiment::run_exploration, m)?)?;
    m.add_class::<experiment::StateBuilder>()?;
    Ok(())
}

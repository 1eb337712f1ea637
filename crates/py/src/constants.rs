//! The constants the Python package shares with the native side, read from their Rust
//! definitions so that the two cannot drift apart.

use cvasoccer_core::rl::{FLAG_LOST, FLAG_PREDICTED, FLAG_SEEN};
use cvasoccer_experiments::{MIN_SEGMENT, Object};
use cvasoccer_sim::robot::Action;
use cvasoccer_sim::task::TaskKind;
use cvasoccer_sim::vision::{BALL_DIM, FEATURE_NAMES, GOAL_DIM, ROBOT_DIM};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The shared constants: `actions` ((v, φ) of each action index), `feature_names`,
/// `object_slices` ((start, stop) of each object's features), `object_flags` (index of each
/// object's visibility flag), `objects` (the objects observed in each task), `flags` (the state
/// builder's visibility flag values) and `min_segment` (shortest in-view segment identified).
#[pyfunction]
pub fn constants(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let d = PyDict::new(py);
    let actions: Vec<(i64, i64)> =
        Action::ALL.iter().map(|a| a.input()).map(|[v, p]| (v as i64, p as i64)).collect();
    d.set_item("actions", actions)?;
    d.set_item("feature_names", FEATURE_NAMES.to_vec())?;
    let slices = PyDict::new(py);
    let flags_at = PyDict::new(py);
    let mut start = 0;
    let flags_start = BALL_DIM + GOAL_DIM + ROBOT_DIM;
    for (k, (object, dim)) in
        [(Object::Ball, BALL_DIM), (Object::Goal, GOAL_DIM), (Object::Robot, ROBOT_DIM)]
            .into_iter()
            .enumerate()
    {
        slices.set_item(object.name(), (start, start + dim))?;
        flags_at.set_item(object.name(), flags_start + k)?;
        start += dim;
    }
    d.set_item("object_slices", slices)?;
    d.set_item("object_flags", flags_at)?;
    let objects = PyDict::new(py);
    for (name, kind) in [("shoot", TaskKind::Shoot), ("pass", TaskKind::Pass)] {
        let names: Vec<&str> = Object::observed_in(kind).iter().map(|o| o.name()).collect();
        objects.set_item(name, names)?;
    }
    d.set_item("objects", objects)?;
    let flags = PyDict::new(py);
    flags.set_item("seen", FLAG_SEEN)?;
    flags.set_item("predicted", FLAG_PREDICTED)?;
    flags.set_item("lost", FLAG_LOST)?;
    d.set_item("flags", flags)?;
    d.set_item("min_segment", MIN_SEGMENT)?;
    d.set_item("error_classes", crate::errors::CLASS_NAMES.to_vec())?;
    Ok(d)
}

/// The seed of the first exploration episode of a run with seed `seed` (episode e explores
/// from this + e): each run's block of episodes lies apart from every other run's.
#[pyfunction]
pub fn exploration_seed(seed: u64) -> u64 {
    cvasoccer_experiments::exploration_seed(seed)
}

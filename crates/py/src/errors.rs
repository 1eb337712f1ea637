//! The one place where Rust errors become Python exceptions.
//!
//! The exception classes live in `cvasoccer.errors` (Python), so that shape and value errors can
//! inherit from both `CvaSoccerError` and `ValueError`. A Rust panic is caught here too and raised
//! as `cvasoccer.InternalError`; it never reaches Python as a `PanicException`.

use std::panic::{AssertUnwindSafe, catch_unwind};

use cvasoccer_core::Error as CoreError;
use cvasoccer_sim::Error as SimError;
use pyo3::prelude::*;
use pyo3::types::PyType;

/// Builds an exception of class `cvasoccer.errors.<name>` with `message`.
pub fn raise(name: &str, message: String) -> PyErr {
    Python::attach(|py| {
        let class = py
            .import("cvasoccer.errors")
            .and_then(|m| m.getattr(name))
            .and_then(|c| c.cast_into::<PyType>().map_err(PyErr::from));
        match class {
            Ok(class) => PyErr::from_type(class, message),
            Err(e) => e,
        }
    })
}

fn core_class(e: &CoreError) -> &'static str {
    match e {
        CoreError::LengthMismatch { .. }
        | CoreError::ChannelMismatch { .. }
        | CoreError::DimensionMismatch { .. }
        | CoreError::Empty(_) => "ShapeError",
        CoreError::NonFinite { .. } => "NonFiniteError",
        CoreError::TooFewSamples { .. } => "TooFewSamplesError",
        CoreError::Numerical(_) => "NumericalError",
        _ => "InvalidInputError",
    }
}

/// Converts a core error.
pub fn core_err(e: CoreError) -> PyErr {
    raise(core_class(&e), e.to_string())
}

/// Converts a simulator error.
pub fn sim_err(e: SimError) -> PyErr {
    match e {
        SimError::Core(inner) => core_err(inner),
        SimError::Identify { object, source } => {
            let e = core_err(source);
            Python::attach(|py| {
                let message = format!("identifying the {object}'s model: {}", e.value(py));
                PyErr::from_type(e.get_type(py), message)
            })
        }
        SimError::InvalidConfig { .. } => raise("ConfigError", e.to_string()),
        SimError::EpisodeOver => raise("InvalidInputError", e.to_string()),
        SimError::Cancelled => {
            Python::attach(|_| pyo3::exceptions::PyKeyboardInterrupt::new_err("cancelled"))
        }
        other => raise("CvaSoccerError", other.to_string()),
    }
}

/// Parses a JSON config: fields left out take the Rust defaults, a key that is not a setting is
/// a `ConfigError` naming it.
pub fn parse_config<T>(json: Option<&str>) -> PyResult<T>
where
    T: serde::de::DeserializeOwned + serde::Serialize + Default,
{
    match json {
        None => Ok(T::default()),
        Some(s) => cvasoccer_sim::config::from_json_checked(s)
            .map_err(|e| raise("ConfigError", format!("invalid config: {e}"))),
    }
}

/// Error for an array of the wrong shape or dtype, raised before any Rust call.
pub fn shape_err(message: String) -> PyErr {
    raise("ShapeError", message)
}

/// Error for an invalid argument value.
pub fn value_err(message: String) -> PyErr {
    raise("InvalidInputError", message)
}

fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".to_string()
    }
}

/// Runs `f` without the GIL and with panics caught: the wrapper for every long call.
pub fn detached<T: Send, F: FnOnce() -> PyResult<T> + Send>(py: Python<'_>, f: F) -> PyResult<T> {
    py.detach(|| guard(f))
}

/// Runs `f` with panics caught and converted to `cvasoccer.InternalError`.
pub fn guard<T, F: FnOnce() -> PyResult<T>>(f: F) -> PyResult<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(result) => result,
        Err(payload) => Err(raise(
            "InternalError",
            format!("internal error (please report): {}", panic_message(payload.as_ref())),
        )),
    }
}

/// Runs a long job `f` on a worker thread without the GIL, checking for Ctrl-C every 100 ms; on
/// an interrupt the job's cancel flag is raised, the job is awaited, and `KeyboardInterrupt`
/// propagates. Panics in the job become `cvasoccer.InternalError`.
pub fn cancellable<T, F>(py: Python<'_>, f: F) -> PyResult<T>
where
    T: Send,
    F: FnOnce(&std::sync::atomic::AtomicBool) -> PyResult<T> + Send,
{
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::mpsc;
    use std::time::Duration;

    let flag = AtomicBool::new(false);
    std::thread::scope(|scope| {
        let (tx, mut rx) = mpsc::channel();
        let flag_ref = &flag;
        scope.spawn(move || {
            let _ = tx.send(guard(|| f(flag_ref)));
        });
        loop {
            // The receiver travels into and out of the GIL-free section (it is Send, not Sync).
            let (received, back) =
                py.detach(move || (rx.recv_timeout(Duration::from_millis(100)), rx));
            rx = back;
            match received {
                Ok(result) => return result,
                Err(mpsc::RecvTimeoutError::Timeout) => {
                    if let Err(interrupt) = py.check_signals() {
                        flag.store(true, Ordering::Relaxed);
                        let _ = py.detach(move || rx.recv());
                        return Err(interrupt);
                    }
                }
                Err(mpsc::RecvTimeoutError::Disconnected) => {
                    return Err(raise(
                        "InternalError",
                        "the worker thread ended without a result".into(),
                    ));
                }
            }
        }
    })
}

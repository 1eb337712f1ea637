//! The one place where Rust errors become Python exceptions.
//!
//! The exception classes are declared once, in `cvasoccer.errors` (Python), so that shape and
//! value errors can inherit from both `CvaSoccerError` and `ValueError`; this module imports
//! them with `import_exception!`. [`check_classes`] resolves every one of them when the
//! extension module is imported, so raising one later cannot fail (the import machinery of
//! `import_exception!` would otherwise panic on a missing class).
//!
//! What happened decides the class: a bad argument value is `InvalidInputError` (its shape,
//! non-finite or too-short data the subclasses `ShapeError`, `NonFiniteError`,
//! `TooFewSamplesError`), a bad setting `ConfigError` (with the setting's name in `field` when
//! the Rust error names one), a file that cannot be read or written `FileError` (with its
//! `path`), a failed linear-algebra step `NumericalError`, a cancelled call `KeyboardInterrupt`.
//! A Rust panic is caught here too and raised as `cvasoccer.InternalError`; it never reaches
//! Python as a `PanicException`.

use std::panic::{AssertUnwindSafe, catch_unwind};

use cvasoccer_core::Error as CoreError;
use cvasoccer_sim::Error as SimError;
use pyo3::exceptions::{PyException, PyImportError, PyKeyboardInterrupt};
use pyo3::prelude::*;
use pyo3::types::PyType;

/// Declares the exception classes of `cvasoccer.errors` raised here, once: their handles
/// (`import_exception!`), their names, and their resolution at import.
macro_rules! exception_classes {
    ($($name:ident),* $(,)?) => {
        /// The classes of `cvasoccer.errors`.
        pub mod classes {
            $(pyo3::import_exception!(cvasoccer.errors, $name);)*
        }

        /// The names of [`classes`], as `cvasoccer.errors` spells them.
        pub const CLASS_NAMES: &[&str] = &[$(stringify!($name)),*];

        /// Resolves every class (they exist: [`check_classes`] looked), so later raises reuse them.
        fn resolve_classes(py: Python<'_>) {
            $(let _ = py.get_type::<classes::$name>();)*
        }
    };
}

exception_classes!(
    CvaSoccerError,
    InvalidInputError,
    ShapeError,
    NonFiniteError,
    TooFewSamplesError,
    ConfigError,
    FileError,
    NumericalError,
    InternalError,
);

use classes::*;

/// Checks that `cvasoccer.errors` defines every exception class raised here and resolves them
/// (an `ImportError` naming the missing one otherwise), at the extension's import.
pub fn check_classes(py: Python<'_>) -> PyResult<()> {
    let module = py.import("cvasoccer.errors")?;
    for name in CLASS_NAMES {
        let class = module.getattr(*name).map_err(|e| {
            PyImportError::new_err(format!("cvasoccer.errors has no exception class {name}: {e}"))
        })?;
        let is_exception = class
            .cast_into::<PyType>()
            .is_ok_and(|c| c.is_subclass_of::<PyException>().unwrap_or(false));
        if !is_exception {
            return Err(PyImportError::new_err(format!(
                "cvasoccer.errors.{name} is not an exception class"
            )));
        }
    }
    resolve_classes(py);
    Ok(())
}

/// Error for an invalid argument value.
pub fn value_err(message: String) -> PyErr {
    InvalidInputError::new_err(message)
}

/// Error for an array of the wrong shape or dtype, raised before any Rust call.
pub fn shape_err(message: String) -> PyErr {
    ShapeError::new_err(message)
}

/// Error for an invalid setting; `field` names it when known.
pub fn config_err(message: String, field: Option<&str>) -> PyErr {
    ConfigError::new_err((message, field.map(str::to_owned)))
}

/// Error for a file that cannot be read or written: `path` is the file.
pub fn file_err(message: String, path: &str) -> PyErr {
    FileError::new_err((message, path.to_owned()))
}

/// Error for a bug on the Rust side (a panic, a value that cannot be serialised).
pub fn internal_err(message: String) -> PyErr {
    InternalError::new_err(format!("internal error (please report): {message}"))
}

/// The class of a core error, with the message it is raised with.
fn from_core(e: &CoreError, message: String) -> PyErr {
    match e {
        CoreError::LengthMismatch { .. }
        | CoreError::ChannelMismatch { .. }
        | CoreError::DimensionMismatch { .. }
        | CoreError::Empty(_) => ShapeError::new_err(message),
        CoreError::NonFinite { .. } => NonFiniteError::new_err(message),
        CoreError::TooFewSamples { .. } => TooFewSamplesError::new_err(message),
        CoreError::Numerical(_) => NumericalError::new_err(message),
        CoreError::Cancelled => PyKeyboardInterrupt::new_err(message),
        _ => InvalidInputError::new_err(message),
    }
}

/// Converts a core error.
pub fn core_err(e: CoreError) -> PyErr {
    let message = e.to_string();
    from_core(&e, message)
}

/// Converts a simulator or experiment error.
pub fn sim_err(e: SimError) -> PyErr {
    let message = e.to_string();
    match &e {
        SimError::Core(inner) | SimError::Identify { source: inner, .. } => {
            from_core(inner, message)
        }
        SimError::InvalidConfig { field, .. } => config_err(message, Some(field)),
        SimError::EpisodeOver => InvalidInputError::new_err(message),
        SimError::Cancelled => PyKeyboardInterrupt::new_err(message),
        SimError::Io { path, .. } => file_err(message, path),
        SimError::Internal(_) => InternalError::new_err(message),
        _ => CvaSoccerError::new_err(message),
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
        Some(s) => parse_config_onto(&T::default(), s),
    }
}

/// Parses a JSON config merged into `base` key by key (the one merge of the package: Python
/// sends what the user gave): a nested setting left out keeps its value in `base`; a key that
/// is not a setting is a `ConfigError` whose `field` is its path.
pub fn parse_config_onto<T>(base: &T, json: &str) -> PyResult<T>
where
    T: serde::de::DeserializeOwned + serde::Serialize,
{
    cvasoccer_sim::config::from_json_onto(base, json)
        .map_err(|e| config_err(format!("invalid config: {}", e.message), e.field.as_deref()))
}

/// `value` as JSON; a failure is a bug (every result type serialises).
pub fn to_json<T: serde::Serialize>(value: &T) -> PyResult<String> {
    serde_json::to_string(value).map_err(|e| internal_err(format!("cannot serialise: {e}")))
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
        Err(payload) => Err(internal_err(panic_message(payload.as_ref()))),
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
                    return Err(internal_err("the worker thread ended without a result".into()));
                }
            }
        }
    })
}

//! Python bindings of cvasoccer (the `cvasoccer._cvasoccer` extension module).
use pyo3::prelude::*;

#[pymodule]
fn _cvasoccer(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}

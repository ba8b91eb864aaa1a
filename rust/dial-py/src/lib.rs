//! `dial_core`: the Python face of Dial's core. It converts numpy arrays and dicts into
//! owned core types, maps core errors to a small exception hierarchy, and releases the GIL
//! while the core works. No rendering logic lives here.
use pyo3::create_exception;
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;

mod benchmark;
mod convert;
mod scene;
mod session;
mod texture;

create_exception!(dial_core, DialError, PyRuntimeError, "Base class of Dial's errors.");
create_exception!(dial_core, InvalidSceneError, DialError, "The scene description is malformed (the message names the array or field).");
create_exception!(dial_core, InvalidSettingsError, DialError, "A render setting is out of range or unknown.");
create_exception!(dial_core, InternalError, DialError, "A bug inside Dial (a Rust panic), reported instead of aborting the host.");

pub(crate) fn to_py_err(e: dial::DialError) -> PyErr {
    match e {
        dial::DialError::InvalidScene(m) => InvalidSceneError::new_err(m),
        dial::DialError::InvalidSettings(m) => InvalidSettingsError::new_err(m),
        dial::DialError::Internal(m) => InternalError::new_err(m),
    }
}

/// Runs `f` with the GIL released, turning a panic into `InternalError`.
pub(crate) fn detached<T: Send>(py: Python<'_>, f: impl FnOnce() -> dial::error::Result<T> + Send) -> PyResult<T> {
    py.detach(|| std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)))
        .map_err(|p| {
            let msg = p
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| p.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "panic".into());
            InternalError::new_err(format!("Dial panicked: {msg}"))
        })?
        .map_err(to_py_err)
}

#[pymodule]
fn dial_core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("DialError", py.get_type::<DialError>())?;
    m.add("InvalidSceneError", py.get_type::<InvalidSceneError>())?;
    m.add("InvalidSettingsError", py.get_type::<InvalidSettingsError>())?;
    m.add("InternalError", py.get_type::<InternalError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<scene::Scene>()?;
    m.add_class::<session::Session>()?;
    m.add_function(wrap_pyfunction!(session::settings, m)?)?;
    m.add_function(wrap_pyfunction!(texture::sky_texture, m)?)?;
    // The scene's default κ above which a layer is specular (Scene(specular_threshold=None)).
    m.add("SPECULAR_THRESHOLD", dial::material::SPECULAR_THRESHOLD)?;
    #[cfg(feature = "testing")]
    m.add_function(wrap_pyfunction!(session::_panic_for_tests, m)?)?;
    m.add_function(wrap_pyfunction!(session::memory_estimate, m)?)?;
    m.add_function(wrap_pyfunction!(session::check_memory, m)?)?;
    m.add_function(wrap_pyfunction!(benchmark::bvh_stats, m)?)?;
    #[cfg(feature = "bench")]
    m.add_function(wrap_pyfunction!(benchmark::visibility_benchmark, m)?)?;
    Ok(())
}

//! `dial_core.Session`: starts the core's render thread, polls its image and stats, stops it.
use crate::scene::Scene;
use crate::{detached, to_py_err, InternalError};
use dial::{IntegratorKind, RenderSettings};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::time::Duration;

#[pyclass(module = "dial_core")]
pub struct Session {
    inner: dial::Session,
}

#[pymethods]
impl Session {
    #[new]
    #[pyo3(signature = (scene, width, height, integrator="path", seed=0, max_passes=64, time_limit=0.0, threads=0, max_bounces=12))]
    #[allow(clippy::too_many_arguments)]
    fn new(scene: &Scene, width: u32, height: u32, integrator: &str, seed: u64, max_passes: u32, time_limit: f64, threads: usize, max_bounces: u32) -> PyResult<Session> {
        let settings = RenderSettings {
            width,
            height,
            integrator: IntegratorKind::parse(integrator).map_err(to_py_err)?,
            seed,
            max_passes,
            time_limit,
            threads,
            max_bounces,
        };
        Ok(Session { inner: dial::Session::new(scene.inner.clone(), settings).map_err(to_py_err)? })
    }

    fn start(&mut self) -> PyResult<()> {
        self.inner.start().map_err(to_py_err)
    }

    fn stop(&self) {
        self.inner.stop();
    }

    /// Waits up to `timeout` seconds (None: until done) with the GIL released; True when finished.
    #[pyo3(signature = (timeout=None))]
    fn wait(&mut self, py: Python<'_>, timeout: Option<f64>) -> PyResult<bool> {
        let timeout = timeout.map(|t| Duration::from_secs_f64(t.max(0.0)));
        let inner = &mut self.inner;
        detached(py, move || inner.wait(timeout))
    }

    /// The current average of the passes: float32 (H, W, 4), top row first, linear RGB, alpha 1.
    fn image<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let s = self.inner.settings();
        let (h, w) = (s.height as usize, s.width as usize);
        let pixels = py.detach(|| self.inner.image_rgba());
        Ok(PyArray1::from_vec(py, pixels).reshape([h, w, 4])?.into_any())
    }

    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = self.inner.stats();
        let d = PyDict::new(py);
        d.set_item("passes", s.passes)?;
        d.set_item("seconds_per_pass", s.seconds_per_pass)?;
        d.set_item("rays_per_second", s.rays_per_second)?;
        d.set_item("elapsed", s.elapsed)?;
        d.set_item("running", s.running)?;
        d.set_item("error", s.error)?;
        d.set_item("rejected_samples", s.rejected_samples)?;
        Ok(d)
    }
}

/// Panics inside Rust (with the GIL released) so tests can check it surfaces as InternalError.
#[pyfunction]
pub fn _panic_for_tests(py: Python<'_>) -> PyResult<()> {
    detached(py, || -> dial::error::Result<()> { panic!("deliberate test panic") })?;
    Err(InternalError::new_err("unreachable"))
}

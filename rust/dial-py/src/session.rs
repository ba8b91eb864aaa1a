//! `dial_core.Session`: starts the core's render thread, polls its image and stats, stops it.
use crate::scene::Scene;
use crate::{detached, to_py_err};
use dial::integrator::ppgi::Technique;
use dial::settings::{Kind, Value};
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
    /// A session rendering `scene` at `width` × `height` with `integrator` ("auto", "dial" or "path";
    /// None: the core's default). Every other setting is a keyword argument named as in
    /// `dial_core.settings()`, which also gives its default (the core's) and its limits.
    #[new]
    #[pyo3(signature = (scene, width, height, integrator=None, **settings))]
    fn new(scene: &Scene, width: u32, height: u32, integrator: Option<&str>, settings: Option<&Bound<'_, PyDict>>) -> PyResult<Session> {
        let render = render_settings(width, height, integrator, settings)?;
        Ok(Session { inner: dial::Session::new(scene.inner.clone(), render).map_err(to_py_err)? })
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

    /// One technique's part of the image ("direct", "vpl", "specular", "caustic"), like
    /// image(); None unless the session was made with technique_passes=True.
    fn technique_image<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Option<Bound<'py, PyAny>>> {
        let technique = Technique::ALL
            .into_iter()
            .find(|t| t.name() == name)
            .ok_or_else(|| crate::InvalidSettingsError::new_err(format!("unknown technique '{name}' (direct, vpl, specular, caustic)")))?;
        let s = self.inner.settings();
        let (h, w) = (s.height as usize, s.width as usize);
        match py.detach(|| self.inner.technique_rgba(technique)) {
            Some(pixels) => Ok(Some(PyArray1::from_vec(py, pixels).reshape([h, w, 4])?.into_any())),
            None => Ok(None),
        }
    }

    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = self.inner.stats();
        let t = s.totals.ppgi;
        let passes = s.passes.max(1) as f64;
        let techniques = PyDict::new(py);
        techniques.set_item("eye_paths", t.eye_seconds)?;
        techniques.set_item("vpl", t.vpl_seconds)?;
        techniques.set_item("caustic", t.caustic_seconds)?;
        techniques.set_item("bias_compensation", t.compensation_seconds)?;
        set_technique_flags(&techniques, &t)?;
        let d = PyDict::new(py);
        d.set_item("techniques", techniques)?;
        d.set_item("vpls_stored_per_pass", t.vpls_stored as f64 / passes)?;
        d.set_item("vpls_kept_per_pass", t.vpls_kept as f64 / passes)?;
        d.set_item("photons_emitted", t.photons_emitted)?;
        d.set_item("photons_traced", t.photons_traced)?;
        d.set_item("photons_stored", t.photons_stored)?;
        d.set_item("gather_seconds", t.gather_seconds)?;
        let rays = PyDict::new(py);
        rays.set_item("eye", s.totals.rays.eye)?;
        rays.set_item("light_paths", s.totals.rays.light_paths)?;
        rays.set_item("visibility", s.totals.rays.visibility)?;
        rays.set_item("photon", s.totals.rays.photon)?;
        rays.set_item("compensation", s.totals.rays.compensation)?;
        d.set_item("rays", rays)?;
        d.set_item("passes", s.passes)?;
        d.set_item("seconds_per_pass", s.seconds_per_pass)?;
        d.set_item("rays_per_second", s.rays_per_second)?;
        d.set_item("elapsed", s.elapsed)?;
        d.set_item("running", s.running)?;
        d.set_item("error", s.error)?;
        d.set_item("rejected_samples", s.rejected_samples)?;
        d.set_item("noise", s.noise)?;
        // What `auto` chose for the scene, and why (None for another integrator or before it chose).
        let choice = s.choice.as_ref();
        d.set_item("auto_integrator", choice.map(|c| c.integrator.name()))?;
        d.set_item("auto_reason", choice.map(|c| c.reason.clone()))?;
        d.set_item("auto_indirect_share", choice.and_then(|c| c.indirect_share))?;
        Ok(d)
    }
}

/// Peak bytes of a render of this size besides the scene (`RenderSettings::memory_estimate_for`),
/// for a scene with caustics (specular layers) unless `caustics` is False; a Session refuses
/// one that exceeds the memory available.
#[pyfunction]
#[pyo3(signature = (width, height, integrator=None, technique_passes=None, caustics=true))]
pub fn memory_estimate(width: u32, height: u32, integrator: Option<&str>, technique_passes: Option<bool>, caustics: bool) -> PyResult<u64> {
    Ok(sized_settings(width, height, integrator, technique_passes)?.memory_estimate_for(caustics))
}

/// The core's settings for a render of this size (None: the core's defaults).
fn sized_settings(width: u32, height: u32, integrator: Option<&str>, technique_passes: Option<bool>) -> PyResult<RenderSettings> {
    let kind = integrator.map_or(Ok(IntegratorKind::default()), IntegratorKind::parse).map_err(to_py_err)?;
    let mut settings = RenderSettings::new(width, height, kind);
    settings.technique_passes = technique_passes.unwrap_or(settings.technique_passes);
    Ok(settings)
}

/// Refuses, before anything is allocated, a render of this size that would not fit in the memory
/// available: the core's buffers (`memory_estimate`) plus `host_bytes` the caller will allocate
/// for it (Blender's render result and its copies). Raises InvalidSettingsError with the size needed.
#[pyfunction]
#[pyo3(signature = (width, height, integrator=None, technique_passes=None, host_bytes=0))]
pub fn check_memory(width: u32, height: u32, integrator: Option<&str>, technique_passes: Option<bool>, host_bytes: u64) -> PyResult<()> {
    let settings = sized_settings(width, height, integrator, technique_passes)?;
    settings.validate().map_err(to_py_err)?;
    // Before the scene is known: the bound for a scene with caustics.
    dial::session::check_memory(&settings, true, host_bytes, dial::session::available_memory().map_err(to_py_err)?).map_err(to_py_err)
}

/// Which optional techniques ran at all ("model only what the scene requires").
fn set_technique_flags(d: &Bound<'_, PyDict>, t: &dial::integrator::ppgi::TechniqueStats) -> PyResult<()> {
    d.set_item("caustics_ran", t.caustics_ran)?;
    d.set_item("spectral_ran", t.spectral_ran)?;
    d.set_item("bias_compensation_ran", t.compensation_ran)?;
    Ok(())
}

/// Panics inside Rust (with the GIL released) so tests can check it surfaces as InternalError.
#[cfg(feature = "testing")]
#[pyfunction]
pub fn _panic_for_tests(py: Python<'_>) -> PyResult<()> {
    detached(py, || -> dial::error::Result<()> { panic!("deliberate test panic") })?;
    Err(crate::InternalError::new_err("unreachable"))
}

/// The core's settings of a `width` × `height` render with `integrator` (None: the core's
/// default) and the keyword `settings` applied by name (`dial_core.settings()`).
pub(crate) fn render_settings(
    width: u32,
    height: u32,
    integrator: Option<&str>,
    settings: Option<&Bound<'_, PyDict>>,
) -> PyResult<RenderSettings> {
    let kind = integrator.map_or(Ok(IntegratorKind::default()), IntegratorKind::parse).map_err(to_py_err)?;
    let mut render = RenderSettings::new(width, height, kind);
    for (key, value) in settings.into_iter().flat_map(|d| d.iter()) {
        let name: String = key.extract()?;
        if name == "_panic_at_pass" {
            set_panic_at_pass(&mut render, value.extract()?)?;
            continue;
        }
        let kind = dial::settings::table().into_iter().find(|s| s.name == name).map(|s| s.kind);
        let value = match kind {
            Some(Kind::Bool) => Value::Bool(value.extract()?),
            Some(Kind::Int) => Value::Int(value.extract()?),
            Some(Kind::Float) => Value::Float(value.extract()?),
            // An unknown name: `set` reports it, with the known ones.
            None => Value::Bool(false),
        };
        render.set(&name, value).map_err(to_py_err)?;
    }
    Ok(render)
}

/// The test hook `_panic_at_pass`: a worker panics at that pass (builds with the `testing` feature).
fn set_panic_at_pass(render: &mut RenderSettings, pass: Option<u32>) -> PyResult<()> {
    #[cfg(feature = "testing")]
    {
        render.panic_at_pass = pass;
        Ok(())
    }
    #[cfg(not(feature = "testing"))]
    {
        let _ = (render, pass);
        Err(crate::InvalidSettingsError::new_err("_panic_at_pass needs a build with the 'testing' feature"))
    }
}

/// The settings a session takes by keyword: a list of dicts with "name", "kind" ("bool",
/// "int", "float"), "default" (the core's), "min", "max" and "max_exclusive".
#[pyfunction]
pub fn settings<'py>(py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
    dial::settings::table()
        .into_iter()
        .map(|s| {
            let d = PyDict::new(py);
            d.set_item("name", s.name)?;
            match s.default {
                Value::Bool(b) => d.set_item("default", b)?,
                Value::Int(i) => d.set_item("default", i)?,
                Value::Float(f) => d.set_item("default", f)?,
            }
            let kind = match s.kind {
                Kind::Bool => "bool",
                Kind::Int => "int",
                Kind::Float => "float",
            };
            d.set_item("kind", kind)?;
            if s.kind == Kind::Int {
                d.set_item("min", s.min as u64)?;
                d.set_item("max", s.max as u64)?;
            } else {
                d.set_item("min", s.min)?;
                d.set_item("max", s.max)?;
            }
            d.set_item("max_exclusive", s.max_exclusive)?;
            Ok(d)
        })
        .collect()
}

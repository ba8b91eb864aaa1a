//! Benchmark entry points: the BVH's cost, and with the `bench` feature the visibility
//! benchmark of the benchmark crate (`dial_bench::visibility`); conversion only.
use crate::scene::Scene;
use pyo3::prelude::*;
use pyo3::types::PyDict;
#[cfg(feature = "bench")]
use {
    crate::{detached, to_py_err},
    dial::integrator::PassContext,
    dial_bench::visibility as core_benchmark,
};

/// The BVH of `scene`: build seconds, bytes of BVH and of triangles, triangle count (each
/// instance's counted); and of the instanced meshes: their bytes, the instances' (with their
/// BVH) and the two-level build's seconds.
#[pyfunction]
pub fn bvh_stats<'py>(py: Python<'py>, scene: &Scene) -> PyResult<Bound<'py, PyDict>> {
    let accel = &scene.inner.accel;
    let (bvh_bytes, triangle_bytes) = accel.bytes();
    let d = PyDict::new(py);
    d.set_item("build_seconds", accel.build_seconds())?;
    d.set_item("bvh_bytes", bvh_bytes)?;
    d.set_item("triangle_bytes", triangle_bytes)?;
    d.set_item("triangles", scene.inner.triangle_count())?;
    let instanced = scene.inner.instanced_accel();
    let (mesh_bytes, instance_bytes) = instanced.bytes();
    d.set_item("instances", instanced.instances().len())?;
    d.set_item("instanced_build_seconds", instanced.build_seconds())?;
    d.set_item("instanced_mesh_bytes", mesh_bytes)?;
    d.set_item("instance_bytes", instance_bytes)?;
    Ok(d)
}

/// Times one pass's VPL gathering against Dial's and obvhs' bare occlusion queries on the
/// same visibility segments; None for an empty scene.
#[cfg(feature = "bench")]
#[pyfunction]
#[pyo3(signature = (scene, width, height, pass_index=0, repeats=3, **settings))]
pub fn visibility_benchmark<'py>(
    py: Python<'py>,
    scene: &Scene,
    width: u32,
    height: u32,
    pass_index: u64,
    repeats: u32,
    settings: Option<&Bound<'_, PyDict>>,
) -> PyResult<Option<Bound<'py, PyDict>>> {
    // Any session setting by name (seed, threads, max_bounces, the dial integrator's), from the core's defaults.
    let render = crate::session::render_settings(width.max(1), height.max(1), Some("dial"), settings)?;
    render.dial.validate().map_err(to_py_err)?;
    let (dial, seed, max_bounces, threads) = (render.dial, render.seed, render.max_bounces, render.threads);
    if width == 0 || height == 0 || width > 1 << 14 || height > 1 << 14 {
        return Err(crate::InvalidSettingsError::new_err(format!("benchmark size {width}×{height} must be 1..16384 on each side")));
    }
    let ctx = PassContext { width, height, seed, pass: pass_index, max_bounces, sampling: render.sampling() };
    let inner = scene.inner.clone();
    let result = detached(py, move || core_benchmark::run_on_threads(&inner, &ctx, &dial, repeats, threads))?;
    let Some(b) = result else { return Ok(None) };
    let d = PyDict::new(py);
    d.set_item("eye_vertices", b.eye_vertices)?;
    d.set_item("vpls", b.vpls)?;
    d.set_item("gather_rays", b.gather_rays)?;
    d.set_item("gather_seconds", b.gather_seconds)?;
    d.set_item("connect_seconds", b.connect_seconds)?;
    d.set_item("visibility_stage_rays_per_second", b.visibility_stage_rays_per_second())?;
    d.set_item("segments", b.segments)?;
    d.set_item("dial_occlusion_seconds", b.dial_occlusion_seconds)?;
    d.set_item("obvhs_occlusion_seconds", b.obvhs_occlusion_seconds)?;
    d.set_item("packet_occlusion_seconds", b.packet_occlusion_seconds)?;
    d.set_item("packet_occlusion_rays_per_second", b.packet_occlusion_rays_per_second())?;
    d.set_item("gather_rays_per_second", b.gather_rays_per_second())?;
    d.set_item("dial_occlusion_rays_per_second", b.dial_occlusion_rays_per_second())?;
    d.set_item("obvhs_occlusion_rays_per_second", b.obvhs_occlusion_rays_per_second())?;
    d.set_item("occluded_share", b.occluded_share)?;
    d.set_item("disagreements", b.disagreements)?;
    Ok(Some(d))
}

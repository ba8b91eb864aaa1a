//! Direct light at eye vertices from both ends, combined by multiple importance sampling: the
//! pass's primary VPLs (the paper's samples of the emitters by area × power) and one direction
//! sampled from the vertex's diffuse layers, whose ray finds the emitters the BSDF favours.
//! Dial's, not the paper's: with VPLs alone, a glossy lobe (κ ≤ the specular threshold) or a
//! light that fills much of the sky (the world, a large area light) is lit by a few samples
//! that rarely fall where the BSDF peaks, so the image's error is a heavy tail: one world
//! direction in 16 landing in a glossy face's lobe lights that whole face (docs/benchmarks.md,
//! "Direct light by MIS").
//!
//! Weights: the power heuristic with counts, N primary VPLs a pass (its light paths) against
//! one BSDF sample: w_vpl = (N p_L)² / ((N p_L)² + p_B²) and w_bsdf = p_B² / ((N p_L)² + p_B²),
//! with p_L the solid-angle density at the vertex of a primary VPL's point or direction and p_B
//! the density of the diffuse layers' sample. Point and spot lights (primary VPLs stand for a
//! sphere light by its centre) and a sun of angle 0 keep weight 1, and the BSDF ray ignores
//! them. Only scenes with such extended lights (`Emitters::has_extended`) cast the BSDF rays.
use super::eye_paths::{self, EyeVertex, VertexShading};
use super::vpl::PrimaryVpl;
use crate::emitter::{EmissionPoint, Light, LightChoice};
use crate::integrator::emission::{self, PreviousVertex};
use crate::integrator::PassContext;
use crate::math::rng::Purpose;
use crate::math::sampling::power_heuristic;
use crate::math::Sampler;
use crate::scene::{Footprint, Scene};
use glam::Vec3;

/// Whether the pass combines its primary VPLs with BSDF samples.
pub fn applies(scene: &Scene) -> bool {
    scene.emitters.has_extended()
}

/// The MIS weight of a primary VPL's light at a vertex, for a pass of `paths` light paths.
pub fn primary_weight(shading: &VertexShading, primary: &PrimaryVpl, paths: u32) -> f32 {
    let x = shading.vertex.sp.p;
    let (wi, pdf_light) = match *primary {
        PrimaryVpl::Emitter(EmissionPoint::Surface { p, n, area_over_pdf, two_sided, .. }) => {
            let d = p - x;
            let dist2 = d.length_squared();
            let wi = d / dist2.sqrt();
            let cos_light = if two_sided { n.dot(wi).abs() } else { -n.dot(wi) };
            if !(cos_light > 0.0 && dist2 > 0.0 && area_over_pdf > 0.0) {
                return 1.0;
            }
            (wi, dist2 / (cos_light * area_over_pdf))
        }
        PrimaryVpl::Emitter(EmissionPoint::Directional { to_light, pdf, .. }) if pdf > 0.0 => (to_light, pdf),
        _ => return 1.0,
    };
    power_heuristic(paths as f32 * pdf_light, shading.diffuse_pdf(wi))
}

/// Each vertex's light found by its BSDF sample (in vertex order), MIS-weighted, and the rays cast.
pub fn bsdf_direct_all(scene: &Scene, vertices: &[EyeVertex], paths: u32, ctx: &PassContext) -> (Vec<Vec3>, u64) {
    eye_paths::per_vertex(vertices, ctx, Purpose::DirectBsdf, |v, s, rays| {
        bsdf_direct(scene, v, paths as f32, LightChoice::ByPower, s, rays)
    })
}

/// One direction from the vertex's diffuse layers, and the extended emitters its ray meets,
/// MIS-weighted against `light_share` light samples picked by `choice`: per-pixel light samples
/// (`AtPoint`, `sample_li`'s density) or the primary VPLs (`ByPower`). Sphere lights count only
/// for per-pixel light samples, which sample their surface (the primary VPLs stand for them by
/// their centre).
pub(super) fn bsdf_direct(scene: &Scene, v: &EyeVertex, light_share: f32, choice: LightChoice, s: &mut Sampler, rays: &mut u64) -> Vec3 {
    let sphere_lights = choice == LightChoice::AtPoint;
    let Some(sample) = v.sample_diffuse(scene, s) else { return Vec3::ZERO };
    if sample.delta {
        return Vec3::ZERO;
    }
    let (wi, beta) = (sample.wi, sample.beta);
    let prev = PreviousVertex { p: v.sp.p, n: v.sp.ns, pdf: sample.pdf, delta: false, light_share, choice };
    let ray = scene.spawn_ray(&v.sp, wi);
    *rays += 1;
    let hit = scene.intersect(&ray);
    let mut light = Vec3::ZERO;
    let t_surface = hit.as_ref().map_or(ray.tmax, |h| h.0.t);
    if let Some(lh) = scene.emitters.intersect_analytic(&ray, t_surface) {
        if sphere_lights || matches!(scene.emitters.lights[lh.light], Light::Area(_)) {
            let pdf_light = scene.emitters.pdf_li_analytic(&lh, v.sp.p, v.sp.ns, wi, choice);
            light += beta * lh.radiance * power_heuristic(prev.pdf, prev.light_share * pdf_light);
        }
    }
    match hit {
        Some((_, sp)) => {
            let material = scene.shading_material(&sp, Footprint::default());
            emission::add_surface(scene, Some(&prev), &sp, &material, beta, &mut light)
        }
        None => emission::add_escaped(scene, Some(&prev), wi, beta, &mut light),
    }
    light
}

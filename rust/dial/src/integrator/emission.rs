//! Emission an eye path finds by BSDF sampling, weighted by multiple importance sampling
//! (power heuristic) against the next-event estimate made at the vertex before; shared by
//! `path` and the paper's eye paths. The first vertex (no previous one) sees emission whole.
use crate::emitter::LightChoice;
use crate::material::Material;
use crate::math::sampling::power_heuristic;
use crate::ray::Ray;
use crate::scene::{Scene, SurfacePoint};
use glam::Vec3;

/// The scattering vertex a ray left by BSDF sampling.
pub struct PreviousVertex {
    /// World-space position.
    pub p: Vec3,
    /// The shading normal its light samples were taken with (`Emitters::sample_li`'s `n`).
    pub n: Vec3,
    /// Solid-angle pdf of the sampled direction.
    pub pdf: f32,
    pub delta: bool,
    /// Probability that the vertex made a next-event estimate for this light (1 for `path`;
    /// the specular layers' mass on the paper's eye paths, which gather diffuse light by VPLs).
    pub light_share: f32,
    /// How those light samples picked their light.
    pub choice: LightChoice,
}

/// The BSDF sample's MIS weight for light whose next-event pdf (solid angle) is `pdf_light`.
fn weight(prev: Option<&PreviousVertex>, pdf_light: f32) -> f32 {
    match prev {
        Some(p) if !p.delta => power_heuristic(p.pdf, p.light_share * pdf_light),
        _ => 1.0,
    }
}

/// Adds to `radiance` the light of analytic emitters (area lights, light spheres) that `ray`
/// crosses before `t_surface`, times `beta`. Only rays after a scattering vertex see them.
pub fn add_analytic(scene: &Scene, prev: Option<&PreviousVertex>, ray: &Ray, t_surface: f32, beta: Vec3, radiance: &mut Vec3) {
    let emitters = &scene.emitters;
    if let Some(p) = prev {
        if let Some(lh) = emitters.intersect_analytic(ray, t_surface) {
            *radiance += beta * lh.radiance * weight(prev, emitters.pdf_li_analytic(&lh, p.p, p.n, ray.dir.normalize(), p.choice));
        }
    }
}

/// Adds to `radiance` the light met by a ray leaving the scene along unit `dir` (world, sun), times `beta`.
pub fn add_escaped(scene: &Scene, prev: Option<&PreviousVertex>, dir: Vec3, beta: Vec3, radiance: &mut Vec3) {
    for (le, pdf) in scene.emitters.escaped(dir, prev.map(|p| (p.p, p.choice))) {
        *radiance += beta * le * weight(prev, pdf);
    }
}

/// Adds to `radiance` the emission of the surface hit at `sp` (of `material`), times `beta`.
pub fn add_surface(scene: &Scene, prev: Option<&PreviousVertex>, sp: &SurfacePoint, material: &Material, beta: Vec3, radiance: &mut Vec3) {
    if material.is_emissive() {
        let emitters = &scene.emitters;
        let w = match (prev, emitters.triangle_light(sp.prim)) {
            (Some(p), Some(light)) => weight(prev, emitters.pdf_li_triangle(light, p.p, p.n, sp.p, p.choice)),
            _ => 1.0,
        };
        *radiance += beta * material.emission * w;
    }
}

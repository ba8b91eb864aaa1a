//! Kollig and Keller's compensation of the clamped geometry term (the paper's Section 5.1,
//! Dial's `bias_compensation`): the light the clamp on G removed from VPL gathering, added back
//! by sampling the BSDF at each eye vertex where the surface it faces is closer than the bound.
use super::eye_paths::EyeVertex;
use super::vpl::{self, PreparedVpl, Vpls};
use crate::integrator::PassContext;
use crate::material::LayerFilter;
use crate::math::rng::Purpose;
use crate::math::{Frame, Sampler};
use crate::scene::Scene;
use crate::spectral;
use glam::Vec3;
use rayon::prelude::*;

/// Runs `f` for every vertex in parallel with a random stream keyed by its pixel, so the
/// result does not depend on threads; returns the values in vertex order and the rays.
fn per_vertex(
    vertices: &[EyeVertex],
    ctx: &PassContext,
    f: impl Fn(&EyeVertex, &mut Sampler, &mut u64) -> Vec3 + Sync,
) -> (Vec<Vec3>, u64) {
    let results: Vec<(Vec3, u64)> = vertices
        .par_iter()
        .map(|v| {
            let mut rays = 0;
            let mut s = Sampler::new(ctx.seed, ctx.pass, Purpose::Compensation, v.pixel as u64);
            (f(v, &mut s, &mut rays), rays)
        })
        .collect();
    let rays = results.iter().map(|r| r.1).sum();
    (results.into_iter().map(|r| r.0).collect(), rays)
}

fn gather(scene: &Scene, v: &EyeVertex, vpls: &Vpls, prepared: &[PreparedVpl], g_bound: f32, s: &mut Sampler, rays: &mut u64) -> Vec3 {
    let shading = v.shading(scene);
    let mut direct = Vec3::ZERO;
    for primary in &vpls.primaries {
        direct += vpl::illuminate_primary(scene, &shading, primary, s.next_2d(), rays);
    }
    let mut total = direct / vpls.paths.max(1) as f32;
    for surface in prepared {
        total += vpl::illuminate_surface(scene, &shading, surface, g_bound, rays);
    }
    total
}

/// Kollig and Keller's compensation of the clamped geometry term: a direction sampled from
/// the vertex's diffuse layers finds the surface y it faces; where G(x, y) exceeds the bound,
/// the fraction 1 - bound/G of the light y's diffuse layers reflect (what they gather from
/// the VPLs, compensated in turn) is what the clamp removed, and is added back. y's own
/// emission is not: primary VPLs are never clamped.
pub(super) fn compensate_all(scene: &Scene, vertices: &[EyeVertex], vpls: &Vpls, g_bound: f32, ctx: &PassContext) -> (Vec<Vec3>, u64) {
    let prepared = vpl::prepare(scene, vpls);
    per_vertex(vertices, ctx, |v, s, rays| compensate(scene, v, vpls, &prepared, g_bound, COMPENSATION_DEPTH, s, rays))
}

/// How many times the compensation recurses (each level corrects the clamp one bounce further).
const COMPENSATION_DEPTH: u32 = 3;

#[allow(clippy::too_many_arguments)]
fn compensate(
    scene: &Scene,
    v: &EyeVertex,
    vpls: &Vpls,
    prepared: &[PreparedVpl],
    g_bound: f32,
    depth: u32,
    s: &mut Sampler,
    rays: &mut u64,
) -> Vec3 {
    if depth == 0 || !g_bound.is_finite() {
        return Vec3::ZERO;
    }
    let material = spectral::at_wavelength(scene.material(&v.sp), &v.spectrum);
    let frame = Frame::from_normal(v.sp.ns);
    let wo = frame.to_local(v.wo);
    let mass = material.layer_mass(wo, LayerFilter::Diffuse);
    let (u_layer, u) = (s.next_f32(), s.next_2d());
    if mass <= 0.0 {
        return Vec3::ZERO;
    }
    let Some(bs) = material.sample_filtered(wo, u_layer * mass, u, LayerFilter::Diffuse) else { return Vec3::ZERO };
    let wi = frame.to_world(bs.wi);
    if (bs.wi.z > 0.0) != (wi.dot(v.sp.ng) > 0.0) {
        return Vec3::ZERO;
    }
    // Restricted to the diffuse layers, the weight carries their mass (material docs).
    let weight = v.throughput * bs.weight * mass;
    let ray = scene.spawn_ray(&v.sp, wi);
    *rays += 1;
    let Some((hit, sp)) = scene.intersect(&ray) else { return Vec3::ZERO };
    let sp = sp.facing(-wi, scene.material(&sp));
    let fraction = residual(g_bound, wi.dot(v.sp.ns).abs(), wi.dot(sp.ns).abs(), hit.t);
    if fraction <= 0.0 {
        return Vec3::ZERO;
    }
    // The light y's diffuse layers send back along -wi, gathered as at an eye vertex.
    let y = EyeVertex { pixel: v.pixel, sp, wo: -wi, throughput: Vec3::ONE, radius: v.radius, specular: v.specular, spectrum: v.spectrum };
    let leaving = gather(scene, &y, vpls, prepared, g_bound, s, rays) + compensate(scene, &y, vpls, prepared, g_bound, depth - 1, s, rays);
    weight * leaving * fraction
}

/// The part of a connection the clamp removed: 1 - bound/G where G exceeds the bound.
fn residual(g_bound: f32, cos_x: f32, cos_y: f32, distance: f32) -> f32 {
    let g = cos_x * cos_y / (distance * distance);
    if g > g_bound {
        1.0 - g_bound / g
    } else {
        0.0
    }
}

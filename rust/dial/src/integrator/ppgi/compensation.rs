//! Kollig and Keller's compensation of the clamped geometry term (the paper's Section 5.1,
//! Dial's `bias_compensation`): the light the clamp on G removed from VPL gathering, added back
//! by sampling the BSDF at each eye vertex where the surface it faces is closer than the bound.
use super::eye_paths::{self, EyeVertex};
use super::vpl::{self, PreparedVpl, Vpls};
use crate::integrator::PassContext;
use crate::math::rng::Purpose;
use crate::math::Sampler;
use crate::scene::{Footprint, Scene};
use glam::Vec3;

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
    eye_paths::per_vertex(vertices, ctx, Purpose::Compensation, |v, s, rays| {
        compensate(scene, v, vpls, &prepared, g_bound, COMPENSATION_DEPTH, s, rays)
    })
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
    let Some(sample) = v.sample_diffuse(scene, s) else { return Vec3::ZERO };
    let (wi, weight) = (sample.wi, sample.beta);
    let ray = scene.spawn_ray(&v.sp, wi);
    *rays += 1;
    let Some((hit, sp)) = scene.intersect(&ray) else { return Vec3::ZERO };
    let sp = sp.facing(-wi, scene.material(&sp));
    let fraction = residual(g_bound, wi.dot(v.sp.ns).abs(), wi.dot(sp.ns).abs(), hit.t);
    if fraction <= 0.0 {
        return Vec3::ZERO;
    }
    // The light y's diffuse layers send back along -wi, gathered as at an eye vertex.
    let y = EyeVertex {
        pixel: v.pixel,
        sp,
        wo: -wi,
        throughput: Vec3::ONE,
        radius: v.radius,
        specular: v.specular,
        spectrum: v.spectrum,
        footprint: Footprint::default(),
    };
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

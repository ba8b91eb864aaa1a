//! Direct light at eye vertices by next-event estimation, per pixel (`DialSettings::
//! next_event_direct`, Dial's default; not the paper's): one light sample (`Scene::sample_li`,
//! lights by power) and one direction from the vertex's diffuse layers, combined by multiple
//! importance sampling (power heuristic, one sample each), as `path` estimates direct light at
//! its first vertex. The primary VPLs then light no eye vertex directly; they still start the
//! light paths, light the surfaces bias compensation reaches, and shoot caustic photons.
//!
//! Why: the paper's primary VPLs are a handful of light samples a pass that every pixel shares,
//! so their error is a pattern across the image (soft shadows in bands, a glossy highlight lit
//! by one sample in sixteen) that averages away only over passes, and each costs every pixel a
//! visibility ray. A sample per pixel costs two rays, its error is independent from pixel to
//! pixel, and stratified passes spread each pixel's samples over its lights (docs/benchmarks.md,
//! "Direct light per pixel, and `auto`": faster on eight of nine sample scenes, slower on a room
//! lit mostly by its walls, where 16 shared samples give each pixel less variance than one). The VPLs keep what they are fast for: diffuse inter-reflection.
use super::direct_mis;
use super::eye_paths::{self, EyeVertex, VertexShading};
use crate::emitter::LightChoice;
use crate::integrator::PassContext;
use crate::math::rng::Purpose;
use crate::math::sampling::power_heuristic;
use crate::math::Sampler;
use crate::scene::Scene;
use glam::Vec3;

/// Each vertex's direct light (in vertex order) and the rays cast.
pub fn direct_all(scene: &Scene, vertices: &[EyeVertex], ctx: &PassContext) -> (Vec<Vec3>, u64) {
    // Only emitters of some area or solid angle can be found by a BSDF's ray.
    let bsdf_finds_lights = scene.emitters.has_extended() || scene.emitters.has_analytic_surfaces();
    eye_paths::per_vertex(vertices, ctx, Purpose::DirectBsdf, |v, s, rays| {
        let shading = v.shading(scene);
        let mut light = light_sample(scene, &shading, s, rays);
        if bsdf_finds_lights {
            light += direct_mis::bsdf_direct(scene, v, 1.0, LightChoice::AtPoint, s, rays);
        }
        light
    })
}

/// One light sample, MIS-weighted against the diffuse layers' sampling.
fn light_sample(scene: &Scene, shading: &VertexShading, s: &mut Sampler, rays: &mut u64) -> Vec3 {
    let u3 = s.next_3d();
    let (u_select, u) = (u3.x, glam::Vec2::new(u3.y, u3.z));
    let sp = &shading.vertex.sp;
    let Some(ls) = scene.sample_li(sp.p, sp.ns, u_select, u) else { return Vec3::ZERO };
    let Some((f, cos)) = shading.response_cos(ls.wi) else { return Vec3::ZERO };
    *rays += 1;
    let blocked = if ls.distant { scene.occluded_dir(sp, ls.wi) } else { scene.occluded(sp, ls.p, ls.n) };
    if blocked {
        return Vec3::ZERO;
    }
    let w = if ls.delta { 1.0 } else { power_heuristic(ls.pdf, shading.diffuse_pdf(ls.wi)) };
    f * cos.abs() * ls.li * (w / ls.pdf)
}

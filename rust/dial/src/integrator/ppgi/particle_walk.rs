//! The light particle's random walk, shared by the VPLs' light paths (Section 5.1) and the
//! caustic photons (Section 5.3): from an emitted ray, hit after hit, the outgoing direction
//! sampled adjointly among the layers a caller allows, ended by Russian roulette on the flux
//! relative to the start (from the second hit on) or after `max_bounces` hits.
//!
//! Adjoint sampling: the material's sampler is asked with the incoming light direction in the
//! `wo` slot, and the sample is weighted with the BSDF evaluated the right way round
//! (f(wo = outgoing, wi = incoming)·|cos| / pdf), so non-reciprocal lobes stay unbiased.
//!
//! Shading normals (smooth shading, normal maps) make transport non-symmetric (Veach 1997,
//! 5.3): a particle's flux is density per area of the real surface, so it arrives with the
//! geometric cosine, and the light the surface sends on is the shading normal's. A hit's flux
//! is scaled by |w_in·ns| / |w_in·ng| as it arrives (`shading_arrival`: what a VPL or a
//! photon deposit holds), and light leaving it by |w_out·ng| / |w_out·ns| (the departure's
//! cosine is to the geometric normal: `scatter_particle` here, the VPL's connections in
//! `vpl` and `gathering`). Together they are Veach's adjoint BSDF. Where ns = ng both are 1.
use crate::material::{LayerFilter, LayerKind, Material};
use crate::math::{max_component, Frame, Sampler};
use crate::ray::Ray;
use crate::scene::{Footprint, Scene, SurfacePoint};
use crate::spectral::{self, PathSpectrum};
use glam::{Vec2, Vec3};

/// A hit of the walk on a material with diffuse layers, where a VPL or a photon's deposit goes.
pub struct DiffuseHit<'a> {
    /// Hits so far, this one included (1: straight from the emitter).
    pub depth: u32,
    /// The hit point, facing the side the particle arrived on.
    pub sp: SurfacePoint,
    /// Unit direction the light arrived from (world space).
    pub w_in: Vec3,
    /// Flux arriving with the particle.
    pub flux: Vec3,
    pub spectrum: &'a PathSpectrum,
}

/// Walks a particle leaving along `ray` with `flux`, scattering through the layers of
/// `filter`, and calls `visit` at every hit whose material has a diffuse layer. Returns the
/// rays cast.
pub fn walk(
    scene: &Scene,
    mut ray: Ray,
    mut flux: Vec3,
    filter: LayerFilter,
    max_bounces: u32,
    s: &mut Sampler,
    mut visit: impl FnMut(DiffuseHit),
) -> u64 {
    let start = max_component(flux).max(1e-30);
    let mut spectrum = PathSpectrum::default();
    let mut rays = 0;
    for depth in 1..=max_bounces {
        rays += 1;
        let Some((_, sp)) = scene.intersect(&ray) else { break };
        let w_in = -ray.dir.normalize();
        let material = spectral::resolve(scene.shading_material(&sp, Footprint::default()), &mut spectrum, &mut flux, s.next_f32());
        let sp = sp.facing(w_in, &material);
        flux *= shading_arrival(&sp, w_in);
        // An arrival along the geometric surface: no light, or (in f32) an overflow.
        if !flux.is_finite() || flux.max_element() <= 0.0 {
            break;
        }
        if material.has_diffuse_layer() {
            visit(DiffuseHit { depth, sp, w_in, flux, spectrum: &spectrum });
        }
        if depth == max_bounces {
            break;
        }
        let Some((dir, weight, _)) = scatter_particle(&material, &sp, w_in, filter, s.next_f32(), s.next_2d()) else { break };
        flux *= weight;
        if depth >= 2 {
            // Relative to the start, so dim walks end early; a clear glass path keeps 0.95.
            let survive = (max_component(flux) / start).min(0.95);
            if s.next_f32() >= survive {
                break;
            }
            flux /= survive;
        }
        ray = scene.spawn_ray(&sp, dir);
    }
    rays
}

/// One step of a particle (light path or photon) at a surface: samples the outgoing
/// direction adjointly among the layers of `filter`; returns the world direction, the flux
/// weight and whether the layer was specular. `w_in` points where the light came from.
pub fn scatter_particle(
    material: &Material,
    sp: &SurfacePoint,
    w_in: Vec3,
    filter: LayerFilter,
    u_layer: f32,
    u: Vec2,
) -> Option<(Vec3, Vec3, bool)> {
    let frame = Frame::from_normal(sp.ns);
    let wi_local = frame.to_local(w_in);
    let bs = material.sample_filtered(wi_local, u_layer, u, filter)?;
    let out = frame.to_world(bs.wi);
    let transmits = (out.dot(sp.ng) > 0.0) != (w_in.dot(sp.ng) > 0.0);
    if transmits != (bs.kind == LayerKind::Transmit) || (bs.wi.z > 0.0) != (out.dot(sp.ng) > 0.0) {
        return None;
    }
    // The departure's cosine is to the geometric normal (module doc).
    let cos_out = out.dot(sp.ng).abs();
    let weight = if bs.delta {
        bs.weight * (cos_out / bs.wi.z.abs())
    } else {
        // The BSDF the right way round: light leaves towards `out`, arrived from `w_in`.
        material.eval_filtered(bs.wi, wi_local, filter) * cos_out / bs.pdf
    };
    let specular = bs.kappa > material.specular_threshold;
    (weight.is_finite() && weight.max_element() > 0.0).then_some((out, weight, specular))
}

/// |w_in·ns| / |w_in·ng|: what light arriving from `w_in` at `sp` is worth to the shading
/// normal's rendering equation, per unit of flux the geometric surface intercepts (module doc);
/// 0 for light arriving along the geometric surface.
#[inline]
pub fn shading_arrival(sp: &SurfacePoint, w_in: Vec3) -> f32 {
    let cos_g = w_in.dot(sp.ng).abs();
    if cos_g > 0.0 {
        w_in.dot(sp.ns).abs() / cos_g
    } else {
        0.0
    }
}

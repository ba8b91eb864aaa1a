//! `dial`: the paper's progressive renderer. One pass, in the order of its Figure 3:
//! 1. eye paths (Section 3.1): one per pixel, through specular layers to the first diffuse
//!    vertex; ES*L is added on the way (Technique::Direct);
//! 2. VPLs (Section 5.1): `vpl_paths` light paths, then stochastic culling against 256
//!    Halton-chosen eye vertices;
//! 3. gathering at every stored eye vertex from every VPL, one visibility ray each
//!    (EDL, EDD(S|D)*L: Technique::Vpl; at the end of specular eye paths, the specular
//!    gathering of Section 5.2: Technique::SpecularGathering), optionally with Kollig and
//!    Keller's compensation of the clamped geometry term;
//! 4. caustic histograms (Section 5.3): photons from the primary VPLs into bins at the eye
//!    vertices (EDS(S|D)*L: Technique::Caustic, or SpecularGathering behind specular eye
//!    paths). Skipped when the scene has no specular layer.
//!
//! Settings (`DialSettings`, defaults the paper's where it gives one): vpl_paths 16, photons
//! 100 000, κ threshold 0.2 (`material::SPECULAR_THRESHOLD`), clamp_distance 0.1 of the scene's
//! bounding radius (G ≤ 1/d² for reflected VPLs; the paper names no value: 0.1 halved the time
//! to relMSE 1e-2 against 0.02 on the Cornell box, docs/benchmarks.md), bias_compensation off, culling on (256 probes, acceptance floor 1/16),
//! projection_maps on, indirect_caustic_depth 0 (off; photons from surface VPLs of light
//! depth ≤ d when set), shadow_roulette 0.2 (Dial's, not the paper's: Russian roulette on the
//! visibility rays of connections worth less than 0.2 of a vertex's unoccluded light, except
//! those to point, spot, sun and world light; on the Cornell box at 128² it cut the time of
//! 64 passes from 2.00 to 0.89 s for relMSE 6.3e-3 -> 8.1e-3, bench/clamp_sweep.py).
use super::caustic_histogram::{self, CausticSettings};
use super::eye_paths::{self, EyeVertex};
use super::gathering::gather_all;
use super::vpl::{self, PreparedVpl, PrimaryVpl, Vpls};
use super::{PassContext, PassOutput, PassStats, Technique};
use crate::material::LayerFilter;
use crate::math::rng::Purpose;
use crate::math::{Frame, Sampler};
use crate::scene::Scene;
use crate::spectral;
use glam::Vec3;
use rayon::prelude::*;
use std::time::Instant;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DialSettings {
    pub vpl_paths: u32,
    pub photons: u32,
    /// Geometry-term clamp: G ≤ 1/(clamp_distance · scene radius)².
    pub clamp_distance: f32,
    pub bias_compensation: bool,
    pub culling: bool,
    pub culling_probes: u32,
    pub min_acceptance: f32,
    pub projection_maps: bool,
    /// Indirect caustics (EDS+D+L): photons also from the surface VPLs of light depth up to
    /// this; 0 turns them off (the paper's default: they add much variance for little light).
    pub indirect_caustic_depth: u32,
    /// Russian roulette on gathering's visibility rays below this share of a vertex's
    /// unoccluded light (see `shadow_roulette`); 0 casts every ray.
    pub shadow_roulette: f32,
}

impl Default for DialSettings {
    fn default() -> Self {
        DialSettings {
            vpl_paths: 16,
            photons: 100_000,
            clamp_distance: 0.1,
            bias_compensation: false,
            culling: true,
            culling_probes: 256,
            min_acceptance: 1.0 / 16.0,
            projection_maps: true,
            shadow_roulette: 0.2,
            indirect_caustic_depth: 0,
        }
    }
}

impl DialSettings {
    pub fn validate(&self) -> crate::error::Result<()> {
        let bad = |m: String| Err(crate::error::DialError::InvalidSettings(m));
        if self.vpl_paths > 1 << 20 || self.photons > 1 << 28 || self.culling_probes > 1 << 16 {
            return bad(format!(
                "VPL paths {}, photons {} or culling probes {} is absurdly large",
                self.vpl_paths, self.photons, self.culling_probes
            ));
        }
        if !(self.clamp_distance.is_finite() && self.clamp_distance >= 0.0) {
            return bad(format!("clamp distance {} must be ≥ 0", self.clamp_distance));
        }
        if !(self.shadow_roulette >= 0.0 && self.shadow_roulette < 1.0) {
            return bad(format!("shadow roulette share {} must be in [0, 1)", self.shadow_roulette));
        }
        if !(self.min_acceptance > 0.0 && self.min_acceptance <= 1.0) {
            return bad(format!("culling acceptance floor {} must be in (0, 1]", self.min_acceptance));
        }
        Ok(())
    }
}

pub fn render_pass(scene: &Scene, ctx: &PassContext, out: &mut PassOutput) -> PassStats {
    let settings = &ctx.dial;
    let mut stats = PassStats { spectral_ran: scene.has_dispersion, ..PassStats::default() };

    let start = Instant::now();
    let eye = eye_paths::trace(scene, ctx);
    stats.rays.eye += eye.rays;
    for (pixel, le) in eye.direct.iter().enumerate() {
        out.add(pixel, Technique::Direct, *le);
    }
    if let (Some(alpha), Some(out_alpha)) = (&eye.alpha, &mut out.alpha) {
        out_alpha.copy_from_slice(alpha);
    }
    stats.eye_seconds = start.elapsed().as_secs_f64();

    let start = Instant::now();
    let mut vpls = vpl::generate(scene, ctx.seed, ctx.pass, settings.vpl_paths, ctx.max_bounces);
    stats.rays.light_paths += vpls.rays;
    stats.vpls_stored = vpls.surface.len() as u64;
    if settings.culling {
        let probes = culling_probes(&eye.vertices, ctx, settings.culling_probes);
        stats.rays.light_paths += vpl::cull(scene, &mut vpls, &probes, settings.min_acceptance, ctx.seed, ctx.pass);
    }
    stats.vpls_kept = vpls.surface.len() as u64;
    let g_bound = vpl::geometry_bound(scene, settings.clamp_distance);
    let gather_start = Instant::now();
    let (gathered, rays) = gather_all(scene, &eye.vertices, &vpls, g_bound, ctx);
    stats.rays.visibility += rays;
    stats.gather_seconds = gather_start.elapsed().as_secs_f64();
    stats.vpl_seconds = start.elapsed().as_secs_f64();

    if settings.bias_compensation {
        let start = Instant::now();
        let (compensated, rays) = compensate_all(scene, &eye.vertices, &vpls, g_bound, ctx);
        for (v, c) in eye.vertices.iter().zip(&compensated) {
            out.add(v.pixel as usize, gathering_technique(v, Technique::Vpl), *c);
        }
        stats.rays.compensation += rays;
        stats.compensation_ran = true;
        stats.compensation_seconds = start.elapsed().as_secs_f64();
    }
    for (v, g) in eye.vertices.iter().zip(&gathered) {
        out.add(v.pixel as usize, gathering_technique(v, Technique::Vpl), *g);
    }

    let start = Instant::now();
    let sources = photon_sources(&vpls, settings.indirect_caustic_depth);
    if let Some(caustic) = caustics(scene, &eye.vertices, &sources, ctx, &mut stats) {
        for (v, c) in eye.vertices.iter().zip(&caustic) {
            out.add(v.pixel as usize, gathering_technique(v, Technique::Caustic), *c);
        }
    }
    stats.caustic_seconds = start.elapsed().as_secs_f64();
    stats
}

/// Light gathered at the end of a specular eye path belongs to specular gathering.
fn gathering_technique(v: &EyeVertex, technique: Technique) -> Technique {
    if v.specular {
        Technique::SpecularGathering
    } else {
        technique
    }
}

fn caustics(
    scene: &Scene,
    vertices: &[EyeVertex],
    primaries: &[PrimaryVpl],
    ctx: &PassContext,
    stats: &mut PassStats,
) -> Option<Vec<Vec3>> {
    // Model only what the scene requires: no specular layer, no caustic photon.
    if scene.specular_prims.is_empty() || ctx.dial.photons == 0 {
        return None;
    }
    let settings = CausticSettings { photons: ctx.dial.photons, projection_maps: ctx.dial.projection_maps, max_bounces: ctx.max_bounces };
    let (radiance, caustic) = caustic_histogram::gather(scene, vertices, primaries, &settings, ctx.seed, ctx.pass);
    stats.caustics_ran = true;
    stats.rays.photon += caustic.rays;
    stats.photons_emitted += caustic.photons_emitted;
    stats.photons_traced += caustic.photons_traced;
    stats.photons_stored += caustic.photons_deposited;
    Some(radiance)
}

/// The photons' emitters. The caustic histogram picks one of K sources uniformly and divides
/// by the photon count, so each source must carry K × its share of the pass: a primary's share
/// is 1/paths of its emission (each is a whole estimate of the emitters), a surface VPL's is
/// its flux (already divided by the paths).
fn photon_sources(vpls: &Vpls, indirect_depth: u32) -> Vec<PrimaryVpl> {
    if indirect_depth == 0 {
        return vpls.primaries.clone();
    }
    let reflected: Vec<_> = vpls.surface.iter().filter(|v| v.depth <= indirect_depth).collect();
    let k = (vpls.primaries.len() + reflected.len()) as f32;
    let per_primary = k / vpls.paths.max(1) as f32;
    vpls.primaries
        .iter()
        .map(|p| p.scaled(per_primary))
        .chain(reflected.into_iter().map(|v| PrimaryVpl::Reflected { vpl: *v, scale: k }))
        .collect()
}

/// The culling probes: eye vertices at pixels of a Halton sequence (bases 2, 3) over the
/// image plane, a new stretch of the sequence each pass.
pub(super) fn culling_probes(vertices: &[EyeVertex], ctx: &PassContext, count: u32) -> Vec<EyeVertex> {
    let mut by_pixel = vec![u32::MAX; (ctx.width * ctx.height) as usize];
    for (i, v) in vertices.iter().enumerate() {
        by_pixel[v.pixel as usize] = i as u32;
    }
    let first = 1 + ctx.pass as usize * count as usize;
    (first..first + count as usize)
        .filter_map(|i| {
            let x = (halton::number(2, i) * ctx.width as f64) as u32;
            let y = (halton::number(3, i) * ctx.height as f64) as u32;
            let v = by_pixel[(y.min(ctx.height - 1) * ctx.width + x.min(ctx.width - 1)) as usize];
            (v != u32::MAX).then(|| vertices[v as usize])
        })
        .collect()
}

/// Runs `f` for every vertex in parallel with a random stream keyed by (`stream`, pixel), so
/// the result does not depend on threads; returns the values in vertex order and the rays.
fn per_vertex(
    vertices: &[EyeVertex],
    ctx: &PassContext,
    stream: u64,
    f: impl Fn(&EyeVertex, &mut Sampler, &mut u64) -> Vec3 + Sync,
) -> (Vec<Vec3>, u64) {
    let results: Vec<(Vec3, u64)> = vertices
        .par_iter()
        .map(|v| {
            let mut rays = 0;
            let mut s = Sampler::new(ctx.seed, ctx.pass, Purpose::Culling, stream << 40 | v.pixel as u64);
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
fn compensate_all(scene: &Scene, vertices: &[EyeVertex], vpls: &Vpls, g_bound: f32, ctx: &PassContext) -> (Vec<Vec3>, u64) {
    let prepared = vpl::prepare(scene, vpls);
    per_vertex(vertices, ctx, 2, |v, s, rays| compensate(scene, v, vpls, &prepared, g_bound, COMPENSATION_DEPTH, s, rays))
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

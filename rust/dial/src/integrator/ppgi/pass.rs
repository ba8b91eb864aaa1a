//! One pass of the paper's renderer (its Figure 3): eye paths, VPLs and their culling,
//! gathering with optional bias compensation, caustic histograms; each technique's light goes
//! into its part of the pass image.
use super::caustic_histogram::{self, CausticSettings};
use super::compensation::compensate_all;
use super::eye_paths::{self, EyePaths, EyeVertex, VertexShading};
use super::gathering::gather_all;
use super::vpl::{self, PrimaryVpl, Vpls};
use super::vpl_sets;
use super::{direct_mis, next_event};
use super::{DialSettings, Technique, TechniqueStats};
use crate::film::PassImage;
use crate::integrator::{PassContext, PassStats, RayCounts};
use crate::scene::Scene;
use glam::Vec3;
use rayon::prelude::*;
use std::time::Instant;

/// Renders one pass into `out`, whose parts (if any) are the techniques (`Technique::part`).
pub fn render_pass(scene: &Scene, ctx: &PassContext, settings: &DialSettings, out: &mut PassImage) -> PassStats {
    let mut rays = RayCounts::default();
    let mut stats = TechniqueStats { spectral_ran: scene.has_dispersion, ..TechniqueStats::default() };

    // Each per-pixel result goes into `out` as soon as it is made and is dropped, so a pass
    // holds the eye vertices and one result per vertex at a time (`memory_estimate`).
    let start = Instant::now();
    let EyePaths { vertices, direct, alpha, rays: eye_rays } = eye_paths::trace(scene, ctx);
    rays.eye += eye_rays;
    for (pixel, le) in direct.iter().enumerate() {
        out.add(pixel, Technique::Direct.part(), *le);
    }
    if let (Some(alpha), Some(out_alpha)) = (&alpha, &mut out.alpha) {
        out_alpha.copy_from_slice(alpha);
    }
    drop((direct, alpha));
    stats.eye_seconds = start.elapsed().as_secs_f64();

    let start = Instant::now();
    let mut vertices = vertices;
    let set_ranges = vpl_sets::order_by_set(&mut vertices, settings.vpl_sets, ctx.seed);
    let probes = if settings.culling { culling_probes(&vertices, ctx, settings.culling_probes) } else { Vec::new() };
    let probes: Vec<_> = probes.iter().map(|p| p.shading(scene)).collect();
    let mut sets: Vec<Vpls> = (0..set_ranges.len() as u32)
        .into_par_iter()
        .map(|set| light_paths(scene, &vpl_sets::context(ctx, set), settings, &probes))
        .collect();
    for vpls in &sets {
        rays.light_paths += vpls.rays;
        stats.vpls_stored += vpls.stored;
        stats.vpls_kept += vpls.surface.len() as u64;
    }
    let g_bound = vpl::geometry_bound(scene, settings.clamp_distance);
    let gather_start = Instant::now();
    // Per-pixel direct light leaves the primary VPLs out of gathering (`next_event`).
    let paths = settings.vpl_paths;
    let per_pixel_direct = settings.next_event_direct && paths > 0;
    for (vpls, range) in sets.iter_mut().zip(&set_ranges) {
        let primaries = if per_pixel_direct { std::mem::take(&mut vpls.primaries) } else { Vec::new() };
        let of_set = &vertices[range.clone()];
        let (light, gather_rays) = gather_all(scene, of_set, vpls, g_bound, ctx, settings.shadow_roulette);
        if per_pixel_direct {
            vpls.primaries = primaries;
        }
        add_per_vertex(out, of_set, light, Technique::Vpl);
        rays.visibility += gather_rays;
    }
    stats.gather_seconds = gather_start.elapsed().as_secs_f64();
    stats.vpl_seconds = start.elapsed().as_secs_f64();

    // With no light path (vpl_paths 0) the VPL technique, and its direct light, is off.
    if per_pixel_direct {
        let start = Instant::now();
        let (found, direct_rays) = next_event::direct_all(scene, &vertices, ctx);
        add_per_vertex(out, &vertices, found, Technique::Vpl);
        rays.visibility += direct_rays;
        stats.vpl_seconds += start.elapsed().as_secs_f64();
    } else if direct_mis::applies(scene) && paths > 0 {
        let start = Instant::now();
        let (found, bsdf_rays) = direct_mis::bsdf_direct_all(scene, &vertices, paths, ctx);
        add_per_vertex(out, &vertices, found, Technique::Vpl);
        rays.visibility += bsdf_rays;
        stats.vpl_seconds += start.elapsed().as_secs_f64();
    }

    let caustic_settings = caustic_settings(scene, ctx, settings);
    let mut walk_bins = Vec::new();
    if settings.bias_compensation {
        let start = Instant::now();
        for (vpls, range) in sets.iter().zip(&set_ranges) {
            let of_set = &vertices[range.clone()];
            let (light, bins, compensation_rays) = compensate_all(scene, of_set, vpls, g_bound, ctx, caustic_settings.is_some());
            add_per_vertex(out, of_set, light, Technique::Vpl);
            walk_bins.extend(bins);
            rays.compensation += compensation_rays;
        }
        stats.compensation_ran = true;
        stats.compensation_seconds = start.elapsed().as_secs_f64();
    }

    let start = Instant::now();
    let sources = photon_sources(&sets[0], settings.indirect_caustic_depth);
    if let Some(caustic_settings) = caustic_settings {
        let mut caustic = caustics(scene, &vertices, &walk_bins, &sources, ctx, &caustic_settings, &mut stats, &mut rays);
        let at_walk = caustic.split_off(vertices.len());
        add_per_vertex(out, &vertices, caustic, Technique::Caustic);
        // Caustic light at the compensation's walk vertices is light the clamp removed.
        add_per_vertex(out, &walk_bins, at_walk, Technique::Vpl);
    }
    stats.caustic_seconds = start.elapsed().as_secs_f64();
    PassStats { rays, ppgi: stats }
}

/// Adds one technique's light per eye vertex to the vertices' pixels, and drops it.
fn add_per_vertex(out: &mut PassImage, vertices: &[EyeVertex], light: Vec<Vec3>, technique: Technique) {
    for (v, l) in vertices.iter().zip(&light) {
        out.add(v.pixel as usize, gathering_technique(v, technique).part(), *l);
    }
}

/// Light gathered at the end of a specular eye path belongs to specular gathering.
fn gathering_technique(v: &EyeVertex, technique: Technique) -> Technique {
    if v.specular {
        Technique::SpecularGathering
    } else {
        technique
    }
}

/// The caustic histogram's settings for this pass, or None where it has nothing to do.
fn caustic_settings(scene: &Scene, ctx: &PassContext, dial: &DialSettings) -> Option<CausticSettings> {
    // Model only what the scene requires: no specular layer, no caustic photon.
    let pixels = ctx.width as u64 * ctx.height as u64;
    let settings = CausticSettings { sampling: ctx.sampling, ..CausticSettings::of(dial, pixels, ctx.max_bounces, ctx.pass) };
    caustic_histogram::runs(scene, &settings).then_some(settings)
}

/// The caustic light per bin: the eye vertices', then the compensation walk's bins'.
#[allow(clippy::too_many_arguments)]
fn caustics(
    scene: &Scene,
    vertices: &[EyeVertex],
    walk_bins: &[EyeVertex],
    primaries: &[PrimaryVpl],
    ctx: &PassContext,
    settings: &CausticSettings,
    stats: &mut TechniqueStats,
    rays: &mut RayCounts,
) -> Vec<Vec3> {
    let (radiance, caustic) = caustic_histogram::gather(scene, &[vertices, walk_bins], primaries, settings, ctx.seed, ctx.pass);
    stats.caustics_ran = true;
    rays.photon += caustic.rays;
    stats.photons_emitted += caustic.photons_emitted;
    stats.photons_traced += caustic.photons_traced;
    stats.photons_stored += caustic.photons_deposited;
    radiance
}

/// The photons' emitters: the first VPL set's (the caustic bins of every pixel gather them,
/// so one set is a whole estimate, and the caustic stage costs what it does with one set).
/// The caustic histogram picks one of K sources uniformly and divides by the photon count, so
/// each source must carry K × its share of the pass: a primary's share is 1/paths of its
/// emission (each is a whole estimate of the emitters), a surface VPL's is its flux (already
/// divided by the paths).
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

/// One set's light paths (`vpl::generate`) after stochastic culling against `probes` (none:
/// culling off); their rays, culling's included, in `rays`.
fn light_paths(scene: &Scene, ctx: &PassContext, settings: &DialSettings, probes: &[VertexShading]) -> Vpls {
    let mut vpls = vpl::generate(scene, ctx, settings.vpl_paths);
    if settings.culling {
        vpls.rays += vpl::cull_shaded(scene, &mut vpls, probes, settings.min_acceptance, ctx.seed, ctx.pass);
    }
    vpls
}

/// The culling probes: eye vertices at pixels of a Halton sequence (bases 2, 3) over the
/// image plane, a new stretch of the sequence each pass.
pub fn culling_probes(vertices: &[EyeVertex], ctx: &PassContext, count: u32) -> Vec<EyeVertex> {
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

//! Kollig and Keller's compensation of the clamped geometry term (the paper's Section 5.1,
//! Dial's `bias_compensation`): the light the clamp on G removed from VPL gathering, added back
//! by sampling the BSDF at each eye vertex where the surface it faces is closer than the bound.
use super::eye_paths::{self, EyeVertex};
use super::vpl::{self, PreparedVpl, Vpls};
use crate::integrator::PassContext;
use crate::math::rng::Purpose;
use crate::math::{luminance, roulette, Sampler};
use crate::scene::{Footprint, Scene};
use glam::Vec3;

/// What the walk gathers from at each surface it reaches: one pass's VPLs under the clamp.
struct ClampedVpls<'a> {
    scene: &'a Scene,
    vpls: &'a Vpls,
    prepared: &'a [PreparedVpl<'a>],
    g_bound: f32,
}

impl ClampedVpls<'_> {
    /// The light `v`'s diffuse layers send towards `v.wo` from the VPLs, clamped as at an eye vertex.
    fn gather(&self, v: &EyeVertex, s: &mut Sampler, rays: &mut u64) -> Vec3 {
        let shading = v.shading(self.scene);
        let mut direct = Vec3::ZERO;
        for primary in &self.vpls.primaries {
            direct += vpl::illuminate_primary(self.scene, &shading, primary, s.next_2d(), rays);
        }
        let mut total = direct / self.vpls.paths.max(1) as f32;
        for surface in self.prepared {
            total += vpl::illuminate_surface(self.scene, &shading, surface, self.g_bound, rays);
        }
        total
    }

    /// The walk from `v`: at each level the light the clamp removed from the connection just
    /// made, weighted by the walk's throughput. It stops where the clamp no longer binds. With
    /// `bin` (a stream of its own), one of the walk's vertices is also returned as a caustic bin
    /// (`WalkBin`).
    fn compensate(
        &self,
        v: &EyeVertex,
        max_depth: u32,
        s: &mut Sampler,
        mut bin: Option<Sampler>,
        rays: &mut u64,
    ) -> (Vec3, Option<EyeVertex>) {
        let scene = self.scene;
        if !self.g_bound.is_finite() {
            return (Vec3::ZERO, None);
        }
        let (mut total, mut throughput, mut x) = (Vec3::ZERO, Vec3::ONE, *v);
        let mut walk_bin = WalkBin::default();
        for depth in 0..max_depth {
            let Some(sample) = x.sample_diffuse(scene, s) else { break };
            let wi = sample.wi;
            let ray = scene.spawn_ray(&x.sp, wi);
            *rays += 1;
            let Some((hit, sp)) = scene.intersect(&ray) else { break };
            let sp = sp.facing(-wi, scene.material(&sp));
            let fraction = residual(self.g_bound, wi.dot(x.sp.ns).abs(), wi.dot(sp.ng).abs(), hit.t);
            if fraction <= 0.0 {
                break;
            }
            throughput *= sample.beta * fraction;
            // The light y's diffuse layers send back along -wi, gathered as at an eye vertex.
            x = EyeVertex { sp, wo: -wi, throughput: Vec3::ONE, footprint: Footprint::default(), ..x };
            total += throughput * self.gather(&x, s, rays);
            if let Some(bin_stream) = &mut bin {
                walk_bin.offer(&x, throughput, bin_stream);
            }
            if depth + 1 >= RR_START && !roulette(&mut throughput, s.next_f32()) {
                break;
            }
        }
        (total, walk_bin.chosen())
    }
}

/// One vertex y of a compensation walk, chosen to gather the caustic photons that reach it: the
/// walk's gathering counts only what y's VPLs and the primary lights bring, and light that
/// reached y through a specular chain (L S+ y) exists only as photons. Weighted reservoir
/// sampling over the walk's vertices by the luminance of their throughput w_j: y_j is kept with
/// probability lum(w_j) / Σ lum(w), and its bin's throughput is w_j Σ lum(w) / lum(w_j), so the
/// bin's expected caustic is Σ_j w_j C(y_j), the walk's share of the caustic, with one bin per
/// eye vertex at most (memory fixed by the image, not by the walk's length).
#[derive(Default)]
struct WalkBin {
    chosen: Option<(EyeVertex, Vec3)>,
    weight_sum: f32,
}

impl WalkBin {
    fn offer(&mut self, y: &EyeVertex, throughput: Vec3, s: &mut Sampler) {
        let weight = luminance(throughput);
        if !(weight > 0.0 && weight.is_finite()) {
            return;
        }
        self.weight_sum += weight;
        if s.next_f32() * self.weight_sum < weight {
            self.chosen = Some((*y, throughput));
        }
    }

    fn chosen(self) -> Option<EyeVertex> {
        let (y, throughput) = self.chosen?;
        Some(EyeVertex { throughput: throughput * (self.weight_sum / luminance(throughput)), ..y })
    }
}

/// Kollig and Keller's compensation of the clamped geometry term: a direction sampled from
/// the vertex's diffuse layers finds the surface y it faces; where G(x, y) exceeds the bound,
/// the fraction 1 - bound/G of the light y's diffuse layers reflect (what they gather from
/// the VPLs, compensated in turn) is what the clamp removed, and is added back. y's own
/// emission is not: primary VPLs are never clamped. Each level corrects the clamp one bounce
/// further; the walk goes on while the clamp binds, up to `max_bounces` levels (the bound of
/// every path in a render): a shallower fixed depth leaves a floor where short connections
/// chain, as in contact shadows under a wide clamp (docs/benchmarks.md, "Compensation to
/// max_bounces").
///
/// With `caustic_bins` (a pass whose caustic histogram runs) it also returns, per eye vertex,
/// one walk vertex as a caustic bin (`WalkBin`), which keeps the eye vertex's pixel, footprint
/// radius and `specular`, for the light y received through specular chains; without them a
/// room lit by a lamp inside glass stays about 5 % dark along its edges (docs/benchmarks.md,
/// "The compensation and light that came through glass").
pub(super) fn compensate_all(
    scene: &Scene,
    vertices: &[EyeVertex],
    vpls: &Vpls,
    g_bound: f32,
    ctx: &PassContext,
    caustic_bins: bool,
) -> (Vec<Vec3>, Vec<EyeVertex>, u64) {
    let prepared = vpl::prepare(scene, vpls);
    let lights = ClampedVpls { scene, vpls, prepared: &prepared, g_bound };
    let walk = |v: &EyeVertex, s: &mut Sampler, rays: &mut u64, bin: Option<Sampler>| lights.compensate(v, ctx.max_bounces, s, bin, rays);
    if !caustic_bins {
        // One light per vertex, not an empty bin beside each (`RenderSettings::memory_estimate`).
        let (light, rays) = eye_paths::per_vertex(vertices, ctx, Purpose::Compensation, |v, s, rays| walk(v, s, rays, None).0);
        return (light, Vec::new(), rays);
    }
    let (results, rays) = eye_paths::per_vertex(vertices, ctx, Purpose::Compensation, |v, s, rays| {
        walk(v, s, rays, Some(Sampler::new(ctx.seed, ctx.pass, Purpose::CompensationBin, v.pixel as u64)))
    });
    let mut bins = Vec::new();
    let light = results
        .into_iter()
        .map(|(light, bin)| {
            bins.extend(bin);
            light
        })
        .collect();
    (light, bins, rays)
}

/// Depth from which Russian roulette may end the compensation's walk (as `path`'s).
const RR_START: u32 = 3;

/// The part of a connection the clamp removed: 1 - bound/G where G exceeds the bound; G as
/// the gathering clamps it, `cos_y` to the far end's geometric normal (`vpl::connect_surface`).
fn residual(g_bound: f32, cos_x: f32, cos_y: f32, distance: f32) -> f32 {
    let g = cos_x * cos_y / (distance * distance);
    if g > g_bound {
        1.0 - g_bound / g
    } else {
        0.0
    }
}

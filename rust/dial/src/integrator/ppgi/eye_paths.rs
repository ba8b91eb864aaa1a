//! Eye paths, the paper's Section 3.1: one path per pixel from the camera (thin lens
//! included) through specular layers (κ above the threshold) until Russian roulette ends it
//! or it reaches its first diffuse vertex, which is stored for gathering. ES*L: a path that
//! reaches an emitter through specular bounces only adds the emission directly, and goes on
//! where that surface also reflects.
//!
//! Layer choice keeps the partition exact: at a hit, the diffuse layers are chosen with their
//! total probability P_D (the vertex is stored with throughput / P_D, and gathering evaluates
//! the diffuse layers' BSDF), a specular layer with its own probability (the path continues
//! with that layer's sample), and the rest is absorbed.
//!
//! Next-event estimation at glossy (specular, not delta) vertices, combined with the BSDF hit
//! by multiple importance sampling, is how ES*L is "evaluated as in a path tracer"; without it
//! point lights would never show in glossy reflections.
//!
//! Settings: `max_bounces` (Dial's bounce limit), `SPECULAR_THRESHOLD` (κ = 0.2, in material).
use crate::accel::normal_differentials;
use crate::camera::ViewPlane;
use crate::emitter::LightChoice;
use crate::integrator::emission::{self, PreviousVertex};
use crate::integrator::{CameraPath, PassContext};
use crate::material::{BsdfAtWo, GlossyForm, LayerFilter, LayerKind, Material};
use crate::math::rng::Purpose;
use crate::math::sampling::power_heuristic;
use crate::math::{roulette, Frame, Sampler};
use crate::ray::RayDifferential;
use crate::scene::{Footprint, Scene, SurfacePoint};
use crate::spectral::{self, PathSpectrum};
use glam::{Vec2, Vec3};
use rayon::prelude::*;

const RR_START: u32 = 3;

/// A stored eye path vertex: the gather point of one pixel and one of the caustic bins.
#[derive(Clone, Copy, Debug)]
pub struct EyeVertex {
    pub pixel: u32,
    pub sp: SurfacePoint,
    /// Unit direction towards the previous path vertex (world space).
    pub wo: Vec3,
    /// Camera importance × specular weights / P_D: multiplies the diffuse layers' BSDF.
    pub throughput: Vec3,
    /// Caustic bin radius, metres: the footprint of half a pixel by ray differentials.
    pub radius: f32,
    /// The path passed through at least one specular layer (specular gathering).
    pub specular: bool,
    pub spectrum: PathSpectrum,
    /// The footprint the vertex's textures are filtered over (`texture_footprint`).
    pub footprint: Footprint,
}

impl EyeVertex {
    /// A pixel's slot before its path is traced (pixel u32::MAX: no vertex), which `trace`
    /// drops.
    pub(super) const EMPTY: EyeVertex = EyeVertex {
        pixel: u32::MAX,
        sp: SurfacePoint { p: Vec3::ZERO, ng: Vec3::Z, ns: Vec3::Z, prim: 0, material: 0, offset: 0.0, b1: 0.0, b2: 0.0 },
        wo: Vec3::Z,
        throughput: Vec3::ZERO,
        radius: 0.0,
        specular: false,
        spectrum: PathSpectrum { wavelength: None },
        footprint: Footprint { dpdx: Vec3::ZERO, dpdy: Vec3::ZERO },
    };
}

/// A direction sampled from an eye vertex's diffuse layers (`EyeVertex::sample_diffuse`).
pub struct DiffuseSample {
    /// Unit direction, world space.
    pub wi: Vec3,
    /// Throughput × f · |cos θi| / pdf over the diffuse layers.
    pub beta: Vec3,
    /// Solid-angle density of `wi` within the diffuse layers (`VertexShading::diffuse_pdf`).
    pub pdf: f32,
    pub delta: bool,
}

impl EyeVertex {
    /// Samples a direction from the diffuse layers at `wo` (their material at the vertex's
    /// wavelength), always drawing the same three numbers from `s`; None where they have no
    /// mass, no sample, or the sample lies across the geometric surface from its shading side
    /// (directions gathering gives no light: `diffuse_response_cos`).
    pub fn sample_diffuse(&self, scene: &Scene, s: &mut Sampler) -> Option<DiffuseSample> {
        let material = spectral::at_wavelength(scene.shading_material(&self.sp, self.footprint), &self.spectrum);
        let frame = Frame::from_normal(self.sp.ns);
        let wo = frame.to_local(self.wo);
        let mass = material.layer_mass(wo, LayerFilter::Diffuse);
        let (u_layer, u) = (s.next_f32(), s.next_2d());
        if mass <= 0.0 {
            return None;
        }
        let bs = material.sample_filtered(wo, u_layer * mass, u, LayerFilter::Diffuse)?;
        let wi = frame.to_world(bs.wi);
        if (bs.wi.z > 0.0) != (wi.dot(self.sp.ng) > 0.0) {
            return None;
        }
        // Restricted to the diffuse layers, the weight carries their mass and the pdf loses it.
        Some(DiffuseSample { wi, beta: self.throughput * bs.weight * mass, pdf: bs.pdf / mass, delta: bs.delta })
    }

    /// Throughput × diffuse-layer BSDF for light arriving from unit world direction `wi`
    /// (not multiplied by any cosine). Zero for directions through the geometric surface.
    /// One direction (a photon's, in the caustic histogram): without `shading`'s layers
    /// decided at `wo`, which pay only over many directions.
    pub fn diffuse_response(&self, scene: &Scene, wi: Vec3) -> Vec3 {
        self.shading_for(scene, false).response(wi)
    }

    /// What every connection from this vertex shares, worked out once: gathering asks it for
    /// every VPL of the pass.
    pub fn shading<'a>(&'a self, scene: &'a Scene) -> VertexShading<'a> {
        self.shading_for(scene, true)
    }

    /// `many_directions`: also decide the diffuse layers at `wo` (`Material::at_wo`); the
    /// responses are the same to the bit either way.
    fn shading_for<'a>(&'a self, scene: &'a Scene, many_directions: bool) -> VertexShading<'a> {
        let frame = Frame::from_normal(self.sp.ns);
        let material = spectral::at_wavelength(scene.shading_material(&self.sp, self.footprint), &self.spectrum);
        let wo = frame.to_local(self.wo);
        let constant =
            scene.constant_diffuse(&self.sp, &material).map(|c| Material::constant_diffuse_by_side(c.map(|f| self.throughput * f), wo.z));
        let at_wo = if constant.is_none() && many_directions { material.at_wo(wo, LayerFilter::Diffuse) } else { None };
        let diffuse_mass = material.layer_mass(wo, LayerFilter::Diffuse);
        VertexShading { vertex: self, material, wo, frame, constant, at_wo, diffuse_mass }
    }
}

/// An eye vertex with its material (at its wavelength), shading frame and local `wo`.
pub struct VertexShading<'a> {
    pub vertex: &'a EyeVertex,
    material: std::borrow::Cow<'a, Material>,
    frame: Frame,
    wo: Vec3,
    /// Throughput × `Material::constant_diffuse` by side of the shading normal
    /// (`Material::constant_diffuse_by_side`), when the BSDF has no direction dependence.
    constant: Option<[Vec3; 2]>,
    /// Otherwise the diffuse layers at this `wo`, decided once for every connection.
    at_wo: Option<BsdfAtWo>,
    /// The diffuse layers' share of the BSDF's mass at `wo` (`Material::layer_mass`).
    diffuse_mass: f32,
}

impl VertexShading<'_> {
    /// `EyeVertex::diffuse_response`.
    pub fn response(&self, wi: Vec3) -> Vec3 {
        self.response_cos(wi).map_or(Vec3::ZERO, |(f, _)| f)
    }

    /// The solid-angle density with which sampling the diffuse layers (`Material::sample_filtered`
    /// within their mass) picks unit world direction `wi`.
    pub fn diffuse_pdf(&self, wi: Vec3) -> f32 {
        if self.diffuse_mass <= 0.0 {
            return 0.0;
        }
        let wi = self.frame.to_local(wi);
        let pdf = self.at_wo.as_ref().map_or_else(|| self.material.pdf_filtered(self.wo, wi, LayerFilter::Diffuse), |b| b.eval_pdf(wi).1);
        pdf / self.diffuse_mass
    }

    /// The diffuse layers as one Blinn-Phong lobe and a Lambertian part (without the
    /// throughput), when they are that (`BsdfAtWo::glossy_form`).
    pub fn glossy_form(&self) -> Option<GlossyForm> {
        self.at_wo.as_ref()?.glossy_form()
    }

    /// For a direction-free BSDF, its response to light from the shading normal's side and
    /// from below (both zero when `wo` grazes); None when it depends on direction.
    pub fn constant_by_side(&self) -> Option<[Vec3; 2]> {
        self.constant
    }

    /// The response to light from unit `wi` and the cosine of `wi` to the shading normal;
    /// None where it is zero. A direction-free BSDF needs only that cosine's sign, not the
    /// local frame: the gathering loop's most frequent case.
    #[inline]
    pub fn response_cos(&self, wi: Vec3) -> Option<(Vec3, f32)> {
        let sp = &self.vertex.sp;
        diffuse_response_cos(wi, sp.ns, sp.ng, self.constant, || {
            let wi = self.frame.to_local(wi);
            self.vertex.throughput
                * self.at_wo.as_ref().map_or_else(|| self.material.eval_filtered(self.wo, wi, LayerFilter::Diffuse), |b| b.eval(wi))
        })
    }
}

/// The response of diffuse layers at a point with normals `ns`, `ng` to unit direction `d`
/// (light arriving from it at an eye vertex, or leaving towards it from a VPL), and d's
/// cosine to `ns`; None where it is zero or `d` lies on the other side of the geometric
/// surface than of the shading one. `by_side` is the direction-free response
/// (`Material::constant_diffuse_by_side`); without it, `general` evaluates the BSDF.
#[inline]
pub fn diffuse_response_cos(
    d: Vec3,
    ns: Vec3,
    ng: Vec3,
    by_side: Option<[Vec3; 2]>,
    general: impl FnOnce() -> Vec3,
) -> Option<(Vec3, f32)> {
    let cos = d.dot(ns);
    if (cos > 0.0) != (d.dot(ng) > 0.0) {
        return None;
    }
    let f = match by_side {
        Some([above, below]) if cos != 0.0 => {
            if cos > 0.0 {
                above
            } else {
                below
            }
        }
        Some(_) => return None,
        None => general(),
    };
    (f.max_element() > 0.0).then_some((f, cos))
}

pub struct EyePaths {
    /// One stored vertex per pixel at most, in pixel order.
    pub vertices: Vec<EyeVertex>,
    /// ES*L radiance per pixel.
    pub direct: Vec<Vec3>,
    /// Alpha per pixel (1 - the camera path's transparency) when the background is transparent.
    pub alpha: Option<Vec<f32>>,
    pub rays: u64,
}

/// Traces every pixel's eye path. Each buffer is written in place, row by row, and held once:
/// the vertices fill one slot per pixel and are then compacted (`Vec::retain`), so a pass
/// never holds a second copy of them.
pub fn trace(scene: &Scene, ctx: &PassContext) -> EyePaths {
    let vp = scene.camera.view_plane(ctx.width, ctx.height);
    let width = ctx.width as usize;
    let pixels = width * ctx.height as usize;
    let mut direct = vec![Vec3::ZERO; pixels];
    let mut vertices = vec![EyeVertex::EMPTY; pixels];
    let mut alpha = scene.has_alpha.then(|| vec![1.0f32; pixels]);
    let alpha_rows: Vec<Option<&mut [f32]>> = match alpha.as_mut() {
        Some(a) => a.chunks_mut(width).map(Some).collect(),
        None => (0..ctx.height).map(|_| None).collect(),
    };
    let rays = direct
        .par_chunks_mut(width)
        .zip(vertices.par_chunks_mut(width))
        .zip(alpha_rows)
        .enumerate()
        .map(|(y, ((direct, vertices), mut alpha))| {
            let mut rays = 0;
            for x in 0..width {
                let pixel = (y * width + x) as u32;
                let mut s = Sampler::for_pass(ctx.sampling, ctx.seed, ctx.pass, Purpose::Pixel, pixel as u64);
                let (le, vertex, pixel_alpha) = trace_pixel(scene, ctx, &vp, x as u32, y as u32, pixel, &mut s, &mut rays);
                direct[x] = le;
                if let Some(v) = vertex {
                    vertices[x] = v;
                }
                if let Some(a) = alpha.as_deref_mut() {
                    a[x] = pixel_alpha;
                }
            }
            rays
        })
        .sum();
    vertices.retain(|v| v.pixel != EyeVertex::EMPTY.pixel);
    vertices.shrink_to_fit();
    EyePaths { vertices, direct, alpha, rays }
}

#[allow(clippy::too_many_arguments)]
/// The pixel's ES*L radiance, its eye vertex (if the path reached a diffuse layer) and its
/// alpha from this path (`CameraPath`).
fn trace_pixel(
    scene: &Scene,
    ctx: &PassContext,
    vp: &ViewPlane,
    x: u32,
    y: u32,
    pixel: u32,
    s: &mut Sampler,
    rays: &mut u64,
) -> (Vec3, Option<EyeVertex>, f32) {
    let raster = Vec2::new(x as f32, y as f32) + s.next_2d();
    let cam = scene.camera.generate_ray(vp, ctx.width, ctx.height, raster, s.next_2d());
    // Started at half a pixel, as the paper sizes its bins.
    let mut diff = cam.differential.scaled(0.5);
    let mut ray = cam.ray;
    let mut beta = Vec3::ONE;
    let mut direct = Vec3::ZERO;
    let mut spectrum = PathSpectrum::default();
    let mut prev: Option<PreviousVertex> = None;
    let mut camera = CameraPath::new(scene);
    for depth in 0..=ctx.max_bounces {
        *rays += 1;
        let hit = camera.intersect(scene, &mut ray, rays);
        let t_surface = hit.map_or(ray.tmax, |h| h.0.t);
        // Emission reached by BSDF sampling, weighted against next-event estimation's pdf.
        emission::add_analytic(scene, prev.as_ref(), &ray, t_surface, beta, &mut direct);
        let Some((_, sp)) = hit else {
            if camera.hides_world() {
                return (direct, None, camera.alpha(Some(beta)));
            }
            emission::add_escaped(scene, prev.as_ref(), ray.dir.normalize(), beta, &mut direct);
            break;
        };
        let dir = ray.dir.normalize();
        diff.transfer(dir, t_surface * ray.dir.length() + camera.take_passed_distance(), sp.ng);
        if camera.holdout(scene.material(&sp), beta) {
            return (direct, None, camera.alpha(None));
        }
        let footprint = texture_footprint(&diff, ctx.pass);
        let material = spectral::resolve(scene.shading_material(&sp, footprint), &mut spectrum, &mut beta, s.next_f32());
        emission::add_surface(scene, prev.as_ref(), &sp, &material, beta, &mut direct);
        let wo_world = -dir;
        let sp = sp.facing(wo_world, &material);
        let frame = Frame::from_normal(sp.ns);
        let wo = frame.to_local(wo_world);
        if (wo.z > 0.0) != (wo_world.dot(sp.ng) > 0.0) {
            break;
        }
        let diffuse_mass = material.layer_mass(wo, LayerFilter::Diffuse);
        let u_layer = s.next_f32();
        if u_layer < diffuse_mass {
            let radius = clamp_radius(scene, diff.footprint());
            let throughput = beta / diffuse_mass;
            let vertex = EyeVertex { pixel, sp, wo: wo_world, throughput, radius, specular: depth > 0, spectrum, footprint };
            return (direct, Some(vertex), camera.alpha(None));
        }
        if depth == ctx.max_bounces {
            break;
        }
        // Reached with probability 1 - P_D (specular layers and absorbed mass alike).
        let specular_mass = 1.0 - diffuse_mass;
        direct += beta * glossy_next_event(scene, &sp, &material, &frame, wo, specular_mass, s, rays);
        let Some(bs) = material.sample_filtered(wo, u_layer - diffuse_mass, s.next_2d(), LayerFilter::Specular) else { break };
        let wi_world = frame.to_world(bs.wi);
        let transmits = (wi_world.dot(sp.ng) > 0.0) != (wo_world.dot(sp.ng) > 0.0);
        if transmits != (bs.kind == LayerKind::Transmit) || (bs.wi.z > 0.0) != (wi_world.dot(sp.ng) > 0.0) {
            break;
        }
        scatter_differentials(scene, &mut diff, &sp, dir, wi_world, &material, transmits);
        camera.scattered(&bs, dir, wi_world);
        beta *= bs.weight;
        prev = Some(PreviousVertex {
            p: sp.p,
            n: sp.ns,
            pdf: bs.pdf,
            delta: bs.delta,
            light_share: specular_mass,
            choice: LightChoice::AtPoint,
        });
        if depth >= RR_START && !roulette(&mut beta, s.next_f32()) {
            break;
        }
        ray = scene.spawn_ray(&sp, wi_world);
    }
    (direct, None, camera.alpha(None))
}

/// The footprint a pass filters textures over: the bins' half pixel, shrunk by 1/(pass + 1).
/// The passes' pixel jitter already averages a texture over the pixel; the filter only keeps
/// the first passes from aliasing. Shrunk so, its blur vanishes as passes grow (the image
/// converges to the unfiltered lookups Cycles and `path` average), and the blur left in an
/// average of N passes falls as (ln N)/N. With 1/√(pass + 1) (pbrt-v4 scales its
/// differentials by 1/√spp) it fell as 1/√N, and at 64 passes it still left a high-contrast
/// textured block 0.5 % off `path` (docs/benchmarks.md, "The texture filter's residual blur").
fn texture_footprint(diff: &RayDifferential, pass: u64) -> Footprint {
    let scale = 1.0 / ((pass as f32) + 1.0);
    Footprint { dpdx: diff.dpdx * scale, dpdy: diff.dpdy * scale }
}

/// Bins stay between a millionth and a hundredth of the scene's size: a grazing footprint
/// must not swallow the scene, and a zero one must still catch photons.
fn clamp_radius(scene: &Scene, r: f32) -> f32 {
    let size = scene.bounds_radius;
    if r.is_finite() {
        r.clamp(1e-6 * size, 1e-2 * size)
    } else {
        1e-2 * size
    }
}

/// Carries the differentials through a specular bounce as if it were perfect (Igehy).
fn scatter_differentials(
    scene: &Scene,
    diff: &mut RayDifferential,
    sp: &SurfacePoint,
    d: Vec3,
    wi: Vec3,
    material: &Material,
    transmits: bool,
) {
    let n = if d.dot(sp.ns) < 0.0 { sp.ns } else { -sp.ns };
    let loc = scene.locate(sp.prim);
    let (dndx, dndy) = normal_differentials(&loc.verts, loc.normals, n, diff.dpdx, diff.dpdy);
    if !transmits {
        diff.reflect(d, n, dndx, dndy);
        return;
    }
    let ior = material.layers().find(|l| l.kind == LayerKind::Transmit).map_or(1.0, |l| l.ior);
    let entering = d.dot(sp.ng) < 0.0;
    let eta = if entering { 1.0 / ior } else { ior };
    diff.refract(d, wi, n, eta, dndx, dndy);
}

/// Light sample at a glossy vertex for the specular layers' part of the BSDF, made with
/// probability `specular_mass` (whenever the diffuse layers were not chosen), MIS-weighted
/// against the specular BSDF sample.
#[allow(clippy::too_many_arguments)]
fn glossy_next_event(
    scene: &Scene,
    sp: &SurfacePoint,
    material: &Material,
    frame: &Frame,
    wo: Vec3,
    specular_mass: f32,
    s: &mut Sampler,
    rays: &mut u64,
) -> Vec3 {
    let u3 = s.next_3d();
    let (u_select, u) = (u3.x, glam::Vec2::new(u3.y, u3.z));
    if specular_mass <= 0.0 || !material.layers().any(|l| material.is_specular_layer(l) && !l.is_delta()) {
        return Vec3::ZERO;
    }
    let Some(ls) = scene.sample_li(sp.p, sp.ns, u_select, u) else { return Vec3::ZERO };
    let wi = frame.to_local(ls.wi);
    if (wi.z > 0.0) != (ls.wi.dot(sp.ng) > 0.0) {
        return Vec3::ZERO;
    }
    let (f, pdf) = material.eval_pdf_filtered(wo, wi, LayerFilter::Specular);
    let f = f * wi.z.abs();
    if f.max_element() <= 0.0 {
        return Vec3::ZERO;
    }
    *rays += 1;
    let blocked = if ls.distant { scene.occluded_dir(sp, ls.wi) } else { scene.occluded(sp, ls.p, ls.n) };
    if blocked {
        return Vec3::ZERO;
    }
    let w = if ls.delta { 1.0 } else { power_heuristic(specular_mass * ls.pdf, pdf) };
    f * ls.li * (w / (specular_mass * ls.pdf))
}

/// Runs `f` for every vertex in parallel with a random stream of `purpose` keyed by its pixel,
/// so that the result does not depend on threads; returns the values in vertex order and the
/// rays `f` counted.
pub fn per_vertex<T: Send>(
    vertices: &[EyeVertex],
    ctx: &PassContext,
    purpose: Purpose,
    f: impl Fn(&EyeVertex, &mut Sampler, &mut u64) -> T + Sync,
) -> (Vec<T>, u64) {
    let results: Vec<(T, u64)> = vertices
        .par_iter()
        .map(|v| {
            let mut rays = 0;
            let mut s = Sampler::for_pass(ctx.sampling, ctx.seed, ctx.pass, purpose, v.pixel as u64);
            (f(v, &mut s, &mut rays), rays)
        })
        .collect();
    let rays = results.iter().map(|r| r.1).sum();
    (results.into_iter().map(|r| r.0).collect(), rays)
}

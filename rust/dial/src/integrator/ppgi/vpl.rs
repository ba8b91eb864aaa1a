//! Virtual point lights, the paper's Section 5.1 (its DIALs: diffuse-illumination-approximating
//! lights). Each pass traces `vpl_paths` light paths: the primary VPL is a sample on the
//! emitters by the area × power PDF (Blender's lights included: a point light's primary VPL is
//! the light itself, a sun's and the world's are directional), then a particle-tracer random
//! walk stores a VPL at every hit whose material has diffuse layers (their BSDF, both sides if
//! a layer transmits diffusely, is the VPL's emission profile), through specular bounces,
//! ended by Russian roulette. Every stored eye vertex gathers from every VPL of its set
//! (`vpl_sets`) with one visibility ray; the geometry term of reflected (surface) VPLs is clamped (`clamp_distance`,
//! a fraction of the scene's bounding radius: G ≤ 1/d_min²); primary VPLs are not.
//!
//! Light paths (`particle_walk`): flux is carried per path; a pass with N paths gives each VPL flux/N.
use crate::emitter::EmissionPoint;
use crate::integrator::PassContext;
use crate::material::{LayerFilter, Material};
use crate::math::rng::Purpose;
use crate::math::sampling::concentric_disk;
use crate::math::{Frame, Sampler};
use crate::ray::Ray;
use crate::scene::{Footprint, Scene, SceneShared, SurfacePoint};
use crate::spectral::{self, PathSpectrum};
use glam::{Vec2, Vec3};

use super::eye_paths::{diffuse_response_cos, EyeVertex, VertexShading};
use super::particle_walk::{self, scatter_particle};

/// A primary VPL: a sample on the emitters (its value already divided by its pdf), or a
/// surface VPL acting as one for indirect caustics.
#[derive(Clone, Copy, Debug)]
pub enum PrimaryVpl {
    Emitter(EmissionPoint),
    /// A surface VPL re-emitting through its diffuse layers: a source of indirect-caustic
    /// photons only (its light at eye vertices is gathered as a SurfaceVpl). `scale`
    /// multiplies its flux into the same units as the primaries' (see `pass::photon_sources`).
    Reflected {
        vpl: SurfaceVpl,
        scale: f32,
    },
}

/// A VPL stored on a surface by a light path.
#[derive(Clone, Copy, Debug)]
pub struct SurfaceVpl {
    pub sp: SurfacePoint,
    /// Unit direction the light arrived from (world space).
    pub w_in: Vec3,
    /// Flux arriving with the particle, watts (already divided by the pass's path count).
    pub flux: Vec3,
    pub spectrum: PathSpectrum,
    /// Depth of the light path at this VPL (1: lit by a primary VPL).
    pub depth: u32,
}

#[derive(Default)]
pub struct Vpls {
    /// Each a whole estimate of the emitters (the pass's average is 1/paths of their sum).
    pub primaries: Vec<PrimaryVpl>,
    /// Light paths started this pass (failed ones included), the primaries' divisor.
    pub paths: u32,
    pub surface: Vec<SurfaceVpl>,
    /// Surface VPLs the light paths stored, before culling.
    pub stored: u64,
    pub rays: u64,
}

impl PrimaryVpl {
    /// The same VPL with its emission multiplied by `k`.
    pub fn scaled(self, k: f32) -> PrimaryVpl {
        match self {
            PrimaryVpl::Emitter(e) => PrimaryVpl::Emitter(e.scaled(k)),
            PrimaryVpl::Reflected { vpl, scale } => PrimaryVpl::Reflected { vpl, scale: scale * k },
        }
    }

    /// Samples a point on the emitters by the area × power PDF (lights by power, then
    /// uniformly on the chosen one).
    pub fn sample(scene: &Scene, s: &mut Sampler) -> Option<PrimaryVpl> {
        let u3 = s.next_3d();
        scene.sample_emission_point(u3.x, glam::Vec2::new(u3.y, u3.z)).map(PrimaryVpl::Emitter)
    }

    /// Samples a particle leaving this primary VPL: its ray and its flux (watts).
    pub fn sample_emission(&self, scene: &Scene, s: &mut Sampler) -> Option<(Ray, Vec3)> {
        let (u1, u2) = (s.next_2d(), s.next_2d());
        match *self {
            PrimaryVpl::Emitter(e) => e.sample_le(scene.bounds_center, scene.bounds_radius, u1, u2),
            PrimaryVpl::Reflected { vpl, scale } => {
                let material = spectral::at_wavelength(scene.shading_material(&vpl.sp, Footprint::default()), &vpl.spectrum);
                let (dir, weight, _) = scatter_particle(&material, &vpl.sp, vpl.w_in, LayerFilter::Diffuse, u1.x, u2)?;
                Some((scene.spawn_ray(&vpl.sp, dir), vpl.flux * weight * scale))
            }
        }
    }
}

/// The largest geometry term allowed: 1 / (clamp_distance · scene radius)².
pub fn geometry_bound(scene: &Scene, clamp_distance: f32) -> f32 {
    let d = clamp_distance * scene.bounds_radius;
    if d > 0.0 {
        1.0 / (d * d)
    } else {
        f32::INFINITY
    }
}

/// Traces the pass's light paths: primary VPLs and the VPLs their walks store, one at every
/// hit on a material with diffuse layers. A VPL at light depth k ends a path of k + 1
/// scattering vertices, as many as `path` allows with max_bounces = k.
pub fn generate(scene: &Scene, ctx: &PassContext, paths: u32) -> Vpls {
    let (seed, pass, max_bounces) = (ctx.seed, ctx.pass, ctx.max_bounces);
    let mut out = Vpls { paths, ..Vpls::default() };
    let scale = 1.0 / paths.max(1) as f32;
    for i in 0..paths {
        let mut s = Sampler::for_path(ctx.sampling, seed, pass, Purpose::LightPath, i, paths);
        let Some(primary) = PrimaryVpl::sample(scene, &mut s) else { continue };
        out.primaries.push(primary);
        let Some((ray, flux)) = primary.sample_emission(scene, &mut s) else { continue };
        let surface = &mut out.surface;
        out.rays += particle_walk::walk(scene, ray, flux * scale, LayerFilter::All, max_bounces, &mut s, |hit| {
            surface.push(SurfaceVpl { sp: hit.sp, w_in: hit.w_in, flux: hit.flux, spectrum: *hit.spectrum, depth: hit.depth });
        });
    }
    out.stored = out.surface.len() as u64;
    out
}

/// Stochastic culling (Section 5.1) with an acceptance probability, so that it adds no bias:
/// each surface VPL is tested for visibility from `probes` (eye vertices chosen by a Halton
/// sequence over the image plane); a VPL that some probe sees is kept, one that no probe sees
/// is kept with probability a = `min_acceptance` and its flux divided by a. E[kept flux] =
/// a · flux / a = flux: unbiased. VPLs no probe sees survive often enough that light through
/// a keyhole the probes missed still arrives, with more noise; and VPLs that only a few
/// probes see (a floor seen by the probes on glossy spheres) keep their whole weight.
/// Returns the rays traced.
pub fn cull(scene: &Scene, vpls: &mut Vpls, probes: &[EyeVertex], min_acceptance: f32, seed: u64, pass: u64) -> u64 {
    let probes: Vec<VertexShading> = probes.iter().map(|p| p.shading(scene)).collect();
    cull_shaded(scene, vpls, &probes, min_acceptance, seed, pass)
}

/// `cull` with the probes' shading worked out already (shared by the pass's VPL sets).
pub fn cull_shaded(scene: &Scene, vpls: &mut Vpls, probes: &[VertexShading], min_acceptance: f32, seed: u64, pass: u64) -> u64 {
    if probes.is_empty() {
        return 0;
    }
    let mut rays = 0;
    let mut s = Sampler::new(seed, pass, Purpose::Culling, 0);
    vpls.surface.retain_mut(|vpl| {
        // The first probe that sees the VPL settles it: no more rays for this one.
        let seen = probes.iter().any(|probe| {
            let to_vpl = (vpl.sp.p - probe.vertex.sp.p).normalize_or_zero();
            if probe.response(to_vpl).max_element() <= 0.0 || vpl_response(scene, vpl, -to_vpl).max_element() <= 0.0 {
                return false;
            }
            rays += 1;
            !scene.occluded(&probe.vertex.sp, vpl.sp.p, vpl.sp.ng)
        });
        let accept = if seen { 1.0 } else { min_acceptance };
        let keep = s.next_f32() < accept;
        if keep {
            vpl.flux /= accept;
        }
        keep
    });
    rays
}

/// Where a connection's visibility ray goes: to a point (pushed off its surface when `n` is
/// not zero) or towards a light at infinity.
#[derive(Clone, Copy, Debug)]
pub enum ShadowTarget {
    Point {
        p: Vec3,
        n: Vec3,
    },
    /// A point already pushed off its surface (`PreparedVpl::shadow_end`).
    End(Vec3),
    Direction(Vec3),
}

/// A VPL's light at an eye vertex if nothing is in between, and the ray that decides it.
#[derive(Clone, Copy, Debug)]
pub struct Connection {
    pub value: Vec3,
    pub target: ShadowTarget,
}

impl Connection {
    pub fn visible(&self, scene: &Scene, v: &EyeVertex) -> bool {
        !scene.ray_occluded(&self.shadow_ray(v))
    }

    /// The visibility ray from the eye vertex `v` (`SceneShared::shadow_ray`, `Scene::occluded_dir`).
    #[inline(always)]
    pub fn shadow_ray(&self, v: &EyeVertex) -> Ray {
        match self.target {
            ShadowTarget::Point { p, n } => SceneShared::shadow_ray(&v.sp, p, n),
            ShadowTarget::End(p) => SceneShared::shadow_ray(&v.sp, p, Vec3::ZERO),
            ShadowTarget::Direction(d) => SceneShared::shadow_ray_dir(&v.sp, d),
        }
    }
}

/// Light from one primary VPL at an eye vertex (throughput and diffuse BSDF included).
pub fn illuminate_primary(scene: &Scene, shading: &VertexShading, vpl: &PrimaryVpl, u: Vec2, rays: &mut u64) -> Vec3 {
    let Some(c) = connect_primary(shading, vpl, u) else { return Vec3::ZERO };
    *rays += 1;
    if c.visible(scene, shading.vertex) {
        c.value
    } else {
        Vec3::ZERO
    }
}

/// [`illuminate_primary`] before its visibility ray.
/// Not clamped: a primary VPL is a sample of the emitters' area, whose 1/d² is an integrable
/// singularity that the next passes' samples average out, not the splotch of one reflected
/// VPL; clamping it would darken the surfaces next to a lamp for good (docs/benchmarks.md).
pub fn connect_primary(shading: &VertexShading, vpl: &PrimaryVpl, u: Vec2) -> Option<Connection> {
    let v = shading.vertex;
    match *vpl {
        PrimaryVpl::Emitter(EmissionPoint::Surface { p, n, radiance, area_over_pdf, two_sided, .. }) => {
            let d = p - v.sp.p;
            let dist2 = d.length_squared();
            let wi = d / dist2.sqrt();
            let cos_light = if two_sided { n.dot(wi).abs() } else { -n.dot(wi) };
            if cos_light <= 0.0 || dist2 <= 0.0 {
                return None;
            }
            let (f, cos) = shading.response_cos(wi)?;
            let g = cos.abs() * cos_light / dist2;
            Some(Connection { value: f * radiance * (area_over_pdf * g), target: ShadowTarget::Point { p, n } })
        }
        PrimaryVpl::Emitter(EmissionPoint::Point { p, radius, soft, intensity, spot, .. }) => {
            let d = p - v.sp.p;
            let dist2 = d.length_squared();
            // At the light's centre there is no direction to it (0/0).
            if dist2 <= 0.0 {
                return None;
            }
            let wi = d / dist2.sqrt();
            let mask = spot.map_or(1.0, |m| m.mask(-wi));
            if mask <= 0.0 {
                return None;
            }
            let (f, cos) = shading.response_cos(wi)?;
            let falloff = if soft { dist2 + radius * radius } else { dist2 };
            let g = cos.abs() / falloff;
            Some(Connection { value: f * intensity * (mask * g), target: point_light_target(p, radius, wi, u) })
        }
        // Only a photon source: its light reaches eye vertices as a surface VPL.
        PrimaryVpl::Reflected { .. } => None,
        PrimaryVpl::Emitter(EmissionPoint::Directional { to_light, irradiance, .. }) => {
            let (f, cos) = shading.response_cos(to_light)?;
            Some(Connection { value: f * irradiance * cos.abs(), target: ShadowTarget::Direction(to_light) })
        }
    }
}

/// Where the visibility ray from a vertex to a point or spot light of `radius` at `p` ends, the
/// light seen along unit `wi`: a point of the disc the light shows the vertex (`u` picks it),
/// so shadows are soft in the mean over passes.
#[inline]
pub fn point_light_target(p: Vec3, radius: f32, wi: Vec3, u: Vec2) -> ShadowTarget {
    let target = if radius > 0.0 { disc_point(p, radius, wi, u) } else { p };
    ShadowTarget::Point { p: target, n: Vec3::ZERO }
}

/// The point `u` picks on the disc of `radius` about `p` that faces unit `wi`.
#[inline(always)]
pub fn disc_point(p: Vec3, radius: f32, wi: Vec3, u: Vec2) -> Vec3 {
    let disc = concentric_disk(u) * radius;
    let frame = Frame::from_normal(-wi);
    p + frame.s * disc.x + frame.t * disc.y
}

/// The pass's surface VPLs, prepared for gathering.
pub fn prepare<'a>(scene: &'a Scene, vpls: &'a Vpls) -> Vec<PreparedVpl<'a>> {
    vpls.surface.iter().map(|v| PreparedVpl::new(scene, v)).collect()
}

/// A surface VPL ready to be gathered by many eye vertices: its material at its wavelength,
/// its frame, the ends of its visibility rays and, for a direction-independent BSDF, its
/// response, worked out once per pass.
pub struct PreparedVpl<'a> {
    pub vpl: &'a SurfaceVpl,
    material: std::borrow::Cow<'a, Material>,
    frame: Frame,
    li: Vec3,
    /// `Material::constant_diffuse` by side of the shading normal, for a direction-free BSDF.
    constant: Option<[Vec3; 2]>,
    /// The VPL's point pushed off its surface along +ng and -ng (`SceneShared::shadow_ray`'s end).
    ends: [Vec3; 2],
}

impl<'a> PreparedVpl<'a> {
    pub fn new(scene: &'a Scene, vpl: &'a SurfaceVpl) -> PreparedVpl<'a> {
        let material = spectral::at_wavelength(scene.shading_material(&vpl.sp, Footprint::default()), &vpl.spectrum);
        let frame = Frame::from_normal(vpl.sp.ns);
        let li = frame.to_local(vpl.w_in);
        let constant = material.constant_diffuse().map(|c| Material::constant_diffuse_by_side(c, li.z));
        let (p, offset) = (vpl.sp.p, vpl.sp.ng * crate::ray::spawn_offset(vpl.sp.p));
        PreparedVpl { vpl, li, material, frame, constant, ends: [p + offset, p - offset] }
    }

    /// The VPL's diffuse-layer BSDF for light leaving towards unit `wo` (world).
    pub fn response(&self, wo: Vec3) -> Vec3 {
        self.response_cos(wo).map_or(Vec3::ZERO, |(f, _)| f)
    }

    /// The response towards unit `wo` and the cosine of `wo` to the shading normal; None
    /// where it is zero (see `VertexShading::response_cos`).
    #[inline]
    pub fn response_cos(&self, wo: Vec3) -> Option<(Vec3, f32)> {
        let sp = &self.vpl.sp;
        diffuse_response_cos(wo, sp.ns, sp.ng, self.constant, || {
            self.material.eval_filtered(self.frame.to_local(wo), self.li, LayerFilter::Diffuse)
        })
    }

    /// For a direction-free BSDF, its response towards the shading normal's side and below
    /// (both zero when the light arrived grazing); None when it depends on direction.
    pub fn constant_by_side(&self) -> Option<[Vec3; 2]> {
        self.constant
    }

    /// Where a visibility ray heading along `d` towards the VPL ends: pushed off the side it
    /// arrives from.
    #[inline]
    pub fn shadow_end(&self, d: Vec3) -> Vec3 {
        self.ends[(d.dot(self.vpl.sp.ng) > 0.0) as usize]
    }
}

/// Light from one surface VPL at an eye vertex: f_x · G · f_y · Φ, G clamped to `g_bound`.
pub fn illuminate_surface(scene: &Scene, shading: &VertexShading, prepared: &PreparedVpl, g_bound: f32, rays: &mut u64) -> Vec3 {
    let Some(c) = connect_surface(shading, prepared, g_bound) else { return Vec3::ZERO };
    *rays += 1;
    if c.visible(scene, shading.vertex) {
        c.value
    } else {
        Vec3::ZERO
    }
}

/// [`illuminate_surface`] before its visibility ray.
#[inline]
pub fn connect_surface(shading: &VertexShading, prepared: &PreparedVpl, g_bound: f32) -> Option<Connection> {
    let v = shading.vertex;
    let vpl = prepared.vpl;
    let d = vpl.sp.p - v.sp.p;
    let dist2 = d.length_squared();
    if dist2 <= 0.0 {
        return None;
    }
    let wi = d / dist2.sqrt();
    let (f_x, cos_x) = shading.response_cos(wi)?;
    let (f_y, _) = prepared.response_cos(-wi)?;
    // Light leaves the VPL with the geometric normal's cosine (`particle_walk`'s module doc).
    let cos_y = wi.dot(vpl.sp.ng);
    let g = (cos_x.abs() * cos_y.abs() / dist2).min(g_bound);
    Some(Connection { value: f_x * f_y * vpl.flux * g, target: ShadowTarget::End(prepared.shadow_end(d)) })
}

/// The VPL's diffuse-layer BSDF for light leaving towards unit `wo` (world).
pub fn vpl_response(scene: &Scene, vpl: &SurfaceVpl, wo: Vec3) -> Vec3 {
    PreparedVpl::new(scene, vpl).response(wo)
}

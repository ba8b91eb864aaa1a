//! `path`: the unbiased reference. Paths E(S|D)*L from the camera; next-event estimation at
//! every non-delta vertex combined with BSDF sampling by multiple importance sampling (power
//! heuristic); Russian roulette on the throughput after three bounces.
//!
//! Settings: `max_bounces` (default 12, as Cycles' Total bounces: scattering events after the
//! camera hit). Blender's point, spot and area lights are invisible to camera rays and seen
//! by every later ray, as in Cycles.
use super::emission::{self, PreviousVertex};
use super::{CameraPath, PassContext};
use crate::camera::ViewPlane;
use crate::emitter::LightChoice;
use crate::material::{BsdfAtWo, LayerFilter, LayerKind, Material};
use crate::math::rng::Purpose;
use crate::math::sampling::power_heuristic;
use crate::math::{roulette, Frame, Sampler};
use crate::ray::Ray;
use crate::scene::{Footprint, Scene};
use crate::spectral::{self, PathSpectrum};
use glam::{Vec2, Vec3};
use rayon::prelude::*;

/// Depth from which Russian roulette may end a path.
const RR_START: u32 = 3;

/// Renders one pass into `out`, and each pixel's alpha into `alpha` when the image has one
/// (`Scene::has_alpha`: a transparent background or a holdout).
pub fn render_pass(scene: &Scene, ctx: &PassContext, out: &mut [Vec3], alpha: Option<&mut [f32]>) -> u64 {
    let vp = scene.camera.view_plane(ctx.width, ctx.height);
    let width = ctx.width as usize;
    let render_row = |y: usize, row: &mut [Vec3], mut alpha_row: Option<&mut [f32]>| -> u64 {
        let mut rays = 0u64;
        for (x, px) in row.iter_mut().enumerate() {
            let index = (y * width + x) as u64;
            let mut sampler = Sampler::for_pass(ctx.sampling, ctx.seed, ctx.pass, Purpose::Pixel, index);
            let sample = camera_sample(scene, ctx, &vp, x as u32, y as u32, &mut sampler, &mut rays);
            *px = sample.radiance;
            if let Some(a) = alpha_row.as_deref_mut() {
                a[x] = sample.alpha;
            }
        }
        rays
    };
    match alpha {
        Some(alpha) => {
            out.par_chunks_mut(width).zip(alpha.par_chunks_mut(width)).enumerate().map(|(y, (row, a))| render_row(y, row, Some(a))).sum()
        }
        None => out.par_chunks_mut(width).enumerate().map(|(y, row)| render_row(y, row, None)).sum(),
    }
}

/// One pass's light summed over the image (the three channels added), all of it and the part
/// the same paths bring with max_bounces 0 (`CameraSample::direct`); non-finite samples are
/// left out. What `choice`'s pilot measures, from one set of paths rather than two renders.
pub fn pass_light_split(scene: &Scene, ctx: &PassContext) -> (f64, f64) {
    let vp = scene.camera.view_plane(ctx.width, ctx.height);
    let width = ctx.width as usize;
    let finite = |c: Vec3| {
        let v = c.element_sum() as f64;
        if v.is_finite() {
            v
        } else {
            0.0
        }
    };
    let row_sums = |y: usize| -> (f64, f64) {
        let mut rays = 0u64;
        (0..width).fold((0.0, 0.0), |(all, direct), x| {
            let index = (y * width + x) as u64;
            let mut sampler = Sampler::for_pass(ctx.sampling, ctx.seed, ctx.pass, Purpose::Pixel, index);
            let sample = camera_sample(scene, ctx, &vp, x as u32, y as u32, &mut sampler, &mut rays);
            (all + finite(sample.radiance), direct + finite(sample.direct))
        })
    };
    // Rows in parallel, summed in row order: the same sums whatever the thread count.
    let rows: Vec<(f64, f64)> = (0..ctx.height as usize).into_par_iter().map(row_sums).collect();
    rows.iter().fold((0.0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1))
}

fn camera_sample(scene: &Scene, ctx: &PassContext, vp: &ViewPlane, x: u32, y: u32, s: &mut Sampler, rays: &mut u64) -> CameraSample {
    let raster = Vec2::new(x as f32, y as f32) + s.next_2d();
    let cam = scene.camera.generate_ray(vp, ctx.width, ctx.height, raster, s.next_2d());
    li_camera(scene, cam.ray, ctx.max_bounces, s, rays)
}

/// Radiance arriving along `ray` (its tmin/tmax are the clipping range).
pub fn li(scene: &Scene, ray: Ray, max_bounces: u32, s: &mut Sampler, rays: &mut u64) -> Vec3 {
    li_camera(scene, ray, max_bounces, s, rays).radiance
}

/// What one camera path brings.
struct CameraSample {
    radiance: Vec3,
    /// The pixel's alpha from this path (`CameraPath`: holdouts, camera visibility, a
    /// transparent background).
    alpha: f32,
    /// The part of `radiance` the same path brings with max_bounces 0 (emission seen, and light
    /// at the first hit): what `pass_light_split` calls direct.
    direct: Vec3,
}

/// Radiance arriving along the camera ray `ray` (`CameraSample`).
fn li_camera(scene: &Scene, ray: Ray, max_bounces: u32, s: &mut Sampler, rays: &mut u64) -> CameraSample {
    let (radiance, alpha, direct) = li_camera_parts(scene, ray, max_bounces, s, rays);
    CameraSample { radiance, alpha, direct: direct.unwrap_or(radiance) }
}

/// `li_camera`'s loop; `direct` is None when the path ended before it passed its first bounce.
fn li_camera_parts(scene: &Scene, mut ray: Ray, max_bounces: u32, s: &mut Sampler, rays: &mut u64) -> (Vec3, f32, Option<Vec3>) {
    let mut direct = None;
    let mut radiance = Vec3::ZERO;
    let mut beta = Vec3::ONE;
    let mut camera = CameraPath::new(scene);
    let mut spectrum = PathSpectrum::default();
    let mut prev: Option<PreviousVertex> = None;
    for depth in 0..=max_bounces + 1 {
        *rays += 1;
        let hit = camera.intersect(scene, &mut ray, rays);
        let t_surface = hit.map_or(ray.tmax, |h| h.0.t);
        // Emission reached by BSDF sampling, weighted against next-event estimation's pdf.
        emission::add_analytic(scene, prev.as_ref(), &ray, t_surface, beta, &mut radiance);
        let Some((_, sp)) = hit else {
            if camera.hides_world() {
                return (radiance, camera.alpha(Some(beta)), direct);
            }
            let dir = ray.dir.normalize();
            emission::add_escaped(scene, prev.as_ref(), dir, beta, &mut radiance);
            break;
        };
        if camera.holdout(scene.material(&sp), beta) {
            return (radiance, camera.alpha(None), direct);
        }
        let material = spectral::resolve(scene.shading_material(&sp, Footprint::default()), &mut spectrum, &mut beta, s.next_f32());
        emission::add_surface(scene, prev.as_ref(), &sp, &material, beta, &mut radiance);
        if depth == 1 {
            // Where the same path with max_bounces 0 would stop (its samples are the same so far).
            direct = Some(radiance);
        }
        if depth > max_bounces {
            break;
        }
        let wo_world = -ray.dir.normalize();
        let sp = sp.facing(wo_world, &material);
        let frame = Frame::from_normal(sp.ns);
        let wo = frame.to_local(wo_world);
        if !same_side(wo_world, sp.ng, sp.ns) {
            break;
        }
        let bsdf = VertexBsdf::new(&material, wo);
        radiance += beta * next_event(scene, &bsdf, &sp, &frame, s, rays);

        let Some(bs) = material.sample_filtered_at(wo, s.next_f32(), s.next_2d(), LayerFilter::All, bsdf.at_wo.as_ref()) else { break };
        let wi_world = frame.to_world(bs.wi);
        let transmits = (wi_world.dot(sp.ng) > 0.0) != (wo_world.dot(sp.ng) > 0.0);
        if transmits != (bs.kind == LayerKind::Transmit) || !same_side(wi_world, sp.ng, sp.ns) {
            break; // the shading normal sent the sample through the geometric surface
        }
        camera.scattered(&bs, ray.dir, wi_world);
        beta *= bs.weight;
        prev = Some(PreviousVertex { p: sp.p, n: sp.ns, pdf: bs.pdf, delta: bs.delta, light_share: 1.0, choice: LightChoice::AtPoint });
        if depth >= RR_START && !roulette(&mut beta, s.next_f32()) {
            break;
        }
        ray = scene.spawn_ray(&sp, wi_world);
    }
    (radiance, camera.alpha(None), direct)
}

/// Whether `w` is on the same side of the geometric and the shading normal.
fn same_side(w: Vec3, ng: Vec3, ns: Vec3) -> bool {
    (w.dot(ng) > 0.0) == (w.dot(ns) > 0.0)
}

/// A vertex's material at its `wo` (shading frame), with the layers' lobes there worked out
/// once for the light sample's and the BSDF sample's evaluations (`at_wo` None past
/// `BsdfAtWo::CAPACITY` layers: each evaluation then works them out anew).
struct VertexBsdf<'a> {
    material: &'a Material,
    wo: Vec3,
    at_wo: Option<BsdfAtWo>,
}

impl<'a> VertexBsdf<'a> {
    fn new(material: &'a Material, wo: Vec3) -> VertexBsdf<'a> {
        VertexBsdf { material, wo, at_wo: material.at_wo(wo, LayerFilter::All) }
    }

    /// The BSDF and its sampling pdf (solid angle) towards `wi` (shading frame).
    fn eval_pdf(&self, wi: Vec3) -> (Vec3, f32) {
        self.material.eval_pdf_filtered_at(self.wo, wi, LayerFilter::All, self.at_wo.as_ref())
    }
}

/// One light sample from the surface point, MIS-weighted against BSDF sampling.
fn next_event(scene: &Scene, bsdf: &VertexBsdf, sp: &crate::scene::SurfacePoint, frame: &Frame, s: &mut Sampler, rays: &mut u64) -> Vec3 {
    let u3 = s.next_3d();
    let (u_select, u) = (u3.x, glam::Vec2::new(u3.y, u3.z));
    let Some(ls) = scene.sample_li(sp.p, sp.ns, u_select, u) else { return Vec3::ZERO };
    if !same_side(ls.wi, sp.ng, sp.ns) {
        return Vec3::ZERO;
    }
    let wi = frame.to_local(ls.wi);
    let (f, bsdf_pdf) = bsdf.eval_pdf(wi);
    let f = f * wi.z.abs();
    if f.max_element() <= 0.0 {
        return Vec3::ZERO;
    }
    *rays += 1;
    let blocked = if ls.distant { scene.occluded_dir(sp, ls.wi) } else { scene.occluded(sp, ls.p, ls.n) };
    if blocked {
        return Vec3::ZERO;
    }
    let w = if ls.delta { 1.0 } else { power_heuristic(ls.pdf, bsdf_pdf) };
    f * ls.li * (w / ls.pdf)
}

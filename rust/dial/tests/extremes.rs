//! Numerical stability at the extremes (issue 5): scenes at the edges of what the core
//! accepts, rendered with both integrators. The film turns a non-finite estimate into zero and
//! clamps negative ones, so a check on the image could never fail: `raw` renders the passes
//! itself and asserts on every estimate the integrator returns, combined and per technique.
//!
//! Statistical checks use fixed seeds; their noise comes from the passes, which are
//! independent: the standard error of an image mean is the spread of the per-pass means over
//! √passes (the film's two halves are the two-sample case of the same estimate).
//!
//! Sections follow the list; its first item (materials at the edge values of κ, ior
//! and angle) is in src/material/tests.rs, next to the material model's other tests.
mod common;
use common::*;
use dial::film::PassImage;
use dial::integrator::ppgi::{eye_paths, Technique};
use dial::integrator::{render_pass, PassContext, PassStats};
use dial::DialSettings;
use dial::{Film, IntegratorKind, LightDesc, LightShape, RenderSettings, Scene, SceneDesc, Session};
use glam::{Mat4, Vec3};
use std::sync::Arc;

const BOTH: [IntegratorKind; 2] = [IntegratorKind::Path, IntegratorKind::Dial];

struct Raw {
    film: Film,
    /// Mean over pixels and channels of each pass.
    pass_means: Vec<f64>,
    stats: PassStats,
}

impl Raw {
    fn mean(&self) -> f64 {
        self.pass_means.iter().sum::<f64>() / self.pass_means.len() as f64
    }

    /// Standard error of `mean` from the spread of the independent passes.
    fn error(&self) -> f64 {
        let n = self.pass_means.len() as f64;
        let m = self.mean();
        (self.pass_means.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0) / n).sqrt()
    }

    fn image(&self) -> Vec<Vec3> {
        self.film.mean()
    }

    fn technique_sum(&self, t: Technique) -> f64 {
        self.film.part_rgba(t.part()).unwrap().chunks(4).map(|c| (c[0] + c[1] + c[2]) as f64).sum()
    }
}

fn ctx(width: u32, height: u32, pass: u32, max_bounces: u32, seed: u64) -> PassContext {
    PassContext { width, height, seed, pass: pass as u64, max_bounces, sampling: Default::default() }
}

/// Renders `passes` passes, asserting that every estimate is finite and non-negative.
fn raw(
    scene: &Scene,
    kind: IntegratorKind,
    (width, height): (u32, u32),
    passes: u32,
    max_bounces: u32,
    dial: DialSettings,
    seed: u64,
) -> Raw {
    let n = (width * height) as usize;
    let mut film = Film::new(width, height).with_parts(Technique::ALL.len());
    let mut out = PassImage::new(n, Technique::ALL.len());
    let mut pass_means = Vec::with_capacity(passes as usize);
    let mut stats = PassStats::default();
    for pass in 0..passes {
        stats.accumulate(&render_pass(kind, scene, &ctx(width, height, pass, max_bounces, seed), &dial, &mut out));
        let parts = out.parts.as_ref().unwrap();
        for (i, c) in out.combined.iter().enumerate() {
            let ok = |v: Vec3| v.is_finite() && v.min_element() >= 0.0;
            assert!(
                ok(*c) && parts.iter().all(|p| ok(p[i])),
                "{kind:?} pass {pass} pixel {i}: {c} (techniques {:?})",
                parts.iter().map(|p| p[i]).collect::<Vec<_>>()
            );
        }
        pass_means.push(out.combined.iter().map(|c| c.element_sum() as f64).sum::<f64>() / (3 * n) as f64);
        film.add_pass_image(&out);
    }
    assert_eq!(film.rejected_samples, 0);
    Raw { film, pass_means, stats }
}

fn build(desc: SceneDesc) -> Scene {
    Scene::build(desc).unwrap()
}

/// |a - b| within `z` standard errors of the difference of two independent means, plus a
/// relative allowance `bias`.
fn assert_means_agree(what: &str, a: &Raw, b: &Raw, z: f64, bias: f64) {
    let sigma = (a.error().powi(2) + b.error().powi(2)).sqrt();
    let excess = (a.mean() - b.mean()).abs() - bias * b.mean().abs();
    eprintln!("{what}: {:.5} ± {:.5} vs {:.5} ± {:.5} ({:.2} σ)", a.mean(), a.error(), b.mean(), b.error(), (a.mean() - b.mean()) / sigma);
    assert!(excess < z * sigma, "{what}: {} ± {} vs {} ± {}", a.mean(), a.error(), b.mean(), b.error());
}

fn point_light(position: Vec3, watts: f32) -> LightDesc {
    LightDesc {
        shape: LightShape::Point { radius: 0.0, soft_falloff: false },
        power: Vec3::splat(watts),
        position,
        direction: Vec3::NEG_Z,
        axis_u: Vec3::X,
        axis_v: Vec3::Y,
    }
}

fn mirror_material(albedo: f32) -> dial::Material {
    layered("mirror", vec![reflect(1.0, Vec3::splat(albedo))], Vec3::ZERO)
}

/// The Cornell box with a glossy, a mirror and a glass sphere: every technique has work.
fn busy_box() -> Builder {
    let mut b = cornell_box();
    let glossy = b.material(layered("glossy", vec![reflect(0.5, Vec3::splat(0.8))], Vec3::ZERO));
    let mirror = b.material(mirror_material(0.9));
    let glass = b.material(glass(1.0, 1.5));
    b.sphere(Vec3::new(-0.5, 0.3, 0.35), 0.35, 2, glossy);
    b.sphere(Vec3::new(0.5, 0.3, 0.35), 0.35, 2, mirror);
    b.sphere(Vec3::new(0.0, -0.3, 0.3), 0.3, 2, glass);
    b
}

fn few_photons() -> DialSettings {
    DialSettings { photons_per_pixel: 20_000.0 / 256.0, ..DialSettings::default() }
}

// ---------------------------------------------------------------------------------------
// 2. Shading normals pointing away from the geometric normal.

/// Winding normal of triangle `t`.
fn winding_normal(desc: &SceneDesc, t: [u32; 3]) -> Vec3 {
    let p = |i: u32| Vec3::from(desc.positions[i as usize]);
    (p(t[1]) - p(t[0])).cross(p(t[2]) - p(t[0])).normalize()
}

/// Corner normals that disagree with the winding in every way the add-on could hand over:
/// opposite, in the plane (a hair to either side), cancelling along an edge, tilted 89.9°.
fn hostile_normals(desc: &SceneDesc) -> Vec<[[f32; 3]; 3]> {
    desc.triangles
        .iter()
        .enumerate()
        .map(|(i, &t)| {
            let ng = winding_normal(desc, t);
            let frame = dial::math::Frame::from_normal(ng);
            let tangent = frame.s;
            let tilt = |deg: f32| (tangent * deg.to_radians().sin() + ng * deg.to_radians().cos()).to_array();
            match i % 5 {
                0 => [(-ng).to_array(); 3],
                1 => [(tangent + ng * 1e-6).to_array(), (frame.t - ng * 1e-6).to_array(), (tangent - ng * 1e-6).to_array()],
                2 => [tangent.to_array(), (-tangent).to_array(), (ng * 1e-7).to_array()],
                3 => [tilt(89.9), tilt(-89.9), tilt(90.1)],
                _ => [(-ng + tangent * 0.3).to_array(), (-ng - frame.t * 0.3).to_array(), (-ng).to_array()],
            }
        })
        .collect()
}

#[test]
fn shading_normals_opposite_or_perpendicular_to_the_winding_render_finite() {
    let mut desc = busy_box().build(cornell_camera());
    desc.normals = Some(hostile_normals(&desc));
    let scene = build(desc);
    for kind in BOTH {
        let r = raw(&scene, kind, (16, 16), 6, 8, few_photons(), 3);
        // Light still gets through: the walls with usable normals are lit.
        assert!(r.mean() > 0.01, "{kind:?}: {}", r.mean());
    }
}

/// In a closed sphere of albedo a emitting Le, the radiance is Le / (1 - a) with geometric
/// normals; shading normals may lose light (samples through the geometric surface end the
/// path, connections across it are refused) but must not make any. Measured with 60° tilts:
/// `path` 1.726 ± 0.003, `dial` 1.77 ± 0.03, against 2.
#[test]
fn shading_normals_do_not_create_energy_in_the_furnace() {
    let (p, t) = icosphere(2, 1.0);
    let n = t.len();
    let mut desc = scene(p, t, vec![0; n], vec![lambert("wall", 0.5, 1.0)], look_at(Vec3::ZERO, Vec3::new(1.0, 0.3, 0.2)));
    desc.normals = Some(
        desc.triangles
            .iter()
            .enumerate()
            .map(|(i, &t)| {
                let ng = winding_normal(&desc, t);
                let f = dial::math::Frame::from_normal(ng);
                // Tilts of 60° in varying directions: a strongly bumped surface.
                let k = i as f32;
                [0.0f32, 2.1, 4.2].map(|a| (ng * 0.5 + (f.s * (a + k).cos() + f.t * (a + k).sin()) * 0.866).to_array())
            })
            .collect(),
    );
    let scene = build(desc);
    for kind in BOTH {
        let r = raw(&scene, kind, (16, 16), 32, 1000, DialSettings::default(), 5);
        eprintln!("{kind:?}: furnace with bumped normals {:.4} ± {:.4}", r.mean(), r.error());
        assert!(r.mean() - 5.0 * r.error() < 2.0, "{kind:?}: {} ± {}", r.mean(), r.error());
    }
}

// ---------------------------------------------------------------------------------------
// 3. Scale.

/// The scene scaled by `s` about the origin, camera and clipping range with it.
fn scaled(mut desc: SceneDesc, s: f32) -> SceneDesc {
    for p in &mut desc.positions {
        *p = (Vec3::from(*p) * s).to_array();
    }
    let m = desc.camera.camera_to_world;
    desc.camera.camera_to_world = Mat4::from_cols(m.x_axis, m.y_axis, m.z_axis, (m.w_axis.truncate() * s).extend(1.0));
    desc.camera.clip_start *= s;
    desc.camera.clip_end *= s;
    desc
}

/// Radiance does not change when a scene is scaled uniformly and its emitters keep their
/// radiance: VPL flux grows as s² and the geometry term falls as 1/s², the clamp distance and
/// the bins are relative to the scene's size, and spawn offsets to the coordinates'
/// magnitude. The existing furnace test (furnace.rs) covers `path` from 1e-3 to 1e4; this is
/// the Cornell box with both integrators from 1e-4 to 1e5, independent seeds per scale. It
/// failed at 7 σ before the BVH fix below (`path` at 1e-4: 0.1725 ± 0.0032 against 0.2029).
/// The emitter is in view, so most of the noise is its edge pixels'.
#[test]
fn the_cornell_box_renders_the_same_from_a_tenth_of_a_millimetre_to_a_hundred_kilometres() {
    for kind in BOTH {
        let base = raw(&build(cornell_box().build(cornell_camera())), kind, (16, 16), 256, 8, DialSettings::default(), 1);
        for (k, s) in [1e-4f32, 1e5].into_iter().enumerate() {
            let r = raw(
                &build(scaled(cornell_box().build(cornell_camera()), s)),
                kind,
                (16, 16),
                256,
                8,
                DialSettings::default(),
                2 + k as u64,
            );
            // 5 σ of the difference of two independent means: a false alarm of 6e-7 per
            // comparison; a leak, self-shadowing or a clamp that did not scale is far more.
            assert_means_agree(&format!("{kind:?} scale {s}"), &r, &base, 5.0, 0.0);
        }
    }
}

/// The BVH finds every surface a brute-force loop over the triangles finds, however close to
/// the ray's origin: obvhs culled boxes the ray leaves before t = 1e-4 (0.1 mm for a unit
/// direction, 1e-4 of a shadow segment), which made a 0.2 mm Cornell box leak half its rays
/// (see `BvhQuery` in accel.rs). Origins near a wall, at scene scales from 1e-4 to 1e5, with
/// unit directions and with segments.
#[test]
fn the_bvh_finds_surfaces_right_next_to_the_ray_origin() {
    let mut rng = dial::math::Sampler::new(9, 0, dial::math::rng::Purpose::Pixel, 0);
    let mut tested = 0;
    for s in [1e-4f32, 1.0, 1e5] {
        let scene = build(scaled(cornell_box().build(cornell_camera()), s));
        let prims = scene.triangle_count() as u32;
        for _ in 0..4000 {
            // A point on the floor, lifted by 1e-6 to 1e-2 of the scene's size: from about ten
            // ulps of its coordinates (a quarter of the spawn offset) up.
            let gap = s * 10f32.powf(-6.0 + 4.0 * rng.next_f32());
            let o = Vec3::new(rng.next_f32() * 1.8 - 0.9, rng.next_f32() * 1.8 - 0.9, 0.0) * s + Vec3::Z * gap;
            let d = dial::math::sampling::uniform_sphere(rng.next_2d());
            let ray = dial::ray::Ray::new(o, d);
            let brute = (0..prims)
                .filter_map(|p| dial::accel::intersect_triangle(&ray, scene.accel.triangle(p)).map(|h| h.0))
                .fold(f32::INFINITY, f32::min);
            let bvh = scene.accel.intersect(&ray).map_or(f32::INFINITY, |h| h.t);
            assert_eq!(bvh, brute, "scale {s}, {gap} m above the floor, direction {d}");
            if brute.is_finite() {
                tested += 1;
                // The segment to twice the hit's distance is blocked, the one to half of it
                // open (factors of 2: t itself is only as precise as the coordinates' ulp over
                // a distance that may be a few hundred ulps).
                let seg = |f: f32| dial::ray::Ray { origin: o, dir: d * (brute * f), tmin: 0.0, tmax: 1.0 };
                assert!(scene.accel.occluded(&seg(2.0)), "scale {s}, {gap} m: the segment through the hit at {brute} is open");
                assert!(!scene.accel.occluded(&seg(0.5)), "scale {s}, {gap} m: the segment short of the hit at {brute} is blocked");
                let mut scratch = dial::accel::PacketScratch::default();
                assert_eq!(scene.accel.occluded_packet(&[seg(2.0), seg(0.5)], &mut scratch), 0b01, "scale {s}, {gap} m: in a packet");
            }
        }
    }
    assert!(tested > 5000, "{tested}");
}

// ---------------------------------------------------------------------------------------
// 4. Emitter strength.

/// The busy box with its emitters (the ceiling quad, a point light and the world seen
/// through the open side) multiplied by `k`.
fn busy_box_lit(k: f32) -> SceneDesc {
    let mut desc = busy_box().build(cornell_camera());
    for m in &mut desc.materials {
        m.emission *= k;
    }
    desc.lights.push(point_light(Vec3::new(0.6, -0.6, 1.6), 50.0 * k));
    desc.world = Some(Vec3::splat(0.2 * k));
    desc
}

/// Light transport is linear in the emitters and every random decision (light choice by
/// relative power, Russian roulette on throughput or on flux relative to the path's start,
/// shadow roulette on a share of the vertex's total) is scale free, so with the same seed an
/// image lit k times brighter is k times the image, per pixel, to float rounding: measured
/// 3e-7 relative at worst for k = 1e-6 and 1e9; 1e-5 allows for other scenes' sums.
#[test]
fn emitter_strength_from_1e_minus_6_to_1e9_scales_the_image_linearly() {
    for kind in BOTH {
        let one = raw(&build(busy_box_lit(1.0)), kind, (16, 16), 4, 8, few_photons(), 11);
        assert!(one.mean() > 0.1);
        for k in [1e-6f32, 1e9] {
            let r = raw(&build(busy_box_lit(k)), kind, (16, 16), 4, 8, few_photons(), 11);
            for (i, (x, y)) in r.image().iter().zip(one.image()).enumerate() {
                let expected = y * k;
                assert!(
                    (*x - expected).abs().max_element() <= 1e-5 * expected.max_element() + f32::MIN_POSITIVE,
                    "{kind:?} ×{k} pixel {i}: {x} vs {expected}"
                );
            }
        }
    }
}

// ---------------------------------------------------------------------------------------
// 5. Extreme and degenerate geometry.

impl BuilderExt for Builder {
    fn tri(&mut self, a: Vec3, b: Vec3, c: Vec3, material: u32) {
        let i = self.positions.len() as u32;
        self.positions.extend([a.to_array(), b.to_array(), c.to_array()]);
        self.triangles.push([i, i + 1, i + 2]);
        self.material_ids.push(material);
    }

    fn indexed(&mut self, t: [u32; 3], material: u32) {
        self.triangles.push(t);
        self.material_ids.push(material);
    }
}

trait BuilderExt {
    fn tri(&mut self, a: Vec3, b: Vec3, c: Vec3, material: u32);
    fn indexed(&mut self, t: [u32; 3], material: u32);
}

/// Zero-area triangles of every kind (collinear, two corners repeated, all three repeated,
/// repeated indices) in each material of the busy box plus an emitter, strewn through the
/// box where the camera, the lights and the light paths pass. Dyadic coordinates, so that the
/// collinear ones are collinear in f32 too (0.1-steps round to slivers of ~1e-8 m², which are
/// real triangles and emit).
fn add_degenerate(b: &mut Builder) {
    b.material(lambert("degenerate light", 0.5, 50.0));
    for (k, m) in (0..b.materials.len() as u32).enumerate() {
        let c = Vec3::new(-0.75 + 0.125 * k as f32, -0.5 + 0.0625 * k as f32, 0.25 + 0.125 * k as f32);
        let v = Vec3::new(0.25, 0.125, 0.0625);
        b.tri(c, c + v, c + 2.0 * v, m);
        b.tri(c, c, c + Vec3::new(0.0, 0.5, 0.5), m);
        b.tri(c, c, c, m);
        let i = b.positions.len() as u32 - 1;
        b.indexed([i, i, i - 1], m);
    }
}

/// Degenerate triangles are neither emitters (their area is zero) nor hit, so the image with
/// them is the image without them, pixel for pixel with the same seed: their prims come
/// after the others, so no index, light or random stream moves.
#[test]
fn degenerate_triangles_change_nothing() {
    let plain = busy_box().build(cornell_camera());
    let mut b = busy_box();
    add_degenerate(&mut b);
    let strewn = b.build(cornell_camera());
    assert_eq!(strewn.triangles.len(), plain.triangles.len() + 32);
    let (plain_scene, strewn_scene) = (build(plain.clone()), build(strewn.clone()));
    assert_eq!(strewn_scene.emitters.len(), plain_scene.emitters.len(), "a zero-area triangle became an emitter");
    assert_eq!(strewn_scene.bounds_radius, plain_scene.bounds_radius);
    for kind in BOTH {
        let a = raw(&plain_scene, kind, (16, 16), 4, 8, few_photons(), 13);
        let d = raw(&strewn_scene, kind, (16, 16), 4, 8, few_photons(), 13);
        let differ = a.image().iter().zip(d.image()).filter(|(x, y)| *x != y).count();
        assert_eq!(differ, 0, "{kind:?}: {differ} pixels differ");
    }
}

/// Triangles of 1e-12 m² and of 1e12 m² in one scene (a ground 1400 km across under the box, a
/// speck of light and a speck of mirror inside), two coplanar quads of different materials
/// on the floor and the back wall, and shells of two parallel quads 1e-6 m apart (glass and
/// diffuse, in the spawn offset's range: 4e-6 of the coordinates): every estimate finite and
/// non-negative, and light still arrives.
#[test]
fn huge_tiny_coincident_and_paper_thin_geometry_renders_finite() {
    let mut b = busy_box();
    let (white, mirror) = (0, b.material(mirror_material(0.9)));
    let glossy = b.material(layered("coincident glossy", vec![reflect(0.7, Vec3::new(0.2, 0.4, 0.9))], Vec3::ZERO));
    let speck = b.material(lambert("speck", 0.0, 1e6));
    let thin_glass = b.material(glass(1.0, 1.5));
    // Legs of √2·1e6 m and √2·1e-6 m: areas 1e12 and 1e-12 m².
    let big = 2f32.sqrt() * 1e6;
    b.tri(
        Vec3::new(-big / 2.0, -big / 2.0, -1e-3),
        Vec3::new(big / 2.0, -big / 2.0, -1e-3),
        Vec3::new(-big / 2.0, big / 2.0, -1e-3),
        white,
    );
    let small = 2f32.sqrt() * 1e-6;
    for (c, m) in [(Vec3::new(0.1, -0.2, 1.2), speck), (Vec3::new(-0.2, 0.1, 0.9), mirror)] {
        b.tri(c, c + Vec3::X * small, c + Vec3::Z * small, m);
    }
    b.quad(Vec3::new(0.3, 0.2, 0.0), Vec3::X * 0.4, Vec3::Y * 0.4, glossy);
    b.quad(Vec3::new(-0.3, 1.0, 1.0), Vec3::Z * 0.5, Vec3::X * 0.5, mirror);
    for (z, m) in [(1.4f32, thin_glass), (0.7, white)] {
        let c = Vec3::new(-0.4, -0.4, z);
        b.quad(c, Vec3::X * 0.3, Vec3::Y * 0.3, m);
        b.quad(c + Vec3::Z * 1e-6, Vec3::Y * 0.3, Vec3::X * 0.3, m);
    }
    let mut camera = cornell_camera();
    camera.clip_end = 1e7;
    let scene = build(b.build(camera));
    assert!(scene.bounds_radius > 9e5, "{}", scene.bounds_radius);
    for kind in BOTH {
        let r = raw(&scene, kind, (16, 16), 6, 8, few_photons(), 17);
        assert!(r.mean() > 0.05, "{kind:?}: {}", r.mean());
    }
}

// ---------------------------------------------------------------------------------------
// 6. VPLs next to receivers: the geometry term's 1/d² singularity.

/// The Cornell box with a point light and an emissive quad 1e-6 m off the back wall: eye
/// vertices a micrometre from a primary VPL (never clamped: G up to 1e12).
fn lamp_on_the_wall() -> SceneDesc {
    let mut b = cornell_box();
    let lamp = b.material(lambert("wall lamp", 0.0, 20.0));
    b.quad(Vec3::new(0.4, 1.0 - 1e-6, 1.2), Vec3::Z * 0.1, Vec3::X * 0.1, lamp);
    let mut desc = b.build(cornell_camera());
    desc.lights.push(point_light(Vec3::new(-0.4, 1.0 - 1e-6, 1.5), 30.0));
    desc
}

/// The Cornell box with a translucent lid over its floor, meeting it at 1e-3 rad along the
/// x axis (the apex through the origin, where coordinates are finest): eye vertices on the lid
/// and VPLs on the floor under it face each other α·y apart, 0.9 mm at the far end down to
/// nothing at the apex: G ≈ 1/d² up to 1e6 and beyond, far above the default bound of 33.
fn wedge() -> SceneDesc {
    let mut b = cornell_box();
    let lid = b.material(layered(
        "translucent lid",
        vec![
            dial::Layer { kind: dial::LayerKind::Reflect, kappa: 0.0, color: Vec3::splat(0.5), ior: 1.5, weight: 0.4, fresnel: false },
            dial::Layer { kind: dial::LayerKind::Transmit, kappa: 0.0, color: Vec3::splat(0.9), ior: 1.5, weight: 1.0, fresnel: false },
        ],
        Vec3::ZERO,
    ));
    let alpha = 1e-3f32;
    let rise = Vec3::new(0.0, alpha.cos(), alpha.sin());
    b.quad(rise * 0.45, rise * 0.45, Vec3::X * 0.9, lid);
    b.build(cornell_camera())
}

/// Finite and non-negative with the default clamp without and with bias compensation (which adds back
/// 1 - bound/G of every clamped connection, recursively), and with clamp_distance 0 (no
/// clamp), for both singular scenes; `path` too.
#[test]
fn vpls_a_micrometre_from_their_receivers_stay_finite() {
    let default = DialSettings { bias_compensation: false, ..DialSettings::default() };
    let settings = [
        default,
        DialSettings { bias_compensation: true, ..default },
        DialSettings { clamp_distance: 0.0, ..default },
        DialSettings { clamp_distance: 0.0, bias_compensation: true, ..default },
    ];
    for (name, desc) in [("lamp on the wall", lamp_on_the_wall()), ("wedge", wedge())] {
        let scene = build(desc);
        let path = raw(&scene, IntegratorKind::Path, (16, 16), 8, 8, default, 19);
        let means: Vec<f64> = settings.iter().map(|&dial| raw(&scene, IntegratorKind::Dial, (16, 16), 8, 8, dial, 19).mean()).collect();
        eprintln!("{name}: path {} ± {}, dial {means:?}", path.mean(), path.error());
        assert!(path.mean() > 0.05 && means.iter().all(|&m| m > 0.05), "{name}: {means:?}");
        if name == "wedge" {
            // Same seed: the clamp and the compensation did act on this scene.
            assert!(means[2] > means[0] && means[1] > means[0], "{name}: {means:?}");
        }
    }
}

// ---------------------------------------------------------------------------------------
// 7. Caustic bins from ray differentials that explode or vanish.

/// A floor seen at 89.9° from its normal, with a glass sphere and a light on it far ahead:
/// the footprint of half a pixel stretches by 1/cos θ ≈ 600 along the view.
fn grazing_floor() -> SceneDesc {
    let mut b = Builder::default();
    let floor = b.material(lambert("floor", 0.8, 0.0));
    let glass = b.material(glass(1.0, 1.5));
    let light = b.material(lambert("light", 0.0, 50.0));
    b.quad(Vec3::new(0.0, 50.0, 0.0), Vec3::X * 50.0, Vec3::Y * 50.0, floor);
    b.sphere(Vec3::new(0.0, 40.0, 1.0), 1.0, 2, glass);
    b.quad(Vec3::new(0.0, 36.0, 3.0), Vec3::Y * 0.5, Vec3::X * 0.5, light);
    let eye = Vec3::new(0.0, 0.0, 0.05);
    let mut camera = look_at(eye, eye + Vec3::new(0.0, 1.0, -(0.1f32.to_radians()).tan()));
    camera.lens = 200.0;
    camera.clip_start = 0.0;
    b.build(camera)
}

/// A diffuse sphere and a light between two parallel mirrors, the camera looking at one at
/// a slant: paths of dozens of specular bounces, whose differentials grow each time.
fn facing_mirrors() -> SceneDesc {
    let mut b = Builder::default();
    let mirror = b.material(mirror_material(0.98));
    let white = b.material(lambert("white", 0.8, 0.0));
    let light = b.material(lambert("light", 0.0, 20.0));
    let glass = b.material(glass(1.0, 1.5));
    b.quad(Vec3::new(0.0, 1.0, 1.0), Vec3::Z * 2.0, Vec3::X * 4.0, mirror);
    b.quad(Vec3::new(0.0, -1.0, 1.0), Vec3::X * 4.0, Vec3::Z * 2.0, mirror);
    b.quad(Vec3::new(0.0, 0.0, 0.0), Vec3::X * 4.0, Vec3::Y * 1.0, white);
    b.sphere(Vec3::new(0.5, 0.2, 0.5), 0.3, 2, white);
    b.sphere(Vec3::new(-0.5, -0.3, 0.4), 0.3, 2, glass);
    b.quad(Vec3::new(0.0, 0.0, 2.0), Vec3::Y * 0.3, Vec3::X * 0.3, light);
    let mut camera = look_at(Vec3::new(-1.5, -0.9, 1.0), Vec3::new(1.0, 1.0, 0.8));
    camera.clip_start = 0.0;
    b.build(camera)
}

/// Ten glass plates 1 cm thick and 2 cm apart over a diffuse floor, lit and seen from above:
/// photons and eye paths through twenty interfaces.
fn glass_stack() -> SceneDesc {
    let mut b = Builder::default();
    let floor = b.material(lambert("floor", 0.8, 0.0));
    let glass = b.material(glass(1.0, 1.5));
    let light = b.material(lambert("light", 0.0, 30.0));
    b.quad(Vec3::ZERO, Vec3::X * 2.0, Vec3::Y * 2.0, floor);
    for k in 0..10 {
        let z = 0.1 + 0.03 * k as f32;
        b.quad(Vec3::new(0.0, 0.0, z), Vec3::Y * 0.6, Vec3::X * 0.6, glass);
        b.quad(Vec3::new(0.0, 0.0, z + 0.01), Vec3::X * 0.6, Vec3::Y * 0.6, glass);
    }
    b.quad(Vec3::new(0.3, 0.0, 1.5), Vec3::Y * 0.1, Vec3::X * 0.1, light);
    let mut camera = look_at(Vec3::new(0.0, -0.3, 1.8), Vec3::new(0.0, 0.0, 0.0));
    camera.clip_start = 0.0;
    b.build(camera)
}

/// Every eye vertex's bin radius is finite, positive and inside the clamps of
/// `eye_paths::clamp_radius` (1e-6 to 1e-2 of the scene's radius), and the images are finite
/// and non-negative with the photons landing: the caustic histogram (or its specular-gathering
/// share behind the glass) received light.
#[test]
fn caustic_bins_stay_finite_at_grazing_view_and_after_many_specular_bounces() {
    for (name, desc, max_bounces) in
        [("grazing floor", grazing_floor(), 12), ("facing mirrors", facing_mirrors(), 64), ("glass stack", glass_stack(), 48)]
    {
        let scene = build(desc);
        let size = scene.bounds_radius;
        let (mut vertices, mut specular, mut at_floor, mut at_ceiling) = (0, 0, 0, 0);
        for pass in 0..4 {
            let eye = eye_paths::trace(&scene, &ctx(32, 32, pass, max_bounces, 23));
            for v in &eye.vertices {
                assert!(
                    v.radius.is_finite() && v.radius >= 1e-6 * size * 0.999 && v.radius <= 1e-2 * size * 1.001,
                    "{name}: radius {} at {}",
                    v.radius,
                    v.sp.p
                );
                assert!(v.throughput.is_finite() && v.throughput.min_element() >= 0.0, "{name}: throughput {}", v.throughput);
                vertices += 1;
                specular += v.specular as u32;
                at_floor += (v.radius <= 1e-6 * size * 1.001) as u32;
                at_ceiling += (v.radius >= 1e-2 * size * 0.999) as u32;
            }
        }
        eprintln!("{name}: {vertices} vertices, {specular} behind specular bounces, {at_floor} at the smallest radius, {at_ceiling} at the largest");
        assert!(vertices > 500 && specular > 100, "{name}: {vertices} vertices, {specular} specular");
        let r = raw(&scene, IntegratorKind::Dial, (16, 16), 4, max_bounces, few_photons(), 23);
        let caustic = r.technique_sum(Technique::Caustic) + r.technique_sum(Technique::SpecularGathering);
        assert!(r.mean() > 0.0 && caustic > 0.0, "{name}: mean {}, caustic and specular gathering {caustic}", r.mean());
        raw(&scene, IntegratorKind::Path, (16, 16), 4, max_bounces, few_photons(), 23);
    }
}

// ---------------------------------------------------------------------------------------
// 8. Resolutions, pass counts, techniques switched off.

fn session(desc: SceneDesc, settings: RenderSettings) -> Session {
    let mut s = Session::new(Arc::new(build(desc)), settings).unwrap();
    s.start().unwrap();
    assert!(s.wait(None).unwrap());
    s
}

/// 1×1, 3×7 and 7×3 render with both integrators, in one pass (no second half yet: no noise
/// estimate) and in a few; the odd sizes exercise the culling probes' Halton pixels and the
/// 8×8 gathering tiles at their edges.
#[test]
fn one_pixel_and_odd_resolutions_render_with_both_integrators() {
    let desc = busy_box().build(cornell_camera());
    let scene = build(desc.clone());
    for (w, h) in [(1, 1), (3, 7), (7, 3)] {
        for kind in BOTH {
            for passes in [1, 3] {
                let s = session(
                    desc.clone(),
                    RenderSettings { max_passes: passes, seed: 29, dial: few_photons(), ..RenderSettings::new(w, h, kind) },
                );
                let stats = s.stats();
                assert_eq!((stats.passes, stats.rejected_samples, stats.noise.is_some()), (passes, 0, passes > 1), "{kind:?} {w}×{h}");
                let image = s.image_rgba();
                assert!(image.len() == (w * h * 4) as usize && image.iter().all(|c| c.is_finite() && *c >= 0.0), "{kind:?} {w}×{h}");
            }
            raw(&scene, kind, (w, h), 3, 8, few_photons(), 29);
        }
    }
}

/// 10 000 passes of a 4×4 image run in the session loop with both integrators, and the film's
/// f32 half-sums keep the mean: it matches the mean of the same passes added in f64 (the
/// rounding of 5000 additions is about 5000 × 6e-8 = 3e-4 at worst).
#[test]
fn ten_thousand_passes_on_a_four_pixel_square_image() {
    let desc = cornell_box().build(cornell_camera());
    let scene = build(desc.clone());
    let mut means = Vec::new();
    for kind in BOTH {
        let r = raw(&scene, kind, (4, 4), 10_000, 8, DialSettings::default(), 31);
        let film_mean = r.film.mean().iter().map(|c| c.element_sum() as f64).sum::<f64>() / 48.0;
        assert!((film_mean - r.mean()).abs() <= 1e-4 * r.mean(), "{kind:?}: film {film_mean} vs f64 {}", r.mean());
        let s = session(desc.clone(), RenderSettings { max_passes: 10_000, seed: 31, max_bounces: 8, ..RenderSettings::new(4, 4, kind) });
        let stats = s.stats();
        assert_eq!((stats.passes, stats.rejected_samples), (10_000, 0));
        // The session renders the same passes: the same image.
        assert_eq!(s.with_film(|f| f.mean()), r.film.mean(), "{kind:?}");
        means.push(r);
    }
    // The diffuse box: dial's clamp keeps 1.4 % of the light (partition.rs measured the image
    // mean 1.4 % low without compensation); 3 % plus 5 σ.
    assert_means_agree("dial vs path, 10 000 passes at 4×4", &means[1], &means[0], 5.0, 0.03);
}

/// `vpl_paths` 0 is valid: no primary VPL, so no VPL light, no gathering behind specular
/// paths and, since photons leave the primaries, no caustics: only ES*L (Direct) remains,
/// bit for bit what a normal render with the same seed has as its Direct part (eye paths have
/// their own random streams). On a scene whose diffuse surfaces are black (only the emitter
/// and its mirror images light the view), that is the whole image.
#[test]
fn zero_vpl_paths_leave_the_direct_light_only() {
    let none = DialSettings { vpl_paths: 0, ..few_photons() };
    assert!(none.validate().is_ok());
    let box_scene = build(busy_box().build(cornell_camera()));
    let normal = raw(&box_scene, IntegratorKind::Dial, (16, 16), 4, 8, few_photons(), 37);
    let without = raw(&box_scene, IntegratorKind::Dial, (16, 16), 4, 8, none, 37);
    assert!(normal.technique_sum(Technique::Vpl) > 0.0 && normal.technique_sum(Technique::Caustic) > 0.0);
    for t in [Technique::Vpl, Technique::SpecularGathering, Technique::Caustic] {
        assert_eq!(without.technique_sum(t), 0.0, "{t:?}");
    }
    assert_eq!(without.stats.ppgi.photons_emitted, 0);
    let direct = |r: &Raw| r.film.part_rgba(Technique::Direct.part()).unwrap();
    assert_eq!(direct(&without), direct(&normal));
    // The total and the part are summed separately, so they may differ in the last bit.
    for (total, part) in without.film.rgba().iter().zip(direct(&normal)) {
        assert!((total - part).abs() <= 1e-6 * part.abs(), "{total} vs {part}");
    }

    let mut b = Builder::default();
    let black = b.material(lambert("black", 0.0, 0.0));
    let mirror = b.material(mirror_material(0.9));
    let light = b.material(lambert("light", 0.0, 12.0));
    b.quad(Vec3::ZERO, Vec3::X * 2.0, Vec3::Y * 2.0, black);
    b.quad(Vec3::new(0.0, 1.0, 1.0), Vec3::Z, Vec3::X, black);
    b.sphere(Vec3::new(0.0, 0.0, 0.5), 0.5, 3, mirror);
    b.quad(Vec3::new(0.0, -0.5, 1.8), Vec3::Y * 0.3, Vec3::X * 0.3, light);
    let dark = build(b.build(cornell_camera()));
    let normal = raw(&dark, IntegratorKind::Dial, (16, 16), 4, 8, few_photons(), 37);
    let without = raw(&dark, IntegratorKind::Dial, (16, 16), 4, 8, none, 37);
    assert!(normal.mean() > 0.01 && normal.stats.ppgi.photons_traced > 0);
    assert_eq!(without.film.rgba(), normal.film.rgba());
}

/// `photons` 0 is valid and turns the caustic histogram off (stats: it never ran); where no
/// photon could deposit anyway (a mirror under a table, in the point light's shadow, so no
/// photon meets a specular surface first) the image is bit for bit the normal render's with
/// the same seed, whose photons were traced and all ended at a diffuse first hit.
#[test]
fn zero_photons_turn_the_caustics_off() {
    let none = DialSettings { photons_per_pixel: 0.0, ..DialSettings::default() };
    assert!(none.validate().is_ok());
    let busy = build(busy_box().build(cornell_camera()));
    let without = raw(&busy, IntegratorKind::Dial, (16, 16), 4, 8, none, 41);
    assert!(!without.stats.ppgi.caustics_ran && without.technique_sum(Technique::Caustic) == 0.0 && without.mean() > 0.05);

    let mut b = cornell_box();
    let mirror = b.material(mirror_material(0.9));
    b.quad(Vec3::new(0.0, 0.0, 0.001), Vec3::X * 0.3, Vec3::Y * 0.3, mirror);
    b.quad(Vec3::new(0.0, 0.0, 0.5), Vec3::X * 0.4, Vec3::Y * 0.4, 0);
    let mut desc = b.build(cornell_camera());
    for m in &mut desc.materials {
        m.emission = Vec3::ZERO;
    }
    desc.lights.push(point_light(Vec3::new(0.0, 0.0, 1.9), 60.0));
    let shaded = build(desc);
    // Direct caustics only: the surface VPLs' photons (indirect caustics) do find the mirror.
    let direct_only = DialSettings { indirect_caustic_depth: 0, ..DialSettings::default() };
    let normal = raw(&shaded, IntegratorKind::Dial, (16, 16), 4, 8, direct_only, 41);
    let without = raw(&shaded, IntegratorKind::Dial, (16, 16), 4, 8, DialSettings { photons_per_pixel: 0.0, ..direct_only }, 41);
    assert!(normal.stats.ppgi.caustics_ran && normal.stats.ppgi.photons_emitted > 0 && normal.mean() > 0.01);
    assert_eq!(normal.stats.ppgi.photons_stored, 0);
    assert_eq!(without.film.rgba(), normal.film.rgba());
}

// ---------------------------------------------------------------------------------------
// 9. The white furnace: albedo exactly 1.

/// Inside a closed sphere of albedo 1 whose walls emit Le, the Neumann series diverges and
/// only the bounce cap keeps the radiance finite: Le · (number of terms). Both integrators
/// count the same way. `path` (path.rs) adds emission at vertices 0 ..= N + 1 for
/// max_bounces N (it scatters at the camera hit and at N more vertices, and the last ray's
/// hit adds its emission), so light of 0 to N + 1 bounces: Le · (N + 2). `dial` adds the
/// emission seen (0 bounces), the primary VPLs (1), and surface VPLs of light depth 1 ..= N
/// (vpl.rs: a VPL at depth k ends a path of k + 1 scattering vertices), so again
/// Le · (N + 2). In a sphere G = 1/(4R²) between any two points (up to the facets of the
/// icosphere near their shared edges), below the default bound 1/(0.1 R)², so the clamp
/// does not act and dial is unbiased; Russian roulette (both integrators') must not bias it.
#[test]
fn white_furnace_converges_to_the_bounce_capped_series() {
    let (p, t) = icosphere(3, 1.0);
    let n = t.len();
    let scene = build(scene(p, t, vec![0; n], vec![lambert("white", 1.0, 1.0)], look_at(Vec3::ZERO, Vec3::new(1.0, 0.3, 0.2))));
    for max_bounces in [4u32, 8] {
        let truth = (max_bounces + 2) as f64;
        for kind in BOTH {
            let passes = if kind == IntegratorKind::Dial { 512 } else { 64 };
            let r = raw(&scene, kind, (16, 16), passes, max_bounces, DialSettings::default(), 43);
            let (mean, error) = (r.mean(), r.error());
            eprintln!("{kind:?} N = {max_bounces}: {mean:.4} ± {error:.4} (truth {truth})");
            // 5 standard errors of the mean over 64 independent passes (a false alarm of
            // 6e-7); N + 1 or N + 3 terms would be off by 1/(N + 2) = 10 to 17 %.
            assert!((mean - truth).abs() < 5.0 * error + 1e-4 * truth, "{kind:?} N = {max_bounces}: {mean} ± {error}, truth {truth}");
        }
    }
}

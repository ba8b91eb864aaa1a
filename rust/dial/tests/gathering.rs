//! Gathering computes its connections to Lambertian surface VPLs in arrays across a run of
//! eye vertices (integrator/ppgi/gathering.rs); those must be the connections `vpl::connect_surface`
//! (and `vpl::connect_primary` for emitter samples) compute one by one, on Lambertian scenes and where direction-dependent diffuse BSDFs send
//! some vertices and VPLs down the general path.
mod common;
use common::*;
use dial::emitter::EmissionPoint;
use dial::emitter::{LightDesc, LightShape};
use dial::integrator::ppgi::gathering::{connect_run, GATHER_RUN};
use dial::integrator::ppgi::vpl::{PrimaryVpl, ShadowTarget};
use dial::integrator::ppgi::{direct_mis, eye_paths, vpl};
use dial::integrator::PassContext;
use dial::material::Layer;
use dial::Scene;
use glam::Vec3;

/// Relative tolerance between a connection in the arrays and one by one. They differ in the
/// order of operations only (d·n/|d| against (d/|d|)·n; the glossy form's dot products in
/// world space against the local frame's): ~1e-7 of each cosine. The GGX form takes sin²θh
/// as a difference of squares, which loses digits next to the peak of a lobe: by up to
/// 1/α² ≈ 130 for a diffuse-class lobe (κ ≤ 0.2, α ≥ 0.088): a few ulps of each cosine
/// (~2e-7 to 1e-6 after the products) become 3e-5 to 1.3e-4 (1.36e-4 seen on one pair).
fn tolerance(scene: &Scene, v: &eye_paths::EyeVertex) -> f32 {
    if v.shading(scene).glossy_form().is_some() {
        3e-4
    } else {
        1e-5
    }
}

/// Absolute slack for values far below anything a pixel shows (denormals in either form).
const TINY: f32 = 1e-30;

/// Returns the lit pairs, those the clamp bounds, the connections to sphere lights and those
/// to sun and world samples.
fn assert_arrays_match_connect_surface(scene: &Scene) -> (u32, u32, u32, u32) {
    let ctx = PassContext { width: 32, height: 32, seed: 5, pass: 2, max_bounces: 8, sampling: Default::default() };
    let eye = eye_paths::trace(scene, &ctx);
    let vpls = vpl::generate(scene, &ctx, 32);
    let prepared = vpl::prepare(scene, &vpls);
    assert!(eye.vertices.len() > 200 && prepared.len() > 5, "{} vertices, {} VPLs", eye.vertices.len(), prepared.len());
    // A wide clamp (0.3 of the radius), so some pairs of a 32² pass fall inside it.
    let g_bound = vpl::geometry_bound(scene, 0.3);
    let (mut lit, mut clamped, mut points, mut directional) = (0, 0, 0, 0);
    for run in eye.vertices.chunks(GATHER_RUN) {
        let connections = connect_run(scene, run, &vpls, &prepared, g_bound, &ctx);
        // Emitter samples: of the box's emissive quad, and of point and spot lights where the
        // scene has them. The value does not depend on the disc point a sphere light's shadow
        // ray aims at; that point must lie on the disc facing the vertex.
        for (j, p) in vpls.primaries.iter().enumerate() {
            for (i, v) in run.iter().enumerate() {
                let connection = connections.primaries[j * run.len() + i];
                let got = connection.map_or(Vec3::ZERO, |c| c.value);
                // With extended emitters the arrays' values carry the MIS weight against the
                // vertex's BSDF sample (`direct_mis`), worked out one by one here.
                let weight = if direct_mis::applies(scene) { direct_mis::primary_weight(&v.shading(scene), p, vpls.paths) } else { 1.0 };
                let expected = vpl::connect_primary(&v.shading(scene), p, glam::Vec2::ZERO)
                    .map_or(Vec3::ZERO, |c| c.value * weight / vpls.paths as f32);
                assert!(
                    (got - expected).abs().max_element() <= tolerance(scene, v) * expected.abs().max_element() + TINY,
                    "vertex {i}, primary {j}: {got} vs {expected}"
                );
                lit += (expected != Vec3::ZERO) as u32;
                directional += (expected != Vec3::ZERO && matches!(p, PrimaryVpl::Emitter(EmissionPoint::Directional { .. }))) as u32;
                if let (Some(c), PrimaryVpl::Emitter(EmissionPoint::Point { p: centre, radius, .. })) = (connection, p) {
                    let ShadowTarget::Point { p: target, .. } = c.target else { panic!("{:?}", c.target) };
                    let (offset, wi) = (target - *centre, (*centre - v.sp.p).normalize());
                    assert!(
                        offset.length() <= radius * 1.0001 && offset.dot(wi).abs() <= 1e-4 * radius.max(1e-3),
                        "{offset} on a disc of {radius} facing {wi}"
                    );
                    points += (*radius > 0.0) as u32;
                }
            }
        }
        for (j, p) in prepared.iter().enumerate() {
            for (i, v) in run.iter().enumerate() {
                let got = connections.surface_value(j, i);
                let expected = vpl::connect_surface(&v.shading(scene), p, g_bound).map_or(Vec3::ZERO, |c| c.value);
                let tolerance = tolerance(scene, v) * expected.abs().max_element() + TINY;
                assert!((got - expected).abs().max_element() <= tolerance, "vertex {i}, VPL {j}: {got} vs {expected}");
                lit += (expected != Vec3::ZERO) as u32;
                let g = (p.vpl.sp.p - v.sp.p).length_squared().recip();
                clamped += (expected != Vec3::ZERO && g > g_bound) as u32;
            }
        }
    }
    (lit, clamped, points, directional)
}

#[test]
fn the_arrays_compute_what_connect_surface_does_in_a_lambertian_box() {
    let mut b = cornell_box();
    let white = b.material(lambert("block", 0.7, 0.0));
    b.quad(Vec3::new(0.3, 0.3, 0.5), Vec3::new(0.3, 0.0, 0.0), Vec3::new(0.0, 0.0, 0.5), white);
    let (lit, clamped, _, _) = assert_arrays_match_connect_surface(&Scene::build(b.build(cornell_camera())).unwrap());
    // Both kinds were compared: lit pairs, and pairs whose geometry term the clamp bounds.
    assert!(lit > 10_000 && clamped > 0, "{lit} lit pairs, {clamped} clamped");
}

/// The Cornell box with three spheres whose diffuse layers are not Lambertian: a κ = 0.1
/// reflect layer (a rough metal) and a Fresnel κ = 0.05 coat over a Lambertian base (paint),
/// both the arrays' glossy form; and two glossy lobes (a coat over a rough metal), the
/// general path.
fn glossy_spheres_box() -> Builder {
    let mut b = cornell_box();
    let rough = b.material(layered("rough", vec![reflect(0.1, Vec3::new(0.6, 0.6, 0.5))], Vec3::ZERO));
    let coat = |kappa| Layer { fresnel: true, ..reflect(kappa, Vec3::ONE) };
    let paint = b.material(layered("paint", vec![coat(0.05), reflect(0.0, Vec3::new(0.7, 0.2, 0.2))], Vec3::ZERO));
    let coated_metal = b.material(layered("coated metal", vec![coat(0.12), reflect(0.15, Vec3::new(0.9, 0.7, 0.3))], Vec3::ZERO));
    b.sphere(Vec3::new(0.2, 0.2, 0.5), 0.5, 2, rough);
    b.sphere(Vec3::new(-0.5, -0.3, 0.3), 0.3, 2, paint);
    b.sphere(Vec3::new(0.5, -0.5, 0.25), 0.25, 2, coated_metal);
    b
}

#[test]
fn direction_dependent_diffuse_bsdfs_take_the_glossy_arrays_or_the_general_path_and_agree() {
    let scene = Scene::build(glossy_spheres_box().build(cornell_camera())).unwrap();
    let (lit, _, _, _) = assert_arrays_match_connect_surface(&scene);
    assert!(lit > 10_000, "{lit} lit pairs");
    // Each kind of receiver was among the compared vertices.
    let ctx = PassContext { width: 32, height: 32, seed: 5, pass: 2, max_bounces: 8, sampling: Default::default() };
    let (mut glossy, mut lambertian_part, mut general) = (0, 0, 0);
    for v in eye_paths::trace(&scene, &ctx).vertices {
        let shading = v.shading(&scene);
        match (shading.constant_by_side(), shading.glossy_form()) {
            (None, Some(form)) => (glossy, lambertian_part) = (glossy + 1, lambertian_part + (form.lambertian != Vec3::ZERO) as u32),
            (None, None) => general += 1,
            _ => {}
        }
    }
    assert!(
        glossy > 20 && lambertian_part > 10 && general > 10,
        "{glossy} glossy-form vertices ({lambertian_part} with a Lambertian part), {general} general"
    );
}

fn sphere_light(shape: LightShape, watts: f32, position: Vec3) -> LightDesc {
    LightDesc { shape, power: Vec3::splat(watts), position, direction: Vec3::NEG_Z, axis_u: Vec3::X, axis_v: Vec3::Y }
}

#[test]
fn point_and_spot_lights_take_the_arrays_too_and_agree() {
    // Soft and hard falloff, blended and hard spot cones that leave part of the box dark, and
    // the rough sphere so some vertices take the general path.
    let mut b = cornell_box();
    let rough = b.material(layered("rough", vec![reflect(0.1, Vec3::new(0.6, 0.6, 0.5))], Vec3::ZERO));
    b.sphere(Vec3::new(0.2, 0.2, 0.5), 0.5, 2, rough);
    let mut desc = b.build(cornell_camera());
    desc.lights.push(sphere_light(LightShape::Point { radius: 0.1, soft_falloff: true }, 30.0, Vec3::new(-0.5, 0.0, 1.5)));
    desc.lights.push(sphere_light(LightShape::Point { radius: 0.0, soft_falloff: false }, 10.0, Vec3::new(0.5, 0.3, 1.2)));
    desc.lights.push(sphere_light(
        LightShape::Spot { radius: 0.05, spot_size: 1.0, blend: 0.3, soft_falloff: true },
        60.0,
        Vec3::new(0.0, 0.0, 1.8),
    ));
    // A hard-edged spot (blend 0: the mask is 1 inside the cone) of a true point.
    desc.lights.push(sphere_light(
        LightShape::Spot { radius: 0.0, spot_size: 0.8, blend: 0.0, soft_falloff: false },
        40.0,
        Vec3::new(0.4, -0.2, 1.7),
    ));
    let scene = Scene::build(desc).unwrap();
    let (lit, _, points, _) = assert_arrays_match_connect_surface(&scene);
    assert!(lit > 10_000 && points > 1_000, "{lit} lit pairs, {points} to sphere lights");
}

#[test]
fn suns_and_the_world_take_the_arrays_too_and_agree() {
    // A sun and the world (sampled as directions) on Lambertian walls and the glossy spheres.
    let mut desc = glossy_spheres_box().build(cornell_camera());
    desc.lights.push(LightDesc {
        shape: LightShape::Sun { angle: 0.05 },
        power: Vec3::splat(3.0),
        position: Vec3::ZERO,
        direction: Vec3::new(0.3, 0.8, -1.0).normalize(),
        axis_u: Vec3::X,
        axis_v: Vec3::Y,
    });
    desc.world = Some(Vec3::new(0.1, 0.2, 0.3));
    let (lit, _, _, directional) = assert_arrays_match_connect_surface(&Scene::build(desc).unwrap());
    assert!(lit > 10_000 && directional > 1_000, "{lit} lit pairs, {directional} to sun and world samples");
}

#[test]
fn a_vertex_at_a_point_lights_centre_gets_no_connection_on_either_path() {
    // Both the arrays (direction-free BSDFs) and connect_primary must give none: there is no
    // direction to the light. A translucent material responds from both sides, so without
    // the check connect_primary gave it a NaN value (0/0), which drops the pixel's pass.
    let mut b = cornell_box();
    let rough = b.material(layered("rough", vec![reflect(0.1, Vec3::new(0.6, 0.6, 0.5))], Vec3::ZERO));
    let translucent =
        dial::Layer { kind: dial::LayerKind::Transmit, kappa: 0.0, color: Vec3::splat(0.5), ior: 1.5, weight: 1.0, fresnel: false };
    let translucent = b.material(layered("translucent", vec![translucent], Vec3::ZERO));
    let scene = Scene::build(b.build(cornell_camera())).unwrap();
    let centre = Vec3::new(0.0, 0.0, 1.0);
    let light =
        PrimaryVpl::Emitter(EmissionPoint::Point { p: centre, radius: 0.1, soft: true, intensity: Vec3::splat(5.0), spot: None, light: 0 });
    for material in [0, rough, translucent] {
        let sp = dial::scene::SurfacePoint { p: centre, ng: Vec3::Z, ns: Vec3::Z, prim: 0, material, offset: 1e-4, b1: 0.0, b2: 0.0 };
        let v = eye_paths::EyeVertex {
            pixel: 0,
            sp,
            wo: Vec3::Z,
            throughput: Vec3::ONE,
            radius: 0.01,
            specular: false,
            spectrum: Default::default(),
            footprint: Default::default(),
        };
        assert!(vpl::connect_primary(&v.shading(&scene), &light, glam::Vec2::new(0.3, 0.7)).is_none(), "material {material}");
        let ctx = PassContext { width: 1, height: 1, seed: 1, pass: 0, max_bounces: 8, sampling: Default::default() };
        let vpls = vpl::Vpls { primaries: vec![light], paths: 1, ..Default::default() };
        let connections = connect_run(&scene, std::slice::from_ref(&v), &vpls, &[], 1.0, &ctx);
        assert!(connections.primaries[0].is_none(), "material {material}: {:?}", connections.primaries[0]);
    }
}

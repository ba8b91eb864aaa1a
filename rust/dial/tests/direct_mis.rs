//! Direct light at glossy eye vertices, both ways `dial` makes it: per pixel by next-event
//! estimation (`ppgi::next_event`, the default) and from the primary VPLs with a BSDF sample
//! combined by MIS (`ppgi::direct_mis`, the paper's with Dial's MIS). The scene has direct light only (a convex glossy sphere under a
//! uniform world and beside an emissive quad that reflects nothing; `max_bounces` 0), so
//! `dial` and `path` estimate the same image: it must agree with `path`, and its error must
//! not be the heavy tail that 16 world directions a pass gave a glossy lobe before (the default
//! cube's: image means 0.94–1.43 of the reference over 12 seeds at 16 passes).
mod common;
use common::*;
use dial::film::PassImage;
use dial::integrator::{render_pass, PassContext};
use dial::{DialSettings, IntegratorKind, LayerKind, LightDesc, LightShape, Scene};
use glam::Vec3;

const SIZE: u32 = 24;

/// A plastic: a Fresnel-weighted Blinn-Phong lobe of κ `kappa` (diffuse-class, below the 0.2
/// threshold) over a Lambertian base, as the add-on maps a Principled BSDF (its default
/// roughness 0.5 gives κ 0.03), on a cube of flat faces under a dim world (0.05, the startup
/// file's). Lit by Blender's default 1000 W point light of radius 0.1, which takes nearly all
/// light paths (by power), so a world sample comes once in several passes carrying the world's
/// whole light; or by a wide emissive quad of the same power close above, which MIS weighs too.
fn glossy_cube_scene(kappa: f32, quad_lamp: bool) -> Scene {
    let mut b = Builder::default();
    let coat = dial::Layer { kind: LayerKind::Reflect, kappa, color: Vec3::ONE, ior: 1.5, weight: 1.0, fresnel: true };
    let plastic = b.material(layered("plastic", vec![coat, reflect(0.0, Vec3::splat(0.5))], Vec3::ZERO));
    for axis in [Vec3::X, Vec3::Y, Vec3::Z] {
        let (u, v) = (axis.any_orthonormal_vector(), axis.cross(axis.any_orthonormal_vector()));
        b.quad(axis, u, v, plastic);
        b.quad(-axis, v, u, plastic);
    }
    let lamp = Vec3::new(4.1, 1.0, 5.9);
    if quad_lamp {
        // A 2 m square 1.5 m above the cube, facing down (1000 W = radiance × area × π): near
        // and wide, so its samples' density and the lobes' are of a size and MIS shares them.
        // Hidden from camera rays (Ray Visibility > Camera off): the pixels compare the light on the cube.
        let mut light = lambert("light", 0.0, 1000.0 / (4.0 * std::f32::consts::PI));
        light.camera.visible = false;
        let light = b.material(light);
        b.quad(Vec3::new(0.0, 0.0, 2.5), Vec3::Y, Vec3::X, light);
    }
    let mut desc = b.build(look_at(Vec3::new(7.4, -6.9, 5.0), Vec3::ZERO));
    desc.world = Some(Vec3::splat(0.05));
    if !quad_lamp {
        desc.lights.push(LightDesc {
            shape: LightShape::Point { radius: 0.1, soft_falloff: true },
            power: Vec3::splat(1000.0),
            position: lamp,
            direction: Vec3::NEG_Z,
            axis_u: Vec3::X,
            axis_v: Vec3::Y,
        });
    }
    Scene::build(desc).unwrap()
}

/// The image means (over pixels and channels) of `seeds` renders of `passes` passes.
fn image_means(scene: &Scene, kind: IntegratorKind, settings: &DialSettings, passes: u32, seeds: u64) -> Vec<f64> {
    let n = (SIZE * SIZE) as usize;
    (0..seeds)
        .map(|seed| {
            let mut out = PassImage::new(n, 0);
            let mut sum = 0.0;
            for pass in 0..passes {
                let ctx = PassContext {
                    width: SIZE,
                    height: SIZE,
                    seed: 100 + seed,
                    pass: pass as u64,
                    max_bounces: 0,
                    sampling: Default::default(),
                };
                render_pass(kind, scene, &ctx, settings, &mut out);
                assert!(out.combined.iter().all(|c| c.is_finite() && c.min_element() >= 0.0));
                sum += out.combined.iter().map(|c| c.element_sum() as f64).sum::<f64>();
            }
            sum / (passes as usize * 3 * n) as f64
        })
        .collect()
}

fn mean_and_spread(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    (m, (x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt())
}

/// Dial's and path's image means over `seeds` independent renders: dial's mean, its spread
/// over seeds, path's spread, and the difference in standard errors of the difference.
fn compare(scene: &Scene, settings: &DialSettings, seeds: u64, passes: u32) -> (f64, f64, f64, f64) {
    let (dial_mean, dial_spread) = mean_and_spread(&image_means(scene, IntegratorKind::Dial, settings, passes, seeds));
    let (path_mean, path_spread) = mean_and_spread(&image_means(scene, IntegratorKind::Path, settings, passes, seeds));
    let sigma = ((dial_spread.powi(2) + path_spread.powi(2)) / seeds as f64).sqrt();
    let z = (dial_mean - path_mean) / sigma;
    eprintln!("dial {dial_mean:.5} (spread {dial_spread:.2e}), path {path_mean:.5} (spread {path_spread:.2e}), z {z:.2}");
    (dial_mean, dial_spread, path_spread, z)
}

/// Both ways of making direct light: per pixel (the default) and from the primary VPLs.
fn both_direct_lights() -> [DialSettings; 2] {
    [DialSettings::default(), DialSettings { next_event_direct: false, ..DialSettings::default() }]
}

#[test]
fn a_world_beside_a_bright_point_light_has_no_heavy_tail() {
    for settings in both_direct_lights() {
        let (_, dial_spread, path_spread, z) = compare(&glossy_cube_scene(0.03, false), &settings, 24, 16);
        // Same integrand, no clamp (primary VPLs are never clamped): only noise separates them.
        // 4 σ of the seeds' spread: a false alarm once in 16 000 runs.
        assert!(z.abs() < 4.0, "{z:.2} σ, per-pixel direct {}", settings.next_event_direct);
        // The tail: with primary VPLs and without the BSDF sample, the spread of dial's image
        // means over seeds was 28× path's here (4.8e-3 against 1.7e-4); with it they are level
        // (1.70e-4). Per pixel, dial's direct light is path's first vertex's.
        assert!(dial_spread < 1.5 * path_spread, "spread of image means: dial {dial_spread:.2e} vs path {path_spread:.2e}");
    }
}

#[test]
fn mis_weights_of_an_emissive_quad_and_a_sharp_lobe_keep_dial_equal_to_path() {
    // κ 0.15 (Blinn-Phong exponent 155): the BSDF sample takes most of the lobe's light from
    // the quad, the quad's samples most of the Lambertian base's; a wrong weight on either
    // side shows as a difference in the mean.
    for settings in both_direct_lights() {
        let (_, _, _, z) = compare(&glossy_cube_scene(0.15, true), &settings, 24, 16);
        assert!(z.abs() < 4.0, "{z:.2} σ, per-pixel direct {}", settings.next_event_direct);
    }
}

#[test]
fn per_pixel_direct_light_from_area_spot_and_sun_lights_equals_paths() {
    // Blender's light types that the pilot scenes above lack: a rectangle area light (found
    // by BSDF rays, `emission::add_analytic`), a spot of radius 0 (delta) and a sun of 2°.
    let scene_desc = |shape: LightShape, position: Vec3, power: f32| {
        let mut b = Builder::default();
        let grey = b.material(lambert("grey", 0.5, 0.0));
        b.quad(Vec3::ZERO, Vec3::X * 3.0, Vec3::Y * 3.0, grey);
        b.sphere(Vec3::new(0.0, 0.0, 0.6), 0.6, 2, grey);
        let mut desc = b.build(look_at(Vec3::new(3.0, -3.0, 2.5), Vec3::ZERO));
        desc.lights.push(LightDesc {
            shape,
            power: Vec3::splat(power),
            position,
            direction: Vec3::NEG_Z,
            axis_u: Vec3::X,
            axis_v: Vec3::Y,
        });
        Scene::build(desc).unwrap()
    };
    let scenes = [
        scene_desc(LightShape::Area { ellipse: false, size_u: 1.0, size_v: 0.5 }, Vec3::new(0.5, 0.0, 2.0), 200.0),
        scene_desc(LightShape::Spot { radius: 0.0, spot_size: 1.0, blend: 0.3, soft_falloff: false }, Vec3::new(0.0, 0.0, 3.0), 500.0),
        scene_desc(LightShape::Sun { angle: 2f32.to_radians() }, Vec3::ZERO, 3.0),
    ];
    for scene in &scenes {
        let (_, _, _, z) = compare(scene, &DialSettings::default(), 16, 16);
        // As above: the same integrand (max_bounces 0), so a z of 4 is a false alarm once in 16 000.
        assert!(z.abs() < 4.0, "{z:.2} σ");
    }
}

//! Analytic scenes for the reference integrator.
mod common;
use common::*;
#[allow(unused_imports)]
use dial::DialSettings;
use dial::{IntegratorKind, RenderSettings, Scene, Session};
use glam::Vec3;
use std::sync::Arc;

fn render(desc: dial::SceneDesc, passes: u32, size: u32, threads: usize, max_bounces: u32) -> Session {
    let scene = Arc::new(Scene::build(desc).unwrap());
    let settings =
        RenderSettings { seed: 7, max_passes: passes, threads, max_bounces, ..RenderSettings::new(size, size, IntegratorKind::Path) };
    let mut s = Session::new(scene, settings).unwrap();
    s.start().unwrap();
    assert!(s.wait(None).unwrap());
    s
}

/// Inside a closed sphere whose walls have albedo a and emit radiance Le uniformly, the
/// radiance everywhere is Le / (1 - a) (the Neumann series Le Σ aᵏ).
#[test]
fn furnace_sphere_converges_to_its_closed_form() {
    for albedo in [0.0f32, 0.5, 0.8] {
        let (p, t) = icosphere(3, 1.0);
        let n = t.len();
        let desc = scene(p, t, vec![0; n], vec![lambert("wall", albedo, 1.0)], look_at(Vec3::ZERO, Vec3::new(1.0, 0.3, 0.2)));
        let s = render(desc, 32, 16, 0, 1000);
        let pixels = s.with_film(|f| f.mean());
        let mean: f32 = pixels.iter().map(|c| c.x).sum::<f32>() / pixels.len() as f32;
        let halves = s.with_film(|f| f.halves()).unwrap();
        // Noise of the mean from the two independent halves: their difference has variance
        // 4·var(mean), so |mean - truth| < 5 σ fails by chance with probability < 1e-6.
        let diff: f32 = halves[0].iter().zip(&halves[1]).map(|(a, b)| a.x - b.x).sum::<f32>() / pixels.len() as f32;
        let per_pixel_var: f32 = halves[0].iter().zip(&halves[1]).map(|(a, b)| (a.x - b.x).powi(2)).sum::<f32>() / pixels.len() as f32;
        let sigma = (per_pixel_var / 4.0 / pixels.len() as f32).sqrt().max(1e-4);
        let truth = 1.0 / (1.0 - albedo);
        assert!(
            (mean - truth).abs() < 5.0 * sigma + 1e-3 * truth,
            "albedo {albedo}: {mean} vs {truth} (σ {sigma}, half difference {diff})"
        );
        assert!(pixels.iter().all(|c| c.is_finite()));
    }
}

/// A pass renders the same whatever the thread count: samples are keyed by pixel, not thread.
#[test]
fn passes_are_deterministic_across_thread_counts() {
    let (p, t) = icosphere(2, 1.0);
    let n = t.len();
    let make = || scene(p.clone(), t.clone(), vec![0; n], vec![lambert("wall", 0.7, 1.0)], look_at(Vec3::ZERO, Vec3::X));
    let a = render(make(), 3, 24, 1, 8).image_rgba();
    let b = render(make(), 3, 24, 2, 8).image_rgba();
    assert_eq!(a, b);
}

/// A point light of P watts over a white Lambertian floor gives radiance ρ·P/(4π d²)/π
/// directly below it, as in Blender (checked in Cycles: 100 W at 2 m gives E = 1.989 W/m²).
#[test]
fn point_light_watts_mean_what_they_mean_in_blender() {
    let p = vec![[-50.0, -50.0, 0.0], [50.0, -50.0, 0.0], [50.0, 50.0, 0.0], [-50.0, 50.0, 0.0]];
    let t = vec![[0, 1, 2], [0, 2, 3]];
    let mut camera = look_at(Vec3::new(0.0, 0.0, 1.0), Vec3::ZERO);
    camera.camera_to_world = glam::Mat4::from_translation(Vec3::new(0.0, 0.0, 1.0));
    camera.lens = 500.0; // a narrow view of the spot under the light
    let mut desc = scene(p, t, vec![0, 0], vec![lambert("floor", 1.0, 0.0)], camera);
    desc.lights.push(dial::LightDesc {
        shape: dial::LightShape::Point { radius: 0.0, soft_falloff: true },
        power: Vec3::splat(100.0),
        position: Vec3::new(0.0, 0.0, 2.0),
        direction: Vec3::NEG_Z,
        axis_u: Vec3::X,
        axis_v: Vec3::Y,
    });
    let s = render(desc, 4, 8, 0, 0);
    let mean = s.with_film(|f| f.mean().iter().map(|c| c.y).sum::<f32>() / 64.0);
    let expected = 100.0 / (4.0 * std::f32::consts::PI * 4.0) / std::f32::consts::PI;
    // A delta light seen from a diffuse floor has no noise: only the view's 0.4% spread in
    // distance and cosine across the narrow image remains.
    assert!((mean - expected).abs() < 0.01 * expected, "{mean} vs {expected}");
}

/// The furnace holds at scene scales from a millimetre to ten kilometres and far from the
/// origin: the spawn offset scales with the hit's magnitude, so no ray re-hits its own
/// triangle (that would darken the walls) and none leaks out (that would lose energy).
#[test]
fn furnace_holds_at_extreme_scales_and_offsets() {
    for (radius, offset) in [(1e-3f32, 0.0f32), (1e4, 0.0), (1.0, 1e4), (1e-3, 10.0)] {
        let (p, t) = icosphere(3, radius);
        let p: Vec<[f32; 3]> = p.iter().map(|v| [v[0] + offset, v[1], v[2]]).collect();
        let n = t.len();
        let mut camera = look_at(Vec3::new(offset, 0.0, 0.0), Vec3::new(offset + 1.0, 0.3, 0.2));
        camera.clip_start = 0.0;
        camera.clip_end = 1e9;
        let desc = scene(p, t, vec![0; n], vec![lambert("wall", 0.5, 1.0)], camera);
        let s = render(desc, 16, 16, 0, 1000);
        let pixels = s.with_film(|f| f.mean());
        let mean: f32 = pixels.iter().map(|c| c.x).sum::<f32>() / pixels.len() as f32;
        // 16×16 pixels × 16 passes of a path whose length is geometric (p = 0.5): the mean's
        // relative noise is ≈ 1 %; 5 % catches any leak or self-shadowing, which bias by far more.
        assert!((mean - 2.0).abs() < 0.1, "radius {radius} offset {offset}: {mean}");
    }
}

/// The noise estimate from the spread of the passes tracks the measured error: averaged over six
/// renders of 16 passes, it is within a factor of 1.5 of the image's squared error against a
/// 1024-pass reference relative to the reference's mean square (the reference's own noise is 64
/// times smaller), for `path` and for `dial` (against its own reference: the estimate measures
/// noise, not a biased method's bias). One render is not enough for `dial`: a handful of VPL
/// splotches dominate both numbers.
#[test]
fn the_noise_estimate_tracks_the_measured_error() {
    let desc = {
        let mut b = cornell_box();
        let glossy = b.material(layered("glossy", vec![reflect(0.5, Vec3::splat(0.8))], Vec3::ZERO));
        b.sphere(Vec3::new(0.0, 0.0, 0.5), 0.5, 2, glossy);
        b.build(cornell_camera())
    };
    for integrator in [IntegratorKind::Path, IntegratorKind::Dial] {
        for stratified in [false, true] {
            assert_noise_estimate_tracks_the_error(&desc, integrator, stratified);
        }
    }
}

/// With independent passes the estimate is the error's within a factor 1.5. With stratified
/// ones (the default) the passes are no longer independent and the estimate from their groups
/// overstates the error of their mean: never below it by more than 1.5, at most 4 above
/// (2.1 for `path`, seen on this scene), so that a Noise Target stops late, never early.
fn assert_noise_estimate_tracks_the_error(desc: &dial::SceneDesc, integrator: IntegratorKind, stratified: bool) {
    {
        let scene = Arc::new(Scene::build(desc.clone()).unwrap());
        let run = |passes: u32, seed: u64| {
            let mut s = Session::new(
                scene.clone(),
                RenderSettings { seed, max_passes: passes, max_bounces: 8, stratified, ..RenderSettings::new(24, 24, integrator) },
            )
            .unwrap();
            s.start().unwrap();
            s.wait(None).unwrap();
            (s.with_film(|f| f.mean()), s.stats().noise.unwrap())
        };
        let (reference, _) = run(1024, 1);
        let signal: f64 = reference.iter().map(|r| r.length_squared() as f64).sum();
        let (mut estimate, mut measured) = (0.0, 0.0);
        for seed in 2..8 {
            let (image, noise) = run(16, seed);
            estimate += noise;
            measured += image.iter().zip(&reference).map(|(x, r)| (*x - *r).length_squared() as f64).sum::<f64>() / signal;
        }
        let ratio = estimate / measured;
        eprintln!(
            "{integrator:?} stratified {stratified}: estimate {:.3e} measured {:.3e} ratio {ratio:.2}",
            estimate / 6.0,
            measured / 6.0
        );
        let upper = if stratified { 4.0 } else { 1.5 };
        assert!((1.0 / 1.5..upper).contains(&ratio), "{integrator:?} stratified {stratified}: estimate {estimate} vs measured {measured}");
    }
}

#[test]
fn a_noise_target_ends_the_render_when_reached() {
    let scene = Arc::new(Scene::build(cornell_box().build(cornell_camera())).unwrap());
    let mut s =
        Session::new(scene, RenderSettings { max_passes: 0, noise_target: 0.05, ..RenderSettings::new(16, 16, IntegratorKind::Path) })
            .unwrap();
    s.start().unwrap();
    assert!(s.wait(Some(std::time::Duration::from_secs(60))).unwrap());
    let stats = s.stats();
    assert!(stats.noise.unwrap() <= 0.05 && stats.passes >= 8, "{stats:?}");
}

//! The visibility benchmark measures what it claims: its segments are the gathering's, Dial's
//! and obvhs' queries answer them as a brute-force loop over the triangles does (up to the
//! rare segment that grazes an edge, where only the watertight test is exact), and with the
//! shadow roulette off gathering casts a ray per connection.
mod common;
use common::*;
use dial::accel::intersect_triangle;
use dial::integrator::dial::DialSettings;
use dial::integrator::{visibility_benchmark, PassContext};
use dial::Scene;

fn context(shadow_roulette: f32) -> PassContext {
    PassContext {
        width: 24,
        height: 24,
        seed: 3,
        pass: 1,
        max_bounces: 8,
        dial: DialSettings { shadow_roulette, ..DialSettings::default() },
    }
}

#[test]
fn the_bare_queries_agree_with_brute_force_on_the_gathering_segments() {
    let scene = Scene::build(cornell_box().build(cornell_camera())).unwrap();
    let b = visibility_benchmark::run(&scene, &context(0.0), 1).unwrap();
    // 24² pixels, the box fills most of them (the open front shows black where it does not).
    assert!(b.eye_vertices > 250 && b.vpls > 10 && b.segments > 1000, "{b:?}");
    // The box has two blocks: some segments are blocked, most are not.
    assert!(b.occluded_share > 0.02 && b.occluded_share < 0.9, "{b:?}");
    // Möller–Trumbore (obvhs) and the watertight test differ only on edge-grazing segments.
    assert!(b.disagreements * 1000 <= b.segments, "{} of {} segments disagree", b.disagreements, b.segments);
    let (_, ours) = brute_force_share(&scene, &context(0.0));
    assert!((ours - b.occluded_share).abs() < 1e-9, "BVH {} vs brute force {ours}", b.occluded_share);
}

#[test]
fn roulette_casts_fewer_rays_than_connections() {
    let scene = Scene::build(cornell_box().build(cornell_camera())).unwrap();
    let every = visibility_benchmark::run(&scene, &context(0.0), 1).unwrap();
    let roulette = visibility_benchmark::run(&scene, &context(0.2), 1).unwrap();
    assert_eq!(every.segments, roulette.segments);
    assert!(every.gather_rays as f64 >= 0.9 * every.segments as f64, "{every:?}");
    assert!(roulette.gather_rays < every.gather_rays, "roulette {} vs {}", roulette.gather_rays, every.gather_rays);
}

/// The occluded share of the benchmark's segments by testing every triangle.
fn brute_force_share(scene: &Scene, ctx: &PassContext) -> (usize, f64) {
    let segments = visibility_benchmark::segments_of_pass(scene, ctx);
    let occluded = segments
        .iter()
        .filter(|r| (0..scene.triangle_count() as u32).any(|t| intersect_triangle(r, scene.accel.triangle(t)).is_some()))
        .count();
    (segments.len(), occluded as f64 / segments.len().max(1) as f64)
}

//! The visibility benchmark measures what it claims: its segments are the gathering's, Dial's
//! and obvhs' queries answer them as a brute-force loop over the triangles does (up to the
//! rare segment that grazes an edge, where only the watertight test is exact), and with the
//! shadow roulette off gathering casts a ray per connection.
#[path = "../../dial/tests/common.rs"]
mod common;
use common::*;
use dial::accel::intersect_triangle;
use dial::integrator::PassContext;
use dial::math::Sampling;
use dial::{DialSettings, Scene};
use dial_bench::visibility as visibility_benchmark;

const CONTEXT: PassContext = PassContext { width: 24, height: 24, seed: 3, pass: 1, max_bounces: 8, sampling: Sampling::Stratified };

fn settings(shadow_roulette: f32) -> DialSettings {
    DialSettings { shadow_roulette, ..DialSettings::default() }
}

#[test]
fn the_bare_queries_agree_with_brute_force_on_the_gathering_segments() {
    let scene = Scene::build(cornell_box().build(cornell_camera())).unwrap();
    let b = visibility_benchmark::run(&scene, &CONTEXT, &settings(0.0), 1).unwrap();
    // 24² pixels, the box fills most of them (the open front shows black where it does not).
    assert!(b.eye_vertices > 250 && b.vpls > 10 && b.segments > 1000, "{b:?}");
    // The box has two blocks: some segments are blocked, most are not.
    assert!(b.occluded_share > 0.02 && b.occluded_share < 0.9, "{b:?}");
    // Möller–Trumbore (obvhs) and the watertight test differ only on edge-grazing segments.
    assert!(b.disagreements * 1000 <= b.segments, "{} of {} segments disagree", b.disagreements, b.segments);
    let (_, ours) = brute_force_share(&scene, &CONTEXT, &settings(0.0));
    assert!((ours - b.occluded_share).abs() < 1e-9, "BVH {} vs brute force {ours}", b.occluded_share);
}

#[test]
fn roulette_casts_fewer_rays_than_connections() {
    let scene = Scene::build(cornell_box().build(cornell_camera())).unwrap();
    let every = visibility_benchmark::run(&scene, &CONTEXT, &settings(0.0), 1).unwrap();
    let roulette = visibility_benchmark::run(&scene, &CONTEXT, &settings(0.2), 1).unwrap();
    assert_eq!(every.segments, roulette.segments);
    assert!(every.gather_rays as f64 >= 0.9 * every.segments as f64, "{every:?}");
    assert!(roulette.gather_rays < every.gather_rays, "roulette {} vs {}", roulette.gather_rays, every.gather_rays);
}

/// The occluded share of the benchmark's segments by testing every triangle.
fn brute_force_share(scene: &Scene, ctx: &PassContext, dial: &DialSettings) -> (usize, f64) {
    let segments = visibility_benchmark::segments_of_pass(scene, ctx, dial);
    let occluded = segments
        .iter()
        .filter(|r| (0..scene.triangle_count() as u32).any(|t| intersect_triangle(r, scene.accel.triangle(t)).is_some()))
        .count();
    (segments.len(), occluded as f64 / segments.len().max(1) as f64)
}

//! The amount of Kollig and Keller's bias compensation (`ppgi::compensation`): where the clamp
//! on the geometry term binds hard, dial with compensation converges to the unbiased `path`,
//! and without it is darker by what the clamp removed. `partition.rs` checks where the
//! compensation acts (zero away from the junction, positive at it); this checks how much.
mod common;
use common::*;
use dial::film::PassImage;
use dial::integrator::{render_pass, PassContext};
use dial::{Component, DialSettings, IntegratorKind, LightDesc, LightShape, Material, Scene};
use glam::Vec3;

/// A right-angled corner: a 3 × 3 m floor (z = 0) and a 3 × 3 m wall (y = 2) of `white`, a
/// 300 W spot light 1.5 m away aimed at the junction (a 57° cone:
/// every light path starts into the corner, so a pass's VPLs light it evenly and dial's noise
/// is small), the camera looking down into the junction from 1.3 m. A corner, not two parallel
/// planes: facing planes have equal cosines at both ends of every connection, so a residual
/// with a wrong cosine would give the right amount there.
fn corner(white: Material) -> Scene {
    let mut b = Builder::default();
    let white = b.material(white);
    b.quad(Vec3::new(0.0, 0.5, 0.0), Vec3::X * 1.5, Vec3::Y * 1.5, white);
    b.quad(Vec3::new(0.0, 2.0, 1.5), Vec3::Z * 1.5, Vec3::X * 1.5, white);
    let junction = Vec3::new(0.0, 2.0, 0.0);
    let mut camera = look_at(Vec3::new(0.0, 1.0, 0.8), junction);
    camera.lens = 60.0;
    let mut desc = b.build(camera);
    let position = Vec3::new(0.4, 0.9, 1.4);
    let direction = (junction - position).normalize();
    let axis_u = direction.cross(Vec3::Z).normalize();
    desc.lights.push(LightDesc {
        shape: LightShape::Spot { radius: 0.0, spot_size: 1.0, blend: 0.0, soft_falloff: false },
        power: Vec3::splat(300.0),
        position,
        direction,
        axis_u,
        axis_v: axis_u.cross(direction),
    });
    Scene::build(desc).unwrap()
}

/// Albedo 0.5 as a white Lambertian layer in a component of weight 0.5, the rest absorbed (the
/// mass a component's weight below 1 leaves, material docs): its diffuse layers' mass is 0.5,
/// as where a glossy coat takes the rest, so the compensation's sampling within the diffuse
/// layers (u × mass) and its weight (× mass) matter. With a plain Lambertian (mass 1) u × mass
/// and u / mass are the same, and cargo-mutants found both unchecked.
fn half_absorbing_white() -> Material {
    Material { components: vec![Component { weight: 0.5, layers: vec![reflect(0.0, Vec3::ONE)] }], ..lambert("white", 1.0, 0.0) }
}

/// The image mean (channels summed, 16² pixels) over `seeds` independent seeds of `passes`
/// passes each, and its standard error from the spread of the per-seed means.
fn image_mean(scene: &Scene, kind: IntegratorKind, settings: &DialSettings, seeds: u64, passes: u64) -> (f64, f64) {
    let size = 16;
    let mut out = PassImage::new((size * size) as usize, 0);
    let per_seed: Vec<f64> = (0..seeds)
        .map(|seed| {
            let mut total = 0.0;
            for pass in 0..passes {
                let ctx = PassContext { width: size, height: size, seed, pass, max_bounces: 8, sampling: Default::default() };
                render_pass(kind, scene, &ctx, settings, &mut out);
                total += out.combined.iter().map(|c| c.element_sum() as f64).sum::<f64>();
            }
            total / (passes * (size * size) as u64) as f64
        })
        .collect();
    let n = seeds as f64;
    let mean = per_seed.iter().sum::<f64>() / n;
    (mean, (per_seed.iter().map(|m| (m - mean).powi(2)).sum::<f64>() / (n - 1.0) / n).sqrt())
}

/// At a clamp distance of half the scene's radius (1.3 m: the clamp binds for nearly every
/// connection in view) the clamp removes about 10 % of the corner's image. Compensated, dial
/// agrees with path within noise (`noise`: the largest standard error, relative, that the
/// check accepts, so that it can see the bugs it is for); without, it is 10 % dark.
fn assert_compensation_agrees_with_path(white: Material, noise: f64) {
    let scene = corner(white);
    let clamped =
        DialSettings { clamp_distance: 0.5, culling: false, photons_per_pixel: 0.0, bias_compensation: false, ..DialSettings::default() };
    // Tolerances from the spread of the per-seed means, not from per-pixel variances: one pass's
    // 16 light paths light the whole view together, so pixel errors are correlated (and VPL
    // errors heavy-tailed). Each seed averages 32 passes (path: 64), the 32 seeds are
    // independent, which makes the t statistic nearly normal: |z| < 4.5. (Measured: z -0.51 and
    // 0.07 for the two tests. While the compensation stopped after three connections the check
    // needed a 0.1 % allowance: it was 0.05 % low, ± 0.03 %, over six sets of seeds.)
    let comparison = compare(&scene, clamped, 64);
    comparison.assert_compensated_agrees();
    let Comparison { reference, reference_se, with_se, .. } = comparison;
    assert!(with_se < noise * reference && reference_se < noise * reference, "noise {with_se}, {reference_se} against {reference}");
    comparison.assert_clamped_is_dark(10.0);
}

/// Image means (and their standard errors over 32 seeds) of path (`path_passes` passes a seed)
/// and of dial with and without compensation (32 passes a seed), all with the clamp of `clamped`.
struct Comparison {
    reference: f64,
    reference_se: f64,
    with: f64,
    with_se: f64,
    without: f64,
    without_se: f64,
}

fn compare(scene: &Scene, clamped: DialSettings, path_passes: u64) -> Comparison {
    let compensated = DialSettings { bias_compensation: true, ..clamped };
    let (reference, reference_se) = image_mean(scene, IntegratorKind::Path, &clamped, 32, path_passes);
    let (with, with_se) = image_mean(scene, IntegratorKind::Dial, &compensated, 32, 32);
    let (without, without_se) = image_mean(scene, IntegratorKind::Dial, &clamped, 32, 32);
    eprintln!(
        "path {reference:.5} ± {reference_se:.5}; dial compensated {with:.5} ± {with_se:.5} ({:.4}), clamped {without:.5} ± {without_se:.5} ({:.4})",
        with / reference,
        without / reference
    );
    Comparison { reference, reference_se, with, with_se, without, without_se }
}

impl Comparison {
    /// Compensated dial within 4.5 standard errors of path (`assert_compensation_agrees_with_path`).
    fn assert_compensated_agrees(&self) {
        let Comparison { reference, reference_se, with, with_se, .. } = *self;
        let z = (with - reference).abs() / (with_se.powi(2) + reference_se.powi(2)).sqrt();
        assert!(z < 4.5, "compensated dial {with} ± {with_se} vs path {reference} ± {reference_se}: {z:.2} σ");
    }

    /// Uncompensated dial more than `sigmas` standard errors and 5 % darker than path: the clamp
    /// removes enough that the check can see the compensation missing.
    fn assert_clamped_is_dark(&self, sigmas: f64) {
        let Comparison { reference, reference_se, without, without_se, .. } = *self;
        let dark = (reference - without) / (without_se.powi(2) + reference_se.powi(2)).sqrt();
        assert!(
            dark > sigmas && without < 0.95 * reference,
            "without compensation {without} ± {without_se} vs path {reference}: {dark:.1} σ darker"
        );
    }
}

/// The residual's cosines and the recursion. Planted in a scratch copy, each fails (image mean
/// against path's): cos_x for both cosines of the residual +1.4 % (22 σ), cos_y for both
/// -0.9 % (13 σ), the compensation's recursion dropped -1.3 % (21 σ), each measured against a
/// check that allowed 0.1 % more than this one. The noise bound, 0.1 %,
/// keeps the smallest of them over 6 σ. (At the default clamp distance, 0.1, the clamp removes
/// under 2 % of this view, and a 7 % error in the compensation would hide in the noise.)
#[test]
fn compensation_gives_back_what_the_clamp_removed_where_it_binds_hard() {
    assert_compensation_agrees_with_path(lambert("white", 0.5, 0.0), 0.001);
}

/// The diffuse layers' mass in the compensation's BSDF sample: the same corner with the half
/// of the light a component of weight 0.5 leaves absorbed. Particles and compensation samples
/// absorbed half the time make it three times as noisy, but the bugs are large: a sample
/// chosen by u / mass instead of u × mass, or weighted / mass instead of × mass, fails.
#[test]
fn compensation_samples_within_the_diffuse_layers_and_weights_by_their_mass() {
    assert_compensation_agrees_with_path(half_absorbing_white(), 0.003);
}

/// The corner of `corner`, lit only by way of a mirror: a 0.8 × 0.8 m emissive quad (behind and
/// above the camera, a black quad just under it so that its lower face lights nothing) faces a
/// mirror 0.6 m above it that covers the corner. All the light that reaches the corner came by
/// the mirror (L S y), which only the caustic histogram's photons carry: the primary VPLs cannot
/// reach y past the mirror.
fn corner_lit_by_a_mirror() -> Scene {
    let mut b = Builder::default();
    let white = b.material(lambert("white", 0.5, 0.0));
    let black = b.material(lambert("black", 0.0, 0.0));
    let mirror = b.material(layered("mirror", vec![reflect(1.0, Vec3::ONE)], Vec3::ZERO));
    let lamp = b.material(lambert("lamp", 0.0, 20.0));
    b.quad(Vec3::new(0.0, 0.5, 0.0), Vec3::X * 1.5, Vec3::Y * 1.5, white);
    b.quad(Vec3::new(0.0, 2.0, 1.5), Vec3::Z * 1.5, Vec3::X * 1.5, white);
    b.quad(Vec3::new(0.0, 1.0, 2.2), Vec3::Y * 1.0, Vec3::X * 1.5, mirror);
    b.quad(Vec3::new(0.0, 0.6, 1.6), Vec3::X * 0.4, Vec3::Y * 0.4, lamp);
    b.quad(Vec3::new(0.0, 0.6, 1.59), Vec3::Y * 0.41, Vec3::X * 0.41, black);
    let junction = Vec3::new(0.0, 2.0, 0.0);
    let mut camera = look_at(Vec3::new(0.0, 1.0, 0.8), junction);
    camera.lens = 60.0;
    Scene::build(b.build(camera)).unwrap()
}

/// Where the light came by a mirror, the compensation's walk must gather the caustic photons at
/// the surfaces it reaches (`compensation::WalkBin`): their VPLs were lit through the mirror, so
/// the clamp removed caustic light from them, and gathering VPLs and primary lights at the walk's
/// vertices gives none of it back. Measured (32 seeds each): path 0.4592 ± 0.0016; compensated
/// dial 1.0085 of it (z 0.8), clamped 0.900. With the walk gathering only VPLs and primary
/// lights, as before, compensated dial was 0.911 (z −9.3): it gave back a tenth of what the
/// clamp removed.
#[test]
fn compensation_gives_back_light_that_came_by_a_mirror() {
    let scene = corner_lit_by_a_mirror();
    let clamped = DialSettings { clamp_distance: 0.5, photons_per_pixel: 16.0, bias_compensation: false, ..DialSettings::default() };
    let comparison = compare(&scene, clamped, 256);
    // Tolerances as in `assert_compensation_agrees_with_path`: 32 independent seeds, |z| < 4.5.
    comparison.assert_compensated_agrees();
    comparison.assert_clamped_is_dark(6.0);
}

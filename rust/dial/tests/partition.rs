//! The paper's partition of path space, checked statistically: `dial`'s techniques together
//! cover every path once, so `dial` converges to the unbiased `path`, each technique shows up
//! only where its paths are, and the parameters that trade speed (VPL paths and photons per
//! pass, culling, projection maps, which side of the κ threshold a lobe is on) do not change
//! the converged image.
//!
//! Comparisons are on block means with each renderer's noise taken from its two independent
//! halves (even and odd passes): a block of n pixels has variance Σ (h₀ - h₁)² / (4 n²).
mod common;
use common::*;
use dial::integrator::ppgi::Technique;
use dial::DialSettings;
use dial::{IntegratorKind, RenderSettings, Scene, SceneDesc, Session};
use glam::Vec3;
use std::sync::Arc;

struct Render {
    mean: Vec<Vec3>,
    halves: [Vec<Vec3>; 2],
    techniques: Option<[Vec<Vec3>; 4]>,
    size: u32,
}

fn render(desc: &SceneDesc, integrator: IntegratorKind, passes: u32, size: u32, dial: DialSettings, seed: u64) -> Render {
    let scene = Arc::new(Scene::build(desc.clone()).unwrap());
    let settings = RenderSettings {
        seed,
        max_passes: passes,
        max_bounces: 8,
        dial,
        technique_passes: true,
        ..RenderSettings::new(size, size, integrator)
    };
    let mut s = Session::new(scene, settings).unwrap();
    s.start().unwrap();
    assert!(s.wait(None).unwrap());
    let techniques = (integrator == IntegratorKind::Dial)
        .then(|| Technique::ALL.map(|t| s.technique_rgba(t).unwrap().chunks(4).map(|c| Vec3::new(c[0], c[1], c[2])).collect()));
    Render { mean: s.with_film(|f| f.mean()), halves: s.with_film(|f| f.halves()).unwrap(), techniques, size }
}

/// Block means and their variances (per channel summed: luminance-like scalar per block).
/// The variance of a block mean is the larger of two estimates from the halves: the sum of
/// per-pixel variances (stable, but blind to covariance between pixels, and one pass's VPLs
/// light a whole block together, so alone it underestimated dial's noise and failed 5σ on
/// unbiased changes), and the block mean's own half difference (covariance included, one
/// degree of freedom).
fn blocks(r: &Render, block: u32) -> Vec<(f32, f32)> {
    let nb = r.size / block;
    let mut out = Vec::new();
    for by in 0..nb {
        for bx in 0..nb {
            let (mut m, mut v, mut d) = (0.0f32, 0.0f32, 0.0f32);
            for y in by * block..(by + 1) * block {
                for x in bx * block..(bx + 1) * block {
                    let i = (y * r.size + x) as usize;
                    let sum = |c: Vec3| c.x + c.y + c.z;
                    m += sum(r.mean[i]);
                    let diff = sum(r.halves[0][i]) - sum(r.halves[1][i]);
                    v += diff.powi(2) / 4.0;
                    d += diff;
                }
            }
            let n = (block * block) as f32;
            out.push((m / n, (v / (n * n)).max((d / n).powi(2) / 4.0)));
        }
    }
    out
}

/// Asserts that every block of `a` matches `b` within `z_max` noise standard deviations
/// plus a relative allowance `bias` for what a consistent-but-biased method keeps at finite
/// settings; returns the largest |z| (bias removed) for the message.
fn assert_blocks_agree(what: &str, a: &Render, b: &Render, block: u32, z_max: f32, bias: f32) {
    let (ba, bb) = (blocks(a, block), blocks(b, block));
    let mut worst = (0.0f32, 0usize);
    for (i, ((ma, va), (mb, vb))) in ba.iter().zip(&bb).enumerate() {
        let excess = ((ma - mb).abs() - bias * mb.abs()).max(0.0);
        let z = excess / (va + vb).sqrt().max(1e-6);
        if z > worst.0 {
            worst = (z, i);
        }
    }
    let (z, i) = worst;
    assert!(z < z_max, "{what}: block {i} differs by {z:.2} σ beyond a {bias} relative allowance: {} vs {}", ba[i].0, bb[i].0);
    let total = |r: &[(f32, f32)]| r.iter().map(|b| b.0).sum::<f32>();
    eprintln!("{what}: worst excess {z:.2} σ; image mean ratio {:.4}", total(&ba) / total(&bb));
}

fn compensated() -> DialSettings {
    // 20 000 photons a pass on the 32² image it renders.
    DialSettings { bias_compensation: true, photons_per_pixel: 20_000.0 / 1024.0, ..DialSettings::default() }
}

/// 64 blocks per image: a family-wise false alarm of 1e-3 over them is |z| < 4.
const Z_MAX: f32 = 4.0;

#[test]
fn dial_converges_to_path_on_the_diffuse_box() {
    let desc = cornell_box().build(cornell_camera());
    let reference = render(&desc, IntegratorKind::Path, 256, 32, DialSettings::default(), 1);
    let dial = render(&desc, IntegratorKind::Dial, 128, 32, compensated(), 2);
    // Measured at 1024 path / 512 dial passes: the image mean is 0.4 % low with compensation
    // (1.4 % without), the clamp's energy coming back through the diffuse layers three bounces
    // deep only; a 2 % allowance per block covers that, and a missing technique (tens of %) fails.
    assert_blocks_agree("diffuse box", &dial, &reference, 4, Z_MAX, 0.02);
}

fn sum_technique(r: &Render, t: Technique) -> f32 {
    r.techniques.as_ref().unwrap()[t as usize].iter().map(|c| c.x + c.y + c.z).sum()
}

/// A diffuse floor under an emitter that the camera does not see: only VPLs can light it
/// (no specular layer: no photons, no specular gathering; no emitter in view: no direct).
#[test]
fn a_diffuse_only_view_has_only_vpl_light() {
    let mut b = Builder::default();
    let floor = b.material(lambert("floor", 0.8, 0.0));
    let light = b.material(lambert("light", 0.0, 10.0));
    b.quad(Vec3::ZERO, Vec3::X * 3.0, Vec3::Y * 3.0, floor);
    b.quad(Vec3::new(0.0, 0.0, 2.0), Vec3::Y * 0.3, Vec3::X * 0.3, light);
    let desc = b.build(look_at(Vec3::new(0.0, -1.0, 1.0), Vec3::new(0.0, 0.5, 0.0)));
    let r = render(&desc, IntegratorKind::Dial, 8, 16, DialSettings::default(), 1);
    assert!(sum_technique(&r, Technique::Vpl) > 0.0);
    for t in [Technique::Direct, Technique::SpecularGathering, Technique::Caustic] {
        assert_eq!(sum_technique(&r, t), 0.0, "{t:?} lit a diffuse-only view");
    }
}

/// The camera sees only a mirror that reflects a lit diffuse floor: all of it is specular
/// gathering (the emitter is outside the mirror image; nothing diffuse is seen directly).
#[test]
fn a_mirror_view_is_all_specular_gathering() {
    let mut b = Builder::default();
    let floor = b.material(lambert("floor", 0.8, 0.0));
    let mirror = b.material(layered("mirror", vec![reflect(1.0, Vec3::splat(0.9))], Vec3::ZERO));
    let light = b.material(lambert("light", 0.0, 10.0));
    b.quad(Vec3::ZERO, Vec3::X * 20.0, Vec3::Y * 20.0, floor);
    // A big vertical mirror at y = 2 facing the camera, which looks at it from z = 1, slightly down.
    b.quad(Vec3::new(0.0, 2.0, 1.0), Vec3::Z * 0.9, Vec3::X * 5.0, mirror);
    b.quad(Vec3::new(0.0, -6.0, 3.0), Vec3::Y * 0.5, Vec3::X * 0.5, light);
    let mut camera = look_at(Vec3::new(0.0, 0.0, 1.0), Vec3::new(0.0, 2.0, 0.6));
    camera.lens = 200.0; // a narrow view that stays inside the mirror
    let r = render(&b.build(camera), IntegratorKind::Dial, 8, 16, DialSettings::default(), 1);
    assert!(sum_technique(&r, Technique::SpecularGathering) > 0.0);
    for t in [Technique::Direct, Technique::Vpl, Technique::Caustic] {
        assert_eq!(sum_technique(&r, t), 0.0, "{t:?} lit a mirror-only view");
    }
}

/// The camera sees only the emitter: ES*L alone.
#[test]
fn an_emitter_view_is_all_direct() {
    let mut b = Builder::default();
    let light = b.material(lambert("light", 0.0, 5.0));
    b.quad(Vec3::new(0.0, 3.0, 0.0), Vec3::X * 5.0, Vec3::Z * 5.0, light);
    let r = render(&b.build(look_at(Vec3::ZERO, Vec3::Y)), IntegratorKind::Dial, 2, 8, DialSettings::default(), 1);
    assert!((sum_technique(&r, Technique::Direct) - 3.0 * 5.0 * 64.0).abs() < 1e-2);
    for t in [Technique::Vpl, Technique::SpecularGathering, Technique::Caustic] {
        assert_eq!(sum_technique(&r, t), 0.0, "{t:?}");
    }
}

/// Techniques add up to the image.
#[test]
fn technique_passes_sum_to_the_combined_image() {
    let desc = cornell_box().build(cornell_camera());
    let r = render(&desc, IntegratorKind::Dial, 4, 16, DialSettings::default(), 1);
    let parts = r.techniques.as_ref().unwrap();
    for (i, c) in r.mean.iter().enumerate() {
        let sum = parts.iter().map(|p| p[i]).fold(Vec3::ZERO, |a, b| a + b);
        // Same additions in another order: float rounding only.
        assert!((sum - *c).abs().max_element() <= 1e-4 * c.max_element() + 1e-6, "pixel {i}: {sum} vs {c}");
    }
}

/// The converged image does not depend on how many VPL paths a pass has (1 vs 16), nor on
/// culling: both only move work between passes.
#[test]
fn vpl_paths_per_pass_culling_and_shadow_roulette_do_not_change_the_converged_image() {
    let desc = cornell_box().build(cornell_camera());
    let base = DialSettings { photons_per_pixel: 0.0, ..DialSettings::default() };
    let sixteen = render(&desc, IntegratorKind::Dial, 128, 16, base, 1);
    let one = render(&desc, IntegratorKind::Dial, 2048, 16, DialSettings { vpl_paths: 1, ..base }, 2);
    let unculled = render(&desc, IntegratorKind::Dial, 128, 16, DialSettings { culling: false, ..base }, 3);
    let every_ray = render(&desc, IntegratorKind::Dial, 128, 16, DialSettings { shadow_roulette: 0.0, ..base }, 4);
    // The clamp's bias is the same for all four (same bound), so no allowance is needed.
    assert_blocks_agree("1 vs 16 VPL paths", &one, &sixteen, 4, Z_MAX, 0.0);
    assert_blocks_agree("culling off vs on", &unculled, &sixteen, 4, Z_MAX, 0.0);
    assert_blocks_agree("shadow roulette off vs on", &every_ray, &sixteen, 4, Z_MAX, 0.0);
}

/// κ just below and just above the threshold (VPLs vs specular gathering) converge to the
/// same image: the smooth transition of the paper's Figure 9.
#[test]
fn kappa_either_side_of_the_threshold_converges_to_the_same_image() {
    let make = |kappa: f32| {
        let mut b = cornell_box();
        let glossy = b.material(layered("glossy", vec![reflect(kappa, Vec3::splat(0.8))], Vec3::ZERO));
        b.sphere(Vec3::new(0.0, 0.0, 0.6), 0.6, 3, glossy);
        b.build(cornell_camera())
    };
    // Photons on: light the glossy sphere reflects onto the walls is a caustic (EDSL) once
    // the sphere is specular, and VPL light (EDDL) while it is diffuse.
    let settings = DialSettings { photons_per_pixel: 20_000.0 / 256.0, ..DialSettings::default() };
    let below = render(&make(0.1999), IntegratorKind::Dial, 512, 16, settings, 1);
    let above = render(&make(0.2001), IntegratorKind::Dial, 512, 16, settings, 2);
    assert!(sum_technique(&above, Technique::SpecularGathering) > 0.0 && sum_technique(&below, Technique::SpecularGathering) == 0.0);
    // The two lobes' exponents differ by 0.2 (205.7 vs 205.9); what stays different is the
    // clamp, which acts on the VPL side only: 3 % allowance.
    assert_blocks_agree("κ 0.1999 vs 0.2001", &above, &below, 4, Z_MAX, 0.03);
}

fn everything() -> DialSettings {
    // 20 000 photons a pass on the 24² images it renders.
    DialSettings { bias_compensation: true, indirect_caustic_depth: 4, photons_per_pixel: 20_000.0 / 576.0, ..DialSettings::default() }
}

/// The box with a mirror and a glass sphere: with compensation and indirect caustics (light
/// reaching the floor through the glass after a diffuse bounce), dial converges to path.
#[test]
fn dial_converges_to_path_on_the_mirror_and_glass_box() {
    let mut b = cornell_box();
    let mirror = b.material(layered("mirror", vec![reflect(1.0, Vec3::splat(0.9))], Vec3::ZERO));
    let glass = b.material(glass(1.0, 1.5));
    b.sphere(Vec3::new(-0.45, 0.3, 0.4), 0.4, 3, mirror);
    b.sphere(Vec3::new(0.45, -0.3, 0.4), 0.4, 3, glass);
    let desc = b.build(cornell_camera());
    let reference = render(&desc, IntegratorKind::Path, 1024, 24, DialSettings::default(), 1);
    let dial = render(&desc, IntegratorKind::Dial, 128, 24, everything(), 2);
    // Measured: image mean ratio ≈ 0.99; per-block allowance 4 % for the compensation's
    // depth limit and the caustic bins' half-pixel blur over the glass's sharp caustic.
    assert_blocks_agree("mirror and glass box", &dial, &reference, 6, Z_MAX, 0.04);
}

/// A glass sphere on a diffuse plane under a small emitter: the caustic below the sphere
/// (EDSSL) and everything else converge to path.
#[test]
fn dial_converges_to_path_on_the_caustic_scene() {
    let mut b = Builder::default();
    let floor = b.material(lambert("floor", 0.8, 0.0));
    let glass = b.material(glass(1.0, 1.5));
    let light = b.material(lambert("light", 0.0, 400.0));
    b.quad(Vec3::ZERO, Vec3::X * 3.0, Vec3::Y * 3.0, floor);
    b.sphere(Vec3::new(0.0, 0.0, 0.5), 0.5, 3, glass);
    b.quad(Vec3::new(-1.5, 0.0, 2.5), Vec3::Y * 0.1, Vec3::X * 0.1, light);
    let desc = b.build(look_at(Vec3::new(0.3, -2.5, 1.5), Vec3::new(0.3, 0.0, 0.2)));
    let reference = render(&desc, IntegratorKind::Path, 2048, 24, DialSettings::default(), 1);
    let dial = render(&desc, IntegratorKind::Dial, 128, 24, everything(), 2);
    // Measured: image mean ratio 0.985 (the bins' half-pixel blur of the sharp caustic, the
    // compensation's depth limit); 4 % per block.
    assert_blocks_agree("caustic scene", &dial, &reference, 6, Z_MAX, 0.04);
}

/// The converged caustic does not depend on the photon count (10 000 vs 100 000 per pass),
/// nor on projection maps, which only save rays.
#[test]
fn photons_per_pass_and_projection_maps_do_not_change_the_converged_image() {
    let mut b = cornell_box();
    let glass = b.material(glass(1.0, 1.5));
    b.sphere(Vec3::new(0.0, 0.0, 0.5), 0.5, 3, glass);
    let desc = b.build(cornell_camera());
    let base = DialSettings { photons_per_pixel: 100_000.0 / 256.0, ..DialSettings::default() };
    let many = render(&desc, IntegratorKind::Dial, 48, 16, base, 1);
    let few = render(&desc, IntegratorKind::Dial, 480, 16, DialSettings { photons_per_pixel: 10_000.0 / 256.0, ..base }, 2);
    let unmapped = render(&desc, IntegratorKind::Dial, 48, 16, DialSettings { projection_maps: false, ..base }, 3);
    // Photon noise is heavy-tailed (a few photons through the glass carry most of a bin's
    // light), so σ from two halves underestimates it: the caustic technique's total varied
    // by ±25 % between seeds at 64 passes. 8×8-pixel blocks (four per image) and |z| < 5.
    assert_blocks_agree("10k vs 100k photons", &few, &many, 8, 5.0, 0.0);
    assert_blocks_agree("projection maps off vs on", &unmapped, &many, 8, 5.0, 0.0);
}

/// The paper's Figure 9 sweep: spheres of κ 0.3 to 0.9 (specular gathering) and 0 to 0.1
/// (VPLs) in the box converge to path.
#[test]
fn dial_converges_to_path_on_the_glossy_sweep() {
    let mut b = cornell_box();
    for (i, kappa) in [0.0f32, 0.1, 0.3, 0.6, 0.9].into_iter().enumerate() {
        let m = b.material(layered("glossy", vec![reflect(kappa, Vec3::new(0.9, 0.7, 0.5))], Vec3::ZERO));
        b.sphere(Vec3::new(-0.76 + 0.38 * i as f32, 0.0, 0.18), 0.18, 2, m);
    }
    let desc = b.build(cornell_camera());
    let reference = render(&desc, IntegratorKind::Path, 1024, 24, DialSettings::default(), 1);
    let dial = render(&desc, IntegratorKind::Dial, 128, 24, everything(), 2);
    // The same 4 % per block as the other comparisons with path (contact shadows under the
    // spheres, where VPL light converges slowest, and the bins' blur).
    assert_blocks_agree("glossy sweep", &dial, &reference, 6, Z_MAX, 0.04);
}

/// A floor lit only through a mirror (the emitter hidden from it by a wall): only the caustic
/// histogram can light the view. A plane cannot light itself, so VPLs on it add nothing.
#[test]
fn a_floor_lit_only_through_a_mirror_has_only_caustic_light() {
    let mut b = Builder::default();
    let floor = b.material(lambert("floor", 0.8, 0.0));
    let mirror = b.material(layered("mirror", vec![reflect(1.0, Vec3::splat(0.9))], Vec3::ZERO));
    let black = b.material(lambert("black", 0.0, 0.0));
    let light = b.material(lambert("light", 0.0, 50.0));
    b.quad(Vec3::ZERO, Vec3::X * 2.0, Vec3::Y * 2.0, floor);
    // A mirror above the floor facing down, the emitter beside it facing up, a black wall
    // between the emitter and the floor.
    b.quad(Vec3::new(0.0, 0.0, 2.0), Vec3::Y * 2.0, Vec3::X * 2.0, mirror);
    b.quad(Vec3::new(0.0, 0.0, 1.0), Vec3::Y * 0.2, Vec3::X * 0.2, light);
    b.quad(Vec3::new(0.0, 0.0, 0.98), Vec3::X * 0.3, Vec3::Y * 0.3, black);
    let mut camera = look_at(Vec3::new(0.0, -0.5, 0.5), Vec3::new(0.0, 0.5, 0.0));
    camera.lens = 60.0;
    let r = render(
        &b.build(camera),
        IntegratorKind::Dial,
        8,
        16,
        DialSettings { photons_per_pixel: 20_000.0 / 256.0, ..DialSettings::default() },
        1,
    );
    assert!(sum_technique(&r, Technique::Caustic) > 0.0);
    for t in [Technique::Direct, Technique::Vpl, Technique::SpecularGathering] {
        assert_eq!(sum_technique(&r, t), 0.0, "{t:?}");
    }
}

/// Without compensation, what the clamp removes stays where it acts: on an L of floor and
/// wall lit by a point light, the energy compensation gives back (rendered with the same seed,
/// so the two images differ by exactly that term) is zero farther than the clamp distance from
/// the junction and positive at it.
#[test]
fn without_compensation_the_clamp_only_darkens_where_it_acts() {
    let mut b = Builder::default();
    let white = b.material(lambert("white", 0.8, 0.0));
    b.quad(Vec3::new(0.0, 0.5, 0.0), Vec3::X * 1.5, Vec3::Y * 1.5, white);
    b.quad(Vec3::new(0.0, 2.0, 1.5), Vec3::Z * 1.5, Vec3::X * 1.5, white);
    let camera = look_at(Vec3::new(0.0, 0.2, 1.0), Vec3::new(0.0, 2.0, 0.2));
    let mut desc = b.build(camera);
    desc.lights.push(dial::LightDesc {
        shape: dial::LightShape::Point { radius: 0.0, soft_falloff: false },
        power: Vec3::splat(300.0),
        position: Vec3::new(0.5, 0.0, 2.5),
        direction: Vec3::NEG_Z,
        axis_u: Vec3::X,
        axis_v: Vec3::Y,
    });
    let settings = DialSettings { clamp_distance: 0.1, culling: false, bias_compensation: false, ..DialSettings::default() };
    let size = 24;
    let clamped = render(&desc, IntegratorKind::Dial, 256, size, settings, 2);
    let compensated = render(&desc, IntegratorKind::Dial, 256, size, DialSettings { bias_compensation: true, ..settings }, 2);
    let scene = Scene::build(desc.clone()).unwrap();
    let d_min = 0.1 * scene.bounds_radius;
    // Distance of each pixel centre's visible point from the junction line (y = 2, z = 0).
    let vp = scene.camera.view_plane(size, size);
    let distance: Vec<f32> = (0..size * size)
        .map(|i| {
            let raster = glam::Vec2::new((i % size) as f32 + 0.5, (i / size) as f32 + 0.5);
            let ray = scene.camera.generate_ray(&vp, size, size, raster, glam::Vec2::ZERO).ray;
            scene.intersect(&ray).map_or(f32::INFINITY, |(_, sp)| ((2.0 - sp.p.y).powi(2) + sp.p.z.powi(2)).sqrt())
        })
        .collect();
    let (mut far, mut near) = (0.0f32, 0.0f32);
    for (i, d) in distance.iter().enumerate() {
        let given_back = (compensated.mean[i] - clamped.mean[i]).element_sum();
        // Pixel footprints reach about a pixel's width past the centre's distance: 1.5 d_min.
        if *d > 1.5 * d_min && d.is_finite() {
            // Same seed: only float rounding (the terms are added in another order) remains.
            assert!(given_back.abs() <= 1e-5 * clamped.mean[i].element_sum() + 1e-6, "pixel {i} at {d} m: {given_back}");
            far += 1.0;
        } else if *d < 0.5 * d_min {
            near += given_back;
        }
    }
    assert!(far > 100.0 && near > 0.0, "{far} far pixels, {near} given back near the junction");
    // Comparing the far blocks with path is left to other tests: at 256 passes the VPL noise
    // of this open scene is heavy-tailed enough that σ from two halves underestimates it (in
    // a session run, not kept: a block read 3.5 % low at 7 σ, and 0.6 % low at 512 passes with
    // another seed). That the one-bounce light there is right is tests/vpl_estimate.rs: VPLs
    // and path against quadrature of the integral at a floor point of this scene.
}

/// The κ threshold is a setting: a κ = 0.3 sphere is specular gathering at the paper's 0.2
/// and VPL light at 0.5.
#[test]
fn the_kappa_threshold_moves_a_lobe_between_techniques() {
    let mut b = cornell_box();
    let glossy = b.material(layered("glossy", vec![reflect(0.3, Vec3::splat(0.8))], Vec3::ZERO));
    b.sphere(Vec3::new(0.0, 0.0, 0.6), 0.6, 2, glossy);
    let mut desc = b.build(cornell_camera());
    let settings = DialSettings { photons_per_pixel: 0.0, ..DialSettings::default() };
    let paper = render(&desc, IntegratorKind::Dial, 2, 16, settings, 1);
    desc.specular_threshold = 0.5;
    let raised = render(&desc, IntegratorKind::Dial, 2, 16, settings, 1);
    assert!(sum_technique(&paper, Technique::SpecularGathering) > 0.0);
    assert_eq!(sum_technique(&raised, Technique::SpecularGathering), 0.0);
    assert!(sum_technique(&raised, Technique::Vpl) > sum_technique(&paper, Technique::Vpl));
}

/// Two-sided VPLs where a layer transmits diffusely: a translucent sheet hides the emitter
/// from the floor, so the floor under it is lit only by VPLs on the sheet shining out of its
/// far side. dial converges to path there (a one-sided VPL would leave it black).
#[test]
fn translucent_layers_make_two_sided_vpls() {
    let mut b = Builder::default();
    let floor = b.material(lambert("floor", 0.8, 0.0));
    let translucent = b.material(layered(
        "translucent",
        vec![dial::Layer { kind: dial::LayerKind::Transmit, kappa: 0.0, color: Vec3::splat(0.8), ior: 1.0, weight: 1.0, fresnel: false }],
        Vec3::ZERO,
    ));
    let light = b.material(lambert("light", 0.0, 20.0));
    b.quad(Vec3::ZERO, Vec3::X * 2.0, Vec3::Y * 2.0, floor);
    b.quad(Vec3::new(0.0, 0.0, 1.0), Vec3::X * 2.0, Vec3::Y * 2.0, translucent);
    b.quad(Vec3::new(0.0, 0.0, 1.5), Vec3::Y * 0.3, Vec3::X * 0.3, light);
    let mut camera = look_at(Vec3::new(0.0, -1.5, 0.5), Vec3::new(0.0, 0.5, 0.0));
    camera.lens = 40.0;
    let desc = b.build(camera);
    let reference = render(&desc, IntegratorKind::Path, 1024, 16, DialSettings::default(), 1);
    let dial = render(&desc, IntegratorKind::Dial, 256, 16, everything(), 2);
    assert!(sum_technique(&dial, Technique::Vpl) > 0.5 * reference.mean.iter().map(|c| c.element_sum()).sum::<f32>());
    assert_blocks_agree("translucent sheet", &dial, &reference, 4, Z_MAX, 0.04);
}

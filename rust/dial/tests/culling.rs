//! Stochastic culling (`ppgi::vpl::cull`) adds no bias: a surface VPL that no culling probe sees
//! is kept with probability a = `min_acceptance` and its flux divided by a, so its expected
//! light is unchanged. The first two tests put VPLs where the probes cannot see them but where they
//! still light what the camera sees: on an L of floor and wall lit by a point light, a probe on
//! the floor cannot see the floor's VPLs (they lie in its plane), which light the wall, and a
//! probe on the wall cannot see the wall's, which light the floor. (In the Cornell box of
//! `partition.rs`, at 16² pixels nearly every pixel is one of the 256 probes and every VPL is
//! seen, so the unseen branch is never taken there.)
mod common;
use common::*;
use dial::film::PassImage;
use dial::integrator::ppgi::culling_probes;
use dial::integrator::ppgi::eye_paths::EyeVertex;
use dial::integrator::ppgi::vpl::{self, Vpls};
use dial::integrator::{render_pass, PassContext};
use dial::scene::SurfacePoint;
use dial::spectral::PathSpectrum;
use dial::{DialSettings, IntegratorKind, LightDesc, LightShape, Scene};
use glam::Vec3;

/// A 3 × 3 m floor (z = 0, y from -1 to 2) and a 3 × 3 m wall at y = 2 above its far edge, lit
/// by a 300 W point light; the camera sees both.
fn floor_and_wall() -> Scene {
    let mut b = Builder::default();
    let white = b.material(lambert("white", 0.8, 0.0));
    b.quad(Vec3::new(0.0, 0.5, 0.0), Vec3::X * 1.5, Vec3::Y * 1.5, white);
    b.quad(Vec3::new(0.0, 2.0, 1.5), Vec3::Z * 1.5, Vec3::X * 1.5, white);
    let mut desc = b.build(look_at(Vec3::new(0.0, 0.2, 1.0), Vec3::new(0.0, 2.0, 0.2)));
    desc.lights.push(LightDesc {
        shape: LightShape::Point { radius: 0.0, soft_falloff: false },
        power: Vec3::splat(300.0),
        position: Vec3::new(0.5, 0.0, 2.5),
        direction: Vec3::NEG_Z,
        axis_u: Vec3::X,
        axis_v: Vec3::Y,
    });
    Scene::build(desc).unwrap()
}

/// An eye vertex at `x` on the floor, seen from above, at `pixel`.
fn floor_vertex(pixel: u32, x: Vec3) -> EyeVertex {
    EyeVertex {
        pixel,
        sp: SurfacePoint { p: x, ng: Vec3::Z, ns: Vec3::Z, prim: 0, material: 0, offset: dial::ray::spawn_offset(x), b1: 0.0, b2: 0.0 },
        wo: Vec3::new(0.0, -0.8, 0.6),
        throughput: Vec3::ONE,
        radius: 0.01,
        specular: false,
        spectrum: PathSpectrum::default(),
        footprint: Default::default(),
    }
}

/// `vpl::cull` itself, with one probe on the floor: every wall VPL is seen (nothing stands
/// between) and kept as it is; no floor VPL is (a plane cannot see itself), and over many
/// independent acceptance draws each is kept with probability a and its flux is flux / a when
/// kept, so the unseen VPLs' kept flux averages their flux.
#[test]
fn cull_keeps_a_vpl_no_probe_sees_by_chance_and_divides_its_flux_by_the_chance() {
    let scene = floor_and_wall();
    let vpls =
        vpl::generate(&scene, &PassContext { width: 1, height: 1, seed: 1, pass: 0, max_bounces: 4, sampling: Default::default() }, 512);
    let probe = floor_vertex(0, Vec3::new(0.2, 0.4, 0.0));
    let on_floor = |v: &vpl::SurfaceVpl| v.sp.p.z.abs() < 1e-4;
    let unseen_flux: f64 = vpls.surface.iter().filter(|v| on_floor(v)).map(|v| v.flux.x as f64).sum();
    let unseen_count = vpls.surface.iter().filter(|v| on_floor(v)).count();
    let seen_count = vpls.surface.len() - unseen_count;
    assert!(unseen_count >= 10 && seen_count >= 10, "{unseen_count} floor VPLs, {seen_count} wall VPLs");

    let a = DialSettings::default().min_acceptance;
    // The kept unseen flux of one draw, X = Σ_i flux_i · B_i / a with B_i ~ Bernoulli(a): its mean
    // is the unseen flux and its variance Σ flux_i² (1 - a) / a, exactly (no estimate needed).
    let variance: f64 = vpls.surface.iter().filter(|v| on_floor(v)).map(|v| (v.flux.x as f64).powi(2) * (1.0 - a as f64) / a as f64).sum();
    let draws = 4096;
    let (mut kept_flux, mut kept_unseen) = (0.0f64, 0usize);
    for pass in 0..draws {
        let mut culled = Vpls { primaries: Vec::new(), paths: vpls.paths, surface: vpls.surface.clone(), ..Vpls::default() };
        vpl::cull(&scene, &mut culled, std::slice::from_ref(&probe), a, 7, pass);
        // `cull` keeps the survivors in order: walk the two lists side by side.
        let mut kept = culled.surface.iter().peekable();
        for original in &vpls.surface {
            let survivor = kept.next_if(|k| k.sp.p == original.sp.p);
            if on_floor(original) {
                if let Some(k) = survivor {
                    kept_flux += k.flux.x as f64;
                    kept_unseen += 1;
                }
            } else {
                let k = survivor.unwrap_or_else(|| panic!("draw {pass}: a wall VPL the probe sees was culled"));
                assert_eq!(k.flux, original.flux, "draw {pass}: a seen VPL's flux changed");
            }
        }
        assert!(kept.next().is_none(), "draw {pass}: cull kept a VPL it was not given");
    }
    let mean = kept_flux / draws as f64;
    let se = (variance / draws as f64).sqrt();
    // The mean of 4096 independent draws with the exact variance above: 5 σ (a false alarm
    // once in 2·10⁶ runs). Dropping the division by a gives a mean of a × the flux, 110 σ off.
    assert!((mean - unseen_flux).abs() < 5.0 * se, "kept unseen flux {mean} ± {se}, expected {unseen_flux}");
    let trials = (draws as usize * unseen_count) as f64;
    let share = kept_unseen as f64 / trials;
    let share_se = (a as f64 * (1.0 - a as f64) / trials).sqrt();
    assert!((share - a as f64).abs() < 5.0 * share_se, "unseen VPLs kept {share} of the time, acceptance {a}");
}

/// The whole pass: with one culling probe per pass (a Halton pixel, so on the floor in some
/// passes and on the wall in others), culling drops most of the VPLs on the probe's own plane,
/// which are the only VPLs lighting the other plane; the image's mean is that without culling.
#[test]
fn culled_renders_average_to_the_unculled_image_where_unseen_vpls_light_the_view() {
    let scene = floor_and_wall();
    let (size, passes, seeds) = (16u32, 16u64, 384u64);
    let culled = DialSettings { culling_probes: 1, photons_per_pixel: 0.0, ..DialSettings::default() };
    let unculled = DialSettings { culling: false, ..culled };
    let mut out = PassImage::new((size * size) as usize, 0);
    let mut render = |seed: u64, pass: u64, settings: &DialSettings| {
        let ctx = PassContext { width: size, height: size, seed, pass, max_bounces: 4, sampling: Default::default() };
        let stats = render_pass(IntegratorKind::Dial, &scene, &ctx, settings, &mut out);
        let total: f64 = out.combined.iter().map(|c| c.element_sum() as f64).sum();
        (total, stats.ppgi)
    };
    // The same seed and pass give the same eye paths and the same VPLs before culling, so the
    // difference of a culled and an unculled pass is culling's own noise (the VPL noise both
    // share cancels): its mean over passes is zero exactly when culling is unbiased.
    let (mut per_seed, mut reference, mut stored, mut kept) = (Vec::new(), 0.0f64, 0u64, 0u64);
    for seed in 0..seeds {
        let mut difference = 0.0;
        for pass in 0..passes {
            let (on, stats) = render(seed, pass, &culled);
            let (off, _) = render(seed, pass, &unculled);
            difference += on - off;
            reference += off;
            stored += stats.vpls_stored;
            kept += stats.vpls_kept;
        }
        per_seed.push(difference / passes as f64);
    }
    assert!(kept * 10 < stored * 7, "culling kept {kept} of {stored} VPLs: the unseen branch is rarely taken");
    let reference = reference / (seeds * passes) as f64;
    let n = per_seed.len() as f64;
    let mean = per_seed.iter().sum::<f64>() / n;
    let se = (per_seed.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / (n - 1.0) / n).sqrt();
    eprintln!(
        "culled - unculled: {mean:.4} ± {se:.4} of {reference:.2} ({:.3} %, {:.2} σ); {kept} of {stored} VPLs kept",
        100.0 * mean / reference,
        mean / se
    );
    // The tolerance is from the spread of the 384 per-seed means, not from a per-pixel variance:
    // one kept unseen VPL carries 1/a = 16 times its flux into a whole plane at once, so the
    // error is heavy-tailed (right-skewed: most seed sets tried gave a t below 0, none below
    // -2.6) and correlated across the image. Each seed's mean over 16 passes tames the
    // tail, the seeds are independent, and 384 of them make the t statistic nearly normal:
    // |t| < 4.5. The planted bug (flux not divided by a) moves the mean 13 %, 14 σ of this noise.
    assert!(mean.abs() < 4.5 * se, "culling biased the image by {mean} ± {se} (unculled mean {reference})");
    // The check has power: its noise is a small fraction of the light the unseen VPLs carry.
    assert!(se < 0.015 * reference, "noise {se} too large against {reference} to see a bias");
}

/// Where the probes are (`ppgi::culling_probes`): culling stays unbiased wherever they fall, so
/// the tests above cannot see them bunched or repeated, only slower to converge (cargo-mutants
/// found the Halton indices and pixel arithmetic unchecked). On a 64 × 48 image each pass's
/// 256 are a stretch of the Halton sequence (bases 2, 3), so each of the 4 × 3 blocks of
/// 16 × 16 pixels gets 256 / 12 ≈ 21 of them (the sequence's first digits in each base), and
/// the next pass's stretch lands on other pixels.
#[test]
fn culling_probes_spread_over_the_image_and_move_on_each_pass() {
    let (width, height) = (64u32, 48u32);
    let vertices: Vec<EyeVertex> = (0..width * height).map(|pixel| floor_vertex(pixel, Vec3::ZERO)).collect();
    let mut pixels = std::collections::HashSet::new();
    for pass in 0..4 {
        let ctx = PassContext { width, height, seed: 1, pass, max_bounces: 4, sampling: Default::default() };
        let probes = culling_probes(&vertices, &ctx, 256);
        assert_eq!(probes.len(), 256, "pass {pass}");
        let mut blocks = [0u32; 12];
        for p in &probes {
            blocks[(p.pixel / width / 16 * 4 + p.pixel % width / 16) as usize] += 1;
        }
        // 21 or 22 exactly, but for a point that float rounding moves across a block's edge.
        assert!(blocks.iter().all(|n| (19..=24).contains(n)), "pass {pass}: probes per 16 × 16 block {blocks:?}");
        pixels.extend(probes.iter().map(|p| p.pixel));
    }
    // 1024 points of the sequence on 3072 pixels: few share one.
    assert!(pixels.len() > 900, "four passes' probes fell on {} pixels", pixels.len());
}

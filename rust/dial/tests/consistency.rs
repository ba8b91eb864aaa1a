//! With its defaults `dial` converges to the image `path` converges to: its error against a
//! converged reference keeps falling from 1024 to 4096 passes, with no floor. The scene is
//! where the clamp of reflected VPLs bites: diffuse spheres standing on a diffuse floor (their
//! contact shadows and lower halves are lit by the floor close by) under an emissive quad.
mod common;
use common::*;
use dial::session::{RenderSettings, Session};
use dial::{DialSettings, IntegratorKind, Scene};
use glam::Vec3;
use std::sync::{Arc, OnceLock};

const SIZE: u32 = 24;
/// Block means of 4×4 pixels: the clamp's darkening is smooth over a block, the noise of
/// both renders is averaged down by 16.
const BLOCK: u32 = 4;

fn floor_contact() -> Arc<Scene> {
    let mut b = Builder::default();
    let floor = b.material(lambert("floor", 0.7, 0.0));
    let paint = b.material(lambert("paint", 0.6, 0.0));
    let light = b.material(lambert("light", 0.0, 20.0));
    b.quad(Vec3::ZERO, Vec3::X * 4.0, Vec3::Y * 4.0, floor);
    b.sphere(Vec3::new(-0.5, 0.0, 0.4), 0.4, 3, paint);
    b.sphere(Vec3::new(0.45, 0.3, 0.3), 0.3, 3, paint);
    b.quad(Vec3::new(0.5, -0.8, 2.5), Vec3::Y * 0.3, Vec3::X * 0.3, light);
    let mut camera = look_at(Vec3::new(0.0, -2.6, 1.0), Vec3::new(0.0, 0.2, 0.3));
    camera.lens = 40.0;
    Arc::new(Scene::build(b.build(camera)).unwrap())
}

fn render(scene: &Arc<Scene>, integrator: IntegratorKind, passes: u32, seed: u64, dial: DialSettings) -> Vec<f64> {
    let settings = RenderSettings { seed, max_passes: passes, max_bounces: 8, dial, ..RenderSettings::new(SIZE, SIZE, integrator) };
    let mut s = Session::new(scene.clone(), settings).unwrap();
    s.start().unwrap();
    assert!(s.wait(None).unwrap());
    block_means(&s.with_film(|f| f.mean()))
}

fn block_means(image: &[Vec3]) -> Vec<f64> {
    let blocks = SIZE / BLOCK;
    let mut out = vec![0.0; (blocks * blocks) as usize];
    for (i, c) in image.iter().enumerate() {
        let (x, y) = (i as u32 % SIZE / BLOCK, i as u32 / SIZE / BLOCK);
        out[(y * blocks + x) as usize] += c.element_sum() as f64 / (3 * BLOCK * BLOCK) as f64;
    }
    out
}

/// Σ (a - b)² / Σ b² over blocks.
fn rel_mse(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, r)| (x - r).powi(2)).sum::<f64>() / b.iter().map(|r| r * r).sum::<f64>()
}

/// path's reference at 2 × 16384 passes (block means) and its own relMSE (from its two halves),
/// rendered once for all the tests.
fn reference() -> &'static (Vec<f64>, f64) {
    static REFERENCE: OnceLock<(Vec<f64>, f64)> = OnceLock::new();
    REFERENCE.get_or_init(|| {
        let scene = floor_contact();
        let halves = [1, 2].map(|seed| render(&scene, IntegratorKind::Path, 16384, seed, DialSettings::default()));
        let mean = halves[0].iter().zip(&halves[1]).map(|(a, b)| 0.5 * (a + b)).collect();
        // E[(h0 - h1)²] = 2 var(half) and var(reference) = var(half) / 2: a quarter of the halves' relMSE.
        (mean, 0.25 * rel_mse(&halves[0], &halves[1]))
    })
}

/// Independent seeds per pass count: VPL error is heavy-tailed across seeds (one seed's
/// block relMSE at 1024 passes ranged 2.6e-6 to 3.1e-5 over twelve), so the test takes their mean.
const SEEDS: u64 = 6;

/// dial's block relMSE against path's reference at 1024 and 4096 passes (the mean over
/// `SEEDS` seeds), less the reference's own.
fn errors(dial: DialSettings) -> (f64, f64) {
    let scene = floor_contact();
    let (reference, own) = reference();
    let at = |passes| {
        (0..SEEDS).map(|i| rel_mse(&render(&scene, IntegratorKind::Dial, passes, 3 + i, dial), reference) - own).sum::<f64>() / SEEDS as f64
    };
    let (e1024, e4096) = (at(1024), at(4096));
    eprintln!(
        "{dial:?}\n  reference's own relMSE {own:.2e}; dial 1024 passes {e1024:.2e}, 4096 passes {e4096:.2e}, ratio {:.2}",
        e4096 / e1024
    );
    (e1024, e4096)
}

#[test]
fn the_default_error_keeps_falling_from_1024_to_4096_passes() {
    let (e1024, e4096) = errors(DialSettings::default());
    // Without a floor the error of a 4× longer render is a quarter (1/passes); allow half, so
    // that the seeds' noise in the error itself does not fail it. Measured, six seeds:
    // 9.63e-6 → 2.27e-6 (ratio 0.24).
    // With the clamp uncompensated (the paper's default, Dial's before issue 15) it was
    // 6.11e-4 → 6.25e-4 (ratio 1.02, two seeds, clamp 0.1): the darkened contact regions stay.
    assert!(e4096 < 0.5 * e1024, "relMSE {e1024:.2e} at 1024 passes, {e4096:.2e} at 4096");
}

#[test]
fn a_wide_clamp_is_compensated_however_many_short_connections_chain() {
    // At 0.4 of the scene's radius the clamp binds over the spheres and the floor around
    // them, so the compensation's walk often makes several short connections in a row; one
    // stopped at a fixed depth leaves their light out for good. Measured, six seeds:
    // 1.23e-6 → 2.52e-7 (ratio 0.20); with the walk stopped after 3 connections, 5.14e-6 → 3.92e-6
    // (0.76, a failure).
    let (e1024, e4096) = errors(DialSettings { clamp_distance: 0.4, ..DialSettings::default() });
    assert!(e4096 < 0.5 * e1024, "relMSE {e1024:.2e} at 1024 passes, {e4096:.2e} at 4096");
}

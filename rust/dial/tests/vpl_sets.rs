//! Interleaved VPL sets (`ppgi::vpl_sets`): each pixel gathers from one of several independent
//! sets of light paths. On a Cornell box, where most of the light is diffuse interreflection,
//! the sets must leave the image's expectation and each pixel's noise as they are and break up
//! the error neighbouring pixels share (the VPL splotches) into per-pixel grain.
mod common;
use common::*;
use dial::session::{RenderSettings, Session};
use dial::{DialSettings, IntegratorKind, Scene};
use std::sync::Arc;

const SIZE: u32 = 64;
const PASSES: u32 = 8;
const SEEDS: u64 = 24;

fn render(scene: &Arc<Scene>, integrator: IntegratorKind, passes: u32, seed: u64, dial: DialSettings) -> Vec<f64> {
    let settings = RenderSettings { seed, max_passes: passes, max_bounces: 8, dial, ..RenderSettings::new(SIZE, SIZE, integrator) };
    let mut s = Session::new(scene.clone(), settings).unwrap();
    s.start().unwrap();
    assert!(s.wait(None).unwrap());
    s.with_film(|f| f.mean()).iter().map(|c| c.element_sum() as f64 / 3.0).collect()
}

fn box_means(image: &[f64], size: u32) -> Vec<f64> {
    let boxes = SIZE / size;
    let mut out = vec![0.0; (boxes * boxes) as usize];
    for (i, c) in image.iter().enumerate() {
        let (x, y) = (i as u32 % SIZE / size, i as u32 / SIZE / size);
        out[(y * boxes + x) as usize] += c / (size * size) as f64;
    }
    out
}

/// Over the seeds: the mean image, and the variance of each value about it, averaged over the
/// values and divided by the squared image mean (a relative variance).
struct Spread {
    mean: Vec<f64>,
    rel_variance: f64,
}

fn spread(images: &[Vec<f64>]) -> Spread {
    let n = images.len() as f64;
    let len = images[0].len();
    let mean: Vec<f64> = (0..len).map(|i| images.iter().map(|im| im[i]).sum::<f64>() / n).collect();
    let variance: f64 =
        (0..len).map(|i| images.iter().map(|im| (im[i] - mean[i]).powi(2)).sum::<f64>() / (n - 1.0)).sum::<f64>() / len as f64;
    let level = mean.iter().sum::<f64>() / len as f64;
    Spread { mean, rel_variance: variance / (level * level) }
}

#[test]
fn interleaved_sets_turn_vpl_splotches_into_grain_and_keep_the_image() {
    let scene = Arc::new(Scene::build(cornell_box().build(cornell_camera())).unwrap());
    let with = |sets| DialSettings { vpl_sets: sets, ..DialSettings::default() };
    let one: Vec<_> = (1..=SEEDS).map(|seed| render(&scene, IntegratorKind::Dial, PASSES, seed, with(1))).collect();
    let sixteen: Vec<_> = (1..=SEEDS).map(|seed| render(&scene, IntegratorKind::Dial, PASSES, seed, with(16))).collect();
    let at = |images: &[Vec<f64>], size| spread(&images.iter().map(|im| box_means(im, size)).collect::<Vec<_>>());
    let variance_ratio = |size| at(&sixteen, size).rel_variance / at(&one, size).rel_variance;
    for size in [1, 4, 16, 64] {
        println!("{size}×{size} boxes: variance with 16 sets / with one {:.3}", variance_ratio(size));
    }

    // Each variance is from 24 seeds: its own relative error is about √(2/23) ≈ 0.3, more
    // where a few VPLs dominate, so each bound below sits at least 2× from what was measured.
    // A pixel's estimate is the same with 16 sets: as many VPLs, from a set as good as the one
    // (measured 0.99).
    let pixels = variance_ratio(1);
    assert!((0.6..1.6).contains(&pixels), "16 sets' pixel variance is {pixels:.2} of one set's");
    // Over a 16×16 box (measured 0.25) and the whole image (0.083) the error of one set's VPLs
    // is shared by all the pixels; with 16 sets it averages over them. A single shared set
    // gives 1.
    let boxes = variance_ratio(16);
    assert!(boxes < 0.5, "16 sets' variance over 16×16 boxes is {boxes:.2} of one set's");
    let image = variance_ratio(SIZE);
    assert!(image < 0.25, "16 sets' variance of the image mean is {image:.3} of one set's");

    // The expectation is path's: each 8×8 box's mean over the seeds within 5 standard errors
    // of the seeds' spread of that box (64 boxes; path's own noise at 2048 passes is below a
    // tenth of it).
    let reference = box_means(&render(&scene, IntegratorKind::Path, 2048, 99, DialSettings::default()), 8);
    let boxes_16: Vec<Vec<f64>> = sixteen.iter().map(|im| box_means(im, 8)).collect();
    let mean = spread(&boxes_16).mean;
    let mut worst = 0.0f64;
    for (b, (m, r)) in mean.iter().zip(&reference).enumerate() {
        let sd = (boxes_16.iter().map(|im| (im[b] - m).powi(2)).sum::<f64>() / (SEEDS - 1) as f64).sqrt();
        if sd == 0.0 {
            assert!((m - r).abs() < 1e-9 * r.abs().max(1.0), "box {b}: {m} every seed, path {r}");
            continue;
        }
        let z = (m - r) / (sd / (SEEDS as f64).sqrt());
        worst = worst.max(z.abs());
        assert!(z.abs() < 5.0, "box {b}: mean {m:.4} against path's {r:.4}, z {z:.1}");
    }
    println!("8×8 boxes against path: largest |z| {worst:.2}");
}

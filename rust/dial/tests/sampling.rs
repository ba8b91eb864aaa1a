//! Stratified passes (`RenderSettings::stratified`, `math::rng`) against independent ones on
//! the Cornell box: unbiased (the image mean over seeds matches a reference of independent
//! passes within its noise), and closer to the reference at equal passes.
mod common;
use common::*;
use dial::{IntegratorKind, RenderSettings, Scene, Session};
use std::sync::Arc;

const SIZE: u32 = 24;

fn render(scene: &Arc<Scene>, integrator: IntegratorKind, passes: u32, seed: u64, stratified: bool) -> Vec<f64> {
    let settings = RenderSettings { seed, max_passes: passes, stratified, ..RenderSettings::new(SIZE, SIZE, integrator) };
    let mut s = Session::new(scene.clone(), settings).unwrap();
    s.start().unwrap();
    assert!(s.wait(None).unwrap());
    s.with_film(|f| f.mean()).iter().flat_map(|c| [c.x as f64, c.y as f64, c.z as f64]).collect()
}

fn rel_mse(image: &[f64], reference: &[f64]) -> f64 {
    let signal: f64 = reference.iter().map(|r| r * r).sum();
    image.iter().zip(reference).map(|(x, r)| (x - r) * (x - r)).sum::<f64>() / signal
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    0.5 * (v[(v.len() - 1) / 2] + v[v.len() / 2])
}

#[test]
fn stratified_passes_are_unbiased_and_closer_at_equal_passes() {
    let scene = Arc::new(Scene::build(cornell_box().build(cornell_camera())).unwrap());
    for integrator in [IntegratorKind::Path, IntegratorKind::Dial] {
        let halves: Vec<Vec<f64>> = (0..2).map(|k| render(&scene, IntegratorKind::Path, 2048, 100 + k, false)).collect();
        let reference: Vec<f64> = halves[0].iter().zip(&halves[1]).map(|(a, b)| 0.5 * (a + b)).collect();
        let seeds = 0..8u64;
        let errors = |stratified| {
            seeds.clone().map(|seed| rel_mse(&render(&scene, integrator, 32, seed, stratified), &reference)).collect::<Vec<_>>()
        };
        let (stratified, independent) = (median(errors(true)), median(errors(false)));
        eprintln!("{integrator:?}: median relMSE at 32 passes, stratified {stratified:.2e}, independent {independent:.2e}");
        // bench/sampling.py on this box at 64²: 2.3-3.2x at 16-256 passes for both integrators;
        // medians of 8 seeds scatter by ~20 %, so 1.5 leaves room and still fails if
        // stratification did nothing (a ratio near 1).
        assert!(independent > 1.5 * stratified, "{integrator:?}: {stratified:.2e} vs {independent:.2e}");
        // Unbiased: the mean over seeds of the image mean, against the reference's, within
        // four standard errors of the seeds' spread (and the reference's, from its halves).
        let means: Vec<f64> = seeds.clone().map(|seed| mean(&render(&scene, integrator, 32, 200 + seed, true))).collect();
        let m = means.iter().sum::<f64>() / means.len() as f64;
        let var = means.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (means.len() as f64 - 1.0);
        let reference_var = (mean(&halves[0]) - mean(&halves[1])).powi(2) / 4.0;
        let sigma = (var / means.len() as f64 + reference_var).sqrt();
        assert!((m - mean(&reference)).abs() < 4.0 * sigma, "{integrator:?}: {m} vs {} (σ {sigma})", mean(&reference));
    }
}

fn mean(image: &[f64]) -> f64 {
    image.iter().sum::<f64>() / image.len() as f64
}

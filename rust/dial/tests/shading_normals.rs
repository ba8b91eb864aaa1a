//! Light paths across surfaces whose shading normal is not their geometric one (smooth
//! shading, normal maps). Light leaving a VPL or a photon's bounce is transported adjointly:
//! the flux a light path brings is density per area of the real surface, so the cosines the
//! geometry sets are to the geometric normal, and only the BSDF's own cosine is to the shading
//! normal (Veach 1997, 5.3). The image must be the one `path` gives, which gathers radiance
//! with the shading normal's cosine at every vertex, as the rendering equation has it.
mod common;
use dial::session::{RenderSettings, Session};
use dial::testing::{emitter, lambert, Builder};
use dial::{DialSettings, IntegratorKind, Scene};
use glam::Vec3;
use std::sync::Arc;

const SIZE: u32 = 32;
const PASSES: u32 = 64;
const SEEDS: u64 = 16;

/// A floor whose shading normal leans 27° towards a wall; the camera sees only the wall, lit by
/// a small lamp over the floor and by the floor's reflection.
fn leaning_floor() -> Scene {
    let mut b = Builder::default();
    let white = b.material(lambert(0.8));
    let light = b.material(emitter(40.0));
    let floor = b.quad(Vec3::ZERO, Vec3::X, Vec3::Y, white);
    let leaning = Vec3::new(0.5, 0.0, 1.0).normalize().to_array();
    for t in floor {
        b.normals[t as usize] = [leaning; 3];
    }
    b.aimed_quad(1.0, Vec3::new(1.0, 0.0, 0.8), Vec3::new(0.0, 0.0, 0.8), white);
    b.aimed_quad(0.15, Vec3::new(-0.4, 0.0, 1.2), Vec3::new(-0.4, 0.0, 0.0), light);
    b.build(Vec3::new(-0.8, 0.0, 0.9), Vec3::new(1.0, 0.0, 0.9))
}

fn image_mean(scene: &Arc<Scene>, integrator: IntegratorKind, passes: u32, seed: u64) -> f64 {
    let settings = RenderSettings {
        seed,
        max_passes: passes,
        max_bounces: 8,
        dial: DialSettings::default(),
        ..RenderSettings::new(SIZE, SIZE, integrator)
    };
    let mut s = Session::new(scene.clone(), settings).unwrap();
    s.start().unwrap();
    assert!(s.wait(None).unwrap());
    let film = s.with_film(|f| f.mean());
    film.iter().map(|c| c.element_sum() as f64 / 3.0).sum::<f64>() / film.len() as f64
}

#[test]
fn vpls_on_a_smooth_shaded_floor_light_the_wall_as_path_does() {
    let scene = Arc::new(leaning_floor());
    let means: Vec<f64> = (1..=SEEDS).map(|seed| image_mean(&scene, IntegratorKind::Dial, PASSES, seed)).collect();
    let n = SEEDS as f64;
    let mean = means.iter().sum::<f64>() / n;
    let sd = (means.iter().map(|m| (m - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    let reference = image_mean(&scene, IntegratorKind::Path, 8192, 99);
    let z = (mean - reference) / (sd / n.sqrt());
    println!("dial {mean:.5} ± {:.5} over {SEEDS} seeds, path {reference:.5}: ratio {:.4}, z {z:.2}", sd / n.sqrt(), mean / reference);
    // The seeds' spread of the image mean is the dial estimate's standard error (the passes of
    // one render are not independent, so no within-render split is used); path's 8192 passes
    // carry about a tenth of it. |z| < 4.5 holds a correct estimator with room for a heavy
    // tail of 16 seeds. Transporting the VPLs' light with the shading normal's cosines made the
    // image 1.313 of path's (z 289); adjointly it is 1.0022 (z 1.8).
    assert!(z.abs() < 4.5, "dial {mean:.5} ± {:.5} against path {reference:.5} (z {z:.1})", sd / n.sqrt());
}

//! Lazy spectral rendering (the paper's Section 6, `dial::spectral`): the recolouring is
//! unbiased, Cauchy's IOR has the requested n_d and Abbe number, only dispersive materials
//! cost anything, a path keeps its wavelength, and a prism rendered by the reference
//! integrator separates blue from red the way refraction says it must.
mod common;
use common::*;
use dial::math::{rng::Purpose, Sampler};
use dial::spectral::{self, PathSpectrum, LAMBDA_C, LAMBDA_D, LAMBDA_F, LAMBDA_MAX, LAMBDA_MIN};
use dial::{Component, IntegratorKind, Layer, LayerKind, Material, RenderSettings, Scene, Session};
use glam::Vec3;
use std::borrow::Cow;
use std::sync::Arc;

fn glass(ior: f32, dispersion: f32) -> Material {
    let layer = |kind, fresnel| Layer { kind, kappa: 1.0, color: Vec3::ONE, ior, weight: 1.0, fresnel };
    Material {
        name: "glass".into(),
        components: vec![Component { weight: 1.0, layers: vec![layer(LayerKind::Reflect, true), layer(LayerKind::Transmit, false)] }],
        emission: Vec3::ZERO,
        dispersion,
        specular_threshold: dial::material::SPECULAR_THRESHOLD,
        camera: Default::default(),
        transparency: 0.0,
        textures: None,
    }
}

fn iors(m: &Material) -> Vec<f32> {
    m.layers().map(|l| l.ior).collect()
}

#[test]
fn responses_are_normalised_and_positive_over_the_range() {
    // Midpoint rule over 0.01 nm steps: ∫φ_c = 1 to far better than 1e-4.
    let n = 34_000;
    let h = (LAMBDA_MAX - LAMBDA_MIN) as f64 / n as f64;
    for c in 0..3 {
        let integral: f64 = (0..n).map(|i| spectral::response(c, LAMBDA_MIN + ((i as f64 + 0.5) * h) as f32) as f64 * h).sum();
        assert!((integral - 1.0).abs() < 1e-4, "channel {c}: ∫φ = {integral}");
        assert!(spectral::response(c, LAMBDA_MIN) > 0.0 && spectral::response(c, LAMBDA_MAX) > 0.0);
        assert_eq!(spectral::response(c, LAMBDA_MIN - 1.0), 0.0);
        assert_eq!(spectral::response(c, f32::NAN), 0.0);
    }
    // Blue light is blue, red light red.
    let blue = spectral::response_rgb(450.0);
    let red = spectral::response_rgb(640.0);
    assert!(blue.z > 5.0 * blue.x.max(blue.y) && red.x > 5.0 * red.y.max(red.z), "{blue} {red}");
}

/// (a) E[C'] = C: the mean recoloured throughput of n samples is within 5 standard errors
/// (each channel's sample standard deviation / √n; a false failure has probability < 1e-6
/// per channel) of the input, for white, saturated, dim, unbalanced and one-channel colours.
#[test]
fn recolouring_is_unbiased() {
    let n = 200_000;
    for color in [
        Vec3::ONE,
        Vec3::new(0.9, 0.1, 0.05),
        Vec3::new(0.02, 0.5, 0.9),
        Vec3::new(0.0, 0.0, 3.0),
        Vec3::new(1e-3, 1e-5, 0.0),
        Vec3::new(5.0, 0.0, 1.0),
    ] {
        let mut s = Sampler::new(3, 0, Purpose::Pixel, 17);
        let (mut sum, mut sum2) = (glam::DVec3::ZERO, glam::DVec3::ZERO);
        let bound = color.x + color.y + color.z;
        for _ in 0..n {
            let (lambda, c) = spectral::sample_wavelength(color, s.next_f32()).expect("a colour gets a wavelength");
            assert!((LAMBDA_MIN..=LAMBDA_MAX).contains(&lambda));
            assert!(c.is_finite() && c.min_element() >= 0.0 && c.max_element() <= bound * (1.0 + 1e-6), "{color} -> {c}");
            // A channel the path did not carry stays dark.
            for k in 0..3 {
                if color[k] == 0.0 {
                    assert_eq!(c[k], 0.0);
                }
            }
            sum += c.as_dvec3();
            sum2 += c.as_dvec3() * c.as_dvec3();
        }
        let mean = sum / n as f64;
        let se = ((sum2 / n as f64 - mean * mean).max(glam::DVec3::ZERO) / n as f64).powf(0.5);
        for k in 0..3 {
            let err = (mean[k] - color[k] as f64).abs();
            assert!(err <= 5.0 * se[k] + 1e-6 * color[k] as f64, "{color}, channel {k}: mean {} ± {}", mean[k], se[k]);
        }
    }
}

#[test]
fn nothing_to_recolour_takes_no_wavelength() {
    for c in [Vec3::ZERO, Vec3::new(f32::NAN, 1.0, 1.0), Vec3::new(f32::INFINITY, 0.0, 0.0), Vec3::new(-1.0, 1.0, 1.0)] {
        assert!(spectral::sample_wavelength(c, 0.3).is_none(), "{c}");
        let mut path = PathSpectrum::default();
        let mut t = c;
        let m = glass(1.5, 0.05);
        let seen = spectral::resolve(Cow::Borrowed(&m), &mut path, &mut t, 0.3);
        assert!(matches!(seen, Cow::Borrowed(_)) && path.wavelength.is_none());
        assert!(t == c || (t.x.is_nan() && c.x.is_nan()));
    }
    // Extreme but finite throughputs and u stay finite and bounded.
    for (c, u) in [
        (Vec3::splat(f32::MAX), 0.5),
        (Vec3::new(1e-38, 0.0, 1e-30), 0.999_999_9),
        (Vec3::ONE, f32::NAN),
        (Vec3::ONE, 1.0),
        (Vec3::ONE, -3.0),
    ] {
        if let Some((lambda, t)) = spectral::sample_wavelength(c, u) {
            assert!(lambda.is_finite() && t.is_finite() && t.min_element() >= 0.0, "{c} {u}: {lambda} {t}");
        }
    }
}

/// (b) n(587.6 nm) = n_d and (n_d − 1)/(n_F − n_C) = V; blue refracts more than red.
#[test]
fn cauchy_ior_has_the_requested_index_and_abbe_number() {
    for n_d in [1.33f32, 1.5, 1.75, 2.4] {
        for v in [15.0f32, 20.0, 36.0, 64.0] {
            let ior = |l| spectral::cauchy_ior(n_d, 1.0 / v, l);
            assert!((ior(LAMBDA_D) - n_d).abs() < 1e-5, "n_d {n_d} V {v}: {}", ior(LAMBDA_D));
            let abbe = (n_d - 1.0) / (ior(LAMBDA_F) - ior(LAMBDA_C));
            assert!((abbe - v).abs() < 1e-3 * v, "n_d {n_d} V {v}: Abbe number {abbe}");
            assert!(ior(420.0) > ior(LAMBDA_D) && ior(LAMBDA_D) > ior(700.0));
        }
    }
    assert_eq!(spectral::cauchy_ior(1.5, 0.0, 450.0), 1.5);
    // Absurd dispersion keeps glass denser than air; unusable inputs give n_d back.
    assert!(spectral::cauchy_ior(1.5, 50.0, 720.0) >= 1.0);
    assert!(spectral::cauchy_ior(1.5, 50.0, 380.0).is_finite());
    assert_eq!(spectral::cauchy_ior(1.5, f32::NAN, 450.0), 1.5);
}

/// (c) Non-dispersive materials cost nothing: borrowed, no wavelength, throughput untouched;
/// also for a path that already has a wavelength.
#[test]
fn non_dispersive_materials_are_borrowed() {
    let m = glass(1.5, 0.0);
    let mut path = PathSpectrum::default();
    let mut t = Vec3::new(0.3, 0.6, 0.9);
    let seen = spectral::resolve(Cow::Borrowed(&m), &mut path, &mut t, 0.42);
    assert!(matches!(seen, Cow::Borrowed(_)));
    assert_eq!((path.wavelength, t), (None, Vec3::new(0.3, 0.6, 0.9)));
    assert!(matches!(spectral::at_wavelength(Cow::Borrowed(&m), &path), Cow::Borrowed(_)));

    let mut path = PathSpectrum { wavelength: Some(450.0) };
    let seen = spectral::resolve(Cow::Borrowed(&m), &mut path, &mut t, 0.42);
    assert!(matches!(seen, Cow::Borrowed(_)));
    assert_eq!((path.wavelength, t), (Some(450.0), Vec3::new(0.3, 0.6, 0.9)));
    assert!(matches!(spectral::at_wavelength(Cow::Borrowed(&m), &path), Cow::Borrowed(_)));
    // An RGB path gathering at a dispersive material sees the scene's material.
    assert!(matches!(spectral::at_wavelength(Cow::Borrowed(&glass(1.5, 0.05)), &PathSpectrum::default()), Cow::Borrowed(_)));
}

/// (d) The first dispersive hit samples λ and recolours; later dispersive materials use the
/// same λ (each its own Cauchy fit) without touching the throughput again.
#[test]
fn a_path_keeps_its_wavelength() {
    let first = glass(1.5, 0.05);
    let second = glass(1.7, 1.0 / 30.0);
    let mut path = PathSpectrum::default();
    let mut t = Vec3::ONE;
    let seen = spectral::resolve(Cow::Borrowed(&first), &mut path, &mut t, 0.8);
    let lambda = path.wavelength.expect("a dispersive hit gives the path a wavelength");
    assert!(matches!(seen, Cow::Owned(_)));
    assert_ne!(t, Vec3::ONE);
    assert!(iors(&seen).iter().all(|&n| n == spectral::cauchy_ior(1.5, 0.05, lambda)));
    let recoloured = t;
    for u in [0.0, 0.3, 0.99] {
        let seen = spectral::resolve(Cow::Borrowed(&second), &mut path, &mut t, u);
        assert_eq!((path.wavelength, t), (Some(lambda), recoloured));
        assert!(iors(&seen).iter().all(|&n| n == spectral::cauchy_ior(1.7, 1.0 / 30.0, lambda)));
        assert_eq!(iors(&spectral::at_wavelength(Cow::Borrowed(&second), &path)), iors(&seen));
    }
    // Everything but the IORs is the scene's material.
    let mut expected = second.clone();
    expected.components[0].layers.iter_mut().for_each(|l| l.ior = spectral::cauchy_ior(1.7, 1.0 / 30.0, lambda));
    assert_eq!(*spectral::at_wavelength(Cow::Borrowed(&second), &path), expected);
}

// ---------------------------------------------------------------------------------------
// (e) A prism seen by the reference integrator.

/// Triangles of a closed convex polyhedron given as faces (vertex loops), wound outwards.
fn convex_mesh(faces: &[Vec<Vec3>], positions: &mut Vec<[f32; 3]>, triangles: &mut Vec<[u32; 3]>) {
    let centre = faces.iter().flatten().copied().sum::<Vec3>() / faces.iter().map(|f| f.len()).sum::<usize>() as f32;
    for face in faces {
        for i in 1..face.len() - 1 {
            let (a, b, c) = (face[0], face[i], face[i + 1]);
            let outward = (b - a).cross(c - a).dot(a - centre) > 0.0;
            let base = positions.len() as u32;
            positions.extend([a, b, c].map(|p| p.to_array()));
            triangles.push(if outward { [base, base + 1, base + 2] } else { [base, base + 2, base + 1] });
        }
    }
}

const APEX: f32 = 25.0; // degrees
const SLIT_Y: f32 = 6.0;

/// Where a camera ray along +y lands on the slit plane through a prism of index `n`: it
/// enters the front face (y = 1) unrefracted and leaves the back face, tilted by the apex
/// angle, bent towards the base (+x).
fn landing_x(n: f32) -> f32 {
    let a = APEX.to_radians();
    let exit = (n * a.sin()).asin();
    let y_exit = 1.0 + 1.5 * a.tan();
    (SLIT_Y - y_exit) * (exit - a).tan()
}

/// Camera at the origin looking +y through a glass prism (apex angle 25° at x = −1.5, base at
/// x = +1.5, refracting edges along z) at a thin vertical emissive slit 6 m away, placed where
/// the central ray lands for n_d. Returns the x centroid (pixels) of the R and B images.
fn prism_centroids(ior: f32, dispersion: f32) -> (f64, f64) {
    let (w, h) = (96u32, 8u32);
    let a = APEX.to_radians();
    let z = 1.0;
    let (p1, p2) = (Vec3::new(-1.5, 1.0, 0.0), Vec3::new(1.5, 1.0, 0.0));
    let p3 = Vec3::new(1.5, 1.0 + 3.0 * a.tan(), 0.0);
    let up = Vec3::new(0.0, 0.0, z);
    let mut positions = Vec::new();
    let mut triangles = Vec::new();
    convex_mesh(
        &[
            vec![p1 - up, p2 - up, p2 + up, p1 + up],
            vec![p2 - up, p3 - up, p3 + up, p2 + up],
            vec![p3 - up, p1 - up, p1 + up, p3 + up],
            vec![p1 - up, p2 - up, p3 - up],
            vec![p1 + up, p2 + up, p3 + up],
        ],
        &mut positions,
        &mut triangles,
    );
    let prism_tris = triangles.len();
    // The slit: 2 cm wide (0.19°, about 2 pixels), facing the camera.
    let x = landing_x(1.5);
    let base = positions.len() as u32;
    for p in [[x - 0.01, SLIT_Y, -z], [x + 0.01, SLIT_Y, -z], [x + 0.01, SLIT_Y, z], [x - 0.01, SLIT_Y, z]] {
        positions.push(p);
    }
    triangles.extend([[base, base + 1, base + 2], [base, base + 2, base + 3]]);
    let mut ids = vec![0u32; prism_tris];
    ids.extend([1, 1]);
    let mut camera = look_at(Vec3::ZERO, Vec3::Y);
    camera.lens = 200.0; // 10.3° across 96 pixels: 0.107° a pixel
    let desc = scene(positions, triangles, ids, vec![glass(ior, dispersion), lambert("slit", 0.0, 1.0)], camera);
    let scene = Arc::new(Scene::build(desc).unwrap());
    let settings = RenderSettings { seed: 3, max_passes: 48, max_bounces: 8, ..RenderSettings::new(w, h, IntegratorKind::Path) };
    let mut s = Session::new(scene, settings).unwrap();
    s.start().unwrap();
    assert!(s.wait(None).unwrap());
    let pixels = s.with_film(|f| f.mean());
    assert!(pixels.iter().all(|c| c.is_finite() && c.min_element() >= 0.0));
    let centroid = |k: usize| {
        let (mut m0, mut m1) = (0.0f64, 0.0f64);
        for (i, c) in pixels.iter().enumerate() {
            let px = (i % w as usize) as f64 + 0.5;
            m0 += c[k] as f64;
            m1 += c[k] as f64 * px;
        }
        assert!(m0 > 0.0, "the slit is visible through the prism (channel {k})");
        m1 / m0
    };
    (centroid(0), centroid(2))
}

/// The mean index channel k sees: ∫ φ_k(λ) n(λ) dλ.
fn channel_ior(k: usize, n_d: f32, dispersion: f32) -> f64 {
    let steps = 3400;
    let h = (LAMBDA_MAX - LAMBDA_MIN) as f64 / steps as f64;
    (0..steps)
        .map(|i| {
            let l = LAMBDA_MIN + ((i as f64 + 0.5) * h) as f32;
            spectral::response(k, l) as f64 * spectral::cauchy_ior(n_d, dispersion, l) as f64 * h
        })
        .sum()
}

/// With dispersion 0 the red and blue images of the slit coincide (the path never takes a
/// wavelength, so the channels are identical). With V = 20 the blue image is displaced from
/// the red one in the direction a higher index moves the image (blue refracts more), by the
/// amount the channels' mean indices predict: the image position is measured for n_d and
/// n_d + 0.02 without dispersion, and the shift is linear in n over these small changes.
#[test]
fn a_prism_separates_blue_from_red() {
    let (n_d, dispersion) = (1.5f32, 0.05f32);
    let (r0, b0) = prism_centroids(n_d, 0.0);
    assert!((r0 - b0).abs() < 1e-3, "no dispersion: red {r0} vs blue {b0}");
    assert!((r0 - 48.0).abs() < 8.0, "the slit is imaged near the centre ({r0})");
    let (r_hi, _) = prism_centroids(n_d + 0.02, 0.0);
    let per_index = (r_hi - r0) / 0.02; // pixels per unit of index
    assert!(per_index.abs() > 100.0, "a higher index moves the image ({per_index} px per unit)");
    let (r, b) = prism_centroids(n_d, dispersion);
    let predicted = per_index * (channel_ior(2, n_d, dispersion) - channel_ior(0, n_d, dispersion));
    let measured = b - r;
    eprintln!("red {r:.2} blue {b:.2}: blue − red = {measured:.2} px, predicted {predicted:.2} px (n_d image at {r0:.2})");
    assert!(measured * predicted > 0.0 && measured.abs() > 2.0, "blue is displaced towards higher index: {measured} vs {predicted}");
    assert!((measured - predicted).abs() < 0.25 * predicted.abs(), "{measured} vs {predicted}");
    // Red and blue lie on either side of the d-line image.
    assert!((r - r0) * (b - r0) < 0.0, "red {r}, blue {b}, d {r0}");
}

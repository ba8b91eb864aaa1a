//! VPLs and the reference against a closed-form integral: the one-bounce radiance at a floor
//! point beside a wall lit by a point light, ∫_wall f_x f_y E_y G dA, by midpoint quadrature.
mod common;
use common::*;
use dial::integrator::ppgi::eye_paths::EyeVertex;
use dial::integrator::ppgi::vpl;
use dial::integrator::PassContext;
use dial::spectral::PathSpectrum;
use dial::Scene;
use glam::Vec3;
use std::f32::consts::PI;

const LIGHT: Vec3 = Vec3::new(0.5, 0.0, 2.5);
const POWER: f32 = 300.0;
const ALBEDO: f32 = 0.8;

fn floor_and_wall() -> Scene {
    let mut b = Builder::default();
    let white = b.material(lambert("white", ALBEDO, 0.0));
    b.quad(Vec3::new(0.0, 0.5, 0.0), Vec3::X * 1.5, Vec3::Y * 1.5, white);
    b.quad(Vec3::new(0.0, 2.0, 1.5), Vec3::Z * 1.5, Vec3::X * 1.5, white);
    let mut desc = b.build(look_at(Vec3::new(0.0, 0.2, 1.0), Vec3::new(0.0, 2.0, 0.2)));
    desc.lights.push(dial::LightDesc {
        shape: dial::LightShape::Point { radius: 0.0, soft_falloff: false },
        power: Vec3::splat(POWER),
        position: LIGHT,
        direction: Vec3::NEG_Z,
        axis_u: Vec3::X,
        axis_v: Vec3::Y,
    });
    Scene::build(desc).unwrap()
}

/// One-bounce radiance at floor point x off the wall (y = 2, x ∈ ±1.5, z ∈ 0..3), 600² cells.
fn quadrature(x: Vec3) -> f64 {
    let n = 600;
    let f = ALBEDO / PI;
    let mut total = 0.0f64;
    for i in 0..n {
        for j in 0..n {
            let y = Vec3::new(-1.5 + 3.0 * (i as f32 + 0.5) / n as f32, 2.0, 3.0 * (j as f32 + 0.5) / n as f32);
            let to_light = LIGHT - y;
            let e_y = POWER / (4.0 * PI) * to_light.normalize().dot(Vec3::NEG_Y).max(0.0) / to_light.length_squared();
            let d = y - x;
            let g = d.normalize().dot(Vec3::Z).max(0.0) * (-d.normalize()).dot(Vec3::NEG_Y).max(0.0) / d.length_squared();
            total += (f * f * e_y * g) as f64 * 9.0 / (n * n) as f64;
        }
    }
    total
}

#[test]
fn one_bounce_vpl_light_matches_the_closed_form_integral() {
    let scene = floor_and_wall();
    let x = Vec3::new(-0.3, 1.3, 0.0);
    let exact = quadrature(x);
    let sp = dial::scene::SurfacePoint {
        p: x,
        ng: Vec3::Z,
        ns: Vec3::Z,
        prim: 0,
        material: 0,
        offset: dial::ray::spawn_offset(x),
        b1: 0.0,
        b2: 0.0,
    };
    let v = EyeVertex {
        pixel: 0,
        sp,
        wo: Vec3::new(0.0, -0.7, 0.7).normalize(),
        throughput: Vec3::ONE,
        radius: 0.01,
        specular: false,
        spectrum: PathSpectrum::default(),
        footprint: Default::default(),
    };
    let shading = v.shading(&scene);
    // Each pass's 16 light paths give one independent estimate; their spread gives the error.
    let passes = 4000;
    let (mut sum, mut sum2, mut rays) = (0.0f64, 0.0f64, 0);
    for pass in 0..passes {
        let vpls =
            vpl::generate(&scene, &PassContext { width: 1, height: 1, seed: 1, pass, max_bounces: 1, sampling: Default::default() }, 16);
        let e: f64 = vpls
            .surface
            .iter()
            .map(|s| vpl::illuminate_surface(&scene, &shading, &vpl::PreparedVpl::new(&scene, s), f32::INFINITY, &mut rays).x as f64)
            .sum();
        sum += e;
        sum2 += e * e;
    }
    let mean = sum / passes as f64;
    let se = ((sum2 / passes as f64 - mean * mean) / passes as f64).sqrt();
    // 5 standard errors, plus the quadrature's own error (600² midpoint cells: < 0.1 %).
    assert!((mean - exact).abs() < 5.0 * se + 1e-3 * exact, "VPLs {mean} ± {se} vs {exact}");
}

#[test]
fn one_bounce_path_traced_light_matches_the_closed_form_integral() {
    let scene = floor_and_wall();
    let x = Vec3::new(-0.3, 1.3, 0.0);
    let exact = quadrature(x);
    let camera = Vec3::new(0.0, 0.2, 1.0);
    let ray = dial::ray::Ray::new(camera, (x - camera).normalize());
    // Bounces 1 minus bounces 0 at the same samples: the one-bounce part alone.
    let n = 200_000;
    let (mut sum, mut sum2) = (0.0f64, 0.0f64);
    for k in 0..n {
        let mut part = 0.0f64;
        for (sign, bounces) in [(1.0, 1u32), (-1.0, 0)] {
            let mut s = dial::math::Sampler::new(3, k, dial::math::rng::Purpose::Pixel, 0);
            let mut rays = 0;
            part += sign * dial::integrator::path::li(&scene, ray, bounces, &mut s, &mut rays).x as f64;
        }
        sum += part;
        sum2 += part * part;
    }
    let mean = sum / n as f64;
    let se = ((sum2 / n as f64 - mean * mean) / n as f64).sqrt();
    assert!((mean - exact).abs() < 5.0 * se + 1e-3 * exact, "path {mean} ± {se} vs {exact}");
}

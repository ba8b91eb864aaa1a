//! Emitter sampling: the pdf `sample_li` reports integrates to one over the light's solid
//! angle (so mean(1/pdf) is the subtended solid angle), agrees with the pdf a BSDF-sampled
//! ray is weighted with, and lights are chosen in proportion to power.
mod common;
use dial::emitter::{Emitters, LightDesc, LightShape};
use dial::math::{rng::Purpose, Sampler};
use glam::Vec3;
use std::f32::consts::PI;

fn light(shape: LightShape, power: f32, position: Vec3) -> LightDesc {
    LightDesc { shape, power: Vec3::splat(power), position, direction: Vec3::NEG_Z, axis_u: Vec3::X, axis_v: Vec3::Y }
}

fn emitters(lights: &[LightDesc]) -> Emitters {
    Emitters::build(&[], &[], &[], lights, None, Vec3::ZERO, 1.0).unwrap()
}

/// mean(1/pdf) over n samples with its standard error.
fn solid_angle_estimate(e: &Emitters, p: Vec3, n: usize) -> (f64, f64) {
    let mut s = Sampler::new(11, 0, Purpose::Pixel, 0);
    let mut sum = 0.0f64;
    let mut sum2 = 0.0f64;
    for _ in 0..n {
        let x = e.sample_li(p, s.next_f32(), s.next_2d()).map_or(0.0, |ls| 1.0 / ls.pdf as f64);
        sum += x;
        sum2 += x * x;
    }
    let mean = sum / n as f64;
    (mean, ((sum2 / n as f64 - mean * mean).max(0.0) / n as f64).sqrt())
}

#[test]
fn sphere_light_pdf_covers_its_cone_exactly() {
    let e = emitters(&[light(LightShape::Point { radius: 0.5 }, 10.0, Vec3::new(0.0, 0.0, 3.0))]);
    let (omega, _) = solid_angle_estimate(&e, Vec3::ZERO, 1000);
    let cos_max = (1.0f64 - 0.25 / 9.0).sqrt();
    // The cone pdf is constant, so every sample gives the exact solid angle.
    assert!((omega - 2.0 * std::f64::consts::PI * (1.0 - cos_max)).abs() < 1e-4, "{omega}");
}

#[test]
fn area_light_pdf_integrates_to_its_solid_angle() {
    // Rectangle of half sides a, b at distance d on its axis: Ω = 4 asin(ab / √((a²+d²)(b²+d²))).
    let (a, b, d) = (0.5f64, 0.25f64, 1.0f64);
    let e = emitters(&[light(LightShape::Area { ellipse: false, size_u: 1.0, size_v: 0.5 }, 10.0, Vec3::new(0.0, 0.0, 1.0))]);
    let (omega, se) = solid_angle_estimate(&e, Vec3::ZERO, 200_000);
    let exact = 4.0 * (a * b / ((a * a + d * d) * (b * b + d * d)).sqrt()).asin();
    assert!((omega - exact).abs() < 5.0 * se, "{omega} ± {se} vs {exact}");
    // Behind the light (it is one-sided) nothing is sampled.
    assert!(e.sample_li(Vec3::new(0.0, 0.0, 2.0), 0.5, glam::Vec2::splat(0.5)).is_none());
}

#[test]
fn triangle_light_pdf_integrates_to_its_solid_angle() {
    let verts = dial::accel::TriangleVerts { p0: Vec3::new(-1.0, -1.0, 1.0), p1: Vec3::new(1.0, -1.0, 1.0), p2: Vec3::new(0.0, 1.0, 1.0) };
    let mat = common::lambert("glow", 0.0, 2.0);
    let e = Emitters::build(&[verts], &[0], &[mat], &[], None, Vec3::ZERO, 1.0).unwrap();
    let (omega, se) = solid_angle_estimate(&e, Vec3::ZERO, 200_000);
    // Van Oosterom & Strackee's solid angle of a triangle.
    let (r1, r2, r3) = (verts.p0.as_dvec3(), verts.p1.as_dvec3(), verts.p2.as_dvec3());
    let num = r1.dot(r2.cross(r3)).abs();
    let den = r1.length() * r2.length() * r3.length() + r1.dot(r2) * r3.length() + r1.dot(r3) * r2.length() + r2.dot(r3) * r1.length();
    let exact = 2.0 * num.atan2(den);
    assert!((omega - exact).abs() < 5.0 * se, "{omega} ± {se} vs {exact}");
    // The pdf a BSDF-sampled ray hitting the triangle is weighted with equals sample_li's.
    let mut s = Sampler::new(5, 0, Purpose::Pixel, 1);
    for _ in 0..100 {
        let ls = e.sample_li(Vec3::ZERO, s.next_f32(), s.next_2d()).unwrap();
        let pdf = e.pdf_li_triangle(0, Vec3::ZERO, ls.p);
        assert!((pdf - ls.pdf).abs() < 1e-4 * ls.pdf);
    }
}

#[test]
fn sun_disc_pdf_and_radiance_give_its_irradiance() {
    let angle = 0.1f32;
    let e = emitters(&[light(LightShape::Sun { angle }, 3.0, Vec3::ZERO)]);
    let mut s = Sampler::new(2, 0, Purpose::Pixel, 0);
    // Irradiance on a surface facing the sun: mean(L cos / pdf) = the sun's strength in W/m².
    let n = 20_000;
    let e_sum: f32 = (0..n).map(|_| e.sample_li(Vec3::ZERO, 0.5, s.next_2d()).map_or(0.0, |ls| ls.li.x * ls.wi.z / ls.pdf)).sum();
    assert!((e_sum / n as f32 - 3.0).abs() < 3e-3, "{}", e_sum / n as f32);
    let (l, pdf) = e.escaped(Vec3::Z)[0];
    assert!(l.x > 0.0 && pdf > 0.0 && e.escaped(Vec3::X).is_empty());
    let _ = PI;
}

#[test]
fn lights_are_chosen_in_proportion_to_power() {
    let e = emitters(&[light(LightShape::Point { radius: 0.0 }, 10.0, Vec3::Z), light(LightShape::Point { radius: 0.0 }, 30.0, -Vec3::Z)]);
    assert!((e.selection_pmf(0) - 0.25).abs() < 1e-6 && (e.selection_pmf(1) - 0.75).abs() < 1e-6);
    // Zero-power lights are left out, so a scene of them has no emitters at all.
    assert!(emitters(&[light(LightShape::Point { radius: 0.0 }, 0.0, Vec3::Z)]).is_empty());
}

//! Emitter sampling: the pdf `sample_li` reports integrates to one over the light's solid
//! angle (so mean(1/pdf) is the subtended solid angle), agrees with the pdf a BSDF-sampled
//! ray is weighted with, and lights are chosen in proportion to power.
mod common;
use dial::emitter::{EmissiveSurfaces, Emitters, LightChoice, LightDesc, LightShape};
use dial::material::textured::SceneTextures;
use dial::math::{rng::Purpose, Sampler};
use glam::Vec3;
use std::f32::consts::PI;

fn light(shape: LightShape, power: f32, position: Vec3) -> LightDesc {
    LightDesc { shape, power: Vec3::splat(power), position, direction: Vec3::NEG_Z, axis_u: Vec3::X, axis_v: Vec3::Y }
}

fn emitters(lights: &[LightDesc]) -> Emitters {
    let textures = SceneTextures::default();
    let surfaces = EmissiveSurfaces { tris: &[], material_ids: &[], materials: &[], textures: &textures, instanced: Vec::new() };
    Emitters::build(&surfaces, lights, None, None, Vec3::ZERO, 1.0).unwrap()
}

/// mean(1/pdf) over n samples with its standard error.
/// A triangle 1 m above the origin, facing it.
fn glowing_triangle_verts() -> dial::accel::TriangleVerts {
    dial::accel::TriangleVerts { p0: Vec3::new(-1.0, -1.0, 1.0), p1: Vec3::new(1.0, -1.0, 1.0), p2: Vec3::new(0.0, 1.0, 1.0) }
}

/// The emitters of one emissive Lambertian triangle (strength 2) and nothing else.
fn glowing_triangle(verts: dial::accel::TriangleVerts) -> Emitters {
    let textures = SceneTextures::default();
    let (tris, materials) = ([verts], [common::lambert("glow", 0.0, 2.0)]);
    let surfaces = EmissiveSurfaces { tris: &tris, material_ids: &[0], materials: &materials, textures: &textures, instanced: Vec::new() };
    Emitters::build(&surfaces, &[], None, None, Vec3::ZERO, 1.0).unwrap()
}

fn solid_angle_estimate(e: &Emitters, p: Vec3, n: usize) -> (f64, f64) {
    let mut s = Sampler::new(11, 0, Purpose::Pixel, 0);
    let mut sum = 0.0f64;
    let mut sum2 = 0.0f64;
    for _ in 0..n {
        let x = e.sample_li(p, Vec3::ZERO, s.next_f32(), s.next_2d()).map_or(0.0, |ls| 1.0 / ls.pdf as f64);
        sum += x;
        sum2 += x * x;
    }
    let mean = sum / n as f64;
    (mean, ((sum2 / n as f64 - mean * mean).max(0.0) / n as f64).sqrt())
}

#[test]
fn sphere_light_pdf_covers_its_cone_exactly() {
    let e = emitters(&[light(LightShape::Point { radius: 0.5, soft_falloff: false }, 10.0, Vec3::new(0.0, 0.0, 3.0))]);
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
    let exact = 4.0 * (a * b / ((a * a + d * d) * (b * b + d * d)).sqrt()).asin();
    // Seen face on from here (sampled by area: its samples' weights vary by 1.5×) and from
    // near its plane (by solid angle, where each sample gives Ω to the f32 pdf).
    let (omega, se) = solid_angle_estimate(&e, Vec3::ZERO, 200_000);
    assert!((omega - exact).abs() < 5.0 * se, "{omega} ± {se} vs {exact}");
    let p = Vec3::new(0.0, 0.0, 0.9);
    let (omega, se) = solid_angle_estimate(&e, p, 1000);
    let exact = 4.0 * (a * b / ((a * a + 0.01) * (b * b + 0.01)).sqrt()).asin();
    assert!(se < 1e-6 * exact && (omega - exact).abs() < 1e-5 * exact, "{omega} ± {se} vs {exact}");
    // Behind the light (it is one-sided) nothing is sampled.
    assert!(e.sample_li(Vec3::new(0.0, 0.0, 2.0), Vec3::ZERO, 0.5, glam::Vec2::splat(0.5)).is_none());
}

#[test]
fn triangle_light_pdf_integrates_to_its_solid_angle() {
    let verts = glowing_triangle_verts();
    let e = glowing_triangle(verts);
    let (omega, se) = solid_angle_estimate(&e, Vec3::ZERO, 200_000);
    // Van Oosterom & Strackee's solid angle of a triangle.
    let (r1, r2, r3) = (verts.p0.as_dvec3(), verts.p1.as_dvec3(), verts.p2.as_dvec3());
    let num = r1.dot(r2.cross(r3)).abs();
    let den = r1.length() * r2.length() * r3.length() + r1.dot(r2) * r3.length() + r1.dot(r3) * r2.length() + r2.dot(r3) * r1.length();
    let exact = 2.0 * num.atan2(den);
    // Sampled by solid angle from here (each sample gives Ω to f32's precision); by area, 5
    // standard errors.
    assert!((omega - exact).abs() < 5.0 * se + 1e-5 * exact, "{omega} ± {se} vs {exact}");
    // The pdf a BSDF-sampled ray hitting the triangle is weighted with equals sample_li's.
    let mut s = Sampler::new(5, 0, Purpose::Pixel, 1);
    for _ in 0..100 {
        let ls = e.sample_li(Vec3::ZERO, Vec3::Z, s.next_f32(), s.next_2d()).unwrap();
        let pdf = e.pdf_li_triangle(0, Vec3::ZERO, Vec3::Z, ls.p, LightChoice::AtPoint);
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
    let e_sum: f32 = (0..n).map(|_| e.sample_li(Vec3::ZERO, Vec3::Z, 0.5, s.next_2d()).map_or(0.0, |ls| ls.li.x * ls.wi.z / ls.pdf)).sum();
    assert!((e_sum / n as f32 - 3.0).abs() < 3e-3, "{}", e_sum / n as f32);
    let (l, pdf) = e.escaped(Vec3::Z, Some((Vec3::ZERO, LightChoice::AtPoint)))[0];
    assert!(
        l.x > 0.0
            && pdf > 0.0
            && e.escaped(Vec3::X, Some((Vec3::ZERO, LightChoice::AtPoint))).is_empty()
            && e.escaped(Vec3::Z, None).is_empty()
    );
    let _ = PI;
}

#[test]
fn lights_are_chosen_in_proportion_to_power() {
    let e = emitters(&[
        light(LightShape::Point { radius: 0.0, soft_falloff: true }, 10.0, Vec3::Z),
        light(LightShape::Point { radius: 0.0, soft_falloff: true }, 30.0, -Vec3::Z),
    ]);
    assert!((e.selection_pmf(0) - 0.25).abs() < 1e-6 && (e.selection_pmf(1) - 0.75).abs() < 1e-6);
    // Zero-power lights are left out, so a scene of them has no emitters at all.
    assert!(emitters(&[light(LightShape::Point { radius: 0.0, soft_falloff: true }, 0.0, Vec3::Z)]).is_empty());
}

/// Irradiance from a Lambertian polygon of radiance L at a point with normal n (Lambert's
/// formula): E = L/2 Σ_edges θ_e (n · unit(v_e × v_e+1)).
fn polygon_irradiance(corners: &[Vec3], p: Vec3, n: Vec3, radiance: f32) -> f64 {
    let mut total = 0.0f64;
    for i in 0..corners.len() {
        let a = (corners[i] - p).as_dvec3();
        let b = (corners[(i + 1) % corners.len()] - p).as_dvec3();
        let g = a.cross(b);
        if g.length() == 0.0 {
            continue;
        }
        let theta = (a.dot(b) / (a.length() * b.length())).clamp(-1.0, 1.0).acos();
        total += theta * n.as_dvec3().dot(g.normalize());
    }
    total.abs() * radiance as f64 / 2.0
}

/// Near the edge of a tilted area light, at grazing angles on a wall behind it (the lights
/// room's back wall), both next-event estimation and BSDF-sampled hits of the light give
/// Lambert's closed-form irradiance.
#[test]
fn area_light_near_field_irradiance_matches_lamberts_formula() {
    let s2 = std::f32::consts::FRAC_1_SQRT_2;
    let d = LightDesc {
        shape: LightShape::Area { ellipse: false, size_u: 1.2, size_v: 0.4 },
        power: Vec3::splat(50.0),
        position: Vec3::new(0.0, 2.6, 2.6),
        direction: Vec3::new(0.0, -s2, -s2),
        axis_u: Vec3::X,
        axis_v: Vec3::new(0.0, s2, -s2),
    };
    let e = emitters(std::slice::from_ref(&d));
    let radiance = 50.0 / (PI * 1.2 * 0.4);
    let corners: Vec<Vec3> = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
        .iter()
        .map(|(u, v)| d.position + d.axis_u * 0.6 * *u + d.axis_v * 0.2 * *v)
        .collect();
    let n = Vec3::NEG_Y; // the back wall at y = 3 faces the room
    for p in [
        Vec3::new(0.1, 3.0, 2.19),
        Vec3::new(0.1, 3.0, 2.15),
        Vec3::new(0.1, 3.0, 2.1),
        Vec3::new(-0.3, 3.0, 1.9),
        Vec3::new(0.5, 3.0, 1.5),
        Vec3::new(0.0, 3.0, 1.0),
    ] {
        let exact = polygon_irradiance(&corners, p, n, radiance);
        let frame = dial::math::Frame::from_normal(n);
        let count = 400_000;
        let mut s = Sampler::new(9, 0, Purpose::Pixel, 0);
        let (mut nee, mut nee2, mut bsdf, mut bsdf2) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        for _ in 0..count {
            let x = e.sample_li(p, n, s.next_f32(), s.next_2d()).map_or(0.0, |ls| (ls.li.x * ls.wi.dot(n).max(0.0) / ls.pdf) as f64);
            nee += x;
            nee2 += x * x;
            // Cosine-sampled directions: E = π · mean(L of the hit).
            let w = frame.to_world(dial::math::sampling::cosine_hemisphere(s.next_2d()));
            let ray = dial::ray::Ray::new(p, w);
            let y = e.intersect_analytic(&ray, f32::INFINITY).map_or(0.0, |h| h.radiance.x as f64 * std::f64::consts::PI);
            bsdf += y;
            bsdf2 += y * y;
        }
        let c = count as f64;
        let (nee, bsdf) = (nee / c, bsdf / c);
        let (se_nee, se_bsdf) = (((nee2 / c - nee * nee) / c).sqrt(), ((bsdf2 / c - bsdf * bsdf) / c).sqrt());
        // 5 standard errors of each estimator: fails by chance with probability ~1e-6.
        assert!((nee - exact).abs() < 5.0 * se_nee + 1e-6, "NEE at {p}: {nee} ± {se_nee} vs {exact}");
        assert!((bsdf - exact).abs() < 5.0 * se_bsdf + 1e-6, "BSDF hits at {p}: {bsdf} ± {se_bsdf} vs {exact}");
    }
}

/// Soft falloff: the light acts as a disc of its radius facing the shading point, so the
/// irradiance on a surface facing it is P/(4π(d² + r²)), also at and inside the radius.
#[test]
fn soft_falloff_point_light_gives_the_facing_disc_irradiance() {
    let (power, r) = (100.0f32, 0.5f32);
    let e = emitters(&[light(LightShape::Point { radius: r, soft_falloff: true }, power, Vec3::ZERO)]);
    for d in [0.2f32, 0.5, 1.0, 4.0] {
        let p = Vec3::new(0.0, 0.0, -d);
        let mut s = Sampler::new(4, 0, Purpose::Pixel, 0);
        let n = 50_000;
        let mut hits = 0usize;
        let mut e_sum = 0.0f64;
        for _ in 0..n {
            let ls = e.sample_li(p, Vec3::ZERO, 0.5, s.next_2d()).expect("soft lights light every point");
            e_sum += (ls.li.x * ls.wi.z / ls.pdf) as f64;
            // A ray along the sampled direction finds the light with the same radiance.
            if e.intersect_analytic(&dial::ray::Ray::new(p, ls.wi), f32::INFINITY).is_some() {
                hits += 1;
            }
        }
        let expected = power as f64 / (4.0 * std::f64::consts::PI * (d * d + r * r) as f64);
        // The cone's radiance is constant, so the only noise is cos over the cone: < 0.5 %.
        assert!((e_sum / n as f64 - expected).abs() < 5e-3 * expected, "d {d}: {} vs {expected}", e_sum / n as f64);
        assert_eq!(hits, n, "d {d}");
    }
}

/// Bad input at the shading point: a NaN position or normal gives no light sample or a finite
/// one, and the pdf a BSDF hit is weighted with is finite for a NaN normal, for a rectangle
/// light and a triangle light sampled by solid angle there.
#[test]
fn nan_shading_points_give_no_sample_or_a_finite_one() {
    let rect = emitters(&[light(LightShape::Area { ellipse: false, size_u: 1.0, size_v: 0.5 }, 10.0, Vec3::new(0.0, 0.0, 1.0))]);
    let tri = glowing_triangle(glowing_triangle_verts());
    let near = Vec3::new(0.1, 0.0, 0.9);
    for e in [&rect, &tri] {
        for (p, n) in [(Vec3::NAN, Vec3::Z), (near, Vec3::NAN), (Vec3::NAN, Vec3::NAN)] {
            if let Some(ls) = e.sample_li(p, n, 0.5, glam::Vec2::new(0.3, 0.6)) {
                assert!(ls.pdf.is_finite() && ls.pdf > 0.0 && ls.wi.is_finite() && ls.li.is_finite(), "{p} {n}: {ls:?}");
            }
        }
    }
    let q = Vec3::new(0.1, 0.0, 1.0);
    assert!(tri.pdf_li_triangle(0, near, Vec3::NAN, q, LightChoice::AtPoint).is_finite());
    let ray = dial::ray::Ray::new(near, Vec3::Z);
    let hit = rect.intersect_analytic(&ray, f32::INFINITY).expect("the ray meets the rectangle");
    assert!(rect.pdf_li_analytic(&hit, near, Vec3::NAN, Vec3::Z, LightChoice::AtPoint).is_finite());
}

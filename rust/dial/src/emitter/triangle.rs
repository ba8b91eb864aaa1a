//! An emissive triangle: radiance from both faces, as Cycles' mesh emission; uniform, or for a
//! textured emission read at each sampled point (the triangle's power, which picks it, is
//! then its mean).
//!
//! Light samples (`sample_li`) are uniform in the solid angle the triangle subtends (Arvo 1995,
//! "Stratified Sampling of Spherical Triangles", in pbrt-v4's arrangement, `SphericalTriangle`),
//! warped bilinearly by the receiver's |cos| towards its corners, where uniform-area samples'
//! weights would vary by more than `solid_angle::AREA_SAMPLING_SPREAD` over it; elsewhere, and for a
//! triangle under `MIN_SOLID_ANGLE` or near a hemisphere, uniform by area. As for a
//! rectangle area light (`area.rs`, whose figures are in docs/benchmarks.md).
use super::solid_angle::{area_weights_vary, cosine_weight, warp};
use super::LightSample;
use crate::accel::TriangleVerts;
use crate::material::textured::TrianglePoint;
use crate::math::sampling::{bilinear_pdf, uniform_triangle};
use glam::{Vec2, Vec3};
use std::f32::consts::PI;

/// Below this solid angle (sr) a triangle is sampled by area: its spherical excess, three f32
/// angles less π, would be off by more than about 1e-4 of itself.
const MIN_SOLID_ANGLE: f32 = 1e-2;
/// Above this (near a hemisphere, 2π) Arvo's map loses its precision (pbrt-v4's bound).
const MAX_SOLID_ANGLE: f32 = 6.22;

#[derive(Clone, Debug)]
pub struct TriangleLight {
    pub prim: u32,
    pub verts: TriangleVerts,
    pub normal: Vec3,
    pub area: f32,
    /// W/(m² sr); for a textured emission, the mean over the triangle.
    pub radiance: Vec3,
    /// The emission is textured: samples name their point (`LightSample::textured_at`).
    pub textured: bool,
    /// The centroid and the squared distance from it to the farthest corner, for the test of
    /// whether sampling by solid angle pays (`area_sampling_varies`).
    centroid: Vec3,
    radius2: f32,
}

impl TriangleLight {
    pub fn new(prim: u32, verts: &TriangleVerts, radiance: Vec3, textured: bool) -> Option<TriangleLight> {
        let cross = (verts.p1 - verts.p0).cross(verts.p2 - verts.p0);
        let area = 0.5 * cross.length();
        let centroid = (verts.p0 + verts.p1 + verts.p2) / 3.0;
        let radius2 = [verts.p0, verts.p1, verts.p2].iter().map(|&c| (c - centroid).length_squared()).fold(0.0, f32::max);
        (area > 0.0 && area.is_finite()).then(|| TriangleLight {
            prim,
            verts: *verts,
            normal: cross.normalize(),
            area,
            radiance,
            textured,
            centroid,
            radius2,
        })
    }

    /// Emitted power in watts: both faces, π · area · radiance each.
    pub fn power(&self) -> Vec3 {
        2.0 * PI * self.area * self.radiance
    }

    /// A point uniform over the area, and where it is for a textured emission.
    pub fn sample_point(&self, u: Vec2) -> (Vec3, Option<TrianglePoint>) {
        let (b1, b2) = uniform_triangle(u);
        let q = self.verts.p0 * (1.0 - b1 - b2) + self.verts.p1 * b1 + self.verts.p2 * b2;
        (q, self.textured.then_some(TrianglePoint { prim: self.prim, b1, b2 }))
    }

    /// The spherical triangle seen from `p` (on a surface of normal `n`, or zero), where this
    /// triangle is sampled by solid angle.
    fn spherical_triangle(&self, p: Vec3, n: Vec3) -> Option<SphericalTriangle> {
        if !self.area_sampling_varies(p, n) {
            return None;
        }
        SphericalTriangle::new(p, &self.verts).filter(|t| (MIN_SOLID_ANGLE..=MAX_SOLID_ANGLE).contains(&t.solid_angle))
    }

    /// Whether uniform-area samples' weights vary over the triangle from `p`
    /// (`solid_angle::area_weights_vary`), compared at the corners and the centroid: a triangle
    /// light is a small part of a lamp, seldom seen from its middle.
    fn area_sampling_varies(&self, p: Vec3, n: Vec3) -> bool {
        let v = &self.verts;
        if self.radius2 < 0.01 * (p - self.centroid).length_squared() {
            // Farther than ten times its size: the light's cosine over d² varies by under
            // (1.1/0.9)³ ≈ 1.8 over it and its directions by under 0.1 rad (the receiver's
            // cosine varies more only where it is small, at grazing angles); by area.
            return false;
        }
        let height = self.normal.dot(p - v.p0).abs();
        area_weights_vary(p, n, height, &[v.p0, v.p1, v.p2, self.centroid])
    }

    /// The bilinear warp's weights at the unit square's corners, as Arvo's map sends them:
    /// (0, 0) and (1, 0) to corner 1, (0, 1) to corner 0, (1, 1) to corner 2.
    fn corner_weights(tri: &SphericalTriangle, n: Vec3) -> Option<[f32; 4]> {
        if n == Vec3::ZERO {
            return None;
        }
        let (w0, w1, w2) = (cosine_weight(tri.a, n), cosine_weight(tri.b, n), cosine_weight(tri.c, n));
        Some([w1, w1, w0, w2])
    }

    /// A direction to the triangle from `p` on a surface of normal `n` (zero: no receiver
    /// cosine to warp by), with its solid-angle pdf.
    pub fn sample_li(&self, p: Vec3, n: Vec3, u: Vec2) -> Option<LightSample> {
        if let Some(tri) = self.spherical_triangle(p, n) {
            let (u, warp_pdf) = warp(u, Self::corner_weights(&tri, n));
            let wi = tri.sample(u);
            // Where the direction meets the triangle's plane (it is one of the triangle's
            // directions); barycentrics only for a textured emission, which reads them.
            let t = self.normal.dot(self.verts.p0 - p) / self.normal.dot(wi);
            let q = p + wi * t;
            if !(t > 0.0 && t.is_finite() && warp_pdf > 0.0) {
                return None;
            }
            let textured_at = match self.textured {
                true => self.barycentrics_along(p, wi).map(|(b1, b2)| TrianglePoint { prim: self.prim, b1, b2 }),
                false => None,
            };
            let pdf = warp_pdf / tri.solid_angle;
            return Some(LightSample { wi, p: q, n: self.normal, distant: false, li: self.radiance, pdf, delta: false, textured_at });
        }
        let (q, textured_at) = self.sample_point(u);
        let d = q - p;
        let dist2 = d.length_squared();
        let wi = d / dist2.sqrt();
        let cos_light = self.normal.dot(wi).abs();
        if cos_light <= 0.0 || dist2 <= 0.0 {
            return None;
        }
        let pdf = dist2 / (cos_light * self.area);
        Some(LightSample { wi, p: q, n: self.normal, distant: false, li: self.radiance, pdf, delta: false, textured_at })
    }

    /// The barycentrics (b1, b2) where the ray from `p` in unit direction `w` meets the
    /// triangle's plane (clamped into the triangle: `w` is one of its directions).
    fn barycentrics_along(&self, p: Vec3, w: Vec3) -> Option<(f32, f32)> {
        let (e1, e2) = (self.verts.p1 - self.verts.p0, self.verts.p2 - self.verts.p0);
        let s1 = w.cross(e2);
        let divisor = s1.dot(e1);
        if divisor == 0.0 || !divisor.is_finite() {
            return None;
        }
        let s = p - self.verts.p0;
        let (b1, b2) = ((s.dot(s1) / divisor).clamp(0.0, 1.0), (w.dot(s.cross(e1)) / divisor).clamp(0.0, 1.0));
        let sum = b1 + b2;
        Some(if sum > 1.0 { (b1 / sum, b2 / sum) } else { (b1, b2) })
    }

    /// Solid-angle pdf of `sample_li` from `p` (normal `n`) landing on `q` (a point of this triangle).
    pub fn pdf_li(&self, p: Vec3, n: Vec3, q: Vec3) -> f32 {
        if let Some(tri) = self.spherical_triangle(p, n) {
            let warp_pdf = Self::corner_weights(&tri, n).map_or(1.0, |w| bilinear_pdf(tri.invert((q - p).normalize()), w));
            return warp_pdf / tri.solid_angle;
        }
        let d = q - p;
        let dist2 = d.length_squared();
        let cos_light = self.normal.dot(d).abs() / dist2.sqrt();
        if cos_light <= 0.0 {
            return 0.0;
        }
        dist2 / (cos_light * self.area)
    }
}

/// A triangle as seen from a point: Arvo's area-preserving map from the unit square onto the
/// spherical triangle (pbrt-v4's `SampleSphericalTriangle` and its inverse). u.x picks the
/// sub-triangle of solid angle u.x · Ω, u.y the point along the arc from corner 1 to it.
struct SphericalTriangle {
    /// Unit directions to corners 0, 1, 2.
    a: Vec3,
    b: Vec3,
    c: Vec3,
    /// The sine and cosine of the spherical triangle's angle at a.
    sin_alpha: f32,
    cos_alpha: f32,
    /// The unit direction along the great circle from a towards c, orthogonal to a.
    c_along_a: Vec3,
    solid_angle: f32,
}

/// The angle between unit vectors, accurate near 0 and π (pbrt-v4's `AngleBetween`).
fn angle_between(v1: Vec3, v2: Vec3) -> f32 {
    if v1.dot(v2) < 0.0 {
        PI - 2.0 * ((v1 + v2).length() / 2.0).clamp(-1.0, 1.0).asin()
    } else {
        2.0 * ((v2 - v1).length() / 2.0).clamp(-1.0, 1.0).asin()
    }
}

/// `v` less its component along unit `w`, normalised.
fn orthogonal_to(v: Vec3, w: Vec3) -> Vec3 {
    (v - w * v.dot(w)).normalize()
}

impl SphericalTriangle {
    fn new(p: Vec3, v: &TriangleVerts) -> Option<SphericalTriangle> {
        let (a, b, c) = ((v.p0 - p).normalize(), (v.p1 - p).normalize(), (v.p2 - p).normalize());
        let (n_ab, n_bc, n_ca) = (a.cross(b), b.cross(c), c.cross(a));
        if n_ab.length_squared() == 0.0 || n_bc.length_squared() == 0.0 || n_ca.length_squared() == 0.0 {
            return None;
        }
        let (n_ab, n_ca) = (n_ab.normalize(), n_ca.normalize());
        // The angle at a from its cosine and sine; the solid angle by Van Oosterom and
        // Strackee's formula (one atan2, as accurate as the sum of the three angles less π).
        let (cos_alpha, sin_alpha) = (-n_ab.dot(n_ca), n_ab.cross(-n_ca).length());
        let triple = a.dot(b.cross(c)).abs();
        let solid_angle = 2.0 * triple.atan2(1.0 + a.dot(b) + a.dot(c) + b.dot(c));
        let c_along_a = orthogonal_to(c, a);
        (solid_angle > 0.0 && c_along_a.is_finite()).then_some(SphericalTriangle { a, b, c, sin_alpha, cos_alpha, c_along_a, solid_angle })
    }

    /// The unit direction `u` maps to.
    fn sample(&self, u: Vec2) -> Vec3 {
        let (a, b) = (self.a, self.b);
        let (sin_alpha, cos_alpha) = (self.sin_alpha, self.cos_alpha);
        let (sin_ap, cos_ap) = (PI + u.x * self.solid_angle).sin_cos();
        let sin_phi = sin_ap * cos_alpha - cos_ap * sin_alpha;
        let cos_phi = cos_ap * cos_alpha + sin_ap * sin_alpha;
        let k1 = cos_phi + cos_alpha;
        let k2 = sin_phi - sin_alpha * a.dot(b);
        let cos_bp = ((k2 + (k2 * cos_phi - k1 * sin_phi) * cos_alpha) / ((k2 * sin_phi + k1 * cos_phi) * sin_alpha)).clamp(-1.0, 1.0);
        let sin_bp = (1.0 - cos_bp * cos_bp).max(0.0).sqrt();
        let cp = cos_bp * a + sin_bp * self.c_along_a;
        let cos_theta = 1.0 - u.y * (1.0 - cp.dot(b));
        let sin_theta = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
        let along = orthogonal_to(cp, b);
        if along.is_finite() {
            cos_theta * b + sin_theta * along
        } else {
            b
        }
    }

    /// `sample`'s inverse for a unit direction `w` into the triangle.
    fn invert(&self, w: Vec3) -> Vec2 {
        let (a, b, c) = (self.a, self.b, self.c);
        let mut cp = b.cross(w).cross(c.cross(a)).normalize();
        if cp.dot(a + c) < 0.0 {
            cp = -cp;
        }
        let u0 = if !cp.is_finite() || a.dot(cp) > 0.999_998_5 {
            0.0
        } else {
            let (n_cpb, n_acp) = (cp.cross(b), a.cross(cp));
            if n_cpb.length_squared() == 0.0 || n_acp.length_squared() == 0.0 {
                return Vec2::splat(0.5);
            }
            let (n_cpb, n_acp, n_ab) = (n_cpb.normalize(), n_acp.normalize(), a.cross(b).normalize());
            let alpha = self.sin_alpha.atan2(self.cos_alpha);
            let sub_area = alpha + angle_between(n_ab, n_cpb) + angle_between(n_acp, -n_cpb) - PI;
            sub_area / self.solid_angle
        };
        let u1 = (1.0 - w.dot(b)) / (1.0 - cp.dot(b));
        Vec2::new(u0.clamp(0.0, 1.0), if u1.is_finite() { u1.clamp(0.0, 1.0) } else { 0.0 })
    }
}

#[cfg(test)]
mod tests {
    use super::super::solid_angle::exact::{polygon_cosine_integral, triangle_solid_angle};
    use super::*;
    use glam::DVec3;

    fn light(p0: Vec3, p1: Vec3, p2: Vec3) -> TriangleLight {
        TriangleLight::new(0, &TriangleVerts { p0, p1, p2 }, Vec3::ONE, false).unwrap()
    }

    fn corners_from(t: &TriangleLight, p: Vec3) -> [DVec3; 3] {
        [t.verts.p0, t.verts.p1, t.verts.p2].map(|c| (c - p).as_dvec3())
    }

    /// Near, beside, grazing and behind (the triangle emits from both faces) a ceiling lamp.
    fn cases() -> Vec<(TriangleLight, Vec3)> {
        let lamp = light(Vec3::new(-0.3, -0.2, 1.0), Vec3::new(0.3, -0.2, 1.0), Vec3::new(0.0, 0.3, 1.0));
        vec![
            (lamp.clone(), Vec3::new(0.0, 0.0, 0.9)),
            (lamp.clone(), Vec3::new(0.0, 0.0, 0.0)),
            (lamp.clone(), Vec3::new(0.8, 0.1, 0.95)),
            (lamp.clone(), Vec3::new(-1.0, 0.0, 0.99)),
            (lamp, Vec3::new(0.1, 0.0, 1.2)),
        ]
    }

    #[test]
    fn solid_angle_is_van_oosterom_and_strackees() {
        for (t, p) in cases() {
            let tri = SphericalTriangle::new(p, &t.verts).unwrap();
            let [a, b, c] = corners_from(&t, p);
            let exact = triangle_solid_angle(a, b, c);
            // f32: three angles less π.
            assert!((tri.solid_angle as f64 - exact).abs() < 4e-6 + 1e-4 * exact, "{p}: {} vs {exact}", tri.solid_angle);
        }
    }

    /// A 128² midpoint grid through `sample_li` (warped by the receiver's cosine or not, by
    /// solid angle or area as the triangle decides) gives the cosine integral to 1e-3, every
    /// sample on the triangle with the density `pdf_li` reports; `invert` undoes the map.
    #[test]
    fn samples_follow_their_pdf_and_the_map_inverts() {
        for (t, p) in cases() {
            let n = if p.z < 1.0 { Vec3::Z } else { Vec3::NEG_Z }; // a receiver facing the lamp
            let exact = polygon_cosine_integral(&corners_from(&t, p), n.as_dvec3());
            for normal in [Vec3::ZERO, n] {
                let grid = 128;
                let mut sum = 0.0f64;
                for i in 0..grid {
                    for j in 0..grid {
                        let u = Vec2::new((i as f32 + 0.5) / grid as f32, (j as f32 + 0.5) / grid as f32);
                        let ls = t.sample_li(p, normal, u).expect("a sample");
                        assert!((ls.p.z - 1.0).abs() < 1e-5, "{p}: off the lamp at {}", ls.p);
                        let pdf = t.pdf_li(p, normal, ls.p);
                        assert!((pdf - ls.pdf).abs() <= 2e-3 * ls.pdf, "{p} {normal}: pdf_li {pdf} vs {}", ls.pdf);
                        sum += ls.wi.dot(n).max(0.0) as f64 / ls.pdf as f64;
                    }
                }
                let estimate = sum / (grid * grid) as f64;
                assert!((estimate - exact).abs() < 1e-3 * exact, "{p} {normal}: {estimate} vs {exact}");
            }
            let tri = SphericalTriangle::new(p, &t.verts).unwrap();
            if tri.solid_angle < MIN_SOLID_ANGLE {
                continue; // sampled by area: the map is not used (nor precise) so thin
            }
            for u in [Vec2::new(0.1, 0.2), Vec2::new(0.5, 0.5), Vec2::new(0.93, 0.07), Vec2::new(0.02, 0.97)] {
                let back = tri.invert(tri.sample(u));
                assert!((back - u).abs().max_element() < 1e-3, "{p}: {u} -> {back}");
            }
        }
    }

    /// Beside the lamp, near its plane: uniform-area samples carry its cosine and 1/d², the
    /// plain solid-angle ones the receiver's cosine; the warped ones least of either.
    #[test]
    fn solid_angle_and_the_warp_lower_the_variance_beside_the_lamp() {
        let lamp = light(Vec3::new(-0.3, -0.2, 1.0), Vec3::new(0.3, -0.2, 1.0), Vec3::new(0.0, 0.3, 1.0));
        let (p, n) = (Vec3::new(0.8, 0.1, 0.95), Vec3::Z);
        assert!(lamp.spherical_triangle(p, n).is_some());
        let grid = 128;
        let relative_variance = |sample: &dyn Fn(Vec2) -> Option<LightSample>| {
            let (mut sum, mut sum2) = (0.0f64, 0.0f64);
            for i in 0..grid {
                for j in 0..grid {
                    let u = Vec2::new((i as f32 + 0.5) / grid as f32, (j as f32 + 0.5) / grid as f32);
                    let x = sample(u).map_or(0.0, |ls| ls.wi.dot(n).max(0.0) as f64 / ls.pdf as f64);
                    sum += x;
                    sum2 += x * x;
                }
            }
            let mean = sum / (grid * grid) as f64;
            sum2 / (grid * grid) as f64 / (mean * mean) - 1.0
        };
        let by_area = relative_variance(&|u| {
            let (q, _) = lamp.sample_point(u);
            let d = q - p;
            let cos = lamp.normal.dot(d).abs() / d.length();
            Some(LightSample {
                wi: d.normalize(),
                p: q,
                n: lamp.normal,
                distant: false,
                li: Vec3::ONE,
                pdf: d.length_squared() / (cos * lamp.area),
                delta: false,
                textured_at: None,
            })
        });
        let plain = relative_variance(&|u| lamp.sample_li(p, Vec3::ZERO, u));
        let warped = relative_variance(&|u| lamp.sample_li(p, n, u));
        assert!(plain < 0.5 * by_area && warped < 0.5 * plain, "by area {by_area}, solid angle {plain}, warped {warped}");
    }
}

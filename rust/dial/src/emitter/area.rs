//! Blender's area light: a one-sided rectangle (square) or ellipse (disk) emitting towards the
//! light's −Z with uniform radiance P/(π·area). Blender's `spread` below 180° is not modelled.
//!
//! Light samples (`sample_li`) on a rectangle follow the solid angle it subtends
//! (`SphericalRectangle`, as Cycles samples its rectangle lights), warped bilinearly by the
//! receiver's cosine towards its four corners (as pbrt-v4 samples its quads): uniform-area
//! samples carry each point's 1/d² and the light's cosine as variance, and plain solid-angle
//! samples the receiver's cosine, which varies most far below a light seen edge-on. Where
//! uniform-area samples' weights vary by at most `solid_angle::AREA_SAMPLING_SPREAD` over the light, and
//! for an ellipse (as in Cycles), a rectangle whose axes are not orthogonal (a sheared parent)
//! or one subtending less than `MIN_SOLID_ANGLE`, samples are uniform by area. Figures:
//! docs/benchmarks.md, "Area lights and emissive triangles sampled by solid angle".
use super::solid_angle::{area_weights_vary, cosine_weight, warp};
use super::{LightDesc, LightSample};
use crate::math::sampling::{bilinear_pdf, concentric_disk};
use crate::ray::Ray;
use glam::{Vec2, Vec3};
use std::f32::consts::PI;

/// Below this solid angle (sr) a rectangle is sampled by area: the spherical rectangle's solid
/// angle, four f32 angles less 2π, would be off by more than 1e-4 of itself, and so small a
/// light (a 1 m² panel 10 m away) is close to uniform in solid angle when uniform in area.
const MIN_SOLID_ANGLE: f32 = 1e-2;

#[derive(Clone, Debug)]
pub struct AreaLight {
    pub center: Vec3,
    /// Half extents along the light's X and Y (world space).
    pub half_u: Vec3,
    pub half_v: Vec3,
    /// Unit normal on the emitting side.
    pub normal: Vec3,
    pub ellipse: bool,
    pub area: f32,
    pub power: Vec3,
    /// A rectangle's corner and frame, for its solid-angle samples (`None`: sampled by area).
    rectangle: Option<RectangleFrame>,
}

/// A rectangle light's corner (u, v = −1), its unit edge directions x, y, their normal z and
/// the edges' lengths (world space).
#[derive(Clone, Debug)]
struct RectangleFrame {
    corner: Vec3,
    x: Vec3,
    y: Vec3,
    z: Vec3,
    len_u: f32,
    len_v: f32,
}

/// The largest radiance an area light may have, W/(m² sr): a kilowatt light 1e-27 m² in area
/// (no Blender light is that thin), far below f32's 3.4e38 so that radiance × a BSDF × a
/// geometry term stays finite.
pub const MAX_RADIANCE: f32 = 1e30;

impl AreaLight {
    pub fn new(d: &LightDesc, ellipse: bool, size_u: f32, size_v: f32) -> Option<AreaLight> {
        let area = if ellipse { PI * 0.25 * size_u * size_v } else { size_u * size_v };
        // A NaN area is refused too; and an area so small (a line, to f32) that the radiance
        // P/(π·area) is not below MAX_RADIANCE, whose products with areas and pdfs would
        // overflow: like a zero-size light, it emits nothing.
        #[allow(clippy::neg_cmp_op_on_partial_ord)]
        if !(area > 0.0) || !(d.power.max_element() / (PI * area) < MAX_RADIANCE) {
            return None;
        }
        let (half_u, half_v) = (d.axis_u.normalize() * 0.5 * size_u, d.axis_v.normalize() * 0.5 * size_v);
        let (x, y) = (half_u.normalize(), half_v.normalize());
        let orthogonal = x.dot(y).abs() <= 1e-4;
        let rectangle = (!ellipse && orthogonal && size_u > 0.0 && size_v > 0.0).then(|| RectangleFrame {
            corner: d.position - half_u - half_v,
            x,
            y,
            z: x.cross(y),
            len_u: 2.0 * half_u.length(),
            len_v: 2.0 * half_v.length(),
        });
        Some(AreaLight { center: d.position, half_u, half_v, normal: d.direction.normalize(), ellipse, area, power: d.power, rectangle })
    }

    pub fn power(&self) -> Vec3 {
        self.power
    }

    pub fn radiance(&self) -> Vec3 {
        self.power / (PI * self.area)
    }

    pub fn sample_point(&self, u: Vec2) -> Vec3 {
        let s = if self.ellipse { concentric_disk(u) } else { 2.0 * u - Vec2::ONE };
        self.center + self.half_u * s.x + self.half_v * s.y
    }

    /// The spherical rectangle seen from `p` (on a surface of normal `n`, or zero), when
    /// this light is sampled by solid angle there; `None` behind the light or where it is
    /// sampled by area.
    fn spherical_rectangle(&self, p: Vec3, n: Vec3) -> Option<SphericalRectangle> {
        let frame = self.rectangle.as_ref()?;
        if !self.area_sampling_varies(frame, p, n) {
            return None;
        }
        SphericalRectangle::new(p, frame).filter(|r| r.solid_angle >= MIN_SOLID_ANGLE)
    }

    /// Whether uniform-area samples' weights vary over the light from `p`
    /// (`solid_angle::area_weights_vary`), compared at the corners and at the light's point
    /// nearest p, where the weight peaks. Where they do not (a light small or far for its
    /// size, seen face on), area samples are nearly as good and far cheaper.
    fn area_sampling_varies(&self, frame: &RectangleFrame, p: Vec3, n: Vec3) -> bool {
        let d = p - frame.corner;
        let height = d.dot(frame.z).abs();
        let at = |a: f32, b: f32| frame.corner + frame.x * a + frame.y * b;
        let (u, v) = (frame.len_u, frame.len_v);
        let nearest = at(d.dot(frame.x).clamp(0.0, u), d.dot(frame.y).clamp(0.0, v));
        area_weights_vary(p, n, height, &[nearest, at(0.0, 0.0), at(u, 0.0), at(0.0, v), at(u, v)])
    }

    /// The bilinear warp's weights at the rectangle's corners (u, v) = (0, 0), (1, 0), (0, 1),
    /// (1, 1) (`solid_angle::cosine_weight`); `None` without a receiver normal (`n` zero).
    fn corner_weights(rect: &SphericalRectangle, n: Vec3) -> Option<[f32; 4]> {
        if n == Vec3::ZERO {
            return None;
        }
        let n = rect.to_local(n);
        Some(rect.corner_directions().map(|d| cosine_weight(d / d.length(), n)))
    }

    /// A direction to the light from `p` on a surface of normal `n` (zero: no receiver
    /// cosine to warp by), with its solid-angle pdf.
    pub fn sample_li(&self, p: Vec3, n: Vec3, u: Vec2) -> Option<LightSample> {
        if self.normal.dot(p - self.center) <= 0.0 {
            return None;
        }
        if let Some(rect) = self.spherical_rectangle(p, n) {
            let (u, warp_pdf) = warp(u, Self::corner_weights(&rect, n));
            let q = rect.sample(u);
            let wi = (q - p).normalize();
            let positive = warp_pdf > 0.0;
            if !wi.is_finite() || -self.normal.dot(wi) <= 0.0 || !positive {
                return None;
            }
            let pdf = warp_pdf / rect.solid_angle;
            return Some(LightSample {
                wi,
                p: q,
                n: self.normal,
                distant: false,
                li: self.radiance(),
                pdf,
                delta: false,
                textured_at: None,
            });
        }
        let q = self.sample_point(u);
        let d = q - p;
        let dist2 = d.length_squared();
        let wi = d / dist2.sqrt();
        let cos_light = -self.normal.dot(wi);
        if cos_light <= 0.0 {
            return None;
        }
        Some(LightSample {
            wi,
            p: q,
            n: self.normal,
            distant: false,
            li: self.radiance(),
            pdf: dist2 / (cos_light * self.area),
            delta: false,
            textured_at: None,
        })
    }

    /// Solid-angle pdf of `sample_li` from `p` (normal `n`) landing on `q` (a point of this light).
    pub fn pdf_li(&self, p: Vec3, n: Vec3, q: Vec3) -> f32 {
        if self.normal.dot(p - self.center) <= 0.0 {
            return 0.0;
        }
        if let Some(rect) = self.spherical_rectangle(p, n) {
            let warp_pdf = Self::corner_weights(&rect, n).map_or(1.0, |w| bilinear_pdf(rect.invert(q), w));
            return warp_pdf / rect.solid_angle;
        }
        let d = q - p;
        let dist2 = d.length_squared();
        let cos_light = -self.normal.dot(d) / dist2.sqrt();
        if cos_light <= 0.0 {
            0.0
        } else {
            dist2 / (cos_light * self.area)
        }
    }

    /// Hit on the emitting side only (the back of an area light is black and, as in Cycles, not an occluder).
    pub fn intersect(&self, ray: &Ray, tmax: f32) -> Option<(f32, Vec3)> {
        let denom = self.normal.dot(ray.dir);
        if denom >= 0.0 {
            return None;
        }
        let t = self.normal.dot(self.center - ray.origin) / denom;
        if !(t > ray.tmin && t < tmax) {
            return None;
        }
        let local = ray.at(t) - self.center;
        let x = local.dot(self.half_u) / self.half_u.length_squared();
        let y = local.dot(self.half_v) / self.half_v.length_squared();
        let inside = if self.ellipse { x * x + y * y <= 1.0 } else { x.abs() <= 1.0 && y.abs() <= 1.0 };
        inside.then(|| (t, self.radiance()))
    }
}

/// A rectangle as seen from a point: the area-preserving map from the unit square onto the
/// solid angle it subtends (Ureña, Fajardo and King 2013, "An Area-Preserving Parametrization
/// for Spherical Rectangles", in Cycles' arrangement: f32, as Cycles and pbrt-v4 compute it;
/// its solid angle, a sum of four angles less 2π, is good to about 1e-6 sr, and `sample_li`
/// takes it only from `MIN_SOLID_ANGLE` up).
struct SphericalRectangle {
    origin: Vec3,
    /// The rectangle's edge directions, and the normal pointing from the origin towards it.
    x: Vec3,
    y: Vec3,
    z: Vec3,
    /// The rectangle in that frame: x0..x1 by y0..y1 at height z0 (< 0) below the origin.
    x0: f32,
    x1: f32,
    y0: f32,
    y1: f32,
    z0: f32,
    b0: f32,
    b1: f32,
    k: f32,
    solid_angle: f32,
}

impl SphericalRectangle {
    /// The rectangle `frame` seen from `p`; `None` for a point in its plane.
    fn new(p: Vec3, frame: &RectangleFrame) -> Option<SphericalRectangle> {
        let RectangleFrame { corner, x, y, mut z, len_u, len_v } = *frame;
        let d = corner - p;
        let mut z0 = d.dot(z);
        if z0 > 0.0 {
            z = -z;
            z0 = -z0;
        }
        let (x0, y0) = (d.dot(x), d.dot(y));
        let (x1, y1) = (x0 + len_u, y0 + len_v);
        if !(z0 < 0.0 && (x0 + x1 + y0 + y1).is_finite()) {
            return None;
        }
        // The z components of the unit normals of the four planes through the origin and an
        // edge, in order round the rectangle (v00 × v10, v10 × v11, v11 × v01, v01 × v00);
        // the products of neighbours are the cosines of the interior angles.
        let normal_z = |a: f32| a / (z0 * z0 + a * a).sqrt();
        let nz = [-normal_z(y0), normal_z(x1), normal_z(y1), -normal_z(x0)];
        // The angles are wanted only in two sums, g0 + g1 and g2 + g3: each from its cosine
        // and sine by the angle-sum formulas and one atan2, not four acos.
        let cos = |i: usize| (-nz[i] * nz[(i + 1) % 4]).clamp(-1.0, 1.0);
        let pair_sum = |i: usize| {
            let (ca, cb) = (cos(i), cos(i + 1));
            let (sa, sb) = ((1.0 - ca * ca).max(0.0).sqrt(), (1.0 - cb * cb).max(0.0).sqrt());
            let sum = (sa * cb + ca * sb).atan2(ca * cb - sa * sb);
            if sum < 0.0 {
                sum + 2.0 * std::f32::consts::PI
            } else {
                sum
            }
        };
        let (g01, g23) = (pair_sum(0), pair_sum(2));
        let k = 2.0 * std::f32::consts::PI - g23;
        let solid_angle = g01 - k;
        (solid_angle > 0.0).then_some(SphericalRectangle { origin: p, x, y, z, x0, x1, y0, y1, z0, b0: nz[0], b1: nz[2], k, solid_angle })
    }

    /// Directions from the origin to the corners (u, v) = (0, 0), (1, 0), (0, 1), (1, 1),
    /// in the rectangle's frame (x, y, z).
    fn corner_directions(&self) -> [Vec3; 4] {
        let corner = |x: f32, y: f32| Vec3::new(x, y, self.z0);
        [corner(self.x0, self.y0), corner(self.x1, self.y0), corner(self.x0, self.y1), corner(self.x1, self.y1)]
    }

    /// A world-space direction in the rectangle's frame.
    fn to_local(&self, w: Vec3) -> Vec3 {
        Vec3::new(w.dot(self.x), w.dot(self.y), w.dot(self.z))
    }

    /// `sample`'s inverse: the unit-square point that maps to `q`, a point of the rectangle.
    /// u is the share of the solid angle left of q's x; v the share of q's column below it.
    fn invert(&self, q: Vec3) -> Vec2 {
        let local = self.to_local(q - self.origin);
        let (xu, yv) = (local.x.clamp(self.x0, self.x1), local.y.clamp(self.y0, self.y1));
        let u = rectangle_solid_angle(self.x0, xu, self.y0, self.y1, self.z0) / self.solid_angle;
        let d2 = xu * xu + self.z0 * self.z0;
        let h = |y: f32| y / (d2 + y * y).sqrt();
        let (h0, h1) = (h(self.y0), h(self.y1));
        let v = if h1 > h0 { (h(yv) - h0) / (h1 - h0) } else { 0.5 };
        Vec2::new(u.clamp(0.0, 1.0), v.clamp(0.0, 1.0))
    }

    /// The point of the rectangle (world space) in the direction `u` maps to.
    fn sample(&self, u: Vec2) -> Vec3 {
        let au = u.x * self.solid_angle + self.k;
        let fu = (au.cos() * self.b0 - self.b1) / au.sin();
        let cu = (fu.signum() / (fu * fu + self.b0 * self.b0).sqrt()).clamp(-1.0, 1.0);
        let xu = (-(cu * self.z0) / (1.0 - cu * cu).sqrt().max(1e-7)).clamp(self.x0, self.x1);
        let d2 = xu * xu + self.z0 * self.z0;
        let h0 = self.y0 / (d2 + self.y0 * self.y0).sqrt();
        let h1 = self.y1 / (d2 + self.y1 * self.y1).sqrt();
        let hv = h0 + u.y * (h1 - h0);
        let yv = if hv * hv < 1.0 - 1e-6 { (hv * d2.sqrt() / (1.0 - hv * hv).sqrt()).clamp(self.y0, self.y1) } else { self.y1 };
        self.origin + xu * self.x + yv * self.y + self.z0 * self.z
    }
}

/// Solid angle of the rectangle x0..x1 by y0..y1 in the plane at height z (≠ 0) from the
/// origin: Σ ± atan(x y / (|z| √(x² + y² + z²))) over its corners.
fn rectangle_solid_angle(x0: f32, x1: f32, y0: f32, y1: f32, z: f32) -> f32 {
    let f = |x: f32, y: f32| (x * y / (z.abs() * (x * x + y * y + z * z).sqrt())).atan();
    f(x1, y1) - f(x0, y1) - f(x1, y0) + f(x0, y0)
}

#[cfg(test)]
mod tests {
    use super::super::solid_angle::exact::{polygon_cosine_integral, triangle_solid_angle};
    use super::*;
    use glam::DVec3;

    fn light(center: Vec3, normal: Vec3, axis_u: Vec3, axis_v: Vec3, size_u: f32, size_v: f32) -> AreaLight {
        let d = LightDesc {
            shape: super::super::LightShape::Area { ellipse: false, size_u, size_v },
            power: Vec3::splat(10.0),
            position: center,
            direction: normal,
            axis_u,
            axis_v,
        };
        AreaLight::new(&d, false, size_u, size_v).unwrap()
    }

    fn corners(l: &AreaLight) -> [DVec3; 4] {
        [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)].map(|(a, b): (f32, f32)| (l.center + l.half_u * a + l.half_v * b).as_dvec3())
    }

    /// Points near, far, off to the side and at grazing angles of a tilted rectangle.
    fn cases() -> Vec<(AreaLight, Vec3)> {
        let s = std::f32::consts::FRAC_1_SQRT_2;
        let tilted = light(Vec3::new(0.0, 2.6, 2.6), Vec3::new(0.0, -s, -s), Vec3::X, Vec3::new(0.0, s, -s), 1.2, 0.4);
        let flat = light(Vec3::new(0.3, -0.2, 1.0), Vec3::NEG_Z, Vec3::X, Vec3::Y, 3.0, 1.5);
        vec![
            (tilted.clone(), Vec3::new(0.1, 3.0, 2.19)),
            (tilted.clone(), Vec3::new(0.5, 3.0, 1.5)),
            (tilted.clone(), Vec3::new(0.0, 0.0, 0.0)),
            (tilted, Vec3::new(-2.0, 1.0, 2.5)),
            (flat.clone(), Vec3::new(0.0, 0.0, 0.999)),
            (flat.clone(), Vec3::new(2.5, 2.0, 0.5)),
            (flat, Vec3::new(0.0, 0.0, -12.0)),
        ]
    }

    #[test]
    fn solid_angle_is_the_two_triangles_solid_angle() {
        for (l, p) in cases() {
            let rect = SphericalRectangle::new(p, l.rectangle.as_ref().unwrap()).unwrap();
            let c = corners(&l).map(|c| c - p.as_dvec3());
            let exact = triangle_solid_angle(c[0], c[1], c[2]) + triangle_solid_angle(c[0], c[2], c[3]);
            // f32: four angles summed to about 2π, each to about 1e-7 of π, and less well
            // where they near π (a point 1 mm from the light: 3e-5 of its solid angle).
            assert!((rect.solid_angle as f64 - exact).abs() <= 4e-6 + 1e-4 * exact, "{p}: {} vs {exact}", rect.solid_angle);
        }
    }

    /// The map preserves area: a midpoint grid of the unit square gives the directions'
    /// cosine-weighted integral (Lambert's closed form) to the grid's quadrature error, and
    /// every sample lies on the rectangle with the pdf `pdf_li` reports for it.
    #[test]
    fn samples_are_uniform_in_solid_angle_and_on_the_light() {
        for (l, p) in cases() {
            // A receiver parallel to the light, facing it: all of the light is above its horizon.
            let n = (-l.normal).as_dvec3();
            let exact = polygon_cosine_integral(&corners(&l).map(|c| c - p.as_dvec3()), n);
            let grid = 128;
            let mut sum = 0.0;
            for i in 0..grid {
                for j in 0..grid {
                    let u = Vec2::new((i as f32 + 0.5) / grid as f32, (j as f32 + 0.5) / grid as f32);
                    let ls = l.sample_li(p, Vec3::ZERO, u).expect("a sample in front of the light");
                    let local = ls.p - l.center;
                    let (x, y) = (local.dot(l.half_u) / l.half_u.length_squared(), local.dot(l.half_v) / l.half_v.length_squared());
                    assert!(
                        x.abs() <= 1.0 + 1e-4 && y.abs() <= 1.0 + 1e-4 && local.dot(l.normal).abs() < 1e-4,
                        "{p}: off the light at {x}, {y}"
                    );
                    let pdf = l.pdf_li(p, Vec3::ZERO, ls.p);
                    assert!((pdf - ls.pdf).abs() <= 1e-6 * pdf, "{p}: pdf {} vs {pdf}", ls.pdf);
                    sum += ls.wi.as_dvec3().dot(n).max(0.0) / ls.pdf as f64;
                }
            }
            let estimate = sum / (grid * grid) as f64;
            // A smooth integrand on a 128² midpoint grid: its error is far below 1e-3; a map
            // that was not area-preserving would be off by its density's variation (per cent).
            assert!((estimate - exact).abs() < 1e-3 * exact, "{p}: {estimate} vs {exact}");
        }
    }

    /// `invert` undoes `sample` (so `pdf_li` weighs a BSDF-sampled hit with the density its
    /// light sample would have had), and the receiver-cosine warp keeps the estimate of the
    /// irradiance right and lowers its variance where the receiver's cosine varies over the
    /// light (beside a low light: relative variances 3.0 by area, 0.085 by solid angle, 0.006
    /// warped, in a session script).
    #[test]
    fn the_warp_is_inverted_and_lowers_the_cosines_variance() {
        for (l, p) in cases() {
            let rect = SphericalRectangle::new(p, l.rectangle.as_ref().unwrap()).unwrap();
            for (i, j) in [(0.1f32, 0.2f32), (0.5, 0.5), (0.93, 0.07), (0.01, 0.99)] {
                let u = Vec2::new(i, j);
                let back = rect.invert(rect.sample(u));
                // f32 throughout; the warp's pdf varies by < 1 % over 1e-3 of the square.
                assert!((back - u).abs().max_element() < 1e-3, "{p}: {u} -> {back}");
            }
        }
        // The floor beside a low light: its near edge seen steeply, its far edge at a grazing angle.
        let l = light(Vec3::new(0.0, 0.0, 0.3), Vec3::NEG_Z, Vec3::X, Vec3::Y, 2.0, 1.0);
        let (p, n) = (Vec3::new(1.5, 0.0, 0.0), Vec3::Z);
        let exact = polygon_cosine_integral(&corners(&l).map(|c| c - p.as_dvec3()), n.as_dvec3());
        let grid = 128;
        let relative_variance = |normal: Vec3| {
            let (mut sum, mut sum2) = (0.0f64, 0.0f64);
            for i in 0..grid {
                for j in 0..grid {
                    let u = Vec2::new((i as f32 + 0.5) / grid as f32, (j as f32 + 0.5) / grid as f32);
                    let ls = l.sample_li(p, normal, u).unwrap();
                    assert!((l.pdf_li(p, normal, ls.p) - ls.pdf).abs() <= 1e-3 * ls.pdf, "pdf_li at {}", ls.p);
                    let x = ls.wi.dot(n).max(0.0) as f64 / ls.pdf as f64;
                    sum += x;
                    sum2 += x * x;
                }
            }
            let mean = sum / (grid * grid) as f64;
            assert!((mean - exact).abs() < 1e-3 * exact, "{normal}: {mean} vs {exact}");
            sum2 / (grid * grid) as f64 / (mean * mean) - 1.0
        };
        let (plain, warped) = (relative_variance(Vec3::ZERO), relative_variance(n));
        assert!(warped < 0.2 * plain, "warped {warped} vs plain {plain}");
    }

    #[test]
    fn behind_in_the_plane_and_far_away() {
        let l = light(Vec3::ZERO, Vec3::NEG_Z, Vec3::X, Vec3::Y, 1.0, 1.0);
        // Behind (the light is one-sided) and in its plane: nothing sampled, pdf 0.
        for p in [Vec3::new(0.0, 0.0, 1.0), Vec3::new(2.0, 0.0, 0.0)] {
            assert!(l.sample_li(p, Vec3::Z, Vec2::splat(0.5)).is_none(), "{p}");
            assert_eq!(l.pdf_li(p, Vec3::Z, Vec3::ZERO), 0.0, "{p}");
        }
        // Far enough that the rectangle subtends less than MIN_SOLID_ANGLE: sampled by area,
        // with the same pdf both ways, and finite.
        let p = Vec3::new(0.0, 0.0, -20.0);
        assert!(l.spherical_rectangle(p, Vec3::Z).is_none());
        let ls = l.sample_li(p, Vec3::Z, Vec2::new(0.3, 0.7)).unwrap();
        assert!(ls.pdf.is_finite() && (l.pdf_li(p, Vec3::Z, ls.p) - ls.pdf).abs() <= 1e-5 * ls.pdf);
        // A sheared light (axes not orthogonal) is sampled by area.
        let sheared = light(Vec3::ZERO, Vec3::NEG_Z, Vec3::X, Vec3::new(0.5, 1.0, 0.0).normalize(), 1.0, 1.0);
        assert!(sheared.spherical_rectangle(Vec3::new(0.0, 0.0, -1.0), Vec3::Z).is_none());
        // Sampled by solid angle where area samples' weights vary (under a low light, beside
        // it, near its plane); by area where they do not (far, face on).
        let low = light(Vec3::new(0.0, 0.0, 0.3), Vec3::NEG_Z, Vec3::X, Vec3::Y, 2.0, 1.0);
        for (p, by_solid_angle) in [(Vec3::ZERO, true), (Vec3::new(3.0, 0.0, 0.0), true), (Vec3::new(0.0, 0.0, -8.0), false)] {
            assert_eq!(low.spherical_rectangle(p, Vec3::Z).is_some(), by_solid_angle, "{p}");
        }
    }
}

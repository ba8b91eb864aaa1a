//! An emissive triangle: radiance from both faces, as Cycles' mesh emission; uniform, or for a
//! textured emission read at each sampled point (the triangle's power, which picks it, is
//! then its mean).
use super::LightSample;
use crate::accel::TriangleVerts;
use crate::material::textured::TrianglePoint;
use crate::math::sampling::uniform_triangle;
use glam::{Vec2, Vec3};
use std::f32::consts::PI;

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
}

impl TriangleLight {
    pub fn new(prim: u32, verts: &TriangleVerts, radiance: Vec3, textured: bool) -> Option<TriangleLight> {
        let cross = (verts.p1 - verts.p0).cross(verts.p2 - verts.p0);
        let area = 0.5 * cross.length();
        (area > 0.0 && area.is_finite()).then(|| TriangleLight { prim, verts: *verts, normal: cross.normalize(), area, radiance, textured })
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

    pub fn sample_li(&self, p: Vec3, u: Vec2) -> Option<LightSample> {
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

    /// Solid-angle pdf of `sample_li` from `p` landing on `q` (a point of this triangle).
    pub fn pdf_li(&self, p: Vec3, q: Vec3) -> f32 {
        let d = q - p;
        let dist2 = d.length_squared();
        let cos_light = self.normal.dot(d).abs() / dist2.sqrt();
        if cos_light <= 0.0 {
            return 0.0;
        }
        dist2 / (cos_light * self.area)
    }
}

//! Blender's area light: a one-sided rectangle (square) or ellipse (disk) emitting towards the
//! light's −Z with uniform radiance P/(π·area). Blender's `spread` below 180° is not modelled.
use super::{LightDesc, LightSample};
use crate::math::sampling::concentric_disk;
use crate::ray::Ray;
use glam::{Vec2, Vec3};
use std::f32::consts::PI;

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
        Some(AreaLight {
            center: d.position,
            half_u: d.axis_u.normalize() * 0.5 * size_u,
            half_v: d.axis_v.normalize() * 0.5 * size_v,
            normal: d.direction.normalize(),
            ellipse,
            area,
            power: d.power,
        })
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

    pub fn sample_li(&self, p: Vec3, u: Vec2) -> Option<LightSample> {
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

    pub fn pdf_li(&self, p: Vec3, q: Vec3) -> f32 {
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

//! Blender's point and spot lights: a sphere of the light's radius (a true point at radius 0)
//! emitting P watts in all, so intensity P/4π W/sr and, for a sphere, radiance P/(4π²r²).
//! A spot masks that with Cycles' smoothstep cone (full angle `spot_size`, softness
//! `spot_blend`); its energy is given as if the cone did not limit it.
//!
//! Blender's "soft falloff" (on by default) makes the light act, for each shading point, as
//! a disc of the same radius and radiance facing that point (the pre-4.0 behaviour): seen
//! from distance d it fills a cone of half-angle atan(r/d) instead of the sphere's asin(r/d),
//! so the irradiance falls as P/(4π(d² + r²)) and stays finite at and inside the light; so
//! Dial agrees with Cycles (docs/benchmarks.md, "Design decisions").
use super::{LightDesc, LightSample};
use crate::math::sampling::{uniform_cone, uniform_cone_pdf};
use crate::math::Frame;
use crate::ray::Ray;
use glam::{Vec2, Vec3};
use std::f32::consts::PI;

#[derive(Clone, Copy, Debug)]
pub struct Spot {
    pub axis: Vec3,
    pub cos_half_angle: f32,
    /// (1 - cos_half_angle) · blend: the cosine range over which the edge softens.
    pub smooth: f32,
}

#[derive(Clone, Debug)]
pub struct PointLight {
    pub center: Vec3,
    pub radius: f32,
    /// Watts.
    pub power: Vec3,
    pub spot: Option<Spot>,
    pub soft_falloff: bool,
}

impl Spot {
    /// Cycles' spot attenuation for light leaving in unit direction `w`.
    pub fn mask(&self, w: Vec3) -> f32 {
        let c = w.dot(self.axis);
        if c <= self.cos_half_angle {
            0.0
        } else {
            self.edge(c)
        }
    }

    /// The softened edge inside the cone, for light leaving at cosine `cos_axis` to the axis
    /// (the caller tests the cone itself): 1 in the core, falling smoothly to 0 at the edge.
    #[inline(always)]
    pub fn edge(&self, cos_axis: f32) -> f32 {
        if self.smooth > 0.0 {
            smoothstep((cos_axis - self.cos_half_angle) / self.smooth)
        } else {
            1.0
        }
    }
}

fn smoothstep(x: f32) -> f32 {
    let t = x.clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

impl PointLight {
    pub fn new(d: &LightDesc, radius: f32, spot: Option<(f32, f32)>, soft_falloff: bool) -> PointLight {
        let spot = spot.map(|(size, blend)| {
            let cos_half_angle = (0.5 * size.min(PI)).cos();
            Spot { axis: d.direction.normalize(), cos_half_angle, smooth: (1.0 - cos_half_angle) * blend.clamp(0.0, 1.0) }
        });
        // A sphere so small that its radiance overflows is the point it shrinks to (the same
        // light everywhere outside it).
        let overflows = !(d.power.max_element() / (4.0 * PI * PI * radius * radius)).is_finite();
        let radius = if overflows { 0.0 } else { radius };
        PointLight { center: d.position, radius, power: d.power, spot, soft_falloff }
    }

    /// The cone mask for light leaving the centre in unit direction `w`.
    pub fn spot_mask(&self, w: Vec3) -> f32 {
        self.spot.as_ref().map_or(1.0, |s| s.mask(w))
    }

    pub fn intensity(&self) -> Vec3 {
        self.power / (4.0 * PI)
    }

    pub fn radiance(&self) -> Vec3 {
        self.power / (4.0 * PI * PI * self.radius * self.radius)
    }

    pub fn sample_li(&self, p: Vec3, u: Vec2) -> Option<LightSample> {
        let to_center = self.center - p;
        let d2 = to_center.length_squared();
        let d = d2.sqrt();
        let mask = self.spot_mask(-to_center / d);
        if mask <= 0.0 {
            return None;
        }
        if self.radius == 0.0 {
            let wi = to_center / d;
            return Some(LightSample {
                wi,
                p: self.center,
                n: Vec3::ZERO,
                distant: false,
                li: self.intensity() * mask / d2,
                pdf: 1.0,
                delta: true,
                textured_at: None,
            });
        }
        let cos_max = self.cone_cos(d)?;
        let axis = to_center / d;
        let wi = Frame::from_normal(axis).to_world(uniform_cone(u, cos_max));
        let (t, n) = self.surface_along(p, wi, axis, d);
        Some(LightSample {
            wi,
            p: p + wi * t,
            n,
            distant: false,
            li: self.radiance() * mask,
            pdf: uniform_cone_pdf(cos_max),
            delta: false,
            textured_at: None,
        })
    }

    /// Cosine of the half-angle of the cone of directions the light fills from distance `d`;
    /// None inside a (hard) sphere, where Dial gives no light (keep shading points outside).
    fn cone_cos(&self, d: f32) -> Option<f32> {
        if self.soft_falloff {
            return Some(d / (d * d + self.radius * self.radius).sqrt());
        }
        if d <= self.radius * 1.0001 {
            return None;
        }
        Some((1.0 - (self.radius * self.radius / (d * d)).min(1.0)).max(0.0).sqrt())
    }

    /// Distance along unit `wi` to the emitting surface, and its normal: the sphere, or the
    /// disc facing the shading point for soft falloff.
    fn surface_along(&self, p: Vec3, wi: Vec3, axis: Vec3, d: f32) -> (f32, Vec3) {
        if self.soft_falloff {
            return (d / wi.dot(axis).max(1e-6), -axis);
        }
        let t = sphere_hit(p, wi, self.center, self.radius).unwrap_or(d);
        (t, (p + wi * t - self.center) / self.radius)
    }

    /// Solid-angle pdf of `sample_li` from `p` for any direction that hits the light.
    pub fn pdf_li(&self, p: Vec3) -> f32 {
        if self.radius == 0.0 {
            return 0.0;
        }
        self.cone_cos((self.center - p).length()).map_or(0.0, uniform_cone_pdf)
    }

    pub fn intersect(&self, ray: &Ray, tmax: f32) -> Option<(f32, Vec3)> {
        if self.radius == 0.0 {
            return None;
        }
        let len = ray.dir.length();
        let dir = ray.dir / len;
        let to_center = self.center - ray.origin;
        let d = to_center.length();
        let axis = to_center / d;
        let cos_max = self.cone_cos(d)?;
        if dir.dot(axis) < cos_max {
            return None;
        }
        let (t, _) = self.surface_along(ray.origin, dir, axis, d);
        let t = t / len;
        if t <= ray.tmin || t >= tmax {
            return None;
        }
        Some((t, self.radiance() * self.spot_mask(-axis)))
    }
}

/// Distance along unit `dir` from `o` to the near side of the sphere, if in front.
fn sphere_hit(o: Vec3, dir: Vec3, c: Vec3, r: f32) -> Option<f32> {
    let oc = o - c;
    let b = oc.dot(dir);
    // Subtract the projection first: stable when the sphere is far compared to its radius.
    let perp = oc - b * dir;
    let h = r * r - perp.length_squared();
    if h < 0.0 {
        return None;
    }
    let h = h.sqrt();
    let t0 = -b - h;
    let t1 = -b + h;
    if t0 > 0.0 {
        Some(t0)
    } else if t1 > 0.0 {
        Some(t1)
    } else {
        None
    }
}

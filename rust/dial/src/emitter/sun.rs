//! Blender's sun: light from a disc of angular diameter `angle` around the direction the sun
//! shines from, with irradiance E (W/m²) on a surface facing it, so radiance E/(π sin²(angle/2)).
//! At angle 0 it is a delta directional light.
use super::{LightDesc, LightSample};
use crate::math::sampling::{uniform_cone, uniform_cone_pdf};
use crate::math::Frame;
use glam::{Vec2, Vec3};
use std::f32::consts::PI;

#[derive(Clone, Debug)]
pub struct SunLight {
    /// Unit direction from the scene towards the sun.
    pub to_sun: Vec3,
    pub cos_half_angle: f32,
    pub irradiance: Vec3,
}

impl SunLight {
    pub fn new(d: &LightDesc, angle: f32) -> SunLight {
        SunLight { to_sun: -d.direction.normalize(), cos_half_angle: (0.5 * angle.min(PI)).cos(), irradiance: d.power }
    }

    pub fn is_delta(&self) -> bool {
        self.cos_half_angle >= 1.0
    }

    fn radiance(&self) -> Vec3 {
        let sin2 = (1.0 - self.cos_half_angle * self.cos_half_angle).max(0.0);
        self.irradiance / (PI * sin2)
    }

    pub fn sample_li(&self, u: Vec2) -> Option<LightSample> {
        if self.is_delta() {
            return Some(LightSample {
                wi: self.to_sun,
                p: Vec3::ZERO,
                n: Vec3::ZERO,
                distant: true,
                li: self.irradiance,
                pdf: 1.0,
                delta: true,
                textured_at: None,
            });
        }
        let wi = Frame::from_normal(self.to_sun).to_world(uniform_cone(u, self.cos_half_angle));
        Some(LightSample {
            wi,
            p: Vec3::ZERO,
            n: Vec3::ZERO,
            distant: true,
            li: self.radiance(),
            pdf: uniform_cone_pdf(self.cos_half_angle),
            delta: false,
            textured_at: None,
        })
    }

    /// Radiance and sampling pdf seen by a ray escaping in unit direction `dir`.
    pub fn le(&self, dir: Vec3) -> Option<(Vec3, f32)> {
        if self.is_delta() || dir.dot(self.to_sun) < self.cos_half_angle {
            return None;
        }
        Some((self.radiance(), uniform_cone_pdf(self.cos_half_angle)))
    }
}

//! Light leaving the emitters (pbrt's `Light::sample_le`), in the two steps the paper's primary
//! VPLs need: a point on the emitters chosen by the area × power pdf
//! (`Emitters::sample_emission_point`), then any number of particles leaving it
//! (`EmissionPoint::sample_le`): one per light path, and one per caustic photon.
use super::point::Spot;
use super::{Emitters, Light};
use crate::material::textured::TrianglePoint;
use crate::math::sampling::{concentric_disk, cosine_hemisphere, uniform_cone, uniform_sphere};
use crate::math::Frame;
use crate::ray::{offset_origin, spawn_offset, Ray};
use glam::{Vec2, Vec3};
use std::f32::consts::PI;

/// A point sampled on the emitters, its value already divided by its pdf.
#[derive(Clone, Copy, Debug)]
pub enum EmissionPoint {
    /// A point on an emitting surface (emissive triangle: both faces; area light: front);
    /// `textured_at`: where on a textured emissive triangle, whose radiance the caller reads.
    Surface { p: Vec3, n: Vec3, radiance: Vec3, area_over_pdf: f32, two_sided: bool, textured_at: Option<TrianglePoint> },
    /// A point or spot light (a sphere of `radius`, soft falloff or not), intensity over pmf;
    /// `light` is its index in `Emitters::lights`.
    Point { p: Vec3, radius: f32, soft: bool, intensity: Vec3, spot: Option<Spot>, light: usize },
    /// Light from a direction at infinity (sun, world): irradiance on a surface facing it, over
    /// pdf; `pdf`: the solid-angle pdf of `to_light` with the light's selection, 0 for a sun of
    /// angle 0 (a delta, which no ray can find).
    Directional { to_light: Vec3, irradiance: Vec3, pdf: f32 },
}

impl Emitters {
    /// Samples a point on the emitters by the area × power pdf: a light by power with
    /// `u_light`, then a point on it uniformly with `u`.
    pub fn sample_emission_point(&self, u_light: f32, u: Vec2) -> Option<EmissionPoint> {
        let (i, pmf) = self.sample_light(u_light)?;
        Some(match &self.lights[i] {
            Light::Triangle(t) => {
                let (p, textured_at) = t.sample_point(u);
                EmissionPoint::Surface { p, n: t.normal, radiance: t.radiance, area_over_pdf: t.area / pmf, two_sided: true, textured_at }
            }
            Light::Area(a) => EmissionPoint::Surface {
                p: a.sample_point(u),
                n: a.normal,
                radiance: a.radiance(),
                area_over_pdf: a.area / pmf,
                two_sided: false,
                textured_at: None,
            },
            Light::Point(l) => EmissionPoint::Point {
                p: l.center,
                radius: l.radius,
                soft: l.soft_falloff,
                intensity: l.intensity() / pmf,
                spot: l.spot,
                light: i,
            },
            Light::Sun(sun) => {
                let ls = sun.sample_li(u)?;
                let pdf = if ls.delta { 0.0 } else { ls.pdf * pmf };
                EmissionPoint::Directional { to_light: ls.wi, irradiance: ls.li / (ls.pdf * pmf), pdf }
            }
            Light::World { radiance } => {
                EmissionPoint::Directional { to_light: uniform_sphere(u), irradiance: *radiance * (4.0 * PI) / pmf, pdf: pmf / (4.0 * PI) }
            }
            Light::Environment(env) => {
                let (to_light, pdf) = env.sample(u)?;
                EmissionPoint::Directional { to_light, irradiance: env.le(to_light) / (pdf * pmf), pdf: pdf * pmf }
            }
        })
    }
}

impl EmissionPoint {
    /// The same point with its emission multiplied by `k`.
    pub fn scaled(self, k: f32) -> EmissionPoint {
        match self {
            EmissionPoint::Surface { p, n, radiance, area_over_pdf, two_sided, textured_at } => {
                EmissionPoint::Surface { p, n, radiance, area_over_pdf: area_over_pdf * k, two_sided, textured_at }
            }
            EmissionPoint::Point { p, radius, soft, intensity, spot, light } => {
                EmissionPoint::Point { p, radius, soft, intensity: intensity * k, spot, light }
            }
            EmissionPoint::Directional { to_light, irradiance, pdf } => {
                EmissionPoint::Directional { to_light, irradiance: irradiance * k, pdf }
            }
        }
    }

    /// Samples a particle leaving this point: its ray and its flux (watts). Light from a
    /// direction at infinity leaves a disc covering the scene's bounding sphere
    /// (`bounds_center`, `bounds_radius`), facing the light, outside the scene.
    pub fn sample_le(&self, bounds_center: Vec3, bounds_radius: f32, u1: Vec2, u2: Vec2) -> Option<(Ray, Vec3)> {
        match *self {
            EmissionPoint::Surface { p, n, radiance, area_over_pdf, two_sided, .. } => {
                let (side, flip) = if two_sided {
                    if u1.x < 0.5 {
                        (n, 2.0)
                    } else {
                        (-n, 2.0)
                    }
                } else {
                    (n, 1.0)
                };
                let d = Frame::from_normal(side).to_world(cosine_hemisphere(u2));
                let origin = offset_origin(p, side, spawn_offset(p), d);
                // Cosine sampling: L cos / pdf = π L.
                Some((Ray::new(origin, d), radiance * area_over_pdf * PI * flip))
            }
            EmissionPoint::Point { p, radius, intensity, spot, .. } => {
                let (d, inv_pdf) = match spot {
                    Some(m) => {
                        (Frame::from_normal(m.axis).to_world(uniform_cone(u2, m.cos_half_angle)), 2.0 * PI * (1.0 - m.cos_half_angle))
                    }
                    None => (uniform_sphere(u2), 4.0 * PI),
                };
                let mask = spot.map_or(1.0, |m| m.mask(d));
                // Particles leave from the sphere's surface, on the side they head to.
                let origin = if radius > 0.0 { p + Frame::from_normal(d).to_world(cosine_hemisphere(u1)) * radius } else { p };
                (mask > 0.0).then(|| (Ray::new(origin, d), intensity * mask * inv_pdf))
            }
            EmissionPoint::Directional { to_light, irradiance, .. } => {
                let r = bounds_radius;
                let disc = concentric_disk(u1) * r;
                let frame = Frame::from_normal(to_light);
                let origin = bounds_center + to_light * (2.0 * r) + frame.s * disc.x + frame.t * disc.y;
                Some((Ray::new(origin, -to_light), irradiance * PI * r * r))
            }
        }
    }
}

//! Glossy transmission (0 < κ < 1): `wo` refracted about Blinn-Phong half vectors (see
//! `blinn_phong`), with the microfacet refraction Jacobian of Walter et al. 2007,
//! "Microfacet Models for Refraction through Rough Surfaces":
//! dωh/dωi = η_i² |wi·h| / (η_o (wo·h) + η_i (wi·h))², and the generalised half vector
//! h ∝ ±(η_o wo + η_i wi) so `pdf` can recover h from (wo, wi).
//!
//! As for glossy reflection the BSDF is defined as colour · pdf / |cos θi| (weight =
//! colour, not reciprocal). Half vectors that give total internal reflection, face away
//! from `wo`, or refract back to `wo`'s side lose the sample (it is absorbed), and `pdf`
//! excludes exactly those directions. No 1/η² radiance scaling is applied (Cycles does
//! not apply it either), so the lobe transports throughput, not radiance.
use glam::{Vec2, Vec3};

use super::blinn_phong::{half_pdf, sample_half};
use super::specular::refract;

/// `wo` (z > 0) refracted about a sampled half vector into the z < 0 side; `eta` =
/// η_far / η_near.
pub(super) fn sample(wo: Vec3, u: Vec2, n: f32, eta: f32) -> Option<Vec3> {
    let h = sample_half(u, n);
    if wo.dot(h) <= 0.0 {
        return None;
    }
    let wi = refract(wo, h, eta)?;
    (wi.z < 0.0).then_some(wi)
}

/// Solid-angle density of [`sample`].
pub(super) fn pdf(wo: Vec3, wi: Vec3, n: f32, eta: f32) -> f32 {
    if wi.z >= 0.0 {
        return 0.0;
    }
    // wo + η wi is parallel to the half vector that refracts wo into wi, and its length is
    // the Jacobian's denominator |(wo·h) + η (wi·h)|.
    let sum = wo + eta * wi;
    let len2 = sum.length_squared();
    if len2.is_nan() || len2 <= 0.0 {
        return 0.0;
    }
    let mut h = sum / len2.sqrt();
    if h.z < 0.0 {
        h = -h;
    }
    let cos_oh = wo.dot(h);
    let cos_ih = wi.dot(h);
    if cos_oh <= 0.0 || cos_ih >= 0.0 {
        return 0.0;
    }
    half_pdf(h.z, n) * eta * eta * -cos_ih / len2
}

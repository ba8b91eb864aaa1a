//! Glossy transmission (0 < κ < 1): `wo` refracted about GGX visible normals (see `ggx`), with
//! the microfacet refraction Jacobian of Walter et al. 2007, "Microfacet Models for Refraction
//! through Rough Surfaces": dωh/dωi = η² |wi·h| / ((wo·h) + η (wi·h))², and the generalised
//! half vector h ∝ ±(wo + η wi) so `eval_pdf` can recover h from (wo, wi).
//!
//! The BSDF per unit colour is f = pdf · G2(wo, wi) / (G1(wo) |cos θi|), so a sample's weight
//! is G2 / G1(wo), as for reflection; the layer above takes the Fresnel share (the layer model
//! weights layers, not microfacets). Half vectors that give total internal reflection or
//! refract back to `wo`'s side lose the sample (it is absorbed), and `eval_pdf` excludes
//! exactly those directions. No 1/η² radiance scaling is applied (Cycles does not apply it
//! either), so the lobe transports throughput, not radiance. The energy that single scattering
//! loses (masking, and microfacets that reflect totally inside) is given back by albedo
//! scaling at `wo`, as for reflection (`ggx_energy::transmission_compensation`).
use glam::{Vec2, Vec3};

use super::ggx::{distribution, masking, masking_root, sample_visible_half};
use super::specular::refract;

/// `wo` (z > 0) refracted about a visible half vector into the z < 0 side; `eta` =
/// η_far / η_near.
pub(super) fn sample(wo: Vec3, u: Vec2, alpha: f32, eta: f32) -> Option<Vec3> {
    let h = sample_visible_half(wo, u, alpha);
    let wi = refract(wo, h, eta)?;
    (wi.z < 0.0 && wi.is_finite()).then_some(wi)
}

/// f per unit colour and the solid-angle density of [`sample`]; zeros where there is none.
pub(super) fn eval_pdf(wo: Vec3, wi: Vec3, alpha: f32, eta: f32) -> (f32, f32) {
    let (f, pdf, _) = eval_pdf_half(wo, wi, alpha, eta);
    (f, pdf)
}

/// [`eval_pdf`] and the half vector it found (zero where there is none), which the rough
/// dielectric's Fresnel needs too.
pub(super) fn eval_pdf_half(wo: Vec3, wi: Vec3, alpha: f32, eta: f32) -> (f32, f32, Vec3) {
    const NONE: (f32, f32, Vec3) = (0.0, 0.0, Vec3::ZERO);
    if wo.z <= 0.0 || wi.z >= 0.0 {
        return NONE;
    }
    // wo + η wi is parallel to the half vector that refracts wo into wi, and its length is
    // the Jacobian's denominator |(wo·h) + η (wi·h)|.
    let sum = wo + eta * wi;
    let len2 = sum.length_squared();
    if len2.is_nan() || len2 <= 0.0 {
        return NONE;
    }
    let mut h = sum / len2.sqrt();
    if h.z < 0.0 {
        h = -h;
    }
    let (cos_oh, cos_ih) = (wo.dot(h), wi.dot(h));
    if cos_oh <= 0.0 || cos_ih >= 0.0 {
        return NONE;
    }
    let g1 = masking(wo.z, alpha);
    let visible = g1 * cos_oh * distribution(h, alpha) / wo.z;
    let pdf = visible * eta * eta * -cos_ih / len2;
    let cos_i = -wi.z;
    let (a_o, a_i) = (masking_root(wo.z, alpha), masking_root(cos_i, alpha));
    let g2 = 2.0 * wo.z * cos_i / (a_o * cos_i + a_i * wo.z);
    let f = pdf * g2 / (g1 * cos_i);
    if f.is_finite() && pdf.is_finite() && pdf > 0.0 {
        (f, pdf, h)
    } else {
        NONE
    }
}

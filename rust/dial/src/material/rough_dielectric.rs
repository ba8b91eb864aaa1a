//! A rough dielectric interface (glass, Principled transmission): GGX microfacets that each
//! reflect a Fresnel share F(wo·h) of the light and refract the rest (Walter et al. 2007), as
//! Cycles' glass BSDF does. A layer pair, a Fresnel-weighted glossy reflection right over a
//! rough refracting layer (`layer::Stacked`), becomes this lobe for the refracting layer's
//! weight: weighting the pair by the Fresnel of the macro surface instead keeps rough glass
//! reflecting at grazing angles as if it were smooth (0.31 of the light at cos 0.2 outside
//! glass for roughness 0.5, where the microfacets reflect 0.15) and traps all the light
//! below the critical angle inside (the microfacets let 0.35 out at cos 0.5 for roughness 1).
//!
//! Sampling takes a visible normal (`ggx`), then reflects with probability F(wo·h) and
//! refracts otherwise, so a sample's weight is G2 / G1 either way. Microfacets that reflect
//! totally have F = 1. Reflection per unit colour and transmission per unit colour are kept
//! apart so the layers' two colours (reflection tint, transmission colour) apply to them. The
//! light single scattering loses is given back by scaling the lobe by 1 / E at `wo`, with E
//! the lobe's albedo (`ggx_energy::dielectric_albedo`), as Cycles' glass does.
use glam::{Vec2, Vec3};

use super::fresnel::fresnel_dielectric;
use super::ggx::{reflection_eval_pdf_half, sample_visible_half};
use super::glossy_transmission;
use super::specular::refract;
use crate::math::reflect;

/// `wo` (z > 0) reflected or refracted about a visible half vector, the choice made by
/// `u_choice` against F(wo·h); `eta` = η_far / η_near.
pub(super) fn sample(wo: Vec3, u: Vec2, u_choice: f32, alpha: f32, eta: f32) -> Option<Vec3> {
    let h = sample_visible_half(wo, u, alpha);
    let fresnel = fresnel_dielectric(wo.dot(h), eta);
    let wi = if u_choice < fresnel { reflect(wo, h) } else { refract(wo, h, eta)? };
    let kept = if wi.z > 0.0 { u_choice < fresnel } else { u_choice >= fresnel };
    (kept && wi.is_finite() && wi.z != 0.0).then_some(wi)
}

/// f per unit colour and the solid-angle density of [`sample`] at `wi`; zeros where there
/// is none. Reflection for `wi` on `wo`'s side, transmission across.
pub(super) fn eval_pdf(wo: Vec3, wi: Vec3, alpha: f32, eta: f32) -> (f32, f32) {
    if wo.z <= 0.0 || wi.z == 0.0 {
        return (0.0, 0.0);
    }
    let (f, pdf, h) =
        if wi.z > 0.0 { reflection_eval_pdf_half(wo, wi, alpha) } else { glossy_transmission::eval_pdf_half(wo, wi, alpha, eta) };
    if pdf <= 0.0 {
        return (0.0, 0.0);
    }
    let fresnel = fresnel_dielectric(wo.dot(h), eta);
    let share = if wi.z > 0.0 { fresnel } else { 1.0 - fresnel };
    (f * share, pdf * share)
}

//! Glossy reflection (0 < κ < 1): half vectors drawn from a normalised Blinn-Phong
//! distribution D(h) = (n+1)/(2π) cos^n θh, n = 1024κ + 1, and `wo` reflected about them.
//!
//! The BSDF is *defined* from the sampler, f = colour · pdf(wi) / max(|cos θi|, |cos θo|).
//! The reflection pdf D(h) cos θh / (4 |wo·h|) is symmetric in wo and wi (|wo·h| = |wi·h|), so
//! f is reciprocal, and the max bounds what it reflects from either side: ∫ f |cos θ| dω ≤
//! colour · ∫ pdf dω ≤ colour, for light arriving from any direction, grazing included. A
//! sample's weight f·|cos θi|/pdf is colour · |cos θi| / max(|cos θi|, |cos θo|): the colour
//! unless the sampled direction is nearer the horizon than `wo`.
//! Glossy transmission (glossy_transmission.rs) is defined the same way; its pdf is not
//! symmetric (the refraction Jacobian), so from the denser side it passes up to η² of the
//! light, the solid-angle compression of radiance that Dial, like Cycles, does not undo.
//! Dividing by |cos θi| alone would make the eye side's weight exactly the colour but reflect
//! grazing light several times over (`material::tests::glossy_lobes_reflect_at_most_the_light_they_receive`).
use glam::{Vec2, Vec3};
use std::f32::consts::{FRAC_1_PI, PI};

use crate::math::pow::pow_unit;
use crate::math::reflect;

/// Blinn-Phong exponent of a (clamped) κ.
#[inline]
pub fn exponent(kappa: f32) -> f32 {
    1024.0 * kappa + 1.0
}

/// A half vector about +z with density [`half_pdf`].
pub(super) fn sample_half(u: Vec2, n: f32) -> Vec3 {
    // cos θh = u^(1/(n+1)); computing 1 − cos θh through expm1 keeps resolution next to the
    // pole, where the sharp lobes live and cos θh rounds to 1.
    let one_minus_cos = -(u.x.ln() / (n + 1.0)).exp_m1();
    let cos_theta = 1.0 - one_minus_cos;
    let sin_theta = (one_minus_cos * (2.0 - one_minus_cos)).max(0.0).sqrt();
    let phi = 2.0 * PI * u.y;
    Vec3::new(sin_theta * phi.cos(), sin_theta * phi.sin(), cos_theta)
}

/// Solid-angle density of [`sample_half`] at a half vector with z component `cos_h`.
#[inline]
pub(super) fn half_pdf(cos_h: f32, n: f32) -> f32 {
    if cos_h > 0.0 {
        (n + 1.0) * 0.5 * FRAC_1_PI * cos_h.min(1.0).powf(n)
    } else {
        0.0
    }
}

/// `wo` (z > 0) reflected about a sampled half vector; `None` if it would leave below
/// the horizon.
pub(super) fn sample_reflection(wo: Vec3, u: Vec2, n: f32) -> Option<Vec3> {
    let h = sample_half(u, n);
    if wo.dot(h) <= 0.0 {
        return None;
    }
    let wi = reflect(wo, h);
    (wi.z > 0.0).then_some(wi)
}

/// Solid-angle density of [`sample_reflection`]: D(h) / (4 |wo·h|).
pub(super) fn reflection_pdf(wo: Vec3, wi: Vec3, n: f32) -> f32 {
    if wi.z <= 0.0 {
        return 0.0;
    }
    let Some(h) = (wo + wi).try_normalize() else {
        return 0.0;
    };
    let cos_oh = wo.dot(h);
    if cos_oh <= 0.0 {
        return 0.0;
    }
    half_pdf(h.z, n) / (4.0 * cos_oh)
}

/// The glossy BSDF per unit colour, f = D(h) / (4 |wo·h| max(cos θi, cos θo)), in world-space
/// dot products for gathering's lane loops (`ppgi::gathering`), which evaluate it across a run
/// of eye vertices at once: unit `wo` towards the eye and its cosine `cos_o` to the shading
/// normal `ns` on its `side` (±1), light from unit `w` at cosine `cos_x` to `ns`, exponent
/// `n`. With `pow_unit` for cos^n θh, it equals the local-frame form ([`reflection_pdf`] over
/// the larger cosine) up to rounding; 0 where the lobe has no value.
#[inline(always)]
pub fn lobe_world(wo: [f32; 3], w: [f32; 3], ns: [f32; 3], side: f32, cos_o: f32, cos_x: f32, n: f32) -> f32 {
    let cos_i = cos_x * side;
    let h = [wo[0] + w[0], wo[1] + w[1], wo[2] + w[2]];
    let h2 = h[0] * h[0] + h[1] * h[1] + h[2] * h[2];
    let inv_h = 1.0 / h2.sqrt();
    let cos_oh = (wo[0] * h[0] + wo[1] * h[1] + wo[2] * h[2]) * inv_h;
    let cos_h = (ns[0] * h[0] + ns[1] * h[1] + ns[2] * h[2]) * inv_h * side;
    let pdf = (n + 1.0) * 0.5 * FRAC_1_PI * pow_unit(cos_h, n) / (4.0 * cos_oh);
    let lobe = pdf / cos_i.max(cos_o);
    if (cos_i > 0.0) & (h2 > 0.0) & (cos_oh > 0.0) & (cos_h > 0.0) & lobe.is_finite() {
        lobe
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::rng::Purpose;
    use crate::math::sampling::uniform_sphere;
    use crate::math::{Frame, Sampler};

    #[test]
    fn the_world_space_lobe_is_the_local_one() {
        let mut s = Sampler::new(5, 0, Purpose::Pixel, 0);
        let mut compared = 0;
        for k in 0..4000 {
            let ns = uniform_sphere(s.next_2d());
            let frame = Frame::from_normal(ns);
            let (wo, wi) = (uniform_sphere(s.next_2d()), uniform_sphere(s.next_2d()));
            let n = exponent([0.0, 0.05, 0.2, 0.6][k % 4]);
            let side = if wo.dot(ns) >= 0.0 { 1.0 } else { -1.0 };
            let (lo, li) = (frame.to_local(wo) * side, frame.to_local(wi) * side);
            let local = if lo.z > 0.0 && li.z > 0.0 { reflection_pdf(lo, li, n) / li.z.max(lo.z) } else { 0.0 };
            let world = lobe_world(wo.to_array(), wi.to_array(), ns.to_array(), side, wo.dot(ns) * side, wi.dot(ns), n);
            // pow_unit's stated relative error (math/pow.rs) and rounding of the two frames.
            assert!((world - local).abs() <= 2e-3 * local.max(1e-3), "n {n}: world {world} vs local {local}");
            compared += (local > 0.0) as u32;
        }
        assert!(compared > 500, "{compared} directions with a value");
    }
}

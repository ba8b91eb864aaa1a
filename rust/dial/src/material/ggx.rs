//! The GGX (Trowbridge-Reitz) microfacet lobe of a glossy layer (0 < κ < 1): its normal
//! distribution D, the height-correlated Smith masking G2, half vectors drawn from the
//! distribution of visible normals (Dupuy and Benyoub 2023, "Sampling Visible GGX Normals with
//! Spherical Caps"), and reflection about them. Glossy transmission (glossy_transmission.rs)
//! refracts about the same half vectors.
//!
//! Width: α = √((1 − κ) / (410κ + 1)), clamped below at [`MIN_ALPHA`]. It is 1 as κ → 0, 0 at
//! κ = 1 (the mirror), and at κ = 0.2 it is the Beckmann width α² = 2 / (n + 2) of the paper's
//! Blinn-Phong exponent n = 1024κ + 1 (within 0.1 %; at κ = 0.05, within 10 %), so the paper's
//! diffuse/specular partition at κ = 0.2 falls at the same lobe width as the paper's (a
//! Blender roughness of 0.313; the add-on's `kappa_from_roughness` inverts this with
//! α = roughness², Blender's convention).
//!
//! Reflection per unit colour, `wo` and `wi` on the +z side:
//! f_ss = D(h) G2(wo, wi) / (4 cos θo cos θi) = D(h) / (2 (a_o cos θi + a_i cos θo)), with
//! a_x = √(α² + (1 − α²) cos² θx); pdf = G1(wo) D(h) / (4 cos θo) = D(h) / (2 (a_o + cos θo)),
//! so a sample's weight f_ss cos θi / pdf is G2 / G1(wo) ≤ 1. The energy that single
//! scattering loses (up to a third at α = 1) is given back by `ggx_energy`, as Cycles'
//! Multiscatter GGX does.
use glam::{Vec2, Vec3};
use std::f32::consts::{FRAC_1_PI, PI};

use crate::math::reflect;

/// The narrowest lobe below κ = 1: keeps D's peak 1/(π α²) and the BSDF at grazing
/// directions finite in f32 (κ above 0.9995 has this width; a Blender roughness of 0.03).
pub const MIN_ALPHA: f32 = 1e-3;

/// The constant of [`alpha`]: puts α(0.2) at the Beckmann width of Blinn-Phong n = 205.8.
const WIDTH_SCALE: f32 = 410.0;

/// The GGX width α of a (clamped) κ in (0, 1); see the module documentation.
#[inline]
pub fn alpha(kappa: f32) -> f32 {
    ((1.0 - kappa) / (WIDTH_SCALE * kappa + 1.0)).sqrt().clamp(MIN_ALPHA, 1.0)
}

/// The κ of width α: [`alpha`]'s inverse on [MIN_ALPHA, 1].
#[inline]
pub fn kappa(alpha: f32) -> f32 {
    let a2 = alpha * alpha;
    ((1.0 - a2) / (1.0 + WIDTH_SCALE * a2)).clamp(0.0, 1.0)
}

/// D(h) of a unit half vector about +z (1/sr); written with the tangential part x² + y² so a
/// sharp lobe keeps its resolution where cos θh rounds to 1.
#[inline]
pub(super) fn distribution(h: Vec3, alpha: f32) -> f32 {
    if h.z <= 0.0 {
        return 0.0;
    }
    let a2 = alpha * alpha;
    let t = h.x * h.x + h.y * h.y + a2 * h.z * h.z;
    a2 * FRAC_1_PI / (t * t)
}

/// √(α² + (1 − α²) cos²θ): the masking term's root, for a cosine in [0, 1].
#[inline]
pub fn masking_root(cos: f32, alpha: f32) -> f32 {
    let a2 = alpha * alpha;
    (a2 + (1.0 - a2) * cos * cos).sqrt()
}

/// Smith masking of one direction, G1 = 2 cos θ / (cos θ + a).
#[inline]
pub(super) fn masking(cos: f32, alpha: f32) -> f32 {
    2.0 * cos / (cos + masking_root(cos, alpha))
}

/// A half vector about +z, drawn with the density of normals visible from `wo` (z > 0):
/// G1(wo) max(0, wo·h) D(h) / cos θo.
pub(super) fn sample_visible_half(wo: Vec3, u: Vec2, alpha: f32) -> Vec3 {
    // Stretch wo to the configuration of unit roughness, sample the spherical cap of normals
    // it sees on the unit hemisphere, and unstretch.
    let wo_std = Vec3::new(wo.x * alpha, wo.y * alpha, wo.z).normalize();
    let phi = 2.0 * PI * u.x;
    let z = (1.0 - u.y) * (1.0 + wo_std.z) - wo_std.z;
    let sin_theta = (1.0 - z * z).max(0.0).sqrt();
    let h_std = Vec3::new(sin_theta * phi.cos(), sin_theta * phi.sin(), z) + wo_std;
    Vec3::new(h_std.x * alpha, h_std.y * alpha, h_std.z.max(0.0)).normalize_or(Vec3::Z)
}

/// `wo` (z > 0) reflected about a visible half vector; `None` if it would leave below the
/// horizon (those samples are the energy single scattering loses).
pub(super) fn sample_reflection(wo: Vec3, u: Vec2, alpha: f32) -> Option<Vec3> {
    let h = sample_visible_half(wo, u, alpha);
    let wi = reflect(wo, h);
    (wi.z > 0.0 && wi.is_finite()).then_some(wi)
}

/// The single-scattering reflection per unit colour, f_ss, and the solid-angle density of
/// [`sample_reflection`], both directions on the +z side; zeros elsewhere.
pub(super) fn reflection_eval_pdf(wo: Vec3, wi: Vec3, alpha: f32) -> (f32, f32) {
    let (f, pdf, _) = reflection_eval_pdf_half(wo, wi, alpha);
    (f, pdf)
}

/// [`reflection_eval_pdf`] and the half vector (zero where there is none), which the rough
/// dielectric's Fresnel needs too.
pub(super) fn reflection_eval_pdf_half(wo: Vec3, wi: Vec3, alpha: f32) -> (f32, f32, Vec3) {
    if wo.z <= 0.0 || wi.z <= 0.0 {
        return (0.0, 0.0, Vec3::ZERO);
    }
    let Some(h) = (wo + wi).try_normalize() else {
        return (0.0, 0.0, Vec3::ZERO);
    };
    let d = distribution(h, alpha);
    let (a_o, a_i) = (masking_root(wo.z, alpha), masking_root(wi.z, alpha));
    let f = d * 0.5 / (a_o * wi.z + a_i * wo.z);
    let pdf = d * 0.5 / (a_o + wo.z);
    if f.is_finite() && pdf.is_finite() && pdf > 0.0 {
        (f, pdf, h)
    } else {
        (0.0, 0.0, Vec3::ZERO)
    }
}

/// What [`lobe_world`] needs of the eye side, worked out once per vertex.
#[derive(Clone, Copy, Debug)]
pub struct WorldLobe {
    /// ±1: the side of the shading normal `wo` is on.
    pub side: f32,
    /// cos θo to the shading normal on that side, and its [`masking_root`].
    pub cos_o: f32,
    pub a_o: f32,
    /// α².
    pub a2: f32,
}

/// f_ss per unit colour in world-space dot products, for gathering's lane loops
/// (`ppgi::gathering`), which evaluate it across a run of eye vertices at once: unit `wo`
/// towards the eye, the shading normal `ns`, the lobe `at` its `wo`, light from unit `w` at
/// cosine `cos_x` to `ns`. Equal to [`reflection_eval_pdf`]'s f up to rounding; 0 where the
/// lobe has no value. No branches and one square root, so the loop vectorises.
#[inline(always)]
pub fn lobe_world(wo: [f32; 3], w: [f32; 3], ns: [f32; 3], at: WorldLobe, cos_x: f32) -> f32 {
    let WorldLobe { side, cos_o, a_o, a2 } = at;
    let cos_i = cos_x * side;
    let h = [wo[0] + w[0], wo[1] + w[1], wo[2] + w[2]];
    let h2 = h[0] * h[0] + h[1] * h[1] + h[2] * h[2];
    let h_n = (ns[0] * h[0] + ns[1] * h[1] + ns[2] * h[2]) * side;
    // D with cos²θh = h_n² / h2 and sin²θh = 1 − cos²θh, multiplied through by h2².
    let t = (h2 - h_n * h_n) + a2 * h_n * h_n;
    let d = a2 * FRAC_1_PI * h2 * h2 / (t * t);
    let a_i = (a2 + (1.0 - a2) * cos_i * cos_i).sqrt();
    let lobe = d * 0.5 / (a_o * cos_i + a_i * cos_o);
    if (cos_i > 0.0) & (cos_o > 0.0) & (h_n > 0.0) & lobe.is_finite() {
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
            let a = alpha([1e-6, 0.05, 0.2, 0.6][k % 4]);
            let side = if wo.dot(ns) >= 0.0 { 1.0 } else { -1.0 };
            let (lo, li) = (frame.to_local(wo) * side, frame.to_local(wi) * side);
            let local = reflection_eval_pdf(lo, li, a).0;
            let cos_o = wo.dot(ns) * side;
            let a_o = masking_root(cos_o, a);
            let at = WorldLobe { side, cos_o, a_o, a2: a * a };
            let world = lobe_world(wo.to_array(), wi.to_array(), ns.to_array(), at, wi.dot(ns));
            // Rounding of the two frames: the world form takes sin²θh as a difference, which
            // loses digits next to the peak of the sharper lobes.
            assert!((world - local).abs() <= 2e-3 * local.max(1e-3), "α {a}: world {world} vs local {local}");
            compared += (local > 0.0) as u32;
        }
        assert!(compared > 500, "{compared} directions with a value");
    }

    #[test]
    fn the_width_follows_the_papers_partition_and_inverts() {
        // The Beckmann width of the paper's Blinn-Phong exponent at κ, α² = 2 / (1024κ + 3).
        let beckmann = |k: f32| (2.0 / (1024.0 * k + 3.0)).sqrt();
        assert!((alpha(0.05) / beckmann(0.05) - 1.0).abs() < 0.10);
        assert!((alpha(0.2) / beckmann(0.2) - 1.0).abs() < 1e-3);
        assert!(alpha(1e-7) > 0.999 && alpha(0.999_999) == MIN_ALPHA);
        for k in [1e-4f32, 0.01, 0.1, 0.2, 0.5, 0.9, 0.999] {
            assert!((kappa(alpha(k)) - k).abs() < 1e-4 * k.max(0.01), "κ {k}: {}", kappa(alpha(k)));
        }
    }

    /// Visible normals integrate to 1 over the hemisphere for every wo: the projected area of
    /// the microsurface is that of the macrosurface (G1's definition). Checked by sampling:
    /// the mean of 1/density-weighted indicator over uniform directions.
    #[test]
    fn visible_normals_have_the_stated_density() {
        let mut s = Sampler::new(9, 0, Purpose::Pixel, 0);
        for a in [0.05f32, 0.3, 1.0] {
            for cos_o in [1.0f32, 0.5, 0.05] {
                let wo = Vec3::new((1.0 - cos_o * cos_o).sqrt(), 0.0, cos_o);
                // ∫ D_wo(h) dω over the upper hemisphere by uniform sampling of h.
                let n = 400_000;
                let mut sum = 0.0f64;
                for _ in 0..n {
                    let h = uniform_sphere(s.next_2d());
                    let h = Vec3::new(h.x, h.y, h.z.abs());
                    let density = masking(cos_o, a) * wo.dot(h).max(0.0) * distribution(h, a) / cos_o;
                    sum += (density * 2.0 * PI) as f64;
                }
                let integral = sum / n as f64;
                // Sharp lobes make uniform sampling noisy: 5 % at α = 0.05 is ~4 standard errors.
                let tol = if a < 0.1 { 0.05 } else { 0.01 };
                assert!((integral - 1.0).abs() < tol, "α {a} cos {cos_o}: {integral}");
            }
        }
    }
}

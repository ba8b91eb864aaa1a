//! Lazy spectral rendering, the paper's Section 6: transport stays RGB until a path meets a
//! dispersive material; there it takes a wavelength sampled from its RGB colour, that
//! wavelength's colour replaces its RGB throughput, and it keeps the wavelength (and the
//! IOR it implies) until the path ends.
//!
//! # Method
//!
//! Each RGB channel c is given a smooth, normalised spectral response φ_c over
//! [`LAMBDA_MIN`]..[`LAMBDA_MAX`] (380–720 nm): a truncated logistic bell (close to a Gaussian,
//! but with a closed-form inverse CDF) centred on the dominant wavelength of the sRGB primary
//! (R 611 nm, G 549 nm, B 464 nm), with ∫φ_c dλ = 1 over the range. Light of RGB colour C is
//! read as the spectrum Σ_c C_c φ_c(λ).
//!
//! A path with RGB throughput C meeting its first dispersive material (one with
//! `dispersion` > 0) samples λ from the mixture
//!
//!   p(λ) = Σ_c (C_c / ΣC) φ_c(λ)        (pick c with probability C_c / ΣC, then λ ~ φ_c)
//!
//! and its throughput becomes, per channel k,
//!
//!   C'_k = C_k φ_k(λ) / p(λ)  = ΣC · C_k φ_k(λ) / Σ_c C_c φ_c(λ),
//!
//! so 0 ≤ C'_k ≤ ΣC: the recoloured throughput is bounded by the sum of the old one.
//!
//! # Why this is unbiased with respect to RGB
//!
//! E[C'_k] = ∫ p(λ) · C_k φ_k(λ)/p(λ) dλ = C_k ∫ φ_k(λ) dλ = C_k, for every C ≥ 0 (p > 0
//! wherever C_k φ_k > 0, since p ≥ (C_k/ΣC) φ_k). More generally, if T(λ) is what the rest of
//! the path contributes (RGB, depending on λ only through the IORs), the estimator's mean is
//! Σ_k C_k ∫ φ_k(λ) T_k(λ) dλ: the answer of a renderer in which channel k's light has the
//! spectrum φ_k. Where T does not depend on λ (no dispersion after all, or dispersion 0),
//! that is exactly C·T, the RGB renderer's answer, so switching to a wavelength never
//! changes an expected colour; it only adds colour noise, and only to paths that meet
//! dispersion (the rest stay RGB and pay nothing: "lazy").
//!
//! # Index of refraction
//!
//! A dispersive material's layers are seen with `ior` replaced by Cauchy's n(λ) = A + B/λ²
//! through n_d = `ior` at the d line ([`LAMBDA_D`], 587.6 nm) with the Abbe number
//! V = 1/`dispersion` = (n_d − 1)/(n_F − n_C) (F 486.1 nm, C 656.3 nm):
//!
//!   B = (n_d − 1) · dispersion / (λ_F⁻² − λ_C⁻²),   A = n_d − B/λ_d².
//!
//! (Blender's Dispersion input is the same 1/V.) n(λ) is kept on the same side of 1 as n_d
//! (absurd dispersions would otherwise turn glass into "air" for red) and within the
//! material model's [1/MAX_IOR, MAX_IOR].
//!
//! A path keeps its wavelength across all later hits: every dispersive material it meets
//! afterwards is seen at that λ ([`resolve`] and, for gathering at stored vertices,
//! [`at_wavelength`]); non-dispersive materials are always returned borrowed.
use crate::material::{Material, MAX_IOR};
use glam::Vec3;
use std::borrow::Cow;

/// Shortest wavelength a path can take, nm.
pub const LAMBDA_MIN: f32 = 380.0;
/// Longest wavelength a path can take, nm.
pub const LAMBDA_MAX: f32 = 720.0;
/// Fraunhofer d line (helium), where `ior` is given, nm.
pub const LAMBDA_D: f32 = 587.6;
/// Fraunhofer F line (hydrogen), nm.
pub const LAMBDA_F: f32 = 486.1;
/// Fraunhofer C line (hydrogen), nm.
pub const LAMBDA_C: f32 = 656.3;

/// (centre, logistic scale) in nm of the R, G, B responses. A logistic of scale s has a
/// standard deviation of s·π/√3 ≈ 1.81 s.
const RESPONSES: [(f64, f64); 3] = [(611.0, 17.0), (549.0, 14.0), (464.0, 14.0)];

/// The spectral state a path carries: RGB until it meets dispersion.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PathSpectrum {
    /// Wavelength in nm once the path has met a dispersive material.
    pub wavelength: Option<f32>,
}

/// Whether the material disperses (the same test as `Scene::has_dispersion`).
pub fn is_dispersive(material: &Material) -> bool {
    material.dispersion.is_finite() && material.dispersion > 0.0
}

fn logistic(z: f64) -> f64 {
    1.0 / (1.0 + (-z).exp())
}

/// The truncation of response `c`'s logistic CDF: F(λ_min), F(λ_max).
fn cdf_range(c: usize) -> (f64, f64) {
    let (mu, s) = RESPONSES[c];
    (logistic((LAMBDA_MIN as f64 - mu) / s), logistic((LAMBDA_MAX as f64 - mu) / s))
}

fn response_f64(c: usize, lambda: f64) -> f64 {
    if !(lambda >= LAMBDA_MIN as f64 && lambda <= LAMBDA_MAX as f64) {
        return 0.0;
    }
    let (mu, s) = RESPONSES[c];
    let (lo, hi) = cdf_range(c);
    let cosh = ((lambda - mu) / (2.0 * s)).cosh();
    1.0 / (4.0 * s * cosh * cosh * (hi - lo))
}

/// φ_c(λ), 1/nm: channel `c`'s (0 R, 1 G, 2 B) normalised spectral response; 0 outside
/// [`LAMBDA_MIN`], [`LAMBDA_MAX`] and for NaN.
pub fn response(c: usize, lambda: f32) -> f32 {
    response_f64(c, lambda as f64) as f32
}

/// (φ_r, φ_g, φ_b)(λ).
pub fn response_rgb(lambda: f32) -> Vec3 {
    Vec3::new(response(0, lambda), response(1, lambda), response(2, lambda))
}

/// The wavelength with CDF value `u` under φ_c.
fn sample_response(c: usize, u: f64) -> f64 {
    let (mu, s) = RESPONSES[c];
    let (lo, hi) = cdf_range(c);
    let v = (lo + u.clamp(0.0, 1.0) * (hi - lo)).clamp(lo, hi);
    let lambda = mu + s * (v / (1.0 - v)).ln();
    lambda.clamp(LAMBDA_MIN as f64, LAMBDA_MAX as f64)
}

/// Samples λ from p(λ) = Σ_c (C_c/ΣC) φ_c(λ) for throughput `c` and returns it with the
/// recoloured throughput C_k φ_k(λ)/p(λ) (whose mean is `c`; see the module docs). `None`
/// for a zero, negative or non-finite throughput (nothing to recolour).
pub fn sample_wavelength(c: Vec3, u: f32) -> Option<(f32, Vec3)> {
    if !c.is_finite() || c.min_element() < 0.0 {
        return None;
    }
    let w = c.as_dvec3();
    let sum = w.x + w.y + w.z;
    if !(sum > 0.0 && sum.is_finite()) {
        return None;
    }
    // Pick a channel in proportion to C_c, reusing what is left of u for λ (rounding may put
    // u past the last positive channel: take that one).
    let u = if u.is_finite() { u.clamp(0.0, 1.0) } else { 0.5 };
    let target = u as f64 * sum;
    let before = [0.0, w.x, w.x + w.y];
    let channel = (0..3).find(|&k| w[k] > 0.0 && target < before[k] + w[k]).or_else(|| (0..3).rev().find(|&k| w[k] > 0.0))?;
    let u_lambda = (target - before[channel]) / w[channel];
    let lambda = sample_response(channel, u_lambda);
    let phi = [0, 1, 2].map(|k| response_f64(k, lambda));
    let mixture: f64 = (0..3).map(|k| w[k] * phi[k]).sum::<f64>(); // = ΣC · p(λ)
    if !(mixture > 0.0 && mixture.is_finite()) {
        return None;
    }
    let recoloured =
        Vec3::new((sum * w.x * phi[0] / mixture) as f32, (sum * w.y * phi[1] / mixture) as f32, (sum * w.z * phi[2] / mixture) as f32);
    let bound = (sum as f32).min(f32::MAX);
    recoloured.is_finite().then(|| (lambda as f32, recoloured.clamp(Vec3::ZERO, Vec3::splat(bound))))
}

/// Cauchy's n(λ) = A + B/λ² through `n_d` at 587.6 nm with Abbe number 1/`dispersion`
/// (see the module docs). `n_d` unchanged for no dispersion or unusable input.
pub fn cauchy_ior(n_d: f32, dispersion: f32, lambda: f32) -> f32 {
    if !(n_d.is_finite() && n_d > 0.0 && dispersion.is_finite() && dispersion > 0.0 && lambda.is_finite() && lambda > 0.0) {
        return n_d;
    }
    let inv2 = |l: f32| 1.0 / (l as f64 * l as f64);
    let nd = n_d as f64;
    let b = (nd - 1.0) * dispersion as f64 / (inv2(LAMBDA_F) - inv2(LAMBDA_C));
    let a = nd - b * inv2(LAMBDA_D);
    let n = a + b * inv2(lambda);
    let n = if nd >= 1.0 { n.max(1.0) } else { n.min(1.0) };
    let n = n.clamp(1.0 / MAX_IOR as f64, MAX_IOR as f64) as f32;
    if n.is_finite() {
        n
    } else {
        n_d
    }
}

/// The material with every layer's `ior` at wavelength `lambda`.
fn with_wavelength(mut material: Material, lambda: f32) -> Material {
    let dispersion = material.dispersion;
    for c in &mut material.components {
        for l in &mut c.layers {
            l.ior = cauchy_ior(l.ior, dispersion, lambda);
        }
    }
    material
}

/// The material a path sees at a hit: the scene's material (or the one its textures make
/// there), or for a path with a wavelength (or one that takes one here) the material with its
/// IORs at that wavelength. A path meeting dispersion for the first time takes its wavelength
/// from `u` and has its `throughput` recoloured.
pub fn resolve<'a>(material: Cow<'a, Material>, path: &mut PathSpectrum, throughput: &mut Vec3, u: f32) -> Cow<'a, Material> {
    if !is_dispersive(&material) {
        return material;
    }
    if path.wavelength.is_none() {
        let Some((lambda, recoloured)) = sample_wavelength(*throughput, u) else {
            return material; // nothing carried: no wavelength needed
        };
        path.wavelength = Some(lambda);
        *throughput = recoloured;
    }
    at_wavelength(material, path)
}

/// The material as a path that already carries a wavelength sees it (gathering at a stored
/// eye vertex or a VPL): IORs at that wavelength; the material as given for RGB paths.
pub fn at_wavelength<'a>(material: Cow<'a, Material>, path: &PathSpectrum) -> Cow<'a, Material> {
    match path.wavelength {
        Some(lambda) if is_dispersive(&material) && lambda.is_finite() => Cow::Owned(with_wavelength(material.into_owned(), lambda)),
        _ => material,
    }
}

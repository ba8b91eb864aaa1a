//! Dielectric Fresnel reflectance. Layers flagged `fresnel` take this share of the mass
//! left to them, which is how a clear coat or glass reflects more at grazing angles.

/// Indices of refraction are clamped to [1/MAX_IOR, MAX_IOR]: no real dielectric comes
/// near it, Fresnel is ≈ 1 beyond it anyway, and squares of the ratio stay far from
/// f32 overflow.
pub const MAX_IOR: f32 = 1000.0;

/// Exact unpolarised Fresnel reflectance of a smooth interface between two dielectrics.
///
/// `cos_i` is the cosine of the incident angle (measured on the incident side) and `eta`
/// the relative index η_far / η_near. Total internal reflection gives 1; index-matched
/// media (`eta == 1`) give exactly 0. Unusable `eta` (≤ 0, NaN) or a NaN cosine give 0.
pub fn fresnel_dielectric(cos_i: f32, eta: f32) -> f32 {
    if eta.is_nan() || eta <= 0.0 || cos_i.is_nan() {
        return 0.0;
    }
    if eta == 1.0 {
        // The general formula would leave rounding noise (and 0/0 at grazing incidence).
        return 0.0;
    }
    let eta = eta.clamp(1.0 / MAX_IOR, MAX_IOR);
    let cos_i = cos_i.clamp(0.0, 1.0);
    let sin2_t = (1.0 - cos_i * cos_i) / (eta * eta);
    if sin2_t >= 1.0 {
        return 1.0;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    let r_parallel = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    let r_perpendicular = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    0.5 * (r_parallel * r_parallel + r_perpendicular * r_perpendicular)
}

/// Relative index seen from `wo`: entering the medium from the front, leaving it from
/// the back.
#[inline]
pub fn relative_eta(ior: f32, wo_z: f32) -> f32 {
    if wo_z > 0.0 {
        ior
    } else {
        1.0 / ior
    }
}

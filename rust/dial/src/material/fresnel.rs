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

/// The hemispherical average 2 ∫ F(μ) μ dμ of [`fresnel_dielectric`] for relative index
/// `eta`: the reflectance of light bouncing between microfacets (`ggx_energy`). Read
/// linearly from two tables made once per process (1 ms), over 1/η for η ≥ 1 and over η below,
/// 257 nodes each; within 5e-4 of the integral (`fresnel_average_is_the_integral`; the kink at the critical angle costs most of it).
pub fn fresnel_average(eta: f32) -> f32 {
    if eta.is_nan() || eta <= 0.0 || eta == 1.0 {
        return 0.0;
    }
    let eta = eta.clamp(1.0 / MAX_IOR, MAX_IOR);
    let tables = average_tables();
    let (table, x) = if eta > 1.0 { (&tables[0], 1.0 / eta) } else { (&tables[1], eta) };
    let t = x * (AVERAGE_NODES - 1) as f32;
    let i = (t as usize).min(AVERAGE_NODES - 2);
    let f = t - i as f32;
    table[i] * (1.0 - f) + table[i + 1] * f
}

const AVERAGE_NODES: usize = 257;

/// [`fresnel_average`] at x = k / 256: [from outside, η = 1/x; from inside, η = x].
fn average_tables() -> &'static [[f32; AVERAGE_NODES]; 2] {
    static TABLES: std::sync::OnceLock<[[f32; AVERAGE_NODES]; 2]> = std::sync::OnceLock::new();
    TABLES.get_or_init(|| {
        let node = |k: usize| (k as f32 / (AVERAGE_NODES - 1) as f32).max(1.0 / MAX_IOR);
        let outside = std::array::from_fn(|k| hemispherical_average(1.0 / node(k), 512) as f32);
        let inside = std::array::from_fn(|k| hemispherical_average(node(k), 512) as f32);
        [outside, inside]
    })
}

/// 2 ∫ F(μ) μ dμ by the midpoint rule on `n` intervals.
fn hemispherical_average(eta: f32, n: usize) -> f64 {
    let sum: f64 = (0..n).map(|k| (k as f64 + 0.5) / n as f64).map(|mu| fresnel_dielectric(mu as f32, eta) as f64 * mu).sum();
    2.0 * sum / n as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fresnel_average_is_the_integral() {
        for eta in [1.01f32, 1.1, 1.33, 1.5, 2.4, 10.0, 1.0 / 1.01, 1.0 / 1.1, 1.0 / 1.5, 1.0 / 2.4] {
            let integral = hemispherical_average(eta, 100_000);
            let table = fresnel_average(eta) as f64;
            assert!((table - integral).abs() < 5e-4, "η {eta}: table {table} vs {integral}");
        }
        // Glass from outside reflects about 9 % of uniform light, from inside about 60 %
        // (total internal reflection beyond 42°).
        assert!((0.08..0.1).contains(&fresnel_average(1.5)) && (0.55..0.65).contains(&fresnel_average(1.0 / 1.5)));
    }
}

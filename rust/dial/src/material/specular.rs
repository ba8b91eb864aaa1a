//! Delta lobes (κ = 1): the perfect mirror and perfect (Snell) refraction. They have no
//! density, so `eval`/`pdf` ignore them and only sampling can find them.
use glam::Vec3;

/// Mirror direction about the shading normal (+z), valid on either side.
#[inline]
pub fn mirror(wo: Vec3) -> Vec3 {
    Vec3::new(-wo.x, -wo.y, wo.z)
}

/// Refracts `wo` through an interface with unit normal `n` on `wo`'s side (`wo·n > 0`),
/// `eta` = η_far / η_near. Returns the transmitted direction (pointing away from the
/// interface on the far side), or `None` on total internal reflection.
pub fn refract(wo: Vec3, n: Vec3, eta: f32) -> Option<Vec3> {
    let cos_o = wo.dot(n);
    let sin2_t = (1.0 - cos_o * cos_o).max(0.0) / (eta * eta);
    if sin2_t.is_nan() || sin2_t >= 1.0 {
        return None;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    Some(-wo / eta + (cos_o / eta - cos_t) * n)
}

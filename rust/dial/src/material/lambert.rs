//! Lambertian lobes (κ = 0): diffuse reflection, and diffuse transmission (translucency),
//! which is the same cosine lobe on the far side. Both are sampled exactly, so a sample's
//! weight is the layer colour.
use glam::{Vec2, Vec3};
use std::f32::consts::FRAC_1_PI;

use crate::math::sampling::{cosine_hemisphere, cosine_hemisphere_pdf};

/// A cosine-distributed direction about +z; `None` on the measure-zero rim where the
/// pdf vanishes.
pub(super) fn sample(u: Vec2) -> Option<Vec3> {
    let wi = cosine_hemisphere(u);
    (wi.z > 0.0).then_some(wi)
}

/// BSDF per unit colour and pdf for a direction at `cos_i` from the lobe's axis.
pub(super) fn eval_pdf(cos_i: f32) -> (f32, f32) {
    if cos_i > 0.0 {
        (FRAC_1_PI, cosine_hemisphere_pdf(cos_i))
    } else {
        (0.0, 0.0)
    }
}

//! What area lights (`area.rs`) and emissive triangles (`triangle.rs`) share in sampling by
//! solid angle: the rule that decides where it pays, and the bilinear warp by the receiver's
//! cosine at the map's four corners. Figures: docs/benchmarks.md, "Area lights and emissive
//! triangles sampled by solid angle".
use crate::math::sampling::{bilinear_pdf, sample_bilinear};
use glam::{Vec2, Vec3};

/// A light is sampled by area from points where its uniform-area samples' weights differ by at
/// most this factor over it (their relative variance is then at most about 0.04), and by solid
/// angle elsewhere: sampled so everywhere, roughness_spheres' `path` passes took 10–13 % longer
/// for 2 % less variance.
pub const AREA_SAMPLING_SPREAD: f32 = 2.0;

/// Whether a uniform-area sample's weight, cos_light · |cos_receiver| / d², varies by more
/// than `AREA_SAMPLING_SPREAD` over `points` of a light whose plane lies `height` from `p`
/// (on a surface of normal `n`, or zero for no receiver). NaN weights count as varying: the
/// solid-angle maps then refuse the point too.
pub fn area_weights_vary(p: Vec3, n: Vec3, height: f32, points: &[Vec3]) -> bool {
    let weight = |q: Vec3| {
        let to_light = q - p;
        let d2 = to_light.length_squared();
        let receiver = if n == Vec3::ZERO { 1.0 } else { (n.dot(to_light).abs() / d2.sqrt()).max(0.01) };
        height * receiver / (d2 * d2.sqrt())
    };
    let (lo, hi) = points.iter().map(|&q| weight(q)).fold((f32::INFINITY, 0.0f32), |(lo, hi), w| (lo.min(w), hi.max(w)));
    let even = hi <= AREA_SAMPLING_SPREAD * lo;
    !even
}

/// The receiver's |cos| towards a unit direction, as a warp weight: at least 0.01, so that no
/// direction of the light is left out.
pub fn cosine_weight(unit_direction: Vec3, n: Vec3) -> f32 {
    unit_direction.dot(n).abs().max(0.01)
}

/// `u` warped by the bilinear density of the corner `weights` (none: not warped), with that
/// density at the warped point.
pub fn warp(u: Vec2, weights: Option<[f32; 4]>) -> (Vec2, f32) {
    match weights {
        Some(w) => {
            let u = sample_bilinear(u, w);
            (u, bilinear_pdf(u, w))
        }
        None => (u, 1.0),
    }
}

/// Reference geometry for the two lights' tests, in f64.
#[cfg(test)]
pub mod exact {
    use glam::DVec3;

    /// Solid angle of the triangle with corners a, b, c seen from the origin (Van Oosterom and
    /// Strackee).
    pub fn triangle_solid_angle(a: DVec3, b: DVec3, c: DVec3) -> f64 {
        let (la, lb, lc) = (a.length(), b.length(), c.length());
        2.0 * a.dot(b.cross(c)).abs().atan2(la * lb * lc + a.dot(b) * lc + a.dot(c) * lb + b.dot(c) * la)
    }

    /// Lambert's ∫ |cos| dω over a polygon (corners seen from the origin) for a receiver of
    /// normal n with all of it above its horizon.
    pub fn polygon_cosine_integral(corners: &[DVec3], n: DVec3) -> f64 {
        let mut total = 0.0;
        for i in 0..corners.len() {
            let (a, b) = (corners[i], corners[(i + 1) % corners.len()]);
            let theta = (a.dot(b) / (a.length() * b.length())).clamp(-1.0, 1.0).acos();
            total += theta * n.dot(a.cross(b).normalize());
        }
        total.abs() / 2.0
    }
}

//! Frames, sampling warps and the per-sample random number streams.
pub mod frame;
pub mod rng;
pub mod sampling;

pub use frame::Frame;
pub use rng::{mix64, Sampler, Sampling};

use glam::Vec3;

/// Rec. 709 luminance, used wherever an RGB quantity needs one scalar (power, RR).
#[inline]
pub fn luminance(c: Vec3) -> f32 {
    0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z
}

/// Largest RGB component; Russian roulette on throughput uses it so no channel is starved.
#[inline]
pub fn max_component(c: Vec3) -> f32 {
    c.x.max(c.y).max(c.z)
}

/// Russian roulette on a path's throughput: survives with probability max(beta) (at most
/// 0.95, so no path is immortal) and is reweighted to stay unbiased; false when it ends.
pub fn roulette(beta: &mut Vec3, u: f32) -> bool {
    let survive = max_component(*beta).min(0.95);
    if u >= survive {
        return false;
    }
    *beta /= survive;
    true
}

/// Reflect `v` about the normal `n` (both pointing away from the surface).
#[inline]
pub fn reflect(v: Vec3, n: Vec3) -> Vec3 {
    2.0 * v.dot(n) * n - v
}

/// A corner value at barycentrics (b1, b2), as c0 + b1 (c1 - c0) + b2 (c2 - c0): a value the
/// three corners share comes out exactly, where the weighted sum c0 b0 + c1 b1 + c2 b2 moves
/// it by an ulp or so. An Object coordinate of exactly 1 on a face (a cube's side) is mapped
/// to a texture's edge, where Repeat turns an ulp above into the opposite row of texels.
pub fn interpolate_corners<T>(c0: T, c1: T, c2: T, b1: f32, b2: f32) -> T
where
    T: Copy + std::ops::Add<Output = T> + std::ops::Sub<Output = T> + std::ops::Mul<f32, Output = T>,
{
    c0 + (c1 - c0) * b1 + (c2 - c0) * b2
}

#[cfg(test)]
mod interpolation_tests {
    use super::interpolate_corners as interpolate;
    use glam::Vec4;

    #[test]
    fn a_value_all_three_corners_share_is_read_exactly() {
        let one = Vec4::new(1.0, -1.0, 0.3, 1.0);
        let (mut exact, mut weighted) = (0, 0);
        for i in 1..200 {
            let (b1, b2) = (i as f32 * 0.00371 % 1.0, i as f32 * 0.00733 % 1.0);
            let (b1, b2) = if b1 + b2 > 1.0 { (1.0 - b1, 1.0 - b2) } else { (b1, b2) };
            exact += (interpolate(one, one, one, b1, b2) == one) as u32;
            let b0 = 1.0 - b1 - b2;
            weighted += (one * b0 + one * b1 + one * b2 == one) as u32;
        }
        assert_eq!(exact, 199);
        assert!(weighted < 199, "the weighted sum rounds some of them: the test has power");
        assert_eq!(interpolate(0.0f32, 1.0, 0.0, 0.25, 0.5), 0.25);
    }
}

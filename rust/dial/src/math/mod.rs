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

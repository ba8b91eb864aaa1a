//! Per-sample random streams.
//!
//! Determinism: every stream is keyed by (scene seed, pass index, purpose, index within the
//! pass), never by thread, so a pass renders bit-identically whatever the thread count or
//! machine. The generator is PCG32 (`rand_pcg`), keyed through a 64-bit mix so neighbouring
//! keys give unrelated streams.
use rand_core::{RngCore, SeedableRng};
use rand_pcg::Pcg32;

/// What a stream is used for; keeps e.g. pixel 5's eye path apart from light path 5.
#[derive(Clone, Copy, Debug)]
#[repr(u64)]
pub enum Purpose {
    Pixel = 1,
    LightPath = 2,
    Photon = 3,
    Culling = 4,
}

pub struct Sampler {
    rng: Pcg32,
}

/// SplitMix64's finaliser: a bijective 64-bit mix.
#[inline]
fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58476d1ce4e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d049bb133111eb);
    z ^ (z >> 31)
}

impl Sampler {
    pub fn new(seed: u64, pass: u64, purpose: Purpose, index: u64) -> Sampler {
        let state = mix64(seed ^ mix64(pass.wrapping_add(0x9e3779b97f4a7c15)));
        let stream = mix64((purpose as u64) << 56 ^ index);
        let mut bytes = [0u8; 16];
        bytes[..8].copy_from_slice(&state.to_le_bytes());
        bytes[8..].copy_from_slice(&stream.to_le_bytes());
        Sampler { rng: Pcg32::from_seed(bytes) }
    }

    /// Uniform in [0, 1), never 1.
    #[inline]
    pub fn next_f32(&mut self) -> f32 {
        (self.rng.next_u32() >> 8) as f32 * (1.0 / 16_777_216.0)
    }

    #[inline]
    pub fn next_2d(&mut self) -> glam::Vec2 {
        glam::Vec2::new(self.next_f32(), self.next_f32())
    }
}

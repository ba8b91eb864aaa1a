//! Per-sample random streams.
//!
//! Determinism: every stream is keyed by (scene seed, pass index, purpose, index within the
//! pass), never by thread, so a pass renders bit-identically whatever the thread count or
//! machine. The generator is PCG32 (`rand_pcg`), keyed through a 64-bit mix so neighbouring
//! keys give unrelated streams.
use rand_core::{RngCore, SeedableRng};
use rand_pcg::Pcg32;

/// What a stream is used for; keeps e.g. pixel 5's eye path apart from light path 5. One
/// purpose per stream; the index within it (pixel, path, photon) must be below 2^40.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Purpose {
    /// A pixel's eye path (both integrators).
    Pixel,
    /// A VPL light path (index: the path).
    LightPath,
    /// A caustic photon (index: the photon).
    Photon,
    /// Stochastic VPL culling's acceptance draws (one stream per pass).
    Culling,
    /// Gathering's Russian roulette on visibility rays (index: the eye vertex's pixel).
    ShadowRoulette,
    /// Bias compensation's BSDF samples (index: the eye vertex's pixel).
    Compensation,
    /// The BSDF sample of direct light at an eye vertex (`ppgi::direct_mis`; index: its pixel).
    DirectBsdf,
}

impl Purpose {
    /// The stream key's purpose bits. The last two sit beside Culling's (bit 40 up), where
    /// they were first packed by hand, so that every stream, and every image, stays the same.
    fn key(self) -> u64 {
        match self {
            Purpose::Pixel => 1 << 56,
            Purpose::LightPath => 2 << 56,
            Purpose::Photon => 3 << 56,
            Purpose::Culling => 4 << 56,
            Purpose::ShadowRoulette => 4 << 56 | 1 << 40,
            Purpose::Compensation => 4 << 56 | 2 << 40,
            Purpose::DirectBsdf => 5 << 56,
        }
    }
}

/// Indices of one purpose's streams are below this (see `Purpose`).
pub const MAX_STREAM_INDEX: u64 = 1 << 40;

pub struct Sampler {
    rng: Pcg32,
}

/// SplitMix64's finaliser: a bijective 64-bit mix.
#[inline]
pub fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58476d1ce4e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d049bb133111eb);
    z ^ (z >> 31)
}

impl Sampler {
    pub fn new(seed: u64, pass: u64, purpose: Purpose, index: u64) -> Sampler {
        let state = mix64(seed ^ mix64(pass.wrapping_add(0x9e3779b97f4a7c15)));
        debug_assert!(index < MAX_STREAM_INDEX, "stream index {index} overlaps another purpose's streams");
        let stream = mix64(purpose.key() ^ index);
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

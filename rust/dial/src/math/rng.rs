//! Per-sample random streams.
//!
//! Determinism: every stream is keyed by (scene seed, pass index, purpose, index within the
//! pass), never by thread, so a pass renders bit-identically whatever the thread count or
//! machine. Two kinds:
//! - `Sampler::new`: PCG32 (`rand_pcg`), keyed through a 64-bit mix so neighbouring keys give
//!   unrelated streams; each pass's draws independent of every other pass's.
//! - `Sampler::stratified`: quasi-Monte Carlo. A stream (a pixel, the light paths) is one
//!   Owen-scrambled Sobol sequence whose n-th point its n-th sample draws (a pixel's pass n;
//!   light path i of pass p is sample p · paths + i), so that the samples of successive passes
//!   fill each pair of dimensions evenly rather than at random: a pixel's jitter, lens and
//!   light samples, the lights' positions over all passes. Each pass's estimate stays
//!   unbiased (every point of a scrambled sequence is uniform), while the error of their mean
//!   falls faster than 1/√n where the integrand is smooth (direct light from an area light, a
//!   lens, pixel edges). Seeds give independent scrambles, so the spread over seeds still
//!   measures the error; the passes of one render are no longer independent, so an estimate
//!   from its even and odd passes overstates its error (a conservative estimate).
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
    /// Which vertex of bias compensation's walk becomes a caustic bin (index: the eye vertex's
    /// pixel); apart from the walk's own stream, so that the walk is the same with bins or without.
    CompensationBin,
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
            Purpose::CompensationBin => 6 << 56,
        }
    }
}

/// How a render draws its samples (`RenderSettings::stratified`; module doc).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Sampling {
    /// Quasi-Monte Carlo: `Sampler::stratified`.
    #[default]
    Stratified,
    /// Independent pseudo-random passes: `Sampler::new`.
    Independent,
}

/// Indices of one purpose's streams are below this (see `Purpose`).
pub const MAX_STREAM_INDEX: u64 = 1 << 40;

pub struct Sampler {
    kind: Kind,
}

enum Kind {
    Random(Pcg32),
    Sobol(SobolStream),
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
        Sampler { kind: Kind::Random(Pcg32::from_seed(bytes)) }
    }

    /// The stream of `purpose` for `index` (a pixel) in pass `pass`: stratified, that stream's
    /// sample `pass`.
    pub fn for_pass(sampling: Sampling, seed: u64, pass: u64, purpose: Purpose, index: u64) -> Sampler {
        match sampling {
            Sampling::Stratified => Sampler::stratified(seed, purpose, index, pass),
            Sampling::Independent => Sampler::new(seed, pass, purpose, index),
        }
    }

    /// Path `index` of the `per_pass` paths (light paths, photons) of pass `pass`: stratified,
    /// sample pass · per_pass + index of the purpose's one stream, so that the paths of all
    /// passes together are one sequence.
    pub fn for_path(sampling: Sampling, seed: u64, pass: u64, purpose: Purpose, index: u32, per_pass: u32) -> Sampler {
        match sampling {
            Sampling::Stratified => Sampler::stratified(seed, purpose, 0, pass * per_pass as u64 + index as u64),
            Sampling::Independent => Sampler::new(seed, pass, purpose, index as u64),
        }
    }

    /// Sample `sample` of the quasi-Monte Carlo stream (seed, purpose, index) (module doc).
    pub fn stratified(seed: u64, purpose: Purpose, index: u64, sample: u64) -> Sampler {
        debug_assert!(index < MAX_STREAM_INDEX, "stream index {index} overlaps another purpose's streams");
        let key = mix64(mix64(seed ^ 0x5851f42d4c957f2d) ^ mix64(purpose.key() ^ index));
        Sampler { kind: Kind::Sobol(SobolStream::new(key, sample)) }
    }

    /// Uniform in [0, 1), never 1.
    #[inline]
    pub fn next_f32(&mut self) -> f32 {
        match &mut self.kind {
            Kind::Random(rng) => (rng.next_u32() >> 8) as f32 * (1.0 / 16_777_216.0),
            Kind::Sobol(stream) => stream.next_f32(),
        }
    }

    /// Uniform in [0, 1)²: two dimensions of one stratified set for a quasi-Monte Carlo stream.
    #[inline]
    pub fn next_2d(&mut self) -> glam::Vec2 {
        match &mut self.kind {
            Kind::Random(_) => glam::Vec2::new(self.next_f32(), self.next_f32()),
            Kind::Sobol(stream) => stream.next_2d(),
        }
    }

    /// Uniform in [0, 1)³: for a quasi-Monte Carlo stream the first three dimensions of one set,
    /// stratified together. A light sample draws its choice of light and its point on that
    /// light from one such triple, so that the samples which pick a light still cover it evenly
    /// (with the choice drawn apart, the subset of passes that picks a light is a random subset
    /// of the point set, and loses its stratification).
    #[inline]
    pub fn next_3d(&mut self) -> glam::Vec3 {
        match &mut self.kind {
            Kind::Random(_) => glam::Vec3::new(self.next_f32(), self.next_f32(), self.next_f32()),
            Kind::Sobol(stream) => stream.next_3d(),
        }
    }
}

/// Streams drawn by `Sampler::stratified`: one Owen-scrambled Sobol sequence per stream
/// (`sobol_burley`, Burley's hash-based scrambling, the sampler Cycles calls Sobol-Burley),
/// whose n-th point is the stream's n-th sample (a pixel's pass, a light path's index over all
/// passes). Its dimensions come in sets of four, each set the sequence's first four dimensions
/// under its own seed (Burley's padding): any number of them, each set stratified within itself
/// and independent of the others. The sequence has 2^16 points; later samples start a new,
/// independently scrambled run of 2^16.
struct SobolStream {
    key: u64,
    index: u32,
    run: u64,
    set: u32,
    values: [f32; 4],
    used: usize,
}

const SOBOL_RUN: u64 = 1 << 16;

impl SobolStream {
    fn new(key: u64, sample: u64) -> SobolStream {
        let mut stream =
            SobolStream { key, index: (sample % SOBOL_RUN) as u32, run: sample / SOBOL_RUN, set: 0, values: [0.0; 4], used: 4 };
        stream.refill();
        stream
    }

    fn refill(&mut self) {
        let seed = mix64(self.key ^ mix64((self.set as u64) | self.run << 32));
        self.values = sobol_burley::sample_4d(self.index, 0, (seed >> 32) as u32);
        self.set += 1;
        self.used = 0;
    }

    #[inline]
    fn next_f32(&mut self) -> f32 {
        if self.used == 4 {
            self.refill();
        }
        self.used += 1;
        self.values[self.used - 1]
    }

    /// Two dimensions of one set, so that the pair is stratified in 2D.
    #[inline]
    fn next_2d(&mut self) -> glam::Vec2 {
        if self.used % 2 == 1 {
            self.used += 1;
        }
        if self.used == 4 {
            self.refill();
        }
        self.used += 2;
        glam::Vec2::new(self.values[self.used - 2], self.values[self.used - 1])
    }

    /// The first three dimensions of a fresh set (of the current one if none is drawn yet).
    #[inline]
    fn next_3d(&mut self) -> glam::Vec3 {
        if self.used != 0 {
            self.refill();
        }
        self.used = 3;
        glam::Vec3::new(self.values[0], self.values[1], self.values[2])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_stratified_streams_first_sixteen_samples_fill_a_four_by_four_grid_in_each_pair() {
        for index in [0u64, 7, 1 << 30] {
            // Pairs (0, 1) and (2, 3) of the first set, and a pair of a later set.
            for skip in [0usize, 1, 3] {
                let mut cells = [0u32; 16];
                for pass in 0..16 {
                    let mut s = Sampler::stratified(42, Purpose::Pixel, index, pass);
                    for _ in 0..skip {
                        s.next_2d();
                    }
                    let p = s.next_2d();
                    assert!((0.0..1.0).contains(&p.x) && (0.0..1.0).contains(&p.y));
                    cells[(p.y * 4.0) as usize * 4 + (p.x * 4.0) as usize] += 1;
                }
                assert_eq!(cells, [1; 16], "stream {index}, pair {skip}");
            }
        }
    }

    #[test]
    fn streams_of_other_seeds_pixels_and_purposes_differ_and_independent_ones_are_pcgs() {
        let first = |seed, purpose, index| Sampler::stratified(seed, purpose, index, 3).next_f32();
        let a = first(1, Purpose::Pixel, 5);
        assert_ne!(a, first(2, Purpose::Pixel, 5));
        assert_ne!(a, first(1, Purpose::Pixel, 6));
        assert_ne!(a, first(1, Purpose::DirectBsdf, 5));
        assert_eq!(a, first(1, Purpose::Pixel, 5), "deterministic");
        let mut independent = Sampler::for_pass(Sampling::Independent, 1, 3, Purpose::Pixel, 5);
        let mut pcg = Sampler::new(1, 3, Purpose::Pixel, 5);
        assert_eq!(independent.next_f32(), pcg.next_f32());
        // Past 2^16 samples a stream starts a new, differently scrambled run.
        let run = |sample| Sampler::stratified(1, Purpose::LightPath, 0, sample).next_f32();
        assert_ne!(run(5), run(5 + SOBOL_RUN));
    }

    #[test]
    fn stratified_draws_are_uniform() {
        // Mean and second moment of 4096 samples x 8 dimensions: 1/2 and 1/3, within a few
        // standard errors of independent draws (a stratified estimate's are far smaller).
        let (mut sum, mut squares, mut n) = (0.0f64, 0.0f64, 0.0f64);
        for pass in 0..4096 {
            let mut s = Sampler::stratified(9, Purpose::Pixel, 3, pass);
            for _ in 0..8 {
                let x = s.next_f32() as f64;
                assert!((0.0..1.0).contains(&x));
                sum += x;
                squares += x * x;
                n += 1.0;
            }
        }
        assert!((sum / n - 0.5).abs() < 4.0 * (1.0f64 / 12.0 / n).sqrt(), "{}", sum / n);
        assert!((squares / n - 1.0 / 3.0).abs() < 4.0 * (4.0f64 / 45.0 / n).sqrt(), "{}", squares / n);
    }
}

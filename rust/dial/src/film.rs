//! The film: the image is the running average of the passes. Memory is constant whatever the
//! pass count: two sums (even and odd passes) per pixel, so that two independent half-images
//! are at hand, and one number, the sum of every pass's squared pixel values, from which the
//! noise estimate takes the spread of all the passes. Besides the combined image a film may
//! average named parts (an integrator's techniques, whose sum is the image) and each pixel's alpha.
use glam::Vec3;

/// One pass's estimates: the combined image and, when asked for, each part's share and each
/// pixel's alpha (coverage, with a transparent background). Top row first.
pub struct PassImage {
    pub combined: Vec<Vec3>,
    pub parts: Option<Vec<Vec<Vec3>>>,
    pub alpha: Option<Vec<f32>>,
}

impl PassImage {
    /// An image of `pixels` pixels with `parts` parts (0: the combined image only).
    pub fn new(pixels: usize, parts: usize) -> PassImage {
        PassImage { combined: vec![Vec3::ZERO; pixels], parts: (parts > 0).then(|| vec![vec![Vec3::ZERO; pixels]; parts]), alpha: None }
    }

    /// The same with an alpha per pixel (for a scene whose background is transparent).
    pub fn with_alpha(mut self, with_alpha: bool) -> PassImage {
        self.alpha = with_alpha.then(|| vec![1.0; self.combined.len()]);
        self
    }

    pub fn clear(&mut self) {
        self.combined.fill(Vec3::ZERO);
        if let Some(a) = &mut self.alpha {
            a.fill(1.0);
        }
        if let Some(parts) = &mut self.parts {
            parts.iter_mut().for_each(|b| b.fill(Vec3::ZERO));
        }
    }

    /// Adds `value` to the pixel, in the combined image and in part `part`.
    pub fn add(&mut self, pixel: usize, part: usize, value: Vec3) {
        self.combined[pixel] += value;
        if let Some(parts) = &mut self.parts {
            parts[part][pixel] += value;
        }
    }
}

pub struct Film {
    width: u32,
    height: u32,
    /// Sums of even (index 0) and odd (index 1) passes, RGB per pixel, top row first.
    sums: [Vec<Vec3>; 2],
    passes: [u32; 2],
    /// Σ over passes and pixels of |x|² (RGB), of the values as the sums took them.
    pass_squares: f64,
    /// Sums of each named part, only when they were asked for.
    parts: Option<Vec<Vec<Vec3>>>,
    /// Sum of each pixel's alpha (coverage) over the passes, only for a transparent background;
    /// without it every pixel is opaque.
    alpha: Option<Vec<f32>>,
    /// Samples the integrator returned non-finite, replaced by zero (should stay 0).
    pub rejected_samples: u64,
}

impl Film {
    pub fn new(width: u32, height: u32) -> Film {
        let n = width as usize * height as usize;
        Film {
            width,
            height,
            sums: [vec![Vec3::ZERO; n], vec![Vec3::ZERO; n]],
            passes: [0, 0],
            pass_squares: 0.0,
            parts: None,
            alpha: None,
            rejected_samples: 0,
        }
    }

    /// The same film, averaging each pixel's alpha too when `with_alpha` (a transparent background).
    pub fn with_alpha(mut self, with_alpha: bool) -> Film {
        self.alpha = with_alpha.then(|| vec![0.0; self.sums[0].len()]);
        self
    }

    /// The same film, averaging `parts` parts of each pass besides the combined image.
    pub fn with_parts(mut self, parts: usize) -> Film {
        let n = self.sums[0].len();
        self.parts = (parts > 0).then(|| vec![vec![Vec3::ZERO; n]; parts]);
        self
    }

    /// Adds a pass, its parts and its alpha (those this film keeps).
    pub fn add_pass_image(&mut self, out: &PassImage) {
        if let (Some(sums), Some(parts)) = (&mut self.parts, &out.parts) {
            for (sum, part) in sums.iter_mut().zip(parts) {
                for (s, &e) in sum.iter_mut().zip(part) {
                    if e.is_finite() {
                        *s += e.max(Vec3::ZERO);
                    }
                }
            }
        }
        if let (Some(sum), Some(alpha)) = (&mut self.alpha, &out.alpha) {
            for (s, &a) in sum.iter_mut().zip(alpha) {
                if a.is_finite() {
                    *s += a;
                }
            }
        }
        self.add_pass(&out.combined);
    }

    /// Pixel `i`'s average alpha, clamped to [0, 1] (a pass's estimate may fall outside).
    fn alpha_at(&self, i: usize, passes: f32) -> f32 {
        self.alpha.as_ref().map_or(1.0, |a| (a[i] / passes).clamp(0.0, 1.0))
    }

    /// The average of part `part`, RGBA like `rgba` (None when the film keeps no such part).
    pub fn part_rgba(&self, part: usize) -> Option<Vec<f32>> {
        let sums = self.parts.as_ref()?.get(part)?;
        let n = self.pass_count().max(1) as f32;
        Some(sums.iter().enumerate().flat_map(|(i, c)| [c.x / n, c.y / n, c.z / n, self.alpha_at(i, n)]).collect())
    }

    pub fn width(&self) -> u32 {
        self.width
    }

    pub fn height(&self) -> u32 {
        self.height
    }

    pub fn pass_count(&self) -> u32 {
        self.passes[0] + self.passes[1]
    }

    /// Adds one pass: one estimate per pixel. Non-finite or negative estimates become zero so
    /// that the image stays finite whatever the input.
    pub fn add_pass(&mut self, estimates: &[Vec3]) {
        assert_eq!(estimates.len(), self.sums[0].len(), "pass has the wrong pixel count");
        let half = (self.pass_count() % 2) as usize;
        let (mut rejected, mut squares) = (0, 0.0f64);
        for (sum, &e) in self.sums[half].iter_mut().zip(estimates) {
            if e.is_finite() {
                let e = e.max(Vec3::ZERO);
                *sum += e;
                squares += e.as_dvec3().length_squared();
            } else {
                rejected += 1;
            }
        }
        self.rejected_samples += rejected;
        self.pass_squares += squares;
        self.passes[half] += 1;
    }

    /// The average of all passes, RGBA float32 (alpha 1 unless the film keeps alpha), top row first.
    pub fn rgba(&self) -> Vec<f32> {
        let n = self.pass_count().max(1) as f32;
        let mut out = Vec::with_capacity(self.sums[0].len() * 4);
        for (i, (a, b)) in self.sums[0].iter().zip(&self.sums[1]).enumerate() {
            let c = (*a + *b) / n;
            out.extend_from_slice(&[c.x, c.y, c.z, self.alpha_at(i, n)]);
        }
        out
    }

    /// The average over even passes and over odd passes: two independent estimates of the
    /// image (None until each half has a pass).
    pub fn halves(&self) -> Option<[Vec<Vec3>; 2]> {
        if self.passes[0] == 0 || self.passes[1] == 0 {
            return None;
        }
        Some([0, 1].map(|h| self.sums[h].iter().map(|s| *s / self.passes[h] as f32).collect()))
    }

    /// An estimate of the image's remaining noise: its mean squared error relative to its mean
    /// square, Σ (x - truth)² / Σ x² over pixels and channels, from the spread of all the
    /// passes: for n independent passes, Σ_p var(mean_p) = Σ_p Σ_k (x_pk - mean_p)² / (n (n - 1)),
    /// and Σ_p Σ_k (x_pk - mean_p)² = Σ_k Σ_p x_pk² - n Σ_p mean_p², the first term a single
    /// running number (`pass_squares`). A global ratio rather than a per-pixel relMSE on
    /// purpose: per pixel, the truth in the denominator is unknown, and the pixel's own noisy
    /// value (or a filtered one) skewed the estimate by factors of 2 to 8 on the Cornell box.
    /// All n passes rather than two half-images: VPL error is correlated across the whole
    /// image, so two halves give it about one degree of freedom (below a third of the truth
    /// 43 % of the time for a Gaussian error), n passes give n - 1. It measures noise only: a
    /// biased method's bias does not show, nor a tail no pass has sampled yet. None before two
    /// passes.
    pub fn noise_estimate(&self) -> Option<f64> {
        let n = self.pass_count() as f64;
        if n < 2.0 {
            return None;
        }
        let signal: f64 = self.sums[0].iter().zip(&self.sums[1]).map(|(a, b)| ((*a + *b).as_dvec3() / n).length_squared()).sum();
        if signal <= 0.0 {
            return Some(0.0);
        }
        let spread = (self.pass_squares - n * signal).max(0.0);
        Some(spread / (n * (n - 1.0)) / signal)
    }

    pub fn mean(&self) -> Vec<Vec3> {
        let n = self.pass_count().max(1) as f32;
        self.sums[0].iter().zip(&self.sums[1]).map(|(a, b)| (*a + *b) / n).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_image_is_the_average_of_the_passes() {
        let mut f = Film::new(2, 1);
        f.add_pass(&[Vec3::splat(1.0), Vec3::splat(2.0)]);
        f.add_pass(&[Vec3::splat(3.0), Vec3::splat(4.0)]);
        f.add_pass(&[Vec3::splat(5.0), Vec3::new(f32::NAN, 0.0, 0.0)]);
        assert_eq!(f.pass_count(), 3);
        let img = f.rgba();
        assert_eq!(&img[0..4], &[3.0, 3.0, 3.0, 1.0]);
        assert_eq!(img[4], 2.0, "the NaN sample counts as zero");
        assert_eq!(f.rejected_samples, 1);
        let [even, odd] = f.halves().unwrap();
        assert_eq!(even[0], Vec3::splat(3.0));
        assert_eq!(odd[0], Vec3::splat(3.0));
        assert_eq!(odd[1], Vec3::splat(4.0));
    }

    /// The estimate is the passes' sample variance summed over pixels, over n, relative to the
    /// image's mean square: worked out here in f64 from the kept passes.
    #[test]
    fn the_noise_estimate_is_the_spread_of_all_the_passes() {
        let mut s = crate::math::Sampler::new(1, 0, crate::math::rng::Purpose::Pixel, 0);
        let mut f = Film::new(3, 2);
        let mut passes = Vec::new();
        for _ in 0..7 {
            // A shared offset (noise correlated over the whole image, as VPL error is) and some of each pixel's own.
            let shared = s.next_f32();
            let pass: Vec<Vec3> =
                (0..6).map(|i| Vec3::new(1.0 + i as f32, 2.0, 0.5) * (0.5 + shared) + Vec3::splat(s.next_f32())).collect();
            f.add_pass(&pass);
            passes.push(pass);
        }
        let n = passes.len() as f64;
        let (mut spread, mut signal) = (0.0, 0.0);
        for p in 0..6 {
            let mean = passes.iter().map(|x| x[p].as_dvec3()).sum::<glam::DVec3>() / n;
            spread += passes.iter().map(|x| (x[p].as_dvec3() - mean).length_squared()).sum::<f64>() / (n - 1.0) / n;
            signal += mean.length_squared();
        }
        let estimate = f.noise_estimate().unwrap();
        assert!((estimate - spread / signal).abs() < 1e-5 * estimate, "{estimate} vs {}", spread / signal);
        assert_eq!(Film::new(1, 1).noise_estimate(), None);
    }

    #[test]
    fn memory_does_not_grow_with_passes() {
        let mut f = Film::new(8, 8);
        let cap = f.sums[0].capacity() + f.sums[1].capacity();
        for _ in 0..1000 {
            f.add_pass(&vec![Vec3::ONE; 64]);
        }
        assert_eq!(f.sums[0].capacity() + f.sums[1].capacity(), cap);
        assert!(f.mean().iter().all(|c| (*c - Vec3::ONE).length() < 1e-6));
    }
}

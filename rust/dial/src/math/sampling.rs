//! Sampling warps from the unit square, each with the pdf it realises.
use glam::{Vec2, Vec3};
use std::f32::consts::{FRAC_1_PI, PI};

/// Concentric map (Shirley-Chiu) of the unit square onto the unit disk.
#[inline(always)]
pub fn concentric_disk(u: Vec2) -> Vec2 {
    let (ox, oy) = (2.0 * u.x - 1.0, 2.0 * u.y - 1.0);
    // Shirley and Chiu's map: r = the larger |coordinate|, θ = π/4 × (the smaller / the larger)
    // measured from that axis. Branch-free, with sine and cosine by series on [−π/4, π/4], so
    // gathering's loop over a run's sphere-light targets vectorises (sinf/cosf are calls).
    let x_major = ox.abs() > oy.abs();
    let (r, other) = if x_major { (ox, oy) } else { (oy, ox) };
    let t = std::f32::consts::FRAC_PI_4 * (other / r);
    let (sin_t, cos_t) = sin_cos_quarter(t);
    // About the y axis the angle is π/2 − t: cos and sin swap.
    let (c, s) = if x_major { (cos_t, sin_t) } else { (sin_t, cos_t) };
    if r == 0.0 {
        Vec2::ZERO
    } else {
        Vec2::new(r * c, r * s)
    }
}

/// (sin t, cos t) for |t| ≤ π/4 by their Taylor series to t⁹ and t⁸ (the next terms are below
/// 3e-8 and 3e-9 there).
#[inline(always)]
fn sin_cos_quarter(t: f32) -> (f32, f32) {
    let t2 = t * t;
    let sin = t * (1.0 - t2 / 6.0 * (1.0 - t2 / 20.0 * (1.0 - t2 / 42.0 * (1.0 - t2 / 72.0))));
    let cos = 1.0 - t2 / 2.0 * (1.0 - t2 / 12.0 * (1.0 - t2 / 30.0 * (1.0 - t2 / 56.0)));
    (sin, cos)
}

/// Cosine-weighted direction about +z; pdf = cos θ / π.
pub fn cosine_hemisphere(u: Vec2) -> Vec3 {
    let d = concentric_disk(u);
    let z = (1.0 - d.length_squared()).max(0.0).sqrt();
    Vec3::new(d.x, d.y, z)
}

#[inline]
pub fn cosine_hemisphere_pdf(cos_theta: f32) -> f32 {
    cos_theta.max(0.0) * FRAC_1_PI
}

/// Uniform direction on the unit sphere; pdf = 1 / 4π.
pub fn uniform_sphere(u: Vec2) -> Vec3 {
    let z = 1.0 - 2.0 * u.x;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let phi = 2.0 * PI * u.y;
    Vec3::new(r * phi.cos(), r * phi.sin(), z)
}

/// Uniform direction in the cone of directions within `cos_max` of +z; pdf = 1 / (2π (1 - cos_max)).
pub fn uniform_cone(u: Vec2, cos_max: f32) -> Vec3 {
    let cos_theta = 1.0 - u.x * (1.0 - cos_max);
    let sin_theta = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
    let phi = 2.0 * PI * u.y;
    Vec3::new(sin_theta * phi.cos(), sin_theta * phi.sin(), cos_theta)
}

#[inline]
pub fn uniform_cone_pdf(cos_max: f32) -> f32 {
    1.0 / (2.0 * PI * (1.0 - cos_max))
}

/// Uniform barycentrics on a triangle (the square-root parametrisation).
pub fn uniform_triangle(u: Vec2) -> (f32, f32) {
    let su = u.x.sqrt();
    (1.0 - su, u.y * su)
}

/// Uniform point in a regular polygon with `blades` corners of circumradius 1, rotated by
/// `rotation` radians: pick a wedge, then a uniform point in that triangle.
pub fn regular_polygon(u: Vec2, blades: u32, rotation: f32) -> Vec2 {
    let n = blades as f32;
    let scaled = u.x * n;
    let wedge = scaled.floor().min(n - 1.0);
    let u0 = scaled - wedge;
    let a0 = rotation + 2.0 * PI * wedge / n;
    let a1 = a0 + 2.0 * PI / n;
    let (b1, b2) = uniform_triangle(Vec2::new(u0, u.y));
    let p1 = Vec2::new(a0.cos(), a0.sin());
    let p2 = Vec2::new(a1.cos(), a1.sin());
    p1 * b1 + p2 * b2
}

/// A point of [0, 1] with density proportional to the line from `a` at 0 to `b` at 1
/// (a, b ≥ 0, not both 0), by inverting its CDF (pbrt-v4's `SampleLinear`).
pub fn sample_linear(u: f32, a: f32, b: f32) -> f32 {
    if u == 0.0 && a == 0.0 {
        return 0.0;
    }
    let x = u * (a + b) / (a + (a * a + u * (b * b - a * a)).max(0.0).sqrt());
    x.min(1.0 - f32::EPSILON / 2.0)
}

/// A point of the unit square with density proportional to the bilinear interpolation of
/// `w` at its corners (0, 0), (1, 0), (0, 1), (1, 1) (pbrt-v4's `SampleBilinear`): v from the
/// marginal, then u given v.
pub fn sample_bilinear(u: Vec2, w: [f32; 4]) -> Vec2 {
    let y = sample_linear(u.y, w[0] + w[1], w[2] + w[3]);
    let x = sample_linear(u.x, w[0] + (w[2] - w[0]) * y, w[1] + (w[3] - w[1]) * y);
    Vec2::new(x, y)
}

/// The density of `sample_bilinear` at `p` (over the unit square's area).
pub fn bilinear_pdf(p: Vec2, w: [f32; 4]) -> f32 {
    let total = w[0] + w[1] + w[2] + w[3];
    if !(0.0..=1.0).contains(&p.x) || !(0.0..=1.0).contains(&p.y) {
        return 0.0;
    }
    if total == 0.0 {
        return 1.0;
    }
    let (x, y) = (p.x, p.y);
    4.0 * ((1.0 - x) * (1.0 - y) * w[0] + x * (1.0 - y) * w[1] + (1.0 - x) * y * w[2] + x * y * w[3]) / total
}

/// Power heuristic (β = 2) weight of technique `a` against `b`.
#[inline]
pub fn power_heuristic(pdf_a: f32, pdf_b: f32) -> f32 {
    let a2 = pdf_a * pdf_a;
    let b2 = pdf_b * pdf_b;
    if a2 + b2 == 0.0 || !a2.is_finite() {
        return if pdf_a > 0.0 { 1.0 } else { 0.0 };
    }
    a2 / (a2 + b2)
}

/// A discrete distribution over n items, sampled by binary search on the CDF (power PDFs).
#[derive(Clone, Debug, Default)]
pub struct Distribution1D {
    cdf: Vec<f32>,
    total: f64,
}

impl Distribution1D {
    /// `weights` must be finite and non-negative; all-zero gives an empty distribution.
    pub fn new(weights: &[f32]) -> Distribution1D {
        let total: f64 = weights.iter().map(|&w| w.max(0.0) as f64).sum();
        if total <= 0.0 {
            return Distribution1D { cdf: Vec::new(), total: 0.0 };
        }
        let mut acc = 0.0f64;
        let cdf = weights
            .iter()
            .map(|&w| {
                acc += w.max(0.0) as f64;
                (acc / total) as f32
            })
            .collect();
        Distribution1D { cdf, total }
    }

    pub fn is_empty(&self) -> bool {
        self.cdf.is_empty()
    }

    pub fn total(&self) -> f64 {
        self.total
    }

    /// Index with probability weight/total, and u rescaled to [0,1) within the chosen bucket.
    pub fn sample(&self, u: f32) -> (usize, f32, f32) {
        let i = self.cdf.partition_point(|&c| c <= u).min(self.cdf.len() - 1);
        let lo = if i == 0 { 0.0 } else { self.cdf[i - 1] };
        let p = self.cdf[i] - lo;
        let remapped = if p > 0.0 { ((u - lo) / p).clamp(0.0, 0.99999994) } else { 0.0 };
        (i, p, remapped)
    }

    pub fn pmf(&self, i: usize) -> f32 {
        let lo = if i == 0 { 0.0 } else { self.cdf[i - 1] };
        self.cdf[i] - lo
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Stratified samples of the bilinear density fall into an 8 × 8 grid of cells in
    /// proportion to the density's integral there (its value at the cell's centre times the
    /// cell's area, exact for a bilinear function), also with a zero corner.
    #[test]
    fn bilinear_samples_follow_their_pdf() {
        for w in [[1.0, 1.0, 1.0, 1.0], [0.01, 1.0, 0.5, 0.2], [0.0, 2.0, 3.0, 0.01]] {
            let (grid, cells) = (256usize, 8usize);
            let mut counts = vec![0usize; cells * cells];
            for i in 0..grid {
                for j in 0..grid {
                    let u = Vec2::new((i as f32 + 0.5) / grid as f32, (j as f32 + 0.5) / grid as f32);
                    let p = sample_bilinear(u, w);
                    assert!((0.0..1.0).contains(&p.x) && (0.0..1.0).contains(&p.y), "{p}");
                    counts[(p.y * cells as f32) as usize * cells + (p.x * cells as f32) as usize] += 1;
                }
            }
            for (k, &count) in counts.iter().enumerate() {
                let centre = Vec2::new(((k % cells) as f32 + 0.5) / cells as f32, ((k / cells) as f32 + 0.5) / cells as f32);
                let expected = bilinear_pdf(centre, w) / (cells * cells) as f32;
                let share = count as f32 / (grid * grid) as f32;
                // A stratified grid's count error is about a row of a cell's samples: < 1e-3.
                assert!((share - expected).abs() < 1e-3, "{w:?} cell {k}: {share} vs {expected}");
            }
        }
    }

    #[test]
    fn distribution_samples_in_proportion_to_weights() {
        let d = Distribution1D::new(&[1.0, 0.0, 3.0]);
        assert_eq!(d.sample(0.1).0, 0);
        assert_eq!(d.sample(0.3).0, 2);
        assert!((d.pmf(2) - 0.75).abs() < 1e-6);
        assert_eq!(d.pmf(1), 0.0);
        assert!(Distribution1D::new(&[0.0, 0.0]).is_empty());
    }

    #[test]
    fn the_concentric_disk_is_shirley_and_chius_map() {
        // Against the map written with sinf/cosf, over a grid of the square with its edges,
        // centre lines and corners: within 4e-7 of the unit disc's radius (the reference rounds
        // π/2 − t before its cosine, an error up to an ulp of π/2, 1.2e-7, in the angle; 2.05e-7
        // seen at a bound of 2e-7).
        let reference = |u: Vec2| {
            let o = 2.0 * u - Vec2::ONE;
            if o == Vec2::ZERO {
                return Vec2::ZERO;
            }
            let (r, theta) = if o.x.abs() > o.y.abs() {
                (o.x, std::f32::consts::FRAC_PI_4 * (o.y / o.x))
            } else {
                (o.y, std::f32::consts::FRAC_PI_2 - std::f32::consts::FRAC_PI_4 * (o.x / o.y))
            };
            r * Vec2::new(theta.cos(), theta.sin())
        };
        let n = 400;
        for i in 0..=n {
            for j in 0..=n {
                let u = Vec2::new(i as f32 / n as f32, j as f32 / n as f32);
                let (got, expected) = (concentric_disk(u), reference(u));
                assert!((got - expected).length() <= 4e-7, "{u}: {got} vs {expected}");
                assert!(got.length() <= 1.0 + 4e-7, "{u}: {got} outside the disc");
            }
        }
        assert_eq!(concentric_disk(Vec2::splat(0.5)), Vec2::ZERO);
    }

    #[test]
    fn polygon_samples_stay_inside_the_circumcircle() {
        let mut s = crate::math::Sampler::new(1, 0, crate::math::rng::Purpose::Pixel, 0);
        for _ in 0..1000 {
            let p = regular_polygon(s.next_2d(), 6, 0.3);
            assert!(p.length() <= 1.0 + 1e-5);
        }
    }
}

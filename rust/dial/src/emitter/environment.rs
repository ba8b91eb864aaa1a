//! The world as an equirectangular environment map (Blender's Environment Texture on the
//! Background), importance-sampled by a solid-angle-weighted 2D distribution over its texels
//! (as pbrt's `ImageInfiniteLight`): a row by its weight, a texel in the row by its weight,
//! then a direction uniform over the texel's solid angle. A texel's weight is the largest
//! luminance of the texels its lookups blend (itself and its neighbours), times its solid
//! angle, so that no direction the lookup makes bright has pdf 0: light paths leaving the
//! environment (VPLs, photons) have no other way to find it.
//!
//! Directions map to the image as Cycles' `direction_to_equirectangular` does, in the map's
//! space (`to_map`: the inverse of the Mapping node's rotation): u = (atan2(y, x) − π) / −2π,
//! v = 0.5 + asin(z) / π (v = 0 is the image's bottom row, straight down).
use crate::math::sampling::Distribution1D;
use crate::texture::{Extension, Image, Interpolation};
use glam::{Mat3, Vec2, Vec3};
use std::f32::consts::PI;

/// An environment map as the scene describes it.
#[derive(Clone, Debug)]
pub struct EnvironmentDesc {
    pub image: Image,
    /// Colour × Strength the texels are multiplied by.
    pub strength: Vec3,
    /// World direction → the image's frame (the inverse of the Mapping rotation).
    pub to_map: Mat3,
    pub interpolation: Interpolation,
}

#[derive(Clone, Debug)]
pub struct EnvironmentLight {
    desc: EnvironmentDesc,
    from_map: Mat3,
    rows: Distribution1D,
    columns: Vec<Distribution1D>,
    /// Solid-angle mean of the radiance, W/(m² sr).
    mean: Vec3,
}

impl EnvironmentLight {
    /// None for a map that is black everywhere.
    pub fn new(desc: EnvironmentDesc) -> Option<EnvironmentLight> {
        let (w, h) = (desc.image.width() as usize, desc.image.height() as usize);
        let luminance: Vec<f32> = (0..w * h)
            .map(|k| crate::math::luminance(desc.image.texel((k % w) as u32, (k / w) as u32).truncate() * desc.strength).max(0.0))
            .collect();
        let reach = match desc.interpolation {
            Interpolation::Closest => 0,
            Interpolation::Linear => 1,
            Interpolation::Cubic => 2,
        };
        let mut mean = Vec3::ZERO;
        let mut columns = Vec::with_capacity(h);
        let mut row_weights = Vec::with_capacity(h);
        for j in 0..h {
            let solid_angle = texel_solid_angle(j, w, h);
            let weights: Vec<f32> = (0..w).map(|i| neighbourhood_max(&luminance, w, h, i, j, reach) * solid_angle).collect();
            row_weights.push(weights.iter().sum::<f32>());
            columns.push(Distribution1D::new(&weights));
            for i in 0..w {
                mean += desc.image.texel(i as u32, j as u32).truncate() * solid_angle;
            }
        }
        let rows = Distribution1D::new(&row_weights);
        if rows.is_empty() {
            return None;
        }
        let mean = mean * desc.strength / (4.0 * PI);
        Some(EnvironmentLight { from_map: desc.to_map.transpose(), desc, rows, columns, mean })
    }

    pub fn mean_radiance(&self) -> Vec3 {
        self.mean
    }

    /// Radiance arriving from unit world direction `dir`.
    pub fn le(&self, dir: Vec3) -> Vec3 {
        let uv = equirectangular(self.desc.to_map * dir);
        let texel = self.desc.image.lookup(uv, Vec2::ZERO, Vec2::ZERO, self.desc.interpolation, Extension::Repeat);
        (texel.truncate() * self.desc.strength).max(Vec3::ZERO)
    }

    /// A direction by the map's distribution: (unit world direction, solid-angle pdf).
    pub fn sample(&self, u: Vec2) -> Option<(Vec3, f32)> {
        let (j, row_pmf, u_row) = self.rows.sample(u.y);
        let columns = &self.columns[j];
        if columns.is_empty() {
            return None;
        }
        let (i, column_pmf, u_column) = columns.sample(u.x);
        let (w, h) = (self.desc.image.width() as usize, self.desc.image.height() as usize);
        // Uniform over the texel's solid angle: uniform in longitude and in z.
        let (z0, z1) = (row_z(j, h), row_z(j + 1, h));
        let z = z0 + (z1 - z0) * u_row;
        let dir = self.from_map * equirectangular_direction((i as f32 + u_column) / w as f32, z);
        let pdf = row_pmf * column_pmf / texel_solid_angle(j, w, h);
        (pdf > 0.0 && pdf.is_finite()).then_some((dir.normalize(), pdf))
    }

    /// The solid-angle pdf `sample` has for unit world direction `dir`.
    pub fn pdf(&self, dir: Vec3) -> f32 {
        let uv = equirectangular(self.desc.to_map * dir);
        let (w, h) = (self.desc.image.width() as usize, self.desc.image.height() as usize);
        let i = ((uv.x.rem_euclid(1.0) * w as f32) as usize).min(w - 1);
        let j = ((uv.y.clamp(0.0, 1.0) * h as f32) as usize).min(h - 1);
        let columns = &self.columns[j];
        if columns.is_empty() {
            return 0.0;
        }
        self.rows.pmf(j) * columns.pmf(i) / texel_solid_angle(j, w, h)
    }
}

/// (u, v) of a unit direction in the map's frame (Cycles' `direction_to_equirectangular`).
pub fn equirectangular(d: Vec3) -> Vec2 {
    let u = (d.y.atan2(d.x) - PI) / (-2.0 * PI);
    let v = 0.5 + d.z.clamp(-1.0, 1.0).asin() / PI;
    Vec2::new(u, v)
}

/// The unit direction (map frame) at map coordinate `u` and height `z`: `equirectangular`'s
/// inverse, with v given as z = sin(π (v − 1/2)).
pub(crate) fn equirectangular_direction(u: f32, z: f32) -> Vec3 {
    let phi = PI - 2.0 * PI * u;
    let r = (1.0 - z * z).max(0.0).sqrt();
    Vec3::new(r * phi.cos(), r * phi.sin(), z)
}

/// z of the boundary below texel row `j` (row 0 at the bottom, z = −1).
pub(crate) fn row_z(j: usize, h: usize) -> f32 {
    (PI * (j as f32 / h as f32 - 0.5)).sin()
}

/// Solid angle of a texel of row `j` in a w × h map.
pub(crate) fn texel_solid_angle(j: usize, w: usize, h: usize) -> f32 {
    2.0 * PI / w as f32 * (row_z(j + 1, h) - row_z(j, h))
}

/// The largest value within `reach` texels of (i, j), wrapping in u and clamped in v.
fn neighbourhood_max(values: &[f32], w: usize, h: usize, i: usize, j: usize, reach: isize) -> f32 {
    let mut best = 0.0f32;
    for dj in -reach..=reach {
        let jj = (j as isize + dj).clamp(0, h as isize - 1) as usize;
        for di in -reach..=reach {
            let ii = (i as isize + di).rem_euclid(w as isize) as usize;
            best = best.max(values[jj * w + ii]);
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{rng::Purpose, Sampler};
    use crate::texture::Texels;
    use glam::Vec4;

    fn light(texels: Vec<Vec4>, w: u32, h: u32, to_map: Mat3) -> EnvironmentLight {
        let image = Image::new(w, h, Texels::Float(texels)).unwrap();
        EnvironmentLight::new(EnvironmentDesc { image, strength: Vec3::ONE, to_map, interpolation: Interpolation::Closest }).unwrap()
    }

    fn random_map(w: u32, h: u32) -> Vec<Vec4> {
        let mut s = Sampler::new(3, 0, Purpose::Pixel, 0);
        (0..w * h).map(|_| Vec4::new(s.next_f32() * 4.0, s.next_f32(), s.next_f32() * 2.0, 1.0)).collect()
    }

    #[test]
    fn the_sampled_pdf_is_the_pdf_of_the_direction_and_it_integrates_to_one() {
        let rotation = Mat3::from_rotation_z(0.7) * Mat3::from_rotation_x(0.3);
        let env = light(random_map(16, 8), 16, 8, rotation);
        let mut s = Sampler::new(5, 0, Purpose::Pixel, 1);
        let n = 200_000;
        let (mut inverse_sum, mut radiance_sum) = (0.0f64, Vec3::ZERO.as_dvec3());
        for _ in 0..n {
            let (dir, pdf) = env.sample(s.next_2d()).unwrap();
            assert!((env.pdf(dir) - pdf).abs() <= 1e-3 * pdf, "pdf {pdf} vs {}", env.pdf(dir));
            inverse_sum += 1.0 / pdf as f64;
            radiance_sum += (env.le(dir) / pdf).as_dvec3();
        }
        // E[1/pdf] = 4π (the sphere's solid angle); E[L/pdf] = ∫ L dω = 4π × mean.
        let sphere = inverse_sum / n as f64;
        assert!((sphere / (4.0 * std::f64::consts::PI) - 1.0).abs() < 0.01, "{sphere}");
        let integral = radiance_sum / n as f64 / (4.0 * std::f64::consts::PI);
        let mean = env.mean_radiance().as_dvec3();
        assert!(((integral - mean) / mean).abs().max_element() < 0.01, "{integral} vs {mean}");
    }

    #[test]
    fn directions_map_to_the_image_as_cycles_maps_them() {
        // u = 0.5 at +x, 0.25 at +y, 0.75 at −y; v = 1 straight up, 0.5 on the horizon.
        let at = |d: Vec3| equirectangular(d.normalize());
        assert!((at(Vec3::X) - Vec2::new(0.5, 0.5)).length() < 1e-6);
        assert!((at(Vec3::Y) - Vec2::new(0.25, 0.5)).length() < 1e-6);
        assert!((at(-Vec3::Y) - Vec2::new(0.75, 0.5)).length() < 1e-6);
        assert!((at(Vec3::Z).y - 1.0).abs() < 1e-6 && (at(-Vec3::Z).y).abs() < 1e-6);
    }

    #[test]
    fn a_black_map_is_no_light_and_a_single_bright_texel_is_found_by_sampling() {
        let image = Image::new(4, 2, Texels::Float(vec![Vec4::ZERO; 8])).unwrap();
        let black = EnvironmentDesc { image, strength: Vec3::ONE, to_map: Mat3::IDENTITY, interpolation: Interpolation::Linear };
        assert!(EnvironmentLight::new(black).is_none());
        let mut texels = vec![Vec4::ZERO; 8];
        texels[6] = Vec4::new(10.0, 10.0, 10.0, 1.0); // top row, third texel: u in [0.5, 0.75)
        let env = light(texels, 4, 2, Mat3::IDENTITY);
        let mut s = Sampler::new(9, 0, Purpose::Pixel, 2);
        for _ in 0..100 {
            let (dir, _) = env.sample(s.next_2d()).unwrap();
            let uv = equirectangular(dir);
            assert!(uv.y >= 0.5 && (0.5..0.75).contains(&uv.x), "{uv}");
        }
    }
}

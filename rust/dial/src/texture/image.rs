//! An image texture: texels as Blender holds them, a mip-map pyramid, and filtered lookups
//! with Blender's interpolation (Closest, Linear, Cubic) and extension (Repeat, Extend, Clip,
//! Mirror) modes.
//!
//! Texel space: row 0 is the image's bottom row (Blender's `Image.pixels` order), so texture
//! coordinate (u, v) = (0, 0) is the bottom-left corner and texel (i, j)'s centre is at
//! ((i + ½)/w, (j + ½)/h). Values are linear RGBA: 8-bit images in sRGB are decoded by a
//! table at lookup, so they keep one byte per channel in memory.
//!
//! Filtering: a lookup takes the footprint of the shading point in texture space (the uv
//! derivatives per pixel step, from the eye path's ray differentials) and reads the mip level
//! whose texels are that size, blending two levels (trilinear). A zero footprint reads level 0,
//! as Cycles (which has no mip-maps) always does; then the passes' pixel jitter averages the
//! texels under a pixel.
use glam::{Vec2, Vec4};
use std::sync::OnceLock;

/// How texels between their centres are read (Blender's Interpolation).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interpolation {
    Closest,
    Linear,
    /// The cubic B-spline Cycles uses (smooth; it does not pass through the texels).
    Cubic,
}

/// What lies outside [0, 1]² (Blender's Extension).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Extension {
    Repeat,
    /// The edge texels continue outwards.
    Extend,
    /// Transparent black outside.
    Clip,
    /// Repeated, every other copy mirrored.
    Mirror,
}

/// Texels of one level, bottom row first.
#[derive(Clone, Debug)]
pub enum Texels {
    /// 8-bit sRGB-encoded colour, alpha linear (Blender's byte images in sRGB).
    Srgb8(Vec<[u8; 4]>),
    /// 8-bit values read as they are (Non-Color data in a byte image).
    Linear8(Vec<[u8; 4]>),
    /// Linear float (float and HDR images, and colour spaces converted by the add-on).
    Float(Vec<Vec4>),
}

impl Texels {
    fn len(&self) -> usize {
        match self {
            Texels::Srgb8(t) | Texels::Linear8(t) => t.len(),
            Texels::Float(t) => t.len(),
        }
    }

    fn get(&self, index: usize) -> Vec4 {
        match self {
            Texels::Srgb8(t) => {
                let [r, g, b, a] = t[index];
                let lut = srgb_table();
                Vec4::new(lut[r as usize], lut[g as usize], lut[b as usize], a as f32 / 255.0)
            }
            Texels::Linear8(t) => Vec4::from_array(t[index].map(|c| c as f32 / 255.0)),
            Texels::Float(t) => t[index],
        }
    }

    fn bytes(&self) -> usize {
        match self {
            Texels::Srgb8(t) | Texels::Linear8(t) => 4 * t.len(),
            Texels::Float(t) => 16 * t.len(),
        }
    }
}

#[derive(Clone, Debug)]
struct Level {
    width: u32,
    height: u32,
    texels: Texels,
}

impl Level {
    fn texel(&self, x: u32, y: u32) -> Vec4 {
        self.texels.get(y as usize * self.width as usize + x as usize)
    }

    /// The next level: 2×2 boxes averaged in linear space (an odd edge's last texel is
    /// averaged with its neighbour's copy, so every texel of this level is covered).
    fn half(&self) -> Level {
        let (width, height) = ((self.width / 2).max(1), (self.height / 2).max(1));
        let mut linear = Vec::with_capacity((width * height) as usize);
        for y in 0..height {
            for x in 0..width {
                let (x0, y0) = ((2 * x).min(self.width - 1), (2 * y).min(self.height - 1));
                let (x1, y1) = ((2 * x + 1).min(self.width - 1), (2 * y + 1).min(self.height - 1));
                let sum = self.texel(x0, y0) + self.texel(x1, y0) + self.texel(x0, y1) + self.texel(x1, y1);
                linear.push(sum * 0.25);
            }
        }
        let texels = match self.texels {
            Texels::Srgb8(_) => Texels::Srgb8(linear.iter().map(|&c| encode_srgb8(c)).collect()),
            Texels::Linear8(_) => Texels::Linear8(linear.iter().map(|&c| quantize8(c)).collect()),
            Texels::Float(_) => Texels::Float(linear),
        };
        Level { width, height, texels }
    }
}

/// An image and its mip-map pyramid (level 0 as given, each next half the size, down to 1×1).
#[derive(Clone, Debug)]
pub struct Image {
    levels: Vec<Level>,
}

impl Image {
    /// `texels` holds width × height texels, bottom row first. None if the sizes disagree or
    /// the image is empty. Non-finite float texels are read as 0 (a broken HDR must not put
    /// NaN into the image).
    pub fn new(width: u32, height: u32, texels: Texels) -> Option<Image> {
        if width == 0 || height == 0 || texels.len() != width as usize * height as usize {
            return None;
        }
        let texels = match texels {
            Texels::Float(t) => Texels::Float(t.into_iter().map(|c| if c.is_finite() { c } else { Vec4::ZERO }).collect()),
            other => other,
        };
        let mut levels = vec![Level { width, height, texels }];
        while levels.last().is_some_and(|l| l.width > 1 || l.height > 1) {
            let next = levels.last().unwrap().half();
            levels.push(next);
        }
        Some(Image { levels })
    }

    pub fn width(&self) -> u32 {
        self.levels[0].width
    }

    pub fn height(&self) -> u32 {
        self.levels[0].height
    }

    /// Texel (x, y) of level 0, linear (x < width, y < height; row 0 at the bottom).
    pub fn texel(&self, x: u32, y: u32) -> Vec4 {
        self.levels[0].texel(x, y)
    }

    /// Memory the texels of every level hold, bytes.
    pub fn bytes(&self) -> usize {
        self.levels.iter().map(|l| l.texels.bytes()).sum()
    }

    /// The filtered value at `uv` for a footprint `duv_dx`, `duv_dy` (uv change per pixel step).
    pub fn lookup(&self, uv: Vec2, duv_dx: Vec2, duv_dy: Vec2, interpolation: Interpolation, extension: Extension) -> Vec4 {
        if !uv.is_finite() {
            return Vec4::ZERO;
        }
        let inside = (0.0..=1.0).contains(&uv.x) && (0.0..=1.0).contains(&uv.y);
        if extension == Extension::Clip && !inside {
            return Vec4::ZERO;
        }
        let level = self.level_of(duv_dx, duv_dy);
        let (lower, t) = (level.floor() as usize, level.fract());
        let read = |l: usize| self.read(&self.levels[l.min(self.levels.len() - 1)], uv, interpolation, extension);
        if t <= 0.0 || lower + 1 >= self.levels.len() {
            read(lower)
        } else {
            read(lower) * (1.0 - t) + read(lower + 1) * t
        }
    }

    /// The (fractional) mip level whose texel spans the footprint's longer axis; 0 for a
    /// footprint under a texel or a non-finite one.
    fn level_of(&self, duv_dx: Vec2, duv_dy: Vec2) -> f32 {
        let size = Vec2::new(self.width() as f32, self.height() as f32);
        let span = (duv_dx * size).length().max((duv_dy * size).length());
        if span.is_nan() || span <= 1.0 || span.is_infinite() {
            return 0.0;
        }
        span.log2().min((self.levels.len() - 1) as f32)
    }

    fn read(&self, level: &Level, uv: Vec2, interpolation: Interpolation, extension: Extension) -> Vec4 {
        // Beyond ±2^30 texels a float has no fractional digits left; the clamp keeps the
        // integer texel indices from overflowing.
        let x = (uv.x * level.width as f32 - 0.5).clamp(-LARGEST_TEXEL, LARGEST_TEXEL);
        let y = (uv.y * level.height as f32 - 0.5).clamp(-LARGEST_TEXEL, LARGEST_TEXEL);
        let at = |i: i64, j: i64| match (wrap(i, level.width, extension), wrap(j, level.height, extension)) {
            (Some(i), Some(j)) => level.texel(i, j),
            _ => Vec4::ZERO,
        };
        match interpolation {
            Interpolation::Closest => at((x + 0.5).floor() as i64, (y + 0.5).floor() as i64),
            Interpolation::Linear => filtered(x, y, linear_weights, 0, 2, at),
            Interpolation::Cubic => filtered(x, y, bspline_weights, -1, 4, at),
        }
    }
}

const LARGEST_TEXEL: f32 = (1u32 << 30) as f32;

/// Σ w(x) w(y) texel over a `taps`² neighbourhood starting `first` texels before floor(x, y).
fn filtered<const N: usize>(x: f32, y: f32, weights: fn(f32) -> [f32; N], first: i64, taps: usize, at: impl Fn(i64, i64) -> Vec4) -> Vec4 {
    debug_assert_eq!(taps, N);
    let (x0, y0) = (x.floor(), y.floor());
    let (wx, wy) = (weights(x - x0), weights(y - y0));
    let (i0, j0) = (x0 as i64 + first, y0 as i64 + first);
    let mut sum = Vec4::ZERO;
    for (dj, wy) in wy.iter().enumerate() {
        for (di, wx) in wx.iter().enumerate() {
            sum += at(i0 + di as i64, j0 + dj as i64) * (wx * wy);
        }
    }
    sum
}

fn linear_weights(t: f32) -> [f32; 2] {
    [1.0 - t, t]
}

/// Uniform cubic B-spline weights of the four texels around t ∈ [0, 1) (they sum to 1).
fn bspline_weights(t: f32) -> [f32; 4] {
    let (t2, t3) = (t * t, t * t * t);
    [(1.0 - t) * (1.0 - t) * (1.0 - t) / 6.0, (3.0 * t3 - 6.0 * t2 + 4.0) / 6.0, (-3.0 * t3 + 3.0 * t2 + 3.0 * t + 1.0) / 6.0, t3 / 6.0]
}

/// The texel index `i` reads along an axis of `n` texels; None where Clip leaves nothing.
fn wrap(i: i64, n: u32, extension: Extension) -> Option<u32> {
    let n = n as i64;
    let index = match extension {
        Extension::Repeat => i.rem_euclid(n),
        Extension::Extend => i.clamp(0, n - 1),
        Extension::Clip => {
            if !(0..n).contains(&i) {
                return None;
            }
            i
        }
        Extension::Mirror => {
            let period = i.rem_euclid(2 * n);
            if period < n {
                period
            } else {
                2 * n - 1 - period
            }
        }
    };
    Some(index as u32)
}

/// sRGB-encoded 8-bit value → linear, for all 256 codes.
fn srgb_table() -> &'static [f32; 256] {
    static TABLE: OnceLock<[f32; 256]> = OnceLock::new();
    TABLE.get_or_init(|| std::array::from_fn(|code| srgb_to_linear(code as f32 / 255.0)))
}

/// The sRGB transfer function's inverse (IEC 61966-2-1).
pub fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

pub fn linear_to_srgb(c: f32) -> f32 {
    if c <= 0.0031308 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

fn encode_srgb8(c: Vec4) -> [u8; 4] {
    let code = |v: f32| (linear_to_srgb(v.clamp(0.0, 1.0)) * 255.0).round() as u8;
    [code(c.x), code(c.y), code(c.z), (c.w.clamp(0.0, 1.0) * 255.0).round() as u8]
}

fn quantize8(c: Vec4) -> [u8; 4] {
    c.to_array().map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn float_image(width: u32, height: u32, f: impl Fn(u32, u32) -> Vec4) -> Image {
        let texels = (0..height).flat_map(|y| (0..width).map(move |x| (x, y))).map(|(x, y)| f(x, y)).collect();
        Image::new(width, height, Texels::Float(texels)).unwrap()
    }

    fn centre(image: &Image, x: u32, y: u32) -> Vec2 {
        Vec2::new((x as f32 + 0.5) / image.width() as f32, (y as f32 + 0.5) / image.height() as f32)
    }

    const MODES: [Interpolation; 2] = [Interpolation::Closest, Interpolation::Linear];

    #[test]
    fn texel_centres_read_their_texel_and_row_zero_is_the_bottom() {
        let image = float_image(5, 3, |x, y| Vec4::new(x as f32, y as f32, 0.5, 1.0));
        for mode in MODES {
            for (x, y) in [(0, 0), (4, 2), (2, 1)] {
                let v = image.lookup(centre(&image, x, y), Vec2::ZERO, Vec2::ZERO, mode, Extension::Repeat);
                assert!((v - Vec4::new(x as f32, y as f32, 0.5, 1.0)).abs().max_element() < 1e-5, "{mode:?} {x} {y}: {v}");
            }
        }
        let bottom_left = image.lookup(Vec2::new(0.01, 0.01), Vec2::ZERO, Vec2::ZERO, Interpolation::Closest, Extension::Repeat);
        assert_eq!(bottom_left.y, 0.0);
    }

    #[test]
    fn linear_interpolation_is_linear_between_centres() {
        let image = float_image(4, 1, |x, _| Vec4::splat(x as f32));
        let uv = Vec2::new((1.5 + 0.25) / 4.0, 0.5);
        let v = image.lookup(uv, Vec2::ZERO, Vec2::ZERO, Interpolation::Linear, Extension::Extend);
        assert!((v.x - 1.25).abs() < 1e-5, "{v}");
    }

    #[test]
    fn cubic_b_spline_keeps_constants_and_linear_ramps() {
        let constant = float_image(6, 6, |_, _| Vec4::splat(0.3));
        let ramp = float_image(8, 8, |x, _| Vec4::splat(x as f32));
        for k in 0..20 {
            let uv = Vec2::new(0.3 + 0.02 * k as f32, 0.41);
            let c = constant.lookup(uv, Vec2::ZERO, Vec2::ZERO, Interpolation::Cubic, Extension::Repeat);
            assert!((c.x - 0.3).abs() < 1e-5, "{c}");
            // A B-spline reproduces linear functions exactly away from the edges.
            let r = ramp.lookup(uv, Vec2::ZERO, Vec2::ZERO, Interpolation::Cubic, Extension::Extend);
            assert!((r.x - (uv.x * 8.0 - 0.5)).abs() < 1e-4, "{uv}: {r}");
        }
    }

    #[test]
    fn extensions_wrap_clamp_clip_and_mirror() {
        let image = float_image(4, 4, |x, y| Vec4::new(x as f32, y as f32, 0.0, 1.0));
        let read = |u: f32, extension| image.lookup(Vec2::new(u, 0.1), Vec2::ZERO, Vec2::ZERO, Interpolation::Closest, extension).x;
        assert_eq!(read(1.1, Extension::Repeat), 0.0);
        assert_eq!(read(-0.1, Extension::Repeat), 3.0);
        assert_eq!(read(1.6, Extension::Extend), 3.0);
        assert_eq!(read(-3.0, Extension::Extend), 0.0);
        assert_eq!(image.lookup(Vec2::new(1.1, 0.5), Vec2::ZERO, Vec2::ZERO, Interpolation::Linear, Extension::Clip), Vec4::ZERO);
        assert_eq!(read(1.1, Extension::Mirror), 3.0);
        assert_eq!(read(1.9, Extension::Mirror), 0.0);
        assert_eq!(read(2.1, Extension::Mirror), 0.0);
    }

    #[test]
    fn every_mip_level_keeps_the_mean_of_the_image() {
        // 7×5: odd sizes, whose last texels are shared with a neighbour's box.
        let image = float_image(7, 5, |x, y| Vec4::splat(((x * 3 + y * 5) % 4) as f32));
        let level_mean = |l: &Level| (0..l.texels.len()).map(|i| l.texels.get(i).x).sum::<f32>() / l.texels.len() as f32;
        let base = level_mean(&image.levels[0]);
        assert_eq!(image.levels.last().unwrap().texels.len(), 1);
        for level in &image.levels[1..] {
            // Shared edge texels weigh more than others: the mean moves by less than 15 %.
            assert!((level_mean(level) - base).abs() < 0.15 * base, "{} vs {base}", level_mean(level));
        }
        let even = float_image(8, 4, |x, y| Vec4::splat(((x * 3 + y * 5) % 4) as f32));
        let even_base = level_mean(&even.levels[0]);
        for level in &even.levels[1..] {
            assert!((level_mean(level) - even_base).abs() < 1e-5);
        }
    }

    #[test]
    fn a_footprint_of_the_whole_image_reads_its_mean() {
        let image = float_image(16, 16, |x, y| Vec4::splat(((x + y) % 2) as f32));
        let whole = Vec2::new(1.0, 0.0);
        let v = image.lookup(Vec2::new(0.37, 0.61), whole, Vec2::new(0.0, 1.0), Interpolation::Linear, Extension::Repeat);
        assert!((v.x - 0.5).abs() < 1e-5, "{v}");
        // Under a texel: the checker itself.
        let fine = Vec2::new(0.01, 0.0);
        let v = image.lookup(centre(&image, 3, 4), fine, Vec2::new(0.0, 0.01), Interpolation::Linear, Extension::Repeat);
        assert!((v.x - 1.0).abs() < 1e-5, "{v}");
    }

    #[test]
    fn srgb_bytes_decode_to_linear_and_survive_mip_mapping() {
        assert!((srgb_table()[255] - 1.0).abs() < 1e-6);
        assert!((srgb_table()[188] - 0.50289).abs() < 1e-4); // sRGB 188/255 ≈ linear 0.5
        assert_eq!(srgb_table()[0], 0.0);
        for code in 0..=255u8 {
            let linear = srgb_table()[code as usize];
            assert_eq!(encode_srgb8(Vec4::new(linear, linear, linear, 1.0))[0], code);
        }
        // A black/white checker averages to linear 0.5 (sRGB 188), not to sRGB 128.
        let texels = (0..16).map(|i| if (i + i / 4) % 2 == 0 { [255, 255, 255, 255] } else { [0, 0, 0, 255] }).collect();
        let image = Image::new(4, 4, Texels::Srgb8(texels)).unwrap();
        let v = image.lookup(Vec2::splat(0.5), Vec2::new(1.0, 0.0), Vec2::new(0.0, 1.0), Interpolation::Linear, Extension::Repeat);
        assert!((v.x - 0.5).abs() < 0.01, "{v}");
        assert_eq!(image.bytes(), 4 * (16 + 4 + 1));
    }

    #[test]
    fn broken_input_gives_none_or_finite_values() {
        assert!(Image::new(0, 4, Texels::Float(vec![])).is_none());
        assert!(Image::new(2, 2, Texels::Float(vec![Vec4::ONE; 3])).is_none());
        let image = Image::new(1, 1, Texels::Float(vec![Vec4::new(f32::NAN, f32::INFINITY, 1.0, 1.0)])).unwrap();
        for uv in [Vec2::splat(0.5), Vec2::splat(f32::NAN), Vec2::splat(1e30)] {
            for footprint in [Vec2::ZERO, Vec2::splat(f32::INFINITY), Vec2::splat(f32::NAN)] {
                let v = image.lookup(uv, footprint, footprint, Interpolation::Cubic, Extension::Repeat);
                assert!(v.is_finite(), "{uv} {footprint}: {v}");
            }
        }
    }
}

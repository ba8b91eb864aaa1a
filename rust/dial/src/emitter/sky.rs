//! Blender's Sky Texture (types Single Scattering, the Nishita model, and Multiple
//! Scattering, Blender 5's default; and the analytic Preetham, in `preetham.rs`) baked once per
//! render into an equirectangular map that the environment light then samples like any HDRI.
//!
//! Parameters are the node's, in its units: `sun_size` is the sun's angular diameter and
//! `sun_elevation`, `sun_rotation` are radians (any value: the sun's direction is
//! (cos e sin r, cos e cos r, sin e), rotation 0 towards +Y, turning towards +X); `altitude` is
//! metres; the densities and `sun_intensity` (which scales the sun disc only) are factors.
//! Out-of-range values (Blender's own limits) are refused. As in Cycles, a sun disc is drawn at
//! least `MIN_SUN_SIZE` across, and `sun_intensity` scales the disc, not the sky.
//!
//! How it is evaluated: the sky without the sun depends on the view's elevation and its
//! azimuth from the sun's, so it is integrated once on a table of those two angles
//! (`TABLE_SIZE`², elevation spaced as sign(l)·l²·π/2 to resolve the horizon) and read
//! bilinearly. The sun disc (limb-darkened, its colour blended from the disc's lowest to its
//! highest point) is averaged over the map's texels it touches, so its power is kept whatever
//! the map's resolution (a disc narrower than the sub-samples' spacing is put whole into the
//! texel holding its centre).
//!
//! Radiance is what Cycles gives for the same node: spectral radiance integrated against the
//! CIE 1931 colour-matching functions (W/(m² sr) in XYZ), then to linear Rec. 709.
//! The physical data follow the models Blender ships:
//! - Single scattering: Nishita et al. 1993 ("Display of the Earth taking into account
//!   atmospheric scattering") with Blender's atmosphere: Earth 6360 km, atmosphere 60 km,
//!   Rayleigh scale height 8 km and coefficient 1.13114877e-6 µm⁴ m⁻¹ / λ⁴, Mie scale height
//!   1.2 km, coefficient 2e-5 m⁻¹ (extinction 1.11×), g 0.76, ozone in a tent from 10 to 40 km,
//!   the sun a 5778 K black body seen in 6.78e-5 sr, 21 wavelengths 380–780 nm. Below the
//!   horizon the horizon's colour fades out as (1 + 2.5 z)³ (z the direction's height), as in
//!   Blender; the sun's transmittance has no ozone, as in Blender.
//! - Multiple scattering: Fernando García Liñán's model (2022, MIT licence, as in Blender's
//!   intern/sky): four wavelengths (630, 560, 490, 430 nm) with an analytic fit to XYZ, fitted
//!   molecular, ozone and aerosol profiles, Earth 6371 km, atmosphere 100 km, aerosol g 0.8, a
//!   ground of albedo 0.3 (second order) and a fit of higher orders.
//!   Its coefficient tables below are that model's data:
//!   Copyright (c) 2022 Fernando García Liñán, MIT licence (permission is granted free of charge
//!   to deal in the data without restriction, provided this notice is kept).
use super::environment::{equirectangular, equirectangular_direction, row_z, texel_solid_angle};
use crate::error::{DialError, Result};
use crate::texture::{Image, Texels};
use glam::{Vec3, Vec4};
use rayon::prelude::*;
use std::f32::consts::{FRAC_PI_2, PI, TAU};

/// A Sky Texture of one of the types Dial bakes.
#[derive(Clone, Debug, PartialEq)]
pub enum Sky {
    Physical(SkyDesc),
    Preetham(PreethamSky),
}

impl Sky {
    /// The sky as an equirectangular float RGBA map (see `SkyDesc::bake`).
    pub fn bake(&self) -> Result<Image> {
        match self {
            Sky::Physical(desc) => desc.bake(),
            Sky::Preetham(preetham) => preetham.bake(),
        }
    }
}

/// Which of Blender's physical sky models.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SkyModel {
    SingleScattering,
    MultipleScattering,
}

/// A Sky Texture node's settings (see the module's documentation for units).
#[derive(Clone, Debug, PartialEq)]
pub struct SkyDesc {
    pub model: SkyModel,
    pub sun_disc: bool,
    pub sun_size: f32,
    pub sun_intensity: f32,
    pub sun_elevation: f32,
    pub sun_rotation: f32,
    pub altitude: f32,
    pub air_density: f32,
    pub aerosol_density: f32,
    pub ozone_density: f32,
}

/// Nodes per side of the (elevation, azimuth from the sun) table.
const TABLE_SIZE: usize = 257;
/// The map's width without a visible sun, and the most with one (texels of 0.18°).
const BASE_WIDTH: u32 = 1024;
const MAX_WIDTH: u32 = 2048;
/// Sub-directions per side averaged in a texel the sun disc touches.
const SUN_SUPERSAMPLES: usize = 8;
/// The smallest sun Cycles draws (angular diameter, radians): a sun disc of size 0 is this one.
const MIN_SUN_SIZE: f32 = 0.0005;

impl SkyDesc {
    /// The sky as an equirectangular float RGBA map in the environment light's convention
    /// (row 0 at the bottom; see `environment::equirectangular`).
    pub fn bake(&self) -> Result<Image> {
        self.validate()?;
        let sky = Atmosphere::new(self);
        let sun_direction = self.sun_direction();
        let table = SkyTable::integrate(&sky, sun_direction.y.atan2(sun_direction.x));
        let sun = SunDisc::new(self, &sky);
        let width = self.map_width();
        let height = width / 2;
        bake_map(width, |i, j| {
            table.lookup(texel_direction(i as f32 + 0.5, j as f32 + 0.5, width, height))
                + sun.as_ref().map_or(Vec3::ZERO, |s| s.texel_average(i, j, width, height))
        })
    }

    fn validate(&self) -> Result<()> {
        let ranges = [
            ("sun_size", self.sun_size, 0.0, FRAC_PI_2),
            ("sun_intensity", self.sun_intensity, 0.0, 1000.0),
            ("altitude", self.altitude, 0.0, 100_000.0),
            ("air_density", self.air_density, 0.0, 1000.0),
            ("aerosol_density", self.aerosol_density, 0.0, 1000.0),
            ("ozone_density", self.ozone_density, 0.0, 1000.0),
            // Blender bounds the angles only by f32's range; any finite angle is a direction.
            ("sun_elevation", self.sun_elevation, f32::MIN, f32::MAX),
            ("sun_rotation", self.sun_rotation, f32::MIN, f32::MAX),
        ];
        for (name, value, low, high) in ranges {
            if !(low..=high).contains(&value) {
                return Err(DialError::InvalidScene(format!("sky: {name} {value} is outside [{low}, {high}]")));
            }
        }
        Ok(())
    }

    fn sun_visible(&self) -> bool {
        self.sun_disc && self.sun_intensity > 0.0
    }

    /// The disc's angular diameter as drawn (at least `MIN_SUN_SIZE`, as in Cycles).
    fn drawn_sun_size(&self) -> f32 {
        self.sun_size.max(MIN_SUN_SIZE)
    }

    /// Wide enough that the sun's diameter spans two texels, within [BASE_WIDTH, MAX_WIDTH].
    fn map_width(&self) -> u32 {
        if !self.sun_visible() {
            return BASE_WIDTH;
        }
        let needed = (2.0 * TAU / self.drawn_sun_size()).min(MAX_WIDTH as f32) as u32;
        needed.next_power_of_two().clamp(BASE_WIDTH, MAX_WIDTH)
    }

    /// The sun's unit direction (world space, Z up).
    pub fn sun_direction(&self) -> Vec3 {
        let (e, r) = (self.sun_elevation.rem_euclid(TAU), self.sun_rotation.rem_euclid(TAU));
        Vec3::new(e.cos() * r.sin(), e.cos() * r.cos(), e.sin())
    }
}

/// A `width` × `width`/2 equirectangular map of the XYZ radiance `xyz(i, j)` of each texel (row
/// 0 at the bottom), in linear Rec. 709, texels computed in parallel.
fn bake_map(width: u32, xyz: impl Fn(u32, u32) -> Vec3 + Sync) -> Result<Image> {
    let height = width / 2;
    let texels: Vec<Vec4> = (0..width as usize * height as usize)
        .into_par_iter()
        .map(|k| xyz_to_rec709(xyz((k % width as usize) as u32, (k / width as usize) as u32)).extend(1.0))
        .collect();
    Image::new(width, height, Texels::Float(texels)).ok_or_else(|| DialError::InvalidScene("sky map is empty".into()))
}

/// Unit direction through point (x, y) of a width × height equirectangular map (texel units,
/// y from the bottom).
fn texel_direction(x: f32, y: f32, width: u32, height: u32) -> Vec3 {
    equirectangular_direction(x / width as f32, (PI * (y / height as f32 - 0.5)).sin())
}

/// Linear Rec. 709 from XYZ, negatives clamped (as Cycles does for the sky).
fn xyz_to_rec709(xyz: Vec3) -> Vec3 {
    let r = 3.240_454_2 * xyz.x - 1.537_138_5 * xyz.y - 0.498_531_4 * xyz.z;
    let g = -0.969_266 * xyz.x + 1.876_010_8 * xyz.y + 0.041_556 * xyz.z;
    let b = 0.055_643_4 * xyz.x - 0.204_025_9 * xyz.y + 1.057_225_2 * xyz.z;
    Vec3::new(r, g, b).max(Vec3::ZERO)
}

/// The sun's elevation in [−π/2, π/2] (the same direction as the node's angles).
fn sun_elevation(desc: &SkyDesc) -> f32 {
    desc.sun_direction().z.clamp(-1.0, 1.0).asin()
}

/// One of the two atmospheres, ready to evaluate the sky (without the sun) in the sun's frame:
/// the sun at azimuth 0.
enum Atmosphere {
    Single(single::Single),
    Multiple(Box<multiple::Multiple>),
}

impl Atmosphere {
    fn new(desc: &SkyDesc) -> Atmosphere {
        match desc.model {
            SkyModel::SingleScattering => Atmosphere::Single(single::Single::new(desc)),
            SkyModel::MultipleScattering => Atmosphere::Multiple(Box::new(multiple::Multiple::new(desc))),
        }
    }

    /// XYZ radiance of the sky along unit `view` (sun frame).
    fn sky(&self, view: Vec3) -> Vec3 {
        match self {
            Atmosphere::Single(s) => s.sky(view),
            Atmosphere::Multiple(m) => m.sky(view),
        }
    }

    /// XYZ radiance of the sun's disc centre seen at elevation `e` (no limb darkening).
    fn sun_radiance(&self, e: f32, solid_angle: f32) -> Vec3 {
        match self {
            Atmosphere::Single(s) => s.sun_radiance(e, solid_angle),
            Atmosphere::Multiple(m) => m.sun_radiance(e, solid_angle),
        }
    }

    /// Single scattering has no light below the horizon but the horizon's, fading out.
    fn fades_below_horizon(&self) -> bool {
        matches!(self, Atmosphere::Single(_))
    }

    /// Angle below the horizon where the Earth's surface starts, seen from the altitude.
    fn earth_angle(&self) -> f32 {
        match self {
            Atmosphere::Single(s) => s.earth_angle,
            Atmosphere::Multiple(m) => m.earth_angle,
        }
    }
}

/// The sky integrated on (elevation, azimuth from the sun ∈ [0, π]) nodes.
struct SkyTable {
    xyz: Vec<Vec3>,
    /// The sun's azimuth in the world, atan2(y, x).
    sun_azimuth: f32,
    fades_below_horizon: bool,
}

impl SkyTable {
    fn integrate(sky: &Atmosphere, sun_azimuth: f32) -> SkyTable {
        let xyz = (0..TABLE_SIZE * TABLE_SIZE)
            .into_par_iter()
            .map(|k| {
                let (row, col) = (k / TABLE_SIZE, k % TABLE_SIZE);
                let e = row_elevation(row);
                let azimuth = col as f32 * PI / (TABLE_SIZE - 1) as f32;
                if sky.fades_below_horizon() && e < 0.0 {
                    return Vec3::ZERO; // filled from the horizon at lookup
                }
                sky.sky(Vec3::new(e.cos() * azimuth.cos(), e.cos() * azimuth.sin(), e.sin()))
            })
            .collect();
        SkyTable { xyz, sun_azimuth, fades_below_horizon: sky.fades_below_horizon() }
    }

    /// XYZ of the sky (no sun) along unit world direction `dir`.
    fn lookup(&self, dir: Vec3) -> Vec3 {
        let azimuth = (dir.y.atan2(dir.x) - self.sun_azimuth).rem_euclid(TAU);
        let azimuth = if azimuth > PI { TAU - azimuth } else { azimuth };
        let e = dir.z.clamp(-1.0, 1.0).asin();
        if self.fades_below_horizon && dir.z < 0.0 {
            let fade = if dir.z < -0.4 { 0.0 } else { (1.0 + 2.5 * dir.z).powi(3) };
            return self.bilinear(0.0, azimuth) * fade;
        }
        self.bilinear(e, azimuth)
    }

    fn bilinear(&self, e: f32, azimuth: f32) -> Vec3 {
        let l = e.signum() * (e.abs() / FRAC_PI_2).sqrt();
        bilinear(&self.xyz, TABLE_SIZE, (azimuth / PI).clamp(0.0, 1.0), ((l + 1.0) * 0.5).clamp(0.0, 1.0))
    }
}

/// Bilinear read of a row-major grid `columns` wide (at least 2 × 2) at (u, v) ∈ [0, 1]², the
/// grid's corners at 0 and 1.
fn bilinear<T>(grid: &[T], columns: usize, u: f32, v: f32) -> T
where
    T: Copy + std::ops::Mul<f32, Output = T> + std::ops::Add<Output = T>,
{
    let rows = grid.len() / columns;
    let (x, y) = (u * (columns - 1) as f32, v * (rows - 1) as f32);
    let (x0, y0) = ((x as usize).min(columns - 2), (y as usize).min(rows - 2));
    let (fx, fy) = (x - x0 as f32, y - y0 as f32);
    let at = |r: usize, c: usize| grid[r * columns + c];
    let bottom = at(y0, x0) * (1.0 - fx) + at(y0, x0 + 1) * fx;
    let top = at(y0 + 1, x0) * (1.0 - fx) + at(y0 + 1, x0 + 1) * fx;
    bottom * (1.0 - fy) + top * fy
}

/// Elevation of table row `row`: sign(l)·l²·π/2 for l evenly spaced in [−1, 1].
fn row_elevation(row: usize) -> f32 {
    let l = 2.0 * row as f32 / (TABLE_SIZE - 1) as f32 - 1.0;
    l.signum() * l * l * FRAC_PI_2
}

/// The sun's disc: its direction, angular radius, and radiance at its lowest and highest points.
struct SunDisc {
    direction: Vec3,
    elevation: f32,
    half_angle: f32,
    bottom: Vec3,
    top: Vec3,
    lowest_elevation: f32,
    below_horizon_hidden: bool,
}

impl SunDisc {
    fn new(desc: &SkyDesc, sky: &Atmosphere) -> Option<SunDisc> {
        if !desc.sun_visible() {
            return None;
        }
        let half_angle = 0.5 * desc.drawn_sun_size();
        let solid_angle = TAU * (1.0 - half_angle.cos());
        let elevation = sun_elevation(desc);
        let radiance = |e: f32| sky.sun_radiance(e, solid_angle) * desc.sun_intensity;
        Some(SunDisc {
            direction: desc.sun_direction(),
            elevation,
            half_angle,
            bottom: radiance(elevation - half_angle),
            top: radiance(elevation + half_angle),
            lowest_elevation: -sky.earth_angle(),
            below_horizon_hidden: sky.fades_below_horizon(),
        })
    }

    /// XYZ radiance of the disc along unit `dir` (zero outside it or below the Earth's rim).
    fn radiance(&self, dir: Vec3) -> Vec3 {
        let angle = 2.0 * (dir - self.direction).length().atan2((dir + self.direction).length());
        let e = dir.z.clamp(-1.0, 1.0).asin();
        if angle >= self.half_angle || e <= self.lowest_elevation || (self.below_horizon_hidden && dir.z < 0.0) {
            return Vec3::ZERO;
        }
        let t = (e - self.elevation) / (2.0 * self.half_angle) + 0.5;
        let r = angle / self.half_angle;
        let limb_darkening = 1.0 - 0.6 * (1.0 - (1.0 - r * r).max(0.0).sqrt());
        self.bottom.lerp(self.top, t) * limb_darkening
    }

    /// XYZ power of the disc per unit area facing it (its irradiance), W/m²: the limb-darkened
    /// disc holds 0.8 of a uniform one's, for a small disc.
    fn irradiance(&self) -> Vec3 {
        let solid_angle = TAU * (1.0 - self.half_angle.cos());
        self.bottom.lerp(self.top, 0.5) * (0.8 * solid_angle)
    }

    /// Mean XYZ radiance of the disc over texel (i, j) of the map (zero away from the sun).
    fn texel_average(&self, i: u32, j: u32, width: u32, height: u32) -> Vec3 {
        let centre = texel_direction(i as f32 + 0.5, j as f32 + 0.5, width, height);
        let texel_radius = PI / height as f32 * std::f32::consts::SQRT_2;
        if centre.dot(self.direction) < (self.half_angle + texel_radius).min(PI).cos() {
            return Vec3::ZERO;
        }
        let (z0, z1) = (row_z(j as usize, height as usize), row_z(j as usize + 1, height as usize));
        let n = SUN_SUPERSAMPLES;
        // A disc narrower than a few sub-samples would be hit by chance: its power goes to the
        // texel holding its centre instead.
        if 2.0 * self.half_angle < 4.0 * TAU / (width as f32 * n as f32) {
            return self.point_splat(i, j, width, height);
        }
        // Equal solid angle per sub-sample: uniform in longitude and in z within the texel.
        let mut sum = Vec3::ZERO;
        for a in 0..n {
            for b in 0..n {
                let u = (i as f32 + (a as f32 + 0.5) / n as f32) / width as f32;
                let z = z0 + (z1 - z0) * (b as f32 + 0.5) / n as f32;
                sum += self.radiance(equirectangular_direction(u, z));
            }
        }
        sum / (n * n) as f32
    }

    /// The disc's irradiance spread over texel (i, j) if it holds the disc's centre, else zero.
    fn point_splat(&self, i: u32, j: u32, width: u32, height: u32) -> Vec3 {
        let d = self.direction;
        let uv = equirectangular(d);
        let ci = ((uv.x.rem_euclid(1.0) * width as f32) as u32).min(width - 1);
        let cj = ((uv.y.clamp(0.0, 1.0) * height as f32) as u32).min(height - 1);
        let hidden = d.z.asin() <= self.lowest_elevation || (self.below_horizon_hidden && d.z < 0.0);
        if (ci, cj) != (i, j) || hidden {
            return Vec3::ZERO;
        }
        self.irradiance() / texel_solid_angle(j as usize, width as usize, height as usize)
    }
}

/// Distance from `origin` along unit `dir` to the sphere of `radius` about the Earth's centre
/// (the far crossing), or None if the ray misses it.
fn to_sphere(origin: Vec3, dir: Vec3, radius: f32) -> Option<f32> {
    let b = origin.dot(dir);
    let c = origin.length_squared() - radius * radius;
    let d = b * b - c;
    (d >= 0.0).then(|| -b + d.sqrt())
}

/// Whether a ray from `origin` (inside the atmosphere, above ground) along `dir` hits the Earth.
fn hits_ground(origin: Vec3, dir: Vec3, earth_radius: f32) -> Option<f32> {
    let b = origin.dot(dir);
    if b >= 0.0 {
        return None;
    }
    let c = origin.length_squared() - earth_radius * earth_radius;
    let d = b * b - c;
    (d >= 0.0).then(|| -b - d.sqrt())
}

/// Segment `k` of `n` equal segments along a path of `length`: (distance to its midpoint, its
/// length). Both models step this way in Blender.
fn midpoint_segment(k: usize, n: usize, length: f32) -> (f32, f32) {
    let dt = length / n as f32;
    ((k as f32 + 0.5) * dt, dt)
}

mod single;

mod multiple;

mod preetham;
pub use preetham::PreethamSky;

#[cfg(test)]
mod tests;

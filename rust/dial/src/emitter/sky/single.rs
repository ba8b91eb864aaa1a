//! Single scattering (Nishita 1993): the sun's light scattered once by air (Rayleigh) and by
//! aerosols (Mie) into the view, attenuated on its way in and out; ozone only absorbs.
//! Integrated as Blender integrates it, so that the sky is Cycles' (the scheme decides the
//! horizon's brightness by up to a half): `VIEW_STEPS` equal segments along the view, each
//! evaluated at its middle with the view's optical depth taken to the segment's end, and the
//! optical depth towards the sun by an 8-node Gauss–Laguerre rule. Lengths in metres.
use super::{hits_ground, midpoint_segment, sun_elevation, to_sphere, SkyDesc};
use glam::Vec3;
use std::f32::consts::{FRAC_PI_2, PI};

const EARTH_RADIUS: f32 = 6360e3;
const ATMOSPHERE_RADIUS: f32 = 6420e3;
const RAYLEIGH_SCALE_HEIGHT: f32 = 8e3;
const MIE_SCALE_HEIGHT: f32 = 1.2e3;
/// Sea-level Rayleigh scattering × λ⁴ (λ in µm), m⁻¹.
const RAYLEIGH_LAMBDA4: f32 = 1.131_148_8e-6;
const MIE_SCATTERING: f32 = 2e-5;
const MIE_EXTINCTION: f32 = 1.11 * MIE_SCATTERING;
const MIE_G: f32 = 0.76;
const SUN_TEMPERATURE: f64 = 5778.0;
/// Solid angle of the sun the irradiance at the top of the atmosphere is seen in, sr.
const SUN_SOLID_ANGLE: f64 = 6.78e-5;
const WAVELENGTHS: usize = 21;
const FIRST_WAVELENGTH_NM: f32 = 380.0;
const WAVELENGTH_STEP_NM: f32 = 20.0;
const VIEW_STEPS: usize = 32;
/// Gauss–Laguerre rule of 8 nodes for ∫₀^L f: nodes xᵢ/25 (fractions of L) and weights
/// wᵢ·e^{xᵢ}/25 (times L), xᵢ, wᵢ the standard rule's; 25 keeps the last node inside the path.
const LAGUERRE_NODES: [f32; 8] =
    [0.006_811_185, 0.036_148_07, 0.090_043_47, 0.170_668, 0.281_836_2, 0.430_340_64, 0.629_627_15, 0.914_525_3];
const LAGUERRE_WEIGHTS: [f32; 8] =
    [0.017_508_936, 0.041_354_774, 0.066_788_39, 0.095_076_99, 0.128_341_64, 0.170_743_02, 0.232_723_33, 0.356_249_05];
/// Ozone absorption at the peak of its profile, m⁻¹, at 380, 400, ..., 780 nm (Blender's data).
const OZONE_ABSORPTION: [f32; WAVELENGTHS] = [
    3.2512685e-9,
    5.8539537e-9,
    1.9771912e-8,
    7.309_569e-8,
    2.0084562e-7,
    4.0383958e-7,
    6.3551336e-7,
    9.670704e-7,
    1.547974e-6,
    2.0903865e-6,
    2.4612806e-6,
    2.735513e-6,
    2.1512586e-6,
    1.5905184e-6,
    1.123562e-6,
    7.352755e-7,
    4.645013e-7,
    3.309608e-7,
    2.2512612e-7,
    1.487913e-7,
    1.6828623e-7,
];
/// CIE 1931 2° colour-matching functions (x̄, ȳ, z̄) at 380, 400, ..., 780 nm.
const CMF: [[f32; 3]; WAVELENGTHS] = [
    [0.001368, 0.000039, 0.00645],
    [0.01431, 0.000396, 0.06785],
    [0.13438, 0.004, 0.6456],
    [0.34828, 0.023, 1.74706],
    [0.2908, 0.06, 1.6692],
    [0.09564, 0.13902, 0.81295],
    [0.0049, 0.323, 0.272],
    [0.06327, 0.71, 0.07825],
    [0.2904, 0.954, 0.0203],
    [0.5945, 0.995, 0.0039],
    [0.9163, 0.87, 0.00165],
    [1.0622, 0.631, 0.0008],
    [0.85445, 0.381, 0.00019],
    [0.4479, 0.175, 0.00002],
    [0.1649, 0.061, 0.0],
    [0.04677, 0.017, 0.0],
    [0.011359, 0.004102, 0.0],
    [0.002899, 0.001047, 0.0],
    [0.00069, 0.000249, 0.0],
    [0.000166, 0.00006, 0.0],
    [0.000042, 0.000015, 0.0],
];

pub(super) struct Single {
    origin: Vec3,
    sun: Vec3,
    /// Air, aerosol and ozone density factors.
    scale: Vec3,
    rayleigh: [f32; WAVELENGTHS],
    irradiance: [f32; WAVELENGTHS],
    pub(super) earth_angle: f32,
}

impl Single {
    pub(super) fn new(desc: &SkyDesc) -> Single {
        let altitude = desc.altitude.clamp(1.0, 59_999.0);
        let e = sun_elevation(desc);
        let wavelength = |k: usize| FIRST_WAVELENGTH_NM + WAVELENGTH_STEP_NM * k as f32;
        Single {
            origin: Vec3::new(0.0, 0.0, EARTH_RADIUS + altitude),
            sun: Vec3::new(e.cos(), 0.0, e.sin()),
            scale: Vec3::new(desc.air_density, desc.aerosol_density, desc.ozone_density),
            rayleigh: std::array::from_fn(|k| RAYLEIGH_LAMBDA4 / (wavelength(k) * 1e-3).powi(4)),
            irradiance: std::array::from_fn(|k| sun_irradiance(wavelength(k))),
            earth_angle: super::multiple::earth_angle(desc.altitude),
        }
    }

    /// (air, aerosol, ozone) densities at `p`, scaled by the node's factors.
    fn density(&self, p: Vec3) -> Vec3 {
        let h = p.length() - EARTH_RADIUS;
        let ozone = (1.0 - (h - 25e3).abs() / 15e3).max(0.0);
        Vec3::new((-h / RAYLEIGH_SCALE_HEIGHT).exp(), (-h / MIE_SCALE_HEIGHT).exp(), ozone) * self.scale
    }

    /// Density integrated from `origin` along unit `dir` to the top of the atmosphere, m.
    fn column(&self, origin: Vec3, dir: Vec3) -> Vec3 {
        let length = to_sphere(origin, dir, ATMOSPHERE_RADIUS).unwrap_or(0.0);
        let sum: Vec3 = LAGUERRE_NODES.iter().zip(LAGUERRE_WEIGHTS).map(|(x, w)| self.density(origin + dir * (x * length)) * w).sum();
        sum * length
    }

    fn optical_depth(&self, column: Vec3, k: usize) -> f32 {
        column.x * self.rayleigh[k] + column.y * MIE_EXTINCTION + column.z * OZONE_ABSORPTION[k]
    }

    /// XYZ radiance of the sky along unit `view` (the sun at azimuth 0).
    pub(super) fn sky(&self, view: Vec3) -> Vec3 {
        let length = to_sphere(self.origin, view, ATMOSPHERE_RADIUS).unwrap_or(0.0);
        let mu = view.dot(self.sun);
        let (phase_rayleigh, phase_mie) = (3.0 / (16.0 * PI) * (1.0 + mu * mu), cornette_shanks(mu, MIE_G));
        let mut spectrum = [0.0f32; WAVELENGTHS];
        let mut view_column = Vec3::ZERO;
        for step in 0..VIEW_STEPS {
            let (t, dt) = midpoint_segment(step, VIEW_STEPS, length);
            let p = self.origin + view * t;
            let density = self.density(p);
            view_column += density * dt;
            // As in Blender: the Earth shadows the air only when the sun has set where we stand.
            if self.sun.z < 0.0 && hits_ground(p, self.sun, EARTH_RADIUS).is_some() {
                continue;
            }
            let column = view_column + self.column(p, self.sun);
            let scattering = density * Vec3::new(phase_rayleigh, phase_mie, 0.0) * dt;
            for (k, s) in spectrum.iter_mut().enumerate() {
                let scattered = scattering.x * self.rayleigh[k] + scattering.y * MIE_SCATTERING;
                *s += scattered * (-self.optical_depth(column, k)).exp();
            }
        }
        self.to_xyz(|k| spectrum[k] * self.irradiance[k])
    }

    /// XYZ radiance of the sun's disc seen at elevation `e` (clamped to the horizon), for a disc
    /// of `solid_angle`. Its transmittance has air and aerosols only, as in Blender.
    pub(super) fn sun_radiance(&self, e: f32, solid_angle: f32) -> Vec3 {
        let e = e.clamp(0.0, FRAC_PI_2);
        let column = self.column(self.origin, Vec3::new(e.cos(), 0.0, e.sin()));
        self.to_xyz(|k| {
            let depth = column.x * self.rayleigh[k] + column.y * MIE_EXTINCTION;
            self.irradiance[k] * (-depth).exp() / solid_angle
        })
    }

    fn to_xyz(&self, spectrum: impl Fn(usize) -> f32) -> Vec3 {
        (0..WAVELENGTHS).map(|k| Vec3::from(CMF[k]) * spectrum(k)).sum::<Vec3>() * WAVELENGTH_STEP_NM
    }
}

/// Cornette–Shanks phase function (a Henyey–Greenstein with a Rayleigh-like term), per sr.
fn cornette_shanks(mu: f32, g: f32) -> f32 {
    let g2 = g * g;
    3.0 * (1.0 - g2) * (1.0 + mu * mu) / (8.0 * PI * (2.0 + g2) * (1.0 + g2 - 2.0 * g * mu).powf(1.5))
}

/// Spectral irradiance of the sun at the top of the atmosphere, W/(m² nm): a black body of
/// `SUN_TEMPERATURE` seen in `SUN_SOLID_ANGLE`.
fn sun_irradiance(wavelength_nm: f32) -> f32 {
    let (h, c, k) = (6.626_070_15e-34f64, 2.997_924_58e8f64, 1.380_649e-23f64);
    let l = wavelength_nm as f64 * 1e-9;
    let radiance_per_m = 2.0 * h * c * c / l.powi(5) / ((h * c / (l * k * SUN_TEMPERATURE)).exp() - 1.0);
    (radiance_per_m * 1e-9 * SUN_SOLID_ANGLE) as f32
}

#[cfg(test)]
pub(super) fn laguerre_rule() -> (&'static [f32; 8], &'static [f32; 8]) {
    (&LAGUERRE_NODES, &LAGUERRE_WEIGHTS)
}

//! Multiple scattering (García Liñán 2022): single scattering by air and aerosols with fitted
//! density profiles, plus the light scattered more than once (a second order off the ground
//! and a fit of the atmosphere's higher orders), at four wavelengths whose radiance maps to XYZ
//! by a fitted matrix. The sun's transmittance through the atmosphere is tabulated once
//! (`TRANSMITTANCE_*`). Lengths in kilometres.
use super::{bilinear, hits_ground, midpoint_segment, sun_elevation, to_sphere, SkyDesc};
use glam::{Vec3, Vec4};
use std::f32::consts::{FRAC_PI_2, PI};

const EARTH_RADIUS: f32 = 6371.0;
const ATMOSPHERE_THICKNESS: f32 = 100.0;
const ATMOSPHERE_RADIUS: f32 = EARTH_RADIUS + ATMOSPHERE_THICKNESS;
const GROUND_ALBEDO: f32 = 0.3;
const AEROSOL_G: f32 = 0.8;
const VIEW_STEPS: usize = 64;
const TRANSMITTANCE_STEPS: usize = 64;
/// Transmittance table: cos(sun zenith) in [−1, 1] × normalised altitude in [0, 1].
const TRANSMITTANCE_COLUMNS: usize = 256;
const TRANSMITTANCE_ROWS: usize = 64;

// The model's data at 630, 560, 490 and 430 nm (see the module above for its licence).
const SUN_SPECTRAL_IRRADIANCE: Vec4 = Vec4::new(1.679, 1.828, 1.986, 1.307);
const MOLECULAR_SCATTERING_SEA_LEVEL: Vec4 = Vec4::new(6.605e-3, 1.067e-2, 1.842e-2, 3.156e-2);
const OZONE_ABSORPTION_CROSS_SECTION: Vec4 = Vec4::new(3.472e-25, 3.914e-25, 1.349e-25, 11.03e-27);
const OZONE_MEAN_DOBSON: f32 = 334.5;
const AEROSOL_ABSORPTION_CROSS_SECTION: Vec4 = Vec4::new(2.8722e-24, 4.6168e-24, 7.9706e-24, 1.3578e-23);
const AEROSOL_SCATTERING_CROSS_SECTION: Vec4 = Vec4::new(1.5908e-22, 1.7711e-22, 2.0942e-22, 2.4033e-22);
const AEROSOL_BASE_DENSITY: f32 = 1.3681e20;
const AEROSOL_BACKGROUND_DENSITY: f32 = 2e6;
const AEROSOL_SCALE_HEIGHT: f32 = 0.73;
/// XYZ per unit radiance at each of the four wavelengths.
const SPECTRAL_TO_XYZ: [Vec3; 4] = [
    Vec3::new(53.386_917, 22.981_337, 0.0),
    Vec3::new(43.904_846, 71.347_8, 0.102_506_87),
    Vec3::new(1.613_727_8, 18.422_96, 31.742_92),
    Vec3::new(20.762_669, 2.361_421_4, 110.480_095),
];
/// The fit of orders above two: its colour, scale and dependence on the sun's zenith cosine.
const HIGHER_ORDERS_COLOUR: Vec4 = Vec4::new(0.217, 0.347, 0.594, 1.0);
const HIGHER_ORDERS_SCALE: f32 = 0.02;

pub(super) struct Multiple {
    /// Air, aerosol and ozone density factors.
    scale: Vec3,
    origin: Vec3,
    sun: Vec3,
    transmittance: Vec<Vec4>,
    pub(super) earth_angle: f32,
}

/// Angle below the horizon at which the Earth's surface starts, seen from `altitude` metres.
pub(super) fn earth_angle(altitude: f32) -> f32 {
    FRAC_PI_2 - (EARTH_RADIUS / (EARTH_RADIUS + altitude / 1000.0)).asin()
}

/// Extinction and the two scattering coefficients at one altitude, km⁻¹.
struct Coefficients {
    extinction: Vec4,
    molecular_scattering: Vec4,
    aerosol_scattering: Vec4,
}

impl Multiple {
    pub(super) fn new(desc: &SkyDesc) -> Multiple {
        let altitude_km = desc.altitude.clamp(1.0, 99_999.0) / 1000.0;
        let e = sun_elevation(desc);
        let mut sky = Multiple {
            scale: Vec3::new(desc.air_density, desc.aerosol_density, desc.ozone_density),
            origin: Vec3::new(0.0, 0.0, EARTH_RADIUS + altitude_km),
            sun: Vec3::new(e.cos(), 0.0, e.sin()),
            transmittance: Vec::new(),
            earth_angle: earth_angle(desc.altitude),
        };
        sky.transmittance = (0..TRANSMITTANCE_ROWS * TRANSMITTANCE_COLUMNS)
            .map(|k| {
                let u = (k % TRANSMITTANCE_COLUMNS) as f32 / (TRANSMITTANCE_COLUMNS - 1) as f32;
                let v = (k / TRANSMITTANCE_COLUMNS) as f32 / (TRANSMITTANCE_ROWS - 1) as f32;
                sky.transmittance_to_sun(2.0 * u - 1.0, v)
            })
            .collect();
        sky
    }

    fn coefficients(&self, altitude: f32) -> Coefficients {
        let h = altitude.max(0.0);
        let aerosol =
            AEROSOL_BASE_DENSITY * ((-h / AEROSOL_SCALE_HEIGHT).exp() + AEROSOL_BACKGROUND_DENSITY / AEROSOL_BASE_DENSITY) * self.scale.y;
        let log_h = h.max(1e-4).ln();
        let ozone = 3.785_474e20 * (-(log_h - 3.22261).powi(2) * 5.555_555_5 - log_h).exp();
        let molecular_absorption = OZONE_ABSORPTION_CROSS_SECTION * OZONE_MEAN_DOBSON * ozone * self.scale.z;
        let molecular_scattering = MOLECULAR_SCATTERING_SEA_LEVEL * (-0.077_719_71 * h.powf(1.163_642_4)).exp() * self.scale.x;
        let aerosol_scattering = AEROSOL_SCATTERING_CROSS_SECTION * aerosol;
        Coefficients {
            extinction: AEROSOL_ABSORPTION_CROSS_SECTION * aerosol + aerosol_scattering + molecular_absorption + molecular_scattering,
            molecular_scattering,
            aerosol_scattering,
        }
    }

    /// Transmittance from normalised altitude `v` towards a sun of zenith cosine `cos_zenith`,
    /// to the top of the atmosphere (through the Earth, as the model does, for a set sun).
    fn transmittance_to_sun(&self, cos_zenith: f32, v: f32) -> Vec4 {
        let origin = Vec3::new(0.0, 0.0, EARTH_RADIUS + v * ATMOSPHERE_THICKNESS);
        let dir = Vec3::new(-(1.0 - cos_zenith * cos_zenith).max(0.0).sqrt(), 0.0, cos_zenith);
        let length = to_sphere(origin, dir, ATMOSPHERE_RADIUS).unwrap_or(0.0);
        let depth: Vec4 = (0..TRANSMITTANCE_STEPS)
            .map(|k| {
                let (t, dt) = midpoint_segment(k, TRANSMITTANCE_STEPS, length);
                self.coefficients((origin + dir * t).length() - EARTH_RADIUS).extinction * dt
            })
            .sum();
        (-depth).exp()
    }

    /// The tabulated `transmittance_to_sun`, bilinear.
    fn lookup_transmittance(&self, cos_zenith: f32, v: f32) -> Vec4 {
        bilinear(&self.transmittance, TRANSMITTANCE_COLUMNS, (cos_zenith * 0.5 + 0.5).clamp(0.0, 1.0), v.clamp(0.0, 1.0))
    }

    /// Radiance scattered more than once into a point at normalised altitude `v` and distance
    /// `d` from the Earth's centre, per unit scattering coefficient, for a sun of zenith cosine
    /// `cos_zenith`: the sunlit ground's second order plus the fit of higher orders.
    fn multiple_scattering(&self, cos_zenith: f32, v: f32, d: f32) -> Vec4 {
        let ground_solid_angle = 2.0 * PI * (1.0 - (1.0 - (EARTH_RADIUS / d).powi(2)).max(0.0).sqrt());
        let sun_at_ground = self.lookup_transmittance(cos_zenith, 0.0);
        let ground_to_point = self.lookup_transmittance(1.0, 0.0) / self.lookup_transmittance(1.0, v).max(Vec4::splat(1e-30));
        let ground = sun_at_ground * ground_to_point * (ground_solid_angle / (4.0 * PI) * GROUND_ALBEDO / PI * cos_zenith.max(0.0));
        let higher = HIGHER_ORDERS_COLOUR * (HIGHER_ORDERS_SCALE / (1.0 + 5.0 * (-17.92 * cos_zenith).exp()));
        higher + ground
    }

    /// XYZ radiance of the sky along unit `view` (the sun at azimuth 0), to the top of the
    /// atmosphere or to the ground (itself black: it lights the air only).
    pub(super) fn sky(&self, view: Vec3) -> Vec3 {
        let length =
            hits_ground(self.origin, view, EARTH_RADIUS).or_else(|| to_sphere(self.origin, view, ATMOSPHERE_RADIUS)).unwrap_or(0.0);
        let mu = view.dot(self.sun);
        let molecular_phase = 3.0 / (16.0 * PI) * (1.0 + mu * mu);
        let aerosol_phase = henyey_greenstein(mu, AEROSOL_G);
        let mut radiance = Vec4::ZERO;
        let mut transmittance = Vec4::ONE;
        for step in 0..VIEW_STEPS {
            let (t, dt) = midpoint_segment(step, VIEW_STEPS, length);
            let p = self.origin + view * t;
            let d = p.length();
            let v = (d - EARTH_RADIUS).max(0.0) / ATMOSPHERE_THICKNESS;
            let cos_zenith = (p / d).dot(self.sun);
            let c = self.coefficients(d - EARTH_RADIUS);
            let to_sun = self.lookup_transmittance(cos_zenith, v);
            let multiple = self.multiple_scattering(cos_zenith, v, d);
            let source = SUN_SPECTRAL_IRRADIANCE
                * (c.molecular_scattering * (to_sun * molecular_phase + multiple)
                    + c.aerosol_scattering * (to_sun * aerosol_phase + multiple));
            // The segment's in-scattering integrated exactly for a constant source and extinction.
            let step_transmittance = (-c.extinction * dt).exp();
            radiance += transmittance * (source - source * step_transmittance) / c.extinction.max(Vec4::splat(1e-7));
            transmittance *= step_transmittance;
        }
        to_xyz(radiance)
    }

    /// XYZ radiance of the sun's disc seen at elevation `e`, for a disc of `solid_angle`.
    pub(super) fn sun_radiance(&self, e: f32, solid_angle: f32) -> Vec3 {
        let v = (self.origin.z - EARTH_RADIUS) / ATMOSPHERE_THICKNESS;
        to_xyz(SUN_SPECTRAL_IRRADIANCE * self.transmittance_to_sun(e.sin(), v) / solid_angle)
    }
}

fn henyey_greenstein(mu: f32, g: f32) -> f32 {
    let den = 1.0 + g * g - 2.0 * g * mu;
    (1.0 - g * g) / (4.0 * PI * den * den.sqrt())
}

fn to_xyz(radiance: Vec4) -> Vec3 {
    SPECTRAL_TO_XYZ.iter().zip(radiance.to_array()).map(|(row, l)| *row * l).sum()
}

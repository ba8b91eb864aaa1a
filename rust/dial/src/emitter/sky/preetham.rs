//! Blender's Preetham sky (Preetham, Shirley and Smits 1999, "A Practical Analytic Model for
//! Daylight"): the Perez sky-luminance distribution for luminance Y and chromaticities x and y,
//! each scaled to the model's zenith value for the turbidity and the sun's zenith angle. As in
//! Cycles: the zenith luminance carries a factor 0.06, the view's zenith angle is clamped just
//! above the horizon (below it the horizon's colour shows), and there is no sun disc.
use super::{bake_map, texel_direction, BASE_WIDTH};
use crate::error::{DialError, Result};
use crate::texture::Image;
use glam::Vec3;
use std::f32::consts::{FRAC_PI_2, PI};

/// A Preetham Sky Texture: `turbidity` (Blender's range, 1 to 10) and the sun's direction
/// (world space, any length but zero).
#[derive(Clone, Debug, PartialEq)]
pub struct PreethamSky {
    pub turbidity: f32,
    pub sun_direction: Vec3,
}

/// One of the three Perez distributions (Y, x, y): its five coefficients and zenith value.
#[derive(Clone, Copy, Debug)]
struct Perez {
    coefficients: [f32; 5],
    zenith: f32,
}

impl Perez {
    /// F(θ, γ) = (1 + A e^{B / cos θ}) (1 + C e^{D γ} + E cos² γ).
    fn distribution(c: &[f32; 5], theta: f32, gamma: f32) -> f32 {
        (1.0 + c[0] * (c[1] / theta.cos()).exp()) * (1.0 + c[2] * (c[3] * gamma).exp() + c[4] * gamma.cos().powi(2))
    }

    /// The distribution normalised to `zenith_value` at the zenith, for a sun at zenith angle θs.
    fn new(coefficients: [f32; 5], zenith_value: f32, sun_theta: f32) -> Perez {
        Perez { coefficients, zenith: zenith_value / Perez::distribution(&coefficients, 0.0, sun_theta) }
    }

    fn value(&self, theta: f32, gamma: f32) -> f32 {
        self.zenith * Perez::distribution(&self.coefficients, theta, gamma)
    }
}

impl PreethamSky {
    pub fn bake(&self) -> Result<Image> {
        let sun = self.sun_direction.try_normalize().filter(|_| self.sun_direction.is_finite());
        let Some(sun) = sun else {
            return Err(DialError::InvalidScene(format!("sky: sun_direction {} is not a direction", self.sun_direction)));
        };
        if !(1.0..=10.0).contains(&self.turbidity) {
            return Err(DialError::InvalidScene(format!("sky: turbidity {} is outside [1, 10]", self.turbidity)));
        }
        let [luminance, x, y] = distributions(self.turbidity, sun.z.clamp(-1.0, 1.0).acos());
        let (width, height) = (BASE_WIDTH, BASE_WIDTH / 2);
        bake_map(width, |i, j| {
            let dir = texel_direction(i as f32 + 0.5, j as f32 + 0.5, width, height);
            let gamma = dir.angle_between(sun);
            let theta = dir.z.clamp(-1.0, 1.0).acos().min(FRAC_PI_2 - 0.001);
            xyy_to_xyz(Vec3::new(x.value(theta, gamma), y.value(theta, gamma), luminance.value(theta, gamma)))
        })
    }
}

/// XYZ from chromaticity (x, y) and luminance Y (zero where y is).
fn xyy_to_xyz(xyy: Vec3) -> Vec3 {
    let (x, y, luminance) = (xyy.x, xyy.y, xyy.z);
    if y == 0.0 {
        return Vec3::ZERO;
    }
    Vec3::new(x * luminance / y, luminance, (1.0 - x - y) * luminance / y)
}

/// The model's three distributions (Y, x, y) for turbidity `t` and a sun at zenith angle
/// `theta` (the paper's appendix; Y's zenith value in kcd/m², times 0.06 as Blender has it).
fn distributions(t: f32, theta: f32) -> [Perez; 3] {
    let (t2, th2, th3) = (t * t, theta * theta, theta * theta * theta);
    let chi = (4.0 / 9.0 - t / 120.0) * (PI - 2.0 * theta);
    let zenith_luminance = ((4.0453 * t - 4.9710) * chi.tan() - 0.2155 * t + 2.4192) * 0.06;
    let zenith_x = (0.00166 * th3 - 0.00375 * th2 + 0.00209 * theta) * t2
        + (-0.02903 * th3 + 0.06377 * th2 - 0.03202 * theta + 0.00394) * t
        + (0.11693 * th3 - 0.21196 * th2 + 0.06052 * theta + 0.25886);
    let zenith_y = (0.00275 * th3 - 0.00610 * th2 + 0.00317 * theta) * t2
        + (-0.04214 * th3 + 0.08970 * th2 - 0.04153 * theta + 0.00516) * t
        + (0.15346 * th3 - 0.26756 * th2 + 0.06670 * theta + 0.26688);
    let luminance = [0.1787 * t - 1.4630, -0.3554 * t + 0.4275, -0.0227 * t + 5.3251, 0.1206 * t - 2.5771, -0.0670 * t + 0.3703];
    let x = [-0.0193 * t - 0.2592, -0.0665 * t + 0.0008, -0.0004 * t + 0.2125, -0.0641 * t - 0.8989, -0.0033 * t + 0.0452];
    let y = [-0.0167 * t - 0.2608, -0.0950 * t + 0.0092, -0.0079 * t + 0.2102, -0.0441 * t - 1.6537, -0.0109 * t + 0.0529];
    [Perez::new(luminance, zenith_luminance, theta), Perez::new(x, zenith_x, theta), Perez::new(y, zenith_y, theta)]
}

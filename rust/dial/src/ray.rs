//! Rays, and ray differentials (Igehy 1999): how a ray's origin and direction change per pixel
//! step, carried through transfer, reflection and refraction. The camera makes rays with
//! differentials; eye paths carry them to size the caustic histogram's bins (the footprint of
//! half a pixel at the path's first diffuse vertex).
use glam::Vec3;

#[derive(Clone, Copy, Debug)]
pub struct Ray {
    pub origin: Vec3,
    /// Need not be normalised; `t` is in units of its length.
    pub dir: Vec3,
    pub tmin: f32,
    pub tmax: f32,
}

impl Ray {
    pub fn new(origin: Vec3, dir: Vec3) -> Ray {
        Ray { origin, dir, tmin: 0.0, tmax: f32::INFINITY }
    }

    pub fn at(&self, t: f32) -> Vec3 {
        self.origin + self.dir * t
    }
}

/// Relative size of the spawn offset: about ten times the float error of a point
/// interpolated from barycentrics (pbrt's γ7 bound is ≈ 4e-7 of the coordinates' magnitude).
const OFFSET_RELATIVE: f32 = 4e-6;
/// Floor for points at the origin, far below any scale a Blender scene uses (1e-3 m is 1e6 times larger).
const OFFSET_FLOOR: f32 = 1e-9;

#[inline]
pub fn spawn_offset(p: Vec3) -> f32 {
    (p.abs().max_element() * OFFSET_RELATIVE).max(OFFSET_FLOOR)
}

/// Moves `p` off its surface along ±n, to the side of `dir`.
#[inline(always)]
pub fn offset_origin(p: Vec3, n: Vec3, offset: f32, dir: Vec3) -> Vec3 {
    if dir.dot(n) >= 0.0 {
        p + n * offset
    } else {
        p - n * offset
    }
}

/// A ray with its differentials per pixel step in x and y (what the camera generates).
#[derive(Clone, Copy, Debug)]
pub struct DifferentialRay {
    pub ray: Ray,
    pub differential: RayDifferential,
}

/// How a ray's origin (`dp`) and unit direction (`dd`) change per pixel step in x and y.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RayDifferential {
    pub dpdx: Vec3,
    pub dpdy: Vec3,
    pub dddx: Vec3,
    pub dddy: Vec3,
}

impl RayDifferential {
    /// The differentials of a step `f` times as large (0.5: half a pixel).
    pub fn scaled(&self, f: f32) -> RayDifferential {
        RayDifferential { dpdx: self.dpdx * f, dpdy: self.dpdy * f, dddx: self.dddx * f, dddy: self.dddy * f }
    }

    /// Moves the differentials along unit direction `d` by `t` onto the plane with normal `n`.
    pub fn transfer(&mut self, d: Vec3, t: f32, n: Vec3) {
        let dn = d.dot(n);
        if dn.abs() < 1e-8 {
            return;
        }
        for (dp, dd) in [(&mut self.dpdx, self.dddx), (&mut self.dpdy, self.dddy)] {
            let moved = *dp + t * dd;
            *dp = moved - d * (moved.dot(n) / dn);
        }
    }

    /// Footprint radius on the surface: the larger of the two position differentials.
    pub fn footprint(&self) -> f32 {
        self.dpdx.length().max(self.dpdy.length())
    }

    /// Mirror reflection of unit `d` about unit `n` (facing the incoming ray), with the
    /// normal's own differentials `dndx`, `dndy` from shading-normal interpolation.
    pub fn reflect(&mut self, d: Vec3, n: Vec3, dndx: Vec3, dndy: Vec3) {
        let dn = d.dot(n);
        for (dd, dnorm) in [(&mut self.dddx, dndx), (&mut self.dddy, dndy)] {
            let d_dn = dd.dot(n) + d.dot(dnorm);
            *dd -= 2.0 * (dn * dnorm + d_dn * n);
        }
    }

    /// Refraction of unit `d` into unit `t` through unit `n` (facing the incoming ray) with
    /// relative index `eta` = n_incident / n_transmitted.
    pub fn refract(&mut self, d: Vec3, t: Vec3, n: Vec3, eta: f32, dndx: Vec3, dndy: Vec3) {
        let dn = d.dot(n);
        let tn = t.dot(n);
        if tn.abs() < 1e-8 {
            return;
        }
        let mu = eta * dn - tn;
        let dmu_ddn = eta - eta * eta * dn / tn;
        for (dd, dnorm) in [(&mut self.dddx, dndx), (&mut self.dddy, dndy)] {
            let d_dn = dd.dot(n) + d.dot(dnorm);
            *dd = eta * *dd - (dmu_ddn * d_dn * n + mu * dnorm);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn transfer_spreads_a_pinhole_footprint_linearly_with_distance() {
        let mut rd = RayDifferential { dddx: Vec3::new(0.01, 0.0, 0.0), dddy: Vec3::new(0.0, 0.01, 0.0), ..Default::default() };
        rd.transfer(Vec3::NEG_Z, 5.0, Vec3::Z);
        assert!((rd.footprint() - 0.05).abs() < 1e-6);
    }

    #[test]
    fn a_flat_mirror_keeps_the_spread_and_a_convex_one_widens_it() {
        let d = Vec3::NEG_Z;
        let mut flat = RayDifferential { dddx: Vec3::new(0.01, 0.0, 0.0), ..Default::default() };
        flat.reflect(d, Vec3::Z, Vec3::ZERO, Vec3::ZERO);
        assert!((flat.dddx.length() - 0.01).abs() < 1e-6);
        let mut convex = RayDifferential { dddx: Vec3::new(0.01, 0.0, 0.0), ..Default::default() };
        // A sphere of radius 1: the normal turns by dp per unit of position, here 0.01.
        convex.reflect(d, Vec3::Z, Vec3::new(0.01, 0.0, 0.0), Vec3::ZERO);
        assert!(convex.dddx.length() > 0.02, "{}", convex.dddx);
    }

    #[test]
    fn refraction_at_normal_incidence_scales_the_spread_by_eta() {
        let mut rd = RayDifferential { dddx: Vec3::new(0.01, 0.0, 0.0), ..Default::default() };
        rd.refract(Vec3::NEG_Z, Vec3::NEG_Z, Vec3::Z, 1.0 / 1.5, Vec3::ZERO, Vec3::ZERO);
        assert!((rd.dddx.length() - 0.01 / 1.5).abs() < 1e-6, "{}", rd.dddx);
    }
}

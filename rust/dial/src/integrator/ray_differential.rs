//! Ray differentials (Igehy 1999): how a ray's origin and direction change per pixel step,
//! carried through transfer, reflection and refraction. Eye paths use them to size the caustic
//! histogram's bins: the footprint of half a pixel at the path's first diffuse vertex.
use crate::accel::TriangleVerts;
use glam::Vec3;

#[derive(Clone, Copy, Debug, Default)]
pub struct RayDifferential {
    pub dpdx: Vec3,
    pub dpdy: Vec3,
    pub dddx: Vec3,
    pub dddy: Vec3,
}

impl RayDifferential {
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

/// Differentials of the interpolated shading normal for position differentials `dpdx`,
/// `dpdy` in the triangle's plane; zero for flat triangles.
pub fn normal_differentials(tri: &TriangleVerts, normals: Option<[Vec3; 3]>, n: Vec3, dpdx: Vec3, dpdy: Vec3) -> (Vec3, Vec3) {
    let Some([n0, n1, n2]) = normals else { return (Vec3::ZERO, Vec3::ZERO) };
    let (e1, e2) = (tri.p1 - tri.p0, tri.p2 - tri.p0);
    let (a, b, c) = (e1.dot(e1), e1.dot(e2), e2.dot(e2));
    let det = a * c - b * b;
    if det.abs() < 1e-30 {
        return (Vec3::ZERO, Vec3::ZERO);
    }
    let along = |dp: Vec3| {
        // Barycentric changes (db1, db2) with e1·db1 + e2·db2 = dp, by least squares.
        let (r1, r2) = (e1.dot(dp), e2.dot(dp));
        let db1 = (c * r1 - b * r2) / det;
        let db2 = (a * r2 - b * r1) / det;
        let dn_raw = (n1 - n0) * db1 + (n2 - n0) * db2;
        // Derivative of the normalised normal: drop the part along n.
        dn_raw - n * dn_raw.dot(n)
    };
    (along(dpdx), along(dpdy))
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

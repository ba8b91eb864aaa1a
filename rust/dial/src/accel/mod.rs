//! Ray–triangle intersection and the BVH (obvhs' compressed wide BVH) behind two queries:
//! closest hit and occlusion (stops at the first hit), the latter also for a packet of
//! coherent segments at once (`packet.rs`, gathering's visibility rays).
//!
//! Each query has a form that takes a [`HitFilter`]: a triangle the ray crosses counts only
//! where the filter says the ray stops there (cut-outs, `crate::material::cutout`). The plain
//! forms accept every crossing, and being the filtered ones with a filter that is always true,
//! compile to the same code as before.
//!
//! Triangles are intersected with the watertight algorithm of Woop, Benthin and Wald (2013),
//! so rays through shared edges and vertices never slip between neighbouring triangles.
use glam::{Vec3, Vec3A};
use obvhs::{cwbvh::builder::build_cwbvh, cwbvh::CwBvh, ray::Ray as BvhRay, BvhBuildParams};

mod instances;
mod packet;
pub use instances::{inverse_at_unit_scale, world_bounds, Instance, InstancedAccel};
pub use packet::{PacketScratch, PACKET};

use crate::ray::Ray;

/// A triangle's vertices in world space.
#[derive(Clone, Copy, Debug)]
pub struct TriangleVerts {
    pub p0: Vec3,
    pub p1: Vec3,
    pub p2: Vec3,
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

/// Whether a ray stops where it crosses a triangle (false: it goes on through, as through a
/// cut-out's transparent part). Closures `|ray, prim, b1, b2| -> bool` are filters.
pub trait HitFilter {
    /// Every crossing stops the ray: the queries then skip the call (and the triangle's index).
    const EVERY_HIT: bool = false;
    /// Whether `ray` stops where it crosses triangle `prim` at barycentrics (b1, b2).
    fn stops(&self, ray: &Ray, prim: u32, b1: f32, b2: f32) -> bool;
}

impl<F: Fn(&Ray, u32, f32, f32) -> bool> HitFilter for F {
    #[inline(always)]
    fn stops(&self, ray: &Ray, prim: u32, b1: f32, b2: f32) -> bool {
        self(ray, prim, b1, b2)
    }
}

/// The filter of an opaque scene: every crossing stops the ray.
#[derive(Clone, Copy)]
pub(crate) struct EveryHit;

impl HitFilter for EveryHit {
    const EVERY_HIT: bool = true;
    #[inline(always)]
    fn stops(&self, _: &Ray, _: u32, _: f32, _: f32) -> bool {
        true
    }
}

#[derive(Clone, Copy, Debug)]
pub struct Hit {
    pub t: f32,
    pub prim: u32,
    /// Barycentric weights of p1 and p2 (p0 has 1 - b1 - b2).
    pub b1: f32,
    pub b2: f32,
}

/// Watertight ray–triangle test; returns (t, b1, b2) for tmin < t < tmax.
pub fn intersect_triangle(ray: &Ray, tri: &TriangleVerts) -> Option<(f32, f32, f32)> {
    match dominant_axis(ray.dir) {
        0 => ShearedRay::<0>::new(ray).intersect(tri, ray.tmax),
        1 => ShearedRay::<1>::new(ray).intersect(tri, ray.tmax),
        _ => ShearedRay::<2>::new(ray).intersect(tri, ray.tmax),
    }
}

/// The axis along which `d` is largest (0, 1, 2 for x, y, z).
#[inline]
fn dominant_axis(d: Vec3) -> usize {
    let a = d.abs();
    if a.x >= a.y && a.x >= a.z {
        0
    } else if a.y >= a.z {
        1
    } else {
        2
    }
}

/// A ray prepared for Woop, Benthin and Wald's watertight triangle test, with `KZ` the axis
/// where its direction is largest. The axis permutation is a type parameter, so each query
/// is compiled three times and a triangle costs the paper's two multiply-subtracts per
/// vertex, with no run-time component indexing; the query picks its variant once per ray.
/// The paper swaps x and y for a negative direction to keep the winding; a test that accepts
/// both windings needs no swap (it only flips the signs of the edge functions and their sum).
#[derive(Clone, Copy, Debug)]
struct ShearedRay<const KZ: usize> {
    origin: Vec3,
    sx: f32,
    sy: f32,
    sz: f32,
    tmin: f32,
}

impl<const KZ: usize> ShearedRay<KZ> {
    const KX: usize = (KZ + 1) % 3;
    const KY: usize = (KZ + 2) % 3;

    #[inline]
    fn new(ray: &Ray) -> Self {
        let d = ray.dir;
        let dz = d[KZ];
        ShearedRay { origin: ray.origin, sx: d[Self::KX] / dz, sy: d[Self::KY] / dz, sz: 1.0 / dz, tmin: ray.tmin }
    }

    /// (t, b1, b2) of a hit with tmin < t < tmax.
    #[inline(always)]
    fn intersect(&self, tri: &TriangleVerts, tmax: f32) -> Option<(f32, f32, f32)> {
        let a = tri.p0 - self.origin;
        let b = tri.p1 - self.origin;
        let c = tri.p2 - self.origin;
        let (kx, ky, kz) = (Self::KX, Self::KY, KZ);
        let (ax, ay) = (a[kx] - self.sx * a[kz], a[ky] - self.sy * a[kz]);
        let (bx, by) = (b[kx] - self.sx * b[kz], b[ky] - self.sy * b[kz]);
        let (cx, cy) = (c[kx] - self.sx * c[kz], c[ky] - self.sy * c[kz]);

        let mut u = cx * by - cy * bx;
        let mut v = ax * cy - ay * cx;
        let mut w = bx * ay - by * ax;
        // Edge functions exactly on zero are recomputed in double so edges are shared consistently.
        if u == 0.0 || v == 0.0 || w == 0.0 {
            u = (cx as f64 * by as f64 - cy as f64 * bx as f64) as f32;
            v = (ax as f64 * cy as f64 - ay as f64 * cx as f64) as f32;
            w = (bx as f64 * ay as f64 - by as f64 * ax as f64) as f32;
        }
        if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
            return None;
        }
        let det = u + v + w;
        if det == 0.0 {
            return None;
        }
        let t_scaled = self.sz * (u * a[kz] + v * b[kz] + w * c[kz]);
        let inv_det = 1.0 / det;
        let t = t_scaled * inv_det;
        if !(t > self.tmin && t < tmax) {
            return None;
        }
        // u weighs p0, v weighs p1, w weighs p2.
        Some((t, v * inv_det, w * inv_det))
    }
}

/// The triangle BVH. An empty scene has no BVH and every ray misses.
pub struct Accel {
    bvh: Option<CwBvh>,
    /// In the BVH's leaf order, so a leaf's triangles are read from one place without going
    /// through the index table: slot i holds the triangle `bvh.primitive_indices[i]`.
    tris: Vec<TriangleVerts>,
    /// A slot of each triangle, by its index in the scene.
    slot_of_prim: Vec<u32>,
    build_seconds: f64,
}

impl Accel {
    pub fn build(tris: Vec<TriangleVerts>) -> Accel {
        if tris.is_empty() {
            return Accel { bvh: None, tris, slot_of_prim: Vec::new(), build_seconds: 0.0 };
        }
        let start = std::time::Instant::now();
        let aabbs: Vec<obvhs::aabb::Aabb> = tris
            .iter()
            .map(|t| {
                let mut bb = obvhs::aabb::Aabb::from_point(Vec3A::from(t.p0));
                bb.extend(Vec3A::from(t.p1));
                bb.extend(Vec3A::from(t.p2));
                bb
            })
            .collect();
        let bvh = build_cwbvh(&aabbs, BvhBuildParams::medium_build(), &mut std::time::Duration::default());
        let mut slot_of_prim = vec![0u32; tris.len()];
        for (slot, &prim) in bvh.primitive_indices.iter().enumerate() {
            slot_of_prim[prim as usize] = slot as u32;
        }
        let ordered = bvh.primitive_indices.iter().map(|&prim| tris[prim as usize]).collect();
        Accel { bvh: Some(bvh), tris: ordered, slot_of_prim, build_seconds: start.elapsed().as_secs_f64() }
    }

    /// The scene's triangle `prim`.
    pub fn triangle(&self, prim: u32) -> &TriangleVerts {
        &self.tris[self.slot_of_prim[prim as usize] as usize]
    }

    pub fn triangle_count(&self) -> usize {
        self.slot_of_prim.len()
    }

    /// The corners (lo, hi) of the box around every triangle; None for an empty scene.
    pub fn bounds(&self) -> Option<(Vec3, Vec3)> {
        let first = self.tris.first()?;
        Some(
            self.tris.iter().fold((first.p0, first.p0), |(lo, hi), t| (lo.min(t.p0).min(t.p1).min(t.p2), hi.max(t.p0).max(t.p1).max(t.p2))),
        )
    }

    /// Wall time of the BVH build (bounding boxes included), seconds.
    pub fn build_seconds(&self) -> f64 {
        self.build_seconds
    }

    /// Bytes held by the BVH (nodes and primitive indices) and by the triangles.
    pub fn bytes(&self) -> (usize, usize) {
        let bvh = self
            .bvh
            .as_ref()
            .map_or(0, |b| b.nodes.len() * std::mem::size_of_val(&b.nodes[0]) + b.primitive_indices.len() * std::mem::size_of::<u32>());
        (bvh, self.tris.len() * std::mem::size_of::<TriangleVerts>() + self.slot_of_prim.len() * std::mem::size_of::<u32>())
    }

    /// The obvhs BVH and the triangles in its order (None for an empty scene), for measuring
    /// obvhs' own queries against Dial's.
    pub fn bvh_parts(&self) -> Option<(&CwBvh, &[TriangleVerts])> {
        Some((self.bvh.as_ref()?, &self.tris))
    }

    /// `ray` as obvhs takes it.
    pub fn bvh_ray(ray: &Ray) -> BvhRay {
        // Adding +0 turns -0.0 components into +0.0: obvhs inverts a zero component by its
        // sign bit but orders its traversal by `< 0`, and the two disagree on -0.0, so an
        // axis-aligned ray with a negative zero (as -camera_z easily has) missed everything.
        // Its node test honours tmin only with the patch in rust/vendor/obvhs (README there):
        // unpatched it culled every box the ray leaves before t = 1e-4.
        let dir = ray.dir + Vec3::ZERO;
        BvhRay::new(Vec3A::from(ray.origin), Vec3A::from(dir), ray.tmin, ray.tmax)
    }

    /// Closest hit along the ray within (tmin, tmax).
    pub fn intersect(&self, ray: &Ray) -> Option<Hit> {
        self.intersect_filtered(ray, EveryHit)
    }

    /// Closest hit along the ray within (tmin, tmax) where `stops` says the ray stops.
    pub fn intersect_filtered(&self, ray: &Ray, stops: impl HitFilter) -> Option<Hit> {
        let bvh = self.bvh.as_ref()?;
        match dominant_axis(ray.dir) {
            0 => self.intersect_sheared(bvh, ray, ShearedRay::<0>::new(ray), stops),
            1 => self.intersect_sheared(bvh, ray, ShearedRay::<1>::new(ray), stops),
            _ => self.intersect_sheared(bvh, ray, ShearedRay::<2>::new(ray), stops),
        }
    }

    fn intersect_sheared<const KZ: usize, S: HitFilter>(&self, bvh: &CwBvh, ray: &Ray, sheared: ShearedRay<KZ>, stops: S) -> Option<Hit> {
        let mut best: Option<Hit> = None;
        let mut tmax = ray.tmax;
        let mut hit = obvhs::ray::RayHit::none();
        bvh.ray_traverse(Self::bvh_ray(ray), &mut hit, |_r, slot| match sheared.intersect(&self.tris[slot], tmax) {
            Some((t, b1, b2)) if S::EVERY_HIT || stops.stops(ray, bvh.primitive_indices[slot], b1, b2) => {
                tmax = t;
                best = Some(Hit { t, prim: bvh.primitive_indices[slot], b1, b2 });
                t
            }
            _ => f32::INFINITY,
        });
        best
    }

    /// True when anything lies on the ray within (tmin, tmax).
    pub fn occluded(&self, ray: &Ray) -> bool {
        self.blocker(ray, &EveryHit).is_some()
    }

    /// True when something the ray stops at (by `stops`) lies on it within (tmin, tmax).
    pub fn occluded_filtered(&self, ray: &Ray, stops: impl HitFilter) -> bool {
        self.blocker(ray, &stops).is_some()
    }

    /// The slot (in the BVH's leaf order) of a triangle on the ray within (tmin, tmax) that
    /// stops it, the first the traversal finds; None when nothing is in the way.
    fn blocker(&self, ray: &Ray, stops: &impl HitFilter) -> Option<u32> {
        let bvh = self.bvh.as_ref()?;
        match dominant_axis(ray.dir) {
            0 => Self::blocker_sheared(bvh, &self.tris, ray, ShearedRay::<0>::new(ray), stops),
            1 => Self::blocker_sheared(bvh, &self.tris, ray, ShearedRay::<1>::new(ray), stops),
            _ => Self::blocker_sheared(bvh, &self.tris, ray, ShearedRay::<2>::new(ray), stops),
        }
    }

    fn blocker_sheared<const KZ: usize, S: HitFilter>(
        bvh: &CwBvh,
        tris: &[TriangleVerts],
        ray: &Ray,
        sheared: ShearedRay<KZ>,
        stops: &S,
    ) -> Option<u32> {
        let mut found = None;
        // Any value below the BVH ray's tmax says "hit" and ends the walk: the triangle test
        // already checked t.
        bvh.ray_traverse_miss(Self::bvh_ray(ray), |_r, slot| match sheared.intersect(&tris[slot], ray.tmax) {
            Some((_, b1, b2)) if S::EVERY_HIT || stops.stops(ray, bvh.primitive_indices[slot], b1, b2) => {
                found = Some(slot as u32);
                0.0
            }
            _ => f32::INFINITY,
        });
        found
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{rng::Purpose, Sampler};

    fn tri(a: [f32; 3], b: [f32; 3], c: [f32; 3]) -> TriangleVerts {
        TriangleVerts { p0: Vec3::from(a), p1: Vec3::from(b), p2: Vec3::from(c) }
    }

    #[test]
    fn rays_through_shared_edges_and_vertices_always_hit() {
        // A fan of triangles around the origin: rays aimed at shared edges and the shared
        // vertex must hit at least one triangle of the fan, never slip through.
        let n = 7;
        let tris: Vec<TriangleVerts> = (0..n)
            .map(|i| {
                let a0 = i as f32 / n as f32 * std::f32::consts::TAU;
                let a1 = (i + 1) as f32 / n as f32 * std::f32::consts::TAU;
                tri([0.0, 0.0, 0.0], [a0.cos(), a0.sin(), 0.0], [a1.cos(), a1.sin(), 0.0])
            })
            .collect();
        let mut s = Sampler::new(3, 0, Purpose::Pixel, 0);
        for k in 0..2000 {
            let i = k % n;
            let a = i as f32 / n as f32 * std::f32::consts::TAU;
            // A point exactly on the shared edge (or the centre vertex), from a random origin.
            let r = if k % 10 == 0 { 0.0 } else { s.next_f32() * 0.99 };
            let target = Vec3::new(a.cos() * r, a.sin() * r, 0.0);
            let origin = Vec3::new(s.next_f32() - 0.5, s.next_f32() - 0.5, 1.0 + s.next_f32()) * 3.0;
            let ray = Ray::new(origin, target - origin);
            let hits = tris.iter().filter(|t| intersect_triangle(&ray, t).is_some()).count();
            assert!(hits >= 1, "ray {k} through a shared edge/vertex slipped through");
        }
    }

    #[test]
    fn hit_distance_and_barycentrics_reconstruct_the_point() {
        let t = tri([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]);
        let ray = Ray::new(Vec3::new(0.25, 0.5, 2.0), Vec3::new(0.0, 0.0, -1.0));
        let (d, b1, b2) = intersect_triangle(&ray, &t).unwrap();
        assert!((d - 2.0).abs() < 1e-6 && (b1 - 0.25).abs() < 1e-6 && (b2 - 0.5).abs() < 1e-6);
        let back = Ray::new(Vec3::new(0.25, 0.5, -2.0), Vec3::new(0.0, 0.0, 1.0));
        assert!(intersect_triangle(&back, &t).is_some(), "triangles are hit from both sides");
    }

    #[test]
    fn bvh_answers_equal_brute_force_on_random_soups() {
        for (seed, count) in [(1u64, 1usize), (2, 17), (3, 500), (4, 3000)] {
            let mut s = Sampler::new(seed, 0, Purpose::Pixel, 0);
            let mut rnd = || Vec3::new(s.next_f32(), s.next_f32(), s.next_f32()) * 10.0 - 5.0;
            let tris: Vec<TriangleVerts> = (0..count)
                .map(|_| {
                    let c = rnd();
                    let (e1, e2) = (rnd() * 0.1, rnd() * 0.1);
                    TriangleVerts { p0: c, p1: c + e1, p2: c + e2 }
                })
                .collect();
            let accel = Accel::build(tris.clone());
            for _ in 0..2000 {
                let o = rnd() * 1.5;
                let ray = Ray::new(o, (rnd() - o).normalize());
                let brute = tris
                    .iter()
                    .enumerate()
                    .filter_map(|(i, t)| intersect_triangle(&ray, t).map(|h| (h.0, i)))
                    .min_by(|a, b| a.0.partial_cmp(&b.0).unwrap());
                let bvh = accel.intersect(&ray);
                match (brute, bvh) {
                    (None, None) => {}
                    (Some((t, _)), Some(h)) => assert!((t - h.t).abs() <= 1e-5 * t.max(1.0), "{t} vs {}", h.t),
                    (a, b) => panic!("brute force {a:?} but BVH {b:?}"),
                }
                assert_eq!(accel.occluded(&ray), brute.is_some());
                // With a filter that passes every other triangle: the closest of those it keeps.
                let kept = |_: &Ray, prim: u32, _: f32, _: f32| prim.is_multiple_of(2);
                let brute_kept = tris
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| i.is_multiple_of(2))
                    .filter_map(|(i, t)| intersect_triangle(&ray, t).map(|h| (h.0, i)))
                    .min_by(|a, b| a.0.partial_cmp(&b.0).unwrap());
                assert_eq!(accel.intersect_filtered(&ray, kept).map(|h| h.prim as usize), brute_kept.map(|b| b.1));
                assert_eq!(accel.occluded_filtered(&ray, kept), brute_kept.is_some());
                let short = Ray { tmax: 0.5, ..ray };
                assert_eq!(accel.occluded(&short), brute.is_some_and(|b| b.0 < 0.5));
            }
        }
    }

    #[test]
    fn axis_aligned_rays_with_negative_zero_components_hit() {
        let wall = vec![tri([-1.0, 0.0, -1.0], [1.0, 0.0, -1.0], [0.0, 0.0, 1.0])];
        let accel = Accel::build(wall);
        for dir in [Vec3::new(-0.0, 1.0, -0.0), Vec3::new(0.0, 1.0, -0.0), Vec3::new(-0.0, 1.0, 0.0)] {
            let ray = Ray::new(Vec3::new(0.0, -5.0, 0.0), dir);
            assert!(accel.intersect(&ray).is_some(), "{dir:?} missed");
            assert!(accel.occluded(&ray), "{dir:?} unoccluded");
        }
    }

    #[test]
    fn empty_scene_misses_everything() {
        let accel = Accel::build(Vec::new());
        let ray = Ray::new(Vec3::ZERO, Vec3::X);
        assert!(accel.intersect(&ray).is_none() && !accel.occluded(&ray));
    }
}

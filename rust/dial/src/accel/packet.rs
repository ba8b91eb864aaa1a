//! Occlusion of a packet: up to 64 segments walked through the BVH together, as gathering
//! casts them (one VPL's visibility rays from a run of neighbouring eye vertices, so they
//! share an end and nearly share a start, and mostly visit the same nodes).
//!
//! Each node the packet reaches is fetched and its eight quantised child boxes converted to
//! floating point once for all the rays in it (the conversion is the dearest part of obvhs'
//! single-ray node test); every active ray then tests them with obvhs' own arithmetic, in
//! the same order of operations, so a ray takes the same boxes as `Accel::occluded` takes and
//! tests the same triangles with the same watertight test: the answer per ray is the same.
//! A ray leaves the packet at its first blocker, and every ray that reaches a leaf tests its
//! triangles there together, which does what a shadow cache would (a blocker shared by
//! neighbouring rays is found for all of them at once).
use super::{dominant_axis, Accel, EveryHit, HitFilter, Ray, ShearedRay, TriangleVerts};
use glam::{Vec3A, Vec4};
use obvhs::cwbvh::node::CwBvhNode;

/// The most rays a packet holds (the bits of its masks).
pub const PACKET: usize = 64;

/// What [`Accel::occluded_packet`] reuses from one packet to the next, so a packet allocates
/// nothing.
#[derive(Default)]
pub struct PacketScratch {
    rays: Vec<PacketRay>,
    /// Nodes still to visit, each with the rays that reached it.
    stack: Vec<(u32, u64)>,
}

/// A ray as the node and triangle tests use it: obvhs' inverse direction (`safe_inverse`,
/// as `Accel::bvh_ray` makes it) and the sheared form of the watertight test.
struct PacketRay {
    origin: Vec3A,
    inv_direction: Vec3A,
    negative: [bool; 3],
    tmin: f32,
    tmax: f32,
    sheared: AnySheared,
}

/// A ray's sheared form for its dominant axis (rays of a packet nearly always share it).
enum AnySheared {
    X(ShearedRay<0>),
    Y(ShearedRay<1>),
    Z(ShearedRay<2>),
}

impl AnySheared {
    fn new(ray: &Ray) -> AnySheared {
        match dominant_axis(ray.dir) {
            0 => AnySheared::X(ShearedRay::new(ray)),
            1 => AnySheared::Y(ShearedRay::new(ray)),
            _ => AnySheared::Z(ShearedRay::new(ray)),
        }
    }

    /// (t, b1, b2) where the ray crosses `tri` within (tmin, tmax).
    #[inline(always)]
    fn crossing(&self, tri: &TriangleVerts, tmax: f32) -> Option<(f32, f32, f32)> {
        match self {
            AnySheared::X(s) => s.intersect(tri, tmax),
            AnySheared::Y(s) => s.intersect(tri, tmax),
            AnySheared::Z(s) => s.intersect(tri, tmax),
        }
    }
}

impl PacketRay {
    fn new(ray: &Ray) -> PacketRay {
        let bvh_ray = Accel::bvh_ray(ray);
        let d = bvh_ray.direction;
        PacketRay {
            origin: bvh_ray.origin,
            inv_direction: bvh_ray.inv_direction,
            negative: [d.x < 0.0, d.y < 0.0, d.z < 0.0],
            tmin: bvh_ray.tmin,
            tmax: bvh_ray.tmax,
            sheared: AnySheared::new(ray),
        }
    }
}

/// A node's child boxes in its quantised grid as floating point, four children per vector,
/// `[axis][half]` (children 0–3, 4–7), and the grid's origin and cell size.
struct NodePlanes {
    lo: [[Vec4; 2]; 3],
    hi: [[Vec4; 2]; 3],
    origin: Vec3A,
    extent: Vec3A,
    /// Children that exist (obvhs marks an empty slot by a zero meta byte).
    present: u32,
}

impl NodePlanes {
    #[inline(always)]
    fn of(node: &CwBvhNode) -> NodePlanes {
        let q = |v: &[u8; 8]| [0, 1].map(|h| Vec4::new(v[4 * h] as f32, v[4 * h + 1] as f32, v[4 * h + 2] as f32, v[4 * h + 3] as f32));
        let present = (0..8).filter(|&c| node.child_meta[c] != 0).fold(0, |m, c| m | 1 << c);
        NodePlanes {
            lo: [q(&node.child_min_x), q(&node.child_min_y), q(&node.child_min_z)],
            hi: [q(&node.child_max_x), q(&node.child_max_y), q(&node.child_max_z)],
            origin: Vec3A::from(node.p),
            extent: node.compute_extent(),
            present,
        }
    }

    /// The children whose boxes `ray` passes through within its (tmin, tmax), one bit each:
    /// obvhs' `intersect_ray_simd`, operation for operation.
    #[inline(always)]
    fn hits(&self, ray: &PacketRay) -> u32 {
        let adj_dir_inv = self.extent * ray.inv_direction;
        let adj_origin = (self.origin - ray.origin) * ray.inv_direction;
        let mut mask = 0;
        for h in 0..2 {
            let mut t_near = [Vec4::ZERO; 3];
            let mut t_far = [Vec4::ZERO; 3];
            for a in 0..3 {
                let (near, far) = if ray.negative[a] { (self.hi[a][h], self.lo[a][h]) } else { (self.lo[a][h], self.hi[a][h]) };
                t_near[a] = near * Vec4::splat(adj_dir_inv[a]) + Vec4::splat(adj_origin[a]);
                t_far[a] = far * Vec4::splat(adj_dir_inv[a]) + Vec4::splat(adj_origin[a]);
            }
            let t_entry = t_near[0].max(t_near[1].max(t_near[2])).max(Vec4::splat(ray.tmin));
            let t_exit = t_far[0].min(t_far[1].min(t_far[2])).min(Vec4::splat(ray.tmax));
            mask |= t_entry.cmple(t_exit).bitmask() << (4 * h);
        }
        mask & self.present
    }
}

/// Which rays hit each child (bit k of entry c), from which children each ray hits (bit c
/// of `hits[k]`): eight 8×8 bit-matrix transposes (Hacker's Delight 7-3), one per eight rays
/// with any active, instead of a bit operation per ray and child.
#[inline(always)]
fn rays_by_child(hits: &[u8; PACKET], active: u64) -> [u64; 8] {
    let mut out = [0u64; 8];
    for (group, bytes) in hits.chunks_exact(8).enumerate() {
        if (active >> (8 * group)) & 0xff == 0 {
            continue;
        }
        let t = transpose8(u64::from_le_bytes(bytes.try_into().unwrap()));
        for (c, rays) in out.iter_mut().enumerate() {
            *rays |= ((t >> (8 * c)) & 0xff) << (8 * group);
        }
    }
    out
}

/// The transpose of an 8×8 bit matrix stored a row per byte (row j: byte j, column c: its bit c).
#[inline(always)]
fn transpose8(mut x: u64) -> u64 {
    let t = (x ^ (x >> 7)) & 0x00aa_00aa_00aa_00aa;
    x ^= t ^ (t << 7);
    let t = (x ^ (x >> 14)) & 0x0000_cccc_0000_cccc;
    x ^= t ^ (t << 14);
    let t = (x ^ (x >> 28)) & 0x0000_0000_f0f0_f0f0;
    x ^ t ^ (t << 28)
}

/// The lowest set bit's index of a non-zero mask, and the mask without it.
#[inline(always)]
fn pop_lowest(mask: &mut u64) -> usize {
    let k = mask.trailing_zeros() as usize;
    *mask &= *mask - 1;
    k
}

impl Accel {
    /// For each of up to [`PACKET`] rays, whether anything lies on it within (tmin, tmax):
    /// bit k of the result for the k-th ray. The same answers as [`Accel::occluded`] ray by
    /// ray; faster when the rays are coherent (see the module doc).
    pub fn occluded_packet(&self, packet: &[Ray], scratch: &mut PacketScratch) -> u64 {
        self.occluded_packet_filtered(packet, scratch, EveryHit)
    }

    /// [`Accel::occluded_packet`] counting only the triangles `stops` says each ray stops at
    /// (the same answers as [`Accel::occluded_filtered`] ray by ray).
    pub fn occluded_packet_filtered<S: HitFilter>(&self, packet: &[Ray], scratch: &mut PacketScratch, stops: S) -> u64 {
        let Some(bvh) = self.bvh.as_ref() else { return 0 };
        scratch.rays.clear();
        scratch.rays.extend(packet.iter().map(PacketRay::new));
        let count = scratch.rays.len();
        assert!(count <= PACKET, "a packet holds at most {PACKET} rays, not {count}");
        let all = if count == PACKET { u64::MAX } else { (1u64 << count) - 1 };
        let (rays, stack) = (&scratch.rays, &mut scratch.stack);
        let mut blocked = 0u64;
        // The first ray goes alone, and its blocker is tried on all the others before the
        // packet's walk: neighbouring rays to one VPL are often blocked by the same triangle,
        // which then costs them one triangle test each (Haines' shadow cache, within a packet).
        let stopped_by = |k: usize, slot: usize| match rays[k].sheared.crossing(&self.tris[slot], rays[k].tmax) {
            Some((_, b1, b2)) => S::EVERY_HIT || stops.stops(&packet[k], bvh.primitive_indices[slot], b1, b2),
            None => false,
        };
        if let Some(slot) = packet.first().and_then(|r| self.blocker(r, &stops)) {
            blocked = 1;
            for k in 1..count {
                if stopped_by(k, slot as usize) {
                    blocked |= 1 << k;
                }
            }
        }
        stack.clear();
        stack.push((0, all & !1));
        while let Some((index, reached)) = stack.pop() {
            let active = reached & !blocked;
            if active == 0 {
                continue;
            }
            let node = &bvh.nodes[index as usize];
            let planes = NodePlanes::of(node);
            // Each ray's hit children as a byte, then turned around into each child's rays.
            let mut hits = [0u8; PACKET];
            let mut todo = active;
            while todo != 0 {
                let k = pop_lowest(&mut todo);
                hits[k] = planes.hits(&rays[k]) as u8;
            }
            let child_rays = rays_by_child(&hits, active);
            for (c, &reached) in child_rays.iter().enumerate() {
                if reached == 0 {
                    continue;
                }
                if node.imask & (1 << c) != 0 {
                    stack.push((node.child_node_index(c), reached));
                    continue;
                }
                let (first, prims) = node.child_primitives(c);
                for slot in first..first + prims {
                    let mut todo = reached & !blocked;
                    while todo != 0 {
                        let k = pop_lowest(&mut todo);
                        if stopped_by(k, slot as usize) {
                            blocked |= 1 << k;
                        }
                    }
                }
            }
            if blocked == all {
                break;
            }
        }
        blocked
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{rng::Purpose, Sampler};
    use glam::Vec3;

    /// A soup of random triangles, some large (to block many rays), some small.
    fn soup(seed: u64, count: usize) -> Vec<TriangleVerts> {
        let mut s = Sampler::new(seed, 0, Purpose::Pixel, 0);
        let mut rnd = || Vec3::new(s.next_f32(), s.next_f32(), s.next_f32());
        (0..count)
            .map(|k| {
                let c = rnd() * 4.0 - 2.0;
                let size = if k % 7 == 0 { 1.5 } else { 0.3 };
                TriangleVerts { p0: c, p1: c + (rnd() - 0.5) * size, p2: c + (rnd() - 0.5) * size }
            })
            .collect()
    }

    #[test]
    fn a_packet_answers_each_ray_as_the_single_ray_query_does() {
        for (seed, count) in [(1u64, 1usize), (2, 30), (3, 600), (4, 4000)] {
            let accel = Accel::build(soup(seed, count));
            let mut s = Sampler::new(seed, 1, Purpose::Pixel, 0);
            let mut rnd = || Vec3::new(s.next_f32(), s.next_f32(), s.next_f32());
            let mut scratch = PacketScratch::default();
            let (mut blocked, mut total) = (0, 0);
            for packet in 0..300 {
                // Coherent packets (a shared end, nearby starts, as gathering casts them),
                // incoherent ones, every size up to the full 64, and axis-aligned rays.
                let size = 1 + packet % PACKET;
                let end = rnd() * 5.0 - 2.5;
                let spread = if packet % 3 == 0 { 5.0 } else { 0.3 };
                let centre = rnd() * 5.0 - 2.5;
                let rays: Vec<Ray> = (0..size)
                    .map(|k| {
                        let start = centre + (rnd() - 0.5) * spread;
                        let end = if packet % 5 == 4 { start + Vec3::X * 3.0 * (k as f32 - 30.0).signum() } else { end };
                        Ray { origin: start, dir: end - start, tmin: 0.0, tmax: if packet % 4 == 1 { f32::INFINITY } else { 1.0 } }
                    })
                    .collect();
                let mask = accel.occluded_packet(&rays, &mut scratch);
                // A filter that lets each ray through about half of its crossings, differently
                // per ray and triangle (as cut-outs do).
                let half = |r: &Ray, prim: u32, b1: f32, _b2: f32| crate::material::cutout::crossing_u(r, prim) < b1 + 0.3;
                let filtered = accel.occluded_packet_filtered(&rays, &mut scratch, half);
                for (k, ray) in rays.iter().enumerate() {
                    let expected = accel.occluded(ray);
                    assert_eq!(mask >> k & 1 == 1, expected, "soup {seed}, packet {packet}, ray {k}");
                    let expected_filtered = accel.occluded_filtered(ray, half);
                    assert_eq!(filtered >> k & 1 == 1, expected_filtered, "soup {seed}, packet {packet}, ray {k}, filtered");
                    assert!(expected || !expected_filtered, "a filter only removes blockers");
                    (blocked, total) = (blocked + expected as u32, total + 1);
                }
                assert_eq!(mask.checked_shr(size as u32).unwrap_or(0), 0, "no bits beyond the packet's rays");
            }
            // The two smallest soups block few rays (19 and 113 of 9310); the larger ones must
            // test both answers in earnest.
            if count >= 600 {
                assert!(
                    blocked > total / 10 && blocked < total * 9 / 10,
                    "soup {seed}: {blocked} of {total} blocked, not a test of both answers"
                );
            }
        }
    }

    #[test]
    fn degenerate_rays_in_a_packet_get_the_single_ray_answer() {
        // A zero direction, an empty or inverted interval, an origin at 1e30, a direction of
        // 1e-30, rays along each axis, among ordinary ones: the packet must neither panic nor
        // answer any of them differently from `occluded`.
        let accel = Accel::build(soup(6, 800));
        let ordinary = Ray { origin: Vec3::new(-2.5, 0.1, 0.2), dir: Vec3::new(5.0, 0.3, -0.1), tmin: 0.0, tmax: 1.0 };
        let odd = [
            Ray { dir: Vec3::ZERO, ..ordinary },
            Ray { tmin: 1.0, tmax: 1.0, ..ordinary },
            Ray { tmin: 0.8, tmax: 0.2, ..ordinary },
            Ray { origin: Vec3::splat(1e30), dir: Vec3::new(-1e30, -1e30, -1e30), ..ordinary },
            Ray { dir: Vec3::splat(1e-30), tmax: f32::INFINITY, ..ordinary },
            Ray { origin: Vec3::new(-3.0, 0.0, 0.0), dir: Vec3::X * 6.0, ..ordinary },
            Ray { origin: Vec3::new(0.0, -3.0, 0.0), dir: Vec3::NEG_Y * -6.0, ..ordinary },
            Ray { origin: Vec3::new(0.0, 0.0, 3.0), dir: Vec3::NEG_Z * 6.0, tmax: f32::INFINITY, ..ordinary },
        ];
        let mut rays: Vec<Ray> = (0..40).map(|k| Ray { origin: ordinary.origin + Vec3::Y * (k as f32 * 0.05), ..ordinary }).collect();
        for (k, ray) in odd.iter().enumerate() {
            rays.insert(k * 5, *ray);
        }
        let mask = accel.occluded_packet(&rays, &mut PacketScratch::default());
        for (k, ray) in rays.iter().enumerate() {
            assert_eq!(mask >> k & 1 == 1, accel.occluded(ray), "ray {k}: {ray:?}");
        }
        assert!(mask != 0 && mask.count_ones() < rays.len() as u32, "both answers among the rays: {mask:b}");
    }

    #[test]
    fn rays_by_child_turns_each_rays_children_into_each_childs_rays() {
        let mut s = Sampler::new(7, 0, Purpose::Pixel, 0);
        for _ in 0..200 {
            let mut hits = [0u8; PACKET];
            hits.iter_mut().for_each(|h| *h = (s.next_f32() * 256.0) as u8);
            let active = (0..PACKET).filter(|_| s.next_f32() < 0.7).fold(0u64, |m, k| m | 1 << k);
            // Inactive rays' bytes are zero in use; the groups without an active ray are skipped.
            (0..PACKET).filter(|k| active >> k & 1 == 0).for_each(|k| hits[k] = 0);
            let got = rays_by_child(&hits, active);
            for (c, &rays) in got.iter().enumerate() {
                let expected = (0..PACKET).filter(|&k| hits[k] >> c & 1 == 1).fold(0u64, |m, k| m | 1 << k);
                assert_eq!(rays, expected, "child {c}");
            }
        }
    }

    #[test]
    fn an_empty_packet_and_an_empty_scene_block_nothing() {
        let accel = Accel::build(soup(5, 50));
        assert_eq!(accel.occluded_packet(&[], &mut PacketScratch::default()), 0);
        let empty = Accel::build(Vec::new());
        let ray = Ray::new(Vec3::ZERO, Vec3::X);
        assert_eq!(empty.occluded_packet(&[ray], &mut PacketScratch::default()), 0);
    }
}
